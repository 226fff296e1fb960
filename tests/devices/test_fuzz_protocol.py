"""Hypothesis against the protocol's decode and validation, in-process: thousands of malformed
messages; each must raise ProtocolError with a known code and a message, or decode cleanly."""

from __future__ import annotations

import math
import random

import msgspec
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from devices.fuzz import cases as F
from devices.protocol import messages as P
from devices.rig.faults import FAULTS, parse_fault
from models.errors import InputError

FAST = settings(max_examples=250, deadline=None, suppress_health_check=[HealthCheck.too_slow])
KNOWN_TAGS = sorted(t.__struct_config__.tag for t in P.Message.__args__)  # type: ignore[attr-defined]


def decode_or_error(data: bytes, expect: type | None = None) -> P.ProtocolError | object:
    try:
        return P.decode(data, expect)
    except P.ProtocolError as exc:
        return exc


def assert_named(exc: P.ProtocolError) -> None:
    assert exc.code in P.ERROR_CODES
    assert exc.detail.strip() and str(exc).startswith(exc.code + ": ")


@FAST
@given(st.binary(max_size=512))
def test_arbitrary_bytes_raise_protocol_error_or_decode(data: bytes) -> None:
    out = decode_or_error(data)
    if isinstance(out, P.ProtocolError):
        assert_named(out)
    else:
        assert out.version == P.PROTOCOL_VERSION  # type: ignore[attr-defined]


json_like = st.recursive(
    st.none() | st.booleans() | st.integers(-(2**63), 2**64 - 1) | st.floats()
    | st.text(max_size=20) | st.binary(max_size=20),
    lambda inner: st.lists(inner, max_size=5) | st.dictionaries(st.text(max_size=8), inner,
                                                                 max_size=5),
    max_leaves=20)


@FAST
@given(st.sampled_from(KNOWN_TAGS), json_like, st.dictionaries(st.text(max_size=12), json_like,
                                                              max_size=6))
def test_wrong_versions_and_fields_name_the_problem(tag: str, version: object,
                                                    fields: dict[str, object]) -> None:
    msg = {**fields, "type": tag, "version": version}
    out = decode_or_error(msgspec.msgpack.encode(msg))
    if isinstance(out, P.ProtocolError):
        assert_named(out)
        if isinstance(version, int) and not isinstance(version, bool) and version != 1:
            assert out.code == "version" and repr(version) in out.detail
    else:
        assert version == 1 and not isinstance(version, bool)


@FAST
@given(st.one_of(st.text(max_size=50), st.integers(-(2**63), 2**63), st.none(),
                 st.binary(max_size=10)))
def test_unknown_type_tags_are_unknown_type_or_malformed(tag: object) -> None:
    out = decode_or_error(msgspec.msgpack.encode({"type": tag, "version": 1}))
    if isinstance(tag, str) and tag in KNOWN_TAGS:
        return
    assert isinstance(out, P.ProtocolError)
    assert out.code == ("unknown_type" if isinstance(tag, str) else "malformed")


numbers = st.floats(allow_nan=True, allow_infinity=True) | st.sampled_from(F.BAD_NUMBERS)


@FAST
@given(st.integers(1, 6), st.data())
def test_trajectory_non_finite_or_out_of_range_values_are_invalid(m: int, data: st.DataObject,
                                                                  ) -> None:
    t = sorted(data.draw(st.lists(numbers, min_size=m, max_size=m)))
    q = data.draw(st.lists(st.lists(numbers, min_size=6, max_size=6), min_size=m, max_size=m))
    goal = P.decode(P.encode(P.TrajectoryGoal(goal_id="g", t_s=t, q_rad=q)), P.TrajectoryGoal)
    try:
        t_out, q_out = P.trajectory_arrays(goal)
    except P.ProtocolError as exc:
        assert exc.code == "invalid" and "trajectory" in exc.detail
        return
    assert np.all(np.isfinite(t_out)) and np.all(np.isfinite(q_out))  # accepted => clean
    assert np.all(np.diff(t_out) > 0) and 0.0 <= t_out[0] and t_out[-1] <= 600.0


@FAST
@given(st.lists(st.lists(st.floats(-1, 1), max_size=8), max_size=8),
       st.lists(st.floats(0, 10), max_size=8))
def test_trajectory_wrong_shapes_are_invalid(q: list[list[float]], t: list[float]) -> None:
    goal = P.TrajectoryGoal(goal_id="g", t_s=t, q_rad=q)
    shape_ok = 1 <= len(t) and len(q) == len(t) and all(len(r) == 6 for r in q)
    try:
        P.trajectory_arrays(goal)
    except P.ProtocolError as exc:
        assert exc.code == "invalid"
        if not shape_ok:
            assert "trajectory.t_s" in exc.detail or "trajectory.q_rad" in exc.detail
        return
    assert shape_ok


@FAST
@given(st.text(max_size=80), st.text(max_size=10), numbers)
def test_gripper_goals_are_checked(goal_id: str, command: str, force: float) -> None:
    goal = P.GripperGoal(goal_id=goal_id, command=command, max_force_N=force)
    ok = 1 <= len(goal_id) <= 64 and command in ("open", "close") and \
        math.isfinite(force) and 0 < force <= 50
    try:
        P.check_gripper(goal)
    except P.ProtocolError as exc:
        assert not ok and exc.code == "invalid"
        assert ("goal_id" in exc.detail) or ("gripper." in exc.detail)
        return
    assert ok


@FAST
@given(st.sampled_from(FAULTS) | st.text(max_size=12), json_like)
def test_fault_requests_raise_input_error_naming_the_parameter(name: str, params: object) -> None:
    try:
        parse_fault(name, params)
    except InputError as exc:
        assert exc.field in ("fault", "params") or exc.field.startswith("params.")
        assert exc.field in str(exc)


@FAST
@given(st.text(max_size=40))
def test_arm_keys_and_sides(rest: str) -> None:
    keys = P.Keys("sim")
    try:
        side, _leaf = keys.split_arm_key(f"wireclear/sim/arm/{rest}")
        P.check_side(side)
    except P.ProtocolError as exc:
        assert exc.code == "unknown_device" and exc.detail


@FAST
@given(st.lists(numbers, max_size=8), st.lists(numbers, max_size=8))
def test_arm_state_shapes(q: list[float], qd: list[float]) -> None:
    msg = P.ArmStateMsg(side="left", stamp_s=0.0, q_rad=q, qd_rad_s=qd, effort_Nm=[0.0] * 6,
                        gripper_opening_m=0.0, gripper_effort_N=0.0)
    try:
        P.arm_state_from_msg(msg)
    except P.ProtocolError as exc:
        assert exc.code == "invalid" and "arm_state" in exc.detail
        return
    assert len(q) == 6 and len(qd) == 6


@settings(max_examples=50, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_schema_mutations_only_raise_protocol_or_input_errors(seed: int) -> None:
    """Every mutation class of devices/fuzz/cases.py decodes and validates with only the protocol's
    own errors."""
    cases = F.generate(60, seed, max_bytes=1 << 16)
    for case in cases:
        code, _msg = F.predict(case)
        assert code != "internal", (case.key, case.mutation, case.payload[:64].hex())


def test_mutation_classes_are_all_generated_and_mostly_rejected() -> None:
    cases = F.generate(3000, 5, max_bytes=1 << 16)
    by_mutation: dict[str, list[str | None]] = {}
    valid: list[str | None] = []  # valid queries (a reset is only ever sent with a bad SPEC)
    for case in cases:
        by_mutation.setdefault(case.mutation, []).append(F.predict(case)[0])
        if case.mutation == "valid" and case.mode == "query" and case.key != "sim/reset":
            valid.append(F.predict(case)[0])
    assert set(by_mutation) == set(F.MUTATIONS)
    for mutation in ("garbage", "truncate", "wrong_version", "wrong_type", "unknown_key",
                     "wrong_key"):
        codes = by_mutation[mutation]
        assert sum(c is not None for c in codes) >= 0.9 * len(codes), mutation
    assert {c for c in by_mutation["wrong_version"] if c} <= {"version", "malformed",
                                                              "unknown_device"}
    assert len(valid) > 100 and all(c is None for c in valid)


def test_generation_is_deterministic_and_oversized_is_capped() -> None:
    a, b = F.generate(400, 9, max_bytes=1 << 20), F.generate(400, 9, max_bytes=1 << 20)
    assert a == b
    assert max(len(c.payload) for c in a) <= 1 << 20
    rng = random.Random(1)
    big = [F.mutate("arm/left/goal/trajectory",
                    P.TrajectoryGoal(goal_id="g", t_s=[1.0], q_rad=[[0.0] * 6]), "oversized",
                    rng, 1 << 20, [])[1] for _ in range(20)]
    assert all(len(x) <= 1 << 20 for x in big) and max(len(x) for x in big) > 1 << 19


@pytest.mark.parametrize("depth", [100, 500, 5_000, 300_000])
def test_nesting_decodes_or_is_malformed(depth: int) -> None:
    head = b"\x83" + msgspec.msgpack.encode("type") + msgspec.msgpack.encode("world_request")
    data = head + msgspec.msgpack.encode("version") + b"\x01" + msgspec.msgpack.encode("x") + \
        b"\x91" * depth + b"\xc0"
    out = decode_or_error(data, P.WorldRequest)
    if depth <= 500:
        assert isinstance(out, P.WorldRequest)
    else:
        assert isinstance(out, P.ProtocolError) and out.code == "malformed"
