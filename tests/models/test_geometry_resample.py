"""Arc length and resampling to N nodes."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from models.errors import InputError
from models.geometry.bezier import BezierCurve
from models.geometry.resample import arc_length, curve_to_nodes, resample_arc_length


def test_arc_length_of_a_dense_circle() -> None:
    t = np.linspace(0, 2 * np.pi, 20001)
    pts = 0.3 * np.stack([np.cos(t), np.sin(t), 0 * t], axis=1)
    assert arc_length(pts) == pytest.approx(2 * np.pi * 0.3, rel=1e-7)


def _wire_curve(seed: int) -> BezierCurve:
    # A plausible hanging wire: ends on a panel, sagging interior control points.
    rng = np.random.default_rng(seed)
    y = np.linspace(-0.45, 0.45, 20)
    z = 0.6 - 0.3 * (1 - (y / 0.45) ** 2) + rng.normal(0, 0.05, 20)
    x = 0.5 + rng.normal(0, 0.05, 20)
    return BezierCurve(np.stack([x, y, z], axis=1))


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(3, 40))
def test_arc_length_nodes_are_equally_spaced_within_half_percent(seed: int, n: int) -> None:
    c = _wire_curve(seed)
    nodes = curve_to_nodes(c, n=n)
    assert nodes.shape == (n, 3)
    d = np.linalg.norm(np.diff(nodes, axis=0), axis=1)
    assert (d.max() - d.min()) / d.mean() < 0.005
    np.testing.assert_allclose(nodes[0], c.control_points[0], atol=1e-12)
    np.testing.assert_allclose(nodes[-1], c.control_points[-1], atol=1e-12)
    # Nodes lie on the curve: within 1 mm of the dense curve.
    dense = c.points(np.linspace(0, 1, 4001))
    gap = np.min(np.linalg.norm(nodes[:, None] - dense[None], axis=2), axis=1)
    assert gap.max() < 1e-3


def test_equal_arc_mode_spaces_by_polyline_length() -> None:
    pts = np.array([[0.0, 0, 0], [1.0, 0, 0], [1.0, 1, 0]])
    nodes = resample_arc_length(pts, 5, equal="arc")
    np.testing.assert_allclose(nodes, [[0, 0, 0], [0.5, 0, 0], [1, 0, 0], [1, 0.5, 0], [1, 1, 0]])
    chord = resample_arc_length(pts, 3)
    d = np.linalg.norm(np.diff(chord, axis=0), axis=1)
    np.testing.assert_allclose(d, d[0], rtol=1e-6)


def test_thesis_mode_is_every_fifth_of_100_and_misses_the_far_end() -> None:
    c = _wire_curve(4)
    nodes = curve_to_nodes(c, n=20, mode="thesis", samples=100)
    t = np.linspace(0, 1, 100)[0:100:5]
    np.testing.assert_allclose(nodes, c.points(t), atol=1e-15)
    assert np.linalg.norm(nodes[-1] - c.control_points[-1]) > 1e-3  # index 95, not 99


@pytest.mark.parametrize("n", [1, 0, 2.5, True])
def test_bad_node_count_raises(n: object) -> None:
    with pytest.raises(InputError, match="n:"):
        resample_arc_length(np.eye(3), n)  # type: ignore[arg-type]


def test_zero_length_polyline_raises() -> None:
    with pytest.raises(InputError, match="points"):
        resample_arc_length(np.zeros((4, 3)), 5)
