"""The robustness certificate of the paper's Sec. IV along a run: with the truth plant's a(x), D(x) beside the design
model's a*(x), D*(x),

    beta_0 = Delta D (D*)^-1,  eta_1 = Delta a + Delta z - beta_0 (a* + z* - Y_c),  eta_2 = (I + beta_0) Delta s,

and under Eq. (19) (the law's R -> 0 limit) ds/dt = -(I + beta_0) s / h + eta_1 + eta_2 / h, so that for
W = s's/2, dW/dt <= (1 - ||beta_0||) ||s|| [||s|| - mu (h ||eta_1|| + ||eta_2||)] / h with mu = 1/(1 - ||beta_0||)
(Eq. 23). At every controller period: ||beta_0|| (spectral norm), ||s|| of the true s, and the bound
s_bound(t) = mu (h sup ||eta_1|| + sup ||eta_2||), gamma_0 and the sups over the trajectory flown up to t (the set
M of Eq. 22 so far; inf once gamma_0 >= 1). Outside it W decreases, and the bound never shrinks: once ||s|| is
inside, it stays inside. D, a, z and s are computed as the law computes them (first derivatives without the control forces,
Sec. VI), for the truth with its own parameters.

The law flown is Eq. (12), with R > 0 and control limits, or another law (INDI, a user's), not Eq. (19): its
difference u - u_19 from Eq. (19)'s control enters ds/dt as D (u - u_19), and the bound counts it in eta_1 (zero
for the decoupling law within its limits).

The theory is continuous-time and the law is sampled: the control held over a period adds to ds/dt what
(s(t_k+1) - s(t_k))/T - ds/dt(t_k) measures along the run, and eta_1 counts that too, so that the bound is the
sampled loop's (to first order in T/h).

Computed after the run from its history (the states, the true errors, the integral states rebuilt exactly as the
law advances them) and the commands' derivatives: the same numbers whichever engine flew the run.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..aircraft.flight_condition import FlightCondition
from ..aircraft.kinematics import kinematic_gap
from ..aircraft.model import drift, input_matrix, lie, parameters, rescale
from ..jit import jit

__all__ = ["Truth", "ProbedTruth", "CertificateInputs", "certificate_terms", "certificate_columns", "sampled_certificate_terms",
           "sampled_certificate_columns", "certificate_metrics", "truth_lie",
           "lie_rows", "lie_by_differences", "paper_model", "exact_model", "scheduled_design", "CERTIFICATE_COLUMNS",
           "CERTIFICATE_METRICS"]

#: the history columns the certificate adds (internal: s in rad/s; exported s_norm_dps, s_bound_dps)
CERTIFICATE_COLUMNS = ("beta0_norm", "s_norm", "s_bound")
#: the certificate's metrics (metrics.json `certificate`; ||s|| and its bound in deg/s there, `s_unit`)
CERTIFICATE_METRICS = ("gamma0_max", "mu", "s_bound_max", "s_norm_max", "t_s_outside_bound")
#: the central-difference step of the exact kinematics' gradients (rad, rad/s): truncation ~ step^2, round-off
#: ~ 1e-16 / step, both below 1e-9 of the terms
_STEP = 1e-6


@dataclass(frozen=True)
class Truth:
    """The truth plant in closed form: Eq. (26) with its own derivatives, and with JSBSim's exact 6-DOF
    kinematics in alpha' and beta' (`aircraft.kinematics`) where `exact` (the paper-matching aircraft)."""

    fc: FlightCondition
    exact: bool = False


@dataclass(frozen=True)
class ProbedTruth:
    """The truth of a JSBSim aircraft without a closed form, probed (`analysis.probed`) every `every` controller
    periods (`analysis.certificate_every`)."""

    every: int


@dataclass(frozen=True)
class CertificateInputs:
    """What the certificate reads of a run and its law (rad, rad/s, s)."""

    #: the states (rows x 7) and the true errors y - y_c (rows x m)
    states: np.ndarray
    errors: np.ndarray
    #: the commands and their derivatives (rows x m x 3: y_c, y_c', y_c''), the controls flown (rows x 3)
    commands: np.ndarray
    controls: np.ndarray
    #: the outputs' state indices, the gains k_0, k_1, the prediction horizon h, the controller period
    index: np.ndarray
    k0: np.ndarray
    k1: np.ndarray
    h: float
    period_s: float
    #: the design model's parameter vector (rows x N_PARAMETERS where scheduled, else N_PARAMETERS)
    design: np.ndarray


@jit
def _lie_rows(X, P, index, L1, A, D):
    """lie() per row of X with the parameter row P[k] (P has one row per state, or one for all)."""
    m = index.shape[0]
    chain, a, Dk = np.empty((m, 2)), np.empty(m), np.empty((m, 3))
    f, g = np.empty(7), np.empty(7)
    for k in range(X.shape[0]):
        lie(X[k], P[k if P.shape[0] > 1 else 0], index, chain, a, Dk, f, g)
        for i in range(m):
            L1[k, i] = chain[i, 1]
            A[k, i] = a[i]
            for j in range(3):
                D[k, i, j] = Dk[i, j]


@jit
def _model_rows(X, d, F, G):
    """drift() and input_matrix() of Eq. (26) per row of X."""
    g = np.empty((7, 3))
    for k in range(X.shape[0]):
        drift(X[k], d, F[k])
        input_matrix(X[k], d, g)
        G[k] = g


def paper_model(X: np.ndarray, d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """f(x) and g(x) of Eq. (26) per row of X (rows x 7, rows x 7 x 3)."""
    X = np.ascontiguousarray(X, dtype=float)
    F, G = np.empty(X.shape), np.empty(X.shape + (3,))
    _model_rows(X, d, F, G)
    return F, G


def exact_model(X: np.ndarray, truth: Truth) -> tuple[np.ndarray, np.ndarray]:
    """f(x) and g(x) of the truth with the exact kinematics: Eq. (26) plus the gap of alpha' and beta' (its drift;
    the elevator's force projection goes into g as z_de / cos(beta))."""
    F, G = paper_model(X, parameters(truth.fc))
    gap = kinematic_gap(truth.fc, X, np.zeros(X.shape[0]))
    F[:, 3] += gap["alpha_total"]
    F[:, 4] += gap["beta_total"]
    G[:, 3, 2] /= np.cos(X[:, 4])
    return F, G


def lie_by_differences(X: np.ndarray, index, model) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """L_f c, L_f^2 c and L_g L_f c of the outputs x[index] for a model X -> (f, g), the gradient of L_f c = f[k]
    by central differences (the certificate's truth where no compiled `lie` has it)."""
    X = np.ascontiguousarray(X, dtype=float)
    F, G = model(X)
    gradient = np.empty((len(X), len(index), 7))
    for j in range(7):
        up, down = X.copy(), X.copy()
        up[:, j] += _STEP
        down[:, j] -= _STEP
        gradient[:, :, j] = (model(up)[0][:, index] - model(down)[0][:, index]) / (2 * _STEP)
    return F[:, index], np.einsum("kij,kj->ki", gradient, F), np.einsum("kij,kjc->kic", gradient, G)


def lie_rows(X: np.ndarray, P: np.ndarray, index) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The compiled `lie` per row of X, parameters P (one row per state, or one vector for all)."""
    X, P = np.ascontiguousarray(X, dtype=float), np.ascontiguousarray(np.atleast_2d(P), dtype=float)
    rows, m = len(X), len(index)
    L1, A, D = np.empty((rows, m)), np.empty((rows, m)), np.empty((rows, m, 3))
    _lie_rows(X, P, np.asarray(index, dtype=np.int64), L1, A, D)
    return L1, A, D


def truth_lie(X: np.ndarray, truth: Truth, index) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The truth's L_f c, a = L_f^2 c and D = L_g L_f c per row of X (rows x m, rows x m, rows x m x 3): the
    compiled `lie` where the kinematics are the paper's, else central differences of the exact f."""
    if not truth.exact:
        return lie_rows(X, parameters(truth.fc), index)
    return lie_by_differences(X, index, lambda states: exact_model(states, truth))


def scheduled_design(base: np.ndarray, V: np.ndarray, qbar: np.ndarray, qbar0: float, V0: float,
                     g_fps2: float) -> np.ndarray:
    """The scheduled law's design parameters per row (rows x N_PARAMETERS), as the law rescales them."""
    rows = np.tile(base, (len(V), 1))
    for k in range(len(V)):
        rescale(base, V[k], qbar[k], qbar0, V0, g_fps2, rows[k])
    return rows


def _matvec(M: np.ndarray, v: np.ndarray) -> np.ndarray:
    return np.einsum("kij,kj->ki", M, v)


def _integral_states(inputs: CertificateInputs) -> np.ndarray:
    """The integral states per row, as the law advances them (control.step.law_step)."""
    E = inputs.errors
    x_s = np.zeros(E.shape)
    for k in range(1, len(E)):
        x_s[k] = x_s[k - 1] + inputs.period_s * E[k - 1]
    return x_s


def _terms(inputs: CertificateInputs, x_s: np.ndarray, rows, L1, A, D) -> dict[str, np.ndarray]:
    """The terms at `rows` (an index or a slice of the history) from the truth's L_f c, a, D there; with s_dot, the
    truth's ds/dt under the control flown."""
    X, E, C, U = inputs.states[rows], inputs.errors[rows], inputs.commands[rows], inputs.controls[rows]
    design = inputs.design[rows] if inputs.design.ndim == 2 else inputs.design
    L1s, As, Ds = lie_rows(X, design, inputs.index)
    k0, k1, h = inputs.k0[None, :], inputs.k1[None, :], inputs.h
    s = k0 * x_s[rows] + k1 * E + (L1 - C[:, :, 1])  # the true s; the law's s* has L1s
    delta_s = L1 - L1s
    z_star = k0 * E + k1 * (L1s - C[:, :, 1])
    beta0 = np.linalg.solve(np.transpose(Ds, (0, 2, 1)), np.transpose(D - Ds, (0, 2, 1))).transpose(0, 2, 1)
    free = As + z_star - C[:, :, 2]
    u19 = -np.linalg.solve(Ds, (s - delta_s + h * free)[:, :, None])[:, :, 0] / h
    s_dot = A + k0 * E + k1 * (L1 - C[:, :, 1]) - C[:, :, 2] + _matvec(D, U)
    return {"beta0": beta0, "beta0_norm": np.linalg.norm(beta0, 2, axis=(1, 2)), "s": s, "s_dot": s_dot,
            "eta1": (A - As) + k1 * delta_s - _matvec(beta0, free), "eta2": delta_s + _matvec(beta0, delta_s),
            "u19": u19, "eta_law": _matvec(D, U - u19)}


def certificate_terms(inputs: CertificateInputs, truth: Truth) -> dict[str, np.ndarray]:
    """Per row: beta0 (m x m) and its norm, the true s, the paper's eta_1 and eta_2, u_19 (Eq. 19's control),
    eta_law = D (u - u_19) and eta_hold (the held control's residual), all rad and s."""
    terms = _terms(inputs, _integral_states(inputs), slice(None), *truth_lie(inputs.states, truth, inputs.index))
    terms["eta_hold"] = _hold_residual(terms["s"], terms["s_dot"], inputs.period_s)
    return terms


def sampled_certificate_terms(inputs: CertificateInputs, rows: np.ndarray, lie_at, first_at) -> dict[str, np.ndarray]:
    """certificate_terms at the history rows `rows` only, for a truth known by probing: lie_at(row indices) gives its
    (L_f c, a, D) there and first_at(row indices) its L_f c, for the true s one period later (the held control's
    residual; the last row repeats the one before)."""
    x_s = _integral_states(inputs)
    terms = _terms(inputs, x_s, rows, *lie_at(rows))
    after = rows[rows + 1 < len(inputs.states)] + 1
    C = inputs.commands[after]
    s_next = (inputs.k0[None, :] * x_s[after] + inputs.k1[None, :] * inputs.errors[after]
              + (first_at(after) - C[:, :, 1]))
    rho = np.zeros_like(terms["s"])
    rho[:len(after)] = (s_next - terms["s"][:len(after)]) / inputs.period_s - terms["s_dot"][:len(after)]
    if 0 < len(after) < len(rows):
        rho[len(after):] = rho[len(after) - 1]
    terms["eta_hold"] = rho
    return terms


def _columns(terms: dict[str, np.ndarray], h: float) -> np.ndarray:
    """beta0_norm, s_norm and s_bound per row of `terms`."""
    gamma = terms["beta0_norm"]
    eta1 = terms["eta1"] + terms["eta_law"] + terms["eta_hold"]
    gamma0 = _running_max(gamma)  # gamma_0, eta_1 and eta_2 bound over the trajectory flown so far (Eq. 22)
    with np.errstate(divide="ignore", invalid="ignore"):
        mu = np.where(gamma0 < 1.0, 1.0 / (1.0 - gamma0), math.inf)
        bound = mu * (h * _running_max(np.linalg.norm(eta1, axis=1))
                      + _running_max(np.linalg.norm(terms["eta2"], axis=1)))
    bound[~(gamma0 < 1.0)] = math.inf
    return np.column_stack([gamma, np.linalg.norm(terms["s"], axis=1), bound])


def certificate_columns(inputs: CertificateInputs, truth: Truth) -> np.ndarray:
    """beta0_norm, s_norm (rad/s) and s_bound (rad/s) per row (rows x 3); the bound's eta_1 counts the law's
    difference from Eq. (19) and the held control's residual."""
    return _columns(certificate_terms(inputs, truth), inputs.h)


def sampled_certificate_columns(inputs: CertificateInputs, rows: np.ndarray, lie_at, first_at) -> np.ndarray:
    """certificate_columns at `rows` (sampled_certificate_terms), NaN at every other row; the sups of the bound
    are over the sampled rows."""
    out = np.full((len(inputs.states), 3), np.nan)
    out[rows] = _columns(sampled_certificate_terms(inputs, rows, lie_at, first_at), inputs.h)
    return out


def _running_max(values: np.ndarray) -> np.ndarray:
    """max over rows 0..k per row k, NaN rows (a stopped run's last) left out."""
    return np.fmax.accumulate(values)


def _hold_residual(s: np.ndarray, s_dot: np.ndarray, period_s: float) -> np.ndarray:
    """What the control held over a period adds to ds/dt: (s(t_k+1) - s(t_k)) / T - ds/dt(t_k) (rows x m; the
    last row repeats the one before, a lone row is 0). With it s(t_k+1) = s(t_k) + T [-(I + beta_0) s / h + eta_1
    + eta_2 / h] holds exactly at the samples."""
    rho = np.zeros_like(s)
    if len(s) > 1:
        rho[:-1] = (s[1:] - s[:-1]) / period_s - s_dot[:-1]
        rho[-1] = rho[-2]
    return rho


def certificate_metrics(t: np.ndarray, columns: np.ndarray) -> dict[str, float]:
    """gamma0_max, mu = 1/(1 - gamma0_max), the largest bound and ||s|| (deg/s), and t_s_outside_bound: the time
    after ||s|| first entered the bound during which it was outside it (s; > 0 is a finding). Rows without a
    state (the stop row of a failed law) are left out."""
    rows = np.isfinite(columns[:, 0]) & np.isfinite(columns[:, 1])
    gamma, s, bound = (columns[rows, i] for i in range(3))
    if not rows.any():
        return {"gamma0_max": math.nan, "mu": math.nan, "s_bound_max": math.nan, "s_norm_max": math.nan,
                "t_s_outside_bound": 0.0, "s_unit": "deg/s"}
    gamma0 = float(gamma.max())
    inside = s <= bound
    sampled = np.asarray(t)[rows]  # every period, or every N-th where the truth is probed
    dt = float(sampled[1] - sampled[0]) if len(sampled) > 1 else 0.0
    outside = float((~inside[int(np.argmax(inside)):]).sum() * dt) if inside.any() else 0.0
    deg = math.degrees(1.0)
    return {"gamma0_max": gamma0, "mu": 1.0 / (1.0 - gamma0) if gamma0 < 1.0 else math.inf,
            "s_bound_max": float(bound.max()) * deg, "s_norm_max": float(s.max()) * deg,
            "t_s_outside_bound": outside, "s_unit": "deg/s"}
