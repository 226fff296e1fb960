"""no_estop: neither arm reports its emergency stop engaged."""

from __future__ import annotations

import py_trees
from py_trees.common import Status

from devices.client.interfaces import SIDES
from skills.context import SkillContext


class NoEstop(py_trees.behaviour.Behaviour):
    def __init__(self, ctx: SkillContext, name: str = "No e-stop?") -> None:
        super().__init__(name=name)
        self.ctx = ctx

    def update(self) -> Status:
        pressed = []
        for side in SIDES:
            state = self.ctx.rig.arm(side).read_state()
            if state is not None and state.estop:
                pressed.append(side)
        if pressed:
            self.feedback_message = f"e-stop engaged on {', '.join(pressed)}"
            return Status.FAILURE
        self.feedback_message = "released"
        return Status.SUCCESS
