"""K-means of the wire cloud into k clusters (thesis 2.1.3, 3.3.1, errata 8).

`attempts` restarts keep the labelling with the lowest within-cluster sum of squares (the
"lowest variance" of the thesis). Deterministic for a seed.

`init="random"` (default) is the thesis's algorithm (2.1.3, Figure 4): each attempt starts from
k distinct data points drawn at random, then Lloyd iterations (assign to the nearest mean,
move each mean to its cluster's centroid) until the labels stop changing. `init="pp"` is
cv2.kmeans with k-means++ seeding (seeds drawn with probability proportional to the squared
distance from the seeds so far), which the thesis does not describe. Either way a dense clump
of stray points (panel depth under the mask) ends with a centre of its own: a cluster that
holds the clump loses its wire points to its neighbours as its mean is pulled away, and the
lowest-WCSS restart favours it. Algorithm 1 cannot remove such centres when they neighbour
each other, so the thesis pipeline needs a clean cloud (docs/perception.md).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import cv2
import numpy as np
import numpy.typing as npt

from perception.errors import TooFewPointsError

F64 = npt.NDArray[np.float64]


@dataclass(frozen=True)
class KMeansResult:
    centers: F64  # (k, 3) world [m]
    labels: npt.NDArray[np.int32]  # (n,)
    compactness: float  # within-cluster sum of squared distances [m^2]
    counts: npt.NDArray[np.int64]  # (k,) points per cluster


KMeansInit = Literal["random", "pp"]


def _lloyd_random(p: F64, k: int, attempts: int, seed: int, max_iter: int) -> KMeansResult:
    """Thesis 2.1.3: random data points as the initial means, Lloyd iterations, best of
    `attempts` by within-cluster sum of squares."""
    rng = np.random.default_rng(seed)
    n = p.shape[0]
    best: KMeansResult | None = None
    for _ in range(max(1, attempts)):
        centers = p[rng.choice(n, size=k, replace=False)].copy()
        labels = np.full(n, -1, dtype=np.int64)
        for _ in range(max_iter):
            d2 = ((p[:, None, :] - centers[None, :, :]) ** 2).sum(axis=2)
            new = np.argmin(d2, axis=1)
            if np.array_equal(new, labels):
                break
            labels = new
            counts = np.bincount(labels, minlength=k)
            sums = np.stack([np.bincount(labels, weights=p[:, j], minlength=k)
                             for j in range(3)], axis=1)
            filled = counts > 0  # an emptied cluster keeps its mean
            centers[filled] = sums[filled] / counts[filled, None]
        d2 = ((p[:, None, :] - centers[None, :, :]) ** 2).sum(axis=2)
        labels = np.argmin(d2, axis=1)
        wcss = float(d2[np.arange(n), labels].sum())
        if best is None or wcss < best.compactness:
            best = KMeansResult(centers.copy(), labels.astype(np.int32), wcss,
                                np.bincount(labels, minlength=k).astype(np.int64))
    assert best is not None
    return best


def kmeans(points: npt.ArrayLike, k: int = 20, attempts: int = 5, seed: int = 0,
           max_iter: int = 50, eps_m: float = 1e-5, init: KMeansInit = "random") -> KMeansResult:
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 2 or p.shape[0] < k:
        raise TooFewPointsError("kmeans", int(p.shape[0]) if p.ndim == 2 else 0, k)
    if init == "random":
        return _lloyd_random(p, int(k), int(attempts), int(seed), int(max_iter))
    # centre and scale for float32 precision; compactness is reported back in metres^2
    mu = p.mean(axis=0)
    data = ((p - mu) * 100.0).astype(np.float32)  # centimetres
    cv2.setRNGSeed(int(seed))
    criteria = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, int(max_iter),
                float(eps_m * 100.0))
    compact, labels, centers = cv2.kmeans(data, int(k), None, criteria, int(attempts),
                                          cv2.KMEANS_PP_CENTERS)
    lab = labels.ravel().astype(np.int32)
    counts = np.bincount(lab, minlength=k).astype(np.int64)
    return KMeansResult(centers.astype(np.float64) / 100.0 + mu, lab, float(compact) * 1e-4,
                        counts)
