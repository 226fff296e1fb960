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

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Literal

import py_trees

from devices.client.interfaces import SIDES
from skills.blackboard import (
    CLEARABILITY,
    EXTRACTED,
    HELD_WIRE,
    PARTS,
    RELEASED,
    SEARCH,
    ClearabilityEntry,
    PartsReport,
    SearchEntry,
)
from skills.context import SkillContext
from skills.refused import refusal_reason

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
    entry, search = _read(CLEARABILITY.name), _read(SEARCH.name)
    return refusal_reason(ctx, entry if isinstance(entry, ClearabilityEntry) else None,
                          search if isinstance(search, SearchEntry) else None)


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


def parts_report(judged: Judged, failures: Sequence[dict[str, object]],
                 reason_of: Callable[[Sequence[dict[str, object]]], str],
                 ) -> list[dict[str, object]] | None:
    """A maintenance mission's parts (trees/maintenance.py, skills.part_report), each with its
    outcome and reason; None for a tree that takes no parts. `failures`: the record's failed
    behaviours; a part's reason is `reason_of` its own (those in its subtree, not in its safe
    abort: executive.runtime.mission.failure_reason, as for a whole mission) with what the
    tree said (a refusal, what is not safe). A part the mission ended in (a halt, a stall) has
    the mission's outcome and reason; one never begun is `not tried`."""
    report = _read(PARTS.name)
    if not isinstance(report, PartsReport):
        return None
    out: list[dict[str, object]] = []
    for p in report.parts:
        outcome, reason = p.outcome, p.reason
        own = [f for f in failures if p.subtree and f"/{p.subtree}/" in str(f.get("path", ""))
               and f"/{p.name} not taken/" not in str(f.get("path", ""))
               and f.get("kind") != "PartReport"]
        if outcome == "running":
            outcome = "failed" if judged.outcome == "failed" else "aborted"
            reason = judged.reason or "the mission ended during this part"
        elif outcome == "not tried":
            reason = "the mission stopped before this part"
        elif outcome in ("aborted", "failed") and own:
            reason = "; ".join(r for r in (reason_of(own), reason) if r)
        out.append({"index": p.index, "name": p.name, "outcome": outcome, "reason": reason})
    return out
