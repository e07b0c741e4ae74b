"""Command generator of Eq. (35): (d/dt + lambda_c)^n (y_c - y*) = 0 per channel.

y* is a piecewise-constant schedule of (t_start, values); the generator starts at rest at
`initial` (the trim output), independent of the aircraft's initial state. Because the filter
is linear with constant input between switches, y_c and its derivatives are evaluated in
closed form as a sum of shifted step responses, for a whole time grid at once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

__all__ = ["CommandGenerator", "step_response_derivatives"]


def step_response_derivatives(tau: np.ndarray, lam: float, order: int, n_derivatives: int) -> np.ndarray:
    """Derivatives 0..n_derivatives of the unit step response of lam^n / (s + lam)^n.

    Returns an array (n_derivatives + 1, len(tau)); zero for tau < 0.
    """
    tau = np.asarray(tau, dtype=float)
    positive = tau >= 0.0
    t = np.where(positive, tau, 0.0)
    decay = np.exp(-lam * t)
    out = np.zeros((n_derivatives + 1, t.size))
    series = sum((lam * t) ** k / math.factorial(k) for k in range(order))
    out[0] = 1.0 - decay * series
    # S^(j) = d^(j-1)/dt^(j-1) [c t^N e^(-lam t)], c = lam^n / N!, N = n - 1
    N = order - 1
    c = lam**order / math.factorial(N)
    for j in range(1, n_derivatives + 1):
        m = j - 1
        acc = np.zeros_like(t)
        for i in range(min(m, N) + 1):
            acc += math.comb(m, i) * (math.factorial(N) / math.factorial(N - i)) * t ** (N - i) * (-lam) ** (m - i)
        out[j] = c * acc * decay
    return np.where(positive, out, 0.0)


@dataclass(frozen=True)
class CommandGenerator:
    """(D + lambda_c)^order filter of a step schedule. Values in output units (rad)."""

    lambda_c: float
    schedule: tuple[tuple[float, tuple[float, ...]], ...]
    initial: tuple[float, ...]
    order: int = 3

    def __post_init__(self) -> None:
        if not self.lambda_c > 0.0:
            raise ValueError(f"lambda_c={self.lambda_c}: must be positive")
        times = [t for t, _ in self.schedule]
        if times != sorted(times) or any(t < 0.0 for t in times):
            raise ValueError(f"schedule times {times} must be non-negative and increasing")
        for t, values in self.schedule:
            if len(values) != len(self.initial):
                raise ValueError(f"schedule entry at t={t}: {len(values)} values for {len(self.initial)} outputs")

    def evaluate(self, t: Sequence[float], n_derivatives: int) -> np.ndarray:
        """y_c and derivatives on the grid `t`: array (len(t), m, n_derivatives + 1)."""
        t = np.asarray(t, dtype=float)
        m = len(self.initial)
        out = np.zeros((t.size, m, n_derivatives + 1))
        out[:, :, 0] = np.asarray(self.initial)
        previous = np.asarray(self.initial, dtype=float)
        for t_start, values in self.schedule:
            jump = np.asarray(values, dtype=float) - previous
            previous = np.asarray(values, dtype=float)
            if not np.any(jump):
                continue
            response = step_response_derivatives(t - t_start, self.lambda_c, self.order, n_derivatives)
            out += jump[None, :, None] * response.T[:, None, :]
        return out
