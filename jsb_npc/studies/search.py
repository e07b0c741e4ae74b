"""The worst-case search of a study (`[search]`): scipy's differential evolution over the bounds of the study's
random keys, one search per grid point, each generation's evaluations flown as one Dask map, every evaluation a
stored row (`origin = "search"`, its `generation`) like a Monte Carlo run.

- Space: every `uniform` random key over [low, high]; every `choice` key as an integer dimension over its list
  (DE's `integrality`); a `normal` key is refused (it has no bounds). Grid axes stay axes: one search per grid
  point, all from the same seed (the same first population at every point).
- Objective: `severity` (default) is the largest e_max over its [pass] bound (1 deg without one), + 1e6 for a run
  that did not end ok, the summary's ranking of the worst runs; or any metric column (`maximize = true|false`),
  + 1e6 for a run that did not end ok (a missing value counts as 0 there, and as -1e6 in a run that ended ok).
- Budget: B runs per grid point = population P x generations G, P = clamp(B // 5, 5, 10 N) (N searched keys: at
  least five generations when B allows, DE's usual 10 N members at most), G = B // P, then P = B // G; DE's
  `maxiter = G - 1` (the first population is one generation), `tol = atol = 0` (it stops early only when every
  member has the same value), no polishing (its evaluations would be serial and beyond the budget). At most
  G - 1 of the budget is left unflown.
- Bounds: DE moves in the box widened by a quarter of each uniform range on each side and every vector is clipped
  to the range (projected), so the bounds and corners, where worst cases often lie, are flown exactly; a
  projected vector met before is taken from the stored rows, not flown again.
- Turbulence and sensor noise: every evaluation flies one realisation, the scenario seed
  SeedSequence(seed, spawn_key=(SEARCH_STREAM,)), so the objective is a function of the searched values (unless
  `seed` is itself a grid axis or a `choice` random key, which is then an axis or searched like any other).
- Resume: each search is replayed from its seed; an evaluation whose run (by id: the hash of its resolved
  scenario) is stored takes the stored row instead of flying, and DE, given the same values, asks the same next
  generation, so a rerun after a kill flies only what is missing and ends with the same rows.

Running the searches (the solvers, the Dask maps, the stored rows, the summary's section) is `search_run`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping, Sequence

import numpy as np

from ..aircraft.names import CONTROL_NAMES
from ..analysis.certificate_metrics import CERTIFICATE_ROW, RENAMED_ROW_COLUMNS
from ..scenario.fields import ScenarioError, boolean, choice, table, text, whole
from ..scenario.schema import MAX_SEED

__all__ = ["Search", "parse_search", "objective_names", "badness", "population_and_generations", "METHODS",
           "SEARCH_KEYS", "SEVERITY", "MIN_BUDGET", "DEFAULT_BUDGET", "PENALTY", "SEARCH_STREAM"]

SEARCH_KEYS = ("method", "objective", "maximize", "budget", "seed")
METHODS = ("differential-evolution",)
#: the default objective: the largest e_max over its [pass] bound (summary.severity)
SEVERITY = "severity"
#: the least budget: two generations of DE's least population (5)
MIN_BUDGET = 10
#: the budget of a study without Monte Carlo samples to match (or fewer than MIN_BUDGET)
DEFAULT_BUDGET = 100
#: added to the objective of a run that did not end ok (as the summary's severity does)
PENALTY = 1e6
#: the spawn key of the scenario seed every evaluation flies and of DE's generator (apart from the Monte Carlo
#: samples' streams, whose first spawn key is the sample number)
SEARCH_STREAM = 0x5EA5C4
_MAX_POPULATION_PER_KEY = 10


@dataclass(frozen=True)
class Search:
    """A parsed [search]: how, what for, over which keys, and how the budget maps to DE."""

    method: str
    objective: str
    maximize: bool
    budget: int
    seed: int
    #: the searched random keys, their kinds ("uniform" or "choice") and parameters ((low, high) or the values)
    keys: tuple[str, ...]
    kinds: tuple[str, ...]
    params: tuple[tuple, ...]
    population: int
    generations: int

    @property
    def evaluations(self) -> int:
        """Runs each search flies (population x generations, at most the budget)."""
        return self.population * self.generations

    @property
    def run_seed(self) -> int:
        """The scenario seed (turbulence, sensor noise) of every evaluation."""
        return int(np.random.SeedSequence(self.seed, spawn_key=(SEARCH_STREAM,)).generate_state(1)[0]) & MAX_SEED

    def bounds(self) -> list[tuple[float, float]]:
        """DE's bounds: [low, high] of a uniform key, [0, n - 1] (an index, integral) of a choice key."""
        return [p if k == "uniform" else (0, len(p) - 1) for k, p in zip(self.kinds, self.params)]

    def corners(self) -> list[dict[str, Any]]:
        """The scenario values at the box's two corners: every key at its low end, then every key at its high end."""
        bounds = np.array(self.bounds(), dtype=float)
        return [self.values(bounds[:, 0]), self.values(bounds[:, 1])]

    def values(self, x: Sequence[float]) -> dict[str, Any]:
        """The scenario values of DE's vector x."""
        return {key: float(v) if kind == "uniform" else params[int(round(v))]
                for key, kind, params, v in zip(self.keys, self.kinds, self.params, x)}


def objective_names(outputs: Sequence[str]) -> list[str]:
    """The metric columns an objective may name (every deterministic number of runs.metrics.metrics_row)."""
    per_output = [f"{m}_{o}_deg" for m in ("e_max", "e_max_from_1s", "e_rms") for o in outputs]
    per_control = [f"{m}_{c}_deg" for m in ("u_max", "surface_max") for c in CONTROL_NAMES]
    return [SEVERITY, *per_output, *per_control, *CERTIFICATE_ROW.values(), "t_end_s",
            "steps", "t_at_limit_s", "speed_change_pct", "V0_fps", "V_min_fps", "V_end_fps", "dV_end_pct",
            "qbar_min_psf", "nz_max_g"]


def population_and_generations(budget: int, searched: int) -> tuple[int, int]:
    """(population P, generations G) of a budget of runs over `searched` varying keys (see the module's text)."""
    population = min(max(budget // 5, 5), max(5, _MAX_POPULATION_PER_KEY * searched))
    generations = budget // population
    return budget // generations, generations


def parse_search(raw: Any, random: Mapping[str, tuple[str, tuple]], outputs: Sequence[str], seed: int,
                 samples: int = 0) -> Search:
    """[search] validated against the study's random keys; ScenarioError (spec: StudyError) in one line naming the
    key otherwise. The budget defaults to the Monte Carlo `samples` (the same budget) when they are at least
    MIN_BUDGET, else to DEFAULT_BUDGET."""
    raw = table("search", raw, SEARCH_KEYS)
    method = choice("search.method", raw.get("method", METHODS[0]), METHODS)
    names = objective_names(outputs)
    objective = text("search.objective", raw.get("objective", SEVERITY), max_length=200)
    objective = RENAMED_ROW_COLUMNS.get(objective, objective)  # an earlier version's name (a stored study's too)
    if objective not in names:
        raise ScenarioError(f"search.objective: {objective[:80]!r} is not a metric; allowed: {', '.join(names)}")
    maximize = boolean("search.maximize", raw.get("maximize", True))
    if objective == SEVERITY and not maximize:
        raise ScenarioError("search.maximize: the default objective severity is always maximised (the worst case); "
                            "give maximize = false with a metric objective")
    default = samples if samples >= MIN_BUDGET else DEFAULT_BUDGET
    budget = whole("search.budget", raw.get("budget", default), MIN_BUDGET, 1_000_000)
    search_seed = whole("search.seed", raw.get("seed", seed), 0, MAX_SEED)
    if not random:
        raise ScenarioError("search: the study has no [random] keys to search over; give uniform (or choice) keys")
    for key, (kind, _) in random.items():
        if kind == "normal":
            raise ScenarioError(f"search: random key {key!r} is normal, which has no bounds to search within; give it "
                                "{ uniform = [low, high] } or { choice = [...] }, or drop [search]")
    keys = tuple(random)
    kinds = tuple(random[k][0] for k in keys)
    params = tuple(random[k][1] for k in keys)
    varying = sum((p[0] < p[1]) if k == "uniform" else len(p) > 1 for k, p in zip(kinds, params))
    if not varying:
        raise ScenarioError("search: no random key has a range to search (every uniform has low = high, every choice "
                            "one value)")
    population, generations = population_and_generations(budget, varying)
    return Search(method, objective, maximize, budget, search_seed, keys, kinds, params, population, generations)


def badness(row: Mapping[str, Any], study) -> float:
    """How bad a run is by the search's objective (larger is worse): severity, or the metric (negated when
    minimised), + PENALTY unless the run ended ok."""
    from .tasks import severity

    search = study.search
    failed = row.get("status") != "ok"
    if search.objective == SEVERITY:
        bounds = tuple(study.pass_rule.get("e_max_deg", (1.0,) * len(study.outputs)))
        return severity(row, study.outputs, bounds)
    value = row.get(search.objective, math.nan)
    value = float(value) if isinstance(value, (int, float, np.number)) and not isinstance(value, bool) else math.nan
    value = value if search.maximize else -value
    if not math.isfinite(value):
        value = 0.0 if failed else -PENALTY
    return value + PENALTY * failed
