"""What a run measured: peak and rms tracking errors, peak deflections, time at a control limit, speed
change and peak load factor (degrees at this edge). One copy for runs, the report and studies."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from ..aircraft.names import CONTROL_NAMES
from ..analysis.certificate_metrics import (CERTIFICATE_COLUMNS, CERTIFICATE_METRICS, CERTIFICATE_ROW,
                                            certificate_metrics)

if TYPE_CHECKING:
    from .result import RunResult

__all__ = ["run_metrics", "peak_deg", "peak_from_deg", "time_at_limit_s", "speed_change_pct", "peak_load_factor_g",
           "lowest_load_factor_g", "peak_time_s", "TRANSIENT_S", "metrics_row", "surface_peaks_deg"]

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
    """Lowest airspeed over the run minus the initial one, in % of the initial one (0 on constant-speed plants)."""
    V = _finite(result.column("V_fps"))
    return float(100.0 * (V.min() / V[0] - 1.0)) if V.size else math.nan


def peak_load_factor_g(result: "RunResult") -> float:
    nz = _finite(result.column("nz_g"))
    return float(nz.max()) if nz.size else math.nan


def lowest_load_factor_g(result: "RunResult") -> float:
    """Lowest load factor n_z over the run (g)."""
    nz = _finite(result.column("nz_g"))
    return float(nz.min()) if nz.size else math.nan


def peak_time_s(result: "RunResult", column: str) -> float:
    """The time of max |column| (its first), NaN rows left out."""
    values, t = result.column(column), result.column("t")
    finite = np.isfinite(values)
    return float(t[finite][np.argmax(np.abs(values[finite]))]) if finite.any() else math.nan


def surface_peaks_deg(result: "RunResult") -> dict[str, float]:
    """Peak |surface position| per control (deg) where the history logs the surfaces, else NaN."""
    return {c: peak_deg(result.column(f"{c}_pos")) if result.logs_surfaces else math.nan for c in CONTROL_NAMES}


def run_metrics(result: "RunResult") -> dict[str, Any]:
    """The metrics of `metrics.json`: peak |error| per output and |deflection| per control (deg) over the whole
    run (t = 0 included), the time of each control's peak (u_max_t_s), peak |error| from t = 1 s (after the initial
    transient), rms errors, status, steps, time at a control limit, speed change, highest and lowest load factor,
    peak |alpha| (alpha_max_deg, the zero dynamics' limit). u_max_deg and t_at_limit_s measure the law's controls (the
    commands, which its limits bound); where the plant's surfaces can differ (actuators, an FCS), surface_max_deg
    gives the peak surface positions."""
    surfaces = {"surface_max_deg": surface_peaks_deg(result)} if result.logs_surfaces else {}
    if "beta0_norm" in result.columns:  # the Sec. IV certificate (analysis.certificate)
        surfaces["certificate"] = certificate_metrics(result.column("t"), np.column_stack(
            [result.column(c) for c in CERTIFICATE_COLUMNS]))
    return {
        "e_max_deg": {o: peak_deg(result.column(f"{o}_err")) for o in result.output_names},
        "e_max_from_1s_deg": {o: peak_from_deg(result, f"{o}_err", TRANSIENT_S) for o in result.output_names},
        "u_max_deg": {c: peak_deg(result.column(c)) for c in CONTROL_NAMES},
        "u_max_t_s": {c: peak_time_s(result, c) for c in CONTROL_NAMES},
        "e_rms_deg": {o: rms_deg(result.column(f"{o}_err")) for o in result.output_names},
        "status": result.status,
        "detail": result.detail,
        "steps": int(result.data.shape[0] - 1),
        "t_end_s": float(result.data[-1, 0]) if result.data.size else 0.0,
        "t_at_limit_s": time_at_limit_s(result),
        "speed_change_pct": speed_change_pct(result),
        "nz_max_g": peak_load_factor_g(result),
        "nz_min_g": lowest_load_factor_g(result),
        "alpha_max_deg": peak_deg(result.column("alpha")),
        "wall_s": result.wall_s,
        **surfaces,
    }


def metrics_row(result: "RunResult") -> dict[str, Any]:
    """The metrics of a run as one flat table row, units in every name: status, detail, t_end_s, steps,
    e_max_<o>_deg, e_max_from_1s_<o>_deg, e_rms_<o>_deg, u_max_<c>_deg, surface_max_<c>_deg (NaN where the surfaces
    are the controls), certificate_gamma0_max, _mu, _s_bound_max_dps, _s_norm_max_dps, _t_s_outside_bound (NaN without
    analysis.certificate), t_at_limit_s, speed_change_pct (lowest
    speed), V0_fps, V_min_fps, V_end_fps, dV_end_pct, qbar_min_psf, nz_max_g, alpha_max_deg, wall_s. The one flattening for studies."""
    m = run_metrics(result)
    row: dict[str, Any] = {"status": m["status"], "detail": m["detail"], "t_end_s": m["t_end_s"], "steps": m["steps"]}
    for key in ("e_max_deg", "e_max_from_1s_deg", "e_rms_deg"):
        row.update({f"{key[:-4]}_{o}_deg": v for o, v in m[key].items()})
    row.update({f"u_max_{c}_deg": v for c, v in m["u_max_deg"].items()})
    row.update({f"surface_max_{c}_deg": v for c, v in surface_peaks_deg(result).items()})
    certificate = m.get("certificate", {})
    row.update({CERTIFICATE_ROW[k]: certificate.get(k, math.nan) for k in CERTIFICATE_METRICS})
    V = _finite(result.column("V_fps"))
    qbar = _finite(result.column("qbar_psf"))
    row.update({
        "t_at_limit_s": m["t_at_limit_s"],
        "speed_change_pct": m["speed_change_pct"],
        "V0_fps": float(V[0]) if V.size else math.nan,
        "V_min_fps": float(V.min()) if V.size else math.nan,
        "V_end_fps": float(V[-1]) if V.size else math.nan,
        "dV_end_pct": float(100.0 * (V[-1] / V[0] - 1.0)) if V.size else math.nan,
        "qbar_min_psf": float(qbar.min()) if qbar.size else math.nan,
        "nz_max_g": m["nz_max_g"],
        "alpha_max_deg": m["alpha_max_deg"],
        "wall_s": m["wall_s"],
    })
    return row
