"""A run folder read back (`load_run`) into the RunResult that was saved (`runs.folder` writes it). A damaged
folder (empty, truncated or ragged history, unreadable JSON or TOML, missing columns) is a RunFolderError naming
the file and what is wrong."""

from __future__ import annotations

import json
import math
import tomllib
from pathlib import Path

import numpy as np
import pandas as pd

from ..analysis.certificate_metrics import current_certificate
from ..atomic import is_temporary
from ..json_io import null_as_nan
from ..units import export_factor, internal_name
from .columns import history_columns
from .output import HISTORY_FILES, RUN_FOLDER_MARKS, RunFolderError
from .result import RunResult

__all__ = ["load_run"]


def _history_file(path: Path) -> Path | None:
    for name in HISTORY_FILES.values():
        if (path / name).is_file():
            return path / name
    return None


def _nearby_runs(parent: Path) -> str:
    runs = sorted({p.parent.name for name in HISTORY_FILES.values() for p in parent.glob(f"*/{name}")
                   if not is_temporary(p.parent.name)})
    return ", ".join(runs[:20]) + (", ..." if len(runs) > 20 else "") if runs else "none"


#: what a run folder's files may weigh: a larger one is refused before it is read (not a history of this tool)
MAX_SMALL_FILE = 16 * 2**20
MAX_HISTORY_FILE = 2**30
#: a history has a column per signal: some tens
MAX_COLUMNS = 1000


def _size_checked(path: Path, limit: int) -> Path:
    try:
        size = path.stat().st_size
    except OSError as exc:
        raise RunFolderError(f"{path}: cannot be read ({exc.strerror or exc})") from None
    if size > limit:
        raise RunFolderError(f"{path}: {size / 2**20:.0f} MiB, larger than a run folder's file can be "
                             f"({limit / 2**20:.0f} MiB)")
    return path


def _read_json(path: Path, numbers: bool = False) -> dict:
    """The JSON object in `path`; with `numbers` (every value a number or a string), each null as NaN."""
    _size_checked(path, MAX_SMALL_FILE)
    try:
        data = json.loads(path.read_text(encoding="utf-8", errors="surrogateescape"))
        data = null_as_nan(data) if numbers else data
    except (OSError, UnicodeDecodeError, ValueError, RecursionError) as exc:
        raise RunFolderError(f"{path}: not readable JSON ({type(exc).__name__})") from None
    if not isinstance(data, dict):
        raise RunFolderError(f"{path}: expected a JSON object")
    return data


def _read_toml(path: Path) -> dict:
    _size_checked(path, MAX_SMALL_FILE)
    try:
        return tomllib.loads(path.read_text(encoding="utf-8", errors="surrogateescape"))
    except (OSError, UnicodeDecodeError, ValueError, RecursionError) as exc:
        raise RunFolderError(f"{path}: not readable TOML ({type(exc).__name__})") from None


def _read_history(path: Path, rows: int | None) -> pd.DataFrame:
    _size_checked(path, MAX_HISTORY_FILE)
    if path.suffix != ".parquet":
        _check_csv_shape(path)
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
    t = frame["t_s"].to_numpy()
    if len(t) and not (np.all(np.isfinite(t)) and np.all(np.diff(t) > 0)):
        raise RunFolderError(f"{path}: t_s must be finite and increasing (row {_first_bad_time(t) + 2} is not)")
    return frame


def _first_bad_time(t: np.ndarray) -> int:
    bad = ~np.isfinite(t)
    bad[1:] |= ~(np.diff(t) > 0)
    return int(np.argmax(bad))


def _check_csv_shape(path: Path) -> None:
    """RunFolderError unless the header has at most MAX_COLUMNS names and every row as many fields as it."""
    with open(path, "rb") as handle:
        header = handle.readline(2**20)
        fields = header.count(b",") + 1
        if fields > MAX_COLUMNS or not header.endswith(b"\n") and len(header) >= 2**20:
            raise RunFolderError(f"{path}: a header of more than {MAX_COLUMNS} columns is not a history")
        for number, line in enumerate(handle, start=2):
            if line.strip() and line.count(b",") + 1 != fields:
                raise RunFolderError(f"{path}: ragged rows (line {number} has {line.count(b',') + 1} fields, the "
                                     f"header {fields})")


def _current_metrics(metrics: dict) -> dict:
    """A metrics.json (maybe an earlier version's) under today's names: the certificate's (current_certificate)."""
    if isinstance(metrics.get("certificate"), dict):
        return {**metrics, "certificate": current_certificate(metrics["certificate"])}
    return metrics


def load_run(path: str | Path) -> RunResult:
    """Read a run folder back; RunFolderError (naming the file and what is wrong) if it is not a whole one."""
    path = Path(path)
    try:
        history = _history_file(path)
        exists, parent_exists = path.exists(), path.parent.is_dir()
        inside = _nearby_runs(path) if history is None and path.is_dir() else "none"
    except (OSError, ValueError):
        history, exists, parent_exists, inside = None, False, False, "none"
    if history is None:
        shown, parent = str(path)[:200], str(path.parent)[:200]
        if not exists:
            raise RunFolderError(f"{shown!r} does not exist" + (f"; run folders in {parent!r}: {_nearby_runs(path.parent)}"
                                                               if parent_exists else f" (nor does {parent!r})"))
        where, runs = (shown, inside) if inside != "none" else (parent, _nearby_runs(path.parent))
        raise RunFolderError(f"{shown!r} is not a run folder (no {' or '.join(HISTORY_FILES.values())}); "
                             f"run folders in {where!r}: {runs}")
    for name in RUN_FOLDER_MARKS:
        if not (path / name).is_file():
            raise RunFolderError(f"{path}: no {name}; a run folder holds {' or '.join(HISTORY_FILES.values())}, "
                                 "metrics.json, scenario.toml and meta.json")
    metrics = _read_json(path / "metrics.json", numbers=True)  # a NaN metric is written as null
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
            saved_metrics=_current_metrics(metrics) if every != 1 and metrics else None,
        )
    except (TypeError, ValueError, AttributeError) as exc:
        raise RunFolderError(f"{path}: metrics.json or meta.json has a value of the wrong kind ({exc})") from None
