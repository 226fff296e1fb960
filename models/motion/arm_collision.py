"""FCL collision checks of both arms against the environment, the wire and each other.

Link shapes come from the URDF's collision elements: each cylinder becomes a capsule of the same
radius and length (the caps add a margin of one radius at the ends), each box stays a box. Link
poses come from the placo model (`DualArmKinematics`). The environment is the scene's FCL group
(`models.geometry.collision.environment_from_scene`: panel, floor, target, obstacles); the
wire, when given, is one sphere of the wire radius per node. The bases are not checked against the
environment (they stand on the floor by construction).

Allowed contacts: a side's gripper and fingers may touch the wire when that side holds it
(`holding_wire`) and the target when it grasps it (`grasping_target`).

A path is checked at joint-space steps small enough that no point of the arm moves more than
`max_step_m` (1 cm) between checks, from a conservative bound on the distance of any arm point
from each joint axis.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass

import fcl
import numpy as np
import numpy.typing as npt

from models.errors import InputError
from models.geometry.collision import CollisionGroup
from models.robot.arm_side import SIDES, Side
from models.robot.kinematics import DualArmKinematics

# upper bound of the distance of any point of the arm distal to joint i from its axis [m]
REACH_BOUND_M = np.array([0.85, 0.85, 0.55, 0.25, 0.25, 0.15])
WireNodes = npt.NDArray[np.float64] | Sequence[npt.NDArray[np.float64]]
GRIPPER_LINKS = ("gripper_link", "left_finger_link", "right_finger_link")
NOT_VS_ENV = ("base_link",)


def _rpy(r: float, p: float, y: float) -> npt.NDArray[np.float64]:
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), \
        math.cos(y), math.sin(y)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


@dataclass(frozen=True)
class LinkShape:
    link: str  # full URDF link name, e.g. "left_wrist_link"
    geometry: fcl.CollisionGeometry
    T_link_shape: npt.NDArray[np.float64]


def link_shapes(urdf_path: str) -> list[LinkShape]:
    out: list[LinkShape] = []
    for link in ET.parse(urdf_path).getroot().iter("link"):
        for col in link.iter("collision"):
            org = col.find("origin")
            xyz = [float(v) for v in (org.get("xyz", "0 0 0") if org is not None
                                      else "0 0 0").split()]
            rpy = [float(v) for v in (org.get("rpy", "0 0 0") if org is not None
                                      else "0 0 0").split()]
            T = np.eye(4)
            T[:3, :3] = _rpy(*rpy)
            T[:3, 3] = xyz
            geo = col.find("geometry")
            if geo is None:
                continue
            box, cyl = geo.find("box"), geo.find("cylinder")
            g: fcl.CollisionGeometry
            if box is not None:
                g = fcl.Box(*[float(v) for v in box.get("size", "0 0 0").split()])
            elif cyl is not None:
                g = fcl.Capsule(float(cyl.get("radius", "0")), float(cyl.get("length", "0")))
            else:
                continue
            out.append(LinkShape(str(link.get("name")), g, T))
    return out


# The arms keep this far apart [m]: the checked shapes are the rig's own, and the servos track
# within a few mm (rig tests: tool point within 3 mm), so touching-but-not-penetrating plans
# became arm-arm contacts on the rig.
ARM_ARM_CLEARANCE_M = 0.01


@dataclass(frozen=True)
class CollisionResult:
    ok: bool
    hits: tuple[tuple[str, str], ...]  # (link, object) pairs in contact, sorted
    min_pair_distance_m: float  # placo collision pairs (arm-arm and arm-self)
    min_arm_arm_distance_m: float = math.inf  # the pairs that join the two arms


class ArmCollisionChecker:
    def __init__(self, kinematics: DualArmKinematics, env: CollisionGroup) -> None:
        self.kin = kinematics
        self.env = env
        self._shapes = {s: [sh for sh in link_shapes(str(kinematics.urdf_path))
                            if sh.link.startswith(f"{s}_")] for s in SIDES}
        self._objs = {s: [fcl.CollisionObject(sh.geometry, fcl.Transform())
                          for sh in self._shapes[s]] for s in SIDES}
        self._owner = {id(sh.geometry): sh.link for s in SIDES for sh in self._shapes[s]}
        self._mgr: dict[Side, fcl.DynamicAABBTreeCollisionManager] = {}
        for s in SIDES:
            m = fcl.DynamicAABBTreeCollisionManager()
            m.registerObjects([o for o, sh in zip(self._objs[s], self._shapes[s], strict=True)
                               if sh.link.split("_", 1)[1] not in NOT_VS_ENV])
            m.setup()
            self._mgr[s] = m
        self._request = fcl.CollisionRequest(num_max_contacts=1, enable_contact=True)
        self._wire: CollisionGroup | None = None
        self._wire_key: bytes = b""
        self.wire_nodes: WireNodes | None = None
        self.wire_radius_m = 0.0
        self._carried: tuple[Side, fcl.CollisionObject, npt.NDArray[np.float64]] | None = None
        self._carried_mgr: fcl.DynamicAABBTreeCollisionManager | None = None

    def carry(self, side: Side | None, size_m: npt.ArrayLike | None = None,
              T_tool_object: npt.ArrayLike | None = None, shrink_m: float = 0.002) -> None:
        """Attach a box (the extracted target) to `side`'s tool; None detaches. The box is
        shrunk by `shrink_m` so that the faces it starts in contact with (the panel) do not
        count; it is checked against the environment (except "target"), the wire and the
        other arm."""
        if side is None or size_m is None or T_tool_object is None:
            self._carried, self._carried_mgr = None, None
            return
        size = np.maximum(np.asarray(size_m, dtype=np.float64) - shrink_m, 1e-4)
        geo = fcl.Box(*size.tolist())
        obj = fcl.CollisionObject(geo, fcl.Transform())
        self._owner[id(geo)] = f"{side}_carried_target"
        mgr = fcl.DynamicAABBTreeCollisionManager()
        mgr.registerObjects([obj])
        mgr.setup()
        self._carried = (side, obj, np.asarray(T_tool_object, dtype=np.float64))
        self._carried_mgr = mgr

    def set_wire(self, nodes: WireNodes | None, radius_m: float) -> None:
        """The wire as spheres of `radius_m`: one chain (N, 3), or several chains (e.g. the
        latest estimate, which may miss a part hidden by the gripper, and the planner's
        prediction). None: no wire."""
        if nodes is None:
            self.wire_nodes, self.wire_radius_m = None, float(radius_m)
            self._wire, self._wire_key = None, b""
            return
        arr0 = nodes if isinstance(nodes, np.ndarray) else None
        if arr0 is not None and arr0.ndim == 2:
            chains = [np.asarray(arr0, dtype=np.float64)]
        else:
            chains = [np.asarray(c, dtype=np.float64) for c in nodes]
        for c in chains:
            if c.ndim != 2 or c.shape[1] != 3 or c.shape[0] < 2 or not np.all(np.isfinite(c)):
                raise InputError("wire nodes", c.shape, "finite (N, 3) chains with N >= 2")
        self.wire_nodes = chains[0].copy() if len(chains) == 1 else [c.copy() for c in chains]
        self.wire_radius_m = float(radius_m)
        key = b"|".join(c.tobytes() for c in chains) + np.float64(radius_m).tobytes()
        if key == self._wire_key:
            return
        g = CollisionGroup()
        # spheres at most one radius apart along each segment, so the wire has no gaps; the
        # end nodes of each chain (glands on the panel, or where the wire enters the gripper)
        # are left out
        for j, pts in enumerate(chains):
            for i in range(pts.shape[0] - 1):
                seg = pts[i + 1] - pts[i]
                n = max(int(np.ceil(float(np.linalg.norm(seg)) / max(radius_m, 1e-4))), 1)
                for k in range(n):
                    if i == 0 and k == 0:
                        continue
                    g.make_sphere(f"wire{j}_{i}" if j else f"wire_{i}", pts[i] + seg * (k / n),
                                  radius_m)
        self._wire, self._wire_key = g, key

    def _place(self, q: dict[Side, npt.NDArray[np.float64]]) -> None:
        self.kin.set_configuration(q)
        for s in SIDES:
            for o, sh in zip(self._objs[s], self._shapes[s], strict=True):
                T = self.kin.frame_pose(sh.link) @ sh.T_link_shape
                o.setTransform(fcl.Transform(T[:3, :3], T[:3, 3]))
            self._mgr[s].update()
        if self._carried is not None and self._carried_mgr is not None:
            side, obj, T_to = self._carried
            T = self.kin.frame_pose(f"{side}_ee_pinch") @ T_to
            obj.setTransform(fcl.Transform(T[:3, :3], T[:3, 3]))
            self._carried_mgr.update()

    def _collide(self, a: fcl.DynamicAABBTreeCollisionManager,
                 b: fcl.DynamicAABBTreeCollisionManager,
                 name_b: CollisionGroup | None) -> set[tuple[str, str]]:
        found: set[tuple[str, str]] = set()
        request = self._request

        def cb(o1: fcl.CollisionObject, o2: fcl.CollisionObject, _d: object) -> bool:
            res = fcl.CollisionResult()
            if fcl.collide(o1, o2, request, res) and res.contacts:
                c = res.contacts[0]
                la, lb = self._owner.get(id(c.o1)), self._owner.get(id(c.o2))
                if la is not None and lb is not None:
                    found.add((la, lb) if la <= lb else (lb, la))
                else:
                    link = la if la is not None else lb
                    other = c.o2 if la is not None else c.o1
                    idx = name_b.index_of_geometry(other) if name_b is not None else None
                    if link is not None and idx is not None and name_b is not None:
                        found.add((link, name_b.names[idx]))
            return False

        a.collide(b, None, cb)
        return found

    def check(self, q: dict[Side, npt.NDArray[np.float64]], holding_wire: Side | None = None,
              grasping_target: Side | None = None,
              moving: Side | None = None) -> CollisionResult:
        """`moving`: only that arm's contacts with the scene and the wire count (and arm-arm,
        and the carried target's): the other arm stands still, so a contact of its own (open
        fingers still around a released wire) is the same at every sample and says nothing
        about the moving arm's path (docs/decisions.md, "Go home after a release")."""
        self._place(q)
        hits: set[tuple[str, str]] = set()
        for s in SIDES:
            if moving is not None and s != moving:
                continue
            for link, obj in self._collide(self._mgr[s], self.env.manager(), self.env):
                if obj == "target" and s == grasping_target and \
                        link.split("_", 1)[1] in GRIPPER_LINKS:
                    continue
                hits.add((link, obj))
            if self._wire is not None:
                for link, obj in self._collide(self._mgr[s], self._wire.manager(), self._wire):
                    if s == holding_wire and link.split("_", 1)[1] in GRIPPER_LINKS:
                        continue
                    hits.add((link, obj))
        hits |= self._collide(self._mgr["left"], self._mgr["right"], None)
        if self._carried is not None and self._carried_mgr is not None:
            cs = self._carried[0]
            cm = self._carried_mgr
            hits |= {h for h in self._collide(cm, self.env.manager(), self.env)
                     if h[1] != "target"}
            if self._wire is not None:
                hits |= self._collide(cm, self._wire.manager(), self._wire)
            hits |= self._collide(cm, self._mgr["right" if cs == "left" else "left"], None)
        d = self.kin.min_distance()
        d_arms = self.kin.min_arm_arm_distance()
        ok = not hits and d >= 0.0 and d_arms >= ARM_ARM_CLEARANCE_M
        return CollisionResult(ok, tuple(sorted(hits)), d, d_arms)

    def check_path(self, side: Side, q_path: npt.NDArray[np.float64],
                   q_other: npt.NDArray[np.float64], holding_wire: Side | None = None,
                   grasping_target: Side | None = None,
                   max_step_m: float = 0.01) -> tuple[bool, int, CollisionResult | None]:
        """(ok, index of the first colliding sample or -1, that sample's result), for `side`
        moving along `q_path` while the other arm stands at `q_other` (`check(moving=side)`).

        Consecutive samples are subdivided so no arm point moves more than max_step_m."""
        other: Side = "right" if side == "left" else "left"
        path = np.asarray(q_path, dtype=np.float64)
        prev: npt.NDArray[np.float64] | None = None
        for i, q in enumerate(path):
            if prev is None:
                subs = [q]
            else:
                bound = float(np.abs(q - prev) @ REACH_BOUND_M)
                n = max(int(math.ceil(bound / max_step_m)), 1)
                subs = [prev + (q - prev) * (k / n) for k in range(1, n + 1)]
            for qs in subs:
                r = self.check({side: qs, other: q_other}, holding_wire, grasping_target,
                               moving=side)
                if not r.ok:
                    return False, i, r
            prev = q
        return True, -1, None
