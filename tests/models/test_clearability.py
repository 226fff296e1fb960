"""The clearability bound (models.planning.clearability): geodesics around polygons against
hand-worked
lengths, and the bound's verdict."""

from __future__ import annotations

import math

import numpy as np
import pytest
from shapely.geometry import LineString, Point, Polygon, box

from models.errors import InputError
from models.planning.clearability import (
    MIN_BEND_RADII,
    clearability,
    geodesic_around,
    pin_loss,
    single_grasp_route,
)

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
    c = clearability((-1.0, 0.0), (1.0, 0.0), 2.7, 0.1, {"fixed": SQUARE, "tall": tall},
                     growth="mitre")
    assert c.footprint == "fixed"
    assert c.geodesic_m == pytest.approx(1.2 + 2 * math.sqrt(0.52), abs=1e-6)
    assert c.straight_m == pytest.approx(2.0)
    assert c.clearable and c.length_needed == pytest.approx(c.geodesic_m / 2.7)
    short = clearability((-1.0, 0.0), (1.0, 0.0), 2.7, 0.4, {"fixed": SQUARE}, growth="mitre")
    assert not short.clearable  # 1.8 + 2 sqrt(0.1^2 + 0.9^2) = 3.61 > 2.7


def test_bad_input_names_the_field():
    with pytest.raises(InputError, match="clearability.wire_length_m"):
        clearability((0, 0), (1, 0), -1.0, 0.0, {"fixed": SQUARE})
    with pytest.raises(InputError, match="clearability.swept"):
        clearability((0, 0), (1, 0), 1.0, 0.0, {})


def test_one_grasp_over_two_corners_takes_the_apex_of_their_tangents():
    # (-1, 0) -> (0, 1) -> (1, 0): both spans graze a top corner of the square, 2 sqrt(2),
    # longer than the geodesic's 1 + sqrt(2)
    got = single_grasp_route((-1.0, 0.0), (1.0, 0.0), SQUARE)
    assert got == pytest.approx(2.0 * math.sqrt(2.0), abs=1e-5)
    assert got > geodesic_around((-1.0, 0.0), (1.0, 0.0), SQUARE) + 0.4


def test_the_hands_keepout_pushes_the_apex_out():
    # keepout 0.6 around the square: the apex must clear y = 1.1, so 2 sqrt(1 + 1.21)
    keep = SQUARE.buffer(0.6, join_style="mitre")
    got = single_grasp_route((-1.0, 0.0), (1.0, 0.0), SQUARE, keep)
    assert got == pytest.approx(2.0 * math.sqrt(2.21), abs=1e-5)
    # a keepout the tangents' apex already clears changes nothing
    small = SQUARE.buffer(0.1, join_style="mitre")
    assert single_grasp_route((-1.0, 0.0), (1.0, 0.0), SQUARE, small) == pytest.approx(
        2.0 * math.sqrt(2.0), abs=1e-5)


def test_one_grasp_matches_the_geodesic_over_one_corner_and_a_clear_line():
    a, b = (-1.0, 0.0), (1.0, 0.8)  # the geodesic bends once, at (-0.5, 0.5)
    assert single_grasp_route(a, b, SQUARE) == pytest.approx(geodesic_around(a, b, SQUARE),
                                                              abs=1e-5)
    assert single_grasp_route((-1.0, 1.0), (1.0, 1.0), SQUARE) == pytest.approx(2.0)
    assert single_grasp_route((0.0, 0.0), (1.0, 0.0), SQUARE) == math.inf


@pytest.mark.parametrize("seed", range(4))
def test_one_grasp_route_against_a_brute_force_grid(seed):
    """The exact route is never longer than the best apex on a 5 mm grid (which is feasible by
    construction), nor shorter than it by more than the grid's reach (2 x 5 mm), and never
    shorter than the geodesic."""
    rng = np.random.default_rng(seed)
    obstacle = box(-0.3, -0.2, 0.3, 0.2).union(box(-0.1, 0.2, 0.1, 0.35))
    keep = obstacle.buffer(0.05, join_style="mitre")
    inner = obstacle.buffer(-1e-7, join_style="mitre")
    step = 0.005
    xs = np.arange(-1.2, 1.2, step)
    grid = np.array([(x, y) for x in xs for y in xs])
    for _ in range(3):
        a = np.array([rng.uniform(-1.0, -0.5), rng.uniform(-0.3, 0.3)])
        b = np.array([rng.uniform(0.5, 1.0), rng.uniform(-0.3, 0.3)])
        exact = single_grasp_route(a, b, obstacle, keep)
        total = np.linalg.norm(grid - a, axis=1) + np.linalg.norm(grid - b, axis=1)
        brute = math.inf
        for i in np.argsort(total):
            g = grid[i]
            if keep.contains(Point(g)) or LineString([a, g]).intersects(inner) \
                    or LineString([g, b]).intersects(inner):
                continue
            brute = float(total[i])
            break
        assert exact <= brute + 1e-9
        assert exact >= brute - 2 * step
        assert exact >= geodesic_around(a, b, obstacle) - 1e-6


def test_clearability_reports_the_single_grasp_route():
    c = clearability((-1.0, 0.0), (1.0, 0.0), 3.0, 0.0, {"fixed": SQUARE}, hand_margin_m=0.6)
    assert c.single_grasp_m == pytest.approx(2.0 * math.sqrt(2.21), abs=1e-5)
    assert c.single_grasp_needed == pytest.approx(c.single_grasp_m / 3.0)
    with pytest.raises(InputError, match="clearability.hand_margin_m"):
        clearability((0, 0), (1, 0), 1.0, 0.0, {"fixed": SQUARE}, hand_margin_m=-0.1)


def test_round_growth_wraps_the_corner_arcs():
    # the square grown by 0.1 with round corners: from (-1, 0) a tangent of sqrt(0.5 - 0.01) =
    # 0.7 to the corner circle at (-0.5, 0.5), its arc from 53.13 deg to level (0.9273 rad x
    # 0.1), the top edge (1.0), and the same down: 2.5855, against the mitred 2.6422. The
    # polygon's chords lie inside the arcs, so it may be short by r (1 - cos(pi/16)) per corner
    c = clearability((-1.0, 0.0), (1.0, 0.0), 2.7, 0.1, {"fixed": SQUARE})
    exact = 2 * 0.7 + 2 * 0.1 * math.atan2(4.0, 3.0) + 1.0
    assert c.geodesic_m == pytest.approx(exact, abs=2e-3)
    mitre = clearability((-1.0, 0.0), (1.0, 0.0), 2.7, 0.1, {"fixed": SQUARE}, growth="mitre")
    assert mitre.geodesic_m - c.geodesic_m == pytest.approx(2.6422 - exact, abs=3e-3)
    with pytest.raises(InputError, match=r"clearability.growth.*round \| mitre"):
        clearability((-1.0, 0.0), (1.0, 0.0), 2.7, 0.1, {"fixed": SQUARE}, growth="bevel")


def test_the_gland_pin_costs_r_theta_minus_sin_theta_per_end():
    r = 0.00635
    bend = MIN_BEND_RADII * r
    assert pin_loss(0.0, r) == 0.0
    assert pin_loss(math.pi / 2, r) == pytest.approx(bend * (math.pi / 2 - 1.0), rel=1e-12)
    theta = math.atan2(1.0, 0.8)  # the rig's glands: 51.3 deg out of the panel
    assert pin_loss(theta, r) == pytest.approx(5.85e-3, abs=0.01e-3)  # 50.8 mm x 0.1152
    free = clearability((-1.0, 1.0), (1.0, 1.0), 2.5, r, {"fixed": SQUARE})
    pinned = clearability((-1.0, 1.0), (1.0, 1.0), 2.5, r, {"fixed": SQUARE},
                          exit_angles_rad=(theta, -theta))
    assert pinned.pin_loss_m == pytest.approx(2 * pin_loss(theta, r))
    assert pinned.length_needed - free.length_needed == pytest.approx(
        pinned.pin_loss_m / 2.5, rel=1e-9)
    # a wire just long enough for the route is not, once its ends are pinned
    just = clearability((-1.0, 1.0), (1.0, 1.0), 2.0 + 0.5 * pinned.pin_loss_m, r,
                        {"fixed": SQUARE}, exit_angles_rad=(theta, theta))
    assert not just.clearable
    with pytest.raises(InputError, match="clearability.exit_angle_rad"):
        pin_loss(2.0, r)
