"""The truth's Lie derivatives of a JSBSim aircraft without a closed form (`jsbsim-aircraft`), by probing: each probe
is a fresh FGFDMExec at a state, control and air data, read after zero-length steps (`JSBSimAircraftPlant.probe`,
the machinery of `identify`). For the certificate of Sec. IV at a state x (the law's controls u = 0 for the drift):

    f(x) = xdot(x, 0),   g(x) e_j = [xdot(x, +du e_j) - xdot(x, -du e_j)] / 2du,
    grad f_k = [f(x + dx e_j) - f(x - dx e_j)] / 2dx (j = 1..7),
    L_f c = f_k,  a = grad f_k . f,  D = grad f_k . g,

with xdot's p', q', r', alpha', beta' JSBSim's (aerodynamics, engines and the FCS as the aircraft has them) and
phi', theta' the Euler kinematics. The speed and altitude are held at the run's logged values (the 7-state model has
none: their change over a probe is not a state of the law). 21 probes per state, 1 more for s at the next period.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

__all__ = ["PROBE_STEP", "probed_rates", "probed_lie", "probed_first_derivatives", "PROBES_PER_STATE"]

#: the central-difference steps of the probes (rad, rad/s): 0.057 deg, small against the tables' breakpoints
PROBE_STEP = 1e-3
#: probes per state of `probed_lie`: f, two per control, two per state
PROBES_PER_STATE = 1 + 2 * 3 + 2 * 7


def probed_rates(plant, x: Sequence[float], u: Sequence[float], air: tuple[float, float]) -> np.ndarray:
    """xdot (7) of the aircraft at state x, law controls u (rad) and (V ft/s, altitude ft)."""
    p, q, r, _, _, phi, theta = (float(v) for v in x)
    rates = plant.probe(x, u, air=air)
    return np.array([rates["pdot"], rates["qdot"], rates["rdot"], rates["alphadot"], rates["betadot"],
                     p + math.tan(theta) * (q * math.sin(phi) + r * math.cos(phi)),
                     q * math.cos(phi) - r * math.sin(phi)])


def probed_lie(plant, X: np.ndarray, index: Sequence[int], air: np.ndarray,
               step: float = PROBE_STEP) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(L_f c, a, D) of the outputs x[index] per row of X (rows x m, rows x m, rows x m x 3), air per row (V, h)."""
    rows, m = len(X), len(index)
    L1, A, D = np.empty((rows, m)), np.empty((rows, m)), np.empty((rows, m, 3))
    zero = np.zeros(3)
    for k, (x, at) in enumerate(zip(np.asarray(X, dtype=float), air)):
        at = (float(at[0]), float(at[1]))
        f = probed_rates(plant, x, zero, at)
        g = np.column_stack([(probed_rates(plant, x, step * e, at) - probed_rates(plant, x, -step * e, at)) / (2 * step)
                             for e in np.eye(3)])
        gradient = np.column_stack([(probed_rates(plant, x + step * e, zero, at)
                                     - probed_rates(plant, x - step * e, zero, at)) / (2 * step) for e in np.eye(7)])
        rows_k = gradient[list(index)]
        L1[k], A[k], D[k] = f[list(index)], rows_k @ f, rows_k @ g
    return L1, A, D


def probed_first_derivatives(plant, X: np.ndarray, index: Sequence[int], air: np.ndarray) -> np.ndarray:
    """L_f c = f_k(x) of the outputs per row of X (rows x m): one probe each."""
    zero = np.zeros(3)
    return np.array([probed_rates(plant, x, zero, (float(at[0]), float(at[1])))[list(index)]
                     for x, at in zip(np.asarray(X, dtype=float), air)]).reshape(len(X), len(index))
