"""Wire grasp planner (thesis 3.5.1, eqs 44-46, Algorithm 3, errata 14-15).

Frames
------
- TNB at the grasp node: tangent T from the neighbouring nodes, B = d1 x d2 / |.|, N = B x T
  (eqs 37-39), with the errata-11 fallback normal where the wire is straight.
- Thesis end-effector frame ("ee"): `R_world_ee = [N B T]` (eq 44): x_ee = N, y_ee = B, z_ee = T.
  It is then rotated about z_ee so that y_ee is as parallel to the push vector as possible
  (eq 45) while x_ee points away from the robots (eq 46, x_ee . x_world >= 0).
- Tool frame (`<side>_ee_pinch` in the URDF, ViperX convention): x_tool is the finger direction
  (the gripper approaches along +x_tool), the fingers slide along y_tool, z_tool = x_tool x
  y_tool. The thesis's ee frame maps onto it with `R_EE_TOOL = I`: the wire (z_ee) lies across
  the finger gap, the push (y_ee) is the closing direction so a finger pad pushes the wire, and
  x_ee (eq 46) is the approach direction, toward the panel. `R_world_tool = R_world_ee @
  R_EE_TOOL`; every pose returned below is `T_world_tool` (what `DualArmKinematics.ik` takes).

Methods for the rotation about z_ee
-----------------------------------
- "closed_form" (errata 14): y_ee = s * normalise(v - (v.T) T); x_ee = y_ee x z_ee, with the sign
  s in {+1, -1} chosen so x_ee . x_world >= 0. The two signs give opposite values of
  x_ee . x_world, so one of them always satisfies eq 46: the closed form is never infeasible.
  Ties (|x_ee . x_world| < 1e-9, the tangent in the plane spanned by x_world and v) take the sign
  with y_ee . v >= 0. Degenerate push (v parallel to T, eq 45 cannot be helped by any
  rotation): x_ee = the projection of x_world onto the plane normal to T (best for eq 46); if T
  is also parallel to x_world, y_ee keeps the frame's B.
- "sweep": Algorithm 3's loops (0.5 deg steps about z_ee, 360/0.5 of them per level, threshold
  0.01 loosened by 0.01), keeping the best feasible rotation of the first level that has one.
  It agrees with the closed form within the 0.5 deg step (tested).
- "thesis": Algorithm 3 literally: the FIRST rotation that satisfies both constraints. With the
  0.01 threshold it may stop up to acos(0.99) = 8.1 deg before the best alignment.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Literal

import numpy as np
import numpy.typing as npt

from models.errors import InputError, PlanningError
from models.geometry.frenet import frenet_frames
from models.robot.generate_urdf import FINGER_LIMITS_M, FINGER_PAD_INSET_M

Method = Literal["closed_form", "sweep", "thesis"]
METHODS: tuple[str, ...] = ("closed_form", "sweep", "thesis")

R_EE_TOOL = np.eye(3)  # thesis ee frame -> ViperX tool frame (see module docstring)
APPROACH_AXIS_TOOL = np.array([1.0, 0.0, 0.0])  # the gripper approaches along +x_tool
X_WORLD = np.array([1.0, 0.0, 0.0])
PAD_HALF_LENGTH_M = 0.0225  # the rig's finger pads: 0.045 m along x_tool, centred on the pinch
_EPS = 1e-9

FINGER_MIN_M, FINGER_MAX_M = FINGER_LIMITS_M  # finger joint: distance from the centre line


@dataclass(frozen=True)
class GripperCommand:
    """Open wide, then close until the squeeze reaches `max_force_N` (thickness is unknown)."""

    open_finger_m: float = FINGER_MAX_M  # finger joint value when open (fully) [m]
    max_force_N: float = 5.0  # squeeze limit while closing [N] (slip ~0.5 mm at 5 N, notes)

    @property
    def open_width_m(self) -> float:
        """Pad-to-pad opening [m] (the rig's pads sit FINGER_PAD_INSET_M inboard)."""
        return 2.0 * (self.open_finger_m - FINGER_PAD_INSET_M)


@dataclass(frozen=True)
class GraspParams:
    pregrasp_distance_m: float = 0.08  # back-off along the approach axis before the grasp [m]
    move_distance_m: float = 0.10  # post-grasp: how far the wire is moved along the push [m]
    resolution_deg: float = 0.5  # Algorithm 3 step
    threshold0: float = 0.01  # Algorithm 3 initial threshold on 1 - |y_ee . v_push|
    threshold_step: float = 0.01  # Algorithm 3 loosening step
    fallback_normal: tuple[float, float, float] = (1.0, 0.0, 0.0)  # errata 11: toward the panel
    gripper: GripperCommand = field(default_factory=GripperCommand)


@dataclass(frozen=True)
class WireGrasp:
    R_world_ee: npt.NDArray[np.float64]  # (3,3) thesis ee frame after the correction
    R_world_tool: npt.NDArray[np.float64]  # (3,3) `<side>_ee_pinch` orientation at the grasp
    T_world_pregrasp: npt.NDArray[np.float64]  # (4,4) tool pose before the approach
    T_world_grasp: npt.NDArray[np.float64]  # (4,4) tool pose closing on the wire
    T_world_postgrasp: npt.NDArray[np.float64]  # (4,4) tool pose after moving the wire
    approach_world: npt.NDArray[np.float64]  # (3,) unit, the approach direction
    push_world: npt.NDArray[np.float64]  # (3,) unit push vector
    tangent: npt.NDArray[np.float64]  # (3,) T
    normal: npt.NDArray[np.float64]  # (3,) N
    binormal: npt.NDArray[np.float64]  # (3,) B
    rotation_deg: float  # rotation about z_ee applied to [N B T], in [0, 360)
    alignment: float  # |y_ee . v_push| reached (eq 45 asks for 1)
    threshold: float  # Algorithm 3 threshold that succeeded (nan for the closed form)
    degenerate_frame: bool  # the TNB frame used the fallback normal (straight wire)
    method: str
    gripper: GripperCommand
    pinch_offset_m: float = 0.0  # tool point short of the wire along the approach [m]
    wrist_flip: bool = False  # reach the pre-grasp on the other wrist branch (motion planning)


def _unit(v: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    return v / float(np.linalg.norm(v))


def tnb_at_node(
    nodes: npt.NDArray[np.float64], index: int, fallback_normal: npt.NDArray[np.float64]
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.float64], bool]:
    """(T, N, B, degenerate) at a node: derivatives of the chain by local finite differences
    (central where possible), frame by `models.geometry.frenet.frenet_frames` (eqs 37-39, errata
    11)."""
    n = nodes.shape[0]
    i0, i1 = max(index - 1, 0), min(index + 1, n - 1)
    d1 = (nodes[i1] - nodes[i0]) / float(i1 - i0)
    c = min(max(index, 1), n - 2)
    d2 = nodes[c + 1] - 2.0 * nodes[c] + nodes[c - 1]
    f = frenet_frames(d1[None, :], d2[None, :], fallback_normal=fallback_normal)
    return (np.asarray(f.T[0], dtype=np.float64), np.asarray(f.N[0], dtype=np.float64),
            np.asarray(f.B[0], dtype=np.float64), bool(f.degenerate[0]))


def _rot_z(R: npt.NDArray[np.float64], theta: float) -> npt.NDArray[np.float64]:
    c, s = math.cos(theta), math.sin(theta)
    x, y = R[:, 0], R[:, 1]
    return np.column_stack([c * x + s * y, -s * x + c * y, R[:, 2]])


def closed_form_rotation(R0: npt.NDArray[np.float64], v: npt.NDArray[np.float64]) -> float:
    """Rotation [rad] about z of R0 = [N B T] giving the errata-14 closed-form y_ee."""
    z = R0[:, 2]
    vp = v - float(v @ z) * z
    if float(np.linalg.norm(vp)) < 1e-9:
        xp = X_WORLD - float(X_WORLD @ z) * z
        if float(np.linalg.norm(xp)) < 1e-9:
            return 0.0
        x = _unit(xp)
        y = np.cross(z, x)
    else:
        y = _unit(vp)
        xdot = float(np.cross(y, z) @ X_WORLD)
        if xdot < -_EPS or (abs(xdot) <= _EPS and float(y @ v) < 0.0):
            y = -y
    # y = -sin(th) N + cos(th) B
    return math.atan2(-float(y @ R0[:, 0]), float(y @ R0[:, 1])) % (2.0 * math.pi)


def algorithm3_rotation(
    R0: npt.NDArray[np.float64], v: npt.NDArray[np.float64], params: GraspParams, first: bool
) -> tuple[float, float]:
    """Algorithm 3: (rotation [rad], threshold). `first` = the thesis's first hit."""
    steps = int(round(360.0 / params.resolution_deg))
    theta = np.deg2rad(params.resolution_deg) * np.arange(1, steps + 1)
    c, s = np.cos(theta), np.sin(theta)
    x = np.outer(c, R0[:, 0]) + np.outer(s, R0[:, 1])
    y = np.outer(-s, R0[:, 0]) + np.outer(c, R0[:, 1])
    yv = y @ v
    err = 1.0 - np.abs(yv)
    ok46 = x @ X_WORLD >= -_EPS
    level = 0
    while True:
        threshold = params.threshold0 + level * params.threshold_step
        feasible = ok46 & (err <= threshold)
        if np.any(feasible):
            idx = np.flatnonzero(feasible)
            if first:
                k = int(idx[0])
            else:  # best alignment, ties to y_ee . v >= 0, then the smaller rotation
                key = np.round(err[idx], 12) - 1e-13 * (yv[idx] >= 0.0)
                k = int(idx[int(np.argmin(key))])
            return float(theta[k]) % (2.0 * math.pi), threshold
        if threshold > 1.0 + params.threshold_step:
            raise PlanningError("Algorithm 3 found no rotation satisfying eq 46")
        level += 1


def shallower(grasp: WireGrasp, pinch_offset_m: float) -> WireGrasp:
    """The same grasp with the tool point `pinch_offset_m` short of the wire along the approach
    (the wire then sits nearer the fingertips, which reach PAD_HALF_LENGTH_M past the pinch
    point): for a wire close in front of the panel or the target."""
    if not 0.0 <= pinch_offset_m <= PAD_HALF_LENGTH_M:
        raise InputError("pinch_offset_m", pinch_offset_m, f"0 .. {PAD_HALF_LENGTH_M} m")
    d = -pinch_offset_m * grasp.approach_world

    def moved(T: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
        out = T.copy()
        out[:3, 3] += d
        return out

    return replace(grasp, T_world_pregrasp=moved(grasp.T_world_pregrasp),
                   T_world_grasp=moved(grasp.T_world_grasp),
                   T_world_postgrasp=moved(grasp.T_world_postgrasp),
                   pinch_offset_m=grasp.pinch_offset_m + pinch_offset_m)


def with_pregrasp_distance(grasp: WireGrasp, distance_m: float) -> WireGrasp:
    """The same grasp with the pre-grasp `distance_m` back from the grasp along the approach."""
    if not (math.isfinite(distance_m) and distance_m >= 0.0):
        raise InputError("distance_m", distance_m, "a finite distance >= 0 m")
    T = grasp.T_world_grasp.copy()
    T[:3, 3] -= distance_m * grasp.approach_world
    return replace(grasp, T_world_pregrasp=T)


def pregrasp_distance(grasp: WireGrasp) -> float:
    return float(np.linalg.norm(grasp.T_world_grasp[:3, 3] - grasp.T_world_pregrasp[:3, 3]))


def _pose(R: npt.NDArray[np.float64], p: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = p
    return T


def plan_wire_grasp(
    nodes: npt.ArrayLike,
    grasp_index: int,
    push_vector: npt.ArrayLike,
    method: str = "closed_form",
    params: GraspParams | None = None,
) -> WireGrasp:
    """Tool poses (pre-grasp, grasp, post-grasp) that grasp node `grasp_index` of the wire."""
    p = params or GraspParams()
    pts = np.asarray(nodes, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 3 or pts.shape[0] < 3 or not np.all(np.isfinite(pts)):
        raise InputError("nodes", pts.shape, "a finite (N, 3) array with N >= 3 [m]")
    if isinstance(grasp_index, bool) or not 0 <= int(grasp_index) < pts.shape[0]:
        raise InputError("grasp_index", grasp_index, f"an integer in [0, {pts.shape[0] - 1}]")
    v = np.asarray(push_vector, dtype=np.float64)
    if v.shape != (3,) or not np.all(np.isfinite(v)) or float(np.linalg.norm(v)) < 1e-9:
        raise InputError("push_vector", push_vector, "a finite non-zero 3-vector")
    if method not in METHODS:
        raise InputError("method", method, " | ".join(METHODS))
    if p.pregrasp_distance_m < 0.0 or p.move_distance_m < 0.0:
        raise InputError("params", p, "pregrasp_distance_m >= 0 and move_distance_m >= 0")
    v = _unit(v)
    i = int(grasp_index)
    if float(np.linalg.norm(pts[min(i + 1, len(pts) - 1)] - pts[max(i - 1, 0)])) < 1e-9:
        raise InputError("nodes", "coincident", "distinct neighbouring nodes at the grasp")
    t, n, b, degenerate = tnb_at_node(pts, i, np.asarray(p.fallback_normal, dtype=np.float64))
    R0 = np.column_stack([n, b, t])  # eq 44
    threshold = math.nan
    if method == "closed_form":
        theta = closed_form_rotation(R0, v)
    else:
        theta, threshold = algorithm3_rotation(R0, v, p, first=method == "thesis")
    R_ee = _rot_z(R0, theta)
    R_tool = R_ee @ R_EE_TOOL
    approach = R_tool @ APPROACH_AXIS_TOOL
    g = pts[i]
    return WireGrasp(
        R_world_ee=R_ee,
        R_world_tool=R_tool,
        T_world_pregrasp=_pose(R_tool, g - p.pregrasp_distance_m * approach),
        T_world_grasp=_pose(R_tool, g.copy()),
        T_world_postgrasp=_pose(R_tool, g + p.move_distance_m * v),
        approach_world=approach,
        push_world=v,
        tangent=t,
        normal=n,
        binormal=b,
        rotation_deg=math.degrees(theta) % 360.0,
        alignment=abs(float(R_ee[:, 1] @ v)),
        threshold=threshold,
        degenerate_frame=degenerate,
        method=method,
        gripper=p.gripper,
    )
