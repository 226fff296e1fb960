"""The batched arm collision checker (issue 20) against the reference it replaced.

`models.motion.reference` keeps the checker and planner as they were (placo FK, one python-fcl
broadphase call and two placo distance calls per sample). The new checker must give the same
verdict, the same hits and the same distances on every configuration and path, including
configurations within nanometres of contact, and the planner on it the same paths.
Tolerance: verdicts and hits exactly equal; distances within 1e-9 m (placo's and our coal
calls get link poses from two FK implementations that differ by ~1e-16 m).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from bench.motion import _planner
from models.geometry.collision import CollisionGroup, environment_from_scene
from models.geometry.scene import load_scene
from models.motion.arm_collision import REACH_BOUND_M, ArmCollisionChecker, path_samples
from models.motion.arm_geometry import (
    ArmChainFK,
    point_segment_distance,
    segment_box_lower_bound,
    segment_segment_distance,
)
from models.motion.path_planner import JointPathPlanner, PlannerParams
from models.motion.reference import ReferenceArmCollisionChecker, ReferenceJointPathPlanner
from models.robot.arm_side import SIDES, Side, other_side
from models.robot.kinematics import DualArmKinematics
from tests.paths import EXAMPLE_SCENES

HOME = np.array([0.0, -1.0, 1.2, 0.0, 0.5, 0.0])
DIST_TOL_M = 1e-9


def _scene_env() -> tuple[CollisionGroup, np.ndarray]:
    """The horizontal example scene (panel, socket walls, side sheet, target, floor) plus a
    tilted box and a sphere in front of the arms, and the scene's wire."""
    scene = load_scene(EXAMPLE_SCENES / "horizontal_blocking.json")
    env = environment_from_scene(scene)
    c, s = math.cos(0.5), math.sin(0.5)
    env.make_box("tilted", [0.32, -0.12, 0.25], [0.06, 0.04, 0.12],
                 np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]))
    env.make_sphere("ball", [0.30, 0.15, 0.30], 0.04)
    assert scene.wire is not None
    return env, scene.wire.nodes_m


def _pair(kin: DualArmKinematics, env: CollisionGroup
          ) -> tuple[ArmCollisionChecker, ReferenceArmCollisionChecker]:
    return ArmCollisionChecker(kin, env), ReferenceArmCollisionChecker(kin, env)


def _random_q(kin: DualArmKinematics, side: Side, rng: np.random.Generator) -> np.ndarray:
    """Mostly within reach of the scene: waist and shoulder toward the panel, the rest free."""
    lo, hi = kin.lower[side], kin.upper[side]
    q = rng.uniform(lo, hi)
    q[:3] = rng.uniform([-1.2, -1.2, -1.0], [1.2, 1.0, 1.5])
    return np.clip(q, lo, hi)


def _same(a: object, b: object) -> None:
    assert a.ok == b.ok, (a, b)  # type: ignore[attr-defined]
    assert a.hits == b.hits, (a, b)  # type: ignore[attr-defined]
    assert a.min_pair_distance_m == pytest.approx(  # type: ignore[attr-defined]
        b.min_pair_distance_m, abs=DIST_TOL_M)  # type: ignore[attr-defined]
    assert a.min_arm_arm_distance_m == pytest.approx(  # type: ignore[attr-defined]
        b.min_arm_arm_distance_m, abs=DIST_TOL_M)  # type: ignore[attr-defined]


def test_fk_matches_placo(kin: DualArmKinematics) -> None:
    rng = np.random.default_rng(0)
    for side in SIDES:
        fk = ArmChainFK(str(kin.urdf_path), side,
                        {f"{side}_{f}": 0.057 for f in ("left_finger", "right_finger")})
        q = np.stack([rng.uniform(kin.lower[side], kin.upper[side]) for _ in range(20)])
        R, p = fk.poses(q)
        for k in range(q.shape[0]):
            kin.set_configuration({side: q[k], other_side(side): HOME})
            for i, link in enumerate(fk.links):
                T = kin.frame_pose(link)
                np.testing.assert_allclose(R[k, i], T[:3, :3], atol=1e-12)
                np.testing.assert_allclose(p[k, i], T[:3, 3], atol=1e-12)


@pytest.mark.parametrize("setup", ["scene", "wire_and_flags", "carried"])
def test_checks_agree_on_random_configurations(kin: DualArmKinematics, setup: str) -> None:
    """300 seeded random configurations of both arms per setup, each checked with
    moving=None, "left" and "right": the same verdict, hits and distances. About a third
    are free, the rest hit the scene, the wire, each other or themselves."""
    env, wire = _scene_env()
    new, ref = _pair(kin, env)
    hw: Side | None = None
    gt: Side | None = None
    if setup in ("wire_and_flags", "carried"):
        # two chains: the estimate, and a prediction displaced toward the arms
        for c in (new, ref):
            c.set_wire([wire, wire + np.array([-0.08, 0.0, -0.05])], 0.0147625)
        hw, gt = "right", "left"
    if setup == "carried":
        T_tool_box = np.eye(4)
        T_tool_box[0, 3] = 0.03
        for c in (new, ref):
            c.carry("left", [0.0508, 0.0508, 0.0508], T_tool_box)
    rng = np.random.default_rng({"scene": 1, "wire_and_flags": 2, "carried": 3}[setup])
    free = 0
    for _ in range(300):
        q = {s: _random_q(kin, s, rng) for s in SIDES}
        for moving in (None, "left", "right"):
            a = new.check(q, hw, gt, moving=moving)  # type: ignore[arg-type]
            _same(a, ref.check(q, hw, gt, moving=moving))  # type: ignore[arg-type]
            free += a.ok
    assert 60 < free < 800  # both kinds well represented


def _bisect_contact(ref: ReferenceArmCollisionChecker, side: Side, q_free: np.ndarray,
                    q_hit: np.ndarray, q_other: np.ndarray, iterations: int
                    ) -> tuple[np.ndarray, np.ndarray]:
    """The last free and the first colliding configuration on the segment (the reference's
    verdict), 2^-iterations of the segment apart."""
    lo, hi = 0.0, 1.0
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        q = q_free + mid * (q_hit - q_free)
        if ref.check({side: q, other_side(side): q_other}, moving=side).ok:
            lo = mid
        else:
            hi = mid
    return q_free + lo * (q_hit - q_free), q_free + hi * (q_hit - q_free)


def test_checks_agree_at_near_contact(kin: DualArmKinematics) -> None:
    """40 seeded segments from a free to a colliding configuration, bisected on the
    reference's verdict down to 2^-26 of the segment (tens of nanometres of arm motion):
    on both sides of the change the new checker says the same."""
    env, wire = _scene_env()
    new, ref = _pair(kin, env)
    for c in (new, ref):
        c.set_wire(wire, 0.0147625)
    rng = np.random.default_rng(4)
    found = 0
    while found < 40:
        side: Side = "left" if found % 2 else "right"
        q_other = _random_q(kin, other_side(side), rng)
        a, b = _random_q(kin, side, rng), _random_q(kin, side, rng)
        ra = ref.check({side: a, other_side(side): q_other}, moving=side)
        rb = ref.check({side: b, other_side(side): q_other}, moving=side)
        if ra.ok == rb.ok:
            continue
        q_free, q_hit = (a, b) if ra.ok else (b, a)
        lo, hi = _bisect_contact(ref, side, q_free, q_hit, q_other, 26)
        for q in (lo, hi):
            full = {side: q, other_side(side): q_other}
            _same(new.check(full, moving=side), ref.check(full, moving=side))
        found += 1


def test_paths_agree(kin: DualArmKinematics) -> None:
    """Seeded random paths (2 to 4 waypoints, each arm moving, the other still): the same
    verdict, first colliding waypoint and result."""
    env, wire = _scene_env()
    new, ref = _pair(kin, env)
    for c in (new, ref):
        c.set_wire(wire, 0.0147625)
    rng = np.random.default_rng(5)
    blocked = 0
    for n in range(80):
        side: Side = "left" if n % 2 else "right"
        q_other = _random_q(kin, other_side(side), rng)
        start = _random_q(kin, side, rng)
        steps = rng.normal(0.0, 0.3, (int(rng.integers(1, 4)), 6))
        path = np.vstack([start, start + np.cumsum(steps, axis=0)])
        a = new.check_path(side, path, q_other)
        b = ref.check_path(side, path, q_other)
        assert a[:2] == b[:2], (n, a[:2], b[:2])
        assert (a[2] is None) == (b[2] is None)
        if a[2] is not None and b[2] is not None:
            _same(a[2], b[2])
        assert new.path_free(side, path, q_other) == b[0]
        assert new.first_blocked(side, path, q_other) == b[1]
        blocked += not a[0]
    assert 10 < blocked < 75


def test_scene_changes_after_checks_are_seen(kin: DualArmKinematics) -> None:
    """A box added to the group, a wire set and a box carried after the checker has cached
    its tests: each is seen, as by the reference."""
    env = CollisionGroup()
    env.make_box("floor", [0.0, 0.0, -0.5], [20.0, 20.0, 1.0])
    new, ref = _pair(kin, env)
    q = np.array([0.0, 0.2, 0.0, 0.0, 0.4, 0.0])
    full = {"right": q, "left": HOME}
    still = np.stack([q, q])
    assert new.check(full).ok and new.path_free("right", still, HOME)
    T = kin.fk("right", q)
    env.make_box("late", T[:3, 3], [0.10, 0.10, 0.10])
    res = new.check(full)
    assert not res.ok and any(o == "late" for _l, o in res.hits)
    _same(res, ref.check(full))
    assert not new.path_free("right", still, HOME)
    env2 = CollisionGroup()
    env2.make_box("floor", [0.0, 0.0, -0.5], [20.0, 20.0, 1.0])
    new, ref = _pair(kin, env2)
    assert new.path_free("right", still, HOME)
    p = T[:3, 3] + 0.12 * T[:3, 0]  # 12 cm beyond the tool point, clear of the fingers
    nodes = np.stack([p + [0.0, -0.3, 0.0], p, p + [0.0, 0.3, 0.0]])
    for c in (new, ref):
        c.set_wire(nodes, 0.005)
    assert new.path_free("right", still, HOME)
    T_tool_box = np.eye(4)
    T_tool_box[0, 3] = 0.12
    for c in (new, ref):
        c.carry("right", [0.04, 0.04, 0.04], T_tool_box)
    assert not new.path_free("right", still, HOME)
    _same(new.check(full), ref.check(full))
    for c in (new, ref):
        c.carry(None)
        c.set_wire(None, 0.005)
    assert new.path_free("right", still, HOME)


def _sweep(kin: DualArmKinematics) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    q0 = np.array([-0.8, 0.2, 0.0, 0.0, 0.4, 0.0])
    q1 = np.array([0.3, 0.2, 0.0, 0.0, 0.4, 0.0])
    mid = kin.fk("right", np.array([-0.25, 0.2, 0.0, 0.0, 0.4, 0.0]))[:3, 3]
    return q0, q1, mid


@pytest.mark.parametrize("case", ["box", "wall_seed_1", "wall_seed_2"])
def test_planner_paths_equal_the_references_and_are_free(kin: DualArmKinematics,
                                                         case: str) -> None:
    """The planner on the new checker takes the same decisions as the reference planner on
    the reference checker (same seeded draws, same verdicts): the same waypoints, bit for
    bit; and the reference checker finds the path free."""
    q0, q1, mid = _sweep(kin)
    env = CollisionGroup()
    env.make_box("floor", [0.0, 0.0, -0.5], [20.0, 20.0, 1.0])
    if case == "box":
        env.make_box("box", mid, [0.10, 0.10, 0.10])
        params = PlannerParams(seed=3)
    else:
        env.make_box("wall", [mid[0] + 0.02, mid[1], 0.25], [0.05, 0.04, 0.5])
        params = PlannerParams(seed=int(case[-1]), use_waypoints=False)
    new, ref = _pair(kin, env)
    a = JointPathPlanner(new, params).plan("right", q0, q1, HOME)
    b = ReferenceJointPathPlanner(ref, params).plan("right", q0, q1, HOME)
    assert a.ok and b.ok, (a.reason, b.reason)
    assert (a.method, a.iterations) == (b.method, b.iterations)
    np.testing.assert_array_equal(a.waypoints, b.waypoints)
    assert ref.check_path("right", a.waypoints, HOME)[0]
    if case != "box":
        assert a.method == "rrt_connect"


def test_rrt_connect_is_deterministic_for_a_seed(kin: DualArmKinematics) -> None:
    q0, q1, mid = _sweep(kin)
    env = CollisionGroup()
    env.make_box("floor", [0.0, 0.0, -0.5], [20.0, 20.0, 1.0])
    env.make_box("wall", [mid[0] + 0.02, mid[1], 0.25], [0.05, 0.04, 0.5])
    chk = ArmCollisionChecker(kin, env)
    plans = [JointPathPlanner(c, PlannerParams(seed=7, use_waypoints=False)).plan(
        "right", q0, q1, HOME) for c in (chk, chk, ArmCollisionChecker(kin, env))]
    assert plans[0].ok
    for p in plans[1:]:
        np.testing.assert_array_equal(p.waypoints, plans[0].waypoints)
    other = JointPathPlanner(chk, PlannerParams(seed=8, use_waypoints=False)).plan(
        "right", q0, q1, HOME)
    assert other.ok and not np.array_equal(other.waypoints, plans[0].waypoints)


def test_path_samples_are_the_references() -> None:
    """The same configurations as the reference's loop, bit for bit, so that both check the
    same samples (no arm point moves more than 1 cm between two)."""
    rng = np.random.default_rng(6)
    for _ in range(100):
        path = rng.uniform(-2.0, 2.0, (int(rng.integers(1, 6)), 6))
        samples, seg = path_samples(path)
        want, want_seg = [path[0]], [0]
        for i in range(1, path.shape[0]):
            prev, q = path[i - 1], path[i]
            n = max(int(math.ceil(float(np.abs(q - prev) @ REACH_BOUND_M) / 0.01)), 1)
            want += [prev + (q - prev) * (k / n) for k in range(1, n + 1)]
            want_seg += [i] * n
        np.testing.assert_array_equal(samples, np.array(want))
        assert seg.tolist() == want_seg
        steps = np.abs(np.diff(samples, axis=0)) @ REACH_BOUND_M
        assert np.all(steps <= 0.01 + 1e-12)


def _dense_segment(a0: np.ndarray, a1: np.ndarray, n: int = 400) -> np.ndarray:
    t = np.linspace(0.0, 1.0, n)[:, None]
    return a0 + t * (a1 - a0)


def test_segment_distances_against_dense_sampling() -> None:
    """Exact segment-segment and point-segment distances: never above the distance between
    densely sampled points, and within the sampling step of it; parallel and degenerate
    segments included."""
    rng = np.random.default_rng(7)
    cases = []
    for _ in range(200):
        a0, a1, b0, b1 = rng.normal(0.0, 0.3, (4, 3))
        cases.append((a0, a1, b0, b1))
    a0, a1 = np.zeros(3), np.array([1.0, 0.0, 0.0])
    cases += [(a0, a1, a0 + [0.2, 0.1, 0.0], a1 + [0.2, 0.1, 0.0]),  # parallel, overlapping
              (a0, a1, a1 + [0.5, 0.0, 0.0], a1 + [1.5, 0.0, 0.0]),  # collinear, apart
              (a0, a0, a1, a1 + [0.0, 1.0, 0.0]),  # a point and a segment
              (a0, a0, a1, a1)]  # two points
    for a0, a1, b0, b1 in cases:
        d = float(segment_segment_distance(a0[:, None], a1[:, None], b0[:, None],
                                           b1[:, None])[0])
        pa, pb = _dense_segment(a0, a1), _dense_segment(b0, b1)
        sampled = float(np.min(np.linalg.norm(pa[:, None] - pb[None], axis=2)))
        step = (np.linalg.norm(a1 - a0) + np.linalg.norm(b1 - b0)) / 399
        assert d <= sampled + 1e-12
        assert d >= sampled - step
        x = b0
        dp = float(point_segment_distance(x[:, None], a0[:, None], a1[:, None])[0])
        assert dp <= float(np.min(np.linalg.norm(pa - x, axis=1))) + 1e-12
        assert dp >= float(np.min(np.linalg.norm(pa - x, axis=1))) - np.linalg.norm(a1 - a0)


def test_segment_box_bound_is_a_lower_bound() -> None:
    """Never above the true distance (the distance of a point moving along the segment to the
    box is convex in its parameter: found by ternary search), and not above zero when the
    segment passes through the box."""
    rng = np.random.default_rng(8)
    for _ in range(300):
        c = rng.normal(0.0, 0.2, 3)
        half = rng.uniform(0.01, 0.2, 3)
        ang = rng.uniform(-math.pi, math.pi)
        R = np.array([[math.cos(ang), 0.0, math.sin(ang)], [0.0, 1.0, 0.0],
                      [-math.sin(ang), 0.0, math.cos(ang)]])
        a0, a1 = rng.normal(0.0, 0.4, (2, 3))
        lb = float(segment_box_lower_bound(a0[:, None], a1[:, None], R[:, :, None],
                                           c[:, None], half[:, None])[0])

        def dist(t: float, a0: np.ndarray = a0, a1: np.ndarray = a1, c: np.ndarray = c,
                 R: np.ndarray = R, half: np.ndarray = half) -> float:
            local = R.T @ (a0 + t * (a1 - a0) - c)
            return float(np.linalg.norm(np.maximum(np.abs(local) - half, 0.0)))

        lo, hi = 0.0, 1.0
        for _ in range(200):
            m1, m2 = lo + (hi - lo) / 3.0, hi - (hi - lo) / 3.0
            if dist(m1) <= dist(m2):
                hi = m2
            else:
                lo = m1
        true = min(dist(0.0), dist(1.0), dist(0.5 * (lo + hi)))
        assert lb <= true + 1e-12
        if true < 1e-12:
            assert lb <= 1e-12


def test_the_benchmark_reports_both_planners_in_one_run(kin: DualArmKinematics) -> None:
    """`wireclear bench --only motion` times today's planner beside the reference on the
    same blocked pairs (no timing asserted: speed belongs to the benchmark)."""
    out = _planner(kin, 2, np.random.default_rng(0))
    for key in ("waypoint_first", "rrt_connect_only"):
        res = out[key]
        assert res["success_rate"] == 1.0
        assert res["same_path_as_reference"] == "2/2"
        for impl in ("new", "reference"):
            assert {"median_ms", "p95_ms", "cpu_median_ms"} <= set(res[impl])
        assert res["speedup_median"] > 0 and res["speedup_p95"] > 0
    assert out["check_path_of_the_blocked_direct_sweep"]["speedup_median"] > 0
