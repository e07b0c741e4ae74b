"""`jsb-npc reproduce`: every paper case on each plant; report.md and a self-contained report.html."""

from __future__ import annotations

import math
import time
from functools import partial
from pathlib import Path
from typing import Sequence

from ..aircraft.airframe import default_actuators
from ..aircraft.flight_condition import DERIVATIVE_NAMES, load_flight_condition
from ..aircraft.model import CONTROL_NAMES
from ..atomic import write_text_atomic
from ..errors import UserError
from ..plants.options import PLANT_MODELS
from ..runs.folder import run_directory_name
from ..runs.meta import run_metadata
from ..runs.result import RunResult
from ..scenario.schema import Scenario, TimingSpec
from ..scenario.shipped import AIRCRAFT_CASES, PAPER_CASES, load_case
from ..sim.build import run_scenario
from ..studies.pool import run_in_processes
from .agreement import max_kinematic_gap, max_state_difference
from .document import Block, Heading, Image, Paragraph, Table, literal, to_html, to_markdown
from .figures import plot_errors, plot_history

__all__ = ["reproduce", "DEFAULT_PLANTS", "RECONSTRUCTION_NOTE", "case_plants"]

DEFAULT_PLANTS = PLANT_MODELS

RECONSTRUCTION_NOTE = (
    "**The aircraft data are a reconstruction.** The paper does not print its aerodynamic derivatives. "
    "FC1 is the public data set of ACM TOMS Algorithm 596 (Mehra, Kessel & Carroll 1977), which has the same "
    "model structure and cites the paper's Refs. 16-17; FC2 is derived from FC1 by dynamic-pressure scaling "
    "(provenance in each data file, quoted in the section 'Aircraft data' below). Differences from the paper's printed "
    "values are expected and measure the data, not only the law."
)
_STATE_UNITS = {"p": "deg/s", "q": "deg/s", "r": "deg/s"}


def _fmt(value) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "-"
    return f"{value:.3g}"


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


def _run_case(case: str, plants: Sequence[str], out_dir: Path, overrides: Sequence[str] = ()) -> dict:
    """Fly one case on every plant, save the runs and figures, measure agreement (in a worker process)."""
    base = load_case(case).with_overrides(list(overrides))
    plants = case_plants(base, plants)
    results = []
    for plant in plants:
        result = run_scenario(base.for_plant(plant) if base.plant.model == "jsbsim-aircraft"
                              else base.with_overrides([f"plant.model={plant}"]))
        results.append(result)
        result.save(out_dir)
    errors_png, panels_png = _figure_names(base)
    figures = out_dir / "figures"
    plot_errors(results, figures / errors_png, title=f"{case}: tracking errors")
    plot_history(results, figures / panels_png, title=f"{case}: " + ", ".join(r.plant_model for r in results))
    outcome = {"case": base.name, "base": base, "results": results, "agreement": {},
               "figures": (errors_png, panels_png)}
    by_model = {r.plant_model: r for r in results}
    if "paper" in by_model and "jsbsim-aircraft" in by_model:
        outcome["aircraft_agreement"] = {"difference": max_state_difference(by_model["paper"], by_model["jsbsim-aircraft"]),
                                         "gap": max_kinematic_gap(by_model["jsbsim-aircraft"])}
    if "paper" in by_model and "jsbsim" in by_model:
        check = run_scenario(base.with_overrides(["plant.model=jsbsim", "plant.kinematics=paper",
                                                  f"name={case}-paper-kinematics"]))
        check.save(out_dir, figure=False)
        outcome["agreement"] = {
            "jsbsim": max_state_difference(by_model["paper"], by_model["jsbsim"]),
            "jsbsim, paper kinematics": max_state_difference(by_model["paper"], check),
            "gap": max_kinematic_gap(by_model["jsbsim"]),
        }
    return outcome


def _case_table(scenario: Scenario, results: Sequence[RunResult]) -> Table:
    reference = scenario.reference
    paper_e = reference.get("e_max_deg", [None] * len(scenario.outputs))
    paper_u = reference.get("u_max_deg", [None] * len(CONTROL_NAMES))
    rows = [[f"e_max {o} (deg)", _fmt(paper_e[i])] + [_fmt(r.metrics["e_max_deg"][o]) for r in results]
            for i, o in enumerate(scenario.outputs)]
    rows += [[f"u_max {c} (deg)", _fmt(paper_u[i])] + [_fmt(r.metrics["u_max_deg"][c]) for r in results]
             for i, c in enumerate(CONTROL_NAMES)]
    metrics = [r.metrics for r in results]
    rows.append(["speed change, min (%)", ""] + [f"{m['speed_change_pct']:.1f}" for m in metrics])
    rows.append(["peak load factor (g)", ""] + [_fmt(m["nz_max_g"]) for m in metrics])
    rows.append(["status", ""] + [r.status for r in results])
    return Table(["quantity", "printed in the paper"] + [f"plant `{r.plant_model}`" for r in results], rows)


def _agreement_blocks(agreement: dict) -> list[Block]:
    columns = [k for k in agreement if k != "gap"]
    rows = [[f"{s} ({_STATE_UNITS.get(s, 'deg')})"] + [f"{agreement[c][s]:.3g}" for c in columns]
            for s in agreement[columns[0]]]
    gap = agreement["gap"]
    return [Paragraph("Agreement of the state histories with the paper-model plant:"),
            Table(["state"] + [f"max |paper - {c}|" for c in columns], rows),
            Paragraph(f"Largest exact-minus-paper kinematic terms along the JSBSim run: alpha' {gap['alpha_total']:.3g} "
                      f"deg/s (rate coupling {gap['alpha_rates']:.3g}, gravity {gap['alpha_gravity']:.3g}), beta' "
                      f"{gap['beta_total']:.3g} deg/s (rate coupling {gap['beta_rates']:.3g}, gravity "
                      f"{gap['beta_gravity']:.3g}).")]


def _aircraft_blocks(base: Scenario, agreement: dict) -> list[Block]:
    """An aircraft case: the identified derivatives beside FC1's, and where the identified model and the aircraft
    disagree along the run (the same measures as the paper-matching aircraft's)."""
    fc, fc1 = load_flight_condition(base.controller.flight_condition), load_flight_condition("FC1")
    p = fc.provenance
    blocks: list[Block] = [
        Paragraph(f"The plant is the JSBSim aircraft `{base.plant.aircraft}` (its own engines and FCS, speed free), trimmed "
                  f"in level flight at Mach {fc.mach:g}, {fc.altitude_ft:g} ft; the controller's design model is "
                  f"`{fc.name}`, identified from that aircraft ({p.get('aircraft', '?')}): {p.get('trim', '')}. "
                  f"Controls: {p.get('controls', '')}; settings: {p.get('settings', 'none')}. The `paper` column flies "
                  "the identified model itself (constant speed)."),
        Paragraph("Identified derivatives beside FC1's (rad, s), with the fit over three step sizes:")]
    rows = []
    for name in DERIVATIVE_NAMES:
        fit = p.get(f"fit_{name}", "")
        residual = fit.split("fit residual ")[1].split(";")[0] if "fit residual " in fit else "-"
        nonlinearity = fit.split("nonlinearity ")[1].rstrip(")") if "nonlinearity " in fit else "-"
        rows.append([name, f"{fc[name]:.4g}", f"{fc1[name]:.4g}", residual, nonlinearity])
    blocks.append(Table(["derivative", fc.name, "FC1", "fit residual", "nonlinearity"], rows))
    diff, gap = agreement["difference"], agreement["gap"]
    blocks += [Paragraph(f"Agreement of the state histories: identified model (`paper`) against `{base.plant.aircraft}`:"),
               Table(["state", f"max |{fc.name} model - {base.plant.aircraft}|"],
                     [[f"{s} ({_STATE_UNITS.get(s, 'deg')})", f"{v:.3g}"] for s, v in diff.items()]),
               Paragraph(f"Largest exact-minus-paper kinematic terms along the aircraft run: alpha' {gap['alpha_total']:.3g} "
                         f"deg/s (rate coupling {gap['alpha_rates']:.3g}, gravity {gap['alpha_gravity']:.3g}), beta' "
                         f"{gap['beta_total']:.3g} deg/s. What else differs: the speed is free on the aircraft (see the "
                         "speed change), its tables are nonlinear away from the trim, and its FCS keeps running (on the "
                         "F-16 the leading-edge flaps deploy past 5 deg of alpha).")]
    return blocks


def _case_blocks(outcome: dict) -> list[Block]:
    case, base, results = outcome["case"], outcome["base"], outcome["results"]
    errors_png, panels_png = outcome["figures"]
    n = base.reference.get("figure")
    blocks: list[Block] = [
        Heading(2, case), Paragraph(literal(base.description)),
        Paragraph(f"Plant {base.plant.flight_condition}, controller {base.controller.flight_condition}, "
                  f"q0 = {base.controller.q[0]:g}, lambda_c = {base.command.lambda_c:g}."),
        _case_table(base, results)]
    if outcome["agreement"]:
        blocks += _agreement_blocks(outcome["agreement"])
    if "aircraft_agreement" in outcome:
        blocks += _aircraft_blocks(base, outcome["aircraft_agreement"])
    errors_caption = f"{case}: tracking errors" + (f" (the layout of the paper's Fig. {n})" if n and n != 2 else "")
    panels_caption = f"{case}: the six panels of the paper's Fig. 2" + (" (this is Fig. 2's case)" if n == 2 else "")
    blocks += [Image(f"figures/{errors_png}", errors_caption), Image(f"figures/{panels_png}", panels_caption),
               Paragraph("Run folders: " + ", ".join(f"[{r.plant_model}]({run_directory_name(r.name, r.plant_model)}/)"
                                                     for r in results))]
    return blocks


def _summary(outcomes: Sequence[dict]) -> list[Block]:
    """A plain-language summary, every number measured in this run."""
    by_case = {o["case"]: {r.plant_model: r for r in o["results"]} for o in outcomes}
    agreement = {o["case"]: o["agreement"] for o in outcomes if o["agreement"]}
    groups = {o["case"]: o["base"].reference.get("group") for o in outcomes}

    def worst(cases, plant):
        values = [max(by_case[c][plant].metrics["e_max_deg"].values()) for c in cases if c in by_case and plant in by_case[c]]
        return max(values) if values else None

    text: list[str] = []
    nominal = [c for c, g in groups.items() if g == "nominal"]
    off = [c for c, g in groups.items() if g == "off-nominal"]
    if worst(nominal, "paper") is not None:
        text.append(f"On the paper's own model the law tracks the nominal cases ({', '.join(nominal)}) to within "
                    f"{worst(nominal, 'paper'):.2g} deg in every output, and the off-nominal ones (plant and controller at "
                    f"different flight conditions, {' and '.join(off)}) to within {_fmt(worst(off, 'paper'))} deg: the paper's "
                    "qualitative results hold on the reconstructed data. The printed peaks differ (see each table), "
                    "because the aircraft data are a reconstruction.")
    if agreement:
        beta = [(c, by_case[c]["paper"].metrics["e_max_deg"].get("beta"), by_case[c]["jsbsim"].metrics["e_max_deg"].get("beta"))
                for c in agreement]
        c, b0, b1 = max(beta, key=lambda t: (t[2] or 0) - (t[1] or 0))
        residual = max(max(v for k, v in a["jsbsim, paper kinematics"].items() if k in ("alpha", "beta", "phi", "theta"))
                       for a in agreement.values())
        gap = max(a["gap"]["beta_total"] for a in agreement.values())
        text.append(f"On JSBSim with the paper's derivatives the pitch and roll errors barely change, while the sideslip "
                    f"error grows most in {c}, from {b0:.2g} to {b1:.2g} deg. JSBSim integrates the exact 6-DOF "
                    f"kinematics, whose alpha' and beta' differ from the paper's small-angle equations by up to "
                    f"{gap:.2g} deg/s at the maneuvers' high angle of attack. With the verification switch "
                    f"(`plant.kinematics = \"paper\"`) the two plants agree to within {residual:.2g} deg in every angle, "
                    "so the difference is the kinematics, not the aircraft file.")
    full = [(c, plants["jsbsim-full"]) for c, plants in by_case.items() if "jsbsim-full" in plants]
    if full:
        loss = min(r.metrics["speed_change_pct"] for _, r in full)
        nz = max(r.metrics["nz_max_g"] for _, r in full)
        c, r = max(full, key=lambda t: max(t[1].metrics["e_max_deg"].values()))
        text.append(f"On the full-nonlinear aircraft the speed is free: the maneuvers cost up to {-loss:.0f} % of the "
                    f"speed at up to {nz:.1f} g, the plausible actuators saturate, and the tracking error reaches "
                    f"{max(r.metrics['e_max_deg'].values()):.3g} deg ({c}). `jsb-npc robustness` separates the "
                    "actuators from the speed loss and shows what scheduling the law on airspeed does.")
    return [Heading(2, "Summary"), *(Paragraph(t) for t in text)]


def _trim_blocks() -> list[Block]:
    """Level-flight trims of jsbsim-full beside the paper's alpha0."""
    from ..plants.trim import trim_level_flight

    rows = []
    for name in ("FC1", "FC2"):
        fc = load_flight_condition(name)
        t = trim_level_flight(fc, fc.V_fps, False, default_actuators(), TimingSpec().plant_dt_s)
        rows.append([f"{name} (Mach {fc.mach:g}, {fc.altitude_ft:g} ft)", f"{t.V_fps:.1f}", f"{math.degrees(t.alpha_rad):.3f}",
                     f"{math.degrees(t.elevator_rad):.3f}", f"{t.throttle:.3f}", f"{t.thrust_lbf:.0f}"])
    return [Paragraph("Level-flight trim of `jsbsim-full` (the paper assumes alpha0 = 1.5 deg, theta0 = 0 at both "
                      "conditions):"),
            Table(["condition", "V (ft/s)", "alpha (deg)", "elevator (deg)", "throttle", "thrust (lbf)"], rows)]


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
        notes += [f"{fc.name}, {key}: {value}" for key, value in fc.provenance.items() if not key.startswith("fit_")]
    return [Heading(2, "Aircraft data"),
            Table(["condition", "Mach", "altitude (ft)", "V (ft/s)", "qbar (lbf/ft^2)", "alpha0 (deg)"], rows),
            *(Paragraph(note) for note in notes),
            Paragraph("The airframe of the JSBSim variants (weight, areas, inertias, drag polar, engines, actuators) is "
                      "assumed, F-4 class, not from the paper: `aircraft_models/airframe.toml` in the package, described "
                      "in the project's `docs/aircraft-data.md`.")]


def reproduce(out_dir: Path, plants: Sequence[str] | None = None, cases: Sequence[str] = PAPER_CASES + AIRCRAFT_CASES,
              jobs: int | None = None, verbose: bool = True, overrides: Sequence[str] = ()) -> Path:
    """Run `cases` on `plants` (in `jobs` processes), save every run, write report.md and report.html.

    `overrides` (`section.key=value`) apply to every case; every case is loaded and checked before any run.
    """
    started = time.perf_counter()
    plants = tuple(plants or DEFAULT_PLANTS)
    bad = [p for p in plants if p not in PLANT_MODELS]
    if bad:
        raise UserError(f"--plants: unknown {', '.join(bad)}; allowed: {', '.join(PLANT_MODELS)}")
    for case in cases:  # refuse bad input up front, before a run is flown
        base = load_case(case).with_overrides(list(overrides))
        for plant in case_plants(base, plants):
            base.for_plant(plant) if base.plant.model == "jsbsim-aircraft" else base.with_overrides([f"plant.model={plant}"])
    out_dir = Path(out_dir)
    (out_dir / "figures").mkdir(parents=True, exist_ok=True)
    outcomes = list(run_in_processes(partial(_run_case, plants=plants, out_dir=out_dir, overrides=tuple(overrides)), cases, jobs,
                                     label="reproduce", progress=verbose))
    meta = run_metadata()
    blocks: list[Block] = [
        Heading(1, "jsb-npc: the paper's maneuvers"),
        Paragraph(f"Generated {meta['timestamp_utc']} by jsb-npc {meta['versions']['jsb-npc']} "
                  f"(git {meta['git_revision'] or 'n/a'}), plants: {', '.join(plants)}."),
        Paragraph(RECONSTRUCTION_NOTE),
        Paragraph("e_max and u_max are peak absolute values over the whole run (t = 0 included), in degrees. Outputs "
                  "are (theta, beta, phi) except R1 (alpha, beta, phi); controls are (aileron, rudder, elevator). On "
                  "`jsbsim-full` the speed is free (throttle held at trim), u is the deviation from the trim surfaces "
                  "and the law clips it to the actuator limits."),
        *_summary(outcomes),
        *(_trim_blocks() if "jsbsim-full" in plants else []),
    ]
    for outcome in outcomes:
        blocks += _case_blocks(outcome)
    blocks += _aircraft_data_blocks(outcomes)
    blocks.append(Paragraph(f"Wall time {time.perf_counter() - started:.1f} s."))
    write_text_atomic(out_dir / "report.html", to_html(blocks, out_dir, "jsb-npc: the paper's maneuvers"))
    report = out_dir / "report.md"
    write_text_atomic(report, to_markdown(blocks))
    return report
