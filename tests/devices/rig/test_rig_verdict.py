"""The rig's verdict on whole trials with the real arm: a clean extraction succeeds; extracting
through the wire, or hitting the panel, fails for the right reason."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import math

import numpy as np
import pytest

from devices.client.interfaces import GoalStatus, JointTrajectory
from devices.rig import layout as L
from devices.rig.mj_ik import ArmIK, joint_move
from devices.rig.scenario import generate, scenario_from_dict
from devices.rig.sim import SimRig
from models.errors import InputError

pytestmark = pytest.mark.sim  # MuJoCo: the simulated rig

INCH = 0.0254
CLEAR_SCENARIO = {  # wire high above the target: nothing in the way
    "seed": 0, "thickness": "0.375in", "layout": "horizontal",
    "end_a_m": [0.45, 0.27, 0.58], "end_b_m": [0.45, -0.27, 0.56], "slack": 0.06,
    "bulge_dir": [-0.5, 0.0, 0.86], "target_position_m": [0.4826, -0.06, 0.32],
    "exit_a_dir": [-0.78, -0.62, 0.0], "exit_b_dir": [-0.78, 0.62, 0.0],
}


def _wait(rig: SimRig, status_fn, max_s: float = 10.0) -> GoalStatus:  # noqa: ANN001
    t0 = rig.time_s
    while status_fn()[0] == GoalStatus.ACTIVE and rig.time_s - t0 < max_s:
        rig.step(0.05)
    return status_fn()[0]


def _extract(rig: SimRig, side: str, pull_m: float) -> None:
    """Grasp the cube across its y faces, approaching along +x, and pull it out along -x."""
    ik = ArmIK(rig.model, side)
    target = np.array(rig.scenario.target_position_m)
    socket_front = L.PANEL_FACE_X - L.SOCKET_DEPTH
    T = np.eye(4)
    T[:3, 3] = target
    T[0, 3] = socket_front - 0.0225 - 0.003  # pads clear of the socket walls
    T_pre = T.copy()
    T_pre[0, 3] -= 0.09
    pre = ik.solve(T_pre, np.zeros(6))
    assert pre.ok
    assert rig.start_trajectory(side, joint_move(rig.arm_state(side).q_rad, pre.q)) is None
    assert _wait(rig, lambda: rig.trajectory_status(side)) == GoalStatus.SUCCEEDED
    approach, ok = ik.line(T_pre, T, pre.q, 1.5)
    assert ok and rig.start_trajectory(side, approach) is None
    _wait(rig, lambda: rig.trajectory_status(side))
    assert rig.start_gripper(side, "close", 10.0) is None
    _wait(rig, lambda: rig.gripper_status(side))
    assert rig.gripper_result(side)["grasped"]
    T_out = T.copy()
    T_out[0, 3] -= pull_m
    pull, ok = ik.line(T, T_out, rig.arm_state(side).q_rad, 2.5)
    assert ok and rig.start_trajectory(side, pull) is None
    _wait(rig, lambda: rig.trajectory_status(side))


def test_clean_extraction_succeeds() -> None:
    rig = SimRig(scenario_from_dict(CLEAR_SCENARIO), noise=False)
    assert not rig.verdict()["success"]
    assert rig.verdict()["failed"] == ["target_extracted"]
    _extract(rig, "right", 0.09)
    v = rig.verdict()
    assert v["success"], v
    assert v["extraction_m"] >= L.CUBE_SIZE + L.EXTRACT_MARGIN
    assert v["extracting_arm"] == "right"
    gt = rig.ground_truth()
    # the cube came straight out along its grasp axis (world -x), by the slide's travel
    pos = np.array(gt["target_pose"]["position"])
    np.testing.assert_allclose(pos[1:], CLEAR_SCENARIO["target_position_m"][1:], atol=1e-9)
    assert CLEAR_SCENARIO["target_position_m"][0] - pos[0] == pytest.approx(v["extraction_m"],
                                                                            abs=2e-3)
    assert len(gt["marker_points_m"]) == 10 and len(gt["rod_points_m"]) == 32
    seg = np.linalg.norm(np.diff(np.array(gt["marker_points_m"]), axis=0), axis=1)
    np.testing.assert_allclose(seg, seg.mean(), rtol=0.05)  # evenly along the wire
    assert gt["max_strain"] < 0.005
    assert v["max_tension_N"] < 1.0  # at most the wire's own weight: nothing pulled it
    rig.close()


def test_extracting_through_the_wire_fails() -> None:
    rig = SimRig(generate(3, 0.375 * INCH, "horizontal"), noise=False)
    _extract(rig, "right", 0.09)
    v = rig.verdict()
    assert not v["success"]
    assert not (v["checks"]["wire_clear_of_target"] and
                v["checks"]["wire_clear_of_extracting_arm"]), v
    assert v["events"]["wire_extracting_arm"] is not None or \
        v["events"]["wire_target_during_extraction"] is not None
    rig.close()


def test_arm_panel_collision_is_reported() -> None:
    rig = SimRig(generate(3, 0.375 * INCH, "vertical"), noise=False)
    q0 = rig.arm_state("left").q_rad
    # straight out at the panel: the zero pose puts the pinch 2 cm behind the panel face
    traj = JointTrajectory(np.array([2.5]), np.array([[0.35, 0.0, 0.0, 0.0, 0.0, 0.0]]))
    assert rig.start_trajectory("left", traj) is None
    status = _wait(rig, lambda: rig.trajectory_status("left"))
    v = rig.verdict()
    assert "no_arm_panel_collision" in v["failed"]
    assert v["events"]["arm_panel"] is not None
    assert status in (GoalStatus.ABORTED, GoalStatus.SUCCEEDED)
    assert q0 is not None
    rig.close()


def test_step_rejects_bad_durations() -> None:
    rig = SimRig(generate(3, 0.375 * INCH, "vertical"), noise=False)
    for bad in (math.nan, -1.0, math.inf, "1"):
        with pytest.raises(InputError):
            rig.step(bad)  # type: ignore[arg-type]
    t = rig.time_s
    rig.step(0.0105)  # sub-step remainders accumulate: the clock stays exact
    rig.step(0.0095)
    assert rig.time_s - t == pytest.approx(0.02, abs=1e-9)
    rig.close()
