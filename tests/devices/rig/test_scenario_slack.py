"""The SPEC key `slack=LO-HI`: parsed and validated without MuJoCo, carried through every name
and file a scenario has, and drawn in place of SLACK_RANGE on the same stream, so a seed without
the key keeps exactly its geometry and one with it keeps every draw but the slack."""

from __future__ import annotations

import dataclasses
import os

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np
import pytest

from devices.rig import scenario_spec as SS
from devices.rig.scenario_spec import (
    SLACK_RANGE,
    Scenario,
    SeededSpec,
    parse_scenario_spec,
    parse_slack_range,
    scenario_spec_from_dict,
    scenario_to_dict,
    slack_range_name,
)
from models.errors import InputError
from models.units import INCH_M

EXPLICIT = Scenario(3, 0.009525, "horizontal", (0.44, 0.2, 0.42), (0.44, -0.2, 0.38), 0.12,
                    (-0.5, 0.0, -0.8), (0.48, 0.0, 0.35))


def test_a_spec_without_the_key_parses_as_before() -> None:
    spec = parse_scenario_spec("seed=3,thickness=0.25in,layout=vertical")
    assert spec == SeededSpec(3, 0.25 * INCH_M, "vertical")
    assert spec.slack_range is None


def test_the_key_gives_the_range() -> None:
    spec = parse_scenario_spec("seed=3,thickness=0.25in,layout=vertical,slack=0.15-0.35")
    assert spec == SeededSpec(3, 0.25 * INCH_M, "vertical", slack_range=(0.15, 0.35))
    # a JSON file says the same with a string; a number stays the explicit field
    assert scenario_spec_from_dict({"seed": 3, "thickness": "0.25in", "layout": "vertical",
                                    "slack": "0.15-0.35"}) == spec


@pytest.mark.parametrize("value", ["0.35-0.15", "0.2-0.2", "0-0.3", "0.1-1", "0.1-1.5",
                                   "0.1", "0.1-", "-0.3", "a-b", "0.1-0.2-0.3", "nan-0.3",
                                   "0.1-inf", "", "0.15 to 0.35"])
def test_a_bad_range_is_one_line_naming_field_value_and_what_is_accepted(value: str) -> None:
    with pytest.raises(InputError) as err:
        parse_scenario_spec(f"seed=3,thickness=0.25in,layout=vertical,slack={value}")
    assert err.value.field == "scenario.slack"
    text = str(err.value)
    assert "\n" not in text and repr(value.strip()) in text
    assert "0 < LO < HI < 1" in text and "0.15-0.35" in text


def test_ranges_from_code_are_checked_too() -> None:
    assert parse_slack_range((0.1, 0.3)) == (0.1, 0.3)
    for bad in ((0.3, 0.1), (0.1,), (True, 0.5), "0.1-0.3-", None, 0.2):
        with pytest.raises(InputError):
            parse_slack_range(bad)
    with pytest.raises(InputError) as err:
        parse_slack_range("0.4-0.2", "slack")  # the CLI's own field name
    assert err.value.field == "slack"


def test_the_name_round_trips() -> None:
    for rng in ((0.15, 0.35), (0.06, 0.22), (1e-5, 0.1234567891234)):
        name = slack_range_name(rng)
        assert "e" not in name and parse_slack_range(name) == rng
    assert slack_range_name((0.15, 0.35)) == "0.15-0.35"
    loose = dataclasses.replace(EXPLICIT, slack_range=(0.15, 0.35))
    assert loose.name.endswith(",sensing=realistic,slack=0.15-0.35")
    assert EXPLICIT.name.endswith(",sensing=realistic")  # without the key: as it always was
    again = parse_scenario_spec(loose.name)
    assert isinstance(again, SeededSpec)
    assert (again.seed, again.layout, again.sensing, again.slack_range) == \
        (3, "horizontal", "realistic", (0.15, 0.35))


def test_the_scenario_file_keeps_its_range_and_an_old_one_is_unchanged() -> None:
    loose = dataclasses.replace(EXPLICIT, slack_range=(0.15, 0.35))
    d = scenario_to_dict(loose)
    assert d["slack"] == 0.12 and d["slack_range"] == "0.15-0.35"
    assert scenario_spec_from_dict(d) == loose
    assert "slack_range" not in scenario_to_dict(EXPLICIT)
    assert scenario_spec_from_dict(scenario_to_dict(EXPLICIT)) == EXPLICIT


def test_a_range_with_explicit_fields_is_refused() -> None:
    d = scenario_to_dict(EXPLICIT)
    with pytest.raises(InputError) as err:
        scenario_spec_from_dict({**d, "slack": "0.15-0.35"})
    assert err.value.field == "scenario.slack"
    with pytest.raises(InputError) as err:
        scenario_spec_from_dict({**d, "slack_range": "0.4-0.1"})
    assert err.value.field == "scenario.slack_range"
    with pytest.raises(InputError) as err:  # a seeded SPEC says slack=LO-HI
        scenario_spec_from_dict({"seed": 1, "slack_range": "0.1-0.3"})
    assert err.value.field == "scenario.slack_range"


def test_the_default_range_lives_with_the_parser() -> None:
    from devices.rig import scenario, scenario_gen

    assert scenario_gen.SLACK_RANGE is SS.SLACK_RANGE is scenario.SLACK_RANGE
    assert SLACK_RANGE == (0.06, 0.22)


def test_another_range_draws_the_same_stream() -> None:
    """_draw_wire with another range: every draw but the slack the same, the stream left at
    the same state, and the slack the same unit draw scaled to the range."""
    from devices.rig.scenario_gen import _draw_wire

    for seed in range(6):
        for layout in ("horizontal", "vertical"):
            r0, r1 = np.random.default_rng(seed), np.random.default_rng(seed)
            a0, b0, s0, bulge0, ea0, eb0 = _draw_wire(r0, layout)
            a1, b1, s1, bulge1, ea1, eb1 = _draw_wire(r1, layout, (0.15, 0.35))
            assert (a0, b0, bulge0, ea0, eb0) == (a1, b1, bulge1, ea1, eb1)
            assert r0.bit_generator.state == r1.bit_generator.state
            u = (s0 - SLACK_RANGE[0]) / (SLACK_RANGE[1] - SLACK_RANGE[0])
            assert s1 == pytest.approx(0.15 + 0.2 * u, rel=1e-12)
            assert 0.15 <= s1 < 0.35


PIN_SPECS = ("seed=3,thickness=0.25in,layout=vertical", "seed=4,thickness=0.5in,layout=horizontal",
             "seed=1,thickness=0.25in,layout=horizontal")


@pytest.mark.sim
@pytest.mark.parametrize("spec", PIN_SPECS)
def test_seeds_keep_their_geometry(spec: str) -> None:
    """Without the key the pinned scenario exactly; with the default range named, the same
    geometry (only the recorded range differs); with a looser range, the same glands and
    bow (these seeds' first draft obstructs either way) and a longer wire."""
    from devices.rig.scenario import parse_spec
    from tests.devices.rig.test_rig_scenario_pins import PINNED

    pinned = PINNED[spec]
    assert parse_spec(spec) == pinned
    named = parse_spec(spec + ",slack=0.06-0.22")
    assert named == dataclasses.replace(pinned, slack_range=(0.06, 0.22))
    loose = parse_spec(spec + ",slack=0.15-0.35")
    assert loose.slack_range == (0.15, 0.35) and 0.15 <= loose.slack < 0.35
    assert loose.name == pinned.name + ",slack=0.15-0.35"
    assert pinned.attempts == loose.attempts == 1
    assert (loose.end_a_m, loose.end_b_m, loose.bulge_dir, loose.exit_a_dir, loose.exit_b_dir) \
        == (pinned.end_a_m, pinned.end_b_m, pinned.bulge_dir, pinned.exit_a_dir,
            pinned.exit_b_dir)
    assert loose.wire_length_m > pinned.wire_length_m
    assert parse_spec(loose.name) == loose  # the name re-draws it
