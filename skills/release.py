"""release: take the held wire back part of its move, then open the gripper of the arm holding
it; a release that knows no move (nothing to take back) backs off along the tool's approach axis
instead (each best effort: once the fingers are open the wire is released; a move that cannot
be planned or stops short is only reported).
`sides` given explicitly (safe abort) opens those grippers whatever they hold, except, with
`keep_extracted`, the arm holding a part it has already extracted: the part is out of its
socket, and dropping it in the rack would undo the job.

Why the wire goes back first (`unload`): released where the move left it, the wire springs back
against one finger, and whatever move then takes the fingers off it drags it by friction along
nearly taut spans: that was the highest tension of whole missions. Taken back part of its move
(toward its rest) the wire stops pressing on the finger; all the way back (the joints it was
grasped with) is in collision with the other arm, which then holds the part where the wire arm
was. After a take-back that was made there is no back-off: the fingers leave the wire on the way
home, and a back-off there pulled the wire harder than none. A take-back that could not be made
leaves the wire pressing on a finger, and the back-off comes first. docs/decisions.md
("Release") has the measurements."""

from __future__ import annotations

import functools
from collections.abc import Mapping, Sequence

import numpy as np

from devices.client.interfaces import SIDES, Side
from models.geometry.scene import Scene
from skills.arm_ops import arm_state, compute, gripper, joints, motion_scene, run_plan
from skills.base import Skill, StepFailed, StepFn
from skills.blackboard import (
    BB,
    ESTIMATE,
    EXTRACTED,
    FRAME,
    GRASP_POSES,
    HELD_WIRE,
    PLAN,
    RELEASED,
    ReleasedWire,
    wire_holder,
)
from skills.context import SkillContext
from skills.ops import AllOp, BestEffortOp, DoneOp, NearGoalOp, Op
from skills.services import PlannedMotion
from skills.yield_wire import WireYield

APPROACH_AXIS_TOOL = np.array([1.0, 0.0, 0.0])  # the ViperX gripper approaches along +x_tool


# the take-back is tried whole, then half as far: a wire released where the move left it
# springs against a finger, and the back-off then drags it (docs/decisions.md, "Release")
UNLOAD_FRACTIONS = (1.0, 0.5)
# the back-off, where it passes too near the other arm, is tried shorter: the fingers need only
# leave the wire (docs/decisions.md, "Yield before the park")
BACK_OFF_FRACTIONS = (1.0, 0.6, 0.35)


class Release(Skill):
    def __init__(self, ctx: SkillContext, sides: tuple[Side, ...] | None = None,
                 name: str | None = None, back_off: bool = True, unload: bool = True,
                 keep_extracted: bool = False) -> None:
        label = "wire arm" if sides is None else "+".join(sides)
        super().__init__(name or f"Release ({label})", ctx)
        self.sides = sides
        self.back_off = back_off
        self.unload = unload and sides is None  # only the wire arm's release knows the move
        self.keep_extracted = keep_extracted
        self.bb = BB(self, reads=(HELD_WIRE, RELEASED, ESTIMATE, PLAN, GRASP_POSES, EXTRACTED,
                                  FRAME), writes=(RELEASED,))
        self._released: tuple[Side, ...] = ()
        self._yield: WireYield | None = None

    def steps(self) -> Sequence[tuple[str, StepFn]]:
        if self.sides is None:
            holder = wire_holder(self.bb)
            self._released = () if holder is None else (holder,)
        else:
            extracted = self.bb.get(EXTRACTED) if self.keep_extracted else None
            kept = None if extracted is None or not extracted.extracted else extracted.side
            self._released = tuple(s for s in SIDES if s in self.sides and s != kept)
        if not self._released:
            return [("nothing held", DoneOp)]
        force = self.ctx.params.gripper_force_N
        steps: list[tuple[str, StepFn]] = []
        poses = self.bb.get(GRASP_POSES) if self.unload else None
        holder = self._released[0] if len(self._released) == 1 else None
        if poses is not None and holder is not None:
            move = np.asarray(poses.move_vector_m, dtype=float)
            norm = float(np.linalg.norm(move))
            if norm > 1e-6:
                back = -move * min(1.0, self.ctx.params.unload_m / norm)
                steps += [("plan unload", functools.partial(self._plan_unload_op, holder, back)),
                          ("unload", functools.partial(self._unload_op, holder))]
        steps.append(("open", lambda: AllOp([gripper(self.ctx, s, "open", force)
                                             for s in self._released])))
        self._yield = None
        if self.sides is None and holder is not None and self.ctx.params.yield_steps > 0:
            wy = self._yield = WireYield(self.ctx, holder,
                                         lambda: motion_scene(self.ctx, self.bb))
            for i in range(self.ctx.params.yield_steps):
                steps += [(f"read {holder} {i}", wy.read_op),
                          (f"plan yield {holder} {i}", wy.plan_op),
                          (f"yield {holder} {i}",
                           functools.partial(self._yield_op, f"plan yield {holder} {i}"))]
            steps.append((f"read {holder} {self.ctx.params.yield_steps}", wy.read_op))
        if self.back_off:
            for side in self._released:
                steps += [(f"plan back off {side}", functools.partial(self._plan_op, side)),
                          (f"back off {side}", functools.partial(self._back_off_op, side))]
        return steps

    def _yield_op(self, plan_step: str) -> Op:
        if self._yield is None:
            return DoneOp()
        return self._yield.move_op(self.results.get(plan_step))

    def _plan_unload_op(self, side: Side, back_m: np.ndarray) -> Op:
        return compute(self.ctx, "plan unload", self._plan_unload, side, back_m)

    def _plan_unload(self, side: Side, back_m: np.ndarray) -> object:
        """A straight line of the tool by `back_m` (part of the wire move, reversed), holding
        the wire, as loose as the wire move's line (a few mm off it do not matter here; at the
        2 mm of a grasp approach it failed next to the other arm)."""
        motion = self.ctx.services.motion
        q = joints(self.ctx)
        T0 = np.array(motion.tool_pose(side, q), dtype=float)
        scene = motion_scene(self.ctx, self.bb)
        first = None
        for fraction in UNLOAD_FRACTIONS:
            T = T0.copy()
            T[:3, 3] += fraction * back_m
            plan = motion.line(side, q, T, scene, holding_wire=side,
                               max_deviation_m=self.ctx.params.unload_deviation_m)
            if plan.ok:
                return plan
            first = plan if first is None else first
        return first

    def _unload_op(self, side: Side) -> Op:
        return BestEffortOp(lambda: NearGoalOp(
            run_plan(self.ctx, side, self.results["plan unload"], "unload"),
            lambda: self._near(side, "plan unload")))

    def _no_back_off(self) -> str | None:
        """Why this release makes no back-off, or None. Every release backs off
        (MissionParams.release_back_off): the yield (skills.yield_wire) has taken the wire's
        push off the fingers first, and a back-off too near the other arm is tried shorter
        (BACK_OFF_FRACTIONS). A back-off that still cannot be planned is skipped (best effort),
        and the way home leaves the wire."""
        if not self.ctx.params.release_back_off:
            return "not made: release_back_off is off"
        return None

    def _plan_op(self, side: Side) -> Op:
        if self._no_back_off():
            return DoneOp()
        return compute(self.ctx, "plan back off", self._plan_back_off, side)

    def _back_off_op(self, side: Side) -> Op:
        why = self._no_back_off()
        if why:
            return DoneOp(why)
        return BestEffortOp(lambda: NearGoalOp(
            run_plan(self.ctx, side, self.results[f"plan back off {side}"], "back off"),
            lambda: self._near(side, f"plan back off {side}")))

    def _near(self, side: Side, step: str) -> bool:
        """The fingers may drag on the wire as they leave it (or the wire pull back as it is
        taken back): a move that stops within loaded_tolerance_rad of its goal is done."""
        q_goal = np.asarray(self.results[step].q_rad, dtype=float)[-1]
        q_now = np.asarray(arm_state(self.ctx, side).q_rad, dtype=float)
        return float(np.max(np.abs(q_now - q_goal))) <= self.ctx.params.loaded_tolerance_rad

    def _plan_back_off(self, side: Side) -> PlannedMotion:
        return back_off_line(self.ctx, side, joints(self.ctx), motion_scene(self.ctx, self.bb))

    def finish(self) -> None:
        held = self.bb.get(HELD_WIRE)
        if held is not None and held.side in self._released:
            frame = self.bb.get(FRAME)
            self.bb.set(RELEASED, ReleasedWire(grasp_id=held.grasp_id,
                                               frame_index=-1 if frame is None else frame.index))
        notes = [f"{k} {v}" for k, v in self.results.items()
                 if k.startswith(("back off", "unload")) and isinstance(v, str)]
        if self._yield is not None and self._yield.summary():
            notes.append(self._yield.summary())
        self.feedback_message = (f"released {', '.join(self._released) or 'nothing'}"
                                 + (f" ({'; '.join(notes)})" if notes else ""))


def back_off_line(ctx: SkillContext, side: Side, q: Mapping[Side, np.ndarray],
                  scene: Scene | None,
                  fractions: Sequence[float] = BACK_OFF_FRACTIONS) -> PlannedMotion:
    """A straight line of `side`'s tool retreat_m back along its approach axis, its open
    fingers allowed on the wire (they leave it on the way); where that line passes too near
    something (the other arm, holding the part out beside this one), the same line shorter:
    `fractions` of retreat_m in turn. The first failure when none can be planned."""
    motion = ctx.services.motion
    T0 = np.array(motion.tool_pose(side, q), dtype=float)
    first: PlannedMotion | None = None
    for fraction in fractions:
        T = T0.copy()
        T[:3, 3] -= fraction * ctx.params.retreat_m * (T[:3, :3] @ APPROACH_AXIS_TOOL)
        plan: PlannedMotion = motion.line(side, q, T, scene, holding_wire=side)
        if plan.ok:
            return plan
        first = plan if first is None else first
    if first is None:
        raise StepFailed("back off: no fraction of the retreat to try")
    return first
