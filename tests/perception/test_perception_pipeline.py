"""The whole estimate on synthetic RGB-D frames with exact ground truth (perception.synthetic:
a tube of known radius along a known curve in front of the panel, D435i-like depth noise with
background depth bleeding onto stretches of the wire, the failure of thesis 4.3.1)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from perception.errors import EmptyMaskError, ImageSizeError, NoValidDepthError
from perception.estimate import EstimateConfig, estimate_wire
from perception.metrics import wire_errors
from perception.robust import RobustConfig
from perception.synthetic import DepthNoise, panel_world_model, render_frame, wire_curve

INCH = 0.0254
CASES = [(0.5, "horizontal", 1), (0.375, "vertical", 2), (0.25, "horizontal", 3),
         (0.25, "vertical", 4)]


@pytest.fixture(scope="module")
def frames() -> dict[tuple[float, str, int], tuple[object, np.ndarray]]:
    out = {}
    for d_in, layout, seed in CASES:
        c = wire_curve(layout, seed=seed)
        out[(d_in, layout, seed)] = (render_frame(c, d_in * INCH / 2, seed=seed), c)
    return out


@pytest.mark.parametrize("case", CASES)
def test_robust_beats_the_targets_and_the_thesis(frames, case) -> None:  # type: ignore[no-untyped-def]
    frame, truth = frames[case]
    rob = estimate_wire(frame, "robust", panel=panel_world_model())
    the = estimate_wire(frame, "thesis")
    e_rob = wire_errors(rob.nodes, truth)
    e_the = wire_errors(the.nodes, truth)
    assert rob.nodes.shape == (20, 3) and the.nodes.shape == (20, 3)
    # exact truth and a simple noise model: well inside the 0.10 / 0.15 in
    assert e_rob.mean_3d_m < 0.05 * INCH
    assert e_rob.mean_2d_m < 0.05 * INCH
    assert e_the.mean_3d_m > 3 * e_rob.mean_3d_m
    # no prior thickness: the radius comes from the mask width and the depth
    assert rob.debug["radius_m"] == pytest.approx(case[0] * INCH / 2, rel=0.05)
    assert abs(e_rob.length_error_m) < 0.01
    assert rob.length_m == pytest.approx(float(np.linalg.norm(np.diff(rob.nodes, axis=0),
                                                              axis=1).sum()))
    assert set(rob.timings_ms) >= {"segment", "register", "robust", "curve", "total"}


def test_each_robust_step_matters(frames) -> None:  # type: ignore[no-untyped-def]
    frame, truth = frames[(0.5, "horizontal", 1)]
    wm = panel_world_model()
    full = wire_errors(estimate_wire(frame, "robust", panel=wm).nodes, truth).mean_3d_m
    for off, factor in (("panel_reject", 3.0), ("radius_compensation", 3.0)):
        cfg = EstimateConfig(robust=dataclasses.replace(RobustConfig(), **{off: False}))
        worse = wire_errors(estimate_wire(frame, "robust", cfg, panel=wm).nodes, truth)
        assert worse.mean_3d_m > factor * full, off
    # without the world model there is no panel plane to reject: the bled depth gets in
    assert wire_errors(estimate_wire(frame, "robust").nodes, truth).mean_3d_m > 3 * full


def test_confidence_reports_the_bled_stretch_as_a_gap() -> None:
    c = wire_curve("horizontal", seed=7)
    noise = dataclasses.replace(DepthNoise(), bleed_runs=1, bleed_run_fraction=0.15)
    est = estimate_wire(render_frame(c, 0.0047625, noise=noise, seed=7), "robust",
                        panel=panel_world_model())
    length = float(np.linalg.norm(np.diff(c, axis=0), axis=1).sum())
    # 15 % of the wire has only the panel's depth: recovered from RGB, not backed by depth
    assert est.confidence.largest_gap_m == pytest.approx(0.15 * length, rel=0.35)
    assert 0.7 < est.confidence.depth_fraction < 0.95
    assert wire_errors(est.nodes, c).mean_3d_m < 0.1 * INCH
    clean = estimate_wire(render_frame(c, 0.0047625, noise=DepthNoise.none(), seed=7),
                          "robust", panel=panel_world_model())
    assert clean.confidence.depth_fraction > 0.95
    assert clean.confidence.largest_gap_m < 0.02
    assert clean.confidence.residual_m < 0.003


def test_bad_frames_raise_typed_errors(frames) -> None:  # type: ignore[no-untyped-def]
    frame, _ = frames[(0.5, "horizontal", 1)]
    grey = dataclasses.replace(frame, rgb=np.full_like(frame.rgb, 128))
    for method in ("thesis", "robust"):
        with pytest.raises(EmptyMaskError, match="mask"):
            estimate_wire(grey, method)
        with pytest.raises(NoValidDepthError, match="depth"):
            estimate_wire(dataclasses.replace(frame, depth_mm=np.zeros_like(frame.depth_mm)),
                          method)
        with pytest.raises(ImageSizeError, match="depth_mm.shape"):
            estimate_wire(dataclasses.replace(frame, depth_mm=frame.depth_mm[:100]), method)
    # all depth 2 m away, behind the panel: the thesis takes it for the wire, the robust
    # method rejects every sample and says so
    wall = dataclasses.replace(frame, depth_mm=np.full_like(frame.depth_mm, 2000))
    assert estimate_wire(wall, "thesis").nodes[:, 0].min() > 1.0
    with pytest.raises(NoValidDepthError, match="rejected"):
        estimate_wire(wall, "robust", panel=panel_world_model())


def test_robust_follows_the_wire_behind_an_occluder() -> None:
    c = wire_curve("horizontal", seed=5)
    frame = render_frame(c, 0.0047625, seed=5)
    # a grey bar (an arm) 0.6 m from the camera hides the wire over RGB columns 900..980
    z_occ = 0.6
    rgb = frame.rgb.copy()
    rgb[:, 900:980] = (60, 60, 60)
    Kd, Kc = frame.K_depth, frame.K_rgb
    ud = np.arange(Kd.width)
    u_rgb = Kc.fx * ((ud - Kd.cx) / Kd.fx * z_occ + 0.015) / z_occ + Kc.cx
    depth = frame.depth_mm.copy()
    depth[:, (u_rgb >= 900) & (u_rgb < 980)] = int(z_occ * 1000)
    hidden = dataclasses.replace(frame, rgb=rgb, depth_mm=depth)
    length = float(np.linalg.norm(np.diff(c, axis=0), axis=1).sum())
    wm = panel_world_model()
    joined = estimate_wire(hidden, "robust", panel=wm)
    e = wire_errors(joined.nodes, c)
    assert e.mean_3d_m < 0.05 * INCH  # the hidden ~5 cm is bridged straight, nearly right
    assert joined.length_m == pytest.approx(length, rel=0.02)
    assert joined.confidence.largest_gap_m > 0.03  # and reported as not backed by depth
    largest_only = EstimateConfig(robust=dataclasses.replace(RobustConfig(), join_blobs=False))
    half = estimate_wire(hidden, "robust", largest_only, panel=wm)
    assert half.length_m < 0.75 * length
    assert wire_errors(half.nodes, c).mean_3d_m > 10 * e.mean_3d_m
