"""extract_target: pull the held target out along its grasp axis in a straight line, then check
it is still in the gripper."""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from devices.client.interfaces import Side
from skills.arm_ops import check_grip, compute, joints, motion_scene, run_plan
from skills.base import Skill, StepFn
from skills.blackboard import (
    BB,
    ESTIMATE,
    EXTRACTED,
    FRAME,
    HELD_TARGET,
    HELD_WIRE,
    PLAN,
    RELEASED,
    HeldTarget,
    wire_holder,
)
from skills.context import SkillContext
from skills.drag_watch import DragWatchOp, drag_report, drag_watched
from skills.ops import DoneOp, Op


class ExtractTarget(Skill):
    def __init__(self, ctx: SkillContext, name: str = "Extract target",
                 distance_m: float | None = None) -> None:
        super().__init__(name, ctx)
        self.distance_m = distance_m  # None: MissionParams.extract_m
        self._watches: list[DragWatchOp] = []
        self.bb = BB(self, reads=(HELD_TARGET, HELD_WIRE, RELEASED, ESTIMATE, PLAN, FRAME),
                     writes=(EXTRACTED,))

    def steps(self) -> Sequence[tuple[str, StepFn]]:
        held = self.bb.require(HELD_TARGET)
        side, force = held.side, self.ctx.params.target_force_N
        holder = wire_holder(self.bb)
        steps: list[tuple[str, StepFn]] = []
        if holder is not None:
            # the wire slipped from the other hand (while this arm reached past it) would be
            # dragged by the part coming out, and the still hand would feel nothing of it
            wire_force = self.ctx.params.gripper_force_N
            steps.append(("wire held", lambda: DoneOp(check_grip(
                self.ctx, holder, self.ctx.params.wire_check, wire_force,
                "wire before the extraction (slipped?)"))))
        return steps + [
            ("plan extract", lambda: compute(self.ctx, "plan extract", self._plan, side)),
            ("extract", lambda: self._watched(lambda: run_plan(
                self.ctx, side, self.results["plan extract"], "extract"), f"{side} extraction")),
            ("check", lambda: DoneOp(check_grip(self.ctx, side, self.ctx.params.target_check,
                                                force, "target after extraction"))),
        ]

    def _watched(self, start: Callable[[], Op], what: str) -> Op:
        op = drag_watched(self.ctx, wire_holder(self.bb), start, what)
        self._watches = [op] if isinstance(op, DragWatchOp) else []
        return op

    def _plan(self, side: Side) -> object:
        motion = self.ctx.services.motion
        q = joints(self.ctx)
        T = np.array(motion.tool_pose(side, q), dtype=float)
        T[:3, 3] += self._distance() * self.ctx.rig.world_model.grasp_axis_world
        return motion.line(side, q, T, motion_scene(self.ctx, self.bb),
                           holding_wire=wire_holder(self.bb), grasping_target=side)

    def finish(self) -> None:
        held = self.bb.require(HELD_TARGET)
        frame = self.bb.get(FRAME)
        self.bb.set(EXTRACTED, HeldTarget(side=held.side, grasp_name=held.grasp_name,
                                          extracted=True,
                                          frame_index=-1 if frame is None else frame.index))
        self.feedback_message = (f"target out by {1e3 * self._distance():.0f} mm more"
                                 + drag_report(self._watches))

    def _distance(self) -> float:
        return self.ctx.params.extract_m if self.distance_m is None else self.distance_m
