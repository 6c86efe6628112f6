"""Tests of the well-path file readers (torquedrag.geometry.io).

Every bad file must give exactly one InputError whose one-line message names the file (and
line), the field and the value; good files must convert to SI exactly as the unit factors
in torquedrag.units say (checked against hand-computed numbers).
"""
from __future__ import annotations

import math
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from torquedrag.errors import InputError
from torquedrag.geometry.io import (
    SurveyWarning,
    read_distortion_csv,
    read_survey,
    read_survey_csv,
    read_witsml_trajectory,
    read_xyz_csv,
    write_survey_csv,
)
from torquedrag.geometry.survey import Survey
from torquedrag.plausibility import ImplausibleInputError

DATA = Path(__file__).parent / "data"
SCENARIO = Path(__file__).parents[1] / "scenarios" / "real" / "survey_vertical_top.csv"
FT = 0.3048                 # international foot [m], by definition
USFT = 1200.0 / 3937.0      # US survey foot [m], by definition
DEG = math.pi / 180.0
HEADER = "md_m,inc_deg,azi_deg\n"
GOOD_ROWS = "0,0,0\n30,1,10\n60,2,20\n"

FUZZ = settings(max_examples=200, deadline=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])


def write(tmp_path: Path, text, name="s.csv") -> Path:
    p = tmp_path / name
    if isinstance(text, bytes):
        p.write_bytes(text)
    else:
        p.write_text(text, encoding="utf-8")
    return p


def bad(reader, path, *needles, **kw) -> InputError:
    """Call reader, require exactly one clean InputError whose message holds every needle."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SurveyWarning)
        with pytest.raises(InputError) as ei:
            reader(path, **kw)
    e = ei.value
    msg = str(e)
    assert type(e) is InputError
    assert "\n" not in msg, msg
    assert e.__context__ is None or e.__suppress_context__, "error must not chain another exception"
    assert str(path) in e.where, msg
    for n in needles:
        assert n in msg, f"{n!r} not in {msg!r}"
    return e


# --------------------------------------------------------------------------- file-level problems

ALL_READERS = [read_survey_csv, read_xyz_csv, read_distortion_csv, read_witsml_trajectory, read_survey]


@pytest.mark.parametrize("reader", ALL_READERS)
def test_missing_file(tmp_path, reader):
    bad(reader, tmp_path / "nope.csv", "file not found")


@pytest.mark.parametrize("reader", ALL_READERS)
def test_directory_instead_of_file(tmp_path, reader):
    bad(reader, tmp_path, "is a directory")


@pytest.mark.parametrize("reader", ALL_READERS)
@pytest.mark.parametrize("content", [b"", b"   \n\n\t\n"])
def test_empty_file(tmp_path, reader, content):
    bad(reader, write(tmp_path, content), "empty")


@pytest.mark.parametrize("reader", [read_survey_csv, read_xyz_csv, read_distortion_csv])
def test_binary_junk(tmp_path, reader):
    junk = bytes(range(256)) * 4
    bad(reader, write(tmp_path, junk), "binary")


def test_undecodable_bytes_name_the_line(tmp_path):
    p = write(tmp_path, b"md_m,inc_deg,azi_deg\n0,0,0\n30,1,\xe9\xff\n")
    e = bad(read_survey_csv, p, "UTF-8")
    assert e.where.endswith(":3")


def test_control_characters_are_binary(tmp_path):
    p = write(tmp_path, "md_m,inc_deg,azi_deg\n0,0,0\n30,\x01,0\n")
    e = bad(read_survey_csv, p, "binary")
    assert e.where.endswith(":3")


def test_binary_junk_witsml(tmp_path):
    bad(read_witsml_trajectory, write(tmp_path, bytes(range(256)) * 4, "t.xml"), "not well-formed")


def test_only_comments(tmp_path):
    bad(read_survey_csv, write(tmp_path, "# just a comment\n\n# another\n"), "header")


# --------------------------------------------------------------------------- survey CSV: structure

def test_header_only(tmp_path):
    e = bad(read_survey_csv, write(tmp_path, "# c\n" + HEADER), "no data rows")
    assert e.where.endswith(":2")


def test_one_station_is_not_a_survey(tmp_path):
    e = bad(read_survey_csv, write(tmp_path, HEADER + "100,0,0\n"), "at least two")
    assert e.where.endswith(":2")


def test_missing_column_lists_found_and_expected(tmp_path):
    e = bad(read_survey_csv, write(tmp_path, "md_m,inc_deg,tvd_m\n0,0,0\n30,1,30\n"),
            "missing column(s) azi", "'md_m', 'inc_deg', 'tvd_m'", "azi_deg|azi_rad")
    assert e.field == "header" and e.where.endswith(":1")


def test_misnamed_column(tmp_path):
    bad(read_survey_csv, write(tmp_path, "depth_m,inc_deg,azi_deg\n0,0,0\n30,1,30\n"),
        "missing column(s) md", "'depth_m'", "md_m|md_ft")


def test_headerless_file_is_reported(tmp_path):
    bad(read_survey_csv, write(tmp_path, "0,0,0\n30,1,30\n"), "missing column(s)", "first non-comment line")


def test_md_without_unit_is_an_error(tmp_path):
    bad(read_survey_csv, write(tmp_path, "MD,Inc,Azi\n0,0,0\n30,1,30\n"), "no unit", "md_m or md_ft")


def test_unknown_unit(tmp_path):
    bad(read_survey_csv, write(tmp_path, "MD [km],Inc,Azi\n0,0,0\n3,1,30\n"), "'km'", "m, ft, usft")


def test_angle_unit_on_md_is_rejected(tmp_path):
    bad(read_survey_csv, write(tmp_path, "MD [deg],Inc,Azi\n0,0,0\n3,1,30\n"), "unknown length unit")


def test_two_md_columns_are_ambiguous(tmp_path):
    bad(read_survey_csv, write(tmp_path, "md_m,inc_deg,azi_deg,md_ft\n0,0,0,0\n30,1,3,98.4\n"), "two columns give md")


def test_text_in_number_names_line_and_column(tmp_path):
    e = bad(read_survey_csv, write(tmp_path, HEADER + "0,0,0\n# c\n30,abc,10\n"),
            "column 2 'inc_deg'", "'abc'", "expected a number")
    assert e.where.endswith(":4")


def test_decimal_comma_hint(tmp_path):
    bad(read_survey_csv, write(tmp_path, "md_m;inc_deg;azi_deg\n0;0;0\n30,5;1;10\n"), "decimal separator")


def test_empty_cell(tmp_path):
    e = bad(read_survey_csv, write(tmp_path, HEADER + "0,0,0\n30,,10\n"), "missing value")
    assert e.where.endswith(":3")


@pytest.mark.parametrize("token", ["NaN", "nan", "inf", "-Infinity", "1e999"])
def test_nan_inf(tmp_path, token):
    e = bad(read_survey_csv, write(tmp_path, HEADER + f"0,0,0\n30,1,{token}\n"), "finite")
    assert e.where.endswith(":3") and "azi_deg" in e.field


def test_md_not_increasing(tmp_path):
    e = bad(read_survey_csv, write(tmp_path, HEADER + "0,0,0\n60,1,10\n30,2,20\n"),
            "increase strictly", "line 3", "sort by MD")
    assert e.where.endswith(":4")


def test_duplicate_station(tmp_path):
    e = bad(read_survey_csv, write(tmp_path, HEADER + "0,0,0\n30,1,10\n30,1,10\n"), "duplicate station", "line 3")
    assert e.where.endswith(":4")


def test_negative_md(tmp_path):
    bad(read_survey_csv, write(tmp_path, HEADER + "-5,0,0\n30,1,10\n"), "MD >= 0")


@pytest.mark.parametrize("inc, unit", [("180.5", "deg"), ("-1", "deg"), ("3.2", "rad")])
def test_inclination_out_of_range(tmp_path, inc, unit):
    p = write(tmp_path, f"md_m,inc_{unit},azi_deg\n0,0,0\n30,{inc},10\n")
    e = bad(read_survey_csv, p, "[0, 180] deg", inc)
    assert e.where.endswith(":3")


def test_inclination_limits_are_allowed(tmp_path):
    s = read_survey_csv(write(tmp_path, HEADER + "0,0,0\n3000,180,0\n"))
    assert s.inc_rad[-1] == math.pi  # 180 deg is exactly pi after conversion


def test_inclination_rounded_just_past_pi_is_clipped(tmp_path):
    # 3.14159265359 rad is pi rounded to 11 decimals (2e-13 rad above pi): a rounding artefact, not bad data
    s = read_survey_csv(write(tmp_path, "md_m,inc_rad,azi_rad\n0,0,0\n3000,3.14159265359,0\n"))
    assert s.inc_rad[-1] == math.pi


def test_azimuth_is_wrapped_not_rejected(tmp_path):
    s = read_survey_csv(write(tmp_path, HEADER + "0,5,-10\n30,5,370\n60,5,360\n90,5,-360\n120,5,725\n"))
    # hand values: -10 -> 350, 370 -> 10, 360 -> 0, -360 -> 0, 725 -> 5 (deg)
    assert np.allclose(np.degrees(s.azi_rad), [350, 10, 0, 0, 5], atol=1e-9)
    assert ((s.azi_rad >= 0) & (s.azi_rad < 2 * math.pi)).all()


def test_las_null_azimuth_is_rejected(tmp_path):
    bad(read_survey_csv, write(tmp_path, HEADER + "0,0,0\n30,1,-999.25\n"), "LAS null")


@pytest.mark.parametrize("row", ["30,1", "30,1,10,5", "30"])
def test_wrong_number_of_fields(tmp_path, row):
    e = bad(read_survey_csv, write(tmp_path, HEADER + f"0,0,0\n{row}\n"), "field(s); expected 3")
    assert e.where.endswith(":3")


def test_xml_given_to_csv_reader(tmp_path):
    bad(read_survey_csv, write(tmp_path, "<?xml version='1.0'?><trajectorys/>\n"), "looks like XML")


# --------------------------------------------------------------------------- survey CSV: good inputs

def test_feet_and_radians_are_converted(tmp_path):
    s = read_survey_csv(write(tmp_path, "md_ft,inc_rad,azi_rad\n0,0,0\n100,0.1,1\n1000,0.5,7\n"))
    # hand values: 100 ft = 30.48 m, 1000 ft = 304.8 m; 7 rad wraps to 7 - 2 pi
    assert np.allclose(s.md_m, [0.0, 30.48, 304.8], rtol=1e-15)
    assert np.allclose(s.inc_rad, [0.0, 0.1, 0.5], rtol=1e-15)
    assert np.allclose(s.azi_rad, [0.0, 1.0, 7.0 - 2 * math.pi], rtol=1e-14)


@pytest.mark.parametrize("md, inc, azi, md_factor, ang_factor", [
    ("MD [ft]", "Inc", "Azimuth (deg)", FT, DEG),
    ("Measured Depth (m)", "Inclination (deg)", "Azi", 1.0, DEG),
    ("md_usft", "INCL", "AZIM", USFT, DEG),
    ("MD_ft", "Incl [rad]", "Azimuth [rad]", FT, 1.0),
    ("MD (US ft)", "inc (°)", "azi (degrees)", USFT, DEG),
    ("md m", "inc deg", "az", 1.0, DEG),
])
@pytest.mark.filterwarnings("ignore::torquedrag.geometry.io.SurveyWarning")  # 1 rad over 100 ft is a big dogleg
def test_header_variants(tmp_path, md, inc, azi, md_factor, ang_factor):
    # the same numbers under degree and radian headers: small degree values look like radians
    # (check survey_units) and radians are big doglegs (survey_dogleg): both accepted here
    p = write(tmp_path, f'"{md}","{inc}",TVD [m],"{azi}",DLS (deg/30m)\n0,0,0,0,0\n100,1,99,2,0\n250,1.5,240,3,0\n')
    s = read_survey_csv(p, accept_implausible="all")
    assert np.allclose(s.md_m, np.array([0, 100, 250]) * md_factor, rtol=1e-15)
    assert np.allclose(s.inc_rad, np.array([0, 1, 1.5]) * ang_factor, rtol=1e-15)
    assert np.allclose(s.azi_rad, np.array([0, 2, 3]) * ang_factor, rtol=1e-15)


def test_vendor_export_header_with_spaces_and_grid_azimuth(tmp_path):
    head = "Measured Depth ( ft ),Inclination ( deg ),Azimuth Grid ( deg ),TVD ( ft ),DLS ( deg/100 ft ),Northing ( m )"
    s = read_survey_csv(write(tmp_path, head + "\n0,0,0,0,0,39998.4\n50,0.13,259.9,50,0.26,39998.5\n"))
    assert np.allclose(s.md_m, [0, 50 * FT]) and np.isclose(s.azi_rad[1], 259.9 * DEG)
    bad(read_survey_csv, write(tmp_path, "md_m,inc_deg,Azimuth True,Azimuth Grid\n0,0,0,0\n30,1,1,2\n", "b.csv"),
        "two columns give azi")


def test_map_northing_is_not_an_offset(tmp_path):
    bad(read_xyz_csv, write(tmp_path, "Northing [m],Easting [m],tvd_m\n39998,655701,0\n39999,655702,10\n"),
        "missing column(s) north, east")


@pytest.mark.parametrize("delim", [",", ";", "\t"])
def test_delimiters_comments_blank_lines_crlf(tmp_path, delim):
    rows = ["# well X", "", "md_m,inc_deg,azi_deg", "# tie-in", "0,0,0", "", "30,1,10", ",,", "60,2,20"]
    text = "\r\n".join(r.replace(",", delim) for r in rows) + "\r\n"
    s = read_survey_csv(write(tmp_path, text))
    assert np.array_equal(s.md_m, [0.0, 30.0, 60.0])
    assert np.allclose(np.degrees(s.azi_rad), [0, 10, 20])


def test_units_row_under_header(tmp_path):
    s = read_survey_csv(write(tmp_path, "MD,Inc,Azi,TVD\nft,deg,deg,ft\n0,0,0,0\n100,1,2,100\n"))
    assert np.allclose(s.md_m, [0.0, 30.48])  # 100 ft = 30.48 m
    s = read_survey_csv(write(tmp_path, "MD [ft],Inc,Azi\n(feet),[rad],\n0,0,0\n100,0.01,2\n", "b.csv"))
    assert np.allclose(s.md_m, [0.0, 30.48]) and np.isclose(s.inc_rad[1], 0.01)
    bad(read_survey_csv, write(tmp_path, "MD [ft],Inc,Azi\nm,deg,deg\n0,0,0\n100,1,2\n", "c.csv"),
        "already gives the unit")


def test_utf8_bom_and_utf16(tmp_path):
    text = "MD [m],Inc (°),Azi (°)\n0,0,0\n30,1,10\n"
    a = read_survey_csv(write(tmp_path, b"\xef\xbb\xbf" + text.encode(), "a.csv"))
    b = read_survey_csv(write(tmp_path, text.encode("utf-16"), "b.csv"))
    assert np.array_equal(a.md_m, b.md_m) and np.array_equal(a.inc_rad, b.inc_rad)


def test_trailing_delimiter_and_ignored_empty_column(tmp_path):
    s = read_survey_csv(write(tmp_path, "md_m,inc_deg,azi_deg,remark,\n0,0,0,,\n30,1,10,tie,\n"))
    assert len(s.md_m) == 2


def test_source_names_the_file(tmp_path):
    p = write(tmp_path, HEADER + GOOD_ROWS)
    assert read_survey_csv(p).source == str(p)


def test_round_trip_of_written_csv(tmp_path):
    md = np.array([0.0, 30.0, 61.5, 95.25, 400.0])
    inc = np.radians([0.0, 2.5, 7.75, 30.125, 89.9])
    azi = np.radians([0.0, 135.0, 359.5, 12.0, 200.0])
    s = Survey(md, inc, azi)
    p = write_survey_csv(s, tmp_path / "rt.csv", comment="round trip\nsecond line")
    assert p.read_text().startswith("# round trip\n# second line\nmd_m,inc_deg,azi_deg\n")
    r = read_survey_csv(p)
    assert np.array_equal(r.md_m, s.md_m)
    assert np.allclose(r.inc_rad, s.inc_rad, rtol=1e-15, atol=0)
    assert np.allclose(r.azi_rad, s.azi_rad, rtol=1e-15, atol=0)


# --------------------------------------------------------------------------- dogleg warnings

def test_absurd_dogleg_is_an_error_naming_file_interval_and_dls(tmp_path):
    p = write(tmp_path, HEADER + "0,0,0\n30,0,0\n60,40,0\n90,40,0\n")
    with pytest.raises(ImplausibleInputError) as ei:
        read_survey_csv(p)
    msg = str(ei.value)
    # hand value: inclination 0 -> 40 deg in the same vertical plane over 30 m = 40 deg/30 m
    assert f"{p}:3-4" in msg and "40.0 deg/30 m" in msg and "30.00 m and 60.00 m" in msg
    assert "survey_dogleg" in msg and "\n" not in msg
    # accepted: kept, only warned, with the same facts
    with pytest.warns(SurveyWarning) as rec:
        s = read_survey_csv(p, accept_implausible=["survey_dogleg"])
    assert len(s.md_m) == 4
    assert len(rec) == 1
    msg = str(rec[0].message)
    assert str(p) in msg and "40.0 deg/30 m" in msg and "30.00 m and 60.00 m" in msg
    assert f"{p}:3-4" in msg


def test_normal_survey_does_not_warn(tmp_path):
    with warnings.catch_warnings():
        warnings.simplefilter("error", SurveyWarning)
        read_survey_csv(DATA / "survey_witsml.csv")
        read_witsml_trajectory(DATA / "survey_witsml.xml")
        read_survey_csv(SCENARIO)


def test_dogleg_error_from_witsml_and_dispatch(tmp_path):
    xml = _witsml([("0", "0", "0"), ("30", "0", "0"), ("60", "45", "0")])
    p = write(tmp_path, xml, "t.xml")
    with pytest.raises(ImplausibleInputError, match="45.0 deg/30 m"):
        read_survey(p)
    with pytest.warns(SurveyWarning, match="45.0 deg/30 m"):
        read_survey(p, accept_implausible="all")


NS = "http://www.witsml.org/schemas/1series"


def _witsml(stations, md_uom="m", ang_uom="dega", ns=True, extra="") -> str:
    out = ['<?xml version="1.0" encoding="UTF-8"?>', extra,
           f'<trajectorys{f" xmlns={chr(34)}{NS}{chr(34)}" if ns else ""} version="1.4.1.1">',
           '<trajectory uid="T1">']
    for k, (md, inc, azi) in enumerate(stations):
        out.append(f'<trajectoryStation uid="S{k + 1}">'
                   f'<md uom="{md_uom}">{md}</md><incl uom="{ang_uom}">{inc}</incl><azi uom="{ang_uom}">{azi}</azi>'
                   '</trajectoryStation>')
    out += ["</trajectory>", "</trajectorys>"]
    return "\n".join(out) + "\n"


GOOD_STATIONS = [("0", "0", "0"), ("30", "1", "10"), ("60", "2", "20")]


def test_witsml_and_csv_fixture_give_identical_arrays():
    a = read_witsml_trajectory(DATA / "survey_witsml.xml")
    b = read_survey_csv(DATA / "survey_witsml.csv")
    assert len(a.md_m) == 20
    assert np.array_equal(a.md_m, b.md_m)
    assert np.array_equal(a.inc_rad, b.inc_rad)
    assert np.array_equal(a.azi_rad, b.azi_rad)
    # vertical top section, horizontal-ish end (fixture design)
    assert (a.inc_rad[a.md_m <= 400] == 0).all() and np.degrees(a.inc_rad[-1]) > 85


def test_read_survey_dispatches_on_suffix():
    assert np.array_equal(read_survey(DATA / "survey_witsml.xml").md_m, read_survey(DATA / "survey_witsml.csv").md_m)


def test_witsml_feet_and_radians(tmp_path):
    p = write(tmp_path, _witsml([("0", "0", "0"), ("100", "0.1", "1"), ("1000", "0.5", "7")], "ft", "rad"), "t.xml")
    s = read_witsml_trajectory(p)
    # hand values: 100 ft = 30.48 m, 1000 ft = 304.8 m, 7 rad wraps to 7 - 2 pi
    assert np.allclose(s.md_m, [0, 30.48, 304.8], rtol=1e-15)
    assert np.allclose(s.inc_rad, [0, 0.1, 0.5], rtol=1e-15)
    assert np.allclose(s.azi_rad, [0, 1, 7 - 2 * math.pi], rtol=1e-14)
    u = read_witsml_trajectory(write(tmp_path, _witsml([("0", "0", "0"), ("3937", "1", "1")], "ftUS"), "u.xml"))
    assert np.isclose(u.md_m[1], 1200.0, rtol=1e-15)  # 3937 US survey ft = 1200 m exactly


def test_witsml_without_namespace(tmp_path):
    a = read_witsml_trajectory(write(tmp_path, _witsml(GOOD_STATIONS, ns=False), "a.xml"))
    b = read_witsml_trajectory(write(tmp_path, _witsml(GOOD_STATIONS), "b.xml"))
    assert np.array_equal(a.md_m, b.md_m) and np.array_equal(a.azi_rad, b.azi_rad)


def test_witsml_unsorted_names_the_station(tmp_path):
    p = write(tmp_path, _witsml([("0", "0", "0"), ("60", "1", "10"), ("30", "2", "20")]), "t.xml")
    e = bad(read_witsml_trajectory, p, "uid='S3'", "sort by MD", "30 m")
    assert e.where.endswith(":7")  # station S3 starts on line 7 of the generated file


def test_witsml_duplicate_station(tmp_path):
    p = write(tmp_path, _witsml([("0", "0", "0"), ("30", "1", "10"), ("30", "1", "10")]), "t.xml")
    bad(read_witsml_trajectory, p, "duplicate station", "uid='S3'")


@pytest.mark.parametrize("xml, needle", [
    (_witsml(GOOD_STATIONS).replace('<md uom="m">30', '<md>30'), "missing unit"),
    (_witsml(GOOD_STATIONS, md_uom="furlong"), "'furlong'"),
    (_witsml(GOOD_STATIONS, ang_uom="Mrad"), "unknown unit"),
    (_witsml(GOOD_STATIONS).replace(">10</azi>", ">ten</azi>"), "'ten'"),
    (_witsml(GOOD_STATIONS).replace(">10</azi>", ">NaN</azi>"), "finite"),
    (_witsml(GOOD_STATIONS).replace(">10</azi>", "></azi>"), "missing value"),
    (_witsml(GOOD_STATIONS).replace('<incl uom="dega">2</incl>', ""), "<incl> missing"),
    (_witsml(GOOD_STATIONS).replace(">2</incl>", ">190</incl>"), "[0, 180] deg"),
    (_witsml(GOOD_STATIONS[:1]), "at least two"),
    (_witsml([]), "no <trajectoryStation>"),
    (_witsml(GOOD_STATIONS).replace("</trajectory>\n", "</trajectory><trajectory uid='T2'></trajectory>\n"),
     "more than one trajectory"),
    (_witsml(GOOD_STATIONS).replace("</trajectorys>", ""), "not well-formed"),
    (_witsml(GOOD_STATIONS).replace('<md uom="m">30</md>', '<md uom="m">30</md><md uom="m">31</md>'), "twice"),
    ("<?xml version='1.0'?><log><md uom='m'>1</md></log>", "not a WITSML trajectory"),
    (_witsml(GOOD_STATIONS).replace('encoding="UTF-8"', 'encoding="klingon"'), "cannot parse"),
    (_witsml(GOOD_STATIONS).replace(">10</azi>", ">&undefined;</azi>"), "not well-formed"),
])
def test_witsml_bad_inputs(tmp_path, xml, needle):
    bad(read_witsml_trajectory, write(tmp_path, xml, "t.xml"), needle)


BILLION_LAUGHS = """<?xml version="1.0"?>
<!DOCTYPE lolz [
 <!ENTITY lol "lol">
 <!ENTITY lol2 "&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;">
 <!ENTITY lol3 "&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;">
 <!ENTITY lol9 "&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;">
]>
<trajectorys><trajectory><trajectoryStation><md uom="m">&lol9;</md></trajectoryStation></trajectory></trajectorys>
"""


@pytest.mark.parametrize("xml", [
    BILLION_LAUGHS,
    '<?xml version="1.0"?>\n<!DOCTYPE t SYSTEM "file:///etc/passwd">\n<trajectorys/>',
    '<!DOCTYPE t [<!ENTITY x SYSTEM "file:///etc/passwd">]><trajectorys>&x;</trajectorys>',
    _witsml(GOOD_STATIONS, extra='<!DOCTYPE trajectorys [<!ENTITY e "30">]>'),
])
def test_witsml_rejects_doctype_and_entities(tmp_path, xml):
    e = bad(read_witsml_trajectory, write(tmp_path, xml, "t.xml"), "DOCTYPE")
    assert e.where.rsplit(":", 1)[-1].isdigit()


def test_witsml_utf16_file(tmp_path):
    xml = _witsml(GOOD_STATIONS).replace('encoding="UTF-8"', 'encoding="UTF-16"')
    s = read_witsml_trajectory(write(tmp_path, xml.encode("utf-16"), "t.xml"))
    assert np.array_equal(s.md_m, [0.0, 30.0, 60.0])


# --------------------------------------------------------------------------- XYZ and distortion tables

def test_xyz_read_feet_and_optional_md(tmp_path):
    t = read_xyz_csv(write(tmp_path, "north_ft,east_ft,tvd_ft,md_ft\n0,0,0,0\n10,0,100,100.5\n20,5,200,201\n"))
    # hand values: ft * 0.3048
    assert np.allclose(t.points_m, np.array([[0, 0, 0], [10, 0, 100], [20, 5, 200]]) * FT, rtol=1e-15)
    assert np.allclose(t.md_m, np.array([0, 100.5, 201]) * FT, rtol=1e-15)
    t2 = read_xyz_csv(write(tmp_path, "North [m],East [m],TVD [m]\n0,0,0\n1,2,3\n", "b.csv"))
    assert t2.md_m is None and np.array_equal(t2.tvd_m, [0.0, 3.0])


def test_xyz_bad_inputs(tmp_path):
    bad(read_xyz_csv, write(tmp_path, "north_m,east_m\n0,0\n1,1\n", "a.csv"), "missing column(s) tvd", "tvd_m|tvd_ft")
    e = bad(read_xyz_csv, write(tmp_path, "north_m,east_m,tvd_m\n0,0,0\n1,1,1\n1,1,1\n", "b.csv"), "repeats")
    assert e.where.endswith(":4")
    bad(read_xyz_csv, write(tmp_path, "north_m,east_m,tvd_m,md_m\n0,0,0,0\n1,1,1,5\n2,2,2,5\n", "c.csv"),
        "duplicate point")
    bad(read_xyz_csv, write(tmp_path, "north,east_m,tvd_m\n0,0,0\n1,1,1\n", "d.csv"), "north has no unit")
    bad(read_xyz_csv, write(tmp_path, "north_m,east_m,tvd_m\n0,0,0\n", "e.csv"), "at least two")


def test_distortion_read_scale_and_feet(tmp_path):
    d = read_distortion_csv(write(tmp_path, "md_ft,dnorth_ft,deast_ft,dtvd_ft\n0,0,0,0\n100,1,-1,0.5\n"), scale=2.5)
    assert d.scale == 2.5
    assert np.allclose(d.md_m, [0, 30.48]) and np.allclose(d.dnorth_m, [0, FT]) and np.allclose(d.deast_m, [0, -FT])
    assert np.allclose(d.dtvd_m, [0, 0.5 * FT])


def test_distortion_bad_inputs(tmp_path):
    bad(read_distortion_csv, write(tmp_path, "md_m,dnorth_m,deast_m,dtvd_m\n0,0,0,0\n0,1,1,1\n", "a.csv"), "duplicate")
    bad(read_distortion_csv, write(tmp_path, "md_m,dnorth_m,deast_m\n0,0,0\n1,1,1\n", "b.csv"),
        "missing column(s) dtvd")
    bad(read_distortion_csv, write(tmp_path, "md_m,dnorth_m,deast_m,dtvd_m\n0,0,0,0\n1,1,1,1\n", "c.csv"), "scale",
        scale=float("nan"))


# --------------------------------------------------------------------------- scenario file

def test_scenario_survey_vertical_top():
    s = read_survey_csv(SCENARIO)
    inc_deg = np.degrees(s.inc_rad)
    assert s.md_m[0] == 30.0 and np.allclose(np.diff(s.md_m[:-1]), 30.0)
    assert 3490 <= s.md_m[-1] <= 3510
    assert (inc_deg[s.md_m <= 600] == 0).all()                      # vertical top
    assert abs(np.median(inc_deg[s.md_m > 1400]) - 55) < 0.5        # tangent ~55 deg
    azi_deg = np.degrees(s.azi_rad[s.md_m > 700])
    assert (abs(azi_deg - 135) < 6).all()


# --------------------------------------------------------------------------- properties (hypothesis)

CSV_READERS = [read_survey_csv, read_xyz_csv, read_distortion_csv]


def _check_result(obj):
    """A reader that did not raise must have produced finite, valid arrays."""
    for name in ("md_m", "inc_rad", "azi_rad", "north_m", "east_m", "tvd_m", "dnorth_m", "deast_m", "dtvd_m"):
        a = getattr(obj, name, None)
        if a is not None:
            assert np.isfinite(a).all() and len(a) >= 2
    if isinstance(obj, Survey):
        assert (np.diff(obj.md_m) > 0).all() and obj.md_m[0] >= 0
        assert ((obj.inc_rad >= 0) & (obj.inc_rad <= math.pi)).all()
        assert ((obj.azi_rad >= 0) & (obj.azi_rad < 2 * math.pi)).all()


def _only_input_errors(path, readers):
    for reader in readers:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                res = reader(path)
            except InputError as e:
                assert "\n" not in str(e)
                continue
        _check_result(res)


@pytest.fixture(scope="module")
def scratch(tmp_path_factory):
    return tmp_path_factory.mktemp("fuzz")


@FUZZ
@given(data=st.binary(max_size=2000))
def test_random_bytes_give_only_input_errors(scratch, data):
    for name in ("f.csv", "f.xml"):
        p = write(scratch, data, name)
        _only_input_errors(p, CSV_READERS + [read_witsml_trajectory, read_survey])


_HEADERS = st.sampled_from(["md_m", "md_ft", "MD", "MD [ft]", "inc_deg", "Inc", "inc_rad", "azi_deg", "Azimuth",
                            "azi_rad", "north_m", "east_m", "tvd_m", "dnorth_m", "deast_m", "dtvd_m", "TVD [m]",
                            "md_usft", "Incl (deg)", "junk", "", "DLS", "MD (km)"])
_CELLS = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.floats(min_value=-1e4, max_value=1e4).map(lambda x: f"{x:.3f}"),
    st.integers(-1000, 5000).map(str),
    st.sampled_from(["", "NaN", "inf", "-inf", "abc", "1,5", "1e999", "-999.25", " 7 ", "\"3\"", "#", "0x10", "1_0"]),
)


@st.composite
def csv_like(draw):
    delim = draw(st.sampled_from([",", ";", "\t"]))
    lines = []
    if draw(st.booleans()):
        lines.append("# comment")
    lines.append(delim.join(draw(st.lists(_HEADERS, min_size=0, max_size=6))))
    for _ in range(draw(st.integers(0, 8))):
        kind = draw(st.integers(0, 9))
        if kind == 0:
            lines.append(draw(st.text(max_size=20)))
        elif kind == 1:
            lines.append("")
        else:
            lines.append(delim.join(draw(st.lists(_CELLS, min_size=0, max_size=6))))
    return "\n".join(lines) + draw(st.sampled_from(["", "\n", "\r\n"]))


_VALID_HEADERS = st.sampled_from([
    ["md_m", "inc_deg", "azi_deg"], ["MD [ft]", "Inc", "Azimuth", "TVD [ft]"], ["md_usft", "inc_rad", "azi_rad"],
    ["north_m", "east_m", "tvd_m"], ["north_ft", "east_ft", "tvd_ft", "md_ft"],
    ["md_m", "dnorth_m", "deast_m", "dtvd_m"], ["MD (m)", "dnorth (m)", "deast (m)", "dtvd (m)", "note"],
])
_JUNK = st.sampled_from(["", "NaN", "inf", "abc", "1,5", "1e999", "-999.25", "-5", "181", "400", "0", "1e308",
                         "5e-324", "-0", "\"7\"", "x\ty", "#"])


@st.composite
def mutated_valid_csv(draw):
    """A valid-looking table (first column increasing), then 0-3 random corruptions."""
    header = draw(_VALID_HEADERS)
    delim = draw(st.sampled_from([",", ";", "\t"]))
    n = draw(st.integers(0, 8))
    first = np.cumsum(draw(st.lists(st.floats(0, 300), min_size=n, max_size=n)))
    rows = [[f"{float(first[r]):.3f}"] + [f"{draw(st.floats(0, 180)):.2f}" for _ in header[1:]] for r in range(n)]
    for _ in range(draw(st.integers(0, 3))):
        if not rows:
            break
        r = draw(st.integers(0, len(rows) - 1))
        op = draw(st.integers(0, 4))
        if op == 0:
            rows[r][draw(st.integers(0, len(rows[r]) - 1))] = draw(_JUNK)
        elif op == 1:
            rows[r] = rows[r][:-1]
        elif op == 2:
            rows.insert(r, list(rows[r]))
        elif op == 3:
            rows[r], rows[0] = rows[0], rows[r]
        else:
            rows[r].append(draw(_JUNK))
    return "\n".join([delim.join(header)] + [delim.join(r) for r in rows]) + "\n"


@FUZZ
@given(text=st.one_of(csv_like(), mutated_valid_csv()))
def test_random_csv_like_text_gives_only_input_errors(scratch, text):
    _only_input_errors(write(scratch, text, "c.csv"), CSV_READERS + [read_survey])


_XML_TOKENS = st.sampled_from([
    "<trajectorys>", "</trajectorys>", f'<trajectorys xmlns="{NS}">', "<trajectory>", "</trajectory>",
    "<trajectoryStation uid='s'>", "</trajectoryStation>", "<md uom='m'>", "<md uom='ft'>", "<md>", "</md>",
    "<incl uom='dega'>", "<incl uom='rad'>", "</incl>", "<azi uom='dega'>", "<azi uom='x'>", "</azi>",
    "0", "30", "60.5", "-1", "181", "NaN", "1e999", "abc", " ", "\n", "&amp;", "&lt;", "<!DOCTYPE x>", "<!-- c -->",
])


@st.composite
def mutated_witsml(draw):
    """A valid WITSML trajectory, then 0-3 random slices of its text replaced by XML-ish tokens."""
    n = draw(st.integers(0, 6))
    md = np.cumsum(draw(st.lists(st.floats(0, 300), min_size=n, max_size=n)))
    stations = [(f"{float(m):.2f}", f"{draw(st.floats(0, 180)):.2f}", f"{draw(st.floats(-720, 720)):.2f}") for m in md]
    text = _witsml(stations, draw(st.sampled_from(["m", "ft", "ftUS"])), draw(st.sampled_from(["dega", "rad"])),
                   ns=draw(st.booleans()))
    for _ in range(draw(st.integers(0, 3))):
        i = draw(st.integers(0, len(text)))
        j = draw(st.integers(i, min(len(text), i + 12)))
        text = text[:i] + draw(_XML_TOKENS) + text[j:]
    return text


@FUZZ
@given(text=st.one_of(st.lists(_XML_TOKENS, max_size=60).map("".join), mutated_witsml()))
def test_random_xml_like_text_gives_only_input_errors(scratch, text):
    _only_input_errors(write(scratch, text, "x.xml"), [read_witsml_trajectory, read_survey])


@st.composite
def valid_surveys(draw):
    n = draw(st.integers(2, 30))
    md0 = draw(st.floats(0, 1000))
    steps = draw(st.lists(st.floats(0.01, 500), min_size=n - 1, max_size=n - 1))
    md = md0 + np.concatenate([[0.0], np.cumsum(steps)])
    inc = draw(st.lists(st.floats(0, 180), min_size=n, max_size=n))
    azi = draw(st.lists(st.floats(0, 359.99), min_size=n, max_size=n))
    return md, np.array(inc), np.array(azi)


@FUZZ
@given(survey=valid_surveys(), unit=st.sampled_from(["m", "ft"]))
def test_valid_random_surveys_round_trip_through_csv(scratch, survey, unit):
    md, inc_deg, azi_deg = survey
    assume((np.diff(md) > 0).all())  # guard: float cumsum must stay strictly increasing
    rows = "\n".join(f"{float(m)!r},{float(i)!r},{float(a)!r}" for m, i, a in zip(md, inc_deg, azi_deg))
    p = write(scratch, f"md_{unit},inc_deg,azi_deg\n{rows}\n", "rt.csv")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SurveyWarning)
        s = read_survey_csv(p, accept_implausible="all")  # random angles: any dogleg
        s2 = read_survey_csv(write_survey_csv(s, scratch / "rt2.csv"), accept_implausible="all")
    f = 1.0 if unit == "m" else FT
    assert np.array_equal(s.md_m, md * f)
    assert np.allclose(s.inc_rad, inc_deg * DEG, rtol=1e-15, atol=0)
    assert np.allclose(s.azi_rad, azi_deg * DEG, rtol=1e-15, atol=0)
    assert np.array_equal(s2.md_m, s.md_m)
    assert np.allclose(s2.inc_rad, s.inc_rad, rtol=1e-15, atol=0)
    # azimuth may round across 0/360 on the deg round trip: compare on the circle
    assert np.allclose(np.angle(np.exp(1j * (s2.azi_rad - s.azi_rad))), 0, atol=1e-14)
