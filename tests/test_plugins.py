"""Users' own laws (entry points `jsb_npc.laws`): the example package under examples/frozen_ndi is found, flown
on every plant through the Python law driver, and a missing or broken one is a one-line error."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from jsb_npc import load_case
from jsb_npc.aircraft.model import CONTROL_NAMES
from jsb_npc.cli import main
from jsb_npc.control import plugins
from jsb_npc.sim.build import run_scenario

EXAMPLE = Path(__file__).parents[1] / "examples" / "frozen_ndi"


@pytest.fixture
def registered(tmp_path, monkeypatch):
    """The example on sys.path with a dist-info of its entry points (what `pip install` writes), plus a broken
    entry point; the registry read afresh."""
    info = tmp_path / "jsb_npc_test_laws-0.1.0.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: jsb-npc-test-laws\nVersion: 0.1.0\n")
    (info / "entry_points.txt").write_text("[jsb_npc.laws]\nfrozen-ndi = jsb_npc_frozen_ndi:FrozenNDI\n"
                                           "broken = jsb_npc_no_such_module:Law\n")
    shutil.copytree(EXAMPLE / "jsb_npc_frozen_ndi", tmp_path / "jsb_npc_frozen_ndi")  # the package alone
    monkeypatch.syspath_prepend(str(tmp_path))
    plugins._entry_points.cache_clear()
    yield
    plugins._entry_points.cache_clear()


def test_a_registered_law_flies_and_starts_as_ndi(registered):
    """D frozen at x0: the first control equals the decoupling law's (Eq. 19 at x0); the law is the user's."""
    assert "frozen-ndi" in plugins.registered_laws()
    own = run_scenario(load_case("A1.2").with_overrides(["controller.law=frozen-ndi", "duration_s=0.2"]))
    ndi = run_scenario(load_case("A1.2").with_overrides(["controller.law=decoupling", "duration_s=0.2"]))
    for control in CONTROL_NAMES:
        assert own.column(control)[0] == pytest.approx(ndi.column(control)[0], rel=1e-9, abs=1e-12)
    assert own.meta["engine"] == "python" and "FrozenNDI" in own.meta["engine_reason"]
    assert not np.array_equal(own.column("elevator"), ndi.column("elevator"))  # D(x) moves; the frozen one not


def test_an_unknown_or_broken_law_is_one_line(registered, capsys, tmp_path):
    assert main(["run", "A1.2", "--set", "controller.law=nosuch", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err == ("jsb-npc: error: controller.law: 'nosuch' is not a law; allowed predictive, decoupling, indi, or "
                   "an installed one: broken, frozen-ndi")
    assert main(["run", "A1.2", "--set", "controller.law=broken", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "'jsb_npc_no_such_module:Law' does not load (ModuleNotFoundError" in err


@pytest.mark.slow
def test_a_law_with_x_s_and_control_gets_margins_and_at_trim_they_are_ndis(registered, capsys, tmp_path, monkeypatch):
    """At trim u = 0, so nu - a(x) = 0 and the frozen D(x_trim)'s linearisation is the decoupling law's: the same
    margins, both by central differences. A law without control(x, command) is refused in one line, before
    anything is flown or written; --law takes an installed law."""
    import pandas as pd

    from jsb_npc.analysis.margins import scenario_margins

    def rows(law):
        result = scenario_margins(load_case("A1.2").with_overrides([f"controller.law={law}"]))
        return pd.DataFrame(result.rows).set_index("loop")

    own, ndi = rows("frozen-ndi"), rows("decoupling")
    assert list(own.index) == list(ndi.index) and len(own) == 10  # 3 inputs, 7 measured states
    columns = ["gain_margin_low_db", "gain_margin_high_db", "phase_margin_deg", "crossover_rad_s", "delay_margin_s",
               "disk_gain_margin_db", "disk_phase_margin_deg"]
    np.testing.assert_allclose(own[columns].to_numpy(float), ndi[columns].to_numpy(float), rtol=1e-6)
    assert main(["margins", "A1.2", "--law", "frozen-ndi", "--out", str(tmp_path / "a")]) == 0
    assert (tmp_path / "a").is_dir()
    capsys.readouterr()
    import jsb_npc_frozen_ndi

    monkeypatch.delattr(jsb_npc_frozen_ndi.FrozenNDI, "control")
    assert main(["margins", "A1.2", "--law", "frozen-ndi", "--out", str(tmp_path / "b")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("jsb-npc: error: margins: controller.law = 'frozen-ndi' is not linearised: a law is where "
                          "it offers x_s") and len(err.splitlines()) == 1
    assert not (tmp_path / "b").exists()


@pytest.mark.slow
def test_the_example_package_installs_and_flies_from_the_command_line(tmp_path):
    """pip install examples/frozen_ndi into this venv, fly it on jsbsim-full from the CLI, uninstall."""
    pip = [sys.executable, "-m", "pip", "-q"]
    source = shutil.copytree(EXAMPLE, tmp_path / "frozen_ndi")  # the build writes beside its sources
    subprocess.run(pip + ["install", str(source)], check=True, capture_output=True)
    try:
        run = subprocess.run([sys.executable, "-m", "jsb_npc", "run", "A1.2", "--plant", "jsbsim-full", "--set",
                              "controller.law=frozen-ndi", "--set", "duration_s=0.5", "--out", str(tmp_path),
                              "--no-figure"], capture_output=True, text=True, cwd=tmp_path)
        assert run.returncode == 0, run.stderr
        meta = json.loads(next(tmp_path.glob("A1.2-jsbsim-full*/meta.json")).read_text())
        assert "FrozenNDI" in meta["engine_reason"]
    finally:
        subprocess.run(pip + ["uninstall", "-y", "jsb-npc-frozen-ndi"], check=True, capture_output=True)


def test_a_law_that_breaks_the_protocol_is_one_line(registered, capsys, tmp_path, monkeypatch):
    """A law whose constructor raises, or whose control() returns two controls, or whose x_s cannot be set: one
    line each naming the law and what failed, exit 2, nothing written."""
    import jsb_npc_frozen_ndi

    Law = jsb_npc_frozen_ndi.FrozenNDI
    monkeypatch.setattr(Law, "control", lambda self, x, command: (np.zeros(2), np.zeros(3)))
    assert main(["margins", "A1.2", "--law", "frozen-ndi", "--out", str(tmp_path / "m")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "'frozen-ndi': setting x_s or calling control(x, command) failed" in err, err
    monkeypatch.setattr(Law, "__init__", lambda self, *args: (_ for _ in ()).throw(RuntimeError("no gains")))
    assert main(["run", "A1.2", "--set", "controller.law=frozen-ndi", "--out", str(tmp_path / "r")]) == 2
    err = capsys.readouterr().err
    assert err == ("jsb-npc: error: controller.law='frozen-ndi': FrozenNDI(output_map, settings, period_s) failed "
                   "(RuntimeError: no gains)\n")
    assert not (tmp_path / "m").exists() and not (tmp_path / "r").exists()
