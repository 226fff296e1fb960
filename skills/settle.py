"""settle: wait until the arms are still and the wire has had `duration_s` of mission time to
stop swinging, so a capture sees the wire at rest (after a grasp, a move or a release)."""

from __future__ import annotations

import numpy as np
import py_trees
from py_trees.common import Status

from devices.client.interfaces import SIDES
from skills.context import SkillContext

STILL_RAD_S = 0.05  # every joint slower than this counts as still


class Settle(py_trees.behaviour.Behaviour):
    def __init__(self, ctx: SkillContext, duration_s: float | None = None,
                 name: str = "Settle") -> None:
        super().__init__(name=name)
        self.ctx = ctx
        self.duration_s = ctx.params.settle_s if duration_s is None else duration_s
        self._until = 0.0

    def initialise(self) -> None:
        self._until = self.ctx.clock() + self.duration_s

    def update(self) -> Status:
        moving = []
        for side in SIDES:
            state = self.ctx.rig.arm(side).read_state()
            if state is not None and float(np.max(np.abs(state.qd_rad_s))) > STILL_RAD_S:
                moving.append(side)
        now = self.ctx.clock()
        if moving:
            self._until = max(self._until, now + self.duration_s)
            self.feedback_message = f"{', '.join(moving)} still moving"
            return Status.RUNNING
        if now < self._until:
            self.feedback_message = f"{self._until - now:.2f} s to go"
            return Status.RUNNING
        self.feedback_message = "still"
        return Status.SUCCESS
