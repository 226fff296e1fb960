"""go_home: the given arms (both by default), one after the other, back to the home pose: the
pose they started the mission in, unless the mission parameters name one. One at a time, so each
plan sees the other arm where it really is."""

from __future__ import annotations

import functools
from collections.abc import Sequence
from typing import Literal

from devices.interfaces import SIDES, Side
from skills.arm_ops import compute, joints, motion_scene, run_plan
from skills.base import Skill, StepFailed, StepFn
from skills.blackboard import BB, ESTIMATE, HELD_TARGET, HELD_WIRE, PLAN, RELEASED, wire_holder
from skills.context import SkillContext
from skills.ops import DoneOp, Op
from skills.services import PlannedMotion

Arms = Literal["both", "target", "wire"]


class GoHome(Skill):
    """`arms`: both, or the arm that took the target, or the one that last grasped the wire."""

    def __init__(self, ctx: SkillContext, arms: Arms = "both", name: str | None = None) -> None:
        super().__init__(name or f"Go home ({arms} arm{'s' if arms == 'both' else ''})", ctx)
        self.arms = arms
        self.bb = BB(self, reads=(ESTIMATE, PLAN, HELD_WIRE, RELEASED, HELD_TARGET))
        self.sides: tuple[Side, ...] = ()

    def _resolve(self) -> tuple[Side, ...]:
        if self.arms == "both":
            return SIDES
        if self.arms == "target":
            held = self.bb.get(HELD_TARGET)
            return () if held is None else (held.side,)
        wire = self.bb.get(HELD_WIRE)
        return () if wire is None else (wire.side,)

    def steps(self) -> Sequence[tuple[str, StepFn]]:
        if not self.ctx.home_q:
            raise StepFailed("no home pose: the arms' start pose was never read")
        self.sides = self._resolve()
        if not self.sides:
            return [("no such arm", DoneOp)]
        steps: list[tuple[str, StepFn]] = []
        for side in self.sides:
            steps += [(f"plan {side}", functools.partial(self._plan_op, side)),
                      (f"home {side}", functools.partial(self._home_op, side))]
        return steps

    def _plan_op(self, side: Side) -> Op:
        return compute(self.ctx, f"plan {side} home", self._plan, side)

    def _home_op(self, side: Side) -> Op:
        slow = self.ctx.params.carry_slowdown if self._carrying() == side else 1.0
        return run_plan(self.ctx, side, self.results[f"plan {side}"], "home", slow)

    def _carrying(self) -> Side | None:
        """The arm that carries the target home (not in a safe abort: the grippers are open)."""
        held = self.bb.get(HELD_TARGET)
        return held.side if held is not None and self.arms == "target" else None

    def _plan(self, side: Side) -> PlannedMotion:
        return self.ctx.services.motion.joint_move(
            side, joints(self.ctx), self.ctx.home_q[side], motion_scene(self.ctx, self.bb),
            holding_wire=wire_holder(self.bb), grasping_target=self._carrying())
