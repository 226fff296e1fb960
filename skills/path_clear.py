"""path_clear: is the target's extraction path free of the wire, on the latest estimate?"""

from __future__ import annotations

import py_trees
from py_trees.common import Status

from models.errors import WireclearError
from skills.blackboard import BB, ESTIMATE
from skills.context import SkillContext


class PathClear(py_trees.behaviour.Behaviour):
    def __init__(self, ctx: SkillContext, name: str = "Path clear?") -> None:
        super().__init__(name=name)
        self.ctx = ctx
        self.bb = BB(self, reads=(ESTIMATE,))
        self.checked_estimate: int | None = None  # index of the estimate last judged

    def update(self) -> Status:
        est = self.bb.get(ESTIMATE)
        if est is None:
            self.feedback_message = "no estimate"
            return Status.FAILURE
        try:
            scene = self.ctx.services.make_scene(self.ctx.rig.world_model, est.nodes,
                                                 self.ctx.params.wire_radius_m)
            clear = self.ctx.services.path_clear(scene)
        except WireclearError as exc:
            self.feedback_message = f"cannot judge: {exc}"
            return Status.FAILURE
        self.checked_estimate = est.index
        self.feedback_message = f"estimate {est.index}: {'clear' if clear else 'blocked'}"
        return Status.SUCCESS if clear else Status.FAILURE
