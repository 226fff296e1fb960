"""skills.drag_watch: the still wire hand watches the other arm's moves for a rise of its pull.
The op alone (a fake clock and pull), then the mission: a target reach that drags the held wire
is stopped, and the mission does not call it a success."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from skills.drag_watch import DRAG_HOLD_S, DragWatchOp, drag_report
from skills.ops import Op, OpResult, OpStatus
from tests.fakes import FakeClock


class Running(Op):
    def __init__(self, ends_at: int | None = None) -> None:
        self.polls, self.ends_at, self.cancelled = 0, ends_at, False

    def poll(self) -> OpResult:
        self.polls += 1
        if self.ends_at is not None and self.polls >= self.ends_at:
            return OpResult(OpStatus.SUCCESS, "there")
        return OpResult(OpStatus.RUNNING, "moving")

    def cancel(self) -> None:
        self.cancelled = True


def _poll(op: DragWatchOp, clock: FakeClock, times: list[float]) -> list[OpResult]:
    out = []
    for t in times:
        clock.t_s = t
        out.append(op.poll())
    return out


def test_a_rise_above_the_limit_for_the_hold_time_cancels_the_move_and_names_it() -> None:
    clock, inner = FakeClock(), Running()
    pulls = iter([4.0, 4.1, 12.0, 12.0, 12.0, 12.0])
    op = DragWatchOp(inner, lambda: next(pulls), 5.0, clock, "left the reach", window_s=0.0)
    times = [0.0, 0.01, 0.02, 0.03, 0.02 + 0.5 * DRAG_HOLD_S, 0.02 + 1.01 * DRAG_HOLD_S]
    results = _poll(op, clock, times)
    assert [r.status for r in results[:5]] == [OpStatus.RUNNING] * 5
    assert results[5].status is OpStatus.FAILURE and inner.cancelled
    assert results[5].message == ("left the reach stopped: it drags the wire (the wire hand's "
                                  "pull rose 8.0 N, from 4.0 N; the limit is 5.0 N)")
    assert op.peak_rise_N == pytest.approx(8.0)


def test_a_short_spike_or_a_fall_does_not_stop_the_move_and_the_peak_rise_is_reported() -> None:
    clock, inner = FakeClock(), Running(ends_at=6)
    pulls = iter([4.0, 12.0, 4.0, 2.0, 4.5, 4.5])
    op = DragWatchOp(inner, lambda: next(pulls), 5.0, clock, "the reach", window_s=0.0)
    results = _poll(op, clock, [0.0, 0.01, 0.02 + DRAG_HOLD_S, 0.2, 0.3, 0.4])
    assert [r.status for r in results[:5]] == [OpStatus.RUNNING] * 5
    assert results[5].status is OpStatus.SUCCESS and not inner.cancelled
    assert op.peak_rise_N == pytest.approx(8.0) and op.baseline_N == pytest.approx(4.0)
    assert drag_report([op]) == "; the wire hand's pull rose at most 8.0 N (from 4.0 N)"
    assert drag_report([]) == ""


def test_a_target_reach_that_drags_the_held_wire_is_stopped_every_time(tmp_path) -> None:
    """The fake wire hand feels 15 N more while the other arm moves (the wire dragged): every
    target approach made while the wire is held is stopped, its goal cancelled; the target is
    taken only once the wire was let go (the fake's wire then stays clear)."""
    from models.robot.hand_wrench import HandWrench
    from tests.fakes import FakeWorld, fake_services
    from tests.trees.test_mission_tree import bb, keys, leaf_failures, run

    services, _ = fake_services(clear=[False, True])
    world = FakeWorld(services)

    def wrench(side, q, effort):  # noqa: ANN001, ANN202
        other = world.arms["right" if side == "left" else "left"]
        reaching = (world.arms[side].holding and not other.holding
                    and any(g.kind == "trajectory" for g in other.goals))
        return HandWrench(np.array([0.0, 0.0, 18.0 if reaching else 3.0]), np.zeros(3), 0.0)

    world.ctx.services = dataclasses.replace(services, hand_wrench=wrench)
    result = run(world, tmp_path)
    failed = leaf_failures(result, "GraspTarget")
    assert len(failed) == 3 and all("drags the wire (the wire hand's pull rose 15.0 N, from "
                                    "3.0 N; the limit is 5.0 N)" in f for f in failed), failed
    target = bb(keys.ALLOCATION).target_arm
    assert sum("trajectory" in g for g in world.arms[target].cancelled) == 3
    events = [json.loads(x) for x in (result.record / "trace.jsonl").read_text().splitlines()]
    done = [e["kind"] for e in events if e.get("leaf") and e.get("to") == "SUCCESS"
            and e["kind"] in ("GraspTarget", "Release")]
    assert done.index("Release") < done.index("GraspTarget")  # taken after the let-go
