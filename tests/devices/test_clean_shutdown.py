"""Clean shutdown of the MuJoCo device process after captures (issue 22).

The reproduction: `MUJOCO_GL=egl wireclear sim --endpoint tcp/127.0.0.1:PORT` (or the
launcher's `python -m devices.server.process ...`), a client takes captures over Zenoh
(`camera/capture`), then SIGINT (Ctrl-C, the launcher's stop) or SIGTERM. Before e90ea2a the
process exited 1 with a 35-line traceback ending in `EGLError(err = EGL_BAD_ACCESS,
baseOperation = eglMakeCurrent)` from DepthSegRenderer.close: the main thread tried to make
current the depth renderer's EGL context, which the sim thread still had current. Now the
renderers release their context after every render, and the sim thread itself closes the rig
once it stopped (devices/server/process.py), so the context is freed where it rendered.

Each case: the process, two captures, a reset (which closes and rebuilds the renderers in the
sim thread), a third capture, then the signal: exit 0, nothing logged as an error, no
traceback, and the devices not declared back during the shutdown. Without MuJoCo: the serving
loop closes the rig in its sim thread, and a close that fails is exit 1."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading

import pytest

from devices.client.interfaces import GoalStatus
from devices.protocol import messages as P
from devices.protocol.session import free_endpoint
from devices.server.fake_rig import FakeRig
from devices.server.process import serve_backend
from executive.runtime.launch import SimProcess, connect
from tests.waiting import waiters

pytestmark = pytest.mark.timeout(240)

SPEC = "seed=11,thickness=0.25in,layout=vertical,sensing=ideal"
COMMANDS = {
    "wireclear sim": ["-m", "executive.cli.main", "sim"],
    "device process": ["-m", "devices.server.process"],  # what executive.runtime.launch starts
}
wait_until, wait_done = waiters(60.0)


def capture(dev: object) -> None:
    handle = dev.camera.request_capture()  # type: ignore[attr-defined]
    assert wait_done(handle) is GoalStatus.SUCCEEDED, handle.snapshot()
    assert dev.camera.take_frame(handle) is not None  # type: ignore[attr-defined]


@pytest.mark.sim
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
@pytest.mark.parametrize("command", list(COMMANDS))
def test_exit_0_without_a_traceback_after_captures(command: str, sig: signal.Signals) -> None:
    endpoint = free_endpoint()
    proc = subprocess.Popen([sys.executable, *COMMANDS[command], "--endpoint", endpoint,
                             "--scenario", SPEC], stdin=subprocess.DEVNULL,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            env=dict(os.environ, MUJOCO_GL="egl"))
    sim = SimProcess(proc, endpoint, P.DEFAULT_RIG_ID)
    try:
        sim.wait_ready(120.0)
        with connect(endpoint) as dev:
            capture(dev)
            capture(dev)
            assert dev.sim is not None
            dev.sim.reset(SPEC)
            capture(dev)
            proc.send_signal(sig)
            code = proc.wait(60.0)
        sim._reader.join(10.0)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(10.0)
    output = "\n".join(sim._output)
    assert code == 0, output
    for bad in ("Traceback", "EGL", " ERROR ", "devices back"):
        assert bad not in output, output


class ClosingRig(FakeRig):
    """A FakeRig that records where it was closed, and can fail to."""

    def __init__(self, fail: bool) -> None:
        super().__init__("seed=0")
        self.fail = fail
        self.closed_in: list[str] = []

    def close(self) -> None:
        self.closed_in.append(threading.current_thread().name)
        if self.fail:
            raise RuntimeError("injected close failure")


@pytest.mark.parametrize("fail, code", [(False, 0), (True, 1)], ids=["clean", "close fails"])
def test_the_sim_thread_closes_the_rig_and_a_failed_close_is_exit_1(fail: bool, code: int,
                                                                     caplog) -> None:
    rig = ClosingRig(fail)
    got = serve_backend(lambda: (rig, str), free_endpoint(),
                        ready=lambda _line: os.kill(os.getpid(), signal.SIGINT))
    assert got == code
    assert rig.closed_in == ["sim-loop"]  # once, on the thread that stepped (and rendered)
    assert ("closing the rig failed" in caplog.text) == fail
