"""Pictures of a mission tree without a rig: the .dot text (written here, no graphviz needed)
and a PNG drawn with matplotlib (depth left to right, one row per leaf)."""

from __future__ import annotations

import pathlib
from concurrent.futures import ThreadPoolExecutor
from typing import Any, Literal

import py_trees

from devices.client.interfaces import ArmClient, ArmState, CameraClient, GoalHandle, JointTrajectory
from models.errors import WireclearError
from models.geometry.world import parse_world_model
from perception.frame import RGBDFrame
from skills.context import Rig, SkillContext
from skills.services import Services

STYLE = {  # kind -> (dot shape, fill colour, label prefix)
    "Sequence": ("box", "#ffcc80", "→ "),
    "Selector": ("octagon", "#80deea", "? "),
    "Parallel": ("parallelogram", "#ce93d8", "⇉ "),
    "Decorator": ("ellipse", "#e0e0e0", ""),
    "Condition": ("ellipse", "#c5e1a5", ""),
    "Leaf": ("ellipse", "#fff59d", ""),
}
CONDITIONS = ("PathClear", "EstimateGood", "DeviceAlive", "NoEstop")


class Detached(WireclearError):
    """A detached device was used: trees are only drawn, never ticked, without a rig."""


class _DetachedArm(ArmClient):
    def __init__(self, side: Literal["left", "right"]) -> None:
        self.side = side

    def connect(self) -> None: ...

    def disconnect(self) -> None: ...

    def alive(self) -> bool:
        return False

    def read_state(self) -> ArmState | None:
        return None

    def send_trajectory(self, trajectory: JointTrajectory) -> GoalHandle:
        raise Detached("no rig")

    def send_gripper(self, command: Literal["open", "close"], max_force_N: float) -> GoalHandle:
        raise Detached("no rig")

    def cancel(self, handle: GoalHandle) -> None: ...


class _DetachedCamera(CameraClient):
    def connect(self) -> None: ...

    def disconnect(self) -> None: ...

    def alive(self) -> bool:
        return False

    def request_capture(self) -> GoalHandle:
        raise Detached("no rig")

    def take_frame(self, handle: GoalHandle) -> RGBDFrame | None:
        return None


# building a tree reads no world model; the Rig still holds a valid one
_DETACHED_WORLD = parse_world_model({
    "version": 1, "units": "m",
    "panel": {"center": [0.55, 0.0, 0.4], "size": [0.02, 0.9, 0.6]},
    "target": {"position": [0.53, 0.0, 0.36], "quat_wxyz": [1.0, 0.0, 0.0, 0.0],
               "size": [0.05, 0.05, 0.05], "grasp_axis": [-1.0, 0.0, 0.0]},
    "end_effector": {"width": 0.12, "height": 0.06}})


def offline_context() -> SkillContext:
    def unavailable(*_a: Any, **_k: Any) -> Any:
        raise Detached("no services offline")

    services = Services(estimate=unavailable, plan=unavailable, path_clear=unavailable,
                        allocate=unavailable, wire_grasp=unavailable,
                        motion=None)  # type: ignore[arg-type]
    rig = Rig(arms={"left": _DetachedArm("left"), "right": _DetachedArm("right")},
              camera=_DetachedCamera(), world_model=_DETACHED_WORLD)
    return SkillContext(rig=rig, services=services, clock=lambda: 0.0,
                        executor=ThreadPoolExecutor(max_workers=1))


def kind_of(node: py_trees.behaviour.Behaviour) -> str:
    if isinstance(node, py_trees.composites.Sequence):
        return "Sequence"
    if isinstance(node, py_trees.composites.Selector):
        return "Selector"
    if isinstance(node, py_trees.composites.Parallel):
        return "Parallel"
    if isinstance(node, py_trees.decorators.Decorator):
        return "Decorator"
    if type(node).__name__ in CONDITIONS:
        return "Condition"
    return "Leaf"


def label(node: py_trees.behaviour.Behaviour) -> str:
    return STYLE[kind_of(node)][2] + node.name


def to_dot(root: py_trees.behaviour.Behaviour) -> str:
    ids = {id(n): f"n{i}" for i, n in enumerate(root.iterate())}
    lines = [f'digraph "{root.name}" {{', "  rankdir=TB; node [style=filled, fontsize=10];"]
    for node in root.iterate():
        shape, fill, _ = STYLE[kind_of(node)]
        text = label(node).replace('"', r"\"")
        lines.append(f'  {ids[id(node)]} [label="{text}", shape={shape}, fillcolor="{fill}"];')
    for node in root.iterate():
        for child in node.children:
            lines.append(f"  {ids[id(node)]} -> {ids[id(child)]};")
    lines.append("}")
    return "\n".join(lines) + "\n"


def _layout(root: py_trees.behaviour.Behaviour) -> dict[int, tuple[float, float]]:
    pos: dict[int, tuple[float, float]] = {}
    row = [0]

    def place(node: py_trees.behaviour.Behaviour, depth: int) -> float:
        if not node.children:
            y = float(row[0])
            row[0] += 1
        else:
            ys = [place(c, depth + 1) for c in node.children]
            y = sum(ys) / len(ys) if len(ys) > 1 else ys[0]
        pos[id(node)] = (float(depth), y)
        return y

    place(root, 0)
    return pos


def render_png(root: py_trees.behaviour.Behaviour, path: pathlib.Path) -> None:
    import matplotlib  # noqa: PLC0415

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415

    pos = _layout(root)
    depth = max(x for x, _ in pos.values()) + 1
    rows = max(y for _, y in pos.values()) + 1
    fig, ax = plt.subplots(figsize=(2.6 * depth + 1, 0.34 * rows + 1))
    for node in root.iterate():
        x0, y0 = pos[id(node)]
        for child in node.children:
            x1, y1 = pos[id(child)]
            ax.plot([x0 + 0.05, x0 + 0.5, x0 + 0.5, x1 - 0.05], [y0, y0, y1, y1], color="#777",
                    lw=0.8, zorder=1)
    for node in root.iterate():
        x, y = pos[id(node)]
        _, fill, _ = STYLE[kind_of(node)]
        ax.text(x, y, label(node), fontsize=8, va="center", ha="left", zorder=2,
                bbox={"boxstyle": "round,pad=0.25", "fc": fill, "ec": "#444", "lw": 0.6})
    ax.set_xlim(-0.2, depth + 1.5)
    ax.set_ylim(rows, -1)
    ax.axis("off")
    ax.set_title(f"mission tree: {root.name}", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
