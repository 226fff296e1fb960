"""K-means of the wire cloud into k clusters (thesis 3.3.1, errata 8).

cv2.kmeans with `attempts` restarts keeps the labelling with the lowest within-cluster sum of
squares (the "lowest variance" of the thesis). It is deterministic for a seed: the OpenCV RNG is
seeded and k-means++ centres are used.
"""

from __future__ import annotations

from dataclasses import dataclass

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


def kmeans(points: npt.ArrayLike, k: int = 20, attempts: int = 5, seed: int = 0,
           max_iter: int = 50, eps_m: float = 1e-5) -> KMeansResult:
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 2 or p.shape[0] < k:
        raise TooFewPointsError("kmeans", int(p.shape[0]) if p.ndim == 2 else 0, k)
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
