"""`wireclear soak` (issue 22, "Soak"): the growth accounting and the pass/fail reasons on
synthetic samples, the /proc readers, and two missions back to back on one device process with
the kinematic fake backend (`--backend fake`: no MuJoCo, so not marked sim)."""

from __future__ import annotations

import json
import os
import pathlib
import subprocess
import sys

import pytest

from executive.evaluation.soak import (
    MissionRow,
    ProcSample,
    SoakReport,
    descendants,
    growth,
    parent_of,
    parse_status,
    sample_process,
)


def row(index: int, rss: float, threads: int = 20, fds: int = 30, children: int = 1,
        rig_rss: float | None = 900.0, outcome: str = "success", reason: str = "") -> MissionRow:
    rig = None if rig_rss is None else ProcSample(rig_rss, 12, 40)
    return MissionRow(index, outcome, reason, 60.0, ProcSample(rss, threads, fds), children, rig)


def report(rows: list[MissionRow], **kw: object) -> SoakReport:
    out = SoakReport(requested=len(rows), scenario="seed=1", tree="clear_wire", backend="sim",
                     max_wall_s=600.0, max_growth_mb=50.0, runs="runs/soak-x", rows=rows)
    out.rig_exit = {"code": 0, "killed": False}
    for k, v in kw.items():
        setattr(out, k, v)
    return out


def test_growth_is_from_the_first_mission_to_the_last() -> None:
    rows = [row(1, 500.0, 20, 30, rig_rss=900.0), row(2, 530.5, 22, 30, rig_rss=905.0),
            row(3, 512.25, 21, 33, children=2, rig_rss=910.5)]
    g = growth(rows)
    assert g["from_mission"] == 1 and g["to_mission"] == 3
    assert g["executive"] == {"rss_mb": 12.25, "threads": 1, "fds": 3, "children": 1,
                              "py_objects": None}
    assert g["rig"] == {"rss_mb": 10.5, "threads": 0, "fds": 0}
    assert g["rss_mb_per_mission"] == {"executive": 6.12, "rig": 5.25}  # over 2 missions
    one = growth(rows[:1])
    assert one["executive"] == {"rss_mb": 0.0, "threads": 0, "fds": 0, "children": 0,
                                "py_objects": None}
    assert growth([])["executive"] is None
    assert growth([row(1, 500.0, rig_rss=None), row(2, 501.0)])["rig"] is None  # rig gone
    unreadable = [row(1, 500.0), MissionRow(2, "success", "", 1.0, ProcSample(None, None, None),
                                            1, None)]
    assert growth(unreadable)["executive"]["rss_mb"] is None


def test_warmup_moves_the_baseline_past_the_first_missions() -> None:
    rows = [row(1, 400.0), row(2, 510.0), row(3, 505.0), row(4, 512.0)]
    assert report(rows).reasons() == [
        "the executive's RSS grew 112.0 MB from mission 1 to 4 (limit 50 MB)"]
    warm = report(rows, warmup=1)
    assert warm.reasons() == [] and warm.growth()["from_mission"] == 2
    assert warm.growth()["executive"]["rss_mb"] == 2.0
    assert report(rows, warmup=9).growth()["from_mission"] == 4  # ended within the warm-up


def test_a_clean_soak_passes_and_counts_outcomes() -> None:
    r = report([row(1, 500.0), row(2, 510.0, outcome="aborted", reason="x"), row(3, 520.0)])
    data = r.to_json()
    assert data["ok"] and data["reasons"] == []
    assert data["outcomes"] == {"success": 2, "aborted": 1} and data["completed"] == 3
    assert [m["mission"] for m in data["per_mission"]] == [1, 2, 3]
    assert data["per_mission"][0]["executive"] == {"rss_mb": 500.0, "threads": 20, "fds": 30,
                                                   "children": 1, "py_objects": None}


@pytest.mark.parametrize("rows, extra, words", [
    ([row(1, 500.0), row(2, 550.0)], {}, "the executive's RSS grew 50.0 MB from mission 1 to 2"),
    ([row(1, 500.0), row(2, 549.9)], {}, None),  # under the limit
    ([row(1, 500.0, rig_rss=900.0), row(2, 500.0, rig_rss=1000.0)], {}, "the rig's RSS grew 100"),
    ([row(1, 500.0), row(2, 500.0)], {"children_before": [7], "children_after": [7, 4242]},
     "leaked processes: 2 descendants after the soak, 1 before (new pids [4242])"),
    ([row(1, 500.0), row(2, 500.0)], {"children_before": [7, 8], "children_after": [7]}, None),
    ([row(1, 500.0), row(2, 500.0, outcome="hang", reason="still running 720 s")], {},
     "mission 2 hung: still running 720 s"),
    ([row(1, 500.0, outcome="error", reason="LaunchError: world model")], {},
     "mission 1 could not run: LaunchError"),
    ([row(1, 500.0)], {"rig_exit": {"code": 1, "killed": False, "output": ["Traceback"]}},
     "did not exit cleanly: code 1"),
    ([row(1, 500.0)], {"rig_exit": {"code": -9, "killed": True, "output": []}},
     "killed after not stopping on SIGINT"),
    ([row(1, 500.0)], {"rig_died": "the rig's device process exited with code -11 during "
                                   "mission 1", "requested": 3}, "exited with code -11"),
    ([row(1, 500.0)], {"requested": 3}, "only 1 of 3 missions ran"),
])
def test_each_failure_is_a_reason(rows: list[MissionRow], extra: dict[str, object],
                                  words: str | None) -> None:
    r = report(rows, **extra)
    reasons = r.reasons()
    if words is None:
        assert reasons == [] and r.to_json()["ok"]
    else:
        assert any(words in line for line in reasons), reasons
        assert not r.to_json()["ok"]


def test_parse_status_reads_rss_and_threads() -> None:
    text = "Name:\tpython\nVmPeak:\t 2000000 kB\nVmRSS:\t  524288 kB\nThreads:\t17\n"
    assert parse_status(text) == (512.0, 17)
    assert parse_status("Name:\tzombie\nThreads:\t1\n") == (None, 1)


def test_parent_of_survives_a_command_name_with_parentheses() -> None:
    assert parent_of("4242 (we (ird) name) S 77 4242 4242 0 -1 4194560") == 77


def test_descendants_walk_the_tree(tmp_path: pathlib.Path) -> None:
    for pid, ppid in {10: 1, 11: 10, 12: 11, 13: 10, 14: 1, 15: 14}.items():
        (tmp_path / str(pid)).mkdir()
        (tmp_path / str(pid) / "stat").write_text(f"{pid} (p {pid}) S {ppid} 0 0")
    (tmp_path / "self").mkdir()  # not a pid
    (tmp_path / "99").mkdir()  # gone between the listing and the read: no stat
    assert descendants(10, tmp_path) == [11, 12, 13]
    assert descendants(12, tmp_path) == []


def test_the_proc_readers_see_this_process_and_a_child() -> None:
    me = sample_process(os.getpid())
    assert me.rss_mb is not None and me.rss_mb > 10.0
    assert me.threads is not None and me.threads >= 1 and me.fds is not None and me.fds >= 3
    child = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(30)"])
    try:
        assert child.pid in descendants(os.getpid())
    finally:
        child.kill()
        child.wait()
    assert child.pid not in descendants(os.getpid())
    assert sample_process(child.pid) == ProcSample(None, None, None)  # gone


def wireclear(*args: str, timeout: float = 120.0) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "executive.cli.main", *args],
                          capture_output=True, text=True, timeout=timeout)


@pytest.mark.parametrize("args, words", [
    (("--tree", "nope"), "tree: got 'nope'; accepted: clear_wire"),
    (("--scenario", "seed=x"), "scenario.seed: got 'x'"),
    (("--missions", "0"), "--missions"),
])
def test_bad_input_exits_2_with_one_line(args: tuple[str, ...], words: str) -> None:
    proc = wireclear("soak", *args)
    assert proc.returncode == 2, (proc.stdout, proc.stderr)
    assert words in proc.stderr and "Traceback" not in proc.stderr


@pytest.mark.timeout(300)
def test_two_missions_on_one_fake_rig(tmp_path: pathlib.Path) -> None:
    proc = wireclear("soak", "--missions", "2", "--backend", "fake", "--json", "--max-wall",
                     "120", "--runs", str(tmp_path), timeout=280.0)
    assert proc.returncode == 0, (proc.stdout[-3000:], proc.stderr[-3000:])
    out = json.loads(proc.stdout)
    assert out["ok"] and out["completed"] == 2 and sum(out["outcomes"].values()) == 2
    assert out["children"]["before"] == out["children"]["after"]
    assert out["rig_exit"] == {"code": 0, "killed": False}
    first, second = out["per_mission"]
    assert first["reset_s"] is None and second["reset_s"] is not None  # reset between them
    assert first["executive"]["children"] == 1  # the one rig process, for both missions
    assert second["executive"]["children"] == 1
    for m in (first, second):
        assert m["executive"]["rss_mb"] > 0 and m["rig"]["rss_mb"] > 0
        assert m["executive"]["py_objects"] > 1000
        assert m["executive"]["threads"] > 0 and m["executive"]["fds"] > 0
        assert (pathlib.Path(m["record"]) / "result.json").is_file()
    assert out["growth"]["executive"]["rss_mb"] == round(
        second["executive"]["rss_mb"] - first["executive"]["rss_mb"], 2)
    assert json.loads((tmp_path / "soak.json").read_text())["per_mission"] == out["per_mission"]
    progress = [line for line in proc.stderr.splitlines() if line.startswith("mission ")]
    assert [line.split(":")[0] for line in progress] == ["mission 1/2", "mission 2/2"]
