"""The uncertainty keys do what they say physically: a derivative scale changes the truth plant and not the design
model; JSBSim's turbulence has the MIL-F-8785C intensity over a long run and is the same for the same seed."""

from __future__ import annotations

import math

import numpy as np
import pytest

from jsb_npc import ScenarioError, build_simulation, load_case, load_flight_condition, run_scenario
from jsb_npc.sim.build import make_plant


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
    with pytest.raises(ScenarioError, match="plant.derivative_scale: applies to models 'paper' and 'jsbsim' only"):
        _scenario("plant.model=jsbsim-full", "plant.derivative_scale.l_beta=1.1")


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
