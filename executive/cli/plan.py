"""`wireclear plan SCENE [--json] [--picture OUT.png]`: choose the clearing action for a scene.

Exit codes: 0 when an action clears the path or the path is already clear, 1 when no candidate
clears, 2 on bad input (one line on stderr, printed by the CLI root from the InputError).
"""

from __future__ import annotations

import json
import pathlib
import sys
from typing import Any

import click
import numpy as np

from models.geometry.scene import Scene, load_scene
from models.planning.planner import Candidate, PlannerParams, PlanResult, plan_clearing

EXIT_OK, EXIT_NOTHING_CLEARS = 0, 1


def run_plan(scene_path: pathlib.Path, as_json: bool, picture: pathlib.Path | None,
             params: PlannerParams | None = None) -> int:
    """Plan, print (text or JSON), optionally draw; return the exit code. Raises InputError on a
    bad scene (the CLI root turns it into one line and exit 2)."""
    scene = load_scene(scene_path)
    result = plan_clearing(scene, params)
    if as_json:
        click.echo(json.dumps(result_to_dict(result, scene_path), indent=1))
    else:
        click.echo(format_text(result, scene, scene_path))
    if picture is not None:
        from executive.pictures.plan_picture import draw_plan  # noqa: PLC0415 (matplotlib is slow)

        draw_plan(result, scene, picture, title=scene_path.name)
        if not as_json:
            click.echo(f"picture: {picture}")
    return EXIT_OK if (result.clears or result.already_clear) else EXIT_NOTHING_CLEARS


def _r(x: float, nd: int = 6) -> float:
    return round(float(x), nd)


def _vec(v: np.ndarray, nd: int = 6) -> list[float]:
    return [_r(c, nd) for c in np.asarray(v).ravel()]


def candidate_to_dict(c: Candidate) -> dict[str, Any]:
    return {
        "order": c.order,
        "grasp_index": c.grasp_index,
        "grasp_point": _vec(c.grasp_point),
        "push_vector": _vec(c.push_vector),
        "force_N": c.force_N,
        "final_grasp_point": _vec(c.final_grasp_point),
        "move_distance_m": _r(c.move_distance_m),
        "verdict": c.verdict,
        "collides_with": list(c.collides_with),
        "margin_m": _r(c.margin_m),
        "contained": c.contained,
        "wire_clearance_m": _r(c.wire_clearance_m),
        "reason": c.reason,
        "iterations": c.iterations,
        "at_rest": c.at_rest,
        "solver": c.solver,
        "final_nodes": [_vec(p) for p in c.final_nodes],
    }


def result_to_dict(result: PlanResult, scene_path: pathlib.Path | None = None) -> dict[str, Any]:
    p = result.params
    return {
        "scene": None if scene_path is None else str(scene_path),
        "action": None if result.action is None else candidate_to_dict(result.action),
        "clears": result.clears,
        "already_clear": result.already_clear,
        "current_clearance_m": _r(result.current_clearance_m),
        "candidates": [candidate_to_dict(c) for c in result.candidates],
        "timing_ms": {k: _r(v, 3) for k, v in result.timing_ms.items()},
        "params": {"grasp_nodes": p.grasp_nodes, "directions": p.directions,
                   "force_N": p.force_N, "method": p.method,
                   "criterion": p.effective_criterion, "solver": p.solver},
    }


def _fmt_vec(v: np.ndarray, nd: int = 3) -> str:
    return "(" + ", ".join(f"{c:+.{nd}f}" for c in v) + ")"


def format_text(result: PlanResult, scene: Scene, scene_path: pathlib.Path) -> str:
    wire = scene.wire
    n_nodes = 0 if wire is None else len(wire.nodes_m)
    radius_mm = 0.0 if wire is None else wire.radius_m * 1e3
    lines = [f"scene: {scene_path} ({n_nodes} nodes, wire radius {radius_mm:.2f} mm, "
             f"method {result.params.method}, criterion {result.params.effective_criterion}, "
             f"solver {result.params.solver})"]
    if result.already_clear:
        lines.append(f"already clear: the wire keeps {result.current_clearance_m * 1e3:.1f} mm "
                     "from the target and end-effector path; no action needed")
    elif result.action is None:
        lines.append(f"NO ACTION CLEARS the path ({len(result.candidates)} candidates tried)")
    else:
        a = result.action
        lines.append(f"action: grasp node {a.grasp_index} at {_fmt_vec(a.grasp_point)} m, push "
                     f"along {_fmt_vec(a.push_vector)} with {a.force_N:.1f} N (moves it "
                     f"{a.move_distance_m * 1e3:.0f} mm to {_fmt_vec(a.final_grasp_point)}) -> "
                     f"{a.reason}")
    if result.candidates:
        lines.append(f"candidates ({len(result.candidates)}, ranked best first):")
        lines.append("  rank  gen  node  push vector                 verdict        margin")
        for rank, c in enumerate(result.candidates, start=1):
            detail = "" if c.verdict == "clears" else f"  {c.reason}"
            lines.append(f"  {rank:>4}  {c.order:>3}  {c.grasp_index:>4}  "
                         f"{_fmt_vec(c.push_vector):<26}  {c.verdict:<13} "
                         f"{c.margin_m * 1e3:+7.1f} mm{detail}")
    timing = ", ".join(f"{k} {v:.2f} ms" for k, v in result.timing_ms.items())
    lines.append(f"timing: {timing}")
    return "\n".join(lines)


@click.command()
@click.argument("scene", type=click.Path(dir_okay=False, path_type=pathlib.Path))
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
@click.option("--picture", type=click.Path(dir_okay=False, path_type=pathlib.Path),
              default=None, help="Draw the candidates on the target plane to this PNG.")
@click.option("--wide", is_flag=True,
              help="Widen the search: 3 grasp nodes x 16 directions (48 candidates).")
@click.option("--grasp-nodes", type=click.IntRange(min=1), default=None,
              help="How many grasp nodes to try, closest projections first [1; 3 with --wide].")
@click.option("--directions", type=click.IntRange(min=1), default=None,
              help="Push/pull directions per grasp node in the N-B plane [8; 16 with --wide].")
@click.option("--force", "force_N", type=click.FloatRange(min=0, min_open=True), default=2.0,
              show_default=True, help="Applied force [N].")
@click.option("--method", type=click.Choice(["batched", "thesis"]), default="batched",
              show_default=True, help="batched: rank by margin; thesis: first that clears.")
@click.option("--criterion", type=click.Choice(["wire", "polygon", "both"]), default=None,
              help="What clears: the projected wire keeps out of the path (wire; batched "
                   "default), the thesis's free-space polygon test (polygon; thesis default), "
                   "or both.")
@click.option("--solver", type=click.Choice(["equilibrium", "dynamic"]), default="equilibrium",
              show_default=True,
              help="Quasi-static equilibrium (dynamic fallback) or Newmark-beta for all.")
def plan(scene: pathlib.Path, as_json: bool, picture: pathlib.Path | None, wide: bool,
         grasp_nodes: int | None, directions: int | None, force_N: float, method: str,
         criterion: str | None, solver: str) -> None:
    """Choose the push that clears the path to the target in SCENE (a scene JSON file)."""
    if grasp_nodes is None:
        grasp_nodes = 3 if wide else 1
    if directions is None:
        directions = 16 if wide else 8
    params = PlannerParams(grasp_nodes=grasp_nodes, directions=directions, force_N=force_N,
                           method=method,  # type: ignore[arg-type]
                           criterion=criterion,  # type: ignore[arg-type]
                           solver=solver)  # type: ignore[arg-type]
    code = run_plan(scene, as_json, picture, params)
    # sys.exit, not ctx.exit: the CLI root runs click with standalone_mode=False, where click
    # returns ctx.exit's code instead of raising it, and the root does not pass it on.
    sys.exit(code)
