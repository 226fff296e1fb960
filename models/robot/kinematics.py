"""Dual-arm kinematics on the rig URDF with placo (both ViperX 300s arms in one model).

IK is placo's task-space QP: a frame task on the reaching arm's `<side>_ee_pinch`, joint limits
and velocity limits (each solver step moves a joint at most `pi rad/s * dt_s`), the arm-arm and
arm-self collision pairs of `collisions.json` as a hard constraint, and a posture task of weight
1e-6 toward the seed (regularisation without a visible tracking bias, stack-notes). The floating
base and the fingers are masked; with `hold_other=True` the other arm's joints are masked too,
so its tool frame stays exactly where the seed puts it (holding the wire while this arm reaches).

Starts: placo is a local solver, so it is started from the closed-form solutions of the arm
(`models/robot/vx300s_ik.py`, up to 8 branches) nearest the seed first, then from the seed itself.
A start succeeds when the residual is within tolerance and the solution is collision-free; the
first that does is returned. Everything is deterministic (no random restarts). An unreachable
pose returns `success=False` with the best residual and a reason.

Not thread-safe: one instance owns one placo robot state.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt
import placo

from models.errors import InputError
from models.robot.arm_side import SIDES, Side, check_side, other_side
from models.robot.vx300s_ik import analytic_ik

ARM_JOINTS: tuple[str, ...] = (
    "waist", "shoulder", "elbow", "forearm_roll", "wrist_angle", "wrist_rotate",
)
FINGERS: tuple[str, ...] = ("left_finger", "right_finger")
DEFAULT_URDF = Path(__file__).resolve().parent / "vx300s_dual.urdf"
VELOCITY_LIMIT_RAD_S = math.pi
FINGER_HOLD_M = 0.057  # fingers are masked at fully open for self-collision distances


def tool_frame(side: Side) -> str:
    return f"{side}_ee_pinch"


def base_frame(side: Side) -> str:
    return f"{side}_base_link"


@dataclass(frozen=True)
class IKParams:
    max_iterations: int = 30  # solver steps per start
    tol_pos_m: float = 1e-4  # success: position residual
    tol_rot_rad: float = 1e-3  # success: rotation residual
    stop_pos_m: float = 2e-5  # stop iterating below these
    stop_rot_rad: float = 2e-5
    dt_s: float = 0.1  # solver step: velocity limit pi rad/s -> at most 0.31 rad per step
    posture_weight: float = 1e-6
    collision_margin_m: float = 0.005  # placo keeps pairs at least this far apart
    collision_trigger_m: float = 0.02  # pairs closer than this enter the QP
    analytic_starts: bool = True


@dataclass(frozen=True)
class IKResult:
    q: dict[Side, npt.NDArray[np.float64]]  # (6,) per side, ARM_JOINTS order [rad]
    success: bool
    residual_pos_m: float
    residual_rot_rad: float
    reason: str  # "" on success
    min_distance_m: float  # smallest distance among the collision pairs at q [m]
    starts_tried: int


def rotation_angle(R_a: npt.NDArray[np.float64], R_b: npt.NDArray[np.float64]) -> float:
    """Angle [rad] of the rotation taking R_a to R_b."""
    c = (float(np.trace(R_a.T @ R_b)) - 1.0) / 2.0
    return math.acos(min(max(c, -1.0), 1.0))


def _score(r: IKResult) -> float:
    return r.residual_pos_m + 0.1 * r.residual_rot_rad


def _pose(field: str, value: object) -> npt.NDArray[np.float64]:
    T = np.asarray(value, dtype=np.float64)
    if T.shape != (4, 4) or not np.all(np.isfinite(T)):
        raise InputError(field, value, "a finite 4x4 homogeneous transform")
    R = T[:3, :3]
    if np.abs(R.T @ R - np.eye(3)).max() > 1e-6 or np.linalg.det(R) < 0.0:
        raise InputError(field, "non-rotation", "a proper rotation in the top-left 3x3")
    return T


def wrist_flipped(q: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """The other wrist branch of q (ARM_JOINTS order): forearm_roll and wrist_rotate turned by
    pi the other way, wrist_angle negated. Exactly the same tool pose (the wrist axes meet);
    it may lie outside the joint limits."""
    out = np.array(q, dtype=np.float64)
    for i in (3, 5):
        out[i] = out[i] - math.pi if out[i] > 0.0 else out[i] + math.pi
    out[4] = -out[4]
    return out


class DualArmKinematics:
    def __init__(self, urdf_path: str | os.PathLike[str] | None = None,
                 params: IKParams | None = None) -> None:
        path = Path(urdf_path) if urdf_path is not None else DEFAULT_URDF
        if not path.is_file():
            raise InputError("urdf_path", str(path), "an existing URDF file")
        # absolute path: otherwise placo ignores the collisions.json beside it (stack-notes)
        self.urdf_path = path.resolve()
        self.params = params or IKParams()
        self.robot = placo.RobotWrapper(str(self.urdf_path), 0)
        self._idx = {s: np.array([self.robot.get_joint_offset(f"{s}_{j}") for j in ARM_JOINTS])
                     for s in SIDES}
        lim = {s: np.array([self.robot.get_joint_limits(f"{s}_{j}") for j in ARM_JOINTS])
               for s in SIDES}
        self.lower = {s: lim[s][:, 0].copy() for s in SIDES}
        self.upper = {s: lim[s][:, 1].copy() for s in SIDES}
        self.T_world_base = {s: np.array(self._base(s)) for s in SIDES}
        for s in SIDES:
            for f in FINGERS:
                self.robot.set_joint(f"{s}_{f}", FINGER_HOLD_M)
        self._solver = placo.KinematicsSolver(self.robot)
        self._solver.mask_fbase(True)
        self._solver.enable_joint_limits(True)
        self._solver.enable_velocity_limits(True)
        self._solver.dt = self.params.dt_s
        for s in SIDES:
            for f in FINGERS:
                self._solver.mask_dof(f"{s}_{f}")
        self._tasks = {s: self._solver.add_frame_task(tool_frame(s), np.eye(4)) for s in SIDES}
        for s in SIDES:
            self._tasks[s].configure(f"{s}_tool", "soft", 0.0, 0.0)
        self._posture = self._solver.add_joints_task()
        self._posture.configure("posture", "soft", self.params.posture_weight)
        self._collide = self._solver.add_avoid_self_collisions_constraint()
        self._collide.configure("self_collisions", "hard", 1.0)
        self._collide.self_collisions_margin = self.params.collision_margin_m
        self._collide.self_collisions_trigger = self.params.collision_trigger_m
        self._masked: set[str] = set()

    def _base(self, side: Side) -> npt.NDArray[np.float64]:
        self.robot.update_kinematics()
        return np.asarray(self.robot.get_T_world_frame(base_frame(side)), dtype=np.float64)

    # ---- state -------------------------------------------------------------------------
    def _check_q(self, field: str, q: object) -> npt.NDArray[np.float64]:
        arr = np.asarray(q, dtype=np.float64)
        if arr.shape != (6,) or not np.all(np.isfinite(arr)):
            raise InputError(field, q, "a finite (6,) joint vector [rad] in ARM_JOINTS order")
        return arr

    def _set(self, side: Side, q: npt.NDArray[np.float64]) -> None:
        state = self.robot.state.q
        state[self._idx[side]] = q
        self.robot.state.q = state

    def _get(self, side: Side) -> npt.NDArray[np.float64]:
        return np.array(self.robot.state.q[self._idx[side]], dtype=np.float64)

    def set_configuration(self, q: dict[Side, npt.NDArray[np.float64]]) -> None:
        for s in SIDES:
            self._set(s, self._check_q(f"q[{s}]", q[s]))
        self.robot.update_kinematics()

    def fk(self, side: Side, q: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """T_world_tool of `<side>_ee_pinch` at joint vector q (6,)."""
        s = check_side(side)
        self._set(s, self._check_q("q", q))
        self.robot.update_kinematics()
        return np.array(self.robot.get_T_world_frame(tool_frame(s)), dtype=np.float64)

    def frame_pose(self, frame: str) -> npt.NDArray[np.float64]:
        """T_world_frame of any URDF frame at the configuration last set."""
        return np.array(self.robot.get_T_world_frame(frame), dtype=np.float64)

    def min_distance(self, q: dict[Side, npt.NDArray[np.float64]] | None = None) -> float:
        """Smallest distance [m] among the collisions.json pairs (negative = penetration)."""
        if q is not None:
            self.set_configuration(q)
        return min((float(d.min_distance) for d in self.robot.distances()), default=math.inf)

    def min_arm_arm_distance(self, q: dict[Side, npt.NDArray[np.float64]] | None = None) -> float:
        """Smallest distance [m] among the collisions.json pairs that join the two arms."""
        if q is not None:
            self.set_configuration(q)
        geoms = self.robot.collision_model.geometryObjects
        return min((float(d.min_distance) for d in self.robot.distances()
                    if geoms[d.objA].name.split("_", 1)[0] != geoms[d.objB].name.split("_", 1)[0]),
                   default=math.inf)

    def nearest_pair(self, q: dict[Side, npt.NDArray[np.float64]] | None = None
                     ) -> tuple[str, str, float]:
        """The collisions.json pair nearest to contact: (geometry, geometry, distance [m])."""
        if q is not None:
            self.set_configuration(q)
        geoms = self.robot.collision_model.geometryObjects
        best = min(self.robot.distances(), key=lambda d: float(d.min_distance), default=None)
        if best is None:
            return "", "", math.inf
        return geoms[best.objA].name, geoms[best.objB].name, float(best.min_distance)

    def within_limits(self, side: Side, q: npt.ArrayLike) -> bool:
        s = check_side(side)
        arr = np.asarray(q, dtype=np.float64)
        return bool(np.all(arr >= self.lower[s]) and np.all(arr <= self.upper[s]))

    # ---- IK ----------------------------------------------------------------------------
    def _mask(self, names: set[str]) -> None:
        for n in self._masked - names:
            self._solver.unmask_dof(n)
        for n in names - self._masked:
            self._solver.mask_dof(n)
        self._masked = set(names)

    def _errors(self, side: Side, T: npt.NDArray[np.float64]) -> tuple[float, float]:
        Tc = self.robot.get_T_world_frame(tool_frame(side))
        return float(np.linalg.norm(Tc[:3, 3] - T[:3, 3])), rotation_angle(Tc[:3, :3], T[:3, :3])

    def _run(self, side: Side, T: npt.NDArray[np.float64]) -> tuple[float, float, str]:
        p = self.params
        e_pos, e_rot = self._errors(side, T)
        best = e_pos + 0.1 * e_rot
        stall = 0
        for _ in range(p.max_iterations):
            if e_pos <= p.stop_pos_m and e_rot <= p.stop_rot_rad:
                break
            try:
                self._solver.solve(True)
            except RuntimeError as exc:
                return e_pos, e_rot, f"QP failed ({exc})"
            self.robot.update_kinematics()
            e_pos, e_rot = self._errors(side, T)
            score = e_pos + 0.1 * e_rot
            stall = stall + 1 if score > 0.999 * best else 0
            best = min(best, score)
            if stall >= 3:
                break
        return e_pos, e_rot, ""

    def ik(self, side: Side, T_world_tool: npt.ArrayLike,
           q_seed: dict[Side, npt.NDArray[np.float64]], hold_other: bool = True,
           dt_s: float | None = None) -> IKResult:
        """Joints putting `<side>_ee_pinch` at T_world_tool, from q_seed (both arms).

        hold_other=True keeps the other arm's joints at their seed; False lets placo move it
        (posture-regularised toward its seed) if the collision constraint needs room.
        dt_s (default params.dt_s) sets the velocity-limit step: a tracking caller passes its
        sample period so that consecutive solutions respect pi rad/s.
        """
        s = check_side(side)
        o = other_side(s)
        T = _pose("T_world_tool", T_world_tool)
        if not isinstance(q_seed, dict) or set(q_seed) != set(SIDES):
            raise InputError("q_seed", q_seed, "a dict with 'left' and 'right' joint vectors")
        seed = {k: self._check_q(f"q_seed[{k}]", q_seed[k]) for k in SIDES}
        p = self.params
        self._solver.dt = p.dt_s if dt_s is None else float(dt_s)
        masked = {f"{o}_{j}" for j in ARM_JOINTS} if hold_other else set()
        self._mask(masked)
        self._tasks[s].T_world_frame = T
        self._tasks[s].configure(f"{s}_tool", "soft", 1.0, 1.0)
        self._tasks[o].configure(f"{o}_tool", "soft", 0.0, 0.0)
        self._posture.set_joints({f"{k}_{j}": float(seed[k][i])
                                  for k in SIDES for i, j in enumerate(ARM_JOINTS)})
        starts: list[npt.NDArray[np.float64]] = []
        deficit = 0.0
        if p.analytic_starts and dt_s is None:
            T_base_tool = np.linalg.inv(self.T_world_base[s]) @ T
            starts, deficit = analytic_ik(T_base_tool, seed[s])
        starts.append(seed[s])
        best: IKResult | None = None
        for n, q0 in enumerate(starts, start=1):
            self._set(o, seed[o])
            self._set(s, q0)
            self.robot.update_kinematics()
            if n < len(starts) and self.robot.self_collisions(True):
                continue  # a colliding start makes the hard constraint infeasible
            e_pos, e_rot, why = self._run(s, T)
            d_min = self.min_distance()
            q = {k: self._get(k) for k in SIDES}
            ok_pose = e_pos <= p.tol_pos_m and e_rot <= p.tol_rot_rad
            if ok_pose and d_min >= 0.0 and not why:
                return IKResult(q, True, e_pos, e_rot, "", d_min, n)
            if not why:
                why = (f"in collision (min pair distance {d_min * 1e3:.1f} mm)" if ok_pose else
                       f"residual {e_pos * 1e3:.2f} mm / {math.degrees(e_rot):.2f} deg")
            cand = IKResult(q, False, e_pos, e_rot, why, d_min, n)
            if best is None or _score(cand) < _score(best):
                best = cand
        if best is None:  # unreachable by construction (only colliding starts)
            q = {k: seed[k].copy() for k in SIDES}
            best = IKResult(q, False, math.inf, math.inf, "no start", -math.inf, len(starts))
        if not p.analytic_starts or dt_s is not None:
            reason = best.reason
        elif deficit > 0.0:
            reason = f"out of reach: wrist centre {deficit * 1e3:.0f} mm beyond the arm"
        elif len(starts) == 1:
            reason = "no joint-limit-feasible solution; best effort " + best.reason
        else:
            reason = f"all {len(starts) - 1} branches failed; best: {best.reason}"
        return IKResult(best.q, False, best.residual_pos_m, best.residual_rot_rad, reason,
                        best.min_distance_m, len(starts))
