"""What a study reports: the pass rate with its 95 % Wilson and Clopper-Pearson intervals and the reliability it
demonstrates, the pass rate per grid point with its 95 % Wilson interval (the intervals and the reliability only
for a random sample: a study with [random] keys or several samples), the worst runs, the rank correlation of each metric with each random parameter, and the figures (ECDF of e_max per output, e_max against
the most influential parameters, a heat map of the pass rate over the grid), in summary.md and a self-contained
summary.html from one document model."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Callable, Mapping, NamedTuple, Sequence

import numpy as np
import pandas as pd

from ..atomic import write_text_atomic
from ..report.document import Heading, Image, Paragraph, Table, literal, to_html, to_markdown
from ..report.figure_jobs import draw_all
from ..report.numbers import fmt
from ..report.study_figures import plot_ecdf, plot_pareto, plot_pass_heatmap, plot_sensitivity
from .spec import Study
from .tasks import severity as run_severity

__all__ = ["wilson_interval", "clopper_pearson_interval", "demonstrated_reliability", "runs_for_reliability",
           "RELIABILITY_TARGETS", "is_random_sample", "spearman", "pass_rates", "certificate_rates", "sensitivities", "severity", "severities", "severity_bounds", "by_severity", "worst_runs",
           "parameter_text", "metric_values", "pareto_front", "write_summary"]

_Z95 = 1.959963984540054
WORST_SHOWN = 10
#: the reliabilities whose zero-failure demonstration the summary sizes (fractions)
RELIABILITY_TARGETS = (0.99, 0.999)


def wilson_interval(passed: int, n: int, z: float = _Z95) -> tuple[float, float]:
    """The Wilson score interval of a proportion passed/n (95 % by default); (0, 1) for n = 0."""
    if n <= 0:
        return 0.0, 1.0
    p = passed / n
    denominator = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denominator
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denominator
    return (0.0 if passed <= 0 else max(0.0, centre - half)), (1.0 if passed >= n else min(1.0, centre + half))


def clopper_pearson_interval(passed: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """The Clopper-Pearson (exact, two-sided) interval of a proportion passed/n: the beta quantiles
    B((1-C)/2; k, n-k+1) and B((1+C)/2; k+1, n-k), 0 and 1 at the ends; (0, 1) for n = 0. The quantiles are
    scipy.special's inverse regularised incomplete beta function (what scipy.stats.beta.ppf evaluates, without
    scipy.stats' 45 MB of imports in a study's client)."""
    from scipy.special import betaincinv

    if n <= 0:
        return 0.0, 1.0
    tail = (1.0 - confidence) / 2.0
    lo = float(betaincinv(passed, n - passed + 1, tail)) if passed > 0 else 0.0
    hi = float(betaincinv(passed + 1, n - passed, 1.0 - tail)) if passed < n else 1.0
    return lo, hi


def demonstrated_reliability(passed: int, n: int, confidence: float = 0.95) -> float:
    """The reliability (fraction) demonstrated at `confidence` by `passed` of `n` runs: the one-sided
    Clopper-Pearson lower bound B(1-C; k, n-k+1); with zero failures (1-C)^(1/n) (299 runs: 0.99 at 95 %);
    0 for n = 0 or no run passed."""
    from scipy.special import betaincinv

    if n <= 0 or passed <= 0:
        return 0.0
    if passed == n:
        return (1.0 - confidence) ** (1.0 / n)
    return float(betaincinv(passed, n - passed + 1, 1.0 - confidence))


def runs_for_reliability(reliability: float, confidence: float = 0.95) -> int:
    """Runs that must all pass to demonstrate `reliability` (fraction) at `confidence`: the least n with
    R^n <= 1-C, n = ceil(ln(1-C)/ln(R)) (0.99: 299, 0.999: 2,995 at 95 %)."""
    n = math.ceil(math.log(1.0 - confidence) / math.log(reliability))
    return n - 1 if n > 1 and reliability ** (n - 1) <= 1.0 - confidence else n  # a ratio a rounding above a whole n


def is_random_sample(study: Study) -> bool:
    """Whether the study's runs are random trials, so that a confidence interval of their pass rate means something:
    it has [random] keys, or several samples per grid point whose seeds act (turbulence or a sensor's noise: without
    either, the samples of a grid point are one run flown again)."""
    return bool(study.random) or (study.samples > 1 and any(_seed_acts(study.scenario_at(g, 0).to_dict())
                                                            for g in range(study.grid_points)))


def _seed_acts(scenario: dict) -> bool:
    """Whether a run's seed changes it: turbulence, or noise on a sensor."""
    noisy = any(value for entry in (scenario.get("sensors") or {}).values() if isinstance(entry, dict)
                for key, value in entry.items() if key.startswith("noise_"))
    return bool((scenario.get("plant") or {}).get("turbulence")) or noisy


#: why a study that is not a random sample (is_random_sample) has no interval or reliability
NOT_A_SAMPLE = ("the study has no [random] keys and one sample per grid point (or several, with no turbulence or "
                "sensor noise for their seeds to change), so its runs are a sweep of the grid, not a random sample: a "
                "confidence interval of its pass rate or a demonstrated reliability would have no meaning")


def _reliability_blocks(study: Study, passed: int, n: int) -> list:
    """The pass rate with both 95 % intervals, the reliability it demonstrates and the runs that would demonstrate
    RELIABILITY_TARGETS (the zero-failure plan); for a study that is not a random sample, why there are none."""
    if not is_random_sample(study):
        return [Heading(2, "Reliability"), Paragraph(f"None: {NOT_A_SAMPLE}.")]
    needed = ", ".join(f"{fmt(100 * r, 4)} %: {runs_for_reliability(r):,} runs" for r in RELIABILITY_TARGETS)
    plan = (f"Runs that must all pass to demonstrate a reliability at 95 % confidence (n = ln(0.05)/ln(R), rounded up): "
            f"{needed}.")
    if not n:
        return [Heading(2, "Reliability"), Paragraph(f"None: no run is stored yet. {plan}")]
    wilson, exact = wilson_interval(passed, n), clopper_pearson_interval(passed, n)
    failed = n - passed
    shown = demonstrated_reliability(passed, n)
    how = (f"no run failed, so R = 0.05^(1/n) = 0.05^(1/{n})" if not failed else
           f"{failed} of {n} runs failed: the one-sided 95 % Clopper-Pearson lower bound of the pass rate")
    rows = [["pass rate", f"{passed} of {n} ({fmt(100 * passed / n)} %)"],
            ["95 % Wilson interval", f"{fmt(100 * wilson[0])}-{fmt(100 * wilson[1])} %"],
            ["95 % Clopper-Pearson (exact) interval", f"{fmt(100 * exact[0])}-{fmt(100 * exact[1])} %"],
            ["reliability demonstrated at 95 % confidence", f"{fmt(100 * shown, 4)} %"],
            *([f"runs needed for {fmt(100 * r, 4)} % (zero failures)", f"{runs_for_reliability(r):,}"]
              for r in RELIABILITY_TARGETS)]
    return [Heading(2, "Reliability"),
            Paragraph(f"Every stored run counts as a trial that passes or not. Reliability demonstrated at 95 % "
                      f"confidence: {fmt(100 * shown, 4)} % ({how}). {plan}"),
            Table(["statistic", "value"], rows)]


def pass_rates(study: Study, table: pd.DataFrame) -> pd.DataFrame:
    """Per grid point: its axis values, runs, passed, pass rate and its Wilson interval, worst e_max per output."""
    axes = list(study.grid)
    rows = []
    for point, group in table.groupby("grid_point", sort=True):
        n, passed = len(group), int(group["pass"].sum())
        lo, hi = wilson_interval(passed, n)
        row = {"grid_point": int(point), **{a: group[a].iloc[0] for a in axes}, "runs": n, "passed": passed,
               "pass_rate": passed / n, "pass_rate_lo": lo, "pass_rate_hi": hi}
        for o in study.outputs:
            column = f"e_max_{o}_deg"
            row[f"{column}_worst"] = float(group[column].max()) if column in group else math.nan
        rows.append(row)
    return pd.DataFrame(rows)


def _numeric(values: pd.Series, levels: tuple | None) -> pd.Series | None:
    """A parameter as numbers for a rank correlation: numbers as they are, booleans 0/1, a choice by its position
    in the choice list; None when it cannot be ranked."""
    if levels is not None:
        order = {str(v): i for i, v in enumerate(levels)}
        return values.map(lambda v: order.get(str(v), np.nan)).astype(float)
    if values.dtype == bool:
        return values.astype(float)
    numbers = pd.to_numeric(values, errors="coerce")
    return numbers if numbers.notna().any() else None


def spearman(x: pd.Series, y: pd.Series) -> tuple[float, float]:
    """(rho, two-sided p-value) of Spearman's rank correlation over the pairs with neither value missing: Pearson's
    correlation of their average ranks (pandas), p from Student's t with n - 2 degrees of freedom (scipy.special),
    as scipy.stats.spearmanr gives them; (nan, nan) below 2 pairs or for a constant sample, p nan for 2 pairs."""
    from scipy.special import stdtr

    both = pd.DataFrame({"x": np.asarray(x, dtype=float), "y": np.asarray(y, dtype=float)}).dropna()
    n = len(both)
    if n < 2:
        return math.nan, math.nan
    rho = float(both["x"].rank().corr(both["y"].rank()))
    if not math.isfinite(rho):
        return math.nan, math.nan
    if n == 2:  # no degree of freedom left for the test
        return rho, math.nan
    if abs(rho) >= 1.0:
        return rho, 0.0
    t = rho * math.sqrt((n - 2) / ((1.0 - rho) * (1.0 + rho)))
    return rho, float(2.0 * stdtr(n - 2, -abs(t)))


def sensitivities(study: Study, table: pd.DataFrame) -> pd.DataFrame:
    """Spearman rank correlation of each e_max (and e_rms) with each random parameter, over the runs that ended
    ok, ranked by |rho|."""
    ok = table[table["status"] == "ok"]
    rows = []
    metrics = [f"e_max_{o}_deg" for o in study.outputs] + [f"e_rms_{o}_deg" for o in study.outputs]
    for key, (kind, params) in study.random.items():
        if key not in ok:
            continue
        x = _numeric(ok[key], params if kind == "choice" else None)
        if x is None or x.nunique() < 2:
            continue
        for metric in metrics:
            if metric not in ok or ok[metric].nunique() < 2:
                continue
            rho, p = spearman(x, ok[metric])
            if np.isfinite(rho):
                rows.append({"parameter": key, "metric": metric, "rho": float(rho), "p_value": float(p), "runs": len(ok)})
    frame = pd.DataFrame(rows, columns=["parameter", "metric", "rho", "p_value", "runs"])
    return frame.reindex(frame["rho"].abs().sort_values(ascending=False).index).reset_index(drop=True)


def severity(study: Study, row: Mapping[str, Any]) -> float:
    """How bad a run is (tasks.severity): its largest e_max over its [pass] bound (or in deg without one), + 1e6
    unless it ended ok."""
    return run_severity(row, study.outputs, severity_bounds(study))


def severity_bounds(study: Study) -> tuple[float, ...]:
    """The e_max bound per output that severity divides by: the [pass] rule's, else 1 deg."""
    return tuple(study.pass_rule.get("e_max_deg", (1.0,) * len(study.outputs)))


def severities(study: Study, table: pd.DataFrame) -> np.ndarray:
    """`severity` of every row of the table, column-wise (the same numbers: the rows as dicts held a 20,000-run
    table's values about five times over)."""
    bounds = severity_bounds(study)
    ratios = np.column_stack([pd.to_numeric(table[f"e_max_{o}_deg"], errors="coerce").to_numpy(float) / b
                              if f"e_max_{o}_deg" in table else np.full(len(table), math.nan)
                              for o, b in zip(study.outputs, bounds)]) if len(table) else np.zeros((0, 1))
    worst = np.where(np.isfinite(ratios), ratios, -np.inf).max(axis=1, initial=-np.inf)
    worst[~np.isfinite(worst)] = 0.0
    ok = table["status"].eq("ok").fillna(False).to_numpy(bool) if "status" in table else np.zeros(len(table), bool)
    return worst + 1e6 * ~ok  # a missing status is not ok


def by_severity(study: Study, table: pd.DataFrame) -> list[int]:
    """The table's row positions, most severe first, ties by the smaller id: the one ranking of the summary's worst
    runs and of the runs whose folders `--save-runs worst` keeps."""
    scores = severities(study, table).tolist()
    ids = table["id"].tolist() if "id" in table else list(range(len(table)))
    return sorted(range(len(table)), key=lambda i: (-scores[i], ids[i]))


def parameter_text(value) -> str:
    """A varied value as the summary prints it: a number to 4 significant digits (the exact value is in the
    Parquet table and the run's scenario file), anything else as it is."""
    if isinstance(value, float) or (hasattr(value, "dtype") and getattr(value.dtype, "kind", "") == "f"):
        return fmt(float(value), 4)
    return str(value)


def worst_runs(study: Study, table: pd.DataFrame, n: int = WORST_SHOWN) -> pd.DataFrame:
    if table.empty:
        return table
    return table.iloc[by_severity(study, table)[:n]]


def certificate_rates(table: pd.DataFrame) -> tuple[pd.DataFrame, tuple[int, int]]:
    """The pass rate of the runs with the Sec. IV certificate (analysis.certificate) split by gamma0_max < 1 and
    >= 1, each with its 95 % Wilson interval; and (agreeing, runs): how often the verdict gamma0_max < 1 equals
    `pass`. Runs without a certificate are left out."""
    gamma = pd.to_numeric(table.get("certificate_gamma0_max", pd.Series(dtype=float)), errors="coerce")
    known = table[gamma.notna()] if len(gamma) else table.iloc[0:0]
    rows = []
    certified = gamma[gamma.notna()] < 1.0
    for label, members in (("gamma0_max < 1", certified), ("gamma0_max >= 1", ~certified)):
        runs, passed = int(members.sum()), int(known["pass"][members].sum()) if len(known) else 0
        lo, hi = wilson_interval(passed, runs)
        rows.append({"certificate": label, "runs": runs, "passed": passed,
                     "pass_rate": passed / runs if runs else math.nan, "pass_rate_lo": lo, "pass_rate_hi": hi})
    agreeing = int((certified == known["pass"].astype(bool)).sum()) if len(known) else 0
    return pd.DataFrame(rows), (agreeing, len(known))


def _certificate_blocks(table: pd.DataFrame, intervals: bool) -> list:
    """The certificate against the outcome, where the runs carry it; with 95 % Wilson intervals if `intervals`."""
    rates, (agreeing, runs) = certificate_rates(table)
    if not runs:
        return []
    lo, hi = wilson_interval(agreeing, runs)
    interval = f", 95 % Wilson interval {fmt(100 * lo)}-{fmt(100 * hi)} %" if intervals else ""
    return [Heading(2, "Robustness certificate against the outcome"),
            Paragraph("The paper's Sec. IV condition gamma_0 = max ||Delta D (D*)^-1|| < 1 along each run "
                      f"(`analysis.certificate`), against the pass rule. The verdict 'gamma0_max < 1' equals the pass "
                      f"in {agreeing} of {runs} runs ({fmt(100 * agreeing / runs)} %{interval}). The condition is "
                      "sufficient, not necessary: a run with gamma0_max >= 1 may still pass."),
            Table(["certificate", "runs", "passed", "pass rate (%)", *(["95 % interval (%)"] if intervals else [])],
                  [[r["certificate"], str(r["runs"]), str(r["passed"]), fmt(100 * r["pass_rate"]),
                    *([f"{fmt(100 * r['pass_rate_lo'])}-{fmt(100 * r['pass_rate_hi'])}"] if intervals else [])]
                   for _, r in rates.iterrows()])]


def metric_values(study: Study, table: pd.DataFrame, metric: str) -> pd.Series:
    """A metric per run: a column of the table, or for e_max_deg, e_max_from_1s_deg, e_rms_deg the largest over the
    outputs (NaN where a run has none)."""
    if metric in ("e_max_deg", "e_max_from_1s_deg", "e_rms_deg"):
        columns = [f"{metric[:-4]}_{o}_deg" for o in study.outputs]
        return table[columns].apply(pd.to_numeric, errors="coerce").max(axis=1, skipna=False)
    return pd.to_numeric(table[metric], errors="coerce") if metric in table else pd.Series(math.nan, index=table.index)


def pareto_front(x: np.ndarray, y: np.ndarray, ok: np.ndarray) -> np.ndarray:
    """True for the runs that ended ok (`ok`) with finite (x, y) that no other such run dominates (both minimised: as
    small or smaller in both and smaller in one)."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    candidate = np.asarray(ok, dtype=bool) & np.isfinite(x) & np.isfinite(y)
    front = candidate.copy()
    for i in np.flatnonzero(candidate):
        others = candidate & (x <= x[i]) & (y <= y[i]) & ((x < x[i]) | (y < y[i]))
        front[i] = not others.any()
    return front


class _Figure(NamedTuple):
    """A figure's place among a summary's blocks: its image, kept where the job (draw_all's) drew it."""

    job: int
    image: Image


def _pareto_blocks(study: Study, table: pd.DataFrame, figures: Path,
                   figure: Callable[[Callable, Image], _Figure]) -> list:
    """The trade of the study's `pareto` pair: a figure (every run, its front joined) and a table by x."""
    x_name, y_name = study.pareto
    x, y = metric_values(study, table, x_name), metric_values(study, table, y_name)
    ok = (table["status"] == "ok").to_numpy()
    front = pareto_front(x.to_numpy(), y.to_numpy(), ok)
    labels = [", ".join(f"{a.rsplit('.', 1)[-1]} = {parameter_text(r[a])}" for a in study.grid) or f"sample {r['sample']}"
              for _, r in table.iterrows()]
    blocks = [Heading(2, f"Trade-off: {y_name} against {x_name}"),
              Paragraph(f"Both minimised. The Pareto front is the runs that ended ok which no other such run beats in "
                        f"both ({int(front.sum())} of {len(table)}); " +
                        ("the other runs are dominated or did not end ok." if len(table) > front.sum() else
                         "every run is on it: each trades one metric for the other.")),
              Table(["run", literal(x_name), literal(y_name), "status", "on the front"],
                    [[literal(labels[i]), fmt(x.iloc[i]), fmt(y.iloc[i]), str(table["status"].iloc[i]),
                      "yes" if front[i] else ""] for i in np.argsort(x.to_numpy(), kind="stable")])]
    blocks.append(figure(lambda: plot_pareto(x.to_numpy(), y.to_numpy(), ok, front, labels, x_name, y_name,
                                             figures / "pareto.png"),
                         Image("figures/pareto.png", f"{y_name} against {x_name}: the front joined, x: did not end ok")))
    return blocks


def _why_no_ecdf(table: pd.DataFrame, outputs) -> str:
    """Why the figures cannot be drawn ("" when they can): no run stored, or no run with a finite e_max (every run
    ended `error`, say), with the first reason a run gave."""
    if table.empty:
        return "no run is stored yet"
    columns = [f"e_max_{o}_deg" for o in outputs if f"e_max_{o}_deg" in table]
    if columns and np.isfinite(table[columns].apply(pd.to_numeric, errors="coerce").to_numpy(float)).any():
        return ""
    statuses = ", ".join(f"{count} {status}" for status, count in table["status"].value_counts().items())
    details = table["detail"].dropna().astype(str) if "detail" in table else pd.Series(dtype=str)
    details = details[details != ""]
    reason = f"; the first reason given: {literal(details.iloc[0][:200])}" if len(details) else ""
    return f"none of the {len(table)} stored runs has a tracking error to plot ({statuses}){reason}"


def _parameters(study: Study) -> list[str]:
    return list(study.grid) + list(study.random)


def write_summary(study: Study, table: pd.DataFrame, study_dir: Path, wall_s: float, workers: int,
                  flown: int, extra: Sequence = ()) -> dict[str, Path]:
    """summary.md, summary.html and figures/ of the study in `study_dir` (`table`: its Monte Carlo rows; `extra`:
    blocks after the worst runs, the worst-case search's section; `wall_s`: the study's seconds before its summary,
    which cannot count its own); returns their paths."""
    figures = study_dir / "figures"
    figures.mkdir(parents=True, exist_ok=True)
    paths = {"markdown": study_dir / "summary.md", "html": study_dir / "summary.html"}
    outputs = study.outputs
    n = len(table)
    passed = int(table["pass"].sum()) if n else 0
    lo, hi = wilson_interval(passed, n)
    sampled = is_random_sample(study)
    rule = "; ".join(f"{k} <= " + ", ".join(f"{fmt(b)} ({o})" for o, b in zip(outputs, v)) for k, v in study.pass_rule.items())
    jobs: list[Callable[[], object]] = []  # the figures, drawn at once at the end (draw_all)

    def figure(draw: Callable[[], object], image: Image) -> _Figure:
        jobs.append(draw)
        return _Figure(len(jobs) - 1, image)

    blocks: list = [
        Heading(1, f"Study {study.name}"),
        *([Paragraph(literal(study.description))] if study.description else []),
        Paragraph(f"Base scenario {literal(study.base.name)} on plant {study.base.plant.model}; {study.grid_points} grid "
                  f"point{'s' if study.grid_points != 1 else ''} x {study.samples} sample{'s' if study.samples != 1 else ''} "
                  f"= {len(study)} runs, seed {study.seed}; {n} stored, {flown} flown now in {wall_s:.1f} s (before this summary)"
                  + (f" on {workers} worker{'s' if workers != 1 else ''}" if flown else "") + ". A run passes when it ended ok"
                  + (f" and {literal(rule)}" if rule else "") + f". Passed: {passed} of {n} ({fmt(100 * passed / n if n else math.nan)} %"
                  + (f", 95 % Wilson interval {fmt(100 * lo)}-{fmt(100 * hi)} %" if sampled else "") + ")."),
    ]
    blocks += _reliability_blocks(study, passed, n)
    if study.grid and not n:
        blocks += [Heading(2, "Pass rate per grid point"), Paragraph("None: no run is stored yet.")]
    elif study.grid:
        rates = pass_rates(study, table)
        blocks += [Heading(2, "Pass rate per grid point"),
                   Table([literal(a) for a in study.grid] + ["runs", "passed", "pass rate (%)",
                                                              *(["95 % interval (%)"] if sampled else []),
                                                              *(f"worst e_max {o} (deg)" for o in outputs)],
                         [[literal(str(r[a])) for a in study.grid] + [str(int(r["runs"])), str(int(r["passed"])),
                          fmt(100 * r["pass_rate"]),
                          *([f"{fmt(100 * r['pass_rate_lo'])}-{fmt(100 * r['pass_rate_hi'])}"] if sampled else []),
                          *(fmt(r[f"e_max_{o}_deg_worst"]) for o in outputs)] for _, r in rates.iterrows()])]
        blocks.append(figure(lambda: plot_pass_heatmap(rates, list(study.grid), figures / "pass_rate.png"),
                             Image("figures/pass_rate.png", "Pass rate over the grid (other axes pooled)")))
    worst = worst_runs(study, table)
    parameters = _parameters(study)
    blocks += [Heading(2, "Worst runs"),
               Paragraph("Ranked by the largest e_max over its pass bound; runs that did not end ok first. `jsb-npc run "
                         "--study DIR --id ID` flies a run again, bit for bit (`--print-scenario`: its scenario file)."),
               Table(["id", *(literal(p) for p in parameters), "status", *(f"e_max {o} (deg)" for o in outputs)],
                     [[f"`{r['id']}`", *(literal(parameter_text(r.get(p, ""))) for p in parameters), str(r["status"]),
                       *(fmt(r.get(f"e_max_{o}_deg", math.nan)) for o in outputs)] for _, r in worst.iterrows()])]
    blocks += list(extra)
    blocks += _certificate_blocks(table, sampled)
    if study.pareto and n:
        blocks += _pareto_blocks(study, table, figures, figure)
    sens = sensitivities(study, table) if study.random else pd.DataFrame()
    if sens.empty:  # say why the section is not there
        ok = int((table["status"] == "ok").sum()) if n else 0
        why = ("the study has no [random] keys" if not study.random else
               f"{ok} of {n} runs ended ok, too few with differing values for a rank correlation (they use the runs "
               "that ended ok only)")
        blocks += [Heading(2, "Sensitivity to the random parameters"), Paragraph(f"None: {why}.")]
    else:
        blocks += [Heading(2, "Sensitivity to the random parameters"),
                   Paragraph("Spearman rank correlation over the runs that ended ok (a choice ranked by its position in "
                             "the list), largest |rho| first."),
                   Table(["parameter", "metric", "rho", "p-value", "runs"],
                         [[literal(r["parameter"]), literal(r["metric"]), fmt(r["rho"], 2), fmt(r["p_value"], 2), str(r["runs"])]
                          for _, r in sens.head(30).iterrows()])]
    missing = _why_no_ecdf(table, outputs)
    if missing:
        blocks += [Heading(2, "Figures"), Paragraph(f"None: {missing}.")]
    else:
        blocks += [Heading(2, "Figures"),
                   figure(lambda: plot_ecdf(table, outputs, figures / "ecdf_e_max.png", study.pass_rule.get("e_max_deg")),
                          Image("figures/ecdf_e_max.png", "Distribution (ECDF) of e_max per output"))]
        top = [p for p in dict.fromkeys(sens["parameter"])][:2] if not sens.empty else []
        if top:
            blocks.append(figure(lambda: plot_sensitivity(table, outputs, top, figures / "e_max_vs_parameters.png"),
                                 Image("figures/e_max_vs_parameters.png", "e_max against the most influential parameters")))
    drawn = draw_all(jobs)
    blocks = [b.image if isinstance(b, _Figure) else b for b in blocks if not isinstance(b, _Figure) or drawn[b.job]]
    write_text_atomic(paths["markdown"], to_markdown(blocks))
    write_text_atomic(paths["html"], to_html(blocks, study_dir, f"Study {study.name}"))
    return paths
