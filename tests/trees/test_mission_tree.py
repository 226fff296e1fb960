"""Tick-by-tick tests of the clear_wire tree with fake devices and scripted statuses: every
retry and fallback branch, the safe abort, and the guard (e-stop, liveliness loss)."""

from __future__ import annotations

import dataclasses
import json
import pathlib
import re
from dataclasses import dataclass, field

import numpy as np
import py_trees
import pytest
from py_trees.common import Status

from executive.runtime.mission import MissionResult, run_mission
from models.robot.hand_wrench import HandWrench
from skills import blackboard as keys
from skills.context import MissionParams
from tests.fakes import (
    FailingLines,
    FakeMotion,
    FakeWorld,
    fake_plan,
    fake_services,
    hanging_wire,
)


class RootGrab:
    def __init__(self) -> None:
        self.root: py_trees.behaviour.Behaviour | None = None

    def on_tick(self, tick, root, sim_s, wall_s) -> None:  # noqa: ANN001
        self.root = root


class EstimateLog:
    """Every estimate the mission made, by index, and the latest one when each leaf, by name,
    first ran."""

    def __init__(self) -> None:
        self.by_index: dict[int, keys.WireEstimateEntry] = {}
        self.at_start: dict[str, keys.WireEstimateEntry] = {}

    def on_tick(self, tick, root, sim_s, wall_s) -> None:  # noqa: ANN001
        est = bb(keys.ESTIMATE)
        if isinstance(est, keys.WireEstimateEntry):
            self.by_index.setdefault(est.index, est)
            for node in root.iterate():
                if node.status == Status.RUNNING and not node.children:
                    self.at_start.setdefault(node.name, est)


def run(world: FakeWorld, tmp_path: pathlib.Path, tree: str = "clear_wire",
        grab: RootGrab | EstimateLog | None = None) -> MissionResult:
    return run_mission(tree, world.ctx, runs_root=tmp_path, scenario="fake",
                       before_tick=world.step, period_s=0.0, stall_timeout_s=None,
                       max_ticks=20000, observers=[grab] if grab else [])


def bb(key: keys.Key) -> object:
    storage = py_trees.blackboard.Blackboard.storage
    return storage.get(key.name)


def closes(world: FakeWorld, side: str, force: float | None = None) -> int:
    return sum(1 for kind, arg in world.arms[side].sent
               if kind == "close" and (force is None or arg == force))


def leaf_failures(result: MissionResult, kind: str) -> list[str]:
    return [f["message"] for f in result.failures if f["kind"] == kind]


def wire_force(world: FakeWorld) -> float:
    return world.ctx.params.gripper_force_N


def target_force(world: FakeWorld) -> float:
    return world.ctx.params.target_force_N


def test_nominal_mission_moves_wire_with_allocated_arm_and_extracts_with_the_other(tmp_path):
    world = FakeWorld()
    result = run(world, tmp_path)
    assert result.success, result.reason
    alloc = bb(keys.ALLOCATION)
    assert isinstance(alloc, keys.AllocationEntry)
    assert bb(keys.HELD_WIRE).side == alloc.wire_arm
    assert closes(world, alloc.wire_arm, wire_force(world)) == 1
    assert closes(world, alloc.target_arm, target_force(world)) == 1
    assert bb(keys.EXTRACTED).side == alloc.target_arm
    assert bb(keys.RELEASED).grasp_id == bb(keys.HELD_WIRE).grasp_id  # wire let go at the end
    assert result.failures and all(f["kind"] == "PathClear" for f in result.failures)
    # the target is carried away before the wire is let go (it springs back when released)
    lines = [json.loads(x) for x in (result.record / "trace.jsonl").read_text().splitlines()]
    done = {x["path"].rsplit("/", 1)[-1]: x["tick"] for x in lines
            if "tick" in x and x["to"] == "SUCCESS"}
    started = {x["path"].rsplit("/", 1)[-1]: x["tick"] for x in lines
               if "tick" in x and x["to"] == "RUNNING"}
    assert done["Extract target"] <= started["Release the wire"]
    assert done["Release the wire"] <= started["Park the wire arm"]


def test_grasp_retry_succeeds_on_second_try(tmp_path):
    world = FakeWorld()
    world.arms["right"].close_script.extend(["miss", "hold"])  # right is the wire arm
    result = run(world, tmp_path)
    assert result.success, result.reason
    wire_arm = bb(keys.ALLOCATION).wire_arm
    assert bb(keys.HELD_WIRE).side == wire_arm
    assert closes(world, wire_arm, wire_force(world)) == 2
    msgs = leaf_failures(result, "GraspWire")
    assert len(msgs) == 1 and "nothing between them" in msgs[0]
    assert bb(keys.CANDIDATE).attempt == 0


def test_swap_arms_after_the_retries_fail(tmp_path):
    world = FakeWorld()
    world.arms["right"].close_script.extend(["miss", "miss"])
    result = run(world, tmp_path)
    assert result.success, result.reason
    alloc = bb(keys.ALLOCATION)
    assert alloc.wire_arm == "right"  # the fake plan pushes toward -y
    assert bb(keys.HELD_WIRE).side == alloc.target_arm  # swapped
    assert closes(world, alloc.wire_arm, wire_force(world)) == 2
    # the arm that did not take the wire takes the target
    assert bb(keys.EXTRACTED).side == alloc.wire_arm
    assert bb(keys.CANDIDATE).attempt == 0


def test_next_best_candidate_after_both_arms_fail(tmp_path):
    services, scripts = fake_services(clear=[False, False, True])
    world = FakeWorld(services)
    world.arms["right"].close_script.extend(["miss", "miss"])  # attempt 1: retry fails
    world.arms["left"].close_script.extend(["miss"])  # attempt 1: swapped arm fails too
    result = run(world, tmp_path)
    assert result.success, result.reason
    assert bb(keys.CANDIDATE).attempt == 1
    assert bb(keys.CANDIDATE).index == 1  # the second-best clearing candidate
    assert scripts["plan"].calls == 2
    assert bb(keys.PLAN).estimate_index == 1  # re-estimated before re-planning
    assert len(leaf_failures(result, "GraspWire")) == 3


def test_resense_on_poor_estimate(tmp_path):
    services, scripts = fake_services(confidences=[0.2, 0.3, 0.95])
    world = FakeWorld(services)
    result = run(world, tmp_path)
    assert result.success, result.reason
    poor = leaf_failures(result, "EstimateGood")
    assert len(poor) == 2 and all("poor: depth covers" in m for m in poor)
    assert bb(keys.PLAN).estimate_index == 2
    assert bb(keys.FRAME).index >= 3


def test_poor_estimate_every_time_aborts_safely(tmp_path):
    services, _ = fake_services(confidences=[0.1])
    world = FakeWorld(services)
    result = run(world, tmp_path)
    assert not result.success
    assert "Estimate good?" in result.reason and "poor" in result.reason
    p = world.ctx.params
    assert world.camera.requests == p.candidate_attempts * p.resense_attempts
    assert bb(keys.PLAN) is None  # never planned on a poor estimate


def test_already_clear_skips_clearing(tmp_path):
    services, scripts = fake_services(clear=[True])
    world = FakeWorld(services)
    result = run(world, tmp_path)
    assert result.success, result.reason
    assert scripts["plan"].calls == 0 and bb(keys.PLAN) is None
    assert bb(keys.HELD_WIRE) is None
    assert sum(closes(world, s, wire_force(world)) for s in ("left", "right")) == 0
    assert bb(keys.EXTRACTED) is not None
    # the target lies at y = 0: with no wire arm the left arm takes it (y >= 0)
    assert bb(keys.EXTRACTED).side == "left"


def test_verify_fails_then_next_candidate(tmp_path):
    # attempt 1: blocked, moved, still blocked -> put back; attempt 2: blocked, moved, clear
    services, scripts = fake_services(clear=[False, False, False, True])
    world = FakeWorld(services)
    result = run(world, tmp_path)
    assert result.success, result.reason
    assert bb(keys.CANDIDATE).attempt == 1
    assert bb(keys.HELD_WIRE).grasp_id == 1  # grasped twice
    released = [f for f in result.failures if f["kind"] == "Failure"
                and "Try the next candidate" in f["path"]]
    assert len(released) == 1
    assert scripts["clear"].calls == 4


def test_target_grasp_retries_through_the_repository(tmp_path):
    world = FakeWorld()
    world.arms["left"].close_script.extend(["miss", "hold"])  # left takes the target
    result = run(world, tmp_path)
    assert result.success, result.reason
    held = bb(keys.EXTRACTED)
    assert held.grasp_name == "side"  # second entry of the repository
    calls = world.services.motion.calls
    assert f"{held.side}:target_grasp skip=0" in calls
    assert f"{held.side}:target_grasp skip=1" in calls
    assert len(leaf_failures(result, "GraspTarget")) == 1


def test_target_repository_exhausted_aborts_safely_and_homes(tmp_path):
    world = FakeWorld()
    world.arms["left"].close_script.extend(["miss"] * 40)  # every grasp, every candidate
    result = run(world, tmp_path)
    assert not result.success
    assert "target grasp" in result.reason
    for side in ("left", "right"):
        kinds = [k for k, _ in world.arms[side].sent]
        assert kinds[-2:] == ["open", "trajectory"], kinds  # opened, then homed
    assert world.services.motion.calls[-2:] == ["left:home", "right:home"]


def test_safe_abort_releases_and_homes_when_no_candidate_works(tmp_path):
    services, _ = fake_services(plans=[fake_plan(n_clear=1)], clear=[False])
    world = FakeWorld(services)
    for arm in world.arms.values():
        arm.close_script.extend(["miss"] * 10)
    grab = RootGrab()
    result = run(world, tmp_path, grab=grab)
    assert not result.success
    assert "no clearing candidate left" in result.reason
    simulate_failures = leaf_failures(result, "Simulate")
    # the search found nothing new on two looks in a row: the attempts end there, not after
    # every candidate attempt (the same estimate is not searched twice either)
    limit = world.ctx.params.give_up_after_exhausted
    assert limit < world.ctx.params.candidate_attempts - 1
    assert len(simulate_failures) == limit
    refusals = [m for m in leaf_failures(result, "NotRefused") if "looks in a row" in m]
    assert refusals and refusals[0].startswith(
        f"refused: no clearing move on {limit} looks in a row: no clearing candidate left")
    abort = [n for n in grab.root.iterate() if n.name == "Safe abort"][0]
    assert abort.status == Status.FAILURE  # ran to its end: "Mission aborted"
    for side in ("left", "right"):
        sent = world.arms[side].sent
        assert [k for k, _ in sent[-2:]] == ["open", "trajectory"]
    assert bb(keys.EXTRACTED) is None


def _at(t_s: float, action):  # noqa: ANN001, ANN202
    done = []

    def hook(world: FakeWorld) -> None:
        if not done and world.clock.t_s >= t_s:
            done.append(True)
            action(world)
    return hook


def test_estop_halts_the_mission_and_sends_nothing_more(tmp_path):
    world = FakeWorld()
    counts: dict[str, int] = {}

    def press(w: FakeWorld) -> None:
        w.arms["right"].press_estop()
        counts.update({s: len(a.sent) for s, a in w.arms.items()})
    world.hooks.append(_at(5.0, press))
    result = run(world, tmp_path)
    assert not result.success
    assert result.outcome == "failed"  # the e-stop still pressed, the wire still held
    assert result.reason == ("halted: e-stop engaged on right; rig not safe: the right arm "
                             "still holds the wire")
    assert {s: len(a.sent) for s, a in world.arms.items()} == counts


def test_liveliness_loss_halts_and_cancels_running_goals(tmp_path):
    world = FakeWorld()
    counts: dict[str, int] = {}

    def kill_camera(w: FakeWorld) -> None:
        w.camera.die()
        counts.update({s: len(a.sent) for s, a in w.arms.items()})
    done: list[bool] = []

    def while_moving(w: FakeWorld) -> None:
        if not done and any(g.kind == "trajectory" for a in w.arms.values() for g in a.goals):
            done.append(True)
            kill_camera(w)
    world.hooks.append(while_moving)
    result = run(world, tmp_path)
    assert not result.success
    assert result.reason == "halted: liveliness lost: camera"
    assert {s: len(a.sent) for s, a in world.arms.items()} == counts
    cancelled = sum(len(a.cancelled) for a in world.arms.values())
    assert cancelled == 1  # the trajectory in flight when the guard tripped


def test_device_dies_mid_mission_leaves_a_clear_failure_and_an_intact_trace(tmp_path):
    world = FakeWorld()
    world.hooks.append(_at(7.0, lambda w: w.arms["left"].die()))
    grab = RootGrab()
    result = run(world, tmp_path, grab=grab)
    assert not result.success
    assert result.outcome == "failed"  # an arm that does not answer is not known safe
    assert result.reason == ("halted: liveliness lost: left; rig not safe: no answer from the "
                             "left arm")
    lines = [json.loads(x) for x in (result.record / "trace.jsonl").read_text().splitlines()]
    assert lines[0]["event"] == "start" and lines[-1] == {"event": "end", "success": False}
    result_json = json.loads((result.record / "result.json").read_text())
    assert result_json["success"] is False and result_json["reason"] == result.reason
    assert_trace_matches_tree(lines, grab.root)


def test_dropped_capture_times_out_and_is_resensed(tmp_path):
    world = FakeWorld()
    world.camera.drop_next = 1
    result = run(world, tmp_path)
    assert result.success, result.reason
    timeouts = leaf_failures(result, "ClockTimeout")
    assert timeouts and "timed out after 10 s" in timeouts[0]
    assert result.sim_s > world.ctx.params.capture_timeout_s


def test_trace_is_valid_jsonl_and_complete(tmp_path):
    world = FakeWorld()
    grab = RootGrab()
    result = run(world, tmp_path, grab=grab)
    assert result.success
    text = (result.record / "trace.jsonl").read_text()
    assert text.endswith("\n")
    lines = [json.loads(x) for x in text.splitlines()]
    changes = [x for x in lines if "tick" in x]
    assert [x["tick"] for x in changes] == sorted(x["tick"] for x in changes)
    assert all(c["sim_s"] >= 0 and c["wall_s"] >= 0 for c in changes)
    assert_trace_matches_tree(lines, grab.root)
    # every behaviour that ever ran appears, with its first change from INVALID
    first = {}
    for c in changes:
        first.setdefault(c["path"], c)
    assert all(c["from"] == "INVALID" for c in first.values())
    names = {p.rsplit("/", 1)[-1] for p in first}
    for expected in ("Sense wire", "Estimate wire", "Simulate pushes", "Allocate arms",
                     "Grasp wire (primary arm)", "Move wire", "Grasp target", "Extract target",
                     "Release the wire", "Park the wire arm"):
        assert expected in names
    files = json.loads((result.record / "result.json").read_text())["files"]
    assert "plan_000.json" in files and "frame_000_plan.png" in files
    plan = json.loads((result.record / "plan_000.json").read_text())
    assert len(plan["candidates"]) == 4
    assert [c["verdict"] for c in plan["candidates"]] == ["clears"] * 3 + ["collides"]


def assert_trace_matches_tree(lines: list[dict], root: py_trees.behaviour.Behaviour) -> None:
    """Replaying the trace gives every behaviour's final status."""
    from executive.runtime.record import behaviour_path

    last: dict[str, str] = {}
    for x in lines:
        if "tick" in x:
            last[x["path"]] = x["to"]
    for node in root.iterate():
        assert last.get(behaviour_path(node), "INVALID") == node.status.name, node.name


def test_move_stopped_near_its_goal_by_the_wire_counts_as_moved(tmp_path):
    world = FakeWorld()
    from devices.client.interfaces import GoalStatus

    # grasp: pre-grasp, approach; move: ABORTED 0.02 rad short of its goal (0.2 rad away)
    world.arms["right"].trajectory_script.extend([GoalStatus.SUCCEEDED, GoalStatus.SUCCEEDED,
                                                  GoalStatus.ABORTED])
    world.arms["right"].abort_fraction = 0.9
    result = run(world, tmp_path)
    assert result.success, result.reason
    assert not leaf_failures(result, "MoveWire")
    assert bb(keys.CANDIDATE).attempt == 0


def test_wire_slip_during_the_move_puts_it_back_and_tries_the_next_candidate(tmp_path):
    services, scripts = fake_services(clear=[False, False, True])
    world = FakeWorld(services)
    world.arms["right"].close_script.extend(["slip_on_move"])
    result = run(world, tmp_path)
    assert result.success, result.reason
    slips = leaf_failures(result, "MoveWire")
    assert len(slips) == 1 and "slip" in slips[0]
    assert bb(keys.CANDIDATE).attempt == 1
    assert bb(keys.HELD_WIRE).grasp_id == 1


def test_move_blocked_far_from_its_goal_puts_the_wire_back(tmp_path):
    from devices.client.interfaces import GoalStatus

    services, scripts = fake_services(clear=[False, False, True])
    world = FakeWorld(services)
    world.arms["right"].trajectory_script.extend([GoalStatus.SUCCEEDED, GoalStatus.SUCCEEDED,
                                                  GoalStatus.ABORTED])
    world.arms["right"].abort_fraction = 0.5  # 0.1 rad short: more than loaded_tolerance_rad
    result = run(world, tmp_path)
    assert result.success, result.reason
    moves = leaf_failures(result, "MoveWire")
    assert len(moves) == 1 and "move aborted" in moves[0]
    assert bb(keys.RELEASED).grasp_id == 1 and bb(keys.HELD_WIRE).grasp_id == 1
    assert bb(keys.CANDIDATE).attempt == 1


def test_a_wire_half_hidden_by_the_holding_arm_is_completed_through_the_gripper(tmp_path):
    whole = hanging_wire()
    half = whole[:11]  # the camera sees end A to the gripper only
    # seen: before, after the move (held), after the release (the arm still there), the final
    # look (the arm parked)
    services, scripts = fake_services(nodes=[whole, half, half, whole], clear=[False, True])
    world = FakeWorld(services)
    estimates = EstimateLog()
    result = run(world, tmp_path, grab=estimates)
    assert result.success, result.reason
    est = estimates.by_index[1]
    assert est.completed and "completed from the seen end through the gripper" in est.quality
    # the verify check saw the whole wire, anchored; then (the estimate being completed) the
    # planner's prediction of the moved wire had to agree
    assert len(scripts["clear"].seen) == 3
    judged = scripts["clear"].seen[1]
    assert judged.shape == (20, 3)
    assert np.allclose(judged[0], whole[0]) and np.allclose(judged[-1], whole[-1])
    grip = world.services.motion.tool_pose("right", {})[:3, 3]
    assert np.linalg.norm(judged - grip, axis=1).min() < 0.05


def test_an_estimate_short_of_a_fixture_with_no_arm_holding_is_poor(tmp_path):
    whole = hanging_wire()
    services, _ = fake_services(nodes=[whole, whole[:12], whole], clear=[False, False, True])
    world = FakeWorld(services)
    for arm in world.arms.values():
        arm.close_script.extend(["miss"] * 3)  # attempt 1 fails: re-sense with no arm holding
    result = run(world, tmp_path)
    assert result.success, result.reason
    poor = leaf_failures(result, "EstimateGood")
    assert poor == ["poor: one end short of its fixture (occluded?)"]


@pytest.mark.parametrize("tree", ["clear_wire", "survey"])
def test_every_behaviour_has_a_unique_path(tree):
    from executive.runtime.record import behaviour_path
    from trees import registry

    root = registry.build(tree, FakeWorld().ctx)
    paths = [behaviour_path(n) for n in root.iterate()]
    assert len(paths) == len(set(paths))


def test_a_completed_estimate_the_planners_prediction_contradicts_is_not_trusted(tmp_path):
    whole = hanging_wire()
    half = whole[:11]  # the holding arm hides the rest: completed with a straight line
    # already clear? no; after the move: completed estimate clear, prediction blocked; then
    # (wire put back, re-sensed whole) already clear
    services, scripts = fake_services(nodes=[whole, half, whole], clear=[False, True, False, True])
    world = FakeWorld(services)
    result = run(world, tmp_path)
    assert result.success, result.reason
    assert len(scripts["clear"].seen) == 4
    blocked = leaf_failures(result, "PathClear")
    assert any("completed estimate; the planner's prediction is blocked" in m for m in blocked), \
        blocked
    sent = [k for k, _ in world.arms["right"].sent] + [k for k, _ in world.arms["left"].sent]
    assert "open" in sent  # the wire was put back before the target was taken


def test_after_the_wire_is_put_back_and_moved_again_the_repository_starts_over(tmp_path):
    """Candidate 1 clears the path, but every repository grasp misses: the wire goes back.
    Candidate 2 clears it again; its target grasps start at the repository's first entry, not
    where candidate 1's retries left off."""
    services, _ = fake_services(clear=[False, True, False, True])
    world = FakeWorld(services)
    tries = world.ctx.params.target_grasp_attempts
    world.arms["left"].close_script.extend(["miss"] * tries + ["hold"])
    result = run(world, tmp_path)
    assert result.success, result.reason
    skips = [c for c in world.services.motion.calls if "target_grasp skip=" in c
             and not c.endswith("skip=0")]  # Allocate's reach checks ask for skip=0 too
    assert skips == [f"left:target_grasp skip={k}" for k in range(1, tries)]  # no skip=3..
    assert bb(keys.EXTRACTED).grasp_name == "top"  # the repository's first grasp
    assert bb(keys.CANDIDATE).attempt == 1


def test_after_the_short_extraction_the_target_is_carried_home_before_the_release(tmp_path):
    """The released wire springs back toward where it hung: after the short extraction (the
    full one failed) the target arm first takes the part home, then the wire arm lets go. After
    the full extraction the part is far enough out and stays held there (on the rig's slides
    it cannot be carried home)."""
    world = FakeWorld()
    result = run(world, tmp_path)
    assert result.success, result.reason
    target = bb(keys.EXTRACTED).side
    assert world.services.motion.calls.count(f"{target}:home") == 0  # full extraction
    keys.reset_mission_keys()

    extract_m = world.ctx.params.extract_m
    services, _ = fake_services(motion=FailingLines(
        fails=lambda step: abs(float(np.linalg.norm(step)) - extract_m) < 1e-9))
    short = FakeWorld(services)
    result = run(short, tmp_path)
    assert result.success, result.reason
    lines = [json.loads(x) for x in (result.record / "trace.jsonl").read_text().splitlines()]
    done = {x["path"].rsplit("/", 1)[-1]: x["tick"] for x in lines
            if "tick" in x and x["to"] == "SUCCESS"}
    assert done["Extract a shorter way"] < done["Carry the target home"] \
        < done["Release the wire"]


def test_the_wire_is_taken_back_before_the_gripper_opens(tmp_path):
    """Released where the move left it, the wire springs against a finger and the next move
    drags it: the wire arm first takes the tool back unload_m along the wire move reversed,
    then opens, backs off and goes home; a take-back that cannot be planned is skipped (best
    effort), the wire is still let go, and the fingers back off it before going home."""
    steps: list[tuple[str, np.ndarray, float | None]] = []

    class Recording(FakeMotion):
        def line(self, side, q, T_world_goal, scene, **kw):  # noqa: ANN001, ANN003, ANN202
            steps.append((side, np.asarray(T_world_goal)[:3, 3] - self.tool_pose(side, q)[:3, 3],
                          kw.get("max_deviation_m")))
            return super().line(side, q, T_world_goal, scene, **kw)

    services, _ = fake_services(motion=Recording())
    world = FakeWorld(services)
    result = run(world, tmp_path)
    assert result.success, result.reason
    side = bb(keys.HELD_WIRE).side
    move = np.asarray(bb(keys.GRASP_POSES).move_vector_m, dtype=float)
    unload = world.ctx.params.unload_m
    assert np.linalg.norm(move) > unload  # so the take-back is part of the move
    want = -move * unload / np.linalg.norm(move)
    back = [dev for s, d, dev in steps if s == side and np.allclose(d, want, atol=1e-12)]
    assert len(back) == 1, "the wire arm did not take the wire back once"
    assert back[0] == world.ctx.params.unload_deviation_m  # as loose as the wire move's line
    sent = world.arms[side].sent
    last_open = max(i for i, (kind, _) in enumerate(sent) if kind == "open")
    kinds = [kind for kind, _ in sent[last_open - 1:last_open + 2]]
    assert kinds == ["trajectory", "open", "trajectory"], kinds  # take back, open, back off
    before_open = sum(kind == "trajectory" for kind, _ in sent[:last_open])
    # after the open: the back-off and the move home (Park the wire arm); no yield, as the
    # fake services have no wrench estimate
    assert sum(kind == "trajectory" for kind, _ in sent[last_open:]) == 2
    keys.reset_mission_keys()

    # the whole take-back cannot be planned: half of it is made, then the back-off
    half: list[np.ndarray] = []

    class HalfOnly(FailingLines):
        def line(self, side, q, T_world_goal, scene, **kw):  # noqa: ANN001, ANN003, ANN202
            step = np.asarray(T_world_goal)[:3, 3] - self.tool_pose(side, q)[:3, 3]
            if np.allclose(step, want / 2, atol=1e-12):
                half.append(step)
            return super().line(side, q, T_world_goal, scene, **kw)

    services, _ = fake_services(motion=HalfOnly(
        fails=lambda step: bool(np.allclose(step, want, atol=1e-12))))
    world = FakeWorld(services)
    result = run(world, tmp_path)
    assert result.success, result.reason
    assert len(half) == 1
    sent = world.arms[bb(keys.HELD_WIRE).side].sent
    last_open = max(i for i, (kind, _) in enumerate(sent) if kind == "open")
    assert sum(kind == "trajectory" for kind, _ in sent[:last_open]) == before_open
    assert sum(kind == "trajectory" for kind, _ in sent[last_open:]) == 2
    keys.reset_mission_keys()

    # neither can: the take-back is skipped
    services, _ = fake_services(motion=FailingLines(
        fails=lambda step: bool(np.allclose(step, want, atol=1e-12)
                                or np.allclose(step, want / 2, atol=1e-12))))
    world = FakeWorld(services)
    result = run(world, tmp_path)
    assert result.success, result.reason
    assert bb(keys.RELEASED) is not None
    sent = world.arms[bb(keys.HELD_WIRE).side].sent
    last_open = max(i for i, (kind, _) in enumerate(sent) if kind == "open")
    # no take-back: one trajectory fewer before the open (the move's is the last one); the
    # wire still presses on a finger, so the back-off comes before the move home
    assert sum(kind == "trajectory" for kind, _ in sent[:last_open]) == before_open - 1
    assert sum(kind == "trajectory" for kind, _ in sent[last_open:]) == 2
    lines = [json.loads(x) for x in (result.record / "trace.jsonl").read_text().splitlines()]
    done = [x["message"] for x in lines if x.get("kind") == "Release" and x["to"] == "SUCCESS"]
    assert done and "unload skipped: " in done[-1] and "line collides" in done[-1]


def test_the_open_wire_hand_yields_to_the_wire_push_before_backing_off(tmp_path):
    """After the open, the still hand reads 5 N pushing it along +y: it moves along the push
    (5 N / 400 N/m = 12.5 mm, under the 30 mm cap), reads again (0.5 N, under 2 N), and stops
    yielding; the back-off and the move home follow. The release names the readings."""
    lines: list[tuple[str, np.ndarray]] = []

    class Recording(FakeMotion):
        def line(self, side, q, T_world_goal, scene, **kw):  # noqa: ANN001, ANN003, ANN202
            lines.append((side, np.asarray(T_world_goal)[:3, 3] - self.tool_pose(side, q)[:3, 3]))
            return super().line(side, q, T_world_goal, scene, **kw)

    opened: dict[str, np.ndarray] = {}
    world_ref: list[FakeWorld] = []

    def wrench(side, q, effort):  # noqa: ANN001, ANN202
        kinds = [kind for kind, _ in world_ref[0].arms[side].sent]
        let_go = "close" in kinds and "open" in kinds[kinds.index("close"):]
        if not let_go:  # holding the wire, or never held it
            return HandWrench(np.zeros(3), np.zeros(3), 0.0)
        q = np.asarray(q, dtype=float)
        at = opened.setdefault(side, q.copy())  # where the hand was when it let go
        pushing = np.allclose(q, at)  # the fake wire pushes until the hand moved along it
        return HandWrench(np.array([0.0, 5.0 if pushing else 0.5, 0.0]), np.zeros(3), 0.0)

    services, _ = fake_services(motion=Recording())
    services = dataclasses.replace(services, hand_wrench=wrench)
    world = FakeWorld(services)
    world_ref.append(world)
    result = run(world, tmp_path)
    assert result.success, result.reason
    side = bb(keys.HELD_WIRE).side
    yields = [d for s, d in lines if s == side and np.allclose(d, [0.0, 0.0125, 0.0], atol=1e-9)]
    assert len(yields) == 1, lines  # one step along the push, then the push was gone
    sent = world.arms[side].sent
    last_open = max(i for i, (kind, _) in enumerate(sent) if kind == "open")
    # the yield, the back-off, the move home
    assert sum(kind == "trajectory" for kind, _ in sent[last_open:]) == 3
    trace = [json.loads(x) for x in (result.record / "trace.jsonl").read_text().splitlines()]
    done = [x["message"] for x in trace if x.get("kind") == "Release" and x["to"] == "SUCCESS"]
    assert done and "yield: the hand read 5.0 -> 0.5 N" in done[-1], done


class StuckHome(FakeMotion):
    """The wire arm's home move is refused (its open fingers touch the wire estimate) until it
    has planned a back-off straight out along its approach axis (retreat_m along -x_tool: the
    fake's tool frame is the world's)."""

    def __init__(self, side: str, retreat_m: float) -> None:
        super().__init__()
        self.side, self.retreat_m, self.backed_off = side, retreat_m, False
        self.lines: list[tuple[str, np.ndarray, str | None]] = []

    def line(self, side, q, T_world_goal, scene, **kw):  # noqa: ANN001, ANN003, ANN202
        step = np.asarray(T_world_goal)[:3, 3] - self.tool_pose(side, q)[:3, 3]
        self.lines.append((side, step, kw.get("holding_wire")))
        if side == self.side and np.allclose(step, [-self.retreat_m, 0.0, 0.0], atol=1e-12):
            self.backed_off = True
        return super().line(side, q, T_world_goal, scene, **kw)

    def joint_move(self, side, q, q_goal, scene, **kw):  # noqa: ANN001, ANN003, ANN202
        plan = super().joint_move(side, q, q_goal, scene, **kw)
        if side == self.side and not self.backed_off:
            return FakeMotion.Plan(plan.t_s, plan.q_rad, False, "start in collision")
        return plan


# the release makes no back-off of its own: the park's retreat (where home is refused) alone
NO_RELEASE_BACK_OFF = MissionParams(release_back_off=False)


def test_an_arm_stuck_on_the_released_wire_backs_off_then_goes_home(tmp_path):
    """Before a retry the arm that let go of the wire must leave the view, and at the end it is
    parked: when its move home is refused it backs off along its approach axis (fingers allowed
    on the wire), pauses, and goes home in one trajectory. An arm that never held the wire
    does not back off. (The release's own back-off is off here, as where it cannot be made.)"""
    retreat = FakeWorld().ctx.params.retreat_m
    side = ""
    for wire_side in ("right", "left"):  # whichever arm the allocation gives the wire
        motion = StuckHome(wire_side, retreat)
        services, _ = fake_services(motion=motion, clear=[False, True, False, True])
        world = FakeWorld(services, params=NO_RELEASE_BACK_OFF)
        tries = world.ctx.params.target_grasp_attempts
        target_side = "left" if wire_side == "right" else "right"
        world.arms[target_side].close_script.extend(["miss"] * tries + ["hold"])
        result = run(world, tmp_path)
        side = bb(keys.HELD_WIRE).side
        keys.reset_mission_keys()
        if side == wire_side:
            break
    assert side == wire_side, "no run had the stuck arm hold the wire"
    assert result.success, result.reason
    backs = [(s, h) for s, step, h in motion.lines
             if np.allclose(step, [-retreat, 0.0, 0.0], atol=1e-12)]
    assert backs == [(side, side)]  # one back-off, the stuck arm's, fingers allowed on the wire
    chained = [tr for kind, tr in world.arms[side].sent if kind == "trajectory"
               and len(tr.t_s) == 4]
    assert len(chained) == 1
    # back-off 1 s, the 0.2 s dwell, home 1 s: all slowed by released_slowdown (the hand that
    # let go of the wire goes home slower)
    from skills.context import MissionParams

    slow = MissionParams().released_slowdown
    np.testing.assert_allclose(chained[0].t_s, slow * np.array([0.0, 1.0, 1.2, 2.2]),
                               atol=1e-12)

    # no retry: the stuck wire arm is parked at the end the same way
    keys.reset_mission_keys()
    motion = StuckHome(side, retreat)
    services, _ = fake_services(motion=motion)
    world = FakeWorld(services, params=NO_RELEASE_BACK_OFF)
    result = run(world, tmp_path)
    assert bb(keys.HELD_WIRE).side == side
    assert result.success, result.reason
    assert motion.backed_off and not leaf_failures(result, "GoHome")
    assert [tr for kind, tr in world.arms[side].sent if kind == "trajectory"][-1].t_s.size == 4
    # the arm that takes the target never held the wire: its refused home is not a back-off
    keys.reset_mission_keys()
    other = "left" if side == "right" else "right"
    motion = StuckHome(other, retreat)
    services, _ = fake_services(motion=motion, clear=[False, True, False, True])
    world = FakeWorld(services, params=NO_RELEASE_BACK_OFF)
    world.arms[other].close_script.extend(["miss"] * tries + ["hold"])
    result = run(world, tmp_path)
    assert bb(keys.HELD_WIRE).side == side
    assert not motion.backed_off
    assert any("start in collision" in m for m in leaf_failures(result, "GoHome"))


class SceneRecorder(FakeMotion):
    """Records the wire each home move was planned against."""

    def __init__(self) -> None:
        super().__init__()
        self.home_wires: list[tuple[str, np.ndarray]] = []

    def joint_move(self, side, q, q_goal, scene, **kw):  # noqa: ANN001, ANN003, ANN202
        self.home_wires.append((side, np.asarray(scene.wire.nodes_m, dtype=float)))
        return super().joint_move(side, q, q_goal, scene, **kw)


def test_the_released_wire_is_looked_at_before_the_park_and_a_poor_look_is_not_kept(tmp_path):
    """After the release the camera looks once more: the park plans against that estimate
    (completed through the open gripper) when it is good; a poor one (depth 10 %) leaves the
    last good estimate in place, and the mission still succeeds."""
    wire = hanging_wire()
    sprung = wire.copy()
    sprung[5:15, 0] -= 0.01  # the released wire, 10 mm further out of the panel
    for confidence, want in ((0.9, sprung), (0.1, wire)):
        motion = SceneRecorder()
        services, _ = fake_services(motion=motion, nodes=[wire, wire, sprung],
                                    confidences=[0.9, 0.9, confidence, 0.9])
        world = FakeWorld(services)
        estimates = EstimateLog()
        result = run(world, tmp_path, grab=estimates)
        assert result.success, result.reason
        # before, after the move, after the release, the final look
        assert world.camera.requests == 4
        side = bb(keys.HELD_WIRE).side
        parks = [w for s, w in motion.home_wires if s == side]
        assert parks, "the wire arm was never parked"
        np.testing.assert_allclose(parks[-1], want, atol=1e-12)
        # the estimate the park planned on: the release look's when good, else the one before
        parked_on = estimates.at_start["Park the wire arm"]
        assert parked_on.good and parked_on.index == (2 if confidence > 0.5 else 1)
        if confidence < 0.5:
            lines = [json.loads(x) for x in (result.record / "trace.jsonl").read_text()
                     .splitlines()]
            looks = [x["message"] for x in lines if x.get("kind") == "Estimate"
                     and x["to"] == "SUCCESS" and "kept estimate 1" in x["message"]]
            assert looks, "the poor look was not reported"
        keys.reset_mission_keys()


def _pulling(world: FakeWorld, pull_N: float):  # noqa: ANN202
    """A hand-wrench service: `pull_N` on an arm moving while it holds the wire, else 0.3 N."""

    def wrench(side, q, effort):  # noqa: ANN001, ANN202
        arm = world.arms[side]
        moving = arm.holding and any(g.kind == "trajectory" for g in arm.goals)
        return HandWrench(np.array([0.0, 0.0, pull_N if moving else 0.3]), np.zeros(3), 0.0)
    return wrench


def _leaf_messages(tmp_path: pathlib.Path, kind: str, to: str = "SUCCESS") -> list[str]:
    trace = next(tmp_path.glob("*/trace.jsonl"))
    events = [json.loads(line) for line in trace.read_text().splitlines()]
    return [e["message"] for e in events if e.get("kind") == kind and e.get("to") == to]


PULL_LIMIT_N = 20.0


def _run_pulling(tmp_path: pathlib.Path, pull_N: float,
                 limit_N: float | None = PULL_LIMIT_N) -> tuple[FakeWorld, MissionResult]:
    """A mission whose wire moves pull the hand with `pull_N`, stopped above `limit_N`."""
    import dataclasses

    from skills.context import MissionParams

    services, _ = fake_services(clear=[False, True])
    world = FakeWorld(services, params=MissionParams(max_pull_N=limit_N))
    world.ctx.services = dataclasses.replace(services, hand_wrench=_pulling(world, pull_N))
    result = run(world, tmp_path)
    assert result.success, result.reason
    return world, result


def test_a_move_that_pulls_the_wire_taut_stops_there_and_the_mission_goes_on(tmp_path):
    world, result = _run_pulling(tmp_path, 2.0 * PULL_LIMIT_N)
    assert not leaf_failures(result, "MoveWire")
    moves = _leaf_messages(tmp_path, "MoveWire")
    assert len(moves) == 1 and moves[0].startswith("stopped with the wire taut"), moves
    holder = bb(keys.ALLOCATION).wire_arm
    assert any("trajectory" in g for g in world.arms[holder].cancelled)
    assert bb(keys.CANDIDATE).attempt == 0  # stopped is not failed: no put-back, no retry


@pytest.mark.parametrize(("pull_N", "limit_N"), [(0.9 * PULL_LIMIT_N, PULL_LIMIT_N),
                                                 (5.0 * PULL_LIMIT_N, None)])
def test_a_move_under_the_pull_limit_or_with_none_runs_to_its_end(tmp_path, pull_N, limit_N):
    world, _ = _run_pulling(tmp_path, pull_N, limit_N)
    # the fake pulls only while the arm moves: 0.3 N once the move has ended, and the end's
    # value is the median of the move's last 0.1 s
    (message,) = _leaf_messages(tmp_path, "MoveWire")
    # the move executes Allocate's plan: the arms stand where it starts
    got = re.fullmatch(r"done; pull ([0-9.]+) N at the end, ([0-9.]+) N peak while moving "
                       r"\(executed Allocate's plan\)", message)
    assert got is not None, message
    assert float(got[2]) == pytest.approx(pull_N, abs=0.05)
    assert 0.3 - 0.05 <= float(got[1]) < float(got[2])
    assert not any("trajectory" in g for arm in world.arms.values() for g in arm.cancelled)


def test_the_pull_must_last_its_hold_time_to_stop_the_move():
    from skills.move_wire import PULL_HOLD_S, PULL_STOPPED, PullStopOp
    from skills.ops import Op, OpResult, OpStatus
    from tests.fakes import FakeClock

    class Running(Op):
        cancelled = False

        def poll(self) -> OpResult:
            return OpResult(OpStatus.RUNNING, "moving")

        def cancel(self) -> None:
            self.cancelled = True

    clock, inner = FakeClock(), Running()
    pulls = iter([5.0, 1.0, 5.0, 5.0, 5.0])
    op = PullStopOp(inner, lambda: next(pulls), 4.0, clock)
    times = [0.0, 0.01, 0.02, 0.02 + 0.5 * PULL_HOLD_S, 0.02 + 1.01 * PULL_HOLD_S]
    statuses = []
    for t in times:
        clock.t_s = t
        statuses.append(op.poll())
    assert [r.status for r in statuses[:4]] == [OpStatus.RUNNING] * 4  # the spike at 0 reset
    assert statuses[4].status is OpStatus.SUCCESS and statuses[4].value == PULL_STOPPED
    assert inner.cancelled and op.peak_N == 5.0


@dataclass
class _RecordingMotion(FakeMotion):
    """A FakeMotion that keeps the wire of the target-grasp plan asked right after a clearance
    query (`armed`), and finds none for it when `refuse`."""

    refuse: bool = False
    armed: bool = False
    past: list = field(default_factory=list)

    def target_grasp(self, side, q, skip, scene, moved_wire_nodes):  # noqa: ANN001, ANN201
        if self.armed:
            self.armed = False
            self.past.append(moved_wire_nodes)
            if self.refuse:
                return None
        return super().target_grasp(side, q, skip, scene, moved_wire_nodes)


@pytest.mark.parametrize(("clearance_m", "reachable", "put_back"),
                         [(-0.008, True, False), (-0.008, False, True), (-0.030, True, True)])
def test_a_wire_seen_just_inside_the_path_after_the_move_is_passed_if_the_arm_can(
        tmp_path, clearance_m, reachable, put_back):
    """Blocked, moved, seen still blocked (Path clear? says no): 8 mm inside the path, the
    motion planner is asked for the target arm's grasp past the wire as seen; if it finds one
    the mission takes the target with no put-back. None found, or 30 mm inside (beyond
    near_miss_m: not asked), the wire is put back and the next candidate tried."""
    motion = _RecordingMotion(refuse=not reachable)
    services, scripts = fake_services(motion=motion, clear=[False, False, False, True])
    asked: list = []

    def clearance(scene):  # noqa: ANN001, ANN202
        asked.append(np.asarray(scene.wire.nodes_m))
        motion.armed = True
        return clearance_m

    world = FakeWorld(dataclasses.replace(services, clearance=clearance))
    result = run(world, tmp_path)
    assert result.success, result.reason
    released = [f for f in result.failures if f["kind"] == "Failure"
                and "Try the next candidate" in f["path"]]
    assert len(released) == (1 if put_back else 0)
    assert bb(keys.HELD_WIRE).grasp_id == (1 if put_back else 0)
    assert scripts["clear"].calls == (4 if put_back else 2)
    assert len(asked) == 1  # asked once, after the first move (the second is seen clear)
    near = clearance_m >= -world.ctx.params.near_miss_m
    # 8 mm inside: planned past the wire as seen (the plan that came next, by the wire arm's
    # other arm); 30 mm: none asked by it (the next plan recorded is another skill's)
    assert len(motion.past) == 1
    if near:
        assert np.array_equal(np.asarray(motion.past[0]), asked[0])
    if not put_back:
        messages = _leaf_messages(tmp_path, "TargetReachable")
        assert messages and "8 mm inside the path" in messages[0]
    else:
        failures = leaf_failures(result, "TargetReachable")
        assert failures and ("30 mm inside" in failures[0] if not near
                             else "no feasible target grasp" in failures[0])


def test_past_a_completed_estimate_the_planners_prediction_is_checked_too(tmp_path):
    """The wire seen after the move is completed through the gripper (a stretch bridged by a
    straight line): the plan past it is checked against that estimate and the planner's
    prediction of the moved wire, both as obstacles."""
    whole = hanging_wire()
    motion = _RecordingMotion()
    services, _ = fake_services(motion=motion, nodes=[whole, whole[:11], whole[:11], whole],
                                clear=[False, False, True])

    def clearance(scene):  # noqa: ANN001, ANN202
        motion.armed = True
        return -0.005

    world = FakeWorld(dataclasses.replace(services, clearance=clearance))
    estimates = EstimateLog()
    result = run(world, tmp_path, grab=estimates)
    assert result.success, result.reason
    est = estimates.by_index[1]  # seen after the move
    assert est.completed
    chains = motion.past[0]
    assert isinstance(chains, list) and len(chains) == 2
    assert np.array_equal(chains[0], est.nodes)
    predicted = np.asarray(bb(keys.CANDIDATE).candidate.final_nodes)
    assert np.allclose(chains[1][0], predicted[0]) and chains[1].shape == predicted.shape
    assert not np.allclose(chains[1], est.nodes)


class HiddenStretchHome(StuckHome):
    """Still 'in collision' after the back-off, with the stretch of the estimate the arm hid,
    unless that arm's contact with the wire is allowed."""

    def __init__(self, side: str, retreat_m: float) -> None:
        super().__init__(side, retreat_m)
        self.homes: list[str | None] = []

    def joint_move(self, side, q, q_goal, scene, **kw):  # noqa: ANN001, ANN003, ANN202
        plan = super().joint_move(side, q, q_goal, scene, **kw)
        return self.touching_only(side, plan, kw)

    def touching_only(self, side, plan, kw):  # noqa: ANN001, ANN201
        """`plan` for this arm only when its contact with the wire is allowed."""
        if side != self.side:
            return plan
        self.homes.append(kw.get("holding_wire"))
        if kw.get("holding_wire") == side:
            return plan
        return FakeMotion.Plan(plan.t_s, plan.q_rad, False,
                               "start in collision: (('gripper', 'wire_6'),)")


def _parked_right(tmp_path: pathlib.Path, motion_type: type[HiddenStretchHome]
                  ) -> tuple[FakeWorld, HiddenStretchHome]:
    """A mission whose wire arm (the right) parks through `motion_type`: it succeeds, and no
    GoHome fails."""
    motion = motion_type("right", FakeWorld().ctx.params.retreat_m)
    services, _ = fake_services(motion=motion)
    world = FakeWorld(services, params=NO_RELEASE_BACK_OFF)
    result = run(world, tmp_path)
    assert bb(keys.HELD_WIRE).side == "right"
    assert result.success, result.reason
    assert not leaf_failures(result, "GoHome")
    return world, motion


def test_after_the_back_off_the_park_may_touch_the_stretch_the_arm_hid(tmp_path):
    """The park: the back-off is made, and the arm still 'touches' the estimate where it hid
    the wire (the curve bridges the stretch through the gripper): home with that arm's contact
    allowed, one chained trajectory, and the park is made."""
    world, motion = _parked_right(tmp_path, HiddenStretchHome)
    # home refused, back-off, home from there refused, then allowed to touch the wire
    assert motion.homes[-3:] == [None, None, "right"]
    last = [tr for kind, tr in world.arms["right"].sent if kind == "trajectory"][-1]
    assert last.t_s.size == 4  # back-off, pause, home: one trajectory


class NoBackOff(HiddenStretchHome):
    """The back-off line cannot be made (too near the other arm), whole or shorter: refused."""

    def line(self, side, q, T_world_goal, scene, **kw):  # noqa: ANN001, ANN003, ANN202
        plan = super().line(side, q, T_world_goal, scene, **kw)
        step = np.asarray(T_world_goal)[:3, 3] - self.tool_pose(side, q)[:3, 3]
        if side == self.side and step[0] < 0.0 and np.allclose(step[1:], 0.0, atol=1e-12):
            self.backed_off = False
            return FakeMotion.Plan(plan.t_s, plan.q_rad, False, "line collides: the arms")
        return plan

    def joint_move(self, side, q, q_goal, scene, **kw):  # noqa: ANN001, ANN003, ANN202
        # not StuckHome's: backed off or not, only a home move touching the wire is planned
        return self.touching_only(side, FakeMotion.joint_move(self, side, q, q_goal, scene,
                                                              **kw), kw)


def test_a_park_whose_back_off_cannot_be_made_goes_home_touching_the_wire(tmp_path):
    world, motion = _parked_right(tmp_path, NoBackOff)
    assert motion.homes[-2:] == [None, "right"]  # refused, then home with the contact allowed
    last = [tr for kind, tr in world.arms["right"].sent if kind == "trajectory"][-1]
    assert last.t_s.size == 2  # no back-off chained in


def test_a_back_off_too_near_the_other_arm_is_made_shorter(tmp_path):
    """The release's back-off passes too near the other arm whole: it is made at 0.6 of
    retreat_m (skills.release BACK_OFF_FRACTIONS), and the park follows."""
    from skills.release import BACK_OFF_FRACTIONS

    retreat = FakeWorld().ctx.params.retreat_m
    tried: list[float] = []

    class WholeCollides(FakeMotion):
        def line(self, side, q, T_world_goal, scene, **kw):  # noqa: ANN001, ANN003, ANN202
            plan = super().line(side, q, T_world_goal, scene, **kw)
            step = np.asarray(T_world_goal)[:3, 3] - self.tool_pose(side, q)[:3, 3]
            back_off = -retreat - 1e-12 <= step[0] < 0.0  # not the extraction's longer pull
            if back_off and np.allclose(step[1:], 0.0, atol=1e-12):
                tried.append(round(-step[0] / retreat, 9))
                if np.isclose(step[0], -retreat, atol=1e-12):
                    return FakeMotion.Plan(plan.t_s, plan.q_rad, False, "line collides: arms")
            return plan

    services, _ = fake_services(motion=WholeCollides())
    world = FakeWorld(services)
    result = run(world, tmp_path)
    assert result.success, result.reason
    assert tried == [1.0, BACK_OFF_FRACTIONS[1]], tried
    trace = [json.loads(x) for x in (result.record / "trace.jsonl").read_text().splitlines()]
    done = [x["message"] for x in trace if x.get("kind") == "Release" and x["to"] == "SUCCESS"]
    assert done and "back off" not in done[-1], done  # made: nothing to report
    side = bb(keys.HELD_WIRE).side
    sent = world.arms[side].sent
    last_open = max(i for i, (kind, _) in enumerate(sent) if kind == "open")
    assert sum(kind == "trajectory" for kind, _ in sent[last_open:]) == 2  # back off, home
