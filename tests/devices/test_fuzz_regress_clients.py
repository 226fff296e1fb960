"""Regression for fuzzing finding 3 (docs/fuzzing.md): a goal_result publication with a
non-terminal status made the client forget a goal that was still running."""

from __future__ import annotations

import pytest

from devices.client.interfaces import GoalStatus
from devices.protocol import messages as P
from tests.devices.test_fuzz_client_replies import FakeReply, FakeSample, FakeSession, answer


@pytest.mark.parametrize("status", ["active", "pending"])
def test_non_terminal_result_keeps_the_goal_tracked(status: str) -> None:  # finding 3
    from devices.client.zenoh_clients import ZenohArmClient

    session = FakeSession()
    arm = ZenohArmClient(session, "left")  # type: ignore[arg-type]
    handle = arm.send_gripper("open", 10.0)
    answer(session, FakeReply(ok=P.encode(P.GoalAccepted(goal_id=handle.goal_id, stamp_s=0.0))))
    bad = P.GoalResult(goal_id=handle.goal_id, kind="gripper", status=status, stamp_s=1.0)
    arm._on_result(FakeSample(P.encode(bad)))
    assert arm.bad_messages == 1 and arm._find(handle.goal_id) is handle
    good = P.GoalResult(goal_id=handle.goal_id, kind="gripper", status="succeeded", stamp_s=2.0)
    arm._on_result(FakeSample(P.encode(good)))
    assert handle.snapshot().status is GoalStatus.SUCCEEDED
