"""The uncertainty keys do what they say physically: a derivative scale changes the truth plant and not the design
model (on jsbsim-full through its coefficients, with the trim solved on the scaled aircraft); mass, inertia and CG
offsets are what JSBSim reads back and move the trim as the lever arm and the static margin say; JSBSim's turbulence
has the MIL-F-8785C intensity over a long run and is the same for the same seed."""

from __future__ import annotations

import math

import numpy as np
import pytest

from jsb_npc import ScenarioError, build_simulation, load_case, load_flight_condition, run_scenario
from jsb_npc.aircraft.airframe import load_airframe
from jsb_npc.aircraft.full_xml import coefficient_property, nondimensional_coefficients
from jsb_npc.plants.jsbsim_full import ACCELERATION_PROPERTIES
from jsb_npc.plants.jsbsim_plant import refresh_derivatives
from jsb_npc.scenario.schema import SCALABLE_DERIVATIVES
from jsb_npc.sim.build import make_plant, scaled_condition


def _scenario(*overrides):
    return load_case("A1.2").with_overrides(["duration_s=1", *overrides])


@pytest.mark.parametrize("model", ["paper", "jsbsim"])
def test_a_derivative_scale_changes_the_plant_and_not_the_design_model(model):
    """Aileron effectiveness l_da x 1.5: the open-loop roll acceleration to an aileron step is 1.5 times the nominal
    one (to the integration's first-order error on JSBSim); the controller's design model keeps l_da."""
    rates = []
    for scale in (1.0, 1.5):
        scenario = _scenario(f"plant.model={model}", f"plant.derivative_scale.l_da={scale}", "plant.input_delay=refresh"
                             if model == "jsbsim" else "plant.kinematics=jsbsim")
        simulation, x0 = build_simulation(scenario)
        design = simulation.controller.output_map.model.fc
        assert design.key == load_flight_condition("FC2").key  # the design model stays nominal
        plant = simulation.plant
        plant.reset(plant.trim_state())
        plant.step((math.radians(1.0), 0.0, 0.0), 10)
        rates.append(plant.state()[0])
        plant.close()
    assert rates[1] / rates[0] == pytest.approx(1.5, rel=2e-3)


def test_derivative_scale_of_one_is_the_nominal_run():
    assert _scenario("plant.derivative_scale.l_beta=1.0") == _scenario()
    assert _scenario("plant.model=jsbsim-full", "plant.derivative_scale.mbar_q=1.0") == _scenario("plant.model=jsbsim-full")
    with pytest.raises(ScenarioError, match="plant.derivative_scale: applies to models 'paper', 'jsbsim' and "
                                            "'jsbsim-full' only .model is 'jsbsim-aircraft'."):
        load_case("F16.1").with_overrides(["plant.derivative_scale.l_beta=1.1"])


# -- jsbsim-full: derivative scales ---------------------------------------------------------------
FAST_ACTUATORS = "plant.actuator_rates_dps={aileron=1e5, rudder=1e5, elevator=1e5}"  # a 1-deg step in one frame


def _full(*overrides):
    return make_plant(load_case("A1.2").with_overrides(["plant.model=jsbsim-full", *overrides]))


def test_jsbsim_full_coefficients_are_those_of_the_scaled_fc1():
    """Every coefficient JSBSim evaluates (npc/coef/<name>) with all 26 derivatives scaled is what the generator
    computes from FC1 with each derivative times its scale (to 1e-12): the scaled aircraft is the one generated from
    the scaled data; at scale 1 every coefficient is the nominal number exactly."""
    rng = np.random.default_rng(3)
    scales = {name: float(rng.uniform(0.5, 1.5)) for name in SCALABLE_DERIVATIVES}
    fc1, airframe = load_flight_condition("FC1"), load_airframe()
    for scale, exact in ((scales, False), ({}, True)):
        plant = _full(*(f"plant.derivative_scale.{k}={v!r}" for k, v in scale.items()))
        try:
            plant.reset(plant.trim_state())
            expected = nondimensional_coefficients(scaled_condition(fc1, scale), airframe)
            for name, value in expected.items():
                if name == "CL_0":  # W/(qbar1 S): no derivative in it
                    continue
                got = plant.property(coefficient_property(name))
                assert got == value if exact else got == pytest.approx(value, rel=1e-12, abs=1e-15), name
        finally:
            plant.close()


def _angular_acceleration_step(control: int, amplitude_rad: float, *overrides) -> tuple[np.ndarray, "object"]:
    """(pdot, qdot, rdot) changes (rad/s^2) over two zero-length steps after a surface step from the plant's trim (the
    first: the new surface position; the second: JSBSim's alpha' caught up with it), and the trim."""
    plant = _full(FAST_ACTUATORS, *overrides)
    try:
        plant.reset(plant.trim_state())
        read = lambda: np.array([plant.property(f"accelerations/{a}dot-rad_sec2") for a in "pqr"])  # noqa: E731
        before = read()
        u = [0.0, 0.0, 0.0]
        u[control] = amplitude_rad
        for node, trim, value in zip(plant._control_nodes, plant.trim_surfaces, u):
            node.set_double_value(trim + value)
        changes = []
        for _ in range(2):
            refresh_derivatives(plant.fdm)
            changes.append(read() - before)
        return np.array(changes), plant.trim
    finally:
        plant.close()


def test_jsbsim_full_aileron_scale_scales_the_roll_acceleration():
    """l_da x 1.5 at FC2: the roll acceleration of a 1-deg aileron step is (1.5 l_da + l_alpha_da da) / (l_da +
    l_alpha_da da) times the nominal one, da = trim alpha - 1.5 deg (the unscaled cross term; 1.4933 here), to 1e-9;
    pitch and yaw unaffected by the scale beyond 1e-9 relative."""
    d = load_flight_condition("FC1").derivatives
    nominal, trim = _angular_acceleration_step(0, math.radians(1.0))
    scaled, _ = _angular_acceleration_step(0, math.radians(1.0), "plant.derivative_scale.l_da=1.5")
    da = trim.alpha_rad - math.radians(1.5)
    ratio = (1.5 * d["l_da"] + d["l_alpha_da"] * da) / (d["l_da"] + d["l_alpha_da"] * da)
    assert ratio == pytest.approx(1.4933, abs=1e-4)  # the cross term matters at FC2's trim alpha
    assert scaled[0, 0] / nominal[0, 0] == pytest.approx(ratio, rel=1e-9)
    assert scaled[0, 2] == pytest.approx(nominal[0, 2], rel=1e-9)


def test_jsbsim_full_elevator_scale_scales_the_pitch_acceleration_and_the_design_model_stays():
    """mbar_de x 0.8 at FC1: the first zero-length step after a 1-deg elevator step sees only the moment of the
    surface, (0.8 mbar_de - m_alphadot z_de) / (mbar_de - m_alphadot z_de) times the nominal one (to 1e-9); once
    JSBSim's alpha' has the elevator's lift in it the total is mbar_de's, 0.8 times the nominal (to 1e-4: alpha' from
    the exact kinematics). The controller's design model keeps the nominal FC2."""
    d = load_flight_condition("FC1").derivatives
    nominal, _ = _angular_acceleration_step(2, math.radians(1.0), "plant.flight_condition=FC1")
    scaled, _ = _angular_acceleration_step(2, math.radians(1.0), "plant.flight_condition=FC1",
                                           "plant.derivative_scale.mbar_de=0.8")
    alphadot_part = d["m_alphadot"] * d["z_de"]
    assert scaled[0, 1] / nominal[0, 1] == pytest.approx((0.8 * d["mbar_de"] - alphadot_part) / (d["mbar_de"] - alphadot_part),
                                                         rel=1e-9)
    assert scaled[1, 1] / nominal[1, 1] == pytest.approx(0.8, rel=1e-4)
    simulation, _ = build_simulation(_scenario("plant.model=jsbsim-full", "plant.derivative_scale.mbar_de=0.8"))
    try:
        assert simulation.controller.output_map.model.fc.key == load_flight_condition("FC2").key
    finally:
        simulation.plant.close()


def _accelerations(plant, trim=None):
    """u', w' (ft/s^2) and q' (rad/s^2) right after a reset at `trim` (default: the plant's own)."""
    if trim is not None:
        plant.trim = trim
    plant.reset(plant.trim_state())
    return np.array([plant.property(n) for n in ACCELERATION_PROPERTIES])


def test_jsbsim_full_trims_the_scaled_aircraft():
    """mbar_alpha x 1.5 at FC2: the scaled aircraft is in equilibrium at its own trim, and at the nominal trim it pitches
    by the scaled part of the moment, 0.5 mbar_alpha (qbar/qbar1)(alpha - 1.5 deg) (to 1e-6: the alpha-dot term is 0
    there); the trims are cached under their scales."""
    from jsb_npc.plants.trim import trim_level_flight

    nominal, scaled = _full(), _full("plant.derivative_scale.mbar_alpha=1.5")
    try:
        assert np.abs(_accelerations(scaled)).max() < 1e-6
        assert scaled.trim != nominal.trim
        qdot = _accelerations(scaled, nominal.trim)[2]
        qbar1 = load_flight_condition("FC1").qbar_psf
        expected = 0.5 * load_flight_condition("FC1").derivatives["mbar_alpha"] * scaled.air_data().qbar_psf / qbar1 * (
            nominal.trim.alpha_rad - math.radians(1.5))
        assert expected > 0.1 and qdot == pytest.approx(expected, rel=1e-6)
        fc2 = load_flight_condition("FC2")
        args = (fc2, fc2.V_fps, False, scaled.actuators, 0.001)
        assert trim_level_flight(*args, {"mbar_alpha": 1.5}) is trim_level_flight(*args, {"mbar_alpha": 1.5})
        assert trim_level_flight(*args, {"mbar_alpha": 1.5}) != trim_level_flight(*args)
    finally:
        nominal.close()
        scaled.close()


# -- jsbsim-full: mass, inertia, CG ---------------------------------------------------------------
def test_mass_inertia_and_cg_are_what_jsbsim_reads_back():
    """The generated variant's total weight is 38,000 lbf x mass_scale (the mass in slug with it), the principal
    inertias the airframe's x their scales, the CG where it was moved (JSBSim: x aft, y right, z up, in), to 1e-12."""
    airframe = load_airframe()
    nominal = _full()
    nominal.reset(nominal.trim_state())
    mass0 = nominal.mass_properties()["inertia/mass-slugs"]
    nominal.close()
    plant = _full("plant.mass_scale=1.2", "plant.inertia_scale={ixx=1.3, iyy=0.8, izz=0.9}",
                  "plant.cg_offset_in={aft=6.0, right=-1.0, up=-2.0}")
    try:
        plant.reset(plant.trim_state())
        got = plant.mass_properties()
    finally:
        plant.close()
    assert got["inertia/weight-lbs"] == pytest.approx(1.2 * airframe["weight_lbf"], rel=1e-12)
    assert got["inertia/mass-slugs"] == pytest.approx(1.2 * mass0, rel=1e-12)
    for axis, scale in (("ixx", 1.3), ("iyy", 0.8), ("izz", 0.9)):
        assert got[f"inertia/{axis}-slugs_ft2"] == pytest.approx(scale * airframe[f"{axis}_slug_ft2"], rel=1e-12)
    assert (got["inertia/cg-x-in"], got["inertia/cg-y-in"], got["inertia/cg-z-in"]) == pytest.approx((6.0, -1.0, -2.0),
                                                                                                      abs=1e-12)


@pytest.mark.parametrize("condition", ["FC1", "FC2"])
def test_a_cg_shift_aft_moves_the_trim_as_the_lever_arm_and_static_margin_say(condition):
    """CG 6 in aft. At the nominal trim the aircraft pitches up by -Z dx / Iy, Z the aerodynamic normal force (body z,
    lbf) acting at the reference point, now dx ahead of the CG (to 1e-6). Its own trim keeps the lift with more
    elevator (trailing edge down): with CN = -Z / (qbar S), CL_alpha da + CL_de dE = 0 and
    Cm_alpha da + Cm_de dE + CN dx / cbar = 0 give dE = -CN (dx/cbar) / (Cm_de - Cm_alpha CL_de / CL_alpha)
    (within 1 %: the linearisation, thrust and the Earth's rotation are not in it). 6 in forward: the opposite."""
    k, airframe = nondimensional_coefficients(load_flight_condition("FC1"), load_airframe()), load_airframe()
    nominal = _full(f"plant.flight_condition={condition}")
    try:
        nominal.reset(nominal.trim_state())
        Z, qbar = nominal.property("forces/fbz-aero-lbs"), nominal.air_data().qbar_psf
        for dx_in in (6.0, -6.0):
            shifted = _full(f"plant.flight_condition={condition}", f"plant.cg_offset_in.aft={dx_in}")
            try:
                assert np.abs(_accelerations(shifted)).max() < 1e-6  # its own trim is an equilibrium
                trim = shifted.trim
                qdot = _accelerations(shifted, nominal.trim)[2]
            finally:
                shifted.close()
            dx_ft = dx_in / 12.0
            assert qdot == pytest.approx(-Z * dx_ft / airframe["iyy_slug_ft2"], rel=1e-6)
            CN = -Z / (qbar * airframe["wing_area_ft2"])
            expected = -CN * (dx_ft / airframe["chord_ft"]) / (k["Cm_de"] - k["Cm_alpha"] * k["CL_de"] / k["CL_alpha"])
            assert math.copysign(1.0, expected) == math.copysign(1.0, dx_in)  # aft: more (nose-down) elevator
            assert trim.elevator_rad - nominal.trim.elevator_rad == pytest.approx(expected, rel=0.01)
    finally:
        nominal.close()


def test_mass_offsets_are_nominal_by_default_strict_and_jsbsim_full_only():
    full = _scenario("plant.model=jsbsim-full")
    assert full.with_overrides(["plant.mass_scale=1.0", "plant.inertia_scale.iyy=1.0", "plant.cg_offset_in.aft=0.0"]) == full
    assert not {"mass_scale", "inertia_scale", "cg_offset_in"} & set(full.to_dict()["plant"])
    varied = full.with_overrides(["plant.mass_scale=1.1", "plant.cg_offset_in.up=2.5"])
    assert varied.to_dict()["plant"]["cg_offset_in"] == {"up": 2.5} and varied.with_overrides([]) == varied
    for overrides, message in (
            (["plant.model=jsbsim", "plant.mass_scale=1.1"], "plant.mass_scale: applies to model 'jsbsim-full' only "
                                                             "(model is 'jsbsim')"),
            (["plant.cg_offset_in.aft=3"], "plant.cg_offset_in: applies to model 'jsbsim-full' only (model is 'paper')"),
            (["plant.model=jsbsim-full", "plant.mass_scale=2.5"], "plant.mass_scale: 2.5 is out of range; allowed 0.5..2"),
            (["plant.model=jsbsim-full", "plant.inertia_scale.ixx=0.1"], "plant.inertia_scale.ixx: 0.1 is out of range"),
            (["plant.model=jsbsim-full", "plant.inertia_scale.izz=1.2"], "plant.inertia_scale: Ixx, Iyy, Izz = 25,000, "
                                                                         "133,800, 182,400 slug ft^2 is no rigid body's"),
            (["plant.model=jsbsim-full", "plant.cg_offset_in.fore=3"], "unknown key 'plant.cg_offset_in.fore'; allowed "
                                                                       "here: aft, right, up"),
            (["plant.model=jsbsim-full", "plant.cg_offset_in.aft=50"], "plant.cg_offset_in.aft: 50 is out of range")):
        with pytest.raises(ScenarioError) as caught:
            _scenario(*overrides)
        assert str(caught.value).startswith(message) and "\n" not in str(caught.value), caught.value


@pytest.mark.slow
def test_turbulence_has_the_mil_spec_intensity_and_is_seeded():
    """Moderate turbulence (30 kt at 20 ft) near the ground: sigma_w = 0.1 W20 and sigma_u = sigma_v =
    sigma_w / (0.177 + 0.000823 h)^0.4 at JSBSim's floor h = 10 ft, within 10 % over 30 s; the same seed gives
    the same turbulence, another seed another."""
    def sample(seed):
        plant = make_plant(load_case("A1.2").with_overrides(["plant.model=jsbsim", "plant.turbulence.severity=moderate",
                                                             f"seed={seed}", "duration_s=30"]))
        plant.reset(plant.trim_state())
        values = []
        for k in range(30000):
            plant.step((0.0, 0.0, 0.0), 1)
            if k % 10 == 0:
                values.append([plant.property(f"atmosphere/turb-{d}-fps") for d in ("north", "east", "down")])
        return np.array(values)

    a, b, c = sample(11), sample(11), sample(12)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    w20 = 30 * 1.6878099
    sigma_w = 0.1 * w20
    sigma_uv = sigma_w / (0.177 + 0.000823 * 10.0) ** 0.4
    rms = np.sqrt((a ** 2).mean(axis=0))
    assert rms[2] == pytest.approx(sigma_w, rel=0.1)
    assert rms[0] == pytest.approx(sigma_uv, rel=0.1) and rms[1] == pytest.approx(sigma_uv, rel=0.1)


def test_turbulent_runs_rerun_bit_for_bit_and_turbulence_is_refused_on_the_paper_plant():
    scenario = _scenario("plant.model=jsbsim", "plant.turbulence.severity=light", "seed=5")
    first, again = run_scenario(scenario), run_scenario(scenario)
    np.testing.assert_array_equal(first.data, again.data)
    assert first.metrics["e_max_deg"] != run_scenario(_scenario("plant.model=jsbsim")).metrics["e_max_deg"]
    with pytest.raises(ScenarioError, match="plant.turbulence: applies to the JSBSim plants only"):
        _scenario("plant.turbulence.severity=light")


def test_generated_aircraft_variants_are_bounded_and_the_oldest_removed(monkeypatch):
    """A Monte Carlo over the mass must not leave a folder per run behind: past MAX_GENERATED variants the oldest
    folder is removed, and asking for it again writes it again."""
    import jsb_npc.plants.generated as generated

    monkeypatch.setattr(generated, "_GENERATED", generated.OrderedDict())
    monkeypatch.setattr(generated, "MAX_GENERATED", 3)
    made = [generated.generated_aircraft(("t", i), "x", lambda: "<x/>")[1] for i in range(5)]
    assert [d.is_dir() for d in made] == [False, False, True, True, True]
    again = generated.generated_aircraft(("t", 0), "x", lambda: "<x/>")[1]
    assert (again / "x" / "x.xml").read_text() == "<x/>" and not made[2].is_dir()
    generated.remove_generated()  # this test's folders (the process's exit hook sees only its own dict's)
    assert not any(d.exists() for d in (*made, again))
