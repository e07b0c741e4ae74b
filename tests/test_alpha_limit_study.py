"""The shipped study alpha-limit (peak alpha against tracking over the zero-dynamics weight on A1.2), the study key
`pareto` and the summary's trade-off section with its Pareto front."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from jsb_npc import load_case
from jsb_npc.runs.metrics import metrics_row
from jsb_npc.sim.build import run_scenario
from jsb_npc.studies.spec import StudyError, load_study_file, parse_study
from jsb_npc.studies.summary import metric_values, pareto_front, write_summary


def test_the_front_is_the_runs_no_other_ok_run_dominates():
    x = np.array([1.0, 2.0, 3.0, 4.0, 0.5, 2.0, np.nan])
    y = np.array([5.0, 3.0, 4.0, 1.0, 6.0, 3.0, 0.0])
    ok = np.array([True, True, True, True, False, True, True])
    assert pareto_front(x, y, ok).tolist() == [True, True, False, True, False, True, False]  # ties both stay


@pytest.mark.parametrize("seed", range(5))
def test_the_front_by_its_definition_on_random_points(seed):
    rng = np.random.default_rng(seed)
    x, y, ok = rng.uniform(size=40), rng.uniform(size=40), rng.uniform(size=40) < 0.8
    front = pareto_front(x, y, ok)
    assert front.any() and not (front & ~ok).any()
    for i in np.flatnonzero(ok):
        beaten = ok & (x <= x[i]) & (y <= y[i]) & ((x < x[i]) | (y < y[i]))
        assert front[i] == (not beaten.any())
    on = np.flatnonzero(front)  # along the front, less of one is more of the other
    order = on[np.argsort(x[on])]
    assert np.all(np.diff(y[order]) <= 0)


def test_the_shipped_study_varies_the_weight_on_alpha():
    study = load_study_file("alpha-limit")
    assert study.pareto == ("e_max_deg", "alpha_max_deg") and study.base.plant.model == "paper"
    weights = [run.scenario["controller"].get("zero_dynamics", {}).get("q", [0.0])[0] for run in study.runs]
    assert weights == sorted(weights) and weights[0] == 0.0 and len(set(weights)) == len(weights) >= 5
    assert all(run.scenario["controller"].get("zero_dynamics", {"states": ["alpha"]})["states"] == ["alpha"]
               for run in study.runs)


@pytest.mark.parametrize("pareto", [["e_max_deg"], ["e_max_deg", "e_max_deg"], ["e_max_deg", "nonsense"], "alpha"])
def test_a_bad_pareto_pair_is_one_line(pareto):
    with pytest.raises(StudyError, match="pareto: expected two different metrics"):
        parse_study({"name": "t", "base": "A1.2", "pareto": pareto})


@pytest.mark.slow
def test_the_summary_draws_peak_alpha_against_the_errors(tmp_path):
    """Real runs (2 s of A1.2): a larger weight lowers peak alpha and raises the largest error, so every run that
    ended ok is on the front; the section lists them in the order of the error."""
    study = parse_study({"name": "t", "base": "A1.2", "set": ["duration_s=2"], "pareto": ["e_max_deg", "alpha_max_deg"],
                         "grid": {"controller.zero_dynamics.q": [0.0, 3000.0, 20000.0]}})
    rows = []
    for run in study.runs:
        from jsb_npc.scenario.schema import parse_scenario

        result = run_scenario(parse_scenario(run.scenario))
        rows.append({"id": run.id, "grid_point": run.grid_point, "sample": 0, **run.parameters, **metrics_row(result),
                     "pass": study.passes(metrics_row(result))})
    table = pd.DataFrame(rows)
    errors, alpha = metric_values(study, table, "e_max_deg"), metric_values(study, table, "alpha_max_deg")
    assert np.all(np.diff(alpha) < 0) and np.all(np.diff(errors) > 0)
    assert alpha.iloc[0] == pytest.approx(np.degrees(np.max(np.abs(run_scenario(
        load_case("A1.2").with_overrides(["duration_s=2"])).column("alpha")))), abs=1e-12)
    text = write_summary(study, table, tmp_path, flown=3, wall_s=1.0, workers=1)["markdown"].read_text()
    section = text[text.index("## Trade-off: alpha_max_deg against e_max_deg"):]
    rows_shown = [line for line in section.splitlines() if line.startswith("| q = ")]
    assert [r.split(" | ")[0] for r in rows_shown] == ["| q = 0", "| q = 3000", "| q = 2e+04"]
    assert all(r.endswith("| yes |") for r, s in zip(rows_shown, table["status"]) if s == "ok")
    assert (tmp_path / "figures" / "pareto.png").is_file()
