"""The run folder, written atomically by `save_run` (`runs.reading.load_run` reads it back into a RunResult).

    <name>-<model>/history.csv    one row per controller step, exported units (degrees)
                   metrics.json   runs.metrics.run_metrics
                   scenario.toml  the resolved scenario (reruns bit for bit)
                   meta.json      versions, git revision, timestamp; output names, control limits
                   history.png    the paper's Fig. 2 panels

Replacing a folder is one atomic step and keeps any file a user added to it.
"""

from __future__ import annotations

import hashlib
import json
import tomllib
from pathlib import Path
from typing import TYPE_CHECKING, Mapping

import pandas as pd

from ..atomic import atomic_directory
from ..errors import UserError
from ..toml_io import dumps_toml
from .columns import FLOWN_KEYS
from .meta import run_metadata

if TYPE_CHECKING:
    from .result import RunResult

__all__ = ["RunFolderError", "run_directory_name", "run_folder_name", "save_run", "HISTORY_FILE", "HISTORY_FILES",
           "HISTORY_FORMATS", "COMPACT_HISTORY_EVERY", "check_history_options", "thinned", "RUN_FILES",
           "check_output_dir", "remove_created_if_empty", "CREATED"]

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
    """`<name>-<model>`, the folder of a run that is its case as shipped (or as named)."""
    return f"{name}-{plant_model}"


def _normalised(scenario: Mapping) -> dict:
    """A scenario's dict as its scenario.toml reads back."""
    return tomllib.loads(dumps_toml(dict(scenario)))


def run_folder_name(out_dir: str | Path, scenario: Mapping, base: Mapping | None = None) -> str:
    """The folder in `out_dir` of a run of `scenario` (a resolved scenario's dict): `<name>-<model>` where it is
    `base` (what it was made from, on its plant; by default the shipped case of its name, where there is one) or
    where that folder already holds this same scenario; `<name>-<model>-<hash>` otherwise, so that a variant never
    replaces another run's folder (a changed weight, another file of the same name)."""
    plain = run_directory_name(scenario["name"], scenario["plant"]["model"])
    mine = _normalised(scenario)
    if base is None:
        from ..scenario.shipped import case_names, load_case

        if scenario["name"] in case_names():
            base = load_case(scenario["name"]).for_plant(scenario["plant"]["model"]).to_dict()
    path = Path(out_dir) / plain / "scenario.toml"
    try:
        saved = tomllib.loads(path.read_text()) if path.stat().st_size < 2**20 else {}
    except (OSError, ValueError):
        saved = None  # no run there (or not one of ours)
    if saved == mine or (saved is None and (base is None or _normalised(base) == mine)):
        return plain
    return f"{plain}-{hashlib.sha256(dumps_toml(dict(scenario)).encode()).hexdigest()[:8]}"


#: the folders check_output_dir created in this process, outermost first (remove_created_if_empty undoes them)
CREATED: list[Path] = []


def check_output_dir(path: str | Path, what: str = "--out") -> Path:
    """Create `path` if needed and prove it is a writable directory (before any run); RunFolderError otherwise."""
    path = Path(path)
    shown = str(path)[:200]
    try:
        missing = [p for p in (path, *path.parents) if not p.exists()][::-1]
        path.mkdir(parents=True, exist_ok=True)
        CREATED.extend(missing)
        probe = path / f".jsb-npc-probe.{id(path)}.tmp"
        probe.write_bytes(b"")
        probe.unlink()
    except FileExistsError:
        raise RunFolderError(f"{what} {shown!r} is a file, not a folder") from None
    except OSError as exc:
        raise RunFolderError(f"{what} {shown!r} cannot be written: {exc.strerror or exc}") from None
    return path


def remove_created_if_empty() -> None:
    """Remove the folders check_output_dir created that are still empty (a command that stopped on bad input)."""
    while CREATED:
        try:
            CREATED.pop().rmdir()
        except OSError:
            pass  # something was written there, or it is gone


def check_history_options(every: int = 1, fmt: str = "csv") -> None:
    """RunFolderError unless `every` is a whole number >= 1 and `fmt` a history format whose package is installed."""
    if isinstance(every, bool) or not isinstance(every, int) or not 1 <= every <= 1_000_000:
        raise RunFolderError(f"--history-every {every!r}: expected a whole number of rows, 1 or more (1 keeps every row)")
    if fmt not in HISTORY_FILES:
        raise RunFolderError(f"--history-format {fmt!r}: allowed {', '.join(HISTORY_FORMATS)}")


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
    if folder is None:
        folder = (run_folder_name(out_dir, result.scenario) if result.scenario
                  else run_directory_name(result.name, result.plant_model))
    target = Path(out_dir) / folder
    history = thinned(result.to_pandas(), history_every)
    meta = {**run_metadata(), "outputs": list(result.output_names), "plant_model": result.plant_model,
            "name": result.name,
            "control_limits_rad": [list(b) for b in result.control_limits] if result.control_limits else None,
            "history_file": HISTORY_FILES[history_format], "history_every": history_every,
            "history_rows": len(history), "logged_rows": int(result.data.shape[0]),
            **{key: result.meta[key] for key in FLOWN_KEYS if key in result.meta}}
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
