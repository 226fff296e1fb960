"""target_reachable: after a move, is the target reachable past a wire seen just inside its path?

`Path clear?` judges the wire in the target plane against the target and a 0.12 x 0.06 m
rectangle for the gripper (the thesis's test). The gripper is a cross, not a rectangle: its
body is 0.045 m thick, its open fingers 0.024 m, so a wire crossing a corner of the rectangle
can leave the arm's whole path free. After a move that leaves the wire seen no more than
`MissionParams.near_miss_m` inside, this leaf asks the motion planner for the target arm's
grasp, approach and extraction (with the target carried) against the wire as seen, in 3D with
the arm's own shapes, kept `models.motion.planner.WIRE_MARGIN_M` (10 mm) from the wire:
feasible, the path is clear for that arm, and the grasp found goes on the blackboard
(`TARGET_WAY`) for GraspTarget to execute. A completed estimate (a stretch hidden by the
gripper, bridged by a straight line) is checked together with the planner's prediction of the
moved wire, both as obstacles. docs/decisions.md ("Near misses") has the runs behind it.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from devices.client.interfaces import Side
from skills.arm_ops import compute, joints
from skills.base import Skill, StepFailed, StepFn
from skills.blackboard import (
    BB,
    CANDIDATE,
    ESTIMATE,
    GRASP_POSES,
    HELD_WIRE,
    PLAN,
    RELEASED,
    TARGET_WAY,
    TargetWay,
    wire_holder,
)
from skills.context import SkillContext, other_side
from skills.ops import Op
from skills.path_clear import moved_prediction
from skills.services import WireNodes


class TargetReachable(Skill):
    def __init__(self, ctx: SkillContext, name: str = "Target reachable past the wire?") -> None:
        super().__init__(name, ctx)
        self.bb = BB(self, reads=(ESTIMATE, PLAN, CANDIDATE, GRASP_POSES, HELD_WIRE, RELEASED),
                     writes=(TARGET_WAY,))
        self.clearance_m = float("nan")
        self._side: Side = "left"
        self._estimate_index = -1
        self._q: dict[Side, npt.NDArray[np.float64]] = {}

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
        scene = ctx.wire_scene(est.nodes)  # the world model with this estimate
        self.clearance_m = float(ctx.services.clearance(scene))
        if self.clearance_m < -p.near_miss_m:
            raise StepFailed(f"the wire is {-1e3 * self.clearance_m:.0f} mm inside the path "
                             f"(looked past only within {1e3 * p.near_miss_m:.0f} mm)")
        seen = np.asarray(est.nodes, dtype=float)
        wire: WireNodes = seen
        if est.completed:
            predicted = moved_prediction(self.bb.get(PLAN), self.bb.get(CANDIDATE),
                                         self.bb.get(GRASP_POSES))
            if predicted is None:
                raise StepFailed("completed estimate and no prediction to check it with")
            wire = [seen, predicted]
        side = other_side(holder)
        self._side, self._estimate_index, self._q = side, int(est.index), joints(ctx)
        return compute(ctx, "plan target grasp", ctx.services.motion.target_grasp, side,
                       self._q, 0, scene, wire)

    def finish(self) -> None:
        choice = self.results["plan"]
        if choice is None:
            raise StepFailed("no feasible target grasp past the wire")
        self.bb.set(TARGET_WAY, TargetWay(side=self._side, estimate_index=self._estimate_index,
                                          q_start_rad=self._q, choice=choice))
        self.feedback_message = (f"reachable: {choice.name} passes the wire seen "
                                 f"{-1e3 * self.clearance_m:.0f} mm inside the path")
