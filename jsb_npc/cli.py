"""Command line of jsb-npc: cases, run, margins, identify, reproduce, robustness, study, compare, export (argument
parsing only)."""

from __future__ import annotations

import argparse
import math
import gc
import os
import signal
import sys
import warnings
from pathlib import Path
from typing import Sequence

from .command_process import command_process
from .errors import Terminated, UserError
from .plants.options import PLANT_MODELS
from .runs.output import (CREATED, COMPACT_HISTORY_EVERY, EXPORT_FORMATS, EXPORT_LAYOUTS, HISTORY_FORMATS,
                          remove_created_if_empty)
from .scenario import REPRODUCED_CASES, Scenario, case_names, load_case

__all__ = ["main", "resolve_scenario"]

_DESCRIPTION = """\
Fly the nonlinear predictive flight controller (Eq. 12 of the paper) against the paper's 7-state aircraft
model and against JSBSim, and report it beside the paper's printed numbers.

Every command writes under --out (default ./results); angles are in degrees at this edge and every
exported column carries its unit. A bad input is a one-line error and exit status 2; a run that did not end
ok exits 1."""

_EXAMPLES = """\
examples:
  jsb-npc cases                                   list the shipped paper cases
  jsb-npc run A1.2 --plant jsbsim                 one case on JSBSim -> results/A1.2-jsbsim/
  jsb-npc run my.toml --set controller.q0=10      your own scenario file, one key changed
  jsb-npc margins A1.2 --law decoupling --at 2    margins at trim and t = 2 s -> results/A1.2-paper-<hash>-margins/
  jsb-npc reproduce                               every case on every plant -> results/report.html
  jsb-npc reproduce --cases A1.2 --plants paper,jsbsim --jobs 2
  jsb-npc robustness --quick                      a subset of 8 runs of the speed-robustness grid
  jsb-npc study my-study.toml --workers 2         your own grid x Monte Carlo study, on Dask
  jsb-npc compare results/A1.1-paper results/A1.2-paper --out q0.svg
  jsb-npc export results/A1.2-jsbsim --format mat
  jsb-npc identify f16 --mach 0.6 --altitude-ft 15000 --case F16.1    F16.1's design model from JSBSim's F-16

jsb-npc COMMAND --help shows the options of one command."""


class _Parser(argparse.ArgumentParser):
    """argparse with its errors on one line (exit 2), like every other bad input."""

    def error(self, message: str):
        self._refuse(self.prog.removeprefix("jsb-npc").strip(), message)  # the subcommand's name; none for jsb-npc's

    def parse_args(self, args=None, namespace=None):
        """argparse's, with an unknown argument refused naming its command and that command's --help (argparse's
        own "unrecognized arguments" named neither)."""
        parsed, unknown = self.parse_known_args(args, namespace)
        if unknown:
            command = parsed.command  # required: parse_known_args refuses a command line without one
            self._refuse(command, f"unrecognized arguments: {' '.join(unknown)[:200]}; 'jsb-npc {command} --help' "
                                  "lists its options")
        return parsed

    def _refuse(self, command: str, message: str):
        self.exit(2, f"jsb-npc: error: {command + ': ' if command else ''}{message}\n")


def resolve_scenario(case_or_file: str | Scenario, overrides: Sequence[str] = (), plant: str | None = None) -> Scenario:
    """A shipped case by name, a scenario file, or an already loaded Scenario, on `plant` (--plant) and then with
    the overrides (--set) applied, so that a key only that plant takes can be set (--plant jsbsim-full --set
    plant.speed_offset_pct=-10); --plant wins over a --set plant.model."""
    scenario = case_or_file if isinstance(case_or_file, Scenario) else load_case(case_or_file)
    if plant and plant != scenario.plant.model:
        scenario = scenario.for_plant(plant)
    scenario = scenario.with_overrides(list(overrides)) if overrides else scenario
    return scenario.for_plant(plant) if plant and plant != scenario.plant.model else scenario


def _folder_base(base: Scenario, plant: str | None) -> dict | None:
    """What a run's folder is named against (`run_folder_name`): the shipped case of the scenario's name (its
    default; a variant's own scenario.toml is still that variant), else the file as loaded, on `plant`."""
    return None if base.name in case_names() else resolve_scenario(base, (), plant).to_dict()


def _cmd_cases(args: argparse.Namespace) -> int:
    for name in case_names():
        print(f"{name:7s} {load_case(name).description}")
    return 0


def _cmd_run(args: argparse.Namespace) -> int:
    from contextlib import nullcontext

    from .runs.output import check_output_dir, check_run_folder, folder_lock, run_directory_name, run_folder_name
    from .scenario.schema import check_name

    named = None  # (the scenario, its base) where the folder's name depends on what the folder holds

    if args.study is not None or args.id is not None or args.print_scenario:
        scenario = _study_run(args)
        if args.print_scenario:
            from .toml_io import dumps_toml

            print(dumps_toml(scenario.to_dict(), header=f"Run {args.id} of the study in {args.study}: jsb-npc run "
                                                        "on this file flies it again, bit for bit"), end="")
            return 0
        folder = f"{check_name('--name', args.name) if args.name is not None else args.id}-{scenario.plant.model}"
    else:
        if args.case is None:
            raise UserError("run: give CASE_OR_FILE, or --study DIR --id ID")
        base = load_case(args.case)
        scenario = resolve_scenario(base, args.set or (), args.plant)
        if args.name is not None:  # the user's name: that folder, replaced
            folder = f"{check_name('--name', args.name)}-{scenario.plant.model}"
        else:
            named = (scenario.to_dict(), _folder_base(base, args.plant))
            folder = run_folder_name(args.out, *named)
    if args.format:
        from .runs.export import export_run, require_format

        require_format(args.format)  # fail before the run, not after it
    from .runs.output import check_history_options

    check_history_options(args.history_every, args.history_format)
    check_output_dir(args.out)
    check_run_folder(Path(args.out) / folder)
    from .runs.folder import save_run
    from .sim.build import run_scenario

    result = run_scenario(scenario)
    plain = named is not None and folder == run_directory_name(scenario.name, scenario.plant.model)
    with folder_lock(args.out) if plain else nullcontext():
        if plain:  # named again: another command may have written another scenario there while this one flew
            folder = run_folder_name(args.out, *named)
        where = save_run(result, args.out, folder=folder, figure=not args.no_figure,
                         history_every=args.history_every, history_format=args.history_format)
    if args.format:
        from .runs.reading import load_run

        export_run(load_run(where), args.format)
    print(result.summary_line(where))
    return 0 if result.status == "ok" else 1


def _study_run(args: argparse.Namespace):
    """The scenario of `run --study DIR --id ID` (one line for a missing --study or --id, a CASE or --set beside
    them, a folder that is not a study, an id the study does not have)."""
    from .studies.store import study_scenario

    if args.study is None or args.id is None:
        raise UserError("run: --study DIR and --id ID go together (and --print-scenario needs both)")
    if args.case is not None or args.set or args.plant:
        raise UserError("run --study: the study's run is flown as planned; give no CASE_OR_FILE, --set or --plant")
    return study_scenario(args.study, args.id)


def _cmd_margins(args: argparse.Namespace) -> int:
    from .analysis.margins import scenario_margins
    from .report.margins import summary_line, write_margins
    from .runs.output import check_output_dir, check_run_folder, run_folder_name

    overrides = list(args.set or ()) + ([f'controller.law="{args.law}"'] if args.law else [])
    base = load_case(args.case)
    scenario = resolve_scenario(base, overrides, args.plant)
    check_output_dir(args.out)
    # beside the runs' folders and named as they are: another law, plant or setting never replaces these margins
    folder = run_folder_name(args.out, scenario.to_dict(), _folder_base(base, args.plant), suffix="-margins")
    check_run_folder(Path(args.out) / folder, "--out")
    result = scenario_margins(scenario, (None, *(args.at or ())))
    print(summary_line(result, write_margins(result, scenario, Path(args.out) / folder)))
    return 0


def _at_option(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a time in seconds") from None
    if not math.isfinite(value) or value < 0.0:
        raise argparse.ArgumentTypeError(f"{text!r}: a time in seconds, 0 or more")
    return value


def _law_option(text: str) -> str:
    from .control.plugins import unknown_law

    unknown = unknown_law(text)
    if unknown:
        raise argparse.ArgumentTypeError(unknown)
    return text


def _cmd_compare(args: argparse.Namespace) -> int:
    from .report.figures import compare_runs
    from .runs.output import check_output_dir
    from .runs.reading import load_run

    check_output_dir(Path(args.out).parent, "--out's folder")
    runs = [load_run(d) for d in args.runs]
    signals = [s.strip() for s in args.signals.split(",") if s.strip()] if args.signals else None
    where = compare_runs(runs, args.out, signals)
    print(f"compare: {len(runs)} run{'s' if len(runs) != 1 else ''}; wrote {where}")
    return 0


def _cmd_export(args: argparse.Namespace) -> int:
    from .runs.export import export_run
    from .runs.output import check_output_dir
    from .runs.reading import load_run

    if args.out:
        check_output_dir(Path(args.out).parent, "--out's folder")
    path = export_run(load_run(args.run), args.format, args.out, args.layout)
    print(f"export: wrote {path}")
    return 0


def _control_option(text: str):
    """NAME=PROPERTY[:SCALE[:MIN:MAX]] -> (name, ControlChannel)."""
    from .plants.aircraft_files import ControlChannel

    name, _, spec = text.partition("=")
    parts = spec.split(":")
    try:
        numbers = [float(v) for v in parts[1:]]
    except ValueError:
        numbers = None
    if not spec or numbers is None or len(parts) not in (1, 2, 4):
        raise UserError(f"--control {text[:100]!r}: expected NAME=PROPERTY[:SCALE[:MIN:MAX]], e.g. "
                        "aileron=fcs/aileron-pos-rad:-1:-0.375:0.375")
    scale = numbers[0] if numbers else 1.0
    low, high = (numbers[1], numbers[2]) if len(numbers) == 3 else (float("-inf"), float("inf"))
    return name.strip(), ControlChannel(parts[0].strip(), scale, low, high)


def _setting_option(text: str) -> tuple[str, float]:
    """PROPERTY=NUMBER, the number finite and within the scenario's +-1e9 (as [plant.settings] takes them)."""
    from .scenario.fields import MAX_MAGNITUDE

    name, _, value = text.partition("=")
    try:
        number = float(value)
    except ValueError:
        number = math.nan
    if not name.strip() or not (math.isfinite(number) and abs(number) <= MAX_MAGNITUDE):
        raise UserError(f"--setting {text[:100]!r}: expected PROPERTY=NUMBER with a finite number within "
                        f"+-{MAX_MAGNITUDE:g}, e.g. fcs/fbw-override=1")
    return name.strip(), number


def _cmd_identify(args: argparse.Namespace) -> int:
    from .identify.aircraft import condition_name, identify_aircraft
    from .plants.aircraft_files import resolve_aircraft
    from .runs.output import check_output_dir

    if args.out:  # its folder proven writable before the probes, not after them
        if Path(args.out).is_dir():
            raise UserError(f"--out {str(args.out)[:200]!r} is a folder; give the flight-condition file's name, e.g. "
                            "f16.toml")
        check_output_dir(Path(args.out).parent, "--out's folder")
    controls = dict(_control_option(c) for c in args.control or ())
    settings = dict(_setting_option(s) for s in args.setting or ())
    if args.case:  # the control map and settings of a scenario's [plant] (a jsbsim-aircraft case)
        plant = load_case(args.case).plant
        controls = {**plant.control_channels(), **controls}
        settings = {**plant.settings, **settings}
    identified = identify_aircraft(args.aircraft, args.mach, args.altitude_ft, aircraft_path=args.aircraft_path,
                                   controls=controls, settings=settings, name=args.name)
    model = resolve_aircraft(args.aircraft, args.aircraft_path)[0]
    out = Path(args.out) if args.out else Path(f"{condition_name(model, args.mach, args.altitude_ft)}.toml")
    identified.write(out)
    fits = identified.fits
    worst = max(fits.values(), key=lambda f: abs(f.nonlinearity))
    t = identified.trim
    print(f"identify: {model} at Mach {args.mach:g}, {args.altitude_ft:g} ft: trim alpha {t.alpha_rad * 57.29577951308232:.3f} deg"
          + (f", throttle {t.throttle:.3f}" if t.throttle is not None else "")
          + f"; {len(fits) + 3} derivatives from {identified.probes} probes; largest nonlinearity {worst.name} "
          f"{100 * worst.nonlinearity:.2g} %; wrote {out}")
    return 0


def _names(option: str, text: str | None) -> tuple[str, ...] | None:
    """The comma-separated names given to `option` (None where it was not given); UserError if they are none."""
    if text is None:
        return None
    names = tuple(n.strip() for n in text.split(",") if n.strip())
    if not names:
        raise UserError(f"{option} {text!r}: give one name or more, separated by commas")
    return names


def _cmd_reproduce(args: argparse.Namespace) -> int:
    from .report.reproduce import reproduce
    from .runs.output import check_output_dir

    cases, plants = _names("--cases", args.cases), _names("--plants", args.plants)
    figure_formats = _names("--figure-formats", args.figure_formats) or ()
    check_output_dir(args.out)
    report = reproduce(Path(args.out), plants=plants, cases=cases or REPRODUCED_CASES, jobs=args.jobs,
                       overrides=args.set or (), history_every=args.history_every,
                       history_format=args.history_format, figure_formats=figure_formats)
    print(f"report: {report} and {report.with_suffix('.html')}")
    return 0


def _cmd_robustness(args: argparse.Namespace) -> int:
    from .runs.output import check_output_dir
    from .studies.robustness import robustness

    check_output_dir(args.out)
    robustness(Path(args.out), case=args.case, quick=args.quick,
               extra=args.set or (), jobs=args.jobs)
    return 0


def _cmd_study(args: argparse.Namespace) -> int:
    from .runs.output import check_output_dir
    from .studies.engine import check_scheduler, check_workers, run_study
    from .studies.spec import load_study_file

    check_workers(args.workers)
    check_scheduler(args.scheduler)
    if args.workers is not None and args.scheduler is not None:
        raise UserError("--workers and --scheduler: give one (the cluster at --scheduler has its own workers)")
    import pyarrow as pa

    # this command's Arrow buffers from malloc, whose free pages the engine hands back before the summary (Arrow's
    # default mimalloc pool kept about 30 MB more of a 20,000-run study's client at its peak, measured)
    pa.set_memory_pool(pa.system_memory_pool())

    def planning(runs: int) -> None:
        if runs >= 100_000:  # some 10 s a million: say what takes the time
            print(f"study: planning {runs:,} runs (their ids and draws) before anything flies", flush=True)

    # every run planned, each grid point validated, before anything is written
    study = load_study_file(args.study, planning)
    check_output_dir(args.out)
    missing = run_study(study, Path(args.out), workers=args.workers, scheduler=args.scheduler, save_runs=args.save_runs).missing
    return 0 if missing == 0 else 1


def _history_options(parser: argparse.ArgumentParser, every: int, fmt: str) -> None:
    parser.add_argument("--history-every", type=int, default=every, metavar="N",
                        help=f"keep every N-th row of each run's history file (default {every}"
                             + (": all rows" if every == 1 else "") + "); metrics and figures always use every row")
    parser.add_argument("--history-format", choices=HISTORY_FORMATS, default=fmt,
                        help=f"history file of each run folder: history.csv or history.parquet (default {fmt})")


def _parser() -> argparse.ArgumentParser:
    from .studies.grid import grid_size

    parser = _Parser(prog="jsb-npc", description=_DESCRIPTION, epilog=_EXAMPLES,
                     formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    cases = sub.add_parser("cases", help="list the shipped cases", description="List the shipped cases.")
    cases.set_defaults(func=_cmd_cases)

    run = sub.add_parser("run", help="run one scenario (a shipped case name or a TOML file)",
                         description="Run one scenario and write OUT/<name>-<plant>/ (OUT/<name>-<plant>-<hash>/ when --set "
                                     "changed more than the plant, or that folder holds another scenario): history.csv, metrics.json, scenario.toml (reruns bit for bit), "
                                     "meta.json and history.png. Exit 0 when the run ended ok, 1 otherwise, 2 for bad input.")
    run.add_argument("case", metavar="CASE_OR_FILE", nargs="?",
                     help=f"a shipped case ({', '.join(REPRODUCED_CASES)}) or the path of a scenario TOML file")
    run.add_argument("--study", metavar="DIR", help="a study's folder (OUT/<study>/): fly its run --id, bit for bit "
                                                    "as the study flew it, into OUT/<id>-<plant>/")
    run.add_argument("--id", metavar="ID", help="the run's id (the id column of the study's tables)")
    run.add_argument("--print-scenario", action="store_true",
                     help="with --study and --id: print the run's resolved scenario (a scenario TOML file) and fly "
                          "nothing")
    run.add_argument("--plant", choices=PLANT_MODELS, help="override plant.model")
    run.add_argument("--out", default="results", help="output folder (default ./results)")
    run.add_argument("--name", help="the run folder's name: OUT/NAME-MODEL/ (default: the scenario's name, with a short "
                                    "hash of the resolved scenario for a variant)")
    run.add_argument("--set", action="append", metavar="KEY=VALUE",
                     help="override a scenario key, value in TOML (repeatable), e.g. controller.q0=10")
    run.add_argument("--no-figure", action="store_true", help="skip history.png (faster batches of runs)")
    run.add_argument("--format", choices=EXPORT_FORMATS, help="also export the history as RUN_DIR/export.<format>")
    _history_options(run, 1, "csv")
    run.set_defaults(func=_cmd_run)

    from .control.rules import LAWS

    mar = sub.add_parser("margins", help="loop-at-a-time stability margins (python-control) at trim and along a run",
                         description="Linearise the closed loop (the law, its integral states, the controller's hold "
                                     "as a delay of half its period, and the plant; JSBSim plants by finite differences "
                                     "of one plant step) at the trim and at frozen points T of the case's run, break it "
                                     "at each actuator input and each sensor output in turn (the other loops closed) "
                                     "and write OUT/<name>-<plant>-margins/ (-<hash>-margins/ for another law or "
                                     "setting than the case's, as a run folder): margins.csv (gain margins down and up "
                                     "in dB, inf where none, phase margin, crossover, delay margin, disk margins), "
                                     "margins.md, a self-contained margins.html, Nichols and Bode figures with the "
                                     "MIL-F-9490D 6 dB / 45 deg requirement and scenario.toml. Exit 0 once written.")
    mar.add_argument("case", metavar="CASE_OR_FILE",
                     help=f"a shipped case ({', '.join(REPRODUCED_CASES)}) or the path of a scenario TOML file")
    mar.add_argument("--plant", choices=PLANT_MODELS, help="override plant.model")
    mar.add_argument("--law", type=_law_option, help=f"override controller.law: {', '.join(LAWS)} or an installed "
                     "law that offers x_s and control(x, command)")
    mar.add_argument("--at", nargs="+", action="extend", type=_at_option, metavar="T",
                     help="also at these times (s) of the case's run, the command frozen there (repeatable)")
    mar.add_argument("--set", action="append", metavar="KEY=VALUE",
                     help="override a scenario key, value in TOML (repeatable), e.g. controller.q0=10")
    mar.add_argument("--out", default="results", help="output folder (default ./results); writes OUT/<name>-<plant>[-<hash>]-margins/")
    mar.set_defaults(func=_cmd_margins)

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
    exp.add_argument("--format", choices=EXPORT_FORMATS, default="csv", help="the file's format (default csv)")
    exp.add_argument("--layout", choices=EXPORT_LAYOUTS, default="wide", help="wide (a column per signal) or long (t_s, signal, value, unit)")
    exp.add_argument("--out", help="output file (default: RUN_DIR/export[-long].<format>)")
    exp.set_defaults(func=_cmd_export)

    rep = sub.add_parser("reproduce", help="run every paper case on every plant; write OUT/report.html and report.md",
                         description="Fly every shipped case on every plant (on a terminal a progress bar: runs done / total "
                                     "and time left) and "
                                     "write OUT/report.html (self-contained, every figure embedded) and OUT/report.md, "
                                     "the figures in OUT/figures/ and one run folder per run. If jsb-npc robustness "
                                     "--out OUT has been run, the report quotes its findings. Exit 0 once the report is "
                                     "written, whatever the runs' statuses.")
    rep.add_argument("--out", default="results", help="output folder (default ./results)")
    rep.add_argument("--plants", help=f"comma-separated plants to fly (default: all of {', '.join(PLANT_MODELS)})")
    rep.add_argument("--cases", help=f"comma-separated cases (default: {', '.join(REPRODUCED_CASES)})")
    rep.add_argument("--jobs", type=int, help="worker processes (default: 2 or the number of cores)")
    rep.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a scenario key for every run")
    rep.add_argument("--figure-formats", metavar="svg,pdf", help="also write every figure as .svg and/or .pdf beside the PNG "
                     "(png: always written)")
    _history_options(rep, COMPACT_HISTORY_EVERY, "csv")
    rep.set_defaults(func=_cmd_reproduce)

    ide = sub.add_parser("identify", help="identify the paper's 7-state model from a JSBSim aircraft; write a flight-condition file",
                         description="Trim a JSBSim aircraft in level flight at MACH and ALTITUDE_FT, probe it with "
                                     "zero-length steps and write the paper's 7-state model there (its derivatives, "
                                     "trim and control map) as a flight-condition file for --plant jsbsim-aircraft "
                                     "and controller.flight_condition. Give --case to take the control map and "
                                     "settings of the scenario that will fly it (F16.1 maps the aileron with scale "
                                     "-1), or --control for each control.")
    ide.add_argument("aircraft", metavar="AIRCRAFT", help="a JSBSim aircraft name (e.g. f16) or the path of an aircraft folder")
    ide.add_argument("--mach", type=float, required=True, help="the flight condition's Mach number")
    ide.add_argument("--altitude-ft", type=float, required=True, help="the flight condition's altitude (ft)")
    ide.add_argument("--aircraft-path", help="a folder holding aircraft folders NAME/NAME.xml, searched first")
    ide.add_argument("--out", help="flight-condition file to write (default ./<aircraft>-M<mach>-<altitude>ft.toml)")
    ide.add_argument("--name", help="the condition's name (default <aircraft>-M<mach>-<altitude>ft)")
    ide.add_argument("--control", action="append", metavar="NAME=PROPERTY[:SCALE[:MIN:MAX]]",
                     help="map the law's aileron, rudder or elevator to a property (repeatable; default: the "
                          "aircraft's surface positions fcs/<c>-pos-rad, scale 1)")
    ide.add_argument("--setting", action="append", metavar="PROPERTY=VALUE", help="set a property before the trim (repeatable)")
    ide.add_argument("--case", help="take the control map and settings from this scenario's [plant] (e.g. F16.1)")
    ide.set_defaults(func=_cmd_identify)

    rob = sub.add_parser("robustness", help="speed-robustness grid on the full-nonlinear JSBSim aircraft",
                         description=f"Fly the {grid_size()}-run grid (initial speed offset x throttle policy x "
                                     "design condition x fixed or scheduled law x actuators) on jsbsim-full and write "
                                     "OUT/robustness/: robustness.html and .md (findings, summary, every run), "
                                     "robustness.csv, the figures and the worst run's folder. It is the shipped study "
                                     "robustness.toml on the study engine (Dask): the runs stream to OUT/robustness-runs/ "
                                     "and a rerun resumes; --quick writes OUT/robustness-quick/ instead. Exit 0 once "
                                     "written.")
    rob.add_argument("--out", default="results", help="output folder (default ./results); writes OUT/robustness/")
    rob.add_argument("--case", default="A1.2", help="the maneuver (a shipped case or a TOML file; default A1.2)")
    rob.add_argument("--quick", action="store_true",
                     help=f"a subset of {grid_size(quick=True)} runs instead of the grid of {grid_size()}, into "
                          "OUT/robustness-quick/")
    rob.add_argument("--jobs", type=int, help="worker processes of the local Dask cluster (default: the number of cores)")
    rob.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a scenario key for every run")
    rob.set_defaults(func=_cmd_robustness)

    stu = sub.add_parser("study", help="grid x Monte Carlo over any scenario key, on Dask; OUT/<study>/summary.html",
                         description="Fly a study file (a base scenario, a [grid] of any scenario keys, [random] "
                                     "distributions per key, samples per grid point, a [pass] rule, optionally a [search] "
                                     "for the worst case by differential evolution) on a Dask cluster: "
                                     "by default a local one of process workers on 127.0.0.1, or --scheduler ADDRESS. "
                                     "Results stream to OUT/<study>/runs/*.parquet as batches finish; a rerun skips the "
                                     "runs already there. Writes summary.md and a self-contained summary.html (pass rate "
                                     "with 95 % Wilson and Clopper-Pearson intervals, the reliability it demonstrates, worst runs, rank "
                                     "correlations, figures) and the study's "
                                     "plan, one row per run, in runs-plan.parquet (jsb-npc run --study OUT/<study> --id ID flies a run again). Exit 0 once every run is stored, 1 if some were "
                                     "lost (rerun to resume), 2 for bad input.")
    stu.add_argument("study", metavar="STUDY.toml", help="the study file, or a shipped study by name (example: 40 runs of "
                                                         "A1.2 on jsbsim under derivative errors and turbulence; laws; "
                                                         "laws-full; alpha-limit; worst-case; robustness)")
    stu.add_argument("--out", default="results", help="output folder (default ./results); writes OUT/<study>/")
    stu.add_argument("--workers", type=int, help="local worker processes (default: the number of cores)")
    stu.add_argument("--scheduler", metavar="ADDRESS", help="run on an existing Dask cluster, e.g. tcp://10.0.0.5:8786")
    stu.add_argument("--save-runs", choices=("none", "worst", "all"), default="none",
                     help="keep run folders: none (default), the 5 worst (kept by the workers that flew them), or all")
    stu.set_defaults(func=_cmd_study)
    return parser


def _one_line(text: str) -> str:
    return " ".join(str(text).split())[:2000]


#: the commands that fly runs (their engine is checked first)
_FLYING = (_cmd_run, _cmd_margins, _cmd_reproduce, _cmd_identify, _cmd_robustness, _cmd_study)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point. Exit 0: done (a run ended `ok`; reproduce and robustness wrote their report); 1: a run ended
    otherwise (diverged, controller_failed, tracking_lost; its history is written); 2: bad input, one line on
    stderr, nothing written; 128 + the signal: stopped by Ctrl-C, SIGTERM or SIGHUP."""
    with command_process():  # its streams, signals and matplotlib, put back after
        args = _parser().parse_args(argv)
        CREATED.clear()  # the folders this command creates
        return _run_command(args)


def _run_command(args: argparse.Namespace) -> int:
    """main's body: the command, its exit status and its one-line errors."""
    try:
        if args.func in _FLYING:
            from .sim.engines import engine_setting

            engine_setting()  # a bad JSB_NPC_ENGINE is one line before anything is written
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # numerical and font warnings: the outcome is in the status
            import numpy as np

            with np.errstate(all="ignore"):
                code = args.func(args)
        sys.stdout.flush()  # a closed pipe shows here, inside the handler, not at interpreter exit
        return code
    except UserError as exc:
        print(f"jsb-npc: error: {_one_line(exc)}", file=sys.stderr)
        remove_created_if_empty()  # nothing left behind by a command that wrote nothing
        return 2
    except BrokenPipeError:  # the reader went away (`jsb-npc cases | head -1`): stop quietly
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 0
    except OSError as exc:  # a file that cannot be written or read: name it
        where = f"{str(exc.filename)[:200]}: " if exc.filename else ""
        print(f"jsb-npc: error: {where}{_one_line(exc.strerror or exc)}", file=sys.stderr)
        remove_created_if_empty()
        return 2
    except KeyboardInterrupt as exc:
        number = exc.number if isinstance(exc, Terminated) else signal.SIGINT
        print(f"jsb-npc: {'terminated' if isinstance(exc, Terminated) else 'interrupted'}", file=sys.stderr)
        remove_created_if_empty()  # a folder made for a run stopped before it wrote anything
        return 128 + number


def console() -> None:
    """The `jsb-npc` command: `main()`, then the exit. The objects left at the end (numba's and matplotlib's,
    about 200,000) are frozen first, so that the interpreter's last garbage collections skip them: they took
    0.3-0.8 s of every command's wall time. Nothing is lost: files are closed and atexit handlers still run."""
    code = main()
    gc.freeze()
    sys.exit(code)


if __name__ == "__main__":
    console()
