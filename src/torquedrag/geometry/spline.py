"""Piecewise polynomials and the cubic interpolating spline, in numpy alone.

The well axis (:mod:`torquedrag.geometry.axis`) is a piecewise polynomial curve; an XYZ table
is splined as in the paper (Sect. 2, Eqs. 1-6: a C2 cubic through the points, not-a-knot ends),
distortion tables by a natural cubic.  This module has what those need and nothing more, so
that building and evaluating a well axis does not import scipy (about half a second at every
start of a process: the command line, every FMU instantiation).

* :class:`PiecewisePolynomial`: pieces ``c[:, i]`` (highest power first) in the local variable
  ``x - breaks[i]``, values of any trailing shape, derivatives of any order, extrapolated by
  the first and last pieces (the conventions of scipy.interpolate.PPoly, which tests compare).
* :func:`cubic_spline`: the C2 cubic through (x_i, y_i) with not-a-knot or natural ends, from
  the slopes s_i = y'(x_i) that make the second derivative continuous (de Boor, *A Practical
  Guide to Splines*, 1978, ch. IV): a tridiagonal system, solved by Gaussian elimination with
  partial pivoting (the algorithm of LAPACK dgtsv; Golub & Van Loan, *Matrix Computations*,
  4th ed., 2013, Sect. 4.3), since a not-a-knot end row is not diagonally dominant.
"""
from __future__ import annotations

import math

import numpy as np

from ..errors import InputError

BOUNDARY_CONDITIONS = ("not-a-knot", "natural")


class PiecewisePolynomial:
    """A piecewise polynomial: ``c`` (order + 1, pieces, *shape), ``breaks`` (pieces + 1,) increasing.

    ``p(x, nu)`` is the ``nu``-th derivative at ``x`` (array, any shape): piece i serves
    breaks[i] <= x < breaks[i + 1] (the last piece also its right end and beyond, the first
    piece everything below breaks[0]); the result has shape x.shape + shape.
    """

    __slots__ = ("c", "x")

    def __init__(self, c, breaks):
        c = np.asarray(c, dtype=float)
        x = np.asarray(breaks, dtype=float)
        if c.ndim < 2 or x.ndim != 1 or c.shape[1] != len(x) - 1 or len(x) < 2:
            raise InputError("spline", "c", c.shape, f"expected (order + 1, {len(x) - 1}, ...) coefficients "
                                                     f"for {len(x)} breakpoints")
        if not (np.diff(x) > 0).all():
            raise InputError("spline", "breaks", "not increasing", "expected strictly increasing breakpoints")
        self.c = c
        self.x = x

    def __call__(self, x, nu: int = 0) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        flat = x.reshape(-1)
        k = np.clip(np.searchsorted(self.x, flat, side="right") - 1, 0, len(self.x) - 2)
        dx = flat - self.x[k]
        deg = self.c.shape[0] - 1
        tail = self.c.shape[2:]
        if nu > deg:
            return np.zeros(x.shape + tail)
        col = (slice(None),) + (None,) * len(tail)
        dxc = dx[col]
        # Horner on the nu-th derivative's coefficients: power p carries p! / (p - nu)!
        out = np.zeros((flat.size,) + tail)
        for p in range(deg, nu - 1, -1):
            f = float(math.factorial(p) // math.factorial(p - nu))
            out = out * dxc + f * self.c[deg - p, k]
        return out.reshape(x.shape + tail)


def _solve_tridiagonal(lower, diag, upper, rhs):
    """Solve A s = rhs for tridiagonal A (sub-, main and super-diagonal lists of floats; len(lower) =
    len(upper) = n - 1) and rhs (n, m): Gaussian elimination with partial pivoting (row swaps
    fill a second super-diagonal), then back substitution.  Returns (n, m).

    The factorisation is made once (plain floats: a Python loop over rows is faster than numpy on
    rows of three), then each right-hand column is carried through it.
    """
    n = len(diag)
    d = list(diag)
    du = list(upper) + [0.0]
    du2 = [0.0] * n
    dl = list(lower)
    fac = [0.0] * n
    swap = [False] * n
    for i in range(n - 1):
        di, li = d[i], dl[i]
        if abs(di) >= abs(li):  # no interchange
            if di == 0.0:
                break
            f = li / di
            d[i + 1] -= f * du[i]
        else:  # rows i and i + 1 interchanged
            f = di / li
            d[i] = li
            t = d[i + 1]
            d[i + 1] = du[i] - f * t
            du2[i] = du[i + 1]
            du[i + 1] = -f * du[i + 1]
            du[i] = t
            swap[i] = True
        fac[i] = f
    if 0.0 in d:
        raise InputError("spline", "points", "degenerate", "the spline's system is singular: check for "
                                                           "repeated points")
    cols = np.asarray(rhs, dtype=float).T.tolist()
    out = np.empty((n, len(cols)))
    for j, b in enumerate(cols):
        for i in range(n - 1):
            if swap[i]:
                b[i], b[i + 1] = b[i + 1], b[i] - fac[i] * b[i + 1]
            else:
                b[i + 1] -= fac[i] * b[i]
        x1 = b[n - 1] / d[n - 1]
        b[n - 1] = x1
        x2 = 0.0
        for i in range(n - 2, -1, -1):
            x0 = (b[i] - du[i] * x1 - du2[i] * x2) / d[i]
            b[i] = x0
            x1, x2 = x0, x1
        out[:, j] = b
    return out


def cubic_spline(x, y, bc: str = "not-a-knot") -> PiecewisePolynomial:
    """The C2 cubic spline through (x, y): x (n,) increasing, y (n, ...) [any unit]; ``bc``
    "not-a-knot" (the third derivative continuous at the second and last-but-one points;
    n >= 4) or "natural" (zero second derivative at both ends; n >= 2)."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    n = len(x)
    if bc not in BOUNDARY_CONDITIONS:
        raise InputError("spline", "bc", bc, f"expected one of {', '.join(BOUNDARY_CONDITIONS)}")
    if x.ndim != 1 or y.shape[:1] != (n,) or n < (4 if bc == "not-a-knot" else 2):
        raise InputError("spline", "points", y.shape, f"expected x (n,) and y (n, ...) with n >= "
                                                      f"{4 if bc == 'not-a-knot' else 2} for {bc} ends")
    if not (np.diff(x) > 0).all():
        raise InputError("spline", "x", "not increasing", "expected strictly increasing abscissae")
    tail = y.shape[1:]
    yy = y.reshape(n, -1)
    h = np.diff(x)
    slope = np.diff(yy, axis=0) / h[:, None]
    # interior rows i = 1 .. n-2: h_i s_{i-1} + 2 (h_{i-1} + h_i) s_i + h_{i-1} s_{i+1} = 3 (h_i m_{i-1} + h_{i-1} m_i)
    diag = np.empty(n)
    lower = np.empty(n - 1)   # A[i, i-1], i = 1 .. n-1
    upper = np.empty(n - 1)   # A[i, i+1], i = 0 .. n-2
    rhs = np.empty_like(yy)
    diag[1:-1] = 2.0 * (h[:-1] + h[1:])
    lower[:-1] = h[1:]
    upper[1:] = h[:-1]
    rhs[1:-1] = 3.0 * (h[1:, None] * slope[:-1] + h[:-1, None] * slope[1:])
    if bc == "natural":  # 2 s_0 + s_1 = 3 m_0;  s_{n-2} + 2 s_{n-1} = 3 m_{n-2}
        diag[0], upper[0], rhs[0] = 2.0, 1.0, 3.0 * slope[0]
        lower[-1], diag[-1], rhs[-1] = 1.0, 2.0, 3.0 * slope[-1]
    else:  # the first two (last two) intervals one cubic: third derivative continuous at x_1 (x_{n-2})
        d0 = h[0] + h[1]
        diag[0], upper[0] = h[1], d0
        rhs[0] = ((h[0] + 2.0 * d0) * h[1] * slope[0] + h[0] ** 2 * slope[1]) / d0
        d1 = h[-1] + h[-2]
        lower[-1], diag[-1] = d1, h[-2]
        rhs[-1] = (h[-1] ** 2 * slope[-2] + (2.0 * d1 + h[-1]) * h[-2] * slope[-1]) / d1
    s = _solve_tridiagonal(lower.tolist(), diag.tolist(), upper.tolist(), rhs)
    # Hermite cubic of each interval from its end values and slopes
    t = (s[:-1] + s[1:] - 2.0 * slope) / h[:, None]
    c = np.empty((4, n - 1, yy.shape[1]))
    c[0] = t / h[:, None]
    c[1] = (slope - s[:-1]) / h[:, None] - t
    c[2] = s[:-1]
    c[3] = yy[:-1]
    return PiecewisePolynomial(c.reshape((4, n - 1) + tail), x)
