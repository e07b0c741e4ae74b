"""The package's folder in the user's cache: `$XDG_CACHE_HOME/jsb-npc`, else `~/.cache/jsb-npc` (the compiled
kernel, the solved trims). Never inside the installed package."""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["user_cache_dir", "IN_MEMORY", "cache_note"]

#: a run's meta.json `cache` where the compiled core had no folder (compiled in memory only)
IN_MEMORY = "in memory"


def user_cache_dir() -> Path | None:
    """$XDG_CACHE_HOME/jsb-npc, or ~/.cache/jsb-npc without it (a relative XDG_CACHE_HOME is ignored, as the XDG
    specification says); None without either (no HOME and a user id without a passwd entry, as in a container
    run with --user: '~' stays '~', and a folder named ~ would be made in the current one)."""
    xdg = os.environ.get("XDG_CACHE_HOME", "")
    if os.path.isabs(xdg):
        return Path(xdg) / "jsb-npc"
    home = os.path.expanduser("~")
    return Path(home) / ".cache" / "jsb-npc" if os.path.isabs(home) else None


def cache_note(where: str | Path | None) -> str:
    """What the line saying the core was compiled adds: '(once: cached in FOLDER)', or, for no folder (None or
    IN_MEMORY), that every process compiles it again."""
    if where is None or where == IN_MEMORY:
        return "(in memory only: every process compiles it again)"
    return f"(once: cached in {where})"
