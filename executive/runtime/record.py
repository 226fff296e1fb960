"""The mission record, in runs/<time>-<scenario>/:

- trace.jsonl: one line per status change of any behaviour (tick, sim and wall time, path,
  from, to, message), flushed to the OS line by line (a crash of the executive loses nothing)
  and fsync'd to the disk after every tick;
- frame_<k>.png: every capture with overlays (mask outline, estimated nodes; once planned, the
  chosen push and the free-space polygon);
- plan_<k>.json: every plan with all its candidates;
- result.json: written atomically (`write_json_atomic`) at the end, with the sim's verdict for
  sim runs.
"""

from __future__ import annotations

import datetime as dt
import json
import logging
import os
import pathlib
import re
import tempfile
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import cv2
import numpy as np
import py_trees
from py_trees.common import Status

from executive.pictures.overlay import draw_overlays
from executive.runtime.disk import RecordDisk
from models.planning.planner import Candidate
from skills.blackboard import (
    CANDIDATE,
    ESTIMATE,
    FRAME,
    PLAN,
    CapturedFrame,
    PlanEntry,
    WireEstimateEntry,
)

log = logging.getLogger(__name__)
TraceTap = Callable[[Mapping[str, object]], None]


def behaviour_path(node: py_trees.behaviour.Behaviour) -> str:
    names = []
    cur: py_trees.behaviour.Behaviour | None = node
    while cur is not None:
        names.append(cur.name)
        cur = cur.parent
    return "/".join(reversed(names))


def to_jsonable(value: Any, *, allow_nan: bool = False) -> Any:
    """`value` as plain JSON types: numpy arrays and scalars as lists and numbers, tuples as lists,
    dict keys as strings, anything else as its str(); a non-finite Python float becomes None
    unless `allow_nan` (then json writes NaN / Infinity, which Python's json reads back)."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, dict):
        return {str(k): to_jsonable(v, allow_nan=allow_nan) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [to_jsonable(v, allow_nan=allow_nan) for v in value]
    if isinstance(value, float) and not np.isfinite(value):
        return value if allow_nan else None
    if isinstance(value, str | int | float | bool) or value is None:
        return value
    return str(value)


def _umask() -> int:
    mask = os.umask(0o077)  # os.umask only sets: read it by setting it back at once
    os.umask(mask)
    return mask


# what open(path, "w") would give a new file; mkstemp's own 0600 would hide records from others
_FILE_MODE = 0o666 & ~_umask()


def write_json_atomic(path: pathlib.Path, obj: Any, *, indent: int = 2,
                      allow_nan: bool = False, disk: RecordDisk | None = None) -> None:
    """Write `obj` (through `to_jsonable`) as JSON so that `path` is always either the old file
    or the whole new one, also after a crash or a power cut: a temporary file of its own in the
    same directory (os.replace is atomic only within one file system, and two writers never
    share it), written, fsync'd, then renamed over `path`; removed if anything fails. The
    parent directory is created if missing. `disk`: a record's (executive.runtime.disk), whose
    room the bytes take."""
    path.parent.mkdir(parents=True, exist_ok=True)
    data = json.dumps(to_jsonable(obj, allow_nan=allow_nan), indent=indent).encode()
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        os.fchmod(fd, _FILE_MODE)
        try:
            (disk or RecordDisk()).write_fd(fd, data)
            os.fsync(fd)
        finally:
            os.close(fd)
        os.replace(tmp, path)
    except BaseException:
        pathlib.Path(tmp).unlink(missing_ok=True)
        raise


class TraceWriter:
    """JSONL lines, each written to the OS whole as it comes (a killed process loses none);
    `sync()` fsyncs them to the disk (once per tick: a power cut loses at most one tick).

    A write that fails (a full disk: OSError) is cut back to the last whole line, so the file
    stays lines that parse, and the line is counted lost; the first line written after losses
    is a `record_lost` event naming how many and why. Nothing raises out of here: the mission
    goes on without its record rather than stop for it."""

    def __init__(self, path: pathlib.Path, disk: RecordDisk | None = None) -> None:
        self.path = path
        self.disk = disk or RecordDisk()
        self._fd: int | None = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT,
                                       0o666 & ~_umask())
        self._good = os.lseek(self._fd, 0, os.SEEK_END)  # the end of the last whole line
        self._dirty = False
        self.lost_lines = 0  # in all
        self._unreported = 0  # lost since the last record_lost line
        self.error = ""  # the first failure's

    def write(self, line: dict[str, Any]) -> None:
        if self._unreported and not self._put({"event": "record_lost",
                                               "lines": self._unreported,
                                               "error": self.error}):
            self.lost_lines += 1
            self._unreported += 1
            return
        self._unreported = 0
        if not self._put(line):
            self.lost_lines += 1
            self._unreported += 1

    def _put(self, line: dict[str, Any]) -> bool:
        if self._fd is None:
            return False
        data = (json.dumps(to_jsonable(line), separators=(",", ":")) + "\n").encode()
        try:
            self.disk.write_fd(self._fd, data)
        except OSError as exc:
            self.error = self.error or f"{type(exc).__name__}: {exc}"
            try:  # what went out of this line is cut off: the file stays whole lines
                os.ftruncate(self._fd, self._good)
            except OSError as cut:
                log.error("trace.jsonl could not be cut back to its last line: %s", cut)
            return False
        self._good += len(data)
        self._dirty = True
        return True

    def sync(self) -> None:
        if self._dirty and self._fd is not None:
            try:
                os.fsync(self._fd)
            except OSError as exc:  # the lines are with the OS; the disk refused them for now
                self.error = self.error or f"{type(exc).__name__}: {exc}"
                return
            self._dirty = False

    def close(self) -> None:
        if self._fd is not None:
            self.sync()
            os.close(self._fd)
            self._fd = None


def new_run_dir(root: pathlib.Path, scenario: str, now: dt.datetime | None = None) -> pathlib.Path:
    stamp = (now or dt.datetime.now(dt.UTC)).strftime("%Y%m%dT%H%M%S")
    slug = re.sub(r"[^A-Za-z0-9.=_-]+", "_", scenario).strip("_")[:60] or "run"
    base = root / f"{stamp}-{slug}"
    path, n = base, 1
    while path.exists():
        n += 1
        path = base.with_name(f"{base.name}-{n}")
    path.mkdir(parents=True)
    return path


class MissionRecord:
    """A tick observer: traces status changes and saves frames and plans as they appear.
    `taps` see every trace line after it is written (the MCAP record, the terminal's status); a
    tap that raises is dropped with a warning, and the trace goes on."""

    def __init__(self, run_dir: pathlib.Path, header: dict[str, Any] | None = None,
                 taps: Sequence[TraceTap] = (), disk: RecordDisk | None = None) -> None:
        self.dir = run_dir
        self.disk = disk or RecordDisk()
        self.trace = TraceWriter(run_dir / "trace.jsonl", self.disk)
        self.lost_files: list[str] = []  # pictures and plans the disk did not take
        self._file_error = ""  # the first of their failures
        self._taps = list(taps)
        self._last: dict[int, tuple[Status, str]] = {}
        self._frame_index = -1
        self._estimate_index = -1
        self._plan_key: tuple[int, int] | None = None
        self._bb = py_trees.blackboard.Client(name="mission record")
        for key in (FRAME, ESTIMATE, PLAN, CANDIDATE):
            self._bb.register_key(key=key.name, access=py_trees.common.Access.READ)
        self.failures: list[dict[str, Any]] = []
        self.files: list[str] = []
        self._write({"event": "start", **(header or {})})
        self.trace.sync()

    def on_tick(self, tick: int, root: py_trees.behaviour.Behaviour, sim_s: float,
                wall_s: float) -> None:
        for node in root.iterate():
            key = id(node)
            now = (node.status, node.feedback_message)
            before = self._last.get(key, (Status.INVALID, ""))
            if now[0] != before[0]:
                line = {"tick": tick, "sim_s": round(sim_s, 6), "wall_s": round(wall_s, 6),
                        "path": behaviour_path(node), "kind": type(node).__name__,
                        "from": before[0].name, "to": now[0].name, "message": now[1],
                        "leaf": not node.children}
                self._write(line)
                if now[0] == Status.FAILURE:
                    self.failures.append(line)
            self._last[key] = now
        self.trace.sync()
        self._save_artifacts()

    def event(self, name: str, **fields: Any) -> None:
        self._write({"event": name, **fields})
        self.trace.sync()

    def _write(self, line: dict[str, Any]) -> None:
        self.trace.write(line)
        for tap in list(self._taps):
            try:
                tap(line)
            except Exception as exc:  # noqa: BLE001 - the trace is the record, a tap is not
                self._taps.remove(tap)
                log.warning("trace tap %r failed and is dropped: %s: %s", tap,
                            type(exc).__name__, exc)

    def _get(self, name: str) -> Any:
        return self._bb.get(name) if self._bb.exists(name) else None

    def lost(self) -> dict[str, Any] | None:
        """What the record could not keep (a full disk), or None: trace lines and files."""
        if not self.trace.lost_lines and not self.lost_files:
            return None
        return {"trace_lines": self.trace.lost_lines, "files": list(self.lost_files),
                "error": self.trace.error or self._file_error}

    def _keep(self, name: str, write: Callable[[], None]) -> None:
        """One picture or plan file: written and listed, or (OSError) counted lost."""
        try:
            write()
        except OSError as exc:
            self.lost_files.append(name)
            self._file_error = self._file_error or f"{type(exc).__name__}: {exc}"
            log.warning("record: %s not written: %s", name, exc)
            return
        self.files.append(name)

    def _save_artifacts(self) -> None:
        frame, est, plan = self._get(FRAME.name), self._get(ESTIMATE.name), \
            self._get(PLAN.name)
        if frame is not None and frame.index != self._frame_index:
            self._frame_index = frame.index
            self._write_frame(frame, None, None)
        if est is not None and est.index != self._estimate_index and frame is not None \
                and est.frame_index == frame.index:
            self._estimate_index = est.index
            self._write_frame(frame, est, None)
        if plan is not None and est is not None and frame is not None \
                and (plan.estimate_index, id(plan)) != self._plan_key:
            self._plan_key = (plan.estimate_index, id(plan))
            self._write_plan(plan)
            if est.index == plan.estimate_index:
                choice = self._get(CANDIDATE.name)
                self._write_frame(frame, est, plan,
                                  None if choice is None else choice.candidate)

    def _write_frame(self, frame: CapturedFrame, est: WireEstimateEntry | None,
                     plan: PlanEntry | None, chosen: Candidate | None = None) -> None:
        suffix = "" if est is None else ("_estimate" if plan is None else "_plan")
        name = f"frame_{frame.index:03d}{suffix}.png"
        image = draw_overlays(frame.frame, None if est is None else est.estimate,
                              None if plan is None else plan.result, chosen,
                              None if est is None else est.nodes)
        ok, png = cv2.imencode(".png", cv2.cvtColor(image, cv2.COLOR_RGB2BGR),
                               [cv2.IMWRITE_PNG_COMPRESSION, 1])
        if not ok:
            log.warning("record: %s could not be encoded", name)
            return
        self._keep(name, lambda: self.disk.write_file(self.dir / name, png.tobytes()))

    def _write_plan(self, plan: PlanEntry) -> None:
        result = plan.result
        name = f"plan_{plan.estimate_index:03d}.json"
        obj = {"estimate_index": plan.estimate_index, "nodes": plan.nodes,
               "already_clear": getattr(result, "already_clear", None),
               "timing_ms": getattr(result, "timing_ms", {}),
               "candidates": [candidate_dict(c) for c in result.candidates]}
        self._keep(name, lambda: write_json_atomic(self.dir / name, obj, disk=self.disk))

    def finish(self, result: dict[str, Any]) -> pathlib.Path:
        """The end line and result.json (with `record_lost` when the disk refused anything; a
        result.json it refuses too is logged: the caller still has the result)."""
        self._write({"event": "end", "success": result.get("success")})
        self.trace.close()
        path = self.dir / "result.json"
        lost = self.lost()
        try:
            write_json_atomic(path, {**result, **({"record_lost": lost} if lost else {}),
                                     "files": sorted(set(self.files))}, disk=self.disk)
        except OSError as exc:
            log.error("record: result.json not written in %s: %s", self.dir, exc)
        return path


CANDIDATE_FIELDS = ("order", "grasp_index", "grasp_point", "push_vector", "force_N", "verdict",
                    "collides_with", "margin_m", "contained", "wire_clearance_m", "reason",
                    "iterations", "at_rest")


def candidate_dict(c: Any) -> dict[str, Any]:
    out = {f: getattr(c, f) for f in CANDIDATE_FIELDS if hasattr(c, f)}
    if hasattr(c, "final_nodes"):
        out["final_nodes"] = c.final_nodes
    return out
