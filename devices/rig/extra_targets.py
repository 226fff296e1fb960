"""The parts after the first (`targets=N`, docs/rig.md "More than one part"): where they sit.

The first part is every seed's own target (devices.rig.scenario_gen: near the settled wire, so
the wire blocks it). Parts 2 .. N are drawn on a stream of their own, `[seed, TARGETS_STREAM]`,
after the first is fixed, so every draw of the seed's own stream, the wire and the first part
stay exactly where they were. Each is placed by the first part's rules: seated against the
panel (its back face on the face), its centre uniform in the target region (TARGET_Y x
TARGET_Z, inside both arms' reach), in a socket of its own. Kept only when:
- its socket and cube are apart from every other part's: the sockets do not overlap, and each
  cube lies outside the other's gripper footprint swept out of the panel, in both rolls (the
  0.12 x 0.06 m footprint and the rolled one 10 mm wider a side, as the planner judges
  them), so taking one part never means reaching through another, whether it is still seated
  or let go on its slide after its extraction (it comes out along its own axis);
- its socket keeps GLAND_CLEARANCE_M from both glands (in the panel plane);
- the wire at rest does not lie on it (REST_CLEARANCE_M, as for the first part).
Whether the wire blocks a part's path is as the draw falls: the report says so per part.
Imports numpy and the rig's layout only: no MuJoCo (scenario_gen settles to check the draw).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from devices.rig import layout as L
from devices.rig.obstruction import REST_CLEARANCE_M, cube_clearance, in_path_count
from devices.rig.scenario_spec import Scenario, Vec3

TARGETS_STREAM = 0x7A_4637  # second word of the extra parts' seed sequence: [seed, STREAM]
MAX_DRAWS = 400  # centres tried per part before the draw gives up
GLAND_CLEARANCE_M = 0.01  # socket to gland, in the panel plane
APART_MARGIN_M = 0.005  # beyond the footprints and sockets below
ROLLED_WIDEN_M = 0.010  # the rolled footprint is this much wider a side (the planner's)


class NoRoom(Exception):
    """No place for another part in the target region (raised to scenario_gen, which says so
    as a ScenarioError)."""


def footprint_halves() -> tuple[tuple[float, float], tuple[float, float]]:
    """(half across y, half across z) [m] of the gripper footprint and of the rolled one."""
    w, h = L.END_EFFECTOR_WIDTH / 2, L.END_EFFECTOR_HEIGHT / 2
    return (w, h), (h + ROLLED_WIDEN_M, w + ROLLED_WIDEN_M)


def apart(a: Sequence[float], b: Sequence[float]) -> bool:
    """True when parts centred at a and b (world [m]) neither share socket walls nor lie in
    each other's gripper footprint (both rolls), with APART_MARGIN_M to spare."""
    dy, dz = abs(float(a[1]) - float(b[1])), abs(float(a[2]) - float(b[2]))
    half = L.CUBE_SIZE / 2 + APART_MARGIN_M
    sockets = max(dy, dz) >= 2 * L.SOCKET_HALF_OUTER + APART_MARGIN_M
    outside = all(dy >= fy + half or dz >= fz + half for fy, fz in footprint_halves())
    return sockets and outside


def gland_rects(scenario: Scenario) -> list[tuple[np.ndarray, np.ndarray]]:
    """Each gland's (lo, hi) corners in the panel plane (y, z) [m]: its cylinder's bounding
    box, as the world model has it."""
    out = []
    for end, exit_dir in ((scenario.end_a_m, scenario.exit_a_dir),
                          (scenario.end_b_m, scenario.exit_b_dir)):
        e = np.array(exit_dir)
        c = np.array(end) - e * (L.GLAND_LENGTH / 2 + 0.004)
        size = np.abs(e) * L.GLAND_LENGTH + 2 * L.GLAND_RADIUS * np.sqrt(1 - e * e)
        out.append((c[1:] - size[1:] / 2, c[1:] + size[1:] / 2))
    return out


def clear_of_glands(centre: Sequence[float], scenario: Scenario) -> bool:
    c = np.array([float(centre[1]), float(centre[2])])
    lo_s, hi_s = c - L.SOCKET_HALF_OUTER, c + L.SOCKET_HALF_OUTER
    for lo, hi in gland_rects(scenario):
        gap = np.maximum(np.maximum(lo - hi_s, lo_s - hi), 0.0)
        if float(np.linalg.norm(gap)) < GLAND_CLEARANCE_M:
            return False
    return True


def draw_extra_targets(rng: np.random.Generator, scenario: Scenario, rod: np.ndarray,
                       count: int) -> tuple[Vec3, ...]:
    """`count` more parts for `scenario` (its first part placed), against the settled rod
    (N, 3) [m]; raises NoRoom when a part finds no place in MAX_DRAWS centres."""
    x = float(L.cube_home_center()[0])
    radius = scenario.thickness_m / 2
    placed: list[Vec3] = [scenario.target_position_m, *scenario.extra_targets_m]
    total = len(placed) + count
    out: list[Vec3] = []
    for _ in range(count):
        for _ in range(MAX_DRAWS):
            c = (x, float(rng.uniform(*L.TARGET_Y)), float(rng.uniform(*L.TARGET_Z)))
            if (all(apart(c, p) for p in placed) and clear_of_glands(c, scenario)
                    and cube_clearance(rod, np.array(c), radius) >= REST_CLEARANCE_M):
                placed.append(c)
                out.append(c)
                break
        else:
            raise NoRoom(f"no place for part {len(placed) + 1} of {total} in {MAX_DRAWS} "
                         "draws (apart from the others, clear of the glands and the wire)")
    return tuple(out)


def extra_targets_rng(seed: int) -> np.random.Generator:
    """The extra parts' own stream: the seed's own draws never see it."""
    return np.random.default_rng([seed, TARGETS_STREAM])


def blocked(rod: np.ndarray, scenario: Scenario) -> tuple[bool, ...]:
    """Per part, whether the rod lies in its extraction path (devices.rig.obstruction)."""
    radius = scenario.thickness_m / 2
    return tuple(in_path_count(rod, np.array(t), radius) > 0
                 for t in scenario.target_positions_m)
