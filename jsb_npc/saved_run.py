"""A run folder written by `jsb-npc run` or `reproduce`, read back without re-simulating."""

from __future__ import annotations

import json
import tomllib
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from .units import unit_of

__all__ = ["SavedRun", "RunFolderError", "load_saved_run"]


class RunFolderError(ValueError):
    """A path that is not a readable run folder."""


@dataclass(frozen=True)
class SavedRun:
    """History (exported units), resolved scenario, metrics and metadata of one run folder."""

    path: Path
    history: pd.DataFrame
    scenario: dict
    metrics: dict
    meta: dict

    @property
    def name(self) -> str:
        return self.scenario.get("name", self.path.name)

    @property
    def plant_model(self) -> str:
        return self.scenario.get("plant", {}).get("model", "?")

    @property
    def label(self) -> str:
        """Legend text: name [plant]."""
        return f"{self.name} [{self.plant_model}]"

    @property
    def outputs(self) -> list[str]:
        return list(self.scenario.get("outputs", []))

    def units(self) -> dict[str, str]:
        """Unit of every history column."""
        return {c: unit_of(c) for c in self.history.columns}


def load_saved_run(path: str | Path) -> SavedRun:
    """Read a run folder; RunFolderError (naming what exists nearby) if it is not one."""
    path = Path(path)
    if not (path / "history.csv").is_file():
        parent = path.parent
        if not parent.is_dir():
            raise RunFolderError(f"{str(path)!r} is not a run folder: {str(parent)!r} does not exist")
        runs = sorted(p.parent.name for p in parent.glob("*/history.csv"))
        raise RunFolderError(f"{str(path)!r} is not a run folder (no history.csv); run folders in "
                             f"{str(parent)!r}: {', '.join(runs) if runs else 'none'}")
    history = pd.read_csv(path / "history.csv")

    def read(name: str, parse) -> dict:
        file = path / name
        return parse(file) if file.is_file() else {}

    scenario = read("scenario.toml", lambda f: tomllib.loads(f.read_text()))
    metrics = read("metrics.json", lambda f: json.loads(f.read_text()))
    meta = read("meta.json", lambda f: json.loads(f.read_text()))
    return SavedRun(path=path, history=history, scenario=scenario, metrics=metrics, meta=meta)
