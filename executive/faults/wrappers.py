"""FAULT INJECTION (executive side): wrappers around the executive's own device clients, world
model and services that make them misbehave on purpose, armed by
executive.faults.spec.FaultSchedule.

Nothing here is used unless `--fault` asks for it; skills and trees never see these classes,
only the ArmClient / Services interfaces they implement. The rig faults go to the sim's fault
channel instead (`Injector.fire`).
"""

from __future__ import annotations

import dataclasses
import threading
import uuid
from collections.abc import Callable, Mapping, Sequence
from typing import Any, Literal

import numpy as np
import numpy.typing as npt

from devices.client.interfaces import (
    SIDES,
    ArmClient,
    ArmState,
    GoalHandle,
    GoalStatus,
    JointTrajectory,
    Side,
    SimControl,
)
from executive.faults.spec import FaultSchedule, FaultSpec
from executive.runtime.disk import RecordDisk
from models.geometry.world import WorldModel, parse_world_model
from perception.frame import RGBDFrame
from skills.context import Rig
from skills.services import Services


class FaultArmClient(ArmClient):
    """An ArmClient that can reject goals (goal_rejected) or play dead for a while, as a killed
    and restarted arm process would (arm_restart: liveliness lost, open goals LOST and stopped,
    new goals LOST, then back)."""

    def __init__(self, inner: ArmClient, clock: Callable[[], float]) -> None:
        self.inner = inner
        self.side = inner.side
        self.clock = clock
        self.reject_left = 0  # trajectory goals still to reject
        self.down_until_s: float | None = None
        self._lock = threading.Lock()
        self._open: list[tuple[GoalHandle, GoalHandle]] = []  # (ours, inner)

    def connect(self) -> None:
        self.inner.connect()

    def disconnect(self) -> None:
        self.inner.disconnect()

    def _down(self) -> bool:
        if self.down_until_s is None:
            return False
        if self.clock() >= self.down_until_s:
            self.down_until_s = None  # the process is back
            return False
        return True

    def alive(self) -> bool:
        return not self._down() and self.inner.alive()

    def read_state(self) -> ArmState | None:
        return self.inner.read_state()

    def kill(self, down_s: float) -> None:
        """The arm process dies now (its goals are lost and the arm stops) and is back after
        down_s of mission clock."""
        self.down_until_s = self.clock() + down_s
        with self._lock:
            open_goals, self._open = self._open, []
        for ours, inner in open_goals:
            self.inner.cancel(inner)
            ours.update(GoalStatus.LOST, "arm process died (injected fault arm_restart)")

    def _refused(self, status: GoalStatus, message: str) -> GoalHandle:
        handle = GoalHandle(uuid.uuid4().hex)
        handle.update(status, message)
        return handle

    def send_trajectory(self, trajectory: JointTrajectory) -> GoalHandle:
        if self._down():
            return self._refused(GoalStatus.LOST, "arm process down (injected fault arm_restart)")
        if self.reject_left:
            self.reject_left -= 1
            return self._refused(GoalStatus.REJECTED, "goal rejected (injected fault "
                                 "goal_rejected)")
        return self._wrap(self.inner.send_trajectory(trajectory))

    def send_gripper(self, command: Literal["open", "close"], max_force_N: float) -> GoalHandle:
        if self._down():
            return self._refused(GoalStatus.LOST, "arm process down (injected fault arm_restart)")
        return self._wrap(self.inner.send_gripper(command, max_force_N))

    def _wrap(self, inner: GoalHandle) -> GoalHandle:
        """Hand out the inner handle itself (its updates come from the transport); remember it
        so that a kill can turn it LOST."""
        with self._lock:
            self._open = [(o, i) for o, i in self._open if not o.snapshot().status.done]
            self._open.append((inner, inner))
        return inner

    def cancel(self, handle: GoalHandle) -> None:
        self.inner.cancel(handle)


@dataclasses.dataclass
class ServiceFaults:
    """Counters for the service-level faults; consulted on every call."""

    grasp_offset_m: float = 0.0
    grasp_left: int = 0
    estimate_offset_m: float = 0.0
    estimate_rot_deg: float = 0.0
    estimate_left: int = 0
    estimate_skip: int = 0


def faulty_services(services: Services, faults: ServiceFaults) -> Services:
    """missed_grasp: the planned wire grasp (pre-grasp, grasp, post-grasp) is moved
    `grasp_offset_m` back along the approach, so the fingers close beside the wire;
    estimate_off: the whole estimate is shifted along world x and turned about world z through
    its centroid."""

    def wire_grasp(nodes: npt.NDArray[np.float64], index: int, push: npt.NDArray[np.float64],
                   move_m: float) -> Any:
        grasp = services.wire_grasp(nodes, index, push, move_m)
        if faults.grasp_left == 0 or grasp is None or not hasattr(grasp, "approach_world"):
            return grasp
        faults.grasp_left -= 1
        shift = -faults.grasp_offset_m * np.asarray(grasp.approach_world, dtype=float)

        def moved(T_world: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
            T = np.array(T_world, dtype=float)
            T[:3, 3] += shift
            return T

        return dataclasses.replace(grasp, T_world_pregrasp=moved(grasp.T_world_pregrasp),
                                   T_world_grasp=moved(grasp.T_world_grasp),
                                   T_world_postgrasp=moved(grasp.T_world_postgrasp))

    def estimate(frame: RGBDFrame) -> Any:
        est = services.estimate(frame)
        if faults.estimate_left == 0 or not hasattr(est, "nodes"):
            return est
        if faults.estimate_skip > 0:
            faults.estimate_skip -= 1
            return est
        faults.estimate_left -= 1
        nodes = np.asarray(est.nodes, dtype=float)
        c = nodes.mean(axis=0)
        a = np.radians(faults.estimate_rot_deg)
        R = np.array([[np.cos(a), -np.sin(a), 0.0], [np.sin(a), np.cos(a), 0.0], [0, 0, 1.0]])
        out = (nodes - c) @ R.T + c + np.array([faults.estimate_offset_m, 0.0, 0.0])
        curve = np.asarray(est.curve, dtype=float) if hasattr(est, "curve") else None
        changes: dict[str, Any] = {"nodes": out}
        if curve is not None and curve.ndim == 2 and curve.shape[1] == 3:
            changes["curve"] = (curve - c) @ R.T + c + np.array([faults.estimate_offset_m, 0, 0])
        # perception's estimates are frozen dataclasses (EstimateResult names what skills read)
        return dataclasses.replace(est, **changes)  # type: ignore[type-var]

    return dataclasses.replace(services, wire_grasp=wire_grasp, estimate=estimate)


def unreachable_world(world: WorldModel, offset_m: float) -> WorldModel:
    """ik_infeasible: the target (and its panel cell) moved `offset_m` further from the robots
    along +x, out of both arms' reach: every target grasp is kinematically infeasible."""
    out = dict(world.source)
    target = dict(out["target"])  # type: ignore[call-overload]
    pos = [float(v) for v in target["position"]]
    target["position"] = [pos[0] + offset_m, pos[1], pos[2]]
    out["target"] = target
    return parse_world_model(out)


class Injector:
    """Does what a FaultSchedule fires: a rig fault over the sim's fault channel, or arming an
    executive-side wrapper."""

    def __init__(self, sim: SimControl | None, arms: Mapping[Side, FaultArmClient],
                 services: ServiceFaults, disk: RecordDisk | None = None) -> None:
        self.sim = sim
        self.arms = arms
        self.services = services
        self.disk = disk

    def sides(self, spec: FaultSpec, active: Side | None) -> tuple[Side, ...]:
        side = spec.params.get("side", "both")
        if side == "active":
            return (active,) if active is not None else SIDES
        return SIDES if side == "both" else (side,)

    def fire(self, spec: FaultSpec, active: Side | None) -> dict[str, Any]:
        p, name = spec.params, spec.name
        if spec.rig:
            if self.sim is None:
                return {"error": "no sim control: rig faults need the sim"}
            replies = []
            if name in ("gripper_slip", "arm_hung"):
                for side in self.sides(spec, active):
                    replies.append(self.sim.inject_fault(name, {**p, "side": side}))
                return {"sides": list(self.sides(spec, active)), "reply": replies[-1]}
            return {"reply": self.sim.inject_fault(name, dict(p))}
        if name == "missed_grasp":
            self.services.grasp_offset_m, self.services.grasp_left = p["offset_mm"] / 1e3, \
                p["count"]
        elif name == "estimate_off":
            self.services.estimate_offset_m = p["offset_mm"] / 1e3
            self.services.estimate_rot_deg = p["rot_deg"]
            self.services.estimate_left = p["count"]
            self.services.estimate_skip = p["skip"]
        elif name == "goal_rejected":
            for side in self.sides(spec, active):
                self.arms[side].reject_left = p["count"]
        elif name == "arm_restart":
            for side in self.sides(spec, active):
                self.arms[side].kill(p["down_s"])
            return {"sides": list(self.sides(spec, active))}
        elif name == "disk_full":
            if self.disk is None:
                return {"error": "no record disk to fill"}
            self.disk.fill(p["bytes"])
            return {"bytes_left": p["bytes"]}
        return {"armed": True}


def inject(rig: Rig, services: Services, sim: SimControl | None, specs: Sequence[FaultSpec],
           clock: Callable[[], float], disk: RecordDisk | None = None,
           ) -> tuple[Rig, Services, FaultSchedule]:
    """The rig and services a faulted mission runs on, and its schedule (a TickObserver).
    `clock`: the mission clock of `rig` (executive.runtime.tick.DeviceClock), on which a killed
    arm's down time runs. The faulted rig is `rig` with the wrapped arms and world model, every
    other field kept. `disk`: the mission record's (executive.runtime.disk), for disk_full."""
    arms = {side: FaultArmClient(rig.arm(side), clock) for side in SIDES}
    world = rig.world_model
    for spec in specs:
        if spec.name == "ik_infeasible":  # static: the world model is read before the first tick
            world = unreachable_world(world, spec.params["offset_m"])
    faulted = dataclasses.replace(rig, arms=arms, world_model=world)
    service_faults = ServiceFaults()
    injector = Injector(sim, arms, service_faults, disk)
    live = [s for s in specs if s.name != "ik_infeasible"]
    return faulted, faulty_services(services, service_faults), FaultSchedule(live, injector.fire)
