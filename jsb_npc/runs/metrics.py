"""What a run measured: peak and rms tracking errors, peak deflections, time at a control limit, speed
change and peak load factor (degrees at this edge). One copy for runs, the report and studies."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from ..aircraft.model import CONTROL_NAMES

if TYPE_CHECKING:
    from .result import RunResult

__all__ = ["run_metrics", "peak_deg", "peak_from_deg", "time_at_limit_s", "speed_change_pct", "peak_load_factor_g",
           "TRANSIENT_S"]

_DEG = math.degrees(1.0)
#: the initial transient is over by then: `e_max_from_1s_deg` is the peak error from this time on (s)
TRANSIENT_S = 1.0


def _finite(values: np.ndarray) -> np.ndarray:
    return values[np.isfinite(values)]


def peak_deg(values: np.ndarray) -> float:
    """max |values| in deg (values in rad), NaN rows left out."""
    values = _finite(values)
    return float(np.max(np.abs(values)) * _DEG) if values.size else math.nan


def peak_from_deg(result: "RunResult", column: str, t_from_s: float = TRANSIENT_S) -> float:
    """max |column| in deg over t >= t_from_s (NaN for a run that ended before)."""
    return peak_deg(result.column(column)[result.column("t") >= t_from_s - 1e-9])


def rms_deg(values: np.ndarray) -> float:
    values = _finite(values)
    return float(np.sqrt(np.mean(values**2)) * _DEG) if values.size else math.nan


def time_at_limit_s(result: "RunResult") -> float:
    """Time during which some control sits at a bound the law applied (s)."""
    if result.control_limits is None or result.data.shape[0] < 2:
        return 0.0
    dt = float(result.data[1, 0] - result.data[0, 0])
    at_limit = np.zeros(result.data.shape[0], dtype=bool)
    for (lo, hi), control in zip(result.control_limits, CONTROL_NAMES):
        u = result.column(control)
        at_limit |= (u <= lo + 1e-9) | (u >= hi - 1e-9)
    return float(at_limit.sum() * dt)


def speed_change_pct(result: "RunResult") -> float:
    """Lowest airspeed over the run, in % of the initial one (0 on constant-speed plants)."""
    V = _finite(result.column("V_fps"))
    return float(100.0 * (V.min() / V[0] - 1.0)) if V.size else math.nan


def peak_load_factor_g(result: "RunResult") -> float:
    nz = _finite(result.column("nz_g"))
    return float(nz.max()) if nz.size else math.nan


def run_metrics(result: "RunResult") -> dict[str, Any]:
    """The metrics of `metrics.json`: peak |error| per output and |deflection| per control (deg) over the whole
    run (t = 0 included), peak |error| from t = 1 s (after the initial transient), rms errors, status, steps, time at a control limit, speed change, peak load factor."""
    return {
        "e_max_deg": {o: peak_deg(result.column(f"{o}_err")) for o in result.output_names},
        "e_max_from_1s_deg": {o: peak_from_deg(result, f"{o}_err", TRANSIENT_S) for o in result.output_names},
        "u_max_deg": {c: peak_deg(result.column(c)) for c in CONTROL_NAMES},
        "e_rms_deg": {o: rms_deg(result.column(f"{o}_err")) for o in result.output_names},
        "status": result.status,
        "detail": result.detail,
        "steps": int(result.data.shape[0] - 1),
        "t_end_s": float(result.data[-1, 0]) if result.data.size else 0.0,
        "t_at_limit_s": time_at_limit_s(result),
        "speed_change_pct": speed_change_pct(result),
        "nz_max_g": peak_load_factor_g(result),
        "wall_s": result.wall_s,
    }
