"""Trees from files (trees/xml_tree.py, trees/palette.py): trees/clear_wire.xml is the Python
clear_wire node for node and tick for tick on the same fakes; every class of bad file is refused
naming the file, the line and the element; the palette lists every skill with its ports."""

from __future__ import annotations

import ast
import dataclasses
import json
import pathlib
import xml.etree.ElementTree as ET
from collections.abc import Callable

import numpy as np
import py_trees
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from py_trees.common import Status

from executive.runtime.mission import MissionResult, run_mission
from executive.runtime.record import behaviour_path
from models.errors import InputError
from models.planning.clearability import Clearability
from skills.blackboard import reset_mission_keys
from skills.context import MissionParams
from tests.fakes import FailingLines, FakeWorld, fake_services
from tests.paths import ROOT
from trees import palette, registry, xml_tree

XML = str(ROOT / "trees" / "clear_wire.xml")


# --- the same tree --------------------------------------------------------------------------

_SKIP = {"name", "status", "feedback_message", "blackboards", "logger", "parent", "children",
         "decorated", "ctx", "bb", "clock", "current_child", "iterator", "id", "qualified_name"}


def _config(node: py_trees.behaviour.Behaviour) -> dict[str, object]:
    """What a node was built with: its plain attributes (memory, num_failures, duration_s, a
    skill's ports as it keeps them), WasHalted's guards by path, a Parallel's policy."""
    out: dict[str, object] = {}
    for key, value in vars(node).items():
        if key in _SKIP or key.startswith("_"):
            continue
        if isinstance(value, float):
            out[key] = repr(value)  # nan == nan
        elif isinstance(value, bool | int | str | type(None)):
            out[key] = value
        elif isinstance(value, tuple) and all(isinstance(v, str) for v in value):
            out[key] = value
        elif isinstance(value, tuple) and all(isinstance(v, py_trees.behaviour.Behaviour)
                                              for v in value):
            out[key] = tuple(behaviour_path(v) for v in value)
        elif isinstance(value, py_trees.common.ParallelPolicy.Base):
            out[key] = (type(value).__name__, value.synchronise)
    return out


def _shape(root: py_trees.behaviour.Behaviour) -> list[tuple[str, str, dict[str, object]]]:
    return [(behaviour_path(n), type(n).__name__, _config(n)) for n in root.iterate()]


def test_the_xml_tree_is_the_python_tree_node_for_node():
    ctx = FakeWorld().ctx
    python, xml = _shape(registry.build("clear_wire", ctx)), _shape(registry.build(XML, ctx))
    assert len(python) > 100
    assert [p for p, _, _ in xml] == [p for p, _, _ in python]
    for a, b in zip(python, xml, strict=True):
        assert a == b
    # the configuration is compared, not only the names
    by_path = {p: c for p, _, c in xml}
    assert by_path["clear_wire/Guarded mission/Mission or safe abort/Safe abort/"
                   "Best effort: grippers/Timeout 60s: Open both grippers/"
                   "Open both grippers"]["sides"] == ("left", "right")
    assert by_path["clear_wire/After a halt/Halted by the guard?"]["guards"] == (
        "clear_wire/Guarded mission/Devices alive?", "clear_wire/Guarded mission/No e-stop?")


def test_the_mission_parameters_reach_the_xml_tree_as_they_reach_the_python_one():
    params = MissionParams(grasp_retries=1, candidate_attempts=2, resense_attempts=5,
                           plan_attempts=3, target_grasp_attempts=4, motion_timeout_s=7.5,
                           capture_timeout_s=2.0, extract_short_m=0.1)
    ctx = FakeWorld(params=params).ctx
    python, xml = _shape(registry.build("clear_wire", ctx)), _shape(registry.build(XML, ctx))
    assert xml == python
    assert any(p.endswith("Timeout 7.5s: Move wire") for p, _, _ in xml)


def _trace(result: MissionResult) -> list[dict[str, object]]:
    """Every status change, tick by tick (wall time aside), then the outcome."""
    lines = [json.loads(x) for x in (result.record / "trace.jsonl").read_text().splitlines()]
    changes = [{k: v for k, v in x.items() if k != "wall_s"} for x in lines if "tick" in x]
    return [*changes, {"outcome": result.outcome, "reason": result.reason,
                       "ticks": result.ticks, "sim_s": result.sim_s}]


def _at(t_s: float, action: Callable[[FakeWorld], None]) -> Callable[[FakeWorld], None]:
    done: list[bool] = []

    def hook(world: FakeWorld) -> None:
        if not done and world.clock.t_s >= t_s:
            done.append(True)
            action(world)
    return hook


def _bound(needed: float) -> Clearability:
    return Clearability(wire_length_m=0.5, straight_m=0.4, geodesic_m=0.5 * needed - 0.01,
                        footprint="fixed", single_grasp_m=0.5 * needed - 0.01, pin_loss_m=0.01)


def _nominal() -> FakeWorld:
    return FakeWorld()


def _grasp_retried_then_swapped() -> FakeWorld:
    world = FakeWorld()
    world.arms["right"].close_script.extend(["miss", "miss"])
    return world


def _next_candidate() -> FakeWorld:
    world = FakeWorld(fake_services(clear=[False, False, True])[0])
    world.arms["right"].close_script.extend(["miss", "miss"])
    world.arms["left"].close_script.extend(["miss"])
    return world


def _poor_estimates() -> FakeWorld:
    return FakeWorld(fake_services(confidences=[0.1])[0])


def _already_clear() -> FakeWorld:
    return FakeWorld(fake_services(clear=[True])[0])


def _verify_fails() -> FakeWorld:
    return FakeWorld(fake_services(clear=[False, False, False, True])[0])


def _target_grasps_exhausted() -> FakeWorld:
    world = FakeWorld()
    world.arms["left"].close_script.extend(["miss"] * 40)
    return world


def _wire_slips() -> FakeWorld:
    world = FakeWorld(fake_services(clear=[False, False, True])[0])
    world.arms["right"].close_script.extend(["slip_on_move"])
    return world


def _dropped_capture() -> FakeWorld:
    world = FakeWorld()
    world.camera.drop_next = 1
    return world


def _short_extraction() -> FakeWorld:
    extract_m = MissionParams().extract_m
    return FakeWorld(fake_services(motion=FailingLines(
        fails=lambda step: abs(float(np.linalg.norm(step)) - extract_m) < 1e-9))[0])


def _looked_at_again() -> FakeWorld:
    return FakeWorld(fake_services(confidences=[0.9, 0.9, 0.1, 0.1, 0.9])[0])


def _refused() -> FakeWorld:
    services, _ = fake_services(radius_m=0.004)
    return FakeWorld(dataclasses.replace(
        services, clearability=lambda scene, nodes, length_m, radius_m: _bound(0.96)))


def _estop() -> FakeWorld:
    world = FakeWorld()
    world.hooks.append(_at(5.0, lambda w: w.arms["right"].press_estop()))
    return world


def _camera_lost() -> FakeWorld:
    world = FakeWorld()
    world.hooks.append(_at(7.0, lambda w: w.camera.die()))
    return world


def _arm_restarted() -> FakeWorld:
    """The wire arm's process dies while it moves and is back 1 s later: the after-halt
    branch waits for it, then runs the safe abort."""
    world = FakeWorld()
    marks: dict[str, object] = {}

    def restart(w: FakeWorld) -> None:
        holding = [s for s, a in w.arms.items() if a.holding]
        if "side" not in marks and holding and any(
                g.kind == "trajectory" for a in w.arms.values() for g in a.goals):
            marks.update(side=holding[0], t=w.clock.t_s)
            w.arms[holding[0]].die()
        elif "side" in marks and "back" not in marks and w.clock.t_s > float(marks["t"]) + 1.0:
            marks["back"] = True
            w.arms[str(marks["side"])]._alive = True  # noqa: SLF001 - the process restarted
    world.hooks.append(restart)
    return world


SCENARIOS: dict[str, Callable[[], FakeWorld]] = {
    "nominal": _nominal,
    "grasp retried, then the arms swapped": _grasp_retried_then_swapped,
    "both arms miss: the next candidate": _next_candidate,
    "poor estimates: safe abort": _poor_estimates,
    "already clear": _already_clear,
    "still blocked after the move: put back": _verify_fails,
    "target grasps exhausted": _target_grasps_exhausted,
    "wire slips while moved": _wire_slips,
    "a capture never answers": _dropped_capture,
    "the short extraction, the part carried home": _short_extraction,
    "both looks poor: the part carried, a look again": _looked_at_again,
    "refused": _refused,
    "e-stop": _estop,
    "camera lost": _camera_lost,
    "arm restarted: after a halt": _arm_restarted,
}


def _run(tree: str, world: FakeWorld, runs: pathlib.Path) -> MissionResult:
    reset_mission_keys()
    return run_mission(tree, world.ctx, runs_root=runs, scenario="fake",
                       before_tick=world.step, period_s=0.0, stall_timeout_s=None,
                       max_ticks=20000)


@pytest.mark.parametrize("scenario", list(SCENARIOS))
def test_the_xml_tree_ticks_as_the_python_tree(scenario, tmp_path):
    python_world, xml_world = SCENARIOS[scenario](), SCENARIOS[scenario]()
    python = _run("clear_wire", python_world, tmp_path / "python")
    xml = _run(XML, xml_world, tmp_path / "xml")
    a, b = _trace(python), _trace(xml)
    assert len(a) > 20
    for i, (x, y) in enumerate(zip(a, b, strict=False)):
        assert x == y, f"first difference at change {i}"
    assert len(a) == len(b)
    # and the devices saw the same commands
    for side in ("left", "right"):
        assert [k for k, _ in python_world.arms[side].sent] == \
            [k for k, _ in xml_world.arms[side].sent]


def test_the_outcomes_compared_are_not_all_alike(tmp_path):
    """The scenarios reach success, refusal, abort and the halts (else the lockstep test above
    proves little)."""
    outcomes = {name: _run(XML, SCENARIOS[name](), tmp_path / str(i)).outcome
                for i, name in enumerate(["nominal", "refused", "target grasps exhausted",
                                          "e-stop"])}
    assert outcomes == {"nominal": "success", "refused": "refused",
                        "target grasps exhausted": "aborted", "e-stop": "failed"}


def test_a_changed_tree_file_is_caught_by_both_comparisons(tmp_path):
    text = pathlib.Path(XML).read_text(encoding="utf-8")
    changed = text.replace('name="Retry grasp" num_attempts="{@grasp_retries}"',
                           'name="Retry grasp" num_attempts="1"')
    assert changed != text
    path = tmp_path / "changed.xml"
    path.write_text(changed, encoding="utf-8")
    ctx = FakeWorld().ctx
    assert _shape(registry.build(str(path), ctx)) != _shape(registry.build("clear_wire", ctx))
    scenario = SCENARIOS["grasp retried, then the arms swapped"]
    python = _trace(_run("clear_wire", scenario(), tmp_path / "python"))
    xml = _trace(_run(str(path), scenario(), tmp_path / "xml"))
    assert python != xml


def test_the_record_of_a_tree_file_names_the_file_and_is_complete(tmp_path):
    result = _run(XML, FakeWorld(), tmp_path)
    assert result.success and result.outcome == "success" and result.tree == XML
    lines = [json.loads(x) for x in (result.record / "trace.jsonl").read_text().splitlines()]
    assert lines[0]["event"] == "start" and lines[0]["tree"] == XML
    assert lines[-1] == {"event": "end", "success": True}
    saved = json.loads((result.record / "result.json").read_text())
    assert saved["success"] is True and saved["tree"] == XML


# --- the nodes ------------------------------------------------------------------------------


def _tree(body: str, *more: str, main: str = "main") -> str:
    trees = "".join(more)
    return (f'<root BTCPP_format="4" main_tree_to_execute="{main}">\n'
            f'<BehaviorTree ID="main">\n{body}\n</BehaviorTree>{trees}\n</root>\n')


def _build(text: str, ctx: object = None) -> py_trees.behaviour.Behaviour:
    return xml_tree.parse(text, "t.xml").build(ctx or FakeWorld().ctx)  # type: ignore[arg-type]


def _preorder(node: py_trees.behaviour.Behaviour) -> list[py_trees.behaviour.Behaviour]:
    return [node, *(n for c in node.children for n in _preorder(c))]


def _tick(root: py_trees.behaviour.Behaviour, n: int = 1) -> Status:
    root.setup_with_descendants()
    for _ in range(n):
        root.tick_once()
    return root.status


def test_controls_and_decorators_map_to_the_py_trees_behaviours_the_python_trees_use():
    root = _build(_tree(
        '<ReactiveFallback name="r">'
        '  <Inverter><AlwaysSuccess/></Inverter>'
        '  <Parallel name="both"><AlwaysSuccess name="a"/><ForceSuccess><AlwaysFailure/>'
        '    </ForceSuccess></Parallel>'
        '  <Parallel success_count="1" name="one"><AlwaysSuccess/><Settle/></Parallel>'
        '  <Retry num_attempts="2"><ForceFailure><AlwaysSuccess/></ForceFailure></Retry>'
        '  <RunOnce then_skip="false"><ReactiveSequence><AlwaysSuccess/></ReactiveSequence>'
        '  </RunOnce>'
        '  <Fallback><Sequence><Timeout msec="1500"><Settle/></Timeout></Sequence></Fallback>'
        '  <Action ID="SenseWire" name="explicit"/>'
        '  <FailureIsRunning><Condition ID="NoEstop"/></FailureIsRunning>'
        '</ReactiveFallback>'))
    kinds = [(type(n).__name__, n.name) for n in _preorder(root)][1:]
    assert kinds[:6] == [("Inverter", "Inverter"), ("Success", "AlwaysSuccess"),
                         ("Parallel", "both"), ("Success", "a"),
                         ("FailureIsSuccess", "ForceSuccess"), ("Failure", "AlwaysFailure")]
    found = {n.name: n for n in root.iterate()}
    assert isinstance(root, py_trees.composites.Selector) and root.memory is False
    assert isinstance(found["both"].policy, py_trees.common.ParallelPolicy.SuccessOnAll)
    assert isinstance(found["one"].policy, py_trees.common.ParallelPolicy.SuccessOnOne)
    assert found["Retry"].num_failures == 2
    assert isinstance(found["RunOnce"], py_trees.decorators.OneShot)
    assert found["ReactiveSequence"].memory is False and found["Sequence"].memory is True
    assert found["Fallback"].memory is True
    timeout = found["Timeout 1.5s: Settle"]
    assert type(timeout).__name__ == "ClockTimeout" and timeout.duration_s == 1.5
    assert type(found["explicit"]).__name__ == "SenseWire"
    assert type(found["FailureIsRunning"]).__name__ == "FailureIsRunning"
    # ticked: Inverter fails, the Parallel succeeds (its failing child forced to success)
    assert _tick(root) == Status.SUCCESS
    assert found["Inverter"].status == Status.FAILURE and found["both"].status == Status.SUCCESS


def test_ports_set_the_skills_constructor_parameters():
    root = _build(_tree(
        '<Sequence>'
        '  <GoHome name="Park" arms="wire" retreat_if_stuck="true"/>'
        '  <GoHome/>'
        '  <Release sides="left;right" back_off="0" keep_extracted="TRUE"/>'
        '  <DeviceAlive devices="camera"/>'
        '  <ExtractTarget distance_m="{@extract_short_m}" name="{@extract_short_m} m"/>'
        '  <Settle duration_s="0.25"/>'
        '</Sequence>'))
    park, home, release, alive, extract, settle = root.children
    assert (park.name, park.arms, park.retreat_if_stuck) == ("Park", "wire", True)
    assert (home.name, home.arms, home.retreat_if_stuck) == ("Go home (both arms)", "both", False)
    assert (release.sides, release.back_off, release.keep_extracted) == (
        ("left", "right"), False, True)
    assert alive.devices == ("camera",) and alive.name == "Devices alive?"
    assert extract.distance_m == 0.12 and extract.name == "0.12 m"
    assert settle.duration_s == 0.25


def test_subtree_ports_remapping_autoremap_and_the_root_renamed():
    sub = ('<BehaviorTree ID="Look"><Sequence name="{what}"><Settle name="{what}: settle"/>'
           '<SubTree ID="Inner" _autoremap="true" extra="{what}!"/></Sequence></BehaviorTree>'
           '<BehaviorTree ID="Inner"><Sequence name="{extra} {what}"><AlwaysSuccess/>'
           '</Sequence></BehaviorTree>')
    root = _build(_tree('<Sequence name="main"><SubTree ID="Look" what="first"/>'
                        '<SubTree ID="Look" what="second" name="renamed"/></Sequence>', sub))
    names = [n.name for n in _preorder(root)]
    assert names == ["main", "first", "first: settle", "first! first", "AlwaysSuccess",
                     "renamed", "second: settle", "second! second", "AlwaysSuccess"]


def _error(text: str) -> InputError:
    with pytest.raises(InputError) as info:
        _build(text)
    return info.value


BAD = {
    "unknown node": (_tree('<Sequence>\n<GraspTarge/>\n</Sequence>'),
                     "t.xml:4: <GraspTarge>: unknown node (did you mean GraspTarget?); "
                     "accepted: a skill or condition (Settle | SenseWire"),
    "missing required port": (_tree('<Timeout>\n<Settle/>\n</Timeout>'),
                              "t.xml:3: <Timeout>: missing required port 'msec'; accepted: a "
                              "number"),
    "missing required port of a skill": (_tree('<WasHalted/>'),
                                         "t.xml:3: <WasHalted>: missing required port 'guard'"),
    "unknown port": (_tree('<Sequence>\n  <GoHome armz="wire"/>\n</Sequence>'),
                     "t.xml:4: <GoHome>: unknown port 'armz'; accepted: name | arms | "
                     "retreat_if_stuck | keep_extracted"),
    "bad port value": (_tree('<GoHome arms="left"/>'),
                       "t.xml:3: <GoHome>: bad value 'left' for port 'arms'; accepted: both | "
                       "target | wire"),
    "bad number": (_tree('<Retry num_attempts="two"><Settle/></Retry>'),
                   "t.xml:3: <Retry>: bad value 'two' for port 'num_attempts'; accepted: an "
                   "integer"),
    "subtree cycle": (_tree('<SubTree ID="A"/>',
                            '\n<BehaviorTree ID="A">\n<Sequence><SubTree ID="B"/></Sequence>'
                            '\n</BehaviorTree>\n<BehaviorTree ID="B">\n<SubTree ID="A"/>\n'
                            '</BehaviorTree>'),
                      "t.xml:9: <SubTree ID='A'>: SubTree cycle A -> B -> A; accepted: "),
    "subtree of itself": (_tree('<SubTree ID="main"/>'),
                          "t.xml:3: <SubTree ID='main'>: SubTree cycle main -> main"),
    "unknown subtree": (_tree('<SubTree ID="Nope"/>'),
                        "t.xml:3: <SubTree ID='Nope'>: no BehaviorTree 'Nope'; accepted: main"),
    "malformed XML": ('<root BTCPP_format="4">\n<BehaviorTree ID="main">\n<Sequence>\n'
                      '</BehaviorTree>\n</root>\n',
                      "t.xml:4: malformed XML (mismatched tag, column 3); accepted: "
                      "well-formed XML"),
    "a port not set": (_tree('<Settle name="{what}"/>'),
                       "t.xml:3: <Settle>: name: {what} is not set; accepted: a mission "
                       "parameter"),
    "a mission parameter that is not one": (_tree('<Timeout msec="{@nope_ms}"><Settle/>'
                                                  '</Timeout>'),
                                            "t.xml:3: <Timeout>: msec: {@nope_ms} is not set; "
                                            "accepted: a mission parameter: allocation_budget_ms"),
    "a decorator with two children": (_tree('<Inverter>\n<Settle/><Settle/></Inverter>'),
                                      "t.xml:3: <Inverter>: a decorator with 2 children"),
    "a leaf with a child": (_tree('<Settle>\n<Settle/></Settle>'),
                            "t.xml:3: <Settle>: a leaf with 1 children"),
    "text in a node": (_tree('<Sequence>hello<Settle/></Sequence>'),
                       "t.xml:3: <Sequence>: text inside a node"),
    "RunOnce that skips": (_tree('<RunOnce then_skip="true"><Settle/></RunOnce>'),
                           "t.xml:3: <RunOnce>: then_skip=\"true\""),
    "Parallel failure_count": (_tree('<Parallel failure_count="2"><Settle/></Parallel>'),
                               "t.xml:3: <Parallel>: failure_count other than 1"),
    "Retry forever": (_tree('<Retry num_attempts="-1"><Settle/></Retry>'),
                      "t.xml:3: <Retry>: num_attempts below 1"),
    "a guard not built": (_tree('<Sequence>\n<WasHalted guard="Guard"/>\n'
                                '<ReactiveSequence name="Guard"><NoEstop/></ReactiveSequence>'
                                '</Sequence>'),
                          "t.xml:4: <WasHalted>: guard: no behaviour named 'Guard' built "
                          "before it"),
    "a DTD": ('<?xml version="1.0"?>\n<!DOCTYPE root [<!ENTITY a "aaaa">]>\n<root/>',
              "t.xml:2: <!DOCTYPE root>: a document type declaration"),
    "not BT.CPP v4": ('<root BTCPP_format="3">\n<BehaviorTree ID="m"><Settle/></BehaviorTree>'
                      '</root>', "t.xml:1: <root>: BTCPP_format is not 4"),
    "no main tree": ('<root BTCPP_format="4" main_tree_to_execute="x">\n<BehaviorTree ID="m">'
                     '<Settle/></BehaviorTree></root>',
                     "t.xml:1: <root>: main_tree_to_execute 'x' is not a BehaviorTree; "
                     "accepted: m"),
    "an unknown element in root": ('<root BTCPP_format="4">\n<BehaviorTree ID="m"><Settle/>'
                                   '</BehaviorTree>\n<include path="x.xml"/></root>',
                                   "t.xml:3: <include>: unexpected element"),
}


@pytest.mark.parametrize("case", list(BAD))
def test_a_bad_tree_file_is_refused_naming_the_element_and_its_line(case):
    text, message = BAD[case]
    error = _error(text)
    assert str(error).startswith(message), str(error)
    assert "\n" not in str(error)


def test_an_unknown_node_in_a_tree_the_main_tree_does_not_use_is_refused_too():
    text = _tree('<Settle/>', '\n<BehaviorTree ID="spare">\n<Sequence><Nope/></Sequence>'
                              '</BehaviorTree>')
    assert str(_error(text)).startswith("t.xml:6: <Nope>: unknown node; accepted:")


def test_a_missing_or_unreadable_tree_file_is_bad_input(tmp_path):
    with pytest.raises(InputError, match="tree: got .*nope.xml.*; accepted: clear_wire"):
        registry.build(str(tmp_path / "nope.xml"), FakeWorld().ctx)
    assert not registry.known(str(tmp_path / "nope.xml")) and registry.known(XML)


# --- the palette ----------------------------------------------------------------------------


def _skill_classes() -> set[str]:
    """Every py_trees leaf defined in skills/ (read from the source: a new skill must be added
    to the palette)."""
    found = set()
    for path in sorted((ROOT / "skills").glob("*.py")):
        for node in ast.parse(path.read_text(encoding="utf-8")).body:
            if isinstance(node, ast.ClassDef) and any(
                    ast.unparse(b) in ("Skill", "py_trees.behaviour.Behaviour")
                    for b in node.bases):
                found.add(node.name)
    return found - {"Skill"}


def test_the_palette_lists_every_skill_and_condition_of_skills():
    assert _skill_classes() == set(palette.nodes())
    assert len(palette.nodes()) >= 20


def test_the_palette_is_a_tree_nodes_model_groot2_reads():
    root = ET.fromstring(palette.palette_document())
    assert root.tag == "root" and root.attrib == {"BTCPP_format": "4"}
    (model,) = list(root)
    assert model.tag == "TreeNodesModel"
    entries = {e.get("ID"): e for e in model}
    assert set(entries) == set(palette.nodes()) | {"FailureIsRunning"}
    assert {e.tag for e in model} == {"Action", "Condition", "Decorator"}
    assert entries["SenseWire"].tag == "Action" and entries["PathClear"].tag == "Condition"
    home = {p.get("name"): p.get("default") for p in entries["GoHome"]}
    assert home == {"arms": "both", "retreat_if_stuck": "false", "keep_extracted": "false"}
    assert all(p.tag == "input_port" for e in model for p in e)
    assert "both | target | wire" in entries["GoHome"][0].text
    assert [p.get("name") for p in entries["WasHalted"]] == ["guard"]
    assert [p.get("default") for p in entries["DeviceAlive"]] == ["left;right;camera"]


def test_the_model_in_clear_wire_xml_is_the_palette_and_declares_its_subtrees_ports():
    shipped = ET.parse(XML).getroot().find("TreeNodesModel")
    assert shipped is not None
    generated = ET.fromstring(palette.palette_document()).find("TreeNodesModel")

    def entries(model: ET.Element, tags: tuple[str, ...]) -> list[str]:
        return [ET.tostring(e, encoding="unicode").strip() for e in model if e.tag in tags]
    tags = ("Action", "Condition", "Decorator")
    assert entries(shipped, tags) == entries(generated, tags)
    declared = {e.get("ID"): {p.get("name") for p in e} for e in shipped if e.tag == "SubTree"}
    used: dict[str, set[str]] = {}
    for el in ET.parse(XML).getroot().iter("SubTree"):
        if el.get("ID") is not None and el not in shipped:
            ports = set(el.attrib) - {"ID", "name", "_autoremap"}
            used.setdefault(str(el.get("ID")), set()).update(ports)
    assert {k: v for k, v in used.items() if v} == declared


def test_every_port_type_of_the_palette_round_trips_its_default():
    for spec in palette.nodes().values():
        for port in spec.ports:
            if port.default is not None:
                port.type.parse(port.default)


def test_the_readme_example_builds_and_ticks(tmp_path):
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    example = text.split("## Write a tree in XML", 1)[1].split("```xml\n", 1)[1].split("```", 1)[0]
    path = tmp_path / "look.xml"
    path.write_text(example, encoding="utf-8")
    result = _run(str(path), FakeWorld(), tmp_path / "runs")
    assert result.success, result.reason
    lines = [json.loads(x) for x in (result.record / "trace.jsonl").read_text().splitlines()]
    assert any(x.get("path") == "Guarded look/Look until good/Look/Estimate good?"
               and x["to"] == "SUCCESS" for x in lines if "tick" in x)


def test_trees_that_grow_too_deep_or_too_large_are_refused():
    deep = _tree("<Sequence>" * 150 + "<Settle/>" + "</Sequence>" * 150)
    assert "nested too deep" in str(_error(deep))
    # each tree includes the next twice: 2^20 behaviours if nothing stopped it
    trees = [f'\n<BehaviorTree ID="T{i}"><Sequence><SubTree ID="T{i + 1}"/>'
             f'<SubTree ID="T{i + 1}"/></Sequence></BehaviorTree>' for i in range(20)]
    wide = _tree('<SubTree ID="T0"/>', *trees, '\n<BehaviorTree ID="T20"><Settle/></BehaviorTree>')
    assert "the tree built grows too large" in str(_error(wide))


@given(st.data())
@settings(max_examples=150, deadline=None)
def test_a_damaged_clear_wire_xml_is_built_or_refused_as_bad_input(data):
    """Any cut, deletion or insertion in the shipped file: it builds, or it is an InputError
    naming the file (never another exception)."""
    text = pathlib.Path(XML).read_text(encoding="utf-8")
    at = data.draw(st.integers(0, len(text) - 1))
    cut = data.draw(st.integers(0, 40))
    insert = data.draw(st.sampled_from(["", "<", ">", '"', "{", "}", "{@", "/>", "<X/>",
                                        "&amp;", "&x;", "\x00", "é", "<SubTree ID=\"Confirm\"/>"]))
    damaged = text[:at] + insert + text[at + cut:]
    try:
        xml_tree.parse(damaged, "d.xml").build(_CTX)
    except InputError as exc:
        assert str(exc).startswith("d.xml:") or str(exc).startswith("tree:"), str(exc)
        assert "\n" not in str(exc)


_CTX = FakeWorld().ctx
