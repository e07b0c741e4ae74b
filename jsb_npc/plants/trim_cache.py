"""Solved trims kept on disk across processes (`$XDG_CACHE_HOME/jsb-npc/trim/`, `disk_cache`), keyed by everything
the trim depends on and the package's code fingerprint: a trim is solved once per machine, and a changed aircraft or
code solves it again; an entry that does not match its checksum is solved again and replaced, never used."""

from __future__ import annotations

from dataclasses import asdict
from pathlib import Path
from typing import Callable, TypeVar

from ..disk_cache import cache_folder
from ..disk_cache import cached_on_disk as _cached

__all__ = ["trim_cache_dir", "cached_on_disk"]

T = TypeVar("T")


def trim_cache_dir() -> Path | None:
    """Where solved trims are kept across processes (None: nowhere, each process solves them)."""
    return cache_folder("trim")


def cached_on_disk(key: tuple, solve: Callable[[], T], load: Callable[[dict], T]) -> T:
    """The trim stored for `key` (a dataclass rebuilt by `load` from its dict), else `solve()`, stored."""
    return _cached("trim", key, solve, asdict, load)
