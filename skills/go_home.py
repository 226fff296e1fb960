"""go_home: both arms (or the given ones) back to the home pose at once: the pose they started
the mission in, unless the mission parameters name one."""

from __future__ import annotations

from collections.abc import Sequence

from devices.interfaces import SIDES, Side
from skills.arm_ops import compute, joints, motion_scene, run_plan
from skills.base import Skill, StepFailed, StepFn
from skills.blackboard import BB, ESTIMATE, PLAN
from skills.context import SkillContext
from skills.ops import AllOp, Op


class GoHome(Skill):
    def __init__(self, ctx: SkillContext, sides: tuple[Side, ...] = SIDES,
                 name: str | None = None) -> None:
        super().__init__(name or f"Go home ({'+'.join(sides)})", ctx)
        self.sides = sides
        self.bb = BB(self, reads=(ESTIMATE, PLAN))

    def steps(self) -> Sequence[tuple[str, StepFn]]:
        if not self.ctx.home_q:
            raise StepFailed("no home pose: the arms' start pose was never read")
        return [("plan home", lambda: compute(self.ctx, "plan home", self._plan)),
                ("home", self._send)]

    def _plan(self) -> dict[Side, object]:
        q = joints(self.ctx)
        scene = motion_scene(self.ctx, self.bb)
        motion = self.ctx.services.motion
        return {s: motion.to_joints(s, self.ctx.home_q[s], q, scene) for s in self.sides}

    def _send(self) -> Op:
        plans = self.results["plan home"]
        return AllOp([run_plan(self.ctx, s, plans[s], "home") for s in self.sides])
