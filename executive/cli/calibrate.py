"""`wireclear calibrate`: hand-eye calibration of the fixed colour camera (eye-to-hand); the run
itself (poses, motions, captures, the solve) is executive.runtime.calibration.

Without --rig it starts the embedded sim with the plate on the chosen gripper
(`start_sim(fiducial=side)`); on a sim it also reports the error against the sim's true camera
(its ground truth, read here on the evaluation side, never by the solver). `--out FILE` writes
the world file with `camera` replaced by the calibrated mount. docs/world-model.md, "Hand-eye
calibration".
"""

from __future__ import annotations

import json
import math
import pathlib
import sys
from collections.abc import Callable
from typing import Any

import click
import numpy as np
import numpy.typing as npt

from devices.client.interfaces import (
    SIDES,
    Side,
)
from executive.runtime.calibration import (
    DEFAULT_POSES,
    POSES_RANGE,
    CalibrationRun,
    CalibrationRunError,
    PoseRecord,
    keep_out_scene,
    run_calibration,
    tool_poses,
)
from models.errors import InputError, WireclearError
from models.geometry.world import CameraMount, WorldModel, camera_to_dict, parse_world_model
from perception.calibration import (
    CalibrationError,
    CameraCalibration,
    pose_error,
)

F64 = npt.NDArray[np.float64]


def _parse_poses(value: str) -> int:
    lo, hi = POSES_RANGE
    try:
        n = int(value)
    except ValueError:
        raise InputError("poses", value, f"an integer in {lo}..{hi}") from None
    if not lo <= n <= hi:
        raise InputError("poses", n, f"an integer in {lo}..{hi}")
    return n


def _truth_error(T_world_rgb: F64, gt: dict[str, Any] | None) -> dict[str, float] | None:
    """Translation [mm] and rotation [deg] off the sim's true camera (its ground truth)."""
    if gt is None or "T_world_rgb" not in gt:
        return None
    t_m, r_rad = pose_error(T_world_rgb, np.asarray(gt["T_world_rgb"], dtype=np.float64))
    return {"translation_mm": 1e3 * t_m, "rotation_deg": math.degrees(r_rad)}


def calibration_report(run: CalibrationRun, side: Side, n_poses: int,
                       world: WorldModel, gt: dict[str, Any] | None) -> dict[str, Any]:
    """The --json report of a successful run (the camera, residual, poses, and on a sim the
    error against the true camera, and how far the world model's camera was from it)."""
    cal = run.calibration
    if cal is None:
        raise CalibrationError(str(run.error))
    mount = CameraMount(cal.T_world_rgb, "calibrated", cal.residual_px, cal.poses_used)
    report: dict[str, Any] = {
        "camera": camera_to_dict(mount), "residual_px": cal.residual_px,
        "poses_used": cal.poses_used, "poses_seen": cal.poses_seen, "poses_planned": n_poses,
        "poses_captured": sum(r.status == "captured" for r in run.poses),
        "corners_used": cal.corners_used, "side": side, "elapsed_s": run.elapsed_s,
        "parked": run.parked,
        "poses": [{"index": r.index, "status": r.status, "corners": r.corners,
                   **({"reason": r.reason} if r.reason else {})} for r in run.poses],
        "per_pose_rms_px": [{"pose": run.poses[_captured_index(run, p.index)].index,
                             "corners": p.corners, "rms_px": p.rms_px, "used": p.used}
                            for p in cal.per_pose],
    }
    if world.camera is not None:  # how far calibration moved the world model's camera
        t_m, r_rad = pose_error(cal.T_world_rgb, world.camera.T_world_rgb)
        report["from_world_camera"] = {"source": world.camera.source,
                                       "translation_mm": 1e3 * t_m,
                                       "rotation_deg": math.degrees(r_rad)}
    error = _truth_error(cal.T_world_rgb, gt)
    if error is not None and gt is not None:
        report["error"] = error
        if world.camera is not None:  # the world model's camera (before this calibration)
            report["world_camera_error"] = _truth_error(np.asarray(world.camera.T_world_rgb), gt)
        report["sim_contacts"] = dict(gt.get("contacts") or {})
    return report


def _captured_index(run: CalibrationRun, k: int) -> int:
    """The PoseRecord index of the k-th observation (observations are the captured poses)."""
    captured = [i for i, r in enumerate(run.poses) if r.status == "captured"]
    return captured[k]


def _write_world(path: str, world: WorldModel, cal: CameraCalibration) -> None:
    """The world file with `camera` replaced by the calibrated mount (checked to parse back)."""
    from executive.runtime.record import write_json_atomic
    from models.geometry.world import with_camera

    out = with_camera(world, CameraMount(cal.T_world_rgb, "calibrated", cal.residual_px,
                                         cal.poses_used))
    parse_world_model(out)
    write_json_atomic(pathlib.Path(path), out)


def _print_text(r: dict[str, Any]) -> None:
    cam = r["camera"]
    click.echo(f"camera (T_world_rgb): position {' '.join(f'{v:.5f}' for v in cam['position'])}"
               f" m, quat_wxyz {' '.join(f'{v:.6f}' for v in cam['quat_wxyz'])}")
    click.echo(f"residual: {r['residual_px']:.3f} px RMS over {r['corners_used']} corners; poses "
               f"used {r['poses_used']} of {r['poses_seen']} seen ({r['poses_captured']} "
               f"captured, {r['poses_planned']} planned); {r['elapsed_s']:.1f} s")
    e = r.get("error")
    if e:
        click.echo(f"error vs the sim's camera: {e['translation_mm']:.2f} mm, "
                   f"{e['rotation_deg']:.3f} deg")
    n = r.get("world_camera_error")
    if n:
        click.echo(f"(the world model's camera was {n['translation_mm']:.2f} mm, "
                   f"{n['rotation_deg']:.3f} deg off it)")
    elif r.get("from_world_camera"):
        m = r["from_world_camera"]
        click.echo(f"moved from the world model's {m['source']} camera by "
                   f"{m['translation_mm']:.2f} mm, {m['rotation_deg']:.3f} deg")
    if not r.get("parked", True):
        click.echo("warning: the arm did not go back to where it started")
    if r.get("wrote"):
        click.echo(f"wrote {r['wrote']}")


@click.command("calibrate")
@click.option("--scenario", "scenario_spec", default=None,
              help="Start the embedded sim for this scenario (file or key=value pairs) with the "
                   "calibration plate on the chosen gripper. Default without --rig: the default "
                   "scenario.")
@click.option("--rig", "endpoint", default=None,
              help="Endpoint of a running rig (tcp/<ip>:<port>) whose gripper carries the plate.")
@click.option("--world", "world_file", type=click.Path(dir_okay=False), default=None,
              help="World file (docs/world-model.md); default: the rig's world model.")
@click.option("--side", default="left", show_default=True,
              help="The arm that carries the plate: left | right.")
@click.option("--poses", "poses_text", default=str(DEFAULT_POSES), show_default=True,
              help=f"Calibration poses, {POSES_RANGE[0]}..{POSES_RANGE[1]}.")
@click.option("--out", "out_file", type=click.Path(dir_okay=False), default=None,
              help="Write the world file with the calibrated camera here.")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
@click.option("--rig-id", default="sim", show_default=True)
def calibrate(scenario_spec: str | None, endpoint: str | None, world_file: str | None,
              side: str, poses_text: str, out_file: str | None, as_json: bool,
              rig_id: str) -> None:
    """Hand-eye calibration: find the camera's pose from a plate on one gripper."""
    if side not in SIDES:
        raise InputError("side", side, "left | right")
    arm_side: Side = "left" if side == "left" else "right"
    n_poses = _parse_poses(poses_text)
    if scenario_spec is not None and endpoint is not None:
        raise InputError("rig", endpoint, "either --scenario (the embedded sim) or --rig, "
                         "not both")
    world: WorldModel | None = None
    if world_file is not None:
        from models.geometry.world import load_world_model

        world = load_world_model(world_file)  # bad input: exit 2 naming the field
    from executive.runtime.launch import connect, start_sim

    sim_proc = None
    if endpoint is None:
        from devices.rig.scenario_spec import parse_scenario_spec
        from devices.server.process import DEFAULT_SCENARIO

        # `--scenario ""` reaches the parser (refused there), not the default
        sim_spec = DEFAULT_SCENARIO if scenario_spec is None else scenario_spec
        parse_scenario_spec(sim_spec)  # bad input: exit 2 before the sim starts
        sim_proc = start_sim(sim_spec, rig_id=rig_id, fiducial=arm_side)
        spec: str | None = sim_spec
        endpoint_used = sim_proc.endpoint
    else:
        spec, endpoint_used = None, endpoint
    say: Callable[[str], None] | None = None if as_json else click.echo  # --json: quiet
    try:
        with connect(endpoint_used, rig_id=rig_id, fetch_world=world is None) as dev:
            if world is None:
                world = parse_world_model(dev.world_model)
            run = run_calibration(dev, world, arm_side, n_poses, log=say)
            gt = None
            if dev.sim is not None and run.calibration is not None:
                try:
                    gt = dev.sim.ground_truth()  # the evaluation side: never fed to the solver
                except WireclearError:
                    gt = None  # a real rig has no ground truth
    except (CalibrationError, CalibrationRunError) as exc:
        click.echo(f"error: {exc}", err=True)
        sys.exit(1)
    finally:
        if sim_proc is not None:
            sim_proc.stop()
    if run.calibration is None:
        click.echo(f"error: {run.error}", err=True)
        sys.exit(1)
    report = calibration_report(run, arm_side, n_poses, world, gt)
    report["scenario"] = spec
    if gt is not None:
        report["sensing"] = gt.get("sensing", "ideal")  # every figure from the sim names it
    report["rig"] = "embedded sim" if endpoint is None else endpoint
    if out_file is not None:
        _write_world(out_file, world, run.calibration)
        report["wrote"] = out_file
    if as_json:
        click.echo(json.dumps(report))
    else:
        _print_text(report)


__all__ = ["CalibrationRun", "CalibrationRunError", "PoseRecord", "calibrate",
           "calibration_report", "keep_out_scene", "run_calibration", "tool_poses"]

