"""The picture of a clearing plan: what an engineer looks at to trust it.

Left: the target plane as seen from the robots (u right, v up, millimetres, origin at the
target): target and end-effector polygons, the wire as seen, every candidate's final wire coloured
by verdict, the chosen one thick with its free-space polygon and push arrow. Right: the same
seen from above the plane (u against the distance out of the panel), which shows why the
candidates pushing toward the panel collide.
"""

from __future__ import annotations

import pathlib

import numpy as np
import shapely

from models.geometry.scene import Box, Scene, Sphere
from models.planning.planner import PlanResult

COLOURS = {"clears": "#1a9850", "not_contained": "#f39c12", "collides": "#d73027"}


def draw_plan(result: PlanResult, scene: Scene, out: pathlib.Path, title: str = "") -> None:
    import matplotlib  # noqa: PLC0415 (lazy: only pictures need it)

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415
    from matplotlib.patches import Circle  # noqa: PLC0415
    from matplotlib.patches import Polygon as PolygonPatch  # noqa: PLC0415

    plane = result.plane
    mm = 1e3
    fig, (ax, side) = plt.subplots(1, 2, figsize=(13, 6.5),
                                   gridspec_kw={"width_ratios": [2.2, 1]})

    # obstacles as their silhouettes on the plane
    for ob in scene.obstacles:
        if isinstance(ob, Box):
            signs = np.array([[a, b, c] for a in (-1, 1) for b in (-1, 1) for c in (-1, 1)])
            corners = ob.center_m + (signs * ob.size_m / 2) @ ob.R_world_box.T
            hull = shapely.convex_hull(shapely.multipoints(plane.to_2d(corners)))
            ax.add_patch(PolygonPatch(np.asarray(hull.exterior.coords) * mm, closed=True,
                                      fc="#bbbbbb", ec="#777777", alpha=0.6))
            label_at = plane.to_2d(ob.center_m) * mm
        elif isinstance(ob, Sphere):
            label_at = plane.to_2d(ob.center_m) * mm
            ax.add_patch(Circle(tuple(label_at), ob.radius_m * mm, fc="#bbbbbb", ec="#777777",
                                alpha=0.6))
        if np.hypot(*label_at) > 90:  # names near the target would hide it
            ax.annotate(ob.name, tuple(label_at), ha="center", va="center", fontsize=8,
                        color="#444444", clip_on=True)
    ax.add_patch(PolygonPatch(np.zeros((3, 2)), closed=True, fc="#bbbbbb", ec="#777777",
                              alpha=0.6, label="obstacles (silhouettes)"))

    action = result.action
    if action is not None:
        ax.add_patch(PolygonPatch(action.free_space_uv * mm, closed=True, fc="#a6d96a",
                                  ec="#1a9850", alpha=0.35, lw=1.5, ls="--", zorder=2,
                                  label="free-space polygon (chosen)"))
    ax.add_patch(PolygonPatch(result.end_effector_uv * mm, closed=True, fc="#4575b4",
                              ec="#313695", alpha=0.35, lw=1.5, label="end-effector footprint",
                              zorder=3))
    ax.add_patch(PolygonPatch(result.target_uv * mm, closed=True, fc="#fdae61", ec="#e66100",
                              alpha=0.8, lw=1.5, label="target", zorder=4))

    seen: set[str] = set()
    extent: list[np.ndarray] = [result.end_effector_uv * mm, result.target_uv * mm]
    # label every candidate with its generation order when few; else the best five only
    shown = result.candidates if len(result.candidates) <= 16 else result.candidates[:5]
    labelled = {c.order for c in shown}
    for c in reversed(result.candidates):  # best drawn last, on top
        uv = plane.to_2d(c.final_nodes) * mm
        label = None if c.verdict in seen else f"candidate: {c.verdict}"
        seen.add(c.verdict)
        ax.plot(uv[:, 0], uv[:, 1], "-", color=COLOURS[c.verdict], lw=1.0, alpha=0.7,
                label=label, zorder=5)
        extent.append(uv)
        if c.order in labelled:
            ax.annotate(str(c.order), tuple(uv[c.grasp_index]), fontsize=7,
                        color=COLOURS[c.verdict], xytext=(3, 3), textcoords="offset points")

    wire = scene.wire
    if wire is not None:
        uv0 = plane.to_2d(wire.nodes_m) * mm
        ax.plot(uv0[:, 0], uv0[:, 1], "o--", color="black", ms=3, lw=1.5, label="wire as seen",
                zorder=6)
        extent.append(uv0)
    if action is not None:
        uv = plane.to_2d(action.final_nodes) * mm
        ax.plot(uv[:, 0], uv[:, 1], "o-", color=COLOURS["clears"], ms=4, lw=3, zorder=7,
                label=f"chosen: node {action.grasp_index}, margin {action.margin_m * mm:.0f} mm")
        start = plane.to_2d(action.grasp_point) * mm
        arrow = np.array([action.push_vector @ plane.u, action.push_vector @ plane.v])
        ax.annotate("", xy=tuple(start + arrow * 60), xytext=tuple(start),
                    arrowprops={"arrowstyle": "-|>", "color": "black", "lw": 2}, zorder=8)
        ax.plot(*start, "s", color="black", ms=7, zorder=8,
                label=f"grasp point, push {action.force_N} N")

    pts = np.concatenate(extent)
    lo, hi = pts.min(axis=0) - 40, pts.max(axis=0) + 40  # the wires and the path, not far walls
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    ax.set_xlabel("u [mm]  (right, seen from the robots)")
    ax.set_ylabel("v [mm]  (up)")
    if result.already_clear:
        verdict = f"already clear ({result.current_clearance_m * mm:.0f} mm)"
    elif action is None:
        verdict = "NO CANDIDATE CLEARS"
    else:
        verdict = f"clears: node {action.grasp_index}, candidate {action.order}"
    ax.set_title(f"{title}  target plane - {verdict}", fontsize=11)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.1), ncol=3, fontsize=8)

    _draw_side(side, result, scene, mm)
    total = result.timing_ms.get("total", float("nan"))
    if result.already_clear:
        head = "path already clear: no push simulated"
    else:
        head = (f"{len(result.candidates)} candidates, {result.params.method} method, "
                f"{result.params.solver} solver")
    fig.suptitle(f"{head}, planned in {total:.1f} ms", fontsize=10)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)


def _draw_side(side: object, result: PlanResult, scene: Scene, mm: float) -> None:
    """The in-plane axis along the wire's span (u for a horizontal wire, v for a vertical one)
    against the distance out of the panel: the wire seen from the side, panel and target."""
    from matplotlib.axes import Axes  # noqa: PLC0415
    from matplotlib.patches import Rectangle  # noqa: PLC0415

    if not isinstance(side, Axes):
        return
    plane = result.plane
    ax_i, ax_name = 0, "u"
    if scene.wire is not None:
        span = plane.to_2d(scene.wire.nodes_m[-1]) - plane.to_2d(scene.wire.nodes_m[0])
        if abs(span[1]) > abs(span[0]):
            ax_i, ax_name = 1, "v"

    def depth(p: np.ndarray) -> np.ndarray:
        return (np.asarray(p) - plane.origin_m) @ plane.normal * mm

    panel_mid = float(depth(scene.panel.center_m))
    panel_half = _half_extent(scene.panel, plane.normal) * mm
    side.axhspan(panel_mid - panel_half, panel_mid + panel_half, color="#8c6d31", alpha=0.5,
                 label="panel")
    t = scene.target
    half_n = _half_extent_target(t.size_m, t.R_world_target, plane.normal) * mm
    u_lo, u_hi = result.target_uv[:, ax_i].min() * mm, result.target_uv[:, ax_i].max() * mm
    side.add_patch(Rectangle((u_lo, -half_n), u_hi - u_lo, 2 * half_n, fc="#fdae61",
                             ec="#e66100", label="target"))
    for c in reversed(result.candidates):
        uv = plane.to_2d(c.final_nodes) * mm
        side.plot(uv[:, ax_i], depth(c.final_nodes), "-", color=COLOURS[c.verdict], lw=1, alpha=0.7)
    if scene.wire is not None:
        uv0 = plane.to_2d(scene.wire.nodes_m) * mm
        side.plot(uv0[:, ax_i], depth(scene.wire.nodes_m), "o--", color="black", ms=3,
                  label="wire as seen")
    if result.action is not None:
        a = result.action
        side.plot(plane.to_2d(a.final_nodes)[:, ax_i] * mm, depth(a.final_nodes), "o-",
                  color=COLOURS["clears"], ms=4, lw=3, label="chosen")
    side.grid(True, alpha=0.3)
    side.set_xlabel(f"{ax_name} [mm]")
    side.set_ylabel("out of the panel, toward the robots [mm]")
    side.set_title("side view: along the wire's span", fontsize=10)
    side.legend(loc="upper center", bbox_to_anchor=(0.5, -0.1), ncol=2, fontsize=8)


def _half_extent(box: Box, axis: np.ndarray) -> float:
    return _half_extent_target(box.size_m, box.R_world_box, axis)


def _half_extent_target(size: np.ndarray, R: np.ndarray, axis: np.ndarray) -> float:
    return float(np.sum(np.abs(R.T @ axis) * size / 2))
