"""Dual-arm placo IK on the rig URDF: round trips, holding, unreachable poses, determinism."""

from __future__ import annotations

import math

import numpy as np
import pytest

from models.errors import InputError
from models.robot.kinematics import DualArmKinematics, rotation_angle
from models.robot.vx300s_ik import LOWER, UPPER, analytic_ik

HOME = np.array([0.0, -0.5, 0.5, 0.0, 0.5, 0.0])


def _random_reachable(kin: DualArmKinematics, side: str, rng: np.random.Generator) -> np.ndarray:
    other = "right" if side == "left" else "left"
    while True:
        q = rng.uniform(kin.lower[side], kin.upper[side])
        kin.set_configuration({side: q, other: HOME})
        T = kin.frame_pose(f"{side}_ee_pinch")
        if T[2, 3] > 0.05 and kin.min_distance() > 0.005:
            return T


def test_urdf_loaded_with_collision_pairs(kin: DualArmKinematics) -> None:
    assert kin.urdf_path.is_absolute()
    assert len(kin.robot.distances()) == 76  # collisions.json pairs, not all link pairs
    np.testing.assert_allclose(kin.T_world_base["left"][:3, 3], [0, 0.1778, 0])
    np.testing.assert_allclose(kin.T_world_base["right"][:3, 3], [0, -0.1778, 0])


def test_fk_home_matches_rig_geometry(kin: DualArmKinematics) -> None:
    """All joints zero: shoulder at z 0.12705, elbow 0.05955 forward / 0.3 up, then 0.3 +
    0.069744 + 0.1 forward to the pinch point, tool axes aligned with the world."""
    T = kin.fk("left", np.zeros(6))
    np.testing.assert_allclose(T[:3, 3], [0.05955 + 0.2 + 0.1 + 0.069744 + 0.1, 0.1778,
                                          0.079 + 0.04805 + 0.3], atol=1e-9)
    np.testing.assert_allclose(T[:3, :3], np.eye(3), atol=1e-9)


@pytest.mark.parametrize("side", ["left", "right"])
def test_round_trip_random_reachable(kin: DualArmKinematics, side: str) -> None:
    rng = np.random.default_rng(11 if side == "left" else 12)
    other = "right" if side == "left" else "left"
    for _ in range(60):
        T = _random_reachable(kin, side, rng)
        r = kin.ik(side, T, {side: HOME, other: HOME})
        assert r.success, r.reason
        T2 = kin.fk(side, r.q[side])
        assert np.linalg.norm(T2[:3, 3] - T[:3, 3]) <= 1e-3
        assert rotation_angle(T2[:3, :3], T[:3, :3]) <= math.radians(1.0)
        assert np.all(r.q[side] >= kin.lower[side] - 1e-9)
        assert np.all(r.q[side] <= kin.upper[side] + 1e-9)
        np.testing.assert_array_equal(r.q[other], HOME)  # held
        assert r.min_distance_m >= 0.0


def test_analytic_solutions_are_exact(kin: DualArmKinematics) -> None:
    rng = np.random.default_rng(5)
    Tb_inv = np.linalg.inv(kin.T_world_base["left"])
    for _ in range(200):
        q = rng.uniform(LOWER, UPPER)
        T = kin.fk("left", q)
        sols, deficit = analytic_ik(Tb_inv @ T, np.zeros(6))
        assert sols and deficit == 0.0
        for s in sols:
            np.testing.assert_allclose(kin.fk("left", s), T, atol=1e-9)


def test_holding_while_reaching(kin: DualArmKinematics) -> None:
    """The left arm holds the wire; the right one reaches to several poses near it. The left tool
    frame stays within 1 mm / 1 deg and the arms keep apart."""
    q_hold = np.array([-0.1, 0.2, 0.1, 0.0, 0.6, 0.0])
    T_hold = kin.fk("left", q_hold)
    q = {"left": q_hold, "right": HOME.copy()}
    for dy in (0.30, 0.22, 0.16):
        T = T_hold.copy()
        T[:3, 3] += [0.0, -dy, -0.05]
        r = kin.ik("right", T, q)
        assert r.success, r.reason
        q = r.q
        T_left = kin.fk("left", q["left"])
        assert np.linalg.norm(T_left[:3, 3] - T_hold[:3, 3]) <= 1e-3
        assert rotation_angle(T_left[:3, :3], T_hold[:3, :3]) <= math.radians(1.0)
        assert kin.min_distance(q) >= 0.0


def test_reaching_into_the_held_arm_fails_with_reason(kin: DualArmKinematics) -> None:
    q_hold = np.array([-0.3, 0.2, 0.1, 0.0, 0.6, 0.0])
    T = kin.fk("left", q_hold)  # the right arm's tool exactly where the left one's is
    r = kin.ik("right", T, {"left": q_hold, "right": HOME})
    assert not r.success
    assert r.reason


def test_unreachable_pose_reason(kin: DualArmKinematics) -> None:
    T = np.eye(4)
    T[:3, 3] = [1.5, -0.17, 0.3]
    r = kin.ik("right", T, {"left": HOME, "right": HOME})
    assert not r.success
    assert "out of reach" in r.reason
    assert r.residual_pos_m > 0.5


def test_deterministic(kin: DualArmKinematics) -> None:
    T = kin.fk("right", np.array([0.4, 0.3, -0.2, 0.5, 0.4, -0.3]))
    seed = {"left": HOME, "right": HOME}
    a = kin.ik("right", T, seed)
    kin.fk("right", np.array([1.0, -1.0, 1.0, 1.0, 1.0, 1.0]))  # disturb the internal state
    b = kin.ik("right", T, seed)
    np.testing.assert_array_equal(a.q["right"], b.q["right"])


def test_bad_input(kin: DualArmKinematics) -> None:
    with pytest.raises(InputError, match="side"):
        kin.fk("middle", HOME)  # type: ignore[arg-type]
    with pytest.raises(InputError, match="T_world_tool"):
        kin.ik("left", np.zeros((3, 3)), {"left": HOME, "right": HOME})
    with pytest.raises(InputError, match="q_seed"):
        kin.ik("left", np.eye(4), {"left": HOME})  # type: ignore[dict-item]


def test_hold_other_false_lets_the_other_arm_make_room(kin: DualArmKinematics) -> None:
    """Close beside the left gripper: with the left arm held the collision constraint stops the
    right one short; released, placo moves the left arm aside and both are collision-free."""
    q_left = np.array([-0.1, 0.2, 0.1, 0.0, 0.6, 0.0])
    T = kin.fk("left", q_left)
    T[:3, 3] += [0.0, -0.10, -0.05]
    seed = {"left": q_left, "right": HOME}
    held = kin.ik("right", T, seed, hold_other=True)
    assert not held.success and "residual" in held.reason
    free = kin.ik("right", T, seed, hold_other=False)
    assert free.success, free.reason
    assert np.abs(free.q["left"] - q_left).max() > 0.01  # the left arm moved
    assert kin.min_distance(free.q) >= 0.0
    T2 = kin.fk("right", free.q["right"])
    assert np.linalg.norm(T2[:3, 3] - T[:3, 3]) <= 1e-3


def test_free_other_arm_stays_put_when_not_in_the_way(kin: DualArmKinematics) -> None:
    q_left = np.array([0.3, -0.2, 0.3, 0.0, 0.5, 0.0])
    T = kin.fk("right", np.array([-0.3, 0.1, 0.2, 0.0, 0.5, 0.0]))
    r = kin.ik("right", T, {"left": q_left, "right": HOME}, hold_other=False)
    assert r.success, r.reason
    np.testing.assert_allclose(r.q["left"], q_left, atol=1e-6)


def test_the_nearest_pair_is_the_smallest_of_the_pair_distances(kin: DualArmKinematics) -> None:
    """`nearest_pair` names two different geometries at `min_distance` (to 1e-12 m)."""
    q = {"left": np.array([0.0, -1.0, 1.2, 0.0, 0.5, 0.0]),
         "right": np.array([0.0, -1.0, 1.2, 0.0, 0.5, 0.0])}
    a, b, d = kin.nearest_pair(q)
    assert a and b and a != b
    assert d == pytest.approx(kin.min_distance(q), abs=1e-12)
