"""The maintenance tree (trees/maintenance.py) tick by tick on fake devices: several parts in
turn, each with its own target, re-perceived, let go of and reported; a part that fails is
reported and the next is tried on a rig made safe; a rig left unsafe stops the mission."""

from __future__ import annotations

import copy
import json
import pathlib
from dataclasses import dataclass, field

import numpy as np
import py_trees
import pytest

from executive.runtime.mission import MissionResult, run_mission
from models.errors import InputError
from models.mission_file import parse_mission_file
from skills import blackboard as keys
from skills.services import TargetGraspChoice
from tests.fakes import WORLD, FakeMotion, FakeWorld, fake_services

PART_2 = [0.53, -0.12, 0.46]  # the right arm's side: the first part's wire arm (its push: -y)
TWO_PARTS = copy.deepcopy(WORLD)
TWO_PARTS["targets"] = [
    {"name": "bolt", **WORLD["target"]},
    {"name": "module", "position": PART_2, "quat_wxyz": [0.0, 0.0, 0.0, 1.0],
     "size": [0.04, 0.04, 0.04], "grasp_axis": [1.0, 0.0, 0.0]},
]


@dataclass
class TargetLog(FakeMotion):
    """A FakeMotion that notes the target of every target grasp it plans, and finds none for
    the targets at `no_grasp` (their centres)."""

    seen: list[tuple[float, ...]] = field(default_factory=list)
    no_grasp: tuple[tuple[float, ...], ...] = ()

    def target_grasp(self, side, q, skip, scene, moved_wire_nodes) -> TargetGraspChoice | None:  # noqa: ANN001
        where = tuple(round(float(v), 3) for v in scene.target.position_m)
        self.seen.append(where)
        if where in self.no_grasp:
            self.calls.append(f"{side}:target_grasp skip={skip}")
            return None
        return super().target_grasp(side, q, skip, scene, moved_wire_nodes)


def world_with(motion: FakeMotion, clear: tuple[bool, ...] = (False, True),
               mission: dict | None = None) -> FakeWorld:
    services, _ = fake_services(motion=motion, clear=clear)
    world = FakeWorld(services, world=TWO_PARTS)
    if mission is not None:
        world.ctx.mission = parse_mission_file(mission)
    return world


def run(world: FakeWorld, tmp_path: pathlib.Path) -> MissionResult:
    return run_mission("maintenance", world.ctx, runs_root=tmp_path, scenario="fake",
                       before_tick=world.step, period_s=0.0, stall_timeout_s=None,
                       max_ticks=40000)


def trace(result: MissionResult) -> list[dict]:
    return [json.loads(x) for x in (result.record / "trace.jsonl").read_text().splitlines()]


def finished(lines: list[dict], name: str, to: str = "SUCCESS") -> list[int]:
    return [x["tick"] for x in lines if "tick" in x and x["to"] == to
            and x["path"].rsplit("/", 1)[-1] == name]


def bb(key: keys.Key) -> object:
    return py_trees.blackboard.Blackboard.storage.get(key.name)


def test_two_parts_are_taken_in_turn_each_as_the_target_and_reported(tmp_path):
    motion = TargetLog()
    world = world_with(motion)  # the first part blocked, then clear; the second clear
    result = run(world, tmp_path)
    assert result.outcome == "success", result.reason
    parts = result.extra["parts"]
    assert [(p["index"], p["name"], p["outcome"]) for p in parts] == \
        [(0, "bolt", "success"), (1, "module", "success")]
    assert json.loads((result.record / "result.json").read_text())["parts"] == parts
    # each part's target grasp was planned with that part as the scene's target
    assert motion.seen[0] == (0.53, 0.0, 0.36) and motion.seen[-1] == tuple(PART_2)
    lines = trace(result)
    # the first part is let go of (and its arm home) before the second begins, which looks
    # at the wire again
    assert finished(lines, "Let go of bolt")[0] <= finished(lines, "Begin module")[0]
    let_go = [x["message"] for x in lines if x.get("kind") == "LetGoOfPart"
              and x["to"] == "SUCCESS"]
    assert len(let_go) == 2 and all(m.startswith("let go at") for m in let_go), let_go
    looks = finished(lines, "Estimate wire")
    assert any(t > finished(lines, "Begin module")[0] for t in looks)
    # the second part's own clear-path check, and its target arm by its side (y < 0: right,
    # the arm that moved the wire for the first part)
    assert finished(lines, "Already clear?")
    assert bb(keys.EXTRACTED).side == "right"
    # ... which, holding the second part, is not parked as "the wire arm": the second part
    # had no wire grasp; its only move home is the one after letting go of the part
    after_grasp = motion.calls[len(motion.calls) - 1 - motion.calls[::-1].index(
        "right:target_grasp skip=0"):]
    assert after_grasp.count("right:home") == 1, after_grasp
    closes = [(s, f) for s in ("left", "right") for kind, f in world.arms[s].sent
              if kind == "close" and f == world.ctx.params.target_force_N]
    assert len(closes) == 2  # one target grasp per part
    # where each part was let go: out of its socket along its axis (-x); the first is an
    # obstacle of the second part's world there
    where = bb(keys.LET_GO).as_mapping()
    assert set(where) == {0, 1} and where[0][0] < 0.53 - 0.1
    # both arms home and empty-handed at the end
    assert all(np.allclose(world.arms[s].q, 0.0) for s in ("left", "right"))
    assert not any(world.arms[s].holding for s in ("left", "right"))


def test_a_part_that_fails_is_reported_and_the_next_still_tried(tmp_path):
    motion = TargetLog(no_grasp=((0.53, 0.0, 0.36),))  # the first part cannot be grasped
    world = world_with(motion)
    result = run(world, tmp_path)
    parts = result.extra["parts"]
    assert [p["outcome"] for p in parts] == ["aborted", "success"], parts
    assert "Grasp target" in parts[0]["reason"] or "target grasp" in parts[0]["reason"], parts
    assert parts[1]["reason"] == ""
    # the mission as a whole: not every part taken, the rig safe
    assert result.outcome == "aborted"
    assert "1 of 2 parts taken: bolt aborted" in result.reason
    assert motion.seen[-1] == tuple(PART_2)
    assert all(np.allclose(world.arms[s].q, 0.0) for s in ("left", "right"))


def test_the_mission_file_says_which_parts_in_which_order_and_along_which_axis(tmp_path):
    motion = TargetLog()
    world = world_with(motion, clear=(True,), mission={"parts": [
        {"part": "module", "grasp_axis": [2.0, 0.0, 0.0]}]})
    result = run(world, tmp_path)
    assert result.outcome == "success", result.reason
    assert [(p["name"], p["outcome"]) for p in result.extra["parts"]] == [("module", "success")]
    assert set(motion.seen) == {tuple(PART_2)}  # the bolt was never the target


def test_a_mission_file_naming_no_part_of_the_world_is_bad_input(tmp_path):
    world = world_with(TargetLog(), mission={"parts": [{"part": "nut"}]})
    with pytest.raises(InputError) as err:
        run(world, tmp_path)
    assert err.value.field == "mission.parts[0].part"
    assert "bolt, module" in str(err.value)


def test_a_rig_left_unsafe_after_a_part_stops_the_mission(tmp_path):
    # nothing can go home: the first part's abort leaves its arms out, so the second part is
    # never tried
    motion = TargetLog(no_grasp=((0.53, 0.0, 0.36),), infeasible={"left:home", "right:home"})
    world = world_with(motion)
    result = run(world, tmp_path)
    parts = result.extra["parts"]
    assert [p["outcome"] for p in parts] == ["failed", "not tried"], parts
    assert "rig not safe" in parts[0]["reason"]
    assert result.outcome == "failed"
    assert tuple(PART_2) not in motion.seen


def test_every_behaviour_of_the_maintenance_tree_has_a_unique_path():
    from executive.runtime.record import behaviour_path
    from trees import registry

    root = registry.build("maintenance", FakeWorld(world=TWO_PARTS).ctx)
    paths = [behaviour_path(n) for n in root.iterate()]
    assert len(paths) == len(set(paths))
    assert sum(1 for n in root.iterate() if n.name == "Extract target") == 2  # one per part
