"""Algorithm 1 (thesis 3.3.1): drop a cluster centre that has no neighbour within max_dist.

Errata 7: the printed pseudo-code never resets `mindist`, so after the first point every later
point inherits the smallest distance seen so far and is never removed. `mindist` starts at
infinity for each point here. `remove_outliers_thesis` keeps the literal loop (mindist set
once) for comparison.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

F64 = npt.NDArray[np.float64]
Bool = npt.NDArray[np.bool_]


def nearest_neighbour_distance(points: npt.ArrayLike) -> F64:
    p = np.asarray(points, dtype=np.float64)
    d = np.linalg.norm(p[:, None, :] - p[None, :, :], axis=-1)
    np.fill_diagonal(d, np.inf)
    return np.asarray(d.min(axis=1), dtype=np.float64)


def inlier_mask(points: npt.ArrayLike, max_dist_m: float) -> Bool:
    """Algorithm 1 with errata 7: True where a point has a neighbour closer than max_dist_m."""
    p = np.asarray(points, dtype=np.float64)
    if p.shape[0] < 2:
        return np.ones(p.shape[0], dtype=bool)
    # the thesis removes when mindist >= maxdistance
    return np.asarray(nearest_neighbour_distance(p) < max_dist_m, dtype=np.bool_)


def inlier_mask_thesis(points: npt.ArrayLike, max_dist_m: float) -> Bool:
    """The printed Algorithm 1, literally: mindist is initialised once, before the loop."""
    p = np.asarray(points, dtype=np.float64)
    n = p.shape[0]
    keep = np.ones(n, dtype=bool)
    mindist = np.inf
    for i in range(n):
        for j in range(n):
            if i != j:
                dist = float(np.linalg.norm(p[i] - p[j]))
                if dist <= mindist:
                    mindist = dist
        if mindist >= max_dist_m:
            keep[i] = False
    return keep


def auto_max_dist(points: npt.ArrayLike, factor: float = 3.0) -> float:
    """A scale-free threshold: `factor` x the median nearest-neighbour spacing of the centres
    (the thesis gave no value; centres of a chain sit about one spacing apart)."""
    nn = nearest_neighbour_distance(points)
    return float(factor * np.median(nn[np.isfinite(nn)]))
