"""The run folder, written atomically by `save_run` (`runs.reading.load_run` reads it back into a RunResult).

    <name>-<model>/history.csv    one row per controller step, exported units (degrees)
                   metrics.json   runs.metrics.run_metrics
                   scenario.toml  the resolved scenario (reruns bit for bit)
                   meta.json      versions, git revision, timestamp; output names, control limits
                   history.png    the paper's Fig. 2 panels

Replacing a folder is one atomic step and keeps any file a user added to it.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import pandas as pd

from ..atomic import atomic_directory, write_utf8
from ..json_io import dumps_json
from ..toml_io import dumps_toml
from .columns import FLOWN_KEYS
from .meta import run_metadata
from .output import (HISTORY_FILE, HISTORY_FILES, RUN_FILES, RunFolderError, check_history_options, run_directory_name,
                     run_folder_name)

if TYPE_CHECKING:
    from .result import RunResult

__all__ = ["save_run", "thinned", "write_history_csv"]

def thinned(frame: pd.DataFrame, every: int) -> pd.DataFrame:
    """Every `every`-th row from the first, and the last row (so the history still ends where the run ended)."""
    if every <= 1 or len(frame) <= 1:
        return frame
    rows = list(range(0, len(frame), every))
    if rows[-1] != len(frame) - 1:
        rows.append(len(frame) - 1)
    return frame.iloc[rows]


def write_history_csv(frame: pd.DataFrame, path: Path) -> None:
    """`frame` as CSV, without its index, as pandas writes it, in a third of pandas' time (pyarrow): each double as
    the shortest decimal that reads back as the same double, a whole number with its point (0.0, so that any reader
    takes the column as floats), NaN as an empty field; the header is the plain names (they have no commas or
    quotes)."""
    import pyarrow as pa
    from pyarrow import compute, csv

    columns = []
    for name in frame.columns:
        text = compute.cast(pa.array(frame[name].to_numpy(), from_pandas=True), pa.string())  # NaN -> null
        whole = compute.invert(compute.match_substring_regex(text, "[.eEn]"))  # no point, exponent or inf
        columns.append(compute.if_else(whole, compute.binary_join_element_wise(text, ".0", ""), text))
    with open(path, "wb") as out:
        out.write((",".join(frame.columns) + "\n").encode())
        csv.write_csv(pa.table(columns, names=list(frame.columns)), out,
                      csv.WriteOptions(include_header=False, quoting_style="none"))


def save_run(result: RunResult, out_dir: str | Path, figure: bool = True, folder: str | None = None,
             history_every: int = 1, history_format: str = "csv") -> Path:
    """Write `out_dir/<folder>/` atomically (default `<name>-<model>`; a folder name, not a path); returns its path.
    The history keeps every `history_every`-th row (default: all) as csv or parquet; the metrics and the figure use
    every row. A run read from a folder that kept every N-th row is saved as every (N x history_every)-th, with the
    metrics of its every row."""
    check_history_options(history_every, history_format)
    if folder is None:
        folder = (run_folder_name(out_dir, result.scenario) if result.scenario
                  else run_directory_name(result.name, result.plant_model))
    elif not folder or folder in (".", "..") or "/" in folder or "\\" in folder:
        raise RunFolderError(f"folder {folder[:200]!r}: a folder name inside out_dir, not a path")
    if Path(out_dir).exists() and not Path(out_dir).is_dir():
        raise RunFolderError(f"{str(out_dir)[:200]!r} is a file, not a folder to save the run in")
    target = Path(out_dir) / folder
    history = thinned(result.to_pandas(), history_every)
    # a run read from a thinned folder: its rows are every N-th of the run's, its metrics all rows'
    source = result.meta if result.saved_metrics is not None else {}
    every = history_every * int(source.get("history_every", 1))
    logged = int(source.get("logged_rows", result.data.shape[0]))
    meta = {**run_metadata(), "outputs": list(result.output_names), "plant_model": result.plant_model,
            "name": result.name,
            "control_limits_rad": [list(b) for b in result.control_limits] if result.control_limits else None,
            "history_file": HISTORY_FILES[history_format], "history_every": every,
            "history_rows": len(history), "logged_rows": logged,
            **{key: result.meta[key] for key in FLOWN_KEYS if key in result.meta}}
    with atomic_directory(target, owned=RUN_FILES) as tmp:
        if history_format == "parquet":
            history.to_parquet(tmp / HISTORY_FILES["parquet"], index=False)
        else:
            write_history_csv(history, tmp / HISTORY_FILE)
        write_utf8(tmp / "metrics.json", dumps_json(result.metrics, indent=2) + "\n")
        write_utf8(tmp / "scenario.toml", dumps_toml(result.scenario, header=f"Resolved scenario of run {result.name}"))
        write_utf8(tmp / "meta.json", dumps_json(meta, indent=2) + "\n")
        undrawn = figure and _drawn(result, tmp / "history.png")
    if undrawn:
        raise RunFolderError(f"{target}: history.png not drawn ({undrawn}); the run's other files are written")
    return target


def _drawn(result: RunResult, path: Path) -> str:
    """Draw `result`'s figure into `path`: '' once drawn, else why not (a figure never costs a run its files)."""
    try:
        result.plot(path)
    except Exception as exc:  # noqa: BLE001 - whatever matplotlib meets (a font, a user's setting, a bug)
        return f"{type(exc).__name__}: {' '.join(str(exc).split())[:200]}"
    return ""
