"""Exact minimiser of a strictly convex quadratic inside box bounds (small dimension).

minimise 0.5 u'Hu + b'u subject to lo <= u <= hi. The KKT point of a strictly convex QP is
unique, so the active sets are tried in order of size and the first one whose KKT conditions
hold is the solution. Fine for the m <= 4 controls of a flight controller (3^m sets at most).
"""

from __future__ import annotations

import itertools
import math
from typing import Sequence

import numpy as np

__all__ = ["solve_box_qp"]


def solve_box_qp(H: np.ndarray, b: np.ndarray, lo: Sequence[float], hi: Sequence[float], tol: float = 1e-10) -> np.ndarray:
    """Return argmin of 0.5 u'Hu + b'u over the box [lo, hi] (H symmetric positive definite)."""
    H = np.asarray(H, dtype=float)
    b = np.asarray(b, dtype=float)
    lo = np.asarray(lo, dtype=float)
    hi = np.asarray(hi, dtype=float)
    m = len(b)
    choices = [[0] + ([-1] if math.isfinite(lo[i]) else []) + ([1] if math.isfinite(hi[i]) else []) for i in range(m)]
    combos = sorted(itertools.product(*choices), key=lambda c: sum(1 for s in c if s))
    scale = tol * (1.0 + np.abs(b).max() + np.abs(H).max())
    for combo in combos:
        u = np.zeros(m)
        fixed = [i for i, s in enumerate(combo) if s]
        free = [i for i, s in enumerate(combo) if not s]
        for i in fixed:
            u[i] = lo[i] if combo[i] < 0 else hi[i]
        if free:
            rhs = -(b[free] + H[np.ix_(free, fixed)] @ u[fixed])
            u[free] = np.linalg.solve(H[np.ix_(free, free)], rhs)
            if np.any(u[free] < lo[free] - scale) or np.any(u[free] > hi[free] + scale):
                continue
        grad = H @ u + b
        if all((grad[i] >= -scale) if combo[i] < 0 else (grad[i] <= scale) for i in fixed):
            return np.clip(u, lo, hi)
    raise RuntimeError("box QP: no KKT point found (H not positive definite?)")
