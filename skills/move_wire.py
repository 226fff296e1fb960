"""move_wire: carry the held wire from the grasp pose to the post-grasp pose (along the chosen
push, as far as the planner predicts the grasp node moves), in a straight line, then check that
the gripper still holds it (slip shows as the fingers closing further). The wire pulls back on
the arm: a move that stops within MissionParams.loaded_tolerance_rad of its goal counts.

Slip is also watched *during* the move (SlipWatchOp): fingers closed past the grasp check's
minimum opening, or a squeeze under its effort floor for SLIP_HOLD_S of mission clock, stops
the move at once (the goal is cancelled) and fails the skill: the tree puts the wire back."""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from devices.interfaces import Side
from skills.allocate import with_move
from skills.arm_ops import arm_state, check_grip, compute, joints, motion_scene, run_plan
from skills.base import Skill, StepFailed, StepFn
from skills.blackboard import (
    BB,
    ESTIMATE,
    GRASP_POSES,
    HELD_WIRE,
    PLAN,
    RELEASED,
    wire_holder,
)
from skills.context import SkillContext
from skills.ops import DoneOp, NearGoalOp, Op, OpResult, OpStatus

SLIP_HOLD_S = 0.2  # [s] a low squeeze must last this long to count as slip (not a transient)


class SlipWatchOp(Op):
    """Runs `inner` (the move) while `problem()` is None; a problem that lasts `hold_s` of the
    mission clock cancels the move and fails the step, naming it."""

    def __init__(self, inner: Op, problem: Callable[[], str | None], clock: Callable[[], float],
                 hold_s: float = SLIP_HOLD_S) -> None:
        self.inner, self.problem, self.clock, self.hold_s = inner, problem, clock, hold_s
        self._since: float | None = None

    def poll(self) -> OpResult:
        result = self.inner.poll()
        if result.status is not OpStatus.RUNNING:
            return result
        what = self.problem()
        if what is None:
            self._since = None
            return result
        now = self.clock()
        self._since = now if self._since is None else self._since
        if now - self._since < self.hold_s:
            return result
        self.inner.cancel()
        return OpResult(OpStatus.FAILURE, f"slip during the move: {what}")

    def cancel(self) -> None:
        self.inner.cancel()


class MoveWire(Skill):
    def __init__(self, ctx: SkillContext, name: str = "Move wire") -> None:
        super().__init__(name, ctx)
        self.bb = BB(self, reads=(GRASP_POSES, HELD_WIRE, RELEASED, ESTIMATE, PLAN))

    def steps(self) -> Sequence[tuple[str, StepFn]]:
        side = wire_holder(self.bb)
        if side is None:
            raise StepFailed("no arm holds the wire")
        holder: Side = side
        poses = self.bb.require(GRASP_POSES)
        grasp = with_move(self.bb.require(HELD_WIRE).grasp, poses.grasp, poses.move_vector_m)
        motion, force = self.ctx.services.motion, self.ctx.params.gripper_force_N
        scene = motion_scene(self.ctx, self.bb)
        return [
            ("plan move", lambda: compute(self.ctx, "plan move", motion.move_wire, holder,
                                          joints(self.ctx), grasp, scene)),
            ("move", lambda: SlipWatchOp(
                NearGoalOp(run_plan(self.ctx, holder, self.results["plan move"], "move",
                                    self.ctx.params.wire_slowdown),
                           lambda: self._near(holder)),
                lambda: self._slipping(holder, force), self.ctx.clock)),
            ("check", lambda: DoneOp(check_grip(self.ctx, holder, self.ctx.params.wire_check,
                                                force, "wire after the move (slip?)"))),
        ]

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
