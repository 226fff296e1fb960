"""The executive's reply handling under fuzzed replies and publications.

In-process (a fake session captures the query callbacks; one piece under test): every fuzzed
goal reply, capture reply, error reply, state, feedback and result goes through the clients'
handlers; no exception may escape into the transport thread, and a goal handle must end in a
clear status (ACTIVE after a valid accept, else a terminal status with a message).
Over real Zenoh: a rogue device process (a second session in this test) answers the clients'
queries with fuzzed bytes.
"""

from __future__ import annotations

import contextlib
import random
import threading
import time
from collections.abc import Iterator
from typing import Any

import pytest
import zenoh

from devices.client.interfaces import GoalHandle, GoalStatus
from devices.client.zenoh_clients import ZenohArmClient, ZenohCameraClient, ZenohSimControl
from devices.fuzz import cases as F
from devices.protocol import messages as P
from devices.protocol.session import free_endpoint, open_connecting, open_listening

CLIENT_MUTATIONS = tuple(m for m in F.MUTATIONS if m not in ("unknown_key", "wrong_key"))


class _Payload:
    def __init__(self, data: bytes) -> None:
        self.data = data

    def to_bytes(self) -> bytes:
        return self.data


class _Part:
    def __init__(self, data: bytes) -> None:
        self.payload = _Payload(data)


class FakeReply:
    def __init__(self, ok: bytes | None = None, err: bytes | None = None) -> None:
        self.ok = None if ok is None else _Part(ok)
        self.err = None if err is None else _Part(err)


class FakeSample:
    def __init__(self, data: bytes) -> None:
        self.payload = _Payload(data)
        self.key_expr = "wireclear/sim/arm/left/x"


class _Entity:
    def undeclare(self) -> None:
        pass


class _Liveliness:
    def declare_subscriber(self, *_args: Any, **_kwargs: Any) -> _Entity:
        return _Entity()


class FakeSession:
    """Records the handler of each get; the test then plays the transport."""

    def __init__(self) -> None:
        self.handlers: list[Any] = []

    def declare_subscriber(self, *_args: Any, **_kwargs: Any) -> _Entity:
        return _Entity()

    def liveliness(self) -> _Liveliness:
        return _Liveliness()

    def put(self, *_args: Any, **_kwargs: Any) -> None:
        pass

    def get(self, _key: str, handler: Any, payload: bytes | None = None,
            timeout: float | None = None) -> None:
        self.handlers.append(handler)


def answer(session: FakeSession, reply: FakeReply | None) -> None:
    handler = session.handlers.pop()
    if reply is not None:
        handler.callback(reply)
    handler.drop()


def check_clear(handle: GoalHandle, allow_active: bool) -> None:
    snap = handle.snapshot()
    assert snap.status is not GoalStatus.PENDING
    if snap.status is GoalStatus.ACTIVE:
        assert allow_active
    elif snap.status is not GoalStatus.SUCCEEDED:
        assert snap.message.strip(), snap


@pytest.mark.parametrize("seed", range(4))
def test_fuzzed_goal_and_capture_replies_end_clearly(seed: int) -> None:
    rng = random.Random(seed)
    for _ in range(400):
        session = FakeSession()
        arm = ZenohArmClient(session, "left")  # type: ignore[arg-type]
        camera = ZenohCameraClient(session)  # type: ignore[arg-type]
        capture = rng.random() < 0.4
        handle = camera.request_capture() if capture else arm.send_gripper("open", 10.0)
        msgs = F.reply_messages(handle.goal_id)
        base = rng.choice(("error_reply", "capture_reply" if capture else "goal_reply"))
        mutation = rng.choice(CLIENT_MUTATIONS)
        _key, data = F.mutate("k", rng.choice(msgs[base]), mutation, rng, 1 << 16,
                              msgs["feedback"])
        answer(session, FakeReply(err=data) if base == "error_reply" else FakeReply(ok=data))
        check_clear(handle, allow_active=not capture and base == "goal_reply")
        if capture and handle.snapshot().status is GoalStatus.SUCCEEDED:
            assert camera.take_frame(handle) is not None


def test_no_reply_and_empty_error_reply_are_named() -> None:
    session = FakeSession()
    arm = ZenohArmClient(session, "left")  # type: ignore[arg-type]
    silent = arm.send_gripper("open", 10.0)
    answer(session, None)
    assert silent.snapshot().status is GoalStatus.LOST
    assert "nobody serves left" in silent.snapshot().message
    empty = arm.send_gripper("open", 10.0)
    answer(session, FakeReply(err=b""))
    snap = empty.snapshot()
    assert snap.status is GoalStatus.REJECTED and "unreadable error reply" in snap.message


@pytest.mark.parametrize("seed", range(3))
def test_fuzzed_publications_never_raise_and_results_end_goals(seed: int) -> None:
    rng = random.Random(100 + seed)
    for _ in range(400):
        session = FakeSession()
        arm = ZenohArmClient(session, "left")  # type: ignore[arg-type]
        handle = arm.send_gripper("close", 10.0)
        msgs = F.reply_messages(handle.goal_id)
        answer(session, FakeReply(ok=P.encode(msgs["goal_reply"][0])))
        kind = rng.choice(("state", "feedback", "result"))
        mutation = rng.choice(CLIENT_MUTATIONS)
        _key, data = F.mutate("k", rng.choice(msgs[kind]), mutation, rng, 1 << 16,
                              msgs["goal_reply"])
        bad_before = arm.bad_messages
        getattr(arm, f"_on_{kind}")(FakeSample(data))  # must not raise
        snap = handle.snapshot()
        if kind == "result" and snap.status.done:
            assert arm._find(handle.goal_id) is None
        elif arm.bad_messages == bad_before + 1:
            assert snap.status is GoalStatus.ACTIVE  # a bad message changes nothing
        if kind == "state" and mutation == "valid":
            state = arm.read_state()
            assert state is not None and state.q_rad.shape == (6,)


# --- over real Zenoh ----------------------------------------------------------------------------
class RogueDevices:
    """Answers every query under wireclear/fz/** with the next fuzzed reply."""

    def __init__(self, session: zenoh.Session, seed: int) -> None:
        self.rng = random.Random(seed)
        self.lock = threading.Lock()
        self.sent: list[tuple[str, str]] = []
        self.queryable = session.declare_queryable("wireclear/fz/**", self.on_query)

    def on_query(self, query: zenoh.Query) -> None:
        key = str(query.key_expr)
        blocking = {"world": "world_reply", "diagnostics": "diagnostics_reply"}.get(
            key.rsplit("/", 1)[-1], "sim_reply" if "/sim/" in key else None)
        if blocking is not None:
            self.answer_blocking(query, blocking)
            return
        capture = key.endswith("camera/capture")
        goal_id = P.decode(query.payload.to_bytes()).goal_id if not capture else \
            P.decode(query.payload.to_bytes()).request_id
        msgs = F.reply_messages(goal_id)
        with self.lock:
            base = self.rng.choice(("error_reply", "capture_reply" if capture else "goal_reply"))
            mutation = self.rng.choice(CLIENT_MUTATIONS)
            _k, data = F.mutate("k", self.rng.choice(msgs[base]), mutation, self.rng, 1 << 18,
                                msgs["feedback"])
            self.sent.append((base, mutation))
        if base == "error_reply":
            query.reply_err(data)
        else:
            query.reply(query.key_expr, data)
        query.drop()


    def answer_blocking(self, query: zenoh.Query, base: str) -> None:
        msgs = F.reply_messages("x")
        with self.lock:
            base = self.rng.choice(("error_reply", base))
            mutation = self.rng.choice(CLIENT_MUTATIONS)
            _k, data = F.mutate("k", self.rng.choice(msgs[base]), mutation, self.rng, 1 << 16,
                                msgs["feedback"])
            self.sent.append((base, mutation))
        if base == "error_reply":
            query.reply_err(data)
        else:
            query.reply(query.key_expr, data)
        query.drop()


@pytest.fixture()
def rogue() -> Iterator[tuple[RogueDevices, zenoh.Session]]:
    endpoint = free_endpoint()
    server = open_listening(endpoint)
    client = open_connecting(endpoint)
    try:
        yield RogueDevices(server, 7), client
    finally:
        client.close()
        server.close()


def test_real_zenoh_fuzzed_replies_end_every_handle(rogue: tuple[RogueDevices, zenoh.Session],
                                                    ) -> None:
    devices, session = rogue
    arm = ZenohArmClient(session, "left", rig_id="fz", goal_timeout_s=3.0)
    camera = ZenohCameraClient(session, rig_id="fz", capture_timeout_s=3.0)
    deadline = time.monotonic() + 10.0
    handles: list[tuple[GoalHandle, bool]] = []
    while not devices.sent and time.monotonic() < deadline:  # until the route is up
        handles.append((arm.send_gripper("open", 10.0), False))
        time.sleep(0.1)
    for i in range(300):
        capture = i % 3 == 0
        handles.append((camera.request_capture() if capture else arm.send_gripper("open", 5.0),
                        capture))
    deadline = time.monotonic() + 20.0
    while time.monotonic() < deadline and any(
            h.snapshot().status is GoalStatus.PENDING or (c and not h.snapshot().status.done)
            for h, c in handles[-300:]):
        time.sleep(0.05)
    assert len(devices.sent) >= 300
    for handle, capture in handles[-300:]:
        check_clear(handle, allow_active=not capture)
        assert handle.snapshot().status is not GoalStatus.LOST  # every query was answered


def test_real_zenoh_fuzzed_replies_to_blocking_calls_raise_protocol_errors(
        rogue: tuple[RogueDevices, zenoh.Session]) -> None:
    """World model, diagnostics and sim control calls (the launcher's, evaluation's): a fuzzed
    reply either decodes to the right type or raises ProtocolError naming the problem."""
    devices, session = rogue
    sim = ZenohSimControl(session, rig_id="fz", timeout_s=3.0)
    calls = [lambda: sim.world_model(timeout_s=3.0), lambda: sim.diagnostics(timeout_s=3.0),
             sim.ground_truth, lambda: sim.estop(False), sim.command_log,
             lambda: sim.inject_fault("clear", {})]
    deadline = time.monotonic() + 15.0
    while not devices.sent and time.monotonic() < deadline:  # until the route is up
        with contextlib.suppress(P.ProtocolError):
            sim.diagnostics(timeout_s=0.5)
    outcomes: dict[str, int] = {"ok": 0, "error": 0}
    for i in range(240):
        try:
            out = calls[i % len(calls)]()
        except P.ProtocolError as exc:
            assert exc.code != "no_reply" and str(exc).strip()  # every call was answered
            outcomes["error"] += 1
            continue
        assert isinstance(out, (dict, P.DiagnosticsReply))
        outcomes["ok"] += 1
    assert outcomes["ok"] >= 8 and outcomes["error"] >= 100
