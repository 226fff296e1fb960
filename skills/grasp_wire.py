"""grasp_wire: open the gripper, go to the pre-grasp pose, approach the wire in a straight line
along the gripper's axis, close with a force limit, then check the grasp from the gripper's
opening and effort.

`role="primary"` uses the allocated wire arm, `role="swapped"` the other one (the tree's
swap-arms fallback). A failed attempt opens the gripper and backs off to the pre-grasp pose
before reporting FAILURE, so the next attempt starts from a safe pose.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Literal

from devices.client.interfaces import Side
from skills.arm_ops import (
    check_grip,
    compute,
    gripper,
    joints,
    motion_scene,
    run_plan,
    starts_here,
)
from skills.base import Skill, StepFn
from skills.blackboard import (
    ALLOCATION,
    BB,
    ESTIMATE,
    GRASP_POSES,
    HELD_WIRE,
    MOTIONS,
    PLAN,
    HeldWire,
)
from skills.context import SkillContext
from skills.ops import DoneOp, Op

Role = Literal["primary", "swapped"]


class GraspWire(Skill):
    def __init__(self, ctx: SkillContext, role: Role = "primary",
                 name: str | None = None) -> None:
        super().__init__(name or f"Grasp wire ({role} arm)", ctx)
        self.role = role
        self.bb = BB(self, reads=(ALLOCATION, GRASP_POSES, ESTIMATE, PLAN, HELD_WIRE, MOTIONS),
                     writes=(HELD_WIRE,))
        self.side: Side = "right"
        self.reused = False  # the last attempt executed Allocate's plan (not planned again)

    def steps(self) -> Sequence[tuple[str, StepFn]]:
        alloc = self.bb.require(ALLOCATION)
        self.side = alloc.wire_arm if self.role == "primary" else alloc.target_arm
        poses = self.bb.require(GRASP_POSES)
        motion, side = self.ctx.services.motion, self.side
        scene = motion_scene(self.ctx, self.bb)
        force = self.ctx.params.gripper_force_N
        return [
            ("plan", lambda: self._planned() or compute(
                self.ctx, "plan wire grasp", motion.wire_grasp_motion, side, joints(self.ctx),
                poses.grasp, scene)),
            ("open", lambda: gripper(self.ctx, side, "open", force)),
            ("to pre-grasp", lambda: run_plan(self.ctx, side, self.results["plan"][0],
                                              "to pre-grasp")),
            ("approach", lambda: run_plan(self.ctx, side, self.results["plan"][1],
                                          "approach")),
            ("close", lambda: gripper(self.ctx, side, "close", force)),
            ("check", lambda: DoneOp(check_grip(self.ctx, side, self.ctx.params.wire_check,
                                                force, "wire grasp"))),
        ]

    def _planned(self) -> Op | None:
        """Allocate's wire grasp motion for this arm, while both arms are where it starts and
        the wire is the estimate it was planned on; None: plan again."""
        self.reused = False
        motions, est = self.bb.get(MOTIONS), self.bb.get(ESTIMATE)
        if (motions is None or motions.wire_arm != self.side
                or (est is not None and est.index != motions.estimate_index)
                or not starts_here(self.ctx, motions.q_start_rad)):
            return None
        self.reused = True
        return DoneOp((motions.to_pregrasp, motions.approach, motions.grasp))

    def recovery(self) -> Sequence[tuple[str, StepFn]]:
        poses = self.bb.get(GRASP_POSES)
        side, motion = self.side, self.ctx.services.motion
        steps: list[tuple[str, StepFn]] = [
            ("open", lambda: gripper(self.ctx, side, "open", self.ctx.params.gripper_force_N))]
        if poses is not None and "to pre-grasp" in self.results:
            steps += [
                ("plan back off", lambda: compute(
                    self.ctx, "plan back off", motion.line, side, joints(self.ctx),
                    poses.T_world_pregrasp, None, holding_wire=side)),
                ("back off", lambda: run_plan(self.ctx, side, self.results["plan back off"],
                                              "back off")),
            ]
        return steps

    def finish(self) -> None:
        opening, effort = self.results["check"]
        previous = self.bb.get(HELD_WIRE)
        self.bb.set(HELD_WIRE, HeldWire(grasp_id=0 if previous is None else previous.grasp_id + 1,
                                        side=self.side, opening_m=opening, effort_N=effort,
                                        grasp=self.results["plan"][2]))
        self.feedback_message = (f"{self.side} holds the wire at {1e3 * opening:.1f} mm"
                                 + (" (executed Allocate's plan)" if self.reused else ""))
