"""The refusal, tick by tick with fake devices: a wire the mission's own estimate shows cannot
be cleared ends the mission at once, with the numbers, no arm motion and outcome `refused`; a
clearable one goes on; a refusal on a later attempt, after the arms moved, is an abort with the
arms made safe. And the outcome of a mission that tried and failed: aborted or failed, from the
rig's own readings."""

from __future__ import annotations

import dataclasses
import json
import pathlib

from executive.runtime.mission import MissionResult, run_mission
from models.planning.clearability import Clearability
from tests.fakes import FakeWorld, fake_services


def bound(needed: float, single: float) -> Clearability:
    """A bound whose geodesic needs `needed` and one grasp `single` of a 0.5 m wire."""
    return Clearability(wire_length_m=0.5, straight_m=0.4, geodesic_m=0.5 * needed - 0.01,
                        footprint="fixed", single_grasp_m=0.5 * single - 0.01, pin_loss_m=0.01)


def world_with(bounds: list[Clearability], clear: tuple[bool, ...] = (False, True)
               ) -> tuple[FakeWorld, list[tuple[float, float]]]:
    services, _ = fake_services(clear=clear, radius_m=0.004)
    asked: list[tuple[float, float]] = []

    def clearability(scene, nodes, length_m, radius_m):  # noqa: ANN001, ANN202
        asked.append((length_m, radius_m))
        return bounds[min(len(asked) - 1, len(bounds) - 1)]

    return FakeWorld(services=dataclasses.replace(services, clearability=clearability)), asked


def run(world: FakeWorld, tmp_path: pathlib.Path) -> MissionResult:
    return run_mission("clear_wire", world.ctx, runs_root=tmp_path, scenario="fake",
                       before_tick=world.step, period_s=0.0, stall_timeout_s=None,
                       max_ticks=20000)


def test_an_unclearable_wire_is_refused_at_once_and_nothing_moves(tmp_path):
    world, asked = world_with([bound(0.96, 0.99)])
    result = run(world, tmp_path)
    assert not result.success and result.outcome == "refused"
    assert result.exit_code == 3
    assert result.reason == ("refused: the wire needs 96 % of its length to pass around the "
                             "target's path (geodesic 470 mm + 10 mm pinned at the glands, of "
                             "500 mm seen); the limit is 95 %")
    assert all(not arm.sent for arm in world.arms.values())  # not even a gripper command
    assert len(asked) == 1  # the retries stop at the refusal: no second look
    # the estimate's own length and radius (0.45 m, 4 mm) were judged, not a prior
    assert asked == [(0.45, 0.004)]
    assert result.decision_s is None
    lines = [json.loads(x) for x in (result.record / "trace.jsonl").read_text().splitlines()]
    ends = [x for x in lines if x.get("event") == "outcome"]
    assert ends and ends[0]["outcome"] == "refused" and ends[0]["trajectory_goals"] == 0
    saved = json.loads((result.record / "result.json").read_text())
    assert saved["outcome"] == "refused" and saved["reason"] == result.reason


def test_a_clearable_wire_beyond_one_grasp_says_so_and_goes_on(tmp_path):
    world, asked = world_with([bound(0.88, 0.95)])
    result = run(world, tmp_path)
    assert result.success and result.outcome == "success" and result.exit_code == 0
    assert len(asked) == 1
    lines = [json.loads(x) for x in (result.record / "trace.jsonl").read_text().splitlines()]
    said = [x["message"] for x in lines if x.get("kind") == "Clearable" and x["to"] == "SUCCESS"]
    assert said == ["a single grasp needs 95 % of the wire (taut limit 92 %), the shortest "
                    "route 88 %: trying what can"]
    assert result.decision_s is not None and result.decision_s >= 0.0
    assert result.decision_cpu_s is not None and result.decision_cpu_s >= 0.0


def test_a_refusal_after_the_arms_moved_is_an_abort(tmp_path):
    # attempt 1: blocked, clearable, moved, still blocked -> put back and the wire arm home;
    # attempt 2: blocked, and this look judges it unclearable. The arms moved, and are back
    # where they started with nothing held: aborted (safe), with the refusal's numbers
    world, asked = world_with([bound(0.80, 0.85), bound(0.97, 0.99)],
                              clear=(False, False, False))
    result = run(world, tmp_path)
    assert not result.success
    assert result.outcome == "aborted", result.reason
    assert result.exit_code == 4
    assert result.reason.startswith("refused after moving: the wire needs 97 %")
    assert len(asked) == 2
    assert any(kind == "trajectory" for arm in world.arms.values() for kind, _ in arm.sent)


def test_a_wire_needing_more_than_the_taut_limit_but_within_the_refusal_limit_is_tried(tmp_path):
    # 93 %: past the 92 % taut limit, but wires like it were cleared (the mission's tolerances)
    world, asked = world_with([bound(0.93, 0.94)])
    result = run(world, tmp_path)
    assert world.ctx.params.taut_fraction < 0.93 < world.ctx.params.refuse_fraction
    assert result.success and result.outcome == "success", result.reason


def test_a_search_with_nothing_to_try_on_two_looks_refuses_and_searches_no_estimate_twice(
        tmp_path):
    """No clearing candidate on the first estimate, none on a second look: the attempts end
    (refused: nothing moved), and the retries on one estimate do not plan it again."""
    from tests.fakes import fake_plan

    services, _ = fake_services(clear=[False], plans=[fake_plan(n_clear=0)])
    planned: list[int] = []

    def plan(scene, level):  # noqa: ANN001, ANN202
        planned.append(level)
        return services.plan(scene, level)

    world = FakeWorld(services=dataclasses.replace(services, plan=plan))
    result = run(world, tmp_path)
    assert result.outcome == "refused" and result.exit_code == 3, result.reason
    assert "no clearing move on 2 looks in a row: no clearing candidate left" in result.reason
    # one search per look: the retries on one estimate (plan_attempts of them) are answered
    # from the search already made
    assert world.ctx.params.plan_attempts > 1 and planned.count(0) == 2
    assert all(not arm.sent for arm in world.arms.values())  # nothing moved, not even a gripper
