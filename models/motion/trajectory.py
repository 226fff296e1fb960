"""Jerk-limited joint trajectories with ruckig (community version: one target state per call).

Limits (rig.md, the manufacturer's motion-planning configuration): velocity pi rad/s and
acceleration 5 rad/s^2 on every arm joint. Jerk is not published; we choose 40 rad/s^3, which
reaches the full acceleration in 0.125 s: a smooth start for position-controlled Dynamixel
servos, costing about 0.1 s on a 1 rad move compared with an unlimited jerk.

Motions start and end at rest. With phase synchronisation (the default) every joint follows
the same normalised profile, so a point-to-point move stays on the straight joint-space segment
between its ends: what the collision checker checks is what is executed. Through several
waypoints the motion stops at each one (intermediate waypoints need ruckig's paid version).

Trajectories are sampled at SAMPLE_RATE_HZ = 100 Hz (`t_s` from 0, the last sample exactly at
the end of the motion), the rate the arm servers interpolate from.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from ruckig import InputParameter, Result, Ruckig, Synchronization, Trajectory

from models.errors import InputError, PlanningError

SAMPLE_RATE_HZ = 100.0
VEL_LIMIT_RAD_S = math.pi
ACC_LIMIT_RAD_S2 = 5.0
JERK_LIMIT_RAD_S3 = 40.0


@dataclass(frozen=True)
class JointLimits:
    vel_rad_s: float = VEL_LIMIT_RAD_S
    acc_rad_s2: float = ACC_LIMIT_RAD_S2
    jerk_rad_s3: float = JERK_LIMIT_RAD_S3


@dataclass(frozen=True)
class SampledTrajectory:
    t_s: npt.NDArray[np.float64]  # (M,) from 0 [s]
    q_rad: npt.NDArray[np.float64]  # (M, D) [rad] (or the path parameter, D = 1)
    qd: npt.NDArray[np.float64]  # (M, D) velocities from ruckig
    qdd: npt.NDArray[np.float64]  # (M, D) accelerations from ruckig
    duration_s: float


def _vector(field: str, value: object) -> npt.NDArray[np.float64]:
    a = np.asarray(value, dtype=np.float64)
    if a.ndim != 1 or a.size == 0 or not np.all(np.isfinite(a)):
        raise InputError(field, value, "a finite 1-D joint vector [rad]")
    return a


def _times(duration_s: float, rate_hz: float) -> npt.NDArray[np.float64]:
    if not (math.isfinite(rate_hz) and rate_hz > 0.0):
        raise InputError("rate_hz", rate_hz, "a positive sample rate [Hz]")
    n = max(int(math.ceil(duration_s * rate_hz - 1e-9)), 1)
    t = np.arange(n + 1, dtype=np.float64) / rate_hz
    t[-1] = max(duration_s, 1e-9)
    if n >= 2 and t[-1] - t[-2] < 0.5 / rate_hz:  # no sliver interval at the end
        t = np.delete(t, -2)
    return t


def _solve(q0: npt.NDArray[np.float64], q1: npt.NDArray[np.float64], vmax: npt.ArrayLike,
           amax: npt.ArrayLike, jmax: npt.ArrayLike, phase: bool) -> Trajectory:
    d = q0.size
    otg = Ruckig(d)
    inp = InputParameter(d)
    inp.current_position = q0.tolist()
    inp.target_position = q1.tolist()
    inp.current_velocity = [0.0] * d
    inp.target_velocity = [0.0] * d
    inp.max_velocity = np.broadcast_to(vmax, (d,)).tolist()
    inp.max_acceleration = np.broadcast_to(amax, (d,)).tolist()
    inp.max_jerk = np.broadcast_to(jmax, (d,)).tolist()
    inp.synchronization = Synchronization.Phase if phase else Synchronization.Time
    traj = Trajectory(d)
    result = otg.calculate(inp, traj)
    if result not in (Result.Working, Result.Finished):
        raise PlanningError(f"ruckig failed: {result}")
    return traj


def sample(traj: Trajectory, rate_hz: float = SAMPLE_RATE_HZ) -> SampledTrajectory:
    t = _times(float(traj.duration), rate_hz)
    rows = [traj.at_time(float(ti)) for ti in t]
    q = np.array([r[0] for r in rows], dtype=np.float64)
    qd = np.array([r[1] for r in rows], dtype=np.float64)
    qdd = np.array([r[2] for r in rows], dtype=np.float64)
    return SampledTrajectory(t, q, qd, qdd, float(traj.duration))


def joint_trajectory(q_start: npt.ArrayLike, q_goal: npt.ArrayLike,
                     limits: JointLimits | None = None, rate_hz: float = SAMPLE_RATE_HZ,
                     phase: bool = True) -> SampledTrajectory:
    """Rest-to-rest jerk-limited motion from q_start to q_goal, sampled at rate_hz."""
    lim = limits or JointLimits()
    q0 = _vector("q_start", q_start)
    q1 = _vector("q_goal", q_goal)
    if q0.shape != q1.shape:
        raise InputError("q_goal", q1.shape, f"the shape of q_start {q0.shape}")
    for name in ("vel_rad_s", "acc_rad_s2", "jerk_rad_s3"):
        v = getattr(lim, name)
        if not (math.isfinite(v) and v > 0.0):
            raise InputError(f"limits.{name}", v, "a positive finite limit")
    if np.allclose(q0, q1, atol=1e-12, rtol=0.0):
        z = np.zeros((1, q0.size))
        return SampledTrajectory(np.zeros(1), q1[None, :].copy(), z, z.copy(), 0.0)
    traj = _solve(q0, q1, lim.vel_rad_s, lim.acc_rad_s2, lim.jerk_rad_s3, phase)
    out = sample(traj, rate_hz)
    out.q_rad[-1] = q1  # exact goal at the end
    return out


def waypoint_trajectory(waypoints: npt.ArrayLike, limits: JointLimits | None = None,
                        rate_hz: float = SAMPLE_RATE_HZ) -> SampledTrajectory:
    """Stop-and-go through waypoints (K, D): one phase-synchronised segment per pair."""
    w = np.asarray(waypoints, dtype=np.float64)
    if w.ndim != 2 or w.shape[0] < 1 or not np.all(np.isfinite(w)):
        raise InputError("waypoints", w.shape, "a finite (K, D) array with K >= 1")
    ts, qs, qds, qdds = [np.zeros(1)], [w[:1]], [np.zeros((1, w.shape[1]))], [
        np.zeros((1, w.shape[1]))]
    t0 = 0.0
    for a, b in zip(w[:-1], w[1:], strict=True):
        seg = joint_trajectory(a, b, limits, rate_hz)
        if seg.duration_s <= 0.0:
            continue
        ts.append(t0 + seg.t_s[1:])
        qs.append(seg.q_rad[1:])
        qds.append(seg.qd[1:])
        qdds.append(seg.qdd[1:])
        t0 += seg.duration_s
    return SampledTrajectory(np.concatenate(ts), np.vstack(qs), np.vstack(qds),
                             np.vstack(qdds), t0)


def path_profile(length: float, v_max: float, a_max: float, j_max: float,
                 rate_hz: float = SAMPLE_RATE_HZ) -> SampledTrajectory:
    """1-DOF rest-to-rest profile of a path parameter s in [0, length] (cartesian lines)."""
    if not (math.isfinite(length) and length >= 0.0):
        raise InputError("length", length, "a finite length >= 0")
    if length == 0.0:
        z = np.zeros((1, 1))
        return SampledTrajectory(np.zeros(1), z, z.copy(), z.copy(), 0.0)
    traj = _solve(np.zeros(1), np.array([length]), v_max, a_max, j_max, phase=False)
    out = sample(traj, rate_hz)
    out.q_rad[-1, 0] = length
    return out


def finite_difference_peaks(t_s: npt.NDArray[np.float64],
                            q: npt.NDArray[np.float64]) -> tuple[float, float]:
    """Largest |velocity| and |acceleration| by finite differences of a sampled trajectory."""
    if t_s.size < 3:
        return 0.0, 0.0
    dt = np.diff(t_s)
    v = np.diff(q, axis=0) / dt[:, None]
    a = np.diff(v, axis=0) / (0.5 * (dt[1:] + dt[:-1]))[:, None]
    return float(np.abs(v).max()), float(np.abs(a).max())
