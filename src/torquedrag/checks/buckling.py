"""Buckling checks along a string: critical loads, buckling mode, wall contact of buckled pipe.

Sign convention: axial force ``F`` is positive in tension, negative in compression; a section
buckles when the compression ``P = -F`` exceeds the critical load.  Inputs are SI and broadcast
together as numpy arrays (profiles along MD); outputs are finite arrays.

``w_N_per_m`` is the buoyed (effective) weight per unit length and ``clearance_m`` the radial
clearance r = (hole diameter - pipe-body OD) / 2.  The pipe body, not the tool joint: the
critical loads are derived for the tube lying on the wall, and experiments with jointed pipe
found the sinusoidal load not significantly changed by tool joints (Duman, Miska & Kuru 2001);
a tool-joint r raises F_sin by sqrt(r_body / r_tj) and cuts Mitchell's contact by r_tj / r_body.

**Curved holes.**  The wall carries the lateral load per length of the unbuckled pipe,
q(F) = |w e_perp + F kappa| (gravity's normal part plus the axial force times the curvature
vector kappa; the soft-string contact force).  For compression P, written with the build rate
kappa_b (curvature component towards the high side: > 0 build, < 0 drop) and the rest
kappa_t^2 = |kappa|^2 - kappa_b^2 (turn),

    q(P) = sqrt((w sin(inc) + P kappa_b)^2 + (P kappa_t)^2).

Energy method (the derivation of Dawson & Paslay 1984 with this load): a lateral wave
theta = theta0 sin(p s) of the pipe on the wall of radius r costs, per length and theta0^2/4,
E I r^2 p^4 (bending) + q r (lifting against the lateral load; in a bend the compressed pipe
on the outer side has the longer path, so P kappa enters exactly like weight) - P r^2 p^2
(work of P).  The minimum over p (p^2 = P / (2 E I)) vanishes at

    P^2 = 4 E I q(P) / r,         i.e. F_sin = 2 sqrt(E I q / r) with q at the load itself.

Straight hole: q = w sin(inc), Dawson-Paslay.  Planar build (kappa_b = |kappa|):
F_sin = (2 E I kappa / r) (1 + sqrt(1 + r w sin(inc) / (E I kappa^2))) -- curvature holds the
compressed pipe against the outer (low) side and raises the load, as Wu & Juvkam-Wold (1995b)
state (and their loads tend to the straight-hole ones as kappa -> 0, as these do).  Planar drop
(kappa_b = -|kappa|): compression lifts the pipe off the low side and lowers the load,
F_sin = (2 E I kappa / r) (sqrt(1 + r w sin(inc) / (E I kappa^2)) - 1).  Both are the roots of
the relation above, derived here; build and drop sections are analysed in Wu & Juvkam-Wold
(1995b), Qiu, Miska & Volk (1998) and Mitchell (1999), whose texts were not at hand to compare
constants.  In general the smallest root of P^2 = c^2 4 E I q(P) / r is returned (c = 1
sinusoidal, c = ratio helical: the helical threshold in a bend keeps the straight-hole ratio;
the energy-method curved-hole helical loads of the literature are not used).  In a drop with
E I kappa^2 / r > w sin(inc) compression lifts the pipe to the HIGH side near P = w sin(inc) /
kappa, where it is stable again up to a second, much higher root; the critical load returned is
the first (onset) root, so the flag is conservative there.

**Wall contact of buckled pipe** (:func:`buckled_extra_contact_N_per_m`).  Mitchell's contact of
a helix on the wall is n(theta) = r P^2 / (4 E I) + q cos(theta) (Mitchell 1986; in inclined
holes Mitchell 1990 "Wall contact forces on helically buckled tubulars"): over a turn the lateral
load q averages out and the mean contact is r P^2/(4 E I), while the pipe stays on the wall
(n >= 0 everywhere) only while r P^2 / (4 E I) >= q, i.e. exactly above F_sin.  So the mean
contact is max(q, r P^2 / (4 E I)): the lateral load below F_sin, Mitchell's helical contact
well above it, continuous at F_sin (no jump at F_hel).  Between F_sin and F_hel (sinusoidal
regime) this gives q at onset and 2 q at Chen's F_hel: an interpolation between the two exact
end states, chosen in place of a sinusoidal-regime formula.  The solver adds
max(0, r P^2/(4 E I) - q) to its own contact force (which equals q for a soft string).

References
----------
* Dawson, R. & Paslay, P.R. 1984, "Drillpipe buckling in inclined holes", JPT 36(10), SPE-11167-PA.
* Lubinski, A. 1950, "A study of the buckling of rotary drilling strings", API Drilling and
  Production Practice, 178-214 (vertical string: 1.94 (E I w^2)^(1/3)).
* Chen, Y.-C., Lin, Y.-H. & Cheatham, J.B. 1990, "Tubing and casing buckling in horizontal
  wells", JPT 42(2), SPE-19176-PA (helical load = sqrt(2) x sinusoidal load).
* Wu, J. & Juvkam-Wold, H.C. 1995a, "Coiled tubing buckling implication in drilling and completing
  horizontal wells", SPE Drilling & Completion 10(1), SPE-26336-PA (vertical helical
  5.55 (E I w^2)^(1/3); horizontal helical on loading 2(2 sqrt 2 - 1) sqrt(E I w / r)).
* Wu, J. & Juvkam-Wold, H.C. 1995b, "The effect of wellbore curvature on tubular buckling and
  lockup", J. Energy Resour. Technol. 117(3), 214-218 (curved, build section).
* Qiu, W., Miska, S. & Volk, L. 1998, "Drill pipe/coiled tubing buckling analysis in a hole of
  constant curvature", SPE-39795 (build and drop sections).
* Mitchell, R.F. 1999, "A buckling criterion for constant-curvature wellbores", SPE Journal.
* Cunha, J.C. 2004, "Buckling of tubulars inside wellbores: a review on recent theoretical and
  experimental works", SPE Drilling & Completion 19(1), SPE-87895-PA (table of the above).
* Mitchell, R.F. 1986, "Simple frictional analysis of helical buckling of tubing",
  SPE Drilling Engineering 1(6), SPE-13064-PA (contact force w_c = r F^2 / (4 E I)).
* Mitchell, R.F. (1990, as cited in the review of this project), "Wall contact forces on helically
  buckled tubulars in inclined wells" (contact r F^2/(4 E I) + w sin(inc) cos(theta)).
* Duman, O.B., Miska, S. & Kuru, E. 2001, "Effect of tool joints on contact force and axial-force
  transfer in horizontal wellbores", SPE-72278-MS (tool joints do not change the sinusoidal
  load significantly; they raise the helical load by about 20 %).
"""
from __future__ import annotations

from enum import IntEnum

import numpy as np

from ..errors import InputError
from .strength import _checked

#: Lubinski (1950) vertical-hole sinusoidal coefficient: F = 1.94 (E I w^2)^(1/3).
LUBINSKI_VERTICAL_SINUSOIDAL = 1.94
#: Wu & Juvkam-Wold (1993-95, tabulated by Cunha 2004) energy-method vertical sinusoidal
#: coefficient, an alternative to Lubinski's.
WU_VERTICAL_SINUSOIDAL = 2.55
#: Wu & Juvkam-Wold (1995; Cunha 2004) vertical-hole helical coefficient: F = 5.55 (E I w^2)^(1/3).
WU_VERTICAL_HELICAL = 5.55
#: Chen, Lin & Cheatham (1990): F_hel / F_sin in inclined/horizontal hole.
CHEN_HELICAL_RATIO = float(np.sqrt(2.0))
#: Wu & Juvkam-Wold (1993/1995) helical-on-loading ratio 2 sqrt 2 - 1 = 1.83 (alternative).
WU_HELICAL_RATIO = float(2.0 * np.sqrt(2.0) - 1.0)


class BucklingMode(IntEnum):
    """Values returned by :func:`buckling_mode` and :func:`local_buckling_mode`."""

    NONE = 0
    SINUSOIDAL = 1
    HELICAL = 2


def _inputs(where: str, inc_rad, ei_Nm2, w_N_per_m, clearance_m):
    inc = _checked(where, "inc_rad", inc_rad, low=0.0, high=np.pi)
    ei = _checked(where, "ei_Nm2", ei_Nm2, low=0.0, strict=True)
    w = _checked(where, "w_N_per_m", w_N_per_m, low=0.0)
    r = _checked(where, "clearance_m", clearance_m, low=0.0, strict=True)
    return np.broadcast_arrays(inc, ei, w, r)


def _curvature(where: str, curvature_1_per_m, build_1_per_m):
    """(|kappa|, kappa_b) checked: |kappa| >= 0 and |kappa_b| <= |kappa| (1e-9 relative slack)."""
    k = _checked(where, "curvature_1_per_m", curvature_1_per_m, low=0.0)
    kb = _checked(where, "build_1_per_m", build_1_per_m)
    k, kb = np.broadcast_arrays(k, kb)
    bad = np.abs(kb) > k * (1.0 + 1e-9) + 1e-300
    if bad.any():
        i = int(np.argmax(bad.ravel()))
        raise InputError(where, f"build_1_per_m[{i}]" if kb.ndim else "build_1_per_m", kb.ravel()[i],
                         f"expected |build_1_per_m| <= curvature_1_per_m = {k.ravel()[i]!r} 1/m "
                         "(the build rate is the curvature's component towards the high side)")
    return k, np.clip(kb, -k, k)


def lateral_load_N_per_m(axial_force_N, inc_rad, w_N_per_m, curvature_1_per_m=0.0, build_1_per_m=0.0):
    """Lateral load per length the wall carries from the unbuckled pipe, q = |w e_perp + F kappa| [N/m].

    q = sqrt((w sin(inc) - F kappa_b)^2 + F^2 (kappa^2 - kappa_b^2)): gravity's normal part and
    the axial force F (tension > 0) pulled towards the centre of curvature, as the soft-string
    contact force (Johancsik et al. 1984; Sheppard et al. 1987).  ``build_1_per_m`` kappa_b is
    the curvature component towards the high side (> 0 building, < 0 dropping), |kappa_b| <=
    ``curvature_1_per_m``.  Compression (F < 0) adds to weight in a build, opposes it in a drop.
    """
    where = "buckling.lateral_load_N_per_m"
    f = _checked(where, "axial_force_N", axial_force_N)
    inc = _checked(where, "inc_rad", inc_rad, low=0.0, high=np.pi)
    w = _checked(where, "w_N_per_m", w_N_per_m, low=0.0)
    k, kb = _curvature(where, curvature_1_per_m, build_1_per_m)
    ws = w * np.abs(np.sin(inc))
    kt2 = np.maximum(k * k - kb * kb, 0.0)
    return np.sqrt((ws - f * kb) ** 2 + f * f * kt2)


def _critical(a, ws, kb, kt2):
    """Smallest P >= 0 where P^2 = a q(P) is crossed upwards, q(P) = sqrt((ws + P kb)^2 + P^2 kt2) [N].

    a = c^2 4 E I / r.  As |ws - P k| <= q <= ws + P k (k^2 = kb^2 + kt2) the root lies between
    the planar drop root ``lo`` and the planar build root ``hi``, which are exact when kt2 = 0.
    With a turn component: where kb >= 0 the quartic P^4 = a^2 q^2 has one positive root
    (Descartes' rule of signs) and a safeguarded Newton iteration in [lo, hi] finds it; where
    kb < 0 (a drop can have three roots: a window of buckling, then the pipe held on the high
    side) the first sign change is found on a 48-point geometric scan of [lo, hi] and refined by
    bisection.  ~1e-14 relative.  Vectorised.
    """
    a, ws, kb, kt2 = (np.array(v, dtype=float) for v in np.broadcast_arrays(a, ws, kb, kt2))
    k = np.sqrt(kb * kb + kt2)
    ak = a * k
    disc = np.sqrt(ak * ak + 4.0 * a * ws)
    hi = 0.5 * (ak + disc)                                    # root of P^2 = a (ws + P k)  (build)
    den = ak + disc
    lo = np.where(den > 0.0, 2.0 * a * ws / np.where(den > 0.0, den, 1.0), 0.0)  # P^2 = a (ws - P k)
    out = np.where(kb >= 0.0, hi, lo)                          # planar (kt2 = 0) build / drop: exact
    # a turn share below 1e-12 of the curvature changes the root by < 1e-12 relative: planar
    turn = (kt2 > 1e-12 * k * k) & (ws > 0.0) & (hi > lo)

    def f(p, A, W, B, T2):
        u = W + p * B
        return p * p - A * np.sqrt(u * u + p * p * T2)

    one = turn & (kb >= 0.0)
    if one.any():  # unique root: safeguarded Newton from hi (f(hi) >= 0) inside [lo, hi]
        A, W, B, T2, L, H = (v[one] for v in (a, ws, kb, kt2, lo, hi))
        p = H.copy()
        for _ in range(60):
            u = W + p * B
            q = np.sqrt(u * u + p * p * T2)
            fp = p * p - A * q
            H = np.where(fp > 0.0, p, H)
            L = np.where(fp <= 0.0, p, L)
            df = 2.0 * p - A * (u * B + p * T2) / np.maximum(q, 1e-300)
            nxt = p - fp / np.where(df > 0.0, df, np.inf)
            nxt = np.where((nxt > L) & (nxt < H), nxt, 0.5 * (L + H))
            done = np.abs(nxt - p) <= 1e-14 * p
            p = nxt
            if done.all():
                break
        out[one] = p
    multi = turn & (kb < 0.0)
    if multi.any():
        A, W, B, T2, L, H = (v[multi] for v in (a, ws, kb, kt2, lo, hi))
        # the scan starts at 1e-12 hi at the lowest: with a vanishing gravity load (inc ~ 1e-309) lo underflows
        # and hi / lo would overflow; a root below the floor is still bracketed by [lo, floor] (j = 0 below)
        G = np.maximum(L, 1e-12 * H)
        grid = G * (H / G) ** np.linspace(0.0, 1.0, 48)[:, None]
        grid[-1] = H
        pos = f(grid, A, W, B, T2) > 0.0
        pos[-1] = True                                         # f(hi) >= 0 (rounding aside)
        j = np.argmax(pos, axis=0)
        cols = np.arange(len(W))
        left = np.where(j > 0, grid[np.maximum(j - 1, 0), cols], L)
        right = grid[j, cols]
        for _ in range(52):
            mid = 0.5 * (left + right)
            up = f(mid, A, W, B, T2) > 0.0
            right = np.where(up, mid, right)
            left = np.where(up, left, mid)
        out[multi] = 0.5 * (left + right)
    return np.where(ws > 0.0, out, hi)  # ws = 0: q = P k, the root is a k (= hi); 0 if k = 0 too


def _bend_inputs(where, inc_rad, ei_Nm2, w_N_per_m, clearance_m, curvature_1_per_m, build_1_per_m):
    inc, ei, w, r = _inputs(where, inc_rad, ei_Nm2, w_N_per_m, clearance_m)
    k, kb = _curvature(where, curvature_1_per_m, build_1_per_m)
    inc, ei, w, r, k, kb = np.broadcast_arrays(inc, ei, w, r, k, kb)
    # |sin| so that inc in (pi/2, pi] (hole turning up) gives the same low-side support.
    return inc, ei, w, r, w * np.abs(np.sin(inc)), kb, np.maximum(k * k - kb * kb, 0.0)


def sinusoidal_critical_force_N(inc_rad, ei_Nm2, w_N_per_m, clearance_m, *, curvature_1_per_m=0.0,
                                build_1_per_m=0.0,
                                vertical_coefficient: float = LUBINSKI_VERTICAL_SINUSOIDAL) -> np.ndarray:
    """Compressive load for sinusoidal (lateral) buckling [N], >= 0.

    F_sin = max( c_v (E I w^2)^(1/3),  smallest P with P^2 = 4 E I q(P) / r )

    * Inclined straight hole (curvature 0): q = w sin(inc), Dawson & Paslay (1984),
      2 sqrt(E I w sin(inc) / r).
    * Curved hole: q(P) of :func:`lateral_load_N_per_m` (module docstring: derivation; planar
      build (2 E I kappa / r)(1 + sqrt(1 + r w sin(inc)/(E I kappa^2)), Wu & Juvkam-Wold 1995b;
      planar drop the same with sqrt(...) - 1).  ``curvature_1_per_m`` |kappa|,
      ``build_1_per_m`` its component towards the high side (+ build, - drop).
    * Vertical hole: Lubinski (1950) c_v = 1.94 (default).  1.94 is the classic, most
      widely used value, independent of clearance, and the lower (conservative) of the two
      published values; ``vertical_coefficient=WU_VERTICAL_SINUSOIDAL`` (2.55, Wu &
      Juvkam-Wold, energy method with wall contact, see Cunha 2004) is available.
    * Taking the maximum makes F_sin continuous in inc and non-zero at inc = 0, where
      Dawson-Paslay alone gives 0.  The vertical term dominates only for inc below a
      fraction of a degree for drill pipe (sin(inc*) = r (c_v/2)^2 (w / E I)^(1/3)).
      The vertical value is strictly the load at the bottom of a hanging vertical string;
      applying it locally is the usual T&D-software envelope.

    Parameters: ``inc_rad`` in [0, pi]; ``ei_Nm2`` > 0; ``w_N_per_m`` >= 0 buoyed weight;
    ``clearance_m`` > 0 radial clearance of the pipe body.  All broadcast.
    """
    where = "buckling.sinusoidal_critical_force_N"
    inc, ei, w, r, ws, kb, kt2 = _bend_inputs(where, inc_rad, ei_Nm2, w_N_per_m, clearance_m,
                                              curvature_1_per_m, build_1_per_m)
    cv = float(_checked(where, "vertical_coefficient", vertical_coefficient, low=0.0))
    vertical = cv * np.cbrt(ei * w**2)
    return np.maximum(vertical, _critical(4.0 * ei / r, ws, kb, kt2))


def helical_critical_force_N(inc_rad, ei_Nm2, w_N_per_m, clearance_m, *, curvature_1_per_m=0.0,
                             build_1_per_m=0.0, ratio: float = CHEN_HELICAL_RATIO,
                             vertical_coefficient: float = WU_VERTICAL_HELICAL) -> np.ndarray:
    """Compressive load for helical buckling [N], >= the sinusoidal load of the same inputs.

    F_hel = max( c_v (E I w^2)^(1/3),  smallest P with P^2 = ratio^2 4 E I q(P) / r )

    * Inclined straight hole: Chen, Lin & Cheatham (1990), ratio = sqrt 2, i.e.
      2 sqrt(2 E I w sin(inc)/r).  Chosen as default because it is the most widely used and the
      lower (conservative) published ratio; Wu & Juvkam-Wold's loading value 2 sqrt 2 - 1 = 1.83
      (``ratio=WU_HELICAL_RATIO``) is available.
    * Curved hole: the same lateral load q(P) as :func:`sinusoidal_critical_force_N`, with the
      straight-hole ratio (module docstring).
    * Vertical hole: Wu & Juvkam-Wold (1995a) c_v = 5.55 (helical buckling of a hanging
      vertical string under its own weight); Lubinski's 1.94 is for sinusoidal onset only.
    * Maximum of the two for the same continuity reason as :func:`sinusoidal_critical_force_N`.
      With the defaults F_hel >= F_sin everywhere (5.55 > 1.94 and sqrt 2 > 1).
    """
    where = "buckling.helical_critical_force_N"
    inc, ei, w, r, ws, kb, kt2 = _bend_inputs(where, inc_rad, ei_Nm2, w_N_per_m, clearance_m,
                                              curvature_1_per_m, build_1_per_m)
    k = float(_checked(where, "ratio", ratio, low=1.0))
    cv = float(_checked(where, "vertical_coefficient", vertical_coefficient, low=0.0))
    vertical = cv * np.cbrt(ei * w**2)
    return np.maximum(vertical, _critical(k * k * 4.0 * ei / r, ws, kb, kt2))


def buckling_mode(axial_force_N, f_sin_N, f_hel_N) -> np.ndarray:
    """Buckling state per station: 0 none, 1 sinusoidal, 2 helical (see :class:`BucklingMode`).

    A station is sinusoidal when the compression -F is strictly above ``f_sin_N`` and helical
    when it is strictly above ``f_hel_N``.  Requires 0 <= f_sin_N <= f_hel_N.  Returns int8.
    """
    where = "buckling.buckling_mode"
    f = _checked(where, "axial_force_N", axial_force_N)
    fs = _checked(where, "f_sin_N", f_sin_N, low=0.0)
    fh = _checked(where, "f_hel_N", f_hel_N, low=0.0)
    f, fs, fh = np.broadcast_arrays(f, fs, fh)
    bad = fh < fs
    if bad.any():
        i = int(np.argmax(bad.ravel()))
        raise InputError(where, f"f_hel_N[{i}]", fh.ravel()[i],
                         f"expected f_hel_N >= f_sin_N = {fs.ravel()[i]!r} N (arguments swapped?)")
    compression = -f
    mode = np.zeros(f.shape, dtype=np.int8)
    mode[compression > fs] = BucklingMode.SINUSOIDAL
    mode[compression > fh] = BucklingMode.HELICAL
    return mode


def local_buckling_mode(axial_force_N, inc_rad, ei_Nm2, w_N_per_m, clearance_m, *, curvature_1_per_m=0.0,
                        build_1_per_m=0.0, ratio: float = CHEN_HELICAL_RATIO,
                        vertical_sinusoidal: float = LUBINSKI_VERTICAL_SINUSOIDAL,
                        vertical_helical: float = WU_VERTICAL_HELICAL) -> np.ndarray:
    """Buckling state per station from the criterion at the actual load (int8, see :class:`BucklingMode`).

    Sinusoidal where P = -F > c_v,sin (E I w^2)^(1/3) and P^2 > 4 E I q(P) / r, helical where
    P > c_v,hel (E I w^2)^(1/3) and P^2 > ratio^2 4 E I q(P) / r, q the lateral load at that load
    (:func:`lateral_load_N_per_m`).  Equal to ``buckling_mode(F, F_sin, F_hel)`` with the
    critical loads of this module wherever the criterion has one root (straight holes, builds,
    turns); in a drop the pipe pushed to the high side above the onset load is stable again
    (mode 0) until the higher root, as the contact of :func:`buckled_extra_contact_N_per_m` says.
    """
    where = "buckling.local_buckling_mode"
    f = _checked(where, "axial_force_N", axial_force_N)
    inc, ei, w, r, ws, kb, kt2 = _bend_inputs(where, inc_rad, ei_Nm2, w_N_per_m, clearance_m,
                                              curvature_1_per_m, build_1_per_m)
    f, ei, w, r, ws, kb, kt2 = np.broadcast_arrays(f, ei, w, r, ws, kb, kt2)
    c = float(_checked(where, "ratio", ratio, low=1.0))
    p = -f
    u = ws + p * kb
    a = 4.0 * ei / r * np.sqrt(u * u + p * p * kt2)
    cb = np.cbrt(ei * w**2)
    mode = np.zeros(f.shape, dtype=np.int8)
    mode[(p > vertical_sinusoidal * cb) & (p * p > a)] = BucklingMode.SINUSOIDAL
    mode[(p > vertical_helical * cb) & (p * p > c * c * a)] = BucklingMode.HELICAL
    return mode


def helical_contact_force_N_per_m(axial_force_N, ei_Nm2, clearance_m, mode=None) -> np.ndarray:
    """Mitchell's mean wall contact of a helically buckled string, r F^2 / (4 E I) [N/m].

    Mitchell (1986); in an inclined or curved hole the lateral load averages out over a helix
    turn (module docstring), so this is the whole mean contact of a helix.  Zero where F >= 0,
    and, if ``mode`` (from :func:`buckling_mode`) is given, where it is not HELICAL.  For the
    contact to add to a T&D contact force use :func:`buckled_extra_contact_N_per_m`, which is
    continuous at the buckling load.
    """
    where = "buckling.helical_contact_force_N_per_m"
    f = _checked(where, "axial_force_N", axial_force_N)
    ei = _checked(where, "ei_Nm2", ei_Nm2, low=0.0, strict=True)
    r = _checked(where, "clearance_m", clearance_m, low=0.0, strict=True)
    f, ei, r = np.broadcast_arrays(f, ei, r)
    on = f < 0.0
    if mode is not None:
        m = np.asarray(mode)
        if not np.isin(m, (0, 1, 2)).all():
            raise InputError(where, "mode", mode, "expected buckling_mode() values 0, 1 or 2")
        on = on & (np.broadcast_to(m, f.shape) == BucklingMode.HELICAL)
    return np.where(on, r * f**2 / (4.0 * ei), 0.0)


def buckled_extra_contact_N_per_m(axial_force_N, ei_Nm2, clearance_m, lateral_load_N_per_m, w_N_per_m=0.0, *,
                                  vertical_coefficient: float = LUBINSKI_VERTICAL_SINUSOIDAL) -> np.ndarray:
    """Wall contact a buckled string adds to the unbuckled one [N/m], continuous in F.

    extra = max(0, r P^2 / (4 E I) - max(q, r F_v^2 / (4 E I))),  P = -F > 0, else 0

    with q = ``lateral_load_N_per_m`` (:func:`lateral_load_N_per_m`) and F_v = c_v (E I w^2)^(1/3)
    the vertical sinusoidal load (Lubinski).  The mean contact of the pipe on the wall is
    max(q, r P^2/(4 E I)) (module docstring: Mitchell's helix contact, in which the lateral load
    averages out, is valid from the load where it equals q, i.e. F_sin = 2 sqrt(E I q / r));
    the floor F_v makes it start at the vertical-hole load where q ~ 0.  So the extra is 0 up to
    the sinusoidal load of :func:`sinusoidal_critical_force_N` (straight hole, build) and grows
    continuously from there, to q at Chen's helical load and r P^2/(4 E I) - q beyond.
    """
    where = "buckling.buckled_extra_contact_N_per_m"
    f = _checked(where, "axial_force_N", axial_force_N)
    ei = _checked(where, "ei_Nm2", ei_Nm2, low=0.0, strict=True)
    r = _checked(where, "clearance_m", clearance_m, low=0.0, strict=True)
    q = _checked(where, "lateral_load_N_per_m", lateral_load_N_per_m, low=0.0)
    w = _checked(where, "w_N_per_m", w_N_per_m, low=0.0)
    cv = float(_checked(where, "vertical_coefficient", vertical_coefficient, low=0.0))
    f, ei, r, q, w = np.broadcast_arrays(f, ei, r, q, w)
    hc = r / (4.0 * ei)
    floor = hc * (cv * np.cbrt(ei * w**2)) ** 2
    return np.where(f < 0.0, np.maximum(hc * f * f - np.maximum(q, floor), 0.0), 0.0)


def intervals(md_m, mask) -> list[tuple[float, float]]:
    """Contiguous MD intervals ``[(md_top_m, md_bottom_m), ...]`` where ``mask`` is true.

    Each interval spans the first to the last true station of a run (a single true station
    gives a zero-length interval).  ``md_m`` must be 1-D, strictly increasing, same length as mask.
    """
    where = "buckling.intervals"
    md = _checked(where, "md_m", md_m)
    mk = np.asarray(mask)
    if md.ndim != 1:
        raise InputError(where, "md_m", md.shape, "expected a 1-D array of MD stations")
    if mk.shape != md.shape:
        raise InputError(where, "mask", mk.shape, f"expected the same shape as md_m {md.shape}")
    if mk.dtype != bool:
        if not np.isin(mk, (0, 1)).all():
            raise InputError(where, "mask", mask, "expected booleans (or 0/1)")
        mk = mk.astype(bool)
    d = np.diff(md)
    if (d <= 0).any():
        i = int(np.argmax(d <= 0)) + 1
        raise InputError(where, f"md_m[{i}]", md[i], "expected strictly increasing MD")
    edges = np.diff(np.concatenate(([0], mk.astype(np.int8), [0])))
    starts = np.flatnonzero(edges == 1)
    ends = np.flatnonzero(edges == -1) - 1
    return [(float(md[a]), float(md[b])) for a, b in zip(starts, ends)]
