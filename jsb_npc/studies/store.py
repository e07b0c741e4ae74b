"""A study's results on disk: a Parquet dataset `STUDY_DIR/runs/part-*.parquet`, one part per finished batch,
each written to a temporary file and renamed into place (a kill leaves whole parts only), one row per run.
Reading dedupes by run id (a batch retried after a lost worker, or flown twice by two clients, counts once)."""

from __future__ import annotations

import hashlib
import io
from pathlib import Path
from typing import Any, Mapping, Sequence

import pandas as pd

from ..atomic import is_temporary, write_bytes_atomic
from ..errors import UserError

__all__ = ["RUNS_DIR", "write_part", "read_rows", "stored_ids", "load_study"]

RUNS_DIR = "runs"


def write_part(study_dir: Path, rows: Sequence[Mapping[str, Any]]) -> Path:
    """Write one batch's rows as a Parquet part (atomically); returns its path."""
    frame = pd.DataFrame(list(rows))
    digest = hashlib.sha256("".join(str(r["id"]) for r in rows).encode()).hexdigest()[:16]
    path = Path(study_dir) / RUNS_DIR / f"part-{digest}.parquet"
    buffer = io.BytesIO()
    frame.to_parquet(buffer, index=False)
    write_bytes_atomic(path, buffer.getvalue())
    return path


def _parts(study_dir: Path) -> list[Path]:
    folder = Path(study_dir) / RUNS_DIR
    if not folder.is_dir():
        return []
    return sorted(p for p in folder.glob("part-*.parquet") if not is_temporary(p.name))


def read_rows(study_dir: Path) -> pd.DataFrame:
    """Every stored run, one row per id (the first part's row where a run was stored twice)."""
    frames = []
    for part in _parts(study_dir):
        try:
            frames.append(pd.read_parquet(part))
        except (OSError, ValueError) as exc:  # not ours, or damaged: leave it out, say so
            raise UserError(f"{part}: not a readable Parquet part ({type(exc).__name__}); remove it to go on") from None
    if not frames:  # the columns every stored row has, so that an empty study reads as one
        return pd.DataFrame({"id": pd.Series(dtype=str), "grid_point": pd.Series(dtype="int64"),
                             "sample": pd.Series(dtype="int64"), "seed": pd.Series(dtype="int64"),
                             "status": pd.Series(dtype=str), "detail": pd.Series(dtype=str),
                             "pass": pd.Series(dtype=bool)})
    table = pd.concat(frames, ignore_index=True, sort=False)
    if "generation" in table:  # a search's rows only (studies.search): whole numbers, none on Monte Carlo rows
        table["generation"] = table["generation"].astype("Int64")
    return table.drop_duplicates("id", keep="first").reset_index(drop=True)


def stored_ids(study_dir: Path) -> set[str]:
    """Ids of the runs already stored."""
    return set(read_rows(study_dir)["id"].astype(str))


def load_study(study_dir: str | Path) -> pd.DataFrame:
    """A study's runs as a pandas DataFrame (one row per run: id, grid point, sample, seed, every varied parameter,
    every metric with its unit in the name, status and pass), in grid point and sample order."""
    study_dir = Path(study_dir)
    if not (study_dir / RUNS_DIR).is_dir():
        raise UserError(f"{str(study_dir)[:200]}: not a study folder (no {RUNS_DIR}/ in it)")
    table = read_rows(study_dir)
    if {"grid_point", "sample"} <= set(table.columns):
        table = table.sort_values(["grid_point", "sample"], kind="stable").reset_index(drop=True)
    return table
