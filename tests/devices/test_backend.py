"""Every rig the device server serves implements the RigBackend Protocol (devices/server/
backend.py) member for member, with the Protocol's parameter names. mypy checks the types (the
assignments below, and the typed factories of devices/server/process.py); this test checks, at
run time, that no member is missing and no signature drifted."""

from __future__ import annotations

import inspect
from typing import Any

import pytest

from devices.server.backend import RigBackend
from devices.server.fake_rig import FakeRig
from devices.server.replay import RecordingRig

# The contract, spelled out: adding or removing a member is a decision, made here too.
MEMBERS = ("time_s", "step", "reset", "close", "arm_state", "start_trajectory",
           "trajectory_status", "cancel_trajectory", "start_gripper", "gripper_status",
           "gripper_result", "cancel_gripper", "estop", "capture", "world_model", "ground_truth",
           "set_fault")
PROPERTIES = ("time_s",)

_fake: type[RigBackend] = FakeRig  # mypy: FakeRig satisfies RigBackend
_recording: type[RigBackend] = RecordingRig


def _sim_rig() -> type[Any]:
    from devices.rig.sim import SimRig  # MuJoCo

    _sim: type[RigBackend] = SimRig  # mypy: SimRig satisfies RigBackend
    return _sim


def _members(proto: type) -> dict[str, object]:
    """The Protocol's own members: what it defines or annotates, without dunders/private."""
    out: dict[str, object] = {n: v for n, v in vars(proto).items() if not n.startswith("_")}
    for name in vars(proto).get("__annotations__", {}):
        if not name.startswith("_"):
            out.setdefault(name, None)
    return out


def _parameters(function: object) -> list[str]:
    return list(inspect.signature(function).parameters)  # type: ignore[arg-type]


def _has_attribute(cls: type, name: str) -> bool:
    return isinstance(inspect.getattr_static(cls, name, None), property) or any(
        name in vars(k).get("__annotations__", {}) for k in cls.__mro__)


def test_the_protocol_has_the_listed_members() -> None:
    members = _members(RigBackend)
    assert sorted(members) == sorted(MEMBERS)
    for name in MEMBERS:
        member = members[name]
        assert isinstance(member, property) == (name in PROPERTIES), name
        doc = inspect.getdoc(member.fget if isinstance(member, property) else member)
        assert doc, f"RigBackend.{name} needs a docstring (units, frames)"


def _check(cls: type, extra_defaults: bool = False) -> None:
    members = _members(RigBackend)
    for name in MEMBERS:
        if name in PROPERTIES:
            assert _has_attribute(cls, name), f"{cls.__name__} has no {name}"
            continue
        impl = inspect.getattr_static(cls, name, None)
        assert callable(impl), f"{cls.__name__}.{name} is missing (or not a method)"
        want = _parameters(members[name])
        got = _parameters(impl)
        if extra_defaults:  # a proxy may take more, each with a default
            extra = inspect.signature(impl).parameters  # type: ignore[arg-type]
            assert got[:len(want)] == want, (cls.__name__, name, got, want)
            assert all(extra[p].default is not inspect.Parameter.empty
                       for p in got[len(want):]), (cls.__name__, name, got)
        else:
            assert got == want, f"{cls.__name__}.{name}{got} != RigBackend.{name}{want}"


def test_fake_rig_implements_the_backend() -> None:
    _check(FakeRig)


@pytest.mark.sim
def test_sim_rig_implements_the_backend() -> None:
    _check(_sim_rig())


def test_the_recording_proxy_implements_the_backend() -> None:
    _check(RecordingRig, extra_defaults=True)


def test_the_check_catches_a_missing_member_and_a_renamed_parameter() -> None:
    class Partial(FakeRig):
        def step(self, seconds: float) -> None:
            super().step(seconds)

    with pytest.raises(AssertionError, match=r"Partial.step\['self', 'seconds'\]"):
        _check(Partial)

    class Missing:
        time_s = property(lambda self: 0.0)

    with pytest.raises(AssertionError, match="Missing.step is missing"):
        _check(Missing)
