"""The clearability bound (models.planning.clearability) of a trial's scenario, from its ground
truth: the true wire length and gland tips, and the swept areas the mission plans with (fixed
and, with the mission's rolled footprint (models.planning.ladder), rolled gripper). No sim is
run."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from models.planning.clearability import Clearability

if TYPE_CHECKING:
    from devices.rig.scenario import Scenario


def scenario_clearability(scenario: Scenario) -> Clearability:
    """The bound from the ground truth: the gland tips, their axes, the true length and radius
    (models.planning.wire_clearability, which the mission uses on its estimate)."""
    # lazy: the sim's world model (MuJoCo) and the planner are heavy
    from devices.rig.sim import world_model_dict  # noqa: PLC0415
    from models.geometry.world import parse_world_model  # noqa: PLC0415
    from models.planning.wire_clearability import wire_clearability  # noqa: PLC0415

    world = parse_world_model(world_model_dict(scenario, as_built=True))
    ends = np.array([scenario.end_a_m, scenario.end_b_m], dtype=float)
    straight = ends[0] + np.linspace(0.0, 1.0, 20)[:, None] * (ends[1] - ends[0])
    radius_m = scenario.thickness_m / 2
    return wire_clearability(world.scene_with_wire(straight, radius_m), ends,
                             np.array([scenario.exit_a_dir, scenario.exit_b_dir], dtype=float),
                             scenario.wire_length_m, radius_m)


def clearability_dict(c: Clearability) -> dict[str, Any]:
    return {"wire_length_m": c.wire_length_m, "straight_m": c.straight_m,
            "geodesic_m": c.geodesic_m, "length_needed": c.length_needed,
            "footprint": c.footprint, "clearable": c.clearable,
            "single_grasp_m": c.single_grasp_m, "single_grasp_needed": c.single_grasp_needed,
            "pin_loss_m": c.pin_loss_m}


def trial_clearability(trial: dict[str, Any]) -> dict[str, Any]:
    """`clearability_dict` of a trial's scenario (its spec's `scenario`), or {"error": ...}
    when it cannot be computed (the trial's record is still counted, without the bound)."""
    from devices.rig.scenario import parse_spec  # noqa: PLC0415
    from models.errors import WireclearError  # noqa: PLC0415

    try:
        return clearability_dict(scenario_clearability(parse_spec(trial["spec"]["scenario"])))
    except (KeyError, TypeError, ValueError, WireclearError) as exc:
        return {"error": f"{type(exc).__name__}: {exc}"}
