"""Mutual TLS (a tls/ endpoint) over real Zenoh on loopback, device process = `python -m
devices.server.process --backend fake`: the device presents the local CA's certificate and demands
one
from the peer; its ACL wants the executive's common name *and* user name. A certificate from
another CA, no certificate, or a certificate of the local CA with another name cannot move an
arm or read the camera."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest

from devices.client.interfaces import GoalStatus
from devices.protocol.session import open_connecting
from devices.security import credentials as security
from devices.security.credentials import Identity
from executive.runtime.launch import Devices, SimProcess, connect, start_sim
from tests.security_probe import executive_moves, intrude, linked, served, wait_until

pytestmark = pytest.mark.timeout(120)


@pytest.fixture(scope="module")
def creds(tmp_path_factory: pytest.TempPathFactory) -> security.LocalCredentials:
    return security.local(tmp_path_factory.mktemp("creds"))


@pytest.fixture(scope="module")
def rig(creds: security.LocalCredentials) -> Iterator[tuple[SimProcess, Devices]]:
    with start_sim("seed=0", backend="fake", tls=True, credentials_dir=creds.directory,
                   timeout_s=60.0) as sim, connect(sim.endpoint, identity=sim.identity) as dev:
        if not wait_until(lambda: dev.arms["left"].read_state() is not None):
            raise RuntimeError("no arm state published")
        yield sim, dev


@pytest.fixture(scope="module")
def certs(tmp_path_factory: pytest.TempPathFactory, creds: security.LocalCredentials
          ) -> dict[str, Path]:
    """A rogue CA's certificate with the executive's name; the local CA's with another name."""
    d = tmp_path_factory.mktemp("other")
    rogue_ca = security.make_ca(d, "rogue-ca", "some other CA")
    return {"rogue": security.make_cert(d, "rogue", security.EXECUTIVE_CN, rogue_ca),
            "observer": security.make_cert(d, "observer", "wireclear-observer",
                                           creds.tls_dir / "ca")}


def _identity(creds: security.LocalCredentials, stem: Path | None, password: str | None = None
              ) -> Identity:
    ca = creds.tls_dir / "ca.pem"
    pw = creds.password if password is None else password
    if stem is None:
        return Identity(creds.user, pw, ca)
    return Identity(creds.user, pw, ca, Path(f"{stem}.pem"), Path(f"{stem}.key"))


def _refused_everything(rig: tuple[SimProcess, Devices], identity: Identity,
                        expect_link: bool) -> None:
    sim, dev = rig
    before = served(dev)
    got = intrude(sim.endpoint, identity)
    after = served(dev)
    assert got.linked is expect_link
    assert got.trajectory is GoalStatus.LOST and got.gripper is GoalStatus.LOST
    assert got.capture is GoalStatus.LOST and not got.frame_taken
    assert got.sim_errors == ["no_reply", "no_reply"]
    assert after.handled == before.handled + 1 and after.errors == before.errors
    assert after.q_left == before.q_left and not after.estop


def test_the_executive_moves_an_arm_and_reads_the_camera_over_mtls(
        rig: tuple[SimProcess, Devices]) -> None:
    assert rig[0].endpoint.startswith("tls/127.0.0.1:")
    status, moved_rad, frame = executive_moves(rig[1])
    assert status is GoalStatus.SUCCEEDED
    assert moved_rad == pytest.approx(0.2, abs=0.01)
    assert frame


def test_a_certificate_from_another_ca_is_refused(
        rig: tuple[SimProcess, Devices], creds: security.LocalCredentials,
        certs: dict[str, Path]) -> None:
    _refused_everything(rig, _identity(creds, certs["rogue"]), expect_link=False)


def test_no_client_certificate_is_refused(rig: tuple[SimProcess, Devices],
                                          creds: security.LocalCredentials) -> None:
    _refused_everything(rig, _identity(creds, None), expect_link=False)


def test_a_local_certificate_with_another_name_links_but_cannot_command(
        rig: tuple[SimProcess, Devices], creds: security.LocalCredentials,
        certs: dict[str, Path]) -> None:
    _refused_everything(rig, _identity(creds, certs["observer"]), expect_link=True)


def test_the_executive_certificate_with_a_wrong_password_is_refused(
        rig: tuple[SimProcess, Devices], creds: security.LocalCredentials) -> None:
    identity = _identity(creds, creds.tls_dir / "executive", password="wrong")
    _refused_everything(rig, identity, expect_link=False)


def test_plain_tcp_to_the_tls_port_is_refused(rig: tuple[SimProcess, Devices],
                                               creds: security.LocalCredentials) -> None:
    tcp = rig[0].endpoint.replace("tls/", "tcp/", 1)
    session = open_connecting(tcp, Identity(creds.user, creds.password))
    try:
        assert not linked(session, 1.5)
    finally:
        session.close()
