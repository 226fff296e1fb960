"""Target plane (eqs 35-36), free-space polygon (errata 13), containment and margins."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import Polygon

from models.geometry.free_space import (
    check_paths,
    contains_by_area,
    end_effector_polygon,
    free_space_polygons,
    mirror_across_lines,
    swept_area,
    target_plane,
    target_polygon,
    wire_clearance,
)
from models.geometry.scene import EndEffector, Target

FLIP_Z = np.array([0.0, 0.0, 0.0, 1.0])  # 180 deg about z: local +x -> world -x


def target(quat: np.ndarray = FLIP_Z, size: tuple[float, float, float] = (0.06, 0.06, 0.06),
           axis: tuple[float, float, float] = (1, 0, 0)) -> Target:
    return Target(np.array([0.478, 0.06, 0.40]), quat, np.array(size), np.array(axis, float))


def quat_about(axis: np.ndarray, angle: float) -> np.ndarray:
    axis = axis / np.linalg.norm(axis)
    return np.r_[np.cos(angle / 2), np.sin(angle / 2) * axis]


def test_plane_basis_is_right_handed_and_seen_from_the_robots() -> None:
    plane = target_plane(target())
    np.testing.assert_allclose(plane.normal, [-1, 0, 0], atol=1e-15)
    np.testing.assert_allclose(plane.u, [0, -1, 0], atol=1e-15)  # right, seen from the robots
    np.testing.assert_allclose(plane.v, [0, 0, 1], atol=1e-15)
    np.testing.assert_allclose(np.cross(plane.u, plane.v), plane.normal, atol=1e-15)


def test_projection_eq36_lands_on_the_plane_along_the_normal() -> None:
    rng = np.random.default_rng(3)
    t = target(quat_about(np.array([0.2, 1.0, 0.3]), 0.7))
    plane = target_plane(t)
    p = rng.uniform(-1, 1, size=(50, 3))
    proj = plane.project(p)
    np.testing.assert_allclose((proj - t.position_m) @ plane.normal, 0, atol=1e-14)
    offset = p - proj
    np.testing.assert_allclose(np.cross(offset, plane.normal), 0, atol=1e-14)
    # 2D coordinates keep in-plane distances
    uv = plane.to_2d(p)
    np.testing.assert_allclose(np.linalg.norm(uv, axis=1), np.linalg.norm(proj - t.position_m,
                                                                          axis=1), atol=1e-14)
    np.testing.assert_allclose(plane.from_2d(uv), proj, atol=1e-14)


def test_target_silhouette() -> None:
    s = 0.06
    plane = target_plane(target())
    square = target_polygon(target(), plane)
    assert square.area == pytest.approx(s * s, rel=1e-12)
    assert square.bounds == pytest.approx((-s / 2, -s / 2, s / 2, s / 2), abs=1e-15)
    # turned 45 degrees about the grasp axis: a diamond of the same area
    q = quat_about(np.array([0, 0, 1.0]), np.pi)
    q45 = _qmul(q, quat_about(np.array([1.0, 0, 0]), np.pi / 4))
    diamond = target_polygon(target(q45), plane)  # the plane of the unturned target
    # (in its own plane basis, which turns with the target, it is a square again)
    assert target_polygon(target(q45), target_plane(target(q45))).bounds[2] == pytest.approx(
        s / 2, rel=1e-12)
    assert diamond.area == pytest.approx(s * s, rel=1e-12)
    assert diamond.bounds[2] == pytest.approx(s / np.sqrt(2), rel=1e-12)
    # yawed 30 degrees about z while the grasp axis stays -x in the world: wider silhouette
    yaw = quat_about(np.array([0, 0, 1.0]), np.pi + np.pi / 6)
    t = target(yaw)
    plane = target_plane(target())  # project on the un-yawed plane (normal -x)
    wide = target_polygon(t, plane)
    assert wide.bounds[2] - wide.bounds[0] == pytest.approx(s * (np.cos(np.pi / 6) +
                                                                 np.sin(np.pi / 6)), rel=1e-12)


def _qmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return np.array([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2])


def test_mirror_across_lines() -> None:
    a = np.array([[-1.0, 0.0], [0.0, 0.0], [1.0, 1.0]])
    b = np.array([[1.0, 0.0], [1.0, 1.0], [1.0, 1.0]])  # last: a == b, no line
    p = np.array([[0.3, 0.7], [1.0, 0.0], [2.0, 5.0]])
    np.testing.assert_allclose(mirror_across_lines(p, a, b),
                               [[0.3, -0.7], [0.0, 1.0], [2.0, 5.0]], atol=1e-15)


def ee() -> Polygon:
    return end_effector_polygon(EndEffector(0.12, 0.05), target_plane(target()))


def square(s: float = 0.06) -> Polygon:
    return Polygon([(-s / 2, -s / 2), (s / 2, -s / 2), (s / 2, s / 2), (-s / 2, s / 2)])


def kites(grasp_v: list[float]) -> np.ndarray:
    k = len(grasp_v)
    a = np.tile([-0.3, 0.0], (k, 1))
    b = np.tile([0.3, 0.0], (k, 1))
    g = np.stack([np.zeros(k), grasp_v], axis=1)
    return free_space_polygons(a, g, b)


def test_rhombus_contains_and_margin_is_the_distance_to_its_edge() -> None:
    free = kites([0.2, 0.02])
    assert shapely.area(free) == pytest.approx([0.5 * 0.6 * 0.4, 0.5 * 0.6 * 0.04], rel=1e-12)
    far_wire = np.tile(np.array([[-0.3, 0.5], [0.0, 0.5], [0.3, 0.5]]), (2, 1, 1))
    check = check_paths(free, far_wire, 0.005, square(), ee())
    assert check.contained.tolist() == [True, False]
    # swept area corner (0.06, 0.025) to the edge 2x + 3y = 0.6
    assert check.polygon_margin_m[0] == pytest.approx((0.6 - 0.12 - 0.075) / np.sqrt(13), 1e-9)
    # thin rhombus: the swept vertex farthest out (the target's corner (0.03, 0.03), not the
    # gripper's (0.06, 0.025)) pokes out by its distance to the edge 0.02x + 0.3y = 0.006
    out = max(0.02 * x + 0.3 * y - 0.006 for x, y in [(0.03, 0.03), (0.06, 0.025)]) / np.hypot(
        0.02, 0.3)
    assert check.polygon_margin_m[1] == pytest.approx(-out, rel=1e-9)
    assert check.wire_clearance_m == pytest.approx([0.5 - 0.03 - 0.005] * 2, rel=1e-12)


def test_area_test_exact_fit_and_one_sided_overhang() -> None:
    part = ee()
    exact = shapely.polygons(np.array([part.exterior.coords[:-1]]))
    assert contains_by_area(exact, part).tolist() == [True]
    shifted = shapely.polygons(np.array([np.array(part.exterior.coords[:-1]) + [1e-4, 0]]))
    assert contains_by_area(shifted, part).tolist() == [False]


def test_wire_clearance_signs() -> None:
    swept = swept_area(square(), ee())  # a cross: target 60x60 mm, gripper 120x50 mm
    r = 0.005
    xs = np.linspace(-0.3, 0.3, 21)
    above = np.stack([xs, np.full_like(xs, 0.05)], axis=1)
    through = np.stack([xs, np.zeros_like(xs)], axis=1)  # a node at the origin
    corner = np.array([[0.2, 0.2], [0.06 + 0.004, 0.025 + 0.004], [0.2, 0.029]])  # outer corner
    across = np.array([[-0.2, 0.0], [0.2, 0.0], [0.2, 0.3]])  # nodes outside, a segment inside
    gap = wire_clearance(np.stack([above, through]), r, swept)
    assert gap[0] == pytest.approx(0.05 - 0.03 - r, rel=1e-12)
    assert gap[1] == pytest.approx(-0.03 - r, rel=1e-12)  # deepest node 30 mm inside
    c = wire_clearance(np.stack([corner, across]), r, swept)
    assert c[0] == pytest.approx(np.hypot(0.004, 0.004) - r, rel=1e-9)  # 5.66 mm - 5 mm > 0
    assert c[1] == pytest.approx(-r, rel=1e-12)  # the polyline, not only the nodes, is checked


coord = st.floats(-0.4, 0.4, allow_nan=False, allow_infinity=False, allow_subnormal=False)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(coord, coord, coord, coord, coord, coord), min_size=1, max_size=6))
def test_vectorised_area_test_matches_shapely_per_polygon(rows: list[tuple[float, ...]]) -> None:
    arr = np.array(rows)
    a, g, b = arr[:, 0:2], arr[:, 2:4], arr[:, 4:6]
    free = free_space_polygons(a, g, b)
    part = ee()
    got = contains_by_area(free, part)
    for k in range(len(rows)):
        poly = free[k]
        if not poly.is_valid or poly.area == 0:
            assert not got[k] or poly.intersection(part).area >= part.area * (1 - 1e-6)
            continue
        # per polygon, shapely's own predicate; skip boundary-grazing ties
        inter = poly.intersection(part).area
        if abs(inter - part.area) > 1e-12:
            assert bool(got[k]) == poly.covers(part)
        # the mirrored vertex is the reflection: end points equidistant from g and g'
        mirrored = np.asarray(poly.exterior.coords)[3]
        assert np.linalg.norm(mirrored - a[k]) == pytest.approx(np.linalg.norm(g[k] - a[k]),
                                                                abs=1e-12)
        assert np.linalg.norm(mirrored - b[k]) == pytest.approx(np.linalg.norm(g[k] - b[k]),
                                                                abs=1e-12)


@settings(max_examples=80, deadline=None)
@given(st.lists(st.tuples(st.floats(-0.2, 0.2), st.floats(-0.2, 0.2)), min_size=2, max_size=12),
       st.floats(0.001, 0.02))
def test_wire_clearance_sign_matches_a_plain_distance_check(
        points: list[tuple[float, float]], radius: float) -> None:
    """Positive clearance => every node keeps more than the radius from both rectangles
    (exact point-rectangle distance in numpy); a node closer than the radius => negative."""
    wire = np.array(points)
    swept = swept_area(square(), ee())
    c = float(wire_clearance(wire[None], radius, swept)[0])
    near = False
    for hu, hv in [(0.03, 0.03), (0.06, 0.025)]:
        dx = np.maximum(np.abs(wire[:, 0]) - hu, 0)
        dy = np.maximum(np.abs(wire[:, 1]) - hv, 0)
        near |= bool(np.any(np.hypot(dx, dy) < radius - 1e-12))
    if near:
        assert c < 0
    if c > 0:
        assert not near
    # the clearance never exceeds the nearest node's gap (segments can only be closer)
    gaps = [shapely.distance(shapely.points(p), swept) for p in wire]
    assert c <= min(gaps) - radius + 1e-12
