"""Synthetic RGB-D frames with exact ground truth, for unit tests and benchmarks without the rig.

A tube of known radius along a known 3D centreline hangs in front of a flat panel (plane
x = panel_x, facing -x). Both sensors are rendered exactly (ray / sphere-swept-tube and ray /
plane intersection, z-buffered); the depth then gets a simple D435i-like noise model:
Gaussian sigma_z = z^2 s / (f b), holes on the wire, background depth bleeding onto stretches
of the wire and near its silhouette, flying pixels at its edges, then mm quantisation.
Pure numpy: no MuJoCo here.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from perception.frame import Intrinsics, RGBDFrame

F64 = npt.NDArray[np.float64]

# camera optical axes in the world (rig.md: on a stand at x=-14 in, z=16 in, looking along +x)
R_WORLD_CAM = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
CAMERA_WORLD = np.array([-0.3556, 0.0, 0.4064])


@dataclass(frozen=True)
class Rig:
    K_rgb: Intrinsics
    K_depth: Intrinsics
    T_world_rgb: F64
    T_rgb_depth: F64

    @property
    def T_world_depth(self) -> F64:
        return np.asarray(self.T_world_rgb @ self.T_rgb_depth, dtype=np.float64)


def d435_rig(scale: int = 1) -> Rig:
    """A D435i-like pair (1920 x 1080 RGB, 1280 x 720 depth, 15 mm apart); `scale` divides the
    resolutions (for fast tests)."""
    s = float(scale)
    K_rgb = Intrinsics(1920 // scale, 1080 // scale, 1390.0 / s, 1390.0 / s,
                       (959.5 + 0.5) / s - 0.5, (539.5 + 0.5) / s - 0.5)
    K_depth = Intrinsics(1280 // scale, 720 // scale, 645.0 / s, 645.0 / s,
                         (639.5 + 0.5) / s - 0.5, (359.5 + 0.5) / s - 0.5)
    T_world_rgb = np.eye(4)
    T_world_rgb[:3, :3] = R_WORLD_CAM
    T_world_rgb[:3, 3] = CAMERA_WORLD
    T_rgb_depth = np.eye(4)
    T_rgb_depth[:3, 3] = [0.015, 0.0, 0.0]  # depth origin 15 mm to the RGB sensor's right
    return Rig(K_rgb, K_depth, T_world_rgb, T_rgb_depth)


@dataclass(frozen=True)
class DepthNoise:
    subpixel_px: float = 0.08
    baseline_m: float = 0.05
    hole_prob: float = 0.05  # per wire pixel
    bleed_runs: int = 2  # stretches of the wire whose depth is the background's
    bleed_run_fraction: float = 0.06  # each, as a fraction of the wire
    edge_bleed_px: float = 0.0  # silhouette band that takes the background depth
    flying_prob: float = 0.3  # per silhouette-edge pixel: depth mixed fg/bg

    @staticmethod
    def none() -> DepthNoise:
        return DepthNoise(0.0, 0.05, 0.0, 0, 0.0, 0.0, 0.0)


def wire_curve(layout: str = "horizontal", n: int = 200, seed: int = 0) -> F64:
    """A smooth slack wire in front of the panel, its ends near the panel face."""
    rng = np.random.default_rng(seed)
    s = np.linspace(0.0, 1.0, n)
    bulge = 0.06 + 0.04 * rng.random()
    sag = 0.08 + 0.06 * rng.random()
    wig = 0.03 * (rng.random() - 0.5)
    x = 0.515 - bulge * np.sin(np.pi * s)
    if layout == "horizontal":
        y = 0.26 - 0.52 * s + wig * np.sin(2 * np.pi * s)
        z = 0.46 - sag * np.sin(np.pi * s) + 0.03 * (rng.random() - 0.5) * s
    else:
        z = 0.66 - 0.46 * s
        y = 0.02 + sag * 0.7 * np.sin(np.pi * s) + wig * np.sin(2 * np.pi * s)
    return np.stack([x, y, z], axis=1)


def _sample_centreline(c: F64, step: float) -> F64:
    seg = np.linalg.norm(np.diff(c, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    t = np.linspace(0.0, s[-1], max(2, int(s[-1] / step) + 1))
    return np.stack([np.interp(t, s, c[:, j]) for j in range(3)], axis=1)


def _render(K: Intrinsics, T_world_cam: F64, centres_w: F64, radius: float, panel_x: float,
            ) -> tuple[F64, F64, npt.NDArray[np.int64], F64]:
    """Per pixel: z of the nearest surface, z of the panel alone, the index of the sphere hit
    (-1 = panel) and the shading cosine."""
    R, t = T_world_cam[:3, :3], T_world_cam[:3, 3]
    h, w = K.height, K.width
    u = (np.arange(w) - K.cx) / K.fx
    v = (np.arange(h) - K.cy) / K.fy
    dx = R[0, 0] * u[None, :] + R[0, 1] * v[:, None] + R[0, 2]  # world x of ray (z_cam=1)
    with np.errstate(divide="ignore"):
        z_panel = np.where(dx > 1e-9, (panel_x - t[0]) / np.maximum(dx, 1e-9), 0.0)
    C = (centres_w - t) @ R  # sphere centres in the camera frame
    zc = C[:, 2]
    rp = int(np.ceil(K.fx * radius / zc.min())) + 1
    cu = np.rint(K.fx * C[:, 0] / zc + K.cx).astype(np.int64)
    cv = np.rint(K.fy * C[:, 1] / zc + K.cy).astype(np.int64)
    off = np.arange(-rp, rp + 1)
    pu = (cu[:, None, None] + off[None, None, :]).repeat(off.size, 1)
    pv = (cv[:, None, None] + off[None, :, None]).repeat(off.size, 2)
    sid = np.broadcast_to(np.arange(C.shape[0])[:, None, None], pu.shape)
    pu, pv, sid = pu.ravel(), pv.ravel(), sid.ravel()
    ok = (pu >= 0) & (pu < w) & (pv >= 0) & (pv < h)
    pu, pv, sid = pu[ok], pv[ok], sid[ok]
    d = np.stack([(pu - K.cx) / K.fx, (pv - K.cy) / K.fy, np.ones(pu.size)], axis=1)
    Cs = C[sid]
    a = (d * d).sum(1)
    b = -2.0 * (d * Cs).sum(1)
    c = (Cs * Cs).sum(1) - radius * radius
    disc = b * b - 4 * a * c
    hit = disc >= 0
    zt = (-b[hit] - np.sqrt(disc[hit])) / (2 * a[hit])
    pix = pv[hit] * w + pu[hit]
    zbuf = np.full(h * w, np.inf)
    np.minimum.at(zbuf, pix, zt)
    win = zt <= zbuf[pix] + 1e-12
    hit_id = -np.ones(h * w, dtype=np.int64)
    hit_id[pix[win]] = sid[hit][win]
    shade = np.zeros(h * w)
    dd = d[hit][win]
    nrm = (dd * zt[win][:, None] - Cs[hit][win]) / radius
    shade[pix[win]] = np.clip(-(nrm * dd).sum(1) / np.linalg.norm(dd, axis=1), 0.0, 1.0)
    z = np.where(np.isfinite(zbuf), zbuf, np.inf).reshape(h, w)
    z = np.minimum(z, np.where(z_panel > 0, z_panel, np.inf))
    return z, z_panel, hit_id.reshape(h, w), shade.reshape(h, w)


def render_frame(centreline_world: npt.ArrayLike, radius_m: float, rig: Rig | None = None,
                 noise: DepthNoise | None = None, seed: int = 0, panel_x_m: float = 0.54,
                 ) -> RGBDFrame:
    rig = rig if rig is not None else d435_rig()
    noise = noise if noise is not None else DepthNoise()
    rng = np.random.default_rng(seed)
    c = np.asarray(centreline_world, dtype=np.float64)
    centres = _sample_centreline(c, radius_m / 4.0)
    # RGB
    _, _, hit_rgb, shade = _render(rig.K_rgb, rig.T_world_rgb, centres, radius_m, panel_x_m)
    h, w = hit_rgb.shape
    panel_rgb = np.array([190.0, 185.0, 170.0]) + rng.normal(0, 6, (h, w, 1))
    pink = np.array([255.0, 100.0, 170.0])[None, None, :] * (0.55 + 0.45 * shade[..., None])
    img = np.where((hit_rgb >= 0)[..., None], pink, panel_rgb) + rng.normal(0, 3, (h, w, 3))
    rgb = np.clip(img, 0, 255).astype(np.uint8)
    # depth
    Kd = rig.K_depth
    z, z_panel, hit_d, _ = _render(Kd, rig.T_world_depth, centres, radius_m, panel_x_m)
    wire = hit_d >= 0
    zn = z.copy()
    if noise.bleed_runs > 0 and noise.bleed_run_fraction > 0:
        n_c = centres.shape[0]
        run = max(1, int(noise.bleed_run_fraction * n_c))
        for _ in range(noise.bleed_runs):
            s0 = int(rng.integers(int(0.1 * n_c), max(int(0.9 * n_c) - run, int(0.1 * n_c) + 1)))
            sel = wire & (hit_d >= s0) & (hit_d < s0 + run)
            zn[sel] = z_panel[sel]
    if noise.edge_bleed_px > 0 or noise.flying_prob > 0:
        import cv2  # local: only the noise model needs it

        wm = wire.astype(np.uint8)
        dist_in = cv2.distanceTransform(wm, cv2.DIST_L2, 3)
        if noise.edge_bleed_px > 0:
            band = wire & (dist_in <= noise.edge_bleed_px)
            zn[band] = z_panel[band]
        ring = (cv2.dilate(wm, np.ones((3, 3), np.uint8)) > 0) & (dist_in <= 1.0)
        fly = ring & (rng.random(z.shape) < noise.flying_prob)
        mix = rng.random(z.shape)
        zn[fly] = (mix * z + (1 - mix) * z_panel)[fly]
    sigma = zn * zn * noise.subpixel_px / (Kd.fx * noise.baseline_m)
    zn = zn + rng.normal(0.0, 1.0, z.shape) * sigma
    if noise.hole_prob > 0:
        zn[wire & (rng.random(z.shape) < noise.hole_prob)] = 0.0
    zn[~np.isfinite(zn)] = 0.0
    depth_mm = np.clip(np.rint(zn * 1000.0), 0, 65535).astype(np.uint16)
    return RGBDFrame(rgb, depth_mm, rig.K_rgb, rig.K_depth, rig.T_rgb_depth.copy(),
                     rig.T_world_rgb.copy(), 0.0)


def panel_world_model(panel_x_m: float = 0.54) -> dict[str, object]:
    """The rig world-model fragment perception needs: the panel box whose -x face is at
    panel_x_m."""
    return {"units": "m", "panel": {"center": [panel_x_m + 0.01, 0.0, 0.40],
                                    "size": [0.02, 0.9144, 0.6096]}}
