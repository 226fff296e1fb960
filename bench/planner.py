"""Clearing planner benchmark: 8 and 48 candidates, batched vs the literal thesis reference.

Times `plan_clearing` end to end (planner built each call: polygons, FCL managers), the same
with a reused `ClearingPlanner` (FCL wire manager updated in place), both solvers, and the
literal reference (`models.planner_reference`, Algorithm 2 and per-candidate loops) in the same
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

from models.planner import ClearingPlanner, PlannerParams, PlanResult, plan_clearing
from models.planner_reference import plan_reference
from models.scene import Scene, load_scene

NAME = "planner"
SCENES = pathlib.Path(__file__).resolve().parent.parent / "examples" / "scenes"
TARGETS_MS = {"batched_8": 20.0, "batched_48": 60.0}
TARGET_SPEEDUP = 20.0


def _stats(samples_ms: list[float]) -> dict[str, float]:
    arr = np.asarray(samples_ms)
    return {"median_ms": round(float(np.median(arr)), 3),
            "p95_ms": round(float(np.percentile(arr, 95)), 3), "n": len(samples_ms)}


def _time(fn: Callable[[], PlanResult], reps: int) -> tuple[dict[str, float], PlanResult]:
    fn()  # warm-up: imports, caches
    samples, result = [], None
    for _ in range(reps):
        t0 = time.perf_counter()
        result = fn()
        samples.append((time.perf_counter() - t0) * 1e3)
    assert result is not None  # noqa: S101 (reps >= 1; not a runtime check of input)
    return _stats(samples), result


def _stages(fn: Callable[[], PlanResult], reps: int) -> dict[str, float]:
    rows: dict[str, list[float]] = {}
    for _ in range(reps):
        for key, value in fn().timing_ms.items():
            rows.setdefault(key, []).append(value)
    return {k: round(float(np.median(v)), 3) for k, v in rows.items()}


def run(quick: bool) -> dict[str, Any]:
    reps = 5 if quick else 30
    ref_reps = 1 if quick else 3
    scene: Scene = load_scene(SCENES / "horizontal_blocking.json")
    p8 = PlannerParams()
    p48 = PlannerParams(grasp_nodes=3, directions=16)
    cases: dict[str, dict[str, float]] = {}
    verdicts: dict[str, Any] = {}
    for label, params in [("batched_8", p8), ("batched_48", p48),
                          ("equilibrium_8", PlannerParams(solver="equilibrium")),
                          ("equilibrium_48", PlannerParams(grasp_nodes=3, directions=16,
                                                           solver="equilibrium"))]:
        try:
            cases[label], res = _time(functools.partial(plan_clearing, scene, params), reps)
        except NotImplementedError as exc:  # a solver not built yet
            verdicts[label] = f"not available: {exc}"
            continue
        verdicts[label] = _summary(res)
    planner = ClearingPlanner(scene, p8)
    cases["batched_8_reused"], _ = _time(planner.plan, reps)
    stages_8 = _stages(lambda: plan_clearing(scene, p8), max(3, reps // 3))
    stages_48 = _stages(lambda: plan_clearing(scene, p48), max(3, reps // 3))
    try:
        cases["reference_8"], ref = _time(lambda: plan_reference(scene, p8), ref_reps)
        verdicts["reference_8"] = _summary(ref)
        ratio = cases["reference_8"]["median_ms"] / cases["batched_8"]["median_ms"]
    except NotImplementedError as exc:  # simulate_thesis not built yet
        verdicts["reference_8"] = f"not available: {exc}"
        ratio = float("nan")
    out: dict[str, Any] = {
        "scene": "horizontal_blocking",
        "cases": cases,
        "stages_ms": {"batched_8": stages_8, "batched_48": stages_48},
        "speedup_reference_over_batched_8": round(ratio, 2),
        "same_answer_as_reference": verdicts["reference_8"] == verdicts["batched_8"],
        "targets": {
            **{f"{k}_median_le_{v:g}ms": cases[k]["median_ms"] <= v for k, v in TARGETS_MS.items()
               if k in cases},
            f"speedup_ge_{TARGET_SPEEDUP:g}x": ratio >= TARGET_SPEEDUP,
        },
        "answers": verdicts,
    }
    return out


def _summary(result: PlanResult) -> dict[str, Any]:
    a = result.action
    letters = {"clears": "c", "not_contained": "n", "collides": "x"}
    return {"action": None if a is None else f"node {a.grasp_index}, candidate {a.order}",
            "verdicts_c_n_x": "".join(letters[c.verdict] for c in
                                      sorted(result.candidates, key=lambda c: c.order))}
