"""Studies at scale (issue 21): the plan in bulk (draws bit for bit numpy's, ids the resolved scenarios' hashes,
each grid point validated in one line naming it and the key), one plan table instead of a file per run, parts
merged, and a study's run flown again from its folder (`run --study DIR --id ID`) bit for bit."""

from __future__ import annotations

import zlib

import numpy as np
import pandas as pd
import pytest

import jsb_npc.studies.engine as engine
from jsb_npc import load_scenario, load_study
from jsb_npc.studies.draws import draw_column, run_seeds
from jsb_npc.studies.plan import run_id
from jsb_npc.studies.spec import StudyError, _draw, _seed_of, parse_study
from jsb_npc.studies.store import PLAN_FILE, RUNS_DIR, compact_parts, read_plan, read_rows, write_part

SHORT = ["duration_s=0.2"]


@pytest.mark.parametrize("kind, params", [("normal", (1.0, 0.1)), ("uniform", (0.8, 1.2)), ("uniform", (-3.0, 1e9)),
                                          ("choice", (1, 2.5, "a", [1, 2]))])
def test_bulk_draws_are_numpys_bit_for_bit(kind, params):
    samples = np.arange(500)
    for seed in (0, 1, 2**31 - 1):
        word = zlib.crc32(b"plant.derivative_scale.l_beta")
        got = draw_column(seed, samples, word, kind, params)
        want = [_draw(kind, params, np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(int(j), word))))
                for j in samples]
        assert ([params[int(i)] for i in got] if kind == "choice" else got.tolist()) == want
        assert run_seeds(seed, samples, 2**31 - 1).tolist() == [_seed_of(seed, int(j)) for j in samples]


@pytest.mark.parametrize("raw", [
    {"grid": {"controller.scheduled": [False, True],
              "gains": {"low": {"controller.k1": 9.0}, "high": {"controller.k1": [10.0, 11.0, 12.0]}}},
     "random": {"plant.derivative_scale.l_beta": {"normal": [1.0, 0.1]}, "controller.q0": {"choice": [1.0, 10, 100.0]},
                "plant.derivative_scale.n_dr": {"uniform": [0.8, 1.2]}}},
    {"plant": "jsbsim", "grid": {"seed": [0, 5]},
     "random": {"sensors.p.delay_periods": {"choice": [0, 1, 2]}, "plant.turbulence.severity": {"choice": ["light", "none"]},
                "controller.r0": {"uniform": [0.5, 2.0]}}},
    {"plant": "jsbsim-full", "grid": {"plant.cg_offset_in.aft": [0.0, 6.0]},
     "random": {"plant.mass_scale": {"uniform": [0.8, 1.2]}, "plant.derivative_scale.l_p": {"normal": [1.0, 0.0]}}},
    {"random": {"plant.derivative_scale.l_beta": {"uniform": [1.0, 1.0]},  # one value: the default, left out
                "controller.q0": {"uniform": [1.0, 1.5]}}},
])
def test_the_plans_ids_are_the_hashes_of_the_resolved_scenarios(raw):
    study = parse_study({"name": "t", "base": "A1.2", "samples": 6, "seed": 3, "set": SHORT, **raw})
    runs = study.runs  # each resolved for real
    assert study.ids == [run_id(r.scenario) for r in runs] and len(set(study.ids)) == len(runs)
    assert study.plan.resolved < len(runs) + 2 * study.grid_points * 6  # most ids from the template
    for r in runs[::5]:
        assert study.scenario(r.id).to_dict() == r.scenario


def test_a_template_never_guesses_a_value_that_could_change_the_text():
    """A short literal (1.0, a default a scenario leaves out) is resolved for real."""
    study = parse_study({"name": "t", "base": "A1.2", "samples": 40, "seed": 1, "set": SHORT,
                         "random": {"plant.derivative_scale.l_beta": {"choice": [1.0, 1.25]},
                                    "plant.derivative_scale.n_dr": {"normal": [1.0, 1e-300]}}})
    assert study.ids == [run_id(r.scenario) for r in study.runs]


@pytest.mark.parametrize("grid, random, key, words", [
    ({"plant.speed_offset_pct": [0.0, 10.0]}, {"plant.derivative_scale.n_dr": {"uniform": [0.8, 1.2]}},
     "plant.speed_offset_pct", "study grid point 1 (plant.speed_offset_pct=10.0), random keys at their smallest draws"),
    ({"controller.scheduled": [False, True]}, {"plant.derivative_scale.l_beta": {"normal": [1.0, 5.0]}},
     "plant.derivative_scale.l_beta", "study grid point 0 (controller.scheduled=False), random keys at their smallest"),
    ({}, {"plant.mass_scale": {"uniform": [1.0, 2.5]}}, "plant.mass_scale",
     "study grid point 0, random keys at their largest draws"),
])
def test_bulk_validation_names_the_grid_point_and_the_key(grid, random, key, words):
    raw = {"name": "t", "base": "A1.2", "samples": 50, "seed": 1, "set": SHORT, "grid": grid, "random": random}
    if key == "plant.mass_scale":
        raw["plant"] = "jsbsim-full"
    with pytest.raises(StudyError) as caught:
        parse_study(raw)
    text = str(caught.value)
    assert "\n" not in text and words in text and f"): {key}: " in text, text


def test_the_plan_table_has_a_typed_column_per_varied_value(tmp_path):
    study = parse_study({"name": "t", "base": "A1.2", "samples": 3, "seed": 1, "set": SHORT,
                         "grid": {"controller.scheduled": [False, True], "controller.k1": [10.0, [10.0, 11.0, 12.0]]},
                         "random": {"plant.derivative_scale.l_beta": {"normal": [1.0, 0.1]},
                                    "controller.q0": {"choice": [1, 10.5]},
                                    "controller.limit_mode": {"choice": ["clip", "exact"]}}})
    from jsb_npc.studies.store import write_plan

    write_plan(study, tmp_path)
    plan = read_plan(tmp_path)
    assert list(plan.columns) == ["id", "grid_point", "sample", "seed", "controller.scheduled", "controller.k1",
                                  "plant.derivative_scale.l_beta", "controller.q0", "controller.limit_mode"]
    kinds = {c: "str" if pd.api.types.is_string_dtype(plan[c]) else str(plan[c].dtype) for c in plan}
    assert kinds == {
        "id": "str", "grid_point": "int64", "sample": "int64", "seed": "int64", "controller.scheduled": "bool",
        "controller.k1": "str", "plant.derivative_scale.l_beta": "float64", "controller.q0": "float64",
        "controller.limit_mode": "str"}
    assert list(plan["id"]) == study.ids and len(plan) == 12
    assert sorted(set(plan["controller.k1"])) == ["10.0", "[10.0,11.0,12.0]"]
    for i, r in enumerate(study.runs):  # the same cells as the results table's
        assert plan.iloc[i][list(r.parameters)].tolist() == list(r.parameters.values())
        assert plan.iloc[i]["seed"] == r.seed


@pytest.mark.slow
def test_parts_are_merged_by_level_and_read_once_each(tmp_path):
    rows = [{"id": f"{i:016x}", "grid_point": 0, "sample": i, "status": "ok"} for i in range(100)]
    for i in range(0, 100, 2):
        write_part(tmp_path, rows[i:i + 2])
    compact_parts(tmp_path, every=4)
    parts = list((tmp_path / RUNS_DIR).glob("part-*.parquet"))
    assert len(parts) < 10 and sorted(read_rows(tmp_path)["id"]) == [r["id"] for r in rows]
    # a kill between a merge's write and its removals leaves the merged rows twice: read once
    write_part(tmp_path, rows[:10])
    assert sorted(read_rows(tmp_path)["id"]) == [r["id"] for r in rows]


@pytest.mark.slow
def test_a_study_folder_holds_a_plan_and_a_few_parts_not_a_file_per_run(tmp_path, in_process_cluster):
    study = parse_study({"name": "many", "base": "A1.2", "samples": 300, "seed": 2, "batch": 1, "set": ["duration_s=0.1"],
                         "random": {"plant.derivative_scale.l_beta": {"uniform": [0.9, 1.1]}}})
    outcome = engine.run_study(study, tmp_path, verbose=False, summary=False)
    assert outcome.missing == 0 and outcome.flown == 300
    files = [p for p in outcome.folder.rglob("*") if p.is_file()]
    assert len(files) < 40 and not (outcome.folder / "scenarios").exists() and (outcome.folder / PLAN_FILE).is_file()
    table = load_study(outcome.folder)
    assert sorted(table["id"]) == sorted(study.ids) and table["id"].is_unique


@pytest.mark.slow
@pytest.mark.parametrize("plant", ["paper", "jsbsim"])
def test_run_study_id_flies_the_studys_run_again_bit_for_bit(tmp_path, in_process_cluster, capsys, plant):
    from jsb_npc.cli import main

    study = parse_study({"name": "again", "base": "A1.2", "plant": plant, "samples": 2, "seed": 4, "set": ["duration_s=0.3"],
                         "grid": {"controller.scheduled": [False, True]},
                         "random": {"plant.derivative_scale.l_beta": {"uniform": [0.8, 1.2]}}})
    folder = engine.run_study(study, tmp_path / "s", save_runs="all", verbose=False, summary=False).folder
    table = load_study(folder)
    run = table["id"].iloc[3]
    assert main(["run", "--study", str(folder), "--id", run, "--out", str(tmp_path / "r"), "--no-figure"]) == 0
    again = tmp_path / "r" / f"{run}-{plant}"
    assert (again / "history.csv").read_bytes() == (folder / "run-folders" / run / "history.csv").read_bytes()
    capsys.readouterr()
    assert main(["run", "--study", str(folder), "--id", run, "--print-scenario"]) == 0
    (tmp_path / "s.toml").write_text(capsys.readouterr().out)
    assert run_id(load_scenario(tmp_path / "s.toml").to_dict()) == run
    assert table.scenario(run) == load_scenario(tmp_path / "s.toml")


def test_a_bad_id_is_one_line_naming_it(tmp_path, capsys):
    from jsb_npc.cli import main
    from jsb_npc.studies.store import write_plan

    study = parse_study({"name": "t", "base": "A1.2", "samples": 2, "set": SHORT})
    write_plan(study, tmp_path)
    for args, words in ((["--id", "0123456789abcdef"], "--id '0123456789abcdef': no run of study 't'"),
                        ([], "--study DIR and --id ID go together"),
                        (["--id", study.ids[0], "A1.2"], "give no CASE_OR_FILE")):
        assert main(["run", "--study", str(tmp_path), *args]) == 2
        err = capsys.readouterr().err
        assert len(err.splitlines()) == 1 and words in err, err
    assert main(["run", "--study", str(tmp_path / "nope"), "--id", "x"]) == 2
    assert "not a study folder" in capsys.readouterr().err


@pytest.mark.parametrize("pending, workers", [(160, 2), (20000, 2), (7, 1), (3, 4), (1000, 8)])
def test_tasks_cover_every_run_once_in_order_and_end_in_single_runs(pending, workers):
    """Guided self-scheduling (studies.engine.batches): the first tasks are batch_size's, none is larger, sizes never
    grow, and the last `workers` tasks are single runs, so no worker waits long for another's last task; a study's
    `batch` fixes every size."""
    from jsb_npc.studies.engine import batch_size, batches

    runs = list(range(100, 100 + pending))
    tasks = batches(runs, workers)
    sizes = [len(t) for t in tasks]
    assert [i for t in tasks for i in t] == runs
    assert sizes[0] == batch_size(pending, workers) == max(sizes)
    assert all(a >= b for a, b in zip(sizes, sizes[1:]))
    assert sizes[-min(workers, len(sizes)):] == [1] * min(workers, len(sizes))
    assert len(tasks) <= pending // sizes[0] + 8 * workers * (1 + sizes[0].bit_length())
    fixed = batches(runs, workers, 5)
    assert [len(t) for t in fixed[:-1]] == [5] * (len(fixed) - 1) and [i for t in fixed for i in t] == runs
