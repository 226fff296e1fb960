"""Run one mission tree against a rig and keep its record: the function behind
`wireclear mission run`, the integration tests and the benchmark."""

from __future__ import annotations

import dataclasses
import pathlib
import shutil
import sys
import time
from collections import deque
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, TextIO

import py_trees
from py_trees.common import Status

from executive.runtime.digest import DecisionLog
from executive.runtime.disk import RecordDisk
from executive.runtime.mcap_record import Sink, open_stream
from executive.runtime.motion_log import EstimateStamp, MotionLog
from executive.runtime.outcome import EXIT_CODES, Outcome, judge, parts_report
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
    """The tree's status as it ticks, on `out`. On a terminal: a few lines redrawn in place, at
    most every `every_s` of wall time (the clocks and the root's status, the running leaves with
    their messages, the last leaves that finished). Elsewhere (a pipe, a file): a plain log, one
    line per leaf that starts, succeeds or fails and one when the mission ends. A tick observer
    and a MissionRecord tap (it reads the trace's lines, so it says what the trace says)."""

    def __init__(self, out: TextIO | None = None, every_s: float = 0.25,
                 tty: bool | None = None, recent: int = 4, running: int = 4) -> None:
        self.out = out if out is not None else sys.stdout  # the one of the time, not of import
        self.every_s = every_s
        self.tty = self.out.isatty() if tty is None else tty
        self.running = running
        self._recent: deque[str] = deque(maxlen=recent)
        self._last = -1e9
        self._drawn = 0  # lines on the screen from the last redraw
        self._seen: tuple[int, py_trees.behaviour.Behaviour, float, float] | None = None

    def trace_line(self, line: Mapping[str, object]) -> None:
        if "tick" not in line:
            return
        path = str(line.get("path", ""))
        name, to = path.rsplit("/", 1)[-1], str(line.get("to", ""))
        message = str(line.get("message", ""))
        root = "/" not in path
        if not (line.get("leaf") or root) or to == "INVALID" or (root and to == "RUNNING"):
            return
        sim_s = line.get("sim_s")
        at = f"{sim_s:8.2f} s" if isinstance(sim_s, int | float) else "         "
        if to in ("SUCCESS", "FAILURE"):
            self._recent.append(f"{name}: {to}" + (f" ({message})" if message else ""))
        if not self.tty:
            text = f"mission {to}" if root else f"{name:<30} {to:<8} {message}".rstrip()
            self.out.write(f"{at}  {text}\n")
            self.out.flush()

    def on_tick(self, tick: int, root: py_trees.behaviour.Behaviour, sim_s: float,
                wall_s: float) -> None:
        self._seen = (tick, root, sim_s, wall_s)
        if not self.tty or wall_s - self._last < self.every_s:
            return
        self._last = wall_s
        self._draw()

    def close(self) -> None:
        """The last state, drawn once more on a terminal (the summary prints below it)."""
        if self.tty and self._seen is not None:
            self._draw()

    def _draw(self) -> None:
        if self._seen is None:
            return
        tick, root, sim_s, wall_s = self._seen
        width = max(40, shutil.get_terminal_size((100, 24)).columns - 1)
        lines = [f"tick {tick}  sim {sim_s:7.2f} s  wall {wall_s:6.2f} s  {root.name}: "
                 f"{root.status.name}"]
        leaves = [n for n in root.iterate() if not n.children and n.status == Status.RUNNING]
        for node in leaves[:self.running]:
            lines.append(f"  > {_short_path(node)}" + (f": {node.feedback_message}"
                                                       if node.feedback_message else ""))
        if len(leaves) > self.running:
            lines.append(f"  > ... {len(leaves) - self.running} more running")
        lines += [f"  {text}" for text in self._recent]
        up = f"\x1b[{self._drawn}F" if self._drawn else ""
        self.out.write(up + "\x1b[J" + "".join(line[:width] + "\n" for line in lines))
        self.out.flush()
        self._drawn = len(lines)


def _short_path(node: py_trees.behaviour.Behaviour, keep: int = 3) -> str:
    """The last `keep` names on the way to `node` (the root's side elided)."""
    names: list[str] = []
    cur: py_trees.behaviour.Behaviour | None = node
    while cur is not None and len(names) < keep:
        names.append(cur.name)
        cur = cur.parent
    return ("... / " if cur is not None else "") + " / ".join(reversed(names))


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
                live: bool = False, live_server: Sink | None = None, period_s: float = 0.005,
                before_tick: Callable[[], None] | None = None,
                stall_timeout_s: float | None = 30.0, max_wall_s: float | None = 600.0,
                max_ticks: int | None = None,
                observers: Sequence[TickObserver] = (),
                wall_clock: Callable[[], float] = time.monotonic,
                cpu_clock: Callable[[], float] | None = time.process_time,
                sleep: Callable[[float], None] = time.sleep,
                disk: RecordDisk | None = None) -> MissionResult:
    """Build `tree` fresh, tick it to the end, write the record. The runtime reads only what a
    real rig gives; a sim's verdict is added afterwards by the evaluation side
    (executive.evaluation.verdict). The arms are reached through a MotionLog, so the outcome
    knows whether anything moved, and when. Beside the record (trace.jsonl, pictures,
    result.json) the mission writes mission.mcap (executive.runtime.mcap_record), and serves the
    same channels on `live_server` when one is given; `live` prints the tree's status as it
    ticks (LiveStatus). `sleep` runs between ticks: the wall clock's, or a lockstep rig's advance
    (executive.runtime.lockstep.LockstepPacer). `disk`: what the record writes through
    (executive.runtime.disk; the `disk_full` fault fills it); a full disk costs the record
    lines and files, never the mission, and `record_lost` says what."""
    reset_mission_keys()
    disk = disk or RecordDisk()
    log = MotionLog(wall_clock, cpu_clock)
    ctx = dataclasses.replace(ctx, rig=log.wrap(ctx.rig), home_q={})
    ctx.capture_home()
    root = registry.build(tree, ctx)
    root.setup_with_descendants()
    run_dir = new_run_dir(runs_root, scenario)
    start = {"tree": tree, "scenario": scenario,
             "wall_clock_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
             **(header or {})}
    stream = open_stream(run_dir, ctx.rig, ctx.clock, start, live_server,
                         disk=disk)  # never raises
    status = LiveStatus() if live else None
    try:
        record = MissionRecord(run_dir, start, taps=[stream.trace_line] + (
            [status.trace_line] if status is not None else []), disk=disk)
        log.listeners.append(stream.trajectory_sent)
        decisions = DecisionLog()
        log.goal_listeners.append(decisions.on_goal)
        obs: list[TickObserver] = [record, stream, EstimateStamp(log), decisions, *observers]
        if status is not None:
            obs.append(status)
        loop = TickLoop(root, ctx.clock, period_s=period_s, observers=obs,
                        before_tick=before_tick, stall_timeout_s=stall_timeout_s,
                        max_wall_s=max_wall_s, max_ticks=max_ticks, sleep=sleep)
        outcome = loop.run()
        success = outcome.status == py_trees.common.Status.SUCCESS
        judged = judge(ctx, success, log.moved(),
                       "" if success else failure_reason(record.failures, outcome.halted))
        reason = judged.reason
        decisions.outcome(judged.outcome, reason)
        decisions.write(run_dir, disk)
        record.event("outcome", outcome=judged.outcome, reason=reason,
                     trajectory_goals=log.trajectories, gripper_goals=log.gripper_goals,
                     decision_s=log.decision_s())
        # the motion plans the mission asked for, by kind (a plan executed as planned counts
        # once): in the trace and in result.json. A motion service that does not count them has
        # none.
        counts = getattr(ctx.services.motion, "plan_counts", None)
        extra: dict[str, Any] = {"decision_digest": decisions.digest()}
        # a maintenance mission's parts, each with its outcome
        parts = parts_report(judged, record.failures, lambda own: failure_reason(own, ""))
        if parts is not None:
            record.event("parts", parts=parts)
            extra["parts"] = parts
        if isinstance(counts, dict):
            plans = {**counts, "total": sum(counts.values())}
            record.event("motion_plans", **plans)
            extra["motion_plans"] = plans
        lost = record.lost()
        if lost is not None:  # in --json too: result.json may be what the disk refused
            extra["record_lost"] = lost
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
    finally:
        if status is not None:
            status.close()
        stream.close()
