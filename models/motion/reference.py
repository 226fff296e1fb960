"""The arm collision checker and joint path planner as they were before issue 20, kept as the
reference the new ones are measured and tested against (`bench/motion.py`,
`tests/models/test_motion_collision_fast.py`).

`ReferenceArmCollisionChecker` places the links with placo's FK, moves one python-fcl object per
shape, collides one broadphase manager per arm with the environment, the wire and the other arm
(a Python callback per candidate pair), and asks placo for all its pair distances, twice, at
every sample: about 1 ms a configuration. `ReferenceJointPathPlanner` is the planner that ran on
it (direct, raised waypoints, RRT-Connect with shortcuts), edges checked by `check_path`.
Copied unchanged (only renamed) and deliberately not optimised: what the new code must agree
with, verdict for verdict and path for path.
"""

from __future__ import annotations

import math

import fcl
import numpy as np
import numpy.typing as npt

from models.errors import InputError
from models.geometry.collision import CollisionGroup
from models.motion.arm_collision import (
    ARM_ARM_CLEARANCE_M,
    GRIPPER_LINKS,
    NOT_VS_ENV,
    REACH_BOUND_M,
    CollisionResult,
    WireNodes,
    link_shapes,
)
from models.motion.path_planner import RETRACTS_RAD, JointPath, PlannerParams
from models.robot.arm_side import SIDES, Side
from models.robot.kinematics import DualArmKinematics


class ReferenceArmCollisionChecker:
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


class ReferenceJointPathPlanner:
    def __init__(self, checker: ReferenceArmCollisionChecker,
                 params: PlannerParams | None = None) -> None:
        self.checker = checker
        self.params = params or PlannerParams()

    def _free(self, side: Side, a: npt.NDArray[np.float64], b: npt.NDArray[np.float64],
              q_other: npt.NDArray[np.float64], hw: Side | None, gt: Side | None) -> bool:
        ok, _, _ = self.checker.check_path(side, np.stack([a, b]), q_other, hw, gt)
        return ok

    def plan(self, side: Side, q_start: npt.ArrayLike, q_goal: npt.ArrayLike,
             q_other: npt.ArrayLike, holding_wire: Side | None = None,
             grasping_target: Side | None = None) -> JointPath:
        qs = np.asarray(q_start, dtype=np.float64)
        qg = np.asarray(q_goal, dtype=np.float64)
        qo = np.asarray(q_other, dtype=np.float64)
        hw, gt = holding_wire, grasping_target
        for name, q in (("start", qs), ("goal", qg)):
            other: Side = "right" if side == "left" else "left"
            res = self.checker.check({side: q, other: qo}, hw, gt, moving=side)
            if not res.ok:
                return JointPath(np.stack([qs, qg]), False, "failed",
                                 f"{name} in collision: {res.hits[:3]}", 0)
        if self._free(side, qs, qg, qo, hw, gt):
            return JointPath(np.stack([qs, qg]), True, "direct", "", 0)
        kin = self.checker.kin
        lo, hi = kin.lower[side], kin.upper[side]
        mid = 0.5 * (qs + qg)
        for ds, de in RETRACTS_RAD if self.params.use_waypoints else ():
            w = mid.copy()
            w[1] += ds
            w[2] += de
            w = np.clip(w, lo, hi)
            if self._free(side, qs, w, qo, hw, gt) and self._free(side, w, qg, qo, hw, gt):
                return JointPath(np.stack([qs, w, qg]), True, "waypoint", "", 0)
        return self._rrt_connect(side, qs, qg, qo, hw, gt)

    def _rrt_connect(self, side: Side, qs: npt.NDArray[np.float64],
                     qg: npt.NDArray[np.float64], qo: npt.NDArray[np.float64],
                     hw: Side | None, gt: Side | None) -> JointPath:
        p = self.params
        rng = np.random.default_rng(p.seed)
        kin = self.checker.kin
        lo, hi = kin.lower[side], kin.upper[side]
        trees: list[tuple[list[npt.NDArray[np.float64]], list[int]]] = [([qs], [-1]),
                                                                         ([qg], [-1])]

        def nearest(tree: list[npt.NDArray[np.float64]], q: npt.NDArray[np.float64]) -> int:
            return int(np.argmin(np.linalg.norm(np.asarray(tree) - q, axis=1)))

        def extend(k: int, q: npt.NDArray[np.float64]) -> tuple[str, int]:
            nodes, parents = trees[k]
            i = nearest(nodes, q)
            d = q - nodes[i]
            n = float(np.linalg.norm(d))
            reached = n <= p.step_rad
            q_new = q if reached else nodes[i] + d * (p.step_rad / n)
            if not self._free(side, nodes[i], q_new, qo, hw, gt):
                return "trapped", -1
            nodes.append(q_new)
            parents.append(i)
            return ("reached" if reached else "advanced"), len(nodes) - 1

        def branch(k: int, j: int) -> list[npt.NDArray[np.float64]]:
            nodes, parents = trees[k]
            out = []
            while j >= 0:
                out.append(nodes[j])
                j = parents[j]
            return out

        a = 0
        for it in range(1, p.max_iterations + 1):
            q_rand = rng.uniform(lo, hi)
            status, ja = extend(a, q_rand)
            if status != "trapped":
                q_new = trees[a][0][ja]
                b = 1 - a
                while True:
                    status_b, jb = extend(b, q_new)
                    if status_b != "advanced":
                        break
                if status_b == "reached":
                    pa, pb = branch(a, ja), branch(b, jb)
                    path = (pa[::-1] + pb[1:]) if a == 0 else (pb[::-1] + pa[1:])
                    wp = self._shortcut(side, np.asarray(path), qo, hw, gt, rng)
                    return JointPath(wp, True, "rrt_connect", "", it)
            a = 1 - a
        return JointPath(np.stack([qs, qg]), False, "failed",
                         f"RRT-Connect found no path in {p.max_iterations} iterations",
                         p.max_iterations)

    def _shortcut(self, side: Side, path: npt.NDArray[np.float64], qo: npt.NDArray[np.float64],
                  hw: Side | None, gt: Side | None,
                  rng: np.random.Generator) -> npt.NDArray[np.float64]:
        pts = list(path)
        for _ in range(self.params.shortcut_attempts):
            if len(pts) <= 2:
                break
            i, j = sorted(int(v) for v in rng.choice(len(pts), size=2, replace=False))
            if j - i < 2:
                continue
            if self._free(side, pts[i], pts[j], qo, hw, gt):
                pts = pts[: i + 1] + pts[j:]
        return np.asarray(pts)
