"""The law of Eq. (12): it minimises J, honours limits exactly (KKT), and R = 0 gives ds/dt = -s/h."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from scipy.optimize import lsq_linear

from jsb_npc.control.box_qp import solve_box_qp
from jsb_npc.control.command import CommandGenerator
from jsb_npc.control.law import ControllerError, ControllerFailure, ControllerSettings, PredictiveController, check_hurwitz
from jsb_npc.control.step import solve3
from jsb_npc.aircraft.outputs import output_map
from jsb_npc.aircraft.model import PaperAircraftModel
from jsb_npc.plants import PaperPlant


EYE3 = tuple(tuple(1.0 if i == j else 0.0 for j in range(3)) for i in range(3))


def settings(q0=100.0, r0=1.0, **kw):
    base = ControllerSettings(h=0.1, Q=tuple(tuple(q0 * v for v in row) for row in EYE3),
                              R=tuple(tuple(r0 * v for v in row) for row in EYE3), gains=((5.0, 10.0),) * 3)
    return replace(base, **kw)


def random_command(rng):
    return [list(rng.normal(0, 0.3, 3)) for _ in range(3)]


def test_u_minimises_J(model2, random_states):
    rng = np.random.default_rng(0)
    ctrl = PredictiveController(output_map(model2, ("theta", "beta", "phi")), settings(), 0.001)
    for x in random_states(15, seed=10):
        ctrl.x_s = list(rng.normal(0, 0.05, 3))
        cmd = random_command(rng)
        u, _ = ctrl.control(x, cmd)
        J0 = ctrl.cost(x, cmd, u)
        # gradient zero (central differences, J is quadratic so they are exact up to rounding)
        for j in range(3):
            du = np.zeros(3)
            du[j] = 1e-4
            slope = (ctrl.cost(x, cmd, u + du) - ctrl.cost(x, cmd, u - du)) / 2e-4
            assert abs(slope) < 1e-6 * (1 + abs(J0))
        for _ in range(20):
            assert ctrl.cost(x, cmd, np.array(u) + rng.normal(0, 0.01, 3)) > J0


def test_closed_form_eq12(model2, random_states):
    """u equals -h (R + h^2 D'QD)^-1 D'Q [s + h (a + z - Yc)] computed independently with numpy."""
    rng = np.random.default_rng(1)
    outputs = output_map(model2, ("theta", "beta", "phi"))
    ctrl = PredictiveController(outputs, settings(q0=7.0, r0=0.3), 0.001)
    h, K1, K0 = 0.1, 10.0, 5.0
    for x in random_states(10, seed=11):
        xs = rng.normal(0, 0.05, 3)
        ctrl.x_s = list(xs)
        cmd = np.array(random_command(rng))
        u, _ = ctrl.control(x, cmd.tolist())
        chain, a, D = map(np.array, outputs.lie(x))
        e, edot = chain[:, 0] - cmd[:, 0], chain[:, 1] - cmd[:, 1]
        s = edot + K1 * e + K0 * xs                      # Eq. (34)
        z = K1 * edot + K0 * e
        Q, R = 7.0 * np.eye(3), 0.3 * np.eye(3)
        expected = -h * np.linalg.solve(R + h * h * D.T @ Q @ D, D.T @ Q @ (s + h * (a + z - cmd[:, 2])))
        np.testing.assert_allclose(u, expected, rtol=1e-10, atol=1e-12)


@pytest.mark.slow
def test_exact_limits_satisfy_kkt_and_match_scipy():
    rng = np.random.default_rng(2)
    for _ in range(200):
        A = rng.normal(size=(3, 3))
        H = A @ A.T + 0.1 * np.eye(3)
        b = rng.normal(scale=3.0, size=3)
        lo, hi = -rng.uniform(0.1, 1.0, 3), rng.uniform(0.1, 1.0, 3)
        u = solve_box_qp(H, b, lo, hi)
        grad = H @ u + b
        assert np.all(u >= lo - 1e-12) and np.all(u <= hi + 1e-12)
        for i in range(3):  # KKT: free -> zero gradient; at lower -> grad >= 0; at upper -> grad <= 0
            if lo[i] + 1e-9 < u[i] < hi[i] - 1e-9:
                assert abs(grad[i]) < 1e-8
            elif u[i] <= lo[i] + 1e-9:
                assert grad[i] >= -1e-8
            else:
                assert grad[i] <= 1e-8
        # independent solver: min ||L'u + L^-1 b||^2 with H = L L'
        L = np.linalg.cholesky(H)
        ref = lsq_linear(L.T, -np.linalg.solve(L, b), bounds=(lo, hi), method="bvls", tol=1e-14).x
        np.testing.assert_allclose(u, ref, atol=1e-7)


def test_exact_limits_beat_clipping_on_J(model2, random_states):
    """With coupled D the clipped control is feasible but costs more than the exact minimiser."""
    outputs = output_map(model2, ("theta", "beta", "phi"))
    limits = ((-0.05, 0.05),) * 3
    exact = PredictiveController(outputs, settings(limits=limits, limit_mode="exact"), 0.001)
    clip = PredictiveController(outputs, settings(limits=limits, limit_mode="clip"), 0.001)
    rng = np.random.default_rng(3)
    strictly_better = 0
    for x in random_states(30, seed=12):
        cmd = random_command(rng)
        ue, _ = exact.control(x, cmd)
        uc, _ = clip.control(x, cmd)
        assert max(abs(v) for v in ue) <= 0.05 + 1e-12
        Je, Jc = exact.cost(x, cmd, ue), clip.cost(x, cmd, uc)
        assert Je <= Jc + 1e-12
        strictly_better += Je < Jc * (1 - 1e-6)
    assert strictly_better > 0


def _fly(model, plant, ctrl, x0, cmd_gen, seconds, dt=0.001):
    n = round(seconds / dt)
    grid = cmd_gen.evaluate(np.arange(n + 1) * dt, 2).tolist()
    plant.reset(x0)
    s_hist = []
    for k in range(n + 1):
        s_hist.append(ctrl.sliding_variables(plant.state(), grid[k]))
        u, _ = ctrl.update(plant.state(), grid[k])
        plant.step(u, 1)
    return np.array(s_hist)


def test_decoupling_law_gives_s_decay_rate_one_over_h(fc2):
    """R = 0 on a plant equal to the design model: s_i(t) = s_i(0) exp(-t/h); fit the rate."""
    exact_fc = fc2.rescaled("FC2-exact", fc2.V_fps, fc2.qbar_psf)
    exact_fc = replace(exact_fc, derivatives={**exact_fc.derivatives, "y_da": 0.0, "y_dr": 0.0})
    model = PaperAircraftModel(exact_fc)
    ctrl = PredictiveController(output_map(model, ("theta", "beta", "phi")), settings(law="decoupling"), 0.001)
    x0 = list(model.trim_state())
    x0[6], x0[4], x0[5], x0[1] = math.radians(3), math.radians(0.5), math.radians(2), math.radians(4)
    hold = CommandGenerator(3.5, ((0.0, (0.0, 0.0, 0.0)),), (0.0, 0.0, 0.0))
    s = _fly(model, PaperPlant(exact_fc), ctrl, x0, hold, 0.4)
    t = np.arange(len(s)) * 0.001
    for i in range(3):
        rate = -np.polyfit(t, np.log(np.abs(s[:, i])), 1)[0]
        assert rate == pytest.approx(1 / 0.1, rel=0.01), (i, rate)


def test_small_R_approaches_decoupling(model2, random_states):
    """u(R) - u(R = 0) shrinks in proportion to R (first-order perturbation of Eq. 12)."""
    outputs = output_map(model2, ("theta", "beta", "phi"))
    x, cmd = random_states(1, seed=13)[0], random_command(np.random.default_rng(4))
    u0 = PredictiveController(outputs, settings(law="decoupling"), 0.001).control(x, cmd)[0]
    gaps = [np.abs(np.subtract(PredictiveController(outputs, settings(r0=r0), 0.001).control(x, cmd)[0], u0)).max()
            for r0 in (1e-2, 1e-4, 1e-6)]
    assert gaps[0] / gaps[1] == pytest.approx(100.0, rel=0.05)
    assert gaps[1] / gaps[2] == pytest.approx(100.0, rel=0.05)


class ThirdOrder:
    """x1' = x2, x2' = x3, x3' = -sin(x1) - x2 x3 + (2 + cos x1) u: y = x1 has relative degree 3."""

    names = ("y",)
    relative_degrees = (3,)

    def lie(self, x):
        x1, x2, x3 = x
        return [[x1, x2, x3]], [-math.sin(x1) - x2 * x3], [[2.0 + math.cos(x1)]]

    @staticmethod
    def xdot(x, u):
        x1, x2, x3 = x
        return np.array([x2, x3, -math.sin(x1) - x2 * x3 + (2.0 + math.cos(x1)) * u[0]])


@pytest.mark.slow
def test_relative_degree_three_system_tracks():
    gains = ((6.0, 11.0, 6.0),)  # (lambda + 1)(lambda + 2)(lambda + 3)
    ctrl = PredictiveController(ThirdOrder(), ControllerSettings(h=0.05, Q=((100.0,),), R=((1e-4,),), gains=gains), 0.001)
    gen = CommandGenerator(2.0, ((0.0, (1.0,)), (6.0, (-0.5,))), (0.0,), order=4)
    dt, n = 0.001, 12000
    grid = gen.evaluate(np.arange(n + 1) * dt, 3).tolist()
    x = np.array([0.2, 0.0, 0.0])
    errors = []
    for k in range(n + 1):
        u, e = ctrl.update(x, grid[k])
        errors.append(e[0])
        k1 = ThirdOrder.xdot(x, u)
        k2 = ThirdOrder.xdot(x + 0.5 * dt * k1, u)
        k3 = ThirdOrder.xdot(x + 0.5 * dt * k2, u)
        k4 = ThirdOrder.xdot(x + dt * k3, u)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    errors = np.abs(errors)
    assert errors[0] == pytest.approx(0.2)
    assert errors[4000:6000].max() < 0.01   # tracks the first step after the initial error has died out
    assert errors[-1] < 1e-3                 # and the second one


def test_hurwitz_check():
    check_hurwitz((5.0, 10.0))
    for bad in ((-5.0, 10.0), (5.0, -1.0), (1.0, 0.0)):
        with pytest.raises(ControllerError, match="not Hurwitz"):
            check_hurwitz(bad)
    with pytest.raises(ControllerError, match="not Hurwitz"):
        check_hurwitz((1.0, 1.0, 0.5))  # lambda^3 + 0.5 lambda^2 + lambda + 1: roots in the right half plane


def test_settings_errors(model2):
    outputs = output_map(model2, ("theta", "beta", "phi"))
    with pytest.raises(ControllerError, match="h=-0.1"):
        PredictiveController(outputs, settings(h=-0.1), 0.001)
    with pytest.raises(ControllerError, match="Q must be positive definite"):
        PredictiveController(outputs, settings(q0=-1.0), 0.001)
    with pytest.raises(ControllerError, match="R must be positive definite"):
        PredictiveController(outputs, settings(r0=0.0), 0.001)


class SingularD:
    names = ("a", "b")
    relative_degrees = (1, 1)

    def lie(self, x):
        return [[x[0]], [x[1]]], [0.0, 0.0], [[1.0, 2.0], [2.0, 4.0]]


def test_decoupling_law_reports_singular_D():
    s = ControllerSettings(h=0.1, Q=((1.0, 0.0), (0.0, 1.0)), R=((1.0, 0.0), (0.0, 1.0)), gains=((1.0,), (1.0,)),
                           law="decoupling")
    ctrl = PredictiveController(SingularD(), s, 0.001)
    with pytest.raises(ControllerFailure, match="singular"):
        ctrl.control([0.1, 0.2], [[0.0, 0.0], [0.0, 0.0]])
    # the predictive law with R > 0 is still defined
    ok = PredictiveController(SingularD(), replace(s, law="predictive"), 0.001)
    assert all(math.isfinite(v) for v in ok.control([0.1, 0.2], [[0.0, 0.0], [0.0, 0.0]])[0])


def test_small_solver_matches_numpy():
    rng = np.random.default_rng(5)
    out = np.empty(3)
    for _ in range(50):
        A, b = rng.normal(size=(3, 3)), rng.normal(size=3)
        assert solve3(A, b, out)
        np.testing.assert_allclose(out, np.linalg.solve(A, b), rtol=1e-8, atol=1e-10)
    assert not solve3(np.ones((3, 3)), np.ones(3), out)


def test_full_Q_and_R_match_numpy(model2, random_states):
    """Non-diagonal weights take the general path; compare with Eq. (12) in numpy."""
    rng = np.random.default_rng(6)
    A, B = rng.normal(size=(3, 3)), rng.normal(size=(3, 3))
    Q, R = A @ A.T + 3 * np.eye(3), 0.1 * (B @ B.T) + 0.5 * np.eye(3)
    outputs = output_map(model2, ("theta", "beta", "phi"))
    ctrl = PredictiveController(outputs, settings(Q=tuple(map(tuple, Q)), R=tuple(map(tuple, R))), 0.001)
    x = random_states(1, seed=14)[0]
    cmd = np.array(random_command(rng))
    u, _ = ctrl.control(x, cmd.tolist())
    chain, a, D = map(np.array, outputs.lie(x))
    e, edot = chain[:, 0] - cmd[:, 0], chain[:, 1] - cmd[:, 1]
    w = (edot + 10 * e) + 0.1 * (a + 10 * edot + 5 * e - cmd[:, 2])
    expected = -0.1 * np.linalg.solve(R + 0.01 * D.T @ Q @ D, D.T @ Q @ w)
    np.testing.assert_allclose(u, expected, rtol=1e-9, atol=1e-12)


def test_the_compiled_box_qp_skips_a_singular_free_block_and_refuses_values_that_are_not_finite():
    """control.step.box_qp on a positive semi-definite H (its free block of all three controls is singular): the
    active sets whose free block is singular are skipped, and the point returned has the least cost over the box
    (scipy's L-BFGS-B from many starts as the independent check); a NaN or infinite H or b is a failed law."""
    from scipy.optimize import minimize

    from jsb_npc.control.step import active_sets, box_qp

    H = np.array([[1.0, 1.0, 0.0], [1.0, 1.0, 0.0], [0.0, 0.0, 2.0]])
    b = np.array([-3.0, -1.0, 1.0])
    lo, hi = np.array([-1.0, -0.5, -1.0]), np.array([1.0, 0.5, 1.0])
    combos, u = active_sets(lo, hi), np.zeros(3)
    assert box_qp(H, b, lo, hi, combos, u)
    cost = lambda v: 0.5 * v @ H @ v + b @ v  # noqa: E731
    starts = np.random.default_rng(1).uniform(lo, hi, size=(20, 3))
    best = min(minimize(cost, s, bounds=list(zip(lo, hi)), method="L-BFGS-B").fun for s in starts)
    assert np.all(u >= lo) and np.all(u <= hi) and cost(u) <= best + 1e-9
    for bad in (np.nan, np.inf):
        H_bad, b_bad = H.copy(), b.copy()
        H_bad[1, 2] = bad
        b_bad[0] = bad
        assert not box_qp(H_bad, b, lo, hi, combos, u) and not box_qp(H, b_bad, lo, hi, combos, u)
