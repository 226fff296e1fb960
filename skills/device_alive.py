"""device_alive: every named device's liveliness token is visible."""

from __future__ import annotations

from collections.abc import Sequence

import py_trees
from py_trees.common import Status

from skills.context import SkillContext


class DeviceAlive(py_trees.behaviour.Behaviour):
    def __init__(self, ctx: SkillContext, devices: Sequence[str] = ("left", "right", "camera"),
                 name: str = "Devices alive?") -> None:
        super().__init__(name=name)
        self.ctx = ctx
        self.devices = tuple(devices)

    def update(self) -> Status:
        found = self.ctx.rig.devices()
        dead = [d for d in self.devices if d not in found or not found[d].alive()]
        if dead:
            self.feedback_message = f"liveliness lost: {', '.join(dead)}"
            return Status.FAILURE
        self.feedback_message = "all alive"
        return Status.SUCCESS
