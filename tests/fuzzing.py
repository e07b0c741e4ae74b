"""Bad-input generation and the promises checked on each input (used by test_fuzz.py and scripts/fuzz.py).

An input is a `jsb-npc` command line: `run` on a shipped case or on a mutated copy of one, with `--set`
assignments drawn from every scenario key and a pool of hostile values; also `export` and `compare` of
damaged run folders. `check(argv_parts)` runs it in-process in a fresh folder and returns the broken
promise, or "" when every promise held:
exit code in {0, 1, 2}; no traceback; exactly one stderr line on exit 2; nothing written outside --out;
an earlier run unchanged by a failing command; every written run folder reads back.
"""

from __future__ import annotations

import contextlib
import io
import os
import tempfile
from pathlib import Path

from hypothesis import strategies as st

KEYS = ["name", "description", "duration_s", "outputs", "plant", "controller",
        "plant.model", "plant.flight_condition", "plant.kinematics", "plant.departure_alpha_deg",
        "plant.departure_beta_deg", "plant.departure_theta_deg", "plant.throttle", "plant.speed_offset_pct",
        "plant.stall", "plant.actuator_limits_deg", "plant.actuator_rates_dps", "controller.flight_condition",
        "controller.law", "controller.h", "controller.q0", "controller.q", "controller.r0", "controller.r",
        "controller.k1", "controller.k0", "controller.k", "controller.limits_deg", "controller.limit_mode",
        "controller.scheduled", "command.lambda_c", "command.schedule", "command.order", "initial.alpha_deg",
        "initial.beta_deg", "initial.phi_deg", "initial.theta_deg", "initial.p_dps", "initial.q_dps", "initial.r_dps",
        "timing.plant_dt_s", "timing.control_dt_s", "timing.max_plant_steps", "timing.max_history_mb",
        "tracking.lost_error_deg", "tracking.from_s", "reference.source", "reference.e_max_deg",
        "reference.figure", "reference.group", "colour", "plant.colour", "controler.q0", "a.b.c", "", "="]

VALUES = ["0", "-1", "1e300", "-1e308", "1" + "0" * 310, "nan", "inf", "-inf", "true", "\"\"", "x" * 300,
          "\"a\\u0000b\"", "\"a\\u0001b\"", "\"a\\rb\"", "\"a\\u007fb\"", "\"a\\nb\"", "07:32:00", "1979-05-27",
          "[" * 1000 + "]" * 1000, "[]", "[1, 2]", "[1e300, 1e300, 1e300]", "[[0, [-1e308, 0, 0]]]",
          "[[0, [20, 0, -60]], [3, [0, 0, 0]]]", "{}", "{elevator = 15.0}", "{flaps = 1}", "{elevator = [5, -5]}",
          "FC1", "FC2", "FC7", "../../somewhere/evil", "/etc/passwd", "paper", "jsbsim", "jsbsim-full", "xplane",
          "0.0015", "0.002", "1e-9", "1e5", "12", "0.3", "2", "60", "100", "-5", "\"[x](javascript:alert(1))\"",
          "trim", "idle", "speed-hold", "exact", "decoupling", "[\"theta\", \"beta\"]", "[\"alpha\", \"beta\", \"phi\"]",
          "'single'", "\"unterminated", "=", "1e200", "0.05"]

_PLANTS = ["paper", "paper", "paper", "jsbsim", "jsbsim-full"]
_CASES = ["A1.2", "A1.4", "R1", "A2.1"]


def assignment() -> st.SearchStrategy[str]:
    """One --set value: key=value, sometimes without '='."""
    pair = st.builds(lambda k, v: f"{k}={v}", st.sampled_from(KEYS), st.sampled_from(VALUES) | st.text(max_size=12))
    return pair | st.sampled_from(["controller.q0", "no-equals-sign"])


def _mutate_case(text: str, edits: list[tuple[int, str]]) -> str:
    """Apply line edits to a case file: replace the value of line i, delete it, or add raw bytes."""
    lines = text.splitlines()
    for index, edit in edits:
        i = index % max(len(lines), 1)
        if edit == "delete":
            lines.pop(i)
        elif edit == "duplicate":
            lines.insert(i, lines[i])
        elif edit.startswith("raw:"):
            lines.insert(i, edit[4:])
        elif "=" in lines[i]:
            lines[i] = lines[i].split("=", 1)[0] + "= " + edit
    return "\n".join(lines) + "\n"


@st.composite
def command_line(draw) -> dict:
    """A recipe for one input: {'kind', 'case', 'plant', 'sets', 'edits', 'damage'}."""
    kind = draw(st.sampled_from(["run", "run", "run", "file", "export", "compare"]))
    return {
        "kind": kind,
        "case": draw(st.sampled_from(_CASES)),
        "plant": draw(st.sampled_from(_PLANTS)),
        "sets": draw(st.lists(assignment(), min_size=1, max_size=3)),
        "edits": draw(st.lists(st.tuples(st.integers(0, 40), st.sampled_from(
            VALUES + ["delete", "duplicate", "raw:[plant", "raw:\xff\xfe", "raw:x = = 1", "raw:[[a]]"])), max_size=3)),
        "damage": draw(st.sampled_from(["none", "empty", "truncate", "ragged", "metrics", "scenario", "meta"])),
        "figure": draw(st.sampled_from([False, False, False, False, True])),
    }


def _snapshot(root: Path) -> dict[str, bytes]:
    return {str(p.relative_to(root)): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()}


def _nominal(out: Path) -> Path:
    """A small earlier run in --out that a failing command must not change."""
    from jsb_npc import load_case, run_scenario

    return run_scenario(load_case("A1.2").with_overrides(["duration_s=0.05"])).save(out, figure=False)


def _damage(folder: Path, how: str) -> None:
    history = folder / "history.csv"
    if how == "empty":
        history.write_text("")
    elif how == "truncate":
        history.write_bytes(history.read_bytes()[:-7])
    elif how == "ragged":
        history.write_text(history.read_text() + "1,2\n")
    elif how in ("metrics", "meta"):
        (folder / f"{how}.json").write_text("{oops")
    elif how == "scenario":
        (folder / "scenario.toml").write_text("[[[")


def build_argv(recipe: dict, root: Path) -> list[str]:
    """The command line of `recipe`, with the files it needs made under `root` (--out is root/out)."""
    out = root / "out"
    sets = [a for s in recipe["sets"] for a in ("--set", s)]
    short = ["--set", "duration_s=0.05"] if not any(s.startswith(("duration_s", "timing")) for s in recipe["sets"]) \
        else []
    if recipe["kind"] in ("run", "file"):
        case = recipe["case"]
        if recipe["kind"] == "file":
            from importlib.resources import files

            text = (files("jsb_npc.scenario") / "cases" / f"{case}.toml").read_text()
            case = str(root / "scenario.toml")
            Path(case).write_text(_mutate_case(text, recipe["edits"]), errors="surrogateescape")
        figure = [] if recipe.get("figure") else ["--no-figure"]
        return ["run", case, "--plant", recipe["plant"], "--out", str(out), *figure, *short, *sets]
    victim = out / "victim"
    victim_run = _nominal(out)
    victim_run.rename(victim)
    _damage(victim, recipe["damage"])
    if recipe["kind"] == "export":
        return ["export", str(victim), "--format", "json", "--out", str(out / "e.json")]
    return ["compare", str(victim), str(out / "A1.2-paper"), "--out", str(out / "c.png")]


def check(recipe: dict) -> str:
    """Run `recipe` in a fresh folder; '' if every promise held, else the broken one (a short class name)."""
    return outcome(recipe)[0]


def outcome(recipe: dict) -> tuple[str, int | None]:
    """(check's verdict, the exit code)."""
    from jsb_npc.cli import main
    from jsb_npc.runs.reading import load_run

    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        out = root / "out"
        out.mkdir()
        cwd = os.getcwd()
        os.chdir(root)
        try:
            try:
                argv = build_argv(recipe, root)
            except (UnicodeEncodeError, UnicodeDecodeError):
                return "", None  # a mutation that cannot be written as a file at all
            nominal = _nominal(out)
            before = _snapshot(nominal)
            outside = sorted(p.name for p in root.iterdir())
            stdout, stderr = io.StringIO(), io.StringIO()
            with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
                try:
                    code = main(argv)
                except SystemExit as exc:
                    code = exc.code if isinstance(exc.code, int) else 2
                except BaseException as exc:  # noqa: BLE001 - an escaped exception is the finding
                    return f"exception {type(exc).__name__}", None
        finally:
            os.chdir(cwd)
        err = stderr.getvalue()
        if code not in (0, 1, 2):
            return f"exit code {code}", code
        if "Traceback" in err:
            return "traceback", code
        if code == 2 and err.count("\n") != 1:
            return "not one error line", code
        if code != 2 and err:
            return "stderr on success", code
        if sorted(p.name for p in root.iterdir()) != outside:
            return "wrote outside --out", code
        if code == 2 and _snapshot(nominal) != before:
            return "changed an earlier run", code
        for folder in out.iterdir():
            if folder.is_dir() and not folder.name.startswith(".") and folder.name != "victim":
                try:
                    load_run(folder)
                except Exception as exc:  # noqa: BLE001
                    return f"unreadable run folder ({type(exc).__name__})", code
        return "", code
