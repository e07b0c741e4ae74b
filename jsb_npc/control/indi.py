"""Incremental nonlinear dynamic inversion (Sieberling, Chu & Mulder, JGCD 2010; Smeur, Chu & de Croon, JGCD 2016):

    u = u_0 + D(x)^-1 (nu - y_0''),

with u_0 the actuator positions measured now, y_0'' the output accelerations measured now
(grad(L_f c)(x) . dx/dt, dx/dt from the plant's rate and acceleration sensors), D the design model's, and nu the
same error dynamics as the other laws: the decoupling law's ds/dt = -s/h, i.e.

    nu_i = y_ci'' - k_i1 (L_f c_i - y_ci') - k_i0 e_i - s_i / h,   s_i = (L_f c_i - y_ci') + k_i1 e_i + k_i0 x_si.

Where y_0'' = a(x) + D u_0 exactly (the design model is the truth, no delay), u is the decoupling law's (Eq. 19);
INDI does not use a(x), so drift errors do not enter. `filter_hz` > 0 low-passes the accelerations with a
second-order Butterworth filter at the controller rate; `synchronised` passes the actuator positions through the
same filter and the same delay as the measured rates (per actuator the [sensors] delay of the rate of the axis it
drives: aileron p, rudder r, elevator q), so that the increment compares signals of the same age (Sieberling et
al.; Smeur et al.). The limits clip u.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ..aircraft.model import as_state, gradient, trig
from .law import ControllerError, ControllerFailure, ControllerSettings
from .oracle import SingularLaw, checked_solve

__all__ = ["IndiSettings", "IndiController", "INDI_AXES"]

#: the body rate of the axis each control drives, whose measured derivative its position is synchronised with
INDI_AXES = {"aileron": "p", "rudder": "r", "elevator": "q"}


@dataclass(frozen=True)
class IndiSettings:
    """[controller.indi]: the measurement filter's corner (Hz; 0: none) and whether the actuator positions are
    filtered alike."""

    filter_hz: float = 0.0
    synchronised: bool = True


class _LowPass:
    """A second-order Butterworth low-pass per channel, started at rest at the first sample."""

    def __init__(self, corner_hz: float, rate_hz: float, channels: int) -> None:
        from scipy import signal  # here: scipy.signal costs a second and tens of MB to import, for a law option

        if not 0.0 < corner_hz < 0.5 * rate_hz:
            raise ControllerError(f"controller.indi.filter_hz={corner_hz:g}: allowed 0 (none) or between 0 and the "
                                  f"Nyquist frequency {0.5 * rate_hz:g} Hz of the controller")
        self.sos = signal.butter(2, corner_hz, fs=rate_hz, output="sos")
        self._zi, self._filter = signal.sosfilt_zi, signal.sosfilt
        self.channels = channels
        self.state: np.ndarray | None = None

    def __call__(self, value: np.ndarray) -> np.ndarray:
        if self.state is None:
            self.state = self._zi(self.sos)[:, :, None] * value[None, None, :]
        out, self.state = self._filter(self.sos, value[None, :], axis=0, zi=self.state)
        return out[0]


class IndiController:
    """The INDI law on an aircraft output map (relative degree 2 each); `observe` gives it the plant's measured
    dx/dt and actuator positions before each `update`; `delay_periods` (one per control) is the age of the
    measured rate of the axis the control drives (periods), which synchronised positions are delayed by alike."""

    #: flown by the Python law driver (sim.drivers.run_python_law)
    compiled = None
    uncompiled_reason = "the INDI law"

    def __init__(self, output_map, settings: ControllerSettings, period_s: float,
                 indi: IndiSettings = IndiSettings(), delay_periods: Sequence[int] = (0, 0, 0)) -> None:
        settings.validate(output_map.relative_degrees)
        if set(output_map.relative_degrees) != {2} or not hasattr(output_map, "index"):
            raise ControllerError("controller.law = 'indi': needs aircraft outputs of relative degree 2")
        self.output_map, self.settings, self.period_s, self.indi = output_map, settings, float(period_s), indi
        self.delay_periods = tuple(int(d) for d in delay_periods)
        self.m = len(output_map.relative_degrees)
        self.relative_degrees = tuple(output_map.relative_degrees)
        gains = np.array(settings.gains, dtype=float)
        self._k0, self._k1 = gains[:, 0], gains[:, 1]
        self.reset()

    def reset(self) -> None:
        """Zero the integral states, forget the measurements and the filters' state."""
        self._x_s = np.zeros(self.m)
        self._xdot: np.ndarray | None = None
        self._u0: np.ndarray | None = None
        rate = 1.0 / self.period_s
        hz = self.indi.filter_hz
        self._accelerations = _LowPass(hz, rate, self.m) if hz > 0 else None
        self._positions = _LowPass(hz, rate, self.m) if hz > 0 and self.indi.synchronised else None
        self._aged = deque(maxlen=max(self.delay_periods) + 1) if self.indi.synchronised else None

    def observe(self, xdot: Sequence[float], positions: Sequence[float]) -> None:
        """The plant's measured dx/dt (7) and actuator positions (3, law rad) now."""
        self._xdot, self._u0 = np.asarray(xdot, dtype=float), np.asarray(positions, dtype=float)

    def update(self, x: Sequence[float], command: Sequence[Sequence[float]]) -> tuple[np.ndarray, np.ndarray]:
        """u and e at state x and command derivatives (m x 3); advances the integral states one period."""
        if self._xdot is None:
            raise ControllerError("the INDI law needs observe(dx/dt, positions) before each update")
        x = as_state(x)
        e, nu, D = self.error_dynamics(x, command, self._x_s)
        y0 = self.output_accelerations(x, self._xdot)
        u0 = self._u0
        if self._aged is not None:  # each position of its rate's age (the first held until then)
            self._aged.append(u0)
            newest = len(self._aged) - 1
            u0 = np.array([self._aged[max(newest - d, 0)][j] for j, d in enumerate(self.delay_periods)])
        if self._accelerations is not None:
            y0 = self._accelerations(y0)
        if self._positions is not None:
            u0 = self._positions(u0)
        u = self.increment(u0, D, nu, y0)
        if self.settings.limits is not None:
            u = np.clip(u, [b[0] for b in self.settings.limits], [b[1] for b in self.settings.limits])
        self._x_s = self._x_s + self.period_s * e
        return u, e

    def error_dynamics(self, x: np.ndarray, command: np.ndarray, x_s: np.ndarray
                       ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(e, nu, D) at state x (rad), command derivatives (m x 3) and integral states x_s: the errors, the
        demanded output accelerations nu (rad/s^2) and the design model's D(x)."""
        command = np.asarray(command, dtype=float)
        chain, _, D = self.output_map.lie(x)
        e = chain[:, 0] - command[:, 0]
        e_dot = chain[:, 1] - command[:, 1]
        s = e_dot + self._k1 * e + self._k0 * x_s
        return e, command[:, 2] - self._k1 * e_dot - self._k0 * e - s / self.settings.h, np.asarray(D, dtype=float)

    def output_accelerations(self, x: np.ndarray, xdot: np.ndarray) -> np.ndarray:
        """y_0'' = grad(L_f c_i)(x) . dx/dt per output (rad/s^2), the design model's gradients."""
        d, trig_x = self.output_map.model.parameters, trig(x)
        rows = np.empty((self.m, 7))
        for i, k in enumerate(self.output_map.index):
            gradient(k, x, d, rows[i], trig_x)
        return rows @ xdot

    @staticmethod
    def increment(u0: np.ndarray, D: np.ndarray, nu: np.ndarray, y0: np.ndarray) -> np.ndarray:
        """u = u_0 + D^-1 (nu - y_0''), before the limits."""
        try:
            return u0 + checked_solve(D, nu - y0)
        except SingularLaw as exc:
            raise ControllerFailure(f"indi law: D(x) is singular at this state ({exc})") from None
