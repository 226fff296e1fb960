"""yield_wire: after the wire hand opens, let the wire push it where the wire wants to go, so the
open fingers stop pressing on it before anything takes them away.

A wire released where a move left it springs back against a finger. A still hand reads that
force reliably from its joint efforts (models.robot.hand_wrench; a moving one does not), and the
force's direction is where the wire pushes the hand. Moving the tool a short straight line that
way, fingers allowed on the wire, takes the load off it; the hand reads again once still, and
yields again while the wire still pushes harder than `yield_pull_N`, at most `yield_steps`
times. Whatever moves the hand away from the wire afterwards (the back-off, the way home) then
starts from a wire at rest between open fingers instead of one bent around a finger: that bent
wire is what the park dragged past the tension limit (docs/decisions.md, "Yield before the
park").
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from typing import cast

import numpy as np
import numpy.typing as npt

from devices.client.interfaces import Side
from models.geometry.scene import Scene
from skills.arm_ops import compute, joints, run_plan
from skills.context import SkillContext
from skills.drag_watch import hand_force
from skills.ops import DoneOp, Op, OpResult, OpStatus
from skills.services import PlannedMotion

Vector = npt.NDArray[np.float64]
STILL_WAIT_S = 0.2  # [s, mission clock] the still hand's reading is taken after this
WINDOW_S = 0.1  # [s] the reading: the per-axis median of the samples of this last stretch


class StillForceOp(Op):
    """Waits `wait_s` of mission clock, then gives the hand's force: the per-axis median of the
    last `window_s` of samples (the servos' torques ripple with their control updates)."""

    def __init__(self, force: Callable[[], Vector], clock: Callable[[], float],
                 wait_s: float = STILL_WAIT_S, window_s: float = WINDOW_S,
                 on_reading: Callable[[Vector], None] | None = None) -> None:
        self.force, self.clock, self.on_reading = force, clock, on_reading
        self.wait_s, self.window_s = wait_s, window_s
        self._t0: float | None = None
        self._samples: deque[tuple[float, Vector]] = deque()

    def poll(self) -> OpResult:
        now = self.clock()
        self._t0 = now if self._t0 is None else self._t0
        self._samples.append((now, self.force()))
        while self._samples[0][0] < now - self.window_s:
            self._samples.popleft()
        if now - self._t0 < self.wait_s:
            return OpResult(OpStatus.RUNNING, "reading the hand's force")
        f = np.median(np.array([v for _, v in self._samples]), axis=0)
        if self.on_reading is not None:
            self.on_reading(f)
            self.on_reading = None  # told once
        return OpResult(OpStatus.SUCCESS, f"{float(np.linalg.norm(f)):.1f} N", f)


class WireYield:
    """The yield's steps for one hand, for a skill's step list (skills.release): read, plan,
    move, `steps` times; each stops at once when the last reading is under the threshold."""

    def __init__(self, ctx: SkillContext, side: Side, scene: Callable[[], Scene | None]) -> None:
        self.ctx, self.side, self.scene = ctx, side, scene
        self.readings_N: list[float] = []
        self._force = hand_force(ctx, side)
        self._last: Vector | None = None
        self.done = self._force is None

    def read_op(self) -> Op:
        if self.done or self._force is None:
            return DoneOp()
        return StillForceOp(self._force, self.ctx.clock, on_reading=self._reading)

    def _reading(self, force_N: Vector) -> None:
        self._last = np.asarray(force_N, dtype=float)
        self.readings_N.append(float(np.linalg.norm(self._last)))

    def plan_op(self) -> Op:
        p = self.ctx.params
        if self.done or self._last is None or float(np.linalg.norm(self._last)) <= p.yield_pull_N:
            self.done = True
            return DoneOp()
        return compute(self.ctx, "plan yield", self._plan_yield, self._last.copy())

    def move_op(self, plan: object) -> Op:
        if self.done or plan is None or not bool(getattr(plan, "ok", False)):
            self.done = True  # no way along the push (it would touch something): stop here
            return DoneOp()
        return run_plan(self.ctx, self.side, cast(PlannedMotion, plan), "yield",
                        self.ctx.params.released_slowdown)

    def _plan_yield(self, force_N: Vector) -> PlannedMotion:
        """A straight line of the tool along the force, as far as the wire would push a soft
        spring (`yield_stiffness_N_m`), clipped to `yield_step_m`."""
        p = self.ctx.params
        motion = self.ctx.services.motion
        q = joints(self.ctx)
        pull = float(np.linalg.norm(force_N))
        step = min(p.yield_step_m, pull / p.yield_stiffness_N_m)
        T = np.array(motion.tool_pose(self.side, q), dtype=float)
        T[:3, 3] += step * force_N / pull
        plan: PlannedMotion = motion.line(self.side, q, T, self.scene(), holding_wire=self.side)
        return plan

    def summary(self) -> str:
        if not self.readings_N:
            return ""
        return "yield: the hand read " + " -> ".join(f"{f:.1f}" for f in self.readings_N) + " N"
