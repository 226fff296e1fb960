"""The repository's import graph: no circles, and the layering the packages promise.

The graph is read with `ast` from every module of PACKAGES, counting every import statement
wherever it stands: at module level, inside functions and methods, under `if TYPE_CHECKING:`.
An import inside a function still makes one module depend on another; it only hides a circle
from the interpreter. Edges (grimp's convention): `import a.b.c` and `from a.b import c`, with
`a.b.c` a module, depend on `a.b.c`; `from a.b import name` depends on `a.b`; the parent
packages' `__init__` modules that Python also runs are not counted as edges.
"""

from __future__ import annotations

import ast
import functools
import pathlib
import subprocess
import sys
from collections.abc import Iterator

from tests.paths import ROOT

PACKAGES = ("executive", "devices", "models", "perception", "skills", "trees", "bench")
MIDDLEWARE = ("zenoh", "py_trees", "mujoco")  # never imported by models/ or perception/
ABOVE_DEVICES = ("skills", "trees", "executive")  # devices/ imports nothing of these



def _modules() -> dict[str, pathlib.Path]:
    out: dict[str, pathlib.Path] = {}
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            parts = list(path.relative_to(ROOT).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join(parts)] = path
    return out


MODULES = _modules()


def _imported_names(module: str, path: pathlib.Path) -> Iterator[str]:
    """Absolute dotted names this module imports, every statement counted (see the docstring):
    for `from a import b` both `a.b` and `a` are candidates; `_resolve` keeps the module."""
    package = module.split(".") if path.name == "__init__.py" else module.split(".")[:-1]
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
        if isinstance(node, ast.Import):
            yield from (alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[:len(package) - (node.level - 1)]
                source = ".".join(base + ([node.module] if node.module else []))
            else:
                source = node.module or ""
            for alias in node.names:
                candidate = f"{source}.{alias.name}"
                yield candidate if candidate in MODULES else source


def _resolve(name: str) -> str | None:
    """The repository module a dotted name lands in, or None for third-party / stdlib."""
    while name:
        if name in MODULES:
            return name
        name = name.rpartition(".")[0]
    return None


@functools.cache
def _graph() -> dict[str, set[str]]:
    graph: dict[str, set[str]] = {m: set() for m in MODULES}
    for module, path in MODULES.items():
        for name in _imported_names(module, path):
            target = _resolve(name)
            if target is not None and target != module:
                graph[module].add(target)
    return graph


def _external(module: str) -> set[str]:
    """Top-level names of what a module imports from outside the repository."""
    return {name.split(".")[0] for name in _imported_names(module, MODULES[module])
            if _resolve(name) is None and name}


def _components(graph: dict[str, set[str]]) -> list[set[str]]:
    """Strongly connected components with more than one module (Tarjan, iterative)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    out: list[set[str]] = []
    for root in sorted(graph):
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = len(index)
        stack.append(root)
        on_stack.add(root)
        while work:
            node, children = work[-1]
            child = next(children, None)
            if child is not None:
                if child not in index:
                    index[child] = low[child] = len(index)
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(sorted(graph[child]))))
                elif child in on_stack:
                    low[node] = min(low[node], index[child])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[node])
            if low[node] == index[node]:
                component = set()
                while True:
                    member = stack.pop()
                    on_stack.discard(member)
                    component.add(member)
                    if member == node:
                        break
                if len(component) > 1:
                    out.append(component)
    return out


def _cycles(graph: dict[str, set[str]], limit: int = 10_000) -> list[tuple[str, ...]]:
    """Every elementary cycle, each rotated to start at its smallest module name (up to `limit`;
    beyond it the rest of a component is reported as one pseudo-cycle of its sorted members)."""
    found: list[tuple[str, ...]] = []
    for component in _components(graph):
        members = sorted(component)
        count = 0
        for i, start in enumerate(members):
            allowed = set(members[i:])  # cycles through smaller names were found from those
            path = [start]
            work = [iter(sorted(graph[start] & allowed))]
            while work and count < limit:
                child = next(work[-1], None)
                if child is None:
                    work.pop()
                    path.pop()
                elif child == start:
                    found.append(tuple(path))
                    count += 1
                elif child not in path:
                    path.append(child)
                    work.append(iter(sorted(graph[child] & allowed)))
        if count >= limit:
            found.append(("<more cycles among>", *members))
    return sorted(found)


def _show(cycle: tuple[str, ...]) -> str:
    return " -> ".join((*cycle, cycle[0]))


def test_no_import_cycles() -> None:
    cycles = _cycles(_graph())
    assert not cycles, f"{len(cycles)} import cycle(s):\n" + "\n".join(map(_show, cycles))


def test_the_cycle_finder_sees_imports_inside_functions(tmp_path: pathlib.Path) -> None:
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a", "d"}, "d": {"d2"}, "d2": {"d"}, "e": set()}
    assert _cycles(graph) == [("a", "b", "c"), ("d", "d2")]
    source = "def f():\n    from devices.rig import scenario\n"
    path = tmp_path / "m.py"
    path.write_text(source)
    assert list(_imported_names("devices.rig.x", path)) == ["devices.rig.scenario"]


def test_models_and_perception_import_no_middleware() -> None:
    bad = {m: sorted(_external(m) & set(MIDDLEWARE)) for m in MODULES
           if m.split(".")[0] in ("models", "perception")}
    assert not {m: names for m, names in bad.items() if names}


def test_devices_import_nothing_of_skills_trees_or_the_executive() -> None:
    graph = _graph()
    bad = {m: sorted(t for t in targets if t.split(".")[0] in ABOVE_DEVICES)
           for m, targets in graph.items() if m.split(".")[0] == "devices"}
    assert not {m: names for m, names in bad.items() if names}


def test_parsing_a_scenario_spec_imports_no_mujoco() -> None:
    """Parsing (and validating) a SPEC, the world model of an explicit scenario, the device server
    with the fake backend and the file fuzzer run without MuJoCo; drawing is the separate step."""
    code = ("import sys\n"
            "import devices.rig.scenario_spec as s\n"
            "spec = s.parse_scenario_spec('seed=3,thickness=0.25in,layout=vertical')\n"
            "assert spec == s.SeededSpec(3, 0.25 * 0.0254, 'vertical'), spec\n"
            "import devices.rig.world_model, devices.server.process, devices.fuzz.files\n"
            "assert 'mujoco' not in sys.modules, 'mujoco imported'\n")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         cwd=ROOT, timeout=120)
    assert run.returncode == 0, run.stderr


DECISION_SIDE = ("skills", "trees", "perception", "models", "executive.runtime")
SIM_SIDE = ("devices.rig", "devices.server")  # the MuJoCo rig and the device process


def _reach(graph: dict[str, set[str]], start: str) -> set[str]:
    seen, todo = {start}, [start]
    while todo:
        for nxt in graph[todo.pop()]:
            if nxt not in seen:
                seen.add(nxt)
                todo.append(nxt)
    return seen


def test_the_decision_side_never_reaches_the_sim() -> None:
    """Nothing under skills/, trees/, perception/, models/ or the executive's runtime imports
    mujoco or the rig package, directly or through another module: it gets only what a real
    rig gives (frames, joint states, efforts, the world model)."""
    graph = _graph()
    bad: dict[str, list[str]] = {}
    for module in MODULES:
        if not any(module == p or module.startswith(p + ".") for p in DECISION_SIDE):
            continue
        reached = _reach(graph, module)
        hits = sorted(m for m in reached if any(m == s or m.startswith(s + ".")
                                                for s in SIM_SIDE))
        hits += sorted(f"{m} imports mujoco" for m in reached if "mujoco" in _external(m))
        if hits:
            bad[module] = hits
    assert not bad, bad
    # the check sees such a path where there is one: the CLI may start and draw the sim
    assert any(m.startswith("devices.rig") for m in _reach(graph, "executive.cli.sim"))


SIM_READS = ("ground_truth",)  # SimControl.ground_truth: the sim's truth and its verdict


def test_the_decision_side_never_reads_the_sims_truth() -> None:
    """No call of the sim control's readers (the `sim/*` keys: ground truth, the verdict) in
    skills/, trees/, perception/, models/ or the executive's runtime: the verdict is read by the
    evaluation side (executive.evaluation.verdict) after a mission."""
    bad = []
    for module, path in MODULES.items():
        if not any(module == p or module.startswith(p + ".") for p in DECISION_SIDE):
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Attribute) and node.attr in SIM_READS:
                bad.append(f"{module}:{node.lineno} .{node.attr}")
    assert not bad, bad
    # and the evaluation side does read it there
    verdict = ast.parse(MODULES["executive.evaluation.verdict"].read_text(encoding="utf-8"))
    assert any(isinstance(n, ast.Attribute) and n.attr == "ground_truth"
               for n in ast.walk(verdict))
