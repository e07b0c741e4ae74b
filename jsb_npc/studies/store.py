"""A study's files: its plan `STUDY_DIR/runs-plan.parquet` (every run, written before any flies) and its results,
a Parquet dataset `STUDY_DIR/runs/part-*.parquet`, one row per run.

The plan has one row per run: id, grid_point, sample, seed and every varied value (a column per grid axis and per
random key, typed per column as the results are); its schema metadata holds the study as read and its resolved
base scenario, from which any run's scenario is resolved again (`load_study(DIR).scenario(id)`,
`jsb-npc run --study DIR --id ID`).

Results: the client gathers finished rows and writes them as a part (to a temporary file, renamed into place: a
kill leaves whole parts only) at least every FLUSH_S seconds; once LEVEL_PARTS parts of one level exist they are
merged into one part of the next level (written first, then the merged ones removed), so a study of 10^6 runs
keeps a few dozen files. Reading dedupes by run id (a batch retried after a lost worker, a kill between a merge's
write and its removals, or two clients: each run counts once).
"""

from __future__ import annotations

import hashlib
import io
import re
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np
import pandas as pd

from ..analysis.certificate_metrics import RENAMED_ROW_COLUMNS
from ..atomic import is_temporary, write_bytes_atomic
from ..errors import UserError

__all__ = ["RUNS_DIR", "PLAN_FILE", "write_part", "read_rows", "stored_ids", "as_planned", "load_study", "write_plan", "read_plan",
           "plan_study", "study_scenario", "StudyTable", "compact_parts", "LEVEL_PARTS", "SEARCH_FILE",
           "write_search_runs"]

RUNS_DIR = "runs"
PLAN_FILE = "runs-plan.parquet"
#: the runs the study's last search asked for, in DE's order (grid_point, generation, sample, id)
SEARCH_FILE = "search-runs.parquet"
#: parts of one level merged into one of the next
LEVEL_PARTS = 16
_RECIPE = b"jsb_npc.study"
_LEVEL = re.compile(r"part-(?:L([0-9]+)-)?[0-9a-f]{16}\.parquet")


def _part_path(study_dir: Path, ids: Sequence[str], level: int = 0) -> Path:
    digest = hashlib.sha256("".join(str(i) for i in ids).encode()).hexdigest()[:16]
    name = f"part-{digest}.parquet" if level == 0 else f"part-L{level}-{digest}.parquet"
    return Path(study_dir) / RUNS_DIR / name


def _write_frame(path: Path, frame: pd.DataFrame) -> Path:
    buffer = io.BytesIO()
    frame.to_parquet(buffer, index=False)
    write_bytes_atomic(path, buffer.getvalue())
    return path


def write_part(study_dir: Path, rows: Sequence[Mapping[str, Any]]) -> Path:
    """Write rows as one Parquet part (atomically); returns its path."""
    return _write_frame(_part_path(study_dir, [r["id"] for r in rows]), pd.DataFrame(list(rows)))


def _parts(study_dir: Path) -> list[Path]:
    folder = Path(study_dir) / RUNS_DIR
    if not folder.is_dir():
        return []
    return sorted(p for p in folder.glob("part-*.parquet") if not is_temporary(p.name))


def _level(path: Path) -> int:
    match = _LEVEL.fullmatch(path.name)
    return int(match.group(1) or 0) if match else -1


def _read_part(part: Path, columns: Sequence[str] | None = None, filters: list | None = None) -> pd.DataFrame:
    """A part's rows, the columns an earlier version named otherwise under their names now (RENAMED_ROW_COLUMNS:
    a part stored before a rename merges with and reads as those stored after it)."""
    try:
        frame = pd.read_parquet(part, columns=columns, filters=filters)
    except (OSError, ValueError, KeyError) as exc:  # not ours, or damaged: say so
        raise UserError(f"{part}: not a readable Parquet part ({type(exc).__name__}); remove it to go on") from None
    return frame.rename(columns=RENAMED_ROW_COLUMNS)


def compact_parts(study_dir: Path, every: int = LEVEL_PARTS) -> int:
    """Merge each `every` parts of one level into one part of the next (the merged part written before the others
    are removed: a kill in between leaves duplicate rows, which reading dedupes); returns the parts removed."""
    removed, level = 0, 0
    while True:
        parts = _parts(study_dir)
        same = [p for p in parts if _level(p) == level]
        if len(same) >= every:
            frame = pd.concat([_read_part(p) for p in same[:every]], ignore_index=True, sort=False)
            frame = frame.drop_duplicates("id", keep="first").reset_index(drop=True)
            _write_frame(_part_path(study_dir, list(frame["id"]), level + 1), frame)
            for p in same[:every]:
                p.unlink(missing_ok=True)
            removed += every
        elif any(_level(p) > level for p in parts):
            level += 1
        else:
            return removed


def read_rows(study_dir: Path) -> pd.DataFrame:
    """Every stored run, one row per id (the first part's row where a run was stored twice)."""
    frames = [_read_part(part) for part in _parts(study_dir)]
    if not frames:  # the columns every stored row has, so that an empty study reads as one
        return pd.DataFrame({"id": pd.Series(dtype=str), "grid_point": pd.Series(dtype="int64"),
                             "sample": pd.Series(dtype="int64"), "seed": pd.Series(dtype="int64"),
                             "status": pd.Series(dtype=str), "detail": pd.Series(dtype=str),
                             "pass": pd.Series(dtype=bool)})
    table = pd.concat(frames, ignore_index=True, sort=False)
    if "generation" in table:  # a search's rows only (studies.search): whole numbers, none on Monte Carlo rows
        table["generation"] = table["generation"].astype("Int64")
    return table.drop_duplicates("id", keep="first").reset_index(drop=True)


def _placed(table: pd.DataFrame, rows: np.ndarray, ids: Sequence[str], columns: Mapping[str, Any]) -> None:
    """Set, in place, each of `columns` (name -> values, one per id of `ids`) on the `rows` (a mask) of `table`
    whose id is among `ids`, from its id's value."""
    position = pd.Index(ids).get_indexer(table["id"])
    rows = rows & (position >= 0)
    if rows.any():
        for name, values in columns.items():
            table.loc[rows, name] = np.asarray(values)[position[rows]]


def as_planned(table: pd.DataFrame, ids: Sequence[str], grid_point, sample, study) -> pd.DataFrame:
    """`table`'s rows of the plan (`ids` with their `grid_point` and `sample`) where the plan puts them now, and
    every row's pass under `study`'s [pass] rule now: a row stored before the study file was edited (a grid level
    inserted, a bound changed) and reused by its id (its scenario is the same) would keep the old ones."""
    table = table.copy()
    _placed(table, np.ones(len(table), bool), ids, {"grid_point": grid_point, "sample": sample})
    table["pass"] = study.passes_all(table)
    return table


def write_search_runs(study_dir: Path, evaluations: Mapping[int, Sequence[tuple[int, int, str]]]) -> Path:
    """SEARCH_FILE: the runs a search asked for per grid point [(generation, sample, id)], as far as it went."""
    records = [(point, generation, sample, run_id) for point, done in sorted(evaluations.items())
               for generation, sample, run_id in done]
    return _write_frame(Path(study_dir) / SEARCH_FILE,
                        pd.DataFrame(records, columns=["grid_point", "generation", "sample", "id"]))


def _as_searched(table: pd.DataFrame, study_dir: Path, searching: bool) -> pd.DataFrame:
    """`table` with only the search rows of the study's last search (SEARCH_FILE; none where the study has no
    [search] now; every one in a folder written before the file was), each where that search met it first."""
    if "origin" not in table:
        return table
    searched = table["origin"].eq("search").to_numpy()
    path = Path(study_dir) / SEARCH_FILE
    if not searching:
        return table[~searched]
    if not path.is_file():
        return table
    runs = _read_part(path).drop_duplicates("id")
    table = table[~searched | table["id"].isin(runs["id"]).to_numpy()].copy()
    _placed(table, table["origin"].eq("search").to_numpy(), list(runs["id"]),
            {c: runs[c] for c in ("grid_point", "generation", "sample")})
    return table


def stored_ids(study_dir: Path) -> set[str]:
    """Ids of the runs already stored."""
    ids: set[str] = set()
    for part in _parts(study_dir):  # the id column alone
        ids.update(_read_part(part, ["id"])["id"].astype(str))
    return ids


# the plan -----------------------------------------------------------------------------------------------------------
def _arrow_type(kind: str):
    import pyarrow as pa

    return {"bool": pa.bool_(), "int": pa.int64(), "float": pa.float64()}.get(kind, pa.string())


def plan_table(study):
    """The study's plan as a pyarrow Table: id, grid_point, sample, seed, a column per grid axis and random key."""
    import numpy as np
    import pyarrow as pa

    from ..toml_io import dumps_toml
    from .spec import column_value

    plan = study.plan
    n_points = study.grid_points
    columns = {"id": pa.array(plan.ids, type=pa.string()), "grid_point": pa.array(plan.grid_point),
               "sample": pa.array(plan.sample), "seed": pa.array(plan.seed)}
    points = pa.array(plan.grid_point)
    for axis in study.grid:
        kind = study.kinds[axis]
        per_point = pa.array([study.point_cells(g)[axis] for g in range(n_points)], type=_arrow_type(kind))
        columns[axis] = per_point.take(points)
    samples = pa.array(plan.sample)
    for key, (kind, params) in study.random.items():
        draws = plan.draws[key]
        if kind == "choice":
            cells = pa.array([column_value(v, study.kinds[key]) for v in params], type=_arrow_type(study.kinds[key]))
            columns[key] = cells.take(pa.array(draws)).take(samples)
        else:
            columns[key] = pa.array(np.asarray(draws, dtype=np.float64)).take(samples)
    recipe = dumps_toml({"source": dict(study.source), "base": study.base.to_dict()})
    return pa.table(columns).replace_schema_metadata({_RECIPE: recipe.encode()})


def write_plan(study, study_dir: Path) -> Path:
    """Write the study's plan (runs-plan.parquet) atomically, unless the same plan is there; returns its path."""
    import pyarrow.parquet as pq

    path = Path(study_dir) / PLAN_FILE
    table = plan_table(study)
    if path.is_file():
        try:
            old = pq.read_table(path)
            if old.schema.metadata == table.schema.metadata and old.equals(table):
                return path
        except (OSError, ValueError):
            pass
    buffer = io.BytesIO()
    pq.write_table(table, buffer)
    del table
    write_bytes_atomic(path, buffer.getvalue())
    _release_arrow()
    return path


def _release_arrow() -> None:
    """Arrow's memory pool keeps freed blocks for reuse: give them back (a plan of 200,000 runs: about 30 MB)."""
    import pyarrow as pa

    pa.default_memory_pool().release_unused()


def _plan_path(study_dir: str | Path) -> Path:
    """The study's plan file; UserError in one line where there is none."""
    path = Path(study_dir) / PLAN_FILE
    if not path.is_file():
        raise UserError(f"{str(study_dir)[:200]}: not a study folder (no {PLAN_FILE} in it)")
    return path


def _plan_columns(study_dir: str | Path, columns: Sequence[str]):
    """`columns` of the study's plan as a pyarrow Table; UserError in one line where the plan is missing or
    unreadable."""
    import pyarrow.parquet as pq

    path = _plan_path(study_dir)
    try:
        return pq.read_table(path, columns=list(columns))
    except (OSError, ValueError, KeyError) as exc:
        raise UserError(f"{path}: not a readable plan ({type(exc).__name__})") from None


def read_plan(study_dir: str | Path) -> pd.DataFrame:
    """The plan of the study in `study_dir` as a DataFrame (one row per run)."""
    path = _plan_path(study_dir)
    try:
        return pd.read_parquet(path)
    except (OSError, ValueError) as exc:
        raise UserError(f"{path}: not a readable plan ({type(exc).__name__})") from None


def plan_study(study_dir: str | Path):
    """The Study of `study_dir` (without its plan: study.scenario_at resolves one run), from runs-plan.parquet."""
    import pyarrow.parquet as pq

    import tomllib

    from ..scenario.schema import parse_scenario
    from .spec import parse_study

    path = _plan_path(study_dir)
    try:
        metadata = pq.read_schema(path).metadata or {}
    except (OSError, ValueError) as exc:
        raise UserError(f"{path}: not a readable plan ({type(exc).__name__})") from None
    if _RECIPE not in metadata:
        raise UserError(f"{path}: not a jsb-npc study plan (no study in its metadata)")
    recipe = tomllib.loads(metadata[_RECIPE].decode())
    return parse_study(recipe["source"], base=parse_scenario(recipe["base"]), plan=False)


def study_scenario(study_dir: str | Path, run_id: str):
    """The resolved scenario of run `run_id` of the study in `study_dir` (checked: its id is `run_id`);
    UserError in one line naming the id if the study has no such run."""
    import pyarrow as pa
    import pyarrow.compute as pc

    from .plan import run_id as content_id

    study = plan_study(study_dir)
    shown = str(run_id)[:80]
    table = _plan_columns(study_dir, ["id", "grid_point", "sample"])
    index = pc.index(table["id"], pa.scalar(run_id, type=pa.string())).as_py() if isinstance(run_id, str) else -1
    if index < 0 and study.search is not None and isinstance(run_id, str):  # a search run: not planned, stored
        row = _stored_row(study_dir, run_id)
        if row is not None and row.get("origin") == "search":
            return study.search_scenario(row)
    if index < 0:
        raise UserError(f"--id {shown!r}: no run of study {study.name!r} in {str(study_dir)[:200]} has this id "
                        f"({table.num_rows:,} runs; their ids are the id column of {PLAN_FILE}"
                        + (", a search's the id column of its stored rows with origin search)" if study.search else ")"))
    scenario = study.scenario_at(table["grid_point"][index].as_py(), table["sample"][index].as_py())
    if (got := content_id(scenario.to_dict())) != run_id:  # another version of the package resolves it otherwise
        raise UserError(f"--id {shown!r}: this version of jsb-npc resolves that run to another scenario (id {got}); "
                        "rerun the study with it")
    return scenario


def _stored_row(study_dir: str | Path, run_id: str) -> dict | None:
    """The stored row of run `run_id` (the first part's, as read_rows takes it), None if none is stored."""
    for part in _parts(Path(study_dir)):
        found = _read_part(part, filters=[("id", "==", run_id)])
        if len(found):
            return found.iloc[0].to_dict()
    return None


class StudyTable(pd.DataFrame):
    """A study's results (a pandas DataFrame) that knows its folder: `.scenario(id)` is a run's resolved scenario."""

    _metadata = ["study_dir"]

    @property
    def _constructor(self):
        return StudyTable

    def scenario(self, run_id: str):
        """The resolved scenario of run `run_id` (run_scenario on it reruns the run bit for bit)."""
        return study_scenario(self.study_dir, run_id)


def load_study(study_dir: str | Path) -> StudyTable:
    """A study's runs as a pandas DataFrame (one row per run: id, grid point, sample, seed, every varied parameter,
    every metric with its unit in the name, status and pass), in grid point and sample order; its `.scenario(id)`
    is a run's resolved scenario. The runs are those of the plan in the folder and of its search: the rows of an
    earlier version of the study file flown into the same folder stay on disk, and are not among them."""
    study_dir = Path(study_dir)
    if not (study_dir / RUNS_DIR).is_dir() and not (study_dir / PLAN_FILE).is_file():
        raise UserError(f"{str(study_dir)[:200]}: not a study folder (no {RUNS_DIR}/ or {PLAN_FILE} in it)")
    table = read_rows(study_dir)
    if (study_dir / PLAN_FILE).is_file() and len(table):
        plan = _plan_columns(study_dir, ["id", "grid_point", "sample"])
        ids = plan.column("id").to_pylist()
        mine = table["id"].isin(set(ids))
        if "origin" in table:
            mine |= table["origin"].eq("search")
        study = plan_study(study_dir)
        table = _as_searched(table[mine], study_dir, study.search is not None)
        table = as_planned(table, ids, plan.column("grid_point").to_numpy(), plan.column("sample").to_numpy(), study)
    if {"grid_point", "sample"} <= set(table.columns):
        table = table.sort_values(["grid_point", "sample"], kind="stable").reset_index(drop=True)
    result = StudyTable(table)
    result.study_dir = study_dir
    return result
