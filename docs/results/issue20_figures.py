"""Issue 20's figures from one evaluation: the bands at the taut limit (0.92) and at the refusal
limit (0.95), false successes, unsafe outcomes, refusals and whether an arm moved, the wall time
of the non-successes, the decision time (wall and CPU), and the parks after a mission success
(read from the trial records' traces, when they are still on disk). Sim figures: each trial's
SPEC names its sensing profile.

    python docs/results/issue20_figures.py EVAL_DIR_OR_TRIALS.jsonl [--wire-only]

`--wire-only`: a park counts with the wire arm home (before the part went home too)."""

from __future__ import annotations

import collections
import json
import pathlib
import sys
from typing import Any

import numpy as np

UNSAFE = ("no_arm_arm_collision", "no_arm_panel_collision", "strain_ok",
          "wire_clear_of_extracting_arm")
WIRE_PARKS = {"Park the wire arm", "Park the wire arm after the part"}
PART_PARKS = {"Park the target arm with the part", "Carry the part home",
              "Carry the part out of the view"}


def load(src: pathlib.Path) -> list[dict[str, Any]]:
    if src.suffix == ".jsonl":
        return [json.loads(line) for line in src.read_text().splitlines() if line.strip()]
    out = []
    for f in sorted((src / "trials").glob("*.json")):
        try:
            out.append(json.loads(f.read_text()))
        except json.JSONDecodeError:
            continue  # a trial still running
    return out


def band(t: dict[str, Any], taut: float) -> str:
    c = t.get("clearability") or {}
    sg, g = c.get("single_grasp_needed"), c.get("length_needed")
    if sg is None or g is None:
        return "unbanded"
    return "within" if sg <= taut else ("beyond" if g <= taut else "infeasible")


def parked(t: dict[str, Any], wire_only: bool) -> bool | None:
    trace = pathlib.Path(str(t.get("record"))) / "trace.jsonl"
    if not trace.is_file():
        return None
    done = set()
    for line in trace.read_text().splitlines():
        x = json.loads(line)
        if x.get("kind") == "GoHome" and x.get("to") == "SUCCESS":
            done.add(x["path"].rsplit("/", 1)[-1])
    return bool(done & WIRE_PARKS) and (wire_only or bool(done & PART_PARKS))


def unsafe(t: dict[str, Any]) -> bool:
    checks = (t.get("verdict") or {}).get("checks", {})
    return t.get("mission_outcome") == "failed" or any(not checks.get(k, True) for k in UNSAFE)


def bands(rows: list[dict[str, Any]], taut: float) -> None:
    print(f"-- bands at {taut:.2f}")
    for th in [*sorted({t["spec"]["thickness_in"] for t in rows}), "all"]:
        sel = [t for t in rows if th == "all" or t["spec"]["thickness_in"] == th]
        parts = []
        for b in ("within", "beyond", "infeasible"):
            bs = [t for t in sel if band(t, taut) == b]
            ok = sum(bool(t["success"]) for t in bs)
            ref = sum(t.get("mission_outcome") == "refused" for t in bs)
            good = ok if b != "infeasible" else sum(
                bool(t["success"]) or t.get("mission_outcome") == "refused" for t in bs)
            parts.append(f"{b} {good}/{len(bs)} (success {ok}, refused {ref})")
        fs = sum(bool(t.get("mission_success")) and not t["success"] for t in sel)
        raw = sum(bool(t["success"]) for t in sel)
        print(f"  {th}: " + "; ".join(parts) + f"; false successes {fs}; unsafe "
              f"{sum(unsafe(t) for t in sel)}; raw {raw}/{len(sel)}")


def main(argv: list[str]) -> int:
    if not argv:
        print(__doc__.strip().splitlines()[-3].strip(), file=sys.stderr)
        return 2
    rows, wire_only = load(pathlib.Path(argv[0])), "--wire-only" in argv[1:]
    commits = sorted({str((t.get("code") or {}).get("commit", "?"))[:7] for t in rows})
    print(f"{len(rows)} trials; commits {commits}; sensing "
          f"{sorted({str(t['spec'].get('sensing')) for t in rows})}; slack "
          f"{sorted({str(t['spec'].get('slack_range')) for t in rows})}")
    for taut in (0.92, 0.95):
        bands(rows, taut)
    ref = [t for t in rows if t.get("mission_outcome") == "refused"]
    ref_wall = [float(t["mission_wall_s"]) for t in ref]
    print(f"refused {len(ref)}, of them with an arm motion: "
          f"{sum(t.get('decision_s') is not None for t in ref)}; wall median "
          f"{np.median(ref_wall) if ref else float('nan'):.1f} s, max {max(ref_wall or [0]):.1f} s")
    non = [float(t["mission_wall_s"]) for t in rows
           if not t["success"] and t.get("mission_wall_s") is not None]
    if non:
        print(f"non-successes {len(non)}: wall median {np.median(non):.1f} s, p95 "
              f"{np.percentile(non, 95):.1f} s, max {max(non):.1f} s, within 20 s: "
              f"{sum(w <= 20 for w in non)}/{len(non)}")
    ds = [float(t["decision_s"]) for t in rows if t.get("decision_s") is not None]
    cs = [float(t["decision_cpu_s"]) for t in rows if t.get("decision_cpu_s") is not None]
    if ds and cs:
        print(f"decision (wall) median {np.median(ds):.2f} s, p95 {np.percentile(ds, 95):.2f} s "
              f"(n={len(ds)}); CPU median {np.median(cs):.2f} s, p95 "
              f"{np.percentile(cs, 95):.2f} s")
    succ = [t for t in rows if t.get("mission_success")]
    parks = [parked(t, wire_only) for t in succ]
    known = [p for p in parks if p is not None]
    print(f"parked after a mission success: {sum(known)}/{len(known)}"
          + (f" ({len(parks) - len(known)} without a record)" if len(known) < len(parks) else ""))
    print("mission outcomes", dict(collections.Counter(t.get("mission_outcome") for t in rows)))
    for t in rows:
        b = band(t, 0.92)
        if ((b == "within" and not t["success"]) or (t.get("mission_success") and not t["success"])
                or t.get("mission_outcome") == "failed"):
            v = t.get("verdict") or {}
            print("  ", t["spec"]["trial_id"], b,
                  round((t.get("clearability") or {}).get("single_grasp_needed", 0), 3),
                  t.get("mission_outcome"), "verdict", v.get("success"), v.get("failed"),
                  round(t.get("mission_wall_s") or 0, 1), (t.get("reason") or "")[:140])
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
