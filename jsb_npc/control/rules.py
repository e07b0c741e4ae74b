"""What a scenario checks of the controller before anything is built: the laws and limit modes by name, the
settings error, and the Hurwitz test of the error dynamics' gains (no compiled code: `control.law` re-exports)."""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from ..errors import UserError

__all__ = ["LAWS", "LIMIT_MODES", "ControllerError", "check_hurwitz"]

#: the laws: Eq. (12), its R = 0 limit Eq. (19), and incremental NDI (`control.indi`)
LAWS = ("predictive", "decoupling", "indi")
LIMIT_MODES = ("clip", "exact")


class ControllerError(UserError):
    """Invalid controller settings."""


def check_hurwitz(gains: Sequence[float], label: str = "gains") -> None:
    """Raise ControllerError unless lambda^r + k_r-1 lambda^r-1 + ... + k_0 is Hurwitz.

    `gains` = (k_0, ..., k_r-1), r = len(gains).
    """
    coefficients = [1.0] + [float(k) for k in reversed(gains)]
    if len(coefficients) <= 3 and all(math.isfinite(c) and c > 0.0 for c in coefficients):
        return  # degree 1 or 2 (every law here): Hurwitz exactly when every coefficient is positive (Routh)
    roots = np.roots(coefficients)
    if not all(math.isfinite(k) for k in gains) or np.any(roots.real >= 0.0):
        raise ControllerError(
            f"{label}={list(gains)}: polynomial {coefficients} is not Hurwitz (roots {np.round(roots, 4).tolist()}); "
            "all roots need negative real parts"
        )
