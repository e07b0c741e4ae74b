"""The report's section on the zero dynamics (Sec. III): case `Z1` flown with its weight on alpha and without it
(`controller.zero_dynamics.q = 0`) on the plants with the paper's derivatives, and the linearised zero dynamics'
eigenvalues of the paper's outputs and of the flight-path angle (`analysis.zero_dynamics`)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Sequence

import numpy as np

from ..aircraft.airframe import default_actuators
from ..aircraft.model import PaperAircraftModel
from ..aircraft.names import CONTROL_NAMES
from ..runs.output import run_directory_name
from ..runs.result import RunResult
from ..scenario.schema import Scenario
from ..scenario.shipped import load_case
from ..sim.build import design_condition, run_scenario
from .document import Block, Heading, Image, Paragraph, Table, literal
from .numbers import fixed, fmt
from .style import LINE_WIDTH, LIMIT_STYLE, SHARED_LIMIT_COLOR, extremes_kept, plant_color, save_figure, stacked_panels

__all__ = ["ZERO_DYNAMICS_CASE", "ZERO_DYNAMICS_PLANTS", "zero_dynamics_runs", "plot_zero_dynamics",
           "zero_dynamics_blocks", "PLAIN_SUFFIX"]

#: the shipped case of the section
ZERO_DYNAMICS_CASE = "Z1"
#: the plants it flies on (the paper's derivatives: the zero dynamics are those of Eq. 26)
ZERO_DYNAMICS_PLANTS = ("paper", "jsbsim")
#: the plain law's run is named `Z1-plain`
PLAIN_SUFFIX = "-plain"
_DEG = math.degrees(1.0)


def _variants(base: Scenario) -> tuple[Scenario, Scenario]:
    """(the plain law, the case as shipped) of `base`."""
    return base.with_overrides(["controller.zero_dynamics.q=0", f"name={base.name}{PLAIN_SUFFIX}"]), base


def zero_dynamics_runs(plant: str, out_dir: Path, overrides: Sequence[str] = (), saving: dict | None = None,
                       case: str = ZERO_DYNAMICS_CASE) -> list[RunResult]:
    """`case` on `plant` with the plain law and with its weight, saved into `out_dir` (`saving`: RunResult.save's
    options)."""
    base = load_case(case).with_overrides([*overrides, f"plant.model={plant}"])
    results = []
    for scenario in _variants(base):
        result = run_scenario(scenario)
        result.save(out_dir, folder=run_directory_name(result.name, result.plant_model), **(saving or {}))
        results.append(result)
    return results


def plot_zero_dynamics(results: Sequence[RunResult], alpha_limit_deg: float, path: str | Path | None = None,
                       title: str = "", formats: Sequence[str] = ()):
    """Top: alpha of each run (its plant's colour; the plain law dashed) against the limit; bottom: the theta error.
    Saved to `path` (and `formats`), or returned."""
    fig, top, bottom = stacked_panels(title)
    for result in results:
        t, color = result.column("t"), plant_color(result.plant_model)
        plain = result.name.endswith(PLAIN_SUFFIX)
        label = f"{result.plant_model}, " + ("q = 0 (plain law)" if plain else "weighted")
        style = dict(color=color, lw=LINE_WIDTH, ls=(0, (4, 2.5)) if plain else "-")
        top.plot(*extremes_kept(t, result.column("alpha") * _DEG), label=label, **style)
        bottom.plot(*extremes_kept(t, result.column(f"{result.output_names[0]}_err") * _DEG), label=label, **style)
    top.axhline(alpha_limit_deg, color=SHARED_LIMIT_COLOR, label=f"alpha limit {alpha_limit_deg:g} deg", **LIMIT_STYLE)
    top.set_ylabel(r"$\alpha$ (deg)", fontsize=9)
    bottom.set_ylabel(r"$\theta - \theta_c$ (deg)", fontsize=9)
    bottom.set_xlabel("time $t$ (s)", fontsize=9)
    top.legend(fontsize=8, ncols=2)
    for ax in (top, bottom):
        ax.grid(True, alpha=0.4)
    return fig if path is None else save_figure(fig, path, formats)


def _eigenvalues(base: Scenario) -> list[list[str]]:
    """The linearised zero dynamics at the design model's trim: (theta, beta, phi) and (gamma, beta, phi)."""
    from ..analysis.zero_dynamics import linearised_zero_dynamics

    model = PaperAircraftModel(design_condition(base))
    rows = []
    for outputs, note in ((("theta", "beta", "phi"), "the paper's outputs: alpha is left, stable"),
                          (("gamma", "beta", "phi"), "gamma = theta - alpha, z_de kept: non-minimum-phase")):
        values = linearised_zero_dynamics(model, outputs)
        rows.append([f"({', '.join(outputs)})", ", ".join(fixed(v.real, 3) for v in values), note])
    return rows


def _stopped_at_limit(result: RunResult, limit_deg: float) -> bool:
    """The run ended early with |alpha| past the case's alpha limit (`plant.departure_alpha_deg`)."""
    return result.status != "ok" and result.metrics["alpha_max_deg"] >= limit_deg


def _end(result: RunResult, limit_deg: float) -> str:
    """How the run ended, in the report's words: 'ok', or "exceeds the case's 30-deg alpha limit at 1.1 s (run
    stopped; status diverged)"."""
    if _stopped_at_limit(result, limit_deg):
        return (f"exceeds the case's {limit_deg:g}-deg alpha limit at {fixed(result.metrics['t_end_s'], 1)} s (run "
                f"stopped; status {result.status})")
    return result.status


def _feasibility(runs: dict[str, list[RunResult]], base: Scenario) -> str:
    """What the runs show: the plain law tracks until the alpha limit stops it; the weighted law's controls that pass
    the position limits of jsbsim-full's default actuators, with their peaks."""
    limit = base.plant.departure_alpha_deg
    results = [r for rs in runs.values() for r in rs]
    plain = [r for r in results if r.name.endswith(PLAIN_SUFFIX)]
    weighted = [r for r in results if not r.name.endswith(PLAIN_SUFFIX)]
    text = []
    stopped = [r for r in plain if _stopped_at_limit(r, limit)]
    if stopped:
        worst = max(max(r.metrics["e_max_deg"].values()) for r in stopped)
        times = sorted(fixed(r.metrics["t_end_s"], 1) for r in stopped)
        text.append(f"The plain law tracks (peak errors up to {fmt(worst, 2)} deg) until alpha exceeds the case's "
                    f"{limit:g}-deg limit at {' and '.join(dict.fromkeys(times))} s, which stops the run: the zero "
                    "dynamics carry alpha past the limit, the outputs do not diverge.")
    actuators = default_actuators()
    beyond = []
    for control in CONTROL_NAMES:
        peaks = [r.metrics["u_max_deg"][control] for r in weighted]
        low, high, _ = actuators[control]
        reached = [float(np.nanmin(r.column(control))) * _DEG for r in weighted] + [
            float(np.nanmax(r.column(control))) * _DEG for r in weighted]
        if reached and (min(reached) < low or max(reached) > high):
            bound = f"±{high:g}" if -low == high else f"{low:g}/+{high:g}"
            shown = dict.fromkeys((fixed(min(peaks), 1), fixed(max(peaks), 1)))
            beyond.append(f"{'-'.join(shown)} deg of {control} (`jsbsim-full`'s default actuators: {bound} deg)")
    if beyond:
        text.append(f"The weighted law keeps alpha inside the limit but needs {', '.join(beyond)}: beyond realistic "
                    "surface limits, so the flown result is not feasible on an aircraft with such limits (Z1 flies "
                    "the paper's unlimited surfaces).")
    return " ".join(text)


def zero_dynamics_blocks(runs: dict[str, list[RunResult]], figure: str, base: Scenario) -> list[Block]:
    """The section of case `base`: the eigenvalues, the runs' table (plain and weighted per plant, with the peak
    controls), what they show, the figure, the run folders."""
    case, z = base.name, base.controller.zero_dynamics
    limit = base.plant.departure_alpha_deg
    rows, folders = [], []
    for plant, results in runs.items():
        for result in results:
            m = result.metrics
            plain = result.name.endswith(PLAIN_SUFFIX)
            rows.append([f"`{plant}`", "0 (plain law)" if plain else fmt(z["q"][0]), _end(result, limit),
                         m["detail"], fixed(m["alpha_max_deg"], 2),
                         *(fixed(m["e_max_deg"][o], 3) for o in result.output_names),
                         *(fixed(m["u_max_deg"][c], 1) for c in CONTROL_NAMES)])
            folders.append(f"[{result.name} on {plant}]({run_directory_name(result.name, result.plant_model)}/)")
    fc = design_condition(base)
    return [
        Heading(2, f"Zero dynamics: case {case}"),
        Paragraph(literal(base.description) + "."),
        Paragraph(f"The linearised zero dynamics at the {fc.name} design trim (the controller's flight condition, "
                  f"alpha0 = {math.degrees(fc.alpha0_rad):g} deg; the transmission zeros of Eq. (26) linearised by "
                  "central differences, `jsb_npc.analysis.zero_dynamics`; closed forms and their test in the theory "
                  "page), 1/s:"),
        Table(["outputs", "eigenvalues", "what they are"], _eigenvalues(base)),
        Paragraph("The flight-path angle's right-half-plane zero is the classic case, but a cost on the one-step "
                  "prediction of eta cannot stabilise it (the loop's Jacobian keeps a real unstable eigenvalue for "
                  "every weight tried, 0 to 1e6: theory page; a finite sweep, not a proof). The paper's outputs have "
                  "stable zero dynamics whose one coordinate, alpha, is unacceptable on this maneuver: past the case's "
                  f"limit of {limit:g} deg (`plant.departure_alpha_deg`, which stops a run). {case} weighs "
                  f"alpha(t+h) - alpha_trim by q = {fmt(z['q'][0])} (`[controller.zero_dynamics]`), paying in "
                  "tracking error:"),
        Table(["plant", "q on alpha", "end of the run", "detail", "peak alpha (deg)",
               *(f"e_max {o} (deg)" for o in base.outputs), *(f"u_max {c} (deg)" for c in CONTROL_NAMES)], rows),
        *([Paragraph(t) for t in [_feasibility(runs, base)] if t]),
        Image(f"figures/{figure}", f"{case}: alpha against its limit (top) and the theta error (bottom), the plain law "
              "dashed"),
        Paragraph("Run folders: " + ", ".join(folders)),
    ]
