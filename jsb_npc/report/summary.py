"""The report's overview and summary: every case x plant in one table beside the paper's printed values, the
per-case tables, and sentences that state the largest differences with their numbers (all measured in the
runs of this report, the printed values quoted verbatim)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping, Sequence

from ..aircraft.names import CONTROL_NAMES
from ..runs.metrics import TRANSIENT_S
from ..runs.result import RunResult
from ..scenario.schema import Scenario
from .document import Table, anchor
from .numbers import fixed, fmt, verbatim

__all__ = ["CaseRuns", "overview_table", "case_table", "summary_sentences", "SYMBOL", "PRINTED", "plant_name",
           "run_label", "figure_plant_names"]

SYMBOL = {"theta": "θ", "beta": "β", "phi": "φ", "alpha": "α", "aileron": "δa", "rudder": "δr", "elevator": "δe"}
_WORDS = {"theta": "pitch-attitude", "beta": "sideslip", "phi": "roll-angle", "alpha": "angle-of-attack"}
#: the label of the paper's own numbers in every table (the rows of this report's runs are `run_label`'s)
PRINTED = "printed in the paper"
#: how a reader calls a JSBSim aircraft (`plant.aircraft`)
_AIRCRAFT_TITLES = {"f16": "F-16"}


def plant_name(case: Scenario, plant: str) -> str:
    """What `plant` flies in `case`, for a reader: 'paper model' (our run of the paper's model on the
    reconstructed data), 'identified F-16 model' (the paper plant of an aircraft case such as F16.1: the model
    identified from the aircraft), 'JSBSim' (the paper's derivatives), else the plant's name."""
    if plant == "paper" and case.plant.model == "jsbsim-aircraft":
        aircraft = str(case.plant.aircraft)
        return f"identified {_AIRCRAFT_TITLES.get(aircraft, aircraft)} model"
    return {"paper": "paper model", "jsbsim": "JSBSim"}.get(plant, plant)


def run_label(case: Scenario, plant: str) -> str:
    """A table's label of this report's run of `case` on `plant`: 'this run on `paper` (paper model)',
    'this run on `jsbsim-full`'."""
    name = plant_name(case, plant)
    return f"this run on `{plant}`" + (f" ({name})" if plant == "paper" else "")


def figure_plant_names(case: Scenario) -> dict[str, str]:
    """The plants a case's figures rename in their legends: an aircraft case's `paper` plant is the identified
    model; the others keep the plant's name."""
    return {"paper": plant_name(case, "paper")} if case.plant.model == "jsbsim-aircraft" else {}


@dataclass
class CaseRuns:
    """One case of the report: its scenario (with the printed values) and its runs by plant, metrics computed once."""

    scenario: Scenario
    runs: Mapping[str, RunResult]
    metrics: Mapping[str, dict]

    @classmethod
    def of(cls, scenario: Scenario, results: Sequence[RunResult]) -> "CaseRuns":
        return cls(scenario, {r.plant_model: r for r in results}, {r.plant_model: r.metrics for r in results})

    @property
    def name(self) -> str:
        return self.scenario.name

    def printed(self, kind: str) -> list:
        """The paper's printed e_max ('e') or u_max ('u') values, None where it prints none."""
        key, n = ("e_max_deg", len(self.scenario.outputs)) if kind == "e" else ("u_max_deg", len(CONTROL_NAMES))
        return list(self.scenario.reference.get(key) or [None] * n)


def _position_names(cases: Sequence[CaseRuns]) -> list[str]:
    """Header names of the output positions: 'θ', or 'θ / α' where the cases differ (R1 controls alpha)."""
    width = max(len(c.scenario.outputs) for c in cases)
    names = []
    for i in range(width):
        seen = list(dict.fromkeys(SYMBOL.get(c.scenario.outputs[i], c.scenario.outputs[i]) for c in cases
                                  if i < len(c.scenario.outputs)))
        names.append(" / ".join(seen))
    return names


def overview_table(cases: Sequence[CaseRuns]) -> Table:
    """Every case x plant: e_max, e_max after the transient, u_max, status, speed change, peak load factor; the
    paper's printed values ('printed in the paper') in the row above each case's runs ('this run on `paper`
    (paper model)', ...), empty where the paper prints nothing."""
    outputs = _position_names(cases)
    header = (["case", "values"] + [f"e_max {o}" for o in outputs] + [f"e_max {o}, t ≥ {TRANSIENT_S:g} s" for o in outputs]
              + [f"u_max {SYMBOL[c]}" for c in CONTROL_NAMES] + ["status", "min speed change (%)", "peak n_z (g)"])
    rows, starts = [], []
    blank = [""] * len(outputs)
    for case in cases:
        starts.append(len(rows))
        rows.append([f"[{case.name}](#{anchor(case.name)})", PRINTED,
                     *(verbatim(v) for v in case.printed("e")), *blank, *(verbatim(v) for v in case.printed("u")), "", "", ""])
        for plant, m in case.metrics.items():
            rows.append(["", run_label(case.scenario, plant), *(fmt(m["e_max_deg"][o]) for o in case.scenario.outputs),
                         *(fmt(m["e_max_from_1s_deg"][o]) for o in case.scenario.outputs),
                         *(fmt(m["u_max_deg"][c]) for c in CONTROL_NAMES), case.runs[plant].status,
                         fixed(m["speed_change_pct"], 1), fmt(m["nz_max_g"])])
    return Table(header, rows, group_starts=starts)


def case_table(case: CaseRuns) -> Table:
    """One case: each quantity per plant beside the printed value."""
    outputs = case.scenario.outputs
    plants = list(case.metrics)
    metrics = [case.metrics[p] for p in plants]
    printed_e, printed_u = case.printed("e"), case.printed("u")
    rows = [[f"e_max {SYMBOL.get(o, o)} (deg)", verbatim(printed_e[i])] + [fmt(m["e_max_deg"][o]) for m in metrics]
            for i, o in enumerate(outputs)]
    rows += [[f"e_max {SYMBOL.get(o, o)}, t ≥ {TRANSIENT_S:g} s (deg)", ""] + [fmt(m["e_max_from_1s_deg"][o]) for m in metrics]
             for o in outputs]
    rows += [[f"u_max {c} {SYMBOL[c]} (deg)", verbatim(printed_u[i])] + [fmt(m["u_max_deg"][c]) for m in metrics]
             for i, c in enumerate(CONTROL_NAMES)]
    rows.append(["min speed change (%)", ""] + [fixed(m["speed_change_pct"], 1) for m in metrics])
    rows.append(["peak load factor n_z (g)", ""] + [fmt(m["nz_max_g"]) for m in metrics])
    rows.append(["time at a control limit (s)", ""] + [fixed(m["t_at_limit_s"], 2) for m in metrics])
    rows.append(["status", ""] + [case.runs[p].status for p in plants])
    return Table(["quantity", PRINTED] + [run_label(case.scenario, p) for p in plants], rows)


def _pct(ours: float, theirs: float) -> float:
    return 100.0 * (ours / theirs - 1.0)


def _signed_pct(value: float) -> str:
    return f"{'+' if value >= 0 else '-'}{abs(value):.0f} %"


def _relative(ours: float, printed: float) -> str:
    """'twice the printed value', '1.6 times the printed value', '41 % below the printed value'."""
    ratio = ours / printed
    if ratio >= 1.5:
        return "twice the printed value" if round(ratio, 1) == 2.0 else f"{ratio:.1f} times the printed value"
    return f"{abs(_pct(ours, printed)):.0f} % {'above' if ratio >= 1 else 'below'} the printed value"


def _pct_span(lo: float, hi: float) -> str:
    """'18-41 % above the printed values', '4 % below to 34 % above the printed values'."""
    if lo >= 0 or hi <= 0:
        a, b = sorted((abs(lo), abs(hi)))
        word = "above" if lo >= 0 else "below"
        span = f"{a:.0f}" if f"{a:.0f}" == f"{b:.0f}" else f"{a:.0f}-{b:.0f}"
        return f"{span} % {word} the printed values"
    return f"from {abs(lo):.0f} % below to {hi:.0f} % above the printed values"


def _pair(a: float, b: float) -> tuple[str, str, str]:
    """(a, b, |b - a|) in deg at one number of decimals: enough for 3 significant digits of the larger and for
    the difference to show (1.180, 1.185, 0.005, not 1.2 to 1.2)."""
    big, diff = max(abs(a), abs(b)), abs(b - a)
    decimals = max(0, 2 - math.floor(math.log10(big))) if big > 0 else 0
    while diff > 0 and decimals < 9 and abs(abs(round(b, decimals) - round(a, decimals)) - diff) > 0.25 * diff:
        decimals += 1
    return fixed(a, decimals), fixed(b, decimals), fixed(diff, decimals)


def _output_name(output: str) -> str:
    """'the pitch-attitude error θ'."""
    return f"the {_WORDS.get(output, output)} error {SYMBOL.get(output, output)}"


def _tracking(cases: Sequence[CaseRuns]) -> list[CaseRuns]:
    """The cases whose e_max measures tracking (not A1.4's, which is its initial error), or all if none."""
    return [c for c in cases if c.scenario.reference.get("group") != "initial-error"] or list(cases)


def _against_printed(cases: Sequence[CaseRuns]) -> list[str]:
    """Paper model against the printed peaks: per control the largest difference and the range of the others;
    the tracking errors furthest below and above their printed values (one comparison per sentence)."""
    text = []
    with_print = [c for c in cases if "paper" in c.metrics and c.scenario.reference.get("u_max_deg")]
    if not with_print:
        return text
    controls = []
    for j, control in enumerate(CONTROL_NAMES):
        pairs = [(c.name, c.metrics["paper"]["u_max_deg"][control], c.printed("u")[j]) for c in with_print
                 if c.printed("u")[j]]
        if pairs:
            controls.append((control, pairs))
    controls.sort(key=lambda cp: -max(abs(_pct(o, p)) for _, o, p in cp[1]))
    for k, (control, pairs) in enumerate(controls):
        pairs = sorted(pairs, key=lambda t: -abs(_pct(t[1], t[2])))
        (case, ours, printed), rest = pairs[0], pairs[1:]
        lead = ("Against the printed peaks, the paper model's largest difference is in the" if k == 0
                else "On the paper model, the")
        sentence = (f"{lead} {control} peak: {_relative(ours, printed)} in {case} ({fmt(ours)} against "
                    f"{verbatim(printed)} deg printed)")
        if rest:
            others = [_pct(o, p) for _, o, p in rest]
            sentence += f", {_pct_span(min(others), max(others))} in the other cases with a printed value"
        text.append(sentence + ".")
    errors = [(c.name, o, c.metrics["paper"]["e_max_deg"][o], c.printed("e")[i]) for c in with_print
              if c.scenario.reference.get("group") != "initial-error" for i, o in enumerate(c.scenario.outputs)
              if c.printed("e")[i]]
    if errors:
        initial = [c.name for c in with_print if c.scenario.reference.get("group") == "initial-error"]
        aside = f" ({', '.join(initial)}: initial errors, left out)" if initial else ""
        for k, (case, output, ours, printed) in enumerate((min(errors, key=lambda t: t[2] / t[3]),
                                                          max(errors, key=lambda t: t[2] / t[3]))):
            where = "below" if k == 0 else "above"
            lead = f"Of the printed peak errors{aside}, the paper model's" if k == 0 else "It"
            text.append(f"{lead} is furthest {where} its printed value in {case}'s {_output_name(output)[4:]}: "
                        f"{fmt(ours)} deg "
                        f"against {verbatim(printed)} deg printed.")
        text.append("The reconstructed data set the numbers, not only the law.")
    return [" ".join(text)] if text else []


def _jsbsim_changes(cases: Sequence[CaseRuns], agreement: Mapping[str, dict]) -> list[str]:
    """Paper model -> JSBSim: per output the largest change of its peak error, per control the changes of
    10 % or more, one sentence each with both plants' values."""
    both = [c for c in _tracking(cases) if {"paper", "jsbsim"} <= set(c.metrics)]
    if not both:
        return []
    by_output: dict[str, tuple[float, str, float, float]] = {}  # output -> (change, case, paper, jsbsim)
    for c in both:
        a, b = c.metrics["paper"], c.metrics["jsbsim"]
        for o in c.scenario.outputs:
            d = abs(b["e_max_deg"][o] - a["e_max_deg"][o])
            if d > by_output.get(o, (-1.0,))[0]:
                by_output[o] = (d, c.name, a["e_max_deg"][o], b["e_max_deg"][o])
    order = sorted(by_output, key=lambda o: -by_output[o][0])
    sentences = []
    if all(by_output[o][0] < 5e-10 for o in order):  # none shows at _pair's 9 decimals: the initial errors, say
        common = ", ".join(f"{_output_name(o)} {fmt(by_output[o][2])} deg in {by_output[o][1]}" for o in order)
        sentences.append("From the paper model to JSBSim (the same derivatives, exact kinematics) no peak error "
                         f"changes by 1e-9 deg or more: {common} on both.")
    else:
        for k, o in enumerate(order):
            _, case, a, b = by_output[o]
            shown_a, shown_b, change = _pair(a, b)
            if k == 0:
                sentences.append(f"From the paper model to JSBSim (the same derivatives, exact kinematics) the peak "
                                 f"of {_output_name(o)} changes most: in {case} from {shown_a} deg on the paper model "
                                 f"to {shown_b} deg on JSBSim.")
            else:
                sentences.append(f"The peak of {_output_name(o)} changes by at most {change} deg: in {case} from "
                                 f"{shown_a} deg on the paper model to {shown_b} deg on JSBSim.")
    text = [" ".join(sentences)]
    changes = []
    for c in both:
        a, b = c.metrics["paper"], c.metrics["jsbsim"]
        for control in CONTROL_NAMES:
            changes.append((abs(_pct(b["u_max_deg"][control], a["u_max_deg"][control])), c.name, control,
                            a["u_max_deg"][control], b["u_max_deg"][control]))
    changes.sort(reverse=True)
    top = [ch for ch in changes if ch[0] >= 10.0][:3]
    if top:
        text.append(" ".join(f"{case}'s {control} peak goes from {fmt(a)} deg on the paper model to {fmt(b)} deg on "
                             f"JSBSim ({_signed_pct(_pct(b, a))})." for _, case, control, a, b in top))
    else:
        text.append(f"No control peak changes by more than {changes[0][0]:.0f} % from the paper model to JSBSim.")
    if agreement:
        residual = max(max(v for k, v in a["jsbsim, paper kinematics"].items() if k in ("alpha", "beta", "phi", "theta"))
                       for a in agreement.values())
        gap = max(a["gap"]["beta_total"] for a in agreement.values())
        gap_alpha = max(a["gap"]["alpha_total"] for a in agreement.values())
        text.append(f"JSBSim integrates the exact 6-DOF kinematics, whose alpha' and beta' differ from the paper's "
                    f"small-angle equations by up to {fmt(gap_alpha, 2)} and {fmt(gap, 2)} deg/s at the maneuvers' high "
                    f"angle of attack. With the verification switch (`plant.kinematics = \"paper\"`) the two plants agree "
                    f"to within {fmt(residual, 2)} deg in every angle, so the difference is the kinematics, not the "
                    "aircraft file.")
    return text


def _full_aircraft(cases: Sequence[CaseRuns], robustness: bool) -> list[str]:
    """jsbsim-full: speed loss, load factor, saturation, its largest peak error beside the paper model's peak of
    the same output in the same case, the runs that did not end ok; and the robustness study, which separates the
    actuators from the speed loss, where it is (`robustness`: in the report's folder) or how to fly it."""
    full = [c for c in cases if "jsbsim-full" in c.metrics]
    if not full:
        return []
    m = {c.name: c.metrics["jsbsim-full"] for c in full}
    loss = min(v["speed_change_pct"] for v in m.values())
    lossy = min(m, key=lambda k: m[k]["speed_change_pct"])
    nz = max(v["nz_max_g"] for v in m.values())
    tracking = {c.name for c in _tracking(full)}
    worst = max(tracking, key=lambda k: max(m[k]["e_max_deg"].values()))
    output = max(m[worst]["e_max_deg"], key=m[worst]["e_max_deg"].get)
    limit = [v["t_at_limit_s"] for v in m.values()]
    not_ok = [f"{k} {c.runs['jsbsim-full'].status}" for k, c in zip(m, full) if c.runs["jsbsim-full"].status != "ok"]
    paper = {c.name: c.metrics["paper"] for c in full if "paper" in c.metrics}
    text = [f"On the full-nonlinear aircraft (`jsbsim-full`) the speed is free: the maneuvers cost up to {-loss:.0f} % "
            f"of the speed ({lossy}) at up to {fmt(nz)} g.",
            (f"Its plausible actuators saturate ({_span(limit)} s of {'each' if len(limit) > 1 else 'the'} run at a "
             "limit)."
             if max(limit) > 0 else "Its controls stay within the actuator limits."),
            f"Its largest peak tracking error is that of {_output_name(output)} in {worst}: "
            f"{fmt(m[worst]['e_max_deg'][output])} deg on jsbsim-full"
            + (f", against {fmt(paper[worst]['e_max_deg'][output])} deg on the paper model." if worst in paper
               else ".")]
    if not_ok:
        text.append(f"{len(not_ok)} run{'s' if len(not_ok) != 1 else ''} did not end ok ({', '.join(not_ok)}).")
    text.append("The robustness study (its own section) separates the actuators from the speed loss." if robustness
                else "The robustness study (`jsb-npc robustness`, not run into this folder) would separate the "
                     "actuators from the speed loss.")
    return [" ".join(text)]


def _span(values: Sequence[float]) -> str:
    """The range of `values` to 0.1, "4.5-6.0", or one value where both ends print alike, "4.5"."""
    low, high = fixed(min(values), 1), fixed(max(values), 1)
    return low if low == high else f"{low}-{high}"


def summary_sentences(cases: Sequence[CaseRuns], agreement: Mapping[str, dict], robustness: bool = False) -> list[str]:
    """The summary's paragraphs: tracking on the paper model, the largest differences from the printed values,
    from the paper model to JSBSim, and on the full-nonlinear aircraft (`robustness`: the robustness study is in
    the report's folder)."""
    text: list[str] = []

    def worst(group: str) -> tuple[float, list[str]] | None:
        names = [c.name for c in cases if c.scenario.reference.get("group") == group and "paper" in c.metrics]
        values = [max(c.metrics["paper"]["e_max_deg"].values()) for c in cases if c.name in names]
        return (max(values), names) if values else None

    nominal, off = worst("nominal"), worst("off-nominal")
    if nominal:
        sentence = (f"On the paper's own model the law tracks the nominal cases ({', '.join(nominal[1])}) to within "
                    f"{fmt(nominal[0], 2)} deg in every output")
        if off:
            sentence += (f", and the off-nominal ones (plant and controller at different flight conditions, "
                         f"{' and '.join(off[1])}) to within {fmt(off[0], 2)} deg")
        text.append(sentence + ": the paper's qualitative results hold on the reconstructed data.")
    initial = [c for c in cases if c.scenario.reference.get("group") == "initial-error" and "paper" in c.metrics]
    for c in initial:
        after = c.metrics["paper"]["e_max_from_1s_deg"]
        text.append(f"{c.name}'s e_max is its initial error; from t = {TRANSIENT_S:g} s on its peak errors are "
                    + ", ".join(f"{fmt(v, 2)} deg in {SYMBOL.get(o, o)}" for o, v in after.items()) + " on the paper model.")
    text += _against_printed(cases)
    text += _jsbsim_changes(cases, agreement)
    text += _full_aircraft(cases, robustness)
    return text
