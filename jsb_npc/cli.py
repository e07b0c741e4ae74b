"""Command line of jsb-npc: cases, run, reproduce, robustness, compare, export (argument parsing only)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Sequence

from .errors import UserError
from .plants.options import PLANT_MODELS
from .runs.export import FORMATS, LAYOUTS
from .runs.folder import COMPACT_HISTORY_EVERY, HISTORY_FORMATS
from .scenario import PAPER_CASES, Scenario, case_names, load_case

__all__ = ["main", "resolve_scenario"]

_DESCRIPTION = """\
Fly the nonlinear predictive flight controller (Eq. 12 of the paper) against the paper's 7-state aircraft
model and against JSBSim, and report it beside the paper's printed numbers.

Every command writes under --out (default ./results); angles are in degrees at this edge and every
exported column carries its unit. A bad input is a one-line error and exit status 2."""

_EXAMPLES = """\
examples:
  jsb-npc cases                                   list the shipped paper cases
  jsb-npc run A1.2 --plant jsbsim                 one case on JSBSim -> results/A1.2-jsbsim/
  jsb-npc run my.toml --set controller.q0=10      your own scenario file, one key changed
  jsb-npc reproduce                               every case on every plant -> results/report.html
  jsb-npc reproduce --cases A1.2 --plants paper,jsbsim --jobs 2
  jsb-npc robustness --quick                      8-run subset of the speed-robustness grid
  jsb-npc compare results/A1.1-paper results/A1.2-paper --out q0.svg
  jsb-npc export results/A1.2-jsbsim --format mat

jsb-npc COMMAND --help shows the options of one command."""


def resolve_scenario(case_or_file: str, overrides: Sequence[str] = (), plant: str | None = None) -> Scenario:
    """A shipped case by name, or a scenario file, with overrides applied."""
    scenario = load_case(case_or_file)
    assignments = list(overrides) + ([f"plant.model={plant}"] if plant else [])
    return scenario.with_overrides(assignments) if assignments else scenario


def _cmd_cases(args: argparse.Namespace) -> int:
    for name in case_names():
        print(f"{name:7s} {load_case(name).description}")
    return 0


def _cmd_run(args: argparse.Namespace) -> int:
    from .sim.build import run_scenario

    scenario = resolve_scenario(args.case, args.set or (), args.plant)
    if args.format:
        from .runs.export import export_run, require_format

        require_format(args.format)  # fail before the run, not after it
    from .runs.folder import check_history_options

    check_history_options(args.history_every, args.history_format)
    result = run_scenario(scenario)
    where = result.save(args.out, history_every=args.history_every, history_format=args.history_format)
    if args.format:
        from .runs.folder import load_run

        export_run(load_run(where), args.format)
    print(result.summary_line(where))
    return 0 if result.status == "ok" else 1


def _cmd_compare(args: argparse.Namespace) -> int:
    from .report.figures import compare_runs
    from .runs.folder import load_run

    runs = [load_run(d) for d in args.runs]
    signals = [s.strip() for s in args.signals.split(",") if s.strip()] if args.signals else None
    where = compare_runs(runs, args.out, signals)
    print(f"compare: {len(runs)} run{'s' if len(runs) != 1 else ''}; wrote {where}")
    return 0


def _cmd_export(args: argparse.Namespace) -> int:
    from .runs.export import export_run
    from .runs.folder import load_run

    path = export_run(load_run(args.run), args.format, args.out, args.layout)
    print(f"export: wrote {path}")
    return 0


def _cmd_reproduce(args: argparse.Namespace) -> int:
    from .report.reproduce import reproduce

    cases = tuple(c.strip() for c in args.cases.split(",") if c.strip()) if args.cases else PAPER_CASES
    report = reproduce(Path(args.out), plants=tuple(args.plants.split(",")) if args.plants else None, cases=cases,
                       jobs=args.jobs, overrides=args.set or (), history_every=args.history_every,
                       history_format=args.history_format,
                       figure_formats=tuple(args.figure_formats.split(",")) if args.figure_formats else ())
    print(f"report: {report} and {report.with_suffix('.html')}")
    return 0


def _cmd_robustness(args: argparse.Namespace) -> int:
    from .studies.robustness import full_grid, quick_grid, robustness

    robustness(Path(args.out), case=args.case, points=quick_grid() if args.quick else full_grid(),
               extra=args.set or (), jobs=args.jobs)
    return 0


def _history_options(parser: argparse.ArgumentParser, every: int, fmt: str) -> None:
    parser.add_argument("--history-every", type=int, default=every, metavar="N",
                        help=f"keep every N-th row of each run's history file (default {every}"
                             + (": all rows" if every == 1 else "") + "); metrics and figures always use every row")
    parser.add_argument("--history-format", choices=HISTORY_FORMATS, default=fmt,
                        help=f"history file of each run folder: history.csv or history.parquet (needs pyarrow; default {fmt})")


def _parser() -> argparse.ArgumentParser:
    from .studies.grid import full_grid, quick_grid

    parser = argparse.ArgumentParser(prog="jsb-npc", description=_DESCRIPTION, epilog=_EXAMPLES,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    cases = sub.add_parser("cases", help="list the shipped paper cases", description="List the shipped paper cases.")
    cases.set_defaults(func=_cmd_cases)

    run = sub.add_parser("run", help="run one scenario (a shipped case name or a TOML file)",
                         description="Run one scenario and write OUT/<name>-<plant>/: history.csv, metrics.json, "
                                     "scenario.toml (reruns bit for bit), meta.json and history.png.")
    run.add_argument("case", metavar="CASE_OR_FILE",
                     help=f"a shipped case ({', '.join(PAPER_CASES)}) or the path of a scenario TOML file")
    run.add_argument("--plant", choices=PLANT_MODELS, help="override plant.model")
    run.add_argument("--out", default="results", help="output folder (default ./results)")
    run.add_argument("--set", action="append", metavar="KEY=VALUE",
                     help="override a scenario key, value in TOML (repeatable), e.g. controller.q0=10")
    run.add_argument("--format", choices=FORMATS, help="also export the history as RUN_DIR/export.<format> (history.csv is always written)")
    _history_options(run, 1, "csv")
    run.set_defaults(func=_cmd_run)

    cmp_ = sub.add_parser("compare", help="overlay saved runs (no re-simulation)",
                          description="Overlay saved runs in one figure: each output with its command beside its "
                                      "error, then the controls, alpha and airspeed; colour = plant, line style = run, "
                                      "the legend names the scenario keys in which the runs differ.")
    cmp_.add_argument("runs", nargs="+", metavar="RUN_DIR", help="run folders written by run or reproduce")
    cmp_.add_argument("--signals", help="comma-separated history columns, e.g. theta_deg,beta_err_deg")
    cmp_.add_argument("--out", default="compare.png", help="figure file: .png, .pdf or .svg (default compare.png)")
    cmp_.set_defaults(func=_cmd_compare)

    exp = sub.add_parser("export", help="export a saved run: csv, parquet, mat or json, with units and metadata",
                         description="Export a saved run's history with its units, resolved scenario, metrics and "
                                     "package versions.")
    exp.add_argument("run", metavar="RUN_DIR", help="a run folder written by run or reproduce")
    exp.add_argument("--format", choices=FORMATS, default="csv")
    exp.add_argument("--layout", choices=LAYOUTS, default="wide", help="wide (a column per signal) or long (t_s, signal, value, unit)")
    exp.add_argument("--out", help="output file (default: RUN_DIR/export[-long].<format>)")
    exp.set_defaults(func=_cmd_export)

    rep = sub.add_parser("reproduce", help="run every paper case on every plant; write OUT/report.html and report.md",
                         description="Fly every paper case on every plant (with a progress bar: runs done / total and "
                                     "time left) and write OUT/report.html (self-contained, every figure embedded) and "
                                     "OUT/report.md, the figures in OUT/figures/ and one run folder per run. If "
                                     "jsb-npc robustness --out OUT has been run, the report quotes its findings.")
    rep.add_argument("--out", default="results", help="output folder (default ./results)")
    rep.add_argument("--plants", help=f"comma-separated plants to fly (default: all of {', '.join(PLANT_MODELS)})")
    rep.add_argument("--cases", help=f"comma-separated cases (default: {', '.join(PAPER_CASES)})")
    rep.add_argument("--jobs", type=int, help="worker processes (default: 2 or the number of cores)")
    rep.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a scenario key for every run")
    rep.add_argument("--figure-formats", metavar="svg,pdf", help="also write every figure as .svg and/or .pdf beside the PNG")
    _history_options(rep, COMPACT_HISTORY_EVERY, "csv")
    rep.set_defaults(func=_cmd_reproduce)

    rob = sub.add_parser("robustness", help="speed-robustness grid on the full-nonlinear JSBSim aircraft",
                         description=f"Fly the {len(full_grid())}-run grid (initial speed offset x throttle policy x "
                                     "design condition x fixed or scheduled law x actuators) on jsbsim-full and write "
                                     "OUT/robustness/: robustness.html and .md (findings, summary, every run), "
                                     "robustness.csv, the figures and the worst run's folder.")
    rob.add_argument("--out", default="results", help="output folder (default ./results); writes OUT/robustness/")
    rob.add_argument("--case", default="A1.2", help="the maneuver (a shipped case or a TOML file; default A1.2)")
    rob.add_argument("--quick", action="store_true",
                     help=f"a {len(quick_grid())}-run subset instead of the {len(full_grid())}-run grid")
    rob.add_argument("--jobs", type=int, help="worker processes (default: 2 or the number of cores)")
    rob.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a scenario key for every run")
    rob.set_defaults(func=_cmd_robustness)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; user errors print one line and return 2."""
    args = _parser().parse_args(argv)
    try:
        return args.func(args)
    except UserError as exc:
        print(f"jsb-npc: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("jsb-npc: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
