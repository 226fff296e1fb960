"""What every skill is given: the rig's typed device clients, the pure services (perception,
planner, motion) as injectable callables, the mission parameters, an injected clock and an
executor for computations that must not run inside a tick."""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from concurrent.futures import Executor, Future
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from devices.client.interfaces import SIDES, ArmClient, ArmState, CameraClient, Side
from models.errors import InputError
from models.geometry.scene import Scene
from models.geometry.world import WorldModel
from models.mission_file import MissionFile
from models.wire.reach import ReachLimits
from skills.services import Services


def other_side(side: Side) -> Side:
    return "right" if side == "left" else "left"


@dataclass(frozen=True)
class Rig:
    """The devices a mission uses: one client per arm, the camera and the rig's world model
    (parsed once, at connect: models.geometry.world.parse_world_model)."""

    arms: Mapping[Side, ArmClient]
    camera: CameraClient
    world_model: WorldModel

    def __post_init__(self) -> None:
        if set(self.arms) != set(SIDES):
            raise InputError("rig.arms", sorted(self.arms), "exactly 'left' and 'right'")

    def arm(self, side: Side) -> ArmClient:
        return self.arms[side]

    def devices(self) -> dict[str, ArmClient | CameraClient]:
        return {"left": self.arms["left"], "right": self.arms["right"], "camera": self.camera}

    def joint_state(self) -> dict[Side, npt.NDArray[np.float64]] | None:
        """Both arms' latest joint positions, or None until both have published."""
        states: dict[Side, ArmState | None] = {s: self.arms[s].read_state() for s in SIDES}
        if any(st is None for st in states.values()):
            return None
        return {s: np.asarray(st.q_rad, dtype=float) for s, st in states.items() if st}


@dataclass(frozen=True)
class GraspCheck:
    """A closed gripper holds something when its fingers stopped apart and it squeezes."""

    min_opening_m: float = 0.003  # below this the fingers met: nothing between them
    max_opening_m: float = 0.040  # above this the fingers never closed on the wire
    min_effort_fraction: float = 0.3  # of the commanded force limit


@dataclass(frozen=True)
class EstimateQuality:
    """When an estimate is good enough to act on (perception.confidence.Confidence fields)."""

    min_depth_fraction: float = 0.6  # of the wire's length backed by valid depth
    max_gap_m: float = 0.10  # largest stretch without depth [m]
    max_residual_m: float = 0.01  # RMS distance of the cloud from the curve [m]


@dataclass(frozen=True)
class MissionParams:
    gripper_force_N: float = 5.0  # wire grasp force limit (thickness unknown beforehand)
    target_force_N: float = 10.0
    quality: EstimateQuality = EstimateQuality()
    # while an arm holds the wire its arm hides a stretch of it: a gap of up to 0.2 m and 40 %
    # depth coverage are expected there (measured: such estimates are within 0.1-0.2 in)
    held_quality: EstimateQuality = EstimateQuality(min_depth_fraction=0.4, max_gap_m=0.20,
                                                    max_residual_m=0.01)
    min_confidence: float = 0.5  # estimate_good threshold when the confidence is a number
    wire_radius_m: float = 0.00635  # for planning and collision checks: the thickest rig wire
                                    # (0.5 in); the thickness is not estimated
    wire_check: GraspCheck = GraspCheck()
    target_check: GraspCheck = GraspCheck(min_opening_m=0.010, max_opening_m=0.110,
                                          min_effort_fraction=0.3)
    min_move_m: float = 0.02  # the wire arm moves the grasp point at least this far [m]
    # a candidate's move as made must leave its (scaled) predicted wire at least this clear of
    # the target's path [m] (negative: at most that far into it): the scaled prediction and the
    # wire seen after a move agree on clear / blocked within about 5 mm (docs/decisions.md)
    executed_clearance_m: float = -0.005
    # after a move that leaves the wire seen at most this far inside the target's path [m],
    # the motion planner looks for the target arm's way past it in 3D (skills/target_reachable)
    near_miss_m: float = 0.015
    max_move_m: float = 0.15  # and at most this far (toward the planner's predicted rest)
    taut_fraction: float = 0.92  # never pull either span past this fraction of its length
    # refuse at once where the shortest route around the target's path needs more than this of
    # the estimated wire (skills.clearable). Above the taut limit: the mission's tolerances
    # (a wire 5 mm into the path, the limit applied to the perceived length) cleared wires
    # needing 92.4 and 93.1 % (21-trial realistic run at 8061425, which refused at 92 % and so
    # refused the 93.1 % one); every wire needing 95.7 % or more failed
    refuse_fraction: float = 0.95
    # the clearing search finding nothing new on this many estimates in a row ends the
    # mission's attempts (skills.refused): refused when nothing moved, else the safe abort
    give_up_after_exhausted: int = 2
    move_strain_budget: float = 0.16  # models.wire.strain's predicted bending strain of a move
    # (with the 0.5 in radius) at most this: the rig measured 1.5-1.7x less than predicted,
    # so ~0.10 real against the 0.125 damage limit (docs/mission.md, "Strain budget")
    # a plan made earlier in the mission (Allocate's) is executed as planned while both arms
    # are within this of its start [rad, every joint]; else it is planned again. It is the
    # arms' goal tolerance: a plan that follows another starts within it (skills.arm_ops
    # run_plan blends the rest)
    plan_reuse_tolerance_rad: float = 0.01

    def reach_limits(self) -> ReachLimits:
        """The move limits above as the planner's reach search takes them (models.wire.reach)."""
        return ReachLimits(self.max_move_m, self.taut_fraction, self.move_strain_budget)

    # a move of the wire stops where the force on the hand passes this [N] (from the joint
    # efforts, models.robot.hand_wrench; skills.move_wire.PullStopOp). None (the default): no
    # stop, the peak is only reported: the force's size does not tell a taut wire from a stiff
    # one being bent, and while the arm moves the estimate reads its dynamics too
    # (docs/decisions.md, "Pull limit")
    max_pull_N: float | None = None
    # while one arm holds the wire still and the other reaches for or pulls out the target,
    # a rise of the pull on the still wire hand above this [N] stops the moving arm and fails
    # the step (skills.drag_watch): it drags the wire. Still, the hand reads its wire steadily
    # (rises of at most 0.1 N over 12 reaches and extractions that touched nothing; a span
    # pulled to the verdict's 10 N tension would pass it). None: watched and reported only
    max_drag_rise_N: float | None = 5.0
    loaded_tolerance_rad: float = 0.05  # a move with the wire that stops this near its goal
                                        # (the wire pulls back) still counts as done
    wire_slowdown: float = 1.0  # >1 drags the wire slower than planned (same path)
    carry_slowdown: float = 3.0  # the target is carried home at 1/3 of the planned speed
    released_slowdown: float = 3.0  # the hand that let go of the wire goes home at this
                                    # fraction of the planned speed: its open fingers leave
                                    # the wire on the way
    retreat_m: float = 0.06  # back-off along the tool's approach axis after a release
    # the release backs off (after the yield); False: it leaves the wire to the way home, whose
    # own retreat (skills.go_home retreat_if_stuck) backs off only where home is refused
    release_back_off: bool = True
    # the open wire hand yields to a wire pushing it harder than this [N] (skills.yield_wire),
    # at most yield_steps times, each a line along the push of (push / stiffness), at most
    # yield_step_m; 0 steps: no yield
    yield_pull_N: float = 2.0
    yield_steps: int = 3
    yield_step_m: float = 0.03
    yield_stiffness_N_m: float = 400.0
    unload_m: float = 0.04  # before it: the wire taken back this far of its move (skills.release)
    unload_deviation_m: float = 0.006  # off its line [m], as models.motion's wire move line
    extract_m: float = 0.22  # how far the target is pulled out along its grasp axis: its depth
                             # and clear of where the wire springs back when released
    extract_short_m: float = 0.12  # the fallback when that line cannot be planned or stops
    # the final look confirms the wire at least this far (plus the planning radius) from both
    # tool centres [m]: not left on a gripper or on the part held there
    wire_off_arm_m: float = 0.03
    capture_timeout_s: float = 10.0  # [s] on the mission clock
    settle_s: float = 0.5  # still arms for this long before a capture [s, mission clock]
    motion_timeout_s: float = 60.0  # [s] per motion skill, on the mission clock
    resense_attempts: int = 3  # sense + estimate until the estimate is good
    grasp_retries: int = 2  # attempts with the allocated arm before swapping arms
    candidate_attempts: int = 4  # candidates tried before the mission gives up
    plan_attempts: int = 6  # per attempt: candidates allocated (no re-sense) until one has a
                            # feasible arm assignment
    # [s, SkillContext.compute_clock: CPU] one candidate's allocation (its variants x roles x
    # motion plans) stops trying after this: a failing allocation took 30 - 110 s before
    allocation_budget_s: float = 5.0
    target_grasp_attempts: int = 3  # entries of the grasp repository tried
    home_q: Mapping[Side, npt.NDArray[np.float64]] | None = None  # None: the start pose


class InlineExecutor(Executor):
    """Runs a submitted call at once (unit tests: a tick-by-tick test stays deterministic)."""

    def submit(self, fn: Callable[..., Any], /, *args: Any, **kwargs: Any) -> Future[Any]:
        fut: Future[Any] = Future()
        try:
            fut.set_result(fn(*args, **kwargs))
        except Exception as exc:  # noqa: BLE001 - handed to the skill through the future
            fut.set_exception(exc)
        return fut


@dataclass
class SkillContext:
    rig: Rig
    services: Services
    clock: Callable[[], float]  # mission clock [s]: sim time or monotonic, never read in tests
    executor: Executor
    params: MissionParams = field(default_factory=MissionParams)
    home_q: dict[Side, npt.NDArray[np.float64]] = field(default_factory=dict)
    # [s] what the computations on the executor budget their own time with: the CPU time of
    # the thread that runs them (they run on one executor thread), which waiting for a core on
    # a loaded machine does not inflate; on the wall clock a loaded run cut allocations that an
    # idle one completes, and its decisions changed with the load. A test injects its own
    compute_clock: Callable[[], float] = time.thread_time
    # the user's mission file (models.mission_file): the parts a maintenance mission takes, in
    # order (None: every part of the world model, in its order); other trees ignore it
    mission: MissionFile | None = None

    def wire_scene(self, nodes_m: npt.ArrayLike) -> Scene:
        """The world model with this wire (N, 3) [m] in it, at the mission's planning radius:
        the scene every plan and check takes."""
        return self.rig.world_model.scene_with_wire(nodes_m, self.params.wire_radius_m)

    def away_from_home(self, keep: Side | None = None) -> dict[Side, float] | None:
        """Each arm (but `keep`) further than `loaded_tolerance_rad` from its home pose, with its
        largest joint offset [rad]; {} when both are home, None when unknown (no joint state
        or no home pose)."""
        q = self.rig.joint_state()
        if q is None or not self.home_q:
            return None
        tol = self.params.loaded_tolerance_rad
        offsets = {s: float(np.max(np.abs(q[s] - self.home_q[s]))) for s in SIDES if s != keep}
        return {s: d for s, d in offsets.items() if d > tol}

    def capture_home(self) -> None:
        """Remember where the arms start: go_home returns there unless params.home_q is set."""
        if self.params.home_q is not None:
            self.home_q = {s: np.asarray(self.params.home_q[s], dtype=float) for s in SIDES}
            return
        q = self.rig.joint_state()
        if q is not None:
            self.home_q = q
