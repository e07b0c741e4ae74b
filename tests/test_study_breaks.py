"""The breaks of issue 21, each a one-line error or a correct result: the run cap before the grid is built, reserved
axis names, summaries of studies whose runs all ended `error` or were all lost, columns typed consistently, run
folders before rows under --save-runs all, --scheduler addresses and listeners that are not Dask, nothing written
for an unreachable scheduler, non-regular and huge study files, escaped axis names, a relative base; and the
reliability statistics of every summary.

The engine tests fly on an in-process Dask cluster (threads, inproc://: no port opened)."""

from __future__ import annotations

import math
import os
import shutil
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import jsb_npc.studies.engine as engine
from jsb_npc.studies.spec import StudyError, load_study_file, parse_study
from jsb_npc.studies.store import RUNS_DIR, read_rows, write_part
from jsb_npc.studies.summary import write_summary

SHORT = ["duration_s=0.3"]
#: a process id above Linux's largest (2**22): no process has it
DEAD_PID = 2**22 + 7


def _study(**extra) -> dict:
    raw = {"name": "t", "base": "A1.2", "samples": 2, "seed": 1, "set": SHORT,
           "grid": {"controller.scheduled": [False, True]},
           "random": {"plant.derivative_scale.l_beta": {"uniform": [0.9, 1.1]}}}
    raw.update(extra)
    return raw


def _one_line(caught) -> str:
    text = str(caught.value)
    assert "\n" not in text
    return text


def _cli(tmp_path: Path, capsys, *args: str) -> tuple[int, str]:
    from jsb_npc.cli import main

    cwd = os.getcwd()
    os.chdir(tmp_path)
    try:
        code = main(["study", *args])
    finally:
        os.chdir(cwd)
    return code, capsys.readouterr().err


# 1. ---------------------------------------------------------------------------------------------------------------
def test_the_run_cap_is_checked_before_the_grid_is_built():
    grid = {f"controller.q{i}": [float(v) for v in range(100)] for i in range(4)}
    started = time.perf_counter()
    with pytest.raises(StudyError) as caught:
        parse_study(_study(grid=grid, random={}))
    assert "100,000,000 grid points x 2 samples = 200,000,000 runs; allowed at most 1,000,000" in _one_line(caught)
    assert time.perf_counter() - started < 5


# 2. ---------------------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["id", "grid_point", "sample", "seed", "status", "pass", "code", "detail",
                                  "e_max_theta_deg", "wall_s"])
def test_an_axis_named_as_a_column_of_the_results_is_refused(name):
    levels = {"off": {"controller.scheduled": False}, "on": {"controller.scheduled": True}}
    with pytest.raises(StudyError) as caught:
        parse_study(_study(grid={name: levels}))
    assert _one_line(caught).startswith(f"grid.{name!r}: a column of the results table")


def test_an_axis_named_as_a_random_key_is_refused_and_a_seed_axis_is_the_seed():
    levels = {"a": {"controller.scheduled": False}}
    with pytest.raises(StudyError, match="also the name of a random key"):
        parse_study(_study(grid={"plant.derivative_scale.l_beta": levels}))
    study = parse_study(_study(grid={"seed": [5, 6]}))  # the scenario's own seed: its column is the run's seed
    assert [(r.seed, r.parameters["seed"]) for r in study.runs] == [(5, 5), (5, 5), (6, 6), (6, 6)]


# 3. ---------------------------------------------------------------------------------------------------------------
def _error_rows(study, detail="TrimError: no trim at 95 % over the design speed") -> list[dict]:
    return [{"id": r.id, "grid_point": r.grid_point, "sample": r.sample, "seed": r.seed, **r.parameters,
             "status": "error", "detail": detail, "wall_s": math.nan, "pass": False, "code": "x"} for r in study.runs]


def test_a_study_whose_every_run_ended_error_is_summarised_saying_why_there_are_no_figures(tmp_path):
    study = parse_study(_study())
    write_part(tmp_path, _error_rows(study))
    for _ in range(2):  # and again, as a rerun does
        paths = write_summary(study, read_rows(tmp_path), tmp_path, wall_s=1.0, workers=1, flown=0)
        text = paths["markdown"].read_text()
        assert "## Figures\n\nNone: none of the 4 stored runs has a tracking error to plot (4 error); the first " \
               "reason given: TrimError: no trim at 95 % over the design speed." in text
        assert "Passed: 0 of 4" in text and paths["html"].is_file()


# 4. ---------------------------------------------------------------------------------------------------------------
@pytest.mark.slow
def test_a_study_whose_every_batch_was_lost_is_summarised(tmp_path, monkeypatch, in_process_cluster, capsys):
    def lost(*args, **kwargs):
        raise RuntimeError("the workers kept dying")

    monkeypatch.setattr(engine, "fly_batch", lost)
    study = parse_study(_study())
    outcome = engine.run_study(study, tmp_path, verbose=True)
    assert outcome.missing == 4 and outcome.flown == 0
    text = (outcome.folder / "summary.md").read_text()
    assert "## Pass rate per grid point\n\nNone: no run is stored yet." in text
    assert "## Figures\n\nNone: no run is stored yet." in text
    assert "0 of 4 runs (none stored); 0 passed" in capsys.readouterr().out


# 5. ---------------------------------------------------------------------------------------------------------------
def test_a_column_of_mixed_kinds_is_stored_as_json_text_in_every_part(tmp_path):
    study = parse_study(_study(grid={"controller.k1": [10.0, [10.0, 11.0, 12.0]]}, batch=4,
                               random={"plant.derivative_scale.l_beta": {"choice": [1, 1.5]}}))
    rows = _error_rows(study)
    write_part(tmp_path, rows)  # one part holding both kinds (ArrowInvalid before)
    write_part(tmp_path, rows[:2])  # parts of one kind each read back as the same type
    table = read_rows(tmp_path)
    assert sorted(set(table["controller.k1"])) == ["10.0", "[10.0,11.0,12.0]"]
    assert table["plant.derivative_scale.l_beta"].dtype == float  # ints and floats: floats
    assert parse_study(_study(grid={"controller.k1": [10, 11]})).runs[0].parameters["controller.k1"] == 10


# 6. ---------------------------------------------------------------------------------------------------------------
@pytest.mark.slow
def test_save_runs_all_writes_each_folder_before_its_row_and_a_rerun_restores_missing_ones(
        tmp_path, monkeypatch, in_process_cluster):
    real = engine.write_part
    seen = []

    def checked(study_dir, rows):  # a kill -9 here must leave no row without its folder
        seen.extend(row["id"] for row in rows)
        assert all((Path(study_dir) / "run-folders" / row["id"]).is_dir() for row in rows)
        return real(study_dir, rows)

    monkeypatch.setattr(engine, "write_part", checked)
    study = parse_study(_study())
    outcome = engine.run_study(study, tmp_path, save_runs="all", verbose=False, summary=False)
    assert outcome.missing == 0 and len(seen) == 4
    folders = outcome.folder / "run-folders"
    gone = study.runs[1].id
    shutil.rmtree(folders / gone)
    stale = folders / f".{study.runs[2].id}.{DEAD_PID}.abc123.tmp"
    stale.mkdir()
    (stale / "history.csv").write_text("t_s\n")
    engine.run_study(study, tmp_path, save_runs="all", verbose=False, summary=False)
    assert (folders / gone / "metrics.json").is_file() and not stale.exists()
    assert sorted(p.name for p in folders.iterdir()) == sorted(r.id for r in study.runs)
    raw = pd.concat([pd.read_parquet(p) for p in (outcome.folder / RUNS_DIR).glob("part-*.parquet")])
    assert len(raw) == 4 and raw["id"].is_unique  # the run flown for its folder is not stored twice


# 7, 8, 9. ---------------------------------------------------------------------------------------------------------
def _study_file(tmp_path: Path) -> Path:
    path = tmp_path / "s.toml"
    path.write_text('name = "k"\nbase = "A1.2"\nsamples = 2\nset = ["duration_s=0.3"]\n'
                    '[random]\n"plant.derivative_scale.l_beta" = { uniform = [0.9, 1.1] }\n')
    return path


@pytest.mark.parametrize("address, words", [
    ("http://example", "the transport http:// is not allowed"),
    ("tcp://", "expected a scheduler address"),
    ("inproc://x", "the transport inproc:// is not allowed"),
    ("tls://127.0.0.1:1", "tls:// needs Dask's TLS settings"),
    ("tcp://127.0.0.1:70000", "PORT 1..65535"),
])
def test_a_scheduler_address_dask_cannot_use_is_one_line_at_once(tmp_path, capsys, address, words):
    study = _study_file(tmp_path)
    started = time.perf_counter()
    code, err = _cli(tmp_path, capsys, str(study), "--out", "out", "--scheduler", address)
    assert code == 2 and len(err.splitlines()) == 1 and words in err, err
    assert time.perf_counter() - started < 5 and not (tmp_path / "out").exists()


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.slow
def test_an_unreachable_scheduler_is_one_line_and_writes_nothing(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(engine, "CONNECT_TIMEOUT_S", 2.0)
    study = _study_file(tmp_path)
    (tmp_path / "out").mkdir()
    started = time.perf_counter()
    with socket.socket() as held:  # bound, never listening: refused, and no other test can take the port meanwhile
        held.bind(("127.0.0.1", 0))
        address = f"tcp://127.0.0.1:{held.getsockname()[1]}"
        code, err = _cli(tmp_path, capsys, str(study), "--out", "out", "--scheduler", address)
    assert code == 2 and len(err.splitlines()) == 1 and "cannot connect within 2 s" in err, err
    assert time.perf_counter() - started < 15
    assert list((tmp_path / "out").iterdir()) == []  # no study.toml, no scenarios/


@pytest.mark.slow
def test_a_listener_that_is_not_dask_is_one_line_within_the_timeout(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(engine, "CONNECT_TIMEOUT_S", 2.0)
    port = _free_port()
    server = subprocess.Popen([sys.executable, "-m", "http.server", str(port), "--bind", "127.0.0.1"],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=tmp_path)
    try:
        deadline = time.time() + 20
        while True:  # until it listens
            try:
                socket.create_connection(("127.0.0.1", port), timeout=1).close()
                break
            except OSError:
                assert time.time() < deadline and server.poll() is None, "http.server did not start"
                time.sleep(0.1)
        study = _study_file(tmp_path)
        started = time.perf_counter()
        code, err = _cli(tmp_path, capsys, str(study), "--out", "out", "--scheduler", f"tcp://127.0.0.1:{port}")
        assert code == 2 and len(err.splitlines()) == 1, err
        assert "not answer as a Dask scheduler within 2 s" in err or "not a Dask scheduler" in err, err
        assert time.perf_counter() - started < 15 and not (tmp_path / "out").exists()
    finally:
        server.kill()
        server.wait(timeout=30)


# 10. --------------------------------------------------------------------------------------------------------------
def test_a_study_file_that_is_not_a_regular_file_or_too_large_is_refused_unread(tmp_path, capsys):
    from jsb_npc.toml_io import MAX_TOML_BYTES

    fifo = tmp_path / "pipe.toml"
    os.mkfifo(fifo)  # opening it would block
    huge = tmp_path / "huge.toml"
    with open(huge, "wb") as handle:
        handle.truncate(MAX_TOML_BYTES + 1)  # sparse
    for path, words in (("/dev/zero", "a character device, not a regular file"),
                        (str(fifo), "a named pipe, not a regular file"), (str(tmp_path), "a folder, not a regular file"),
                        (str(huge), "16.0 MiB; allowed at most 16 MiB")):
        code, err = _cli(tmp_path, capsys, path, "--out", "out")
        assert code == 2 and len(err.splitlines()) == 1 and words in err, err
    assert not (tmp_path / "out").exists()


# 11. --------------------------------------------------------------------------------------------------------------
@pytest.mark.slow
def test_the_summary_escapes_every_user_given_name(tmp_path):
    evil = "<img src=x onerror=alert(1)>"
    study = parse_study(_study(grid={evil: {"off": {"controller.scheduled": False}, "on": {"controller.scheduled": True}}},
                               description="<script>x</script>"))
    rows = [{**row, "status": "ok", "pass": True, "e_max_theta_deg": 0.5} for row in _error_rows(study)]
    paths = write_summary(study, pd.DataFrame(rows), tmp_path, wall_s=1.0, workers=1, flown=4)
    markdown, page = paths["markdown"].read_text(), paths["html"].read_text()
    assert evil not in markdown and "<script>" not in markdown and "\\<img src=x onerror=alert\\(1\\)\\>" in markdown
    assert "<img src" not in page and "<script>" not in page and "&lt;img src=x onerror=alert(1)&gt;" in page


# 12. --------------------------------------------------------------------------------------------------------------
def test_a_relative_base_is_the_study_files_folder_not_the_current_one(tmp_path, monkeypatch):
    from jsb_npc.scenario import load_case

    scenario = load_case("A1.2").to_dict()
    from jsb_npc.toml_io import write_toml

    (tmp_path / "sub").mkdir()
    study = tmp_path / "sub" / "s.toml"
    study.write_text('name = "b"\nbase = "scen.toml"\n')
    write_toml(tmp_path / "scen.toml", scenario)  # in the current folder only
    monkeypatch.chdir(tmp_path)
    with pytest.raises(StudyError) as caught:
        load_study_file(study)
    assert _one_line(caught).startswith("base 'scen.toml': ") and str(tmp_path / "sub" / "scen.toml") in str(caught.value)
    write_toml(tmp_path / "sub" / "scen.toml", scenario)
    monkeypatch.chdir(tmp_path.parent)
    assert load_study_file(Path(tmp_path.name) / "sub" / "s.toml").base.name == scenario["name"]


# Reliability. -----------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("passed, n", [(0, 10), (3, 10), (10, 10), (299, 299), (95, 100), (1, 1), (2990, 3000)])
def test_the_clopper_pearson_interval_is_scipys_exact_one(passed, n):
    from scipy.stats import binomtest

    from jsb_npc.studies.summary import clopper_pearson_interval, demonstrated_reliability

    exact = binomtest(passed, n).proportion_ci(confidence_level=0.95, method="exact")
    assert clopper_pearson_interval(passed, n) == pytest.approx((exact.low, exact.high), abs=1e-12)
    one_sided = binomtest(passed, n, alternative="greater").proportion_ci(confidence_level=0.95, method="exact").low
    assert demonstrated_reliability(passed, n) == pytest.approx(one_sided, abs=1e-12)


@pytest.mark.parametrize("n, ties, missing", [(5, False, 0), (40, True, 3), (500, True, 17), (200, False, 0)])
def test_the_rank_correlation_is_scipys_spearmanr(n, ties, missing):
    from scipy.stats import spearmanr

    from jsb_npc.studies.summary import spearman

    rng = np.random.default_rng(n)
    x = rng.normal(size=n)
    y = 0.4 * x + rng.normal(size=n)
    if ties:
        x, y = np.round(x, 1), np.round(y, 1)
    x[rng.choice(n, missing, replace=False)] = np.nan
    rho, p = spearman(pd.Series(x), pd.Series(y))
    expected = spearmanr(x, y, nan_policy="omit")
    assert rho == pytest.approx(float(expected[0]), abs=1e-12) and p == pytest.approx(float(expected[1]), rel=1e-9)
    assert all(math.isnan(v) for v in spearman(pd.Series([1.0, 1.0, 1.0, 1.0]), pd.Series(y[:4])))
    for pair in ([1.0, 2.0], [2.0, 1.0]):  # two pairs: rho, and no p (scipy's answer)
        ours, theirs = spearman(pd.Series(pair), pd.Series([1.0, 2.0])), spearmanr(pair, [1.0, 2.0])
        assert ours[0] == float(theirs[0]) and math.isnan(ours[1]) and math.isnan(float(theirs[1]))


@pytest.mark.slow
def test_the_summary_does_not_load_scipy_stats(tmp_path):
    """scipy.stats is 45 MB of a study client's memory; the summary's statistics come from scipy.special."""
    code = ("import sys; from jsb_npc.studies import summary; summary.clopper_pearson_interval(3, 10); "
            "summary.demonstrated_reliability(9, 10); import pandas as pd; "
            "summary.spearman(pd.Series([1.0, 2, 3, 4]), pd.Series([2.0, 1, 4, 3])); "
            "print('scipy.stats' in sys.modules, 'numba' in sys.modules)")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path, check=True)
    assert done.stdout.split() == ["False", "False"]


def test_the_column_wise_severities_are_the_row_rule_bit_for_bit():
    """summary.severities (the whole table at once) gives tasks.severity's number for every row: missing, NaN and
    infinite errors, runs that ended otherwise, a missing output column."""
    from jsb_npc.studies.summary import by_severity, severities, severity

    study = parse_study({"name": "s", "base": "A1.2", "samples": 2, "random": {"controller.k1": {"uniform": [9, 11]}},
                         "pass": {"e_max_deg": [1.0, 2.5, 2.5]}})
    rng = np.random.default_rng(5)
    n = 300
    table = pd.DataFrame({"id": [f"r{i:03d}" for i in rng.permutation(n)],
                          "status": rng.choice(["ok", "diverged", "error"], n, p=[0.8, 0.15, 0.05])})
    for o in study.outputs[:2]:  # the third output's column is missing
        values = rng.exponential(2.0, n)
        values[rng.choice(n, 20, replace=False)] = np.nan
        values[rng.choice(n, 5, replace=False)] = np.inf
        table[f"e_max_{o}_deg"] = values
    rows = table.to_dict("records")
    assert severities(study, table).tolist() == [severity(study, row) for row in rows]
    assert by_severity(study, table) == sorted(range(n), key=lambda i: (-severity(study, rows[i]), rows[i]["id"]))
    assert severities(study, table.iloc[0:0]).tolist() == []
    missing = table.assign(status=pd.array([None, "ok"] * (n // 2), dtype="string"))  # a missing status: not ok
    assert severities(study, missing)[0] >= 1e6 and severities(study, missing)[1] < 1e6


def test_zero_failures_demonstrate_the_closed_form_reliability_and_the_runs_needed():
    from jsb_npc.studies.summary import clopper_pearson_interval, demonstrated_reliability, runs_for_reliability

    for n in (1, 10, 299, 2995):
        assert demonstrated_reliability(n, n) == pytest.approx(0.05 ** (1 / n), rel=1e-15)
    assert demonstrated_reliability(299, 299) >= 0.99 > demonstrated_reliability(298, 298)
    assert runs_for_reliability(0.99) == 299 and runs_for_reliability(0.999) == 2995
    for r in (0.9, 0.95, 0.99, 0.999, 0.9999):
        n = runs_for_reliability(r)
        assert n == math.ceil(math.log(0.05) / math.log(r)) and r ** n <= 0.05 < r ** (n - 1)
    assert runs_for_reliability(0.5, confidence=0.75) == 2  # a ratio of exactly 2 is 2, not 3
    assert clopper_pearson_interval(0, 0) == (0.0, 1.0) and demonstrated_reliability(0, 0) == 0.0


@pytest.mark.slow
def test_every_summary_gives_the_reliability_statistics(tmp_path):
    study = parse_study(_study())
    rows = [{**row, "status": "ok", "pass": True, "e_max_theta_deg": 0.5} for row in _error_rows(study)]
    text = write_summary(study, pd.DataFrame(rows), tmp_path, wall_s=1.0, workers=1, flown=4)["markdown"].read_text()
    assert "## Reliability" in text and "95 % Clopper-Pearson (exact) interval | 39.8-100 %" in text
    assert "R = 0.05^(1/n) = 0.05^(1/4)" in text and "| reliability demonstrated at 95 % confidence | 47.29 % |" in text
    assert "| runs needed for 99 % (zero failures) | 299 |" in text and "| runs needed for 99.9 % (zero failures) | 2,995 |" in text
    rows[0].update(status="diverged", **{"pass": False})
    text = write_summary(study, pd.DataFrame(rows), tmp_path, wall_s=1.0, workers=1, flown=4)["markdown"].read_text()
    assert "1 of 4 runs failed: the one-sided 95 % Clopper-Pearson lower bound" in text


@pytest.mark.parametrize("extra, says", [
    ({"samples": 2, "grid": {"seed": [1, 2]}}, "grid point 0 (seed=1) sample 0 and grid point 0 (seed=1) sample 1"),
    ({"samples": 1, "grid": {"controller.q0": [10, 10.0]}},
     "grid point 0 (controller.q0=10) sample 0 and grid point 1 (controller.q0=10.0) sample 0"),
])
def test_runs_that_are_one_run_are_refused_before_anything_is_flown(extra, says):
    """Two (grid point, sample) whose scenarios resolve alike have one id: the study stored one row for both and said
    'not flown (rerun to resume)' on every rerun, exit 1. Now a one-line refusal naming both."""
    with pytest.raises(StudyError) as caught:
        parse_study({"name": "d", "base": "A1.2", "set": ["duration_s=0.2"], **extra})
    text = _one_line(caught)
    assert says in text and "are one run (the same scenario)" in text, text


def test_an_edited_study_flown_into_its_folder_again_reads_as_its_new_plan(tmp_path, in_process_cluster):
    """The rows of the first version stay in the folder's parts; load_study gives the runs of the plan there now
    (it gave both versions' rows: 4 for a 2-run study), and `.scenario` knows each of them."""
    from jsb_npc import load_study
    from jsb_npc.studies.engine import run_study

    recipe = {"name": "e", "base": "A1.2", "samples": 2, "seed": 1, "set": ["duration_s=0.1"],
              "random": {"plant.derivative_scale.l_beta": {"uniform": [0.9, 1.1]}}}
    first = run_study(parse_study(recipe), tmp_path, workers=1, verbose=False, summary=False).folder
    recipe["random"]["plant.derivative_scale.l_beta"] = {"uniform": [0.8, 1.2]}
    edited = parse_study(recipe)
    assert run_study(edited, tmp_path, workers=1, verbose=False, summary=False).folder == first
    assert len(read_rows(first)) == 4  # both versions stored
    table = load_study(first)
    assert sorted(table["id"]) == sorted(edited.ids)
    assert all(table.scenario(run_id).seed == seed for run_id, seed in zip(table["id"], table["seed"]))


def test_an_edited_pass_rule_or_an_inserted_grid_level_reads_as_the_new_plan(tmp_path, in_process_cluster):
    """Rows are reused by id (the same scenario) when the study file is edited and flown into its folder again:
    their pass must follow the [pass] rule now, and their grid point the grid now (a level inserted before theirs
    moves them). Both kept the stored ones: the summary counted the old verdicts and pooled two levels."""
    from jsb_npc import load_study
    from jsb_npc.studies.engine import run_study

    recipe = {"name": "p", "base": "A1.2", "samples": 2, "seed": 1, "set": ["duration_s=0.2"],
              "grid": {"controller.q0": [1.0, 100.0]}, "pass": {"e_max_deg": [10.0, 10.0, 10.0]},
              "random": {"plant.derivative_scale.l_beta": {"uniform": [0.9, 1.1]}}}
    folder = run_study(parse_study(recipe), tmp_path, workers=1, verbose=False, summary=False).folder
    assert load_study(folder)["pass"].all()
    recipe["pass"] = {"e_max_deg": [1e-9, 1e-9, 1e-9]}  # nothing passes that
    recipe["grid"] = {"controller.q0": [10.0, 1.0, 100.0]}  # a level before the stored ones
    edited = parse_study(recipe)
    outcome = run_study(edited, tmp_path, workers=1, verbose=False, summary=True)
    assert outcome.flown == 2  # only q0 = 10's runs are new
    for table in (load_study(folder), outcome.table):
        assert not table["pass"].any()
        by_point = {g: set(t["controller.q0"]) for g, t in table.groupby("grid_point")}
        assert by_point == {0: {10.0}, 1: {1.0}, 2: {100.0}}, by_point
    text = (folder / "summary.md").read_text()
    assert "Passed: 0 of 6" in text
    assert "| 10.0 | 2 | 0 | 0 |" in text  # q0 = 10's row first, its counts whole (they read 2.0 and 0.0)


# A bad Dask configuration. ----------------------------------------------------------------------------------------
def test_a_dask_temporary_directory_that_cannot_hold_the_scratch_space_is_one_line(tmp_path):
    """The local cluster's scratch folder is made inside the user's Dask temporary-directory (made if missing, as
    Dask makes it): one that cannot be a folder is named in one line before anything is written."""
    import dask

    from jsb_npc.errors import UserError

    (tmp_path / "a-file").write_text("")
    blocked = tmp_path / "a-file" / "tmp"
    with dask.config.set({"temporary-directory": str(blocked)}), pytest.raises(UserError) as raised:
        engine.run_study(load_study_file(_study_file(tmp_path)), tmp_path / "out", workers=1, verbose=False)
    assert str(raised.value) == (f"Dask's temporary-directory {str(blocked)!r}: cannot make the cluster's scratch "
                                 "folder there (Not a directory)")
    assert not (tmp_path / "out").exists()


@pytest.mark.slow
@pytest.mark.parametrize("setting, names", [
    ("yaml", "bad.yaml (DASK_CONFIG=dask-config) is not valid YAML"),
    ("DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT=garbage", "DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT='garbage'"),
    ("DASK_DISTRIBUTED__WORKER__MULTIPROCESSING_METHOD=garbage", "allowed here: fork"),
])
def test_a_bad_dask_configuration_is_one_line_and_writes_nothing(tmp_path, setting, names):
    """Dask reads its configuration at import (a malformed YAML file fails it) and each value where it is used (a
    timeout, the nanny's start method): each was a traceback of 50-100 lines, and left the output folder behind.
    Dask starts afresh in a new process, so the command is run as one."""
    import jsb_npc

    study = _study_file(tmp_path)
    env = {k: v for k, v in os.environ.items() if not k.startswith("DASK_")}
    env["PYTHONPATH"] = os.pathsep.join([str(Path(jsb_npc.__file__).parents[1]), env.get("PYTHONPATH", "")])
    if setting == "yaml":
        (tmp_path / "dask-config").mkdir()
        (tmp_path / "dask-config" / "bad.yaml").write_text("distributed: [\n  bad: yaml: :\n")
        env["DASK_CONFIG"] = "dask-config"
    else:
        name, value = setting.split("=")
        env[name] = value
    done = subprocess.run([sys.executable, "-m", "jsb_npc", "study", str(study), "--workers", "1", "--out", "out"],
                          cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
    lines = [line for line in done.stderr.splitlines() if not line.startswith("jsb-npc: compiling")]  # cold cache
    err = "\n".join(lines)
    assert done.returncode == 2 and len(lines) == 1, done.stderr
    assert err.startswith("jsb-npc: error: Dask's configuration: ") and names in err, err
    assert not (tmp_path / "out").exists()
