"""`jsb-npc robustness`: the paper's law against speed changes, on the full-nonlinear JSBSim aircraft.

The grid: initial speed offset x throttle policy x the controller's design flight condition x
controller variant (the paper's fixed-parameter law, or the law whose design model is rescaled to
the measured V and qbar every step). Each point flies one case (default A1.2: plant FC2) on
`jsbsim-full`; the runs are spread over processes.
"""

from __future__ import annotations

import itertools
import json
import time
from dataclasses import asdict, dataclass
from functools import partial
from pathlib import Path
from typing import Sequence

import numpy as np
import pandas as pd

from ..atomic import atomic_directory
from ..plants.options import THROTTLE_POLICIES
from ..report.document import Heading, Image, Paragraph, Table, to_html, to_markdown
from ..runs.result import RunResult
from ..scenario.schema import Scenario
from ..scenario.shipped import load_case
from ..sim.build import run_scenario
from .journal import Journal, run_key
from .pool import run_in_processes, worker_count

__all__ = ["GridPoint", "full_grid", "quick_grid", "run_point", "robustness", "summarise"]

SPEED_OFFSETS_PCT = (-20.0, -10.0, 0.0, 10.0, 20.0)
THROTTLES = THROTTLE_POLICIES
DESIGN_FCS = ("FC2", "FC1")
VARIANTS = ("fixed", "scheduled")
#: plausible: airframe.toml [actuators]; unlimited: +-90 deg at 10,000 deg/s, which isolates the effect of speed
ACTUATORS = ("plausible", "unlimited")
_UNLIMITED = ["plant.actuator_limits_deg={aileron = [-90.0, 90.0], rudder = [-90.0, 90.0], elevator = [-90.0, 90.0]}",
              "plant.actuator_rates_dps={aileron = 1e4, rudder = 1e4, elevator = 1e4}"]


@dataclass(frozen=True)
class GridPoint:
    """One run of the study."""

    speed_offset_pct: float
    throttle: str
    design_fc: str
    variant: str
    actuators: str = "plausible"

    def overrides(self) -> list[str]:
        return (_UNLIMITED if self.actuators == "unlimited" else []) + ["plant.model=jsbsim-full", f"plant.speed_offset_pct={self.speed_offset_pct!r}",
                f"plant.throttle={self.throttle}", f"controller.flight_condition={self.design_fc}",
                f"controller.scheduled={'true' if self.variant == 'scheduled' else 'false'}"]


def full_grid() -> list[GridPoint]:
    """5 offsets x 4 throttle policies x 2 design conditions x 2 variants x 2 actuator sets = 160 runs."""
    return [GridPoint(*p) for p in itertools.product(SPEED_OFFSETS_PCT, THROTTLES, DESIGN_FCS, VARIANTS, ACTUATORS)]


def quick_grid() -> list[GridPoint]:
    """An 8-run subset: offsets -20 and 0 %, throttle trim and speed-hold, FC2, both variants, ideal actuators."""
    return [GridPoint(*p) for p in itertools.product((-20.0, 0.0), ("trim", "speed-hold"), ("FC2",), VARIANTS,
                                                     ("unlimited",))]


def _scenario(case: str | Path, point: GridPoint, extra: Sequence[str]) -> Scenario:
    return load_case(case).with_overrides(point.overrides() + list(extra))


def _metrics(point: GridPoint, result: RunResult) -> dict:
    m = result.metrics
    V = result.column("V_fps")
    row = {**asdict(point), "status": m["status"], "t_end_s": m["t_end_s"]}
    row.update({f"e_max_{o}_deg": v for o, v in m["e_max_deg"].items()})
    row.update({f"e_rms_{o}_deg": v for o, v in m["e_rms_deg"].items()})
    row.update({f"u_max_{c}_deg": v for c, v in m["u_max_deg"].items()})
    row.update({
        "t_at_limit_s": m["t_at_limit_s"],
        "V0_fps": float(V[0]),
        "V_min_fps": float(np.nanmin(V)),
        "V_end_fps": float(V[-1]),
        "dV_min_pct": m["speed_change_pct"],
        "dV_end_pct": float(100.0 * (V[-1] / V[0] - 1.0)),
        "qbar_min_psf": float(np.nanmin(result.column("qbar_psf"))),
        "nz_max_g": m["nz_max_g"],
        "wall_s": m["wall_s"],
    })
    return row


def run_point(point: GridPoint, case: str = "A1.2", extra: Sequence[str] = ()) -> tuple[dict, RunResult]:
    """Fly one grid point; returns its row of metrics and its result."""
    result = run_scenario(_scenario(case, point, extra))
    return _metrics(point, result), result


def summarise(table: pd.DataFrame, outputs: Sequence[str]) -> pd.DataFrame:
    """Per variant and design condition: worst and mean e_max per output, runs diverged."""
    columns = [f"e_max_{o}_deg" for o in outputs]
    grouped = table.groupby(["actuators", "variant", "design_fc"])
    summary = grouped[columns].agg(["mean", "max"])
    summary.columns = [f"{c}_{stat}" for c, stat in summary.columns]
    summary["stopped_early"] = grouped["status"].apply(lambda s: int((s != "ok").sum()))
    summary["runs"] = grouped.size()
    return summary.reset_index()


def _table(frame: pd.DataFrame, digits: int = 3) -> Table:
    def cell(v):
        return f"{v:.{digits}g}" if isinstance(v, float) else str(v)

    return Table(list(frame.columns), [[cell(v) for v in row] for row in frame.itertuples(index=False)])


def _plot_grid(table: pd.DataFrame, outputs: Sequence[str], path: Path, title: str) -> None:
    from ..report.figures import plt  # the non-interactive backend

    throttles = [t for t in THROTTLES if t in set(table["throttle"])]
    fig, axes = plt.subplots(len(outputs), len(throttles), figsize=(4 * len(throttles), 2.8 * len(outputs)),
                             sharex=True, squeeze=False, constrained_layout=True)
    styles = {("fixed", "FC2"): ("#1f77b4", "-"), ("scheduled", "FC2"): ("#2ca02c", "-"),
              ("fixed", "FC1"): ("#1f77b4", "--"), ("scheduled", "FC1"): ("#2ca02c", "--")}
    for j, throttle in enumerate(throttles):
        for i, output in enumerate(outputs):
            ax = axes[i][j]
            for (variant, fc), group in table[table["throttle"] == throttle].groupby(["variant", "design_fc"]):
                group = group.sort_values("speed_offset_pct")
                color, style = styles.get((variant, fc), ("#7f7f7f", ":"))
                ok = group["status"] == "ok"
                ax.plot(group["speed_offset_pct"], group[f"e_max_{output}_deg"], style, color=color, marker="o",
                        label=f"{variant}, design {fc}")
                ax.plot(group["speed_offset_pct"][~ok], group[f"e_max_{output}_deg"][~ok], "x", color="k", ms=9)
            ax.grid(True, alpha=0.3)
            if i == 0:
                ax.set_title(f"throttle: {throttle}", fontsize=10)
            if j == 0:
                ax.set_ylabel(f"e_max {output} (deg)")
            if i == len(outputs) - 1:
                ax.set_xlabel("initial speed offset (%)")
    axes[0][0].legend(fontsize=7)
    fig.suptitle(f"Peak tracking error against initial speed, {title} (x: run stopped early)")
    fig.savefig(path, dpi=90)
    plt.close(fig)


def _plot_worst(result: RunResult, point: GridPoint, path: Path) -> None:
    from ..report.figures import plt

    frame = result.to_pandas()
    fig, axes = plt.subplots(3, 1, figsize=(9, 8), sharex=True, constrained_layout=True)
    axes[0].plot(frame["t_s"], frame["V_fps"], color="#2ca02c")
    axes[0].set_ylabel("V (ft/s)")
    axes[1].plot(frame["t_s"], frame["qbar_psf"], color="#2ca02c")
    axes[1].set_ylabel("qbar (lbf/ft^2)")
    for o, color in zip(result.output_names, ("#1f77b4", "#d62728", "#9467bd")):
        axes[2].plot(frame["t_s"], frame[f"{o}_err_deg"], color=color, label=f"{o} error")
    axes[2].set_ylabel("error (deg)")
    axes[2].set_xlabel("t (s)")
    axes[2].legend(fontsize=8)
    for ax in axes:
        ax.grid(True, alpha=0.3)
    fig.suptitle(f"Worst case: speed {point.speed_offset_pct:+g} %, throttle {point.throttle}, "
                 f"design {point.design_fc}, {point.variant} law ({result.status})")
    fig.savefig(path, dpi=90)
    plt.close(fig)


def robustness(out_dir: Path, case: str = "A1.2", points: Sequence[GridPoint] | None = None,
               extra: Sequence[str] = (), jobs: int | None = None, verbose: bool = True) -> dict[str, Path]:
    """Run the grid, write robustness.csv / .md / .html and figures under out_dir/robustness/; returns the paths.

    Each finished run is journalled in out_dir/robustness.journal.jsonl as it completes; a rerun skips the runs
    already there (same scenario, same code). The tables and figures are written as one set (the folder is
    replaced in one step), so a kill leaves the previous set whole.
    """
    started = time.perf_counter()
    points = list(points or full_grid())
    scenarios = [_scenario(case, p, extra) for p in points]  # validates every run before any is flown
    base = scenarios[0]
    keys = [run_key(s.to_dict()) for s in scenarios]
    journal = Journal(Path(out_dir) / "robustness.journal.jsonl")
    pending = [i for i, k in enumerate(keys) if k not in journal.done]
    if verbose and len(pending) < len(points):
        print(f"robustness: resumed: {len(points) - len(pending)} of {len(points)} done, {len(pending)} to go", flush=True)
    jobs = worker_count(jobs)
    outputs = base.outputs
    key = [f"e_max_{o}_deg" for o in outputs]
    results: dict[int, RunResult] = {}
    worst_severity = -np.inf
    for i, (row, result) in zip(pending, run_in_processes(partial(run_point, case=case, extra=tuple(extra)),
                                                          [points[i] for i in pending], jobs, label="robustness",
                                                          progress=verbose)):
        journal.record(keys[i], row)
        severity = _severity(row, key)
        if severity > worst_severity:  # the worst run is kept from its worker, not flown again
            worst_severity, results = severity, {i: result}
    rows = [journal.done[k] for k in keys]
    worst_index = max(range(len(rows)), key=lambda i: (_severity(rows[i], key), -i))
    worst = points[worst_index]
    worst_result = results.get(worst_index) or run_point(worst, case, extra)[1]  # flown again only on a resume
    with atomic_directory(Path(out_dir) / "robustness") as out:
        paths = _write_tables(out, pd.DataFrame(rows), base, worst, worst_result, jobs, started, len(points))
    final = Path(out_dir) / "robustness"
    paths = {name: final / path.relative_to(out) for name, path in paths.items()}
    if verbose:
        table = pd.DataFrame(rows)
        ok = int((table["status"] == "ok").sum())
        statuses = ", ".join(f"{n} {s}" for s, n in table["status"].value_counts().items())
        print(f"robustness: {len(points)} runs ({statuses}) in {time.perf_counter() - started:.1f} s; worst "
              f"{worst.variant} law, design {worst.design_fc}, speed {worst.speed_offset_pct:+g} %, throttle "
              f"{worst.throttle}, {worst.actuators} actuators: max e_max {table[key].max(axis=1).max():.3g} deg; "
              f"{ok} tracked; wrote {paths['markdown']}")
    return paths


def _severity(row: dict, key: Sequence[str]) -> float:
    """How bad a run is: its worst peak error, plus 1e6 when it did not end `ok`."""
    return max(row[k] for k in key) + 1e6 * (row["status"] != "ok")


def _write_tables(out: Path, table: pd.DataFrame, base: Scenario, worst: GridPoint, worst_result: RunResult,
                  jobs: int, started: float, n_points: int) -> dict[str, Path]:
    """The csv, md, html, json and figures of the study, and the worst run's folder, into `out`."""
    outputs = base.outputs
    key = [f"e_max_{o}_deg" for o in outputs]
    worst_dir = worst_result.save(out)
    levels = [a for a in ACTUATORS if a in set(table["actuators"])]
    paths = {"csv": out / "robustness.csv", "markdown": out / "robustness.md", "html": out / "robustness.html",
             "worst_figure": out / "worst_case.png",
             "worst_run": worst_dir, **{f"grid_figure_{a}": out / f"e_max_vs_speed_{a}.png" for a in levels}}
    (out / "robustness.csv").write_text(table.to_csv(index=False))
    summary = summarise(table, outputs)
    wall = time.perf_counter() - started
    shown = ["actuators", "speed_offset_pct", "throttle", "design_fc", "variant", "status", *key, "t_at_limit_s", "dV_min_pct",
             "dV_end_pct", "nz_max_g"]
    blocks = [
        Heading(1, f"Robustness to speed: case {base.name} on jsbsim-full"),
        Paragraph(f"{n_points} runs in {wall:.1f} s on {jobs} processes. Plant flight condition "
                  f"{base.plant.flight_condition}; speed offsets are of the initial, trimmed level-flight speed. e_max in "
                  "deg; t_at_limit_s is the time some control sits at its actuator limit; dV in % of the initial "
                  "speed; nz_max the peak load factor."),
        Heading(2, "Summary by actuators, controller variant and design condition"), _table(summary),
        *[Image(f"e_max_vs_speed_{a}.png", f"e_max against speed, {a} actuators") for a in levels],
        Image("worst_case.png", "the worst case: V, qbar and errors over time"),
        Heading(2, "Every run"), _table(table[shown]),
    ]
    for a in levels:
        _plot_grid(table[table["actuators"] == a], outputs, paths[f"grid_figure_{a}"], f"{a} actuators")
    _plot_worst(worst_result, worst, paths["worst_figure"])
    paths["markdown"].write_text(to_markdown(blocks))
    paths["html"].write_text(to_html(blocks, out, f"Robustness to speed: {base.name}"))
    (out / "robustness.json").write_text(json.dumps({"case": base.name, "runs": n_points, "wall_s": wall,
                                                      "worst": asdict(worst)}, indent=2) + "\n")
    return paths
