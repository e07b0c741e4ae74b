"""The report's overview and summary: every case x plant in one table beside the paper's printed values, the
per-case tables, and sentences that state the largest differences with their numbers (all measured in the
runs of this report, the printed values quoted verbatim)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping, Sequence

from ..aircraft.model import CONTROL_NAMES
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


def _relative(ours: float, theirs: float) -> str:
    """'twice the paper's', '1.6 times the paper's', '41 % below the paper's'."""
    ratio = ours / theirs
    if ratio >= 1.5:
        return "twice the paper's" if round(ratio, 1) == 2.0 else f"{ratio:.1f} times the paper's"
    return f"{abs(_pct(ours, theirs)):.0f} % {'above' if ratio >= 1 else 'below'} the paper's"


def _pct_span(lo: float, hi: float) -> str:
    """'18-41 % above the paper's', '4 % below to 34 % above the paper's'."""
    if lo >= 0 or hi <= 0:
        a, b = sorted((abs(lo), abs(hi)))
        word = "above" if lo >= 0 else "below"
        return f"{a:.0f} % {word} the paper's" if f"{a:.0f}" == f"{b:.0f}" else f"{a:.0f}-{b:.0f} % {word} the paper's"
    return f"from {abs(lo):.0f} % below to {hi:.0f} % above the paper's"


def _tracking(cases: Sequence[CaseRuns]) -> list[CaseRuns]:
    """The cases whose e_max measures tracking (not A1.4's, which is its initial error), or all if none."""
    return [c for c in cases if c.scenario.reference.get("group") != "initial-error"] or list(cases)


def _against_printed(cases: Sequence[CaseRuns]) -> list[str]:
    """Paper model against the printed peaks: per control the largest difference and the range of the others;
    the tracking error furthest from its printed value."""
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
        lead = ("Against the printed peaks, the paper model's largest difference is in the" if k == 0 else "The")
        sentence = (f"{lead} {control} peak: {_relative(ours, printed)} in {case} ({fmt(ours)} against "
                    f"{verbatim(printed)} deg)")
        if rest:
            others = [_pct(o, p) for _, o, p in rest]
            sentence += f", {_pct_span(min(others), max(others))} in the other cases with a printed value"
        text.append(sentence + ".")
    errors = [(c.name, o, c.metrics["paper"]["e_max_deg"][o], c.printed("e")[i]) for c in with_print
              if c.scenario.reference.get("group") != "initial-error" for i, o in enumerate(c.scenario.outputs)
              if c.printed("e")[i]]
    if errors:
        smaller = min(errors, key=lambda t: t[2] / t[3])
        larger = max(errors, key=lambda t: t[2] / t[3])
        initial = [c.name for c in with_print if c.scenario.reference.get("group") == "initial-error"]
        aside = f" ({', '.join(initial)}: initial errors, left out)" if initial else ""
        text.append(f"Of the printed peak errors{aside}, ours is furthest below "
                    f"in {smaller[0]} {SYMBOL.get(smaller[1], smaller[1])} ({fmt(smaller[2])} against {verbatim(smaller[3])}"
                    f" deg) and furthest above in {larger[0]} {SYMBOL.get(larger[1], larger[1])} ({fmt(larger[2])} "
                    f"against {verbatim(larger[3])} deg): the reconstructed data set the numbers, not only the law.")
    return [" ".join(text)] if text else []


def _jsbsim_changes(cases: Sequence[CaseRuns], agreement: Mapping[str, dict]) -> list[str]:
    """Paper model -> JSBSim: the largest change of each quantity, with its numbers."""
    both = [c for c in _tracking(cases) if {"paper", "jsbsim"} <= set(c.metrics)]
    if not both:
        return []
    changes = []  # (abs change, text)
    by_output: dict[str, tuple[float, str]] = {}
    for c in both:
        a, b = c.metrics["paper"], c.metrics["jsbsim"]
        for o in c.scenario.outputs:
            d = abs(b["e_max_deg"][o] - a["e_max_deg"][o])
            if d > by_output.get(o, (-1.0, ""))[0]:
                by_output[o] = (d, f"{c.name}, {fmt(a['e_max_deg'][o], 2)} to {fmt(b['e_max_deg'][o], 2)} deg")
    grown = max(by_output, key=lambda o: by_output[o][0])
    text = [f"On JSBSim with the paper's derivatives the {_WORDS.get(grown, grown)} error changes most ("
            f"{by_output[grown][1]})."]
    others = [o for o in by_output if o != grown]
    if others:
        text[-1] += (" The other peak errors change by at most " + ", ".join(
            f"{fmt(by_output[o][0], 2)} deg in {SYMBOL.get(o, o)} ({by_output[o][1]})" for o in others) + ".")
    for c in both:
        a, b = c.metrics["paper"], c.metrics["jsbsim"]
        for control in CONTROL_NAMES:
            changes.append((abs(_pct(b["u_max_deg"][control], a["u_max_deg"][control])), c.name, control,
                            a["u_max_deg"][control], b["u_max_deg"][control]))
    changes.sort(reverse=True)
    top = [ch for ch in changes if ch[0] >= 10.0][:3]
    if top:
        text.append("The control peaks move more: " + "; ".join(
            f"{case}'s {control} peak goes from {fmt(a)} deg (paper model) to {fmt(b)} deg (JSBSim, "
            f"{_signed_pct(_pct(b, a))})" for _, case, control, a, b in top) + ".")
    else:
        text.append(f"No control peak changes by more than {changes[0][0]:.0f} %.")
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


def _full_aircraft(cases: Sequence[CaseRuns]) -> list[str]:
    full = [c for c in cases if "jsbsim-full" in c.metrics]
    if not full:
        return []
    m = {c.name: c.metrics["jsbsim-full"] for c in full}
    loss = min(v["speed_change_pct"] for v in m.values())
    lossy = min(m, key=lambda k: m[k]["speed_change_pct"])
    nz = max(v["nz_max_g"] for v in m.values())
    tracking = {c.name for c in _tracking(full)}
    worst = max(tracking, key=lambda k: max(m[k]["e_max_deg"].values()))
    limit = [v["t_at_limit_s"] for v in m.values()]
    not_ok = [f"{k} {c.runs['jsbsim-full'].status}" for k, c in zip(m, full) if c.runs["jsbsim-full"].status != "ok"]
    paper = {c.name: c.metrics["paper"] for c in full if "paper" in c.metrics}
    text = (f"On the full-nonlinear aircraft the speed is free: the maneuvers cost up to {-loss:.0f} % of the speed "
            f"({lossy}) at up to {fmt(nz)} g; "
            + (f"the plausible actuators saturate ({fixed(min(limit), 1)}-{fixed(max(limit), 1)} s of each run at a limit)"
               if max(limit) > 0 else "the controls stay within the actuator limits")
            + f" and the peak tracking error reaches {fmt(max(m[worst]['e_max_deg'].values()))} deg "
            f"({worst}" + (f", against {fmt(max(paper[worst]['e_max_deg'].values()))} deg on the paper model)"
                          if worst in paper else ")"))
    text += (f"; {len(not_ok)} run{'s' if len(not_ok) != 1 else ''} did not end ok ({', '.join(not_ok)})." if not_ok
             else ".")
    return [text + " The robustness study (its own section) separates the actuators from the speed loss."]


def summary_sentences(cases: Sequence[CaseRuns], agreement: Mapping[str, dict]) -> list[str]:
    """The summary's paragraphs: tracking on the paper model, the largest differences from the printed values,
    from the paper model to JSBSim, and on the full-nonlinear aircraft."""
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
    text += _full_aircraft(cases)
    return text
