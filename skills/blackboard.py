"""Typed, scoped blackboard keys for the mission, each written by exactly one kind of skill.

The tree's shared state lives in py_trees' blackboard, reached only through `BB`, a thin typed
wrapper around a `py_trees.blackboard.Client`: a key declares its absolute name (namespaced, e.g.
`/wire/estimate`), the type of its value (a frozen dataclass) and the one skill class allowed to
write it. Writing a value of the wrong type, or from another skill, raises at once, so a wiring
mistake fails a unit test instead of corrupting a mission.

Several instances of one skill may appear in a tree (the estimate skill runs when the mission
starts, again before the next candidate and again to verify the move): they all write the same key.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Generic, TypeVar

import numpy as np
import numpy.typing as npt
import py_trees

from devices.client.interfaces import Side
from models.geometry.scene import Scene
from models.planning.candidate import Candidate
from models.planning.planner import PlanResult
from models.planning.wire_grasp import WireGrasp
from perception.frame import RGBDFrame
from skills.services import EstimateResult, PlannedMotion, TargetGraspChoice

T = TypeVar("T")


@dataclass(frozen=True)
class Key(Generic[T]):
    name: str  # absolute, namespaced: "/wire/estimate"
    value_type: type
    writer: str  # the class name of the only skill that writes it
    doc: str


# ---- values -------------------------------------------------------------------------------
@dataclass(frozen=True)
class CapturedFrame:
    frame: RGBDFrame
    index: int  # 0, 1, ... in capture order within the mission
    stamp_s: float  # device clock of the capture [s]


@dataclass(frozen=True)
class WireEstimateEntry:
    estimate: EstimateResult  # perception.estimate.WireEstimate (nodes, length_m, confidence)
    frame_index: int  # the CapturedFrame it came from
    nodes: npt.NDArray[np.float64]  # (N, 3) world [m]; copied out of `estimate`
    confidence: float  # 0..1 summary (perception's depth-backed fraction)
    good: bool  # judged against MissionParams.quality when it was made
    quality: str  # the judgement in words
    index: int  # 0, 1, ... in estimate order within the mission
    completed: bool = False  # nodes completed through the gripper (part hidden by the arm)


@dataclass(frozen=True)
class WireAnchors:
    """The wire's fixed ends, from the first good estimate with no arm holding the wire."""

    end_a: npt.NDArray[np.float64]  # (3,) world [m]
    end_b: npt.NDArray[np.float64]  # (3,)
    estimate_index: int


@dataclass(frozen=True)
class PlanEntry:
    result: PlanResult  # action, ranked candidates, already_clear
    estimate_index: int  # the WireEstimateEntry it was planned on
    nodes: npt.NDArray[np.float64]  # (N, 3) the estimated wire that was planned [m]
    scene: Scene  # what was planned: the world model with the estimated wire


@dataclass(frozen=True)
class CandidateChoice:
    index: int  # into PlanEntry.result.candidates
    attempt: int  # 0 for the first candidate tried in this mission, 1 for the next, ...
    candidate: Candidate


@dataclass(frozen=True)
class AllocationEntry:
    wire_arm: Side
    target_arm: Side
    reason: str


@dataclass(frozen=True)
class WireGraspPoses:
    T_world_pregrasp: npt.NDArray[np.float64]  # (4, 4)
    T_world_grasp: npt.NDArray[np.float64]  # (4, 4)
    T_world_postgrasp: npt.NDArray[np.float64]  # (4, 4)
    push_vector: npt.NDArray[np.float64]  # (3,) unit, world
    move_vector_m: npt.NDArray[np.float64]  # (3,) grasp node's predicted displacement [m]
    grasp: WireGrasp  # as planned


@dataclass(frozen=True)
class AllocatedMotions:
    """Allocate's motion plans for the chosen roles, made once and executed by the skills that
    follow while both arms are still where the plans start (MissionParams
    .plan_reuse_tolerance_rad): GraspWire runs `to_pregrasp` and `approach`, MoveWire `carry`.
    `target` is the target arm's grasp with the wire arm where the carry ends, planned against
    the predicted moved wire: it proves the roles work; GraspTarget plans again against the
    wire as seen after the move."""

    wire_arm: Side
    target_arm: Side
    estimate_index: int  # the WireEstimateEntry (and PlanEntry.scene) planned on
    q_start_rad: Mapping[Side, npt.NDArray[np.float64]]  # both arms, where the plans start
    to_pregrasp: PlannedMotion
    approach: PlannedMotion
    grasp: WireGrasp  # as motion planned it (maybe shallower), without the move
    q_grasped_rad: Mapping[Side, npt.NDArray[np.float64]]  # both arms after the approach
    carry: PlannedMotion  # the held wire moved by WireGraspPoses.move_vector_m
    target: TargetGraspChoice | None  # None: a motion service that names no grasp


@dataclass(frozen=True)
class TargetWay:
    """A target grasp that TargetReachable found past a wire seen just inside the path: the
    grasp GraspTarget executes while the estimate and both arms are unchanged."""

    side: Side
    estimate_index: int  # the WireEstimateEntry it was planned on
    q_start_rad: Mapping[Side, npt.NDArray[np.float64]]
    choice: TargetGraspChoice


@dataclass(frozen=True)
class HeldWire:
    grasp_id: int  # 0, 1, ... per successful wire grasp in the mission
    side: Side  # the arm that holds the wire
    opening_m: float  # gripper opening after closing [m]
    effort_N: float  # squeeze measured after closing [N]
    grasp: WireGrasp | None = None  # as motion planned it (maybe shallower)


@dataclass(frozen=True)
class ReleasedWire:
    grasp_id: int  # the HeldWire.grasp_id that was let go
    frame_index: int = -1  # the latest CapturedFrame when it was let go (-1: none yet)


@dataclass(frozen=True)
class HeldTarget:
    side: Side
    grasp_name: str  # entry of the grasp repository that worked
    extracted: bool
    frame_index: int = -1  # the latest CapturedFrame when it was written (-1: none yet)


@dataclass(frozen=True)
class ClearabilityEntry:
    """The clearability bound (models.planning.clearability) on one estimate, and the verdict."""

    estimate_index: int  # the WireEstimateEntry it was computed on
    wire_length_m: float  # as estimated
    radius_m: float  # as estimated (or the planning radius when perception gives none)
    length_needed: float  # (geodesic + gland pin) / length
    single_grasp_needed: float  # (one grasp's route + gland pin) / length
    refuse_fraction: float  # the mission's limit the shortest route is judged against
    refused: bool  # even the geodesic needs more than the limit: nothing can clear the path
    reason: str  # one line with the numbers


@dataclass(frozen=True)
class SearchEntry:
    """How the clearing search went on the latest estimates: how many in a row it found no
    clearing candidate left on (0 once one is found), and what it said on the last."""

    estimate_index: int  # the estimate last searched
    exhausted_in_row: int  # consecutive estimates searched with nothing new to try
    reason: str  # the last exhaustion's message ('' when the last search found one)


@dataclass(frozen=True)
class PartEntry:
    """One part of a maintenance mission (trees/maintenance.py) and how it went."""

    index: int  # into the world model's parts (WorldModel.targets)
    name: str
    # not tried | running | success | refused | aborted | failed (executive.runtime.outcome's,
    # judged for this part from the robot's own readings)
    outcome: str
    reason: str = ""  # the tree's own (a refusal, what is not safe); the record has the rest
    refusal: str = ""  # the refusal, when the part's abort began with nothing to undo
    subtree: str = ""  # the name of the part's subtree: its leaves' failures are its reasons


@dataclass(frozen=True)
class PartsReport:
    """Every part the maintenance mission takes, in order, with its outcome so far."""

    parts: tuple[PartEntry, ...]

    def entry(self, index: int) -> PartEntry | None:
        return next((p for p in self.parts if p.index == index), None)

    def with_entry(self, entry: PartEntry) -> PartsReport:
        return PartsReport(tuple(entry if p.index == entry.index else p for p in self.parts))


@dataclass(frozen=True)
class LetGoParts:
    """The parts let go after their extraction, and where each was let go: pulled out along
    its axis, it stays there on its guide (docs/mission.md, "Maintenance: several parts")."""

    centres_m: tuple[tuple[int, tuple[float, float, float]], ...]  # (part index, centre [m])

    def as_mapping(self) -> dict[int, tuple[float, float, float]]:
        return dict(self.centres_m)


# ---- keys ---------------------------------------------------------------------------------
FRAME: Key[CapturedFrame] = Key("/wire/frame", CapturedFrame, "SenseWire",
                                "latest RGB-D capture")
ESTIMATE: Key[WireEstimateEntry] = Key("/wire/estimate", WireEstimateEntry, "Estimate",
                                       "latest wire estimate from the latest capture")
ANCHORS: Key[WireAnchors] = Key("/wire/anchors", WireAnchors, "Estimate",
                                "the wire's fixed ends (first whole estimate)")
PLAN: Key[PlanEntry] = Key("/plan/result", PlanEntry, "Simulate",
                           "plan_clearing on the latest estimate, all ranked candidates")
CANDIDATE: Key[CandidateChoice] = Key("/plan/candidate_index", CandidateChoice, "Simulate",
                                      "the candidate being tried, and how many came before")
ALLOCATION: Key[AllocationEntry] = Key("/allocation", AllocationEntry, "Allocate",
                                       "which arm moves the wire, which takes the target")
MOTIONS: Key[AllocatedMotions] = Key("/allocation/motions", AllocatedMotions, "Allocate",
                                     "the chosen roles' wire grasp, move and target plans")
TARGET_WAY: Key[TargetWay] = Key("/grasp/target_way", TargetWay, "TargetReachable",
                                 "a target grasp planned past a wire just inside the path")
GRASP_POSES: Key[WireGraspPoses] = Key("/grasp/poses", WireGraspPoses, "Allocate",
                                       "pre-grasp, grasp, post-grasp poses on the wire")
HELD_WIRE: Key[HeldWire] = Key("/grasp/wire", HeldWire, "GraspWire",
                               "the arm holding the wire, with the grasp check's readings")
RELEASED: Key[ReleasedWire] = Key("/grasp/wire_released", ReleasedWire, "Release",
                                  "the last wire grasp that was let go")
HELD_TARGET: Key[HeldTarget] = Key("/grasp/target", HeldTarget, "GraspTarget",
                                   "the arm holding the target")
EXTRACTED: Key[HeldTarget] = Key("/grasp/extracted", HeldTarget, "ExtractTarget",
                                 "the target after extraction")

CLEARABILITY: Key[ClearabilityEntry] = Key("/plan/clearability", ClearabilityEntry,
                                           "Clearable", "the clearability bound on the "
                                           "latest estimate judged, and the refusal")

SEARCH: Key[SearchEntry] = Key("/plan/search", SearchEntry, "Simulate",
                               "estimates in a row the clearing search found nothing new on")

PARTS: Key[PartsReport] = Key("/maintenance/parts", PartsReport, "PartReport",
                              "every part of a maintenance mission and its outcome so far")
LET_GO: Key[LetGoParts] = Key("/maintenance/let_go", LetGoParts, "LetGoOfPart",
                              "the parts let go after their extraction, and where")

ALL_KEYS: tuple[Key[Any], ...] = (FRAME, ESTIMATE, ANCHORS, PLAN, CANDIDATE, ALLOCATION,
                                  MOTIONS, TARGET_WAY, GRASP_POSES, HELD_WIRE, RELEASED,
                                  HELD_TARGET, EXTRACTED, CLEARABILITY, SEARCH, PARTS, LET_GO)
# what one part of a maintenance mission knew of its own target and its arms' roles: forgotten
# before the next (skills.part_report), which begins only when no arm holds the wire. Its last
# wire grasp too: otherwise "the wire arm" of a part taken with the path already clear would be
# the last part's, maybe the arm now holding this part (it was sent home with it). The wire's
# frames, estimates and anchors stay: it is the same wire
PART_KEYS: tuple[Key[Any], ...] = (PLAN, CANDIDATE, ALLOCATION, MOTIONS, TARGET_WAY,
                                   GRASP_POSES, HELD_WIRE, RELEASED, HELD_TARGET, EXTRACTED,
                                   CLEARABILITY, SEARCH)


def released_by(bb: BB) -> Side | None:
    """The arm that let go of the wire: the last grasp's, if it was released since."""
    held, released = bb.get(HELD_WIRE), bb.get(RELEASED)
    if held is None or released is None or released.grasp_id != held.grasp_id:
        return None
    return held.side


def wire_holder(bb: BB) -> Side | None:
    """The arm holding the wire now: the last grasp, unless it was released since."""
    held = bb.get(HELD_WIRE)
    if held is None or released_by(bb) is not None:
        return None
    return held.side


def reset_mission_keys() -> None:
    """Forget every mission value (call before a mission's first tick)."""
    for key in ALL_KEYS:
        py_trees.blackboard.Blackboard.unset(key.name)


def reset_part_keys() -> None:
    """Forget what the last part of a maintenance mission knew of its target (PART_KEYS)."""
    for key in PART_KEYS:
        py_trees.blackboard.Blackboard.unset(key.name)


class BB:
    """One behaviour's typed view of the blackboard."""

    def __init__(self, owner: py_trees.behaviour.Behaviour, reads: tuple[Key[Any], ...] = (),
                 writes: tuple[Key[Any], ...] = ()) -> None:
        writer = type(owner).__name__
        for key in writes:
            if key.writer != writer:
                raise TypeError(f"{key.name} is written by {key.writer}, not {writer}")
        self._client = owner.attach_blackboard_client(name=owner.name)
        for key in reads:
            self._client.register_key(key=key.name, access=py_trees.common.Access.READ)
        for key in writes:
            self._client.register_key(key=key.name, access=py_trees.common.Access.WRITE)
        self._writes = {k.name for k in writes}

    def get(self, key: Key[T]) -> T | None:
        if not self._client.exists(key.name):
            return None
        value = self._client.get(key.name)
        return value  # type: ignore[no-any-return]

    def require(self, key: Key[T]) -> T:
        value = self.get(key)
        if value is None:
            raise MissingKey(key.name)
        return value

    def set(self, key: Key[T], value: T) -> None:
        if key.name not in self._writes:
            raise TypeError(f"this behaviour did not register {key.name} for writing")
        if not isinstance(value, key.value_type):
            raise TypeError(f"{key.name} holds {key.value_type.__name__}, "
                            f"got {type(value).__name__}")
        self._client.set(key.name, value, overwrite=True)


class MissingKey(LookupError):
    """A skill ran before the skill that writes its input: a tree wiring error."""

    def __init__(self, name: str) -> None:
        super().__init__(f"blackboard key {name} has not been written yet")
        self.name = name
