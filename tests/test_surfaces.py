"""Surface positions beside the law's commands: jsbsim-full logs its actuators' outputs (`<control>_pos`), exported
as `<control>_pos_deg` beside `<control>_cmd_deg`; plants whose surfaces are the controls keep `<control>_deg`."""

from __future__ import annotations

import math

import numpy as np
import pytest

from jsb_npc import load_case, load_run
from jsb_npc.aircraft.model import CONTROL_NAMES
from jsb_npc.plants.aircraft_files import ControlChannel, resolve_aircraft
from jsb_npc.plants.aircraft_trim import trim_aircraft
from jsb_npc.plants.jsbsim_aircraft import JSBSimAircraftPlant
from jsb_npc.sim.build import run_scenario

#: slowed actuators (deg/s), so that the 1.5-s maneuver drives each into its rate limit
RATES = {"aileron": 20.0, "rudder": 15.0, "elevator": 10.0}


@pytest.fixture(scope="module")
def full_run():
    scenario = load_case("A1.2").for_plant("jsbsim-full").with_overrides(
        ["duration_s=1.5"] + [f"plant.actuator_rates_dps.{c}={r}" for c, r in RATES.items()])
    return run_scenario(scenario)


def test_the_logged_surfaces_never_move_faster_than_their_rate_limits(full_run):
    """Each logged position moves at most rate x dt per 1-ms step (JSBSim's rate limit), reaches that rate (the
    test drives the limit), and lags its command somewhere by more than a degree."""
    t = full_run.column("t")
    dt = float(t[1] - t[0])
    for control, rate in RATES.items():
        position, command = full_run.column(f"{control}_pos"), full_run.column(control)
        speed = np.degrees(np.abs(np.diff(position))) / dt
        assert speed.max() <= rate * (1 + 1e-9)
        assert speed.max() >= rate * (1 - 1e-6)
        assert np.degrees(np.abs(command - position)).max() > 1.0


def test_positions_are_deviations_from_trim_within_the_actuator_ranges(full_run):
    """position + trim surface stays within the actuator's [min, max]; at t = 0 the surfaces sit at trim."""
    scenario = load_case("A1.2").for_plant("jsbsim-full")
    from jsb_npc.sim.build import make_plant

    plant = make_plant(scenario)
    try:
        for control, trim in zip(CONTROL_NAMES, plant.trim_surfaces):
            lo, hi, _ = plant.actuators[control]
            absolute = np.degrees(full_run.column(f"{control}_pos") + trim)
            assert absolute.min() >= lo - 1e-9 and absolute.max() <= hi + 1e-9
            assert full_run.column(f"{control}_pos")[0] == 0.0
    finally:
        plant.close()


def test_export_names_the_command_and_the_position_and_reads_back(full_run, tmp_path):
    frame = full_run.to_pandas()
    for control in CONTROL_NAMES:
        assert f"{control}_cmd_deg" in frame and f"{control}_pos_deg" in frame and f"{control}_deg" not in frame
    assert full_run.units()["elevator_pos_deg"] == "deg"
    assert set(full_run.metrics["surface_max_deg"]) == set(CONTROL_NAMES)
    back = load_run(full_run.save(tmp_path, figure=False))
    assert back.logs_surfaces
    for control in CONTROL_NAMES:
        assert np.allclose(back.column(f"{control}_pos"), full_run.column(f"{control}_pos"), rtol=1e-15, atol=0)
        assert np.allclose(back.column(control), full_run.column(control), rtol=1e-15, atol=0)


def test_paper_matching_plant_logs_no_surfaces():
    """On jsbsim the law's controls are the surfaces: no position columns, `<control>_deg` as before."""
    result = run_scenario(load_case("A1.2").for_plant("jsbsim").with_overrides(["duration_s=0.05"]))
    frame = result.to_pandas()
    assert not result.logs_surfaces and "elevator_deg" in frame and "elevator_pos_deg" not in frame
    assert "surface_max_deg" not in result.metrics


def test_a_channel_on_a_pilot_command_logs_its_surface_through_the_fcs():
    """The F-16 with its elevator on the pilot's fcs/elevator-cmd-norm: the logged elevator is JSBSim's
    fcs/elevator-pos-rad less its start, in the law's sign; surface-mapped channels read back u."""
    name, directory = resolve_aircraft("f16")
    channels = (ControlChannel("fcs/aileron-pos-rad", -1.0, -0.375, 0.375),
                ControlChannel("fcs/rudder-pos-rad", 1.0, -0.524, 0.524),
                ControlChannel("fcs/elevator-cmd-norm", -1.0, -1.0, 1.0))
    settings = {"fcs/fbw-override": 1.0}
    assert JSBSimAircraftPlant.logs_surfaces is False
    trim = trim_aircraft(name, directory, channels[:2] + (ControlChannel("fcs/elevator-pos-rad", 1.0, -0.436, 0.436),),
                         settings, 0.6, 15000.0, 0.001)
    plant = JSBSimAircraftPlant(name, directory, trim, controls=channels, settings=settings)
    try:
        assert plant.logs_surfaces
        plant.reset(plant.trim_state())
        handles, zero, gain = plant.surface_readout()
        assert gain == (-1.0, 1.0, -1.0) and zero[:2] == trim.controls[:2]
        u = (math.radians(2.0), math.radians(-1.0), 0.2)
        for _ in range(300):
            plant.step(u, 1)
        aileron, rudder, elevator = plant.surface_positions()
        assert aileron == pytest.approx(u[0], abs=1e-12) and rudder == pytest.approx(u[1], abs=1e-12)
        surface = plant.property("fcs/elevator-pos-rad")
        assert elevator == -(surface - zero[2]) and abs(elevator) > math.radians(0.5)
    finally:
        plant.close()


@pytest.mark.slow
def test_the_history_figure_draws_the_surface_as_the_run_and_the_command_thin(full_run):
    """The elevator panel: the run's line is the surface position; the law's command is the thin dotted line, named
    'commanded surface' in the legend beside the outputs' dashed 'command' (one entry for both read as the output's
    command in the control panels)."""
    from matplotlib.lines import Line2D

    from jsb_npc.report.figures import plot_history
    from jsb_npc.report.style import COMMAND_STYLE, SURFACE_COMMAND_STYLE

    figure = plot_history([full_run])
    panel = next(ax for ax in figure.axes if "elevator" in ax.get_ylabel())
    lines = [line for line in panel.get_lines() if len(line.get_xdata()) > 2]
    surface, command = np.degrees(full_run.column("elevator_pos")), np.degrees(full_run.column("elevator"))
    command_line = next(line for line in lines if line.get_color() == COMMAND_STYLE["color"])
    run_line = next(line for line in lines if line is not command_line)
    assert np.allclose(run_line.get_ydata(), surface[:len(run_line.get_ydata())])
    assert np.allclose(command_line.get_ydata(), command[:len(command_line.get_ydata())])
    assert command_line.get_linewidth() < run_line.get_linewidth()
    def pattern(line) -> tuple:
        return line._unscaled_dash_pattern

    dotted = pattern(Line2D([], [], ls=SURFACE_COMMAND_STYLE["ls"]))
    assert pattern(command_line) == dotted != pattern(Line2D([], [], ls=COMMAND_STYLE["ls"]))
    theta = next(ax for ax in figure.axes if ax.get_ylabel().startswith(r"$\theta$"))
    assert all(pattern(line) != dotted for line in theta.get_lines())
    legend = {t.get_text(): h for t, h in zip(figure.legends[0].get_texts(), figure.legends[0].legend_handles)}
    assert pattern(legend["commanded surface"]) == dotted and "command" in legend
