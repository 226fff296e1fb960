"""A bounded fuzz run over real Zenoh against the real sim device process (SimRig, MuJoCo):
1,000 mutated messages to every endpoint (queries and puts). No crash, no hang, every query
answered by exactly one reply, every error reply a known code with a message (the code the
in-process decode predicts), every bad put counted, and the rig still works afterwards. The
10,000-message run is `wireclear fuzz` (docs/fuzzing.md)."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from devices.fuzz import cases as F
from devices.fuzz import driver as D
from executive.runtime.launch import SimProcess, start_sim

pytestmark = pytest.mark.sim  # MuJoCo: the simulated rig

SPEC = "seed=0,thickness=0.375in,layout=horizontal"


@pytest.fixture(scope="module")
def sim() -> Iterator[SimProcess]:
    with start_sim(SPEC, timeout_s=90.0) as process:
        yield process


@pytest.fixture(scope="module")
def report(sim: SimProcess) -> D.FuzzReport:
    cases = F.generate(1000, seed=20261212, max_bytes=2 * 1024 * 1024)
    return D.run(sim.endpoint, cases, sim.running, reply_timeout_s=15.0, check_every=250,
                 budget_s=240.0)


def test_no_crash_no_hang_every_query_answered(sim: SimProcess, report: D.FuzzReport) -> None:
    assert report.sent == 1000
    assert sim.running()
    assert report.outcomes["crashed"] == 0 and report.outcomes["hung"] == 0, (
        report.health, report.examples[:5])
    assert report.health == [] and report.healthy_after
    answered = sum(report.outcomes[o] for o in D.OUTCOMES if o != "put")
    assert answered + report.outcomes["put"] == 1000


def test_every_error_reply_is_named_and_predicted(report: D.FuzzReport) -> None:
    assert report.outcomes["unnamed"] == 0, report.examples
    assert report.outcomes["code_mismatch"] == 0, report.examples
    assert report.outcomes["unexpected_accept"] == 0, report.examples
    assert report.outcomes["internal"] == 0, report.internal_kinds
    assert report.outcomes["error_replied"] >= 600  # most fuzzed messages are bad
    assert report.outcomes["accepted"] >= 50  # and the valid ones still work


def test_every_bad_put_is_counted_by_the_server(report: D.FuzzReport) -> None:
    assert report.outcomes["put"] >= 50
    assert report.put_errors_counted == report.puts_invalid


def test_every_mutation_class_and_endpoint_was_exercised(report: D.FuzzReport) -> None:
    assert set(report.by_mutation) == set(F.MUTATIONS)
    served = {k.split(":", 1)[1] for k in report.by_key}
    for key in ("arm/<side>/goal/trajectory", "arm/<side>/goal/gripper", "arm/<side>/cancel",
                "arm/<side>/status", "camera/capture", "world", "diagnostics", "sim/reset",
                "sim/fault", "sim/estop", "sim/log", "sim/ground_truth"):
        assert key in served, key
