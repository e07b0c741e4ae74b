"""The study file: a base scenario, a full-factorial [grid] and Monte Carlo [random] variables over any scenario key
(the --set syntax), a pass rule, and every run it resolves to.

Each run is (grid point, sample). Sample j draws every random variable from its own stream,
SeedSequence(seed, spawn_key=(j, crc32(key))), and gets the scenario seed (JSBSim's turbulence seed) from
SeedSequence(seed, spawn_key=(j,)): the same draws and the same turbulence at every grid point (common random numbers,
so grid points are compared on the same realisations), and adding a key leaves the others' draws alone. A run's id
is a hash of its resolved scenario (which holds its seed), so the same run has the same id in any study.

The runs are planned in bulk when the study is read, before anything is flown or written (plan.build_plan): each
grid point is validated with the random keys at both ends of their draws, and a study that would be refused there is
refused in one line naming the grid point, the values and the key; every run's id is computed without resolving it.
A Study holds the plan, not the runs: `Study.scenario(id)` resolves one, `Study.runs` every one (for small studies).
A `[search]`'s runs are not planned (studies.search_run picks them as it goes; `Study.search_scenario(row)` resolves
a stored one); the box's corners are resolved at every grid point when the study is read.
"""

from __future__ import annotations

import json
import math
import zlib
from dataclasses import dataclass, field
from importlib.resources import files
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from ..errors import UserError
from ..plants.options import PLANT_MODELS
from ..scenario.fields import ScenarioError, choice, number, per_output, table, text, whole
from ..scenario.overrides import apply_overrides, set_key
from ..scenario.schema import MAX_SEED, Scenario, check_name, parse_scenario
from ..scenario.shipped import case_names, load_case
from ..toml_io import read_toml, read_toml_file
from .plan import Plan, build_plan, run_id
from .plan import run_id as run_id_of

__all__ = ["shipped_studies", "Study", "RunSpec", "StudyError", "parse_study", "load_study_file", "run_id", "DISTRIBUTIONS",
           "MAX_RUNS", "column_value", "column_kind", "grid_labels", "RESERVED_COLUMNS", "is_reserved_column",
           "resolve_assignments"]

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
    source: Mapping[str, Any] = field(repr=False, default_factory=dict)
    #: column -> its kind (column_kind) for every grid axis and random key
    kinds: Mapping[str, str] = field(repr=False, default_factory=dict)
    #: every run's id, grid point, sample and seed, and the draws (plan.build_plan)
    plan: Plan | None = field(repr=False, default=None)
    #: (x, y): two metrics, both minimised, whose trade the summary draws (`pareto = [x, y]`; () for none)
    pareto: tuple[str, ...] = ()
    #: the worst-case search ([search], studies.search.Search), or None
    search: Any = None

    def __len__(self) -> int:
        return len(self.plan)

    @property
    def ids(self) -> list[str]:
        return self.plan.ids

    def point(self, grid_point: int) -> tuple[tuple[Any, Mapping[str, Any]], ...]:
        """The levels (label, assignments) of grid point `grid_point`, one per axis (the last axis fastest)."""
        return _point_levels(self.grid, grid_point)

    def point_cells(self, grid_point: int) -> dict[str, Any]:
        """The grid axes' table cells of grid point `grid_point`."""
        return {axis: column_value(label, self.kinds[axis]) for axis, (label, _) in zip(self.grid, self.point(grid_point))}

    def point_values(self, grid_point: int) -> dict[str, Any]:
        """The keys grid point `grid_point` sets, in axis order."""
        return _point_values(self.grid, grid_point)

    def drawn(self, sample: int) -> dict[str, Any]:
        """Sample `sample`'s value of every random key."""
        return {k: (params[int(self.plan.draws[k][sample])] if kind == "choice" else float(self.plan.draws[k][sample]))
                for k, (kind, params) in self.random.items()}

    def values_at(self, grid_point: int, sample: int) -> dict[str, Any]:
        """Every key run (grid_point, sample) sets on the base, drawn for that run alone (no plan needed)."""
        values = {**self.point_values(grid_point), **_draws(self.seed, sample, self.random)}
        values.setdefault("seed", _seed_of(self.seed, sample))
        return values

    def scenario_at(self, grid_point: int, sample: int) -> Scenario:
        """The resolved scenario of run (grid_point, sample)."""
        return resolve_assignments(self.base.to_dict(), self.values_at(grid_point, sample),
                                   f"study grid point {grid_point} sample {sample}")

    def planned_run(self, index: int) -> tuple:
        """Run `index` (its position in the plan) as tasks.fly_batch takes it: (id, grid point, sample, seed, draws,
        the draws' table cells)."""
        g, j = int(self.plan.grid_point[index]), int(self.plan.sample[index])
        drawn = self.drawn(j)
        return (self.plan.ids[index], g, j, int(self.plan.seed[index]), drawn,
                {k: column_value(v, self.kinds[k]) for k, v in drawn.items()})

    def values(self, index: int) -> dict[str, Any]:
        """Every key run `index` (its position in the plan) sets on the base: the grid point's, the draws, the seed."""
        values = {**self.point_values(int(self.plan.grid_point[index])), **self.drawn(int(self.plan.sample[index]))}
        values.setdefault("seed", int(self.plan.seed[index]))
        return values

    def index_of(self, run_id: str) -> int:
        """The position in the plan of the run `run_id`; StudyError naming it if the study has no such run."""
        found = self.__dict__.get("_index")
        if found is None:
            found = {r: i for i, r in enumerate(self.plan.ids)}
            object.__setattr__(self, "_index", found)
        if not isinstance(run_id, str) or run_id not in found:
            raise StudyError(f"--id {str(run_id)[:80]!r}: no run of study {self.name!r} has this id "
                             f"({len(self):,} runs; the ids are in runs-plan.parquet and the results' id column)")
        return found[run_id]

    def scenario(self, run_id: str) -> Scenario:
        """The resolved scenario of run `run_id` (what its worker flew): `run_scenario` on it reruns it bit for bit."""
        return self._checked(self.values(self.index_of(run_id)), run_id, "study run")

    def search_scenario(self, row: Mapping[str, Any]) -> Scenario:
        """The resolved scenario of a stored search row (a run not in the plan: its grid point, seed and searched
        values from the row), checked: its id is the row's; StudyError naming the id otherwise."""
        drawn = {}
        for key, kind, params in zip(self.search.keys, self.search.kinds, self.search.params):
            cell = row[key]
            if kind == "uniform":
                drawn[key] = float(cell)
            else:
                column = column_kind(params)
                drawn[key] = next(p for p in params if column_value(p, column) == cell)
        values = {**self.point_values(int(row["grid_point"])), **drawn}
        values.setdefault("seed", int(row["seed"]))
        return self._checked(values, row["id"], "search run")

    def _checked(self, values: Mapping[str, Any], run_id: str, what: str) -> Scenario:
        """The base with `values` resolved, checked to be run `run_id` (a changed package, or a bug: never the
        wrong run); StudyError naming the id otherwise."""
        scenario = resolve_assignments(self.base.to_dict(), values, f"{what} {run_id}")
        if (got := run_id_of(scenario.to_dict())) != run_id:
            raise StudyError(f"--id {str(run_id)[:80]!r}: this version of jsb-npc resolves that {what} to another "
                             f"scenario (id {got}); rerun the study with it")
        return scenario

    def parameters(self, index: int) -> dict[str, Any]:
        """Run `index`'s varied values as table cells (grid axes, then random keys)."""
        cells = self.point_cells(int(self.plan.grid_point[index]))
        cells.update({k: column_value(v, self.kinds[k]) for k, v in self.drawn(int(self.plan.sample[index])).items()})
        return cells

    @property
    def runs(self) -> tuple[RunSpec, ...]:
        """Every run resolved, as RunSpec (2 ms a run: for small studies and tests; the engine never needs it)."""
        found = self.__dict__.get("_runs")
        if found is None:
            base = self.base.to_dict()
            found = tuple(RunSpec(run_id, int(self.plan.grid_point[i]), int(self.plan.sample[i]), int(self.plan.seed[i]),
                                  self.parameters(i),
                                  resolve_assignments(base, self.values(i), f"study run {run_id}").to_dict())
                          for i, run_id in enumerate(self.plan.ids))
            object.__setattr__(self, "_runs", found)
        return found

    @property
    def grid_points(self) -> int:
        return math.prod(len(levels) for levels in self.grid.values()) if self.grid else 1

    @property
    def outputs(self) -> tuple[str, ...]:
        return self.base.outputs

    def _pass_bounds(self) -> list[tuple[str, float]]:
        """(metric column, its bound) of every [pass] rule and output."""
        return [(f"{metric[: -len('_deg')]}_{output}_deg", bound) for metric, bounds in self.pass_rule.items()
                for output, bound in zip(self.outputs, bounds)]

    def passes(self, row: Mapping[str, Any]) -> bool:
        """A run passes when it ended ok and every output's error is within the [pass] bounds (NaN fails)."""
        return row.get("status") == "ok" and all(row.get(c, math.nan) <= b for c, b in self._pass_bounds())

    def passes_all(self, frame) -> np.ndarray:
        """`passes` of every row of the DataFrame `frame` at once."""
        ok = np.array(frame["status"] == "ok", dtype=bool) if "status" in frame else np.zeros(len(frame), bool)
        for column, bound in self._pass_bounds():
            if column not in frame:
                return np.zeros(len(frame), bool)
            with np.errstate(invalid="ignore"):
                ok &= frame[column].to_numpy(dtype=float) <= bound  # NaN fails
        return ok


def _point_levels(grid: Mapping[str, tuple], grid_point: int) -> tuple[tuple[Any, Mapping[str, Any]], ...]:
    """The levels (label, assignments) of grid point `grid_point`, one per axis (the last axis fastest)."""
    levels, rest = [], int(grid_point)
    for axis in reversed(list(grid)):
        rest, i = divmod(rest, len(grid[axis]))
        levels.append(grid[axis][i])
    return tuple(reversed(levels))


def _point_values(grid: Mapping[str, tuple], grid_point: int) -> dict[str, Any]:
    """The keys grid point `grid_point` sets, in axis order."""
    fixed: dict[str, Any] = {}
    for _, assign in _point_levels(grid, grid_point):
        fixed.update(assign)
    return fixed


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


def resolve_assignments(base: dict, assignments: Mapping[str, Any], where: str) -> Scenario:
    """The scenario of `base` (a scenario's dict) with the dotted-key `assignments` set, validated; a bad one is a
    one-line error naming `where` (a study run, a search run)."""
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


def parse_study(raw: Mapping[str, Any], folder: Path | None = None, base: Scenario | None = None,
                plan: bool = True, planning: Callable[[int], None] | None = None) -> Study:
    """Validate a study's TOML data and plan every run (relative paths from `folder`): each grid point validated,
    every run's id (plan.build_plan). `base`: the resolved base scenario (the study folder's own, with `plant` and
    `set` applied already) instead of reading `base`; `plan` False: no plan (Study.values_at resolves one run);
    `planning(n)` is told the number of planned runs before they are planned (a million take some 10 s)."""
    given = base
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
        if given is not None:
            base = given
        else:
            try:
                base = load_case(base_name)
            except ScenarioError as exc:
                raise StudyError(f"base {str(raw['base'])[:200]!r}: {exc}") from None
            if "plant" in raw:  # the plant first, then the keys set on it (as `run --plant ... --set ...`)
                base = base.for_plant(choice("plant", raw["plant"], PLANT_MODELS))
            if overrides:  # each entry applied alone, so that an error names it (set[0] 'key')
                data = base.to_dict()
                for i, assignment in enumerate(overrides):
                    data = apply_overrides(data, [assignment], f"set[{i}]")
                base = parse_scenario(data)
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
    if (search and search.objective.startswith("certificate_") and not base.analysis.certificate
            and "analysis.certificate" not in grid_keys):
        raise StudyError(f"search.objective: {search.objective} is computed only where analysis.certificate = true; "
                         "set it (set = [\"analysis.certificate=true\"]) or search another metric")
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
    def resolved(values, where):
        return resolve_assignments(base_dict, values, where).to_dict()

    if plan and planning is not None:
        planning(n_points * samples)
    planned = build_plan(grid, random, samples, seed, MAX_SEED, resolved) if plan else None
    if planned is not None:
        _refuse_repeated_runs(planned, grid)
    if search and plan:  # the search box's corners at every grid point, refused as a run would be
        for g in range(n_points):
            for corner in search.corners():
                values = {**_point_values(grid, g), **corner}
                values.setdefault("seed", search.run_seed)
                shown = ", ".join(f"{k}={column_value(v)}" for k, v in values.items())[:300]
                resolve_assignments(base_dict, values, f"search run ({shown})")
    return Study(name=name, description=description, base=base, samples=samples, seed=seed, overrides=tuple(overrides),
                 batch=batch, grid=grid, random=random, pass_rule=pass_rule, source=dict(raw), kinds=kinds, plan=planned,
                 pareto=pareto, search=search)


def _refuse_repeated_runs(plan: Plan, grid: Mapping[str, tuple]) -> None:
    """StudyError naming the first two runs of `plan` that are one run (the same resolved scenario, so the same id):
    the study would store one row for both and never be complete."""
    if len(set(plan.ids)) == len(plan.ids):
        return

    def where(i: int) -> str:
        g = int(plan.grid_point[i])
        shown = ", ".join(f"{k}={column_value(v)}" for k, v in _point_values(grid, g).items())[:200]
        return f"grid point {g}" + (f" ({shown})" if shown else "") + f" sample {int(plan.sample[i])}"

    first: dict[str, int] = {}
    for index, run in enumerate(plan.ids):
        if first.setdefault(run, index) != index:
            raise StudyError(f"study: {where(first[run])} and {where(index)} are one run (the same scenario): every "
                             "run must differ (levels written alike, such as 10 and 10.0; a key that replaces "
                             "another, such as controller.q over controller.q0; samples that draw nothing, under a "
                             "grid axis over seed)")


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


def load_study_file(path: str | Path, planning: Callable[[int], None] | None = None) -> Study:
    """Read and validate a study file, or a shipped study by name (where no such file exists); `planning` as
    parse_study's."""
    if not Path(path).exists():
        if str(path) in shipped_studies():
            return parse_study(read_toml(files("jsb_npc.studies.shipped") / f"{path}.toml"), None, planning=planning)
        raise StudyError(f"study file {str(path)[:200]!r} does not exist; the shipped studies, by name: "
                         f"{', '.join(shipped_studies())}")
    return parse_study(read_toml_file(path, "study file", StudyError), Path(path).resolve().parent, planning=planning)


def grid_labels(study: Study) -> Sequence[str]:
    """The grid's axis names (the columns that identify a grid point)."""
    return list(study.grid)
