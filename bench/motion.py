"""Motion benchmark: IK, trajectories, whole grasp plans, joint-path planner success rates.

- IK on random reachable poses per arm (1,000 each; 100 with --quick): a pose is the FK of a
  uniformly random joint vector within the limits whose tool is above z = 0.05 m and whose
  collision pairs are at least 5 mm apart; IK starts from a fixed rest seed. Success = placo
  reports success and an independent FK is within 1 mm / 1 deg. Targets (issue 5): >= 99.5 %,
  median <= 3 ms. The same poses are also solved by placo from the seed alone (no closed-form
  starts), in the same run, to show what the starts buy.
- Trajectories: ruckig rest-to-rest joint moves (random pairs), and 10 cm Cartesian lines, each
  also solved with the IK at every sample (before issue 20's stride) in the same run.
- Whole grasp plan on the example scenes: wire grasp poses, reach + approach, move the wire,
  target grasp (reach, approach, extraction) while the other arm holds.
- Joint-path planner: random start/goal pairs across a planted box in front of the arm whose
  direct path is blocked; how often each stage (direct, raised waypoint, RRT-Connect) solves
  it, and failures. Each pair is also planned by the reference planner on the reference
  checker (`models.motion.reference`, before issue 20) in the same run: query times (wall and
  CPU) of both, their ratio, and whether both found the same path. Target (issue 20): a
  query in 50 ms median or less.
- Wire-grasp feasibility: all 8 push directions at a few grasp nodes, both arms.
Nothing here asserts on time.
"""

from __future__ import annotations

import math
import pathlib
import time
from collections import Counter
from typing import Any

import numpy as np
import numpy.typing as npt

from models.geometry.collision import CollisionGroup
from models.geometry.scene import load_scene
from models.motion.arm_collision import ArmCollisionChecker
from models.motion.cartesian import CartesianLimits, cartesian_line
from models.motion.path_planner import JointPathPlanner, PlannerParams
from models.motion.planner import MotionPlanner
from models.motion.reference import ReferenceArmCollisionChecker, ReferenceJointPathPlanner
from models.motion.trajectory import joint_trajectory
from models.planning.allocation import allocate
from models.planning.planner import plan_clearing
from models.planning.wire_grasp import GraspParams, plan_wire_grasp, tnb_at_node
from models.robot.arm_side import Side
from models.robot.kinematics import DualArmKinematics, IKParams, rotation_angle

NAME = "motion"
SCENES = pathlib.Path(__file__).resolve().parent.parent / "examples" / "scenes"
REST = np.array([0.0, -1.0, 1.2, 0.0, 0.5, 0.0])
SEED_Q = np.array([0.0, -0.5, 0.5, 0.0, 0.5, 0.0])


def _stats(samples_ms: list[float]) -> dict[str, float]:
    a = np.asarray(samples_ms) if samples_ms else np.zeros(1)
    return {"median_ms": round(float(np.median(a)), 4),
            "p95_ms": round(float(np.percentile(a, 95)), 4), "n": len(samples_ms)}


def _poses(kin: DualArmKinematics, side: Side, n: int,
           rng: np.random.Generator) -> list[npt.NDArray[np.float64]]:
    other: Side = "right" if side == "left" else "left"
    out: list[npt.NDArray[np.float64]] = []
    while len(out) < n:
        q = rng.uniform(kin.lower[side], kin.upper[side])
        kin.set_configuration({side: q, other: SEED_Q})
        T = kin.frame_pose(f"{side}_ee_pinch")
        if T[2, 3] > 0.05 and kin.min_distance() > 0.005:
            out.append(T)
    return out


def _ik(kin: DualArmKinematics, side: Side,
        poses: list[npt.NDArray[np.float64]]) -> dict[str, Any]:
    other: Side = "right" if side == "left" else "left"
    seed = {side: SEED_Q, other: SEED_Q}
    ok, times, reasons = 0, [], Counter[str]()
    for T in poses:
        t0 = time.perf_counter()
        r = kin.ik(side, T, seed)
        times.append((time.perf_counter() - t0) * 1e3)
        T2 = kin.fk(side, r.q[side])
        good = (np.linalg.norm(T2[:3, 3] - T[:3, 3]) <= 1e-3
                and rotation_angle(T2[:3, :3], T[:3, :3]) <= math.radians(1.0))
        if r.success and good:
            ok += 1
        else:
            reasons[r.reason.split(":")[0][:40]] += 1
    return {"success_rate": round(ok / len(poses), 4), **_stats(times),
            "failures": dict(reasons.most_common(4))}


def _grasp_plan(kin: DualArmKinematics, name: str) -> dict[str, Any]:
    scene = load_scene(SCENES / name)
    if scene.wire is None:
        return {"ok": False, "reason": "no wire"}
    t0 = time.perf_counter()
    action = plan_clearing(scene).action
    t1 = time.perf_counter()
    if action is None:
        return {"ok": False, "reason": "no clearing action"}
    gi = action.grasp_index
    move = float(np.linalg.norm(action.final_nodes[gi] - action.grasp_point))
    al = allocate(action.grasp_point, action.push_vector, move, scene.target.position_m)
    mp = MotionPlanner(kin, scene)
    t2 = time.perf_counter()
    g = plan_wire_grasp(scene.wire.nodes_m, gi, action.push_vector,
                        params=GraspParams(move_distance_m=move))
    t3 = time.perf_counter()
    q = {"left": REST.copy(), "right": REST.copy()}
    gm = mp.plan_wire_grasp_motion(al.wire_arm, q, g)  # type: ignore[arg-type]
    t4 = time.perf_counter()
    if not gm.ok or gm.grasp is None:
        return {"ok": False, "reason": gm.reason}
    q[al.wire_arm] = gm.stages[-1][1].q_end
    mv = mp.plan_move_wire(al.wire_arm, q, gm.grasp)  # type: ignore[arg-type]
    t5 = time.perf_counter()
    q[al.wire_arm] = mv.q_end
    tg = mp.plan_target_grasp(al.target_arm, q, action.final_nodes)  # type: ignore[arg-type]
    t6 = time.perf_counter()
    return {"ok": bool(mv.ok and tg.ok), "wire_arm": al.wire_arm, "target_grasp": tg.grasp_name,
            "grasps_rejected": len(tg.tried),
            "clearing_ms": round((t1 - t0) * 1e3, 1), "planner_build_ms": round((t2 - t1) * 1e3, 1),
            "wire_grasp_poses_ms": round((t3 - t2) * 1e3, 3),
            "wire_grasp_motion_ms": round((t4 - t3) * 1e3, 1),
            "move_wire_ms": round((t5 - t4) * 1e3, 1),
            "target_grasp_ms": round((t6 - t5) * 1e3, 1),
            "motion_total_ms": round((t6 - t2) * 1e3, 1)}


def _wire_grasp_feasibility(kin: DualArmKinematics, nodes_idx: tuple[int, ...]) -> dict[str, Any]:
    """Every push direction (8, 45 deg apart in N-B) at a few grasp nodes, both arms, from rest,
    on the horizontal example scene: how many wire grasps plan, and why the others do not."""
    scene = load_scene(SCENES / "horizontal_blocking.json")
    if scene.wire is None:
        return {}
    mp = MotionPlanner(kin, scene)
    nodes = scene.wire.nodes_m
    counts: Counter[str] = Counter()
    times = []
    for gi in nodes_idx:
        t, n, b, _ = tnb_at_node(nodes, gi, np.array([1.0, 0.0, 0.0]))
        for j in range(8):
            a = j * math.pi / 4.0
            g = plan_wire_grasp(nodes, gi, math.cos(a) * n + math.sin(a) * b)
            for side in ("left", "right"):
                q = {"left": REST, "right": REST}
                t0 = time.perf_counter()
                gm = mp.plan_wire_grasp_motion(side, q, g)  # type: ignore[arg-type]
                times.append((time.perf_counter() - t0) * 1e3)
                if gm.ok:
                    counts["ok"] += 1
                elif all("IK" in why for _n, why in gm.tried):
                    counts["no_ik"] += 1
                else:
                    counts["blocked"] += 1
    total = sum(counts.values())
    return {"attempts": total, "plan_rate": round(counts["ok"] / max(total, 1), 3),
            **dict(counts), **_stats(times)}


def _timed(samples_ms: list[float], cpu_ms: list[float]) -> dict[str, float]:
    return {**_stats(samples_ms), "cpu_median_ms": round(float(np.median(cpu_ms)), 4)}


def _ratio(old: dict[str, float], new: dict[str, float], key: str) -> float:
    return round(old[key] / max(new[key], 1e-9), 1)


def _planner(kin: DualArmKinematics, n: int, rng: np.random.Generator) -> dict[str, Any]:
    """Random pairs of the right arm's waist sweeps across a planted 10 cm box, whose direct
    path is blocked. Each pair is planned by today's planner (`JointPathPlanner` on the batched
    `ArmCollisionChecker`) and by the reference it replaced (`models.motion.reference`: the
    same algorithm on the placo + per-sample FCL checker), one after the other in the same run,
    waypoint-first (the default) and RRT-Connect alone; wall and CPU time per query."""
    env = CollisionGroup()
    env.make_box("floor", [0.0, 0.0, -0.5], [20.0, 20.0, 1.0])
    mid = kin.fk("right", np.array([-0.25, 0.2, 0.0, 0.0, 0.4, 0.0]))[:3, 3]
    env.make_box("box", mid, [0.10, 0.10, 0.10])
    chk = ArmCollisionChecker(kin, env)
    ref = ReferenceArmCollisionChecker(kin, env)
    planners = {"waypoint_first": (JointPathPlanner(chk), ReferenceJointPathPlanner(ref)),
                "rrt_connect_only": (
                    JointPathPlanner(chk, PlannerParams(use_waypoints=False)),
                    ReferenceJointPathPlanner(ref, PlannerParams(use_waypoints=False)))}
    counts = {k: Counter[str]() for k in planners}
    iters: dict[str, list[int]] = {k: [] for k in planners}
    same = Counter[str]()
    times: dict[str, list[float]] = {}
    edge: dict[str, list[float]] = {}
    blocked = 0
    while blocked < n:
        q0 = np.array([rng.uniform(-1.0, -0.6), rng.uniform(0.0, 0.4), rng.uniform(-0.2, 0.2),
                       0.0, 0.4, 0.0])
        q1 = q0.copy()
        q1[0] = rng.uniform(0.1, 0.5)
        if not (chk.check({"right": q0, "left": REST}).ok
                and chk.check({"right": q1, "left": REST}).ok):
            continue
        if chk.check_path("right", np.stack([q0, q1]), REST)[0]:
            continue  # only pairs whose direct path is blocked
        blocked += 1
        for name, checker in (("new", chk), ("reference", ref)):
            c0, t0 = time.process_time(), time.perf_counter()
            checker.check_path("right", np.stack([q0, q1]), REST)
            edge.setdefault(f"{name}_wall", []).append((time.perf_counter() - t0) * 1e3)
            edge.setdefault(f"{name}_cpu", []).append((time.process_time() - c0) * 1e3)
        for key, (new, old) in planners.items():
            paths = []
            for name, planner in (("new", new), ("reference", old)):
                c0, t0 = time.process_time(), time.perf_counter()
                path = planner.plan("right", q0, q1, REST)
                times.setdefault(f"{key}_{name}_wall", []).append(
                    (time.perf_counter() - t0) * 1e3)
                times.setdefault(f"{key}_{name}_cpu", []).append(
                    (time.process_time() - c0) * 1e3)
                paths.append(path)
            counts[key][paths[0].method] += 1
            iters[key].append(paths[0].iterations)
            same[key] += (paths[0].method == paths[1].method
                          and np.array_equal(paths[0].waypoints, paths[1].waypoints))
    out: dict[str, Any] = {"blocked_pairs": n}
    for key in planners:
        new_t = _timed(times[f"{key}_new_wall"], times[f"{key}_new_cpu"])
        old_t = _timed(times[f"{key}_reference_wall"], times[f"{key}_reference_cpu"])
        out[key] = {"success_rate": round(1 - counts[key]["failed"] / n, 3),
                    "by_method": dict(counts[key]),
                    "median_iterations": float(np.median(iters[key])),
                    "new": new_t, "reference": old_t,
                    "speedup_median": _ratio(old_t, new_t, "median_ms"),
                    "speedup_p95": _ratio(old_t, new_t, "p95_ms"),
                    "same_path_as_reference": f"{same[key]}/{n}"}
    new_e = _timed(edge["new_wall"], edge["new_cpu"])
    old_e = _timed(edge["reference_wall"], edge["reference_cpu"])
    out["check_path_of_the_blocked_direct_sweep"] = {
        "new": new_e, "reference": old_e, "speedup_median": _ratio(old_e, new_e, "median_ms"),
        "speedup_p95": _ratio(old_e, new_e, "p95_ms")}
    return out


def run(quick: bool) -> dict[str, Any]:
    rng = np.random.default_rng(0)
    kin = DualArmKinematics()
    placo_only = DualArmKinematics(params=IKParams(analytic_starts=False))
    n = 100 if quick else 1000
    out: dict[str, Any] = {"ik": {}, "ik_placo_from_seed_only": {}}
    for side in ("left", "right"):
        poses = _poses(kin, side, n, rng)
        out["ik"][side] = _ik(kin, side, poses)
        out["ik_placo_from_seed_only"][side] = _ik(placo_only, side, poses[: max(n // 5, 20)])
    traj_ms = []
    for _ in range(50 if quick else 500):
        a, b = rng.uniform(-2.0, 2.0, 6), rng.uniform(-2.0, 2.0, 6)
        t0 = time.perf_counter()
        joint_trajectory(a, b)
        traj_ms.append((time.perf_counter() - t0) * 1e3)
    out["joint_trajectory_incl_100Hz_sampling"] = _stats(traj_ms)
    # the same lines with the IK at every 5th sample (the default) and at every sample (the
    # line as first built), alternated, so their ratio is measured in one run
    line_ms: dict[int, list[float]] = {5: [], 1: []}
    worst_mm: dict[int, float] = {5: 0.0, 1: 0.0}
    q = {"left": SEED_Q, "right": SEED_Q}
    T0 = kin.fk("right", SEED_Q)
    for _ in range(5 if quick else 20):
        T1 = T0.copy()
        T1[:3, 3] += rng.uniform(-0.07, 0.07, 3)
        for stride in (5, 1):
            t0 = time.perf_counter()
            path = cartesian_line(kin, "right", q, T1,  # type: ignore[arg-type]
                                  CartesianLimits(ik_stride=stride))
            line_ms[stride].append((time.perf_counter() - t0) * 1e3)
            worst_mm[stride] = max(worst_mm[stride], 1e3 * path.max_deviation_m)
    out["cartesian_line_10cm"] = {**_stats(line_ms[5]),
                                  "max_deviation_mm": round(worst_mm[5], 4)}
    out["cartesian_line_10cm_ik_every_sample"] = {**_stats(line_ms[1]),
                                                  "max_deviation_mm": round(worst_mm[1], 4)}
    out["cartesian_line_speedup"] = round(
        float(np.median(line_ms[1])) / max(float(np.median(line_ms[5])), 1e-9), 2)
    out["grasp_plan"] = {nm: _grasp_plan(kin, nm) for nm in
                         ("horizontal_blocking.json", "vertical_blocking.json")}
    out["joint_path_planner"] = _planner(kin, 5 if quick else 30, rng)
    out["wire_grasp_feasibility"] = _wire_grasp_feasibility(kin, (9,) if quick else (6, 9, 12))
    out["targets"] = {"ik_success_rate": 0.995, "ik_median_ms": 3.0,
                      "joint_path_planner_median_ms": 50.0}
    return out
