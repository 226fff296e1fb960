"""Drawing scenarios: `generate(seed, thickness_m, layout) -> Scenario` (MuJoCo).

The draw uses the seed alone (numpy PCG64) and keeps only draws where the settled wire obstructs
the target's extraction path without resting on the target (`devices.rig.obstruction`); the
settle runs the real rod in MuJoCo (`devices.rig.settle`). At most MAX_ATTEMPTS drafts are
settled, whatever the slack range, then ScenarioError. Parsing a SPEC needs none of this:
`devices.rig.scenario_spec`.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from devices.rig import layout as L
from devices.rig.obstruction import choose_target, obstruction_report
from devices.rig.scenario_spec import (
    DEFAULT_SENSING,
    SLACK_RANGE,
    Layout,
    Scenario,
    SlackRange,
    Vec3,
    parse_slack_range,
)
from devices.rig.settle import settled_rod
from models.errors import WireclearError

MAX_ATTEMPTS = 25
GLAND_TILT = 0.8  # gland axis = normalize(-x + GLAND_TILT * toward the other end)


class ScenarioError(WireclearError):
    """No obstructing scenario could be drawn from this seed."""


def _base_on_track(rng: np.random.Generator, track: L.Track) -> np.ndarray:
    s = rng.uniform(-track.half_length + L.END_MARGIN, track.half_length - L.END_MARGIN)
    p = track.center + s * track.axis
    return np.array([L.TRACK_FACE_X, p[1], p[2]])


def _t3(v: np.ndarray) -> Vec3:
    return (float(v[0]), float(v[1]), float(v[2]))


def _draw_wire(rng: np.random.Generator, layout: Layout, slack_range: SlackRange = SLACK_RANGE,
               ) -> tuple[Vec3, Vec3, float, Vec3, Vec3, Vec3]:
    """Gland bases on the tracks; each gland leans toward the other end (GLAND_TILT). The slack
    is one uniform draw whatever its range, so another range leaves every other draw of the
    stream where it was."""
    tr = L.tracks()
    first, second = ("left", "right") if layout == "horizontal" else ("top", "bottom")
    base_a, base_b = _base_on_track(rng, tr[first]), _base_on_track(rng, tr[second])
    chord = (base_b - base_a) / np.linalg.norm(base_b - base_a)
    out = np.array([-1.0, 0.0, 0.0])
    ea = (out + GLAND_TILT * chord) / np.linalg.norm(out + GLAND_TILT * chord)
    eb = (out - GLAND_TILT * chord) / np.linalg.norm(out - GLAND_TILT * chord)
    a, b = _t3(base_a + L.GLAND_LENGTH * ea), _t3(base_b + L.GLAND_LENGTH * eb)
    slack = float(rng.uniform(*slack_range))
    # bow: mostly sideways (down for horizontal wires), partly out of the panel
    side = np.array([0.0, 0.0, -1.0]) if layout == "horizontal" else \
        np.array([0.0, float(rng.choice([-1.0, 1.0])), 0.0])
    phi = rng.uniform(math.radians(25), math.radians(70))
    bulge = math.cos(phi) * np.array([-1.0, 0.0, 0.0]) + math.sin(phi) * side
    return a, b, slack, _t3(bulge), _t3(ea), _t3(eb)


def generate(seed: int, thickness_m: float, layout: Layout,
             sensing: str = DEFAULT_SENSING, slack_range: SlackRange | None = None) -> Scenario:
    """Draw until the settled wire obstructs the target's path without touching it. `sensing`
    is carried along: it never moves the geometry (devices.rig.sensing draws on its own
    stream). `slack_range` (LO, HI): the slack's draw (None: SLACK_RANGE, as every seed drew
    before there was a choice); kept in the scenario, so its name re-draws it."""
    draw_range = SLACK_RANGE if slack_range is None else parse_slack_range(slack_range)
    rng = np.random.default_rng(seed)
    for attempt in range(1, MAX_ATTEMPTS + 1):
        a, b, slack, bulge, ea, eb = _draw_wire(rng, layout, draw_range)
        draft = Scenario(seed, thickness_m, layout, a, b, slack, bulge,
                         (float(L.cube_home_center()[0]), 0.0, 0.4), exit_a_dir=ea,
                         exit_b_dir=eb, attempts=attempt)
        rod = settled_rod(draft, include_target=False)
        target = choose_target(rng, rod, thickness_m / 2)
        if target is None:
            continue
        candidate = Scenario(seed, thickness_m, layout, a, b, slack, bulge, target,
                             exit_a_dir=ea, exit_b_dir=eb, attempts=attempt)
        rod = settled_rod(candidate, include_target=True)
        if obstruction_report(rod, candidate).ok:
            return dataclasses.replace(candidate, sensing=sensing,
                                       slack_range=None if slack_range is None else draw_range)
    raise ScenarioError(f"scenario seed={seed}: no obstructing draw in {MAX_ATTEMPTS} attempts")

