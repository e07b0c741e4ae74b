"""Every bad input, fault and damaged run folder ends cleanly: one line and exit 2 for bad input, a status
with its history for a run that goes wrong, nothing lost or left half-written."""

from __future__ import annotations

import json
import multiprocessing
import os
import subprocess
import sys
import time

import numpy as np
import pytest

from jsb_npc import load_case, load_run, run_scenario
from jsb_npc.atomic import atomic_directory
from jsb_npc.cli import main
from jsb_npc.runs.output import RunFolderError
from jsb_npc.toml_io import dumps_toml


def one_error_line(capsys, *words):
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("jsb-npc: error: ") and "Traceback" not in err, err
    for word in words:
        assert word in err, err
    return err


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    out = tmp_path_factory.mktemp("saved")
    return run_scenario(load_case("A1.2").with_overrides(["duration_s=0.2"])).save(out, figure=False)


@pytest.mark.parametrize("make_out, words", [
    (lambda p: (p / "file").write_text("x") and p / "file", ["is a file, not a folder"]),
    (lambda p: (p / "file").write_text("x") and p / "file" / "sub", ["/file' is a file, not a folder"]),
    (lambda p: p / ("x" * 300), ["cannot be written", "File name too long"]),
    (lambda p: p / "new" / ("x" * 300), ["cannot be written", "File name too long"]),  # new/ made, then removed
    (lambda p: (p / "dangling").symlink_to(p / "nowhere") or p / "dangling", ["is a broken symbolic link"]),
    (lambda p: "/proc/self/jsb-npc-test", ["cannot be written"]),
])
@pytest.mark.parametrize("command", [["run", "A1.2", "--set", "duration_s=0.1"], ["reproduce", "--cases", "A1.2"],
                                     ["robustness", "--quick"]])
def test_an_unwritable_output_folder_is_one_line_before_any_run(tmp_path, capsys, make_out, words, command):
    out = make_out(tmp_path)
    before = sorted(p.name for p in tmp_path.iterdir())
    assert main([*command, "--out", str(out)]) == 2
    one_error_line(capsys, *words)
    assert sorted(p.name for p in tmp_path.iterdir()) == before


@pytest.mark.slow
@pytest.mark.parametrize("command, suffix", [(["export", "--format", "csv"], "x.csv"), (["compare"], "x.png")])
def test_export_and_compare_onto_a_directory_are_one_line(saved, tmp_path, capsys, command, suffix):
    (tmp_path / suffix).mkdir()
    args = [command[0], str(saved), *command[1:], "--out", str(tmp_path / suffix)]
    assert main(args) == 2
    one_error_line(capsys, suffix)
    assert sorted(p.name for p in tmp_path.iterdir()) == [suffix] and not any((tmp_path / suffix).iterdir())


def _damage(folder, how):
    history = folder / "history.csv"
    text = history.read_text()
    if how == "empty history":
        history.write_text("")
    elif how == "ragged rows":
        history.write_text(text + "1,2,3\n" + "4," * 40 + "5\n")
    elif how == "truncated mid-row":
        history.write_text(text[: len(text) - 20])
    elif how == "truncated rows":
        history.write_text("\n".join(text.splitlines()[:-3]) + "\n")
    elif how == "text row":
        lines = text.splitlines()
        history.write_text("\n".join(lines[:5] + ["a," * (lines[0].count(",")) + "b"] + lines[6:]) + "\n")
    elif how == "no t_s column":
        history.write_text(text.replace("t_s,", "time,", 1))
    elif how == "bad metrics":
        (folder / "metrics.json").write_text("{not json")
    elif how == "metrics not an object":
        (folder / "metrics.json").write_text("[1, 2]")
    elif how == "bad scenario":
        (folder / "scenario.toml").write_text("name = \n")
    elif how == "bad meta":
        (folder / "meta.json").write_bytes(b"\xff\xfe{")
    elif how == "no meta":
        (folder / "meta.json").unlink()
    elif how in ("a short row", "a row of one field"):
        lines = text.splitlines()
        short = ",".join(lines[5].split(",")[:5]) if how == "a short row" else "1.0"
        history.write_text("\n".join(lines[:5] + [short] + lines[6:]) + "\n")
    elif how.startswith("t_s"):
        lines = text.splitlines()
        first = {"t_s infinite": "1e999", "t_s NaN": "", "t_s not increasing": "0.0"}[how]
        lines[4] = first + lines[4][lines[4].index(","):]
        history.write_text("\n".join(lines) + "\n")
    elif how == "200,000 columns":
        history.write_text(",".join(f"c{i}" for i in range(200_000)) + "\n" + "1.0\n")
    elif how == "a sparse 1-GiB metrics.json":
        with open(folder / "metrics.json", "r+b") as handle:
            handle.truncate(2**30)
    elif how == "a sparse 2-GiB history":
        with open(history, "r+b") as handle:
            handle.truncate(2**31)


DAMAGES = ["empty history", "ragged rows", "truncated mid-row", "truncated rows", "text row", "no t_s column",
           "bad metrics", "metrics not an object", "bad scenario", "bad meta", "no meta", "a short row", "a row of one field",
           "t_s infinite", "t_s NaN", "t_s not increasing", "200,000 columns", "a sparse 1-GiB metrics.json",
           "a sparse 2-GiB history"]


@pytest.mark.parametrize("how", DAMAGES)
def test_a_damaged_run_folder_is_one_line_naming_the_file(tmp_path, capsys, how):
    folder = run_scenario(load_case("A1.2").with_overrides(["duration_s=0.1"])).save(tmp_path, figure=False)
    _damage(folder, how)
    with pytest.raises(RunFolderError) as info:
        load_run(folder)
    assert str(folder) in str(info.value) and "\n" not in str(info.value)
    words = {"a short row": "ragged rows", "a row of one field": "ragged rows", "t_s infinite": "finite and increasing",
             "t_s NaN": "finite and increasing", "t_s not increasing": "finite and increasing",
             "200,000 columns": "more than 1000 columns", "a sparse 1-GiB metrics.json": "1024 MiB, larger than",
             "a sparse 2-GiB history": "2048 MiB, larger than"}.get(how, "")
    assert words in str(info.value)
    assert main(["export", str(folder), "--format", "json"]) == 2
    one_error_line(capsys)
    assert not (folder / "export.json").exists()


@pytest.mark.slow
def test_a_run_that_departs_at_t0_keeps_its_one_row_and_figure(tmp_path, capsys):
    assert main(["run", "A1.2", "--set", "initial.alpha_deg=70", "--out", str(tmp_path), "--name", "x"]) == 1
    assert "status diverged (t = 0.000 s: |alpha| = 70.0 deg" in capsys.readouterr().out
    run = load_run(tmp_path / "x-paper")
    assert run.data.shape[0] == 1 and run.status == "diverged" and (tmp_path / "x-paper" / "history.png").is_file()


@pytest.mark.slow
def test_tracking_lost_is_a_status_with_its_history(tmp_path):
    lost = run_scenario(load_case("A1.1").with_overrides(["tracking.lost_error_deg=1.0"]))
    assert lost.status == "tracking_lost" and "beta error" in lost.detail and lost.data.shape[0] == 10001
    # the detail names when the bound was first crossed (what a reader asks), then the largest error; both judged
    # from the default t = 1 s
    t = lost.column("t")
    judged = t >= 1.0
    errors = {o: np.degrees(np.abs(lost.column(f"{o}_err")))[judged] for o in ("theta", "beta", "phi")}
    first = {o: t[judged][np.argmax(e > 1.0)] for o, e in errors.items() if (e > 1.0).any()}
    name = min(first, key=first.get)
    assert lost.detail.startswith(f"|{name} error| beyond 1 deg from t = {first[name]:.2f} s (largest: |beta error| ")
    peak_t = t[judged][np.argmax(errors["beta"])]
    assert f"deg at t = {peak_t:.2f} s;" in lost.detail and peak_t > first[name]
    assert run_scenario(load_case("A1.1")).status == "ok"  # A1.1 stays within the 5-deg default
    # A1.4 starts 3 deg off: judged from t = 0 it is lost at 2.5 deg, from the default t = 1 s it tracks
    assert run_scenario(load_case("A1.4").with_overrides(["tracking.lost_error_deg=2.5", "tracking.from_s=0"])).status \
        == "tracking_lost"
    assert run_scenario(load_case("A1.4").with_overrides(["tracking.lost_error_deg=2.5"])).status == "ok"
    capsys_free = main(["run", "A1.1", "--set", "tracking.lost_error_deg=1", "--out", str(tmp_path), "--name", "x"])
    assert capsys_free == 1


@pytest.mark.slow
def test_a_broken_pipe_ends_quietly():
    """`jsb-npc cases | head -1`: the reader has gone before the listing is written (closed before the child has
    even imported the package)."""
    proc = subprocess.Popen([sys.executable, "-m", "jsb_npc", "cases"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            cwd=os.path.dirname(os.devnull))
    proc.stdout.close()
    stderr = proc.stderr.read().decode()
    assert proc.wait(timeout=60) == 0 and stderr == ""


def test_a_failed_writer_leaves_the_old_folder_and_no_temporary(tmp_path):
    target = tmp_path / "run"
    with atomic_directory(target) as tmp:
        (tmp / "a.txt").write_text("old")
    with pytest.raises(RuntimeError):
        with atomic_directory(target) as tmp:
            (tmp / "a.txt").write_text("new, half written")
            raise RuntimeError("killed")
    assert (target / "a.txt").read_text() == "old" and sorted(p.name for p in tmp_path.iterdir()) == ["run"]


def test_a_killed_writers_temporary_folder_is_cleaned_by_the_next_writer(tmp_path):
    child = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    dead_pid = int(child.stdout)  # a process that has ended
    stale = tmp_path / f".run.{dead_pid}.abcd.tmp"
    stale.mkdir()
    (stale / "history.csv").write_text("partial")
    live = tmp_path / f".run.{os.getpid()}.live.tmp"  # a writer still running (this process): left alone
    live.mkdir()
    with atomic_directory(tmp_path / "run") as tmp:
        (tmp / "a.txt").write_text("x")
    assert not stale.exists() and live.exists()


def _write_many(args):
    target, tag = args
    for i in range(15):
        with atomic_directory(target) as tmp:
            for name in ("a", "b", "c"):
                (tmp / name).write_text(f"{tag}-{i}")
    return tag


def test_concurrent_writers_leave_one_whole_folder(tmp_path):
    target = tmp_path / "run"
    with multiprocessing.get_context("fork").Pool(2) as pool:
        assert sorted(pool.map(_write_many, [(target, "x"), (target, "y")])) == ["x", "y"]
    contents = {(target / n).read_text() for n in ("a", "b", "c")}
    assert len(contents) == 1 and contents.pop().endswith("-14")  # one writer's last, complete folder
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]


def test_json_of_a_run_reads_back(saved):
    assert json.loads((saved / "metrics.json").read_text())["status"] == "ok"
    assert np.isfinite(load_run(saved).data).all()


@pytest.mark.slow
def test_robustness_resumes_from_the_study_it_streams(tmp_path, capsys, in_process_cluster):
    """A rerun of the grid flies nothing already stored (the study's Parquet parts) and gives the same table; a
    part lost (as when a study is killed before a batch lands) is flown again, alone."""
    import pandas as pd

    from jsb_npc.studies.robustness import robustness

    def table():
        return pd.read_csv(tmp_path / "robustness-quick" / "robustness.csv").drop(columns="wall_s")

    robustness(tmp_path, quick=True, extra=["duration_s=0.5"], jobs=1, verbose=False)
    before = table()
    parts = sorted((tmp_path / "robustness-quick-runs" / "runs").glob("part-*.parquet"))
    lost = len(pd.read_parquet(parts[0]))
    parts[0].unlink()
    capsys.readouterr()
    robustness(tmp_path, quick=True, extra=["duration_s=0.5"], jobs=1, verbose=True)
    out = capsys.readouterr().out
    assert f"resumed: {8 - lost} of 8 done, {lost} to go" in out
    pd.testing.assert_frame_equal(table(), before)
    import re

    printed = re.search(r"robustness: 8 runs \([^)]*\) in ([\d.]+) s", out).group(1)
    assert f"in {printed} s." in (tmp_path / "robustness-quick" / "robustness.md").read_text()  # the same duration
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


def test_workers_die_with_their_parent(tmp_path):
    script = tmp_path / "parent.py"
    script.write_text(
        "import os, time\n"
        "from jsb_npc.studies.pool import run_in_processes\n"
        "def work(x):\n"
        "    os.write(1, f'{os.getpid()}\\n'.encode())  # one write: the two workers' lines cannot interleave\n"
        "    time.sleep(60)\n"
        "list(run_in_processes(work, [1, 2], jobs=2, progress=False))\n")
    parent = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                              cwd=tmp_path)
    lines = [parent.stdout.readline() for _ in range(2)]
    assert all(line.strip().isdigit() for line in lines), (lines, parent.stderr.read() if parent.poll() is not None else "")
    workers = [int(line) for line in lines]
    parent.kill()  # kill -9: no clean-up in the parent
    parent.wait(timeout=10)
    import time

    deadline = time.monotonic() + 10
    alive = workers
    while alive and time.monotonic() < deadline:
        time.sleep(0.1)
        alive = [pid for pid in workers if os.path.exists(f"/proc/{pid}") and "Z" not in
                 open(f"/proc/{pid}/stat").read().split()[2]]
    assert alive == []


@pytest.mark.parametrize("jobs", [1, 2])
def test_the_progress_bar_ends_full_when_zip_stops_at_the_last_item(jobs, monkeypatch):
    """reproduce zips its items with the pool's results, so the last result is never asked past: the bar must count
    it before yielding it (it ended at 16/17), in the unit it is given."""
    import jsb_npc.studies.pool as pool

    bars = []

    class Bar:
        def __init__(self, total, unit, **_):
            self.total, self.unit, self.n = total, unit, 0
            bars.append(self)

        def update(self):
            self.n += 1

        def close(self):
            pass

    monkeypatch.setattr(pool, "tqdm", Bar)
    items = list(range(5))
    assert dict(zip(items, pool.run_in_processes(abs, items, jobs=jobs, unit="task"))) == {i: i for i in items}
    assert (bars[0].n, bars[0].total, bars[0].unit) == (5, 5, "task")


@pytest.mark.parametrize("damage", ["not a number", "NaN", "infinity", "a plausible wrong value", "random bytes", "empty"])
def test_a_damaged_trim_cache_entry_is_solved_again_never_used(damage, tmp_path, monkeypatch):
    import dataclasses
    import json

    from jsb_npc.plants.trim_cache import cached_on_disk, trim_cache_dir

    @dataclasses.dataclass(frozen=True)
    class Trim:
        alpha_rad: float
        throttle: float

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    solved = []

    def solve():
        solved.append(1)
        return Trim(0.0164, 0.61)

    def load(data):
        return Trim(**data)

    assert cached_on_disk(("FC2", 1.0), solve, load) == Trim(0.0164, 0.61) and len(solved) == 1
    assert cached_on_disk(("FC2", 1.0), solve, load) == Trim(0.0164, 0.61) and len(solved) == 1  # from the disk
    (entry,) = trim_cache_dir().glob("*.json")
    data = json.loads(entry.read_text())
    value = {"not a number": "x", "NaN": float("nan"), "infinity": float("inf"), "a plausible wrong value": 0.02}
    if damage in value:
        data["value"]["alpha_rad"] = value[damage]
        entry.write_text(json.dumps(data))
    else:
        entry.write_bytes(b"" if damage == "empty" else bytes(range(256)))
    assert cached_on_disk(("FC2", 1.0), solve, load) == Trim(0.0164, 0.61) and len(solved) == 2  # solved again
    assert cached_on_disk(("FC2", 1.0), solve, load) == Trim(0.0164, 0.61) and len(solved) == 2  # and replaced


@pytest.mark.slow
def test_a_users_matplotlib_settings_and_an_ascii_terminal_change_nothing(tmp_path):
    """A matplotlibrc in the current folder with text.usetex (no LaTeX here: every figure failed, and the run was
    lost with it), a mistyped MPLBACKEND (matplotlib's import failed), the C locale with a description in German,
    an ASCII-only stdout and an output path with an accent: the run is written with its figure (the files in
    UTF-8), and its line is printed with the path as given."""
    (tmp_path / "matplotlibrc").write_text("text.usetex: True\nfont.size: 60\nfigure.facecolor: black\n")
    scenario = load_case("A1.2").with_overrides(['description="Flug über München"', "duration_s=0.2"])
    (tmp_path / "u.toml").write_text(dumps_toml(scenario.to_dict()), encoding="utf-8")  # C locale: files in UTF-8
    env = {**os.environ, "MPLBACKEND": "garbage", "PYTHONIOENCODING": "ascii", "LC_ALL": "C", "PYTHONUTF8": "0",
           "PYTHONCOERCECLOCALE": "0"}
    proc = subprocess.run([sys.executable, "-m", "jsb_npc", "run", "u.toml", "--out", "é", "--name", "A1.2"],
                          cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0 and proc.stderr == "", proc.stderr
    # the path's bytes as they were given (the C locale holds them as surrogate escapes), not an escape sequence
    assert proc.stdout.count("\n") == 1 and proc.stdout.endswith("wrote é/A1.2-paper\n"), proc.stdout
    folder = tmp_path / "é" / "A1.2-paper"
    assert {p.name for p in folder.iterdir()} == {"history.csv", "history.png", "meta.json", "metrics.json",
                                                  "scenario.toml"}
    assert "München" in (folder / "scenario.toml").read_text(encoding="utf-8")
    pixel = np.asarray(__import__("PIL.Image", fromlist=["Image"]).open(folder / "history.png"))[2, 2]
    assert tuple(pixel[:3]) == (255, 255, 255)  # matplotlib's white, not the rc's black


def test_a_full_standard_output_is_named_as_such(tmp_path):
    if not os.path.exists("/dev/full"):
        pytest.skip("no /dev/full")
    with open("/dev/full", "w") as full:
        proc = subprocess.run([sys.executable, "-m", "jsb_npc", "cases"], cwd=tmp_path, stdout=full,
                              stderr=subprocess.PIPE, text=True, timeout=120)
    assert proc.returncode == 2 and proc.stderr == "jsb-npc: error: standard output: No space left on device\n"


def test_a_figure_that_cannot_be_drawn_costs_the_run_none_of_its_files(tmp_path, monkeypatch):
    result = run_scenario(load_case("A1.2").with_overrides(["duration_s=0.1"]))
    monkeypatch.setattr(type(result), "plot", lambda self, path: (_ for _ in ()).throw(RuntimeError("no\nfont")))
    with pytest.raises(RunFolderError, match=r"history.png not drawn \(RuntimeError: no font\); the run's other files "
                                             r"are written$"):
        result.save(tmp_path)
    (folder,) = tmp_path.iterdir()
    assert {p.name for p in folder.iterdir()} == {"history.csv", "meta.json", "metrics.json", "scenario.toml"}
    assert load_run(folder).data.shape == result.data.shape


def test_an_output_folder_made_by_another_command_meanwhile_is_taken(tmp_path, monkeypatch):
    """Parallel runs into one new --out: between check and mkdir another process makes the folder. Taken as it
    is (before: "... is a file, not a folder"), and not counted as this command's to remove."""
    from pathlib import Path

    from jsb_npc.runs.output import CREATED, check_output_dir

    mkdir = Path.mkdir

    def racing(self, *args, **kwargs):
        mkdir(self, *args, **kwargs)  # the other process, first
        raise FileExistsError(17, "File exists", str(self))

    monkeypatch.setattr(Path, "mkdir", racing)
    CREATED.clear()
    assert check_output_dir(tmp_path / "a" / "b") == tmp_path / "a" / "b" and (tmp_path / "a" / "b").is_dir()
    assert CREATED == []
    (tmp_path / "file").write_text("x")
    with pytest.raises(RunFolderError, match="is a file, not a folder"):
        check_output_dir(tmp_path / "file" / "c")


def test_without_a_home_nothing_is_cached_and_no_folder_named_tilde_is_made(tmp_path, monkeypatch):
    """No HOME and a user id without a passwd entry (a container run with --user): '~' stays '~'. The caches are
    then nowhere (before: a folder ./~/.cache/jsb-npc in the current one); a relative XDG_CACHE_HOME is ignored."""
    import os.path

    from jsb_npc.plants.trim_cache import cached_on_disk
    from jsb_npc.user_cache import user_cache_dir

    monkeypatch.chdir(tmp_path)
    monkeypatch.delenv("HOME", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", "relative/cache")
    monkeypatch.setattr(os.path, "expanduser", lambda path: path)
    assert user_cache_dir() is None
    solved = []
    assert cached_on_disk(("key",), lambda: solved.append(1) or {"x": 1}, dict) == {"x": 1} and solved == [1]
    assert list(tmp_path.iterdir()) == []
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "c"))
    assert user_cache_dir() == tmp_path / "c" / "jsb-npc"


def test_export_never_writes_over_a_run_folders_own_files(tmp_path, capsys):
    """--out onto this run's metrics.json or meta.json (format json), or onto another run's history.csv: one line
    each, and the files are as they were (before: the export replaced them, and load_run read the wreck)."""
    from jsb_npc.cli import main

    for name in ("a", "b"):
        assert main(["run", "A1.2", "--set", "duration_s=0.1", "--no-figure", "--out", str(tmp_path), "--name", name]) == 0
    a, b = tmp_path / "a-paper", tmp_path / "b-paper"
    before = {p: p.read_bytes() for p in (*a.iterdir(), *b.iterdir())}
    capsys.readouterr()
    for fmt, out, says in (("json", a / "metrics.json", "is the run's own metrics.json"),
                           ("json", a / "meta.json", "is the run's own meta.json"),
                           ("csv", b / "history.csv", "is a run's own history.csv")):
        assert main(["export", str(a), "--format", fmt, "--out", str(out)]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and says in err, err
    assert {p: p.read_bytes() for p in (*a.iterdir(), *b.iterdir())} == before
    assert main(["export", str(a), "--format", "json", "--out", str(tmp_path / "metrics.json")]) == 0  # not a run's
    (tmp_path / "mine").mkdir()  # a user's folder that holds a scenario file of its own is not a run's folder
    (tmp_path / "mine" / "scenario.toml").write_text((a / "scenario.toml").read_text())
    assert main(["export", str(a), "--format", "csv", "--out", str(tmp_path / "mine" / "history.csv")]) == 0


def _generate_in_a_worker(queue) -> None:
    from jsb_npc.plants.generated import generated_aircraft

    queue.put(str(generated_aircraft(("test", os.getpid()), "x", lambda: "<fdm_config/>")[1]))


def test_a_worker_process_removes_the_aircraft_it_generated_when_it_ends():
    """A pool's or a Dask cluster's worker ends through os._exit, which skips atexit: a study over the mass left a
    jsb-npc-aircraft-* folder per variant in the temporary directory. multiprocessing's exit hook removes them."""
    context = multiprocessing.get_context("fork")
    queue = context.Queue()
    worker = context.Process(target=_generate_in_a_worker, args=(queue,))
    worker.start()
    directory = queue.get(timeout=60)
    worker.join(60)
    assert worker.exitcode == 0 and directory and not os.path.exists(directory)


@pytest.mark.parametrize("every", [0, 2_000_000, -3])
def test_history_every_out_of_range_names_the_range(every):
    from jsb_npc.runs.output import check_history_options

    with pytest.raises(RunFolderError, match=rf"^--history-every {every}: expected a whole number of rows from 1 "
                                             r"\(every row\) to 1,000,000$"):
        check_history_options(every)


@pytest.mark.slow
def test_the_commands_process_settings_are_put_back_and_nohup_is_kept(monkeypatch, capsys, tmp_path):
    """main() called from Python (a session, a test) leaves the process as it found it: sys.stdout, MPLBACKEND,
    the rcParams the user set, the signal handlers; a SIGHUP the process was started to ignore (nohup) stays
    ignored while the command runs; Terminated survives pickling (a pool's worker sends it back)."""
    import pickle
    import signal

    import matplotlib

    from jsb_npc import command_process
    from jsb_npc.cli import main
    from jsb_npc.errors import Terminated

    monkeypatch.setenv("MPLBACKEND", "svg")
    monkeypatch.setitem(matplotlib.rcParams, "lines.linewidth", 7.0)
    previous = {n: signal.signal(n, h) for n, h in ((signal.SIGHUP, signal.SIG_IGN), (signal.SIGTERM, signal.SIG_DFL))}
    try:
        stdout = sys.stdout
        seen = {}

        def inside(args):
            seen.update(hup=signal.getsignal(signal.SIGHUP), term=signal.getsignal(signal.SIGTERM),
                        backend=os.environ.get("MPLBACKEND"), stdout=sys.stdout)
            return 0

        monkeypatch.setattr("jsb_npc.cli._cmd_cases", inside)
        for _ in range(2):
            assert main(["run", "A1.2", "--set", "duration_s=0.05", "--out", str(tmp_path)]) == 0
            assert main(["cases"]) == 0
        assert seen["hup"] is signal.SIG_IGN and seen["term"] is not signal.SIG_DFL and seen["backend"] is None
        assert seen["stdout"] is not stdout
        assert sys.stdout is stdout and os.environ["MPLBACKEND"] == "svg"
        assert matplotlib.rcParams["lines.linewidth"] == 7.0
        assert signal.getsignal(signal.SIGHUP) is signal.SIG_IGN and signal.getsignal(signal.SIGTERM) is signal.SIG_DFL
        import jsb_npc.report

        assert jsb_npc.report.MATPLOTLIB_DEFAULTS is False and command_process.ESCAPE_ERRORS
    finally:
        for number, handler in previous.items():
            signal.signal(number, handler)
    again = pickle.loads(pickle.dumps(Terminated(signal.SIGTERM)))
    assert isinstance(again, Terminated) and again.number == signal.SIGTERM and str(again) == "SIGTERM"


@pytest.mark.slow
def test_sigterm_to_the_process_group_stops_reproduce_in_one_line(tmp_path):
    """kill -TERM -PGID (a batch system, closing the terminal's SIGHUP alike): the command and its pool workers
    all get it. It ends within seconds, exit 143, one line, no hidden temporary folder (before: the workers sent
    back an exception that did not unpickle, and the command hung)."""
    import signal
    import time

    out = tmp_path / "rep"
    proc = subprocess.Popen([sys.executable, "-m", "jsb_npc", "reproduce", "--cases", "A1.2,A1.3", "--plants",
                             "paper,jsbsim", "--set", "duration_s=12", "--jobs", "2", "--out", str(out)],
                            cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    try:
        deadline = time.monotonic() + 120
        while not any(out.glob("*-paper")) and time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.05)
        assert proc.poll() is None, "reproduce ended before the signal"
        os.killpg(proc.pid, signal.SIGTERM)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 143 and err.strip().splitlines()[-1] == "jsb-npc: terminated", err
    assert not [p for p in out.rglob(".*")]


def test_a_run_folder_that_is_a_symbolic_link_is_refused_in_one_line(tmp_path, capsys):
    """The folder is replaced as a whole: a link was swapped for a new folder (the results no longer where it
    points) and left behind, hidden, for good. One line naming it, before the run flies; the linked folder and the
    link untouched; the atomic write itself refuses it too."""
    from jsb_npc.cli import main

    real, out = tmp_path / "real", tmp_path / "out"
    real.mkdir(), out.mkdir()
    (real / "mine.txt").write_text("x")
    (out / "S-paper").symlink_to(real)
    assert main(["run", "A1.2", "--set", "duration_s=0.05", "--no-figure", "--name", "S", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"{str(out / 'S-paper')!r} is a symbolic link, in the way" in err, err  # unflown
    from jsb_npc.atomic import atomic_directory

    with pytest.raises(FileExistsError, match="a symbolic link is in the way"):  # the API's save, at the write
        with atomic_directory(out / "S-paper"):
            pass
    assert sorted(p.name for p in out.iterdir()) == ["S-paper"] and (out / "S-paper").is_symlink()
    assert [p.name for p in real.iterdir()] == ["mine.txt"]


@pytest.mark.parametrize("number", ["SIGTERM", "SIGINT"])
def test_an_interrupt_raised_in_a_weakref_callback_stops_the_command_and_prints_nothing(capsys, number):
    """A signal whose handler raises while Python runs a weakref callback (matplotlib's transforms have many, so a
    SIGTERM to `reproduce`'s process group landed in one about once in seven) is unraisable there: Python printed
    'Exception ignored in ...' with a traceback and the command went on. Inside the command it is delivered to the
    main thread again, and the command stops as it does elsewhere; outside, Python's hook is back."""
    import signal
    import weakref

    from jsb_npc.command_process import command_process
    from jsb_npc.errors import Terminated

    number = signal.Signals[number]
    raised = Terminated(number) if number == signal.SIGTERM else KeyboardInterrupt()

    class Node:
        pass

    def callback(_):
        raise raised

    before = sys.unraisablehook
    handlers = {n: signal.signal(n, h) for n, h in ((signal.SIGTERM, signal.SIG_DFL),
                                                     (signal.SIGINT, signal.default_int_handler))}  # as a shell gives
    stopped = None
    try:
        with pytest.raises(KeyboardInterrupt) as stopped:
            with command_process():
                node = Node()
                kept = [weakref.ref(node, callback)]  # the callback runs when node goes
                del node
                deadline = time.monotonic() + 10.0
                while time.monotonic() < deadline:  # raised here, a moment later
                    pass
    finally:
        for n, h in handlers.items():
            signal.signal(n, h)
    assert type(stopped.value) is type(raised) and getattr(stopped.value, "number", number) == number and kept
    assert capsys.readouterr().err == "" and sys.unraisablehook is before


def test_an_interrupt_that_lands_inside_the_hook_is_delivered_after_it():
    """The interrupt sent again can itself land while the hook runs (on a loaded machine): there it would be
    unraisable once more and lost. The hook catches it and sends it again."""
    import signal
    import types

    from jsb_npc.errors import Redelivering

    def landed(unraisable):  # the previous hook, interrupted
        raise KeyboardInterrupt

    hook = Redelivering(landed)
    handler = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with pytest.raises(KeyboardInterrupt):
            hook(types.SimpleNamespace(exc_value=ValueError("not an interrupt")))  # returns: nothing raised in it
            deadline = time.monotonic() + 10.0
            while time.monotonic() < deadline:
                pass
    finally:
        signal.signal(signal.SIGINT, handler)


def test_an_interrupt_not_yet_sent_again_when_the_command_ends_is_dropped(capsys):
    """The command ended before the interrupt it was to send again went out: sent later, it would reach the caller's
    code (a KeyboardInterrupt in a Python session after main() returned, a traceback at the command's exit)."""
    import signal
    import weakref

    from jsb_npc.command_process import command_process
    from jsb_npc.errors import REDELIVERY_S

    class Node:
        pass

    def callback(_):
        raise KeyboardInterrupt

    handler = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with command_process():
            node = Node()
            kept = [weakref.ref(node, callback)]
            del node  # the hook sends it REDELIVERY_S from now; the command ends first
        deadline = time.monotonic() + 20 * REDELIVERY_S
        while time.monotonic() < deadline:  # nothing raised here
            pass
    finally:
        signal.signal(signal.SIGINT, handler)
    assert kept and capsys.readouterr().err == ""
