"""The report's section on the zero dynamics (Sec. III): case `Z1` flown with its weight on alpha and without it
(`controller.zero_dynamics.q = 0`) on the plants with the paper's derivatives, and the linearised zero dynamics'
eigenvalues of the paper's outputs and of the flight-path angle (`analysis.zero_dynamics`)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Sequence


from ..aircraft.model import PaperAircraftModel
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


def zero_dynamics_blocks(runs: dict[str, list[RunResult]], figure: str, base: Scenario) -> list[Block]:
    """The section of case `base`: the eigenvalues, the runs' table (plain and weighted per plant), the figure, the
    run folders."""
    case, z = base.name, base.controller.zero_dynamics
    rows, folders = [], []
    for plant, results in runs.items():
        for result in results:
            m = result.metrics
            plain = result.name.endswith(PLAIN_SUFFIX)
            rows.append([f"`{plant}`", "0 (plain law)" if plain else fmt(z["q"][0]), result.status,
                         m["detail"], fixed(m["alpha_max_deg"], 2),
                         *(fixed(m["e_max_deg"][o], 3) for o in result.output_names)])
            folders.append(f"[{result.name} on {plant}]({run_directory_name(result.name, result.plant_model)}/)")
    return [
        Heading(2, f"Zero dynamics: case {case}"),
        Paragraph(literal(base.description) + "."),
        Paragraph("The linearised zero dynamics at the design model's trim (the transmission zeros of Eq. (26) "
                  "linearised by central differences, `jsb_npc.analysis.zero_dynamics`; closed forms and their test in "
                  "the theory page), 1/s:"),
        Table(["outputs", "eigenvalues", "what they are"], _eigenvalues(base)),
        Paragraph("The flight-path angle's right-half-plane zero is the classic case, but a cost on the one-step "
                  "prediction of eta cannot stabilise it (the loop's Jacobian keeps a real unstable eigenvalue at "
                  "every weight: theory page). The paper's outputs have stable zero dynamics whose one coordinate, "
                  f"alpha, is unacceptable on this maneuver: past the case's limit of {base.plant.departure_alpha_deg:g} "
                  f"deg (`plant.departure_alpha_deg`). {case} weighs alpha(t+h) - alpha_trim by q = {fmt(z['q'][0])} "
                  "(`[controller.zero_dynamics]`), paying in tracking error:"),
        Table(["plant", "q on alpha", "status", "detail", "peak alpha (deg)",
               *(f"e_max {o} (deg)" for o in base.outputs)], rows),
        Image(f"figures/{figure}", f"{case}: alpha against its limit (top) and the theta error (bottom), the plain law "
              "dashed"),
        Paragraph("Run folders: " + ", ".join(folders)),
    ]
