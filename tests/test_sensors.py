"""[sensors] do what they say physically: the law reads truth delayed by whole periods, plus a bias, plus seeded white
noise of the given standard deviation; the history keeps the true state and the measured one; perfect sensors are
the nominal run bit for bit."""

from __future__ import annotations

import math

import numpy as np
import pytest

from jsb_npc import ScenarioError, build_simulation, load_case, load_run
from jsb_npc.aircraft.model import STATE_NAMES
from jsb_npc.sim.sensors import SIGNALS, Sensors


def _scenario(*overrides, duration=2):
    return load_case("A1.2").with_overrides([f"duration_s={duration}", *overrides])


def _run(*overrides, duration=2):
    simulation, x0 = build_simulation(_scenario(*overrides, duration=duration))
    return simulation.run(x0, engine="python")


@pytest.mark.parametrize("n", [1, 7])
def test_a_delay_of_n_periods_shifts_the_measured_signal_by_exactly_n_periods(n):
    run = _run(f"sensors.theta.delay_periods={n}", "sensors.p.delay_periods=2")
    theta, measured = run.column("theta"), run.column("theta_meas")
    np.testing.assert_array_equal(measured[n:], theta[:-n])
    np.testing.assert_array_equal(measured[:n], theta[0])  # before n periods: the value at t = 0
    np.testing.assert_array_equal(run.column("p_meas")[2:], run.column("p")[:-2])
    for state in ("q", "r", "alpha", "beta", "phi"):  # no sensor model: measured = true
        np.testing.assert_array_equal(run.column(f"{state}_meas"), run.column(state))
    assert not np.array_equal(theta, _run().column("theta"))  # the law flew on the delayed theta


def test_noise_has_the_given_standard_deviation_zero_mean_and_is_white():
    """10,001 samples: the sample standard deviation is within 3 % (its own spread is 1/sqrt(2 N) = 0.7 %), the
    mean within 4 standard errors of 0 and the lag-1 autocorrelation within 4/sqrt(N) of 0."""
    sigma_dps, sigma_deg = 0.5, 0.05
    run = _run(f"sensors.q.noise_dps={sigma_dps}", f"sensors.phi.noise_deg={sigma_deg}", "seed=17", duration=10)
    for state, sigma in (("q", sigma_dps), ("phi", sigma_deg)):
        w = np.degrees(run.column(f"{state}_meas") - run.column(state))
        n = len(w)
        assert n == 10001
        assert w.std() == pytest.approx(sigma, rel=0.03)
        assert abs(w.mean()) < 4 * sigma / math.sqrt(n)
        assert abs(np.corrcoef(w[:-1], w[1:])[0, 1]) < 4 / math.sqrt(n)


def test_a_bias_is_a_constant_offset_and_the_law_tracks_the_biased_signal():
    """theta reads 0.3 deg high: measured - true = 0.3 deg at every step, and the law (with integral action) holds the
    measured theta on the command, so the true theta settles 0.3 deg below it."""
    run = _run("sensors.theta.bias_deg=0.3", duration=10)
    offset = np.degrees(run.column("theta_meas") - run.column("theta"))
    np.testing.assert_allclose(offset, 0.3, rtol=0, atol=1e-12)
    assert np.degrees(run.column("theta_err")[-1]) == pytest.approx(-0.3, abs=0.01)


def test_the_same_seed_reruns_bit_for_bit_and_another_seed_differs():
    keys = ("sensors.r.noise_dps=0.2", "sensors.alpha.noise_deg=0.02")
    first, again, other = _run(*keys, "seed=3"), _run(*keys, "seed=3"), _run(*keys, "seed=4")
    np.testing.assert_array_equal(first.data, again.data)
    assert not np.array_equal(first.column("r_meas"), other.column("r_meas"))


def test_a_signals_noise_does_not_depend_on_another_signals_sensor():
    one = _run("sensors.q.noise_dps=0.5", "seed=9")
    two = _run("sensors.q.noise_dps=0.5", "sensors.p.noise_dps=1.0", "seed=9")
    # the same draws (to the rounding of (q + w) - q: the true q differs, since the law flew on another p)
    np.testing.assert_allclose(one.column("q_meas") - one.column("q"), two.column("q_meas") - two.column("q"),
                               rtol=0, atol=1e-15)


def test_perfect_sensors_are_the_nominal_run_bit_for_bit():
    nominal = _scenario()
    assert _scenario("sensors.theta.noise_deg=0", "sensors.p.delay_periods=0", "sensors.beta.bias_deg=0.0") == nominal
    assert "sensors" not in nominal.to_dict()
    reference = _run()
    assert not any(c.endswith("_meas") for c in reference.columns)
    # the sensor path of the loop with zero noise, bias and delay flies the same history
    simulation, x0 = build_simulation(nominal)
    simulation.sensors = Sensors([0.0] * len(SIGNALS), [0.0] * len(SIGNALS), [0] * len(SIGNALS), seed=5)
    perfect = simulation.run(x0, engine="python")
    np.testing.assert_array_equal(perfect.data[:, : len(reference.columns)], reference.data)
    for state in STATE_NAMES:
        np.testing.assert_array_equal(perfect.column(f"{state}_meas"), perfect.column(state))


def test_sensor_models_fly_refresh_for_the_predicted_delay_on_both_engines():
    """The predictor reads the state one plant step before each period, which the sensor models do not give: a
    scenario asking for both flies refresh, says so, and the same on both engines."""
    scenario = _scenario("sensors.theta.bias_deg=0.1", "plant.model=jsbsim", duration=0.3)
    runs = [build_simulation(scenario) for _ in range(2)]
    compiled, python = (s.run(x0, engine=e) for (s, x0), e in zip(runs, ("compiled", "python")))
    for run in (compiled, python):
        assert run.meta["input_delay"] == "refresh" and "sensor models" in run.meta["input_delay_reason"]
    np.testing.assert_array_equal(compiled.data, python.data)
    refreshed = _run("sensors.theta.bias_deg=0.1", "plant.model=jsbsim", "plant.input_delay=refresh", duration=0.3)
    np.testing.assert_array_equal(compiled.data, refreshed.data)


def test_measured_columns_export_with_units_and_read_back(tmp_path):
    run = _run("sensors.theta.bias_deg=0.5", "sensors.p.noise_dps=0.1", "seed=2", duration=0.5)
    frame = run.to_pandas()
    assert {"theta_meas_deg", "p_meas_dps", "alpha_meas_deg"} <= set(frame.columns)
    assert run.units()["theta_meas_deg"] == "deg" and run.units()["p_meas_dps"] == "deg/s"
    np.testing.assert_allclose(frame["theta_meas_deg"] - frame["theta_deg"], 0.5, atol=1e-9)
    again = load_run(run.save(tmp_path, figure=False))
    assert again.columns == run.columns
    np.testing.assert_allclose(again.column("theta_meas"), run.column("theta_meas"), rtol=1e-12, atol=1e-15)


def test_a_scheduled_law_reads_a_measured_airspeed():
    run = _run("controller.scheduled=true", "sensors.V.noise_fps=2.0", "sensors.qbar.bias_psf=5.0", "seed=1",
               duration=1)
    assert run.columns[-2:] == ("V_meas_fps", "qbar_meas_psf")
    assert run.to_pandas().columns[-2:].tolist() == ["V_meas_fps", "qbar_meas_psf"]
    assert np.std(run.column("V_meas_fps") - run.column("V_fps")) == pytest.approx(2.0, rel=0.15)
    np.testing.assert_allclose(run.column("qbar_meas_psf") - run.column("qbar_psf"), 5.0, atol=1e-9)


@pytest.mark.parametrize("override, message", [
    ("sensors.theta.noise_dps=1", "unknown key 'sensors.theta.noise_dps'"),
    ("sensors.gamma.noise_deg=1", "unknown key 'sensors.gamma'"),
    ("sensors.p.noise_dps=-1", "sensors.p.noise_dps: must be >= 0"),
    ("sensors.q.delay_periods=1.5", "sensors.q.delay_periods: expected a whole number"),
    ("sensors.V.noise_fps=1", "sensors.V: only a scheduled law reads V"),
    ("sensors.beta.bias_deg=500", "sensors.beta.bias_deg: 500 is out of range"),
])
def test_bad_sensor_keys_are_one_line_errors_naming_the_key(override, message):
    with pytest.raises(ScenarioError, match=message) as info:
        _scenario(override)
    assert "\n" not in str(info.value)


def test_measured_rates_are_delayed_like_their_state_and_carry_its_differenced_noise():
    """Sensors.rates: dx/dt_i of delay_i periods ago plus (w_k - w_k-1) / T_c of state i's draws; the bias
    cancels, and before delay_i periods the first value is held."""
    n = len(SIGNALS)
    noise, bias, delay = [0.0] * n, [0.0] * n, [0] * n
    noise[SIGNALS.index("q")], bias[SIGNALS.index("q")], delay[SIGNALS.index("q")] = 0.01, 0.5, 2
    delay[SIGNALS.index("p")], bias[SIGNALS.index("p")] = 1, 0.3
    sensors = Sensors(noise, bias, delay, seed=3)
    sensors.reset(6)
    period = 0.01
    truth = [np.arange(7) + 10.0 * k for k in range(6)]
    measured = [sensors.rates(k, truth[k], period) for k in range(6)]
    p, q, theta = STATE_NAMES.index("p"), STATE_NAMES.index("q"), STATE_NAMES.index("theta")
    w = sensors.draws[:, SIGNALS.index("q")]
    for k in range(6):
        assert measured[k][theta] == truth[k][theta]  # a perfect sensor: the truth now
        assert measured[k][p] == truth[max(k - 1, 0)][p]  # a bias alone cancels
        expected = truth[max(k - 2, 0)][q] + (w[k] - w[max(k - 1, 0)]) / period
        assert measured[k][q] == pytest.approx(expected, abs=1e-12)
    assert np.std([m[q] - truth[max(k - 2, 0)][q] for k, m in enumerate(measured)]) > 0.1  # noise / T_c enters
