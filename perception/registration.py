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
from functools import cached_property, lru_cache

import cv2
import numpy as np
import numpy.typing as npt

from perception.errors import ImageSizeError, NoValidDepthError
from perception.frame import Intrinsics, RGBDFrame

F32 = npt.NDArray[np.float32]


@dataclass(frozen=True)
class Registered:
    """Depth samples registered into the RGB image. The z-buffer is kept only over the
    bounding box the samples reach (`zbuf_local` at `origin_vu`); `depth_rgb_m` builds the
    full-size registered depth image on first use."""

    points_rgb: F32  # (n, 3) kept native samples, RGB-sensor frame [m]
    uv_rgb: F32  # (n, 2) their subpixel RGB coordinates (u, v)
    footprint_px: int  # splat size s
    zbuf_local: F32  # (bh, bw) z-buffer [m], 0 = hole
    origin_vu: tuple[int, int]  # top-left (v, u) of zbuf_local in the RGB image
    shape_rgb: tuple[int, int]  # (H_rgb, W_rgb)
    roi: npt.NDArray[np.bool_] | None = None

    @cached_property
    def depth_rgb_m(self) -> F32:
        """(H_rgb, W_rgb) z in the RGB frame [m], 0 = hole (and outside roi)."""
        out = np.zeros(self.shape_rgb, dtype=np.float32)
        v0, u0 = self.origin_vu
        bh, bw = self.zbuf_local.shape
        out[v0:v0 + bh, u0:u0 + bw] = self.zbuf_local
        if self.roi is not None:
            out[~self.roi] = 0.0
        return out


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
def _ray_axes(K: Intrinsics) -> tuple[F32, F32]:
    """Normalised image coordinates of the depth image's columns and rows."""
    u = ((np.arange(K.width, dtype=np.float64) - K.cx) / K.fx).astype(np.float32)
    v = ((np.arange(K.height, dtype=np.float64) - K.cy) / K.fy).astype(np.float32)
    return u, v


BLOCK_PX = 8  # depth-image block size of the ROI preselection
Z_MIN_M = 0.25  # nearest depth that can occur (D435i minimum range is about 0.28 m)


@lru_cache(maxsize=8)
def _block_cells(Kd: Intrinsics, Kc: Intrinsics, T_key: bytes) -> tuple[
        npt.NDArray[np.int64], npt.NDArray[np.int64], int]:
    """For each BLOCK_PX x BLOCK_PX block of the depth image, the RGB pixel its centre ray hits
    at infinite depth, and the bound on how far a finite depth can shift it (parallax of the
    baseline at Z_MIN_M, plus the block's own size)."""
    T = np.frombuffer(T_key, dtype=np.float64).reshape(4, 4)
    B = BLOCK_PX
    nbv, nbu = -(-Kd.height // B), -(-Kd.width // B)
    uc = np.minimum(np.arange(nbu) * B + (B - 1) / 2.0, Kd.width - 1)
    vc = np.minimum(np.arange(nbv) * B + (B - 1) / 2.0, Kd.height - 1)
    ray = np.stack(np.broadcast_arrays(((uc - Kd.cx) / Kd.fx)[None, :],
                                       ((vc - Kd.cy) / Kd.fy)[:, None], 1.0), axis=-1)
    r = ray @ T[:3, :3].T
    ok = r[..., 2] > 1e-6
    rz = np.where(ok, r[..., 2], 1.0)
    u = np.where(ok, Kc.fx * r[..., 0] / rz + Kc.cx, -1e9)
    v = np.where(ok, Kc.fy * r[..., 1] / rz + Kc.cy, -1e9)
    # |u - u_inf| <= fx (|tx| + |tz| tan) / z; tan < 1.5 covers any field of view used here
    shift = max(Kc.fx, Kc.fy) * 2.5 * float(np.abs(T[:3, 3]).sum()) / Z_MIN_M
    margin = int(np.ceil(shift + B * Kc.fx / Kd.fx))
    return (np.rint(u).astype(np.int64), np.rint(v).astype(np.int64), margin)


def _candidates(frame: RGBDFrame, roi: npt.NDArray[np.bool_]) -> npt.NDArray[np.bool_]:
    """Depth pixels that can land in `roi` (conservative), by blocks."""
    Kd, Kc = frame.K_depth, frame.K_rgb
    T = np.ascontiguousarray(frame.T_rgb_depth, dtype=np.float64)
    bu, bv, margin = _block_cells(Kd, Kc, T.tobytes())
    cell = 8
    small = (cv2.resize(roi.astype(np.uint8) * 255, (-(-Kc.width // cell),
                        -(-Kc.height // cell)), interpolation=cv2.INTER_AREA) > 0).astype(np.uint8)
    k = 2 * (-(-margin // cell)) + 1
    grown = cv2.dilate(small, np.ones((k, k), np.uint8)) > 0
    cu, cv_ = bu // cell, bv // cell
    inside = (cu >= 0) & (cu < grown.shape[1]) & (cv_ >= 0) & (cv_ < grown.shape[0])
    sel = np.zeros(bu.shape, dtype=bool)
    sel[inside] = grown[cv_[inside], cu[inside]]
    full = sel.repeat(BLOCK_PX, 0).repeat(BLOCK_PX, 1)
    return np.ascontiguousarray(full[:Kd.height, :Kd.width])


def register(frame: RGBDFrame, roi: npt.NDArray[np.bool_] | None = None,
             depth_scale_m: float = 1e-3) -> Registered:
    """Register the depth image to the RGB image. `roi` (H_rgb, W_rgb) bool limits the output
    to those RGB pixels (None: the whole image)."""
    check_frame(frame)
    Kd, Kc = frame.K_depth, frame.K_rgb
    T = np.asarray(frame.T_rgb_depth, dtype=np.float64)
    xn, yn = _ray_axes(Kd)
    if roi is not None and roi.shape != (Kc.height, Kc.width):
        raise ImageSizeError(f"roi.shape: got {roi.shape}; accepted: ({Kc.height}, {Kc.width})")
    flat = frame.depth_mm.ravel()
    if roi is not None:
        idx = np.flatnonzero(_candidates(frame, roi).ravel() & (flat > 0))
    else:
        idx = np.flatnonzero(flat)
    z = flat[idx].astype(np.float32) * np.float32(depth_scale_m)
    t = T[:3, 3].astype(np.float32)
    R = T[:3, :3].astype(np.float32)
    a = xn[idx % Kd.width] * z  # depth-frame x, y, z of each sample
    b = yn[idx // Kd.width] * z
    X = R[0, 0] * a + R[0, 1] * b + R[0, 2] * z + t[0]
    Y = R[1, 0] * a + R[1, 1] * b + R[1, 2] * z + t[1]
    Z = R[2, 0] * a + R[2, 1] * b + R[2, 2] * z + t[2]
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
    pu, pv, pz = pu[ok], pv[ok], pz[ok]
    # the z-buffer only over the bounding box the splats reach
    u0, v0 = int(pu.min()), int(pv.min())
    bw, bh = int(pu.max()) - u0 + 1, int(pv.max()) - v0 + 1
    zbuf = np.full(bh * bw, np.inf, dtype=np.float32)
    np.minimum.at(zbuf, (pv - v0) * bw + (pu - u0), pz)
    # a sample survives when it is the nearest surface at its own centre pixel (within the
    # depth quantisation and a few mm of surface slope across one footprint)
    cu = np.clip(np.rint(u).astype(np.int32), u0, u0 + bw - 1) - u0
    cv = np.clip(np.rint(v).astype(np.int32), v0, v0 + bh - 1) - v0
    keep = Z <= zbuf[cv * bw + cu] + np.float32(0.004)
    zloc = np.where(np.isfinite(zbuf), zbuf, np.float32(0.0)).reshape(bh, bw)
    pts = np.stack([X[keep], Y[keep], Z[keep]], axis=1)
    uv = np.stack([u[keep], v[keep]], axis=1)
    return Registered(pts, uv, s, zloc, (v0, u0), (h, w), roi)
