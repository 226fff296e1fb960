"""Batched wire dynamics: all K candidate pushes integrated at once as one (K, N, 3) array.

Integrator: average-acceleration Newmark-beta (gamma = 1/2, beta = 1/4, errata 1)

    x1 = x0 + dt v0 + dt^2/4 (a0 + a1),   v1 = v0 + dt/2 (a0 + a1),
    m a1 + C v1 = F_spring(x1) + F_gravity + F_applied

with the damping matrix C of ``WireModel`` (errata 2), solved implicitly every step. With
y = x1 - x0 - dt v0, a1 = 4 y / dt^2 - a0 and v1 = v0 + 2 y / dt, so a step is the nonlinear
equation ``R(y) = A y + C v0 - m a0 - F_ext - F_spring(x0 + dt v0 + y) = 0`` with
``A = 4 m / dt^2 I + 2 C / dt``. It is solved by a chord (simplified) Newton method: the
Jacobian ``A (x) I3 + H`` (H the analytic spring stiffness) is inverted once, at the initial
nodes, and shared by all candidates; if an iteration contracts the correction by less than 2x,
per-candidate Jacobians are computed at the current iterate and used from then on. Iterations
stop when the estimated remaining error ``theta / (1 - theta) * |correction|`` is below
``solver_tol_m`` (10 nm), theta being the measured contraction rate (Hairer & Wanner's test for
simplified Newton; floor 0.05). The predictor extrapolates the acceleration linearly from the
last two steps, so about 1.2 force evaluations are needed per step. Why chord Newton: each
iteration costs one matrix product, like a fixed-point iteration, but contracts ~20x per
iteration and stays convergent for short, light wires: the plain fixed-point contraction,
dt^2/4 * 4(ks + kb)/m + dt/2 (alpha + 4 beta (ks + kb)/m), is about 0.62 / (L / 1 m) and
exceeds 1 for wires shorter than about 0.6 m.

States are stored dof-major, (3N, K) with one column per candidate, so every operator (spring
vectors, force scatter, A, C, the inverse Jacobian) is one 2-D matrix product for all K.

A candidate stops when every free node's speed is below ``rest_speed_m_s`` and the net spring,
gravity and applied force on it is below ``rest_force_N``, or after ``max_iterations`` steps;
a stopped candidate leaves the active batch and no longer changes. ``simulate_thesis``
(Algorithm 2, literal loops) and ``equilibrium_batch`` (quasi-static) are re-exported here.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from models.wire.equilibrium import equilibrium_batch
from models.wire.model import (
    FloatArray,
    SimResult,
    WireModel,
    WireParams,
    check_actions,
    check_nodes,
    residual_forces,
)
from models.wire.thesis import simulate_thesis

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


def _inverse_jacobians(model: WireModel, x_kn3: FloatArray, a3: FloatArray) -> FloatArray:
    """(K, 3N, 3N) inverses of dR/dx1 = A (x) I3 + H(x) at states (K, N, 3); the rows of the
    fixed nodes are zeroed so they never move."""
    jac = model.stiffness(x_kn3) + a3[None]
    out: FloatArray = np.asarray(np.linalg.inv(jac), dtype=np.float64)
    out[:, ~np.repeat(model.free, 3), :] = 0.0
    return out


#: Floor of the contraction-rate estimate used in the convergence test (conservative).
THETA_MIN = 0.05


class _Chain:
    """The model's operators for states stored dof-major: (3N, K), row 3n + c holds
    coordinate c of node n for every candidate (one column per candidate). Every operator is
    then a single 2-D matrix product whatever K is."""

    def __init__(self, model: WireModel) -> None:
        n = model.n_nodes
        self.n = n
        self.incidence = model.incidence  # (S, N)
        self.scatter = model.scatter  # (N, S)
        self.k = model.spring_k[:, None]
        self.kl = model.spring_kl[:, None]
        eye3 = np.eye(3)
        self.a3: FloatArray = np.asarray(np.kron(_system_matrix(model), eye3), dtype=np.float64)
        self.c3: FloatArray = np.asarray(np.kron(model.damping_matrix, eye3), dtype=np.float64)

    def forces(self, x: FloatArray) -> FloatArray:
        kk = x.shape[1]
        d = (self.incidence @ x.reshape(self.n, 3 * kk)).reshape(-1, 3, kk)
        t = self.k - self.kl / np.sqrt(np.einsum("sck,sck->sk", d, d))
        d *= t[:, None, :]
        out: FloatArray = (self.scatter @ d.reshape(-1, 3 * kk)).reshape(3 * self.n, kk)
        return out

    def max_sq(self, u: FloatArray) -> FloatArray:
        """Largest squared 3-vector norm over the interior nodes, (K,)."""
        inner = u.reshape(self.n, 3, -1)[1:-1]
        out: FloatArray = np.max(np.einsum("nck,nck->nk", inner, inner), axis=0)
        return out

    @staticmethod
    def to_kn3(u: FloatArray, n: int) -> FloatArray:
        out: FloatArray = u.reshape(n, 3, -1).transpose(2, 0, 1)
        return out


def _apply(jinv: FloatArray, res: FloatArray) -> FloatArray:
    """delta = J^-1 res, with one shared (3N, 3N) inverse or per-candidate (K, 3N, 3N) ones."""
    if jinv.ndim == 2:
        out: FloatArray = jinv @ res
    else:
        out = np.einsum("kij,jk->ik", jinv, res)
    return out


def _iterate(
    chain: _Chain,
    model: WireModel,
    y: FloatArray,
    delta: FloatArray,
    theta: FloatArray,
    base: FloatArray,
    const: FloatArray,
    jinv: FloatArray,
    tol: float,
    max_iterations: int,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Further chord-Newton iterations, per candidate, until each one's estimated error is
    below tol; measures the contraction rates and switches to per-candidate Jacobians
    (refreshed at the current iterate) when an iteration contracts by less than 2x."""
    err = np.max(np.abs(delta), axis=0)
    todo = (theta / (1.0 - theta)) * err >= tol
    theta = theta.copy()
    for _ in range(max_iterations - 1):
        res = chain.a3 @ y + const - chain.forces(base + y)
        delta = _apply(jinv, res)
        delta[:, ~todo] = 0.0
        y = y - delta
        new_err = np.max(np.abs(delta), axis=0)
        rate = new_err / np.maximum(err, 1e-300)
        theta = np.where(todo, np.clip(rate, THETA_MIN, 0.9), theta)
        todo &= ((theta / (1.0 - theta)) * new_err >= tol) & (new_err >= 1e-3 * tol)
        if not todo.any():
            break
        if np.any(rate[todo] > 0.5):  # stalling: fresh per-candidate Jacobians
            jinv = _inverse_jacobians(model, chain.to_kn3(base + y, chain.n), chain.a3)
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
    m, dt, tol = model.node_mass_kg, p.dt_s, p.solver_tol_m
    chain = _Chain(model)
    v_tol2, f_tol2 = p.rest_speed_m_s**2, p.rest_force_N**2

    # States are dof-major (3N, K): one column per candidate.
    f_ext_kn3 = model.external_forces(g, f)
    f_ext_all = np.ascontiguousarray(f_ext_kn3.reshape(k_all, 3 * n).T)
    x = np.repeat(model.nodes0.reshape(3 * n, 1), k_all, axis=1)
    v = np.zeros_like(x)
    ma = chain.forces(x) + f_ext_all  # m a: net force, from rest
    ma_prev = ma.copy()
    out_x, out_v = x.copy(), v.copy()
    out_it = np.full(k_all, p.max_iterations, dtype=np.int64)
    out_rest = np.zeros(k_all, dtype=bool)
    hist: list[FloatArray] = [x.copy()] if history else []

    idx = np.arange(k_all)  # candidates still moving
    f_ext = f_ext_all
    # Chord Newton matrix: one shared (3N, 3N) inverse at the start; per-candidate inverses
    # (K, 3N, 3N) from the first time an iteration stalls (short wires, large motions).
    jinv: FloatArray = _inverse_jacobians(model, model.nodes0[None], chain.a3)[0]
    theta = np.full(k_all, 0.5)  # contraction-rate estimate per candidate, carried over
    eta = theta / (1.0 - theta)
    cvf = -f_ext  # C v - F_ext
    done = chain.max_sq(ma) < f_tol2
    any_done = bool(done.any())
    c_pred = 0.25 * dt * dt / m
    c_acc = 4.0 * m / dt**2
    c_vel = 2.0 / dt
    step = 0
    while True:
        if any_done:
            out_x[:, idx[done]] = x[:, done]
            out_v[:, idx[done]] = v[:, done]
            out_it[idx[done]] = step
            out_rest[idx[done]] = True
            keep = ~done
            idx, x, v = idx[keep], x[:, keep], v[:, keep]
            ma, ma_prev = ma[:, keep], ma_prev[:, keep]
            f_ext, cvf, theta, eta = f_ext[:, keep], cvf[:, keep], theta[keep], eta[keep]
            if jinv.ndim == 3:
                jinv = jinv[keep]
        if idx.size == 0 or step >= p.max_iterations:
            break
        step += 1
        base = x + dt * v  # x1 = base + dt^2/4 (a0 + a1)
        # R(y) = A y + C v0 - m a0 - F_ext - F(base + y), y = x1 - base (= m a1 + C v1 - F).
        const = cvf - ma
        y = c_pred * (3.0 * ma - ma_prev)  # predictor: a1 extrapolated linearly
        # First chord-Newton iteration for everyone; most steps end here.
        res = chain.a3 @ y + const - chain.forces(base + y)
        delta = _apply(jinv, res)
        y -= delta
        # Converged when the estimated remaining error theta/(1-theta)*|delta| < tol (Hairer
        # & Wanner's test for simplified Newton), theta carried per candidate.
        if np.max(np.abs(delta) * eta) >= tol:
            y, theta, jinv = _iterate(chain, model, y, delta, theta, base, const, jinv, tol,
                                      p.max_solver_iterations)
            eta = theta / (1.0 - theta)
        ma_prev = ma
        ma = c_acc * y - ma
        v = v + c_vel * y
        x = base + y
        cvf = chain.c3 @ v - f_ext
        if history:
            frame = out_x.copy()
            frame[:, idx] = x
            hist.append(frame)
        # At rest: every free node slower than rest_speed (a cheap component test first) and
        # the net non-damping force m a1 + C v1 = F_spring + F_ext below rest_force.
        any_done = bool(np.max(np.abs(v), axis=0).min() < p.rest_speed_m_s)
        if any_done:
            done = (chain.max_sq(v) < v_tol2) & (chain.max_sq(ma + cvf + f_ext) < f_tol2)
            any_done = bool(done.any())
    if idx.size:
        out_x[:, idx] = x
        out_v[:, idx] = v
    positions = np.ascontiguousarray(chain.to_kn3(out_x, n))
    return SimResult(
        positions=positions,
        iterations=out_it,
        at_rest=out_rest,
        velocities=np.ascontiguousarray(chain.to_kn3(out_v, n)),
        residual_force_N=residual_forces(model, positions, f_ext_kn3),
        history=(np.stack([chain.to_kn3(h, n) for h in hist]) if history else None),
    )
