"""Collision-free joint-space paths for one arm (the other arm fixed), in three tries.

1. Direct: the straight joint-space segment (what a phase-synchronised ruckig move executes).
2. A raised/retracted waypoint: halfway between start and goal, the shoulder pulled back and the
   elbow lifted by a few fixed amounts, so the tool rises and comes back toward the robot,
   the usual way over an obstacle in front of the panel.
3. RRT-Connect in joint space (seeded, deterministic for a given seed) within the joint limits,
   edges checked like every path (no arm point moves more than 1 cm between checks), followed
   by random shortcutting.

The result is a list of joint waypoints; `models.motion.trajectory.waypoint_trajectory` times it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from models.motion.arm_collision import ArmCollisionChecker
from models.robot.arm_side import Side

RETRACTS_RAD = ((-0.4, -0.4), (-0.7, -0.5), (-1.0, -0.3), (-0.4, -0.9))  # (shoulder, elbow)


@dataclass(frozen=True)
class PlannerParams:
    step_rad: float = 0.15  # RRT extension step (joint-space norm)
    max_iterations: int = 800
    shortcut_attempts: int = 40
    seed: int = 0
    use_waypoints: bool = True  # False: straight to RRT-Connect after the direct try


@dataclass(frozen=True)
class JointPath:
    waypoints: npt.NDArray[np.float64]  # (K, 6), start first, goal last
    ok: bool
    method: str  # "direct" | "waypoint" | "rrt_connect" | "failed"
    reason: str
    iterations: int


class JointPathPlanner:
    def __init__(self, checker: ArmCollisionChecker, params: PlannerParams | None = None) -> None:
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
