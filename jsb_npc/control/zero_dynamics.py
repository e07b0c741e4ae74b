"""The zero-dynamics cost of the paper's Sec. III: for unstable or unacceptable zero dynamics, a quadratic cost on
the predicted error of the zero-dynamics states eta is added to the performance index (the paper does not derive
it; the derivation is in the documentation's theory page):

    J(u) = 0.5 [ s(t+h)' Q s(t+h) + (eta(t+h) - eta_c)' Q_eta (eta(t+h) - eta_c) + u' R u ],
    eta(t+h) = eta + h (f_eta(x) + g_eta(x) u),

eta = x[index] (the design model's rates of those states, control forces included). Both predictions are affine
in u, so J is Eq. (12)'s with D, w and Q stacked: D_aug = [D; h-free g_eta], w_aug = [w; eta + h f_eta - eta_c],
Q_aug = diag(Q, Q_eta); its closed form, the clip and the exact box-constrained minimiser are those of
`control.oracle` on the stacked problem (the oracle); the compiled law adds the same terms to its normal equations
(`control.step.zero_dynamics_terms`). Q_eta = 0 leaves the law Eq. (12), bit for bit (nothing is added).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ..aircraft.model import as_state, drift, input_matrix
from .rules import ControllerError

__all__ = ["ZeroDynamicsCost", "stacked"]


@dataclass(frozen=True)
class ZeroDynamicsCost:
    """Q_eta = diag(q) on the states x[index]; their reference eta_c(t): a schedule of (t_start s, values rad),
    each value held from its start (the first from t = 0)."""

    index: tuple[int, ...]
    q: tuple[float, ...]
    schedule: tuple[tuple[float, tuple[float, ...]], ...]

    def __post_init__(self) -> None:
        """ControllerError naming the first inconsistency (a scenario file is checked before; code that builds a
        cost itself is checked here, as the compiled law reads the arrays by these lengths)."""
        n = len(self.index)
        if not n or len(set(self.index)) != n or not all(int(i) == i and 0 <= i < 7 for i in self.index):
            raise ControllerError(f"zero dynamics: index {self.index!r}: different state indices 0..6, at least one")
        if len(self.q) != n or not all(v >= 0.0 for v in self.q):
            raise ControllerError(f"zero dynamics: q {self.q!r}: one weight >= 0 per state ({n})")
        starts = [start for start, _ in self.schedule]
        if not self.schedule or any(b <= a for a, b in zip(starts, starts[1:])):
            raise ControllerError(f"zero dynamics: schedule starts {starts!r}: at least one, increasing")
        if any(len(values) != n for _, values in self.schedule):
            raise ControllerError(f"zero dynamics: schedule: {n} reference values per entry (one per state)")

    @property
    def active(self) -> bool:
        """False where every weight is 0: the law is Eq. (12) itself."""
        return any(v > 0.0 for v in self.q)

    def reference(self, t: float) -> np.ndarray:
        """eta_c at time t (s)."""
        values = self.schedule[0][1]
        for start, level in self.schedule:
            if start <= t + 1e-12:
                values = level
        return np.asarray(values, dtype=float)

    def terms(self, x: Sequence[float], parameters: np.ndarray, h: float, t: float) -> tuple[np.ndarray, np.ndarray]:
        """(G, v): eta(t+h) - eta_c = v + h G u, G = g(x)[index] (n_0 x 3), v = eta + h f(x)[index] - eta_c(t)."""
        x = as_state(x)
        f, g = np.empty(7), np.empty((7, 3))
        drift(x, parameters, f)
        input_matrix(x, parameters, g)
        index = list(self.index)
        return g[index], x[index] + h * f[index] - self.reference(t)


def stacked(D, w, Q, cost: ZeroDynamicsCost, x, parameters: np.ndarray, h: float,
            t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Eq. (12)'s (D, w, Q) with the zero-dynamics rows stacked under them: J(u) = 0.5 [(w + h D u)' Q (w + h D u)
    + u' R u] over the augmented prediction."""
    G, v = cost.terms(x, parameters, h, t)
    m, n0 = len(w), len(v)
    Q_aug = np.zeros((m + n0, m + n0))
    Q_aug[:m, :m] = Q
    Q_aug[m:, m:] = np.diag(cost.q)
    return np.vstack([np.asarray(D, dtype=float), G]), np.concatenate([np.asarray(w, dtype=float), v]), Q_aug
