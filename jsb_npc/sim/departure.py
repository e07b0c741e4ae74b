"""Status rules (limits come from the scenario): departure, past which a run is stopped with status
`diverged`, and tracking, past which a finished run is `tracking_lost` rather than `ok`."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ..aircraft.model import STATE_INDEX

__all__ = ["DepartureLimits", "TrackingRule"]

_ALPHA, _BETA, _THETA = STATE_INDEX["alpha"], STATE_INDEX["beta"], STATE_INDEX["theta"]


@dataclass(frozen=True)
class DepartureLimits:
    """|alpha|, |beta| and |theta| past which a run is declared diverged (rad)."""

    alpha_rad: float
    beta_rad: float
    theta_rad: float

    @classmethod
    def from_deg(cls, alpha_deg: float, beta_deg: float, theta_deg: float) -> "DepartureLimits":
        return cls(math.radians(alpha_deg), math.radians(beta_deg), math.radians(theta_deg))

    def violation(self, x: Sequence[float]) -> str:
        """'' if x is inside the limits, else a short reason."""
        if not math.isfinite(sum(x)):  # a NaN or an infinity anywhere propagates into the sum
            return "non-finite state"
        for index, limit, name in ((_ALPHA, self.alpha_rad, "alpha"), (_BETA, self.beta_rad, "beta"),
                                   (_THETA, self.theta_rad, "theta")):
            if abs(x[index]) > limit:
                return f"|{name}| = {math.degrees(abs(x[index])):.1f} deg beyond {math.degrees(limit):.1f} deg"
        return ""


@dataclass(frozen=True)
class TrackingRule:
    """A run tracked when every |y_i - y_ci| stays within `lost_error_rad` from `from_s` on."""

    lost_error_rad: float
    from_s: float

    def verdict(self, t: np.ndarray, errors: np.ndarray, names: Sequence[str]) -> str:
        """'' if the errors (rows: time, columns: outputs; rad) stay within the rule, else why not."""
        judged = errors[t >= self.from_s - 1e-12]
        if judged.size == 0:
            return ""
        worst = np.abs(judged)
        peak = np.nanmax(worst, axis=0)
        i = int(np.nanargmax(peak))
        if not peak[i] > self.lost_error_rad:
            return ""
        k = int(np.nanargmax(worst[:, i]))
        t_peak = t[t >= self.from_s - 1e-12][k]
        return (f"|{names[i]} error| {math.degrees(peak[i]):.3g} deg at t = {t_peak:.2f} s, beyond "
                f"{math.degrees(self.lost_error_rad):g} deg (tracking.lost_error_deg, judged from t = {self.from_s:g} s)")
