"""go_home: the given arms (both by default), one after the other, back to the home pose: the
pose they started the mission in, unless the mission parameters name one. One at a time, so each
plan sees the other arm where it really is."""

from __future__ import annotations

from collections.abc import Sequence

from devices.interfaces import SIDES, Side
from skills.arm_ops import compute, joints, motion_scene, run_plan
from skills.base import Skill, StepFailed, StepFn
from skills.blackboard import BB, ESTIMATE, HELD_WIRE, PLAN, RELEASED, wire_holder
from skills.context import SkillContext
from skills.services import PlannedMotion


class GoHome(Skill):
    def __init__(self, ctx: SkillContext, sides: tuple[Side, ...] = SIDES,
                 name: str | None = None) -> None:
        super().__init__(name or f"Go home ({'+'.join(sides)})", ctx)
        self.sides = sides
        self.bb = BB(self, reads=(ESTIMATE, PLAN, HELD_WIRE, RELEASED))

    def steps(self) -> Sequence[tuple[str, StepFn]]:
        if not self.ctx.home_q:
            raise StepFailed("no home pose: the arms' start pose was never read")
        steps: list[tuple[str, StepFn]] = []
        for side in self.sides:
            steps += [(f"plan {side}", lambda s=side: compute(self.ctx, f"plan {s} home",
                                                              self._plan, s)),
                      (f"home {side}", lambda s=side: run_plan(self.ctx, s,
                                                               self.results[f"plan {s}"],
                                                               "home"))]
        return steps

    def _plan(self, side: Side) -> PlannedMotion:
        return self.ctx.services.motion.joint_move(
            side, joints(self.ctx), self.ctx.home_q[side], motion_scene(self.ctx, self.bb),
            holding_wire=wire_holder(self.bb))
