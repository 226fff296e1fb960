"""The recovery the fault rows rely on, tick by tick with the fake rig (tests/fakes.py): the
after-halt safe abort (an arm that restarts is made to let go of the wire, then homed; a held
e-stop gets nothing sent), and slip caught while the wire is being moved."""

from __future__ import annotations

import pathlib

from executive.runtime.mission import MissionResult, run_mission
from skills.move_wire import SlipWatchOp
from skills.ops import DoneOp, Op, OpResult, OpStatus
from tests.fakes import FakeWorld


def run(world: FakeWorld, tmp_path: pathlib.Path) -> MissionResult:
    return run_mission("clear_wire", world.ctx, runs_root=tmp_path, scenario="fake",
                       before_tick=world.step, period_s=0.0, stall_timeout_s=None,
                       max_ticks=20000)


def test_a_restarted_arm_lets_go_of_the_wire_then_goes_home(tmp_path: pathlib.Path) -> None:
    world = FakeWorld()
    marks: dict[str, int] = {}

    def restart(w: FakeWorld) -> None:
        holding = [s for s, a in w.arms.items() if a.holding]
        if "killed" not in marks and holding and any(
                g.kind == "trajectory" for a in w.arms.values() for g in a.goals):
            marks["killed"] = 1
            marks["side"] = holding[0]  # type: ignore[assignment]
            marks.update({s: len(a.sent) for s, a in w.arms.items()})
            w.arms[holding[0]].die()
            marks["t"] = w.clock.t_s  # type: ignore[assignment]
        elif "killed" in marks and "back" not in marks and w.clock.t_s > marks["t"] + 1.0:
            marks["back"] = 1
            w.arms[marks["side"]]._alive = True  # noqa: SLF001 - the process restarted
    world.hooks.append(restart)
    result = run(world, tmp_path)
    assert not result.success and result.reason.startswith("halted: liveliness lost"), \
        result.reason
    side = str(marks["side"])
    after = world.arms[side].sent[marks[side]:]
    assert after, "nothing was sent to the restarted arm"
    assert after[0][0] == "open"  # release first ...
    assert any(kind == "trajectory" for kind, _ in after[1:])  # ... then home
    paths = [f["path"] for f in result.failures]
    assert any(p.endswith("After a halt/Safe abort after a halt/Safe abort/Mission aborted")
               for p in paths), paths


def test_a_held_estop_gets_nothing_sent_after_the_halt(tmp_path: pathlib.Path) -> None:
    world = FakeWorld()
    counts: dict[str, int] = {}

    def press(w: FakeWorld) -> None:
        if not counts and w.clock.t_s >= 5.0:
            w.arms["right"].press_estop()
            counts.update({s: len(a.sent) for s, a in w.arms.items()})
    world.hooks.append(press)
    result = run(world, tmp_path)
    # the e-stop stays pressed while the right arm holds the wire: not safe, by its own readings
    assert result.outcome == "failed"
    assert result.reason == ("halted: e-stop engaged on right; rig not safe: the right arm "
                             "still holds the wire")
    assert {s: len(a.sent) for s, a in world.arms.items()} == counts
    assert any(f["kind"] == "ClockTimeout" and "While an arm answers" in f["path"]
               for f in result.failures)  # waited 10 s, then gave up


class _Running(Op):
    def __init__(self) -> None:
        self.canceled = False

    def poll(self) -> OpResult:
        return OpResult(OpStatus.RUNNING, "moving")

    def cancel(self) -> None:
        self.canceled = True


def test_slip_watch_needs_a_lasting_problem_and_cancels_the_move() -> None:
    now = [0.0]
    problem: list[str | None] = [None]
    inner = _Running()
    op = SlipWatchOp(inner, lambda: problem[0], lambda: now[0], hold_s=0.2)
    assert op.poll().status is OpStatus.RUNNING
    problem[0] = "right squeeze 0.1 N"
    now[0] = 0.1
    assert op.poll().status is OpStatus.RUNNING  # not yet 0.2 s
    problem[0] = None
    now[0] = 0.25
    assert op.poll().status is OpStatus.RUNNING  # a transient resets the watch
    problem[0] = "right squeeze 0.1 N"
    now[0] = 0.3
    assert op.poll().status is OpStatus.RUNNING
    now[0] = 0.5
    res = op.poll()
    assert res.status is OpStatus.FAILURE and "slip during the move" in res.message
    assert inner.canceled
    done = SlipWatchOp(DoneOp("ok"), lambda: "anything", lambda: 0.0)
    assert done.poll().status is OpStatus.SUCCESS  # a finished move is judged by its check


def test_a_rig_that_dies_arm_by_arm_ends_without_waiting(tmp_path: pathlib.Path) -> None:
    world = FakeWorld()
    t_die: list[float] = []

    def die(w: FakeWorld) -> None:
        if not t_die and w.clock.t_s >= 5.0:
            t_die.append(w.clock.t_s)
            w.arms["left"].die()
        elif t_die and w.clock.t_s >= t_die[0] + 0.5 and w.arms["right"].alive():
            w.arms["right"].die()  # its token goes half a second later
    world.hooks.append(die)
    result = run(world, tmp_path)
    assert result.reason.startswith("halted: liveliness lost"), result.reason
    assert result.sim_s < t_die[0] + 2.0  # did not wait out the 10 s for devices to return
