"""A full disk under the record (executive.runtime.disk, the `disk_full` fault): the mission goes
on, the trace stays whole lines that parse, what was written before stays, and the record says
what it lost (`record_lost`)."""

from __future__ import annotations

import json
import pathlib

import pytest

from executive.faults.spec import parse_fault_spec
from executive.runtime.disk import RecordDisk
from executive.runtime.mission import run_mission
from executive.runtime.record import TraceWriter
from models.errors import InputError
from tests.fakes import FakeWorld


def lines(path: pathlib.Path) -> list[dict]:
    return [json.loads(x) for x in path.read_text().splitlines()]  # raises on a broken line


def test_a_line_cut_by_a_full_disk_is_taken_back_and_the_loss_is_reported(tmp_path):
    disk = RecordDisk()
    trace = TraceWriter(tmp_path / "trace.jsonl", disk)
    trace.write({"tick": 1, "message": "before"})
    disk.fill(10)  # ten more bytes: the next line goes out in part, then ENOSPC
    trace.write({"tick": 2, "message": "a line longer than ten bytes"})
    trace.write({"tick": 3, "message": "also lost"})
    assert (tmp_path / "trace.jsonl").read_bytes().endswith(b"\n")
    assert lines(tmp_path / "trace.jsonl") == [{"tick": 1, "message": "before"}]
    assert trace.lost_lines == 2 and "No space left on device" in trace.error
    disk.fill(10**6)  # room again: the loss is said first, then the lines go on
    trace.write({"tick": 4, "message": "after"})
    trace.close()
    got = lines(tmp_path / "trace.jsonl")
    assert got[1] == {"event": "record_lost", "lines": 2, "error": trace.error}
    assert got[2] == {"tick": 4, "message": "after"} and len(got) == 3


def test_the_mission_goes_on_when_the_disk_fills_and_the_record_says_what_it_lost(tmp_path):
    world = FakeWorld()
    disk = RecordDisk()
    ticks = {"n": 0}

    def step() -> None:
        world.step()
        ticks["n"] += 1
        if ticks["n"] == 60:  # mid-mission: after the first frames, before the extraction
            disk.fill(0)

    result = run_mission("clear_wire", world.ctx, runs_root=tmp_path, scenario="fake",
                         before_tick=step, period_s=0.0, stall_timeout_s=None,
                         max_ticks=20000, disk=disk)
    assert result.success, result.reason  # the mission did not stop for its record
    lost = result.extra["record_lost"]
    assert lost["trace_lines"] > 0 and "No space left on device" in lost["error"]
    trace = lines(result.record / "trace.jsonl")  # every line kept parses
    assert trace[0]["event"] == "start"
    assert all(ln.get("event") != "end" for ln in trace)  # the end came after the disk filled
    assert not (result.record / "result.json").exists()  # refused too: the caller has it
    kept = sorted(p.name for p in result.record.glob("frame_*.png"))
    assert kept and all((result.record / k).stat().st_size > 0 for k in kept)
    assert not any(p.name.startswith(".") for p in result.record.iterdir())  # no temp files


def test_disk_full_spec() -> None:
    spec = parse_fault_spec("disk_full")
    assert (spec.at, spec.params) == ("MoveWire", {"bytes": 0})
    assert parse_fault_spec("disk_full:bytes=4096,at=start").params == {"bytes": 4096}
    with pytest.raises(InputError, match=r"fault disk_full.bytes: got -1; accepted: an integer"):
        parse_fault_spec("disk_full:bytes=-1")
