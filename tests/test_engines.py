"""One numeric core, two drivers: the compiled engine and the Python one give the same history bit for bit on
every plant (they fly the same compiled steps); the compiled law equals the general numpy law (the oracle) to
1e-12; native node access reads what the Python handles read; the predicted input delay stays within 1e-3 deg of
the refreshed one; and a run's record says how it was flown."""

from __future__ import annotations

import numpy as np
import pytest

from jsb_npc import build_simulation, load_case
from jsb_npc.control.law import PredictiveController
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
    "jsbsim, zero-dynamics cost, predicted delay": ["plant.model=jsbsim",
                                                    "controller.zero_dynamics={states=['alpha'], q=[5000.0], "
                                                    "reference=[[0.0, [3.0]], [1.0, [6.0]]]}"],
    "paper, zero-dynamics cost, exact limits": ["controller.zero_dynamics={states=['alpha', 'beta'], q=[2000.0, 50.0]}",
                                                "controller.limits_deg={elevator=3.0}", "controller.limit_mode=exact"],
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
CONFIGURATIONS.update({
    "paper, exact limits": ["controller.limits_deg={elevator=15.0, rudder=10.0}", "controller.limit_mode=exact"],
    "jsbsim-full, exact limits": ["plant.model=jsbsim-full", "controller.limit_mode=exact",
                                  "plant.actuator_limits_deg={elevator=[-12.0, 6.0], aileron=8.0}"],
})




def _fly(scenario, engine="compiled"):
    simulation, x0 = build_simulation(scenario)
    try:
        return simulation.run(x0, engine=engine)
    finally:
        simulation.plant.close()


@pytest.mark.slow
@pytest.mark.parametrize("name", CONFIGURATIONS)
def test_the_engines_give_the_same_history_bit_for_bit(name):
    scenario = load_case("A1.2").with_overrides(["duration_s=2", *CONFIGURATIONS[name]])
    compiled, python = _fly(scenario, "compiled"), _fly(scenario, "python")
    assert compiled.meta["engine"] == "compiled" and python.meta["engine"] == "python"
    assert (compiled.status, compiled.detail) == (python.status, python.detail)
    np.testing.assert_array_equal(compiled.data, python.data)
    if scenario.plant.model != "paper":  # verifiable here, so used: the compiled engine reads JSBSim natively
        assert (compiled.meta["node_access"], python.meta["node_access"]) == ("native", "handles")
    # and the compiled engine's loop calls JSBSim's run() natively too (plants.native_run)
    assert (compiled.meta["plant_steps"], python.meta["plant_steps"]) == ("compiled", "python")


#: a weight on two states whose reference steps at 5 ms (the test's sixth update)
_ZERO_DYNAMICS = ("controller.zero_dynamics={states=['alpha', 'r'], q=[300.0, 40.0], "
                  "reference=[[0.0, [2.0, 0.5]], [0.005, [4.0, -1.0]]]}")
LAWS = {
    "theta, beta, phi": [],
    "alpha, beta, phi": ["outputs=['alpha','beta','phi']"],
    "theta, alpha, phi": ["outputs=['theta','alpha','phi']"],
    "decoupling": ["controller.law=decoupling"],
    "weights per output": ["controller.q=[1,10,100]", "controller.r=[1,2,3]", "controller.k1=[8,10,12]"],
    "clipped limits": ["controller.limits_deg={elevator=2.0, rudder=1.0, aileron=1.0}"],
    "exact limits": ["controller.limits_deg={elevator=2.0, rudder=1.0, aileron=1.0}", "controller.limit_mode=exact"],
    "zero-dynamics cost": [_ZERO_DYNAMICS],
    "zero-dynamics cost, exact limits": [_ZERO_DYNAMICS, "controller.limits_deg={elevator=2.0, rudder=1.0, aileron=1.0}",
                                         "controller.limit_mode=exact"],
}


@pytest.mark.parametrize("name", LAWS)
def test_the_compiled_law_equals_the_general_numpy_law(name, random_states):
    """At random states, commands and integral states: u to 1e-12 relative, times cond(H) / 100 where H = R +
    h^2 D'QD (with the zero-dynamics rows stacked under D where the law has them) is worse conditioned (the compiled
    law solves by Cramer's rule, the oracle, control.zero_dynamics.stacked and control.oracle, by LU), and e and the
    advanced integral states (the same mathematics, other operations and order)."""
    from jsb_npc.control.oracle import normal_equations
    from jsb_npc.control.zero_dynamics import stacked

    simulation, _ = build_simulation(load_case("A1.2").with_overrides(["duration_s=0.01", *LAWS[name]]))
    compiled = simulation.controller
    oracle = PredictiveController(compiled.output_map, compiled.settings, compiled.period_s, compiled.zero_dynamics)
    oracle.compiled = None  # the general numpy path of the same controller
    assert compiled.compiled is not None and (compiled.zero_dynamics is not None) == ("zero" in name)
    rng = np.random.default_rng(3)
    limited = 0
    for x in random_states(40, seed=8):
        x_s = rng.normal(0, 0.05, 3)
        command = rng.normal(0, 0.3, (3, 3))
        compiled.x_s, oracle.x_s = x_s, x_s
        u, e = compiled.update(x, command)
        u_ref, e_ref = oracle.update(x, command)
        _, _, D = compiled.output_map.lie(x)
        Q = compiled.Q
        if compiled.zero_dynamics is not None:
            D, _, Q = stacked(D, np.zeros(3), Q, compiled.zero_dynamics, x, compiled.output_map.model.parameters,
                              compiled.settings.h, 0.0)
        condition = np.linalg.cond(normal_equations(D, np.zeros(len(Q)), Q, compiled.R, compiled.settings.h)[0])
        np.testing.assert_allclose(u, u_ref, rtol=1e-12 * max(1.0, condition / 100.0), atol=1e-12)
        np.testing.assert_array_equal(e, e_ref)
        np.testing.assert_allclose(compiled.x_s, oracle.x_s, rtol=1e-12, atol=1e-15)
        limits = compiled.settings.limits
        limited += bool(limits) and any(abs(v) >= hi - 1e-15 for v, (_, hi) in zip(np.abs(u), limits))
    assert "limits" not in name or limited > 10  # the limits were active


def test_a_law_the_compiled_step_does_not_cover_flies_the_python_law():
    """A user's own output map (a subclass): the compiled law does not know its Lie derivatives, so the law is called
    from Python; the run says so, and flies the same mathematics (the general law) within 1e-9 rad of the compiled
    one."""
    from jsb_npc.aircraft.outputs import AircraftOutputs

    scenario = load_case("A1.2").with_overrides(["duration_s=1"])
    simulation, x0 = build_simulation(scenario)

    class Custom(AircraftOutputs):
        """A user's own output map."""

    controller = simulation.controller
    simulation.controller = PredictiveController(Custom(controller.output_map.model, ("theta", "beta", "phi")),
                                                 controller.settings, controller.period_s)
    result = simulation.run(x0)
    assert result.meta["engine"] == "python" and "output map" in result.meta["engine_reason"]
    assert result.status == "ok"
    np.testing.assert_allclose(result.data, _fly(scenario).data, rtol=0, atol=1e-9)


@pytest.mark.slow
@pytest.mark.parametrize("case", PAPER_CASES)
def test_predicted_input_delay_stays_within_1e_3_deg_of_the_refresh(case):
    """The default input-delay handling of the jsbsim plant (prediction) against the verification path (refresh):
    alpha, beta, phi, theta and every e_max within 1e-3 deg over the whole run."""
    base = load_case(case).with_overrides(["plant.model=jsbsim"])
    assert base.plant.input_delay == "predict"
    predicted, refreshed = _fly(base), _fly(base.with_overrides(["plant.input_delay=refresh"]))
    assert predicted.meta["input_delay"] == "predict" and refreshed.meta["input_delay"] == "refresh"
    assert predicted.status == refreshed.status and predicted.data.shape == refreshed.data.shape
    for state in ("alpha", "beta", "phi", "theta"):
        assert np.degrees(np.abs(predicted.column(state) - refreshed.column(state)).max()) < 1e-3, state
    for output, value in refreshed.metrics["e_max_deg"].items():
        assert abs(predicted.metrics["e_max_deg"][output] - value) < 1e-3, output


def test_jsbsims_run_called_natively_steps_as_the_python_call_and_raises_what_it_raises():
    """plants.native_run: the C functions of FGFDMExec's methods are found and verified here; fdm_run advances the
    simulation by one step as fdm.run() does; a method that raises (load_model without its argument, the same kind
    of C function) comes back as its own Python exception; a subclass's run() is not bypassed."""
    import ctypes

    import jsbsim

    from jsb_npc.plants.native_run import FDM, RUN, _c_function, fdm_run, method_table
    from jsb_npc.sim.drivers import _native

    simulation, x0 = build_simulation(load_case("A1.2").with_overrides(["plant.model=jsbsim"]))
    plant = simulation.plant
    plant.reset(x0)
    calls = method_table(plant.fdm)
    assert calls is not None and calls[FDM] == id(plant.fdm)
    start = plant.fdm.get_sim_time()
    assert fdm_run(calls) and fdm_run(calls)
    assert plant.fdm.get_sim_time() == pytest.approx(start + 2 * plant.dt_s, abs=1e-12)
    raising = calls.copy()
    raising[RUN] = _c_function(plant.fdm, "load_model")
    with pytest.raises(TypeError, match="load_model"):
        _native(fdm_run, raising)
    assert ctypes.pythonapi.PyErr_Occurred() == 0  # nothing left set
    plant.close()

    class OwnRun(jsbsim.FGFDMExec):
        def run(self):
            return super().run()

    assert method_table(OwnRun(jsbsim.get_default_root_dir(), None)) is None
    assert method_table(object()) is None


def test_native_node_access_reads_what_the_python_handles_read():
    """The nodes' C++ addresses (plants.native_nodes) are found on this platform, and every value read natively
    equals the handle's read."""
    from jsb_npc.plants.native_nodes import FIRST_NODE, node_addresses, read_nodes

    simulation, x0 = build_simulation(load_case("A1.2").with_overrides(["plant.model=jsbsim-full"]))
    plant = simulation.plant
    plant.reset(x0)
    for _ in range(50):
        plant.fdm.run()
    io = plant.loop_io()
    handles = [*io.readings, *io.controls]
    table = node_addresses(handles)
    assert table is not None and len(table) == FIRST_NODE + len(handles)
    values = np.empty(len(handles))
    read_nodes(table, values)
    assert values.tolist() == [h.get_double_value() for h in handles]
    assert np.count_nonzero(values) >= 8  # real readings (speed, qbar, Mach, altitude, weight, alpha, theta...)
    plant.close()


@pytest.mark.parametrize("overrides", [[], ["timing.control_dt_s=0.005"]])
def test_any_jsbsim_aircraft_flies_the_same_on_both_engines(overrides):
    """F16.1 (jsbsim-aircraft: the plant maps and writes its owned controls itself)."""
    scenario = load_case("F16.1").with_overrides(["duration_s=2", *overrides])
    compiled, python = _fly(scenario, "compiled"), _fly(scenario, "python")
    assert compiled.status == python.status == "ok" and compiled.meta["node_access"] == "native"
    # its owned controls (WRITE set for each write only) written natively too (plants.native_run.OwnedWriter)
    assert (compiled.meta["plant_steps"], python.meta["plant_steps"]) == ("compiled", "python")
    np.testing.assert_array_equal(compiled.data, python.data)


@pytest.mark.parametrize("value", ["garbage", "kernel", " compiled"])
def test_a_bad_engine_setting_is_one_line_before_anything_is_written(value, tmp_path, monkeypatch, capsys):
    from jsb_npc.cli import main

    monkeypatch.setenv("JSB_NPC_ENGINE", value)
    assert main(["run", "A1.2", "--set", "duration_s=0.1", "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"JSB_NPC_ENGINE={value!r}: allowed compiled, python" in err
    assert not (tmp_path / "out").exists()
    with pytest.raises(Exception, match="allowed compiled, python"):
        _fly(load_case("A1.2").with_overrides(["duration_s=0.1"]), engine="auto")


def test_an_empty_engine_setting_means_the_default(monkeypatch):
    monkeypatch.setenv("JSB_NPC_ENGINE", "")
    assert _fly(load_case("A1.2").with_overrides(["duration_s=0.1"]), engine="auto").meta["engine"] == "compiled"


@pytest.mark.slow
def test_ctrl_c_stops_a_natively_stepped_jsbsim_run_mid_run(tmp_path):
    """The compiled JSBSim loop holds the interpreter for the whole run, but lets it handle the signals received
    every SIGNAL_EVERY steps: a SIGINT from outside, 1 s into a 600-s run (at least 6 s of flying), raises
    KeyboardInterrupt there, with JSBSim's clock past its start and short of its end."""
    import signal
    import subprocess
    import sys
    import time

    probe = ("from jsb_npc import build_simulation, load_case, run_scenario\n"
             "run_scenario(load_case('A1.2').with_overrides(['plant.model=jsbsim', 'duration_s=0.01']))  # core loaded\n"
             "simulation, x0 = build_simulation(load_case('A1.2').with_overrides(['plant.model=jsbsim', 'duration_s=600']))\n"
             "print('flying', flush=True)\n"
             "try:\n"
             "    simulation.run(x0, engine='compiled')\n"
             "    print('finished')\n"
             "except KeyboardInterrupt:\n"
             "    print('interrupted at', simulation.plant.fdm.get_sim_time())\n")
    child = subprocess.Popen([sys.executable, "-c", probe], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                             cwd=tmp_path)
    try:
        assert child.stdout.readline().strip() == "flying", child.stderr.read()
        time.sleep(1.0)  # into the compiled loop: the run's build and reset take milliseconds
        child.send_signal(signal.SIGINT)
        out, err = child.communicate(timeout=120)
    finally:
        child.kill()
    words = out.split()
    assert child.returncode == 0 and words[:2] == ["interrupted", "at"], (out, err)
    assert 0.0 < float(words[2]) < 599.0


def test_the_native_writer_of_owned_controls_writes_what_apply_controls_writes():
    """plants.native_run.OwnedWriter on the F-16's owned controls: for controls inside, at and far beyond each
    channel's bounds, the values written natively equal JSBSimAircraftPlant.property_values bit for bit, and each
    node's WRITE attribute is off again after the write (the aircraft's FCS cannot write it)."""
    from jsb_npc.plants.native_nodes import node_addresses
    from jsb_npc.plants.native_run import OwnedWriter, owned_write

    simulation, x0 = build_simulation(load_case("F16.1"))
    plant = simulation.plant
    plant.reset(x0)
    owned = plant.loop_io().owned
    writer = OwnedWriter.verified(owned, node_addresses(list(owned.nodes)))
    assert writer is not None
    rng = np.random.default_rng(3)
    for u in [np.zeros(3), *rng.uniform(-0.5, 0.5, size=(20, 3)), np.array([10.0, -10.0, 10.0]),
              np.array([-10.0, 10.0, -10.0])]:
        assert owned_write(writer.table, writer.mapping, u)
        assert [n.get_double_value() for n in owned.nodes] == plant.property_values(u)
        assert not any(n.get_attribute(owned.attribute) for n in owned.nodes)
        assert writer.mapping[12:15].tolist() == u.tolist()
    plant.close()
