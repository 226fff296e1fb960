"""Wire grasp planner: eqs 44-46, Algorithm 3 vs the errata-14 closed form."""

from __future__ import annotations

import math

import numpy as np
import pytest

from models.errors import InputError
from models.planning.wire_grasp import GraspParams, plan_wire_grasp


def _random_case(rng: np.random.Generator, in_plane: bool) -> tuple[np.ndarray, int, np.ndarray]:
    nodes = np.cumsum(rng.normal(size=(20, 3)) * 0.03, axis=0) + [0.5, 0.0, 0.4]
    i = int(rng.integers(1, 19))
    v = rng.normal(size=3)
    if in_plane:  # the planner's push vectors lie in the N-B plane
        t = nodes[i + 1] - nodes[i - 1]
        t /= np.linalg.norm(t)
        v = v - (v @ t) * t
    return nodes, i, v / np.linalg.norm(v)


def _best_alignment(z: np.ndarray, v: np.ndarray) -> float:
    """max over rotations about z of |y . v|, by brute force on a fine grid."""
    a = np.cross(z, [1.0, 0, 0]) if abs(z[0]) < 0.9 else np.cross(z, [0, 1.0, 0])
    a /= np.linalg.norm(a)
    b = np.cross(z, a)
    th = np.linspace(0, 2 * np.pi, 20001)
    return float(np.max(np.abs(np.outer(np.cos(th), a) @ v + np.outer(np.sin(th), b) @ v)))


@pytest.mark.parametrize("method", ["closed_form", "sweep"])
def test_orientation_properties(method: str) -> None:
    rng = np.random.default_rng(1)
    for k in range(150):
        nodes, i, v = _random_case(rng, in_plane=k % 2 == 0)
        g = plan_wire_grasp(nodes, i, v, method=method)
        R = g.R_world_ee
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
        assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-12)
        tangent = (nodes[i + 1] - nodes[i - 1]) / np.linalg.norm(nodes[i + 1] - nodes[i - 1])
        np.testing.assert_allclose(R[:, 2], tangent, atol=1e-12)  # z_ee // tangent
        assert R[:, 0] @ [1.0, 0.0, 0.0] >= -1e-9  # eq 46
        best = _best_alignment(R[:, 2], v)
        tol = 1e-7 if method == "closed_form" else 1.0 - math.cos(math.radians(0.5))
        assert g.alignment >= best - tol - 1e-7  # eq 45: |y_ee . v| maximal


def test_algorithm3_agrees_with_closed_form_within_half_degree() -> None:
    rng = np.random.default_rng(2)
    for k in range(300):
        nodes, i, v = _random_case(rng, in_plane=k % 3 != 0)
        a = plan_wire_grasp(nodes, i, v, method="closed_form")
        b = plan_wire_grasp(nodes, i, v, method="sweep")
        ang = math.degrees(math.acos(np.clip(a.R_world_ee[:, 1] @ b.R_world_ee[:, 1], -1, 1)))
        assert ang <= 0.5, (k, ang)
        assert b.threshold >= 0.01


def test_thesis_first_hit_stops_within_threshold_band() -> None:
    """The literal Algorithm 3 stops at the first rotation inside the 0.01 band: within
    acos(0.99) = 8.1 deg (plus one step) of the closed form's y_ee line for in-plane pushes."""
    rng = np.random.default_rng(3)
    worst = 0.0
    for _ in range(200):
        nodes, i, v = _random_case(rng, in_plane=True)
        a = plan_wire_grasp(nodes, i, v, method="closed_form")
        c = plan_wire_grasp(nodes, i, v, method="thesis")
        assert c.threshold == pytest.approx(0.01)
        assert 1.0 - c.alignment <= 0.01 + 1e-12
        # near the eq-46 boundary the first hit may be the antiparallel y_ee (also |y.v| ~ 1)
        ang = math.degrees(math.acos(min(abs(a.R_world_ee[:, 1] @ c.R_world_ee[:, 1]), 1.0)))
        worst = max(worst, ang)
    assert worst <= math.degrees(math.acos(0.99)) + 0.5


def test_eq44_frame_on_a_circle() -> None:
    """A circle in the x-y plane: T tangent, N toward the centre, B = +z; no rotation needed when
    v = B already and N . x_world >= 0."""
    th = np.linspace(np.pi / 2, 3 * np.pi / 2, 21)  # left half: centre is at +x of the nodes
    nodes = np.column_stack([0.1 * np.cos(th), 0.1 * np.sin(th), np.zeros_like(th)])
    g = plan_wire_grasp(nodes, 10, [0.0, 0.0, 1.0], method="closed_form")
    np.testing.assert_allclose(g.normal, [1.0, 0.0, 0.0], atol=1e-9)
    np.testing.assert_allclose(g.binormal, [0.0, 0.0, 1.0], atol=1e-9)
    np.testing.assert_allclose(g.R_world_ee, np.column_stack([g.normal, g.binormal, g.tangent]),
                               atol=1e-9)
    assert g.rotation_deg == pytest.approx(0.0, abs=1e-9) or g.rotation_deg == pytest.approx(
        360.0, abs=1e-9)


def test_straight_wire_uses_fallback_normal() -> None:
    nodes = np.column_stack([np.full(20, 0.5), np.linspace(-0.2, 0.2, 20), np.full(20, 0.4)])
    g = plan_wire_grasp(nodes, 10, [0.0, 0.0, 1.0], method="sweep")
    assert g.degenerate_frame
    np.testing.assert_allclose(g.normal, [1.0, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(abs(g.R_world_ee[:, 1] @ [0, 0, 1]), 1.0, atol=1e-4)


def test_poses_approach_along_tool_x_and_move_along_push() -> None:
    rng = np.random.default_rng(4)
    nodes, i, v = _random_case(rng, in_plane=True)
    p = GraspParams(pregrasp_distance_m=0.07, move_distance_m=0.12)
    g = plan_wire_grasp(nodes, i, v, params=p)
    x_tool = g.T_world_grasp[:3, 0]
    np.testing.assert_allclose(g.T_world_grasp[:3, 3], nodes[i])
    np.testing.assert_allclose(g.T_world_grasp[:3, 3] - g.T_world_pregrasp[:3, 3], 0.07 * x_tool,
                               atol=1e-12)
    np.testing.assert_allclose(g.T_world_postgrasp[:3, 3] - nodes[i], 0.12 * v, atol=1e-12)
    for T in (g.T_world_pregrasp, g.T_world_postgrasp):
        np.testing.assert_allclose(T[:3, :3], g.T_world_grasp[:3, :3])
    assert g.gripper.open_width_m == pytest.approx(0.074)  # rig pads: 2 * (0.057 - 0.020)
    assert g.gripper.open_width_m > 2 * 0.0127  # wider than the thickest wire


def test_degenerate_push_along_tangent_maximises_eq46() -> None:
    nodes = np.column_stack([np.full(20, 0.5), np.linspace(-0.2, 0.2, 20),
                             0.4 + 0.05 * np.linspace(-1, 1, 20) ** 2])
    t = nodes[11] - nodes[9]
    g = plan_wire_grasp(nodes, 10, t, method="closed_form")
    assert g.R_world_ee[:, 0] @ [1, 0, 0] == pytest.approx(1.0, abs=1e-9)


def test_bad_inputs_name_the_field() -> None:
    nodes = np.zeros((20, 3))
    nodes[:, 1] = np.linspace(0, 1, 20)
    with pytest.raises(InputError, match="grasp_index"):
        plan_wire_grasp(nodes, 20, [0, 0, 1])
    with pytest.raises(InputError, match="push_vector"):
        plan_wire_grasp(nodes, 3, [0, 0, 0])
    with pytest.raises(InputError, match="method"):
        plan_wire_grasp(nodes, 3, [0, 0, 1], method="rrt")


def test_shallower_and_shorter_pregrasp_variants() -> None:
    from models.planning.wire_grasp import pregrasp_distance, shallower, with_pregrasp_distance

    rng = np.random.default_rng(6)
    nodes, i, v = _random_case(rng, in_plane=True)
    g = plan_wire_grasp(nodes, i, v)
    s = shallower(g, 0.01)
    x = g.approach_world
    np.testing.assert_allclose(s.T_world_grasp[:3, 3], nodes[i] - 0.01 * x, atol=1e-12)
    np.testing.assert_allclose(s.T_world_postgrasp[:3, 3] - s.T_world_grasp[:3, 3],
                               g.T_world_postgrasp[:3, 3] - g.T_world_grasp[:3, 3], atol=1e-12)
    assert s.pinch_offset_m == pytest.approx(0.01)
    assert pregrasp_distance(s) == pytest.approx(pregrasp_distance(g))
    w = with_pregrasp_distance(s, 0.03)
    assert pregrasp_distance(w) == pytest.approx(0.03)
    np.testing.assert_allclose(w.T_world_grasp - w.T_world_pregrasp,
                               np.pad((0.03 * x)[:, None], ((0, 1), (3, 0))), atol=1e-12)
    with pytest.raises(InputError, match="pinch_offset_m"):
        shallower(g, 0.05)
