"""Batched forward kinematics of one arm and distance bounds, in numpy (issue 20).

`ArmChainFK` reads one side's kinematic chain from the URDF (origins, axes, joint types) and
computes the world pose of every link of that side for K joint vectors at once. It reproduces
placo's FK (tested to 1e-12 against `DualArmKinematics.frame_pose`) without touching placo's
state, so a whole batch of path samples is placed in one call.

The distance functions are what `models.motion.arm_collision` uses to skip exact (FCL / coal)
tests: every arm shape is wrapped in a *bounding capsule* (a segment and a radius that contain
it), and the functions give exact segment distances or lower bounds of them, from which a test
that cannot be in contact is recognised. They take points as (3, ...) arrays.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from models.errors import InputError
from models.robot.kinematics import ARM_JOINTS

FloatArray = npt.NDArray[np.float64]


def rpy_matrix(r: float, p: float, y: float) -> FloatArray:
    """URDF roll-pitch-yaw: R = Rz(y) Ry(p) Rx(r)."""
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), \
        math.cos(y), math.sin(y)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def _skew(a: FloatArray) -> FloatArray:
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


@dataclass(frozen=True)
class ChainJoint:
    name: str
    kind: str  # "fixed" | "revolute" | "prismatic"
    parent: int  # index of the parent link in ArmChainFK.links, -1 = the world
    R_parent_joint: FloatArray  # (3, 3) the joint origin in the parent link's frame
    p_parent_joint_m: FloatArray  # (3,)
    axis: FloatArray  # (3,) unit, in the joint frame
    column: int  # index in ARM_JOINTS of the joint's value, -1 = a fixed value
    value: float  # the value used when column is -1 [rad or m]


class ArmChainFK:
    """World poses of one side's links (every link whose name starts with `<side>_`) for K joint
    vectors of that side (ARM_JOINTS order). Joints that are not arm joints (the fingers) are
    held at `fixed_values` (name -> value), 0 when not given."""

    def __init__(self, urdf_path: str, side: str, fixed_values: dict[str, float]) -> None:
        root = ET.parse(urdf_path).getroot()
        by_parent: dict[str, list[ET.Element]] = {}
        for el in root.iter("joint"):
            parent = el.find("parent")
            if parent is not None:
                by_parent.setdefault(str(parent.get("link")), []).append(el)
        arm_names = [f"{side}_{n}" for n in ARM_JOINTS]
        self.links: list[str] = []
        self.joints: list[ChainJoint] = []
        # breadth-first from the world: parents always come before their children
        todo = [("world", -1)]
        while todo:
            link, idx = todo.pop(0)
            for el in by_parent.get(link, []):
                child = el.find("child")
                if child is None:
                    continue
                child_name = str(child.get("link"))
                if not child_name.startswith(f"{side}_"):
                    continue
                org = el.find("origin")
                xyz = [float(v) for v in (org.get("xyz", "0 0 0") if org is not None
                                          else "0 0 0").split()]
                rpy = [float(v) for v in (org.get("rpy", "0 0 0") if org is not None
                                          else "0 0 0").split()]
                ax = el.find("axis")
                axis = np.array([float(v) for v in (ax.get("xyz", "1 0 0") if ax is not None
                                                    else "1 0 0").split()])
                kind = str(el.get("type"))
                if kind not in ("fixed", "revolute", "prismatic", "continuous"):
                    raise InputError("URDF joint type", kind,
                                     "fixed, revolute, continuous or prismatic")
                name = str(el.get("name"))
                col = arm_names.index(name) if name in arm_names else -1
                self.joints.append(ChainJoint(
                    name, "revolute" if kind == "continuous" else kind, idx, rpy_matrix(*rpy),
                    np.array(xyz), axis / max(float(np.linalg.norm(axis)), 1e-300), col,
                    float(fixed_values.get(name, 0.0))))
                self.links.append(child_name)
                todo.append((child_name, len(self.links) - 1))
        missing = [n for n in arm_names if not any(j.name == n for j in self.joints)]
        if missing:
            raise InputError("URDF", urdf_path, f"a chain with the joints {missing}")
        self.index = {n: i for i, n in enumerate(self.links)}
        n = len(self.joints)
        # each link's transform from its parent: a constant (the joint origin, times the motion
        # of a joint held at a fixed value), times, for arm joints, the rotation about the axis
        self._T_const = np.tile(np.eye(4), (n, 1, 1))
        for i, j in enumerate(self.joints):
            R, p = j.R_parent_joint, j.p_parent_joint_m
            if j.column < 0 and j.kind == "revolute":
                R = R @ _rodrigues(j.axis, j.value)
            elif j.column < 0 and j.kind == "prismatic":
                p = p + R @ j.axis * j.value
            self._T_const[i, :3, :3], self._T_const[i, :3, 3] = R, p
        arm = [i for i, j in enumerate(self.joints) if j.column >= 0]
        self._arm_cols = np.array([self.joints[i].column for i in arm], dtype=np.intp)
        self._slot = {i: a for a, i in enumerate(arm)}
        # [R0 (I + s K + (1 - c) K^2), p0] = A0 + s A1 + (1 - c) A2 (Rodrigues), with
        # A0 = the constant, A1 = [R0 K, 0], A2 = [R0 K^2, 0]: no matrix product per call
        K = np.stack([_skew(self.joints[i].axis) for i in arm])  # (6, 3, 3)
        self._A0 = self._T_const[arm].copy()
        self._A1 = np.zeros_like(self._A0)
        self._A2 = np.zeros_like(self._A0)
        self._A1[:, :3, :3] = self._A0[:, :3, :3] @ K
        self._A2[:, :3, :3] = self._A0[:, :3, :3] @ K @ K
        # links with no arm joint between them and the world are constant
        self._static = np.zeros(n, dtype=bool)
        self._static_T = np.tile(np.eye(4), (n, 1, 1))
        for i, j in enumerate(self.joints):
            self._static[i] = j.column < 0 and (j.parent < 0 or bool(self._static[j.parent]))
            if self._static[i]:
                self._static_T[i] = (np.eye(4) if j.parent < 0 else self._static_T[j.parent]) \
                    @ self._T_const[i]
        # the others in order: an arm joint alone, the links fixed to one moving parent (the
        # fingers held open, the tool frame) together
        self._plan: list[tuple[int, list[int]]] = []  # (parent, links)
        done: set[int] = set()
        for i, j in enumerate(self.joints):
            if self._static[i] or i in done:
                continue
            group = [i] if j.column >= 0 else [
                m for m, jm in enumerate(self.joints) if jm.parent == j.parent
                and jm.column < 0 and not self._static[m] and m not in done]
            self._plan.append((j.parent, group))
            done.update(group)

    def poses(self, q_rad: npt.ArrayLike) -> tuple[FloatArray, FloatArray]:
        """(R_world_link (K, L, 3, 3), p_world_link_m (K, L, 3)) for q_rad (K, 6), as views
        of one (K, L, 4, 4) array of homogeneous transforms."""
        q = np.asarray(q_rad, dtype=np.float64).reshape(-1, len(ARM_JOINTS))
        T = self.transforms(q)
        return T[..., :3, :3], T[..., :3, 3]

    def transforms(self, q: FloatArray) -> FloatArray:
        """(K, L, 4, 4) T_world_link for q (K, 6)."""
        k = q.shape[0]
        v = q[:, self._arm_cols]  # (K, 6)
        s, c = np.sin(v)[..., None, None], np.cos(v)[..., None, None]
        A = self._A0 + s * self._A1 + (1.0 - c) * self._A2  # (K, 6, 4, 4)
        eye = np.broadcast_to(np.eye(4), (k, 4, 4))
        out: list[FloatArray] = [np.broadcast_to(self._static_T[i], (k, 4, 4))
                                 if self._static[i] else eye for i in range(len(self.joints))]
        for parent, links in self._plan:
            T_parent = out[parent] if parent >= 0 else eye
            if links[0] in self._slot:
                out[links[0]] = T_parent @ A[:, self._slot[links[0]]]
            else:
                group = T_parent[:, None] @ self._T_const[links]
                for g, i in enumerate(links):
                    out[i] = group[:, g]
        return np.stack(out, axis=1)


def _rodrigues(axis: FloatArray, angle: float) -> FloatArray:
    K = _skew(axis)
    return np.eye(3) + math.sin(angle) * K + (1.0 - math.cos(angle)) * (K @ K)


def bounding_capsule(kind: str, dims: tuple[float, ...]) -> tuple[int, float, float]:
    """(local axis, half length [m], radius [m]) of a capsule around a shape centred at its
    frame: "capsule"/"cylinder" (radius, length) along z: the capsule itself (it contains the
    cylinder); "box" (size x, y, z): the segment along the longest side, radius the half
    diagonal of the other two (every point of the box is that close to the segment);
    "sphere" (radius,): a point."""
    if kind in ("capsule", "cylinder"):
        return 2, 0.5 * dims[1], dims[0]
    if kind == "box":
        h = 0.5 * np.asarray(dims, dtype=np.float64)
        a = int(np.argmax(h))
        rest = np.delete(h, a)
        return a, float(h[a]), float(np.linalg.norm(rest))
    if kind == "sphere":
        return 2, 0.0, dims[0]
    raise InputError("shape kind", kind, "capsule, cylinder, box or sphere")


# The distance functions take points as (3, ...) arrays (coordinates first: each coordinate
# is one contiguous array, which keeps the many small element-wise steps cheap) and broadcast
# over the remaining axes.


def _dot(a: FloatArray, b: FloatArray) -> FloatArray:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _norm(a: FloatArray) -> FloatArray:
    return np.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])


def point_segment_distance(x: FloatArray, a0: FloatArray, a1: FloatArray) -> FloatArray:
    """Exact distance from points x (3, ...) to segments [a0, a1] (3, ...)."""
    d = a1 - a0
    w = x - a0
    dd = _dot(d, d)
    t = np.clip(_dot(w, d) / np.where(dd > 1e-30, dd, 1.0), 0.0, 1.0)
    return _norm(w - t * d)


def segment_segment_distance(a0: FloatArray, a1: FloatArray, b0: FloatArray,
                             b1: FloatArray) -> FloatArray:
    """Exact distance between segments [a0, a1] and [b0, b1] (3, ...): the closest-point
    parameters of Ericson, Real-Time Collision Detection 5.1.9, clamped to both segments,
    with the parallel and point cases handled without division by zero."""
    d1, d2, r = a1 - a0, b1 - b0, a0 - b0
    a, e = _dot(d1, d1), _dot(d2, d2)
    b, c, f = _dot(d1, d2), _dot(d1, r), _dot(d2, r)
    tiny = 1e-30
    a_ok, e_ok = a > tiny, e > tiny
    a_s, e_s = np.where(a_ok, a, 1.0), np.where(e_ok, e, 1.0)
    denom = a * e - b * b
    par = denom <= 1e-12 * np.maximum(a * e, tiny)  # parallel: any s works, take 0
    s = np.where(par, 0.0, np.clip((b * f - c * e) / np.where(par, 1.0, denom), 0.0, 1.0))
    t = (b * s + f) / e_s
    s = np.where(t < 0.0, np.clip(-c / a_s, 0.0, 1.0),
                 np.where(t > 1.0, np.clip((b - c) / a_s, 0.0, 1.0), s))
    t = np.clip(t, 0.0, 1.0)
    # degenerate segments: a point against a segment, or two points
    s = np.where(a_ok, s, 0.0)
    t = np.where(a_ok, t, np.clip(f / e_s, 0.0, 1.0))
    t = np.where(e_ok, t, 0.0)
    s = np.where(e_ok | ~a_ok, s, np.clip(-c / a_s, 0.0, 1.0))
    return _norm(r + s * d1 - t * d2)


def segment_box_lower_bound(a0: FloatArray, a1: FloatArray, R_world_box: FloatArray,
                            c_world_box_m: FloatArray, half_m: FloatArray) -> FloatArray:
    """A lower bound of the distance from segments [a0, a1] (3, ...) to oriented boxes: centre
    c (3, ...), axes the columns of R (3, 3, ...), half sides `half_m` (3, ...). The larger of
    (1) the widest gap between the segment's and the box's projections on one box axis
    (projection shortens distances) and (2) the exact distance of the segment's midpoint to
    the box less half the segment's length."""
    x0, x1 = a0 - c_world_box_m, a1 - c_world_box_m
    R = R_world_box
    u0 = R[0] * x0[0] + R[1] * x0[1] + R[2] * x0[2]  # box coordinates: R^T x
    u1 = R[0] * x1[0] + R[1] * x1[1] + R[2] * x1[2]
    lo, hi = np.minimum(u0, u1), np.maximum(u0, u1)
    gap = np.maximum(np.maximum(lo - half_m, -half_m - hi), 0.0).max(axis=0)
    outside = np.maximum(np.abs(0.5 * (u0 + u1)) - half_m, 0.0)
    return np.maximum(gap, _norm(outside) - 0.5 * _norm(u1 - u0))
