"""Issue 22, "Small input holes" in the scenario SPEC parser: an empty SPEC, a key given twice, a
seed past 32 bits and a scene / world / MuJoCo file passed as a scenario are refused with one
line naming the field, the value and what is accepted (`parse_scenario_spec`, so every command
that takes `--scenario` refuses them); the defaults and every valid SPEC parse as before."""

from __future__ import annotations

import json
import pathlib
import subprocess
import sys

import pytest

from devices.rig.scenario_spec import (
    SEED_MAX,
    Scenario,
    SeededSpec,
    parse_scenario_spec,
    scenario_to_dict,
)
from models.errors import InputError
from models.units import INCH_M

REPO = pathlib.Path(__file__).resolve().parents[3]
SCENES = sorted((REPO / "examples" / "scenes").glob("*.json"))
EXPLICIT = Scenario(1, 0.00635, "horizontal", (0.5, 0.1, 0.5), (0.5, -0.1, 0.5), 0.1,
                    (-1.0, 0.0, 0.0), (0.5, 0.0, 0.4))


def refusal(spec: str) -> InputError:
    with pytest.raises(InputError) as info:
        parse_scenario_spec(spec)
    assert "\n" not in str(info.value)
    return info.value


# 1. the empty SPEC: it ran seed 0 while the record said ""

@pytest.mark.parametrize("spec", ["", " ", ",", " , ,"])
def test_an_empty_spec_is_refused(spec: str) -> None:
    err = refusal(spec)
    assert err.field == "scenario" and err.value == spec
    assert str(err).startswith(f"scenario: got {spec!r}; accepted: a non-empty SPEC: ")
    assert "seed=N" in err.accepted and "scenario JSON file" in err.accepted


def test_the_defaults_are_not_empty_and_parse() -> None:
    from devices.server.process import DEFAULT_SCENARIO as SIM_DEFAULT
    from executive.cli.mission import DEFAULT_SCENARIO as MISSION_DEFAULT

    assert parse_scenario_spec(MISSION_DEFAULT) == SeededSpec(9, 0.375 * INCH_M, "horizontal")
    assert parse_scenario_spec(SIM_DEFAULT) == SeededSpec(0, 0.375 * INCH_M, "horizontal")
    # a SPEC naming one key keeps the others' defaults, as before
    assert parse_scenario_spec("seed=0") == SeededSpec(0, 0.375 * INCH_M, "horizontal")


# 2. a key given twice: the last value won silently

@pytest.mark.parametrize(("spec", "field", "value", "first"), [
    ("seed=3,seed=4", "scenario.seed", "4", "3"),
    ("seed=3, seed = 3", "scenario.seed", "3", "3"),  # the same value twice too: once each
    ("seed=1,layout=vertical,thickness=0.25in,layout=horizontal", "scenario.layout",
     "horizontal", "vertical"),
    ("thickness=0.25in,thickness=0.5in", "scenario.thickness", "0.5in", "0.25in"),
    ("sensing=ideal,sensing=realistic", "scenario.sensing", "realistic", "ideal"),
    ("slack=0.1-0.2,slack=0.15-0.35", "scenario.slack", "0.15-0.35", "0.1-0.2"),
])
def test_a_repeated_key_is_refused(spec: str, field: str, value: str, first: str) -> None:
    err = refusal(spec)
    assert err.field == field and err.value == value
    assert str(err) == (f"{field}: got {value!r}; accepted: each key once "
                        f"({field.removeprefix('scenario.')} is already {first!r})")


# 3. seeds outside 0 .. 2**32-1

def test_the_seed_range() -> None:
    assert SEED_MAX == 4294967295
    assert parse_scenario_spec("seed=0").seed == 0
    assert parse_scenario_spec("seed=4294967295").seed == 4294967295


@pytest.mark.parametrize("seed", ["99999999999999999999999", "4294967296"])
def test_a_seed_past_32_bits_is_refused(seed: str) -> None:
    err = refusal(f"seed={seed},thickness=0.25in")
    assert err.field == "scenario.seed" and err.value == seed
    assert str(err) == f"scenario.seed: got {seed!r}; accepted: an integer in 0 .. 4294967295"


@pytest.mark.parametrize("seed", [2**32, 2**70, 4294967296.0, 1e20])
@pytest.mark.parametrize("explicit", [False, True])
def test_a_seed_past_32_bits_in_a_json_file_is_refused(tmp_path: pathlib.Path, seed: float,
                                                       explicit: bool) -> None:
    base = scenario_to_dict(EXPLICIT) if explicit else {"seed": 1, "layout": "vertical"}
    path = tmp_path / "scenario.json"
    path.write_text(json.dumps({**base, "seed": seed}))
    err = refusal(str(path))
    assert err.field == "scenario.seed" and err.value == seed
    assert err.accepted == "an integer in 0 .. 4294967295"
    path.write_text(json.dumps({**base, "seed": SEED_MAX}))
    assert parse_scenario_spec(str(path)).seed == SEED_MAX


# 4. a scene, world or MuJoCo file passed as a scenario ("scenario.units: got 'm'" before)

@pytest.mark.parametrize("scene", SCENES, ids=lambda p: p.name)
def test_a_scene_file_is_named_as_one(scene: pathlib.Path) -> None:
    assert json.loads(scene.read_text())["units"] == "m"  # what made the old error
    err = refusal(str(scene))
    assert err.field == "scenario" and err.value == str(scene)
    assert err.accepted.startswith("a scenario, not a scene file (a planning scene: pass it to "
                                   "`wireclear plan SCENE`")
    assert "seed=N,thickness=...,layout=... or a scenario JSON file" in err.accepted
    assert "units" not in str(err)


def test_a_world_file_is_named_as_one(tmp_path: pathlib.Path) -> None:
    from devices.rig.world_model import world_model_dict

    path = tmp_path / "world.json"  # what `wireclear sim --export-world` writes
    path.write_text(json.dumps(world_model_dict(EXPLICIT)))
    err = refusal(str(path))
    assert err.field == "scenario" and err.value == str(path)
    assert err.accepted.startswith("a scenario, not a world file (docs/world-model.md: pass it "
                                   "as --world FILE)")


def test_a_scenario_with_an_unknown_key_is_still_one(tmp_path: pathlib.Path) -> None:
    path = tmp_path / "scenario.json"
    path.write_text(json.dumps({"seed": 1, "units": "m"}))
    err = refusal(str(path))
    assert err.field == "scenario.units" and err.value == "m"


@pytest.mark.parametrize("name", ["scene.xml", "SCENE.XML"])
def test_an_xml_file_is_named_as_a_mujoco_scene(tmp_path: pathlib.Path, name: str) -> None:
    path = tmp_path / name
    path.write_text("<mujoco model='rig'><worldbody/></mujoco>\n")
    for spec in (str(path), str(tmp_path / "missing.xml")):
        err = refusal(spec)
        assert err.field == "scenario" and err.value == spec
        assert err.accepted.startswith("a scenario, not a MuJoCo scene file (.xml")


def test_xml_content_under_another_name_is_named_too(tmp_path: pathlib.Path) -> None:
    path = tmp_path / "rig.mjcf"
    path.write_text("\n  <mujoco model='rig'/>")
    err = refusal(str(path))
    assert err.field == "scenario" and err.value == str(path)
    assert err.accepted.startswith("a scenario, not a MuJoCo scene file (XML")
    path.write_text("{\"seed\": 1,")  # not XML: the JSON error as before
    assert "valid JSON" in refusal(str(path)).accepted


# every command gets it: the CLI prints one line and exits 2, before any sim starts

def wireclear(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "executive.cli.main", *args], cwd=REPO,
                          capture_output=True, text=True, timeout=120)


@pytest.mark.parametrize(("args", "words"), [
    (("mission", "run", "--scenario", ""), "error: scenario: got ''; accepted: a non-empty SPEC"),
    (("mission", "run", "--scenario", "seed=3,seed=4"),
     "error: scenario.seed: got '4'; accepted: each key once (seed is already '3')"),
    (("mission", "run", "--scenario", "examples/scenes/horizontal_blocking.json"),
     "error: scenario: got 'examples/scenes/horizontal_blocking.json'; accepted: a scenario, "
     "not a scene file"),
    (("calibrate", "--scenario", ""), "error: scenario: got ''; accepted: a non-empty SPEC"),
])
def test_the_cli_exits_2_with_one_line(tmp_path: pathlib.Path, args: tuple[str, ...],
                                      words: str) -> None:
    # a mission that ran anyway (the bug) writes its record under tmp_path, not the repo's runs/
    proc = wireclear(*args, *(("--runs", str(tmp_path)) if args[0] == "mission" else ()))
    assert proc.returncode == 2, (proc.stdout, proc.stderr)
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(words), proc.stderr
    assert proc.stdout == ""
