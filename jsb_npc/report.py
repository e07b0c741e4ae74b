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

DEFAULT_PLANTS = ("paper", "jsbsim")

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
    plot_history(results, figures / f"{case}-fig2.png", title=f"{case}: paper model and JSBSim")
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
    head = [
        "# jsb-npc: the paper's maneuvers",
        "",
        f"Generated {meta['timestamp_utc']} by jsb-npc {meta['versions']['jsb-npc']} "
        f"(git {meta['git_revision'] or 'n/a'}), plants: {', '.join(plants)}.",
        "",
        RECONSTRUCTION_NOTE,
        "",
        "e_max and u_max are peak absolute values over the whole run (t = 0 included), in degrees. "
        "Outputs are (theta, beta, phi) except R1 (alpha, beta, phi); controls are (aileron, rudder, elevator).",
        "",
    ]
    report = out_dir / "report.md"
    write_text_atomic(report, "\n".join(head + sections) + f"\nWall time {time.perf_counter() - started:.1f} s.\n")
    return report
