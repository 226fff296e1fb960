"""Hand-wrench benchmark: the cost of one estimate from the joint efforts
(models.robot.hand_wrench), which `Move wire` makes on every tick of a move, and how often a
random arm pose is near enough a singular one for the estimate to blow up.

- Estimates on random joint vectors within the limits (1,000 per arm; 100 with --quick), with
  efforts made from gravity and a random wrench; their time per call, and the worst error of
  the recovered force (a check that the timed calls are the real solve).
- Conditioning: the fraction of those poses whose tool Jacobian's smallest singular value is
  under 0.01 (a torque error of 0.01 N m there reads as about 1 N or more at the hand).
Nothing here asserts on time.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from models.robot.hand_wrench import HandWrenchEstimator
from models.robot.kinematics import DualArmKinematics

NAME = "hand_wrench"
NEAR_SINGULAR = 0.01  # smallest singular value of the 6 x 6 tool Jacobian


def _stats(samples_ms: list[float]) -> dict[str, float]:
    a = np.asarray(samples_ms)
    return {"median_ms": round(float(np.median(a)), 4),
            "p95_ms": round(float(np.percentile(a, 95)), 4), "n": len(samples_ms)}


def run(quick: bool) -> dict[str, Any]:
    n = 100 if quick else 1000
    est, kin = HandWrenchEstimator(), DualArmKinematics()
    rng = np.random.default_rng(0)
    out: dict[str, Any] = {}
    for side in ("left", "right"):
        times, errors, near = [], [], 0
        for _ in range(n):
            q = rng.uniform(kin.lower[side], kin.upper[side])  # type: ignore[index]
            J = est.jacobian(side, q)
            W = np.concatenate([rng.normal(0, 3, 3), rng.normal(0, 0.1, 3)])
            effort = est.gravity_Nm(side, q) - J.T @ W
            near += int(np.linalg.svd(J, compute_uv=False)[-1] < NEAR_SINGULAR)
            t0 = time.perf_counter()
            got = est.estimate(side, q, effort)
            times.append(1e3 * (time.perf_counter() - t0))
            errors.append(float(np.linalg.norm(got.force_N - W[:3])))
        out[side] = {"estimate": _stats(times),
                     "worst_force_error_N": float(f"{max(errors):.3g}"),
                     "near_singular_fraction": round(near / n, 4)}
    return out
