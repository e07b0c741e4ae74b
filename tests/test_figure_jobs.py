"""Independent figures drawn at once in forked processes (report.figure_jobs): the same results in the same order,
and a study summary's figures byte for byte those drawn one after the other."""

from __future__ import annotations

import hashlib
import math
import multiprocessing
import os
import threading

import numpy as np
import pandas as pd
import pytest

from jsb_npc.report import figure_jobs
from jsb_npc.studies import summary
from jsb_npc.studies.spec import parse_study

FORK = "fork" in multiprocessing.get_all_start_methods() and (os.cpu_count() or 1) > 1


def test_each_jobs_result_comes_back_in_order_a_single_job_here():
    here = os.getpid()
    results = figure_jobs.draw_all([lambda: ("a", os.getpid()), lambda: None, lambda: ("c", os.getpid())])
    assert [r[0] if r else r for r in results] == ["a", None, "c"]
    assert (results[0][1] != here) == FORK and (results[2][1] != here) == FORK
    assert figure_jobs.draw_all([lambda: os.getpid()]) == [here]
    assert figure_jobs.draw_all([]) == []
    assert figure_jobs._JOBS == ()  # nothing held after


def test_two_threads_drawing_at_once_each_get_their_own_results():
    out = {}

    def draw(name: str) -> None:
        out[name] = figure_jobs.draw_all([lambda: name, lambda: name.lower()])

    threads = [threading.Thread(target=draw, args=(name,)) for name in ("A", "B")]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join(60)
    assert out == {"A": ["A", "a"], "B": ["B", "b"]}


def _rows(study) -> list[dict]:
    rng = np.random.default_rng(5)
    return [{"id": r.id, "grid_point": r.grid_point, "sample": r.sample, "seed": r.seed, **r.parameters,
             "status": "ok" if i else "diverged", "detail": "", "wall_s": 0.1, "code": "x",
             **{f"e_max_{o}_deg": float(rng.lognormal(-3, 1)) for o in ("theta", "beta", "phi")},
             **{f"e_rms_{o}_deg": float(rng.uniform(0.01, 0.1)) for o in ("theta", "beta", "phi")},
             "pass": bool(i % 3)}
            for i, r in enumerate(study.runs)]


def _figures(folder) -> dict[str, str]:
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted((folder / "figures").iterdir())}


@pytest.mark.slow
def test_a_summarys_figures_drawn_at_once_equal_those_drawn_one_after_the_other(tmp_path, monkeypatch):
    study = parse_study({"name": "f", "base": "A1.2", "samples": 12, "seed": 2, "set": ["duration_s=0.3"],
                         "grid": {"controller.scheduled": [False, True]},
                         "random": {"plant.derivative_scale.l_beta": {"uniform": [0.5, 1.5]}},
                         "pass": {"e_max_deg": [0.1, 0.1, 0.1]}, "pareto": ["e_max_theta_deg", "e_rms_phi_deg"]})
    table = pd.DataFrame(_rows(study))
    at_once = summary.write_summary(study, table, tmp_path / "a", wall_s=1.0, workers=2, flown=len(table))
    monkeypatch.setattr(summary, "draw_all", lambda jobs: [job() for job in jobs])
    one_by_one = summary.write_summary(study, table, tmp_path / "b", wall_s=1.0, workers=2, flown=len(table))
    drawn = _figures(tmp_path / "a")
    assert sorted(drawn) == ["e_max_vs_parameters.png", "ecdf_e_max.png", "pareto.png", "pass_rate.png"]
    assert drawn == _figures(tmp_path / "b")
    assert at_once["markdown"].read_text() == one_by_one["markdown"].read_text()
    assert all(f"figures/{name}" in at_once["markdown"].read_text() for name in drawn)


def test_a_figure_that_draws_nothing_leaves_no_image_in_the_summary(tmp_path):
    study = parse_study({"name": "n", "base": "A1.2", "samples": 3, "seed": 2, "set": ["duration_s=0.3"],
                         "random": {"plant.derivative_scale.l_beta": {"uniform": [0.5, 1.5]}},
                         "pareto": ["e_max_theta_deg", "e_rms_phi_deg"]})
    rows = _rows(study)
    for row in rows:  # no finite metric: the Pareto figure draws nothing, and the ECDF section says why it is not there
        row.update({k: math.nan for k in row if k.startswith(("e_max_", "e_rms_"))}, status="error")
    text = summary.write_summary(study, pd.DataFrame(rows), tmp_path, wall_s=1.0, workers=1, flown=3)["markdown"].read_text()
    assert "## Trade-off: e_rms_phi_deg against e_max_theta_deg" in text
    assert "figures/" not in text and "## Figures\n\nNone:" in text
