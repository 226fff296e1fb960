"""The real MotionService: models.robot.kinematics + models.motion.planner behind the skills'
motion seam.

One DualArmKinematics for the mission (loading placo is the slow part); a MotionPlanner per
scene, cached on the wire estimate it was built with. Calls arrive one at a time from the
skills' executor (a single worker), so the planners are never used from two threads at once.
"""

from __future__ import annotations

import dataclasses
import inspect
from collections.abc import Mapping
from typing import Any

import numpy as np

from devices.client.interfaces import Side
from models.errors import PlanningError
from models.geometry.scene import Scene
from models.motion.planner import MotionPlanner
from models.planning.wire_grasp import WireGrasp
from models.robot.kinematics import DualArmKinematics
from skills.services import Array, PlannedMotion, TargetGraspChoice, WireNodes


class RealMotion:
    def __init__(self, kinematics: DualArmKinematics | None = None) -> None:
        self.kin = kinematics if kinematics is not None else DualArmKinematics()
        self._planners: dict[bytes, MotionPlanner] = {}
        self._last: MotionPlanner | None = None
        # motion plans asked for, by kind: the mission record reports them (a plan made once
        # and executed as planned counts once)
        self.plan_counts: dict[str, int] = {}

    def _count(self, kind: str) -> None:
        self.plan_counts[kind] = self.plan_counts.get(kind, 0) + 1

    def planner(self, scene: Scene | None) -> MotionPlanner:
        if scene is None:
            if self._last is None:
                raise LookupError("no scene yet for motion planning")
            return self._last
        wire = getattr(scene, "wire", None)
        key = b"" if wire is None else np.asarray(wire.nodes_m, dtype=float).tobytes()
        planner = self._planners.get(key)
        if planner is None:
            if len(self._planners) > 8:
                self._planners.clear()
            planner = MotionPlanner(self.kin, scene)
            self._planners[key] = planner
        self._last = planner
        return planner

    def tool_pose(self, side: Side, q: Mapping[Side, Array]) -> Array:
        return np.asarray(self.kin.fk(side, np.asarray(q[side], dtype=float)), dtype=float)

    def line(self, side: Side, q: Mapping[Side, Array], T_world_goal: Array, scene: Scene | None, *,
             holding_wire: Side | None = None, grasping_target: Side | None = None,
             max_deviation_m: float | None = None) -> PlannedMotion:
        self._count("line")
        planner = self.planner(scene)
        limits = None if max_deviation_m is None else dataclasses.replace(
            planner.line_limits, max_deviation_m=max(planner.line_limits.max_deviation_m,
                                                     float(max_deviation_m)))
        return planner.cartesian_line(side, dict(q), T_world_goal, holding_wire=holding_wire,
                                      grasping_target=grasping_target, limits=limits)

    def joint_move(self, side: Side, q: Mapping[Side, Array], q_goal: Array, scene: Scene | None, *,
                   holding_wire: Side | None = None,
                   grasping_target: Side | None = None) -> PlannedMotion:
        self._count("joint_move")
        return self.planner(scene).joint_move(side, dict(q), q_goal, holding_wire=holding_wire,
                                              grasping_target=grasping_target)

    def wire_grasp_motion(self, side: Side, q: Mapping[Side, Array], grasp: WireGrasp,
                          scene: Scene | None
                          ) -> tuple[PlannedMotion, PlannedMotion, WireGrasp]:
        self._count("wire_grasp")
        motion = self.planner(scene).plan_wire_grasp_motion(side, dict(q), grasp)
        stages = dict(motion.stages)
        reach = stages["reach"]
        approach = stages.get("approach")
        planned = getattr(motion, "grasp", None) or grasp
        if approach is None:  # the reach failed: report it on the first stage
            return reach, reach, planned
        return reach, approach, planned

    def move_wire(self, side: Side, q: Mapping[Side, Array], grasp: WireGrasp,
                  scene: Scene | None) -> PlannedMotion:
        self._count("move_wire")
        return self.planner(scene).plan_move_wire(side, dict(q), grasp)

    def target_grasp(self, side: Side, q: Mapping[Side, Array], skip: int, scene: Scene | None,
                     moved_wire_nodes: WireNodes | None) -> TargetGraspChoice | None:
        self._count("target_grasp")
        planner = self.planner(scene)
        kwargs: dict[str, Any] = {}
        if skip:
            if "skip" not in inspect.signature(planner.plan_target_grasp).parameters:
                raise PlanningError("this motion planner cannot skip to the next repository "
                                    "grasp (plan_target_grasp has no `skip`)")
            kwargs["skip"] = skip
        motion = planner.plan_target_grasp(side, dict(q), moved_wire_nodes, **kwargs)
        if not motion.ok:
            raise PlanningError(f"target grasp: {motion.reason}")
        stages = dict(motion.stages)
        return TargetGraspChoice(motion.grasp_name, stages["reach"], stages["approach"],
                                 stages.get("extract"))
