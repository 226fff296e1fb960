"""Clearing planner benchmark: 8 and 48 candidates, batched vs the literal thesis reference.

Times `plan_clearing` end to end (planner built each call: polygons, FCL managers) with the
default solver (quasi-static equilibrium) and with the batched dynamics (`dynamic_*`, the same
physics as the reference), a reused `ClearingPlanner` (FCL wire manager updated in place), and
the literal reference (`models.planning.reference`, Algorithm 2 and per-candidate loops) in the same
run, so the speed-up is a ratio of medians measured side by side. Targets (issue 2): 8
candidates <= 20 ms median, 48 <= 60 ms, batched >= 20x faster than the reference.
Nothing here asserts on time.
"""

from __future__ import annotations

import functools
import pathlib
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from models.geometry.scene import Scene, load_scene
from models.planning.planner import ClearingPlanner, PlannerParams, PlanResult, plan_clearing
from models.planning.reference import plan_reference

NAME = "planner"
SCENES = pathlib.Path(__file__).resolve().parent.parent / "examples" / "scenes"
TARGETS_MS = {"8": 20.0, "48": 60.0}
TARGET_SPEEDUP = 20.0


def _stats(samples_ms: list[float], cpu_ms: list[float]) -> dict[str, float]:
    """Wall-clock median and p95, and the median process CPU time (on a shared machine the CPU
    time is the steadier number: it does not count time spent waiting for a core)."""
    arr = np.asarray(samples_ms)
    return {"median_ms": round(float(np.median(arr)), 3),
            "p95_ms": round(float(np.percentile(arr, 95)), 3),
            "cpu_median_ms": round(float(np.median(cpu_ms)), 3), "n": len(samples_ms)}


def _time(fn: Callable[[], PlanResult], reps: int,
          warm_up: bool = True) -> tuple[dict[str, float], PlanResult]:
    result = fn() if warm_up else None  # warm-up: imports, caches
    samples, cpu = [], []
    for _ in range(reps):
        t0, c0 = time.perf_counter(), time.process_time()
        result = fn()
        samples.append((time.perf_counter() - t0) * 1e3)
        cpu.append((time.process_time() - c0) * 1e3)
    if result is None:
        raise ValueError("reps must be >= 1")
    return _stats(samples, cpu), result


def _stages(fn: Callable[[], PlanResult], reps: int) -> dict[str, float]:
    rows: dict[str, list[float]] = {}
    for _ in range(reps):
        for key, value in fn().timing_ms.items():
            rows.setdefault(key, []).append(value)
    return {k: round(float(np.median(v)), 3) for k, v in rows.items()}


def run(quick: bool) -> dict[str, Any]:
    reps = 3 if quick else 30
    ref_reps = 1 if quick else 3
    scene: Scene = load_scene(SCENES / "horizontal_blocking.json")
    p8 = PlannerParams()  # the default planner: batched, equilibrium solver
    p48 = PlannerParams(grasp_nodes=3, directions=16)
    d8 = PlannerParams(solver="dynamic")  # batched, Newmark-beta: the reference's physics
    d48 = PlannerParams(grasp_nodes=3, directions=16, solver="dynamic")
    cases: dict[str, dict[str, float]] = {}
    answers: dict[str, Any] = {}
    for label, params in [("planner_8", p8), ("planner_48", p48), ("dynamic_8", d8),
                          ("dynamic_48", d48)]:
        cases[label], res = _time(functools.partial(plan_clearing, scene, params), reps)
        answers[label] = _summary(res)
    planner = ClearingPlanner(scene, p8)
    cases["planner_8_reused"], _ = _time(planner.plan, reps)
    stages = {label: _stages(functools.partial(plan_clearing, scene, params), max(2, reps // 3))
              for label, params in [("planner_8", p8), ("planner_48", p48)]}
    # the reference takes seconds: its first run is timed too (it shares the warm caches)
    cases["reference_8"], ref = _time(lambda: plan_reference(scene, p8), ref_reps, warm_up=False)
    answers["reference_8"] = _summary(ref)
    ref_ms = cases["reference_8"]["median_ms"]
    speedup = {f"reference_over_{k}": round(ref_ms / cases[k]["median_ms"], 2)
               for k in ("planner_8", "dynamic_8")}
    return {
        "scene": "horizontal_blocking",
        "cases": cases,
        "stages_ms": stages,
        "speedup": speedup,
        "same_answer_as_reference": all(answers[k] == answers["reference_8"]
                                        for k in ("planner_8", "dynamic_8")),
        "targets": {
            "planner_8_median_le_20ms": cases["planner_8"]["median_ms"] <= TARGETS_MS["8"],
            "planner_48_median_le_60ms": cases["planner_48"]["median_ms"] <= TARGETS_MS["48"],
            f"planner_speedup_ge_{TARGET_SPEEDUP:g}x":
                speedup["reference_over_planner_8"] >= TARGET_SPEEDUP,
            f"dynamic_speedup_ge_{TARGET_SPEEDUP:g}x":
                speedup["reference_over_dynamic_8"] >= TARGET_SPEEDUP,
        },
        "answers": answers,
    }


def _summary(result: PlanResult) -> dict[str, Any]:
    a = result.action
    letters = {"clears": "c", "not_contained": "n", "collides": "x"}
    return {"action": None if a is None else f"node {a.grasp_index}, candidate {a.order}",
            "verdicts_c_n_x": "".join(letters[c.verdict] for c in
                                      sorted(result.candidates, key=lambda c: c.order))}
