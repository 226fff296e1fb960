"""go_home: the given arms (both by default), one after the other, back to the home pose: the
pose they started the mission in, unless the mission parameters name one. One at a time, so each
plan sees the other arm where it really is.

`retreat_if_stuck`: the arm that let go of the wire may have its open fingers still around the
wire estimate, and a home move from there is refused (its start collides). It then first backs
off along its approach axis, its fingers allowed to touch the wire, pauses, and goes home
around the wire (one trajectory); a home move from the backed-off pose still refused at its
start (by the estimate's stretch the arm hid, bridged through the gripper) is planned with
that arm's wire contact allowed. A back-off that cannot be made (it would pass too near the
other arm, which holds the part out beside it) gives way to the move home with that contact
allowed: the fingers are open and leave the wire on the way, as after a take-back. The
mission looks at the released wire first
(trees.common.look_after_release), so both plan against where the wire is: a home move planned
on the stale estimate with that contact allowed dragged the wire. Without the retreat the arm
stays: in view before a retry (the next estimates are judged occluded) and in the rack after
the final park. docs/decisions.md ("Go home after a release") has the runs."""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np

from devices.client.interfaces import SIDES, Side
from skills.arm_ops import compute, joints, motion_scene, run_plan
from skills.base import Skill, StepFailed, StepFn
from skills.blackboard import (
    BB,
    ESTIMATE,
    EXTRACTED,
    HELD_TARGET,
    HELD_WIRE,
    PLAN,
    RELEASED,
    released_by,
    wire_holder,
)
from skills.context import SkillContext
from skills.drag_watch import DragWatchOp, hand_pull
from skills.ops import DoneOp, Op
from skills.release import back_off_line
from skills.services import PlannedMotion

Arms = Literal["both", "target", "wire"]
RETREAT_DWELL_S = 0.2  # [s] pause between the back-off and the move home


@dataclass(frozen=True)
class ChainedMotion:
    """Two planned motions of one arm, the second starting where the first ends."""

    t_s: np.ndarray
    q_rad: np.ndarray
    ok: bool
    reason: str


def chain(first: PlannedMotion, second: PlannedMotion, dwell_s: float) -> ChainedMotion:
    t1, q1 = np.asarray(first.t_s, dtype=float), np.asarray(first.q_rad, dtype=float)
    t2, q2 = np.asarray(second.t_s, dtype=float), np.asarray(second.q_rad, dtype=float)
    t2 = t2 - t2[0] + t1[-1] + dwell_s
    return ChainedMotion(np.concatenate([t1, t2]), np.vstack([q1, q2]), True, "")


class GoHome(Skill):
    """`arms`: both, or the arm that took the target, or the one that last grasped the wire."""

    def __init__(self, ctx: SkillContext, arms: Arms = "both", name: str | None = None,
                 retreat_if_stuck: bool = False, keep_extracted: bool = False) -> None:
        """`keep_extracted` (the safe abort): the arm holding a part it has extracted stays
        where it is, holding it out of the rack, as after a success; carried home, the part
        was blocked in 5 of 6 such aborts tried."""
        super().__init__(name or f"Go home ({arms} arm{'s' if arms == 'both' else ''})", ctx)
        self.arms = arms
        self.retreat_if_stuck = retreat_if_stuck
        self.keep_extracted = keep_extracted
        self.bb = BB(self, reads=(ESTIMATE, PLAN, HELD_WIRE, RELEASED, HELD_TARGET, EXTRACTED))
        self.sides: tuple[Side, ...] = ()
        self._watches: list[DragWatchOp] = []  # the moves home of the hand that let go

    def _resolve(self) -> tuple[Side, ...]:
        if self.arms == "both":
            out = self.bb.get(EXTRACTED) if self.keep_extracted else None
            kept = out.side if out is not None and out.extracted else None
            return tuple(s for s in SIDES if s != kept)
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
        self._watches = []
        for side in self.sides:
            steps += [(f"plan {side}", functools.partial(self._plan_op, side)),
                      (f"home {side}", functools.partial(self._home_op, side))]
        return steps

    def finish(self) -> None:
        self.feedback_message = "done" + "".join(
            f"; {w.what}: the hand's pull {w.baseline_N or 0.0:.1f} N at the start, "
            f"{w.peak_N:.1f} N peak" for w in self._watches)

    def _plan_op(self, side: Side) -> Op:
        return compute(self.ctx, f"plan {side} home", self._plan, side)

    def _home_op(self, side: Side) -> Op:
        released = released_by(self.bb) == side
        slow = (self.ctx.params.carry_slowdown if self._carrying() == side
                else self.ctx.params.released_slowdown if released else 1.0)
        move = run_plan(self.ctx, side, self.results[f"plan {side}"], "home", slow)
        if not released:
            return move
        pull = hand_pull(self.ctx, side)
        if pull is None:
            return move
        # the hand that let go of the wire: its open fingers leave the wire on the way
        watch = DragWatchOp(move, pull, math.inf, self.ctx.clock, f"{side} home")
        self._watches.append(watch)
        return watch

    def _carrying(self) -> Side | None:
        """The arm that carries the target home: after the short extraction, and in a safe
        abort after the extraction (the part is kept: skills.release keep_extracted); before
        it a safe abort opened the grippers."""
        held = self.bb.get(HELD_TARGET)
        if held is not None and self.arms == "target":
            return held.side
        out = self.bb.get(EXTRACTED)
        return out.side if out is not None and out.extracted and self.arms == "both" else None

    def _plan(self, side: Side) -> PlannedMotion:
        motion = self.ctx.services.motion
        q = joints(self.ctx)
        scene = motion_scene(self.ctx, self.bb)
        holder, carrying = wire_holder(self.bb), self._carrying()
        home = motion.joint_move(side, q, self.ctx.home_q[side], scene, holding_wire=holder,
                                 grasping_target=carrying)
        if home.ok or not self.retreat_if_stuck or released_by(self.bb) != side:
            return home
        back = back_off_line(self.ctx, side, q, scene)
        if not back.ok:
            # no back-off (it would pass too near the other arm, holding the part out beside
            # it): the fingers are open, and leave the wire on the way home, as after a
            # take-back (skills.release)
            direct = motion.joint_move(side, q, self.ctx.home_q[side], scene, holding_wire=side,
                                       grasping_target=carrying)
            return direct if direct.ok else _failed(
                home, f"back-off: {back.reason}; home touching the wire: {direct.reason}")
        q_back = {**q, side: np.asarray(back.q_rad, dtype=float)[-1]}
        rest = motion.joint_move(side, q_back, self.ctx.home_q[side], scene,
                                 holding_wire=holder, grasping_target=carrying)
        if not rest.ok and _starts_in_collision(rest):
            # backed off retreat_m, the open fingers have left the wire; what the arm still
            # touches is the stretch of the estimate it hid (bridged by the curve through it,
            # not seen): home with this arm's contact with the wire allowed
            rest = motion.joint_move(side, q_back, self.ctx.home_q[side], scene,
                                     holding_wire=side, grasping_target=carrying)
        if not rest.ok:
            return _failed(home, f"after the back-off: {rest.reason}")
        return chain(back, rest, RETREAT_DWELL_S)


def _starts_in_collision(plan: PlannedMotion) -> bool:
    return "start in collision" in str(plan.reason)


def _failed(home: PlannedMotion, why: str) -> ChainedMotion:
    """The home move's failure, with why the retreat did not help."""
    return ChainedMotion(np.asarray(home.t_s, dtype=float), np.asarray(home.q_rad, dtype=float),
                         False, f"{home.reason}; {why}")
