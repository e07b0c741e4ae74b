"""Command generator of Eq. (35): rest start, the ODE, finite-difference derivatives, final value."""

from __future__ import annotations

import numpy as np
import pytest

from jsb_npc.control.command import CommandGenerator

LAM = 3.5


def generator():
    return CommandGenerator(LAM, ((0.0, (0.7, 0.0, 1.4)), (4.0, (0.0, 0.0, 0.0))), (0.0, 0.0, 0.026))


def test_starts_at_rest_at_initial_output():
    out = generator().evaluate([0.0], 3)
    np.testing.assert_allclose(out[0, :, 0], (0.0, 0.0, 0.026))
    np.testing.assert_allclose(out[0, :, 1:3], 0.0, atol=1e-15)


def test_satisfies_the_cubic_filter_ode_between_switches():
    t = np.linspace(0.01, 3.99, 400)
    y = generator().evaluate(t, 3)
    ystar = np.array([0.7, 0.0, 1.4])
    residual = y[:, :, 3] + 3 * LAM * y[:, :, 2] + 3 * LAM**2 * y[:, :, 1] + LAM**3 * (y[:, :, 0] - ystar)
    np.testing.assert_allclose(residual, 0.0, atol=1e-10)


def test_derivatives_match_finite_differences():
    dt = 1e-5
    t = np.linspace(0.05, 9.0, 200)
    t = t[np.abs(t - 4.0) > 1e-3]
    y0, y1 = generator().evaluate(t, 3), generator().evaluate(t + dt, 3)
    ym = generator().evaluate(t - dt, 3)
    for j in range(3):
        np.testing.assert_allclose((y1[:, :, j] - ym[:, :, j]) / (2 * dt), y0[:, :, j + 1], rtol=1e-5, atol=1e-6)


def test_converges_to_schedule():
    y = generator().evaluate([3.99, 30.0], 0)
    assert y[0, 0, 0] == pytest.approx(0.7, rel=1e-3)
    assert y[1, 2, 0] == pytest.approx(0.0, abs=1e-9)


def test_bad_schedule_is_rejected():
    with pytest.raises(ValueError, match="increasing"):
        CommandGenerator(3.0, ((2.0, (0.0,)), (1.0, (1.0,))), (0.0,))
    with pytest.raises(ValueError, match="lambda_c"):
        CommandGenerator(0.0, ((0.0, (0.0,)),), (0.0,))
