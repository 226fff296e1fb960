"""The sim device process (`python -m devices.server.process`, `wireclear sim`): the SimRig (or the
FakeRig for unit tests) served over Zenoh by DeviceServer until SIGINT or SIGTERM. Both are
RigBackends (devices/server/backend.py); `sim_backend` and `fake_backend` build them, typed so
that mypy checks each class against the Protocol.

Time is sim time: as fast as the machine allows while any goal runs, real time while idle, or
always real time with `--realtime`. See docs/protocol.md.
"""

from __future__ import annotations

import argparse
import logging
import os
import signal
import threading
from collections.abc import Callable

import zenoh

from devices.protocol import messages as P
from devices.protocol.session import is_tls, open_listening
from devices.security import credentials as security
from devices.server.backend import HoldingRig, RigBackend
from devices.server.device_server import WATCHDOG_S, DeviceServer
from devices.server.sim_loop import CONTROL_DT_S, FEEDBACK_PERIOD_S, STATE_PERIOD_S
from models.errors import InputError, WireclearError

__all__ = ["CONTROL_DT_S", "DEFAULT_SCENARIO", "FEEDBACK_PERIOD_S", "STATE_PERIOD_S",
           "WATCHDOG_S", "DeviceServer", "RigBackend", "fake_backend", "main", "make_rig", "serve",
           "serve_backend", "setup_logging", "sim_backend"]

DEFAULT_SCENARIO = "seed=0,thickness=0.375in,layout=horizontal"
log = logging.getLogger("wireclear.devices.server")


ParseScenario = Callable[[str], object]  # a sim/reset SPEC -> what RigBackend.reset takes


def sim_backend(scenario_spec: str, fiducial: str | None = None
                ) -> tuple[RigBackend, ParseScenario]:
    """The MuJoCo SimRig for a SPEC (drawn and settled: seconds), and its SPEC parser;
    `fiducial`: the gripper that carries the calibration plate (devices/rig/fiducial.py)."""
    from devices.rig.scenario import parse_spec  # MuJoCo only for this backend
    from devices.rig.sim import SimRig

    return SimRig(parse_spec(scenario_spec), fiducial=fiducial), parse_spec


def fake_backend(scenario_spec: str) -> tuple[RigBackend, ParseScenario]:
    """The kinematic FakeRig; a reset keeps the SPEC string as its scenario."""
    from devices.server.fake_rig import FakeRig

    return FakeRig(scenario_spec), str


def via_drivers_backend(scenario_spec: str) -> tuple[RigBackend, ParseScenario]:
    """The SimRig behind emulated Dynamixel buses and an emulated D435i, served through the
    real drivers (devices.drivers.via_drivers); wall-clock time."""
    from devices.drivers.via_drivers import via_drivers_backend as build

    rig, parse = build(scenario_spec)
    return rig, parse


BACKENDS = ("sim", "fake", "via-drivers")


def make_rig(backend: str, scenario_spec: str, fiducial: str | None = None
             ) -> tuple[RigBackend, ParseScenario]:
    if backend == "fake":
        return fake_backend(scenario_spec)
    if backend == "via-drivers":
        return via_drivers_backend(scenario_spec)
    return sim_backend(scenario_spec, fiducial)


def serve(scenario_spec: str, endpoint: str, rig_id: str = P.DEFAULT_RIG_ID,
          realtime: bool = False, backend: str = "sim",
          ready: Callable[[str], None] | None = None, parent_watch: bool = False,
          fiducial: str | None = None, lockstep: bool = False) -> int:
    """Run the device process until SIGINT or SIGTERM (or, with `parent_watch`, until stdin
    closes: the launching process died); bad input raises InputError. `lockstep`: sim time
    advances only when the executive asks (docs/lockstep.md)."""
    if lockstep and (realtime or backend == "via-drivers"):
        raise InputError("lockstep", f"with backend={backend!r}, realtime={realtime}",
                         "lockstep on the sim backend, without --realtime (the drivers and "
                         "--realtime run on the wall clock)")
    # the drivers run on the wall clock: their servos stream set points in real time
    return serve_backend(lambda: make_rig(backend, scenario_spec, fiducial), endpoint, rig_id,
                         realtime or backend == "via-drivers", ready, parent_watch,
                         scenario_spec, lockstep=lockstep)


def serve_backend(build: Callable[[], tuple[RigBackend, ParseScenario]], endpoint: str,
                  rig_id: str = P.DEFAULT_RIG_ID, realtime: bool = False,
                  ready: Callable[[str], None] | None = None, parent_watch: bool = False,
                  scenario_spec: str = "", lockstep: bool = False) -> int:
    """Serve the rig `build()` makes (the sim, or the real rig's drivers: `wireclear rig
    serve`) with the same protocol, auth and ACL, until SIGINT or SIGTERM; 0 after a clean
    shutdown (the rig closed by the sim thread), 1 when it was not."""
    stop = threading.Event()
    previous = {sig: signal.signal(sig, lambda *_: stop.set())
                for sig in (signal.SIGINT, signal.SIGTERM)}
    if parent_watch:
        threading.Thread(target=_stop_at_stdin_eof, args=(stop,), name="parent-watch",
                         daemon=True).start()
    server: DeviceServer | None = None
    code = 0
    try:
        P.Keys(rig_id)  # a bad rig id fails before anything is built
        rig, parse = build()
        try:
            try:
                session = open_listening(endpoint)
            except zenoh.ZError as exc:
                raise InputError("endpoint", endpoint,
                                 f"a free local port and readable credentials ({exc})") from None
            creds = security.local()
            log.info("access: user/password (%s) and ACL, commands for %s only%s",
                     creds.users_file, creds.user, "; mutual TLS" if is_tls(endpoint) else "")
            # the sim thread closes the rig once stopped: SimRig's GL contexts are freed on the
            # thread that rendered with them (EGL_BAD_ACCESS from any other one that has them)
            server = DeviceServer(rig, session, rig_id, realtime, parse,
                                  scenario_spec=scenario_spec,
                                  on_executive_lost=rig.hold if isinstance(rig, HoldingRig)
                                  else None, close_rig=True, lockstep=lockstep)
            try:
                server.start()
                if ready is not None:
                    ready(f"ready {endpoint} {server.keys.root}")
                server.wait(stop)
            finally:
                server.stop()
                session.close()
            code = _shutdown_code(server)
        finally:
            if server is None or (server.rig_close == "pending"
                                  and not server.sim_thread_alive()):
                rig.close()  # the sim thread never ran: free here (nothing rendered)
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    return code


def _shutdown_code(server: DeviceServer) -> int:
    """0 for a clean shutdown; 1 (the reason logged) when the sim thread did not stop in time,
    the rig's close failed or the sim loop had died before: the launcher reports a non-zero
    exit (executive.runtime.launch)."""
    if server.sim_thread_alive():
        log.error("shutdown: the sim thread did not stop; the rig was not closed")
        return 1
    if server.rig_close == "failed":
        log.error("shutdown: closing the rig failed (above)")
        return 1
    if server.loop_ended_early:
        log.error("shutdown: the sim loop had ended before the stop (above)")
        return 1
    return 0


def _stop_at_stdin_eof(stop: threading.Event) -> None:
    """The launcher holds our stdin pipe; EOF means it is gone, so no orphan keeps running."""
    try:  # os.read on the raw fd: a buffered sys.stdin would abort the interpreter at exit
        while os.read(0, 4096):
            pass
    except (OSError, ValueError):
        log.warning("stdin unreadable; treating it as the launcher gone")
    log.warning("launcher gone (stdin closed): shutting down")
    stop.set()


def setup_logging(level: str) -> None:
    """Log wireclear's own messages at `level` to stderr; other libraries stay at WARNING."""
    logger = logging.getLogger("wireclear")
    if not logger.handlers:
        handler = logging.StreamHandler()
        handler.setFormatter(logging.Formatter("%(asctime)s %(name)s %(levelname)s %(message)s"))
        logger.addHandler(handler)
    logger.setLevel(level.upper())


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m devices.server.process",
                                     description="The simulated rig's device process.")
    parser.add_argument("--scenario", default=DEFAULT_SCENARIO)
    parser.add_argument("--endpoint", required=True,
                        help="listen endpoint, tcp/127.0.0.1:PORT (tls/...: mutual TLS); the "
                             "credential directory comes from $WIRECLEAR_CREDENTIALS")
    parser.add_argument("--rig-id", default=P.DEFAULT_RIG_ID)
    parser.add_argument("--realtime", action="store_true")
    parser.add_argument("--lockstep", action="store_true",
                        help="sim time advances only on the executive's sim/advance")
    parser.add_argument("--backend", choices=BACKENDS, default="sim")
    parser.add_argument("--log-level", default="INFO")
    parser.add_argument("--fiducial", choices=("left", "right"), default=None,
                        help="mount the calibration plate on this gripper (wireclear calibrate)")
    parser.add_argument("--parent-watch", action="store_true",
                        help="exit when stdin closes (the launcher died)")
    args = parser.parse_args(argv)
    setup_logging(args.log_level)
    try:
        return serve(args.scenario, args.endpoint, args.rig_id, args.realtime, args.backend,
                     ready=lambda line: print(line, flush=True), parent_watch=args.parent_watch,
                     fiducial=args.fiducial, lockstep=args.lockstep)
    except WireclearError as exc:
        print(f"error: {exc}", flush=True)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
