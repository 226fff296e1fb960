"""How well the planner predicts a wire move, from the moves evaluation missions made.

    python -m executive.evaluation.moves DIR [DIR ...] [--json]

For each wire move a trial executed (Simulate chose a candidate, Allocate sized the move, the
wire arm made it, PathClear judged the next estimate), the recorded estimate is planned again at
the recorded search level (skills.services.plan_ladder, robust), the chosen candidate's move is
cut as Allocate cut it, and two predictions of the moved wire are scored against the estimate
seen after the move:
- `scaled`: the candidate's own prediction scaled to the move as made (skills.allocate);
- `tent`: the perceived wire displaced by the move's tent profile (models.wire.reach).
Per prediction: the mean node error [mm], the clearance from the target's path [mm] against
the one seen, and whether both agree on clear / blocked. A move whose re-planned size differs
from the recorded one by more than 3 mm (the plan changed since) is skipped and counted.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import re
import sys
from collections.abc import Iterator
from typing import Any

import numpy as np

SKIP_MISMATCH_M = 0.003
_SIM = re.compile(r"candidate (\d+) of \d+ .*search level (\d+)")
_MOVE = re.compile(r"moves it (\d+) mm")
_EST = re.compile(r"estimate (\d+)")


def executed_moves(trace: list[dict[str, Any]]) -> Iterator[tuple[int, int, int, float, int]]:
    """(estimate planned on, search level, candidate index, move made [m], estimate seen after)
    of every move whose next PathClear judged a fresh estimate."""
    last_est, chosen, sized = -1, None, None
    for x in trace:
        if not x.get("leaf") or x.get("to") not in ("SUCCESS", "FAILURE"):
            continue
        kind, msg = x.get("kind"), str(x.get("message") or "")
        if kind == "PathClear" and (m := _EST.search(msg)):
            idx = int(m.group(1))
            if sized is not None and idx != sized[0]:
                yield (*sized, idx)
            sized, last_est = None, idx
        elif kind == "Simulate" and x["to"] == "SUCCESS" and (m := _SIM.search(msg)):
            chosen = (last_est, int(m.group(2)), int(m.group(1)))
        elif kind == "Allocate" and x["to"] == "SUCCESS" and chosen and (m := _MOVE.search(msg)):
            sized = (*chosen, float(m.group(1)) / 1e3)


def score_trial(trial: dict[str, Any]) -> tuple[list[dict[str, Any]], int]:
    """Scored moves of one trial, and how many were skipped (re-planned move mismatch)."""
    # lazy: the sim's world model (MuJoCo), the planner and the mission's services are heavy
    from devices.rig.scenario import parse_spec  # noqa: PLC0415
    from devices.rig.sim import world_model_dict  # noqa: PLC0415
    from executive.runtime.assembly import mission_services  # noqa: PLC0415
    from models.geometry.world import parse_world_model  # noqa: PLC0415
    from models.planning.wire_move import scaled_prediction  # noqa: PLC0415
    from models.wire.reach import tent_prediction  # noqa: PLC0415
    from skills.candidate_checks import planned_hand  # noqa: PLC0415
    from skills.context import MissionParams  # noqa: PLC0415

    trace_path = pathlib.Path(str(trial.get("record", ""))) / "trace.jsonl"
    if not trace_path.is_file():
        return [], 0
    trace = [json.loads(line) for line in trace_path.read_text().splitlines() if line.strip()]
    estimates = {e["index"]: np.asarray(e["nodes_m"], dtype=float)
                 for e in trial.get("estimates") or []}
    world = parse_world_model(world_model_dict(parse_spec(trial["spec"]["scenario"])))
    p = MissionParams()
    services = mission_services("robust", world, p)
    rows, skipped = [], 0
    for base, level, index, made_m, after in executed_moves(trace):
        if base not in estimates or after not in estimates:
            continue
        nodes = estimates[base]
        scene = world.scene_with_wire(nodes, p.wire_radius_m)
        plan = services.plan(scene, level)
        if plan is None or index >= len(plan.candidates):
            skipped += 1
            continue
        cand = plan.candidates[index]
        move = planned_hand(nodes, cand, p, scene) - np.asarray(cand.grasp_point, dtype=float)
        if abs(float(np.linalg.norm(move)) - made_m) > SKIP_MISMATCH_M:
            skipped += 1
            continue
        seen = estimates[after]
        row: dict[str, Any] = {"trial": trial["spec"]["trial_id"], "level": level,
                               "move_mm": 1e3 * made_m,
                               "seen_mm": 1e3 * plan.clearance_of(seen, p.wire_radius_m)}
        for name, pred in (("scaled", scaled_prediction(nodes, cand, made_m)),
                           ("tent", tent_prediction(nodes, int(cand.grasp_index), move))):
            row[f"{name}_mm"] = 1e3 * plan.clearance_of(pred, p.wire_radius_m)
            row[f"{name}_node_err_mm"] = 1e3 * float(np.linalg.norm(pred - seen, axis=1).mean())
        rows.append(row)
    return rows, skipped


def summarize_moves(rows: list[dict[str, Any]], skipped: int) -> dict[str, Any]:
    out: dict[str, Any] = {"moves": len(rows), "skipped": skipped}
    if not rows:
        return out
    seen = np.array([r["seen_mm"] for r in rows])
    for name in ("scaled", "tent"):
        pred = np.array([r[f"{name}_mm"] for r in rows])
        out[name] = {
            "agree_clear_blocked": int(np.sum((pred > 0) == (seen > 0))),
            "predicted_clear_seen_blocked": int(np.sum((pred > 0) & (seen <= 0))),
            "median_abs_clearance_err_mm": float(np.median(np.abs(pred - seen))),
            "median_seen_minus_predicted_mm": float(np.median(seen - pred)),
            "mean_node_err_mm": float(np.mean([r[f"{name}_node_err_mm"] for r in rows])),
        }
    return out


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(prog="python -m executive.evaluation.moves")
    ap.add_argument("dirs", nargs="+", type=pathlib.Path, help="evaluation directories")
    ap.add_argument("--json", action="store_true", help="print rows and summary as JSON")
    a = ap.parse_args(argv)
    rows: list[dict[str, Any]] = []
    skipped = 0
    for d in a.dirs:
        for path in sorted((d / "trials").glob("*.json")):
            trial = json.loads(path.read_text())
            if "harness_error" in trial:
                continue
            scored, n_skipped = score_trial(trial)
            rows += scored
            skipped += n_skipped
    summary = summarize_moves(rows, skipped)
    if a.json:
        print(json.dumps({"rows": rows, "summary": summary}))
        return 0
    for r in rows:
        print(f"{r['trial']:22s} level {r['level']} move {r['move_mm']:5.0f} mm | clearance "
              f"seen {r['seen_mm']:6.1f} scaled {r['scaled_mm']:6.1f} tent {r['tent_mm']:6.1f} "
              f"mm | node err scaled {r['scaled_node_err_mm']:5.1f} tent "
              f"{r['tent_node_err_mm']:5.1f} mm")
    print(json.dumps(summary, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
