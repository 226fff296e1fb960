"""Scenarios: where the wire's ends sit on the tracks, how slack it is, where the target is.

Two steps, in two modules:
1. parse a SPEC (`devices.rig.scenario_spec.parse_scenario_spec`, no MuJoCo): a JSON file (keys
   `seed`, `thickness`, `layout`, optionally every explicit field of `scenario_to_dict`) or
   `seed=7,thickness=0.25in,layout=vertical` -> a `SeededSpec` or an explicit `Scenario`;
2. draw a seeded one (`devices.rig.scenario_gen.generate(seed, thickness_m, layout)`, MuJoCo):
   from the seed alone (numpy PCG64), keeping only draws where the settled wire obstructs the
   target's extraction path without resting on the target.

This module joins them (`scenario_from_spec`, `parse_spec`, `scenario_from_dict`) and keeps every
name callers import from it. Importing it imports MuJoCo; import `devices.rig.scenario_spec` to
parse or validate a SPEC without it.
"""

from __future__ import annotations

from typing import Any

from devices.rig.scenario_gen import (
    GLAND_TILT,
    MAX_ATTEMPTS,
    SLACK_RANGE,
    ScenarioError,
    generate,
)
from devices.rig.scenario_spec import (
    EXPLICIT_KEYS,
    LAYOUTS,
    OPTIONAL_KEYS,
    SPEC_KEYS,
    THICKNESS_RANGE_M,
    Layout,
    Scenario,
    ScenarioSpec,
    SeededSpec,
    parse_scenario_spec,
    scenario_spec_from_dict,
    scenario_to_dict,
)

__all__ = ["EXPLICIT_KEYS", "GLAND_TILT", "LAYOUTS", "MAX_ATTEMPTS", "OPTIONAL_KEYS", "SLACK_RANGE",
           "SPEC_KEYS", "THICKNESS_RANGE_M", "Layout", "Scenario", "ScenarioError", "ScenarioSpec",
           "SeededSpec", "generate", "parse_scenario_spec", "parse_spec", "scenario_from_dict",
           "scenario_from_spec", "scenario_spec_from_dict", "scenario_to_dict"]


def scenario_from_spec(spec: ScenarioSpec) -> Scenario:
    """The scenario a parsed SPEC names: itself when explicit, else drawn (`generate`, MuJoCo;
    raises ScenarioError when no draw obstructs)."""
    if isinstance(spec, Scenario):
        return spec
    return generate(spec.seed, spec.thickness_m, spec.layout, sensing=spec.sensing,
                    slack_range=spec.slack_range, targets=spec.targets)


def parse_spec(spec: str) -> Scenario:
    """A JSON scenario file path, or comma-separated key=value pairs; raises InputError.
    Parses (`parse_scenario_spec`), then draws a seeded SPEC (`generate`)."""
    return scenario_from_spec(parse_scenario_spec(spec))


def scenario_from_dict(obj: Any) -> Scenario:
    """`scenario_spec_from_dict`, then draws a seeded one (`generate`)."""
    return scenario_from_spec(scenario_spec_from_dict(obj))
