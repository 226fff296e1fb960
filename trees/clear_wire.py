"""clear_wire: the mission. See docs/mission.md for the diagram and the policy.

    guard (devices alive, no e-stop; checked every tick)
    mission or safe abort
      mission
        next candidate (Retry)
          attempt: not refused before? (a refusal ends the retries)
                   perceive (re-sense on poor estimate)
                   path clear already? -> skip clearing
                   or clearable at all? (else refuse: nothing can clear it), then clear it:
                                simulate (best untried candidate) and allocate, retried on
                                the same estimate until a candidate has an arm assignment,
                                grasp wire (retry, then swap arms),
                                move wire and verify (re-sense, path clear)
                                or put back (release, look at the wire, arm out of the
                                camera's view so the re-sense sees the whole wire) and fail
          take the target: grasp target (Retry through the grasp repository)
                           or put the wire back (release, look at the wire, both arms
                           home) and fail
        extract target (0.22 m, else a shorter line and then carry the target home, best
        effort: out of the wire's swing back), release the wire, look at it (best effort:
        the park plans against where it is), park the wire arm (best effort: the part home
        first where it boxes the wire arm in); confirm: the wire as last seen well since the
        release is off the part and both tools (seen by neither look: the part home, look
        again), else FAILURE; then the part home (best effort)
      safe abort: refused with nothing moved -> FAILURE at once (nothing may move); else
                  let go of the wire (open, back off), open both grippers and home both arms
                  (not one holding an extracted part: it stays, holding it), FAILURE (each step
                  best effort)
"""

from __future__ import annotations

import py_trees
from py_trees.behaviours import Failure
from py_trees.composites import Selector, Sequence
from py_trees.decorators import FailureIsRunning, FailureIsSuccess, Retry

from skills.allocate import Allocate
from skills.clearable import Clearable
from skills.context import SkillContext
from skills.device_alive import DeviceAlive
from skills.estimate import Estimate
from skills.extract_target import ExtractTarget
from skills.go_home import GoHome
from skills.grasp_target import GraspTarget
from skills.grasp_wire import GraspWire
from skills.move_wire import MoveWire
from skills.no_estop import NoEstop
from skills.path_clear import PathClear
from skills.refused import NotRefused
from skills.release import Release
from skills.seen_since_release import SeenSinceRelease
from skills.simulate import Simulate
from skills.target_reachable import TargetReachable
from skills.was_halted import WasHalted
from skills.wire_off_arms import WireOffArms
from trees.common import (
    guarded,
    look_after_release,
    perceive,
    settle_and_sense,
    timed,
    with_safe_abort,
)

HALT_WAIT_S = 10.0  # [s] mission clock: how long a halted mission waits for its devices
DOC = "the mission: perceive, clear the wire, extract the target, with retries and safe abort"


def clear_path(ctx: SkillContext) -> Sequence:
    p = ctx.params
    grasp = Selector("Grasp the wire", memory=True, children=[
        Retry("Retry grasp", timed(ctx, GraspWire(ctx, "primary")), p.grasp_retries),
        timed(ctx, GraspWire(ctx, "swapped")),
    ])
    move = Selector("Move and verify, or put back", memory=True, children=[
        Sequence("Move and verify", memory=True, children=[
            timed(ctx, MoveWire(ctx)),
            perceive(ctx, "Re-sense"),
            Selector("Clear, or the target reachable past it", memory=True, children=[
                PathClear(ctx, name="Clear after the move?"),
                timed(ctx, TargetReachable(ctx)),
            ]),
        ]),
        Sequence("Put back", memory=True, children=[
            timed(ctx, Release(ctx)),
            look_after_release(ctx, "Look at the put-back wire"),
            FailureIsSuccess("Best effort: out of view", timed(ctx, GoHome(
                ctx, "wire", name="Wire arm out of the view", retreat_if_stuck=True))),
            Failure("Try the next candidate"),
        ]),
    ])
    # Planning is deterministic: a candidate no arm assignment can execute is passed over at
    # once, without re-sensing (Simulate never offers a tried candidate again).
    choose = Retry("Next feasible candidate", Sequence("Simulate and allocate", memory=True,
                                                       children=[Simulate(ctx), Allocate(ctx)]),
                   p.plan_attempts)
    return Sequence("Clear the path", memory=True, children=[choose, grasp, move])


def build(ctx: SkillContext) -> py_trees.behaviour.Behaviour:
    body = guarded(ctx, "Guarded mission", with_safe_abort(ctx, mission(ctx), safe_abort(ctx)))
    return Selector("clear_wire", memory=True, children=[body, after_a_halt(ctx, body)])


def mission(ctx: SkillContext) -> Sequence:
    """The mission proper, from the first look to the confirmation (trees/maintenance.py runs
    it once per part, with that part the target, and then lets go of the part where it came
    out). The part stays held where it came out: on the rig's slides it cannot be carried
    home (tried after the confirmation at 20e84b6: blocked in 23 of 34 successes)."""
    p = ctx.params
    take = Selector("Take the target or put the wire back", memory=True, children=[
        Retry("Target grasp retries", timed(ctx, GraspTarget(ctx)), p.target_grasp_attempts),
        Sequence("Wire in the way", memory=True, children=[
            timed(ctx, Release(ctx, name="Put the wire back")),
            look_after_release(ctx, "Look at the wire put back"),
            FailureIsSuccess("Best effort: out of view ", timed(ctx, GoHome(
                ctx, "both", name="Both arms out of the view", retreat_if_stuck=True))),
            Failure("Try another candidate"),
        ]),
    ])
    # a refusal (nothing can clear the path, on the robot's own estimate) ends the retries at
    # once: the next attempt fails on its first leaf, before it senses again
    attempt = Sequence("Attempt", memory=True, children=[
        NotRefused(ctx),
        perceive(ctx),
        Selector("Path clear or clear it", memory=True, children=[
            PathClear(ctx, name="Already clear?"),
            Sequence("Clearable, then clear it", memory=True, children=[
                Clearable(ctx), clear_path(ctx)]),
        ]),
        take,
    ])
    mission = Sequence("Mission", memory=True, children=[
        Retry("Next candidate", attempt, p.candidate_attempts),
        Selector("Extract", memory=True, children=[
            timed(ctx, ExtractTarget(ctx)),
            Sequence("Shorter, then out of the wire's way", memory=True, children=[
                timed(ctx, ExtractTarget(ctx, name="Extract a shorter way",
                                         distance_m=p.extract_short_m)),
                # the released wire springs back toward where it hung: a target 120 mm out
                # was hit 2 s after release, so after the short extraction it goes home first
                # (not after the full one: carrying it past the held wire strained the wire)
                FailureIsSuccess("Best effort: carry", timed(ctx, GoHome(
                    ctx, "target", name="Carry the target home"))),
            ]),
        ]),
        timed(ctx, Release(ctx, name="Release the wire")),
        look_after_release(ctx, "Look at the released wire"),
        FailureIsSuccess("Best effort: park", park_wire_arm(ctx)),
        confirm(ctx),
    ])
    return mission


def after_a_halt(ctx: SkillContext, body: Sequence) -> Sequence:
    """`body`: the guarded tree (its first two children are the guard's conditions)."""
    # After the guard halted it (a device gone, an e-stop): once every device is back and the
    # e-stop released (10 s on the mission clock at most), the safe abort still runs, so a
    # restarted arm does not keep holding the wire. Nothing waits when both arms are gone.
    back = Sequence("Devices back and e-stop released", memory=False, children=[
        DeviceAlive(ctx, name="All devices back?"), NoEstop(ctx, name="E-stop released?")])
    either_arm = Selector("Either arm answering?", memory=False, children=[
        DeviceAlive(ctx, ("left",), name="Left arm alive?"),
        DeviceAlive(ctx, ("right",), name="Right arm alive?")])
    wait = Sequence("While an arm answers", memory=False, children=[  # re-checked every tick
        either_arm, FailureIsRunning("Until back", back)])
    after_halt = Sequence("After a halt", memory=True, children=[
        WasHalted(body.children[:2]),
        timed(ctx, wait, HALT_WAIT_S),
        guarded(ctx, "Safe abort after a halt", safe_abort(ctx)),
    ])
    return after_halt


def park_wire_arm(ctx: SkillContext) -> Selector:
    """The wire arm home; where the arm holding the part out beside it leaves it no way home,
    the part is carried home first (slowly: carry_slowdown), then the wire arm goes."""
    return Selector("Park", memory=True, children=[
        timed(ctx, GoHome(ctx, "wire", name="Park the wire arm", retreat_if_stuck=True)),
        Sequence("The part home first", memory=True, children=[
            timed(ctx, GoHome(ctx, "target", name="Carry the part home")),
            timed(ctx, GoHome(ctx, "wire", name="Park the wire arm after the part",
                              retreat_if_stuck=True)),
        ]),
    ])


def final_look(ctx: SkillContext, name: str) -> FailureIsSuccess:
    """One best-effort look; a poor estimate keeps the last good one (and is reported)."""
    return FailureIsSuccess(f"Best effort: {name.lower()}", Sequence(name, memory=True, children=[
        *settle_and_sense(ctx), Estimate(ctx, name="Estimate the final wire", keep_good=True)]))


def confirm(ctx: SkillContext) -> Sequence:
    """The mission's own sensing confirms the job before it says success: the part is out (its
    grip checked after the extraction) and the wire, as last seen well since the release (the
    final look after the park; when the target arm holding the part out hides a stretch of it,
    the look at the released wire), is off the part and both tools where they are now. When
    neither look saw it well (the arm holding the part out hides it), the part is carried
    toward home (as far as it goes) and the wire looked at again. The path the part came out
    along is not judged again: the released wire springs back into it, behind the part, and
    that is no failure (the part's
    socket is empty; the sim's verdict agrees). Not confirmed, the mission fails and the safe
    abort keeps the extracted part."""
    return Sequence("Confirm", memory=True, children=[
        final_look(ctx, "Final look"),
        Selector("Seen since the release", memory=True, children=[
            SeenSinceRelease(ctx),
            Sequence("The part out of the view, look again", memory=True, children=[
                # best effort: on the rig's slides the way home is often blocked part way
                # (the part moved some way out of the view all the same), and the look again
                # judges what it sees; a failed carry had aborted 3 of 38 trials at 6216fca
                FailureIsSuccess("Best effort: carry out of the view", timed(ctx, GoHome(
                    ctx, "target", name="Carry the part out of the view"))),
                final_look(ctx, "Look again"),
                SeenSinceRelease(ctx, name="Wire seen since the release, at last?"),
            ]),
        ]),
        WireOffArms(ctx),
    ])


def safe_abort(ctx: SkillContext) -> Sequence:
    """Release first, then home: the wire is never left pulled taut. After a fault the wire is let
    go where it is (no take-back: nothing moves the held wire once the mission is aborted)."""
    return Sequence("Safe abort", memory=True, children=[
        # refused with the arms where they started and nothing held: nothing to undo, and
        # nothing may move
        NotRefused(ctx, at_rest=True, name="Not refused with nothing moved?"),
        FailureIsSuccess("Best effort: wire", timed(ctx, Release(ctx, unload=False,
                                                                 name="Let go of the wire"))),
        FailureIsSuccess("Best effort: grippers", timed(ctx, Release(
            ctx, sides=("left", "right"), back_off=False, keep_extracted=True,
            name="Open both grippers"))),
        FailureIsSuccess("Best effort: home", timed(ctx, GoHome(ctx, "both", keep_extracted=True,
                                                                name="Home both arms"))),
        Failure("Mission aborted"),
    ])
