"""The paper's model, Eq. (26), as a plant: classical RK4 with the control held over each step (`rk4_steps`, the
one implementation both loops fly)."""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from ..aircraft.flight_condition import FlightCondition
from ..aircraft.model import A0, CT0, GV, Z_ALPHA, Z_DE, PaperAircraftModel, as_controls, as_state, xdot
from ..jit import jit
from .base import AirData, ControlLimits

__all__ = ["PaperPlant", "rk4_steps", "normal_load_factor"]


@jit
def rk4_steps(x, u, d, dt, n_steps, work):
    """x advanced in place by `n_steps` RK4 steps of dt (s) of xdot(x, u) with parameters d; work (5 x 7)."""
    k1_, k2_, k3_, k4_, tmp = work[0], work[1], work[2], work[3], work[4]
    half = 0.5 * dt
    sixth = dt / 6.0
    for _ in range(n_steps):
        xdot(x, u, d, k1_)
        for i in range(7):
            tmp[i] = x[i] + half * k1_[i]
        xdot(tmp, u, d, k2_)
        for i in range(7):
            tmp[i] = x[i] + half * k2_[i]
        xdot(tmp, u, d, k3_)
        for i in range(7):
            tmp[i] = x[i] + dt * k3_[i]
        xdot(tmp, u, d, k4_)
        for i in range(7):
            x[i] = x[i] + sixth * (k1_[i] + 2.0 * (k2_[i] + k3_[i]) + k4_[i])


@jit
def normal_load_factor(alpha, elevator, d):
    """n_z (g), the body-axis normal load factor, from the lift of the alpha' equation (L/W = cos theta0 -
    (V/g)(z_alpha da + z_de dE); the model has no drag): L cos(alpha) / W."""
    lift_per_mV = -(d[Z_ALPHA] * (alpha - d[A0]) + d[Z_DE] * elevator)
    return (d[CT0] + lift_per_mV / d[GV]) * math.cos(alpha)


class PaperPlant:
    """Eq. (26) at flight condition `fc` (all control forces kept), integrated by RK4."""

    model_name = "paper"

    def __init__(self, fc: FlightCondition, dt_s: float = 0.001) -> None:
        self.model = PaperAircraftModel(fc)
        self.fc = fc
        self.dt_s = float(dt_s)
        self._work = np.empty((5, 7))
        self.reset(self.model.trim_state())

    def reset(self, x0: Sequence[float], u0: Sequence[float] = (0.0, 0.0, 0.0)) -> None:
        self._x = as_state(x0, "x0")
        self._u = as_controls(u0, "u0")

    def step(self, u: Sequence[float], n_steps: int) -> None:
        self._u = as_controls(u)
        if isinstance(n_steps, bool) or not isinstance(n_steps, (int, np.integer)) or n_steps < 0:
            raise ValueError(f"n_steps {n_steps!r}: expected a whole number >= 0")
        rk4_steps(self._x, self._u, self.model.parameters, self.dt_s, int(n_steps), self._work)

    def resume_after_loop(self, x: Sequence[float], u: Sequence[float]) -> None:
        """Take back where a compiled loop left this plant: its state and the control of its last step."""
        self._x, self._u = as_state(x), as_controls(u)

    def state(self) -> tuple[float, ...]:
        return tuple(self._x.tolist())

    def state_derivative(self) -> np.ndarray:
        """dx/dt now (rad/s, rad/s^2) with the control of the last step: what ideal rate and acceleration sensors
        read (the INDI law's measurement)."""
        f = np.empty(7)
        xdot(self._x, self._u, self.model.parameters, f)
        return f

    def trim_state(self) -> tuple[float, ...]:
        """x* = (0, 0, 0, alpha0, 0, 0, theta0) of the plant's flight condition."""
        return self.model.trim_state()

    def air_data(self) -> AirData:
        """Constant V, qbar, Mach and altitude; n_z from the lift (normal_load_factor)."""
        fc = self.fc
        nz = normal_load_factor(self._x[3], self._u[2], self.model.parameters)
        return AirData(fc.V_fps, fc.qbar_psf, fc.mach, fc.altitude_ft, nz)

    def control_limits_rad(self) -> ControlLimits:
        """The paper's model has no actuators: no bounds."""
        return None

    def close(self) -> None:
        """Nothing to release."""
