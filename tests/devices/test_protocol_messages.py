"""devices.protocol.messages: schemas, encode/decode validation, command checks, frame
conversion."""

from __future__ import annotations

import math

import msgspec
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from devices.client.interfaces import ArmState
from devices.protocol import messages as P
from devices.server.fake_rig import FakeRig


def _goal(t: list[float], q: list[list[float]], goal_id: str = "g1") -> P.TrajectoryGoal:
    return P.TrajectoryGoal(goal_id=goal_id, t_s=t, q_rad=q)


def _code(data: bytes, expect: type | None = None) -> str:
    with pytest.raises(P.ProtocolError) as info:
        P.decode(data, expect)
    return info.value.code


def test_round_trip_keeps_every_field() -> None:
    goal = _goal([0.0, 0.5], [[0.0] * 6, [0.1, -0.2, 0.3, -0.4, 0.5, -0.6]])
    back = P.decode(P.encode(goal), P.TrajectoryGoal)
    assert back == goal
    assert back.version == P.PROTOCOL_VERSION
    raw = msgspec.msgpack.decode(P.encode(goal))
    assert raw["type"] == "trajectory_goal" and raw["version"] == 1


def test_malformed_bytes_and_truncation_are_named() -> None:
    data = P.encode(_goal([0.0, 1.0], [[0.0] * 6, [0.2] * 6]))
    assert _code(b"") == "malformed"
    assert _code(b"\xc1") == "malformed"  # 0xc1 is never valid msgpack
    assert _code(b"\x05") == "malformed"  # an int, not a map
    for cut in range(1, len(data)):
        assert _code(data[:cut], P.TrajectoryGoal) == "malformed"


def test_version_unknown_type_and_wrong_type_for_key() -> None:
    bad_version = msgspec.msgpack.encode({"type": "trajectory_goal", "version": 2})
    with pytest.raises(P.ProtocolError, match="version 2; accepted: 1") as info:
        P.decode(bad_version)
    assert info.value.code == "version"
    assert _code(msgspec.msgpack.encode({"type": "launch_missiles", "version": 1})) \
        == "unknown_type"
    cancel = P.encode(P.CancelGoal(goal_id="x"))
    with pytest.raises(P.ProtocolError, match="cancel_goal.*accepted: trajectory_goal"):
        P.decode(cancel, P.TrajectoryGoal)
    wrong_field = msgspec.msgpack.encode({"type": "gripper_goal", "version": 1, "goal_id": "a",
                                          "command": "close", "max_force_N": "hard"})
    with pytest.raises(P.ProtocolError, match=r"max_force_N") as info:
        P.decode(wrong_field, P.GripperGoal)
    assert info.value.code == "malformed"


@settings(max_examples=200, deadline=None)
@given(st.binary(max_size=64))
def test_random_bytes_never_raise_anything_but_protocol_error(data: bytes) -> None:
    try:
        P.decode(data)
    except P.ProtocolError as exc:
        assert exc.code in P.ERROR_CODES


joint = st.floats(-1.2, 1.2, allow_nan=False)


@settings(max_examples=50, deadline=None)
@given(st.lists(st.lists(joint, min_size=6, max_size=6), min_size=1, max_size=20))
def test_valid_trajectories_pass_and_round_trip(rows: list[list[float]]) -> None:
    # 1 s per waypoint: every step is at most 2.4 rad/s, under the pi rad/s limit
    t = [1.0 + i for i in range(len(rows))]
    goal = P.decode(P.encode(_goal(t, rows)), P.TrajectoryGoal)
    t_arr, q_arr = P.trajectory_arrays(goal)
    np.testing.assert_array_equal(q_arr, np.array(rows))
    np.testing.assert_array_equal(t_arr, np.array(t))


@pytest.mark.parametrize(("t", "q", "pattern"), [
    ([0.0, 1.0], [[0.0] * 6, [0.0, 0.0, math.nan, 0.0, 0.0, 0.0]], r"q_rad\[1\].*NaN"),
    ([0.0, math.inf], [[0.0] * 6, [0.1] * 6], r"t_s.*NaN or inf"),
    ([0.0, 1.0], [[0.0] * 6, [0.0, 1.5, 0.0, 0.0, 0.0, 0.0]],
     r"q_rad\[1\]\[1\] = 1.5000 rad is outside the joint limits \[-1.8500, 1.2566\]"),
    ([0.0, 0.1], [[0.0] * 6, [1.0, 0.0, 0.0, 0.0, 0.0, 0.0]], r"10.000 rad/s exceeds"),
    ([0.0, 0.0], [[0.0] * 6, [0.0] * 6], r"strictly increasing"),
    ([1.0, 0.5], [[0.0] * 6, [0.0] * 6], r"strictly increasing"),
    ([-0.1], [[0.0] * 6], r"t_s\[0\] >= 0"),
    ([0.0, 1.0], [[0.0] * 6], r"2 rows of 6"),
    ([0.0], [[0.0] * 5], r"1 rows of 6"),
    ([], [], r"0 points"),
])
def test_bad_trajectories_are_rejected_with_the_field(t: list[float], q: list[list[float]],
                                                      pattern: str) -> None:
    with pytest.raises(P.ProtocolError, match=pattern) as info:
        P.trajectory_arrays(_goal(t, q))
    assert info.value.code == "invalid"


def test_velocity_limit_boundary() -> None:
    dq = P.JOINT_VELOCITY_LIMIT_RAD_S * 1.0  # exactly the limit over 1 s: accepted
    P.trajectory_arrays(_goal([0.0, 1.0], [[0.0] * 6, [dq / 2, 0, 0, 0, 0, 0]]))
    P.trajectory_arrays(_goal([1.0, 2.0], [[-dq / 2] + [0] * 5, [dq / 2] + [0] * 5]))
    too_fast = P.JOINT_VELOCITY_LIMIT_RAD_S * P.VELOCITY_TOLERANCE * 1.01
    with pytest.raises(P.ProtocolError, match="velocity limit"):
        P.trajectory_arrays(_goal([1.0, 2.0], [[-too_fast / 2] + [0] * 5,
                                               [too_fast / 2] + [0] * 5]))


@pytest.mark.parametrize(("command", "force", "pattern"), [
    ("squeeze", 5.0, r"gripper.command 'squeeze'; accepted: open, close"),
    ("close", math.nan, r"max_force_N nan"),
    ("close", 0.0, r"max_force_N 0.0"),
    ("close", 51.0, r"<= 50 N"),
])
def test_bad_gripper_goals(command: str, force: float, pattern: str) -> None:
    with pytest.raises(P.ProtocolError, match=pattern):
        P.check_gripper(P.GripperGoal(goal_id="g", command=command, max_force_N=force))
    P.check_gripper(P.GripperGoal(goal_id="g", command="close", max_force_N=5.0))


def test_keys_and_sides() -> None:
    k = P.Keys("rig7")
    assert k.arm("left", "goal/trajectory") == "wireclear/rig7/arm/left/goal/trajectory"
    assert k.split_arm_key("wireclear/rig7/arm/right/cancel") == ("right", "cancel")
    assert k.alive("camera") == "wireclear/rig7/alive/camera"
    assert k.sim("ground_truth") == "wireclear/rig7/sim/ground_truth"
    with pytest.raises(P.ProtocolError, match="arm side 'middle'; accepted: left, right"):
        P.check_side("middle")
    with pytest.raises(P.ProtocolError, match="not an arm key"):
        k.split_arm_key("wireclear/other/arm/left/cancel")
    with pytest.raises(P.ProtocolError, match="rig_id"):
        P.Keys("bad/id")


def test_capture_round_trip_is_exact_and_writable() -> None:
    frame = FakeRig().capture()
    rng = np.random.default_rng(3)
    rgb = rng.integers(0, 256, frame.rgb.shape, dtype=np.uint8)
    depth = rng.integers(0, 65536, frame.depth_mm.shape, dtype=np.uint16)
    frame = type(frame)(rgb, depth, frame.K_rgb, frame.K_depth, frame.T_rgb_depth,
                        frame.T_world_rgb, 12.5)
    back = P.frame_from_capture(P.decode(P.encode(P.capture_reply(frame, "r1")),
                                         P.CaptureReply))
    np.testing.assert_array_equal(back.rgb, rgb)
    np.testing.assert_array_equal(back.depth_mm, depth)
    assert back.depth_mm.dtype == np.uint16 and back.rgb.flags.writeable
    assert back.K_rgb == frame.K_rgb and back.K_depth == frame.K_depth
    np.testing.assert_array_equal(back.T_rgb_depth, frame.T_rgb_depth)
    np.testing.assert_array_equal(back.T_world_rgb, frame.T_world_rgb)
    assert back.stamp_s == 12.5


def test_capture_with_inconsistent_sizes_is_invalid() -> None:
    msg = P.capture_reply(FakeRig().capture(), "r1")
    short = msgspec.structs.replace(msg, rgb=memoryview(bytes(10)))
    with pytest.raises(P.ProtocolError, match="rgb 10 bytes") as info:
        P.frame_from_capture(P.decode(P.encode(short), P.CaptureReply))
    assert info.value.code == "invalid"


def test_arm_state_round_trip_and_shape_check() -> None:
    state = ArmState(1.25, np.arange(6.0), np.ones(6), -np.ones(6), 0.05, 3.0, True)
    back = P.arm_state_from_msg(P.decode(P.encode(P.arm_state_msg("left", state)),
                                         P.ArmStateMsg))
    np.testing.assert_array_equal(back.q_rad, state.q_rad)
    assert (back.stamp_s, back.gripper_opening_m, back.gripper_effort_N, back.estop) == \
        (1.25, 0.05, 3.0, True)
    bad = msgspec.structs.replace(P.arm_state_msg("left", state), q_rad=[0.0] * 5)
    with pytest.raises(P.ProtocolError, match="6 values"):
        P.arm_state_from_msg(bad)


def test_numpy_values_in_dicts_are_encoded_as_lists() -> None:
    reply = P.SimReply(data={"rod_points_m": np.zeros((2, 3)), "max_strain": np.float64(0.5)})
    back = P.decode(P.encode(reply), P.SimReply)
    assert back.data == {"rod_points_m": [[0.0] * 3] * 2, "max_strain": 0.5}


def test_error_reply_round_trip() -> None:
    err = P.decode_error(P.error_bytes(P.ProtocolError("invalid", "x is bad"), "g9"))
    assert (err.code, err.detail) == ("invalid", "x is bad")
    assert P.decode_error(b"garbage").code == "malformed"
