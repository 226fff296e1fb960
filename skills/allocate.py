"""allocate: which arm moves the wire and which takes the target (models.planning.allocation,
then checked: the target arm must have a feasible target grasp with the wire moved, else the
roles swap), how far the wire is moved (toward the planner's predicted rest, never pulled taut:
models.planning.wire_move) and the wire grasp poses for the chosen candidate
(models.planning.wire_grasp).

The motions planned to check the chosen roles go on the blackboard as one typed result
(`MOTIONS`): GraspWire and MoveWire execute them instead of planning them again."""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import Protocol

import numpy as np
import numpy.typing as npt

from devices.client.interfaces import Side
from models.errors import WireclearError
from models.planning.candidate import Candidate
from models.planning.wire_grasp import WireGrasp
from models.planning.wire_move import (
    capped_move,
    executed_clearance,
    grasp_displacement,
    panel_out,
    scaled_prediction,
    swung,
    variants,
    with_move,
)
from models.wire.strain import strain_limited
from skills.arm_ops import compute, joints
from skills.base import Skill, StepFailed, StepFn
from skills.blackboard import (
    ALLOCATION,
    BB,
    CANDIDATE,
    GRASP_POSES,
    MOTIONS,
    PLAN,
    AllocatedMotions,
    AllocationEntry,
    PlanEntry,
    WireGraspPoses,
)
from skills.context import SkillContext
from skills.ops import Op
from skills.services import PlannedMotion

F64 = npt.NDArray[np.float64]


class AllocationLike(Protocol):
    """The roles models.planning.allocation proposes (its Allocation)."""

    @property
    def wire_arm(self) -> Side: ...

    @property
    def target_arm(self) -> Side: ...

    @property
    def reason(self) -> str: ...


@dataclasses.dataclass(frozen=True)
class _Allocated:
    entry: AllocationEntry
    grasp: WireGrasp  # as asked, with the move's post-grasp pose (and swing)
    move_m: F64
    motions: AllocatedMotions


class Allocate(Skill):
    def __init__(self, ctx: SkillContext, name: str = "Allocate arms") -> None:
        super().__init__(name, ctx)
        self.bb = BB(self, reads=(PLAN, CANDIDATE),
                     writes=(ALLOCATION, GRASP_POSES, MOTIONS))
        # wire grasp motions by (arm, wrist flip): a swing changes the move only
        self._grasps: dict[tuple[Side, bool],
                           tuple[PlannedMotion, PlannedMotion, WireGrasp]] = {}

    def steps(self) -> Sequence[tuple[str, StepFn]]:
        return [("allocate", self._allocate)]

    def _allocate(self) -> Op:
        plan, choice = self.bb.require(PLAN), self.bb.require(CANDIDATE)
        return compute(self.ctx, "allocate", self._compute, plan, choice.candidate)

    def _compute(self, plan: PlanEntry, cand: Candidate) -> _Allocated:
        services, p = self.ctx.services, self.ctx.params
        push = np.asarray(cand.push_vector, dtype=float)
        move = capped_move(plan.nodes, cand, p, panel_out(plan.scene))
        distance = float(np.linalg.norm(move))
        if distance < p.min_move_m:
            raise StepFailed(f"candidate {cand.grasp_index}: the wire can move only "
                             f"{1e3 * distance:.0f} mm before it is taut")
        move = self._within_strain(plan, cand, move)
        distance = float(np.linalg.norm(move))
        self._check_executed(plan, cand, distance)
        target = self.ctx.rig.world_model.target_position_m
        alloc = services.allocate(np.asarray(cand.grasp_point, dtype=float), move / distance,
                                  distance, target)
        grasp = services.wire_grasp(plan.nodes, int(cand.grasp_index), push, distance)
        T_post = np.array(grasp.T_world_grasp, dtype=float)
        T_post[:3, 3] += move  # to where the planner predicts the grasp node comes to rest
        if dataclasses.is_dataclass(grasp) and not isinstance(grasp, type):
            grasp = dataclasses.replace(grasp, T_world_postgrasp=T_post)
        # the wire where the move as made leaves it (the prediction scaled to the cut move)
        moved = scaled_prediction(plan.nodes, cand, distance)
        if not any(self._target_reachable(side, plan, moved) for side in ("left", "right")):
            raise StepFailed("no arm can take the target even with the other arm where it is "
                             "now (before any wire move): the target grasp is infeasible")
        why: list[str] = []
        self._grasps = {}
        clock = self.ctx.compute_clock
        deadline_s = clock() + p.allocation_budget_s
        for n, (flip, swing_deg) in enumerate(variants(grasp)):
            if n and clock() > deadline_s:
                raise StepFailed(f"no arm assignment within the {p.allocation_budget_s:g} s "
                                 f"budget ({n} of {len(variants(grasp))} variants tried): "
                                 + "; ".join(dict.fromkeys(why)))
            g = swung(grasp, float(np.radians(swing_deg)))
            if flip:
                g = dataclasses.replace(g, wrist_flip=True)
            tried = len(why)
            found = self._reachable(alloc, plan, moved, g, move, why)
            if found is not None:
                entry, motions = found
                if flip or swing_deg != 0.0:
                    entry = dataclasses.replace(
                        entry, reason=f"{entry.reason} (tool swung {swing_deg:+.0f} deg about "
                                      f"the wire during the move{', wrist flipped' * flip})")
                return _Allocated(entry, g, move, motions)
            if swing_deg == 0.0 and all("cannot grasp the wire" in w for w in why[tried:]):
                break  # the wire grasp itself fails: no swing of the move helps
        raise StepFailed("no arm assignment works: " + "; ".join(dict.fromkeys(why)))

    def _target_reachable(self, side: Side, plan: PlanEntry, moved: F64) -> bool:
        """Can `side` take the target with the wire moved and the other arm where it is now? A
        quick necessary check: if no arm can, no wire move makes the target reachable."""
        try:
            self.ctx.services.motion.target_grasp(side, joints(self.ctx), 0, plan.scene, moved)
        except WireclearError:
            return False
        return True

    def _within_strain(self, plan: PlanEntry, cand: Candidate, move: F64) -> F64:
        """The move cut to the bending budget at the glands and fingers (models.wire.strain)."""
        p, i = self.ctx.params, int(cand.grasp_index)
        limited = strain_limited(plan.nodes, i, move, p.wire_radius_m, p.move_strain_budget)
        full, cut = float(np.linalg.norm(move)), float(np.linalg.norm(limited))
        if cut >= 0.98 * full:
            return move
        if cut < p.min_move_m:
            raise StepFailed(f"candidate {i}: within the bending budget the wire can move only "
                             f"{1e3 * cut:.0f} mm (of {1e3 * full:.0f} mm)")
        return np.asarray(limited, dtype=float)

    def _check_executed(self, plan: PlanEntry, cand: Candidate, made_m: float) -> None:
        """The move as it will be made (toward the panel dropped, at most max_move_m, never
        taut, within the bending budget) must still clear the target's path by
        `executed_clearance_m`, judged on the candidate's predicted shape scaled down with it
        (`scaled_prediction`; docs/decisions.md, "Executed clearance")."""
        p = self.ctx.params
        i, full = int(cand.grasp_index), float(np.linalg.norm(grasp_displacement(cand)))
        clearance = executed_clearance(plan.result, plan.nodes, cand, made_m, p.wire_radius_m)
        if clearance < p.executed_clearance_m:
            raise StepFailed(f"candidate {i}: the move as made ({1e3 * made_m:.0f} mm of "
                             f"{1e3 * full:.0f} mm) is predicted to clear the path by "
                             f"{1e3 * clearance:.1f} mm (at least "
                             f"{1e3 * p.executed_clearance_m:.0f} mm needed)")

    def _reachable(self, alloc: AllocationLike, plan: PlanEntry, moved: F64, grasp: WireGrasp,
                   move: F64, why: list[str]) -> tuple[AllocationEntry, AllocatedMotions] | None:
        """Check the roles kinematically before anything moves: the wire arm needs a feasible
        wire-grasp motion and the target arm a feasible repository grasp with the wire at
        `moved` (the prediction scaled to the move as made). The allocated roles first, then
        swapped; if neither works this candidate is no good. (The tree's grasp retries and arm
        swap are for grasps that fail when executed; planning failures are deterministic and
        are settled here.) The motions that pass are returned for the skills to execute."""
        motion, q = self.ctx.services.motion, joints(self.ctx)
        for wire_arm, target_arm in ((alloc.wire_arm, alloc.target_arm),
                                     (alloc.target_arm, alloc.wire_arm)):
            key = (wire_arm, bool(getattr(grasp, "wrist_flip", False)))
            if key not in self._grasps:
                self._grasps[key] = motion.wire_grasp_motion(wire_arm, q, grasp, plan.scene)
            reach, approach, planned = self._grasps[key]
            if not (reach.ok and approach.ok):
                bad = reach if not reach.ok else approach
                why.append(f"{wire_arm} cannot grasp the wire: {str(bad.reason)[:120]}")
                continue
            q_grasp = {**q, wire_arm: np.asarray(approach.q_rad, dtype=float)[-1]}
            carry = motion.move_wire(wire_arm, q_grasp, with_move(planned, grasp, move),
                                     plan.scene)
            if not carry.ok:
                why.append(f"{wire_arm} cannot move the wire: {str(carry.reason)[:120]}")
                continue
            q_moved = {**q, wire_arm: np.asarray(carry.q_rad, dtype=float)[-1]}
            # with the wire arm where the move leaves it, holding the wire there. No extra arm
            # margin: the IK's arm-arm margin at execution is met by the target lines'
            # tolerance (models.motion.planner.TARGET_LINE_DEVIATION_M; docs/decisions.md)
            try:
                choice = motion.target_grasp(target_arm, q_moved, 0, plan.scene, moved)
            except WireclearError as exc:
                why.append(f"{target_arm} cannot take the target: {str(exc)[:120]}")
                continue
            reason = str(alloc.reason) if wire_arm == alloc.wire_arm else (
                "swapped: " + "; ".join(why))
            motions = AllocatedMotions(
                wire_arm=wire_arm, target_arm=target_arm, estimate_index=plan.estimate_index,
                q_start_rad=dict(q), to_pregrasp=reach, approach=approach, grasp=planned,
                q_grasped_rad=q_grasp, carry=carry, target=choice)
            return AllocationEntry(wire_arm=wire_arm, target_arm=target_arm,
                                   reason=reason), motions
        return None

    def finish(self) -> None:
        found: _Allocated = self.results["allocate"]
        alloc, grasp, move = found.entry, found.grasp, found.move_m
        self.bb.set(ALLOCATION, alloc)
        self.bb.set(MOTIONS, found.motions)
        choice = self.bb.require(CANDIDATE)
        self.bb.set(GRASP_POSES, WireGraspPoses(
            T_world_pregrasp=np.asarray(grasp.T_world_pregrasp, dtype=float),
            T_world_grasp=np.asarray(grasp.T_world_grasp, dtype=float),
            T_world_postgrasp=np.asarray(grasp.T_world_postgrasp, dtype=float),
            push_vector=np.asarray(choice.candidate.push_vector, dtype=float),
            move_vector_m=move, grasp=grasp))
        self.feedback_message = (f"wire: {alloc.wire_arm} (moves it "
                                 f"{1e3 * float(np.linalg.norm(move)):.0f} mm), "
                                 f"target: {alloc.target_arm}; {alloc.reason}")
