"""`jsb-npc reproduce`: every paper case on each plant, and a Markdown report beside the paper's numbers."""

from __future__ import annotations

import math
import os
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Sequence

from .atomic import write_text_atomic
from .cases import PAPER_CASES, case_path
from .meta import run_metadata
from .model import CONTROL_NAMES
from .agreement import max_kinematic_gap, max_state_difference
from .plotting import plot_errors, plot_history
from .results import SimulationResult
from .runner import run_scenario
from .scenario import Scenario, load_scenario

__all__ = ["reproduce", "DEFAULT_PLANTS", "RECONSTRUCTION_NOTE"]

DEFAULT_PLANTS = ("paper", "jsbsim", "jsbsim-full")

RECONSTRUCTION_NOTE = (
    "**The aircraft data are a reconstruction.** The paper does not print its aerodynamic derivatives. "
    "FC1 is the public data set of ACM TOMS Algorithm 596 (Mehra, Kessel & Carroll 1977), which has the same "
    "model structure and cites the paper's Refs. 16-17; FC2 is derived from FC1 by dynamic-pressure scaling "
    "(see `aircraft_models/` and `../shared/reference/aircraft-data.md`). Differences from the paper's printed "
    "values are expected and measure the data, not only the law."
)


def _fmt(value: float | None) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "-"
    return f"{value:.3g}"


def _case_table(scenario: Scenario, results: Sequence[SimulationResult]) -> list[str]:
    reference = scenario.reference
    header = "| quantity | printed in the paper |" + "".join(f" plant `{r.plant_model}` |" for r in results)
    lines = [header, "|---|---|" + "---|" * len(results)]
    paper_e = reference.get("e_max_deg", [None] * len(scenario.outputs))
    paper_u = reference.get("u_max_deg", [None] * len(CONTROL_NAMES))
    for i, output in enumerate(scenario.outputs):
        cells = "".join(f" {_fmt(r.metrics['e_max_deg'][output])} |" for r in results)
        lines.append(f"| e_max {output} (deg) | {_fmt(paper_e[i])} |{cells}")
    for i, control in enumerate(CONTROL_NAMES):
        cells = "".join(f" {_fmt(r.metrics['u_max_deg'][control])} |" for r in results)
        lines.append(f"| u_max {control} (deg) | {_fmt(paper_u[i])} |{cells}")
    def cell(result, fn) -> str:
        frame = result.to_pandas()
        return f" {fn(frame):.3g} |"

    lines.append("| speed change, min (%) | 0 |" + "".join(
        cell(r, lambda f: 100 * (f["V_fps"].min() / f["V_fps"].iloc[0] - 1)) for r in results))
    lines.append("| peak load factor (g) | |" + "".join(cell(r, lambda f: f["nz_g"].max()) for r in results))
    lines.append("| status | |" + "".join(f" {r.status} |" for r in results))
    return lines


def _run_case(case: str, plants: Sequence[str], out_dir: Path) -> dict:
    """Fly one case on every plant, save the runs and figures, measure agreement (in a worker process)."""
    base = load_scenario(case_path(case))
    results, lines = [], []
    for plant in plants:
        result = run_scenario(base.with_overrides([f"plant.model={plant}"]))
        results.append(result)
        lines.append(result.summary_line(result.save(out_dir)))
    figures = out_dir / "figures"
    plot_errors(results, figures / f"{case}-errors.png", title=f"{case}: tracking errors")
    plot_history(results, figures / f"{case}-fig2.png", title=f"{case}: " + ", ".join(r.plant_model for r in results))
    outcome = {"case": case, "base": base, "results": results, "lines": lines, "agreement": {}}
    by_model = {r.plant_model: r for r in results}
    if "paper" in by_model and "jsbsim" in by_model:
        check = run_scenario(base.with_overrides(["plant.model=jsbsim", "plant.kinematics=paper",
                                                  f"name={case}-paper-kinematics"]))
        lines.append(check.summary_line(check.save(out_dir, figure=False)))
        outcome["agreement"] = {
            "jsbsim": max_state_difference(by_model["paper"], by_model["jsbsim"]),
            "jsbsim, paper kinematics": max_state_difference(by_model["paper"], check),
            "gap": max_kinematic_gap(by_model["jsbsim"]),
        }
    return outcome


_STATE_UNITS = {"p": "deg/s", "q": "deg/s", "r": "deg/s"}


def _agreement_table(agreement: dict) -> list[str]:
    columns = [k for k in agreement if k != "gap"]
    lines = ["| state | " + " | ".join(f"max \\|paper - {c}\\|" for c in columns) + " |",
             "|---|" + "---|" * len(columns)]
    for state in agreement[columns[0]]:
        unit = _STATE_UNITS.get(state, "deg")
        lines.append(f"| {state} ({unit}) | " + " | ".join(f"{agreement[c][state]:.3g}" for c in columns) + " |")
    gap = agreement["gap"]
    lines += ["", f"Largest exact-minus-paper kinematic terms along the JSBSim run: alpha' {gap['alpha_total']:.3g} deg/s "
              f"(rate coupling {gap['alpha_rates']:.3g}, gravity {gap['alpha_gravity']:.3g}), beta' "
              f"{gap['beta_total']:.3g} deg/s (rate coupling {gap['beta_rates']:.3g}, gravity {gap['beta_gravity']:.3g})."]
    return lines


def _section(outcome: dict) -> list[str]:
    case, base, results = outcome["case"], outcome["base"], outcome["results"]
    lines = [f"## {case}", "", base.description, "",
             f"Plant {base.plant.flight_condition}, controller {base.controller.flight_condition}, "
             f"q0 = {base.controller.q[0]:g}, lambda_c = {base.command.lambda_c:g}.", ""]
    lines += _case_table(base, results)
    if outcome["agreement"]:
        lines += ["", "Agreement of the state histories with the paper-model plant:", ""]
        lines += _agreement_table(outcome["agreement"])
    lines += ["", f"![{case} tracking errors](figures/{case}-errors.png)", "",
              f"![{case} Fig. 2 panels](figures/{case}-fig2.png)", ""]
    return lines


def _trim_table() -> list[str]:
    """Level-flight trims of jsbsim-full beside the paper's alpha0."""
    from .flight_condition import load_flight_condition
    from .plants.jsbsim_full import default_actuators, trim_level_flight

    lines = ["Level-flight trim of `jsbsim-full` (the paper assumes alpha0 = 1.5 deg, theta0 = 0 at both conditions):",
             "", "| condition | V (ft/s) | alpha (deg) | elevator (deg) | throttle | thrust (lbf) |", "|---|---|---|---|---|---|"]
    for name in ("FC1", "FC2"):
        fc = load_flight_condition(name)
        t = trim_level_flight(name, fc.V_fps, False, tuple(sorted(default_actuators().items())), 0.001)
        lines.append(f"| {name} (Mach {fc.mach:g}, {fc.altitude_ft:g} ft) | {t.V_fps:.1f} | {math.degrees(t.alpha_rad):.3f} | "
                     f"{math.degrees(t.elevator_rad):.3f} | {t.throttle:.3f} | {t.thrust_lbf:.0f} |")
    return lines + [""]


def reproduce(out_dir: Path, plants: Sequence[str] | None = None, cases: Sequence[str] = PAPER_CASES,
              jobs: int | None = None, verbose: bool = True) -> Path:
    """Run `cases` on `plants` (in `jobs` processes), save every run and write `out_dir/report.md`."""
    started = time.perf_counter()
    plants = tuple(plants or DEFAULT_PLANTS)
    out_dir = Path(out_dir)
    (out_dir / "figures").mkdir(parents=True, exist_ok=True)
    jobs = jobs or min(2, os.cpu_count() or 1)
    with ProcessPoolExecutor(max_workers=jobs) as pool:
        futures = [pool.submit(_run_case, case, plants, out_dir) for case in cases]
        sections: list[str] = []
        for future in futures:
            outcome = future.result()
            if verbose:
                print("\n".join(outcome["lines"]), flush=True)
            sections += _section(outcome)
    meta = run_metadata()
    trims = _trim_table() if "jsbsim-full" in plants else []
    head = [
        "# jsb-npc: the paper's maneuvers",
        "",
        f"Generated {meta['timestamp_utc']} by jsb-npc {meta['versions']['jsb-npc']} "
        f"(git {meta['git_revision'] or 'n/a'}), plants: {', '.join(plants)}.",
        "",
        RECONSTRUCTION_NOTE,
        "",
        "e_max and u_max are peak absolute values over the whole run (t = 0 included), in degrees. "
        "Outputs are (theta, beta, phi) except R1 (alpha, beta, phi); controls are (aileron, rudder, elevator). "
        "On `jsbsim-full` the speed is free (throttle held at trim), u is the deviation from the trim surfaces and "
        "the law clips it to the actuator limits.",
        "",
        *trims,
    ]
    report = out_dir / "report.md"
    write_text_atomic(report, "\n".join(head + sections) + f"\nWall time {time.perf_counter() - started:.1f} s.\n")
    return report
