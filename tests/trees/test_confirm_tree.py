"""No success without the mission's own confirmation, tick by tick with fake devices: the final
look (after the park) must find the wire clear of the part's path and of both tools. Not
confirmed, the mission is aborted, not a success, and the safe abort keeps the extracted part
in its gripper."""

from __future__ import annotations

import json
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
    # arm hides a stretch). The release look confirms; both poor, the part is carried home and
    # the wire looked at again: a good look then confirms, a poor one does not, and nothing
    # seen since the release confirms anything
    cases = (([0.9, 0.9, 0.9, 0.1], True, False), ([0.9, 0.9, 0.1, 0.1, 0.9], True, True),
             ([0.9, 0.9, 0.1, 0.1, 0.1], False, True))
    for n, (confidences, ok, carried) in enumerate(cases):
        services, _ = fake_services(confidences=confidences)
        world = FakeWorld(services)
        result = run(world, tmp_path / str(n))
        assert result.success is ok, result.reason
        lines = [json.loads(x) for x in (result.record / "trace.jsonl").read_text().splitlines()]
        homes = [x["path"] for x in lines if x.get("kind") == "GoHome" and x["to"] == "SUCCESS"]
        assert any(p.endswith("Carry the part out of the view") for p in homes) is carried
        if not ok:
            assert result.reason == ("Wire seen since the release, at last?: estimate 1 is from "
                                     "frame 1, not after the extraction and release (frame 1)")
            assert result.outcome == "aborted"
        keys.reset_mission_keys()


class BlockedByThePart(FakeMotion):
    """The wire arm's way home is blocked while the other arm holds the part out beside it (any
    grasping arm away from home): its home moves and back-offs are refused until the part has
    gone home."""

    def __init__(self) -> None:
        super().__init__()
        self.part_home = False

    @property
    def wire_arm(self) -> str | None:
        held = py_trees.blackboard.Blackboard.storage.get(keys.HELD_WIRE.name)
        return None if held is None else held.side

    def joint_move(self, side, q, q_goal, scene, *, holding_wire=None,  # noqa: ANN001, ANN202
                   grasping_target=None):
        plan = super().joint_move(side, q, q_goal, scene, holding_wire=holding_wire,
                                  grasping_target=grasping_target)
        if grasping_target == side:
            self.part_home = True
            return plan
        if side == self.wire_arm and not self.part_home:
            return FakeMotion.Plan(plan.t_s, plan.q_rad, False, "RRT-Connect found no path")
        return plan

    def line(self, side, q, T_world_goal, scene, **kw):  # noqa: ANN001, ANN003, ANN202
        plan = super().line(side, q, T_world_goal, scene, **kw)
        if side == self.wire_arm and not self.part_home and kw.get("holding_wire") == side:
            return FakeMotion.Plan(plan.t_s, plan.q_rad, False, "back-off too near the part")
        return plan


def test_a_wire_arm_boxed_in_by_the_part_parks_after_the_part_is_carried_home(tmp_path):
    motion = BlockedByThePart()
    services, _ = fake_services(motion=motion)
    world = FakeWorld(services)

    result = run(world, tmp_path)
    assert result.success, result.reason
    lines = [json.loads(x) for x in (result.record / "trace.jsonl").read_text().splitlines()]
    homes = [x["path"].rsplit("/", 1)[-1] for x in lines
             if x.get("kind") == "GoHome" and x["to"] in ("SUCCESS", "FAILURE")]
    assert homes[-3:] == ["Park the wire arm", "Carry the part home",
                          "Park the wire arm after the part"]
    assert result.outcome == "success"
    assert all(np.allclose(world.arms[s].q, 0.0) for s in ("left", "right"))  # both home


def test_a_wire_slipped_from_its_hand_before_the_extraction_stops_it(tmp_path):
    """The wire slips out of the still hand while the other arm takes the part (0.5 in #29 of
    the 2ebf712 run: its pull fell from 4.6 to 0.0 N, and the extraction then dragged the loose
    wire to 89 N): the grip is checked before the part is pulled out, and the mission never
    says success."""
    world = FakeWorld()
    slipped: list[str] = []

    def step(w: FakeWorld = world) -> None:
        w.step()
        wire = py_trees.blackboard.Blackboard.storage.get(keys.HELD_WIRE.name)
        if wire is None or slipped:
            return
        other = "left" if wire.side == "right" else "right"
        if any(kind == "close" for kind, _ in w.arms[other].sent):  # closing on the part
            arm = w.arms[wire.side]
            arm.holding, arm.opening_m, arm.effort_N = False, 0.0, 0.0
            slipped.append(wire.side)

    result = run_mission("clear_wire", world.ctx, runs_root=tmp_path, scenario="fake",
                         before_tick=lambda: step(), period_s=0.0, stall_timeout_s=None,
                         max_ticks=20000)
    assert slipped and not result.success
    lines = [json.loads(x) for x in (result.record / "trace.jsonl").read_text().splitlines()]
    failed = [x["message"] for x in lines
              if x.get("kind") == "ExtractTarget" and x["to"] == "FAILURE"]
    assert failed and failed[0].startswith(
        f"failed: wire before the extraction (slipped?): {slipped[0]} fingers closed to 0.0 mm")
    assert extracted() is None


def test_a_carry_out_of_the_view_blocked_on_its_way_still_looks_again(tmp_path):
    """Both looks poor, and the part cannot be carried home (on the rig's slides the way home
    is often blocked part way): the carry is best effort, the wire is looked at again, and that
    good look confirms the job."""

    class NoCarry(FakeMotion):
        def joint_move(self, side, q, q_goal, scene, **kw):  # noqa: ANN001, ANN003, ANN202
            plan = super().joint_move(side, q, q_goal, scene, **kw)
            if kw.get("grasping_target") == side:  # the part arm, holding the part
                return FakeMotion.Plan(plan.t_s, plan.q_rad, False, "blocked on the slide")
            return plan

    services, _ = fake_services(confidences=[0.9, 0.9, 0.1, 0.1, 0.9], motion=NoCarry())
    world = FakeWorld(services)
    result = run(world, tmp_path)
    assert result.success and result.outcome == "success", result.reason
    lines = [json.loads(x) for x in (result.record / "trace.jsonl").read_text().splitlines()]
    ends = {x["path"].rsplit("/", 1)[-1]: x["to"] for x in lines
            if x.get("to") in ("SUCCESS", "FAILURE")}
    assert ends["Carry the part out of the view"] == "FAILURE"
    assert ends["Best effort: carry out of the view"] == "SUCCESS"
    assert ends["Wire seen since the release, at last?"] == "SUCCESS"
