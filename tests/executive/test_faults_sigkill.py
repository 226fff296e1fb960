"""Nothing lost: SIGKILL `wireclear mission run` mid-mission. Every line of trace.jsonl written
up to then parses as a JSON object, the trace is a prefix of a mission (a start line, then
status changes in tick order), and the sim process the mission started does not outlive it
(it watches its parent)."""

from __future__ import annotations

import json
import os
import pathlib
import signal
import subprocess
import sys
import time

import pytest

pytestmark = pytest.mark.sim  # MuJoCo: the simulated rig

SCENARIO = "seed=4,thickness=0.5in,layout=horizontal"
MIN_LINES = 40  # well into the mission: sensing done, planning or moving


def children(pid: int) -> list[int]:
    out = []
    for entry in pathlib.Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
        except OSError:
            continue
        fields = stat.rsplit(")", 1)[1].split()
        if int(fields[1]) == pid:
            out.append(int(entry.name))
    return out


def running(pid: int) -> bool:
    try:
        stat = pathlib.Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat.rsplit(")", 1)[1].split()[0] != "Z"


@pytest.mark.timeout(180)
def test_sigkill_mid_mission_keeps_trace_and_stops_sim(tmp_path: pathlib.Path) -> None:
    exe = pathlib.Path(sys.executable).with_name("wireclear")
    proc = subprocess.Popen([str(exe), "mission", "run", "clear_wire", "--scenario", SCENARIO,
                             "--json", "--runs", str(tmp_path)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            env={**os.environ, "MUJOCO_GL": "egl"})
    sims: list[int] = []
    trace = None
    try:
        deadline = time.monotonic() + 150
        while time.monotonic() < deadline and proc.poll() is None:
            sims = sims or children(proc.pid)
            found = list(tmp_path.glob("*/trace.jsonl"))
            if found and len(found[0].read_bytes().splitlines()) >= MIN_LINES:
                trace = found[0]
                break
            time.sleep(0.05)
        assert proc.poll() is None, "the mission ended before it could be killed"
        assert trace is not None, "the trace never reached MIN_LINES"
        sims = sims or children(proc.pid)
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    raw = trace.read_bytes()
    assert raw.endswith(b"\n")  # no half-written line
    lines = [json.loads(text) for text in raw.decode().splitlines()]
    assert len(lines) >= MIN_LINES
    assert all(isinstance(ln, dict) for ln in lines)
    assert lines[0]["event"] == "start" and lines[0]["scenario"] == SCENARIO
    ticks = [ln["tick"] for ln in lines[1:] if "tick" in ln]
    assert ticks == sorted(ticks) and len(ticks) == len(lines) - 1
    assert not any(ln.get("event") == "end" for ln in lines)  # killed: no end line
    assert not (trace.parent / "result.json").exists()
    assert sims, "the mission's sim process was never seen"
    deadline = time.monotonic() + 20
    while any(running(p) for p in sims) and time.monotonic() < deadline:
        time.sleep(0.2)
    left = [p for p in sims if running(p)]
    for pid in left:  # clean up before failing
        os.kill(pid, signal.SIGKILL)
    assert not left, f"the sim outlived the killed executive: {left}"
