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
import json
import pathlib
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
# refactor, by running this file as a script (JSON floats round-trip exactly).
CAPTURE = pathlib.Path(__file__).with_name("data") / "robust_capture.json"
EXPECTED: dict[str, Any] = json.loads(CAPTURE.read_text())


if __name__ == "__main__":
    CAPTURE.write_text(json.dumps(capture(), indent=1) + "\n")


def test_a_mask_of_specks_only_is_no_wire_not_a_crash():
    """Every blob under the area floor (0.375 in #24 of the loose-wire run at 20e84b6: an
    IndexError inside a tick ended the mission with no safe abort): EmptyMaskError, which the
    mission reads as a poor estimate."""
    from perception.errors import EmptyMaskError

    mask = np.zeros((120, 160), dtype=np.uint8)
    mask[10:14, 10:14] = 255  # 16 px
    mask[60:65, 90:95] = 255  # 25 px
    with pytest.raises(EmptyMaskError, match=r"no blob of 150 px or more \(the largest 25 px\)"):
        skeleton_path_blobs(mask)
