"""The simulated rig in process (no transport): capture cost and sim speed.

- capture pair at full resolution (1920x1080 RGB + 1280x720 depth): render RGB, render depth and
  segmentation, the D435i noise model, and encoding both images to bytes (msgpack, as the device
  protocol sends them); each stage and the total (target <= 300 ms);
- sim speed while both arms execute trajectories: sim seconds per wall second over 1 s windows
  (target >= 5x), and with a gripper squeezing the wire;
- scenario generation and reset (build + settle) times.
Nothing here asserts on time.
"""

from __future__ import annotations

import os
import time
from typing import Any

os.environ.setdefault("MUJOCO_GL", "egl")

import msgspec
import mujoco
import numpy as np

from devices.client.interfaces import JointTrajectory
from devices.rig.camera_model import DEPTH_INTRINSICS
from devices.rig.d435_noise import DepthNoiseParams, apply_depth_noise, rgb_noise
from devices.rig.scenario import generate
from devices.rig.sim import SimRig

NAME = "rig"
TARGETS = {"capture_total_ms": 300.0, "real_time_factor": 5.0}
INCH = 0.0254


def _stats(samples_ms: list[float]) -> dict[str, float]:
    arr = np.asarray(samples_ms)
    return {"median_ms": round(float(np.median(arr)), 3),
            "p95_ms": round(float(np.percentile(arr, 95)), 3), "n": len(samples_ms)}


def _capture(rig: SimRig, reps: int) -> dict[str, Any]:
    stages: dict[str, list[float]] = {k: [] for k in
                                      ("render_rgb", "render_depth_seg", "noise", "encode",
                                       "total", "capture_api", "capture_api_cpu")}
    rig.capture()  # renderer creation and warm-up
    for i in range(reps):
        t0 = time.perf_counter()
        rgb = rig.render_rgb()
        t1 = time.perf_counter()
        z, seg = rig.render_depth()
        t2 = time.perf_counter()
        rng = np.random.default_rng([7, i])
        depth = apply_depth_noise(z, seg[:, :, 1] == int(mujoco.mjtObj.mjOBJ_FLEX),
                                  DepthNoiseParams(DEPTH_INTRINSICS.fx), rng)
        rgb = rgb_noise(rgb, rng)
        t3 = time.perf_counter()
        blob = msgspec.msgpack.encode({"rgb": np.ascontiguousarray(rgb).data.cast("B"),
                                       "depth": np.ascontiguousarray(depth).data.cast("B")})
        t4 = time.perf_counter()
        if len(blob) < rgb.nbytes + depth.nbytes:
            raise RuntimeError("encode lost data")
        c0 = time.process_time()
        frame = rig.capture()
        t5 = time.perf_counter()
        cpu_ms = (time.process_time() - c0) * 1e3  # all threads of this process (llvmpipe)
        frame.validate()
        walls = (t1 - t0, t2 - t1, t3 - t2, t4 - t3, t4 - t0, t5 - t4)
        for key, dt in zip(list(stages)[:6], walls, strict=True):
            stages[key].append(dt * 1e3)
        stages["capture_api_cpu"].append(cpu_ms)
    return {k: _stats(v) for k, v in stages.items()}


def _sine(q0: np.ndarray, duration_s: float, amp: float) -> JointTrajectory:
    t = np.linspace(duration_s / 60, duration_s, 60)
    wave = np.sin(2 * np.pi * t / duration_s)[:, None] * np.array([1.0, 0.6, -0.6, 0.5, 0.6, 1])
    return JointTrajectory(t, q0 + amp * wave)


def _speed(rig: SimRig, seconds: int) -> dict[str, Any]:
    for side in ("left", "right"):
        reason = rig.start_trajectory(side, _sine(rig.arm_state(side).q_rad, float(seconds),
                                                  0.25))
        if reason is not None:
            raise RuntimeError(reason)
    ratios, cpu_ratios = [], []
    for _ in range(seconds):
        t0, c0, s0 = time.perf_counter(), time.process_time(), rig.time_s
        rig.step(1.0)
        ratios.append((rig.time_s - s0) / (time.perf_counter() - t0))
        cpu_ratios.append((rig.time_s - s0) / max(time.process_time() - c0, 1e-9))
    arr, cpu = np.asarray(ratios), np.asarray(cpu_ratios)
    return {"median_x": round(float(np.median(arr)), 2),
            "p5_x": round(float(np.percentile(arr, 5)), 2), "n": len(ratios),
            # sim seconds per second of this process's CPU time: what the machine's other
            # load cannot take away (single-threaded physics)
            "cpu_median_x": round(float(np.median(cpu)), 2),
            "step_ms_median": round(1e3 / float(np.median(arr)) * rig.model.opt.timestep, 4)}


def run(quick: bool) -> dict[str, Any]:
    reps = 3 if quick else 15
    t0 = time.perf_counter()
    scenario = generate(7, 0.375 * INCH, "horizontal")
    gen_ms = (time.perf_counter() - t0) * 1e3
    t0 = time.perf_counter()
    rig = SimRig(scenario)
    reset_ms = (time.perf_counter() - t0) * 1e3
    try:
        capture = _capture(rig, reps)
        speed = _speed(rig, 3 if quick else 8)
    finally:
        rig.close()
    total = capture["total"]["median_ms"]
    return {
        "capture": capture,
        "sim_speed_two_arms": speed,
        "scenario_generate_ms": round(gen_ms, 1),
        "reset_settle_ms": round(reset_ms, 1),
        "targets": TARGETS,
        "load_average_1min": round(os.getloadavg()[0], 2),
        "capture_ratio_to_target": round(total / TARGETS["capture_total_ms"], 3),
        "speed_ratio_to_target": round(speed["median_x"] / TARGETS["real_time_factor"], 3),
    }
