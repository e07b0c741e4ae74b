"""Results kept on disk across processes (`$XDG_CACHE_HOME/jsb-npc/<kind>/`, one JSON file per entry, written
atomically), keyed by everything the result depends on and the package's code fingerprint: a result is computed once
per machine, and a changed key or code computes it again. Floats are stored by repr: the same bits read back. Each
entry carries the sha256 of its key and value: an entry that does not match (edited, damaged, another key's) is
computed again and replaced, never used."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any, Callable, TypeVar

from .atomic import write_text_atomic
from .fingerprint import code_fingerprint
from .user_cache import user_cache_dir

__all__ = ["cache_folder", "cached_on_disk"]

T = TypeVar("T")


def cache_folder(kind: str) -> Path | None:
    """Where results of `kind` are kept across processes (None: nowhere, each process computes them)."""
    root = user_cache_dir()
    return root / kind if root else None


def cached_on_disk(kind: str, key: tuple, compute: Callable[[], T], dump: Callable[[T], Any],
                   load: Callable[[Any], T]) -> T:
    """The result of `kind` stored for `key` (rebuilt by `load` from what `dump` gave), else `compute()`, stored."""
    folder = cache_folder(kind)
    if folder is None:
        return compute()
    digest = hashlib.sha256(repr((key, code_fingerprint())).encode()).hexdigest()
    path = folder / f"{digest[:24]}.json"
    try:
        if path.stat().st_size < 2**20:
            entry = json.loads(path.read_text(encoding="utf-8", errors="surrogateescape"))
            if entry["sha256"] == _checksum(digest, entry["value"]):
                return load(entry["value"])
    except (OSError, ValueError, TypeError, KeyError, AttributeError, RecursionError):
        pass  # not computed yet on this machine, or unreadable (deeply nested JSON too): compute it
    value = compute()
    data = dump(value)
    try:
        write_text_atomic(path, json.dumps({"value": data, "sha256": _checksum(digest, data)}))
    except (OSError, ValueError, TypeError):
        pass  # a read-only cache (or a value JSON cannot hold): compute again next time
    return value


def _checksum(digest: str, value) -> str:
    return hashlib.sha256((digest + json.dumps(value, sort_keys=True)).encode()).hexdigest()
