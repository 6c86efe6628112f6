"""Stretch from the true axial force with the Poisson (ballooning) term (torquedrag.string.stretch).

Analytic references: Lamé + generalised Hooke (Lubinski, Althouse & Logan 1962): with one fluid inside
and outside, eps = F_e / (E A_s) - (1 - 2 nu) p / E; a string hanging in mud stretches by
dL = g L^2 / (2 E) [rho_s - 2 (1 - nu) rho_f]. The elastic string's stretch output at rest in a vertical,
frictionless, mud-filled hole must equal that closed form.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import torquedrag as td
from torquedrag.dynamics import make_string
from torquedrag.string.stretch import axial_strain, pressure_strain, true_axial_force_N
from torquedrag.units import G

E, NU, OD, ID, RHO_S, RHO_F, L_V = 2.1e11, 0.3, 0.127, 0.1086, 7850.0, 1200.0, 3000.0
A_O, A_I = math.pi * OD**2 / 4, math.pi * ID**2 / 4
A_S = A_O - A_I


def test_strain_terms_by_hand():
    p = 30e6
    assert true_axial_force_N(1e5, p, p, OD, ID) == pytest.approx(1e5 - p * A_S, abs=1e-6)   # cancellation
    assert pressure_strain(p, p, OD, ID, E, NU) == pytest.approx(-(1 - 2 * NU) * p / E, rel=1e-12)
    assert axial_strain(2e5, 0.0, 0.0, OD, ID, E, NU) == pytest.approx(2e5 / (E * A_S), rel=1e-14)
    # internal pressure alone shortens an open tube by 2 nu p_i A_i / (E A_s) (ballooning)
    assert axial_strain(0.0, p, 0.0, OD, ID, E, NU) == pytest.approx(-2 * NU * p * A_I / (E * A_S), rel=1e-14)
    with pytest.raises(td.InputError, match="poisson"):
        axial_strain(0.0, 0.0, 0.0, OD, ID, E, 0.5)
    with pytest.raises(td.InputError, match="od_m"):
        pressure_strain(p, p, ID, OD, E, NU)


def test_hanging_string_closed_form_integrated():
    n = 300
    z = (np.arange(n) + 0.5) * L_V / n                                  # element middles, vertical: TVD = MD
    f_e = (RHO_S - RHO_F) * G * A_S * (L_V - z)                        # buoyed weight below
    p = RHO_F * G * z
    f_a = true_axial_force_N(f_e, p, p, OD, ID)
    dl = float(np.sum(axial_strain(f_a, p, p, OD, ID, E, NU)) * L_V / n)
    closed = G * L_V**2 / (2 * E) * (RHO_S - 2 * (1 - NU) * RHO_F)
    assert dl == pytest.approx(closed, rel=1e-12)                      # midpoint rule is exact for linear
    effective_only = G * L_V**2 / (2 * E) * (RHO_S - RHO_F)
    assert effective_only / closed - 1 > 0.05                          # the term matters: 7 % here


@pytest.fixture(scope="module")
def mud_vertical(tmp_path_factory):
    d = tmp_path_factory.mktemp("mudv")
    (d / "v.csv").write_text(f"md_m,inc_deg,azi_deg\n0,0,0\n{L_V / 2:g},0,0\n{L_V:g},0,0\n")
    (d / "v.toml").write_text(f"""
name = "vertical uniform in mud"
[trajectory]
kind = "survey"
file = "v.csv"
[[string.section]]
name = "pipe"
od_m = {OD}
id_m = {ID}
density_kg_per_m3 = {RHO_S}
youngs_modulus_Pa = {E}
[hole]
diameter_m = 0.2159
[fluid]
mud_density_kg_per_m3 = {RHO_F}
[friction]
mu = 0.0
[model]
type = "soft"
ds_m = 10.0
""")
    return td.load_scenario(d / "v.toml")


def test_elastic_string_stretch_at_rest_is_the_true_force_stretch(mud_vertical):
    L = L_V - 20.0                                                     # the bit hangs off bottom
    s = make_string(mud_vertical, dynamics="elastic", bit_depth_m=L)
    o = s.step(0.1, 0.0, 0.0)
    closed = G * L**2 / (2 * E) * (RHO_S - 2 * (1 - NU) * RHO_F)
    assert o.stretch_m == pytest.approx(closed, rel=1e-3)
    assert abs(o.stretch_m / (G * L**2 / (2 * E) * (RHO_S - RHO_F)) - 1) > 0.05


def test_one_section_pressure_stretch_is_the_library_formula(mud_vertical):
    # the elastic string takes the one-section pressure stretch in closed form, -(1 - 2 nu) p / E per length
    # (pressure_strain with the same mud inside and out); it must be the library's term summed over the elements
    s = make_string(mud_vertical, dynamics="elastic", bit_depth_m=L_V - 20.0)
    s.step(0.1, 0.0, 0.0)
    lo = np.linspace(0.0, 1500.0, 41)[:-1]
    hi = lo + 1500.0 / 40
    pmud = RHO_F * G * 0.5 * (lo + hi)                       # vertical well: TVD = MD
    ref = float(np.sum(pressure_strain(pmud, pmud, OD, ID, E, NU) * (hi - lo)))
    assert s._pressure_stretch(1500.0, lo, hi) == pytest.approx(ref, rel=1e-12)
    assert ref == pytest.approx(-(1 - 2 * NU) * RHO_F * G * 1500.0 ** 2 / (2 * E), rel=1e-12)


def test_multi_section_pressure_stretch_is_the_library_formula():
    # three sections (drill pipe, HWDP, collars): the closed form per element with its length-averaged E equals
    # pressure_strain with the length-averaged diameters and E, summed over the elements
    sc = td.load_scenario(Path(__file__).resolve().parents[1] / "scenarios" / "real" / "land_well.toml")
    s = make_string(sc, dynamics="elastic")
    s.step(0.1, 0.0, 0.0)
    L = s.bit_depth_m
    lo = np.linspace(0.0, L, 61)[:-1]
    hi = lo + L / 60
    grid = td.prepare(sc).grid
    pmud = sc.fluid.mud_density_kg_per_m3 * G * np.interp(0.5 * (lo + hi), grid.s_m, grid.pos_m[:, 2])
    prop = lambda attr: sc.string.property_profile([getattr(x, attr) for x in sc.string.sections], L, lo, hi)  # noqa: E731
    ref = float(np.sum(pressure_strain(pmud, pmud, prop("od_m"), prop("id_m"), prop("youngs_modulus_Pa"), NU)
                       * (hi - lo)))
    assert s._pressure_stretch(L, lo, hi) == pytest.approx(ref, rel=1e-12)
