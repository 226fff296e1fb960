"""Checks that order the planner's clearing candidates before any arm moves (skills/simulate.py).

The planner says a candidate clears on its own wire model. Two things that model does not see:
- Where the hand holding the wire ends. Next to the target, it sits where the other arm reaches
  in: a hand 86 mm from the target's centre left no collision-free pre-grasp, hands 104 - 154
  mm away worked (measured on the rig). `hand_clear` asks for HAND_CLEAR_M across the
  target's grasp axis.
- How stiff the wire is (the planner's model has one stiffness for every wire). A stiff,
  nearly taut wire runs from each gland almost straight to the gripper; the planner's softer
  model sags it farther out of the way. `straight_spans` is that stiff limit: the glands joined
  to the hand by straight lines. A candidate that clears on the planner's shape *and* on
  straight spans clears for any stiffness in between (measured: a 0.5 in wire moved by a far
  grasp the planner said clears still crossed the target). Only asked of a stiff wire: the
  robust perception estimates the radius within 0.1 mm (3.2 / 4.8 / 6.3 mm measured for the
  0.25 / 0.375 / 0.5 in wires); EI grows with r^4, so the 0.5 in wire is 3.2x stiffer than the
  0.375 in one.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from models.geometry.scene import Scene
from models.geometry.world import WorldModel
from models.planning.candidate import Candidate
from models.planning.wire_move import capped_move, panel_out
from models.wire.strain import strain_limited
from skills.context import MissionParams
from skills.wire_completion import resample

Array = npt.NDArray[np.float64]
HAND_CLEAR_M = 0.10  # [m] preferred distance of the wire hand's goal from the target's axis
STIFF_RADIUS_M = 0.0055  # [m] a wire at least this thick (by perception's estimate) is stiff


def planned_hand(nodes: Array, cand: Candidate, params: MissionParams,
                 scene: Scene | None = None) -> Array:
    """Where the grasp point ends: the candidate's move as Allocate will cut it (none toward
    the panel, at most max_move_m, never taut, within the bending budget)."""
    move = capped_move(nodes, cand, params, panel_out(scene))
    move = strain_limited(nodes, int(cand.grasp_index), move, params.wire_radius_m,
                          params.move_strain_budget)
    return np.asarray(np.asarray(cand.grasp_point, dtype=float) + move, dtype=float)


def hand_clear(world: WorldModel, hand: Array, scene: Scene | None = None,
               min_m: float = HAND_CLEAR_M) -> bool:
    """Is `hand` at least `min_m` from the target's grasp axis (the scene's, else world x)?"""
    target = world.target_position_m
    out = panel_out(scene)
    axis = np.array([1.0, 0.0, 0.0]) if out is None else out
    d = np.asarray(hand, dtype=float) - target
    return float(np.linalg.norm(d - float(d @ axis) * axis)) >= min_m


def straight_spans(nodes: Array, hand: Array) -> Array:
    """The stiff limit of the moved wire: end A -> hand -> end B in straight lines, as many
    nodes as `nodes`, equally spaced by arc length."""
    pts = np.asarray(nodes, dtype=float)
    return resample(np.vstack([pts[0], np.asarray(hand, dtype=float), pts[-1]]), len(pts))


def is_stiff(radius_m: float | None) -> bool:
    """A wire at least STIFF_RADIUS_M thick; unknown (no estimate of it): not stiff."""
    return radius_m is not None and float(radius_m) >= STIFF_RADIUS_M
