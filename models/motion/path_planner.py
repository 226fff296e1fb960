"""Collision-free joint-space paths for one arm (the other arm fixed), in three tries.

1. Direct: the straight joint-space segment (what a phase-synchronised ruckig move executes).
2. A raised/retracted waypoint: halfway between start and goal, the shoulder pulled back and the
   elbow lifted by a few fixed amounts, so the tool rises and comes back toward the robot,
   the usual way over an obstacle in front of the panel.
3. RRT-Connect in joint space (seeded, deterministic for a given seed) within the joint limits,
   edges checked like every path (no arm point moves more than 1 cm between checks), followed
   by random shortcutting.

Issue 20 made it fast without changing a decision: the same draws, steps, samples and verdicts
as before (`models.motion.reference.ReferenceJointPathPlanner`, tested to give the same
waypoints bit for bit), on the batched checker (`ArmCollisionChecker.path_free`), with a
connect phase's steps checked as one path, and a shortcut found blocked not checked again.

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
        return self.checker.path_free(side, np.stack([a, b]), q_other, hw, gt)

    def plan(self, side: Side, q_start: npt.ArrayLike, q_goal: npt.ArrayLike,
             q_other: npt.ArrayLike, holding_wire: Side | None = None,
             grasping_target: Side | None = None) -> JointPath:
        qs = np.asarray(q_start, dtype=np.float64)
        qg = np.asarray(q_goal, dtype=np.float64)
        qo = np.asarray(q_other, dtype=np.float64)
        hw, gt = holding_wire, grasping_target
        for name, q in (("start", qs), ("goal", qg)):
            # the verdict alone first; the full result (hits, distances) only for the message
            if not self.checker.path_free(side, q[None], qo, hw, gt):
                other: Side = "right" if side == "left" else "left"
                res = self.checker.check({side: q, other: qo}, hw, gt, moving=side)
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
            # both legs as one path: the same samples as one leg after the other
            if self.checker.path_free(side, np.stack([qs, w, qg]), qo, hw, gt):
                return JointPath(np.stack([qs, w, qg]), True, "waypoint", "", 0)
        return self._rrt_connect(side, qs, qg, qo, hw, gt)

    def _rrt_connect(self, side: Side, qs: npt.NDArray[np.float64],
                     qg: npt.NDArray[np.float64], qo: npt.NDArray[np.float64],
                     hw: Side | None, gt: Side | None) -> JointPath:
        p = self.params
        rng = np.random.default_rng(p.seed)
        kin = self.checker.kin
        lo, hi = kin.lower[side], kin.upper[side]
        trees = (_Tree(qs, p.max_iterations), _Tree(qg, p.max_iterations))

        def extend(tree: _Tree, q: npt.NDArray[np.float64]) -> tuple[str, int]:
            i = tree.nearest(q)
            d = q - tree.nodes[i]
            n = float(np.linalg.norm(d))
            reached = n <= p.step_rad
            q_new = q if reached else tree.nodes[i] + d * (p.step_rad / n)
            if not self._free(side, tree.nodes[i], q_new, qo, hw, gt):
                return "trapped", -1
            return ("reached" if reached else "advanced"), tree.add(q_new, i)

        def connect(tree: _Tree, q: npt.NDArray[np.float64]) -> tuple[str, int]:
            """Extend toward q until it is reached or trapped. Each step starts at the node the
            step before added (it is the tree's nearest to q: nearer by a whole step than the
            nearest before it), so the steps are known in advance and their edges are checked
            as one path: the same steps, samples and verdicts as one extend after another."""
            i = tree.nearest(q)
            chain = [tree.nodes[i]]
            while True:
                d = q - chain[-1]
                n = float(np.linalg.norm(d))
                if n <= p.step_rad:
                    chain.append(q)
                    break
                chain.append(chain[-1] + d * (p.step_rad / n))
            blocked = self.checker.first_blocked(side, np.stack(chain), qo, hw, gt)
            free = len(chain) if blocked < 0 else max(blocked, 1)
            j = i
            for q_step in chain[1:free]:
                j = tree.add(q_step, j)
            return ("reached" if blocked < 0 else "trapped"), j

        a = 0
        for it in range(1, p.max_iterations + 1):
            q_rand = rng.uniform(lo, hi)
            status, ja = extend(trees[a], q_rand)
            if status != "trapped":
                q_new = trees[a].nodes[ja]
                b = 1 - a
                status_b, jb = connect(trees[b], q_new)
                if status_b == "reached":
                    pa, pb = trees[a].branch(ja), trees[b].branch(jb)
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
        keep = list(range(len(path)))  # the path's nodes still on it
        # a shortcut found blocked stays blocked (the path only loses nodes in between): drawn
        # again, it is not checked again
        blocked: set[tuple[int, int]] = set()
        for _ in range(self.params.shortcut_attempts):
            if len(keep) <= 2:
                break
            i, j = sorted(int(v) for v in rng.choice(len(keep), size=2, replace=False))
            a, b = keep[i], keep[j]
            if j - i < 2 or (a, b) in blocked:
                continue
            if self._free(side, path[a], path[b], qo, hw, gt):
                keep = keep[: i + 1] + keep[j:]
            else:
                blocked.add((a, b))
        return np.asarray(path[keep])


class _Tree:
    """An RRT tree: nodes (also kept in one array, for the nearest-node search) and parents."""

    def __init__(self, root: npt.NDArray[np.float64], max_iterations: int) -> None:
        self.nodes: list[npt.NDArray[np.float64]] = [root]
        self.parents: list[int] = [-1]
        self._array = np.empty((max(64, 2 * max_iterations), root.size))
        self._array[0] = root

    def nearest(self, q: npt.NDArray[np.float64]) -> int:
        return int(np.argmin(np.linalg.norm(self._array[:len(self.nodes)] - q, axis=1)))

    def add(self, q: npt.NDArray[np.float64], parent: int) -> int:
        n = len(self.nodes)
        if n == self._array.shape[0]:
            self._array = np.concatenate([self._array, np.empty_like(self._array)])
        self._array[n] = q
        self.nodes.append(q)
        self.parents.append(parent)
        return n

    def branch(self, j: int) -> list[npt.NDArray[np.float64]]:
        """The nodes from j back to the root."""
        out = []
        while j >= 0:
            out.append(self.nodes[j])
            j = self.parents[j]
        return out
