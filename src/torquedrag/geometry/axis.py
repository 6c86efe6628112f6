"""Smooth well axis: a table -> a piecewise polynomial curve -> quantities per arc length.

* A **survey** (MD/INC/AZI) is a *quintic Hermite* curve in the survey MD: at every station
  it passes through the minimum-curvature position, has the *measured* unit tangent and a
  curvature vector blended from the two adjacent minimum-curvature arcs (see
  :func:`station_curvature`).  Position, tangent and curvature are continuous (C2), the
  tangent between two stations turns (nearly) along the great circle of the arc, so the
  total turning equals the sum of the survey's doglegs, and a straight or vertical stretch
  between two stations with equal tangents is exactly straight.
* An **XYZ table** has no tangents: it is splined as in the paper (Sect. 2, Eqs. 1-6 and
  22-26), a cubic spline (not-a-knot) in the table's MD or the chord length.

Every quantity is then expressed exactly as a derivative with respect to the true arc length
``s`` of that curve.  The MD a user sees is the survey's MD: at every station it is the
station's MD, in between it is the arc length stretched linearly over the interval (the
smoothed axis is a few 1e-5 of each interval longer or shorter than the survey says;
:attr:`WellAxis.md_mismatch_m`).  For an XYZ table the MD is the arc length.

No Frenet frame is needed: the solver works with the curvature vector ``kappa = dt/ds``
(zero on straight stretches, never undefined) and with ``phi = (d2t/ds2)_perp``.  A cubic
spline has a piecewise-constant third derivative, so ``phi`` (and dk_R/ds) jump at the
knots; the solver takes their derivative in finite-volume form, which turns those jumps into
the finite concentrated contact forces they are, and converges as the grid is refined.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import math

import numpy as np

from ..errors import InputError
from .spline import PiecewisePolynomial, cubic_spline
from .survey import DistortionTable, Survey, XYZTable, direction, minimum_curvature

# 8-point Gauss-Legendre on [0, 1]
_GL_X, _GL_W = np.polynomial.legendre.leggauss(8)
_GL_X = 0.5 * (_GL_X + 1.0)
_GL_W = 0.5 * _GL_W


@dataclass(frozen=True)
class TieOn:
    """What was added to tie a table to the surface (MD 0), for reporting."""

    added: bool
    md_m: float = 0.0
    note: str = ""


def _tkphi(a, b, c):
    """Unit tangent t, kappa = dt/ds [1/m] and phi = (d2t/ds2)_perp [1/m2] from the first three
    derivatives a, b, c (n, 3) of a curve with respect to any parameter (chain rule)."""
    s2 = np.einsum("ij,ij->i", a, a)
    sg = np.sqrt(s2)
    p = np.einsum("ij,ij->i", a, b)
    pdot = np.einsum("ij,ij->i", b, b) + np.einsum("ij,ij->i", a, c)
    t = a / sg[:, None]
    kap = (b * s2[:, None] - a * p[:, None]) / (s2 * s2)[:, None]
    kdot = (c * s2[:, None] + b * p[:, None] - a * pdot[:, None]) / (s2 * s2)[:, None] \
        - 4.0 * p[:, None] * (b * s2[:, None] - a * p[:, None]) / (s2 ** 3)[:, None]
    t2 = kdot / sg[:, None]
    phi = t2 - np.einsum("ij,ij->i", t2, t)[:, None] * t
    return t, kap, phi


@dataclass(frozen=True, eq=False)
class WellAxis:
    """A smooth (C2) well axis; evaluate it at MD ``md_m`` [m].

    ``spline`` is a piecewise polynomial (:class:`~torquedrag.geometry.spline.PiecewisePolynomial`) in the parameter ``u`` with breakpoints
    ``knots_u``; ``knots_arc_m`` is its arc length at the knots and ``knots_md_m`` the MD
    there (the survey's MD; for an XYZ table the arc length itself).  Build with
    :func:`axis_from_survey`, :func:`axis_from_xyz` or :func:`axis_from_points`.
    """

    spline: PiecewisePolynomial
    knots_u: np.ndarray
    knots_md_m: np.ndarray  # MD at the knots (survey MD, or the arc length)
    tie_on: TieOn = field(default_factory=lambda: TieOn(False))
    source: str = ""
    knots_arc_m: np.ndarray = None  # arc length at the knots (None: equal to knots_md_m)

    def __post_init__(self):
        if self.knots_arc_m is None:
            object.__setattr__(self, "knots_arc_m", self.knots_md_m)

    @property
    def total_md_m(self) -> float:
        """MD of the last point [m] (a survey's TD)."""
        return float(self.knots_md_m[-1])

    @property
    def md_mismatch_m(self) -> float:
        """Largest |arc length - MD| at the knots [m]: how far the smoothed axis's own length
        departs from the survey's MD (0 for an XYZ table)."""
        return float(np.max(np.abs(self.knots_arc_m - self.knots_md_m)))

    def arc_of_md(self, md_m) -> np.ndarray:
        """Arc length [m] of the smoothed axis at MD [m] (linear in each knot interval)."""
        return np.interp(np.asarray(md_m, dtype=float), self.knots_md_m, self.knots_arc_m)

    # -- arc length <-> spline parameter ------------------------------------------------
    def _speed(self, u):
        return np.linalg.norm(self.spline(u, 1), axis=-1)

    def _arc_from_knot(self, k, u):
        """Arc length from knot k to u (same interval), Gauss-Legendre (exact to ~1e-12)."""
        u0 = self.knots_u[k]
        du = u - u0
        pts = u0[..., None] + du[..., None] * _GL_X
        sp = self._speed(pts.reshape(-1)).reshape(pts.shape)
        return du * (sp @ _GL_W)

    def u_of_md(self, md_m) -> np.ndarray:
        """Spline parameter at MD [m] (MD -> arc length, then Newton on the exact arc length)."""
        md = np.atleast_1d(np.asarray(md_m, dtype=float))
        arc = np.interp(md, self.knots_md_m, self.knots_arc_m)
        u = np.interp(md, self.knots_md_m, self.knots_u)
        for _ in range(8):
            k = np.clip(np.searchsorted(self.knots_u, u, side="right") - 1, 0, len(self.knots_u) - 2)
            s = self.knots_arc_m[k] + self._arc_from_knot(k, u)
            du = (arc - s) / self._speed(u)
            u = np.clip(u + du, self.knots_u[0], self.knots_u[-1])
            if np.max(np.abs(du)) < 1e-11 * max(1.0, self.total_md_m):
                break
        return u

    def _piece_derivs(self, k, x):
        """First three derivatives (n, 3) of polynomial piece(s) ``k`` at local parameter ``x``
        (one-sided values at a breakpoint: piece k at x = its length is the left limit)."""
        c = self.spline.c  # (order+1, pieces, 3), highest power first
        deg = c.shape[0] - 1
        k = np.asarray(k)
        x = np.asarray(x, dtype=float)
        out = []
        for nu in (1, 2, 3):
            acc = np.zeros((k.size, 3))
            for p in range(nu, deg + 1):  # term coef * x^p, p-th power has index deg - p
                f = math.factorial(p) / math.factorial(p - nu)
                acc += f * c[deg - p, k, :] * (x ** (p - nu))[:, None]
            out.append(acc)
        return out

    def phi_jumps(self):
        """Interior knots where phi = (d2t/ds2)_perp jumps: (MD [m], jump phi(+) - phi(-) [1/m2]).

        A C2 piecewise polynomial has a continuous curvature but a jumping third derivative:
        for a stiff string each jump is a concentrated wall force EI * jump [N] at that MD
        (the shear force -EI phi of Eq. 17 changes there by that amount).
        """
        n = len(self.knots_u)
        if n < 3:
            return np.zeros(0), np.zeros((0, 3))
        k = np.arange(n - 2)
        hl = np.diff(self.knots_u)[:-1]
        _, _, phl = _tkphi(*self._piece_derivs(k, hl))
        _, _, phr = _tkphi(*self._piece_derivs(k + 1, np.zeros(n - 2)))
        return self.knots_md_m[1:-1].copy(), phr - phl

    # -- geometry ------------------------------------------------------------------------
    def position_m(self, md_m) -> np.ndarray:
        """(n, 3) north, east, TVD [m] at MD [m]."""
        return self.spline(self.u_of_md(md_m))

    def frame(self, md_m):
        """Tangent t, curvature vector kappa = dt/ds [1/m] and phi = (d2t/ds2)_perp [1/m2].

        Exact derivatives of the curve with respect to its arc length (chain rule on the
        parameter u); returns arrays of shape (n, 3).
        """
        u = self.u_of_md(md_m)
        return _tkphi(self.spline(u, 1), self.spline(u, 2), self.spline(u, 3))

    def inclination_azimuth_rad(self, md_m):
        """Inclination [rad] and azimuth [rad, 0..2pi) of the smoothed axis at MD [m]."""
        t, _, _ = self.frame(md_m)
        inc = np.arctan2(np.hypot(t[:, 0], t[:, 1]), t[:, 2])
        azi = np.mod(np.arctan2(t[:, 1], t[:, 0]), 2 * np.pi)
        return inc, azi


def _check_ends(where: str, pts: np.ndarray) -> None:
    if not np.isfinite(pts).all():
        raise InputError(where, "points", "non-finite", "expected finite coordinates")


def axis_from_points(points_m, u=None, *, source: str = "points", tie_on: TieOn | None = None) -> WellAxis:
    """Cubic spline (not-a-knot) through (n, 3) points [m] with parameter ``u`` (default chord length).

    MD 0 is the first point.  Arc length is computed exactly from the spline.
    """
    pts = np.asarray(points_m, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 3 or len(pts) < 2:
        raise InputError(source, "points", pts.shape, "expected an (n >= 2, 3) table of north, east, TVD")
    _check_ends(source, pts)
    if u is None:
        u = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
    u = np.asarray(u, dtype=float)
    if (np.diff(u) <= 0).any():
        i = int(np.argmax(np.diff(u) <= 0)) + 1
        raise InputError(source, f"point[{i}]", tuple(pts[i]), "repeats the previous point or MD does not increase")
    bc = "not-a-knot" if len(pts) >= 4 else "natural"
    sp = cubic_spline(u, pts, bc)
    return _with_arc_length(WellAxis(sp, u, np.zeros_like(u), tie_on or TieOn(False), source), md_m=None)


def _with_arc_length(ax: WellAxis, md_m) -> WellAxis:
    """Fill the knots' arc length (exact, Gauss-Legendre); MD = ``md_m`` or the arc length."""
    u = ax.knots_u
    k = np.arange(len(u) - 1)
    object.__setattr__(ax, "knots_arc_m", np.zeros_like(u))  # _arc_from_knot needs only knots_u
    seg = ax._arc_from_knot(k, u[1:])
    arc = np.concatenate([[0.0], np.cumsum(seg)])
    object.__setattr__(ax, "knots_arc_m", arc)
    object.__setattr__(ax, "knots_md_m", arc if md_m is None else np.asarray(md_m, dtype=float))
    return ax


#: length [m] over which the smooth axis changes from one minimum-curvature arc to the next
#: (centred on the station; shorter where the station's intervals are shorter than it)
TRANSITION_LENGTH_m = 30.0


def axis_from_survey(survey: Survey, transition_length_m: float = TRANSITION_LENGTH_m) -> WellAxis:
    """Survey (MD/INC/AZI) -> the minimum-curvature arcs, made curvature-continuous at the stations.

    Away from the stations the axis *is* the minimum-curvature path (each interval a circular
    arc).  Where the curvature vector jumps at a station, the arcs are replaced over
    ``transition_length_m`` centred on it (at most half of each adjacent interval) by two
    quintic Hermite pieces: at the zone's ends they have the arcs' position, tangent and
    curvature, at the station its minimum-curvature position, the *measured* tangent and the
    blended curvature of :func:`station_curvature`.  The axis is C2 (continuous curvature),
    passes through every station with a curvature change with the survey's tangent (and
    through the others, which lie on the arcs, where no transition covers them), and does
    not depend on the station spacing: stations added on an arc change nothing.  The
    parameter is the survey MD, so the model's MD at every station is the survey's.

    A first station below MD 0 is tied to the surface by a station at MD 0 with
    inclination 0 and the first station's azimuth (a straight vertical section when the
    first station is vertical, a minimum-curvature arc otherwise).
    """
    md, inc, azi = survey.md_m, survey.inc_rad, survey.azi_rad
    tie = TieOn(False)
    if md[0] > 0.0:
        tie = TieOn(True, float(md[0]),
                    f"tie-on: vertical section added from MD 0 to the first station at MD {md[0]:.2f} m")
        md = np.concatenate([[0.0], md])
        inc = np.concatenate([[0.0], inc])
        azi = np.concatenate([[azi[0]], azi])
    md = np.asarray(md, dtype=float)
    pos = minimum_curvature(md, inc, azi)
    t = direction(inc, azi)
    start, end = _arc_end_curvatures(md, t)
    kst = station_curvature(md, t)
    dmd = np.diff(md)
    half = 0.5 * float(transition_length_m)
    n = len(md)
    # corner stations: the curvature vector jumps there (the ends bound the zones)
    corner = np.zeros(n, dtype=bool)
    corner[0] = corner[-1] = True
    if n > 2 and half > 0.0:
        L, R = end[:-1], start[1:]
        scale = np.maximum(np.linalg.norm(L, axis=1), np.linalg.norm(R, axis=1))
        corner[1:-1] = np.linalg.norm(L - R, axis=1) > 1e-9 * scale + 1e-15
    ci = np.flatnonzero(corner)
    # a transition zone [ul, ur] around every interior corner c, at most half way to its corner neighbours
    a_, c, b_ = ci[:-2], ci[1:-1], ci[2:]
    hl = np.minimum(half, 0.5 * (md[c] - md[a_]))
    hr = np.minimum(half, 0.5 * (md[b_] - md[c]))
    ul, ur = md[c] - hl, md[c] + hr
    jl = np.clip(np.searchsorted(md, ul, side="right") - 1, 0, n - 2)
    jr = np.clip(np.searchsorted(md, ur, side="right") - 1, 0, n - 2)
    pl, tl, kl = _on_arcs(pos, t, dmd, jl, (ul - md[jl]) / dmd[jl])
    pr, tr, kr = _on_arcs(pos, t, dmd, jr, (ur - md[jr]) / dmd[jr])
    # stations on an arc (no curvature change) outside the zones, and the ends; a station added on the
    # arc inside a transition tells nothing new (zones are ordered and meet at most at their ends)
    plain = ~corner
    plain[0] = plain[-1] = True
    if len(c):
        z = np.searchsorted(ul, md, side="left") - 1   # the last zone with ul < md
        inside = np.zeros(n, dtype=bool)
        for zz in (z, z - 1):                           # and its left neighbour (zones may touch)
            ok = zz >= 0
            inside[ok] |= (ul[zz[ok]] < md[ok]) & (md[ok] < ur[zz[ok]])
        plain &= ~inside
    si = np.flatnonzero(plain)
    ks = np.empty((len(si), 3))
    mid = (si > 0) & (si < n - 1)
    ks[mid] = 0.5 * (end[si[mid] - 1] + start[si[mid]])
    ks[si == 0] = start[0]
    ks[si == n - 1] = end[-1]
    # all knots: zone knots (ul, corner, ur per zone, in order; at an equal u the later one wins) before
    # the plain stations (which never replace a zone knot at the same u)
    nz = len(c)
    u_all = np.concatenate([np.stack([ul, md[c], ur], axis=1).reshape(-1), md[si]])
    rank = np.concatenate([np.arange(3 * nz), np.full(len(si), -1)])
    p_all = np.concatenate([np.stack([pl, pos[c], pr], axis=1).reshape(-1, 3), pos[si]])
    t_all = np.concatenate([np.stack([tl, t[c], tr], axis=1).reshape(-1, 3), t[si]])
    k_all = np.concatenate([np.stack([kl, kst[c], kr], axis=1).reshape(-1, 3), ks])
    order = np.lexsort((rank, u_all))
    us = u_all[order]
    last = np.ones(len(us), dtype=bool)
    last[:-1] = us[1:] != us[:-1]
    order = order[last]
    us = us[last]
    # drop knots within 1e-9 relative of the previous one kept (the first at MD 0 stays)
    tol = 1e-9 * np.maximum(1.0, np.abs(us))
    keep = np.ones(len(us), dtype=bool)
    for k in np.flatnonzero(~(us[1:] > us[:-1] + tol[1:])) + 1:
        j = k - 1
        while not keep[j]:
            j -= 1
        keep[k] = us[k] > us[j] + tol[k]
    order = order[keep]
    ku = u_all[order]
    kp, kt, kk = p_all[order], t_all[order], k_all[order]
    pp = quintic_hermite(ku, kp, kt, kk)
    ax = WellAxis(pp, ku, ku.copy(), tie, survey.source)
    return _with_arc_length(ax, md_m=ku)


def _on_arcs(pos, t, dmd, i, f):
    """Position, tangent and curvature (each (m, 3)) at fractions f of survey intervals i (the
    minimum-curvature arcs: slerp of the station tangents, curvature normal to the tangent)."""
    t1, t2 = t[i], t[i + 1]
    d = dmd[i]
    beta = 2.0 * np.arctan2(np.linalg.norm(t2 - t1, axis=1), np.linalg.norm(t2 + t1, axis=1))
    big = beta > 1e-9
    tf = np.empty_like(t1)
    kf = np.empty_like(t1)
    rf = np.ones_like(beta)
    if big.any():
        b, fb, b1, b2 = beta[big], f[big], t1[big], t2[big]
        sb = np.sin(b)
        tf[big] = (np.sin((1 - fb) * b)[:, None] * b1 + np.sin(fb * b)[:, None] * b2) / sb[:, None]
        kf[big] = (b / (d[big] * sb))[:, None] * (np.cos(fb * b)[:, None] * b2 - np.cos((1 - fb) * b)[:, None] * b1)
        bf = fb * b
        r = 1.0 + bf * bf / 12.0
        tb = bf > 1e-7
        r[tb] = 2.0 / bf[tb] * np.tan(bf[tb] / 2.0)
        rf[big] = r
    sm = ~big
    if sm.any():
        fs, s1, s2 = f[sm][:, None], t1[sm], t2[sm]
        v = (1 - fs) * s1 + fs * s2
        tf[sm] = v / np.linalg.norm(v, axis=1)[:, None]
        kf[sm] = (s2 - s1) / d[sm][:, None]
    pf = pos[i] + (0.5 * f * d)[:, None] * (t1 + tf) * rf[:, None]
    kf = kf - (kf * tf).sum(axis=1)[:, None] * tf
    return pf, tf, kf


def _arc_end_curvatures(md_m, t):
    """Curvature vectors [1/m] of each minimum-curvature arc at its start and at its end.

    The arc from t1 to t2 (dogleg beta over dMD) is t(f) = slerp(t1, t2, f); its curvature
    vector dt/ds is (beta / (dMD sin beta)) (t2 - t1 cos beta) at the start and
    (beta / (dMD sin beta)) (t2 cos beta - t1) at the end (beta / sin beta -> 1 as beta -> 0).
    """
    t1, t2 = t[:-1], t[1:]
    dmd = np.diff(md_m)
    beta = 2.0 * np.arctan2(np.linalg.norm(t2 - t1, axis=1), np.linalg.norm(t2 + t1, axis=1))
    cb = np.cos(beta)[:, None]
    big = beta > 1e-6
    fac = np.ones_like(beta)
    fac[big] = beta[big] / np.sin(beta[big])
    fac = (fac / dmd)[:, None]
    start = fac * (t2 - t1 * cb)
    end = fac * (t2 * cb - t1)
    # exactly normal to the station tangents (rounding)
    start -= np.einsum("ij,ij->i", start, t1)[:, None] * t1
    end -= np.einsum("ij,ij->i", end, t2)[:, None] * t2
    return start, end


def station_curvature(md_m, t) -> np.ndarray:
    """Curvature vector (n, 3) [1/m] the smooth axis gets at each survey station.

    Minimum curvature has a curvature jump at every station, from the end of the arc above
    (L) to the start of the arc below (R).  The blend

        kappa_i = (|R| L + |L| R) / (|L| + |R|) * (1 + cos theta) / 2,   cos theta = L.R / (|L| |R|)

    is the arcs' common curvature where they agree (a circle is reproduced), their harmonic
    mean when parallel, and zero next to a straight interval (kick-off, end of build, a
    vertical section) or where the arcs turn opposite ways: the curvature change is then
    made inside the curved interval, so straight stretches stay exactly straight.  The
    factor (1 + cos theta)/2 shrinks it where the plane of the dogleg turns at the station
    (noisy real surveys): between two stations the tangent then stays close to the great
    circle of the arc, and the total turning of the axis stays within a few 0.1 % of the
    sum of the doglegs (a smooth path through the corners of the tangent polygon is longer
    than the polygon; Volve F-4: +0.24 %).  The end stations take their one arc's curvature.
    """
    start, end = _arc_end_curvatures(np.asarray(md_m, dtype=float), t)
    n = len(t)
    out = np.empty((n, 3))
    out[0] = start[0]
    out[-1] = end[-1]
    L, R = end[:-1], start[1:]
    nl = np.linalg.norm(L, axis=1)
    nr = np.linalg.norm(R, axis=1)
    den = nl + nr
    ok = den > 1e-300
    blend = np.zeros_like(L)
    blend[ok] = (nr[ok, None] * L[ok] + nl[ok, None] * R[ok]) / den[ok, None]
    cos = np.einsum("ij,ij->i", L, R) / np.maximum(nl * nr, 1e-300)
    out[1:-1] = blend * (0.5 * (1.0 + np.clip(cos, -1.0, 1.0)))[:, None]
    return out


_QH_INV = np.linalg.inv(np.array([[1.0, 1.0, 1.0], [3.0, 4.0, 5.0], [6.0, 12.0, 20.0]]))


def quintic_hermite(u, p, d1, d2) -> PiecewisePolynomial:
    """Piecewise quintic ((n-1) pieces, values (3,)) with the given values ``p``, first
    ``d1`` and second ``d2`` derivatives at the breakpoints ``u`` (each (n, 3)): C2."""
    u = np.asarray(u, dtype=float)
    h = np.diff(u)[:, None]
    p0, p1 = p[:-1], p[1:]
    v0, v1 = d1[:-1], d1[1:]
    a0, a1 = d2[:-1], d2[1:]
    # P(x) = p0 + v0 x + a0 x^2/2 + c3 x^3 + c4 x^4 + c5 x^5; X = c3 h^3, Y = c4 h^4, Z = c5 h^5
    r = p1 - p0 - v0 * h - 0.5 * a0 * h * h
    s = (v1 - v0 - a0 * h) * h
    q = (a1 - a0) * h * h
    X = _QH_INV[0, 0] * r + _QH_INV[0, 1] * s + _QH_INV[0, 2] * q
    Y = _QH_INV[1, 0] * r + _QH_INV[1, 1] * s + _QH_INV[1, 2] * q
    Z = _QH_INV[2, 0] * r + _QH_INV[2, 1] * s + _QH_INV[2, 2] * q
    c = np.stack([Z / h ** 5, Y / h ** 4, X / h ** 3, 0.5 * a0, v0, p0])
    return PiecewisePolynomial(c, u)


#: survey station spacing of :func:`densify_survey` [m] (a helper for tests and plans; the axis
#: needs no densification: it honours the stations' tangents)
MAX_STATION_SPACING_m = 30.0


def densify_survey(md_m, inc_rad, azi_rad, max_spacing_m: float = MAX_STATION_SPACING_m):
    """Stations every <= ``max_spacing_m`` along each minimum-curvature arc.

    Points interpolated *on* the circular arcs (tangent by spherical interpolation, hence the
    same arc): the same well in minimum-curvature terms, surveyed more densely.
    """
    md = np.asarray(md_m, dtype=float)
    t = direction(inc_rad, azi_rad)
    out_md, out_t = [md[0]], [t[0]]
    for i in range(len(md) - 1):
        d = md[i + 1] - md[i]
        n = int(np.ceil(d / max_spacing_m - 1e-9))
        if n > 1:
            t1, t2 = t[i], t[i + 1]
            beta = 2.0 * np.arctan2(np.linalg.norm(t2 - t1), np.linalg.norm(t2 + t1))
            for k in range(1, n):
                f = k / n
                if beta > 1e-9:
                    v = (np.sin((1 - f) * beta) * t1 + np.sin(f * beta) * t2) / np.sin(beta)
                else:
                    v = (1 - f) * t1 + f * t2
                out_md.append(md[i] + f * d)
                out_t.append(v / np.linalg.norm(v))
        out_md.append(md[i + 1])
        out_t.append(t[i + 1])
    T = np.array(out_t)
    inc = np.arctan2(np.hypot(T[:, 0], T[:, 1]), T[:, 2])
    azi = np.mod(np.arctan2(T[:, 1], T[:, 0]), 2 * np.pi)
    return np.array(out_md), inc, azi


def axis_from_xyz(table: XYZTable, distortion: DistortionTable | None = None) -> WellAxis:
    """XYZ table (+ optional distortion offsets by MD, paper Sect. 3) -> smooth axis.

    Positions are offsets from the wellhead (north, east, TVD down).  A table whose first
    point lies below the surface (TVD > 0) is tied to it by a vertical section from the
    point straight above it, stated in the note; a first point at TVD 0 is the wellhead
    (north/east are shifted to make it the origin).  With an MD column, the first point's
    MD must then equal its TVD.  Distortions are interpolated by a natural cubic spline over
    the table's MD (zero outside it) and added at each point's MD, as the paper builds its
    tortuous cases 1 and 2 (x = x0 + dx at the same s).
    """
    w = table.source
    pts = table.points_m.copy()
    u = None if table.md_m is None else table.md_m.copy()
    tie = TieOn(False)
    z0 = float(pts[0, 2])
    if z0 < -1e-9:
        raise InputError(w, "tvd_m[0]", z0, "expected TVD >= 0 (positive down from the wellhead)")
    if u is not None and abs(u[0] - max(z0, 0.0)) > 1e-6 * max(1.0, u[0]):
        raise InputError(w, "md_m[0]", float(u[0]),
                         f"the first point must be the wellhead (MD 0, TVD 0) or lie straight below it "
                         f"(MD = TVD = {z0:g}); add the surface point")
    if z0 > 1e-9:
        tie = TieOn(True, z0, f"tie-on: vertical section added from the surface to the first point at TVD {z0:.2f} m")
        pts = np.vstack([[pts[0, 0], pts[0, 1], 0.0], pts])
        if u is not None:
            u = np.concatenate([[0.0], u])
    pts[:, :2] -= pts[0, :2]
    if distortion is not None:
        if u is None:
            u = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
        pts = pts + distortion_at(distortion, u)
    return axis_from_points(pts, u=u, source=w, tie_on=tie)


def distortion_at(distortion: DistortionTable, md_m) -> np.ndarray:
    """Offsets (n, 3) [m] of a distortion table at MD [m]: natural cubic spline, zero outside."""
    md = np.asarray(md_m, dtype=float)
    tab = np.c_[distortion.dnorth_m, distortion.deast_m, distortion.dtvd_m] * distortion.scale
    sp = cubic_spline(distortion.md_m, tab, "natural")
    out = sp(md)
    outside = (md < distortion.md_m[0]) | (md > distortion.md_m[-1])
    out[outside] = 0.0
    return out
