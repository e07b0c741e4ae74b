"""Scenario files: every shipped case parses, the resolved form round-trips, bad input names its key."""

from __future__ import annotations

import pytest

from jsb_npc.scenario import PAPER_CASES, case_names, load_case
from jsb_npc.scenario import ScenarioError, apply_overrides, load_scenario, parse_scenario
from jsb_npc.toml_io import dumps_toml
import tomllib


def minimal(**top):
    raw = {"name": "t", "command": {"schedule": [[0.0, [10.0, 0.0, 20.0]]]}}
    raw.update(top)
    return raw


def test_all_paper_cases_ship_and_parse():
    assert set(PAPER_CASES) <= set(case_names())
    for name in PAPER_CASES:
        scenario = load_case(name)
        assert scenario.name == name


@pytest.mark.parametrize("name", PAPER_CASES)
def test_resolved_round_trip(name):
    scenario = load_case(name)
    text = dumps_toml(scenario.to_dict())
    assert parse_scenario(tomllib.loads(text)) == scenario


def test_defaults_are_the_papers():
    s = parse_scenario(minimal())
    assert s.controller.h == 0.1 and s.controller.q == (100.0,) * 3 and s.controller.r == (1.0,) * 3
    assert s.controller.k == ((5.0, 10.0),) * 3 and s.command.lambda_c == 3.5 and s.duration_s == 10.0
    assert s.timing.plant_dt_s == 0.001 == s.timing.control_dt_s


@pytest.mark.parametrize("raw, message", [
    (minimal(colour="red"), "unknown key 'colour'"),
    (minimal(plant={"modle": "paper"}), "unknown key 'plant.modle'"),
    (minimal(plant={"model": "xplane"}), "plant.model: 'xplane' is not allowed; allowed: paper, jsbsim, jsbsim-full"),
    (minimal(controller={"h": 0.0}), "controller.h: must be positive"),
    (minimal(controller={"h": "fast"}), "controller.h: expected a number"),
    (minimal(controller={"q0": -1.0}), "controller.q0: must be positive definite"),
    (minimal(controller={"r": [1.0, 0.0, 1.0]}), "controller.r: must be positive definite"),
    (minimal(controller={"q0": 1.0, "q": [1.0, 1.0, 1.0]}), "give q0 or q, not both"),
    (minimal(controller={"k1": -10.0}), "not Hurwitz"),
    (minimal(controller={"k0": [5.0, 5.0]}), "controller.k0: expected 3 values"),
    (minimal(controller={"limit_mode": "soft"}), "controller.limit_mode: 'soft' is not allowed; allowed: clip, exact"),
    (minimal(controller={"limits_deg": {"flaps": 10.0}}), "unknown key 'controller.limits_deg.flaps'"),
    (minimal(outputs=["theta", "gamma", "phi"]), "outputs[1]: 'gamma' is not allowed"),
    (minimal(initial={"theta": 3.0}), "unknown key 'initial.theta'; allowed here: p_dps"),
    (minimal(command={"schedule": [[1.0, [1.0, 0.0]]]}), "command.schedule[0]: expected 3 values"),
    (minimal(command={"schedule": [[1.0, [0, 0, 0]], [0.5, [0, 0, 0]]]}), "start times must increase"),
    (minimal(duration_s=-1), "duration_s: must be positive"),
    ({"command": {"schedule": [[0.0, [0, 0, 0]]]}}, "name: missing"),
])
def test_bad_input_names_the_key(raw, message):
    with pytest.raises(ScenarioError) as info:
        parse_scenario(raw)
    assert message in str(info.value)
    assert "\n" not in str(info.value)


def test_overrides_parse_toml_and_bare_words():
    raw = apply_overrides(minimal(controller={"q0": 100.0}), [
        "controller.q0=10", "plant.flight_condition=FC1", "command.schedule=[[0,[20,0,-60]],[3,[0,0,0]]]",
        "duration_s=5"])
    s = parse_scenario(raw)
    assert s.controller.q == (10.0,) * 3
    assert s.plant.flight_condition == "FC1"
    assert s.command.schedule == ((0.0, (20.0, 0.0, -60.0)), (3.0, (0.0, 0.0, 0.0)))
    assert s.duration_s == 5.0


def test_override_of_one_of_an_exclusive_pair_replaces_the_other():
    resolved = parse_scenario(minimal()).to_dict()  # has controller.q as a list
    s = parse_scenario(apply_overrides(resolved, ["controller.q0=3"]))
    assert s.controller.q == (3.0,) * 3


def test_override_errors():
    with pytest.raises(ScenarioError, match="expected key=value"):
        apply_overrides(minimal(), ["controller.q0"])
    with pytest.raises(ScenarioError, match="unknown section 'controler'"):
        apply_overrides(minimal(), ["controler.q0=1"])


def test_missing_file_and_bad_toml(tmp_path):
    with pytest.raises(ScenarioError, match="does not exist"):
        load_scenario(tmp_path / "nope.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("name = \n")
    with pytest.raises(ScenarioError, match="cannot read it"):
        load_scenario(bad)
    utf16 = tmp_path / "utf16.toml"
    utf16.write_bytes(b"\xff\xfen\x00a\x00")
    with pytest.raises(ScenarioError, match=r": not UTF-8 text \(byte 0xff at byte offset 0, line 1\)"):
        load_scenario(utf16)


def test_a_file_not_in_utf_8_says_so_and_where(tmp_path):
    """A Latin-1 file gave "cannot read it (UnicodeDecodeError: 'utf-8' codec can't decode byte 0xe9 ...)": a
    Python exception's name, not what is wrong with the file."""
    latin = tmp_path / "latin.toml"
    latin.write_bytes('name = "x"\ndescription = "café"\n'.encode("latin-1"))
    with pytest.raises(ScenarioError) as caught:
        load_scenario(latin)
    offset = latin.read_bytes().index(b"\xe9")
    assert f"not UTF-8 text (byte 0xe9 at byte offset {offset}, line 2)" in str(caught.value)
    assert "Error" not in str(caught.value) and "codec" not in str(caught.value)


@pytest.mark.parametrize("from_s", [10.0, 20.0])
def test_a_tracking_start_at_or_past_the_end_is_refused(from_s):
    """`--set tracking.from_s=20` on a 10-s run ended `ok` with the tracking rule never applied."""
    with pytest.raises(ScenarioError, match=f"^tracking.from_s: {from_s:g} s is at or past the run's end "
                                            r"\(duration_s = 10 s\)") as caught:
        parse_scenario(minimal(duration_s=10.0, tracking={"from_s": from_s}))
    assert "\n" not in str(caught.value)
    assert parse_scenario(minimal(duration_s=10.0, tracking={"from_s": 9.5})).tracking.from_s == 9.5
    default = parse_scenario(minimal(duration_s=0.5))  # the default 1 s on a shorter run (a test's, a study's)
    assert parse_scenario(default.to_dict()).tracking.from_s > default.duration_s


def test_a_key_set_twice_is_named_and_a_byte_order_mark_is_read_past(tmp_path):
    """tomllib says "Cannot overwrite a value (at line 5, column 19)": the key was not named. A UTF-8 byte order
    mark (written by some editors) made "Invalid statement (at line 1, column 1)"; the file is that without it."""
    text = dumps_toml(minimal(duration_s=0.5, timing={"plant_dt_s": 0.001}))
    twice = tmp_path / "twice.toml"
    twice.write_text(text + "plant_dt_s = 0.002\n")  # under [timing], the last table
    with pytest.raises(ScenarioError) as caught:
        load_scenario(twice)
    message = str(caught.value)
    assert "\n" not in message and "'" + str(twice) + "'" in message
    assert "the key timing.plant_dt_s is set twice" in message and f"line {len(text.splitlines()) + 1}," in message
    table = tmp_path / "table.toml"
    table.write_text(text + "[timing]\ncontrol_dt_s = 0.002\n")
    with pytest.raises(ScenarioError, match=r"the table \[timing\] is declared twice"):
        load_scenario(table)
    plain, marked = tmp_path / "plain.toml", tmp_path / "marked.toml"
    plain.write_text(text)
    marked.write_bytes(b"\xef\xbb\xbf" + text.encode())
    assert load_scenario(marked) == load_scenario(plain)


@pytest.mark.parametrize("dt", ["1e-300", "5e-324"])
def test_a_tiny_plant_step_is_one_short_line(dt):
    """A plant step of 1e-300 s printed its 10^299 steps with every digit (544 characters); one of 5e-324 s made a
    ratio past every float and an OverflowError's traceback."""
    import re

    with pytest.raises(ScenarioError) as caught:
        load_case("A1.2").with_overrides([f"timing.plant_dt_s={dt}", "duration_s=0.2"])
    message = str(caught.value)
    assert len(message) < 250 and f"timing.plant_dt_s={dt}" in message, message
    shown = re.search(r"is ([0-9.e+]+) plant steps", message)
    if shown:  # the count as a number still: duration over the step
        assert float(shown[1]) == pytest.approx(0.2 / float(dt), rel=1e-2)
