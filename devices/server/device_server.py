"""DeviceServer: one Zenoh session serving the `left` arm, the `right` arm and the `camera` as
separate devices (each with its own liveliness token), plus the sim-only keys.

Threads: Zenoh delivers queries and puts on its own threads; those callbacks only decode and
validate (cheap) and hand valid commands to the sim thread (devices/server/sim_loop.py) through a
queue, so they never block. The sim thread owns the rig (any `RigBackend`,
devices/server/backend.py) and answers the queued queries. A watchdog withdraws the liveliness
tokens while the sim thread is stalled.

Goal policy: PREEMPT (devices/server/commands.py, docs/protocol.md).
"""

from __future__ import annotations

import dataclasses
import logging
import math
import queue
import threading
import time
from collections import Counter
from collections.abc import Callable
from typing import Any, TypeVar

import numpy as np
import zenoh

from devices.client.interfaces import SIDES, GoalStatus, Side
from devices.protocol import messages as P
from devices.server.backend import RigBackend
from devices.server.commands import Command, GoalBook
from devices.server.replay import RecordingRig
from devices.server.sim_loop import CONTROL_DT_S, SimLoop
from models.errors import WireclearError

log = logging.getLogger("wireclear.devices.server")

WATCHDOG_S = 10.0  # a sim loop silent this long withdraws the devices' liveliness tokens
STOP_JOIN_S = 10.0  # stop() waits this long for the sim thread (its last step, the rig's close)
_EMPTY_OK = (P.CaptureRequest, P.WorldRequest, P.DiagnosticsRequest, P.GroundTruthRequest,
             P.CommandLogRequest)
M = TypeVar("M")


class DeviceServer(SimLoop):
    """Serves `rig` on `session`. `parse_scenario` turns a sim/reset request's SPEC into what
    `rig.reset` takes (devices.rig.scenario.parse_spec for the SimRig; `str` keeps the SPEC)."""

    rig: RecordingRig

    def __init__(self, rig: RigBackend, session: zenoh.Session, rig_id: str = P.DEFAULT_RIG_ID,
                 realtime: bool = False,
                 parse_scenario: Callable[[str], object] = str,
                 control_dt_s: float = CONTROL_DT_S, watchdog_s: float = WATCHDOG_S,
                 scenario_spec: str = "",
                 on_executive_lost: Callable[[str], None] | None = None,
                 close_rig: bool = False, lockstep: bool = False) -> None:
        """`on_executive_lost(reason)`: run in the sim thread when the executive's liveliness
        token, once seen, goes (a real rig's arms hold: DriverRig.hold); None: nothing.
        `close_rig`: the sim thread closes the rig as its last call once stopped, so the rig's
        GL contexts are freed on the thread that rendered with them (`rig_close` says how it
        went; the device process, devices/server/process.py); False: the caller closes it.
        `lockstep`: sim time advances only on `sim/advance` (SimLoop, docs/lockstep.md), and
        nothing is published with congestion control DROP, so that a seed gives one mission."""
        self.rig = RecordingRig(rig, scenario_spec, control_dt_s)  # logs what changes the rig
        self.session = session
        self.keys = P.Keys(rig_id)
        self.realtime = realtime
        self.lockstep = lockstep
        if lockstep and realtime:
            raise P.ProtocolError("invalid", "lockstep and realtime: accepted one of them")
        self.parse_scenario = parse_scenario
        self.dt_s = control_dt_s
        self._commands: queue.SimpleQueue[Command] = queue.SimpleQueue()
        self._stop = threading.Event()
        self._stats_lock = threading.Lock()
        self.errors: Counter[str] = Counter()
        self.handled = 0
        self.goals = GoalBook(self, self.rig)
        self._entities: list[zenoh.Queryable[None] | zenoh.Subscriber[None]] = []
        self._tokens: list[zenoh.LivelinessToken] = []
        self._thread = threading.Thread(target=self._run, name="sim-loop", daemon=True)
        self.watchdog_s = watchdog_s
        self._heartbeat = time.monotonic()
        self._token_lock = threading.Lock()
        self._watchdog = threading.Thread(target=self._watch, name="sim-watchdog", daemon=True)
        self._rtf = 0.0
        self._publishers = {side: session.declare_publisher(self.keys.arm(side, "state"))
                            for side in SIDES}
        self._on_executive_lost = on_executive_lost
        self.executive_seen = False
        self._close_rig = close_rig
        self.rig_close = "pending"  # with close_rig: "closed" or "failed" once the thread ended
        self.loop_ended_early = False  # the sim loop ended before stop() asked it to
        # lockstep bookkeeping: commands from the executive's clients that have arrived (and are
        # queued or answered), the sequence numbers published per key (all, and since the last
        # advance), the advance waiting for its commands
        self._count_lock = threading.Lock()
        self.commands_received = 0
        self._seq: Counter[str] = Counter()
        self._window: dict[str, int] = {}
        self._advance: tuple[zenoh.Query, P.AdvanceRequest] | None = None

    # --- lifecycle -------------------------------------------------------------------------
    def start(self) -> None:
        k = self.keys
        s = self.session
        self._routes = {
            "camera/capture": self._query_handler(P.CaptureRequest, self._do_capture),
            "world": self._query_handler(P.WorldRequest, self._do_world),
            "diagnostics": self._query_handler(P.DiagnosticsRequest, self._do_diag,
                                               in_sim_thread=False),
            "sim/reset": self._query_handler(P.ResetRequest, self._do_reset),
            "sim/ground_truth": self._query_handler(P.GroundTruthRequest, self._do_truth),
            "sim/fault": self._query_handler(P.FaultRequest, self._do_fault),
            "sim/estop": self._query_handler(P.EstopRequest, self._do_estop),
            "sim/log": self._query_handler(P.CommandLogRequest, self._do_log),
            "sim/advance": self._query_handler(P.AdvanceRequest, self._do_advance),
        }
        # One queryable and one subscriber for the whole rig prefix, dispatching by key, so a
        # query to a device or key nobody serves still gets an error reply naming it.
        self._entities += [
            s.declare_queryable(k.everything(), self._on_query),
            s.declare_subscriber(k.everything(), self._on_put,
                                 allowed_origin=zenoh.Locality.REMOTE),
        ]
        if self._on_executive_lost is not None:
            self._entities.append(s.liveliness().declare_subscriber(
                k.executive_alive(), self._on_executive_token, history=True))
        self._heartbeat = time.monotonic()
        self._thread.start()
        self._set_alive(True)
        self._watchdog.start()
        log.info("serving %s (realtime=%s)", k.root, self.realtime)

    def _on_executive_token(self, sample: zenoh.Sample) -> None:
        """Zenoh thread: never blocks; the hold runs in the sim thread."""
        if sample.kind == zenoh.SampleKind.PUT:
            self.executive_seen = True
        elif self.executive_seen and self._on_executive_lost is not None:
            callback = self._on_executive_lost
            log.warning("executive liveliness lost: holding the arms")
            self._commands.put(Command(lambda _q, _p: callback("executive liveliness lost"),
                                       None, None))

    def _set_alive(self, alive: bool) -> None:
        """Declare (or withdraw) the three devices' liveliness tokens."""
        with self._token_lock:
            if alive and not self._tokens:
                self._tokens = [self.session.liveliness().declare_token(self.keys.alive(d))
                                for d in P.DEVICES]
            elif not alive:
                for token in self._tokens:
                    token.undeclare()
                self._tokens = []

    def alive(self) -> bool:
        with self._token_lock:
            return bool(self._tokens)

    def _watch(self) -> None:
        """A stalled sim loop (stuck physics, deadlock) must look dead to the clients."""
        while not self._stop.wait(0.05):
            silent_s = time.monotonic() - self._heartbeat
            if silent_s > self.watchdog_s and self.alive():
                log.error("sim loop silent for %.1f s: withdrawing the devices", silent_s)
                self._set_alive(False)
            elif silent_s <= self.watchdog_s and not self.alive() and not self._stop.is_set():
                log.warning("sim loop running again: devices back")
                self._set_alive(True)

    def stop(self) -> None:
        """Stop the sim thread (which closes the rig with `close_rig`) and the watchdog,
        withdraw the devices, refuse what is still queued. `sim_thread_alive()` afterwards: the
        sim thread did not end within STOP_JOIN_S (a step or a handler stuck)."""
        self._stop.set()
        if self._watchdog.is_alive():  # first: it would declare the tokens withdrawn below
            self._watchdog.join(timeout=2.0)  # again ("devices back") while we shut down
        self._set_alive(False)
        if self._thread.is_alive():
            self._thread.join(timeout=STOP_JOIN_S)
            if self._thread.is_alive():
                log.error("sim thread still running %.0f s after stop", STOP_JOIN_S)
        while not self._commands.empty():
            command = self._commands.get_nowait()
            if command.query is not None:
                self.reply_error(command.query, P.ProtocolError("rejected", "shutting down"))
        for entity in self._entities:
            entity.undeclare()
        self._entities = []

    def sim_thread_alive(self) -> bool:
        return self._thread.is_alive()

    def _run(self) -> None:
        """The sim thread: the loop (SimLoop._run), then, with `close_rig`, the rig's close."""
        try:
            super()._run()
        finally:
            self.loop_ended_early = not self._stop.is_set()
            if self._close_rig:
                try:
                    self.rig.close()
                    self.rig_close = "closed"
                except Exception:  # reported: the device process then exits 1
                    self.rig_close = "failed"
                    log.exception("closing the rig failed")

    def wait(self, stop: threading.Event) -> None:
        while not stop.wait(0.2):
            if not self._thread.is_alive():
                log.error("sim loop ended unexpectedly")
                return

    # --- error accounting ------------------------------------------------------------------
    def count_error(self, code: str) -> None:
        with self._stats_lock:
            self.errors[code] += 1

    def reply_error(self, query: zenoh.Query, exc: Exception, goal_id: str | None = None,
                    ) -> None:
        if isinstance(exc, P.ProtocolError):
            err = exc
        elif isinstance(exc, WireclearError):
            err = P.ProtocolError("invalid", str(exc))
        else:
            err = P.ProtocolError("internal", f"{type(exc).__name__}: {exc}")
        self.count_error(err.code)
        try:
            query.reply_err(P.error_bytes(err, goal_id))
            query.drop()  # finalize now: the querier's get ends at once, not at GC time
        except Exception:  # the querier may be gone; never let that kill a handler
            log.exception("could not send the error reply")

    def reply(self, query: zenoh.Query, msg: P.Message) -> None:
        """The one reply to a query, then finalize it (each query gets exactly one reply)."""
        query.reply(query.key_expr, P.encode(msg))
        query.drop()
        with self._stats_lock:
            self.handled += 1

    def publish(self, key: str, msg: P.Message, critical: bool = False) -> None:
        """Feedback may be dropped under congestion; results (critical) block instead. In
        lockstep everything blocks and carries its sequence number on its key (attachment):
        the executive waits for the last one of each advance (devices/client/lockstep.py)."""
        if not self.lockstep:
            congestion = (zenoh.CongestionControl.BLOCK if critical
                          else zenoh.CongestionControl.DROP)
            self.session.put(key, P.encode(msg), congestion_control=congestion)
            return
        with self._count_lock:
            self._seq[key] += 1
            seq = self._window[key] = self._seq[key]
        self.session.put(key, P.encode(msg), congestion_control=zenoh.CongestionControl.BLOCK,
                         attachment=P.seq_attachment(seq))

    def publish_state(self, side: Side) -> None:
        """One arm state message on the arm's state key."""
        msg = P.arm_state_msg(side, self.rig.arm_state(side))
        if self.lockstep:
            self.publish(self.keys.arm(side, "state"), msg)
        else:
            self._publishers[side].put(P.encode(msg))

    def take_published(self) -> dict[str, int]:
        """Lockstep: the last sequence number per key published since the last call."""
        with self._count_lock:
            window, self._window = self._window, {}
        return window

    def _count_command(self) -> None:
        """A command from an executive's client has been queued or answered (lockstep)."""
        with self._count_lock:
            self.commands_received += 1

    # --- callbacks (Zenoh threads: decode, validate, enqueue; never block) ------------------
    def _payload(self, query: zenoh.Query, expect: type[M]) -> M:
        data = b"" if query.payload is None else query.payload.to_bytes()
        if not data:
            if expect in _EMPTY_OK:
                return expect()
            raise P.ProtocolError("malformed", "empty payload")
        decoded: M = P.decode(data, expect)
        return decoded

    def _query_handler(self, expect: type[M], action: Callable[[zenoh.Query, M], None],
                       in_sim_thread: bool = True) -> Callable[[zenoh.Query], None]:
        def handler(query: zenoh.Query) -> None:
            try:
                msg = self._payload(query, expect)
                if in_sim_thread:
                    self._commands.put(Command(action, query, msg))
                else:
                    action(query, msg)
            except WireclearError as exc:
                log.debug("rejected query on %s: %s", query.key_expr, exc)
                self.reply_error(query, exc)
            except Exception as exc:  # every failure becomes an error reply
                log.exception("query handler failed on %s", query.key_expr)
                self.reply_error(query, exc)
        return handler

    def _on_query(self, query: zenoh.Query) -> None:
        key = str(query.key_expr)
        relative = self.keys.relative(key)
        if relative is not None and relative.startswith("arm/"):
            try:
                self._on_arm_query(query)
            finally:  # after the command is queued (or refused): see SimLoop's lockstep
                self._count_command()
            return
        if relative == "camera/capture":
            try:
                self._routes[relative](query)
            finally:
                self._count_command()
            return
        handler = self._routes.get(relative or "")
        if handler is not None:
            handler(query)
            return
        self.reply_error(query, P.ProtocolError(
            "unknown_device", f"key {key[:80]!r}; accepted: {self.keys.root}/arm/<left|right>/"
            f"..., {', '.join(f'{self.keys.root}/{r}' for r in self._routes)}"))

    def _on_arm_query(self, query: zenoh.Query) -> None:
        goal_id = None
        try:
            raw_side, leaf = self.keys.split_arm_key(str(query.key_expr))
            side = P.check_side(raw_side)
            if leaf == "goal/trajectory":
                trajectory = self._payload(query, P.TrajectoryGoal)
                goal_id = trajectory.goal_id
                t, q = P.trajectory_arrays(trajectory)
                self._commands.put(Command(self.goals.start_trajectory, query,
                                           (side, trajectory, t, q)))
            elif leaf == "goal/gripper":
                gripper = self._payload(query, P.GripperGoal)
                goal_id = gripper.goal_id
                P.check_gripper(gripper)
                self._commands.put(Command(self.goals.start_gripper, query, (side, gripper)))
            elif leaf == "status":
                status = self._payload(query, P.StatusRequest)
                self._commands.put(Command(self.goals.status, query, (side, status.goal_id)))
            elif leaf == "cancel":
                cancel = self._payload(query, P.CancelGoal)
                self._commands.put(Command(self.goals.cancel, query, (side, cancel.goal_id)))
            else:
                raise P.ProtocolError("unknown_device", f"arm key leaf {leaf[:40]!r}; accepted: "
                                      "goal/trajectory, goal/gripper, cancel, status")
        except WireclearError as exc:
            log.debug("rejected arm query on %s: %s", query.key_expr, exc)
            self.reply_error(query, exc, goal_id)
        except Exception as exc:  # every failure becomes an error reply
            log.exception("arm query handler failed on %s", query.key_expr)
            self.reply_error(query, exc, goal_id)

    def _on_put(self, sample: zenoh.Sample) -> None:
        """Puts are accepted on <arm>/cancel only; anything else is logged and counted."""
        try:
            self._handle_put(sample)
        finally:
            self._count_command()

    def _handle_put(self, sample: zenoh.Sample) -> None:
        key = str(sample.key_expr)
        try:
            side, leaf = self.keys.split_arm_key(key)
            side = P.check_side(side)
            if leaf != "cancel":
                raise P.ProtocolError("unknown_device", f"put on {key[:80]!r}; accepted: "
                                      "<arm>/cancel (goals are queries)")
            req = P.decode(sample.payload.to_bytes(), P.CancelGoal)
            self._commands.put(Command(self.goals.cancel, None, (side, req.goal_id)))
        except P.ProtocolError as exc:
            self.count_error(exc.code)
            log.warning("bad put on %s: %s", key, exc)
        except Exception:
            self.count_error("internal")
            log.exception("put handler failed on %s", key)

    # --- actions (sim thread) ----------------------------------------------------------------
    def _do_capture(self, query: zenoh.Query, req: P.CaptureRequest) -> None:
        self.reply(query, P.capture_reply(self.rig.capture(), req.request_id))

    def _do_world(self, query: zenoh.Query, _req: P.WorldRequest) -> None:
        world = dict(self.rig.world_model())
        world.pop("wire", None)
        self.reply(query, P.WorldReply(world=world))

    def _do_diag(self, query: zenoh.Query, _req: P.DiagnosticsRequest) -> None:
        with self._stats_lock:
            errors, handled = dict(self.errors), self.handled
        self.reply(query, P.DiagnosticsReply(errors=errors, handled=handled,
                                             sim_time_s=float(self.rig.time_s),
                                             real_time_factor=self._rtf, realtime=self.realtime))

    def _do_reset(self, query: zenoh.Query, req: P.ResetRequest) -> None:
        scenario = self.parse_scenario(req.scenario)
        self.goals.abort_all("reset to a new scenario")
        self.rig.reset(scenario, spec=req.scenario)
        world = dict(self.rig.world_model())
        world.pop("wire", None)
        self.reply(query, P.SimReply(data={"scenario": _plain(scenario), "world": world,
                                           "time_s": float(self.rig.time_s)}))

    def _do_truth(self, query: zenoh.Query, _req: P.GroundTruthRequest) -> None:
        self.reply(query, P.SimReply(data=_plain(self.rig.ground_truth())))

    def _do_fault(self, query: zenoh.Query, req: P.FaultRequest) -> None:
        out = self.rig.set_fault(req.name, dict(req.params))
        self.reply(query, P.SimReply(data=_plain(out) if isinstance(out, dict)
                                     else {"name": req.name, "applied": True}))

    def _do_log(self, query: zenoh.Query, _req: P.CommandLogRequest) -> None:
        self.reply(query, P.SimReply(data=dict(self.rig.log())))

    def _do_advance(self, query: zenoh.Query, req: P.AdvanceRequest) -> None:
        """Sim thread: the lockstep loop (SimLoop._run_lockstep) steps once the commands are in."""
        if not self.lockstep:
            raise P.ProtocolError("rejected", "sim/advance: this rig runs free (start it with "
                                  "--lockstep); accepted only in lockstep")
        if not math.isfinite(req.until_s) or req.commands < 0:
            raise P.ProtocolError("invalid", f"sim/advance until_s={req.until_s!r}, commands="
                                  f"{req.commands!r}: accepted a finite time and a count >= 0")
        if self._advance is not None:
            raise P.ProtocolError("rejected", "sim/advance: one is already waiting")
        self._advance = (query, req)

    def _do_estop(self, query: zenoh.Query, req: P.EstopRequest) -> None:
        self.rig.estop(bool(req.on))
        if req.on:
            self.goals.abort_all("e-stop")
        self.reply(query, P.SimReply(data={"estop": bool(req.on)}))


def _plain(obj: object) -> Any:
    """Dataclasses and numpy values -> msgpack-friendly builtins (recursively): None, bool, int,
    float, str, lists and str-keyed dicts of them (anything else becomes its str)."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: _plain(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, dict):
        return {str(k): _plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, GoalStatus):
        return obj.value
    if obj is None or isinstance(obj, (bool, int, float, str)):
        return obj
    return str(obj)
