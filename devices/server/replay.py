"""Deterministic replay of a device-server session.

The device server steps its rig by a fixed `dt_s` per loop iteration and applies commands between
steps, at moments that depend on when they arrive over the network. `RecordingRig` wraps the rig
and logs every call that changes it (goals, cancels, faults, e-stop, captures, ground-truth reads)
with the number of steps taken before it. `replay(log)` rebuilds the rig from the logged scenario
and repeats the same calls at the same step counts, so the physics can be reproduced exactly,
in-process, from what a Zenoh run recorded (`ZenohSimControl.command_log()`).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from devices.client.interfaces import ArmState, GripperAction, JointTrajectory, Side
from devices.protocol.messages import CommandLog
from devices.server.backend import GoalProgress, RigBackend
from models.errors import InputError, WireclearError
from perception.frame import RGBDFrame

MAX_ENTRIES = 20_000  # a longer session stops recording (the log says so) rather than grow


class RecordingRig:
    """A transparent proxy of a RigBackend that logs its mutating calls (itself a RigBackend)."""

    def __init__(self, rig: RigBackend, scenario_spec: str, dt_s: float) -> None:
        self._rig = rig
        self.dt_s = dt_s
        self.steps = 0
        self.scenario_spec = scenario_spec
        self.entries: list[dict[str, Any]] = []
        self.truncated = False

    def __getattr__(self, name: str) -> Any:  # anything else of the rig passes through
        return getattr(self._rig, name)

    # --- reads: pass through, not logged --------------------------------------------------
    @property
    def time_s(self) -> float:
        return self._rig.time_s

    def arm_state(self, side: Side) -> ArmState:
        return self._rig.arm_state(side)

    def trajectory_status(self, side: Side) -> GoalProgress:
        return self._rig.trajectory_status(side)

    def gripper_status(self, side: Side) -> GoalProgress:
        return self._rig.gripper_status(side)

    def gripper_result(self, side: Side) -> dict[str, float | bool]:
        return self._rig.gripper_result(side)

    def world_model(self) -> dict[str, object]:
        return self._rig.world_model()

    def close(self) -> None:
        self._rig.close()

    # --- calls that change the rig: logged ------------------------------------------------

    def _log(self, op: str, **args: Any) -> None:
        if len(self.entries) >= MAX_ENTRIES:
            self.truncated = True
            return
        self.entries.append({"step": self.steps, "op": op, **args})

    def step(self, dt_s: float) -> None:
        if dt_s != self.dt_s:
            raise InputError("dt_s", dt_s, f"the recorder's fixed step {self.dt_s}")
        self._rig.step(dt_s)
        self.steps += 1

    def reset(self, scenario: object, spec: str = "") -> None:
        self._rig.reset(scenario)
        self.steps, self.entries, self.truncated = 0, [], False
        self.scenario_spec = spec

    def start_trajectory(self, side: Side, trajectory: JointTrajectory) -> str | None:
        self._log("start_trajectory", side=side, t_s=np.asarray(trajectory.t_s).tolist(),
                  q_rad=np.asarray(trajectory.q_rad).tolist())
        return self._rig.start_trajectory(side, trajectory)

    def cancel_trajectory(self, side: Side) -> None:
        self._log("cancel_trajectory", side=side)
        self._rig.cancel_trajectory(side)

    def start_gripper(self, side: Side, command: GripperAction, max_force_N: float,
                      ) -> str | None:
        self._log("start_gripper", side=side, command=command, max_force_N=max_force_N)
        return self._rig.start_gripper(side, command, max_force_N)

    def cancel_gripper(self, side: Side) -> None:
        self._log("cancel_gripper", side=side)
        self._rig.cancel_gripper(side)

    def capture(self) -> RGBDFrame:
        self._log("capture")
        return self._rig.capture()

    def set_fault(self, name: str, params: dict[str, object]) -> dict[str, object]:
        self._log("set_fault", name=name, params=dict(params))
        return self._rig.set_fault(name, params)

    def estop(self, on: bool) -> None:
        self._log("estop", on=bool(on))
        self._rig.estop(on)

    def ground_truth(self) -> dict[str, object]:
        self._log("ground_truth")
        return dict(self._rig.ground_truth(), replay_step=self.steps)

    def log(self) -> CommandLog:
        return {"scenario": self.scenario_spec, "dt_s": self.dt_s, "steps": self.steps,
                "truncated": self.truncated, "entries": list(self.entries)}


def _apply(rig: RigBackend, entry: dict[str, Any]) -> object:
    op = entry["op"]
    if op == "start_trajectory":
        return rig.start_trajectory(entry["side"], JointTrajectory(
            np.asarray(entry["t_s"], dtype=np.float64), np.asarray(entry["q_rad"], np.float64)))
    if op in ("cancel_trajectory", "cancel_gripper"):
        return getattr(rig, op)(entry["side"])
    if op == "start_gripper":
        return rig.start_gripper(entry["side"], entry["command"], entry["max_force_N"])
    if op == "set_fault":
        try:
            return rig.set_fault(entry["name"], entry["params"])
        except WireclearError:  # the live run got the same refusal and went on
            return None
    if op == "estop":
        rig.estop(entry["on"])
        return None
    if op == "capture":
        try:
            return rig.capture()
        except WireclearError:  # e.g. an injected dropped frame, as in the live run
            return None
    if op == "ground_truth":
        return rig.ground_truth()
    raise InputError("log.entries.op", op, "an op written by RecordingRig")


def replay(log: CommandLog, make_rig: Callable[[str], RigBackend] | None = None,
           until_step: int | None = None) -> RigBackend:
    """A fresh rig driven through the logged calls; stepped to `until_step` (default: the
    log's last step count). `make_rig(spec)` defaults to SimRig(parse_spec(spec))."""
    if make_rig is None:
        from devices.rig.scenario import parse_spec
        from devices.rig.sim import SimRig

        def make_rig(spec: str) -> RigBackend:
            return SimRig(parse_spec(spec))

    if log.get("truncated"):
        raise InputError("log.truncated", True, f"a log of at most {MAX_ENTRIES} entries")
    rig = make_rig(str(log["scenario"]))
    dt_s = float(log["dt_s"])
    end = int(log["steps"] if until_step is None else until_step)
    steps = 0
    for entry in log["entries"]:
        if entry["step"] > end:
            break
        while steps < entry["step"]:
            rig.step(dt_s)
            steps += 1
        _apply(rig, entry)
    while steps < end:
        rig.step(dt_s)
        steps += 1
    return rig
