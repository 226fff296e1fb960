"""The local credential and certificates (devices/security/credentials.py, `wireclear
credentials`): created once with mode 0600, reused, agreed on by concurrent creators, refused when
others can read it; certificates chain to the local CA with the stated common names."""

from __future__ import annotations

import json
import subprocess
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import pytest
from click.testing import CliRunner

from devices.protocol.session import connect_config, listen_config
from devices.security import credentials as security
from executive.cli.credentials import credentials
from models.errors import InputError


def _mode(path: Path) -> int:
    return path.stat().st_mode & 0o777


def test_first_use_creates_private_files_and_later_uses_reuse_them(tmp_path: Path) -> None:
    d = tmp_path / "c"
    first = security.local(d)
    assert _mode(d) == 0o700
    assert _mode(d / "executive.json") == 0o600 and _mode(d / "users.txt") == 0o600
    assert first.user == security.EXECUTIVE_USER and len(first.password) >= 32
    assert security.local(d) == first
    assert (d / "users.txt").read_text().splitlines() == [f"{first.user}:{first.password}"]


def _password(directory: str) -> str:
    return security.local(Path(directory)).password


def test_concurrent_first_uses_agree_on_one_password(tmp_path: Path) -> None:
    with ProcessPoolExecutor(4) as pool:
        passwords = set(pool.map(_password, [str(tmp_path / "race")] * 8))
    assert len(passwords) == 1
    assert (tmp_path / "race" / "users.txt").read_text().count(":") == 1


def test_a_credential_readable_by_others_is_refused(tmp_path: Path) -> None:
    security.local(tmp_path)
    (tmp_path / "executive.json").chmod(0o644)
    with pytest.raises(security.CredentialError, match="chmod 600"):
        security.local(tmp_path)


def test_a_damaged_credential_names_the_file(tmp_path: Path) -> None:
    security.local(tmp_path)
    (tmp_path / "executive.json").write_text("{not json")
    with pytest.raises(security.CredentialError, match="executive.json"):
        security.local(tmp_path)


def test_add_user_keeps_the_executive_and_replaces_an_older_line(tmp_path: Path) -> None:
    creds = security.local(tmp_path)
    p1 = security.add_user(tmp_path, "observer")
    p2 = security.add_user(tmp_path, "observer")
    lines = (tmp_path / "users.txt").read_text().splitlines()
    assert lines == [f"{creds.user}:{creds.password}", f"observer:{p2}"] and p1 != p2
    with pytest.raises(InputError, match="user"):
        security.add_user(tmp_path, "bad:name")
    with pytest.raises(InputError, match="password"):
        security.add_user(tmp_path, "eve", "two\nlines")


def test_the_acl_denies_by_default_and_gives_commands_to_the_executive_only(
        tmp_path: Path) -> None:
    guard = security.local(tmp_path).device(tls=False)
    acl = security.acl(guard, tls=False)
    assert acl["enabled"] is True and acl["default_permission"] == "deny"
    rules = {r["id"]: r for r in acl["rules"]}
    assert rules["command"]["key_exprs"] == ["wireclear/**"]
    assert "query" not in rules["read"]["messages"]
    assert not any("goal" in k or "camera" in k or "sim" in k for k in rules["read"]["key_exprs"])
    policy = {tuple(p["rules"]): p["subjects"] for p in acl["policies"]}
    assert policy[("command",)] == ["executive"]
    tls_subject = security.acl(guard, tls=True)["subjects"][0]
    assert tls_subject["cert_common_names"] == [security.EXECUTIVE_CN]
    assert tls_subject["usernames"] == [security.EXECUTIVE_USER]


def test_session_configs_carry_the_credential_and_listen_or_connect_only(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(security.ENV_DIR, str(tmp_path))
    creds = security.local()
    listen = json.loads(listen_config("tcp/127.0.0.1:7447").get_json("transport/auth/usrpwd"))
    assert listen["dictionary_file"] == str(creds.users_file) and listen["password"] is None
    conn = connect_config("tcp/127.0.0.1:7447")
    assert json.loads(conn.get_json("transport/auth/usrpwd"))["user"] == creds.user
    assert json.loads(conn.get_json("listen/endpoints")) == []
    assert json.loads(listen_config("tcp/127.0.0.1:7447").get_json("connect/endpoints")) == []
    assert json.loads(conn.get_json("access_control/enabled")) is False  # the device enforces it


def _openssl(*args: str) -> str:
    return subprocess.run(["openssl", *args], capture_output=True, text=True, check=True).stdout


def test_tls_certificates_chain_to_the_local_ca_with_their_common_names(tmp_path: Path) -> None:
    t = security.ensure_tls(tmp_path)
    for name, cn in (("device", security.DEVICE_CN), ("executive", security.EXECUTIVE_CN)):
        assert f"{t / name}.pem: OK" in _openssl("verify", "-CAfile", str(t / "ca.pem"),
                                                 str(t / f"{name}.pem"))
        assert cn in _openssl("x509", "-in", str(t / f"{name}.pem"), "-noout", "-subject")
        assert _mode(t / f"{name}.key") == 0o600
    assert "IP Address:127.0.0.1" in _openssl("x509", "-in", str(t / "device.pem"), "-noout",
                                              "-ext", "subjectAltName")
    ca_before = (t / "ca.pem").read_bytes()
    assert security.ensure_tls(tmp_path) == t and (t / "ca.pem").read_bytes() == ca_before
    security.ensure_tls(tmp_path, force=True)
    assert (t / "ca.pem").read_bytes() != ca_before


def test_credentials_command_init_add_user_and_show(tmp_path: Path) -> None:
    runner = CliRunner()
    out = runner.invoke(credentials, ["init", "--tls", "--dir", str(tmp_path)])
    assert out.exit_code == 0, out.output
    assert "executive.json" in out.output and "tls/ca.pem" in out.output
    assert (tmp_path / "tls" / "executive.pem").exists()
    added = runner.invoke(credentials, ["add-user", "observer", "--dir", str(tmp_path)])
    assert added.exit_code == 0 and added.output.startswith("observer:")
    shown = runner.invoke(credentials, ["show", "--dir", str(tmp_path)])
    assert "wireclear-executive, observer" in shown.output
    assert security.local(tmp_path).password not in shown.output


def test_an_unwritable_directory_is_a_named_error(tmp_path: Path) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("")
    with pytest.raises(security.CredentialError, match="WIRECLEAR_CREDENTIALS"):
        security.local(blocker / "creds")


def test_the_password_stays_out_of_reprs(tmp_path: Path) -> None:
    creds = security.local(tmp_path)
    assert creds.password not in repr(creds)
    assert creds.password not in repr(creds.executive(tls=False))
