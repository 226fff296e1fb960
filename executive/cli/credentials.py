"""`wireclear credentials`: create the local credential, extra users and the TLS certificates.

    wireclear credentials init [--tls] [--dir DIR] [--force-tls]
    wireclear credentials add-user NAME [--dir DIR]
    wireclear credentials show [--dir DIR]

The default directory is $WIRECLEAR_CREDENTIALS or ~/.config/wireclear. Nothing here is needed
for the demo: the launcher creates the credential on first use. docs/security.md.
"""

from __future__ import annotations

from pathlib import Path

import click

from devices.security import credentials as security

_DIR = click.option("--dir", "directory", type=click.Path(file_okay=False, path_type=Path),
                    default=None, help="Credential directory [default: $WIRECLEAR_CREDENTIALS "
                                       "or ~/.config/wireclear].")


@click.group("credentials")
def credentials() -> None:
    """Create local credentials and TLS certificates for the rig's Zenoh sessions."""


@credentials.command("init")
@_DIR
@click.option("--tls", is_flag=True, help="Also create a local CA and the device and executive "
                                          "certificates (mutual TLS on tls/ endpoints).")
@click.option("--force-tls", is_flag=True, help="Replace existing certificates (a new CA).")
def init(directory: Path | None, tls: bool, force_tls: bool) -> None:
    """Create (or keep) the executive's user/password and the users file; with --tls, certs."""
    creds = security.local(directory)
    click.echo(f"credential  {creds.directory / 'executive.json'} (user {creds.user}, mode 600)")
    click.echo(f"users file  {creds.users_file}")
    if tls or force_tls:
        t = security.ensure_tls(creds.directory, force=force_tls)
        for name in ("ca", "device", "executive"):
            click.echo(f"tls {name:<9} {t / (name + '.pem')}")
        click.echo("use a tls/ endpoint, e.g. wireclear sim --endpoint tls/127.0.0.1:7447")


@credentials.command("add-user")
@_DIR
@click.argument("name")
def add_user(directory: Path | None, name: str) -> None:
    """Add a user who may connect and read state, but not command (the ACL); prints the
    password once. Restart the device process to load it."""
    creds = security.local(directory)
    password = security.add_user(creds.directory, name)
    click.echo(f"{name}:{password}")


@credentials.command("show")
@_DIR
def show(directory: Path | None) -> None:
    """Paths and users (never passwords)."""
    creds = security.local(directory)
    users = [line.split(":", 1)[0] for line in creds.users_file.read_text().splitlines() if line]
    click.echo(f"directory   {creds.directory}")
    click.echo(f"executive   {creds.user}")
    click.echo(f"users       {', '.join(users)}")
    tls = creds.tls_dir / "executive.pem"
    click.echo(f"tls         {creds.tls_dir if tls.exists() else 'none (init --tls)'}")
