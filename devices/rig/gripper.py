"""One simulated gripper: two coupled sliding fingers driven with a set force.

Like the Interbotix gripper in effort (PWM) mode: "close" pushes each finger inward with
`max_force_N`, so that is the squeeze on whatever stops them; "open" pushes them outward to the
open limit with the same force. Finger damping limits the speed (about 0.08 m/s at 5 N).
The grasp is pure friction between the pads and whatever is between them, so it slips when the
pull exceeds what the squeeze can hold. The goal ends when the fingers stop moving: SUCCEEDED
with the opening and effort in its result (`grasped`: something stopped the fingers).

The effort reported is what a current-sensing servo reads: the force the fingers actually push
with against what stops them, not the command echoed. It is the normal force of the pads'
contacts (mean of the two fingers), low-passed as a current sense is (EFFORT_FILTER_S): about
the commanded force when the fingers stall on a wire or the target, near 0 while they move
freely or close on nothing, and it falls as a wire slips out from between them.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from devices.client.interfaces import GoalStatus

CLOSED_Q = 0.021
OPEN_Q = 0.057
PAD_INSET_M = 0.020  # joint value - pad inner face distance from the centre line
MAX_FORCE_N = 20.0
HOLD_OPEN_N = 3.0  # effort that holds the fingers open at start-up
STILL_SPEED_M_S = 0.002
MIN_TIME_S = 0.15
TIMEOUT_S = 3.0
EFFORT_FILTER_S = 0.02  # [s] the squeeze reading's low-pass, as the arms' current sense


class GripperDriver:
    def __init__(self, model: mujoco.MjModel, side: str) -> None:
        self.model = model
        jids = [model.joint(f"{side}_{f}_finger").id for f in ("left", "right")]
        self.qadr = np.array([model.jnt_qposadr[j] for j in jids])
        self.dadr = np.array([model.jnt_dofadr[j] for j in jids])
        self.act = np.array([model.actuator(f"{side}_{f}_finger_drive").id
                             for f in ("left", "right")])
        self.pad_geoms = np.array([g for g in range(model.ngeom)
                                   if model.body(model.geom_bodyid[g]).name in
                                   (f"{side}_left_finger_link", f"{side}_right_finger_link")])
        self.base_friction = model.geom_friction[self.pad_geoms].copy()
        finger_bodies = [model.body(f"{side}_{f}_finger_link").id for f in ("left", "right")]
        # geom id -> finger (0 left, 1 right); contacts between the two fingers are not a squeeze
        self._finger_of = {int(g): finger_bodies.index(int(model.geom_bodyid[g]))
                           for g in self.pad_geoms}
        self._squeeze_N: float | None = None
        self._wrench = np.zeros(6)
        self.status = GoalStatus.SUCCEEDED
        self.message = ""
        self.progress = 1.0
        self.command = "open"
        self.max_force_N = MAX_FORCE_N
        self.force_scale = 1.0  # fault: slip
        self._t_start = 0.0
        self._still_since: float | None = None
        self.result: dict[str, float | bool] = {}

    def opening_m(self, data: mujoco.MjData) -> float:
        return float(2.0 * (np.mean(data.qpos[self.qadr]) - PAD_INSET_M))

    def squeeze_raw_N(self, data: mujoco.MjData) -> float:
        """The pads' contact normal force now [N]: per finger the sum over its contacts with
        anything but the other finger, then the mean of the two fingers."""
        per_finger = [0.0, 0.0]
        for i in range(data.ncon):
            c = data.contact[i]
            g1, g2 = int(c.geom1), int(c.geom2)
            f1, f2 = self._finger_of.get(g1), self._finger_of.get(g2)
            finger = f1 if f2 is None else f2 if f1 is None else None
            if finger is None:  # neither is a pad, or a pad against a pad
                continue
            mujoco.mj_contactForce(self.model, data, i, self._wrench)
            per_finger[finger] += abs(float(self._wrench[0]))
        return float(np.mean(per_finger))

    def sense(self, data: mujoco.MjData, dt_s: float) -> None:
        """Fold the last `dt_s` of physics into the filtered squeeze."""
        raw = self.squeeze_raw_N(data)
        if self._squeeze_N is None:
            self._squeeze_N = raw
            return
        self._squeeze_N += (1.0 - math.exp(-dt_s / EFFORT_FILTER_S)) * (raw - self._squeeze_N)

    def effort_N(self, data: mujoco.MjData) -> float:
        """The squeeze as the servo's current sense reads it [N] (see the module docstring)."""
        if self._squeeze_N is None:
            self._squeeze_N = self.squeeze_raw_N(data)
        return float(self._squeeze_N)

    def set_open(self, data: mujoco.MjData) -> None:
        data.qpos[self.qadr] = OPEN_Q
        self._squeeze_N = None
        self.command = "open"
        self.max_force_N = HOLD_OPEN_N

    def _force(self) -> float:
        return self.max_force_N * self.force_scale

    def set_slip(self, force_scale: float, friction_scale: float) -> None:
        self.force_scale = force_scale
        self.model.geom_friction[self.pad_geoms] = self.base_friction * [friction_scale, 1, 1]

    def start(self, command: str, max_force_N: float, now_s: float) -> str | None:
        if command not in ("open", "close"):
            return f"command: got {command!r}; accepted: open | close"
        if not isinstance(max_force_N, int | float) or not np.isfinite(max_force_N) or \
                not 0.0 < max_force_N <= MAX_FORCE_N:
            return f"max_force_N: got {max_force_N!r}; accepted: 0 < force <= {MAX_FORCE_N} N"
        if self.status == GoalStatus.ACTIVE:
            self.status, self.message = GoalStatus.CANCELED, "preempted"
        self.command = command
        self.max_force_N = float(max_force_N)
        self._t_start = now_s
        self._still_since = None
        self.status, self.message, self.progress, self.result = GoalStatus.ACTIVE, "", 0.0, {}
        return None

    def cancel(self, data: mujoco.MjData, message: str = "canceled") -> None:
        if self.status == GoalStatus.ACTIVE:
            self.status, self.message = GoalStatus.CANCELED, message
            self.command = "hold"  # keeps pushing as it was (the servo holds its effort)

    def control(self, data: mujoco.MjData, now_s: float) -> None:
        if self.command == "close":
            data.ctrl[self.act] = -self._force()
        elif self.command == "open":
            data.ctrl[self.act] = self._force()
        if self.status != GoalStatus.ACTIVE:
            return
        elapsed = now_s - self._t_start
        q = float(np.mean(data.qpos[self.qadr]))
        goal = CLOSED_Q if self.command == "close" else OPEN_Q
        self.progress = float(np.clip(1.0 - abs(q - goal) / (OPEN_Q - CLOSED_Q), 0.0, 1.0))
        speed = float(np.max(np.abs(data.qvel[self.dadr])))
        if speed < STILL_SPEED_M_S and elapsed >= MIN_TIME_S:
            self._still_since = now_s if self._still_since is None else self._still_since
        else:
            self._still_since = None
        if self._still_since is not None and now_s - self._still_since >= 0.1:
            opening = self.opening_m(data)
            grasped = self.command == "close" and q > CLOSED_Q + 0.0005
            self.result = {"opening_m": opening, "effort_N": self.effort_N(data),
                           "grasped": grasped}
            self.status, self.progress = GoalStatus.SUCCEEDED, 1.0
        elif elapsed > TIMEOUT_S:
            self.status, self.message = GoalStatus.ABORTED, "fingers did not settle in time"
