"""The node palette of tree files (trees/xml_tree.py): every skill and condition of skills/ by its
class name, with its ports, and the TreeNodesModel (BehaviorTree.CPP v4) that lets Groot2 open
and edit our trees (`wireclear mission palette`).

A port is a constructor parameter a tree file may set (the skill context is given by the
builder): its type comes from the parameter's annotation (bool, int, float, str, a Literal of
strings, a tuple or sequence of those written `a;b`, or any of them `| None`) and its default
from the parameter's default. `name` is not a port: it is every node's instance name, the
behaviour's name (its default is the skill's own). WasHalted's `guards` are behaviours, so the
port `guard` names the guard (a ReactiveSequence) whose DeviceAlive and NoEstop children they
are."""

from __future__ import annotations

import inspect
import math
import types
import typing
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Literal, Union
from xml.sax.saxutils import quoteattr

import py_trees

from skills.allocate import Allocate
from skills.clearable import Clearable
from skills.device_alive import DeviceAlive
from skills.estimate import Estimate
from skills.estimate_good import EstimateGood
from skills.extract_target import ExtractTarget
from skills.go_home import GoHome
from skills.grasp_target import GraspTarget
from skills.grasp_wire import GraspWire
from skills.let_go_part import LetGoOfPart
from skills.move_wire import MoveWire
from skills.no_estop import NoEstop
from skills.part_report import PartReport, PartsTaken
from skills.path_clear import PathClear
from skills.refused import NotRefused
from skills.release import Release
from skills.seen_since_release import SeenSinceRelease
from skills.sense_wire import SenseWire
from skills.settle import Settle
from skills.simulate import Simulate
from skills.target_reachable import TargetReachable
from skills.was_halted import WasHalted
from skills.wire_off_arms import WireOffArms

NodeKind = Literal["Action", "Condition"]
PortValue = bool | int | float | str | tuple[str, ...]
Base = Literal["bool", "int", "float", "str", "guard"]

# every leaf of skills/ a tree file may use: Actions may run over several ticks, Conditions
# answer on the tick they are asked (tests/trees/test_xml_tree.py checks none is missing)
LEAVES: tuple[tuple[type[py_trees.behaviour.Behaviour], NodeKind], ...] = (
    (Settle, "Action"),
    (SenseWire, "Action"),
    (Estimate, "Action"),
    (Clearable, "Action"),
    (Simulate, "Action"),
    (Allocate, "Action"),
    (GraspWire, "Action"),
    (MoveWire, "Action"),
    (TargetReachable, "Action"),
    (GraspTarget, "Action"),
    (ExtractTarget, "Action"),
    (Release, "Action"),
    (GoHome, "Action"),
    (LetGoOfPart, "Action"),
    (PartReport, "Action"),
    (DeviceAlive, "Condition"),
    (NoEstop, "Condition"),
    (EstimateGood, "Condition"),
    (PathClear, "Condition"),
    (NotRefused, "Condition"),
    (SeenSinceRelease, "Condition"),
    (WireOffArms, "Condition"),
    (WasHalted, "Condition"),
    (PartsTaken, "Condition"),
)
# decorators of the Python trees that BehaviorTree.CPP does not have: the palette declares them
# so Groot2 knows them (its built-in controls and decorators need no model)
EXTRA_DECORATORS = {
    "FailureIsRunning": "FAILURE of the child is RUNNING (py_trees FailureIsRunning): waits "
                        "until the child succeeds",
}
_TYPE_NAMES = {"bool": "bool", "int": "int", "float": "double", "str": "std::string",
               "guard": "std::string"}
_TRUE = ("true", "1")
_FALSE = ("false", "0")


@dataclass(frozen=True)
class PortType:
    base: Base
    choices: tuple[str, ...] = ()  # a Literal's accepted strings
    many: bool = False  # a list, written `a;b`

    def accepted(self) -> str:
        if self.base == "guard":
            return "the name of a ReactiveSequence built before this node (its DeviceAlive " \
                   "and NoEstop children are the guards)"
        one = (" | ".join(self.choices) if self.choices else
               {"bool": "true | false", "int": "an integer", "float": "a number",
                "str": "text"}[self.base])
        return f"{one}, or several separated by ';'" if self.many else one

    def parse(self, text: str) -> PortValue:
        """The value of `text` (ValueError when not accepted)."""
        if self.many:
            items = tuple(x.strip() for x in text.split(";"))
            if not items or any(not x for x in items):
                raise ValueError(text)
            for item in items:
                PortType(self.base, self.choices).parse(item)
            return items
        if self.base == "bool":
            low = text.strip().lower()
            if low in _TRUE or low in _FALSE:
                return low in _TRUE
            raise ValueError(text)
        if self.base == "int":
            return int(text.strip())
        if self.base == "float":
            value = float(text.strip())
            if not math.isfinite(value):
                raise ValueError(text)
            return value
        if self.choices and text not in self.choices:
            raise ValueError(text)
        return text

    def check(self, value: PortValue) -> PortValue:
        """A value taken from the blackboard (a mission parameter, a SubTree's port), as this
        port takes it (ValueError when not accepted)."""
        if isinstance(value, str):
            return self.parse(value)
        if self.many or self.base in ("str", "guard"):
            raise ValueError(value)
        if self.base == "bool":
            if isinstance(value, bool):
                return value
            raise ValueError(value)
        if isinstance(value, bool) or isinstance(value, tuple):
            raise ValueError(value)
        if self.base == "int":
            if isinstance(value, int):
                return value
            raise ValueError(value)
        return float(value)


@dataclass(frozen=True)
class PortSpec:
    name: str  # the XML attribute
    param: str  # the constructor parameter it sets
    type: PortType
    default: str | None  # as written in a tree file; None: none (the skill decides)
    required: bool = False


@dataclass(frozen=True)
class NodeSpec:
    id: str
    kind: NodeKind
    factory: Callable[..., py_trees.behaviour.Behaviour]
    takes_ctx: bool
    ports: tuple[PortSpec, ...]
    description: str

    def port(self, name: str) -> PortSpec | None:
        return next((p for p in self.ports if p.name == name), None)


def _port_type(hint: object) -> tuple[PortType, bool]:
    """The port type of an annotation, and whether None is allowed."""
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if origin in (Union, types.UnionType):
        rest = [a for a in args if a is not type(None)]
        if len(rest) == 1:
            return _port_type(rest[0])[0], True
    elif origin is Literal and args and all(isinstance(a, str) for a in args):
        return PortType("str", tuple(str(a) for a in args)), False
    elif origin in (tuple, Sequence) and args:
        item, _ = _port_type(args[0])
        if not item.many and (origin is not tuple or args[1:] in ((), (Ellipsis,))):
            return PortType(item.base, item.choices, many=True), False
    elif hint is bool:
        return PortType("bool"), False
    elif hint is int:
        return PortType("int"), False
    elif hint is float:
        return PortType("float"), False
    elif hint is str:
        return PortType("str"), False
    raise TypeError(f"no port type for the annotation {hint!r}")


def _text(value: object) -> str | None:
    if value is None or value is inspect.Parameter.empty:
        return None
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, tuple):
        return ";".join(str(v) for v in value)
    return str(value)


def _spec(cls: type[py_trees.behaviour.Behaviour], kind: NodeKind) -> NodeSpec:
    signature = inspect.signature(cls.__init__)
    hints = typing.get_type_hints(cls.__init__)
    ports: list[PortSpec] = []
    takes_ctx = False
    for param in list(signature.parameters.values())[1:]:
        if param.name == "ctx":
            takes_ctx = True
            continue
        if param.name == "name":
            continue
        if cls is WasHalted and param.name == "guards":
            ports.append(PortSpec("guard", "guards", PortType("guard"), None, required=True))
            continue
        ptype, _ = _port_type(hints[param.name])
        ports.append(PortSpec(param.name, param.name, ptype, _text(param.default),
                              required=param.default is inspect.Parameter.empty))
    doc = inspect.getdoc(cls) or inspect.getdoc(inspect.getmodule(cls)) or cls.__name__
    return NodeSpec(cls.__name__, kind, cls, takes_ctx, tuple(ports),
                    " ".join(doc.split("\n\n")[0].split()))


def nodes() -> dict[str, NodeSpec]:
    """Every skill and condition a tree file may use, by ID (its class name)."""
    return {cls.__name__: _spec(cls, kind) for cls, kind in LEAVES}


def tree_nodes_model(indent: str = "  ") -> str:
    """The <TreeNodesModel> element (BehaviorTree.CPP v4, as Groot2 reads it)."""
    lines = [f"{indent}<TreeNodesModel>"]
    for spec in nodes().values():
        head = f"{indent * 2}<{spec.kind} ID={quoteattr(spec.id)}"
        if not spec.ports:
            lines.append(f"{head}/>")
            continue
        lines.append(f"{head}>")
        for port in spec.ports:
            attrs = f"name={quoteattr(port.name)} type={quoteattr(_TYPE_NAMES[port.type.base])}"
            if port.default is not None:
                attrs += f" default={quoteattr(port.default)}"
            what = port.type.accepted() + (" (required)" if port.required else
                                           " (unset: the skill's own default)"
                                           if port.default is None else "")
            lines.append(f"{indent * 3}<input_port {attrs}>{_escape(what)}</input_port>")
        lines.append(f"{indent * 2}</{spec.kind}>")
    for name, what in EXTRA_DECORATORS.items():
        lines.append(f"{indent * 2}<!-- {_escape(what)} -->")
        lines.append(f"{indent * 2}<Decorator ID={quoteattr(name)}/>")
    lines.append(f"{indent}</TreeNodesModel>")
    return "\n".join(lines)


def palette_document() -> str:
    """A whole file Groot2 loads as a palette (`wireclear mission palette`)."""
    return ('<?xml version="1.0" encoding="UTF-8"?>\n<root BTCPP_format="4">\n'
            f"{tree_nodes_model()}\n</root>\n")


def _escape(text: str) -> str:
    return (text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")
            .replace("--", "- -"))
