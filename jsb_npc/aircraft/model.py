"""The paper's 7-state roll-coupled aircraft model, Eq. (26), and its output Lie derivatives.

State x = [p, q, r, alpha, beta, phi, theta] (rad, rad/s); control u = [aileron, rudder,
elevator] (rad). `xdot` is the full model (the simulated plant keeps the small control forces
y_da, y_dr, z_de). The controller's design model neglects the control forces in the first
derivative of each output (Sec. VI and Remark 1), so every supported output has relative
degree 2 with L_f c_i = f_i(x), a_i = grad(f_i) . f and D_i = grad(f_i) . g.
"""

from __future__ import annotations

import math
from types import MappingProxyType
from typing import Sequence

import numpy as np

from .flight_condition import FlightCondition

__all__ = ["PaperAircraftModel", "STATE_NAMES", "STATE_INDEX", "state_index", "CONTROL_NAMES", "OUTPUT_NAMES"]

#: the state vector, in this order everywhere (plants, loop, history columns, [initial] keys)
STATE_NAMES = ("p", "q", "r", "alpha", "beta", "phi", "theta")
#: name -> position in the state vector
STATE_INDEX = MappingProxyType({name: i for i, name in enumerate(STATE_NAMES)})
CONTROL_NAMES = ("aileron", "rudder", "elevator")
#: outputs the aircraft model can control (each of relative degree 2 in the design model)
OUTPUT_NAMES = ("theta", "beta", "phi", "alpha")
_DRIFT_TERMS = ("l_beta", "l_q", "l_r", "l_beta_alpha", "l_r_alpha", "l_p", "i1", "mbar_alpha", "mbar_q", "i2",
                "m_alphadot", "n_beta", "n_r", "n_p", "n_p_alpha", "i3", "n_q", "z_alpha", "y_beta")


def state_index(name: str) -> int:
    """Position of state `name` in the state vector (ValueError listing the states otherwise)."""
    try:
        return STATE_INDEX[name]
    except KeyError:
        raise ValueError(f"unknown state {name!r}; states: {', '.join(STATE_NAMES)}") from None


class PaperAircraftModel:
    """Eq. (26) at one flight condition; plain-float evaluation for speed."""

    n_inputs = len(CONTROL_NAMES)

    def __init__(self, fc: FlightCondition) -> None:
        self.fc = fc
        self.alpha0 = fc.alpha0_rad
        self.theta0 = fc.theta0_rad
        self._use(dict(fc.derivatives), fc.g_over_V)
        self._sin_a0 = math.sin(self.alpha0)
        self._cos_a0 = math.cos(self.alpha0)
        self._cos_t0 = math.cos(self.theta0)

    def _use(self, derivatives: dict[str, float], g_over_V: float) -> None:
        self._d = derivatives
        self._drift_coefficients = tuple(derivatives[k] for k in _DRIFT_TERMS)
        self.g_over_V = g_over_V

    @property
    def derivatives(self) -> dict[str, float]:
        """The derivatives in use (those of `fc`, or rescaled by `set_air_data`)."""
        return dict(self._d)

    def set_air_data(self, V_fps: float, qbar_psf: float) -> None:
        """Rescale the derivatives of `fc` to speed V and dynamic pressure qbar (the FC2-from-FC1 rule)."""
        self._use(self.fc.derivatives_at(V_fps, qbar_psf), self.fc.g_fps2 / V_fps)

    def trim_state(self) -> tuple[float, ...]:
        """The equilibrium x* = (0, 0, 0, alpha0, 0, 0, theta0)."""
        return (0.0, 0.0, 0.0, self.alpha0, 0.0, 0.0, self.theta0)

    # -- drift f(x) and input matrix g(x) -------------------------------------------------
    def drift(self, x: Sequence[float]) -> tuple[float, ...]:
        """f(x) of Eq. (26) as a 7-tuple."""
        (l_beta, l_q, l_r, l_beta_alpha, l_r_alpha, l_p, i1, mbar_alpha, mbar_q, i2, m_alphadot,
         n_beta, n_r, n_p, n_p_alpha, i3, n_q, z_alpha, y_beta) = self._drift_coefficients
        p, q, r, alpha, beta, phi, theta = x
        da = alpha - self.alpha0
        cth, sph, cph = math.cos(theta), math.sin(phi), math.cos(phi)
        grav = self.g_over_V * (cth * cph - self._cos_t0)
        return (
            l_beta * beta + l_q * q + l_r * r + (l_beta_alpha * beta + l_r_alpha * r) * da + l_p * p - i1 * q * r,
            mbar_alpha * da + mbar_q * q + i2 * p * r - m_alphadot * p * beta + m_alphadot * grav,
            n_beta * beta + n_r * r + n_p * p + n_p_alpha * p * da - i3 * p * q + n_q * q,
            q - p * beta + z_alpha * da + grav,
            y_beta * beta + p * (self._sin_a0 + da) - r * self._cos_a0 + self.g_over_V * cth * sph,
            p + math.tan(theta) * (q * sph + r * cph),
            q * cph - r * sph,
        )

    def input_rows(self, x: Sequence[float]) -> tuple[tuple[float, float, float], ...]:
        """g(x) of Eq. (26) as 7 rows of (aileron, rudder, elevator) effectiveness."""
        d = self._d
        da = x[3] - self.alpha0
        l_da = d["l_da"] + d["l_alpha_da"] * da
        n_da = d["n_da"] + d["n_alpha_da"] * da
        return (
            (l_da, d["l_dr"], 0.0),
            (0.0, 0.0, d["mbar_de"]),
            (n_da, d["n_dr"], 0.0),
            (0.0, 0.0, d["z_de"]),
            (d["y_da"], d["y_dr"], 0.0),
            (0.0, 0.0, 0.0),
            (0.0, 0.0, 0.0),
        )

    def f(self, x: Sequence[float]) -> np.ndarray:
        """f(x) as an array."""
        return np.array(self.drift(x))

    def g(self, x: Sequence[float]) -> np.ndarray:
        """g(x) as a 7x3 array."""
        return np.array(self.input_rows(x))

    def xdot(self, x: Sequence[float], u: Sequence[float]) -> tuple[float, ...]:
        """f(x) + g(x) u, the full model including the small control forces."""
        f0, f1, f2, f3, f4, f5, f6 = self.drift(x)
        d = self._d
        da = x[3] - self.alpha0
        ua, ur, ue = u
        return (
            f0 + (d["l_da"] + d["l_alpha_da"] * da) * ua + d["l_dr"] * ur,
            f1 + d["mbar_de"] * ue,
            f2 + (d["n_da"] + d["n_alpha_da"] * da) * ua + d["n_dr"] * ur,
            f3 + d["z_de"] * ue,
            f4 + d["y_da"] * ua + d["y_dr"] * ur,
            f5,
            f6,
        )

    # -- output derivatives ---------------------------------------------------------------
    def drift_gradient(self, name: str, x: Sequence[float]) -> tuple[float, ...]:
        """d f_name / dx (7 entries) for an output state name in OUTPUT_NAMES."""
        p, q, r, alpha, beta, phi, theta = x
        sph, cph, cth = math.sin(phi), math.cos(phi), math.cos(theta)
        gv = self.g_over_V
        if name == "theta":
            return (0.0, cph, -sph, 0.0, 0.0, -q * sph - r * cph, 0.0)
        if name == "phi":
            tth = math.tan(theta)
            return (1.0, tth * sph, tth * cph, 0.0, 0.0, tth * (q * cph - r * sph), (q * sph + r * cph) / (cth * cth))
        if name == "beta":
            return (self._sin_a0 + alpha - self.alpha0, 0.0, -self._cos_a0, p, self._d["y_beta"],
                    gv * cth * cph, -gv * math.sin(theta) * sph)
        if name == "alpha":
            return (-beta, 1.0, 0.0, self._d["z_alpha"], -p, -gv * cth * sph, -gv * math.sin(theta) * cph)
        raise ValueError(f"unknown output {name!r}; allowed: {', '.join(OUTPUT_NAMES)}")
