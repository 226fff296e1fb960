"""The local credential and certificates (devices/security/credentials.py, `wireclear
credentials`): created once with mode 0600, reused, agreed on by concurrent creators, refused when
others can read it; certificates chain to the local CA with the stated common names."""

from __future__ import annotations

import json
import subprocess
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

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
    with pytest.raises(security.CredentialError, match="chmod 600") as err:
        security.local(tmp_path)
    assert str(tmp_path / "executive.json") in str(err.value) and "0644" in str(err.value)


@pytest.mark.parametrize("mode", [0o750, 0o705, 0o755, 0o710, 0o701, 0o720])
def test_a_credential_directory_open_to_group_or_others_is_refused(tmp_path: Path,
                                                                   mode: int) -> None:
    d = tmp_path / "c"
    security.local(d)
    d.chmod(mode)
    for attempt in (lambda: security.local(d), lambda: security.add_user(d, "observer"),
                    lambda: security.ensure_tls(d)):
        with pytest.raises(security.CredentialError) as err:
            attempt()
        message = str(err.value)
        assert f"credential directory {d} " in message and f"(mode {mode:04o})" in message
        assert f"chmod 700 {d}" in message and "accepted: mode 700" in message
    d.chmod(0o700)
    assert security.local(d).user == security.EXECUTIVE_USER


def test_a_users_file_open_to_others_is_refused(tmp_path: Path) -> None:
    security.local(tmp_path)
    (tmp_path / "users.txt").chmod(0o604)
    with pytest.raises(security.CredentialError, match=r"users\.txt .*mode 0604.*chmod 600"):
        security.local(tmp_path)


def test_an_existing_private_directory_is_accepted_and_created_ones_are_private(
        tmp_path: Path) -> None:
    d = tmp_path / "made-by-hand"
    d.mkdir(mode=0o700)
    security.local(d)
    nested = tmp_path / "a" / "b" / "creds"  # parents may be anything, the directory is 0700
    security.local(nested)
    assert _mode(nested) == 0o700 and _mode(nested / "users.txt") == 0o600
    security.add_user(nested, "observer")
    assert _mode(nested / "users.txt") == 0o600


def test_tls_keys_and_directory_must_stay_private(tmp_path: Path) -> None:
    t = security.ensure_tls(tmp_path)
    assert _mode(t) == 0o700
    (t / "device.key").chmod(0o640)
    with pytest.raises(security.CredentialError, match=r"device\.key .*0640.*chmod 600"):
        security.local(tmp_path).device(tls=True)
    (t / "device.key").chmod(0o600)
    t.chmod(0o755)
    with pytest.raises(security.CredentialError, match="chmod 700"):
        security.local(tmp_path).executive(tls=True)
    t.chmod(0o700)
    assert security.local(tmp_path).device(tls=True).key_pem == t / "device.key"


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
    policy = {tuple(p["subjects"]): set(p["rules"]) for p in acl["policies"]}
    assert "command" in policy[("executive",)]
    others = [rules[r] for r in policy[("authenticated",)]]
    allowed = [r for r in others if r["permission"] == "allow"]
    assert all("query" not in r["messages"] for r in allowed)
    assert not any("goal" in k or "camera" in k or "sim" in k or "cancel" in k
                   for r in allowed for k in r["key_exprs"])
    tls_subject = security.acl(guard, tls=True)["subjects"][0]
    assert tls_subject["cert_common_names"] == [security.EXECUTIVE_CN]
    assert tls_subject["usernames"] == [security.EXECUTIVE_USER]


def _grants(rules: list[dict[str, Any]], flow: str, message: str, key: str) -> bool:
    return any(flow in r["flows"] and message in r["messages"] and key in r["key_exprs"]
               for r in rules if r["permission"] == "allow")


def test_only_the_device_puts_on_its_publications_and_tokens(tmp_path: Path) -> None:
    """Issue 22: no remote peer (not even the executive) may put on state / feedback / result
    or declare an alive token: ingress is denied in both policies; others only receive them
    (egress) and subscribe (ingress). Behaviour over Zenoh: test_security_device_keys.py."""
    acl = security.acl(security.local(tmp_path).device(tls=False), tls=False)
    rules = {r["id"]: r for r in acl["rules"]}
    policy = {tuple(p["subjects"]): [rules[r] for r in p["rules"]] for p in acl["policies"]}
    for subject in (("executive",), ("authenticated",)):
        denied = [r for r in policy[subject] if r["permission"] == "deny"]
        for key in security.DEVICE_PUBLICATIONS:
            assert any(r["flows"] == ["ingress"] and {"put", "delete"} <= set(r["messages"])
                       and key in r["key_exprs"] for r in denied), (subject, key)
        for key in security.DEVICE_TOKENS:
            assert any(r["flows"] == ["ingress"] and "liveliness_token" in r["messages"]
                       and key in r["key_exprs"] for r in denied), (subject, key)
    readers = policy[("authenticated",)]
    for key in security.DEVICE_PUBLICATIONS:
        assert _grants(readers, "egress", "put", key)
        assert _grants(readers, "ingress", "declare_subscriber", key)
        assert not _grants(readers, "ingress", "put", key)
        assert not _grants(readers, "egress", "declare_subscriber", key)
    for key in security.DEVICE_TOKENS:
        assert _grants(readers, "egress", "liveliness_token", key)
        assert _grants(readers, "ingress", "declare_liveliness_subscriber", key)
        assert _grants(readers, "ingress", "liveliness_query", key)
        assert not _grants(readers, "ingress", "liveliness_token", key)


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
