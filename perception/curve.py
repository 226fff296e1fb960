"""Curve reconstruction (thesis 3.3.2): a Bezier curve through the sorted centres, sampled at
100 points, then 20 nodes.

`mode="thesis"` takes every fifth sample (indices 0, 5, ..., 95: equal in t, far end missed);
`mode="arc_length"` resamples the curve into nodes with equal spacing, both ends kept
(errata 9). Both come from models.geometry.resample.curve_to_nodes.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
import numpy.typing as npt

from models.geometry.bezier import BezierCurve
from models.geometry.resample import arc_length, curve_to_nodes, resample_arc_length

F64 = npt.NDArray[np.float64]
NodeMode = Literal["thesis", "arc_length"]


@dataclass(frozen=True)
class CurveFit:
    samples: F64  # (samples, 3) the curve
    nodes: F64  # (n, 3)
    length_m: float  # sum of node distances (thesis 3.4.1)


def bezier_nodes(sorted_points: npt.ArrayLike, n: int = 20, mode: NodeMode = "thesis",
                 samples: int = 100) -> CurveFit:
    curve = BezierCurve(np.asarray(sorted_points, dtype=np.float64))
    pts = curve.points(np.linspace(0.0, 1.0, samples))
    nodes = curve_to_nodes(curve, n=n, mode=mode, samples=samples)
    return CurveFit(pts, nodes, arc_length(nodes))


def polyline_nodes(polyline: npt.ArrayLike, n: int = 20) -> CurveFit:
    """Nodes straight from an ordered centreline (robust method): equal spacing, ends kept."""
    p = np.asarray(polyline, dtype=np.float64)
    nodes = resample_arc_length(p, n)
    return CurveFit(p, nodes, arc_length(nodes))
