"""A small damped-least-squares IK on the rig's own MuJoCo model.

Only for the rig's tests, benchmark and snapshot poses (an IK-free way to place the real arm);
the robot's planners use models/robot/kinematics.py (placo). Works on a private MjData, so it never
disturbs the simulation.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from devices.client.interfaces import ARM_JOINTS, JointTrajectory


@dataclass(frozen=True)
class IKSolution:
    q: np.ndarray  # (6,)
    pos_err_m: float
    rot_err_rad: float
    ok: bool


def _rot_err(R_goal: np.ndarray, R: np.ndarray) -> np.ndarray:
    """Axis-angle vector (world frame) taking R to R_goal."""
    E = R_goal @ R.T
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, E.ravel())
    vec = np.zeros(3)
    mujoco.mju_quat2Vel(vec, quat, 1.0)
    return vec


class ArmIK:
    def __init__(self, model: mujoco.MjModel, side: str) -> None:
        self.model = model
        self.data = mujoco.MjData(model)
        jids = [model.joint(f"{side}_{j}").id for j in ARM_JOINTS]
        self.qadr = np.array([model.jnt_qposadr[j] for j in jids])
        self.dadr = np.array([model.jnt_dofadr[j] for j in jids])
        self.lo = model.jnt_range[jids, 0]
        self.hi = model.jnt_range[jids, 1]
        self.body = model.body(f"{side}_ee_pinch").id

    def fk(self, q: np.ndarray) -> np.ndarray:
        self.data.qpos[self.qadr] = q
        mujoco.mj_kinematics(self.model, self.data)
        T = np.eye(4)
        T[:3, :3] = self.data.xmat[self.body].reshape(3, 3)
        T[:3, 3] = self.data.xpos[self.body]
        return T

    def solve(self, T_goal: np.ndarray, q_seed: np.ndarray, iters: int = 200,
              damping: float = 1e-3) -> IKSolution:
        q = np.clip(np.array(q_seed, dtype=float), self.lo, self.hi)
        jacp = np.zeros((3, self.model.nv))
        jacr = np.zeros((3, self.model.nv))
        err = np.zeros(6)
        for _ in range(iters):
            T = self.fk(q)
            err[:3] = T_goal[:3, 3] - T[:3, 3]
            err[3:] = _rot_err(T_goal[:3, :3], T[:3, :3])
            if np.linalg.norm(err[:3]) < 1e-6 and np.linalg.norm(err[3:]) < 1e-5:
                break
            mujoco.mj_comPos(self.model, self.data)
            mujoco.mj_jacBody(self.model, self.data, jacp, jacr, self.body)
            J = np.vstack([jacp[:, self.dadr], jacr[:, self.dadr]])
            dq = J.T @ np.linalg.solve(J @ J.T + damping * np.eye(6), err)
            q = np.clip(q + np.clip(dq, -0.3, 0.3), self.lo, self.hi)
        T = self.fk(q)
        pe = float(np.linalg.norm(T_goal[:3, 3] - T[:3, 3]))
        re = float(np.linalg.norm(_rot_err(T_goal[:3, :3], T[:3, :3])))
        return IKSolution(q, pe, re, pe < 1e-4 and re < 1e-3)

    def line(self, T_from: np.ndarray, T_to: np.ndarray, q_seed: np.ndarray, duration_s: float,
             n: int = 20) -> tuple[JointTrajectory, bool]:
        """A straight Cartesian line (fixed orientation of T_to) as a joint trajectory."""
        qs, ok, q = [], True, q_seed
        for s in np.linspace(0.0, 1.0, n + 1)[1:]:
            T = T_to.copy()
            T[:3, 3] = (1 - s) * T_from[:3, 3] + s * T_to[:3, 3]
            sol = self.solve(T, q)
            ok &= sol.ok
            q = sol.q
            qs.append(q)
        t = np.linspace(duration_s / n, duration_s, n)
        return JointTrajectory(t, np.array(qs)), ok


def joint_move(q_from: np.ndarray, q_to: np.ndarray, speed_rad_s: float = 0.8,
               n: int = 20) -> JointTrajectory:
    """A smooth (cosine-blended) joint-space move from q_from to q_to."""
    dist = float(np.max(np.abs(q_to - q_from)))
    duration = max(0.5, 1.6 * dist / speed_rad_s)
    s = np.linspace(0.0, 1.0, n + 1)[1:]
    blend = 0.5 - 0.5 * np.cos(np.pi * s)
    q = q_from + blend[:, None] * (q_to - q_from)
    return JointTrajectory(s * duration, q)
