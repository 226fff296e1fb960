"""Arc length and resampling of a wire polyline or curve into N nodes.

``resample_arc_length`` returns N points on the polyline, both end points kept, whose
consecutive *chord* distances are equal (to ``rel_tol``; default 1e-6), which is what the
mass-spring model assumes when it sets every natural length to l = L / (N - 1) (errata 9). The
chord length is found by a bracketed root search over a forward march along the polyline:
each node is the first point further along the polyline at chord distance l from the previous
one. ``equal="arc"`` instead spaces nodes equally in polyline arc length (chords are then
shorter where the wire bends).

``curve_to_nodes(..., mode="thesis")`` is the thesis's literal reconstruction (section 3.2.4):
sample the Bezier curve at ``samples`` = 100 parameters equally spaced in t and take every fifth
sample, indices 0, 5, ..., 95. It keeps the errata-9 defects on purpose: the spacing is equal in
t, not in length, and the far end point (index 99) is missed.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import brentq

from models.errors import InputError
from models.geometry.bezier import BezierCurve

FloatArray = NDArray[np.float64]


def _check_points(points: ArrayLike, field: str = "points") -> FloatArray:
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 2 or p.shape[0] < 2 or p.shape[1] < 1:
        raise InputError(field, f"array of shape {p.shape}", "an array of shape (m, d), m >= 2")
    if not np.all(np.isfinite(p)):
        raise InputError(field, "non-finite values", "finite coordinates")
    return p


def arc_length(points: ArrayLike) -> float:
    """Polyline length: the sum of distances between consecutive points (m, d)."""
    p = _check_points(points)
    return float(np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1)))


def _equal_arc(p: FloatArray, s: FloatArray, n: int) -> FloatArray:
    targets = np.linspace(0.0, s[-1], n)
    out = np.empty((n, p.shape[1]))
    for j in range(p.shape[1]):
        out[:, j] = np.interp(targets, s, p[:, j])
    out[0], out[-1] = p[0], p[-1]
    return out


def _march(p: FloatArray, s: FloatArray, n: int, chord: float) -> tuple[FloatArray, float]:
    """Place n nodes from p[0] with equal chord; return nodes and (arc position of last - L)."""
    nodes = np.empty((n, p.shape[1]))
    nodes[0] = p[0]
    seg = 0  # current node lies on segment [seg, seg + 1]
    frac = 0.0
    total = float(s[-1])
    for k in range(1, n):
        c = nodes[k - 1]
        ahead = p[seg + 1 :]
        dist = np.linalg.norm(ahead - c, axis=1)
        hit = np.flatnonzero(dist >= chord)
        if hit.size == 0:
            # Ran off the end: extrapolate the arc position so the residual stays monotone.
            last_arc = total + (chord - float(dist[-1])) * (n - k)
            nodes[k:] = p[-1]
            return nodes, last_arc - total
        j = seg + int(hit[0])  # segment [j, j+1] crosses the sphere |x - c| = chord
        a = p[j]
        b = p[j + 1]
        u = b - a
        w = a - c
        qa = float(u @ u)
        qb = 2.0 * float(u @ w)
        qc = float(w @ w) - chord * chord
        disc = max(qb * qb - 4.0 * qa * qc, 0.0)
        lam = (-qb + np.sqrt(disc)) / (2.0 * qa)
        lo = frac if j == seg else 0.0
        lam = float(min(max(lam, lo), 1.0))
        nodes[k] = a + lam * u
        seg, frac = j, lam
    last_arc = float(s[seg] + frac * (s[seg + 1] - s[seg]))
    return nodes, last_arc - total


def resample_arc_length(
    points: ArrayLike,
    n: int,
    *,
    equal: Literal["chord", "arc"] = "chord",
    rel_tol: float = 1e-6,
) -> FloatArray:
    """N nodes along the polyline ``points`` (m, d), first and last kept, equally spaced."""
    p = _check_points(points)
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 2:
        raise InputError("n", n, "an integer >= 2")
    n = int(n)
    seg_len = np.linalg.norm(np.diff(p, axis=0), axis=1)
    keep = np.concatenate([[True], seg_len > 0.0])
    p = p[keep]
    if p.shape[0] < 2:
        raise InputError("points", "a polyline of zero length", "at least two distinct points")
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=1))])
    if equal == "arc":
        return _equal_arc(p, s, n)
    if equal != "chord":
        raise InputError("equal", equal, "'chord' or 'arc'")
    hi = float(s[-1]) / (n - 1)
    lo = float(np.linalg.norm(p[-1] - p[0])) / (n - 1)
    r_hi = _march(p, s, n, hi)[1]
    if abs(r_hi) <= rel_tol * s[-1]:
        nodes = _march(p, s, n, hi)[0]
    else:
        r_lo = _march(p, s, n, max(lo, 1e-12 * hi))[1] if lo > 0.0 else -float(s[-1])
        if not (r_lo <= 0.0 <= r_hi):
            return _equal_arc(p, s, n)  # pathological polyline: fall back to equal arc
        chord = brentq(
            lambda c: _march(p, s, n, c)[1], max(lo, 1e-12 * hi), hi, xtol=rel_tol * hi * 1e-3
        )
        nodes = _march(p, s, n, float(chord))[0]
    nodes[-1] = p[-1]
    return nodes


def curve_to_nodes(
    curve: BezierCurve,
    n: int = 20,
    mode: Literal["arc_length", "thesis"] = "arc_length",
    samples: int = 100,
) -> FloatArray:
    """Wire nodes (n, d) from a Bezier curve.

    ``arc_length``: the curve sampled densely (max(samples, 64 n) parameters), then resampled to
    equal chords with both end points kept. ``thesis``: every (samples // n)-th of ``samples``
    parameters equally spaced in t (indices 0, 5, ..., 95 for 100 and 20; errata 9).
    """
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 2:
        raise InputError("n", n, "an integer >= 2")
    if isinstance(samples, bool) or not isinstance(samples, int | np.integer) or samples < n:
        raise InputError("samples", samples, f"an integer >= n ({n})")
    if mode == "thesis":
        pts = curve.points(np.linspace(0.0, 1.0, int(samples)))
        step = int(samples) // int(n)
        out: FloatArray = pts[np.arange(int(n)) * step]
        return out
    if mode != "arc_length":
        raise InputError("mode", mode, "'arc_length' or 'thesis'")
    dense = curve.points(np.linspace(0.0, 1.0, max(int(samples), 64 * int(n))))
    return resample_arc_length(dense, int(n))
