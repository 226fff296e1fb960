"""Quasi-static wire equilibrium (errata 6): where each candidate comes to rest, without time.

Minimises the potential energy ``Pi(x) = sum_s k_s/2 (|d_s| - l0_s)^2 - F_ext . x`` over the free
nodes, for all K candidates at once. Newton's method on Pi with a positive semi-definite model
Hessian (the exact spring Hessian with the transverse factor of compressed springs clipped at 0)
plus a Levenberg term mu I, and a backtracking Armijo line search per candidate. mu starts at
1e-9 of the largest diagonal entry, shrinks 10x after a full step and grows 10x after a
rejected one, so near the answer the steps are (close to) plain Newton steps.

The start (``warm_start``, default on) is the perceived shape moved along each applied force by
a tent profile (1 at the grasp node, 0 at the ends) of the trial amplitude, 0 to 0.5 L, with the
least potential energy: it skips most large-motion iterations (9.5 -> 5.7 on the example scenes,
11.3 -> 8.6 over 192 random pushes, same rest states to 1e-8 m).

A candidate has converged when the largest net force on a free node is below ``force_tol_N``.
The answer is a local minimum of Pi reached from the initial nodes; the dynamic simulation
(damped, from rest) reaches a local minimum too, and the two agree where the minimum reached
is the same one (tests: nodes within 2 mm).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from models.wire.model import (
    FloatArray,
    SimResult,
    WireModel,
    WireParams,
    check_actions,
    check_nodes,
    residual_forces,
)

#: Trial displacements of the warm start, in units of the wire length L.
_TENT_STEPS = np.array([0.0, 0.05, 0.1, 0.15, 0.2, 0.3, 0.4, 0.5])


def _initial_guess(
    model: WireModel, grasp: NDArray[np.int64], forces_N: FloatArray, ext: FloatArray
) -> FloatArray:
    """Warm start: the perceived nodes moved along each applied force by a tent profile (1 at
    the grasp node, 0 at the fixed ends), by the trial amplitude of least potential energy.
    It skips most of the large-motion iterations; Newton then corrects the shape."""
    k, n = forces_N.shape[0], model.n_nodes
    i = np.arange(n)[None, :]
    gi = grasp[:, None].astype(np.float64)
    tent = np.where(i <= gi, i / gi, (n - 1 - i) / (n - 1 - gi))  # (K, N)
    norm = np.linalg.norm(forces_N, axis=1, keepdims=True)
    unit = np.divide(forces_N, norm, out=np.zeros_like(forces_N), where=norm > 0)
    amp = _TENT_STEPS * model.length_m  # (T,)
    trial = (model.nodes0[None, None] + amp[None, :, None, None]
             * tent[:, None, :, None] * unit[:, None, None, :])  # (K, T, N, 3)
    t = amp.size
    e = model.potential_energy(trial.reshape(k * t, n, 3), np.repeat(ext, t, axis=0))
    best = np.argmin(e.reshape(k, t), axis=1)
    out: FloatArray = trial[np.arange(k), best]
    return out


def equilibrium_batch(
    nodes0: ArrayLike,
    grasp_index: ArrayLike,
    forces_N: ArrayLike,
    params: WireParams | None = None,
    *,
    force_tol_N: float = 1e-6,
    max_newton: int = 200,
    exact_below_N: float = 0.05,
    warm_start: bool = True,
) -> SimResult:
    """Static rest positions (K, N, 3) under gravity and each candidate's applied force.

    ``iterations`` counts Newton iterations; ``at_rest`` means converged to ``force_tol_N``."""
    p = params if params is not None else WireParams()
    model = WireModel.from_nodes(check_nodes(nodes0), p)
    g, f = check_actions(grasp_index, forces_N, model.n_nodes)
    k_all, n = f.shape[0], model.n_nodes
    n3 = 3 * n
    ext = model.external_forces(g, f)
    x = _initial_guess(model, g, f, ext) if warm_start else np.repeat(
        model.nodes0[None], k_all, axis=0
    )
    energy = model.potential_energy(x, ext)
    iterations = np.zeros(k_all, dtype=np.int64)
    converged = np.zeros(k_all, dtype=bool)
    mu = np.full(k_all, np.nan)
    no_descent = np.zeros(k_all, dtype=bool)
    max_step_m = 0.1 * model.length_m
    diag = np.arange(n3)
    for _ in range(max_newton):
        force = model.spring_forces(x) + ext  # -grad Pi, zero on fixed nodes
        fmax = np.sqrt(np.max(np.einsum("knc,knc->kn", force, force)[:, 1:-1], axis=1))
        converged = fmax < force_tol_N
        active = np.flatnonzero(~converged)
        if active.size == 0:
            break
        iterations[active] += 1
        xa = x[active]
        # Exact Hessian once close (quadratic convergence at a strict minimum), clipped (PSD)
        # while far, or when the exact one did not give a descent direction last time.
        exact = (fmax[active] < exact_below_N) & ~no_descent[active]
        hess = model.stiffness(xa, clip_transverse=~exact)
        scale = np.max(hess[:, diag, diag], axis=1)
        mu_a = mu[active]
        mu_a = np.where(np.isnan(mu_a), 1e-3 * scale, mu_a)
        hess[:, diag, diag] += mu_a[:, None]
        # Fixed end nodes are the first and last three coordinates: solve for the rest only.
        rhs = force[active].reshape(active.size, n3, 1)[:, 3:-3]
        flat = np.zeros((active.size, n3))
        flat[:, 3:-3] = np.linalg.solve(hess[:, 3:-3, 3:-3], rhs)[..., 0]
        step = flat.reshape(active.size, n, 3)
        # Cap the largest node move per iteration (slack wires: near-singular first Hessian).
        longest = np.sqrt(np.max(np.einsum("knc,knc->kn", step, step), axis=1))
        step *= np.minimum(1.0, max_step_m / np.maximum(longest, 1e-300))[:, None, None]
        slope = -np.einsum("knc,knc->k", force[active], step)  # directional derivative
        bad = slope >= 0.0
        no_descent[active] = bad
        step[bad] = force[active][bad] / scale[bad, None, None]  # steepest descent instead
        slope[bad] = -np.einsum("knc,knc->k", force[active][bad], step[bad])
        e0 = energy[active]
        t = np.ones(active.size)
        accepted = np.zeros(active.size, dtype=bool)
        x_new = xa.copy()
        e_new = e0.copy()
        for _ls in range(30):
            todo = ~accepted
            if not todo.any():
                break
            trial = xa[todo] + t[todo, None, None] * step[todo]
            e_trial = model.potential_energy(trial, ext[active[todo]])
            # Armijo, with 1e-12 J of slack for round-off in the energy sums near convergence.
            ok = e_trial <= e0[todo] + 1e-4 * t[todo] * slope[todo] + 1e-12
            sel = np.flatnonzero(todo)[ok]
            x_new[sel] = trial[ok]
            e_new[sel] = e_trial[ok]
            accepted[sel] = True
            t[np.flatnonzero(todo)[~ok]] *= 0.5
        full = accepted & (t == 1.0)
        mu_a = np.where(full, 0.1 * mu_a, np.where(accepted, mu_a, 10.0 * mu_a))
        mu[active] = np.maximum(mu_a, 1e-14 * scale)
        x[active] = x_new
        energy[active] = e_new
    return SimResult(
        positions=x,
        iterations=iterations,
        at_rest=converged,
        velocities=np.zeros_like(x),
        residual_force_N=residual_forces(model, x, ext),
    )

