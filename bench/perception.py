"""Perception: time per full-resolution capture (1920x1080 RGB + 1280x720 depth), capture and
transfer excluded, for the thesis and the robust methods on the same frames.

Frames come from the in-process simulated rig (every thickness and layout); each is estimated
`repeats` times per method, interleaved. Reported: median and p95 of the wall-clock total, of
the process CPU time (all threads; less sensitive than wall time to other jobs on a shared
machine) and of each stage, the robust/thesis ratio of medians, the first
(cold-cache) call, and the machine's load average. Target: median
<= 60 ms per capture. Nothing here asserts on time.
"""

from __future__ import annotations

import os
import time
from typing import Any

import numpy as np

NAME = "perception"
TARGET_MS = 60.0


def _stats(samples: list[float]) -> dict[str, float]:
    a = np.asarray(samples)
    return {"median_ms": round(float(np.median(a)), 2),
            "p95_ms": round(float(np.percentile(a, 95)), 2), "n": len(samples)}


def run(quick: bool = False) -> dict[str, Any]:
    os.environ.setdefault("MUJOCO_GL", "egl")
    from devices.rig.scenario import parse_spec
    from devices.rig.sim import SimRig
    from perception.estimate import estimate_wire

    thick = ("0.375in",) if quick else ("0.5in", "0.375in", "0.25in")
    layouts = ("horizontal", "vertical")
    repeats = 3 if quick else 8
    frames = []
    rig = SimRig(parse_spec(f"seed=21,thickness={thick[0]},layout=horizontal"))
    try:
        for th in thick:
            for lay in layouts:
                rig.reset(parse_spec(f"seed=21,thickness={th},layout={lay}"))
                frames.append((rig.capture(), rig.world_model()))
    finally:
        rig.close()
    t0 = time.perf_counter()
    estimate_wire(frames[0][0], "robust", panel=frames[0][1])
    cold_ms = (time.perf_counter() - t0) * 1e3
    totals: dict[str, list[float]] = {"thesis": [], "robust": []}
    cpu: dict[str, list[float]] = {"thesis": [], "robust": []}
    stages: dict[str, dict[str, list[float]]] = {"thesis": {}, "robust": {}}
    for _ in range(repeats):
        for frame, world in frames:
            for method in ("thesis", "robust"):
                c0 = time.process_time()
                est = estimate_wire(frame, method, panel=world)
                cpu[method].append((time.process_time() - c0) * 1e3)
                totals[method].append(est.timings_ms["total"])
                for k, v in est.timings_ms.items():
                    if k != "total":
                        stages[method].setdefault(k, []).append(v)
    out: dict[str, Any] = {"frames": len(frames), "repeats": repeats,
                           "resolution": "rgb 1920x1080, depth 1280x720",
                           "target_median_ms": TARGET_MS,
                           "cold_first_call_ms": round(cold_ms, 1)}
    for method in ("thesis", "robust"):
        out[method] = {"total": _stats(totals[method]), "cpu": _stats(cpu[method]),
                       "stages_median_ms": {k: round(float(np.median(v)), 2)
                                            for k, v in stages[method].items()}}
    out["load_average_1min"] = round(os.getloadavg()[0], 2)
    out["robust_over_thesis_median"] = round(
        out["robust"]["total"]["median_ms"] / out["thesis"]["total"]["median_ms"], 3)
    return out


if __name__ == "__main__":
    import json

    print(json.dumps(run(quick=False), indent=1))
