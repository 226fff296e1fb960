"""Unit tests of the skill machinery: the typed blackboard, the step engine (goal in
initialise, poll in update, cancel on preemption, recovery after a failure), the clock timeout,
and single skills against the fake devices."""

from __future__ import annotations

import py_trees
import pytest
from py_trees.common import Status

from devices.client.interfaces import GoalHandle, GoalStatus
from skills import blackboard as keys
from skills.base import Skill, StepFailed
from skills.estimate import judge
from skills.ops import DoneOp, GoalOp
from skills.sense_wire import SenseWire
from skills.timeout import ClockTimeout
from tests.fakes import FakeConfidence, FakeWorld


def tick(node: py_trees.behaviour.Behaviour, world: FakeWorld, n: int = 1) -> Status:
    for _ in range(n):
        world.step()
        node.tick_once()
    return node.status


def test_blackboard_rejects_a_second_writer_and_a_wrong_type():
    world = FakeWorld()
    sense = SenseWire(world.ctx)
    with pytest.raises(TypeError, match="written by SenseWire"):
        keys.BB(py_trees.behaviours.Success(name="intruder"), writes=(keys.FRAME,))
    with pytest.raises(TypeError, match="holds CapturedFrame"):
        sense.bb.set(keys.FRAME, "not a frame")  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="did not register"):
        sense.bb.set(keys.ESTIMATE, None)  # type: ignore[arg-type]


def test_every_key_is_namespaced_and_has_one_writer():
    names = [k.name for k in keys.ALL_KEYS]
    assert len(set(names)) == len(names)
    assert all(n.startswith("/") and n.count("/") >= 1 for n in names)
    assert {k.name.split("/")[1] for k in keys.ALL_KEYS} == {"wire", "plan", "allocation",
                                                            "grasp", "maintenance"}


def test_sense_wire_requests_in_initialise_and_polls_in_update():
    world = FakeWorld()
    sense = SenseWire(world.ctx)
    sense.tick_once()  # first tick: initialise sends the request, update sees it pending
    assert world.camera.requests == 1 and sense.status == Status.RUNNING
    assert tick(sense, world, 1) == Status.RUNNING  # capture takes 0.2 s, ticks are 0.1 s
    assert tick(sense, world, 1) == Status.SUCCESS
    assert world.camera.requests == 1
    frame = sense.bb.get(keys.FRAME)
    assert frame is not None and frame.index == 0
    sense.tick_once()  # a second run captures again and counts on
    tick(sense, world, 2)
    assert sense.bb.get(keys.FRAME).index == 1


class _TwoMoves(Skill):
    """Two trajectories on the left arm; recovery opens the gripper."""

    def steps(self):
        return [("a", lambda: self._move()), ("b", lambda: self._move())]

    def _move(self) -> GoalOp:
        import numpy as np

        from devices.client.interfaces import JointTrajectory

        arm = self.ctx.rig.arm("left")
        traj = JointTrajectory(np.array([0.0, 1.0]), np.zeros((2, 6)))
        return GoalOp("left move", arm.send_trajectory(traj), arm.cancel)

    def recovery(self):
        arm = self.ctx.rig.arm("left")
        return [("open", lambda: GoalOp("open", arm.send_gripper("open", 1.0), arm.cancel))]


def test_step_engine_runs_steps_in_order_without_blocking():
    world = FakeWorld()
    skill = _TwoMoves("two", world.ctx)
    skill.tick_once()
    assert len(world.arms["left"].sent) == 1  # the first goal went out in initialise
    ticks = 0
    while skill.status == Status.RUNNING and ticks < 50:
        tick(skill, world)
        ticks += 1
        if ticks == 15:  # mid-way: the first trajectory is done, the second is out
            assert len(world.arms["left"].sent) == 2
    assert skill.status == Status.SUCCESS
    assert 20 <= ticks <= 22  # two 1 s trajectories at 0.1 s per tick
    assert [k for k, _ in world.arms["left"].sent] == ["trajectory", "trajectory"]


def test_preemption_cancels_the_running_goal():
    world = FakeWorld()
    skill = _TwoMoves("two", world.ctx)
    skill.tick_once()
    tick(skill, world, 3)
    skill.stop(Status.INVALID)
    arm = world.arms["left"]
    assert len(arm.cancelled) == 1 and skill.feedback_message == "preempted: cancelled"
    assert arm.goals == []


def test_a_failed_step_runs_recovery_then_fails_with_the_first_message():
    world = FakeWorld()
    world.arms["left"].trajectory_script.append(GoalStatus.ABORTED)
    skill = _TwoMoves("two", world.ctx)
    skill.tick_once()
    status = Status.RUNNING
    for _ in range(30):
        status = tick(skill, world)
        if status != Status.RUNNING:
            break
    assert status == Status.FAILURE
    assert skill.failure == "left move aborted: scripted aborted"
    assert [k for k, _ in world.arms["left"].sent] == ["trajectory", "open"]


def test_clock_timeout_fires_on_the_mission_clock_and_cancels_the_child():
    world = FakeWorld()
    world.camera.drop_next = 1
    node = ClockTimeout("t", SenseWire(world.ctx), 1.0, world.clock)
    node.tick_once()
    assert tick(node, world, 9) == Status.RUNNING  # 0.9 s of mission time
    assert tick(node, world, 2) == Status.FAILURE
    assert node.feedback_message == "timed out after 1 s"
    assert node.decorated.status == Status.INVALID


def test_goal_op_reports_lost_goals_as_failures():
    handle = GoalHandle("g")
    op = GoalOp("left move", handle, lambda h: None)
    handle.update(GoalStatus.LOST, "no reply")
    result = op.poll()
    assert result.status.value == "failure" and result.message == "left move lost: no reply"


def test_done_op_and_step_failed():
    assert DoneOp(3).poll().value == 3
    assert DoneOp(failure="x").poll().message == "x"
    assert isinstance(StepFailed("y"), Exception)


@pytest.mark.parametrize("conf, ok, words", [
    (FakeConfidence(0.9, 0.01, 0.002), True, "depth 90%"),
    (FakeConfidence(0.4, 0.01, 0.002), False, "depth covers 40% < 60%"),
    (FakeConfidence(0.9, 0.20, 0.002), False, "gap 200 mm > 100 mm"),
    (FakeConfidence(0.9, 0.01, 0.020), False, "residual 20.0 mm > 10.0 mm"),
    (0.7, True, "confidence 0.70 >= 0.50"),
    (0.2, False, "confidence 0.20 < 0.50"),
])
def test_estimate_judgement(conf, ok, words):
    world = FakeWorld()
    good, text = judge(conf, world.ctx.params)
    assert good is ok and words in text


@pytest.mark.parametrize("conf, ok_free, ok_held", [
    (FakeConfidence(0.54, 0.102, 0.002), False, True),  # measured: 0.09-0.19 in off the rod
    (FakeConfidence(0.35, 0.05, 0.002), False, False),  # too little of the wire seen at all
    (FakeConfidence(0.8, 0.25, 0.002), False, False),  # a gap longer than a hand
    (FakeConfidence(0.9, 0.01, 0.015), False, False),  # the residual is judged alike
])
def test_a_held_wire_is_judged_with_the_held_gate(conf, ok_free, ok_held):
    p = FakeWorld().ctx.params
    assert judge(conf, p)[0] is ok_free
    good, text = judge(conf, p, held=True)
    assert good is ok_held, text
