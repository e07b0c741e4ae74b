"""The command line as a user meets it: outputs written, one-line errors, exit codes, bit-identical reruns."""

from __future__ import annotations

import json
import subprocess
import sys

import pandas as pd
import pytest

from jsb_npc.cli import main


def jsb_npc(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "jsb_npc.cli", *args], capture_output=True, text=True, cwd=cwd)


def test_cases_lists_every_paper_case(capsys):
    assert main(["cases"]) == 0
    out = capsys.readouterr().out
    for name in ("A1.1", "A1.2", "A1.3", "A1.3b", "A1.4", "A2.1", "A2.2", "R1"):
        assert f"\n{name} " in "\n" + out


def test_run_writes_the_run_folder(tmp_path, capsys):
    assert main(["run", "A1.2", "--out", str(tmp_path), "--set", "duration_s=2"]) == 0
    line = capsys.readouterr().out.strip()
    assert line.startswith("A1.2 [paper]: e_max_deg theta") and "status ok" in line and "wrote" in line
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


def test_saved_scenario_reproduces_the_run_bit_for_bit(tmp_path):
    assert main(["run", "A1.3", "--out", str(tmp_path / "a"), "--set", "duration_s=1.5",
                 "--set", "controller.q0=10"]) == 0
    first = tmp_path / "a" / "A1.3-paper"
    assert main(["run", str(first / "scenario.toml"), "--out", str(tmp_path / "b")]) == 0
    second = tmp_path / "b" / "A1.3-paper"
    assert (first / "history.csv").read_bytes() == (second / "history.csv").read_bytes()
    assert (first / "scenario.toml").read_text() == (second / "scenario.toml").read_text()


@pytest.mark.parametrize("args, words", [
    (["run", "A9.9"], "neither a shipped case"),
    (["run", "A1.2", "--set", "controller.h=-1"], "controller.h: must be positive"),
    (["run", "A1.2", "--set", "controller.q0=0"], "controller.q0: must be positive definite"),
    (["run", "A1.2", "--set", "controller.k0=-5"], "not Hurwitz"),
    (["run", "A1.2", "--set", "controller.gain=3"], "unknown key 'controller.gain'"),
    (["run", "A1.2", "--set", "timing.control_dt_s=0.0015"], "not a whole multiple"),
    (["run", "A1.2", "--set", "plant.flight_condition=FC7"], "plant.flight_condition: unknown flight condition 'FC7'"),
])
def test_bad_input_is_one_line_exit_2_and_writes_nothing(tmp_path, args, words):
    existing = tmp_path / "A1.2-paper"
    existing.mkdir()
    (existing / "history.csv").write_text("precious")
    proc = jsb_npc(*args, "--out", str(tmp_path))
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1 and words in proc.stderr and "Traceback" not in proc.stderr
    assert proc.stderr.startswith("jsb-npc: error: ")
    assert (existing / "history.csv").read_text() == "precious"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["A1.2-paper"]


def test_diverged_run_exits_1_and_keeps_history(tmp_path):
    proc = jsb_npc("run", "A1.2", "--out", str(tmp_path), "--set", "plant.departure_alpha_deg=10")
    assert proc.returncode == 1 and "status diverged" in proc.stdout
    metrics = json.loads((tmp_path / "A1.2-paper" / "metrics.json").read_text())
    frame = pd.read_csv(tmp_path / "A1.2-paper" / "history.csv")
    assert metrics["status"] == "diverged" and 1 < len(frame) < 10001


def test_reproduce_writes_report(tmp_path):
    from jsb_npc.report import reproduce

    report = reproduce(tmp_path, plants=("paper",), cases=("A1.2", "R1"), verbose=False)
    text = report.read_text()
    assert "reconstruction" in text
    assert "| e_max theta (deg) | 0.016 |" in text and "plant `paper`" in text  # the paper's printed value beside ours
    assert "## R1" in text and (tmp_path / "figures" / "A1.2-errors.png").is_file()
    assert (tmp_path / "A1.2-paper" / "history.png").is_file()


def test_reproduce_with_all_plants_writes_both_reports(tmp_path):
    import re

    from jsb_npc.report import reproduce

    text = reproduce(tmp_path, plants=("paper", "jsbsim", "jsbsim-full"), cases=("A1.4", "R1"), verbose=False).read_text()
    assert "plant `jsbsim`" in text and "max \\|paper - jsbsim, paper kinematics\\|" in text
    assert "plant `jsbsim-full`" in text and "Level-flight trim of `jsbsim-full`" in text and "## Summary" in text
    assert (tmp_path / "R1-paper-kinematics-jsbsim" / "history.csv").is_file()
    images = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", text)
    assert "figures/fig4-A1.4-errors.png" in images and "figures/R1-panels.png" in images
    for image in images:
        assert (tmp_path / image).is_file()
    page = (tmp_path / "report.html").read_text()
    assert page.count('src="data:image/png;base64,') == len(images)  # self-contained: every figure embedded
    assert re.search(r'<img[^>]+src="(?!data:)', page) is None
    assert page.count("<table>") == sum(line.startswith("|---") for line in text.splitlines()) and "Summary" in page
