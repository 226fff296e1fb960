"""Fuzzing as an intruder (devices/fuzz/driver.py `run_as`) over real Zenoh against a real device
process (`--backend fake`, a subprocess listening on a free loopback port): an unauthenticated
peer and a read-only user send 300 fuzzed commands, forged state / feedback / result publications
and a forged liveliness token. The device must act on none of it (no reply, no error counted, no
query handled, both arms' joints and e-stop unchanged) and the executive's subscribers receive
none of the forgeries.

The negatives rest on an ordering the driver establishes (the intruder's transport has one lane
and its last message is a round trip; then the executive's own marker put and world query pass
behind anything of the intruder's that got in, and the counters are read once the marker was
counted), and the last test is the positive control: the executive itself, through the same
procedure, has every one of its bad puts counted, and no more.
"""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from devices.fuzz import cases as F
from devices.fuzz import driver as D
from devices.protocol import messages as P
from devices.security import credentials as security
from devices.security.credentials import Identity
from executive.runtime.launch import SimProcess, start_sim

pytestmark = pytest.mark.timeout(180)

CASES = F.generate(300, seed=20270122, max_bytes=64 * 1024, put_share=0.3)
FORGED = len(D.spoof_publications(P.Keys(), "x"))  # state, feedback, results of both arms


@pytest.fixture(scope="module")
def creds(tmp_path_factory: pytest.TempPathFactory) -> security.LocalCredentials:
    creds = security.local(tmp_path_factory.mktemp("creds"))
    security.add_user(creds.directory, "observer", "observer-password")  # before the device
    return creds


@pytest.fixture(scope="module")
def sim(creds: security.LocalCredentials) -> Iterator[SimProcess]:
    with start_sim("seed=0", backend="fake", credentials_dir=creds.directory,
                   timeout_s=60.0) as process:
        yield process


def _context(sim: SimProcess, report: D.IntruderReport) -> str:
    return f"{report.as_dict()}; device running: {sim.running()}; its output:\n{sim.output()}"


def _refused_everything(sim: SimProcess, report: D.IntruderReport) -> None:
    assert report.health == [], _context(sim, report)
    assert report.sent == len(CASES) + FORGED
    assert report.violations == [], report.as_dict()
    assert report.replies == 0 and report.spoofs_received == []
    assert report.handled_delta == 0 and report.errors_delta == {}
    assert report.state_changed == []


def test_an_unauthenticated_peer_is_not_linked_and_changes_nothing(sim: SimProcess) -> None:
    report = D.run_as(sim.endpoint, Identity(), CASES, watcher=sim.identity)
    assert not report.linked and report.ordered is None, _context(sim, report)
    _refused_everything(sim, report)


def test_a_wrong_password_changes_nothing(sim: SimProcess,
                                          creds: security.LocalCredentials) -> None:
    report = D.run_as(sim.endpoint, Identity(creds.user, creds.password + "x"), CASES,
                      watcher=sim.identity)
    assert not report.linked, _context(sim, report)
    _refused_everything(sim, report)


def test_a_read_only_user_links_but_the_device_acts_on_nothing(sim: SimProcess) -> None:
    report = D.run_as(sim.endpoint, Identity("observer", "observer-password"), CASES,
                      watcher=sim.identity)
    # its last round trip came back: the device took in all it sent
    assert report.linked and report.ordered, _context(sim, report)
    _refused_everything(sim, report)


def test_control_the_executive_through_the_same_procedure_is_seen(
        sim: SimProcess, creds: security.LocalCredentials) -> None:
    """Puts only (no goal moves an arm); its forged publications are refused by the ACL too."""
    puts = F.generate(200, seed=20270123, max_bytes=64 * 1024, put_share=1.0)
    bad = sum(F.predict(c)[0] is not None for c in puts)
    assert bad >= 100
    report = D.run_as(sim.endpoint, creds.executive(tls=False), puts, watcher=sim.identity,
                      expect_errors=bad)
    assert report.linked and report.ordered and report.health == [], _context(sim, report)
    # every bad put was counted, and nothing more: the forged publications never got in
    assert sum(report.errors_delta.values()) == bad, report.errors_delta
    assert report.spoofs_received == [] and report.state_changed == []
