"""Frenet-Serret frames: orthonormal, right-handed, analytic curvature and torsion, fallback."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from models.geometry.bezier import BezierCurve
from models.geometry.frenet import curve_frames, frenet_frames


def _check_frame(f) -> None:  # type: ignore[no-untyped-def]
    for v in (f.T, f.N, f.B):
        np.testing.assert_allclose(np.linalg.norm(v, axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose(np.sum(f.T * f.N, axis=1), 0.0, atol=1e-12)
    np.testing.assert_allclose(np.sum(f.T * f.B, axis=1), 0.0, atol=1e-12)
    np.testing.assert_allclose(np.sum(f.N * f.B, axis=1), 0.0, atol=1e-12)
    np.testing.assert_allclose(np.cross(f.T, f.N), f.B, atol=1e-12)  # right-handed
    np.testing.assert_allclose(np.linalg.det(f.rotations()), 1.0, atol=1e-12)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000), order=st.integers(2, 25))
def test_frames_are_orthonormal_and_right_handed(seed: int, order: int) -> None:
    rng = np.random.default_rng(seed)
    c = BezierCurve(rng.uniform(-1, 1, size=(order + 1, 3)))
    f = curve_frames(c, np.linspace(0, 1, 33))
    assert np.all(np.isfinite(f.torsion))
    _check_frame(f)


def test_circle_has_curvature_one_over_radius() -> None:
    radius = 0.37
    w = 2.3  # non-unit speed on purpose
    t = np.linspace(0, 2 * np.pi / w, 50)
    d1 = radius * w * np.stack([-np.sin(w * t), np.cos(w * t), 0 * t], axis=1)
    d2 = radius * w**2 * np.stack([-np.cos(w * t), -np.sin(w * t), 0 * t], axis=1)
    d3 = radius * w**3 * np.stack([np.sin(w * t), -np.cos(w * t), 0 * t], axis=1)
    f = frenet_frames(d1, d2, d3)
    np.testing.assert_allclose(f.curvature, 1 / radius, rtol=1e-12)
    np.testing.assert_allclose(f.torsion, 0.0, atol=1e-12)
    np.testing.assert_allclose(f.B, np.tile([0.0, 0, 1], (50, 1)), atol=1e-12)
    # N points at the centre.
    pos = radius * np.stack([np.cos(w * t), np.sin(w * t), 0 * t], axis=1)
    np.testing.assert_allclose(f.N, -pos / radius, atol=1e-12)
    assert not f.degenerate.any()
    _check_frame(f)


def test_helix_has_known_curvature_and_torsion() -> None:
    a, c = 0.2, 0.05
    t = np.linspace(0, 4 * np.pi, 40)
    d1 = np.stack([-a * np.sin(t), a * np.cos(t), c + 0 * t], axis=1)
    d2 = np.stack([-a * np.cos(t), -a * np.sin(t), 0 * t], axis=1)
    d3 = np.stack([a * np.sin(t), -a * np.cos(t), 0 * t], axis=1)
    f = frenet_frames(d1, d2, d3)
    np.testing.assert_allclose(f.curvature, a / (a**2 + c**2), rtol=1e-12)
    np.testing.assert_allclose(f.torsion, c / (a**2 + c**2), rtol=1e-12)
    _check_frame(f)


def test_bezier_circle_approximation_curvature() -> None:
    # A quarter circle as a cubic Bezier (k = 0.5523): its curvature is within 2.2 % of 1/R
    # (the approximation is exact in position to 0.03 %, less so in curvature).
    r = 0.5
    k = 4 / 3 * (np.sqrt(2) - 1)
    P = r * np.array([[1, 0, 0], [1, k, 0], [k, 1, 0], [0, 1, 0]])
    f = curve_frames(BezierCurve(P), np.linspace(0, 1, 21))
    np.testing.assert_allclose(f.curvature, 1 / r, rtol=0.025)
    assert abs(f.curvature[10] * r - 1) < 0.007  # mid-arc


def test_straight_line_falls_back_without_nan() -> None:
    c = BezierCurve(np.array([[0.0, 0.5, 0.2], [0.1, 0.2, 0.3], [0.2, -0.1, 0.4]]))  # collinear
    t = np.linspace(0, 1, 11)
    f = curve_frames(c, t)
    assert f.degenerate.all()
    for arr in (f.T, f.N, f.B, f.curvature, f.torsion):
        assert np.all(np.isfinite(arr))
    np.testing.assert_allclose(f.curvature, 0.0, atol=1e-9)
    _check_frame(f)
    # With a caller fallback (toward the panel, world +x) N is its part normal to T.
    g = curve_frames(c, t, fallback_normal=[1.0, 0.0, 0.0])
    x = np.array([1.0, 0, 0])
    expected = x - (g.T @ x)[:, None] * g.T
    expected /= np.linalg.norm(expected, axis=1, keepdims=True)
    np.testing.assert_allclose(g.N, expected, atol=1e-12)
    _check_frame(g)


def test_straight_stretch_parallel_transports_last_good_normal() -> None:
    # Curved arc, then a straight piece: derivatives given sample by sample.
    d1 = np.array([[1.0, 0, 0], [1.0, 0.1, 0], [0.0, 1, 0], [0.0, 1, 0]])
    d2 = np.array([[0.0, 1, 0], [-0.1, 1, 0], [0.0, 2, 0], [0.0, 0, 0]])
    f = frenet_frames(d1, d2)
    assert f.degenerate.tolist() == [False, False, True, True]
    # Transported normal stays in the curve's plane (z = 0) and perpendicular to T.
    np.testing.assert_allclose(f.N[2:, 2], 0.0, atol=1e-12)
    np.testing.assert_allclose(f.B[2:], [[0, 0, 1], [0, 0, 1]], atol=1e-12)
    assert np.all(np.isnan(f.torsion))  # no third derivative given
    _check_frame(f)


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    fallback=st.tuples(*[st.floats(-1, 1) for _ in range(3)]).filter(
        lambda v: sum(c * c for c in v) > 1e-2
    ),
)
def test_fallback_frames_are_orthonormal_for_any_fallback(
    seed: int, fallback: tuple[float, float, float]
) -> None:
    # A wire with a straight middle stretch: control points 2..5 collinear and equally spaced.
    rng = np.random.default_rng(seed)
    direction = rng.normal(size=3)
    direction /= np.linalg.norm(direction)
    P = np.array([i * 0.1 * direction for i in range(8)])
    P[0] += rng.normal(0, 0.05, 3)
    P[-1] += rng.normal(0, 0.05, 3)
    line = BezierCurve(np.array([0.0 * direction, 0.3 * direction]))
    for curve in (BezierCurve(P), line):
        f = curve_frames(curve, np.linspace(0, 1, 25), fallback_normal=np.array(fallback))
        for arr in (f.T, f.N, f.B):
            assert np.all(np.isfinite(arr))
        _check_frame(f)


def test_repeated_end_control_point_uses_the_limit_tangent() -> None:
    # P0 == P1: r'(0) = 0; the tangent there is the direction of r''(0) = 2 (P2 - P1) * 3.
    P = np.array([[0.0, 0, 0], [0.0, 0, 0], [1.0, 1, 0], [2.0, 0, 0.5]])
    f = curve_frames(BezierCurve(P), np.array([0.0, 0.5]))
    np.testing.assert_allclose(f.T[0], np.array([1.0, 1, 0]) / np.sqrt(2), atol=1e-12)
    assert f.degenerate.tolist() == [True, False]
    assert f.curvature[0] == 0.0
    _check_frame(f)
