"""Shared by tests/test_security_*.py: what an intruding peer tries, and how the executive checks
that none of it reached the device process."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import zenoh

from devices.client.interfaces import GoalStatus, JointTrajectory
from devices.client.zenoh_clients import ZenohArmClient, ZenohCameraClient, ZenohSimControl
from devices.protocol import messages as P
from devices.protocol.session import open_connecting
from devices.security.credentials import Identity
from executive.runtime.launch import Devices
from tests.waiting import waiters

WAIT_S = 10.0


wait_until, wait_done = waiters(WAIT_S, poll_s=0.01)


def linked(session: zenoh.Session, timeout_s: float = 2.0) -> bool:
    """True once the session has a transport to a peer (the device process)."""
    return wait_until(lambda: bool(list(session.info.peers_zid())), timeout_s)


@dataclass
class Attempt:
    """What the intruder got back: statuses of its goal and capture, sim control error codes."""

    linked: bool
    saw_state: bool
    trajectory: GoalStatus
    gripper: GoalStatus
    capture: GoalStatus
    frame_taken: bool
    sim_errors: list[str]


def intrude(endpoint: str, identity: Identity) -> Attempt:
    """Connect as `identity` and try to move the left arm, grip, capture, e-stop and reset."""
    session = open_connecting(endpoint, identity)
    try:
        is_linked = linked(session)
        arm = ZenohArmClient(session, "left", goal_timeout_s=1.0)
        camera = ZenohCameraClient(session, capture_timeout_s=1.0)
        arm.connect()
        camera.connect()
        saw_state = wait_until(lambda: arm.read_state() is not None, 1.5)
        q0 = np.zeros(6)
        t = np.linspace(0.1, 0.5, 5)
        traj = arm.send_trajectory(JointTrajectory(t, q0 + np.outer(t, [0.4, 0.2, -0.2, 0, 0, 0])))
        grip = arm.send_gripper("close", 5.0)
        cap = camera.request_capture()
        # raw puts too: a cancel and a goal sent as a put (not a query)
        session.put(P.Keys().arm("left", "cancel"), P.encode(P.CancelGoal(goal_id=None)))
        sim = ZenohSimControl(session, timeout_s=1.0)
        errors: list[str] = []
        for action in (lambda: sim.estop(True), lambda: sim.reset("seed=3")):
            try:
                action()
                errors.append("accepted")
            except P.ProtocolError as exc:
                errors.append(exc.code)
        statuses = [wait_done(h) for h in (traj, grip, cap)]
        frame = camera.take_frame(cap) is not None
        arm.disconnect()
        camera.disconnect()
        return Attempt(is_linked, saw_state, statuses[0], statuses[1], statuses[2], frame,
                       errors)
    finally:
        session.close()


@dataclass(frozen=True)
class Served:
    """The device process's own counters and the left arm's joints, read by the executive."""

    handled: int
    errors: dict[str, int]
    q_left: tuple[float, ...]
    estop: bool


def served(dev: Devices) -> Served:
    diag = dev.info.diagnostics()
    state = dev.arms["left"].read_state()
    if state is None:
        raise RuntimeError("the executive sees no left arm state")
    return Served(diag.handled, dict(diag.errors), tuple(float(v) for v in state.q_rad),
                  bool(state.estop))


def executive_moves(dev: Devices) -> tuple[GoalStatus, float, bool]:
    """The executive's own trajectory: its status, the joint-0 change [rad], a frame taken."""
    arm = dev.arms["left"]
    state = arm.read_state()
    if state is None:
        raise RuntimeError("no left arm state")
    t = np.linspace(0.1, 0.5, 5)
    q = state.q_rad + np.outer(t / t[-1], [0.2, 0, 0, 0, 0, 0])
    status = wait_done(arm.send_trajectory(JointTrajectory(t, q)))
    wait_until(lambda: abs(arm.read_state().q_rad[0] - state.q_rad[0]) > 0.19, 3.0)
    moved = float(arm.read_state().q_rad[0] - state.q_rad[0])
    cap = dev.camera.request_capture()
    wait_done(cap)
    frame = dev.camera.take_frame(cap)
    return status, moved, frame is not None and frame.depth_mm.size > 0
