"""Bezier curves of any order (thesis eqs 7-9) with derivatives up to the third.

The Bernstein basis ``b_{i,n}(t) = C(n, i) t^i (1 - t)^(n - i)`` is evaluated in log space
(``gammaln`` for the binomial, ``xlogy``/``xlog1py`` for the powers, exact at t = 0 and t = 1),
so it neither overflows nor loses the end points for orders of 19, 100 or 1000. The k-th
derivative is the Bezier curve of order n - k over the k-th forward differences of the control
points, scaled by n! / (n - k)! (eqs 8, 9 and their third-order analogue used for torsion).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.special import gammaln, xlog1py, xlogy

from models.errors import InputError

FloatArray = NDArray[np.float64]


def bernstein_basis(order: int, t: ArrayLike) -> FloatArray:
    """Bernstein basis of ``order`` at parameters ``t`` (m,) in [0, 1] -> (m, order + 1)."""
    if order < 0:
        raise InputError("order", order, "an integer >= 0")
    tt = _check_t(t)
    i = np.arange(order + 1, dtype=np.float64)
    log_binom = gammaln(order + 1.0) - gammaln(i + 1.0) - gammaln(order - i + 1.0)
    log_b = (
        log_binom[None, :]
        + xlogy(i[None, :], tt[:, None])
        + xlog1py(order - i[None, :], -tt[:, None])
    )
    basis: FloatArray = np.exp(log_b)
    return basis


def _check_t(t: ArrayLike) -> FloatArray:
    tt = np.asarray(t, dtype=np.float64)
    if tt.ndim == 0:
        tt = tt.reshape(1)
    if tt.ndim != 1:
        raise InputError("t", f"array of shape {tt.shape}", "a 1-D array of parameters")
    if not np.all(np.isfinite(tt)) or np.any(tt < 0.0) or np.any(tt > 1.0):
        raise InputError("t", tt.tolist(), "finite parameters in [0, 1]")
    return tt


@dataclass(frozen=True, eq=False)
class BezierCurve:
    """Bezier curve over ``control_points`` (n + 1, d); its order is n (eq 7).

    The first and last control points are the curve's end points; interior ones generally do
    not lie on it (errata 9: an order-19 curve through 20 K-means centres smooths and shrinks).
    """

    control_points: FloatArray
    _diffs: tuple[FloatArray, ...] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        p = np.array(self.control_points, dtype=np.float64, copy=True)
        if p.ndim != 2 or p.shape[0] < 2 or p.shape[1] < 1:
            raise InputError(
                "control_points", f"array of shape {p.shape}", "an array of shape (n+1, d), n >= 1"
            )
        if not np.all(np.isfinite(p)):
            raise InputError("control_points", "non-finite values", "finite coordinates")
        p.setflags(write=False)
        object.__setattr__(self, "control_points", p)
        n = p.shape[0] - 1
        diffs: list[FloatArray] = []
        scale = 1.0
        for k in range(1, 4):
            if k > n:
                diffs.append(np.zeros((1, p.shape[1])))
                continue
            scale *= n - k + 1
            d = np.diff(p, n=k, axis=0) * scale
            d.setflags(write=False)
            diffs.append(d)
        object.__setattr__(self, "_diffs", tuple(diffs))

    @property
    def order(self) -> int:
        return int(self.control_points.shape[0] - 1)

    @property
    def dim(self) -> int:
        return int(self.control_points.shape[1])

    def points(self, t: ArrayLike) -> FloatArray:
        """B(t) (eq 7): (m,) -> (m, d)."""
        return self._eval(self.control_points, t)

    def d1(self, t: ArrayLike) -> FloatArray:
        """dB/dt (eq 8): (m,) -> (m, d)."""
        return self._eval(self._diffs[0], t)

    def d2(self, t: ArrayLike) -> FloatArray:
        """d2B/dt2 (eq 9): (m,) -> (m, d)."""
        return self._eval(self._diffs[1], t)

    def d3(self, t: ArrayLike) -> FloatArray:
        """d3B/dt3 (for torsion, eq 17): (m,) -> (m, d)."""
        return self._eval(self._diffs[2], t)

    def derivative(self, k: int, t: ArrayLike) -> FloatArray:
        """k-th derivative, k in 0..3."""
        if k == 0:
            return self.points(t)
        if k not in (1, 2, 3):
            raise InputError("k", k, "0, 1, 2 or 3")
        return self._eval(self._diffs[k - 1], t)

    @staticmethod
    def _eval(ctrl: FloatArray, t: ArrayLike) -> FloatArray:
        basis = bernstein_basis(ctrl.shape[0] - 1, t)
        out: FloatArray = basis @ ctrl
        return out
