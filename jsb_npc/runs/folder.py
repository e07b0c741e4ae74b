"""The run folder: written atomically by `save_run`, read back by `load_run` into the same RunResult.

    <name>-<model>/history.csv    one row per logged step, exported units (degrees); or every N-th row
                                  (`history_every`), or history.parquet (`history_format = "parquet"`)
                   metrics.json   runs.metrics.run_metrics, always from the full-rate history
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

__all__ = ["RunFolderError", "run_directory_name", "save_run", "load_run", "HISTORY_FILE", "HISTORY_FILES",
           "HISTORY_FORMATS", "COMPACT_HISTORY_EVERY", "check_history_options", "thinned"]

HISTORY_FILE = "history.csv"
#: the history's file per format; `jsb-npc run` writes csv unless told otherwise
HISTORY_FILES = {"csv": HISTORY_FILE, "parquet": "history.parquet"}
HISTORY_FORMATS = tuple(HISTORY_FILES)
#: what `jsb-npc reproduce` keeps by default: every 10th row of the 1-kHz histories (100 Hz), as CSV
COMPACT_HISTORY_EVERY = 10


class RunFolderError(UserError):
    """A path that is not a readable run folder."""


def run_directory_name(name: str, plant_model: str) -> str:
    """`<name>-<model>`, the folder a run writes to."""
    return f"{name}-{plant_model}"


def check_history_options(every: int = 1, fmt: str = "csv") -> None:
    """RunFolderError unless `every` is a whole number >= 1 and `fmt` a history format whose package is installed."""
    if isinstance(every, bool) or not isinstance(every, int) or not 1 <= every <= 1_000_000:
        raise RunFolderError(f"--history-every {every!r}: expected a whole number of rows, 1 or more (1 keeps every row)")
    if fmt not in HISTORY_FILES:
        raise RunFolderError(f"--history-format {fmt!r}: allowed {', '.join(HISTORY_FORMATS)}")
    if fmt == "parquet":
        from .export import require_format

        require_format("parquet")


def thinned(frame: pd.DataFrame, every: int) -> pd.DataFrame:
    """Every `every`-th row from the first, and the last row (so the history still ends where the run ended)."""
    if every <= 1 or len(frame) <= 1:
        return frame
    rows = list(range(0, len(frame), every))
    if rows[-1] != len(frame) - 1:
        rows.append(len(frame) - 1)
    return frame.iloc[rows]


def save_run(result: RunResult, out_dir: str | Path, figure: bool = True, history_every: int = 1,
             history_format: str = "csv") -> Path:
    """Write `out_dir/<name>-<model>/` atomically; returns its path. The history keeps every
    `history_every`-th row (default: all) as csv or parquet; the metrics and the figure use every row."""
    check_history_options(history_every, history_format)
    target = Path(out_dir) / run_directory_name(result.name, result.plant_model)
    history = thinned(result.to_pandas(), history_every)
    meta = {**run_metadata(), "outputs": list(result.output_names), "plant_model": result.plant_model,
            "name": result.name,
            "control_limits_rad": [list(b) for b in result.control_limits] if result.control_limits else None,
            "history_file": HISTORY_FILES[history_format], "history_every": history_every,
            "history_rows": len(history), "logged_rows": int(result.data.shape[0])}
    with atomic_directory(target) as tmp:
        if history_format == "parquet":
            history.to_parquet(tmp / HISTORY_FILES["parquet"], index=False)
        else:
            history.to_csv(tmp / HISTORY_FILE, index=False)
        (tmp / "metrics.json").write_text(json.dumps(result.metrics, indent=2) + "\n")
        (tmp / "scenario.toml").write_text(dumps_toml(result.scenario, header=f"Resolved scenario of run {result.name}"))
        (tmp / "meta.json").write_text(json.dumps(meta, indent=2) + "\n")
        if figure:
            result.plot(tmp / "history.png")
    return target


def _history_file(path: Path) -> Path | None:
    for name in HISTORY_FILES.values():
        if (path / name).is_file():
            return path / name
    return None


def _nearby_runs(parent: Path) -> str:
    runs = sorted({p.parent.name for name in HISTORY_FILES.values() for p in parent.glob(f"*/{name}")
                   if not p.parent.name.startswith(".")})
    return ", ".join(runs) if runs else "none"


def load_run(path: str | Path) -> RunResult:
    """Read a run folder back; RunFolderError (naming what exists nearby) if it is not one."""
    path = Path(path)
    history = _history_file(path)
    if history is None:
        parent = path.parent
        if not parent.is_dir():
            raise RunFolderError(f"{str(path)!r} is not a run folder: {str(parent)!r} does not exist")
        raise RunFolderError(f"{str(path)!r} is not a run folder (no {' or '.join(HISTORY_FILES.values())}); run folders in "
                             f"{str(parent)!r}: {_nearby_runs(parent)}")
    frame = pd.read_parquet(history) if history.suffix == ".parquet" else pd.read_csv(history)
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
        # a thinned history cannot give the full-rate metrics again: keep the ones saved from every row
        saved_metrics=metrics if meta.get("history_every", 1) > 1 and metrics else None,
    )
