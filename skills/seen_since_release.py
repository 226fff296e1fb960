"""seen_since_release: the estimate the final checks judge was made from a capture taken after
the part came out and the wire was let go (the look at the released wire, or the final look
after the park), not one seen before. A final look that came out poor (the target arm, holding
the part out, hides a stretch) leaves the look at the released wire in place: still after both.
With the path clear from the start the wire was never held: after the extraction, then."""

from __future__ import annotations

import py_trees
from py_trees.common import Status

from skills.blackboard import BB, ESTIMATE, EXTRACTED, RELEASED
from skills.context import SkillContext


class SeenSinceRelease(py_trees.behaviour.Behaviour):
    def __init__(self, ctx: SkillContext, name: str = "Wire seen since the release?") -> None:
        super().__init__(name=name)
        self.ctx = ctx
        self.bb = BB(self, reads=(ESTIMATE, RELEASED, EXTRACTED))

    def update(self) -> Status:
        est, released, out = self.bb.get(ESTIMATE), self.bb.get(RELEASED), self.bb.get(EXTRACTED)
        if est is None or out is None:
            self.feedback_message = "no estimate" if est is None else "the part is not out"
            return Status.FAILURE
        after = max(out.frame_index, -1 if released is None else released.frame_index)
        if est.frame_index <= after:
            self.feedback_message = (f"estimate {est.index} is from frame {est.frame_index}, "
                                     f"not after the extraction and release (frame {after})")
            return Status.FAILURE
        self.feedback_message = f"estimate {est.index} (frame {est.frame_index})"
        return Status.SUCCESS
