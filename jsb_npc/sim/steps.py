"""The closed loop's steps, compiled, on one run's arrays F and J (`sim.layout`): the departure check, the sensor
models, the law (`control.step`), the history row; the paper plant's whole loop (`paper_run`); a JSBSim plant's
step from its readings, with its input-delay handling (refresh or none: `jsbsim_step`; predict: `jsbsim_predict`
and `jsbsim_measure`), its controls and speed hold written through native nodes where the node table has them;
and, where JSBSim's run() can be called natively (`plants.native_run`), a JSBSim plant's whole loop (`jsbsim_loop`,
`predict_loop`).

Both drivers of `sim.drivers` fly these same functions: the compiled one calls `paper_run` (or reads and writes
JSBSim's nodes natively), the Python one runs `paper_run.py_func` (or reads and writes through the Python handles),
so the engine changes the speed only. Stop codes: 0 go on, 2 the law failed, 3 the law failed predicting the next
control, 4 a JSBSim call raised (its exception is left set), 10 + departure_code where the state departed.
"""

from __future__ import annotations

import numpy as np

from ..aircraft.flight_condition import DERIVATIVE_NAMES
from ..aircraft.model import PARAMETER_NAMES, rescale, xdot
from ..control.step import WORK_SIZE, law_step
from ..jit import jit
from ..plants.jsbsim_full import speed_hold_throttle
from ..plants.jsbsim_plant import unwrap
from ..plants.native_nodes import FIRST_NODE, SETTER, node_set, read_nodes
from ..plants.native_run import SIGNAL_EVERY, fdm_refresh, fdm_run, owned_write, signals_handled
from ..plants.paper import normal_load_factor, rk4_steps
from .departure import departure_code
from .layout import (F_OFFSETS, F_SIZE, FLOAT_FIELDS, HISTORY, INT_FIELDS, J_OFFSETS, J_SIZE, N_READINGS, N_SIGNALS,
                     N_SURFACES)
from .sensors import sense_into

__all__ = ["paper_run", "jsbsim_step", "jsbsim_predict", "jsbsim_measure", "jsbsim_loop", "predict_loop",
           "controller_step", "STOP_LAW", "STOP_LAW_NEXT", "STOP_RAISED", "STOP_DEPARTED"]

(X, AIR, U, U_PREV, PHI, PERIOD, HORIZON, XS, QDIAG, K0, K1, LO, HI, LIM, SCHED, DES, BASE, VEC, E, BIAS, XHAT, XMODEL,
 XNOW, PF, UNEW, EMEAS, RAW, SURFACE, TRIM, HOLD, MATRICES, DT, SENSED, ZQ, ZREF) = (F_OFFSETS[name]
                                                                                  for name, _, _ in FLOAT_FIELDS)
IDX, FLAGS, N_COMBOS, ZD, ZIDX = (J_OFFSETS[name] for name, _, _ in INT_FIELDS)
N_DES, N_BASE = len(PARAMETER_NAMES), len(DERIVATIVE_NAMES)
H_STATE, H_AIR, H_U, H_CMD = HISTORY["STATE"], HISTORY["AIR"], HISTORY["U"], HISTORY["CMD"]
#: the law's matrices in F[MATRICES:]: chain (3 x 2 used), D, H, R
M_CHAIN, M_D, M_H, M_R = 0, 1, 2, 3
#: the node table's controls and throttles, after the readings and the surfaces
NODE_CONTROLS = FIRST_NODE + N_READINGS + N_SURFACES
NODE_THROTTLES = NODE_CONTROLS + 3
STOP_LAW, STOP_LAW_NEXT, STOP_RAISED, STOP_DEPARTED = 2, 3, 4, 10


@jit
def unpack(F, J):
    """(active sets, sensors, node table, matrices) as views of a run's F and J; sensors = (n logged or -1,
    delays, logged indices)."""
    n = J[N_COMBOS]
    combos = J[J_SIZE:J_SIZE + 3 * n].reshape((n, 3))
    at = J_SIZE + 3 * n
    logged = J[at]
    size = 1 + N_SIGNALS + logged if logged >= 0 else 1
    return combos, J[at:at + size], J[at + size:], F[MATRICES:MATRICES + 36].reshape((4, 3, 3))


@jit
def stop_row(history, k, t, x):
    """The row of a step that stops the run: t and the state only."""
    history[k, 0] = t
    for i in range(7):
        history[k, H_STATE + i] = x[i]


@jit
def row(history, k, t, x, air, u, cmd, e):
    """One history row (runs.result.history_columns): t, states, air data, controls, commands, errors."""
    out = history[k]
    out[0] = t
    for i in range(7):
        out[H_STATE + i] = x[i]
    for i in range(5):
        out[H_AIR + i] = air[i]
    for i in range(3):
        out[H_U + i] = u[i]
    m = e.shape[0]
    for i in range(m):
        out[H_CMD + i] = cmd[i, 0]
        out[H_CMD + m + i] = e[i]


@jit
def surfaces_row(k, F, J, history):
    """The surface positions of F[RAW + N_READINGS:] into row k's last columns (runs.columns), where logged."""
    if J[FLAGS + 3]:
        at = history.shape[1] - N_SURFACES
        raw = F[RAW + N_READINGS:RAW + N_READINGS + N_SURFACES]
        for i in range(N_SURFACES):
            history[k, at + i] = F[SURFACE + 3 + i] * (raw[i] - F[SURFACE + i])


@jit
def zero_dynamics_reference(k, F, J):
    """The zero-dynamics reference at t_k into F[ZREF:]: the values of the schedule's last entry started by then
    (the first before it starts; as control.zero_dynamics.ZeroDynamicsCost.reference)."""
    n0, entries, at = J[ZD], J[ZD + 1], J[ZD + 2]
    t = k * F[PERIOD]
    chosen = 0
    for i in range(entries):
        if F[at + i] <= t + 1e-12:
            chosen = i
    values = at + entries + chosen * n0
    for j in range(n0):
        F[ZREF + j] = F[values + j]


@jit
def law(k, F, J, M, combos, x, cmd, u, e):
    """control.step.law_step on the run's settings at step k: u and e at state x for command cmd; False where it
    fails."""
    n0 = J[ZD]
    if n0:
        zero_dynamics_reference(k, F, J)
    return law_step(x, cmd, F[DES:DES + N_DES], J[IDX:IDX + 3], F[K0:K0 + 3], F[K1:K1 + 3], F[XS:XS + 3], F[HORIZON],
                    F[QDIAG:QDIAG + 3], M[M_R], J[FLAGS + 1], J[FLAGS + 2], F[LO:LO + 3], F[HI:HI + 3], combos,
                    F[PERIOD], M[M_CHAIN, :, 0:2], M[M_D], M[M_H], F[VEC:VEC + WORK_SIZE], u, e, J[ZIDX:ZIDX + n0],
                    F[ZQ:ZQ + n0], F[ZREF:ZREF + n0])


@jit
def schedule(F, V, qbar):
    """The scheduled design model rescaled to V and qbar (nothing where the law is not scheduled)."""
    if F[SCHED] > 0.0:
        rescale(F[BASE:BASE + N_BASE], V, qbar, F[SCHED + 1], F[SCHED + 2], F[SCHED + 3], F[DES:DES + N_DES])


@jit
def law_and_row(k, F, J, M, combos, commands, history, x_law, V_law, qbar_law):
    """The law at the state it reads (x_law; V_law and qbar_law for the scheduled law), the history row of the
    true state F[X]; J[FLAGS] = 1 where u changed. Returns 0, or STOP_LAW."""
    x, air, u, u_prev = F[X:X + 7], F[AIR:AIR + 5], F[U:U + 3], F[U_PREV:U_PREV + 3]
    for i in range(3):
        u_prev[i] = u[i]
    t = k * F[PERIOD]
    cmd = commands[k]
    schedule(F, V_law, qbar_law)
    e = F[E:E + 3]
    if not law(k, F, J, M, combos, x_law, cmd, u, e):
        stop_row(history, k, t, x)
        return STOP_LAW
    row(history, k, t, x, air, u, cmd, e)
    J[FLAGS] = 1 if (u[0] != u_prev[0] or u[1] != u_prev[1] or u[2] != u_prev[2]) else 0
    return 0


@jit
def departed(k, F, history):
    """STOP_DEPARTED + departure_code where F[X] is past a limit (its row logged), else 0."""
    code = departure_code(F[X:X + 7], F[LIM], F[LIM + 1], F[LIM + 2])
    if code:
        stop_row(history, k, k * F[PERIOD], F[X:X + 7])
        return STOP_DEPARTED + code
    return 0


@jit
def controller_step(k, F, J, combos, sensors, M, commands, history):
    """One controller step at the true state F[X] and air data F[AIR]: departure, the sensor models (the law then
    reads the measured signals), the law, the history row; combos, sensors and M as `unpack` gives them (once per
    call from Python). Returns the stop code (0 to go on)."""
    code = departed(k, F, history)
    if code:
        return code
    if sensors[0] < 0:
        return law_and_row(k, F, J, M, combos, commands, history, F[X:X + 7], F[AIR], F[AIR + 1])
    rows = commands.shape[0]
    draws = F[F_SIZE:F_SIZE + rows * N_SIGNALS].reshape((rows, N_SIGNALS))
    truth = F[F_SIZE + rows * N_SIGNALS:F_SIZE + 2 * rows * N_SIGNALS].reshape((rows, N_SIGNALS))
    measured = F[SENSED:SENSED + N_SIGNALS]
    sense_into(k, F[X:X + 7], F[AIR], F[AIR + 1], draws, truth, sensors[1:1 + N_SIGNALS], measured)
    code = law_and_row(k, F, J, M, combos, commands, history, measured[0:7], measured[7], measured[8])
    if code == 0:  # the true errors (the law's are of the measured outputs), then the logged measured signals
        cmd, m, x = commands[k], 3, F[X:X + 7]
        for i in range(m):
            history[k, H_CMD + m + i] = x[J[IDX + i]] - cmd[i, 0]
        for j in range(sensors[0]):
            history[k, H_CMD + 2 * m + j] = measured[sensors[1 + N_SIGNALS + j]]
    return code


@jit
def paper_run(n_periods, n_sub, F, J, commands, history, plant, air_const):
    """The whole closed loop on the paper plant (RK4 of Eq. 26 with parameters `plant`, from F[X]; V, qbar, Mach,
    h constant): returns (rows, stop code)."""
    x, u, air = F[X:X + 7], F[U:U + 3], F[AIR:AIR + 5]
    combos, sensors, _, M = unpack(F, J)
    work = np.empty((5, 7))
    for k in range(n_periods + 1):
        air[0], air[1], air[2], air[3] = air_const[0], air_const[1], air_const[2], air_const[3]
        air[4] = normal_load_factor(x[3], u[2], plant)  # with the control of the last step
        code = controller_step(k, F, J, combos, sensors, M, commands, history)
        if code:
            return k + 1, code
        if k < n_periods:
            rk4_steps(x, u, plant, F[DT], n_sub, work)
    return n_periods + 1, 0


# -- a JSBSim plant: one compiled call per controller step, few arguments (numba unboxes each array per call) --
@jit
def io_read(nodes, F, count):
    """The first `count` readings into F[RAW:], from the node table (native), or already there (an empty table:
    the caller read them through the Python handles)."""
    if nodes.shape[0] >= FIRST_NODE + count:
        read_nodes(nodes, F[RAW:RAW + count])


@jit
def io_write(nodes, F, offset):
    """The controls F[U:U+3] (plus the trim surfaces F[TRIM:TRIM+3] when `offset`) into the table's control nodes;
    nothing where the table has none (the caller writes them)."""
    if nodes.shape[0] >= NODE_THROTTLES:
        for i in range(3):
            node_set(nodes[SETTER], nodes[NODE_CONTROLS + i], F[TRIM + i] + F[U + i] if offset else F[U + i])


@jit
def io_speed_hold(nodes, F, V):
    """The speed hold's throttle for one plant step at airspeed V into the table's throttle nodes (none: the caller
    holds the speed)."""
    if nodes.shape[0] >= NODE_THROTTLES + 2:
        command = speed_hold_throttle(V, F[HOLD:HOLD + 5], F[DT])
        for i in range(2):
            node_set(nodes[SETTER], nodes[NODE_THROTTLES + i], command)


@jit
def read_state(F, out):
    """The 7 state readings of F[RAW:] into out, phi unwrapped."""
    r = F[RAW:RAW + 7]
    out[0], out[1], out[2], out[3], out[4], out[6] = r[0], r[1], r[2], r[3], r[4], r[6]
    out[5] = unwrap(r[5], F[PHI:PHI + 2])


@jit
def read_air(F):
    """The air data readings into F[AIR:] (n_z = -fz / weight)."""
    r, air = F[RAW:RAW + N_READINGS], F[AIR:AIR + 5]
    air[0], air[1], air[2], air[3], air[4] = r[7], r[8], r[9], r[10], -r[11] / r[12]


@jit
def jsbsim_step(k, n, F, J, commands, history, full, speed_hold):
    """One controller step of a JSBSim plant (refresh or no-delay handling): read, controller_step, and write the
    control for the next period: every period on jsbsim-full (`full`, trim + u), else at k = 0 and where it changed;
    with `speed_hold` also the speed hold's throttle for the period's one plant step. Returns the stop code;
    J[FLAGS] = 1 where the control is to be written."""
    combos, sensors, nodes, M = unpack(F, J)
    io_read(nodes, F, N_READINGS + N_SURFACES)
    read_state(F, F[X:X + 7])
    read_air(F)
    code = controller_step(k, F, J, combos, sensors, M, commands, history)
    if code == 0:
        surfaces_row(k, F, J, history)
    if code or k == n:
        return code
    if k == 0:
        J[FLAGS] = 1
    if full or J[FLAGS]:
        io_write(nodes, F, full)
    if speed_hold:
        io_speed_hold(nodes, F, F[RAW + 7])
    return 0


@jit
def predicted_law(k, F, J, combos, M, commands, dt, xr):
    """u(k) from the state predicted one plant step of dt ahead of xr: x_hat = xr + dt f_design(xr, u_now) + bias,
    the bias being what the design model's step missed last time; the law at x_hat and the command at t_k.
    Returns False where the law fails."""
    u = F[U:U + 3]
    f = F[PF:PF + 7]
    xdot(xr, u, F[DES:DES + N_DES], f)
    x_hat, x_model, bias = F[XHAT:XHAT + 7], F[XMODEL:XMODEL + 7], F[BIAS:BIAS + 7]
    for i in range(7):
        x_model[i] = xr[i] + dt * f[i]
        x_hat[i] = x_model[i] + bias[i]
    schedule(F, F[AIR], F[AIR + 1])
    u_new = F[UNEW:UNEW + 3]
    ok = law(k, F, J, M, combos, x_hat, commands[k], u_new, F[E:E + 3])
    for i in range(3):
        u[i] = u_new[i]
    return ok


@jit
def jsbsim_predict(k, F, J, commands):
    """The input-delay predictor's control u(k) from the 7 state readings one plant step before t_k, written where
    it succeeded (True)."""
    combos, _, nodes, M = unpack(F, J)
    io_read(nodes, F, 7)
    xr = F[XNOW:XNOW + 7]
    read_state(F, xr)
    ok = predicted_law(k, F, J, combos, M, commands, F[DT], xr)
    if ok:
        io_write(nodes, F, False)
    return ok


@jit
def jsbsim_measure(k, F, J, commands, history, predict_next):
    """The input-delay predictor's step at t_k: log the state read, the control in force (computed a step ahead
    from the prediction) and the error; keep the prediction's miss as the next bias; then, if predict_next, compute
    and write the next control from these same readings. Returns 0, the stop code, or STOP_LAW_NEXT."""
    combos, _, nodes, M = unpack(F, J)
    io_read(nodes, F, N_READINGS + N_SURFACES)
    x, air = F[X:X + 7], F[AIR:AIR + 5]
    read_state(F, x)
    read_air(F)
    code = departed(k, F, history)
    if code:
        return code
    cmd = commands[k]
    e = F[EMEAS:EMEAS + 3]
    for i in range(3):
        e[i] = x[J[IDX + i]] - cmd[i, 0]
    bias, x_model = F[BIAS:BIAS + 7], F[XMODEL:XMODEL + 7]
    for i in range(7):
        bias[i] = x[i] - x_model[i]  # what the design model's own step missed
    row(history, k, k * F[PERIOD], x, air, F[U:U + 3], cmd, e)
    surfaces_row(k, F, J, history)
    if predict_next and k + 1 < commands.shape[0]:
        if not predicted_law(k + 1, F, J, combos, M, commands, F[DT], x):
            return STOP_LAW_NEXT
        io_write(nodes, F, False)
    return 0


# -- a JSBSim plant's whole loop in one compiled call: run() through plants.native_run --

@jit
def jsbsim_loop(n, n_sub, F, J, commands, history, offset, held, calls, refresh, gust_k, gust, owned, owned_map):
    """`sim.drivers` stepped loop (refresh or none) on native nodes: each controller step (jsbsim_step), the
    plant's owned controls written after a change (plants.native_run.owned_write with `owned`, `owned_map`; an
    empty `owned`: none), a zero-length step after a control change where `refresh`, the gust's node (table
    `gust`) set to 1 after step gust_k (-1: none), then the period's n_sub plant steps; the signals received
    meanwhile handled every SIGNAL_EVERY periods (Ctrl-C). Returns (rows, stop code)."""
    for k in range(n + 1):
        code = jsbsim_step(k, n, F, J, commands, history, offset, held)
        if code:
            return k + 1, code
        if k == n:
            break
        if owned.shape[0] and J[FLAGS] and not owned_write(owned, owned_map, F[U:U + 3]):
            return k + 1, STOP_RAISED
        if refresh and J[FLAGS] and not fdm_refresh(calls):
            return k + 1, STOP_RAISED
        if k == gust_k:
            node_set(gust[SETTER], gust[FIRST_NODE], 1.0)
        for _ in range(n_sub):
            if not fdm_run(calls):
                return k + 1, STOP_RAISED
        if k % SIGNAL_EVERY == 0 and not signals_handled(calls):
            return k + 1, STOP_RAISED
    return n + 1, 0


@jit
def predict_loop(n, n_sub, F, J, commands, history, calls):
    """`sim.drivers` predicted loop from k = 1 on native nodes: (k, code) with code 0 once all n periods are flown,
    STOP_LAW where the law failed computing u(k) (with n_sub > 1), STOP_RAISED where run() or a signal's handler
    raised (Ctrl-C), else jsbsim_measure's code at k."""
    next_in_step = n_sub == 1
    for k in range(1, n + 1):
        if not next_in_step:
            for _ in range(n_sub - 1):
                if not fdm_run(calls):
                    return k, STOP_RAISED
            if not jsbsim_predict(k, F, J, commands):
                return k, STOP_LAW
        if not fdm_run(calls):
            return k, STOP_RAISED
        code = jsbsim_measure(k, F, J, commands, history, next_in_step)
        if code:
            return k, code
        if k % SIGNAL_EVERY == 0 and not signals_handled(calls):
            return k, STOP_RAISED
    return n, 0
