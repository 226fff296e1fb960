"""move_wire: carry the held wire from the grasp pose to the post-grasp pose (along the chosen
push, as far as the planner predicts the grasp node moves), in a straight line, then check that
the gripper still holds it (slip shows as the fingers closing further). The wire pulls back on
the arm: a move that stops within MissionParams.loaded_tolerance_rad of its goal counts.

Slip is also watched *during* the move (SlipWatchOp): fingers closed past the grasp check's
minimum opening, or a squeeze under its effort floor for SLIP_HOLD_S of mission clock, stops
the move at once (the goal is cancelled) and fails the skill: the tree puts the wire back.

The pull is watched too (PullStopOp): the force on the hand from the arm's joint efforts
(models.robot.hand_wrench). The skill's message gives it at the move's end and its peak ("done; pull
3.2 N at the end, 25.1 N peak while moving"). The estimate is a static one: while the arm
moves it also reads the arm's own dynamics, and near a singular pose it blows up (a move with
no contact read 165 N), so the peak is an upper bound. With MissionParams.max_pull_N set (it
is not by default), a pull above it for PULL_HOLD_S stops the move where it is and the step
succeeds: PathClear judges the wire seen there."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from devices.client.interfaces import Side
from models.planning.wire_grasp import WireGrasp
from models.planning.wire_move import with_move
from skills.arm_ops import (
    arm_state,
    check_grip,
    compute,
    joints,
    motion_scene,
    run_plan,
    starts_here,
)
from skills.base import Skill, StepFailed, StepFn
from skills.blackboard import (
    BB,
    ESTIMATE,
    GRASP_POSES,
    HELD_WIRE,
    MOTIONS,
    PLAN,
    RELEASED,
    wire_holder,
)
from skills.context import SkillContext
from skills.drag_watch import HoldTimer, PullFilter, hand_pull
from skills.ops import DoneOp, NearGoalOp, Op, OpResult, OpStatus

SLIP_HOLD_S = 0.2  # [s] a low squeeze must last this long to count as slip (not a transient)
PULL_HOLD_S = 0.1  # [s] a (filtered) pull above the limit must last this long to stop the move
PULL_WINDOW_S = 0.1  # [s] the pull is the median of the samples of this last stretch


class SlipWatchOp(Op):
    """Runs `inner` (the move) while `problem()` is None; a problem that lasts `hold_s` of the
    mission clock cancels the move and fails the step, naming it."""

    def __init__(self, inner: Op, problem: Callable[[], str | None], clock: Callable[[], float],
                 hold_s: float = SLIP_HOLD_S) -> None:
        self.inner, self.problem, self.clock = inner, problem, clock
        self._hold = HoldTimer(hold_s)

    def poll(self) -> OpResult:
        result = self.inner.poll()
        if result.status is not OpStatus.RUNNING:
            return result
        what = self.problem()
        if not self._hold.held(what is not None, self.clock()):
            return result
        self.inner.cancel()
        return OpResult(OpStatus.FAILURE, f"slip during the move: {what}")

    def cancel(self) -> None:
        self.inner.cancel()


class PullStopOp(Op):
    """Runs `inner` (a move holding the wire) until the pull [N] (`pull()`, the median of the
    samples of the last `window_s` of mission clock) stays above `limit_N` for `hold_s`: then
    the move is cancelled where it is and the op succeeds, naming the pull. The servos' torques
    ripple with their control updates (the rig low-passes them, as a servo's current sense
    does; unfiltered, a 0.25 in wire's move read 2 and 9 N on alternate samples); the median
    over a window takes out what is left. The peak of the filtered pull is kept (`peak_N`)
    and named in the result."""

    def __init__(self, inner: Op, pull: Callable[[], float], limit_N: float,
                 clock: Callable[[], float], hold_s: float = PULL_HOLD_S,
                 window_s: float = PULL_WINDOW_S) -> None:
        self.inner, self.pull, self.limit_N, self.clock = inner, pull, limit_N, clock
        self.peak_N = 0.0
        self.last_N = 0.0  # the filtered pull at the last poll (the move's end, once it ended)
        self._filter = PullFilter(window_s)
        self._hold = HoldTimer(hold_s)

    def poll(self) -> OpResult:
        result = self.inner.poll()
        now = self.clock()
        pull = self._filter.add(now, self.pull())
        self.peak_N = max(self.peak_N, pull)
        self.last_N = pull
        if result.status is not OpStatus.RUNNING:
            return OpResult(result.status, f"{result.message} (peak pull {self.peak_N:.1f} N)",
                            result.value)
        if not self._hold.held(pull > self.limit_N, now):
            return result
        self.inner.cancel()
        return OpResult(OpStatus.SUCCESS, f"stopped with the wire taut: pull {pull:.1f} N "
                                          f"(limit {self.limit_N:.1f} N)", PULL_STOPPED)

    def cancel(self) -> None:
        self.inner.cancel()


PULL_STOPPED = "pull stopped"  # the value of a move PullStopOp stopped


def _same_grasp(a: WireGrasp | None, b: WireGrasp) -> bool:
    """The same wire grasp (the object, or equal pre-grasp and grasp poses)."""
    if a is b:
        return True
    if a is None:
        return False
    return bool(np.array_equal(a.T_world_grasp, b.T_world_grasp)
                and np.array_equal(a.T_world_pregrasp, b.T_world_pregrasp))


class MoveWire(Skill):
    def __init__(self, ctx: SkillContext, name: str = "Move wire") -> None:
        super().__init__(name, ctx)
        self.bb = BB(self, reads=(GRASP_POSES, HELD_WIRE, RELEASED, ESTIMATE, PLAN, MOTIONS))
        self._pull_op: PullStopOp | None = None
        self.reused = False  # the last run executed Allocate's plan (not planned again)

    def steps(self) -> Sequence[tuple[str, StepFn]]:
        self._pull_op = None
        side = wire_holder(self.bb)
        if side is None:
            raise StepFailed("no arm holds the wire")
        holder: Side = side
        poses = self.bb.require(GRASP_POSES)
        grasp = with_move(self.bb.require(HELD_WIRE).grasp, poses.grasp, poses.move_vector_m)
        motion, force = self.ctx.services.motion, self.ctx.params.gripper_force_N
        scene = motion_scene(self.ctx, self.bb)
        return [
            ("plan move", lambda: self._planned(holder) or compute(
                self.ctx, "plan move", motion.move_wire, holder, joints(self.ctx), grasp,
                scene)),
            ("move", lambda: SlipWatchOp(
                self._pull_watched(holder, NearGoalOp(
                    run_plan(self.ctx, holder, self.results["plan move"], "move",
                             self.ctx.params.wire_slowdown),
                    lambda: self._near(holder))),
                lambda: self._slipping(holder, force), self.ctx.clock)),
            ("check", lambda: DoneOp(check_grip(self.ctx, holder, self.ctx.params.wire_check,
                                                force, "wire after the move (slip?)"))),
        ]

    def _planned(self, holder: Side) -> Op | None:
        """Allocate's move of the wire, while the arm holds the grasp it was planned from, both
        arms are where it starts and the wire is the estimate it was planned on; None: plan
        again."""
        self.reused = False
        motions, held, est = (self.bb.get(MOTIONS), self.bb.get(HELD_WIRE),
                              self.bb.get(ESTIMATE))
        if (motions is None or held is None or motions.wire_arm != holder
                or (est is not None and est.index != motions.estimate_index)
                or not _same_grasp(held.grasp, motions.grasp)
                or not starts_here(self.ctx, motions.q_grasped_rad)):
            return None
        self.reused = True
        return DoneOp(motions.carry)

    def _pull_watched(self, side: Side, move: Op) -> Op:
        pull = hand_pull(self.ctx, side)
        if pull is None:
            return move
        limit = self.ctx.params.max_pull_N
        self._pull_op = PullStopOp(move, pull, math.inf if limit is None else float(limit),
                                   self.ctx.clock)
        return self._pull_op

    def finish(self) -> None:
        watch = self._pull_op
        if watch is None:
            if self.reused:
                self.feedback_message = "done (executed Allocate's plan)"
            return
        if self.results.get("move") == PULL_STOPPED:
            self.feedback_message = (f"stopped with the wire taut (pull above "
                                     f"{watch.limit_N:.1f} N); peak pull {watch.peak_N:.1f} N")
        else:
            self.feedback_message = (f"done; pull {watch.last_N:.1f} N at the end, "
                                     f"{watch.peak_N:.1f} N peak while moving")
        if self.reused:
            self.feedback_message += " (executed Allocate's plan)"

    def _slipping(self, side: Side, force_N: float) -> str | None:
        state, check = arm_state(self.ctx, side), self.ctx.params.wire_check
        if state.gripper_opening_m < check.min_opening_m:
            return f"{side} fingers closed to {1e3 * state.gripper_opening_m:.1f} mm"
        if state.gripper_effort_N < check.min_effort_fraction * force_N:
            return (f"{side} squeeze {state.gripper_effort_N:.2f} N below "
                    f"{check.min_effort_fraction * force_N:.2f} N")
        return None

    def _near(self, side: Side) -> bool:
        q_goal = np.asarray(self.results["plan move"].q_rad, dtype=float)[-1]
        q_now = np.asarray(arm_state(self.ctx, side).q_rad, dtype=float)
        return float(np.max(np.abs(q_now - q_goal))) <= self.ctx.params.loaded_tolerance_rad
