"""Estimation steps of thesis 3.3 with exact answers: K-means determinism, Algorithm 1
(errata 7), the chain sort, the Bezier of eq 7 and the two node modes (errata 9)."""

from __future__ import annotations

from math import comb

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from models.errors import InputError
from perception.curve import bezier_nodes, polyline_nodes
from perception.errors import TooFewPointsError
from perception.kmeans import kmeans
from perception.metrics import wire_errors
from perception.ordering import (
    chain_is_ambiguous,
    end_indices_thesis,
    nearest_neighbour_chain,
    sort_thesis,
)
from perception.outliers import auto_max_dist, inlier_mask, inlier_mask_thesis


def _wire_cloud(seed: int, n: int = 600) -> np.ndarray:
    rng = np.random.default_rng(seed)
    s = rng.random(n)
    centre = np.stack([0.5 - 0.05 * np.sin(np.pi * s), 0.25 - 0.5 * s,
                       0.45 - 0.1 * np.sin(np.pi * s)], axis=1)
    return centre + rng.normal(0, 0.002, (n, 3))


def test_kmeans_is_deterministic_for_a_seed_and_restarts_do_not_hurt() -> None:
    cloud = _wire_cloud(3)
    a = kmeans(cloud, 20, attempts=5, seed=11)
    b = kmeans(cloud, 20, attempts=5, seed=11)
    np.testing.assert_array_equal(a.centers, b.centers)
    np.testing.assert_array_equal(a.labels, b.labels)
    assert a.centers.shape == (20, 3) and a.counts.sum() == cloud.shape[0]
    # compactness is the within-cluster sum of squares, recomputed here in metres^2
    wcss = float(((cloud - a.centers[a.labels]) ** 2).sum())
    assert a.compactness == pytest.approx(wcss, rel=1e-3)
    # the best of 5 restarts is never worse than any single one of them
    singles = [kmeans(cloud, 20, attempts=1, seed=s).compactness for s in range(5)]
    assert a.compactness <= max(singles) + 1e-12
    with pytest.raises(TooFewPointsError, match="kmeans: 5 valid points"):
        kmeans(cloud[:5], 20)


@pytest.mark.parametrize("init", ["random", "pp"])
def test_kmeans_converges_to_lloyd_fixed_points(init: str) -> None:
    """Both seedings end at a Lloyd fixed point: every point is labelled with its nearest
    centre and every centre is the centroid of its points (thesis 2.1.3, Figure 4)."""
    cloud = _wire_cloud(5)
    km = kmeans(cloud, 20, attempts=3, seed=2, init=init)  # type: ignore[arg-type]
    d = np.linalg.norm(cloud[:, None, :] - km.centers[None, :, :], axis=2)
    tol = 1e-9 if init == "random" else 1e-5  # cv2 works in float32
    nearest = d[np.arange(len(cloud)), km.labels] <= d.min(axis=1) + tol
    assert nearest.mean() > (1.0 if init == "random" else 0.99) - 1e-12
    for j in np.flatnonzero(km.counts):
        np.testing.assert_allclose(km.centers[j], cloud[km.labels == j].mean(axis=0),
                                   atol=tol if init == "random" else 1e-4)


def test_thesis_seeding_starts_from_k_distinct_data_points() -> None:
    """Thesis 2.1.3 step 1: "randomly select k points from the set of n data points"; with no
    iteration the means are exactly such points, distinct, and differ between seeds."""
    cloud = _wire_cloud(4)
    starts = []
    for seed in (0, 1):
        km = kmeans(cloud, 20, attempts=1, seed=seed, init="random", max_iter=0)
        d = np.linalg.norm(km.centers[:, None, :] - cloud[None, :, :], axis=2)
        assert np.all(d.min(axis=1) == 0.0)  # each mean is a data point
        assert len({int(i) for i in d.argmin(axis=1)}) == 20  # 20 different ones
        starts.append(km.centers)
    assert not np.array_equal(starts[0], starts[1])


def test_algorithm1_removes_planted_outliers_and_the_literal_one_does_not() -> None:
    t = np.linspace(0, 1, 18)
    chain = np.stack([0.5 + 0 * t, 0.3 - 0.6 * t, 0.4 + 0.05 * np.sin(3 * t)], axis=1)
    planted = np.array([[0.30, 0.0, 0.40], [0.5, 0.1, 0.80]])
    pts = np.vstack([chain[:9], planted[:1], chain[9:], planted[1:]])
    d = auto_max_dist(pts)
    keep = inlier_mask(pts, d)
    assert keep.sum() == 18
    assert not keep[9] and not keep[-1]
    # errata 7: with mindist never reset, only points before the first close pair can go
    literal = inlier_mask_thesis(pts, d)
    assert literal[9] and literal[-1]


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10_000))
def test_sort_recovers_the_order_of_a_shuffled_curve(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n = 20
    s = np.linspace(0, 1, n)
    # a smooth random wire spanning the panel more in y than in z, nodes ~3 cm apart
    amp = rng.uniform(-0.08, 0.08, 3)
    curve = np.stack([0.5 + amp[0] * np.sin(np.pi * s), 0.3 - 0.6 * s + amp[1] * np.sin(
        2 * np.pi * s) * 0.3, 0.4 + amp[2] * np.sin(np.pi * s)], axis=1)
    perm = rng.permutation(n)
    got = sort_thesis(curve[perm])
    assert np.allclose(got, curve) or np.allclose(got, curve[::-1])
    assert not chain_is_ambiguous(got)


def test_end_points_follow_the_larger_spread() -> None:
    vertical = np.array([[0.5, 0.00, 0.2], [0.5, 0.05, 0.6], [0.5, -0.05, 0.4]])
    assert set(end_indices_thesis(vertical)) == {0, 1}
    horizontal = np.array([[0.5, 0.3, 0.4], [0.5, -0.2, 0.45], [0.5, 0.0, 0.3]])
    assert set(end_indices_thesis(horizontal)) == {0, 1}
    order = nearest_neighbour_chain(np.array([[0.0, 0, 0], [3, 0, 0], [1, 0, 0], [2, 0, 0]]), 0)
    assert order.tolist() == [0, 2, 3, 1]


def test_bezier_matches_equation_7_and_the_two_node_modes() -> None:
    rng = np.random.default_rng(5)
    P = np.cumsum(rng.normal(0, 0.03, (20, 3)), axis=0)
    fit = bezier_nodes(P, 20, "thesis", 100)
    t = np.linspace(0, 1, 100)
    n = 19
    eq7 = sum(comb(n, i) * ((1 - t) ** (n - i) * t**i)[:, None] * P[i] for i in range(n + 1))
    np.testing.assert_allclose(fit.samples, eq7, atol=1e-12)
    # thesis mode: every fifth sample, 0..95 - the far end point is missed (errata 9)
    np.testing.assert_allclose(fit.nodes, eq7[0:100:5], atol=1e-12)
    assert np.linalg.norm(fit.nodes[-1] - P[-1]) > 1e-4
    arc = bezier_nodes(P, 20, "arc_length", 100)
    np.testing.assert_allclose(arc.nodes[0], P[0], atol=1e-12)
    np.testing.assert_allclose(arc.nodes[-1], P[-1], atol=1e-12)
    steps = np.linalg.norm(np.diff(arc.nodes, axis=0), axis=1)
    assert steps.max() - steps.min() < 1e-6 * steps.mean()
    assert arc.length_m == pytest.approx(steps.sum())


def test_metrics_of_a_known_offset() -> None:
    s = np.linspace(0, 1, 50)
    truth = np.stack([0.5 + 0 * s, 0.3 - 0.6 * s, 0.4 + 0 * s], axis=1)
    est = polyline_nodes(truth + [0.004, 0.0, 0.003], 20).nodes  # 5 mm off the line
    e = wire_errors(est, truth)
    assert e.mean_3d_m == pytest.approx(0.005, abs=1e-9)
    assert e.var_3d_m2 == pytest.approx(0.0, abs=1e-12)
    assert e.mean_2d_m == pytest.approx(0.003, abs=1e-9)  # only the z part is in the y-z plane
    d = e.to_dict()
    assert d["mean_3d_in"] == pytest.approx(0.005 / 0.0254)
    assert d["mean_3d_mm"] == pytest.approx(5.0)
    short = wire_errors(truth[:25], truth)  # half a wire is not a perfect estimate
    # truth samples past the estimate's end are that far from it; est -> truth is 0
    s_truth = np.linspace(0, 0.6, 100)
    expected = np.maximum(s_truth - 0.6 * 24 / 49, 0.0).sum() / 200
    assert short.mean_3d_m == pytest.approx(expected, rel=1e-9)


def test_skeleton_order_recovers_a_hairpin_the_greedy_chain_gets_wrong() -> None:
    from perception.ordering import sort_along_path

    # a curl whose nodes are unevenly spaced (1 to 3 cm): from the end the y/z spread picks,
    # the greedy chain jumps; the order along the image path does not
    s = np.linspace(0, 1, 20)
    ang = np.pi * s
    pts = np.stack([0.5 + 0.0 * s, 0.1 * np.cos(ang) * (1 - s) * 2, 0.4 + 0.09 * np.sin(ang)],
                   axis=1)
    pts[:, 1] -= 0.05 * s  # the arms apart in the image (y), close in 3D near the middle
    T = np.eye(4)
    T[:3, :3] = [[0.0, -1.0, 0.0], [0.0, 0.0, -1.0], [1.0, 0.0, 0.0]]  # world -> camera
    T[:3, 3] = [0.0, 0.4, 0.4]
    q = pts @ T[:3, :3].T + T[:3, 3]
    path = np.stack([600 * q[:, 0] / q[:, 2] + 320, 600 * q[:, 1] / q[:, 2] + 240], axis=1)
    dense = np.concatenate([np.linspace(path[i], path[i + 1], 10) for i in range(19)])
    greedy = sort_thesis(pts)
    assert not (np.allclose(greedy, pts) or np.allclose(greedy, pts[::-1]))
    rng = np.random.default_rng(0)
    got = sort_along_path(pts[rng.permutation(20)], dense, T, 600, 600, 320, 240)
    np.testing.assert_allclose(got, pts)


def test_hsv_segmenter_keeps_the_largest_blob_and_not_the_inside_of_a_loop() -> None:
    import cv2

    from perception.errors import EmptyMaskError
    from perception.segmentation import HSVRange, HSVSegmenter

    rgb = np.full((200, 300, 3), (190, 185, 170), np.uint8)
    cv2.circle(rgb, (150, 100), 60, (255, 100, 170), 6)  # a pink loop, 6 px wide
    cv2.rectangle(rgb, (10, 10), (16, 16), (255, 100, 170), -1)  # a small pink speck
    m = HSVSegmenter().mask(rgb)
    assert m[100, 150] == 0 and m[40, 150] == 255  # loop centre empty, the ring kept
    assert m[13, 13] == 0  # the speck is not the largest contour
    ring = np.zeros((200, 300), np.uint8)
    cv2.circle(ring, (150, 100), 60, 255, 6)
    assert abs(int((m > 0).sum()) - int((ring > 0).sum())) < 0.05 * (ring > 0).sum()
    with pytest.raises(EmptyMaskError, match="HSV range"):
        HSVSegmenter().mask(np.full((50, 50, 3), 128, np.uint8))
    with pytest.raises(InputError, match="hsv.h_low"):
        HSVRange(h_low=200)
    # hue ranges that wrap through 0 (red)
    red = np.full((20, 20, 3), (220, 30, 30), np.uint8)
    assert HSVSegmenter(HSVRange(h_low=170, h_high=10)).mask(red).all()


def test_thesis_chain_on_a_straight_wire_is_the_segment() -> None:
    """The thesis's 3.3 chain (K-means from random data points, Algorithm 1, ends from the
    y/z spread, nearest-neighbour sort, order-19 Bezier, every fifth sample) on a straight
    wire's cloud: collinear control points give a Bezier on the segment, the ends are the
    end clusters' means (half a cluster, L/40, inside the ends) and the nodes run end to end
    in order. A stray clump 10 cm behind takes a centre of its own, which Algorithm 1 removes
    (no neighbour within 3 x the chain spacing), so the curve is unchanged."""
    rng = np.random.default_rng(7)
    a, b = np.array([0.45, 0.25, 0.40]), np.array([0.45, -0.25, 0.45])
    s = np.sort(rng.random(800))
    cloud = a + s[:, None] * (b - a) + rng.normal(0.0, 0.0005, (800, 3))
    length = float(np.linalg.norm(b - a))

    def chain(points: np.ndarray) -> np.ndarray:
        km = kmeans(points, 20, attempts=5, seed=0, init="random")
        c = km.centers[km.counts > 0]
        return sort_thesis(c[inlier_mask(c, auto_max_dist(c))])

    ordered = chain(cloud)
    fit = bezier_nodes(ordered, 20, "thesis", 100)
    u = (b - a) / length
    off_line = np.linalg.norm(np.cross(fit.samples - a, u), axis=1)
    assert off_line.max() < 0.001
    t = (fit.nodes - a) @ u / length  # position along the segment, 0..1
    assert np.all(np.diff(t) > 0) or np.all(np.diff(t) < 0)
    first, last = sorted([t[0], float((fit.samples[-1] - a) @ u / length)])
    assert first == pytest.approx(1 / 40, abs=0.015)
    assert last == pytest.approx(1 - 1 / 40, abs=0.015)
    assert wire_errors(fit.nodes, np.array([a, b])).mean_3d_m < 0.01
    # a clump of panel depth behind the middle of the wire: its own centre, then removed
    clump = np.array([0.55, 0.0, 0.425]) + rng.normal(0.0, 0.003, (12, 3))
    both = np.vstack([cloud, clump])
    km = kmeans(both, 20, attempts=5, seed=0, init="random")
    assert (np.linalg.norm(km.centers - clump.mean(axis=0), axis=1) < 0.01).sum() == 1
    with_clump = bezier_nodes(chain(both), 20, "thesis", 100)
    assert np.linalg.norm(np.cross(with_clump.samples - a, u), axis=1).max() < 0.001
