"""The zero dynamics of the paper model's output choices (the eigenvalues of their linearisation: closed forms
against the transmission zeros of finite-difference Jacobians of Eq. 26), the non-minimum-phase flight-path angle
that no zero-dynamics weight stabilises, and case Z1: unacceptable zero dynamics (alpha past a 30 deg limit) that the
plain law departs on and the weighted law flies, on the paper model and on the paper-matching JSBSim aircraft."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from jsb_npc import load_case
from jsb_npc.aircraft.airframe import default_actuators
from jsb_npc.aircraft.flight_condition import load_flight_condition
from jsb_npc.aircraft.model import STATE_INDEX, PaperAircraftModel
from jsb_npc.analysis.zero_dynamics import (FlightPathOutputs, closed_form_zero_dynamics, closed_loop_jacobian,
                                            linearised_zero_dynamics)
from jsb_npc.control.law import ControllerSettings, PredictiveController
from jsb_npc.control.zero_dynamics import ZeroDynamicsCost
from jsb_npc.sim.build import run_scenario


@pytest.mark.parametrize("condition", ["FC1", "FC2"])
@pytest.mark.parametrize("outputs, n0", [(("theta", "beta", "phi"), 1), (("gamma", "beta", "phi"), 2)])
def test_the_closed_forms_are_the_zeros_of_the_finite_difference_linearisation(condition, outputs, n0):
    fc = load_flight_condition(condition)
    pencil = linearised_zero_dynamics(PaperAircraftModel(fc), outputs)
    closed = closed_form_zero_dynamics(fc, outputs)
    assert len(pencil) == n0 == 7 - (1 if outputs[0] == "gamma" else 2) - 2 - 2
    assert np.allclose(pencil, closed, rtol=1e-6, atol=1e-8)


def test_theta_leaves_stable_zero_dynamics_and_gamma_a_right_half_plane_zero():
    for condition in ("FC1", "FC2"):
        fc = load_flight_condition(condition)
        (alpha_mode,) = closed_form_zero_dynamics(fc, ("theta", "beta", "phi"))
        slow, fast = sorted(closed_form_zero_dynamics(fc, ("gamma", "beta", "phi")), key=lambda z: z.real)
        assert alpha_mode.real < 0 and alpha_mode.imag == 0
        assert slow.real < 0 < fast.real and slow.imag == fast.imag == 0  # a real pair of either sign
        d = fc.derivatives  # the pair's product is minus the zero dynamics' stiffness
        assert np.isclose((slow * fast).real, -(d["mbar_alpha"] - d["mbar_de"] * d["z_alpha"] / d["z_de"]))
    # the full Eq. (26) (y_da kept in beta') adds one fast stable zero and moves none of the design's
    model = PaperAircraftModel(load_flight_condition("FC2"))
    full = linearised_zero_dynamics(model, ("theta", "beta", "phi"), neglect=())
    assert len(full) == 2 and np.isclose(full[1], closed_form_zero_dynamics(model.fc, ("theta", "beta", "phi"))[0])
    assert full[0].real < -1000


def _gamma_law(model, state: str, q: float) -> PredictiveController:
    eye = lambda v: tuple(tuple(v if i == j else 0.0 for j in range(3)) for i in range(3))  # noqa: E731
    settings = ControllerSettings(h=0.1, Q=eye(100.0), R=eye(1.0), gains=((5.0,), (5.0, 10.0), (5.0, 10.0)))
    i = STATE_INDEX[state]
    return PredictiveController(FlightPathOutputs(model), settings, 0.001,
                                ZeroDynamicsCost((i,), (q,), ((0.0, (model.trim_state()[i],)),)))


@pytest.mark.parametrize("state", ["alpha", "q"])
def test_no_weight_on_the_zero_dynamics_stabilises_the_flight_path_loop(state):
    """det J < 0 for the 10-state loop means an odd number of real eigenvalues in the right half plane: the law's
    gamma feedback acts through the elevator's direct lift (D = -z_de), opposite in sign to its trimmed effect
    through alpha, and a weight on alpha or q slows the unstable mode without removing it."""
    model = PaperAircraftModel(load_flight_condition("FC2"))
    command = [[-model.alpha0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]
    unstable = []
    for q in (0.0, 1e2, 1e4, 1e6):
        J = closed_loop_jacobian(_gamma_law(model, state, q), model, command)
        eigenvalues = np.linalg.eigvals(J)
        assert np.linalg.det(J) < 0
        unstable.append(max(eigenvalues.real))
        assert unstable[-1] > 0 and np.min(np.abs(eigenvalues[eigenvalues.real > 0].imag)) == 0
    assert all(a > b for a, b in zip(unstable, unstable[1:]))  # slower with the weight, never stable


def _z1(plant: str, *overrides: str):
    return run_scenario(load_case("Z1").with_overrides([f"plant.model={plant}", *overrides]))


@pytest.mark.parametrize("plant", ["paper", pytest.param("jsbsim", marks=pytest.mark.slow)])
def test_z1_the_plain_law_departs_and_the_weighted_law_flies(plant):
    """The plain law tracks until the alpha limit stops it; the weighted law keeps alpha inside it at the price of
    an aileron beyond jsbsim-full's default +-25 deg (the theory page: 47.9 and 51.0 deg)."""
    case = load_case("Z1")
    limit = case.plant.departure_alpha_deg
    assert case.controller.zero_dynamics["q"][0] > 0 and case.controller.zero_dynamics["states"] == ("alpha",)
    plain = _z1(plant, "controller.zero_dynamics.q=0")
    assert plain.status == "diverged" and "|alpha|" in plain.detail
    assert math.degrees(abs(plain.column("alpha")[-1])) >= limit
    weighted = _z1(plant)
    assert weighted.status == "ok"
    assert weighted.metrics["alpha_max_deg"] < limit
    assert max(weighted.metrics["e_max_deg"].values()) < case.tracking.lost_error_deg
    assert max(plain.metrics["e_max_deg"].values()) < 0.2  # it tracks until the limit
    assert 45.0 < weighted.metrics["u_max_deg"]["aileron"] < 55.0 and default_actuators()["aileron"][1] < 45.0


def test_z1_without_the_alpha_limit_is_a12_peaking_past_it():
    """The plain law's alpha on Z1's maneuver peaks past the limit (it is A1.2, which tracks to hundredths)."""
    free = _z1("paper", "controller.zero_dynamics.q=0", "plant.departure_alpha_deg=60")
    a12 = run_scenario(load_case("A1.2").with_overrides(["duration_s=6"]))
    assert free.status == a12.status == "ok" and np.array_equal(free.column("alpha"), a12.column("alpha"))
    assert free.metrics["alpha_max_deg"] > load_case("Z1").plant.departure_alpha_deg


@pytest.mark.slow
def test_reproduce_gives_z1_a_section_of_its_own(tmp_path):
    from jsb_npc.cli import main

    assert main(["reproduce", "--out", str(tmp_path), "--cases", "Z1", "--plants", "paper", "--set", "duration_s=1.5",
                 "--jobs", "1"]) == 0
    text = (tmp_path / "report.md").read_text()
    section = text[text.index("## Zero dynamics: case Z1"):]
    assert "## Overview" not in text  # Z1 is no row of the paper cases' overview
    rows = [line for line in section.splitlines() if line.startswith("| `paper`")]
    assert len(rows) == 2 and "| ok |" in rows[1]
    # review 11 B1, A4: the plain law is stopped by the case's own alpha limit, not "diverged"; the table gives the
    # controls, and the text says the weighted law's aileron is beyond jsbsim-full's default limits
    assert "| 0 (plain law) | exceeds the case's 30-deg alpha limit at 1.1 s (run stopped; status diverged) |" in rows[0]
    assert "| u_max aileron (deg) | u_max rudder (deg) | u_max elevator (deg) |" in section
    assert "departs" not in section and "until alpha exceeds the case's 30-deg limit at 1.1 s" in section
    aileron = json.loads((tmp_path / "Z1-paper" / "metrics.json").read_text())["u_max_deg"]["aileron"]
    assert f"needs {aileron:.1f} deg of aileron (`jsbsim-full`'s default actuators: ±25 deg)" in section
    assert "at the FC2 design trim" in section and "for every weight tried, 0 to 1e6" in section
    assert "| (gamma, beta, phi) | -14.651, 13.101 |" in section  # the pencil's zeros, as the closed form has them
    assert (tmp_path / "figures" / "Z1-alpha.png").is_file()
    assert (tmp_path / "Z1-paper" / "metrics.json").is_file() and (tmp_path / "Z1-plain-paper" / "metrics.json").is_file()
