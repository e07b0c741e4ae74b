"""Solved trims kept on disk across processes (`$XDG_CACHE_HOME/jsb-npc/trim/`, one JSON file per trim, written
atomically), keyed by everything the trim depends on and the package's code fingerprint: a trim is solved once per
machine, and a changed aircraft or code solves it again. Floats are stored by repr: the same bits read back. Each
entry carries the sha256 of its key and value: an entry that does not match (edited, damaged, another key's) is
solved again and replaced, never used."""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict
from pathlib import Path
from typing import Callable, TypeVar

from ..atomic import write_text_atomic
from ..fingerprint import code_fingerprint
from ..user_cache import user_cache_dir

__all__ = ["trim_cache_dir", "cached_on_disk"]

T = TypeVar("T")


def trim_cache_dir() -> Path | None:
    """Where solved trims are kept across processes (None: nowhere, each process solves them)."""
    root = user_cache_dir()
    return root / "trim" if root else None


def cached_on_disk(key: tuple, solve: Callable[[], T], load: Callable[[dict], T]) -> T:
    """The trim stored for `key` (a dataclass rebuilt by `load` from its dict), else `solve()`, stored."""
    folder = trim_cache_dir()
    if folder is None:
        return solve()
    digest = hashlib.sha256(repr((key, code_fingerprint())).encode()).hexdigest()
    path = folder / f"{digest[:24]}.json"
    try:
        if path.stat().st_size < 2**20:
            entry = json.loads(path.read_text(encoding="utf-8", errors="surrogateescape"))
            if entry["sha256"] == _checksum(digest, entry["value"]):
                return load(entry["value"])
    except (OSError, ValueError, TypeError, KeyError, AttributeError):
        pass  # not solved yet on this machine, or unreadable: solve it
    value = solve()
    data = asdict(value)
    try:
        write_text_atomic(path, json.dumps({"value": data, "sha256": _checksum(digest, data)}))
    except (OSError, ValueError):
        pass  # a read-only cache (or a value JSON cannot hold): solve again next time
    return value


def _checksum(digest: str, value) -> str:
    return hashlib.sha256((digest + json.dumps(value, sort_keys=True)).encode()).hexdigest()
