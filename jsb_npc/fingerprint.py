"""A fingerprint of the installed code: what a stored result (a trim, a study's run) depends on."""

from __future__ import annotations

import hashlib
from functools import cache
from pathlib import Path

from .package_data import aircraft_models_root

__all__ = ["code_fingerprint"]


@cache
def code_fingerprint() -> str:
    """sha256 of the package's Python sources and its aircraft data (what a stored result depends on), 16 hex
    digits. The aircraft data are read where importlib finds them (inside the wheel, or the checkout's
    aircraft_models/ in an editable install or a checkout)."""
    digest = hashlib.sha256()
    roots = [Path(__file__).resolve().parent]
    data = aircraft_models_root()
    if isinstance(data, Path) and data.resolve() not in [r / "aircraft_models" for r in roots]:
        roots.append(data.resolve())
    for root in roots:
        for path in sorted(root.rglob("*")):
            if path.suffix in (".py", ".toml", ".xml") and "__pycache__" not in path.parts:
                digest.update(str(path.relative_to(root)).encode())
                digest.update(path.read_bytes())
    return digest.hexdigest()[:16]
