"""The `wireclear` command. Each subcommand lives in its own module (executive/cli/<name>.py) and
is imported only when used, so a slow import never slows `wireclear --help`.

Imports inside the functions of executive/cli/*.py are on purpose, for the same reason: a
subcommand imports the runtime, the evaluation, MuJoCo or matplotlib only once it runs (not for
`--help` or a usage error). They are not there to break import cycles: executive has none."""

from __future__ import annotations

import importlib
import importlib.util
import os
import sys

import click

from models.errors import WireclearError

# name -> (module, attribute, one-line help)
COMMANDS: dict[str, tuple[str, str, str]] = {
    "demo": ("executive.cli.demo", "demo", "Run the demo on the simulated rig."),
    "plan": ("executive.cli.plan", "plan", "Choose the clearing action for a scene file."),
    "bench": ("executive.cli.bench", "bench", "Benchmarks: medians and p95."),
    "sim": ("executive.cli.sim", "sim", "Run the simulated rig (MuJoCo) as Zenoh devices."),
    "perceive": ("executive.cli.perceive", "perceive", "Capture and estimate the wire."),
    "calibrate": ("executive.cli.calibrate", "calibrate",
                  "Hand-eye calibration: the camera's pose from a plate on a gripper."),
    "mission": ("executive.cli.mission", "mission",
                "Show or run a mission tree; the node palette for Groot2."),
    "report": ("executive.cli.report", "report", "Render a run directory as markdown."),
    "evaluate": ("executive.cli.evaluate", "evaluate",
                 "Reproduce the thesis's experiment: success and vision tables."),
    "faults": ("executive.cli.faults", "faults", "Run the fault matrix against the sim."),
    "soak": ("executive.cli.soak", "soak",
             "N missions back to back on one rig: outcomes, memory, threads, fds, processes."),
    "fuzz": ("executive.cli.fuzz", "fuzz", "Fuzz the device protocol and file parsers."),
    "rig": ("executive.cli.rig", "rig",
            "The real rig: bring-up check and serving its drivers (docs/hardware.md)."),
    "credentials": ("executive.cli.credentials", "credentials",
                    "Create local credentials and TLS certificates."),
}


class LazyGroup(click.Group):
    def list_commands(self, ctx: click.Context) -> list[str]:
        return [name for name, (mod, _a, _h) in COMMANDS.items() if _available(mod)]

    def get_command(self, ctx: click.Context, cmd_name: str) -> click.Command | None:
        entry = COMMANDS.get(cmd_name)
        if entry is None or not _available(entry[0]):
            return None
        module = importlib.import_module(entry[0])
        command = getattr(module, entry[1])
        if not isinstance(command, click.Command):
            raise TypeError(f"{entry[0]}.{entry[1]} is not a click command")
        return command

    def format_commands(self, ctx: click.Context, formatter: click.HelpFormatter) -> None:
        rows = [(n, COMMANDS[n][2]) for n in self.list_commands(ctx)]
        if rows:
            with formatter.section("Commands"):
                formatter.write_dl(rows)


def _available(module: str) -> bool:
    return importlib.util.find_spec(module) is not None


@click.group(cls=LazyGroup)
def cli() -> None:
    """wireclear: see a wire, simulate pushes, clear the path, take the part out."""


def main() -> None:
    os.environ.setdefault("MUJOCO_GL", "egl")  # headless rendering for the sim
    try:
        rv = cli(standalone_mode=False)
    except click.exceptions.Exit as exc:
        sys.exit(exc.exit_code)
    except click.ClickException as exc:  # usage errors -> 2
        exc.show()
        sys.exit(2)
    except click.exceptions.Abort:
        click.echo("aborted", err=True)
        sys.exit(130)
    except WireclearError as exc:
        click.echo(f"error: {exc}", err=True)
        sys.exit(2)
    sys.exit(rv if isinstance(rv, int) else 0)


if __name__ == "__main__":
    main()
