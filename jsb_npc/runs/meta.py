"""Run metadata: package versions, git revision, timestamp."""

from __future__ import annotations

import datetime as _dt
import hashlib
import platform
import subprocess
from functools import cache
from importlib import metadata
from pathlib import Path

__all__ = ["run_metadata", "package_versions", "code_fingerprint"]

_PACKAGES = ("jsb-npc", "jsbsim", "numpy", "scipy", "pandas", "matplotlib")


def package_versions() -> dict[str, str]:
    """Installed versions of this package and its dependencies."""
    versions = {"python": platform.python_version()}
    for name in _PACKAGES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = "not installed"
    return versions


def _git_revision() -> str | None:
    here = Path(__file__).resolve().parent
    try:
        out = subprocess.run(["git", "rev-parse", "HEAD"], cwd=here, capture_output=True, text=True, timeout=5)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() or None if out.returncode == 0 else None


@cache
def code_fingerprint() -> str:
    """sha256 of the package's Python sources and data files (what a stored result depends on), 16 hex digits."""
    root = Path(__file__).resolve().parent.parent
    digest = hashlib.sha256()
    for path in sorted(root.rglob("*")):
        if path.suffix in (".py", ".toml", ".xml") and "__pycache__" not in path.parts:
            digest.update(str(path.relative_to(root)).encode())
            digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def run_metadata() -> dict:
    """Versions, git revision (None outside a checkout) and UTC timestamp."""
    return {
        "versions": package_versions(),
        "git_revision": _git_revision(),
        "code_fingerprint": code_fingerprint(),
        "timestamp_utc": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
    }
