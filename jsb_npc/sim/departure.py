"""Departure: the state past which a run is stopped with status `diverged` (limits come from the scenario)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

from ..aircraft.model import STATE_INDEX

__all__ = ["DepartureLimits"]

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
