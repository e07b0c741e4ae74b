"""The full-nonlinear, variable-speed aircraft: generated XML, coefficients, trim, speed, actuators,
throttle policies, the scheduled law, and the robustness study."""

from __future__ import annotations

import math

import numpy as np
import pytest

from jsb_npc import load_case, run_scenario
from jsb_npc.aircraft.data import aircraft_models_dir
from jsb_npc.aircraft.flight_condition import load_flight_condition
from jsb_npc.aircraft.full_xml import FULL_AIRCRAFT, full_xml, nondimensional_coefficients
from jsb_npc.aircraft.airframe import default_actuators, load_airframe
from jsb_npc.aircraft.model import PaperAircraftModel
from jsb_npc.plants import PaperPlant
from jsb_npc.plants.jsbsim_full import FullJSBSimPlant
from jsb_npc.aircraft.atmosphere import G0_FPS2
from jsb_npc.plants.trim import TrimError, trim_level_flight


def full_plant(fc, stall=False, actuators=None, speed_factor=1.0):
    """jsbsim-full trimmed in level flight at fc's altitude and speed_factor x its speed."""
    actuators = actuators or default_actuators()
    trim = trim_level_flight(fc, speed_factor * fc.V_fps, stall, actuators, 0.001)
    return FullJSBSimPlant(fc, trim, 0.001, stall=stall, actuators=actuators)


def test_committed_full_xml_is_what_the_generator_writes():
    path = aircraft_models_dir() / FULL_AIRCRAFT / f"{FULL_AIRCRAFT}.xml"
    assert path.read_text() == full_xml(load_flight_condition("FC1"), load_airframe()), "run scripts/generate_aircraft.py"


def test_coefficients_give_back_the_fc1_derivatives():
    """Dimensionalise the coefficients again at FC1 (independent arithmetic) and compare."""
    fc1, air = load_flight_condition("FC1"), load_airframe()
    k = nondimensional_coefficients(fc1, air)
    q, V, S, b, c = fc1.qbar_psf, fc1.V_fps, air["wing_area_ft2"], air["wingspan_ft"], air["chord_ft"]
    d = fc1.derivatives
    assert k["Cl_p"] * q * S * b * (b / (2 * V)) / air["ixx_slug_ft2"] == pytest.approx(d["l_p"])
    assert k["Cn_dr"] * q * S * b / air["izz_slug_ft2"] == pytest.approx(d["n_dr"])
    m_q = k["Cm_q"] * q * S * c * (c / (2 * V)) / air["iyy_slug_ft2"]
    m_alphadot = k["Cm_alphadot"] * q * S * c * (c / (2 * V)) / air["iyy_slug_ft2"]
    assert m_q + m_alphadot == pytest.approx(d["mbar_q"])
    mass = air["weight_lbf"] / G0_FPS2
    assert -k["CL_alpha"] * q * S / (mass * V) == pytest.approx(d["z_alpha"])
    assert k["CL_0"] == pytest.approx(0.130, abs=1e-3) and k["CL_alpha"] == pytest.approx(3.77, abs=0.01)


@pytest.mark.parametrize("name, alpha_deg", [("FC1", 1.48), ("FC2", 0.94)])
def test_level_trim_is_an_equilibrium(name, alpha_deg):
    fc = load_flight_condition(name)
    plant = full_plant(fc)
    trim = plant.trim
    assert trim.residual < 1e-6 and 0.0 < trim.throttle < 0.99
    assert math.degrees(trim.alpha_rad) == pytest.approx(alpha_deg, abs=0.01)
    x0 = plant.trim_state()
    plant.reset(x0)
    plant.step((0.0, 0.0, 0.0), 2000)
    drift = np.degrees(np.abs(np.subtract(plant.state(), x0)))
    assert drift.max() < 0.05, drift  # the rotating WGS84 Earth and fuel burn move it slightly
    assert abs(plant.air_data()[0] / fc.V_fps - 1.0) < 1e-3


def test_trim_failure_names_the_condition():
    fc = load_flight_condition("FC1")
    with pytest.raises(TrimError, match=r"no level-flight trim for jsbsim-full at FC1 \(20000 ft, V = 1866"):
        trim_level_flight(fc, 2.0 * fc.V_fps, False, default_actuators(), 0.001)


def _doublet_response(plant, x0, channel, amplitude=math.radians(1.0), seconds=3.0):
    plant.reset(x0)
    states = [plant.state()]
    for k in range(round(seconds / 0.001)):
        t = k * 0.001
        u = [0.0, 0.0, 0.0]
        u[channel] = amplitude if 0.5 <= t < 1.5 else -amplitude if 1.5 <= t < 2.5 else 0.0
        plant.step(u, 1)
        states.append(plant.state())
    states = np.array(states)
    return states - states[0]


@pytest.mark.parametrize("channel, states", [(0, (0, 5)), (1, (2, 4)), (2, (1, 3))],
                         ids=["aileron: p, phi", "rudder: r, beta", "elevator: q, alpha"])
def test_small_doublets_agree_with_the_paper_model_at_fc1(channel, states):
    """Same airplane at its design point: the main responses within 10 % (speed, gravity and actuators differ)."""
    fc = load_flight_condition("FC1")
    full = full_plant(fc)
    a = _doublet_response(PaperPlant(fc), (0.0, 0.0, 0.0, fc.alpha0_rad, 0.0, 0.0, 0.0), channel)
    b = _doublet_response(full, full.trim_state(), channel)
    for i in states:
        peak = np.abs(a[:, i]).max()
        assert np.abs(a[:, i] - b[:, i]).max() < 0.10 * peak, (i, np.abs(a[:, i] - b[:, i]).max() / peak)


def test_actuator_rate_and_position_limits_in_both_directions():
    """Command +20 deg, then -40 deg of elevator: the surface ramps at the rate limit up and down (slope fitted),
    and stops at each position limit. JSBSim's actuator clips after its rate limiter, whose state runs on to
    the command behind the stop: leaving the +10-deg stop waits (20 + trim - 10) / 40 s. (The law clips u to the
    position limits on this plant, so its commands never wind it up.)"""
    fc = load_flight_condition("FC2")
    plant = full_plant(fc, actuators={**default_actuators(), "elevator": (-15.0, 10.0, 40.0)})
    plant.reset(plant.trim_state())
    positions = []
    for command, steps in ((20.0, 800), (-40.0, 1200)):
        for _ in range(steps):
            plant.step((0.0, 0.0, math.radians(command)), 1)
            positions.append(math.degrees(plant.property("npc/elevator-pos-rad")))
    up, down = np.array(positions[:800]), np.array(positions[800:])
    t = np.arange(100) * 0.001
    assert np.polyfit(t, up[50:150], 1)[0] == pytest.approx(40.0, rel=1e-3)
    assert np.polyfit(t, down[300:400], 1)[0] == pytest.approx(-40.0, rel=1e-3)
    windup_ms = (20.0 + math.degrees(plant.trim.elevator_rad) - 10.0) / 40.0 * 1000.0
    assert np.argmax(down < 10.0 - 1e-9) == pytest.approx(windup_ms, abs=1.5)
    assert up.max() == pytest.approx(10.0, abs=1e-9) and down.min() == pytest.approx(-15.0, abs=1e-9)


@pytest.mark.slow
def test_speed_is_free_and_the_throttle_policies_act():
    base = load_case("A1.2").with_overrides(["plant.model=jsbsim-full", "duration_s=6"])
    V = {}
    for throttle in ("trim", "idle", "full", "speed-hold"):
        frame = run_scenario(base.with_overrides([f"plant.throttle={throttle}"])).to_pandas()
        V[throttle] = frame["V_fps"].to_numpy()
        assert frame["V_fps"].iloc[0] == pytest.approx(781.5, abs=0.1)
    assert V["trim"].min() < 0.8 * V["trim"][0]  # the pull-up costs more than 20 % of the speed
    assert V["idle"][-1] < V["trim"][-1] < V["full"][-1]
    assert abs(V["speed-hold"][-1] - V["speed-hold"][0]) < abs(V["trim"][-1] - V["trim"][0])


def test_scheduled_model_equals_fc2_when_fed_fc2_speed_and_qbar():
    fc1, fc2 = load_flight_condition("FC1"), load_flight_condition("FC2")
    model = PaperAircraftModel(fc1)
    model.set_air_data(fc2.V_fps, fc2.qbar_psf)
    for name, value in fc2.derivatives.items():
        assert model.derivatives[name] == pytest.approx(value, rel=1e-12), name
    assert model.g_over_V == pytest.approx(fc2.g_over_V, rel=1e-12)
    reference = PaperAircraftModel(fc2)
    x = (0.2, 0.1, -0.1, 0.3, 0.05, 0.8, 0.4)
    np.testing.assert_allclose(model.drift(x), reference.drift(x), rtol=1e-12)


def test_scheduled_law_is_independent_of_its_design_condition():
    """The rescaling rule is multiplicative, so FC1- and FC2-based scheduled laws coincide."""
    runs = [run_scenario(load_case("A1.2").with_overrides(["plant.model=jsbsim-full", "duration_s=2",
                                                           "controller.scheduled=true", f"controller.flight_condition={fc}"]))
            for fc in ("FC1", "FC2")]
    np.testing.assert_allclose(runs[0].data, runs[1].data, rtol=1e-9, atol=1e-12)


def test_stall_model_saturates_lift():
    fc = load_flight_condition("FC2")
    cl = {}
    for stall in (False, True):
        plant = full_plant(fc, stall=stall)
        plant.reset((0.0, 0.0, 0.0, math.radians(30.0), 0.0, 0.0, math.radians(30.0)))
        plant.step((0.0, 0.0, 0.0), 1)
        cl[stall] = plant.property("npc/CL")
    assert cl[False] > 1.8 and 0.9 < cl[True] < 1.2


def test_full_only_keys_are_refused_elsewhere():
    from jsb_npc.scenario import ScenarioError

    with pytest.raises(ScenarioError, match="plant.throttle: applies to model 'jsbsim-full' only"):
        load_case("A1.2").with_overrides(["plant.throttle=idle"])


@pytest.mark.slow
def test_robustness_is_the_shipped_study_and_gives_todays_numbers(tmp_path, in_process_cluster):
    """`jsb-npc robustness --quick` (8 runs of the shipped study on a LocalCluster) writes the grid's table and
    figures, and every row equals the run built the way the grid's points always were (GridPoint.overrides)."""
    import pandas as pd

    from jsb_npc.studies.grid import quick_grid
    from jsb_npc.studies.robustness import robustness

    extra = ["duration_s=5"]
    paths = robustness(tmp_path, quick=True, extra=extra, jobs=1, verbose=False)
    assert paths["csv"].parent == tmp_path / "robustness-quick"  # never the full grid's report folder
    table = pd.read_csv(paths["csv"])
    points = quick_grid()
    assert len(table) == len(points) == 8
    for (_, row), point in zip(table.iterrows(), points):
        assert (row["speed_offset_pct"], row["throttle"], row["design_fc"], row["variant"], row["actuators"]) == \
            (point.speed_offset_pct, point.throttle, point.design_fc, point.variant, point.actuators)
    for i in (0, 5):  # two grid points flown here the old way: the same metrics, bit for bit
        m = run_scenario(load_case("A1.2").with_overrides(points[i].overrides() + extra)).metrics
        assert [table.loc[i, f"e_max_{o}_deg"] for o in ("theta", "beta", "phi")] == list(m["e_max_deg"].values())
        assert table.loc[i, "dV_min_pct"] == m["speed_change_pct"] and table.loc[i, "nz_max_g"] == m["nz_max_g"]
    low = table[table["speed_offset_pct"] == -20.0]
    assert (low["dV_min_pct"] < -20).all()
    fixed, scheduled = (low[(low["variant"] == v) & (low["throttle"] == "trim")].iloc[0] for v in ("fixed", "scheduled"))
    assert scheduled["e_max_phi_deg"] < fixed["e_max_phi_deg"]  # the scheduled law follows the lost speed
    for key in ("markdown", "html", "grid_figure_unlimited", "worst_figure"):
        assert paths[key].is_file()
    assert (paths["worst_run"] / "history.csv").is_file()
    assert list((tmp_path / "robustness-quick-runs" / "runs").glob("part-*.parquet"))  # the study's dataset beside it


@pytest.mark.parametrize("case", ["A1.2 on jsbsim-full", "F16.1"])
def test_the_engines_start_at_their_steady_state_at_the_trim_throttle(case):
    """JSBSim's init_running puts every engine's steady state at full throttle; each run starts them at the trim's
    throttle instead: held there, their spools do not move (before: N2 100 % at the start, 83 % two seconds on)."""
    from jsb_npc.sim.build import build_simulation

    scenario = load_case(case.split()[0])
    if "jsbsim-full" in case:
        scenario = scenario.with_overrides(["plant.model=jsbsim-full"])
    plant = build_simulation(scenario)[0].plant
    plant.reset(plant.trim_state())
    engines = range(plant.fdm.get_propulsion().get_num_engines())
    start = [plant.fdm[f"propulsion/engine[{i}]/n2"] for i in engines]
    plant.step((0.0, 0.0, 0.0), 2000)
    assert [plant.fdm[f"propulsion/engine[{i}]/n2"] for i in engines] == pytest.approx(start, abs=1e-6)
    assert max(start) < 95.0  # not the full-throttle spool
    plant.close()
