"""`jsb-npc reproduce`: every paper case on each plant; report.md and a self-contained report.html."""

from __future__ import annotations

import json
import math
import time
from functools import partial
from pathlib import Path
from typing import Sequence

import numpy as np

from ..aircraft.airframe import default_actuators
from ..aircraft.flight_condition import DERIVATIVE_NAMES, load_flight_condition
from ..atomic import write_text_atomic
from ..errors import UserError
from ..plants.options import PLANT_MODELS
from ..runs.output import COMPACT_HISTORY_EVERY, check_history_options, check_run_folder, run_directory_name
from ..runs.metrics import TRANSIENT_S
from ..runs.meta import run_metadata
from ..scenario.schema import Scenario, TimingSpec
from ..scenario.shipped import (AIRCRAFT_CASES, REPRODUCED_CASES, THEORY_CASES, case_names, load_case,
                                shipped_case_name)
from ..jit import cache_dir
from ..sim.build import run_scenario
from ..sim.warm import warm_up
from ..studies.pool import run_in_processes, worker_count
from ..user_cache import cache_note
from .agreement import max_kinematic_gap, max_state_difference
from .document import Block, Heading, Image, Paragraph, Table, contents, literal, to_html, to_markdown
from .certificate_figures import plot_certificate
from .figures import plot_errors, plot_history
from .laws import laws_blocks, margin_rows
from .numbers import fixed, fmt
from .zero_dynamics import (PLAIN_SUFFIX, ZERO_DYNAMICS_PLANTS, plot_zero_dynamics, zero_dynamics_blocks,
                            zero_dynamics_runs)
from .summary import (PRINTED, SYMBOL, CaseRuns, case_table, figure_plant_names, overview_table, plausibility,
                      summary_sentences)

__all__ = ["reproduce", "off_nominal", "CERTIFIED_PLANTS", "DEFAULT_PLANTS", "RECONSTRUCTION_NOTE", "HISTORY_EVERY", "HISTORY_FORMAT", "case_plants"]

DEFAULT_PLANTS = PLANT_MODELS
#: reproduce keeps every 10th row of each 1-kHz history (100 Hz) as CSV: a tenth of the full-rate size
HISTORY_EVERY = COMPACT_HISTORY_EVERY
HISTORY_FORMAT = "csv"

FIGURE_FORMATS = ("svg", "pdf")

RECONSTRUCTION_NOTE = (
    "**The aircraft data are a reconstruction.** The paper does not print its aerodynamic derivatives. "
    "FC1 is the public data set of ACM TOMS Algorithm 596 (Mehra, Kessel & Carroll 1977), which has the same "
    "model structure and cites the paper's Refs. 16-17; FC2 is derived from FC1 by dynamic-pressure scaling "
    "(provenance in each data file, quoted in the section 'Aircraft data' below). Differences from the paper's printed "
    "values are expected and measure the data and the project's reading of the paper's damaged equations (the "
    "reading notes, docs/paper-errata.md), not only the law."
)
_STATE_UNITS = {"p": "deg/s", "q": "deg/s", "r": "deg/s"}
#: a last command further than this from its output's trim value leaves the aircraft off its trim (deg)
_OFF_TRIM_DEG = 0.01


def _figure_names(scenario: Scenario) -> tuple[str, str]:
    """(errors figure, six-panel figure) file names; the paper's figure number leads where it has one."""
    case, n = scenario.name, scenario.reference.get("figure")
    errors = f"fig{n}-{case}-errors.png" if n and n != 2 else f"{case}-errors.png"
    panels = f"fig2-{case}-panels.png" if n == 2 else f"{case}-panels.png"
    return errors, panels


def case_plants(case: Scenario, plants: Sequence[str]) -> tuple[str, ...]:
    """The plants a case flies on: a paper case on all but jsbsim-aircraft; an aircraft case (plant.model =
    jsbsim-aircraft, such as F16.1) on its identified model (the paper plant) and on its aircraft."""
    if case.plant.model == "jsbsim-aircraft":
        return tuple(p for p in ("paper", "jsbsim-aircraft") if p in plants)
    return tuple(p for p in plants if p != "jsbsim-aircraft")


#: the case whose trim the laws' margins are computed at (the section "The laws compared")
MARGINS_CASE = "A1.2"
#: the plants with a closed-form truth, where the certificate is computed (analysis.certificate)
CERTIFIED_PLANTS = ("paper", "jsbsim")


def off_nominal(base: Scenario) -> bool:
    """A case whose truth differs from its design model (another flight condition, or scaled derivatives): the
    report shows its Sec. IV certificate."""
    return base.plant.flight_condition != base.controller.flight_condition or bool(base.plant.derivative_scale)


def _case_on(base: Scenario, plant: str) -> Scenario:
    """`base` on `plant` (an aircraft case leaves its aircraft keys behind off its aircraft), with the certificate
    where the case is off-nominal and the plant has a closed-form truth."""
    if base.plant.model == "jsbsim-aircraft":
        return base.for_plant(plant)
    certified = off_nominal(base) and plant in CERTIFIED_PLANTS
    return base.with_overrides([f"plant.model={plant}"] + (["analysis.certificate=true"] if certified else []))


def _base(case: str, overrides: Sequence[str]) -> Scenario:
    """A shipped case with the overrides of every run."""
    return load_case(case).with_overrides(list(overrides))


def _saving(history: tuple) -> dict:
    every, history_format = history or (HISTORY_EVERY, HISTORY_FORMAT)
    return {"figure": False, "history_every": every, "history_format": history_format}


def _run_case(case: str, plants: Sequence[str], out_dir: Path, overrides: Sequence[str] = (), history: tuple = (),
              figure_formats: Sequence[str] = ()) -> dict:
    """Fly one case on every plant, save the runs (history thinned as `history` = (every, format) says; no
    history.png of their own: the case's two figures overlay them) and the figures (in a worker process).
    Figures and metrics use every row."""
    base = _base(case, overrides)
    plants = case_plants(base, plants)
    results = []
    for plant in plants:
        result = run_scenario(_case_on(base, plant))
        results.append(result)
        result.save(out_dir, folder=run_directory_name(result.name, result.plant_model), **_saving(history))
    errors_png, panels_png = _figure_names(base)
    figures = out_dir / "figures"
    names = figure_plant_names(base)
    plot_errors(results, figures / errors_png, title=f"{case}: tracking errors", formats=figure_formats,
                plant_names=names)
    plot_history(results, figures / panels_png, title=f"{case}: " + ", ".join(names.get(r.plant_model, r.plant_model)
                                                                              for r in results),
                 formats=figure_formats, plant_names=names)
    outcome = {"case": base.name, "base": base, "results": results, "agreement": {},
               "figures": (errors_png, panels_png)}
    certified = [r for r in results if "beta0_norm" in r.columns]
    if certified:
        outcome["certificate"] = f"{case}-certificate.png"
        plot_certificate(certified, figures / outcome["certificate"], title=f"{case}: the Sec. IV certificate",
                         formats=figure_formats, plant_names=names)
    by_model = {r.plant_model: r for r in results}
    if "paper" in by_model and "jsbsim-aircraft" in by_model:
        outcome["aircraft_agreement"] = {"difference": max_state_difference(by_model["paper"], by_model["jsbsim-aircraft"]),
                                         "gap": max_kinematic_gap(by_model["jsbsim-aircraft"])}
    return outcome


def _checks_kinematics(base: Scenario, plants: Sequence[str]) -> bool:
    """True when the case flies on both the paper model and jsbsim: then jsbsim with the paper's kinematics is
    flown too, to tell the kinematics' share of their difference from the rest."""
    return {"paper", "jsbsim"} <= set(case_plants(base, plants))


def _run_kinematics_check(case: str, out_dir: Path, overrides: Sequence[str] = (), history: tuple = ()):
    """The case on jsbsim with the paper's kinematics, saved (a task of its own: it evens out the workers)."""
    base = _base(case, overrides)
    check = run_scenario(base.with_overrides(["plant.model=jsbsim", "plant.kinematics=paper",
                                              f"name={case}-paper-kinematics"]))
    check.save(out_dir, folder=run_directory_name(check.name, check.plant_model), **_saving(history))
    return check


def _run_zero_dynamics(case: str, plants: Sequence[str], out_dir: Path, overrides: Sequence[str], history: tuple,
                       figure_formats: Sequence[str]) -> dict[str, list]:
    """A theory case (Z1) on each of its plants, with and without its weight, and its figure (in a worker)."""
    runs = {p: zero_dynamics_runs(p, out_dir, overrides, _saving(history), case)
            for p in ZERO_DYNAMICS_PLANTS if p in plants}
    base = _base(case, overrides)
    plot_zero_dynamics([r for rs in runs.values() for r in rs], base.plant.departure_alpha_deg,
                       out_dir / "figures" / f"{case}-alpha.png", title=f"{base.name}: the zero dynamics' weight",
                       formats=figure_formats)
    return runs


def _task(item: tuple[str, str], plants: Sequence[str], out_dir: Path, overrides: Sequence[str], history: tuple,
          figure_formats: Sequence[str]):
    kind, case = item
    if kind == "case":
        return _run_case(case, plants, out_dir, overrides, history, figure_formats)
    if kind == "margins":  # the laws' margins at the case's trim: a task of its own, beside the runs
        return margin_rows(case)
    if kind == "zero-dynamics":
        return _run_zero_dynamics(case, plants, out_dir, overrides, history, figure_formats)
    return _run_kinematics_check(case, out_dir, overrides, history)


def _with_agreement(outcome: dict, check) -> dict:
    """The outcome of a case with its agreement of the paper model, jsbsim and jsbsim with the paper's
    kinematics (`check`)."""
    by_model = {r.plant_model: r for r in outcome["results"]}
    outcome["agreement"] = {
        "jsbsim": max_state_difference(by_model["paper"], by_model["jsbsim"]),
        "jsbsim, paper kinematics": max_state_difference(by_model["paper"], check),
        "gap": max_kinematic_gap(by_model["jsbsim"]),
    }
    return outcome


def _agreement_blocks(agreement: dict) -> list[Block]:
    columns = [k for k in agreement if k != "gap"]
    rows = [[f"{SYMBOL.get(s, s)} ({_STATE_UNITS.get(s, 'deg')})"] + [fmt(agreement[c][s]) for c in columns]
            for s in agreement[columns[0]]]
    gap = agreement["gap"]
    return [Paragraph("Agreement of the state histories with the paper-model plant:"),
            Table(["state"] + [f"max |paper - {c}|" for c in columns], rows),
            Paragraph(f"Largest exact-minus-paper kinematic terms along the JSBSim run: alpha' {fmt(gap['alpha_total'])} "
                      f"deg/s (rate coupling {fmt(gap['alpha_rates'])}, gravity {fmt(gap['alpha_gravity'])}), beta' "
                      f"{fmt(gap['beta_total'])} deg/s (rate coupling {fmt(gap['beta_rates'])}, gravity "
                      f"{fmt(gap['beta_gravity'])}).")]


def _aircraft_blocks(base: Scenario, agreement: dict) -> list[Block]:
    """An aircraft case: the identified derivatives beside FC1's, and where the identified model and the aircraft
    disagree along the run (the same measures as the paper-matching aircraft's)."""
    fc, fc1 = load_flight_condition(base.controller.flight_condition), load_flight_condition("FC1")
    p = fc.provenance
    blocks: list[Block] = [
        Paragraph(f"The plant is the JSBSim aircraft `{base.plant.aircraft}` (its own engines and FCS, speed free), trimmed "
                  f"in level flight at Mach {fc.mach:g}, {fc.altitude_ft:g} ft; the controller's design model is "
                  f"`{fc.name}`, identified from that aircraft ({p.get('aircraft', '?')}): {p.get('trim', '')}. "
                  f"Controls: {p.get('controls', '')}; settings: {p.get('settings', 'none')}. The column of the `paper` "
                  f"plant flies this identified model itself (constant speed): the figures call it the "
                  f"{figure_plant_names(base)['paper']}."),
        Paragraph("Identified derivatives beside FC1's (rad, s), with the fit over three step sizes: its rms "
                  "residual in the derivative's own unit, and the nonlinearity (D(a_max) - D(a_min)) / |d0| in %:")]
    rows = []
    for name in DERIVATIVE_NAMES:
        fit = p.get(f"fit_{name}", "")
        residual = fit.split("fit residual ")[1].split(";")[0] if "fit residual " in fit else "-"
        nonlinearity = fit.split("nonlinearity ")[1].rstrip(")") if "nonlinearity " in fit else "-"
        rows.append([name, f"{fc[name]:.4g}", f"{fc1[name]:.4g}", residual, nonlinearity])
    blocks.append(Table(["derivative", fc.name, "FC1", "fit residual (rms, the derivative's unit)", "nonlinearity"],
                        rows))
    diff, gap = agreement["difference"], agreement["gap"]
    blocks += [Paragraph(f"Agreement of the state histories: identified model (`paper`) against `{base.plant.aircraft}`:"),
               Table(["state", f"max |{fc.name} model - {base.plant.aircraft}|"],
                     [[f"{SYMBOL.get(s, s)} ({_STATE_UNITS.get(s, 'deg')})", fmt(v)] for s, v in diff.items()]),
               Paragraph(f"Largest exact-minus-paper kinematic terms along the aircraft run: alpha' {gap['alpha_total']:.3g} "
                         f"deg/s (rate coupling {gap['alpha_rates']:.3g}, gravity {gap['alpha_gravity']:.3g}), beta' "
                         f"{gap['beta_total']:.3g} deg/s. What else differs: the speed is free on the aircraft (see the "
                         "speed change), its tables are nonlinear away from the trim, and its FCS keeps running (on the "
                         "F-16 the leading-edge flaps deploy past 5 deg of alpha).")]
    return blocks


def _trim_value_deg(spec: str, output: str) -> float:
    """An output's value at the level-flight trim of flight condition `spec` (deg): theta0, alpha0, else 0."""
    fc = load_flight_condition(spec)
    return math.degrees({"theta": fc.theta0_rad, "alpha": fc.alpha0_rad}.get(output, 0.0))


def _end_value_deg(result, column: str) -> float:
    """A state's last finite value in the run (deg)."""
    values = result.column(column)
    finite = values[np.isfinite(values)]
    return math.degrees(float(finite[-1])) if finite.size else math.nan


def _at_end(result, columns: Sequence[str], duration_s: float, decimals: int) -> str:
    """'θ 0.004 deg, α 2.028 deg on `jsbsim-aircraft`': states at the end of the run, with the time where the run
    ended early."""
    t = float(result.column("t")[-1])
    early = f" (its end, t = {t:.2f} s)" if t < duration_s - 1e-9 else ""
    values = ", ".join(f"{SYMBOL.get(c, c)} {fixed(_end_value_deg(result, c), decimals)} deg" for c in columns)
    return f"{values} on `{result.plant_model}`{early}"


def _end_state_blocks(base: Scenario, results: Sequence) -> list[Block]:
    """Where a case does not bring the aircraft back to its trim: a last command away from the trim value of its
    output, or theta left free (not an output); with the values at the end of each run."""
    t_end, spec = base.duration_s, base.plant.flight_condition
    blocks = []
    last_t, last = base.command.schedule[-1] if base.command.schedule else (0.0, ())
    off = [(o, c, _trim_value_deg(spec, o)) for o, c in zip(base.outputs, last)
           if abs(c - _trim_value_deg(spec, o)) > _OFF_TRIM_DEG]
    if off:
        commands = ", ".join(f"{SYMBOL.get(o, o)} = {c:g} deg, not the trim's {fmt(trim)} deg" for o, c, trim in off)
        ends = "; ".join(_at_end(r, ("theta", "alpha"), t_end, 3) for r in results)
        blocks.append(Paragraph(f"The schedule's last command (from t = {last_t:g} s) is {commands}: the aircraft "
                                f"ends off its trim (at t = {t_end:g} s: {ends})."))
    if "theta" not in base.outputs:
        ends = "; ".join(_at_end(r, ("theta",), t_end, 2) for r in results)
        outputs = ", ".join(SYMBOL.get(o, o) for o in base.outputs)
        blocks.append(Paragraph(f"θ is not an output of {base.name}'s ({outputs}) control, and nothing returns it to "
                                f"the trim's {fmt(_trim_value_deg(spec, 'theta'))} deg: at t = {t_end:g} s: {ends}. In "
                                "the (θ, β, φ) cases θ is commanded back."))
    return blocks


def _case_blocks(outcome: dict, case_runs: CaseRuns) -> list[Block]:
    case, base, results = outcome["case"], outcome["base"], outcome["results"]
    errors_png, panels_png = outcome["figures"]
    n = base.reference.get("figure")
    blocks: list[Block] = [
        Heading(2, case), Paragraph(literal(base.description)),
        Paragraph(f"Plant {base.plant.flight_condition}, controller {base.controller.flight_condition}, "
                  f"q0 = {base.controller.q[0]:g}, lambda_c = {base.command.lambda_c:g}. Printed values as the paper "
                  "prints them (an empty cell: the paper prints none)."),
        case_table(case_runs), *_end_state_blocks(base, results)]
    if outcome["agreement"]:
        blocks += _agreement_blocks(outcome["agreement"])
    if "aircraft_agreement" in outcome:
        blocks += _aircraft_blocks(base, outcome["aircraft_agreement"])
    if "certificate" in outcome:
        blocks += _certificate_blocks(outcome)
    errors_caption = f"{case}: tracking errors" + (f" (the layout of the paper's Fig. {n})" if n and n != 2 else "")
    panels_caption = (f"{case}: the quantities of the paper's Fig. 2, one per panel: each output with its command "
                      "beside its error and its main control; body rates; the other attitude angle, airspeed and load "
                      "factor" + (" (this is Fig. 2's case)" if n == 2 else ""))
    names = figure_plant_names(base)
    blocks += [Image(f"figures/{errors_png}", errors_caption), Image(f"figures/{panels_png}", panels_caption),
               Paragraph("Run folders: " + ", ".join(
                   f"[{r.plant_model}" + (f" ({names[r.plant_model]})" if r.plant_model in names else "")
                   + f"]({run_directory_name(r.name, r.plant_model)}/)" for r in results))]
    return blocks


def _certificate_blocks(outcome: dict) -> list[Block]:
    """An off-nominal case's Sec. IV certificate on the plants with a closed-form truth: a table and a figure."""
    rows = []
    for r in outcome["results"]:
        c = r.metrics.get("certificate")
        if c:
            verdict = "condition holds (gamma_0 < 1)" if c["gamma0_max"] < 1 else "condition fails (gamma_0 >= 1)"
            rows.append([f"`{r.plant_model}`", fixed(c["gamma0_max"], 3), fmt(c["mu"]), fmt(c["s_norm_max_dps"]),
                         fmt(c["s_bound_max_dps"]), fixed(c["t_s_outside_bound"], 3), verdict, r.status])
    return [Paragraph("The Sec. IV robustness condition checked along the run (`analysis.certificate`; derivation in "
                      "the documentation's theory page): gamma_0, the largest ||beta_0|| = ||Delta D (D*)^-1|| along the "
                      "run, must stay below 1; then W = s's/2 decreases outside the ball of radius "
                      "mu (h sup||eta_1|| + sup||eta_2||), mu = 1/(1 - gamma_0), whose eta_1 here also counts the law's "
                      "difference from Eq. (19) (R > 0, limits) and the control held over each period. ||s|| and "
                      "the bound in deg/s; 'outside' is the time ||s|| spent outside the bound after first entering "
                      "it. gamma_0 and the sups are taken over the one trajectory flown, after the fact: the check "
                      "says that the theory's premise and its bound held along this run, not that the law is robust "
                      "for other runs or plants (a run can track with gamma_0 >= 1: the condition is sufficient, not "
                      "necessary)."),
            Table(["plant", "gamma_0", "mu", "max ||s||", "max bound", "outside (s)", "verdict", "status"], rows),
            Image(f"figures/{outcome['certificate']}", f"{outcome['case']}: ||s|| against its bound (top) and "
                  "||beta_0(x(t))|| against 1 (bottom)")]


def _robustness_study(out_dir: Path) -> dict | None:
    """The speed-robustness study's robustness.json, when `jsb-npc robustness --out` wrote it into this folder."""
    try:
        found = json.loads((out_dir / "robustness" / "robustness.json").read_text(encoding="utf-8",
                                                                               errors="surrogateescape"))
    except (OSError, ValueError):
        return None
    return found if isinstance(found, dict) else None


def _robustness_blocks(out_dir: Path, found: dict | None) -> list[Block]:
    """The speed-robustness study's findings (`found`: _robustness_study's), or how to fly it into this folder."""
    blocks: list[Block] = [Heading(2, "Robustness to speed")]
    if found is None:
        return blocks + [Paragraph(f"Not run into this folder: `jsb-npc robustness --out {out_dir}` flies the grid "
                                   "(160 runs of A1.2 on `jsbsim-full`: speed offset x throttle policy x design condition "
                                   "x fixed or scheduled law x actuators) and the next `reproduce` into the same folder "
                                   "quotes its findings here.")]
    return blocks + [Paragraph(f"From the study in this folder ({found.get('runs', '?')} runs of {found.get('case', '?')} "
                               "on `jsbsim-full`; every table and figure in "
                               "[robustness/robustness.html](robustness/robustness.html)):"),
                     *(Paragraph(t) for t in found.get("findings", []))]


def _actuators_note() -> str:
    """jsbsim-full's surfaces (where it was flown, and with it the trim section, which gives u's elevator limits):
    the position limits and rates of its default actuators (airframe.toml), and what u is."""
    limits = []
    for control, (low, high, rate) in default_actuators().items():
        span = f"±{high:g}" if -low == high else f"{low:g}/+{high:g}"
        limits.append(f"{control} {span} deg at {rate:g} deg/s")
    return ("On `jsbsim-full` the speed is free (throttle held at trim) and the surfaces move through rate- and "
            f"position-limited actuators ({', '.join(limits)}: `aircraft_models/airframe.toml`). u is the deviation "
            "from the trim surfaces, and the law clips it to the position limits minus the trim: the elevator's "
            "limits on u are asymmetric and move with the trim (the section 'Trim of the full-nonlinear aircraft').")


def _trim_blocks() -> list[Block]:
    """Level-flight trims of jsbsim-full beside the paper's alpha0, with the elevator's limits on u there."""
    from ..plants.trim import trim_level_flight

    actuators = default_actuators()
    low, high, _ = actuators["elevator"]
    rows, bounds = [], []
    for name in ("FC1", "FC2"):
        fc = load_flight_condition(name)
        t = trim_level_flight(fc, fc.V_fps, False, actuators, TimingSpec().plant_dt_s)
        altitude = f"{fc.altitude_ft:,.0f} ft" if fc.altitude_ft else "sea level"
        trim = math.degrees(t.elevator_rad)
        bounds.append((name, low - trim, high - trim))
        rows.append([f"{name} (Mach {fc.mach:g}, {altitude})", f"{t.V_fps:.1f}", fixed(math.degrees(t.alpha_rad), 3),
                     fixed(trim, 3), f"{fixed(low - trim, 2)} / +{fixed(high - trim, 2)}", f"{t.throttle:.3f}",
                     f"{t.thrust_lbf:,.0f}"])
    widest = max(bounds, key=lambda b: max(-b[1], b[2]))
    return [Paragraph("Level-flight trim of `jsbsim-full` (the paper assumes alpha0 = 1.5 deg, theta0 = 0 at both "
                      f"conditions). The law's u is the deviation from the trim surfaces, so its elevator limits are "
                      f"the actuator's {low:g}/+{high:g} deg minus the trim elevator: at {widest[0]} "
                      f"{fixed(widest[1], 1)}/+{fixed(widest[2], 1)} deg, whence a u_max of δe up to "
                      f"{fixed(max(-widest[1], widest[2]), 1)} deg in the tables on `jsbsim-full`:"),
            Table(["condition", "V (ft/s)", "alpha (deg)", "elevator (deg)", "elevator limits on u (deg)", "throttle",
                   "thrust (lbf)"], rows)]


def _aircraft_data_blocks(outcomes: Sequence[dict]) -> list[Block]:
    """Where the numbers come from: each flight condition the cases used, with its file's provenance."""
    names = []
    for outcome in outcomes:
        for spec in (outcome["base"].plant.flight_condition, outcome["base"].controller.flight_condition):
            if spec not in names:
                names.append(spec)
    rows, notes = [], []
    for spec in names:
        fc = load_flight_condition(spec)
        rows.append([fc.name, f"{fc.mach:g}", f"{fc.altitude_ft:g}", f"{fc.V_fps:.1f}", f"{fc.qbar_psf:.1f}",
                     f"{math.degrees(fc.alpha0_rad):g}"])
        notes += [literal(f"{fc.name}, {key}: {value}") for key, value in fc.provenance.items() if not key.startswith("fit_")]
    return [Heading(2, "Aircraft data"),
            Table(["condition", "Mach", "altitude (ft)", "V (ft/s)", "qbar (lbf/ft^2)", "alpha0 (deg)"], rows),
            *(Paragraph(note) for note in notes),
            Paragraph("The airframe of the JSBSim variants (weight, areas, inertias, drag polar, engines, actuators) is "
                      "assumed, F-4 class, not from the paper: `aircraft_models/airframe.toml` in the package, described "
                      "in the project's `docs/aircraft-data.md`.")]


def _folders_free(out_dir: Path, bases: dict[str, Scenario], plants: Sequence[str], theory: dict[str, Scenario],
                  theory_plants: Sequence[str]) -> None:
    """UserError where two of the runs would write one folder (a `--set name=` given to several cases, two files
    of one name), RunFolderError where a file is in the way of one (or of figures/): before anything is flown."""
    folders = [run_directory_name(base.name, plant) for base in bases.values() for plant in case_plants(base, plants)]
    folders += [run_directory_name(f"{case}-paper-kinematics", "jsbsim") for case, base in bases.items()
                if _checks_kinematics(base, plants)]
    for base in theory.values():
        folders += [run_directory_name(n, p) for p in theory_plants for n in (f"{base.name}{PLAIN_SUFFIX}", base.name)]
    twice = sorted({f for f in folders if folders.count(f) > 1})
    if twice:
        raise UserError(f"reproduce: two runs would write {out_dir / twice[0]}; give each case its own name "
                        "(no --set name=... over several cases)")
    for folder in ["figures", *folders]:
        check_run_folder(out_dir / folder, "--out")


def _some_plant(case: str, flown: Sequence[str], flies_on: Sequence[str], plants: Sequence[str]) -> None:
    """UserError where `case` flies on none of `plants` (`flown` empty; it flies on `flies_on`)."""
    if not flown:
        raise UserError(f"--plants {','.join(plants)}: case {case} flies on none of them (it flies on "
                        f"{', '.join(flies_on)})")


def reproduce(out_dir: Path, plants: Sequence[str] | None = None, cases: Sequence[str] = REPRODUCED_CASES,
              jobs: int | None = None, verbose: bool = True, overrides: Sequence[str] = (),
              history_every: int = HISTORY_EVERY, history_format: str = HISTORY_FORMAT,
              figure_formats: Sequence[str] = ()) -> Path:
    """Run `cases` on `plants` (in `jobs` processes), save every run, write report.md and report.html.

    `overrides` (`section.key=value`) apply to every case; every case is loaded and checked before any run.
    Run folders keep every `history_every`-th history row as `history_format` (metrics and figures use every
    row); `figure_formats` (e.g. ('svg', 'pdf')) adds vector copies of every figure beside the PNGs.
    """
    started = time.perf_counter()
    plants = tuple(dict.fromkeys(plants or DEFAULT_PLANTS))  # each once
    unknown = [c for c in cases if shipped_case_name(c) is None]
    if unknown:
        raise UserError(f"--cases: unknown {', '.join(unknown)}; allowed: {', '.join(case_names())}")
    cases = list(dict.fromkeys(shipped_case_name(c) for c in cases))  # 'A1.2' for 'a1.2', each once
    bad = [p for p in plants if p not in PLANT_MODELS]
    if bad:
        raise UserError(f"--plants: unknown {', '.join(bad)}; allowed: {', '.join(PLANT_MODELS)}")
    check_history_options(history_every, history_format)
    named = (f.strip().lstrip(".").lower() for f in figure_formats)
    figure_formats = tuple(dict.fromkeys(f for f in named if f and f != "png"))  # the PNGs are always written
    wrong = [f for f in figure_formats if f not in FIGURE_FORMATS]
    if wrong:
        raise UserError(f"--figure-formats: unknown {', '.join(wrong)}; allowed: {', '.join(FIGURE_FORMATS)} "
                        "(png is always written)")
    worker_count(jobs)  # a bad --jobs before any folder is made
    # the theory cases: a section of their own (`report.zero_dynamics`)
    theory = {c: _base(c, overrides) for c in cases if c in THEORY_CASES}
    cases = [c for c in cases if c not in theory]
    bases = {case: _base(case, overrides) for case in cases}  # bad input refused up front, before a run is flown
    for case, base in bases.items():
        _some_plant(case, case_plants(base, plants), case_plants(base, PLANT_MODELS), plants)
        for plant in case_plants(base, plants):
            _case_on(base, plant)
    theory_plants = [p for p in ZERO_DYNAMICS_PLANTS if p in plants]
    for case, base in theory.items():
        _some_plant(case, theory_plants, ZERO_DYNAMICS_PLANTS, plants)
        for plant in theory_plants:
            base.with_overrides([f"plant.model={plant}"])
    out_dir = Path(out_dir)
    _folders_free(out_dir, bases, plants, theory, theory_plants)
    (out_dir / "figures").mkdir(parents=True, exist_ok=True)
    work = partial(_task, plants=plants, out_dir=out_dir, overrides=tuple(overrides),
                   history=(history_every, history_format), figure_formats=figure_formats)
    for stale in ("report.md", "report.html"):  # an older reproduce's: it would describe runs being replaced
        (out_dir / stale).unlink(missing_ok=True)
    compiling = warm_up()  # loaded once here, inherited by the forked workers
    if compiling and verbose:
        print(f"reproduce: compiled the numeric core in {compiling:.1f} s {cache_note(cache_dir())}", flush=True)
    # longest first, so that the workers end together: the laws' margins (1.5 times a case, measured; ms when
    # cached), the aircraft cases, the paper cases, then the short zero-dynamics runs and kinematics checks; the
    # report keeps the cases' order
    order = sorted(cases, key=lambda c: c not in AIRCRAFT_CASES)
    checked = [c for c in order if _checks_kinematics(bases[c], plants)]
    margins = [("margins", MARGINS_CASE)] if MARGINS_CASE in cases else []  # the laws compared at its trim
    zero = [("zero-dynamics", c) for c in theory] if theory_plants else []
    items = margins + [("case", c) for c in order] + zero + [("check", c) for c in checked]
    flown = dict(zip(items, run_in_processes(work, items, jobs, label="reproduce", progress=verbose,
                                                 unit="task")))
    outcomes = [flown["case", c] if c not in checked else _with_agreement(flown["case", c], flown["check", c])
                for c in cases]
    case_runs = [CaseRuns.of(o["base"], o["results"]) for o in outcomes]
    agreement = {o["case"]: o["agreement"] for o in outcomes if o["agreement"]}
    robustness = _robustness_study(out_dir)
    meta = run_metadata()
    sections: list[Block] = [
        Heading(2, "Overview"),
        Paragraph(f"Every case on every plant. Two kinds of row: each case's first row, '{PRINTED}', quotes the "
                  "maxima e_m and u_m the paper publishes for it, verbatim (an empty cell where it prints none); the "
                  "rows 'this run on `plant`' are this report's simulations. 'this run on `paper` (paper model)' is our "
                  "run of the paper's own model on the reconstructed aircraft data, so its difference from the printed "
                  "row measures the reconstruction of the data and of the damaged equations (see the reading notes, "
                  "docs/paper-errata.md), not the plant"
                  + "".join(f"; {c.name}'s `paper` plant flies the {figure_plant_names(c.scenario)['paper']}"
                            for c in case_runs if figure_plant_names(c.scenario))
                  + ". Peak absolute values in deg: e_max over the whole run "
                  f"(t = 0 included), e_max from t = {TRANSIENT_S:g} s after the initial transient, u_max of the "
                  "controls (δa aileron, δr rudder, δe elevator). Outputs are (θ, β, φ) except R1 (α, β, φ). Min "
                  "speed change: the lowest airspeed minus the initial one, in % of the initial one. Peak α: the "
                  "largest |alpha|; n_z: the lowest and the highest load factor."),
        overview_table(case_runs),
        Paragraph(plausibility(case_runs)),
        Heading(2, "Summary"),
        *(Paragraph(t) for t in summary_sentences(case_runs, agreement, robustness is not None)),
    ] if case_runs else []  # only a theory case asked for: its section alone
    if "jsbsim-full" in plants:
        sections += [Heading(2, "Trim of the full-nonlinear aircraft"), *_trim_blocks()]
    for outcome, runs in zip(outcomes, case_runs):
        sections += _case_blocks(outcome, runs)
    for _, case in zero:
        sections += zero_dynamics_blocks(flown["zero-dynamics", case], f"{case}-alpha.png", theory[case])
    sections += _robustness_blocks(out_dir, robustness)
    if margins:
        sections += laws_blocks(out_dir, MARGINS_CASE, flown[margins[0]])
    sections += _aircraft_data_blocks(outcomes)
    blocks: list[Block] = [
        Heading(1, "jsb-npc: the paper's maneuvers"),
        Paragraph(f"Generated {meta['timestamp_utc']} by jsb-npc {meta['versions']['jsb-npc']} "
                  f"(git {meta['git_revision'] or 'n/a'}), plants: {', '.join(plants)}; run folders keep "
                  + ("every history row" if history_every == 1 else f"every {history_every}th history row")
                  + f" as {history_format}."),
        Paragraph(RECONSTRUCTION_NOTE),
        *([Paragraph(_actuators_note())] if "jsbsim-full" in plants else []),  # the one plant with actuators
        Paragraph("**Contents**"), contents(sections),
        *sections,
        Paragraph(f"Wall time {time.perf_counter() - started:.1f} s."),
    ]
    write_text_atomic(out_dir / "report.html", to_html(blocks, out_dir, "jsb-npc: the paper's maneuvers"))
    report = out_dir / "report.md"
    write_text_atomic(report, to_markdown(blocks))
    return report
