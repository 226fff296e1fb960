"""`wireclear rig check | serve`: the real rig (docs/hardware.md).

`rig check --config rig.yaml [--json]` pings and reads every servo (model, firmware, position
against the limits, temperature, voltage, hardware errors) and takes one camera frame; nothing
is torqued on. `--emulated` runs the same check against the emulated hardware (two Protocol 2.0
buses on pseudo-terminals, a software D435i), with `--fault` to inject what a real rig shows.
Exit 0 when everything is ok, 1 when something is not (each named), 2 on bad input.

`rig serve --config rig.yaml` serves the rig's drivers over Zenoh with the same protocol, auth
and ACL as `wireclear sim`; the executive connects to it as to the sim (`--rig ENDPOINT`, with
`--world` or the rig's own world key). `--emulated --world FILE` serves the emulated hardware.
"""

from __future__ import annotations

import json
import pathlib
from collections.abc import Callable
from typing import TYPE_CHECKING

import click

from models.errors import InputError

if TYPE_CHECKING:
    from devices.drivers.bringup import RigCheck
    from devices.server.backend import RigBackend

DEFAULT_ENDPOINT = "tcp/127.0.0.1:7447"


@click.group("rig")
def rig() -> None:
    """The real rig: bring-up check and serving its drivers."""


def _print_check(result: RigCheck) -> None:
    for m in result.motors:
        state = "ok" if m.ok else "NOT OK"
        extra = "" if m.ok else ": " + "; ".join(m.problems)
        click.echo(f"{m.side:<5} {m.name:<16} ID {m.dxl_id:<3} {m.model or '-':<11} "
                   f"fw {m.firmware if m.firmware is not None else '-':<3} "
                   f"{m.temperature_C if m.temperature_C is not None else '-'} C "
                   f"{m.voltage_V if m.voltage_V is not None else '-'} V  {state}{extra}")
    c = result.camera
    click.echo(f"camera {c.serial or '-'}: {'ok' if c.ok else 'NOT OK: ' + '; '.join(c.problems)}"
               + (f" ({c.intrinsics.get('width')}x{c.intrinsics.get('height')}, fx "
                  f"{c.intrinsics.get('fx', 0):.1f} px, depth scale {c.depth_scale_m})"
                  if c.ok else ""))
    click.echo(f"rig: {'ok' if result.ok else 'NOT OK'}")


@rig.command("check")
@click.option("--config", "config_file", type=click.Path(dir_okay=False), default=None,
              help="The rig file (docs/hardware.md).")
@click.option("--emulated", is_flag=True, help="Check the emulated hardware instead.")
@click.option("--fault", "faults", multiple=True, metavar="KIND:SIDE[:ID]",
              help="With --emulated: inject missing:SIDE:ID, overheat:SIDE:ID, "
                   "overload:SIDE:ID, voltage:SIDE:ID or corrupt:SIDE (repeatable).")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
def check(config_file: str | None, emulated: bool, faults: tuple[str, ...],
          as_json: bool) -> None:
    """Ping and read every servo, take one camera frame; nothing moves."""
    from devices.drivers import bringup  # noqa: PLC0415

    if emulated == (config_file is not None):
        raise InputError("config", config_file, "either --config rig.yaml or --emulated")
    if faults and not emulated:
        raise InputError("fault", faults[0], "faults only with --emulated")
    if emulated:
        with bringup.emulated_hardware() as hw:
            bringup.inject(hw, faults)
            result = bringup.check_rig(hw.arms, hw.camera_config, hw.camera)
    else:
        from devices.drivers.real_backend import arm_configs, camera_config  # noqa: PLC0415
        from devices.drivers.rig_config import check_present, load_rig_config  # noqa: PLC0415

        config = load_rig_config(str(config_file))
        arms, cam = arm_configs(config), camera_config(config)
        check_present(config)
        result = bringup.check_rig(arms, cam)
    if as_json:
        click.echo(json.dumps(result.to_dict()))
    else:
        _print_check(result)
    raise click.exceptions.Exit(0 if result.ok else 1)


@rig.command("serve")
@click.option("--config", "config_file", type=click.Path(dir_okay=False), default=None,
              help="The rig file (docs/hardware.md).")
@click.option("--emulated", is_flag=True, help="Serve the emulated hardware (needs --world).")
@click.option("--world", "world_file", type=click.Path(dir_okay=False), default=None,
              help="With --emulated: the world file served as the rig's world key.")
@click.option("--endpoint", default=DEFAULT_ENDPOINT, show_default=True)
@click.option("--rig-id", default=None, help="Key prefix wireclear/<id> [default: the rig "
                                             "file's rig_id; 'sim' when emulated].")
@click.option("--log-level", default="INFO", show_default=True)
def serve(config_file: str | None, emulated: bool, world_file: str | None, endpoint: str,
          rig_id: str | None, log_level: str) -> None:
    """Serve the rig's drivers over Zenoh until SIGINT/SIGTERM (hardware: wall-clock time)."""
    from devices.protocol.session import check_endpoint  # noqa: PLC0415
    from devices.server.process import serve_backend, setup_logging  # noqa: PLC0415

    if emulated == (config_file is not None):
        raise InputError("config", config_file, "either --config rig.yaml or --emulated")
    check_endpoint(endpoint)
    setup_logging(log_level)
    ready: Callable[[str], None] = lambda line: click.echo(f"{line} (Ctrl-C to stop)")  # noqa: E731
    if emulated:
        code = _serve_emulated(world_file, endpoint, rig_id or "sim", ready)
        if code:  # not a clean shutdown (logged): exit with it
            raise click.exceptions.Exit(code)
        return
    from devices.drivers.real_backend import real_backend  # noqa: PLC0415
    from devices.drivers.rig_config import load_rig_config  # noqa: PLC0415

    config = load_rig_config(str(config_file))

    def build() -> tuple[RigBackend, Callable[[str], object]]:
        return real_backend(config), str

    code = serve_backend(build, endpoint, rig_id or config.rig_id, realtime=True, ready=ready)
    if code:  # not a clean shutdown (logged): exit with it
        raise click.exceptions.Exit(code)


def _serve_emulated(world_file: str | None, endpoint: str, rig_id: str,
                    ready: Callable[[str], None]) -> int:
    from devices.drivers import bringup  # noqa: PLC0415
    from devices.drivers.real_backend import emulated_backend  # noqa: PLC0415
    from devices.server.process import serve_backend  # noqa: PLC0415
    from models.geometry.world import load_world_model  # noqa: PLC0415

    if world_file is None:
        raise InputError("world", None, "a world file with the camera's pose (--world)")
    world = load_world_model(pathlib.Path(world_file))
    with bringup.emulated_hardware() as hw:
        def build() -> tuple[RigBackend, Callable[[str], object]]:
            return emulated_backend(hw, world), str

        return serve_backend(build, endpoint, rig_id, realtime=True, ready=ready)
