"""Zenoh clients of the rig's devices, implementing devices/client/interfaces.py.

Nothing here blocks the caller except ZenohSimControl and ZenohRigInfo (evaluation, launcher and
connect-time helpers, never a behaviour tick). Commands return a GoalHandle at once; replies,
feedback and results arrive on Zenoh's callback threads, which only decode and update the handle
under its lock. `alive()` follows the device's liveliness token, so a tree can tell "nobody
serves this" (never seen) from "it died" (seen, then gone; every open goal turns LOST).
"""

from __future__ import annotations

import logging
import uuid
from collections.abc import Mapping
from typing import Any, cast

import numpy as np
import zenoh

from devices.client.goal_client import GoalClient, call
from devices.client.interfaces import (
    ArmClient,
    ArmState,
    CameraClient,
    GoalHandle,
    GoalStatus,
    GripperAction,
    JointTrajectory,
    ResetResult,
    Side,
    SimControl,
)
from devices.protocol import messages as P
from models.errors import InputError
from perception.frame import RGBDFrame

log = logging.getLogger("wireclear.devices.client")

GOAL_REPLY_TIMEOUT_S = 2.0  # accept/reject must come back within this
CAPTURE_TIMEOUT_S = 10.0
SIM_TIMEOUT_S = 60.0  # reset recompiles the scene
MAX_UNTAKEN_FRAMES = 4


class ZenohArmClient(GoalClient, ArmClient):
    def __init__(self, session: zenoh.Session, side: Side, rig_id: str = P.DEFAULT_RIG_ID,
                 goal_timeout_s: float = GOAL_REPLY_TIMEOUT_S) -> None:
        super().__init__(session, side, P.Keys(rig_id))
        self.side = side
        self.goal_timeout_s = goal_timeout_s
        self._state: ArmState | None = None
        self._subs: list[zenoh.Subscriber[None]] = []
        self.bad_messages = 0

    def connect(self) -> None:
        if self._subs:
            return
        k = self.keys
        self._subs = [
            self.session.declare_subscriber(k.arm(self.side, "state"), self._on_state),
            self.session.declare_subscriber(k.arm(self.side, "feedback"), self._on_feedback),
            self.session.declare_subscriber(k.arm(self.side, "result"), self._on_result),
        ]
        self._start_liveliness()

    def disconnect(self) -> None:
        for sub in self._subs:
            sub.undeclare()
        self._subs = []
        if self._live is not None:
            self._live.close()
            self._live = None

    def read_state(self) -> ArmState | None:
        return self._state

    def _on_state(self, sample: zenoh.Sample) -> None:
        try:
            self._state = P.arm_state_from_msg(P.decode(sample.payload.to_bytes(), P.ArmStateMsg))
        except P.ProtocolError as exc:
            self.bad_messages += 1
            log.warning("bad state message on %s: %s", sample.key_expr, exc)

    def _on_feedback(self, sample: zenoh.Sample) -> None:
        try:
            msg = P.decode(sample.payload.to_bytes(), P.GoalFeedback)
        except P.ProtocolError as exc:
            self.bad_messages += 1
            log.warning("bad feedback on %s: %s", sample.key_expr, exc)
            return
        handle = self._find(msg.goal_id)
        if handle is not None:
            handle.update(GoalStatus.ACTIVE, msg.message, progress=msg.progress)

    def _on_result(self, sample: zenoh.Sample) -> None:
        try:
            msg = P.decode(sample.payload.to_bytes(), P.GoalResult)
            status = GoalStatus(msg.status)
            if not status.done:  # a result must end the goal; "active" would strand it
                raise ValueError(f"status {msg.status!r} is not terminal")
        except (P.ProtocolError, ValueError) as exc:
            self.bad_messages += 1
            log.warning("bad result on %s: %s", sample.key_expr, exc)
            return
        handle = self._forget(msg.goal_id)
        if handle is not None:
            progress = 1.0 if status is GoalStatus.SUCCEEDED else None
            handle.update(status, msg.message, progress=progress,
                          result=dict(msg.result, stamp_s=msg.stamp_s))

    def _on_accepted(self, handle: GoalHandle, data: bytes) -> None:
        msg = P.decode(data, P.GoalAccepted)
        handle.update(GoalStatus.ACTIVE, "accepted")
        if msg.preempted:
            log.info("goal %s preempted %s on %s", msg.goal_id, msg.preempted, self.side)

    def send_trajectory(self, trajectory: JointTrajectory) -> GoalHandle:
        try:  # shapes and values are the device's to judge; only non-numbers stop here
            t_s = np.asarray(trajectory.t_s, dtype=np.float64).tolist()
            q_rad = np.asarray(trajectory.q_rad, dtype=np.float64).tolist()
        except (TypeError, ValueError) as exc:
            raise InputError("trajectory", type(trajectory.q_rad).__name__,
                             f"numeric arrays t_s (M,) and q_rad (M, 6) ({exc})") from None
        handle = GoalHandle(uuid.uuid4().hex)
        goal = P.TrajectoryGoal(goal_id=handle.goal_id, t_s=t_s, q_rad=q_rad)
        self._send(self.keys.arm(self.side, "goal/trajectory"), P.encode(goal), handle)
        return handle

    def send_gripper(self, command: GripperAction, max_force_N: float) -> GoalHandle:
        handle = GoalHandle(uuid.uuid4().hex)
        goal = P.GripperGoal(goal_id=handle.goal_id, command=str(command),
                             max_force_N=float(max_force_N))
        self._send(self.keys.arm(self.side, "goal/gripper"), P.encode(goal), handle)
        return handle

    def _send(self, key: str, payload: bytes, handle: GoalHandle) -> None:
        self.connect()  # results are only seen by a connected client (no-op when connected)
        self._track(handle)
        self._query(key, payload, handle, self.goal_timeout_s, self._on_accepted)

    def cancel(self, handle: GoalHandle) -> None:
        """Ask the arm to stop this goal; the result (canceled) arrives on the result key."""
        self.session.put(self.keys.arm(self.side, "cancel"),
                         P.encode(P.CancelGoal(goal_id=handle.goal_id)))

    def refresh(self, handle: GoalHandle) -> None:
        """Ask the arm for this goal's status (like a ROS action's get_result), for a caller that
        suspects a missed result publication. Non-blocking: the reply updates the handle."""

        def on_reply(reply: zenoh.Reply) -> None:
            if reply.ok is None:
                return  # unknown goal id (too old, or never accepted): leave the handle alone
            try:
                msg = P.decode(reply.ok.payload.to_bytes(), (P.GoalResult, P.GoalFeedback))
            except P.ProtocolError as exc:
                log.warning("bad status reply for %s: %s", handle.goal_id, exc)
                return
            if isinstance(msg, P.GoalFeedback):
                handle.update(GoalStatus.ACTIVE, msg.message, progress=msg.progress)
            else:
                self._forget(msg.goal_id)
                handle.update(GoalStatus(msg.status), msg.message,
                              progress=1.0 if msg.status == "succeeded" else None,
                              result=dict(msg.result, stamp_s=msg.stamp_s))

        self.session.get(self.keys.arm(self.side, "status"), on_reply, timeout=self.goal_timeout_s,
                         payload=P.encode(P.StatusRequest(goal_id=handle.goal_id)))


class ZenohCameraClient(GoalClient, CameraClient):
    refused = GoalStatus.ABORTED  # a capture that failed (dropped frame, fault) is aborted
    def __init__(self, session: zenoh.Session, rig_id: str = P.DEFAULT_RIG_ID,
                 capture_timeout_s: float = CAPTURE_TIMEOUT_S) -> None:
        super().__init__(session, "camera", P.Keys(rig_id))
        self.capture_timeout_s = capture_timeout_s
        self._frames: dict[str, RGBDFrame] = {}

    def connect(self) -> None:
        if self._live is None:
            self._start_liveliness()

    def disconnect(self) -> None:
        if self._live is not None:
            self._live.close()
            self._live = None

    def request_capture(self) -> GoalHandle:
        self.connect()
        handle = GoalHandle(uuid.uuid4().hex)
        self._track(handle)
        handle.update(GoalStatus.ACTIVE, "capturing")
        self._query(self.keys.camera_capture(),
                    P.encode(P.CaptureRequest(request_id=handle.goal_id)), handle,
                    self.capture_timeout_s, self._on_frame)
        return handle

    def _on_frame(self, handle: GoalHandle, data: bytes) -> None:
        frame = P.frame_from_capture(P.decode(data, P.CaptureReply))
        with self._lock:
            self._frames[handle.goal_id] = frame
            while len(self._frames) > MAX_UNTAKEN_FRAMES:
                self._frames.pop(next(iter(self._frames)))
            self._handles.pop(handle.goal_id, None)
        handle.update(GoalStatus.SUCCEEDED, "captured", progress=1.0,
                      result={"stamp_s": frame.stamp_s})

    def take_frame(self, handle: GoalHandle) -> RGBDFrame | None:
        with self._lock:
            return self._frames.pop(handle.goal_id, None)


class ZenohRigInfo:
    """Non-sim rig queries an executive may make at connect time (blocking, with timeouts)."""

    def __init__(self, session: zenoh.Session, rig_id: str = P.DEFAULT_RIG_ID) -> None:
        self.session = session
        self.keys = P.Keys(rig_id)

    def world_model(self, timeout_s: float = 10.0) -> dict[str, Any]:
        """The scene-file dict (docs/contracts.md) without `wire`."""
        reply = call(self.session, self.keys.world(), P.WorldRequest(), P.WorldReply, timeout_s)
        return dict(reply.world)

    def diagnostics(self, timeout_s: float = 5.0) -> P.DiagnosticsReply:
        return call(self.session, self.keys.diagnostics(), P.DiagnosticsRequest(),
                    P.DiagnosticsReply, timeout_s)


class ZenohSimControl(ZenohRigInfo, SimControl):
    """Sim-only keys. Only evaluation and the launcher hold one; skills never do."""

    def __init__(self, session: zenoh.Session, rig_id: str = P.DEFAULT_RIG_ID,
                 timeout_s: float = SIM_TIMEOUT_S) -> None:
        super().__init__(session, rig_id)
        self.timeout_s = timeout_s

    def _sim(self, leaf: str, msg: P.Message) -> dict[str, Any]:
        reply = call(self.session, self.keys.sim(leaf), msg, P.SimReply, self.timeout_s)
        return dict(reply.data)

    def reset(self, scenario_spec: str) -> ResetResult:
        return cast(ResetResult, self._sim("reset", P.ResetRequest(scenario=scenario_spec)))

    def ground_truth(self) -> dict[str, Any]:
        return self._sim("ground_truth", P.GroundTruthRequest())

    def inject_fault(self, name: str, params: Mapping[str, object]) -> dict[str, Any]:
        return self._sim("fault", P.FaultRequest(name=name, params=dict(params)))

    def estop(self, on: bool) -> dict[str, Any]:
        return self._sim("estop", P.EstopRequest(on=bool(on)))

    def command_log(self) -> P.CommandLog:
        """Every rig-changing call since the last reset, with step counts: devices.server.replay."""
        return cast(P.CommandLog, self._sim("log", P.CommandLogRequest()))
