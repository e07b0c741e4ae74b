"""The Sec. IV certificate where the truth is probed (`analysis.probed`, `jsbsim-aircraft`): the probes'
differences against the closed-form Lie derivatives (a probe that is Eq. 26 itself), the sampled certificate against
the every-period one, and F16.1 on the F-16 with its identified design model."""

from __future__ import annotations

import math

import numpy as np
import pytest

from jsb_npc import load_case
from jsb_npc.aircraft.flight_condition import load_flight_condition
from jsb_npc.aircraft.model import PaperAircraftModel
from jsb_npc.analysis.certificate import (Truth, certificate_columns, sampled_certificate_columns, truth_lie)
from jsb_npc.analysis.probed import PROBES_PER_STATE, probed_first_derivatives, probed_lie
from jsb_npc.sim.build import build_simulation, run_scenario, truth_of
from jsb_npc.sim.certified import certificate_inputs

INDEX = (6, 4, 5)


class _Eq26Probe:
    """A plant whose probe is Eq. (26): xdot at (x, u), whatever the air data."""

    def __init__(self, fc):
        self.model = PaperAircraftModel(fc)

    def probe(self, x, u, air=None):
        p, q, r, alpha, beta = self.model.xdot(x, u)[:5]
        return {"pdot": p, "qdot": q, "rdot": r, "alphadot": alpha, "betadot": beta}


def test_the_probes_differences_are_the_closed_form_lie_derivatives():
    fc = load_flight_condition("FC2")
    rng = np.random.default_rng(4)
    X = rng.uniform(-1, 1, (6, 7)) * np.radians([40, 20, 20, 15, 10, 60, 30]) + np.array([0, 0, 0, 0.1, 0, 0, 0.05])
    air = np.tile([fc.V_fps, 0.0], (6, 1))
    L1, A, D = probed_lie(_Eq26Probe(fc), X, INDEX, air)
    L1c, Ac, Dc = truth_lie(X, Truth(fc), INDEX)
    assert np.allclose(L1, L1c, atol=1e-12) and np.allclose(D, Dc, rtol=1e-5, atol=1e-6)
    assert np.allclose(A, Ac, rtol=1e-5, atol=1e-5)
    assert np.array_equal(probed_first_derivatives(_Eq26Probe(fc), X, INDEX, air), L1)


def test_the_sampled_certificate_is_the_every_period_one_at_its_rows():
    """A1.3 (plant FC1, law FC2), its truth probed from Eq. (26) with FC1: every period it is the closed form's to
    the differences' accuracy; every 250th row, beta0 and ||s|| at those rows are the same numbers."""
    scenario = load_case("A1.3").with_overrides(["duration_s=2"])
    simulation, x0 = build_simulation(scenario)
    result = simulation.run(x0)
    inputs = certificate_inputs(result, simulation)
    truth = truth_of(scenario.with_overrides(["analysis.certificate=true"]))
    probe = _Eq26Probe(truth.fc)
    air = np.tile([truth.fc.V_fps, 0.0], (len(inputs.states), 1))
    X = inputs.states

    def lie_at(r):
        return probed_lie(probe, X[r], INDEX, air[r])

    def first_at(r):
        return probed_first_derivatives(probe, X[r], INDEX, air[r])

    closed = certificate_columns(inputs, truth)
    rows = np.arange(0, len(X), 250)
    sampled = sampled_certificate_columns(inputs, rows, lie_at, first_at)
    assert np.isnan(np.delete(sampled, rows, axis=0)).all()
    assert np.allclose(sampled[rows, :2], closed[rows, :2], rtol=1e-5, atol=1e-9)
    every = sampled_certificate_columns(inputs, np.arange(0, len(X), 1)[::50], lie_at, first_at)
    assert np.all(every[::50, 2][1:] <= closed[::50, 2][1:] * (1 + 1e-6))  # sups over fewer rows: never above


@pytest.mark.slow
def test_f16_the_probed_certificate_at_the_identified_trim_and_along_the_run():
    """F16.1's design model was identified from the F-16 at its trim: there the probed truth's D differs from it by
    the identification's error only (gamma_0 small) and s = 0; the certificate holds along the pull."""
    result = run_scenario(load_case("F16.1").with_overrides(["duration_s=1", "analysis.certificate=true",
                                                             "analysis.certificate_every=500"]))
    t, beta0, s, bound = (result.column(c) for c in ("t", "beta0_norm", "s_norm", "s_bound"))
    sampled = np.isfinite(beta0)
    assert result.status == "ok" and np.allclose(t[sampled], [0.0, 0.5, 1.0])
    assert beta0[0] < 0.02 and s[0] < 1e-9
    assert np.all(beta0[sampled] < 1.0) and np.all(s[sampled] <= bound[sampled])
    m = result.metrics["certificate"]
    assert m["gamma0_max"] == pytest.approx(np.nanmax(beta0)) and m["t_s_outside_bound"] == 0.0
    assert result.meta["certificate_probes"] == 3 * PROBES_PER_STATE + 2 and result.meta["certificate_s"] > 0
    assert math.isfinite(m["s_bound_max_dps"])
