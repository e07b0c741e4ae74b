"""Every figure kind, rendered and checked the way a reader would look at it: a unit on every axis, Greek
symbols, no legend over the data, commands drawn over their outputs, colour = plant, a scale of its own for
a plant whose errors dwarf the others', shared axes where columns are compared, vector output."""

from __future__ import annotations

import copy
import dataclasses
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from jsb_npc import load_case, run_scenario
from jsb_npc.report import kept_figures
from jsb_npc.report.figures import compare_figure, plot_errors, plot_history, signal_grid
from jsb_npc.report.study_figures import SERIES_STYLES, plot_speed_grid, plot_worst_case
from jsb_npc.report.style import MAX_TICK_CHARS, PLANT_COLORS, axis_label, needs_own_scale, plt, save_figure
from jsb_npc.studies.robustness import _actuator_text

_UNIT = re.compile(r"\((deg|deg/s|ft/s|lbf/ft\$\^2\$|g|s)\)$")


@pytest.fixture(scope="module")
def runs():
    """A1.2 for 1.5 s on the paper model and on JSBSim, A1.1 (q0 = 1) on the paper model, and a copy of the
    paper run posing as jsbsim-full with errors 1,000 times larger (what the real one does past t = 4 s)."""
    a12 = run_scenario(load_case("A1.2").with_overrides(["duration_s=1.5"]))
    jsb = run_scenario(load_case("A1.2").with_overrides(["duration_s=1.5", "plant.model=jsbsim"]))
    a11 = run_scenario(load_case("A1.1").with_overrides(["duration_s=1.5"]))
    data = a12.data.copy()
    for o in a12.output_names:
        data[:, a12.columns.index(f"{o}_err")] *= 1000.0
    full = dataclasses.replace(a12, data=data, plant_model="jsbsim-full",
                               control_limits=((-0.44, 0.44), (-0.52, 0.52), (-0.44, 0.26)))
    return {"paper": a12, "jsbsim": jsb, "a11": a11, "full": full}


def _drawn(fig):
    fig.canvas.draw()
    return fig.canvas.get_renderer()


def _data_axes(fig):
    return [ax for ax in fig.axes if ax.get_visible() and ax.lines]


def _check_labels_clear(fig, renderer, axes):
    """The axis labels (placed at fixed distances, not measured) overlap no tick label, offset text or panel."""
    panels = [ax.get_window_extent(renderer) for ax in axes]
    for ax in axes:
        for label, ticks in ((ax.yaxis.label, ax.get_yticklabels()), (ax.xaxis.label, ax.get_xticklabels())):
            if not label.get_text():
                continue
            box = label.get_window_extent(renderer)
            for tick in [t for t in ticks if t.get_visible() and t.get_text()] + [ax.yaxis.offsetText]:
                if tick.get_text():
                    assert not box.overlaps(tick.get_window_extent(renderer)), f"{label.get_text()} over {tick.get_text()}"
            assert not any(box.overlaps(panel) for panel in panels), f"{label.get_text()} over a panel"
            assert 0 <= box.x0 and box.x1 <= fig.bbox.x1 and 0 <= box.y0, f"{label.get_text()} outside the figure"


def _check_reader_rules(fig):
    """Every data axes has a label with a unit in parentheses, clear of the tick labels and the other panels; the
    lowest carry the time axis; no legend box meets a data line or a data area; every run line has its plant's
    colour or is a command / limit."""
    renderer = _drawn(fig)
    axes = _data_axes(fig)
    assert axes
    _check_labels_clear(fig, renderer, axes)
    for ax in axes:
        assert _UNIT.search(ax.get_ylabel()), ax.get_ylabel()
    assert any(ax.get_xlabel() == "time $t$ (s)" for ax in axes)
    legends = list(fig.legends) + [ax.get_legend() for ax in fig.axes if ax.get_legend()]
    assert legends
    for legend in legends:
        box = legend.get_window_extent(renderer)
        for ax in axes:
            assert not box.overlaps(ax.get_window_extent(renderer)), "legend inside a data area"
            for line in ax.lines:
                assert not box.overlaps(line.get_window_extent(renderer)), f"legend over {line}"


def test_axis_labels_have_symbols_and_units():
    assert axis_label("theta_deg") == r"$\theta$ (deg)"
    assert axis_label("beta_err_deg") == r"$e_{\beta}$ (deg)"
    assert axis_label("phi_cmd_deg") == r"$\phi_c$ (deg)"
    assert axis_label("p_dps") == "roll rate $p$ (deg/s)"
    assert axis_label("elevator_deg") == r"elevator $\delta_e$ (deg)"
    assert axis_label("qbar_psf") == r"dynamic pressure $\bar{q}$ (lbf/ft$^2$)"
    assert axis_label("nz_g") == "load factor $n_z$ (g)"


@pytest.mark.slow
def test_history_figure_one_output_per_row_beside_its_error_with_its_command(runs):
    fig = plot_history([runs["paper"]], title="A1.2")
    _check_reader_rules(fig)
    labels = [ax.get_ylabel() for ax in fig.axes]
    assert labels[:3] == [r"$\theta$ (deg)", r"$e_{\theta}$ (deg)", r"elevator $\delta_e$ (deg)"]
    assert labels.count(r"$\alpha$ (deg)") == 1  # alpha once, not twice
    history = runs["paper"].to_pandas()
    for ax, output in zip(fig.axes[0:9:3], runs["paper"].output_names):
        commands = [line for line in ax.lines if line.get_color() == "k"]
        assert len(commands) == 1 and ax.get_ylabel().startswith(axis_label(f"{output}_deg")[:-6])
        np.testing.assert_allclose(commands[0].get_ydata(), history[f"{output}_cmd_deg"].to_numpy()[::1])
    run_lines = [line for ax in fig.axes for line in ax.lines if line.get_color() != "k"]
    assert {line.get_color() for line in run_lines} == {PLANT_COLORS["paper"]}  # colour = plant, not signal
    plt.close(fig)


@pytest.mark.slow
def test_a_plant_with_errors_1000_times_larger_gets_its_own_scale(runs):
    assert needs_own_scale({"paper": 0.02, "jsbsim": 0.03, "jsbsim-full": 20.0})
    assert not needs_own_scale({"paper": 40.0, "jsbsim-full": 50.0}) and not needs_own_scale({"jsbsim-full": 5.0})
    fig = plot_history([runs["paper"], runs["jsbsim"], runs["full"]], title="A1.2")
    _check_reader_rules(fig)
    error_axes = [ax for ax in fig.axes if ax.get_ylabel() == r"$e_{\theta}$ (deg)"]
    assert len(error_axes) == 2  # side by side: paper + jsbsim, and jsbsim-full on its own scale
    small, large = (max(abs(v) for v in ax.get_ylim()) for ax in error_axes)
    assert large > 100 * small
    assert {line.get_color() for line in error_axes[1].lines} == {PLANT_COLORS["jsbsim-full"]}
    assert sum(ax.get_ylabel() == r"$\theta$ (deg)" for ax in fig.axes) == 1  # theta itself shares one scale
    limits = [line for ax in fig.axes if ax.get_ylabel() == r"elevator $\delta_e$ (deg)" for line in ax.lines
              if line.get_label().startswith("control limit")]
    assert limits, "the law's elevator limits are drawn"
    plt.close(fig)


@pytest.mark.slow
def test_error_figure_columns_per_scale(runs):
    fig = plot_errors([runs["paper"], runs["jsbsim"], runs["full"]], None, title="A1.2")
    _check_reader_rules(fig)
    assert len(_data_axes(fig)) == 6 and fig.axes[1].get_title(loc="right") == "jsbsim-full (own scale)"
    plt.close(fig)


@pytest.mark.slow
def test_a_kept_figure_draws_the_same_image_as_a_new_one(runs, tmp_path, monkeypatch):
    """A saved figure is drawn into the one kept from the figure before it (reproduce: one per layout and worker),
    whatever that one showed: other runs, other panels split for a plant's own scale, other outputs (R1's alpha),
    signals without a finite value.
    Every image must equal the one a new figure gives, byte for byte."""
    r1 = run_scenario(load_case("R1").with_overrides(["duration_s=1.5"]))
    data = runs["a11"].data.copy()
    data[:, runs["a11"].columns.index("V_fps")] = data[:, runs["a11"].columns.index("phi_err")] = np.nan
    no_data = dataclasses.replace(runs["a11"], data=data)  # panels with no finite value: matplotlib keeps the view
    sets = {"three plants, split": [runs["paper"], runs["jsbsim"], runs["full"]], "two runs": [runs["a11"], runs["paper"]],
            "R1": [r1], "split errors only": [runs["paper"], runs["full"]], "NaN signals": [no_data]}

    def image(name: str, kind: str) -> bytes:
        path = tmp_path / f"{kind}.png"
        (plot_history if kind == "history" else plot_errors)(sets[name], path, title=name)
        return path.read_bytes()

    fresh = {}
    for name in sets:  # each set drawn into new figures (the two kinds never share one)
        kept_figures.clear()
        for kind in ("history", "errors"):
            fresh[name, kind] = image(name, kind)
    assert len(set(fresh.values())) == len(sets) * 2  # the sets do draw different images
    # the last set's figures are kept: each set is drawn into the one before it, the first into the last's, which
    # goes from unsplit to split panels, split to unsplit (and back), alpha to theta and NaN to finite
    taken = []
    take = kept_figures.take
    monkeypatch.setattr(kept_figures, "take", lambda key: taken.append(take(key)) or taken[-1])
    reused = {name_kind: image(*name_kind) for name_kind in fresh}
    # every draw but one had a kept figure to draw into: the first set's errors have two columns, the last's one
    assert sum(t is not None for t in taken) == len(taken) - 1
    assert [img == fresh[name_kind] for name_kind, img in reused.items()] == [True] * len(reused)
    with plt.rc_context({"xtick.major.size": 9.0, "ytick.major.width": 2.0}):  # a figure kept under other settings
        plot_history(sets["R1"], tmp_path / "other.png", title="R1")  # is not drawn into
        kept_figures.clear()
        plot_history(sets["R1"], tmp_path / "new.png", title="R1")
    assert (tmp_path / "other.png").read_bytes() == (tmp_path / "new.png").read_bytes() != fresh["R1", "history"]
    kept_figures.clear()


def test_a_grid_column_without_signals_is_left_empty(runs):
    fig = signal_grid([runs["paper"]], [["theta_deg", None], ["beta_deg", None]])
    _check_reader_rules(fig)
    assert [ax.get_ylabel() for ax in fig.axes] == [r"$\theta$ (deg)", r"$\beta$ (deg)"]


@pytest.mark.parametrize(("low", "high", "offset"), [(-12.5, -12.4, "−12"), (-9990.0, -9980.0, "−9900"),
                                                     (-123.4, -123.3, "−123"), (0.5, 0.5001, "×10⁻⁴ +0.5"),
                                                     (0.0, 0.003, "×10⁻³"), (0.0, 3e5, "×10⁵")])
def test_tick_labels_stay_short_with_their_offset_written_plainly(runs, low, high, offset):
    """A narrow range away from zero (labels like −12.525) moves its common part into the offset text, so that
    no label is longer than the gutter beside the fixed axis label allows; the offset reads as a reader writes
    it."""
    data = runs["paper"].data.copy()
    data[:, runs["paper"].columns.index("V_fps")] = np.linspace(low, high, len(data))
    fig = signal_grid([dataclasses.replace(runs["paper"], data=data)], [["V_fps"]], width=6.5)
    renderer = _drawn(fig)
    ax = fig.axes[0]
    shown = [t.get_text() for t in ax.get_yticklabels() if t.get_visible() and t.get_text()
             and ax.get_ylim()[0] <= t.get_position()[1] <= ax.get_ylim()[1]]
    assert shown and max(map(len, shown)) <= MAX_TICK_CHARS, shown
    assert ax.yaxis.offsetText.get_text() == offset
    _check_labels_clear(fig, renderer, [ax])


@pytest.mark.slow
def test_compare_pairs_output_and_error_and_names_what_differs(runs):
    fig = compare_figure([runs["a11"], runs["paper"]])
    _check_reader_rules(fig)
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert labels[:2] == ["A1.1 [paper]: q0 = 1", "A1.2 [paper]: q0 = 100"] and "command" in labels
    theta, error = fig.axes[0], fig.axes[1]
    assert theta.get_ylabel() == r"$\theta$ (deg)" and error.get_ylabel() == r"$e_{\theta}$ (deg)"
    (x0, y0), (x1, y1) = theta.get_position().p0, error.get_position().p0
    assert y0 == pytest.approx(y1) and x0 < x1  # the error beside its output, in the same row
    lines = [line for line in theta.lines if line.get_color() != "k"]
    assert lines[0].get_color() == lines[1].get_color() and lines[0].get_linestyle() != lines[1].get_linestyle()
    plt.close(fig)


def _set(run, **settings):
    """`run` with its scenario's settings changed, keys with '__' for '.' (controller__law='indi')."""
    scenario = copy.deepcopy(dict(run.scenario))
    for key, value in settings.items():
        *tables, name = key.split("__")
        table = scenario
        for part in tables:
            table = table.setdefault(part, {})
        table[name] = value
    return dataclasses.replace(run, scenario=scenario)


def _legend_texts(runs, signals=("theta_deg",)):
    fig = compare_figure(runs, list(signals))
    texts = [t.get_text() for t in fig.legends[0].get_texts()][:len(runs)]
    plt.close(fig)
    return texts


def test_compare_names_a_setting_in_full_where_its_last_part_is_ambiguous(runs):
    """The controller's flight condition differs and the plant's does not: the legend must not read as the plant's
    (both sections have a flight_condition); a key whose last part no other key has is shortened."""
    base = runs["paper"]
    texts = _legend_texts([_set(base, controller__flight_condition="FC2", controller__law="predictive"),
                           _set(base, controller__flight_condition="FC1", controller__law="indi")])
    assert texts == ["A1.2 [paper]: controller.flight_condition = FC2, law = predictive",
                     "A1.2 [paper]: controller.flight_condition = FC1, law = indi"]


def test_compare_tells_apart_runs_whose_long_values_differ_late(runs):
    """Schedules alike in their first 30 characters show where they differ; two long texts alike in what a legend
    shows of them fall back to the runs' folders: no two runs get the same legend text."""
    base = runs["paper"]
    schedules = [[[0.0, [40.0, 0.0, 80.0]], [t, [0.0, 0.0, 0.0]]] for t in (3.0, 4.0)]
    texts = _legend_texts([_set(base, command__schedule=s) for s in schedules])
    assert texts[0] != texts[1] and texts[0].endswith("schedule[1][0] = 3") and texts[1].endswith("schedule[1][0] = 4")
    folders = [Path("results") / f"{name}-paper" for name in ("s3", "s4")]
    long_texts = [_set(base, plant__note="a text much longer than a legend shows, ending in " + end) for end in "ab"]
    texts = _legend_texts([dataclasses.replace(r, source=f) for r, f in zip(long_texts, folders)])
    assert len(set(texts)) == 2 and "s3-paper" in texts[0] and "s4-paper" in texts[1]
    # one run with a long schedule, one without: the first shows where its schedule starts, not nothing
    from jsb_npc.report.figures import _differences

    mine, other = _differences("schedule", [schedules[0] + [[6.0, [10.0, 0.0, 20.0]]], "unset"])
    assert mine.startswith("schedule[0][0] = 0, ") and other == "schedule = unset"


def test_a_one_column_legend_fits_its_figure_and_shows_the_settings_that_are_set(runs):
    """Five runs on one signal, their labels longer than the figure is wide, one run of the INDI law (whose
    sub-keys the others leave unset): every legend entry lies within the figure and begins with its run's name,
    and the settings shown are those every run sets, not the INDI sub-keys."""
    base = runs["paper"]
    settings = [dict(controller__q=[q] * 3, controller__flight_condition=fc, plant__flight_condition=plant_fc,
                     controller__law="predictive") for q, fc, plant_fc in
                ((1.0, "FC2", "FC2"), (100.0, "FC2", "FC2"), (100.0, "FC2", "FC1"), (100.0, "FC1", "FC1"))]
    settings.append(dict(settings[1], controller__law="indi", controller__indi={"filter_hz": 0.0, "synchronised": True}))
    five = [dataclasses.replace(_set(base, **s), name=f"A1.{i}") for i, s in enumerate(settings)]
    fig = compare_figure(five, ["theta_err_deg"])
    _check_reader_rules(fig)
    renderer = fig.canvas.get_renderer()
    texts = fig.legends[0].get_texts()[:len(five)]
    for text, run in zip(texts, five):
        box = text.get_window_extent(renderer)
        assert 0 <= box.x0 and box.x1 <= fig.bbox.x1, text.get_text()
        assert text.get_text().startswith(f"{run.label}: ") and "law = " in text.get_text()
        assert "unset" not in text.get_text() and "filter_hz" not in text.get_text()
    plt.close(fig)


def test_no_two_runs_of_a_plant_look_alike_in_compare(runs):
    """Nine runs of one plant (more than the four line styles) and one of another: the runs of the plant, drawn
    in its colour, differ each in dash pattern or markers, in the panel and in the legend."""
    nine = [dataclasses.replace(runs["paper"], name=f"A1.2-{i}") for i in range(9)]
    fig = compare_figure(nine + [runs["jsbsim"]], ["theta_deg"])
    ax = _data_axes(fig)[0]
    samples = fig.legends[0].legend_handles[:len(nine)]
    for lines in ([line for line in ax.lines if line.get_color() == PLANT_COLORS["paper"]], samples):
        assert len({(line._unscaled_dash_pattern, line.get_marker()) for line in lines}) == len(nine)
    plt.close(fig)


@pytest.mark.slow
def test_speed_grid_shares_y_per_row_and_keeps_coinciding_lines_visible(tmp_path):
    rows = [dict(speed_offset_pct=s, throttle=t, design_fc=fc, variant=v, actuators="unlimited", status="ok",
                 e_max_theta_deg=e, e_max_beta_deg=e / 2, e_max_phi_deg=e * 2)
            for s in (-20.0, 0.0) for t in ("trim", "idle") for fc in ("FC2", "FC1") for v in ("fixed", "scheduled")
            for e in [(2.0 if v == "fixed" else 0.1) * (1.5 if t == "idle" else 1.0) * (1.3 if s < 0 else 1.0)]]
    table = pd.DataFrame(rows)
    plot_speed_grid(table, ("theta", "beta", "phi"), ("trim", "idle"), tmp_path / "g.png", "test", formats=("svg",))
    assert (tmp_path / "g.png").is_file() and (tmp_path / "g.svg").read_bytes().startswith(b"<?xml")
    fig = plot_speed_grid(table, ("theta", "beta", "phi"), ("trim", "idle"), None, "test")
    _check_reader_rules_grid(fig)
    axes = np.array(fig.axes).reshape(3, 2)
    for left, right in axes:
        assert left.get_shared_y_axes().joined(left, right) and left.get_ylim() == right.get_ylim()
        assert left.get_yscale() == "log" and _UNIT.search(left.get_ylabel())
    fc2, fc1 = SERIES_STYLES[("scheduled", "FC2")], SERIES_STYLES[("scheduled", "FC1")]
    assert fc1["lw"] > 2 * fc2["lw"] and fc1["marker"] != fc2["marker"] and fc1["mfc"] == "none"
    plt.close(fig)


def _check_reader_rules_grid(fig):
    renderer = _drawn(fig)
    box = fig.legends[0].get_window_extent(renderer)
    assert not any(box.overlaps(ax.get_window_extent(renderer)) for ax in fig.axes)


@pytest.mark.slow
def test_worst_case_draws_speed_errors_and_surfaces_with_limits(runs):
    fig = plot_worst_case(runs["full"], "Worst case\n" + _actuator_text("plausible"), None)
    _check_reader_rules(fig)
    labels = [ax.get_ylabel() for ax in fig.axes]
    assert labels[:3] == ["airspeed $V$ (ft/s)", r"dynamic pressure $\bar{q}$ (lbf/ft$^2$)", "load factor $n_z$ (g)"]
    assert {r"elevator $\delta_e$ (deg)", r"rudder $\delta_r$ (deg)", r"aileron $\delta_a$ (deg)"} <= set(labels)
    assert any(line.get_label().startswith("control limit") for ax in fig.axes[-3:] for line in ax.lines)  # the limits
    assert "actuators (aileron -25/+25 deg at 100 deg/s" in fig.get_suptitle()
    plt.close(fig)


def test_worst_case_names_its_actuators():
    assert "aileron -25/+25 deg at 100 deg/s" in _actuator_text("plausible")
    assert "10,000 deg/s" in _actuator_text("unlimited")


@pytest.mark.slow
@pytest.mark.parametrize("suffix, magic", [(".svg", b"<?xml"), (".pdf", b"%PDF")])
def test_vector_copies_on_request(runs, tmp_path, suffix, magic):
    plot_errors([runs["paper"]], tmp_path / "e.png", formats=(suffix[1:],))
    assert (tmp_path / "e.png").read_bytes().startswith(b"\x89PNG")
    assert (tmp_path / f"e{suffix}").read_bytes().startswith(magic)


def test_a_long_legend_grows_the_figure_instead_of_squeezing_its_panels():
    """Eight compared runs with long labels (three differing settings) on one signal: the legend takes many rows,
    and the figure grows so that the panel keeps at least MIN_PANEL_IN of height (it raised before)."""
    from jsb_npc.report.figures import compare_figure
    from jsb_npc.report.style import MIN_PANEL_IN
    from jsb_npc.sim.build import run_scenario

    runs = [run_scenario(load_case("A1.2").with_overrides(
        ["duration_s=0.2", f"controller.h={0.01 * (i + 1)}", f"controller.law={'decoupling' if i % 2 else 'predictive'}",
         f"controller.q0={1.0 + i}"])) for i in range(8)]
    fig = compare_figure(runs, ["phi_deg"])
    fig.canvas.draw()
    assert len(fig.legends[0].get_texts()) >= 8  # the runs (and the command)
    assert fig.axes[0].get_position().height * fig.get_figheight() >= MIN_PANEL_IN - 1e-9
    plt.close(fig)


def test_runs_that_did_not_end_ok_are_named_by_their_status():
    """A tracking_lost run flew its whole duration: the speed grid's marker, the robustness table and the report
    summary name the status instead of calling it stopped early."""
    import pandas as pd

    from jsb_npc.report.study_figures import SERIES_STYLES, plot_speed_grid
    from jsb_npc.studies.robustness import not_ok_counts

    variant, fc = next(iter(SERIES_STYLES))
    table = pd.DataFrame({"throttle": "trim", "variant": variant, "design_fc": fc, "speed_offset_pct": [-10.0, 0.0, 10.0],
                          "e_max_theta_deg": [0.5, 0.1, 3.0], "status": ["ok", "ok", "tracking_lost"]})
    fig = plot_speed_grid(table, ["theta"], ["trim"], None, "t")
    labels = [t.get_text() for legend in fig.legends for t in legend.get_texts()]
    assert "run ended tracking_lost" in labels and not any("early" in label for label in labels)
    assert not_ok_counts(pd.Series(["ok", "diverged", "tracking_lost", "tracking_lost"])) == "2 tracking_lost, 1 diverged"
    assert not_ok_counts(pd.Series(["ok"])) == ""


def _run_lines(ax):
    """The lines of runs in `ax` (not commands, not limits)."""
    return [line for line in ax.lines if line.get_color() != "k" and not line.get_label().startswith("control limit")]


@pytest.mark.slow
def test_data_stay_clear_of_the_frame(runs):
    """Issue 22: peaks touched the frame (matplotlib's 5 % margin): every line keeps off the top and bottom by
    at least 10 % of its panel's half-height."""
    for fig in (plot_errors([runs["paper"], runs["jsbsim"], runs["full"]], None),
                plot_history([runs["paper"], runs["jsbsim"], runs["full"]])):
        _drawn(fig)
        for ax in _data_axes(fig):
            low, high = ax.get_ylim()
            centre, half = (low + high) / 2, (high - low) / 2
            peak = max(np.nanmax(np.abs(np.asarray(line.get_ydata(), float) - centre)) for line in ax.lines)
            assert peak < 0.88 * half, (ax.get_ylabel(), peak / half)
        plt.close(fig)


@pytest.mark.slow
def test_error_panels_split_together_and_outputs_keep_one_scale(runs):
    """Issue 22: only the panels whose ratio passed 20 were split (one output panel, some error panels). Now
    every error panel splits off jsbsim-full when one needs it, and no output panel splits (its command shares
    its scale)."""
    paper = runs["paper"]
    data = paper.data.copy()
    for column in ("phi_err", "beta"):  # only e_phi and beta dwarf the other plants'
        data[:, paper.columns.index(column)] *= 1000.0
    full = dataclasses.replace(paper, data=data, plant_model="jsbsim-full")
    fig = plot_history([paper, runs["jsbsim"], full])
    _check_reader_rules(fig)
    labels = [ax.get_ylabel() for ax in _data_axes(fig)]
    for output in paper.output_names:
        assert labels.count(axis_label(f"{output}_err_deg")) == 2, output
        assert labels.count(axis_label(f"{output}_deg")) == 1, output
    plt.close(fig)


@pytest.mark.slow
def test_limit_lines_are_drawn_in_their_plants_colour_and_named_by_it(runs):
    """Issue 22: the grey 'control limit' lines did not say whose limits they were."""
    fig = plot_history([runs["paper"], runs["full"]])
    _check_reader_rules(fig)
    legend = [t.get_text() for t in fig.legends[0].get_texts()]
    assert "control limit (jsbsim-full)" in legend and "control limit" not in legend
    limits = [line for ax in fig.axes for line in ax.lines if line.get_label().startswith("control limit")]
    assert limits and {line.get_color() for line in limits} == {PLANT_COLORS["jsbsim-full"]}
    plt.close(fig)
    shared = dataclasses.replace(runs["jsbsim"], control_limits=runs["full"].control_limits)
    fig = plot_history([shared, runs["full"]], plant_names={"jsbsim": "JSBSim model"})
    legend = [t.get_text() for t in fig.legends[0].get_texts()]
    assert "control limit (JSBSim model, jsbsim-full)" in legend and "A1.2 [JSBSim model]" in legend
    plt.close(fig)


def _long(run, copies: int = 8):
    """`run`'s history flown `copies` times over, one after the other: more rows than a figure draws per line."""
    data = np.tile(run.data, (copies, 1))
    t = run.columns.index("t")
    data[:, t] = np.arange(len(data)) * (run.data[1, t] - run.data[0, t])
    return dataclasses.replace(run, data=data)


def test_a_thinned_line_reaches_every_peak_and_limits_follow_the_full_data(runs):
    """A long history with a one-row spike each way on the rudder: the drawn rudder line reaches both spikes and
    the run's last instant, and the spikes alone bring the rudder's limits (three times its other deflections)
    into the panel. Plain striding drew every 6th row and missed them."""
    run = _long(runs["paper"])
    rudder = run.columns.index("rudder")
    limit = 3.0 * float(np.abs(run.data[:, rudder]).max())
    run.data[5003, rudder], run.data[7001, rudder] = 0.8 * limit, -0.7 * limit
    run = dataclasses.replace(run, control_limits=((-1.0, 1.0), (-limit, limit), (-1.0, 1.0)))
    fig = signal_grid([run], [["rudder_deg"]])
    ax = _data_axes(fig)[0]
    drawn = [line for line in ax.lines if not line.get_label().startswith("control limit")]
    t, y = drawn[0].get_xdata(), drawn[0].get_ydata()
    assert len(y) < len(run.data) / 4  # thinned
    assert y.max() == np.degrees(run.data[:, rudder]).max() and y.min() == np.degrees(run.data[:, rudder]).min()
    assert t[0] == 0.0 and t[-1] == run.data[-1, run.columns.index("t")] and np.all(np.diff(t) > 0)
    limits = [line.get_ydata()[0] for line in ax.lines if line.get_label().startswith("control limit")]
    assert sorted(limits) == pytest.approx([-np.degrees(limit), np.degrees(limit)])
    plt.close(fig)


def test_a_thinned_line_keeps_the_gap_of_a_diverged_stretch_and_its_last_row():
    """NaN rows (a run that diverged) stay a gap in the thinned line, every finite extreme stays in it, in time
    order, and it ends at the last row."""
    from jsb_npc.report.style import extremes_kept

    t = np.arange(20_001) * 1e-3
    y = np.sin(7.0 * t) + np.where(np.arange(t.size) % 97 == 0, 0.5, 0.0)
    y[9_000:9_500] = np.nan
    shown_t, shown = extremes_kept(t, y)
    assert len(shown) <= 2002 and np.all(np.diff(shown_t) > 0) and shown_t[-1] == t[-1]
    assert np.isnan(shown[(shown_t > 9.1) & (shown_t < 9.4)]).all()
    assert np.nanmax(shown) == np.nanmax(y) and np.nanmin(shown) == np.nanmin(y)
    # a gap shorter than a bucket (3 rows of 20,001: a reviewer found it joined up) still breaks the line
    y = np.sin(7.0 * t)
    y[12_000:12_003] = np.nan
    shown_t, shown = extremes_kept(t, y)
    assert np.isnan(shown).sum() == 1 and 12.0 <= shown_t[np.isnan(shown)][0] < 12.003
    assert len(shown) <= 3003 and np.all(np.diff(shown_t) > 0)


def test_the_command_is_dashed_like_no_run_in_compare(runs):
    """Issue 22: the second run of a plant was dashed like the command."""
    third = dataclasses.replace(runs["paper"], name="A1.2b")
    fig = compare_figure([runs["a11"], runs["paper"], third], ["theta_deg"])
    ax = fig.axes[0]
    commands = [line for line in ax.lines if line.get_color() == "k"]
    assert commands
    command = commands[0]._unscaled_dash_pattern
    patterns = [line._unscaled_dash_pattern for line in _run_lines(ax)]
    assert len(patterns) == 3 and len(set(patterns)) == 3
    dashed = [p for p in patterns if p[1] is not None and len(p[1]) == 2 and p[1][0] >= 3]  # plain dashes
    assert command not in patterns and not dashed, (command, patterns)
    plt.close(fig)


def test_the_ecdf_names_its_pass_bound():
    from jsb_npc.report.study_figures import PASS_BOUND_LABEL, plot_ecdf

    table = pd.DataFrame({"e_max_theta_deg": [0.1, 0.5, 2.0], "e_max_beta_deg": [0.2, 0.3, 0.4]})
    fig = plot_ecdf(table, ("theta", "beta"), None, (1.0, 0.5))
    labels = [t.get_text() for legend in fig.legends for t in legend.get_texts()]
    assert labels == [PASS_BOUND_LABEL] and "pass bound" in PASS_BOUND_LABEL
    assert all(line.get_label() == PASS_BOUND_LABEL for ax in fig.axes for line in ax.lines if line.get_xdata()[0] ==
               line.get_xdata()[-1])
    plt.close(fig)


def test_heat_map_axes_carry_their_units():
    from jsb_npc.report.study_figures import grid_axis_label, plot_pass_heatmap

    rates = pd.DataFrame([dict(**{"plant.speed_offset_pct": s, "plant.throttle": t}, passed=1, runs=2)
                          for s in (-10.0, 0.0) for t in ("trim", "idle")])
    fig = plot_pass_heatmap(rates, ["plant.speed_offset_pct", "plant.throttle"], None)
    ax = fig.axes[0]
    assert ax.get_ylabel() == "plant.speed_offset_pct (%)" and ax.get_xlabel() == "plant.throttle"
    plt.close(fig)
    assert grid_axis_label("controller.q0", [1.0, 100.0]) == "controller.q0 (-)"
    assert grid_axis_label("duration_s", [5, 10]) == "duration_s (s)"
    assert grid_axis_label("controller.scheduled", [False, True]) == "controller.scheduled"


def test_worst_case_orders_the_controls_as_every_table(runs):
    """Issue 22: the worst case's controls were ordered by output (elevator, rudder, aileron)."""
    fig = plot_worst_case(runs["full"], "Worst case", None)
    labels = [ax.get_ylabel() for ax in fig.axes if ax.get_visible()]
    assert labels[-3:] == [axis_label(f"{c}_deg") for c in ("aileron", "rudder", "elevator")]
    plt.close(fig)


@pytest.mark.parametrize("transparent", [False, True])
def test_a_saved_png_has_the_pixels_savefig_draws(tmp_path, transparent):
    """save_figure encodes the PNG itself (RGB where every pixel is opaque, a faster zlib level): the pixels are
    savefig's own, and a see-through figure (a user's savefig.transparent) keeps its alpha channel."""
    from PIL import Image

    with plt.rc_context({"savefig.transparent": transparent}):
        fig, ax = plt.subplots(figsize=(2.0, 1.5))
        ax.plot([0.0, 1.0], [0.0, 1.0])
        ax.set_ylabel(r"$\theta$ (deg)")
        own = tmp_path / "own.png"
        fig.savefig(own, dpi=90)
        save_figure(fig, tmp_path / "ours.png")
    ours = Image.open(tmp_path / "ours.png")
    assert ours.mode == ("RGBA" if transparent else "RGB")
    assert ours.info["dpi"] == pytest.approx((90, 90), abs=0.01)
    reference = np.asarray(Image.open(own).convert("RGBA"))
    assert (reference[..., 3] < 255).any() == transparent
    assert np.array_equal(np.asarray(ours.convert("RGBA")), reference)


def test_a_figure_without_agg_canvas_is_saved_by_savefig(tmp_path):
    from matplotlib.figure import Figure
    from PIL import Image

    fig = Figure(figsize=(2.0, 1.5))  # not pyplot's: a canvas without an image buffer
    fig.add_subplot().plot([0.0, 1.0], [1.0, 0.0])
    fig.savefig(tmp_path / "own.png", dpi=90)
    save_figure(fig, tmp_path / "ours.png")
    assert Image.open(tmp_path / "ours.png").mode == "RGBA"
    assert (tmp_path / "ours.png").read_bytes() == (tmp_path / "own.png").read_bytes()


def test_a_runs_own_figure_names_a_law_other_than_the_predictive_one():
    import matplotlib.pyplot as plt

    def title(law):
        result = run_scenario(load_case("A1.2").with_overrides([f"controller.law={law}", "duration_s=0.05"]))
        fig = result.plot()
        text = fig.get_suptitle()
        plt.close(fig)
        return text

    assert title("decoupling") == "A1.2 [paper], law decoupling" and title("predictive") == "A1.2 [paper]"
