"""wire_move: how far and which way the wire arm moves the grasp node for a chosen candidate, and
what the wire looks like after a move as made.

The planner's candidate says where the grasp node comes to rest under its push
(`Candidate.final_nodes`). The move the arm makes is that displacement cut to the mission's
limits (`capped_move`: toward the panel dropped, at most `max_move_m`, never taut), and the wire
it leaves is the candidate's prediction scaled to the cut move (`scaled_prediction`). A wire
grasp carries the move as its post-grasp pose (`with_move`), optionally turned about the wire
(`swung`) so the wrist swings out of the target arm's way. All lengths in metres, world frame.
"""

from __future__ import annotations

import dataclasses
from typing import Protocol, TypeVar

import numpy as np
import numpy.typing as npt

from models.geometry.scene import Scene
from models.wire.reach import taut_limited

F64 = npt.NDArray[np.float64]

# Swings tried, in order, when the wire arm's straight move leaves no arm assignment: the tool
# turned about the wire (its z axis, along the wire's tangent at the grasp) during the move, so
# its wrist and forearm swing out of the target arm's way while the fingers keep the wire.
SWINGS_DEG = (0.0, 30.0, -30.0, 55.0, -55.0)


class MoveCandidate(Protocol):
    """What the move geometry reads of a clearing candidate (models.planning.candidate)."""

    @property
    def grasp_index(self) -> int: ...

    @property
    def grasp_point(self) -> F64: ...  # (3,) world [m], before the push

    @property
    def final_nodes(self) -> F64: ...  # (N, 3) world [m], the predicted rest


class Clearance(Protocol):
    """A plan that judges a wire's clearance from its swept area (models.planning.planner)."""

    def clearance_of(self, nodes_m: F64, radius_m: float) -> float: ...


class MoveLimits(Protocol):
    """The mission's limits on a wire move (skills.context.MissionParams holds the values)."""

    @property
    def max_move_m(self) -> float: ...  # the grasp node moves at most this far

    @property
    def taut_fraction(self) -> float: ...  # never pull either span past this fraction


G = TypeVar("G")


def grasp_displacement(candidate: MoveCandidate) -> F64:
    """Where the candidate's simulation puts the grasp node, relative to where it is [m]."""
    final = np.asarray(candidate.final_nodes, dtype=float)[int(candidate.grasp_index)]
    return np.asarray(final - np.asarray(candidate.grasp_point, dtype=float), dtype=float)


def scaled_prediction(nodes_m: F64, candidate: MoveCandidate, made_m: float) -> F64:
    """The candidate's predicted wire scaled to a grasp move of `made_m` (at most its own)."""
    pts = np.asarray(nodes_m, dtype=float)
    full = float(np.linalg.norm(grasp_displacement(candidate)))
    scale = min(made_m / full, 1.0) if full > 1e-9 else 0.0
    return np.asarray(pts + (np.asarray(candidate.final_nodes, dtype=float) - pts) * scale,
                      dtype=float)


def executed_clearance(result: Clearance, nodes_m: F64, candidate: MoveCandidate,
                       made_m: float, radius_m: float) -> float:
    """Clearance [m] from the target's path (`result.clearance_of`, a PlanResult) of the
    candidate's predicted wire scaled to a grasp move of `made_m`."""
    return float(result.clearance_of(scaled_prediction(nodes_m, candidate, made_m), radius_m))


def capped_move(nodes_m: F64, candidate: MoveCandidate, limits: MoveLimits,
                out_axis: F64 | None = None) -> F64:
    """The grasp node's move toward the candidate's predicted rest, at most max_move_m and
    never pulling the wire taut (`taut_limited`). With `out_axis` (the unit normal out of the
    panel) the part of the move toward the panel is dropped: clearing is judged across that
    axis, and driving the grasp deeper only drives the fingertips, which reach past the wire,
    into the target or the panel behind it. Reach candidates (solver "tent") keep their part
    toward the panel: they were planned within the limits and stop at
    ReachLimits.depth_floor_m in front of the target (models.wire.reach.longest_move)."""
    move = grasp_displacement(candidate)
    if out_axis is not None and getattr(candidate, "solver", "") != "tent":
        n = np.asarray(out_axis, dtype=float)
        n = n / max(float(np.linalg.norm(n)), 1e-12)
        toward = float(move @ n)
        if toward < 0.0:
            move = move - toward * n
    norm = float(np.linalg.norm(move))
    if norm > limits.max_move_m:
        move = move * (limits.max_move_m / norm)
    return np.asarray(taut_limited(nodes_m, int(candidate.grasp_index), move,
                                   limits.taut_fraction), dtype=float)


def panel_out(scene: Scene | None) -> F64 | None:
    """The unit normal out of the panel (the target's removal direction), None if unknown."""
    target = getattr(scene, "target", None)
    axis = getattr(target, "grasp_axis_world", None)
    return None if axis is None else np.asarray(axis, dtype=float)


def _is_instance(grasp: object) -> bool:
    return dataclasses.is_dataclass(grasp) and not isinstance(grasp, type)


def variants(grasp: object) -> list[tuple[bool, float]]:
    """(wrist flip, swing [deg]) in the order tried: the plain straight move first (the
    thesis's), then swung, then the same on the other wrist branch (a turning move can run the
    wrist's roll joints into their limits on one branch and not on the other). Grasps that
    cannot flip (no `wrist_flip` field) get the swings only."""
    flips = (False, True) if (_is_instance(grasp) and "wrist_flip" in {
        f.name for f in dataclasses.fields(grasp)}) else (False,)  # type: ignore[arg-type]
    return [(f, sw) for f in flips for sw in SWINGS_DEG]


def _rot_z(angle_rad: float) -> F64:
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def swung(grasp: G, swing_rad: float) -> G:
    """`grasp` with its post-grasp pose turned by `swing_rad` about the tool's z axis (the
    wire), from the grasp's orientation; its position unchanged."""
    if not _is_instance(grasp):
        return grasp
    T_post = np.array(getattr(grasp, "T_world_postgrasp"), dtype=float)  # noqa: B009
    R_grasp = np.asarray(getattr(grasp, "T_world_grasp"), dtype=float)[:3, :3]  # noqa: B009
    T_post[:3, :3] = R_grasp @ _rot_z(swing_rad)
    return dataclasses.replace(grasp, T_world_postgrasp=T_post)  # type: ignore[type-var]


def relative_rotation(grasp: object) -> F64:
    """The post-grasp orientation in the grasp's tool frame (identity: no swing)."""
    try:
        T_g = np.asarray(getattr(grasp, "T_world_grasp"), dtype=float)  # noqa: B009
        T_p = np.asarray(getattr(grasp, "T_world_postgrasp"), dtype=float)  # noqa: B009
    except AttributeError:
        return np.eye(3)
    if T_g.shape != (4, 4) or T_p.shape != (4, 4):
        return np.eye(3)
    return np.asarray(T_g[:3, :3].T @ T_p[:3, :3], dtype=float)


def with_move(actual: G | None, asked: G, move_m: F64) -> G:
    """The grasp as motion planned it (maybe shallower than asked), its post-grasp pose moved
    from its grasp pose by `move_m` and turned as `asked`'s post-grasp is turned from its grasp
    (a swing chosen by the allocation; none by default)."""
    grasp: G = actual if actual is not None else asked
    if not _is_instance(grasp):
        return grasp
    T_post = np.array(getattr(grasp, "T_world_grasp"), dtype=float)  # noqa: B009
    T_post[:3, 3] += np.asarray(move_m, dtype=float)
    T_post[:3, :3] = T_post[:3, :3] @ relative_rotation(asked)
    return dataclasses.replace(grasp, T_world_postgrasp=T_post)  # type: ignore[type-var]
