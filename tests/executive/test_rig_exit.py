"""The launcher checks how the device process ended when it stops it (issue 22, "Clean
shutdown"): a non-zero exit is one warning line on stderr, `rig_exit` in the mission's
result.json and the trace's last event, and `rig_exit` in `mission run --json`. No sim: the
device process here is a stand-in script that answers SIGINT as the sim did before the fix
(an EGL_BAD_ACCESS traceback, exit 1)."""

from __future__ import annotations

import json
import pathlib
import subprocess
import sys
from typing import Any

from click.testing import CliRunner

from executive.runtime import launch
from executive.runtime.launch import RigExit, SimProcess, record_rig_exit
from executive.runtime.mission import MissionResult

# what `python -m devices.server.process` printed on SIGINT after a capture before e90ea2a;
# like it, the handler is set before "ready" (a SIGINT before it would be a KeyboardInterrupt)
DEVICE = """
import signal, sys, time
stop = []
signal.signal(signal.SIGINT, lambda *_: stop.append(1))
print("ready tcp/127.0.0.1:1 wireclear/sim", flush=True)
while not stop:
    time.sleep(0.02)
{on_stop}
"""
UNCLEAN = DEVICE.format(on_stop="""
print("Traceback (most recent call last):", flush=True)
print('  File "devices/rig/depth_render.py", line 60, in close', flush=True)
print("OpenGL.raw.EGL._errors.EGLError: EGLError(err = EGL_BAD_ACCESS, "
      "baseOperation = eglMakeCurrent)", flush=True)
sys.exit(1)""")
CLEAN = DEVICE.format(on_stop='print("stopped", flush=True)')


def fake_device(script: str) -> SimProcess:
    proc = subprocess.Popen([sys.executable, "-c", script], stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    sim = SimProcess(proc, "tcp/127.0.0.1:1", "sim")
    assert sim._ready.wait(20.0), sim.output()
    return sim


def fake_record(root: pathlib.Path) -> pathlib.Path:
    record = root / "20260101T000000-fake"
    record.mkdir(parents=True)
    (record / "result.json").write_text(json.dumps({"success": True, "outcome": "success",
                                                    "files": []}))
    (record / "trace.jsonl").write_text('{"event":"start"}\n{"event":"end","success":true}\n')
    return record


def test_a_non_zero_exit_is_one_warning_line_with_its_last_output(capsys) -> None:
    sim = fake_device(UNCLEAN)
    assert sim.stop() == 1
    assert sim.exit is not None and sim.exit.code == 1 and not sim.exit.killed
    assert sim.unclean_exit() is sim.exit
    assert "EGL_BAD_ACCESS" in sim.exit.output[-1] and sim.exit.output[0].startswith("ready")
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert err[0].startswith("warning: the rig's device process exited with code 1; last "
                             "output: OpenGL.raw.EGL._errors.EGLError")
    assert sim.stop() == 1 and capsys.readouterr().err == ""  # checked and warned once


def test_a_clean_exit_is_silent(capsys) -> None:
    sim = fake_device(CLEAN)
    assert sim.stop() == 0
    assert sim.exit is not None and sim.exit.clean and sim.unclean_exit() is None
    assert capsys.readouterr().err == ""


def test_a_deliberate_kill_is_not_reported(capsys) -> None:
    sim = fake_device(CLEAN)
    sim.kill()
    assert sim.stop() == -9 and sim.unclean_exit() is None
    assert capsys.readouterr().err == ""


def test_the_warning_names_a_signal_and_a_kill() -> None:
    assert "ended by signal 11" in RigExit(-11, ()).warning()
    assert "killed after not stopping on SIGINT" in RigExit(-9, ("x",), killed=True).warning()
    assert not RigExit(0, (), killed=True).clean


def test_record_rig_exit_adds_it_to_result_json_and_ends_the_trace(tmp_path) -> None:
    record = fake_record(tmp_path)
    entry = record_rig_exit(record, RigExit(1, ("ready", "Traceback", "EGLError: BAD")))
    assert entry == {"code": 1, "killed": False, "output": ["ready", "Traceback", "EGLError: BAD"]}
    saved = json.loads((record / "result.json").read_text())
    assert saved["rig_exit"] == entry and saved["outcome"] == "success"
    lines = [json.loads(line) for line in (record / "trace.jsonl").read_text().splitlines()]
    assert lines[-1] == {"event": "rig_exit", **entry} and lines[-2]["event"] == "end"


class FakeDevices:
    sim = None

    def close(self) -> None:
        pass


def test_mission_run_json_and_the_record_carry_the_rig_exit(tmp_path, monkeypatch) -> None:
    """`mission run --json` on the embedded rig, every part faked but the launcher's stop."""
    from executive.cli.mission import mission
    from executive.evaluation import verdict
    from executive.runtime import assembly

    record = fake_record(tmp_path)
    started: list[SimProcess] = []

    def start_sim(*_a: Any, **_k: Any) -> SimProcess:
        started.append(fake_device(UNCLEAN))
        return started[-1]

    def run_on_devices(_devices: Any, _options: Any) -> MissionResult:
        return MissionResult(success=True, tree="clear_wire", reason="", record=record,
                             wall_s=1.0, sim_s=2.0, ticks=3, failures=(), outcome="success")

    monkeypatch.setattr(launch, "start_sim", start_sim)
    monkeypatch.setattr(launch, "connect", lambda *_a, **_k: FakeDevices())
    monkeypatch.setattr(assembly, "run_on_devices", run_on_devices)
    monkeypatch.setattr(verdict, "sim_verdict", lambda *_a, **_k: None)
    result = CliRunner().invoke(mission, [
        "run", "--json", "--no-calibrate", "--runs", str(tmp_path),
        "--scenario", "seed=9,thickness=0.375in,layout=horizontal,sensing=ideal"])
    assert result.exit_code == 0, result.output  # the outcome's code: the mission succeeded
    out = json.loads(result.stdout)
    assert out["rig_exit"]["code"] == 1 and "EGL_BAD_ACCESS" in out["rig_exit"]["output"][-1]
    assert [line for line in result.stderr.splitlines() if line.startswith("warning:")] == [
        started[0].exit.warning()]  # type: ignore[union-attr]
    assert json.loads((record / "result.json").read_text())["rig_exit"] == out["rig_exit"]
    last = json.loads((record / "trace.jsonl").read_text().splitlines()[-1])
    assert last["event"] == "rig_exit" and last["code"] == 1


def test_a_clean_rig_adds_nothing(tmp_path, monkeypatch) -> None:
    from executive.cli.mission import run_on_rig
    from executive.evaluation import verdict
    from executive.runtime import assembly

    record = fake_record(tmp_path)
    monkeypatch.setattr(launch, "start_sim", lambda *_a, **_k: fake_device(CLEAN))
    monkeypatch.setattr(launch, "connect", lambda *_a, **_k: FakeDevices())
    monkeypatch.setattr(assembly, "run_on_devices", lambda *_a: MissionResult(
        success=True, tree="clear_wire", reason="", record=record, wall_s=1.0, sim_s=2.0,
        ticks=3, failures=(), outcome="success"))
    monkeypatch.setattr(verdict, "sim_verdict", lambda *_a, **_k: None)
    out = run_on_rig("clear_wire", "seed=9,sensing=ideal", None, realtime=False,
                     method="robust", runs_root=tmp_path, max_wall_s=10.0, calibrate=False)
    assert "rig_exit" not in out
    assert "rig_exit" not in json.loads((record / "result.json").read_text())
    assert json.loads((record / "trace.jsonl").read_text().splitlines()[-1])["event"] == "end"
