"""The literal Algorithm 2 reference and the quasi-static solver against the batched dynamics."""

from __future__ import annotations

import numpy as np
import pytest

from models.wire.dynamics import (
    WireModel,
    WireParams,
    equilibrium_batch,
    simulate_batch,
    simulate_thesis,
)


def sagging_wire(span_m: float = 0.9, sag_m: float = 0.18, n: int = 20) -> np.ndarray:
    s = np.linspace(-span_m / 2, span_m / 2, n)
    z = 0.6 - sag_m * (1 - (2 * s / span_m) ** 2)
    return np.stack([np.full(n, 0.5), s, z], axis=1)


def pushes(force_N: float = 2.0, k: int = 8) -> np.ndarray:
    ang = np.arange(k) * 2 * np.pi / k
    return force_N * np.stack([np.cos(ang), np.zeros(k), np.sin(ang)], axis=1)


def test_thesis_reference_equals_batched_to_rest() -> None:
    nodes = sagging_wire()
    forces = pushes()[[0, 6]]
    ref = simulate_thesis(nodes, [9, 9], forces)
    bat = simulate_batch(nodes, [9, 9], forces)
    assert ref.at_rest.all() and bat.at_rest.all()
    np.testing.assert_array_equal(ref.iterations, bat.iterations)
    # Both solve every implicit step to ~10 nm; differences accumulate to ~1e-7 m.
    np.testing.assert_allclose(ref.positions, bat.positions, atol=1e-6, rtol=0)


def test_thesis_reference_equals_batched_mid_flight() -> None:
    # Stopped after 60 steps, while still moving fast: compares the transient, not just rest.
    params = WireParams(max_iterations=60)
    nodes = sagging_wire(span_m=0.7, sag_m=0.1)
    forces = pushes(1.0, k=3)
    grasp = np.array([5, 9, 14])
    ref = simulate_thesis(nodes, grasp, forces, params)
    bat = simulate_batch(nodes, grasp, forces, params)
    assert not ref.at_rest.any()
    # Each step is solved to ~10 nm by both (different iterations): 1e-6 m after 60 steps.
    np.testing.assert_allclose(ref.positions, bat.positions, atol=1e-6, rtol=0)
    # v1 = v0 + 2 y / dt turns a 10 nm step error into 2e-5 m/s.
    np.testing.assert_allclose(ref.velocities, bat.velocities, atol=1e-4, rtol=0)


@pytest.mark.parametrize(("span_m", "sag_m"), [(0.9, 0.18), (0.4, 0.1), (1.2, 0.3)])
def test_equilibrium_matches_dynamic_rest_within_2mm(span_m: float, sag_m: float) -> None:
    nodes = sagging_wire(span_m, sag_m)
    forces = np.concatenate([pushes(), np.zeros((1, 3))])
    grasp = np.full(9, 9)
    eq = equilibrium_batch(nodes, grasp, forces)
    dyn = simulate_batch(nodes, grasp, forces)
    assert eq.at_rest.all()
    # The long slack wire swings slowly: two of its pushes are still creeping (< 2 mm/s) at
    # the 1000-step cap; the comparison holds for them too.
    assert dyn.at_rest.sum() >= 7
    assert np.all(eq.residual_force_N < 1e-6)
    gap = np.linalg.norm(eq.positions - dyn.positions, axis=2)
    assert gap.max() < 2e-3


def test_equilibrium_is_a_force_balance() -> None:
    nodes = sagging_wire()
    forces = pushes(k=4)
    eq = equilibrium_batch(nodes, np.array([4, 9, 12, 15]), forces)
    model = WireModel.from_nodes(nodes)
    ext = model.external_forces(np.array([4, 9, 12, 15]), forces)
    net = model.spring_forces(eq.positions) + ext
    assert np.max(np.abs(net[:, 1:-1])) < 1e-6
    # The applied force is carried to the two fixed ends: reactions balance it and gravity.
    reaction = -(
        np.matmul(-model.incidence.T, _tension(model, eq.positions))[:, [0, -1]].sum(axis=1)
    )
    weight = model.node_mass_kg * 9.81 * (model.n_nodes - 2)
    expected = forces + np.array([0.0, 0.0, -weight])
    # Sum over 18 free nodes of residuals below 1e-6 N each.
    np.testing.assert_allclose(-reaction, expected, atol=2e-5)


def _tension(model: WireModel, x: np.ndarray) -> np.ndarray:
    d = np.matmul(model.incidence, x)
    r = np.linalg.norm(d, axis=2, keepdims=True)
    return model.spring_k[:, None] * (1 - model.spring_rest[:, None] / r) * d


def test_thesis_bending_rest_length_option_changes_the_answer() -> None:
    # Errata 3: bending springs of natural length l (eq 30 as printed) pull the wire into a
    # different shape from 2l; the option exists so the two can be compared.
    nodes = sagging_wire()
    a = equilibrium_batch(nodes, [9], [[0.0, 0.0, 0.0]])
    b = equilibrium_batch(nodes, [9], [[0.0, 0.0, 0.0]], WireParams(bending_rest_factor=1.0))
    assert np.max(np.linalg.norm(a.positions - b.positions, axis=2)) > 0.01


def test_equilibrium_warm_start_reaches_the_same_rest_in_fewer_iterations() -> None:
    nodes = sagging_wire(0.5, 0.1)
    forces = pushes(k=16)
    grasp = np.full(16, 7)
    warm = equilibrium_batch(nodes, grasp, forces)
    cold = equilibrium_batch(nodes, grasp, forces, warm_start=False)
    assert warm.at_rest.all() and cold.at_rest.all()
    np.testing.assert_allclose(warm.positions, cold.positions, atol=1e-6, rtol=0)
    assert warm.iterations.sum() < cold.iterations.sum()


def test_thesis_reference_converges_on_a_short_wire() -> None:
    # L = 0.32 m: plain fixed-point iteration would diverge (contraction ~0.62 / L > 1); the
    # reference's scaled Gauss-Seidel sweeps and the batched chord Newton both converge.
    nodes = sagging_wire(span_m=0.3, sag_m=0.05)
    forces = pushes(k=4)[[0, 3]]
    ref = simulate_thesis(nodes, [9, 9], forces)
    bat = simulate_batch(nodes, [9, 9], forces)
    assert ref.at_rest.all() and bat.at_rest.all()
    np.testing.assert_allclose(ref.positions, bat.positions, atol=1e-6, rtol=0)
