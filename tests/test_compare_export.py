"""The user's workflow after a run: read run folders back as the same result type, compare them, export
them in every format and read the exports back."""

from __future__ import annotations

import dataclasses
import json
import math
import re

import numpy as np
import pandas as pd
import pytest

from jsb_npc import load_case, load_run, run_scenario
from jsb_npc.cli import main
from jsb_npc.report.figures import CompareError, compare_figure, compare_runs, default_signals, plt
from jsb_npc.report.style import axis_label
from jsb_npc.runs.export import ExportError, export_run, read_export
from jsb_npc.runs.output import EXPORT_FORMATS
from jsb_npc.runs.output import RunFolderError


@pytest.fixture(scope="module")
def flown():
    """Three short runs in memory: paper q0 = 100, jsbsim, paper q0 = 1."""
    return [run_scenario(load_case("A1.2").with_overrides(overrides + [f"name=A1.2-{i}"]))
            for i, overrides in enumerate((["duration_s=1.5"], ["duration_s=1.5", "plant.model=jsbsim"],
                                           ["duration_s=1.5", "controller.q0=1"]))]


@pytest.fixture(scope="module")
def runs(flown, tmp_path_factory):
    out = tmp_path_factory.mktemp("runs")
    return [load_run(result.save(out, figure=False)) for result in flown]


def test_a_run_read_back_is_the_result_that_was_saved(flown, runs):
    for result, back in zip(flown, runs):
        assert back.columns == result.columns and back.output_names == result.output_names
        assert (back.name, back.plant_model, back.status) == (result.name, result.plant_model, result.status)
        np.testing.assert_allclose(back.data, result.data, rtol=1e-15, atol=0.0)  # degrees and back: one rounding
        assert back.metrics["e_max_deg"] == pytest.approx(result.metrics["e_max_deg"], rel=1e-14)
        assert back.control_limits == result.control_limits and back.scenario == result.scenario
        assert back.to_pandas().equals(back.to_pandas()) and list(back.to_pandas()) == list(result.to_pandas())


@pytest.mark.parametrize("fmt", EXPORT_FORMATS)
@pytest.mark.parametrize("layout", ["wide", "long"])
def test_export_round_trip(runs, tmp_path, fmt, layout):
    run = runs[1]
    history = run.to_pandas()
    path = export_run(run, fmt, tmp_path / f"x.{fmt}", layout)
    frame, meta = read_export(path)
    assert meta["units"]["theta_deg"] == "deg" and meta["units"]["V_fps"] == "ft/s"
    assert meta["scenario"]["plant"]["model"] == "jsbsim" and "numpy" in meta["meta"]["versions"]
    if layout == "wide":
        assert list(frame.columns) == list(history.columns)
        np.testing.assert_array_equal(frame.to_numpy(dtype=float), history.to_numpy(dtype=float))
    else:
        assert list(frame.columns) == ["t_s", "signal", "value", "unit"]
        assert len(frame) == len(history) * (len(history.columns) - 1)
        pivot = frame.pivot(index="t_s", columns="signal", values="value")
        for column in history.columns[1:]:
            np.testing.assert_array_equal(pivot[column].to_numpy(), history[column].to_numpy())
        assert set(frame.loc[frame["signal"] == "p_dps", "unit"]) == {"deg/s"}


def test_export_refuses_to_overwrite_history_and_bad_names(runs):
    with pytest.raises(ExportError, match="own history.csv"):
        export_run(runs[0], "csv", runs[0].source / "history.csv")
    with pytest.raises(ExportError, match="must end in .mat"):
        export_run(runs[0], "mat", runs[0].source / "x.csv")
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


def test_compare_draws_every_run_in_every_panel_with_units(runs):
    signals = ["theta_deg", "beta_err_deg", "rudder_deg", "V_fps"]
    fig = compare_figure(runs, signals)
    axes = [ax for ax in fig.axes if ax.get_visible() and ax.lines]
    assert len(axes) == len(signals)
    for ax, signal in zip(axes, signals):
        assert ax.get_ylabel() == axis_label(signal) and ax.get_ylabel().endswith(("(deg)", "(ft/s)"))
        runs_drawn = [line for line in ax.lines if line.get_color() != "k"]  # black dashed: the command
        assert len(runs_drawn) == len(runs)
        np.testing.assert_array_equal(runs_drawn[2].get_ydata(), runs[2].to_pandas()[signal].to_numpy())
        paper_a, jsbsim, paper_b = runs_drawn  # colour = plant, line style = run
        assert paper_a.get_color() == paper_b.get_color() != jsbsim.get_color()
        assert paper_a.get_linestyle() != paper_b.get_linestyle()
    legend = [t.get_text() for t in fig.legends[0].get_texts()]
    assert legend[:3] == ["A1.2-0 [paper]: q0 = 100", "A1.2-1 [jsbsim]: q0 = 100", "A1.2-2 [paper]: q0 = 1"]
    assert legend[3] == "command"
    plt.close(fig)


@pytest.mark.parametrize("suffix, magic", [(".png", b"\x89PNG"), (".svg", b"<?xml"), (".pdf", b"%PDF")])
def test_compare_writes_the_format_asked_for(runs, tmp_path, suffix, magic):
    path = compare_runs(runs[:2], tmp_path / f"c{suffix}", ["theta_deg"])
    assert path.read_bytes().startswith(magic)


def test_default_signals_cover_outputs_errors_controls_alpha_speed(runs):
    signals = default_signals(runs)
    assert signals[:4] == ["theta_deg", "theta_err_deg", "beta_deg", "beta_err_deg"]  # each output beside its error
    assert {"theta_err_deg", "aileron_deg", "alpha_deg", "V_fps"} <= set(signals)


def test_the_default_comparison_takes_a_run_that_logs_its_surfaces(runs, tmp_path):
    """jsbsim-full's history has aileron_cmd_deg and aileron_pos_deg, no aileron_deg: beside the paper plant's
    run its aileron panel draws the surface (and the command thin), as the history figure does (the default
    comparison refused every jsbsim-full folder)."""
    full = load_run(run_scenario(load_case("A1.2").with_overrides(["duration_s=0.5", "plant.model=jsbsim-full"]))
                    .save(tmp_path, figure=False))
    fig = compare_figure([runs[0], full])
    ax = next(a for a in fig.axes if a.get_ylabel() == axis_label("aileron_deg"))
    history = full.to_pandas()
    drawn = [line.get_ydata() for line in ax.lines]
    assert any(np.array_equal(y, history["aileron_pos_deg"].to_numpy()) for y in drawn)
    assert any(np.array_equal(y, history["aileron_cmd_deg"].to_numpy()) for y in drawn)
    plt.close(fig)


def test_compare_errors_list_what_exists(runs, tmp_path):
    with pytest.raises(CompareError, match="unknown gamma_deg; every run has: V_fps"):
        compare_runs(runs, tmp_path / "c.png", ["theta_deg", "gamma_deg"])
    with pytest.raises(CompareError, match=r"must end in \.png, \.pdf, \.svg"):
        compare_runs(runs, tmp_path / "c.jpg")
    with pytest.raises(RunFolderError, match="run folders in .*A1.2-0-paper"):
        load_run(runs[0].source.parent / "A1.2-9-paper")


def test_a_folder_of_run_folders_lists_its_own_and_a_missing_one_is_said_to_be(runs, tmp_path):
    """`compare results` (a folder of run folders) listed the run folders beside it, not those in it; `compare
    /nonexistent` said "not a run folder (no history.csv ...)" of a path that does not exist."""
    folder = runs[0].source.parent
    with pytest.raises(RunFolderError) as caught:
        load_run(folder)
    assert f"run folders in {str(folder)!r}: " in str(caught.value)
    assert all(run.source.name in str(caught.value) for run in runs)
    with pytest.raises(RunFolderError, match=f"^{re.escape(repr(str(tmp_path / 'nowhere')))} does not exist; "):
        load_run(tmp_path / "nowhere")
    with pytest.raises(RunFolderError, match=r"' does not exist \(nor does '"):
        load_run(tmp_path / "no" / "where")


def test_cli_compare_and_export(runs, tmp_path, capsys):
    assert main(["compare", str(runs[0].source), str(runs[1].source), "--signals", "theta_deg,beta_err_deg",
                 "--out", str(tmp_path / "two.png")]) == 0
    assert (tmp_path / "two.png").is_file() and "compare: 2 runs" in capsys.readouterr().out
    assert main(["compare", str(runs[0].source), str(tmp_path / "missing")]) == 2
    assert capsys.readouterr().err.startswith("jsb-npc: error:")
    assert main(["export", str(runs[0].source), "--format", "json", "--layout", "long",
                 "--out", str(tmp_path / "l.json")]) == 0
    frame, _ = read_export(tmp_path / "l.json")
    assert len(frame) == len(runs[0].data) * (len(runs[0].columns) - 1)


@pytest.mark.slow
def test_run_with_format_writes_the_export(tmp_path):
    assert main(["run", "A1.2", "--out", str(tmp_path), "--set", "duration_s=0.5", "--format", "mat", "--name", "A1.2"]) == 0
    frame, meta = read_export(tmp_path / "A1.2-paper" / "export.mat")
    history = load_run(tmp_path / "A1.2-paper").to_pandas()
    np.testing.assert_array_equal(frame.to_numpy(), history.to_numpy())


def test_a_csv_history_holds_every_exported_value_bit_for_bit(flown, tmp_path):
    """history.csv (pyarrow's writer) holds the shortest decimal that reads back as the same double: read back,
    every exported value equals the run's bit for bit, NaN (a diverged run's empty fields, as pandas writes them),
    infinities, subnormal and huge values included; the header is the plain column names, and whole numbers keep
    their point (the zero beta command, whole degrees), so the columns read back as floats with no dtype given."""
    result = flown[1]
    data = result.data.copy()
    data[1, 1:5] = [np.nan, -1e-300, 5e-324, 1e300]
    data[2, 1:4] = [np.inf, -np.inf, 0.1 + 0.2]
    data[:, result.columns.index("phi")] = np.radians(np.arange(len(data)) % 3)
    result = dataclasses.replace(result, data=data)
    expected = result.to_pandas()
    assert (expected["beta_cmd_deg"] == 0).all() and (expected["phi_deg"] == expected["phi_deg"].round()).all()
    path = result.save(tmp_path, figure=False) / "history.csv"
    lines = path.read_text().splitlines()
    assert lines[0] == ",".join(expected.columns)
    assert lines[2].split(",")[1] == "" and lines[1].split(",")[0] == "0.0"  # NaN an empty field; t = 0 as 0.0
    back = pd.read_csv(path)
    assert list(back.columns) == list(expected.columns) and set(back.dtypes) == {np.dtype(float)}
    assert np.array_equal(back.to_numpy(), expected.to_numpy(), equal_nan=True)


@pytest.mark.parametrize("fmt", ["csv", "parquet"])
def test_a_thinned_history_keeps_the_full_rate_metrics(flown, tmp_path, fmt):
    """history_every=10 keeps rows 0, 10, ..., and the last; metrics.json and a run read back keep the metrics of
    every row (time at a limit, peaks between kept rows), and export/compare read it like any run."""
    result = flown[1]
    folder = result.save(tmp_path, figure=False, history_every=10, history_format=fmt)
    name = "history.csv" if fmt == "csv" else "history.parquet"
    assert sorted(p.name for p in folder.iterdir()) == sorted([name, "meta.json", "metrics.json", "scenario.toml"])
    back = load_run(folder)
    n = result.data.shape[0]
    assert back.data.shape[0] == len(range(0, n, 10)) + ((n - 1) % 10 != 0)
    np.testing.assert_array_equal(back.column("t")[[0, -1]], result.column("t")[[0, -1]])
    assert back.metrics == result.metrics  # from every row, not recomputed from the kept ones
    assert back.metrics["steps"] == n - 1 and back.metrics["e_max_from_1s_deg"] == result.metrics["e_max_from_1s_deg"]
    frame, _ = read_export(export_run(back, "json", tmp_path / "t.json"))
    assert len(frame) == back.data.shape[0]
    with pytest.raises(ExportError, match=f"own {name}"):
        export_run(back, fmt if fmt == "csv" else "parquet", folder / name)


def test_history_options_are_checked(flown, tmp_path):
    with pytest.raises(RunFolderError, match="--history-every 0"):
        flown[0].save(tmp_path, history_every=0)
    with pytest.raises(RunFolderError, match="--history-format 'xlsx'"):
        flown[0].save(tmp_path, history_format="xlsx")
    assert not list(tmp_path.iterdir())


def test_no_negative_zero_at_the_users_edge(flown):
    frame = flown[0].to_pandas()
    values = frame.to_numpy(dtype=float)
    assert not np.any((values == 0) & np.signbit(values))
    assert "-0.0," not in frame.to_csv(index=False)


def _strict(text: str):
    """json.loads refusing NaN and Infinity, as RFC 8259 and every parser outside Python do."""
    def refuse(constant):
        raise ValueError(f"not JSON: {constant}")
    return json.loads(text, parse_constant=refuse)


def test_run_files_and_exports_are_strict_json_and_nan_reads_back_as_nan(tmp_path):
    result = run_scenario(load_case("A1.2").with_overrides(["duration_s=0.4"]))  # too short for e_max from 1 s
    assert all(math.isnan(v) for v in result.metrics["e_max_from_1s_deg"].values())
    folder = result.save(tmp_path, figure=False)
    metrics = _strict((folder / "metrics.json").read_text())
    assert metrics["e_max_from_1s_deg"] == {o: None for o in result.output_names}
    _strict((folder / "meta.json").read_text())
    back = load_run(folder)
    assert all(math.isnan(v) for v in back.metrics["e_max_from_1s_deg"].values())
    assert back.metrics["e_max_deg"] == result.metrics["e_max_deg"]
    data = back.data.copy()
    data[3:, back.columns.index("phi_err")] = np.nan  # a signal with no value from row 3 on
    path = export_run(dataclasses.replace(back, data=data), "json", tmp_path / "x.json")
    doc = _strict(path.read_text())
    assert doc["data"]["phi_err_deg"][3:] == [None] * (len(data) - 3)
    frame, _ = read_export(path)
    assert frame["phi_err_deg"].isna().sum() == len(data) - 3 and frame["phi_err_deg"][:3].notna().all()


def test_compare_says_what_is_wrong_with_no_runs_or_runs_of_other_outputs(runs, tmp_path):
    r1 = run_scenario(load_case("R1").with_overrides(["duration_s=0.3"]))  # alpha, beta, phi
    with pytest.raises(CompareError, match="compare: give one run or more"):
        compare_runs([], tmp_path / "c.png")
    with pytest.raises(CompareError, match=r"the runs track different outputs \(A1.2-0 \[paper\]: theta, beta, phi; "
                                           r"R1 \[paper\]: alpha, beta, phi\); give --signals"):
        compare_runs([runs[0], r1], tmp_path / "c.png")
    assert compare_runs([runs[0], r1], tmp_path / "c.png", ["beta_deg"]).is_file()  # a column both have


def test_a_run_read_from_a_thinned_folder_saves_and_reads_back(tmp_path):
    """Saved again, it wrote history_every = 1 over its every-7th rows, and load_run refused the folder (truncated);
    thinned once more it must equal the run thinned by 14 at once. A folder name must not be a path."""
    result = run_scenario(load_case("A1.2").with_overrides(["duration_s=1"]))
    back = load_run(result.save(tmp_path / "a", history_every=7, figure=False))
    again = load_run(back.save(tmp_path / "b", figure=False))
    assert again.meta["history_every"] == 7 and again.metrics == back.metrics
    np.testing.assert_array_equal(again.data, back.data)
    twice = load_run(back.save(tmp_path / "c", history_every=2, figure=False))
    at_once = load_run(result.save(tmp_path / "d", history_every=14, figure=False))
    np.testing.assert_array_equal(twice.data, at_once.data)
    assert twice.meta["history_every"] == 14 and twice.meta["logged_rows"] == len(result.data)
    for folder in ("../out", "a/b", ".."):
        with pytest.raises(RunFolderError, match="a folder name inside out_dir, not a path"):
            result.save(tmp_path, folder=folder, figure=False)
    (tmp_path / "file").write_text("x")
    with pytest.raises(RunFolderError, match="is a file, not a folder to save the run in"):
        result.save(tmp_path / "file", figure=False)
