"""Scene file validation: every bad input is an InputError naming the field and what is accepted."""

from __future__ import annotations

import copy
import json
import math
import pathlib

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from models.errors import InputError
from models.geometry.scene import Box, Sphere, load_scene, parse_scene, scene_to_dict
from tests.paths import EXAMPLE_SCENES as EXAMPLES


def good() -> dict:
    return json.loads((EXAMPLES / "horizontal_blocking.json").read_text())


def test_examples_parse_and_round_trip() -> None:
    for path in sorted(EXAMPLES.glob("*.json")):
        scene = load_scene(path)
        assert scene.wire is not None and scene.wire.nodes_m.shape == (20, 3)
        again = parse_scene(scene_to_dict(scene))
        np.testing.assert_allclose(again.wire.nodes_m, scene.wire.nodes_m, atol=0)
        np.testing.assert_allclose(again.target.quat_wxyz, scene.target.quat_wxyz, atol=1e-15)


def test_grasp_axis_points_out_of_the_panel_toward_the_robots() -> None:
    for path in sorted(EXAMPLES.glob("*.json")):
        scene = load_scene(path)
        np.testing.assert_allclose(scene.target.grasp_axis_world, [-1, 0, 0], atol=1e-12)
        # the target sits on the panel face (x = 0.508 m)
        back = scene.target.position_m[0] + scene.target.size_m[0] / 2
        assert back == pytest.approx(0.508, abs=1e-9)
        assert scene.panel.center_m[0] - scene.panel.size_m[0] / 2 == pytest.approx(0.508, abs=1e-5)


def test_inches_are_converted_to_metres() -> None:
    obj = good()
    obj["units"] = "in"
    scene = parse_scene(obj)
    metres = parse_scene(good())
    np.testing.assert_allclose(scene.wire.nodes_m, metres.wire.nodes_m * 0.0254, rtol=1e-12)
    assert scene.wire.radius_m == pytest.approx(metres.wire.radius_m * 0.0254)
    assert scene.end_effector.width_m == pytest.approx(0.12 * 0.0254)
    # unit-free quantities are unchanged
    np.testing.assert_allclose(scene.target.grasp_axis_local, metres.target.grasp_axis_local)


def test_obstacles_of_both_kinds() -> None:
    obj = good()
    obj["obstacles"] = [
        {"name": "b", "type": "box", "center": [0.4, 0, 0.2], "size": [0.1, 0.1, 0.1]},
        {"name": "s", "type": "sphere", "center": [0.4, 0.1, 0.2], "radius": 0.02},
    ]
    scene = parse_scene(obj)
    assert isinstance(scene.obstacles[0], Box) and isinstance(scene.obstacles[1], Sphere)
    assert scene.obstacles[1].radius_m == 0.02


def test_nearly_unit_quaternion_is_normalised_and_grasp_axis_too() -> None:
    obj = good()
    obj["target"]["quat_wxyz"] = [0.0, 0.0, 0.0, 1.0005]
    obj["target"]["grasp_axis"] = [3, 0, 0]
    scene = parse_scene(obj)
    assert np.linalg.norm(scene.target.quat_wxyz) == pytest.approx(1.0, abs=1e-15)
    np.testing.assert_allclose(scene.target.grasp_axis_local, [1, 0, 0])


def test_arrays_are_read_only() -> None:
    scene = parse_scene(good())
    with pytest.raises(ValueError):
        scene.wire.nodes_m[0, 0] = 1.0


def _mutate(path: str, value: object) -> dict:
    obj = good()
    keys = path.split(".")
    here = obj
    for k in keys[:-1]:
        here = here[int(k)] if isinstance(here, list) else here[k]
    last = keys[-1]
    if value is _DELETE:
        del here[last]
    elif isinstance(here, list):
        here[int(last)] = value
    else:
        here[last] = value
    return obj


_DELETE = object()

BAD_CASES = [
    # (path to change, new value, field named in the message, words of what is accepted)
    ("target.position", _DELETE, "target.position", "required"),
    ("wire", _DELETE, None, None),  # allowed by the schema (world model); planning rejects it
    ("target.position", [0.4, float("nan"), 0.4], "target.position[1]", "finite"),
    ("target.size", [0.06, math.inf, 0.06], "target.size[1]", "finite"),
    ("wire.nodes", [[0.4, 0, 0.4], [0.4, 0.1, 0.4]], "wire.nodes", "at least 3"),
    ("target.grasp_axis", [0, 0, 0], "target.grasp_axis", "non-zero"),
    ("units", "furlong", "units", '"m" or "in"'),
    ("version", 2, "version", "1"),
    ("target.quat_wxyz", [1, 1, 0, 0], "target.quat_wxyz", "unit quaternion"),
    ("target.quat_wxyz", [0, 0, 0, 0], "target.quat_wxyz", "unit quaternion"),
    ("target.size", [0.06, -0.01, 0.06], "target.size", "positive"),
    ("wire.radius", 0, "wire.radius", "positive"),
    ("wire.radius", "thick", "wire.radius", "finite number"),
    ("wire.radius", True, "wire.radius", "finite number"),
    ("end_effector.width", -0.1, "end_effector.width", "positive"),
    ("panel.size", [0.02, 0.9], "panel.size", "list of 3"),
    ("target.position", "here", "target.position", "list of 3"),
    ("obstacles", {"name": "x"}, "obstacles", "list"),
    ("obstacles.0.type", "cylinder", "obstacles[0].type", '"box" or "sphere"'),
    ("obstacles.0.name", "panel", "obstacles[0].name", "unique"),
    ("obstacles.0.size", [0.1, 0, 0.1], "obstacles[0].size", "positive"),
    ("target.colour", "orange", "target.colour", "valid keys here: position, quat_wxyz"),
    ("extra", 1, "extra", "valid keys here: version, units, panel"),
    ("floor.z", None, "floor.z", "finite number"),
    ("wire.nodes.3", [0.1, 0.2], "wire.nodes[3]", "list of 3"),
    ("end_effector", [0.1, 0.05], "end_effector", "width, height"),
]


@pytest.mark.parametrize(("path", "value", "field", "accepted"), BAD_CASES)
def test_bad_input_names_the_field(path: str, value: object, field: str | None,
                                   accepted: str | None) -> None:
    obj = _mutate(path, value)
    if field is None:
        assert parse_scene(obj).wire is None
        return
    with pytest.raises(InputError) as err:
        parse_scene(obj)
    assert err.value.field == field
    message = str(err.value)
    assert message.startswith(f"{field}: got ")
    assert accepted in message
    assert "\n" not in message


def test_duplicate_node_is_a_zero_length_segment() -> None:
    obj = good()
    obj["wire"]["nodes"][5] = copy.copy(obj["wire"]["nodes"][4])
    with pytest.raises(InputError) as err:
        parse_scene(obj)
    assert err.value.field == "wire.nodes[5]"
    assert "zero-length" in str(err.value)


def test_not_an_object() -> None:
    with pytest.raises(InputError) as err:
        parse_scene([1, 2, 3])
    assert err.value.field == "scene"


def test_missing_file_and_bad_json(tmp_path: pathlib.Path) -> None:
    with pytest.raises(InputError) as err:
        load_scene(tmp_path / "nope.json")
    assert "readable JSON file" in str(err.value)
    bad = tmp_path / "bad.json"
    bad.write_text('{"version": 1,,}')
    with pytest.raises(InputError) as err:
        load_scene(bad)
    assert "line 1 column" in str(err.value)


finite = st.floats(-2.0, 2.0, allow_nan=False, allow_infinity=False)
positive = st.floats(0.001, 1.0)
vec3 = st.lists(finite, min_size=3, max_size=3)
size3 = st.lists(positive, min_size=3, max_size=3)


@st.composite
def scenes(draw: st.DrawFn) -> dict:
    q = np.array(draw(st.lists(st.floats(-1, 1), min_size=4, max_size=4)))
    if np.linalg.norm(q) < 1e-3:
        q = np.array([1.0, 0, 0, 0])
    q = (q / np.linalg.norm(q)).tolist()
    n_obs = draw(st.integers(0, 3))
    obstacles = []
    for i in range(n_obs):
        if draw(st.booleans()):
            obstacles.append({"name": f"b{i}", "type": "box", "center": draw(vec3),
                              "size": draw(size3)})
        else:
            obstacles.append({"name": f"s{i}", "type": "sphere", "center": draw(vec3),
                              "radius": draw(positive)})
    n = draw(st.integers(3, 25))
    base = np.array(draw(vec3))
    steps = np.array(draw(st.lists(st.lists(st.floats(0.01, 0.1), min_size=3, max_size=3),
                                   min_size=n - 1, max_size=n - 1)))
    nodes = np.vstack([base, base + np.cumsum(steps, axis=0)]).tolist()
    axis = draw(vec3)
    if np.linalg.norm(axis) < 1e-3:
        axis = [1.0, 0.0, 0.0]
    return {"version": 1, "units": draw(st.sampled_from(["m", "in"])),
            "panel": {"center": draw(vec3), "size": draw(size3)},
            "floor": {"z": draw(finite)}, "obstacles": obstacles,
            "target": {"position": draw(vec3), "quat_wxyz": q, "size": draw(size3),
                       "grasp_axis": axis},
            "end_effector": {"width": draw(positive), "height": draw(positive)},
            "wire": {"nodes": nodes, "radius": draw(positive)}}


@settings(max_examples=60, deadline=None)
@given(scenes())
def test_round_trip_property(obj: dict) -> None:
    scene = parse_scene(obj)
    again = parse_scene(json.loads(json.dumps(scene_to_dict(scene))))
    scale = 0.0254 if obj["units"] == "in" else 1.0
    np.testing.assert_allclose(again.wire.nodes_m, np.array(obj["wire"]["nodes"]) * scale,
                               rtol=1e-12, atol=1e-15)
    assert again.wire.nodes_m.shape == scene.wire.nodes_m.shape
    np.testing.assert_allclose(again.target.R_world_target @ again.target.R_world_target.T,
                               np.eye(3), atol=1e-12)
    assert np.linalg.norm(again.target.grasp_axis_local) == pytest.approx(1.0, abs=1e-12)
    assert [o.name for o in again.obstacles] == [o["name"] for o in obj["obstacles"]]
    assert again.end_effector.width_m == pytest.approx(obj["end_effector"]["width"] * scale)
