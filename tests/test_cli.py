"""The command line as a user meets it: outputs written, one-line errors, exit codes, bit-identical reruns,
the user's own flight condition, and the reproduce report (in-process through `main(argv)`; two real
subprocesses check what only a process shows: exit codes and a quiet JSBSim, see test_jsbsim_plant)."""

from __future__ import annotations

import argparse
import json
import re
import subprocess
import sys

import pandas as pd
import pytest

from jsb_npc import load_case, run_scenario
from jsb_npc.aircraft.data import aircraft_models_dir
from jsb_npc.cli import main
from jsb_npc.studies.spec import shipped_studies
from jsb_npc.toml_io import dumps_toml


def test_cases_lists_every_paper_case(capsys):
    assert main(["cases"]) == 0
    out = capsys.readouterr().out
    for name in ("A1.1", "A1.2", "A1.3", "A1.3b", "A1.4", "A2.1", "A2.2", "R1"):
        assert f"\n{name} " in "\n" + out


@pytest.mark.slow
def test_run_writes_the_run_folder(tmp_path, capsys):
    assert main(["run", "A1.2", "--out", str(tmp_path), "--set", "duration_s=2", "--name", "A1.2"]) == 0
    captured = capsys.readouterr()
    line = captured.out.strip()
    assert line.startswith("A1.2 [paper]: e_max_deg theta") and "status ok" in line and "wrote" in line
    assert captured.err == ""
    run = tmp_path / "A1.2-paper"
    assert sorted(p.name for p in run.iterdir()) == ["history.csv", "history.png", "meta.json", "metrics.json",
                                                     "scenario.toml"]
    metrics = json.loads((run / "metrics.json").read_text())
    assert set(metrics["e_max_deg"]) == {"theta", "beta", "phi"}
    assert set(metrics["u_max_deg"]) == {"aileron", "rudder", "elevator"}
    assert metrics["status"] == "ok" and metrics["steps"] == 2000
    meta = json.loads((run / "meta.json").read_text())
    assert "numpy" in meta["versions"] and "timestamp_utc" in meta
    frame = pd.read_csv(run / "history.csv")
    assert len(frame) == 2001 and abs(frame["theta_err_deg"]).max() == pytest.approx(metrics["e_max_deg"]["theta"])
    peak = abs(frame["elevator_deg"]).idxmax()  # the time of a control's peak, the load factor's range
    assert metrics["u_max_t_s"]["elevator"] == pytest.approx(frame["t_s"][peak])
    assert (metrics["nz_min_g"], metrics["nz_max_g"]) == pytest.approx((frame["nz_g"].min(), frame["nz_g"].max()))


@pytest.mark.slow
def test_saved_scenario_reproduces_the_run_bit_for_bit(tmp_path):
    assert main(["run", "A1.3", "--out", str(tmp_path / "a"), "--set", "duration_s=1.5",
                 "--set", "controller.q0=10", "--name", "A1.3"]) == 0
    first = tmp_path / "a" / "A1.3-paper"
    assert main(["run", str(first / "scenario.toml"), "--out", str(tmp_path / "b")]) == 0
    (second,) = (tmp_path / "b").iterdir()  # a variant of A1.3 (q0 = 10): not the shipped case's A1.3-paper/
    assert second.name.startswith("A1.3-paper-")
    assert (first / "history.csv").read_bytes() == (second / "history.csv").read_bytes()
    assert (first / "scenario.toml").read_text() == (second / "scenario.toml").read_text()


def _not_a_flight_condition(tmp_path):
    path = tmp_path / "evil.toml"
    path.write_text('name = "x"\n[derivatives]\nl_p = 1.0\n')
    return str(path)


@pytest.mark.parametrize("args, words", [
    (["run", "A9.9"], "neither a shipped case"),
    (["run", "A1.2", "--set", "controller.h=-1"], "controller.h: must be positive"),
    (["run", "A1.2", "--set", "controller.q0=0"], "controller.q0: must be positive definite"),
    (["run", "A1.2", "--set", "controller.k0=-5"], "not Hurwitz"),
    (["run", "A1.2", "--set", "controller.k1=1e300"], "out of range"),
    (["run", "A1.2", "--set", "controller.gain=3"], "unknown key 'controller.gain'"),
    (["run", "A1.2", "--set", "timing.control_dt_s=0.0015"], "not a whole multiple"),
    (["run", "A1.2", "--plant", "jsbsim-full", "--set", "timing.control_dt_s=0.0015"], "not a whole multiple"),
    (["run", "A1.2", "--set", "duration_s=1e5"], "past the cap of 10,000,000"),
    (["run", "A1.2", "--set", "plant.flight_condition=FC7"],
     "plant.flight_condition: 'FC7' is neither a shipped flight condition (FC1, FC2, F16)"),
    (["run", "A1.2", "--set", "plant.flight_condition=../../somewhere/evil"], "neither a shipped flight condition"),
    (["run", "A1.2", "--set", "plant.flight_condition=EVIL"], "not a flight-condition file (missing"),
    (["run", "A1.2", "--set", 'name="a\\u0001b"'], "name: control character"),
    (["run", "A1.2", "--set", "reference.source=07:32:00"], "reference.source: expected a string"),
    (["run", "A1.2", "--set", "duration_s=2", "--set", "tracking.from_s=2"],
     "tracking.from_s: 2 s is at or past the run's end (duration_s = 2 s)"),
    (["reproduce", "--cases", "A1.4", "--plants", "jsbsim-aircraft"], "case A1.4 flies on none of them"),
    (["reproduce", "--cases", "Z1", "--plants", "jsbsim-full"], "case Z1 flies on none of them"),
    (["reproduce", "--cases", ","], "--cases ',': give one name or more"),
    (["reproduce", "--jobs", "0"], "--jobs 0: expected a whole number"),
    (["reproduce", "--figure-formats", "png,gif"], "unknown gif; allowed: svg, pdf (png is always written)"),
    (["reproduce", "--cases", "A1.1,A1.2", "--plants", "paper", "--set", "name=foo"], "two runs would write"),
    (["reproduce", "--cases", "my.toml"], "--cases: unknown my.toml; allowed: A1.1,"),
])
def test_bad_input_is_one_line_exit_2_and_writes_nothing(tmp_path, capsys, args, words):
    args = [a.replace("EVIL", _not_a_flight_condition(tmp_path)) for a in args]
    out = tmp_path / "out"
    existing = out / "A1.2-paper"
    existing.mkdir(parents=True)
    (existing / "history.csv").write_text("precious")
    assert main([*args, "--out", str(out)]) == 2
    captured = capsys.readouterr()
    assert captured.err.count("\n") == 1 and words in captured.err and "Traceback" not in captured.err, captured.err
    assert captured.err.startswith("jsb-npc: error: ") and captured.out == ""
    assert (existing / "history.csv").read_text() == "precious"
    assert sorted(p.name for p in out.iterdir()) == ["A1.2-paper"]


@pytest.mark.slow
def test_bad_input_exit_code_in_a_real_process(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "jsb_npc", "run", "A1.2", "--set", "controller.h=-1", "--out", "out"],
                          capture_output=True, text=True, cwd=tmp_path)  # outside the checkout: the installed package
    assert proc.returncode == 2 and proc.stdout == ""
    assert proc.stderr == "jsb-npc: error: controller.h: must be positive, got -1\n"
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
@pytest.mark.slow
@pytest.mark.parametrize("name, status, says", [("SIGINT", 130, "interrupted"), ("SIGTERM", 143, "terminated")])
def test_ctrl_c_before_a_run_wrote_anything_leaves_no_folder(tmp_path, name, status, says):
    """SIGINT (or SIGTERM, as `timeout` and a batch system send, which killed the command without cleaning up) in
    a real process while the run flies (its output folders made, nothing in them yet): one line, exit 130 (143),
    and the folders it made are gone again; a folder that was there before stays."""
    import signal
    import time

    number = getattr(signal, name)

    (tmp_path / "mine").mkdir()
    out = tmp_path / "mine" / "deep" / "er"
    proc = subprocess.Popen([sys.executable, "-m", "jsb_npc", "run", "A1.2", "--plant", "jsbsim", "--set", "duration_s=600",
                             "--out", str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            cwd=tmp_path)  # not the checkout: `-m` would import its source tree, not the install
    try:
        deadline = time.monotonic() + 60
        while not out.is_dir() and time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.05)
        time.sleep(0.5)  # flying: the folder is made just before the run
        proc.send_signal(number)
        _, err = proc.communicate(timeout=60)
    finally:
        proc.kill()
    # 130; now and then (2 in 30 tries at one moment of the core's load) the process ends by the signal itself,
    # which a shell shows as 130 too
    assert proc.returncode in (status, -number) and err.strip() == f"jsb-npc: {says}", err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mine"] and not any((tmp_path / "mine").iterdir())


def test_a_file_in_the_way_of_a_run_folder_is_refused_and_kept(tmp_path, capsys):
    """A user's file named as the run's folder: one line before the run, exit 2, the file as it was. It was
    exchanged with the new folder and left hidden as a `.A1.2-paper.PID.*.tmp` (and RunResult.save did the same)."""
    (tmp_path / "A1.2-paper").write_text("my notes")
    assert main(["run", "A1.2", "--out", str(tmp_path), "--set", "duration_s=0.05", "--name", "A1.2"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "is a file, in the way of the run's folder" in err, err
    result = run_scenario(load_case("A1.2").with_overrides(["duration_s=0.05"]))
    with pytest.raises(FileExistsError, match="a file is in the way"):
        result.save(tmp_path, folder="A1.2-paper")
    assert [p.name for p in tmp_path.iterdir()] == ["A1.2-paper"] and (tmp_path / "A1.2-paper").read_text() == "my notes"


def test_diverged_run_exits_1_and_keeps_history(tmp_path, capsys):
    assert main(["run", "A1.2", "--out", str(tmp_path), "--set", "plant.departure_alpha_deg=10", "--name", "A1.2"]) == 1
    assert "status diverged" in capsys.readouterr().out
    metrics = json.loads((tmp_path / "A1.2-paper" / "metrics.json").read_text())
    frame = pd.read_csv(tmp_path / "A1.2-paper" / "history.csv")
    assert metrics["status"] == "diverged" and 1 < len(frame) < 10001


@pytest.mark.slow
@pytest.mark.parametrize("plant", ["paper", "jsbsim"])
def test_a_users_flight_condition_file_flies_like_the_shipped_one(tmp_path, plant):
    """FC2's numbers under another name in the user's own file: the same run, bit for bit (on jsbsim through an
    aircraft generated for it); the resolved scenario records the file's absolute path."""
    mine = tmp_path / "data" / "my_fc.toml"
    mine.parent.mkdir()
    text = (aircraft_models_dir() / "fc2.toml").read_text().replace('name = "FC2"', 'name = "MY-FC"')
    mine.write_text(text)
    overrides = ["--set", "duration_s=1", "--plant", plant, "--name", "A1.2"]
    assert main(["run", "A1.2", *overrides, "--out", str(tmp_path / "a")]) == 0
    assert main(["run", "A1.2", *overrides, "--set", f"plant.flight_condition={mine}",
                 "--set", f"controller.flight_condition={mine}", "--out", str(tmp_path / "b")]) == 0
    a, b = (tmp_path / d / f"A1.2-{plant}" for d in "ab")
    assert (a / "history.csv").read_bytes() == (b / "history.csv").read_bytes()
    assert f"flight_condition = \"{mine}\"" in (b / "scenario.toml").read_text()


@pytest.mark.slow
def test_a_variant_gets_its_own_folder_and_user_files_survive_a_rerun(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["run", "A1.2", "--out", str(out), "--set", "duration_s=0.5", "--name", "A1.2"]) == 0
    nominal = out / "A1.2-paper"
    (nominal / "my-notes.txt").write_text("mine")
    (nominal / "export.mat").write_bytes(b"user export")
    history = (nominal / "history.csv").read_bytes()
    capsys.readouterr()
    assert main(["run", "A1.2", "--out", str(out), "--set", "duration_s=0.5", "--set", "controller.q0=10"]) == 0
    line = capsys.readouterr().out
    variants = [p for p in out.iterdir() if p.name.startswith("A1.2-paper-")]
    assert len(variants) == 1 and len(variants[0].name) == len("A1.2-paper-") + 8 and str(variants[0]) in line
    assert (nominal / "history.csv").read_bytes() == history  # the nominal run is not replaced by the variant
    assert main(["run", "A1.2", "--out", str(out), "--set", "duration_s=0.5", "--set", "controller.q0=10"]) == 0
    assert sorted(p.name for p in out.iterdir()) == sorted(["A1.2-paper", variants[0].name])  # same hash again
    assert main(["run", "A1.2", "--out", str(out), "--set", "duration_s=1", "--name", "A1.2"]) == 0  # redone
    assert (nominal / "history.csv").read_bytes() != history
    assert (nominal / "my-notes.txt").read_text() == "mine" and (nominal / "export.mat").read_bytes() == b"user export"
    assert not [p for p in out.iterdir() if p.name.startswith(".")]


@pytest.mark.parametrize("command", ["run", "study"])
def test_a_file_not_in_utf_8_is_one_line_that_says_so(tmp_path, capsys, command):
    """A Latin-1 scenario or study file: one line naming the file and the byte, no exception's name, nothing
    written."""
    latin = tmp_path / "latin.toml"
    latin.write_bytes('name = "café"\nbase = "A1.2"\n'.encode("latin-1"))
    assert main([command, str(latin), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("jsb-npc: error: ") and err.count("\n") == 1 and "UnicodeDecodeError" not in err
    offset = latin.read_bytes().index(b"\xe9")
    assert f"{str(latin)!r}: not UTF-8 text (byte 0xe9 at byte offset {offset}, line 1)" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["latin.toml"]


def test_an_unknown_option_is_one_line_with_one_prefix(capsys):
    """It names its command and that command's --help (argparse's "unrecognized arguments: --bogus" named neither)."""
    with pytest.raises(SystemExit) as caught:
        main(["run", "A1.2", "--bogus"])
    assert caught.value.code == 2 and capsys.readouterr().err == ("jsb-npc: error: run: unrecognized arguments: "
                                                                  "--bogus; 'jsb-npc run --help' lists its options\n")
    with pytest.raises(SystemExit):
        main(["run", "A1.2", "--plant", "nope"])
    assert capsys.readouterr().err.startswith("jsb-npc: error: run: argument --plant: invalid choice: 'nope'")


def test_a_variants_own_scenario_file_flies_again_into_its_folder_not_the_cases(tmp_path, capsys):
    """The scenario.toml of a variant of A1.2 is still that variant: rerun, it lands in its own hashed folder
    (the same history), and A1.2-paper/ stays the shipped case's."""
    out = tmp_path / "out"
    assert main(["run", "A1.2", "--out", str(out), "--set", "duration_s=0.3", "--no-figure"]) == 0
    (variant,) = out.iterdir()
    assert variant.name.startswith("A1.2-paper-")
    history = (variant / "history.csv").read_bytes()
    capsys.readouterr()
    assert main(["run", str(variant / "scenario.toml"), "--out", str(out), "--no-figure"]) == 0
    assert [p.name for p in out.iterdir()] == [variant.name] and str(variant) in capsys.readouterr().out
    assert (variant / "history.csv").read_bytes() == history
    mine = tmp_path / "mine.toml"  # a file of another name is its own base: <name>-<model>/
    mine.write_text((variant / "scenario.toml").read_text().replace('name = "A1.2"', 'name = "mine"'))
    assert main(["run", str(mine), "--out", str(out), "--no-figure"]) == 0
    assert (out / "mine-paper" / "history.csv").is_file()


def test_reproduce_refuses_a_file_in_the_way_of_a_run_folder_before_flying(tmp_path, capsys):
    (tmp_path / "A1.2-paper").write_text("mine")
    assert main(["reproduce", "--cases", "A1.2", "--plants", "paper", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "A1.2-paper' is a file, in the way of the run's folder" in err, err
    assert [p.name for p in tmp_path.iterdir()] == ["A1.2-paper"]  # no figures/: refused before anything


def test_reproduce_takes_a_case_named_in_any_case_once(tmp_path, monkeypatch):
    """'a1.2,A1.2' on 'paper,paper' is A1.2 on paper, once, with its laws' margins (the section is A1.2's)."""
    from jsb_npc.report import reproduce as module

    class Planned(Exception):
        pass

    def planned(work, items, jobs, **kwargs):
        raise Planned(items, work.keywords["plants"])

    monkeypatch.setattr(module, "run_in_processes", planned)
    with pytest.raises(Planned) as caught:
        module.reproduce(tmp_path, plants=("paper", "paper"), cases=["a1.2", "A1.2"], verbose=False)
    items, plants = caught.value.args
    assert items == [("margins", "A1.2"), ("case", "A1.2")] and plants == ("paper",)


def test_an_interrupted_reproduce_leaves_no_older_report(tmp_path, monkeypatch):
    """A reproduce into an earlier one's folder removes that report when it starts flying: interrupted, it leaves
    none, not one that describes the runs it was replacing. A refused one touches nothing."""
    import jsb_npc.report.reproduce as reproducing

    for name in ("report.md", "report.html"):
        (tmp_path / name).write_text("the older runs")
    assert main(["reproduce", "--out", str(tmp_path), "--cases", "A9"]) == 2
    assert (tmp_path / "report.md").read_text() == "the older runs"

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(reproducing, "run_in_processes", interrupted)
    with pytest.raises(KeyboardInterrupt):
        reproducing.reproduce(tmp_path, cases=["A1.2"], verbose=False)
    assert not (tmp_path / "report.md").exists() and not (tmp_path / "report.html").exists()


@pytest.mark.slow
def test_reproduce_writes_a_complete_report(tmp_path, capsys):
    """One short reproduce on every plant: every figure exists and is embedded, tables in both renderings, the
    overview first with the paper's values verbatim, histories thinned but metrics from every row, the study's
    findings quoted where it was run into the same folder."""
    study = tmp_path / "robustness"
    study.mkdir()
    (study / "robustness.json").write_text(json.dumps({"case": "A1.2", "runs": 8, "findings": ["Scheduling helps."]}))
    assert main(["reproduce", "--out", str(tmp_path), "--cases", "A1.4,R1", "--set", "duration_s=1", "--jobs", "1"]) == 0
    assert "report:" in capsys.readouterr().out
    text = (tmp_path / "report.md").read_text()
    assert "reconstruction" in text and "## Summary" in text and "Level-flight trim of `jsbsim-full`" in text
    # review 11 B4: the actuators' limits and rates, from airframe.toml, and the elevator's limits on u at each trim
    from jsb_npc.aircraft.airframe import default_actuators

    low, high, rate = default_actuators()["elevator"]
    assert f"elevator {low:g}/+{high:g} deg at {rate:g} deg/s" in text and "u is the deviation from the trim" in text
    assert "| elevator limits on u (deg) |" in text
    fc2 = re.search(r"\| FC2 \(Mach 0.7, sea level\) \| [\d.]+ \| [\d.]+ \| ([\d.]+) \| ([-\d.]+) / \+([\d.]+) \|", text)
    trim, lower, upper = (float(g) for g in fc2.groups())  # the trim to 3 decimals, the limits to 2
    assert (lower, upper) == pytest.approx((low - trim, high - trim), abs=6e-3)
    assert text.index("## Overview") < text.index("## Summary") < text.index("## A1.4")
    assert "- [A1.4](#a14)\n- [R1](#r1)\n" in text  # contents
    assert "| [A1.4](#a14) | printed in the paper | 3 | 0.5 | 2 |  |  |  | 9.49 | 20.93 | 17.57 |  |  |  |  |\n" in text
    assert "| [R1](#r1) | printed in the paper |" + "  |" * 13 + "\n" in text
    # review 11 C1, C2, D1, B2: peak alpha and the load factor's range per run, whether they are plausible; R1's theta
    # (not an output) at the end of each run, as its history has it; what the speed change and the paper row measure
    assert "| peak α (deg) | n_z min / max (g) |" in text and "| peak angle of attack α (deg) |" in text
    r1 = json.loads((tmp_path / "R1-jsbsim" / "metrics.json").read_text())
    assert f"| {r1['nz_min_g']:.3g} / {r1['nz_max_g']:.3g} |" in text and "The load factor reaches" in text
    ends = [f"θ {pd.read_csv(tmp_path / f'R1-{p}' / 'history.csv')['theta_deg'].iloc[-1]:.2f} deg on `{p}`"
            for p in ("paper", "jsbsim", "jsbsim-full")]
    assert f"θ is not an output of R1's (α, β, φ) control, and nothing returns it to the trim's 0 deg: at t = 1 s: " \
           f"{'; '.join(ends)}." in text
    assert "the lowest airspeed minus the initial one, in % of the initial one" in text
    assert "the reconstruction of the data and of the damaged equations" in text
    assert "measure the data and the project's reading of the paper's damaged equations" in text  # the opening
    assert "| e_max θ (deg) | 3 |" in text and "| e_max θ, t ≥ 1 s (deg) |  |" in text
    assert re.search(r"\| -0(\.0*)? \|", text) is None
    assert "| this run on `paper` (paper model) |" in text and "this run on `jsbsim`" in text
    assert "max \\|paper - jsbsim, paper kinematics\\|" in text
    assert "## Robustness to speed" in text and "Scheduling helps." in text
    assert "[robustness/robustness.html](robustness/robustness.html)" in text
    assert (tmp_path / "R1-paper-kinematics-jsbsim" / "history.csv").is_file()
    history = pd.read_csv(tmp_path / "A1.4-paper" / "history.csv")
    metrics = json.loads((tmp_path / "A1.4-paper" / "metrics.json").read_text())
    assert len(history) == 101 and metrics["steps"] == 1000  # every 10th row kept; metrics from all 1001
    images = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", text)
    assert "figures/fig4-A1.4-errors.png" in images and "figures/R1-panels.png" in images
    for image in images:
        assert (tmp_path / image).is_file()
    page = (tmp_path / "report.html").read_text()
    assert page.count('src="data:image/png;base64,') == len(images)  # self-contained: every figure embedded
    assert re.search(r'<img[^>]+src="(?!data:)', page) is None
    assert page.count("<table>") == sum(line.startswith("|---") for line in text.splitlines())
    assert '<h2 id="a14">' in page and '<a href="#a14">A1.4</a>' in page


@pytest.mark.parametrize("argv, words", [
    (["--help"], ["examples:", "jsb-npc reproduce", "exit status 2"]),
    (["reproduce", "--help"], ["report.html", "--history-every N", "default 10", "--figure-formats", "--cases", "--jobs",
                               "time left"]),
    (["robustness", "--help"], ["160-run grid", "subset of 8 runs", "robustness.html"]),
    (["run", "--help"], ["a shipped case (A1.1", "--history-format", "default 1: all rows"]),
    (["compare", "--help"], ["run folders written by run or reproduce", "scenario keys in which the runs differ"]),
    (["export", "--help"], ["a run folder written by run or reproduce"]),
    (["study", "--help"], ["shipped study by name", *shipped_studies()]),  # every one of them
])
def test_help_says_what_each_command_does(capsys, argv, words):
    with pytest.raises(SystemExit) as stop:
        main(argv)
    assert stop.value.code == 0
    out = " ".join(capsys.readouterr().out.split())  # argparse wraps lines
    for word in words:
        assert word in out, word
    assert "`" not in out and "80-run" not in out


def test_every_help_text_is_there_and_plain():
    """Every option of every subcommand says what it does; no doubled percent sign, no optional pyarrow (a
    dependency), no "a 8-run"."""
    from jsb_npc.cli import _parser

    parser = _parser()
    subparsers = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    for name, sub in subparsers.choices.items():
        for action in sub._actions:
            assert action.help, (name, action.dest)
        text = sub.format_help()
        for bad in ("%%", "pyarrow", "a 8-run", "flown again"):
            assert bad not in text, (name, bad)


def test_a_variant_never_replaces_another_runs_folder(tmp_path, capsys):
    """The folder rule, the same for the API and the command line: a variant of a shipped case (RunResult.save
    of q0 = 10) gets a hash folder beside the nominal run; a change of plant alone does not; two different
    scenario files of the same name get two folders; the same file run again replaces its own."""
    from jsb_npc import load_case, run_scenario

    out = tmp_path / "results"
    nominal = run_scenario(load_case("A1.2").with_overrides(["duration_s=0.2"]))
    first = nominal.save(out, figure=False)
    variant = run_scenario(load_case("A1.2").with_overrides(["duration_s=0.2", "controller.q0=10"]))
    second = variant.save(out, figure=False)
    assert first != second and first.name.startswith("A1.2-paper-") and second.name.startswith("A1.2-paper-")
    assert nominal.save(out, figure=False) == first  # the same run again: its own folder
    assert main(["run", "F16.1", "--plant", "paper", "--out", str(out), "--no-figure"]) in (0, 1)
    assert (out / "F16.1-paper").is_dir()  # only the plant changed: no hash
    files = []
    for h in (0.1, 0.05):
        path = tmp_path / f"mine-{h:g}.toml"
        path.write_text(dumps_toml({**load_case("A1.2").to_dict(), "name": "mine", "duration_s": 0.2,
                                    "controller": {**load_case("A1.2").to_dict()["controller"], "h": h}}))
        files.append(path)
    for path in (*files, files[0]):
        assert main(["run", str(path), "--out", str(out), "--no-figure"]) == 0
    assert len(list(out.glob("mine-paper*"))) == 2
    capsys.readouterr()


#: the README's commands this test flies as written (study example: test_studies; robustness: 160 runs; identify:
#: test_identify)
README_FLOWN = ("cases", "run", "margins", "compare", "export")


@pytest.mark.slow
def test_the_readme_commands_run_as_written(tmp_path, monkeypatch, capsys):
    """Every `jsb-npc cases|run|margins|compare|export` line of the README's Use block, in an empty folder, in order: exit 0
    (a run that ends ok) and what the comments say it writes."""
    import shlex
    from pathlib import Path

    text = (Path(__file__).parents[1] / "README.md").read_text()
    block = re.search(r"## Use\n\n```bash\n(.*?)```", text, re.S).group(1)
    commands = [shlex.split(line.split("#")[0]) for line in block.splitlines() if line.startswith("jsb-npc ")]
    flown = [c[1:] for c in commands if c[1] in README_FLOWN]
    assert len(flown) >= 6
    monkeypatch.chdir(tmp_path)
    for argv in flown:
        assert main(argv) == 0, argv
    assert (tmp_path / "results" / "A1.2-paper").is_dir() and (tmp_path / "results" / "A1.2-jsbsim").is_dir()
    assert (tmp_path / "cmp.png").is_file() and (tmp_path / "results" / "A1.2-jsbsim" / "export.parquet").is_file()
    assert list((tmp_path / "results").glob("A1.2-jsbsim-full-*"))  # the variant, beside the others
    assert (tmp_path / "results" / "A1.2-paper-margins" / "margins.csv").is_file()
    capsys.readouterr()


@pytest.mark.slow
def test_the_outputs_pages_commands_run_as_written(tmp_path, monkeypatch, capsys):
    """Every `jsb-npc` line of docs/outputs.md's command blocks, in order, after flying (2 s each) the run folders
    `results/<case>-<plant>` they name: exit 0, and the files the comments name."""
    import shlex
    from pathlib import Path

    text = (Path(__file__).parents[1] / "docs" / "outputs.md").read_text()
    lines = [line for block in re.findall(r"```bash\n(.*?)```", text, re.S) for line in block.splitlines()]
    commands = [shlex.split(line.split("#")[0])[1:] for line in lines if line.startswith("jsb-npc ")]
    assert len(commands) >= 5
    monkeypatch.chdir(tmp_path)
    needed = dict.fromkeys(re.findall(r"results/([A-Z][0-9.a-z]*)-([a-z-]+)", " ".join(lines)))
    for case, plant in needed:
        assert main(["run", case, "--plant", plant, "--set", "duration_s=2", "--name", case, "--no-figure"]) == 0
    for argv in commands:
        assert main(argv) == 0, argv
    for written in re.findall(r"# (results/\S+)", " ".join(lines)) + re.findall(r"--out (\S+)", " ".join(lines)):
        assert (tmp_path / written).is_file(), written
    capsys.readouterr()


def _plain_run_folder(line: str) -> str | None:
    """The run folder `results/<case>-<plant>` a `jsb-npc run CASE [--plant PLANT]` line writes; None for another
    command or a variant (--set, --name, ...: a folder of another name)."""
    import shlex

    argv = shlex.split(line.split("#")[0])[1:]
    if argv[:1] != ["run"] or len(argv) < 2 or any(a.startswith("--") for a in argv if a != "--plant"):
        return None
    return f"results/{argv[1]}-{argv[argv.index('--plant') + 1] if '--plant' in argv else 'paper'}"


def test_the_outputs_pages_examples_name_the_runs_that_make_their_folders():
    """docs/outputs.md compared results/A1.2-jsbsim-full, which none of the README's commands makes (its jsbsim-full
    run sets keys: a variant folder), and results/A1.1-paper: every run folder its command blocks read is made by a
    run of the README's Use block or by one the page names."""
    from pathlib import Path

    root = Path(__file__).parents[1]
    readme = re.search(r"## Use\n\n```bash\n(.*?)```", (root / "README.md").read_text(), re.S).group(1)
    page = (root / "docs" / "outputs.md").read_text()
    runs = [line for line in readme.splitlines() if line.startswith("jsb-npc ")]
    runs += re.findall(r"`(jsb-npc run [^`]*)`", page)
    made = {folder for folder in map(_plain_run_folder, runs) if folder}
    read = set(re.findall(r"results/[A-Z][0-9.a-z]*-[a-z-]+(?=[\s/])", " ".join(re.findall(r"```bash\n(.*?)```", page, re.S))))
    assert "results/A1.2-jsbsim-full" in read and read - made == set()


def test_plant_first_then_set_so_a_key_only_that_plant_takes_can_be_set():
    from jsb_npc.cli import resolve_scenario

    scenario = resolve_scenario("A1.2", ["plant.speed_offset_pct=-10"], "jsbsim-full")
    assert scenario.plant.model == "jsbsim-full" and scenario.plant.speed_offset_pct == -10
    assert resolve_scenario("A1.2", ["plant.model=jsbsim"], "paper").plant.model == "paper"  # --plant wins


def test_a_run_of_another_scenario_written_meanwhile_under_its_name_is_not_replaced(tmp_path, monkeypatch, capsys):
    """Two files of one name (each its own base), started at once into one --out: both chose S-paper/ before they
    flew, and the later replaced the earlier while both said they wrote it. The folder is named again, under a
    lock on --out, just before the save: the later goes to S-paper-<hash>/."""
    import jsb_npc.sim.build as build

    scenario = load_case("A1.2").with_overrides(['name="S"', "duration_s=0.1"])
    (tmp_path / "a.toml").write_text(dumps_toml(scenario.to_dict()))
    (tmp_path / "b.toml").write_text(dumps_toml(scenario.with_overrides(["controller.q0=10"]).to_dict()))
    out = tmp_path / "out"
    fly = build.run_scenario

    def meanwhile(s):  # the other command finishes first, while this one flies
        monkeypatch.setattr(build, "run_scenario", fly)
        assert main(["run", str(tmp_path / "b.toml"), "--out", str(out), "--no-figure"]) == 0
        return fly(s)

    monkeypatch.setattr(build, "run_scenario", meanwhile)
    assert main(["run", str(tmp_path / "a.toml"), "--out", str(out), "--no-figure"]) == 0
    lines = capsys.readouterr().out.splitlines()
    other, mine = (line.rsplit("wrote ", 1)[1] for line in lines)
    assert other.endswith("/S-paper") and mine.startswith(other + "-") and len(list(out.iterdir())) == 2
    from pathlib import Path

    from jsb_npc.scenario import load_scenario

    assert load_scenario(Path(other) / "scenario.toml").controller.q == (10.0,) * 3  # the other's, as it wrote it
    assert load_scenario(Path(mine) / "scenario.toml") == scenario
