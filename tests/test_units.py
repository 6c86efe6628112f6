"""Unit conversions at the edges (torquedrag.units) against the defining hand values."""
from __future__ import annotations

import pytest

from torquedrag import units as U

# hand values (definitions): 1 ft = 0.3048 m, 1 in = 0.0254 m, 1 lbf = 4.4482216152605 N,
# 1 ppg = 119.826427 kg/m3, 1 ft lbf = 1.3558179483 N m, 1 lbf/ft = 14.593902937 N/m
HAND = {"FT": 0.3048, "INCH": 0.0254, "KLBF": 4448.2216, "LBF_FT": 1.3558179, "LBF_PER_FT": 14.5939,
        "PPG": 119.826, "PSI": 6894.757}


@pytest.mark.parametrize("name", list(HAND))
def test_constants_match_hand_values(name):
    assert getattr(U, name) == pytest.approx(HAND[name], rel=5e-6)


@pytest.mark.parametrize("text, kind, default, si", [
    ("50000", "force", "N", 50000.0),
    ("50klbf", "force", "N", 50 * 4448.2216152605),
    ("50 kN", "force", "N", 5e4),
    ("12000ft", "length", "m", 12000 * 0.3048),
    ("8.5in", "length", "m", 8.5 * 0.0254),
    ("8kft.lbf", "torque", "Nm", 8000 * 1.3558179483314004),
    ("2500 ft.lbf", "torque", "Nm", 2500 * 1.3558179483314004),
    ("60ft/h", "speed", "m/h", 60 * 0.3048 / 3600),
    ("20", "speed", "m/h", 20 / 3600),
    ("-1e5", "force", "N", -1e5),
])
def test_parse_quantity(text, kind, default, si):
    assert U.parse_quantity(text, kind, default) == pytest.approx(si, rel=1e-12)


@pytest.mark.parametrize("text", ["", "abc", "5 parsecs", "1e999", "5klbf extra"])
def test_parse_quantity_rejects(text):
    with pytest.raises(ValueError):
        U.parse_quantity(text, "force", "N")


def test_to_field_units_renames_and_converts():
    d = {"hookload_N": 4448.2216152605e3, "surface_torque_Nm": 1355.8179483314004, "bit_depth_m": 3048.0,
         "max_contact_force_N_per_m": 14.593902937206364, "operation": "trip_out", "lock_up": False,
         "nu": None, "buckling": {"helical": [[304.8, 609.6]]}, "rpm": 60.0}
    f = U.to_field_units(d)
    assert f["hookload_klbf"] == pytest.approx(1000.0, rel=1e-12)
    assert f["surface_torque_kft_lbf"] == pytest.approx(1.0, rel=1e-12)  # 1355.8 N m = 1000 ft lbf
    assert f["bit_depth_ft"] == pytest.approx(10000.0, rel=1e-12)
    assert f["max_contact_force_lbf_per_ft"] == pytest.approx(1.0, rel=1e-12)
    assert f["buckling_md_ft"]["helical"] == [pytest.approx([1000.0, 2000.0], rel=1e-12)]
    assert f["operation"] == "trip_out" and f["lock_up"] is False and f["nu"] is None and f["rpm"] == 60.0
    assert not any(k.endswith(("_N", "_m", "_Nm")) for k in f)


from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402


@settings(max_examples=200, deadline=None)
@given(x=st.floats(-1e9, 1e9, allow_nan=False), kind=st.sampled_from(sorted(U.CLI_UNITS)), data=st.data(),
       space=st.sampled_from(["", " "]))
def test_parse_quantity_is_number_times_factor(x, kind, data, space):
    unit = data.draw(st.sampled_from(sorted(U.CLI_UNITS[kind])))
    assert U.parse_quantity(f"{x!r}{space}{unit}", kind, unit) == pytest.approx(x * U.CLI_UNITS[kind][unit], rel=1e-15)
    assert U.parse_quantity(repr(x), kind, unit) == pytest.approx(x * U.CLI_UNITS[kind][unit], rel=1e-15)
