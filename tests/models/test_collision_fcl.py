"""FCL verdicts on analytic box and sphere cases, through the broadphase manager path."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from models.geometry.collision import CollisionGroup, WireCollisionChecker, environment_from_scene
from models.geometry.scene import load_scene
from tests.paths import EXAMPLE_SCENES as EXAMPLES

R = 0.01  # wire radius [m]
TOL = 1e-4  # contact tolerance [m]


def world() -> CollisionGroup:
    env = CollisionGroup()
    env.make_box("box", [0.0, 0.0, 0.0], [0.2, 0.4, 0.6])  # faces at x=+-0.1, y=+-0.2, z=+-0.3
    env.make_sphere("ball", [1.0, 0.0, 0.0], 0.05)
    rot_z_45 = np.array([[np.sqrt(0.5), -np.sqrt(0.5), 0], [np.sqrt(0.5), np.sqrt(0.5), 0],
                         [0, 0, 1]])
    env.make_box("tilted", [0.0, 2.0, 0.0], [0.2, 0.2, 0.2], rot_z_45)
    return env


def wires_with_middle(points: list[list[float]]) -> np.ndarray:
    """One 3-node candidate per point: far-away fixed ends, the point as the middle node."""
    k = len(points)
    w = np.zeros((k, 3, 3))
    w[:, 0] = [-5.0, -5.0, -5.0]
    w[:, 2] = [5.0, 5.0, 5.0]
    w[:, 1] = points
    return w


@pytest.mark.parametrize(
    ("point", "expected"),
    [
        ([0.1 + R, 0.0, 0.0], ("box",)),  # touching the +x face
        ([0.1 + R + 1e-3, 0.0, 0.0], ()),  # 1 mm gap
        ([0.1 + R - 1e-3, 0.0, 0.0], ("box",)),  # 1 mm overlap
        ([0.0, 0.0, 0.0], ("box",)),  # centre inside
        ([0.0, 0.0, 0.3 + R + 1e-3], ()),  # 1 mm above the top face
        # corner: distance to the corner (0.1, 0.2, 0.3) along the diagonal
        (list(np.array([0.1, 0.2, 0.3]) + (R - 1e-3) / np.sqrt(3)), ("box",)),
        (list(np.array([0.1, 0.2, 0.3]) + (R + 1e-3) / np.sqrt(3)), ()),
        ([1.0 - 0.05 - R, 0.0, 0.0], ("ball",)),  # sphere-sphere touching
        ([1.0 - 0.05 - R - 1e-3, 0.0, 0.0], ()),  # 1 mm apart
        ([1.0, 0.0, 0.05 + R - 1e-3], ("ball",)),
        # tilted box: its corner along +x is at 0.1*sqrt(2) from its centre
        ([0.1 * np.sqrt(2) + R - 1e-3, 2.0, 0.0], ("tilted",)),
        ([0.1 * np.sqrt(2) + R + 1e-3, 2.0, 0.0], ()),
        ([0.1 + R + 1e-3, 2.0, 0.0], ("tilted",)),  # clear of an axis-aligned box, not tilted
    ],
)
def test_single_sphere_verdicts(point: list[float], expected: tuple[str, ...]) -> None:
    checker = WireCollisionChecker(world(), R, contact_tolerance_m=TOL)
    report = checker.check(wires_with_middle([point]))
    assert report.hits == (expected,)


def test_batch_reports_each_candidate_and_reuses_the_manager() -> None:
    points = [[0.1 + R - 1e-3, 0, 0], [0.1 + R + 1e-3, 0, 0], [1.0, 0.0, 0.0], [3.0, 3.0, 3.0]]
    checker = WireCollisionChecker(world(), R, contact_tolerance_m=TOL)
    report = checker.check(wires_with_middle(points))
    assert report.hits == (("box",), (), ("ball",), ())
    assert report.pairs == ((0, 1, "box"), (2, 1, "ball"))
    assert report.collides.tolist() == [True, False, True, False]
    manager = checker._manager
    # move the spheres: same objects, new verdicts
    report = checker.check(wires_with_middle(points[::-1]))
    assert checker._manager is manager
    assert report.hits == ((), ("ball",), (), ("box",))


def test_a_node_touching_two_objects_reports_both() -> None:
    env = CollisionGroup()
    env.make_box("a", [-0.1, 0, 0], [0.2, 0.2, 0.2])
    env.make_box("b", [0.1 + 0.005, 0, 0], [0.2, 0.2, 0.2])  # 5 mm slot between a and b
    checker = WireCollisionChecker(env, R, contact_tolerance_m=TOL)
    report = checker.check(wires_with_middle([[0.0025, 0.0, 0.0]]))
    assert report.hits == (("a", "b"),)


def test_end_nodes_are_not_checked() -> None:
    env = CollisionGroup()
    env.make_box("panel", [0.0, 0.0, 0.0], [0.1, 1.0, 1.0])
    w = np.zeros((1, 3, 3))
    w[0, :, 0] = [0.0, 1.0, 0.0]  # both ends inside the panel, middle far away
    w[0, 1] = [3.0, 0.0, 0.0]
    assert WireCollisionChecker(env, R).check(w).hits == ((),)
    assert WireCollisionChecker(env, R, skip_end_nodes=False).check(w).hits == (("panel",),)


def test_example_scene_environment() -> None:
    scene = load_scene(EXAMPLES / "horizontal_blocking.json")
    env = environment_from_scene(scene)
    assert env.names == ("panel", "floor", "target") + tuple(ob.name for ob in scene.obstacles)
    checker = WireCollisionChecker(env, scene.wire.radius_m)
    nodes = np.array(scene.wire.nodes_m)
    assert checker.check(nodes[None]).hits == ((),)  # the wire as seen touches nothing
    pushed = nodes.copy()
    pushed[8:12, 0] = scene.target.position_m[0]  # through the target
    deep = nodes.copy()
    deep[3, 0] = 0.508  # node 3 on the panel face, away from the target's socket
    low = nodes.copy()
    low[10, 2] = scene.floor_z_m + 0.001  # on the floor
    report = checker.check(np.stack([pushed, deep, low, nodes]))
    assert report.hits == (("target",), ("panel",), ("floor",), ())
    # at the target's depth, a node hits it when within half a size plus the radius in y and z
    t = scene.target
    near = (np.abs(pushed[:, 1] - t.position_m[1]) < t.size_m[1] / 2 + scene.wire.radius_m) & (
        np.abs(pushed[:, 2] - t.position_m[2]) < t.size_m[2] / 2 + scene.wire.radius_m)
    expected = [(0, int(i), "target") for i in np.flatnonzero(near) if 8 <= i < 12]
    assert expected  # the example's wire does cross the target
    assert [p for p in report.pairs if p[0] == 0] == expected


def _analytic_gap(p: np.ndarray, r: float, center: np.ndarray, size: np.ndarray,
                  R: np.ndarray) -> float:
    local = R.T @ (p - center)
    excess = np.maximum(np.abs(local) - size / 2, 0)
    if np.all(excess == 0):
        return -1.0
    return float(np.linalg.norm(excess)) - r


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.floats(-0.4, 0.4), st.floats(-0.4, 0.4), st.floats(-0.4, 0.4)),
                min_size=1, max_size=16),
       st.floats(0.0, np.pi), st.floats(0.005, 0.03))
def test_batch_verdicts_match_analytic_distances(points: list[tuple[float, float, float]],
                                                 yaw: float, radius: float) -> None:
    """Random spheres against a yawed box and a sphere: FCL through the managers agrees with
    the analytic distance, except within the contact tolerance band."""
    c, s = np.cos(yaw), np.sin(yaw)
    R = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    center, size = np.array([0.05, -0.02, 0.0]), np.array([0.3, 0.1, 0.2])
    ball_c, ball_r = np.array([-0.2, 0.2, 0.1]), 0.06
    env = CollisionGroup()
    env.make_box("box", center, size, R)
    env.make_sphere("ball", ball_c, ball_r)
    checker = WireCollisionChecker(env, radius, contact_tolerance_m=TOL)
    report = checker.check(wires_with_middle([list(p) for p in points]))
    for k, p in enumerate(np.array(points)):
        gap_box = _analytic_gap(p, radius, center, size, R)
        gap_ball = float(np.linalg.norm(p - ball_c)) - ball_r - radius
        for name, gap in (("box", gap_box), ("ball", gap_ball)):
            if abs(gap - TOL) > 1e-6:  # outside the band where rounding decides
                assert (name in report.hits[k]) == (gap < TOL), (k, name, gap)
