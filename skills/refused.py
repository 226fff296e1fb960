"""not_refused: go on unless the mission refused (skills.clearable). FAILURE when the latest
clearability verdict is a refusal, else SUCCESS. With `at_rest`, FAILURE only when there is
also nothing to undo: no arm holds the wire and both arms are within `loaded_tolerance_rad` of
where they started. The safe abort then has nothing to let go of and nowhere to go, and must not
move the arms of a mission that never started to move them."""

from __future__ import annotations

import py_trees
from py_trees.common import Status

from skills.blackboard import BB, CLEARABILITY, HELD_WIRE, RELEASED, wire_holder
from skills.context import SkillContext


class NotRefused(py_trees.behaviour.Behaviour):
    def __init__(self, ctx: SkillContext, at_rest: bool = False,
                 name: str = "Not refused?") -> None:
        super().__init__(name=name)
        self.ctx = ctx
        self.at_rest = at_rest
        self.bb = BB(self, reads=(CLEARABILITY, HELD_WIRE, RELEASED))

    def update(self) -> Status:
        verdict = self.bb.get(CLEARABILITY)
        if verdict is None or not verdict.refused:
            self.feedback_message = "not refused"
            return Status.SUCCESS
        if self.at_rest:
            still = self._something_to_undo()
            if still:
                self.feedback_message = f"refused, but {still}"
                return Status.SUCCESS
        self.feedback_message = f"refused: {verdict.reason}"
        return Status.FAILURE

    def _something_to_undo(self) -> str:
        if wire_holder(self.bb) is not None:
            return "an arm holds the wire"
        away = self.ctx.away_from_home()
        if away is None:
            return "the arms' positions are unknown"
        return f"the {' and '.join(away)} arm moved" if away else ""
