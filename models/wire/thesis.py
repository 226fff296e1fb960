"""The thesis's simulation, Algorithm 2, written literally: the slow reference.

One candidate at a time (``for j = 1..K``), and inside each time step a Python loop over the
nodes that sums the structural (eq 29), bending (eqs 30-32, natural length 2l per errata 3),
gravity and applied forces (eq 34), plus the same viscous damping as the batched model
(``alpha m v`` on each node and a dashpot ``relative_damping_s * k`` along each spring). The
Newmark-beta step (gamma = 1/2, beta = 1/4) is solved implicitly by nonlinear Gauss-Seidel
sweeps over the nodes: each node's residual ``m a1 - F(x1, v1)`` is divided by a scalar bound
of its own diagonal block (mass 4m/dt^2, damping 2/dt (alpha m + beta sum k), stiffness sum k),
which makes the sweeps convergent for short, light wires too. Sweeps stop when the largest
position change is below a tenth of ``solver_tol_m``; the predictor and the rest test are those
of ``simulate_batch``, so the two agree to the solver tolerance accumulated over the steps
(tests: 1e-6 m). This is a reference, not a tool.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from models.wire.model import (
    SimResult,
    WireModel,
    WireParams,
    check_actions,
    check_nodes,
    residual_forces,
)

Vec = list[float]

#: Most Gauss-Seidel sweeps per time step.
SWEEPS = 200


def _node_force(
    i: int, x: list[Vec], v: list[Vec], model: WireModel, fext: list[Vec]
) -> tuple[Vec, Vec]:
    """(spring + external force, damping force) on free node i, eqs 29-34, per spring."""
    p = model.params
    n = model.n_nodes
    l_s = model.rest_length_m
    l_b = p.bending_rest_factor * model.rest_length_m
    f = [fext[i][0], fext[i][1], fext[i][2]]
    c = [0.0, 0.0, 0.0]
    springs = []
    if i - 1 >= 0:
        springs.append((i - 1, p.ks_N_m, l_s))
    if i + 1 <= n - 1:
        springs.append((i + 1, p.ks_N_m, l_s))
    if i - 2 >= 0:
        springs.append((i - 2, p.kb_N_m, l_b))
    if i + 2 <= n - 1:
        springs.append((i + 2, p.kb_N_m, l_b))
    for j, k, rest in springs:
        dx = x[i][0] - x[j][0]
        dy = x[i][1] - x[j][1]
        dz = x[i][2] - x[j][2]
        r = math.sqrt(dx * dx + dy * dy + dz * dz)
        s = k * (rest / r - 1.0)  # eq 29/30: k (l/|Xi - Xj| - 1)(Xi - Xj)
        f[0] += s * dx
        f[1] += s * dy
        f[2] += s * dz
        cd = p.relative_damping_s * k
        c[0] -= cd * (v[i][0] - v[j][0])
        c[1] -= cd * (v[i][1] - v[j][1])
        c[2] -= cd * (v[i][2] - v[j][2])
    mv = model.damping_per_s * model.node_mass_kg
    c[0] -= mv * v[i][0]
    c[1] -= mv * v[i][1]
    c[2] -= mv * v[i][2]
    return f, c


def _simulate_one(model: WireModel, fext: list[Vec]) -> tuple[list[Vec], list[Vec], int, bool]:
    p = model.params
    n, m, dt = model.n_nodes, model.node_mass_kg, p.dt_s
    x = [[float(c) for c in row] for row in model.nodes0]  # 2: initialise the nodes
    v = [[0.0, 0.0, 0.0] for _ in range(n)]
    a = [[0.0, 0.0, 0.0] for _ in range(n)]
    for i in range(1, n - 1):
        f, c = _node_force(i, x, v, model, fext)
        a[i] = [(f[q] + c[q]) / m for q in range(3)]
    a_prev = [row[:] for row in a]
    # Gauss-Seidel scaling per node: mass, damping and an upper bound of the spring stiffness.
    ksum = [0.0] * n
    for s_i, s_j, k in zip(model.spring_i, model.spring_j, model.spring_k, strict=True):
        ksum[int(s_i)] += float(k)
        ksum[int(s_j)] += float(k)
    diag = [
        4.0 * m / (dt * dt)
        + 2.0 / dt * (model.damping_per_s * m + p.relative_damping_s * ksum[i])
        + ksum[i]
        for i in range(n)
    ]
    if max(m * math.sqrt(sum(q * q for q in a[i])) for i in range(1, n - 1)) < p.rest_force_N:
        return x, v, 0, True
    iteration = 0
    while True:  # 4: while Condition
        iteration += 1
        base = [[x[i][q] + dt * v[i][q] for q in range(3)] for i in range(n)]
        x1 = [
            [base[i][q] + 0.25 * dt * dt * (3.0 * a[i][q] - a_prev[i][q]) for q in range(3)]
            for i in range(n)
        ]
        v1 = [[v[i][q] + 2.0 * (x1[i][q] - base[i][q]) / dt for q in range(3)] for i in range(n)]
        for _sweep in range(SWEEPS):  # 5-6: forces, then x and v at t+1
            change = 0.0
            for i in range(1, n - 1):
                f, c = _node_force(i, x1, v1, model, fext)
                for q in range(3):
                    # Residual of node i: m a1 - (forces at the iterate), a1 from Newmark.
                    a1 = 4.0 * (x1[i][q] - base[i][q]) / (dt * dt) - a[i][q]
                    step = (m * a1 - f[q] - c[q]) / diag[i]
                    change = max(change, abs(step))
                    x1[i][q] -= step
                    v1[i][q] = v[i][q] + 2.0 * (x1[i][q] - base[i][q]) / dt
            if change < 0.1 * p.solver_tol_m:
                break
        a_new = [[4.0 * (x1[i][q] - base[i][q]) / (dt * dt) - a[i][q] for q in range(3)]
                 for i in range(n)]
        a_prev, a, x, v = a, a_new, x1, v1
        speed = max(math.sqrt(sum(q * q for q in v[i])) for i in range(1, n - 1))
        net = 0.0
        for i in range(1, n - 1):
            f, _c = _node_force(i, x, v, model, fext)
            net = max(net, math.sqrt(sum(q * q for q in f)))
        if speed < p.rest_speed_m_s and net < p.rest_force_N:  # 7: velocity ~ 0
            return x, v, iteration, True
        if iteration >= p.max_iterations:
            return x, v, iteration, False


def simulate_thesis(
    nodes0: ArrayLike,
    grasp_index: ArrayLike,
    forces_N: ArrayLike,
    params: WireParams | None = None,
) -> SimResult:
    """Algorithm 2: one candidate after another, node by node. Same answer as
    ``simulate_batch``; about two orders of magnitude slower (bench/wire.py)."""
    p = params if params is not None else WireParams()
    model = WireModel.from_nodes(check_nodes(nodes0), p)
    g, f = check_actions(grasp_index, forces_N, model.n_nodes)
    k_all, n = f.shape[0], model.n_nodes
    positions = np.zeros((k_all, n, 3))
    velocities = np.zeros((k_all, n, 3))
    iterations = np.zeros(k_all, dtype=np.int64)
    at_rest = np.zeros(k_all, dtype=bool)
    ext_all = model.external_forces(g, f)
    for j in range(k_all):  # 1: for each candidate
        fext = [[float(c) for c in row] for row in ext_all[j]]  # 3: applied force vector
        x, v, it, rest = _simulate_one(model, fext)
        positions[j] = np.array(x)  # 11: store final node positions
        velocities[j] = np.array(v)
        iterations[j] = it
        at_rest[j] = rest
    return SimResult(
        positions=positions,
        iterations=iterations,
        at_rest=at_rest,
        velocities=velocities,
        residual_force_N=residual_forces(model, positions, ext_all),
    )
