"""The report's comparison of the laws: each law's stability margins at A1.2's trim on the paper model, and the
shipped comparison studies (`jsb-npc study laws`, `laws-full`) where they were flown into the report's folder."""

from __future__ import annotations

import hashlib
import math
from importlib.resources import files
from pathlib import Path

import numpy as np
import pandas as pd

from ..errors import UserError
from ..toml_io import read_toml
from .document import Block, Heading, Image, Paragraph, Table, literal
from .numbers import fmt
from .style import plt, save_figure

__all__ = ["law_levels", "law_scenario", "laws_blocks", "margin_rows", "COMPARISON_STUDIES"]

#: the report's frequency grid of the disk margins (rad/s): a fifth of `jsb-npc margins`' points, 2 % apart (the
#: 40 loops' frequency responses on it are most of the section's cost)
REPORT_OMEGA = np.logspace(-2, 3, 600)
#: the shipped comparison studies (jsb_npc/studies/shipped/<name>.toml), flown by `jsb-npc study NAME`
COMPARISON_STUDIES = ("laws", "laws-full")


def law_levels() -> dict[str, dict[str, object]]:
    """The compared laws by name and their keys: the [grid.law] levels of the shipped laws.toml (one source)."""
    return dict(read_toml(files("jsb_npc.studies.shipped") / "laws.toml")["grid"]["law"])


def law_scenario(case: str, keys: dict[str, object]):
    """Shipped `case` with a law's keys (one of law_levels()) set."""
    from ..scenario.shipped import load_case

    return load_case(case).with_overrides([f"{k}={v!r}" if isinstance(v, str) else f"{k}={v}" for k, v in keys.items()])


def margin_rows(case: str) -> list[list[str]]:
    """Per law: its smallest margins on `case` at trim (paper model), or why there are none. Kept in the user's
    cache (disk_cache) like the trims, keyed by the laws' scenarios, the frequency grid and the versions of the
    libraries that compute them (python-control's import alone is a second of every reproduce)."""
    from ..disk_cache import cached_on_disk

    scenarios = {name: law_scenario(case, keys) for name, keys in law_levels().items()}
    key = ("margin rows", tuple((n, repr(s.to_dict())) for n, s in scenarios.items()),
           hashlib.sha256(REPORT_OMEGA.tobytes()).hexdigest(), _library_versions())
    return cached_on_disk("margins", key, lambda: _computed_margin_rows(scenarios), lambda rows: rows,
                          lambda stored: [[str(cell) for cell in row] for row in stored])


def _library_versions() -> tuple[str, ...]:
    """The installed versions of what the margins are computed with (without importing them)."""
    from importlib.metadata import PackageNotFoundError, version

    found = []
    for name in ("control", "numpy", "scipy", "slycot"):
        try:
            found.append(f"{name} {version(name)}")
        except PackageNotFoundError:
            found.append(f"{name} none")
    return tuple(found)


def _computed_margin_rows(scenarios: dict) -> list[list[str]]:
    from ..analysis.margins import requirement_holds, scenario_margins, smallest_margins

    rows = []
    for name, scenario in scenarios.items():
        try:
            result = scenario_margins(scenario, omega=REPORT_OMEGA)
        except UserError as exc:
            rows.append([f"`{name}`", "", "", "", "", literal(str(exc).split(": ", 1)[-1])])
            continue
        small = smallest_margins(result.rows)
        gain = min(small["gain_margin_low_db"][0], small["gain_margin_high_db"][0])
        rows.append([f"`{name}`", fmt(gain), fmt(small["phase_margin_deg"][0]), fmt(small["delay_margin_s"][0]),
                     fmt(small["disk_gain_margin_db"][0]), "holds" if requirement_holds(result.rows) else "does not hold"])
    return rows


def _study_blocks(out_dir: Path, name: str) -> list[Block]:
    """A comparison study flown into `out_dir/<name>/`: pass rate per law with its Wilson interval, and a figure."""
    from ..studies.store import load_study
    from ..studies.summary import wilson_interval

    try:
        table = load_study(out_dir / name)
    except UserError:
        return [Paragraph(f"`{name}`: not flown into this folder (`jsb-npc study {name} --out {out_dir}`, then "
                          "`reproduce` into the same folder, shows its pass rates here).")]
    rows, rates = [], []
    for law, group in table.groupby("law", sort=False) if "law" in table else []:
        n, passed = len(group), int(group["pass"].sum())
        lo, hi = wilson_interval(passed, n)
        rates.append((str(law), passed / n if n else math.nan, lo, hi))
        worst = max(pd.to_numeric(group.get(f"e_max_{o}_deg"), errors="coerce").max()
                    for o in ("theta", "beta", "phi"))
        rows.append([f"`{law}`", str(n), str(passed), fmt(100 * passed / n), f"{fmt(100 * lo)}-{fmt(100 * hi)}",
                     fmt(worst)])
    if not rates:
        return [Paragraph(f"`{name}`: no runs stored yet.")]
    figure = f"figures/{name}-pass-rate.png"
    _plot_rates(rates, out_dir / figure, name)
    return [Paragraph(f"`{name}` ([its summary]({name}/summary.html)): the same realisations for every law."),
            Table(["law", "runs", "passed", "pass rate (%)", "95 % Wilson interval (%)", "worst e_max (deg)"], rows),
            Image(figure, f"{name}: pass rate per law with its 95 % Wilson interval")]


def _plot_rates(rates: list[tuple[str, float, float, float]], path: Path, title: str) -> None:
    fig, ax = plt.subplots(figsize=(6.5, 3.2), layout="constrained")
    for i, (law, rate, lo, hi) in enumerate(rates):
        ax.errorbar([i], [100 * rate], yerr=[[100 * (rate - lo)], [100 * (hi - rate)]], fmt="o", capsize=4, color="k")
    ax.set_xticks(range(len(rates)), [r[0] for r in rates], fontsize=9)
    ax.set_ylim(-5, 105)
    ax.set_ylabel("pass rate (%)", fontsize=9)
    ax.set_title(f"{title}: pass rate per law (95 % Wilson interval)", fontsize=10)
    ax.grid(True, alpha=0.4)
    path.parent.mkdir(parents=True, exist_ok=True)
    save_figure(fig, path)


def laws_blocks(out_dir: Path, case: str = "A1.2", rows: list[list[str]] | None = None) -> list[Block]:
    """The section: margins per law at trim (`rows` = margin_rows(case), computed here if not given), and the
    comparison studies where flown."""
    blocks: list[Block] = [
        Heading(2, "The laws compared"),
        Paragraph(f"Loop-at-a-time stability margins of each law at {case}'s trim on the paper model (`jsb-npc "
                  "margins`: broken at each actuator and sensor with the other loops closed, the controller's hold "
                  "as a delay of half a period; the smallest over the loops; disk margins on 600 frequencies from "
                  "0.01 to 1000 rad/s). MIL-F-9490D asks 6 dB and 45 deg. These hold at one operating point: "
                  "along the maneuver the margins change with alpha and the surfaces (`jsb-npc margins "
                  f"{case} --at T` gives them at frozen points of the run), and one loop at a time is not all loops "
                  "at once (`jsb-npc margins` adds the multi-loop disk margins where slycot is installed)."),
        Table(["law", "smallest gain margin (dB)", "smallest phase margin (deg)", "smallest delay margin (s)",
               "smallest disk gain margin (dB)", "MIL-F-9490D at trim"], rows if rows is not None else margin_rows(case))]
    for name in COMPARISON_STUDIES:
        blocks += _study_blocks(out_dir, name)
    return blocks
