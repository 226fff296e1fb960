"""The device server over real Zenoh sessions on loopback (two sessions in this process), with the
kinematic FakeRig as backend: action semantics, the preempt policy, bad input, survival."""

from __future__ import annotations

import time
from collections.abc import Iterator
from typing import Any, cast

import msgspec
import numpy as np
import pytest

from devices.client.interfaces import GoalStatus, JointTrajectory, Side
from devices.client.zenoh_clients import ZenohArmClient, ZenohCameraClient, ZenohSimControl
from devices.protocol import messages as P
from devices.protocol.session import free_endpoint, open_connecting, open_listening
from devices.server.fake_rig import GRIPPER_CLOSED_M, FakeRig
from devices.server.process import FEEDBACK_PERIOD_S, DeviceServer
from tests.waiting import waiters

TIMEOUT_S = 5.0


wait_until, wait_done = waiters(TIMEOUT_S)


class Rig:
    def __init__(self, realtime: bool) -> None:
        self.endpoint = free_endpoint()
        self.server_session = open_listening(self.endpoint)
        self.fake = FakeRig()
        self.server = DeviceServer(self.fake, self.server_session, realtime=realtime)
        self.server.start()
        self.session = open_connecting(self.endpoint)
        self.arms = {s: ZenohArmClient(self.session, cast(Side, s)) for s in ("left", "right")}
        self.camera = ZenohCameraClient(self.session)
        for dev in (*self.arms.values(), self.camera):
            dev.connect()
        self.sim = ZenohSimControl(self.session, timeout_s=TIMEOUT_S)
        if not wait_until(lambda: all(d.alive() for d in (*self.arms.values(), self.camera))):
            raise RuntimeError("devices not alive")
        if not wait_until(lambda: all(a.read_state() is not None for a in self.arms.values())):
            raise RuntimeError("no arm state published")

    def raw(self, key: str, payload: bytes | None) -> list[tuple[str, bytes]]:
        """('ok'|'err', payload) for each reply to a get carrying raw bytes."""
        out = []
        for reply in self.session.get(key, payload=payload, timeout=TIMEOUT_S):
            if reply.ok is not None:
                out.append(("ok", reply.ok.payload.to_bytes()))
            else:
                out.append(("err", reply.err.payload.to_bytes()))
        return out

    def close(self) -> None:
        try:
            for dev in (*self.arms.values(), self.camera):
                dev.disconnect()
        finally:
            self.session.close()
            self.server.stop()
            self.server_session.close()


@pytest.fixture
def rig() -> Iterator[Rig]:
    r = Rig(realtime=False)
    yield r
    r.close()


@pytest.fixture
def rt_rig() -> Iterator[Rig]:
    r = Rig(realtime=True)
    yield r
    r.close()


def ramp(q_end: float, duration_s: float, n: int = 10, q_start: float = 0.0) -> JointTrajectory:
    t = np.linspace(duration_s / n, duration_s, n)
    q = q_start + np.outer(np.linspace(1.0 / n, 1.0, n), np.full(6, q_end - q_start))
    return JointTrajectory(t, q)


def test_trajectory_succeeds_with_feedback_and_final_state(rig: Rig) -> None:
    feedback: list[Any] = []
    sub = rig.session.declare_subscriber(
        "wireclear/sim/arm/left/feedback",
        lambda s: feedback.append(P.decode(s.payload.to_bytes(), P.GoalFeedback)))
    handle = rig.arms["left"].send_trajectory(ramp(0.3, 1.0))
    assert wait_done(handle) is GoalStatus.SUCCEEDED
    snap = handle.snapshot()
    np.testing.assert_allclose(snap.result["q_rad"], [0.3] * 6, atol=1e-12)
    assert snap.progress == 1.0
    assert wait_until(lambda: np.allclose(rig.arms["left"].read_state().q_rad, 0.3))
    np.testing.assert_allclose(rig.arms["right"].read_state().q_rad, 0.0)  # the other arm
    mine = [f for f in feedback if f.goal_id == handle.goal_id]
    expected = 1.0 / FEEDBACK_PERIOD_S  # one per feedback period of sim time
    assert expected - 2 <= len(mine) <= expected + 1
    progress = [f.progress for f in mine]
    assert progress == sorted(progress) and 0.0 <= progress[0] < progress[-1] <= 1.0
    sub.undeclare()


def test_gripper_close_reports_the_opening(rig: Rig) -> None:
    handle = rig.arms["right"].send_gripper("close", 5.0)
    assert wait_done(handle) is GoalStatus.SUCCEEDED
    assert handle.snapshot().result["gripper_opening_m"] == pytest.approx(GRIPPER_CLOSED_M)


def test_capture_returns_shapes_intrinsics_and_extrinsics(rig: Rig) -> None:
    handle = rig.camera.request_capture()
    assert wait_done(handle) is GoalStatus.SUCCEEDED
    frame = rig.camera.take_frame(handle)
    assert frame is not None and rig.camera.take_frame(handle) is None  # taken once
    truth = rig.fake.capture()
    assert frame.rgb.shape == (1080, 1920, 3) and frame.depth_mm.shape == (720, 1280)
    assert frame.K_rgb == truth.K_rgb and frame.K_depth == truth.K_depth
    np.testing.assert_array_equal(frame.T_rgb_depth, truth.T_rgb_depth)
    np.testing.assert_array_equal(frame.T_world_rgb, truth.T_world_rgb)
    np.testing.assert_array_equal(frame.rgb, truth.rgb)
    assert frame.stamp_s > 0.0


def test_preempt_policy_new_goal_replaces_the_running_one(rt_rig: Rig) -> None:
    arm = rt_rig.arms["left"]
    first = arm.send_trajectory(ramp(0.5, 5.0, n=50))
    assert wait_until(lambda: first.snapshot().status is GoalStatus.ACTIVE)
    assert wait_until(lambda: arm.read_state().q_rad[0] > 0.01)
    q_now = float(arm.read_state().q_rad[0])
    second = arm.send_trajectory(ramp(0.0, 0.3, n=3, q_start=q_now))
    assert wait_done(first) is GoalStatus.CANCELED, (first.snapshot(), second.snapshot())
    assert first.snapshot().message == f"preempted by {second.goal_id}"
    assert wait_done(second) is GoalStatus.SUCCEEDED, second.snapshot()
    np.testing.assert_allclose(second.snapshot().result["q_rad"], 0.0, atol=1e-9)


def test_invalid_goal_does_not_preempt(rt_rig: Rig) -> None:
    arm = rt_rig.arms["left"]
    running = arm.send_trajectory(ramp(0.5, 3.0, n=30))
    assert wait_until(lambda: running.snapshot().status is GoalStatus.ACTIVE)
    bad = arm.send_trajectory(JointTrajectory(np.array([1.0]), np.array([[9.0] * 6])))
    assert wait_done(bad) is GoalStatus.REJECTED
    assert "outside the joint limits" in bad.snapshot().message
    assert running.snapshot().status is GoalStatus.ACTIVE
    arm.cancel(running)
    assert wait_done(running) is GoalStatus.CANCELED


def test_goal_to_an_unknown_side_is_rejected_by_name(rig: Rig) -> None:
    stray = ZenohArmClient(rig.session, cast(Side, "middle"))
    handle = stray.send_trajectory(ramp(0.1, 1.0))
    assert wait_done(handle) is GoalStatus.REJECTED
    assert handle.snapshot().message == "unknown_device: arm side 'middle'; accepted: left, right"
    replies = rig.raw("wireclear/sim/arm/left/goal/dance", P.encode(P.CancelGoal()))
    assert [kind for kind, _ in replies] == ["err"]
    err = P.decode_error(replies[0][1])
    assert err.code == "unknown_device" and "'goal/dance'" in err.detail
    lidar = rig.raw("wireclear/sim/lidar/capture", P.encode(P.CaptureRequest()))
    assert [kind for kind, _ in lidar] == ["err"]
    err = P.decode_error(lidar[0][1])
    assert err.code == "unknown_device"
    assert err.detail.startswith("key 'wireclear/sim/lidar/capture'; accepted: ")
    assert "wireclear/sim/camera/capture" in err.detail


QUERY_KEYS = ["arm/left/goal/trajectory", "arm/right/goal/gripper", "arm/left/cancel",
              "arm/left/status", "camera/capture", "world", "diagnostics", "sim/reset",
              "sim/ground_truth", "sim/fault", "sim/estop"]


def test_malformed_messages_get_named_error_replies_and_the_server_survives(rig: Rig) -> None:
    good = P.encode(P.TrajectoryGoal(goal_id="g", t_s=[1.0], q_rad=[[0.1] * 6]))
    cases = {
        "malformed": [b"\xc1\xc1", good[:7], msgspec.msgpack.encode([1, 2, 3])],
        "version": [msgspec.msgpack.encode({"type": "trajectory_goal", "version": 99})],
        "unknown_type": [msgspec.msgpack.encode({"type": "nope", "version": 1})],
    }
    sent = 0
    for key in QUERY_KEYS:
        for code, payloads in cases.items():
            for payload in payloads:
                replies = rig.raw(f"wireclear/sim/{key}", payload)
                assert len(replies) == 1 and replies[0][0] == "err", key
                err = P.decode_error(replies[0][1])
                assert err.code == code, (key, payload, err)
                sent += 1
    # right message type on the wrong key
    replies = rig.raw("wireclear/sim/camera/capture", good)
    assert P.decode_error(replies[0][1]).code == "unknown_type"
    # the server still serves, and it counted every error
    handle = rig.arms["left"].send_trajectory(ramp(0.2, 0.5))
    assert wait_done(handle) is GoalStatus.SUCCEEDED
    diag = rig.sim.diagnostics()
    assert sum(diag.errors.values()) == sent + 1
    assert diag.errors["version"] == len(QUERY_KEYS)


def test_bad_puts_are_counted_not_fatal(rig: Rig) -> None:
    rig.session.put("wireclear/sim/arm/left/cancel", b"\x00garbage")
    rig.session.put("wireclear/sim/arm/left/goal/trajectory", b"goals are queries")
    rig.session.put("wireclear/sim/arm/up/cancel", P.encode(P.CancelGoal()))
    rig.session.put("wireclear/sim/camera/capture", P.encode(P.CaptureRequest()))
    assert wait_until(lambda: sum(rig.sim.diagnostics().errors.values()) == 4)
    errors = rig.sim.diagnostics().errors
    assert errors == {"malformed": 1, "unknown_device": 3}


def test_nan_and_out_of_limit_goals_via_the_client(rig: Rig) -> None:
    arm = rig.arms["left"]
    nan = arm.send_trajectory(JointTrajectory(np.array([1.0]), np.array([[np.nan] * 6])))
    wide = arm.send_gripper("close", 500.0)
    far = arm.send_trajectory(JointTrajectory(np.array([0.0]), np.array([[1.0] * 6])))
    fast = arm.send_trajectory(JointTrajectory(np.array([0.1]), np.array([[1.0] * 6])))
    assert all(wait_done(h) is GoalStatus.REJECTED for h in (nan, wide, far, fast))
    assert "q_rad[0]: contains NaN" in nan.snapshot().message
    assert "max_force_N 500.0" in wide.snapshot().message
    assert "from the current position at t_s[0] = 0" in far.snapshot().message
    assert "needs 10.000 rad/s" in fast.snapshot().message


def test_handler_failure_is_an_internal_error_and_serving_continues(rig: Rig) -> None:
    with pytest.raises(P.ProtocolError, match="internal: RuntimeError: injected") as info:
        rig.sim.inject_fault("raise", {})
    assert info.value.code == "internal"
    with pytest.raises(P.ProtocolError, match="fault.name: got 'melt'"):
        rig.sim.inject_fault("melt", {})
    assert rig.sim.inject_fault("freeze", {"on": False}) == {"name": "freeze", "on": False}
    assert rig.sim.world_model()["target"]["grasp_axis"] == [1.0, 0.0, 0.0]


def test_estop_aborts_running_goals_and_rejects_new_ones(rt_rig: Rig) -> None:
    arm = rt_rig.arms["right"]
    running = arm.send_trajectory(ramp(0.5, 3.0))
    assert wait_until(lambda: running.snapshot().status is GoalStatus.ACTIVE)
    assert rt_rig.sim.estop(True) == {"estop": True}
    assert wait_done(running) is GoalStatus.ABORTED
    assert running.snapshot().message == "e-stop"
    refused = arm.send_gripper("open", 5.0)
    assert wait_done(refused) is GoalStatus.REJECTED
    assert refused.snapshot().message == "rejected: e-stop is engaged"
    assert wait_until(lambda: arm.read_state().estop)


def test_reset_and_ground_truth(rig: Rig) -> None:
    handle = rig.arms["left"].send_trajectory(ramp(0.2, 0.3))
    assert wait_done(handle) is GoalStatus.SUCCEEDED
    out = rig.sim.reset("seed=3")
    assert out["scenario"] == "seed=3" and "wire" not in out["world"]
    assert out["time_s"] == 0.0
    truth = rig.sim.ground_truth()
    assert np.asarray(truth["rod_points_m"]).shape == (20, 3)
    assert wait_until(lambda: abs(float(rig.arms["left"].read_state().q_rad[0])) < 1e-12)


def test_duplicate_goal_id_and_status_query(rig: Rig) -> None:
    goal = P.TrajectoryGoal(goal_id="same", t_s=[0.2], q_rad=[[0.1] * 6])
    ok = rig.raw("wireclear/sim/arm/left/goal/trajectory", P.encode(goal))
    assert ok[0][0] == "ok" and P.decode(ok[0][1], P.GoalAccepted).goal_id == "same"
    again = rig.raw("wireclear/sim/arm/left/goal/trajectory", P.encode(goal))
    assert "already used" in P.decode_error(again[0][1]).detail

    def status() -> Any:
        reply = rig.raw("wireclear/sim/arm/left/status", P.encode(P.StatusRequest(goal_id="same")))
        return P.decode(reply[0][1])

    assert wait_until(lambda: isinstance(status(), P.GoalResult))
    assert status().status == "succeeded"


def test_client_without_a_server_reports_lost_not_rejected() -> None:
    session = open_connecting(free_endpoint())
    try:
        arm = ZenohArmClient(session, "left", goal_timeout_s=0.5)
        arm.connect()
        handle = arm.send_gripper("open", 5.0)
        assert wait_done(handle) is GoalStatus.LOST
        assert "nobody serves left" in handle.snapshot().message
        assert not arm.alive()
        arm.disconnect()
    finally:
        session.close()


def test_server_stop_drops_liveliness_and_loses_open_goals(rt_rig: Rig) -> None:
    arm = rt_rig.arms["left"]
    running = arm.send_trajectory(ramp(0.5, 5.0))
    assert wait_until(lambda: running.snapshot().status is GoalStatus.ACTIVE)
    rt_rig.server._set_alive(False)
    assert wait_until(lambda: not arm.alive() and not rt_rig.camera.alive())
    assert wait_done(running) is GoalStatus.LOST
    assert running.snapshot().message == "device left vanished (liveliness lost)"


def test_a_stalled_sim_loop_withdraws_the_devices_until_it_recovers(rig: Rig) -> None:
    rig.server.watchdog_s = 0.3
    arm = rig.arms["left"]
    assert rig.sim.inject_fault("stall", {"seconds": 1.5}) == {"name": "stall", "seconds": 1.5}
    assert wait_until(lambda: not arm.alive() and not rig.camera.alive(), 3.0)
    assert wait_until(lambda: arm.alive() and rig.camera.alive(), 5.0)
    handle = arm.send_gripper("close", 5.0)  # serving again
    assert wait_done(handle) is GoalStatus.SUCCEEDED


def test_fuzzed_messages_never_stop_the_server(rig: Rig) -> None:
    rng = np.random.default_rng(1234)
    valid = [P.encode(P.TrajectoryGoal(goal_id="f", t_s=[0.5, 1.0], q_rad=[[0.1] * 6] * 2)),
             P.encode(P.GripperGoal(goal_id="f", command="close", max_force_N=5.0)),
             P.encode(P.ResetRequest(scenario="seed=1")), P.encode(P.CaptureRequest())]
    for i in range(150):
        base = bytearray(valid[i % len(valid)])
        kind = i % 3
        if kind == 0:  # random bytes
            payload = bytes(rng.integers(0, 256, int(rng.integers(1, 80)), dtype=np.uint8))
        elif kind == 1:  # a few flipped bytes in a valid message
            for j in rng.integers(0, len(base), 3):
                base[j] = int(rng.integers(0, 256))
            payload = bytes(base)
        else:  # truncated
            payload = bytes(base[: int(rng.integers(1, len(base)))])
        key = f"wireclear/sim/{QUERY_KEYS[int(rng.integers(0, len(QUERY_KEYS)))]}"
        replies = rig.raw(key, payload)
        assert len(replies) == 1, (key, payload)
        if replies[0][0] == "err":
            assert P.decode_error(replies[0][1]).code in P.ERROR_CODES
    rig.sim.estop(False)
    assert rig.fake.estopped is False
    state = rig.arms["right"].read_state()
    assert state is not None
    handle = rig.arms["right"].send_gripper("open", 5.0)
    assert wait_done(handle) is GoalStatus.SUCCEEDED


def test_command_log_replays_the_session_exactly(rig: Rig) -> None:
    from devices.server.replay import replay

    arm = rig.arms["left"]
    first = arm.send_trajectory(ramp(0.4, 0.6))
    grip = rig.arms["right"].send_gripper("close", 5.0)
    assert wait_done(first) is GoalStatus.SUCCEEDED and wait_done(grip) is GoalStatus.SUCCEEDED
    second = arm.send_trajectory(ramp(-0.2, 0.5, q_start=0.4))
    assert wait_done(second) is GoalStatus.SUCCEEDED
    log = rig.sim.command_log()
    assert [e["op"] for e in log["entries"]] == ["start_trajectory", "start_gripper",
                                                 "start_trajectory"]
    steps = [e["step"] for e in log["entries"]]
    assert steps == sorted(steps) and log["dt_s"] == 0.005
    again = replay(log, make_rig=FakeRig, until_step=log["steps"])
    live = rig.sim.command_log()["steps"]  # the live rig kept stepping; compare at log["steps"]
    assert live >= log["steps"]
    assert again.time_s == pytest.approx(log["steps"] * 0.005, abs=1e-9)
    np.testing.assert_allclose(again.arm_state("left").q_rad, -0.2, atol=1e-12)
    assert again.arm_state("right").gripper_opening_m == pytest.approx(GRIPPER_CLOSED_M)
    rig.sim.reset("seed=5")
    assert rig.sim.command_log()["entries"] == [] and \
        rig.sim.command_log()["scenario"] == "seed=5"


def test_connect_to_nothing_fails_with_a_named_launch_error() -> None:
    from executive.runtime.launch import LaunchError, connect

    endpoint = free_endpoint()
    with pytest.raises(LaunchError, match=f"world model from {endpoint}: no_reply"):
        connect(endpoint, timeout_s=1.0)


def test_refresh_recovers_a_missed_result(rig: Rig) -> None:
    arm = rig.arms["left"]
    arm._subs.pop(2).undeclare()  # stop listening to results: the publication will be missed
    handle = arm.send_trajectory(ramp(0.1, 0.2))
    assert wait_until(lambda: handle.snapshot().status is GoalStatus.ACTIVE)
    time.sleep(0.3)  # the goal ends on the device meanwhile (0.2 s of sim time)
    assert handle.snapshot().status is GoalStatus.ACTIVE  # nobody told us
    arm.refresh(handle)
    assert wait_done(handle) is GoalStatus.SUCCEEDED
    np.testing.assert_allclose(handle.snapshot().result["q_rad"], 0.1, atol=1e-12)


def test_a_program_that_forgets_to_close_its_sessions_still_exits() -> None:
    import subprocess
    import sys

    code = ("from devices.protocol.session import free_endpoint, open_connecting, open_listening\n"
            "ep = free_endpoint(); s = open_listening(ep); c = open_connecting(ep)\n"
            "sub = c.declare_subscriber('x/**', lambda sample: None)\n")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=30)
    assert run.returncode == 0, run.stderr
