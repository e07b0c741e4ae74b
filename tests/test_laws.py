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


@pytest.mark.slow
def test_the_laws_margins_are_computed_once_and_read_back_the_same(tmp_path, monkeypatch):
    """The report's margins of the laws are kept in the user's cache like the trims: the second reproduce reads the
    same rows without computing (or importing python-control); a library of another version computes them again."""
    import jsb_npc.report.laws as laws

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    computed = []
    compute = laws._computed_margin_rows
    monkeypatch.setattr(laws, "_computed_margin_rows", lambda scenarios: computed.append(1) or compute(scenarios))
    first = laws.margin_rows("A1.2")
    assert laws.margin_rows("A1.2") == first and len(computed) == 1
    assert len(list((tmp_path / "jsb-npc" / "margins").glob("*.json"))) == 1
    assert first == compute({n: laws.law_scenario("A1.2", k) for n, k in law_levels().items()})
    versions = laws._library_versions()
    monkeypatch.setattr(laws, "_library_versions", lambda: versions[:1] + ("numpy 0.0",) + versions[2:])
    assert laws.margin_rows("A1.2") == first and len(computed) == 2
