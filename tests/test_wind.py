"""plant.wind_fps on the JSBSim plants. With plant.wind_start = "step" (the default) the air mass starts to move at
t = 0 (set after the initial condition), so at the first frame the air-relative velocity is the flight velocity minus
the wind, with the signs of [north, east, down] (where the air moves to) on an aircraft heading north, wings level,
theta = 0. With "steady" the aircraft starts trimmed in the moving air mass: it flies as in calm air (to the Earth's
rotation and curvature) while its ground velocity is the air-relative one plus the wind."""

from __future__ import annotations

import math

import numpy as np
import pytest

from jsb_npc import ScenarioError, build_simulation, load_case, run_scenario
from jsb_npc.sim.build import make_plant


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


def test_wind_stepping_in_on_the_predicted_input_delay_flies_refresh():
    """The predicted path's zero-length step at t = 0 would let a wind set after run_ic act one frame earlier than
    the refreshed path: a wind stepping in at t = 0 flies refresh, and the run says so."""
    base = load_case("A1.2").with_overrides(["plant.model=jsbsim", "plant.wind_fps=[0, 5, 0]", "duration_s=0.2"])
    run = run_scenario(base)
    assert run.meta["input_delay"] == "refresh" and "wind" in run.meta["input_delay_reason"]
    np.testing.assert_array_equal(run.data, run_scenario(base.with_overrides(["plant.input_delay=refresh"])).data)


# -- plant.wind_start = "steady" ------------------------------------------------------------------
STEADY = ("plant.wind_fps=[-20.0, 15.0, 0.0]", "plant.wind_start=steady")
GROUND_VELOCITY = ("velocities/v-north-fps", "velocities/v-east-fps", "velocities/v-down-fps")
WIND = ("atmosphere/wind-north-fps", "atmosphere/wind-east-fps", "atmosphere/wind-down-fps")


def _hold(model, *overrides, seconds=2.0):
    """(the state and airspeed at t = 0, the wind JSBSim holds, then every 0.1 s: state + V, and the ground velocity NED,
    and the trim state + V) of `model` reset at its trim and flown with u = 0."""
    plant = make_plant(load_case("A1.2").with_overrides([f"plant.model={model}", *overrides]))
    try:
        plant.reset(plant.trim_state())
        start = (*plant.state(), plant.air_data().V_fps)
        wind = [plant.property(n) for n in WIND]
        states, ground = [], []
        for _ in range(round(seconds / 0.1)):
            plant.step((0.0, 0.0, 0.0), 100)
            states.append((*plant.state(), plant.air_data().V_fps))
            ground.append([plant.property(n) for n in GROUND_VELOCITY])
        return np.array(start), np.array(wind), np.array(states), np.array(ground), (*plant.trim_state(),
                                                                                     plant.speed_altitude()[0])
    finally:
        plant.close()


@pytest.mark.parametrize("model, rad, fps", [("jsbsim", 1e-6, 1e-3), ("jsbsim-full", 1e-5, 1e-2)])
def test_trimmed_in_a_steady_wind_the_aircraft_flies_as_in_calm_air_and_drifts_with_it(model, rad, fps):
    """A 20-ft/s wind to the south and 15 to the east (a headwind and a crosswind from the left) with wind_start =
    "steady": at t = 0 JSBSim's alpha, beta and airspeed are the trim ones (1e-12 rad, 1e-9 ft/s) and its atmosphere
    holds the wind (1e-9 ft/s); over 2 s of trimmed flight p, q, r, alpha, beta, phi, theta stay those of calm air
    within `rad` and V within `fps` while the ground velocity differs from calm air's by the wind vector within `fps`.
    Measured: jsbsim (non-rotating, nearly flat) 7e-8 rad, 4e-8 ft/s, 6e-5 ft/s; jsbsim-full (rotating WGS84 Earth:
    Coriolis and the transport rate differ with the ground speed) 2.5e-6 rad, 4e-5 ft/s, 1.2e-3 ft/s (vertical)."""
    start, wind, states, ground, trim = _hold(model, *STEADY)
    _, calm_wind, calm_states, calm_ground, _ = _hold(model)
    assert start[:7] == pytest.approx(trim[:7], abs=1e-12) and start[7] == pytest.approx(trim[7], abs=1e-9)
    assert wind == pytest.approx([-20.0, 15.0, 0.0], abs=1e-9) and np.abs(calm_wind).max() < 1e-12
    assert np.abs(states[:, :7] - calm_states[:, :7]).max() < rad
    assert np.abs(states[:, 7] - calm_states[:, 7]).max() < fps
    np.testing.assert_allclose(ground - calm_ground, np.broadcast_to([-20.0, 15.0, 0.0], ground.shape), atol=fps)


def test_a_stepped_wind_is_what_the_steady_start_avoids():
    """The same wind as a step (the default): at t = 0 the aircraft is trimmed in calm air, so the first frame sees
    beta = asin(-15 / V) and the headwind in the airspeed (test above), and over 2 s the state leaves calm air's by far
    more than the steady start's 1e-6 rad."""
    _, _, states, _, _ = _hold("jsbsim", "plant.wind_fps=[-20.0, 15.0, 0.0]")
    _, _, calm, _, _ = _hold("jsbsim")
    assert np.degrees(np.abs(states[:, 4] - calm[:, 4]).max()) > 0.5  # beta


@pytest.mark.slow
@pytest.mark.parametrize("model, extra, angles_deg, controls_deg", [
    ("jsbsim", ["plant.input_delay=refresh"], 1e-4, 1e-4),
    ("jsbsim-full", ["command.schedule=[[0,[10,0,30]],[4,[0,0,0]]]"], 0.01, 0.02),
])
def test_closed_loop_in_a_steady_wind_tracks_as_in_calm_air(model, extra, angles_deg, controls_deg):
    """10 s closed loop, trimmed in the steady wind against calm air: alpha, beta, phi, theta and the three controls
    within the stated tolerance (deg). jsbsim (non-rotating, nearly flat planet), A1.2 itself: measured 4e-6 deg in the
    angles, 5e-6 deg in the controls. jsbsim-full (rotating WGS84 Earth: Coriolis and the transport rate differ with the
    ground speed, and the altitude, so the density, drifts by 0.03 ft) on a gentler maneuver that stays off the actuator
    limits (A1.2 rides them there, where any difference grows): 0.002 deg, 0.006 deg in the elevator."""
    base = load_case("A1.2").with_overrides([f"plant.model={model}", *extra])
    calm, steady = run_scenario(base), run_scenario(base.with_overrides(list(STEADY)))
    assert calm.status == steady.status == "ok"
    for name in ("alpha", "beta", "phi", "theta"):
        assert np.degrees(np.abs(steady.column(name) - calm.column(name)).max()) < angles_deg, name
    for name in ("aileron", "rudder", "elevator"):
        assert np.degrees(np.abs(steady.column(name) - calm.column(name)).max()) < controls_deg, name


@pytest.mark.slow
def test_steady_wind_on_the_predicted_input_delay_path_stays_within_1e_3_deg_of_the_refresh():
    """The kernel flies the default predicted input delay in a steady wind (no wind step at t = 0 for its
    zero-length step to move): alpha, beta, phi, theta within 1e-3 deg of the refreshed path over A1.2."""
    base = load_case("A1.2").with_overrides(["plant.model=jsbsim", *STEADY])
    predicted, refreshed = run_scenario(base), run_scenario(base.with_overrides(["plant.input_delay=refresh"]))
    assert predicted.meta["input_delay"] == "predict"
    for state in ("alpha", "beta", "phi", "theta"):
        assert np.degrees(np.abs(predicted.column(state) - refreshed.column(state)).max()) < 1e-3, state


def test_wind_start_is_step_by_default_and_steady_takes_a_horizontal_wind():
    jsbsim = load_case("A1.2").with_overrides(["plant.model=jsbsim"])
    assert jsbsim.plant.wind_start == "step" and "wind_start" not in jsbsim.to_dict()["plant"]
    assert jsbsim.with_overrides(["plant.wind_start=steady"]) == jsbsim  # no wind: the same run
    steady = jsbsim.with_overrides(list(STEADY))
    assert steady.to_dict()["plant"]["wind_start"] == "steady" and steady.with_overrides([]) == steady
    with pytest.raises(ScenarioError, match=r"plant.wind_start: 'steady' takes a horizontal wind .* plant.wind_fps\[2\] "
                                            "is 2, allowed 0"):
        jsbsim.with_overrides(["plant.wind_fps=[1.0, 0, 2.0]", "plant.wind_start=steady"])
    with pytest.raises(ScenarioError, match="plant.wind_start: 'gradual' is not allowed; allowed: step, steady"):
        jsbsim.with_overrides(["plant.wind_start=gradual"])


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


def test_a_gust_is_refused_where_it_cannot_start_on_time_and_flies_refresh():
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
        run = simulation.run(x0)
    finally:
        simulation.plant.close()
    assert run.meta["input_delay"] == "refresh" and "gust" in run.meta["input_delay_reason"]
    calm, x0 = build_simulation(base.with_overrides(["duration_s=0.5", "plant.input_delay=refresh"]))
    try:
        quiet = calm.run(x0)
    finally:
        calm.plant.close()
    rows = run.column("t") <= 0.1
    np.testing.assert_array_equal(run.data[rows], quiet.data[rows])  # nothing before the gust
    assert not np.array_equal(run.column("alpha"), quiet.column("alpha"))
