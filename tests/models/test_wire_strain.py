"""models.wire.strain: the clamped-guided beam strain budget for wire moves."""

import numpy as np
import pytest

from models.errors import InputError
from models.wire.strain import move_strain, strain_limited

R = 0.00635  # [m] the 0.5 in wire


def straight(n: int = 21, length_m: float = 1.0) -> np.ndarray:
    return np.column_stack([np.zeros(n), np.linspace(0.0, length_m, n), np.zeros(n)])


def test_middle_grasp_matches_the_clamped_guided_beam():
    # spans 0.5 m each; a 50 mm move across both chords: eps = 6 r d / l^2
    s = move_strain(straight(), 10, [0.0, 0.0, 0.05], R)
    assert s.strain == pytest.approx(6 * R * 0.05 / 0.25, rel=1e-12)
    assert s.span_m == pytest.approx((0.5, 0.5), rel=1e-12)
    assert s.across_m == pytest.approx((0.05, 0.05), rel=1e-12)


def test_the_shorter_span_sets_the_strain():
    # grasp at 0.2 m of a 1 m wire: the 0.2 m span bends 16x more than the 0.8 m one
    s = move_strain(straight(), 4, [0.03, 0.0, 0.0], R)
    assert s.strain == pytest.approx(6 * R * 0.03 / 0.2**2, rel=1e-12)


def test_a_move_along_the_chords_does_not_bend():
    assert move_strain(straight(), 10, [0.0, 0.04, 0.0], R).strain == pytest.approx(0.0,
                                                                                  abs=1e-15)


def test_strain_is_linear_in_the_move_and_the_cut_is_exact():
    rng = np.random.default_rng(7)
    nodes = straight() + rng.normal(0.0, 0.01, (21, 3))
    for _ in range(50):
        move = rng.normal(0.0, 0.08, 3)
        i = int(rng.integers(2, 19))
        a = move_strain(nodes, i, move, R).strain
        b = move_strain(nodes, i, 2.5 * move, R).strain
        assert b == pytest.approx(2.5 * a, rel=1e-12)
        budget = 0.5 * a
        cut = strain_limited(nodes, i, move, R, budget)
        assert move_strain(nodes, i, cut, R).strain == pytest.approx(budget, rel=1e-12)
        assert np.cross(cut, move) == pytest.approx(np.zeros(3), abs=1e-15)  # same direction
        assert np.allclose(strain_limited(nodes, i, move, R, 2.0 * a), move)  # never scaled up


@pytest.mark.parametrize(("kwargs", "field"), [
    ({"grasp_index": 0}, "grasp_index"),
    ({"grasp_index": 20}, "grasp_index"),
    ({"radius_m": 0.0}, "radius_m"),
    ({"nodes": np.zeros((2, 3))}, "nodes"),
])
def test_bad_input_names_the_field(kwargs, field):
    args = {"nodes": straight(), "grasp_index": 10, "move_m": [0.0, 0.0, 0.01], "radius_m": R}
    args.update(kwargs)
    with pytest.raises(InputError, match=field):
        move_strain(**args)
    with pytest.raises(InputError, match="max_strain"):
        strain_limited(straight(), 10, [0.0, 0.0, 0.01], R, float("nan"))
