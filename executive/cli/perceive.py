"""`wireclear perceive`: capture one RGB-D frame from the rig and estimate the wire.

Without --rig it starts the embedded simulated rig (executive.runtime.launch.start_sim) for the
scenario, connects to it over Zenoh like any rig, captures, estimates, and stops it. With
--rig it connects to a running rig (and, if it is a sim and --scenario is given, resets it to
that scenario first). On a sim it also reports the error against ground truth in the thesis's
metrics (perception.metrics), against the rod points and, as the thesis did, against a Bezier
curve through the 10 markers.
"""

from __future__ import annotations

import json
import time
from typing import Any

import click
import numpy as np

from executive.runtime.capture import capture_frame as _capture
from models.errors import WireclearError
from perception.estimate import METHODS, EstimateConfig, WireEstimate, estimate_wire
from perception.frame import RGBDFrame
from perception.metrics import marker_truth, wire_errors

DEFAULT_ENDPOINT = "tcp/127.0.0.1:7447"  # where `wireclear sim` listens by default


def _listening(endpoint: str, timeout_s: float = 0.2) -> bool:
    """True if something accepts TCP connections at a tcp/<host>:<port> endpoint."""
    import socket

    host, _, port = endpoint.removeprefix("tcp/").rpartition(":")
    try:
        with socket.create_connection((host.strip("[]"), int(port)), timeout=timeout_s):
            return True
    except OSError:
        return False


def _errors(est: WireEstimate, gt: dict[str, Any]) -> dict[str, Any]:
    rod = np.asarray(gt["rod_points_m"], dtype=np.float64)
    out: dict[str, Any] = {"error": wire_errors(est.nodes, rod).to_dict()}
    markers = gt.get("marker_points_m")
    if markers:
        out["error_markers"] = wire_errors(est.nodes, marker_truth(markers)).to_dict()
    return out


def run_perceive(frame: RGBDFrame, world: dict[str, Any], method: str,
                 config: EstimateConfig, gt: dict[str, Any] | None) -> dict[str, Any]:
    from models.geometry.world import parse_world_model  # noqa: PLC0415
    from perception.world import locate_frame  # noqa: PLC0415

    mount = parse_world_model(world).camera
    frame = locate_frame(frame, mount)
    est = estimate_wire(frame, method, config, panel=world)
    report: dict[str, Any] = est.to_dict()
    report["camera"] = "frame" if mount is None else mount.source
    if gt is not None:
        report["sensing"] = gt.get("sensing", "ideal")
    report["_truth"] = None
    if gt is not None:
        report.update(_errors(est, gt))
        report["_truth"] = np.asarray(gt["rod_points_m"], dtype=np.float64)
    report["_estimate"] = est
    report["_frame"] = frame  # located: the picture draws where perception put the camera
    return report


def _print_text(r: dict[str, Any]) -> None:
    click.echo(f"method: {r['method']}   rig: {r['rig']}   scenario: {r.get('scenario') or '-'}")
    click.echo("nodes [m] (world):")
    for k, n in enumerate(r["nodes"]):
        click.echo(f"  {k:2d}  {n[0]: .4f} {n[1]: .4f} {n[2]: .4f}")
    c = r["confidence"]
    click.echo(f"length: {r['length_m']:.4f} m")
    click.echo(f"confidence: depth-backed {100 * c['depth_fraction']:.1f} % of the length, "
               f"largest gap {1e3 * c['largest_gap_m']:.1f} mm, residual "
               f"{1e3 * c['residual_m']:.2f} mm ({'acceptable' if c['acceptable'] else 'LOW'})")
    t = r["timing_ms"]
    stages = ", ".join(f"{k} {v:.1f}" for k, v in t.items() if k != "total")
    click.echo(f"timing [ms]: total {t['total']:.1f} ({stages}); capture transfer "
               f"{r['capture_ms']:.0f}")
    for key, label in (("error", "rod points"), ("error_markers", "Bezier of 10 markers")):
        e = r.get(key)
        if e:
            click.echo(f"error vs {label}: 3D mean {e['mean_3d_in']:.3f} in "
                       f"({e['mean_3d_mm']:.2f} mm), var {e['var_3d_in2']:.2e} in^2 "
                       f"({e['var_3d_mm2']:.2f} mm^2); 2D (panel plane) mean "
                       f"{e['mean_2d_in']:.3f} in ({e['mean_2d_mm']:.2f} mm), var "
                       f"{e['var_2d_in2']:.2e} in^2 ({e['var_2d_mm2']:.2f} mm^2)")


@click.command("perceive")
@click.option("--scenario", "scenario_spec", default=None,
              help="Scenario for the embedded sim (file or key=value pairs, e.g. "
                   "seed=7,thickness=0.25in,layout=vertical). With --rig: reset that sim to it.")
@click.option("--method", type=click.Choice(list(METHODS)), default="robust", show_default=True)
@click.option("--node-mode", type=click.Choice(["thesis", "arc_length"]), default="thesis",
              show_default=True, help="How the thesis method takes 20 nodes from its Bezier.")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
@click.option("--picture", "picture_path", type=click.Path(dir_okay=False),
              help="Write the RGB overlay and a 3D plot to this PNG.")
@click.option("--rig", "endpoint", default=None,
              help="Endpoint of a running rig (tcp/<ip>:<port>). Default: the rig at "
                   f"{DEFAULT_ENDPOINT} if one is running, else start the embedded sim.")
@click.option("--embedded", is_flag=True,
              help="Always start a fresh embedded sim (ignore a rig on the default endpoint).")
@click.option("--rig-id", default="sim", show_default=True)
@click.option("--in-process", is_flag=True,
              help="Evaluation only: capture from an in-process SimRig instead of the device "
                   "process (same capture, no Zenoh).")
@click.option("--world", "world_file", type=click.Path(dir_okay=False), default=None,
              help="World file (docs/world-model.md): perception takes the panel and the "
                   "glands from it alone and never asks the rig for its world.")
def perceive(scenario_spec: str | None, method: str, node_mode: str, as_json: bool,
             picture_path: str | None, endpoint: str | None, embedded: bool, rig_id: str,
             in_process: bool, world_file: str | None = None) -> None:
    """Capture from the rig and estimate the wire (nodes, length, confidence, timings)."""
    config = EstimateConfig(node_mode=node_mode)  # type: ignore[arg-type]
    world: dict[str, object] | None = None
    if world_file is not None:
        from models.geometry.world import load_world_model

        world = dict(load_world_model(world_file).source)  # bad input: exit 2 naming the field
    spec: str | None
    if in_process:
        from devices.rig.scenario import parse_spec
        from devices.rig.sim import SimRig
        from devices.server.process import DEFAULT_SCENARIO

        spec = DEFAULT_SCENARIO if scenario_spec is None else scenario_spec
        rig = SimRig(parse_spec(spec))
        try:
            t0 = time.perf_counter()
            frame = rig.capture()
            cap_ms = (time.perf_counter() - t0) * 1e3
            report = run_perceive(frame, world if world is not None else rig.world_model(),
                                  method, config, rig.ground_truth())
        finally:
            rig.close()
        report.update(rig="in-process SimRig", scenario=spec, capture_ms=cap_ms)
    else:
        from executive.runtime.launch import connect, start_sim

        sim_proc = None
        if endpoint is None and not embedded and _listening(DEFAULT_ENDPOINT):
            endpoint = DEFAULT_ENDPOINT
        if endpoint is None:
            from devices.rig.scenario_spec import parse_scenario_spec
            from devices.server.process import DEFAULT_SCENARIO

            spec = DEFAULT_SCENARIO if scenario_spec is None else scenario_spec
            parse_scenario_spec(spec)  # bad input: exit 2 before the sim starts
            sim_proc = start_sim(spec, rig_id=rig_id)
            endpoint_used, rig_label = sim_proc.endpoint, "embedded sim"
        else:
            spec, endpoint_used, rig_label = scenario_spec, endpoint, endpoint
        try:
            with connect(endpoint_used, rig_id=rig_id, fetch_world=world is None) as dev:
                if endpoint is not None and scenario_spec is not None and dev.sim is not None:
                    dev.sim.reset(scenario_spec)
                frame, cap_ms = _capture(dev.camera)
                gt = None
                if dev.sim is not None:
                    try:
                        gt = dev.sim.ground_truth()
                    except WireclearError:
                        gt = None  # a real rig has no ground truth
                report = run_perceive(frame, world if world is not None else dev.world_model,
                                      method, config, gt)
        finally:
            if sim_proc is not None:
                sim_proc.stop()
        report.update(rig=rig_label, scenario=spec, capture_ms=cap_ms)
    est = report.pop("_estimate")
    truth = report.pop("_truth")
    frame = report.pop("_frame")
    if picture_path:
        from perception.picture import write_picture

        write_picture(picture_path, frame, est, truth,
                      f"{method}: {report.get('scenario') or ''}")
    if as_json:
        click.echo(json.dumps(report))
    else:
        _print_text(report)
        if picture_path:
            click.echo(f"wrote {picture_path}")
