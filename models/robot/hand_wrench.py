"""hand_wrench: the force and torque something exerts on a hand, from the arm's joint efforts.

The arms are position controlled, but their servos report the torque they apply (Dynamixel
present current; the rig's `effort_Nm`). Held still or moved slowly, an arm's joint torques
balance gravity and whatever pushes on it:

    effort = g(q) - J(q)^T W

with g the arm's gravity torques (the URDF's inertials, the same ones the rig's model is built
from), J the tool point's 6 x 6 Jacobian (linear rows first, world-aligned axes at the tool
point) and W = [F; M] the wrench on the hand at the tool point. The estimate solves that for W
(least squares, so a near-singular arm gives the smallest wrench that explains the torques).

What it leaves out: inertia, Coriolis and damping torques, and friction. It holds for an arm
held still or moved slowly away from singular poses. While the arm moves it also reads the arm's
own dynamics and the lag of the rig's low-passed efforts, and near a singular pose J^T is
ill-conditioned and small torque errors become large forces: a rig arm moving with no contact
read 5 - 12 N mid-move and 165 N as it passed near its wrist singularity (subtracting M(q) qdd
and the non-linear terms with placo, qdd differenced from the reported qd, halved those, not
more). `residual_Nm` is the part of the torques no wrench explains (none for a non-singular
arm); a servo at its effort limit under-reports. One estimate takes about 0.06 ms
(`wireclear bench --only hand_wrench`), and 13 - 19 % of random arm poses are near singular
(the tool Jacobian's smallest singular value under 0.01).

Holding a wire, the hand feels both spans' tension, the wire's weight, its resistance to
bending and the fingers' pressure on it. skills/move_wire.py reports each move's pull at its end
and its peak, and stops a move when it passes MissionParams.max_pull_N (if set). While the arm
moves, the peaks are mostly the arm's own dynamics, not the wire (docs/decisions.md, "Pull
limit").
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt
import placo

from models.errors import InputError
from models.robot.arm_side import SIDES, Side, check_side
from models.robot.kinematics import ARM_JOINTS, DEFAULT_URDF, tool_frame

Array = npt.NDArray[np.float64]


@dataclass(frozen=True)
class HandWrench:
    force_N: Array  # (3,) on the hand at the tool point, world axes [N]
    torque_Nm: Array  # (3,) about the tool point, world axes [N m]
    residual_Nm: float  # norm of the joint torques no wrench explains [N m]

    @property
    def pull_N(self) -> float:
        """The magnitude of the force on the hand [N]."""
        return float(np.linalg.norm(self.force_N))


class HandWrenchEstimator:
    """Owns its own placo model (the planner's is used from other threads)."""

    def __init__(self, urdf_path: str | os.PathLike[str] | None = None) -> None:
        path = Path(urdf_path) if urdf_path is not None else DEFAULT_URDF
        if not path.is_file():
            raise InputError("urdf_path", str(path), "an existing URDF file")
        self._robot = placo.RobotWrapper(str(path.resolve()), 0)
        self._q_idx = {s: np.array([self._robot.get_joint_offset(f"{s}_{j}")
                                    for j in ARM_JOINTS]) for s in SIDES}
        self._v_idx = {s: np.array([self._robot.get_joint_v_offset(f"{s}_{j}")
                                    for j in ARM_JOINTS]) for s in SIDES}

    def _at(self, side: Side, q_rad: npt.ArrayLike) -> None:
        """Put `side`'s arm at `q_rad` and update the kinematics (once per query)."""
        check_side(side)
        state = self._robot.state.q
        state[self._q_idx[side]] = _vector("q_rad", q_rad)
        self._robot.state.q = state
        self._robot.update_kinematics()

    def _gravity(self, side: Side) -> Array:
        return np.asarray(self._robot.generalized_gravity(), dtype=float)[self._v_idx[side]]

    def _jacobian(self, side: Side) -> Array:
        J = self._robot.frame_jacobian(tool_frame(side), "local_world_aligned")
        return np.asarray(J, dtype=float)[:, self._v_idx[side]]

    def gravity_Nm(self, side: Side, q_rad: npt.ArrayLike) -> Array:
        """(6,) the torques [N m] that hold `side`'s arm still against gravity at `q_rad`."""
        self._at(side, q_rad)
        return self._gravity(side)

    def jacobian(self, side: Side, q_rad: npt.ArrayLike) -> Array:
        """(6, 6) the tool point's Jacobian (linear rows first, world axes) at `q_rad`."""
        self._at(side, q_rad)
        return self._jacobian(side)

    def estimate(self, side: Side, q_rad: npt.ArrayLike, effort_Nm: npt.ArrayLike) -> HandWrench:
        """The wrench on `side`'s hand that, with gravity, the reported `effort_Nm` balances."""
        tau = _vector("effort_Nm", effort_Nm)
        self._at(side, q_rad)
        J = self._jacobian(side)
        external = self._gravity(side) - tau  # = J^T W
        W, *_ = np.linalg.lstsq(J.T, external, rcond=1e-6)
        residual = float(np.linalg.norm(J.T @ W - external))
        return HandWrench(force_N=np.array(W[:3]), torque_Nm=np.array(W[3:]),
                          residual_Nm=residual)


def _vector(field: str, value: npt.ArrayLike) -> Array:
    arr = np.asarray(value, dtype=float)
    if arr.shape != (6,) or not np.all(np.isfinite(arr)):
        raise InputError(field, value, "a finite (6,) vector in ARM_JOINTS order")
    return arr
