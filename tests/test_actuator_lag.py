"""plant.actuator_lag_s on jsbsim-full: a first-order lag of time constant tau before the rate/position-limited
actuator (JSBSim's <lag_filter>); without it the command goes straight into the actuator, as before."""

from __future__ import annotations

import math

import numpy as np
import pytest

from jsb_npc import ScenarioError, load_case
from jsb_npc.sim.build import make_plant

DT = 0.001


def _full(*overrides):
    return load_case("A1.2").for_plant("jsbsim-full").with_overrides(list(overrides))


def _step_response(control: str, step_deg: float, *overrides, steps: int = 400) -> np.ndarray:
    """The surface position (rad) after each 1-ms frame of an open-loop step of `step_deg` from trim."""
    plant = make_plant(_full(*overrides))
    try:
        plant.reset(plant.trim_state())
        index = ("aileron", "rudder", "elevator").index(control)
        u = [0.0, 0.0, 0.0]
        u[index] = math.radians(step_deg)
        start = plant.property(f"npc/{control}-pos-rad")
        position = []
        for _ in range(steps):
            plant.step(u, 1)
            position.append(plant.property(f"npc/{control}-pos-rad") - start)
        return np.array(position)
    finally:
        plant.close()


@pytest.mark.slow
@pytest.mark.parametrize("control, tau", [("aileron", 0.05), ("elevator", 0.1)])
def test_a_step_command_gives_a_first_order_surface_response_with_time_constant_tau(control, tau):
    """JSBSim's lag filter is the bilinear (Tustin) discretisation of c1/(s + c1): its pole cb = (2 - dt/tau)/(2 +
    dt/tau), so -dt/ln(cb) = tau (1 - (dt/tau)^2/12 + ...), 3e-5 relative at dt/tau = 0.02; the response is the
    continuous one delayed by dt/2 (the first frame's output is ca = dt/(2 tau + dt), the continuous response at
    dt/2). A 1-deg step stays below the rate limits (tau 0.05 s: 20 deg/s at most), so the fitted tau (log-linear
    over 0.2..3 tau, which the delay does not change) is within 0.5 %, and 63.2 % is first reached in the frame
    ending at tau + dt (crossing at tau + dt/2)."""
    y = _step_response(control, 1.0, f"plant.actuator_lag_s.{control}={tau}", steps=int(8 * tau / DT)) / math.radians(1.0)
    t = DT * np.arange(1, len(y) + 1)
    window = (t > 0.2 * tau) & (t < 3 * tau)
    slope = np.polyfit(t[window], np.log(1.0 - y[window]), 1)[0]
    assert -1.0 / slope == pytest.approx(tau, rel=0.005)
    t63 = t[np.argmax(y >= 1 - math.exp(-1))]
    assert t63 == pytest.approx(tau + DT, abs=1e-9)
    assert y[-1] == pytest.approx(1.0, abs=1e-3)  # unit gain: e^-8 = 3e-4 left after 8 tau


def test_the_lag_comes_before_the_rate_limit():
    """tau = 0.02 s on a 10-deg aileron step asks 500 deg/s at first; the actuator after the lag holds 100 deg/s."""
    y = np.degrees(_step_response("aileron", 10.0, "plant.actuator_lag_s.aileron=0.02", steps=300))
    rate = np.diff(np.concatenate([[0.0], y])) / DT
    assert rate.max() == pytest.approx(100.0, rel=1e-6)
    assert y[-1] == pytest.approx(10.0, abs=1e-3)


def test_without_a_lag_the_command_goes_straight_to_the_rate_limited_actuator():
    y = np.degrees(_step_response("aileron", 2.0, steps=40))
    np.testing.assert_allclose(y[:20], 0.1 * np.arange(1, 21), atol=1e-12)  # 100 deg/s: 0.1 deg a frame
    np.testing.assert_allclose(y[20:], 2.0, atol=1e-12)
    assert _full("plant.actuator_lag_s.aileron=0") == _full()  # 0 = no lag: the nominal scenario
    assert "actuator_lag_s" not in _full().to_dict()["plant"]


@pytest.mark.parametrize("override, message", [
    ("plant.actuator_lag_s.flap=0.1", "unknown key 'plant.actuator_lag_s.flap'"),
    ("plant.actuator_lag_s.aileron=-0.1", "plant.actuator_lag_s.aileron: must be >= 0"),
    ("plant.actuator_lag_s.aileron=20", "plant.actuator_lag_s.aileron: 20 is out of range"),
])
def test_bad_lag_keys_are_one_line_errors(override, message):
    with pytest.raises(ScenarioError, match=message):
        _full(override)
    with pytest.raises(ScenarioError, match="plant.actuator_lag_s: applies to model 'jsbsim-full' only"):
        load_case("A1.2").with_overrides(["plant.actuator_lag_s.rudder=0.1"])
