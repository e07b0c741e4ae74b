"""plant.wind_fps on the JSBSim plants: the air mass starts to move at t = 0 (set after the initial condition), so
at the first frame the air-relative velocity is the flight velocity minus the wind, with the signs of
[north, east, down] (where the air moves to) on an aircraft heading north, wings level, theta = 0."""

from __future__ import annotations

import math

import numpy as np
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


GUST = "plant.gust={start_s=0.2, startup_s=0.5, steady_s=1.0, end_s=0.5, magnitude_fps=10.0, direction=[0, 0, 2]}"


def _profile(elapsed, startup=0.5, steady=1.0, end=0.5, magnitude=10.0):
    """The 1-cosine gust's magnitude `elapsed` s after its start."""
    if elapsed < 0:
        return 0.0
    if elapsed < startup:
        return magnitude * (1 - math.cos(math.pi * elapsed / startup)) / 2
    if elapsed < startup + steady:
        return magnitude
    if elapsed < startup + steady + end:
        return magnitude * (1 + math.cos(math.pi * (elapsed - startup - steady) / end)) / 2
    return 0.0


def test_a_one_minus_cosine_gust_has_its_profile_and_lowers_alpha_by_w_over_v():
    """A 10-ft/s downward gust (local frame, direction scaled to the magnitude) from t = 0.2 s: the wind acting over the
    frame that starts at t is the 1-cosine profile at t - 0.2 s (to 1e-9 ft/s); 0.1 s into it alpha has dropped by
    atan(w/V) within 10 % (the aircraft's own heave and pitch response over 0.1 s takes back about 5 %)."""
    plant = make_plant(load_case("A1.2").with_overrides(["plant.model=jsbsim", GUST]))
    try:
        plant.reset(plant.trim_state())
        a0, V0, wind, alpha = plant.fc.alpha0_rad, plant.fc.V_fps, [], []
        for _ in range(2500):
            plant.step((0.0, 0.0, 0.0), 1)
            wind.append(plant.property("atmosphere/total-wind-down-fps"))
            alpha.append(plant.state()[3])
    finally:
        plant.close()
    for k in range(2500):  # frame k + 1 starts at t = k ms
        assert wind[k] == pytest.approx(_profile(k * 0.001 - 0.2), abs=1e-9), k
    k = 300
    expected = math.atan2(V0 * math.sin(a0) - wind[k], V0 * math.cos(a0)) - a0
    assert expected < 0 and alpha[k] - a0 == pytest.approx(expected, rel=0.1)


def test_a_gust_is_refused_where_it_cannot_start_on_time_and_flies_the_reference_loop():
    base = load_case("A1.2").with_overrides(["plant.model=jsbsim"])
    with pytest.raises(ScenarioError, match="plant.gust.start_s: 0.0105 s is not a whole number of controller periods"):
        base.with_overrides(["timing.control_dt_s=0.01", GUST.replace("start_s=0.2", "start_s=0.0105")])
    with pytest.raises(ScenarioError, match=r"plant.gust.direction: expected \[x, y, z\]"):
        base.with_overrides(["plant.gust={magnitude_fps=3.0}"])
    with pytest.raises(ScenarioError, match="plant.gust.frame: 'earth' is not allowed"):
        base.with_overrides(["plant.gust={magnitude_fps=3.0, direction=[1, 0, 0], frame='earth'}"])
    with pytest.raises(ScenarioError, match="plant.gust: applies to the JSBSim plants only"):
        load_case("A1.2").with_overrides(["plant.gust={magnitude_fps=3.0, direction=[1, 0, 0]}"])
    assert base.with_overrides(["plant.gust={magnitude_fps=0.0}"]) == base
    simulation, x0 = build_simulation(base.with_overrides(["duration_s=0.5", GUST.replace("start_s=0.2", "start_s=0.1")]))
    try:
        assert supports(simulation) == "a 1-cosine gust"
        run = simulation.run(x0)
    finally:
        simulation.plant.close()
    calm, x0 = build_simulation(base.with_overrides(["duration_s=0.5"]))
    try:
        quiet = calm.run(x0, engine="reference")
    finally:
        calm.plant.close()
    rows = run.column("t") <= 0.1
    np.testing.assert_array_equal(run.data[rows], quiet.data[rows])  # nothing before the gust
    assert not np.array_equal(run.column("alpha"), quiet.column("alpha"))
