"""`wireclear mission show|run FILE.xml` and `wireclear mission palette` as a user runs them
(subprocesses): a tree file shows as the Python tree it spells out, a bad one is exit 2 with one
line naming the file, the line and the element (before any sim starts), and the palette is a
TreeNodesModel file."""

from __future__ import annotations

import pathlib
import subprocess
import sys
import xml.etree.ElementTree as ET

from tests.paths import ROOT
from trees import palette

XML = str(ROOT / "trees" / "clear_wire.xml")
BAD = '<root BTCPP_format="4">\n<BehaviorTree ID="m">\n<Sequence>\n<GraspTarge/>\n</Sequence>\n' \
      '</BehaviorTree>\n</root>\n'


def wireclear(*args: str, timeout: float = 120.0) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "executive.cli.main", *args], capture_output=True,
                          text=True, timeout=timeout)


def test_show_draws_a_tree_file_as_the_python_tree_it_spells_out(tmp_path: pathlib.Path):
    xml = wireclear("mission", "show", XML, "--out", str(tmp_path))
    python = wireclear("mission", "show", "clear_wire", "--out", str(tmp_path))
    assert xml.returncode == 0 and python.returncode == 0, xml.stderr + python.stderr
    text = xml.stdout.rsplit("picture:", 1)[0]
    assert text == python.stdout.rsplit("picture:", 1)[0] and "Grasp wire (swapped arm)" in text
    assert (tmp_path / "clear_wire.xml.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (tmp_path / "clear_wire.xml.dot").read_text() == \
        (tmp_path / "clear_wire.dot").read_text()


def test_a_bad_tree_file_exits_2_with_one_line_before_anything_starts(tmp_path: pathlib.Path):
    bad = tmp_path / "bad.xml"
    bad.write_text(BAD, encoding="utf-8")
    for command in ("run", "show"):
        proc = wireclear("mission", command, str(bad), "--runs", str(tmp_path / "runs")) \
            if command == "run" else wireclear("mission", command, str(bad))
        assert proc.returncode == 2, (proc.stdout, proc.stderr)
        err = proc.stderr.strip()
        assert "\n" not in err and "Traceback" not in err
        assert err.startswith(f"error: {bad}:4: <GraspTarge>: unknown node (did you mean "
                              "GraspTarget?); accepted: ")
    assert not (tmp_path / "runs").exists()  # no mission ran, no record


def test_run_of_a_missing_tree_file_is_bad_input(tmp_path: pathlib.Path):
    proc = wireclear("mission", "run", str(tmp_path / "nope.xml"))
    assert proc.returncode == 2
    assert ("accepted: clear_wire | maintenance | survey | FILE.xml (an existing tree file)"
            in proc.stderr)


def test_palette_prints_or_writes_the_tree_nodes_model(tmp_path: pathlib.Path):
    out = tmp_path / "palette.xml"
    written = wireclear("mission", "palette", "--out", str(out))
    printed = wireclear("mission", "palette")
    assert written.returncode == 0 and printed.returncode == 0, written.stderr + printed.stderr
    assert out.read_text(encoding="utf-8") == printed.stdout == palette.palette_document()
    model = ET.parse(out).getroot().find("TreeNodesModel")
    assert model is not None
    assert {e.get("ID") for e in model if e.tag in ("Action", "Condition")} == \
        set(palette.nodes())
