"""Wire dynamics benchmark: batched Newmark-beta vs the literal Algorithm 2 vs equilibrium.

A 20-node wire across the panel (0.9 m span, 0.18 m sag, L = 0.99 m) pushed at its middle node
with 2 N along 8 (or 48: 3 grasp nodes x 16) directions in the plane normal to the wire.
Times `simulate_batch` (K = 8, 48), `equilibrium_batch` (K = 8, 48) and `simulate_thesis`
(K = 8) in the same run and reports ratios of medians; also the 8 pushes on the wire of the
shipped example scene `horizontal_blocking` (L = 0.53 m), with the push directions in the N-B
plane of its Bezier curve at the middle node. Nothing here asserts on time.
"""

from __future__ import annotations

import json
import pathlib
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from models.geometry.bezier import BezierCurve
from models.geometry.frenet import curve_frames
from models.wire.dynamics import (
    SimResult,
    WireParams,
    equilibrium_batch,
    simulate_batch,
    simulate_thesis,
)

NAME = "wire"
SCENE = (pathlib.Path(__file__).resolve().parent.parent / "examples" / "scenes"
         / "horizontal_blocking.json")


def wire_nodes(span_m: float = 0.9, sag_m: float = 0.18, n: int = 20) -> np.ndarray:
    s = np.linspace(-span_m / 2, span_m / 2, n)
    z = 0.6 - sag_m * (1 - (2 * s / span_m) ** 2)
    return np.stack([np.full(n, 0.55), s, z], axis=1)


def candidates(k_dirs: int, grasp: list[int], force_N: float = 2.0) -> tuple[np.ndarray, ...]:
    ang = np.arange(k_dirs) * 2 * np.pi / k_dirs
    dirs = np.stack([np.cos(ang), np.zeros(k_dirs), np.sin(ang)], axis=1)
    g = np.repeat(np.asarray(grasp), k_dirs)
    f = force_N * np.tile(dirs, (len(grasp), 1))
    return g, f


def scene_candidates(path: pathlib.Path = SCENE) -> tuple[np.ndarray, ...] | None:
    """Nodes, grasp indices and 2 N forces for 8 pushes at the middle node of a scene's wire."""
    if not path.exists():
        return None
    wire = json.loads(path.read_text())["wire"]
    nodes = np.asarray(wire["nodes"], dtype=float)
    if json.loads(path.read_text()).get("units", "m") == "in":
        nodes = nodes * 0.0254
    grasp = len(nodes) // 2
    fr = curve_frames(BezierCurve(nodes), [grasp / (len(nodes) - 1)], fallback_normal=[1, 0, 0])
    ang = np.arange(8) * np.pi / 4
    dirs = np.cos(ang)[:, None] * fr.N[0] + np.sin(ang)[:, None] * fr.B[0]
    return nodes, np.full(8, grasp), 2.0 * dirs


def _stats(samples_ms: list[float], cpu_ms: list[float]) -> dict[str, float]:
    arr = np.asarray(samples_ms)
    return {"median_ms": round(float(np.median(arr)), 3),
            "p95_ms": round(float(np.percentile(arr, 95)), 3), "n": len(samples_ms),
            # CPU time of this process: steadier than wall time on a shared machine.
            "cpu_median_ms": round(float(np.median(cpu_ms)), 3)}


def _time(fn: Callable[[], SimResult], reps: int) -> tuple[dict[str, float], SimResult]:
    result = fn()  # warm-up
    samples, cpu = [], []
    for _ in range(reps):
        t0, c0 = time.perf_counter(), time.process_time()
        result = fn()
        samples.append((time.perf_counter() - t0) * 1e3)
        cpu.append((time.process_time() - c0) * 1e3)
    return _stats(samples, cpu), result


def run(quick: bool) -> dict[str, Any]:
    reps = 5 if quick else 30
    ref_reps = 1 if quick else 3
    nodes = wire_nodes()
    params = WireParams()
    g8, f8 = candidates(8, [9])
    g48, f48 = candidates(16, [7, 9, 11])
    cases: dict[str, dict[str, float]] = {}
    results: dict[str, SimResult] = {}
    for label, fn, r in [
        ("batched_8", lambda: simulate_batch(nodes, g8, f8, params), reps),
        ("batched_48", lambda: simulate_batch(nodes, g48, f48, params), reps),
        ("equilibrium_8", lambda: equilibrium_batch(nodes, g8, f8, params), reps),
        ("equilibrium_48", lambda: equilibrium_batch(nodes, g48, f48, params), reps),
        ("thesis_8", lambda: simulate_thesis(nodes, g8, f8, params), ref_reps),
    ]:
        cases[label], results[label] = _time(fn, r)
    scene = scene_candidates()
    if scene is not None:
        sn, sg, sf = scene
        cases["scene_batched_8"], results["scene_batched_8"] = _time(
            lambda: simulate_batch(sn, sg, sf, params), reps)
        cases["scene_equilibrium_8"], results["scene_equilibrium_8"] = _time(
            lambda: equilibrium_batch(sn, sg, sf, params), reps)
    med = {k: v["median_ms"] for k, v in cases.items()}
    cpu = {k: v["cpu_median_ms"] for k, v in cases.items()}
    gap_ref = float(np.max(np.abs(results["thesis_8"].positions - results["batched_8"].positions)))
    gap_eq = float(np.max(np.linalg.norm(
        results["equilibrium_8"].positions - results["batched_8"].positions, axis=2)))
    return {
        **cases,
        "ratios": {
            "thesis_8_over_batched_8": round(med["thesis_8"] / med["batched_8"], 1),
            "thesis_8_over_equilibrium_8": round(med["thesis_8"] / med["equilibrium_8"], 1),
            "batched_8_over_equilibrium_8": round(med["batched_8"] / med["equilibrium_8"], 2),
            "batched_48_over_batched_8": round(med["batched_48"] / med["batched_8"], 2),
            "cpu_thesis_8_over_batched_8": round(cpu["thesis_8"] / cpu["batched_8"], 1),
            "cpu_thesis_8_over_equilibrium_8": round(cpu["thesis_8"] / cpu["equilibrium_8"], 1),
        },
        "agreement": {
            "thesis_vs_batched_max_m": gap_ref,
            "equilibrium_vs_batched_max_m": gap_eq,
        },
        "steps": {
            "batched_8_max": int(results["batched_8"].iterations.max()),
            "batched_48_max": int(results["batched_48"].iterations.max()),
            "equilibrium_8_newton_max": int(results["equilibrium_8"].iterations.max()),
            "all_at_rest_8": bool(results["batched_8"].at_rest.all()),
            **({"scene_batched_8_max": int(results["scene_batched_8"].iterations.max())}
               if "scene_batched_8" in results else {}),
        },
    }
