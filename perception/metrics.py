"""Accuracy against ground truth in the thesis's terms (4.1.1): mean and variance of the
position error between the estimated wire and the true one, in 3D and in 2D (in the panel
plane: world y-z on this rig, errata 10), in metres with inch and mm views.

Distances are symmetric, so a short or shrunken estimate cannot look good: the estimate's
polyline through its nodes is sampled at `samples` equal-arc points and each is measured to the
true curve, and the true curve is sampled likewise and measured to the estimate; mean and
variance are over both sets. Ground truth is either the rod points directly (`truth`), or, as
the thesis did with its 10 AprilTags, a Bezier curve through the marker points
(`marker_truth`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from models.geometry.bezier import BezierCurve
from models.geometry.resample import resample_arc_length
from models.units import INCH_M
from perception.confidence import point_to_polyline

F64 = npt.NDArray[np.float64]


@dataclass(frozen=True)
class WireErrors:
    mean_3d_m: float
    var_3d_m2: float
    max_3d_m: float
    mean_2d_m: float
    var_2d_m2: float
    max_2d_m: float
    length_error_m: float  # estimated length - true length

    def to_dict(self) -> dict[str, float]:
        i, i2 = INCH_M, INCH_M * INCH_M
        return {
            "mean_3d_in": self.mean_3d_m / i, "var_3d_in2": self.var_3d_m2 / i2,
            "max_3d_in": self.max_3d_m / i,
            "mean_2d_in": self.mean_2d_m / i, "var_2d_in2": self.var_2d_m2 / i2,
            "max_2d_in": self.max_2d_m / i,
            "mean_3d_mm": self.mean_3d_m * 1e3, "var_3d_mm2": self.var_3d_m2 * 1e6,
            "mean_2d_mm": self.mean_2d_m * 1e3, "var_2d_mm2": self.var_2d_m2 * 1e6,
            "length_error_mm": self.length_error_m * 1e3,
        }


def marker_truth(marker_points: npt.ArrayLike, samples: int = 100) -> F64:
    """The thesis's ground truth: a Bezier curve through the (10) markers, `samples` points."""
    curve = BezierCurve(np.asarray(marker_points, dtype=np.float64))
    return curve.points(np.linspace(0.0, 1.0, samples))


def _symmetric(est: F64, truth: F64, samples: int) -> F64:
    a = resample_arc_length(est, samples, equal="arc")
    b = resample_arc_length(truth, samples, equal="arc")
    return np.concatenate([point_to_polyline(a, truth), point_to_polyline(b, est)])


def wire_errors(estimate_nodes: npt.ArrayLike, truth_points: npt.ArrayLike,
                samples: int = 100) -> WireErrors:
    est = np.asarray(estimate_nodes, dtype=np.float64)
    tru = np.asarray(truth_points, dtype=np.float64)
    d3 = _symmetric(est, tru, samples)
    d2 = _symmetric(est[:, 1:3], tru[:, 1:3], samples)  # panel plane = world y-z (this rig)
    length = float(np.linalg.norm(np.diff(est, axis=0), axis=1).sum()
                   - np.linalg.norm(np.diff(tru, axis=0), axis=1).sum())
    return WireErrors(float(d3.mean()), float(d3.var()), float(d3.max()), float(d2.mean()),
                      float(d2.var()), float(d2.max()), length)
