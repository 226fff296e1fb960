"""Completing a wire estimate hidden in part by the arm holding it."""

from __future__ import annotations

import numpy as np

from skills.wire_completion import complete, resample


def line(a, b, n=20):  # noqa: ANN001, ANN201
    return np.linspace(np.asarray(a, float), np.asarray(b, float), n)


A, B = np.array([0.45, 0.0, 0.6]), np.array([0.45, 0.0, 0.2])


def test_a_whole_estimate_is_kept_and_oriented_from_anchor_a():
    nodes = line(B, A)  # seen bottom to top
    out = complete(nodes, (A, B), None)
    assert out is not None and not out.completed
    assert np.allclose(out.nodes[0], A) and np.allclose(out.nodes[-1], B)


def test_the_hidden_half_runs_through_the_gripper_to_the_far_anchor():
    grip = np.array([0.40, -0.10, 0.40])
    seen = line(A, [0.42, -0.05, 0.45], 20)  # from anchor A down to near the gripper
    out = complete(seen, (A, B), grip)
    assert out is not None and out.completed and out.nodes.shape == (20, 3)
    assert np.allclose(out.nodes[0], A) and np.allclose(out.nodes[-1], B)
    # the gripper point lies on the completed polyline (within the resampling chord)
    d = np.linalg.norm(out.nodes - grip, axis=1).min()
    seg = np.linalg.norm(np.diff(out.nodes, axis=0), axis=1)
    assert d <= seg.max() / 2 + 1e-9
    # equal spacing by arc length: every chord equal but where one spans a corner
    assert np.sum(~np.isclose(seg, np.median(seg), rtol=1e-6)) <= 2


def test_an_estimate_at_neither_anchor_is_unusable():
    assert complete(line([0.4, 0.1, 0.5], [0.4, 0.1, 0.3]), (A, B), None) is None


def test_resample_keeps_the_ends_and_the_length():
    pts = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0]], float)
    out = resample(pts, 21)
    assert np.allclose(out[0], pts[0]) and np.allclose(out[-1], pts[-1])
    assert abs(np.linalg.norm(np.diff(out, axis=0), axis=1).sum() - 2.0) < 1e-9
