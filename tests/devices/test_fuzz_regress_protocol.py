"""Regressions for fuzzing findings 1 and 2 (docs/fuzzing.md): deep nesting and a ragged
capture matrix raised RecursionError / ValueError out of devices/protocol/messages.py."""

from __future__ import annotations

import msgspec
import pytest

from devices.client.interfaces import GoalStatus
from devices.fuzz import cases as F
from devices.protocol import messages as P
from tests.devices.test_fuzz_client_replies import FakeReply, FakeSample, FakeSession, answer


def nested(tag: str, depth: int) -> bytes:
    return (b"\x83" + msgspec.msgpack.encode("type") + msgspec.msgpack.encode(tag)
            + msgspec.msgpack.encode("version") + b"\x01" + msgspec.msgpack.encode("extra")
            + b"\x91" * depth + b"\xc0")


@pytest.mark.parametrize("depth", [2_000, 200_000])
def test_deep_nesting_is_malformed(depth: int) -> None:  # finding 1
    with pytest.raises(P.ProtocolError) as info:
        P.decode(nested("world_request", depth), P.WorldRequest)
    assert info.value.code == "malformed" and "nested too deeply" in info.value.detail


def test_deeply_nested_goal_reply_ends_the_handle() -> None:  # finding 1, client side
    from devices.client.zenoh_clients import ZenohArmClient

    session = FakeSession()
    arm = ZenohArmClient(session, "left")  # type: ignore[arg-type]
    handle = arm.send_gripper("open", 10.0)
    answer(session, FakeReply(ok=nested("goal_accepted", 5_000)))
    snap = handle.snapshot()
    assert snap.status is GoalStatus.ABORTED and "nested too deeply" in snap.message
    arm._on_state(FakeSample(nested("arm_state", 5_000)))  # must not raise
    assert arm.bad_messages == 1


def test_ragged_capture_matrix_aborts_the_capture() -> None:  # finding 2
    from devices.client.zenoh_clients import ZenohCameraClient

    session = FakeSession()
    camera = ZenohCameraClient(session)  # type: ignore[arg-type]
    handle = camera.request_capture()
    d = msgspec.to_builtins(F.reply_messages(handle.goal_id)["capture_reply"][0])
    d["type"], d["rgb"], d["depth_mm"] = "capture_reply", bytes(8 * 6 * 3), bytes(8 * 6 * 2)
    d["T_rgb_depth"][3] = [1.0]
    answer(session, FakeReply(ok=msgspec.msgpack.encode(d)))
    snap = handle.snapshot()
    assert snap.status is GoalStatus.ABORTED and "T_rgb_depth" in snap.message
