"""Does the wire block the target's extraction path? (scenario generation and the verdict)

The path is the prism swept by the gripper footprint (END_EFFECTOR_WIDTH across y,
END_EFFECTOR_HEIGHT across z, centred on the target) from the cube's front face out toward the
robots by PATH_LENGTH_M. The wire obstructs when any point of the densely resampled rod lies in
that prism inflated by the wire radius. It rests on the target when it comes closer to the cube
than the radius plus REST_CLEARANCE_M.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from devices.rig import layout as L
from devices.rig.scenario_spec import Scenario

PATH_LENGTH_M = 0.25
REST_CLEARANCE_M = 0.008
_SAMPLES = 400


@dataclass(frozen=True)
class ObstructionReport:
    ok: bool
    obstructs: bool
    clearance_m: float  # wire surface to cube surface
    in_path_points: int
    reason: str


def _dense(rod: np.ndarray) -> np.ndarray:
    seg = np.linalg.norm(np.diff(rod, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    t = np.linspace(0.0, s[-1], _SAMPLES)
    return np.stack([np.interp(t, s, rod[:, i]) for i in range(3)], axis=1)


def _box_distance(points: np.ndarray, center: np.ndarray, half: float) -> np.ndarray:
    d = np.maximum(np.abs(points - center) - half, 0.0)
    return np.asarray(np.linalg.norm(d, axis=1))


def in_path(points: np.ndarray, target: np.ndarray, radius: float) -> np.ndarray:
    front = target[0] - L.CUBE_SIZE / 2
    return np.asarray(
        (np.abs(points[:, 1] - target[1]) <= L.END_EFFECTOR_WIDTH / 2 + radius)
        & (np.abs(points[:, 2] - target[2]) <= L.END_EFFECTOR_HEIGHT / 2 + radius)
        & (points[:, 0] <= front + radius) & (points[:, 0] >= front - PATH_LENGTH_M))


def in_path_count(rod: np.ndarray, target: np.ndarray, radius: float) -> int:
    """How many points of the densely resampled rod lie in the path of a part centred at
    `target` (0: the wire does not block it)."""
    return int(np.count_nonzero(in_path(_dense(rod), np.asarray(target, dtype=float), radius)))


def cube_clearance(rod: np.ndarray, target: np.ndarray, radius: float) -> float:
    """The wire surface's distance from the cube of a part centred at `target` [m]."""
    return float(np.min(_box_distance(_dense(rod), np.asarray(target, dtype=float),
                                      L.CUBE_SIZE / 2))) - radius


def obstruction_report(rod: np.ndarray, scenario: Scenario) -> ObstructionReport:
    radius = scenario.thickness_m / 2
    pts = _dense(rod)
    target = np.array(scenario.target_position_m)
    inside = int(np.count_nonzero(in_path(pts, target, radius)))
    clearance = float(np.min(_box_distance(pts, target, L.CUBE_SIZE / 2))) - radius
    if inside == 0:
        return ObstructionReport(False, False, clearance, 0, "wire misses the extraction path")
    if clearance < REST_CLEARANCE_M:
        return ObstructionReport(False, True, clearance, inside, "wire rests on the target")
    return ObstructionReport(True, True, clearance, inside, "")


def choose_target(rng: np.random.Generator, rod: np.ndarray,
                  radius: float) -> tuple[float, float, float] | None:
    """A seated-cube centre in the target region whose path the settled rod crosses, or None."""
    pts = _dense(rod)
    x_c = float(L.cube_home_center()[0])
    front = x_c - L.CUBE_SIZE / 2
    interior = pts[_SAMPLES // 6: -_SAMPLES // 6]
    ok = ((interior[:, 1] >= L.TARGET_Y[0]) & (interior[:, 1] <= L.TARGET_Y[1])
          & (interior[:, 2] >= L.TARGET_Z[0]) & (interior[:, 2] <= L.TARGET_Z[1])
          & (interior[:, 0] <= front - radius - 2 * REST_CLEARANCE_M))
    candidates = interior[ok]
    if len(candidates) == 0:
        return None
    p = candidates[int(rng.integers(len(candidates)))]
    dy = rng.uniform(-1, 1) * (L.END_EFFECTOR_WIDTH / 2 - 0.02)
    dz = rng.uniform(-1, 1) * (L.END_EFFECTOR_HEIGHT / 2 - 0.01)
    y = float(np.clip(p[1] + dy, *L.TARGET_Y))
    z = float(np.clip(p[2] + dz, *L.TARGET_Z))
    return (x_c, y, z)
