"""not_refused: go on unless the mission refused (skills.clearable) or gave up the search.
FAILURE when the latest clearability verdict is a refusal, or when the clearing search found
nothing new to try on `MissionParams.give_up_after_exhausted` estimates in a row (skills.simulate:
the search is deterministic and the wire, not moved, is seen about the same each time; one
more look was given its chance), else SUCCESS. With `at_rest`, FAILURE only when there is
also nothing to undo: no arm holds the wire and both arms are within `loaded_tolerance_rad` of
where they started. The safe abort then has nothing to let go of and nowhere to go, and must not
move the arms of a mission that never started to move them."""

from __future__ import annotations

import py_trees
from py_trees.common import Status

from skills.blackboard import (
    BB,
    CLEARABILITY,
    HELD_WIRE,
    RELEASED,
    SEARCH,
    ClearabilityEntry,
    SearchEntry,
    wire_holder,
)
from skills.context import SkillContext


class NotRefused(py_trees.behaviour.Behaviour):
    def __init__(self, ctx: SkillContext, at_rest: bool = False,
                 name: str = "Not refused?") -> None:
        super().__init__(name=name)
        self.ctx = ctx
        self.at_rest = at_rest
        self.bb = BB(self, reads=(CLEARABILITY, HELD_WIRE, RELEASED, SEARCH))

    def _why(self) -> str | None:
        return refusal_reason(self.ctx, self.bb.get(CLEARABILITY), self.bb.get(SEARCH))

    def update(self) -> Status:
        why = self._why()
        if why is None:
            self.feedback_message = "not refused"
            return Status.SUCCESS
        if self.at_rest:
            still = self._something_to_undo()
            if still:
                self.feedback_message = f"refused, but {still}"
                return Status.SUCCESS
        self.feedback_message = f"refused: {why}"
        return Status.FAILURE

    def _something_to_undo(self) -> str:
        return something_to_undo(self.ctx, self.bb)


def refusal_reason(ctx: SkillContext, verdict: ClearabilityEntry | None,
                   search: SearchEntry | None) -> str | None:
    """Why the mission refused: the clearability bound, or a search with nothing new to try on
    `give_up_after_exhausted` looks in a row; None when it did not."""
    if verdict is not None and verdict.refused:
        return verdict.reason
    limit = ctx.params.give_up_after_exhausted
    if search is not None and search.reason and search.exhausted_in_row >= limit:
        return f"no clearing move on {search.exhausted_in_row} looks in a row: {search.reason}"
    return None


def something_to_undo(ctx: SkillContext, bb: BB) -> str:
    """What a refusal would leave behind ("an arm holds the wire", "the left arm moved"), from
    the rig's own readings; "" when nothing moved and nothing is held. `bb` reads HELD_WIRE and
    RELEASED."""
    if wire_holder(bb) is not None:
        return "an arm holds the wire"
    away = ctx.away_from_home()
    if away is None:
        return "the arms' positions are unknown"
    return f"the {' and '.join(away)} arm moved" if away else ""
