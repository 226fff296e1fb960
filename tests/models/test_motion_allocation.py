"""Task allocation (thesis 3.4.6, errata 16: right = -y)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from models.errors import InputError
from models.planning.allocation import allocate

TARGET = np.array([0.50, 0.0, 0.35])


def test_end_right_of_target_right_arm_moves_wire() -> None:
    a = allocate([0.45, 0.02, 0.40], [0.0, -1.0, 0.0], 0.10, TARGET)
    assert (a.wire_arm, a.target_arm) == ("right", "left")
    assert a.lateral_offset_m == pytest.approx(-0.08)
    np.testing.assert_allclose(a.trajectory_end, [0.45, -0.08, 0.40])


def test_end_left_of_target_left_arm_moves_wire() -> None:
    a = allocate([0.45, -0.02, 0.40], [0.0, 1.0, 0.0], 0.10, TARGET)
    assert (a.wire_arm, a.target_arm) == ("left", "right")


def test_end_decides_not_the_grasp_point() -> None:
    # grasp point left of the target, but the push carries it to the right: right arm.
    a = allocate([0.45, 0.03, 0.40], [0.0, -0.6, 0.8], 0.10, TARGET)
    assert a.wire_arm == "right"


def test_ties_use_grasp_point_then_push_then_right() -> None:
    assert allocate([0.45, -0.05, 0.4], [0, 1, 0], 0.05, TARGET).wire_arm == "right"
    assert allocate([0.45, 0.05, 0.4], [0, -1, 0], 0.05, TARGET).wire_arm == "left"
    assert allocate([0.45, 0.0, 0.4], [0, 0, 1], 0.05, TARGET).wire_arm == "right"


def test_bad_input_named() -> None:
    with pytest.raises(InputError, match="push_vector"):
        allocate([0, 0, 0], [0, 0, 0], 0.1, TARGET)
    with pytest.raises(InputError, match="move_distance_m"):
        allocate([0, 0, 0], [0, 1, 0], -0.1, TARGET)


@settings(max_examples=200, deadline=None)
@given(
    st.floats(-0.3, 0.3), st.floats(-np.pi, np.pi), st.floats(0.0, 0.2), st.floats(-0.2, 0.2)
)
def test_arms_never_cross(gy: float, ang: float, dist: float, ty: float) -> None:
    """The wire arm's final tool point is on its own side of the target, the target arm on the
    other: the left arm always works at larger y than the right one."""
    v = np.array([0.0, np.cos(ang), np.sin(ang)])
    a = allocate([0.45, gy, 0.4], v, dist, [0.5, ty, 0.35])
    end_y = gy + dist * np.cos(ang)
    if abs(end_y - ty) > 1e-3:
        wire_y, target_y = end_y, ty
        left_y, right_y = (wire_y, target_y) if a.wire_arm == "left" else (target_y, wire_y)
        assert left_y > right_y
