"""The predictive law of Eq. (12) (and Eq. 19) for three aircraft outputs, compiled: the one implementation the
controller, the loops and the studies fly. `control.oracle` is the general numpy law it is tested against.

law_step evaluates w = s + h (a + z - Y_c) (the predicted s(t+h) at u = 0), minimises
0.5 (w + hDu)'Q(w + hDu) + 0.5 u'Ru (Q diagonal, R any symmetric positive definite matrix; R = 0: Eq. 19), with
the zero-dynamics cost's term where the law has one (control.zero_dynamics), applies the limits (clipped, or the
exact box-constrained minimiser) and advances the integral states.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
from numba import types
from numba.np.linalg import F_INT_nbtype, F_INT_nptype, ensure_lapack

from ..aircraft.model import input_matrix, lie
from ..jit import DISABLED, jit

__all__ = ["solve3", "normal_equations3", "zero_dynamics_terms", "box_qp", "active_sets", "law_step", "LIMIT_CODES",
           "WORK_SIZE", "NO_ZERO_DYNAMICS"]

#: law_step's limit_mode codes
LIMIT_CODES = {None: 0, "clip": 1, "exact": 2}
#: the size of law_step's work vector
WORK_SIZE = 26
#: law_step's zero-dynamics arguments of a law without that cost: (state indices, weights, reference), empty
NO_ZERO_DYNAMICS = (np.zeros(0, dtype=np.int64), np.zeros(0), np.zeros(0))


def active_sets(lo, hi) -> np.ndarray:
    """The active sets box_qp tries, smallest first (-1 at the low bound, 1 at the high, 0 free; a bound that is
    infinite is never active), as an (n x 3) int array."""
    choices = [[0] + ([-1] if math.isfinite(lo[i]) else []) + ([1] if math.isfinite(hi[i]) else []) for i in range(3)]
    combos = sorted(itertools.product(*choices), key=lambda c: sum(1 for s in c if s))
    return np.array(combos, dtype=np.int64).reshape(-1, 3)


@jit
def solve3(A, b, out):
    """out = A^-1 b for 3 x 3 A by Cramer's rule (well conditioned here); False where A is singular."""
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


@jit
def normal_equations3(D, w, h, q, R, H, b):
    """H = R + h^2 D'QD and b = h D'Q w for three outputs and Q = diag(q), so that the cost is
    0.5 u'Hu + b'u + const."""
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


@jit
def zero_dynamics_terms(x, d, f, index, q, reference, h, H, b):
    """The zero-dynamics cost's share of H and b (control.zero_dynamics): for eta_j = x[index_j], weight q_j and
    reference eta_c_j, eta_j(t+h) - eta_c_j = v_j + h G_j u with v_j = eta_j + h f_j(x) - eta_c_j and G_j the row
    index_j of g(x); adds h^2 q_j G_j'G_j to H and h q_j v_j G_j' to b. f is the drift f(x) (7)."""
    G = np.empty((7, 3))
    input_matrix(x, d, G)
    h2 = h * h
    for j in range(index.shape[0]):
        k = index[j]
        v = x[k] + h * f[k] - reference[j]
        for r in range(3):
            b[r] += h * q[j] * v * G[k, r]
            for c in range(3):
                H[r, c] += h2 * q[j] * G[k, r] * G[k, c]


if DISABLED:
    def _solve_in_place(a_fortran, b) -> bool:
        """b = A^-1 b for the matrix A laid out column by column in a_fortran (np.linalg.solve); False where A is
        singular."""
        try:
            b[:] = np.linalg.solve(a_fortran.T, b)
        except np.linalg.LinAlgError:
            return False
        return True
else:
    ensure_lapack()  # scipy's LAPACK, which numba_xgesv calls: a clean error here if it is not there
    #: numba's own entry to LAPACK's dgesv (scipy's), the one np.linalg.solve calls: called directly, the solve is
    #: the same bit for bit without np.linalg.solve's checks and error messages, which took 5 of the core's 40 s of
    #: compiling
    _XGESV = types.ExternalFunction("numba_xgesv", types.intc(
        types.char, types.intp, types.intp, types.CPointer(types.float64), types.intp, types.CPointer(F_INT_nbtype),
        types.CPointer(types.float64), types.intp))
    _KIND_DOUBLE = ord("d")

    @jit
    def _solve_in_place(a_fortran, b):
        """b = A^-1 b for the n x n matrix A laid out column by column in a_fortran (overwritten by its LU
        factors), by dgesv; False where A is singular."""
        n = b.shape[0]
        pivots = np.empty(n, dtype=F_INT_nptype)
        info = _XGESV(_KIND_DOUBLE, n, 1, a_fortran.ctypes, n, pivots.ctypes, b.ctypes, n)
        if info < 0:  # an argument LAPACK refused: a defect here, never a finding of the run
            raise RuntimeError("dgesv refused its arguments")
        return info == 0


@jit
def box_qp(H, b, lo, hi, combos, u):
    """argmin of 0.5 u'Hu + b'u over lo <= u <= hi: the first of the active sets `combos` (active_sets) whose
    KKT conditions hold (the KKT point of a strictly convex QP is unique); False if none does, or where H or b
    has a value that is not finite."""
    m = b.shape[0]
    tol = 1e-10
    largest_b, largest_h = 0.0, 0.0
    for i in range(m):
        if not math.isfinite(b[i]):
            return False
        largest_b = max(largest_b, abs(b[i]))
        for j in range(m):
            if not math.isfinite(H[i, j]):
                return False
            largest_h = max(largest_h, abs(H[i, j]))
    scale = tol * (1.0 + largest_b + largest_h)
    for c in range(combos.shape[0]):
        combo = combos[c]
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
            Hff = np.empty((n_free, n_free))  # H's free rows and columns, column by column (LAPACK's order)
            sol = np.empty(n_free)
            for r in range(n_free):
                acc = 0.0
                for j in range(m):
                    if combo[j] != 0:
                        acc += H[free[r], j] * u[j]
                sol[r] = -(b[free[r]] + acc)
                for s in range(n_free):
                    Hff[s, r] = H[free[r], free[s]]
            if not _solve_in_place(Hff, sol):
                continue  # a singular free block: not this active set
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


@jit
def law_step(x, cmd, d, index, k0, k1, x_s, h, q, R, decoupling, limit_mode, lo, hi, combos, period, chain, D, H, vec,
             u, e, zd_index, zd_q, zd_reference):
    """The law for the aircraft outputs x[index]: u and e = y - y_c for state x, design parameters d and command
    cmd (m x 3: y_c, y_c', y_c''), the integral states x_s advanced one period. limit_mode: 0 none, 1 clip, 2 exact;
    chain (3 x 2), D, H (3 x 3) and vec (26) are work space. zd_index, zd_q, zd_reference: the zero-dynamics cost's
    states, weights and reference at this step (empty: Eq. 12 itself; not with the decoupling law).
    Returns False where D(x) (or H) is singular."""
    m = index.shape[0]
    a, f, g, w, bvec, sol = vec[0:3], vec[3:10], vec[10:17], vec[17:20], vec[20:23], vec[23:26]
    lie(x, d, index, chain, a, D, f, g)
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
        if not solve3(D, w, sol):
            return False
        for i in range(m):
            u[i] = -sol[i] / h
    else:
        normal_equations3(D, w, h, q, R, H, bvec)
        if zd_index.shape[0]:
            zero_dynamics_terms(x, d, f, zd_index, zd_q, zd_reference, h, H, bvec)
        if not solve3(H, bvec, sol):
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
                normal_equations3(D, w, h, q, R, H, bvec)
                if zd_index.shape[0]:
                    zero_dynamics_terms(x, d, f, zd_index, zd_q, zd_reference, h, H, bvec)
                if not box_qp(H, bvec, lo, hi, combos, u):
                    return False
    for i in range(m):
        x_s[i] = x_s[i] + period * e[i]
    return True
