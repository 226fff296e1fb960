"""Batched Newmark-beta wire dynamics: rest, forces, length, energy, batching."""

from __future__ import annotations

import numpy as np
import pytest

from models.errors import InputError
from models.wire.dynamics import WireModel, WireParams, equilibrium_batch, simulate_batch

PARAMS = WireParams()


def sagging_wire(span_m: float = 0.9, sag_m: float = 0.18, n: int = 20) -> np.ndarray:
    """A wire across a panel (x = 0.5), ends at z = 0.6, parabolic sag."""
    s = np.linspace(-span_m / 2, span_m / 2, n)
    z = 0.6 - sag_m * (1 - (2 * s / span_m) ** 2)
    return np.stack([np.full(n, 0.5), s, z], axis=1)


def pushes(force_N: float = 2.0, k: int = 8) -> np.ndarray:
    ang = np.arange(k) * 2 * np.pi / k
    return force_N * np.stack([np.cos(ang), np.zeros(k), np.sin(ang)], axis=1)


@pytest.mark.parametrize(
    "params",
    [PARAMS, WireParams(rest_speed_m_s=5e-4, rest_force_N=1e-4)],
    ids=["default", "strict"],
)
def test_hanging_chain_comes_to_rest_with_zero_net_force(params: WireParams) -> None:
    nodes = sagging_wire(sag_m=0.05)  # not the model's equilibrium: it must move and settle
    r = simulate_batch(nodes, [9], [[0.0, 0.0, 0.0]], params)
    assert r.at_rest[0] and r.iterations[0] < params.max_iterations
    model = WireModel.from_nodes(nodes, params)
    ext = model.external_forces(np.array([9]), np.zeros((1, 3)))
    net = model.spring_forces(r.positions) + ext
    # Every free node: |net force| below the rest tolerance; a node weighs 0.0165 N, so the
    # default 1e-3 N is 6 % and the strict 1e-4 N is 0.6 % of it.
    assert np.max(np.linalg.norm(net[0, 1:-1], axis=1)) <= params.rest_force_N
    assert r.residual_force_N[0] <= params.rest_force_N
    assert np.max(np.linalg.norm(r.velocities[0], axis=1)) < params.rest_speed_m_s
    # Ends fixed, wire sagged further under gravity.
    np.testing.assert_array_equal(r.positions[0, [0, -1]], nodes[[0, -1]])
    assert r.positions[0, 9, 2] < nodes[9, 2] - 0.01
    # Length: springs stretch by the tension over ks; stated tolerance 2 % of L.
    length = np.sum(np.linalg.norm(np.diff(r.positions[0], axis=0), axis=1))
    assert abs(length - model.length_m) / model.length_m < 0.02


def test_energy_never_increases_under_damping_without_applied_force() -> None:
    nodes = sagging_wire(sag_m=0.02)
    r = simulate_batch(nodes, [5], [[0.0, 0.0, 0.0]], PARAMS, history=True)
    assert r.history is not None
    model = WireModel.from_nodes(nodes, PARAMS)
    ext = model.external_forces(np.array([5]), np.zeros((1, 3)))
    x = r.history[:, 0]
    dt = PARAMS.dt_s
    # Newmark average acceleration: v1 = 2 (x1 - x0) / dt - v0, from rest.
    v = np.zeros_like(x)
    for i in range(1, len(x)):
        v[i] = 2.0 * (x[i] - x[i - 1]) / dt - v[i - 1]
    e = np.array(
        [model.mechanical_energy(x[i : i + 1], v[i : i + 1], ext)[0] for i in range(len(x))]
    )
    drop = np.diff(e)
    assert e[-1] < e[0] - 1e-3  # it does lose energy (the wire falls and settles)
    assert np.max(drop) <= 1e-12  # J; never gains beyond round-off


def test_batched_equals_separate_runs() -> None:
    nodes = sagging_wire()
    forces = pushes(k=6)
    grasp = np.array([9, 9, 4, 12, 15, 9])
    batch = simulate_batch(nodes, grasp, forces, PARAMS)
    for k in range(len(forces)):
        one = simulate_batch(nodes, grasp[k : k + 1], forces[k : k + 1], PARAMS)
        np.testing.assert_allclose(batch.positions[k], one.positions[0], atol=1e-9, rtol=0)
        assert batch.iterations[k] == one.iterations[0]
        assert batch.at_rest[k] == one.at_rest[0]


def test_push_moves_the_grasp_node_along_the_force_and_settles() -> None:
    nodes = sagging_wire()
    forces = pushes()
    r = simulate_batch(nodes, np.full(8, 9), forces, PARAMS)
    assert r.at_rest.all()
    disp = r.positions[:, 9] - nodes[9]
    # The grasp node moves with a positive component along its push, by centimetres at 2 N.
    along = np.sum(disp * forces, axis=1) / 2.0
    assert np.all(along > 0.05)
    assert np.all(r.residual_force_N <= PARAMS.rest_force_N)
    # Mirror symmetry of the set-up: pushes +x and -x give mirrored wires.
    np.testing.assert_allclose(r.positions[0, :, 0] - 0.5, -(r.positions[4, :, 0] - 0.5), atol=2e-4)


def test_short_light_wire_stays_stable() -> None:
    # dt^2 k / (4 m) > 1 here: plain fixed-point iteration would diverge; chord Newton must not.
    nodes = sagging_wire(span_m=0.15, sag_m=0.02)
    r = simulate_batch(nodes, np.full(8, 9), pushes(0.5), PARAMS)
    assert np.all(np.isfinite(r.positions))
    assert r.at_rest.all()


@pytest.mark.parametrize(
    ("grasp", "forces", "field"),
    [
        ([0], [[0.0, 0, 1]], "grasp_index"),
        ([19], [[0.0, 0, 1]], "grasp_index"),
        ([3, 4], [[0.0, 0, 1]], "grasp_index"),
        ([3], [[np.nan, 0, 1]], "forces_N"),
        ([3], [[0.0, 1]], "forces_N"),
        ([2.5], [[0.0, 0, 1]], "grasp_index"),
    ],
)
def test_bad_actions_raise(grasp: list[float], forces: list[list[float]], field: str) -> None:
    with pytest.raises(InputError, match=field):
        simulate_batch(sagging_wire(), grasp, forces, PARAMS)


def test_bad_nodes_raise() -> None:
    with pytest.raises(InputError, match="nodes0"):
        simulate_batch(np.zeros((2, 3)), [1], [[0.0, 0, 0]], PARAMS)
    with pytest.raises(InputError, match="damping_per_s"):
        WireParams(damping_per_s=-1.0)


def test_model_parameters_follow_thesis_3_4_1() -> None:
    nodes = sagging_wire()
    model = WireModel.from_nodes(nodes)
    length = float(np.sum(np.linalg.norm(np.diff(nodes, axis=0), axis=1)))
    assert model.length_m == pytest.approx(length, rel=1e-12)
    assert model.rest_length_m == pytest.approx(length / 19, rel=1e-12)
    assert model.node_mass_kg == pytest.approx(0.037 * length / 20, rel=1e-12)
    # 19 structural springs (ks, l) and 18 bending springs (kb, 2l, errata 3).
    assert np.count_nonzero(model.spring_k == 260.0) == 19
    assert np.count_nonzero(model.spring_k == 122.0) == 18
    np.testing.assert_allclose(model.spring_rest[19:], 2 * model.rest_length_m)
    np.testing.assert_array_equal(model.spring_j - model.spring_i, [1] * 19 + [2] * 18)
    # The applied force acts on the grasp node only; gravity on every free node.
    ext = model.external_forces(np.array([7]), np.array([[0.0, 2.0, 0.0]]))
    assert ext[0, 7, 1] == 2.0 and np.count_nonzero(ext[0, :, 1]) == 1
    np.testing.assert_allclose(ext[0, 1:-1, 2], -model.node_mass_kg * 9.81)
    np.testing.assert_array_equal(ext[0, [0, -1]], 0.0)


def test_spring_forces_are_minus_the_energy_gradient() -> None:
    rng = np.random.default_rng(11)
    model = WireModel.from_nodes(sagging_wire())
    x = model.nodes0[None] + rng.normal(0, 0.01, (2, 20, 3))
    zero = np.zeros((2, 20, 3))
    f = model.spring_forces(x)
    h = 1e-7
    for i, c in [(3, 0), (9, 2), (16, 1)]:
        xp, xm = x.copy(), x.copy()
        xp[:, i, c] += h
        xm[:, i, c] -= h
        grad = (model.potential_energy(xp, zero) - model.potential_energy(xm, zero)) / (2 * h)
        np.testing.assert_allclose(f[:, i, c], -grad, rtol=1e-6, atol=1e-8)
        # And the stiffness is minus the force Jacobian (column of dof (i, c)).
        dfd = (model.spring_forces(xp) - model.spring_forces(xm)).reshape(2, -1) / (2 * h)
        np.testing.assert_allclose(model.stiffness(x)[:, :, 3 * i + c], -dfd, atol=1e-4)


def test_violent_push_switches_to_fresh_jacobians_and_still_agrees(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    # 20 N on a 0.1 m wire: the shared chord Jacobian stalls and per-candidate ones are formed.
    import models.wire.dynamics as wd

    calls: list[int] = []
    real = wd._inverse_jacobians

    def counting(*args: object) -> np.ndarray:
        calls.append(1)
        return real(*args)  # type: ignore[arg-type]

    monkeypatch.setattr(wd, "_inverse_jacobians", counting)
    nodes = sagging_wire(span_m=0.1, sag_m=0.05)
    forces = pushes(20.0, k=4)
    grasp = np.full(4, 9)
    r = simulate_batch(nodes, grasp, forces, PARAMS)
    assert len(calls) >= 2  # the shared inverse, then at least one refresh
    assert r.at_rest.all()
    eq = equilibrium_batch(nodes, grasp, forces, PARAMS)
    assert np.max(np.linalg.norm(r.positions - eq.positions, axis=2)) < 2e-3
    # Separate runs may refresh at other steps: equal to the solver tolerance, not bitwise.
    for k in range(4):
        one = simulate_batch(nodes, grasp[k : k + 1], forces[k : k + 1], PARAMS)
        np.testing.assert_allclose(r.positions[k], one.positions[0], atol=1e-6, rtol=0)
