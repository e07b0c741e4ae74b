"""What the report prints: the paper's values verbatim, empty cells where it prints nothing, no negative
zeros, and summary sentences that state the largest differences with their numbers (from given metrics,
no runs)."""

from __future__ import annotations

import math
import re
from types import SimpleNamespace

import numpy as np
import pytest

from jsb_npc import load_case
from jsb_npc.aircraft.flight_condition import load_flight_condition
from jsb_npc.report.document import Heading, Paragraph, Table, anchor, contents, to_html, to_markdown
from jsb_npc.report.numbers import fixed, fmt, verbatim
from jsb_npc.report.reproduce import _aircraft_blocks, _end_state_blocks
from jsb_npc.report.summary import (PRINTED, CaseRuns, case_table, figure_plant_names, overview_table,
                                    plausibility, summary_sentences)


@pytest.mark.parametrize("value, text", [(20.97, "20.97"), (1.229, "1.229"), (3.0, "3"), (0.007, "0.007"),
                                         (12.24, "12.24"), (None, "")])
def test_printed_values_are_quoted_verbatim(value, text):
    assert verbatim(value) == text


def test_no_negative_zero_in_cells():
    assert fmt(-0.0) == "0" and fmt(-1e-20, 1) != "-0" and fixed(-0.004, 1) == "0.0" and fixed(-0.04, 2) == "-0.04"
    assert fmt(float("nan")) == "" and fmt(24.41) == "24.4"


def _metrics(e, u, after=None, dv=0.0, nz=15.0, outputs=("theta", "beta", "phi"), t_u=(1.0, 1.0, 1.0), alpha=30.0):
    controls = ("aileron", "rudder", "elevator")
    return {"e_max_deg": dict(zip(outputs, e)), "e_max_from_1s_deg": dict(zip(outputs, after or e)),
            "u_max_deg": dict(zip(controls, u)), "u_max_t_s": dict(zip(controls, t_u)), "speed_change_pct": dv,
            "nz_max_g": nz, "nz_min_g": -nz / 2, "alpha_max_deg": alpha, "t_at_limit_s": 0.0}


def _case(name, **plants):
    ok = SimpleNamespace(status="ok")
    return CaseRuns(load_case(name), {p: ok for p in plants}, plants)


@pytest.fixture
def cases():
    """The measured peaks of four cases as the full reproduce gives them (deg)."""
    return [
        _case("A1.1", paper=_metrics((1.18, 1.54, 0.876), (10.3, 18.5, 24.4)),
              jsbsim=_metrics((1.18, 1.65, 0.885), (10.6, 18.6, 24.7))),
        _case("A1.2", paper=_metrics((0.0191, 0.022, 0.0119), (9.24, 22.6, 24.7)),
              jsbsim=_metrics((0.0182, 0.183, 0.009), (9.2, 22.6, 25.2))),
        _case("A1.4", paper=_metrics((3.0, 0.5, 2.0), (7.79, 12.3, 23.9), after=(0.22, 0.0341, 0.141)),
              jsbsim=_metrics((3.0, 0.5, 2.0), (7.79, 12.3, 24.3))),
        _case("A2.1", paper=_metrics((0.0213, 0.0238, 0.0137), (10.9, 27.1, 30.2), t_u=(4.41, 1, 1), alpha=40.15),
              jsbsim=_metrics((0.0204, 0.264, 0.0149), (19.6, 26.9, 30.4), t_u=(1.33, 1, 1), alpha=41.17)),
        _case("R1", paper=_metrics((0.249, 0.0166, 0.0072), (8.46, 3.29, 7.39), outputs=("alpha", "beta", "phi"))),
    ]


def test_summary_states_the_largest_differences_with_numbers(cases):
    text = " ".join(summary_sentences(cases, {}))
    assert "elevator peak: twice the printed value in A1.1 (24.4 against 12.24 deg printed)" in text
    assert "18-41 % above the printed values in the other cases" in text  # 30.2/25.55 and 24.7/17.49
    assert ("A2.1's aileron peak goes from 10.9 deg at t = 4.41 s on the paper model to 19.6 deg at t = 1.33 s on "
            "JSBSim (+80 %); its peak alpha rises from 40.15 to 41.17 deg, toward the 42.9 deg at which the aileron of "
            "the reconstructed data loses its roll power.") in text  # FC1: 1.5 deg + 45.83/63.5 rad
    assert "furthest below its printed value by ratio in A1.2's sideslip error β: 0.022 deg against 0.048" in text
    assert "sideslip error β changes most: in A2.1 from 0.024 deg on the paper model to 0.264 deg on JSBSim" in text
    assert "barely" not in text
    assert "A1.4's e_max is its initial error; from t = 1 s on its peak errors are 0.22 deg in θ" in text


def test_summary_says_which_of_the_papers_results_hold_and_which_do_not(cases):
    """Review 11 B3: "the paper's qualitative results hold on the reconstructed data" claimed more than the runs
    show. Each result is now named with its numbers: what holds, what does not, and jsbsim-full's losses."""
    text = summary_sentences(cases, {})[0]
    assert "qualitative results hold" not in text
    assert ("the paper model reproduces the nominal cases' accuracy (0.024 deg against 0.048 deg printed), the ordering "
            "in q0 (A1.1 at q0 = 1 against A1.2 at q0 = 100: 1.54 against 0.022 deg, printed 2.14 against 0.048 deg) "
            "and the control peaks (0.59-2 times the printed ones).") in text
    cases.append(_case("A1.3", paper=_metrics((0.224, 0.351, 0.711), (28.5, 29.6, 30.4)),
                       **{"jsbsim-full": _metrics((21.1, 16.7, 72.7), (25, 30, 25))}))
    cases[-1].runs["jsbsim-full"] = SimpleNamespace(status="tracking_lost")
    text = summary_sentences(cases, {})[0]
    assert "and the larger errors off-nominal. It does not reproduce the control peaks (0.59-2.3 times" in text
    assert "or the off-nominal error levels (0.18-1.2 times the printed ones, output by output)." in text
    assert "On `jsbsim-full` the paper's one case with printed values loses tracking (A1.3; last paragraph)." in text


def test_tables_quote_the_paper_and_leave_cells_empty(cases):
    overview = overview_table(cases)
    rows = {tuple(r[:2]): r for r in overview.rows}
    assert rows[("[A1.2](#a12)", PRINTED)][2:5] == ["0.016", "0.048", "0.007"]
    assert rows[("[A1.2](#a12)", PRINTED)][8:11] == ["9.47", "20.97", "17.49"]
    assert rows[("[R1](#r1)", PRINTED)][2:] == [""] * 13  # the paper prints nothing for R1
    printed = [r for r in overview.rows if r[1] == PRINTED]
    assert all(r[5:8] == ["", "", ""] and r[-4:] == [""] * 4 for r in printed)  # no printed speed, alpha, n_z, t >= 1 s
    assert overview.header[-2:] == ["peak α (deg)", "n_z min / max (g)"]  # review 11 C1
    assert rows[("", "this run on `paper` (paper model)")][-2:] == ["30", "-7.5 / 15"]
    assert "e_max θ / α, t ≥ 1 s" in overview.header and "min speed change (%)" in overview.header
    a14 = {r[0]: r for r in case_table(cases[2]).rows}
    assert a14["e_max θ, t ≥ 1 s (deg)"][1:3] == ["", "0.22"] and a14["min speed change (%)"][1] == ""
    assert a14["u_max rudder δr (deg)"][1] == "20.93"
    assert a14["peak angle of attack α (deg)"][1:3] == ["", "30"] and a14["load factor n_z, min / max (g)"][2] == "-7.5 / 15"


def test_the_overview_says_whether_the_maneuvers_are_physically_plausible(cases):
    """Review 11 C1: n_z of +15.7 / -9.9 g and alpha past 40 deg were in no sentence."""
    cases[1].metrics["paper"].update(nz_max_g=15.7, nz_min_g=-9.92)
    text = plausibility(cases)
    assert text.startswith("The load factor reaches 15.7 g (A1.2 on `paper`) and -9.92 g (A1.2 on `paper`), far beyond")
    assert "alpha reaches 41.2 deg (A2.1 on `jsbsim`)" in text and "not physically plausible" in text
    for c in cases:
        for m in c.metrics.values():
            m.update(nz_max_g=2.6, nz_min_g=0.5)
    assert "within a fighter's structural limits" in plausibility(cases) and "not physically" not in plausibility(cases)


def test_contents_link_to_the_html_ids(tmp_path):
    blocks = [Heading(1, "Report"), Heading(2, "A1.3b"), Heading(2, "Robustness to speed"), Paragraph("x")]
    toc = contents(blocks)
    assert toc.items == ["[A1.3b](#a13b)", "[Robustness to speed](#robustness-to-speed)"]
    page = to_html([toc, *blocks], tmp_path, "t")
    assert '<h2 id="a13b">' in page and '<a href="#a13b">A1.3b</a>' in page
    assert "- [A1.3b](#a13b)" in to_markdown([toc]) and anchor("Trim of `jsbsim-full`") == "trim-of-jsbsim-full"


def test_the_printed_values_and_our_run_of_the_paper_model_are_told_apart(cases):
    """Issue 22: the row `paper` (our run of the paper's model) sat under `printed` with nothing to tell them
    apart."""
    overview = overview_table(cases)
    page = to_markdown([overview])
    assert overview.header[1] == "values"
    assert "| [A1.2](#a12) | printed in the paper | 0.016 |" in page
    labels = [r[1] for r in overview.rows]
    assert labels[:3] == ["printed in the paper", "this run on `paper` (paper model)", "this run on `jsbsim`"]
    assert "printed" not in " ".join(label for label in labels if label != PRINTED)
    assert case_table(cases[0]).header[1:3] == ["printed in the paper", "this run on `paper` (paper model)"]


def test_f16_paper_plant_is_called_the_identified_f16_model():
    """Issue 22: F16.1's '[paper]' meant the model identified from the F-16."""
    f16 = _case("F16.1", paper=_metrics((0.004, 0.01, 0.011), (15.3, 6.87, 5.0)),
                **{"jsbsim-aircraft": _metrics((0.043, 0.021, 0.084), (15.3, 7.24, 5.29))})
    assert [r[1] for r in overview_table([f16]).rows] == [
        "printed in the paper", "this run on `paper` (identified F-16 model)", "this run on `jsbsim-aircraft`"]
    assert case_table(f16).header[2] == "this run on `paper` (identified F-16 model)"
    assert figure_plant_names(load_case("F16.1")) == {"paper": "identified F-16 model"}
    assert figure_plant_names(load_case("A1.2")) == {}  # a paper case keeps its plants' names in the figures


def _sentences(text: str) -> list[str]:
    return re.split(r"(?<=\.)\s+(?=[A-Z])", text)


def test_summary_compares_one_output_across_two_named_plants_per_sentence(cases):
    """Issue 22: 'changes by at most 0.0054 deg in θ (A1.1, 1.2 to 1.2 deg)'; each comparison of the paper
    model with JSBSim is now a sentence of its own, naming one output, both plants and the unit, its two values
    at enough decimals to differ."""
    cases[0].metrics["jsbsim"]["e_max_deg"]["theta"] = 1.1854
    paragraph = next(t for t in summary_sentences(cases, {}) if t.startswith("From the paper model to JSBSim"))
    sentences = _sentences(paragraph)
    assert len(sentences) == 3  # theta, beta, phi (R1, the only case with alpha, has no JSBSim run here)
    for sentence in sentences:
        assert len({ch for ch in sentence if ch in "θβφα"}) == 1, sentence
        assert "deg on the paper model" in sentence and "deg on JSBSim" in sentence, sentence
        shown = re.search(r"from ([\d.]+) deg on the paper model to ([\d.]+) deg", sentence).groups()
        assert shown[0] != shown[1], sentence
    assert ("The peak of the pitch-attitude error θ changes by at most 0.0054 deg: in A1.1 from 1.180 deg on the "
            "paper model to 1.185 deg on JSBSim.") in sentences


def test_full_aircraft_sentence_compares_the_same_output_on_both_plants(cases):
    """Issue 22: jsbsim-full's largest peak error (φ) was set against the paper model's largest (β)."""
    cases[0].metrics["jsbsim-full"] = _metrics((4.53, 6.27, 6.57), (25.0, 30.0, 24.6), dv=-37.6)
    cases[0].runs["jsbsim-full"] = SimpleNamespace(status="tracking_lost")
    text = summary_sentences(cases, {})[-1]
    assert "roll-angle error φ in A1.1: 6.57 deg on jsbsim-full, against 0.876 deg on the paper model." in text
    assert "1.54" not in text  # the paper model's beta peak, the largest of its outputs
    assert "1 run did not end ok (A1.1 tracking_lost)." in text


def test_one_run_at_a_limit_is_one_time_and_the_robustness_study_is_named_where_it_is(cases):
    """One jsbsim-full run gave "4.5-4.5 s of each run at a limit", and the summary said "The robustness study (its
    own section) separates ..." where that section said the study was not run."""
    cases[0].metrics["jsbsim-full"] = {**_metrics((4.53, 6.27, 6.57), (25.0, 30.0, 24.6), dv=-37.6), "t_at_limit_s": 4.5}
    cases[0].runs["jsbsim-full"] = SimpleNamespace(status="ok")
    alone = summary_sentences(cases, {})[-1]
    assert "(4.5 s of the run at a limit)" in alone
    assert "not run into this folder" in alone and "its own section" not in alone
    assert "its own section" in summary_sentences(cases, {}, robustness=True)[-1]
    cases[1].metrics["jsbsim-full"] = {**cases[0].metrics["jsbsim-full"], "t_at_limit_s": 4.51}
    cases[1].runs["jsbsim-full"] = SimpleNamespace(status="ok")
    assert "(4.5 s of each run at a limit)" in summary_sentences(cases, {})[-1]  # equal to 0.1 s
    cases[1].metrics["jsbsim-full"]["t_at_limit_s"] = 6.0
    assert "(4.5-6.0 s of each run at a limit)" in summary_sentences(cases, {})[-1]


def test_summary_says_no_peak_error_changes_where_none_does(cases):
    """Short runs whose peak is the initial error on both plants: one sentence saying so, not 'changes most: from
    3.000000000 deg to 3.000000000 deg'."""
    for c in cases:
        if "jsbsim" in c.metrics:
            c.metrics["jsbsim"]["e_max_deg"] = dict(c.metrics["paper"]["e_max_deg"])
    paragraph = next(t for t in summary_sentences(cases, {}) if t.startswith("From the paper model to JSBSim"))
    assert "no peak error changes by 1e-9 deg or more: the pitch-attitude error θ" in paragraph
    assert "changes most" not in paragraph and "000000" not in paragraph


def test_a_case_that_ends_off_its_trim_says_so():
    """Review 11 C2, C3: R1 leaves theta (not an output) near 8.5 deg, and F16.1's last command is theta = 0, not its
    trim 1.94 deg; the report said neither."""
    def run(plant, theta, alpha):
        columns = {"t": np.array([0.0, 10.0]), "theta": np.radians([0.0, theta]), "alpha": np.radians([1.0, alpha])}
        return SimpleNamespace(plant_model=plant, column=columns.__getitem__)

    f16 = load_case("F16.1")
    trim = math.degrees(load_flight_condition(f16.plant.flight_condition).theta0_rad)
    [text] = [b.text for b in _end_state_blocks(f16, [run("jsbsim-aircraft", 0.004, 2.028)])]
    assert (f"The schedule's last command (from t = 4 s) is θ = 0 deg, not the trim's {trim:.3g} deg: the aircraft "
            "ends off its trim (at t = 10 s: θ 0.004 deg, α 2.028 deg on `jsbsim-aircraft`).") == text
    [text] = [b.text for b in _end_state_blocks(load_case("R1"), [run("paper", 8.46, 1.5), run("jsbsim", 8.24, 1.5)])]
    assert text.startswith("θ is not an output of R1's (α, β, φ) control, and nothing returns it to the trim's 0 deg: "
                           "at t = 10 s: θ 8.46 deg on `paper`; θ 8.24 deg on `jsbsim`.")
    assert _end_state_blocks(load_case("A1.2"), [run("paper", 0.0, 1.5)]) == []


def test_the_identified_derivatives_table_gives_the_fit_residuals_unit():
    """Review 11 D5: the F16.1 table's 'fit residual' column had no unit."""
    gap = dict.fromkeys(("alpha_total", "alpha_rates", "alpha_gravity", "beta_total"), 0.01)
    blocks = _aircraft_blocks(load_case("F16.1"), {"difference": {"alpha": 0.4}, "gap": gap})
    [table] = [b for b in blocks if isinstance(b, Table) and b.header[0] == "derivative"]
    assert table.header[3:] == ["fit residual (rms, the derivative's unit)", "nonlinearity"]
