"""The paper model: Lie derivatives against finite differences and against Eq. (32) (sign corrected)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from jsb_npc.aircraft.outputs import output_map
from jsb_npc.aircraft.model import OUTPUT_NAMES, STATE_NAMES, PaperAircraftModel


EPS = 1e-6


def _fd_gradient(fun, x):
    x = np.asarray(x, dtype=float)
    grad = np.zeros(x.size)
    for j in range(x.size):
        step = np.zeros(x.size)
        step[j] = EPS
        grad[j] = (fun(x + step) - fun(x - step)) / (2 * EPS)
    return grad


@pytest.mark.parametrize("name", OUTPUT_NAMES)
def test_drift_gradient_matches_finite_differences(model2, name, random_states):
    k = STATE_NAMES.index(name)
    for x in random_states(20, seed=1):
        analytic = np.array(model2.drift_gradient(name, x))
        numeric = _fd_gradient(lambda y: model2.drift(y)[k], x)
        np.testing.assert_allclose(analytic, numeric, rtol=1e-6, atol=1e-6)


@pytest.mark.parametrize("names", [("theta", "beta", "phi"), ("alpha", "beta", "phi")])
def test_a_and_D_are_directional_derivatives_of_Lf_c(model2, names, random_states):
    """a_i = d/dt L_f c_i along f, D_i = d/dt L_f c_i along each column of g (central differences)."""
    outputs = output_map(model2, names)
    for x in random_states(20, seed=2):
        chain, a, D = outputs.lie(x)
        f = model2.f(x)
        g = model2.g(x)
        for i, k in enumerate(outputs.index):
            lf = lambda y: model2.drift(y)[k]  # noqa: E731
            assert chain[i][0] == x[k]
            assert chain[i][1] == pytest.approx(lf(x))
            assert a[i] == pytest.approx((lf(x + EPS * f) - lf(x - EPS * f)) / (2 * EPS), rel=1e-6, abs=1e-6)
            for col in range(3):
                numeric = (lf(x + EPS * g[:, col]) - lf(x - EPS * g[:, col])) / (2 * EPS)
                assert D[i][col] == pytest.approx(numeric, rel=1e-6, abs=1e-7)


def _eq32_corrected(fc, x):
    """Eq. (32) written out by hand, with -cos(alpha0) in D2 (errata) and mbar_de in D3."""
    d = fc.derivatives
    p, q, r, alpha, beta, phi, theta = x
    da = alpha - fc.alpha0_rad
    l_da = d["l_da"] + d["l_alpha_da"] * da
    n_da = d["n_da"] + d["n_alpha_da"] * da
    ltil, ntil = np.array([l_da, d["l_dr"], 0.0]), np.array([n_da, d["n_dr"], 0.0])
    D1 = np.array([-n_da * math.sin(phi), -d["n_dr"] * math.sin(phi), d["mbar_de"] * math.cos(phi)])
    D2 = (d["y_beta"] * np.array([d["y_da"], d["y_dr"], 0.0]) + (math.sin(fc.alpha0_rad) + da) * ltil
          + p * np.array([0.0, 0.0, d["z_de"]]) - math.cos(fc.alpha0_rad) * ntil)
    D3 = (ltil + math.tan(theta) * math.sin(phi) * np.array([0.0, 0.0, d["mbar_de"]])
          + math.tan(theta) * math.cos(phi) * ntil)
    return np.array([D1, D2, D3])


@pytest.mark.parametrize("fc_name", ["fc1", "fc2"])
def test_D_equals_corrected_eq32(fc_name, request, random_states):
    fc = request.getfixturevalue(fc_name)
    model = PaperAircraftModel(fc)
    outputs = output_map(model, ("theta", "beta", "phi"))
    for x in random_states(30, seed=3):
        _, _, D = outputs.lie(x)
        np.testing.assert_allclose(np.array(D), _eq32_corrected(fc, x), rtol=1e-12, atol=1e-12)


def test_printed_eq32_sign_would_be_wrong(model2, fc2):
    """The transcription's +cos(alpha0) n_dr term in D2 disagrees with the Jacobian: guard the errata."""
    x = model2.trim_state()
    _, _, D = output_map(model2, ("theta", "beta", "phi")).lie(x)
    d = fc2.derivatives
    printed = math.sin(fc2.alpha0_rad) * d["l_dr"] + math.cos(fc2.alpha0_rad) * d["n_dr"]
    assert D[1][1] != pytest.approx(printed)
    assert D[1][1] == pytest.approx(math.sin(fc2.alpha0_rad) * d["l_dr"] - math.cos(fc2.alpha0_rad) * d["n_dr"])


def test_xdot_is_f_plus_g_u(model2, random_states):
    rng = np.random.default_rng(4)
    for x in random_states(10, seed=5):
        u = rng.uniform(-0.4, 0.4, 3)
        np.testing.assert_allclose(model2.xdot(x, u), model2.f(x) + model2.g(x) @ u, rtol=1e-13, atol=1e-13)


def test_trim_state_is_equilibrium(model2):
    assert np.allclose(model2.xdot(model2.trim_state(), (0.0, 0.0, 0.0)), 0.0, atol=1e-15)


def test_output_set_validation(model2):
    with pytest.raises(ValueError, match="allowed: theta, beta, phi, alpha"):
        output_map(model2, ("theta", "gamma", "phi"))
    with pytest.raises(ValueError, match="repeats"):
        output_map(model2, ("theta", "theta", "phi"))
