"""The linearised zero dynamics of an output choice on the paper model (Sec. III): the dynamics left when the outputs
are held on their reference, as the transmission zeros of the model linearised at a state.

For the square system (A, B, C) (m outputs, m controls) the zero dynamics' eigenvalues are the finite generalised
eigenvalues of the Rosenbrock pencil [[A, B], [C, 0]] - lambda [[I, 0], [0, 0]]: n - sum r_i of them for a system
of relative degrees r_i. A and B are central differences of Eq. (26) (`model.xdot`, every control force); the
design model's convention (Sec. VI: the control forces neglected in the first derivative of the outputs) drops the
control rows of the states in `neglect` (beta': y_da, y_dr).

Closed forms at a level trim (theta0 = 0, the lateral states zero), derived in the documentation's theory page:

- (theta, beta, phi): one coordinate, alpha: lambda = z_alpha - z_de mbar_alpha / mbar_de (stable on FC1 and FC2);
- (gamma, beta, phi), gamma = theta - alpha with the tail force z_de kept (relative degrees 1, 2, 2): two, (alpha,
  q): lambda^2 - mbar_q lambda - (mbar_alpha - mbar_de z_alpha / z_de) = 0, a real pair of either sign
  (non-minimum-phase) wherever mbar_alpha - mbar_de z_alpha / z_de > 0.

`FlightPathOutputs` is that gamma output map, for the numpy law (`control.oracle`): it is not a scenario output
(no weight of the zero-dynamics cost stabilises its loop; see `closed_loop_jacobian` and the theory page).
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
import scipy.linalg

from ..aircraft.flight_condition import FlightCondition
from ..aircraft.model import STATE_INDEX, PaperAircraftModel, as_state, lie

__all__ = ["output_rows", "jacobians", "transmission_zeros", "linearised_zero_dynamics", "closed_form_zero_dynamics",
           "FlightPathOutputs", "closed_loop_jacobian"]

_E = np.eye(7)
#: the outputs as rows of the state: c(x) = C x for each (gamma = theta - alpha, the flight-path angle in the
#: vertical plane at wings level)
ROWS = {"theta": _E[6], "beta": _E[4], "phi": _E[5], "alpha": _E[3], "gamma": _E[6] - _E[3]}


def output_rows(outputs: Sequence[str]) -> np.ndarray:
    """C (m x 7) of the named outputs."""
    unknown = [o for o in outputs if o not in ROWS]
    if unknown:
        raise ValueError(f"outputs: unknown {unknown}; allowed {', '.join(ROWS)}")
    return np.vstack([ROWS[o] for o in outputs])


def jacobians(model: PaperAircraftModel, x: Sequence[float] | None = None, u: Sequence[float] | None = None,
              step: float = 1e-6) -> tuple[np.ndarray, np.ndarray]:
    """(A, B): d xdot / dx and d xdot / du of Eq. (26) (every control force) at (x, u), by central differences."""
    x = as_state(model.trim_state() if x is None else x)
    u = np.zeros(3) if u is None else np.asarray(u, dtype=float)
    A = np.column_stack([(model.xdot(x + step * e, u) - model.xdot(x - step * e, u)) / (2 * step) for e in _E])
    B = np.column_stack([(model.xdot(x, u + step * e) - model.xdot(x, u - step * e)) / (2 * step) for e in np.eye(3)])
    return A, B


def transmission_zeros(A: np.ndarray, B: np.ndarray, C: np.ndarray) -> np.ndarray:
    """The finite generalised eigenvalues of the Rosenbrock pencil of the square system (A, B, C), sorted."""
    n, m = A.shape[0], B.shape[1]
    M = np.block([[A, B], [C, np.zeros((C.shape[0], m))]])
    N = np.zeros_like(M)
    N[:n, :n] = np.eye(n)
    values = scipy.linalg.eig(M, N, right=False)
    return np.sort_complex(values[np.isfinite(values)])


def linearised_zero_dynamics(model: PaperAircraftModel, outputs: Sequence[str], x: Sequence[float] | None = None,
                             u: Sequence[float] | None = None, neglect: Sequence[str] = ("beta",)) -> np.ndarray:
    """The eigenvalues of the outputs' zero dynamics linearised at (x, u) (default: the trim), the control forces of
    the states `neglect` dropped as the design model drops them (Sec. VI; () for the full Eq. 26)."""
    A, B = jacobians(model, x, u)
    B = B.copy()
    for name in neglect:
        B[STATE_INDEX[name]] = 0.0
    return transmission_zeros(A, B, output_rows(outputs))


def closed_form_zero_dynamics(fc: FlightCondition, outputs: Sequence[str]) -> np.ndarray:
    """The closed forms of the module's docstring at the level trim of `fc`, sorted."""
    d = fc.derivatives
    if tuple(outputs) == ("theta", "beta", "phi"):
        return np.array([d["z_alpha"] - d["z_de"] * d["mbar_alpha"] / d["mbar_de"]], dtype=complex)
    if tuple(outputs) == ("gamma", "beta", "phi"):
        stiffness = d["mbar_alpha"] - d["mbar_de"] * d["z_alpha"] / d["z_de"]
        return np.sort_complex(np.roots([1.0, -d["mbar_q"], -stiffness]).astype(complex))
    raise ValueError(f"outputs {list(outputs)}: closed forms for (theta, beta, phi) and (gamma, beta, phi) only")


class FlightPathOutputs:
    """(gamma, beta, phi) of the design model, gamma = theta - alpha with the tail force z_de kept: relative degrees
    (1, 2, 2), L_f gamma = f_theta - f_alpha, D_gamma = g_theta - g_alpha = (0, 0, -z_de); beta and phi as
    `AircraftOutputs` has them. For the numpy law (`control.oracle`), which takes any relative degrees."""

    names = ("gamma", "beta", "phi")
    relative_degrees = (1, 2, 2)

    def __init__(self, model: PaperAircraftModel) -> None:
        self.model = model

    def lie(self, x: Sequence[float]) -> tuple[list, np.ndarray, np.ndarray]:
        x = as_state(x)
        chain, a, D = np.empty((2, 2)), np.empty(2), np.empty((2, 3))
        lie(x, self.model.parameters, np.array([4, 5], dtype=np.int64), chain, a, D, np.empty(7), np.empty(7))
        f, g = self.model.f(x), self.model.g(x)
        return ([[x[6] - x[3]], list(chain[0]), list(chain[1])], np.array([f[6] - f[3], *a]),
                np.vstack([g[6] - g[3], D]))


def closed_loop_jacobian(controller, model: PaperAircraftModel, command: Sequence[Sequence[float]],
                         step: float = 1e-6) -> np.ndarray:
    """d/dz of the loop z = (x, x_s) flown continuously by `controller` on Eq. (26) (every control force) with the
    command held at `command`, at z = (trim, 0), by central differences: x' = f(x) + g(x) u(x, x_s), x_s' = e."""
    trim = np.array(model.trim_state())
    m = len(controller.relative_degrees)
    saved = controller.x_s

    def field(z: np.ndarray) -> np.ndarray:
        controller.x_s = z[7:]
        u, e = controller.control(z[:7], command)
        return np.concatenate([model.xdot(z[:7], u), e])

    z0, n = np.concatenate([trim, np.zeros(m)]), 7 + m
    try:
        return np.column_stack([(field(z0 + step * e) - field(z0 - step * e)) / (2 * step) for e in np.eye(n)])
    finally:
        controller.x_s = saved
