"""Simulated arms and grippers: trajectories reach their goals, bad goals are rejected with a
reason, and a friction grasp holds the wire through a 5 cm move (real arm, real rod)."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np
import pytest

from devices.client.interfaces import GoalStatus, JointTrajectory
from devices.rig.arms import EFFORT_FILTER_S, GOAL_TOLERANCE_RAD, HOME_Q
from devices.rig.grasp_setup import grasp_frame, grasp_middle, wait_goal
from devices.rig.mj_ik import ArmIK, joint_move
from devices.rig.scenario import generate
from devices.rig.settle import rod_points
from devices.rig.sim import SimRig

pytestmark = pytest.mark.sim  # MuJoCo: the simulated rig

INCH = 0.0254


@pytest.fixture(scope="module")
def rig() -> SimRig:
    r = SimRig(generate(1, 0.375 * INCH, "horizontal"), noise=False)
    yield r
    r.close()


def test_trajectory_reaches_goal_within_tolerance(rig: SimRig) -> None:
    ik = ArmIK(rig.model, "right")
    q0 = rig.arm_state("right").q_rad
    goal_T = np.eye(4)
    goal_T[:3, :3] = np.array([[1.0, 0, 0], [0, 1, 0], [0, 0, 1]])
    goal_T[:3, 3] = [0.30, -0.20, 0.30]
    sol = ik.solve(goal_T, np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0]))
    assert sol.ok
    traj = joint_move(q0, sol.q)
    assert rig.start_trajectory("right", traj) is None
    assert rig.trajectory_status("right")[0] == GoalStatus.ACTIVE
    t_start = rig.time_s
    wait_goal(rig, lambda: rig.trajectory_status("right"))
    status, progress, message = rig.trajectory_status("right")
    assert status == GoalStatus.SUCCEEDED, message
    assert progress == 1.0
    assert rig.time_s - t_start >= traj.t_s[-1]
    state = rig.arm_state("right")
    assert np.max(np.abs(state.q_rad - sol.q)) <= GOAL_TOLERANCE_RAD
    pinch = ik.fk(state.q_rad)[:3, 3]
    assert np.linalg.norm(pinch - goal_T[:3, 3]) < 0.003
    # holding still against gravity: the servo effort (low-passed, EFFORT_FILTER_S) is the
    # gravity torque, within the limits
    rig.step(5 * EFFORT_FILTER_S)
    state = rig.arm_state("right")
    assert np.all(np.abs(state.effort_Nm) <= [10, 20, 15, 2, 5, 1])
    gravity = rig.data.qfrc_bias[rig.arms["right"].dadr]
    np.testing.assert_allclose(state.effort_Nm, gravity, atol=0.03)
    assert abs(gravity[1]) > 0.1
    # the other arm did not move
    np.testing.assert_allclose(rig.arm_state("left").q_rad, HOME_Q, atol=2e-3)
    assert not rig.tracker.events["arm_arm"] and not rig.tracker.events["arm_panel"]


@pytest.mark.parametrize(("t", "q", "needle"), [
    ([0.5, 1.0], [HOME_Q, HOME_Q + [0, 0, np.nan, 0, 0, 0]], "NaN"),
    ([0.5, 0.5], [HOME_Q, HOME_Q], "strictly increasing"),
    ([1.0, 0.5], [HOME_Q, HOME_Q], "strictly increasing"),
    ([1.0], [HOME_Q + [0, 3.0, 0, 0, 0, 0]], "shoulder"),
    ([0.1], [HOME_Q + [2.0, 0, 0, 0, 0, 0]], "rad/s"),
    ([-1.0], [HOME_Q], "< 0"),
])
def test_bad_trajectories_are_rejected_with_a_reason(rig: SimRig, t: list[float],
                                                     q: list[np.ndarray], needle: str) -> None:
    traj = JointTrajectory(np.array(t, dtype=float), np.array(q, dtype=float))
    reason = rig.start_trajectory("left", traj)
    assert reason is not None and needle in reason
    bad_shape = JointTrajectory(np.array([1.0]), np.zeros((1, 5)))
    assert "shape" in (rig.start_trajectory("left", bad_shape) or "")
    assert "side" in (rig.start_trajectory("middle", traj) or "")  # type: ignore[arg-type]


def test_hung_arm_estop_and_preempt(rig: SimRig) -> None:
    q0 = rig.arm_state("left").q_rad
    far = joint_move(q0, q0 + [0.4, 0.2, 0, 0, 0, 0])
    assert rig.start_trajectory("left", far) is None
    rig.step(0.2)
    assert rig.start_trajectory("left", joint_move(rig.arm_state("left").q_rad, q0)) is None
    assert rig.trajectory_status("left")[0] == GoalStatus.ACTIVE  # the new goal preempted
    wait_goal(rig, lambda: rig.trajectory_status("left"))
    assert rig.trajectory_status("left")[0] == GoalStatus.SUCCEEDED
    rig.set_fault("arm_hung", {"side": "left"})
    assert rig.start_trajectory("left", far) is None
    rig.step(1.0)
    status, progress, _ = rig.trajectory_status("left")
    assert status == GoalStatus.ACTIVE
    np.testing.assert_allclose(rig.arm_state("left").q_rad, q0, atol=2e-3)
    rig.set_fault("estop", {"on": True})
    assert rig.trajectory_status("left")[0] == GoalStatus.ABORTED
    assert rig.arm_state("left").estop
    assert "e-stop" in (rig.start_trajectory("left", far) or "")
    assert "e-stop" in (rig.start_gripper("left", "close", 5.0) or "")
    rig.set_fault("clear", {})
    assert rig.start_trajectory("left", joint_move(rig.arm_state("left").q_rad, q0)) is None
    wait_goal(rig, lambda: rig.trajectory_status("left"))
    assert rig.trajectory_status("left")[0] == GoalStatus.SUCCEEDED


@pytest.mark.parametrize("thickness_in", [0.25, 0.5])
def test_gripper_holds_wire_through_a_5cm_move(thickness_in: float) -> None:
    scenario = generate(1, thickness_in * INCH, "horizontal")
    rig = SimRig(scenario, noise=False)
    ik = ArmIK(rig.model, "left")
    rod = rod_points(rig.data)
    i = len(rod) // 2
    T_grasp = grasp_frame(rod, i)
    T_pre = T_grasp.copy()
    T_pre[:3, 3] -= 0.08 * T_grasp[:3, 0]
    pre = ik.solve(T_pre, rig.arm_state("left").q_rad)
    assert pre.ok
    assert rig.start_trajectory("left", joint_move(rig.arm_state("left").q_rad, pre.q)) is None
    wait_goal(rig, lambda: rig.trajectory_status("left"))
    approach, ok = ik.line(T_pre, T_grasp, pre.q, 1.5)
    assert ok and rig.start_trajectory("left", approach) is None
    wait_goal(rig, lambda: rig.trajectory_status("left"))
    assert rig.trajectory_status("left")[0] == GoalStatus.SUCCEEDED
    assert rig.start_gripper("left", "close", 5.0) is None
    wait_goal(rig, lambda: rig.gripper_status("left"))
    assert rig.gripper_status("left")[0] == GoalStatus.SUCCEEDED
    assert rig.gripper_result("left")["grasped"] is True
    # move 5 cm toward the chord's midpoint (and never toward the panel)
    mid = 0.5 * (np.array(scenario.end_a_m) + np.array(scenario.end_b_m))
    d = mid - rod[i]
    d[0] = min(d[0], 0.0)
    d /= np.linalg.norm(d)
    T_move = T_grasp.copy()
    T_move[:3, 3] += 0.05 * d
    wire0 = rod_points(rig.data)[i]
    pinch0 = ik.fk(rig.arm_state("left").q_rad)[:3, 3]
    move, ok = ik.line(T_grasp, T_move, rig.arm_state("left").q_rad, 1.5)
    assert ok and rig.start_trajectory("left", move) is None
    wait_goal(rig, lambda: rig.trajectory_status("left"))
    assert rig.trajectory_status("left")[0] == GoalStatus.SUCCEEDED
    rig.step(0.3)
    state = rig.arm_state("left")
    pinch1 = ik.fk(state.q_rad)[:3, 3]
    wire1 = rod_points(rig.data)[i]
    assert np.linalg.norm(pinch1 - pinch0) == pytest.approx(0.05, abs=0.003)
    slip = np.linalg.norm((wire1 - wire0) - (pinch1 - pinch0))
    assert slip < 0.006, slip
    assert np.linalg.norm(wire1 - wire0) > 0.044
    # opening near the diameter (pads press in by at most a millimetre), squeezing at 5 N
    diameter = thickness_in * INCH
    assert diameter - 0.0012 < state.gripper_opening_m < diameter + 0.0005
    assert state.gripper_effort_N == pytest.approx(5.0, rel=0.02)
    assert rig.tracker.pairs.get("wire-left", 0) > 0
    rig.close()


def test_weak_grip_slips_under_the_slip_fault() -> None:
    """With the squeeze cut to 10 % and slick pads, the same move drags much less wire."""
    scenario = generate(1, 0.5 * INCH, "horizontal")
    rig = SimRig(scenario, noise=False)
    held = grasp_middle(rig, "left", 5.0)
    ik, i, T_grasp = held.ik, held.node, held.T_world_grasp
    rig.set_fault("gripper_slip", {"side": "left", "force_scale": 0.1, "friction_scale": 0.2})
    T_move = T_grasp.copy()
    T_move[:3, 3] += np.array([-0.05, 0.0, 0.0])  # straight out, against the wire's tension
    wire0 = rod_points(rig.data)[i]
    move, _ = ik.line(T_grasp, T_move, rig.arm_state("left").q_rad, 1.5)
    rig.start_trajectory("left", move)
    wait_goal(rig, lambda: rig.trajectory_status("left"))
    wire1 = rod_points(rig.data)[i]
    assert np.linalg.norm(wire1 - wire0) < 0.035
    # the squeeze is read from the pads' contacts, not echoed: 10 % of 5 N, and less as the
    # wire slides out, below the mission's grasp-check floor (30 % of the command)
    assert rig.arm_state("left").gripper_effort_N < 0.3 * 5.0
    rig.close()


def test_the_squeeze_reads_near_zero_closing_on_nothing() -> None:
    """A current-sensing servo reads what the fingers push against: nothing while they close
    freely and once they have met (the command is 5 N all the while)."""
    rig = SimRig(generate(1, 0.5 * INCH, "horizontal"), noise=False)
    rig.start_gripper("right", "close", 5.0)
    moving = []
    for _ in range(10):
        rig.step(0.02)
        moving.append(rig.arm_state("right").gripper_effort_N)
    wait_goal(rig, lambda: rig.gripper_status("right"))
    state = rig.arm_state("right")
    assert state.gripper_opening_m < 0.003  # closed on nothing
    assert max(moving) < 0.1 and state.gripper_effort_N < 0.1
    assert rig.gripper_result("right")["grasped"] is False
    rig.close()


def test_trajectory_validation_never_raises_and_accepts_only_valid_goals(rig: SimRig) -> None:
    from hypothesis import given, settings
    from hypothesis import strategies as st

    arm = rig.arms["left"]
    values = st.one_of(st.floats(-4.0, 4.0), st.sampled_from([np.nan, np.inf, -np.inf]))

    @settings(max_examples=150, deadline=None, derandomize=True)
    @given(st.integers(1, 6).flatmap(lambda m: st.tuples(
        st.lists(st.floats(-1.0, 5.0) | st.just(np.nan), min_size=m, max_size=m),
        st.lists(st.lists(values, min_size=6, max_size=6), min_size=m, max_size=m))))
    def check(tq: tuple[list[float], list[list[float]]]) -> None:
        t, q = np.array(tq[0]), np.array(tq[1])
        reason = arm.validate(JointTrajectory(t, q))
        if reason is None:
            assert np.all(np.isfinite(t)) and np.all(np.isfinite(q)) and t[0] >= 0
            assert np.all(np.diff(t) > 0)
            assert np.all(q >= arm.lower - 1e-6) and np.all(q <= arm.upper + 1e-6)
        else:
            assert isinstance(reason, str) and reason

    check()
