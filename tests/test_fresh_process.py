"""One scenario, one answer, whatever process flies it: a run folder's scenario.toml and a study's resolved
scenario, rerun with `jsb-npc run` in a fresh process (no core loaded beforehand, nothing warmed), give the same
history bit for bit on every plant, and meta.json says how it was flown."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from jsb_npc.cli import main
from jsb_npc.studies.spec import parse_study
from jsb_npc.studies.tasks import fly_one
from jsb_npc.toml_io import dumps_toml

JSB_NPC = [sys.executable, "-m", "jsb_npc"]
PLANTS = {"paper": ("A1.2", "paper"), "jsbsim": ("A1.2", "jsbsim"), "jsbsim-full": ("A1.2", "jsbsim-full"),
          "jsbsim-aircraft": ("F16.1", "jsbsim-aircraft")}


def _fresh(*commands, cwd):
    """The commands, each `jsb-npc ...` in a new process of its own (two at a time)."""
    processes = [subprocess.Popen(JSB_NPC + list(c), cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
                 for c in commands]
    for p in processes:
        out, err = p.communicate(timeout=300)
        assert p.returncode == 0, err
        assert "Traceback" not in err


@pytest.mark.slow
def test_a_run_folder_and_a_study_scenario_rerun_bit_for_bit_in_a_fresh_process(tmp_path):
    first = tmp_path / "first"
    for name, (case, plant) in PLANTS.items():
        assert main(["run", case, "--plant", plant, "--set", "duration_s=0.4", "--name", name, "--out", str(first),
                     "--no-figure"]) == 0
    study = parse_study({"name": "s", "base": "A1.2", "plant": "jsbsim", "samples": 2, "seed": 3,
                         "set": ["duration_s=0.4"],
                         "random": {"plant.derivative_scale.l_beta": {"uniform": [0.8, 1.2]}}})
    in_study = [(r.id, fly_one(dict(r.scenario))) for r in study.runs]
    for run_id, _ in in_study:
        scenario = next(r.scenario for r in study.runs if r.id == run_id)
        (tmp_path / f"{run_id}.toml").write_text(dumps_toml(dict(scenario)))
    folders = {name: first / f"{name}-{plant}" for name, (_, plant) in PLANTS.items()}
    _fresh(*[["run", str(f / "scenario.toml"), "--out", str(tmp_path / "again" / name), "--no-figure"]
             for name, f in folders.items()],
           *[["run", str(tmp_path / f"{run_id}.toml"), "--out", str(tmp_path / "study"), "--no-figure", "--name", run_id]
             for run_id, _ in in_study], cwd=tmp_path)
    for name, folder in folders.items():
        again = next((tmp_path / "again" / name).iterdir())
        assert (again / "history.csv").read_bytes() == (folder / "history.csv").read_bytes(), name
        meta = json.loads((again / "meta.json").read_text())
        assert meta["engine"] == "compiled" and meta["node_access"] == ("none" if name == "paper" else "native"), name
        if name == "jsbsim":
            assert meta["input_delay"] == "predict"
    for run_id, result in in_study:
        again = tmp_path / "study" / f"{run_id}-{result.plant_model}"
        expected = result.save(tmp_path / "expected", figure=False)
        assert (again / "history.csv").read_bytes() == (expected / "history.csv").read_bytes(), run_id
