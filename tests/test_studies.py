"""Studies: the study file (strict, every run validated up front), sampling (per-run seeded streams, stable ids),
the statistics, and the Dask engine on a real LocalCluster on 127.0.0.1, on a scheduler and two workers started as
separate processes (one killed mid-study), and a client killed and resumed."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from jsb_npc import load_study, run_scenario
from jsb_npc.runs.metrics import metrics_row
from jsb_npc.studies.engine import run_study
from jsb_npc.studies.spec import StudyError, parse_study
from jsb_npc.studies.store import RUNS_DIR
from jsb_npc.studies.summary import sensitivities, wilson_interval

JSB_NPC = [sys.executable, "-m", "jsb_npc"]
SHORT = ["duration_s=0.5"]


def _study(**extra):
    raw = {"name": "t", "base": "A1.2", "samples": 4, "seed": 1, "set": SHORT,
           "grid": {"controller.scheduled": [False, True]},
           "random": {"plant.derivative_scale.l_beta": {"normal": [1.0, 0.1]},
                      "plant.derivative_scale.n_dr": {"uniform": [0.8, 1.2]}},
           "pass": {"e_max_deg": [1.0, 1.0, 2.0]}}
    raw.update(extra)
    return raw


def test_runs_are_resolved_with_stable_ids_and_common_random_numbers():
    study = parse_study(_study())
    assert len(study.runs) == 8 and len({r.id for r in study.runs}) == 8
    assert [r.id for r in parse_study(_study()).runs] == [r.id for r in study.runs]  # stable
    by = {(r.grid_point, r.sample): r for r in study.runs}
    for j in range(4):  # the same draws and seed at every grid point
        a, b = by[(0, j)], by[(1, j)]
        assert a.seed == b.seed and a.parameters["plant.derivative_scale.l_beta"] == b.parameters["plant.derivative_scale.l_beta"]
        assert a.scenario["controller"]["scheduled"] is False and b.scenario["controller"]["scheduled"] is True
    # adding a random key leaves the other key's draws alone
    more = parse_study(_study(random={**_study()["random"], "plant.derivative_scale.l_p": {"uniform": [0.9, 1.1]}}))
    assert [r.parameters["plant.derivative_scale.n_dr"] for r in more.runs] == \
        [r.parameters["plant.derivative_scale.n_dr"] for r in study.runs]
    draws = [r.parameters["plant.derivative_scale.n_dr"] for r in study.runs]
    assert all(0.8 <= d <= 1.2 for d in draws) and len(set(draws)) == 4


@pytest.mark.parametrize("change, message", [
    ({"grid": {"plant.nope": [1]}}, "unknown key 'plant.nope'"),
    ({"grid": {"controller.q0": []}}, "grid.'controller.q0': empty"),
    ({"random": {"plant.derivative_scale.l_beta": {"gauss": [1, 0.1]}}}, "expected one distribution"),
    ({"random": {"plant.derivative_scale.l_beta": {"normal": [1.0, 5.0]}}, "samples": 50},
     "plant.derivative_scale.l_beta: must be >= 0"),
    ({"random": {"plant.turbulence.severity": {"choice": ["light"]}}}, "plant.turbulence: applies to the JSBSim plants"),
    ({"grid": {"controller.scheduled": [True]}, "random": {"controller.scheduled": {"choice": [True]}}}, "also a grid axis"),
    ({"pass": {"e_max_deg": [1.0]}}, "pass.e_max_deg: expected 3 values"),
    ({"plant": "concorde"}, "plant: 'concorde' is not allowed"),
    ({"bogus": 1}, "unknown key 'bogus'"),
])
def test_a_study_is_refused_up_front_in_one_line(change, message):
    with pytest.raises(StudyError, match=message.replace("(", r"\(").replace(".", r"\.")) as caught:
        parse_study(_study(**change))
    assert "\n" not in str(caught.value)


@pytest.mark.parametrize("entry, message", [("durations=1", "set[1] 'durations': unknown key; allowed: "),
                                            ("duration_s", "set[1] 'duration_s': expected key=value")])
def test_a_bad_set_entry_is_named_as_the_study_files(entry, message):
    """A bad key in a study file's `set` was "--set 'durations': unknown key" with no --set given."""
    import re

    with pytest.raises(StudyError, match="^" + re.escape(message)) as caught:
        parse_study(_study(set=[*SHORT, entry]))
    assert "--set" not in str(caught.value)


def test_a_bad_robustness_set_is_named_as_set():
    """`jsb-npc robustness --set` feeds the study's `set`: its bad key is still the option's."""
    from jsb_npc.errors import UserError
    from jsb_npc.studies.robustness import robustness_study

    with pytest.raises(UserError, match="^--set 'durations': unknown key"):
        robustness_study(quick=True, extra=["durations=1"])


@pytest.mark.slow
def test_the_cli_refuses_a_bad_study_writing_nothing(tmp_path):
    (tmp_path / "bad.toml").write_text('name = "b"\nbase = "A1.2"\n[grid]\n"plant.speed_offset_pct" = [10.0]\n')
    done = subprocess.run(JSB_NPC + ["study", "bad.toml", "--out", "out"], cwd=tmp_path, capture_output=True, text=True,
                          timeout=60)
    assert done.returncode == 2 and done.stdout == "" and len(done.stderr.splitlines()) == 1
    assert "plant.speed_offset_pct: applies to models" in done.stderr and not (tmp_path / "out").exists()


def test_wilson_interval_and_rank_correlation():
    assert wilson_interval(0, 10) == pytest.approx((0.0, 0.27753), abs=1e-5)
    assert wilson_interval(10, 10) == pytest.approx((0.72247, 1.0), abs=1e-5)
    lo, hi = wilson_interval(50, 100)
    assert lo == pytest.approx(0.40383, abs=1e-5) and hi == pytest.approx(0.59617, abs=1e-5)
    study = parse_study(_study())
    rng = np.random.default_rng(0)
    x = rng.uniform(size=40)
    table = pd.DataFrame({"status": "ok", "plant.derivative_scale.l_beta": x, "plant.derivative_scale.n_dr": rng.uniform(size=40),
                          **{f"{k}_{o}_deg": x ** 3 if o == "phi" else rng.uniform(size=40)
                             for k in ("e_max", "e_rms") for o in ("theta", "beta", "phi")}})
    top = sensitivities(study, table).iloc[0]
    assert top["parameter"] == "plant.derivative_scale.l_beta" and top["metric"].endswith("_phi_deg") and top["rho"] == 1.0


@pytest.mark.slow
def test_the_worst_runs_are_kept_by_their_workers_not_flown_again(tmp_path, monkeypatch):
    """--save-runs worst: the most severe runs' folders come from the workers that flew them (the client flies
    none); their histories are those of the runs themselves; a resumed study, whose runs were flown by an earlier
    invocation, flies only its worst runs again."""
    import jsb_npc.studies.engine as engine
    from jsb_npc.runs.reading import load_run
    from jsb_npc.studies.summary import severity

    flown_here = []
    real = engine.fly_one
    monkeypatch.setattr(engine, "fly_one", lambda scenario: flown_here.append(1) or real(scenario))
    study = parse_study(_study())
    outcome = run_study(study, tmp_path, workers=2, save_runs="worst", verbose=False, summary=False)
    assert flown_here == [] and len(outcome.worst) == engine.WORST_KEPT
    table = load_study(outcome.folder)
    ranked = sorted(table.to_dict("records"), key=lambda row: (-severity(study, row), row["id"]))
    assert [i for i, _ in outcome.worst] == [row["id"] for row in ranked[:engine.WORST_KEPT]]
    run_id, result = outcome.worst[0]
    scenario = next(r.scenario for r in study.runs if r.id == run_id)
    np.testing.assert_array_equal(result.data, real(dict(scenario)).data)
    assert load_run(outcome.folder / "worst" / run_id).status == result.status
    again = run_study(study, tmp_path, workers=2, save_runs="worst", verbose=False, summary=False)
    assert len(flown_here) == engine.WORST_KEPT and [i for i, _ in again.worst] == [i for i, _ in outcome.worst]


@pytest.mark.slow
def test_a_study_on_a_local_cluster_streams_resumes_and_reruns_bit_for_bit(tmp_path, capsys, in_process_cluster):
    study = parse_study(_study())
    outcome = run_study(study, tmp_path, workers=2, verbose=True)
    folder, missing = outcome.folder, outcome.missing
    assert outcome.flown == 8 and outcome.flying_s > 0
    assert missing == 0
    table = load_study(folder)
    assert len(table) == 8 and table["id"].is_unique and set(table["id"]) == {r.id for r in study.runs}
    assert {"plant.derivative_scale.l_beta", "controller.scheduled", "e_max_phi_deg", "pass", "status"} <= set(table)
    assert len(list((folder / RUNS_DIR).glob("part-*.parquet"))) >= 2  # the first batch's part at once, then the rest
    for name in ("summary.md", "summary.html", "figures/ecdf_e_max.png", "figures/pass_rate.png"):
        assert (folder / name).is_file(), name
    assert "Wilson" in (folder / "summary.md").read_text()
    # the run's scenario from the study folder (load_study(...).scenario(id)) gives the same metrics bit for bit
    row = table.iloc[5]
    again = metrics_row(run_scenario(table.scenario(row["id"])))
    for key, value in again.items():
        if key != "wall_s":
            assert row[key] == value or (pd.isna(row[key]) and pd.isna(value)), key
    capsys.readouterr()
    run_study(study, tmp_path, workers=2)
    assert "resumed: 8 of 8 done, 0 to go" in capsys.readouterr().out
    assert len(load_study(folder)) == 8


def _children(pid: int) -> set[int]:
    found = set()
    for task in Path(f"/proc/{pid}/task").glob("*"):
        try:
            found |= {int(c) for c in (task / "children").read_text().split()}
        except OSError:
            pass
    return found | {g for c in found for g in _children(c)}


def _alive(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().split(") ")[1][0] != "Z"
    except (OSError, IndexError):
        return False


def _wait_for_parts(folder: Path, n: int, process, timeout: float = 60.0) -> None:
    deadline = time.time() + timeout
    while len(list((folder / RUNS_DIR).glob("part-*.parquet"))) < n:
        assert process.poll() is None, process.communicate()
        assert time.time() < deadline, "no batch finished"
        time.sleep(0.05)


def _write(tmp_path, runs: int) -> Path:
    path = tmp_path / "s.toml"
    path.write_text(f'name = "k"\nbase = "A1.2"\nplant = "jsbsim"\nsamples = {runs}\nbatch = 1\nset = ["duration_s=0.5"]\n'
                    '[random]\n"plant.derivative_scale.l_beta" = { uniform = [0.9, 1.1] }\n')
    return path


#: set in this process before a local cluster starts: a forked worker has it, a spawned one imports this module anew
FORK_MARK: str | None = None


def _forked(mark: str) -> bool:
    return sys.modules[__name__].FORK_MARK == mark


def _death_signal() -> int:
    """The signal the kernel sends this process when the thread that started it dies (prctl PR_GET_PDEATHSIG)."""
    import ctypes

    sig = ctypes.c_int(0)
    ctypes.CDLL(None, use_errno=True).prctl(2, ctypes.byref(sig))
    return sig.value


@pytest.mark.slow
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="workers are forked on Linux only")
def test_the_local_clusters_workers_run_without_the_profiler_restarted_ones_too(monkeypatch, tmp_path):
    """Dask's worker profiler takes the GIL from a run every 10 ms (45 % slower runs, measured): the local cluster's
    workers have none, nor has a worker that its nanny starts again after a crash or a restart. All are forked
    (they hold what this process set before) and die with this process (SIGKILL from the kernel: a forked worker
    holds the other's end of Dask's keep-alive pipe, which let two outlive a killed command), and Dask's start method
    is its own again once they run."""
    import dask
    from dask.distributed import Client

    from jsb_npc.studies.engine import local_cluster
    from jsb_npc.studies.local_nanny import START_METHOD

    def profiling(dask_worker) -> bool:
        return "profile" in dask_worker.periodic_callbacks

    def preloaded(dask_worker) -> bool:
        return getattr(dask_worker, "users_preload_ran", False)

    mark = os.urandom(8).hex()
    monkeypatch.setattr(sys.modules[__name__], "FORK_MARK", mark)
    users = tmp_path / "users_preload.py"  # a preload of the user's Dask configuration runs as well as ours
    users.write_text("def dask_setup(worker):\n    worker.users_preload_ran = True\n")
    before = dask.config.get(START_METHOD)
    with dask.config.set({"distributed.worker.preload": [str(users)]}):
        cluster = local_cluster(2)
    client = Client(cluster, set_as_default=False, timeout="30s")
    try:
        assert list(client.run(_forked, mark).values()) == [True, True]
        assert list(client.run(_death_signal).values()) == [signal.SIGKILL] * 2
        assert list(client.run(preloaded).values()) == [True, True]
        assert dask.config.get(START_METHOD) == before
        cluster.scale(1)
        deadline = time.monotonic() + 60
        while len(client.scheduler_info()["workers"]) != 1 and time.monotonic() < deadline:
            time.sleep(0.1)
        assert len(client.scheduler_info()["workers"]) == 1
        assert list(client.run(profiling).values()) == [False]
        first = set(client.scheduler_info()["workers"])
        with pytest.raises(Exception):  # the worker dies; its nanny starts another
            client.run(lambda: os._exit(1))
        deadline = time.monotonic() + 60
        while set(client.scheduler_info()["workers"]) in (first, set()) and time.monotonic() < deadline:
            time.sleep(0.2)
        client.wait_for_workers(1, timeout=60)
        assert set(client.scheduler_info()["workers"]) != first
        assert list(client.run(profiling).values()) == [False]
        client.restart(timeout="60s")
        assert list(client.run(profiling).values()) == [False]
        assert list(client.run(_forked, mark).values()) == [True]
        assert list(client.run(_death_signal).values()) == [signal.SIGKILL]
        assert list(client.run(preloaded).values()) == [True]
        assert dask.config.get(START_METHOD) == before
    finally:
        client.close()
        cluster.close()


def test_the_start_method_a_user_names_in_dasks_configuration_is_kept(monkeypatch):
    import dask

    from jsb_npc.studies.local_nanny import START_METHOD, worker_start_method

    monkeypatch.delenv("DASK_DISTRIBUTED__WORKER__MULTIPROCESSING_METHOD", raising=False)
    named = dask.config.get(START_METHOD, default=None, config=dask.config.collect())  # a Dask YAML of this machine
    expected = "fork" if sys.platform.startswith("linux") and named is None else dask.config.get(START_METHOD)
    assert worker_start_method() == expected
    monkeypatch.setenv("DASK_DISTRIBUTED__WORKER__MULTIPROCESSING_METHOD", "spawn")  # Dask's default, named
    assert worker_start_method() == "spawn"
    monkeypatch.delenv("DASK_DISTRIBUTED__WORKER__MULTIPROCESSING_METHOD")
    with dask.config.set({START_METHOD: "forkserver"}):
        assert worker_start_method() == "forkserver"
    assert worker_start_method() == expected


@pytest.mark.slow
def test_a_killed_client_takes_its_workers_and_the_rerun_resumes(tmp_path):
    study = _write(tmp_path, 24)
    client = subprocess.Popen(JSB_NPC + ["study", str(study), "--out", str(tmp_path), "--workers", "2"],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=tmp_path)
    _wait_for_parts(tmp_path / "k", 1, client)  # the first batch's part: written at once
    workers = _children(client.pid)
    client.send_signal(signal.SIGKILL)
    client.communicate(timeout=30)
    deadline = time.time() + 20
    while any(_alive(p) for p in workers) and time.time() < deadline:
        time.sleep(0.1)
    assert not any(_alive(p) for p in workers), "workers outlived their client"
    kept = len(load_study(tmp_path / "k"))
    assert 1 <= kept < 24
    done = subprocess.run(JSB_NPC + ["study", str(study), "--out", str(tmp_path), "--workers", "1"], cwd=tmp_path,
                          capture_output=True, text=True, timeout=120)  # one worker is enough to resume
    assert done.returncode == 0, done.stderr
    assert f"resumed: {kept} of 24 done, {24 - kept} to go" in done.stdout
    table = load_study(tmp_path / "k")
    assert len(table) == 24 and table["id"].is_unique


@pytest.mark.slow
@pytest.mark.parametrize("after_s", [0.0, 0.4])
def test_ctrl_c_in_a_terminal_stops_a_study_in_one_line(tmp_path, after_s):
    """A terminal's Ctrl-C reaches every process of the command: the local workers printed a KeyboardInterrupt
    traceback each, and one pressed while the cluster started left Dask's exit hook an assertion's traceback. SIGINT
    to the process group as the cluster starts (after_s = 0 once it is asked for), and once the runs fly: exit 130,
    one line, no traceback, no worker left."""
    study = _write(tmp_path, 400)
    client = subprocess.Popen(JSB_NPC + ["study", str(study), "--out", str(tmp_path), "--workers", "2"],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=tmp_path,
                              start_new_session=True)
    deadline = time.time() + 60
    while not _children(client.pid) and time.time() < deadline:  # the first worker forked: the cluster starts
        time.sleep(0.01)
    if after_s:
        _wait_for_parts(tmp_path / "k", 1, client)
        time.sleep(after_s)
    workers = _children(client.pid)
    os.killpg(client.pid, signal.SIGINT)
    out, err = client.communicate(timeout=60)
    assert client.returncode == 130 and "Traceback" not in out + err, err
    assert err.strip().splitlines()[-1] == "jsb-npc: interrupted"
    deadline = time.time() + 20
    while any(_alive(p) for p in workers) and time.time() < deadline:
        time.sleep(0.1)
    assert not any(_alive(p) for p in workers), "workers outlived their client"


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.slow
def test_a_scheduler_and_two_worker_processes_one_killed_mid_study(tmp_path):
    """As a user would: `dask scheduler` and two `dask worker` processes; one worker is killed after the first
    batch is stored; the study finishes on the other with every run stored once."""
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    env = {**os.environ, "DASK_DISTRIBUTED__LOGGING__DISTRIBUTED": "error"}
    processes = [subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1",
                                   "--port", str(port), "--no-dashboard"],
                                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env, cwd=tmp_path)]
    try:
        for _ in range(2):
            processes.append(subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_worker", address, "--nthreads", "1",
                                               "--no-nanny", "--host", "127.0.0.1", "--no-dashboard"],
                                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env,
                                              cwd=tmp_path))
        study = _write(tmp_path, 14)
        client = subprocess.Popen(JSB_NPC + ["study", str(study), "--out", str(tmp_path), "--scheduler", address],
                                  stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=tmp_path)
        _wait_for_parts(tmp_path / "k", 1, client, timeout=90)  # the first batch stored (its part: at once)
        processes[1].send_signal(signal.SIGKILL)
        out, err = client.communicate(timeout=120)
        assert client.returncode == 0, err
        parts = [pd.read_parquet(p) for p in (tmp_path / "k" / RUNS_DIR).glob("part-*.parquet")]
        raw = pd.concat(parts)
        assert len(raw) == 14 and raw["id"].is_unique  # no duplicate rows, none lost
        assert "14 of 14 runs" in out
    finally:
        for p in processes:
            p.kill()
            p.wait(timeout=30)


@pytest.mark.parametrize("args, words", [
    (["--out", "/proc/self/jsb-npc-test"], "cannot be written"),
    (["--out", "afile"], "is a file, not a folder"),
    (["--workers", "0"], "--workers 0: expected a whole number"),
    (["--scheduler", "nowhere"], "--scheduler 'nowhere': expected a scheduler address"),
    (["--scheduler", "tcp://127.0.0.1:9", "--workers", "2"], "give one"),
])
def test_bad_options_are_one_line_before_anything_is_written(tmp_path, capsys, args, words):
    from jsb_npc.cli import main

    (tmp_path / "afile").write_text("x")
    study = _write(tmp_path, 2)
    before = sorted(p.name for p in tmp_path.iterdir())
    cwd = os.getcwd()
    os.chdir(tmp_path)
    try:
        assert main(["study", str(study), *[a if a != "afile" else str(tmp_path / "afile") for a in args]]) == 2
    finally:
        os.chdir(cwd)
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and words in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == before


@pytest.mark.slow
def test_a_study_varies_the_cg_and_the_mass_of_jsbsim_full(tmp_path, in_process_cluster):
    """plant.cg_offset_in.aft as a grid axis and plant.mass_scale as a random variable: every run's scenario carries its
    values (the CG the same at every sample, the mass the same at every grid point), a draw past the allowed range
    refuses the study in one line, and a local cluster flies the 4 runs (0.2 s each) into one row per run."""
    raw = {"name": "cg-mass", "base": "A1.2", "plant": "jsbsim-full", "samples": 2, "seed": 3, "set": ["duration_s=0.2"],
           "grid": {"plant.cg_offset_in.aft": [0.0, 6.0]}, "random": {"plant.mass_scale": {"uniform": [0.8, 1.2]}}}
    study = parse_study(raw)
    by = {(r.grid_point, r.sample): r.scenario["plant"] for r in study.runs}
    assert by[(1, 0)]["cg_offset_in"] == {"aft": 6.0} and "cg_offset_in" not in by[(0, 0)]
    assert by[(0, 1)]["mass_scale"] == by[(1, 1)]["mass_scale"] != by[(0, 0)]["mass_scale"]
    with pytest.raises(StudyError, match="plant.mass_scale: .* is out of range; allowed 0.5..2") as caught:
        parse_study({**raw, "random": {"plant.mass_scale": {"normal": [1.0, 1.0]}}, "samples": 20})
    assert "\n" not in str(caught.value)
    outcome = run_study(study, tmp_path, workers=1, verbose=False, summary=False)
    folder, missing = outcome.folder, outcome.missing
    table = load_study(folder)
    assert missing == 0 and len(table) == 4 and set(table["status"]) == {"ok"}
    assert sorted(table["plant.cg_offset_in.aft"]) == [0.0, 0.0, 6.0, 6.0]


def test_the_summary_prints_varied_values_to_four_significant_digits():
    from jsb_npc.studies.summary import parameter_text

    assert parameter_text(1.0123456789012345) == "1.012" and parameter_text(np.float64(0.000123456)) == "0.0001235"
    assert parameter_text(True) == "True" and parameter_text("speed-hold") == "speed-hold" and parameter_text(3) == "3"


def test_the_documented_study_file_is_valid_as_written(tmp_path):
    """The study file of docs/studies.md parses and resolves every run (it used a key its plant refused)."""
    import re

    text = (Path(__file__).parents[1] / "docs" / "studies.md").read_text()
    block = re.search(r"```toml\n(name = \"a12-uncertain\".*?)```", text, re.S).group(1)
    (tmp_path / "s.toml").write_text(block)
    from jsb_npc.studies.spec import load_study_file

    study = load_study_file(tmp_path / "s.toml")
    assert len(study.runs) == 6 * 50 and study.base.plant.model == "jsbsim-full"


@pytest.mark.slow
def test_the_shipped_example_study_fills_every_section(tmp_path, capsys, in_process_cluster):
    """`jsb-npc study example` as the README writes it: every section of the summary, both figures of the random
    parameters, some runs passing and some not."""
    from jsb_npc.cli import main

    assert main(["study", "example", "--out", str(tmp_path), "--workers", "2"]) == 0
    text = (tmp_path / "example" / "summary.md").read_text()
    for heading in ("## Pass rate per grid point", "## Worst runs", "## Sensitivity to the random parameters",
                    "## Figures", "e_max against the most influential parameters"):
        assert heading in text, heading
    table = load_study(tmp_path / "example")
    assert len(table) == 40 and 0 < table["pass"].sum() < 40
    capsys.readouterr()


@pytest.mark.slow
def test_a_summary_says_why_a_section_is_missing(tmp_path):
    from jsb_npc.studies.summary import write_summary

    study = parse_study(_study(random={}))
    table = pd.DataFrame({"id": ["a"], "status": ["diverged"], "pass": [False], "grid_point": [0],
                          "controller.scheduled": [False], **{f"e_max_{o}_deg": [9.0] for o in study.outputs}})
    paths = write_summary(study, table, tmp_path, flown=1, wall_s=1.0, workers=1)
    assert "None: the study has no [random] keys." in paths["markdown"].read_text()


def _summary_of(study, tmp_path, passing) -> str:
    """summary.md of `study` over made-up rows, run i passing when passing(i) (a certificate on every run); the
    figures are left out (a missing e_max: nothing to draw but the pass-rate map)."""
    from jsb_npc.studies.summary import write_summary

    rows = [{"id": r.id, "grid_point": r.grid_point, "sample": r.sample, "seed": r.seed, **r.parameters,
             "status": "ok", "detail": "", "pass": passing(i), "certificate_gamma0_max": 0.5 if passing(i) else 2.0,
             **{f"e_max_{o}_deg": np.nan for o in study.outputs}} for i, r in enumerate(study.runs)]
    return write_summary(study, pd.DataFrame(rows), tmp_path, flown=len(rows), wall_s=1.0, workers=1)["markdown"].read_text()


def test_a_sweep_has_counts_but_no_interval_or_reliability(tmp_path):
    """A study without [random] keys and one sample per grid point (the shipped alpha-limit) is a sweep, not a
    random sample: its summary gave "Reliability demonstrated at 95 % confidence" and Wilson intervals for single
    deterministic runs. It keeps the counts and says why there are no intervals."""
    from jsb_npc.studies.spec import load_study_file
    from jsb_npc.studies.summary import NOT_A_SAMPLE, is_random_sample

    study = load_study_file("alpha-limit")
    assert not is_random_sample(study)
    text = _summary_of(study, tmp_path, lambda i: i % 4 != 0)
    passed = sum(i % 4 != 0 for i in range(len(study)))
    assert f"Passed: {passed} of {len(study)} (" in text
    assert f"## Reliability\n\nNone: {NOT_A_SAMPLE}." in text
    for statistic in ("Wilson", "Clopper", "confidence", "interval"):
        assert statistic not in text.replace(NOT_A_SAMPLE, ""), statistic
    assert "| runs | passed | pass rate (%) |" in text  # the per-grid-point counts stay


@pytest.mark.parametrize("extra", [{}, {"random": {}, "set": SHORT + ["sensors.p.noise_dps=0.5"]}],
                         ids=["random keys", "several noisy samples"])
def test_a_random_sample_keeps_its_intervals_and_reliability(tmp_path, extra):
    """With [random] keys, or several samples per grid point whose seeds act (sensor noise here), the runs are
    random trials; several samples with nothing for the seed to change are one run flown again, not a sample."""
    from jsb_npc.studies.summary import NOT_A_SAMPLE, is_random_sample

    assert not is_random_sample(parse_study(_study(random={})))  # 4 samples, no noise, no turbulence: identical
    study = parse_study(_study(**extra))
    assert is_random_sample(study)
    text = _summary_of(study, tmp_path, lambda i: i % 4 != 0)
    for statistic in ("95 % Wilson interval", "Clopper-Pearson", "Reliability demonstrated at 95 % confidence",
                      "95 % interval (%)"):
        assert statistic in text, statistic
    assert NOT_A_SAMPLE not in text


@pytest.mark.slow
def test_the_end_to_end_rate_counts_the_summary(tmp_path, capsys, monkeypatch, in_process_cluster):
    """The study's last line gave runs/s "end to end" over the time before the summary, whose figures can be most of
    the wall (1000 runs: "385 runs/s end to end" in 11.9 s). A summary that takes a second must show in it; the
    summary itself says the time before it (it cannot count its own)."""
    import re

    import jsb_npc.studies.summary as summary

    write = summary.write_summary
    pause = 1.0

    def slow_summary(*args, **kwargs):
        time.sleep(pause)
        return write(*args, **kwargs)

    monkeypatch.setattr(summary, "write_summary", slow_summary)
    study = parse_study({"name": "e2e", "base": "A1.2", "samples": 2, "seed": 1, "set": ["duration_s=0.2"],
                         "random": {"plant.derivative_scale.l_beta": {"uniform": [0.9, 1.1]}}})
    started = time.perf_counter()
    outcome = run_study(study, tmp_path, workers=1)
    elapsed = time.perf_counter() - started
    line = capsys.readouterr().out.strip().splitlines()[-1]
    match = re.search(r"(\d+) flown in ([0-9.]+) s \(([0-9.]+) runs/s on 1 worker while flying, ([0-9.]+) end to end"
                      r"(?:, the summary ([0-9.]+) s of it)?\)", line)
    assert match, line
    flown, wall, rate = int(match[1]), float(match[2]), float(match[4])
    assert flown == outcome.flown == 2
    assert pause <= wall <= elapsed + 0.05, line
    assert match[5] and float(match[5]) >= pause - 0.05, line
    assert rate == pytest.approx(flown / wall, rel=0.1) and rate <= flown / pause
    said = float(re.search(r"flown now in ([0-9.]+) s \(before this summary\)",
                           (outcome.folder / "summary.md").read_text())[1])
    assert said <= wall - pause + 0.05


@pytest.mark.parametrize("processes", [False, True])
def test_a_study_leaves_no_dask_scratch_space_in_tmpdir(tmp_path, monkeypatch, processes):
    """The workers' scratch space (Dask's TMPDIR/dask-scratch-space, with its lock files) lives in a folder of the
    study's own and is gone after it, with thread and with process workers."""
    from jsb_npc.studies import engine

    temporary = tmp_path / "tmp"
    temporary.mkdir()
    monkeypatch.setenv("TMPDIR", str(temporary))
    monkeypatch.setattr(tempfile, "tempdir", None)  # read TMPDIR again
    make = engine.local_cluster
    monkeypatch.setattr(engine, "local_cluster", lambda n, **kwargs: make(1, processes=processes, **kwargs))
    study = parse_study(_study(samples=1, random={}))
    assert run_study(study, tmp_path / "out", verbose=False, summary=False).flown == 2
    assert list(temporary.iterdir()) == []
    import dask

    missing = tmp_path / "not" / "yet"  # a Dask temporary-directory not made yet is made, and left empty
    with dask.config.set({"temporary-directory": str(missing)}):
        assert run_study(study, tmp_path / "again", verbose=False, summary=False).flown == 2
    assert list(missing.iterdir()) == [] and list(temporary.iterdir()) == []
