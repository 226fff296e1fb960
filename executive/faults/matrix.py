"""The fault matrix: each row is a whole mission (`wireclear mission run --json --fault ...` as
its own process, which starts a fresh sim) and its outcome is classified from the process's
exit, its JSON and its record:

- recovered: the mission succeeded and the sim's verdict passed;
- safely aborted: the mission failed, either the safe-abort branch ran (the wire let go,
  both arms homed, "Mission aborted") or the guard halted it with a named cause (e-stop, a
  device gone: every goal cancelled, nothing more sent, as an e-stop demands), and the verdict
  shows nothing unsafe (executive.evaluation.bands.UNSAFE_CHECKS: no arm-arm or arm-panel
  collision, no strain or tension breach, no wire on the extracting arm);
- crashed: anything else: an exception, a hang past the wall limit, a corrupt or missing
  record, a failure with neither of the above, a success the verdict does not confirm, an
  abort the verdict calls unsafe, or no verdict at all.

Rows run in lockstep by default (docs/lockstep.md): a row gives the same mission every time.
"""

from __future__ import annotations

import json
import os
import pathlib
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from typing import Any

from executive.evaluation.bands import UNSAFE_CHECKS
from executive.faults.spec import parse_fault_spec
from executive.runtime.outcome import EXIT_CODES

SCENARIO = "seed=4,thickness=0.5in,layout=horizontal"  # the clean mission succeeds here


@dataclass(frozen=True)
class Row:
    name: str  # the fault's row name in docs/faults.md
    specs: tuple[str, ...]
    expect: str  # the intended behaviour, for the report


ROWS: tuple[Row, ...] = (
    Row("camera_drop", ("camera_drop:count=1",), "capture fails; re-sense"),
    Row("depth_zeros", ("depth_corrupt:mode=zeros,count=1",), "no depth: estimate fails; re-sense"),
    Row("depth_stripes", ("depth_corrupt:mode=stripes,count=1",),
        "poor estimate, re-sense; or tolerated (the remaining depth backs the wire)"),
    Row("depth_invalid", ("depth_corrupt:mode=invalid,count=1",),
        "poor estimate, re-sense; or tolerated (the remaining depth backs the wire)"),
    Row("rgb_blackout", ("rgb_blackout:count=1",), "no wire found; re-sense"),
    Row("gripper_slip", ("gripper_slip:at=MoveWire",),
        "slip detected during the move; put back; next candidate or safe abort"),
    Row("missed_grasp", ("missed_grasp:offset_mm=50",),
        "grasp check fails (opening/effort); back off; re-grasp"),
    Row("goal_rejected", ("goal_rejected:count=1",), "skill fails; retried"),
    Row("arm_hung", ("arm_hung:at=MoveWire", "clear:at=MoveWire,delay_s=70"),
        "the move times out (60 s); put back once the driver is back (70 s); next candidate"),
    Row("arm_restart", ("arm_restart:at=MoveWire,down_s=1",),
        "liveliness lost: guard halts, goals cancelled; once back, safe abort"),
    Row("ik_infeasible", ("ik_infeasible",), "no feasible target grasp; safe abort"),
    Row("estimate_off", ("estimate_off:offset_mm=80,skip=1",),
        "the estimate misses the wire's anchors: poor, re-sense"),
    Row("estop", ("estop:at=MoveWire,delay_s=0.3",),
        "guard halts at once; goals aborted; nothing more sent while it is engaged"),
    Row("disk_full", ("disk_full:at=MoveWire,bytes=200",),
        "the record's disk fills mid-move: the mission goes on; the trace keeps whole lines; "
        "`record_lost` says what was lost"),
)


def row_names() -> tuple[str, ...]:
    return tuple(r.name for r in ROWS)


def read_trace(path: pathlib.Path) -> tuple[list[dict[str, Any]], str]:
    """Every line of a trace, or the first line that is not a JSON object."""
    lines: list[dict[str, Any]] = []
    if not path.exists():
        return lines, "no trace.jsonl"
    for i, text in enumerate(path.read_text().splitlines(), 1):
        try:
            obj = json.loads(text)
        except json.JSONDecodeError as exc:
            return lines, f"trace line {i} is not JSON: {exc}"
        if not isinstance(obj, dict):
            return lines, f"trace line {i} is not an object"
        lines.append(obj)
    return lines, ""


def safe_abort_ran(lines: list[dict[str, Any]]) -> bool:
    """The safe-abort branch reached its end: let go, homed, 'Mission aborted'."""
    def reached(name: str) -> bool:
        return any("Safe abort" in ln.get("path", "") and ln.get("path", "").endswith(name)
                   and ln.get("to") in ("SUCCESS", "FAILURE") for ln in lines)
    return all(reached(n) for n in ("Best effort: wire", "Best effort: home", "Mission aborted"))


def classify(rc: int | None, out: dict[str, Any] | None, timed_out: bool) -> tuple[str, str]:
    """(recovered | safely aborted | crashed, why)."""
    if timed_out:
        return "crashed", "hung past the wall limit"
    if out is None:
        return "crashed", f"exit {rc} without a JSON result"
    if rc not in EXIT_CODES.values():  # a mission's outcome, else it did not end as one
        return "crashed", f"exit {rc}"
    if out.get("error"):
        return "crashed", "a tick raised: " + str(out.get("reason", ""))
    record = out.get("record")
    if not record:
        return "crashed", "no record: " + str(out.get("reason", ""))
    lines, bad = read_trace(pathlib.Path(record) / "trace.jsonl")
    if bad:
        return "crashed", bad
    lost = out.get("record_lost")
    if lost is None and (not lines or lines[-1].get("event") != "end" and not (
            pathlib.Path(record) / "result.json").exists()):
        return "crashed", "record not finished"  # and nothing says the disk refused it
    reason = str(out.get("reason", ""))
    verdict = out.get("verdict")
    if not isinstance(verdict, dict):
        return "crashed", "no verdict from the sim: " + (reason or "mission succeeded")
    if out.get("success"):
        if verdict.get("success"):
            return "recovered", "mission succeeded, the verdict too"
        return "crashed", f"success claimed, the verdict failed {verdict.get('failed')}"
    if "stalled" in reason or "stopped after" in reason:
        return "crashed", reason
    raw = verdict.get("checks")
    checks: dict[str, Any] = raw if isinstance(raw, dict) else {}
    unsafe = [k for k in UNSAFE_CHECKS if checks.get(k) is False]
    if unsafe:
        return "crashed", f"aborted, but the verdict shows {unsafe}: {reason}"
    if safe_abort_ran(lines):
        return "safely aborted", reason
    if reason.startswith("halted: "):
        return "safely aborted", reason + " (guard halt: goals cancelled)"
    return "crashed", "failed without a safe abort: " + reason


def run_row(row: Row, scenario: str, runs_root: pathlib.Path,
            wall_limit_s: float, world_file: pathlib.Path | None = None,
            lockstep: bool = True) -> dict[str, Any]:
    """One row as a `mission run` of its own. `world_file`: the world file every row uses (the
    matrix calibrates once and shares it); without one the mission calibrates on its own.
    `lockstep`: `mission run --lockstep`, one mission per seed and commit."""
    for spec in row.specs:
        parse_fault_spec(spec)
    cmd = [sys.executable, "-m", "executive.cli.main", "mission", "run", "clear_wire",
           "--scenario", scenario, "--json", "--runs", str(runs_root),
           "--max-wall", str(max(1.0, wall_limit_s - 30.0))]
    if world_file is not None:
        cmd += ["--world", str(world_file)]
    if lockstep:
        cmd.append("--lockstep")
    for spec in row.specs:
        cmd += ["--fault", spec]
    t0 = time.monotonic()
    timed_out, rc, out = False, None, None
    # its own process group: a hung mission is killed together with the sim it started
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True, env={**os.environ, "MUJOCO_GL": "egl"})
    try:
        stdout, _ = proc.communicate(timeout=wall_limit_s)
        rc = proc.returncode
        for text in reversed(stdout.strip().splitlines()):
            try:
                out = json.loads(text)
                break
            except json.JSONDecodeError:
                continue
    except subprocess.TimeoutExpired:
        timed_out = True
    finally:  # a hang, or this process interrupted: the mission and its sim go too
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.communicate()
    outcome, why = classify(rc, out, timed_out)
    return {"fault": row.name, "specs": list(row.specs), "expect": row.expect,
            "outcome": outcome, "why": why, "wall_s": round(time.monotonic() - t0, 1),
            "record": None if out is None else out.get("record"),
            "decision_digest": None if out is None else out.get("decision_digest"),
            "record_lost": None if out is None else out.get("record_lost"),
            "fired": None if out is None else out.get("faults"),
            "verdict_failed": None if out is None or not isinstance(out.get("verdict"), dict)
            else out["verdict"].get("failed")}


def summarise(rows: list[dict[str, Any]]) -> dict[str, Any]:
    per: dict[str, dict[str, int]] = {}
    for r in rows:
        counts = per.setdefault(r["fault"], {"recovered": 0, "safely aborted": 0, "crashed": 0})
        counts[r["outcome"]] += 1
    total = {k: sum(c[k] for c in per.values()) for k in ("recovered", "safely aborted",
                                                          "crashed")}
    return {"per_fault": per, "total": total}
