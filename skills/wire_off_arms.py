"""wire_off_arms: on the latest estimate, the wire lies at least `wire_off_arm_m` from both
arms' tool centres (the fingers, and the part the target arm holds there). Part of the final
confirmation (trees.clear_wire): a wire left hanging on a gripper or on the extracted part shows
up here, and the mission does not call itself a success over it."""

from __future__ import annotations

import numpy as np
import py_trees
from py_trees.common import Status

from devices.client.interfaces import SIDES
from models.errors import WireclearError
from skills.blackboard import BB, ESTIMATE
from skills.context import SkillContext


class WireOffArms(py_trees.behaviour.Behaviour):
    def __init__(self, ctx: SkillContext, name: str = "Wire off both arms?") -> None:
        super().__init__(name=name)
        self.ctx = ctx
        self.bb = BB(self, reads=(ESTIMATE,))

    def update(self) -> Status:
        est = self.bb.get(ESTIMATE)
        q = self.ctx.rig.joint_state()
        if est is None or q is None:
            self.feedback_message = "no estimate" if est is None else "no joint state"
            return Status.FAILURE
        nodes = np.asarray(est.nodes, dtype=float)
        limit = self.ctx.params.wire_off_arm_m + self.ctx.params.wire_radius_m
        near = []
        try:
            for side in SIDES:
                tool = np.asarray(self.ctx.services.motion.tool_pose(side, q), dtype=float)
                d = float(np.min(np.linalg.norm(nodes - tool[:3, 3], axis=1)))
                if d < limit:
                    near.append(f"{side} {1e3 * d:.0f} mm")
        except WireclearError as exc:
            self.feedback_message = f"cannot judge: {exc}"
            return Status.FAILURE
        if near:
            self.feedback_message = (f"estimate {est.index}: the wire is within "
                                     f"{1e3 * limit:.0f} mm of a tool ({', '.join(near)})")
            return Status.FAILURE
        self.feedback_message = f"estimate {est.index}: clear of both tools"
        return Status.SUCCESS
