"""move_wire: carry the held wire from the grasp pose to the post-grasp pose (along the chosen
push, as far as the planner predicts the grasp node moves), in a straight line, then check that
the gripper still holds it (slip shows as the fingers closing further). The wire pulls back on
the arm: a move that stops within MissionParams.loaded_tolerance_rad of its goal counts."""

from __future__ import annotations

from collections.abc import Sequence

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
from skills.ops import DoneOp, NearGoalOp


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
            ("move", lambda: NearGoalOp(run_plan(self.ctx, holder, self.results["plan move"],
                                                 "move", self.ctx.params.wire_slowdown),
                                        lambda: self._near(holder))),
            ("check", lambda: DoneOp(check_grip(self.ctx, holder, self.ctx.params.wire_check,
                                                force, "wire after the move (slip?)"))),
        ]

    def _near(self, side: Side) -> bool:
        q_goal = np.asarray(self.results["plan move"].q_rad, dtype=float)[-1]
        q_now = np.asarray(arm_state(self.ctx, side).q_rad, dtype=float)
        return float(np.max(np.abs(q_now - q_goal))) <= self.ctx.params.loaded_tolerance_rad
