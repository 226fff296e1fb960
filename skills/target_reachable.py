"""target_reachable: after a move, is the target reachable past a wire seen just inside its path?

`Path clear?` judges the wire in the target plane against the target and a 0.12 x 0.06 m
rectangle for the gripper (the thesis's test). The gripper is a cross, not a rectangle: its
body is 0.045 m thick, its open fingers 0.024 m, so a wire crossing a corner of the rectangle
can leave the arm's whole path free. After a move that leaves the wire seen no more than
`MissionParams.near_miss_m` inside, this leaf asks the motion planner for the target arm's
grasp, approach and extraction (with the target carried) against the wire as seen, in 3D with
the arm's own shapes, kept `models.motion.planner.WIRE_MARGIN_M` (10 mm) from the wire: feasible,
the
path is clear for that arm. A completed estimate (a stretch hidden by the gripper, bridged by a
straight line) is checked together with the planner's prediction of the moved wire, both as
obstacles.

Measured on the f9f6f42 run: in the 4 failed missions whose moves left the wire seen blocked,
8 moves had left it 4 - 12 mm inside; the 2978c73 run passed 4 such wires (4 - 8 mm inside),
and all 4 missions succeeded by the rig's verdict.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from skills.arm_ops import compute, joints, motion_scene
from skills.base import Skill, StepFailed, StepFn
from skills.blackboard import (
    BB,
    CANDIDATE,
    ESTIMATE,
    GRASP_POSES,
    HELD_WIRE,
    PLAN,
    RELEASED,
    wire_holder,
)
from skills.context import SkillContext, other_side
from skills.ops import Op
from skills.path_clear import moved_prediction


class TargetReachable(Skill):
    def __init__(self, ctx: SkillContext, name: str = "Target reachable past the wire?") -> None:
        super().__init__(name, ctx)
        self.bb = BB(self, reads=(ESTIMATE, PLAN, CANDIDATE, GRASP_POSES, HELD_WIRE, RELEASED))
        self.clearance_m = float("nan")

    def steps(self) -> Sequence[tuple[str, StepFn]]:
        return [("plan", self._plan)]

    def _plan(self) -> Op:
        ctx, p = self.ctx, self.ctx.params
        if ctx.services.clearance is None:
            raise StepFailed("no clearance service: cannot tell how far inside the wire is")
        holder = wire_holder(self.bb)
        if holder is None:
            raise StepFailed("no arm holds the wire")
        est = self.bb.require(ESTIMATE)
        scene = motion_scene(ctx, self.bb)  # the world model with this estimate
        self.clearance_m = float(ctx.services.clearance(scene))
        if self.clearance_m < -p.near_miss_m:
            raise StepFailed(f"the wire is {-1e3 * self.clearance_m:.0f} mm inside the path "
                             f"(looked past only within {1e3 * p.near_miss_m:.0f} mm)")
        wire: Any = np.asarray(est.nodes, dtype=float)
        if est.completed:
            predicted = moved_prediction(self.bb.get(PLAN), self.bb.get(CANDIDATE),
                                         self.bb.get(GRASP_POSES))
            if predicted is None:
                raise StepFailed("completed estimate and no prediction to check it with")
            wire = [wire, predicted]
        side = other_side(holder)
        return compute(ctx, "plan target grasp", ctx.services.motion.target_grasp, side,
                       joints(ctx), 0, scene, wire)

    def finish(self) -> None:
        choice = self.results["plan"]
        if choice is None:
            raise StepFailed("no feasible target grasp past the wire")
        self.feedback_message = (f"reachable: {choice.name} passes the wire seen "
                                 f"{-1e3 * self.clearance_m:.0f} mm inside the path")
