"""Which code an evaluation ran: every trial records it, and `--snapshot` runs every trial from a
`git archive` of HEAD, so edits to the working tree during a long run cannot leak into it.

Trials are fresh `python -m` processes, and `python -m` puts the working directory first on
sys.path: a trial runs the code of the directory it is started in (with an editable install,
the checkout's working tree, as it is when the trial starts). A run measured "at a commit"
while the tree was edited would otherwise be a mix, with nothing to show for it.
"""

from __future__ import annotations

import io
import pathlib
import subprocess
import tarfile
from typing import Any

from models.errors import WireclearError

COMMIT_FILE = "CODE_COMMIT"  # written into a snapshot: the commit it was archived from
PACKAGE_ROOT = pathlib.Path(__file__).resolve().parents[2]


class SnapshotError(WireclearError):
    """The code could not be snapshotted (not a git checkout, or git failed)."""


def _git(root: pathlib.Path, *args: str) -> str | None:
    try:
        out = subprocess.run(["git", "-C", str(root), *args], capture_output=True, text=True,
                             timeout=30, check=False)
    except (OSError, subprocess.TimeoutExpired):
        return None
    return out.stdout.strip() if out.returncode == 0 else None


def code_identity(root: pathlib.Path = PACKAGE_ROOT) -> dict[str, Any]:
    """{"root", "commit", "dirty", "snapshot"} of the code under `root`: a snapshot's commit
    from its COMMIT_FILE, a checkout's HEAD and whether tracked files differ from it; commit
    None when neither is known."""
    marker = root / COMMIT_FILE
    if marker.is_file():
        return {"root": str(root), "commit": marker.read_text().strip(), "dirty": False,
                "snapshot": True}
    if (root / ".git").exists():
        head = _git(root, "rev-parse", "HEAD")
        status = _git(root, "status", "--porcelain", "--untracked-files=no")
        return {"root": str(root), "commit": head,
                "dirty": None if status is None else bool(status), "snapshot": False}
    return {"root": str(root), "commit": None, "dirty": None, "snapshot": False}


def snapshot_head(dest_parent: pathlib.Path, repo: pathlib.Path = PACKAGE_ROOT
                  ) -> pathlib.Path:
    """`git archive HEAD` of `repo` extracted into dest_parent/<commit> (reused if there), with
    COMMIT_FILE. Uncommitted changes are not in it, by design."""
    head = _git(repo, "rev-parse", "HEAD")
    if head is None:
        raise SnapshotError(f"--snapshot needs a git checkout; {repo} is not one (or git "
                            "failed)")
    dest = dest_parent / head[:12]
    if (dest / COMMIT_FILE).is_file():
        return dest
    try:
        data = subprocess.run(["git", "-C", str(repo), "archive", "--format=tar", head],
                              capture_output=True, timeout=120, check=True).stdout
    except (OSError, subprocess.SubprocessError) as exc:
        raise SnapshotError(f"git archive of {head[:12]} failed: {exc}") from exc
    tmp = dest.with_name(dest.name + ".partial")
    tmp.mkdir(parents=True, exist_ok=True)
    with tarfile.open(fileobj=io.BytesIO(data)) as tar:
        tar.extractall(tmp, filter="data")
    (tmp / COMMIT_FILE).write_text(head + "\n")
    tmp.rename(dest)
    return dest


def mixed_code(identities: list[dict[str, Any]]) -> bool:
    """Did the trials run different code (distinct commits, or any from a dirty tree)?"""
    commits = {c.get("commit") for c in identities}
    return len(commits) > 1 or any(c.get("dirty") for c in identities)
