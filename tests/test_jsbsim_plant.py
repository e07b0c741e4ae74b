"""The JSBSim truth plant: generated XML, equilibrium, the doublet agreement with the paper model,
the refreshed input, bit-identical reruns, catalogue checks, silence, phi unwrapping and departure."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

from jsb_npc import load_case, run_scenario
from jsb_npc.aircraft.data import aircraft_models_dir
from jsb_npc.aircraft.flight_condition import load_flight_condition
from jsb_npc.aircraft.airframe import load_airframe
from jsb_npc.aircraft.paper_xml import KINEMATICS_PROPERTY, aircraft_name, paper_matching_xml
from jsb_npc.plants import PaperPlant, PlantError
from jsb_npc.plants.jsbsim_plant import JSBSimPlant

STATE_LABELS = ("p", "q", "r", "alpha", "beta", "phi", "theta")


def jsbsim_plant(fc, paper_kinematics=True, **kw):
    return JSBSimPlant(aircraft_name(fc), fc, 0.001, settings={KINEMATICS_PROPERTY: float(paper_kinematics)}, **kw)


@pytest.mark.parametrize("fc_name", ["FC1", "FC2"])
def test_committed_xml_is_what_the_generator_writes(fc_name):
    fc = load_flight_condition(fc_name)
    path = aircraft_models_dir() / aircraft_name(fc) / f"{aircraft_name(fc)}.xml"
    assert path.read_text() == paper_matching_xml(fc, load_airframe()), "run scripts/generate_aircraft.py"


def test_xml_has_no_output_or_input_elements():
    """Stock aircraft write files through <output> and open sockets through <input>; ours have neither."""
    import xml.etree.ElementTree as ET

    paths = list(aircraft_models_dir().glob("npc_*/npc_*.xml"))
    assert len(paths) == 3
    for path in paths:
        root = ET.parse(path).getroot()
        assert root.find("output") is None and root.find("input") is None


@pytest.mark.parametrize("fc_name", ["FC1", "FC2"])
@pytest.mark.parametrize("paper_kinematics", [False, True])
def test_trim_state_is_an_equilibrium(fc_name, paper_kinematics):
    fc = load_flight_condition(fc_name)
    plant = jsbsim_plant(fc, paper_kinematics)
    x0 = (0.0, 0.0, 0.0, fc.alpha0_rad, 0.0, 0.0, fc.theta0_rad)
    plant.reset(x0)
    plant.step((0.0, 0.0, 0.0), 3000)
    drift = np.abs(np.subtract(plant.state(), x0))
    assert drift.max() < 1e-5, dict(zip(STATE_LABELS, drift))  # theta: the 1e9-ft planet's curvature, ~2e-6 rad
    assert drift[[0, 1, 2, 3, 4, 5]].max() < 1e-7
    assert abs(plant.air_data()[0] - fc.V_fps) < 1e-6


def _doublet(t, channel, amplitude=math.radians(3.0)):
    u = [0.0, 0.0, 0.0]
    if 0.5 <= t < 1.5:
        u[channel] = amplitude
    elif 1.5 <= t < 2.5:
        u[channel] = -amplitude
    return u


def _fly_open_loop(plant, fc, channel, seconds=5.0, dt=0.001):
    plant.reset((0.0, 0.0, 0.0, fc.alpha0_rad, 0.0, 0.0, fc.theta0_rad))
    states = [plant.state()]
    for k in range(round(seconds / dt)):
        plant.step(_doublet(k * dt, channel), 1)
        states.append(plant.state())
    return np.array(states)


@pytest.mark.parametrize("fc_name", ["FC1", "FC2"])
@pytest.mark.parametrize("channel", [0, 1, 2], ids=["aileron", "rudder", "elevator"])
def test_doublets_jsbsim_with_paper_kinematics_match_the_paper_model(fc_name, channel):
    """Max |JSBSim - paper model| within 1 % of each state's peak excursion over 5 s (JSBSim at 1 ms)."""
    fc = load_flight_condition(fc_name)
    reference = _fly_open_loop(PaperPlant(fc, 0.001), fc, channel)
    jsb = _fly_open_loop(jsbsim_plant(fc), fc, channel)
    peak = np.abs(reference - reference[0]).max(axis=0)
    relative = np.abs(jsb - reference).max(axis=0) / peak
    assert relative.max() < 0.01, dict(zip(STATE_LABELS, np.round(100 * relative, 3)))


def test_doublet_difference_is_integration_error():
    """Halving JSBSim's step halves the difference: first-order convergence to the paper model."""
    fc = load_flight_condition("FC2")
    reference = _fly_open_loop(PaperPlant(fc, 0.00025), fc, 1, seconds=3.0, dt=0.00025)
    errors = []
    for dt in (0.001, 0.0005):
        plant = JSBSimPlant(aircraft_name(fc), fc, dt, settings={KINEMATICS_PROPERTY: 1.0})
        states = _fly_open_loop(plant, fc, 1, seconds=3.0, dt=dt)
        stride = round(dt / 0.00025)
        errors.append(np.abs(states - reference[::stride]).max(axis=0))
    ratio = errors[0] / errors[1]
    assert np.all((ratio > 1.6) & (ratio < 2.5)), ratio


def test_refreshed_derivatives_remove_the_one_frame_delay():
    """A control written before a step acts in that step (as in the paper plant) only with the refresh.

    Euler integrators here, so that one JSBSim step is f(x0, u) dt exactly (AB2 would weigh it 1.5).
    """
    fc = load_flight_condition("FC2")
    x0 = (0.0, 0.0, 0.0, fc.alpha0_rad, 0.0, 0.0, 0.0)
    u = (math.radians(2.0), 0.0, math.radians(-2.0))
    expected = PaperPlant(fc, 0.001)
    expected.reset(x0)
    expected.step(u, 1)
    for refresh in (True, False):
        plant = jsbsim_plant(fc, refresh_derivatives=refresh, integrators=("euler",) * 4)
        plant.reset(x0)
        plant.step(u, 1)
        p, q = plant.state()[0], plant.state()[1]
        if refresh:
            assert p == pytest.approx(expected.state()[0], rel=1e-2)
            assert q == pytest.approx(expected.state()[1], rel=1e-2)
        else:
            assert abs(p) < 1e-15 and abs(q) < 1e-15  # the input only shows one frame later
            plant.step(u, 1)
            assert plant.state()[0] != 0.0


def test_rerun_is_bit_identical():
    scenario = load_case("A1.2").with_overrides(["plant.model=jsbsim", "duration_s=2"])
    a, b = run_scenario(scenario), run_scenario(scenario)
    assert np.array_equal(a.data, b.data)


def test_unknown_property_is_refused():
    fc = load_flight_condition("FC2")
    with pytest.raises(PlantError, match="npc/aileron-deg"):
        JSBSimPlant(aircraft_name(fc), fc, control_properties=("npc/aileron-deg", "npc/rudder-rad",
                                                               "npc/elevator-rad")).reset((0, 0, 0, 0.026, 0, 0, 0))
    with pytest.raises(PlantError, match="npc/kinematic"):
        JSBSimPlant(aircraft_name(fc), fc, settings={"npc/kinematic": 1.0}).reset((0, 0, 0, 0.026, 0, 0, 0))
    with pytest.raises(PlantError, match="no JSBSim aircraft"):
        JSBSimPlant("npc_fc9", fc)


@pytest.mark.slow
def test_jsbsim_run_is_silent_and_writes_only_its_run_folder(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "jsb_npc.cli", "run", "A1.2", "--plant", "jsbsim", "--out", "out",
                           "--set", "duration_s=1"], cwd=tmp_path, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""
    assert proc.stdout.count("\n") == 1 and proc.stdout.startswith("A1.2 [jsbsim]")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]
    assert len(list((tmp_path / "out").iterdir())) == 1
    assert sorted(p.name for p in next((tmp_path / "out").iterdir()).iterdir()) == ["history.csv", "history.png",
                                                                                   "meta.json", "metrics.json",
                                                                                   "scenario.toml"]


def test_no_instance_opens_an_aircrafts_input_sockets(monkeypatch):
    """Stock aircraft (737, A4, C130, ...) declare <input port=...>: JSBSim would listen on every interface from
    run_ic (and print a bind error per instance once the port is taken). Every instance has its input disabled
    before its first run_ic; the check spies on the calls instead of opening such a socket."""
    import jsbsim

    calls = []

    class Spy(jsbsim.FGFDMExec):
        def disable_input(self):
            calls.append((self, "disable_input"))
            super().disable_input()

        def run_ic(self):
            calls.append((self, "run_ic"))
            return super().run_ic()

    monkeypatch.setattr(jsbsim, "FGFDMExec", Spy)
    fc = load_flight_condition("FC1")
    for _ in range(2):  # every fresh instance
        jsbsim_plant(fc, paper_kinematics=False).reset((0.0, 0.0, 0.0, fc.alpha0_rad, 0.0, 0.0, 0.0))
    instances = {id(fdm): fdm for fdm, _ in calls}
    assert len(instances) == 2
    for fdm in instances.values():
        names = [name for who, name in calls if who is fdm]
        assert "run_ic" in names and names.index("disable_input") < names.index("run_ic"), names


def test_an_aircraft_jsbsim_cannot_load_is_one_line_with_jsbsims_reason(tmp_path):
    """JSBSim says why it refused a file on stdout, which the plant silences: the error names the missing file."""
    fc = load_flight_condition("FC1")
    name = aircraft_name(fc)
    text = (aircraft_models_dir() / name / f"{name}.xml").read_text()
    (tmp_path / name).mkdir()
    (tmp_path / name / f"{name}.xml").write_text(text.replace("</fdm_config>", '<system file="no_such_system"/></fdm_config>'))
    with pytest.raises(PlantError) as caught:
        jsbsim_plant(fc, aircraft_dir=tmp_path).reset((0.0, 0.0, 0.0, fc.alpha0_rad, 0.0, 0.0, 0.0))
    message = str(caught.value)
    assert message.startswith(f"JSBSim could not load aircraft {name!r} from {tmp_path}: ") and "\n" not in message
    assert "Could not open file: no_such_system" in message


def test_phi_is_unwrapped_through_180_deg():
    fc = load_flight_condition("FC2")
    plant = jsbsim_plant(fc, paper_kinematics=False)
    plant.reset((0.0, 0.0, 0.0, fc.alpha0_rad, 0.0, math.radians(170.0), 0.0))
    phis = [plant.state()[5]]
    for _ in range(1500):
        plant.step((math.radians(-4.0), 0.0, 0.0), 1)  # l_da < 0: negative aileron rolls right
        phis.append(plant.state()[5])
    phis = np.degrees(phis)
    assert phis[-1] > 185.0
    assert np.abs(np.diff(phis)).max() < 1.0


def test_departure_ends_the_run_and_keeps_history():
    result = run_scenario(load_case("A1.2").with_overrides(["plant.model=jsbsim", "plant.departure_alpha_deg=12"]))
    assert result.status == "diverged" and "alpha" in result.detail
    assert 10 < result.data.shape[0] < 10001


def test_air_data_columns_on_jsbsim():
    frame = run_scenario(load_case("A1.2").with_overrides(["plant.model=jsbsim", "duration_s=2"])).to_pandas()
    fc = load_flight_condition("FC2")
    assert np.allclose(frame["V_fps"], fc.V_fps, atol=0.05)  # the paper-matching aircraft holds its speed (1e-4)
    assert frame["qbar_psf"].iloc[0] == pytest.approx(fc.qbar_psf, rel=1e-3)
    assert frame["mach"].iloc[0] == pytest.approx(0.7, rel=1e-3)
    assert frame["nz_g"].iloc[0] == pytest.approx(1.0, abs=1e-3)
    assert frame["nz_g"].max() > 2.0  # the pull-up


def test_kinematic_gap_formula_matches_the_xml_correction_forces():
    """The Python statement of the exact-vs-paper kinematics and the XML's cancelling forces agree."""
    from jsb_npc.aircraft.kinematics import kinematic_gap

    fc = load_flight_condition("FC2")
    plant = jsbsim_plant(fc, paper_kinematics=True)
    x0 = (0.3, 0.2, -0.1, math.radians(20.0), math.radians(4.0), math.radians(60.0), math.radians(30.0))
    plant.reset(x0)
    u = (0.01, -0.02, math.radians(-3.0))
    plant.step(u, 1)
    x = np.array([plant.state()])
    gap = kinematic_gap(fc, x, np.array([u[2]]))
    m, V = plant.property("inertia/mass-slugs"), plant.property("velocities/vt-fps")
    beta = x[0, 4]
    lift_corr = plant.property("aero/force/lift-paper-kinematics-lbf")
    side_corr = plant.property("aero/force/side-paper-kinematics-lbf")
    # extra lift L lowers alpha' by L/(m V cos beta); extra side force raises beta' by Y/(m V)
    assert lift_corr / (m * V * math.cos(beta)) == pytest.approx(gap["alpha_total"][0], rel=1e-4)
    assert -side_corr / (m * V) == pytest.approx(gap["beta_total"][0], rel=1e-4)


@pytest.mark.parametrize("case", ["A1.1", "A1.2", "A1.3", "A1.3b", "A1.4", "A2.1", "A2.2", "R1"])
def test_switched_jsbsim_flies_the_papers_cases_within_0_015_deg_of_the_paper_model(case):
    """The README's closed-loop claim: with the verification switch JSBSim integrates Eq. (26) itself, and the
    whole closed-loop run stays within 0.015 deg of the paper-model plant in alpha, beta, phi and theta."""
    base = load_case(case)
    paper = run_scenario(base)
    switched = run_scenario(base.with_overrides(["plant.model=jsbsim", "plant.kinematics=paper"]))
    assert paper.status == switched.status == "ok" and paper.data.shape == switched.data.shape
    for state in ("alpha", "beta", "phi", "theta"):
        gap = np.degrees(np.abs(paper.column(state) - switched.column(state))).max()
        assert gap < 0.015, (state, gap)


def test_jsbsim_attitude_history_obeys_the_euler_kinematics():
    """On a JSBSim history (exact kinematics, 1 kHz), phi' and theta' by central differences equal
    p + tan(theta)(q sin(phi) + r cos(phi)) and q cos(phi) - r sin(phi) from the logged body rates."""
    result = run_scenario(load_case("A1.2").with_overrides(["plant.model=jsbsim", "duration_s=6"]))
    t = result.column("t")
    p, q, r, phi, theta = (result.column(s) for s in ("p", "q", "r", "phi", "theta"))
    dt = t[1] - t[0]
    phi_dot = (phi[2:] - phi[:-2]) / (2 * dt)
    theta_dot = (theta[2:] - theta[:-2]) / (2 * dt)
    s = slice(1, -1)
    expected_phi = p[s] + np.tan(theta[s]) * (q[s] * np.sin(phi[s]) + r[s] * np.cos(phi[s]))
    expected_theta = q[s] * np.cos(phi[s]) - r[s] * np.sin(phi[s])
    assert np.abs(phi_dot).max() > 0.5  # the roll to 80 deg: rates of tens of deg/s
    assert np.abs(phi_dot - expected_phi).max() < 2e-3 * np.abs(expected_phi).max()
    assert np.abs(theta_dot - expected_theta).max() < 2e-3 * np.abs(expected_theta).max()


@pytest.mark.parametrize("model", ["paper", "jsbsim", "jsbsim-full"])
def test_reset_names_a_state_or_control_vector_of_the_wrong_length(model):
    """Every plant checks reset's x0 (7 states) and u0 (3 controls) alike: JSBSim's took 2 or 4 controls, zip
    dropping or ignoring the rest."""
    from jsb_npc.sim.build import build_simulation

    simulation, x0 = build_simulation(load_case("A1.2").with_overrides([f"plant.model={model}", "duration_s=0.1"]))
    try:
        for u0 in ((0.0, 0.0), (0.0, 0.0, 0.0, 0.0)):
            with pytest.raises(ValueError, match=r"u0: expected 3 numbers \(aileron, rudder, elevator\)"):
                simulation.plant.reset(x0, u0)
        with pytest.raises(ValueError, match="x0: expected 7 numbers"):
            simulation.plant.reset(x0[:6], (0.0, 0.0, 0.0))
        simulation.plant.reset(x0, (0.0, 0.0, 0.0))  # and the plant is still usable
        simulation.plant.step((0.0, 0.0, 0.0), 1)
    finally:
        simulation.plant.close()
