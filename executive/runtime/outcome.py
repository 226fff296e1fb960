"""The mission's outcome, one a user can act on, judged from what the robot itself knows (never a
sim's truth):

- `success`: the tree succeeded (its last steps confirm the part out and the wire clear of it);
- `refused`: the mission judged from its own estimate that nothing can clear the path
  (skills.clearable), or its clearing search found no move to try on `give_up_after_exhausted`
  looks in a row (skills.refused), and no arm moved;
- `aborted`: it tried, and the rig is safe: both arms answer, no arm holds the wire, and both
  are back within `loaded_tolerance_rad` of where they started, but for an arm holding a part it
  has extracted, which stays out of the rack with it (a silent camera makes nothing unsafe);
- `failed`: it tried, and the rig is not known safe (the reason says what is not).

Exit codes of `wireclear mission run` follow `EXIT_CODES`."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import py_trees

from devices.client.interfaces import SIDES
from skills.blackboard import (
    CLEARABILITY,
    EXTRACTED,
    HELD_WIRE,
    RELEASED,
    SEARCH,
    ClearabilityEntry,
    SearchEntry,
)
from skills.context import SkillContext

Outcome = Literal["success", "refused", "aborted", "failed"]
OUTCOMES: tuple[Outcome, ...] = ("success", "refused", "aborted", "failed")
# 1: the mission could not run (no rig); 2: bad input or usage
EXIT_CODES: dict[Outcome, int] = {"success": 0, "refused": 3, "aborted": 4, "failed": 5}


@dataclass(frozen=True)
class Judged:
    outcome: Outcome
    reason: str  # one line; "" on success


def _read(name: str) -> object:
    bb = py_trees.blackboard.Client(name="mission outcome")
    bb.register_key(key=name, access=py_trees.common.Access.READ)
    return bb.get(name) if bb.exists(name) else None


def refusal(ctx: SkillContext) -> str | None:
    """Why the mission refused (the clearability bound, or a search with nothing to try on
    enough looks in a row: skills.refused), or None."""
    entry = _read(CLEARABILITY.name)
    if isinstance(entry, ClearabilityEntry) and entry.refused:
        return entry.reason
    search = _read(SEARCH.name)
    if (isinstance(search, SearchEntry) and search.reason
            and search.exhausted_in_row >= ctx.params.give_up_after_exhausted):
        return f"no clearing move on {search.exhausted_in_row} looks in a row: {search.reason}"
    return None


def unsafe_because(ctx: SkillContext) -> str:
    """Why the rig is not known safe, from its own readings; "" when it is."""
    dead = [s for s in SIDES if not ctx.rig.arm(s).alive()]
    if dead:
        return f"no answer from the {' and '.join(dead)} arm"
    held, released = _read(HELD_WIRE.name), _read(RELEASED.name)
    if held is not None and (released is None
                             or getattr(released, "grasp_id", None) != getattr(held, "grasp_id",
                                                                               None)):
        return f"the {getattr(held, 'side', '?')} arm still holds the wire"
    if ctx.rig.joint_state() is None:
        return "no joint state from the arms"
    if not ctx.home_q:
        return "the arms' start pose is unknown"
    out = _read(EXTRACTED.name)
    kept = getattr(out, "side", None) if getattr(out, "extracted", False) else None
    away = ctx.away_from_home(keep=kept) or {}
    if away:
        arms = ", ".join(f"{s} {d:.2f} rad" for s, d in away.items())
        return (f"arms away from their start pose ({arms}; tolerance "
                f"{ctx.params.loaded_tolerance_rad:g} rad)")
    return ""


def judge(ctx: SkillContext, tree_succeeded: bool, moved: bool, tree_reason: str) -> Judged:
    if tree_succeeded:
        return Judged("success", "")
    refused = refusal(ctx)
    if refused is not None and not moved:
        return Judged("refused", f"refused: {refused}")
    why = unsafe_because(ctx)
    if why:
        return Judged("failed", f"{tree_reason}; rig not safe: {why}")
    return Judged("aborted", tree_reason if refused is None else
                  f"refused after moving: {refused}")
