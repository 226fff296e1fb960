"""`wireclear sim`: run the simulated rig as Zenoh devices until stopped, or write a snapshot."""

from __future__ import annotations

import click

from devices.protocol.session import check_endpoint
from devices.server.process import DEFAULT_SCENARIO, serve, setup_logging

DEFAULT_ENDPOINT = "tcp/127.0.0.1:7447"


@click.command("sim")
@click.option("--scenario", "scenario_spec", default=DEFAULT_SCENARIO, show_default=True,
              help="Scenario file (JSON) or key=value pairs, e.g. seed=7,thickness=0.25in,"
                   "layout=vertical.")
@click.option("--realtime", is_flag=True, help="Pace sim time to the wall clock (demos).")
@click.option("--endpoint", default=DEFAULT_ENDPOINT, show_default=True,
              help="Endpoint the device process listens on (tcp/<ip>:<port>; tls/<ip>:<port> "
                   "adds mutual TLS). Clients need the local credential: docs/security.md.")
@click.option("--rig-id", default="sim", show_default=True, help="Key prefix wireclear/<id>.")
@click.option("--snapshot", "snapshot_path", type=click.Path(dir_okay=False),
              help="Write a picture of the scene (camera view and overview) to this PNG and exit.")
@click.option("--export-world", "world_path", type=click.Path(dir_okay=False),
              help="Write the scenario's world file (what a user knows of the rack from CAD: "
                   "docs/world-model.md) to this JSON file and exit.")
@click.option("--backend", type=click.Choice(["sim", "fake"]), default="sim", hidden=True)
@click.option("--log-level", default="INFO", show_default=True)
def sim(scenario_spec: str, realtime: bool, endpoint: str, rig_id: str,
        snapshot_path: str | None, backend: str, log_level: str,
        world_path: str | None = None) -> None:
    """Run the simulated rig (left arm, right arm, camera) over Zenoh until SIGINT/SIGTERM."""
    if world_path:
        import json  # noqa: PLC0415
        import pathlib  # noqa: PLC0415

        from devices.rig.scenario import parse_spec  # noqa: PLC0415
        from devices.rig.world_model import world_model_dict  # noqa: PLC0415

        out = pathlib.Path(world_path)
        out.write_text(json.dumps(world_model_dict(parse_spec(scenario_spec)), indent=1) + "\n",
                       encoding="utf-8")
        click.echo(f"wrote {out}")
        return
    if snapshot_path:
        from devices.rig.scenario import parse_spec
        from devices.rig.snapshot import write_snapshot

        write_snapshot(parse_spec(scenario_spec), snapshot_path)
        click.echo(f"wrote {snapshot_path}")
        return
    check_endpoint(endpoint)
    setup_logging(log_level)
    code = serve(scenario_spec, endpoint, rig_id, realtime, backend,
                 ready=lambda line: click.echo(f"{line} (Ctrl-C to stop)"))
    if code:  # not a clean shutdown (the reason logged above): exit with it
        raise click.exceptions.Exit(code)
