"""The zero-dynamics cost (controller.zero_dynamics): the stacked minimiser against scipy (free and within box
limits, with the KKT conditions), q = 0 bit for bit Eq. (12), and alpha limiting on A1.2."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import minimize

from jsb_npc import load_case
from jsb_npc.aircraft.flight_condition import load_flight_condition
from jsb_npc.aircraft.model import parameters
from jsb_npc.cli import main
from jsb_npc.control.oracle import minimise
from jsb_npc.control.zero_dynamics import ZeroDynamicsCost, stacked
from jsb_npc.sim.build import build_simulation, run_scenario

H = 0.1


def _problem(seed: int):
    rng = np.random.default_rng(seed)
    d = parameters(load_flight_condition("FC2"))
    x = np.array([0.3, 0.2, -0.1, 0.15, 0.02, 0.4, 0.2]) * rng.uniform(0.5, 1.5, 7)
    D, w = rng.normal(size=(3, 3)) * 5, rng.normal(size=3)
    Q, R = np.diag(rng.uniform(1, 100, 3)), np.diag(rng.uniform(0.1, 2, 3))
    cost = ZeroDynamicsCost((3,), (float(rng.uniform(1, 1000)),), ((0.0, (0.05,)),))
    return x, d, D, w, Q, R, cost


def _J(u, x, d, D, w, Q, R, cost):
    """The cost written out: s(t+h) = w + h D u, eta(t+h) - eta_c = v + h G u."""
    G, v = cost.terms(x, d, H, 0.0)
    s, eta = w + H * D @ u, v + H * G @ u
    return 0.5 * (s @ Q @ s + eta @ np.diag(cost.q) @ eta + u @ R @ u)


@pytest.mark.parametrize("seed", range(8))
def test_the_stacked_closed_form_is_the_minimiser(seed):
    x, d, D, w, Q, R, cost = _problem(seed)
    u = minimise(*stacked(D, w, Q, cost, x, d, H, 0.0)[:2], stacked(D, w, Q, cost, x, d, H, 0.0)[2], R, H, False,
                 None, "clip")
    best = minimize(_J, np.zeros(3), args=(x, d, D, w, Q, R, cost), method="BFGS", options={"gtol": 1e-12})
    assert np.allclose(u, best.x, rtol=1e-6, atol=1e-9)


@pytest.mark.parametrize("seed", range(8))
def test_within_box_limits_it_is_the_constrained_minimiser_and_satisfies_kkt(seed):
    x, d, D, w, Q, R, cost = _problem(seed)
    D_aug, w_aug, Q_aug = stacked(D, w, Q, cost, x, d, H, 0.0)
    free = minimise(D_aug, w_aug, Q_aug, R, H, False, None, "clip")
    limits = tuple((-0.5 * abs(v) - 1e-3, 0.5 * abs(v) + 1e-3) for v in free)  # every bound binds or nearly
    u = minimise(D_aug, w_aug, Q_aug, R, H, False, limits, "exact")
    best = minimize(_J, np.zeros(3), args=(x, d, D, w, Q, R, cost), method="L-BFGS-B", bounds=limits,
                    options={"ftol": 1e-15, "gtol": 1e-12})
    assert _J(u, x, d, D, w, Q, R, cost) <= best.fun + 1e-9
    grad = R @ u + H * D_aug.T @ Q_aug @ (w_aug + H * D_aug @ u)  # KKT: inside, the gradient vanishes; at a bound
    for i, (lo, hi) in enumerate(limits):  # it points outward
        if lo + 1e-9 < u[i] < hi - 1e-9:
            assert abs(grad[i]) < 1e-7
        elif u[i] <= lo + 1e-9:
            assert grad[i] >= -1e-7
        else:
            assert grad[i] <= 1e-7


def test_q_zero_is_eq12_bit_for_bit():
    plain = load_case("A1.2").with_overrides(["duration_s=1"])
    zero = plain.with_overrides(["controller.zero_dynamics.q=0", "controller.zero_dynamics.states=['alpha']"])
    assert zero.to_dict() == plain.to_dict()  # the same scenario, so the same run id and folder
    assert np.array_equal(run_scenario(zero).data, run_scenario(plain).data)


def test_the_controller_minimises_its_own_cost():
    scenario = load_case("A1.2").with_overrides(["controller.zero_dynamics.q=500"])
    simulation, x0 = build_simulation(scenario)
    controller = simulation.controller
    assert controller.compiled is not None and controller.compiled.zd_q.tolist() == [500.0]  # the compiled law's
    command = simulation.command.evaluate(np.array([0.5]), 2)[0]
    x = np.array(x0) + np.radians([5, 3, -2, 4, 1, 10, 5])
    u, _ = controller.control(x, command)
    rng = np.random.default_rng(0)
    J = controller.cost(x, command, u)
    assert all(controller.cost(x, command, u + rng.normal(scale=1e-3, size=3)) > J for _ in range(20))


def test_a_weight_on_alpha_trades_peak_alpha_for_tracking():
    """A1.2 takes alpha to 32 deg; a growing weight on alpha(t+h) - alpha_trim lowers the peak and raises the
    tracking errors (measured: q 0: 31.95 deg, 0.02 deg; 1e3: 31.62, 0.49; 1e4: 28.69, 3.1)."""
    peaks, errors = [], []
    for q in (0.0, 1e3, 1e4):
        result = run_scenario(load_case("A1.2").with_overrides([f"controller.zero_dynamics.q={q}"]))
        assert result.status == "ok"
        peaks.append(math.degrees(np.max(result.column("alpha"))))
        errors.append(max(result.metrics["e_max_deg"].values()))
    assert peaks[0] > peaks[1] > peaks[2] and peaks[0] - peaks[2] > 2.0
    assert errors[0] < errors[1] < errors[2]


@pytest.mark.parametrize("setting, words", [
    ("controller.zero_dynamics.states=['gamma']", "controller.zero_dynamics.states: expected a list of different"),
    ("controller.zero_dynamics.q=-1", "controller.zero_dynamics.q: each weight must be >= 0"),
    ("controller.zero_dynamics.reference=[[0.0, [1.0, 2.0]]]", "expected 1 values"),
])
def test_bad_zero_dynamics_settings_are_one_line(setting, words, capsys, tmp_path):
    assert main(["run", "A1.2", "--set", setting, "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and words in err


def test_the_decoupling_law_takes_no_zero_dynamics_weight(capsys, tmp_path):
    assert main(["run", "A1.2", "--set", "controller.law=decoupling", "--set", "controller.zero_dynamics.q=10",
                 "--out", str(tmp_path)]) == 2
    assert "needs law = 'predictive'" in capsys.readouterr().err


def test_a_reference_schedule_round_trips():
    scenario = load_case("A1.2").with_overrides(["controller.zero_dynamics.q=100",
                                                 "controller.zero_dynamics.reference=[[0.0, [2.0]], [3.0, [10.0]]]"])
    again = scenario.with_overrides([])
    assert again == scenario and again.controller.zero_dynamics["reference"] == ((0.0, (2.0,)), (3.0, (10.0,)))


@pytest.mark.parametrize("index, q, schedule, named", [
    ((), (), ((0.0, ()),), "index"), ((3, 3), (1.0, 1.0), ((0.0, (0.1, 0.1)),), "index"),
    ((3, 7), (1.0, 1.0), ((0.0, (0.1, 0.1)),), "index"), ((3,), (1.0, 2.0), ((0.0, (0.1,)),), "q"),
    ((3,), (-1.0,), ((0.0, (0.1,)),), "q"), ((3,), (1.0,), (), "schedule"),
    ((3,), (1.0,), ((1.0, (0.1,)), (0.5, (0.2,))), "schedule"), ((3, 4), (1.0, 1.0), ((0.0, (0.1,)),), "schedule"),
])
def test_a_zero_dynamics_cost_built_in_code_is_checked(index, q, schedule, named):
    """The compiled law reads the cost's arrays by their lengths: an inconsistent cost is refused when built."""
    from jsb_npc.control.rules import ControllerError

    with pytest.raises(ControllerError, match=named):
        ZeroDynamicsCost(index, q, schedule)
