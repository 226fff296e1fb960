"""Gripper sensing on the simulated rig (in process, today's sensing profile): the squeeze a
current-sensing servo reads (the pads' contact force, devices/rig/gripper.py) stalled on each
wire, while pulling it 5 cm straight out against its tension, and closing on nothing; and
under the slip fault, the reading against the wire's true slip in the sim. A 5 N command.
Reports medians of the readings; nothing here asserts.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from devices.client.interfaces import GoalStatus
from devices.rig.grasp_setup import grasp_middle, wait_goal
from devices.rig.scenario import generate
from devices.rig.settle import rod_points
from devices.rig.sim import SimRig

NAME = "gripper"
INCH_M = 0.0254
FORCE_N = 5.0


def _pull(thickness_in: float, slip: tuple[float, float] | None) -> dict[str, float]:
    rig = SimRig(generate(1, thickness_in * INCH_M, "horizontal"), noise=False)
    try:
        held = grasp_middle(rig, "left", FORCE_N)
        ik, i, T_grasp = held.ik, held.node, held.T_world_grasp
        closed = rig.arm_state("left").gripper_effort_N
        if slip is not None:
            rig.set_fault("gripper_slip", {"side": "left", "force_scale": slip[0],
                                           "friction_scale": slip[1]})
        T_move = T_grasp.copy()
        T_move[:3, 3] += np.array([-0.05, 0.0, 0.0])
        wire0, pinch0 = rod_points(rig.data)[i], ik.fk(rig.arm_state("left").q_rad)[:3, 3]
        move, _ = ik.line(T_grasp, T_move, rig.arm_state("left").q_rad, 1.5)
        rig.start_trajectory("left", move)
        during: list[float] = []
        while rig.trajectory_status("left")[0] == GoalStatus.ACTIVE:
            rig.step(0.02)
            during.append(rig.arm_state("left").gripper_effort_N)
        rig.step(0.3)
        state = rig.arm_state("left")
        wire1, pinch1 = rod_points(rig.data)[i], ik.fk(state.q_rad)[:3, 3]
        true_slip = float(np.linalg.norm((wire1 - wire0) - (pinch1 - pinch0)))
        return {"closed_N": round(closed, 3), "pull_median_N": round(float(np.median(during)), 3),
                "pull_min_N": round(float(np.min(during)), 3),
                "after_N": round(state.gripper_effort_N, 3),
                "opening_after_mm": round(1e3 * state.gripper_opening_m, 2),
                "true_slip_mm": round(1e3 * true_slip, 1)}
    finally:
        rig.close()


def _closing_on_nothing() -> dict[str, float]:
    rig = SimRig(generate(1, 0.5 * INCH_M, "horizontal"), noise=False)
    try:
        rig.start_gripper("right", "close", FORCE_N)
        moving = []
        for _ in range(10):
            rig.step(0.02)
            moving.append(rig.arm_state("right").gripper_effort_N)
        wait_goal(rig, lambda: rig.gripper_status("right"))
        return {"moving_max_N": round(max(moving), 3),
                "closed_N": round(rig.arm_state("right").gripper_effort_N, 3)}
    finally:
        rig.close()


def run(quick: bool) -> dict[str, Any]:
    wires = (0.5,) if quick else (0.25, 0.375, 0.5)
    out: dict[str, Any] = {"sim": "in-process SimRig, ideal sensing", "command_N": FORCE_N,
                           "closing_on_nothing": _closing_on_nothing()}
    for t_in in wires:
        out[f"{t_in}in"] = {"held": _pull(t_in, None), "slip_5pct": _pull(t_in, (0.05, 0.05))}
    return out
