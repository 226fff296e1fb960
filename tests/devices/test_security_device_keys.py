"""Only the device publishes on its own keys (issue 22): the state, feedback and result
publications and the alive/* liveliness tokens. The device's ACL (`security.acl()`) lets any
authenticated peer subscribe to them, but lets no remote peer put on them or declare a token
there, not even the executive; the executive still commands.

Checked over real Zenoh on loopback where it matters: a session enforcing the device's ACL in
*router* mode, so that it forwards between the executive and an intruder ("a router in between
would turn it into spoofed goal results"). The executive, the intruders and the router are
sessions of this test process (the device process itself is a peer and forwards nothing: see
tests/devices/test_fuzz_intruders.py for that).

No timing luck: every client's transport has one priority lane (QoS off), so messages arrive in
the order they were sent. A negative ("the spoof never arrived") is asserted only after a message
sent after the spoof on the same path did arrive, and each test runs once with the ACL before
the fix too, where the same procedure does receive the spoof.
"""

from __future__ import annotations

import json
import threading
from collections.abc import Callable, Iterator
from typing import Any

import pytest
import zenoh

from devices.protocol import messages as P
from devices.protocol.session import connect_config, free_endpoint, listen_config
from devices.security import credentials as security
from devices.security.credentials import Identity
from tests.waiting import waiters

pytestmark = pytest.mark.timeout(120)

wait_until, _ = waiters(10.0, poll_s=0.005)
KEYS = P.Keys("rig")
RESULT = KEYS.arm("left", "result")
CANCEL = KEYS.arm("left", "cancel")
SPOOF = P.encode(P.GoalResult(goal_id="g-spoof", kind="gripper", status="succeeded",
                              stamp_s=-1.0, message="forged", result={}))
BLOCK = zenoh.CongestionControl.BLOCK


def _pre_fix_acl(guard: security.Guard) -> dict[str, Any]:
    """The ACL before issue 22: `read` allowed put (and tokens) in both directions."""
    return {
        "enabled": True, "default_permission": "deny",
        "rules": [{"id": "command", "permission": "allow", "flows": ["ingress", "egress"],
                   "messages": ["put", "delete", "declare_subscriber", "query",
                                "declare_queryable", "reply", "liveliness_token",
                                "declare_liveliness_subscriber", "liveliness_query"],
                   "key_exprs": ["wireclear/**"]},
                  {"id": "read", "permission": "allow", "flows": ["ingress", "egress"],
                   "messages": ["put", "declare_subscriber", "liveliness_token",
                                "declare_liveliness_subscriber", "liveliness_query"],
                   "key_exprs": list(security.READABLE_KEYS)}],
        "subjects": [{"id": "executive", "usernames": [guard.executive_user]},
                     {"id": "authenticated"}],
        "policies": [{"rules": ["command"], "subjects": ["executive"]},
                     {"rules": ["read"], "subjects": ["authenticated"]}]}


@pytest.fixture(scope="module")
def creds(tmp_path_factory: pytest.TempPathFactory) -> security.LocalCredentials:
    creds = security.local(tmp_path_factory.mktemp("creds"))
    security.add_user(creds.directory, "observer", "observer-password")
    return creds


@pytest.fixture(params=["fixed", "pre_fix"])
def acl_version(request: pytest.FixtureRequest) -> str:
    return str(request.param)


class Rig:
    """A router enforcing the device's ACL, with the device's liveliness token, and clients."""

    def __init__(self, creds: security.LocalCredentials, acl_version: str) -> None:
        self.creds = creds
        self.endpoint = free_endpoint()
        guard = creds.device(tls=False)
        config = listen_config(self.endpoint, guard)
        config.insert_json5("mode", json.dumps("router"))
        if acl_version == "pre_fix":
            config.insert_json5("access_control", json.dumps(_pre_fix_acl(guard)))
        self.router = zenoh.open(config)
        self.sessions: list[zenoh.Session] = [self.router]
        self.token = self.router.liveliness().declare_token(KEYS.alive("left"))

    def client(self, identity: Identity) -> zenoh.Session:
        config = connect_config(self.endpoint, identity)
        config.insert_json5("mode", json.dumps("client"))
        config.insert_json5("transport/unicast/qos/enabled", "false")  # one lane: in order
        session = zenoh.open(config)
        self.sessions.append(session)
        return session

    def executive(self) -> zenoh.Session:
        return self.client(self.creds.executive(tls=False))

    def observer(self) -> zenoh.Session:
        return self.client(Identity("observer", "observer-password"))

    def close(self) -> None:
        self.token.undeclare()
        for session in reversed(self.sessions):
            session.close()


@pytest.fixture
def rig(creds: security.LocalCredentials, acl_version: str) -> Iterator[Rig]:
    r = Rig(creds, acl_version)
    try:
        yield r
    finally:
        r.close()


class Inbox:
    """Payloads received on a key expression, and the keys of liveliness tokens seen."""

    def __init__(self, session: zenoh.Session, key: str, tokens: bool = False) -> None:
        self._lock = threading.Lock()
        self.items: list[bytes | str] = []
        if tokens:
            self._sub = session.liveliness().declare_subscriber(key, self._on_token)
        else:
            self._sub = session.declare_subscriber(key, self._on)

    def _on(self, sample: zenoh.Sample) -> None:
        with self._lock:
            self.items.append(bytes(sample.payload.to_bytes()))

    def _on_token(self, sample: zenoh.Sample) -> None:
        if sample.kind == zenoh.SampleKind.PUT:
            with self._lock:
                self.items.append(str(sample.key_expr))

    def has(self, item: bytes | str) -> bool:
        with self._lock:
            return item in self.items

    def got(self, item: bytes | str) -> Callable[[], bool]:
        return lambda: self.has(item)


def _device_put(rig: Rig, inbox: Inbox, payload: bytes) -> None:
    """The device's own put on the result key; waits until the executive has it."""
    rig.router.put(RESULT, payload, congestion_control=BLOCK)
    assert wait_until(inbox.got(payload)), "the device's own result never reached the executive"


def _matching(publisher: zenoh.Publisher) -> bool:
    """Whether the publisher knows of a matching subscriber (the stub says bool; it is a
    MatchingStatus)."""
    status: Any = publisher.matching_status
    return bool(status.matching)


def _round_trip(session: zenoh.Session) -> None:
    """A liveliness query any authenticated peer may make. A client's goes to the router (a
    peer would answer it from the tokens it knows), so when it returns, the router has taken in
    everything this session sent before it (one lane), its declarations included."""
    seen = {str(r.ok.key_expr) for r in session.liveliness().get(KEYS.alive_all(), timeout=10.0)
            if r.ok is not None}
    assert KEYS.alive("left") in seen, seen


def test_the_device_s_own_results_reach_the_executive_and_a_read_only_user(rig: Rig) -> None:
    executive = rig.executive()
    results_e = Inbox(executive, RESULT)
    observer = rig.observer()
    results_o = Inbox(observer, RESULT)
    _round_trip(executive)  # both subscriptions are in place at the router
    _round_trip(observer)
    _device_put(rig, results_e, b"device-1")
    assert wait_until(results_o.got(b"device-1"))


def test_a_read_only_user_s_fake_result_and_token_never_reach_the_executive(
        rig: Rig, acl_version: str) -> None:
    executive = rig.executive()
    results = Inbox(executive, RESULT)
    tokens = Inbox(executive, KEYS.alive_all(), tokens=True)
    _round_trip(executive)  # its subscriptions are in place at the router
    _device_put(rig, results, b"device-1")  # positive control: delivery to the executive works
    observer = rig.observer()
    publisher = observer.declare_publisher(RESULT, congestion_control=BLOCK)
    _round_trip(observer)  # the observer has whatever the router tells it about subscribers
    if acl_version == "pre_fix":  # then the router tells it about the executive's subscriber
        assert wait_until(lambda: _matching(publisher))
    publisher.put(SPOOF)
    observer.put(RESULT, SPOOF, congestion_control=BLOCK)
    spoof_token = observer.liveliness().declare_token(KEYS.alive("intruder"))
    _round_trip(observer)  # the router has taken in the spoofs (and forwarded or dropped them)
    _device_put(rig, results, b"device-2")  # sent after them on the router -> executive lane
    spoofed = results.has(SPOOF) or tokens.has(KEYS.alive("intruder"))
    spoof_token.undeclare()
    if acl_version == "pre_fix":
        assert results.has(SPOOF) and tokens.has(KEYS.alive("intruder"))
    else:
        assert not spoofed, results.items + tokens.items


def test_even_the_executive_cannot_put_on_device_keys_but_still_commands(
        rig: Rig, acl_version: str) -> None:
    executive = rig.executive()
    results = Inbox(executive, RESULT)
    cancels = Inbox(executive, CANCEL)
    tokens = Inbox(executive, KEYS.alive_all(), tokens=True)
    _round_trip(executive)
    _device_put(rig, results, b"device-1")
    second = rig.executive()  # the executive's identity, e.g. a second process
    to_results = second.declare_publisher(RESULT, congestion_control=BLOCK)
    to_cancels = second.declare_publisher(CANCEL, congestion_control=BLOCK)
    # it is told about both subscribers (it may subscribe to everything), so it does send
    assert wait_until(lambda: _matching(to_results) and _matching(to_cancels))
    to_results.put(SPOOF)
    token = second.liveliness().declare_token(KEYS.alive("intruder"))
    cancel = P.encode(P.CancelGoal(goal_id=None))
    to_cancels.put(cancel)  # after the spoofs on the same lane: a command still flows
    assert wait_until(cancels.got(cancel)), "the executive's cancel never arrived"
    spoofed = results.has(SPOOF) or tokens.has(KEYS.alive("intruder"))
    token.undeclare()
    if acl_version == "pre_fix":
        assert results.has(SPOOF) and tokens.has(KEYS.alive("intruder"))
    else:
        assert not spoofed, results.items + tokens.items


def _strict_open(endpoint: str, identity: Identity) -> zenoh.Session | None:
    """Open with no retry in the background: the session links within 3 s or open fails."""
    config = connect_config(endpoint, identity)
    config.insert_json5("connect/exit_on_failure", "true")
    config.insert_json5("connect/timeout_ms", "3000")
    try:
        return zenoh.open(config)
    except zenoh.ZError:
        return None


@pytest.mark.parametrize("acl_version", ["fixed"])
def test_an_unauthenticated_peer_cannot_connect_at_all(rig: Rig) -> None:
    for identity in (rig.creds.executive(tls=False), Identity("observer", "observer-password")):
        session = _strict_open(rig.endpoint, identity)  # positive control: the same config
        assert session is not None and list(session.info.routers_zid())
        session.close()
    assert _strict_open(rig.endpoint, Identity()) is None
    assert _strict_open(rig.endpoint, Identity("observer", "wrong")) is None
