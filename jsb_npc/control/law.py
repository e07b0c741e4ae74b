"""The predictive control law of Eq. (12) for any input-output linearizable output map.

For m outputs with relative degrees r_i the law minimises

    J(u) = 0.5 [ s(t+h)' Q s(t+h) + u' R u ],   s(t+h) ~ s + h (a + z - Y_c + D u),

with s_i = e_i^(r_i-1) + k_i,r_i-1 e_i^(r_i-2) + ... + k_i1 e_i + k_i0 x_si (Eq. 13),
z_i = sum_j k_ij e_i^(j) (Eq. 10) and x_si' = e_i. The unconstrained minimiser is Eq. (12),
u = -h (R + h^2 D'QD)^-1 D'Q [s + h(a + z - Y_c)]. R = 0 gives the decoupling law, Eq. (19).
Limits are either clipped (the paper's remark) or honoured exactly (box-constrained QP).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol, Sequence, runtime_checkable

import numpy as np

from ..errors import UserError
from .box_qp import solve_box_qp
from .linalg import SingularMatrixError, solve

__all__ = [
    "OutputMap",
    "ScheduledOutputMap",
    "ControllerSettings",
    "PredictiveController",
    "ControllerError",
    "ControllerFailure",
    "LAWS",
    "LIMIT_MODES",
    "check_hurwitz",
]

LAWS = ("predictive", "decoupling")
LIMIT_MODES = ("clip", "exact")


class ControllerError(UserError):
    """Invalid controller settings."""


class ControllerFailure(RuntimeError):
    """The law cannot be evaluated at this state (singular D): the run ends with status controller_failed."""


class OutputMap(Protocol):
    """What the controller needs of a model: relative degrees and the Lie-derivative chain."""

    names: tuple[str, ...]
    relative_degrees: tuple[int, ...]

    def lie(self, x: Sequence[float]) -> tuple[list[list[float]], list[float], list[list[float]]]:
        """(chain, a, D): chain[i][j] = L_f^j c_i (j < r_i), a_i = L_f^r_i c_i, D_i = L_g L_f^(r_i-1) c_i."""
        ...


@runtime_checkable
class ScheduledOutputMap(OutputMap, Protocol):
    """An output map whose design model follows the plant's measured airspeed and dynamic pressure."""

    def update_air_data(self, V_fps: float, qbar_psf: float) -> None:
        """Rescale the design model to V (ft/s) and qbar (lbf/ft^2); called before each control update."""
        ...


def check_hurwitz(gains: Sequence[float], label: str = "gains") -> None:
    """Raise ControllerError unless lambda^r + k_r-1 lambda^r-1 + ... + k_0 is Hurwitz.

    `gains` = (k_0, ..., k_r-1), r = len(gains).
    """
    coefficients = [1.0] + [float(k) for k in reversed(gains)]
    roots = np.roots(coefficients)
    if not all(math.isfinite(k) for k in gains) or np.any(roots.real >= 0.0):
        raise ControllerError(
            f"{label}={list(gains)}: polynomial {coefficients} is not Hurwitz (roots {np.round(roots, 4).tolist()}); "
            "all roots need negative real parts"
        )


def _check_spd(M: np.ndarray, label: str, allow_zero: bool = False) -> None:
    if M.ndim != 2 or M.shape[0] != M.shape[1] or not np.allclose(M, M.T) or not np.all(np.isfinite(M)):
        raise ControllerError(f"{label} must be a finite symmetric square matrix")
    smallest = np.linalg.eigvalsh(M).min()
    if smallest < 0.0 or (smallest == 0.0 and not allow_zero):
        raise ControllerError(f"{label} must be positive definite (smallest eigenvalue {smallest:g})")


@dataclass(frozen=True)
class ControllerSettings:
    """Settings of the law. Matrices as nested tuples; limits in rad as (low, high) per control."""

    h: float
    Q: tuple[tuple[float, ...], ...]
    R: tuple[tuple[float, ...], ...]
    gains: tuple[tuple[float, ...], ...]
    limits: tuple[tuple[float, float], ...] | None = None
    limit_mode: str = "clip"
    law: str = "predictive"

    def validate(self, relative_degrees: Sequence[int]) -> None:
        """Raise ControllerError naming the first bad setting."""
        m = len(relative_degrees)
        if not (isinstance(self.h, (int, float)) and math.isfinite(self.h) and self.h > 0.0):
            raise ControllerError(f"h={self.h}: must be a positive number of seconds")
        if self.law not in LAWS:
            raise ControllerError(f"law={self.law!r}: allowed {', '.join(LAWS)}")
        if self.limit_mode not in LIMIT_MODES:
            raise ControllerError(f"limit_mode={self.limit_mode!r}: allowed {', '.join(LIMIT_MODES)}")
        Q = np.array(self.Q, dtype=float)
        if Q.shape != (m, m):
            raise ControllerError(f"Q must be {m}x{m}, got shape {Q.shape}")
        _check_spd(Q, "Q")
        if self.law == "predictive":
            R = np.array(self.R, dtype=float)
            if R.shape != (m, m):
                raise ControllerError(f"R must be {m}x{m}, got shape {R.shape}")
            _check_spd(R, "R")
        if len(self.gains) != m:
            raise ControllerError(f"gains: need one row per output ({m}), got {len(self.gains)}")
        for i, (row, r) in enumerate(zip(self.gains, relative_degrees)):
            if len(row) != r:
                raise ControllerError(f"gains[{i}]: output of relative degree {r} needs {r} gains k_0..k_{r - 1}, got {len(row)}")
            check_hurwitz(row, f"gains[{i}]")
        if self.limits is not None:
            if len(self.limits) != m:
                raise ControllerError(f"limits: need one (low, high) pair per control ({m}), got {len(self.limits)}")
            for i, (low, high) in enumerate(self.limits):
                if not low < high:
                    raise ControllerError(f"limits[{i}]=({low}, {high}): low must be below high")


class PredictiveController:
    """Eq. (12) (or Eq. 19 for law='decoupling') with integral states; call `update` once per period."""

    def __init__(self, output_map: OutputMap, settings: ControllerSettings, period_s: float) -> None:
        settings.validate(output_map.relative_degrees)
        self.output_map = output_map
        self.settings = settings
        self.period_s = float(period_s)
        self.m = len(output_map.relative_degrees)
        self.relative_degrees = tuple(output_map.relative_degrees)
        self._Q = [list(map(float, row)) for row in settings.Q]
        self._R = [list(map(float, row)) for row in settings.R] if settings.law == "predictive" else None
        self._R_or_zero = self._R or [[0.0] * self.m for _ in range(self.m)]
        Qa = np.array(self._Q)
        self._diagonal = bool(np.all(Qa == np.diag(np.diag(Qa))))
        self._q_diag = np.diag(Qa).tolist()
        # s_i uses (k_1..k_r) with k_r = 1; z_i uses (k_0..k_r-1)
        self._k_s = [list(row[1:]) + [1.0] for row in settings.gains]
        self._k_z = [list(row) for row in settings.gains]
        self._k0 = [row[0] for row in settings.gains]
        if settings.limits is not None:
            self._lo = [lo for lo, _ in settings.limits]
            self._hi = [hi for _, hi in settings.limits]
        self.x_s = [0.0] * self.m

    def reset(self) -> None:
        """Zero the integral states."""
        self.x_s = [0.0] * self.m

    def update(self, x: Sequence[float], command: Sequence[Sequence[float]]) -> tuple[list[float], list[float]]:
        """Control for state `x` and command derivatives; advances the integral states one period.

        command[i] = [y_ci, y_ci', ..., y_ci^(r_i)]. Returns (u, e) with e_i = y_i - y_ci.
        """
        u, e = self.control(x, command)
        period = self.period_s
        self.x_s = [xs + period * ei for xs, ei in zip(self.x_s, e)]
        return u, e

    def control(self, x: Sequence[float], command: Sequence[Sequence[float]]) -> tuple[list[float], list[float]]:
        """Control for state `x` without advancing the integral states. Returns (u, e)."""
        w, e0, D, _ = self._predicted_free_s(x, command)
        return self._minimise(D, w), e0

    def sliding_variables(self, x: Sequence[float], command: Sequence[Sequence[float]]) -> list[float]:
        """s_i of Eq. (13) at state `x` and the current integral states."""
        return self._predicted_free_s(x, command)[3]

    def _predicted_free_s(self, x: Sequence[float], command: Sequence[Sequence[float]]):
        """w = s + h (a + z - Y_c) (the prediction s(t+h) at u = 0), e = y - y_c, D(x) and s."""
        chain, a, D = self.output_map.lie(x)
        h = self.settings.h
        w, e0, s_all = [], [], []
        for i in range(self.m):
            yc, ch, r = command[i], chain[i], self.relative_degrees[i]
            k_s, k_z = self._k_s[i], self._k_z[i]
            s = self._k0[i] * self.x_s[i]
            z = 0.0
            for j in range(r):
                ej = ch[j] - yc[j]
                s += k_s[j] * ej
                z += k_z[j] * ej
            w.append(s + h * (a[i] + z - yc[r]))
            e0.append(ch[0] - yc[0])
            s_all.append(s)
        return w, e0, D, s_all

    def _normal_equations(self, D: list[list[float]], w: list[float]) -> tuple[list[list[float]], list[float]]:
        """H = R + h^2 D'QD and b = h D'Q w, so that J = 0.5 u'Hu + b'u + const (R = 0 for law 'decoupling')."""
        m, h = self.m, self.settings.h
        if m == 3 and self._diagonal:
            return self._normal_equations3(D, w)
        if self._diagonal:
            QD = [[qi * v for v in row] for qi, row in zip(self._q_diag, D)]
        else:
            Q = self._Q
            QD = [[sum(Q[i][k] * D[k][j] for k in range(m)) for j in range(m)] for i in range(m)]
        h2 = h * h
        H = [list(row) for row in self._R_or_zero]
        b = [0.0] * m
        for k in range(m):
            Dk, QDk, wk = D[k], QD[k], w[k]
            for i in range(m):
                dki = h2 * Dk[i]
                Hi = H[i]
                for j in range(m):
                    Hi[j] += dki * QDk[j]
                b[i] += h * QDk[i] * wk
        return H, b

    def _normal_equations3(self, D: list[list[float]], w: list[float]) -> tuple[list[list[float]], list[float]]:
        """The same for three outputs and a diagonal Q, written out (the hot path of the aircraft)."""
        h = self.settings.h
        h2 = h * h
        q0, q1, q2 = self._q_diag
        (a0, a1, a2), (b0, b1, b2), (c0, c1, c2) = D
        R = self._R_or_zero
        qa0, qa1, qa2 = q0 * a0, q0 * a1, q0 * a2
        qb0, qb1, qb2 = q1 * b0, q1 * b1, q1 * b2
        qc0, qc1, qc2 = q2 * c0, q2 * c1, q2 * c2
        h01 = h2 * (qa0 * a1 + qb0 * b1 + qc0 * c1)
        h02 = h2 * (qa0 * a2 + qb0 * b2 + qc0 * c2)
        h12 = h2 * (qa1 * a2 + qb1 * b2 + qc1 * c2)
        H = [[R[0][0] + h2 * (qa0 * a0 + qb0 * b0 + qc0 * c0), R[0][1] + h01, R[0][2] + h02],
             [R[1][0] + h01, R[1][1] + h2 * (qa1 * a1 + qb1 * b1 + qc1 * c1), R[1][2] + h12],
             [R[2][0] + h02, R[2][1] + h12, R[2][2] + h2 * (qa2 * a2 + qb2 * b2 + qc2 * c2)]]
        w0, w1, w2 = w
        b = [h * (qa0 * w0 + qb0 * w1 + qc0 * w2), h * (qa1 * w0 + qb1 * w1 + qc1 * w2),
             h * (qa2 * w0 + qb2 * w1 + qc2 * w2)]
        return H, b

    def _minimise(self, D: list[list[float]], w: list[float]) -> list[float]:
        """argmin over u of 0.5 (w + hDu)'Q(w + hDu) + 0.5 u'Ru, with the limit rule."""
        h = self.settings.h
        try:
            if self._R is None:
                u = [-v / h for v in solve(D, w)]
            else:
                H, b = self._normal_equations(D, w)
                u = [-v for v in solve(H, b)]
        except SingularMatrixError:
            raise ControllerFailure(f"{self.settings.law} law: D(x) is singular at this state") from None
        if self.settings.limits is None:
            return u
        lo, hi = self._lo, self._hi
        if all(l <= v <= hh for l, v, hh in zip(lo, u, hi)):
            return u
        if self.settings.limit_mode == "clip":
            return [min(max(v, l), hh) for l, v, hh in zip(lo, u, hi)]
        H, b = self._normal_equations(D, w)
        try:
            return solve_box_qp(np.array(H), np.array(b), lo, hi).tolist()
        except RuntimeError as exc:  # no KKT point: H not positive definite to working precision
            raise ControllerFailure(f"{self.settings.law} law: {exc}") from None

    def cost(self, x: Sequence[float], command: Sequence[Sequence[float]], u: Sequence[float]) -> float:
        """J(u) of Eq. (8) with the one-step prediction of Eq. (9), at the current integral state."""
        w, _, D, _ = self._predicted_free_s(x, command)
        s_pred = np.array(w) + self.settings.h * np.array(D) @ np.asarray(u, dtype=float)
        R = np.array(self._R_or_zero)
        uu = np.asarray(u, dtype=float)
        return float(0.5 * (s_pred @ np.array(self._Q) @ s_pred + uu @ R @ uu))
