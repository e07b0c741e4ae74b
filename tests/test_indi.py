"""controller.law = "indi": incremental NDI from the measured dx/dt and actuator positions. On the exact paper
model it is the decoupling law (NDI); it does not use a(x), so drift errors leave it near nominal; its
measurement filter needs the actuator positions filtered alike (synchronised)."""

from __future__ import annotations

import numpy as np
import pytest

from jsb_npc import load_case
from jsb_npc.aircraft.model import CONTROL_NAMES
from jsb_npc.cli import main
from jsb_npc.sim.build import run_scenario


def _fly(law: str, *overrides: str, plant: str = "paper", duration: float = 6.0):
    return run_scenario(load_case("A1.2").for_plant(plant).with_overrides(
        [f"controller.law={law}", f"duration_s={duration}", *overrides]))


def _worst(result) -> float:
    return max(result.metrics["e_max_deg"].values())


@pytest.mark.slow
def test_on_the_exact_model_indi_is_the_decoupling_law():
    """y0'' = a + D u0 exactly (the paper plant's dx/dt, no delay): u = u0 + D^-1 (nu - a - D u0) = Eq. (19)."""
    indi, ndi = _fly("indi"), _fly("decoupling")
    assert indi.status == ndi.status == "ok"
    for control in CONTROL_NAMES:
        assert np.max(np.abs(indi.column(control) - ndi.column(control))) < 1e-12  # 1.2e-15 measured
    assert np.max(np.abs(indi.data[:, 1:8] - ndi.data[:, 1:8])) < 1e-12
    assert indi.meta["engine"] == "python" and "INDI" in indi.meta["engine_reason"]


@pytest.mark.slow
def test_a_drift_error_moves_ndi_but_not_indi():
    """Half the pitch stiffness (mbar_alpha x 0.5) in the truth: NDI's theta error grows from 0.004 to 2.4 deg;
    INDI, which measures the accelerations instead of computing a(x), stays at its nominal 0.004 deg or better."""
    drift = "plant.derivative_scale.mbar_alpha=0.5"
    nominal, indi, ndi = _fly("indi"), _fly("indi", drift), _fly("decoupling", drift)
    assert _worst(ndi) > 100 * _worst(indi)
    assert _worst(indi) <= 1.1 * _worst(nominal)


@pytest.mark.slow
@pytest.mark.parametrize("hz", [5.0, 20.0])
def test_a_filtered_acceleration_needs_the_positions_filtered_alike(hz):
    """A low-pass on the measured accelerations delays them: with the actuator positions through the same filter
    the increment compares signals of one age and the law tracks (errors below 0.5 deg at 20 Hz, 1 deg at 5 Hz);
    with unfiltered positions the increment is inconsistent and the run departs."""
    synchronised = _fly("indi", f"controller.indi.filter_hz={hz}")
    unsynchronised = _fly("indi", f"controller.indi.filter_hz={hz}", "controller.indi.synchronised=false")
    assert synchronised.status == "ok" and _worst(synchronised) < (0.5 if hz == 20.0 else 1.0)
    assert unsynchronised.status == "diverged"


@pytest.mark.slow
def test_indi_flies_jsbsim_full_on_its_measured_surfaces():
    """On jsbsim-full u0 is the actuators' measured positions and y0'' comes from JSBSim's accelerations: the law
    tracks A1.2 (measured: theta 0.007 deg against NDI's 0.14, which computes a(x) from the design model)."""
    indi, ndi = _fly("indi", plant="jsbsim-full", duration=3.0), _fly("decoupling", plant="jsbsim-full", duration=3.0)
    assert indi.status == "ok" and indi.logs_surfaces
    assert indi.metrics["e_max_deg"]["theta"] < 0.5 * ndi.metrics["e_max_deg"]["theta"]


@pytest.mark.parametrize("setting, words", [
    ("controller.indi.filter_hz=10", "controller.indi: applies to controller.law = 'indi' only (law is 'predictive')"),
    ("controller.indi.filter_hz=-1", "controller.indi.filter_hz"),
])
def test_indi_settings_off_the_indi_law_or_out_of_range_are_one_line(setting, words, capsys, tmp_path):
    assert main(["run", "A1.2", "--set", setting, "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and words in err


def test_a_filter_past_the_nyquist_frequency_is_one_line(capsys, tmp_path):
    assert main(["run", "A1.2", "--set", "controller.law=indi", "--set", "controller.indi.filter_hz=600",
                 "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert "controller.indi.filter_hz=600: allowed 0 (none) or between 0 and the Nyquist frequency 500 Hz" in err


@pytest.mark.slow
@pytest.mark.parametrize("delay", [1, 3])
def test_delayed_rate_sensors_need_the_positions_delayed_alike(delay):
    """[sensors] delays on p, q, r age the measured dx/dt (and so y0''): synchronised, the actuator positions are
    delayed alike and u = u0(k-d) + D^-1 (nu - a(k-d) - D u0(k-d)) stays near NDI; unsynchronised the increment
    adds u0(k) - u0(k-d), a loop 1 - z^-1 + z^-(1+d) that is marginal at d = 1 and unstable beyond."""
    delays = [f"sensors.{s}.delay_periods={delay}" for s in ("p", "q", "r")]
    synchronised = _fly("indi", *delays)
    unsynchronised = _fly("indi", *delays, "controller.indi.synchronised=false")
    assert synchronised.status == "ok" and _worst(synchronised) < 0.1  # 0.019 deg at d = 1, 0.061 at d = 3
    assert unsynchronised.status == "diverged"


@pytest.mark.slow
def test_with_fast_lagged_actuators_an_unsynchronised_filter_degrades_indi():
    """jsbsim-full, 0.02-s actuator lags, a 5-Hz filter on the accelerations: the filter is slower than the
    actuators, so unfiltered positions make the increment inconsistent and the errors grow (measured: theta 1.31,
    phi 1.65 deg, controls at their limits) where synchronised positions recover (0.59, 0.73 deg). With lags
    slower than the filter (0.05 s) the order reverses (docs: theory)."""
    lag = "plant.actuator_lag_s={aileron=0.02, rudder=0.02, elevator=0.02}"
    synchronised = _fly("indi", lag, "controller.indi.filter_hz=5", plant="jsbsim-full", duration=3.0)
    unsynchronised = _fly("indi", lag, "controller.indi.filter_hz=5", "controller.indi.synchronised=false",
                          plant="jsbsim-full", duration=3.0)
    assert synchronised.status == "ok"
    assert _worst(unsynchronised) > 1.5 * _worst(synchronised)
    assert unsynchronised.metrics["t_at_limit_s"] > synchronised.metrics["t_at_limit_s"]


@pytest.mark.slow
def test_independent_gyro_delays_are_synchronised_per_axis():
    """p, q and r delayed 3, 0 and 1 periods: each actuator's position is delayed like the rate of the axis it
    drives (aileron p, rudder r, elevator q), so every channel's increment compares signals of one age and INDI
    tracks; the positions all delayed by the oldest (3) would leave the pitch channel unsynchronised."""
    from jsb_npc.control.indi import INDI_AXES

    assert INDI_AXES == {"aileron": "p", "rudder": "r", "elevator": "q"}
    run = _fly("indi", "sensors.p.delay_periods=3", "sensors.q.delay_periods=0", "sensors.r.delay_periods=1")
    assert run.status == "ok" and _worst(run) < 0.1
