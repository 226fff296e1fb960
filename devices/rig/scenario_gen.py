"""Drawing scenarios: `generate(seed, thickness_m, layout) -> Scenario` (MuJoCo).

The draw uses the seed alone (numpy PCG64) and keeps only draws where the settled wire obstructs
the target's extraction path without resting on the target (`devices.rig.obstruction`); the
settle runs the real rod in MuJoCo (`devices.rig.settle`). At most MAX_ATTEMPTS drafts are
settled, whatever the slack range, then ScenarioError. With `targets` > 1 the parts after the
first are drawn once the first is found, on their own stream (`devices.rig.extra_targets`), and
the wire settled once more with every part in place must still block the first and rest on
none. Parsing a SPEC needs none of this: `devices.rig.scenario_spec`.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from devices.rig import layout as L
from devices.rig.extra_targets import NoRoom, draw_extra_targets, extra_targets_rng
from devices.rig.obstruction import (
    REST_CLEARANCE_M,
    choose_target,
    cube_clearance,
    obstruction_report,
)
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
EXTRA_ATTEMPTS = 5  # draws of the extra parts checked by a settle before giving up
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
             sensing: str = DEFAULT_SENSING, slack_range: SlackRange | None = None,
             targets: int = 1) -> Scenario:
    """Draw until the settled wire obstructs the target's path without touching it. `sensing`
    is carried along: it never moves the geometry (devices.rig.sensing draws on its own
    stream). `slack_range` (LO, HI): the slack's draw (None: SLACK_RANGE, as every seed drew
    before there was a choice); kept in the scenario, so its name re-draws it. `targets`: the
    parts in the rack; those after the first come from `_with_extra_targets`."""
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
            if targets > 1:
                candidate = _with_extra_targets(candidate, rod, targets)
            return dataclasses.replace(candidate, sensing=sensing,
                                       slack_range=None if slack_range is None else draw_range)
    raise ScenarioError(f"scenario seed={seed}: no obstructing draw in {MAX_ATTEMPTS} attempts")


def _with_extra_targets(scenario: Scenario, rod: np.ndarray, targets: int) -> Scenario:
    """`scenario` (its first part found) with targets - 1 more parts, drawn on their own
    stream against the settled rod, then checked by settling the wire with every part in
    place: it must still block the first part and rest on none (the sim settles it so).
    A draw that fails the check is replaced by the stream's next; the seed's own stream is
    never drawn from again, so the wire and the first part are those of `targets=1`."""
    rng = extra_targets_rng(scenario.seed)
    radius = scenario.thickness_m / 2
    why = ""
    for _ in range(EXTRA_ATTEMPTS):
        try:
            extra = draw_extra_targets(rng, scenario, rod, targets - 1)
        except NoRoom as exc:
            raise ScenarioError(f"scenario seed={scenario.seed},targets={targets}: {exc}") \
                from None
        full = dataclasses.replace(scenario, extra_targets_m=extra)
        again = settled_rod(full, include_target=True)
        report = obstruction_report(again, full)
        near = min(cube_clearance(again, np.array(t), radius) for t in extra)
        if report.ok and near >= REST_CLEARANCE_M:
            return full
        why = report.reason or f"the wire rests {1e3 * near:.1f} mm from a part"
    raise ScenarioError(f"scenario seed={scenario.seed},targets={targets}: no draw of the "
                        f"other parts in {EXTRA_ATTEMPTS} kept the wire as it was ({why})")

