"""geometry.spline: the cubic spline and piecewise polynomials the well axis is built from (no scipy).

Analytic checks: not-a-knot reproduces any cubic exactly (its unique C2 interpolant with a continuous
third derivative at the second and last-but-one points is the cubic itself, de Boor 1978, ch. IV);
a natural spline reproduces a straight line and has zero second derivative at both ends; every spline
is C2 at its knots.  scipy.interpolate (a test dependency only) is the independent reference for
arbitrary data: the same interpolant to rounding.
"""
from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from torquedrag.errors import InputError
from torquedrag.geometry.spline import PiecewisePolynomial, cubic_spline


@st.composite
def tables(draw, min_n=2):
    n = draw(st.integers(min_n, 30))
    h = np.array(draw(st.lists(st.floats(1e-2, 1e3), min_size=n - 1, max_size=n - 1)))
    y = np.array(draw(st.lists(st.lists(st.floats(-1e4, 1e4), min_size=3, max_size=3), min_size=n, max_size=n)))
    return np.concatenate([[0.0], np.cumsum(h)]), y


def test_not_a_knot_reproduces_a_cubic_exactly():
    # closed form: the cubic itself is the not-a-knot interpolant of its own samples
    x = np.array([0.0, 0.7, 2.9, 3.1, 5.0, 8.5, 9.0, 13.0])
    P = np.polynomial.Polynomial([1.5, -2.0, 0.3, -0.07])
    sp = cubic_spline(x, P(x)[:, None])
    xx = np.linspace(-2.0, 15.0, 341)   # extrapolation too: the end pieces are the cubic
    for nu in range(4):
        np.testing.assert_allclose(sp(xx, nu)[:, 0], P.deriv(nu)(xx), rtol=1e-11, atol=1e-11 * 10 ** (3 - nu))


def test_natural_spline_of_a_line_is_the_line_with_zero_end_curvature():
    x = np.array([0.0, 1.0, 1.5, 4.0, 10.0])
    y = np.c_[3.0 - 0.5 * x, 2.0 * x, np.zeros_like(x)]
    sp = cubic_spline(x, y, "natural")
    xx = np.linspace(0.0, 10.0, 57)
    np.testing.assert_allclose(sp(xx), np.c_[3.0 - 0.5 * xx, 2.0 * xx, np.zeros_like(xx)], atol=1e-12)
    # a non-linear table: the second derivative still vanishes at both ends (the natural condition)
    y2 = np.c_[np.sin(x), x ** 2, np.exp(-x)]
    sp2 = cubic_spline(x, y2, "natural")
    np.testing.assert_allclose(sp2(np.array([x[0], x[-1]]), 2), 0.0, atol=1e-12)


@settings(max_examples=60, deadline=None)
@given(tables(min_n=4), st.sampled_from(["not-a-knot", "natural"]))
def test_interpolates_and_is_c2_at_the_knots(tab, bc):
    x, y = tab
    sp = cubic_spline(x, y, bc)
    h = np.diff(x)
    # rounding bound of evaluating a piece: 1e-12 of the sum of its terms' sizes (cancellation included)
    np.testing.assert_allclose(sp(x), y, atol=1e-12 * _term_size(sp.c, h, 0))
    for nu in (0, 1, 2):   # left limit of piece k at its right end = piece k + 1 at its start
        left = _piece_value(sp.c, np.arange(len(x) - 2), h[:-1], nu)
        right = _piece_value(sp.c, np.arange(1, len(x) - 1), np.zeros(len(x) - 2), nu)
        np.testing.assert_allclose(left, right, atol=1e-12 * _term_size(sp.c, h, nu))


def _piece_value(c, k, dx, nu):
    """nu-th derivative of pieces k at local abscissae dx, term by term (not the class's Horner)."""
    deg = c.shape[0] - 1
    out = np.zeros((len(k), c.shape[2]))
    for p in range(nu, deg + 1):
        out += math.factorial(p) / math.factorial(p - nu) * c[deg - p, k] * (dx ** (p - nu))[:, None]
    return out


def _term_size(c, h, nu):
    """Largest sum over a piece of |term| of the nu-th derivative at the piece's end [units of y / x^nu]."""
    deg = c.shape[0] - 1
    tot = np.zeros(c.shape[1:])
    for p in range(nu, deg + 1):
        tot += math.factorial(p) / math.factorial(p - nu) * np.abs(c[deg - p]) * (h ** (p - nu))[:, None]
    return max(float(tot.max()), 1e-300)


@settings(max_examples=80, deadline=None)
@given(tables(min_n=2), st.sampled_from(["not-a-knot", "natural"]))
def test_equals_scipy_cubic_spline(tab, bc):
    # the independent reference (scipy.interpolate.CubicSpline, same boundary conditions)
    from scipy.interpolate import CubicSpline

    x, y = tab
    if bc == "not-a-knot" and len(x) < 4:
        with pytest.raises(InputError, match="n >= 4"):
            cubic_spline(x, y, bc)
        return
    ours, ref = cubic_spline(x, y, bc), CubicSpline(x, y, axis=0, bc_type=bc)
    xx = np.concatenate([x, np.linspace(x[0] - 1.0, x[-1] + 1.0, 40)])
    for nu in range(4):
        # both evaluations round: to 1e-11 of the size of the terms summed (the pieces' ends 1 beyond)
        tol = 1e-11 * _term_size(ref.c, np.diff(x) + 1.0, nu)
        np.testing.assert_allclose(ours(xx, nu), ref(xx, nu), rtol=1e-9, atol=tol)


def test_piecewise_polynomial_shapes_extrapolation_and_high_derivatives():
    # p(x) = 1 + 2x on [0, 1), 3 + (x - 1)^2 on [1, 2]; values (2,) per point
    c = np.zeros((3, 2, 2))
    c[:, 0, 0] = [0.0, 2.0, 1.0]
    c[:, 1, 0] = [1.0, 0.0, 3.0]
    c[:, :, 1] = -c[:, :, 0]
    p = PiecewisePolynomial(c, [0.0, 1.0, 2.0])
    assert p(np.array([[0.5, 1.0]]), 0).shape == (1, 2, 2)
    np.testing.assert_allclose(p(np.array([-1.0, 0.5, 1.0, 3.0]))[:, 0], [-1.0, 2.0, 3.0, 7.0])  # both ends extrapolate
    np.testing.assert_allclose(p(np.array([0.5, 1.5]), 1)[:, 0], [2.0, 1.0])
    np.testing.assert_allclose(p(np.array([0.5, 1.5]), 3), 0.0)   # above the degree: zero
    assert np.isnan(p(np.array([np.nan]))).all()


@pytest.mark.parametrize("x,y,bc,match", [
    ([0.0, 1.0, 1.0, 2.0], np.zeros((4, 3)), "not-a-knot", "increasing"),
    ([0.0, 1.0, 2.0], np.zeros((3, 3)), "not-a-knot", "n >= 4"),
    ([0.0], np.zeros((1, 3)), "natural", "n >= 2"),
    ([0.0, 1.0, 2.0, 3.0], np.zeros((4, 3)), "clamped", "expected one of"),
    ([0.0, 1.0, 2.0, 3.0], np.zeros((3, 3)), "natural", "y \\(n, ...\\)"),
])
def test_bad_tables_are_refused_by_name(x, y, bc, match):
    with pytest.raises(InputError, match=match):
        cubic_spline(np.array(x), y, bc)


def test_building_a_well_axis_imports_no_scipy_interpolate():
    # the point of the module: a process that prepares and solves a scenario (CLI, FMU instantiation)
    # never loads scipy.interpolate, scipy.special or scipy.optimize (about half a second); numba itself
    # imports scipy.linalg's BLAS when it loads compiled array code, which is numba's start-up, not ours
    code = ("import sys, torquedrag as td; p = td.prepare(td.load_scenario('scenarios/paper/ideal.toml')); "
            "td.solve(p, operation='trip_out', nu=2.0); td.solve(p, operation='trip_in', nu=2.0, model='soft'); "
            "print(sorted({m.split('.')[1] for m in sys.modules if m.startswith('scipy.') "
            "and not m.startswith('scipy._')} - {'linalg', 'version', '__config__'}))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         cwd=str(Path(__file__).resolve().parents[1]))
    assert out.stdout.strip().splitlines()[-1] == "[]", out.stdout
