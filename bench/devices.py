"""Devices over Zenoh on loopback: command round trip, capture transfer, sim speed.

Runs the real device process (`start_sim`, SimRig in a subprocess) and measures from the
executive's side:
- goal round trip: a gripper goal sent until its accept reply updates the handle, with the arms
  idle and while the other arm executes a trajectory (target <= 2 ms median);
- a bare query round trip (diagnostics, answered on Zenoh's thread) as the transport baseline;
- capture: request to decoded RGBDFrame with the real rig (render + noise + encode + transfer +
  decode; target <= 300 ms), and the same with an in-process FakeRig server, whose capture costs
  nothing, so its time is the transfer of a full 1920x1080 RGB + 1280x720 depth pair;
- sim speed while a trajectory executes: sim seconds per wall second (target >= 5x), and the
  same with --realtime (should be 1).
Nothing here asserts on time.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np

from devices.client.interfaces import GoalHandle, GoalStatus, JointTrajectory
from devices.client.zenoh_clients import ZenohCameraClient
from devices.protocol.session import free_endpoint, open_connecting, open_listening
from devices.server.fake_rig import FakeRig
from devices.server.process import DeviceServer
from executive.runtime.launch import connect, start_sim

NAME = "devices"
SCENARIO = "seed=7,thickness=0.375in,layout=horizontal"
TARGETS = {"goal_rtt_ms": 2.0, "capture_ms": 300.0, "real_time_factor": 5.0}


def _stats(samples_ms: list[float]) -> dict[str, float]:
    arr = np.asarray(samples_ms)
    return {"median_ms": round(float(np.median(arr)), 3),
            "p95_ms": round(float(np.percentile(arr, 95)), 3), "n": len(samples_ms)}


def _wait(pred: Callable[[], bool], timeout_s: float = 30.0) -> None:
    deadline = time.monotonic() + timeout_s
    while not pred() and time.monotonic() < deadline:
        time.sleep(0.0002)


def _accept_ms(send: Callable[[], GoalHandle]) -> float:
    t0 = time.perf_counter()
    handle = send()
    _wait(lambda: handle.snapshot().status is not GoalStatus.PENDING, 5.0)
    return (time.perf_counter() - t0) * 1e3


def _capture_ms(camera: ZenohCameraClient) -> float:
    t0 = time.perf_counter()
    handle = camera.request_capture()
    _wait(lambda: handle.snapshot().status.done)
    if camera.take_frame(handle) is None:
        raise RuntimeError(f"capture failed: {handle.snapshot()}")
    return (time.perf_counter() - t0) * 1e3


def _ramp(q0: np.ndarray, duration_s: float, amplitude: float) -> JointTrajectory:
    t = np.linspace(duration_s / 40, duration_s, 40)
    dq = amplitude * np.sin(np.pi * t / duration_s)[:, None] * np.array([1, 0.5, -0.5, 0, 0.5, 0])
    return JointTrajectory(t, q0 + dq)


def _transfer_only(reps: int) -> dict[str, float]:
    endpoint = free_endpoint()
    server_session = open_listening(endpoint)
    server = DeviceServer(FakeRig(), server_session)
    server.start()
    session = open_connecting(endpoint)
    camera = ZenohCameraClient(session)
    camera.connect()
    try:
        _wait(camera.alive, 10.0)
        _capture_ms(camera)
        return _stats([_capture_ms(camera) for _ in range(reps)])
    finally:
        camera.disconnect()
        session.close()
        server.stop()
        server_session.close()


def run(quick: bool) -> dict[str, Any]:
    n_rtt = 30 if quick else 200
    n_cap = 3 if quick else 10
    out: dict[str, Any] = {"targets": TARGETS}
    with start_sim(SCENARIO) as sim, connect(sim.endpoint) as dev:
        left, right = dev.arms["left"], dev.arms["right"]
        _wait(lambda: left.read_state() is not None and right.read_state() is not None)
        bare = []
        for _ in range(n_rtt):
            t0 = time.perf_counter()
            dev.info.diagnostics()
            bare.append((time.perf_counter() - t0) * 1e3)
        out["bare_query_rtt"] = _stats(bare)
        idle = [_accept_ms(lambda: right.send_gripper("open", 5.0)) for _ in range(n_rtt)]
        out["goal_rtt_idle"] = _stats(idle)

        state = left.read_state()
        if state is None:
            raise RuntimeError("no arm state")
        duration_s = 2.0 if quick else 4.0
        moving = left.send_trajectory(_ramp(state.q_rad, duration_s, 0.3))
        _wait(lambda: moving.snapshot().status is not GoalStatus.PENDING)
        t_wall0 = time.perf_counter()
        busy: list[float] = []
        while not moving.snapshot().status.done and len(busy) < n_rtt:
            busy.append(_accept_ms(lambda: right.send_gripper("open", 5.0)))
        _wait(lambda: moving.snapshot().status.done, 120.0)
        wall_s = time.perf_counter() - t_wall0
        out["goal_rtt_busy"] = _stats(busy) if busy else {}
        out["trajectory"] = {"status": moving.snapshot().status.value,
                             "sim_s": duration_s, "wall_s": round(wall_s, 3)}
        out["real_time_factor"] = round(duration_s / wall_s, 2)
        _capture_ms(dev.camera)  # warm-up: renderer creation
        out["capture_sim"] = _stats([_capture_ms(dev.camera) for _ in range(n_cap)])
    out["capture_transfer_only"] = _transfer_only(n_cap)
    with start_sim(SCENARIO, realtime=True) as sim, connect(sim.endpoint) as dev:
        arm = dev.arms["left"]
        _wait(lambda: arm.read_state() is not None)
        state = arm.read_state()
        if state is None:
            raise RuntimeError("no arm state")
        paced = arm.send_trajectory(_ramp(state.q_rad, 2.0, 0.3))
        _wait(lambda: paced.snapshot().status is not GoalStatus.PENDING)
        t0 = time.perf_counter()
        _wait(lambda: paced.snapshot().status.done, 60.0)
        out["real_time_factor_realtime_mode"] = round(2.0 / (time.perf_counter() - t0), 3)
    out["ratio_goal_rtt_to_bare"] = round(out["goal_rtt_idle"]["median_ms"]
                                          / out["bare_query_rtt"]["median_ms"], 2)
    out["ratio_transfer_to_capture"] = round(out["capture_transfer_only"]["median_ms"]
                                             / out["capture_sim"]["median_ms"], 3)
    return out


if __name__ == "__main__":
    import json
    import sys

    print(json.dumps(run(quick="--quick" in sys.argv), indent=1))
