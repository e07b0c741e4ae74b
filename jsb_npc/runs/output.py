"""What a command checks of its output before anything runs, without loading pandas: the history's files and
formats, the export's formats and layouts, the output folder (created, proven writable, and removed again where
the command stopped before writing into it) and the names of the run folders in it."""

from __future__ import annotations

import hashlib
import os
import tomllib
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator, Mapping

from ..errors import UserError
from ..toml_io import dumps_toml

__all__ = ["RunFolderError", "HISTORY_FILE", "HISTORY_FILES", "HISTORY_FORMATS", "COMPACT_HISTORY_EVERY", "RUN_FILES", "RUN_FOLDER_MARKS",
           "EXPORT_FORMATS", "EXPORT_LAYOUTS", "CREATED", "check_output_dir", "check_run_folder",
           "remove_created_if_empty", "check_history_options", "run_directory_name", "run_folder_name"]

HISTORY_FILE = "history.csv"
#: the history's file per format; `jsb-npc run` writes csv unless told otherwise
HISTORY_FILES = {"csv": HISTORY_FILE, "parquet": "history.parquet"}
HISTORY_FORMATS = tuple(HISTORY_FILES)
#: what `jsb-npc reproduce` keeps by default: every 10th row of the 1-kHz histories (100 Hz), as CSV
COMPACT_HISTORY_EVERY = 10
#: the files beside its history that every run folder holds (what makes a folder a run's)
RUN_FOLDER_MARKS = ("metrics.json", "scenario.toml", "meta.json")
#: what a run writes; anything else in a run folder is the user's and is kept when the run is redone
RUN_FILES = (*HISTORY_FILES.values(), *RUN_FOLDER_MARKS, "history.png")

#: what `jsb-npc export` (and `run --format`) writes
EXPORT_FORMATS = ("csv", "parquet", "mat", "json")
EXPORT_LAYOUTS = ("wide", "long")


class RunFolderError(UserError):
    """A path that is not a readable run folder, or an output folder that cannot be written."""


#: the folders check_output_dir created in this process, outermost first (remove_created_if_empty undoes them)
CREATED: list[Path] = []


def check_output_dir(path: str | Path, what: str = "--out") -> Path:
    """Create `path` if needed and prove it is a writable directory (before any run); RunFolderError otherwise."""
    path = Path(path)
    shown = str(path)[:200]
    folder = path
    try:
        for folder in [p for p in (path, *path.parents) if not p.is_dir()][::-1]:  # outermost first
            try:
                folder.mkdir()
            except FileExistsError:
                if folder.is_dir():  # another command made it meanwhile (parallel runs into one new --out)
                    continue
                raise
            CREATED.append(folder)  # each one made, so that a failure further in leaves none behind
        probe = path / f".jsb-npc-probe.{id(path)}.tmp"
        probe.write_bytes(b"")
        probe.unlink()
    except FileExistsError:
        where = "" if folder == path else f": {str(folder)[:200]!r}"
        kind = "a broken symbolic link" if folder.is_symlink() and not folder.exists() else "a file, not a folder"
        raise RunFolderError(f"{what} {shown!r}{where} is {kind}") from None
    except OSError as exc:
        raise RunFolderError(f"{what} {shown!r} cannot be written: {exc.strerror or exc}") from None
    return path


def check_run_folder(path: Path, options: str = "--out or --name") -> None:
    """RunFolderError where something that is not a folder is in the way of the run folder `path` (a user's file
    of that name: it would be moved aside, hidden, by the folder's atomic write); the message offers `options`."""
    if path.is_symlink():  # the folder is replaced as a whole: the link would be swapped for it (atomic_directory)
        raise RunFolderError(f"{str(path)[:200]!r} is a symbolic link, in the way of the run's folder (it is replaced "
                             f"as a whole); write to the folder it points to, or give another {options}")
    if path.exists() and not path.is_dir():
        raise RunFolderError(f"{str(path)[:200]!r} is a file, in the way of the run's folder; move it, or give another "
                             f"{options}")


def remove_created_if_empty() -> None:
    """Remove the folders check_output_dir created that are still empty (a command that stopped on bad input)."""
    while CREATED:
        try:
            CREATED.pop().rmdir()
        except OSError:
            pass  # something was written there, or it is gone


#: the largest --history-every (a million rows: 1000 s at the 1-ms step)
MAX_HISTORY_EVERY = 1_000_000


def check_history_options(every: int = 1, fmt: str = "csv") -> None:
    """RunFolderError unless `every` is a whole number >= 1 and `fmt` a history format whose package is installed."""
    if isinstance(every, bool) or not isinstance(every, int) or not 1 <= every <= MAX_HISTORY_EVERY:
        raise RunFolderError(f"--history-every {str(every)[:40]}: expected a whole number of rows from 1 (every row) to "
                             f"{MAX_HISTORY_EVERY:,}")
    if fmt not in HISTORY_FILES:
        raise RunFolderError(f"--history-format {fmt!r}: allowed {', '.join(HISTORY_FORMATS)}")


@contextmanager
def folder_lock(out_dir: str | Path) -> Iterator[None]:
    """`out_dir` locked against other commands that hold this lock (an flock on the folder itself: no file is
    made), while a run folder whose name depends on what is there is named and written."""
    try:
        import fcntl
    except ImportError:  # not POSIX: unlocked
        yield
        return
    fd = os.open(out_dir, os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)  # the lock goes with it


def run_directory_name(name: str, plant_model: str) -> str:
    """`<name>-<model>`, the folder of a run that is its case as shipped (or as named)."""
    return f"{name}-{plant_model}"


def _normalised(scenario: Mapping) -> dict:
    """A scenario's dict as its scenario.toml reads back."""
    return tomllib.loads(dumps_toml(dict(scenario)))


def run_folder_name(out_dir: str | Path, scenario: Mapping, base: Mapping | None = None, suffix: str = "") -> str:
    """The folder in `out_dir` of a run of `scenario` (a resolved scenario's dict): `<name>-<model><suffix>` where
    it is `base` (what it was made from, on its plant; by default the shipped case of its name, where there is one)
    or where that folder already holds this same scenario; `<name>-<model>-<hash><suffix>` otherwise, so that a
    variant never replaces another run's folder (a changed weight, another file of the same name). `suffix`:
    '-margins' for the margins of `jsb-npc margins`."""
    plain = run_directory_name(scenario["name"], scenario["plant"]["model"])
    mine = _normalised(scenario)
    if base is None:
        from ..scenario.fields import ScenarioError
        from ..scenario.shipped import case_names, load_case

        if scenario["name"] in case_names():
            try:
                base = load_case(scenario["name"]).for_plant(scenario["plant"]["model"]).to_dict()
            except ScenarioError:  # an edited file on a plant its case refuses: a variant
                base = {}
    path = Path(out_dir) / f"{plain}{suffix}" / "scenario.toml"
    try:
        saved = tomllib.loads(path.read_text(encoding="utf-8", errors="surrogateescape")) if path.stat().st_size < 2**20 else {}
    except (OSError, ValueError):
        saved = None  # no run there (or not one of ours)
    if saved == mine or (saved is None and (base is None or _normalised(base) == mine)):
        return f"{plain}{suffix}"
    return f"{plain}-{hashlib.sha256(dumps_toml(dict(scenario)).encode()).hexdigest()[:8]}{suffix}"
