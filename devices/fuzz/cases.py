"""Fuzz cases for the device protocol, built from the protocol's own schemas
(devices/protocol/messages.py).

Each case starts from a valid message for one key and then applies one mutation class: byte level
(bit flips, truncation, extension, garbage, deep nesting), structure level (wrong version, wrong
type tag, missing or mistyped fields, NaN / inf / huge numbers in numeric fields, wrong array
shapes), size (oversized strings, arrays and blobs, capped by `max_bytes`) or key level (unknown
sides, devices and leaves, a valid message on the wrong key). `predict` decodes and validates a
case in-process, the way the server must, so the driver (devices/fuzz/driver.py) can compare.

Decisions: a `reset_request` that decodes is only ever sent with a scenario from BAD_SPECS (a
valid reset costs seconds of MuJoCo settling and is covered in-process by
tests/devices/test_fuzz_files.py).
"""

from __future__ import annotations

import math
import random
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import msgspec

from devices.protocol import messages as P
from devices.rig.faults import FAULTS, parse_fault
from models.errors import InputError, WireclearError

MUTATIONS = ("valid", "bitflip", "truncate", "extend", "garbage", "deep_nesting",
             "wrong_version", "wrong_type", "missing_field", "wrong_field_type", "nan_inf",
             "wrong_shape", "oversized", "unknown_key", "wrong_key")
DEFAULT_MAX_BYTES = 16 * 1024 * 1024  # the 64 MB asked for, capped: 4 of them would fill RAM
BAD_NUMBERS: tuple[Any, ...] = (math.nan, math.inf, -math.inf, 1e308, -1e308, 2**64 - 1,
                                -(2**63), 5e-324, -0.0)
BAD_SPECS = ("seed=-1", "seed=nan", "seed=1e400", "thickness=5in", "thickness=nanin",
             "thickness=0.25", "layout=diagonal", "bogus=1", "seed", "=", "/nonexistent.json",
             "seed=1,,thickness=inf in", "layout=\x00", "\udcff".encode("utf-8", "surrogatepass")
             .decode("utf-8", "replace"), "seed=0," * 2000 + "layout=x")
BAD_KEYS = ("arm/middle/goal/trajectory", "arm/LEFT/goal/gripper", "arm/left/goal/laser",
            "arm/left", "arm/left/cancel/x", "lidar/capture", "camera/stream", "sim/teleport",
            "sim", "diagnostics/extra", "alive/left/x", "arm/left/goal/trajectory/more",
            "arm/*/cancel", "arm/*/goal/trajectory", "sim/*", "**")  # wildcards reach `**` too


@dataclass(frozen=True)
class Case:
    key: str  # relative to the rig root, e.g. "arm/left/goal/trajectory"
    mode: str  # "query" | "put"
    mutation: str  # one of MUTATIONS
    payload: bytes


def base_messages(goal_id: str, rng: random.Random) -> dict[str, list[Any]]:
    """Valid messages per relative key (several per key where fields allow variety)."""
    side = rng.choice(P.ARM_DEVICES)
    t0 = rng.uniform(2.0, 4.0)
    traj = P.TrajectoryGoal(goal_id=goal_id, t_s=[t0, t0 + 0.5],
                            q_rad=[[0.0] * 6, [0.05, 0.0, 0.0, 0.0, 0.0, 0.0]])
    fault_params: dict[str, dict[str, object]] = {
        "camera_drop": {"count": 1}, "depth_corrupt": {"mode": "stripes", "count": 1},
        "rgb_blackout": {"count": 1}, "gripper_slip": {"side": side},
        "arm_hung": {"side": side}, "estop": {"on": False}, "clear": {}}
    fault = rng.choice(FAULTS)
    return {
        f"arm/{side}/goal/trajectory": [traj],
        f"arm/{side}/goal/gripper": [P.GripperGoal(goal_id=goal_id, command=rng.choice(
            ("open", "close")), max_force_N=rng.uniform(1.0, 50.0))],
        f"arm/{side}/cancel": [P.CancelGoal(goal_id=goal_id), P.CancelGoal(goal_id=None)],
        f"arm/{side}/status": [P.StatusRequest(goal_id=goal_id)],
        "camera/capture": [P.CaptureRequest(request_id=goal_id)],
        "world": [P.WorldRequest()],
        "diagnostics": [P.DiagnosticsRequest()],
        "sim/reset": [P.ResetRequest(scenario=rng.choice(BAD_SPECS))],
        "sim/ground_truth": [P.GroundTruthRequest()],
        "sim/fault": [P.FaultRequest(name=fault, params=fault_params[fault])],
        "sim/estop": [P.EstopRequest(on=False)],
        "sim/log": [P.CommandLogRequest()],
    }


def expected_type(key: str) -> type | None:
    """The message type a relative key accepts (None: no such key)."""
    parts = key.split("/")
    if len(parts) >= 3 and parts[0] == "arm":
        leaf = "/".join(parts[2:])
        table = {"goal/trajectory": P.TrajectoryGoal, "goal/gripper": P.GripperGoal,
                 "cancel": P.CancelGoal, "status": P.StatusRequest}
        return table.get(leaf) if parts[1] in P.ARM_DEVICES else None
    return {"camera/capture": P.CaptureRequest, "world": P.WorldRequest,
            "diagnostics": P.DiagnosticsRequest, "sim/reset": P.ResetRequest,
            "sim/ground_truth": P.GroundTruthRequest, "sim/fault": P.FaultRequest,
            "sim/estop": P.EstopRequest, "sim/log": P.CommandLogRequest}.get(key)


_EMPTY_OK = (P.CaptureRequest, P.WorldRequest, P.DiagnosticsRequest, P.GroundTruthRequest,
             P.CommandLogRequest)


def predict(case: Case) -> tuple[str | None, Any]:
    """(error code the server must answer with, or None if acceptable; the decoded message).

    State-dependent refusals (start position, e-stop, duplicate goal id) are not predicted."""
    expect = expected_type(case.key)
    if expect is None:
        return "unknown_device", None
    if case.mode == "put" and expect is not P.CancelGoal:
        return "unknown_device", None
    try:
        if not case.payload:
            if expect in _EMPTY_OK:
                return None, expect()
            return "malformed", None
        msg = P.decode(case.payload, expect)
        if isinstance(msg, P.TrajectoryGoal):
            P.trajectory_arrays(msg)
        elif isinstance(msg, P.GripperGoal):
            P.check_gripper(msg)
        elif isinstance(msg, P.FaultRequest):
            parse_fault(msg.name, dict(msg.params))
        elif isinstance(msg, P.ResetRequest):
            if msg.scenario not in BAD_SPECS:
                return "skip", msg  # a valid-looking reset: not sent (see the module docstring)
            return "invalid", msg
    except P.ProtocolError as exc:
        return exc.code, None
    except (InputError, WireclearError):
        return "invalid", None
    except Exception:  # noqa: BLE001 - a bug in decode/validate: the driver reports it
        return "internal", None
    return None, msg


# --- mutations --------------------------------------------------------------------------------
def _enc(obj: Any) -> bytes:
    return msgspec.msgpack.encode(obj)


def _numeric_paths(obj: Any, path: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    if isinstance(obj, bool):
        return []
    if isinstance(obj, int | float):
        return [path]
    if isinstance(obj, dict):
        return [p for k, v in obj.items() if k != "version" for p in _numeric_paths(v, path + (k,))]
    if isinstance(obj, list):
        return [p for i, v in enumerate(obj) for p in _numeric_paths(v, path + (i,))]
    return []


def _set(obj: Any, path: tuple[Any, ...], value: Any) -> None:
    for part in path[:-1]:
        obj = obj[part]
    obj[path[-1]] = value


def _fields(d: dict[str, Any]) -> list[str]:
    return [k for k in d if k not in ("type", "version")]


def mutate(key: str, msg: Any, mutation: str, rng: random.Random, max_bytes: int,
           other_msgs: list[Any]) -> tuple[str, bytes]:
    """(relative key, payload) of `msg` on `key` after one mutation."""
    raw = P.encode(msg)
    d: dict[str, Any] = msgspec.to_builtins(msg)
    d.setdefault("type", msg.__struct_config__.tag)
    d.setdefault("version", P.PROTOCOL_VERSION)
    if mutation == "valid":
        return key, raw
    if mutation == "bitflip":
        b = bytearray(raw)
        for _ in range(rng.randint(1, 8)):
            b[rng.randrange(len(b))] ^= 1 << rng.randrange(8)
        return key, bytes(b)
    if mutation == "truncate":
        return key, raw[:rng.randrange(len(raw))]
    if mutation == "extend":
        return key, raw + rng.randbytes(rng.randint(1, 64))
    if mutation == "garbage":
        return key, rng.randbytes(rng.choice((1, 2, 7, 64, 1000, 65536)))
    if mutation == "deep_nesting":
        depth = rng.choice((100, 10_000, 200_000))
        head = b"\x83" + _enc("type") + _enc(d["type"]) + _enc("version") + _enc(1)
        return key, head + _enc("extra") + b"\x91" * depth + b"\xc0"
    if mutation == "wrong_version":
        d["version"] = rng.choice((0, 2, -1, 2**64 - 1, -(2**63), "1", 1.5, None, [1], math.nan))
        if rng.random() < 0.15:
            del d["version"]
        return key, _enc(d)
    if mutation == "wrong_type":
        d["type"] = rng.choice(("", "TRAJECTORY_GOAL", "error", "goal_accepted", "arm_state",
                                "x" * 300, 7, None, b"trajectory_goal", ["trajectory_goal"]))
        if rng.random() < 0.15:
            del d["type"]
        return key, _enc(d)
    if mutation == "missing_field":
        fields = _fields(d)
        if fields:
            del d[rng.choice(fields)]
        else:
            d = {"type": d["type"]} if rng.random() < 0.5 else {"version": 1}
        return key, _enc(d)
    if mutation == "wrong_field_type":
        fields = _fields(d) or ["version"]
        d[rng.choice(fields)] = rng.choice((None, True, 3, -1.5, "x", b"\x00\xff", [], {}, [[]],
                                            {"a": 1}, "nan"))
        return key, _enc(d)
    if mutation == "nan_inf":
        paths = _numeric_paths(d)
        if not paths:
            d[rng.choice(_fields(d) or ["extra"])] = rng.choice(BAD_NUMBERS)
        elif rng.random() < 0.3:
            for p in paths:
                _set(d, p, rng.choice(BAD_NUMBERS))
        else:
            _set(d, rng.choice(paths), rng.choice(BAD_NUMBERS))
        return key, _enc(d)
    if mutation == "wrong_shape":
        return key, _enc(_wrong_shape(d, rng))
    if mutation == "oversized":
        return key, _oversized(d, rng, max_bytes)
    if mutation == "unknown_key":
        return rng.choice(BAD_KEYS), raw
    if mutation == "wrong_key":
        return key, P.encode(rng.choice(other_msgs))
    raise InputError("mutation", mutation, ", ".join(MUTATIONS))


def _wrong_shape(d: dict[str, Any], rng: random.Random) -> dict[str, Any]:
    if d["type"] == "trajectory_goal":
        m = len(d["t_s"])
        d["q_rad"] = rng.choice(([[0.0] * 5] * m, [[0.0] * 7] * m, [[0.0] * 6], [], [0.0] * 6,
                                 [[0.0] * 6, [0.0] * 3], [[[0.0] * 6]] * m, [[0.0] * 6] * (m + 1)))
        if rng.random() < 0.3:
            d["t_s"] = rng.choice(([], [1.0], [[1.0, 2.0]], [2.0, 1.0], [0.5, 0.5]))
        return d
    fields = _fields(d)
    if fields:
        name = rng.choice(fields)
        d[name] = rng.choice(([d[name]], [[d[name]]], {"x": d[name]}, [d[name]] * 3))
    else:
        d["extra"] = [[1.0] * 3] * 2
    return d


def _oversized(d: dict[str, Any], rng: random.Random, max_bytes: int) -> bytes:
    size = rng.choice((max_bytes // 64, max_bytes // 4, max_bytes))
    kind = rng.choice(("string", "blob", "array", "points"))
    fields = _fields(d)
    if kind == "string" and fields:
        d[rng.choice(fields)] = "g" * size
    elif kind == "blob":
        d["extra_blob"] = bytes(size)  # unknown fields are ignored: this one may be accepted
    elif kind == "array":
        d[rng.choice(fields) if fields else "extra"] = [0.5] * (size // 9)
    else:  # one point over the protocol's limit (or as many as fit in `size`)
        m = min(P.MAX_TRAJECTORY_POINTS + 1, max(2, size // 64))
        d["t_s"] = [0.5 + 0.001 * i for i in range(m)]
        d["q_rad"] = [[0.0] * 6] * m
    out = _enc(d)
    return out[:max_bytes]  # a cut oversized message is also a truncated one


def iter_cases(n: int, seed: int, max_bytes: int = DEFAULT_MAX_BYTES, put_share: float = 0.1,
               oversized_share: float = 0.01) -> Iterator[Case]:
    """`n` cases from `seed`, made one at a time (deterministic). Oversized cases are rare
    (each is up to `max_bytes`), so a long run never holds more than one in memory."""
    rng = random.Random(seed)
    made = 0
    small = [m for m in MUTATIONS if m != "oversized"]
    while made < n:
        bases = base_messages(f"fz{seed}-{made}", rng)
        key = rng.choice(sorted(bases))
        msg = rng.choice(bases[key])
        others = [m for k, ms in bases.items() if k != key for m in ms]
        mutation = "oversized" if rng.random() < oversized_share else rng.choice(small)
        mode = "put" if rng.random() < put_share else "query"
        if mode == "put" and rng.random() < 0.7:  # puts are answered only on <arm>/cancel
            key = next(k for k in bases if k.endswith("/cancel"))
            msg = rng.choice(bases[key])
        new_key, payload = mutate(key, msg, mutation, rng, max_bytes, others)
        case = Case(new_key, mode, mutation, payload)
        if predict(case)[0] == "skip":
            continue
        made += 1
        yield case


def generate(n: int, seed: int, max_bytes: int = DEFAULT_MAX_BYTES, put_share: float = 0.1,
             oversized_share: float = 0.01) -> list[Case]:
    """The first `n` cases of iter_cases, as a list."""
    return list(iter_cases(n, seed, max_bytes, put_share, oversized_share))


def reply_messages(goal_id: str, side: str = "left") -> dict[str, list[Any]]:
    """Valid device-to-executive messages, per client handler, for fuzzing the clients."""
    w, h = 8, 6
    intr = P.Intrinsics(width=w, height=h, fx=5.0, fy=5.0, cx=4.0, cy=3.0)
    eye = [[float(i == j) for j in range(4)] for i in range(4)]
    capture = P.CaptureReply(request_id=goal_id, stamp_s=1.0, rgb=memoryview(bytes(w * h * 3)),
                             rgb_shape=(h, w, 3), depth_mm=memoryview(bytes(w * h * 2)),
                             depth_shape=(h, w), K_rgb=intr, K_depth=intr, T_rgb_depth=eye,
                             T_world_rgb=eye)
    result = {"q_rad": [0.0] * 6, "gripper_opening_m": 0.02, "gripper_effort_N": 1.0}
    return {
        "goal_reply": [P.GoalAccepted(goal_id=goal_id, stamp_s=1.0),
                       P.GoalAccepted(goal_id=goal_id, stamp_s=1.0, preempted="old")],
        "error_reply": [P.ErrorReply(code="invalid", message="trajectory.t_s: bad",
                                     goal_id=goal_id),
                        P.ErrorReply(code="internal", message="boom")],
        "capture_reply": [capture],
        "state": [P.ArmStateMsg(side=side, stamp_s=1.0, q_rad=[0.0] * 6, qd_rad_s=[0.0] * 6,
                                effort_Nm=[0.0] * 6, gripper_opening_m=0.02,
                                gripper_effort_N=0.0)],
        "feedback": [P.GoalFeedback(goal_id=goal_id, kind="trajectory", stamp_s=1.0,
                                    progress=0.5, message="moving")],
        "result": [P.GoalResult(goal_id=goal_id, kind="gripper", status=s, stamp_s=2.0,
                                message="done", result=result)
                   for s in ("succeeded", "aborted", "canceled")],
        "world_reply": [P.WorldReply(world={"version": 1, "units": "m"})],
        "diagnostics_reply": [P.DiagnosticsReply(errors={"malformed": 2}, handled=5,
                                                 sim_time_s=1.0, real_time_factor=1.0,
                                                 realtime=False)],
        "sim_reply": [P.SimReply(data={"estop": False})],
    }
