"""The study file: a base scenario, a full-factorial [grid] and Monte Carlo [random] variables over any scenario key
(the --set syntax), a pass rule, and every run it resolves to.

Each run is (grid point, sample). Sample j draws every random variable from its own stream,
SeedSequence(seed, spawn_key=(j, crc32(key))), and gets the scenario seed (JSBSim's turbulence seed) from
SeedSequence(seed, spawn_key=(j,)): the same draws and the same turbulence at every grid point (common random numbers,
so grid points are compared on the same realisations), and adding a key leaves the others' draws alone. A run's id
is a hash of its resolved scenario (which holds its seed), so the same run has the same id in any study.

Every run is resolved and validated when the study is read, before anything is flown or written: a study whose
any run would be refused is refused in one line naming the key, its value and the run.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import zlib
from dataclasses import dataclass, field
from importlib.resources import files
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from ..errors import UserError
from ..plants.options import PLANT_MODELS
from ..scenario.fields import ScenarioError, choice, number, per_output, table, text, whole
from ..scenario.overrides import apply_overrides, set_key
from ..scenario.schema import MAX_SEED, Scenario, check_name, parse_scenario
from ..scenario.shipped import case_names, load_case
from ..toml_io import dumps_toml, read_toml, read_toml_file

__all__ = ["shipped_studies", "Study", "RunSpec", "StudyError", "parse_study", "load_study_file", "run_id", "DISTRIBUTIONS",
           "MAX_RUNS", "column_value", "column_kind", "grid_labels", "RESERVED_COLUMNS", "is_reserved_column"]

_TOP = ("name", "description", "base", "plant", "samples", "seed", "set", "batch", "grid", "random", "pass", "pareto", "search")
#: the metrics a `pareto` pair may name besides the per-output ones: the largest over the outputs, then run metrics
PARETO_METRICS = ("e_max_deg", "e_max_from_1s_deg", "e_rms_deg", "alpha_max_deg", "nz_max_g", "t_at_limit_s",
                  "speed_change_pct", "dV_end_pct", "qbar_min_psf", "certificate_gamma0_max")
_PASS = ("e_max_deg", "e_max_from_1s_deg")
#: a distribution per random variable: normal = [mean, std], uniform = [low, high], choice = [values...]
DISTRIBUTIONS = ("normal", "uniform", "choice")
MAX_RUNS = 1_000_000
#: the results table's own columns (engine and tasks.fly_batch write them): a grid axis may not take their names
RESERVED_COLUMNS = ("id", "grid_point", "sample", "seed", "status", "detail", "pass", "code", "wall_s", "t_end_s",
                    "steps", "t_at_limit_s", "speed_change_pct", "V0_fps", "V_min_fps", "V_end_fps", "dV_end_pct",
                    "qbar_min_psf", "nz_max_g", "alpha_max_deg", "origin", "generation")
#: the per-output and per-control metric columns (runs.metrics.metrics_row) start so
_RESERVED_PREFIXES = ("e_max_", "e_rms_", "u_max_", "surface_max_", "certificate_")


class StudyError(UserError):
    """A study that cannot run; one line naming the key and what is allowed."""


def run_id(scenario: Mapping[str, Any]) -> str:
    """A run's stable id: sha256 of its resolved scenario as TOML (seed included), 16 hex digits."""
    return hashlib.sha256(dumps_toml(dict(scenario)).encode()).hexdigest()[:16]


def is_reserved_column(name: str) -> bool:
    """True for a column name the results table uses itself (RESERVED_COLUMNS, or a metric's name)."""
    return name in RESERVED_COLUMNS or name.startswith(_RESERVED_PREFIXES)


def column_kind(values: Sequence[Any]) -> str:
    """The one type a column of these values is stored as: "bool", "int", "float" (ints and floats mixed), "str",
    or "json" (lists, tables, or values of different kinds: every cell its compact JSON text)."""
    if all(isinstance(v, bool) for v in values):
        return "bool"
    if all(isinstance(v, int) and not isinstance(v, bool) for v in values):
        return "int"
    if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
        return "float"
    if all(isinstance(v, str) for v in values):
        return "str"
    return "json"


def column_value(value: Any, kind: str | None = None) -> Any:
    """A parameter value as a table cell of a column of `kind` (column_kind; by default the value's own): a scalar
    as it is (an int as a float in a "float" column), anything else, and every value of a "json" column, as
    compact JSON text."""
    if kind is None:
        kind = column_kind([value])
    if kind == "json":
        return json.dumps(value, sort_keys=True, separators=(",", ":"), default=str)
    return float(value) if kind == "float" else value


@dataclass(frozen=True)
class RunSpec:
    """One run of a study: its id, where it sits, its parameters (column -> value) and its resolved scenario."""

    id: str
    grid_point: int
    sample: int
    seed: int
    parameters: Mapping[str, Any]
    scenario: Mapping[str, Any]


@dataclass(frozen=True)
class Study:
    """A parsed study: what it varies and how, and its resolved runs."""

    name: str
    description: str
    base: Scenario
    samples: int
    seed: int
    overrides: tuple[str, ...]
    batch: int | None
    #: axis name -> levels; a level is (label, {key: value}); a key axis has labels = the values
    grid: Mapping[str, tuple[tuple[Any, Mapping[str, Any]], ...]]
    #: key -> (distribution, parameters)
    random: Mapping[str, tuple[str, tuple]]
    pass_rule: Mapping[str, tuple[float, ...]]
    runs: tuple[RunSpec, ...] = field(repr=False, default=())
    source: Mapping[str, Any] = field(repr=False, default_factory=dict)
    #: (x, y): two metrics, both minimised, whose trade the summary draws (`pareto = [x, y]`; () for none)
    pareto: tuple[str, ...] = ()
    #: the worst-case search ([search], studies.search.Search), or None
    search: Any = None

    @property
    def grid_points(self) -> int:
        return math.prod(len(levels) for levels in self.grid.values()) if self.grid else 1

    @property
    def outputs(self) -> tuple[str, ...]:
        return self.base.outputs

    def passes(self, row: Mapping[str, Any]) -> bool:
        """A run passes when it ended ok and every output's error is within the [pass] bounds."""
        if row.get("status") != "ok":
            return False
        for metric, bounds in self.pass_rule.items():
            stem = metric[: -len("_deg")]
            for output, bound in zip(self.outputs, bounds):
                value = row.get(f"{stem}_{output}_deg", math.nan)
                if not value <= bound:  # NaN fails
                    return False
        return True


def _distribution(key: str, value: Any) -> tuple[str, tuple]:
    where = f"random.{key!r}"
    if not isinstance(value, Mapping) or len(value) != 1 or next(iter(value)) not in DISTRIBUTIONS:
        raise StudyError(f"{where}: expected one distribution, {{ normal = [mean, std] }}, {{ uniform = [low, high] }} "
                         "or { choice = [value, ...] }")
    kind, params = next(iter(value.items()))
    if not isinstance(params, list) or not params:
        raise StudyError(f"{where}.{kind}: expected a list")
    if kind == "choice":
        if len(params) > 10_000:
            raise StudyError(f"{where}.choice: {len(params)} values; allowed at most 10000")
        return kind, tuple(params)
    if len(params) != 2:
        raise StudyError(f"{where}.{kind}: expected 2 numbers, got {len(params)}")
    a, b = (number(f"{where}.{kind}[{i}]", v) for i, v in enumerate(params))
    if kind == "normal" and not b >= 0:
        raise StudyError(f"{where}.normal: the standard deviation must be >= 0, got {b}")
    if kind == "uniform" and not a <= b:
        raise StudyError(f"{where}.uniform: low {a} must not exceed high {b}")
    return kind, (a, b)


def _grid(raw: Any) -> dict[str, tuple[tuple[Any, Mapping[str, Any]], ...]]:
    """[grid]: key = [values] (an axis over one key) or name = { label = { key = value, ... }, ... } (named levels
    that set several keys together)."""
    grid = {}
    if not isinstance(raw, Mapping):
        raise StudyError("grid: expected a table of key = [values] or name = { label = { key = value } }")
    for axis, values in raw.items():
        where = f"grid.{axis!r}"
        if isinstance(values, list):
            if not values:
                raise StudyError(f"{where}: empty; give at least one value")
            grid[axis] = tuple((v, {axis: v}) for v in values)
        elif isinstance(values, Mapping) and values and all(isinstance(v, Mapping) for v in values.values()):
            grid[axis] = tuple((label, dict(assign)) for label, assign in values.items())
        else:
            raise StudyError(f"{where}: expected a non-empty list of values, or a table of label = {{ key = value }}")
    return grid


def _check_axis_names(grid: Mapping[str, tuple], random: Mapping[str, tuple]) -> None:
    """Refuse an axis whose name is a column the results table uses itself (it would replace that column) or a
    random key's (two columns of one name). A key axis over the scenario's own `seed` is that column, so allowed."""
    for axis, levels in grid.items():
        key_axis = all(tuple(assign) == (axis,) and assign[axis] is label for label, assign in levels)
        if is_reserved_column(axis) and not (axis == "seed" and key_axis):
            raise StudyError(f"grid.{axis!r}: a column of the results table ({', '.join(RESERVED_COLUMNS[:8])}, and the "
                             "metrics e_max_*, e_rms_*, u_max_*, surface_max_*, certificate_*, ...); name the axis "
                             "otherwise")
        if axis in random:
            raise StudyError(f"grid.{axis!r}: also the name of a random key; name the axis otherwise")


def _draw(kind: str, params: tuple, rng: np.random.Generator) -> Any:
    if kind == "normal":
        return float(rng.normal(params[0], params[1]))
    if kind == "uniform":
        return float(rng.uniform(params[0], params[1]))
    return params[int(rng.integers(len(params)))]


def _seed_of(seed: int, sample: int) -> int:
    return int(np.random.SeedSequence(seed, spawn_key=(sample,)).generate_state(1)[0]) & MAX_SEED


def _draws(seed: int, sample: int, random: Mapping[str, tuple[str, tuple]]) -> dict[str, Any]:
    out = {}
    for key, (kind, params) in random.items():
        stream = np.random.SeedSequence(seed, spawn_key=(sample, zlib.crc32(key.encode())))
        out[key] = _draw(kind, params, np.random.default_rng(stream))
    return out


def _resolve(base: dict, assignments: Mapping[str, Any], where: str) -> Scenario:
    data = {k: (dict(v) if isinstance(v, Mapping) else v) for k, v in base.items()}
    for key, value in assignments.items():
        set_key(data, key, value, what=where)
    try:
        return parse_scenario(data)
    except ScenarioError as exc:
        raise StudyError(f"{where}: {exc}") from None


def _base_path(base: str, folder: Path | None) -> str:
    """`base` as load_case takes it: a shipped case name as it is, a relative file path from the study file's
    `folder` (never from the current folder), an absolute one as it is."""
    if folder is None or Path(base).is_absolute() or base.lower() in {c.lower() for c in case_names()}:
        return base
    return str(folder / base)


def parse_study(raw: Mapping[str, Any], folder: Path | None = None) -> Study:
    """Validate a study's TOML data and resolve every run (relative paths from `folder`)."""
    try:
        raw = table("", raw, _TOP)
        if "name" not in raw or "base" not in raw:
            raise StudyError(f"{'name' if 'name' not in raw else 'base'}: missing; a study needs a name and a base "
                             "(a case name or a scenario file)")
        name = check_name("name", raw["name"])
        description = text("description", raw.get("description", ""))
        base_name = _base_path(text("base", raw["base"], max_length=4096), folder)
        overrides = raw.get("set", [])
        if not isinstance(overrides, list) or not all(isinstance(s, str) for s in overrides):
            raise StudyError("set: expected a list of \"key=value\" strings (the --set syntax)")
        try:
            base = load_case(base_name)
        except ScenarioError as exc:
            raise StudyError(f"base {str(raw['base'])[:200]!r}: {exc}") from None
        if "plant" in raw:  # the plant first, then the keys set on it (as `run --plant ... --set ...`)
            base = base.for_plant(choice("plant", raw["plant"], PLANT_MODELS))
        if overrides:
            base = parse_scenario(apply_overrides(base.to_dict(), overrides))
        # with a [search] the Monte Carlo samples are optional (0 by default: the search is the study)
        samples = whole("samples", raw.get("samples", 0 if "search" in raw else 1), 0 if "search" in raw else 1,
                        MAX_RUNS)
        seed = whole("seed", raw.get("seed", 0), 0, MAX_SEED)
        batch = whole("batch", raw["batch"], 1, 10_000) if "batch" in raw else None
        grid = _grid(raw.get("grid", {}))
        random_raw = raw.get("random", {})
        if not isinstance(random_raw, Mapping):
            raise StudyError("random: expected a table of key = { distribution = [...] }")
        random = {key: _distribution(key, value) for key, value in random_raw.items()}
        pass_raw = table("pass", raw.get("pass", {}), _PASS)
        pass_rule = {k: per_output(f"pass.{k}", v, len(base.outputs), positive=True) for k, v in pass_raw.items()}
        pareto = _pareto(raw.get("pareto"), base.outputs)
        search = None
        if "search" in raw:
            from .search import parse_search

            search = parse_search(raw["search"], random, base.outputs, seed, samples)
    except ScenarioError as exc:
        raise StudyError(str(exc)) from None
    grid_keys = [k for levels in grid.values() for _, assign in levels for k in assign]
    both = sorted(set(grid_keys) & set(random))
    if both:
        raise StudyError(f"random.{both[0]!r}: also a grid axis; vary a key one way")
    _check_axis_names(grid, random)
    n_points = math.prod(len(levels) for levels in grid.values())  # before building any of them
    per_point = samples + (search.budget if search else 0)
    if n_points * per_point > MAX_RUNS:
        what = f"({samples} samples + a search budget of {search.budget})" if search else f"{samples} samples"
        raise StudyError(f"{n_points:,} grid points x {what} = {n_points * per_point:,} runs; allowed at "
                         f"most {MAX_RUNS:,}")
    kinds = {axis: column_kind([label for label, _ in levels]) for axis, levels in grid.items()}
    kinds.update({key: "float" if kind != "choice" else column_kind(params) for key, (kind, params) in random.items()})
    base_dict = base.to_dict()
    axes = list(grid)
    runs, draws = [], [(_seed_of(seed, j), _draws(seed, j, random)) for j in range(samples)]
    for i, point in enumerate(itertools.product(*grid.values())):
        fixed: dict[str, Any] = {}
        for _, assign in point:
            fixed.update(assign)
        for j, (run_seed, drawn) in enumerate(draws):
            values = {**fixed, **drawn}
            values.setdefault("seed", run_seed)
            shown = ", ".join(f"{k}={column_value(v)}" for k, v in values.items())[:300]
            scenario = _resolve(base_dict, values, f"study run ({shown})").to_dict()
            parameters = {axis: column_value(label, kinds[axis]) for axis, (label, _) in zip(axes, point)}
            parameters.update({k: column_value(v, kinds[k]) for k, v in drawn.items()})
            runs.append(RunSpec(run_id(scenario), i, j, int(values["seed"]), parameters, scenario))
        for corner in search.corners() if search else ():  # the search box's corners, refused as a run would be
            values = {**fixed, **corner}
            values.setdefault("seed", search.run_seed)
            shown = ", ".join(f"{k}={column_value(v)}" for k, v in values.items())[:300]
            _resolve(base_dict, values, f"search run ({shown})")
    return Study(name=name, description=description, base=base, samples=samples, seed=seed, overrides=tuple(overrides),
                 batch=batch, grid=grid, random=random, pass_rule=pass_rule, runs=tuple(runs), source=dict(raw),
                 pareto=pareto, search=search)


def _pareto(value: Any, outputs: Sequence[str]) -> tuple[str, ...]:
    """`pareto = [x, y]`: two different metrics of PARETO_METRICS or e_max_<o>_deg, e_max_from_1s_<o>_deg,
    e_rms_<o>_deg of the base's outputs; () where the key is absent."""
    if value is None:
        return ()
    allowed = PARETO_METRICS + tuple(f"{m}_{o}_deg" for m in ("e_max", "e_max_from_1s", "e_rms") for o in outputs)
    if (not isinstance(value, list) or len(value) != 2 or value[0] == value[1]
            or not all(isinstance(v, str) and v in allowed for v in value)):
        raise StudyError(f"pareto: expected two different metrics [x, y] of {', '.join(allowed)}; got {value!r}"[:600])
    return tuple(value)


def shipped_studies() -> list[str]:
    """The names of the study files shipped with the package (`jsb-npc study NAME` flies one)."""
    return sorted(p.name.removesuffix(".toml") for p in files("jsb_npc.studies.shipped").iterdir()
                  if p.name.endswith(".toml"))


def load_study_file(path: str | Path) -> Study:
    """Read and validate a study file, or a shipped study by name (where no such file exists)."""
    if not Path(path).exists() and str(path) in shipped_studies():
        shipped = files("jsb_npc.studies.shipped") / f"{path}.toml"
        return parse_study(read_toml(shipped), None)
    return parse_study(read_toml_file(path, "study file", StudyError), Path(path).resolve().parent)


def grid_labels(study: Study) -> Sequence[str]:
    """The grid's axis names (the columns that identify a grid point)."""
    return list(study.grid)
