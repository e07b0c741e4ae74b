"""The readable classes in front of the compiled core check what they hand it (the compiled functions index their
arrays unchecked), plants the compiled loop does not know fly their own step(), a JSBSim plant goes on from where
a loop left it, and NUMBA_DISABLE_JIT=1 still flies (as plain Python)."""

from __future__ import annotations

import math
import os
import subprocess
import sys

import numpy as np
import pytest

from jsb_npc import build_simulation, load_case, run_scenario
from jsb_npc.aircraft.model import PaperAircraftModel
from jsb_npc.aircraft.outputs import output_map
from jsb_npc.control.law import ControllerError
from jsb_npc.plants import PaperPlant
from jsb_npc.sim.departure import DepartureLimits
from jsb_npc.sim.sensors import SIGNALS, Sensors

X = (0.1, -0.2, 0.05, 0.03, 0.01, 0.2, 0.1)


def test_wrong_lengths_are_a_clear_error_not_a_wrong_number(fc2):
    model = PaperAircraftModel(fc2)
    for call in (lambda: model.f(X[:3]), lambda: model.g(X[:2]), lambda: model.xdot(X, [0.1]),
                 lambda: model.drift_gradient("theta", X[:2]), lambda: output_map(model, ("theta", "beta", "phi")).lie(X[:4]),
                 lambda: DepartureLimits(1.0, 1.0, 1.0).violation(X[:4]), lambda: model.f("abc")):
        with pytest.raises(ValueError, match="expected (7|3) numbers"):
            call()
    plant = PaperPlant(fc2)
    with pytest.raises(ValueError, match="x0: expected 7 numbers"):
        plant.reset([0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="u: expected 3 numbers"):
        plant.step([0.1], 1)
    with pytest.raises(ValueError, match="n_steps -1"):
        plant.step([0.0, 0.0, 0.0], -1)


def test_the_controller_checks_its_integral_states_and_commands():
    simulation, _ = build_simulation(load_case("A1.2").with_overrides(["duration_s=0.01"]))
    controller = simulation.controller
    with pytest.raises(ControllerError, match="x_s: expected 3 integral states"):
        controller.x_s = [0.0]
    with pytest.raises(ControllerError, match="command: expected 3 rows"):
        controller.update(X, np.zeros((3, 2)))  # no y_c'': it would read the next row's y_c
    with pytest.raises(ValueError, match="expected 7 numbers"):
        controller.update(X[:5], np.zeros((3, 3)))
    kept = controller.x_s
    controller.update(X, np.zeros((3, 3)))
    assert kept.tolist() == [0.0, 0.0, 0.0] and controller.x_s.tolist() != [0.0, 0.0, 0.0]  # a copy, not a view


@pytest.mark.slow
def test_sensors_refuse_a_step_past_the_rows_they_were_reset_for():
    sensors = Sensors([0.0] * len(SIGNALS), [0.0] * len(SIGNALS), [0] * len(SIGNALS), seed=1)
    sensors.reset(3)
    assert sensors.measure(2, X, 900.0, 300.0)[:7].tolist() == list(X)
    for k in (3, -1, 2.0):
        with pytest.raises(ValueError, match="expected 0..2"):
            sensors.measure(k, X, 900.0, 300.0)


def test_a_plant_with_a_step_of_its_own_flies_it():
    """A PaperPlant subclass that changes step() (here: a constant roll disturbance) is flown as it says, from
    Python, and the run says why."""
    scenario = load_case("A1.2").with_overrides(["duration_s=0.5"])
    simulation, x0 = build_simulation(scenario)
    nominal = simulation.run(x0)

    class Disturbed(PaperPlant):
        def step(self, u, n_steps):
            super().step([u[0] + 0.01, u[1], u[2]], n_steps)

    simulation.plant = Disturbed(simulation.plant.fc, simulation.plant.dt_s)
    disturbed = simulation.run(x0)
    assert disturbed.meta["engine"] == "python" and "step() of its own" in disturbed.meta["engine_reason"]
    assert disturbed.status == "ok" and not np.array_equal(disturbed.column("p"), nominal.column("p"))


def test_a_jsbsim_plant_goes_on_from_where_the_loop_left_it():
    """After a run from 170 deg of roll, the plant's own state() has the run's last unwrapped phi (it kept the
    initial one), and the speed hold goes on from the loop's integral."""
    for engine in ("compiled", "python"):
        scenario = load_case("A1.2").with_overrides(["plant.model=jsbsim", "duration_s=0.3", "initial.phi_deg=170"])
        simulation, x0 = build_simulation(scenario)
        result = simulation.run(x0, engine=engine)
        assert abs(math.degrees(result.column("phi")[-1]) - 170.0) > 1.0
        assert simulation.plant.state()[5] == result.column("phi")[-1]
        simulation.plant.close()
    simulation, x0 = build_simulation(load_case("A1.2").with_overrides(["plant.model=jsbsim-full", "duration_s=0.3",
                                                                         "plant.throttle=speed-hold"]))
    simulation.run(x0)
    assert simulation.plant.hold[4] != 0.0  # the integral the loop's speed hold built up
    simulation.plant.close()


#: the paper plant for 0.5 s with limits the law's controls reach: the box-constrained minimiser at work
_EXACT = ["duration_s=0.5", "controller.limits_deg={elevator=2.0, rudder=1.0, aileron=1.0}", "controller.limit_mode=exact"]


@pytest.mark.slow
def test_numba_disabled_still_flies_as_plain_python(tmp_path):
    probe = ("from jsb_npc import load_case, run_scenario\n"
             "for p in ('paper', 'jsbsim'):\n"
             "    r = run_scenario(load_case('A1.2').with_overrides([f'plant.model={p}', 'duration_s=0.03']))\n"
             "    print(p, r.status, r.meta['node_access'])\n"
             f"r = run_scenario(load_case('A1.2').with_overrides({_EXACT!r}))\n"
             "print(repr(list(r.metrics['u_max_deg'].values())))\n")
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=300, cwd=tmp_path,
                          env={**os.environ, "NUMBA_DISABLE_JIT": "1", "XDG_CACHE_HOME": str(tmp_path)})
    assert done.returncode == 0, done.stderr
    lines = done.stdout.split("\n")
    assert lines[:2] == ["paper ok none", "jsbsim ok handles"]
    # the exact box-constrained law as plain Python (np.linalg.solve) gives the compiled law's controls (dgesv)
    compiled = list(run_scenario(load_case("A1.2").with_overrides(_EXACT)).metrics["u_max_deg"].values())
    assert eval(lines[2]) == pytest.approx(compiled, abs=1e-9) and max(compiled) == pytest.approx(2.0)
    assert not (tmp_path / "jsb-npc" / "numba").exists() or not any((tmp_path / "jsb-npc" / "numba").rglob("*.nbi"))


def test_a_wrong_column_name_or_overrides_type_says_what_is_allowed():
    """`column('theta_deg')` raised tuple.index's bare ValueError; `with_overrides('controller.q0=10')` read the
    string character by character ('c': expected key=value)."""
    from jsb_npc.scenario import ScenarioError

    result = run_scenario(load_case("A1.2").with_overrides(["duration_s=0.05"]))
    with pytest.raises(KeyError, match=r"column 'theta_deg': not a column of this run .* its columns: t, p, q"):
        result.column("theta_deg")
    assert result.column("theta").shape == (len(result.data),)
    with pytest.raises(ScenarioError, match=r"expected a list of key=value strings"):
        load_case("A1.2").with_overrides("controller.q0=10")
    with pytest.raises(ScenarioError, match=r"override 1: expected a key=value string"):
        load_case("A1.2").with_overrides([1])


def test_a_departure_message_shows_the_value_beyond_its_bound():
    """'|alpha| = 30.0 deg beyond 30.0 deg' (a run of Z1 with q = 0): as many decimals as it takes."""
    limits = DepartureLimits(math.radians(30.0), math.radians(30.0), math.radians(85.0))
    assert limits.violation([0, 0, 0, math.radians(30.0004), 0, 0, 0]) == "|alpha| = 30.0004 deg beyond 30.0000 deg"
    assert limits.violation([0, 0, 0, math.radians(44.8), 0, 0, 0]) == "|alpha| = 44.8 deg beyond 30.0 deg"


def test_plot_refuses_a_suffix_it_cannot_write_before_drawing(tmp_path):
    """`plot('x.txt')` gave matplotlib's own list of formats after drawing; now one line naming the three."""
    result = run_scenario(load_case("A1.2").with_overrides(["duration_s=0.05"]))
    for name in ("x.txt", "noext"):
        with pytest.raises(ValueError, match=r"the figure must end in \.png, \.pdf, \.svg"):
            result.plot(tmp_path / name)
    assert not any(tmp_path.iterdir())
