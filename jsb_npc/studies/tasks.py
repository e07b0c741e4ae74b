"""What a Dask worker runs: a batch of a study's runs, each from its resolved scenario, into table rows.

Plain data in (resolved scenarios as dicts) and out (rows; run results only when asked to keep them), so a task is
cheap to ship and is the same on a laptop's LocalCluster and on a remote worker. A run that cannot be built (a
trim that does not converge at its condition) or raises is a row with status `error` and the reason, not a lost
batch.
"""

from __future__ import annotations

import math
import warnings
from typing import Any, Mapping, Sequence

__all__ = ["fly_batch", "fly_one", "error_row", "severity", "take_kept"]


def error_row(exc: BaseException) -> dict[str, Any]:
    return {"status": "error", "detail": f"{type(exc).__name__}: {' '.join(str(exc).split())[:500]}", "wall_s": math.nan}


def fly_one(scenario: Mapping[str, Any]):
    """The RunResult of one resolved scenario."""
    import numpy as np

    from ..scenario.schema import parse_scenario
    from ..sim.build import run_scenario

    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore")
        return run_scenario(parse_scenario(scenario))


def severity(row: Mapping[str, Any], outputs: Sequence[str], bounds: Sequence[float]) -> float:
    """How bad a run is: its largest e_max over its bound per output (deg over deg), + 1e6 unless it ended ok."""
    ratios = [row.get(f"e_max_{o}_deg", math.nan) / b for o, b in zip(outputs, bounds)]
    worst = max((r for r in ratios if math.isfinite(r)), default=0.0)
    return worst + 1e6 * (row.get("status") != "ok")


#: this worker process's most severe runs of each study flying now: token -> [(severity, id, RunResult)], the n most
#: severe; the client takes them at the end (take_kept), so that only the study's worst histories cross the network
_KEPT: dict[str, list] = {}
_STUDIES_KEPT = 8  # tokens held at once: a study whose client died leaves at most n results behind until then


def fly_batch(items: Sequence[Mapping[str, Any]], keep: str = "none", worst: tuple = ()) -> tuple[list[dict], list]:
    """Fly each item ({id, grid_point, sample, seed, parameters, scenario}); returns (rows, [(id, RunResult)]): every
    run that flew when `keep` is "all"; none when it is "worst" with `worst` = (n, outputs, e_max bounds in deg,
    token): then this worker keeps its n most severe runs of the study `token` for take_kept, so that no run is
    flown twice for its history."""
    from ..runs.metrics import metrics_row

    rows, kept = [], []
    for item in items:
        head = {"id": item["id"], "grid_point": item["grid_point"], "sample": item["sample"], "seed": item["seed"],
                **item["parameters"]}
        try:
            result = fly_one(item["scenario"])
        except Exception as exc:  # noqa: BLE001 - a run's failure is its row, the study goes on
            rows.append({**head, **error_row(exc)})
            continue
        row = {**head, **metrics_row(result)}
        rows.append(row)
        if keep == "all":
            kept.append((item["id"], result))
        elif keep == "worst":
            n, outputs, bounds, token = worst
            held = _KEPT.pop(token, [])  # re-inserted last: the most recent studies stay
            _KEPT[token] = sorted(held + [(severity(row, outputs, bounds), item["id"], result)],
                                  key=lambda k: (-k[0], k[1]))[:n]
            while len(_KEPT) > _STUDIES_KEPT:
                _KEPT.pop(next(iter(_KEPT)))
    return rows, kept


def take_kept(token: str, ids: Sequence[str]) -> list[tuple[str, Any]]:
    """[(id, RunResult)] of the runs among `ids` this worker kept for study `token` (which it then forgets)."""
    wanted = set(ids)
    return [(run_id, result) for _, run_id, result in _KEPT.pop(token, []) if run_id in wanted]
