"""The laws compared: the shipped comparison studies (one realisation of every uncertainty for every law) and the
report's section with each law's margins at trim."""

from __future__ import annotations

from importlib.resources import files

import pytest

from jsb_npc.report.document import to_markdown
from jsb_npc.report.laws import COMPARISON_STUDIES, law_levels, laws_blocks
from jsb_npc.studies.spec import load_study_file


@pytest.mark.slow
@pytest.mark.parametrize("name, plant", [("laws", "jsbsim"), ("laws-full", "jsbsim-full")])
def test_the_shipped_comparisons_fly_every_law_on_common_random_numbers(name, plant):
    study = load_study_file(files("jsb_npc.studies.shipped") / f"{name}.toml")
    assert study.base.plant.model == plant and study.base.plant.turbulence["severity"] == "moderate"
    assert [label for label, _ in study.grid["law"]] == list(law_levels())
    assert set(law_levels()) == {"predictive-q100", "predictive-q1", "decoupling", "indi"}
    by_sample: dict[int, set] = {}
    for run in study.runs:  # every law flies the same draws of each sample
        draws = tuple(sorted((k, v) for k, v in run.parameters.items() if k in study.random)) + (run.seed,)
        by_sample.setdefault(run.sample, set()).add(draws)
    assert all(len(v) == 1 for v in by_sample.values()) and len(by_sample) == study.samples
    assert all(0.7 <= v <= 1.3 for run in study.runs for k, v in run.parameters.items() if "derivative_scale" in k)
    assert {run.scenario["controller"]["law"] for run in study.runs} == {"predictive", "decoupling", "indi"}


@pytest.mark.slow
def test_the_report_section_gives_each_laws_margins_at_trim(tmp_path):
    text = to_markdown(laws_blocks(tmp_path))
    rows = [line for line in text.splitlines() if line.startswith("| `")]
    assert [r.split("`")[1] for r in rows] == list(law_levels())
    assert all("holds" in r for r in rows)  # 13.6 dB / 70 deg measured for q0 = 100, 31.5 dB / 70 deg for INDI
    for name in COMPARISON_STUDIES:
        assert f"`jsb-npc study {name} --out {tmp_path}`" in text
