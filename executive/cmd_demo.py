"""`wireclear demo`: the README's demo command. It grows with the system: today it plans the
clearing action on the shipped example scenes and writes their pictures."""

from __future__ import annotations

import importlib.util
import pathlib

import click

EXAMPLES = pathlib.Path(__file__).resolve().parent.parent / "examples" / "scenes"


@click.command()
@click.option("--out", type=click.Path(file_okay=False, path_type=pathlib.Path),
              default=pathlib.Path("runs/demo"), show_default=True,
              help="Where the pictures go.")
def demo(out: pathlib.Path) -> None:
    """Plan the clearing action on every shipped example scene and write its picture."""
    if importlib.util.find_spec("models.planner") is None:
        raise click.ClickException("the clearing planner (models/planner.py) is not built yet")
    from executive.cmd_plan import run_plan  # noqa: PLC0415 (lazy: heavy imports)

    out.mkdir(parents=True, exist_ok=True)
    scenes = sorted(EXAMPLES.glob("*.json"))
    if not scenes:
        raise click.ClickException(f"no example scenes in {EXAMPLES}")
    for scene in scenes:
        picture = out / f"{scene.stem}.png"
        run_plan(scene, as_json=False, picture=picture)
