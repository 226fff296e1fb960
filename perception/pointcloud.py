"""Masked depth back-projected to a point cloud in the world frame (thesis 3.2.2).

The thesis zeroed the registered depth outside the mask and back-projected the rest
(depth_image_proc); here the same in numpy, then moved to the world with T_world_rgb.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from perception.errors import NoValidDepthError
from perception.frame import Intrinsics

F64 = npt.NDArray[np.float64]


def backproject(u: npt.ArrayLike, v: npt.ArrayLike, z_m: npt.ArrayLike, K: Intrinsics) -> F64:
    """Pixels (u, v) at depth z (camera z, metres) -> (n, 3) points in that camera's frame."""
    uu = np.asarray(u, dtype=np.float64)
    vv = np.asarray(v, dtype=np.float64)
    zz = np.asarray(z_m, dtype=np.float64)
    return np.stack([(uu - K.cx) / K.fx * zz, (vv - K.cy) / K.fy * zz, zz], axis=-1)


def project(points_cam: npt.ArrayLike, K: Intrinsics) -> F64:
    """(n, 3) camera-frame points -> (n, 2) pixel coordinates (u, v)."""
    p = np.asarray(points_cam, dtype=np.float64)
    return np.stack([K.fx * p[:, 0] / p[:, 2] + K.cx, K.fy * p[:, 1] / p[:, 2] + K.cy], axis=1)


def transform(T_a_b: npt.ArrayLike, points_b: npt.ArrayLike) -> F64:
    """Apply a 4x4 transform to (n, 3) points."""
    T = np.asarray(T_a_b, dtype=np.float64)
    p = np.asarray(points_b, dtype=np.float64)
    return p @ T[:3, :3].T + T[:3, 3]


def masked_cloud(depth_rgb_m: npt.NDArray[np.floating], mask: npt.NDArray[np.generic],
                 K_rgb: Intrinsics, T_world_rgb: npt.ArrayLike,
                 max_points: int | None = None, origin_vu: tuple[int, int] = (0, 0)) -> F64:
    """World points of the mask pixels that carry registered depth. `max_points` keeps an even
    stride of the pixels (deterministic) when there are more. `depth_rgb_m` may be a crop of
    the registered image whose top-left pixel is `origin_vu` (the mask is cropped to match)."""
    v0, u0 = origin_vu
    h, w = depth_rgb_m.shape
    sel = (np.asarray(mask)[v0:v0 + h, u0:u0 + w] > 0) & (depth_rgb_m > 0)
    v, u = np.nonzero(sel)
    if u.size == 0:
        raise NoValidDepthError("depth: no mask pixel carries valid registered depth; "
                                "accepted: a wire with depth under its RGB mask")
    if max_points is not None and u.size > max_points:
        keep = np.linspace(0, u.size - 1, max_points).astype(np.int64)
        u, v = u[keep], v[keep]
    pts = backproject(u + u0, v + v0, depth_rgb_m[v, u], K_rgb)
    return transform(T_world_rgb, pts)
