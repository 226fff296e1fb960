"""Depth-to-RGB registration (thesis 2.1.2, 3.2.2), vectorised.

Each valid depth pixel is back-projected with the depth intrinsics, moved into the RGB sensor's
frame with `T_rgb_depth` (eq 6) and projected with the RGB intrinsics (eq 5). The RGB image is
finer than the depth image (about 2 RGB pixels per depth pixel on a D435i), so each depth sample
is splatted over its footprint of s x s RGB pixels, and a z-buffer (np.minimum.at) keeps the
nearest surface where several samples land on one pixel: background seen by the depth sensor
but hidden behind the wire from the RGB sensor is dropped. RGB pixels no sample reaches stay
holes (0).

`roi` restricts the work to the RGB pixels that matter (the dilated wire mask), which is what
keeps a full-resolution frame cheap.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import numpy.typing as npt

from perception.errors import ImageSizeError, NoValidDepthError
from perception.frame import Intrinsics, RGBDFrame

F32 = npt.NDArray[np.float32]


@dataclass(frozen=True)
class Registered:
    """Depth samples registered into the RGB image."""

    depth_rgb_m: F32  # (H_rgb, W_rgb) z in the RGB frame [m], 0 = hole (only inside roi)
    points_rgb: F32  # (n, 3) kept native samples, RGB-sensor frame [m]
    uv_rgb: F32  # (n, 2) their subpixel RGB coordinates (u, v)
    footprint_px: int  # splat size s


def check_frame(frame: RGBDFrame) -> None:
    """Typed errors for the frame problems the tree can react to."""
    h, w = frame.K_rgb.height, frame.K_rgb.width
    if frame.rgb.ndim != 3 or frame.rgb.shape[:2] != (h, w) or frame.rgb.shape[2] != 3:
        raise ImageSizeError(f"rgb.shape: got {frame.rgb.shape}; accepted: ({h}, {w}, 3) "
                             "from K_rgb")
    hd, wd = frame.K_depth.height, frame.K_depth.width
    if frame.depth_mm.shape != (hd, wd):
        raise ImageSizeError(f"depth_mm.shape: got {frame.depth_mm.shape}; accepted: "
                             f"({hd}, {wd}) from K_depth")
    for name in ("T_rgb_depth", "T_world_rgb"):
        T = getattr(frame, name)
        if T.shape != (4, 4) or not np.all(np.isfinite(T)):
            raise ImageSizeError(f"{name}: got shape {T.shape}; accepted: a finite 4x4 "
                                 "transform")
    if not frame.depth_mm.any():
        raise NoValidDepthError("depth_mm: every pixel is 0 (invalid); accepted: a depth "
                                "image with valid pixels")


@lru_cache(maxsize=8)
def _rays(K: Intrinsics, R_key: bytes) -> tuple[F32, F32, F32]:
    """Per depth pixel, the unit-z ray rotated into the RGB frame: p_rgb = ray * z + t."""
    R = np.frombuffer(R_key, dtype=np.float64).reshape(3, 3)
    u = (np.arange(K.width, dtype=np.float64) - K.cx) / K.fx
    v = (np.arange(K.height, dtype=np.float64) - K.cy) / K.fy
    xs = np.broadcast_to(u[None, :], (K.height, K.width))
    ys = np.broadcast_to(v[:, None], (K.height, K.width))
    out = [(R[i, 0] * xs + R[i, 1] * ys + R[i, 2]).astype(np.float32).ravel() for i in range(3)]
    return out[0], out[1], out[2]


def register(frame: RGBDFrame, roi: npt.NDArray[np.bool_] | None = None,
             depth_scale_m: float = 1e-3) -> Registered:
    """Register the depth image to the RGB image. `roi` (H_rgb, W_rgb) bool limits the output
    to those RGB pixels (None: the whole image)."""
    check_frame(frame)
    Kd, Kc = frame.K_depth, frame.K_rgb
    T = np.asarray(frame.T_rgb_depth, dtype=np.float64)
    rx, ry, rz = _rays(Kd, np.ascontiguousarray(T[:3, :3]).tobytes())
    flat = frame.depth_mm.ravel()
    idx = np.flatnonzero(flat)
    z = flat[idx].astype(np.float32) * np.float32(depth_scale_m)
    t = T[:3, 3].astype(np.float32)
    X = rx[idx] * z + t[0]
    Y = ry[idx] * z + t[1]
    Z = rz[idx] * z + t[2]
    front = Z > 1e-3
    X, Y, Z = X[front], Y[front], Z[front]
    u = np.float32(Kc.fx) * X / Z + np.float32(Kc.cx)
    v = np.float32(Kc.fy) * Y / Z + np.float32(Kc.cy)
    s = max(1, math.ceil(Kc.fx / Kd.fx * 1.05))
    h, w = Kc.height, Kc.width
    # integer top-left of the s x s footprint centred on (u, v)
    iu0 = np.floor(u - (s - 1) / 2.0 + 0.5).astype(np.int32)
    iv0 = np.floor(v - (s - 1) / 2.0 + 0.5).astype(np.int32)
    inside = (iu0 > -s) & (iu0 < w) & (iv0 > -s) & (iv0 < h)
    if roi is not None:
        if roi.shape != (h, w):
            raise ImageSizeError(f"roi.shape: got {roi.shape}; accepted: ({h}, {w})")
        cu = np.clip(np.rint(u).astype(np.int32), 0, w - 1)
        cv = np.clip(np.rint(v).astype(np.int32), 0, h - 1)
        inside &= roi[cv, cu]
    sel = np.flatnonzero(inside)
    if sel.size == 0:
        raise NoValidDepthError("depth: no valid depth pixel lands in the wire mask; "
                                "accepted: a frame with depth on the wire")
    X, Y, Z, u, v = X[sel], Y[sel], Z[sel], u[sel], v[sel]
    iu0, iv0 = iu0[sel], iv0[sel]
    du, dv = np.meshgrid(np.arange(s, dtype=np.int32), np.arange(s, dtype=np.int32))
    pu = (iu0[:, None] + du.ravel()[None, :]).ravel()
    pv = (iv0[:, None] + dv.ravel()[None, :]).ravel()
    pz = np.repeat(Z, s * s)
    ok = (pu >= 0) & (pu < w) & (pv >= 0) & (pv < h)
    pix = pv[ok] * w + pu[ok]
    zbuf = np.full(h * w, np.inf, dtype=np.float32)
    np.minimum.at(zbuf, pix, pz[ok])
    # a sample survives when it is the nearest surface at its own centre pixel (within the
    # depth quantisation and a few mm of surface slope across one footprint)
    cu = np.clip(np.rint(u).astype(np.int32), 0, w - 1)
    cv = np.clip(np.rint(v).astype(np.int32), 0, h - 1)
    keep = Z <= zbuf[cv * w + cu] + np.float32(0.004)
    depth = np.where(np.isfinite(zbuf), zbuf, np.float32(0.0)).reshape(h, w)
    if roi is not None:
        depth = np.where(roi, depth, np.float32(0.0))
    pts = np.stack([X[keep], Y[keep], Z[keep]], axis=1)
    uv = np.stack([u[keep], v[keep]], axis=1)
    return Registered(depth, pts, uv, s)
