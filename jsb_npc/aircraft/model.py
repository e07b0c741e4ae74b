"""The paper's 7-state roll-coupled aircraft model, Eq. (26), and its output Lie derivatives: written once, as
compiled functions of a parameter vector (`parameters`), which `PaperAircraftModel`, the law and the loops call.

State x = [p, q, r, alpha, beta, phi, theta] (rad, rad/s); control u = [aileron, rudder, elevator] (rad). `xdot`
is the full model (the simulated plant keeps the small control forces y_da, y_dr, z_de). The controller's design
model neglects the control forces in the first derivative of each output (Sec. VI and Remark 1), so every
supported output has relative degree 2 with L_f c_i = f_i(x), a_i = grad(f_i) . f and D_i = grad(f_i) . g.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from ..jit import jit
from .flight_condition import DERIVATIVE_NAMES, QBAR_OVER_V_SCALED, QBAR_SCALED, FlightCondition
from .names import CONTROL_NAMES, OUTPUT_NAMES, STATE_INDEX, STATE_NAMES, state_index

__all__ = ["PaperAircraftModel", "STATE_NAMES", "STATE_INDEX", "state_index", "as_state", "as_controls", "CONTROL_NAMES",
           "OUTPUT_NAMES",
           "PARAMETER_NAMES", "parameters", "drift", "xdot", "input_matrix", "gradient", "lie", "rescale"]

#: the parameter vector: the derivatives, then g/V, alpha0, sin alpha0, cos alpha0, cos theta0
PARAMETER_NAMES = DERIVATIVE_NAMES + ("g_over_V", "alpha0", "sin_alpha0", "cos_alpha0", "cos_theta0")
_I = {name: i for i, name in enumerate(PARAMETER_NAMES)}
L_BETA, L_Q, L_R, L_BETA_ALPHA, L_R_ALPHA, L_P, I1 = (_I[n] for n in ("l_beta", "l_q", "l_r", "l_beta_alpha",
                                                                    "l_r_alpha", "l_p", "i1"))
MBAR_ALPHA, MBAR_Q, I2, M_ALPHADOT = (_I[n] for n in ("mbar_alpha", "mbar_q", "i2", "m_alphadot"))
N_BETA, N_R, N_P, N_P_ALPHA, I3, N_Q = (_I[n] for n in ("n_beta", "n_r", "n_p", "n_p_alpha", "i3", "n_q"))
Z_ALPHA, Y_BETA = _I["z_alpha"], _I["y_beta"]
L_DA, L_ALPHA_DA, L_DR, N_DA, N_ALPHA_DA, N_DR = (_I[n] for n in ("l_da", "l_alpha_da", "l_dr", "n_da",
                                                                  "n_alpha_da", "n_dr"))
MBAR_DE, Z_DE, Y_DA, Y_DR = (_I[n] for n in ("mbar_de", "z_de", "y_da", "y_dr"))
GV, A0, SA0, CA0, CT0 = (_I[n] for n in ("g_over_V", "alpha0", "sin_alpha0", "cos_alpha0", "cos_theta0"))
N_DERIVATIVES = len(DERIVATIVE_NAMES)
#: DERIVATIVE_NAMES are ordered by scaling class: qbar, then qbar/V, then unscaled
N_QBAR, N_QBAR_OVER_V = len(QBAR_SCALED), len(QBAR_SCALED) + len(QBAR_OVER_V_SCALED)


def _vector(values, names: Sequence[str], what: str) -> np.ndarray:
    try:
        out = np.array(values, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{what}: expected {len(names)} numbers ({', '.join(names)})") from None
    if out.shape != (len(names),):
        raise ValueError(f"{what}: expected {len(names)} numbers ({', '.join(names)}), got shape {out.shape}")
    return out


def as_state(x, what: str = "x") -> np.ndarray:
    """x as a new float array of the 7 states (the compiled functions index it unchecked); ValueError otherwise."""
    return _vector(x, STATE_NAMES, what)


def as_controls(u, what: str = "u") -> np.ndarray:
    """u as a new float array of the 3 controls (rad); ValueError otherwise."""
    return _vector(u, CONTROL_NAMES, what)


def parameters(fc: FlightCondition, derivatives: dict[str, float] | None = None, g_over_V: float | None = None):
    """The parameter vector of flight condition `fc` (or of other `derivatives` and g/V at its trim angles)."""
    d = fc.derivatives if derivatives is None else derivatives
    gv = fc.g_over_V if g_over_V is None else g_over_V
    a0, t0 = fc.alpha0_rad, fc.theta0_rad
    return np.array([d[n] for n in DERIVATIVE_NAMES] + [gv, a0, math.sin(a0), math.cos(a0), math.cos(t0)])


@jit
def trig(x):
    """(sin phi, cos phi, sin theta, cos theta, tan theta) of state x, computed once per state."""
    phi, theta = x[5], x[6]
    return math.sin(phi), math.cos(phi), math.sin(theta), math.cos(theta), math.tan(theta)


@jit
def drift_into(x, d, f, trig_x):
    """f(x) of Eq. (26) into f (7), with trig_x = trig(x)."""
    p, q, r, alpha, beta = x[0], x[1], x[2], x[3], x[4]
    da = alpha - d[A0]
    sph, cph, _, cth, tth = trig_x
    gv = d[GV]
    grav = gv * (cth * cph - d[CT0])
    f[0] = (d[L_BETA] * beta + d[L_Q] * q + d[L_R] * r + (d[L_BETA_ALPHA] * beta + d[L_R_ALPHA] * r) * da
            + d[L_P] * p - d[I1] * q * r)
    f[1] = d[MBAR_ALPHA] * da + d[MBAR_Q] * q + d[I2] * p * r - d[M_ALPHADOT] * p * beta + d[M_ALPHADOT] * grav
    f[2] = d[N_BETA] * beta + d[N_R] * r + d[N_P] * p + d[N_P_ALPHA] * p * da - d[I3] * p * q + d[N_Q] * q
    f[3] = q - p * beta + d[Z_ALPHA] * da + grav
    f[4] = d[Y_BETA] * beta + p * (d[SA0] + da) - r * d[CA0] + gv * cth * sph
    f[5] = p + tth * (q * sph + r * cph)
    f[6] = q * cph - r * sph


@jit
def drift(x, d, f):
    """f(x) into f (7)."""
    drift_into(x, d, f, trig(x))


@jit
def xdot(x, u, d, f):
    """f(x) + g(x) u into f (7): the full model, control forces included."""
    drift_into(x, d, f, trig(x))
    da = x[3] - d[A0]
    ua, ur, ue = u[0], u[1], u[2]
    f[0] = f[0] + (d[L_DA] + d[L_ALPHA_DA] * da) * ua + d[L_DR] * ur
    f[1] = f[1] + d[MBAR_DE] * ue
    f[2] = f[2] + (d[N_DA] + d[N_ALPHA_DA] * da) * ua + d[N_DR] * ur
    f[3] = f[3] + d[Z_DE] * ue
    f[4] = f[4] + d[Y_DA] * ua + d[Y_DR] * ur


@jit
def input_matrix(x, d, G):
    """g(x) of Eq. (26) into G (7 x 3): the effectiveness of (aileron, rudder, elevator) in each state's rate."""
    da = x[3] - d[A0]
    G[:, :] = 0.0
    G[0, 0], G[0, 1] = d[L_DA] + d[L_ALPHA_DA] * da, d[L_DR]
    G[1, 2] = d[MBAR_DE]
    G[2, 0], G[2, 1] = d[N_DA] + d[N_ALPHA_DA] * da, d[N_DR]
    G[3, 2] = d[Z_DE]
    G[4, 0], G[4, 1] = d[Y_DA], d[Y_DR]


@jit
def gradient(k, x, d, g, trig_x):
    """d f_k / dx into g (7) for output state index k (3 alpha, 4 beta, 5 phi, 6 theta); trig_x = trig(x)."""
    p, q, r, alpha, beta = x[0], x[1], x[2], x[3], x[4]
    sph, cph, sth, cth, tth = trig_x
    gv = d[GV]
    if k == 6:
        g[0], g[1], g[2], g[3], g[4], g[5], g[6] = 0.0, cph, -sph, 0.0, 0.0, -q * sph - r * cph, 0.0
    elif k == 5:
        g[0], g[1], g[2], g[3], g[4] = 1.0, tth * sph, tth * cph, 0.0, 0.0
        g[5], g[6] = tth * (q * cph - r * sph), (q * sph + r * cph) / (cth * cth)
    elif k == 4:
        g[0], g[1], g[2], g[3], g[4] = d[SA0] + alpha - d[A0], 0.0, -d[CA0], p, d[Y_BETA]
        g[5], g[6] = gv * cth * cph, -gv * sth * sph
    else:
        g[0], g[1], g[2], g[3], g[4] = -beta, 1.0, 0.0, d[Z_ALPHA], -p
        g[5], g[6] = -gv * cth * sph, -gv * sth * cph


@jit
def lie(x, d, index, chain, a, D, f, g):
    """The law's Lie derivatives of the outputs x[index]: chain[i] = (c_i, L_f c_i), a_i = L_f^2 c_i and
    D_i = L_g L_f c_i (the design model: no control forces in the first derivatives); f, g (7) work space."""
    trig_x = trig(x)
    drift_into(x, d, f, trig_x)
    da = x[3] - d[A0]
    la = d[L_DA] + d[L_ALPHA_DA] * da
    lr = d[L_DR]
    na = d[N_DA] + d[N_ALPHA_DA] * da
    nr = d[N_DR]
    me, ze, ya, yr = d[MBAR_DE], d[Z_DE], d[Y_DA], d[Y_DR]
    for i in range(index.shape[0]):
        k = index[i]
        gradient(k, x, d, g, trig_x)
        chain[i, 0] = x[k]
        chain[i, 1] = f[k]
        a[i] = g[0] * f[0] + g[1] * f[1] + g[2] * f[2] + g[3] * f[3] + g[4] * f[4] + g[5] * f[5] + g[6] * f[6]
        D[i, 0] = g[0] * la + g[2] * na + g[4] * ya
        D[i, 1] = g[0] * lr + g[2] * nr + g[4] * yr
        D[i, 2] = g[1] * me + g[3] * ze


@jit
def rescale(base, V, qbar, qbar0, V0, g_fps2, d):
    """The scheduled design model: the derivatives `base` (of a condition at qbar0, V0) rescaled to V and qbar
    into d (moment terms by qbar, rate and force terms by qbar/V), and g/V."""
    k_qbar = qbar / qbar0
    k_rate = (qbar / V) / (qbar0 / V0)
    for j in range(N_DERIVATIVES):
        d[j] = base[j] * (k_qbar if j < N_QBAR else k_rate if j < N_QBAR_OVER_V else 1.0)
    d[GV] = g_fps2 / V


class PaperAircraftModel:
    """Eq. (26) at one flight condition: the compiled functions above on this model's parameter vector."""

    n_inputs = len(CONTROL_NAMES)

    def __init__(self, fc: FlightCondition) -> None:
        self.fc = fc
        self.alpha0 = fc.alpha0_rad
        self.theta0 = fc.theta0_rad
        #: the parameter vector in use (PARAMETER_NAMES; rescaled by set_air_data)
        self.parameters = parameters(fc)
        self._base = self.parameters[:N_DERIVATIVES].copy()

    @property
    def g_over_V(self) -> float:
        return float(self.parameters[GV])

    @property
    def derivatives(self) -> dict[str, float]:
        """The derivatives in use (those of `fc`, or rescaled by `set_air_data`)."""
        return dict(zip(DERIVATIVE_NAMES, self.parameters[:N_DERIVATIVES].tolist()))

    def set_air_data(self, V_fps: float, qbar_psf: float) -> None:
        """Rescale the derivatives of `fc` to speed V and dynamic pressure qbar (the FC2-from-FC1 rule)."""
        fc = self.fc
        rescale(self._base, float(V_fps), float(qbar_psf), fc.qbar_psf, fc.V_fps, fc.g_fps2, self.parameters)

    def trim_state(self) -> tuple[float, ...]:
        """The equilibrium x* = (0, 0, 0, alpha0, 0, 0, theta0)."""
        return (0.0, 0.0, 0.0, self.alpha0, 0.0, 0.0, self.theta0)

    def f(self, x: Sequence[float]) -> np.ndarray:
        """f(x) of Eq. (26)."""
        out = np.empty(7)
        drift(as_state(x), self.parameters, out)
        return out

    drift = f

    def g(self, x: Sequence[float]) -> np.ndarray:
        """g(x) of Eq. (26) as a 7 x 3 array."""
        out = np.empty((7, 3))
        input_matrix(as_state(x), self.parameters, out)
        return out

    def xdot(self, x: Sequence[float], u: Sequence[float]) -> np.ndarray:
        """f(x) + g(x) u, the full model including the small control forces."""
        out = np.empty(7)
        xdot(as_state(x), as_controls(u), self.parameters, out)
        return out

    def drift_gradient(self, name: str, x: Sequence[float]) -> np.ndarray:
        """d f_name / dx (7 entries) for an output state name in OUTPUT_NAMES."""
        if name not in OUTPUT_NAMES:
            raise ValueError(f"unknown output {name!r}; allowed: {', '.join(OUTPUT_NAMES)}")
        x = as_state(x)
        out = np.empty(7)
        gradient(STATE_INDEX[name], x, self.parameters, out, trig(x))
        return out
