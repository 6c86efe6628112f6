"""Geometry: minimum curvature, spline axis in arc length, robustness on straight/vertical stretches."""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import torquedrag as td
from torquedrag.geometry.axis import axis_from_points, axis_from_survey
from torquedrag.geometry.survey import Survey, direction, minimum_curvature
from torquedrag.solver.grid import AxisGrid


def test_minimum_curvature_circular_arc():
    # A 90 deg build over MD 0..R pi/2 is a quarter circle: end at (R, 0, R).
    R = 500.0
    md = np.array([0.0, R * math.pi / 2])
    pos = minimum_curvature(md, np.radians([0.0, 90.0]), np.radians([0.0, 0.0]))
    np.testing.assert_allclose(pos[-1], [R, 0.0, R], atol=1e-9)


def test_minimum_curvature_azimuth_wrap_and_vertical_azimuth():
    # 359 deg -> 1 deg is a 2 deg turn, not 358; azimuth at zero inclination is irrelevant.
    md = np.array([0.0, 100.0, 200.0])
    a = minimum_curvature(md, np.radians([0.0, 10.0, 10.0]), np.radians([123.0, 359.0, 1.0]))
    b = minimum_curvature(md, np.radians([0.0, 10.0, 10.0]), np.radians([0.0, -1.0, 361.0]))
    np.testing.assert_allclose(a, b, atol=1e-9)
    assert np.linalg.norm(np.diff(a, axis=0), axis=1).max() <= 100.0 + 1e-9


def test_survey_tie_on_and_vertical_top_stays_finite():
    # First station below MD 0: tied to the surface, stated in the note; a vertical top
    # section (zero curvature, undefined Frenet frame) gives finite, zero-curvature geometry.
    md = np.array([300.0, 600.0, 900.0, 1200.0, 1500.0, 1800.0])
    inc = np.radians([0.0, 0.0, 10.0, 25.0, 40.0, 40.0])
    azi = np.radians([0.0, 0.0, 45.0, 45.0, 45.0, 45.0])
    ax = axis_from_survey(Survey(md, inc, azi, source="t"))
    assert ax.tie_on.added and "MD 0" in ax.tie_on.note
    assert ax.total_md_m == pytest.approx(1800.0, rel=2e-4)
    g = AxisGrid.build(ax, 10.0)
    for arr in (g.t, g.kappa, g.phi, g.G, g.Wp, g.kF):
        assert np.isfinite(arr).all()
    top = g.s_m < 250.0
    assert np.abs(g.kappa[top]).max() < 2e-4  # nearly straight (spline ringing only)


@st.composite
def surveys(draw):
    n = draw(st.integers(3, 25))
    steps = draw(st.lists(st.floats(10.0, 120.0), min_size=n - 1, max_size=n - 1))
    md = np.concatenate([[0.0], np.cumsum(steps)])
    inc = [0.0]
    azi = [draw(st.floats(0.0, 360.0))]
    for s in steps:
        dls = draw(st.floats(0.0, 4.0)) / 30.0  # deg/m up to 4 deg/30 m
        inc.append(float(np.clip(inc[-1] + draw(st.floats(-1, 1)) * dls * s, 0.0, 120.0)))
        azi.append(azi[-1] + draw(st.floats(-1, 1)) * dls * s)
    return Survey(md, np.radians(inc), np.radians(azi), source="hyp")


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(surveys())
def test_spline_axis_properties(sv):
    # Unit tangent, kappa perpendicular to t, the model's TD is the survey's TD and its own
    # arc length is close to it, the axis passes through the minimum-curvature station positions.
    ax = axis_from_survey(sv)
    assert ax.total_md_m == sv.md_m[-1]
    assert ax.knots_arc_m[-1] == pytest.approx(sv.md_m[-1], rel=1e-4)
    s = np.linspace(0, ax.total_md_m, 301)
    t, kap, phi = ax.frame(s)
    np.testing.assert_allclose(np.linalg.norm(t, axis=1), 1.0, atol=1e-9)
    assert np.abs(np.einsum("ij,ij->i", t, kap)).max() < 1e-9
    assert np.isfinite(phi).all()
    pos = minimum_curvature(sv.md_m, sv.inc_rad, sv.azi_rad)
    np.testing.assert_allclose(ax.position_m(sv.md_m), pos, atol=1e-6)  # the stations, at their survey MD
    # MD -> position is consistent with the arc length: |dP| <= d(arc length)
    p = ax.position_m(s)
    assert (np.linalg.norm(np.diff(p, axis=0), axis=1) <= np.diff(ax.arc_of_md(s)) * (1 + 1e-9)).all()


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(surveys())
def test_axis_honours_the_measured_tangents(sv):
    # At every station the axis's tangent is the survey's inc/azi direction (issue 14 item 5):
    # the measured directions are data, not something the interpolation may trade away.
    ax = axis_from_survey(sv)
    t, _, _ = ax.frame(sv.md_m)
    np.testing.assert_allclose(t, direction(sv.inc_rad, sv.azi_rad), atol=1e-9)
    inc, _ = ax.inclination_azimuth_rad(sv.md_m)
    np.testing.assert_allclose(inc, sv.inc_rad, atol=1e-7)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(surveys(), st.floats(0.05, 0.4))
def test_random_wells_give_finite_ordered_loads(sv, mu):
    # Random valid wells: finite results, trip_out >= rotate >= trip_in hookload, hookload
    # monotonic in friction for trip_out (issue 8 property).
    from torquedrag.solver.core import solve_on_grid
    from torquedrag.solver.motion import Motion
    from torquedrag.string.drillstring import DrillString, Fluid, Section
    from torquedrag.string.hole import FrictionProfile, Hole

    g = AxisGrid.build(axis_from_survey(sv), 10.0)
    s = DrillString((Section("dp", 0.127, 0.1086, buoyed_weight_N_per_m=250.0),))
    f = Fluid()
    res = {}
    for name, m, mu_ in (("out", Motion(0.3, 0.0), mu), ("rot", Motion(0.0, 60.0), mu), ("in", Motion(-0.3, 0.0), mu),
                         ("out2", Motion(0.3, 0.0), mu + 0.05)):
        r = solve_on_grid(g, s, Hole(0.2159, FrictionProfile.constant(mu_)), f, m, profiles=(name == "out"))
        assert math.isfinite(r.hookload_N) and math.isfinite(r.surface_torque_Nm)
        res[name] = r.hookload_N
    assert res["out2"] >= res["out"] >= res["rot"] - 1e-6 >= res["in"] - 2e-6


def test_xyz_without_md_uses_arc_length(tmp_path):
    # A straight line: MD = length.
    pts = np.c_[np.linspace(0, 300, 4), np.zeros(4), np.linspace(0, 400, 4)]
    ax = axis_from_points(pts)
    assert ax.total_md_m == pytest.approx(500.0, rel=1e-12)
    np.testing.assert_allclose(ax.position_m([250.0])[0], [150.0, 0.0, 200.0], atol=1e-9)


def test_direction_vertical_any_azimuth():
    np.testing.assert_allclose(direction(0.0, 1.234), [0.0, 0.0, 1.0], atol=1e-15)


def test_xyz_table_below_surface_is_tied_on_not_shifted():
    # A vertical table from TVD 1000 m to 3000 m is a 3000 m well (vertical tie-on, stated),
    # not a 2000 m one: the hanging weight is w * 3000 m.
    from torquedrag.geometry.axis import axis_from_xyz
    from torquedrag.geometry.survey import XYZTable

    z = np.linspace(1000.0, 3000.0, 11)
    ax = axis_from_xyz(XYZTable(np.full(11, 5.0), np.zeros(11), z, source="t"))
    assert ax.tie_on.added and "TVD 1000.00" in ax.tie_on.note
    assert ax.total_md_m == pytest.approx(3000.0, rel=1e-12)
    np.testing.assert_allclose(ax.position_m([0.0, 3000.0]), [[0, 0, 0], [0, 0, 3000.0]], atol=1e-9)
    with pytest.raises(td.InputError, match="md_m"):
        axis_from_xyz(XYZTable(np.zeros(11), np.zeros(11), z, md_m=z + 10.0, source="t"))


def test_sparse_plan_stays_on_the_minimum_curvature_path():
    # A plan given by its key points only (found by acceptance review: a 500 m vertical section
    # wandered to 20 deg inclination and the torque tripled).  Points along the arcs keep the
    # spline on the path: vertical stays vertical, TD and loads match a 10 m survey of the same plan.
    from torquedrag.solver.core import solve_on_grid
    from torquedrag.solver.motion import Motion
    from torquedrag.string.drillstring import DrillString, Fluid, Section
    from torquedrag.string.hole import FrictionProfile, Hole

    sparse = Survey(np.array([0.0, 500.0, 620.0, 1000.0]), np.radians([0, 0, 12, 12]), np.radians([45] * 4), "s")
    md = np.arange(0.0, 1000.1, 10.0)
    dense = Survey(md, np.radians(np.clip((md - 500) * 0.1, 0, 12)), np.radians(np.full(md.size, 45.0)), "d")
    s = DrillString((Section("dp", 0.127, 0.1086, buoyed_weight_N_per_m=280.0),))
    h = Hole(0.2159, FrictionProfile.constant(0.25))
    out = []
    for sv in (sparse, dense):
        ax = axis_from_survey(sv)
        assert ax.total_md_m == pytest.approx(1000.0, abs=0.01)
        inc, _ = ax.inclination_azimuth_rad(np.linspace(0, 480, 49))
        assert np.degrees(inc).max() < 0.2
        out.append(solve_on_grid(AxisGrid.build(ax, 5.0), s, h, Fluid(), Motion(0.0, 60.0), profiles=False))
    assert out[0].surface_torque_Nm == pytest.approx(out[1].surface_torque_Nm, rel=0.02)
    assert out[0].hookload_N == pytest.approx(out[1].hookload_N, rel=1e-4)


DATA = __import__("pathlib").Path(__file__).parent / "data"


def _doglegs(sv):
    t = direction(sv.inc_rad, sv.azi_rad)
    return 2.0 * np.arctan2(np.linalg.norm(t[1:] - t[:-1], axis=1), np.linalg.norm(t[1:] + t[:-1], axis=1))


def test_total_turning_equals_the_sum_of_doglegs_on_volve_f4():
    # A survey means its minimum-curvature arcs: the smoothed axis must turn as much as the
    # doglegs say (issue 14 item 5: the cubic spline through station positions turned 141.1 deg
    # where F-4's doglegs sum to 143.6 deg, 1.8 % low).  Stations of Volve F-4, tests/data.
    from torquedrag.geometry.io import read_survey_csv

    sv = read_survey_csv(DATA / "volve_f4_survey.csv")
    ax = axis_from_survey(sv)
    s = np.linspace(0.0, ax.total_md_m, 200001)
    _, kap, _ = ax.frame(s)
    turning = np.trapezoid(np.linalg.norm(kap, axis=1), s)
    assert math.degrees(_doglegs(sv).sum()) == pytest.approx(143.617, abs=1e-3)
    assert turning == pytest.approx(_doglegs(sv).sum(), rel=3e-3)
    assert ax.total_md_m == sv.md_m[-1] == 3510.0  # TD is the survey's TD (issue 14 item 9)
    assert ax.md_mismatch_m < 0.01


def test_results_do_not_step_with_station_spacing():
    # The same minimum-curvature well surveyed at other spacings (stations added on the arcs,
    # tangents by spherical interpolation): Volve F-4 (intervals of 0.9 .. 183 m) densified to
    # <= 60, 30 and 10 m.  Stations on an arc add no curvature change, so the axis is the same
    # curve and soft- and stiff-string results agree to rounding (the cubic spline through
    # the station positions changed the torque by 0.4 % soft and 3 % stiff between these).
    from torquedrag.geometry.axis import densify_survey
    from torquedrag.geometry.io import read_survey_csv

    sv = read_survey_csv(DATA / "volve_f4_survey.csv")
    sc0 = td.load_scenario(__import__("conftest").ROOT / "scenarios" / "real" / "land_well.toml")
    res = {}
    for sp in (None, 60.0, 30.0, 10.0):
        md, inc, azi = (sv.md_m, sv.inc_rad, sv.azi_rad) if sp is None else \
            densify_survey(sv.md_m, sv.inc_rad, sv.azi_rad, sp)
        prep = td.prepare(sc0.with_axis(axis_from_survey(Survey(md, inc, azi, "d"))), ds_m=2.0)
        res[sp] = [td.solve(prep, operation=op, model=mdl, profiles=False)
                   for op in ("trip_out", "rotate") for mdl in ("soft", "stiff")]
    base = res[None]
    for sp in (60.0, 30.0, 10.0):
        for r, b in zip(res[sp], base):
            assert r.hookload_N == pytest.approx(b.hookload_N, rel=1e-9)
            assert r.surface_torque_Nm == pytest.approx(b.surface_torque_Nm, rel=1e-8, abs=1e-6)
