"""The Sec. IV robustness certificate along a run (`analysis.certificate`): the Lie derivatives it uses checked by
finite differences, beta_0 at trim against a hand computation, Eq. (19)'s control reproduced from the history,
zero terms on the nominal plant, and the bound's verdict against the run's outcome."""

from __future__ import annotations

import math

import numpy as np
import pytest

from jsb_npc import load_case
from jsb_npc.aircraft.flight_condition import load_flight_condition
from jsb_npc.aircraft.model import parameters
from jsb_npc.analysis.certificate import (Truth, certificate_columns, certificate_metrics, certificate_terms,
                                          exact_model, lie_by_differences, lie_rows, paper_model, truth_lie)
from jsb_npc.sim.build import build_simulation
from jsb_npc.sim.build import truth_of
from jsb_npc.sim.certified import certificate_inputs, certify

THETA_BETA_PHI = np.array([6, 4, 5])


def _fly(case: str, plant: str = "paper", *overrides: str):
    scenario = load_case(case).for_plant(plant).with_overrides(list(overrides))
    simulation, x0 = build_simulation(scenario)
    try:
        return simulation.run(x0, name=case, scenario=scenario.to_dict()), simulation, truth_of(scenario)
    finally:
        simulation.plant.close()


def _states(n: int, seed: int = 3) -> np.ndarray:
    rng = np.random.default_rng(seed)
    scale = np.radians([40, 20, 20, 15, 10, 60, 30])
    return rng.uniform(-1, 1, (n, 7)) * scale + np.array([0, 0, 0, 0.1, 0, 0, 0.05])


def test_the_compiled_lie_derivatives_equal_central_differences_of_the_model():
    """a = grad(L_f c) . f and D = grad(L_f c) . g by differences of Eq. (26) against the compiled `lie`."""
    d = parameters(load_flight_condition("FC2"))
    X = _states(50)
    L1, A, D = lie_rows(X, d, THETA_BETA_PHI)
    L1d, Ad, Dd = lie_by_differences(X, THETA_BETA_PHI, lambda states: paper_model(states, d))
    assert np.array_equal(L1, L1d)
    assert np.allclose(Ad, A, rtol=1e-6, atol=1e-8) and np.allclose(Dd, D, rtol=1e-6, atol=1e-8)


def test_the_exact_kinematics_change_only_beta_and_vanish_at_wings_level_trim():
    """theta' and phi' are exact in Eq. (26): their terms do not change; beta's first derivative gains the gap."""
    fc = load_flight_condition("FC1")
    X = _states(20)
    paper = truth_lie(X, Truth(fc), THETA_BETA_PHI)
    exact = truth_lie(X, Truth(fc, exact=True), THETA_BETA_PHI)
    for got, want in zip(exact, paper):
        assert np.allclose(got[:, [0, 2]], want[:, [0, 2]], rtol=1e-6, atol=1e-8)
    assert not np.allclose(exact[0][:, 1], paper[0][:, 1])
    trim = np.array([[0, 0, 0, fc.alpha0_rad, 0, 0, fc.theta0_rad]])
    f_exact, _ = exact_model(trim, Truth(fc, exact=True))
    f_paper, _ = paper_model(trim, parameters(fc))
    assert np.allclose(f_exact, f_paper, atol=1e-15)


def _hand_D(fc, x) -> np.ndarray:
    """D = L_g L_f c of (theta, beta, phi) at a wings-level state with no rates, from Eq. (26) by hand:
    theta' = q cos(phi) - r sin(phi); beta' = y_b beta + p (sin(a0) + da) - r cos(a0) + (g/V) cos(theta) sin(phi);
    phi' = p + tan(theta) (q sin(phi) + r cos(phi))."""
    d = fc.derivatives
    da = x[3] - fc.alpha0_rad
    l = np.array([d["l_da"] + d["l_alpha_da"] * da, d["l_dr"], 0.0])
    n = np.array([d["n_da"] + d["n_alpha_da"] * da, d["n_dr"], 0.0])
    theta = np.array([0.0, 0.0, d["mbar_de"]])
    beta = (math.sin(fc.alpha0_rad) + da) * l - math.cos(fc.alpha0_rad) * n + d["y_beta"] * np.array([d["y_da"], d["y_dr"], 0.0])
    phi = l + math.tan(x[6]) * n
    return np.array([theta, beta, phi])


@pytest.mark.parametrize("case", ["A1.3", "A2.2"])
def test_beta0_at_the_initial_trim_equals_the_hand_computation(case):
    result, simulation, truth = _fly(case, "paper", "duration_s=0.01")
    terms = certificate_terms(certificate_inputs(result, simulation), truth)
    x = np.array([result.column(n)[0] for n in ("p", "q", "r", "alpha", "beta", "phi", "theta")])
    design = simulation.controller.output_map.model.fc
    D_star, D = _hand_D(design, x), _hand_D(truth.fc, x)
    beta0 = (D - D_star) @ np.linalg.inv(D_star)
    assert np.allclose(terms["beta0"][0], beta0, rtol=1e-10, atol=1e-13)
    assert terms["beta0_norm"][0] == pytest.approx(np.linalg.svd(beta0, compute_uv=False)[0], rel=1e-12)
    assert 0.1 < terms["beta0_norm"][0] < 1.0  # FC1 against FC2: a certified pair (0.24 and 0.32 measured)


def test_on_the_nominal_plant_beta0_and_the_paper_etas_are_zero():
    result, simulation, truth = _fly("A1.2", "paper", "duration_s=2")
    terms = certificate_terms(certificate_inputs(result, simulation), truth)
    for name in ("beta0_norm", "eta1", "eta2"):
        assert np.all(terms[name] == 0.0), name


def test_the_decoupling_law_is_eq19_so_its_eta_law_vanishes():
    """u_19 rebuilt from the history (s*, a*, z*, Y_c as the law computes them) equals the decoupling law's u
    (Eq. 19, no limits on the paper plant), also off-nominal: eta_law = D (u - u_19) is zero to rounding."""
    result, simulation, truth = _fly("A1.3", "paper", "controller.law=decoupling", "duration_s=3")
    inputs = certificate_inputs(result, simulation)
    terms = certificate_terms(inputs, truth)
    assert np.allclose(terms["u19"], inputs.controls, rtol=1e-9, atol=1e-12)


def test_a_certified_off_nominal_run_stays_inside_its_bound_after_entry():
    """A1.3 (plant FC1, law FC2): gamma_0 about 0.24 < 1, the run ends ok and ||s|| never leaves the bound."""
    result, simulation, truth = _fly("A1.3")
    certified = certify(result, simulation, truth)
    m = certificate_metrics(certified.column("t"), certified.data[:, -3:])
    assert result.status == "ok" and 0.1 < m["gamma0_max"] < 1.0 and m["mu"] == pytest.approx(1 / (1 - m["gamma0_max"]))
    assert m["t_s_outside_bound"] == 0.0 and m["s_norm_max_dps"] <= m["s_bound_max_dps"] < math.inf


def test_a_run_past_gamma0_one_loses_tracking():
    """Half the aileron's roll power (l_da x 0.5) puts gamma_0 above 1 within the maneuver; the run loses track."""
    result, simulation, truth = _fly("A1.2", "paper", "plant.derivative_scale.l_da=0.5")
    columns = certificate_columns(certificate_inputs(result, simulation), truth)
    m = certificate_metrics(result.column("t"), columns)
    assert m["gamma0_max"] > 1.0 and m["mu"] == math.inf and m["s_bound_max_dps"] == math.inf
    assert result.status in ("tracking_lost", "diverged")


def test_the_jsbsim_truth_adds_the_exact_kinematics():
    """On the paper-matching aircraft the truth carries JSBSim's exact kinematics: nominal, beta0 is zero at trim
    but not along the roll; with plant.kinematics = "paper" it is the paper model's, zero throughout."""
    result, simulation, truth = _fly("A1.2", "jsbsim", "duration_s=2")
    assert truth.exact
    gamma = certificate_columns(certificate_inputs(result, simulation), truth)[:, 0]
    assert gamma[0] < 1e-6 and 0.01 < gamma.max() < 1.0
    result, simulation, truth = _fly("A1.2", "jsbsim", "duration_s=0.5", "plant.kinematics=paper")
    assert not truth.exact
    assert np.all(certificate_columns(certificate_inputs(result, simulation), truth)[:, 0] == 0.0)


def test_the_cli_writes_the_certificate_columns_and_metrics(tmp_path, capsys):
    """`jsb-npc run A1.3 --plant paper --set analysis.certificate=true`: the columns in deg/s, the metrics, read back."""
    import json

    from jsb_npc import load_run
    from jsb_npc.cli import main

    code = main(["run", "A1.3", "--plant", "paper", "--set", "analysis.certificate=true", "--set", "duration_s=2",
                 "--out", str(tmp_path), "--no-figure"])
    assert code == 0 and "certificate gamma_0 0.24" in capsys.readouterr().out
    folder = next(tmp_path.iterdir())
    header = (folder / "history.csv").read_text().splitlines()[0].split(",")
    assert header[-3:] == ["beta0_norm", "s_norm_dps", "s_bound_dps"]
    metrics = json.loads((folder / "metrics.json").read_text())["certificate"]
    assert 0.2 < metrics["gamma0_max"] < 0.3
    # every name in deg/s says so, as every other metric's (they were s_norm_max, s_bound_max beside "s_unit")
    assert set(metrics) == {"gamma0_max", "mu", "s_norm_max_dps", "s_bound_max_dps", "t_s_outside_bound"}
    back = load_run(folder)
    assert np.nanmax(back.column("s_norm")) * math.degrees(1) == pytest.approx(metrics["s_norm_max_dps"], rel=1e-12)


def test_an_earlier_versions_certificate_metrics_read_under_todays_names(tmp_path):
    """A run folder of an earlier version has the certificate's s_norm_max and s_bound_max (with "s_unit": "deg/s")
    in metrics.json: read back (a thinned history keeps the saved metrics), they are s_norm_max_dps and
    s_bound_max_dps, in the metrics, the summary line and an export's metadata."""
    import json

    from jsb_npc import load_run
    from jsb_npc.runs.export import export_run, read_export
    from jsb_npc.sim.build import run_scenario

    result = run_scenario(load_case("A1.3").for_plant("paper").with_overrides(["analysis.certificate=true",
                                                                                "duration_s=0.5"]))
    folder = result.save(tmp_path, figure=False, history_every=2)
    written = json.loads((folder / "metrics.json").read_text())
    new = written["certificate"]
    old = {"gamma0_max": new["gamma0_max"], "mu": new["mu"], "s_bound_max": new["s_bound_max_dps"],
           "s_norm_max": new["s_norm_max_dps"], "t_s_outside_bound": new["t_s_outside_bound"], "s_unit": "deg/s"}
    (folder / "metrics.json").write_text(json.dumps({**written, "certificate": old}))
    back = load_run(folder)
    assert back.metrics["certificate"] == new
    assert "certificate gamma_0" in back.summary_line()
    _, meta = read_export(export_run(back, "json", tmp_path / "x.json", "wide"))
    assert meta["metrics"]["certificate"] == new


def test_the_certificate_is_refused_where_the_truth_has_no_closed_form(capsys):
    from jsb_npc.cli import main

    assert main(["run", "A1.3", "--plant", "jsbsim-full", "--set", "analysis.certificate=true"]) == 2
    err = capsys.readouterr().err.strip()
    assert err == ("jsb-npc: error: analysis.certificate: applies to models 'paper', 'jsbsim' and 'jsbsim-aircraft' only "
                   "(model is 'jsbsim-full')")


@pytest.mark.slow
def test_every_certified_run_passes_and_a_study_summary_relates_the_two(tmp_path):
    """Sec. IV's claim on real runs: across aileron-power errors, every run with gamma0_max < 1 ends ok; the study
    summary counts the pass rates per verdict and how often they agree."""
    from jsb_npc.runs.metrics import metrics_row
    from jsb_npc.sim.build import run_scenario
    from jsb_npc.studies.spec import parse_study
    from jsb_npc.studies.summary import certificate_rates, write_summary

    rows = []
    for scale in (0.4, 0.6, 0.8, 1.0, 1.3, 1.8):
        result = run_scenario(load_case("A1.2").with_overrides(
            ["duration_s=3", "analysis.certificate=true", f"plant.derivative_scale.l_da={scale}"]))
        rows.append({"id": f"r{scale}", "grid_point": 0, **metrics_row(result), "pass": result.status == "ok"})
    import pandas as pd

    table = pd.DataFrame(rows)
    certified = table["certificate_gamma0_max"] < 1
    assert certified.any() and (~certified).any()
    assert table["pass"][certified].all()  # the sufficient condition holds on every certified run
    rates, (agreeing, runs) = certificate_rates(table)
    assert runs == 6 and agreeing == int((certified == table["pass"]).sum())
    assert rates["runs"].tolist() == [int(certified.sum()), int((~certified).sum())]
    study = parse_study({"name": "t", "base": "A1.2", "samples": 6, "seed": 1, "set": ["duration_s=3"],
                         "random": {"plant.derivative_scale.l_da": {"uniform": [0.4, 1.8]}}})
    text = write_summary(study, table, tmp_path, flown=6, wall_s=1.0, workers=1)["markdown"].read_text()
    assert "## Robustness certificate against the outcome" in text and f"in {agreeing} of 6 runs" in text


@pytest.mark.slow
def test_the_certificate_covers_any_law_on_the_aircraft_outputs():
    """INDI is not Eq. (19) either: its u - u_19 enters eta_1 like the predictive law's, and on A1.3 its ||s||
    stays inside the bound too."""
    result, simulation, truth = _fly("A1.3", "paper", "controller.law=indi", "duration_s=4")
    m = certificate_metrics(result.column("t"), certificate_columns(certificate_inputs(result, simulation), truth))
    assert result.status == "ok" and 0.1 < m["gamma0_max"] < 1.0 and m["t_s_outside_bound"] == 0.0


def test_a_study_rows_certificate_columns_name_their_unit_and_old_names_still_read(tmp_path):
    """A study's table held ||s|| and its bound in deg/s as certificate_s_norm_max and certificate_s_bound_max: no
    unit in the names (the history's are s_norm_dps, s_bound_dps). They are ..._dps now; a part stored under the old
    names reads under the new ones beside a new part, and a search objective of an old name is the new column."""
    from jsb_npc.runs.metrics import metrics_row
    from jsb_npc.studies.spec import parse_study
    from jsb_npc.studies.store import read_rows, write_part

    from jsb_npc.sim.build import run_scenario

    result = run_scenario(load_case("A1.3").for_plant("paper").with_overrides(["analysis.certificate=true",
                                                                                "duration_s=1"]))
    row = metrics_row(result)
    deg = math.degrees(1.0)
    assert row["certificate_s_norm_max_dps"] == pytest.approx(np.nanmax(result.column("s_norm")) * deg, rel=1e-12)
    assert row["certificate_s_bound_max_dps"] == pytest.approx(np.nanmax(result.column("s_bound")) * deg, rel=1e-12)
    unitless = {"certificate_gamma0_max", "certificate_mu", "certificate_t_s_outside_bound"}  # the last in s
    assert {k for k in row if k.startswith("certificate_")} - unitless == {"certificate_s_norm_max_dps",
                                                                           "certificate_s_bound_max_dps"}
    old = {"id": "old", "status": "ok", "certificate_s_norm_max": 1.5, "certificate_s_bound_max": 2.5}
    write_part(tmp_path, [old])
    write_part(tmp_path, [{"id": "new", "status": "ok", "certificate_s_norm_max_dps": row["certificate_s_norm_max_dps"],
                           "certificate_s_bound_max_dps": row["certificate_s_bound_max_dps"]}])
    table = read_rows(tmp_path).set_index("id")
    assert not {"certificate_s_norm_max", "certificate_s_bound_max"} & set(table.columns)
    assert table.loc["old", "certificate_s_norm_max_dps"] == 1.5 and table.loc["old", "certificate_s_bound_max_dps"] == 2.5
    assert table.loc["new", "certificate_s_norm_max_dps"] == row["certificate_s_norm_max_dps"]
    study = parse_study({"name": "c", "base": "A1.3", "plant": "paper", "samples": 0, "seed": 1,
                         "set": ["duration_s=1", "analysis.certificate=true"],
                         "random": {"plant.derivative_scale.l_da": {"uniform": [0.8, 1.2]}},
                         "search": {"objective": "certificate_s_norm_max", "budget": 10}})
    assert study.search.objective == "certificate_s_norm_max_dps"
