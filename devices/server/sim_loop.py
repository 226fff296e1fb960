"""The device server's sim thread: runs queued commands between steps, steps the rig in sim time
(fast while goals run, real time while idle, or always real time with --realtime), polls goals
and publishes arm state. Mixed into DeviceServer (devices/server/device_server.py), whose
attributes it uses: rig, goals, realtime, lockstep, dt_s, _commands, _stop, _heartbeat,
_publishers, _rtf, _advance, commands_received.

In lockstep (docs/lockstep.md) sim time stands still until the executive asks for
`sim/advance`: the loop answers commands as they come, and steps to the advance's time only once
every command the executive had sent before it has arrived. Then it publishes each arm's state,
stamped with that time, and replies with the count of messages it published per key, for which
the executive waits. Each command so takes effect at the sim time it was sent at, and the
executive sees the same messages at the same ticks: a seed gives one mission.
"""

from __future__ import annotations

import logging
import queue
import threading
import time
from collections.abc import Callable

import zenoh

from devices.client.interfaces import SIDES, Side
from devices.protocol import messages as P
from devices.server.backend import RigBackend
from devices.server.commands import Command, GoalBook
from models.errors import WireclearError

log = logging.getLogger("wireclear.devices.server")

CONTROL_DT_S = 0.005  # sim time advanced per loop iteration [s]
STATE_PERIOD_S = 0.01  # arm state publication period in sim time [s]
MIN_PUBLISH_WALL_S = 0.004  # at most one state message per arm per 4 ms of wall time
FEEDBACK_PERIOD_S = 0.05  # feedback period in sim time [s]
MAX_LAG_S = 0.25  # --realtime: re-anchor the clock when the sim falls this far behind
LOCKSTEP_POLL_S = 0.05  # lockstep: the loop's wait for a command (its heartbeat)


class SimLoop:
    rig: RigBackend
    goals: GoalBook
    realtime: bool
    lockstep: bool
    _advance: tuple[zenoh.Query, P.AdvanceRequest] | None
    commands_received: int
    dt_s: float
    _commands: queue.SimpleQueue[Command]
    _stop: threading.Event
    _heartbeat: float
    _publishers: dict[Side, zenoh.Publisher]
    _rtf: float

    def reply_error(self, query: zenoh.Query, exc: Exception, goal_id: str | None = None,
                    ) -> None:
        raise NotImplementedError  # provided by DeviceServer

    def count_error(self, code: str) -> None:
        raise NotImplementedError  # provided by DeviceServer

    def publish_state(self, side: Side) -> None:
        raise NotImplementedError  # provided by DeviceServer

    def reply(self, query: zenoh.Query, msg: P.Message) -> None:
        raise NotImplementedError  # provided by DeviceServer

    def take_published(self) -> dict[str, int]:
        raise NotImplementedError  # provided by DeviceServer

    def _run_commands(self, first: Command | None) -> None:
        command = first
        while command is not None:
            try:
                command.action(command.query, command.payload)
            except WireclearError as exc:  # a refusal: answer it (or count it) and go on
                log.debug("handler %s refused: %s", _name(command.action), exc)
                self._fail(command, exc)
            except Exception as exc:  # a failing handler answers with an error and we go on
                log.exception("handler %s failed", _name(command.action))
                self._fail(command, exc)
            try:
                command = self._commands.get_nowait()
            except queue.Empty:
                command = None

    def _fail(self, command: Command, exc: Exception) -> None:
        if command.query is not None:
            self.reply_error(command.query, exc, _goal_id(command.payload))
        else:
            self.count_error(exc.code if isinstance(exc, P.ProtocolError) else "internal")

    def _run(self) -> None:
        if self.lockstep:
            self._run_lockstep()
            return
        wall0, sim0 = time.monotonic(), float(self.rig.time_s)
        next_state = next_feedback = prev_sim = sim0
        last_pub_wall = 0.0
        rtf_wall, rtf_sim = wall0, sim0
        while not self._stop.is_set():
            self._heartbeat = time.monotonic()
            try:
                self._run_commands(None if self._commands.empty() else self._commands.get())
                fast = not self.realtime and self.goals.any_active()
                if not fast:
                    wait_s = (wall0 + (float(self.rig.time_s) - sim0)) - time.monotonic()
                    if wait_s < -MAX_LAG_S:
                        wall0, sim0 = time.monotonic(), float(self.rig.time_s)
                    elif wait_s > 0:
                        try:
                            self._run_commands(self._commands.get(timeout=wait_s))
                        except queue.Empty:
                            pass
                        continue  # re-evaluate pacing after the commands
                else:
                    wall0, sim0 = time.monotonic(), float(self.rig.time_s)
                self.rig.step(self.dt_s)
                now_sim, now_wall = float(self.rig.time_s), time.monotonic()
                if now_sim < prev_sim:  # a reset restarted sim time
                    next_state = next_feedback = now_sim
                    rtf_wall, rtf_sim = now_wall, now_sim
                prev_sim = now_sim
                if now_sim >= next_feedback:
                    next_feedback = now_sim + FEEDBACK_PERIOD_S
                    self.goals.poll(feedback=True)
                else:
                    self.goals.poll(feedback=False)
                if now_sim >= next_state and now_wall - last_pub_wall >= MIN_PUBLISH_WALL_S:
                    next_state, last_pub_wall = now_sim + STATE_PERIOD_S, now_wall
                    for side in SIDES:
                        self.publish_state(side)
                if now_wall - rtf_wall >= 1.0:
                    self._rtf = (now_sim - rtf_sim) / (now_wall - rtf_wall)
                    rtf_wall, rtf_sim = now_wall, now_sim
            except Exception:  # the loop survives a failing step; count it and go on
                self.count_error("internal")
                log.exception("sim loop iteration failed")
                time.sleep(0.01)


    def _run_lockstep(self) -> None:
        next_feedback = float(self.rig.time_s)
        while not self._stop.is_set():
            self._heartbeat = time.monotonic()
            try:
                self._run_commands(self._commands.get(timeout=LOCKSTEP_POLL_S))
            except queue.Empty:
                pass
            if self._advance is None:
                continue
            query, req = self._advance
            if self.commands_received < req.commands:
                continue  # a command sent before the advance is still on its way
            self._advance = None
            try:
                if not self._commands.empty():  # what arrived with the last count runs first
                    self._run_commands(self._commands.get_nowait())
                next_feedback = min(next_feedback, float(self.rig.time_s))
                # whole control steps: an `until_s` between two steps ends on the later one
                while float(self.rig.time_s) < req.until_s - 1e-9:
                    self.rig.step(self.dt_s)
                    now_sim = float(self.rig.time_s)
                    feedback = now_sim >= next_feedback
                    if feedback:
                        next_feedback = now_sim + FEEDBACK_PERIOD_S
                    self.goals.poll(feedback=feedback)
                for side in SIDES:
                    self.publish_state(side)
                self.reply(query, P.AdvanceReply(time_s=float(self.rig.time_s),
                                                 published=self.take_published()))
            except Exception as exc:  # the loop survives a failing step; the advance says so
                self.count_error("internal")
                log.exception("lockstep advance failed")
                self.reply_error(query, exc)


def _name(action: Callable[..., object]) -> str:
    return str(getattr(action, "__name__", type(action).__name__))


def _goal_id(payload: object) -> str | None:
    if isinstance(payload, tuple) and len(payload) > 1:
        return getattr(payload[1], "goal_id", None)
    return None
