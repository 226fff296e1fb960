"""Run one mission tree against a rig and keep its record: the function behind
`wireclear mission run`, the integration tests and the benchmark."""

from __future__ import annotations

import dataclasses
import pathlib
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, TextIO

import py_trees

from executive.runtime.motion_log import EstimateStamp, MotionLog
from executive.runtime.outcome import EXIT_CODES, Outcome, judge
from executive.runtime.record import MissionRecord, new_run_dir
from executive.runtime.tick import TickLoop, TickObserver
from skills.blackboard import reset_mission_keys
from skills.context import SkillContext
from trees import registry

GUARD_LEAVES = ("DeviceAlive", "NoEstop")
MARKERS = ("Failure", "Success", "WasHalted")  # leaves that only steer the tree


@dataclass(frozen=True)
class MissionResult:
    success: bool
    tree: str
    reason: str  # why it failed ("" on success)
    record: pathlib.Path
    wall_s: float
    sim_s: float
    ticks: int
    failures: tuple[dict[str, Any], ...]
    verdict: dict[str, Any] | None = None
    extra: dict[str, Any] = field(default_factory=dict)
    # executive.runtime.outcome: success | refused | aborted | failed, from the robot's own
    # sensing; `reason` says why in one line
    outcome: Outcome = "failed"
    decision_s: float | None = None  # wall [s], first estimate to first arm motion
    decision_cpu_s: float | None = None  # the executive's CPU time over the same span [s]

    @property
    def exit_code(self) -> int:
        return EXIT_CODES[self.outcome]

    def to_json(self) -> dict[str, Any]:
        out: dict[str, Any] = {"success": self.success, "outcome": self.outcome,
                               "tree": self.tree,
                               "reason": self.reason, "record": str(self.record),
                               "decision_s": None if self.decision_s is None
                               else round(self.decision_s, 3),
                               "decision_cpu_s": None if self.decision_cpu_s is None
                               else round(self.decision_cpu_s, 3),
                               "wall_s": round(self.wall_s, 3), "sim_s": round(self.sim_s, 3),
                               "ticks": self.ticks}
        if self.verdict is not None:
            out["verdict"] = self.verdict
        out.update(self.extra)
        return out


class LiveStatus:
    """Redraws the tree with statuses on a terminal, at most every `every_s` of wall time."""

    def __init__(self, out: TextIO = sys.stdout, every_s: float = 0.25) -> None:
        self.out = out
        self.every_s = every_s
        self._last = -1e9

    def on_tick(self, tick: int, root: py_trees.behaviour.Behaviour, sim_s: float,
                wall_s: float) -> None:
        if wall_s - self._last < self.every_s:
            return
        self._last = wall_s
        text = py_trees.display.unicode_tree(root, show_status=True)
        self.out.write(f"\x1b[H\x1b[2J tick {tick}  sim {sim_s:7.2f} s  wall {wall_s:6.2f} s\n")
        self.out.write(text + "\n")
        self.out.flush()


def failure_reason(failures: Sequence[dict[str, Any]], halted: str) -> str:
    if halted:
        return halted
    guard = [f for f in failures if f["kind"] in GUARD_LEAVES]
    if guard:
        return f"halted: {guard[-1]['message']}"
    leaves = [f for f in failures if f.get("leaf") and "Safe abort" not in f["path"]
              and f["kind"] not in MARKERS]
    if leaves:
        last = leaves[-1]
        return f"{last['path'].rsplit('/', 1)[-1]}: {last['message']}"
    return "mission failed"


def run_mission(tree: str, ctx: SkillContext, *, runs_root: pathlib.Path,
                scenario: str = "rig", header: dict[str, Any] | None = None,
                live: bool = False, period_s: float = 0.005,
                before_tick: Callable[[], None] | None = None,
                stall_timeout_s: float | None = 30.0, max_wall_s: float | None = 600.0,
                max_ticks: int | None = None,
                observers: Sequence[TickObserver] = (),
                wall_clock: Callable[[], float] = time.monotonic,
                cpu_clock: Callable[[], float] | None = time.process_time) -> MissionResult:
    """Build `tree` fresh, tick it to the end, write the record. The runtime reads only what a
    real rig gives; a sim's verdict is added afterwards by the evaluation side
    (executive.evaluation.verdict). The arms are reached through a MotionLog, so the outcome
    knows whether anything moved, and when."""
    reset_mission_keys()
    log = MotionLog(wall_clock, cpu_clock)
    ctx = dataclasses.replace(ctx, rig=log.wrap(ctx.rig), home_q={})
    ctx.capture_home()
    root = registry.build(tree, ctx)
    root.setup_with_descendants()
    run_dir = new_run_dir(runs_root, scenario)
    record = MissionRecord(run_dir, {"tree": tree, "scenario": scenario,
                                     "wall_clock_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ",
                                                                     time.gmtime()),
                                     **(header or {})})
    obs: list[TickObserver] = [record, EstimateStamp(log), *observers]
    if live:
        obs.append(LiveStatus())
    loop = TickLoop(root, ctx.clock, period_s=period_s, observers=obs, before_tick=before_tick,
                    stall_timeout_s=stall_timeout_s, max_wall_s=max_wall_s, max_ticks=max_ticks)
    outcome = loop.run()
    success = outcome.status == py_trees.common.Status.SUCCESS
    judged = judge(ctx, success, log.moved(),
                   "" if success else failure_reason(record.failures, outcome.halted))
    reason = judged.reason
    record.event("outcome", outcome=judged.outcome, reason=reason,
                 trajectory_goals=log.trajectories, gripper_goals=log.gripper_goals,
                 decision_s=log.decision_s())
    # the motion plans the mission asked for, by kind (a plan executed as planned counts once):
    # in the trace and in result.json. A motion service that does not count them has none.
    counts = getattr(ctx.services.motion, "plan_counts", None)
    extra: dict[str, Any] = {}
    if isinstance(counts, dict):
        plans = {**counts, "total": sum(counts.values())}
        record.event("motion_plans", **plans)
        extra["motion_plans"] = plans
    result = MissionResult(success=success, tree=tree, reason=reason, record=run_dir,
                           wall_s=outcome.wall_s, sim_s=outcome.sim_s, ticks=outcome.ticks,
                           failures=tuple(record.failures), extra=extra,
                           outcome=judged.outcome, decision_s=log.decision_s(),
                           decision_cpu_s=log.decision_cpu_s())
    payload = result.to_json()
    payload["failures"] = list(record.failures)
    if outcome.error:
        payload["error"] = outcome.error
    record.finish(payload)
    return result
