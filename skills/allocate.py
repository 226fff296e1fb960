"""allocate: which arm moves the wire and which takes the target (models.planning.allocation, then
checked:
the target arm must have a feasible target grasp with the wire moved, else the roles swap), how
far the wire is moved (toward the planner's predicted rest, never pulled taut) and the wire
grasp poses for the chosen candidate (models.planning.wire_grasp)."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from models.errors import InputError, WireclearError
from models.wire.reach import taut_limited
from models.wire.strain import strain_limited
from skills.arm_ops import compute, joints
from skills.base import Skill, StepFailed, StepFn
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


def scaled_prediction(nodes: np.ndarray, cand: Any, made_m: float) -> np.ndarray:
    """The candidate's predicted wire scaled to a grasp move of `made_m` (at most its own)."""
    pts = np.asarray(nodes, dtype=float)
    full = float(np.linalg.norm(grasp_displacement(cand)))
    scale = min(made_m / full, 1.0) if full > 1e-9 else 0.0
    return np.asarray(pts + (np.asarray(cand.final_nodes, dtype=float) - pts) * scale,
                      dtype=float)


def executed_clearance(result: Any, nodes: np.ndarray, cand: Any, made_m: float,
                       radius_m: float) -> float:
    """Clearance [m] from the target's path (`result.clearance_of`, a PlanResult) of the
    candidate's predicted wire scaled to a grasp move of `made_m`."""
    return float(result.clearance_of(scaled_prediction(nodes, cand, made_m), radius_m))


def capped_move(nodes: np.ndarray, cand: Any, params: Any,
                out_axis: np.ndarray | None = None) -> np.ndarray:
    """The grasp node's move toward the candidate's predicted rest, at most max_move_m and
    never pulling the wire taut (`taut_limited`). With `out_axis` (the unit normal out of the
    panel) the part of the move toward the panel is dropped: clearing is judged across that
    axis, and driving the grasp deeper only drives the fingertips, which reach past the wire,
    into the target or the panel behind it (measured: 71 mm of a 80 mm move went that way, and
    every arm's fingers hit the target). Reach candidates (solver "tent") keep their part
    toward the panel: they stop at ReachLimits.depth_floor_m in front of the target."""
    move = grasp_displacement(cand)
    # reach candidates were planned within the limits, toward the panel only down to the
    # depth floor (models.wire.reach.longest_move): their move is kept as planned there
    if out_axis is not None and getattr(cand, "solver", "") != "tent":
        n = np.asarray(out_axis, dtype=float)
        n = n / max(float(np.linalg.norm(n)), 1e-12)
        toward = float(move @ n)
        if toward < 0.0:
            move = move - toward * n
    norm = float(np.linalg.norm(move))
    if norm > params.max_move_m:
        move = move * (params.max_move_m / norm)
    return taut_limited(nodes, int(cand.grasp_index), move, params.taut_fraction)


# Swings tried, in order, when the wire arm's straight move leaves no arm assignment: the tool
# turned about the wire (its z axis, along the wire's tangent at the grasp) during the move, so
# its wrist and forearm swing out of the target arm's way while the fingers keep the wire.
SWINGS_DEG = (0.0, 30.0, -30.0, 55.0, -55.0)


def _variants(grasp: Any) -> list[tuple[bool, float]]:
    """(wrist flip, swing [deg]) in the order tried: the plain straight move first (the
    thesis's), then swung, then the same on the other wrist branch (a turning move can run the
    wrist's roll joints into their limits on one branch and not on the other). Grasps that
    cannot flip (no `wrist_flip` field) get the swings only."""
    flips = (False, True) if (dataclasses.is_dataclass(grasp) and not isinstance(grasp, type)
                              and "wrist_flip" in {f.name for f in dataclasses.fields(grasp)}) \
        else (False,)
    return [(f, sw) for f in flips for sw in SWINGS_DEG]


def _rot_z(angle_rad: float) -> np.ndarray:
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def swung(grasp: Any, swing_rad: float) -> Any:
    """`grasp` with its post-grasp pose turned by `swing_rad` about the tool's z axis (the
    wire), from the grasp's orientation; its position unchanged."""
    if not dataclasses.is_dataclass(grasp) or isinstance(grasp, type):
        return grasp
    T_post = np.array(getattr(grasp, "T_world_postgrasp"), dtype=float)  # noqa: B009
    R_grasp = np.asarray(getattr(grasp, "T_world_grasp"), dtype=float)[:3, :3]  # noqa: B009
    T_post[:3, :3] = R_grasp @ _rot_z(swing_rad)
    return dataclasses.replace(grasp, T_world_postgrasp=T_post)


def _relative_rotation(grasp: Any) -> np.ndarray:
    """The post-grasp orientation in the grasp's tool frame (identity: no swing)."""
    try:
        T_g = np.asarray(getattr(grasp, "T_world_grasp"), dtype=float)  # noqa: B009
        T_p = np.asarray(getattr(grasp, "T_world_postgrasp"), dtype=float)  # noqa: B009
    except AttributeError:
        return np.eye(3)
    if T_g.shape != (4, 4) or T_p.shape != (4, 4):
        return np.eye(3)
    return np.asarray(T_g[:3, :3].T @ T_p[:3, :3], dtype=float)


def with_move(actual: Any, asked: Any, move: np.ndarray) -> Any:
    """The grasp as motion planned it (maybe shallower than asked), its post-grasp pose moved
    from its grasp pose by `move` and turned as `asked`'s post-grasp is turned from its grasp
    (a swing chosen by Allocate; none by default)."""
    grasp: Any = actual if actual is not None else asked
    if not dataclasses.is_dataclass(grasp) or isinstance(grasp, type):
        return grasp
    T_post: np.ndarray = np.array(getattr(grasp, "T_world_grasp"), dtype=float)  # noqa: B009
    T_post[:3, 3] += np.asarray(move, dtype=float)
    T_post[:3, :3] = T_post[:3, :3] @ _relative_rotation(asked)
    return dataclasses.replace(grasp, T_world_postgrasp=T_post)


def panel_out(scene: Any) -> np.ndarray | None:
    """The unit normal out of the panel (the target's removal direction), None if unknown."""
    target = getattr(scene, "target", None)
    axis = getattr(target, "grasp_axis_world", None)
    return None if axis is None else np.asarray(axis, dtype=float)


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
        self._grasps: dict[tuple[str, bool], Any] = {}

    def steps(self) -> Sequence[tuple[str, StepFn]]:
        return [("allocate", self._allocate)]

    def _allocate(self) -> Op:
        plan, choice = self.bb.require(PLAN), self.bb.require(CANDIDATE)
        return compute(self.ctx, "allocate", self._compute, plan, choice.candidate)

    def _compute(self, plan: Any, cand: Any) -> tuple[Any, Any, np.ndarray]:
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
        target = target_position(self.ctx.rig.world_model)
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
        self._grasps = {}  # wire grasp motions by (arm, wrist flip): a swing changes the move only
        for flip, swing_deg in _variants(grasp):
            g = swung(grasp, float(np.radians(swing_deg)))
            if flip:
                g = dataclasses.replace(g, wrist_flip=True)
            tried = len(why)
            entry = self._reachable(alloc, plan, moved, g, move, why)
            if entry is not None:
                if flip or swing_deg != 0.0:
                    entry = dataclasses.replace(
                        entry, reason=f"{entry.reason} (tool swung {swing_deg:+.0f} deg about "
                                      f"the wire during the move{', wrist flipped' * flip})")
                return entry, g, move
            if swing_deg == 0.0 and all("cannot grasp the wire" in w for w in why[tried:]):
                break  # the wire grasp itself fails: no swing of the move helps
        raise StepFailed("no arm assignment works: " + "; ".join(dict.fromkeys(why)))

    def _target_reachable(self, side: str, plan: Any, moved: np.ndarray) -> bool:
        """Can `side` take the target with the wire moved and the other arm where it is now? A
        quick necessary check: if no arm can, no wire move makes the target reachable."""
        try:
            self.ctx.services.motion.target_grasp(side, joints(self.ctx), 0, plan.scene, moved)
        except WireclearError:
            return False
        return True

    def _within_strain(self, plan: Any, cand: Any, move: np.ndarray) -> np.ndarray:
        """The move cut to the bending budget at the glands and fingers (models.wire.strain)."""
        p, i = self.ctx.params, int(cand.grasp_index)
        limited = strain_limited(plan.nodes, i, move, p.wire_radius_m, p.move_strain_budget)
        full, cut = float(np.linalg.norm(move)), float(np.linalg.norm(limited))
        if cut >= 0.98 * full:
            return move
        if cut < p.min_move_m:
            raise StepFailed(f"candidate {i}: within the bending budget the wire can move only "
                             f"{1e3 * cut:.0f} mm (of {1e3 * full:.0f} mm)")
        return limited

    def _check_executed(self, plan: Any, cand: Any, made_m: float) -> None:
        """The move as it will be made (toward the panel dropped, at most max_move_m, never
        taut, within the bending budget) must still clear the target's path by
        `executed_clearance_m`, judged on the candidate's predicted shape scaled down with it
        (`scaled_prediction`). On the 137 executed moves of a full run (2db633f) the scaled
        prediction and the wire seen after the move agreed on clear / blocked in 131 (median
        clearance error 3.8 mm); a spring-model rest shape with the grasped node held (tried)
        agreed in 99 (16 mm)."""
        p = self.ctx.params
        i, full = int(cand.grasp_index), float(np.linalg.norm(grasp_displacement(cand)))
        clearance = executed_clearance(plan.result, plan.nodes, cand, made_m, p.wire_radius_m)
        if clearance < p.executed_clearance_m:
            raise StepFailed(f"candidate {i}: the move as made ({1e3 * made_m:.0f} mm of "
                             f"{1e3 * full:.0f} mm) is predicted to clear the path by "
                             f"{1e3 * clearance:.1f} mm (at least "
                             f"{1e3 * p.executed_clearance_m:.0f} mm needed)")

    def _reachable(self, alloc: Any, plan: Any, moved: np.ndarray, grasp: Any,
                   move: np.ndarray, why: list[str]) -> AllocationEntry | None:
        """Check the roles kinematically before anything moves: the wire arm needs a feasible
        wire-grasp motion and the target arm a feasible repository grasp with the wire at
        `moved` (the prediction scaled to the move as made). The allocated roles first, then
        swapped; if neither works this candidate is no good. (The tree's grasp retries and arm
        swap are for grasps that fail when executed; planning failures are deterministic and
        are settled here.)"""
        motion, q = self.ctx.services.motion, joints(self.ctx)
        for wire_arm, target_arm in ((alloc.wire_arm, alloc.target_arm),
                                     (alloc.target_arm, alloc.wire_arm)):
            key = (str(wire_arm), bool(getattr(grasp, "wrist_flip", False)))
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
            # margin: 15 mm, tried on a full run, rejected candidates whose target grasp then
            # succeeded; the IK's arm-arm margin at execution is met by the target lines'
            # tolerance (models.motion.planner.TARGET_LINE_DEVIATION_M)
            try:
                motion.target_grasp(target_arm, q_moved, 0, plan.scene, moved)
            except WireclearError as exc:
                why.append(f"{target_arm} cannot take the target: {str(exc)[:120]}")
                continue
            reason = str(alloc.reason) if wire_arm == alloc.wire_arm else (
                "swapped: " + "; ".join(why))
            return AllocationEntry(wire_arm=wire_arm, target_arm=target_arm, reason=reason)
        return None

    def finish(self) -> None:
        alloc, grasp, move = self.results["allocate"]
        self.bb.set(ALLOCATION, alloc)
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
