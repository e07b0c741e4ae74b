"""Stability margins (`analysis.margins`, `jsb-npc margins`): the double integrator's closed form, a delay equal
to the delay margin leaves a neutral oscillation at the crossover, R -> 0 gives NDI's margins, the paper model's
NDI margins beside the closed form, and the command's files and errors."""

from __future__ import annotations

import math
import re
from pathlib import Path

import control as ct
import numpy as np
import pandas as pd
import pytest

from jsb_npc.analysis.margins import (DEFAULT_OMEGA, MARGIN_COLUMNS, _smallest_disk_margins, double_integrator_loop,
                                      loop_margins, requirement_holds, scenario_margins)
from jsb_npc.cli import main, resolve_scenario
from jsb_npc.control.law import ControllerSettings, PredictiveController
from jsb_npc.report.margins import summary_line
from jsb_npc.runs.output import run_folder_name
from jsb_npc.scenario import load_case, load_scenario

K1, K0, H = 10.0, 5.0, 0.1


def closed_form(k1: float = K1, k0: float = K0, h: float = H) -> ct.TransferFunction:
    """The broken loop of y'' = u under NDI (Eq. 19, D = I, a = 0). With x_s = e/s the law is
    u = -(1/h)(e' + k1 e + k0 x_s) - (k1 e' + k0 e), so with e = y = u/s^2 (the loop broken at u)
    L(s) = [(1 + h k1) s^2 + (k1 + h k0) s + k0] / (h s^3), and 1 + L = (h s + 1)(s^2 + k1 s + k0) / (h s^3):
    the closed loop has the poles -1/h and the roots of the error dynamics."""
    return ct.tf([1.0 + h * k1, k1 + h * k0, k0], [h, 0.0, 0.0, 0.0])


def closed_form_sensor(k1: float = K1, k0: float = K0, h: float = H) -> ct.TransferFunction:
    """Broken at the sensor of y (y' closed): u = -c0(s) y - c1 y', c1 = 1/h + k1, c0 = (k1 + k0/s)/h + k0, so
    L = c0 / (s^2 + c1 s) = [(k1/h + k0) s + k0/h] / (s^2 (s + c1))."""
    return ct.tf([k1 / h + k0, k0 / h], [1.0, 1.0 / h + k1, 0.0, 0.0])


@pytest.mark.slow
def test_the_double_integrators_margins_are_the_closed_forms():
    loops = double_integrator_loop(K1, K0, H).broken_loops()
    for name, reference in (("input:u1", closed_form()), ("input:u3", closed_form()),
                            ("output:y2", closed_form_sensor())):
        gm, pm, _, _, wc, _ = ct.stability_margins(reference)
        got = loop_margins(loops[name])
        assert got.phase_rad == pytest.approx(math.radians(pm), abs=1e-6), name
        assert got.crossover_rad_s == pytest.approx(wc, rel=1e-6), name
        assert got.delay_s == pytest.approx(math.radians(pm) / wc, rel=1e-6), name
        if math.isfinite(gm):  # a reduction margin: L crosses -180 deg above 0 dB
            assert gm < 1.0 and got.gain_low == pytest.approx(1.0 / gm, rel=1e-6), name
        assert math.isinf(got.gain_high), name
    # the numbers themselves (k1 = 10, k0 = 5, h = 0.1): 32.46 dB down, 75.57 deg at 20.53 rad/s
    got = loop_margins(loops["input:u2"])
    assert 20 * math.log10(got.gain_low) == pytest.approx(20 * math.log10(42.0), abs=1e-6)
    assert math.degrees(got.phase_rad) == pytest.approx(75.5726556, abs=1e-6)
    assert got.crossover_rad_s == pytest.approx(20.5287431, abs=1e-6)


def _simulate_with_delay(delay_s: float, period_s: float, duration_s: float = 6.0) -> tuple[np.ndarray, np.ndarray]:
    """y'' = u under the harness's NDI law sampled at period_s (zero-order hold) with a pure delay of delay_s
    between the law and the plant, from y = 0.01: (t, y) at the periods. The plant is integrated exactly: over a
    period the delayed control switches once, at delay mod period."""
    settings = ControllerSettings(h=H, Q=((1.0,),), R=((1.0,),), gains=((K0, K1),), law="decoupling")

    class One:
        names, relative_degrees = ("y",), (2,)

        def lie(self, x):
            return np.asarray(x, dtype=float).reshape(1, 2), np.zeros(1), np.eye(1)

    law = PredictiveController(One(), settings, period_s)
    command = np.zeros((1, 3))
    n_delay, split = divmod(delay_s, period_s)
    n_delay = int(n_delay)
    sent = [0.0] * (n_delay + 2)  # the controls sent, oldest first: delayed by n_delay and n_delay + 1 periods
    x = np.array([0.01, 0.0])
    times, ys = [], []
    for k in range(int(round(duration_s / period_s))):
        times.append(k * period_s)
        ys.append(x[0])
        sent.append(float(law.update(x, command)[0][0]))
        sent.pop(0)
        for u, span in ((sent[-2 - n_delay], split), (sent[-1 - n_delay], period_s - split)):
            x = np.array([x[0] + x[1] * span + 0.5 * u * span * span, x[1] + u * span])
    return np.array(times), np.array(ys)


def _peaks(t: np.ndarray, y: np.ndarray, after_s: float) -> tuple[np.ndarray, np.ndarray]:
    """Times and values of the local maxima of |y| after after_s."""
    a = np.abs(y)
    inside = (a[1:-1] > a[:-2]) & (a[1:-1] >= a[2:]) & (t[1:-1] > after_s)
    return t[1:-1][inside], a[1:-1][inside]


@pytest.mark.slow
def test_a_delay_equal_to_the_delay_margin_oscillates_at_the_crossover():
    """Tolerance: over 3 s (about 10 periods of the oscillation) the envelope's growth rate stays within
    +-0.03 1/s (under 0.15 % of the crossover, 20.5 rad/s: the amplitude changes by under 10 %), and its frequency
    within 0.5 % of the crossover; 10 % less or more delay decays or grows ten times faster than that."""
    period = 1e-3
    margins = loop_margins(double_integrator_loop(K1, K0, H, channels=1, period_s=period).broken_loops()["input:u1"])
    rates = {}
    for factor in (0.9, 1.0, 1.1):
        t, y = _simulate_with_delay(factor * margins.delay_s, period)
        peak_t, peak = _peaks(t, y, after_s=3.0)
        rates[factor] = np.polyfit(peak_t, np.log(peak), 1)[0]
        if factor == 1.0:
            omega = math.pi / np.mean(np.diff(peak_t))  # |y| peaks twice a cycle
            assert omega == pytest.approx(margins.crossover_rad_s, rel=5e-3)
    assert abs(rates[1.0]) < 0.03, rates
    assert rates[0.9] < -0.3 and rates[1.1] > 0.3, rates


@pytest.mark.slow
def test_as_r_goes_to_zero_the_predictive_margins_approach_ndis():
    ndi = loop_margins(double_integrator_loop(K1, K0, H).broken_loops()["input:u1"])
    gaps = []
    for r in (1e-1, 1e-3, 1e-5):
        got = loop_margins(double_integrator_loop(K1, K0, H, law="predictive", r=r, q=100.0).broken_loops()["input:u1"])
        gaps.append(abs(math.degrees(got.phase_rad - ndi.phase_rad)) + abs(math.log(got.gain_low / ndi.gain_low)))
    # the gap (deg + log of the gain margin) falls in proportion to r: 1.4, 0.014, 0.00014
    assert gaps[0] > 50 * gaps[1] > 2500 * gaps[2] and gaps[2] < 1e-3, gaps


@pytest.mark.slow
def test_the_refined_disk_margins_are_the_whole_grids_on_the_reports_loops():
    """The report's disk margins come from a fourth of the grid's frequency responses, refined at the lowest dips
    (`_smallest_disk_margins`): on each of the report's 40 loops (4 laws, 10 breaks, A1.2 at trim) they equal
    control.disk_margins over the whole grid, bit for bit; and on a loop whose dip lies between coarse points."""
    from jsb_npc.report.laws import REPORT_OMEGA, law_levels, law_scenario

    loops = []
    for keys in law_levels().values():
        result = scenario_margins(law_scenario("A1.2", keys), omega=REPORT_OMEGA)
        loops += [L for loop in result.loops.values() for L in loop.broken_loops().values()]
    assert len(loops) == 40
    for L in loops:
        _, gain, phase = ct.disk_margins(L, REPORT_OMEGA)
        assert _smallest_disk_margins(L, REPORT_OMEGA) == (float(gain), float(phase))
    # a lightly damped mode (zeta 0.02) at 7.07 rad/s, off the coarse points: its dip is 3 grid points wide
    wn = 7.07
    resonant = ct.ss(ct.tf([0.3 * wn**2], [1.0, 0.04 * wn, wn**2]) * ct.tf([2.0, 1.0], [1.0, 0.0]))
    _, gain, phase = ct.disk_margins(resonant, REPORT_OMEGA)
    assert _smallest_disk_margins(resonant, REPORT_OMEGA) == (float(gain), float(phase))


def test_the_deepest_of_four_dips_is_found_where_the_coarse_points_miss_its_bottom():
    """A loop whose sensitivity S has four resonant peaks (zeta 0.016): three on coarse points of the 3000-point
    grid, the deepest 2 points from the nearest ones, so that its coarse samples are higher than the other three
    dips'. The refined margin must be the whole grid's (refining the three lowest coarse dips only gave 6.46 dB
    where the grid gives 5.89 dB: a loop failing MIL-F-9490D's 6 dB read as passing)."""
    s, zeta = ct.tf("s"), 0.016

    def peak(w0: float):  # a band-pass of unit peak at w0
        return 2 * zeta * w0 * s / (s**2 + 2 * zeta * w0 * s + w0**2)

    def disk_alpha(S, w):  # the balanced disk margin's alpha: 1 / |S - 1/2|
        return 1.0 / np.abs(S(1j * np.atleast_1d(w)) - 0.5)

    W = DEFAULT_OMEGA
    S = 1 + 1.03 * peak(W[1002])  # coarse points are every 4th: 1000 and 1004 sample the deepest dip's slopes
    level = 0.5 * (disk_alpha(S, W[1002])[0] + disk_alpha(S, W[[1000, 1004]]).min())
    for index in (200, 1600, 2400):  # three dips on coarse points, lower than the deepest one's coarse samples
        S = S + (1 / level - 0.5) * peak(W[index])
    L = ct.ss(ct.minreal((1 - S) / S, verbose=False))
    assert np.all(np.real(ct.feedback(L, 1).poles()) < 0)
    disk, gain, phase = ct.disk_margins(L, W, returnall=True)
    assert int(np.argmin(disk)) in range(1001, 1004) and np.min(gain) < 6.0  # the deepest, between coarse points
    assert _smallest_disk_margins(L, W) == (float(np.min(gain)), float(np.min(phase)))


@pytest.mark.slow
def test_paper_model_margins_ndi_beside_the_closed_form_and_r_to_zero():
    """A1.2 at trim: at an actuator the break also breaks the inversion, so the plant's own dynamics enter and
    NDI's margins differ from the double integrator's (75.57 deg at 20.53 rad/s, 32.5 dB down): measured values,
    held out. And the predictive law (q0 = 100) approaches them as r0 -> 0."""
    def rows(*overrides):
        result = scenario_margins(resolve_scenario("A1.2", list(overrides)))
        return pd.DataFrame(result.rows).set_index("loop")

    ndi = rows('controller.law="decoupling"')
    expected = {"input:aileron": (84.73, 14.09), "input:rudder": (77.15, 20.26), "input:elevator": (83.40, 19.82)}
    for loop, (pm, wc) in expected.items():
        assert ndi.loc[loop, "phase_margin_deg"] == pytest.approx(pm, abs=0.05), loop
        assert ndi.loc[loop, "crossover_rad_s"] == pytest.approx(wc, abs=0.05), loop
        assert math.isinf(ndi.loc[loop, "gain_margin_low_db"]), loop  # no reduction limit, unlike the closed form
    gaps = [float((rows(f"controller.r0={r}")["phase_margin_deg"] - ndi["phase_margin_deg"]).abs().max())
            for r in (1e-2, 1e-5)]
    assert gaps[1] < gaps[0] and gaps[1] < 1e-2, gaps


@pytest.mark.slow
def test_margins_command_writes_the_csv_and_figures(tmp_path, capsys):
    """Its files and figures; a rerun at other operating points replaces the figures of the old ones (their names
    differ) and keeps a file of the user's."""
    assert main(["margins", "A1.2", "--law", "decoupling", "--at", "1", "--out", str(tmp_path)]) == 0
    folder = Path(capsys.readouterr().out.strip().rsplit("; wrote ", 1)[1])
    # named as a run of that scenario would be: another law's (or plant's) margins never replace these
    assert folder.parent == tmp_path and re.fullmatch(r"A1\.2-paper-[0-9a-f]{8}-margins", folder.name)
    saved = load_scenario(folder / "scenario.toml")
    assert saved.controller.law == "decoupling" and saved == load_case("A1.2").with_overrides(['controller.law="decoupling"'])
    assert run_folder_name(tmp_path, load_case("A1.2").to_dict(), suffix="-margins") == "A1.2-paper-margins"
    assert {p.name for p in folder.glob("*.png")} == {"nichols-trim.png", "bode-trim.png", "nichols-t1s.png",
                                                      "bode-t1s.png"}
    (folder / "notes.txt").write_text("mine")
    capsys.readouterr()
    assert main(["margins", "A1.2", "--law", "decoupling", "--out", str(tmp_path)]) == 0
    assert {p.name for p in folder.glob("*.png")} == {"nichols-trim.png", "bode-trim.png"}
    assert (folder / "notes.txt").read_text() == "mine"
    line = capsys.readouterr().out.strip()
    assert line.startswith("margins A1.2: smallest gain margin") and "MIL-F-9490D 6 dB / 45 deg holds" in line
    frame = pd.read_csv(folder / "margins.csv")
    assert tuple(frame.columns) == MARGIN_COLUMNS
    assert list(frame["loop"][:3]) == ["input:aileron", "input:rudder", "input:elevator"]
    assert "output:theta" in set(frame["loop"])
    assert requirement_holds(frame.to_dict("records"))
    for name in ("margins.md", "margins.html"):
        assert (folder / name).is_file(), name
    assert "data:image/png;base64" in (folder / "margins.html").read_text()


def _exit_code(argv) -> int:
    """main's return value, or the status argparse exits with."""
    try:
        return main(argv)
    except SystemExit as exc:
        return exc.code


@pytest.mark.parametrize("argv, says", [
    (["margins", "A9"], "A9"),
    (["margins", "A1.2", "--plant", "nonsense"], "--plant"),
    (["margins", "A1.2", "--at", "-1"], "--at"),
    (["margins", "A1.2", "--at", "soon"], "--at"),
    (["margins", "A1.2", "--at", "99"], "--at 99"),
    (["margins", "A1.2", "--law", "pid"], "--law"),
])
def test_margins_command_bad_input_is_one_line(tmp_path, capsys, argv, says):
    assert _exit_code(argv + ["--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert says in err and "\n" not in err and err.startswith("jsb-npc: error:")
    assert not list(tmp_path.iterdir())


def _margins(law: str, *overrides: str, plant: str = "paper"):
    scenario = resolve_scenario("A1.2", [f"controller.law={law}", *overrides], plant)
    return scenario_margins(scenario)


_CLASSICAL = ("gain_margin_high_db", "phase_margin_deg", "crossover_rad_s", "delay_margin_s")


@pytest.mark.slow
def test_indi_at_the_actuators_has_ndi_margins_on_the_exact_model():
    """Broken at an actuator, INDI reads the same held position in u_0 and (through D u_0) in y_0'': the two cancel
    where D is the truth's, so u = D^-1 (nu - a) and each input loop is NDI's. At the sensors it differs: the rates
    enter y_0'' and a(x) is not computed (the alpha sensor, which NDI's a(x) reads, has no gain limit)."""
    indi, ndi = _margins("indi"), _margins("decoupling")
    rows = {r["loop"]: r for r in indi.rows}
    for reference in ndi.rows:
        if reference["loop"].startswith("input:"):
            for column in _CLASSICAL:
                assert rows[reference["loop"]][column] == pytest.approx(reference[column], rel=1e-6)
    alpha = next(r for r in ndi.rows if r["loop"] == "output:alpha")
    assert alpha["gain_margin_high_db"] < 20.0 and math.isinf(rows["output:alpha"]["gain_margin_high_db"])


@pytest.mark.slow
def test_an_unsynchronised_indi_filter_leaves_an_unstable_loop():
    """With a 5-Hz filter on the accelerations and raw positions the increment adds u_0 - F u_0, a loop of gain
    near one at high frequency: the linear loop is unstable at trim (the run diverges: test_indi), while the
    synchronised law's is stable with margins near NDI's."""
    synchronised = _margins("indi", "controller.indi.filter_hz=5")
    unsynchronised = _margins("indi", "controller.indi.filter_hz=5", "controller.indi.synchronised=false")
    assert synchronised.stable == {"trim": True} and requirement_holds(synchronised.rows)
    assert unsynchronised.stable == {"trim": False}
    assert all(math.isnan(r["phase_margin_deg"]) for r in unsynchronised.rows)
    line = summary_line(unsynchronised)  # said, not a traceback (it formatted the point labels as numbers)
    assert "no margins" in line and "does not hold" in line and line.endswith("closed loop unstable at trim")


@pytest.mark.slow
def test_the_paper_matching_aircraft_has_the_paper_models_margins():
    """The jsbsim plant is the paper model flown by JSBSim: linearised from its steady step (after the
    Adams-Bashforth start, which weighs the first step's control by 1.5), its input loops' crossovers and phase
    margins are the paper model's within 2 % (1.5 times too high before)."""
    paper, jsbsim = _margins("decoupling"), _margins("decoupling", plant="jsbsim")
    rows = {r["loop"]: r for r in jsbsim.rows}
    for reference in paper.rows:
        if reference["loop"].startswith("input:"):
            for column in ("crossover_rad_s", "phase_margin_deg"):
                assert rows[reference["loop"]][column] == pytest.approx(reference[column], rel=0.02)


@pytest.mark.slow
def test_on_jsbsim_full_the_rate_limited_elevator_starts_where_the_law_holds_it():
    """On jsbsim-full the law holds a control off the trim surfaces at trim (the elevator, 0.45 deg: the design
    model's trim is not JSBSim's). The step map starts the actuators there: started at trim, the rate-limited
    elevator (60 deg/s) was still slewing during the steps taken, deaf to the control, and its loops came out open
    (a gain crossover at 2e-12 rad/s, infinite margins). Its input loops now cross over where the paper-matching
    aircraft's do, within 2 %."""
    full, jsbsim = _margins("predictive", plant="jsbsim-full"), _margins("predictive", plant="jsbsim")
    rows = {r["loop"]: r for r in full.rows}
    for reference in jsbsim.rows:
        if reference["loop"].startswith("input:"):
            assert rows[reference["loop"]]["crossover_rad_s"] == pytest.approx(reference["crossover_rad_s"], rel=0.02)
    assert math.isfinite(rows["output:q"]["phase_margin_deg"]) and rows["output:theta"]["gain_margin_high_db"] < 100


def test_a_loop_below_the_charts_is_said_to_be_and_its_bode_axis_stays_upright(tmp_path, monkeypatch):
    """A loop the law does not close (INDI's alpha sensor: about -6000 dB) drew an empty, upside-down gain axis
    (its limits -85 and -5000 dB) and an empty Nichols panel; both now say the gain is below the chart."""
    from jsb_npc.report import margins as figures

    loops = {"output:quiet": ct.ss(ct.tf([1e-6], [1.0, 1.0])), "input:loud": ct.ss(ct.tf([10.0], [1.0, 1.0]))}
    drawn = []
    monkeypatch.setattr(figures, "save_figure", lambda fig, path: drawn.append(fig) or path)
    figures.plot_bode(loops, "t", tmp_path / "b.png")
    figures.plot_nichols(loops, "t", tmp_path / "n.png")
    bode, nichols = drawn
    quiet, loud = bode.axes[0], bode.axes[1]
    assert quiet.get_ylim() == (-85.0, -75.0) and loud.get_ylim()[0] < loud.get_ylim()[1]
    for ax, floor in ((quiet, "-80"), (nichols.axes[0], "-40")):
        assert [t.get_text() for t in ax.texts] == [f"gain below {floor} dB\nat every frequency"]
    assert not loud.texts and not nichols.axes[1].texts
    for fig in drawn:
        figures.plt.close(fig)


@pytest.mark.slow
@pytest.mark.parametrize("law", ["predictive", "indi"])
def test_an_actuator_lag_is_in_its_loop_exactly(law, tmp_path):
    """plant.actuator_lag_s puts 1/(tau s + 1) before an actuator of jsbsim-full: broken at that actuator's input,
    the loop is the lag-free one times the lag, at every frequency (for INDI too, which measures the lagged
    position). The lag was read through three plant steps after a reset, where it had passed a few % of the
    control: the loop came out 20-40 times weaker, its margins better than without the lag."""
    tau = 0.1
    free = _margins(law, plant="jsbsim-full")
    lagged = _margins(law, f"plant.actuator_lag_s={{elevator={tau}}}", plant="jsbsim-full")
    L0 = free.loops["trim"].broken_loops()["input:elevator"]
    L1 = lagged.loops["trim"].broken_loops()["input:elevator"]
    for w in (0.3, 3.0, 14.0, 40.0):
        assert L1(1j * w) == pytest.approx(L0(1j * w) / (1j * w * tau + 1.0), rel=1e-6), w
    rows = {r["loop"]: r for r in lagged.rows}
    before = {r["loop"]: r for r in free.rows}
    assert rows["input:elevator"]["phase_margin_deg"] < before["input:elevator"]["phase_margin_deg"] - 30
    assert "elevator tau = 0.1 s" in lagged.notes["lags"] and "lags" not in free.notes
    if law == "indi":  # the report says how the loop was modelled: the lag, and INDI's measurements
        from jsb_npc.report.margins import write_margins

        scenario = resolve_scenario("A1.2", [f"controller.law={law}", f"plant.actuator_lag_s={{elevator={tau}}}"],
                                    "jsbsim-full")
        text = (write_margins(lagged, scenario, tmp_path / "m") / "margins.md").read_text()
        assert "- lags: first-order lag before the actuator: elevator tau = 0.1 s" in text and "- indi: measured" in text


@pytest.mark.slow
def test_margins_at_saturated_points_are_crossovers_of_the_loop_itself():
    """With a control at its limit (the law's integral state then barely reaches it: a pole and a zero nearly cancel
    at the origin), crossovers found from the transfer function's polynomials were artefacts: gain crossovers at
    1e-12 rad/s where |L| is 1e-14, delay margins of 1e12 s, a gain margin of 1.7 dB below the loop's 17-dB disk
    margin. Every crossover kept holds on the state-space response, and no classical margin is below its disk
    margin (a disk margin bounds gain and phase changes at once: it is the smaller)."""
    scenario = resolve_scenario("A1.2", ["controller.limits_deg={aileron=5.0,rudder=10.0,elevator=[-15.0,15.0]}"],
                                "paper")
    result = scenario_margins(scenario, times=(0.3, 1.0))
    for label, loop in result.loops.items():
        broken = loop.broken_loops()
        for row in result.point_rows[label]:
            L, w = broken[row["loop"]], row["crossover_rad_s"]
            if math.isfinite(w):
                assert abs(abs(L(1j * w)) - 1.0) < 1e-3, (label, row)
            assert row["delay_margin_s"] == math.inf or row["delay_margin_s"] < 100.0, (label, row)
            for classical in ("gain_margin_low_db", "gain_margin_high_db"):
                assert row[classical] >= row["disk_gain_margin_db"] - 0.1, (label, row, classical)
            assert row["phase_margin_deg"] >= row["disk_phase_margin_deg"] - 0.5, (label, row)


def test_a_gain_margin_at_zero_frequency_is_kept():
    """L(0) real and negative is a phase crossover at w = 0 (python-control reports it): L = -0.5/(s + 1) has a gain
    margin of 2 (6 dB), not none."""
    result = loop_margins(ct.ss(ct.tf([-0.5], [1.0, 1.0])))
    assert result.gain_high == pytest.approx(2.0) and result.gain_low == math.inf
