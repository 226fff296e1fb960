"""The live view: the mission record's channels served over the Foxglove WebSocket protocol
while the mission runs (`wireclear mission run --live [--live-port 8765]`).

foxglove-sdk's server (`foxglove.start_server`, protocol `foxglove.sdk.v1`): it runs on threads of
its own (Rust), so logging a message from a tick is a copy into its queue and never waits for a
client; a slow client loses the oldest data messages, never the tick loop's time. It gets the
very bytes the MCAP file gets (executive.runtime.mcap_record.MissionStream writes both), so the
live view and the record show the same thing. A client that subscribes late is sent the latest
message of the latched channels (the world, the robot model, the camera calibrations), which
were published once, at the start.

It listens on the loopback interface only: it has no authentication (unlike the Zenoh rig
connection, docs/security.md); view a remote rig's mission through an SSH tunnel.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

import foxglove
import foxglove.websocket

from executive.runtime.foxglove_schemas import schema_bytes

if TYPE_CHECKING:
    from executive.runtime.mcap_record import ChannelSpec

DEFAULT_PORT = 8765
HOST = "127.0.0.1"
log = logging.getLogger(__name__)


class LiveServerError(RuntimeError):
    """The live server could not start (the port is taken, say)."""


class LiveServer:
    """A Foxglove WebSocket server with one channel per record channel (a MissionStream sink).
    `start` binds the port at once (0: any free port, see `port`); `stop` closes it."""

    name = "live view"

    def __init__(self, server: foxglove.websocket.WebSocketServer, context: foxglove.Context,
                 listener: _Listener) -> None:
        self._server = server
        self._context = context
        self._listener = listener
        self._channels: dict[str, foxglove.Channel] = {}
        self._lock = threading.Lock()

    @classmethod
    def start(cls, port: int = DEFAULT_PORT, host: str = HOST) -> LiveServer:
        context = foxglove.Context()
        listener = _Listener()
        try:
            server = foxglove.start_server(name="wireclear mission", host=host, port=port,
                                           context=context, server_listener=listener)
        except RuntimeError as exc:  # FoxgloveError: Failed to bind port ...
            raise LiveServerError(f"live view on {host}:{port}: {exc}") from None
        live = cls(server, context, listener)
        listener.owner = live
        return live

    @property
    def port(self) -> int:
        return int(self._server.port)

    @property
    def url(self) -> str:
        return f"ws://{HOST}:{self.port}"

    # ---- the MissionStream sink --------------------------------------------------------
    def begin(self, channels: Sequence[ChannelSpec],
              latest: Callable[[str], tuple[int, bytes] | None]) -> None:
        """Advertise `channels` (a channel of an earlier mission on the same server is closed
        first); `latest(topic)` gives what a late subscriber to a latched channel is sent."""
        with self._lock:
            for channel in self._channels.values():
                channel.close()
            self._channels = {}
            for spec in channels:
                schema = foxglove.Schema(name=spec.schema, encoding="jsonschema",
                                         data=schema_bytes(spec.schema))
                self._channels[spec.topic] = foxglove.Channel(
                    spec.topic, schema=schema, message_encoding="json", context=self._context,
                    metadata={"doc": spec.doc})
            self._listener.latched = {s.topic for s in channels if s.latched}
            self._listener.latest = latest

    def write(self, topic: str, log_time_ns: int, publish_time_ns: int, data: bytes) -> None:
        channel = self._channels.get(topic)
        if channel is not None:
            channel.log(data, log_time=log_time_ns)

    def end(self) -> None:
        """The mission is over: the channels stay advertised (a viewer keeps the last state)
        until `stop` or the next mission's `begin`."""

    # ---- the server --------------------------------------------------------------------
    def wait_for_subscriber(self, topic: str, timeout_s: float) -> bool:
        """True once a client has subscribed to `topic` (within `timeout_s`)."""
        return self._listener.subscribed(topic).wait(timeout_s)

    def stop(self) -> None:
        with self._lock:
            for channel in self._channels.values():
                channel.close()
            self._channels = {}
        self._server.stop()


class _Listener(foxglove.websocket.ServerListener):
    """foxglove's ServerListener: notes subscriptions and re-sends a latched channel's latest
    message to whoever subscribes to it (the first message went out before they connected)."""

    def __init__(self) -> None:
        self.owner: LiveServer | None = None
        self.latched: set[str] = set()
        self.latest: Callable[[str], tuple[int, bytes] | None] = lambda topic: None
        self._events: dict[str, threading.Event] = {}
        self._lock = threading.Lock()

    def subscribed(self, topic: str) -> threading.Event:
        with self._lock:
            return self._events.setdefault(topic, threading.Event())

    # called on the server's threads: never raise into them
    def on_subscribe(self, client: foxglove.websocket.Client,
                     channel: foxglove.websocket.ChannelView) -> None:
        topic = str(channel.topic)
        try:
            if topic in self.latched and self.owner is not None:
                last = self.latest(topic)
                if last is not None:
                    self.owner.write(topic, last[0], last[0], last[1])
        except Exception as exc:  # noqa: BLE001 - a viewer's subscription never stops a mission
            log.warning("live view: could not re-send %s to a new subscriber: %s", topic, exc)
        self.subscribed(topic).set()
