"""Cartesian straight lines: deviation bound, joint speed limit, the other arm held."""

from __future__ import annotations

import math

import numpy as np
import pytest

from models.motion.cartesian import CartesianLimits, cartesian_line
from models.motion.trajectory import VEL_LIMIT_RAD_S
from models.robot.kinematics import DualArmKinematics, rotation_angle

Q = np.array([0.0, -0.3, 0.3, 0.0, 0.6, 0.0])


def _dist_to_segment(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    d = b - a
    s = float(np.clip((p - a) @ d / (d @ d), 0.0, 1.0))
    return float(np.linalg.norm(p - (a + s * d)))


@pytest.mark.parametrize("delta", [[0.10, 0.05, -0.10], [0.0, -0.15, 0.0], [-0.08, 0.0, 0.12]])
def test_line_within_deviation_bound(kin: DualArmKinematics, delta: list[float]) -> None:
    q = {"left": Q, "right": Q}
    T0 = kin.fk("right", Q)
    T1 = T0.copy()
    T1[:3, 3] += delta
    path = cartesian_line(kin, "right", q, T1)
    assert path.ok, path.reason
    worst = 0.0
    for qi in path.q_rad:  # independent FK, not the solver's own residual
        T = kin.fk("right", qi)
        worst = max(worst, _dist_to_segment(T[:3, 3], T0[:3, 3], T1[:3, 3]))
        assert rotation_angle(T[:3, :3], T0[:3, :3]) <= math.radians(1.0)
    assert worst <= 0.002
    np.testing.assert_allclose(kin.fk("right", path.q_rad[-1])[:3, 3], T1[:3, 3], atol=1e-3)
    v = np.abs(np.diff(path.q_rad, axis=0) / np.diff(path.t_s)[:, None]).max()
    assert v <= VEL_LIMIT_RAD_S * (1 + 1e-6)
    tool_v = np.linalg.norm(np.diff([kin.fk("right", qi)[:3, 3] for qi in path.q_rad], axis=0),
                            axis=1) / np.diff(path.t_s)
    assert tool_v.max() <= CartesianLimits().vel_m_s * 1.05


def test_line_with_rotation(kin: DualArmKinematics) -> None:
    q = {"left": Q, "right": Q}
    T0 = kin.fk("left", Q)
    c, s = math.cos(0.6), math.sin(0.6)
    T1 = T0.copy()
    T1[:3, :3] = T0[:3, :3] @ np.array([[1.0, 0, 0], [0, c, -s], [0, s, c]])
    T1[:3, 3] += [0.05, 0.0, 0.05]
    path = cartesian_line(kin, "left", q, T1)
    assert path.ok, path.reason
    T = kin.fk("left", path.q_rad[-1])
    assert rotation_angle(T[:3, :3], T1[:3, :3]) <= math.radians(1.0)
    assert path.max_deviation_m <= 0.002


def test_line_out_of_reach_fails_with_reason(kin: DualArmKinematics) -> None:
    q = {"left": Q, "right": Q}
    T1 = kin.fk("right", Q)
    T1[:3, 3] += [0.6, 0.0, 0.0]
    path = cartesian_line(kin, "right", q, T1)
    assert not path.ok
    assert "deviation" in path.reason


class JumpingKin:
    """A stand-in kinematics whose IK tracks the line exactly but flips joint 4 by 1 rad
    (a wrist branch change) past s = 0.5: the tool stays on the line, the joints jump."""

    def __init__(self) -> None:
        self.calls = 0

    def fk(self, side, q):  # noqa: ANN001, ANN201
        T = np.eye(4)
        T[:3, 3] = [0.3 + float(q[0]), 0.0, 0.3]
        return T

    def ik(self, side, T, seed, hold_other=True, dt_s=0.01):  # noqa: ANN001, ANN201
        from types import SimpleNamespace

        self.calls += 1
        q = np.zeros(6)
        q[0] = float(T[0, 3]) - 0.3
        q[3] = 1.0 if q[0] > 0.05 else 0.0
        return SimpleNamespace(q={side: q, "right" if side == "left" else "left": np.zeros(6)},
                               residual_pos_m=0.0, residual_rot_rad=0.0, reason="",
                               min_distance_m=0.1)

    def nearest_pair(self, q):  # noqa: ANN001, ANN201
        return "a", "b", 0.1


def test_an_ik_branch_jump_fails_at_once_instead_of_retiming_without_end():
    """Retiming cannot smooth a jump: it used to shrink the speed ~100x per attempt (the samples
    grew as much), and one wire-move line ran for hours."""
    kin = JumpingKin()
    T_goal = np.eye(4)
    T_goal[:3, 3] = [0.4, 0.0, 0.3]  # 0.1 m along x
    path = cartesian_line(kin, "left", {"left": np.zeros(6), "right": np.zeros(6)}, T_goal)
    assert not path.ok
    assert "jumped 1.00 rad in one sample" in path.reason
    first_attempt = len(path.t_s)  # one attempt only: its samples, no retimed ones
    # the IK at every 5th sample, and at every sample of the stretch with the jump
    assert kin.calls < first_attempt - 1
    assert kin.calls >= (first_attempt - 1) // 5


def test_the_ik_runs_at_every_stride_th_sample_and_the_rest_are_checked_by_fk():
    """On a line that tracks cleanly the IK is solved at every 5th sample and the last only;
    stride 1 solves every sample (the line as first built), to the same joints at the knots."""
    T_goal = np.eye(4)
    T_goal[:3, 3] = [0.34, 0.0, 0.3]  # 40 mm along x: no jump (that needs 50 mm)
    q0 = {"left": np.zeros(6), "right": np.zeros(6)}
    strided, every = JumpingKin(), JumpingKin()
    a = cartesian_line(strided, "left", q0, T_goal)
    b = cartesian_line(every, "left", q0, T_goal, CartesianLimits(ik_stride=1))
    assert a.ok and b.ok and len(a.t_s) == len(b.t_s)
    n = len(a.t_s)
    assert every.calls == n - 1
    assert strided.calls == len(range(5, n, 5)) + (0 if (n - 1) % 5 == 0 else 1)
    # joints linear in the path parameter between the knots: this stand-in's IK is linear too
    np.testing.assert_allclose(a.q_rad, b.q_rad, atol=1e-12)


class HeldOffKin(JumpingKin):
    """The IK tracks the line but is held 3 mm off it past s = 0.5 by its collision margin (the
    nearest pair at the margin), or, with `pair_m` far from it, lags it there."""

    def __init__(self, pair_m: float) -> None:
        super().__init__()
        self.pair_m = pair_m
        self.params = DualArmKinematics().params

    def ik(self, side, T, seed, hold_other=True, dt_s=0.01):  # noqa: ANN001, ANN201
        r = super().ik(side, T, seed, hold_other, dt_s)
        r.q[side][3] = 0.0  # no branch jump here
        r.residual_pos_m = 0.003 if r.q[side][0] > 0.05 else 0.0
        return r

    def nearest_pair(self, q):  # noqa: ANN001, ANN201
        return "left_gripper", "right_forearm", self.pair_m


def test_a_line_held_off_by_the_collision_margin_is_not_retimed_but_a_lag_is():
    T_goal = np.eye(4)
    T_goal[:3, 3] = [0.4, 0.0, 0.3]  # 0.1 m along x
    q0 = {"left": np.zeros(6), "right": np.zeros(6)}
    margin = DualArmKinematics().params.collision_margin_m
    held, lag = HeldOffKin(margin + 0.0005), HeldOffKin(0.05)
    a = cartesian_line(held, "left", q0, T_goal)
    b = cartesian_line(lag, "left", q0, T_goal)
    assert not a.ok and not b.ok and "deviation 3.00 mm" in a.reason
    assert "nearest collision pair left_gripper - right_forearm, 5.5 mm" in a.reason
    # held off: one attempt; lagging: retimed max_retime times, each slower (more samples)
    assert lag.calls > 4 * held.calls
