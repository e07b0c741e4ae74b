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
from .plotting import plot_errors
from .results import SimulationResult
from .runner import run_scenario
from .scenario import Scenario, load_scenario

__all__ = ["reproduce", "DEFAULT_PLANTS", "RECONSTRUCTION_NOTE"]

DEFAULT_PLANTS = ("paper",)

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


def _run_case(case: str, plants: Sequence[str], out_dir: Path) -> tuple[Scenario, list[SimulationResult], list[str]]:
    """Fly one case on every plant, save the runs and the error overlay (runs in a worker process)."""
    base = load_scenario(case_path(case))
    results, lines = [], []
    for plant in plants:
        result = run_scenario(base.with_overrides([f"plant.model={plant}"]))
        where = result.save(out_dir)
        results.append(result)
        lines.append(result.summary_line(where))
    plot_errors(results, out_dir / "figures" / f"{case}-errors.png", title=f"{case}: tracking errors")
    return base, results, lines


def _section(case: str, base: Scenario, results: Sequence[SimulationResult]) -> list[str]:
    lines = [f"## {case}", "", base.description, "",
             f"Plant {base.plant.flight_condition}, controller {base.controller.flight_condition}, "
             f"q0 = {base.controller.q[0]:g}, lambda_c = {base.command.lambda_c:g}.", ""]
    lines += _case_table(base, results)
    lines += ["", f"![{case} tracking errors](figures/{case}-errors.png)", ""]
    lines += ["Fig. 2 panels: " + ", ".join(f"[{r.plant_model}]({r.name}-{r.plant_model}/history.png)" for r in results), ""]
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
        for case, future in zip(cases, futures):
            base, results, lines = future.result()
            if verbose:
                print("\n".join(lines), flush=True)
            sections += _section(case, base, results)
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
