"""Cartesian straight lines of one tool frame: ruckig on the path parameter, IK along it.

The tool point moves on the segment p(s) = p0 + s (p1 - p0) and the orientation turns along the
geodesic R(s) = R0 exp(s log(R0^T R1)), s in [0, 1]. The path parameter follows a 1-DOF ruckig
rest-to-rest profile whose velocity, acceleration and jerk limits are the Cartesian limits
divided by the path's length (a rotation counts as ROT_LENGTH_M metres per radian). At every
100 Hz sample placo solves the IK seeded with the previous sample (velocity-limit step = the
sample period), the other arm held. The result is checked: the tool's distance from its
target point on the line (the path deviation) must stay within `max_deviation_m` (2 mm), and
the joint speeds (finite differences) within pi rad/s; when they are not, the line is retimed
slower, up to `max_retime` times (a deviation, the IK lagging the line near a singularity, is
retried at half the speed).

A joint-speed violation that retiming cannot cure fails at once: an IK that jumps branches
between two samples (a joint step over MAX_JOINT_STEP_RAD) jumps as far at any speed, and each
retime then shrank the speed by the same factor (~1/100), so the samples grew 100x per attempt:
one such wire-move line ran for hours (a trial's allocation never returned). The line also
fails when it would need to be more than 1 / MIN_SPEED_SCALE times slower than planned.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from models.errors import InputError
from models.motion.trajectory import SAMPLE_RATE_HZ, VEL_LIMIT_RAD_S, path_profile
from models.robot.arm_side import SIDES, Side, check_side, other_side
from models.robot.kinematics import DualArmKinematics, IKResult, rotation_angle

ROT_LENGTH_M = 0.1  # [m / rad] rotation-to-length equivalence for the path parameter
# a joint step between two 100 Hz samples above this is a jump, not speed: pi rad/s moves a
# joint 0.031 rad per sample, so this is 10x the speed limit
MAX_JOINT_STEP_RAD = 10 * VEL_LIMIT_RAD_S / SAMPLE_RATE_HZ
MIN_SPEED_SCALE = 0.05  # never retimed slower than 1/20 of the planned speed
# [m] a deviation with a collision pair this near the IK's collision margin is the margin
# holding the tool off the line (the other arm, itself), not the IK lagging: not retimed
HELD_OFF_M = 0.001


@dataclass(frozen=True)
class CartesianLimits:
    vel_m_s: float = 0.10
    acc_m_s2: float = 0.30
    jerk_m_s3: float = 3.0
    max_deviation_m: float = 0.002
    max_rot_error_rad: float = math.radians(1.0)
    max_retime: int = 3
    # IK solves at every ik_stride-th sample (and the last); the samples between are the
    # joints interpolated in the path parameter, each checked by forward kinematics against
    # its pose on the line. 1: IK at every sample (the line as first built)
    ik_stride: int = 5


@dataclass(frozen=True)
class CartesianPath:
    t_s: npt.NDArray[np.float64]  # (M,)
    q_rad: npt.NDArray[np.float64]  # (M, 6) of the moving side
    ok: bool
    reason: str
    max_deviation_m: float
    max_rot_error_rad: float
    T_world_targets: npt.NDArray[np.float64]  # (M, 4, 4) the line's poses at the samples


def _log_so3(R: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    angle = rotation_angle(np.eye(3), R)
    if angle < 1e-12:
        return np.zeros(3)
    w = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    if math.pi - angle < 1e-6:  # near pi: axis from the symmetric part
        B = (R + np.eye(3)) / 2.0
        axis = np.sqrt(np.clip(np.diag(B), 0.0, None))
        k = int(np.argmax(axis))
        axis = B[:, k] / math.sqrt(max(B[k, k], 1e-300))
        return np.asarray(axis / np.linalg.norm(axis) * angle, dtype=np.float64)
    return np.asarray(w * (angle / (2.0 * math.sin(angle))), dtype=np.float64)


def _exp_so3(w: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    th = float(np.linalg.norm(w))
    if th < 1e-12:
        return np.eye(3)
    k = w / th
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.asarray(np.eye(3) + math.sin(th) * K + (1.0 - math.cos(th)) * K @ K)


def line_poses(T0: npt.NDArray[np.float64], T1: npt.NDArray[np.float64],
               s: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    w = _log_so3(T0[:3, :3].T @ T1[:3, :3])
    out = np.tile(np.eye(4), (s.size, 1, 1))
    for i, si in enumerate(s):
        out[i, :3, :3] = T0[:3, :3] @ _exp_so3(si * w)
        out[i, :3, 3] = T0[:3, 3] + si * (T1[:3, 3] - T0[:3, 3])
    return out


def _failure(kin: DualArmKinematics, r: IKResult, at_s: float, dev: float, rot: float,
             lim: CartesianLimits) -> tuple[str, bool]:
    """Why the line fails at path parameter `at_s`, its worst deviation so far `dev` [m] and
    `rot` [rad], and the IK result `r` there ('' if it does not), and whether the IK was held
    off the line by its collision margin (a pair within HELD_OFF_M of it): slower, the line
    would be held off the same way."""
    if dev > lim.max_deviation_m or rot > lim.max_rot_error_rad:
        a, b, d = kin.nearest_pair(r.q)
        params = getattr(kin, "params", None)
        margin = float(getattr(params, "collision_margin_m", -math.inf))
        return (f"deviation {dev * 1e3:.2f} mm / {math.degrees(rot):.2f} deg at "
                f"s={at_s:.3f}: {r.reason or 'IK lagging'} (nearest "
                f"collision pair {a} - {b}, {d * 1e3:.1f} mm)"), d <= margin + HELD_OFF_M
    if r.min_distance_m < 0.0:
        return f"self-collision at s={at_s:.3f}", False
    return "", False


def _knots(n: int, stride: int) -> list[int]:
    """The samples 1 .. n-1 where the IK is solved: every `stride`-th and the last."""
    knots = list(range(max(1, stride), n, max(1, stride)))
    if n > 1 and (not knots or knots[-1] != n - 1):
        knots.append(n - 1)
    return knots


def _between(kin: DualArmKinematics, side: Side, qs: npt.NDArray[np.float64],
             targets: npt.NDArray[np.float64], path_s: npt.NDArray[np.float64], a: int,
             b: int) -> tuple[int, float, float]:
    """Fill qs[a+1 : b] with the joints interpolated between the solved samples a and b
    (linear in the path parameter) and check each against its pose on the line: (the worst
    sample, its position error [m], its rotation error [rad])."""
    span = float(path_s[b] - path_s[a])
    worst, e_pos, e_rot = a + 1, 0.0, 0.0
    for j in range(a + 1, b):
        u = 0.0 if span <= 0.0 else float(path_s[j] - path_s[a]) / span
        qs[j] = (1.0 - u) * qs[a] + u * qs[b]
        T = kin.fk(side, qs[j])
        p = float(np.linalg.norm(T[:3, 3] - targets[j][:3, 3]))
        r = rotation_angle(T[:3, :3], targets[j][:3, :3])
        if p + 0.1 * r > e_pos + 0.1 * e_rot:
            worst, e_pos, e_rot = j, p, r
    return worst, e_pos, e_rot


def cartesian_line(kin: DualArmKinematics, side: Side, q_start: Mapping[Side, npt.ArrayLike],
                   T_world_goal: npt.ArrayLike, limits: CartesianLimits | None = None,
                   rate_hz: float = SAMPLE_RATE_HZ) -> CartesianPath:
    """Move `side`'s tool on a straight line from its pose at q_start to T_world_goal."""
    s_ = check_side(side)
    o = other_side(s_)
    lim = limits or CartesianLimits()
    if not isinstance(q_start, Mapping) or set(q_start) != set(SIDES):
        raise InputError("q_start", q_start, "a dict with 'left' and 'right' joint vectors")
    q0 = {k: np.asarray(q_start[k], dtype=np.float64) for k in SIDES}
    T1 = np.asarray(T_world_goal, dtype=np.float64)
    if T1.shape != (4, 4) or not np.all(np.isfinite(T1)):
        raise InputError("T_world_goal", T_world_goal, "a finite 4x4 transform")
    T0 = kin.fk(s_, q0[s_])
    length = max(float(np.linalg.norm(T1[:3, 3] - T0[:3, 3])),
                 ROT_LENGTH_M * rotation_angle(T0[:3, :3], T1[:3, :3]))
    if length < 1e-9:
        return CartesianPath(np.zeros(1), q0[s_][None, :].copy(), True, "", 0.0, 0.0,
                             T0[None].copy())
    scale = 1.0
    reason = ""
    for attempt in range(lim.max_retime + 1):
        prof = path_profile(1.0, scale * lim.vel_m_s / length, scale * lim.acc_m_s2 / length,
                            scale * lim.jerk_m_s3 / length, rate_hz)
        t = prof.t_s
        targets = line_poses(T0, T1, prof.q_rad[:, 0])
        qs = np.empty((t.size, 6))
        qs[0] = q0[s_]
        seed = {s_: q0[s_].copy(), o: q0[o]}
        dev, rot = 0.0, 0.0
        failed, held_off = "", False
        path_s = prof.q_rad[:, 0]

        prev, i = 0, 0
        for knot in _knots(t.size, lim.ik_stride):
            r = kin.ik(s_, targets[knot], seed, hold_other=True, dt_s=float(t[knot] - t[prev]))
            step = float(np.max(np.abs(r.q[s_] - qs[prev])))
            if knot - prev > 1 and step > VEL_LIMIT_RAD_S * float(t[knot] - t[prev]):
                # over the speed limit (or an IK branch jump) between the knots: solved at
                # every sample, so the speed check and the jump test see each step
                for i in range(prev + 1, knot + 1):
                    r = kin.ik(s_, targets[i], seed, hold_other=True,
                               dt_s=float(t[i] - t[i - 1]))
                    qs[i] = r.q[s_]
                    seed = {s_: r.q[s_], o: q0[o]}
                    dev, rot = max(dev, r.residual_pos_m), max(rot, r.residual_rot_rad)
                    failed, held_off = _failure(kin, r, float(path_s[i]), dev, rot, lim)
                    if failed:
                        break
            else:
                i = knot
                qs[i] = r.q[s_]
                seed = {s_: r.q[s_], o: q0[o]}
                dev, rot = max(dev, r.residual_pos_m), max(rot, r.residual_rot_rad)
                at = i
                if knot - prev > 1 and dev <= lim.max_deviation_m and rot <= lim.max_rot_error_rad:
                    j, d_pos, d_rot = _between(kin, s_, qs, targets, path_s, prev, knot)
                    if max(dev, d_pos) > dev or max(rot, d_rot) > rot:
                        at = j
                    dev, rot = max(dev, d_pos), max(rot, d_rot)
                failed, held_off = _failure(kin, r, float(path_s[at]), dev, rot, lim)
            if failed:
                break
            prev = knot
        if failed and failed.startswith("deviation") and not held_off \
                and attempt < lim.max_retime:
            reason = failed  # the IK lags the line (near a singularity): try it slower
            scale *= 0.5
            continue
        if failed:
            return CartesianPath(t[: i + 1], qs[: i + 1], False, failed, dev, rot,
                                 targets[: i + 1])
        steps = np.abs(np.diff(qs, axis=0))
        vmax = float((steps / np.diff(t)[:, None]).max())
        if vmax <= VEL_LIMIT_RAD_S * (1.0 + 1e-6):
            return CartesianPath(t, qs, True, "", dev, rot, targets)
        reason = f"joint speed {vmax:.2f} rad/s over the limit"
        jump = float(steps.max())
        if jump > MAX_JOINT_STEP_RAD:
            return CartesianPath(t, qs, False, f"{reason}: the IK jumped {jump:.2f} rad in one "
                                 "sample (a branch change no retiming smooths)", dev, rot,
                                 targets)
        scale *= 0.9 * VEL_LIMIT_RAD_S / vmax
        if scale < MIN_SPEED_SCALE:
            return CartesianPath(t, qs, False, f"{reason} even at {1 / MIN_SPEED_SCALE:.0f}x "
                                 "slower", dev, rot, targets)
    return CartesianPath(t, qs, False, reason, dev, rot, targets)
