"""The worst-case search of a study ([search]: scipy's differential evolution over the random keys' bounds, a
generation a Dask map, every evaluation a stored row): the maths on known objectives, the worst against Monte
Carlo's of the same budget on the paper plant, the rows, resuming by replay, reproducibility, the one-line errors."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

import jsb_npc.studies.engine as engine
import jsb_npc.studies.search_run as search_module
import jsb_npc.studies.tasks as tasks
from jsb_npc import load_scenario, load_study, run_scenario
from jsb_npc.runs.metrics import metrics_row
from jsb_npc.studies.search import badness, population_and_generations
from jsb_npc.studies.search_run import _evolve
from jsb_npc.studies.spec import StudyError, parse_study
from jsb_npc.studies.store import read_rows

# the paper plant (about 10 ms a run of 1 s); the sideslip error, over its bound the largest, grows monotonically as
# the rudder's yaw damping n_dr falls over this range (measured on 15 points, no departure), and at the lowest n_dr
# grows with the aileron's power l_da: the worst case is the corner (0.3, 1.0), severity 1.973 (measured on a 5 x 5
# grid)
DAMPING = (0.3, 1.0)
AILERON = (0.6, 1.0)


def _study(**extra):
    raw = {"name": "w", "base": "A1.2", "plant": "paper", "seed": 3, "set": ["duration_s=1"],
           "random": {"plant.derivative_scale.n_dr": {"uniform": list(DAMPING)},
                      "plant.derivative_scale.l_da": {"uniform": list(AILERON)}},
           "pass": {"e_max_deg": [1.0, 1.0, 2.0]}, "search": {"budget": 40}}
    raw.update(extra)
    return raw


@pytest.fixture
def flown(monkeypatch):
    """The scenarios flown (by the in-process worker and by the client)."""
    calls = []
    real = tasks.fly_one
    monkeypatch.setattr(tasks, "fly_one", lambda scenario: calls.append(scenario) or real(scenario))
    return calls


@pytest.mark.parametrize("budget, keys, expected", [(40, 2, (8, 5)), (10, 1, (5, 2)), (12, 1, (6, 2)),
                                                    (47, 2, (9, 5)), (200, 6, (40, 5)), (1000, 6, (62, 16)),
                                                    (100_000, 3, (30, 3333))])
def test_the_budget_maps_to_a_population_and_generations(budget, keys, expected):
    population, generations = population_and_generations(budget, keys)
    assert (population, generations) == expected
    assert population >= 5 and generations >= 2 and population * generations <= budget
    assert budget - population * generations < generations  # what is left unflown


def _analytic(objective, budget, bounds):
    """_evolve on an objective of DE's vector (no runs): (the vectors asked in order, by generation, the result)."""
    study = parse_study(_study(search={"budget": budget},
                               random={f"plant.derivative_scale.{k}": {"uniform": list(b)}
                                       for k, b in zip(("n_dr", "l_da"), bounds)}))
    generations = []

    def ask(xs):
        generations.append(np.array(xs))
        return [objective(x) for x in xs]

    return study.search, generations, _evolve(study.search, ask)


def test_the_search_finds_the_worst_corner_of_a_monotone_objective_and_an_interior_peak():
    # worst at the corner (low, high) of the box: x0 falling, x1 rising, smooth; reached exactly (the projection)
    search, asked, result = _analytic(lambda x: (1.0 - x[0]) ** 2 + 0.5 * x[1], 200, [DAMPING, AILERON])
    assert len(asked) == search.generations and all(len(g) == search.population for g in asked)
    assert result.nfev == search.evaluations <= 200
    best = np.concatenate(asked)[np.argmax([(1.0 - x[0]) ** 2 + 0.5 * x[1] for x in np.concatenate(asked)])]
    np.testing.assert_array_equal(best, [DAMPING[0], AILERON[1]])
    # an interior peak at (0.55, 0.8): the worst found within 0.02 of it
    peak = np.array([0.55, 0.8])
    search, asked, result = _analytic(lambda x: -float(np.sum(((x - peak) / 0.2) ** 2)), 400, [DAMPING, AILERON])
    np.testing.assert_allclose(result.x, peak, atol=0.02)
    # every vector within the bounds
    everything = np.concatenate(asked)
    assert (everything[:, 0] >= DAMPING[0]).all() and (everything[:, 0] <= DAMPING[1]).all()


def test_a_choice_key_is_searched_as_an_index():
    study = parse_study(_study(random={"plant.derivative_scale.n_dr": {"uniform": list(DAMPING)},
                                       "controller.q0": {"choice": [1.0, 100.0, 10.0]}}))
    asked = []

    def ask(xs):
        asked.extend(xs)
        return [(1.0 - x[0]) + (x[1] == 2) for x in xs]  # worst: the third value

    result = _evolve(study.search, ask)
    assert {x[1] for x in asked} == {0.0, 1.0, 2.0} and result.x[1] == 2.0
    assert study.search.values(result.x)["controller.q0"] == 10.0


@pytest.mark.slow
def test_the_search_beats_monte_carlo_of_the_same_budget_and_stores_its_rows(tmp_path, in_process_cluster, flown):
    """The paper plant, 40 Monte Carlo samples and a search of budget 40 (8 members x 5 generations) at each of two
    grid points: the search's worst is at least Monte Carlo's, near the corner of the low bounds; every evaluation
    is a row with origin and generation; the summary puts the two side by side with their folders kept."""
    study = parse_study(_study(samples=40, grid={"controller.scheduled": [False, True]}))
    outcome = engine.run_study(study, tmp_path, verbose=False)
    search, compared = outcome.search, search_module.comparison(study, outcome.search, outcome.table)
    # a vector projected onto a bound met again is taken from the rows, not flown again
    distinct = len(search.ids)
    assert search.flown == distinct and search.replayed == 80 - distinct and all(search.finished.values())
    assert len(flown) == 80 + distinct + 4  # Monte Carlo, search, the four kept worst runs flown for their histories
    assert (compared["search_runs"] == 40).all() and (compared["mc_runs"] == 40).all()
    for evaluations in search.evaluations.values():  # 8 a generation, 5 generations, in DE's order
        assert [g for g, _, _ in evaluations] == [g for g in range(5) for _ in range(8)]
        assert [s for _, s, _ in evaluations] == list(range(40))
    assert (compared["search_worst"] >= compared["mc_worst"]).all()
    table = load_study(outcome.folder)
    assert table["origin"].value_counts().to_dict() == {"monte-carlo": 80, "search": distinct}
    rows = table[table["origin"] == "search"]
    assert rows["generation"].dtype == "Int64" and table.loc[table["origin"] == "monte-carlo", "generation"].isna().all()
    stored = {(g, s, i) for g, s, i in search.evaluations[0]}
    assert {(r["generation"], r["sample"], r["id"]) for r in rows[rows["grid_point"] == 0].to_dict("records")} <= stored
    worst = rows.loc[rows["id"] == compared["search_id"].iloc[0]].iloc[0]
    assert worst["plant.derivative_scale.n_dr"] == DAMPING[0] and worst["plant.derivative_scale.l_da"] > 0.9
    corner = search_module._Resolver(study).item(0, 0, np.array([DAMPING[0], AILERON[1]]))
    corner_value = badness(metrics_row(tasks.fly_one(corner["scenario"])), study)
    assert badness(worst, study) == compared["search_worst"].iloc[0] >= 0.95 * corner_value
    assert corner_value >= compared["mc_all_worst"].max()
    for run_id in list(compared["search_id"]) + list(compared["mc_id"]):
        assert (outcome.folder / "worst" / run_id / "metrics.json").is_file()
    # the kept folder's scenario flies the stored row again, bit for bit
    again = metrics_row(run_scenario(load_scenario(outcome.folder / "worst" / worst["id"] / "scenario.toml")))
    assert all(worst[k] == v or (pd.isna(worst[k]) and pd.isna(v)) for k, v in again.items() if k != "wall_s")
    text = (outcome.folder / "summary.md").read_text()
    assert "## Worst-case search" in text and "a population of 8 over 5 generations = 40 runs" in text
    assert f"`{compared['search_id'].iloc[0]}` (folder kept)" in text
    assert "Passed: " in text and "of 80 " in text  # the statistics count the Monte Carlo runs only


def _interrupt_after(monkeypatch, batches: int) -> None:
    """Make the client stop (as a kill would) after storing `batches` search batches."""
    real, stored = search_module._store, []

    def store(*args, **kwargs):
        if len(stored) == batches:
            raise KeyboardInterrupt
        stored.append(1)
        return real(*args, **kwargs)

    monkeypatch.setattr(search_module, "_store", store)
    return real


@pytest.mark.slow
def test_a_resumed_search_replays_its_stored_runs_and_ends_with_the_same_rows(tmp_path, monkeypatch,
                                                                              in_process_cluster, flown):
    study = parse_study(_study(batch=4))  # 8 members a generation: 2 batches
    real = _interrupt_after(monkeypatch, 5)  # in the third generation
    with pytest.raises(KeyboardInterrupt):
        engine.run_study(study, tmp_path / "a", verbose=False, summary=False)
    monkeypatch.setattr(search_module, "_store", real)
    stored = load_study(tmp_path / "a" / "w")
    assert 16 <= len(stored) <= 20 and set(stored["generation"]) == {0, 1, 2}  # 5 batches of at most 4 runs
    flown.clear()
    again = engine.run_study(study, tmp_path / "a", verbose=False, summary=False)
    distinct = len(again.search.ids)
    assert again.search.flown == distinct - len(stored) and again.search.replayed == 40 - again.search.flown
    assert len(flown) == again.search.flown + 1  # the missing evaluations, and the worst once more for its folder
    fresh = engine.run_study(study, tmp_path / "b", verbose=False, summary=False)  # the same seed, uninterrupted
    a, b = (load_study(tmp_path / d / "w").sort_values("id").reset_index(drop=True) for d in ("a", "b"))
    columns = [c for c in a if c != "wall_s"]
    pd.testing.assert_frame_equal(a[columns], b[columns])  # bit for bit
    assert fresh.search.evaluations == again.search.evaluations
    # a complete rerun flies nothing and starts no cluster
    monkeypatch.setattr(engine, "local_cluster", None)
    flown.clear()
    assert engine.run_study(study, tmp_path / "a", verbose=False, summary=False).search.replayed == 40 and not flown


@pytest.mark.slow
def test_a_search_run_is_flown_again_from_the_study_folder_by_its_id(tmp_path, in_process_cluster, capsys):
    """A search's runs are not in runs-plan.parquet: `load_study(DIR).scenario(id)` and `jsb-npc run --study DIR
    --id ID` find them in the stored rows (grid point, seed, searched values), the same scenario the worker flew."""
    import tomllib

    from jsb_npc.cli import main
    from jsb_npc.scenario.schema import parse_scenario
    from jsb_npc.studies.plan import run_id

    study = parse_study(_study(search={"budget": 10}, grid={"controller.scheduled": [False, True]},
                               random={"plant.derivative_scale.n_dr": {"uniform": list(DAMPING)},
                                       "controller.q0": {"choice": [1.0, 100.0]}}))
    outcome = engine.run_study(study, tmp_path, verbose=False, summary=False)
    table = load_study(outcome.folder)
    assert set(table["origin"]) == {"search"} and len(table) == len(outcome.search.ids)
    row = table.sort_values("id").iloc[-1]
    scenario = table.scenario(row["id"])
    again = metrics_row(run_scenario(scenario))
    assert all(row[k] == v or (pd.isna(row[k]) and pd.isna(v)) for k, v in again.items() if k != "wall_s")
    assert main(["run", "--study", str(outcome.folder), "--id", row["id"], "--print-scenario"]) == 0
    printed = parse_scenario(tomllib.loads(capsys.readouterr().out))
    assert run_id(printed.to_dict()) == row["id"] == run_id(scenario.to_dict())
    with pytest.raises(Exception, match="no run of study 'w'.*search's the id column") as caught:
        table.scenario("0123456789abcdef")
    assert "\n" not in str(caught.value)


def test_another_seed_is_another_search():
    def sequence(seed):
        study = parse_study(_study(search={"budget": 20, "seed": seed}))
        asked = []
        _evolve(study.search, lambda xs: asked.extend(xs) or [float(x[0]) for x in xs])
        return np.array(asked)

    np.testing.assert_array_equal(sequence(1), sequence(1))
    assert not np.array_equal(sequence(1), sequence(2))


@pytest.mark.parametrize("change, message", [
    ({"search": {"budget": 40, "bogus": 1}}, "unknown key 'search.bogus'; allowed here: method, objective, maximize, budget, seed"),
    ({"search": {"method": "nelder-mead"}}, "search.method: 'nelder-mead' is not allowed; allowed: differential-evolution"),
    ({"search": {"budget": 9}}, "search.budget: expected a whole number 10..1000000, got 9"),
    ({"search": {"budget": 40.5}}, "search.budget: expected a whole number"),
    ({"search": {"seed": -1}}, "search.seed: expected a whole number"),
    ({"search": {"objective": "e_max_psi_deg"}}, "search.objective: 'e_max_psi_deg' is not a metric; allowed: severity, "
                                                 "e_max_theta_deg"),
    ({"search": {"objective": "wall_s"}}, "search.objective: 'wall_s' is not a metric"),
    ({"search": {"maximize": "yes", "objective": "nz_max_g"}}, "search.maximize: expected true or false"),
    ({"search": {"maximize": False}}, "search.maximize: the default objective severity is always maximised"),
    ({"search": 3}, "search: expected a table"),
    ({"random": {"plant.derivative_scale.n_dr": {"normal": [1.0, 0.1]},
                 "plant.derivative_scale.l_da": {"uniform": [0.9, 1.0]}}},
     "search: random key 'plant.derivative_scale.n_dr' is normal, which has no bounds to search within"),
    ({"random": {}}, "search: the study has no [random] keys to search over"),
    ({"random": {"plant.derivative_scale.n_dr": {"uniform": [1.0, 1.0]}}}, "search: no random key has a range"),
    ({"random": {"plant.derivative_scale.n_dr": {"uniform": [-1.0, 1.0]}}},
     "search run (plant.derivative_scale.n_dr=-1.0, seed=", ),
    ({"grid": {"origin": {"a": {}, "b": {}}}}, "grid.'origin': a column of the results table"),
    ({"grid": {"generation": {"a": {}}}}, "grid.'generation': a column of the results table"),
    ({"samples": 10, "grid": {"controller.q0": [float(v) for v in range(20_000)]}, "search": {"budget": 50}},
     "20,000 grid points x (10 samples + a search budget of 50) = 1,200,000 runs; allowed at most 1,000,000"),
])
def test_a_bad_search_is_refused_in_one_line_naming_the_key(change, message):
    with pytest.raises(StudyError) as caught:
        parse_study(_study(**change))
    assert message in str(caught.value) and "\n" not in str(caught.value)


def test_a_search_makes_monte_carlo_optional_and_a_metric_objective_has_its_sign():
    study = parse_study(_study())
    assert study.samples == 0 and study.runs == () and study.search.evaluations == 40
    assert parse_study(_study(samples=3)).samples == 3
    # the budget: as given, else the Monte Carlo samples' (the same budget), else 100
    assert parse_study(_study(samples=30, search={})).search.budget == 30
    assert parse_study(_study(samples=3, search={})).search.budget == 100
    with pytest.raises(StudyError, match="samples: expected a whole number 1.."):
        parse_study({k: v for k, v in _study(samples=0).items() if k != "search"})
    low = parse_study(_study(search={"objective": "qbar_min_psf", "maximize": False}))
    assert badness({"status": "ok", "qbar_min_psf": 200.0}, low) == -200.0
    assert badness({"status": "departed", "qbar_min_psf": 200.0}, low) == pytest.approx(1e6 - 200.0)
    assert badness({"status": "ok", "qbar_min_psf": float("nan")}, low) == -1e6
    assert badness({"status": "ok", "e_max_theta_deg": 0.5, "e_max_beta_deg": 2.0, "e_max_phi_deg": 1.0}, study) == 2.0
    # the summary prints a failed run's value without the penalty, marked, and a minimised metric with its sign
    assert search_module._shown(study.search, 1e6 + 2.07) == "2.07 (not ok)"
    assert search_module._shown(low.search, -200.0) == "200"


def test_the_shipped_worst_case_study_is_a_search_of_the_monte_carlo_budget():
    from jsb_npc.studies.spec import load_study_file

    study = load_study_file("worst-case")
    search = study.search
    assert (search.population, search.generations, search.evaluations) == (10, 5, 50) == (10, 5, study.samples)
    assert search.kinds == ("uniform",) * 6 + ("choice",) * 3 and search.objective == "severity"


@pytest.mark.slow
def test_the_cli_refuses_a_search_over_a_normal_key_in_one_line_writing_nothing(tmp_path):
    import subprocess
    import sys

    (tmp_path / "s.toml").write_text('name = "s"\nbase = "A1.2"\nplant = "paper"\nsamples = 10\n[random]\n'
                                     '"plant.derivative_scale.l_beta" = { normal = [1.0, 0.1] }\n[search]\nbudget = 10\n')
    done = subprocess.run([sys.executable, "-m", "jsb_npc", "study", "s.toml", "--out", "out"], cwd=tmp_path,
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 2 and done.stdout == "" and len(done.stderr.splitlines()) == 1
    assert "search: random key 'plant.derivative_scale.l_beta' is normal" in done.stderr
    assert not (tmp_path / "out").exists()


def test_the_line_says_when_monte_carlo_had_fewer_runs_than_the_search():
    """12 Monte Carlo samples beside a search of 20 runs: the comparison is not of the same budget, and the line
    says so instead of claiming it."""
    import types

    search = types.SimpleNamespace(population=4, generations=5, evaluations=20, budget=20, objective="severity",
                                   maximize=True)
    frame = pd.DataFrame({"search_worst": [1.76], "search_failed": [0], "mc_worst": [1.7], "mc_failed": [0],
                          "mc_runs": [12]})
    outcome = types.SimpleNamespace(search=search, flown=20, replayed=0, lost=0, compared=frame)
    line = search_module._sentence(outcome)
    assert "Monte Carlo of 12 runs only (the search's 20)" in line and "same budget" not in line
    outcome.compared = frame.assign(mc_runs=[20])
    assert "Monte Carlo of the same budget: 1.7" in search_module._sentence(outcome)


def test_a_run_met_by_monte_carlo_and_the_search_is_flown_once_and_stays_monte_carlos(tmp_path, in_process_cluster):
    """Two choices and a seed grid: the search can only meet the Monte Carlo runs again. It answers them from their
    stored rows; it flew them again, and its part (named by the same ids) replaced theirs, so the folder read the
    two planned runs as search rows and Monte Carlo as empty."""
    study = parse_study({"name": "d", "base": "A1.2", "plant": "paper", "samples": 1, "set": ["duration_s=0.3"],
                         "grid": {"seed": [11, 12]}, "random": {"plant.derivative_scale.l_da": {"choice": [0.9, 1.1]}},
                         "search": {"budget": 10}})
    outcome = engine.run_study(study, tmp_path, verbose=False, summary=False)
    table = load_study(outcome.folder)
    assert table["origin"].value_counts().to_dict().get("monte-carlo") == 2
    assert set(table.loc[table["origin"] == "monte-carlo", "id"]) == set(study.ids)
    assert len(set(table["id"])) == len(table)  # one row per run
    assert outcome.search.flown + 2 == len(table)  # the search flew only what Monte Carlo had not


@pytest.mark.parametrize("objective", ["certificate_gamma0_max", "certificate_mu"])
def test_a_certificate_objective_needs_the_certificate(objective):
    with pytest.raises(StudyError, match=f"search.objective: {objective} is computed only where "
                                         r"analysis.certificate = true"):
        parse_study(_study(search={"budget": 10, "objective": objective}))
    parse_study(_study(search={"budget": 10, "objective": objective}, set=["duration_s=1", "analysis.certificate=true"]))


def test_an_objective_no_run_computes_reads_not_computed():
    from jsb_npc.studies.search import PENALTY

    search = parse_study(_study(search={"budget": 10, "objective": "surface_max_aileron_deg"})).search
    assert search_module._shown(search, -PENALTY) == "not computed"  # badness of an ok run whose metric is NaN
    assert search_module._shown(search, 2.5) == "2.5" and search_module._shown(search, PENALTY + 2.5) == "2.5 (not ok)"


@pytest.mark.slow
def test_an_edited_search_flown_into_its_folder_again_reads_as_the_new_one(tmp_path, in_process_cluster):
    """load_study gives the search rows of the study's last search (search-runs.parquet), not those of an earlier
    version flown into the same folder (it gave both: the old search's worst among them); none once [search] is
    gone from the file."""
    raw = _study(search={"budget": 10, "seed": 9}, samples=2)
    folder = engine.run_study(parse_study(raw), tmp_path / "a", verbose=False, summary=False).folder
    raw["search"] = {"budget": 10, "seed": 10}
    edited = parse_study(raw)
    assert engine.run_study(edited, tmp_path / "a", verbose=False, summary=False).folder == folder
    fresh = engine.run_study(edited, tmp_path / "b", verbose=False, summary=False).folder
    columns = ["id", "grid_point", "generation", "sample", "origin"]
    mine, theirs = (load_study(f)[columns].sort_values("id").reset_index(drop=True) for f in (folder, fresh))
    pd.testing.assert_frame_equal(mine, theirs)
    assert len(read_rows(folder)) > len(mine)  # the old search's rows are still on disk
    del raw["search"]
    engine.run_study(parse_study(raw), tmp_path / "a", verbose=False, summary=False)
    assert set(load_study(folder)["origin"]) == {"monte-carlo"}


def test_a_search_only_study_ends_with_a_line_that_counts_no_monte_carlo(tmp_path, in_process_cluster, capsys):
    """With [search] and no samples the search is the study: the last line said '0 of 0 runs (none stored); 0
    passed; 0 flown' after the search had flown its runs."""
    engine.run_study(parse_study(_study(search={"budget": 10}, set=["duration_s=0.3"])), tmp_path, verbose=True)
    lines = capsys.readouterr().out.strip().splitlines()
    assert lines[-2].startswith("study w: search: 1 x 5 x 2 = 10 runs of budget 10 per grid point; 10 flown")
    assert lines[-1].startswith("study w: no Monte Carlo runs, the search is the study;")
