"""Whole-mission benchmark: `wireclear mission run clear_wire` on the embedded sim, end to end
(sim start, connect, mission, verdict, sim stop), over a few scenarios.

Reports the wall time of the whole run and of the mission alone (median and p95), the mission's
sim time, and the ratio sim/wall measured in the same runs. Target (issue 6): a whole mission
in 60 s wall or less on this machine. Nothing here asserts on time. When the sim cannot start
(no MuJoCo/EGL, no free port) the benchmark says so and reports no numbers.
"""

from __future__ import annotations

import pathlib
import tempfile
import time
from typing import Any

import numpy as np

NAME = "mission"
TARGET_WALL_S = 60.0
SCENARIOS = (
    "seed=9,thickness=0.375in,layout=horizontal",
    "seed=20,thickness=0.5in,layout=horizontal",
    "seed=24,thickness=0.25in,layout=horizontal",
)


def _stats_s(values: list[float]) -> dict[str, float]:
    arr = np.asarray(values, dtype=float)
    return {"median_ms": round(1e3 * float(np.median(arr)), 1),
            "p95_ms": round(1e3 * float(np.percentile(arr, 95)), 1), "n": len(values)}


def run(quick: bool) -> dict[str, Any]:
    try:
        from executive.cli.mission import RigUnavailable, run_on_rig  # noqa: PLC0415
    except ImportError as exc:
        return {"skipped": f"the launcher is not available: {exc}"}
    specs = SCENARIOS[:1] if quick else SCENARIOS
    whole, mission, sim, launch, outcomes = [], [], [], [], []
    with tempfile.TemporaryDirectory(prefix="wireclear-bench-") as tmp:
        for spec in specs:
            t0 = time.monotonic()
            try:
                out = run_on_rig("clear_wire", spec, None, realtime=False, method="robust",
                                 runs_root=pathlib.Path(tmp), max_wall_s=300.0)
            except RigUnavailable as exc:
                return {"skipped": f"the sim is not available: {exc}"}
            whole.append(time.monotonic() - t0)
            mission.append(float(out["mission_wall_s"]))
            sim.append(float(out["sim_s"]))
            launch.append(float(out["launch_s"]))
            verdict = out.get("verdict") or {}
            outcomes.append({"scenario": spec, "mission_success": out["success"],
                             "verdict_success": verdict.get("success"),
                             "verdict_failed": verdict.get("failed")})
    return {
        "whole_run": _stats_s(whole),
        "mission_only": _stats_s(mission),
        "sim_start": _stats_s(launch),
        "sim_s_median": round(float(np.median(sim)), 2),
        "sim_over_wall_ratio": round(float(np.median(np.asarray(sim) / np.asarray(mission))), 2),
        "target_wall_s": TARGET_WALL_S,
        "within_target": bool(max(whole) <= TARGET_WALL_S),
        "runs": outcomes,
    }
