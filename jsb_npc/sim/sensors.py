"""Sensor models between the plant and the law: per signal a delay of whole controller periods, a bias and white
noise, measured = truth(t_k - n T_c) + bias + sigma w_k (`sense_into`, which both loops fly).

Before the first n periods the delayed signal holds its value at t = 0. The noise is drawn for every signal of
SIGNALS in every period, whichever sigma is zero, from numpy's default_rng on SeedSequence(seed,
spawn_key=(SENSOR_STREAM,)): a stream of its own (JSBSim's turbulence takes the seed itself), and a signal's noise
does not change when another signal's sigma does.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from ..aircraft.model import STATE_NAMES, as_state
from ..jit import jit
from ..scenario.schema import SENSOR_SIGNALS

__all__ = ["Sensors", "SIGNALS", "SENSOR_STREAM", "sense_into"]

#: the signals a sensor may measure ([sensors] keys), in the order of the noise draws: the seven states, then V, qbar
SIGNALS = SENSOR_SIGNALS
#: the spawn key of the sensor noise's stream below the scenario's seed
SENSOR_STREAM = 0x5E4503


@jit
def sense_into(k, x, V, qbar, draws, truth, delays, out):
    """The measured signals at step k into out (9): the true state x, V and qbar kept in truth[k], and
    out = truth(k - delay, at least 0) + draws[k] (noise plus bias)."""
    for i in range(7):
        truth[k, i] = x[i]
    truth[k, 7], truth[k, 8] = V, qbar
    for i in range(out.shape[0]):
        j = k - delays[i]
        out[i] = truth[j if j > 0 else 0, i] + draws[k, i]


class Sensors:
    """Delay (whole periods), bias and noise standard deviation per signal of SIGNALS, in internal units (rad,
    rad/s, ft/s, lbf/ft^2); `measured` names the signals the loop logs (SIGNALS or the seven states)."""

    def __init__(self, noise: Sequence[float], bias: Sequence[float], delay: Sequence[int], seed: int,
                 measured: Sequence[str] = STATE_NAMES) -> None:
        self.noise = np.asarray(noise, dtype=float)
        self.bias = np.asarray(bias, dtype=float)
        self.delay = np.asarray(delay, dtype=np.int64)
        if not (self.noise.shape == self.bias.shape == self.delay.shape == (len(SIGNALS),)):
            raise ValueError(f"noise, bias and delay need {len(SIGNALS)} values each ({', '.join(SIGNALS)})")
        if np.any(self.noise < 0) or np.any(self.delay < 0):
            raise ValueError("noise standard deviations and delays must be >= 0")
        self.seed = int(seed)
        self.measured = tuple(measured)
        self._logged = np.array([SIGNALS.index(s) for s in self.measured], dtype=np.int64)
        self._truth = self._draws = np.empty((0, len(SIGNALS)))
        self._truth_rates = np.empty((0, len(STATE_NAMES)))

    def reset(self, rows: int) -> None:
        """Start a run of `rows` controller steps: the same draws for the same seed."""
        rng = np.random.default_rng(np.random.SeedSequence(self.seed, spawn_key=(SENSOR_STREAM,)))
        self._draws = rng.standard_normal((rows, len(SIGNALS))) * self.noise + self.bias
        self._truth = np.full((rows, len(SIGNALS)), np.nan)
        self._truth_rates = np.full((rows, len(STATE_NAMES)), np.nan)

    def measure(self, k: int, x: Sequence[float], V_fps: float, qbar_psf: float) -> np.ndarray:
        """The measured SIGNALS at step k, given the true state and air data at step k."""
        if not (isinstance(k, (int, np.integer)) and 0 <= k < len(self._draws)):
            raise ValueError(f"step {k!r}: expected 0..{len(self._draws) - 1} (the rows given to reset)")
        out = np.empty(len(SIGNALS))
        sense_into(int(k), as_state(x), float(V_fps), float(qbar_psf), self._draws, self._truth, self.delay, out)
        return out

    def rates(self, k: int, xdot: Sequence[float], period_s: float) -> np.ndarray:
        """The measured dx/dt (7) at step k, as a rate differenced from each state's sensor: the true dx/dt of
        `delay` periods ago plus the difference of that sensor's draws, (w_k - w_k-1) / T_c (the bias cancels;
        w_-1 = w_0)."""
        n = len(STATE_NAMES)
        self._truth_rates[k] = xdot
        rows = np.maximum(k - self.delay[:n], 0)
        noise = (self._draws[k, :n] - self._draws[max(k - 1, 0), :n]) / period_s
        return self._truth_rates[rows, np.arange(n)] + noise

    @property
    def draws(self) -> np.ndarray:
        """This run's noise-plus-bias draws (rows x SIGNALS), after reset."""
        return self._draws

    @property
    def logged_index(self) -> np.ndarray:
        """The indices in SIGNALS of the signals the history keeps, in `measured` order."""
        return self._logged

    def logged(self, measured: np.ndarray) -> np.ndarray:
        """The columns of `measured` the history keeps, in `self.measured` order."""
        return measured[self._logged]
