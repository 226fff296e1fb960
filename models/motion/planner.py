"""Motion facade: one arm's collision-checked trajectories, the other arm held where it is.

`MotionPlanner(kinematics, scene)` plans for one side at a time and returns a frozen
`TrajectoryPlan(t_s, q_rad, ok, reason)` for that side (the other side's joints stay at their
given values throughout). Every trajectory is checked with FCL against the scene, the wire (if
known) and the other arm, with no arm point moving more than 1 cm between checks.

- `joint_move`: direct joint-space move, else a raised/retracted waypoint, else RRT-Connect
  (models/motion/path_planner.py), timed by ruckig (stop-and-go at waypoints).
- `cartesian_line`: a straight tool line (models/motion/cartesian.py).
- `plan_wire_grasp_motion`: joint move to the wire pre-grasp, then the straight approach along
  the tool's x axis to the grasp (the gripper may touch the wire on that line only). A grasp
  with `wrist_flip` reaches the pre-grasp on the other wrist branch (same tool pose): the
  wrist's roll joints then start away from their limits for a move that turns the tool.
- `plan_move_wire`: the grasp -> post-grasp line along the push vector, turning the tool as the
  post-grasp is turned from the grasp (the wire travels with the gripper, so it is not an
  obstacle on that line).
- `plan_target_grasp`: predefined grasps (models/motion/target_grasp.py) tried in order until
  one has IK solutions and collision-free approach, grasp and extraction with the wire in its
  moved position and the other arm holding it.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from models.errors import InputError
from models.geometry.collision import environment_from_scene
from models.geometry.scene import Scene
from models.motion.arm_collision import (
    ARM_ARM_CLEARANCE_M,
    ArmCollisionChecker,
    CollisionResult,
    WireNodes,
)
from models.motion.cartesian import CartesianLimits, cartesian_line
from models.motion.path_planner import JointPathPlanner, PlannerParams
from models.motion.target_grasp import grasp_candidates
from models.motion.trajectory import waypoint_trajectory
from models.planning.wire_grasp import (
    WireGrasp,
    pregrasp_distance,
    shallower,
    with_pregrasp_distance,
)
from models.robot.arm_side import SIDES, Side, check_side, other_side
from models.robot.kinematics import DualArmKinematics, IKResult, wrist_flipped


@dataclass(frozen=True)
class TrajectoryPlan:
    t_s: npt.NDArray[np.float64]  # (M,)
    q_rad: npt.NDArray[np.float64]  # (M, 6) of `side`
    ok: bool
    reason: str
    side: str = ""
    method: str = ""  # "direct" | "waypoint" | "rrt_connect" | "line" | ...
    compute_ms: float = 0.0

    @property
    def q_end(self) -> npt.NDArray[np.float64]:
        return np.asarray(self.q_rad[-1], dtype=np.float64)


@dataclass(frozen=True)
class GraspMotion:
    """A multi-stage motion: stages in execution order; ok only if every stage is."""

    stages: tuple[tuple[str, TrajectoryPlan], ...]
    ok: bool
    reason: str
    grasp_name: str = ""
    tried: tuple[tuple[str, str], ...] = field(default_factory=tuple)  # (grasp, why rejected)
    compute_ms: float = 0.0
    grasp: WireGrasp | None = None  # wire grasps: the grasp planned (maybe shallower)


WIRE_MARGIN_M = 0.01  # clearance kept from the wire estimate (3D error ~1 cm, thesis Table 1-6)
PINCH_OFFSETS_M = (0.0, 0.010, 0.016)  # wire grasps retried shallower (fingertips)
SHORT_PREGRASPS_M = (0.05, 0.03)  # then with a shorter approach
# the wire-moving line only has to carry the wire near the planned rest: a few mm off the line
# (IK residual near the arm's limits) do not matter there, unlike on a grasp approach
WIRE_MOVE_DEVIATION_M = 0.006
WIRE_MOVE_LIFTS_M = (0.04, 0.07)  # a wire move whose fingers collide is retried out and back
# the target arm's pre-grasp and its approach and extraction lines: the fingers open 31 mm
# wider than the 50.8 mm cube on each side, so a few mm off do not matter. Measured: with the
# wire arm near, the IK's 5 mm arm-arm margin (models/robot/kinematics.py, a hard constraint)
# held the tool 2.0 - 5.0 mm off its pose, failing the 2 mm line check once the wire arm stood a
# little differently from allocation time; the arms then keep their margin and the tool strays
# instead
TARGET_LINE_DEVIATION_M = 0.006


def _fail(side: Side, q: npt.NDArray[np.float64], reason: str, method: str = "") -> TrajectoryPlan:
    return TrajectoryPlan(np.zeros(1), q[None, :].copy(), False, reason, side, method)


def _tally(tried: list[tuple[str, str]]) -> str:
    """The rest of the rejected grasps, counted by what stopped them (the reason's stage and
    kind: 'approach: line collides', 'pre-grasp IK: all 4 branches failed', ...)."""
    if not tried:
        return ""
    kinds: dict[str, int] = {}
    for _name, reason in tried:
        head = ":".join(reason.split(":")[:2]).split(" at ")[0].split(";")[0].strip()
        kinds[head] = kinds.get(head, 0) + 1
    return " (and " + ", ".join(f"{n} x {k}" for k, n in kinds.items()) + ")"


class MotionPlanner:
    def __init__(self, kinematics: DualArmKinematics, scene: Scene,
                 planner_params: PlannerParams | None = None,
                 line_limits: CartesianLimits | None = None,
                 wire_margin_m: float = WIRE_MARGIN_M) -> None:
        self.kin = kinematics
        self.scene = scene
        self.checker = ArmCollisionChecker(kinematics, environment_from_scene(scene))
        self.paths = JointPathPlanner(self.checker, planner_params)
        self.line_limits = line_limits or CartesianLimits()
        if not (np.isfinite(wire_margin_m) and wire_margin_m >= 0.0):
            raise InputError("wire_margin_m", wire_margin_m, "a finite margin >= 0 m")
        # the wire is known only as well as it is seen: keep the arms this far from its estimate
        self.wire_radius_m = (scene.wire.radius_m if scene.wire is not None else 0.0) \
            + wire_margin_m
        self.set_wire(scene.wire.nodes_m if scene.wire is not None else None)

    def set_wire(self, nodes: WireNodes | None) -> None:
        """The wire's current (or predicted) nodes (N, 3), or several chains (say the latest
        estimate and the planner's prediction), checked as spheres; None = no wire."""
        self.checker.set_wire(nodes, self.wire_radius_m)

    @staticmethod
    def _q(q: Mapping[Side, npt.ArrayLike]) -> dict[Side, npt.NDArray[np.float64]]:
        if not isinstance(q, Mapping) or set(q) != set(SIDES):
            raise InputError("q_start", q, "a dict with 'left' and 'right' joint vectors")
        return {k: np.asarray(q[k], dtype=np.float64).copy() for k in SIDES}

    # ---- primitives ---------------------------------------------------------------------
    def joint_move(self, side: Side, q_start: Mapping[Side, npt.ArrayLike], q_goal: npt.ArrayLike,
                   holding_wire: Side | None = None,
                   grasping_target: Side | None = None) -> TrajectoryPlan:
        t0 = time.perf_counter()
        s = check_side(side)
        q = self._q(q_start)
        qg = np.asarray(q_goal, dtype=np.float64)
        if qg.shape != (6,) or not np.all(np.isfinite(qg)):
            raise InputError("q_goal", q_goal, "a finite (6,) joint vector [rad]")
        path = self.paths.plan(s, q[s], qg, q[other_side(s)], holding_wire, grasping_target)
        ms = (time.perf_counter() - t0) * 1e3
        if not path.ok:
            return _fail(s, q[s], path.reason, path.method)
        tr = waypoint_trajectory(path.waypoints)
        return TrajectoryPlan(tr.t_s, tr.q_rad, True, "", s, path.method, ms)

    def cartesian_line(self, side: Side, q_start: Mapping[Side, npt.ArrayLike],
                       T_world_goal: npt.ArrayLike, holding_wire: Side | None = None,
                       grasping_target: Side | None = None,
                       limits: CartesianLimits | None = None) -> TrajectoryPlan:
        t0 = time.perf_counter()
        s = check_side(side)
        q = self._q(q_start)
        if limits is None:  # lines of the arm taking the target may stray a little more
            limits = self.line_limits if grasping_target != s else dataclasses.replace(
                self.line_limits, max_deviation_m=max(self.line_limits.max_deviation_m,
                                                      TARGET_LINE_DEVIATION_M))
        line = cartesian_line(self.kin, s, q, T_world_goal, limits)
        if not line.ok:
            return _fail(s, q[s], line.reason, "line")
        ok, i, res = self.checker.check_path(s, line.q_rad, q[other_side(s)], holding_wire,
                                             grasping_target)
        ms = (time.perf_counter() - t0) * 1e3
        if not ok and res is not None:
            return _fail(s, q[s], f"line collides at t={line.t_s[i]:.2f} s: {contacts(res)}",
                         "line")
        return TrajectoryPlan(line.t_s, line.q_rad, True, "", s, "line", ms)

    # ---- skills' motions ------------------------------------------------------------------
    def plan_wire_grasp_motion(self, side: Side, q_start: Mapping[Side, npt.ArrayLike],
                               grasp: WireGrasp) -> GraspMotion:
        """Reach the pre-grasp, then the approach line. If the fingertips would hit something
        beyond the wire (the target or the panel just behind it), the grasp is retried shallower
        (`PINCH_OFFSETS_M`: the wire nearer the fingertips); a pre-grasp that cannot be reached
        is retried closer (`SHORT_PREGRASPS_M`). The grasp actually planned is in
        `GraspMotion.grasp`, the variant in `grasp_name`."""
        t0 = time.perf_counter()
        s = check_side(side)
        o = other_side(s)
        q0 = self._q(q_start)
        tried: list[tuple[str, str]] = []
        own = pregrasp_distance(grasp)
        pres = [own] + [d for d in SHORT_PREGRASPS_M if d < own - 1e-9]
        for off in PINCH_OFFSETS_M:
            for pre in pres:
                g = shallower(grasp, off) if off > 0.0 else grasp
                if pre != own:
                    g = with_pregrasp_distance(g, pre)
                label = f"offset {off * 1e3:.0f} mm, pre-grasp {pre * 1e3:.0f} mm"
                ik = self.kin.ik(s, g.T_world_pregrasp, q0, hold_other=True)
                if not ik.success:
                    tried.append((label, f"pre-grasp IK: {ik.reason}"))
                    continue
                if grasp.wrist_flip:
                    flipped = self._flip(s, ik.q)
                    if flipped is None:
                        tried.append((label, "pre-grasp: the other wrist branch is out of "
                                             "limits or in collision"))
                        continue
                    ik = dataclasses.replace(ik, q=flipped)
                # the cheap straight approach first, the (maybe sampling) reach last
                line = self.cartesian_line(s, {s: ik.q[s], o: q0[o]}, g.T_world_grasp,
                                           holding_wire=s)
                if not line.ok:
                    tried.append((label, line.reason))
                    continue
                reach = self.joint_move(s, q0, ik.q[s])
                if not reach.ok:
                    tried.append((label, f"reach: {reach.reason}"))
                    continue
                ms = (time.perf_counter() - t0) * 1e3
                return GraspMotion((("reach", reach), ("approach", line)), True, "", label,
                                   tuple(tried), ms, g)
        ms = (time.perf_counter() - t0) * 1e3
        why = "wire grasp infeasible: " + "; ".join(f"{n}: {r}" for n, r in tried)
        return GraspMotion((("reach", _fail(s, q0[s], why)),), False, why, "", tuple(tried), ms)

    def _flip(self, side: Side, q: Mapping[Side, npt.NDArray[np.float64]]
              ) -> dict[Side, npt.NDArray[np.float64]] | None:
        """q with `side` on its other wrist branch (same tool pose), None when that is out of
        the joint limits or the arms collide there."""
        qf = wrist_flipped(q[side])
        if not self.kin.within_limits(side, qf):
            return None
        out = {**q, side: qf}
        if self.kin.min_distance(out) < 0.0:
            return None
        return out

    def plan_move_wire(self, side: Side, q_start: Mapping[Side, npt.ArrayLike],
                       grasp: WireGrasp) -> TrajectoryPlan:
        """The wire-moving line: from the tool's current pose (the grasp, possibly the shallower
        one `plan_wire_grasp_motion` chose) by the grasp's grasp -> post-grasp displacement and
        rotation (the rotation in the tool's frame; none when the post-grasp keeps the grasp's
        orientation, the thesis's move)."""
        s = check_side(side)
        q = self._q(q_start)
        T_goal = self.kin.fk(s, q[s])
        T_goal[:3, 3] += grasp.T_world_postgrasp[:3, 3] - grasp.T_world_grasp[:3, 3]
        # a post-grasp turned from the grasp (a swing about the wire, see skills/allocate.py)
        # turns the tool the same way, in its own frame
        R_rel = grasp.T_world_grasp[:3, :3].T @ grasp.T_world_postgrasp[:3, :3]
        T_goal[:3, :3] = T_goal[:3, :3] @ R_rel
        saved = self.checker.wire_nodes
        self.set_wire(None)  # the wire moves with the gripper
        limits = dataclasses.replace(self.line_limits, max_deviation_m=max(
            self.line_limits.max_deviation_m, WIRE_MOVE_DEVIATION_M))
        try:
            direct = self.cartesian_line(s, q, T_goal, limits=limits)
            if direct.ok or "collides" not in direct.reason:
                return direct
            for lift in WIRE_MOVE_LIFTS_M:  # the fingers hit something (the target) on the way
                lifted = self._lifted_move(s, q, T_goal, lift, limits)
                if lifted.ok:
                    return lifted
            return direct
        finally:
            self.set_wire(saved)

    def _lifted_move(self, side: Side, q: dict[Side, npt.NDArray[np.float64]],
                     T_goal: npt.NDArray[np.float64], lift_m: float,
                     limits: CartesianLimits) -> TrajectoryPlan:
        """The wire move in three straight lines, stopping between them: out along the tool's
        approach axis by `lift_m` (the fingertips leave the target's depth), across to above
        the goal, and in to the goal, so the wire ends where the straight move would put it."""
        T0 = self.kin.fk(side, q[side])
        out0, out1 = T0.copy(), T_goal.copy()
        out0[:3, 3] -= lift_m * T0[:3, 0]
        out1[:3, 3] -= lift_m * T_goal[:3, 0]
        parts: list[TrajectoryPlan] = []
        qs = dict(q)
        for T in (out0, out1, T_goal):
            part = self.cartesian_line(side, qs, T, limits=limits)
            if not part.ok:
                return _fail(side, q[side], f"lifted by {lift_m * 1e3:.0f} mm: {part.reason}",
                             "lifted")
            parts.append(part)
            qs = {**qs, side: part.q_end}
        t_s, q_rad, t_end = [parts[0].t_s], [parts[0].q_rad], float(parts[0].t_s[-1])
        for part in parts[1:]:
            t_s.append(part.t_s[1:] + t_end)
            q_rad.append(part.q_rad[1:])
            t_end += float(part.t_s[-1])
        return TrajectoryPlan(np.concatenate(t_s), np.concatenate(q_rad), True, "", side,
                              f"lifted {lift_m * 1e3:.0f} mm",
                              sum(p.compute_ms for p in parts))

    def _near_pregrasp(self, ik: IKResult) -> bool:
        """A target pre-grasp the IK reached only within TARGET_LINE_DEVIATION_M (and the line
        rotation limit), collision-free: near enough, the approach line starts from there."""
        return (ik.residual_pos_m <= TARGET_LINE_DEVIATION_M
                and ik.residual_rot_rad <= self.line_limits.max_rot_error_rad
                and ik.min_distance_m >= 0.0)

    def plan_target_grasp(self, side: Side, q_start: Mapping[Side, npt.ArrayLike],
                          moved_wire_nodes: WireNodes | None = None,
                          max_candidates: int | None = None, skip: int = 0) -> GraspMotion:
        """Grasp and extract the target with `side` while the other arm holds the wire.

        `skip` passes over the first `skip` feasible grasps (a retry after one failed).
        `moved_wire_nodes`, when given, becomes this planner's wire from now on (`set_wire`):
        after the move that is where the wire is, for the later release and retreat too."""
        t0 = time.perf_counter()
        s = check_side(side)
        q = self._q(q_start)
        if moved_wire_nodes is not None:
            self.set_wire(moved_wire_nodes)
        o = other_side(s)
        tried: list[tuple[str, str]] = []
        cands = grasp_candidates(self.scene.target)
        for c in cands[:max_candidates]:
            ik = self.kin.ik(s, c.T_world_pregrasp, q, hold_other=True)
            if not (ik.success or self._near_pregrasp(ik)):
                tried.append((c.name, f"pre-grasp IK: {ik.reason}"))
                continue
            q1 = {s: ik.q[s], o: q[o]}
            app = self.cartesian_line(s, q1, c.T_world_grasp, o, s)
            if not app.ok:
                tried.append((c.name, f"approach: {app.reason}"))
                continue
            q2 = {s: app.q_end, o: q[o]}
            tgt = self.scene.target
            T_world_target = np.eye(4)
            T_world_target[:3, :3] = tgt.R_world_target
            T_world_target[:3, 3] = tgt.position_m
            self.checker.carry(s, tgt.size_m, np.linalg.inv(c.T_world_grasp) @ T_world_target)
            try:
                ext = self.cartesian_line(s, q2, c.T_world_postgrasp, o, s)
            finally:
                self.checker.carry(None)
            if not ext.ok:
                tried.append((c.name, f"extraction: {ext.reason}"))
                continue
            reach = self.joint_move(s, q, ik.q[s], holding_wire=o)
            if not reach.ok:
                tried.append((c.name, f"reach: {reach.reason}"))
                continue
            if skip > 0:
                skip -= 1
                tried.append((c.name, "feasible, skipped"))
                continue
            ms = (time.perf_counter() - t0) * 1e3
            return GraspMotion((("reach", reach), ("approach", app), ("extract", ext)), True,
                               "", c.name, tuple(tried), ms)
        ms = (time.perf_counter() - t0) * 1e3
        why = (f"no feasible target grasp among {len(tried)}: "
               + "; ".join(f"{n}: {r}" for n, r in tried[:3]) + _tally(tried[3:]))
        return GraspMotion((("reach", _fail(s, q[s], why)),), False, why, "", tuple(tried), ms)


def contacts(res: CollisionResult) -> str:
    """What a failed check hit: the contact pairs, else the arm-arm clearance or the arms'
    self-collision distance that failed it (a check with no contact pair fails on those)."""
    if res.hits:
        return str(res.hits[:3])
    if res.min_arm_arm_distance_m < ARM_ARM_CLEARANCE_M:
        return (f"the arms {1e3 * res.min_arm_arm_distance_m:.1f} mm apart (at least "
                f"{1e3 * ARM_ARM_CLEARANCE_M:.0f} mm)")
    return f"an arm in self-collision ({1e3 * res.min_pair_distance_m:.1f} mm)"
