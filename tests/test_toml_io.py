"""The TOML writer (tomli-w behind a header and an atomic write) round-trips what it writes (property test)."""

from __future__ import annotations

import math
import tomllib

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from jsb_npc.toml_io import dumps_toml, read_toml, write_toml

keys = st.from_regex(r"[a-z][a-z0-9_]{0,10}", fullmatch=True)
scalars = st.one_of(st.booleans(), st.integers(-10**9, 10**9), st.floats(allow_nan=False),
                    st.text(st.characters(blacklist_categories=("Cs",)), max_size=20))
values = st.one_of(scalars, st.lists(st.floats(allow_nan=False, allow_infinity=False), max_size=4),
                   st.lists(st.lists(st.integers(-5, 5), max_size=3), max_size=3))


@pytest.mark.slow
@settings(max_examples=200, deadline=None)
@given(st.dictionaries(keys, values, max_size=5), st.dictionaries(keys, st.dictionaries(keys, values, max_size=4), max_size=3))
def test_round_trip(top, tables):
    data = {**top, **{f"t_{k}": v for k, v in tables.items()}}
    assert tomllib.loads(dumps_toml(data, header="a\nb")) == data


def test_floats_round_trip_bit_for_bit():
    values = [0.1, 1e-300, 5e-324, 1.7976931348623157e308, -0.0, math.pi, float("inf")]
    back = tomllib.loads(dumps_toml({"v": values}))["v"]
    assert [v.hex() for v in back] == [v.hex() for v in values]


def test_a_failed_write_leaves_the_old_file_whole_and_no_temporary_file(tmp_path, monkeypatch):
    import os

    write_toml(tmp_path / "a.toml", {"x": 1.5})
    assert read_toml(tmp_path / "a.toml") == {"x": 1.5}

    def crash(src, dst):  # the process dies between writing the temporary file and the rename
        raise OSError("simulated crash")

    monkeypatch.setattr(os, "replace", crash)
    with pytest.raises(OSError, match="simulated crash"):
        write_toml(tmp_path / "a.toml", {"x": 2.5, "long": "y" * 100_000})
    monkeypatch.undo()
    assert read_toml(tmp_path / "a.toml") == {"x": 1.5}
    assert [p.name for p in tmp_path.iterdir()] == ["a.toml"]


def test_control_characters_are_escaped_and_read_back():
    data = {"name": "a\x01b\rc\x7fd\ne\u0085"}
    assert tomllib.loads(dumps_toml(data)) == data
