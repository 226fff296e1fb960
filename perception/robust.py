"""The robust wire estimate: the thesis's weak points (4.3.1) handled one by one.

1. Order along the mask's skeleton (ordering.skeleton_path): the RGB mask, not the depth,
   says where the wire runs and in which order; the centreline is resampled every `step_px`.
2. Each registered depth sample is assigned to its nearest centreline bin; samples near the
   mask border (flying pixels, background bleeding) are dropped (`core_fraction`).
3. Panel-plane rejection: a sample within `panel_margin_m` of the known panel plane (or behind
   it) is the panel's depth bleeding onto the wire, the failure of thesis 4.3.1.
4. Local-median rejection: a sample farther than max(floor, k sigma_z) from the running median
   of its neighbouring bins along the wire is dropped (sigma_z from the D435i model
   z^2 s / (f b)).
5. Radius compensation: depth sees the wire's front surface; the axis lies sqrt(r^2 - x^2)
   further along the ray at lateral offset x. The radius is estimated from the mask width and
   the depth (no prior thickness).
6. Recovery: bins with too little valid depth take their depth by interpolation along the wire
   from neighbouring valid bins, and their position from the RGB centreline pixel.
7. Ends: the silhouette's end caps are trimmed (one radius), unbacked end bins dropped, and an
   end near a world-model fixture is carried into it (perception.world.attach_anchors).
Each of 3-7 is switchable (RobustConfig) so its effect can be measured.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from scipy.ndimage import median_filter
from scipy.spatial import cKDTree

from models.errors import InputError
from perception.errors import NoValidDepthError, TooFewPointsError
from perception.frame import Intrinsics
from perception.ordering import SkeletonPath, refine_centreline, skeleton_path
from perception.pointcloud import backproject, transform
from perception.registration import Registered
from perception.world import PanelPlane, attach_anchors

F64 = npt.NDArray[np.float64]


@dataclass(frozen=True)
class RobustConfig:
    panel_reject: bool = True
    panel_margin_m: float = 0.004
    median_reject: bool = True
    median_window_bins: int = 4  # +- bins for the running median
    median_k_sigma: float = 4.0
    median_floor_m: float = 0.006
    radius_compensation: bool = True
    recover_gaps: bool = True
    trim_end_caps: bool = True
    # unbacked bins at the ends: "linear" extrapolates the depth of the last end_fit_bins backed
    # bins for up to end_extrapolate_bins (the rest is dropped); "trim" drops them all; "hold"
    # keeps the last depth
    end_gaps: str = "trim"
    end_fit_bins: int = 8
    end_extrapolate_bins: int = 10
    join_blobs: bool = True  # follow the wire through every blob of its colour (occlusions)
    oblique_compensation: bool = True  # r / sin(angle to the line of sight)
    anchor_ends: bool = True  # end at the world model's fixtures when they are near
    anchor_radius_m: float = 0.10
    step_px: float = 6.0  # centreline bin spacing in RGB pixels
    core_fraction: float = 0.75  # keep samples within this fraction of the half-width
    min_samples: int = 3  # per bin, to count as backed by depth
    smooth_bins: int = 2  # +- bins of the final depth smoothing
    stereo_subpixel_px: float = 0.08  # D435i depth noise model
    stereo_baseline_m: float = 0.05


@dataclass(frozen=True)
class RobustResult:
    centreline_world: F64  # (m, 3) ordered
    backed: npt.NDArray[np.bool_]  # (m,) point had valid depth after rejection
    radius_m: float
    points_world: F64  # (n, 3) kept samples, centre-corrected
    path_uv: F64  # (m, 2)
    rejected_panel: int
    rejected_median: int
    rejected_border: int
    anchors_added: int = 0


def _resample_uv(uv: F64, step_px: float, smooth: int) -> F64:
    if uv.shape[0] > 2 * smooth + 1 and smooth > 0:
        k = np.ones(2 * smooth + 1) / (2 * smooth + 1)
        pad = np.concatenate([np.repeat(uv[:1], smooth, 0), uv, np.repeat(uv[-1:], smooth, 0)])
        uv = np.stack([np.convolve(pad[:, j], k, mode="valid") for j in range(2)], axis=1)
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(uv, axis=0), axis=1))])
    m = max(2, int(round(s[-1] / step_px)) + 1)
    t = np.linspace(0.0, s[-1], m)
    return np.stack([np.interp(t, s, uv[:, 0]), np.interp(t, s, uv[:, 1])], axis=1)


def _running_median(values: F64, valid: npt.NDArray[np.bool_], half: int) -> F64:
    """Robust local reference for each bin: the median over the valid bins of a +-half window
    of each bin's value carried to the centre along the window's median slope (so that a wire
    running steeply in depth is not mistaken for outliers). NaN where no valid bin is near."""
    x = np.where(valid, values, np.nan)
    n = x.size
    # windows near the ends shift inward instead of repeating the end bin
    start = np.clip(np.arange(n) - half, 0, max(n - 1 - 2 * half, 0))
    idx = np.clip(start[:, None] + np.arange(2 * half + 1)[None, :], 0, n - 1)
    win = x[idx]
    out = np.full(n, np.nan)
    has = np.isfinite(win).sum(axis=1) >= 1
    if not has.any():
        return out
    # median slope per window from differences of valid neighbours (per bin step)
    d = np.diff(win, axis=1) / np.diff(idx, axis=1).clip(min=1)
    fin = np.isfinite(d).any(axis=1)
    slope = np.zeros(n)
    slope[fin] = np.nanmedian(d[fin], axis=1)
    carried = win + slope[:, None] * (np.arange(n)[:, None] - idx)
    out[has] = np.nanmedian(carried[has], axis=1)
    return out


def _extrapolate_ends(z: F64, backed: npt.NDArray[np.bool_], first: int, last: int,
                      fit_bins: int, max_bins: int) -> F64:
    """Depth beyond the first / last backed bin continued along a straight-line fit (over bin
    index) of the nearest `fit_bins` backed bins, for at most `max_bins` bins."""
    out = z.copy()
    idx = np.flatnonzero(backed)
    m = z.size
    for side in (0, 1):
        sel = idx[:fit_bins] if side == 0 else idx[-fit_bins:]
        if sel.size < 3:
            continue
        slope, icpt = np.polyfit(sel.astype(np.float64), z[sel], 1)
        ks = (np.arange(max(first - max_bins, 0), first) if side == 0
              else np.arange(last + 1, min(last + 1 + max_bins, m)))
        out[ks] = slope * ks + icpt
    return out


def _bin_median(values: F64, bins: npt.NDArray[np.int64], m: int) -> tuple[F64, F64]:
    """Per-bin median (NaN for empty bins) and counts, vectorised (one lexsort)."""
    order = np.lexsort((values, bins))
    v = values[order]
    counts = np.bincount(bins, minlength=m).astype(np.int64)
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
    med = np.full(m, np.nan)
    has = counts > 0
    lo = starts[has] + (counts[has] - 1) // 2
    hi = starts[has] + counts[has] // 2
    med[has] = 0.5 * (v[lo] + v[hi])
    return med, counts.astype(np.float64)


def estimate_robust(mask: npt.NDArray[np.uint8], reg: Registered, K_rgb: Intrinsics,
                    K_depth: Intrinsics, T_world_rgb: npt.ArrayLike,
                    panel: PanelPlane | None, config: RobustConfig = RobustConfig(),
                    path: SkeletonPath | None = None,
                    anchors: npt.ArrayLike | None = None) -> RobustResult:
    """`anchors`: fixture boxes (k, 2, 3) from fixture_boxes_from_world_model."""
    cfg = config
    if cfg.end_gaps not in ("trim", "hold", "linear"):
        raise InputError("robust.end_gaps", cfg.end_gaps, "'trim', 'hold' or 'linear'")
    T = np.asarray(T_world_rgb, dtype=np.float64)
    sk = path if path is not None else skeleton_path(mask)
    c_uv = _resample_uv(sk.uv, cfg.step_px, max(1, sk.scale))
    m = c_uv.shape[0]
    if m < 3:
        raise TooFewPointsError("centreline", m, 3)
    reach = float(np.percentile(sk.width_px, 90)) + 2.0 * sk.scale
    for _ in range(2):
        c_uv, width = refine_centreline(mask, c_uv, reach)
    good = width > 0
    if good.sum() < 3:
        raise TooFewPointsError("centreline", int(good.sum()), 3)
    c_uv = c_uv[good]
    m = c_uv.shape[0]
    # the mask width along the normal, smoothed along the wire
    half_px = np.maximum(median_filter(width[good], size=9, mode="nearest") / 2.0, 0.5)
    if cfg.trim_end_caps:
        # the silhouette of a rod's end extends one radius past the end of its axis
        sc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(c_uv, axis=0), axis=1))])
        lo, hi = float(half_px[0]), float(sc[-1] - half_px[-1])
        if hi - lo > 2 * cfg.step_px:
            tt = np.concatenate([[lo], sc[(sc > lo) & (sc < hi)], [hi]])
            c_uv = np.stack([np.interp(tt, sc, c_uv[:, j]) for j in range(2)], axis=1)
            half_px = np.interp(tt, sc, half_px)
            m = c_uv.shape[0]

    pts_rgb = reg.points_rgb.astype(np.float64)
    if pts_rgb.shape[0] == 0:
        raise NoValidDepthError("depth: no registered depth under the mask")
    lat_px, bins = cKDTree(c_uv).query(reg.uv_rgb.astype(np.float64), k=1)
    bins = np.asarray(bins, dtype=np.int64)
    core = lat_px <= cfg.core_fraction * half_px[bins]
    rejected_border = int((~core).sum())
    pts_world = transform(T, pts_rgb)
    keep = core.copy()
    rejected_panel = 0
    if cfg.panel_reject and panel is not None:
        on_panel = panel.signed_distance(pts_world) < cfg.panel_margin_m
        rejected_panel = int((on_panel & keep).sum())
        keep &= ~on_panel
    z = pts_rgb[:, 2]
    rejected_median = 0
    if cfg.median_reject and keep.any():
        med, counts = _bin_median(z[keep], bins[keep], m)
        ref = _running_median(med, counts > 0, cfg.median_window_bins)
        ref_s = ref[bins]
        sigma = z * z * cfg.stereo_subpixel_px / (K_depth.fx * cfg.stereo_baseline_m)
        thr = np.maximum(cfg.median_floor_m, cfg.median_k_sigma * sigma)
        far = ~(np.abs(z - ref_s) <= thr)  # NaN reference counts as far
        rejected_median = int((far & keep).sum())
        keep &= ~far
    if not keep.any():
        raise NoValidDepthError("depth: every sample under the mask was rejected (panel or "
                                "outlier); accepted: some depth on the wire")
    zk, counts = _bin_median(z[keep], bins[keep], m)
    backed = counts >= cfg.min_samples
    if backed.sum() < 2:
        raise TooFewPointsError("robust bins with depth", int(backed.sum()), 2)
    radius = float(np.median(half_px[backed] * zk[backed] / K_rgb.fx))
    rng = np.linalg.norm(pts_rgb, axis=1)
    x_m = lat_px * z / K_rgb.fx
    depth_off = np.sqrt(np.maximum(radius * radius - x_m * x_m, 0.0)) * z / rng
    idx = np.arange(m)

    def centreline(inv_sin: F64) -> tuple[F64, F64, npt.NDArray[np.bool_],
                                          npt.NDArray[np.bool_], F64]:
        zc = z + depth_off * inv_sin[bins] if cfg.radius_compensation else z.copy()
        zk, counts = _bin_median(zc[keep], bins[keep], m)
        backed = counts >= cfg.min_samples
        if cfg.recover_gaps:
            zfull = np.interp(idx, idx[backed], zk[backed])
            use = np.ones(m, dtype=bool)
            first, last = int(np.argmax(backed)), int(m - 1 - np.argmax(backed[::-1]))
            if cfg.end_gaps == "trim":  # no depth to hold on to beyond the last backed bin
                use = (idx >= first) & (idx <= last)
            elif cfg.end_gaps == "linear":
                zfull = _extrapolate_ends(zfull, backed, first, last, cfg.end_fit_bins,
                                          cfg.end_extrapolate_bins)
                use = (idx >= first - cfg.end_extrapolate_bins) & (
                    idx <= last + cfg.end_extrapolate_bins)
        else:
            zfull = np.where(backed, zk, 0.0)
            use = backed
        if cfg.smooth_bins > 0:
            w = np.where(backed, np.minimum(counts, 50.0), 0.2 if cfg.recover_gaps else 0.0)
            h = cfg.smooth_bins
            ii = np.clip(idx[:, None] + np.arange(-h, h + 1)[None, :], 0, m - 1)
            ww = w[ii]
            zs = (ww * zfull[ii]).sum(1) / np.maximum(ww.sum(1), 1e-12)
            zfull = np.where(use, zs, zfull)
        # a median filter over the bins removes a lone recovered spike
        zfull[use] = median_filter(zfull[use], size=3, mode="nearest")
        return (np.asarray(zc, dtype=np.float64), np.asarray(zfull, dtype=np.float64), use,
                np.asarray(backed, dtype=np.bool_), counts)

    # pass 1: the axis is r behind the front surface; pass 2: where the wire runs at an angle
    # theta to the line of sight, the ray through the axis meets the surface r / sin(theta)
    # in front of it
    inv_sin = np.ones(m)
    zc, zfull, use, backed, counts = centreline(inv_sin)
    if cfg.radius_compensation and cfg.oblique_compensation and use.sum() >= 3:
        c1 = backproject(c_uv[use, 0], c_uv[use, 1], zfull[use], K_rgb)
        tan = np.gradient(c1, axis=0)
        tan /= np.maximum(np.linalg.norm(tan, axis=1, keepdims=True), 1e-12)
        ray = c1 / np.linalg.norm(c1, axis=1, keepdims=True)
        sin_t = np.linalg.norm(np.cross(ray, tan), axis=1)
        inv = np.ones(m)
        inv[use] = 1.0 / np.clip(median_filter(sin_t, size=5, mode="nearest"), 0.5, 1.0)
        zc, zfull, use, backed, counts = centreline(inv)
    cen_rgb = backproject(c_uv[use, 0], c_uv[use, 1], zfull[use], K_rgb)
    kept_rgb = pts_rgb[keep] * (zc[keep] / z[keep])[:, None]
    cen_world = transform(T, cen_rgb)
    backed_use = backed[use]
    n_anchor = 0
    if cfg.anchor_ends and anchors is not None:
        boxes = np.asarray(anchors, dtype=np.float64).reshape(-1, 2, 3)
        cen_world, (pre, post) = attach_anchors(cen_world, boxes, cfg.anchor_radius_m)
        n_anchor = int(pre > 0) + int(post > 0)
        backed_use = np.concatenate([np.zeros(pre, bool), backed_use, np.zeros(post, bool)])
    return RobustResult(cen_world, backed_use, radius, transform(T, kept_rgb),
                        c_uv[use], rejected_panel, rejected_median, rejected_border, n_anchor)
