"""models.robot.hand_wrench: the wrench on a hand from the joint efforts, checked against its own
maths
(seeded random arms and wrenches, the Jacobian against finite differences of the forward
kinematics) and against the rig: a known force pushed on the MuJoCo arm's hand."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from devices.rig.scenario import generate
from devices.rig.sim import SimRig
from models.errors import InputError
from models.robot.hand_wrench import HandWrenchEstimator
from models.robot.kinematics import DualArmKinematics

INCH = 0.0254


@pytest.fixture(scope="module")
def est() -> HandWrenchEstimator:
    return HandWrenchEstimator()


def random_q(rng: np.random.Generator, kin: DualArmKinematics, side: str) -> np.ndarray:
    lo, hi = kin.lower[side], kin.upper[side]  # type: ignore[index]
    return lo + (hi - lo) * (0.2 + 0.6 * rng.random(6))


def test_jacobian_linear_rows_match_finite_differences_of_the_tool_point(est, kin):
    rng = np.random.default_rng(7)
    h = 1e-6
    for side in ("left", "right"):
        for _ in range(5):
            q = random_q(rng, kin, side)
            J = est.jacobian(side, q)
            num = np.empty((3, 6))
            for j in range(6):
                dq = np.zeros(6)
                dq[j] = h
                num[:, j] = (kin.fk(side, q + dq)[:3, 3] - kin.fk(side, q - dq)[:3, 3]) / (2 * h)
            np.testing.assert_allclose(J[:3], num, atol=1e-6)


def test_gravity_alone_is_no_wrench_and_a_wrench_is_recovered(est, kin):
    rng = np.random.default_rng(11)
    for side in ("left", "right"):
        for _ in range(5):
            q = random_q(rng, kin, side)
            g = est.gravity_Nm(side, q)
            assert float(np.abs(g[1:3]).max()) > 0.1  # the shoulder and elbow carry the arm
            assert est.estimate(side, q, g).pull_N < 1e-9
            W = np.concatenate([rng.normal(0, 3, 3), rng.normal(0, 0.1, 3)])
            effort = g - est.jacobian(side, q).T @ W
            got = est.estimate(side, q, effort)
            np.testing.assert_allclose(got.force_N, W[:3], atol=1e-8)
            np.testing.assert_allclose(got.torque_Nm, W[3:], atol=1e-8)
            assert got.pull_N == pytest.approx(float(np.linalg.norm(W[:3])), abs=1e-8)
            assert got.residual_Nm < 1e-8


@pytest.mark.sim
def test_a_force_pushed_on_the_rigs_hand_is_measured_from_its_efforts(est, kin):
    """The rig's servos report their torque (position servos with gravity compensation): held
    still under a known force at the tool point, the estimate recovers it within 0.02 N."""
    rig = SimRig(generate(1, 0.5 * INCH, "horizontal"), noise=False)
    try:
        m, d = rig.model, rig.data
        rng = np.random.default_rng(3)
        for side in ("left", "right"):
            state = rig.arm_state(side)
            assert est.estimate(side, state.q_rad, state.effort_Nm).pull_N < 0.02
            body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f"{side}_gripper_link")
            for _ in range(2):
                F = rng.normal(0.0, 2.0, 3)
                p = kin.fk(side, np.asarray(rig.arm_state(side).q_rad))[:3, 3]
                for _ in range(1500):  # 3 s: the servo settles under the load
                    d.qfrc_applied[:] = 0.0
                    mujoco.mj_applyFT(m, d, F, np.zeros(3), p, body, d.qfrc_applied)
                    rig.step(0.002)
                state = rig.arm_state(side)
                got = est.estimate(side, state.q_rad, state.effort_Nm)
                np.testing.assert_allclose(got.force_N, F, atol=0.02)
            d.qfrc_applied[:] = 0.0
    finally:
        rig.close()


def test_bad_input_names_the_field(est):
    with pytest.raises(InputError, match="effort_Nm"):
        est.estimate("left", np.zeros(6), np.zeros(5))
    with pytest.raises(InputError, match="q_rad"):
        est.estimate("left", np.full(6, np.nan), np.zeros(6))
    with pytest.raises(InputError, match="side"):
        est.estimate("middle", np.zeros(6), np.zeros(6))  # type: ignore[arg-type]
    with pytest.raises(InputError, match="urdf_path"):
        HandWrenchEstimator("/nonexistent.urdf")
