"""`wireclear mission show NAME`, `wireclear mission run [NAME] [--scenario SPEC] [--rig
ENDPOINT] [--json] [--realtime]` and `wireclear mission palette [--out FILE]`. NAME is a tree of
trees/registry.py or a tree file, FILE.xml (trees/xml_tree.py)."""

from __future__ import annotations

import json
import pathlib
import time
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import click

# (bench.mission imports RigUnavailable from here, with run_on_rig)
from executive.runtime.errors import RigUnavailable

if TYPE_CHECKING:
    from executive.faults.spec import FaultSpec
    from executive.runtime.live import LiveServer
    from executive.runtime.mcap_record import Sink
    from models.geometry.world import WorldModel
    from models.mission_file import MissionFile

DEFAULT_TREE = "clear_wire"
DEFAULT_SCENARIO = "seed=9,thickness=0.375in,layout=horizontal"  # the README demo


@click.group("mission")
def mission() -> None:
    """Show or run a mission tree (or a tree file), or write the node palette for Groot2."""


@mission.command("show")
@click.argument("name")
@click.option("--out", "out_dir", type=click.Path(file_okay=False, path_type=pathlib.Path),
              default=pathlib.Path("runs/trees"), show_default=True,
              help="Where NAME.dot and NAME.png go.")
@click.option("--ascii", "as_ascii", is_flag=True, help="ASCII instead of Unicode text.")
def show(name: str, out_dir: pathlib.Path, as_ascii: bool) -> None:
    """Print tree NAME (or a tree file, FILE.xml) as text and write its picture (NAME.dot and
    NAME.png; for FILE.xml, FILE.xml.dot and FILE.xml.png)."""
    import py_trees  # noqa: PLC0415

    from executive.pictures.tree_picture import offline_context, render_png, to_dot  # noqa: PLC0415
    from trees import registry  # noqa: PLC0415

    root = registry.build(name, offline_context())  # a bad tree file: exit 2, one line
    text = (py_trees.display.ascii_tree if as_ascii else py_trees.display.unicode_tree)(root)
    click.echo(text)
    stem = pathlib.Path(name).name if registry.is_tree_file(name) else name
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / f"{stem}.dot").write_text(to_dot(root))
    render_png(root, out_dir / f"{stem}.png")
    click.echo(f"picture: {out_dir / (stem + '.png')} (dot: {out_dir / (stem + '.dot')})")


@mission.command("palette")
@click.option("--out", "out_file", type=click.Path(dir_okay=False, path_type=pathlib.Path),
              default=None, help="Write it to this file (default: print it).")
def palette(out_file: pathlib.Path | None) -> None:
    """The TreeNodesModel of every skill and condition, with its ports (BehaviorTree.CPP v4), so
    Groot2 can open and edit tree files: load it as a palette, or paste its <TreeNodesModel>
    into a tree file."""
    from trees.palette import palette_document  # noqa: PLC0415

    text = palette_document()
    if out_file is None:
        click.echo(text, nl=False)
        return
    out_file.write_text(text, encoding="utf-8")
    click.echo(f"palette: {out_file}")


@mission.command("run")
@click.argument("name", default=DEFAULT_TREE)
@click.option("--scenario", "scenario_spec", default=DEFAULT_SCENARIO, show_default=True,
              help="Sim scenario: a JSON file or seed=N,thickness=0.25in,layout=vertical.")
@click.option("--rig", "rig_endpoint", default=None,
              help="Connect to a running rig at this Zenoh endpoint instead of starting the sim.")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
@click.option("--realtime", is_flag=True, help="Pace the embedded sim to the wall clock.")
@click.option("--lockstep", is_flag=True,
              help="Advance the embedded sim one tick at a time with the executive, thinking "
                   "costing no sim time, so that a seed gives one mission (docs/lockstep.md; "
                   "`decision_digest` compares runs). Not with --rig, --realtime, "
                   "--via-drivers.")
@click.option("--method", type=click.Choice(["robust", "thesis"]), default="robust",
              show_default=True, help="Perception method.")
@click.option("--runs", "runs_root", type=click.Path(file_okay=False, path_type=pathlib.Path),
              default=pathlib.Path("runs"), show_default=True, help="Where records go.")
@click.option("--max-wall", "max_wall_s", type=click.FloatRange(min=1.0), default=600.0,
              show_default=True, help="Halt the mission after this many wall seconds.")
@click.option("--fault", "fault_specs", multiple=True, metavar="NAME[:k=v,...]",
              help="Inject a fault (repeatable; see docs/faults.md), e.g. "
                   "gripper_slip:at=MoveWire or estop:delay_s=0.3.")
@click.option("--world", "world_file", type=click.Path(dir_okay=False, path_type=pathlib.Path),
              default=None,
              help="World file (docs/world-model.md; `wireclear sim --export-world` writes "
                   "one): the executive uses it alone and never asks the rig for its world.")
@click.option("--via-drivers", is_flag=True,
              help="Run the embedded sim behind emulated Dynamixel buses and an emulated D435i, "
                   "through the real drivers (docs/hardware.md); wall-clock time.")
@click.option("--calibrate/--no-calibrate", default=True, show_default=True,
              help="On the embedded sim with realistic sensing and no --world: calibrate the "
                   "camera first (a plate on the left gripper, docs/world-model.md), so the "
                   "mission runs on the calibrated pose, not the nominal one.")
@click.option("--live", "live_view", is_flag=True,
              help="Serve the mission's channels (those of its mission.mcap) over the Foxglove "
                   "WebSocket protocol while it runs, on 127.0.0.1:--live-port (Foxglove: Open "
                   "connection > Foxglove WebSocket).")
@click.option("--live-port", type=click.IntRange(0, 65535), default=8765, show_default=True,
              help="The port --live listens on (0: any free port, printed).")
@click.option("--mission-file", "mission_path",
              type=click.Path(dir_okay=False, path_type=pathlib.Path), default=None,
              help="Mission file (docs/mission.md, \"Maintenance: several parts\"): the parts "
                   "the maintenance tree takes, in order, each with its grasp axis (default: "
                   "every part of the world model).")
def run(name: str, scenario_spec: str, rig_endpoint: str | None, as_json: bool, realtime: bool,
        method: str, runs_root: pathlib.Path, max_wall_s: float,
        fault_specs: tuple[str, ...] = (), world_file: pathlib.Path | None = None,
        calibrate: bool = True, via_drivers: bool = False, live_view: bool = False,
        live_port: int = 8765, mission_path: pathlib.Path | None = None,
        lockstep: bool = False) -> None:
    """Run mission NAME (or a tree file, FILE.xml) on the embedded sim (started and stopped
    here) or on --rig ENDPOINT.

    Exit code 0 success, 3 refused (nothing moved: nothing can clear the path), 4 aborted
    (the rig was made safe), 5 failed (the rig is not known safe), 1 the mission could not run
    (no rig), 2 bad input.

    Without --json the tree's status is printed as it ticks: redrawn in place on a terminal, a
    plain log otherwise. Every mission writes mission.mcap beside its trace (open it in
    Foxglove with docs/foxglove-layout.json); --live serves the same channels while it runs."""
    from trees import registry  # noqa: PLC0415

    if lockstep:
        for flag, given in (("--rig", rig_endpoint is not None), ("--realtime", realtime),
                            ("--via-drivers", via_drivers)):
            if given:
                raise click.BadParameter(f"--lockstep with {flag}; accepted: --lockstep on the "
                                         "embedded sim only (a real rig and the drivers run "
                                         "on the wall clock)", param_hint="--lockstep")
    if not registry.known(name):
        raise click.BadParameter(f"{name!r}; accepted: {registry.accepted()}", param_hint="NAME")
    if registry.is_tree_file(name):
        from executive.pictures.tree_picture import offline_context  # noqa: PLC0415

        registry.build(name, offline_context())  # a bad tree file: exit 2 before the sim starts
    from executive.faults.spec import parse_fault_spec  # noqa: PLC0415

    faults = [parse_fault_spec(s) for s in fault_specs]  # bad input: exit 2 naming the field
    world = None
    if world_file is not None:
        from models.geometry.world import load_world_model  # noqa: PLC0415

        world = load_world_model(world_file)  # bad input: exit 2 naming the field
    mission_file = _mission_file(mission_path, world)
    live_server = _start_live(live_port) if live_view else None
    t0 = time.monotonic()
    try:
        out = run_on_rig(name, scenario_spec, rig_endpoint, realtime=realtime, method=method,
                         runs_root=runs_root, max_wall_s=max_wall_s, live=not as_json,
                         faults=faults, world=world, calibrate=calibrate,
                         via_drivers=via_drivers, live_server=live_server,
                         mission_file=mission_file, lockstep=lockstep)
    except RigUnavailable as exc:  # not bad input: the mission could not run (exit 1)
        if as_json:
            click.echo(json.dumps({"success": False, "outcome": None, "tree": name,
                                   "reason": str(exc),
                                   "record": None, "wall_s": round(time.monotonic() - t0, 3)}))
        else:
            click.echo(f"mission {name}: FAILURE ({exc})", err=True)
        raise click.exceptions.Exit(1) from None
    finally:
        if live_server is not None:
            live_server.stop()
    out["wall_s"] = round(time.monotonic() - t0, 3)
    if as_json:
        click.echo(json.dumps(out))
    else:
        click.echo(summary(out))
    raise click.exceptions.Exit(exit_code(out))


def _mission_file(path: pathlib.Path | None, world: WorldModel | None) -> MissionFile | None:
    """The mission file, read and validated before anything starts (bad input: exit 2 naming
    the field); matched to the world file's parts now when there is one, else at connect."""
    if path is None:
        return None
    from models.mission_file import load_mission_file, resolve_parts  # noqa: PLC0415

    mission_file = load_mission_file(path)
    if world is not None:
        resolve_parts(mission_file, world)
    return mission_file


def _start_live(port: int) -> LiveServer:
    """The live view's server, before anything starts: a port in use is exit 2, at once."""
    from executive.runtime.live import LiveServer, LiveServerError  # noqa: PLC0415

    try:
        server = LiveServer.start(port)
    except LiveServerError as exc:
        raise click.BadParameter(str(exc), param_hint="--live-port") from None
    click.echo(f"live view: {server.url} (Foxglove: Open connection > Foxglove WebSocket; "
               "layout docs/foxglove-layout.json)", err=True)
    return server


def exit_code(out: dict[str, Any]) -> int:
    """executive.runtime.outcome.EXIT_CODES of the result's outcome."""
    from executive.runtime.outcome import EXIT_CODES  # noqa: PLC0415

    outcome = out.get("outcome")
    return EXIT_CODES[outcome] if outcome in EXIT_CODES else EXIT_CODES["failed"]


def run_on_rig(name: str, scenario_spec: str, rig_endpoint: str | None, *, realtime: bool,
               method: str, runs_root: pathlib.Path, max_wall_s: float,
               live: bool = False, faults: Sequence[FaultSpec] = (),
               world: WorldModel | None = None, calibrate: bool = True,
               via_drivers: bool = False, live_server: Sink | None = None,
               mission_file: MissionFile | None = None,
               lockstep: bool = False) -> dict[str, Any]:
    """Start the sim when no rig is given, connect, run, stop; returns the --json object.
    With `world` (a world file) the rig's `world` key is never asked. On the embedded sim with
    the `camera` effect (realistic sensing) and no world file, the camera is calibrated first
    (`calibrate`; executive.runtime.calibration.calibrate_on_sim), as a user calibrates a rig
    before a mission: the mission then runs on the calibrated pose. `live` prints the tree's
    status as it ticks; `live_server` (the live view) gets the mission's channels. `lockstep`:
    the embedded sim advances with the ticks (docs/lockstep.md)."""
    sensing = None
    calibration: dict[str, Any] | None = None
    if rig_endpoint is None:
        from devices.rig.scenario_spec import parse_scenario_spec, parse_sensing  # noqa: PLC0415

        # bad input: InputError naming the field, exit 2 (parsed only: the sim draws it)
        sensing = parse_scenario_spec(scenario_spec).sensing
        if calibrate and world is None and "camera" in parse_sensing(sensing):
            world, calibration = _calibrated(scenario_spec, lockstep)
    from executive.evaluation.verdict import sim_verdict, with_verdict  # noqa: PLC0415
    from executive.runtime import launch  # noqa: PLC0415
    from executive.runtime.assembly import MissionOptions, run_on_devices  # noqa: PLC0415

    sim_proc = None
    launch_s = 0.0
    try:
        if rig_endpoint is None:
            t = time.monotonic()
            sim_proc = launch.start_sim(scenario_spec, realtime=realtime,
                                        backend="via-drivers" if via_drivers else "sim",
                                        lockstep=lockstep)
            launch_s = time.monotonic() - t
            endpoint = sim_proc.endpoint
        else:
            endpoint = rig_endpoint
        devices = launch.connect(endpoint, sim_control=True, fetch_world=world is None,
                                 lockstep=lockstep)
        try:
            result = run_on_devices(devices, MissionOptions(
                tree=name, scenario=scenario_spec if rig_endpoint is None else endpoint,
                runs_root=runs_root, method=method, faults=tuple(faults), live=live,
                max_wall_s=max_wall_s, world=world, live_server=live_server,
                mission=mission_file))
            # the evaluation side, after the mission: a rig given with --rig may be hardware,
            # and no answer there means no verdict
            result = with_verdict(result, sim_verdict(devices.sim,
                                                      required=rig_endpoint is None))
        finally:
            devices.close()
    except launch.LaunchError as exc:
        raise RigUnavailable(f"rig: {exc}") from None
    finally:
        if sim_proc is not None:
            sim_proc.stop()  # checks its exit: a non-zero one is warned about on stderr
    out = result.to_json()
    rig_exit = None if sim_proc is None else sim_proc.unclean_exit()
    if rig_exit is not None:  # in the record (result.json, the trace's last event) and --json
        out["rig_exit"] = launch.record_rig_exit(result.record, rig_exit)
    out["launch_s"] = round(launch_s, 3)
    out["mission_wall_s"] = round(result.wall_s, 3)
    if sensing is not None:
        out["sensing"] = sensing  # every figure from the sim names its profile
    if via_drivers:
        out["via_drivers"] = True
    out["camera"] = {"source": "frame" if world is None or world.camera is None
                     else world.camera.source, **({"calibration": calibration}
                                                  if calibration is not None else {})}
    return out


def _calibrated(scenario_spec: str, lockstep: bool = False,
                ) -> tuple[WorldModel | None, dict[str, Any]]:
    """The world model with the camera calibrated on a fiducial sim of this scenario, and what
    the calibration reported; a refused calibration leaves the nominal pose (None) and says
    why."""
    from executive.runtime.calibration import calibrate_on_sim  # noqa: PLC0415

    t = time.monotonic()
    cal = calibrate_on_sim(scenario_spec, lockstep=lockstep)
    info: dict[str, Any] = cal.summary(time.monotonic() - t)
    return (None if cal.error is not None else cal.world), info


def summary(out: dict[str, Any]) -> str:
    outcome = str(out.get("outcome") or ("success" if out["success"] else "failed"))
    decision = out.get("decision_s")
    lines = [f"mission {out['tree']}: {outcome.upper()}"
             + ("" if out["success"] else f" ({out['reason']})"),
             f"  wall {out['wall_s']:.1f} s (mission {out.get('mission_wall_s', 0):.1f} s, "
             f"launch {out.get('launch_s', 0):.1f} s), sim {out['sim_s']:.1f} s, "
             f"{out['ticks']} ticks"
             + ("" if decision is None else f"; decided in {decision:.1f} s (first estimate to "
                                            "first motion)")]
    verdict = out.get("verdict")
    if isinstance(verdict, dict):
        failed = verdict.get("failed") or []
        text = "success" if verdict.get("success") else (
            f"failure ({', '.join(map(str, failed))})" if failed else json.dumps(verdict))
        lines.append(f"  sim verdict: {text}")
    for part in out.get("parts") or []:  # a maintenance mission's parts
        judged = part.get("verdict") or {}
        failed = [k for k in ("extracted", "wire_clear_of_target", "wire_clear_of_extracting_arm")
                  if judged and not judged.get(k)]
        sim = "" if not judged else " (sim: success)" if not failed else \
            f" (sim: failure ({', '.join(failed)}))"
        why = f": {part['reason']}" if part.get("reason") else ""
        lines.append(f"  part {part['name']}: {part['outcome']}{why}{sim}")
    if out.get("sensing"):
        camera = out.get("camera") or {}
        cal = camera.get("calibration") or {}
        how = f"{camera.get('source', 'frame')}"
        if "residual_px" in cal:
            how += f" ({cal['poses_used']} poses, residual {cal['residual_px']:.2f} px)"
        elif cal.get("error"):
            how += f" (calibration refused: {cal['error']})"
        lines.append(f"  sim sensing: {out['sensing']}; camera pose: {how}"
                     + ("; through the drivers" if out.get("via_drivers") else ""))
    lines.append(f"  record: {out['record']}")
    return "\n".join(lines)
