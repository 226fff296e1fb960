"""allocate: which arm moves the wire and which takes the target (models.allocation), and the
wire grasp poses for the chosen candidate (models.wire_grasp)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from models.errors import InputError
from skills.arm_ops import compute
from skills.base import Skill, StepFn
from skills.blackboard import (
    ALLOCATION,
    BB,
    CANDIDATE,
    GRASP_POSES,
    PLAN,
    AllocationEntry,
    WireGraspPoses,
)
from skills.context import SkillContext
from skills.ops import Op


def grasp_displacement(candidate: Any) -> np.ndarray:
    """Where the candidate's simulation puts the grasp node, relative to where it is [m]."""
    final = np.asarray(candidate.final_nodes, dtype=float)[int(candidate.grasp_index)]
    return np.asarray(final - np.asarray(candidate.grasp_point, dtype=float), dtype=float)


def target_position(world: Mapping[str, Any]) -> np.ndarray:
    """The target's origin from the rig's world model, in metres."""
    scale = 0.0254 if world.get("units", "m") == "in" else 1.0
    try:
        return scale * np.asarray(world["target"]["position"], dtype=float)
    except (KeyError, TypeError, ValueError) as exc:
        raise InputError("world_model.target.position", world.get("target"),
                         "a target with a 3-vector position") from exc


class Allocate(Skill):
    def __init__(self, ctx: SkillContext, name: str = "Allocate arms") -> None:
        super().__init__(name, ctx)
        self.bb = BB(self, reads=(PLAN, CANDIDATE), writes=(ALLOCATION, GRASP_POSES))

    def steps(self) -> Sequence[tuple[str, StepFn]]:
        return [("allocate", self._allocate)]

    def _allocate(self) -> Op:
        plan, choice = self.bb.require(PLAN), self.bb.require(CANDIDATE)
        return compute(self.ctx, "allocate", self._compute, plan, choice.candidate)

    def _compute(self, plan: Any, cand: Any) -> tuple[Any, Any, np.ndarray]:
        services = self.ctx.services
        push = np.asarray(cand.push_vector, dtype=float)
        move = grasp_displacement(cand)
        target = target_position(self.ctx.rig.world_model)
        distance = float(np.clip(np.linalg.norm(move), self.ctx.params.min_move_m,
                                 self.ctx.params.max_move_m))
        alloc = services.allocate(np.asarray(cand.grasp_point, dtype=float), push,
                                  distance, target)
        grasp = services.wire_grasp(plan.nodes, int(cand.grasp_index), push, distance)
        return alloc, grasp, move

    def finish(self) -> None:
        alloc, grasp, move = self.results["allocate"]
        self.bb.set(ALLOCATION, AllocationEntry(wire_arm=alloc.wire_arm,
                                                target_arm=alloc.target_arm,
                                                reason=str(alloc.reason)))
        choice = self.bb.require(CANDIDATE)
        self.bb.set(GRASP_POSES, WireGraspPoses(
            T_world_pregrasp=np.asarray(grasp.T_world_pregrasp, dtype=float),
            T_world_grasp=np.asarray(grasp.T_world_grasp, dtype=float),
            T_world_postgrasp=np.asarray(grasp.T_world_postgrasp, dtype=float),
            push_vector=np.asarray(choice.candidate.push_vector, dtype=float),
            move_vector_m=move, grasp=grasp))
        self.feedback_message = f"wire: {alloc.wire_arm}, target: {alloc.target_arm}"
