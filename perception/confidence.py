"""How much the estimate can be trusted, in numbers the tree can act on.

- `depth_fraction`: the fraction of the estimated curve's length that has measured 3D points
  within `backing_radius_m` of it (the rest was bridged by the curve or recovered from RGB).
- `largest_gap_m`: the longest stretch of the curve with no such point.
- `residual_m`: the RMS distance of the points used to the estimated curve.
The same definition serves both methods, so they can be compared.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from scipy.spatial import cKDTree

F64 = npt.NDArray[np.float64]


@dataclass(frozen=True)
class Confidence:
    depth_fraction: float  # 0..1
    largest_gap_m: float
    residual_m: float
    n_points: int

    def acceptable(self, min_fraction: float = 0.6, max_gap_m: float = 0.10,
                   max_residual_m: float = 0.01) -> bool:
        return (self.depth_fraction >= min_fraction and self.largest_gap_m <= max_gap_m
                and self.residual_m <= max_residual_m)

    def to_dict(self) -> dict[str, float | int | bool]:
        return {"depth_fraction": self.depth_fraction, "largest_gap_m": self.largest_gap_m,
                "residual_m": self.residual_m, "n_points": self.n_points,
                "acceptable": self.acceptable()}


def densify(polyline: npt.ArrayLike, step_m: float) -> tuple[F64, F64]:
    """Points along the polyline every ~step_m, and their arc positions."""
    p = np.asarray(polyline, dtype=np.float64)
    seg = np.linalg.norm(np.diff(p, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    m = max(2, int(np.ceil(s[-1] / step_m)) + 1)
    t = np.linspace(0.0, s[-1], m)
    return np.stack([np.interp(t, s, p[:, j]) for j in range(3)], axis=1), t


def point_to_polyline(points: npt.ArrayLike, polyline: npt.ArrayLike) -> F64:
    """Distance of each point (n, d) to a polyline (m, d), exact (segment projection)."""
    q = np.asarray(points, dtype=np.float64)
    p = np.asarray(polyline, dtype=np.float64)
    a, b = p[:-1], p[1:]
    ab = b - a
    denom = np.maximum((ab * ab).sum(axis=1), 1e-18)
    out = np.full(q.shape[0], np.inf)
    for start in range(0, q.shape[0], 2048):  # bounded memory
        qq = q[start:start + 2048]
        t = np.clip(((qq[:, None, :] - a[None]) * ab[None]).sum(-1) / denom[None], 0.0, 1.0)
        d = np.linalg.norm(qq[:, None, :] - (a[None] + t[..., None] * ab[None]), axis=-1)
        out[start:start + 2048] = d.min(axis=1)
    return out


def confidence(curve: npt.ArrayLike, points: npt.ArrayLike,
               backing_radius_m: float = 0.012, step_m: float = 0.002) -> Confidence:
    c = np.asarray(curve, dtype=np.float64)
    pts = np.asarray(points, dtype=np.float64)
    dense, s = densify(c, step_m)
    if pts.shape[0] == 0:
        return Confidence(0.0, float(s[-1]), float("inf"), 0)
    d, _ = cKDTree(pts).query(dense, k=1)
    backed = d <= backing_radius_m
    frac = float(backed.mean())
    gap = 0.0
    run_start: float | None = None
    for k in range(backed.size):  # a few hundred samples
        if not backed[k] and run_start is None:
            run_start = s[max(k - 1, 0)]
        if backed[k] and run_start is not None:
            gap = max(gap, float(s[k] - run_start))
            run_start = None
    if run_start is not None:
        gap = max(gap, float(s[-1] - run_start))
    # residual: distance to a 0.5 mm densification of the curve (error <= 0.25 mm)
    fine, _ = densify(c, 0.0005)
    sub = pts[:: max(1, pts.shape[0] // 2000)]
    dr, _ = cKDTree(fine).query(sub, k=1)
    resid = float(np.sqrt(np.mean(dr ** 2)))
    return Confidence(frac, gap, resid, int(pts.shape[0]))


def confidence_from_backing(curve: npt.ArrayLike, backed: npt.ArrayLike,
                            points: npt.ArrayLike) -> Confidence:
    """Confidence of an ordered centreline whose points are flagged as measured (`backed`) or
    inferred (recovered from RGB, bridged to a fixture). A segment counts as backed when both
    its ends are; the largest gap is the longest run of unbacked segments."""
    c = np.asarray(curve, dtype=np.float64)
    b = np.asarray(backed, dtype=bool)
    pts = np.asarray(points, dtype=np.float64)
    seg = np.linalg.norm(np.diff(c, axis=0), axis=1)
    total = float(seg.sum())
    ok = b[:-1] & b[1:]
    frac = float(seg[ok].sum() / total) if total > 0 else 0.0
    gap = run = 0.0
    for length, good in zip(seg, ok, strict=True):
        run = 0.0 if good else run + float(length)
        gap = max(gap, run)
    if pts.shape[0] == 0:
        return Confidence(frac, gap, float("inf"), 0)
    fine, _ = densify(c, 0.0005)
    sub = pts[:: max(1, pts.shape[0] // 2000)]
    dr, _ = cKDTree(fine).query(sub, k=1)
    return Confidence(frac, gap, float(np.sqrt(np.mean(dr ** 2))), int(pts.shape[0]))
