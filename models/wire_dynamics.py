"""Batched wire dynamics: all K candidate pushes integrated at once as one (K, N, 3) array.

Integrator: average-acceleration Newmark-beta (gamma = 1/2, beta = 1/4, errata 1)

    x1 = x0 + dt v0 + dt^2/4 (a0 + a1),   v1 = v0 + dt/2 (a0 + a1),
    m a1 + C v1 = F_spring(x1) + F_gravity + F_applied

with the damping matrix C of ``WireModel`` (errata 2), solved implicitly every step. With
y = x1 - x0 - dt v0, a1 = 4 y / dt^2 - a0 and v1 = v0 + 2 y / dt, so a step is the nonlinear
equation ``R(y) = A y + C v0 - m a0 - F_ext - F_spring(x0 + dt v0 + y) = 0`` with
``A = 4 m / dt^2 I + 2 C / dt``. It is solved by a chord (modified) Newton method: the Jacobian
``A (x) I3 + H`` (H the analytic spring stiffness) is inverted once at the start and refreshed for
all active candidates whenever an iteration contracts the correction by less than 4x; iterations
stop when the largest Newton correction is below ``solver_tol_m`` (1e-10 m). Why chord Newton:
each iteration is one batched mat-vec, as cheap as a fixed-point iteration, but it converges in
about two iterations per step and stays convergent for short, light wires, where the fixed-point
contraction dt^2 k / (4 m) exceeds 1 (wires shorter than about 0.2 m). The predictor
extrapolates the acceleration linearly from the last two steps.

A candidate stops when every free node's speed is below ``rest_speed_m_s`` and the net spring,
gravity and applied force on it is below ``rest_force_N``, or after ``max_iterations`` steps;
a stopped candidate leaves the active batch and no longer changes. ``simulate_thesis``
(Algorithm 2, literal loops) and ``equilibrium_batch`` (quasi-static) are re-exported here.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from models.wire_equilibrium import equilibrium_batch
from models.wire_model import (
    FloatArray,
    SimResult,
    WireModel,
    WireParams,
    check_actions,
    check_nodes,
    residual_forces,
)
from models.wire_thesis import simulate_thesis

__all__ = [
    "SimResult",
    "WireModel",
    "WireParams",
    "equilibrium_batch",
    "simulate_batch",
    "simulate_thesis",
]


def _max_norm2(u: FloatArray) -> FloatArray:
    """Largest squared norm over the free (interior) nodes, (K,)."""
    inner = u[:, 1:-1]
    out: FloatArray = np.max(np.einsum("knc,knc->kn", inner, inner), axis=1)
    return out


def _system_matrix(model: WireModel) -> FloatArray:
    """A (N, N): dR/dy of the linear part, m 4/dt^2 I + 2/dt C (y = x1 - x0 - dt v0)."""
    dt = model.params.dt_s
    n = model.n_nodes
    out: FloatArray = model.node_mass_kg * 4.0 / dt**2 * np.eye(n) + (2.0 / dt) * (
        model.damping_matrix
    )
    return out


def _inverse_jacobian(model: WireModel, x: FloatArray, a_sys: FloatArray) -> FloatArray:
    """(K, 3N, 3N) inverse of dR/dx1 = A (x) I3 + H(x); rows of fixed nodes zeroed."""
    jac = model.stiffness(x) + np.kron(a_sys, np.eye(3))[None]
    out: FloatArray = np.linalg.inv(jac)
    out[:, ~np.repeat(model.free, 3), :] = 0.0  # fixed nodes never move
    return out


def simulate_batch(
    nodes0: ArrayLike,
    grasp_index: ArrayLike,
    forces_N: ArrayLike,
    params: WireParams | None = None,
    *,
    history: bool = False,
) -> SimResult:
    """Integrate K pushes from rest at ``nodes0`` (N, 3): force ``forces_N[k]`` (K, 3) [N] on
    node ``grasp_index[k]``. Returns the state where each candidate came to rest.

    ``history=True`` also returns every step's positions (steps + 1, K, N, 3); a candidate
    that has stopped keeps its final position in later frames."""
    p = params if params is not None else WireParams()
    model = WireModel.from_nodes(check_nodes(nodes0), p)
    g, f = check_actions(grasp_index, forces_N, model.n_nodes)
    k_all, n = f.shape[0], model.n_nodes
    m, dt = model.node_mass_kg, p.dt_s
    a_sys = _system_matrix(model)
    c_mat = model.damping_matrix
    v_tol2, f_tol2, tol = p.rest_speed_m_s**2, p.rest_force_N**2, p.solver_tol_m

    f_ext_all = model.external_forces(g, f)
    x = np.repeat(model.nodes0[None], k_all, axis=0)
    v = np.zeros_like(x)
    a = (model.spring_forces(x) + f_ext_all) / m
    a_prev = a.copy()
    out_x, out_v = x.copy(), v.copy()
    out_it = np.full(k_all, p.max_iterations, dtype=np.int64)
    out_rest = np.zeros(k_all, dtype=bool)
    hist: list[FloatArray] = [x.copy()] if history else []

    idx = np.arange(k_all)  # candidates still moving
    f_ext = f_ext_all
    jinv = np.repeat(_inverse_jacobian(model, x[:1], a_sys), k_all, axis=0)
    done = _max_norm2(m * a) < f_tol2
    step = 0
    while True:
        if done.any():
            out_x[idx[done]] = x[done]
            out_v[idx[done]] = v[done]
            out_it[idx[done]] = step
            out_rest[idx[done]] = True
            keep = ~done
            idx, x, v, a, a_prev = idx[keep], x[keep], v[keep], a[keep], a_prev[keep]
            f_ext, jinv = f_ext[keep], jinv[keep]
        if idx.size == 0 or step >= p.max_iterations:
            break
        step += 1
        kk = idx.size
        base = x + dt * v  # x1 = base + dt^2/4 (a0 + a1)
        # R(x1) = A y + C v0 - m a0 - F_ext - F(x1), y = x1 - base: that is m a1 + C v1 - F.
        const = np.matmul(c_mat, v) - m * a - f_ext
        # Predictor: a1 extrapolated linearly from the last two accelerations.
        y = (0.25 * dt * dt) * (3.0 * a - a_prev)
        prev_err = np.inf
        for _ in range(p.max_solver_iterations):
            res = np.matmul(a_sys, y) + const - model.spring_forces(base + y)
            delta = np.matmul(jinv, res.reshape(kk, 3 * n, 1)).reshape(kk, n, 3)
            y -= delta
            err = float(np.max(np.abs(delta)))
            if err < tol:
                break
            if err > 0.25 * prev_err:  # chord Newton stalls: refresh the Jacobian
                jinv = _inverse_jacobian(model, base + y, a_sys)
            prev_err = err
        a_prev = a
        a = (4.0 / dt**2) * y - a
        v = v + 0.5 * dt * (a_prev + a)
        x = base + y
        if history:
            frame = out_x.copy()
            frame[idx] = x
            hist.append(frame)
        # Net non-damping force m a1 + C v1 = F_spring + F_ext at the new state.
        done = (_max_norm2(v) < v_tol2) & (_max_norm2(m * a + np.matmul(c_mat, v)) < f_tol2)
    if idx.size:
        out_x[idx] = x
        out_v[idx] = v
    return SimResult(
        positions=out_x,
        iterations=out_it,
        at_rest=out_rest,
        velocities=out_v,
        residual_force_N=residual_forces(model, out_x, f_ext_all),
        history=np.stack(hist) if history else None,
    )
