"""The tick loop: finishes with the tree, halts a stalled rig, and records a tick that raised
(goals cancelled, the record intact); the survey tree on fakes."""

from __future__ import annotations

import json
import pathlib

import py_trees
from py_trees.common import Status

from executive.runtime.mission import run_mission
from executive.runtime.tick import DeviceClock, TickLoop
from skills import blackboard as keys
from tests.fakes import FakeWorld


class WallClock:
    def __init__(self) -> None:
        self.t = 0.0

    def __call__(self) -> float:
        return self.t

    def sleep(self, dt: float) -> None:
        self.t += max(dt, 0.5)


def test_a_stalled_mission_clock_halts_the_tree_and_cancels_its_goals():
    world = FakeWorld()
    keys.reset_mission_keys()
    world.camera.drop_next = 1  # a capture that never answers, and the device clock stands still
    from skills.sense_wire import SenseWire

    root = SenseWire(world.ctx)
    wall = WallClock()
    loop = TickLoop(root, world.clock, period_s=0.01, stall_timeout_s=5.0, wall=wall,
                    sleep=wall.sleep)
    out = loop.run()
    assert out.status == Status.FAILURE
    assert out.halted.startswith("mission clock stalled at 0.000 s for 5.")
    assert root.status == Status.INVALID and root.feedback_message == "preempted: cancelled"


def test_the_device_clock_follows_the_newest_arm_stamp_and_never_goes_back():
    world = FakeWorld()
    clock = DeviceClock(world.rig)
    world.clock.t_s = 2.5
    assert clock() == 2.5
    world.clock.t_s = 1.0
    assert clock() == 2.5


class Boom(py_trees.behaviour.Behaviour):
    def __init__(self) -> None:
        super().__init__(name="Boom")
        self.ticks = 0

    def update(self) -> Status:
        self.ticks += 1
        if self.ticks == 3:
            raise ZeroDivisionError("a bug in a skill")
        return Status.RUNNING


def test_a_tick_that_raises_ends_the_mission_with_a_record(tmp_path: pathlib.Path, monkeypatch):
    world = FakeWorld()
    from trees import registry

    monkeypatch.setattr(registry, "build", lambda name, ctx: Boom())
    result = run_mission("clear_wire", world.ctx, runs_root=tmp_path, scenario="boom",
                         before_tick=world.step, period_s=0.0, stall_timeout_s=None)
    assert not result.success
    assert result.reason == "a tick raised: ZeroDivisionError: a bug in a skill"
    saved = json.loads((result.record / "result.json").read_text())
    assert "ZeroDivisionError" in saved["error"] and saved["success"] is False
    lines = [json.loads(x) for x in (result.record / "trace.jsonl").read_text().splitlines()]
    assert lines[-1] == {"event": "end", "success": False}
    assert [x["to"] for x in lines if x.get("path") == "Boom"] == ["RUNNING", "INVALID"]


def test_survey_senses_estimates_and_plans_without_moving(tmp_path: pathlib.Path):
    world = FakeWorld()
    result = run_mission("survey", world.ctx, runs_root=tmp_path, scenario="survey",
                         before_tick=world.step, period_s=0.0, stall_timeout_s=None,
                         max_ticks=1000)
    assert result.success, result.reason
    assert all(not arm.sent for arm in world.arms.values())
    assert (result.record / "plan_000.json").is_file()


def test_a_computation_that_raises_fails_its_skill_and_the_safe_abort_runs(tmp_path: pathlib.Path):
    """A bug inside a computation on the executor (an IndexError in perception) fails that skill
    as an internal error, and the tree goes on as after any failed estimate: the re-sense looks
    again and the mission ends (raised into the tick, it ended with the wire held)."""
    import dataclasses

    world = FakeWorld()
    calls: list[int] = []
    estimate = world.ctx.services.estimate

    def crashing(frame):  # noqa: ANN001, ANN202
        calls.append(1)
        if len(calls) == 2:  # the look after the move
            raise IndexError("tuple index out of range")
        return estimate(frame)

    world.ctx.services = dataclasses.replace(world.ctx.services, estimate=crashing)
    result = run_mission("clear_wire", world.ctx, runs_root=tmp_path, scenario="crash",
                         before_tick=world.step, period_s=0.0, stall_timeout_s=None,
                         max_ticks=20000)
    lines = [json.loads(x) for x in (result.record / "trace.jsonl").read_text().splitlines()]
    failed = [x["message"] for x in lines if x.get("kind") == "Estimate" and x["to"] == "FAILURE"]
    assert failed == ["failed: estimate: internal error (IndexError: tuple index out of range)"]
    assert result.success and result.outcome == "success", result.reason
    assert len(calls) > 2  # looked again after the crash
