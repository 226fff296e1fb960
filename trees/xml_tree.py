"""Trees from files: a BehaviorTree.CPP v4 XML subset, built into the py_trees behaviours the
Python trees use, so a tree file ticks, records and draws as the Python tree it spells out
(trees/clear_wire.xml is trees/clear_wire.py). README, "Write a tree in XML".

    <root BTCPP_format="4" main_tree_to_execute="ID">   (optional with a single tree)
      <BehaviorTree ID="ID"> one node </BehaviorTree> ...
      <TreeNodesModel> ... </TreeNodesModel>             (optional; Groot2's, not read)
    </root>

Nodes (BehaviorTree.CPP's name -> the behaviour built; `name` is the behaviour's name, by
default the node's ID, a skill's own default name, or for a Timeout the Python trees'
"Timeout 60s: <child>"):

- Sequence -> Sequence(memory=True); ReactiveSequence -> Sequence(memory=False); Fallback ->
  Selector(memory=True); ReactiveFallback -> Selector(memory=False); Parallel(success_count,
  failure_count) -> Parallel: success_count -1 (all, the default) SuccessOnAll, 1 SuccessOnOne;
  failure_count 1 only (py_trees fails a Parallel on its first failing child).
- RetryUntilSuccessful or Retry (num_attempts >= 1) -> Retry; Timeout (msec) ->
  skills.timeout.ClockTimeout on the mission clock; Inverter -> Inverter; ForceSuccess ->
  FailureIsSuccess; ForceFailure -> SuccessIsFailure; RunOnce -> OneShot(ON_COMPLETION) (it
  returns its child's final status again: BehaviorTree.CPP's then_skip="false"; py_trees has no
  SKIPPED, so then_skip="true" is refused); FailureIsRunning -> FailureIsRunning (ours: in the
  palette). Decorators tick as py_trees' do: a Retry ticks its child again on the next tick.
- AlwaysSuccess -> Success, AlwaysFailure -> Failure.
- every skill and condition of trees.palette by its class name, ports as attributes.
- SubTree ID="..." is replaced by that tree's root (no node of its own, so the behaviour paths
  are the Python tree's); its `name`, if given, renames that root. Its other attributes are the
  subtree's ports: a literal, or `{key}` from the caller's ports; `_autoremap="true"` passes
  every port of the caller too. A SubTree that includes itself is refused.
- A port value `{key}` is a port of the enclosing SubTree, `{@key}` a mission parameter
  (skills.context.MissionParams: its numbers and flags, and for every `*_s` a `*_ms` in
  milliseconds, for Timeout's msec). In any attribute, `{key}` inside text is replaced by its
  value (names: `name="{what}: sense and estimate"`). Values are read once, when the tree is
  built: ports configure behaviours; the skills exchange their data on the py_trees blackboard.

Every error is a TreeFileError (an InputError) naming the file, the line and the element:
`trees/x.xml:12: <GraspTarge>: unknown node (did you mean GraspTarget?); accepted: ...`."""

from __future__ import annotations

import dataclasses
import difflib
import pathlib
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from xml.parsers import expat

import py_trees
from py_trees.behaviours import Failure, Success
from py_trees.composites import Parallel, Selector, Sequence
from py_trees.decorators import (
    FailureIsRunning,
    FailureIsSuccess,
    Inverter,
    OneShot,
    Retry,
    SuccessIsFailure,
)

from models.errors import InputError
from skills.context import MissionParams, SkillContext
from skills.device_alive import DeviceAlive
from skills.no_estop import NoEstop
from skills.timeout import ClockTimeout
from trees.palette import NodeSpec, PortSpec, PortType, PortValue, nodes

Behaviour = py_trees.behaviour.Behaviour

CONTROLS = ("Sequence", "ReactiveSequence", "Fallback", "ReactiveFallback", "Parallel")
DECORATORS = ("RetryUntilSuccessful", "Retry", "Timeout", "Inverter", "ForceSuccess",
              "ForceFailure", "RunOnce", "FailureIsRunning")
BUILTIN_LEAVES = ("AlwaysSuccess", "AlwaysFailure")
EXPLICIT = ("Action", "Condition", "Control", "Decorator")  # <Action ID="SenseWire"/>


def _port(name: str, base: str, default: str | None = None, required: bool = False) -> PortSpec:
    kinds: dict[str, PortType] = {"int": PortType("int"), "float": PortType("float"),
                                  "bool": PortType("bool")}
    return PortSpec(name, name, kinds[base], default, required)


BUILTIN_PORTS: dict[str, tuple[PortSpec, ...]] = {
    "Parallel": (_port("success_count", "int", "-1"), _port("failure_count", "int", "1")),
    "RetryUntilSuccessful": (_port("num_attempts", "int", required=True),),
    "Retry": (_port("num_attempts", "int", required=True),),
    "Timeout": (_port("msec", "float", required=True),),
    "RunOnce": (_port("then_skip", "bool", "false"),),
}
MAX_DEPTH = 100  # nodes nested in a file, and in the tree built (SubTrees included)
MAX_NODES = 20_000  # behaviours built (SubTrees that include others twice grow exponentially)
_REF = re.compile(r"\{(@?)([A-Za-z_][A-Za-z0-9_]*)\}")
_KEY = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


class TreeFileError(InputError):
    """Bad tree file: `FILE:LINE: <Element>: problem; accepted: ...` on one line."""

    def __init__(self, where: str, problem: str, value: object, accepted: str) -> None:
        super().__init__(where, value, accepted)
        self.problem = problem
        self.args = (f"{where}: {problem}; accepted: {accepted}",)


@dataclass
class Element:
    tag: str
    attrs: dict[str, str]
    line: int
    children: list[Element] = field(default_factory=list)
    text: str = ""


@dataclass(frozen=True)
class TreeFile:
    source: str  # the file as named, for messages
    main: str  # the BehaviorTree ID that is built
    trees: Mapping[str, Element]  # BehaviorTree ID -> its <BehaviorTree> element

    def build(self, ctx: SkillContext) -> Behaviour:
        """A fresh root of the main tree, for this context (raises TreeFileError)."""
        return _Builder(self, ctx).main()


def load(path: str | pathlib.Path) -> TreeFile:
    """Read and check a tree file (its structure: elements, children; the ports are checked
    when it is built)."""
    try:
        data = pathlib.Path(path).read_bytes()
    except OSError as exc:
        raise InputError("tree", str(path), f"a readable tree file ({exc.strerror})") from None
    return parse(data, str(path))


def build_file(path: str | pathlib.Path, ctx: SkillContext) -> Behaviour:
    return load(path).build(ctx)


def parse(data: bytes | str, source: str = "<tree>") -> TreeFile:
    root = _read_xml(data, source)
    where = f"{source}:{root.line}: <{root.tag}>"
    if root.tag != "root":
        raise TreeFileError(where, "not a tree file", root.tag,
                            '<root BTCPP_format="4"> as the document element')
    if root.attrs.get("BTCPP_format") != "4":
        raise TreeFileError(where, "BTCPP_format is not 4", root.attrs.get("BTCPP_format"),
                            'BTCPP_format="4" (BehaviorTree.CPP v4)')
    trees: dict[str, Element] = {}
    models = 0
    for el in root.children:
        at = f"{source}:{el.line}: <{el.tag}>"
        if el.tag == "BehaviorTree":
            tree_id = el.attrs.get("ID")
            if not tree_id:
                raise TreeFileError(at, "missing required attribute ID", None, "ID=\"...\"")
            if tree_id in trees:
                raise TreeFileError(at, f"BehaviorTree {tree_id!r} defined twice", tree_id,
                                    "one BehaviorTree per ID")
            if len(el.children) != 1 or el.text.strip():
                raise TreeFileError(at, f"{len(el.children)} child elements", len(el.children),
                                    "exactly one node")
            trees[tree_id] = el
        elif el.tag == "TreeNodesModel":
            models += 1
            if models > 1:
                raise TreeFileError(at, "a second TreeNodesModel", el.tag, "at most one")
        else:
            raise TreeFileError(at, "unexpected element", el.tag,
                                "BehaviorTree | TreeNodesModel (include is not supported)")
    if not trees:
        raise TreeFileError(where, "no BehaviorTree", None, "at least one <BehaviorTree ID=...>")
    main = root.attrs.get("main_tree_to_execute")
    if main is None:
        if len(trees) != 1:
            raise TreeFileError(where, "main_tree_to_execute missing with several trees", None,
                                " | ".join(trees))
        main = next(iter(trees))
    elif main not in trees:
        raise TreeFileError(where, f"main_tree_to_execute {main!r} is not a BehaviorTree", main,
                            " | ".join(trees))
    tree_file = TreeFile(source, main, trees)
    for el in trees.values():
        _check_shape(tree_file, el.children[0])
    return tree_file


def mission_blackboard(params: MissionParams) -> dict[str, PortValue]:
    """What `{@key}` reads: the mission parameters that are numbers or flags, and for every
    `*_s` the same in milliseconds as `*_ms`."""
    out: dict[str, PortValue] = {}
    for f in dataclasses.fields(params):
        value = getattr(params, f.name)
        if isinstance(value, bool | int | float):
            out[f.name] = value
            if f.name.endswith("_s") and not isinstance(value, bool):
                out[f.name[:-2] + "_ms"] = float(value) * 1000.0
    return out


# --- reading -------------------------------------------------------------------------------


def _read_xml(data: bytes | str, source: str) -> Element:
    """The document as Elements with their line numbers (expat; no DTD, no entities)."""
    parser = expat.ParserCreate()
    stack: list[Element] = []
    top: list[Element] = []

    def start(tag: str, attrs: dict[str, str]) -> None:
        el = Element(tag, dict(attrs), parser.CurrentLineNumber)
        if len(stack) >= MAX_DEPTH:
            raise TreeFileError(f"{source}:{el.line}: <{tag}>", "nested too deep", len(stack),
                                f"at most {MAX_DEPTH} levels")
        (stack[-1].children if stack else top).append(el)
        stack.append(el)

    def end(tag: str) -> None:
        stack.pop()

    def text(data: str) -> None:
        if stack:
            stack[-1].text += data

    def doctype(name: str, sysid: str | None, pubid: str | None, internal: bool) -> None:
        raise TreeFileError(f"{source}:{parser.CurrentLineNumber}: <!DOCTYPE {name}>",
                            "a document type declaration", name, "none (no DTD, no entities)")

    parser.StartElementHandler = start
    parser.EndElementHandler = end
    parser.CharacterDataHandler = text
    parser.StartDoctypeDeclHandler = doctype
    try:
        parser.Parse(data, True)
    except expat.ExpatError as exc:
        what = f"malformed XML ({expat.ErrorString(exc.code)}, column {exc.offset + 1})"
        raise TreeFileError(f"{source}:{exc.lineno}", what, source, "well-formed XML") from None
    if not top:
        raise TreeFileError(f"{source}:1", "no document element", source, "well-formed XML")
    return top[0]


def _known() -> str:
    return (f"a skill or condition ({' | '.join(nodes())}), a control ({' | '.join(CONTROLS)}), "
            f"a decorator ({' | '.join(DECORATORS)}), {' | '.join(BUILTIN_LEAVES)}, SubTree")


def _node_id(tree_file: TreeFile, el: Element) -> str:
    """The node's ID (the tag, or the ID of an explicit <Action ID=...>), known or refused."""
    where = f"{tree_file.source}:{el.line}: <{el.tag}>"
    node_id = el.tag
    if el.tag in EXPLICIT:
        if "ID" not in el.attrs:
            raise TreeFileError(where, "missing required attribute ID", None, _known())
        node_id = el.attrs["ID"]
        where = f"{tree_file.source}:{el.line}: <{el.tag} ID={node_id!r}>"
    known = [*nodes(), *CONTROLS, *DECORATORS, *BUILTIN_LEAVES, "SubTree"]
    if node_id not in known:
        near = difflib.get_close_matches(node_id, known, n=1)
        hint = f" (did you mean {near[0]}?)" if near else ""
        raise TreeFileError(where, f"unknown node{hint}", node_id, _known())
    return node_id


def _check_shape(tree_file: TreeFile, el: Element) -> None:
    """Every tree, reached from the main one or not: known nodes, children as their kind has."""
    node_id = _node_id(tree_file, el)
    where = f"{tree_file.source}:{el.line}: <{el.tag}>"
    if el.text.strip():
        raise TreeFileError(where, "text inside a node", el.text.strip(),
                            "child elements and attributes only")
    n = len(el.children)
    if node_id in CONTROLS and n == 0:
        raise TreeFileError(where, "a control node with no children", n, "1 or more children")
    if node_id in DECORATORS and n != 1:
        raise TreeFileError(where, f"a decorator with {n} children", n, "exactly one child")
    if node_id not in CONTROLS and node_id not in DECORATORS and n:
        raise TreeFileError(where, f"a leaf with {n} children", n, "no children")
    if node_id == "SubTree" and "ID" not in el.attrs:
        raise TreeFileError(where, "missing required attribute ID", None,
                            " | ".join(tree_file.trees))
    for child in el.children:
        _check_shape(tree_file, child)


# --- building ------------------------------------------------------------------------------


@dataclass(frozen=True)
class _Scope:
    ports: Mapping[str, PortValue]  # `{key}`
    tree: str  # the BehaviorTree being built
    stack: tuple[str, ...]  # the SubTrees that led here, outermost first


class _Builder:
    def __init__(self, tree_file: TreeFile, ctx: SkillContext) -> None:
        self.file = tree_file
        self.ctx = ctx
        self.specs = nodes()
        self.params = mission_blackboard(ctx.params)
        self.built: list[Behaviour] = []  # in the order built (WasHalted's guard)
        self.depth = 0

    def main(self) -> Behaviour:
        main = self.file.main
        return self.node(self.file.trees[main].children[0], _Scope(self.params, main, (main,)))

    def where(self, el: Element) -> str:
        tag = f"{el.tag} ID={el.attrs['ID']!r}" if el.tag in EXPLICIT or el.tag == "SubTree" \
            else el.tag
        return f"{self.file.source}:{el.line}: <{tag}>"

    # values

    def lookup(self, el: Element, attr: str, ref: re.Match[str], scope: _Scope) -> PortValue:
        mission, key = ref.group(1) == "@", ref.group(2)
        table = self.params if mission else scope.ports
        if key not in table:
            if mission:
                accepted = "a mission parameter: " + " | ".join(sorted(self.params))
            else:
                ports = " | ".join(sorted(scope.ports)) if scope.stack[1:] else ""
                accepted = (f"a port of SubTree {scope.tree} ({ports or 'it has none'}), or "
                            "{@key}: a mission parameter" if scope.stack[1:] else
                            "a mission parameter (the main tree's ports are the mission "
                            "parameters)")
            raise TreeFileError(self.where(el), f"{attr}: {ref.group(0)} is not set", key,
                                accepted)
        return table[key]

    def value(self, el: Element, attr: str, text: str, scope: _Scope) -> PortValue:
        whole = _REF.fullmatch(text)
        if whole:
            return self.lookup(el, attr, whole, scope)
        return _REF.sub(lambda m: _show(self.lookup(el, attr, m, scope)), text)

    def ports(self, el: Element, attrs: Mapping[str, str], specs: tuple[PortSpec, ...],
              scope: _Scope) -> dict[str, PortValue]:
        """The ports set on `el` (by parameter name), each checked; `name` is not a port."""
        by_name = {p.name: p for p in specs}
        out: dict[str, PortValue] = {}
        for attr, text in attrs.items():
            if attr == "name":
                continue
            spec = by_name.get(attr)
            if spec is None:
                raise TreeFileError(self.where(el), f"unknown port {attr!r}", attr,
                                    " | ".join(["name", *by_name]))
            value = self.value(el, attr, text, scope)
            try:
                out[spec.param] = spec.type.check(value)
            except ValueError:
                raise TreeFileError(self.where(el), f"bad value {value!r} for port {attr!r}", value,
                                    spec.type.accepted()) from None
        for spec in specs:
            if spec.required and spec.name not in attrs:
                raise TreeFileError(self.where(el), f"missing required port {spec.name!r}", None,
                                    spec.type.accepted())
        return out

    def name(self, el: Element, scope: _Scope, default: str) -> str:
        text = el.attrs.get("name")
        return default if text is None else _show(self.value(el, "name", text, scope))

    # nodes

    def node(self, el: Element, scope: _Scope) -> Behaviour:
        if self.depth >= MAX_DEPTH or len(self.built) >= MAX_NODES:
            raise TreeFileError(self.where(el), "the tree built grows too large", scope.tree,
                                f"at most {MAX_DEPTH} levels and {MAX_NODES} behaviours, "
                                "SubTrees included")
        self.depth += 1
        try:
            return self._node(el, scope)
        finally:
            self.depth -= 1

    def _node(self, el: Element, scope: _Scope) -> Behaviour:
        node_id = el.attrs["ID"] if el.tag in EXPLICIT else el.tag
        attrs = {k: v for k, v in el.attrs.items() if not (el.tag in EXPLICIT and k == "ID")}
        if node_id == "SubTree":
            return self.subtree(el, scope)
        if node_id in CONTROLS:
            behaviour: Behaviour = self.control(el, node_id, attrs, scope)
        elif node_id in DECORATORS:
            behaviour = self.decorator(el, node_id, attrs, scope)
        elif node_id in BUILTIN_LEAVES:
            self.ports(el, attrs, (), scope)
            name = self.name(el, scope, node_id)
            behaviour = Success(name) if node_id == "AlwaysSuccess" else Failure(name)
        else:
            behaviour = self.leaf(el, self.specs[node_id], attrs, scope)
        self.built.append(behaviour)
        return behaviour

    def control(self, el: Element, node_id: str, attrs: Mapping[str, str],
                scope: _Scope) -> Behaviour:
        ports = self.ports(el, attrs, BUILTIN_PORTS.get(node_id, ()), scope)
        name = self.name(el, scope, node_id)
        children = [self.node(child, scope) for child in el.children]
        if node_id in ("Sequence", "ReactiveSequence"):
            return Sequence(name, memory=node_id == "Sequence", children=children)
        if node_id in ("Fallback", "ReactiveFallback"):
            return Selector(name, memory=node_id == "Fallback", children=children)
        success, failure = ports.get("success_count", -1), ports.get("failure_count", 1)
        if failure != 1:
            raise TreeFileError(self.where(el), "failure_count other than 1", failure,
                                "1 (py_trees' Parallel fails on its first failing child)")
        policy: py_trees.common.ParallelPolicy.Base
        if success in (-1, len(children)):
            policy = py_trees.common.ParallelPolicy.SuccessOnAll(synchronise=True)
        elif success == 1:
            policy = py_trees.common.ParallelPolicy.SuccessOnOne()
        else:
            raise TreeFileError(self.where(el), "success_count neither 1 nor all", success,
                                f"-1 or {len(children)} (all children), or 1")
        return Parallel(name, policy=policy, children=children)

    def decorator(self, el: Element, node_id: str, attrs: Mapping[str, str],
                  scope: _Scope) -> Behaviour:
        ports = self.ports(el, attrs, BUILTIN_PORTS.get(node_id, ()), scope)
        child = self.node(el.children[0], scope)
        if node_id == "Timeout":
            msec = ports["msec"]
            if not isinstance(msec, int | float):
                raise TypeError(f"Timeout msec {msec!r}")  # the port's type is a number
            if msec < 0:
                raise TreeFileError(self.where(el), "a negative timeout", msec,
                                    "milliseconds >= 0")
            duration_s = msec / 1000.0
            return ClockTimeout(self.name(el, scope, f"Timeout {duration_s:g}s: {child.name}"),
                                child, duration_s, self.ctx.clock)
        name = self.name(el, scope, node_id)
        if node_id in ("RetryUntilSuccessful", "Retry"):
            attempts = ports["num_attempts"]
            if not isinstance(attempts, int) or isinstance(attempts, bool) or attempts < 1:
                raise TreeFileError(self.where(el), "num_attempts below 1", attempts,
                                    "an integer >= 1 (py_trees' Retry has no endless retry)")
            return Retry(name, child, attempts)
        if node_id == "RunOnce":
            if ports.get("then_skip", False):
                raise TreeFileError(self.where(el), "then_skip=\"true\"", True,
                                    "false (py_trees has no SKIPPED: the child's final status "
                                    "is returned again)")
            return OneShot(name, child, py_trees.common.OneShotPolicy.ON_COMPLETION)
        wrappers: dict[str, Callable[[str, Behaviour], Behaviour]] = {
            "Inverter": lambda n, c: Inverter(n, c),
            "ForceSuccess": lambda n, c: FailureIsSuccess(n, c),
            "ForceFailure": lambda n, c: SuccessIsFailure(n, c),
            "FailureIsRunning": lambda n, c: FailureIsRunning(n, c),
        }
        return wrappers[node_id](name, child)

    def leaf(self, el: Element, spec: NodeSpec, attrs: Mapping[str, str],
             scope: _Scope) -> Behaviour:
        kwargs: dict[str, object] = dict(self.ports(el, attrs, spec.ports, scope))
        if "name" in attrs:
            kwargs["name"] = self.name(el, scope, spec.id)
        if "guards" in kwargs:
            kwargs["guards"] = self.guards(el, str(kwargs["guards"]))
        return spec.factory(self.ctx, **kwargs) if spec.takes_ctx else spec.factory(**kwargs)

    def guards(self, el: Element, guard: str) -> list[Behaviour]:
        """WasHalted's guards: the DeviceAlive and NoEstop children of the ReactiveSequence
        named `guard`, built before it."""
        found = [b for b in self.built if b.name == guard]
        if len(found) != 1 or not isinstance(found[0], Sequence) or found[0].memory:
            what = ("no behaviour" if not found else f"{len(found)} behaviours" if found[1:]
                    else f"a {type(found[0]).__name__}, not a ReactiveSequence,")
            raise TreeFileError(self.where(el), f"guard: {what} named {guard!r} built before "
                                "it", guard, "the name of one ReactiveSequence earlier in the "
                                "tree (its DeviceAlive and NoEstop children are the guards)")
        conditions: list[Behaviour] = [c for c in found[0].children
                                       if isinstance(c, DeviceAlive | NoEstop)]
        if not conditions:
            raise TreeFileError(self.where(el), f"guard: {guard!r} has no DeviceAlive or "
                                "NoEstop child", guard, "a guard with DeviceAlive or NoEstop "
                                "children")
        return conditions

    def subtree(self, el: Element, scope: _Scope) -> Behaviour:
        tree_id = el.attrs["ID"]
        if tree_id not in self.file.trees:
            raise TreeFileError(self.where(el), f"no BehaviorTree {tree_id!r}", tree_id,
                                " | ".join(self.file.trees))
        if tree_id in scope.stack:
            cycle = " -> ".join([*scope.stack[scope.stack.index(tree_id):], tree_id])
            raise TreeFileError(self.where(el), f"SubTree cycle {cycle}", tree_id,
                                "SubTrees that do not include themselves")
        autoremap = False
        ports: dict[str, PortValue] = {}
        for attr, text in el.attrs.items():
            if attr in ("ID", "name"):
                continue
            if attr == "_autoremap":
                try:
                    autoremap = bool(PortType("bool").parse(text))
                except ValueError:
                    raise TreeFileError(self.where(el), "bad value for _autoremap", text,
                                        "true | false") from None
                continue
            if not _KEY.fullmatch(attr):
                raise TreeFileError(self.where(el), f"bad port name {attr!r}", attr,
                                    "a name of letters, digits and _")
            ports[attr] = self.value(el, attr, text, scope)
        inner = _Scope({**(scope.ports if autoremap else {}), **ports}, tree_id,
                       (*scope.stack, tree_id))
        root = self.node(self.file.trees[tree_id].children[0], inner)
        if "name" in el.attrs:
            root.name = self.name(el, scope, root.name)
        return root


def _show(value: PortValue) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return f"{value:g}"
    if isinstance(value, tuple):
        return ";".join(value)
    return str(value)
