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

from ..aircraft.model import as_state
from ..aircraft.outputs import AircraftOutputs, ScheduledAircraftOutputs
from .rules import LAWS, LIMIT_MODES, ControllerError, check_hurwitz
from .oracle import SingularLaw, minimise, predicted_free_s
from .step import LIMIT_CODES, NO_ZERO_DYNAMICS, WORK_SIZE, active_sets, law_step
from .zero_dynamics import ZeroDynamicsCost, stacked

__all__ = [
    "OutputMap",
    "ScheduledOutputMap",
    "ControllerSettings",
    "PredictiveController",
    "CompiledLaw",
    "ControllerError",
    "ControllerFailure",
    "LAWS",
    "LIMIT_MODES",
    "check_hurwitz",
]

class ControllerFailure(RuntimeError):
    """The law cannot be evaluated at this state (singular D): the run ends with status controller_failed."""


class OutputMap(Protocol):
    """What the controller needs of a model: relative degrees and the Lie-derivative chain."""

    names: tuple[str, ...]
    relative_degrees: tuple[int, ...]

    def lie(self, x: Sequence[float]) -> tuple[Sequence[Sequence[float]], Sequence[float], Sequence[Sequence[float]]]:
        """(chain, a, D): chain[i][j] = L_f^j c_i (j < r_i), a_i = L_f^r_i c_i, D_i = L_g L_f^(r_i-1) c_i."""
        ...


@runtime_checkable
class ScheduledOutputMap(OutputMap, Protocol):
    """An output map whose design model follows the plant's measured airspeed and dynamic pressure."""

    def update_air_data(self, V_fps: float, qbar_psf: float) -> None:
        """Rescale the design model to V (ft/s) and qbar (lbf/ft^2); called before each control update."""
        ...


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
        if not (isinstance(self.law, str) and self.law):
            raise ControllerError(f"law={self.law!r}: a law's name, e.g. {', '.join(LAWS)}")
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


@dataclass(frozen=True)
class CompiledLaw:
    """The compiled law's arrays (control.step.law_step) for a controller it covers: three aircraft outputs
    (their state indices), diagonal Q; R any (zero for the decoupling law); the zero-dynamics cost's states and
    weights (empty without one) and its reference schedule: starts (s) and values (rad, one row per start)."""

    index: np.ndarray
    k0: np.ndarray
    k1: np.ndarray
    q: np.ndarray
    R: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    combos: np.ndarray
    decoupling: int
    limit_mode: int
    zd_index: np.ndarray
    zd_q: np.ndarray
    zd_starts: np.ndarray
    zd_values: np.ndarray


def _compiled_law(output_map: OutputMap, settings: ControllerSettings, Q: np.ndarray, R: np.ndarray,
                  zero_dynamics: ZeroDynamicsCost | None) -> CompiledLaw | str:
    """The compiled law's arrays, or why it does not cover this controller."""
    if type(output_map) not in (AircraftOutputs, ScheduledAircraftOutputs) or len(output_map.names) != 3:
        return "an output map other than three aircraft outputs"
    if np.count_nonzero(Q - np.diag(np.diag(Q))):
        return "a full Q"
    limits = settings.limits
    lo = np.array([b[0] for b in limits] if limits else [-np.inf] * 3)
    hi = np.array([b[1] for b in limits] if limits else [np.inf] * 3)
    return CompiledLaw(index=np.array(output_map.index, dtype=np.int64), k0=np.array([k[0] for k in settings.gains]),
                       k1=np.array([k[1] for k in settings.gains]), q=np.diag(Q).copy(), R=R.copy(), lo=lo, hi=hi,
                       combos=active_sets(lo, hi), decoupling=int(settings.law == "decoupling"),
                       limit_mode=LIMIT_CODES[None if limits is None else settings.limit_mode],
                       **_zero_dynamics_arrays(zero_dynamics))


def _zero_dynamics_arrays(cost: ZeroDynamicsCost | None) -> dict[str, np.ndarray]:
    """CompiledLaw's zero-dynamics fields of `cost` (empty arrays without one)."""
    if cost is None:
        return {"zd_index": NO_ZERO_DYNAMICS[0], "zd_q": NO_ZERO_DYNAMICS[1], "zd_starts": NO_ZERO_DYNAMICS[2],
                "zd_values": np.zeros((0, 0))}
    return {"zd_index": np.array(cost.index, dtype=np.int64), "zd_q": np.array(cost.q, dtype=float),
            "zd_starts": np.array([start for start, _ in cost.schedule], dtype=float),
            "zd_values": np.array([values for _, values in cost.schedule], dtype=float).reshape(len(cost.schedule), -1)}


class PredictiveController:
    """Eq. (12) (or Eq. 19 for law='decoupling') with integral states; call `update` once per period.

    Three aircraft outputs with a diagonal Q fly the compiled law (`control.step`, `compiled` is its arrays, and
    `uncompiled_reason` is '' then); any other output map the general numpy law (`control.oracle`)."""

    def __init__(self, output_map: OutputMap, settings: ControllerSettings, period_s: float,
                 zero_dynamics: ZeroDynamicsCost | None = None) -> None:
        settings.validate(output_map.relative_degrees)
        if settings.law not in ("predictive", "decoupling"):
            raise ControllerError(f"law={settings.law!r}: PredictiveController flies predictive and decoupling "
                                  "(indi: control.indi.IndiController)")
        self.output_map = output_map
        self.settings = settings
        self.period_s = float(period_s)
        self.m = len(output_map.relative_degrees)
        self.relative_degrees = tuple(output_map.relative_degrees)
        self.Q = np.array(settings.Q, dtype=float)
        #: R of the cost (zero for the decoupling law)
        self.R = np.array(settings.R, dtype=float) if settings.law == "predictive" else np.zeros((self.m, self.m))
        #: the zero-dynamics cost where it has a weight (control.zero_dynamics; None: Eq. 12 itself)
        self.zero_dynamics = zero_dynamics if zero_dynamics is not None and zero_dynamics.active else None
        if self.zero_dynamics is not None and settings.law != "predictive":
            raise ControllerError("controller.zero_dynamics: a weight on the zero dynamics needs law = 'predictive' "
                                  "(Eq. 19 inverts D exactly; there is nothing left to trade)")
        compiled = _compiled_law(output_map, settings, self.Q, self.R, self.zero_dynamics)
        self.compiled: CompiledLaw | None = compiled if isinstance(compiled, CompiledLaw) else None
        self.uncompiled_reason = "" if self.compiled else compiled
        self._x_s = np.zeros(self.m)
        self._k = 0  # periods flown since reset: the zero-dynamics reference's time

    @property
    def x_s(self) -> np.ndarray:
        """The integral states (rad s), a copy."""
        return self._x_s.copy()

    @x_s.setter
    def x_s(self, values: Sequence[float]) -> None:
        values = np.array(values, dtype=float)
        if values.shape != (self.m,):
            raise ControllerError(f"x_s: expected {self.m} integral states, got shape {values.shape}")
        self._x_s = values

    def reset(self) -> None:
        """Zero the integral states and the clock."""
        self._x_s = np.zeros(self.m)
        self._k = 0

    def update(self, x: Sequence[float], command: Sequence[Sequence[float]]) -> tuple[np.ndarray, np.ndarray]:
        """Control for state `x` and command derivatives; advances the integral states one period.

        command[i] = [y_ci, y_ci', ..., y_ci^(r_i)]. Returns (u, e) with e_i = y_i - y_c_i.
        """
        if self.compiled is not None:
            u, e = self._compiled_step(x, command, self._x_s)
            self._k += 1
            return u, e
        u, e = self.control(x, command)
        self._x_s = self._x_s + self.period_s * e
        self._k += 1
        return u, e

    def control(self, x: Sequence[float], command: Sequence[Sequence[float]]) -> tuple[np.ndarray, np.ndarray]:
        """Control for state `x` without advancing the integral states. Returns (u, e)."""
        if self.compiled is not None:
            return self._compiled_step(x, command, self._x_s.copy())
        chain, a, D = self.output_map.lie(x)
        w, e, _ = predicted_free_s(chain, a, command, self._x_s, self.settings.gains, self.settings.h)
        D, w, Q = self._stacked(x, D, w)
        try:
            u = minimise(D, w, Q, self.R, self.settings.h, self.settings.law == "decoupling", self.settings.limits,
                         self.settings.limit_mode)
        except SingularLaw as exc:
            raise ControllerFailure(f"{self.settings.law} law: D(x) is singular at this state ({exc})") from None
        return u, e

    def _compiled_step(self, x, command, x_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        c, m = self.compiled, self.m
        u, e = np.empty(m), np.empty(m)
        command = np.asarray(command, dtype=float)
        if command.ndim != 2 or command.shape[0] != m or command.shape[1] < 3:
            raise ControllerError(f"command: expected {m} rows of (y_c, y_c', y_c''), got shape {command.shape}")
        if not law_step(as_state(x), np.ascontiguousarray(command[:, :3]),
                        self.output_map.model.parameters, c.index, c.k0, c.k1, x_s, self.settings.h, c.q, c.R,
                        c.decoupling, c.limit_mode, c.lo, c.hi, c.combos, self.period_s, np.empty((3, 2)),
                        np.empty((3, 3)), np.empty((3, 3)), np.empty(WORK_SIZE), u, e, c.zd_index, c.zd_q,
                        self._zero_dynamics_reference()):
            raise ControllerFailure(f"{self.settings.law} law: D(x) is singular at this state")
        return u, e

    def _zero_dynamics_reference(self) -> np.ndarray:
        """eta_c at this update's time (empty without the cost)."""
        if self.zero_dynamics is None:
            return NO_ZERO_DYNAMICS[2]
        return self.zero_dynamics.reference(self._k * self.period_s)

    def sliding_variables(self, x: Sequence[float], command: Sequence[Sequence[float]]) -> np.ndarray:
        """s_i of Eq. (13) at state `x` and the current integral states."""
        chain, a, _ = self.output_map.lie(x)
        return predicted_free_s(chain, a, command, self._x_s, self.settings.gains, self.settings.h)[2]

    def _stacked(self, x, D, w) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(D, w, Q) of the cost minimised: Eq. (12)'s, with the zero-dynamics rows stacked where it has them."""
        if self.zero_dynamics is None:
            return D, w, self.Q
        return stacked(D, w, self.Q, self.zero_dynamics, x, self.output_map.model.parameters, self.settings.h,
                       self._k * self.period_s)

    def cost(self, x: Sequence[float], command: Sequence[Sequence[float]], u: Sequence[float]) -> float:
        """J(u) of Eq. (8) with the one-step prediction of Eq. (9) (and the zero-dynamics term where set), at the
        current integral state."""
        chain, a, D = self.output_map.lie(x)
        w, _, _ = predicted_free_s(chain, a, command, self._x_s, self.settings.gains, self.settings.h)
        D, w, Q = self._stacked(x, D, w)
        uu = np.asarray(u, dtype=float)
        s_pred = w + self.settings.h * np.asarray(D, dtype=float) @ uu
        return float(0.5 * (s_pred @ Q @ s_pred + uu @ self.R @ uu))
