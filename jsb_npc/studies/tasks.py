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

__all__ = ["fly_batch", "fly_one", "error_row"]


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


def fly_batch(items: Sequence[Mapping[str, Any]], keep: bool = False) -> tuple[list[dict], list]:
    """Fly each item ({id, grid_point, sample, seed, parameters, scenario}); returns (rows, results), results only
    when `keep` (else empty)."""
    from ..control import kernel  # noqa: F401 - loaded once per worker: its runs fly the compiled kernel
    from ..runs.metrics import metrics_row

    rows, results = [], []
    for item in items:
        head = {"id": item["id"], "grid_point": item["grid_point"], "sample": item["sample"], "seed": item["seed"],
                **item["parameters"]}
        try:
            result = fly_one(item["scenario"])
        except Exception as exc:  # noqa: BLE001 - a run's failure is its row, the study goes on
            rows.append({**head, **error_row(exc)})
            continue
        rows.append({**head, **metrics_row(result)})
        if keep:
            results.append(result)
    return rows, results
