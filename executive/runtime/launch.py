"""Launch the simulated rig as a device process, and connect the executive's clients to a rig.

`start_sim` runs `python -m devices.server.process ...` as a subprocess listening on a
loopback endpoint and returns once all three devices (left, right, camera) show their
liveliness tokens. `connect` opens one Zenoh session to an endpoint and returns the client
bundle. Neither knows, beyond the sim control it may add, whether the devices are simulated.

Both use the local credential (devices/security/credentials.py), created on first use: the child
gets the credential directory in its environment (`WIRECLEAR_CREDENTIALS`), never a secret on its
command line. A `tls/` endpoint adds mutual TLS with the local CA's certificates.
docs/security.md.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, cast

import zenoh

from devices.client.interfaces import SIDES, Side
from devices.client.lockstep import CountingSession, LockstepLink
from devices.client.zenoh_clients import (
    ZenohArmClient,
    ZenohCameraClient,
    ZenohRigInfo,
    ZenohSimControl,
)
from devices.protocol import messages as P
from devices.protocol.session import check_endpoint, free_endpoint, is_tls, open_connecting
from devices.security import credentials as security
from models.errors import WireclearError

START_TIMEOUT_S = 120.0  # compiling the MuJoCo scene and the first render take a while
STOP_TIMEOUT_S = 20.0  # the device process's own stop waits up to 10 s for its sim thread
EXIT_LINES = 20  # the device process's last output lines kept with a non-zero exit


class LaunchError(WireclearError):
    """The device process did not come up (or died); the message carries its last output."""


@dataclass(frozen=True)
class RigExit:
    """How the device process ended when the launcher stopped it (or found it gone)."""

    code: int | None  # its exit code; negative: the signal that ended it; None: still running
    output: tuple[str, ...]  # its last lines of output (stdout and stderr)
    killed: bool = False  # it did not stop on SIGINT within STOP_TIMEOUT_S: SIGKILLed

    @property
    def clean(self) -> bool:
        return self.code == 0 and not self.killed

    def to_json(self) -> dict[str, Any]:
        return {"code": self.code, "killed": self.killed, "output": list(self.output)}

    def warning(self) -> str:
        """One line for stderr."""
        how = ("was killed after not stopping on SIGINT" if self.killed else
               "is still running" if self.code is None else
               f"ended by signal {-self.code}" if self.code < 0 else
               f"exited with code {self.code}")
        last = next((line.strip() for line in reversed(self.output) if line.strip()), "")
        return (f"warning: the rig's device process {how}"
                + (f"; last output: {last[:160]}" if last else "")
                + " (the record's result.json: rig_exit)")


def record_rig_exit(record: Path, rig_exit: RigExit) -> dict[str, Any]:
    """Add a device process's unclean exit to a mission record: `rig_exit` in result.json and
    a `rig_exit` event as the trace's last line; returns what it added (for --json)."""
    from executive.runtime.record import write_json_atomic  # noqa: PLC0415 (cv2, py_trees)

    entry = rig_exit.to_json()
    path = record / "result.json"
    if path.exists():
        write_json_atomic(path, {**json.loads(path.read_text()), "rig_exit": entry})
    trace = record / "trace.jsonl"
    if trace.exists():
        with open(trace, "a", encoding="utf-8") as fh:
            fh.write(json.dumps({"event": "rig_exit", **entry}, separators=(",", ":")) + "\n")
    return entry


class SimProcess:
    """A running device process. Context manager; `.stop()` is SIGINT, then SIGKILL, and
    checks how it ended (`exit`: a non-zero one is warned about on stderr, in one line)."""

    def __init__(self, proc: subprocess.Popen[str], endpoint: str, rig_id: str,
                 identity: security.Identity | None = None) -> None:
        self.proc = proc
        self.endpoint = endpoint
        self.rig_id = rig_id
        self.identity = identity  # the executive identity the device process accepts
        self._output: list[str] = []
        self._ready = threading.Event()
        self.exit: RigExit | None = None  # set by the first stop()
        self._deliberate = False  # kill(): a crash on purpose, not reported
        self._reader = threading.Thread(target=self._read, name="sim-output", daemon=True)
        self._reader.start()

    def _read(self) -> None:
        if self.proc.stdout is None:
            return
        for line in self.proc.stdout:
            self._output.append(line.rstrip())
            del self._output[:-200]
            if line.startswith("ready "):  # printed by devices.server.process once it listens
                self._ready.set()

    def output(self) -> str:
        return "\n".join(self._output[-20:])

    @property
    def pid(self) -> int:
        return self.proc.pid

    def running(self) -> bool:
        return self.proc.poll() is None

    def wait_ready(self, timeout_s: float) -> None:
        keys = P.Keys(self.rig_id)
        session = open_connecting(self.endpoint, self.identity)
        seen: set[str] = set()
        lock = threading.Lock()

        def on_token(sample: zenoh.Sample) -> None:
            with lock:
                if sample.kind == zenoh.SampleKind.PUT:
                    seen.add(str(sample.key_expr).rsplit("/", 1)[-1])

        sub = session.liveliness().declare_subscriber(keys.alive_all(), on_token, history=True)
        try:
            deadline = time.monotonic() + timeout_s
            while time.monotonic() < deadline:
                with lock:  # tokens alone could be another process's on the same endpoint
                    if seen >= set(P.DEVICES) and self._ready.is_set() and self.running():
                        return
                if not self.running():
                    raise LaunchError(f"device process exited with code {self.proc.returncode}:"
                                      f" {self.output()}")
                time.sleep(0.05)
            raise LaunchError(f"devices {sorted(set(P.DEVICES) - seen)} not alive after "
                              f"{timeout_s:g} s: {self.output()}")
        finally:
            sub.undeclare()
            session.close()

    def stop(self) -> int | None:
        """SIGINT (clean shutdown: tokens undeclared), then SIGKILL after STOP_TIMEOUT_S; the
        exit code. A device process that exits 0 shut down cleanly (its rig closed); anything
        else (an error, a signal, a SIGKILL here, or a process that had died already) goes to
        `exit` and to stderr as one warning line; `record_rig_exit` puts it in a record.

        The process also exits by itself when its stdin pipe closes, i.e. when this (launching)
        process dies without calling stop()."""
        killed = False
        if self.running():
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(STOP_TIMEOUT_S)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                killed = True
                try:
                    self.proc.wait(STOP_TIMEOUT_S)
                except subprocess.TimeoutExpired:
                    pass  # unkillable (D state): reported as still running
        self._reader.join(timeout=2.0)
        if self.exit is None:
            self.exit = RigExit(self.proc.poll(), tuple(self._output[-EXIT_LINES:]), killed)
            if not self.exit.clean and not self._deliberate:
                print(self.exit.warning(), file=sys.stderr, flush=True)
        return self.proc.returncode

    def unclean_exit(self) -> RigExit | None:
        """After stop(): how the process ended if not cleanly (kill() aside), else None."""
        if self.exit is None or self.exit.clean or self._deliberate:
            return None
        return self.exit

    def kill(self) -> None:
        """SIGKILL, as a crash would (tests of liveliness); not reported as unclean."""
        if self.running():
            self._deliberate = True
            self.proc.kill()
            self.proc.wait(STOP_TIMEOUT_S)

    def __enter__(self) -> SimProcess:
        return self

    def __exit__(self, *_exc: Any) -> None:
        self.stop()


def start_sim(scenario_spec: str, endpoint: str | None = None, realtime: bool = False,
              rig_id: str = P.DEFAULT_RIG_ID, backend: str = "sim",
              timeout_s: float = START_TIMEOUT_S, tls: bool = False,
              credentials_dir: Path | None = None, fiducial: str | None = None,
              lockstep: bool = False) -> SimProcess:
    """Start the device process and wait until left, right and camera are alive.

    With no endpoint, a free loopback port (tls/ if `tls`). The local credential (in
    `credentials_dir`, default `security.default_dir()`) is created first if missing, so that
    this process and the child agree on it; the child finds it through its environment.
    `fiducial` ("left" | "right") mounts the calibration plate on that gripper. `lockstep`: the
    sim advances only when the executive asks (connect with lockstep=True; docs/lockstep.md)."""
    endpoint = check_endpoint(endpoint) if endpoint else free_endpoint(
        scheme="tls" if tls else "tcp")
    creds = security.local(credentials_dir)
    identity = creds.executive(is_tls(endpoint))  # creates the certificates if tls and missing
    cmd = [sys.executable, "-m", "devices.server.process", "--scenario", scenario_spec,
           "--endpoint", endpoint, "--rig-id", rig_id, "--backend", backend, "--parent-watch"]
    if realtime:
        cmd.append("--realtime")
    if lockstep:
        cmd.append("--lockstep")
    if fiducial is not None:
        cmd += ["--fiducial", fiducial]
    env = dict(os.environ)
    env.setdefault("MUJOCO_GL", "egl")
    env[security.ENV_DIR] = str(creds.directory)
    proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, env=env)  # stdin: see stop()
    sim = SimProcess(proc, endpoint, rig_id, identity)
    try:
        sim.wait_ready(timeout_s)
    except BaseException:
        sim.stop()
        raise
    return sim


@dataclass
class Devices:
    """The executive's handles on one rig. `sim` is for evaluation only; skills never get it."""

    session: zenoh.Session
    arms: dict[Side, ZenohArmClient]
    camera: ZenohCameraClient
    world_model: dict[str, Any]
    info: ZenohRigInfo
    sim: ZenohSimControl | None = None
    _closed: bool = field(default=False, repr=False)
    token: zenoh.LivelinessToken | None = None  # the executive's: a real rig holds without it
    # a lockstep rig's advance (connect(lockstep=True)); None: the rig runs on its own clock
    lockstep: LockstepLink | None = None

    def pause(self, dt_s: float) -> None:
        """Let `dt_s` pass outside a mission (calibration's waits): wall time, or on a lockstep
        rig that much sim time."""
        if self.lockstep is None:
            time.sleep(dt_s)
        else:
            self.lockstep.step(dt_s)

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        if self.token is not None:
            self.token.undeclare()
        for arm in self.arms.values():
            arm.disconnect()
        self.camera.disconnect()
        self.session.close()

    def __enter__(self) -> Devices:
        return self

    def __exit__(self, *_exc: Any) -> None:
        self.close()


def connect(endpoint: str, rig_id: str = P.DEFAULT_RIG_ID, sim_control: bool = True,
            timeout_s: float = 10.0, identity: security.Identity | None = None,
            fetch_world: bool = True, lockstep: bool = False) -> Devices:
    """Open a session to `endpoint`, connect the arm and camera clients, fetch the world model
    (unless `fetch_world` is False: the executive has a world file, and never asks the rig's
    `world` key; `Devices.world_model` is then empty and the arms' first states tell that
    the rig is there).

    `identity` defaults to the local executive credential (`SimProcess.identity` is the one
    a process from `start_sim` accepts). Raises LaunchError if the world model does not arrive
    within `timeout_s` (which is also what a refused credential looks like: Zenoh gives no
    reason to the peer it refuses). `lockstep`: the rig was started with --lockstep; the
    clients' traffic is counted and `Devices.lockstep` advances the rig (docs/lockstep.md).
    """
    session = open_connecting(check_endpoint(endpoint), identity)
    try:
        counting = CountingSession(session, P.Keys(rig_id)) if lockstep else None
        # the clients take the counting session where it exists (it passes everything through)
        client_session = cast(zenoh.Session, counting) if counting is not None else session
        arms = {side: ZenohArmClient(client_session, side, rig_id) for side in SIDES}
        camera = ZenohCameraClient(client_session, rig_id)
        for device in (*arms.values(), camera):
            device.connect()
        info = ZenohRigInfo(session, rig_id)
        deadline = time.monotonic() + timeout_s
        world: dict[str, Any] = {}
        while fetch_world:
            try:
                world = info.world_model(timeout_s=min(2.0, timeout_s))
                break
            except P.ProtocolError as exc:
                if exc.code != "no_reply" or time.monotonic() > deadline:
                    hint = (" (unreachable, or this identity was refused: see docs/security.md)"
                            if exc.code == "no_reply" else "")
                    raise LaunchError(f"world model from {endpoint}: {exc}{hint}") from None
                time.sleep(0.1)
        sim = ZenohSimControl(session, rig_id) if sim_control else None
        token = session.liveliness().declare_token(P.Keys(rig_id).executive_alive())
        link = LockstepLink(counting) if counting is not None else None
        return Devices(session, arms, camera, world, info, sim, token=token, lockstep=link)
    except BaseException:
        session.close()
        raise
