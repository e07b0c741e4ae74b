"""plant.wind_fps on the JSBSim plants: the air mass starts to move at t = 0 (set after the initial condition), so
at the first frame the air-relative velocity is the flight velocity minus the wind, with the signs of
[north, east, down] (where the air moves to) on an aircraft heading north, wings level, theta = 0."""

from __future__ import annotations

import math

import pytest

from jsb_npc import ScenarioError, build_simulation, load_case
from jsb_npc.sim.build import make_plant
from jsb_npc.sim.compiled import supports


def _first_frame(*overrides):
    """(V_fps, alpha, beta) after one 1-ms frame from trim with u = 0, and the trim V and alpha."""
    plant = make_plant(load_case("A1.2").with_overrides(["plant.model=jsbsim", *overrides]))
    try:
        plant.reset(plant.trim_state())
        plant.step((0.0, 0.0, 0.0), 1)
        x = plant.state()
        return plant.air_data().V_fps, x[3], x[4], plant.fc.V_fps, plant.fc.alpha0_rad
    finally:
        plant.close()


def test_a_headwind_raises_the_airspeed_by_the_wind():
    """Heading north, wind-north = -20 ft/s (air moving south): V_air = |(V cos a0 + 20, V sin a0)|; within 2 % of the
    20-ft/s change (one frame of the plant's own speed-hold drag, 10/s, takes 1 %)."""
    V, alpha, _, V0, a0 = _first_frame("plant.wind_fps=[-20.0, 0.0, 0.0]")
    expected = math.hypot(V0 * math.cos(a0) + 20.0, V0 * math.sin(a0))
    assert V - V0 == pytest.approx(expected - V0, rel=0.02)
    assert alpha < a0  # the same w over a larger u


def test_a_downward_wind_lowers_alpha_and_a_wind_to_the_east_gives_negative_beta():
    """wind-down +15 ft/s (air sinking): w_air = V sin a0 - 15, alpha = atan2(w_air, V cos a0), about -0.9 deg; wind-east
    +15 ft/s (air moving to the right of a northbound aircraft, so the relative wind comes from its left): beta =
    asin(-15 / V_air), about -0.9 deg. Each within 2 % of its change."""
    _, alpha, beta, V0, a0 = _first_frame("plant.wind_fps=[0.0, 0.0, 15.0]")
    expected = math.atan2(V0 * math.sin(a0) - 15.0, V0 * math.cos(a0))
    assert alpha - a0 == pytest.approx(expected - a0, rel=0.02)
    assert beta == pytest.approx(0.0, abs=1e-6)
    V, alpha, beta, V0, a0 = _first_frame("plant.wind_fps=[0.0, 15.0, 0.0]")
    assert beta == pytest.approx(math.asin(-15.0 / math.hypot(V0, 15.0)), rel=0.02)
    assert alpha == pytest.approx(a0, abs=1e-4)


def test_calm_air_is_the_nominal_scenario_and_wind_is_refused_on_the_paper_plant():
    nominal = load_case("A1.2")
    assert nominal.with_overrides(["plant.wind_fps=[0, 0, 0]"]) == nominal
    assert "wind_fps" not in nominal.to_dict()["plant"]
    with pytest.raises(ScenarioError, match=r"plant.wind_fps: applies to the JSBSim plants only"):
        nominal.with_overrides(["plant.wind_fps=[1.0, 0, 0]"])
    with pytest.raises(ScenarioError, match=r"plant.wind_fps: expected \[north, east, down\]"):
        nominal.with_overrides(["plant.model=jsbsim", "plant.wind_fps=[1.0, 0]"])
    with pytest.raises(ScenarioError, match=r"plant.wind_fps\[2\]: 10000.0 is out of range"):
        nominal.with_overrides(["plant.model=jsbsim", "plant.wind_fps=[0, 0, 1e4]"])


def test_wind_on_the_predicted_input_delay_path_flies_the_reference_loop():
    """The kernel's predicted path makes a zero-length step at t = 0, which lets a wind set after run_ic act one frame
    earlier than in the reference loop; so the reference flies it (refresh, none and jsbsim-full: kernel test)."""
    simulation, _ = build_simulation(load_case("A1.2").with_overrides(["plant.model=jsbsim", "plant.wind_fps=[0, 5, 0]"]))
    try:
        assert supports(simulation) == "steady wind with input_delay = predict"
    finally:
        simulation.plant.close()
