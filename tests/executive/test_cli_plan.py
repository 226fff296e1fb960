"""`wireclear plan`: text, JSON, picture, exit codes 0 / 1 / 2, one-line errors."""

from __future__ import annotations

import json
import pathlib
import subprocess
import sys

import pytest

from executive.cli import main as cli
from tests.paths import ROOT

EXAMPLES = ROOT / "examples" / "scenes"


def run_cli(monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str],
            *args: str) -> tuple[int, str, str]:
    monkeypatch.setattr(sys, "argv", ["wireclear", *args])
    with pytest.raises(SystemExit) as exit_info:
        cli.main()
    out, err = capsys.readouterr()
    code = exit_info.value.code
    return (0 if code is None else int(code)), out, err


def test_text_output_names_the_action_and_every_candidate(
        monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run_cli(monkeypatch, capsys, "plan",
                           str(EXAMPLES / "horizontal_blocking.json"))
    assert code == 0
    assert "action: grasp node" in out and "2.0 N" in out
    assert out.count(" clears ") + out.count(" collides ") + out.count(" not_contained ") >= 8
    assert "timing:" in out and "total" in out


def test_json_output(monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run_cli(monkeypatch, capsys, "plan", str(EXAMPLES / "vertical_blocking.json"),
                           "--json")
    assert code == 0
    obj = json.loads(out)
    assert obj["clears"] is True and obj["already_clear"] is False
    assert obj["action"]["verdict"] == "clears"
    assert obj["action"]["force_N"] == 2.0
    assert len(obj["candidates"]) == 8
    assert obj["candidates"][0] == obj["action"]
    assert obj["timing_ms"]["total"] > 0
    assert len(obj["action"]["final_nodes"]) == 20
    a = obj["action"]
    moved = [f - g for f, g in zip(a["final_grasp_point"], a["grasp_point"], strict=True)]
    assert a["move_distance_m"] == pytest.approx(sum(m * m for m in moved) ** 0.5, abs=2e-6)
    assert a["final_grasp_point"] == a["final_nodes"][a["grasp_index"]]


def test_already_clear_exits_0_with_no_action(monkeypatch: pytest.MonkeyPatch,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run_cli(monkeypatch, capsys, "plan", str(EXAMPLES / "already_clear.json"),
                           "--json")
    obj = json.loads(out)
    assert code == 0 and obj["already_clear"] is True and obj["action"] is None
    assert obj["candidates"] == []


def test_nothing_clears_exits_1(monkeypatch: pytest.MonkeyPatch,
                                capsys: pytest.CaptureFixture[str]) -> None:
    # a push too weak to move the wire far enough (the example wire is at rest in the model)
    code, out, _ = run_cli(monkeypatch, capsys, "plan",
                           str(EXAMPLES / "horizontal_blocking.json"), "--force", "0.01",
                           "--json")
    obj = json.loads(out)
    assert code == 1 and obj["action"] is None and obj["clears"] is False
    assert {c["verdict"] for c in obj["candidates"]} <= {"collides", "not_contained"}


def test_picture_is_written(monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str],
                            tmp_path: pathlib.Path) -> None:
    picture = tmp_path / "sub" / "plan.png"
    code, out, _ = run_cli(monkeypatch, capsys, "plan",
                           str(EXAMPLES / "horizontal_blocking.json"), "--picture", str(picture))
    assert code == 0 and f"picture: {picture}" in out
    data = picture.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20_000


def _scene(tmp_path: pathlib.Path, edit: object) -> pathlib.Path:
    obj = json.loads((EXAMPLES / "horizontal_blocking.json").read_text())
    edit(obj)  # type: ignore[operator]
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(obj))
    return path


def _set(path: list[str | int], value: object) -> object:
    def edit(obj: dict) -> None:
        here = obj
        for key in path[:-1]:
            here = here[key]
        if value is _DELETE:
            del here[path[-1]]
        else:
            here[path[-1]] = value
    return edit


_DELETE = object()


@pytest.mark.parametrize(
    ("edit", "field", "accepted"),
    [
        (_set(["target", "position"], _DELETE), "target.position", "required"),
        (_set(["wire", "radius"], float("nan")), "wire.radius", "finite"),
        (_set(["wire", "nodes"], [[0.4, 0, 0.4], [0.4, 0.1, 0.4]]), "wire.nodes", "at least 3"),
        (_set(["target", "grasp_axis"], [0, 0, 0]), "target.grasp_axis", "non-zero"),
        (_set(["units"], "cubits"), "units", '"m" or "in"'),
        (_set(["obstacles", 0, "type"], "cone"), "obstacles[0].type", '"box" or "sphere"'),
        (_set(["wire"], _DELETE), "wire", "required for planning"),
    ],
)
def test_bad_scene_exits_2_with_one_line(monkeypatch: pytest.MonkeyPatch,
                                         capsys: pytest.CaptureFixture[str],
                                         tmp_path: pathlib.Path, edit: object, field: str,
                                         accepted: str) -> None:
    code, out, err = run_cli(monkeypatch, capsys, "plan", str(_scene(tmp_path, edit)))
    assert code == 2 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1
    assert lines[0].startswith(f"error: {field}: got ") and accepted in lines[0]


def test_missing_file_and_bad_json_exit_2(monkeypatch: pytest.MonkeyPatch,
                                          capsys: pytest.CaptureFixture[str],
                                          tmp_path: pathlib.Path) -> None:
    code, _, err = run_cli(monkeypatch, capsys, "plan", str(tmp_path / "missing.json"))
    assert code == 2 and len(err.strip().splitlines()) == 1 and "scene" in err
    bad = tmp_path / "bad.json"
    bad.write_text("{ not json")
    code, _, err = run_cli(monkeypatch, capsys, "plan", str(bad))
    assert code == 2 and len(err.strip().splitlines()) == 1 and "valid JSON" in err


def test_the_installed_command_prints_no_traceback(tmp_path: pathlib.Path) -> None:
    path = _scene(tmp_path, _set(["wire", "nodes"], [[0, 0, 0]] * 2))
    proc = subprocess.run([sys.executable, "-m", "executive.cli.main", "plan", str(path)],
                          capture_output=True, text=True, cwd=ROOT, timeout=60, check=False)
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [
        proc.stderr.strip()] and "Traceback" not in proc.stderr
    assert proc.stderr.startswith("error: wire.nodes: got ")


def test_wide_search_has_48_candidates(monkeypatch: pytest.MonkeyPatch,
                                       capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run_cli(monkeypatch, capsys, "plan", str(EXAMPLES / "vertical_blocking.json"),
                           "--wide", "--json")
    obj = json.loads(out)
    assert code == 0 and len(obj["candidates"]) == 48
    assert (obj["params"]["grasp_nodes"], obj["params"]["directions"]) == (3, 16)
    assert len({c["grasp_index"] for c in obj["candidates"]}) == 3
