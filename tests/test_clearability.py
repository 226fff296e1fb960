"""The clearability bound (models.clearability): geodesics around polygons against hand-worked
lengths, and the bound's verdict."""

from __future__ import annotations

import math

import numpy as np
import pytest
from shapely.geometry import Polygon, box

from models.clearability import clearability, geodesic_around
from models.errors import InputError

SQUARE = box(-0.5, -0.5, 0.5, 0.5)


def test_a_clear_straight_line_is_the_geodesic():
    assert geodesic_around((-1.0, 1.0), (1.0, 1.0), SQUARE) == pytest.approx(2.0, abs=1e-12)


def test_the_geodesic_wraps_the_square_over_two_corners():
    # (-1, 0) -> (-0.5, 0.5) -> (0.5, 0.5) -> (1, 0): 2 * sqrt(0.5) + 1
    got = geodesic_around((-1.0, 0.0), (1.0, 0.0), SQUARE)
    assert got == pytest.approx(1.0 + math.sqrt(2.0), abs=1e-6)


def test_the_geodesic_takes_the_shorter_side():
    # shifted up 0.2: over the top 2 * sqrt(0.25 + 0.09) + 1, below 2 * sqrt(0.25 + 0.49) + 1
    got = geodesic_around((-1.0, 0.2), (1.0, 0.2), SQUARE)
    assert got == pytest.approx(1.0 + 2 * math.sqrt(0.34), abs=1e-6)


def test_a_non_convex_obstacle_is_wrapped_by_its_hull():
    u = Polygon([(-0.5, -0.5), (0.5, -0.5), (0.5, 0.5), (0.3, 0.5), (0.3, -0.3), (-0.3, -0.3),
                 (-0.3, 0.5), (-0.5, 0.5)])  # a U open at the top
    got = geodesic_around((-1.0, 0.0), (1.0, 0.0), u)
    assert got == pytest.approx(1.0 + math.sqrt(2.0), abs=1e-6)


def test_an_end_inside_the_obstacle_cannot_go_around():
    assert geodesic_around((0.0, 0.0), (1.0, 0.0), SQUARE) == math.inf


@pytest.mark.parametrize("seed", range(5))
def test_the_geodesic_is_never_shorter_than_the_straight_line(seed):
    rng = np.random.default_rng(seed)
    for _ in range(20):
        a = rng.uniform(-2, 2, 2)
        b = rng.uniform(-2, 2, 2)
        if max(abs(a)) <= 0.5 or max(abs(b)) <= 0.5:
            continue  # an end inside the square: inf (tested above)
        g = geodesic_around(a, b, SQUARE)
        assert g >= float(np.linalg.norm(b - a)) - 1e-12


def test_the_wire_radius_grows_the_obstacle_and_the_best_footprint_counts():
    # ends (-1, 0), (1, 0); radius 0.1 grows the square to 1.2 across: 2 sqrt(0.4^2 + 0.6^2) + 1.2
    # = 2.642 (the tall box grown: 2 sqrt(0.8^2 + 1.1^2) + 0.4 = 3.12)
    tall = box(-0.1, -1.0, 0.1, 1.0)
    c = clearability((-1.0, 0.0), (1.0, 0.0), 2.7, 0.1, {"fixed": SQUARE, "tall": tall})
    assert c.footprint == "fixed"
    assert c.geodesic_m == pytest.approx(1.2 + 2 * math.sqrt(0.52), abs=1e-6)
    assert c.straight_m == pytest.approx(2.0)
    assert c.clearable and c.length_needed == pytest.approx(c.geodesic_m / 2.7)
    short = clearability((-1.0, 0.0), (1.0, 0.0), 2.7, 0.4, {"fixed": SQUARE})
    assert not short.clearable  # 1.8 + 2 sqrt(0.1^2 + 0.9^2) = 3.61 > 2.7


def test_bad_input_names_the_field():
    with pytest.raises(InputError, match="clearability.wire_length_m"):
        clearability((0, 0), (1, 0), -1.0, 0.0, {"fixed": SQUARE})
    with pytest.raises(InputError, match="clearability.swept"):
        clearability((0, 0), (1, 0), 1.0, 0.0, {})
