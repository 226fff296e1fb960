"""Locked-down device access over real Zenoh on loopback (device process = `python -m
devices.server.process --backend fake`, a real subprocess): with user/password authentication and
the
device's ACL, only the executive's identity moves an arm or reads the camera.

Each intruder also tries a gripper goal, a cancel put, an e-stop and a reset; afterwards the
executive checks the device's own counters (no reply handled, no error counted for any of it),
the left arm's joints (bit-identical) and the e-stop flag.
"""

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
def observer_password(creds: security.LocalCredentials) -> str:
    # added before the device process starts: zenoh reads the users file when it opens
    return security.add_user(creds.directory, "observer")


@pytest.fixture(scope="module")
def rig(creds: security.LocalCredentials, observer_password: str
        ) -> Iterator[tuple[SimProcess, Devices]]:
    with start_sim("seed=0", backend="fake", credentials_dir=creds.directory,
                   timeout_s=60.0) as sim, connect(sim.endpoint, identity=sim.identity) as dev:
        if not wait_until(lambda: dev.arms["left"].read_state() is not None):
            raise RuntimeError("no arm state published")
        yield sim, dev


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
    # the device process saw none of it: only the executive's own diagnostics query was handled
    assert after.handled == before.handled + 1
    assert after.errors == before.errors
    assert after.q_left == before.q_left and not after.estop


def test_the_executive_moves_an_arm_and_reads_the_camera(rig: tuple[SimProcess, Devices]
                                                         ) -> None:
    status, moved_rad, frame = executive_moves(rig[1])
    assert status is GoalStatus.SUCCEEDED
    assert moved_rad == pytest.approx(0.2, abs=0.01)
    assert frame


def test_a_peer_without_credentials_is_not_even_linked(rig: tuple[SimProcess, Devices]) -> None:
    _refused_everything(rig, Identity(), expect_link=False)


def test_a_wrong_password_for_the_executive_user_is_refused(
        rig: tuple[SimProcess, Devices], creds: security.LocalCredentials) -> None:
    _refused_everything(rig, Identity(creds.user, creds.password + "x"), expect_link=False)


def test_another_user_links_and_reads_state_but_cannot_command(
        rig: tuple[SimProcess, Devices], observer_password: str) -> None:
    sim, _dev = rig
    _refused_everything(rig, Identity("observer", observer_password), expect_link=True)
    # the ACL lets any authenticated peer read the state publications (monitoring)
    assert intrude(sim.endpoint, Identity("observer", observer_password)).saw_state


def test_an_unknown_user_is_refused(rig: tuple[SimProcess, Devices]) -> None:
    session = open_connecting(rig[0].endpoint, Identity("mallory", "guess"))
    try:
        assert not linked(session, 1.5)
    finally:
        session.close()


def test_default_start_sim_and_connect_need_no_arguments(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """No credential anywhere yet: start_sim creates one (0600) and connect uses it."""
    monkeypatch.setenv(security.ENV_DIR, str(tmp_path / "fresh"))
    with start_sim("seed=0", backend="fake", timeout_s=60.0) as sim, connect(sim.endpoint) as dev:
        assert wait_until(lambda: dev.arms["right"].read_state() is not None)
        assert (tmp_path / "fresh" / "executive.json").stat().st_mode & 0o777 == 0o600
        assert (tmp_path / "fresh" / "users.txt").stat().st_mode & 0o777 == 0o600
        assert str(security.local().password) not in " ".join(sim.proc.args)
