"""The fast path of `Simulation.run`: the compiled step kernel (`control.kernel`) on every plant.

The paper plant runs the whole loop in one compiled call; a JSBSim plant makes one compiled call per
controller step between reading its 13 properties through bound node getters and writing its 3 controls.
`supports` says why a configuration is left to the reference loop (the readable oracle).
"""

from __future__ import annotations

import itertools
import math
import time
from collections import namedtuple
from typing import TYPE_CHECKING

import numpy as np

from ..aircraft.flight_condition import DERIVATIVE_NAMES
from ..aircraft.outputs import AircraftOutputs, ScheduledAircraftOutputs
from ..control.law import PredictiveController
from ..plants.jsbsim_full import SPEED_HOLD_KI, SPEED_HOLD_KP, FullJSBSimPlant
from ..plants.jsbsim_plant import JSBSimPlant, refresh_derivatives
from ..plants.paper import PaperPlant

if TYPE_CHECKING:
    from .loop import Simulation

__all__ = ["supports", "run_kernel"]

_Work = namedtuple("_Work", "chain a D f g w H b sol")
_Prediction = namedtuple("_Prediction", "bias x_hat x_model x_now f u_new e_measured")
_Run = namedtuple("_Run", "x air u u_prev phi_state period commands base sched d index k0 k1 x_s h q R flags lo hi "
                          "combos limits3 work e history")


def supports(simulation: "Simulation") -> str:
    """'' if the compiled kernel flies this loop, else why the reference loop does."""
    controller, plant = simulation.controller, simulation.plant
    if not isinstance(controller, PredictiveController):
        return "a controller other than PredictiveController"
    output_map = controller.output_map
    if type(output_map) not in (AircraftOutputs, ScheduledAircraftOutputs) or len(output_map.names) != 3:
        return "an output map other than three aircraft outputs"
    if not controller._diagonal or (controller._R is not None and np.count_nonzero(
            np.array(controller._R) - np.diag(np.diag(controller._R)))):
        return "a full Q or R"
    if type(plant) not in (PaperPlant, JSBSimPlant, FullJSBSimPlant):  # the kernel knows these plants' steps
        return f"plant {type(plant).__name__}"
    return ""


def _combos(lo, hi) -> np.ndarray:
    """The active sets of box_qp.solve_box_qp, in its order."""
    choices = [[0] + ([-1] if math.isfinite(lo[i]) else []) + ([1] if math.isfinite(hi[i]) else []) for i in range(3)]
    combos = sorted(itertools.product(*choices), key=lambda c: sum(1 for s in c if s))
    return np.array(combos, dtype=np.int64).reshape(-1, 3)


def _parameters(model) -> np.ndarray:
    from ..control.kernel import design_parameters

    return design_parameters(model)


def _arrays(simulation: "Simulation", commands: np.ndarray, history: np.ndarray) -> _Run:
    controller = simulation.controller
    settings = controller.settings
    output_map = controller.output_map
    model = output_map.model
    fc = model.fc
    limits = settings.limits
    lo = np.array([b[0] for b in limits] if limits else [-np.inf] * 3)
    hi = np.array([b[1] for b in limits] if limits else [np.inf] * 3)
    limit_mode = 0 if limits is None else (1 if settings.limit_mode == "clip" else 2)
    decoupling = 1 if settings.law == "decoupling" else 0
    R = np.array(controller._R_or_zero, dtype=float)
    scheduled = isinstance(output_map, ScheduledAircraftOutputs)
    work = _Work(np.empty((3, 2)), np.empty(3), np.empty((3, 3)), np.empty(7), np.empty(7), np.empty(3),
                 np.empty((3, 3)), np.empty(3), np.empty(3))
    departure = simulation.departure
    return _Run(
        x=np.empty(7), air=np.empty(5), u=np.zeros(3), u_prev=np.zeros(3), phi_state=np.zeros(2),
        period=np.array([controller.period_s]), commands=commands,
        base=np.array([fc.derivatives[n] for n in DERIVATIVE_NAMES]),
        sched=np.array([1.0 if scheduled else 0.0, fc.qbar_psf, fc.V_fps, fc.g_fps2]),
        d=_parameters(model), index=np.array(output_map.index, dtype=np.int64),
        k0=np.array([row[0] for row in settings.gains]), k1=np.array([row[1] for row in settings.gains]),
        x_s=np.zeros(3), h=np.array([settings.h]), q=np.array(controller._q_diag, dtype=float), R=R,
        flags=np.array([0, decoupling, limit_mode], dtype=np.int64), lo=lo, hi=hi, combos=_combos(lo, hi),
        limits3=np.array([departure.alpha_rad, departure.beta_rad, departure.theta_rad]), work=work, e=np.zeros(3),
        history=history)


def run_kernel(simulation: "Simulation", x0, commands: np.ndarray, history: np.ndarray) -> tuple[int, int, float]:
    """Fly the loop with the kernel into `history`: (rows, stop code, seconds spent compiling)."""
    from ..control import kernel

    compiled_before = kernel.compiled_count()
    started = time.perf_counter()
    s = _arrays(simulation, commands, history)
    plant = simulation.plant
    n, n_sub = simulation.n_periods, simulation.n_sub
    if isinstance(plant, PaperPlant):
        fc = plant.fc
        rows, code = kernel.paper_run(n, n_sub, plant.dt_s, s.period[0], np.array(x0, dtype=float), _parameters(plant.model),
                                      np.array([fc.V_fps, fc.qbar_psf, fc.mach, fc.altitude_ft]), commands, s.d, s.base,
                                      s.sched, s.index, s.k0, s.k1, s.h[0], s.q, s.R, s.flags[1], s.flags[2], s.lo, s.hi,
                                      s.combos, s.limits3, s.work, history)
    elif getattr(plant, "input_delay", "refresh") == "predict":
        rows, code = _run_jsbsim_predicted(plant, x0, n, n_sub, s, kernel)
    else:
        rows, code = _run_jsbsim(plant, x0, n, n_sub, s, kernel.step_jsbsim)
    compiling = time.perf_counter() - started if kernel.compiled_count() > compiled_before else 0.0
    return rows, code, compiling


def _bind(plant: JSBSimPlant, x0, s: _Run):
    """Reset the plant at x0 and return its bound node getters (7 states, 6 air data) and control setters."""
    plant.reset(x0)
    s.phi_state[0] = s.phi_state[1] = float(x0[5])
    return (tuple(node.get_double_value for node in plant._state_nodes),
            tuple(node.get_double_value for node in plant._air_nodes),
            tuple(node.set_double_value for node in plant._control_nodes))


def _run_jsbsim(plant: JSBSimPlant, x0, n: int, n_sub: int, s: _Run, step) -> tuple[int, int]:
    (g0, g1, g2, g3, g4, g5, g6), (a0, a1, a2, a3, a4, a5), (w0, w1, w2) = _bind(plant, x0, s)
    fdm = plant.fdm
    run = fdm.run
    u, flags = s.u, s.flags
    full = isinstance(plant, FullJSBSimPlant)
    t0, t1, t2 = plant.trim_surfaces if full else (0.0, 0.0, 0.0)
    refresh = plant.refresh_derivatives
    speed_hold = full and plant.throttle_policy == "speed-hold"
    for k in range(n + 1):
        code = step(k, g0(), g1(), g2(), g3(), g4(), g5(), g6(), a0(), a1(), a2(), a3(), a4(), a5(), s)
        if code:
            return k + 1, code
        if k == n:
            break
        if full:
            w0(t0 + u[0])
            w1(t1 + u[1])
            w2(t2 + u[2])
        elif k == 0 or flags[0]:
            w0(u[0])
            w1(u[1])
            w2(u[2])
            if refresh:
                refresh_derivatives(fdm)
        if speed_hold:
            _speed_hold_steps(plant, n_sub)
        else:
            for _ in range(n_sub):
                run()
    return n + 1, 0


def _run_jsbsim_predicted(plant: JSBSimPlant, x0, n: int, n_sub: int, s: _Run, kernel) -> tuple[int, int]:
    """The input delay removed by prediction instead of a second, zero-length step per control change: u(k) is
    computed from the state predicted one plant step ahead (design model plus the last prediction error) and
    written before the last run() of the period before, so JSBSim's derivatives at x(k) already use it."""
    (g0, g1, g2, g3, g4, g5, g6), (a0, a1, a2, a3, a4, a5), (w0, w1, w2) = _bind(plant, x0, s)
    fdm = plant.fdm
    run = fdm.run
    u = s.u
    pred = _Prediction(np.zeros(7), np.zeros(7), np.zeros(7), np.zeros(7), np.zeros(7), np.zeros(3), np.zeros(3))
    code = kernel.step_jsbsim(0, g0(), g1(), g2(), g3(), g4(), g5(), g6(), a0(), a1(), a2(), a3(), a4(), a5(), s)
    if code:
        return 1, code
    pred.x_model[:] = s.x
    w0(u[0])
    w1(u[1])
    w2(u[2])
    refresh_derivatives(fdm)  # once, so that the first period already uses u(0)
    predict, measure, dt = kernel.predict_control, kernel.measure_jsbsim, plant.dt_s
    for k in range(1, n + 1):
        for _ in range(n_sub - 1):
            run()
        if not predict(k, g0(), g1(), g2(), g3(), g4(), g5(), g6(), s, pred, dt):
            run()
            measure(k, g0(), g1(), g2(), g3(), g4(), g5(), g6(), a0(), a1(), a2(), a3(), a4(), a5(), s, pred)
            return k + 1, 2
        w0(u[0])
        w1(u[1])
        w2(u[2])
        run()
        code = measure(k, g0(), g1(), g2(), g3(), g4(), g5(), g6(), a0(), a1(), a2(), a3(), a4(), a5(), s, pred)
        if code:
            return k + 1, code
    return n + 1, 0


def _speed_hold_steps(plant: FullJSBSimPlant, n_steps: int) -> None:
    """FullJSBSimPlant.step's PI speed hold, one throttle update per plant step."""
    run, vt, V_ref, trim_throttle, dt = plant.fdm.run, plant._vt, plant._V_ref, plant.trim.throttle, plant.dt_s
    for _ in range(n_steps):
        error = (V_ref - vt.get_double_value()) / V_ref
        command = trim_throttle + SPEED_HOLD_KP * error + SPEED_HOLD_KI * plant._integral
        if 0.0 < command < 1.0:
            plant._integral += error * dt
        plant._set_throttle(min(max(command, 0.0), 1.0))
        run()
