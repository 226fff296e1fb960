"""Depth-to-RGB registration on synthetic geometry with an exact answer: a plane and a sphere
at known depths, seen by two pinhole sensors 15 mm apart."""

from __future__ import annotations

import numpy as np
import pytest

from perception.errors import ImageSizeError, NoValidDepthError
from perception.frame import Intrinsics, RGBDFrame
from perception.registration import register

K_D = Intrinsics(320, 240, 300.0, 300.0, 159.5, 119.5)
K_C = Intrinsics(480, 360, 600.0, 600.0, 239.5, 179.5)  # twice as fine, narrower view
T_RGB_DEPTH = np.eye(4)
T_RGB_DEPTH[:3, 3] = [0.015, 0.0, 0.0]
PLANE_Z = 0.9  # fronto-parallel plane, depth frame [m]
SPHERE_C = np.array([0.03, -0.02, 0.6])  # depth frame [m]
SPHERE_R = 0.05


def _scene_z(K: Intrinsics, T_cam_depth: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Analytic z (camera frame) of the nearest surface for each pixel of camera K, and a
    sphere-hit mask. The camera is at T_cam_depth relative to the depth frame (pure shift)."""
    o = -T_cam_depth[:3, 3]  # camera centre in the depth frame (rotation is identity)
    u, v = np.meshgrid(np.arange(K.width), np.arange(K.height))
    d = np.stack([(u - K.cx) / K.fx, (v - K.cy) / K.fy, np.ones(u.shape)], axis=-1)
    z_plane = (PLANE_Z - o[2]) / d[..., 2]
    oc = o - SPHERE_C
    a = (d * d).sum(-1)
    b = 2 * (d * oc).sum(-1)
    c = oc @ oc - SPHERE_R**2
    disc = b * b - 4 * a * c
    hit = disc >= 0
    t = np.where(hit, (-b - np.sqrt(np.maximum(disc, 0))) / (2 * a), np.inf)
    return np.minimum(t, z_plane), hit


def _frame(depth_mm: np.ndarray) -> RGBDFrame:
    rgb = np.zeros((K_C.height, K_C.width, 3), np.uint8)
    return RGBDFrame(rgb, depth_mm, K_C, K_D, T_RGB_DEPTH.copy(), np.eye(4), 0.0)


def _depth_mm() -> np.ndarray:
    z, _ = _scene_z(K_D, np.eye(4))
    return np.rint(z * 1000).astype(np.uint16)


def test_plane_and_sphere_land_on_the_right_rgb_pixels() -> None:
    reg = register(_frame(_depth_mm()))
    z_true, hit_rgb = _scene_z(K_C, T_RGB_DEPTH)
    got = reg.depth_rgb_m
    valid = got > 0
    assert valid.mean() > 0.97  # the splat covers the finer RGB grid
    # away from the sphere's silhouette (where one RGB pixel straddles two surfaces)
    from scipy.ndimage import binary_dilation, binary_erosion

    edge = binary_dilation(hit_rgb, iterations=3) & ~binary_erosion(hit_rgb, iterations=3)
    sel = valid & ~edge
    err = np.abs(got[sel] - z_true[sel])
    # 0.5 mm quantisation + the sphere's slope across one splat footprint
    assert np.percentile(err, 99) < 0.004
    assert np.median(err) < 0.0008
    # inside the sphere's RGB silhouette the z-buffer kept the sphere, never the plane
    inner = binary_erosion(hit_rgb, iterations=3) & valid
    assert np.all(got[inner] < PLANE_Z - 0.1)
    # the sphere's front point projects to the pixel of its centre, at z = c_z - r
    c_rgb = SPHERE_C + T_RGB_DEPTH[:3, 3]
    u = K_C.fx * c_rgb[0] / c_rgb[2] + K_C.cx
    v = K_C.fy * c_rgb[1] / c_rgb[2] + K_C.cy
    assert got[int(round(v)), int(round(u))] == pytest.approx(c_rgb[2] - SPHERE_R, abs=1.5e-3)


def test_native_samples_keep_their_exact_3d_points() -> None:
    reg = register(_frame(_depth_mm()))
    # every kept sample is a depth pixel moved by the extrinsic: it lies on the plane or sphere
    p = reg.points_rgb.astype(np.float64) - T_RGB_DEPTH[:3, 3]
    on_plane = np.abs(p[:, 2] - PLANE_Z) < 1e-3
    on_sphere = np.abs(np.linalg.norm(p - SPHERE_C, axis=1) - SPHERE_R) < 2e-3
    assert np.all(on_plane | on_sphere)
    # background the RGB sensor cannot see (hidden behind the sphere) was dropped
    hidden = on_plane & (np.linalg.norm(reg.uv_rgb - _project(SPHERE_C + T_RGB_DEPTH[:3, 3]),
                                        axis=1) < 0.8 * 600 * SPHERE_R / 0.615)
    assert hidden.sum() == 0


def _project(p: np.ndarray) -> np.ndarray:
    return np.array([K_C.fx * p[0] / p[2] + K_C.cx, K_C.fy * p[1] / p[2] + K_C.cy])


def test_roi_restricts_and_agrees_with_the_full_registration() -> None:
    frame = _frame(_depth_mm())
    full = register(frame)
    roi = np.zeros((K_C.height, K_C.width), bool)
    roi[150:210, 200:300] = True
    part = register(frame, roi=roi)
    assert np.all(part.depth_rgb_m[~roi] == 0)
    both = roi & (part.depth_rgb_m > 0) & (full.depth_rgb_m > 0)
    assert both.sum() > 0.9 * roi.sum()
    assert np.abs(part.depth_rgb_m[both] - full.depth_rgb_m[both]).max() < 0.005


def test_holes_stay_holes_and_bad_frames_raise_typed_errors() -> None:
    d = _depth_mm()
    d[100:140, 100:140] = 0  # a hole in the plane
    reg = register(_frame(d))
    # the hole's RGB footprint: u_rgb = 2 (u - 159.5) + 239.5 + 10 px of baseline parallax at
    # 0.9 m, v_rgb = 2 (v - 119.5) + 179.5, i.e. u 131..208, v 141..218; inside it no depth
    assert np.all(reg.depth_rgb_m[144:216, 134:206] == 0)
    assert np.all(reg.depth_rgb_m[144:216, 120:128] > 0)  # and just beside it, depth again
    with pytest.raises(NoValidDepthError, match="depth_mm"):
        register(_frame(np.zeros_like(d)))
    with pytest.raises(ImageSizeError, match="depth_mm.shape"):
        register(_frame(d[:-1]))
    bad = RGBDFrame(np.zeros((10, 10, 3), np.uint8), d, K_C, K_D, T_RGB_DEPTH, np.eye(4), 0.0)
    with pytest.raises(ImageSizeError, match="rgb.shape"):
        register(bad)
