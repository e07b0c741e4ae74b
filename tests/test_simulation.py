"""The fixed-step loop on the paper plant: timing rules, RK4 convergence, reruns, divergence, paper facts."""

from __future__ import annotations

import math

import numpy as np
import pytest

from jsb_npc.plants import PaperPlant
from jsb_npc.sim.build import run_scenario
from jsb_npc.scenario import ScenarioError, load_case
from jsb_npc.timing import TimingError, steps_per_period


def case(name, *overrides):
    scenario = load_case(name)
    return scenario.with_overrides(list(overrides)) if overrides else scenario


def test_controller_period_must_be_whole_multiple_of_plant_step():
    assert steps_per_period(0.004, 0.001) == 4
    with pytest.raises(TimingError, match="not a whole multiple"):
        steps_per_period(0.0025, 0.001)
    with pytest.raises(ScenarioError, match="not a whole multiple"):  # refused when read, before any plant exists
        case("A1.2", "timing.control_dt_s=0.0015")


def test_rk4_converges_at_fourth_order(fc2):
    """Open-loop aileron/elevator input: the error at dt halves by about 2^4."""
    x0 = (0.0, 0.0, 0.0, math.radians(1.5), 0.0, 0.0, 0.0)
    u = (math.radians(-3), math.radians(2), math.radians(-4))

    def final(dt):
        plant = PaperPlant(fc2, dt)
        plant.reset(x0)
        plant.step(u, round(2.0 / dt))
        return np.array(plant.state())

    ref = final(0.0005)
    e1, e2 = np.abs(final(0.004) - ref).max(), np.abs(final(0.002) - ref).max()
    assert 10.0 < e1 / e2 < 20.0


def test_rerun_is_bit_identical():
    a, b = run_scenario(case("A1.4")), run_scenario(case("A1.4"))
    assert np.array_equal(a.data, b.data)


def test_history_rows_and_columns():
    result = run_scenario(case("A1.2", "duration_s=1"))
    frame = result.to_pandas()
    assert len(frame) == 1001 and frame["t_s"].iloc[-1] == pytest.approx(1.0)
    assert list(frame.columns[:12]) == ["t_s", "p_dps", "q_dps", "r_dps", "alpha_deg", "beta_deg", "phi_deg",
                                        "theta_deg", "V_fps", "aileron_deg", "rudder_deg", "elevator_deg"]
    assert list(frame.columns[12:18]) == ["theta_cmd_deg", "theta_err_deg", "beta_cmd_deg", "beta_err_deg",
                                          "phi_cmd_deg", "phi_err_deg"]
    assert frame["alpha_deg"].iloc[0] == pytest.approx(1.5)
    np.testing.assert_allclose(frame["theta_err_deg"], frame["theta_deg"] - frame["theta_cmd_deg"], atol=1e-9)


def test_departure_stops_with_status_and_keeps_history():
    result = run_scenario(case("A1.2", "plant.departure_alpha_deg=10"))
    assert result.status == "diverged" and "alpha" in result.detail
    t_end = result.metrics["t_end_s"]
    assert 0.0 < t_end < 10.0
    assert math.degrees(abs(result.column("alpha")[-1])) > 10.0
    assert np.all(np.isfinite(result.data[:-1]))


def test_slower_controller_period_still_tracks():
    fast, slow = run_scenario(case("A1.2")), run_scenario(case("A1.2", "timing.control_dt_s=0.01"))
    assert slow.data.shape[0] == 1001
    assert max(slow.metrics["e_max_deg"].values()) < 1.0
    assert max(slow.metrics["e_max_deg"].values()) > max(fast.metrics["e_max_deg"].values())


def test_paper_facts_on_the_paper_model():
    """Qualitative claims of Sec. VII that do not depend on the exact aerodynamic numbers."""
    m = {name: run_scenario(case(name)).metrics for name in ("A1.1", "A1.2", "A1.3", "A1.4", "A2.1")}
    for name in m:
        assert m[name]["status"] == "ok"
    # q0 = 100 tracks far better than q0 = 1
    assert all(m["A1.2"]["e_max_deg"][o] < 0.1 * m["A1.1"]["e_max_deg"][o] for o in ("theta", "beta", "phi"))
    # nominal designs track to a few hundredths of a degree; off-nominal (A1.3) is worse
    assert max(m["A1.2"]["e_max_deg"].values()) < 0.05 and max(m["A2.1"]["e_max_deg"].values()) < 0.05
    assert all(m["A1.3"]["e_max_deg"][o] > m["A1.2"]["e_max_deg"][o] for o in ("theta", "beta", "phi"))
    # the peak error of A1.4 is its initial error (3, 0.5, 2) deg
    assert [m["A1.4"]["e_max_deg"][o] for o in ("theta", "beta", "phi")] == pytest.approx([3.0, 0.5, 2.0], abs=1e-9)
    # FC1 has less control power per deflection than FC2: A2.1 needs more elevator than A1.2
    assert m["A2.1"]["u_max_deg"]["elevator"] > m["A1.2"]["u_max_deg"]["elevator"]


def test_remark1_alpha_control_tracks():
    result = run_scenario(case("R1"))
    assert result.status == "ok"
    alpha = np.degrees(result.column("alpha"))
    assert alpha.max() == pytest.approx(10.0, abs=0.3)
    assert max(result.metrics["e_max_deg"].values()) < 0.5


def test_limits_are_respected_and_active():
    """Unlimited, A1.2 asks for more than 15 deg of elevator and rudder; with 15-deg limits both laws reach the
    limit and never pass it, and they differ (the exact minimiser re-balances the other controls)."""
    free = run_scenario(case("A1.2"))
    assert free.metrics["u_max_deg"]["elevator"] > 20.0 and free.metrics["u_max_deg"]["rudder"] > 20.0
    limits = "controller.limits_deg={elevator = 15.0, rudder = 15.0}"
    clip = run_scenario(case("A1.2", limits))
    exact = run_scenario(case("A1.2", limits, "controller.limit_mode=exact"))
    for r in (clip, exact):
        for control in ("elevator", "rudder"):
            assert r.metrics["u_max_deg"][control] == pytest.approx(15.0, abs=1e-9)
        assert r.metrics["t_at_limit_s"] > 0.1
    assert not np.array_equal(clip.column("aileron"), exact.column("aileron"))


def test_paper_plant_load_factor_is_the_lift_of_the_alpha_equation():
    """nz_g on the paper plant against L cos(alpha)/W, with the lift recovered independently from the logged
    kinematics: L/W = (V/g)(q - p beta - alpha') + cos(theta) cos(phi), alpha' by central differences."""
    result = run_scenario(case("A1.2", "duration_s=5"))
    fc = load_case("A1.2").plant.flight_condition
    from jsb_npc.aircraft.flight_condition import load_flight_condition

    g_over_V = load_flight_condition(fc).g_over_V
    t, p, q, alpha, beta, phi, theta = (result.column(s) for s in ("t", "p", "q", "alpha", "beta", "phi", "theta"))
    alpha_dot = (alpha[2:] - alpha[:-2]) / (t[2:] - t[:-2])
    s = slice(1, -1)
    lift_over_weight = (q[s] - p[s] * beta[s] - alpha_dot) / g_over_V + np.cos(theta[s]) * np.cos(phi[s])
    nz = result.column("nz_g")[s]
    assert nz.max() > 5.0  # the pull to theta 40 deg
    # the logged control acts from the next step on: compare where the elevator is held (away from its jumps)
    np.testing.assert_allclose(nz, lift_over_weight * np.cos(alpha[s]), atol=2e-3 * nz.max())
