"""One evaluation trial: a fresh sim process, one whole mission, the wire estimates scored
against the sim's ground truth, one JSON file written atomically.

Run in its own process (`python -m executive.evaluation.trial SPEC_JSON OUT_FILE RUNS_ROOT`) by
the evaluation runner, so every trial gets a fresh interpreter, a fresh sim on its own port and
no state left over from the one before. Captures and wire estimates are read from the mission's
blackboard by a tick observer (after a tick, never inside a behaviour): when a capture appears
the sim's ground truth is queried at once (within a tick of the capture; a wire still swinging
after a move would otherwise be compared with where it went later), and each estimate is scored
against the ground truth of the capture it came from.
"""

from __future__ import annotations

import json
import pathlib
import signal
import sys
import time
import traceback
from collections.abc import Iterable
from types import FrameType
from typing import Any

import numpy as np
import py_trees

from devices.client.interfaces import SimControl
from devices.rig.scenario_spec import parse_sensing
from executive.evaluation.classify import classify, trial_success, worst_error
from executive.evaluation.clearability import trial_clearability
from executive.evaluation.code import code_identity
from executive.evaluation.plan import TrialSpec
from executive.evaluation.verdict import sim_verdict, with_verdict
from executive.runtime import launch
from executive.runtime.assembly import MissionOptions, run_on_devices
from executive.runtime.calibration import calibrate_on_sim
from executive.runtime.record import write_json_atomic
from models.geometry.world import WorldModel
from models.units import INCH_M
from perception.calibration import pose_error
from perception.metrics import marker_truth, wire_errors
from skills.blackboard import ESTIMATE, FRAME, PLAN, WireEstimateEntry

LAUNCH_ATTEMPTS = 2
# a trial's mission is stopped after this much wall time (the runner kills the process at 900 s):
# as executive.runtime.mission's own default; a mission that passes over infeasible candidates
# spends 30-50 s of allocation on each, and the machine runs several trials at once
MISSION_WALL_CAP_S = 600.0


class EstimateWatcher:
    """Tick observer: every new wire estimate and plan on the blackboard, in order."""

    def __init__(self, sim: SimControl | None) -> None:
        self.sim = sim
        self.estimates: list[dict[str, Any]] = []
        self.planned_on: list[int] = []
        self.truth_by_frame: dict[int, dict[str, Any]] = {}
        self._seen_est: set[int] = set()
        self._last_plan: object = None

    def _truth(self) -> dict[str, Any]:
        if self.sim is None:  # not on a trial's devices: launch.connect(sim_control=True)
            return {"error": "no sim control: no ground truth"}
        try:
            return dict(self.sim.ground_truth())
        except Exception as exc:  # noqa: BLE001 - keep the trial; score what can be scored
            return {"error": f"{type(exc).__name__}: {exc}"}

    @staticmethod
    def _read(name: str) -> Any:
        store = py_trees.blackboard.Blackboard
        return store.get(name) if store.exists(name) else None

    def on_tick(self, tick: int, root: py_trees.behaviour.Behaviour, sim_s: float,
                wall_s: float) -> None:
        frame = self._read(FRAME.name)
        if frame is not None and int(frame.index) not in self.truth_by_frame:
            truth = self._truth()
            truth["capture_stamp_s"] = float(frame.stamp_s)
            self.truth_by_frame[int(frame.index)] = truth
        est = self._read(ESTIMATE.name)
        if est is not None and est.index not in self._seen_est:
            self._seen_est.add(est.index)
            self.estimates.append(self._score(est, sim_s))
        plan = self._read(PLAN.name)
        if plan is not None and plan is not self._last_plan:
            self._last_plan = plan
            self.planned_on.append(int(plan.estimate_index))

    def _score(self, est: WireEstimateEntry, sim_s: float) -> dict[str, Any]:
        nodes = np.asarray(est.nodes, dtype=float)
        out: dict[str, Any] = {"index": int(est.index), "frame_index": int(est.frame_index),
                               "good": bool(est.good), "quality": str(est.quality),
                               "confidence": float(est.confidence), "sim_s": sim_s,
                               "nodes_m": nodes.tolist()}
        timings = getattr(est.estimate, "timings_ms", None)
        if isinstance(timings, dict):
            out["timings_ms"] = {k: float(v) for k, v in timings.items()}
        gt = self.truth_by_frame.get(int(est.frame_index)) or self._truth()
        if "error" in gt:
            out["truth_error"] = gt["error"]
            return out
        rod = np.asarray(gt["rod_points_m"], dtype=float)
        markers = np.asarray(gt["marker_points_m"], dtype=float)
        out["truth_stamp_s"] = float(gt.get("stamp_s", float("nan")))
        out["capture_stamp_s"] = float(gt.get("capture_stamp_s", float("nan")))
        out["rod"] = wire_errors(nodes, rod).to_dict()
        out["markers"] = wire_errors(nodes, marker_truth(markers)).to_dict()
        return out


def stage_times(trace_path: pathlib.Path) -> dict[str, dict[str, float]]:
    """Wall and sim seconds per leaf kind (SenseWire, Estimate, Simulate, ...), summed over
    every run of that leaf, from the record's trace (RUNNING until the leaf's terminal)."""
    started: dict[str, tuple[str, float, float]] = {}
    totals: dict[str, dict[str, float]] = {}
    if not trace_path.is_file():
        return totals
    for line in trace_path.read_text().splitlines():
        try:
            ev = json.loads(line)
        except json.JSONDecodeError:
            continue
        if not ev.get("leaf") or "path" not in ev:
            continue
        path, kind = ev["path"], ev.get("kind", "?")
        if ev.get("to") == "RUNNING" and path not in started:
            started[path] = (kind, float(ev["wall_s"]), float(ev["sim_s"]))
        elif ev.get("to") in ("SUCCESS", "FAILURE", "INVALID") and path in started:
            k, w0, s0 = started.pop(path)
            t = totals.setdefault(k, {"wall_s": 0.0, "sim_s": 0.0, "runs": 0.0})
            t["wall_s"] += float(ev["wall_s"]) - w0
            t["sim_s"] += float(ev["sim_s"]) - s0
            t["runs"] += 1
    return {k: {kk: round(vv, 4) for kk, vv in v.items()} for k, v in totals.items()}


def _planned(watcher: EstimateWatcher) -> list[dict[str, Any]]:
    by_index = {e["index"]: e for e in watcher.estimates}
    idx: Iterable[int] = watcher.planned_on or ([watcher.estimates[-1]["index"]]
                                                if watcher.estimates else [])
    return [by_index[i] for i in dict.fromkeys(idx) if i in by_index]


def run_trial(spec: TrialSpec, runs_root: pathlib.Path, max_wall_s: float = MISSION_WALL_CAP_S
              ) -> dict[str, Any]:
    """The trial's JSON object (never raises for a mission or rig failure: `error` says)."""
    t0 = time.monotonic()
    lockstep = spec.clock == "lockstep"
    out: dict[str, Any] = {"spec": spec.to_dict(), "started_utc": time.strftime(
        "%Y-%m-%dT%H:%M:%SZ", time.gmtime())}
    world: WorldModel | None = None
    calibration: dict[str, Any] | None = None
    if "camera" in parse_sensing(spec.sensing):
        # the camera sits off its nominal pose: calibrate on a plate-carrying sim first, as a
        # user calibrates the rig before missions; the mission then runs on that pose
        try:
            t = time.monotonic()
            cal = calibrate_on_sim(spec.scenario_spec, lockstep=lockstep)
            calibration = cal.summary(time.monotonic() - t)
            if cal.error is None:
                world = cal.world
        except Exception as exc:  # noqa: BLE001 - recorded: the trial runs on the nominal pose
            calibration = {"error": f"{type(exc).__name__}: {exc}"}
        out["calibration"] = calibration
    sim_proc = None
    launch_s = 0.0
    for attempt in range(LAUNCH_ATTEMPTS):  # a port taken between choosing and binding
        try:
            t = time.monotonic()
            sim_proc = launch.start_sim(spec.scenario_spec, lockstep=lockstep)
            launch_s = time.monotonic() - t
            break
        except launch.LaunchError as exc:
            out["launch_error"] = f"attempt {attempt + 1}: {exc}"
    if sim_proc is None:
        out.update(harness_error=out.get("launch_error", "sim did not start"),
                   wall_s=round(time.monotonic() - t0, 3))
        return out
    try:
        devices = launch.connect(sim_proc.endpoint, sim_control=True,
                                 fetch_world=world is None, lockstep=lockstep)
        try:
            watcher = EstimateWatcher(devices.sim)
            result = run_on_devices(devices, MissionOptions(
                tree="clear_wire", scenario=spec.scenario_spec, runs_root=runs_root,
                method=spec.method, gate=spec.gate,
                header={"trial": spec.trial_id, "gate": spec.gate}, observers=(watcher,),
                max_wall_s=max_wall_s, world=world))
            result = with_verdict(result, sim_verdict(devices.sim, required=True))
            if world is not None and world.camera is not None and calibration is not None \
                    and devices.sim is not None:  # the evaluation side reads the truth
                truth = np.asarray(devices.sim.ground_truth()["T_world_rgb"], dtype=np.float64)
                dt_m, dr_rad = pose_error(world.camera.T_world_rgb, truth)
                calibration["error_vs_truth"] = {"translation_mm": round(1e3 * dt_m, 4),
                                                 "rotation_deg": round(float(np.degrees(dr_rad)),
                                                                       5)}
        finally:
            devices.close()
    except Exception as exc:  # noqa: BLE001 - a trial that cannot run is recorded, not fatal
        out.update(harness_error=f"{type(exc).__name__}: {exc}",
                   traceback=traceback.format_exc(limit=8),
                   wall_s=round(time.monotonic() - t0, 3))
        return out
    finally:
        sim_proc.stop()
    out["clearability"] = trial_clearability(out)
    out["code"] = code_identity()
    planned = _planned(watcher)
    err3 = [e["rod"]["mean_3d_in"] for e in planned if "rod" in e]
    success = trial_success(result.success, result.verdict)
    vision_err = err3[0] if err3 else None
    out.update({
        "success": success, "mission_success": bool(result.success),
        # `outcome` is the evaluation's class (success / vision / planning), `mission_outcome`
        # the mission's own (success / refused / aborted / failed)
        "outcome": classify(success, vision_err), "vision_error_3d_in": vision_err,
        "mission_outcome": result.outcome,
        "decision_s": None if result.decision_s is None else round(result.decision_s, 3),
        "decision_cpu_s": (None if result.decision_cpu_s is None
                           else round(result.decision_cpu_s, 3)),
        "worst_planned_error_3d_in": worst_error(err3),
        "reason": result.reason, "verdict": result.verdict, "record": str(result.record),
        "estimates": watcher.estimates, "planned_on": watcher.planned_on,
        "stages": stage_times(pathlib.Path(result.record) / "trace.jsonl"),
        "motion_plans": result.extra.get("motion_plans"),
        "decision_digest": result.extra.get("decision_digest"), "clock": spec.clock,
        "launch_s": round(launch_s, 3), "mission_wall_s": round(result.wall_s, 3),
        "sim_s": round(result.sim_s, 3), "ticks": result.ticks,
        "wall_s": round(time.monotonic() - t0, 3), "inch_m": INCH_M,
    })
    return out


def _terminate(signum: int, _frame: FrameType | None) -> None:
    raise SystemExit(128 + signum)


def main(argv: list[str]) -> int:
    """python -m executive.evaluation.trial SPEC_JSON OUT_FILE RUNS_ROOT [MAX_WALL_S]"""
    if len(argv) not in (3, 4):
        print(main.__doc__, file=sys.stderr)
        return 2
    signal.signal(signal.SIGTERM, _terminate)  # run the finally blocks: stop the sim
    spec = TrialSpec.from_dict(json.loads(argv[0]))
    max_wall = float(argv[3]) if len(argv) == 4 else MISSION_WALL_CAP_S
    obj = run_trial(spec, pathlib.Path(argv[2]), max_wall_s=max_wall)
    # indent 1: a trial holds every estimate's nodes, a number a line; NaN and Infinity are kept
    # (an unclearable scenario's route is inf long, and the summary compares it with a limit)
    write_json_atomic(pathlib.Path(argv[1]), obj, indent=1, allow_nan=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
