"""Where JSBSim's exact 6-DOF kinematics and the paper's small-angle alpha', beta' differ.

With the same aerodynamic forces (the paper-matching aircraft at constant V = V0), the exact
equations and Eq. (26) differ by

    d_alpha' = [p beta - tan(beta)(p cos alpha + r sin alpha)]                         (rate coupling)
             + [(g3 - g cos(alpha0 - theta0)) / (V cos beta) - (g/V)(cos theta cos phi - cos theta0)]  (gravity)
             + (1/cos(beta) - 1)(z_alpha da + z_de dE)                                  (force projection)
    d_beta'  = [p (sin alpha - sin alpha0 - da) - r (cos alpha - cos alpha0)]          (rate coupling)
             + [g2 - g cos theta sin phi] / V                                           (gravity)

with g3 = g (sin theta sin alpha + cos theta cos phi cos alpha) and
g2 = g (sin theta cos alpha sin beta + cos theta sin phi cos beta - cos theta cos phi sin alpha sin beta).
These are exactly the terms the verification switch (`plant.kinematics = "paper"`) cancels.
"""

from __future__ import annotations

import numpy as np

from .flight_condition import FlightCondition

__all__ = ["kinematic_gap"]


def kinematic_gap(fc: FlightCondition, x: np.ndarray, elevator: np.ndarray) -> dict[str, np.ndarray]:
    """Exact-minus-paper alpha' and beta' (rad/s) along states x (N x 7) and elevator (N), split by cause."""
    d = fc.derivatives
    p, q, r, alpha, beta, phi, theta = (x[:, i] for i in range(7))
    g, V = fc.g_fps2, fc.V_fps
    a0, t0 = fc.alpha0_rad, fc.theta0_rad
    da = alpha - a0
    g3 = g * (np.sin(theta) * np.sin(alpha) + np.cos(theta) * np.cos(phi) * np.cos(alpha))
    g2 = g * (np.sin(theta) * np.cos(alpha) * np.sin(beta) + np.cos(theta) * np.sin(phi) * np.cos(beta)
              - np.cos(theta) * np.cos(phi) * np.sin(alpha) * np.sin(beta))
    alpha_rates = p * beta - np.tan(beta) * (p * np.cos(alpha) + r * np.sin(alpha))
    alpha_gravity = (g3 - g * np.cos(a0 - t0)) / (V * np.cos(beta)) - (g / V) * (np.cos(theta) * np.cos(phi) - np.cos(t0))
    alpha_projection = (1.0 / np.cos(beta) - 1.0) * (d["z_alpha"] * da + d["z_de"] * elevator)
    beta_rates = p * (np.sin(alpha) - np.sin(a0) - da) - r * (np.cos(alpha) - np.cos(a0))
    beta_gravity = (g2 - g * np.cos(theta) * np.sin(phi)) / V
    return {
        "alpha_rates": alpha_rates,
        "alpha_gravity": alpha_gravity,
        "alpha_projection": alpha_projection,
        "alpha_total": alpha_rates + alpha_gravity + alpha_projection,
        "beta_rates": beta_rates,
        "beta_gravity": beta_gravity,
        "beta_total": beta_rates + beta_gravity,
    }
