"""The real services: perception, the clearing planner and motion planning bound behind the
skills' seam (skills.services). The executive calls `default_services` once per mission; unit
tests build `Services` from stand-ins instead."""

from __future__ import annotations

import numpy as np

from models.geometry.scene import Scene
from models.geometry.world import WorldModel
from models.planning import allocation, planner, wire_grasp
from models.planning.ladder import mission_params, plan_ladder
from models.planning.wire_clearability import estimate_clearability
from models.robot.hand_wrench import HandWrenchEstimator
from perception import estimate as perception_estimate
from perception.frame import RGBDFrame
from skills.context import MissionParams
from skills.motion_adapter import RealMotion
from skills.services import Array, EstimateResult, MotionService, Services


def default_services(method: str = "robust", motion: MotionService | None = None,
                     world: WorldModel | None = None,
                     params: MissionParams | None = None) -> Services:
    """Bind the real perception, planner and motion modules for `method` (thesis | robust).
    `world` gives perception the known panel plane and the wire's end fixtures; `params` the
    move limits the robust method's reach level plans within."""
    ladder = plan_ladder(method, (params or MissionParams()).reach_limits())
    panel = None if world is None else dict(world.source)

    def estimate(frame: RGBDFrame) -> EstimateResult:
        return perception_estimate.estimate_wire(frame, method, panel=panel)

    def plan(scene: Scene, level: int) -> planner.PlanResult | None:
        """Search level `level` of the method's ladder (plan_ladder), or None past its end."""
        if level >= len(ladder):
            return None
        return planner.plan_clearing(scene, ladder[level])

    def clearance(scene: Scene) -> float:
        return float(planner.ClearingPlanner(scene, mission_params()).current_clearance())

    def path_clear(scene: Scene) -> bool:
        # a plan's already_clear is its current clearance > 0; asking for the clearance alone
        # skips the search a blocked wire would start (PathClear asks inside a tick)
        return clearance(scene) > 0

    def grasp(nodes: Array, index: int, push: Array, move_m: float) -> wire_grasp.WireGrasp:
        return wire_grasp.plan_wire_grasp(np.asarray(nodes, dtype=float), index, push,
                                          params=wire_grasp.GraspParams(move_distance_m=move_m))

    return Services(
        estimate=estimate,
        plan=plan,
        path_clear=path_clear,
        allocate=allocation.allocate,
        wire_grasp=grasp,
        motion=motion if motion is not None else RealMotion(),
        hand_wrench=HandWrenchEstimator().estimate,
        clearance=clearance,
        clearability=estimate_clearability,
    )
