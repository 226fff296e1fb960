"""The rig's wire: a solid round elastic rod between two cable glands (docs/rig.md, "Wire").

Bending stiffness EI grows with d^4 and mass per length with d^2: one Young's modulus and one
density for every thickness, chosen so the 0.375 in wire weighs the planner's 0.037 kg/m.
The compiled shape is the rod's reference (stress-free) shape: a smooth quartic Bezier leaving
both glands along their axes and bulging in a drawn direction, scaled so the
arc length is chord * (1 + slack); the glands lean toward each other so the wire leaves them
without a kink. Gravity then settles it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from devices.rig.layout import INCH

N_POINTS = 32  # rod vertices (31 edges)
YOUNG_PA = 12.0e6  # soft PVC-jacketed cable, effective
PLANNER_MASS_PER_LENGTH = 0.037  # [kg/m] for the 0.375 in wire (rig.md)
DENSITY = PLANNER_MASS_PER_LENGTH / (math.pi * (0.375 * INCH / 2) ** 2)  # [kg/m^3]
POISSON = 0.4
# Damage thresholds (docs/rig.md, "Verdict"): tension in any edge, bending strain r * kappa.
TENSION_LIMIT_N = 10.0
BEND_STRAIN_LIMIT = 0.125  # = radius / (4 * diameter): minimum bend radius four diameters


@dataclass(frozen=True)
class WireProperties:
    thickness_m: float
    radius_m: float
    mass_per_length_kg_m: float
    EI_Nm2: float


def wire_properties(thickness_m: float) -> WireProperties:
    r = thickness_m / 2
    area = math.pi * r * r
    inertia = math.pi * r**4 / 4
    return WireProperties(thickness_m, r, DENSITY * area, YOUNG_PA * inertia)


def _bezier(ctrl: np.ndarray, t: np.ndarray) -> np.ndarray:
    n = len(ctrl) - 1
    coef = np.array([math.comb(n, k) for k in range(n + 1)], dtype=float)
    k = np.arange(n + 1)
    basis = coef * t[:, None] ** k * (1 - t[:, None]) ** (n - k)
    return np.asarray(basis @ ctrl)


def _resample(points: np.ndarray, n: int) -> np.ndarray:
    seg = np.linalg.norm(np.diff(points, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    target = np.linspace(0.0, s[-1], n)
    return np.stack([np.interp(target, s, points[:, i]) for i in range(3)], axis=1)


def _curve(end_a: np.ndarray, end_b: np.ndarray, bulge: np.ndarray, standoff: float,
           exit_a: np.ndarray, exit_b: np.ndarray) -> np.ndarray:
    mid = 0.5 * (end_a + end_b)
    ctrl = np.stack([end_a, end_a + standoff * exit_a, mid + bulge, end_b + standoff * exit_b,
                     end_b])
    return _bezier(ctrl, np.linspace(0.0, 1.0, 400))


def reference_points(end_a: np.ndarray, end_b: np.ndarray, length_m: float,
                     bulge_dir: np.ndarray, exit_a: np.ndarray | None = None,
                     exit_b: np.ndarray | None = None, n: int = N_POINTS) -> np.ndarray:
    """(n, 3) points of arc length `length_m` from end_a to end_b, leaving the glands along
    exit_a / exit_b (default -x)."""
    out = np.array([-1.0, 0.0, 0.0])
    ea = out if exit_a is None else np.asarray(exit_a, dtype=float)
    eb = out if exit_b is None else np.asarray(exit_b, dtype=float)
    chord = float(np.linalg.norm(end_b - end_a))
    standoff = 0.25 * chord
    u = bulge_dir / np.linalg.norm(bulge_dir)
    lo, hi = 0.0, 2.0 * length_m

    def arc(amp: float) -> float:
        pts = _curve(end_a, end_b, amp * u, standoff, ea, eb)
        return float(np.sum(np.linalg.norm(np.diff(pts, axis=0), axis=1)))

    if arc(lo) > length_m:  # the standoff alone is longer: shrink it
        standoff *= 0.5
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if arc(mid) < length_m:
            lo = mid
        else:
            hi = mid
    return _resample(_curve(end_a, end_b, 0.5 * (lo + hi) * u, standoff, ea, eb), n)


def edge_strain(points: np.ndarray, rest_lengths: np.ndarray) -> np.ndarray:
    """Axial strain of each edge, (n-1,)."""
    e = points[1:] - points[:-1]
    return np.asarray(np.sqrt(np.einsum("ij,ij->i", e, e)) / rest_lengths - 1.0)


def bend_strain(points: np.ndarray, radius_m: float) -> np.ndarray:
    """Surface bending strain r * kappa at interior vertices, (n-2,), kappa from turning angle."""
    e = np.diff(points, axis=0)
    lengths = np.linalg.norm(e, axis=1)
    t = e / lengths[:, None]
    cos = np.clip(np.sum(t[:-1] * t[1:], axis=1), -1.0, 1.0)
    kappa = np.arccos(cos) / (0.5 * (lengths[:-1] + lengths[1:]))
    return np.asarray(radius_m * kappa)
