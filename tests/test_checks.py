"""Analytic tests of torquedrag.checks (buckling and pipe strength).

Every expected number is a closed form or a hand calculation worked in the comments, never
the code's own output.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from torquedrag.checks import (
    CHEN_HELICAL_RATIO,
    E75,
    G105,
    GRADES,
    S135,
    SAFETY_FACTOR_CAP,
    WU_HELICAL_RATIO,
    WU_VERTICAL_SINUSOIDAL,
    X95,
    BucklingMode,
    PipeGrade,
    area_m2,
    axial_stress_worst_fibre_Pa,
    bending_stress_Pa,
    buckling_mode,
    combined_torsional_yield_Nm,
    helical_contact_force_N_per_m,
    helical_critical_force_N,
    intervals,
    max_overpull_N,
    polar_moment_m4,
    polar_section_modulus_m3,
    safety_factor,
    second_moment_m4,
    section_modulus_m3,
    sinusoidal_critical_force_N,
    tensile_yield_N,
    torsional_yield_Nm,
    von_mises_Pa,
)
from torquedrag.errors import InputError
from torquedrag.units import FT, INCH, LBF, LBF_FT

PSI = LBF / INCH**2  # Pa per psi, from the unit constants

# 5" 19.5 lb/ft drill pipe (ID 4.276") in an 8.5" hole, 10 ppg mud, E = 30e6 psi.
OD_IN, ID_IN = 5.0, 4.276
HOLE_IN = 8.5
OD_M, ID_M = OD_IN * INCH, ID_IN * INCH
E_PSI = 30.0e6


def _pipe_5in_si():
    """EI [N m2], buoyed w [N/m], radial clearance r [m] of the 5" example, converted from US units."""
    # I = pi/64 (5^4 - 4.276^4) = pi/64 (625 - 334.3122) = 14.26916 in^4
    i_in4 = math.pi / 64 * (OD_IN**4 - ID_IN**4)
    ei_lbf_in2 = E_PSI * i_in4  # 4.280748e8 lbf in^2
    bf = 1 - 10.0 / 65.5  # buoyancy factor for 10 ppg mud, steel 65.5 ppg: 0.847328
    w_lbf_per_in = 19.5 * bf / 12  # 1.376908 lbf/in
    r_in = (HOLE_IN - OD_IN) / 2  # 1.75 in
    return (ei_lbf_in2 * LBF * INCH**2, w_lbf_per_in * LBF / INCH, r_in * INCH)


# ---------------------------------------------------------------------------------- buckling
def test_dawson_paslay_5in_pipe_8half_hole_60deg():
    # Hand calculation in US units:
    #   EI w sin(inc) / r = 4.280748e8 lbf in2 * 1.376908 lbf/in * 0.866025 / 1.75 in
    #                     = 2.916871e8 lbf^2;  sqrt = 17078.85 lbf
    #   F_sin = 2 * 17078.85 = 34157.7 lbf = 151.94 kN
    ei, w, r = _pipe_5in_si()
    f = sinusoidal_critical_force_N(np.radians(60.0), ei, w, r)
    assert f == pytest.approx(34157.7 * LBF, rel=1e-5)
    assert f / 1e3 == pytest.approx(151.94, abs=0.01)


def test_vertical_limit_lubinski():
    # inc = 0: Dawson-Paslay gives 0, so F_sin = 1.94 (EI w^2)^(1/3).
    # US units: (4.280748e8 * 1.376908^2)^(1/3) = (8.11574e8)^(1/3) = 932.77 lbf -> 1.94 * = 1809.58 lbf
    ei, w, r = _pipe_5in_si()
    f0 = sinusoidal_critical_force_N(0.0, ei, w, r)
    assert f0 == pytest.approx(1809.58 * LBF, rel=1e-5)
    # independent of clearance in the vertical limit
    assert sinusoidal_critical_force_N(0.0, ei, w, 10 * r) == pytest.approx(f0, rel=1e-12)
    # the alternative (Wu & Juvkam-Wold) coefficient scales it by 2.55/1.94
    f_wu = sinusoidal_critical_force_N(0.0, ei, w, r, vertical_coefficient=WU_VERTICAL_SINUSOIDAL)
    assert f_wu == pytest.approx(f0 * 2.55 / 1.94, rel=1e-12)
    # helical vertical: 5.55 (EI w^2)^(1/3) = 5.55 * 932.77 lbf = 5176.9 lbf
    assert helical_critical_force_N(0.0, ei, w, r) == pytest.approx(5.55 * 932.7743 * LBF, rel=1e-5)
    # upside-down vertical hole (inc = pi) is the same vertical limit
    assert sinusoidal_critical_force_N(np.pi, ei, w, r) == pytest.approx(f0, rel=1e-9)


def test_continuity_at_small_inclination_and_crossover():
    ei, w, r = _pipe_5in_si()
    vertical = 1.94 * np.cbrt(ei * w**2)
    # closed-form crossover: 2 sqrt(EI w sin(i*) / r) = vertical  ->  sin(i*) = r (vertical/2)^2 / (EI w)
    s_star = r * (vertical / 2) ** 2 / (ei * w)
    assert 0 < s_star < math.sin(math.radians(0.5))  # a fraction of a degree for drill pipe
    i_star = math.asin(s_star)
    inc = np.array([0.0, 1e-12, 0.5 * i_star, i_star, 1.5 * i_star, 4 * i_star])
    f = sinusoidal_critical_force_N(inc, ei, w, r)
    np.testing.assert_allclose(f[:4], vertical, rtol=1e-9)  # vertical branch up to i*
    np.testing.assert_allclose(f[4:], 2 * np.sqrt(ei * w * np.sin(inc[4:]) / r), rtol=1e-12)
    # continuous and non-decreasing over [0, pi/2] on a fine grid (max jump ~ slope * step)
    grid = np.linspace(0.0, np.pi / 2, 200001)
    fg = sinusoidal_critical_force_N(grid, ei, w, r)
    assert np.all(np.diff(fg) >= -1e-9 * fg[-1])
    assert np.max(np.abs(np.diff(fg))) < 0.01 * fg[-1]


def test_helical_over_sinusoidal_is_sqrt2_in_inclined_hole():
    # Chen, Lin & Cheatham: F_hel = 2 sqrt(2 EI w sin/r) = sqrt(2) F_sin where Dawson-Paslay governs.
    ei, w, r = _pipe_5in_si()
    inc = np.radians([10.0, 30.0, 60.0, 90.0, 120.0])
    ratio = helical_critical_force_N(inc, ei, w, r) / sinusoidal_critical_force_N(inc, ei, w, r)
    np.testing.assert_allclose(ratio, math.sqrt(2.0), rtol=1e-12)
    # 60 deg: sqrt(2) * 34157.7 lbf = 48306.7 lbf
    assert helical_critical_force_N(np.radians(60.0), ei, w, r) == pytest.approx(48306.7 * LBF, rel=1e-5)
    # Wu & Juvkam-Wold loading ratio 2 sqrt 2 - 1 = 1.8284
    f_wu = helical_critical_force_N(np.radians(90.0), ei, w, r, ratio=WU_HELICAL_RATIO)
    assert f_wu == pytest.approx((2 * math.sqrt(2) - 1) * 2 * math.sqrt(ei * w / r), rel=1e-12)
    assert CHEN_HELICAL_RATIO == pytest.approx(math.sqrt(2.0))


def test_horizontal_si_closed_form():
    # Round SI numbers: EI = 1e6 N m2, w = 250 N/m, r = 0.05 m, inc = 90 deg
    #   F_sin = 2 sqrt(1e6 * 250 / 0.05) = 2 sqrt(5e9) = 141421.36 N; F_hel = 2 sqrt(1e10) = 200000 N
    assert sinusoidal_critical_force_N(np.pi / 2, 1e6, 250.0, 0.05) == pytest.approx(141421.356, rel=1e-8)
    assert helical_critical_force_N(np.pi / 2, 1e6, 250.0, 0.05) == pytest.approx(200000.0, rel=1e-12)


def test_buckling_mode_and_sign_convention():
    f_sin, f_hel = 100e3, 141e3
    # tension (+) never buckles; compression (-) beyond the critical values does; exactly at it does not.
    force = np.array([500e3, 0.0, -50e3, -100e3, -100.001e3, -141e3, -141.001e3, -1e6])
    expected = [0, 0, 0, 0, 1, 1, 2, 2]
    mode = buckling_mode(force, f_sin, f_hel)
    assert mode.tolist() == expected
    assert mode.dtype == np.int8
    assert BucklingMode.HELICAL == 2 and BucklingMode.SINUSOIDAL == 1 and BucklingMode.NONE == 0
    with pytest.raises(InputError, match="f_hel_N"):
        buckling_mode(force, f_hel, f_sin)  # swapped critical loads


def test_mitchell_contact_force_hand_calc():
    # EI = 207e9 * pi/64 (0.127^4 - 0.1086^4) = 207e9 * 5.941888e-6 = 1.229971e6 N m2
    # F = -200 kN, r = 0.04445 m: w_c = 0.04445 * (2e5)^2 / (4 * 1.229971e6) = 1.778e9 / 4.919883e6 = 361.39 N/m
    ei = 207e9 * second_moment_m4(0.127, 0.1086)
    assert ei == pytest.approx(1.229971e6, rel=1e-6)
    force = np.array([-200e3, -200e3, 50e3, -10e3])
    mode = np.array([2, 1, 0, 0])
    wc = helical_contact_force_N_per_m(force, ei, 0.04445, mode)
    np.testing.assert_allclose(wc, [361.39, 0.0, 0.0, 0.0], atol=0.01)
    # quadratic in F: doubling the compression quadruples the contact force
    assert helical_contact_force_N_per_m(-400e3, ei, 0.04445, 2) == pytest.approx(4 * wc[0], rel=1e-12)
    with pytest.raises(InputError, match="mode"):
        helical_contact_force_N_per_m(force, ei, 0.04445, np.array([3, 0, 0, 0]))


def test_zero_clearance_and_bad_inputs_raise():
    with pytest.raises(InputError, match="clearance_m"):
        sinusoidal_critical_force_N(0.5, 1e6, 200.0, 0.0)
    with pytest.raises(InputError, match="clearance_m"):
        helical_contact_force_N_per_m(-1e5, 1e6, 0.0, 2)
    with pytest.raises(InputError, match="inc_rad"):
        helical_critical_force_N(4.0, 1e6, 200.0, 0.05)
    with pytest.raises(InputError, match="ei_Nm2"):
        sinusoidal_critical_force_N(0.5, np.array([1e6, np.nan]), 200.0, 0.05)
    with pytest.raises(InputError, match="w_N_per_m"):
        sinusoidal_critical_force_N(0.5, 1e6, -1.0, 0.05)


def test_zero_weight_gives_zero_critical_load():
    # w = 0 (weightless string): both branches vanish, any compression buckles; result stays finite.
    assert sinusoidal_critical_force_N(1.0, 1e6, 0.0, 0.05) == 0.0
    assert buckling_mode(-1.0, 0.0, 0.0) == 2


def test_intervals():
    md = np.array([0.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0])
    mask = np.array([True, True, False, True, False, False, True])
    assert intervals(md, mask) == [(0.0, 10.0), (30.0, 30.0), (60.0, 60.0)]
    assert intervals(md, np.zeros(7, bool)) == []
    assert intervals(md, np.ones(7, bool)) == [(0.0, 60.0)]
    assert intervals(md, [0, 1, 1, 1, 0, 0, 0]) == [(10.0, 30.0)]
    with pytest.raises(InputError, match="mask"):
        intervals(md, mask[:-1])
    with pytest.raises(InputError, match="md_m"):
        intervals(md[::-1], mask)


def test_profile_end_to_end():
    # A synthetic slack-off profile: compression grows linearly downhole in a 90 deg lateral.
    ei, w, r = 1e6, 250.0, 0.05  # F_sin = 141421 N, F_hel = 200000 N (closed form above)
    md = np.linspace(3000.0, 4000.0, 11)
    force = -np.linspace(0.0, 300e3, 11)  # 0 ... -300 kN in 30 kN steps
    inc = np.full(md.shape, np.pi / 2)
    mode = buckling_mode(force, sinusoidal_critical_force_N(inc, ei, w, r), helical_critical_force_N(inc, ei, w, r))
    # |F| = 150 kN first exceeds 141.4 kN (md 3500); 210 kN first exceeds 200 kN (md 3700)
    assert intervals(md, mode >= 1) == [(3500.0, 4000.0)]
    assert intervals(md, mode == 2) == [(3700.0, 4000.0)]


# ---------------------------------------------------------------------------------- strength
def test_section_properties_closed_form():
    # thin-wall check is not needed: exact circles. od 0.2, id 0.1:
    #   A = pi/4 (0.04 - 0.01) = 0.0235619; I = pi/64 (0.0016 - 0.0001) = 7.36311e-5
    #   J = 2 I = 1.472622e-4; Z = I / 0.1 = 7.36311e-4; Zp = J / 0.1 = 1.472622e-3
    assert area_m2(0.2, 0.1) == pytest.approx(0.0235619449, rel=1e-9)
    assert second_moment_m4(0.2, 0.1) == pytest.approx(7.3631078e-5, rel=1e-7)
    assert polar_moment_m4(0.2, 0.1) == pytest.approx(1.47262156e-4, rel=1e-7)
    assert section_modulus_m3(0.2, 0.1) == pytest.approx(7.3631078e-4, rel=1e-7)
    assert polar_section_modulus_m3(0.2, 0.1) == pytest.approx(1.47262156e-3, rel=1e-7)
    with pytest.raises(InputError, match="id_m"):
        area_m2(0.1, 0.1)
    with pytest.raises(InputError, match="od_m"):
        area_m2(0.0, 0.0)


def test_grades_psi_to_pa():
    # 1 psi = 4.4482216152605 N / (0.0254 m)^2 = 6894.757 Pa
    assert PSI == pytest.approx(6894.757293, rel=1e-9)
    assert E75.yield_Pa == pytest.approx(75_000 * 6894.757293, rel=1e-9)  # 517.1 MPa
    assert X95.yield_Pa == pytest.approx(654.9e6, rel=1e-3)
    assert G105.yield_Pa == pytest.approx(723.9e6, rel=1e-3)
    assert S135.yield_Pa == pytest.approx(930.8e6, rel=1e-3)
    assert set(GRADES) == {"E-75", "X-95", "G-105", "S-135"}
    with pytest.raises(InputError, match="yield_Pa"):
        PipeGrade("bad", -1.0)
    with pytest.raises(AttributeError):
        S135.yield_Pa = 1.0  # frozen


def test_rp7g_equivalence_us_units_5in_19_5_s135():
    # RP 7G, US units, 5" 19.5 lb/ft (ID 4.276"), S-135 (Ym = 135000 psi):
    #   A = pi/4 (25 - 18.28418) = 5.274596 in^2 ; J = pi/32 (625 - 334.3122) = 28.53832 in^4
    #   P_y = 135000 * 5.274596 = 712070 lbf
    #   Q   = 0.096167 * 28.53832 * 135000 / 5 = 74100 lbf ft  (0.096167 = 0.577 * 2 / 12)
    # (these are the RP 7G Table values for this pipe, new class)
    ym = 135_000 * PSI
    assert tensile_yield_N(OD_M, ID_M, ym) / LBF == pytest.approx(712070, rel=1e-5)
    q_us = 0.096167 * 28.53832 * 135000 / 5.0
    assert q_us == pytest.approx(74100, rel=1e-4)
    # code uses 1/sqrt(3) = 0.57735; RP 7G's 0.577 is rounded -> agree within 6e-4 relative
    assert torsional_yield_Nm(OD_M, ID_M, ym) / LBF_FT == pytest.approx(q_us, rel=1e-3)
    assert torsional_yield_Nm(OD_M, ID_M, ym) / LBF_FT == pytest.approx(q_us * (1 / math.sqrt(3)) / 0.577, rel=1e-5)
    # E-75: 395595 lbf and 41167 lbf ft
    assert tensile_yield_N(OD_M, ID_M, E75.yield_Pa) / LBF == pytest.approx(395595, rel=1e-5)
    assert torsional_yield_Nm(OD_M, ID_M, E75.yield_Pa) / LBF_FT == pytest.approx(41167, rel=1e-3)


def test_combined_torsional_yield_rp7g_form_us_units():
    # RP 7G combined: Q = 0.096167 (J/D) sqrt(Ym^2 - P^2/A^2), P = 400000 lbf tension, S-135 5" 19.5:
    #   P/A = 400000 / 5.274596 = 75835 psi; sqrt(135000^2 - 75835^2) = sqrt(1.82250e10 - 5.75095e9) = 111686 psi
    #   Q = 0.096167 * 28.53832 / 5 * 111686 = 61304 lbf ft
    q = combined_torsional_yield_Nm(400_000 * LBF, OD_M, ID_M, S135.yield_Pa) / LBF_FT
    assert q == pytest.approx(61304, rel=1e-3)
    # zero tension -> pure torsional yield
    assert combined_torsional_yield_Nm(0.0, OD_M, ID_M, S135.yield_Pa) == pytest.approx(
        torsional_yield_Nm(OD_M, ID_M, S135.yield_Pa), rel=1e-12)
    # von Mises consistency: at (P, Q) the equivalent stress equals Ym
    p_N, q_Nm = 400_000 * LBF, q * LBF_FT
    assert von_mises_Pa(p_N, q_Nm, 0.0, OD_M, ID_M) == pytest.approx(S135.yield_Pa, rel=1e-9)


def test_combined_torsional_yield_monotone_and_zero_at_full_yield():
    py = float(tensile_yield_N(OD_M, ID_M, G105.yield_Pa))
    tension = np.linspace(0.0, py, 101)
    q = combined_torsional_yield_Nm(tension, OD_M, ID_M, G105.yield_Pa)
    assert np.all(np.diff(q) < 0)
    assert q[-1] == pytest.approx(0.0, abs=1e-6 * q[0])
    # beyond yield and in compression: finite, symmetric in sign, clipped to 0
    assert combined_torsional_yield_Nm(1.5 * py, OD_M, ID_M, G105.yield_Pa) == 0.0
    np.testing.assert_allclose(combined_torsional_yield_Nm(-tension, OD_M, ID_M, G105.yield_Pa), q, rtol=1e-12)
    # closed form: half tensile yield -> Q0 * sqrt(1 - 0.25) = 0.866025 Q0
    assert q[50] == pytest.approx(math.sqrt(0.75) * q[0], rel=1e-12)


def test_bending_stress_hand_calc():
    # E = 207e9, kappa = 1e-3 1/m (about 1.72 deg/30 m), OD 0.127: sigma_b = 207e9 * 1e-3 * 0.0635 = 13.1445 MPa
    assert bending_stress_Pa(1e-3, 0.127, 207e9) == pytest.approx(13.1445e6, rel=1e-12)
    assert bending_stress_Pa(-1e-3, 0.127, 207e9) == pytest.approx(13.1445e6, rel=1e-12)
    # DLS 3 deg/100 ft -> kappa = 3 pi/180 / (100 ft) = 1.71802e-3 1/m; default E = 30e6 psi
    kappa = math.radians(3.0) / (100 * FT)
    assert bending_stress_Pa(kappa, OD_M) == pytest.approx(30e6 * PSI * kappa * OD_M / 2, rel=1e-12)


def test_von_mises_combined_load_hand_calc():
    # od 0.127, id 0.1086, E 207e9; F = +1000 kN, T = 30 kN m, kappa = 1e-3 1/m
    #   A = pi/4 (0.016129 - 0.01179396) = 3.404732e-3 m2  -> F/A = 293.709 MPa
    #   sigma_b = 13.1445 MPa -> sigma_a = 306.853 MPa (tension side)
    #   J = pi/32 (2.601446e-4 - 1.390975e-4) = 1.188378e-5 m4 -> tau = 30e3 * 0.0635 / J = 160.303 MPa
    #   sigma_vm = sqrt(306.853^2 + 3 * 160.303^2) = sqrt(94158.8 + 77091.0) = 413.82 MPa
    s = von_mises_Pa(1e6, 30e3, 1e-3, 0.127, 0.1086, 207e9)
    assert s / 1e6 == pytest.approx(413.82, abs=0.01)
    # compression: the worst fibre is on the compressive side, -293.709 - 13.1445 -> same magnitude
    assert axial_stress_worst_fibre_Pa(-1e6, 1e-3, 0.127, 0.1086, 207e9) / 1e6 == pytest.approx(-306.853, abs=1e-3)
    assert von_mises_Pa(-1e6, -30e3, 1e-3, 0.127, 0.1086, 207e9) == pytest.approx(s, rel=1e-12)
    # pure tension: sigma_vm = F/A; pure torsion: sqrt(3) tau
    assert von_mises_Pa(1e6, 0.0, 0.0, 0.127, 0.1086) / 1e6 == pytest.approx(293.709, abs=1e-3)
    assert von_mises_Pa(0.0, 30e3, 0.0, 0.127, 0.1086) / 1e6 == pytest.approx(math.sqrt(3) * 160.303, abs=1e-2)
    # profile: vectorised over MD
    prof = von_mises_Pa(np.array([0.0, 1e6]), np.array([0.0, 30e3]), np.array([0.0, 1e-3]), 0.127, 0.1086, 207e9)
    np.testing.assert_allclose(prof / 1e6, [0.0, 413.82], atol=0.01)


def test_safety_factor_cap():
    # Ym / sigma: 930.8 MPa / 413.82 MPa = 2.249; zero stress -> the documented cap 1e6
    sf = safety_factor(S135.yield_Pa, np.array([413.82e6, 0.0, 1e-3, S135.yield_Pa]))
    np.testing.assert_allclose(sf, [S135.yield_Pa / 413.82e6, SAFETY_FACTOR_CAP, SAFETY_FACTOR_CAP, 1.0])
    assert SAFETY_FACTOR_CAP == 1e6
    assert safety_factor(100.0, 50.0, cap=10.0) == pytest.approx(2.0)
    assert safety_factor(100.0, 1.0, cap=10.0) == pytest.approx(10.0)
    with pytest.raises(InputError, match="sigma_vm_Pa"):
        safety_factor(100.0, -1.0)


def test_max_overpull():
    # 5" 19.5 S-135: P_y = 712070 lbf; 0.9 * P_y = 640863 lbf; with 300000 lbf at surface -> 340863 lbf margin
    m = max_overpull_N(300_000 * LBF, OD_M, ID_M, S135.yield_Pa)
    assert m / LBF == pytest.approx(340863, rel=1e-5)
    # margin goes negative once the allowable is exceeded
    assert max_overpull_N(700_000 * LBF, OD_M, ID_M, S135.yield_Pa) < 0
    assert max_overpull_N(0.0, OD_M, ID_M, S135.yield_Pa, design_factor=1.0) == pytest.approx(712070 * LBF, rel=1e-5)
    with pytest.raises(InputError, match="design_factor"):
        max_overpull_N(0.0, OD_M, ID_M, S135.yield_Pa, design_factor=1.2)


# ---------------------------------------------------------------------------------- properties
finite_force = st.floats(-1e8, 1e8, allow_nan=False)
inc_st = st.floats(0.0, math.pi)
ei_st = st.floats(1e2, 1e9)
w_st = st.floats(0.0, 1e4)
r_st = st.floats(1e-4, 0.5)


@settings(max_examples=300, deadline=None)
@given(inc=inc_st, ei=ei_st, w=w_st, r=r_st, f=finite_force)
def test_buckling_finite_and_ordered(inc, ei, w, r, f):
    fs = sinusoidal_critical_force_N(inc, ei, w, r)
    fh = helical_critical_force_N(inc, ei, w, r)
    assert np.isfinite(fs) and np.isfinite(fh)
    assert 0.0 <= fs <= fh * (1 + 1e-12)
    mode = buckling_mode(f, fs, max(fh, fs))
    assert int(mode) in (0, 1, 2)
    if f >= 0:
        assert mode == 0
    wc = helical_contact_force_N_per_m(f, ei, r, mode)
    assert np.isfinite(wc) and wc >= 0


@settings(max_examples=300, deadline=None)
@given(od=st.floats(0.02, 0.5), frac=st.floats(0.0, 0.95), ym=st.floats(1e8, 2e9), f=finite_force,
       t=st.floats(-1e6, 1e6), kappa=st.floats(-0.1, 0.1))
def test_strength_finite(od, frac, ym, f, t, kappa):
    idm = od * frac
    s = von_mises_Pa(f, t, kappa, od, idm)
    q = combined_torsional_yield_Nm(f, od, idm, ym)
    sf = safety_factor(ym, s)
    for v in (s, q, sf, max_overpull_N(f, od, idm, ym)):
        assert np.isfinite(v)
    assert 0.0 <= q <= torsional_yield_Nm(od, idm, ym) * (1 + 1e-12)
    assert 0.0 < sf <= SAFETY_FACTOR_CAP


# ---------------------------------------------------------------------------------- issue 14: curved holes
from torquedrag.checks import (  # noqa: E402
    buckled_extra_contact_N_per_m,
    lateral_load_N_per_m,
    local_buckling_mode,
    lubinski_magnification,
    torque_limit_Nm,
)

# The review's example: 5 in 19.5 lb/ft DP (OD 0.127, ID 0.1086 m, E 2.1e11 Pa), 327.5 N/m in
# air in 1200 kg/m3 mud, 8 1/2 in hole, 20 deg inclination, 6 deg/30 m.
EI5 = 2.1e11 * math.pi / 64 * (0.127**4 - 0.1086**4)       # = 1.247796e6 N m2
W5 = 327.5 * (1 - 1200 / 7850)                               # = 277.436 N/m
R_BODY = (0.2159 - 0.127) / 2                                # 0.04445 m
R_TJ = (0.2159 - 0.1683) / 2                                 # 0.0238 m
INC20 = math.radians(20.0)
K6 = math.radians(6.0) / 30.0                                # 3.4907e-3 1/m


def _planar(ei, w, r, inc, k, sign, c=1.0):
    """Hand formula: P^2 = c^2 4 EI (w sin a + sign P k) / r -> (2 c^2 EI k / r)(sqrt(1 + ...) + sign)."""
    a = c * c * 4.0 * ei / r
    ws = w * math.sin(inc)
    return 0.5 * a * k * (math.sqrt(1.0 + 4.0 * ws / (a * k * k)) + sign)


def test_curved_hole_critical_loads_of_the_review_example():
    # Build: (2 EI k / r)(1 + sqrt(1 + r w sin a / (EI k^2))) with the pipe-body r:
    # 2 EI k / r = 2 * 1.247796e6 * 3.4907e-3 / 0.04445 = 195.98 kN;
    # r w sin a / (EI k^2) = 0.04445 * 94.889 / (1.247796e6 * 1.21847e-5) = 0.27741 -> x 2.13023 = 417.48 kN
    build = float(sinusoidal_critical_force_N(INC20, EI5, W5, R_BODY, curvature_1_per_m=K6, build_1_per_m=K6))
    assert build == pytest.approx(_planar(EI5, W5, R_BODY, INC20, K6, +1), rel=1e-12)
    assert build == pytest.approx(417.48e3, rel=1e-4)
    # with the tool-joint clearance (as the review computed it) the build load is ~760 kN
    tj = float(sinusoidal_critical_force_N(INC20, EI5, W5, R_TJ, curvature_1_per_m=K6, build_1_per_m=K6))
    assert tj == pytest.approx(758.28e3, rel=1e-4)
    # Drop: sqrt(...) - 1: 195.98 kN * 0.13023 = 25.52 kN, far below the straight-hole 103.2 kN
    drop = float(sinusoidal_critical_force_N(INC20, EI5, W5, R_BODY, curvature_1_per_m=K6, build_1_per_m=-K6))
    assert drop == pytest.approx(_planar(EI5, W5, R_BODY, INC20, K6, -1), rel=1e-12)
    assert drop == pytest.approx(25.52e3, rel=1e-3)
    straight = float(sinusoidal_critical_force_N(INC20, EI5, W5, R_BODY))
    assert straight == pytest.approx(2 * math.sqrt(EI5 * W5 * math.sin(INC20) / R_BODY), rel=1e-14)
    assert straight == pytest.approx(103.22e3, rel=1e-4)
    assert drop < straight < build
    # Helical: the same with c = sqrt 2 (A doubled): build 810.2 kN
    hel = float(helical_critical_force_N(INC20, EI5, W5, R_BODY, curvature_1_per_m=K6, build_1_per_m=K6))
    assert hel == pytest.approx(_planar(EI5, W5, R_BODY, INC20, K6, +1, c=math.sqrt(2)), rel=1e-12)


def test_curved_hole_turn_is_the_biquadratic_root():
    # Pure turn (curvature horizontal, build 0): q^2 = (w s)^2 + (P k)^2, so P^4 = A^2 ((w s)^2 + P^2 k^2),
    # P^2 = (A^2 k^2 + sqrt(A^4 k^4 + 4 A^2 (w s)^2)) / 2 with A = 4 EI / r.
    a = 4 * EI5 / R_BODY
    ws = W5 * math.sin(INC20)
    p2 = 0.5 * (a * a * K6 * K6 + math.sqrt(a**4 * K6**4 + 4 * a * a * ws * ws))
    got = float(sinusoidal_critical_force_N(INC20, EI5, W5, R_BODY, curvature_1_per_m=K6, build_1_per_m=0.0))
    assert got == pytest.approx(math.sqrt(p2), rel=1e-12)
    # 3D: between the drop and build values, increasing with the build component
    kbs = np.linspace(-K6, K6, 41)
    f = sinusoidal_critical_force_N(INC20, EI5, W5, R_BODY, curvature_1_per_m=K6, build_1_per_m=kbs)
    assert (np.diff(f) > 0).all()
    assert f[0] == pytest.approx(_planar(EI5, W5, R_BODY, INC20, K6, -1), rel=1e-12)
    # and tends to the straight hole as the curvature vanishes (Wu & Juvkam-Wold's limit)
    small = sinusoidal_critical_force_N(INC20, EI5, W5, R_BODY, curvature_1_per_m=1e-9, build_1_per_m=0.5e-9)
    assert small == pytest.approx(2 * math.sqrt(EI5 * ws / R_BODY), rel=1e-5)


def test_curvature_inputs_are_checked():
    with pytest.raises(InputError, match="build_1_per_m"):
        sinusoidal_critical_force_N(INC20, EI5, W5, R_BODY, curvature_1_per_m=1e-3, build_1_per_m=2e-3)
    with pytest.raises(InputError, match="curvature_1_per_m"):
        helical_critical_force_N(INC20, EI5, W5, R_BODY, curvature_1_per_m=-1e-3)


def test_lateral_load_build_drop_turn_by_hand():
    ws = W5 * math.sin(INC20)  # 94.889 N/m
    P = 200e3
    # compression in a build adds P k (= 698.1 N/m) to the weight, in a drop subtracts it
    assert lateral_load_N_per_m(-P, INC20, W5, K6, K6) == pytest.approx(ws + P * K6, rel=1e-13)
    assert lateral_load_N_per_m(-P, INC20, W5, K6, -K6) == pytest.approx(P * K6 - ws, rel=1e-13)
    assert lateral_load_N_per_m(-P, INC20, W5, K6, 0.0) == pytest.approx(math.hypot(ws, P * K6), rel=1e-13)
    # tension in a build pulls to the high side (opposes weight): the soft-string sign
    assert lateral_load_N_per_m(+P, INC20, W5, K6, K6) == pytest.approx(P * K6 - ws, rel=1e-13)


def test_drop_window_local_mode():
    # Planar drop, pipe body: f(P) = P^2 - A |w s - P k|, A = 4 EI / r.
    # Roots: low side P1 = (A k / 2)(sqrt(1 + 4 w s/(A k^2)) - 1) = 25.52 kN; high side
    # P = (A k / 2)(1 -+ sqrt(1 - 4 w s/(A k^2))) = 195.98 kN (1 -+ 0.85005) = 29.39 kN and 362.57 kN:
    # buckled in (P1, 29.39 kN),
    # held on the high side (stable) up to 362.57 kN, buckled above.
    a = 4 * EI5 / R_BODY
    ws = W5 * math.sin(INC20)
    hk = 0.5 * a * K6
    d = math.sqrt(1 - 4 * ws / (a * K6 * K6))
    p2, p3 = hk * (1 - d), hk * (1 + d)
    assert p2 == pytest.approx(29.39e3, rel=1e-3) and p3 == pytest.approx(362.57e3, rel=1e-4)
    kw = dict(curvature_1_per_m=K6, build_1_per_m=-K6)
    # at 26 kN q = 94.89 - 90.76 = 4.13 N/m: P^2 = 6.76e8 > A q = 4.64e8 (sinusoidal) < 2 A q = 9.27e8;
    # at 27 kN q = 0.64 N/m: nothing holds the pipe, helical (above the vertical 5.55 (EI w^2)^(1/3) = 25.4 kN)
    for P, expect in ((20e3, 0), (26e3, 1), (27e3, 2), (0.5 * (p2 + p3), 0), (1.01 * p3, 1), (3 * p3, 2)):
        assert int(local_buckling_mode(-P, INC20, EI5, W5, R_BODY, **kw)) == expect, P
    # outside drops the local mode is the threshold mode
    fs = sinusoidal_critical_force_N(INC20, EI5, W5, R_BODY, curvature_1_per_m=K6, build_1_per_m=K6)
    fh = helical_critical_force_N(INC20, EI5, W5, R_BODY, curvature_1_per_m=K6, build_1_per_m=K6)
    F = -np.linspace(0, 1.5e6, 301)
    np.testing.assert_array_equal(
        local_buckling_mode(F, INC20, EI5, W5, R_BODY, curvature_1_per_m=K6, build_1_per_m=K6),
        buckling_mode(F, fs, fh))


def test_buckled_extra_contact_is_continuous_and_mitchell_beyond():
    # Straight horizontal hole: q = w.  F_sin = 2 sqrt(EI w / r): r F_sin^2/(4 EI) = w exactly,
    # so the extra contact starts from 0 there; at Chen's F_hel = sqrt 2 F_sin it is w (total
    # contact 2 w = Mitchell's r F_hel^2/(4 EI)); beyond, total = r F^2/(4 EI).
    hc = R_BODY / (4 * EI5)
    fsin = 2 * math.sqrt(EI5 * W5 / R_BODY)
    q = W5
    ext = lambda P: float(buckled_extra_contact_N_per_m(-P, EI5, R_BODY, q, W5))
    assert ext(0.999 * fsin) == 0.0
    assert ext(fsin) == pytest.approx(0.0, abs=1e-9)
    assert ext(1.001 * fsin) == pytest.approx(hc * (1.001 * fsin) ** 2 - W5, rel=1e-12)
    assert ext(1.001 * fsin) < 0.003 * W5  # continuous: ~2e-3 w just above F_sin
    assert ext(math.sqrt(2) * fsin) == pytest.approx(W5, rel=1e-12)
    assert ext(600e3) + q == pytest.approx(float(helical_contact_force_N_per_m(-600e3, EI5, R_BODY)), rel=1e-12)
    assert float(buckled_extra_contact_N_per_m(+600e3, EI5, R_BODY, q, W5)) == 0.0
    # vertical hole (q = 0): starts at Lubinski's 1.94 (EI w^2)^(1/3) = 13.6 kN
    fv = 1.94 * (EI5 * W5**2) ** (1 / 3)
    assert float(buckled_extra_contact_N_per_m(-0.99 * fv, EI5, R_BODY, 0.0, W5)) == 0.0
    assert float(buckled_extra_contact_N_per_m(-2 * fv, EI5, R_BODY, 0.0, W5)) == pytest.approx(3 * hc * fv**2,
                                                                                                rel=1e-12)


def test_pipe_body_clearance_effect_by_hand():
    # The review's figures: tool-joint r (0.0238 m) against pipe-body r (0.04445 m) raises
    # F_sin by sqrt(0.04445 / 0.0238) = 1.367 (+37 %) and cuts r F^2/(4 EI) at a given F by
    # 0.0238 / 0.04445 = 0.535 (-46 %).
    ratio = sinusoidal_critical_force_N(INC20, EI5, W5, R_TJ) / sinusoidal_critical_force_N(INC20, EI5, W5, R_BODY)
    assert ratio == pytest.approx(math.sqrt(R_BODY / R_TJ), rel=1e-12)
    assert ratio == pytest.approx(1.367, abs=1e-3)
    cut = helical_contact_force_N_per_m(-3e5, EI5, R_TJ) / helical_contact_force_N_per_m(-3e5, EI5, R_BODY)
    assert cut == pytest.approx(0.0238 / 0.04445, rel=1e-12)


# ---------------------------------------------------------------------------------- issue 14: tool joints
def test_lubinski_magnification_by_hand():
    # API RP 7G App. A / Lubinski 1961: K = sqrt(T / EI), L = 180 in = 4.572 m (range 2).
    # T = 1000 kN: K = sqrt(1e6 / 1.247796e6) = 0.895222 1/m, K L = 4.09296, tanh = 0.999448,
    # factor = 4.0952 (the review's "x4 at 1000 kN").
    kl = 4.572 * math.sqrt(1e6 / EI5)
    assert kl == pytest.approx(4.09296, rel=1e-5)
    m = float(lubinski_magnification(1e6, EI5, 4.572))
    assert m == pytest.approx(kl / math.tanh(kl), rel=1e-14)
    assert m == pytest.approx(4.0952, rel=1e-4)
    # 100 kN: K L = 4.572 * 0.283092 = 1.29430, tanh = 12.311 / 14.311 = 0.86025 -> 1.50456
    assert float(lubinski_magnification(1e5, EI5, 4.572)) == pytest.approx(1.50456, rel=2e-5)
    # no magnification in compression, at zero tension, without tool joints; smooth near 0
    np.testing.assert_array_equal(lubinski_magnification([-5e5, 0.0], EI5, 4.572), [1.0, 1.0])
    assert float(lubinski_magnification(1e6, EI5, 0.0)) == 1.0
    t = np.array([0.99e-4, 1.01e-4]) ** 2 * EI5 / 4.572**2  # K L just below / above the series switch
    m2 = lubinski_magnification(t, EI5, 4.572)
    assert m2[1] - m2[0] == pytest.approx((1.01e-8 * 1.01 - 0.99e-8 * 0.99) / 3, rel=1e-3)
    # in von Mises the bending stress is multiplied: F = 1000 kN, kappa 6 deg/30 m
    s_plain = axial_stress_worst_fibre_Pa(1e6, K6, 0.127, 0.1086, 2.1e11)
    s_mag = axial_stress_worst_fibre_Pa(1e6, K6, 0.127, 0.1086, 2.1e11, bending_magnification=m)
    sb = 2.1e11 * K6 * 0.127 / 2  # 46.55 MPa
    assert s_mag - s_plain == pytest.approx((m - 1) * sb, rel=1e-12)


def test_torque_limit_is_the_lower_of_tube_and_make_up():
    lim, by = torque_limit_Nm([100e3, 100e3, 100e3], [51e3, np.inf, 150e3])
    np.testing.assert_array_equal(lim, [51e3, 100e3, 100e3])
    np.testing.assert_array_equal(by, [True, False, False])
    lim, by = torque_limit_Nm(100e3, np.nan)
    assert float(lim) == 100e3 and not bool(by)
    with pytest.raises(InputError, match="makeup_torque_Nm"):
        torque_limit_Nm(100e3, 0.0)


def _horizontal_with(tmp_path, extra_keys: str):
    """scenarios/horizontal/buckling.toml with extra keys in its string section."""
    from conftest import ROOT
    src = (ROOT / "scenarios" / "horizontal" / "buckling.toml").read_text()
    src = src.replace('file = "survey.csv"', f'file = "{(ROOT / "scenarios" / "horizontal" / "survey.csv").as_posix()}"')
    src = src.replace("yield_strength_Pa = 9.31e8", "yield_strength_Pa = 9.31e8\n" + extra_keys)
    p = tmp_path / "h.toml"
    p.write_text(src)
    return p


def test_make_up_torque_governs_the_torque_limit_and_the_report_says_so(tmp_path):
    import torquedrag as td
    # 5 in 19.5 lb/ft, Y = 931 MPa: tube torsional yield (Y/sqrt 3) J/(OD/2) = 100.6 kN m (RP 7G: 74.1 klbf ft);
    # a 40 kN m make-up torque is lower and governs; at 400 kN WOB the surface torque (> 80 kN m)
    # exceeds it: rotation is limited by the connections.
    sc = td.load_scenario(_horizontal_with(tmp_path, "tool_joint_makeup_torque_Nm = 40000.0"))
    r = td.solve(sc, operation="drill", weight_on_bit_N=400e3)
    ch = r.checks
    assert ch.torque_limit_governed_by == "tool-joint make-up torque"
    assert ch.torque_limit_Nm == pytest.approx(40e3)
    assert r.surface_torque_Nm > 40e3
    assert r.lock_up and "tool-joint make-up torque" in r.lock_up_reason
    assert r.profiles.extra["torque_limit_by_tool_joint"].all()
    assert not any("make-up torque unknown" in n for n in ch.notes)
    summ = ch.summary()
    assert summ["torque_limit_governed_by"] == "tool-joint make-up torque"
    # the key takes the scenario's torque units: 30 kft lbf = 30e3 * 1.3558179 N m = 40.675 kN m
    sc_us = td.load_scenario(_horizontal_with(tmp_path, "tool_joint_makeup_torque_kft_lbf = 30.0\njoint_length_ft = 45.0"))
    assert sc_us.string.sections[0].tool_joint_makeup_torque_Nm == pytest.approx(40.6745e3, rel=1e-5)
    assert sc_us.string.sections[0].half_joint_length_m == pytest.approx(0.5 * 45 * 0.3048, rel=1e-12)
    # without the key the limit is the tube's, and the report flags the unknown make-up torque
    sc2 = td.load_scenario(_horizontal_with(tmp_path, ""))
    r2 = td.solve(sc2, operation="drill", weight_on_bit_N=50e3)
    assert r2.checks.torque_limit_governed_by == "tube torsional yield"
    tube = 9.31e8 / math.sqrt(3) * math.pi / 32 * (0.127**4 - 0.1086**4) / (0.127 / 2)
    assert tube == pytest.approx(100.6e3, rel=1e-3)
    assert r2.checks.torque_limit_Nm <= tube and r2.checks.torque_limit_Nm > 0.95 * tube  # combined, low tension
    assert any("make-up torque unknown" in n and "5 in 19.5" in n for n in r2.checks.notes)


def test_lubinski_factor_enters_the_safety_factor_profile(tmp_path):
    import torquedrag as td
    sc = td.load_scenario(_horizontal_with(tmp_path, "joint_length_m = 13.7"))  # range 3, L = 6.85 m
    r = td.solve(sc, operation="trip_out")
    ex, p = r.profiles.extra, r.profiles
    F = p.axial_force_N
    ei = 2.1e11 * math.pi / 64 * (0.127**4 - 0.1086**4)
    kl = 6.85 * np.sqrt(np.maximum(F, 0.0) / ei)
    expect = np.where(kl > 1e-4, kl / np.tanh(np.maximum(kl, 1e-300)), 1.0)
    np.testing.assert_allclose(ex["bending_magnification"], expect, rtol=1e-9)
    assert ex["bending_magnification"][0] > 3.0  # > 1 MN at surface while pulling out
    i = int(np.argmax(p.curvature_1_per_m))
    vm = von_mises_Pa(F[i], p.torque_Nm[i], p.curvature_1_per_m[i], 0.127, 0.1086, 2.1e11,
                      bending_magnification=expect[i])
    assert ex["von_mises_Pa"][i] == pytest.approx(float(vm), rel=1e-12)


@settings(max_examples=300, deadline=None)
@given(inc=inc_st, ei=ei_st, w=st.one_of(st.just(0.0), st.floats(1e-3, 1e4)), r=r_st, f=finite_force,
       k=st.one_of(st.just(0.0), st.floats(1e-8, 0.05)), share=st.floats(-1.0, 1.0))
def test_curved_buckling_finite_ordered_and_consistent(inc, ei, w, r, f, k, share):
    geo = dict(curvature_1_per_m=k, build_1_per_m=share * k)
    fs = float(sinusoidal_critical_force_N(inc, ei, w, r, **geo))
    fh = float(helical_critical_force_N(inc, ei, w, r, **geo))
    assert np.isfinite(fs) and np.isfinite(fh) and 0.0 <= fs <= fh * (1 + 1e-12)
    # the onset root: just below it the criterion is not met, at it q(P) = r P^2 / (4 EI) (or the vertical floor)
    q = float(lateral_load_N_per_m(-fs, inc, w, k, share * k))
    vert = 1.94 * np.cbrt(ei * w * w)
    if fs > vert * (1 + 1e-9) and fs > 0:
        assert r * fs * fs / (4 * ei) == pytest.approx(q, rel=1e-7, abs=1e-9 * (w + fs * k + 1e-300))
        assert int(local_buckling_mode(-fs * (1 - 1e-6), inc, ei, w, r, **geo)) == 0
    mode = int(local_buckling_mode(f, inc, ei, w, r, **geo))
    ex = float(buckled_extra_contact_N_per_m(f, ei, r, float(lateral_load_N_per_m(f, inc, w, k, share * k)), w))
    assert mode in (0, 1, 2) and np.isfinite(ex) and ex >= 0.0
    if ex > 0.0:
        assert mode >= 1  # extra contact only where the (local) sinusoidal criterion holds
