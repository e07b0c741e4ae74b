"""The paper's model, Eq. (26), as a plant: classical RK4 with the control held over each step."""

from __future__ import annotations

import math
from typing import Sequence

from ..aircraft.flight_condition import FlightCondition
from ..aircraft.model import PaperAircraftModel
from .base import AirData, ControlLimits

__all__ = ["PaperPlant"]


class PaperPlant:
    """Eq. (26) at flight condition `fc` (all control forces kept), integrated by RK4."""

    model_name = "paper"

    def __init__(self, fc: FlightCondition, dt_s: float = 0.001) -> None:
        self.model = PaperAircraftModel(fc)
        self.fc = fc
        self.dt_s = float(dt_s)
        self._x = self.model.trim_state()
        self._u = (0.0, 0.0, 0.0)

    def reset(self, x0: Sequence[float]) -> None:
        self._x = tuple(float(v) for v in x0)
        self._u = (0.0, 0.0, 0.0)

    def step(self, u: Sequence[float], n_steps: int) -> None:
        xdot = self.model.xdot
        dt = self.dt_s
        half = 0.5 * dt
        sixth = dt / 6.0
        x = self._x
        for _ in range(n_steps):
            k1 = xdot(x, u)
            k2 = xdot([xi + half * ki for xi, ki in zip(x, k1)], u)
            k3 = xdot([xi + half * ki for xi, ki in zip(x, k2)], u)
            k4 = xdot([xi + dt * ki for xi, ki in zip(x, k3)], u)
            x = tuple([xi + sixth * (a + 2.0 * (b + c) + d) for xi, a, b, c, d in zip(x, k1, k2, k3, k4)])
        self._x = x
        self._u = tuple(u)

    def state(self) -> tuple[float, ...]:
        return self._x

    def trim_state(self) -> tuple[float, ...]:
        """x* = (0, 0, 0, alpha0, 0, 0, theta0) of the plant's flight condition."""
        return self.model.trim_state()

    def air_data(self) -> AirData:
        """Constant V, qbar, Mach and altitude; n_z, the body-axis normal load factor, from the lift of the
        alpha' equation (L/W = cos theta0 - (V/g)(z_alpha da + z_de dE); the model has no drag): L cos(alpha) / W."""
        fc = self.fc
        d = fc.derivatives
        alpha = self._x[3]
        lift_per_mV = -(d["z_alpha"] * (alpha - fc.alpha0_rad) + d["z_de"] * self._u[2])
        nz = (math.cos(fc.theta0_rad) + lift_per_mV / fc.g_over_V) * math.cos(alpha)
        return AirData(fc.V_fps, fc.qbar_psf, fc.mach, fc.altitude_ft, nz)

    def control_limits_rad(self) -> ControlLimits:
        """The paper's model has no actuators: no bounds."""
        return None

    def close(self) -> None:
        """Nothing to release."""
