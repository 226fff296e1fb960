"""release: open the gripper of the arm holding the wire, then back off along the tool's approach
axis so the fingers leave the wire without dragging it (best effort: once the fingers are open
the wire is released; a back-off that cannot be planned or stops short is only reported).
`sides` given explicitly (safe abort) opens those grippers whatever they hold."""

from __future__ import annotations

import functools
from collections.abc import Sequence

import numpy as np

from devices.interfaces import SIDES, Side
from skills.arm_ops import arm_state, compute, gripper, joints, motion_scene, run_plan
from skills.base import Skill, StepFn
from skills.blackboard import BB, ESTIMATE, HELD_WIRE, PLAN, RELEASED, ReleasedWire, wire_holder
from skills.context import SkillContext
from skills.ops import AllOp, BestEffortOp, DoneOp, NearGoalOp, Op

APPROACH_AXIS_TOOL = np.array([1.0, 0.0, 0.0])  # the ViperX gripper approaches along +x_tool


class Release(Skill):
    def __init__(self, ctx: SkillContext, sides: tuple[Side, ...] | None = None,
                 name: str | None = None, back_off: bool = True) -> None:
        label = "wire arm" if sides is None else "+".join(sides)
        super().__init__(name or f"Release ({label})", ctx)
        self.sides = sides
        self.back_off = back_off
        self.bb = BB(self, reads=(HELD_WIRE, RELEASED, ESTIMATE, PLAN), writes=(RELEASED,))
        self._released: tuple[Side, ...] = ()

    def steps(self) -> Sequence[tuple[str, StepFn]]:
        if self.sides is None:
            holder = wire_holder(self.bb)
            self._released = () if holder is None else (holder,)
        else:
            self._released = tuple(s for s in SIDES if s in self.sides)
        if not self._released:
            return [("nothing held", DoneOp)]
        force = self.ctx.params.gripper_force_N
        steps: list[tuple[str, StepFn]] = [
            ("open", lambda: AllOp([gripper(self.ctx, s, "open", force)
                                    for s in self._released]))]
        if self.back_off:
            for side in self._released:
                steps += [(f"plan back off {side}", functools.partial(self._plan_op, side)),
                          (f"back off {side}", functools.partial(self._back_off_op, side))]
        return steps

    def _plan_op(self, side: Side) -> Op:
        return compute(self.ctx, "plan back off", self._plan_back_off, side)

    def _back_off_op(self, side: Side) -> Op:
        return BestEffortOp(lambda: NearGoalOp(
            run_plan(self.ctx, side, self.results[f"plan back off {side}"], "back off"),
            lambda: self._near(side)))

    def _near(self, side: Side) -> bool:
        """The fingers may drag on the wire as they leave it: a back-off that stops within
        loaded_tolerance_rad of its goal is done."""
        q_goal = np.asarray(self.results[f"plan back off {side}"].q_rad, dtype=float)[-1]
        q_now = np.asarray(arm_state(self.ctx, side).q_rad, dtype=float)
        return float(np.max(np.abs(q_now - q_goal))) <= self.ctx.params.loaded_tolerance_rad

    def _plan_back_off(self, side: Side) -> object:
        motion = self.ctx.services.motion
        q = joints(self.ctx)
        T = np.array(motion.tool_pose(side, q), dtype=float)
        T[:3, 3] -= self.ctx.params.retreat_m * (T[:3, :3] @ APPROACH_AXIS_TOOL)
        return motion.line(side, q, T, motion_scene(self.ctx, self.bb), holding_wire=side)

    def finish(self) -> None:
        held = self.bb.get(HELD_WIRE)
        if held is not None and held.side in self._released:
            self.bb.set(RELEASED, ReleasedWire(grasp_id=held.grasp_id))
        skipped = [str(v) for k, v in self.results.items()
                   if k.startswith("back off") and isinstance(v, str)]
        self.feedback_message = (f"released {', '.join(self._released) or 'nothing'}"
                                 + (f" (back off {'; '.join(skipped)})" if skipped else ""))
