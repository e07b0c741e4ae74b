"""The compiled step kernel against the readable reference loop (its oracle): the same numbers bit for bit
wherever the arithmetic is the same, within 1e-12 rad for the exact limits (LAPACK in both, called differently),
and the predicted input delay within 1e-3 deg of the refreshed one on every shipped case."""

from __future__ import annotations

import numpy as np
import pytest

from jsb_npc import build_simulation, load_case
from jsb_npc.scenario import PAPER_CASES

CONFIGURATIONS = {
    "paper": [],
    "paper, alpha-beta-phi outputs (R1)": ["outputs=['alpha','beta','phi']",
                                           "command.schedule=[[0,[10,0,80]],[4,[1.5,0,0]]]"],
    "paper, theta-alpha-phi outputs": ["outputs=['theta','alpha','phi']"],
    "paper, decoupling law": ["controller.law=decoupling"],
    "paper, weights per output": ["controller.q=[1,10,100]", "controller.r=[1,2,3]", "controller.k1=[8,10,12]"],
    "paper, clipped limits": ["controller.limits_deg={elevator=15.0, rudder=10.0}"],
    "paper, scheduled, off-nominal": ["controller.scheduled=true", "plant.flight_condition=FC1"],
    "paper, 5-ms controller": ["timing.control_dt_s=0.005"],
    "paper, departs": ["plant.departure_alpha_deg=10"],
    "paper, initial error": ["initial.theta_deg=3", "initial.phi_deg=-150"],
    "jsbsim, refresh": ["plant.model=jsbsim", "plant.input_delay=refresh"],
    "jsbsim, no delay handling": ["plant.model=jsbsim", "plant.input_delay=none"],
    "jsbsim, paper kinematics, clipped": ["plant.model=jsbsim", "plant.input_delay=refresh", "plant.kinematics=paper",
                                          "controller.limits_deg={elevator=15.0}"],
    "jsbsim, 5-ms controller, scheduled": ["plant.model=jsbsim", "plant.input_delay=refresh",
                                           "timing.control_dt_s=0.005", "controller.scheduled=true"],
    "jsbsim, departs through 180 deg of roll": ["plant.model=jsbsim", "plant.input_delay=refresh",
                                                "command.schedule=[[0,[0,0,200]]]", "plant.departure_beta_deg=3"],
    "jsbsim, refresh, moderate turbulence": ["plant.model=jsbsim", "plant.input_delay=refresh",
                                             "plant.turbulence.severity=moderate", "seed=7",
                                             "plant.derivative_scale.l_beta=1.2"],
    "jsbsim-full, trim throttle": ["plant.model=jsbsim-full"],
    "jsbsim-full, light turbulence": ["plant.model=jsbsim-full", "plant.turbulence.severity=light", "seed=3"],
    "jsbsim-full, speed hold, scheduled": ["plant.model=jsbsim-full", "plant.throttle=speed-hold",
                                           "controller.scheduled=true"],
    "jsbsim-full, idle, stall": ["plant.model=jsbsim-full", "plant.throttle=idle", "plant.stall=true"],
    "jsbsim-full, full throttle, decoupling": ["plant.model=jsbsim-full", "plant.throttle=full",
                                               "controller.law=decoupling"],
    "jsbsim-full, actuator lags": ["plant.model=jsbsim-full", "plant.actuator_lag_s={elevator=0.05, rudder=0.03}"],
    "jsbsim, refresh, wind stepping in at t = 0": ["plant.model=jsbsim", "plant.input_delay=refresh", "plant.wind_fps=[-10.0, 5.0, 2.0]"],
    "paper, sensors (noise, bias, delay)": ["seed=4", "sensors.theta.noise_deg=0.05", "sensors.r.bias_dps=0.2",
                                            "sensors.beta.delay_periods=2"],
    "paper, sensors, scheduled, off-nominal": ["controller.scheduled=true", "plant.flight_condition=FC1",
                                               "sensors.V.noise_fps=3.0", "sensors.qbar.delay_periods=2"],
    "jsbsim, refresh, sensors (noise, bias, delay)": ["plant.model=jsbsim", "plant.input_delay=refresh", "seed=5",
                                                      "sensors.theta.noise_deg=0.05", "sensors.p.bias_dps=0.3",
                                                      "sensors.phi.delay_periods=3", "sensors.beta.noise_deg=0.02"],
    "jsbsim-full, sensors, scheduled (measured V and qbar)": ["plant.model=jsbsim-full", "controller.scheduled=true",
                                                              "seed=2", "sensors.V.noise_fps=2.0",
                                                              "sensors.qbar.bias_psf=5.0", "sensors.q.delay_periods=1"],
    "jsbsim, no delay handling, sensors, 5-ms controller": ["plant.model=jsbsim", "plant.input_delay=none",
                                                            "timing.control_dt_s=0.005", "sensors.alpha.noise_deg=0.1"],
    "jsbsim, refresh, 1-cosine gust": ["plant.model=jsbsim", "plant.input_delay=refresh",
                                        "plant.gust={start_s=0.5, magnitude_fps=15.0, direction=[0, 0.6, 0.8]}"],
    "jsbsim-full, 1-cosine gust, 5-ms controller": ["plant.model=jsbsim-full", "timing.control_dt_s=0.005",
                                                   "plant.gust={start_s=0.5, magnitude_fps=15.0, direction=[0, 0, 1]}"],
    "jsbsim-full, wind stepping in at t = 0": ["plant.model=jsbsim-full", "plant.wind_fps=[-10.0, 5.0, 2.0]"],
    "jsbsim, refresh, trimmed in a steady wind": ["plant.model=jsbsim", "plant.input_delay=refresh",
                                                  "plant.wind_fps=[-10.0, 5.0, 0.0]", "plant.wind_start=steady"],
    "jsbsim-full, trimmed in a steady wind": ["plant.model=jsbsim-full", "plant.wind_fps=[-10.0, 5.0, 0.0]",
                                              "plant.wind_start=steady"],
    "jsbsim-full, derivative scales": ["plant.model=jsbsim-full", "plant.derivative_scale.mbar_alpha=1.2",
                                       "plant.derivative_scale.l_da=0.8", "plant.derivative_scale.z_alpha=0.9"],
    "jsbsim-full, mass, inertia and CG offsets": ["plant.model=jsbsim-full", "plant.mass_scale=1.1",
                                                  "plant.inertia_scale={ixx=1.2, izz=0.95}", "plant.cg_offset_in={aft=3.0}"],
}
EXACT = {
    "paper, exact limits": ["controller.limits_deg={elevator=15.0, rudder=10.0}", "controller.limit_mode=exact"],
    "jsbsim-full, exact limits": ["plant.model=jsbsim-full", "controller.limit_mode=exact",
                                  "plant.actuator_limits_deg={elevator=[-12.0, 6.0], aileron=8.0}"],
}


def _both(overrides, duration="3"):
    scenario = load_case("A1.2").with_overrides([f"duration_s={duration}", *overrides])
    runs = []
    for engine in ("reference", "kernel"):
        simulation, x0 = build_simulation(scenario)
        try:
            runs.append(simulation.run(x0, engine=engine))
        finally:
            simulation.plant.close()
    return runs


@pytest.mark.parametrize("name", CONFIGURATIONS)
def test_kernel_equals_reference_bit_for_bit(name):
    reference, kernel = _both(CONFIGURATIONS[name])
    assert kernel.meta["engine"] == "kernel" and reference.meta["engine"] == "reference"
    assert (kernel.status, kernel.detail) == (reference.status, reference.detail)
    assert kernel.data.shape == reference.data.shape
    np.testing.assert_array_equal(kernel.data, reference.data)


@pytest.mark.parametrize("name", EXACT)
def test_kernel_exact_limits_within_1e_12(name):
    reference, kernel = _both(EXACT[name])
    assert kernel.status == reference.status and kernel.data.shape == reference.data.shape
    assert kernel.metrics["t_at_limit_s"] > 0.05  # the limits are active
    np.testing.assert_allclose(kernel.data, reference.data, rtol=1e-12, atol=1e-12)  # rad; air data relative


def test_configurations_the_kernel_does_not_cover_fly_the_reference():
    from jsb_npc.aircraft.outputs import AircraftOutputs
    from jsb_npc.sim.compiled import supports

    simulation, x0 = build_simulation(load_case("A1.2").with_overrides(["duration_s=0.1"]))
    assert supports(simulation) == ""

    class Custom(AircraftOutputs):
        """A user's own output map (a subclass): the kernel does not know its Lie derivatives."""

    simulation.controller.output_map = Custom(simulation.controller.output_map.model, ("theta", "beta", "phi"))
    assert "output map" in supports(simulation)
    result = simulation.run(x0)
    assert result.meta["engine"] == "reference" and result.status == "ok"


@pytest.mark.parametrize("case", PAPER_CASES)
def test_predicted_input_delay_stays_within_1e_3_deg_of_the_refresh(case):
    """The default input-delay handling of the jsbsim plant (prediction) against the verification path (refresh):
    alpha, beta, phi, theta and every e_max within 1e-3 deg over the whole run."""
    base = load_case(case).with_overrides(["plant.model=jsbsim"])
    assert base.plant.input_delay == "predict"
    runs = []
    for overrides in ([], ["plant.input_delay=refresh"]):
        simulation, x0 = build_simulation(base.with_overrides(overrides))
        runs.append(simulation.run(x0))
    predicted, refreshed = runs
    assert predicted.status == refreshed.status and predicted.data.shape == refreshed.data.shape
    for state in ("alpha", "beta", "phi", "theta"):
        assert np.degrees(np.abs(predicted.column(state) - refreshed.column(state)).max()) < 1e-3, state
    for output, value in refreshed.metrics["e_max_deg"].items():
        assert abs(predicted.metrics["e_max_deg"][output] - value) < 1e-3, output


NODE_IO = {
    "jsbsim, predicted": ["plant.model=jsbsim"],
    "jsbsim, predicted, 5-ms controller": ["plant.model=jsbsim", "timing.control_dt_s=0.005"],
    "jsbsim, refresh": ["plant.model=jsbsim", "plant.input_delay=refresh"],
    "jsbsim-full, speed hold": ["plant.model=jsbsim-full", "plant.throttle=speed-hold"],
}


def test_native_node_access_reads_what_the_python_handles_read():
    """The nodes' C++ addresses (plants.native_nodes) are found on this platform, and every value read natively
    equals the handle's read; a control written natively is what the handle reads back."""
    from jsb_npc.control.kernel import read_nodes
    from jsb_npc.plants.native_nodes import FIRST_NODE, node_addresses

    simulation, x0 = build_simulation(load_case("A1.2").with_overrides(["plant.model=jsbsim-full"]))
    plant = simulation.plant
    plant.reset(x0)
    for _ in range(50):
        plant.fdm.run()
    handles = [*plant._state_nodes, *plant._air_nodes, *plant._control_nodes]
    table = node_addresses(handles)
    assert table is not None and len(table) == FIRST_NODE + len(handles)
    values = np.empty(len(handles))
    read_nodes(table, values)
    assert values.tolist() == [h.get_double_value() for h in handles]
    assert np.count_nonzero(values) >= 8  # real readings (speed, qbar, Mach, altitude, weight, alpha, theta...)
    plant.close()


@pytest.mark.parametrize("name", NODE_IO)
def test_native_node_access_equals_the_python_handles_bit_for_bit(name, monkeypatch):
    """The kernel's native property reads and writes against the Python-handle path it falls back to."""
    import jsb_npc.sim.compiled as compiled

    scenario = load_case("A1.2").with_overrides(["duration_s=3", *NODE_IO[name]])
    runs = []
    for native in (True, False):
        if not native:
            monkeypatch.setattr(compiled, "node_addresses", lambda handles: None)
        simulation, x0 = build_simulation(scenario)
        runs.append(simulation.run(x0, engine="kernel"))
        simulation.plant.close()
    fast, slow = runs
    assert fast.meta["engine"] == slow.meta["engine"] == "kernel" and fast.status == slow.status == "ok"
    np.testing.assert_array_equal(fast.data, slow.data)


@pytest.mark.parametrize("overrides", [[], ["timing.control_dt_s=0.005"]])
def test_kernel_flies_any_jsbsim_aircraft_bit_for_bit(overrides, monkeypatch):
    """F16.1 (jsbsim-aircraft: the plant maps and writes its owned controls between the kernel's steps) against the
    reference loop, and the kernel's native reads against the Python handles."""
    import jsb_npc.sim.compiled as compiled

    scenario = load_case("F16.1").with_overrides(["duration_s=3", *overrides])
    runs = []
    for engine in ("reference", "kernel", "kernel-handles"):
        if engine == "kernel-handles":
            monkeypatch.setattr(compiled, "node_addresses", lambda handles: None)
        simulation, x0 = build_simulation(scenario)
        runs.append(simulation.run(x0, engine=engine.split("-")[0]))
        simulation.plant.close()
    reference, kernel, handles = runs
    assert kernel.meta["engine"] == handles.meta["engine"] == "kernel" and reference.meta["engine"] == "reference"
    assert kernel.status == reference.status == handles.status == "ok"
    np.testing.assert_array_equal(kernel.data, reference.data)
    np.testing.assert_array_equal(handles.data, reference.data)
