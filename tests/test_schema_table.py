"""The scenario table is the one source: the parser takes exactly its keys, the dataclasses hold its defaults,
its plant-model rules refuse a key elsewhere, and the reference page has a row per key."""

from __future__ import annotations

import dataclasses
import os
import subprocess
import sys
from pathlib import Path

import pytest

from jsb_npc.plants.options import PLANT_MODELS
from jsb_npc.scenario import ScenarioError, parse_scenario
from jsb_npc.scenario.keys import to_toml
from jsb_npc.scenario.reference import markdown, section_markdown
from jsb_npc.scenario.schema import CommandSpec, ControllerSpec, PlantSpec, Scenario, TimingSpec, TrackingSpec
from jsb_npc.scenario.table import (COMMAND, CONTROLLER, PLANT, SECTION_TABLES, SECTIONS, TIMING, TOP, TRACKING,
                                    EXCLUSIVE)

ROOT = Path(__file__).resolve().parents[1]
#: values for the keys without a default (section, key: the parser needs one to take the key at all)
_GIVEN = {("", "name"): "t", ("controller", "q"): [1.0, 2.0, 3.0], ("controller", "r"): [1.0, 1.0, 1.0],
          ("controller", "k"): [[5.0, 10.0]] * 3, ("command", "schedule"): [[0.0, [10.0, 0.0, 20.0]]],
          ("reference", "e_max_deg"): [0.1, 0.1, 0.1], ("reference", "u_max_deg"): 1.0, ("reference", "source"): "paper",
          ("reference", "figure"): 2, ("reference", "group"): "nominal", ("plant", "aircraft"): "f16"}


def minimal(**top):
    raw = {"name": "t", "command": {"schedule": [[0.0, [10.0, 0.0, 20.0]]]}}
    raw.update(top)
    return raw


def _keys():
    return [(section, key) for section in SECTION_TABLES for key in section.keys]


def _on(model, **plant):
    """A [plant] table on `model` (with an aircraft on jsbsim-aircraft)."""
    return {"model": model, **({"aircraft": "f16"} if model == "jsbsim-aircraft" else {}), **plant}


def _raw_with(section, key, model):
    """A minimal scenario on `model` with `key` given at its default (or a value from _GIVEN; 0 for a state)."""
    value = _GIVEN.get((section.name, key.name), 0.0 if key.default is None else to_toml(key.default))
    raw = minimal(plant=_on(model))
    if key.name == "model" and section is PLANT:
        value = model
    if section.name:
        raw.setdefault(section.name, {})
        raw[section.name] = {**raw[section.name], key.name: value}
    else:
        raw[key.name] = value
    if section is CONTROLLER and key.name in ("q", "r", "k"):  # the general form alone
        raw["controller"] = {key.name: value}
    return raw


@pytest.mark.parametrize("section, key", _keys(), ids=lambda x: getattr(x, "name", None) or "top")
def test_every_table_key_parses_at_its_default_on_every_model_that_takes_it(section, key):
    for model in key.models:
        parse_scenario(_raw_with(section, key, model))


@pytest.mark.parametrize("section", SECTION_TABLES, ids=lambda s: s.name or "top")
def test_a_key_not_in_the_table_is_refused(section):
    raw = minimal(**({section.name: {"bogus": 1}} if section.name else {"bogus": 1}))
    with pytest.raises(ScenarioError, match="unknown key '" + (f"{section.name}." if section.name else "") + "bogus'; "
                       "allowed here: " + ", ".join(section.names)):
        parse_scenario(raw)


def test_the_sections_are_the_top_levels_tables():
    assert tuple(s.name for s in SECTION_TABLES[1:]) == SECTIONS == TOP.tables
    assert EXCLUSIVE["controller"] == {"q0": ("q",), "q": ("q0",), "r0": ("r",), "r": ("r0",), "k1": ("k",),
                                       "k0": ("k",), "k": ("k1", "k0")}


@pytest.mark.parametrize("spec, section", [(PlantSpec, PLANT), (TimingSpec, TIMING), (TrackingSpec, TRACKING)])
def test_dataclass_fields_are_the_table_keys_with_its_defaults(spec, section):
    assert [f.name for f in dataclasses.fields(spec)] == [k.name for k in section.keys]
    assert {f.name: getattr(spec(), f.name) for f in dataclasses.fields(spec)} == {k.name: k.default for k in section.keys}


def test_the_parsed_defaults_are_the_tables_and_the_dataclasses():
    s = parse_scenario(minimal())
    assert s.plant == PlantSpec() and s.timing == TimingSpec() and s.tracking == TrackingSpec()
    assert s.controller == ControllerSpec()
    assert (s.command.lambda_c, s.command.order) == (CommandSpec().lambda_c, CommandSpec().order) == \
        (COMMAND["lambda_c"].default, COMMAND["order"].default)
    assert s.controller.q == (CONTROLLER["q0"].default,) * 3 and s.controller.k == ((5.0, 10.0),) * 3
    assert (s.description, s.duration_s, s.seed, s.outputs) == tuple(TOP[k].default for k in
                                                                     ("description", "duration_s", "seed", "outputs"))
    assert Scenario.__dataclass_fields__["seed"].default == TOP["seed"].default


_RESTRICTED = [(key, model) for key in PLANT.keys for model in PLANT_MODELS if model not in key.models]
_SET = {"kinematics": "paper", "input_delay": "refresh", "throttle": "idle", "speed_offset_pct": 10.0, "stall": True,
        "aircraft": "f16", "aircraft_path": "/tmp", "controls": {"aileron": {"property": "fcs/aileron-pos-rad"}},
        "settings": {"fcs/x": 1.0}, "actuator_limits_deg": {"elevator": 20.0}, "actuator_rates_dps": {"elevator": 60.0},
        "actuator_lag_s": {"elevator": 0.05}, "derivative_scale": {"l_da": 1.2}, "turbulence": {"severity": "light"},
        "wind_fps": [5.0, 0.0, 0.0], "mass_scale": 1.1, "inertia_scale": {"iyy": 1.1}, "cg_offset_in": {"aft": 2.0},
        "gust": {"magnitude_fps": 5.0, "direction": [0, 0, 1]}}


def test_every_model_specific_key_has_a_value_to_set():
    assert {key.name for key, _ in _RESTRICTED} - {"wind_start"} == set(_SET)


@pytest.mark.parametrize("key, model", _RESTRICTED, ids=lambda x: getattr(x, "name", x))
def test_a_key_on_a_model_that_does_not_take_it_is_refused_in_one_line(key, model):
    if key.name == "wind_start":  # resolved to "step" without wind, and the wind itself is refused first
        pytest.skip("wind_start takes effect only with a wind")
    with pytest.raises(ScenarioError) as info:
        parse_scenario(minimal(plant=_on(model, **{key.name: _SET[key.name]})))
    message = str(info.value)
    assert message.startswith(f"plant.{key.name}: applies to ") and f"only (model is '{model}')" in message
    assert "\n" not in message


def test_the_reference_has_one_row_per_key():
    text = markdown()
    for section in SECTION_TABLES:
        rows = [line for line in section_markdown(section).splitlines()[2:]]
        assert [row.split(" | ")[0].removeprefix("| ") for row in rows] == [f"`{k.name}`" for k in section.keys]
    assert sum(line.startswith("| `") for line in text.splitlines()) == len(_keys())
    assert text.count("### ") == len(SECTION_TABLES)


@pytest.mark.slow
def test_mkdocs_builds_strict_with_the_generated_reference(tmp_path):
    mkdocs = Path(sys.executable).with_name("mkdocs")
    if not mkdocs.exists():
        pytest.skip("mkdocs is not installed (pip install -e '.[docs]')")
    done = subprocess.run([str(mkdocs), "build", "--strict", "-q", "-d", str(tmp_path / "site")], cwd=ROOT,
                          env={**os.environ, "NO_MKDOCS_2_WARNING": "1"}, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    page = (tmp_path / "site" / "scenarios" / "index.html").read_text()
    assert "<!-- scenario-keys -->" not in page and page.count("<code>speed_offset_pct</code>") >= 1
