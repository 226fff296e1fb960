"""Drive fuzz cases (devices/fuzz/cases.py) over a real Zenoh session into a running device process.

Every query must get exactly one reply: an `error` reply whose code is one of the protocol's
codes and whose message is not empty (named), or an ok reply of the type the key answers with.
Puts get no reply; the server counts them in `diagnostics.errors`. Between batches and at the end
the driver checks that the process is alive, that its three liveliness tokens are present and
that diagnostics answer; at the end it releases the e-stop, clears faults and checks that a valid
gripper goal is still accepted. Every loop is bounded in count and wall time.
"""

from __future__ import annotations

import threading
import time
from collections import Counter
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any

import zenoh

from devices.fuzz.cases import Case, predict
from devices.protocol import messages as P
from devices.protocol.session import open_connecting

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
