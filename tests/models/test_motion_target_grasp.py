"""Target grasp repository geometry (relative to the target frame)."""

from __future__ import annotations

import numpy as np
import pytest

from models.geometry.scene import Target
from models.motion.target_grasp import PALM_FROM_PINCH_M, grasp_candidates
from models.planning.wire_grasp import PAD_HALF_LENGTH_M


def _target(size: float = 0.0508) -> Target:
    # local +x is the grasp axis; rotated 180 deg about z it points to world -x
    return Target(position_m=np.array([0.48, 0.05, 0.40]), quat_wxyz=np.array([0.0, 0, 0, 1]),
                  size_m=np.full(3, size), grasp_axis_local=np.array([1.0, 0, 0]))


@pytest.mark.parametrize("size", [0.0508, 0.03, 0.09])
def test_fingers_hold_the_front_half_and_the_palm_clears(size: float) -> None:
    t = _target(size)
    g = np.array([-1.0, 0.0, 0.0])
    front = t.position_m + 0.5 * size * g
    cands = grasp_candidates(t)
    assert len(cands) == 18
    for c in cands:
        R = c.T_world_grasp[:3, :3]
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
        p = c.T_world_grasp[:3, 3]
        tip = p + PAD_HALF_LENGTH_M * R[:, 0]
        palm = p - PALM_FROM_PINCH_M * R[:, 0]
        assert (palm - front) @ g >= 0.003 - 1e-12  # palm outside the front face
        if c.name.endswith("pitch+0"):
            np.testing.assert_allclose(R[:, 0], -g, atol=1e-12)  # approach against g
            # fingertips at the middle of the target, or shallower if the palm needs room
            assert (front - tip) @ (-g) <= 0.5 * size + 1e-9
        # pre-grasp back along the tool's own axis, extraction along the grasp axis
        np.testing.assert_allclose(c.T_world_grasp[:3, 3] - c.T_world_pregrasp[:3, 3],
                                   0.10 * R[:, 0], atol=1e-12)
        np.testing.assert_allclose(c.T_world_postgrasp[:3, 3] - p, 0.15 * g, atol=1e-12)
    assert cands[0].name == "roll+0_pitch+0"


def test_cube_grasp_middle_exactly() -> None:
    t = _target(0.0508)
    c = grasp_candidates(t)[0]
    tip = c.T_world_grasp[:3, 3] + PAD_HALF_LENGTH_M * c.T_world_grasp[:3, 0]
    np.testing.assert_allclose(tip, t.position_m, atol=1e-12)  # fingertips at the centre plane
