"""Status rules (limits come from the scenario): departure, past which a run is stopped with status
`diverged`, and tracking, past which a finished run is `tracking_lost` rather than `ok`."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ..aircraft.model import STATE_INDEX, as_state
from ..jit import jit

__all__ = ["DepartureLimits", "TrackingRule", "departure_code", "DEPARTED"]

_ALPHA, _BETA, _THETA = STATE_INDEX["alpha"], STATE_INDEX["beta"], STATE_INDEX["theta"]
#: departure_code's codes past 0, and the state each one names (None: non-finite)
DEPARTED = {1: None, 2: "alpha", 3: "beta", 4: "theta"}


@jit
def departure_code(x, alpha_lim, beta_lim, theta_lim):
    """0 inside the limits; 1 a non-finite state; 2 alpha, 3 beta, 4 theta past its limit (rad)."""
    total = 0.0
    for i in range(x.shape[0]):
        total += x[i]  # a NaN or an infinity anywhere propagates into the sum
    if not math.isfinite(total):
        return 1
    if abs(x[_ALPHA]) > alpha_lim:
        return 2
    if abs(x[_BETA]) > beta_lim:
        return 3
    if abs(x[_THETA]) > theta_lim:
        return 4
    return 0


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
        x = as_state(x)
        code = departure_code(x, self.alpha_rad, self.beta_rad, self.theta_rad)
        if code == 0:
            return ""
        name = DEPARTED[code]
        if name is None:
            return "non-finite state"
        value, bound = math.degrees(abs(x[STATE_INDEX[name]])), math.degrees(getattr(self, f"{name}_rad"))
        decimals = 1  # as many as it takes to show the value beyond the bound (30.0004 is not '30.0 beyond 30.0')
        while decimals < 6 and round(value, decimals) <= round(bound, decimals):
            decimals += 1
        return f"|{name}| = {value:.{decimals}f} deg beyond {bound:.{decimals}f} deg"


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
        times = t[t >= self.from_s - 1e-12]
        beyond = worst > self.lost_error_rad  # NaN is not beyond
        first = int(np.argmax(beyond.any(axis=1)))  # the row where tracking was lost, and the output that lost it
        j = int(np.argmax(beyond[first]))
        k = int(np.nanargmax(worst[:, i]))
        return (f"|{names[j]} error| beyond {math.degrees(self.lost_error_rad):g} deg from t = {times[first]:.2f} s "
                f"(largest: |{names[i]} error| {math.degrees(peak[i]):.3g} deg at t = {times[k]:.2f} s; "
                f"tracking.lost_error_deg, judged from t = {self.from_s:g} s)")
