"""The planner's mass-spring wire model (thesis 3.4.1): parameters, springs, forces, energy.

N nodes; structural springs (i, i+1) of stiffness ks and natural length l, bending springs
(i, i+2) of stiffness kb and natural length 2l (errata 3; the thesis's eq 30 prints l, kept as
``bending_rest_factor=1.0``); gravity along -z; node mass M / N with M = mass_per_length * L,
L the sum of the node distances and l = L / (N - 1). Nodes 0 and N-1 are fixed. Leading springs
are left out, as in the thesis (errata 4).

All candidate states are batched as (K, N, 3) arrays. Forces are computed with one incidence
matrix D (S, N) over all S = 2N - 3 springs: ``d = D x`` are the spring vectors and
``F = -D^T (k (1 - l0/|d|) d)`` the spring forces (rows of the fixed nodes zeroed).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from models.errors import InputError
from models.wire.linalg import assemble_blocks

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
BoolArray = NDArray[np.bool_]


def _is_real(value: object) -> bool:
    """A finite real number (bool excluded)."""
    return (
        isinstance(value, int | float | np.integer | np.floating)
        and not isinstance(value, bool)
        and bool(np.isfinite(value))
    )


#: Automatic viscous damping rate for a 1 m wire [1/s] (scaled by (L / 1 m)^-1/2).
DAMPING_REF_PER_S = 30.0


@dataclass(frozen=True)
class WireParams:
    """Model and integrator parameters (SI). See docs/wire-model.md for the choices."""

    ks_N_m: float = 260.0
    kb_N_m: float = 122.0
    mass_per_length_kg_m: float = 0.037
    #: Viscous damping rate alpha [1/s]: force -alpha * m * v on every node (errata 2).
    #: None: 30 / sqrt(L / 1 m), near-critical for the slowest mode of a wire pushed with 2 N
    #: (its swing about the end-to-end axis, omega ~ sqrt(3 F / (M R)) ~ L^-1/2).
    damping_per_s: float | None = None
    #: Dashpot along every spring, c = this * k [s]: relative-velocity (Rayleigh stiffness)
    #: damping that removes the high-frequency ringing Newmark-beta itself never damps.
    relative_damping_s: float = 1e-3
    g_m_s2: float = 9.81
    dt_s: float = 1e-3
    max_iterations: int = 1000
    #: At rest when every free node's speed is below this and ...
    rest_speed_m_s: float = 2e-3
    #: ... the net spring + gravity + applied force on every free node is below this.
    rest_force_N: float = 1e-3
    #: Implicit-step convergence: Newton correction below this [m] on every coordinate.
    solver_tol_m: float = 1e-8
    max_solver_iterations: int = 50
    #: Natural length of bending springs in units of l: 2 (errata 3) or 1 (thesis eq 30).
    bending_rest_factor: float = 2.0

    def __post_init__(self) -> None:
        for name in ("ks_N_m", "kb_N_m", "mass_per_length_kg_m", "dt_s", "rest_speed_m_s",
                     "rest_force_N", "solver_tol_m", "bending_rest_factor"):
            value = getattr(self, name)
            if not (_is_real(value) and value > 0):
                raise InputError(name, value, "a finite number > 0")
        for name in ("damping_per_s", "relative_damping_s", "g_m_s2"):
            value = getattr(self, name)
            if name == "damping_per_s" and value is None:
                continue
            if not (_is_real(value) and value >= 0):
                raise InputError(name, value, "a finite number >= 0")
        for name in ("max_iterations", "max_solver_iterations"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 1:
                raise InputError(name, value, "an integer >= 1")


@dataclass(frozen=True, eq=False)
class WireModel:
    """A wire built from its nodes: natural lengths, masses and the spring table."""

    nodes0: FloatArray  # (N, 3) [m]
    length_m: float  # L, sum of node distances
    rest_length_m: float  # l = L / (N - 1)
    node_mass_kg: float  # M / N
    damping_per_s: float  # the viscous damping rate alpha in use [1/s]
    params: WireParams
    spring_i: IntArray = field(repr=False)  # (S,)
    spring_j: IntArray = field(repr=False)
    spring_k: FloatArray = field(repr=False)  # (S,) [N/m]
    spring_rest: FloatArray = field(repr=False)  # (S,) [m]
    spring_kl: FloatArray = field(repr=False)  # k * l0 (S,) [N]
    incidence: FloatArray = field(repr=False)  # D (S, N)
    scatter: FloatArray = field(repr=False)  # -D^T with fixed-node rows zeroed (N, S)
    free: BoolArray = field(repr=False)  # (N,)
    damping_matrix: FloatArray = field(repr=False)  # C (N, N): damping force -C v per coordinate

    @property
    def n_nodes(self) -> int:
        return int(self.nodes0.shape[0])

    @classmethod
    def from_nodes(cls, nodes: ArrayLike, params: WireParams | None = None) -> WireModel:
        p = params if params is not None else WireParams()
        x = check_nodes(nodes)
        n = x.shape[0]
        length = float(np.sum(np.linalg.norm(np.diff(x, axis=0), axis=1)))
        rest = length / (n - 1)
        si = np.concatenate([np.arange(n - 1), np.arange(n - 2)]).astype(np.int64)
        sj = np.concatenate([np.arange(1, n), np.arange(2, n)]).astype(np.int64)
        sk = np.concatenate([np.full(n - 1, p.ks_N_m), np.full(n - 2, p.kb_N_m)])
        sr = np.concatenate([np.full(n - 1, rest), np.full(n - 2, p.bending_rest_factor * rest)])
        d = np.zeros((si.size, n))
        d[np.arange(si.size), si] = -1.0
        d[np.arange(si.size), sj] = 1.0
        free = np.ones(n, dtype=bool)
        free[[0, n - 1]] = False
        scatter = -d.T * free[:, None]
        mass = p.mass_per_length_kg_m * length / n
        alpha = (
            p.damping_per_s if p.damping_per_s is not None
            else DAMPING_REF_PER_S / float(np.sqrt(length))
        )
        damping = p.relative_damping_s * (d.T * sk) @ d + alpha * mass * np.eye(n)
        damping = damping * free[:, None] * free[None, :]
        x.setflags(write=False)
        return cls(
            nodes0=x, length_m=length, rest_length_m=rest,
            node_mass_kg=mass, damping_per_s=float(alpha), params=p,
            spring_i=si, spring_j=sj, spring_k=sk, spring_rest=sr, spring_kl=sk * sr,
            incidence=d, scatter=np.ascontiguousarray(scatter), free=free,
            damping_matrix=damping,
        )

    def external_forces(self, grasp_index: IntArray, forces_N: FloatArray) -> FloatArray:
        """Gravity on every free node plus the applied force on the grasp node: (K, N, 3)."""
        k = grasp_index.shape[0]
        f = np.zeros((k, self.n_nodes, 3))
        f[:, self.free, 2] = -self.node_mass_kg * self.params.g_m_s2
        f[np.arange(k), grasp_index] += forces_N
        return f

    def spring_forces(self, x: FloatArray) -> FloatArray:
        """Spring forces on every node (K, N, 3); zero on the fixed end nodes."""
        d = np.matmul(self.incidence, x)
        r = np.sqrt(np.einsum("ksc,ksc->ks", d, d))
        t = self.spring_k - self.spring_kl / r
        out: FloatArray = np.matmul(self.scatter, t[..., None] * d)
        return out

    def stiffness(self, x: FloatArray, clip_transverse: bool | BoolArray = False) -> FloatArray:
        """H = -dF/dx (K, 3N, 3N) of the spring forces, fixed-node rows and columns zeroed.

        Per spring ``H_s = k ((1 - l0/r)(I - u u^T) + u u^T)``. ``clip_transverse`` clips the
        transverse factor (1 - l0/r) at 0 (compressed springs), which makes H positive
        semi-definite (a Gauss-Newton-like model Hessian for the equilibrium solver); a (K,)
        bool array chooses per candidate."""
        kk, n = x.shape[0], self.n_nodes
        d = np.matmul(self.incidence, x)
        r = np.sqrt(np.einsum("ksc,ksc->ks", d, d))
        u = d / r[..., None]
        trans = self.spring_k * (1.0 - self.spring_rest / r)
        clip = np.broadcast_to(np.asarray(clip_transverse, dtype=bool), (kk,))
        if clip.any():
            trans = np.where(clip[:, None], np.maximum(trans, 0.0), trans)
        uu = u[..., :, None] * u[..., None, :]
        hs = (self.spring_k - trans)[..., None, None] * uu
        hs[..., [0, 1, 2], [0, 1, 2]] += trans[..., None]
        return assemble_blocks(hs[:, : n - 1], hs[:, n - 1 :], self.free)

    def potential_energy(self, x: FloatArray, external_N: FloatArray) -> FloatArray:
        """Spring energy minus the work of the (constant) external forces: (K,) [J]."""
        d = np.matmul(self.incidence, x)
        r = np.linalg.norm(d, axis=2)
        springs = 0.5 * np.sum(self.spring_k * (r - self.spring_rest) ** 2, axis=1)
        work = np.einsum("knc,knc->k", external_N, x - self.nodes0)
        out: FloatArray = springs - work
        return out

    def mechanical_energy(self, x: FloatArray, v: FloatArray, external_N: FloatArray) -> FloatArray:
        """Kinetic + spring + gravity (+ applied-force) potential energy: (K,) [J]."""
        vf = v[:, self.free]
        kinetic = 0.5 * self.node_mass_kg * np.einsum("knc,knc->k", vf, vf)
        out: FloatArray = kinetic + self.potential_energy(x, external_N)
        return out


@dataclass(frozen=True, eq=False)
class SimResult:
    """Final states of K candidates. ``iterations`` are time steps (or, for the equilibrium
    solver, Newton iterations); ``at_rest`` says the rest test (or convergence) was met."""

    positions: FloatArray  # (K, N, 3) [m]
    iterations: IntArray  # (K,)
    at_rest: BoolArray  # (K,)
    velocities: FloatArray  # (K, N, 3) [m/s]
    residual_force_N: FloatArray  # (K,) max |spring + gravity + applied| over free nodes
    history: FloatArray | None = None  # (steps + 1, K, N, 3) when asked for


def residual_forces(model: WireModel, x: FloatArray, external_N: FloatArray) -> FloatArray:
    """Max norm over free nodes of the net non-damping force, (K,) [N]."""
    f = model.spring_forces(x) + external_N
    out: FloatArray = np.sqrt(np.max(np.einsum("knc,knc->kn", f, f)[:, model.free], axis=1))
    return out


def check_nodes(nodes: ArrayLike, field_name: str = "nodes0") -> FloatArray:
    x = np.array(nodes, dtype=np.float64, copy=True)
    if x.ndim != 2 or x.shape[0] < 3 or x.shape[1] != 3:
        raise InputError(
            field_name, f"array of shape {x.shape}", "an array of shape (N, 3), N >= 3"
        )
    if not np.all(np.isfinite(x)):
        raise InputError(field_name, "non-finite values", "finite coordinates [m]")
    seg = np.linalg.norm(np.diff(x, axis=0), axis=1)
    if np.any(seg <= 1e-9):
        raise InputError(field_name, "coincident consecutive nodes", "distinct consecutive nodes")
    return x


def check_actions(
    grasp_index: ArrayLike, forces_N: ArrayLike, n_nodes: int
) -> tuple[IntArray, FloatArray]:
    """Validate and broadcast grasp indices (K,) and forces (K, 3)."""
    f = np.asarray(forces_N, dtype=np.float64)
    if f.ndim == 1:
        f = f.reshape(1, -1)
    if f.ndim != 2 or f.shape[1] != 3 or f.shape[0] < 1:
        raise InputError("forces_N", f"array of shape {f.shape}", "an array of shape (K, 3)")
    if not np.all(np.isfinite(f)):
        raise InputError("forces_N", "non-finite values", "finite forces [N]")
    g_raw = np.asarray(grasp_index)
    if g_raw.dtype.kind not in "iu" or g_raw.ndim > 1:
        raise InputError("grasp_index", g_raw.tolist(), "an int or a (K,) integer array")
    g = np.broadcast_to(g_raw.astype(np.int64), (f.shape[0],)).copy() if g_raw.ndim == 0 else (
        g_raw.astype(np.int64)
    )
    if g.shape != (f.shape[0],):
        raise InputError("grasp_index", g.tolist(), f"{f.shape[0]} indices, one per force")
    if np.any(g < 1) or np.any(g > n_nodes - 2):
        raise InputError("grasp_index", g.tolist(), f"free node indices 1..{n_nodes - 2}")
    return g, f
