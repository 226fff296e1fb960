"""Lockstep over real Zenoh sessions on loopback, with the kinematic FakeRig behind a lockstep
DeviceServer and the executive's CountingSession and LockstepLink in front of the clients: sim
time stands still between advances, every command takes effect at the sim time it was sent at,
every message of an advance is in before it returns, and a scripted run gives the same states
bit for bit when repeated."""

from __future__ import annotations

from collections.abc import Iterator
from typing import cast

import numpy as np
import pytest
import zenoh

from devices.client.interfaces import GoalStatus, JointTrajectory, Side
from devices.client.lockstep import CountingSession, LockstepLink
from devices.client.zenoh_clients import ZenohArmClient, ZenohCameraClient
from devices.protocol import messages as P
from devices.protocol.session import free_endpoint, open_connecting, open_listening
from devices.server.fake_rig import FakeRig
from devices.server.process import DeviceServer
from devices.server.sim_loop import CONTROL_DT_S
from tests.waiting import waiters

TIMEOUT_S = 5.0
wait_until, _ = waiters(TIMEOUT_S)


class LockstepRig:
    def __init__(self) -> None:
        self.endpoint = free_endpoint()
        self.server_session = open_listening(self.endpoint)
        self.fake = FakeRig()
        self.server = DeviceServer(self.fake, self.server_session, lockstep=True)
        self.server.start()
        self.session = open_connecting(self.endpoint)
        self.counting = CountingSession(self.session, P.Keys())
        client_session = cast(zenoh.Session, self.counting)
        self.arms = {s: ZenohArmClient(client_session, cast(Side, s)) for s in ("left", "right")}
        self.camera = ZenohCameraClient(client_session)
        for dev in (*self.arms.values(), self.camera):
            dev.connect()
        self.link = LockstepLink(self.counting, timeout_s=TIMEOUT_S)
        if not wait_until(lambda: all(d.alive() for d in (*self.arms.values(), self.camera))):
            raise RuntimeError("devices not alive")

    def close(self) -> None:
        try:
            for dev in (*self.arms.values(), self.camera):
                dev.disconnect()
        finally:
            self.session.close()
            self.server.stop()
            self.server_session.close()


@pytest.fixture
def rig() -> Iterator[LockstepRig]:
    r = LockstepRig()
    yield r
    r.close()


def ramp(q_end: float, duration_s: float, n: int = 11) -> JointTrajectory:
    t = np.linspace(0.0, duration_s, n)
    q = np.zeros((n, 6))
    q[:, 0] = np.linspace(0.0, q_end, n)
    return JointTrajectory(t_s=t, q_rad=q)


def test_time_stands_still_between_advances(rig: LockstepRig) -> None:
    t0 = rig.link.sync()
    state = rig.arms["left"].read_state()
    assert state is not None and state.stamp_s == pytest.approx(t0, abs=1e-12)
    # nothing steps while the executive does not ask: the stamp is the same after a wait
    assert not wait_until(lambda: float(rig.fake.time_s) > t0, timeout_s=0.3)
    t1 = rig.link.advance(t0 + 0.1)
    # whole control steps, ending on the first at or past the asked time
    assert t1 == pytest.approx(t0 + 0.1, abs=CONTROL_DT_S)
    assert t1 >= t0 + 0.1 - 1e-9
    state = rig.arms["left"].read_state()
    assert state is not None and state.stamp_s == pytest.approx(t1, abs=1e-12)


def test_a_goal_sent_before_an_advance_runs_in_it_and_its_result_is_in(
        rig: LockstepRig) -> None:
    t0 = rig.link.sync()
    handle = rig.arms["left"].send_trajectory(ramp(0.2, 0.5))
    # the advance waits for the goal's acceptance, then steps past the trajectory's end
    rig.link.advance(t0 + 0.8)
    snap = handle.snapshot()
    assert snap.status is GoalStatus.SUCCEEDED, snap
    state = rig.arms["left"].read_state()
    assert state is not None and state.q_rad[0] == pytest.approx(0.2, abs=1e-3)


def test_a_cancel_takes_effect_at_the_time_it_was_sent(rig: LockstepRig) -> None:
    t0 = rig.link.sync()
    handle = rig.arms["left"].send_trajectory(ramp(0.5, 1.0))
    rig.link.advance(t0 + 0.3)
    rig.arms["left"].cancel(handle)  # a put: no reply, counted all the same
    rig.link.advance(t0 + 0.31)
    assert handle.snapshot().status is GoalStatus.CANCELED
    stopped = rig.arms["left"].read_state()
    rig.link.advance(t0 + 0.6)
    after = rig.arms["left"].read_state()
    assert stopped is not None and after is not None
    # stopped near where the ramp was at 0.3 s (0.15 rad), and stays there
    assert stopped.q_rad[0] == pytest.approx(0.15, abs=0.02)
    assert after.q_rad[0] == pytest.approx(stopped.q_rad[0], abs=1e-3)


def test_a_capture_is_answered_without_advancing(rig: LockstepRig) -> None:
    t0 = rig.link.sync()
    handle = rig.camera.request_capture()
    rig.link.advance(t0 + 0.01)  # waits for the capture's reply first
    snap = handle.snapshot()
    assert snap.status is GoalStatus.SUCCEEDED, snap
    assert snap.result["stamp_s"] == pytest.approx(t0, abs=1e-12)


def scripted_states() -> list[tuple[float, ...]]:
    """A fixed script of goals, a preemption and a cancel, advanced tick by tick: the left
    arm's joint 0 and its stamp after every tick."""
    r = LockstepRig()
    try:
        out: list[tuple[float, ...]] = []
        now = r.link.sync()
        handle = None
        for tick in range(60):
            if tick == 2:
                handle = r.arms["left"].send_trajectory(ramp(0.3, 0.2))
            if tick == 15:
                handle = r.arms["left"].send_trajectory(ramp(-0.1, 0.3))  # preempts
            if tick == 25 and handle is not None:
                r.arms["left"].cancel(handle)
            if tick == 30:
                r.arms["right"].send_gripper("close", 10.0)
            now = r.link.advance(now + 0.01)
            s = r.arms["left"].read_state()
            assert s is not None
            out.append((s.stamp_s, float(s.q_rad[0]), float(s.qd_rad_s[0])))
        return out
    finally:
        r.close()


def test_a_scripted_run_gives_the_same_states_twice() -> None:
    first, second = scripted_states(), scripted_states()
    assert first == second  # bit for bit: no tolerance
    assert len({q for _t, q, _qd in first}) > 10  # the arm did move


def test_advance_is_refused_by_a_free_running_rig() -> None:
    endpoint = free_endpoint()
    server_session = open_listening(endpoint)
    server = DeviceServer(FakeRig(), server_session)
    server.start()
    session = open_connecting(endpoint)
    try:
        link = LockstepLink(CountingSession(session, P.Keys()), timeout_s=TIMEOUT_S)
        with pytest.raises(P.ProtocolError, match="only in lockstep"):
            link.advance(1.0)
    finally:
        session.close()
        server.stop()
        server_session.close()


def test_lockstep_and_realtime_together_are_refused() -> None:
    endpoint = free_endpoint()
    server_session = open_listening(endpoint)
    try:
        with pytest.raises(P.ProtocolError, match="lockstep and realtime"):
            DeviceServer(FakeRig(), server_session, realtime=True, lockstep=True)
    finally:
        server_session.close()
