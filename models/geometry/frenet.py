"""Frenet-Serret frames, curvature and torsion of a parametric curve (thesis eqs 13-17).

``T = r'/|r'|``, ``B = r' x r'' / |r' x r''|``, ``N = B x T``, so ``T x N = B`` (right-handed),
``kappa = |r' x r''| / |r'|^3`` and ``tau = <r' x r'', r'''> / |r' x r''|^2``.

Where ``r' x r''`` vanishes (a straight stretch or an inflection, errata 11) the normal is
undefined. Such samples are flagged ``degenerate`` and get a well-defined frame instead of a
division by zero, chosen in this order:

1. ``fallback_normal`` given (the planner passes the direction toward the panel, world +x,
   or whatever it prefers): N is that vector with its tangential part removed, normalised.
2. Otherwise N is parallel-transported from the nearest non-degenerate sample (samples are
   taken as consecutive points along the curve, in the order given).
3. If no sample is non-degenerate (a straight line) or the fallback is parallel to T: N is
   the world axis least aligned with T, with its tangential part removed.

Degenerate samples report curvature as computed (near 0) and torsion 0. Where r' = 0 (a Bezier
curve with repeated end control points), T is the direction of r'' (or r'''), the sample is
degenerate and its curvature is reported as 0.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from models.errors import InputError
from models.geometry.bezier import BezierCurve

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

#: A sample is degenerate when |r' x r''| <= DEGENERATE_SIN * |r'| * max(|r''|, |r'|): the
#: tangent turns by less than 1e-9 rad per unit parameter (Bezier parameters span [0, 1]), which
#: also catches round-off r'' on a straight curve.
DEGENERATE_SIN = 1e-9


@dataclass(frozen=True, eq=False)
class FrenetFrames:
    """Frames at m samples. ``T, N, B`` (m, 3) unit and right-handed; ``curvature`` and
    ``torsion`` (m,) in 1/length units of the curve; ``degenerate`` (m,) where N is a fallback.
    ``torsion`` is NaN everywhere when no third derivative was given."""

    T: FloatArray
    N: FloatArray
    B: FloatArray
    curvature: FloatArray
    torsion: FloatArray
    degenerate: BoolArray

    def rotations(self) -> FloatArray:
        """(m, 3, 3) matrices with columns T, N, B (each a proper rotation)."""
        out: FloatArray = np.stack([self.T, self.N, self.B], axis=-1)
        return out


def _as_vectors(name: str, v: ArrayLike, m: int | None) -> FloatArray:
    a = np.asarray(v, dtype=np.float64)
    if a.ndim == 1:
        a = a.reshape(1, -1)
    if a.ndim != 2 or a.shape[1] != 3 or (m is not None and a.shape[0] != m):
        want = f"({m}, 3)" if m is not None else "(m, 3)"
        raise InputError(name, f"array of shape {a.shape}", f"an array of shape {want}")
    if not np.all(np.isfinite(a)):
        raise InputError(name, "non-finite values", "finite vectors")
    return a


def _unit_perp(v: FloatArray, t: FloatArray) -> tuple[FloatArray, BoolArray]:
    """Normalised component of v (m,3) perpendicular to unit t (m,3); ok=False if ~parallel."""
    p = v - np.sum(v * t, axis=1, keepdims=True) * t
    n = np.linalg.norm(p, axis=1)
    ok = n > 1e-9 * np.maximum(np.linalg.norm(v, axis=1), 1e-300)
    safe = np.where(ok, n, 1.0)
    return p / safe[:, None], ok


def _least_aligned_axis(t: FloatArray) -> FloatArray:
    axes = np.eye(3)
    idx = np.argmin(np.abs(t), axis=1)
    n, _ = _unit_perp(axes[idx], t)
    return n


def _transport(n_prev: FloatArray, t_prev: FloatArray, t_next: FloatArray) -> FloatArray:
    """Rotate n_prev by the minimal rotation taking t_prev to t_next (parallel transport)."""
    axis = np.cross(t_prev, t_next)
    s = float(np.linalg.norm(axis))
    c = float(np.dot(t_prev, t_next))
    if s < 1e-12:
        out = n_prev - np.dot(n_prev, t_next) * t_next
    else:
        k = axis / s
        out = n_prev * c + np.cross(k, n_prev) * s + k * np.dot(k, n_prev) * (1.0 - c)
        out = out - np.dot(out, t_next) * t_next
    result: FloatArray = out / np.linalg.norm(out)
    return result


def frenet_frames(
    d1: ArrayLike,
    d2: ArrayLike,
    d3: ArrayLike | None = None,
    fallback_normal: ArrayLike | None = None,
) -> FrenetFrames:
    """Frenet-Serret frames from derivatives r' (m,3), r'' (m,3) and optionally r''' (m,3)."""
    r1 = _as_vectors("d1", d1, None)
    m = r1.shape[0]
    r2 = _as_vectors("d2", d2, m)
    speed = np.linalg.norm(r1, axis=1)
    stopped = speed <= 0.0
    if np.any(stopped):
        # r' = 0 (e.g. repeated end control points): the tangent is the limit direction,
        # along r'' (or r'''); such samples are degenerate.
        r1 = r1.copy()
        alt = r2[stopped]
        if d3 is not None:
            r3_all = _as_vectors("d3", d3, m)
            weak = np.linalg.norm(alt, axis=1) <= 0.0
            alt[weak] = r3_all[stopped][weak]
        if np.any(np.linalg.norm(alt, axis=1) <= 0.0):
            raise InputError("d1", "a zero tangent", "a regular curve (r', r'' or r''' != 0)")
        r1[stopped] = alt
        speed = np.linalg.norm(r1, axis=1)
    T = r1 / speed[:, None]
    c = np.cross(r1, r2)
    cn = np.linalg.norm(c, axis=1)
    acc = np.linalg.norm(r2, axis=1)
    degenerate = cn <= DEGENERATE_SIN * speed * np.maximum(acc, speed)
    degenerate |= (acc == 0.0) | stopped
    good = ~degenerate
    B = np.zeros_like(T)
    N = np.zeros_like(T)
    B[good] = c[good] / cn[good, None]
    N[good] = np.cross(B[good], T[good])
    if np.any(degenerate):
        N = _fill_degenerate(N, T, degenerate, fallback_normal, m)
        B[degenerate] = np.cross(T[degenerate], N[degenerate])
    curvature = np.where(stopped, 0.0, cn / speed**3)
    if d3 is None:
        torsion = np.full(m, np.nan)
    else:
        r3 = _as_vectors("d3", d3, m)
        torsion = np.zeros(m)
        torsion[good] = np.sum(c[good] * r3[good], axis=1) / cn[good] ** 2
    return FrenetFrames(T=T, N=N, B=B, curvature=curvature, torsion=torsion, degenerate=degenerate)


def _fill_degenerate(
    N: FloatArray,
    T: FloatArray,
    degenerate: BoolArray,
    fallback_normal: ArrayLike | None,
    m: int,
) -> FloatArray:
    N = N.copy()
    bad = np.flatnonzero(degenerate)
    if fallback_normal is not None:
        f = _as_vectors("fallback_normal", fallback_normal, None)
        if f.shape[0] != 1:
            raise InputError("fallback_normal", f"array of shape {f.shape}", "one 3-vector")
        n_fb, ok = _unit_perp(np.repeat(f, bad.size, axis=0), T[bad])
        if not np.all(ok):
            n_fb[~ok] = _least_aligned_axis(T[bad][~ok])
        N[bad] = n_fb
        return N
    if bad.size == m:
        N[bad] = _least_aligned_axis(T[bad])
        return N
    # Parallel transport forward from the last good sample, then backward for a leading run.
    good_idx = np.flatnonzero(~degenerate)
    first_good = int(good_idx[0])
    for i in bad:
        if i > first_good:
            N[i] = _transport(N[i - 1], T[i - 1], T[i])
    for i in range(first_good - 1, -1, -1):
        N[i] = _transport(N[i + 1], T[i + 1], T[i])
    return N


def curve_frames(
    curve: BezierCurve, t: ArrayLike, fallback_normal: ArrayLike | None = None
) -> FrenetFrames:
    """Frames of a 3-D Bezier curve at parameters t (m,), torsion included."""
    if curve.dim != 3:
        raise InputError("curve", f"a {curve.dim}-D curve", "a 3-D curve")
    return frenet_frames(curve.d1(t), curve.d2(t), curve.d3(t), fallback_normal=fallback_normal)
