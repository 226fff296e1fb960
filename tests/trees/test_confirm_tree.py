"""No success without the mission's own confirmation, tick by tick with fake devices: the final
look (after the park) must find the wire clear of the part's path and of both tools. Not
confirmed, the mission is aborted, not a success, and the safe abort keeps the extracted part
in its gripper."""

from __future__ import annotations

import pathlib

import numpy as np
import py_trees

from executive.runtime.mission import MissionResult, run_mission
from skills import blackboard as keys
from tests.fakes import FakeMotion, FakeWorld, fake_services, hanging_wire


def run(world: FakeWorld, tmp_path: pathlib.Path) -> MissionResult:
    return run_mission("clear_wire", world.ctx, runs_root=tmp_path, scenario="fake",
                       before_tick=world.step, period_s=0.0, stall_timeout_s=None,
                       max_ticks=20000)


def extracted() -> keys.HeldTarget | None:
    return py_trees.blackboard.Blackboard.storage.get(keys.EXTRACTED.name)


def opens_after_extraction(world: FakeWorld, side: str) -> int:
    sent = [k for k, _ in world.arms[side].sent]
    closes = [i for i, k in enumerate(sent) if k == "close"]
    return sum(1 for k in sent[closes[-1] + 1:] if k == "open") if closes else 0


def test_the_wire_back_in_the_empty_path_after_the_extraction_is_still_a_success(tmp_path):
    # blocked, moved, clear: the part comes out; the final look sees the released wire back in
    # the path it came out along, behind it: the socket is empty, nothing is judged there
    services, scripts = fake_services(clear=[False, True, False])
    world = FakeWorld(services)
    result = run(world, tmp_path)
    assert result.success and result.outcome == "success", result.reason
    assert scripts["clear"].calls == 2  # before and after the move; not on the final look


def test_a_failed_confirmation_keeps_the_extracted_part(tmp_path):
    wire = hanging_wire()
    motion = ToolAt("left", wire[10] + np.array([-0.01, 0.0, 0.0]))
    services, _ = fake_services(motion=motion)
    world = FakeWorld(services)
    result = run(world, tmp_path)
    assert not result.success and result.outcome == "aborted", result.reason
    held = extracted()
    assert held is not None and held.extracted and held.side == "left"
    assert opens_after_extraction(world, "left") == 0  # the part is kept, not dropped
    assert opens_after_extraction(world, "right") >= 1  # the wire arm let go
    # and stays out of the rack with it: not carried home (blocked in 5 of 6 such aborts)
    assert "left:home" not in motion.calls and "right:home" in motion.calls


class ToolAt(FakeMotion):
    """The fake motion with the target arm's tool where the test puts it."""

    def __init__(self, side: str, point_m: np.ndarray) -> None:
        super().__init__()
        self.side, self.point_m = side, point_m

    def tool_pose(self, side, q):  # noqa: ANN001, ANN201
        T = super().tool_pose(side, q)
        if side == self.side:
            T = T.copy()
            T[:3, 3] = self.point_m
        return T


def test_a_wire_left_on_a_tool_is_not_a_success(tmp_path):
    wire = hanging_wire()
    for offset_m, ok in ((0.02, False), (0.08, True)):
        # the left tool (the target arm here) 20 mm / 80 mm from the wire's middle node
        motion = ToolAt("left", wire[10] + np.array([-offset_m, 0.0, 0.0]))
        services, _ = fake_services(motion=motion)
        world = FakeWorld(services)
        result = run(world, tmp_path / f"{offset_m}")
        assert result.success is ok, result.reason
        if not ok:
            assert result.outcome == "aborted"
            assert result.reason.startswith("Wire off both arms?: estimate 3: the wire is "
                                            "within 36 mm of a tool (left 20 mm")
        keys.reset_mission_keys()


def test_a_poor_final_look_leaves_the_look_at_the_released_wire_to_confirm(tmp_path):
    # captures: before, after the move, after the release, the final look (poor: the target
    # arm hides a stretch). The release look confirms; both poor, nothing seen since the
    # release confirms anything
    for confidences, ok in (([0.9, 0.9, 0.9, 0.1], True), ([0.9, 0.9, 0.1, 0.1], False)):
        services, _ = fake_services(confidences=confidences)
        world = FakeWorld(services)
        result = run(world, tmp_path / str(ok))
        assert result.success is ok, result.reason
        if not ok:
            assert result.reason == ("Wire seen since the release?: estimate 1 is from frame 1, "
                                     "not after the extraction and release (frame 1)")
            assert result.outcome == "aborted"
        keys.reset_mission_keys()
