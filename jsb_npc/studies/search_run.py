"""Running a study's worst-case search (studies.search defines it): one differential evolution per grid point, each
generation flown as one Dask map, every evaluation stored as a row; the comparison with Monte Carlo and the
summary's section.

The client drives the searches: each runs scipy's solver in a thread of its own whose map-like `workers` callable
hands the generation to the client and waits; the client answers from the stored rows or flies what is missing as
one map of batch tasks, writes each batch as a Parquet part as it finishes, and answers when the generation is
complete. All disk and Dask work is in the calling thread.

A search's runs are not in the study's plan (runs-plan.parquet): DE picks their values as it goes. The client
resolves each (a generation at a time) for its id, then sends it in the plan's batch form (tasks.fly_batch: the
base, the grid point's keys, the run's values and seed), so the workers resolve it again as they do the plan's.
`jsb-npc run --study DIR --id ID` finds a search run in the stored rows (Study.search_scenario).
"""

from __future__ import annotations

import math
import queue
import threading
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from .search import PENALTY, SEARCH_STREAM, SEVERITY, Search, badness
from .spec import column_kind, column_value, resolve_assignments, run_id as scenario_id
from .tasks import batch_of, fly_batch

__all__ = ["SearchOutcome", "run_searches", "comparison", "search_blocks", "WIDENING"]

#: DE's box: each uniform range widened by this fraction of its width on each side, each vector then clipped to
#: the range (measured on the paper plant, 6 seeds each: 2 and 6 keys, budgets 40 and 100, the worst found was
#: above Monte Carlo's of the same budget in 18 of 18 searches, against 15 of 18 without widening)
WIDENING = 0.25
_SEARCHES_AT_ONCE = 64  # solver threads alive at once (each only waits for its generation)


def _points(study) -> list[tuple[dict[str, Any], dict[str, Any]]]:
    """Per grid point: (the keys it sets, its axis values as table cells)."""
    return [(study.point_values(g), study.point_cells(g)) for g in range(study.grid_points)]


class _Resolver:
    """Runs of a search: DE's vectors at a grid point as resolved runs (their ids), and as fly_batch's tasks.

    A search's runs are not in the study's plan (DE chooses their values as it goes); the client resolves each one
    (a generation at a time: a few ms a run) for its id, which says whether it is stored already, and sends the
    workers the same batch form as the plan's runs (the base, the grid point's keys, the run's values and seed), from
    which they resolve it again: the same scenario, so the same id."""

    def __init__(self, study):
        self.study, self.search = study, study.search
        self.base = study.base.to_dict()
        self.points = _points(study)
        random = study.random
        self.kinds = {k: "float" if kind != "choice" else column_kind(p) for k, (kind, p) in random.items()}

    def item(self, grid_point: int, sample: int, x: Sequence[float]) -> dict:
        """DE's vector x at a grid point (`sample`: the evaluation's index in its search) as a run: its id, grid
        point, sample, seed, the searched keys' values and their table cells, and its resolved scenario."""
        fixed, _ = self.points[grid_point]
        drawn = self.search.values(x)
        values = {**fixed, **drawn}
        values.setdefault("seed", self.search.run_seed)
        shown = ", ".join(f"{k}={column_value(v)}" for k, v in values.items())[:300]
        scenario = resolve_assignments(self.base, values, f"search run ({shown})").to_dict()
        return {"id": scenario_id(scenario), "grid_point": grid_point, "sample": sample, "seed": int(values["seed"]),
                "drawn": drawn, "cells": {k: column_value(v, self.kinds[k]) for k, v in drawn.items()},
                "scenario": scenario}

    def planned(self, index: int) -> dict:
        """The study's planned (Monte Carlo) run `index` as an item (no scenario: the worker resolves it)."""
        run, g, j, seed, drawn, cells = self.study.planned_run(index)
        return {"id": run, "grid_point": g, "sample": j, "seed": seed, "drawn": drawn, "cells": cells}

    def batch(self, items: Sequence[Mapping[str, Any]]) -> dict:
        """tasks.fly_batch's task of these items: the base, their grid points' keys and cells, and per run (id,
        grid point, sample, seed, values, their cells)."""
        return batch_of(self.base, self.points.__getitem__,
                        [(item["id"], item["grid_point"], item["sample"], item["seed"], item["drawn"], item["cells"])
                         for item in items])


class _Stopped(Exception):
    """The client stopped a search (a batch of its generation was lost, or the study ended)."""


@dataclass
class _Point:
    """One grid point's search as it goes: its solver thread, its evaluations [(generation, sample, id)] and the
    runs asked of it so far (the same, and a generation still flying)."""

    grid_point: int
    thread: threading.Thread | None = None
    reply: queue.Queue = field(default_factory=queue.Queue)
    evaluations: list = field(default_factory=list)
    asked: list = field(default_factory=list)
    generation: int = 0
    result: Any = None
    stopped: bool = False
    #: (badness, id, item) of the worst evaluation so far (ties: the smaller id)
    worst: tuple | None = None


def _evolve(search: Search, ask: Callable[[list], list]):
    """scipy's differential evolution of `search`, maximising the objective; `ask(xs)` gives a generation's
    objective values (raises _Stopped to end it). DE moves in the box widened by WIDENING on each side of every
    uniform range, and each vector is projected onto the range (clipped), so that the bounds, where worst cases
    often lie, are reached exactly rather than approached."""
    from scipy.optimize import differential_evolution
    from scipy.stats import qmc

    rng = np.random.default_rng(np.random.SeedSequence(search.seed, spawn_key=(SEARCH_STREAM, 1)))
    bounds = np.array(search.bounds(), dtype=float)
    integral = np.array([k == "choice" for k in search.kinds])
    width = np.where(integral, 0.0, WIDENING * (bounds[:, 1] - bounds[:, 0]))
    wide = np.stack([bounds[:, 0] - width, bounds[:, 1] + width], axis=1)
    lo = np.where(integral, wide[:, 0] - 0.5, wide[:, 0])  # an index: each value's half-unit around it
    hi = np.where(integral, wide[:, 1] + 0.5, wide[:, 1])
    init = lo + qmc.LatinHypercube(d=len(bounds), rng=rng).random(search.population) * (hi - lo)

    def generation(_func, xs):
        return [-v for v in ask([np.clip(np.array(x, dtype=float), bounds[:, 0], bounds[:, 1]) for x in xs])]

    return differential_evolution(_never, wide, strategy="best1bin", maxiter=search.generations - 1, tol=0.0,
                                  atol=0.0, mutation=(0.5, 1.0), recombination=0.7, rng=rng, polish=False,
                                  init=init, updating="deferred", workers=generation,
                                  integrality=integral if integral.any() else None)


def _never(x):  # the objective DE is given; the map-like callable answers in its place
    raise AssertionError("evaluated outside the search's map")


@dataclass
class SearchOutcome:
    """What run_searches did: per grid point its evaluations [(generation, sample, id)] in DE's order, whether it
    ran to its end, the stored rows by id, the runs flown now, the evaluations answered from stored rows instead
    (stored by an earlier invocation, or a run met before), the runs of lost batches, the worst runs' kept folders,
    and the comparison with the Monte Carlo rows (`comparison`, computed once: the line, the kept folders and the
    summary's section read it)."""

    search: Search
    evaluations: dict[int, list]
    finished: dict[int, bool]
    rows: dict[str, dict]
    flown: int = 0
    replayed: int = 0
    lost: int = 0
    kept: dict[str, Path] = field(default_factory=dict)
    compared: Any = None

    @property
    def ids(self) -> set[str]:
        return {run_id for evaluations in self.evaluations.values() for _, _, run_id in evaluations}

    def table(self):
        """The search's stored rows (one per run), in grid point and evaluation order."""
        import pandas as pd

        seen, records = set(), []
        for point in sorted(self.evaluations):
            for _, _, run_id in self.evaluations[point]:
                if run_id not in seen and run_id in self.rows:
                    seen.add(run_id)
                    records.append(self.rows[run_id])
        return pd.DataFrame(records)


def run_searches(study, study_dir: Path, connect: Callable[[], tuple], batch_size: Callable[[int, int], int],
                 save_runs: str = "none", code: str = "", verbose: bool = True, mc_table=None) -> SearchOutcome:
    """Run (or replay and finish) the study's search at every grid point on the cluster `connect()` gives (client,
    worker threads; called when a run must fly, so that a replay needs none), `batch_size(runs, workers)` runs a
    task (engine.batch_size); every evaluation flown is
    stored as a row with origin "search" and its generation (with --save-runs all its folder first). Given the
    study's Monte Carlo rows (`mc_table`), keeps worst/<id>/ of the search's worst run and of the Monte Carlo worst
    of the same budget at each grid point."""
    from tqdm import tqdm

    from .store import read_rows, write_search_runs

    search = study.search
    resolver = _Resolver(study)
    # every stored run answers for its id, a Monte Carlo run's too (a run is flown once and keeps its first row:
    # flown again for the search, its part replaced the Monte Carlo one of the same ids)
    rows = {row["id"]: row for row in read_rows(study_dir).to_dict("records")}
    points = {i: _Point(i) for i in range(len(resolver.points))}
    events: queue.Queue = queue.Queue()
    outcome = SearchOutcome(search, {}, {}, rows)
    keep = "all" if save_runs == "all" else "none"
    refold = save_runs == "all"
    waiting = list(points)  # not started yet
    live: set[int] = set()
    requests: dict[int, dict] = {}  # grid point -> {"items", "missing", "lost"}
    futures: dict = {}
    bar = tqdm(total=len(points) * search.evaluations, desc=f"{study.name} search", unit="run",
               disable=None if verbose else True, dynamic_ncols=True)

    def start_more() -> None:
        while waiting and len(live) < _SEARCHES_AT_ONCE:
            point = points[waiting.pop(0)]
            point.thread = threading.Thread(target=_solve, args=(search, point, events), daemon=True,
                                            name=f"jsb-npc-search-{point.grid_point}")
            live.add(point.grid_point)
            point.thread.start()

    def answer(point: _Point) -> None:
        request = requests.pop(point.grid_point)
        if request["lost"]:
            point.stopped = True
            point.reply.put(None)
            return
        values = [badness(rows[item["id"]], study) for item in request["items"]]
        for item, value in zip(request["items"], values):
            point.evaluations.append((point.generation, item["sample"], item["id"]))
            if point.worst is None or (-value, item["id"]) < (-point.worst[0], point.worst[1]):
                point.worst = (value, item["id"], item)
        point.generation += 1
        bar.update(len(request["items"]))
        point.reply.put(values)

    def fly(point: _Point, missing: list[dict]) -> None:
        client, workers = connect()
        size = batch_size(len(missing), workers)
        batches = [missing[i:i + size] for i in range(0, len(missing), size)]
        generation = point.generation
        # unique per search and generation: two grid points that resolve to the same run fly it each
        keys = [f"jsb-npc-{study.name}-search-{point.grid_point}-{generation}-{batch[0]['id']}-{len(batch)}"
                for batch in batches]
        tasks = [resolver.batch(batch) for batch in batches]
        for batch, future in zip(batches, client.map(fly_batch, tasks, keep=keep, pure=False, key=keys)):
            futures[future] = (point, generation, batch)
            future.add_done_callback(lambda f: events.put(("batch", f, None)))

    start_more()
    try:
        while live:
            kind, first, payload = events.get()
            if kind == "ask":
                point = points[first]
                base = len(point.evaluations)
                items = [resolver.item(point.grid_point, base + k, x) for k, x in enumerate(payload)]
                point.asked += [(point.generation, item["sample"], item["id"]) for item in items]
                missing = list({item["id"]: item for item in items if item["id"] not in rows
                                or (refold and not (study_dir / "run-folders" / item["id"]).is_dir())}.values())
                requests[point.grid_point] = {"items": items, "missing": len(missing), "lost": False}
                if missing:
                    fly(point, missing)
                else:
                    answer(point)
            elif kind == "batch":
                point, generation, batch = futures.pop(first)
                request = requests[point.grid_point]
                try:
                    flown_rows, results = first.result()
                except Exception as exc:  # noqa: BLE001 - a batch Dask gave up on: this search stops here
                    request["lost"] = True
                    outcome.lost += len(batch)
                    if verbose:
                        tqdm.write(f"study {study.name}: a batch of {len(batch)} search runs was lost "
                                   f"({type(exc).__name__}); the search at grid point {point.grid_point} stops, a "
                                   "rerun goes on from there")
                else:
                    _store(study, study_dir, flown_rows, results, batch, generation, code, rows)
                    outcome.flown += len(flown_rows)
                request["missing"] -= len(batch)
                if request["missing"] == 0:
                    answer(point)
            else:  # "done" or "failed"
                point = points[first]
                live.discard(first)
                if kind == "failed":
                    raise payload
                point.result = payload
                start_more()
    finally:
        bar.close()
        for future in futures:
            future.cancel()
        for point in points.values():  # a solver still waiting for its generation ends
            if point.thread is not None and point.thread.is_alive():
                point.reply.put(None)
        for point in points.values():
            if point.thread is not None:
                point.thread.join(timeout=10.0)
        write_search_runs(study_dir, {i: p.asked for i, p in points.items()})  # also when stopped mid-generation
    outcome.evaluations = {i: p.evaluations for i, p in points.items()}
    outcome.replayed = sum(map(len, outcome.evaluations.values())) - outcome.flown
    outcome.finished = {i: not p.stopped and p.result is not None for i, p in points.items()}
    outcome.compared = comparison(study, outcome, mc_table)
    if mc_table is not None:
        worst_items = {i: p.worst[2] for i, p in points.items() if p.worst is not None}
        outcome.kept = _keep_worst(study, study_dir, connect, outcome.compared, worst_items)
    if verbose:
        print(f"study {study.name}: search: {_sentence(outcome)}", flush=True)
    return outcome


def _keep_worst(study, study_dir: Path, connect, compared, search_items: Mapping[int, dict]) -> dict[str, Path]:
    """worst/<id>/ of each grid point's worst run found by the search and of its Monte Carlo worst of the same
    budget (flown once more for their histories, as one map, unless their folder is there), without the figure."""
    from ..runs.folder import save_run

    resolver = _Resolver(study)
    planned = set(study.ids)
    items = {}
    for _, row in compared.iterrows():
        point = int(row["grid_point"])
        if isinstance(row["search_id"], str) and point in search_items:
            items[row["search_id"]] = search_items[point]
        if isinstance(row["mc_id"], str) and row["mc_id"] in planned:
            items[row["mc_id"]] = resolver.planned(study.index_of(row["mc_id"]))
    folder = study_dir / "worst"
    kept = {run_id: folder / run_id for run_id in items}
    todo = [item for run_id, item in items.items() if not (folder / run_id).is_dir()]
    if todo:
        for future in connect()[0].map(fly_batch, [resolver.batch([item]) for item in todo], keep="all", pure=False,
                                       key=[f"jsb-npc-{study.name}-keep-{item['id']}" for item in todo]):
            for run_id, result in future.result()[1]:  # no figure (seconds each): jsb-npc compare draws one
                save_run(result, folder, figure=False, folder=run_id)
    return {run_id: path for run_id, path in kept.items() if path.is_dir()}


def _store(study, study_dir: Path, flown_rows, results, batch, generation: int, code: str, rows: dict) -> None:
    """Write a search batch: every run folder first (with --save-runs all), then the new rows as one part."""
    from ..runs.folder import save_run
    from .store import compact_parts, write_part

    for run_id, result in results:
        save_run(result, study_dir / "run-folders", figure=False, folder=run_id)
    new = []
    for row in flown_rows:
        row.update({"origin": "search", "generation": generation, "pass": study.passes(row), "code": code})
        if row["id"] not in rows:
            rows[row["id"]] = row
            new.append(row)
    if new:
        write_part(study_dir, new)
        compact_parts(study_dir)  # a search of many generations: a few dozen files, as the Monte Carlo runs'


def _solve(search: Search, point: _Point, events: queue.Queue) -> None:
    """A solver thread: DE at one grid point, each generation asked of the client."""

    def ask(xs):
        events.put(("ask", point.grid_point, xs))
        values = point.reply.get()
        if values is None:
            raise _Stopped
        return values

    try:
        result = _evolve(search, ask)
    except _Stopped:
        events.put(("done", point.grid_point, None))
    except BaseException as exc:  # noqa: BLE001 - handed to the client, which raises it
        events.put(("failed", point.grid_point, exc))
    else:
        events.put(("done", point.grid_point, result))


def _worst_of(rows: Sequence[Mapping[str, Any]], study) -> tuple[float, str | None]:
    """(badness, id) of the worst of `rows` (ties: the smaller id); (nan, None) for none."""
    scored = sorted(((-badness(row, study), str(row["id"])) for row in rows))
    return (-scored[0][0], scored[0][1]) if scored else (math.nan, None)


def comparison(study, outcome: SearchOutcome, mc_table):
    """Per grid point: the search's runs, worst (its badness and id) and distinct runs that did not end ok, beside
    the same of the Monte Carlo rows of the same budget (its first `evaluations` samples), and the worst of all its
    samples."""
    import pandas as pd

    points = _points(study)
    mc = mc_table.to_dict("records") if mc_table is not None and len(mc_table) else []
    by_point: dict[int, list] = {}
    for row in mc:
        by_point.setdefault(int(row["grid_point"]), []).append(row)
    budget = outcome.search.evaluations
    records = []
    for i, (_, cells) in enumerate(points):
        found = [outcome.rows[run_id] for run_id in dict.fromkeys(e[2] for e in outcome.evaluations.get(i, []))
                 if run_id in outcome.rows]
        same = [row for row in by_point.get(i, []) if int(row["sample"]) < budget]
        search_worst, search_id = _worst_of(found, study)
        mc_worst, mc_id = _worst_of(same, study)
        all_worst, _ = _worst_of(by_point.get(i, []), study)
        records.append({"grid_point": i, **cells, "search_runs": len(outcome.evaluations.get(i, [])),
                        "search_finished": outcome.finished.get(i, False), "search_worst": search_worst,
                        "search_id": search_id, "search_failed": sum(r.get("status") != "ok" for r in found),
                        "mc_runs": len(same), "mc_worst": mc_worst, "mc_id": mc_id,
                        "mc_failed": sum(r.get("status") != "ok" for r in same),
                        "mc_all_runs": len(by_point.get(i, [])), "mc_all_worst": all_worst})
    return pd.DataFrame(records)


def _objective_text(search: Search) -> str:
    if search.objective == SEVERITY:
        return "severity (the largest e_max over its pass bound; + 1e6 for a run that did not end ok)"
    return (f"{'the largest' if search.maximize else 'the smallest'} {search.objective} (+ 1e6 in the search's terms "
            "for a run that did not end ok)")


def _sentence(outcome: SearchOutcome) -> str:
    """One line: what was flown and replayed, and the worst found against Monte Carlo's of the same budget."""
    compared, search = outcome.compared, outcome.search
    line = (f"{len(compared)} x {search.population} x {search.generations} = {len(compared) * search.evaluations} "
            f"runs of budget {search.budget} per grid point; {outcome.flown} flown, {outcome.replayed} replayed")
    if len(compared) and compared["search_worst"].notna().any():
        line += (f"; worst {search.objective} {_shown(search, compared['search_worst'].max())}, "
                 f"{int(compared['search_failed'].sum())} runs not ok")
        mc_runs = int(compared["mc_runs"].sum())
        if mc_runs:
            budget = len(compared) * search.evaluations
            what = "of the same budget" if mc_runs >= budget else f"of {mc_runs} runs only (the search's {budget})"
            line += (f"; Monte Carlo {what}: {_shown(search, compared['mc_worst'].max())}, "
                     f"{int(compared['mc_failed'].sum())} of {mc_runs} not ok")
    if outcome.lost:
        line += f"; {outcome.lost} runs lost (rerun to go on)"
    return line


def _shown(search: Search, value: float) -> str:
    """A badness as the summary prints it: the objective's own value (the metric's sign back), and for a run that
    did not end ok that value without PENALTY, marked so."""
    from ..report.numbers import fmt

    if not math.isfinite(value):
        return "-"
    if value <= -PENALTY / 2:  # badness's mark of a run that ended ok without a value of the objective (NaN)
        return "not computed"
    failed = value >= PENALTY / 2
    value = value - PENALTY if failed else value
    value = value if search.objective == SEVERITY or search.maximize else -value
    return f"{fmt(value)}{' (not ok)' if failed else ''}"


def search_blocks(study, outcome: SearchOutcome) -> list:
    """The summary's section on the search: how it ran, and per grid point its worst beside Monte Carlo's of the
    same budget (outcome.compared), with the runs' kept folders."""
    from ..report.document import Heading, Paragraph, Table, literal
    from ..report.numbers import fmt
    from .summary import parameter_text

    search, compared = outcome.search, outcome.compared
    space = "; ".join(f"{literal(k)} in [{fmt(p[0], 4)}, {fmt(p[1], 4)}]" if kind == "uniform"
                      else f"{literal(k)} one of {len(p)} values" for k, kind, p in zip(search.keys, search.kinds,
                                                                                       search.params))
    unfinished = int((~compared["search_finished"]).sum()) if len(compared) else 0
    blocks = [Heading(2, "Worst-case search"),
              Paragraph(f"Differential evolution (scipy.optimize.differential_evolution, best1bin, no polishing) "
                        f"maximising {literal(_objective_text(search))} over {space}; budget {search.budget} runs per "
                        f"grid point: a population of {search.population} over {search.generations} generations = "
                        f"{search.evaluations} runs, seed {search.seed}, every run on the scenario seed "
                        f"{search.run_seed} (one turbulence and sensor-noise realisation). {outcome.flown} flown now, "
                        f"{outcome.replayed} taken from the stored rows."
                        + (f" {unfinished} of {len(compared)} searches did not finish (lost batches): rerun to go on."
                           if unfinished else "")
                        + " Monte Carlo of the same budget: the grid point's first "
                        f"{search.evaluations} samples (all of them where it has fewer: then the budgets differ). "
                        "A worst value marked (not ok) is that of a run that did not "
                        "end ok (ranked above every run that did); (not ok) beside the runs counts them. The runs' "
                        "folders are in `worst/<id>/` (no figure: `jsb-npc compare worst/<id>` draws one).")]
    if not len(compared):
        return blocks
    axes = list(study.grid)

    def link(run_id) -> str:
        if not isinstance(run_id, str):
            return "-"
        return f"`{run_id}`" + (" (folder kept)" if run_id in outcome.kept else "")

    rows = []
    for _, r in compared.iterrows():
        rows.append([*(literal(parameter_text(r[a])) for a in axes), f"{r['search_runs']} ({r['search_failed']})",
                     _shown(search, r["search_worst"]), link(r["search_id"]), f"{r['mc_runs']} ({r['mc_failed']})",
                     _shown(search, r["mc_worst"]), link(r["mc_id"]),
                     f"{r['mc_all_runs']}: {_shown(search, r['mc_all_worst'])}"])
    blocks.append(Table([*(literal(a) for a in axes), "search runs (not ok)",
                         f"search worst {literal(search.objective)}", "search worst run", "Monte Carlo runs, same budget (not ok)", "Monte Carlo worst",
                         "Monte Carlo worst run", "all Monte Carlo runs: worst"], rows))
    found = [(r, outcome.rows[r["search_id"]]) for r in compared.to_dict("records") if isinstance(r["search_id"], str)]
    if found:
        blocks.append(Table(["search worst run", *(literal(a) for a in axes), *(literal(k) for k in search.keys),
                             "status", *(f"e_max {o} (deg)" for o in study.outputs)],
                            [[f"`{r['search_id']}`", *(literal(parameter_text(r[a])) for a in axes),
                              *(literal(parameter_text(worst.get(k, ""))) for k in search.keys),
                              str(worst.get("status", "")), *(fmt(worst.get(f"e_max_{o}_deg", math.nan))
                                                                for o in study.outputs)] for r, worst in found]))
    return blocks
