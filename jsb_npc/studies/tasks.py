"""What a Dask worker runs: a batch of a study's runs, each resolved here from the study's base scenario, its grid
point's assignments and its draws, into table rows.

Plain data in (the base as a dict, each grid point's assignments and table cells, per run its id, grid point,
sample, seed, draws and their cells) and out (rows; run results only when asked to keep them), so a task is cheap
to ship and is the same on a laptop's LocalCluster and on a remote worker. A run that cannot be built (a trim that
does not converge at its condition, a value its plant refuses) or raises is a row with status `error` and the
reason, not a lost batch.
"""

from __future__ import annotations

import math
import warnings
from typing import Any, Callable, Mapping, Sequence

__all__ = ["fly_batch", "batch_of", "fly_one", "error_row", "severity", "take_kept", "resolve_run"]


def error_row(exc: BaseException) -> dict[str, Any]:
    return {"status": "error", "detail": f"{type(exc).__name__}: {' '.join(str(exc).split())[:500]}", "wall_s": math.nan}


def fly_one(scenario):
    """The RunResult of one resolved scenario (a Scenario, or its dict)."""
    import numpy as np

    from ..scenario.schema import Scenario, parse_scenario
    from ..sim.build import run_scenario

    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore")
        return run_scenario(scenario if isinstance(scenario, Scenario) else parse_scenario(scenario))


def resolve_run(base: Mapping[str, Any], fixed: Mapping[str, Any], drawn: Mapping[str, Any], seed: int):
    """The Scenario of a study run: `base` with the grid point's keys, then the draws, then the seed set (as the
    study resolved it when it planned the run)."""
    from ..scenario.overrides import set_key
    from ..scenario.schema import parse_scenario

    data = {k: (dict(v) if isinstance(v, Mapping) else v) for k, v in base.items()}
    for key, value in fixed.items():
        set_key(data, key, value, what="study run")
    for key, value in drawn.items():
        set_key(data, key, value, what="study run")
    if "seed" not in fixed and "seed" not in drawn:
        data["seed"] = seed
    return parse_scenario(data)


def batch_of(base: Mapping[str, Any], point: Callable[[int], tuple], runs: Sequence[tuple]) -> dict:
    """fly_batch's task of `runs` [(id, grid point, sample, seed, draws, cells)]: the base, and the assignments and
    cells (`point(g)`) of the grid points they use."""
    points = {g: point(g) for g in dict.fromkeys(run[1] for run in runs)}
    return {"base": base, "points": points, "runs": list(runs)}


def severity(row: Mapping[str, Any], outputs: Sequence[str], bounds: Sequence[float]) -> float:
    """How bad a run is: its largest e_max over its bound per output (deg over deg), + 1e6 unless it ended ok."""
    ratios = [row.get(f"e_max_{o}_deg", math.nan) / b for o, b in zip(outputs, bounds)]
    worst = max((r for r in ratios if math.isfinite(r)), default=0.0)
    return worst + 1e6 * (row.get("status") != "ok")


#: this worker process's most severe runs of each study flying now: token -> [(severity, id, RunResult)], the n most
#: severe; the client takes them at the end (take_kept), so that only the study's worst histories cross the network
_KEPT: dict[str, list] = {}
_STUDIES_KEPT = 8  # tokens held at once: a study whose client died leaves at most n results behind until then


def fly_batch(batch: Mapping[str, Any], keep: str = "none", worst: tuple = ()) -> tuple[list[dict], list]:
    """Fly a batch {base, points: {grid point: (assignments, cells)}, runs: [(id, grid point, sample, seed, draws,
    cells)]}; returns (rows, [(id, RunResult)]): every run that flew when `keep` is "all"; none when it is "worst"
    with `worst` = (n, outputs, e_max bounds in deg, token): then this worker keeps its n most severe runs of the
    study `token` for take_kept, so that no run is flown twice for its history."""
    from ..runs.metrics import metrics_row

    rows, kept = [], []
    base, points = batch["base"], batch["points"]
    for run_id, grid_point, sample, seed, drawn, cells in batch["runs"]:
        fixed, point_cells = points[grid_point]
        head = {"id": run_id, "grid_point": grid_point, "sample": sample, "seed": seed, **point_cells, **cells}
        try:
            result = fly_one(resolve_run(base, fixed, drawn, seed))
        except Exception as exc:  # noqa: BLE001 - a run's failure is its row, the study goes on
            rows.append({**head, **error_row(exc)})
            continue
        row = {**head, **metrics_row(result)}
        rows.append(row)
        if keep == "all":
            kept.append((run_id, result))
        elif keep == "worst":
            n, outputs, bounds, token = worst
            held = _KEPT.pop(token, [])  # re-inserted last: the most recent studies stay
            _KEPT[token] = sorted(held + [(severity(row, outputs, bounds), run_id, result)],
                                  key=lambda k: (-k[0], k[1]))[:n]
            while len(_KEPT) > _STUDIES_KEPT:
                _KEPT.pop(next(iter(_KEPT)))
    return rows, kept


def take_kept(token: str, ids: Sequence[str]) -> list[tuple[str, Any]]:
    """[(id, RunResult)] of the runs among `ids` this worker kept for study `token` (which it then forgets)."""
    wanted = set(ids)
    return [(run_id, result) for _, run_id, result in _KEPT.pop(token, []) if run_id in wanted]
