"""Loop-at-a-time stability margins of the closed loop (law, integral states, hold and plant), by python-control.

At an operating point (the trim, or the state of a run at time T with the command frozen there) the pieces are
linearised by central differences:

- the plant x' = f(x, u): A_p = df/dx, B_p = df/du from its rates (the paper model), or from one plant step
  x_k+1 = F(x_k, u_k) of dt (JSBSim plants), turned into continuous time exactly for a held input by the matrix
  logarithm, logm([[A_d, B_d], [0, I]]) / dt = [[A_p, B_p], [0, 0]]; it outputs the states the law reads;
- the law as a static map u = K(x, x_s) of the measured states and its integral states x_s' = e(x): a system with
  the states x_s, inputs x and outputs u (A = 0, B = de/dx, C = dK/dx_s, D = dK/dx);
- the sample-and-hold of the controller period T_c: a delay of T_c/2 per actuator (the zero-order hold's phase
  lag is w T_c/2 at every frequency below the Nyquist frequency; its gain sinc(w T_c/2) is left out), as a Pade
  approximant (control.pade).

The command filter is driven by y* alone, not by any loop signal, so it lies outside every loop: its state is
frozen at the operating point and it enters only there.

Breaking loop i at an actuator input: M = K H P (u at the plant -> u at the law's output), the other channels
closed (u_j = returned u_j), the return T_i from the injected u_i to the returned u_i; with negative feedback
(python-control's convention, closed loop L/(1+L)) the loop transfer is L_i = -T_i. At a sensor output the same
with M = P H K (what the law reads -> what the plant outputs).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from typing import Callable, Sequence

import control as ct
import numpy as np
from scipy.linalg import logm

from ..errors import UserError

#: the shipped laws the margins linearise: a static map u = K(x, x_s) (Eq. 12, 19), and INDI with its filters;
#: a user's law is linearised where it offers the same map (`linearisable`)
LINEARISED_LAWS = ("predictive", "decoupling", "indi")

__all__ = ["with_input_lags", "LINEARISED_LAWS", "linearisable", "LinearLoop", "LoopMargins", "MarginsResult", "MARGIN_COLUMNS", "REQUIRED_GAIN_DB", "REQUIRED_PHASE_DEG",
           "DEFAULT_OMEGA", "central_jacobian", "plant_from_rates", "plant_from_step", "law_system", "hold_system",
           "loop_margins", "margins_rows", "multi_loop_disk_margins", "requirement_holds", "smallest_margins",
           "double_integrator_loop", "scenario_margins", "point_label", "MarginsError", "slycot_available"]

#: the columns of margins.csv, in order
MARGIN_COLUMNS = ("t_s", "loop", "gain_margin_low_db", "gain_margin_high_db", "phase_margin_deg", "crossover_rad_s",
                  "delay_margin_s", "disk_gain_margin_db", "disk_phase_margin_deg")
#: MIL-F-9490D: gain margin 6 dB (down and up), phase margin 45 deg
REQUIRED_GAIN_DB = 6.0
REQUIRED_PHASE_DEG = 45.0
#: the disk margins' frequency grid (rad/s)
DEFAULT_OMEGA = np.logspace(-3, 4, 3000)
#: gain margins beyond this factor (100 dB) are round-off, not margins
_NOISE_GAIN = 1e5
#: a closed-loop pole with a real part above this (1/s) makes the operating point unstable
_UNSTABLE = 1e-7


class MarginsError(UserError):
    """An operating point the margins cannot be taken at (a --at outside the run, a run that stopped before it)."""


def slycot_available() -> bool:
    """True where slycot (SLICOT's ab13md, multi-loop disk margins) imports."""
    try:
        import slycot  # noqa: F401
    except ImportError:
        return False
    return True


def central_jacobian(fun: Callable[[np.ndarray], np.ndarray], x0: Sequence[float], step: float | Sequence[float]) -> np.ndarray:
    """d fun / dx at x0 by central differences of `step` (one per component, or one for all)."""
    x0 = np.asarray(x0, dtype=float)
    steps = np.broadcast_to(np.asarray(step, dtype=float), x0.shape)
    columns = []
    for j in range(x0.size):
        dx = np.zeros_like(x0)
        dx[j] = steps[j]
        columns.append((np.asarray(fun(x0 + dx), dtype=float) - np.asarray(fun(x0 - dx), dtype=float)) / (2 * steps[j]))
    return np.column_stack(columns)


def _plant(A: np.ndarray, B: np.ndarray, state_names: Sequence[str], control_names: Sequence[str]) -> ct.StateSpace:
    """The plant with all states measured (the law reads the state)."""
    n = A.shape[0]
    return ct.ss(A, B, np.eye(n), np.zeros((n, B.shape[1])), inputs=[f"u_{c}" for c in control_names],
                 outputs=list(state_names), states=[f"x_{s}" for s in state_names])


def plant_from_rates(rates: Callable[[np.ndarray, np.ndarray], np.ndarray], x: Sequence[float], u: Sequence[float],
                     state_names: Sequence[str], control_names: Sequence[str], step: float = 1e-6) -> ct.StateSpace:
    """The plant x' = rates(x, u) linearised at (x, u) (rad, rad/s; step in the same units)."""
    x, u = np.asarray(x, dtype=float), np.asarray(u, dtype=float)
    A = central_jacobian(lambda v: rates(v, u), x, step)
    B = central_jacobian(lambda v: rates(x, v), u, step)
    return _plant(A, B, state_names, control_names)


def plant_from_step(step_map: Callable[[np.ndarray, np.ndarray], np.ndarray], x: Sequence[float], u: Sequence[float],
                    dt_s: float, state_names: Sequence[str], control_names: Sequence[str],
                    step: float = 1e-5) -> ct.StateSpace:
    """The plant of a one-step map x_k+1 = step_map(x_k, u_k) of dt_s (s), linearised at (x, u) and turned into
    the continuous-time system whose exact discretisation with a held input it is (block matrix logarithm)."""
    x, u = np.asarray(x, dtype=float), np.asarray(u, dtype=float)
    A_d = central_jacobian(lambda v: step_map(v, u), x, step)
    B_d = central_jacobian(lambda v: step_map(x, v), u, step)
    n, m = B_d.shape
    block = np.block([[A_d, B_d], [np.zeros((m, n)), np.eye(m)]])
    continuous = np.real(logm(block)) / dt_s
    return _plant(continuous[:n, :n], continuous[:n, n:], state_names, control_names)


def with_input_lags(system: ct.StateSpace, taus: Sequence[float]) -> ct.StateSpace:
    """`system` behind a first-order lag 1/(tau s + 1) on each input whose tau (s) is > 0 (the others straight in):
    the lags' states (`lag_<input>`) follow the system's; inputs and outputs keep their names."""
    taus = np.asarray(taus, dtype=float)
    lagged = np.flatnonzero(taus > 0.0)
    if lagged.size == 0:
        return system
    m, nl = system.ninputs, lagged.size
    E = np.zeros((m, nl))  # the system's input j is lag state k's output
    E[lagged, np.arange(nl)] = 1.0
    F = np.diag((taus <= 0.0).astype(float))  # or the command itself
    rate = np.diag(1.0 / taus[lagged])
    A = np.block([[system.A, system.B @ E], [np.zeros((nl, system.nstates)), -rate]])
    B = np.vstack([system.B @ F, rate @ E.T])
    C = np.hstack([system.C, system.D @ E])
    return ct.ss(A, B, C, system.D @ F, inputs=system.input_labels, outputs=system.output_labels,
                 states=[*system.state_labels, *(f"lag_{str(system.input_labels[j])}" for j in lagged)])


def law_system(law: Callable[[np.ndarray, np.ndarray], np.ndarray], error: Callable[[np.ndarray], np.ndarray],
               x: Sequence[float], x_s: Sequence[float], state_names: Sequence[str], control_names: Sequence[str],
               step: float = 1e-6) -> ct.StateSpace:
    """The law u = law(x, x_s) with x_s' = error(x), linearised at (x, x_s): inputs the measured states, states
    x_s, outputs the controls."""
    x, x_s = np.asarray(x, dtype=float), np.asarray(x_s, dtype=float)
    K_x = central_jacobian(lambda v: law(v, x_s), x, step)
    K_s = central_jacobian(lambda v: law(x, v), x_s, step)
    E_x = central_jacobian(error, x, step)
    return ct.ss(np.zeros((x_s.size, x_s.size)), E_x, K_s, K_x, inputs=list(state_names),
                 outputs=[f"c_{c}" for c in control_names], states=[f"x_s{i}" for i in range(x_s.size)])


def _butterworth(corner_hz: float) -> ct.StateSpace:
    """The second-order Butterworth low-pass at corner_hz as a continuous system (the law's discrete one at the
    controller rate, whose bilinear warping is below 0.5 % at corners under a fiftieth of that rate)."""
    w = 2.0 * math.pi * corner_hz
    return ct.ss(ct.tf([w * w], [1.0, math.sqrt(2.0) * w, w * w]))


def _per_channel(one: ct.StateSpace | None, channels: int) -> tuple[np.ndarray, ...]:
    """(A, B, C, D) of `channels` independent copies of the SISO system `one` (the identity for None)."""
    if one is None:
        return np.zeros((0, 0)), np.zeros((0, channels)), np.zeros((channels, 0)), np.eye(channels)
    eye = np.eye(channels)
    return tuple(np.kron(eye, m) for m in (one.A, one.B, one.C, one.D))


def _filters(corner_hz: float, channels: int) -> tuple[np.ndarray, ...]:
    """(A, B, C, D) of `channels` independent Butterworth filters (the identity for corner_hz = 0)."""
    return _per_channel(_butterworth(corner_hz) if corner_hz > 0.0 else None, channels)


def indi_plant(plant: ct.StateSpace, period_s: float, order: int = 2) -> ct.StateSpace:
    """The plant as INDI measures it: outputs its states, their rates and its actuator positions. The sampled law
    reads at step k the position held since k - 1 and the rates it causes: both see the plant's input one more
    T_c/2 late than the hold's T_c/2 (a strictly proper Pade approximant of `order`, which also keeps the
    position's loop free of an algebraic loop); rates = A x + B u_read."""
    n, m = plant.nstates, plant.ninputs
    late = ct.ss(ct.tf(*ct.pade(period_s / 2.0, order, numdeg=order - 1))) if period_s > 0.0 else None
    Ad, Bd, Cd, Dd = _per_channel(late, m)
    nd = Ad.shape[0]
    A = np.block([[plant.A, np.zeros((n, nd))], [np.zeros((nd, n)), Ad]])
    B = np.vstack([plant.B, Bd])
    C = np.block([[np.eye(n), np.zeros((n, nd))], [plant.A, plant.B @ Cd], [np.zeros((m, n)), Cd]])
    D = np.vstack([np.zeros((n, m)), plant.B @ Dd, Dd])
    names = [str(s)[2:] for s in plant.state_labels]
    return ct.ss(A, B, C, D, inputs=plant.input_labels,
                 outputs=[*names, *(f"{s}_dot" for s in names), *(f"pos_{str(c)[2:]}" for c in plant.input_labels)],
                 states=[*plant.state_labels, *(f"read{i}" for i in range(nd))])


def indi_law_system(controller, command: np.ndarray, x: Sequence[float], x_s: Sequence[float],
                    xdot: Sequence[float], u0: Sequence[float], state_names: Sequence[str],
                    control_names: Sequence[str], step: float = 1e-6) -> ct.StateSpace:
    """The INDI law u = F u_0 + D(x)^-1 (nu(x, x_s) - F y_0''(x, dx/dt)) linearised at (x, x_s, dx/dt, u_0): inputs
    the measured states, their rates and the actuator positions (`indi_plant`'s outputs); states x_s and the
    filters' (F on the accelerations, and on the positions where synchronised); outputs the controls."""
    x, x_s = np.asarray(x, dtype=float), np.asarray(x_s, dtype=float)
    xdot, u0 = np.asarray(xdot, dtype=float), np.asarray(u0, dtype=float)
    n, m, c = x.size, x_s.size, u0.size
    y0 = controller.output_accelerations(x, xdot)

    def core(v):  # u of (x, x_s, y0 filtered, u0 filtered)
        x_, s_, y_, p_ = np.split(v, [n, n + m, n + 2 * m])
        _, nu, D = controller.error_dynamics(x_, command, s_)
        return controller.increment(p_, D, nu, y_)

    K = central_jacobian(core, np.concatenate([x, x_s, y0, u0]), step)
    K_x, K_s, K_y, K_u = np.split(K, [n, n + m, n + 2 * m], axis=1)
    E_x = central_jacobian(lambda v: controller.error_dynamics(v, command, x_s)[0], x, step)
    Y_x = central_jacobian(lambda v: controller.output_accelerations(v, xdot), x, step)
    Y_d = central_jacobian(lambda v: controller.output_accelerations(x, v), xdot, step)
    hz = controller.indi.filter_hz
    Ay, By, Cy, Dy = _filters(hz, m)
    Au, Bu, Cu, Du = _filters(hz if controller.indi.synchronised else 0.0, c)
    ny, nu_ = Ay.shape[0], Au.shape[0]
    zero = np.zeros
    A = np.block([[zero((m, m)), zero((m, ny)), zero((m, nu_))],
                  [zero((ny, m)), Ay, zero((ny, nu_))],
                  [zero((nu_, m)), zero((nu_, ny)), Au]])
    B = np.block([[E_x, zero((m, n)), zero((m, c))],
                  [By @ Y_x, By @ Y_d, zero((ny, c))],
                  [zero((nu_, n)), zero((nu_, n)), Bu]])
    C = np.hstack([K_s, K_y @ Cy, K_u @ Cu])
    D = np.hstack([K_x + K_y @ Dy @ Y_x, K_y @ Dy @ Y_d, K_u @ Du])
    return ct.ss(A, B, C, D, inputs=[*state_names, *(f"{s}_dot" for s in state_names),
                                     *(f"pos_{c_}" for c_ in control_names)],
                 outputs=[f"c_{c_}" for c_ in control_names],
                 states=[*(f"x_s{i}" for i in range(m)), *(f"f{i}" for i in range(ny + nu_))])


def hold_system(period_s: float, control_names: Sequence[str], order: int = 2) -> ct.StateSpace:
    """The controller's sample-and-hold as a delay of period_s / 2 per actuator (Pade approximant of `order`);
    the identity for period_s = 0."""
    names = dict(inputs=[f"c_{c}" for c in control_names], outputs=[f"u_{c}" for c in control_names])
    m = len(control_names)
    if period_s <= 0.0:
        return ct.ss([], [], [], np.eye(m), **names)
    return ct.ss(*_per_channel(ct.ss(ct.tf(*ct.pade(period_s / 2.0, order))), m), **names)


def _return_ratio(M: ct.StateSpace, i: int) -> ct.StateSpace:
    """L_i = -(the return from channel i's injection to channel i of M, the other channels of M closed)."""
    n = M.ninputs
    others = np.eye(n)
    others[i, i] = 0.0
    closed = ct.feedback(M, ct.ss([], [], [], others), sign=1)
    return -ct.ss(closed.A, closed.B[:, [i]], closed.C[[i], :], closed.D[[i]][:, [i]])


@dataclass(frozen=True)
class LinearLoop:
    """The loop at one operating point: plant (controls -> measured states), law (measured states -> controls,
    states x_s) and hold (law's controls -> plant's controls), as python-control systems."""

    plant: ct.StateSpace
    law: ct.StateSpace
    hold: ct.StateSpace
    state_names: tuple[str, ...]
    control_names: tuple[str, ...]

    def input_return(self) -> ct.StateSpace:
        """M = K H P: from the controls at the plant to the law's controls (all loops broken)."""
        return self.law * self.plant * self.hold

    def output_return(self) -> ct.StateSpace:
        """M = P H K: from the states the law reads to the plant's states (all loops broken)."""
        return self.plant * self.hold * self.law

    def broken_loops(self) -> dict[str, ct.StateSpace]:
        """Loop name ('input:<control>', 'output:<state>') -> L_i, negative-feedback convention."""
        loops = {}
        for kind, M, names in (("input", self.input_return(), self.control_names),
                               ("output", self.output_return(), self.state_names)):
            for i, name in enumerate(names):
                loops[f"{kind}:{name}"] = _return_ratio(M, i)
        return loops

    def closed_loop_poles(self) -> np.ndarray:
        """The poles of the loop with every channel closed (1/s)."""
        M = self.input_return()
        return np.linalg.eigvals(ct.feedback(M, ct.ss([], [], [], np.eye(M.ninputs)), sign=1).A)

    def stable(self) -> bool:
        """True where every closed-loop pole has a negative real part."""
        poles = self.closed_loop_poles()
        return not poles.size or float(np.max(poles.real)) < _UNSTABLE


@dataclass(frozen=True)
class LoopMargins:
    """Classical and disk margins of one broken loop. Gain margins as the factors (> 1) the loop gain may be
    lowered (low) or raised (high) by before instability (inf where no limit); phase margin in rad at the
    crossover (rad/s) where it is smallest; delay margin (s) the smallest phase margin / frequency over all
    crossovers; the disk margin's gain (a factor, symmetric in dB) and phase (rad) margins."""

    gain_low: float
    gain_high: float
    phase_rad: float
    crossover_rad_s: float
    delay_s: float
    disk_gain: float
    disk_phase_rad: float

    def row(self, t_s: float, loop: str) -> dict[str, float | str]:
        """The margins.csv row: dB and degrees."""
        return {"t_s": t_s, "loop": loop, "gain_margin_low_db": _db(self.gain_low),
                "gain_margin_high_db": _db(self.gain_high), "phase_margin_deg": math.degrees(self.phase_rad),
                "crossover_rad_s": self.crossover_rad_s, "delay_margin_s": self.delay_s,
                "disk_gain_margin_db": _db(self.disk_gain), "disk_phase_margin_deg": math.degrees(self.disk_phase_rad)}


def _db(factor: float) -> float:
    return math.inf if math.isinf(factor) else float("nan") if math.isnan(factor) else 20.0 * math.log10(factor)


_UNSTABLE_MARGINS = LoopMargins(*(float("nan"),) * 7)


#: a crossover stability_margins finds must hold on the state-space frequency response to this (relative): found
#: from the transfer function's polynomials, a loop with a nearly cancelling pole and zero at the origin (the integral
#: state of a saturated control) gets crossovers at 1e-12 rad/s where |L| is 1e-14, with delay margins of 1e12 s
_CONFIRM = 1e-3


def _confirmed(L: ct.StateSpace, margins: np.ndarray, w: np.ndarray, holds: Callable[[complex], bool]):
    """(margins, w) of the crossovers at w (rad/s) where L(jw), from the state space, `holds`."""
    with warnings.catch_warnings():  # at w = 0 a loop with an integrator is singular: L(0) = inf, which holds nothing
        warnings.simplefilter("ignore", RuntimeWarning)
        keep = np.array([bool(np.isfinite(f) and f >= 0.0 and holds(complex(L(1j * f)))) for f in w], dtype=bool)
    return margins[keep], w[keep]


def loop_margins(L: ct.StateSpace, omega: np.ndarray = DEFAULT_OMEGA) -> LoopMargins:
    """The margins of the SISO loop transfer L (negative feedback) whose closed loop L/(1+L) is stable.

    From control.stability_margins(returnall=True): every phase crossover's gain margin gm (gm > 1: an increase
    limit, gm < 1: a reduction limit 1/gm; beyond 100 dB either way taken as none: there |L| is the round-off of
    modes the break leaves uncontrollable), every gain crossover's phase margin pm (the margin is the smallest
    |pm|: a phase lead reaches -1 too), the delay margin min (pm mod 2 pi) / w; from control.disk_margins (skew 0,
    balanced) the disk margin over `omega` (rad/s)."""
    with np.errstate(over="ignore"):  # the polynomials of a loop with filter states overflow far past crossover
        tf = ct.tf(L)
        gm, pm, _, wpc, wgc, _ = (np.atleast_1d(np.asarray(v, dtype=float))
                                  for v in ct.stability_margins(tf, returnall=True))
    gm, wpc = _confirmed(L, gm, wpc, lambda l: abs(l.imag) <= _CONFIRM * abs(l) and l.real < 0.0)
    pm, wgc = _confirmed(L, pm, wgc, lambda l: abs(abs(l) - 1.0) <= _CONFIRM)
    gm = gm[np.isfinite(gm) & (gm > 1.0 / _NOISE_GAIN) & (gm < _NOISE_GAIN)]
    up, down = gm[gm > 1.0], gm[gm < 1.0]
    gain_high = float(up.min()) if up.size else math.inf
    gain_low = float(1.0 / down.max()) if down.size else math.inf
    keep = np.isfinite(pm) & np.isfinite(wgc) & (wgc > 0.0)
    pm, wgc = np.radians(pm[keep]), wgc[keep]
    if pm.size:  # a rotation either way reaches -1 at |pm|; a delay only lags: pm mod 2 pi
        k = int(np.argmin(np.abs(pm)))
        phase, crossover = float(abs(pm[k])), float(wgc[k])
        delay = float(np.min(np.mod(pm, 2 * math.pi) / wgc))
    else:
        phase, crossover, delay = math.inf, float("nan"), math.inf
    disk_db, disk_deg = _smallest_disk_margins(L, np.asarray(omega, dtype=float))
    return LoopMargins(gain_low, gain_high, phase, crossover, delay, 10.0 ** (float(disk_db) / 20.0),
                       math.radians(float(disk_deg)))


#: the disk margins are taken on every COARSE_EVERY-th point of the grid first, then on every point beside each
#: dip (local minimum) of that coarse curve
COARSE_EVERY = 4


def _smallest_disk_margins(L: ct.StateSpace, omega: np.ndarray) -> tuple[float, float]:
    """control.disk_margins' worst-case (gain dB, phase deg) of the SISO loop L over `omega`, from fewer frequency
    responses: every COARSE_EVERY-th point, then every point of `omega` between the coarse neighbours of each
    local minimum of the coarse disk margin. It is the whole grid's answer unless the grid's smallest margin lies
    in a dip so narrow that no coarse point falls on its slopes (narrower than about COARSE_EVERY points; a
    little over a fourth of the frequency responses; tests/test_margins.py checks the report's loops)."""
    n = len(omega)
    coarse = np.unique(np.r_[np.arange(0, n, COARSE_EVERY), n - 1])
    if len(coarse) < 3 or len(coarse) == n:
        _, gain, phase = ct.disk_margins(L, omega)
        return float(gain), float(phase)
    disk, gain, phase = ct.disk_margins(L, omega[coarse], returnall=True)
    padded = np.r_[np.inf, disk, np.inf]
    dips = np.flatnonzero((padded[1:-1] <= padded[:-2]) & (padded[1:-1] <= padded[2:]) & np.isfinite(disk))
    near = np.unique(np.concatenate([np.arange(coarse[max(k - 1, 0)], coarse[min(k + 1, len(coarse) - 1)] + 1)
                                     for k in dips]))
    near = np.setdiff1d(near, coarse)
    if near.size:
        _, more_gain, more_phase = ct.disk_margins(L, omega[near], returnall=True)
        gain, phase = np.r_[gain, more_gain], np.r_[phase, more_phase]
    return float(np.min(gain)), float(np.min(phase))


def margins_rows(loop: LinearLoop, t_s: float, omega: np.ndarray = DEFAULT_OMEGA) -> list[dict[str, float | str]]:
    """The margins.csv rows of every broken loop at one operating point (all NaN where the closed loop is
    unstable there: margins of an unstable loop mean nothing)."""
    stable = loop.stable()
    return [(loop_margins(L, omega) if stable else _UNSTABLE_MARGINS).row(t_s, name)
            for name, L in loop.broken_loops().items()]


def multi_loop_disk_margins(loop: LinearLoop, omega: np.ndarray = DEFAULT_OMEGA) -> dict[str, tuple[float, float]] | None:
    """Disk margins of all inputs at once and of all outputs at once (simultaneous, independent perturbations in
    every channel: control.disk_margins of the MIMO loop, SLICOT's ab13md): {'inputs': (gain dB, phase deg),
    'outputs': ...}; None without slycot."""
    if not slycot_available():
        return None
    out = {}
    for kind, M in (("inputs", loop.input_return()), ("outputs", loop.output_return())):
        _, gain_db, phase_deg = ct.disk_margins(-M, np.asarray(omega, dtype=float))
        out[kind] = (float(gain_db), float(phase_deg))
    return out


def smallest_margins(rows: Sequence[dict]) -> dict[str, tuple[float, str]]:
    """Per margin column the smallest value over `rows` and the 't_s loop' it occurs at (NaN rows: unstable)."""
    out = {}
    for column in ("gain_margin_low_db", "gain_margin_high_db", "phase_margin_deg", "delay_margin_s",
                   "disk_gain_margin_db", "disk_phase_margin_deg"):
        values = [(float(r[column]), f"{r['loop']} at t = {r['t_s']:g} s") for r in rows]
        nan = [v for v in values if math.isnan(v[0])]
        out[column] = nan[0] if nan else min(values, key=lambda v: v[0]) if values else (math.inf, "")
    return out


def requirement_holds(rows: Sequence[dict], gain_db: float = REQUIRED_GAIN_DB, phase_deg: float = REQUIRED_PHASE_DEG) -> bool:
    """True where every loop has both gain margins >= gain_db and a phase margin >= phase_deg (MIL-F-9490D)."""
    return all(r["gain_margin_low_db"] >= gain_db and r["gain_margin_high_db"] >= gain_db
               and r["phase_margin_deg"] >= phase_deg for r in rows)


def double_integrator_loop(k1: float, k0: float, h: float, channels: int = 3, period_s: float = 0.0,
                           law: str = "decoupling", r: float = 1.0, q: float = 1.0) -> LinearLoop:
    """The loop of y_i'' = u_i (a double integrator per channel) under the harness's law (control.law with a
    general output map: chain (y_i, y_i'), a = 0, D = I), linearised at rest: the closed-form test case."""
    from ..control.law import ControllerSettings, PredictiveController

    class DoubleIntegrators:
        names = tuple(f"y{i + 1}" for i in range(channels))
        relative_degrees = (2,) * channels

        def lie(self, x):
            x = np.asarray(x, dtype=float)
            return x.reshape(channels, 2), np.zeros(channels), np.eye(channels)

    eye = tuple(tuple(float(i == j) for j in range(channels)) for i in range(channels))
    settings = ControllerSettings(h=h, Q=tuple(tuple(q * v for v in row) for row in eye),
                                  R=tuple(tuple(r * v for v in row) for row in eye), gains=((k0, k1),) * channels, law=law)
    controller = PredictiveController(DoubleIntegrators(), settings, period_s or 1e-3)
    command = np.zeros((channels, 3))
    states = tuple(n for i in range(channels) for n in (f"y{i + 1}", f"y{i + 1}_dot"))
    controls = tuple(f"u{i + 1}" for i in range(channels))
    A = np.kron(np.eye(channels), [[0.0, 1.0], [0.0, 0.0]])
    B = np.kron(np.eye(channels), [[0.0], [1.0]])
    law_map, error = _controller_maps(controller, command)
    return LinearLoop(_plant(A, B, states, controls),
                      law_system(law_map, error, np.zeros(2 * channels), np.zeros(channels), states, controls),
                      hold_system(period_s, controls), states, controls)


def linearisable(controller) -> bool:
    """Whether the margins can linearise `controller` as the static map u = K(x, x_s; y_c), x_s' = e: it offers
    settable integral states `x_s` (one per output, the period times the sum of the errors so far) and
    `control(x, command) -> (u, e)`, which does not advance them."""
    return hasattr(controller, "x_s") and callable(getattr(controller, "control", None))


def _controller_maps(controller, command: np.ndarray) -> tuple[Callable, Callable]:
    """(u(x, x_s), e(x)) of a controller with `x_s` and `control(x, command) -> (u, e)` (PredictiveController), the
    command frozen."""

    def law(x, x_s):
        controller.x_s = x_s
        return controller.control(x, command)[0]

    def error(x):
        return controller.control(x, command)[1]

    return law, error


@dataclass(frozen=True)
class MarginsResult:
    """The margins of a scenario: rows (MARGIN_COLUMNS) per operating point and loop; per point (labelled 'trim'
    or 't = T s') its time (s), linear loop, stability and multi-loop disk margins (None without slycot); how the
    loop was modelled."""

    name: str
    point_rows: dict[str, list[dict]]
    times: dict[str, float]
    loops: dict[str, LinearLoop]
    multi_loop: dict[str, dict | None]
    stable: dict[str, bool]
    notes: dict[str, str] = field(default_factory=dict)

    @property
    def rows(self) -> list[dict]:
        """Every point's rows, in order."""
        return [row for rows in self.point_rows.values() for row in rows]


def point_label(t: float | None) -> str:
    """'trim' for None, else 't = T s'."""
    return "trim" if t is None else f"t = {t:g} s"


def _operating_points(scenario, times: Sequence[float | None]):
    """(t, x, x_s, command, air) per requested time (None: the trim with the command at its initial value)."""
    from ..aircraft.names import STATE_NAMES
    from ..sim.build import build_simulation

    simulation, x0 = build_simulation(scenario)
    controller = simulation.controller
    if scenario.controller.law != "indi" and not linearisable(controller):
        simulation.plant.close()
        raise UserError(f"margins: controller.law = {scenario.controller.law!r} is not linearised: a law is where it "
                        "offers x_s (its integral states) and control(x, command) -> (u, e), as predictive and "
                        "decoupling do (docs: Your own law)")
    period = controller.period_s
    m = len(controller.output_map.names)
    trim = simulation.plant.trim_state()
    points = {}
    flown = [t for t in times if t is not None]
    if None in times:
        points[None] = (0.0, np.asarray(trim, dtype=float), np.zeros(m),
                        simulation.command.evaluate([0.0], 2)[0], _air(simulation.plant, trim))
    if flown:
        for t in flown:
            if not (math.isfinite(t) and 0.0 <= t <= scenario.duration_s):
                raise MarginsError(f"--at {t:g}: outside the run (0 to {scenario.duration_s:g} s)")
        steps = [int(round(t / period)) for t in flown]
        result = simulation.run(x0, name=scenario.name)
        rows = len(result.column("t"))
        for t, k in zip(flown, steps):
            if k >= rows:
                raise MarginsError(f"--at {t:g}: the run stopped ({result.status}) at t = {(rows - 1) * period:g} s")
            x = np.array([result.column(n)[k] for n in STATE_NAMES])
            errors = np.column_stack([result.column(f"{o}_err") for o in controller.output_map.names])
            x_s = period * errors[:k].sum(axis=0)
            air = (result.column("V_fps")[k], result.column("qbar_psf")[k])
            points[t] = (k * period, x, x_s, simulation.command.evaluate([k * period], 2)[0], air)
    return simulation, points


def _air(plant, x) -> tuple[float, float]:
    plant.reset(x)
    air = plant.air_data()
    return air.V_fps, air.qbar_psf


def scenario_margins(scenario, times: Sequence[float | None] = (None,), omega: np.ndarray = DEFAULT_OMEGA,
                     pade_order: int = 2) -> MarginsResult:
    """The margins of `scenario`'s loop at the trim (None in `times`) and at frozen points t (s) of its run."""
    from ..aircraft.names import CONTROL_NAMES, STATE_NAMES
    from ..plants.paper import PaperPlant
    from ..sim.build import build_simulation

    indi = scenario.controller.law == "indi"
    simulation, points = _operating_points(scenario, times)
    controller, plant = simulation.controller, simulation.plant
    taus = [scenario.plant.actuator_lag_s.get(c, 0.0) for c in CONTROL_NAMES]
    if any(taus):  # the lags are linear: the plant is linearised without them, and they are put before it exactly
        plant.close()
        plant = build_simulation(scenario.with_overrides(["plant.actuator_lag_s={}"]))[0].plant
    scheduled = hasattr(controller.output_map, "update_air_data")
    loops, rows, multi, stable, stamps = {}, {}, {}, {}, {}
    try:
        for key in times:
            t, x, x_s, command, (V, qbar) = points[key]
            if scheduled:  # the design model at the operating point's air data, frozen
                controller.output_map.update_air_data(V, qbar)
            if indi:  # the control in force: Eq. (19)'s on the design model (INDI's where it is the truth)
                chain, a, D = controller.output_map.lie(x)
                u = np.linalg.solve(D, controller.error_dynamics(x, command, x_s)[1] - a)
            else:
                controller.x_s = x_s
                u = controller.control(x, command)[0]
            if isinstance(plant, PaperPlant):
                rates = plant.model.xdot
                linear_plant = plant_from_rates(rates, x, u, STATE_NAMES, CONTROL_NAMES)
            else:
                step_map = _step_map(plant)
                rates = lambda x_, u_: (step_map(x_, u_) - x_) / plant.dt_s  # noqa: E731
                linear_plant = plant_from_step(step_map, x, u, plant.dt_s, STATE_NAMES, CONTROL_NAMES)
            if indi:  # it measures the plant's rates and its actuator positions (the controls in force)
                law = indi_law_system(controller, command, x, x_s, np.asarray(rates(x, u)), u, STATE_NAMES,
                                      CONTROL_NAMES)
                linear_plant = indi_plant(linear_plant, controller.period_s, pade_order)
            else:
                law = law_system(*_controller_maps(controller, command), x, x_s, STATE_NAMES, CONTROL_NAMES)
            linear_plant = with_input_lags(linear_plant, taus)  # INDI measures the lagged positions
            loop = LinearLoop(linear_plant, law, hold_system(controller.period_s, CONTROL_NAMES, pade_order),
                              STATE_NAMES, CONTROL_NAMES)
            label = point_label(key)
            stamps[label], loops[label], stable[label] = t, loop, loop.stable()
            rows[label] = margins_rows(loop, t, omega)
            multi[label] = multi_loop_disk_margins(loop, omega) if stable[label] else None
    except UserError:
        raise
    except Exception as exc:  # noqa: BLE001 - a user's law that breaks the protocol: which and why, in one line
        if scenario.controller.law in LINEARISED_LAWS:
            raise
        raise UserError(f"margins: controller.law = {scenario.controller.law!r}: setting x_s or calling control(x, "
                        f"command) failed ({type(exc).__name__}: {' '.join(str(exc).split())[:200]})") from None
    finally:
        plant.close()
    notes = {"plant": "rates (central differences)" if isinstance(plant, PaperPlant) else
             f"one plant step of {plant.dt_s:g} s (central differences, block matrix logarithm)",
             "hold": f"delay T_c/2 = {controller.period_s / 2:g} s per actuator, Pade order {pade_order}",
             "law": scenario.controller.law}
    if any(taus):
        notes["lags"] = "first-order lag before the actuator: " + ", ".join(
            f"{c} tau = {tau:g} s" for c, tau in zip(CONTROL_NAMES, taus) if tau)
    if indi:
        notes["indi"] = (f"measured rates A x + B u_read and positions u_read of the linear plant, u_read a further "
                         f"T_c/2 late (the position held since the last step); filter "
                         f"{controller.indi.filter_hz:g} Hz as its continuous Butterworth twin"
                         f"{', on the positions too' if controller.indi.synchronised else ''}")
    return MarginsResult(scenario.name, rows, stamps, loops, multi, stable, notes)


#: the plant steps from a fresh instance before the one whose increment is the step map (`_step_map`)
_SETTLING_STEPS = 2


def _step_map(plant) -> Callable[[np.ndarray, np.ndarray], np.ndarray]:
    """(x, u) -> x + the increment of one plant step at x with u held, taken after _SETTLING_STEPS steps from a
    fresh plant at x: JSBSim's Adams-Bashforth rate integrator starts from the initial condition's derivatives (of
    its controls), so the first step after a reset weighs a control change by 1.5, and a plant without refreshed
    derivatives shows it a frame late; the increment of the third step has neither (to O(dt^2))."""

    def step(x, u):
        plant.reset(x, u)  # actuators at u: from trim, a rate-limited one would still be slewing, deaf to u
        plant.step(u, _SETTLING_STEPS)
        before = np.asarray(plant.state(), dtype=float)
        plant.step(u, 1)
        return x + (np.asarray(plant.state(), dtype=float) - before)

    return step
