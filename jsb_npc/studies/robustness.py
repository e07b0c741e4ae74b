"""`jsb-npc robustness`: the paper's law against speed changes, on the full-nonlinear JSBSim aircraft.

The grid: initial speed offset x throttle policy x the controller's design flight condition x
controller variant (the paper's fixed-parameter law, or the law whose design model is rescaled to
the measured V and qbar every step) x actuators. It is the shipped study file `studies/shipped/robustness.toml`,
flown by the study engine (Dask); this module turns the study's table into the grid's report and figures.
"""

from __future__ import annotations

import time
from dataclasses import asdict
from pathlib import Path
from typing import Sequence

import numpy as np
import pandas as pd

from importlib.resources import files

from ..aircraft.airframe import default_actuators
from ..atomic import atomic_directory, write_utf8
from ..errors import UserError
from ..json_io import dumps_json
from ..report.document import Heading, Image, Paragraph, Table, to_html, to_markdown
from ..report.numbers import fixed, fmt, no_negative_zero
from ..report.study_figures import plot_speed_grid, plot_worst_case
from ..runs.output import run_directory_name
from ..runs.result import RunResult
from ..scenario.overrides import apply_overrides
from ..scenario.schema import Scenario
from ..toml_io import read_toml
from .engine import run_study
from .grid import ACTUATORS, QUICK_LEVELS, THROTTLES, GridPoint, full_grid, quick_grid
from .spec import Study, parse_study

__all__ = ["GridPoint", "full_grid", "quick_grid", "robustness", "robustness_study", "grid_table", "summarise",
           "findings", "STUDY_FILE"]

#: the shipped study file of the grid; --quick flies grid.QUICK_LEVELS of it
STUDY_FILE = "robustness.toml"
_COLUMNS = {"plant.speed_offset_pct": "speed_offset_pct", "plant.throttle": "throttle", "speed_change_pct": "dV_min_pct"}


def robustness_study(case: str | Path = "A1.2", quick: bool = False, extra: Sequence[str] = ()) -> Study:
    """The shipped grid as a Study: on `case`, with `extra` keys for every run, all levels or the quick subset."""
    apply_overrides({}, extra)  # a bad key named as --set's (as the study's own `set`, it would be set[i])
    raw = read_toml(files("jsb_npc.studies.shipped") / STUDY_FILE)
    raw["base"] = str(case)
    raw["set"] = list(extra)
    if quick:
        grid = raw["grid"]
        for axis, levels in QUICK_LEVELS.items():
            grid[axis] = levels if isinstance(grid[axis], list) else {k: grid[axis][k] for k in levels}
        raw["name"] = "robustness-quick-runs"
    return parse_study(raw)


def grid_table(study: Study, rows: pd.DataFrame) -> pd.DataFrame:
    """The study's rows as the grid's table: one row per grid point in grid order, the grid's column names."""
    table = rows.set_index("id").loc[list(study.ids)].reset_index()
    return table.rename(columns=_COLUMNS)


def _point(row: dict) -> GridPoint:
    return GridPoint(float(row["speed_offset_pct"]), str(row["throttle"]), str(row["design_fc"]), str(row["variant"]),
                     str(row["actuators"]))


def summarise(table: pd.DataFrame, outputs: Sequence[str]) -> pd.DataFrame:
    """Per variant and design condition: worst and mean e_max per output, runs diverged."""
    columns = [f"e_max_{o}_deg" for o in outputs]
    grouped = table.groupby(["actuators", "variant", "design_fc"])
    summary = grouped[columns].agg(["mean", "max"])
    summary.columns = [f"{c}_{stat}" for c, stat in summary.columns]
    summary["not_ok"] = grouped["status"].apply(not_ok_counts)
    summary["runs"] = grouped.size()
    return summary.reset_index()


_SYMBOL = {"theta": "θ", "beta": "β", "phi": "φ", "alpha": "α"}


def not_ok_counts(statuses: pd.Series) -> str:
    """How many runs ended with each status other than ok, by name: "2 tracking_lost, 1 diverged" ('' for none)."""
    counts = statuses[statuses != "ok"].value_counts()
    return ", ".join(f"{n} {status}" for status, n in counts.items())


def _summary_table(summary: pd.DataFrame, outputs: Sequence[str]) -> Table:
    """The summary in a table that fits a laptop screen: mean / worst in one cell per output."""
    header = ["actuators", "law", "design", *(f"peak e_{_SYMBOL.get(o, o)} mean / worst (deg)" for o in outputs),
              "not ok (status)", "runs"]
    rows = [[r["actuators"], r["variant"], r["design_fc"],
             *(f"{fmt(r[f'e_max_{o}_deg_mean'])} / {fmt(r[f'e_max_{o}_deg_max'])}" for o in outputs),
             r["not_ok"] or "0", str(r["runs"])] for _, r in summary.iterrows()]
    return Table(header, rows)


_RUN_COLUMNS = (("actuators", "actuators", None), ("speed_offset_pct", "speed (%)", "fmt"), ("throttle", "throttle", None),
                ("design_fc", "design", None), ("variant", "law", None), ("status", "status", None),
                ("t_at_limit_s", "at a limit (s)", "fixed"), ("dV_min_pct", "ΔV min (%)", "fixed"),
                ("dV_end_pct", "ΔV end (%)", "fixed"), ("nz_max_g", "peak n_z (g)", "fmt"))


def _runs_table(table: pd.DataFrame, outputs: Sequence[str]) -> Table:
    """Every run, short headers with units."""
    columns = list(_RUN_COLUMNS[:6]) + [(f"e_max_{o}_deg", f"e_max {_SYMBOL.get(o, o)} (deg)", "fmt") for o in outputs] \
        + list(_RUN_COLUMNS[6:])
    cell = {None: str, "fmt": fmt, "fixed": fixed}
    rows = [[cell[kind](row[key]) for key, _, kind in columns] for _, row in table.iterrows()]
    return Table([head for _, head, _ in columns], rows)


def _range(values) -> str:
    lo, hi = float(np.min(values)), float(np.max(values))
    return f"{fmt(lo, 2)}" if fmt(lo, 2) == fmt(hi, 2) else f"{fmt(lo, 2)}-{fmt(hi, 2)}"


_THROTTLE_TEXT = {"trim": "with the throttle held at trim", "idle": "at idle", "full": "at full throttle",
                  "speed-hold": "with the PI speed hold"}


def _offset_text(offset: float) -> str:
    return "the design speed" if offset == 0 else f"a start {abs(offset):g} % {'above' if offset > 0 else 'below'} the design speed"


def findings(table: pd.DataFrame, outputs: Sequence[str]) -> list[str]:
    """The study's findings in sentences, every number measured in `table`."""
    text: list[str] = []
    key = [f"e_max_{o}_deg" for o in outputs]
    worst_output = table[key].mean().idxmax()  # the output whose errors dominate
    name = _SYMBOL.get(worst_output[len("e_max_"):-len("_deg")], worst_output)
    loss = ", ".join(f"{_range(-g['dV_min_pct'])} % {_THROTTLE_TEXT.get(t, t)}" for t, g in table.groupby("throttle", sort=False))
    text.append(f"Every run loses speed in the pull-up (its lowest speed below the start): {loss}; the load factor "
                f"peaks at {_range(table['nz_max_g'])} g.")
    for actuators, runs in table.groupby("actuators", sort=False):
        laws = {v: g for v, g in runs.groupby("variant")}
        if {"fixed", "scheduled"} <= set(laws):
            fixed_, scheduled = laws["fixed"], laws["scheduled"]
            text.append(f"With {actuators} actuators the fixed-parameter law's peak {name} error averages "
                        f"{fmt(fixed_[worst_output].mean(), 2)} deg (worst {fmt(fixed_[worst_output].max(), 2)} deg), the "
                        f"scheduled law's {fmt(scheduled[worst_output].mean(), 2)} deg (worst "
                        f"{fmt(scheduled[worst_output].max(), 2)} deg); the scheduled law's worst peaks are "
                        + ", ".join(f"{fmt(scheduled[k].max(), 2)} deg in {_SYMBOL.get(o, o)}" for k, o in zip(key, outputs))
                        + ".")
            by_speed = fixed_.groupby("speed_offset_pct")[worst_output].mean()
            if len(by_speed) > 1:
                trend = "grows" if by_speed.iloc[0] > by_speed.iloc[-1] else "does not grow"
                text.append(f"The fixed law's peak {name} error {trend} as the start is slower: mean "
                            f"{fmt(by_speed.iloc[0], 2)} deg from {_offset_text(by_speed.index[0])} "
                            f"against {fmt(by_speed.iloc[-1], 2)} deg from {_offset_text(by_speed.index[-1])}.")
            designs = fixed_.groupby("design_fc")[worst_output].mean()
            if len(designs) > 1:
                best, worst = designs.idxmin(), designs.idxmax()
                text.append(f"Designed at {best}, the fixed law does better than designed at {worst} (mean peak {name} "
                            f"error {fmt(designs[best], 2)} against {fmt(designs[worst], 2)} deg).")
            throttles = fixed_.groupby("throttle")[worst_output].mean()
            if len(throttles) > 1:
                than = "less" if throttles.max() - throttles.min() < fixed_[worst_output].mean() - scheduled[worst_output].mean() else "more"
                text.append(f"Throttle matters {than} than scheduling: the fixed law's mean peak {name} error ranges from "
                            f"{fmt(throttles.min(), 2)} deg ({throttles.idxmin()}) to {fmt(throttles.max(), 2)} deg "
                            f"({throttles.idxmax()}).")
        not_ok = not_ok_counts(runs["status"])
        if actuators == "plausible":
            text.append("With the plausible actuators the peak errors are "
                        + ", ".join(f"{_range(runs[k])} deg in {_SYMBOL.get(o, o)}" for k, o in zip(key, outputs))
                        + f", with {_range(runs['t_at_limit_s'])} s of each run at a control limit"
                        + (f" and of its {len(runs)} runs {not_ok}" if not_ok else "")
                        + ": the actuators, not the law, limit this maneuver.")
    return text


def _actuator_text(actuators: str) -> str:
    if actuators == "unlimited":
        return "unlimited actuators (±90 deg at 10,000 deg/s)"
    limits = default_actuators()
    return "plausible actuators (" + ", ".join(f"{c} {lo:g}/+{hi:g} deg at {rate:g} deg/s"
                                              for c, (lo, hi, rate) in limits.items()) + ")"


def robustness(out_dir: Path, case: str = "A1.2", quick: bool = False, extra: Sequence[str] = (),
               jobs: int | None = None, verbose: bool = True) -> dict[str, Path]:
    """Run the grid (the shipped study, on Dask) and write robustness.csv / .md / .html and figures under
    out_dir/robustness/ (out_dir/robustness-quick/ for the quick subset, which never replaces the grid's report);
    returns the paths.

    The runs stream to the study's Parquet dataset (out_dir/robustness-runs/, or robustness-quick-runs/) as they
    finish; a rerun skips the runs already there (same resolved scenario). The grid's report is this module's
    (the study engine's generic summary is not written for it). The tables and figures are written as
    one set (the folder is replaced in one step), so a kill leaves the previous set whole.
    """
    started = time.perf_counter()
    study = robustness_study(case, quick, extra)  # every run resolved and validated before any is flown
    outcome = run_study(study, Path(out_dir), workers=jobs, verbose=verbose, summary=False, keep_worst=1)
    if outcome.missing:
        raise UserError(f"robustness: {outcome.missing} of {len(study)} runs not flown (a batch was lost); rerun "
                        "to resume")
    table = grid_table(study, outcome.table)
    key = [f"e_max_{o}_deg" for o in study.outputs]
    if not outcome.worst:  # every run failed to build (a trim that fails at every point): no grid to report
        first = table.iloc[0].get("detail", "") if len(table) else ""
        raise UserError(f"robustness: none of the {len(study)} runs could be flown (the first: {str(first)[:200]}); "
                        f"their rows are in {outcome.folder}")
    worst_id, worst_result = outcome.worst[0]  # kept by the worker that flew it: its figure needs its history
    worst = _point(table[table["id"] == worst_id].iloc[0].to_dict())
    final = Path(out_dir) / ("robustness-quick" if quick else "robustness")
    wall = time.perf_counter() - started  # the runs' time, as the report and the line below both say
    with atomic_directory(final, owned=_TABLE_FILES) as out:
        paths = _write_tables(out, table, study.base, worst, worst_result, len(study), wall)
    paths = {name: final / path.relative_to(out) for name, path in paths.items()}
    if verbose:
        ok = int((table["status"] == "ok").sum())
        statuses = ", ".join(f"{n} {s}" for s, n in table["status"].value_counts().items())
        print(f"robustness: {len(table)} runs ({statuses}) in {wall:.1f} s; worst "
              f"{worst.variant} law, design {worst.design_fc}, speed {worst.speed_offset_pct:+g} %, throttle "
              f"{worst.throttle}, {worst.actuators} actuators: max e_max {table[key].max(axis=1).max():.3g} deg; "
              f"{ok} tracked; wrote {paths['markdown']}")
    return paths


#: what the report folder holds (anything else a user put there is kept)
_TABLE_FILES = ("robustness.csv", "robustness.md", "robustness.html", "robustness.json", "worst_case.png")


def _write_tables(out: Path, table: pd.DataFrame, base: Scenario, worst: GridPoint, worst_result: RunResult,
                  n_points: int, wall: float) -> dict[str, Path]:
    """The csv, md, html, json and figures of the study, and the worst run's folder, into `out`."""
    outputs = base.outputs
    worst_dir = worst_result.save(out, folder=run_directory_name(worst_result.name, worst_result.plant_model))
    levels = [a for a in ACTUATORS if a in set(table["actuators"])]
    paths = {"csv": out / "robustness.csv", "markdown": out / "robustness.md", "html": out / "robustness.html",
             "worst_figure": out / "worst_case.png",
             "worst_run": worst_dir, **{f"grid_figure_{a}": out / f"e_max_vs_speed_{a}.png" for a in levels}}
    write_utf8(paths["csv"], no_negative_zero(table).to_csv(index=False))
    summary = summarise(table, outputs)
    found = findings(table, outputs)
    worst_title = (f"Worst case: speed {worst.speed_offset_pct:+g} %, throttle {worst.throttle}, design {worst.design_fc}, "
                   f"{worst.variant} law ({worst_result.status})\n{_actuator_text(worst.actuators)}")
    blocks = [
        Heading(1, f"Robustness to speed: case {base.name} on jsbsim-full"),
        Paragraph(f"{n_points} runs (the shipped study `{STUDY_FILE}`, on Dask) in {wall:.1f} s. Plant flight condition "
                  f"{base.plant.flight_condition}; speed offsets are of the initial, trimmed level-flight speed. Peak "
                  "errors in deg; 'at a limit' is the time some control sits at its actuator limit; ΔV in % of the "
                  "initial speed; n_z the peak load factor. Actuators: " + "; ".join(_actuator_text(a) for a in levels)
                  + "."),
        Heading(2, "Findings"), *(Paragraph(t) for t in found),
        Heading(2, "Summary by actuators, controller variant and design condition"), _summary_table(summary, outputs),
        *[Image(f"e_max_vs_speed_{a}.png", f"Peak tracking error against initial speed, {a} actuators") for a in levels],
        Image("worst_case.png", "The worst case: airspeed, dynamic pressure, load factor, tracking errors and control "
                                "surfaces with the limits the law applied"),
        Heading(2, "Every run"), _runs_table(table, outputs),
    ]
    for a in levels:
        plot_speed_grid(table[table["actuators"] == a], outputs, THROTTLES, paths[f"grid_figure_{a}"], f"{a} actuators")
    plot_worst_case(worst_result, worst_title, paths["worst_figure"])
    write_utf8(paths["markdown"], to_markdown(blocks))
    write_utf8(paths["html"], to_html(blocks, out, f"Robustness to speed: {base.name}"))
    summary = {"case": base.name, "runs": n_points, "wall_s": wall, "worst": asdict(worst), "findings": found}
    write_utf8(out / "robustness.json", dumps_json(summary, indent=2) + "\n")
    return paths
