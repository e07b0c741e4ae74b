"""Run metadata: package versions, git revision, timestamp."""

from __future__ import annotations

import datetime as _dt
import functools
import platform
import subprocess
from importlib import metadata
from pathlib import Path

from ..fingerprint import code_fingerprint

__all__ = ["run_metadata", "package_versions", "code_fingerprint"]

_PACKAGES = ("jsb-npc", "jsbsim", "numpy", "scipy", "pandas", "matplotlib")


def package_versions() -> dict[str, str]:
    """Installed versions of this package and its dependencies (read once per process: 24 ms a time)."""
    return dict(_versions())


@functools.lru_cache(maxsize=1)
def _versions() -> tuple[tuple[str, str], ...]:
    versions = {"python": platform.python_version()}
    for name in _PACKAGES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = "not installed"
    return tuple(versions.items())


@functools.lru_cache(maxsize=1)
def _git_revision() -> str | None:
    """The checkout's HEAD (once per process), None outside a checkout."""
    here = Path(__file__).resolve().parent
    try:
        out = subprocess.run(["git", "rev-parse", "HEAD"], cwd=here, capture_output=True, text=True, timeout=5)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() or None if out.returncode == 0 else None


def run_metadata() -> dict:
    """Versions, git revision (None outside a checkout) and UTC timestamp."""
    return {
        "versions": package_versions(),
        "git_revision": _git_revision(),
        "code_fingerprint": code_fingerprint(),
        "timestamp_utc": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
    }
