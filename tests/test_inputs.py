"""Inputs an engineer gets wrong: plausibility errors (and accepting them), field-unit scenario keys,
field-unit output.  Hand conversions: 1 klbf = 4448.2216 N, 1 ft = 0.3048 m, 1 ppg = 119.826 kg/m3,
1 ft lbf = 1.3558179 N m, 1 lb/ft = 14.5939 N/m, 1 in = 0.0254 m."""
from __future__ import annotations

import json
import math
import warnings
from pathlib import Path

import numpy as np
import pytest

import torquedrag as td
from torquedrag.calibrate import calibrate, read_measured_csv
from torquedrag.cli import main
from torquedrag.errors import InputError
from torquedrag.geometry.io import SurveyWarning, read_survey_csv
from torquedrag.plausibility import ImplausibleInputError, ImplausibleWarning

ROOT = Path(__file__).resolve().parents[1]
HSURVEY = ROOT / "scenarios" / "horizontal" / "survey.csv"
SLANT = ROOT / "tests" / "data" / "sweep_slant.toml"
LAND = ROOT / "scenarios" / "real" / "land_well.toml"

SI_BODY = f"""
name = "units"
[trajectory]
kind = "survey"
file = "{HSURVEY.as_posix()}"
[[string.section]]
name = "dp"
od_m = 0.127
id_m = 0.10861
weight_N_per_m = 326.9
tool_joint_od_m = 0.1651
yield_strength_Pa = 9.30792e8
[fluid]
mud_density_kg_per_m3 = 1258.18
[hole]
diameter_m = 0.2159
shoe_md_m = 1524.0
[[friction.interval]]
top_md_m = 0.0
mu = 0.2
[[friction.interval]]
top_md_m = 1524.0
mu = 0.3
[operation]
type = "drill"
rpm = 60.0
weight_on_bit_N = 88964.4
torque_on_bit_Nm = 6779.09
[rig]
block_weight_N = 350000.0
max_torque_Nm = 5e4
[model]
ds_m = 10.0
"""


def scenario(tmp_path, body, name="s.toml"):
    p = tmp_path / name
    p.write_text(body)
    return p


def cli(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


# --------------------------------------------------------------------------- field-unit keys

FIELD_BODY = SI_BODY.replace("od_m = 0.127\n", "od_in = 5.0\n").replace("id_m = 0.10861\n", "id_in = 4.276\n") \
    .replace("weight_N_per_m = 326.9", "weight_lb_per_ft = 22.4").replace("tool_joint_od_m = 0.1651",
                                                                           "tool_joint_od_in = 6.5") \
    .replace("yield_strength_Pa = 9.30792e8", "yield_strength_psi = 135000.0") \
    .replace("mud_density_kg_per_m3 = 1258.18", "mud_density_ppg = 10.5").replace("diameter_m = 0.2159",
                                                                                  "diameter_in = 8.5") \
    .replace("shoe_md_m = 1524.0", "shoe_md_ft = 5000.0").replace("top_md_m = 1524.0", "top_md_ft = 5000.0") \
    .replace("weight_on_bit_N = 88964.4", "weight_on_bit_klbf = 20.0") \
    .replace("torque_on_bit_Nm = 6779.09", "torque_on_bit_kft_lbf = 5.0") \
    .replace("block_weight_N = 350000.0", "block_weight_klbf = 78.68") \
    .replace("max_torque_Nm = 5e4", "max_torque_ft_lbf = 36878.0").replace("ds_m = 10.0", "ds_ft = 32.8084")


def test_field_unit_keys_convert_by_hand_values(tmp_path):
    sc = td.load_scenario(scenario(tmp_path, FIELD_BODY))
    s = sc.string.sections[0]
    assert s.od_m == pytest.approx(5.0 * 0.0254, rel=1e-12)
    assert s.id_m == pytest.approx(4.276 * 0.0254, rel=1e-12)
    assert s.weight_N_per_m == pytest.approx(22.4 * 14.5939, rel=1e-5)
    assert s.tool_joint_od_m == pytest.approx(6.5 * 0.0254, rel=1e-12)
    assert s.yield_strength_Pa == pytest.approx(135000.0 * 6894.757, rel=1e-6)
    assert sc.fluid.mud_density_kg_per_m3 == pytest.approx(10.5 * 119.826, rel=1e-5)
    assert sc.hole.diameter_m == pytest.approx(8.5 * 0.0254, rel=1e-12)
    assert sc.hole.shoe_md_m == pytest.approx(5000 * 0.3048, rel=1e-12)
    assert sc.hole.friction.top_md_m == pytest.approx((0.0, 1524.0), rel=1e-12)
    assert sc.operation.weight_on_bit_N == pytest.approx(20.0 * 4448.2216, rel=1e-7)
    assert sc.operation.torque_on_bit_Nm == pytest.approx(5000 * 1.3558179, rel=1e-7)
    assert sc.block_weight_N == pytest.approx(78.68 * 4448.2216, rel=1e-7)
    assert sc.tables["rig_limits"]["max_torque_Nm"] == pytest.approx(36878.0 * 1.3558179, rel=1e-7)
    assert sc.model.ds_m == pytest.approx(10.0, rel=1e-6)


def test_field_and_si_scenarios_give_the_same_loads(tmp_path):
    # the SI file holds the hand-converted values (to ~6 digits): the loads agree to that
    a = td.solve(td.load_scenario(scenario(tmp_path, SI_BODY, "si.toml")), profiles=False)
    b = td.solve(td.load_scenario(scenario(tmp_path, FIELD_BODY, "field.toml")), profiles=False)
    assert b.hookload_N == pytest.approx(a.hookload_N, rel=1e-4)
    assert b.surface_torque_Nm == pytest.approx(a.surface_torque_Nm, rel=1e-4)


def test_two_keys_for_one_quantity_is_an_error(tmp_path):
    body = SI_BODY.replace("mud_density_kg_per_m3 = 1258.18", "mud_density_kg_per_m3 = 1258.18\nmud_density_ppg = 10.5")
    with pytest.raises(InputError, match="given twice") as e:
        td.load_scenario(scenario(tmp_path, body))
    assert "fluid.mud_density_ppg" in str(e.value)


def test_units_field_output_against_hand_conversions(tmp_path, capsys):
    p = str(scenario(tmp_path, SI_BODY))
    si = json.loads(cli(capsys, "solve", p, "--json")[1])
    code, out, err = cli(capsys, "solve", p, "--json", "--units", "field")
    assert code == 0, err
    f = json.loads(out)
    assert f["units"] == "field"
    assert f["hookload_klbf"] == pytest.approx(si["hookload_N"] / 4448.2216, rel=1e-8)
    assert f["surface_axial_force_klbf"] == pytest.approx(si["surface_axial_force_N"] / 4448.2216, rel=1e-8)
    assert f["surface_torque_kft_lbf"] == pytest.approx(si["surface_torque_Nm"] / 1355.8179, rel=1e-7)
    assert f["torque_on_bit_kft_lbf"] == pytest.approx(5.0, rel=1e-5)
    assert f["weight_on_bit_klbf"] == pytest.approx(20.0, rel=1e-5)
    assert f["bit_depth_ft"] == pytest.approx(si["bit_depth_m"] / 0.3048, rel=1e-12)
    assert f["total_md_ft"] == pytest.approx(si["total_md_m"] / 0.3048, rel=1e-12)
    assert f["max_contact_force_lbf_per_ft"] == pytest.approx(si["max_contact_force_N_per_m"] / 14.5939, rel=1e-5)
    assert "hookload_N" not in f and "bit_depth_m" not in f
    table = cli(capsys, "solve", p, "--units", "field")[1]
    assert f"{si['hookload_N'] / 4448.2216:.2f} klbf" in table
    assert f"{si['surface_torque_Nm'] / 1355.8179:.3f} kft·lbf" in table
    assert "ft MD" in table and " kN" not in table


def test_cli_values_with_units(tmp_path, capsys):
    p = str(scenario(tmp_path, SI_BODY))
    a = json.loads(cli(capsys, "solve", p, "--wob", "88964.43", "--tob", "6779.09", "--bit-depth", "3048", "--json")[1])
    b = json.loads(cli(capsys, "solve", p, "--wob", "20klbf", "--tob", "5kft.lbf", "--bit-depth", "10000ft",
                       "--json")[1])
    assert b["weight_on_bit_N"] == pytest.approx(20 * 4448.2216, rel=1e-7)
    assert b["bit_depth_m"] == pytest.approx(3048.0, rel=1e-12)
    assert b["hookload_N"] == pytest.approx(a["hookload_N"], rel=1e-6)


# --------------------------------------------------------------------------- plausibility: scenario

def test_mud_density_in_sg_is_an_error_naming_the_fix(tmp_path, capsys):
    p = scenario(tmp_path, SI_BODY.replace("mud_density_kg_per_m3 = 1258.18", "mud_density_kg_per_m3 = 1.3"))
    with pytest.raises(ImplausibleInputError) as e:
        td.load_scenario(p)
    msg = str(e.value)
    assert "fluid.mud_density_kg_per_m3 = 1.3" in msg and "mud_density_sg = 1.3" in msg and "mud_density" in msg
    code, out, err = cli(capsys, "solve", str(p))
    assert code == 2 and len(err.strip().splitlines()) == 1 and "mud_density_sg" in err
    # ppg under kg/m3 says ppg
    with pytest.raises(ImplausibleInputError, match="mud_density_ppg = 10.5"):
        td.load_scenario(scenario(tmp_path, SI_BODY.replace("1258.18", "10.5"), "p.toml"))
    # sg written as sg is fine: 1.3 sg = 1300 kg/m3
    ok = td.load_scenario(scenario(tmp_path, SI_BODY.replace("mud_density_kg_per_m3 = 1258.18",
                                                             "mud_density_sg = 1.3"), "sg.toml"))
    assert ok.fluid.mud_density_kg_per_m3 == pytest.approx(1300.0)


def test_accepting_an_implausible_value_in_the_scenario_and_on_the_cli(tmp_path, capsys):
    body = SI_BODY.replace("mud_density_kg_per_m3 = 1258.18", "mud_density_kg_per_m3 = 1.3")
    p = scenario(tmp_path, body + '\n[checks]\naccept_implausible = ["mud_density"]\n')
    with pytest.warns(ImplausibleWarning, match="mud_density"):
        sc = td.load_scenario(p)
    assert sc.fluid.mud_density_kg_per_m3 == 1.3
    q = scenario(tmp_path, body, "q.toml")
    code, out, err = cli(capsys, "solve", str(q), "--accept-implausible", "mud_density", "--json")
    assert code == 0 and "warning" in err and "accepted: mud_density" in err
    code, out, err = cli(capsys, "solve", str(q), "--accept-implausible", "mud_densty")
    assert code == 2 and "unknown check" in err
    with pytest.raises(InputError, match="unknown check"):
        td.load_scenario(scenario(tmp_path, body + '\n[checks]\naccept_implausible = ["nope"]\n', "r.toml"))


def test_weight_in_lb_per_ft_under_n_per_m_and_inch_diameters(tmp_path):
    with pytest.raises(ImplausibleInputError, match="weight_lb_per_ft = 22.4"):
        td.load_scenario(scenario(tmp_path, SI_BODY.replace("weight_N_per_m = 326.9", "weight_N_per_m = 22.4")))
    with pytest.raises(ImplausibleInputError, match="diameter_in = 8.5"):
        td.load_scenario(scenario(tmp_path, SI_BODY.replace("diameter_m = 0.2159", "diameter_m = 8.5"), "h.toml"))


def test_friction_interval_below_td_is_an_error(tmp_path):
    body = SI_BODY.replace("[operation]", "[[friction.interval]]\ntop_md_m = 5000.0\nmu = 0.4\n[operation]")
    with pytest.raises(ImplausibleInputError) as e:
        td.load_scenario(scenario(tmp_path, body))
    assert "friction.interval[2].top_md_m = 5000.0" in str(e.value) and "below TD" in str(e.value)
    with pytest.warns(ImplausibleWarning):
        td.load_scenario(scenario(tmp_path, body + '[checks]\naccept_implausible = ["friction_intervals"]\n', "a.toml"))


def test_shoe_that_disagrees_with_the_friction_break_is_an_error(tmp_path):
    body = SI_BODY.replace("shoe_md_m = 1524.0", "shoe_md_m = 1400.0")
    with pytest.raises(ImplausibleInputError) as e:
        td.load_scenario(scenario(tmp_path, body))
    assert "hole.shoe_md_m = 1400.0" in str(e.value) and "1524" in str(e.value)
    with pytest.raises(ImplausibleInputError, match="below TD"):
        td.load_scenario(scenario(tmp_path, SI_BODY.replace("shoe_md_m = 1524.0", "shoe_md_m = 9000.0")
                                  .replace("top_md_m = 1524.0", "top_md_m = 3000.0"), "deep.toml"))
    # a shoe with one friction factor is fine (calibrate fits cased/open around it)
    td.load_scenario(SLANT)


def test_repository_scenarios_pass_the_checks():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for p in sorted((ROOT / "scenarios").glob("*/*.toml")) + sorted((ROOT / "tests" / "data").glob("*.toml")):
            if "\n[[job]]" in p.read_text():
                continue  # a `torquedrag replay-many` jobs file, not a scenario (tests/test_replay_many.py)
            td.load_scenario(p)


# --------------------------------------------------------------------------- plausibility: surveys

def _survey(tmp_path, rows, header="md_m,inc_deg,azi_deg", name="s.csv"):
    p = tmp_path / name
    p.write_text(header + "\n" + "".join(",".join(str(x) for x in r) + "\n" for r in rows))
    return p


def _build_hold(n=60, step=30.0, hold=15.0, unit=1.0):
    rows, md = [], 0.0
    for k in range(n):
        inc = min(k * 1.5, hold)
        rows.append((md * unit, inc, 40.0))
        md += step
    return rows


def test_radians_under_degree_columns_is_an_error(tmp_path):
    rows = [(m, math.radians(i), math.radians(a)) for m, i, a in _build_hold()]
    p = _survey(tmp_path, rows)
    with pytest.raises(ImplausibleInputError) as e:
        read_survey_csv(p)
    assert "radians" in str(e.value) and "inc_rad" in str(e.value) and "survey_units" in str(e.value)
    q = _survey(tmp_path, rows, "md_m,inc_rad,azi_rad", "r.csv")
    assert read_survey_csv(q).inc_rad.max() == pytest.approx(math.radians(15.0))
    # a near-vertical well that is meant: accepted, warned
    with pytest.warns(SurveyWarning):
        read_survey_csv(p, accept_implausible=["survey_units"])


def test_feet_under_metre_column_and_survey_units_flag(tmp_path, capsys):
    rows = _build_hold(n=60, step=300.0, unit=1.0)  # 17700 "m": feet
    p = _survey(tmp_path, rows)
    with pytest.raises(ImplausibleInputError, match="md_ft"):
        read_survey_csv(p)
    q = _survey(tmp_path, rows, "md,inc_deg,azi_deg", "noft.csv")
    s = read_survey_csv(q, length_unit="ft")
    assert s.md_m[-1] == pytest.approx(17700 * 0.3048, rel=1e-12)
    with pytest.raises(InputError, match="header says"):
        read_survey_csv(p, length_unit="ft")
    code, out, err = cli(capsys, "solve", str(LAND), "--survey", str(q), "--survey-units", "ft", "--json")
    assert code == 0, err
    assert json.loads(out)["bit_depth_m"] == pytest.approx(17700 * 0.3048, rel=1e-3)
    code, out, err = cli(capsys, "solve", str(LAND), "--survey", str(p))
    assert code == 2 and len(err.strip().splitlines()) == 1 and "md_ft" in err


def test_typo_station_is_an_error_with_its_line_number(tmp_path, capsys):
    rows = _build_hold()
    rows[20] = (rows[20][0], 120.0, 40.0)  # inc 120 deg typed in the 15 deg tangent
    p = _survey(tmp_path, rows)
    with pytest.raises(ImplausibleInputError) as e:
        read_survey_csv(p)
    assert e.value.where == f"{p}:22"  # header line 1, station k on line k + 2
    assert "typing error" in str(e.value) and "survey_dogleg" in str(e.value)
    # a spike at wide station spacing stays below 30 deg/30 m but is still caught
    wide = _build_hold(step=100.0)
    wide[20] = (wide[20][0], 40.0, 40.0)  # 25 deg out and back over 100 m: 7.5 deg/30 m each way
    with pytest.raises(ImplausibleInputError, match="typing error"):
        read_survey_csv(_survey(tmp_path, wide, name="w.csv"))
    code, out, err = cli(capsys, "solve", str(LAND), "--survey", str(p))
    assert code == 2 and f"{p}:22" in err and len(err.strip().splitlines()) == 1
    code, out, err = cli(capsys, "solve", str(LAND), "--survey", str(p), "--accept-implausible", "survey_dogleg",
                         "--json")
    assert code == 0 and "warning" in err


def test_a_real_build_is_not_a_typo(tmp_path):
    # a 3 deg/30 m build to 90 deg and a 10 deg/30 m short-radius build: no error
    for rate in (3.0, 10.0):
        rows, md, inc = [], 0.0, 0.0
        while inc < 90.0:
            rows.append((md, inc, 120.0))
            md += 30.0
            inc = min(inc + rate, 90.0)
        rows.append((md, 90.0, 120.0))
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            read_survey_csv(_survey(tmp_path, rows, name=f"b{rate}.csv"))


# --------------------------------------------------------------------------- plausibility: calibrate

def test_calibrate_newtons_under_kn_header_is_an_error(tmp_path, capsys):
    f = tmp_path / "m.csv"
    f.write_text("bit_depth_m,operation,hookload_kN\n1000,trip_out,224000\n1500,trip_out,336000\n"
                 "2000,trip_out,448000\n")
    with pytest.raises(ImplausibleInputError) as e:
        read_measured_csv(f)
    assert "column 3 'hookload_kN'" in str(e.value) and "measured_units" in str(e.value)
    code, out, err = cli(capsys, "calibrate", str(SLANT), "--measured", str(f))
    assert code == 2 and len(err.strip().splitlines()) == 1 and "hookload_kN" in err
    # kN under an _N header: below any rig's range is not the test, the model is: a factor 1000 off
    g = tmp_path / "n.csv"
    g.write_text("bit_depth_m,operation,hookload_N\n1000,trip_out,224\n1500,trip_out,336\n2000,trip_out,448\n")
    with pytest.raises(ImplausibleInputError, match="unit factor"):
        calibrate(SLANT, g)
    # right units: fits (closed form hookload = w L (cos I + s_a mu sin I), w = 250 N/m, I = 30 deg)
    h = tmp_path / "ok.csv"
    s_a = 0.3 / math.hypot(0.3, 1e-3)
    rows = "".join(f"{L},trip_out,{250 * L * (math.cos(math.radians(30)) + s_a * 0.2 * 0.5) / 1e3!r}\n"
                   for L in (1000.0, 1500.0, 2000.0))
    h.write_text("bit_depth_m,operation,hookload_kN\n" + rows)
    assert calibrate(SLANT, h, separate_open_hole=False).value("mu") == pytest.approx(0.2, abs=1e-6)


# --------------------------------------------------------------------------- sliding: closed form and motions

def test_slide_on_the_straight_slant_matches_the_closed_form():
    # Straight 30 deg hole, w = 250 N/m, mu = 0.25, sliding down at ROP with WOB below the
    # sinusoidal load (Dawson-Paslay ~118 kN): contact N = w sin I everywhere and all of the
    # friction is axial, opposing the downward motion (Johancsik 1984, straight section):
    #   hookload = w L cos I - s_a mu w L sin I - WOB,  s_a = ROP / sqrt(ROP^2 + v_reg^2);
    # surface torque = TOB (no rotation, no torsional friction).
    sc = td.load_scenario(SLANT)
    L, w, inc, mu, wob, tob = 2000.0, 250.0, math.radians(30.0), 0.25, 5.0e4, 4.0e3
    rop = 36.0  # m/h = 10 mm/s
    a = rop / 3600.0
    s_a = a / math.sqrt(a * a + 1e-3 ** 2)
    r = td.solve(sc, operation="slide", weight_on_bit_N=wob, torque_on_bit_Nm=tob, rop_m_per_h=rop)
    assert r.hookload_N == pytest.approx(w * L * math.cos(inc) - s_a * mu * w * L * math.sin(inc) - wob, rel=1e-9)
    assert r.surface_torque_Nm == pytest.approx(tob, rel=1e-12)
    assert r.motion.axial_velocity_m_per_s == pytest.approx(-a, rel=1e-12)
    same = td.solve(sc, operation="drill", rpm=0.0, weight_on_bit_N=wob, torque_on_bit_Nm=tob, rop_m_per_h=rop)
    assert same.hookload_N == r.hookload_N and same.operation == "slide"
    # the note appears when the regularisation takes more than 0.5 % off: 10 mm/s gives 0.496 %,
    # 10 m/h (2.8 mm/s) 6.0 %
    assert not any("regularisation" in n for n in r.notes)
    slow = td.solve(sc, operation="slide", rop_m_per_h=10.0, profiles=False)
    share = (10 / 3600) / math.hypot(10 / 3600, 1e-3)
    assert any(f"{100 * share:.1f} % of Coulomb" in n for n in slow.notes)


def test_drilling_motions_keep_the_scenarios_rop_and_rpm(tmp_path):
    body = SI_BODY.replace('rpm = 60.0\n', 'rpm = 90.0\nrop_ft_per_h = 50.0\n')
    sc = td.load_scenario(scenario(tmp_path, body))
    assert sc.operation.rop_m_per_h == pytest.approx(50 * 0.3048, rel=1e-12)
    m = td.motion_for(sc)
    assert m.rpm == 90.0 and m.axial_velocity_m_per_s == pytest.approx(-50 * 0.3048 / 3600, rel=1e-12)
    m = td.motion_for(sc, "drill", rpm=0.0)  # rpm changed, ROP kept: a slide at the scenario's ROP
    assert m.operation == "slide" and m.axial_velocity_m_per_s == pytest.approx(-50 * 0.3048 / 3600, rel=1e-12)
    m = td.motion_for(sc, "drill", rop_m_per_h=10.0)  # ROP changed, rpm kept
    assert m.rpm == 90.0 and m.axial_velocity_m_per_s == pytest.approx(-10 / 3600, rel=1e-12)
    m = td.motion_for(sc, "slide")
    assert m.rpm == 0.0 and m.axial_velocity_m_per_s == pytest.approx(-50 * 0.3048 / 3600, rel=1e-12)
    assert td.motion_for(sc, "trip_out").axial_velocity_m_per_s == pytest.approx(0.3)  # trips: not the ROP
    with pytest.raises(InputError, match="given twice"):
        td.load_scenario(scenario(tmp_path, body.replace("rop_ft_per_h = 50.0", "rop_ft_per_h = 50.0\nrop_m_per_h = 15.0"),
                                  "two.toml"))
    with pytest.raises(InputError, match="slide means the string does not rotate"):
        td.load_scenario(scenario(tmp_path, body.replace('type = "drill"', 'type = "slide"'), "slide.toml"))
