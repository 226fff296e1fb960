"""Success and failure classes of one trial (thesis 4.2.1), from the ground truth.

Success is the simulated rig's verdict (target extracted, wire clear of it, no damage, no
collisions); the mission's own opinion is kept beside it but does not decide. A failure is a
*vision* failure when the wire estimate the mission first planned on was poor: its mean 3D
error against the rod exceeds `VISION_THRESHOLD_IN`, or perception produced no estimate at all.
The first plan decides because the first attempt is made on the untouched wire: an estimate of
a wire the robot has already moved (re-planning for the next candidate) is kept in the trial
file, but a mission that failed with a good first estimate failed in planning or execution.
Otherwise it is a *planning* failure (planning, grasping, motion, execution: everything after
a good estimate), as in the thesis, which split its failures the same two ways by eye.

Why 0.5 in (12.7 mm): the thesis's well-sensed cases have mean 3D errors 0.17 - 0.38 in and its
cases it calls poor 0.55 - 1.63 in (Tables 1-6), so 0.5 in separates them; it is also the
largest wire's diameter, the size of error at which a grasp aimed at the estimated centreline
can close beside the wire instead of on it (finger opening 42 mm, half of it is 21 mm).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Literal

from models.errors import InputError

VISION_THRESHOLD_IN = 0.5
Outcome = Literal["success", "vision", "planning"]


def trial_success(mission_success: bool, verdict: dict[str, object] | None) -> bool:
    """The sim's verdict decides; only when it is unavailable does the mission's own result."""
    if isinstance(verdict, dict) and isinstance(verdict.get("success"), bool):
        return bool(verdict["success"])
    return bool(mission_success)


def worst_error(errors_3d_in: Sequence[float]) -> float | None:
    """The worst mean 3D error over the estimates planned on; None when there were none."""
    vals = [float(e) for e in errors_3d_in]
    return max(vals) if vals else None


def classify(success: bool, vision_error_3d_in: float | None,
             threshold_in: float = VISION_THRESHOLD_IN) -> Outcome:
    """`vision_error_3d_in` None means no estimate was made (perception failed)."""
    if not (isinstance(threshold_in, (int, float)) and threshold_in > 0
            and math.isfinite(threshold_in)):
        raise InputError("vision_threshold", threshold_in, "a positive number of inches")
    if success:
        return "success"
    if vision_error_3d_in is None or not math.isfinite(vision_error_3d_in):
        return "vision"
    return "vision" if vision_error_3d_in > threshold_in else "planning"
