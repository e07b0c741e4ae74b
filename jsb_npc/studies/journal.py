"""A study's journal: one JSON line per finished run, appended and synced as each run completes, so that a
killed study loses at most the runs in flight and a rerun resumes by skipping what is already done.

A run's key is a hash of its resolved scenario and of the code that flew it (`runs.meta.code_fingerprint`):
a changed scenario or a changed package flies again. A last line cut short by a kill is ignored.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path
from typing import Any, Mapping

from ..fingerprint import code_fingerprint
from ..toml_io import dumps_toml

__all__ = ["Journal", "run_key"]


def run_key(scenario: Mapping[str, Any]) -> str:
    """Stable id of a run: sha256 of its resolved scenario (TOML) and of the code, 16 hex digits."""
    text = dumps_toml(dict(scenario)) + code_fingerprint()
    return hashlib.sha256(text.encode()).hexdigest()[:16]


class Journal:
    """Finished runs of a study, by key, in a JSON-lines file."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.done: dict[str, dict] = {}
        if self.path.is_file():
            for line in self.path.read_text(errors="replace").splitlines():
                try:
                    entry = json.loads(line)
                    self.done[str(entry["key"])] = dict(entry["row"])
                except (ValueError, KeyError, TypeError):
                    continue  # a line cut short by a kill, or not ours

    def record(self, key: str, row: Mapping[str, Any]) -> None:
        """Append one finished run and sync it to disk."""
        self.path.parent.mkdir(parents=True, exist_ok=True)
        with open(self.path, "a", encoding="utf-8") as handle:
            handle.write(json.dumps({"key": key, "row": dict(row)}, allow_nan=True) + "\n")
            handle.flush()
            os.fsync(handle.fileno())
        self.done[key] = dict(row)
