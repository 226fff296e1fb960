"""Closed-form inverse kinematics of one ViperX 300s arm, used to seed the placo solver.

The arm is a waist (z), a planar shoulder-elbow pair (y, y) and a spherical wrist: the
forearm-roll (x), wrist-angle (y) and wrist-rotate (x) axes all pass through the wrist-angle
joint. So the wrist centre follows from the tool pose, the first three joints from the wrist
centre (two waist branches x two elbow branches), and the last three from the remaining rotation
as x-y-x Euler angles (two wrist branches): up to 8 solutions. Geometry from `rig.md` (the
URDF generator's joint table). Angles are wrapped into the joint limits and, among equivalent
representations (+-2 pi), the one nearest the reference configuration is kept.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from models.robot.generate_urdf import ARM_JOINTS, PINCH_X_M

_J = {j.name: j for j in ARM_JOINTS}
SHOULDER_Z_M = _J["waist"].xyz[2] + _J["shoulder"].xyz[2]  # base -> shoulder axis
UPPER_A_M, UPPER_B_M = _J["elbow"].xyz[0], _J["elbow"].xyz[2]  # shoulder -> elbow (x, z)
FOREARM_M = _J["forearm_roll"].xyz[0] + _J["wrist_angle"].xyz[0]  # elbow -> wrist centre
WRIST_TO_TOOL_M = _J["wrist_rotate"].xyz[0] + PINCH_X_M  # wrist centre -> pinch, along x_tool
L1_M = math.hypot(UPPER_A_M, UPPER_B_M)
BETA_RAD = math.atan2(UPPER_A_M, UPPER_B_M)
LOWER = np.array([j.lower for j in ARM_JOINTS])
UPPER = np.array([j.upper for j in ARM_JOINTS])
REACH_MAX_M = L1_M + FOREARM_M  # shoulder -> wrist centre, fully stretched


def _wrap_near(angle: float, ref: float, lo: float, hi: float) -> float | None:
    """The representation angle + 2 pi k inside [lo, hi] nearest ref, or None."""
    best: float | None = None
    for k in (-2, -1, 0, 1, 2):
        a = angle + 2.0 * math.pi * k
        if lo - 1e-9 <= a <= hi + 1e-9 and (best is None or abs(a - ref) < abs(best - ref)):
            best = min(max(a, lo), hi)
    return best


def _rot_y(a: float) -> npt.NDArray[np.float64]:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _rot_z(a: float) -> npt.NDArray[np.float64]:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def analytic_ik(
    T_base_tool: npt.NDArray[np.float64], q_ref: npt.NDArray[np.float64]
) -> tuple[list[npt.NDArray[np.float64]], float]:
    """Solutions within joint limits, nearest to q_ref first, and the wrist-centre reach
    deficit [m] (> 0 when the pose is out of reach; 0 when reachable)."""
    R = T_base_tool[:3, :3]
    w = T_base_tool[:3, 3] - WRIST_TO_TOOL_M * R[:, 0]
    rho = math.hypot(w[0], w[1])
    h = w[2] - SHOULDER_Z_M
    sols: list[npt.NDArray[np.float64]] = []
    deficit = math.inf
    waists = [(math.atan2(w[1], w[0]), rho), (math.atan2(w[1], w[0]) + math.pi, -rho)]
    if rho < 1e-9:  # wrist centre above the waist axis: keep the reference waist
        waists = [(float(q_ref[0]), 0.0)]
    for q0, r in waists:
        d2 = r * r + h * h
        c_g = (d2 - L1_M**2 - FOREARM_M**2) / (2.0 * L1_M * FOREARM_M)
        deficit = min(deficit, max(0.0, math.sqrt(d2) - REACH_MAX_M,
                                   abs(L1_M - FOREARM_M) - math.sqrt(d2)))
        if abs(c_g) > 1.0 + 1e-12:
            continue
        g0 = math.acos(min(max(c_g, -1.0), 1.0))
        for g in (g0, -g0) if g0 > 1e-12 else (g0,):
            phi1 = math.atan2(r, h) - math.atan2(FOREARM_M * math.sin(g),
                                                 L1_M + FOREARM_M * math.cos(g))
            q1 = phi1 - BETA_RAD
            q2 = g - math.pi / 2.0 + BETA_RAD
            Rw = (_rot_z(q0) @ _rot_y(q1 + q2)).T @ R  # = Rx(q3) Ry(q4) Rx(q5)
            c4 = min(max(float(Rw[0, 0]), -1.0), 1.0)
            b0 = math.acos(c4)
            wrists: list[tuple[float, float, float]]
            if math.sin(b0) < 1e-9:  # wrist singular: only q3 + q5 (or q3 - q5) is fixed
                q3 = float(q_ref[3])
                total = math.atan2(float(Rw[2, 1]), float(Rw[1, 1]))
                wrists = [(q3, b0, total - q3 if c4 > 0 else q3 - total)]
            else:
                a = math.atan2(float(Rw[1, 0]), -float(Rw[2, 0]))
                c = math.atan2(float(Rw[0, 1]), float(Rw[0, 2]))
                wrists = [(a, b0, c), (a + math.pi, -b0, c + math.pi)]
            for q3, q4, q5 in wrists:
                raw = (q0, q1, q2, q3, q4, q5)
                q = [_wrap_near(v, float(q_ref[i]), LOWER[i], UPPER[i]) for i, v in enumerate(raw)]
                if all(v is not None for v in q):
                    sols.append(np.array(q, dtype=np.float64))
    if sols:
        deficit = 0.0
    sols.sort(key=lambda s: float(np.sum((s - q_ref) ** 2)))
    return sols, deficit
