"""The pure computations the skills call, as injectable callables (the seam between the tree and
perception / planner / motion). `default_services()` binds them to the real modules, imported
lazily; unit tests pass small stand-ins instead."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
import numpy.typing as npt

from devices.client.interfaces import Side
from perception.frame import RGBDFrame

Array = npt.NDArray[np.float64]


class PlannedMotion(Protocol):
    """models.motion.planner.TrajectoryPlan's shape (read-only: frozen results satisfy it)."""

    @property
    def t_s(self) -> Array: ...  # (M,)

    @property
    def q_rad(self) -> Array: ...  # (M, 6)

    @property
    def ok(self) -> bool: ...

    @property
    def reason(self) -> str: ...


@dataclass(frozen=True)
class TargetGraspChoice:
    """One feasible entry of the target-grasp repository, as motion planned it."""

    name: str
    approach: PlannedMotion  # current pose -> pre-grasp
    reach: PlannedMotion  # pre-grasp -> grasp (straight line)
    extract: PlannedMotion | None  # grasp -> out along the grasp axis, as planned beforehand


class MotionService(Protocol):
    """What the motion skills ask of models/kinematics + models/motion. `q` holds both arms'
    joints; `holding_wire` / `grasping_target` name the arm whose contact with the wire / target
    is intended (collision checks exempt it)."""

    def tool_pose(self, side: Side, q: Mapping[Side, Array]) -> Array: ...

    def line(self, side: Side, q: Mapping[Side, Array], T_world_goal: Array, scene: Any, *,
             holding_wire: Side | None = None, grasping_target: Side | None = None,
             max_deviation_m: float | None = None) -> PlannedMotion:
        """A straight tool line; `max_deviation_m` loosens the planner's deviation limit."""

    def joint_move(self, side: Side, q: Mapping[Side, Array], q_goal: Array, scene: Any, *,
                   holding_wire: Side | None = None,
                   grasping_target: Side | None = None) -> PlannedMotion: ...

    def wire_grasp_motion(self, side: Side, q: Mapping[Side, Array], grasp: Any,
                          scene: Any) -> tuple[PlannedMotion, PlannedMotion, Any]:
        """(to the pre-grasp, straight approach, the grasp actually planned: maybe shallower
        than asked); a failed plan has ok=False on its first infeasible stage."""

    def move_wire(self, side: Side, q: Mapping[Side, Array], grasp: Any,
                  scene: Any) -> PlannedMotion: ...

    def target_grasp(self, side: Side, q: Mapping[Side, Array], skip: int, scene: Any,
                     moved_wire_nodes: Array | None) -> TargetGraspChoice | None:
        """The first feasible repository grasp after `skip` feasible ones, or None."""


@dataclass(frozen=True)
class Services:
    estimate: Callable[[RGBDFrame], Any]  # -> WireEstimate (nodes, length_m, confidence)
    make_scene: Callable[[Mapping[str, Any], Array, float], Any]  # world, nodes, radius -> Scene
    plan: Callable[[Any, int], Any]  # Scene, search level -> PlanResult (None: no such level)
    path_clear: Callable[[Any], bool]  # Scene -> is the target's path already clear?
    allocate: Callable[[Array, Array, float, Array], Any]  # -> Allocation
    wire_grasp: Callable[[Array, int, Array, float], Any]  # nodes, index, push, move -> WireGrasp
    motion: MotionService
    # side, q [rad], effort [N m] -> the wrench on that hand (models.robot.hand_wrench.HandWrench);
    # None: no pull is reported or watched on the moves of the wire
    hand_wrench: Callable[[Side, Array, Array], Any] | None = None
    # Scene -> the wire's clearance [m] from the target's swept area (> 0 clear, < 0 its depth
    # inside); None: not known, and no arm looks for a way past a wire just inside
    clearance: Callable[[Any], float] | None = None


def scalar_confidence(confidence: Any) -> float:
    """The estimate's confidence as one number in 0..1: a float, or perception's Confidence
    (its depth-backed fraction of the length), or an object with `score`."""
    for attr in ("score", "depth_fraction"):
        if hasattr(confidence, attr):
            return float(getattr(confidence, attr))
    return float(confidence)


# Searches tried in order while no untried candidate clears (or none keeps the wire hand clear
# of the target, skills/simulate.py): the thesis's, then widened, then grasped farther from the
# target, then pushed harder.
PLAN_LADDER: tuple[dict[str, Any], ...] = (
    {},  # PlannerParams() as the thesis: 1 grasp node x 8 directions, 2 N
    {"grasp_nodes": 3, "directions": 16},
    # grasps up to 6 nodes (~0.1-0.15 m) along the wire from the target: the hand holding the
    # wire then stays out of the way of the arm that reaches in for the target
    {"grasp_nodes": 5, "directions": 16, "grasp_spacing": 3},
    {"grasp_nodes": 5, "directions": 16, "grasp_spacing": 3, "force_N": 4.0},
)
# Every mission plan and path check also judges the wire against the gripper rolled 90 deg (the
# repository's vertical grasps): a vertical wire then needs 30 mm less push (0.06 m of
# footprint across it instead of 0.12 m). Of 15 failed trials of a full run with no
# executable clearing candidate, 14 had vertical wires.
MISSION_PLANNING: dict[str, Any] = {"rolled_footprint": True}
# The robust method's last level: position-controlled moves (PlannerParams.reach), each grasp
# node of 7 (every other node, nearest the target first) moved along 24 directions in the
# target plane, each also tilted 30 and 60 deg toward the panel (72 in all), as far as
# MissionParams' limits allow (models.wire.reach), judged on the tent prediction. The force
# levels' moves are cut to those limits after planning; this level plans within them.
# Offline on the first estimates of the 31 failed trials of a full run (5f75a5e): a clearing
# reach candidate (hand clear of the target) in 11, 7 of them trials that had failed with no
# clearing candidate left. In the full run at 9ffaa85 one trial (0.5 in #21) was cleared by a
# reach candidate; the rest of those 7 failed later (the target arm's approach, or the wire).
REACH_LEVEL: dict[str, Any] = {"grasp_nodes": 7, "directions": 72, "grasp_spacing": 2}


def plan_ladder(method: str) -> tuple[dict[str, Any], ...]:
    """The search levels of `method`: PLAN_LADDER, and for robust REACH_LEVEL after it."""
    if method != "robust":
        return PLAN_LADDER
    from skills.context import MissionParams  # noqa: PLC0415 (context imports this module)
    return (*PLAN_LADDER, {**REACH_LEVEL, "reach": MissionParams().reach_limits()})


def default_services(method: str = "robust", motion: MotionService | None = None,
                     world_model: Mapping[str, Any] | None = None) -> Services:
    """Bind the real perception, planner and motion modules (imported here, lazily).
    `world_model` gives perception the known panel plane and the wire's end fixtures."""
    from models.geometry import scene  # noqa: PLC0415
    from models.planning import (
        allocation,  # noqa: PLC0415
        planner,  # noqa: PLC0415
        wire_grasp,  # noqa: PLC0415
    )
    from models.robot.hand_wrench import HandWrenchEstimator  # noqa: PLC0415
    from perception import estimate as perception_estimate  # noqa: PLC0415

    def make_scene(world: Mapping[str, Any], nodes: Array, radius_m: float) -> Any:
        obj = dict(world)
        obj["wire"] = {"nodes": np.asarray(nodes, dtype=float).tolist(), "radius": radius_m}
        obj.setdefault("version", 1)
        obj["units"] = "m"
        return scene.parse_scene(obj)

    def estimate(frame: RGBDFrame) -> Any:
        panel = dict(world_model) if world_model is not None else None
        return perception_estimate.estimate_wire(frame, method, panel=panel)

    ladder = plan_ladder(method)

    def plan(s: Any, level: int) -> Any:
        """Search level `level` of the method's ladder (plan_ladder), or None past its end."""
        if level >= len(ladder):
            return None
        return planner.plan_clearing(s, planner.PlannerParams(**ladder[level],
                                                              **MISSION_PLANNING))

    def clearance(s: Any) -> float:
        return planner.ClearingPlanner(s, planner.PlannerParams(
            **MISSION_PLANNING)).current_clearance()

    def path_clear(s: Any) -> bool:
        # a plan's already_clear is its current clearance > 0; asking for the clearance alone
        # skips the search a blocked wire would start (PathClear asks inside a tick)
        return clearance(s) > 0

    if motion is None:
        from skills.motion_adapter import RealMotion  # noqa: PLC0415
        motion = RealMotion()
    return Services(
        estimate=estimate,
        make_scene=make_scene,
        plan=plan,
        path_clear=path_clear,
        allocate=allocation.allocate,
        wire_grasp=lambda nodes, index, push, move_m: wire_grasp.plan_wire_grasp(
            nodes, index, push, params=wire_grasp.GraspParams(move_distance_m=move_m)),
        motion=motion,
        hand_wrench=HandWrenchEstimator().estimate,
        clearance=clearance,
    )


