"""move_wire: carry the held wire from the grasp pose to the post-grasp pose (along the chosen
push, as far as the planner predicts the grasp node moves), in a straight line, then check that
the gripper still holds it (slip shows as the fingers closing further)."""

from __future__ import annotations

from collections.abc import Sequence

from devices.interfaces import Side
from skills.arm_ops import check_grip, compute, joints, motion_scene, run_plan
from skills.base import Skill, StepFailed, StepFn
from skills.blackboard import BB, ESTIMATE, GRASP_POSES, HELD_WIRE, PLAN, RELEASED, wire_holder
from skills.context import SkillContext
from skills.ops import DoneOp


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
        motion, force = self.ctx.services.motion, self.ctx.params.gripper_force_N
        scene = motion_scene(self.ctx, self.bb)
        return [
            ("plan move", lambda: compute(self.ctx, "plan move", motion.move_wire, holder,
                                          joints(self.ctx), poses.grasp, scene)),
            ("move", lambda: run_plan(self.ctx, holder, self.results["plan move"], "move")),
            ("check", lambda: DoneOp(check_grip(self.ctx, holder, self.ctx.params.wire_check,
                                                force, "wire after the move (slip?)"))),
        ]
