"""Standard atmosphere against the tabulated conditions, and FC2 derived from FC1 (one source of truth)."""

from __future__ import annotations


import pytest

from jsb_npc.aircraft.atmosphere import standard_atmosphere
from jsb_npc.aircraft.data import aircraft_models_dir
from jsb_npc.aircraft.flight_condition import (DERIVATIVE_NAMES, QBAR_OVER_V_SCALED, QBAR_SCALED,
                                      FlightConditionError, derive_fc2, load_flight_condition)
from jsb_npc.toml_io import dumps_toml, read_toml

# aircraft-data.md, "Flight conditions (1976 standard atmosphere)"
TABLE = {
    "FC1": dict(altitude=20000.0, mach=0.9, a=1036.9, V=933.2, rho=0.0012673, qbar=551.8, g_over_V=0.03448),
    "FC2": dict(altitude=0.0, mach=0.7, a=1116.4, V=781.5, rho=0.0023769, qbar=725.8, g_over_V=0.04117),
}


@pytest.mark.parametrize("name", ["FC1", "FC2"])
def test_standard_atmosphere_matches_table(name):
    row = TABLE[name]
    air = standard_atmosphere(row["altitude"])
    assert air.sound_speed_fps == pytest.approx(row["a"], rel=1e-4)
    assert air.density_slug_ft3 == pytest.approx(row["rho"], rel=2e-4)
    fc = load_flight_condition(name)
    assert fc.V_fps == pytest.approx(row["V"], rel=1e-4)
    assert fc.qbar_psf == pytest.approx(row["qbar"], rel=2e-4)
    assert fc.g_over_V == pytest.approx(row["g_over_V"], rel=2e-4)


def test_atmosphere_rejects_out_of_range():
    with pytest.raises(ValueError, match="altitude_ft"):
        standard_atmosphere(-100.0)


def test_committed_fc2_equals_derivation(fc1, fc2):
    derived = derive_fc2(fc1)
    assert dict(fc2.derivatives) == dict(derived.derivatives)  # bit for bit
    assert (fc2.mach, fc2.altitude_ft, fc2.alpha0_rad, fc2.theta0_rad) == (derived.mach, derived.altitude_ft,
                                                                         derived.alpha0_rad, derived.theta0_rad)


def test_every_generated_file_is_what_the_generator_writes():
    """fc2.toml and the three JSBSim aircraft are generated from fc1.toml and airframe.toml (one source of truth)."""
    from jsb_npc.aircraft.generate import generated_files

    files = generated_files()
    assert {p.name for p in files} == {"fc2.toml", "npc_fc1.xml", "npc_fc2.xml", "npc_full.xml"}
    for path, text in files.items():
        assert path.read_text() == text, f"{path.name} is stale: run scripts/generate_aircraft.py"


def test_scaling_factors(fc1, fc2):
    k_qbar = fc2["l_beta"] / fc1["l_beta"]
    k_rate = fc2["l_p"] / fc1["l_p"]
    assert k_qbar == pytest.approx(1.315, abs=1e-3)
    assert k_rate == pytest.approx(1.571, abs=1e-3)
    for name in DERIVATIVE_NAMES:
        expected = k_qbar if name in QBAR_SCALED else k_rate if name in QBAR_OVER_V_SCALED else 1.0
        if fc1[name] != 0.0:
            assert fc2[name] / fc1[name] == pytest.approx(expected, rel=1e-12), name


def test_rescaling_to_own_condition_is_identity(fc1):
    same = fc1.rescaled("FC1", fc1.V_fps, fc1.qbar_psf)
    for name in DERIVATIVE_NAMES:
        assert same[name] == pytest.approx(fc1[name], rel=1e-14)


def test_data_files_carry_provenance():
    for name in ("fc1", "fc2"):
        data = read_toml(aircraft_models_dir() / f"{name}.toml")
        assert "RECONSTRUCTION" in data["provenance"]["status"]


def test_inertia_ratios_match_airframe(fc1):
    air = read_toml(aircraft_models_dir() / "airframe.toml")
    ix, iy, iz = air["ixx_slug_ft2"], air["iyy_slug_ft2"], air["izz_slug_ft2"]
    assert (iz - iy) / ix == pytest.approx(fc1["i1"], abs=2e-3)
    assert (iz - ix) / iy == pytest.approx(fc1["i2"], abs=2e-3)
    assert (iy - ix) / iz == pytest.approx(fc1["i3"], abs=2e-3)


def test_unknown_flight_condition_lists_the_shipped_ones():
    with pytest.raises(FlightConditionError, match=r"'FC9' is neither a shipped flight condition \(FC1, FC2, F16\)"):
        load_flight_condition("FC9")


@pytest.mark.parametrize("edit, words", [
    (lambda d: d.pop("mach"), "missing ['mach']"),
    (lambda d: d.update(colour="red"), "unknown ['colour']"),
    (lambda d: d["derivatives"].pop("l_p"), "derivatives missing ['l_p']"),
    (lambda d: d["derivatives"].update(l_p="fast"), "derivatives.l_p must be a finite number"),
    (lambda d: d.update(altitude_ft=1e6), "outside the modelled range"),
    (lambda d: d.update(name="../x"), "name '../x' must be"),
])
def test_a_flight_condition_file_is_checked_key_by_key(tmp_path, edit, words):
    data = read_toml(aircraft_models_dir() / "fc1.toml")
    edit(data)
    path = tmp_path / "mine.toml"
    path.write_text(dumps_toml(data))
    with pytest.raises(FlightConditionError) as info:
        load_flight_condition(str(path))
    assert words in str(info.value) and "\n" not in str(info.value)


def test_a_flight_condition_file_by_path_loads_the_same_numbers(tmp_path, fc1):
    path = tmp_path / "copy.toml"
    path.write_text((aircraft_models_dir() / "fc1.toml").read_text())
    assert load_flight_condition(str(path)).key == fc1.key
