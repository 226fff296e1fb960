"""perception.robust split into stages, with no behaviour change.

Regression: `estimate_robust` (and the facade, both methods) on deterministic synthetic frames
(perception.synthetic: two layouts, three thicknesses, clean and noisy depth, many holes, edge
bleeding, an occluder that splits the mask, two resolutions) and a spread of RobustConfig
switches, compared with numbers captured from the code BEFORE the refactor (the monolithic
estimate_robust). Nothing is stored on disk: the captured values are the EXPECTED literal below.

Tolerances: 1e-12 m on every coordinate and on the radius (TOL_M); 1e-9 px on pixel values
(TOL_PX); counts, shapes and the backed flags exactly. Arrays too long to write out are compared
by checksums (the plain sum and an index-weighted sum per axis, which catch a change of order);
a checksum over n values gets n x the per-value tolerance (x the largest weight).

Re-capture (only for an intended behaviour change): `python tests/perception/test_robust_stages.py`
prints the EXPECTED literal.
"""

from __future__ import annotations

import dataclasses
import textwrap
from dataclasses import dataclass, field
from functools import cache
from types import MappingProxyType
from typing import Any

import cv2
import numpy as np
import numpy.typing as npt
import pytest

from models.errors import InputError
from perception.curve import polyline_nodes
from perception.errors import NoValidDepthError, TooFewPointsError
from perception.estimate import estimate_wire
from perception.frame import Intrinsics, RGBDFrame
from perception.ordering import SkeletonPath, skeleton_path_blobs
from perception.registration import Registered, register
from perception.robust import (
    Centreline,
    DepthSamples,
    RobustConfig,
    RobustResult,
    WireRadius,
    WorldCentreline,
    anchor_ends,
    estimate_radius,
    estimate_robust,
    fit_centreline_depth,
    reject_mask_border,
    reject_off_median,
    reject_panel_depth,
    trim_end_caps,
)
from perception.segmentation import HSVSegmenter
from perception.synthetic import (
    DepthNoise,
    d435_rig,
    panel_world_model,
    render_frame,
    wire_curve,
)
from perception.world import PanelPlane, panel_from_world_model

F64 = npt.NDArray[np.float64]
INCH_M = 0.0254
TOL_M = 1e-12  # per coordinate [m]
TOL_PX = 1e-9  # per pixel coordinate [px]
MAX_WEIGHT = 2.0  # of the index-weighted checksum


@dataclass(frozen=True)
class FrameSpec:
    layout: str
    diameter_in: float
    seed: int
    scale: int  # resolution divisor of the D435i-like rig
    noise: DepthNoise = DepthNoise()
    occluder: bool = False  # a grey bar (an arm) 0.6 m away across RGB columns 0.47..0.51 W


FRAMES: dict[str, FrameSpec] = {
    "h050_noisy": FrameSpec("horizontal", 0.5, 1, 1),
    "v0375_clean": FrameSpec("vertical", 0.375, 2, 2, DepthNoise.none()),
    "h025_holes": FrameSpec("horizontal", 0.25, 3, 1, dataclasses.replace(
        DepthNoise(), hole_prob=0.25, bleed_runs=3, edge_bleed_px=1.0)),
    "v025_noisy": FrameSpec("vertical", 0.25, 4, 2),
    "h0375_occluded": FrameSpec("horizontal", 0.375, 5, 1, occluder=True),
}


@dataclass(frozen=True)
class Case:
    frame: str
    overrides: dict[str, object] = field(default_factory=dict)
    panel: bool = True  # the panel plane from the synthetic world model
    anchors: bool = False  # hand-made fixture boxes just beyond both true wire ends
    own_path: bool = False  # let estimate_robust find the skeleton itself (path=None)


CASES: dict[str, Case] = {
    "h050_default": Case("h050_noisy"),
    "h050_anchors": Case("h050_noisy", anchors=True),
    "h050_linear_ends": Case("h050_noisy", {"end_gaps": "linear"}),
    "h050_hold_ends": Case("h050_noisy", {"end_gaps": "hold"}),
    "h050_no_recovery": Case("h050_noisy", {"recover_gaps": False}),
    "h050_no_radius": Case("h050_noisy", {"radius_compensation": False}),
    "h050_no_oblique": Case("h050_noisy", {"oblique_compensation": False}),
    "h050_no_panel_no_median": Case("h050_noisy", {"median_reject": False}, panel=False),
    "h050_raw_ends_unsmoothed": Case("h050_noisy", {"trim_end_caps": False, "smooth_bins": 0}),
    "h050_own_path": Case("h050_noisy", own_path=True),
    "v0375_default": Case("v0375_clean"),
    "v0375_anchors_linear": Case("v0375_clean", {"end_gaps": "linear"}, anchors=True),
    "h025_default": Case("h025_holes"),
    "h025_linear_no_panel": Case("h025_holes", {"end_gaps": "linear"}, panel=False),
    "v025_default": Case("v025_noisy"),
    "v025_linear_ends": Case("v025_noisy", {"end_gaps": "linear", "end_fit_bins": 5,
                                            "end_extrapolate_bins": 4}),
    "v025_hold_ends": Case("v025_noisy", {"end_gaps": "hold"}),
    "h025_tight": Case("h025_holes", {"median_k_sigma": 1.5, "median_floor_m": 0.002,
                                      "median_window_bins": 6, "min_samples": 5,
                                      "step_px": 4.0, "core_fraction": 0.6, "smooth_bins": 3,
                                      "panel_margin_m": 0.008}),
    "h0375_occluded": Case("h0375_occluded", anchors=True),
}
THESIS_FRAMES = ("h050_noisy", "v025_noisy")
FACADE_FRAMES = ("h050_noisy", "h0375_occluded")


@cache
def _truth(name: str) -> F64:
    spec = FRAMES[name]
    return wire_curve(spec.layout, seed=spec.seed)


@cache
def _frame(name: str) -> RGBDFrame:
    spec = FRAMES[name]
    rig = d435_rig(spec.scale)
    frame = render_frame(_truth(name), spec.diameter_in * INCH_M / 2, rig=rig,
                         noise=spec.noise, seed=spec.seed)
    if not spec.occluder:
        return frame
    z_occ = 0.6
    Kd, Kc = frame.K_depth, frame.K_rgb
    u0, u1 = int(0.47 * Kc.width), int(0.51 * Kc.width)
    rgb = frame.rgb.copy()
    rgb[:, u0:u1] = (60, 60, 60)
    ud = np.arange(Kd.width)
    u_rgb = Kc.fx * ((ud - Kd.cx) / Kd.fx * z_occ + 0.015) / z_occ + Kc.cx
    depth = frame.depth_mm.copy()
    depth[:, (u_rgb >= u0) & (u_rgb < u1)] = int(z_occ * 1000)
    return dataclasses.replace(frame, rgb=rgb, depth_mm=depth)


@cache
def _inputs(name: str) -> tuple[npt.NDArray[np.uint8], Registered, SkeletonPath]:
    """What estimate_wire hands estimate_robust: every blob of wire colour, the depth
    registered under the dilated mask, the skeleton through the blobs."""
    frame = _frame(name)
    mask = HSVSegmenter(keep_largest=False).mask(frame.rgb)
    reg = register(frame, roi=cv2.dilate(mask, np.ones((3, 3), np.uint8)) > 0)
    return mask, reg, skeleton_path_blobs(mask)


def _anchor_boxes(truth: F64) -> F64:
    """2 cm fixture boxes centred 2 cm beyond each true end, along the end tangent."""
    boxes = []
    for end, inner in ((truth[0], truth[5]), (truth[-1], truth[-6])):
        out = (end - inner) / np.linalg.norm(end - inner)
        c = end + 0.02 * out
        boxes.append(np.stack([c - 0.01, c + 0.01]))
    return np.asarray(boxes)


def _run_case(name: str) -> RobustResult:
    case = CASES[name]
    frame = _frame(case.frame)
    mask, reg, path = _inputs(case.frame)
    plane: PanelPlane | None = (panel_from_world_model(panel_world_model(),
                                                       frame.T_world_rgb[:3, 3])
                                if case.panel else None)
    cfg = dataclasses.replace(RobustConfig(), **case.overrides)  # type: ignore[arg-type]
    anchors = _anchor_boxes(_truth(case.frame)) if case.anchors else None
    return estimate_robust(mask, reg, frame.K_rgb, frame.K_depth, frame.T_world_rgb, plane,
                           cfg, path=None if case.own_path else path, anchors=anchors)


def _checksum(a: npt.ArrayLike) -> list[list[float]]:
    """Per column: the plain sum and the sum weighted by 1 + (index mod 7) / 6 (order)."""
    x = np.asarray(a, dtype=np.float64).reshape(len(np.asarray(a)), -1)
    w = 1.0 + (np.arange(x.shape[0]) % 7) / 6.0
    return [x.sum(axis=0).tolist(), (w[:, None] * x).sum(axis=0).tolist()]


def _runs(flags: npt.ArrayLike) -> list[int]:
    """Run lengths of a bool sequence, the first run being False (possibly 0 long)."""
    b = np.asarray(flags, dtype=bool)
    out, cur, n = [], False, 0
    for v in b.tolist():
        if v == cur:
            n += 1
        else:
            out.append(n)
            cur, n = v, 1
    out.append(n)
    return out


def summarise(r: RobustResult) -> dict[str, Any]:
    nodes = polyline_nodes(r.centreline_world, 20).nodes
    return {
        "nodes_world_m": nodes.tolist(),
        "centreline_shape": list(r.centreline_world.shape),
        "centreline_ends_world_m": [r.centreline_world[0].tolist(),
                                    r.centreline_world[-1].tolist()],
        "centreline_checksum_m": _checksum(r.centreline_world),
        "backed_runs": _runs(r.backed),
        "radius_m": r.radius_m,
        "points_shape": list(r.points_world.shape),
        "points_checksum_m": _checksum(r.points_world),
        "path_uv_shape": list(r.path_uv.shape),
        "path_uv_checksum_px": _checksum(r.path_uv),
        "rejected": [r.rejected_panel, r.rejected_median, r.rejected_border],
        "anchors_added": r.anchors_added,
    }


def _close(got: object, want: object, tol: float) -> None:
    np.testing.assert_allclose(np.asarray(got, dtype=np.float64),
                               np.asarray(want, dtype=np.float64), rtol=0.0, atol=tol)


def _assert_summary(got: dict[str, Any], want: dict[str, Any]) -> None:
    assert set(got) == set(want)
    for key in ("centreline_shape", "points_shape", "path_uv_shape", "backed_runs",
                "rejected", "anchors_added"):
        assert got[key] == want[key], key
    _close(got["nodes_world_m"], want["nodes_world_m"], TOL_M)
    _close(got["centreline_ends_world_m"], want["centreline_ends_world_m"], TOL_M)
    _close(got["radius_m"], want["radius_m"], TOL_M)
    for key, tol, shape in (("centreline_checksum_m", TOL_M, "centreline_shape"),
                            ("points_checksum_m", TOL_M, "points_shape"),
                            ("path_uv_checksum_px", TOL_PX, "path_uv_shape")):
        n = got[shape][0]
        _close(got[key], want[key], n * MAX_WEIGHT * tol)


def _thesis_nodes(name: str) -> list[list[float]]:
    nodes: list[list[float]] = estimate_wire(_frame(name), "thesis").nodes.tolist()
    return nodes


def _facade(name: str) -> dict[str, Any]:
    est = estimate_wire(_frame(name), "robust", panel=panel_world_model())
    c = est.confidence
    return {"nodes_world_m": est.nodes.tolist(), "length_m": est.length_m,
            "radius_m": est.radius_m, "confidence": [c.depth_fraction, c.largest_gap_m,
                                                     c.residual_m, c.n_points]}


def capture() -> dict[str, Any]:
    return {"robust": {name: summarise(_run_case(name)) for name in CASES},
            "thesis": {name: _thesis_nodes(name) for name in THESIS_FRAMES},
            "facade": {name: _facade(name) for name in FACADE_FRAMES}}


@pytest.mark.parametrize("name", list(CASES))
def test_estimate_robust_matches_the_pre_refactor_capture(name: str) -> None:
    _assert_summary(summarise(_run_case(name)), EXPECTED["robust"][name])


@pytest.mark.parametrize("name", THESIS_FRAMES)
def test_thesis_method_matches_the_pre_refactor_capture(name: str) -> None:
    _close(_thesis_nodes(name), EXPECTED["thesis"][name], TOL_M)


@pytest.mark.parametrize("name", FACADE_FRAMES)
def test_robust_facade_matches_the_pre_refactor_capture(name: str) -> None:
    got, want = _facade(name), EXPECTED["facade"][name]
    _close(got["nodes_world_m"], want["nodes_world_m"], TOL_M)
    _close(got["length_m"], want["length_m"], 20 * TOL_M)
    _close(got["radius_m"], want["radius_m"], TOL_M)
    conf_got, conf_want = got["confidence"], want["confidence"]
    assert conf_got[3] == conf_want[3]  # n_points
    _close(conf_got[:3], conf_want[:3], TOL_M)  # fraction, largest gap [m], residual [m]


def test_the_world_model_may_be_any_mapping() -> None:
    """estimate_wire's `panel` is a Mapping[str, object]: a read-only view of the world model
    gives the same estimate as the dict."""
    frame = _frame("h050_noisy")  # where the panel plane rejects hundreds of samples
    view = MappingProxyType(panel_world_model())
    a = estimate_wire(frame, "robust", panel=view)
    b = estimate_wire(frame, "robust", panel=panel_world_model())
    np.testing.assert_array_equal(a.nodes, b.nodes)
    assert a.debug["rejected"] == b.debug["rejected"]


def test_the_typed_errors_are_unchanged() -> None:
    frame = _frame("v025_noisy")
    mask, reg, path = _inputs("v025_noisy")
    args = (mask, reg, frame.K_rgb, frame.K_depth, frame.T_world_rgb)
    with pytest.raises(InputError, match="robust.end_gaps"):
        estimate_robust(*args, None, RobustConfig(end_gaps="extend"), path=path)
    # 6 samples per 4 px bin are more than this low-resolution frame has anywhere
    with pytest.raises(TooFewPointsError, match="robust bins with depth: 0 valid points"):
        estimate_robust(*args, None, RobustConfig(min_samples=6, step_px=4.0), path=path)
    # a "panel" in front of the wire: every sample is behind it
    front = PanelPlane(np.zeros(3), np.array([-1.0, 0.0, 0.0]))
    with pytest.raises(NoValidDepthError, match="every sample under the mask was rejected"):
        estimate_robust(*args, front, path=path)
    empty = dataclasses.replace(reg, points_rgb=reg.points_rgb[:0], uv_rgb=reg.uv_rgb[:0])
    with pytest.raises(NoValidDepthError, match="no registered depth under the mask"):
        estimate_robust(mask, empty, *args[2:], None, path=path)


# --- the stages on their own, on inputs built by hand ---------------------------------------

K_DEPTH = Intrinsics(1280, 720, 645.0, 645.0, 639.5, 359.5)
K_RGB = Intrinsics(1920, 1080, 1000.0, 1000.0, 959.5, 539.5)


def _samples(z_m: list[float], bins: list[int], lateral_px: list[float] | None = None,
             ) -> DepthSamples:
    """Samples on the optical axis (so range = z) at the given depths and bins."""
    z = np.asarray(z_m, dtype=np.float64)
    lat = np.zeros(z.size) if lateral_px is None else np.asarray(lateral_px, dtype=np.float64)
    return DepthSamples(np.stack([0 * z, 0 * z, z], axis=1), lat,
                        np.asarray(bins, dtype=np.int64))


def test_trim_end_caps_cuts_one_half_width_off_each_end() -> None:
    u = np.arange(0.0, 101.0, 10.0)  # a straight 100 px centreline, 10 px bins
    line = Centreline(np.stack([u, 0 * u + 50.0], axis=1), np.full(u.size, 5.0))
    got = trim_end_caps(line, step_px=10.0)
    np.testing.assert_allclose(got.uv_px[:, 0], [5.0, *np.arange(10.0, 91.0, 10.0), 95.0])
    np.testing.assert_allclose(got.uv_px[:, 1], 50.0)
    np.testing.assert_allclose(got.half_width_px, 5.0)
    assert got.n_bins == 11
    # 100 - 2 x 5 = 90 px is not more than 2 steps of 45 px: nothing is cut
    assert trim_end_caps(line, step_px=45.0) is line


def test_border_and_panel_rejection_count_only_what_they_remove() -> None:
    line = Centreline(np.array([[0.0, 0.0], [6.0, 0.0], [12.0, 0.0]]), np.array([4.0, 4.0, 4.0]))
    samples = _samples([0.4] * 5, [0, 0, 1, 1, 2], lateral_px=[0.0, 2.0, 3.0, 3.1, 10.0])
    border = reject_mask_border(samples, line, core_fraction=0.75)  # within 3 px
    assert border.keep.tolist() == [True, True, True, False, False] and border.rejected == 2
    # panel face at world x = 0.5 facing -x; camera = world here
    panel = PanelPlane(np.array([0.5, 0.0, 0.0]), np.array([-1.0, 0.0, 0.0]))
    pts = DepthSamples(np.array([[0.49, 0.0, 0.4], [0.497, 0.0, 0.4], [0.51, 0.0, 0.4],
                                 [0.3, 0.0, 0.4]]), np.zeros(4), np.zeros(4, dtype=np.int64))
    keep = np.array([True, True, True, False])
    on_panel = reject_panel_depth(pts, keep, np.eye(4), panel, margin_m=0.004)
    # 1 cm in front is kept, 3 mm in front and 1 cm behind are the panel
    assert on_panel.keep.tolist() == [True, False, False, False] and on_panel.rejected == 2
    none = reject_panel_depth(pts, keep, np.eye(4), None, margin_m=0.004)
    assert none.keep is keep and none.rejected == 0


def test_running_median_follows_a_wire_that_runs_steeply_in_depth() -> None:
    """1 cm of depth per bin (far more than the 6 mm floor): the reference carries each bin's
    value along the median slope, so nothing of the wire goes, even in the end windows that
    are shifted inward; a 3 cm outlier in bin 0 does, and a sample rejected before is not
    counted again."""
    k = np.repeat(np.arange(10), 3)
    z = (0.5 + 0.01 * k).tolist() + [0.53, 0.9]
    samples = _samples(z, k.tolist() + [0, 3])
    keep = np.ones(len(z), dtype=bool)
    keep[-1] = False
    got = reject_off_median(samples, keep, 10, K_DEPTH, RobustConfig())
    assert got.rejected == 1
    assert got.keep.tolist() == [True] * 30 + [False, False]
    empty = reject_off_median(samples, np.zeros(len(z), dtype=bool), 10, K_DEPTH,
                              RobustConfig())
    assert empty.rejected == 0 and not empty.keep.any()


def test_radius_from_width_and_depth_and_the_axis_offset() -> None:
    """Half-width 10 px at 0.5 m with f = 1000 px: r = 5 mm. A sample on the centreline sees
    the axis r behind it; one 6 px (3 mm) off it sqrt(5^2 - 3^2) = 4 mm behind."""
    line = Centreline(np.zeros((4, 2)), np.full(4, 10.0))
    bins = [0, 0, 0, 1, 1, 1, 2, 2, 2, 3]
    samples = _samples([0.5] * 10, bins, lateral_px=[0.0] * 9 + [6.0])
    radius = estimate_radius(samples, np.ones(10, dtype=bool), line, K_RGB, min_samples=3)
    assert radius.radius_m == pytest.approx(0.005, abs=TOL_M)
    np.testing.assert_allclose(radius.axis_offset_z_m, [0.005] * 9 + [0.004], atol=TOL_M)
    only_bin_0 = np.arange(10) < 3
    with pytest.raises(TooFewPointsError, match="robust bins with depth: 1 valid points"):
        estimate_radius(samples, only_bin_0, line, K_RGB, min_samples=3)


@pytest.mark.parametrize(("overrides", "use_bins"), [
    ({}, range(2, 8)),  # "trim": from the first to the last backed bin, bin 5 interpolated
    ({"end_gaps": "linear"}, range(10)),  # the end bins continue the straight line
    ({"recover_gaps": False}, [2, 3, 4, 6, 7]),  # only the backed bins
])
def test_centreline_depth_recovers_gaps_and_ends(overrides: dict[str, object],
                                                 use_bins: range | list[int]) -> None:
    """A wire rising 1 cm per bin, depth in bins 2-4 and 6-7 only, each sample 2 mm in front
    of the axis (4 mm where inv_sin = 2): the axis depth of every used bin is on the line."""
    k = np.repeat([2, 3, 4, 6, 7], 3)
    samples = _samples((0.5 + 0.01 * k).tolist(), k.tolist())
    radius = WireRadius(0.002, np.full(k.size, 0.002))
    cfg = dataclasses.replace(RobustConfig(smooth_bins=0), **overrides)  # type: ignore[arg-type]
    keep = np.ones(k.size, dtype=bool)
    for inv_sin, offset_m in ((1.0, 0.002), (2.0, 0.004)):
        got = fit_centreline_depth(samples, keep, radius, np.full(10, inv_sin), cfg)
        assert np.flatnonzero(got.use).tolist() == list(use_bins)
        assert np.flatnonzero(got.backed).tolist() == [2, 3, 4, 6, 7]
        np.testing.assert_allclose(got.z_samples_rgb_m, 0.5 + 0.01 * k + offset_m, atol=TOL_M)
        want = 0.5 + 0.01 * np.arange(10) + offset_m
        np.testing.assert_allclose(got.z_bins_rgb_m[got.use], want[got.use], atol=TOL_M)
    flat = fit_centreline_depth(samples, keep, radius, np.ones(10),
                                dataclasses.replace(cfg, radius_compensation=False))
    np.testing.assert_array_equal(flat.z_samples_rgb_m, samples.z_rgb_m)


def test_anchor_ends_without_fixtures_changes_nothing() -> None:
    world = WorldCentreline(np.array([[0.5, 0.1, 0.4], [0.5, 0.0, 0.4], [0.5, -0.1, 0.4]]),
                            np.array([True, False, True]), np.zeros((0, 3)), np.zeros((3, 2)))
    for anchors in (None, np.zeros((0, 2, 3))):
        got = anchor_ends(world, anchors, radius_m=0.1)
        np.testing.assert_array_equal(got.centreline_world_m, world.centreline_world_m)
        assert got.backed.tolist() == [True, False, True] and got.anchors_added == 0
    # a 2 cm box 5 cm beyond the first end: the end is bridged into it, unbacked
    box = np.array([[[0.49, 0.14, 0.39], [0.51, 0.16, 0.41]]])
    got = anchor_ends(world, box, radius_m=0.1)
    assert got.anchors_added == 1
    np.testing.assert_allclose(got.centreline_world_m[0], [0.5, 0.14, 0.4], atol=TOL_M)
    n_added = got.centreline_world_m.shape[0] - 3
    assert got.backed.tolist() == [False] * n_added + [True, False, True]


# Captured from the monolithic estimate_robust at e3b56e0 (perception/ unmodified), before the
# refactor, by running this file as a script.
EXPECTED: dict[str, Any] = {
    "robust": {
        "h050_default": {
            "nodes_world_m": [
                [0.5130786230951975, 0.25739985747876, 0.45817425434970027],
                [0.5027969208451539, 0.23235705890517278, 0.44063031172322203],
                [0.4924103018241871, 0.20742295590752172, 0.4229935961147877],
                [0.4822427601575672, 0.18219748212255157, 0.40564592614967987],
                [0.4717288210924757, 0.15669816151812763, 0.3889161079054395],
                [0.4619107571119042, 0.13041341054060654, 0.3729987409699165],
                [0.4530754093552451, 0.10337924100639695, 0.35777588341781785],
                [0.44459211338264026, 0.07505211235566768, 0.3448819873315609],
                [0.4383209471897565, 0.045079500634647704, 0.3347350614109098],
                [0.4360303866780808, 0.013303555931807038, 0.32966675249951366],
                [0.4351947873016949, -0.018889910313816947, 0.3315449402459932],
                [0.4387340989345969, -0.050074090803561344, 0.33900585471978406],
                [0.44561096176508386, -0.07919113166275464, 0.3510703386976303],
                [0.4539516342209325, -0.10664217971029466, 0.3658188378929],
                [0.46271746065410024, -0.13327304658645545, 0.3817751000117282],
                [0.4724946829751598, -0.1588124106878562, 0.39888626272551336],
                [0.4826007617301662, -0.18378042432590197, 0.4166376162402441],
                [0.49267112483715403, -0.20844275266454335, 0.4348310884829865],
                [0.5037425547762451, -0.23285685954659505, 0.4527760016533679],
                [0.5136287315640512, -0.25733514195520274, 0.47131575043071156],
            ],
            "centreline_shape": [162, 3],
            "centreline_ends_world_m": [
                [0.5130786230951975, 0.25739985747876, 0.45817425434970027],
                [0.5136287315640512, -0.25733514195520274, 0.47131575043071156],
            ],
            "centreline_checksum_m": [
                [75.51727544338715, -0.20916784234292796, 62.159012400165125],
                [113.02002941830571, -0.5297897008411179, 93.01007038249217],
            ],
            "backed_runs": [0, 72, 10, 19, 10, 51],
            "radius_m": 0.0063269787126307864,
            "points_shape": [2728, 3],
            "points_checksum_m": [
                [1280.4325235090962, 5.503082853154285, 1061.2276813244318],
                [1920.3047100539877, 7.040407800566462, 1591.4744060436474],
            ],
            "path_uv_shape": [162, 2],
            "path_uv_checksum_px": [
                [155789.23258145468, 93972.55274185463],
                [233549.48181871665, 140729.57231975952],
            ],
            "rejected": [390, 3, 1507],
            "anchors_added": 0,
        },
        "h050_anchors": {
            "nodes_world_m": [
                [0.5168729859616238, 0.2653881517994602, 0.4638363681986082],
                [0.5062194091128457, 0.23946469452315725, 0.4457497745964339],
                [0.4954182926235372, 0.21395720013058808, 0.42716610387838744],
                [0.4843715135234396, 0.18778460062951843, 0.40968431587402154],
                [0.4735108652226698, 0.1615697670652681, 0.39214926455830035],
                [0.4632470937726682, 0.1347586398953229, 0.3751649288203771],
                [0.4540820750627876, 0.10682232722599751, 0.3594101177631615],
                [0.4451044907647228, 0.0776660848516719, 0.345920650918988],
                [0.4385427652416664, 0.046758178486184174, 0.3352298002876467],
                [0.4360417459630695, 0.013943150380352324, 0.32979215024917524],
                [0.4352294231280135, -0.0193536017976557, 0.3316130376612083],
                [0.4389462685499962, -0.051538832722861666, 0.3395468372149901],
                [0.4462722464795648, -0.08155466897201136, 0.3521177889132125],
                [0.4547912263557057, -0.10987821492314756, 0.36754027028240593],
                [0.4641180116952434, -0.13718891727352425, 0.38426706965702173],
                [0.47438710262738487, -0.16321853358012825, 0.4024234473606751],
                [0.48465859515083987, -0.18935341943623768, 0.4204265967403829],
                [0.49527645017979904, -0.21470444228213628, 0.43932728456411224],
                [0.5063657587665323, -0.23984001589592188, 0.4582449847185577],
                [0.5170646478502008, -0.2650907412142036, 0.47723403018964555],
            ],
            "centreline_shape": [168, 3],
            "centreline_ends_world_m": [
                [0.5168729859616238, 0.2653881517994602, 0.4638363681986082],
                [0.5170646478502008, -0.2650907412142036, 0.47723403018964555],
            ],
            "centreline_checksum_m": [
                [78.61168178031208, -0.20846288191895168, 64.97062789900512],
                [117.91705473907895, -0.6667955278241009, 97.4653618716516],
            ],
            "backed_runs": [3, 72, 10, 19, 10, 51, 3],
            "radius_m": 0.0063269787126307864,
            "points_shape": [2728, 3],
            "points_checksum_m": [
                [1280.4325235090962, 5.503082853154285, 1061.2276813244318],
                [1920.3047100539877, 7.040407800566462, 1591.4744060436474],
            ],
            "path_uv_shape": [162, 2],
            "path_uv_checksum_px": [
                [155789.23258145468, 93972.55274185463],
                [233549.48181871665, 140729.57231975952],
            ],
            "rejected": [390, 3, 1507],
            "anchors_added": 2,
        },
        "h050_linear_ends": {
            "nodes_world_m": [
                [0.5130786230951975, 0.25739985747876, 0.45817425434970027],
                [0.5027969208451539, 0.23235705890517278, 0.44063031172322203],
                [0.4924103018241871, 0.20742295590752172, 0.4229935961147877],
                [0.4822427601575672, 0.18219748212255157, 0.40564592614967987],
                [0.4717288210924757, 0.15669816151812763, 0.3889161079054395],
                [0.4619107571119042, 0.13041341054060654, 0.3729987409699165],
                [0.4530754093552451, 0.10337924100639695, 0.35777588341781785],
                [0.44459211338264026, 0.07505211235566768, 0.3448819873315609],
                [0.4383209471897565, 0.045079500634647704, 0.3347350614109098],
                [0.4360303866780808, 0.013303555931807038, 0.32966675249951366],
                [0.4351947873016949, -0.018889910313816947, 0.3315449402459932],
                [0.4387340989345969, -0.050074090803561344, 0.33900585471978406],
                [0.44561096176508386, -0.07919113166275464, 0.3510703386976303],
                [0.4539516342209325, -0.10664217971029466, 0.3658188378929],
                [0.46271746065410024, -0.13327304658645545, 0.3817751000117282],
                [0.4724946829751598, -0.1588124106878562, 0.39888626272551336],
                [0.4826007617301662, -0.18378042432590197, 0.4166376162402441],
                [0.49267112483715403, -0.20844275266454335, 0.4348310884829865],
                [0.5037425547762451, -0.23285685954659505, 0.4527760016533679],
                [0.5136287315640512, -0.25733514195520274, 0.47131575043071156],
            ],
            "centreline_shape": [162, 3],
            "centreline_ends_world_m": [
                [0.5130786230951975, 0.25739985747876, 0.45817425434970027],
                [0.5136287315640512, -0.25733514195520274, 0.47131575043071156],
            ],
            "centreline_checksum_m": [
                [75.51727544338715, -0.20916784234292796, 62.159012400165125],
                [113.02002941830571, -0.5297897008411179, 93.01007038249217],
            ],
            "backed_runs": [0, 72, 10, 19, 10, 51],
            "radius_m": 0.0063269787126307864,
            "points_shape": [2728, 3],
            "points_checksum_m": [
                [1280.4325235090962, 5.503082853154285, 1061.2276813244318],
                [1920.3047100539877, 7.040407800566462, 1591.4744060436474],
            ],
            "path_uv_shape": [162, 2],
            "path_uv_checksum_px": [
                [155789.23258145468, 93972.55274185463],
                [233549.48181871665, 140729.57231975952],
            ],
            "rejected": [390, 3, 1507],
            "anchors_added": 0,
        },
        "h050_hold_ends": {
            "nodes_world_m": [
                [0.5130786230951975, 0.25739985747876, 0.45817425434970027],
                [0.5027969208451539, 0.23235705890517278, 0.44063031172322203],
                [0.4924103018241871, 0.20742295590752172, 0.4229935961147877],
                [0.4822427601575672, 0.18219748212255157, 0.40564592614967987],
                [0.4717288210924757, 0.15669816151812763, 0.3889161079054395],
                [0.4619107571119042, 0.13041341054060654, 0.3729987409699165],
                [0.4530754093552451, 0.10337924100639695, 0.35777588341781785],
                [0.44459211338264026, 0.07505211235566768, 0.3448819873315609],
                [0.4383209471897565, 0.045079500634647704, 0.3347350614109098],
                [0.4360303866780808, 0.013303555931807038, 0.32966675249951366],
                [0.4351947873016949, -0.018889910313816947, 0.3315449402459932],
                [0.4387340989345969, -0.050074090803561344, 0.33900585471978406],
                [0.44561096176508386, -0.07919113166275464, 0.3510703386976303],
                [0.4539516342209325, -0.10664217971029466, 0.3658188378929],
                [0.46271746065410024, -0.13327304658645545, 0.3817751000117282],
                [0.4724946829751598, -0.1588124106878562, 0.39888626272551336],
                [0.4826007617301662, -0.18378042432590197, 0.4166376162402441],
                [0.49267112483715403, -0.20844275266454335, 0.4348310884829865],
                [0.5037425547762451, -0.23285685954659505, 0.4527760016533679],
                [0.5136287315640512, -0.25733514195520274, 0.47131575043071156],
            ],
            "centreline_shape": [162, 3],
            "centreline_ends_world_m": [
                [0.5130786230951975, 0.25739985747876, 0.45817425434970027],
                [0.5136287315640512, -0.25733514195520274, 0.47131575043071156],
            ],
            "centreline_checksum_m": [
                [75.51727544338715, -0.20916784234292796, 62.159012400165125],
                [113.02002941830571, -0.5297897008411179, 93.01007038249217],
            ],
            "backed_runs": [0, 72, 10, 19, 10, 51],
            "radius_m": 0.0063269787126307864,
            "points_shape": [2728, 3],
            "points_checksum_m": [
                [1280.4325235090962, 5.503082853154285, 1061.2276813244318],
                [1920.3047100539877, 7.040407800566462, 1591.4744060436474],
            ],
            "path_uv_shape": [162, 2],
            "path_uv_checksum_px": [
                [155789.23258145468, 93972.55274185463],
                [233549.48181871665, 140729.57231975952],
            ],
            "rejected": [390, 3, 1507],
            "anchors_added": 0,
        },
        "h050_no_recovery": {
            "nodes_world_m": [
                [0.5130786230951975, 0.25739985747876, 0.45817425434970027],
                [0.502801334654073, 0.23236899453658333, 0.4406388415929456],
                [0.49242051356646716, 0.20744704214188056, 0.4230095392736492],
                [0.4822568636946472, 0.18223607235905068, 0.40566697078526914],
                [0.4717451508247939, 0.15674984652251112, 0.3889453188623124],
                [0.4619297387033907, 0.1304829637353017, 0.37302784382976173],
                [0.4531021022400744, 0.10346170947672849, 0.35781002169100196],
                [0.4446174214507389, 0.07514781657638653, 0.34492626763355017],
                [0.4383386763126566, 0.045199956744566124, 0.3347596305855138],
                [0.43591225485802343, 0.013260168033482858, 0.3310691246719954],
                [0.435201197748838, -0.01897201869470555, 0.3315569713574737],
                [0.4387404482497209, -0.050138111482813115, 0.33902730094169753],
                [0.44589131311364155, -0.0789649913237911, 0.3515785394548333],
                [0.4540348021744768, -0.10671027198511966, 0.36584529959237067],
                [0.46274305699640733, -0.13333480119608954, 0.38181271015677953],
                [0.4725118819486769, -0.15885910706336923, 0.3989222784426051],
                [0.4826136552480277, -0.18381932308848048, 0.41665922434854286],
                [0.49268113130885133, -0.208465426402804, 0.4348491384513168],
                [0.5037478810304952, -0.23286827355433315, 0.4527847332108853],
                [0.5136287315640512, -0.25733514195520274, 0.47131575043071156],
            ],
            "centreline_shape": [142, 3],
            "centreline_ends_world_m": [
                [0.5130786230951975, 0.25739985747876, 0.45817425434970027],
                [0.5136287315640512, -0.25733514195520274, 0.47131575043071156],
            ],
            "centreline_checksum_m": [
                [66.68714633130182, 0.5263554903196028, 55.32116128345864],
                [99.59528520348807, 0.6762605933163577, 82.58491551960253],
            ],
            "backed_runs": [0, 142],
            "radius_m": 0.0063269787126307864,
            "points_shape": [2728, 3],
            "points_checksum_m": [
                [1280.4423564609951, 5.501972672159561, 1061.2270827172258],
                [1920.3193290835673, 7.038752669087389, 1591.473520253988],
            ],
            "path_uv_shape": [142, 2],
            "path_uv_checksum_px": [
                [135328.7858476586, 80929.40356913026],
                [202374.53801134194, 121039.73880464115],
            ],
            "rejected": [390, 3, 1507],
            "anchors_added": 0,
        },
        "h050_no_radius": {
            "nodes_world_m": [
                [0.5064485912248926, 0.2554352998010133, 0.45777909675369927],
                [0.4963313926729373, 0.23057107004474475, 0.44034460044421253],
                [0.4860712156842039, 0.20582069407303125, 0.4228318351886512],
                [0.47590603648618773, 0.180805303163109, 0.4056432157276909],
                [0.4655822668360695, 0.15547944308579736, 0.3890128254426304],
                [0.455894331667226, 0.12938256352627125, 0.37321263307362496],
                [0.44715150892323374, 0.10255415044041531, 0.35810142560236347],
                [0.43882373097707716, 0.07443034233139334, 0.34528546596587417],
                [0.432805690285718, 0.04465161526234269, 0.3352077732804506],
                [0.43026761469154173, 0.013137396251375985, 0.33021162857830516],
                [0.4296178452038528, -0.018809940712967675, 0.33208105361752294],
                [0.43311192100765256, -0.04975166354458019, 0.3394939148712275],
                [0.4399106670676491, -0.07864581928565152, 0.35147114766933657],
                [0.4484340203531346, -0.10583555236050966, 0.3660526480573787],
                [0.45677171599600974, -0.13232577338875043, 0.38196805916483795],
                [0.46654650972887407, -0.15765309471727412, 0.39892475375073433],
                [0.47640150131473924, -0.1824623017380782, 0.416586341372438],
                [0.48611778553649826, -0.20697310261306504, 0.43473472286684256],
                [0.4972216991834881, -0.23117565934525905, 0.45249672272110525],
                [0.507208118564914, -0.25543431965426544, 0.47083624613462804],
            ],
            "centreline_shape": [162, 3],
            "centreline_ends_world_m": [
                [0.5064485912248926, 0.2554352998010133, 0.45777909675369927],
                [0.507208118564914, -0.25543431965426544, 0.47083624613462804],
            ],
            "centreline_checksum_m": [
                [74.54397639591633, -0.20793621603318768, 62.18481373475912],
                [111.56276046351547, -0.5263246984509986, 93.0489560306484],
            ],
            "backed_runs": [0, 72, 10, 19, 10, 51],
            "radius_m": 0.0063269787126307864,
            "points_shape": [2728, 3],
            "points_checksum_m": [
                [1263.9393048769714, 5.459060742519796, 1061.5640041334839],
                [1895.5662901734158, 6.98130666123085, 1591.9788330576953],
            ],
            "path_uv_shape": [162, 2],
            "path_uv_checksum_px": [
                [155789.23258145468, 93972.55274185463],
                [233549.48181871665, 140729.57231975952],
            ],
            "rejected": [390, 3, 1507],
            "anchors_added": 0,
        },
        "h050_no_oblique": {
            "nodes_world_m": [
                [0.5120830661212534, 0.25710486204961946, 0.45811491799835213],
                [0.5018100501505733, 0.23211486656114813, 0.4406103564066445],
                [0.49151408984914063, 0.20721824118304677, 0.422986632213973],
                [0.4815196343124798, 0.1820128097492477, 0.40563032232600094],
                [0.4711027936755224, 0.1565492314604938, 0.38891087197491925],
                [0.46144161126370975, 0.1302858306526981, 0.3729942221835746],
                [0.4526397217252578, 0.10330573933737551, 0.35779403069348814],
                [0.444373854286131, 0.07499693524374684, 0.3448815772305366],
                [0.43824811190368895, 0.045062908931254905, 0.33473890711105886],
                [0.4360163339523496, 0.013347927272753588, 0.329676939732421],
                [0.43517065350625217, -0.018781393470191334, 0.33153057975831873],
                [0.4386404242917069, -0.0499134343643229, 0.33896032596044956],
                [0.44544624712773984, -0.07898287689869232, 0.35100576885106505],
                [0.4536924258048456, -0.10640323914144272, 0.3657220414724576],
                [0.46216801217810727, -0.13303900776641178, 0.38169529015743237],
                [0.4718005073517277, -0.15856002363473234, 0.398793161192876],
                [0.4818430988249745, -0.18347060639638377, 0.4165429113641302],
                [0.4917541151521367, -0.2081249206221413, 0.43471929586671726],
                [0.5027302525001709, -0.23250331051551917, 0.4526542595769982],
                [0.5123841297575371, -0.25696667762478337, 0.4712228010638494],
            ],
            "centreline_shape": [162, 3],
            "centreline_ends_world_m": [
                [0.5120830661212534, 0.25710486204961946, 0.45811491799835213],
                [0.5123841297575371, -0.25696667762478337, 0.4712228010638494],
            ],
            "centreline_checksum_m": [
                [75.43732175244365, -0.209360198572426, 62.15837033853681],
                [112.90051492041118, -0.5298377102332859, 93.00913002589803],
            ],
            "backed_runs": [0, 72, 10, 19, 10, 51],
            "radius_m": 0.0063269787126307864,
            "points_shape": [2728, 3],
            "points_checksum_m": [
                [1278.940506409962, 5.504280755300802, 1061.2151582879117],
                [1918.0661641353395, 7.043592196583457, 1591.4556136096915],
            ],
            "path_uv_shape": [162, 2],
            "path_uv_checksum_px": [
                [155789.23258145468, 93972.55274185463],
                [233549.48181871665, 140729.57231975952],
            ],
            "rejected": [390, 3, 1507],
            "anchors_added": 0,
        },
        "h050_no_panel_no_median": {
            "nodes_world_m": [
                [0.5131029631971133, 0.2574070697418428, 0.4581757050480299],
                [0.49984147447933275, 0.22506922015685055, 0.43521338840278484],
                [0.4862018881800207, 0.1925832826662021, 0.41268569132902244],
                [0.4727598065366961, 0.1596240087033068, 0.39073419285072003],
                [0.46030787681841606, 0.1254175503304566, 0.37014926544284743],
                [0.4482504657565279, 0.08995341247321138, 0.35155396095389463],
                [0.4393042751081946, 0.051868498755610316, 0.3367763899587527],
                [0.4767629515316457, 0.03513373185640787, 0.3286728893607118],
                [0.5179968166078546, 0.03020372195148421, 0.3237398418518927],
                [0.49651832204072777, -0.005677357149831934, 0.3240464656684856],
                [0.4552929080191479, -0.011218470986855397, 0.3283630477312267],
                [0.4385834076921852, -0.048222314896826414, 0.33838201570301085],
                [0.47538474829170835, -0.06770679311230492, 0.3422405158336752],
                [0.5159420117808807, -0.07790196479642082, 0.34243656968125136],
                [0.4915822994361786, -0.10641244677950784, 0.3609467943175258],
                [0.46085247682302444, -0.12826279935217655, 0.37903302330877914],
                [0.47360841256688063, -0.16148500417515632, 0.4009976037625118],
                [0.48664184267513066, -0.19385484825101848, 0.4240452604466009],
                [0.5003709171317513, -0.22566436138044546, 0.44746616934321043],
                [0.5136545425009278, -0.25734278328235166, 0.47131767804340524],
            ],
            "centreline_shape": [162, 3],
            "centreline_ends_world_m": [
                [0.5131029631971133, 0.2574070697418428, 0.4581757050480299],
                [0.5136545425009278, -0.25734278328235166, 0.47131767804340524],
            ],
            "centreline_checksum_m": [
                [77.81641668406823, -0.29639706203641303, 61.96928079924173],
                [116.48210418337293, -0.6644799609382792, 92.72501399904583],
            ],
            "backed_runs": [0, 162],
            "radius_m": 0.006345323993147706,
            "points_shape": [3121, 3],
            "points_checksum_m": [
                [1497.2277427190131, -9.19571068718501, 1191.8456059464033],
                [2245.5421624151245, -17.339395948624244, 1787.5099680938104],
            ],
            "path_uv_shape": [162, 2],
            "path_uv_checksum_px": [
                [155789.23258145468, 93972.55274185463],
                [233549.48181871665, 140729.57231975952],
            ],
            "rejected": [0, 0, 1507],
            "anchors_added": 0,
        },
        "h050_raw_ends_unsmoothed": {
            "nodes_world_m": [
                [0.5156843334488648, 0.2627411053500615, 0.4618769036263486],
                [0.5052919781554651, 0.23713714772023872, 0.4438680949257133],
                [0.4945573890338041, 0.21178908126575452, 0.4256987523652831],
                [0.4835704028923138, 0.1859932654260653, 0.40832800378148193],
                [0.472688277865146, 0.1600617324960162, 0.3910938562696101],
                [0.4629079056434363, 0.13343880983275244, 0.37425802561767085],
                [0.4541796974287077, 0.10566570569236013, 0.3587546726436411],
                [0.4448861241903634, 0.0768688310090979, 0.3456302530141827],
                [0.4386467733989004, 0.04626857269405312, 0.335020089093503],
                [0.43603368116102115, 0.013811571497295765, 0.32976692738457786],
                [0.43532327413083716, -0.019114650387102954, 0.3315669607011858],
                [0.43896445059299743, -0.05096866591006644, 0.3393093385468028],
                [0.44613042642398437, -0.08068304527156264, 0.3517022936109064],
                [0.45445584581571663, -0.10873694852361601, 0.36691895520096246],
                [0.4631443115378176, -0.13590500189614815, 0.38348060744381585],
                [0.4741522475963484, -0.1615935518591541, 0.400996446852749],
                [0.48421199777982726, -0.1873907258940661, 0.41891816897224826],
                [0.4944110103326159, -0.2124845845310521, 0.4377372892313123],
                [0.5054376689637723, -0.2373621235080496, 0.4563760053767447],
                [0.5157559335452991, -0.26267790220684145, 0.474829342489998],
            ],
            "centreline_shape": [164, 3],
            "centreline_ends_world_m": [
                [0.5156843334488648, 0.2627411053500615, 0.4618769036263486],
                [0.5157559335452991, -0.26267790220684145, 0.474829342489998],
            ],
            "centreline_checksum_m": [
                [76.55199613189615, -0.20895320537640727, 63.098512206856896],
                [114.31421275492877, -0.40088270308775176, 94.17922507984976],
            ],
            "backed_runs": [0, 73, 10, 19, 10, 52],
            "radius_m": 0.006326978637588967,
            "points_shape": [2768, 3],
            "points_checksum_m": [
                [1301.1273333183053, 4.974083736728552, 1079.988250467093],
                [1951.2480881726794, 7.188353511979601, 1619.5484347310369],
            ],
            "path_uv_shape": [164, 2],
            "path_uv_checksum_px": [
                [157708.1916509646, 94849.5792732525],
                [235741.9539093845, 141833.8503180372],
            ],
            "rejected": [393, 6, 1461],
            "anchors_added": 0,
        },
        "h050_own_path": {
            "nodes_world_m": [
                [0.5132328820200479, 0.2573892315070654, 0.4582459865332309],
                [0.502924843741919, 0.23239995599658275, 0.44064054184851265],
                [0.4925708572313362, 0.20751495417250368, 0.4229147732112123],
                [0.4822515870868541, 0.18228113587524652, 0.40566837346938034],
                [0.4717985454262558, 0.1567190778975427, 0.38899545116358303],
                [0.46199896570010285, 0.130458249684659, 0.37302646982496807],
                [0.45314275664432246, 0.10339640495786483, 0.3578641696244033],
                [0.4446032001916231, 0.07507915270211599, 0.34498471208519393],
                [0.43850006791676516, 0.04506636542120706, 0.33485280198416423],
                [0.43604090978422444, 0.013318096194120124, 0.3296883883105307],
                [0.43525877290190995, -0.018880840979789124, 0.331501654147858],
                [0.438748705706965, -0.05002646854314503, 0.3391463568189744],
                [0.44571735806224344, -0.07924785258503417, 0.3509030496046412],
                [0.4539566898114827, -0.10662281465454469, 0.36584949032635444],
                [0.4626861196780306, -0.13323573988211912, 0.3818563791953822],
                [0.47253452971268073, -0.1587151790380087, 0.39901674709119295],
                [0.4826082422791343, -0.183787090262583, 0.4166403338119598],
                [0.4927936091855648, -0.20850067331724254, 0.43470046503547766],
                [0.5037128310133921, -0.23287537237189693, 0.4527923379871258],
                [0.5136544839832307, -0.2573420943442091, 0.4713183812358989],
            ],
            "centreline_shape": [161, 3],
            "centreline_ends_world_m": [
                [0.5132328820200479, 0.2573892315070654, 0.4582459865332309],
                [0.5136544839832307, -0.2573420943442091, 0.4713183812358989],
            ],
            "centreline_checksum_m": [
                [75.0804999677731, -0.21087108386875686, 61.80932249931383],
                [112.62313679321466, -0.6625564709972429, 92.7227023852295],
            ],
            "backed_runs": [0, 71, 10, 19, 10, 51],
            "radius_m": 0.006354676519366477,
            "points_shape": [2728, 3],
            "points_checksum_m": [
                [1280.8473473073593, 8.595581953908694, 1061.63408180783],
                [1920.7714908111082, 11.487819498868712, 1592.0790368065884],
            ],
            "path_uv_shape": [161, 2],
            "path_uv_checksum_px": [
                [154833.50316247012, 93332.69785372807],
                [232803.49130297214, 139985.11724970414],
            ],
            "rejected": [388, 2, 1510],
            "anchors_added": 0,
        },
        "v0375_default": {
            "nodes_world_m": [
                [0.5115773085698984, 0.021005487435958536, 0.20411481912428225],
                [0.5017097931808786, 0.029060498907118502, 0.22713931201289228],
                [0.49075615047323584, 0.03691932385828204, 0.24973654468308862],
                [0.4809014179959346, 0.044601325060801895, 0.2728936051151906],
                [0.47202445636091916, 0.05265623928531411, 0.2963178714109987],
                [0.46359801690459235, 0.06055741638238541, 0.3199598861538308],
                [0.45599942759288403, 0.06825430659411116, 0.34394733420633],
                [0.45048272258818883, 0.07568923568684319, 0.36857792773973747],
                [0.44646501301946256, 0.08159010458022682, 0.3939041216633253],
                [0.4445663647020188, 0.08651427485658036, 0.4196825239448256],
                [0.44462486579176647, 0.08981260671984578, 0.44578800090030335],
                [0.44725194664047446, 0.09137813290189378, 0.4719227654203519],
                [0.45177943853336616, 0.08872577589960255, 0.49770735698242463],
                [0.4578351017173894, 0.08393369187589883, 0.5228617446045104],
                [0.4659331668285594, 0.0771344574901839, 0.5469567668239249],
                [0.47408100614380266, 0.06868891443747517, 0.570508069538818],
                [0.48335511812493803, 0.05789099558688803, 0.5926389108691473],
                [0.4929088482889085, 0.04670616101049818, 0.614456428096906],
                [0.502323879101621, 0.03423723112752741, 0.6356286109059588],
                [0.5126917783313891, 0.021871691094630597, 0.6564127016435526],
            ],
            "centreline_shape": [67, 3],
            "centreline_ends_world_m": [
                [0.5115773085698984, 0.021005487435958536, 0.20411481912428225],
                [0.5126917783313891, 0.021871691094630597, 0.6564127016435526],
            ],
            "centreline_checksum_m": [
                [31.486762896161764, 4.2481309463386285, 28.953083995015934],
                [46.71779268536484, 6.353190165467465, 43.07681998761444],
            ],
            "backed_runs": [0, 67],
            "radius_m": 0.004644604552564003,
            "points_shape": [398, 3],
            "points_checksum_m": [
                [186.4629911543501, 25.795681708492193, 173.82291744777848],
                [279.4411575413165, 38.68217376367377, 260.32536751101145],
            ],
            "path_uv_shape": [67, 2],
            "path_uv_checksum_px": [
                [28516.187394354067, 16608.70188198699],
                [42309.98050552566, 24600.494237871877],
            ],
            "rejected": [0, 0, 388],
            "anchors_added": 0,
        },
        "v0375_anchors_linear": {
            "nodes_world_m": [
                [0.517802605375982, 0.017360943428298248, 0.19276296337620136],
                [0.5061555860117732, 0.025723479313952947, 0.21640164739814105],
                [0.49532238846850035, 0.03350878197468277, 0.24061741379665677],
                [0.48424813798915073, 0.042159335736859746, 0.2644271039400949],
                [0.4748030550452486, 0.05035652454468485, 0.2890841303753709],
                [0.465460737488613, 0.05876380493027516, 0.3137095478944155],
                [0.4577590729014596, 0.06661759592283911, 0.3390743813933828],
                [0.4511642173753915, 0.07456855146120325, 0.36471931530664276],
                [0.44679252939964365, 0.08075536246062308, 0.39130848909407706],
                [0.4446160996094624, 0.08625989285805687, 0.41831470592039993],
                [0.44462260172159446, 0.08981346898150888, 0.44573266542244155],
                [0.4474532272846336, 0.09126651393788589, 0.4731962534632428],
                [0.45230745107912185, 0.08839111187064487, 0.5002617485280473],
                [0.4589951347248426, 0.08316610228346348, 0.5265742286670773],
                [0.46763246289011984, 0.07554415746442508, 0.5517073734790395],
                [0.47625714361914867, 0.06601188174455098, 0.5761843637090667],
                [0.48616935488205404, 0.05447912816413372, 0.5992736710077088],
                [0.4964606708418157, 0.0421372609972031, 0.6217712170838572],
                [0.5061268060351637, 0.029183194139944375, 0.6442017862045865],
                [0.5175271800860687, 0.016359849738338584, 0.665880479859521],
            ],
            "centreline_shape": [73, 3],
            "centreline_ends_world_m": [
                [0.517802605375982, 0.017360943428298248, 0.19276296337620136],
                [0.5175271800860687, 0.016359849738338584, 0.665880479859521],
            ],
            "centreline_checksum_m": [
                [34.58149501053828, 4.358254217370091, 31.530795513163916],
                [51.353723257085896, 6.520215438895073, 46.946451459370174],
            ],
            "backed_runs": [3, 67, 3],
            "radius_m": 0.004644604552564003,
            "points_shape": [398, 3],
            "points_checksum_m": [
                [186.4629911543501, 25.795681708492193, 173.82291744777848],
                [279.4411575413165, 38.68217376367377, 260.32536751101145],
            ],
            "path_uv_shape": [67, 2],
            "path_uv_checksum_px": [
                [28516.187394354067, 16608.70188198699],
                [42309.98050552566, 24600.494237871877],
            ],
            "rejected": [0, 0, 388],
            "anchors_added": 2,
        },
        "h025_default": {
            "nodes_world_m": [
                [0.5133022722018195, 0.2588761365028684, 0.45956858011086965],
                [0.5032987920708554, 0.23463394321236286, 0.44429794501258174],
                [0.49418664932821044, 0.20991230796679838, 0.4292395436368442],
                [0.4848905866640606, 0.18466704393256028, 0.4151965486088707],
                [0.4761060036102845, 0.15857851320674024, 0.4024229229798983],
                [0.4677957760035706, 0.1315812198520168, 0.3913309387023445],
                [0.46151645885628867, 0.10344858488509659, 0.38184037114546165],
                [0.45655430243474515, 0.07440776967283093, 0.3745634279668282],
                [0.45354189200698997, 0.04463391965640387, 0.3695246696689988],
                [0.45176635512154495, 0.014432312116653336, 0.36714638933371574],
                [0.4515935293916664, -0.01591086648698639, 0.3676019001070225],
                [0.45368106445684314, -0.04607465919565293, 0.3701968284971981],
                [0.45707530000573027, -0.07574470071398853, 0.3755925349299832],
                [0.4625581517658136, -0.10461713340648551, 0.3831600188952169],
                [0.4685150226361616, -0.13280710822411815, 0.3926882325675231],
                [0.47500009648829233, -0.15997984682609717, 0.4045428494137487],
                [0.48622573529359536, -0.1852624027692798, 0.4170217614241205],
                [0.49666668374469913, -0.21012004985741206, 0.4309512202525585],
                [0.5044522972198429, -0.23501475627457435, 0.4464619798016214],
                [0.5141407129262124, -0.25919267332291224, 0.4620346732530897],
            ],
            "centreline_shape": [153, 3],
            "centreline_ends_world_m": [
                [0.5133022722018195, 0.2588761365028684, 0.45956858011086965],
                [0.5141407129262124, -0.25919267332291224, 0.4620346732530897],
            ],
            "centreline_checksum_m": [
                [72.47684875008288, -0.04769053168104603, 61.180921610752186],
                [108.45915556274372, -0.2904147237979401, 91.54084350205869],
            ],
            "backed_runs": [0, 75, 9, 38, 16, 15],
            "radius_m": 0.0031852520627083537,
            "points_shape": [809, 3],
            "points_checksum_m": [
                [383.2226247817443, 23.385534841751095, 323.5783408665323],
                [574.3307317042597, 35.823100935346545, 484.93687425444784],
            ],
            "path_uv_shape": [153, 2],
            "path_uv_checksum_px": [
                [146868.7749778409, 84392.5352698384],
                [220172.5410645904, 126363.09022533875],
            ],
            "rejected": [199, 19, 902],
            "anchors_added": 0,
        },
        "h025_linear_no_panel": {
            "nodes_world_m": [
                [0.5133074809536547, 0.25887768837077607, 0.45956889883709245],
                [0.5001816541794052, 0.2268911559736121, 0.43942976073994433],
                [0.4879491624303606, 0.19401027956987268, 0.42018853990731525],
                [0.47630106079141415, 0.15981283395239299, 0.4029877577144403],
                [0.4657793277705272, 0.12412955126655091, 0.38825660237625004],
                [0.4584128774507151, 0.08638819670300918, 0.3771960403655203],
                [0.45358221507641794, 0.047339326254053335, 0.3699254912607659],
                [0.4744785015683298, 0.013438304365600673, 0.36604265822739634],
                [0.5140221860278867, 0.007640784336153592, 0.36412009549250524],
                [0.5438639746996786, -0.01900702367984587, 0.36350981407464944],
                [0.5047356933543901, -0.027131016986431916, 0.36550701169053923],
                [0.4651614101709004, -0.03256618678534035, 0.3678190468045528],
                [0.4562054762414987, -0.07100182055396473, 0.37441478564525926],
                [0.46322218509961194, -0.1091145452577914, 0.38437452856609944],
                [0.47344075985361633, -0.14544996377420583, 0.3976534049429719],
                [0.5095304736250864, -0.16213323533856797, 0.40214912250544593],
                [0.5433322815611011, -0.18240784420213157, 0.4090330517820083],
                [0.5397591066036396, -0.21653802093832478, 0.4296091039611319],
                [0.5010225174948583, -0.22184539072550546, 0.4381131592736283],
                [0.5141465401568174, -0.259194409904236, 0.4620350460033426],
            ],
            "centreline_shape": [153, 3],
            "centreline_ends_world_m": [
                [0.5133074809536547, 0.25887768837077607, 0.45956889883709245],
                [0.5141465401568174, -0.259194409904236, 0.4620350460033426],
            ],
            "centreline_checksum_m": [
                [74.43150559206651, -0.27058494116088205, 61.14461893160074],
                [111.43515472740097, -0.6264048395595851, 91.48468079786208],
            ],
            "backed_runs": [0, 153],
            "radius_m": 0.003189208846298053,
            "points_shape": [966, 3],
            "points_checksum_m": [
                [469.5559038713365, 3.3930888349709543, 385.9222072859559],
                [704.2315688182828, 6.490158117387936, 578.8066807329539],
            ],
            "path_uv_shape": [153, 2],
            "path_uv_checksum_px": [
                [146868.7749778409, 84392.5352698384],
                [220172.5410645904, 126363.09022533875],
            ],
            "rejected": [0, 61, 902],
            "anchors_added": 0,
        },
        "v025_default": {
            "nodes_world_m": [
                [0.4953516493632061, 0.030073740562784192, 0.22940655650163738],
                [0.4858728952920011, 0.037191131755800515, 0.24941202366060783],
                [0.4687584694175935, 0.04115844440410063, 0.26464618296545633],
                [0.46426209939520263, 0.050072068743588286, 0.28564743793133146],
                [0.45144419392989077, 0.056283201242447824, 0.3040280223874742],
                [0.44003960460678265, 0.06322904704261949, 0.3230651787107527],
                [0.4342896567533229, 0.07129526791431094, 0.3441031665640869],
                [0.426211396902729, 0.07852680463776435, 0.3646742469146442],
                [0.42061867419774873, 0.08569113853113473, 0.386077903728258],
                [0.41606293492047075, 0.0918130070877971, 0.4080435750678249],
                [0.4160076628166623, 0.09713473887672519, 0.4306798041739881],
                [0.4182370749497216, 0.10126086926739168, 0.45345539465866364],
                [0.4227900849423406, 0.10202213400584768, 0.4762460359043713],
                [0.4314905505610516, 0.10137732357261454, 0.4978008235374768],
                [0.4382087515722625, 0.09733681139734851, 0.5196928949086365],
                [0.445371441816814, 0.09089772009952522, 0.540857883075521],
                [0.45270015067038405, 0.08196129156583822, 0.5610359162796607],
                [0.4653068097511158, 0.07400571920653291, 0.5788825901334497],
                [0.47596624767645174, 0.06395966360985396, 0.5969429307296235],
                [0.48288329952635933, 0.05060977316779971, 0.6146815205080196],
            ],
            "centreline_shape": [59, 3],
            "centreline_ends_world_m": [
                [0.4953516493632061, 0.030073740562784192, 0.22940655650163738],
                [0.48288329952635933, 0.05060977316779971, 0.6146815205080196],
            ],
            "centreline_checksum_m": [
                [26.188651710344665, 4.51866269832343, 25.054700639067445],
                [38.78046332935261, 6.744007260257693, 37.22686919351977],
            ],
            "backed_runs": [0, 1, 5, 2, 6, 4, 1, 1, 1, 2, 2, 2, 5, 1, 1, 2, 1, 1, 9, 1, 2,
                1, 2, 6],
            "radius_m": 0.003232733937476179,
            "points_shape": [141, 3],
            "points_checksum_m": [
                [63.94293628754267, 9.851190805988502, 62.147261510894396],
                [95.55866271624451, 14.75306295377784, 92.7984515633975],
            ],
            "path_uv_shape": [59, 2],
            "path_uv_checksum_px": [
                [24332.425927307086, 14951.413418463797],
                [36046.54963455948, 22118.525353932633],
            ],
            "rejected": [17, 19, 407],
            "anchors_added": 0,
        },
        "v025_linear_ends": {
            "nodes_world_m": [
                [0.5054689565563844, 0.019593462644380034, 0.2016351216946041],
                [0.4961636179631102, 0.028216604509881026, 0.2250351700401013],
                [0.4870559395917802, 0.036919711692170426, 0.24848333168654232],
                [0.467650416822174, 0.04155684903208438, 0.2661024351787383],
                [0.4620958179201758, 0.05183190435471087, 0.29002062561393893],
                [0.4472435555453147, 0.05933288251295633, 0.3107969533346274],
                [0.436361213580989, 0.06734829568218129, 0.33372811007905984],
                [0.42966126873188465, 0.07655539243081438, 0.3577874174884577],
                [0.4220723157750019, 0.08436346507130259, 0.38207634416706415],
                [0.4160719120037393, 0.09155377784057221, 0.40699229731763686],
                [0.41603821040247363, 0.09780759911878173, 0.4328650387294379],
                [0.41952756814678943, 0.1016818611261054, 0.4589672348242194],
                [0.4253868451854482, 0.10183714986560853, 0.4849317283207479],
                [0.43510251410436396, 0.09962712039773375, 0.5096143479497253],
                [0.4447103697972981, 0.09382789710235327, 0.5337507992774103],
                [0.45063512571854736, 0.08343043296339878, 0.557526841237594],
                [0.46467161364674225, 0.07430198828530109, 0.5782188365241822],
                [0.47693202708908666, 0.06271380362016443, 0.598807823942924],
                [0.4842300230239236, 0.04764141698092351, 0.6194977388985726],
                [0.49323570959696394, 0.03289700193027625, 0.6397464424179193],
            ],
            "centreline_shape": [67, 3],
            "centreline_ends_world_m": [
                [0.5054689565563844, 0.019593462644380034, 0.2016351216946041],
                [0.49323570959696394, 0.03289700193027625, 0.6397464424179193],
            ],
            "centreline_checksum_m": [
                [30.149701966332504, 4.769740484162446, 28.424111026825255],
                [44.73312410173657, 7.130964284099239, 42.28887786895011],
            ],
            "backed_runs": [4, 1, 5, 2, 6, 4, 1, 1, 1, 2, 2, 2, 5, 1, 1, 2, 1, 1, 9, 1, 2,
                1, 2, 6, 4],
            "radius_m": 0.003232733937476179,
            "points_shape": [141, 3],
            "points_checksum_m": [
                [63.94666112810945, 9.851331522142026, 62.14721482583956],
                [95.5643465626374, 14.75327526568558, 92.79833483304985],
            ],
            "path_uv_shape": [67, 2],
            "path_uv_checksum_px": [
                [27962.837734719524, 17001.865380889398],
                [41484.40414451627, 25184.7783734282],
            ],
            "rejected": [17, 19, 407],
            "anchors_added": 0,
        },
        "v025_hold_ends": {
            "nodes_world_m": [
                [0.4960298616012808, 0.01937867780863446, 0.2038797678580479],
                [0.4953677396570219, 0.029881768973387665, 0.2289741415869659],
                [0.4828693540814423, 0.037885483520920096, 0.25178229437881994],
                [0.4657408043807064, 0.044238524943774914, 0.2719499063385862],
                [0.45744289438255487, 0.0537419825110659, 0.2960602756070166],
                [0.44229755782533825, 0.06111131929903991, 0.3174329819916757],
                [0.43529923037643387, 0.07040216951234667, 0.3420334786850883],
                [0.42547390398231055, 0.07888070208569756, 0.3659512204050411],
                [0.41795733570755544, 0.08695683548328362, 0.3908260710185852],
                [0.41580828601433834, 0.09412775436987214, 0.4169878834571157],
                [0.417528850182746, 0.09975902044045783, 0.44355495750969925],
                [0.42166955779254706, 0.10190465113357464, 0.47036413003981825],
                [0.4309246222442511, 0.10159212911509938, 0.49595176444227074],
                [0.438782640665693, 0.09701579179427866, 0.5215991737762589],
                [0.44723649275785476, 0.08875598644420736, 0.546110169731413],
                [0.45909911521916263, 0.07897404039361824, 0.568561731862691],
                [0.4730483701961005, 0.06865914142548454, 0.5895260364587506],
                [0.4818141013779828, 0.054084929246559006, 0.610768334322716],
                [0.4846559326479425, 0.03710956874187693, 0.6318453847117045],
                [0.4846559326479425, 0.018978688755869975, 0.6521370606716448],
            ],
            "centreline_shape": [70, 3],
            "centreline_ends_world_m": [
                [0.4960298616012808, 0.01937867780863446, 0.2038797678580479],
                [0.4846559326479425, 0.018978688755869975, 0.6521370606716448],
            ],
            "centreline_checksum_m": [
                [31.564233958492515, 4.83741801359597, 30.36542880368531],
                [47.34916429339575, 7.2543364647695485, 45.84882261738771],
            ],
            "backed_runs": [4, 1, 5, 2, 6, 4, 1, 1, 1, 2, 2, 2, 5, 1, 1, 2, 1, 1, 9, 1, 2,
                1, 2, 6, 7],
            "radius_m": 0.003232733937476179,
            "points_shape": [141, 3],
            "points_checksum_m": [
                [63.94384089438606, 9.85122360005417, 62.147371797136614],
                [95.55995101482239, 14.753109046264575, 92.79858191374977],
            ],
            "path_uv_shape": [70, 2],
            "path_uv_checksum_px": [
                [29344.241040427627, 17212.176864668247],
                [44018.16185561723, 25569.0330502578],
            ],
            "rejected": [17, 19, 407],
            "anchors_added": 0,
        },
        "h025_tight": {
            "nodes_world_m": [
                [0.5116564971573576, 0.25458052814010995, 0.45646045124529955],
                [0.5019089552331665, 0.2313921731009736, 0.44216096493966267],
                [0.49273166423504533, 0.20784181076870065, 0.42807737677668145],
                [0.48342213738770556, 0.18383645683308378, 0.4148764153005456],
                [0.47562504292747015, 0.15884412078962584, 0.40255658783994214],
                [0.4688413786782102, 0.1330133526261011, 0.39142361846849644],
                [0.46283225402758965, 0.1061149023514662, 0.38261717279806284],
                [0.4571844486113258, 0.07868728008593394, 0.37533585956284904],
                [0.4544103825554502, 0.0503196349481938, 0.3703588164198889],
                [0.4523216326378304, 0.021571475564072518, 0.3678349013268633],
                [0.45205513435859423, -0.007353008853454317, 0.36713285329616213],
                [0.4526038950503484, -0.036227283644340524, 0.3689118441880945],
                [0.45495647219523927, -0.06475375279244232, 0.3731421669074309],
                [0.4587532552069776, -0.09270430111277148, 0.37958739606896735],
                [0.46566995471559314, -0.11952337210379822, 0.38795915757272414],
                [0.4725361211711418, -0.14585335413174363, 0.3977967129704218],
                [0.48152465965635594, -0.170858892681402, 0.40924742951268994],
                [0.489767741905334, -0.19526479198449254, 0.4224229130269291],
                [0.49788403439578777, -0.2191026230731572, 0.43667329185654963],
                [0.5057380024808408, -0.24259035827449027, 0.45163427993149374],
            ],
            "centreline_shape": [218, 3],
            "centreline_ends_world_m": [
                [0.5116564971573576, 0.25458052814010995, 0.45646045124529955],
                [0.5057380024808408, -0.24259035827449027, 0.45163427993149374],
            ],
            "centreline_checksum_m": [
                [102.82677649831898, 1.1737720667801765, 86.49700880628512],
                [153.9826958962331, 1.5499919899618617, 129.51558350800354],
            ],
            "backed_runs": [0, 3, 5, 1, 1, 1, 2, 2, 11, 1, 12, 1, 10, 2, 6, 1, 15, 1, 2,
                4, 7, 2, 1, 1, 6, 1, 1, 1, 1, 1, 21, 1, 7, 1, 2, 1, 1, 1,
                4, 1, 3, 1, 3, 1, 21, 1, 3, 1, 38, 1, 1, 1],
            "radius_m": 0.003193165629887752,
            "points_shape": [610, 3],
            "points_checksum_m": [
                [288.4185686336524, 19.121475706810237, 243.1180090204469],
                [432.3466077133602, 28.64460514645148, 364.4332947484696],
            ],
            "path_uv_shape": [218, 2],
            "path_uv_checksum_px": [
                [207261.6376909353, 121345.34415711665],
                [310750.68210981874, 181791.04553167574],
            ],
            "rejected": [154, 106, 1059],
            "anchors_added": 0,
        },
        "h0375_occluded": {
            "nodes_world_m": [
                [0.5170129522032442, -0.26450264424515535, 0.4572147049055503],
                [0.5039359886095147, -0.24011242742494174, 0.4383812130480452],
                [0.49028142849072925, -0.21556359669564126, 0.42017412743002025],
                [0.47727354739503525, -0.19073406545592797, 0.4018744149532666],
                [0.46466804004494405, -0.16489116016711025, 0.3847327843541824],
                [0.4528859197642149, -0.13809266179547316, 0.3684966457851981],
                [0.44214907381638535, -0.10989876480279247, 0.35399097860391504],
                [0.4332128159079185, -0.07998850497627528, 0.34190339321149443],
                [0.4269350873457405, -0.04832499170729696, 0.3330376095191008],
                [0.4234084600325375, -0.015297342249093253, 0.32887499736142234],
                [0.4238386490010494, 0.018148015329006603, 0.33022149758046226],
                [0.42719122430423867, 0.05110592848717151, 0.33503047543555486],
                [0.4326522721451228, 0.08259685734680472, 0.34498479233590323],
                [0.4435293896192356, 0.11167309209607654, 0.357508807553678],
                [0.4535529340210489, 0.13963944952378657, 0.3729361041012235],
                [0.46238017762468697, 0.16670378467923103, 0.3905483612499046],
                [0.47917293897299723, 0.19087650470427436, 0.4064942962116756],
                [0.49045718290533746, 0.21595814779211328, 0.42557745862793067],
                [0.5035781196289546, 0.24020213652541986, 0.44456851175064094],
                [0.5168679809723636, 0.2643570958620258, 0.46355554927709663],
            ],
            "centreline_shape": [153, 3],
            "centreline_ends_world_m": [
                [0.5170129522032442, -0.26450264424515535, 0.4572147049055503],
                [0.5168679809723636, 0.2643570958620258, 0.46355554927709663],
            ],
            "centreline_checksum_m": [
                [70.52329303287257, -0.23747838369053165, 58.40002442665121],
                [105.52869479740907, -0.11935947298616617, 87.37391296324128],
            ],
            "backed_runs": [3, 77, 1, 13, 10, 17, 8, 22, 2],
            "radius_m": 0.004794244843421222,
            "points_shape": [1862, 3],
            "points_checksum_m": [
                [856.0779722686419, -37.667993245318975, 706.9585105649102],
                [1284.0500478755314, -54.98491512896768, 1060.3424403498486],
            ],
            "path_uv_shape": [148, 2],
            "path_uv_checksum_px": [
                [141985.4510725006, 87066.3011815336],
                [212205.62655026905, 130369.25989562528],
            ],
            "rejected": [259, 15, 1092],
            "anchors_added": 2,
        },
    },
    "thesis": {
        "h050_noisy": [
            [0.5065746424644716, -0.25160809071576934, 0.46763708738363996],
            [0.49700840935679536, -0.22910188848965282, 0.4511835401537693],
            [0.48760128485968396, -0.20655676672491421, 0.43464722807476924],
            [0.4784432011007608, -0.1835207776731006, 0.4183617494341789],
            [0.469377908058683, -0.1587547457510173, 0.40232208153468485],
            [0.46060086838425296, -0.13083894576983288, 0.38679393257072636],
            [0.4527429834630749, -0.09891549924767831, 0.37269359901435184],
            [0.4466966316653121, -0.0631422781342419, 0.3614624362359396],
            [0.44331509063033414, -0.024684745360149574, 0.3545623316670391],
            [0.44313947868224096, 0.01466158435325041, 0.35293035822480257],
            [0.44627871242972744, 0.052951558675121, 0.3566429534533197],
            [0.4524749453451987, 0.08831785036444963, 0.364804335888261],
            [0.46129013065877045, 0.11865403365204456, 0.37550835401652777],
            [0.4722914588958705, 0.14078039321719976, 0.3857762353563877],
            [0.48510062891246636, 0.14969115129299432, 0.39167010250946405],
            [0.4992043305194663, 0.13907345836221033, 0.38917390071594127],
            [0.5135329379393314, 0.10430753704732239, 0.37649862848780363],
            [0.5260688847618253, 0.04765637330644161, 0.3574733029592928],
            [0.534155149914491, -0.0182162667650318, 0.3429771575476684],
            [0.5363469219313659, -0.07501306130678115, 0.34411825151830017],
        ],
        "v025_noisy": [
            [0.5208872199449782, 0.022995444702895405, 0.20615130970001744],
            [0.5007064230336816, 0.02901726173729467, 0.225949875904145],
            [0.4825817582510103, 0.03807818696509679, 0.25240034698912256],
            [0.46504960385992794, 0.04892841408088799, 0.2832700578126107],
            [0.44952675696184075, 0.06008133436294578, 0.31535858415645424],
            [0.43741582547308466, 0.07032253661465643, 0.346651744762737],
            [0.4294228730508221, 0.07883636932036592, 0.3769579081790178],
            [0.425762923775059, 0.08501384917562063, 0.4072528815570256],
            [0.4264227488091553, 0.08830374372250864, 0.4386272352229321],
            [0.4312221311692762, 0.08826972721056195, 0.47142859699692835],
            [0.43975734800416083, 0.08482610815582148, 0.5048552059221278],
            [0.4513720856839437, 0.07854316032767372, 0.536965332932211],
            [0.46518707281371124, 0.07089509296646117, 0.564855533603992],
            [0.4800970007696125, 0.06428939957071002, 0.584768427487559],
            [0.4946529443525349, 0.061637555446142835, 0.5921897277609033],
            [0.5069435883450405, 0.06520347484994404, 0.5823917290991555],
            [0.514894430531499, 0.07473932645057062, 0.551903531218195],
            [0.5175676835389547, 0.08573443355993915, 0.5005790435622127],
            [0.5175160681436859, 0.08982501093877894, 0.4325799831462876],
            [0.5219471704744405, 0.07979782919198684, 0.3551605681940689],
        ],
    },
    "facade": {
        "h050_noisy": {
            "nodes_world_m": [
                [0.5130786230951975, 0.25739985747876, 0.45817425434970027],
                [0.5027969208451539, 0.23235705890517278, 0.44063031172322203],
                [0.4924103018241871, 0.20742295590752172, 0.4229935961147877],
                [0.4822427601575672, 0.18219748212255157, 0.40564592614967987],
                [0.4717288210924757, 0.15669816151812763, 0.3889161079054395],
                [0.4619107571119042, 0.13041341054060654, 0.3729987409699165],
                [0.4530754093552451, 0.10337924100639695, 0.35777588341781785],
                [0.44459211338264026, 0.07505211235566768, 0.3448819873315609],
                [0.4383209471897565, 0.045079500634647704, 0.3347350614109098],
                [0.4360303866780808, 0.013303555931807038, 0.32966675249951366],
                [0.4351947873016949, -0.018889910313816947, 0.3315449402459932],
                [0.4387340989345969, -0.050074090803561344, 0.33900585471978406],
                [0.44561096176508386, -0.07919113166275464, 0.3510703386976303],
                [0.4539516342209325, -0.10664217971029466, 0.3658188378929],
                [0.46271746065410024, -0.13327304658645545, 0.3817751000117282],
                [0.4724946829751598, -0.1588124106878562, 0.39888626272551336],
                [0.4826007617301662, -0.18378042432590197, 0.4166376162402441],
                [0.49267112483715403, -0.20844275266454335, 0.4348310884829865],
                [0.5037425547762451, -0.23285685954659505, 0.4527760016533679],
                [0.5136287315640512, -0.25733514195520274, 0.47131575043071156],
            ],
            "length_m": 0.6129215900171969,
            "radius_m": 0.0063269787126307864,
            "confidence": [0.8736535944517962, 0.04127536731393165, 0.004439049684249834,
                2728],
        },
        "h0375_occluded": {
            "nodes_world_m": [
                [0.5124310584319574, -0.2569937469447554, 0.4515929038295283],
                [0.500036590714268, -0.233322687371222, 0.433189612296857],
                [0.48710032539967607, -0.2094793915735151, 0.41539148554743066],
                [0.4744018545355397, -0.1852439653977688, 0.39795543133875905],
                [0.46232262297526583, -0.15996306691230625, 0.38159721116490986],
                [0.4512528981872536, -0.13369314281234865, 0.36610607461928346],
                [0.4410142997998162, -0.10612997742680108, 0.3523923571231112],
                [0.4324457169107878, -0.0770310976264647, 0.34088333404491156],
                [0.42661883596466177, -0.04619263802093142, 0.33265777034552474],
                [0.4234185433691526, -0.014161236914148122, 0.328611722766146],
                [0.4238398444537494, 0.018239857816619267, 0.33022869407667094],
                [0.4270200918009287, 0.050205648455681554, 0.334778121096143],
                [0.43261804170945733, 0.08070475444730432, 0.3443222565262629],
                [0.4428298689617505, 0.10907551629027297, 0.35629896255062465],
                [0.45206011978686145, 0.13654561144427885, 0.3708872925616474],
                [0.46163042580133457, 0.16276990237779987, 0.387419649876879],
                [0.4771182293422834, 0.18633945551856523, 0.4034579520562469],
                [0.4876945326204581, 0.21107153982350121, 0.42159875814298725],
                [0.500510271227995, 0.2345958902560538, 0.43990134843083606],
                [0.5129555348497429, 0.25801137063795604, 0.4585950295430592],
            ],
            "length_m": 0.6164388971083357,
            "radius_m": 0.004794244843421222,
            "confidence": [0.7874637717496472, 0.05032754882513103,
                0.0027993963157084537, 1862],
        },
    },
}


def _literal(obj: object, indent: int) -> str:
    """Python source for the capture: dicts one key a line, one row of a matrix a line,
    floats as repr (exact round trip)."""
    pad = " " * indent
    if isinstance(obj, dict):
        items = [f'{pad}    "{k}": {_literal(v, indent + 4).lstrip()},' for k, v in obj.items()]
        return pad + "{\n" + "\n".join(items) + "\n" + pad + "}"
    if isinstance(obj, list) and obj and isinstance(obj[0], list):
        rows = [f"{pad}    {_literal(r, 0)}," for r in obj]
        return pad + "[\n" + "\n".join(rows) + "\n" + pad + "]"
    if isinstance(obj, list):
        flat = "[" + ", ".join(repr(v) for v in obj) + "]"
        # the key in front of the first line takes up to 24 characters
        return "\n".join(textwrap.wrap(flat, 99 - 24, initial_indent=pad,
                                        subsequent_indent=pad + "    "))
    return pad + repr(obj)


if __name__ == "__main__":
    print("EXPECTED: dict[str, Any] = " + _literal(capture(), 0))
