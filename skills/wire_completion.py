"""Completing a wire estimate that the arm holding the wire hides in part.

The wire's ends are fixed (the glands), so the first estimate of the mission, taken with the
arms out of the view, gives its anchors. Later, while an arm holds the wire, the camera may see
only the stretch on one side of the gripper (the segmentation keeps the largest blob). When one
estimated end is at an anchor and the other is not, the wire is completed: from the anchored end
along the estimate, through the gripper's pinch point (the wire runs through it), straight to the
other anchor, resampled to the same number of nodes by arc length.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

Array = npt.NDArray[np.float64]
ANCHOR_TOLERANCE_M = 0.03  # an estimated end this close to an anchor is at it
N_NODES = 20  # the planner's wire model


@dataclass(frozen=True)
class Completion:
    nodes: Array  # (N, 3), end A first
    completed: bool  # False: the estimate was whole (returned as it was, maybe reversed)
    note: str


def resample(points: Array, n: int) -> Array:
    seg = np.linalg.norm(np.diff(points, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    t = np.linspace(0.0, s[-1], n)
    return np.column_stack([np.interp(t, s, points[:, k]) for k in range(3)])


def complete(nodes: Array, anchors: tuple[Array, Array], grip: Array | None,
             tolerance_m: float = ANCHOR_TOLERANCE_M,
             n_nodes: int = N_NODES) -> Completion | None:
    """The whole wire (a completed one with max(n_nodes, len(nodes)) nodes), or None when
    neither estimated end is at an anchor (nothing to hold on to: the estimate is unusable)."""
    pts = np.asarray(nodes, dtype=float)
    a, b = (np.asarray(x, dtype=float) for x in anchors)
    d = {(i, j): float(np.linalg.norm(pts[i] - anc)) for i in (0, -1)
         for j, anc in ((0, a), (1, b))}
    if d[(0, 0)] + d[(-1, 1)] > d[(0, 1)] + d[(-1, 0)]:
        pts = pts[::-1]  # make nodes[0] the end nearer anchor A
        d = {(i, j): float(np.linalg.norm(pts[i] - anc)) for i in (0, -1)
             for j, anc in ((0, a), (1, b))}
    at_a, at_b = d[(0, 0)] <= tolerance_m, d[(-1, 1)] <= tolerance_m
    if at_a and at_b:
        return Completion(pts, False, "whole wire seen")
    if not (at_a or at_b):
        return None
    via = [] if grip is None else [np.asarray(grip, dtype=float)]
    if at_a:
        chain = np.vstack([pts, *via, b])
        note = "completed from the seen end through the gripper to anchor B"
    else:
        chain = np.vstack([a, *via, pts])
        note = "completed from anchor A through the gripper to the seen end"
    return Completion(resample(chain, max(n_nodes, len(pts))), True, note)
