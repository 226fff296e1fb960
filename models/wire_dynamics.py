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

from collections.abc import Callable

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


def _system_matrix(model: WireModel) -> FloatArray:
    """A (N, N): dR/dy of the linear part, m 4/dt^2 I + 2/dt C (y = x1 - x0 - dt v0)."""
    dt = model.params.dt_s
    n = model.n_nodes
    out: FloatArray = model.node_mass_kg * 4.0 / dt**2 * np.eye(n) + (2.0 / dt) * (
        model.damping_matrix
    )
    return out


def _inverse_jacobians(model: WireModel, x: FloatArray, a3: FloatArray) -> FloatArray:
    """(K, 3N, 3N) inverses of dR/dx1 = A (x) I3 + H(x), transposed for row-vector use
    (``delta = res @ out``); the columns of the fixed nodes are zeroed so they never move."""
    jac = model.stiffness(x) + a3[None]
    out: FloatArray = np.ascontiguousarray(np.linalg.inv(jac).transpose(0, 2, 1))
    out[:, :, ~np.repeat(model.free, 3)] = 0.0
    return out


#: Floor of the contraction-rate estimate used in the convergence test (conservative).
THETA_MIN = 0.05


def _max_sq(u: FloatArray, n: int) -> FloatArray:
    """Largest squared 3-vector norm over the interior nodes of flat states (K, 3N) -> (K,)."""
    inner = u.reshape(u.shape[0], n, 3)[:, 1:-1]
    out: FloatArray = np.max(np.einsum("knc,knc->kn", inner, inner), axis=1)
    return out


def _iterate(
    y: FloatArray,
    err: FloatArray,
    theta: FloatArray,
    eta: FloatArray,
    base: FloatArray,
    const: FloatArray,
    a3: FloatArray,
    jinv: FloatArray | None,
    jinv_shared: FloatArray,
    forces: Callable[[FloatArray], FloatArray],
    model: WireModel,
    tol: float,
    max_iterations: int,
) -> tuple[FloatArray, FloatArray, FloatArray | None]:
    """Further chord-Newton iterations, per candidate, until each one's estimated error is
    below tol; measures the contraction rates and switches to per-candidate Jacobians
    (refreshed at the current iterate) when an iteration contracts by less than 2x."""
    n = model.n_nodes
    todo = eta * err >= tol
    theta = theta.copy()
    for _ in range(max_iterations - 1):
        res = y @ a3 + const - forces(base + y)
        if jinv is None:
            delta = res @ jinv_shared
        else:
            delta = np.matmul(res[:, None, :], jinv)[:, 0, :]
        delta[~todo] = 0.0
        y = y - delta
        new_err = np.max(np.abs(delta), axis=1)
        rate = new_err / np.maximum(err, 1e-300)
        theta = np.where(todo, np.clip(rate, THETA_MIN, 0.9), theta)
        eta_now = theta / (1.0 - theta)
        todo &= (eta_now * new_err >= tol) & (new_err >= 1e-3 * tol)
        if not todo.any():
            break
        if np.any(rate[todo] > 0.5):  # stalling: fresh per-candidate Jacobians
            jinv = _inverse_jacobians(model, (base + y).reshape(-1, n, 3), a3)
            theta[todo] = 0.5
        err = np.where(todo, new_err, err)
    return y, np.clip(theta, THETA_MIN, 0.5), jinv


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
    n3 = 3 * n
    m, dt, tol = model.node_mass_kg, p.dt_s, p.solver_tol_m
    eye3 = np.eye(3)
    # A (x) I3 is symmetric, so y @ a3 applies it to row-vector states.
    a3: FloatArray = np.asarray(np.kron(_system_matrix(model), eye3), dtype=np.float64)
    c3: FloatArray = np.asarray(np.kron(model.damping_matrix, eye3), dtype=np.float64)
    v_tol2, f_tol2 = p.rest_speed_m_s**2, p.rest_force_N**2

    def forces(xf: FloatArray) -> FloatArray:
        out: FloatArray = model.spring_forces(xf.reshape(-1, n, 3)).reshape(-1, n3)
        return out

    f_ext_all = model.external_forces(g, f).reshape(k_all, n3)
    x = np.repeat(model.nodes0.reshape(1, n3), k_all, axis=0)
    v = np.zeros_like(x)
    ma = forces(x) + f_ext_all  # m a: net force, from rest
    ma_prev = ma.copy()
    out_x, out_v = x.copy(), v.copy()
    out_it = np.full(k_all, p.max_iterations, dtype=np.int64)
    out_rest = np.zeros(k_all, dtype=bool)
    hist: list[FloatArray] = [x.copy()] if history else []

    idx = np.arange(k_all)  # candidates still moving
    f_ext = f_ext_all
    # Chord Newton matrix: one shared (3N, 3N) inverse at the start; per-candidate inverses
    # (K, 3N, 3N) from the first time an iteration stalls (short wires, large motions).
    jinv_shared: FloatArray = _inverse_jacobians(model, x[:1].reshape(1, n, 3), a3)[0]
    jinv: FloatArray | None = None
    theta = np.full(k_all, 0.5)  # contraction-rate estimate per candidate, carried over
    eta = (theta / (1.0 - theta))[:, None]
    cvf = -f_ext  # C v - F_ext
    done = _max_sq(ma, n) < f_tol2
    any_done = bool(done.any())
    c_pred = 0.25 * dt * dt / m
    c_acc = 4.0 * m / dt**2
    c_vel = 2.0 / dt
    step = 0
    while True:
        if any_done:
            out_x[idx[done]] = x[done]
            out_v[idx[done]] = v[done]
            out_it[idx[done]] = step
            out_rest[idx[done]] = True
            keep = ~done
            idx, x, v, ma, ma_prev = idx[keep], x[keep], v[keep], ma[keep], ma_prev[keep]
            f_ext, cvf, theta, eta = f_ext[keep], cvf[keep], theta[keep], eta[keep]
            if jinv is not None:
                jinv = jinv[keep]
        if idx.size == 0 or step >= p.max_iterations:
            break
        step += 1
        base = x + dt * v  # x1 = base + dt^2/4 (a0 + a1)
        # R(y) = A y + C v0 - m a0 - F_ext - F(base + y), y = x1 - base (= m a1 + C v1 - F).
        const = cvf - ma
        y = c_pred * (3.0 * ma - ma_prev)  # predictor: a1 extrapolated linearly
        # First chord-Newton iteration for everyone; most steps end here.
        res = y @ a3 + const - forces(base + y)
        delta = res @ jinv_shared if jinv is None else np.matmul(res[:, None, :], jinv)[:, 0, :]
        y -= delta
        # Converged when the estimated remaining error theta/(1-theta)*|delta| < tol (Hairer
        # & Wanner's test for simplified Newton), theta carried per candidate.
        if np.max(np.abs(delta) * eta) >= tol:
            err = np.max(np.abs(delta), axis=1)
            y, theta, jinv = _iterate(y, err, theta, eta[:, 0], base, const, a3, jinv,
                                      jinv_shared, forces, model, tol, p.max_solver_iterations)
            eta = (theta / (1.0 - theta))[:, None]
        ma_prev = ma
        ma = c_acc * y - ma
        v = v + c_vel * y
        x = base + y
        cvf = v @ c3 - f_ext
        if history:
            frame = out_x.copy()
            frame[idx] = x
            hist.append(frame)
        # At rest: every free node slower than rest_speed (a cheap component test first) and
        # the net non-damping force m a1 + C v1 = F_spring + F_ext below rest_force.
        vmax = np.max(np.abs(v), axis=1)
        any_done = bool(vmax.min() < p.rest_speed_m_s)
        if any_done:
            done = (_max_sq(v, n) < v_tol2) & (_max_sq(ma + cvf + f_ext, n) < f_tol2)
            any_done = bool(done.any())
    if idx.size:
        out_x[idx] = x
        out_v[idx] = v
    positions = out_x.reshape(k_all, n, 3)
    return SimResult(
        positions=positions,
        iterations=out_it,
        at_rest=out_rest,
        velocities=out_v.reshape(k_all, n, 3),
        residual_force_N=residual_forces(model, positions, f_ext_all.reshape(k_all, n, 3)),
        history=np.stack(hist).reshape(-1, k_all, n, 3) if history else None,
    )
