"""The compiled step kernel (numba): the design model's Lie derivatives, Eq. (12) or Eq. (19) with its
limits, the integral states, the departure check, phi unwrapping and the history row, in one call per step.

It is a line-by-line twin of the readable reference (`aircraft.model`, `aircraft.outputs`, `control.law`,
`control.linalg`, `sim.loop`): the same operations in the same order, so that a run gives the same numbers
bit for bit (tested per configuration); the exact box-constrained minimiser uses LAPACK through numba and
agrees with the reference to 1e-12. The reference stays the test oracle and the path for configurations the
kernel does not cover (any output map other than the aircraft's, m != 3, a full Q or R).

Compiled code is cached in a user-writable folder (`NUMBA_CACHE_DIR`, by default
`$XDG_CACHE_HOME/jsb-npc/numba/<hash of this file>` or the same under `~/.cache`), never inside the installed
package; one folder per version of this file, so that a new version never reads an older one's cache.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

__all__ = ["kernel_cache_dir", "STATUS_OK", "STATUS_DIVERGED", "STATUS_FAILED", "PARAMETER_NAMES", "design_parameters",
           "law_step", "paper_run", "unwrap", "departure_code", "read_nodes", "jsbsim_step", "jsbsim_predict",
           "jsbsim_measure", "compiled_count"]


def kernel_cache_dir() -> Path:
    """Where numba keeps the compiled kernel: one folder per version of this file (a new version never reads an
    older one's cache index)."""
    import hashlib

    from ..aircraft.flight_condition import DERIVATIVE_NAMES, QBAR_OVER_V_SCALED, QBAR_SCALED
    from ..user_cache import user_cache_dir

    # the file, and the globals it compiles in from elsewhere (the derivatives' order and scaling classes)
    source = Path(__file__).read_bytes() + repr((DERIVATIVE_NAMES, QBAR_SCALED, QBAR_OVER_V_SCALED)).encode()
    version = hashlib.sha256(source).hexdigest()[:16]
    return Path(os.environ.setdefault("NUMBA_CACHE_DIR", str(user_cache_dir() / "numba" / version)))


kernel_cache_dir()

import numpy as np  # noqa: E402
from llvmlite import ir  # noqa: E402
from numba import njit, types  # noqa: E402
from numba.extending import intrinsic  # noqa: E402

from ..aircraft.flight_condition import DERIVATIVE_NAMES, QBAR_OVER_V_SCALED, QBAR_SCALED  # noqa: E402

STATUS_OK, STATUS_DIVERGED, STATUS_FAILED = 0, 1, 2
#: design-model parameter vector: the derivatives, then g/V, alpha0, sin alpha0, cos alpha0, cos theta0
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
#: scaling class of each derivative for the scheduled law: 0 qbar, 1 qbar/V, 2 none
SCALE_CLASS = np.array([0 if n in QBAR_SCALED else 1 if n in QBAR_OVER_V_SCALED else 2 for n in DERIVATIVE_NAMES],
                       dtype=np.int64)
_TWO_PI = 2.0 * math.pi


def design_parameters(model) -> np.ndarray:
    """The parameter vector of a PaperAircraftModel (its derivatives in use)."""
    d = model.derivatives
    return np.array([d[n] for n in DERIVATIVE_NAMES] + [model.g_over_V, model.alpha0, math.sin(model.alpha0),
                                                         math.cos(model.alpha0), math.cos(model.theta0)])


# -- the design model (aircraft.model, aircraft.outputs) ---------------------------------------------------------
@njit(cache=True)
def _trig(x):
    """(sin phi, cos phi, sin theta, cos theta, tan theta) of state x: computed once per state (the reference
    computes them where it uses them; the same calls on the same numbers give the same bits)."""
    phi, theta = x[5], x[6]
    return math.sin(phi), math.cos(phi), math.sin(theta), math.cos(theta), math.tan(theta)


@njit(cache=True)
def _drift(x, d, f, trig):
    p, q, r, alpha, beta = x[0], x[1], x[2], x[3], x[4]
    da = alpha - d[A0]
    sph, cph, _, cth, tth = trig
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


@njit(cache=True)
def _xdot(x, u, d, f):
    """f(x) + g(x) u (PaperAircraftModel.xdot)."""
    _drift(x, d, f, _trig(x))
    da = x[3] - d[A0]
    ua, ur, ue = u[0], u[1], u[2]
    f[0] = f[0] + (d[L_DA] + d[L_ALPHA_DA] * da) * ua + d[L_DR] * ur
    f[1] = f[1] + d[MBAR_DE] * ue
    f[2] = f[2] + (d[N_DA] + d[N_ALPHA_DA] * da) * ua + d[N_DR] * ur
    f[3] = f[3] + d[Z_DE] * ue
    f[4] = f[4] + d[Y_DA] * ua + d[Y_DR] * ur


@njit(cache=True)
def _gradient(k, x, d, g, trig):
    """d f_k / dx for output state index k (3 alpha, 4 beta, 5 phi, 6 theta); trig = _trig(x)."""
    p, q, r, alpha, beta = x[0], x[1], x[2], x[3], x[4]
    sph, cph, sth, cth, tth = trig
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


@njit(cache=True)
def _lie(x, d, index, chain, a, D, f, g):
    """AircraftOutputs.lie: chain[i] = (c_i, L_f c_i), a_i, D_i."""
    trig = _trig(x)
    _drift(x, d, f, trig)
    da = x[3] - d[A0]
    la = d[L_DA] + d[L_ALPHA_DA] * da
    lr = d[L_DR]
    na = d[N_DA] + d[N_ALPHA_DA] * da
    nr = d[N_DR]
    me, ze, ya, yr = d[MBAR_DE], d[Z_DE], d[Y_DA], d[Y_DR]
    for i in range(index.shape[0]):
        k = index[i]
        _gradient(k, x, d, g, trig)
        chain[i, 0] = x[k]
        chain[i, 1] = f[k]
        a[i] = g[0] * f[0] + g[1] * f[1] + g[2] * f[2] + g[3] * f[3] + g[4] * f[4] + g[5] * f[5] + g[6] * f[6]
        D[i, 0] = g[0] * la + g[2] * na + g[4] * ya
        D[i, 1] = g[0] * lr + g[2] * nr + g[4] * yr
        D[i, 2] = g[1] * me + g[3] * ze


@njit(cache=True)
def _rescale(base, V, qbar, qbar0, V0, g, d):
    """FlightCondition.derivatives_at and g/V (the scheduled law)."""
    k_qbar = qbar / qbar0
    k_rate = (qbar / V) / (qbar0 / V0)
    for j in range(N_DERIVATIVES):
        c = SCALE_CLASS[j]
        d[j] = base[j] * (k_qbar if c == 0 else k_rate if c == 1 else 1.0)
    d[GV] = g / V


# -- the law (control.law, control.linalg, control.box_qp) ---------------------------------------------------------
@njit(cache=True)
def _solve3(A, b, out):
    """linalg._solve3 (Cramer's rule); False where singular."""
    a_, b_, c = A[0, 0], A[0, 1], A[0, 2]
    d_, e, f = A[1, 0], A[1, 1], A[1, 2]
    g, h, i = A[2, 0], A[2, 1], A[2, 2]
    co0 = e * i - f * h
    co1 = f * g - d_ * i
    co2 = d_ * h - e * g
    det = a_ * co0 + b_ * co1 + c * co2
    scale = max(abs(a_), abs(b_), abs(c), abs(d_), abs(e), abs(f), abs(g), abs(h), abs(i))
    if scale == 0.0:
        scale = 1.0
    if abs(det) <= 1e-12 * scale**3:
        return False
    y0, y1, y2 = b[0], b[1], b[2]
    inv = 1.0 / det
    out[0] = (co0 * y0 + (c * h - b_ * i) * y1 + (b_ * f - c * e) * y2) * inv
    out[1] = (co1 * y0 + (a_ * i - c * g) * y1 + (c * d_ - a_ * f) * y2) * inv
    out[2] = (co2 * y0 + (b_ * g - a_ * h) * y1 + (a_ * e - b_ * d_) * y2) * inv
    return True


@njit(cache=True)
def _normal_equations3(D, w, h, q, R, H, b):
    """PredictiveController._normal_equations3 (three outputs, diagonal Q)."""
    h2 = h * h
    q0, q1, q2 = q[0], q[1], q[2]
    a0, a1, a2 = D[0, 0], D[0, 1], D[0, 2]
    b0, b1, b2 = D[1, 0], D[1, 1], D[1, 2]
    c0, c1, c2 = D[2, 0], D[2, 1], D[2, 2]
    qa0, qa1, qa2 = q0 * a0, q0 * a1, q0 * a2
    qb0, qb1, qb2 = q1 * b0, q1 * b1, q1 * b2
    qc0, qc1, qc2 = q2 * c0, q2 * c1, q2 * c2
    h01 = h2 * (qa0 * a1 + qb0 * b1 + qc0 * c1)
    h02 = h2 * (qa0 * a2 + qb0 * b2 + qc0 * c2)
    h12 = h2 * (qa1 * a2 + qb1 * b2 + qc1 * c2)
    H[0, 0] = R[0, 0] + h2 * (qa0 * a0 + qb0 * b0 + qc0 * c0)
    H[0, 1] = R[0, 1] + h01
    H[0, 2] = R[0, 2] + h02
    H[1, 0] = R[1, 0] + h01
    H[1, 1] = R[1, 1] + h2 * (qa1 * a1 + qb1 * b1 + qc1 * c1)
    H[1, 2] = R[1, 2] + h12
    H[2, 0] = R[2, 0] + h02
    H[2, 1] = R[2, 1] + h12
    H[2, 2] = R[2, 2] + h2 * (qa2 * a2 + qb2 * b2 + qc2 * c2)
    w0, w1, w2 = w[0], w[1], w[2]
    b[0] = h * (qa0 * w0 + qb0 * w1 + qc0 * w2)
    b[1] = h * (qa1 * w0 + qb1 * w1 + qc1 * w2)
    b[2] = h * (qa2 * w0 + qb2 * w1 + qc2 * w2)


@njit(cache=True)
def _box_qp(H, b, lo, hi, combos, u):
    """box_qp.solve_box_qp for the active sets `combos` in the reference's order; False if no KKT point."""
    m = b.shape[0]
    tol = 1e-10
    scale = tol * (1.0 + np.max(np.abs(b)) + np.max(np.abs(H)))
    for c in range(combos.shape[0]):
        combo = combos[c]
        if combo[0] == 9:
            continue  # a set the reference leaves out (an infinite bound)
        for i in range(m):
            u[i] = 0.0
        n_free = 0
        for i in range(m):
            if combo[i] < 0:
                u[i] = lo[i]
            elif combo[i] > 0:
                u[i] = hi[i]
            else:
                n_free += 1
        feasible = True
        if n_free:
            free = np.empty(n_free, dtype=np.int64)
            n = 0
            for i in range(m):
                if combo[i] == 0:
                    free[n] = i
                    n += 1
            Hff = np.empty((n_free, n_free))
            rhs = np.empty(n_free)
            for r in range(n_free):
                acc = 0.0
                for j in range(m):
                    if combo[j] != 0:
                        acc += H[free[r], j] * u[j]
                rhs[r] = -(b[free[r]] + acc)
                for s in range(n_free):
                    Hff[r, s] = H[free[r], free[s]]
            sol = np.linalg.solve(Hff, rhs)
            for r in range(n_free):
                u[free[r]] = sol[r]
                if sol[r] < lo[free[r]] - scale or sol[r] > hi[free[r]] + scale:
                    feasible = False
        if not feasible:
            continue
        kkt = True
        for i in range(m):
            if combo[i] != 0:
                grad = b[i]
                for j in range(m):
                    grad += H[i, j] * u[j]
                if (combo[i] < 0 and grad < -scale) or (combo[i] > 0 and grad > scale):
                    kkt = False
        if kkt:
            for i in range(m):
                u[i] = min(max(u[i], lo[i]), hi[i])
            return True
    return False


@njit(cache=True)
def law_step(x, cmd, d, index, k0, k1, x_s, h, q, R, decoupling, limit_mode, lo, hi, combos, period, chain, D, H, vec,
             u, e):
    """PredictiveController.update for the aircraft outputs: u and e for state x and cmd (m x 3), integral states
    advanced. limit_mode: 0 none, 1 clip, 2 exact; chain (3 x 2), D, H (3 x 3) and vec (26) are work space.
    Returns False where D(x) (or H) is singular."""
    m = index.shape[0]
    a, f, g, w, bvec, sol = vec[0:3], vec[3:10], vec[10:17], vec[17:20], vec[20:23], vec[23:26]
    _lie(x, d, index, chain, a, D, f, g)
    for i in range(m):
        s = k0[i] * x_s[i]
        z = 0.0
        e0 = chain[i, 0] - cmd[i, 0]
        s += k1[i] * e0
        z += k0[i] * e0
        e1 = chain[i, 1] - cmd[i, 1]
        s += 1.0 * e1
        z += k1[i] * e1
        w[i] = s + h * (a[i] + z - cmd[i, 2])
        e[i] = chain[i, 0] - cmd[i, 0]
    if decoupling:
        if not _solve3(D, w, sol):
            return False
        for i in range(m):
            u[i] = -sol[i] / h
    else:
        _normal_equations3(D, w, h, q, R, H, bvec)
        if not _solve3(H, bvec, sol):
            return False
        for i in range(m):
            u[i] = -sol[i]
    if limit_mode != 0:
        inside = True
        for i in range(m):
            if not (lo[i] <= u[i] <= hi[i]):
                inside = False
        if not inside:
            if limit_mode == 1:
                for i in range(m):
                    u[i] = min(max(u[i], lo[i]), hi[i])
            else:
                _normal_equations3(D, w, h, q, R, H, bvec)
                if not _box_qp(H, bvec, lo, hi, combos, u):
                    return False
    for i in range(m):
        x_s[i] = x_s[i] + period * e[i]
    return True


# -- the loop's own rules (sim.departure, plants.jsbsim_plant) ----------------------------------------------------
@njit(cache=True)
def departure_code(x, alpha_lim, beta_lim, theta_lim):
    """0 inside; 1 non-finite; 2 alpha, 3 beta, 4 theta past its limit (DepartureLimits.violation)."""
    total = 0.0
    for i in range(x.shape[0]):
        total += x[i]
    if not math.isfinite(total):
        return 1
    if abs(x[3]) > alpha_lim:
        return 2
    if abs(x[4]) > beta_lim:
        return 3
    if abs(x[6]) > theta_lim:
        return 4
    return 0


@njit(cache=True)
def unwrap(raw, state):
    """JSBSimPlant._unwrap_phi: state = (phi_raw, phi); returns the unwrapped phi."""
    jump = raw - state[0]
    if math.isfinite(jump):
        state[1] += jump - _TWO_PI * round(jump / _TWO_PI)
    else:
        state[1] = math.nan
    state[0] = raw
    return state[1]


@njit(cache=True)
def _row(history, k, t, x, air, u, cmd, e):
    """One history row (runs.result.history_columns): t, states, air data, controls, commands, errors."""
    row = history[k]
    row[0] = t
    for i in range(7):
        row[1 + i] = x[i]
    for i in range(5):
        row[8 + i] = air[i]
    for i in range(3):
        row[13 + i] = u[i]
    m = e.shape[0]
    for i in range(m):
        row[16 + i] = cmd[i, 0]
        row[16 + m + i] = e[i]


@njit(cache=True)
def _step(k, period, x, air, commands, base, sched, d, index, k0, k1, x_s, h, q, R, decoupling, limit_mode,
          lo, hi, combos, limits3, chain, D, H, vec, u, e, history, draws, truth, sensors, measured):
    """The loop body of Simulation.run after the state is read: departure, sensors (sensors[0] >= 0), schedule,
    law, history row. Returns 0 to go on, 10 + departure code to stop diverged, 2 to stop with the law failed."""
    t = k * period
    code = departure_code(x, limits3[0], limits3[1], limits3[2])
    if code:
        history[k, 0] = t
        for i in range(7):
            history[k, 1 + i] = x[i]
        return 10 + code
    cmd = commands[k]
    x_law, V_law, qbar_law = x, air[0], air[1]
    if sensors[0] >= 0:  # the law reads the measured signals
        _sense_into(k, x, air[0], air[1], draws, truth, sensors, measured)
        x_law, V_law, qbar_law = measured[0:7], measured[7], measured[8]
    if sched[0] > 0.0:
        _rescale(base, V_law, qbar_law, sched[1], sched[2], sched[3], d)
    if not law_step(x_law, cmd, d, index, k0, k1, x_s, h, q, R, decoupling, limit_mode, lo, hi, combos, period,
                    chain, D, H, vec, u, e):
        history[k, 0] = t
        for i in range(7):
            history[k, 1 + i] = x[i]
        return 2
    _row(history, k, t, x, air, u, cmd, e)
    if sensors[0] >= 0:
        _log_sensed(k, x, index, commands, history, sensors, measured)
    return 0


@njit(cache=True)
def paper_run(n_periods, n_sub, dt, period, x0, plant, air_const, commands, design, base, sched, index, k0, k1, h, q, R,
              decoupling, limit_mode, lo, hi, combos, limits3, history, draws, sensors):
    """The whole closed loop on the paper plant (RK4 of Eq. 26, PaperPlant): returns (rows, code). With sensor
    models, `draws` (rows x 9) and `sensors` (the J layout's sensor part); else an empty draws and sensors = [-1]."""
    truth = np.full(draws.shape, np.nan)
    measured = np.empty(N_SIGNALS)
    x = x0.copy()
    d = design.copy()
    x_s = np.zeros(index.shape[0])
    u = np.zeros(3)
    u_prev = np.zeros(3)
    e = np.zeros(index.shape[0])
    air = np.empty(5)
    chain, D, H, vec = np.empty((3, 2)), np.empty((3, 3)), np.empty((3, 3)), np.empty(26)
    k1_, k2_, k3_, k4_, tmp = np.empty(7), np.empty(7), np.empty(7), np.empty(7), np.empty(7)
    half = 0.5 * dt
    sixth = dt / 6.0
    for k in range(n_periods + 1):
        alpha = x[3]
        lift_per_mV = -(plant[Z_ALPHA] * (alpha - plant[A0]) + plant[Z_DE] * u_prev[2])
        air[0], air[1], air[2], air[3] = air_const[0], air_const[1], air_const[2], air_const[3]
        air[4] = (plant[CT0] + lift_per_mV / plant[GV]) * math.cos(alpha)
        code = _step(k, period, x, air, commands, base, sched, d, index, k0, k1, x_s, h, q, R, decoupling,
                     limit_mode, lo, hi, combos, limits3, chain, D, H, vec, u, e, history, draws, truth, sensors,
                     measured)
        if code:
            return k + 1, code
        if k < n_periods:
            for _ in range(n_sub):
                _xdot(x, u, plant, k1_)
                for i in range(7):
                    tmp[i] = x[i] + half * k1_[i]
                _xdot(tmp, u, plant, k2_)
                for i in range(7):
                    tmp[i] = x[i] + half * k2_[i]
                _xdot(tmp, u, plant, k3_)
                for i in range(7):
                    tmp[i] = x[i] + dt * k3_[i]
                _xdot(tmp, u, plant, k4_)
                for i in range(7):
                    x[i] = x[i] + sixth * (k1_[i] + 2.0 * (k2_[i] + k3_[i]) + k4_[i])
            for i in range(3):
                u_prev[i] = u[i]
    return n_periods + 1, 0


# -- a JSBSim plant: one compiled call per controller step, few arguments (the dispatch is part of the step) --
#: layout of the run's float state F (three outputs)
X, AIR, U, U_PREV, PHI, PERIOD, H_, XS, Q_, K0, K1, LO, HI, LIM, SCHED = (
    0, 7, 12, 15, 18, 20, 21, 22, 25, 28, 31, 34, 37, 40, 43)
DES, BASE, VEC, E, BIAS, XHAT, XMODEL, XNOW, PF, UNEW, EMEAS, RAW, TRIM, HOLD, MATRICES, DT, SENSED, F_SIZE = (
    47, 81, 110, 136, 139, 146, 153, 160, 167, 174, 177, 180, 193, 196, 201, 237, 238, 247)
#: the raw readings in F[RAW:RAW + 13]: the 7 states (phi not unwrapped), then V, qbar, Mach, h, fz, weight; the
#: trim surface positions in F[TRIM:TRIM + 3] (jsbsim-full's commands are trim + u); jsbsim-full's speed hold in
#: F[HOLD:HOLD + 5]: reference speed (ft/s), trim throttle, KP, KI (1/s), the integral; the
#: matrices M (4 x 3 x 3, below) in F[MATRICES:MATRICES + 36]; the plant step (s) in F[DT]; with sensor models the
#: measured signals (sim.sensors.SIGNALS) in F[SENSED:SENSED + 9], and past F_SIZE the run's noise-plus-bias draws and
#: its true signals, each (rows x 9)
N_READINGS = 13
#: layout of the run's int state I: output state indices, then (u changed, decoupling, limit mode)
IDX, FLAGS = 0, 3
#: the run's matrices M: chain (3 x 2 used), D, H, R
M_CHAIN, M_D, M_H, M_R = 0, 1, 2, 3
#: a JSBSim run's int array J: I (6), the number of active sets n, the active sets (n x 3), the number of logged
#: measured signals (-1: no sensor models), the sensors' delays in periods (9) and the logged signals' indices, then
#: the node table (plants.native_nodes: getter, setter, nodes; empty where the Python handles read and write): few
#: arguments per call, since numba unboxes each array argument on every call
J_COMBOS = 6
N_SIGNALS = 9


@njit(cache=True)
def _read_into(F, p, q_, r, alpha, beta, phi_raw, theta, out):
    out[0], out[1], out[2], out[3], out[4], out[6] = p, q_, r, alpha, beta, theta
    out[5] = unwrap(phi_raw, F[PHI:PHI + 2])


@njit(cache=True)
def _law(F, I, M, combos, x, cmd, u, e):
    return law_step(x, cmd, F[DES:BASE], I[IDX:IDX + 3], F[K0:K0 + 3], F[K1:K1 + 3], F[XS:XS + 3], F[H_], F[Q_:Q_ + 3],
                    M[M_R], I[FLAGS + 1], I[FLAGS + 2], F[LO:LO + 3], F[HI:HI + 3], combos, F[PERIOD],
                    M[M_CHAIN, :, 0:2], M[M_D], M[M_H], F[VEC:VEC + 26], u, e)


@njit(cache=True)
def _measure(k, p, q_, r, alpha, beta, phi_raw, theta, V, qbar, mach, h_ft, fz, weight, F, history):
    """The 13 readings into F's state and air data; the departure check (10 + its code, with the row's state
    logged, where the state is past a limit; else 0)."""
    x, air = F[X:X + 7], F[AIR:AIR + 5]
    _read_into(F, p, q_, r, alpha, beta, phi_raw, theta, x)
    air[0], air[1], air[2], air[3], air[4] = V, qbar, mach, h_ft, -fz / weight
    code = departure_code(x, F[LIM], F[LIM + 1], F[LIM + 2])
    if code:
        history[k, 0] = k * F[PERIOD]
        for i in range(7):
            history[k, 1 + i] = x[i]
        return 10 + code
    return 0


@njit(cache=True)
def step_jsbsim(k, p, q_, r, alpha, beta, phi_raw, theta, V, qbar, mach, h_ft, fz, weight, F, I, M, combos, commands,
                history):
    """One controller step of a JSBSim plant from its 13 raw readings, the law at the measured state.
    Returns 0 to go on (F[U:U+3] holds the control, I[FLAGS] = 1 where it changed), else the stop code."""
    code = _measure(k, p, q_, r, alpha, beta, phi_raw, theta, V, qbar, mach, h_ft, fz, weight, F, history)
    if code:
        return code
    return _law_and_row(k, F, I, M, combos, commands, history, F[X:X + 7], F[AIR], F[AIR + 1])


@njit(cache=True)
def _law_and_row(k, F, I, M, combos, commands, history, x_law, V_law, qbar_law):
    """The law at the state it reads (x_law; V_law and qbar_law for the scheduled law), the history row of the true
    state. Returns 0, or 2 where the law fails."""
    x, air, u, u_prev = F[X:X + 7], F[AIR:AIR + 5], F[U:U + 3], F[U_PREV:U_PREV + 3]
    for i in range(3):
        u_prev[i] = u[i]
    t = k * F[PERIOD]
    cmd = commands[k]
    if F[SCHED] > 0.0:
        _rescale(F[BASE:VEC], V_law, qbar_law, F[SCHED + 1], F[SCHED + 2], F[SCHED + 3], F[DES:BASE])
    e = F[E:E + 3]
    if not _law(F, I, M, combos, x_law, cmd, u, e):
        history[k, 0] = t
        for i in range(7):
            history[k, 1 + i] = x[i]
        return 2
    _row(history, k, t, x, air, u, cmd, e)
    I[FLAGS] = 1 if (u[0] != u_prev[0] or u[1] != u_prev[1] or u[2] != u_prev[2]) else 0
    return 0


@njit(cache=True)
def predict_control(k, p, q_, r, alpha, beta, phi_raw, theta, F, I, M, combos, commands, dt):
    """u(k) from the state predicted one plant step ahead of these readings: x_hat = x + dt f_design(x, u_now)
    + bias, the bias being what the design model's step missed last time; the law at x_hat and the command at
    t_k. Returns False where the law fails."""
    xr = F[XNOW:XNOW + 7]
    _read_into(F, p, q_, r, alpha, beta, phi_raw, theta, xr)
    return _predicted_law(k, F, I, M, combos, commands, dt, xr)


@njit(cache=True)
def _predicted_law(k, F, I, M, combos, commands, dt, xr):
    u = F[U:U + 3]
    f = F[PF:PF + 7]
    _xdot(xr, u, F[DES:BASE], f)
    x_hat, x_model, bias = F[XHAT:XHAT + 7], F[XMODEL:XMODEL + 7], F[BIAS:BIAS + 7]
    for i in range(7):
        x_model[i] = xr[i] + dt * f[i]
        x_hat[i] = x_model[i] + bias[i]
    if F[SCHED] > 0.0:
        _rescale(F[BASE:VEC], F[AIR], F[AIR + 1], F[SCHED + 1], F[SCHED + 2], F[SCHED + 3], F[DES:BASE])
    u_new = F[UNEW:UNEW + 3]
    ok = _law(F, I, M, combos, x_hat, commands[k], u_new, F[E:E + 3])
    for i in range(3):
        u[i] = u_new[i]
    return ok


@njit(cache=True)
def measure_jsbsim(k, p, q_, r, alpha, beta, phi_raw, theta, V, qbar, mach, h_ft, fz, weight, F, I, M, combos, commands,
                   history, dt, predict_next):
    """The input-delay predictor's step: log the measured state, the control in force (computed a step ahead from
    the prediction) and the measured error; keep the prediction error as the next bias; then, if predict_next,
    compute the next control from these same readings. Returns 0, the stop code, or 2 where the law fails."""
    x, air = F[X:X + 7], F[AIR:AIR + 5]
    code = _measure(k, p, q_, r, alpha, beta, phi_raw, theta, V, qbar, mach, h_ft, fz, weight, F, history)
    if code:
        return code
    t = k * F[PERIOD]
    cmd = commands[k]
    e = F[EMEAS:EMEAS + 3]
    index = I[IDX:IDX + 3]
    for i in range(3):
        e[i] = x[index[i]] - cmd[i, 0]
    bias, x_model = F[BIAS:BIAS + 7], F[XMODEL:XMODEL + 7]
    for i in range(7):
        bias[i] = x[i] - x_model[i]  # what the design model's own step missed
    _row(history, k, t, x, air, F[U:U + 3], cmd, e)
    if predict_next and k + 1 < commands.shape[0]:
        if not _predicted_law(k + 1, F, I, M, combos, commands, dt, x):
            return 3
    return 0


# -- JSBSim's property nodes read and written from compiled code (plants.native_nodes gives the addresses) ------
@intrinsic
def _node_get(typingctx, method, node):
    """double SGPropertyNode::getDoubleValue() const, called at address `method` on the node at address `node`."""
    def codegen(context, builder, signature, args):
        pointer = ir.IntType(8).as_pointer()
        function = builder.inttoptr(args[0], ir.FunctionType(ir.DoubleType(), [pointer]).as_pointer())
        return builder.call(function, [builder.inttoptr(args[1], pointer)])
    return types.float64(types.int64, types.int64), codegen


@intrinsic
def _node_set(typingctx, method, node, value):
    """bool SGPropertyNode::setDoubleValue(double) at address `method` on the node at address `node`."""
    def codegen(context, builder, signature, args):
        pointer = ir.IntType(8).as_pointer()
        function = builder.inttoptr(args[0], ir.FunctionType(ir.IntType(8), [pointer, ir.DoubleType()]).as_pointer())
        builder.call(function, [builder.inttoptr(args[1], pointer), args[2]])
        return context.get_dummy_value()
    return types.none(types.int64, types.int64, types.float64), codegen


@njit(cache=True)
def read_nodes(nodes, out):
    """out[i] = the value of node i of the table (plants.native_nodes layout: getter, setter, nodes...)."""
    for i in range(out.shape[0]):
        out[i] = _node_get(nodes[0], nodes[2 + i])


@njit(cache=True)
def _io_read(nodes, F, count):
    """The first `count` readings into F[RAW:], from the nodes (a native table), or already there (an empty table:
    the caller read them through the Python handles)."""
    if nodes.shape[0] >= 2 + count:
        read_nodes(nodes, F[RAW:RAW + count])


@njit(cache=True)
def _io_write(nodes, F, offset):
    """The controls F[U:U+3] (plus the trim surfaces F[TRIM:TRIM+3] when `offset`) into the table's last 3 nodes;
    nothing for an empty table (the caller writes them)."""
    first = 2 + N_READINGS
    if nodes.shape[0] >= first + 3:
        for i in range(3):
            _node_set(nodes[1], nodes[first + i], F[TRIM + i] + F[U + i] if offset else F[U + i])


@njit(cache=True)
def _speed_hold(nodes, F, V):
    """FullJSBSimPlant.speed_hold_steps for one plant step at airspeed V (ft/s): the PI throttle (anti-windup)
    written to the table's two throttle nodes."""
    first = 2 + N_READINGS + 3
    if nodes.shape[0] < first + 2:
        return  # no throttle nodes in the table (the caller holds the speed)
    h = F[HOLD:HOLD + 5]
    error = (h[0] - V) / h[0]
    command = h[1] + h[2] * error + h[3] * h[4]
    if 0.0 < command < 1.0:
        h[4] += error * F[DT]
    if 0.0 > command:  # min(max(command, 0.0), 1.0) as Python evaluates it
        command = 0.0
    if 1.0 < command:
        command = 1.0
    for i in range(2):
        _node_set(nodes[1], nodes[first + i], command)


@njit(cache=True)
def _unpack(F, J):
    """(I, M, combos, sensors, nodes) as views of a JSBSim run's F and J; sensors = (n logged, delays, logged)."""
    n = J[J_COMBOS]
    combos = J[J_COMBOS + 1:J_COMBOS + 1 + 3 * n].reshape((n, 3))
    at = J_COMBOS + 1 + 3 * n
    logged = J[at]
    size = 1 + N_SIGNALS + logged if logged >= 0 else 1
    return J[0:J_COMBOS], F[MATRICES:MATRICES + 36].reshape((4, 3, 3)), combos, J[at:at + size], J[at + size:]


@njit(cache=True)
def _sense(k, F, sensors, rows, out):
    """_sense_into for a JSBSim run, whose draws and true signals live past F_SIZE."""
    draws = F[F_SIZE:F_SIZE + rows * N_SIGNALS].reshape((rows, N_SIGNALS))
    truth = F[F_SIZE + rows * N_SIGNALS:F_SIZE + 2 * rows * N_SIGNALS].reshape((rows, N_SIGNALS))
    _sense_into(k, F[X:X + 7], F[AIR], F[AIR + 1], draws, truth, sensors, out)


@njit(cache=True)
def _sense_into(k, x, V, qbar, draws, truth, sensors, out):
    """Sensors.measure: the true signals at step k kept, out = truth(k - delay, at least 0) + draws[k] (9)."""
    for i in range(7):
        truth[k, i] = x[i]
    truth[k, 7], truth[k, 8] = V, qbar
    for i in range(N_SIGNALS):
        j = k - sensors[1 + i]
        out[i] = truth[j if j > 0 else 0, i] + draws[k, i]


@njit(cache=True)
def _log_sensed(k, x, index, commands, history, sensors, measured):
    """The history row of a run with sensor models: the true errors (the law's are of the measured outputs) and the
    logged measured signals after them (the reference loop's row)."""
    cmd = commands[k]
    m = index.shape[0]
    for i in range(m):
        history[k, 16 + m + i] = x[index[i]] - cmd[i, 0]
    for j in range(sensors[0]):
        history[k, 16 + 2 * m + j] = measured[sensors[1 + N_SIGNALS + j]]


@njit(cache=True)
def jsbsim_step(k, n, F, J, commands, history, full, speed_hold):
    """One controller step of a JSBSim plant (refresh or no-delay handling): read, step_jsbsim, and write the
    control for the next period: every period on jsbsim-full (`full`, trim + u), else at k = 0 and where it changed;
    with `speed_hold` (one plant step per period, native nodes) also the speed hold's throttle for that step.
    Returns the stop code (0 to go on); I[FLAGS] = 1 where a paper-matching plant's control was written."""
    I, M, combos, sensors, nodes = _unpack(F, J)
    _io_read(nodes, F, N_READINGS)
    r = F[RAW:RAW + N_READINGS]
    if sensors[0] < 0:
        code = step_jsbsim(k, r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8], r[9], r[10], r[11], r[12], F, I,
                           M, combos, commands, history)
    else:  # the law reads the measured signals
        code = _measure(k, r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8], r[9], r[10], r[11], r[12], F,
                        history)
        if code == 0:
            measured = F[SENSED:SENSED + N_SIGNALS]
            _sense(k, F, sensors, commands.shape[0], measured)
            code = _law_and_row(k, F, I, M, combos, commands, history, measured[0:7], measured[7], measured[8])
            if code == 0:
                _log_sensed(k, F[X:X + 7], I[IDX:IDX + 3], commands, history, sensors, measured)
    if code or k == n:
        return code
    if k == 0:
        I[FLAGS] = 1
    if full or I[FLAGS]:
        _io_write(nodes, F, full)
    if speed_hold:
        _speed_hold(nodes, F, r[7])
    return 0


@njit(cache=True)
def jsbsim_predict(k, F, J, commands):
    """predict_control from the 7 state readings, and u(k) written where it succeeded (True)."""
    I, M, combos, _, nodes = _unpack(F, J)
    _io_read(nodes, F, 7)
    r = F[RAW:RAW + 7]
    ok = predict_control(k, r[0], r[1], r[2], r[3], r[4], r[5], r[6], F, I, M, combos, commands, F[DT])
    if ok:
        _io_write(nodes, F, False)
    return ok


@njit(cache=True)
def jsbsim_measure(k, F, J, commands, history, predict_next):
    """measure_jsbsim from the 13 readings, and the next control written where it was predicted here."""
    I, M, combos, _, nodes = _unpack(F, J)
    _io_read(nodes, F, N_READINGS)
    r = F[RAW:RAW + N_READINGS]
    code = measure_jsbsim(k, r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8], r[9], r[10], r[11], r[12], F, I, M,
                          combos, commands, history, F[DT], predict_next)
    if code == 0 and predict_next:
        _io_write(nodes, F, False)
    return code


def compiled_count() -> int:
    """How many kernel entry points were compiled (not loaded from the cache) in this process."""
    total = 0
    for function in (paper_run, jsbsim_step, jsbsim_measure, jsbsim_predict, read_nodes):
        total += sum(function.stats.cache_misses.values())
    return total
