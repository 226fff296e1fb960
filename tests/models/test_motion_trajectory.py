"""ruckig joint trajectories: limits checked by finite differences of the samples."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from models.errors import InputError
from models.motion.trajectory import (
    ACC_LIMIT_RAD_S2,
    SAMPLE_RATE_HZ,
    VEL_LIMIT_RAD_S,
    finite_difference_peaks,
    joint_trajectory,
    path_profile,
    waypoint_trajectory,
)

joint = st.floats(-2.5, 2.5, allow_nan=False)


@settings(max_examples=60, deadline=None)
@given(st.lists(joint, min_size=6, max_size=6), st.lists(joint, min_size=6, max_size=6))
def test_within_limits_and_ends_exact(a: list[float], b: list[float]) -> None:
    q0, q1 = np.array(a), np.array(b)
    tr = joint_trajectory(q0, q1)
    np.testing.assert_allclose(tr.q_rad[0], q0, atol=1e-12)
    np.testing.assert_array_equal(tr.q_rad[-1], q1)
    if tr.t_s.size > 1:
        assert np.all(np.diff(tr.t_s) > 0.0)
        assert np.diff(tr.t_s).max() <= 1.5 / SAMPLE_RATE_HZ + 1e-12
    else:  # only a zero move has one sample
        np.testing.assert_allclose(q0, q1, atol=1e-12)
    lo, hi = np.minimum(q0, q1), np.maximum(q0, q1)  # rest to rest: no overshoot
    assert np.all(tr.q_rad >= lo - 1e-9) and np.all(tr.q_rad <= hi + 1e-9)
    v, acc = finite_difference_peaks(tr.t_s, tr.q_rad)
    # a finite difference of a sampled curve never exceeds the curve's peak (mean value
    # theorem); 1e-6 absorbs round-off
    assert v <= VEL_LIMIT_RAD_S + 1e-6
    assert acc <= ACC_LIMIT_RAD_S2 + 1e-6
    assert np.abs(tr.qd).max() <= VEL_LIMIT_RAD_S + 1e-9
    assert np.abs(tr.qdd).max() <= ACC_LIMIT_RAD_S2 + 1e-9


def test_phase_synchronised_motion_is_a_joint_space_line() -> None:
    q0, q1 = np.zeros(6), np.array([1.0, -0.5, 0.3, 2.0, -1.0, 0.1])
    tr = joint_trajectory(q0, q1)
    d = q1 - q0
    s = (tr.q_rad - q0) @ d / (d @ d)
    np.testing.assert_allclose(tr.q_rad, q0 + np.outer(s, d), atol=1e-9)


def test_large_move_reaches_velocity_limit_and_lasts_as_expected() -> None:
    """A 3 rad move: a bang-bang profile of 5 rad/s^2 and pi rad/s takes 3/pi + pi/5 = 1.583 s
    without a jerk limit; the jerk limit adds a_max / j_max = 0.125 s."""
    tr = joint_trajectory(np.zeros(1), np.array([3.0]))
    assert tr.duration_s == pytest.approx(3.0 / math.pi + math.pi / 5.0 + 5.0 / 40.0, rel=1e-6)
    assert np.abs(tr.qd).max() == pytest.approx(math.pi, rel=1e-6)


def test_waypoints_stop_at_each() -> None:
    w = np.array([[0.0, 0.0], [1.0, 0.5], [0.2, -0.4]])
    tr = waypoint_trajectory(w)
    for p in w:
        k = int(np.argmin(np.linalg.norm(tr.q_rad - p, axis=1)))
        np.testing.assert_allclose(tr.q_rad[k], p, atol=1e-9)
        np.testing.assert_allclose(tr.qd[k], 0.0, atol=1e-9)
    v, acc = finite_difference_peaks(tr.t_s, tr.q_rad)
    assert v <= VEL_LIMIT_RAD_S + 1e-6 and acc <= ACC_LIMIT_RAD_S2 + 1e-6


def test_path_profile_monotone() -> None:
    p = path_profile(0.2, 0.1, 0.5, 5.0)
    assert p.q_rad[0, 0] == 0.0 and p.q_rad[-1, 0] == 0.2
    assert np.all(np.diff(p.q_rad[:, 0]) >= -1e-12)
    assert np.abs(p.qd).max() <= 0.1 + 1e-9


def test_zero_move_and_bad_input() -> None:
    tr = joint_trajectory(np.ones(6), np.ones(6))
    assert tr.duration_s == 0.0 and tr.q_rad.shape == (1, 6)
    with pytest.raises(InputError, match="q_goal"):
        joint_trajectory(np.zeros(6), np.zeros(5))
    with pytest.raises(InputError, match="q_start"):
        joint_trajectory([np.nan] * 6, np.zeros(6))
