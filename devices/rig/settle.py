"""Let the wire hang to rest under gravity before a scenario starts (nothing is cached)."""

from __future__ import annotations

import mujoco
import numpy as np

from devices.rig.scenario_spec import Scenario
from devices.rig.scene_xml import build_model

REST_SPEED_M_S = 2e-3
MIN_SETTLE_S = 0.4
MAX_SETTLE_S = 4.0


def rod_points(data: mujoco.MjData) -> np.ndarray:
    return np.array(data.flexvert_xpos, dtype=float)


def settle(model: mujoco.MjModel, data: mujoco.MjData, max_s: float = MAX_SETTLE_S) -> float:
    """Step until every rod vertex moves slower than REST_SPEED_M_S; returns the settle time."""
    dt = model.opt.timestep
    check_every = max(1, int(round(0.05 / dt)))
    prev = rod_points(data)
    t = 0.0
    while t < max_s:
        for _ in range(check_every):
            mujoco.mj_step(model, data)
        t += check_every * dt
        now = rod_points(data)
        speed = float(np.max(np.linalg.norm(now - prev, axis=1))) / (check_every * dt)
        prev = now
        if t >= MIN_SETTLE_S and speed < REST_SPEED_M_S:
            break
    return t


def settled_rod(scenario: Scenario, include_target: bool = True) -> np.ndarray:
    built = build_model(scenario, include_target)
    data = mujoco.MjData(built.model)
    mujoco.mj_forward(built.model, data)
    settle(built.model, data)
    return rod_points(data)
