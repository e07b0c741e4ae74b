"""The robustness certificate's columns and metrics (`analysis.certificate` computes the columns; this reads them,
without the compiled model)."""

from __future__ import annotations

import math
from typing import Any, Mapping

import numpy as np

__all__ = ["CERTIFICATE_COLUMNS", "CERTIFICATE_METRICS", "CERTIFICATE_ROW", "RENAMED_METRICS", "RENAMED_ROW_COLUMNS",
           "certificate_metrics", "current_certificate"]

#: the history columns the certificate adds (internal: s in rad/s; exported s_norm_dps, s_bound_dps)
CERTIFICATE_COLUMNS = ("beta0_norm", "s_norm", "s_bound")
#: the certificate's metrics (metrics.json `certificate`), the unit in the name (gamma0 and mu have none;
#: t_s_outside_bound is in s, ||s|| and its bound in deg/s)
CERTIFICATE_METRICS = ("gamma0_max", "mu", "s_bound_max_dps", "s_norm_max_dps", "t_s_outside_bound")
#: each metric's column in a run's metrics row (a study's table)
CERTIFICATE_ROW = {k: f"certificate_{k}" for k in CERTIFICATE_METRICS}
#: the metrics of earlier versions' metrics.json that are now named otherwise (their unit then in `s_unit`): old -> new
RENAMED_METRICS = {"s_bound_max": "s_bound_max_dps", "s_norm_max": "s_norm_max_dps"}
#: the columns of earlier versions' rows (and search objectives) that are now named otherwise: old -> new
RENAMED_ROW_COLUMNS = {f"certificate_{old}": CERTIFICATE_ROW[new] for old, new in RENAMED_METRICS.items()}


def certificate_metrics(t: np.ndarray, columns: np.ndarray) -> dict[str, float]:
    """gamma0_max, mu = 1/(1 - gamma0_max), the largest bound and ||s|| (deg/s), and t_s_outside_bound: the time
    after ||s|| first entered the bound during which it was outside it (s; > 0 is a finding). Rows without a
    state (the stop row of a failed law) are left out."""
    rows = np.isfinite(columns[:, 0]) & np.isfinite(columns[:, 1])
    gamma, s, bound = (columns[rows, i] for i in range(3))
    if not rows.any():
        return {"gamma0_max": math.nan, "mu": math.nan, "s_bound_max_dps": math.nan, "s_norm_max_dps": math.nan,
                "t_s_outside_bound": 0.0}
    gamma0 = float(gamma.max())
    inside = s <= bound
    sampled = np.asarray(t)[rows]  # every period, or every N-th where the truth is probed
    dt = float(sampled[1] - sampled[0]) if len(sampled) > 1 else 0.0
    outside = float((~inside[int(np.argmax(inside)):]).sum() * dt) if inside.any() else 0.0
    deg = math.degrees(1.0)
    return {"gamma0_max": gamma0, "mu": 1.0 / (1.0 - gamma0) if gamma0 < 1.0 else math.inf,
            "s_bound_max_dps": float(bound.max()) * deg, "s_norm_max_dps": float(s.max()) * deg,
            "t_s_outside_bound": outside}


def current_certificate(certificate: Mapping[str, Any]) -> dict[str, Any]:
    """A metrics.json `certificate` under today's names: an earlier version's s_norm_max and s_bound_max (deg/s,
    said by its `s_unit`) as s_norm_max_dps and s_bound_max_dps, without the `s_unit` the names now carry."""
    return {RENAMED_METRICS.get(k, k): v for k, v in certificate.items() if k != "s_unit"}
