"""The seam between the tree and the pure libraries: the services the skills call, as Protocols
and one frozen dataclass of callables. `skills.bindings.default_services()` binds them to
perception, the clearing planner and motion planning; unit tests pass small stand-ins. This
module imports only types."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
import numpy.typing as npt

from devices.client.interfaces import Side
from models.geometry.scene import Scene
from models.planning.allocation import Allocation
from models.planning.clearability import Clearability
from models.planning.planner import PlanResult
from models.planning.wire_grasp import WireGrasp
from models.robot.hand_wrench import HandWrench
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


WireNodes = Array | Sequence[Array]  # one wire (N, 3) [m], or several chains (seen, predicted)


class MotionService(Protocol):
    """What the motion skills ask of models.robot.kinematics + models.motion. `q` holds both
    arms' joints [rad]; `scene` is the world with the wire as last seen (None: the scene of the
    previous call); `holding_wire` / `grasping_target` name the arm whose contact with the
    wire / target is intended (collision checks exempt it)."""

    def tool_pose(self, side: Side, q: Mapping[Side, Array]) -> Array: ...  # (4, 4) T_world_tool

    def line(self, side: Side, q: Mapping[Side, Array], T_world_goal: Array,
             scene: Scene | None, *, holding_wire: Side | None = None,
             grasping_target: Side | None = None,
             max_deviation_m: float | None = None) -> PlannedMotion:
        """A straight tool line; `max_deviation_m` loosens the planner's deviation limit."""

    def joint_move(self, side: Side, q: Mapping[Side, Array], q_goal: Array,
                   scene: Scene | None, *, holding_wire: Side | None = None,
                   grasping_target: Side | None = None) -> PlannedMotion: ...

    def wire_grasp_motion(self, side: Side, q: Mapping[Side, Array], grasp: WireGrasp,
                          scene: Scene | None
                          ) -> tuple[PlannedMotion, PlannedMotion, WireGrasp]:
        """(to the pre-grasp, straight approach, the grasp actually planned: maybe shallower
        than asked); a failed plan has ok=False on its first infeasible stage."""

    def move_wire(self, side: Side, q: Mapping[Side, Array], grasp: WireGrasp,
                  scene: Scene | None) -> PlannedMotion: ...

    def target_grasp(self, side: Side, q: Mapping[Side, Array], skip: int,
                     scene: Scene | None,
                     moved_wire_nodes: WireNodes | None) -> TargetGraspChoice | None:
        """The first feasible repository grasp after `skip` feasible ones, or None."""


class EstimateResult(Protocol):
    """What the skills read of perception's estimate (perception.estimate.WireEstimate)."""

    @property
    def nodes(self) -> Array: ...  # (N, 3) world [m], ordered end to end

    @property
    def length_m(self) -> float: ...

    @property
    def confidence(self) -> object: ...  # perception.confidence.Confidence, or a number


@dataclass(frozen=True)
class Services:
    """The pure computations a mission calls (skills.bindings.default_services binds the real
    ones; unit tests pass stand-ins)."""

    estimate: Callable[[RGBDFrame], EstimateResult]
    plan: Callable[[Scene, int], PlanResult | None]  # search level -> plan (None: no such level)
    path_clear: Callable[[Scene], bool]  # is the target's path already clear of the wire?
    # grasp point [m], unit push, move distance [m], target position [m] -> the arm roles
    allocate: Callable[[Array, Array, float, Array], Allocation]
    # nodes [m], grasp node index, unit push, move distance [m] -> the wire grasp poses
    wire_grasp: Callable[[Array, int, Array, float], WireGrasp]
    motion: MotionService
    # side, q [rad], effort [N m] -> the wrench on that hand; None: no pull is reported or
    # watched on the moves of the wire
    hand_wrench: Callable[[Side, Array, Array], HandWrench] | None = None
    # the wire's clearance [m] from the target's swept area (> 0 clear, < 0 its depth inside);
    # None: not known, and no arm looks for a way past a wire just inside
    clearance: Callable[[Scene], float] | None = None
    # scene (with the estimated wire), nodes [m], wire length [m], radius [m] -> the bound on
    # clearing the target's path at all (models.planning.wire_clearability); None: not checked
    clearability: Callable[[Scene, Array, float, float], Clearability] | None = None


def scalar_confidence(confidence: Any) -> float:
    """The estimate's confidence as one number in 0..1: a float, or perception's Confidence
    (its depth-backed fraction of the length), or an object with `score`."""
    for attr in ("score", "depth_fraction"):
        if hasattr(confidence, attr):
            return float(getattr(confidence, attr))
    return float(confidence)

