"""A world file with several parts (`targets`) and the mission file that says which to take:
parsed and validated with one-line errors naming the field, the first part still `target`, the
others obstacles, and a part's own view of the world (`WorldModel.for_part`)."""

from __future__ import annotations

import copy
import json
import pathlib

import numpy as np
import pytest

from models.errors import InputError
from models.geometry.world import load_world_model, parse_world_model
from models.mission_file import (
    Part,
    PartRequest,
    load_mission_file,
    parse_mission_file,
    resolve_parts,
)
from tests.fakes import WORLD

SECOND = {"position": [0.53, 0.12, 0.46], "quat_wxyz": [0.0, 0.0, 0.0, 1.0],
          "size": [0.04, 0.04, 0.04], "grasp_axis": [2.0, 0.0, 0.0]}


def two_parts(**first: object) -> dict:
    obj = copy.deepcopy(WORLD)
    obj["targets"] = [{**WORLD["target"], **first}, dict(SECOND)]
    return obj


def test_a_world_file_without_targets_has_its_one_part() -> None:
    world = parse_world_model(WORLD)
    assert world.target_names == ("part_1",) and len(world.targets) == 1
    assert world.targets[0] is world.target and world.part == 0
    assert not any(ob.name.startswith("part:") for ob in world.scene.obstacles)


def test_every_part_is_listed_the_first_is_the_target_the_others_obstacles() -> None:
    world = parse_world_model(two_parts(name="bolt"))
    assert world.target_names == ("bolt", "part_2")
    assert np.allclose(world.target.position_m, WORLD["target"]["position"])
    assert np.allclose(world.targets[1].grasp_axis_local, [1.0, 0.0, 0.0])  # normalised
    others = [ob for ob in world.scene.obstacles if ob.name.startswith("part:")]
    assert [ob.name for ob in others] == ["part:part_2"]
    assert np.allclose(others[0].center_m, SECOND["position"])
    # `targets` alone says the same: its first part is the target
    alone = copy.deepcopy(two_parts())
    del alone["target"]
    again = parse_world_model(alone)
    assert np.allclose(again.target.position_m, world.target.position_m)
    assert again.target_names == ("part_1", "part_2")


def test_a_part_s_view_has_it_as_the_target_and_the_others_where_they_are() -> None:
    world = parse_world_model(two_parts())
    view = world.for_part(1)
    assert view.part == 1 and view.target_name == "part_2"
    assert np.allclose(view.target_position_m, SECOND["position"])
    assert np.allclose(view.grasp_axis_world, [-1.0, 0.0, 0.0])  # rotated 180 deg about z
    obstacles = {ob.name: ob for ob in view.scene.obstacles}
    assert "part:part_2" not in obstacles
    assert np.allclose(obstacles["part:part_1"].center_m, WORLD["target"]["position"])
    out = world.for_part(1, grasp_axis_local=[0.0, 0.0, 3.0], let_go={0: [0.3, 0.0, 0.36]})
    assert np.allclose(out.target.grasp_axis_local, [0.0, 0.0, 1.0])
    moved = {ob.name: ob for ob in out.scene.obstacles}["part:part_1"]
    assert np.allclose(moved.center_m, [0.3, 0.0, 0.36])
    assert out.targets == world.targets  # the world file's parts, as they are
    assert world.for_part(0).scene.target is world.targets[0]
    for bad in (2, -1, True):
        with pytest.raises(InputError) as err:
            world.for_part(bad)  # type: ignore[arg-type]
        assert err.value.field == "part"
    with pytest.raises(InputError):
        world.for_part(1, grasp_axis_local=[0.0, 0.0, 0.0])


@pytest.mark.parametrize("change, field, words", [
    (lambda o: o.update(targets=[]), "targets", "a list of 1 .."),
    (lambda o: o.update(targets={"a": 1}), "targets", "a list of 1 .."),
    (lambda o: o["targets"][1].update(colour="red"), "targets[1].colour", "no such key"),
    (lambda o: o["targets"][1].pop("size"), "targets[1].size", "required"),
    (lambda o: o["targets"][1].update(grasp_axis=[0, 0, 0]), "targets[1].grasp_axis",
     "non-zero"),
    (lambda o: o["targets"][1].update(name="part_1"), "targets[1].name", "no other part"),
    (lambda o: o["targets"][1].update(name=""), "targets[1].name", "non-empty"),
    (lambda o: o["targets"][0].update(position=[0.5, 0.0, 0.36]), "targets[0]",
     "the same part as `target`"),
    (lambda o: o["obstacles"].append({"name": "part:part_2", "type": "sphere",
                                      "center": [0, 0, 0], "radius": 0.01}),
     "obstacles", "no obstacle named part:"),
])
def test_a_bad_targets_list_is_one_line_naming_the_field(change, field, words) -> None:  # noqa: ANN001
    obj = two_parts()
    change(obj)
    with pytest.raises(InputError) as err:
        parse_world_model(obj)
    assert err.value.field == field
    assert words in str(err.value) and "\n" not in str(err.value)


def test_a_world_file_in_inches_scales_every_part(tmp_path: pathlib.Path) -> None:
    obj = two_parts()
    obj["units"] = "in"
    path = tmp_path / "world.json"
    path.write_text(json.dumps(obj))
    world = load_world_model(path)
    assert np.allclose(world.targets[1].position_m, np.array(SECOND["position"]) * 0.0254)


# ---- the mission file ---------------------------------------------------------------------
def test_a_mission_file_names_parts_by_name_or_index_with_their_axes(tmp_path) -> None:  # noqa: ANN001
    world = parse_world_model(two_parts(name="bolt"))
    path = tmp_path / "mission.json"
    path.write_text(json.dumps({"version": 1, "parts": [
        {"part": "part_2", "grasp_axis": [0, 0, 2]}, {"part": 0}]}))
    mission = load_mission_file(path)
    assert mission.parts == (PartRequest("part_2", (0.0, 0.0, 1.0)), PartRequest(0))
    assert resolve_parts(mission, world) == (Part(1, "part_2", (0.0, 0.0, 1.0)),
                                             Part(0, "bolt"))
    # no mission file: every part, in the world file's order, along its own axis
    assert resolve_parts(None, world) == (Part(0, "bolt"), Part(1, "part_2"))


@pytest.mark.parametrize("obj, field", [
    ([], "mission"),
    ({"parts": []}, "mission.parts"),
    ({"parts": "bolt"}, "mission.parts"),
    ({"version": 2, "parts": [{"part": 0}]}, "mission.version"),
    ({"parts": [{"part": 0}], "speed": 1}, "mission.speed"),
    ({"parts": [{"part": 0, "axis": [1, 0, 0]}]}, "mission.parts[0].axis"),
    ({"parts": [{}]}, "mission.parts[0].part"),
    ({"parts": [{"part": -1}]}, "mission.parts[0].part"),
    ({"parts": [{"part": True}]}, "mission.parts[0].part"),
    ({"parts": [{"part": ""}]}, "mission.parts[0].part"),
    ({"parts": [{"part": 0, "grasp_axis": [0, 0, 0]}]}, "mission.parts[0].grasp_axis"),
    ({"parts": [{"part": 0, "grasp_axis": [1, 0]}]}, "mission.parts[0].grasp_axis"),
])
def test_a_bad_mission_file_is_one_line_naming_the_field(obj: object, field: str) -> None:
    with pytest.raises(InputError) as err:
        parse_mission_file(obj)
    assert err.value.field == field and "\n" not in str(err.value)


@pytest.mark.parametrize("parts, field, words", [
    ([{"part": "nut"}], "mission.parts[0].part", "bolt, part_2"),
    ([{"part": 2}], "mission.parts[0].part", "index 0 .. 1"),
    ([{"part": 0}, {"part": "bolt"}], "mission.parts[1].part", "each part once"),
])
def test_a_mission_file_must_name_parts_of_the_world(parts, field, words) -> None:  # noqa: ANN001
    world = parse_world_model(two_parts(name="bolt"))
    with pytest.raises(InputError) as err:
        resolve_parts(parse_mission_file({"parts": parts}), world)
    assert err.value.field == field and words in str(err.value)


def test_a_missing_or_broken_mission_file_names_the_file(tmp_path: pathlib.Path) -> None:
    with pytest.raises(InputError) as err:
        load_mission_file(tmp_path / "nope.json")
    assert err.value.field == "mission"
    bad = tmp_path / "bad.json"
    bad.write_text("{")
    with pytest.raises(InputError) as err:
        load_mission_file(bad)
    assert err.value.field == "mission" and "valid JSON" in str(err.value)
