"""The run folder: written atomically by `save_run`, read back by `load_run` into the same RunResult.

    <name>-<model>/history.csv    one row per controller step, exported units (degrees)
                   metrics.json   runs.metrics.run_metrics
                   scenario.toml  the resolved scenario (reruns bit for bit)
                   meta.json      versions, git revision, timestamp; output names, control limits
                   history.png    the paper's Fig. 2 panels

Replacing a folder is one atomic step and keeps any file a user added to it. A damaged folder (empty,
truncated or ragged history, unreadable JSON or TOML, missing columns) is a RunFolderError naming the file
and what is wrong.
"""

from __future__ import annotations

import json
import math
import tomllib
from pathlib import Path

import numpy as np
import pandas as pd

from ..atomic import atomic_directory, is_temporary
from ..errors import UserError
from ..toml_io import dumps_toml
from ..units import export_factor, internal_name
from .meta import run_metadata
from .result import RunResult, history_columns

__all__ = ["RunFolderError", "run_directory_name", "save_run", "load_run", "HISTORY_FILE", "HISTORY_FILES",
           "HISTORY_FORMATS", "COMPACT_HISTORY_EVERY", "check_history_options", "thinned", "RUN_FILES",
           "check_output_dir"]

HISTORY_FILE = "history.csv"
#: the history's file per format; `jsb-npc run` writes csv unless told otherwise
HISTORY_FILES = {"csv": HISTORY_FILE, "parquet": "history.parquet"}
HISTORY_FORMATS = tuple(HISTORY_FILES)
#: what `jsb-npc reproduce` keeps by default: every 10th row of the 1-kHz histories (100 Hz), as CSV
COMPACT_HISTORY_EVERY = 10
#: what a run writes; anything else in a run folder is the user's and is kept when the run is redone
RUN_FILES = (*HISTORY_FILES.values(), "metrics.json", "scenario.toml", "meta.json", "history.png")


class RunFolderError(UserError):
    """A path that is not a readable run folder, or an output folder that cannot be written."""


def run_directory_name(name: str, plant_model: str) -> str:
    """`<name>-<model>`, the folder a run writes to."""
    return f"{name}-{plant_model}"


def check_output_dir(path: str | Path, what: str = "--out") -> Path:
    """Create `path` if needed and prove it is a writable directory (before any run); RunFolderError otherwise."""
    path = Path(path)
    shown = str(path)[:200]
    try:
        path.mkdir(parents=True, exist_ok=True)
        probe = path / f".jsb-npc-probe.{id(path)}.tmp"
        probe.write_bytes(b"")
        probe.unlink()
    except FileExistsError:
        raise RunFolderError(f"{what} {shown!r} is a file, not a folder") from None
    except OSError as exc:
        raise RunFolderError(f"{what} {shown!r} cannot be written: {exc.strerror or exc}") from None
    return path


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
    """Write `out_dir/<folder>/` atomically (default `<name>-<model>`); returns its path. The history keeps every
    `history_every`-th row (default: all) as csv or parquet; the metrics and the figure use every row."""
    check_history_options(history_every, history_format)
    target = Path(out_dir) / (folder or run_directory_name(result.name, result.plant_model))
    history = thinned(result.to_pandas(), history_every)
    meta = {**run_metadata(), "outputs": list(result.output_names), "plant_model": result.plant_model,
            "name": result.name,
            "control_limits_rad": [list(b) for b in result.control_limits] if result.control_limits else None,
            "history_file": HISTORY_FILES[history_format], "history_every": history_every,
            "history_rows": len(history), "logged_rows": int(result.data.shape[0])}
    with atomic_directory(target, owned=RUN_FILES) as tmp:
        if history_format == "parquet":
            history.to_parquet(tmp / HISTORY_FILES["parquet"], index=False)
        else:
            write_history_csv(history, tmp / HISTORY_FILE)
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
                   if not is_temporary(p.parent.name)})
    return ", ".join(runs[:20]) + (", ..." if len(runs) > 20 else "") if runs else "none"


def _read_json(path: Path) -> dict:
    try:
        data = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, ValueError, RecursionError) as exc:
        raise RunFolderError(f"{path}: not readable JSON ({type(exc).__name__})") from None
    if not isinstance(data, dict):
        raise RunFolderError(f"{path}: expected a JSON object")
    return data


def _read_toml(path: Path) -> dict:
    try:
        return tomllib.loads(path.read_text())
    except (OSError, UnicodeDecodeError, ValueError, RecursionError) as exc:
        raise RunFolderError(f"{path}: not readable TOML ({type(exc).__name__})") from None


def _read_history(path: Path, rows: int | None) -> pd.DataFrame:
    try:
        raw = path.read_bytes()
        if path.suffix == ".parquet":
            frame = pd.read_parquet(path).astype(float)
            raw = b"\n"  # a Parquet file is checked by its reader, not by a trailing newline
        else:
            frame = pd.read_csv(path, dtype=float)
    except pd.errors.EmptyDataError:
        raise RunFolderError(f"{path}: empty") from None
    except pd.errors.ParserError as exc:
        raise RunFolderError(f"{path}: ragged rows ({str(exc).splitlines()[0][:120]})") from None
    except (ValueError, TypeError, ImportError) as exc:
        raise RunFolderError(f"{path}: not a readable table of numbers ({str(exc).splitlines()[0][:120]})") from None
    except OSError as exc:
        raise RunFolderError(f"{path}: cannot be read ({exc.strerror or exc})") from None
    if "t_s" not in frame.columns:
        raise RunFolderError(f"{path}: no t_s column; columns: {', '.join(map(str, frame.columns[:12]))}")
    if not raw.endswith(b"\n"):
        raise RunFolderError(f"{path}: truncated (the last row is incomplete)")
    if rows is not None and len(frame) != rows:
        raise RunFolderError(f"{path}: {len(frame)} rows, but the run logged {rows}: the history is truncated")
    return frame


def load_run(path: str | Path) -> RunResult:
    """Read a run folder back; RunFolderError (naming the file and what is wrong) if it is not a whole one."""
    path = Path(path)
    try:
        history = _history_file(path)
        parent_exists = path.parent.is_dir()
    except (OSError, ValueError):
        history, parent_exists = None, False
    if history is None:
        if not parent_exists:
            raise RunFolderError(f"{str(path)[:200]!r} is not a run folder: {str(path.parent)[:200]!r} does not exist")
        raise RunFolderError(f"{str(path)[:200]!r} is not a run folder (no {' or '.join(HISTORY_FILES.values())}); "
                             f"run folders in {str(path.parent)[:200]!r}: {_nearby_runs(path.parent)}")
    for name in ("metrics.json", "scenario.toml", "meta.json"):
        if not (path / name).is_file():
            raise RunFolderError(f"{path}: no {name}; a run folder holds {', '.join(RUN_FILES[:4])}")
    metrics = _read_json(path / "metrics.json")
    meta = _read_json(path / "meta.json")
    scenario = _read_toml(path / "scenario.toml")
    steps, every = metrics.get("steps"), meta.get("history_every", 1)
    rows = meta.get("history_rows") if every != 1 else (steps + 1 if isinstance(steps, int) else None)
    frame = _read_history(history, rows if isinstance(rows, int) else None)
    outputs = tuple(meta.get("outputs") or scenario.get("outputs", ()))
    by_name = {internal_name(str(c)): str(c) for c in frame.columns}
    logged = history_columns(outputs)
    missing = [c for c in logged if c not in by_name]
    if missing or not outputs:
        raise RunFolderError(f"{history}: missing columns {missing[:6]} (outputs {list(outputs)})")
    columns = tuple(c for c in logged if c in by_name) + tuple(c for c in by_name if c not in logged)
    data = np.column_stack([frame[by_name[c]].to_numpy(dtype=float) / export_factor(c) for c in columns])
    limits = meta.get("control_limits_rad")
    try:
        return RunResult(
            columns=columns,
            data=data,
            output_names=outputs,
            plant_model=str(meta.get("plant_model") or scenario.get("plant", {}).get("model", "?")),
            status=str(metrics.get("status", "unknown")),
            detail=str(metrics.get("detail", "")),
            wall_s=float(metrics.get("wall_s", math.nan)),
            name=str(meta.get("name") or scenario.get("name", path.name)),
            scenario=scenario,
            control_limits=tuple((float(lo), float(hi)) for lo, hi in limits) if limits else None,
            meta=meta,
            source=path,
            # a thinned history cannot give the full-rate metrics again: keep the ones saved from every row
            saved_metrics=metrics if every != 1 and metrics else None,
        )
    except (TypeError, ValueError, AttributeError) as exc:
        raise RunFolderError(f"{path}: metrics.json or meta.json has a value of the wrong kind ({exc})") from None
