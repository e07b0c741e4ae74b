"""The user's workflow after a run: compare saved runs, export them in every format and read them back."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from jsb_npc import load_case, run_scenario
from jsb_npc.compare import CompareError, compare_runs, default_signals
from jsb_npc.export import FORMATS, ExportError, export_run, read_export
from jsb_npc.saved_run import RunFolderError, load_saved_run


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    out = tmp_path_factory.mktemp("runs")
    folders = []
    for overrides in (["duration_s=1.5"], ["duration_s=1.5", "plant.model=jsbsim"], ["duration_s=1.5", "controller.q0=1"]):
        result = run_scenario(load_case("A1.2").with_overrides(overrides + [f"name=A1.2-{len(folders)}"]))
        folders.append(result.save(out, figure=False))
    return [load_saved_run(f) for f in folders]


def jsb_npc(*args):
    return subprocess.run([sys.executable, "-m", "jsb_npc.cli", *args], capture_output=True, text=True)


@pytest.mark.parametrize("fmt", FORMATS)
@pytest.mark.parametrize("layout", ["wide", "long"])
def test_export_round_trip(runs, tmp_path, fmt, layout):
    run = runs[1]
    path = export_run(run, fmt, tmp_path / f"x.{'parquet' if fmt == 'parquet' else fmt}", layout)
    frame, meta = read_export(path)
    assert meta["units"]["theta_deg"] == "deg" and meta["units"]["V_fps"] == "ft/s"
    assert meta["scenario"]["plant"]["model"] == "jsbsim" and "numpy" in meta["meta"]["versions"]
    if layout == "wide":
        assert list(frame.columns) == list(run.history.columns)
        np.testing.assert_array_equal(frame.to_numpy(dtype=float), run.history.to_numpy(dtype=float))
    else:
        assert list(frame.columns) == ["t_s", "signal", "value", "unit"]
        pivot = frame.pivot(index="t_s", columns="signal", values="value")
        np.testing.assert_array_equal(pivot["theta_err_deg"].to_numpy(), run.history["theta_err_deg"].to_numpy())
        assert set(frame.loc[frame["signal"] == "p_dps", "unit"]) == {"deg/s"}


def test_export_refuses_to_overwrite_history_and_bad_names(runs):
    with pytest.raises(ExportError, match="own history.csv"):
        export_run(runs[0], "csv", runs[0].path / "history.csv")
    with pytest.raises(ExportError, match="must end in .mat"):
        export_run(runs[0], "mat", runs[0].path / "x.csv")
    with pytest.raises(ExportError, match="allowed csv, parquet, mat, json"):
        export_run(runs[0], "xlsx")


def test_parquet_without_pyarrow_is_a_clear_error(runs, monkeypatch):
    import builtins

    real_import = builtins.__import__

    def no_pyarrow(name, *args, **kwargs):
        if name.startswith("pyarrow"):
            raise ImportError(name)
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_pyarrow)
    with pytest.raises(ExportError, match=r"pip install 'jsb-npc\[parquet\]'"):
        export_run(runs[0], "parquet")


@pytest.mark.parametrize("suffix", [".png", ".svg", ".pdf"])
def test_compare_writes_the_figure(runs, tmp_path, suffix):
    path = compare_runs(runs, tmp_path / f"c{suffix}")
    assert path.stat().st_size > 10_000


def test_default_signals_cover_outputs_errors_controls_alpha_speed(runs):
    signals = default_signals(runs)
    assert signals[:3] == ["theta_deg", "beta_deg", "phi_deg"]
    assert {"theta_err_deg", "aileron_deg", "alpha_deg", "V_fps"} <= set(signals)


def test_compare_errors_list_what_exists(runs, tmp_path):
    with pytest.raises(CompareError, match="unknown gamma_deg; every run has: V_fps"):
        compare_runs(runs, tmp_path / "c.png", ["theta_deg", "gamma_deg"])
    with pytest.raises(CompareError, match=r"must end in \.png, \.pdf, \.svg"):
        compare_runs(runs, tmp_path / "c.jpg")
    with pytest.raises(RunFolderError, match="run folders in .*A1.2-0-paper"):
        load_saved_run(runs[0].path.parent / "A1.2-9-paper")


def test_cli_compare_and_export(runs, tmp_path):
    proc = jsb_npc("compare", str(runs[0].path), str(runs[1].path), "--signals", "theta_deg,beta_err_deg",
                   "--out", str(tmp_path / "two.png"))
    assert proc.returncode == 0 and (tmp_path / "two.png").is_file(), proc.stderr
    proc = jsb_npc("compare", str(runs[0].path), str(tmp_path / "missing"))
    assert proc.returncode == 2 and proc.stderr.startswith("jsb-npc: error:") and "Traceback" not in proc.stderr
    proc = jsb_npc("export", str(runs[0].path), "--format", "json", "--layout", "long", "--out", str(tmp_path / "l.json"))
    assert proc.returncode == 0, proc.stderr
    frame, _ = read_export(tmp_path / "l.json")
    assert len(frame) == len(runs[0].history) * (len(runs[0].history.columns) - 1)


def test_run_with_format_writes_the_export(tmp_path):
    proc = jsb_npc("run", "A1.2", "--out", str(tmp_path), "--set", "duration_s=0.5", "--format", "mat")
    assert proc.returncode == 0, proc.stderr
    frame, meta = read_export(tmp_path / "A1.2-paper" / "export.mat")
    history = pd.read_csv(tmp_path / "A1.2-paper" / "history.csv")
    np.testing.assert_array_equal(frame.to_numpy(), history.to_numpy())
