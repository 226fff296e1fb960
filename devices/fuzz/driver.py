"""Drive fuzz cases (devices/fuzz/cases.py) over a real Zenoh session into a running device process.

Every query must get exactly one reply: an `error` reply whose code is one of the protocol's
codes and whose message is not empty (named), or an ok reply of the type the key answers with.
Puts get no reply; the server counts them in `diagnostics.errors`. Between batches and at the end
the driver checks that the process is alive, that its three liveliness tokens are present and
that diagnostics answer; at the end it releases the e-stop, clears faults and checks that a valid
gripper goal is still accepted. Every loop is bounded in count and wall time.

`run_as` sends the same cases as another identity (an unauthenticated peer, a read-only user),
plus spoofed device publications (state, feedback, result) and a spoofed liveliness token, while
an executive session watches: the device must not act on any of it (its handled and error
counts, the arms' joints and e-stop stay as they were, no query is answered) and no executive
subscriber may receive a spoofed publication or token.
"""

from __future__ import annotations

import threading
import time
from collections import Counter
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any

import msgspec
import zenoh

from devices.fuzz.cases import Case, predict, reply_messages
from devices.protocol import messages as P
from devices.protocol.session import connect_config, open_connecting
from devices.security.credentials import Identity

OUTCOMES = ("error_replied", "accepted", "internal", "unnamed", "unexpected_accept",
            "code_mismatch", "hung", "crashed", "put", "refused_locally")
_REPLY_TYPES: dict[str, Any] = {
    "goal/trajectory": P.GoalAccepted, "goal/gripper": P.GoalAccepted, "cancel": P.CancelReply,
    "status": (P.GoalResult, P.GoalFeedback), "camera/capture": P.CaptureReply,
    "world": P.WorldReply, "diagnostics": P.DiagnosticsReply}


@dataclass
class FuzzReport:
    sent: int = 0
    outcomes: Counter[str] = field(default_factory=Counter)
    by_key: dict[str, Counter[str]] = field(default_factory=dict)
    by_mutation: dict[str, Counter[str]] = field(default_factory=dict)
    examples: list[dict[str, Any]] = field(default_factory=list)  # the first few anomalies
    health: list[str] = field(default_factory=list)  # failed health checks (empty: all passed)
    server_errors_counted: int = 0  # growth of the server's diagnostics error count
    internal_kinds: Counter[str] = field(default_factory=Counter)  # exception type -> count
    reply_ms: list[float] = field(default_factory=list)  # send -> end of each query
    puts_invalid: int = 0  # puts that predict() says the server must count as errors
    wall_s: float = 0.0
    healthy_after: bool = False

    def add(self, case: Case, outcome: str, detail: str = "") -> None:
        key = _key_class(case.key)
        self.outcomes[outcome] += 1
        self.by_key.setdefault(f"{case.mode}:{key}", Counter())[outcome] += 1
        self.by_mutation.setdefault(case.mutation, Counter())[outcome] += 1
        if outcome == "internal":  # "internal: RecursionError: ..." -> RecursionError
            self.internal_kinds[detail.split(": ")[1] if detail.count(": ") > 1 else detail] += 1
        if outcome not in ("error_replied", "accepted", "put") and len(self.examples) < 40:
            self.examples.append({"key": case.key, "mode": case.mode, "mutation": case.mutation,
                                  "outcome": outcome, "payload_hex": case.payload[:48].hex(),
                                  "payload_len": len(case.payload), "detail": detail[:300]})

    @property
    def put_errors_counted(self) -> int:
        """Server errors not answered to a query: the bad puts it logged and counted."""
        answered = sum(self.outcomes[o] for o in ("error_replied", "internal", "code_mismatch"))
        return self.server_errors_counted - answered

    @property
    def failures(self) -> int:
        """Crashes, hangs, internal errors and unnamed or wrong-type replies."""
        return sum(self.outcomes[o] for o in ("internal", "unnamed", "hung", "crashed"))

    def as_dict(self) -> dict[str, Any]:
        return {"sent": self.sent, "outcomes": dict(self.outcomes),
                "by_key": {k: dict(v) for k, v in sorted(self.by_key.items())},
                "by_mutation": {k: dict(v) for k, v in sorted(self.by_mutation.items())},
                "server_errors_counted": self.server_errors_counted,
                "put_errors_counted": self.put_errors_counted,
                "puts_invalid": self.puts_invalid,
                "internal_kinds": dict(self.internal_kinds),
                "reply_ms": _percentiles(self.reply_ms), "health": self.health,
                "healthy_after": self.healthy_after, "wall_s": round(self.wall_s, 1),
                "failures": self.failures, "examples": self.examples}


def _percentiles(samples: list[float]) -> dict[str, float]:
    if not samples:
        return {}
    ordered = sorted(samples)
    return {"median": round(ordered[len(ordered) // 2], 3),
            "p95": round(ordered[min(len(ordered) - 1, int(0.95 * len(ordered)))], 3),
            "max": round(ordered[-1], 3)}


def _key_class(key: str) -> str:
    parts = key.split("/")
    if len(parts) >= 3 and parts[0] == "arm" and parts[1] in P.ARM_DEVICES:
        return "arm/<side>/" + "/".join(parts[2:])
    return key


def classify(case: Case, ok: bytes | None, err: bytes | None) -> tuple[str, str]:
    """Outcome of one answered query from its reply payload (ok or err)."""
    want, _msg = predict(case)
    if err is not None:
        exc = P.decode_error(err)
        if exc.code == "internal":
            return "internal", str(exc)
        if exc.code not in P.ERROR_CODES or not exc.detail.strip() or exc.code == "malformed" \
                and exc.detail.startswith("unreadable error reply"):
            return "unnamed", str(exc)
        if want not in (None, "internal") and exc.code != want:
            return "code_mismatch", f"expected {want}, got {exc}"
        return "error_replied", ""
    leaf = case.key.split("/", 2)[2] if case.key.startswith("arm/") else case.key
    expect = _REPLY_TYPES.get(leaf, P.SimReply)
    try:
        P.decode(ok or b"", expect)
    except P.ProtocolError as exc:
        return "unnamed", f"ok reply of the wrong shape: {exc}"
    if want is not None:
        return "unexpected_accept", f"predicted {want}"
    return "accepted", ""


class _Watch:
    """Liveliness tokens of the rig's devices, as seen by the fuzzing session."""

    def __init__(self, session: zenoh.Session, keys: P.Keys) -> None:
        self.alive: set[str] = set()
        self.losses: list[str] = []  # "<device> at <s since start>": tokens that vanished
        self._t0 = time.monotonic()
        self._lock = threading.Lock()
        self._sub = session.liveliness().declare_subscriber(keys.alive_all(), self._on,
                                                            history=True)

    def _on(self, sample: zenoh.Sample) -> None:
        device = str(sample.key_expr).rsplit("/", 1)[-1]
        with self._lock:
            if sample.kind == zenoh.SampleKind.PUT:
                self.alive.add(device)
            else:
                self.alive.discard(device)
                self.losses.append(f"{device} at {time.monotonic() - self._t0:.1f} s")

    def all_alive(self) -> bool:
        with self._lock:
            return self.alive >= set(P.DEVICES)

    def close(self) -> None:
        self._sub.undeclare()


def _diag_errors(session: zenoh.Session, keys: P.Keys, timeout_s: float) -> int | None:
    for reply in session.get(keys.diagnostics(), payload=P.encode(P.DiagnosticsRequest()),
                             timeout=timeout_s):
        if reply.ok is not None:
            return sum(P.decode(reply.ok.payload.to_bytes(), P.DiagnosticsReply).errors.values())
        return None
    return None


def _settled_errors(session: zenoh.Session, keys: P.Keys) -> int | None:
    """The server's error count once it stops growing (puts still in flight land first)."""
    last = _diag_errors(session, keys, 10.0)
    for _ in range(20):  # at most ~5 s
        time.sleep(0.25)
        now = _diag_errors(session, keys, 10.0)
        if now == last:
            return now
        last = now
    return last


def _ask(session: zenoh.Session, key: str, msg: Any, timeout_s: float) -> bytes | str:
    """Ok payload, or an error text."""
    for reply in session.get(key, payload=P.encode(msg), timeout=timeout_s):
        if reply.ok is not None:
            return bytes(reply.ok.payload.to_bytes())
        return str(P.decode_error(reply.err.payload.to_bytes() if reply.err else b""))
    return "no reply"


def run(endpoint: str, cases: Iterable[Case], process_alive: Callable[[], bool],
        rig_id: str = P.DEFAULT_RIG_ID, reply_timeout_s: float = 15.0, window: int = 16,
        check_every: int = 500, budget_s: float = 1800.0) -> FuzzReport:
    """Send `cases` (at most `window` queries in flight) and check the device process."""
    keys = P.Keys(rig_id)
    report = FuzzReport()
    session = open_connecting(endpoint)
    watch = _Watch(session, keys)
    slots = threading.BoundedSemaphore(window)
    lock = threading.Lock()
    t0 = time.monotonic()
    try:
        deadline = t0 + 30.0
        while not watch.all_alive() and time.monotonic() < deadline:
            time.sleep(0.05)
        errors0 = _diag_errors(session, keys, 10.0) or 0
        for i, case in enumerate(cases):
            if time.monotonic() - t0 > budget_s:
                report.health.append(f"time budget {budget_s:g} s spent after {i} cases")
                break
            if not process_alive():
                with lock:
                    report.add(case, "crashed", "device process not running")
                report.health.append(f"process dead before case {i}")
                break
            if not slots.acquire(timeout=reply_timeout_s + 5.0):
                report.health.append(f"no free query slot after case {i} (replies stopped)")
                break
            report.sent += 1
            try:
                if case.mode == "put":
                    session.put(f"{keys.root}/{case.key}", case.payload,  # BLOCK: never dropped
                                congestion_control=zenoh.CongestionControl.BLOCK)
                    with lock:
                        report.add(case, "put")
                        report.puts_invalid += predict(case)[0] is not None
                    slots.release()
                else:
                    _send_query(session, keys, case, report, lock, slots, reply_timeout_s)
            except zenoh.ZError as exc:  # e.g. a key expression Zenoh itself refuses
                with lock:
                    report.add(case, "refused_locally", str(exc))
                slots.release()
            if (i + 1) % check_every == 0:
                _health(session, keys, watch, process_alive, report, f"after {i + 1} cases")
        for _ in range(window):  # drain: every query ends (reply or timeout)
            slots.acquire(timeout=reply_timeout_s + 5.0)
        _health(session, keys, watch, process_alive, report, "at the end")
        errors1 = _settled_errors(session, keys)
        report.server_errors_counted = (errors1 or 0) - errors0
        report.healthy_after = _recovers(session, keys, report) and not report.health
        if watch.losses:
            report.health.append(f"liveliness tokens vanished: {', '.join(watch.losses[:9])}")
    finally:
        watch.close()
        session.close()
        report.wall_s = time.monotonic() - t0
    return report


def _send_query(session: zenoh.Session, keys: P.Keys, case: Case, report: FuzzReport,
                lock: threading.Lock, slots: threading.BoundedSemaphore, timeout_s: float,
                ) -> None:
    got: list[tuple[bytes | None, bytes | None]] = []
    t_send = time.perf_counter()

    def on_reply(reply: zenoh.Reply) -> None:
        if reply.ok is not None:
            got.append((bytes(reply.ok.payload.to_bytes()), None))
        else:
            got.append((None, bytes(reply.err.payload.to_bytes()) if reply.err else b""))

    def on_done() -> None:
        try:
            if not got:
                outcome, detail = "hung", f"no reply within {timeout_s:g} s"
            elif len(got) > 1:
                outcome, detail = "unnamed", f"{len(got)} replies to one query"
            else:
                outcome, detail = classify(case, *got[0])
            with lock:
                report.add(case, outcome, detail)
                report.reply_ms.append(1e3 * (time.perf_counter() - t_send))
        finally:
            slots.release()

    session.get(f"{keys.root}/{case.key}", zenoh.handlers.Callback(on_reply, on_done),
                payload=case.payload, timeout=timeout_s)


def _health(session: zenoh.Session, keys: P.Keys, watch: _Watch,
            process_alive: Callable[[], bool], report: FuzzReport, when: str) -> None:
    if not process_alive():
        report.health.append(f"process dead {when}")
        return
    if not watch.all_alive():
        report.health.append(f"liveliness tokens {sorted(watch.alive)} {when}")
    if _diag_errors(session, keys, 10.0) is None:
        report.health.append(f"diagnostics did not answer {when}")


def _recovers(session: zenoh.Session, keys: P.Keys, report: FuzzReport) -> bool:
    """Release the e-stop, clear faults, then a valid gripper goal must be accepted."""
    steps = [(keys.sim("estop"), P.EstopRequest(on=False), P.SimReply),
             (keys.sim("fault"), P.FaultRequest(name="clear", params={}), P.SimReply),
             (keys.arm("left", "goal/gripper"),
              P.GripperGoal(goal_id=f"fuzz-check-{time.monotonic_ns()}", command="open",
                            max_force_N=10.0), P.GoalAccepted),
             (keys.world(), P.WorldRequest(), P.WorldReply)]
    for key, msg, expect in steps:
        out = _ask(session, key, msg, 20.0)
        if isinstance(out, str):
            report.health.append(f"valid command on {key} failed after fuzzing: {out}")
            return False
        try:
            P.decode(out, expect)
        except P.ProtocolError as exc:
            report.health.append(f"valid command on {key}: bad reply {exc}")
            return False
    return True


# --- fuzzing as an intruder ----------------------------------------------------------------------
SPOOF_TOKEN = "intruder"  # alive/<this>: a device token nobody but an intruder would declare
MARKER_CODE = "version"  # what the watcher's marker put (a cancel of protocol version 2) costs
MARKER_PUT = msgspec.msgpack.encode({"type": "cancel_goal", "version": 2, "goal_id": None})


@dataclass
class IntruderReport:
    """What an intruder (`run_as`) achieved; `violations` lists anything the device or an
    executive subscriber should not have done (empty: refused everything)."""

    identity: str
    linked: bool = False  # the intruder's session had a transport to the device
    sent: int = 0
    replies: int = 0  # replies (ok or error) to the intruder's queries: must be 0
    replied_keys: list[str] = field(default_factory=list)
    spoofs_received: list[str] = field(default_factory=list)  # keys seen by the executive
    handled_delta: int = 0  # replies the device sent beyond the watcher's own queries
    errors_delta: dict[str, int] = field(default_factory=dict)  # growth of its error counts
    state_changed: list[str] = field(default_factory=list)  # arms whose joints / e-stop changed
    ordered: bool | None = None  # the intruder's last round trip came back after all it sent
    health: list[str] = field(default_factory=list)
    wall_s: float = 0.0

    @property
    def violations(self) -> list[str]:
        out = [f"{self.replies} queries answered ({', '.join(self.replied_keys[:5])})"
               ] if self.replies else []
        if self.spoofs_received:
            out.append(f"spoofs reached the executive: {', '.join(self.spoofs_received[:5])}")
        if self.handled_delta:
            out.append(f"device handled {self.handled_delta} more queries")
        if self.errors_delta:
            out.append(f"device counted errors {self.errors_delta}")
        if self.state_changed:
            out.append(f"arm state changed: {', '.join(self.state_changed)}")
        return out

    def as_dict(self) -> dict[str, Any]:
        return {"identity": self.identity, "linked": self.linked, "sent": self.sent,
                "replies": self.replies, "spoofs_received": self.spoofs_received,
                "handled_delta": self.handled_delta, "errors_delta": self.errors_delta,
                "state_changed": self.state_changed, "ordered": self.ordered,
                "health": self.health, "violations": self.violations,
                "wall_s": round(self.wall_s, 1)}


class _Witness:
    """The executive's view while an intruder works: the latest arm states, and every sample on
    the device-owned keys (state, feedback, result, alive/*) whose payload an intruder sent."""

    def __init__(self, session: zenoh.Session, keys: P.Keys) -> None:
        self._lock = threading.Lock()
        self.states: dict[str, P.ArmStateMsg] = {}
        self.state_count = 0
        self.spoofed: set[bytes] = set()
        self.received: list[str] = []
        # state last: declarations travel in order, so once a state sample arrives the device
        # knows all of them
        self._subs: list[Any] = [session.liveliness().declare_subscriber(
            keys.alive_all(), self._on_token, history=True)]
        self._subs += [session.declare_subscriber(keys.arm("*", leaf), self._on)
                       for leaf in ("feedback", "result", "state")]

    def _on(self, sample: zenoh.Sample) -> None:
        data = bytes(sample.payload.to_bytes())
        key = str(sample.key_expr)
        with self._lock:
            if data in self.spoofed:
                self.received.append(key)
                return
            if key.endswith("/state"):
                try:
                    msg = P.decode(data, P.ArmStateMsg)
                except P.ProtocolError:
                    self.received.append(f"{key} (undecodable)")
                    return
                self.states[msg.side] = msg
                self.state_count += 1

    def _on_token(self, sample: zenoh.Sample) -> None:
        if str(sample.key_expr).endswith("/" + SPOOF_TOKEN):
            with self._lock:
                self.received.append(str(sample.key_expr))

    def expect_forgeries(self, payloads: Iterable[bytes]) -> None:
        with self._lock:
            self.spoofed.update(payloads)

    def forgeries_received(self) -> list[str]:
        with self._lock:
            return list(self.received)

    def snapshot(self) -> tuple[int, dict[str, tuple[tuple[float, ...], bool]]]:
        with self._lock:
            return self.state_count, {side: (tuple(m.q_rad), m.estop)
                                      for side, m in self.states.items()}

    def close(self) -> None:
        for sub in self._subs:
            sub.undeclare()


def _diagnostics(session: zenoh.Session, keys: P.Keys) -> P.DiagnosticsReply | None:
    for reply in session.get(keys.diagnostics(), payload=P.encode(P.DiagnosticsRequest()),
                             timeout=10.0):
        if reply.ok is not None:
            return P.decode(reply.ok.payload.to_bytes(), P.DiagnosticsReply)
        return None
    return None


def _wait(pred: Callable[[], bool], timeout_s: float) -> bool:
    deadline = time.monotonic() + timeout_s
    while not pred():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.01)
    return True


def spoof_publications(keys: P.Keys, goal_id: str) -> list[tuple[str, bytes]]:
    """(key, payload) of well-formed device publications an intruder could forge: arm state,
    goal feedback and results (succeeded, aborted, canceled) for both arms, each stamped with a
    negative time the device never publishes (so a received copy is known to be forged)."""
    msgs = reply_messages(goal_id)
    pairs = [(leaf, m) for leaf in ("state", "feedback", "result") for m in msgs[leaf]]
    out = []
    for side in P.ARM_DEVICES:
        for i, (leaf, m) in enumerate(pairs):
            forged = msgspec.structs.replace(m, stamp_s=-1.0 - i)
            if isinstance(forged, P.ArmStateMsg):
                forged = msgspec.structs.replace(forged, side=side)
            out.append((keys.arm(side, leaf), P.encode(forged)))
    return out


def _first_sample(session: zenoh.Session, key: str, timeout_s: float = 10.0) -> bool:
    """Subscribe to `key` (a device publication this session had no subscriber on) and wait for
    a sample. The device routes a publication only to a peer whose subscription it took in, so
    on a one-lane transport a sample means: the device took in everything this session sent
    before, and this session has everything the device sent it before (its declarations, i.e.
    which subscribers exist). Any authenticated peer may subscribe to the arm states. (A
    liveliness query is no such round trip: a peer answers it from the tokens it already
    knows.)"""
    got = threading.Event()
    sub = session.declare_subscriber(key, lambda _sample: got.set())
    try:
        return got.wait(timeout_s)
    finally:
        sub.undeclare()


def _intruder_session(endpoint: str, identity: Identity) -> zenoh.Session:
    """A connecting session as `identity` whose transport has one priority lane (QoS off), so
    the device receives its messages in the order they were sent."""
    config = connect_config(endpoint, identity)
    config.insert_json5("transport/unicast/qos/enabled", "false")
    return zenoh.open(config)


def _baseline(session: zenoh.Session, keys: P.Keys) -> P.DiagnosticsReply | None:
    """Diagnostics with nothing of the watcher's still uncounted: the device counts a reply just
    after sending it, so two answers in a row must differ by exactly the first one."""
    last = _diagnostics(session, keys)
    for _ in range(50):
        now = _diagnostics(session, keys)
        if now is None or last is None or now.handled == last.handled + 1:
            return now
        last = now
    return last


def _counted(session: zenoh.Session, keys: P.Keys, before: P.DiagnosticsReply | None,
             errors: int, handled: int, timeout_s: float = 20.0,
             ) -> tuple[P.DiagnosticsReply | None, int]:
    """Diagnostics once the device counted at least `errors` more errors and `handled` more
    replies than `before`, plus one reply for each earlier poll (bounded); and the number of
    polls answered before this one."""
    polls = 0
    deadline = time.monotonic() + timeout_s
    while True:
        now = _diagnostics(session, keys)
        if now is None or before is None:
            return now, polls
        done = (sum(now.errors.values()) - sum(before.errors.values()) >= errors
                and now.handled - before.handled >= handled + polls)
        if done or time.monotonic() > deadline:
            return now, polls
        polls += 1
        time.sleep(0.02)


def run_as(endpoint: str, identity: Identity, cases: Iterable[Case],
           watcher: Identity | None = None, rig_id: str = P.DEFAULT_RIG_ID,
           link_timeout_s: float = 2.0, query_timeout_s: float = 2.0, window: int = 16,
           budget_s: float = 300.0, expect_errors: int = 0, q_tol_rad: float = 1e-3,
           ) -> IntruderReport:
    """Send spoofed device publications, a spoofed liveliness token and `cases` as `identity`
    while `watcher` (default: the local executive credential) watches the device.

    Ordering (no sleeps): the intruder's transport has a single lane. Before sending, it waits
    for a first left-arm state on a fresh subscription (`_first_sample`), so it has heard every
    declaration the device lets it see and its puts are not dropped at the source for want of a
    known subscriber; after sending, a first right-arm state on a fresh subscription means the
    device has taken in all it sent (`ordered`). The device handles puts and queries on
    threads of their own, so the watcher then sends a marker put (one `version` error, taken
    off the report) and a world query (through the sim thread's queue), and reads the counters
    once they show the marker and its own queries (plus `expect_errors`: 0 for an intruder, a
    control run as the executive passes its bad puts' count). An intruder that never links
    sent nothing. An arm counts as changed if its e-stop flag differs or a joint moved more
    than `q_tol_rad` (the fake backend holds its joints bit-identical)."""
    keys = P.Keys(rig_id)
    report = IntruderReport(identity.user or "anonymous")
    t0 = time.monotonic()
    session = open_connecting(endpoint, watcher)
    watch = _Watch(session, keys)
    witness = _Witness(session, keys)
    intruder: zenoh.Session | None = None
    try:
        if not _wait(watch.all_alive, 30.0):
            report.health.append(f"device tokens {sorted(watch.alive)} before the run")
        if not _wait(lambda: len(witness.snapshot()[1]) == len(P.ARM_DEVICES), 10.0):
            report.health.append("the watcher received no state of both arms")
        before = _baseline(session, keys)
        _n0, state0 = witness.snapshot()
        if before is None:
            report.health.append("diagnostics did not answer before the run")
        intruder = joined = _intruder_session(endpoint, identity)
        report.linked = _wait(lambda: bool(list(joined.info.peers_zid())), link_timeout_s)
        if report.linked and not _first_sample(intruder, keys.arm(P.ARM_DEVICES[0], "state")):
            report.health.append("the intruder received no arm state before sending")
        spoofs = spoof_publications(keys, f"spoof-{time.monotonic_ns()}")
        witness.expect_forgeries(payload for _key, payload in spoofs)
        token = intruder.liveliness().declare_token(keys.alive(SPOOF_TOKEN))
        for key, payload in spoofs:
            intruder.put(key, payload, congestion_control=zenoh.CongestionControl.BLOCK)
            report.sent += 1
        _send_as(intruder, keys, cases, report, window, query_timeout_s, t0 + budget_s)
        linked_now = bool(list(intruder.info.peers_zid()))
        if linked_now and not report.linked:
            report.health.append("the intruder linked late")
        report.linked = report.linked or linked_now
        if report.linked:  # the sentinel: every message before it has reached the device
            report.ordered = _first_sample(intruder, keys.arm(P.ARM_DEVICES[1], "state"))
            if not report.ordered:
                report.health.append("the intruder received no arm state after sending")
        token.undeclare()
        intruder.close()
        intruder = None
        # the watcher's marker put goes after anything of the intruder's that got in, through the
        # same subscriber (one thread, in order): once the device counted it, it counted those
        session.put(keys.arm(P.ARM_DEVICES[0], "cancel"), MARKER_PUT,
                    congestion_control=zenoh.CongestionControl.BLOCK)
        _ask(session, keys.world(), P.WorldRequest(), 20.0)  # queries: the sim thread's queue
        # the watcher's own replies: `before` and world (a poll counts itself after replying)
        after, polls = _counted(session, keys, before, expect_errors + 1, 2)
        n1 = witness.snapshot()[0]
        if not _wait(lambda: witness.snapshot()[0] > n1 + len(P.ARM_DEVICES), 10.0):
            report.health.append("no fresh arm state after the run")
        _n2, state1 = witness.snapshot()
        if before is not None and after is not None:
            # its marker put is one `version` error
            report.handled_delta = after.handled - before.handled - 2 - polls
            delta = Counter({code: n - before.errors.get(code, 0)
                             for code, n in after.errors.items()})
            delta[MARKER_CODE] -= 1
            report.errors_delta = {code: n for code, n in sorted(delta.items()) if n}
        else:
            report.health.append("diagnostics did not answer after the run")
        report.state_changed = sorted(side for side, (q0, estop0) in state0.items()
                                      if side not in state1 or state1[side][1] != estop0
                                      or max(abs(a - b) for a, b in zip(q0, state1[side][0],
                                                                        strict=True)) > q_tol_rad)
        report.spoofs_received = witness.forgeries_received()
    finally:
        if intruder is not None:
            intruder.close()
        witness.close()
        watch.close()
        session.close()
        report.wall_s = time.monotonic() - t0
    return report


def _send_as(session: zenoh.Session, keys: P.Keys, cases: Iterable[Case],
             report: IntruderReport, window: int, timeout_s: float, deadline: float) -> None:
    """Send every case (queries with at most `window` in flight) and count any reply."""
    slots = threading.BoundedSemaphore(window)
    lock = threading.Lock()

    for case in cases:
        if time.monotonic() > deadline:
            report.health.append(f"time budget spent after {report.sent} messages")
            break
        key = f"{keys.root}/{case.key}"
        try:
            if case.mode == "put":
                session.put(key, case.payload, congestion_control=zenoh.CongestionControl.BLOCK)
            else:
                if not slots.acquire(timeout=timeout_s + 5.0):
                    report.health.append("no free query slot (a query never ended)")
                    break

                def on_reply(_reply: zenoh.Reply, key: str = key) -> None:
                    with lock:
                        report.replies += 1
                        if len(report.replied_keys) < 20:
                            report.replied_keys.append(key)

                session.get(key, zenoh.handlers.Callback(on_reply, slots.release),
                            payload=case.payload, timeout=timeout_s)
        except zenoh.ZError:  # a key expression Zenoh itself refuses: nothing was sent
            if case.mode != "put":
                slots.release()
            continue
        report.sent += 1
    for _ in range(window):  # every query ends (reply or timeout)
        slots.acquire(timeout=timeout_s + 5.0)
