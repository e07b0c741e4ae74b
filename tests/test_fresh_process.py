"""One scenario, one answer, whatever process flies it: every run folder's scenario.toml that `reproduce` wrote and
a study's run, rerun with `jsb-npc run --study DIR --id ID` in a fresh process (no core loaded beforehand, nothing
warmed), give the same history bit for bit (the same metrics for the study, which keeps no history) on paper,
jsbsim, jsbsim-full and jsbsim-aircraft with default settings, and meta.json says how each was flown."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import pytest

from jsb_npc import load_study
from jsb_npc.cli import main
from jsb_npc.studies.engine import run_study
from jsb_npc.studies.spec import parse_study

JSB_NPC = [sys.executable, "-m", "jsb_npc"]
FOLDERS = ("A1.2-paper", "A1.2-jsbsim", "A1.2-jsbsim-full", "F16.1-jsbsim-aircraft")


def _fresh(commands, cwd):
    """Each command as `jsb-npc ...` in a new process of its own, all started at once."""
    processes = [subprocess.Popen(JSB_NPC + list(c), cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
                 for c in commands]
    for p in processes:
        _, err = p.communicate(timeout=300)
        assert p.returncode == 0 and "Traceback" not in err, err


@pytest.mark.slow
def test_reproduce_folders_and_study_scenarios_rerun_bit_for_bit_in_a_fresh_process(tmp_path, in_process_cluster):
    first = tmp_path / "report"
    assert main(["reproduce", "--out", str(first), "--cases", "A1.2,F16.1", "--set", "duration_s=0.4", "--jobs", "1"]) == 0
    study = parse_study({"name": "s", "base": "A1.2", "plant": "jsbsim", "samples": 2, "seed": 3, "set": ["duration_s=0.4"],
                         "random": {"plant.derivative_scale.l_beta": {"uniform": [0.8, 1.2]}}})
    folder = run_study(study, tmp_path / "studies", workers=1, verbose=False, summary=False).folder
    table = load_study(folder).set_index("id")
    every = json.loads((first / FOLDERS[0] / "meta.json").read_text())["history_every"]
    _fresh([["run", str(first / name / "scenario.toml"), "--out", str(tmp_path / "again"), "--name", name,
             "--history-every", str(every), "--no-figure"] for name in FOLDERS]
           + [["run", "--study", str(folder), "--id", run_id, "--out", str(tmp_path / "study"), "--no-figure"]
              for run_id in table.index], cwd=tmp_path)
    for name in FOLDERS:
        model = name.split("-", 1)[1]
        again = tmp_path / "again" / f"{name}-{model}"
        assert (again / "history.csv").read_bytes() == (first / name / "history.csv").read_bytes(), name
        meta = json.loads((again / "meta.json").read_text())
        assert meta["engine"] == "compiled" and meta["node_access"] == ("none" if model == "paper" else "native"), name
        assert meta["plant_steps"] == "compiled", name  # run() called natively, jsbsim-aircraft's owned controls too
        if model == "jsbsim":
            assert meta["input_delay"] == "predict"
    for run_id, row in table.iterrows():
        metrics = json.loads((tmp_path / "study" / f"{run_id}-jsbsim" / "metrics.json").read_text())
        for output, value in metrics["e_max_deg"].items():
            assert row[f"e_max_{output}_deg"] == value, (run_id, output)
        for control, value in metrics["u_max_deg"].items():
            assert row[f"u_max_{control}_deg"] == value or value is None and math.isnan(row[f"u_max_{control}_deg"]), \
                (run_id, control)  # NaN is null in the file
