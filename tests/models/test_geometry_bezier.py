"""Bezier curves: end points, derivatives against finite differences, high orders."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from models.errors import InputError
from models.geometry.bezier import BezierCurve, bernstein_basis


def _random_curve(seed: int, order: int, dim: int = 3) -> BezierCurve:
    rng = np.random.default_rng(seed)
    return BezierCurve(rng.uniform(-1.0, 1.0, size=(order + 1, dim)))


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000), order=st.integers(1, 40), dim=st.integers(1, 3))
def test_end_points_are_first_and_last_control_points(seed: int, order: int, dim: int) -> None:
    c = _random_curve(seed, order, dim)
    p = c.points(np.array([0.0, 1.0]))
    np.testing.assert_allclose(p[0], c.control_points[0], atol=1e-12)
    np.testing.assert_allclose(p[1], c.control_points[-1], atol=1e-12)


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    order=st.integers(1, 22),
    t=st.floats(0.02, 0.98),
)
def test_derivatives_match_central_differences(seed: int, order: int, t: float) -> None:
    c = _random_curve(seed, order)
    h = 1e-5
    tt = np.array([t - h, t, t + h])
    for k in range(1, 4):
        lower = c.derivative(k - 1, tt)
        fd = (lower[2] - lower[0]) / (2 * h)
        exact = c.derivative(k, np.array([t]))[0]
        # Central difference error ~ h^2 * |f'''|; scale by the control-point difference norm.
        scale = max(1.0, float(np.max(np.abs(c.derivative(k, np.linspace(0, 1, 50))))))
        np.testing.assert_allclose(fd, exact, atol=1e-5 * scale)


def test_basis_is_partition_of_unity_for_high_orders() -> None:
    t = np.linspace(0.0, 1.0, 101)
    for order in (1, 19, 100, 1000):
        b = bernstein_basis(order, t)
        assert np.all(np.isfinite(b))
        assert np.all(b >= 0.0)
        np.testing.assert_allclose(b.sum(axis=1), 1.0, atol=1e-12)


def test_order_19_matches_de_casteljau() -> None:
    c = _random_curve(3, 19)
    t = np.linspace(0.0, 1.0, 17)
    expected = []
    for ti in t:
        pts = c.control_points.copy()
        while len(pts) > 1:
            pts = (1 - ti) * pts[:-1] + ti * pts[1:]
        expected.append(pts[0])
    np.testing.assert_allclose(c.points(t), np.array(expected), atol=1e-12)


def test_quadratic_against_closed_form() -> None:
    p0, p1, p2 = np.array([0.0, 0, 0]), np.array([1.0, 2, 0]), np.array([3.0, 0, 1])
    c = BezierCurve(np.stack([p0, p1, p2]))
    t = np.array([0.25])
    b = (1 - t) ** 2 * p0 + 2 * (1 - t) * t * p1 + t**2 * p2
    np.testing.assert_allclose(c.points(t)[0], b[0] if b.ndim == 2 else b, atol=1e-14)
    np.testing.assert_allclose(c.d2(t)[0], 2 * (p2 - 2 * p1 + p0), atol=1e-12)
    np.testing.assert_allclose(c.d3(t)[0], 0.0, atol=1e-12)
    assert math.isclose(c.order, 2)


@pytest.mark.parametrize(
    "bad",
    [np.zeros((1, 3)), np.zeros(3), np.array([[0.0, 0, 0], [np.nan, 0, 0]])],
)
def test_bad_control_points_raise(bad: np.ndarray) -> None:
    with pytest.raises(InputError, match="control_points"):
        BezierCurve(bad)


def test_t_outside_unit_interval_raises() -> None:
    c = _random_curve(0, 3)
    with pytest.raises(InputError, match="t:"):
        c.points(np.array([1.5]))
