"""estimate_good: the latest estimate comes from the latest capture and was judged good enough
(skills.estimate.judge: depth coverage, largest gap, residual)."""

from __future__ import annotations

import py_trees
from py_trees.common import Status

from skills.blackboard import BB, ESTIMATE, FRAME
from skills.context import SkillContext


class EstimateGood(py_trees.behaviour.Behaviour):
    def __init__(self, ctx: SkillContext, name: str = "Estimate good?") -> None:
        super().__init__(name=name)
        self.ctx = ctx
        self.bb = BB(self, reads=(ESTIMATE, FRAME))

    def update(self) -> Status:
        est, frame = self.bb.get(ESTIMATE), self.bb.get(FRAME)
        if est is None or frame is None:
            self.feedback_message = "no estimate"
            return Status.FAILURE
        if est.frame_index != frame.index:
            self.feedback_message = "estimate is older than the latest capture"
            return Status.FAILURE
        self.feedback_message = est.quality
        return Status.SUCCESS if est.good else Status.FAILURE
