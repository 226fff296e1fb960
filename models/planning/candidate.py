"""A clearing candidate (one grasp node and push) and the rules that judge and rank candidates
(thesis 3.4.5; see models/planning/planner.py for the pipeline and docs/planner.md for the
criteria)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]
Verdict = Literal["clears", "collides", "not_contained"]
Criterion = Literal["wire", "polygon", "both"]


@dataclass(frozen=True)
class Candidate:
    order: int  # generation order (grasp-node rank, then direction)
    grasp_index: int
    grasp_point: FloatArray  # (3,) world [m], before the push
    push_vector: FloatArray  # (3,) unit, world
    force_N: float
    final_nodes: FloatArray  # (N, 3) world [m], where the wire comes to rest
    verdict: Verdict
    collides_with: tuple[str, ...]
    margin_m: float  # by criterion: wire clearance, polygon margin or their minimum; < 0 fails
    contained: bool  # the thesis's area test
    wire_clearance_m: float
    free_space_uv: FloatArray  # (4, 2) the free-space polygon on the target plane [m]
    iterations: int
    at_rest: bool
    reason: str
    solver: str = "dynamic"  # which solver produced final_nodes

    @property
    def final_grasp_point(self) -> FloatArray:
        """(3,) where the grasp node comes to rest: where the wire arm moves the wire to."""
        out: FloatArray = self.final_nodes[self.grasp_index]
        return out

    @property
    def move_distance_m(self) -> float:
        return float(np.linalg.norm(self.final_grasp_point - self.grasp_point))


def verdict_of(hits: tuple[str, ...], contained: bool, wire_clear_m: float,
               criterion: str, min_clearance_m: float = 0.0) -> tuple[Verdict, str]:
    """The wire clears when its clearance is above `min_clearance_m` (0 but for the reach
    search's tent predictions, models.wire.reach.ReachLimits.min_clearance_m)."""
    if hits:
        return "collides", "collides with " + ", ".join(hits)
    if criterion in ("polygon", "both") and not contained:
        return "not_contained", "free-space polygon does not contain the target and end effector"
    if criterion in ("wire", "both") and wire_clear_m <= min_clearance_m:
        return "not_contained", (f"wire crosses the swept area ({wire_clear_m * 1e3:.1f} mm "
                                 "clearance)")
    return "clears", "clears"


def margin_of(polygon_margin_m: FloatArray, wire_clearance_m: FloatArray,
              criterion: str) -> FloatArray:
    if criterion == "wire":
        return wire_clearance_m
    if criterion == "polygon":
        return polygon_margin_m
    return np.minimum(polygon_margin_m, wire_clearance_m)


_VERDICT_RANK = {"clears": 0, "not_contained": 1, "collides": 2}


def rank(candidates: list[Candidate], method: str) -> tuple[Candidate, ...]:
    """batched: clears by margin (largest first), then not_contained by margin, then collides.
    thesis: clears first, each group in generation order (the first clearing one is chosen)."""
    if method == "thesis":
        return tuple(sorted(candidates, key=lambda c: (c.verdict != "clears", c.order)))
    return tuple(sorted(candidates, key=lambda c: (_VERDICT_RANK[c.verdict],
                                                   -c.margin_m if c.verdict != "collides" else 0,
                                                   c.order)))
