"""Fake devices for tick-by-tick tests of skills and trees: FakeArm and FakeCamera implement
devices/client/interfaces.py exactly as the Zenoh clients do (goals answer through GoalHandles),
driven
by a FakeClock that the test advances. Scripts say what each goal does:

- arm.trajectory_script: statuses for the next trajectories (default: SUCCEEDED after the
  trajectory's duration);
- arm.close_script: "hold" (fingers stop on something, squeeze = limit), "miss" (fingers meet),
  "slip_on_move" (holds, then the next trajectory lets go);
- arm.die() drops the liveliness token and loses every running goal; arm.press_estop().
Also scripted stand-ins for the pure services (estimator, planner, motion) for unit tests of the
tree only.
"""

from __future__ import annotations

import itertools
from collections import deque
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from devices.client.interfaces import (
    ArmClient,
    ArmState,
    CameraClient,
    GoalHandle,
    GoalStatus,
    JointTrajectory,
    Side,
)
from models.geometry.world import parse_world_model
from perception.frame import Intrinsics, RGBDFrame
from skills.services import Services, TargetGraspChoice

_ids = itertools.count()

WIRE_OPENING_M = 0.0095  # fingers stopped on a 0.375 in wire
TARGET_OPENING_M = 0.045
OPEN_M = 0.114


class FakeClock:
    def __init__(self) -> None:
        self.t_s = 0.0

    def __call__(self) -> float:
        return self.t_s


@dataclass
class _Goal:
    handle: GoalHandle
    kind: str  # "trajectory" | "open" | "close" | "capture"
    end_s: float
    outcome: GoalStatus
    q_end: np.ndarray | None = None
    close: str = "hold"


class FakeArm(ArmClient):
    def __init__(self, side: Side, clock: FakeClock) -> None:
        self.side = side
        self.clock = clock
        self.q = np.zeros(6)
        self.opening_m = OPEN_M
        self.effort_N = 0.0
        self.holding = False
        self.slip_next_move = False
        self.abort_fraction = 0.0  # how far along a failing trajectory the arm gets
        self.estop = False
        self._alive = True
        self.connected = False
        self.trajectory_script: deque[GoalStatus] = deque()
        self.close_script: deque[str] = deque()
        self.goals: list[_Goal] = []
        self.sent: list[tuple[str, Any]] = []  # ("trajectory", JointTrajectory) / ("close", N)
        self.cancelled: list[str] = []

    # Device
    def connect(self) -> None:
        self.connected = True

    def disconnect(self) -> None:
        self.connected = False

    def alive(self) -> bool:
        return self._alive

    # ArmClient
    def read_state(self) -> ArmState:
        return ArmState(stamp_s=self.clock(), q_rad=self.q.copy(), qd_rad_s=np.zeros(6),
                        effort_Nm=np.zeros(6), gripper_opening_m=self.opening_m,
                        gripper_effort_N=self.effort_N, estop=self.estop)

    def send_trajectory(self, trajectory: JointTrajectory) -> GoalHandle:
        self.sent.append(("trajectory", trajectory))
        outcome = self.trajectory_script.popleft() if self.trajectory_script else \
            GoalStatus.SUCCEEDED
        return self._start("trajectory", float(trajectory.t_s[-1]), outcome,
                           q_end=np.asarray(trajectory.q_rad[-1], dtype=float))

    def send_gripper(self, command: Literal["open", "close"], max_force_N: float) -> GoalHandle:
        self.sent.append((command, max_force_N))
        close = self.close_script.popleft() if (command == "close" and self.close_script) \
            else "hold"
        goal = self._start(command, 0.5, GoalStatus.SUCCEEDED)
        self.goals[-1].close = close
        self._force = max_force_N
        return goal

    def cancel(self, handle: GoalHandle) -> None:
        self.cancelled.append(handle.goal_id)
        handle.update(GoalStatus.CANCELED, "cancelled")
        self.goals = [g for g in self.goals if g.handle is not handle]

    # fake controls
    def _start(self, kind: str, duration_s: float, outcome: GoalStatus,
               q_end: np.ndarray | None = None) -> GoalHandle:
        handle = GoalHandle(f"{self.side}-{kind}-{next(_ids)}")
        if not self._alive:
            return handle  # nobody answers: the goal stays PENDING (the guard must notice)
        if self.estop:
            handle.update(GoalStatus.REJECTED, "e-stop engaged")
            return handle
        handle.update(GoalStatus.ACTIVE)
        self.goals.append(_Goal(handle, kind, self.clock() + duration_s, outcome, q_end))
        return handle

    def step(self) -> None:
        now = self.clock()
        for goal in list(self.goals):
            if self.estop:
                goal.handle.update(GoalStatus.ABORTED, "e-stop engaged")
                self.goals.remove(goal)
                continue
            if now < goal.end_s:
                continue
            self.goals.remove(goal)
            if goal.outcome is not GoalStatus.SUCCEEDED:
                if goal.kind == "trajectory" and goal.q_end is not None:
                    self.q = self.q + self.abort_fraction * (goal.q_end - self.q)
                goal.handle.update(goal.outcome, f"scripted {goal.outcome.value}")
                continue
            if goal.kind == "trajectory" and goal.q_end is not None:
                self.q = goal.q_end
                if self.holding and self.slip_next_move:
                    self.holding, self.slip_next_move = False, False
                    self.opening_m, self.effort_N = 0.0, 0.0
            elif goal.kind == "open":
                self.opening_m, self.effort_N, self.holding = OPEN_M, 0.0, False
            elif goal.kind == "close":
                if goal.close == "miss":
                    self.opening_m, self.effort_N, self.holding = 0.0, 0.0, False
                else:
                    self.opening_m = TARGET_OPENING_M if self._force > 8.0 else WIRE_OPENING_M
                    self.effort_N, self.holding = self._force, True
                    self.slip_next_move = goal.close == "slip_on_move"
            goal.handle.update(GoalStatus.SUCCEEDED, "done", progress=1.0)

    def die(self) -> None:
        self._alive = False
        for goal in self.goals:
            goal.handle.update(GoalStatus.LOST, "device vanished")
        self.goals = []

    def press_estop(self) -> None:
        self.estop = True


def tiny_frame(stamp_s: float) -> RGBDFrame:
    K = Intrinsics(8, 6, 10.0, 10.0, 4.0, 3.0)
    return RGBDFrame(rgb=np.zeros((6, 8, 3), np.uint8), depth_mm=np.zeros((6, 8), np.uint16),
                     K_rgb=K, K_depth=K, T_rgb_depth=np.eye(4), T_world_rgb=np.eye(4),
                     stamp_s=stamp_s)


class FakeCamera(CameraClient):
    def __init__(self, clock: FakeClock, capture_s: float = 0.2) -> None:
        self.clock = clock
        self.capture_s = capture_s
        self._alive = True
        self.requests = 0
        self.drop_next = 0  # captures that are never answered
        self._pending: list[tuple[GoalHandle, float]] = []
        self._frames: dict[str, RGBDFrame] = {}

    def connect(self) -> None: ...

    def disconnect(self) -> None: ...

    def alive(self) -> bool:
        return self._alive

    def request_capture(self) -> GoalHandle:
        self.requests += 1
        handle = GoalHandle(f"capture-{next(_ids)}")
        if self.drop_next > 0:
            self.drop_next -= 1
            return handle
        if self._alive:
            self._pending.append((handle, self.clock() + self.capture_s))
        return handle

    def take_frame(self, handle: GoalHandle) -> RGBDFrame | None:
        return self._frames.pop(handle.goal_id, None)

    def step(self) -> None:
        for handle, end in list(self._pending):
            if self.clock() >= end:
                self._pending.remove((handle, end))
                self._frames[handle.goal_id] = tiny_frame(self.clock())
                handle.update(GoalStatus.SUCCEEDED, "captured", progress=1.0)

    def die(self) -> None:
        self._alive = False
        for handle, _ in self._pending:
            handle.update(GoalStatus.LOST, "device vanished")
        self._pending = []


# ---- scripted services ---------------------------------------------------------------------
def hanging_wire(offset_x: float = 0.0) -> np.ndarray:
    """A 20-node wire hanging across the target (y from +0.2 to -0.2 at x = 0.45)."""
    s = np.linspace(0.0, 1.0, 20)
    return np.column_stack([np.full(20, 0.45 + offset_x), 0.2 - 0.4 * s,
                            0.50 - 0.2 * np.sin(np.pi * s)])


WORLD = {"version": 1, "units": "m",
         "panel": {"center": [0.55, 0.0, 0.40], "size": [0.02, 0.9144, 0.6096]},
         "floor": {"z": 0.0}, "obstacles": [],
         "target": {"position": [0.53, 0.0, 0.36], "quat_wxyz": [0.0, 0.0, 0.0, 1.0],
                    "size": [0.04, 0.04, 0.04], "grasp_axis": [1.0, 0.0, 0.0]},
         "end_effector": {"width": 0.12, "height": 0.06}}


@dataclass(frozen=True)
class FakeConfidence:
    depth_fraction: float
    largest_gap_m: float = 0.01
    residual_m: float = 0.002


@dataclass(frozen=True)
class FakeEstimate:
    nodes: np.ndarray
    length_m: float
    confidence: FakeConfidence
    radius_m: float | None = None  # perception's estimate (robust); None: not estimated


@dataclass(frozen=True)
class FakeCandidate:
    grasp_index: int
    grasp_point: np.ndarray
    push_vector: np.ndarray
    force_N: float
    final_nodes: np.ndarray
    verdict: str
    margin_m: float


@dataclass(frozen=True)
class FakePlan:
    action: FakeCandidate | None
    candidates: tuple[FakeCandidate, ...]
    already_clear: bool
    other_clearance_m: float = 0.05  # what `clearance_of` says of any other wire

    def clearance_of(self, nodes_m: np.ndarray, radius_m: float) -> float:
        """As models.planning.planner.PlanResult.clearance_of, but one scripted answer for every
        wire."""
        return self.other_clearance_m


def fake_plan(n_clear: int = 3, n_collide: int = 1) -> FakePlan:
    nodes = hanging_wire()
    cands = []
    for k in range(n_clear + n_collide):
        theta = 0.1 + 0.6 * k  # 34 degrees apart, from nearly up toward -y
        push = np.array([0.0, -np.sin(theta), np.cos(theta)])  # lifting the sag
        final = nodes.copy()
        final[10] += 0.08 * push
        cands.append(FakeCandidate(10, nodes[10].copy(), push, 2.0, final,
                                   "clears" if k < n_clear else "collides", 0.05 - 0.01 * k))
    return FakePlan(cands[0] if n_clear else None, tuple(cands), False)


@dataclass
class FakeMotion:
    """Every motion is feasible (1 s, a small joint step) unless `infeasible` names it."""

    infeasible: set[str] = field(default_factory=set)  # "approach", "target:<k>", ...
    repository: tuple[str, ...] = ("top", "side", "front")
    calls: list[str] = field(default_factory=list)

    @dataclass(frozen=True)
    class Plan:
        t_s: np.ndarray
        q_rad: np.ndarray
        ok: bool
        reason: str

    def _plan(self, q0: np.ndarray, what: str) -> FakeMotion.Plan:
        self.calls.append(what)
        q1 = np.asarray(q0, dtype=float) + 0.2
        ok = what not in self.infeasible
        return FakeMotion.Plan(np.array([0.0, 1.0]), np.vstack([q0, q1]), ok,
                               "" if ok else f"{what} unreachable")

    def tool_pose(self, side: Side, q: Mapping[Side, np.ndarray]) -> np.ndarray:
        T = np.eye(4)
        T[:3, 3] = [0.3, 0.2 if side == "left" else -0.2, 0.3]
        return T

    def line(self, side: Side, q: Mapping[Side, np.ndarray], T_world_goal: np.ndarray,
             scene: Any, *, holding_wire: Side | None = None,
             grasping_target: Side | None = None,
             max_deviation_m: float | None = None) -> FakeMotion.Plan:
        return self._plan(q[side], f"{side}:line")

    def joint_move(self, side: Side, q: Mapping[Side, np.ndarray], q_goal: np.ndarray,
                   scene: Any, *, holding_wire: Side | None = None,
                   grasping_target: Side | None = None) -> FakeMotion.Plan:
        plan = self._plan(q[side], f"{side}:home")
        # a joint move ends where it was asked to: home is home (the outcome reads it)
        return FakeMotion.Plan(plan.t_s, np.vstack([plan.q_rad[0], np.asarray(q_goal, float)]),
                               plan.ok, plan.reason)

    def wire_grasp_motion(self, side: Side, q: Mapping[Side, np.ndarray], grasp: Any,
                          scene: Any) -> tuple[FakeMotion.Plan, FakeMotion.Plan, Any]:
        reach = self._plan(q[side], f"{side}:pre-grasp")
        return reach, self._plan(reach.q_rad[-1], f"{side}:approach"), grasp

    def move_wire(self, side: Side, q: Mapping[Side, np.ndarray], grasp: Any,
                  scene: Any) -> FakeMotion.Plan:
        return self._plan(q[side], f"{side}:move wire")

    def target_grasp(self, side: Side, q: Mapping[Side, np.ndarray], skip: int, scene: Any,
                     moved_wire_nodes: np.ndarray | None) -> TargetGraspChoice | None:
        feasible = [n for n in self.repository if f"target:{n}" not in self.infeasible]
        self.calls.append(f"{side}:target_grasp skip={skip}")
        if skip >= len(feasible):
            return None
        name = feasible[skip]
        approach = self._plan(q[side], f"{side}:target approach")
        reach = self._plan(approach.q_rad[-1], f"{side}:target reach")
        return TargetGraspChoice(name, approach, reach, None)


@dataclass
class FailingLines(FakeMotion):
    """A FakeMotion whose straight lines fail ("line collides") where `fails(step)` is true;
    step: the line's goal minus the tool's pose [m]."""

    fails: Callable[[np.ndarray], bool] = field(default=lambda step: False)

    def line(self, side: Side, q: Mapping[Side, np.ndarray], T_world_goal: np.ndarray,
             scene: Any, *, holding_wire: Side | None = None,
             grasping_target: Side | None = None,
             max_deviation_m: float | None = None) -> FakeMotion.Plan:
        plan = super().line(side, q, T_world_goal, scene, holding_wire=holding_wire,
                            grasping_target=grasping_target, max_deviation_m=max_deviation_m)
        step = np.asarray(T_world_goal)[:3, 3] - self.tool_pose(side, q)[:3, 3]
        if self.fails(step):
            return FakeMotion.Plan(plan.t_s, plan.q_rad, False, "line collides")
        return plan


class Script:
    """Scripted answers, consumed in order; the last one repeats."""

    def __init__(self, values: Iterable[Any]) -> None:
        self.values = list(values)
        self.calls = 0

    def next(self) -> Any:
        value = self.values[min(self.calls, len(self.values) - 1)]
        self.calls += 1
        return value


def fake_services(*, confidences: Iterable[float] = (0.9,), clear: Iterable[bool] = (False, True),
                  plans: Iterable[FakePlan] | None = None,
                  motion: FakeMotion | None = None,
                  nodes: Iterable[np.ndarray] | None = None,
                  radius_m: float | None = None) -> tuple[Services, dict[str, Script]]:
    """Services answering from scripts: each estimate takes the next depth fraction; each
    path-clear check the next boolean; each plan the next FakePlan. Allocation and the wire grasp
    are the real models (pure functions)."""
    from models.planning import (
        allocation,  # noqa: PLC0415
        wire_grasp,  # noqa: PLC0415
    )

    scripts = {"confidence": Script(confidences), "clear": Script(clear),
               "plan": Script(plans if plans is not None else [fake_plan()]),
               "nodes": Script(nodes if nodes is not None else [hanging_wire()])}
    seen: list[np.ndarray] = []  # what path_clear was asked about, in order

    def estimate(frame: RGBDFrame) -> FakeEstimate:
        return FakeEstimate(scripts["nodes"].next(), 0.45,
                            FakeConfidence(scripts["confidence"].next()), radius_m)

    def path_clear(scene: Any) -> bool:
        seen.append(np.asarray(scene.wire.nodes_m))
        return bool(scripts["clear"].next())

    services = Services(
        estimate=estimate,
        plan=lambda scene, level: scripts["plan"].next() if level == 0 else None,
        path_clear=path_clear,
        allocate=allocation.allocate,
        wire_grasp=lambda nodes, index, push, move: wire_grasp.plan_wire_grasp(
            nodes, index, push, params=wire_grasp.GraspParams(move_distance_m=move)),
        motion=motion or FakeMotion(),
    )
    scripts["clear"].seen = seen  # type: ignore[attr-defined]
    return services, scripts


class FakeWorld:
    """Fake rig + context for tick-by-tick tests: every tick advances the fake clock by `dt_s`
    and then lets the devices answer (so a 1 s trajectory takes 1 s / dt_s ticks)."""

    def __init__(self, services: Services | None = None, dt_s: float = 0.1,
                 params: Any = None, world: Mapping[str, Any] | None = None) -> None:
        """`world`: the world model's object (default WORLD, one part)."""
        from skills.context import InlineExecutor, MissionParams, Rig, SkillContext  # noqa

        self.clock = FakeClock()
        self.dt_s = dt_s
        self.arms = {"left": FakeArm("left", self.clock), "right": FakeArm("right", self.clock)}
        self.camera = FakeCamera(self.clock)
        self.rig = Rig(arms=self.arms, camera=self.camera,
                       world_model=parse_world_model(WORLD if world is None else world))
        self.scripts: dict[str, Script] = {}
        if services is None:
            services, self.scripts = fake_services()
        self.services = services
        self.ctx = SkillContext(rig=self.rig, services=services, clock=self.clock,
                                executor=InlineExecutor(), params=params or MissionParams())
        self.ctx.capture_home()
        self.hooks: list[Any] = []  # callables(world) run before each tick (fault injection)

    def step(self) -> None:
        self.clock.t_s += self.dt_s
        for arm in self.arms.values():
            arm.step()
        self.camera.step()
        for hook in list(self.hooks):
            hook(self)
