"""clearable: can any move of the wire clear the target's path, judged on the robot's own
estimate (models.planning.wire_clearability)? If even the shortest route around the target's
swept area (with the wire's ends pinned in their glands) needs more of the estimated wire than
the mission's refusal limit (`refuse_fraction`, above its taut limit), no grasp, push or pull
can clear it: FAILURE with the numbers, and
the mission refuses before any arm moves (trees.clear_wire). Where only a single grasp cannot
reach, it says so and lets the mission try what can.

The radius is perception's (the robust method measures it from the mask's width); without one,
the planning radius (the thickest rig wire), which can only overstate what is needed."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from models.planning.clearability import Clearability
from skills.arm_ops import compute
from skills.base import Skill, StepFailed, StepFn
from skills.blackboard import BB, CLEARABILITY, ESTIMATE, ClearabilityEntry, WireEstimateEntry
from skills.context import SkillContext
from skills.ops import DoneOp, Op

MIN_RADIUS_M = 0.001  # a measured radius below this is a failed measurement, not a wire


class Clearable(Skill):
    def __init__(self, ctx: SkillContext, name: str = "Clearable at all?") -> None:
        super().__init__(name, ctx)
        self.bb = BB(self, reads=(ESTIMATE,), writes=(CLEARABILITY,))

    def steps(self) -> Sequence[tuple[str, StepFn]]:
        return [("bound", self._bound)]

    def radius_m(self, est: WireEstimateEntry) -> float:
        planning = self.ctx.params.wire_radius_m
        seen = getattr(est.estimate, "radius_m", None)
        if seen is None or not np.isfinite(seen) or seen < MIN_RADIUS_M:
            return planning
        return float(min(seen, planning))

    def _bound(self) -> Op:
        fn = self.ctx.services.clearability
        if fn is None:
            return DoneOp()
        est = self.bb.require(ESTIMATE)
        radius = self.radius_m(est)
        length = float(est.estimate.length_m)
        if not (np.isfinite(length) and length > 0):
            raise StepFailed(f"estimate {est.index}: wire length {length!r} is not a length")
        return compute(self.ctx, "clearability", fn, self.ctx.wire_scene(est.nodes), est.nodes,
                       length, radius)

    def finish(self) -> None:
        bound: Clearability | None = self.results.get("bound")
        if bound is None:
            self.feedback_message = "not checked: no clearability service"
            return
        est = self.bb.require(ESTIMATE)
        limit = self.ctx.params.refuse_fraction
        taut = self.ctx.params.taut_fraction
        refused = bound.length_needed > limit
        numbers = (f"geodesic {1e3 * bound.geodesic_m:.0f} mm + {1e3 * bound.pin_loss_m:.0f} mm "
                   f"pinned at the glands, of {1e3 * bound.wire_length_m:.0f} mm seen")
        if refused:
            reason = (f"the wire needs {100 * bound.length_needed:.0f} % of its length to pass "
                      f"around the target's path ({numbers}); the limit is {100 * limit:.0f} %")
        elif bound.single_grasp_needed > taut:
            reason = (f"a single grasp needs {100 * bound.single_grasp_needed:.0f} % of the "
                      f"wire (taut limit {100 * taut:.0f} %), the shortest route "
                      f"{100 * bound.length_needed:.0f} %: trying what can")
        else:
            reason = (f"clearable: the shortest route needs {100 * bound.length_needed:.0f} %, "
                      f"a single grasp {100 * bound.single_grasp_needed:.0f} % of the wire "
                      f"(taut limit {100 * taut:.0f} %)")
        self.bb.set(CLEARABILITY, ClearabilityEntry(
            estimate_index=est.index, wire_length_m=bound.wire_length_m,
            radius_m=self.radius_m(est), length_needed=bound.length_needed,
            single_grasp_needed=bound.single_grasp_needed, refuse_fraction=limit,
            refused=refused, reason=reason))
        if refused:
            raise StepFailed(f"refused: {reason}")
        self.feedback_message = reason
