"""Local credentials for the rig's Zenoh sessions: user/password, ACL rules, optional mutual TLS.

Layout of the credential directory (`$WIRECLEAR_CREDENTIALS`, else
`${XDG_CONFIG_HOME:-~/.config}/wireclear`):

    executive.json   {"user": "wireclear-executive", "password": "<random>"}      0600
    users.txt        zenoh usrpwd dictionary, one `user:password` a line          0600
    tls/ca.pem       local certificate authority (ca.key 0600 beside it)
    tls/device.pem   the device processes' certificate (SAN localhost, 127.0.0.1, ::1)
    tls/executive.pem  the executive's client certificate, CN wireclear-executive

Everything is created on first use (`local()`), or explicitly by `wireclear credentials init`:
the directory (and tls/) 0700, the files 0600. A credential directory, credential file or key
that group or others may access (mode & 0o077) is refused with the chmod that fixes it.
Creation is race-free between processes: each file is written to a temporary name and linked or
renamed into place, so two launchers starting at once agree on one password.

The device process (the listener) holds the users file and enforces an access-control list
(`acl()`); the executive (the connector) presents its user/password (and, on `tls/` endpoints,
its certificate). See docs/security.md.
"""

from __future__ import annotations

import json
import os
import secrets
import shutil
import subprocess
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from models.errors import InputError, WireclearError

ENV_DIR = "WIRECLEAR_CREDENTIALS"
EXECUTIVE_USER = "wireclear-executive"
EXECUTIVE_CN = "wireclear-executive"
DEVICE_CN = "wireclear-device"
_USER_CHARS = set("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789-_.")
CERT_DAYS = 825

# What only the device process itself sends: its publications (arm state, goal feedback, goal
# results) and its liveliness tokens. In the ACL a remote peer may receive them (egress: the
# device puts them or declares its tokens to that peer) and subscribe to them (ingress), but no
# remote peer may put, delete or declare a token on them (ingress), not even the executive: a
# routing node in between would otherwise forward a spoofed goal result. Everything else under
# wireclear/** (arm goals, cancel, status, camera capture, world, diagnostics, sim/**) is the
# executive's alone; all other traffic is denied by default.
DEVICE_PUBLICATIONS = ("wireclear/*/arm/*/state", "wireclear/*/arm/*/feedback",
                       "wireclear/*/arm/*/result")
DEVICE_TOKENS = ("wireclear/*/alive/*",)
READABLE_KEYS = DEVICE_PUBLICATIONS + DEVICE_TOKENS  # what any authenticated peer may read
_ALL_MESSAGES = ["put", "delete", "declare_subscriber", "query", "declare_queryable", "reply",
                 "liveliness_token", "declare_liveliness_subscriber", "liveliness_query"]
PRIVATE_MASK = 0o077  # no permission bit for group or others on credential files and directory


class CredentialError(WireclearError):
    """A credential file is missing, unreadable, too widely readable, or cannot be created."""


@dataclass(frozen=True)
class Identity:
    """What a connecting session presents: user/password and, for tls/, a client certificate.

    All fields None is an anonymous peer (tests). `ca_pem` verifies the device's certificate."""

    user: str | None = None
    password: str | None = field(default=None, repr=False)
    ca_pem: Path | None = None
    cert_pem: Path | None = None
    key_pem: Path | None = None


@dataclass(frozen=True)
class Guard:
    """What a listening (device) session enforces: the users file, the ACL and, for tls/, mTLS."""

    users_file: Path
    executive_user: str = EXECUTIVE_USER
    executive_cn: str = EXECUTIVE_CN
    ca_pem: Path | None = None
    cert_pem: Path | None = None
    key_pem: Path | None = None


@dataclass(frozen=True)
class LocalCredentials:
    directory: Path
    user: str
    password: str = field(repr=False)

    @property
    def users_file(self) -> Path:
        return self.directory / "users.txt"

    @property
    def tls_dir(self) -> Path:
        return self.directory / "tls"

    def executive(self, tls: bool) -> Identity:
        if not tls:
            return Identity(self.user, self.password)
        t = ensure_tls(self.directory)
        return Identity(self.user, self.password, t / "ca.pem", t / "executive.pem",
                        t / "executive.key")

    def device(self, tls: bool) -> Guard:
        if not tls:
            return Guard(self.users_file, self.user)
        t = ensure_tls(self.directory)
        return Guard(self.users_file, self.user, EXECUTIVE_CN, t / "ca.pem", t / "device.pem",
                     t / "device.key")


def default_dir() -> Path:
    env = os.environ.get(ENV_DIR)
    if env:
        return Path(env).expanduser()
    base = os.environ.get("XDG_CONFIG_HOME") or str(Path.home() / ".config")
    return Path(base) / "wireclear"


def local(directory: Path | None = None) -> LocalCredentials:
    """Load the local executive credential, creating it (and the users file) on first use."""
    d = directory if directory is not None else default_dir()
    cred_file = d / "executive.json"
    try:
        d.mkdir(mode=0o700, parents=True, exist_ok=True)
        _check_private(d)
        if not cred_file.exists():
            _publish(cred_file, json.dumps({"user": EXECUTIVE_USER,
                                            "password": secrets.token_urlsafe(24)}) + "\n",
                     replace=False)
        data = _read_private(cred_file)
    except OSError as exc:
        raise CredentialError(f"credential directory {d}: {exc.strerror or exc} (set "
                              f"{ENV_DIR} to a writable directory)") from None
    try:
        parsed = json.loads(data)
        user, password = str(parsed["user"]), str(parsed["password"])
    except (ValueError, KeyError, TypeError):
        raise CredentialError(f"{cred_file}: not a credential file (expected JSON with user and "
                              "password); delete it to create a new one") from None
    _check_user(user)
    creds = LocalCredentials(d, user, password)
    try:
        _ensure_user_line(creds.users_file, user, password)
    except OSError as exc:
        raise CredentialError(f"{creds.users_file}: {exc.strerror or exc}") from None
    return creds


def add_user(directory: Path, user: str, password: str | None = None) -> str:
    """Add (or replace) `user` in the users file; returns its password. Such a user may connect
    and read publications, but the ACL gives commands to the executive's user only."""
    _check_user(user)
    password = secrets.token_urlsafe(24) if password is None else password
    if not password or "\n" in password or "\r" in password:
        raise InputError("password", "<hidden>", "a non-empty single line")
    try:
        _check_private(directory)
        _ensure_user_line(directory / "users.txt", user, password)
    except OSError as exc:
        raise CredentialError(f"credential directory {directory}: {exc.strerror or exc}") from None
    return password


def acl(guard: Guard, tls: bool) -> dict[str, Any]:
    """Default deny. Flows are seen from the device (the process enforcing this list): `ingress`
    is what a remote peer sends to it, `egress` what it sends to that peer.

    - `command` (the executive): everything under wireclear/**, both ways;
    - `device_publications`, `device_tokens` (in both policies): no ingress put / delete on the
      state, feedback and result keys and no ingress liveliness token on the alive keys. Within
      one subject Zenoh applies a matching deny before any allow, and a peer is allowed when any
      subject it matches allows (the executive also matches `authenticated`), so with the deny
      in both policies only the device itself (its egress) publishes there;
    - `read_publications`, `read_tokens` (any authenticated peer): the device may send it the
      publications and its tokens (egress put, liveliness_token);
    - `subscribe_publications`, `subscribe_tokens` (any authenticated peer): it may subscribe to
      them (ingress declare_subscriber, declare_liveliness_subscriber, liveliness_query).

    Zenoh 1.10 has no `declare_publisher` message in its ACL (publications are `put`)."""
    executive: dict[str, Any] = {"id": "executive", "usernames": [guard.executive_user]}
    if tls:
        executive["cert_common_names"] = [guard.executive_cn]
    return {
        "enabled": True,
        "default_permission": "deny",
        "rules": [
            {"id": "command", "permission": "allow", "flows": ["ingress", "egress"],
             "messages": _ALL_MESSAGES, "key_exprs": ["wireclear/**"]},
            {"id": "device_publications", "permission": "deny", "flows": ["ingress"],
             "messages": ["put", "delete"], "key_exprs": list(DEVICE_PUBLICATIONS)},
            {"id": "device_tokens", "permission": "deny", "flows": ["ingress"],
             "messages": ["liveliness_token"], "key_exprs": list(DEVICE_TOKENS)},
            {"id": "read_publications", "permission": "allow", "flows": ["egress"],
             "messages": ["put"], "key_exprs": list(DEVICE_PUBLICATIONS)},
            {"id": "subscribe_publications", "permission": "allow", "flows": ["ingress"],
             "messages": ["declare_subscriber"], "key_exprs": list(DEVICE_PUBLICATIONS)},
            {"id": "read_tokens", "permission": "allow", "flows": ["egress"],
             "messages": ["liveliness_token"], "key_exprs": list(DEVICE_TOKENS)},
            {"id": "subscribe_tokens", "permission": "allow", "flows": ["ingress"],
             "messages": ["declare_liveliness_subscriber", "liveliness_query"],
             "key_exprs": list(DEVICE_TOKENS)},
        ],
        "subjects": [executive, {"id": "authenticated"}],
        "policies": [
            {"rules": ["command", "device_publications", "device_tokens"],
             "subjects": ["executive"]},
            {"rules": ["device_publications", "device_tokens", "read_publications",
                       "subscribe_publications", "read_tokens", "subscribe_tokens"],
             "subjects": ["authenticated"]}],
    }


def listen_settings(guard: Guard, tls: bool) -> dict[str, Any]:
    """zenoh config paths -> values for the device (listening) session."""
    settings: dict[str, Any] = {
        "transport/auth/usrpwd/dictionary_file": str(guard.users_file),
        "access_control": acl(guard, tls),
    }
    if tls:
        if guard.ca_pem is None or guard.cert_pem is None or guard.key_pem is None:
            raise CredentialError("a tls/ endpoint needs the CA, device certificate and key")
        settings["transport/link/tls"] = {
            "root_ca_certificate": str(guard.ca_pem), "listen_certificate": str(guard.cert_pem),
            "listen_private_key": str(guard.key_pem), "enable_mtls": True}
    return settings


def connect_settings(identity: Identity, tls: bool) -> dict[str, Any]:
    """zenoh config paths -> values for the executive (connecting) session."""
    settings: dict[str, Any] = {}
    if identity.user is not None:
        settings["transport/auth/usrpwd/user"] = identity.user
        settings["transport/auth/usrpwd/password"] = identity.password or ""
    if tls:
        link: dict[str, Any] = {}
        if identity.ca_pem is not None:
            link["root_ca_certificate"] = str(identity.ca_pem)
        if identity.cert_pem is not None and identity.key_pem is not None:
            link.update(connect_certificate=str(identity.cert_pem),
                        connect_private_key=str(identity.key_pem), enable_mtls=True)
        settings["transport/link/tls"] = link
    return settings


# --- certificates (openssl CLI) -----------------------------------------------------------------
def ensure_tls(directory: Path, force: bool = False) -> Path:
    """The local CA, the device and the executive certificates under `directory/tls` (the
    directories 0700, the keys 0600; refused if group or others may read them)."""
    t = directory / "tls"
    if (t / "executive.pem").exists() and not force:
        _check_private(directory)
        _check_tls(t)
        return t
    directory.mkdir(mode=0o700, parents=True, exist_ok=True)
    _check_private(directory)
    staging = Path(tempfile.mkdtemp(prefix=".tls-", dir=directory))
    try:
        make_ca(staging, "ca", "wireclear local CA")
        make_cert(staging, "device", DEVICE_CN, staging / "ca")
        make_cert(staging, "executive", EXECUTIVE_CN, staging / "ca")
        if force and t.exists():
            shutil.rmtree(t)
        try:
            staging.rename(t)  # atomic; fails if another process won the race
        except OSError:
            if not (t / "executive.pem").exists():
                raise
    finally:
        if staging.exists():
            shutil.rmtree(staging)
    _check_tls(t)
    return t


def _check_tls(t: Path) -> None:
    """The tls directory and the private keys in it are the owner's alone."""
    _check_private(t)
    for name in ("ca", "device", "executive"):
        if (t / f"{name}.key").exists():
            _check_private(t / f"{name}.key")


def make_ca(directory: Path, name: str, cn: str) -> Path:
    """A self-signed CA `name.pem` / `name.key` (EC P-256, 10 years); returns the stem path."""
    stem = directory / name
    _openssl(["req", "-x509", "-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:P-256", "-nodes",
              "-keyout", f"{stem}.key", "-out", f"{stem}.pem", "-days", "3650",
              "-subj", f"/CN={cn}",
              "-addext", "basicConstraints=critical,CA:TRUE",
              "-addext", "keyUsage=critical,keyCertSign,cRLSign"])
    os.chmod(f"{stem}.key", 0o600)
    return stem


def make_cert(directory: Path, name: str, cn: str, ca_stem: Path) -> Path:
    """`name.pem` / `name.key` with common name `cn`, signed by `ca_stem`.pem/.key; usable as
    server (SAN localhost, 127.0.0.1, ::1) and client certificate."""
    stem = directory / name
    ext = directory / f"{name}.ext"
    ext.write_text("basicConstraints=critical,CA:FALSE\nkeyUsage=critical,digitalSignature\n"
                   "extendedKeyUsage=serverAuth,clientAuth\n"
                   "subjectAltName=DNS:localhost,IP:127.0.0.1,IP:::1\n")
    _openssl(["req", "-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:P-256", "-nodes",
              "-keyout", f"{stem}.key", "-out", f"{stem}.csr", "-subj", f"/CN={cn}"])
    os.chmod(f"{stem}.key", 0o600)
    _openssl(["x509", "-req", "-in", f"{stem}.csr", "-CA", f"{ca_stem}.pem", "-CAkey",
              f"{ca_stem}.key", "-set_serial", str(secrets.randbits(63)), "-out", f"{stem}.pem",
              "-days", str(CERT_DAYS), "-extfile", str(ext)])
    Path(f"{stem}.csr").unlink()
    ext.unlink()
    return stem


def _openssl(args: list[str]) -> None:
    exe = shutil.which("openssl")
    if exe is None:
        raise CredentialError("TLS certificates need the openssl command, which is not on PATH")
    done = subprocess.run([exe, *args], capture_output=True, text=True, check=False)
    if done.returncode != 0:
        raise CredentialError(f"openssl {args[0]} failed: {done.stderr.strip()[-300:]}")


# --- files ---------------------------------------------------------------------------------------
def _check_user(user: str) -> None:
    if not user or len(user) > 64 or not set(user) <= _USER_CHARS:
        raise InputError("user", user, "1-64 characters of A-Z a-z 0-9 - _ .")


def _check_private(path: Path) -> None:
    """Refuse a credential directory or file that group or others may access (like ssh does):
    a directory must be 0700 (or stricter), a file 0600 (or stricter)."""
    mode = path.stat().st_mode & 0o7777
    if mode & PRIVATE_MASK:
        kind, want = ("credential directory", "700") if path.is_dir() else ("credential file",
                                                                            "600")
        raise CredentialError(f"{kind} {path} is open to group or others (mode {mode:04o}); "
                              f"accepted: mode {want} or stricter (owner only); "
                              f"run: chmod {want} {path}")


def _read_private(path: Path) -> str:
    _check_private(path)
    return path.read_text()


def _publish(path: Path, text: str, replace: bool) -> None:
    """Write `text` to `path` with mode 0600 via a temporary file: rename (replace) or link
    (create only; losing a race to another process is fine, its file stands)."""
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        os.fchmod(fd, 0o600)
        with os.fdopen(fd, "w") as f:
            f.write(text)
        if replace:
            os.replace(tmp, path)
        else:
            try:
                os.link(tmp, path)
            except FileExistsError:
                pass
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def _ensure_user_line(users_file: Path, user: str, password: str) -> None:
    """The users file holds `user:password` (an older line for `user` is replaced)."""
    lines = _read_private(users_file).splitlines() if users_file.exists() else []
    wanted = f"{user}:{password}"
    if wanted in lines:
        return
    kept = [line for line in lines if line.split(":", 1)[0] != user]
    _publish(users_file, "\n".join([*kept, wanted]) + "\n", replace=True)
