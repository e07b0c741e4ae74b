"""Identification of the paper's model from JSBSim aircraft, and the jsbsim-aircraft plant on the F-16.

Each aircraft is identified once per module (module-scoped fixtures, about 2 s in all)."""

from __future__ import annotations

import math
import re
import subprocess
import sys

import numpy as np
import pytest

from jsb_npc.aircraft.flight_condition import DERIVATIVE_NAMES, load_flight_condition
from jsb_npc.cli import main
from jsb_npc.identify.aircraft import identify_aircraft
from jsb_npc.plants.aircraft_trim import LATERAL_TOLERANCE, TRIM_TOLERANCE, AircraftTrimError, trim_aircraft
from jsb_npc.plants.aircraft_files import default_control_map, resolve_aircraft
from jsb_npc.plants.base import PlantError
from jsb_npc.plants.paper import PaperPlant
from jsb_npc.scenario import load_case
from jsb_npc.scenario.fields import ScenarioError
from jsb_npc.sim.build import make_plant, run_scenario

#: near-zero derivatives are compared in absolute terms (the issue's 1e-3)
ABSOLUTE = 1e-3


@pytest.fixture(scope="module")
def identified():
    f16 = load_case("F16.1").plant
    return {
        "npc_fc1": identify_aircraft("npc_fc1", 0.9, 20000.0),
        "npc_fc2": identify_aircraft("npc_fc2", 0.7, 0.0),
        "npc_full": identify_aircraft("npc_full", 0.9, 20000.0),
        "f16": identify_aircraft("f16", 0.6, 15000.0, controls=f16.control_channels(), settings=f16.settings, name="F16"),
    }



@pytest.mark.slow
@pytest.mark.parametrize("aircraft, condition", [("npc_fc1", "FC1"), ("npc_fc2", "FC2")])
def test_round_trip_every_derivative_within_one_percent(identified, aircraft, condition):
    fc, ref = identified[aircraft].fc, load_flight_condition(condition)
    for name in DERIVATIVE_NAMES:
        value, reference = fc[name], ref[name]
        if abs(reference) > 0.1:
            assert abs(value / reference - 1.0) < 0.01, (name, value, reference)
        else:
            assert abs(value - reference) < ABSOLUTE, (name, value, reference)
    # the paper-matching aircraft is linear: every step gives the same central difference
    assert max(abs(f.nonlinearity) for f in identified[aircraft].fits.values()) < 1e-9


@pytest.mark.slow
def test_round_trip_residual_is_the_trim_offset_through_the_alpha_cross_terms(identified):
    """Level flight trims npc_fc1 at alpha0 + 1.4e-5 rad; the terms with an alpha cross term move by exactly that."""
    ident = identified["npc_fc1"]
    fc, ref = ident.fc, load_flight_condition("FC1")
    da = ident.trim.alpha_rad - ref.alpha0_rad
    assert 0 < da < 2e-5
    for name, cross in (("l_beta", "l_beta_alpha"), ("l_r", "l_r_alpha"), ("n_p", "n_p_alpha"), ("l_da", "l_alpha_da"),
                        ("n_da", "n_alpha_da")):
        assert fc[name] == pytest.approx(ref[name] + ref[cross] * da, rel=1e-9, abs=1e-12)
    for name in ("mbar_alpha", "mbar_q", "m_alphadot", "mbar_de", "z_alpha", "z_de", "y_beta", "l_p", "n_r", "n_dr"):
        assert fc[name] == pytest.approx(ref[name], rel=1e-9, abs=1e-12), name


def test_jsbsim_full_comes_back_close_to_fc1_with_the_differences_explained(identified):
    """npc_full holds FC1's nondimensional coefficients with the alpha-dot split back out; at its own level trim
    (alpha 1.479 deg, thrust 6,535 lbf) the identification recovers the combined terms."""
    ident = identified["npc_full"]
    fc, ref, trim = ident.fc, load_flight_condition("FC1"), ident.trim
    da = trim.alpha_rad - ref.alpha0_rad
    # pitch: the split m_q + m_alphadot, m_alpha + m_alphadot z_alpha comes back through JSBSim's own alpha'
    assert fc["mbar_q"] == pytest.approx(ref["mbar_q"], rel=1e-4)
    assert fc["mbar_de"] == pytest.approx(ref["mbar_de"], rel=1e-4)
    assert fc["m_alphadot"] == pytest.approx(ref["m_alphadot"] * math.cos(trim.alpha_rad), rel=1e-4)
    assert fc["mbar_alpha"] == pytest.approx(ref["mbar_alpha"] + ref["m_alphadot"] * (fc["z_alpha"] - ref["z_alpha"]),
                                             rel=1e-4)
    # roll and yaw: FC1 evaluated at the trim alpha
    for name, cross in (("l_beta", "l_beta_alpha"), ("l_r", "l_r_alpha"), ("n_p", "n_p_alpha"), ("l_da", "l_alpha_da"),
                        ("n_da", "n_alpha_da")):
        assert fc[name] == pytest.approx(ref[name] + ref[cross] * da, rel=1e-3, abs=1e-5), name
    for name in ("l_p", "l_q", "l_beta_alpha", "l_r_alpha", "l_alpha_da", "l_dr", "n_beta", "n_r", "n_p_alpha",
                 "n_alpha_da", "n_dr"):
        assert fc[name] == pytest.approx(ref[name], rel=1e-4), name
    assert abs(fc["n_q"]) < 2e-4  # the rotating Earth's rate in JSBSim's gyroscopic terms
    # forces: the exact equations add thrust (alpha') and drag (beta') per m V, which Eq. (26) leaves out
    mV = ident.inertia["mass"] * trim.V_fps
    assert fc["z_alpha"] == pytest.approx(ref["z_alpha"] - trim.thrust_lbf * math.cos(trim.alpha_rad) / mV, rel=2e-3)
    assert fc["y_beta"] == pytest.approx(ref["y_beta"] - trim.thrust_lbf * math.cos(trim.alpha_rad) / mV, rel=2e-3)


@pytest.mark.parametrize("aircraft", ["npc_fc1", "npc_fc2", "npc_full", "f16"])
def test_trim_residuals_below_tolerance(identified, aircraft):
    r = identified[aircraft].trim.residuals
    assert max(abs(r["udot_g"]), abs(r["wdot_g"]), 10 * abs(r["qdot_rad_s2"])) < TRIM_TOLERANCE
    assert max(abs(r["vdot_g"]), abs(r["pdot_rad_s2"]), abs(r["rdot_rad_s2"])) < LATERAL_TOLERANCE
    assert max(abs(r["udot_g"]), abs(r["wdot_g"])) < 1e-12  # what it reaches here


def test_trim_matches_jsbsim_full_and_jsbsims_own_trim(identified):
    full = identified["npc_full"].trim  # the same numbers the project's jsbsim-full trim reports (README)
    assert math.degrees(full.alpha_rad) == pytest.approx(1.479, abs=5e-4) and full.throttle == pytest.approx(0.728, abs=5e-4)
    f16 = identified["f16"].trim  # JSBSim's own do_trim(1) gives alpha 1.9356 deg, throttle 0.3558 here
    assert math.degrees(f16.alpha_rad) == pytest.approx(1.9356, abs=2e-4) and f16.throttle == pytest.approx(0.3558, abs=2e-4)


@pytest.mark.slow
def test_untrimmable_condition_is_a_one_line_error_naming_it():
    name, directory = resolve_aircraft("f16")
    with pytest.raises(AircraftTrimError, match=r"no level-flight trim for f16 at Mach 1\.8, 0 ft") as info:
        trim_aircraft(name, directory, default_control_map(name), {}, 1.8, 0.0, 0.001)
    assert "\n" not in str(info.value)


def test_the_shipped_f16_condition_is_this_identification(identified):
    shipped, fresh = load_flight_condition("F16"), identified["f16"].fc
    for name in DERIVATIVE_NAMES:
        assert shipped[name] == pytest.approx(fresh[name], rel=1e-9, abs=1e-15), name
    assert shipped.alpha0_rad == pytest.approx(fresh.alpha0_rad, rel=1e-9)
    for key in ("aircraft", "aircraft_sha256", "condition", "trim", "method", "steps", "controls", "fit_mbar_alpha"):
        assert key in shipped.provenance
    assert shipped.provenance["aircraft"] == "jsbsim:f16"


def test_identified_file_is_accepted_as_a_path(identified, tmp_path):
    path = identified["npc_fc1"].write(tmp_path / "mine.toml")
    case = load_case("A2.1").with_overrides([f"plant.flight_condition={path}", f"controller.flight_condition={path}",
                                             "duration_s=0.5"])
    assert case.plant.flight_condition == str(path.resolve())
    assert run_scenario(case).status == "ok"


def _doublet(plant, x0, control, amplitude, duration=4.0):
    plant.reset(x0)
    states = [plant.state()]
    for k in range(int(round(duration / 0.01))):
        t = 0.01 * k
        u = [0.0, 0.0, 0.0]
        u[control] = amplitude if t < 1.0 else -amplitude if t < 2.0 else 0.0
        plant.step(u, 10)
        states.append(plant.state())
    return np.array(states)


@pytest.mark.parametrize("control, amplitude_deg, excited, tolerance", [
    (0, 1.0, (0, 2, 4, 5), 0.025), (1, 1.0, (0, 2, 4, 5), 0.025), (2, 0.5, (1, 3, 6), 0.08)])
def test_identified_model_flies_small_doublets_like_the_f16(control, amplitude_deg, excited, tolerance):
    """Open loop, 4 s, the doublet 1 s each way; the identified model (RK4 of Eq. 26, constant speed) against the
    F-16 (variable speed, its own engine). Measured: aileron and rudder within 2.0 % of each excited state's peak
    excursion at 1 and 0.5 deg alike (so not nonlinearity: JSBSim's first-order integration of step inputs, the
    one-frame input delay); elevator 6.3 % at 0.5 deg (the speed and qbar change the constant-speed model leaves
    out, and the curvature of the tables; at 1 deg alpha leaves the table segment 0..5 deg and it is 19 %)."""
    case = load_case("F16.1")
    f16 = make_plant(case)
    x0 = f16.trim_state()
    model = PaperPlant(load_flight_condition("F16"), 0.001)
    a = _doublet(f16, x0, control, math.radians(amplitude_deg))
    b = _doublet(model, x0, control, math.radians(amplitude_deg))
    peak = np.max(np.abs(a - np.array(x0)), axis=0)
    worst = max(np.max(np.abs(a[:, i] - b[:, i])) / peak[i] for i in excited)
    assert worst < tolerance


@pytest.fixture(scope="module")
def f16_run():
    return run_scenario(load_case("F16.1"))


@pytest.mark.slow
def test_f16_case_ends_with_a_status_and_its_history(f16_run):
    m = f16_run.metrics
    assert f16_run.status == "ok" and f16_run.plant_model == "jsbsim-aircraft"
    assert m["steps"] == 10000 and f16_run.data.shape[0] == 10001 and np.isfinite(f16_run.data).all()
    assert max(m["e_max_deg"].values()) < 0.2  # measured 0.084 deg (phi)
    assert m["speed_change_pct"] < -1.0 and 1.5 < m["nz_max_g"] < 9.0  # the speed is free; within the F-16's 9 g
    assert m["u_max_deg"]["aileron"] < math.degrees(0.375)  # inside the F-16's surface ranges
    assert f16_run.control_limits is not None


@pytest.mark.slow
def test_f16_rerun_is_bit_identical(f16_run):
    again = run_scenario(load_case("F16.1"))
    assert np.array_equal(again.data, f16_run.data)


@pytest.mark.slow
def test_f16_run_is_silent_and_writes_only_its_run_folder(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "jsb_npc.cli", "run", "F16.1", "--out", "out", "--set", "duration_s=0.5",
                           "--name", "F16.1"],
                          cwd=tmp_path, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == "" and proc.stdout.count("\n") == 1 and proc.stdout.startswith("F16.1 [jsbsim-aircraft]")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["F16.1-jsbsim-aircraft"]


def test_f16_case_flies_its_identified_model_on_the_paper_plant():
    case = load_case("F16.1").for_plant("paper").with_overrides(["duration_s=0.5"])
    assert case.plant.aircraft == "" and run_scenario(case).status == "ok"


def test_a_missing_surface_names_the_aircrafts_own_and_the_standard_ones(tmp_path, capsys):
    """The F-16's FCS moves its own surfaces (fcs/aileron-pos-rad, the horizontal tails dht-*), beside the ones
    every JSBSim aircraft has; the hint lists both, each by name (the rudder was cut off before)."""
    assert main(["identify", "f16", "--mach", "0.6", "--altitude-ft", "15000", "--control",
                 "aileron=fcs/nonexistent-pos-rad", "--out", str(tmp_path / "f.toml")]) == 2
    message = capsys.readouterr().err
    assert "has no properties ['fcs/nonexistent-pos-rad']" in message and message.count("\n") == 1
    assert not (tmp_path / "f.toml").exists()
    own, standard = message.split("surface positions ")[1].split(" beside JSBSim's standard ")
    assert own.split(", ") == ["fcs/aileron-pos-rad", "fcs/dht-left-pos-rad", "fcs/dht-right-pos-rad",
                               "fcs/lef-pos-rad", "fcs/tef-pos-rad"]
    assert "fcs/rudder-pos-rad" in standard and "fcs/mag-" not in message


def test_aircraft_plant_checks_every_property_against_the_catalogue():
    case = load_case("F16.1").with_overrides(
        ["plant.controls={elevator = {property = \"fcs/elevatr-pos-rad\", scale = 1.0}}"])
    with pytest.raises(PlantError, match="fcs/elevatr-pos-rad"):
        make_plant(case).reset((0, 0, 0, 0.03, 0, 0, 0.03))
    case = load_case("F16.1").with_overrides(["plant.settings={\"fcs/fbw-overide\" = 1.0}"])
    with pytest.raises(PlantError, match="fcs/fbw-overide"):
        make_plant(case)


@pytest.mark.parametrize("override, message", [
    ("plant.aircraft=nope", "plant.aircraft: aircraft 'nope'"),
    ("plant.controls={aileron = {scale = 1.0}}", "plant.controls.aileron.property: missing"),
    ("plant.controls={flap = {property = \"fcs/flap-pos-rad\"}}", "unknown key 'plant.controls.flap'"),
    ("plant.controls={rudder = {property = \"fcs/rudder-pos-rad\", scale = 0.0}}", "scale must be a finite non-zero"),
    ("plant.controls={rudder = {property = \"fcs/rudder pos\"}}", "is not a JSBSim property name"),
    ("plant.kinematics=paper", "plant.kinematics: applies to models 'paper' and 'jsbsim' only"),
])
def test_aircraft_keys_are_validated_at_parse_time(override, message):
    with pytest.raises(ScenarioError, match=re.escape(message) if "(" not in message else message):
        load_case("F16.1").with_overrides([override])


def test_an_aircraft_case_flies_its_model_on_paper_or_jsbsim_and_is_refused_on_jsbsim_full(tmp_path, capsys):
    """--plant drops the aircraft's keys where its identified model is the truth (paper, jsbsim); jsbsim-full is
    the paper's own airplane, so the F-16 would be swapped for it without a word: one line, nothing written."""
    case = load_case("F16.1")
    for plant in ("paper", "jsbsim"):
        assert case.for_plant(plant).plant.aircraft == "" and case.for_plant(plant).plant.model == plant
    with pytest.raises(ScenarioError, match=r"^plant.model = 'jsbsim-full': F16.1 flies the JSBSim aircraft 'f16'"):
        case.for_plant("jsbsim-full")
    assert main(["run", "F16.1", "--plant", "jsbsim-full", "--out", str(tmp_path / "out")]) == 2
    assert "jsbsim-full is the paper's airplane" in capsys.readouterr().err and not (tmp_path / "out").exists()


def test_aircraft_keys_only_on_the_aircraft_plant():
    with pytest.raises(ScenarioError, match="plant.aircraft: applies to model 'jsbsim-aircraft' only"):
        load_case("A1.2").with_overrides(["plant.aircraft=f16"])
    with pytest.raises(ScenarioError, match="plant.aircraft: missing"):
        load_case("A1.2").with_overrides(["plant.model=jsbsim-aircraft"])
    assert "aircraft" not in load_case("A1.2").to_dict()["plant"]  # the other plants' resolved scenarios are unchanged


def test_resolved_aircraft_scenario_parses_back_to_itself():
    from jsb_npc.scenario.schema import parse_scenario

    case = load_case("F16.1")
    assert parse_scenario(case.to_dict()) == case


def test_identify_cli_writes_a_flight_condition_file(tmp_path, capsys):
    out = tmp_path / "fc1-again.toml"
    assert main(["identify", "npc_fc1", "--mach", "0.9", "--altitude-ft", "20000", "--out", str(out)]) == 0
    line = capsys.readouterr().out
    assert line.startswith("identify: npc_fc1 at Mach 0.9, 20000 ft") and str(out) in line
    fc = load_flight_condition(out)
    assert fc.name == "npc_fc1-M0.9-20000ft" and fc["l_p"] == pytest.approx(-3.933, rel=1e-9)
    assert fc.provenance["aircraft"] == "jsb-npc:npc_fc1" and len(fc.provenance["aircraft_sha256"]) == 64


def test_identify_cli_errors_are_one_line(capsys):
    assert main(["identify", "f16", "--mach", "0.6", "--altitude-ft", "15000", "--control", "elevator"]) == 2
    assert main(["identify", "nope", "--mach", "0.6", "--altitude-ft", "15000"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 2 and "NAME=PROPERTY" in err and "aircraft 'nope'" in err


@pytest.mark.slow
def test_aircraft_trims_are_kept_on_disk_and_an_edited_aircraft_trims_again(tmp_path, monkeypatch):
    """A solved trim is read back bit for bit by a process that has not solved it (the in-memory cache emptied
    here) without solving; a changed file of the aircraft's folder changes its key."""
    import shutil

    import jsb_npc.plants.aircraft_trim as aircraft_trim

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    name, directory = resolve_aircraft("f16")
    copy = tmp_path / "aircraft"
    shutil.copytree(directory / name, copy / name)
    monkeypatch.setattr(aircraft_trim, "_CACHE", {})
    solved = trim_aircraft(name, copy, default_control_map(name), {}, 0.6, 15000.0, 0.001)
    monkeypatch.setattr(aircraft_trim, "_CACHE", {})
    real = aircraft_trim._solve
    monkeypatch.setattr(aircraft_trim, "_solve", lambda *a: pytest.fail("solved again"))
    again = trim_aircraft(name, copy, default_control_map(name), {}, 0.6, 15000.0, 0.001)
    assert again == solved and isinstance(again.controls, tuple)
    with open(next(copy.glob(f"{name}/*.xml")), "a") as f:
        f.write("\n<!-- edited -->\n")
    monkeypatch.setattr(aircraft_trim, "_CACHE", {})
    calls = []
    monkeypatch.setattr(aircraft_trim, "_solve", lambda *a: calls.append(1) or real(*a))
    trim_aircraft(name, copy, default_control_map(name), {}, 0.6, 15000.0, 0.001)
    assert calls == [1]


MALFORMED = {"unclosed": b'<?xml version="1.0"?>\n<fdm_config name="bad"><metrics', "empty": b"",
             "binary": bytes(range(1, 200)),
             "entities": b'<?xml version="1.0"?>\n<!DOCTYPE x [<!ENTITY a "aaaaaaaaaa"><!ENTITY b "&a;&a;&a;&a;&a;">]>\n'
                         b'<fdm_config name="bad">&b;</fdm_config>'}


@pytest.mark.slow
@pytest.mark.parametrize("content", MALFORMED)
def test_a_malformed_aircraft_file_is_one_line_naming_it(content, tmp_path, capsys):
    from jsb_npc.cli import main

    (tmp_path / "bad").mkdir()
    (tmp_path / "bad" / "bad.xml").write_bytes(MALFORMED[content])
    identify = ["identify", "bad", "--aircraft-path", str(tmp_path), "--mach", "0.5", "--altitude-ft", "10000", "--out",
                str(tmp_path / "x.toml")]
    for argv in (identify, ["run", "F16.1", "--set", "plant.aircraft=bad", "--set", f"plant.aircraft_path='{tmp_path}'",
                            "--out", str(tmp_path / "out")]):
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "JSBSim could not load aircraft 'bad'" in err, err
    assert not (tmp_path / "x.toml").exists() and not (tmp_path / "out").exists()
    if content == "binary":  # and JSBSim's own parse messages do not reach the user's terminal
        done = subprocess.run([sys.executable, "-m", "jsb_npc", *identify], capture_output=True, text=True, timeout=120,
                              cwd=tmp_path)  # outside the checkout: the installed package
        assert done.returncode == 2 and done.stdout == "" and done.stderr.count("\n") == 1, (done.stdout, done.stderr)


@pytest.mark.parametrize("entry", ["folder", "missing path"])
def test_an_aircraft_path_entry_that_is_not_a_file_is_refused_not_passed_over(entry, tmp_path, capsys):
    """An aircraft_path whose f16/f16.xml was a folder, or that did not exist, flew the shipped F-16 instead with
    exit 0: the user's aircraft was never the one flown. Each is one line naming the path, nothing written."""
    from jsb_npc.cli import main

    path = tmp_path / "ac"
    if entry == "folder":
        (path / "f16" / "f16.xml").mkdir(parents=True)
    named = str(path / "f16" / "f16.xml") if entry == "folder" else str(path)
    for argv in (["run", "F16.1", "--set", "duration_s=0.2", "--set", f"plant.aircraft_path='{path}'",
                  "--out", str(tmp_path / "out")],
                 ["identify", "f16", "--aircraft-path", str(path), "--mach", "0.5", "--altitude-ft", "10000", "--out",
                  str(tmp_path / "x.toml")]):
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and named in err, err
        assert ("is a folder; an aircraft is the file NAME/NAME.xml" if entry == "folder" else "no such folder") in err
    assert not (tmp_path / "x.toml").exists() and not (tmp_path / "out").exists()


def test_a_design_model_identified_with_another_control_map_is_refused(tmp_path, capsys):
    """identify without --case F16.1 maps the aileron with scale +1 where F16.1 maps -1: flying F16.1 on such a
    file diverged with no warning. The recorded map must be the plant's."""
    from jsb_npc.aircraft.data import aircraft_models_dir
    from jsb_npc.cli import main

    text = (aircraft_models_dir() / "f16.toml").read_text()
    recorded = "aileron = fcs/aileron-pos-rad = trim + -1 u"
    assert recorded in text
    other = tmp_path / "f16-plus.toml"
    other.write_text(text.replace(recorded, "aileron = fcs/aileron-pos-rad = trim + 1 u"))
    assert main(["run", "F16.1", "--set", f"controller.flight_condition='{other}'", "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "was identified with the controls" in err and "trim + 1 u" in err
    assert not (tmp_path / "out").exists()


def test_an_aircraft_without_the_default_surfaces_gets_a_hint_to_map_them(tmp_path, capsys):
    from jsb_npc.cli import main

    assert main(["identify", "c172p", "--mach", "0.2", "--altitude-ft", "5000", "--out", str(tmp_path / "c.toml")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--control NAME=PROPERTY" in err and "fcs/left-aileron-pos-rad" in err


@pytest.mark.parametrize("value", ["nan", "inf", "1e308", "-1e10", "x", ""])
def test_a_setting_that_is_not_a_plausible_number_is_refused(value, tmp_path, capsys):
    from jsb_npc.cli import main

    assert main(["identify", "f16", "--mach", "0.6", "--altitude-ft", "15000", "--setting", f"fcs/fbw-override={value}",
                 "--out", str(tmp_path / "f.toml")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "finite number within +-1e+09" in err and not (tmp_path / "f.toml").exists()


@pytest.mark.parametrize("out, says", [
    ("afile/x.toml", "--out's folder '{tmp}/afile' is a file, not a folder"),
    ("", "--out '{tmp}' is a folder; give the flight-condition file's name"),
])
def test_a_bad_out_is_one_line_before_any_probe(tmp_path, capsys, out, says):
    """Checked before the aircraft is probed (it was found only when the file was written, as 'File exists')."""
    (tmp_path / "afile").write_text("mine")
    assert main(["identify", "f16", "--mach", "0.6", "--altitude-ft", "15000", "--out", str(tmp_path / out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and says.format(tmp=tmp_path) in err, err
    assert (tmp_path / "afile").read_text() == "mine"
