"""The mission's plan ladder: the clearing searches tried in order while no untried candidate
clears (or none keeps the wire hand clear of the target, skills/simulate.py), and the planner
tuning every mission plan uses. docs/decisions.md keeps the runs that chose each level.

Level 0 is the thesis's search (`PlannerParams()`: 1 grasp node x 8 directions, 2 N); then
widened, then grasped farther from the target, then pushed harder. The robust method adds a
last level of position-controlled reach moves planned within the mission's move limits.
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType

from models.errors import InputError
from models.planning.planner import PlannerParams
from models.wire.reach import ReachLimits

LadderLevel = Mapping[str, object]

PLAN_LADDER: tuple[LadderLevel, ...] = (
    MappingProxyType({}),  # the thesis's search
    MappingProxyType({"grasp_nodes": 3, "directions": 16}),
    # grasps up to 6 nodes (~0.1-0.15 m) along the wire from the target: the hand holding the
    # wire then stays out of the way of the arm that reaches in for the target
    MappingProxyType({"grasp_nodes": 5, "directions": 16, "grasp_spacing": 3}),
    MappingProxyType({"grasp_nodes": 5, "directions": 16, "grasp_spacing": 3, "force_N": 4.0}),
)
# Every mission plan and path check also judges the wire against the gripper rolled 90 deg (the
# repository's vertical grasps): a vertical wire then needs 30 mm less push (0.06 m of
# footprint across it instead of 0.12 m).
MISSION_PLANNING: LadderLevel = MappingProxyType({"rolled_footprint": True})
# The robust method's last level: position-controlled moves (PlannerParams.reach), each grasp
# node of 7 (every other node, nearest the target first) moved along 24 directions in the
# target plane, each also tilted 30 and 60 deg toward the panel (72 in all), as far as the
# mission's move limits allow (models.wire.reach), judged on the tent prediction. The force
# levels' moves are cut to those limits after planning; this level plans within them.
REACH_LEVEL: LadderLevel = MappingProxyType({"grasp_nodes": 7, "directions": 72,
                                             "grasp_spacing": 2})
METHODS = ("thesis", "robust")


def mission_params(level: LadderLevel = MappingProxyType({})) -> PlannerParams:
    """The planner's parameters for one ladder level, with the mission's tuning."""
    return PlannerParams(**{**level, **MISSION_PLANNING})  # type: ignore[arg-type]


def plan_ladder(method: str, reach: ReachLimits) -> tuple[PlannerParams, ...]:
    """The search levels of `method`: PLAN_LADDER, and for robust REACH_LEVEL after it, within
    `reach` (the mission's move limits)."""
    if method not in METHODS:
        raise InputError("method", method, " | ".join(METHODS))
    levels = [dict(level) for level in PLAN_LADDER]
    if method == "robust":
        levels.append({**REACH_LEVEL, "reach": reach})
    return tuple(mission_params(level) for level in levels)
