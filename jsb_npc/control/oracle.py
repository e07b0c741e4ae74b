"""The general law of Eq. (12) in numpy, for any output map (m outputs of any relative degrees, full Q and R): the
mathematical oracle the compiled law (`control.step`) is tested against, and the law of output maps it does not
cover. Minimises J(u) = 0.5 [s(t+h)' Q s(t+h) + u' R u] with s(t+h) = w + h D u, w = s + h (a + z - Y_c)."""

from __future__ import annotations

from typing import Sequence

import numpy as np

from .box_qp import solve_box_qp

__all__ = ["predicted_free_s", "normal_equations", "minimise", "checked_solve", "SingularLaw", "SINGULAR_RCOND"]

#: a matrix whose reciprocal condition number is below this is singular for the law
SINGULAR_RCOND = 1e-12


class SingularLaw(ArithmeticError):
    """D(x) (or R + h^2 D'QD) is singular to working precision."""


def predicted_free_s(chain, a, command, x_s, gains, h: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(w, e, s): w = s + h (a + z - Y_c), the prediction s(t+h) at u = 0; e = y - y_c; s of Eq. (13), with
    s_i = e_i^(r-1) + k_r-1 e_i^(r-2) + ... + k_1 e_i + k_0 x_si and z_i = sum_j k_j e_i^(j) (Eq. 10)."""
    m = len(gains)
    w, e, s = np.empty(m), np.empty(m), np.empty(m)
    for i, k in enumerate(gains):
        r = len(k)
        errors = np.asarray(chain[i][:r], dtype=float) - np.asarray(command[i][:r], dtype=float)
        s[i] = k[0] * x_s[i] + np.dot(list(k[1:]) + [1.0], errors)
        w[i] = s[i] + h * (a[i] + np.dot(k, errors) - command[i][r])
        e[i] = errors[0]
    return w, e, s


def normal_equations(D, w, Q, R, h: float) -> tuple[np.ndarray, np.ndarray]:
    """H = R + h^2 D'QD and b = h D'Q w: J = 0.5 u'Hu + b'u + const."""
    D = np.asarray(D, dtype=float)
    return np.asarray(R, dtype=float) + h * h * D.T @ Q @ D, h * D.T @ Q @ w


def checked_solve(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """A^-1 b; SingularLaw where A is not finite or is singular to working precision."""
    if not np.all(np.isfinite(A)) or np.linalg.cond(A) * SINGULAR_RCOND > 1.0:
        raise SingularLaw("singular to working precision")
    return np.linalg.solve(A, b)


def minimise(D, w, Q, R, h: float, decoupling: bool, limits: Sequence[tuple[float, float]] | None,
             limit_mode: str) -> np.ndarray:
    """argmin of J with the limit rule: clipped, or the exact box-constrained minimiser. R = 0 with `decoupling`
    (Eq. 19: D u = -w / h). Raises SingularLaw where D (or H) is singular."""
    D = np.asarray(D, dtype=float)
    if decoupling:
        u = -checked_solve(D, np.asarray(w)) / h
    else:
        u = -checked_solve(*normal_equations(D, w, Q, R, h))
    if limits is None:
        return u
    lo, hi = np.array([b[0] for b in limits]), np.array([b[1] for b in limits])
    if np.all((lo <= u) & (u <= hi)):
        return u
    if limit_mode == "clip":
        return np.clip(u, lo, hi)
    try:
        return solve_box_qp(*normal_equations(D, w, Q, R, h), lo, hi)
    except RuntimeError as exc:  # no KKT point: H not positive definite to working precision
        raise SingularLaw(str(exc)) from None
