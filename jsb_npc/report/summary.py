"""The report's overview and summary: every case x plant in one table beside the paper's printed values, the
per-case tables, and sentences that state the largest differences with their numbers (all measured in the
runs of this report, the printed values quoted verbatim)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping, Sequence

from ..aircraft.flight_condition import load_flight_condition
from ..aircraft.names import CONTROL_NAMES
from ..runs.metrics import TRANSIENT_S
from ..runs.result import RunResult
from ..scenario.schema import Scenario
from .document import Table, anchor
from .numbers import fixed, fmt, verbatim

__all__ = ["CaseRuns", "overview_table", "case_table", "summary_sentences", "plausibility", "SYMBOL", "PRINTED",
           "plant_name", "run_label", "figure_plant_names"]

SYMBOL = {"theta": "θ", "beta": "β", "phi": "φ", "alpha": "α", "aileron": "δa", "rudder": "δr", "elevator": "δe"}
_ANGLES = ("alpha", "beta", "phi", "theta")
_WORDS = {"theta": "pitch-attitude", "beta": "sideslip", "phi": "roll-angle", "alpha": "angle-of-attack"}
#: the label of the paper's own numbers in every table (the rows of this report's runs are `run_label`'s)
PRINTED = "printed in the paper"
#: a measured value within this factor of the printed one is at the printed level (the summary's "reproduces")
_SAME_LEVEL = 2.0
#: a fighter's structural limit load factors (g): the F-16's -3/+9 g
_FIGHTER_LIMITS_G = (-3.0, 9.0)
#: a run's status (not ok) as the summary says it of a case
_STATUS_VERBS = {"tracking_lost": "lose tracking", "diverged": "diverge", "controller_failed": "stop in the controller"}
#: the same of one case
_STATUS_VERB = {"tracking_lost": "loses tracking", "diverged": "diverges", "controller_failed": "stops in the controller"}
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


def _nz_range(m: Mapping) -> str:
    """The load factor's lowest and highest value, '-9.9 / 15.7'."""
    return f"{fmt(m['nz_min_g'])} / {fmt(m['nz_max_g'])}"


def overview_table(cases: Sequence[CaseRuns]) -> Table:
    """Every case x plant: e_max, e_max after the transient, u_max, status, speed change, peak alpha, the load
    factor's range; the
    paper's printed values ('printed in the paper') in the row above each case's runs ('this run on `paper`
    (paper model)', ...), empty where the paper prints nothing."""
    outputs = _position_names(cases)
    header = (["case", "values"] + [f"e_max {o}" for o in outputs] + [f"e_max {o}, t ≥ {TRANSIENT_S:g} s" for o in outputs]
              + [f"u_max {SYMBOL[c]}" for c in CONTROL_NAMES]
              + ["status", "min speed change (%)", "peak α (deg)", "n_z min / max (g)"])
    rows, starts = [], []
    blank = [""] * len(outputs)
    for case in cases:
        starts.append(len(rows))
        rows.append([f"[{case.name}](#{anchor(case.name)})", PRINTED,
                     *(verbatim(v) for v in case.printed("e")), *blank, *(verbatim(v) for v in case.printed("u")),
                     "", "", "", ""])
        for plant, m in case.metrics.items():
            rows.append(["", run_label(case.scenario, plant), *(fmt(m["e_max_deg"][o]) for o in case.scenario.outputs),
                         *(fmt(m["e_max_from_1s_deg"][o]) for o in case.scenario.outputs),
                         *(fmt(m["u_max_deg"][c]) for c in CONTROL_NAMES), case.runs[plant].status,
                         fixed(m["speed_change_pct"], 1), fmt(m["alpha_max_deg"]), _nz_range(m)])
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
    rows.append(["peak angle of attack α (deg)", ""] + [fmt(m["alpha_max_deg"]) for m in metrics])
    rows.append(["load factor n_z, min / max (g)", ""] + [_nz_range(m) for m in metrics])
    rows.append(["time at a control limit (s)", ""] + [fixed(m["t_at_limit_s"], 2) for m in metrics])
    rows.append(["status", ""] + [case.runs[p].status for p in plants])
    return Table(["quantity", PRINTED] + [run_label(case.scenario, p) for p in plants], rows)


def plausibility(cases: Sequence[CaseRuns]) -> str:
    """Whether the flown maneuvers are physically plausible: the load factor's extremes over every run against a
    fighter's structural limits, and the peak alpha, with the case and plant of each."""
    runs = [(c.name, plant, m) for c in cases for plant, m in c.metrics.items()]
    if not runs:
        return ""
    high = max(runs, key=lambda r: r[2]["nz_max_g"])
    low = min(runs, key=lambda r: r[2]["nz_min_g"])
    alpha = max(runs, key=lambda r: r[2]["alpha_max_deg"])
    floor, ceiling = _FIGHTER_LIMITS_G
    beyond = low[2]["nz_min_g"] < floor or high[2]["nz_max_g"] > ceiling
    return (f"The load factor reaches {fmt(high[2]['nz_max_g'])} g ({high[0]} on `{high[1]}`) and "
            f"{fmt(low[2]['nz_min_g'])} g ({low[0]} on `{low[1]}`), "
            + (f"far beyond any airframe's structural limits (a fighter's are about {floor:g}/+{ceiling:g} g)"
               if beyond else f"within a fighter's structural limits ({floor:g}/+{ceiling:g} g)")
            + f", and alpha reaches {fmt(alpha[2]['alpha_max_deg'])} deg ({alpha[0]} on `{alpha[1]}`)"
            + ("" if alpha[1] == "jsbsim-aircraft" else  # its own tables; the others fly the data's constant derivatives
               ", on derivatives that are constants taken at the trim")
            + (": the maneuvers test the law on the model, they are not physically plausible for an aircraft."
               if beyond else "."))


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
        for k, pick in enumerate((min, max)):
            case, output, ours, printed = pick(errors, key=lambda t: t[2] / t[3])
            where = "below" if k == 0 else "above"
            lead = f"Of the printed peak errors{aside}, the paper model's" if k == 0 else "It"
            sentence = (f"{lead} is furthest {where} its printed value by ratio in {case}'s "
                        f"{_output_name(output)[4:]}: {fmt(ours)} deg against {verbatim(printed)} deg printed "
                        f"({fmt(ours / printed, 2)} times)")
            a_case, a_output, a_ours, a_printed = pick(errors, key=lambda t: t[2] - t[3])
            if (a_case, a_output) != (case, output) and (a_ours - a_printed < 0) == (k == 0):
                sentence += (f"; in deg the furthest {where} is {a_case}'s {SYMBOL.get(a_output, a_output)}, "
                             f"{fmt(a_ours)} against {verbatim(a_printed)} deg "
                             f"({fixed(abs(a_ours - a_printed), 3)} deg {'less' if k == 0 else 'more'})")
            text.append(sentence + ".")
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
            shown_a, shown_b, _ = _pair(a, b)
            change = fmt(abs(b - a), 2)
            if k == 0:
                sentences.append(f"From the paper model to JSBSim (the same derivatives, exact kinematics) the peak "
                                 f"of {_output_name(o)} changes most: in {case} from {shown_a} deg on the paper model "
                                 f"to {shown_b} deg on JSBSim.")
            elif sum(o in c.scenario.outputs for c in both) == 1:
                sentences.append(f"The peak of {_output_name(o)} (an output of {case} only) changes by {change} deg: "
                                 f"from {shown_a} deg on the paper model to {shown_b} deg on JSBSim.")
            else:
                sentences.append(f"The peak of {_output_name(o)} changes by at most {change} deg: in {case} from "
                                 f"{shown_a} deg on the paper model to {shown_b} deg on JSBSim.")
    text = [" ".join(sentences)]
    changes = []
    for c in both:
        a, b = c.metrics["paper"], c.metrics["jsbsim"]
        for control in CONTROL_NAMES:
            changes.append((abs(_pct(b["u_max_deg"][control], a["u_max_deg"][control])), c.name, control, c))
    changes.sort(key=lambda ch: ch[:3], reverse=True)
    top = [ch for ch in changes if ch[0] >= 10.0][:3]
    if top:
        said = [_control_change(c, control) for _, _, control, c in top]
        roll_power = (" The aileron's roll power is l_da + l_alpha_da (alpha - alpha0) in the model, 0 at that alpha."
                      if any(near for _, near in said) else "")
        text.append(" ".join(sentence for sentence, _ in said) + roll_power)
    else:
        text.append(f"No control peak changes by more than {changes[0][0]:.0f} % from the paper model to JSBSim.")
    if agreement:
        residual = max(max(v for k, v in a["jsbsim, paper kinematics"].items() if k in _ANGLES)
                       for a in agreement.values())
        rates = max(max(v for k, v in a["jsbsim, paper kinematics"].items() if k not in _ANGLES)
                    for a in agreement.values())
        gap = max(a["gap"]["beta_total"] for a in agreement.values())
        gap_alpha = max(a["gap"]["alpha_total"] for a in agreement.values())
        text.append(f"JSBSim integrates the exact 6-DOF kinematics, whose alpha' and beta' differ from the paper's "
                    f"small-angle equations by up to {fmt(gap_alpha, 2)} and {fmt(gap, 2)} deg/s at the maneuvers' high "
                    f"angle of attack. With the verification switch (`plant.kinematics = \"paper\"`) the two plants agree "
                    f"to within {_rounded_up(residual)} deg in every angle and {_rounded_up(rates)} deg/s in the body "
                    "rates, so the difference is the kinematics, not the aircraft file.")
    return text


def _rounded_up(value: float, digits: int = 2) -> str:
    """`value` rounded up to `digits` significant digits: a bound that holds ('within 0.015' for 0.0143)."""
    if value <= 0:
        return fmt(value, digits)
    step = 10.0 ** (math.floor(math.log10(value)) - digits + 1)
    return fmt(math.ceil(value / step - 1e-9) * step, digits)


def _aileron_null_deg(case: CaseRuns) -> float | None:
    """The alpha (deg) at which the aileron of the case's plant data loses its roll power, l_da + l_alpha_da (alpha -
    alpha0) = 0; None where l_alpha_da is 0."""
    fc = load_flight_condition(case.scenario.plant.flight_condition)
    return math.degrees(fc.alpha0_rad - fc["l_da"] / fc["l_alpha_da"]) if fc["l_alpha_da"] else None


def _control_change(case: CaseRuns, control: str) -> tuple[str, bool]:
    """One control's peak on the paper model and on JSBSim with the time of each, and, for the aileron where peak
    alpha rises, how near that alpha comes to the aileron's loss of roll power (then True)."""
    a, b = case.metrics["paper"], case.metrics["jsbsim"]
    peak_a, peak_b = a["u_max_deg"][control], b["u_max_deg"][control]
    sentence = (f"{case.name}'s {control} peak goes from {fmt(peak_a)} deg at t = {fixed(a['u_max_t_s'][control], 2)} s "
                f"on the paper model to {fmt(peak_b)} deg at t = {fixed(b['u_max_t_s'][control], 2)} s on JSBSim "
                f"({_signed_pct(_pct(peak_b, peak_a))})")
    null = _aileron_null_deg(case) if control == "aileron" else None
    alpha_a, alpha_b = a["alpha_max_deg"], b["alpha_max_deg"]
    if null is not None and alpha_a < alpha_b and alpha_a < null:
        return (sentence + f"; its peak alpha rises from {fixed(alpha_a, 2)} to {fixed(alpha_b, 2)} deg, "
                f"{'toward' if alpha_b < null else 'past'} the {fixed(null, 1)} deg at which the aileron of the "
                "reconstructed data loses its roll power."), True
    return sentence + ".", False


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


def _span(values: Sequence[float], shown=lambda v: fixed(v, 1)) -> str:
    """The range of `values` as `shown` prints them (default to 0.1), "4.5-6.0", or one value where both ends print
    alike, "4.5"."""
    low, high = shown(min(values)), shown(max(values))
    return low if low == high else f"{low}-{high}"


def _in_group(cases: Sequence[CaseRuns], group: str) -> list[CaseRuns]:
    """The cases of a reference group flown on the paper model."""
    return [c for c in cases if c.scenario.reference.get("group") == group and "paper" in c.metrics]


def _peak(case: CaseRuns) -> float:
    """The paper model's largest peak error over the outputs (deg)."""
    return max(case.metrics["paper"]["e_max_deg"].values())


def _printed_peak(case: CaseRuns) -> float | None:
    """The largest printed peak error (deg), None where the paper prints none."""
    printed = [v for v in case.printed("e") if v is not None]
    return max(printed) if printed else None


def _q0_pairs(cases: Sequence[CaseRuns]) -> list[tuple[CaseRuns, CaseRuns]]:
    """(lower q0, higher q0) pairs of cases with printed errors at one plant, controller and lambda_c (A1.1, A1.2)."""
    def key(c: CaseRuns) -> tuple:
        s = c.scenario
        return s.plant.flight_condition, s.controller.flight_condition, s.command.lambda_c

    flown = [c for c in _tracking(cases) if "paper" in c.metrics and _printed_peak(c) is not None]
    return [(a, b) for a in flown for b in flown
            if key(a) == key(b) and a.scenario.controller.q[0] < b.scenario.controller.q[0]]


def _what_holds(cases: Sequence[CaseRuns]) -> str:
    """Which of the paper's results the paper model reproduces on the reconstructed data and which it does not:
    the nominal accuracy (at most _SAME_LEVEL times the printed errors), the ordering in q0, the larger errors
    off-nominal, the control peaks and the off-nominal error levels (within a factor _SAME_LEVEL of the printed
    values both ways); and how many of the paper's cases end not ok on jsbsim-full."""
    holds, differs = [], []
    nominal, off = _in_group(cases, "nominal"), _in_group(cases, "off-nominal")
    printed_nominal = [v for v in map(_printed_peak, nominal) if v is not None]
    if printed_nominal:
        ours, theirs = max(map(_peak, nominal)), max(printed_nominal)
        whose = "the nominal cases'" if len(nominal) > 1 else f"the nominal case's ({nominal[0].name})"
        item = f"{whose} accuracy ({fmt(ours, 2)} deg against {verbatim(theirs)} deg printed)"
        (holds if ours / theirs <= _SAME_LEVEL else differs).append(item)  # as good, or better: it holds
    for low, high in _q0_pairs(cases):
        item = (f"the ordering in q0 ({low.name} at q0 = {low.scenario.controller.q[0]:g} against {high.name} at q0 = "
                f"{high.scenario.controller.q[0]:g}: {fmt(_peak(low), 3)} against {fmt(_peak(high), 3)} deg, printed "
                f"{verbatim(_printed_peak(low))} against {verbatim(_printed_peak(high))} deg)")
        same = (_peak(low) > _peak(high)) == (_printed_peak(low) > _printed_peak(high))
        (holds if same else differs).append(item)
    printed_off = [v for v in map(_printed_peak, off) if v is not None]
    if nominal and printed_nominal and printed_off:
        larger = max(map(_peak, off)) > max(map(_peak, nominal))
        (holds if larger == (max(printed_off) > max(printed_nominal)) else differs).append(
            "the larger errors off-nominal")
    with_print = [c for c in cases if "paper" in c.metrics and c.scenario.reference.get("u_max_deg")]
    u_ratios = [c.metrics["paper"]["u_max_deg"][control] / printed for c in with_print
                for control, printed in zip(CONTROL_NAMES, c.printed("u")) if printed]
    if u_ratios:
        item = f"the control peaks ({_span(u_ratios, lambda v: fmt(v, 2))} times the printed ones)"
        (holds if 1 / _SAME_LEVEL <= min(u_ratios) and max(u_ratios) <= _SAME_LEVEL else differs).append(item)
    e_ratios = [c.metrics["paper"]["e_max_deg"][o] / printed for c in off
                for o, printed in zip(c.scenario.outputs, c.printed("e")) if printed]
    if e_ratios:
        item = (f"the off-nominal error levels ({_span(e_ratios, lambda v: fmt(v, 2))} times the printed ones, output "
                "by output)")
        (holds if 1 / _SAME_LEVEL <= min(e_ratios) and max(e_ratios) <= _SAME_LEVEL else differs).append(item)
    text = []
    if holds:
        text.append(f"On the reconstructed data the paper model reproduces {_listed(holds)}.")
    if differs:
        text.append(f"It does not reproduce {_listed(differs, 'or')}." if holds else
                    f"On the reconstructed data the paper model does not reproduce {_listed(differs, 'or')}.")
    printed_cases = [c for c in cases if "jsbsim-full" in c.runs and c.scenario.reference.get("e_max_deg")]
    lost = [c for c in printed_cases if c.runs["jsbsim-full"].status != "ok"]
    if lost:
        statuses = dict.fromkeys(c.runs["jsbsim-full"].status for c in lost)
        count = ("the paper's one case" if len(printed_cases) == 1 else
                 f"all {len(lost)} of the paper's cases" if len(lost) == len(printed_cases)
                 else f"{len(lost)} of the paper's {len(printed_cases)} cases")
        text.append(f"On `jsbsim-full` {count} with printed values "
                    f"{_listed([_verb(s, len(lost)) for s in statuses], 'or')} "
                    f"({', '.join(c.name for c in lost)}; last paragraph).")
    elif printed_cases:
        text.append(f"On `jsbsim-full` the paper's {len(printed_cases)} cases with printed values all end ok.")
    return " ".join(text)


def _verb(status: str, cases: int) -> str:
    """What `cases` runs that ended `status` did: 'lose tracking', 'loses tracking' for one."""
    if cases == 1:
        return _STATUS_VERB.get(status, f"ends {status}")
    return _STATUS_VERBS.get(status, f"end {status}")


def _listed(items: Sequence[str], conjunction: str = "and") -> str:
    """'a', 'a and b', 'a, b and c' (or another conjunction)."""
    return items[0] if len(items) == 1 else f"{', '.join(items[:-1])} {conjunction} {items[-1]}"


def summary_sentences(cases: Sequence[CaseRuns], agreement: Mapping[str, dict], robustness: bool = False) -> list[str]:
    """The summary's paragraphs: tracking on the paper model and what of the paper's results it reproduces, the
    largest differences from the printed values, from the paper model to JSBSim, and on the full-nonlinear aircraft
    (`robustness`: the robustness study is in the report's folder)."""
    text: list[str] = []
    nominal, off = _in_group(cases, "nominal"), _in_group(cases, "off-nominal")
    if nominal:
        sentence = (f"On the paper's own model the law tracks the nominal case{'s' if len(nominal) > 1 else ''} "
                    f"({', '.join(c.name for c in nominal)}) "
                    f"to within {fmt(max(map(_peak, nominal)), 2)} deg in every output")
        if off:
            sentence += (f", and the off-nominal ones (plant and controller at different flight conditions, "
                         f"{' and '.join(c.name for c in off)}) to within {fmt(max(map(_peak, off)), 2)} deg")
        text.append(sentence + ". " + _what_holds(cases))
    initial = [c for c in cases if c.scenario.reference.get("group") == "initial-error" and "paper" in c.metrics]
    for c in initial:
        after = c.metrics["paper"]["e_max_from_1s_deg"]
        text.append(f"{c.name}'s e_max is its initial error; from t = {TRANSIENT_S:g} s on its peak errors are "
                    + ", ".join(f"{fmt(v, 2)} deg in {SYMBOL.get(o, o)}" for o, v in after.items()) + " on the paper model.")
    text += _against_printed(cases)
    text += _jsbsim_changes(cases, agreement)
    text += _full_aircraft(cases, robustness)
    return text
