"""Soft string on the smoothed survey axis vs an independent minimum-curvature soft-string march.

What a survey *means* in the industry is its minimum-curvature path: a circular arc per
survey interval (dogleg beta between the measured tangents over the interval's MD).  The
reference below is written here from that definition alone, sharing no code with torquedrag's
geometry or solver: on each arc the tangent is the spherical interpolation of the station
tangents and the curvature vector is its exact derivative,

    t(f) = [sin((1-f) beta) t1 + sin(f beta) t2] / sin beta,
    kappa(f) = dt/ds = beta / (dMD sin beta) [cos(f beta) t2 - cos((1-f) beta) t1],

and the soft-string (cable) equations of Johancsik et al. (1984) in their differential form
(Sheppard et al. 1987) are integrated along the arcs from the bit to the surface by RK4 with
<= 1 m steps, split at stations, section boundaries and friction intervals:

    dT/ds = -gamma t_z - mu (a/|v|) N,   dQ/ds = -mu r (omega r/|v|) N,
    N = | -gamma (e_z - t_z t) - T kappa |   (contact force per length, no bending stiffness),

with |v| = sqrt(a^2 + (omega r)^2 + v_reg^2).  Per arc this is exact for the minimum-curvature
geometry (the curvature jumps at every station; the smooth axis makes the same turning).
Acceptance (issue 14): force within 0.3 %, torque within 1 %.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

import torquedrag as td
from conftest import ROOT
from torquedrag.api import motion_for
from torquedrag.solver.core import solve_on_grid

SCENARIOS = [ROOT / "scenarios" / "real" / "land_well.toml", ROOT / "scenarios" / "horizontal" / "buckling.toml"]
OPS = ("trip_out", "trip_in", "rotate")


def _tangent(inc, azi):
    return np.array([math.sin(inc) * math.cos(azi), math.sin(inc) * math.sin(azi), math.cos(inc)])


class MinCurvSoftString:
    """Soft-string march on the minimum-curvature arcs of a survey (independent reference)."""

    def __init__(self, md, inc, azi):
        md = np.asarray(md, float)
        if md[0] > 0:  # tie to the surface with a vertical station at MD 0
            md = np.concatenate([[0.0], md])
            inc = np.concatenate([[0.0], inc])
            azi = np.concatenate([[azi[0]], azi])
        self.md = md
        self.t = np.array([_tangent(i, a) for i, a in zip(inc, azi)])

    def geometry(self, s):
        """Tangent and curvature vector at MD s on the minimum-curvature path."""
        i = min(max(int(np.searchsorted(self.md, s, side="right")) - 1, 0), len(self.md) - 2)
        t1, t2 = self.t[i], self.t[i + 1]
        d = self.md[i + 1] - self.md[i]
        f = (s - self.md[i]) / d
        beta = 2.0 * math.atan2(np.linalg.norm(t2 - t1), np.linalg.norm(t2 + t1))
        if beta < 1e-9:
            return (1 - f) * t1 + f * t2, (t2 - t1) / d
        sb = math.sin(beta)
        t = (math.sin((1 - f) * beta) * t1 + math.sin(f * beta) * t2) / sb
        kap = beta / (d * sb) * (math.cos(f * beta) * t2 - math.cos((1 - f) * beta) * t1)
        return t, kap

    def solve(self, scenario, motion, v_reg):
        """(hookload [N] without block weight, surface torque [N m]) with the bit at TD."""
        L = float(self.md[-1])
        rho = scenario.fluid.mud_density_kg_per_m3
        secs = scenario.string.sections  # from the bit up
        tops = [L]
        for s in secs[:-1]:
            tops.append(tops[-1] - s.length_m)
        # section k occupies MD (tops[k+1], tops[k]]; the top section runs to the surface
        bounds = [max(x, 0.0) for x in tops[1:]]
        fr = scenario.hole.friction
        ftops = np.asarray(fr.top_md_m, float)
        fmu = np.asarray(fr.mu, float)

        def props(s):
            k = 0
            while k < len(bounds) and s <= bounds[k]:
                k += 1
            sec = secs[min(k, len(secs) - 1)]
            mu = fmu[max(int(np.searchsorted(ftops, s, side="right")) - 1, 0)]
            return sec.buoyed_weight(rho), sec.contact_radius_m, mu

        a = motion.axial_velocity_m_per_s
        om = motion.omega_rad_per_s

        def rhs(s, T, smid):
            gam, r, mu = props(smid)  # properties of the piece (constant inside it)
            t, kap = self.geometry(s)
            eperp = np.array([0.0, 0.0, 1.0]) - t[2] * t
            N = np.linalg.norm(-gam * eperp - T * kap)
            v = math.sqrt(a * a + (om * r) ** 2 + v_reg ** 2)
            return -gam * t[2] - mu * (a / v) * N, -mu * r * (om * r / v) * N

        pts = set(self.md.tolist()) | set(b for b in bounds if 0 < b < L) | set(x for x in ftops if 0 < x < L)
        pts = sorted(p for p in pts if 0.0 <= p <= L)
        T = Q = 0.0
        for hi, lo in zip(pts[::-1][:-1], pts[::-1][1:]):
            n = max(1, int(math.ceil((hi - lo) / 1.0)))
            h = -(hi - lo) / n
            smid = 0.5 * (hi + lo)
            s = hi
            for _ in range(n):  # RK4 on (T, Q); Q does not feed back (soft string)
                k1 = rhs(s, T, smid)
                k2 = rhs(s + 0.5 * h, T + 0.5 * h * k1[0], smid)
                k3 = rhs(s + 0.5 * h, T + 0.5 * h * k2[0], smid)
                k4 = rhs(s + h, T + h * k3[0], smid)
                T += h / 6.0 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
                Q += h / 6.0 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
                s += h
        return T, Q


def _read(path):
    import tomllib

    with open(path, "rb") as f:
        raw = tomllib.load(f)
    from torquedrag.geometry.io import read_survey
    return td.load_scenario(path), read_survey(path.parent / raw["trajectory"]["file"])


@pytest.fixture(scope="module")
def cases():
    out = {}
    for p in SCENARIOS:
        sc, sv = _read(p)
        out[p.stem] = (sc, td.prepare(sc, ds_m=2.0), MinCurvSoftString(sv.md_m, sv.inc_rad, sv.azi_rad))
    return out


@pytest.mark.parametrize("name", [p.stem for p in SCENARIOS])
@pytest.mark.parametrize("op", OPS)
def test_soft_string_matches_minimum_curvature_march(cases, name, op):
    sc, prep, ref = cases[name]
    motion = motion_for(sc, op)  # trips: 0.3 m/s, no rotation; rotate: 60 rpm
    v_reg = sc.model.velocity_regularization_m_per_s
    r = solve_on_grid(prep.grid, sc.string, sc.hole, sc.fluid, motion, model="soft", buckling=False,
                      v_reg_m_per_s=v_reg, profiles=False)
    T_ref, Q_ref = ref.solve(sc, motion, v_reg)
    print(f"{name} {op}: force {r.surface_axial_force_N:.1f} vs {T_ref:.1f} N "
          f"({r.surface_axial_force_N / T_ref - 1:+.4%}), torque {r.surface_torque_Nm:.1f} vs {Q_ref:.1f} N m")
    assert r.surface_axial_force_N == pytest.approx(T_ref, rel=3e-3), (r.surface_axial_force_N, T_ref)
    if op == "rotate":
        assert Q_ref > 1e3
        assert r.surface_torque_Nm == pytest.approx(Q_ref, rel=1e-2), (r.surface_torque_Nm, Q_ref)
