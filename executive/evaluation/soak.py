"""The soak (`wireclear soak`): N missions back to back against ONE device process, the rig reset
to the scenario between them (the `sim/reset` key), with the executive's and the rig's resources
sampled after every mission (and the objects its garbage collector tracks, which tell a Python
leak from the allocator keeping freed memory). It answers what a single mission cannot: does
the executive leak
memory, threads, file descriptors or processes across missions, does the rig's memory grow with
every reset, does a mission ever hang, and does the rig still shut down cleanly at the end.

Resources come from /proc (Linux): VmRSS and Threads of /proc/<pid>/status, the entries of
/proc/<pid>/fd, and the executive's descendants from every /proc/<pid>/stat's parent pid; psutil
only where /proc is missing. Growth is from the first mission's sample to the last one's, so
what the first mission loads once (planner tables, Zenoh's runtime threads) is not counted;
`warmup` K measures it from mission K + 1 instead (what the second mission still settles in).

The soak passes (`ok`) when every mission finished within --max-wall (plus HANG_GRACE_S for
connecting, resetting and the verdict), none raised, the rig ran to the end and exited 0 when
stopped, no process outlived the soak (the executive's descendants after == before), and neither
the executive's nor the rig's RSS grew by --max-growth-mb or more. docs/soak.md.
"""

from __future__ import annotations

import gc
import os
import pathlib
import threading
import time
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from executive.runtime.launch import SimProcess
    from executive.runtime.mission import MissionResult
    from models.geometry.world import WorldModel

PROC = pathlib.Path("/proc")
HANG_GRACE_S = 120.0  # beyond --max-wall: connect, reset, the verdict, closing the session
MIB = 1024.0 * 1024.0


@dataclass(frozen=True)
class ProcSample:
    """One process's resources at one moment; None: unreadable (the process is gone)."""

    rss_mb: float | None  # resident set size [MiB]
    threads: int | None
    fds: int | None

    def to_json(self) -> dict[str, Any]:
        return {"rss_mb": None if self.rss_mb is None else round(self.rss_mb, 2),
                "threads": self.threads, "fds": self.fds}


def parse_status(text: str) -> tuple[float | None, int | None]:
    """(VmRSS [MiB], Threads) from the text of /proc/<pid>/status."""
    rss: float | None = None
    threads: int | None = None
    for line in text.splitlines():
        key, _, value = line.partition(":")
        if key == "VmRSS":
            number, _, unit = value.strip().partition(" ")
            scale = {"kB": 1024.0, "mB": MIB, "gB": 1024.0 * MIB}.get(unit.strip(), 1024.0)
            rss = float(number) * scale / MIB
        elif key == "Threads":
            threads = int(value.strip())
    return rss, threads


def sample_process(pid: int, proc: pathlib.Path = PROC) -> ProcSample:
    """RSS, threads and open file descriptors of `pid` (psutil only without /proc)."""
    if not proc.is_dir():
        return _psutil_sample(pid)
    try:
        rss, threads = parse_status((proc / str(pid) / "status").read_text())
    except OSError:
        return ProcSample(None, None, None)
    try:
        fds: int | None = len(os.listdir(proc / str(pid) / "fd"))
    except OSError:
        fds = None
    return ProcSample(rss, threads, fds)


def _psutil_sample(pid: int) -> ProcSample:
    try:
        import psutil  # noqa: PLC0415 - optional: only where there is no /proc
    except ImportError:
        return ProcSample(None, None, None)
    try:
        p = psutil.Process(pid)
        fds = p.num_fds() if hasattr(p, "num_fds") else None
        return ProcSample(p.memory_info().rss / MIB, p.num_threads(), fds)
    except psutil.Error:
        return ProcSample(None, None, None)


def parent_of(stat: str) -> int:
    """The parent pid from the text of /proc/<pid>/stat (the command name may hold spaces and
    parentheses: the fields after its last ')' are state, ppid, ...)."""
    return int(stat[stat.rindex(")") + 1:].split()[1])


def descendants(pid: int, proc: pathlib.Path = PROC) -> list[int]:
    """Every live (or unreaped) descendant of `pid`, sorted (psutil only without /proc)."""
    if not proc.is_dir():
        try:
            import psutil  # noqa: PLC0415
        except ImportError:
            return []
        return sorted(c.pid for c in psutil.Process(pid).children(recursive=True))
    children: dict[int, list[int]] = {}
    for entry in proc.iterdir():
        if not entry.name.isdigit():
            continue
        try:
            ppid = parent_of((entry / "stat").read_text())
        except (OSError, ValueError, IndexError):
            continue  # gone between the listing and the read
        children.setdefault(ppid, []).append(int(entry.name))
    out: list[int] = []
    todo = [pid]
    while todo:
        for child in children.get(todo.pop(), []):
            out.append(child)
            todo.append(child)
    return sorted(out)


@dataclass(frozen=True)
class MissionRow:
    """One mission of the soak and the resources sampled after it (its session closed)."""

    index: int  # 1-based
    outcome: str  # success | refused | aborted | failed; error: it raised; hang
    reason: str
    wall_s: float  # the whole mission: reset, connect, run, verdict, close
    executive: ProcSample
    children: int  # the executive's descendants (the rig process and any it started)
    rig: ProcSample | None
    reset_s: float | None = None  # the rig's reset to the scenario (None: the first mission)
    record: str | None = None
    sim_success: bool | None = None  # the sim's verdict, when it gave one
    py_objects: int | None = None  # objects the executive's garbage collector tracks

    def to_json(self) -> dict[str, Any]:
        return {"mission": self.index, "outcome": self.outcome, "reason": self.reason,
                "wall_s": round(self.wall_s, 3),
                "reset_s": None if self.reset_s is None else round(self.reset_s, 3),
                "sim_success": self.sim_success, "record": self.record,
                "executive": {**self.executive.to_json(), "children": self.children,
                              "py_objects": self.py_objects},
                "rig": None if self.rig is None else self.rig.to_json()}


def _delta(first: float | int | None, last: float | int | None) -> float | int | None:
    if first is None or last is None:
        return None
    return round(last - first, 2) if isinstance(last, float) or isinstance(first, float) \
        else last - first


def growth(rows: Sequence[MissionRow]) -> dict[str, Any]:
    """From the first mission's sample to the last one's: the executive's RSS [MiB], threads,
    fds, descendants and tracked Python objects, the rig's RSS, threads and fds, and each
    RSS growth per mission (None: not measured; all 0 with one mission)."""
    if not rows:
        return {"from_mission": None, "to_mission": None, "executive": None, "rig": None,
                "rss_mb_per_mission": {"executive": None, "rig": None}}
    first, last = rows[0], rows[-1]
    executive = {k: _delta(getattr(first.executive, k), getattr(last.executive, k))
                 for k in ("rss_mb", "threads", "fds")}
    executive["children"] = last.children - first.children
    executive["py_objects"] = _delta(first.py_objects, last.py_objects)
    rig = None if first.rig is None or last.rig is None else {
        k: _delta(getattr(first.rig, k), getattr(last.rig, k))
        for k in ("rss_mb", "threads", "fds")}
    span = last.index - first.index
    per_mission = {who: None if d is None or d["rss_mb"] is None or not span
                   else round(d["rss_mb"] / span, 2)
                   for who, d in (("executive", executive), ("rig", rig))}
    return {"from_mission": first.index, "to_mission": last.index, "executive": executive,
            "rig": rig, "rss_mb_per_mission": per_mission}


@dataclass
class SoakReport:
    requested: int
    scenario: str
    tree: str
    backend: str
    max_wall_s: float
    max_growth_mb: float
    runs: str
    rows: list[MissionRow] = field(default_factory=list)
    children_before: list[int] = field(default_factory=list)
    children_after: list[int] = field(default_factory=list)
    rig_exit: dict[str, Any] | None = None  # code, killed, output (launch.RigExit)
    rig_died: str | None = None  # the rig exited during the soak: when and how
    baseline: dict[str, Any] | None = None  # before the first mission, the rig just started
    calibration: dict[str, Any] | None = None
    launch_s: float = 0.0
    wall_s: float = 0.0
    warmup: int = 0  # missions before the one growth is measured from

    @property
    def measured(self) -> list[MissionRow]:
        """The missions growth is measured over: after the warm-up ones (the last one if the
        soak ended within them)."""
        return self.rows[self.warmup:] or self.rows[-1:]

    @property
    def hung(self) -> bool:
        return any(r.outcome == "hang" for r in self.rows)

    def outcomes(self) -> dict[str, int]:
        return dict(Counter(r.outcome for r in self.rows))

    def growth(self) -> dict[str, Any]:
        return growth(self.measured)

    def reasons(self) -> list[str]:
        """Why the soak failed, one line each; empty: it passed."""
        out: list[str] = []
        for r in self.rows:
            if r.outcome == "hang":
                out.append(f"mission {r.index} hung: {r.reason}")
            elif r.outcome == "error":
                out.append(f"mission {r.index} could not run: {r.reason}")
        if self.rig_died:
            out.append(self.rig_died)
        if len(self.rows) < self.requested and not self.hung and not self.rig_died:
            out.append(f"only {len(self.rows)} of {self.requested} missions ran")
        leaked = sorted(set(self.children_after) - set(self.children_before))
        if leaked:
            out.append(f"leaked processes: {len(self.children_after)} descendants after the "
                       f"soak, {len(self.children_before)} before (new pids {leaked})")
        g = self.growth()
        for who in ("executive", "rig"):
            rss = (g.get(who) or {}).get("rss_mb")
            if rss is not None and rss >= self.max_growth_mb:
                out.append(f"the {who}'s RSS grew {rss:.1f} MB from mission {g['from_mission']} "
                           f"to {g['to_mission']} (limit {self.max_growth_mb:g} MB)")
        if self.rig_exit is not None and (self.rig_exit.get("code") != 0
                                          or self.rig_exit.get("killed")):
            out.append(f"the rig's device process did not exit cleanly: code "
                       f"{self.rig_exit.get('code')}"
                       + (" (killed after not stopping on SIGINT)"
                          if self.rig_exit.get("killed") else ""))
        return out

    def to_json(self) -> dict[str, Any]:
        reasons = self.reasons()
        return {"ok": not reasons, "reasons": reasons, "missions": self.requested,
                "completed": len(self.rows), "outcomes": self.outcomes(),
                "sim_success": sum(1 for r in self.rows if r.sim_success),
                "growth": self.growth(), "max_growth_mb": self.max_growth_mb,
                "warmup": self.warmup,
                "children": {"before": self.children_before, "after": self.children_after},
                "rig_exit": self.rig_exit, "baseline": self.baseline,
                "calibration": self.calibration, "scenario": self.scenario, "tree": self.tree,
                "backend": self.backend, "max_wall_s": self.max_wall_s, "runs": self.runs,
                "launch_s": round(self.launch_s, 3), "wall_s": round(self.wall_s, 3),
                "per_mission": [r.to_json() for r in self.rows]}


@dataclass(frozen=True)
class SoakOptions:
    missions: int
    scenario: str
    runs_root: pathlib.Path
    tree: str = "clear_wire"
    method: str = "robust"
    max_wall_s: float = 600.0
    max_growth_mb: float = 50.0
    backend: str = "sim"  # "fake": the kinematic FakeRig (tests of the soak itself)
    calibrate: bool = True  # realistic sensing on the sim: calibrate the camera once, first
    warmup: int = 0  # growth from mission warmup + 1 to the last (0: from the first)


def run_soak(options: SoakOptions,
             progress: Callable[[MissionRow], None] | None = None) -> SoakReport:
    """Run the soak; `progress(row)` after every mission. Never raises for a mission that fails
    or raises (it is a row); a rig that does not start raises launch.LaunchError."""
    from executive.runtime import launch  # noqa: PLC0415

    t0 = time.monotonic()
    me = os.getpid()
    report = SoakReport(options.missions, options.scenario, options.tree, options.backend,
                        options.max_wall_s, options.max_growth_mb, str(options.runs_root),
                        warmup=options.warmup)
    report.children_before = descendants(me)
    world = None
    if options.backend == "sim" and options.calibrate:
        world, report.calibration = _calibrate(options.scenario)
    t = time.monotonic()
    sim = launch.start_sim(options.scenario, backend=options.backend)
    report.launch_s = time.monotonic() - t
    try:
        report.baseline = {"executive": sample_process(me).to_json(),
                           "rig": sample_process(sim.pid).to_json()}
        for index in range(1, options.missions + 1):
            row = _mission_row(index, sim, options, world)
            report.rows.append(row)
            if progress is not None:
                progress(row)
            if row.outcome == "hang":
                break
            if not sim.running():
                report.rig_died = (f"the rig's device process exited with code "
                                   f"{sim.proc.returncode} during mission {index}")
                break
    finally:
        sim.stop()
        if sim.exit is not None:
            report.rig_exit = sim.exit.to_json()
        report.wall_s = time.monotonic() - t0
    if report.rig_exit is not None and report.rig_exit["code"] == 0 \
            and not report.rig_exit["killed"]:
        report.rig_exit = {"code": 0, "killed": False}  # its output only when it matters
    report.children_after = descendants(me)
    return report


def _calibrate(scenario: str) -> tuple[WorldModel | None, dict[str, Any] | None]:
    """The camera calibrated once, on its own fiducial sim (as `mission run` does before every
    mission): every reset restores the same scenario, so the same camera pose."""
    from devices.rig.scenario_spec import parse_scenario_spec, parse_sensing  # noqa: PLC0415
    from executive.runtime.calibration import calibrate_on_sim  # noqa: PLC0415

    if "camera" not in parse_sensing(parse_scenario_spec(scenario).sensing):
        return None, None
    t = time.monotonic()
    cal = calibrate_on_sim(scenario)
    return (None if cal.error is not None else cal.world), cal.summary(time.monotonic() - t)


def _mission_row(index: int, sim: SimProcess, options: SoakOptions,
                 world: WorldModel | None) -> MissionRow:
    """Mission `index` in a thread of its own, bounded by max_wall_s + HANG_GRACE_S, then the
    samples. A mission still running then is a hang (its thread is left behind: daemon)."""
    box: dict[str, Any] = {}
    t0 = time.monotonic()

    def body() -> None:
        try:
            box["result"], box["reset_s"] = _one_mission(index, sim, options, world)
        except BaseException as exc:  # noqa: BLE001 - a mission that raises is a row
            box["error"] = f"{type(exc).__name__}: {exc}"

    thread = threading.Thread(target=body, name=f"soak-mission-{index}", daemon=True)
    thread.start()
    limit_s = options.max_wall_s + HANG_GRACE_S
    thread.join(limit_s)
    wall_s = time.monotonic() - t0
    me = os.getpid()
    gc.collect()  # what is garbage is not growth
    common: dict[str, Any] = {"wall_s": wall_s, "py_objects": len(gc.get_objects()),
                              "executive": sample_process(me),
                              "children": len(descendants(me)),
                              "rig": sample_process(sim.pid) if sim.running() else None}
    if thread.is_alive():
        return MissionRow(index, "hang", f"still running {wall_s:.0f} s after its start "
                          f"(--max-wall {options.max_wall_s:g} s + {HANG_GRACE_S:g} s)",
                          **common)
    if "error" in box:
        return MissionRow(index, "error", box["error"], **common)
    result: MissionResult = box["result"]
    verdict = result.verdict if isinstance(result.verdict, dict) else {}
    sim_success = verdict.get("success") if isinstance(verdict.get("success"), bool) else None
    return MissionRow(index, result.outcome, result.reason, reset_s=box["reset_s"],
                      record=str(result.record), sim_success=sim_success, **common)


def _one_mission(index: int, sim: SimProcess, options: SoakOptions,
                 world: WorldModel | None) -> tuple[MissionResult, float | None]:
    """Reset the rig to the scenario (from the second mission on), connect, run, read the
    verdict, disconnect: what `mission run --rig` does, with the reset first."""
    from executive.evaluation.verdict import sim_verdict, with_verdict  # noqa: PLC0415
    from executive.runtime import launch  # noqa: PLC0415
    from executive.runtime.assembly import MissionOptions, run_on_devices  # noqa: PLC0415

    reset_s = None
    if index > 1:
        t = time.monotonic()
        _reset(sim, options.scenario)
        reset_s = time.monotonic() - t
    # connected after the reset: every arm state this session sees is the reset rig's
    devices = launch.connect(sim.endpoint, sim_control=True, fetch_world=world is None,
                             identity=sim.identity)
    try:
        result = run_on_devices(devices, MissionOptions(
            tree=options.tree, scenario=options.scenario, runs_root=options.runs_root,
            method=options.method, header={"soak_mission": index},
            max_wall_s=options.max_wall_s, world=world))
        result = with_verdict(result, sim_verdict(devices.sim, required=True))
    finally:
        devices.close()
    return result, reset_s


def _reset(sim: SimProcess, scenario: str) -> None:
    """The rig back to the scenario (`sim/reset`: rebuilt, settled, clock at 0, no goals, no
    faults), on a session of its own that is closed before the mission connects."""
    from devices.client.zenoh_clients import ZenohSimControl  # noqa: PLC0415
    from devices.protocol.session import open_connecting  # noqa: PLC0415

    session = open_connecting(sim.endpoint, sim.identity)
    try:
        ZenohSimControl(session, sim.rig_id).reset(scenario)
    finally:
        session.close()


def summary(report: SoakReport) -> str:
    """The soak in a few lines for a terminal."""
    data = report.to_json()
    g = data["growth"]
    lines = [f"soak: {data['completed']} of {data['missions']} missions of {report.tree} on one "
             f"rig ({report.backend}, {report.scenario}) in {report.wall_s:.0f} s",
             "  outcomes: " + (", ".join(f"{k} {v}" for k, v in sorted(data["outcomes"].items()))
                               or "none")
             + (f"; sim verdict success {data['sim_success']}" if report.rows else "")]
    if report.rows:
        first, last = report.measured[0], report.measured[-1]
        span = f"mission {g['from_mission']} -> {g['to_mission']}"
        rate = g["rss_mb_per_mission"]
        lines.append(f"  executive ({span}): " + _growth_text(first.executive, last.executive)
                     + _rate(rate["executive"]) + f", children {first.children} -> "
                     f"{last.children}, Python objects {first.py_objects} -> {last.py_objects}")
        if first.rig is not None and last.rig is not None:
            lines.append(f"  rig ({span}): " + _growth_text(first.rig, last.rig)
                         + _rate(rate["rig"]))
    lines.append(f"  processes: {len(report.children_before)} descendants before, "
                 f"{len(report.children_after)} after; rig exit code "
                 f"{(report.rig_exit or {}).get('code')}")
    reasons = data["reasons"]
    lines.append("  OK" if not reasons else "  FAILED: " + "; ".join(reasons))
    lines.append(f"  records: {report.runs} (soak.json)")
    return "\n".join(lines)


def _rate(mb_per_mission: float | None) -> str:
    return "" if mb_per_mission is None else f" [{mb_per_mission:+.1f} MB/mission]"


def _growth_text(first: ProcSample, last: ProcSample) -> str:
    def one(name: str, a: float | int | None, b: float | int | None, unit: str = "") -> str:
        if a is None or b is None:
            return f"{name} n/a"
        d = b - a
        fmt = ".1f" if isinstance(a, float) else "d"
        return f"{name} {a:{fmt}} -> {b:{fmt}}{unit} ({d:+{fmt}})"

    return ", ".join([one("RSS", first.rss_mb, last.rss_mb, " MB"),
                      one("threads", first.threads, last.threads),
                      one("fds", first.fds, last.fds)])


def progress_line(row: MissionRow, total: int) -> str:
    ex = row.executive
    rig = row.rig
    return (f"mission {row.index}/{total}: {row.outcome}"
            + (f" ({row.reason[:120]})" if row.reason and row.outcome != "success" else "")
            + f", {row.wall_s:.1f} s; executive "
            + (f"{ex.rss_mb:.1f} MB" if ex.rss_mb is not None else "n/a")
            + f", {ex.threads} threads, {ex.fds} fds, {row.children} children; rig "
            + ("gone" if rig is None or rig.rss_mb is None else f"{rig.rss_mb:.1f} MB"))
