"""Assembling a mission on connected devices, written once: `wireclear mission run` (and `demo`,
the fault matrix and the mission benchmark through it) and every evaluation trial run their
missions through `run_on_devices`.

From the connected `launch.Devices`: the skills' Rig (once both arms have published a state and
every device is alive), the mission parameters (the evaluation's gate `none` drops the
estimate-quality gate), the real services, the faults if any are asked for (executive-side
wrappers and a schedule, executive.faults), a single-worker executor for the computations and
the device clock; then `run_mission`, and the faults that fired added to the record's
result.json.
"""

from __future__ import annotations

import dataclasses
import json
import logging
import pathlib
import time
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import Executor
from dataclasses import dataclass, field
from typing import Any

from executive.faults.spec import FaultSchedule, FaultSpec
from executive.faults.wrappers import inject
from executive.runtime.disk import RecordDisk
from executive.runtime.errors import RigUnavailable
from executive.runtime.launch import Devices
from executive.runtime.lockstep import LockstepPacer, TrackedExecutor, WorkClock
from executive.runtime.mcap_record import Sink
from executive.runtime.mission import MissionResult, run_mission
from executive.runtime.record import write_json_atomic
from executive.runtime.tick import DeviceClock, TickObserver
from models.geometry.world import WorldModel, parse_world_model
from models.mission_file import MissionFile
from skills.bindings import default_services
from skills.context import EstimateQuality, MissionParams, Rig, SkillContext
from skills.services import Services

log = logging.getLogger("wireclear.executive")

STATE_TIMEOUT_S = 10.0


@dataclass(frozen=True)
class MissionOptions:
    """Everything about one mission but the devices it runs on."""

    tree: str  # trees.registry name
    scenario: str  # the record's label: the sim's scenario spec, or the rig's endpoint
    runs_root: pathlib.Path  # the record goes to runs_root/<time>-<scenario>/
    method: str = "robust"  # perception method
    gate: str = "mission"  # "none": act on every estimate (no estimate-quality gate)
    # the record's start line: "method", then these keys, then "faults" when there are any
    header: Mapping[str, Any] = field(default_factory=dict)
    faults: Sequence[FaultSpec] = ()
    observers: Sequence[TickObserver] = ()  # after the record's own, before the fault schedule
    live: bool = False  # print the tree's status as it ticks (in place on a terminal)
    # serve the record's channels live (executive.runtime.live.LiveServer, `--live`)
    live_server: Sink | None = None
    max_wall_s: float = 600.0  # halt the mission after this much wall time
    # the world model from the user's world file; None: the one the rig serves (`world` key)
    world: WorldModel | None = None
    # the user's mission file (models.mission_file): the parts a maintenance mission takes
    mission: MissionFile | None = None


def mission_params(gate: str) -> MissionParams:
    """The mission's parameters; gate `none` acts on every estimate, as the thesis did."""
    if gate == "none":
        anything = EstimateQuality(min_depth_fraction=0.0, max_gap_m=float("inf"),
                                   max_residual_m=float("inf"))
        return MissionParams(quality=anything, held_quality=anything, min_confidence=0.0)
    return MissionParams()


def wait_for_state(rig: Rig, timeout_s: float = STATE_TIMEOUT_S) -> None:
    """Before the first tick (not inside one): both arms have published a state and every
    device's liveliness token has been seen (else the guard's first tick would read "not yet
    seen" as "lost": a race under load)."""
    deadline = time.monotonic() + timeout_s
    while rig.joint_state() is None or not all(d.alive() for d in rig.devices().values()):
        if time.monotonic() > deadline:
            dead = [n for n, d in rig.devices().items() if not d.alive()]
            raise RigUnavailable(f"rig: no arm state within {timeout_s:g} s"
                                 if rig.joint_state() is None else
                                 f"rig: no liveliness from {', '.join(dead)} within "
                                 f"{timeout_s:g} s")
        time.sleep(0.02)


def mission_services(method: str, world: WorldModel,
                     params: MissionParams | None = None) -> Services:
    """The services a mission runs with: perception by `method`, the clearing planner and motion
    planning, bound to the rig's world model. The evaluation re-plans with them too."""
    return default_services(method, world=world, params=params)


def skill_context(devices: Devices, method: str, params: MissionParams,
                  faults: Sequence[FaultSpec], executor: Executor,
                  world: WorldModel | None = None,
                  compute_clock: Callable[[], float] | None = None,
                  disk: RecordDisk | None = None,
                  ) -> tuple[SkillContext, FaultSchedule | None]:
    """What the skills are given, and the fault schedule (None without faults). With
    `mission_services`, the one place in the executive that builds a mission's Rig, services and
    SkillContext."""
    # the world model is parsed once, here at connect: a malformed one is an InputError naming
    # the field, before anything moves
    if world is None:
        world = parse_world_model(devices.world_model)
    rig = Rig(arms=devices.arms, camera=devices.camera, world_model=world)
    wait_for_state(rig)
    services = mission_services(method, world, params)
    schedule = None
    if faults:
        rig, services, schedule = inject(rig, services, devices.sim, faults, DeviceClock(rig),
                                         disk)
    ctx = SkillContext(rig=rig, services=services, clock=DeviceClock(rig), executor=executor,
                       params=params)
    if compute_clock is not None:
        ctx = dataclasses.replace(ctx, compute_clock=compute_clock)
    return ctx, schedule


def run_on_devices(devices: Devices, options: MissionOptions) -> MissionResult:
    """Run one mission on connected devices. The sim's verdict is not read here: the caller
    adds it (executive.evaluation.verdict), so the runtime reads only what a real rig gives."""
    header: dict[str, Any] = {"method": options.method, **options.header}
    observers = list(options.observers)
    link = devices.lockstep
    disk = RecordDisk()  # the record's; the disk_full fault fills it
    # one worker: a skill's computations run one at a time, never inside a tick
    with TrackedExecutor() as pool:
        sleep: Callable[[float], None] = time.sleep
        compute_clock: Callable[[], float] | None = None
        if link is not None:
            link.sync()  # the arms' states, before wait_for_state
            sleep, compute_clock = LockstepPacer(link, pool), WorkClock()
            header["lockstep"] = True
        ctx, schedule = skill_context(devices, options.method, mission_params(options.gate),
                                      options.faults, pool, options.world, compute_clock,
                                      disk)
        if options.mission is not None:
            ctx = dataclasses.replace(ctx, mission=options.mission)
        if schedule is not None:
            observers.append(schedule)
            header["faults"] = [f.text() for f in options.faults]
        result = run_mission(options.tree, ctx, runs_root=options.runs_root,
                             scenario=options.scenario, header=header,
                             live=options.live, live_server=options.live_server,
                             observers=observers,
                             max_wall_s=options.max_wall_s, sleep=sleep, disk=disk)
    if schedule is not None:
        add_fault_report(result, schedule)
    return result


def add_fault_report(result: MissionResult, schedule: FaultSchedule) -> None:
    """The faults that fired (and those that never did) in the result and its result.json."""
    result.extra["faults"] = schedule.report()
    path = result.record / "result.json"
    if not path.exists():  # refused by a full disk (record_lost): the result carries them
        return
    try:
        write_json_atomic(path, {**json.loads(path.read_text()), "faults": result.extra["faults"]})
    except OSError as exc:
        log.warning("faults not added to %s: %s", path, exc)
