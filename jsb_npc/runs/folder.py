"""The run folder: written atomically by `save_run`, read back by `load_run` into the same RunResult.

    <name>-<model>/history.csv    one row per controller step, exported units (degrees)
                   metrics.json   runs.metrics.run_metrics
                   scenario.toml  the resolved scenario (reruns bit for bit)
                   meta.json      versions, git revision, timestamp; output names, control limits
                   history.png    the paper's Fig. 2 panels
"""

from __future__ import annotations

import json
import math
import tomllib
from pathlib import Path

import numpy as np
import pandas as pd

from ..atomic import atomic_directory
from ..errors import UserError
from ..toml_io import dumps_toml
from ..units import export_factor, internal_name
from .meta import run_metadata
from .result import RunResult, history_columns

__all__ = ["RunFolderError", "run_directory_name", "save_run", "load_run", "HISTORY_FILE"]

HISTORY_FILE = "history.csv"


class RunFolderError(UserError):
    """A path that is not a readable run folder."""


def run_directory_name(name: str, plant_model: str) -> str:
    """`<name>-<model>`, the folder a run writes to."""
    return f"{name}-{plant_model}"


def save_run(result: RunResult, out_dir: str | Path, figure: bool = True) -> Path:
    """Write `out_dir/<name>-<model>/` atomically; returns its path."""
    target = Path(out_dir) / run_directory_name(result.name, result.plant_model)
    meta = {**run_metadata(), "outputs": list(result.output_names), "plant_model": result.plant_model,
            "name": result.name,
            "control_limits_rad": [list(b) for b in result.control_limits] if result.control_limits else None}
    with atomic_directory(target) as tmp:
        result.to_pandas().to_csv(tmp / HISTORY_FILE, index=False)
        (tmp / "metrics.json").write_text(json.dumps(result.metrics, indent=2) + "\n")
        (tmp / "scenario.toml").write_text(dumps_toml(result.scenario, header=f"Resolved scenario of run {result.name}"))
        (tmp / "meta.json").write_text(json.dumps(meta, indent=2) + "\n")
        if figure:
            result.plot(tmp / "history.png")
    return target


def _nearby_runs(parent: Path) -> str:
    runs = sorted(p.parent.name for p in parent.glob(f"*/{HISTORY_FILE}") if not p.parent.name.startswith("."))
    return ", ".join(runs) if runs else "none"


def load_run(path: str | Path) -> RunResult:
    """Read a run folder back; RunFolderError (naming what exists nearby) if it is not one."""
    path = Path(path)
    if not (path / HISTORY_FILE).is_file():
        parent = path.parent
        if not parent.is_dir():
            raise RunFolderError(f"{str(path)!r} is not a run folder: {str(parent)!r} does not exist")
        raise RunFolderError(f"{str(path)!r} is not a run folder (no {HISTORY_FILE}); run folders in "
                             f"{str(parent)!r}: {_nearby_runs(parent)}")
    frame = pd.read_csv(path / HISTORY_FILE)
    scenario = tomllib.loads((path / "scenario.toml").read_text()) if (path / "scenario.toml").is_file() else {}
    meta = json.loads((path / "meta.json").read_text()) if (path / "meta.json").is_file() else {}
    metrics = json.loads((path / "metrics.json").read_text()) if (path / "metrics.json").is_file() else {}
    outputs = tuple(meta.get("outputs") or scenario.get("outputs", ()))
    by_name = {internal_name(c): c for c in frame.columns}
    logged = history_columns(outputs)
    columns = tuple(c for c in logged if c in by_name) + tuple(c for c in by_name if c not in logged)
    data = np.column_stack([frame[by_name[c]].to_numpy(dtype=float) / export_factor(c) for c in columns])
    limits = meta.get("control_limits_rad")
    return RunResult(
        columns=columns,
        data=data,
        output_names=outputs,
        plant_model=meta.get("plant_model") or scenario.get("plant", {}).get("model", "?"),
        status=metrics.get("status", "unknown"),
        detail=metrics.get("detail", ""),
        wall_s=metrics.get("wall_s", math.nan),
        name=meta.get("name") or scenario.get("name", path.name),
        scenario=scenario,
        control_limits=tuple(tuple(b) for b in limits) if limits else None,
        meta=meta,
        source=path,
    )
