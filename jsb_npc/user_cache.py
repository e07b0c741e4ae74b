"""The package's folder in the user's cache: `$XDG_CACHE_HOME/jsb-npc`, else `~/.cache/jsb-npc` (the compiled
kernel, the solved trims). Never inside the installed package."""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["user_cache_dir"]


def user_cache_dir() -> Path:
    """$XDG_CACHE_HOME/jsb-npc, or ~/.cache/jsb-npc without it."""
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "jsb-npc"
