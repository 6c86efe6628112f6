"""The march: axial force and torque from the bit to the surface (paper Eq. 21).

State at node i: tension T [N] (positive in tension) and torque Q [N m] transmitted from
above to below, positive in the direction of rotation (so surface torque = Q at node 0).
With X = |f_cont| the contact force per length [N/m] (Eq. 18-19), per node i:

    dT/dMD = -g_i + b_i - cax_i * X          (gravity, k_R F_n term, axial friction)
    dQ/dMD = -crot_i * X                     (rotary friction moment)

Buckled pipe (checks.buckling.buckled_extra_contact_N_per_m): where Mitchell's helix contact
hc_i T^2 = r T^2 / (4 E I) (r the pipe-body clearance) exceeds the lateral load of the
unbuckled pipe q = |w e_perp + T kappa| (q^2 = qa_i + qb_i T + kk_i T^2, floored at qf_i, the
value at Lubinski's vertical load), the difference adds to X in both friction terms: zero up to
the sinusoidal load, continuous through it and through the helical load.  If the compression
grows without bound (above COMPRESSION_CAP_N) the march stops there: helical lock-up.

and X solves |B + m_t w| = X with B = A0 - T kappa + Q Wp, m_t = -crot X (Eq. 18's
k_R m_t term) -- a quadratic with the closed-form root below.  The march is the explicit
trapezoidal rule (Heun): every interior node weighs exactly its cell width, which the
finite-volume geometry coefficients rely on.

Two ways to run it:

* :func:`march` over per-node coefficient arrays, which ``core.coefficients`` assembles with
  numpy (the path without numba);
* :func:`solve_string`, the compiled path of one solve: each node's coefficients are
  assembled inside the march loop, from per-node geometric dot products precomputed once in
  :class:`~torquedrag.solver.grid.AxisGrid` (|A0|^2, A0.kappa, ... with A0 = -gamma e_perp
  + EI G expand into gamma^2 e.e - 2 gamma EI e.G + EI^2 G.G etc.), the section and friction
  cell averages and the two cells the bit cuts (:func:`bit_end`).  It gives the numbers of
  ``truncate`` + ``coefficients`` + :func:`march` to rounding (tests/test_bench_equivalence.py).
  Why it is fast (docs/performance.md): the march is a chain of dependent square roots; each
  Heun stage's state is linear in the contact force before it, so the stage's |B|^2 is a
  quadratic in that one number whose coefficients are formed off the chain (:func:`_xpoly`),
  leaving two multiply-adds, the square root and two operations per stage on it (fused
  multiply-adds, :func:`_jit_fused`); the assembly of the next node, independent of it, runs
  in the chain's shadow; no numpy temporaries; a node whose cell lies in the previous node's
  section and friction interval reuses its values; values that change only from section to
  section (slip shares, clearance, cbrt of the buckling load) are kept from node to node;
  1/den is precomputed.  Calls that pass arrays cost ~70 ns each in compiled code, so the hot
  loop makes none.

Written as plain loops over floats so that numba (optional, extra 'fast') can compile it;
without numba it runs as Python.  Compiled code is cached on disk, shared by every copy of
this file (see :func:`content_keyed_cache`).
"""
from __future__ import annotations

import math
import os

import numpy as np

from ..checks.buckling import LUBINSKI_VERTICAL_SINUSOIDAL

try:  # optional compiled kernel
    import numba as _numba
    from numba import njit as _njit
    HAVE_NUMBA = True
except Exception:  # pragma: no cover - numba missing
    _numba = None
    HAVE_NUMBA = False

#: True when the functions below run compiled (numba present and NUMBA_DISABLE_JIT not set)
COMPILED = bool(HAVE_NUMBA and not _numba.config.DISABLE_JIT)
#: where the compiled code of this module is cached ('' = not cached: compiled once per process)
CACHE_DIR = ""


def content_keyed_cache(file: str = __file__, module: str = __name__, prefix: str = "kernel"):
    """numba cache class for this file whose first locator keys the cache by the file's content.

    numba's default in-tree cache (``__pycache__`` next to this file) lives with each copy of
    the package, so every fresh copy (an FMU unzipped into a new temporary folder by each fmpy
    run) recompiles.  Here the cache folder is ``<user cache>/numba/torquedrag/kernel-<sha1 of
    this file>`` (or ``$TORQUEDRAG_NUMBA_CACHE_DIR/kernel-<sha1>``), shared by every copy of the
    same source; numba's own locators (in-tree, user-wide, ...) follow if it is not writable.
    Another compiled module (``file``, imported as ``module``) gets ``<prefix>-<sha1>`` the same way.
    """
    import hashlib

    from numba.core import caching as nc

    here = os.path.abspath(file)
    with open(here, "rb") as f:
        digest = hashlib.sha1(f.read()).hexdigest()[:16]
    # numba's cached code names the module: a copy imported under another name (each FMU build loads
    # its packed torquedrag as _torquedrag_fmu_<key>.torquedrag) gets its own folder
    tag = "" if module.startswith("torquedrag.") else "-" + module.split(".")[0]
    root = os.environ.get("TORQUEDRAG_NUMBA_CACHE_DIR") or os.path.join(
        nc.AppDirs(appname="numba", appauthor=False).user_cache_dir, "torquedrag")

    class _ContentKeyedLocator(nc.UserWideCacheLocator):
        def __init__(self, py_func, py_file):
            super().__init__(py_func, py_file)
            self._cache_path = os.path.join(root, f"{prefix}-{digest}{tag}")

        @classmethod
        def from_function(cls, py_func, py_file):
            if os.path.abspath(py_file) != here:
                return None
            return super().from_function(py_func, py_file)

    base = getattr(nc, "CacheImpl", None) or getattr(nc, "_CacheImpl")  # renamed between numba releases

    class _Impl(nc.CompileResultCacheImpl):
        _locator_classes = [_ContentKeyedLocator] + list(base._locator_classes)

    class _Cache(nc.FunctionCache):
        _impl_class = _Impl

    return _Cache


_CACHE_CLASS = None
if COMPILED:
    try:
        _CACHE_CLASS = content_keyed_cache()
    except Exception:  # pragma: no cover - numba's caching internals changed: numba's own cache
        _CACHE_CLASS = None


_CACHE_WARNED = []


def cached_njit(f, cache_class, on_no_cache=None, fastmath=False):
    """numba.njit(f) with the on-disk cache of ``cache_class`` (numba's own when None); returns
    (dispatcher, cache folder).  Without numba: (f, ''); with the JIT disabled: (dispatcher, '').
    ``fastmath``: numba's flags (e.g. {"contract"}: a * b + c as one fused multiply-add, one rounding).

    When no cache folder is writable numba's ``cache=True`` raises at import; here the kernel is then
    compiled in memory, once per process, and ``on_no_cache(error)`` is called (the folder is '').
    """
    if not HAVE_NUMBA:
        return f, ""
    disp = _njit(error_model="numpy", nogil=True, fastmath=fastmath)(f)
    if not COMPILED:
        return disp, ""
    try:
        if cache_class is not None:
            disp._cache = cache_class(disp.py_func)
        else:  # pragma: no cover
            disp.enable_caching()
        return disp, disp._cache._cache_path
    except Exception as e:  # RuntimeError: no cache locator (no writable folder)
        if on_no_cache is not None:
            on_no_cache(e)
        return disp, ""


def _warn_no_cache(e) -> None:
    if not _CACHE_WARNED:
        import warnings

        _CACHE_WARNED.append(True)
        warnings.warn(f"torquedrag: numba cannot cache the solver kernel ({e}); it is compiled in every "
                      "process (a few seconds). Set TORQUEDRAG_NUMBA_CACHE_DIR to a writable folder.",
                      RuntimeWarning, stacklevel=4)


def _jit(f, fastmath=False):
    """numba.njit(f) with the on-disk cache above (f itself without numba); one RuntimeWarning when no
    cache folder is writable (the kernel is then compiled in every process)."""
    global CACHE_DIR
    disp, folder = cached_njit(f, _CACHE_CLASS, _warn_no_cache, fastmath=fastmath)
    if COMPILED:
        CACHE_DIR = folder
    return disp


def _jit_fused(f):
    """:func:`_jit` with multiply-adds fused (one rounding instead of two), for the march's chain of
    dependent operations, which it shortens; the Python bodies agree to rounding
    (tests/test_bench_equivalence.py)."""
    return _jit(f, fastmath={"contract"})


@_jit_fused
def _contact(T, Q, aa, ak, aW, kk, WW, kW, aw, Ww, crot):
    """|f_cont| [N/m] at one node for state (T, Q)."""
    den = 1.0 - crot * crot * kk
    return _contact_inv(T, Q, aa, ak, aW, kk, WW, kW, aw, Ww, crot, den, 1.0 / den)


COMPRESSION_CAP_N = 1.0e9


@_jit_fused
def _buckled(T, qa, qb, kk, qf, hc):
    """Extra contact of buckled pipe [N/m]: max(0, hc T^2 - max(q, qf)) for T < 0, q^2 = qa + qb T + kk T^2."""
    if T >= 0.0:
        return 0.0
    m = hc * T * T
    if m <= qf:
        return 0.0
    qq = qa + qb * T + kk * T * T
    q = math.sqrt(qq) if qq > 0.0 else 0.0
    if q < qf:
        q = qf
    return m - q if m > q else 0.0


@_jit_fused
def _total(T, Q, i, aa, ak, aW, kk, WW, kW, aw, Ww, crot, qa, qb, qf, hc):
    X = _contact(T, Q, aa[i], ak[i], aW[i], kk[i], WW[i], kW[i], aw[i], Ww[i], crot[i])
    return X + _buckled(T, qa[i], qb[i], kk[i], qf[i], hc[i])


@_jit_fused
def _xpoly(t0, t1, q0, q1, aa, ak, aW, kk, WW, kW, aw, Ww, crot):
    """The contact of :func:`_contact_inv` at T = t0 + t1 X, Q = q0 + q1 X as a function of one unknown X:
    (c0, c1, c2, w0, w1) with BB = c0 + c1 X + c2 X^2 and crot Bw = w0 + w1 X (see :func:`_xeval`).

    The Heun step's predictor and corrector states are linear in the contact force that precedes them,
    so these coefficients are known before that force is: the march's chain of dependent operations
    is then two multiply-adds, the square root and two more per stage (docs/performance.md).
    """
    c0 = aa - 2.0 * t0 * ak + t0 * t0 * kk + 2.0 * q0 * aW - 2.0 * t0 * q0 * kW + q0 * q0 * WW
    c1 = 2.0 * (t1 * (t0 * kk - ak - q0 * kW) + q1 * (aW - t0 * kW + q0 * WW))
    c2 = t1 * t1 * kk - 2.0 * t1 * q1 * kW + q1 * q1 * WW
    return c0, c1, c2, crot * (aw + q0 * Ww), crot * q1 * Ww


@_jit_fused
def _xeval(X, c0, c1, c2, w0, w1, den, iden):
    """|f_cont| [N/m] of :func:`_contact_inv` from the coefficients of :func:`_xpoly` at X."""
    BB = c0 + X * (c1 + X * c2)
    if BB < 0.0:
        BB = 0.0
    cb = w0 + w1 * X
    disc = cb * cb + den * BB
    if disc < 0.0:
        disc = 0.0
    return (math.sqrt(disc) - cb) * iden


@_jit_fused
def march(md, g, b, cax, crot, aa, ak, aW, kk, WW, kW, aw, Ww, qa, qb, qf, hc, pc, T_bit, Q_bit, T_out, Q_out, X_out):
    """Integrate from the bit (last node) to the surface (node 0); fills T_out, Q_out, X_out.

    ``pc`` [N]: the concentrated wall force in each node's cell (stiff string: EI times the
    jumps of phi at the axis's knots); its friction makes T and Q jump at the node, by
    cax * pc and crot * pc (T_out, Q_out hold the values above the node's load).
    Returns -1, or the node index where the compression exceeded COMPRESSION_CAP_N (the
    nodes above it then hold the values reached there).

    One Heun step per cell from node i to j = i - 1 (h = MD_i - MD_j):
    predictor (T, Q) + h (dT, dQ)(X_i), corrector with the mean of the slopes at X_i and X_p;
    both stages are written as linear in the contact force before them (:func:`_xpoly`).
    """
    n = md.shape[0]
    T = T_bit
    Q = Q_bit
    i = n - 1
    T += cax[i] * pc[i]
    Q += crot[i] * pc[i]
    X = _total(T, Q, i, aa, ak, aW, kk, WW, kW, aw, Ww, crot, qa, qb, qf, hc)
    T_out[i] = T
    Q_out[i] = Q
    X_out[i] = X
    for i in range(n - 1, 0, -1):
        j = i - 1
        h = md[i] - md[j]
        s_i = -g[i] + b[i]
        den = 1.0 - crot[j] * crot[j] * kk[j]
        iden = 1.0 / den
        # predictor: Tp = T - h (s_i - cax_i X), Qp = Q + h crot_i X
        t0 = T - h * s_i
        t1 = h * cax[i]
        c0, c1, c2, w0, w1 = _xpoly(t0, t1, Q, h * crot[i], aa[j], ak[j], aW[j], kk[j], WW[j], kW[j], aw[j], Ww[j],
                                    crot[j])
        Xp = _xeval(X, c0, c1, c2, w0, w1, den, iden)
        Tp = t0 + t1 * X
        if Tp < 0.0:  # (the buckled pipe's extra contact is zero in tension: off the chain there)
            Xp += _buckled(Tp, qa[j], qb[j], kk[j], qf[j], hc[j])
        # corrector: T = u0 + u1 Xp, Q = v0 + v1 Xp (slopes averaged, then the node's concentrated load)
        u0 = T - 0.5 * h * (s_i - cax[i] * X + (-g[j] + b[j])) + cax[j] * pc[j]
        u1 = 0.5 * h * cax[j]
        v0 = Q + 0.5 * h * crot[i] * X + crot[j] * pc[j]
        v1 = 0.5 * h * crot[j]
        c0, c1, c2, w0, w1 = _xpoly(u0, u1, v0, v1, aa[j], ak[j], aW[j], kk[j], WW[j], kW[j], aw[j], Ww[j], crot[j])
        T = u0 + u1 * Xp
        Q = v0 + v1 * Xp
        if not (-T < COMPRESSION_CAP_N) or not (Q == Q):
            for k in range(j, -1, -1):
                T_out[k] = T_out[j + 1]
                Q_out[k] = Q_out[j + 1]
                X_out[k] = X_out[j + 1]
            return j
        X = _xeval(Xp, c0, c1, c2, w0, w1, den, iden)
        if T < 0.0:
            X += _buckled(T, qa[j], qb[j], kk[j], qf[j], hc[j])
        T_out[j] = T
        Q_out[j] = Q
        X_out[j] = X
    return -1


# ----------------------------------------------------------------------------- the bit's two cells
# columns of the half-grid table AxisGrid.half (one row per half-grid point, MD step h/2)
# H_PHIC: phi with its jumps at the axis's knots taken out (continuous; face differences give the
# distributed part of G); H_PC: cumulative |jump of phi| [1/m2] from MD 0 (a step at each knot,
# so EI times its difference over a cell is the concentrated wall force in that cell [N])
H_T, H_K, H_PHI, H_W, H_K2, H_POS, H_S, H_PHIC, H_PC, H_COLS = 0, 3, 6, 9, 12, 13, 16, 17, 20, 21
# columns of the end-cell table filled by bit_end (row 0: node m, row 1: the bit)
E_T, E_K, E_W, E_PHI, E_POS, E_G, E_WP, E_KF, E_TZ, E_LO, E_HI, E_MD, E_PC, E_COLS = \
    0, 3, 6, 9, 12, 15, 18, 21, 22, 23, 24, 25, 26, 27


def bit_cell(L: float, h: float) -> int:
    """Index m of the last grid node kept above a bit at MD ``L`` [m] (node spacing ``h`` [m]).

    The nodes are 0, h, ..., m h and the bit; the last interval L - m h is in [h/4, 5h/4].
    """
    m = int(math.floor(L / h + 1e-12))
    if L - m * h < 0.25 * h:
        m -= 1
    if m < 0:
        m = 0
    if m * h >= L:  # very shallow bit: a single interval from surface
        m = 0
    return m


@_jit
def _interp_point(half, x, hh, out):
    """Point quantities at MD x [m] from the half grid (linear; Hermite for the position).

    out[0:3] t (unit), out[3:6] kappa and out[6:9] phi (both made normal to t), out[9:12]
    w = t x kappa, out[12] |kappa|^2, out[13:16] position, out[16] x, out[17:20] phi without
    its knot jumps (linear), out[20] the cumulative concentrated load per EI (linear): the
    columns of the half grid (H_*).
    """
    npts = half.shape[0]
    q = int(x / hh)
    if q > npts - 2:
        q = npts - 2
    f = (x - half[q, H_S]) / hh
    g = 1.0 - f
    tx = g * half[q, 0] + f * half[q + 1, 0]
    ty = g * half[q, 1] + f * half[q + 1, 1]
    tz = g * half[q, 2] + f * half[q + 1, 2]
    nt = math.sqrt(tx * tx + ty * ty + tz * tz)
    tx /= nt
    ty /= nt
    tz /= nt
    out[0] = tx
    out[1] = ty
    out[2] = tz
    for c in range(H_K, H_PHI + 3, 3):  # kappa, phi
        vx = g * half[q, c] + f * half[q + 1, c]
        vy = g * half[q, c + 1] + f * half[q + 1, c + 1]
        vz = g * half[q, c + 2] + f * half[q + 1, c + 2]
        d = vx * tx + vy * ty + vz * tz
        out[c] = vx - d * tx
        out[c + 1] = vy - d * ty
        out[c + 2] = vz - d * tz
    kx, ky, kz = out[3], out[4], out[5]
    out[9] = ty * kz - tz * ky
    out[10] = tz * kx - tx * kz
    out[11] = tx * ky - ty * kx
    out[12] = kx * kx + ky * ky + kz * kz
    f2 = f * f
    f3 = f2 * f
    h00 = 2 * f3 - 3 * f2 + 1
    h10 = f3 - 2 * f2 + f
    h01 = -2 * f3 + 3 * f2
    h11 = f3 - f2
    for k in range(3):
        out[13 + k] = (h00 * half[q, H_POS + k] + h10 * (half[q, k] * hh)
                       + h01 * half[q + 1, H_POS + k] + h11 * (half[q + 1, k] * hh))
    out[H_S] = x
    for k in range(3):
        out[H_PHIC + k] = g * half[q, H_PHIC + k] + f * half[q + 1, H_PHIC + k]
    out[H_PC] = g * half[q, H_PC] + f * half[q + 1, H_PC]


@_jit
def bit_end(half, h, L, total, m, e):
    """Node m and the bit (MD ``L``), whose cells the bit cuts: fills e (2, E_COLS) (see E_*).

    Node m keeps its grid point values; its cell ends at f = (m h + L)/2, the bit's cell is
    [f, L].  G, Wp, kF, tz are face differences over those cells (see grid.py).
    """
    hh = 0.5 * h
    f_md = 0.5 * (m * h + L)
    pf = np.empty(H_COLS)
    pL = np.empty(H_COLS)
    _interp_point(half, f_md, hh, pf)
    last = half.shape[0] - 1
    if abs(L - total) < 1e-9 * total:  # exact end point when the bit is at TD
        for k in range(H_COLS):
            pL[k] = half[last, k]
    else:
        _interp_point(half, L, hh, pL)
    # point values: node m from the grid, the bit from pL
    for k in range(3):
        e[0, E_T + k] = half[2 * m, H_T + k]
        e[0, E_K + k] = half[2 * m, H_K + k]
        e[0, E_W + k] = half[2 * m, H_W + k]
        e[0, E_PHI + k] = half[2 * m, H_PHI + k]
        e[0, E_POS + k] = half[2 * m, H_POS + k]
        e[1, E_T + k] = pL[H_T + k]
        e[1, E_K + k] = pL[H_K + k]
        e[1, E_W + k] = pL[H_W + k]
        e[1, E_PHI + k] = pL[H_PHI + k]
        e[1, E_POS + k] = pL[H_POS + k]
    q = 0 if m == 0 else 2 * m - 1  # node m's lower face on the half grid
    lo = m * h - 0.5 * h
    if lo < 0.0:
        lo = 0.0
    e[0, E_LO] = lo
    e[0, E_HI] = f_md
    e[0, E_MD] = m * h
    e[1, E_LO] = f_md
    e[1, E_HI] = L
    e[1, E_MD] = L
    lower = np.empty(H_COLS)
    for k in range(H_COLS):
        lower[k] = half[q, k]
    for r in range(2):  # cell of node m: [lo, f]; the bit's: [f, L]
        up = pf if r == 0 else pL
        dn = lower if r == 0 else pf
        width = f_md - lo if r == 0 else L - f_md
        tx, ty, tz = e[r, E_T], e[r, E_T + 1], e[r, E_T + 2]
        for v in range(2):  # G from phi, Wp from w: face differences made normal to t
            ca = H_PHIC if v == 0 else H_W
            ce = E_G if v == 0 else E_WP
            vx = (up[ca] - dn[ca]) / width
            vy = (up[ca + 1] - dn[ca + 1]) / width
            vz = (up[ca + 2] - dn[ca + 2]) / width
            d = vx * tx + vy * ty + vz * tz
            e[r, ce] = vx - d * tx
            e[r, ce + 1] = vy - d * ty
            e[r, ce + 2] = vz - d * tz
        e[r, E_KF] = -0.5 * (up[H_K2] - dn[H_K2]) / width
        e[r, E_TZ] = (up[H_POS + 2] - dn[H_POS + 2]) / width
        e[r, E_PC] = up[H_PC] - dn[H_PC]


# ----------------------------------------------------------------------------- assembly + march
# columns of AxisGrid.node_dots (one row per grid node): cell averages tz, kF, then dot
# products of e_perp = e_z - t_z t (E), G, kappa (K), Wp, w; |sin(inclination)|
# N_PC: concentrated wall force per EI in the cell [1/m2] (sum of |jumps of phi| at knots in it)
(N_TZ, N_KF, N_EE, N_EG, N_GG, N_EK, N_GK, N_EWP, N_GWP, N_KK, N_WPWP, N_KWP, N_EW, N_GW, N_WPW, N_SINC,
 N_PC, N_ROWS) = range(18)
# rows of the coefficient table filled by solve_string (one column per string node); the
# march coefficients C_G .. C_HC are march()'s arguments (with C_QB, C_QF, C_PC); C_GAM .. C_YLD
# are the section properties in the order of the section table's S_GAM .. S_YLD
# (C_HJ: half the tool-joint spacing [m], C_MUT: make-up torque [N m], UNKNOWN_TORQUE_Nm where unknown)
(C_MD, C_LO, C_HI, C_G, C_B, C_CAX, C_CROT, C_AA, C_AK, C_AW, C_KK, C_WW, C_KW, C_AWW, C_WWW, C_QA, C_HC,
 C_QB, C_QF, C_MU, C_SA, C_DEN, C_IDEN, C_GAM, C_R, C_EI, C_OD, C_ID, C_E, C_YLD, C_HJ, C_MUT, C_PC, C_ROWS) = range(34)
# columns of the section table (one row per section, from the bit up)
S_LEN, S_GAM, S_R, S_EI, S_OD, S_ID, S_E, S_YLD, S_HJ, S_MUT, S_COLS = range(11)
_N_PROPS_FAST = 4   # gamma, contact radius, EI, OD: all a solve without profiles needs
_N_PROPS = 9
#: make-up torque placeholder for "unknown" in the section table (finite, so cell averages stay defined;
#: averages above 0.1 x this are unknown)
UNKNOWN_TORQUE_Nm = 1e30


@_jit
def _seek_down(x, xp, j):
    """Last index <= j with xp[index] <= x (xp non-decreasing, xp[0] <= x): a backward search."""
    while j > 0 and xp[j] > x:
        j -= 1
    return j


@_jit
def _interp_seg(x, j, xp, fp, slope, p):
    """np.interp(x, xp, fp[p]) given j = the last index with xp[j] <= x (slopes[p] precomputed)."""
    n = xp.shape[0]
    if x > xp[n - 1]:
        return fp[p, n - 1]
    if x < xp[0]:
        return fp[p, 0]
    if j == n - 1 or xp[j] == x:
        return fp[p, j]
    return slope[p, j] * (x - xp[j]) + fp[p, j]


@_jit
def _cumulative(edges, vals, cum, slope, p):
    """Integral cum[p] of the piecewise-constant vals[p] over edges, and its slopes[p]."""
    cum[p, 0] = 0.0
    acc = 0.0
    for k in range(edges.shape[0] - 1):
        acc += (edges[k + 1] - edges[k]) * vals[p, k]
        cum[p, k + 1] = acc
    for k in range(edges.shape[0] - 1):
        dx = edges[k + 1] - edges[k]
        slope[p, k] = (cum[p, k + 1] - cum[p, k]) / dx if dx > 0.0 else 0.0  # zero-length segments: unused
    slope[p, edges.shape[0] - 1] = 0.0


@_jit
def _cell_avg(lo, hi, jl, jh, edges, vals, cum, slope, p, width):
    """Length average over [lo, hi] of the piecewise-constant vals[p] (string.property_profile's formula).

    A cell inside one segment gets the segment's value itself (the formula gives it to rounding).
    """
    if jl == jh:
        return vals[p, jl]
    return (_interp_seg(hi, jh, edges, cum, slope, p) - _interp_seg(lo, jl, edges, cum, slope, p)) / width


@_jit
def _end_dots(e, ed):
    """node_dots rows of the two end nodes (node m, the bit) from their vectors in e."""
    for r in range(2):
        tx, ty, tz = e[r, E_T], e[r, E_T + 1], e[r, E_T + 2]
        ex = 0.0 - tz * tx
        ey = 0.0 - tz * ty
        ez = 1.0 - tz * tz
        kx, ky, kz = e[r, E_K], e[r, E_K + 1], e[r, E_K + 2]
        gx, gy, gz = e[r, E_G], e[r, E_G + 1], e[r, E_G + 2]
        px, py, pz = e[r, E_WP], e[r, E_WP + 1], e[r, E_WP + 2]
        wx, wy, wz = e[r, E_W], e[r, E_W + 1], e[r, E_W + 2]
        ed[r, N_TZ] = e[r, E_TZ]
        ed[r, N_KF] = e[r, E_KF]
        ed[r, N_EE] = ex * ex + ey * ey + ez * ez
        ed[r, N_EG] = ex * gx + ey * gy + ez * gz
        ed[r, N_GG] = gx * gx + gy * gy + gz * gz
        ed[r, N_EK] = ex * kx + ey * ky + ez * kz
        ed[r, N_GK] = gx * kx + gy * ky + gz * kz
        ed[r, N_EWP] = ex * px + ey * py + ez * pz
        ed[r, N_GWP] = gx * px + gy * py + gz * pz
        ed[r, N_KK] = kx * kx + ky * ky + kz * kz
        ed[r, N_WPWP] = px * px + py * py + pz * pz
        ed[r, N_KWP] = kx * px + ky * py + kz * pz
        ed[r, N_EW] = ex * wx + ey * wy + ez * wz
        ed[r, N_GW] = gx * wx + gy * wy + gz * wz
        ed[r, N_WPW] = px * wx + py * wy + pz * wz
        ed[r, N_SINC] = abs(math.sin(math.atan2(math.hypot(tx, ty), tz)))
        ed[r, N_PC] = e[r, E_PC]


@_jit_fused
def _contact_inv(T, Q, aa, ak, aW, kk, WW, kW, aw, Ww, crot, den, iden):
    """:func:`_contact` with den = 1 - crot^2 kk and iden = 1/den precomputed (no division)."""
    BB = aa - 2.0 * T * ak + T * T * kk + 2.0 * Q * aW - 2.0 * T * Q * kW + Q * Q * WW
    if BB < 0.0:
        BB = 0.0
    Bw = aw + Q * Ww
    disc = crot * crot * Bw * Bw + den * BB
    if disc < 0.0:
        disc = 0.0
    return (math.sqrt(disc) - crot * Bw) * iden


@_jit_fused
def solve_string(half, nodes, h, L, total, m, strg, fric, hole_d, a, omega, vreg2, stiff, buckling, full, table,
                 T_bit, Q_bit, coef, T_out, Q_out, X_out):
    """One solve with the bit at MD ``L`` [m]: per-node coefficients into ``coef`` and the march.

    Inputs: ``half``/``nodes`` of the AxisGrid (node spacing h, total MD), m = bit_cell(L, h);
    ``strg`` (nsec, S_COLS) sections from the bit up (S_LEN of the top one unused), ``fric``
    (2, nint) friction interval tops [m] and mu, ``hole_d`` the hole diameter [m]; motion a
    [m/s], omega [rad/s], vreg2 = v_reg^2 [m2/s2]; ``stiff`` / ``buckling`` flags; ``full``
    also fills the section rows only profiles and checks need (C_ID .. C_MUT); ``table`` which rows of
    coef are written: 0 none (a solve without profiles needs only the loads; coef may then be any 2-D
    array), 1 what profiles and checks read (C_MD, C_LO, C_HI, the section rows, C_CAX, C_CROT, C_PC),
    2 every row (the march's coefficients too: the clearance model, the elastic string);
    boundary loads T_bit = -WOB [N], Q_bit = TOB [N m].  Fills coef (C_ROWS, m+2) and T_out, Q_out,
    X_out (m+2).

    The coefficients are those of core.coefficients (section values and mu cell-averaged as
    string.property_profile / FrictionProfile.cell_average, shares as Motion.shares, buckled
    contact as checks.buckling), with the geometry's dot products from AxisGrid.node_dots; each
    node is assembled just before the march reaches it, which lets the CPU overlap that work
    with the march's chain of dependent square roots.  The march is :func:`march`'s.

    Returns (status, finite, max X): status as :func:`march`, finite False if any T, Q, X is
    not finite, max X [N/m] the largest contact force.
    """
    n = m + 2
    e = np.empty((2, E_COLS))
    bit_end(half, h, L, total, m, e)
    ed = np.empty((2, N_ROWS))
    _end_dots(e, ed)
    # section properties: piecewise constant in MD, top .. bit (string.property_profile)
    nsec = strg.shape[0]
    ne = nsec + 1
    b = np.empty(ne)  # distances of the section boundaries from the bit
    b[0] = 0.0
    acc = 0.0
    for k in range(nsec - 1):
        acc += strg[k, S_LEN]
        b[k + 1] = acc
    b[nsec] = L if L > acc else acc
    edges = np.empty(ne)
    for k in range(ne):
        v = L - b[ne - 1 - k]
        edges[k] = 0.0 if v < 0.0 else (L if v > L else v)
    edges[0] = 0.0
    nprops = _N_PROPS if full else _N_PROPS_FAST
    vals = np.empty((nprops, ne))
    cums = np.empty((nprops, ne))
    slopes = np.empty((nprops, ne))
    for p in range(nprops):
        for k in range(nsec):
            vals[p, k] = strg[nsec - 1 - k, S_GAM + p]
        vals[p, nsec] = np.nan
        _cumulative(edges, vals, cums, slopes, p)
    nf = fric.shape[1]
    fe = np.empty(nf + 1)
    fv = np.empty((1, nf + 1))
    for k in range(nf):
        fe[k] = fric[0, k]
        fv[0, k] = fric[1, k]
    fe[nf] = 1e12
    fv[0, nf] = np.nan
    fcum = np.empty((1, nf + 1))
    fslope = np.empty((1, nf + 1))
    _cumulative(fe, fv, fcum, fslope, 0)

    pv = np.empty(nprops)  # this node's section values (C_GAM ..)
    md_prev = 0.0
    jl = jh = ne - 1
    j_same = f_same = -1
    mu = gam = rad = ei_pipe = od = 0.0
    fl = fh = nf
    # values that change only with the section / friction interval, kept from node to node
    p_gam = p_r = p_ei = p_mu = p_od = np.nan
    ei = sa = cax = crot = clear = hc = wpos = qf = 0.0
    T = T_bit
    Q = Q_bit
    X = 0.0
    g_i = b_i = cax_i = crot_i = 0.0
    status = -1
    for j in range(n - 1, -1, -1):
        # ---- assemble node j (independent of the march state)
        if j <= m:
            md = j * h
            lo = md - 0.5 * h
            if lo < 0.0:
                lo = 0.0
            hi = e[0, E_HI] if j == m else md + 0.5 * h
        else:
            md = L
            lo = e[1, E_LO]
            hi = L
        if table >= 1:
            coef[C_MD, j] = md
            coef[C_LO, j] = lo
            coef[C_HI, j] = hi
        width = hi - lo
        if width < 1e-300:
            width = 1e-300
        jl = _seek_down(lo, edges, jl)
        jh = _seek_down(hi, edges, jh)
        fl = _seek_down(lo, fe, fl)
        fh = _seek_down(hi, fe, fh)
        if not (jl == jh and fl == fh and jl == j_same and fl == f_same):
            # (the test here, not only in _cell_avg: a call passing arrays costs ~70 ns)
            for p in range(nprops):
                pv[p] = vals[p, jl] if jl == jh else _cell_avg(lo, hi, jl, jh, edges, vals, cums, slopes, p, width)
            mu = fv[0, fl] if fl == fh else _cell_avg(lo, hi, fl, fh, fe, fv, fcum, fslope, 0, width)
            if jl == jh and fl == fh:
                j_same = jl
                f_same = fl
            else:
                j_same = f_same = -1
            gam = pv[0]
            rad = pv[1]
            ei_pipe = pv[2]
            od = pv[3]
            if gam != p_gam or rad != p_r or ei_pipe != p_ei or mu != p_mu or od != p_od:
                p_gam, p_r, p_ei, p_mu, p_od = gam, rad, ei_pipe, mu, od
                ei = ei_pipe if stiff else 0.0
                wr = omega * rad  # friction shares of the slip velocity (Motion.shares)
                vv = math.sqrt(a * a + wr * wr + vreg2)
                if not vv > 0.0:
                    vv = 1.0
                sa = a / vv
                cax = mu * sa
                crot = mu * rad * (wr / vv)
                clear = 0.5 * (hole_d - od)  # buckling (checks.buckling): pipe-body clearance
                if clear < 1e-6:
                    clear = 1e-6
                hc = clear / (4.0 * ei_pipe)
                wpos = gam if gam > 0.0 else 0.0
                vert_sin = LUBINSKI_VERTICAL_SINUSOIDAL * np.cbrt(ei_pipe * wpos ** 2)
                qf = hc * vert_sin * vert_sin
        if table >= 1:
            for p in range(nprops):
                coef[C_GAM + p, j] = pv[p]
        if j < m:
            g = nodes[j]
        else:
            g = ed[j - m]
        # A0 = -gam e_perp + ei G: its products with itself, kappa, Wp and w
        g_j = gam * g[N_TZ]
        b_j = ei * g[N_KF]
        aa = gam * gam * g[N_EE] - 2.0 * gam * ei * g[N_EG] + ei * ei * g[N_GG]
        ak = -gam * g[N_EK] + ei * g[N_GK]
        kk = g[N_KK]
        if stiff:
            aW = -gam * g[N_EWP] + ei * g[N_GWP]
            WW = g[N_WPWP]
            kW = g[N_KWP]
            aw = -gam * g[N_EW] + ei * g[N_GW]
            Ww = g[N_WPW]
        else:
            aW = WW = kW = aw = Ww = 0.0
        den = 1.0 - crot * crot * kk
        iden = 1.0 / den
        qa = wpos * wpos * g[N_EE]  # lateral load q^2 = qa + qb T + kk T^2 (checks.buckling)
        qb = 2.0 * wpos * g[N_EK]
        hc_k = hc if buckling else 0.0
        pc_j = ei * g[N_PC]  # concentrated wall force in the cell [N] (0 for the soft string)
        if table >= 1:  # what profiles and checks read
            coef[C_CAX, j] = cax
            coef[C_CROT, j] = crot
            coef[C_PC, j] = pc_j
        if table >= 2:  # the march's own coefficients (the clearance model, the elastic string)
            coef[C_MU, j] = mu
            coef[C_G, j] = g_j
            coef[C_B, j] = b_j
            coef[C_AA, j] = aa
            coef[C_AK, j] = ak
            coef[C_KK, j] = kk
            coef[C_AW, j] = aW
            coef[C_WW, j] = WW
            coef[C_KW, j] = kW
            coef[C_AWW, j] = aw
            coef[C_WWW, j] = Ww
            coef[C_SA, j] = sa
            coef[C_DEN, j] = den
            coef[C_IDEN, j] = iden
            coef[C_QA, j] = qa
            coef[C_QB, j] = qb
            coef[C_QF, j] = qf
            coef[C_HC, j] = hc_k
        cax_j = cax
        crot_j = crot
        # ---- march one cell (the loop of march(), from node i = j + 1 to j)
        dh = md - md_prev  # < 0: MD(j) - MD(i) (unused at the bit)
        md_prev = md
        if status >= 0:
            continue  # diverged: only the coefficients are still needed
        if j == n - 1:
            T += cax_j * pc_j
            Q += crot_j * pc_j
            X = _contact_inv(T, Q, aa, ak, aW, kk, WW, kW, aw, Ww, crot, den, iden) \
                + _buckled(T, qa, qb, kk, qf, hc_k)
        else:  # march()'s Heun step, its stages linear in the contact force before them (_xpoly)
            s_i = -g_i + b_i
            t0 = T + dh * s_i
            t1 = -dh * cax_i
            c0, c1, c2, w0, w1 = _xpoly(t0, t1, Q, -dh * crot_i, aa, ak, aW, kk, WW, kW, aw, Ww, crot)
            Xp = _xeval(X, c0, c1, c2, w0, w1, den, iden)
            Tp = t0 + t1 * X
            if Tp < 0.0:  # (zero in tension: off the chain there)
                Xp += _buckled(Tp, qa, qb, kk, qf, hc_k)
            u0 = T + 0.5 * dh * (s_i - cax_i * X + (-g_j + b_j)) + cax_j * pc_j
            u1 = -0.5 * dh * cax_j
            v0 = Q - 0.5 * dh * crot_i * X + crot_j * pc_j
            v1 = -0.5 * dh * crot_j
            c0, c1, c2, w0, w1 = _xpoly(u0, u1, v0, v1, aa, ak, aW, kk, WW, kW, aw, Ww, crot)
            T = u0 + u1 * Xp
            Q = v0 + v1 * Xp
            if not (-T < COMPRESSION_CAP_N) or not (Q == Q):
                for k in range(j, -1, -1):
                    T_out[k] = T_out[j + 1]
                    Q_out[k] = Q_out[j + 1]
                    X_out[k] = X_out[j + 1]
                status = j
                continue
            X = _xeval(Xp, c0, c1, c2, w0, w1, den, iden)
            if T < 0.0:
                X += _buckled(T, qa, qb, kk, qf, hc_k)
        T_out[j] = T
        Q_out[j] = Q
        X_out[j] = X
        g_i, b_i, cax_i, crot_i = g_j, b_j, cax_j, crot_j
    finite = True
    xmax = -np.inf
    for i in range(n):
        if not (math.isfinite(T_out[i]) and math.isfinite(Q_out[i]) and math.isfinite(X_out[i])):
            finite = False
        if X_out[i] > xmax:
            xmax = X_out[i]
    return status, finite, xmax


# ----------------------------------------------------------------------------- profiles
# rows of the profile table filled by profile_frame
P_K, P_FN, P_FB, P_TORS, P_INC, P_ROWS = range(6)


@_jit
def _profile_normal(tx, ty, tz, kx, ky, kz):
    """(|kappa|, n) of the profile frame at a point with unit tangent t and curvature vector kappa [1/m]:
    n = kappa/|kappa| where |kappa| > 1e-9 1/m, else the high side (-e_perp), else north made normal to t."""
    k = math.sqrt(kx * kx + ky * ky + kz * kz)
    if k > 1e-9:
        return k, kx / k, ky / k, kz / k
    hx, hy, hz = tz * tx, tz * ty, tz * tz - 1.0  # high side -e_perp
    hn = math.sqrt(hx * hx + hy * hy + hz * hz)
    if hn > 1e-9:
        return k, hx / hn, hy / hn, hz / hn
    ox, oy, oz = 1.0 - tx * tx, -tx * ty, -tx * tz
    on = max(math.sqrt(ox * ox + oy * oy + oz * oz), 1e-300)
    return k, ox / on, oy / on, oz / on


@_jit
def profile_frame(t, kappa, w, Wp, phi, A0, T, Q, X, crot, stiff, out):
    """Curvature, contact force on (n, b), torsion and inclination per node into out (P_ROWS, n).

    The contact force vector is f_c = A0 - T kappa + Q Wp - crot X w (stiff; soft: A0 - T kappa);
    n = kappa/|kappa| where |kappa| > 1e-9 1/m, else the high side (-e_perp), else north made
    normal to t; b = t x n.  Torsion (w . phi)/|kappa|^2 where |kappa| > 1e-7 1/m, else 0.
    As core._profiles (the numpy version).
    """
    for i in range(t.shape[0]):
        tx, ty, tz = t[i, 0], t[i, 1], t[i, 2]
        kx, ky, kz = kappa[i, 0], kappa[i, 1], kappa[i, 2]
        fx = A0[i, 0] - T[i] * kx
        fy = A0[i, 1] - T[i] * ky
        fz = A0[i, 2] - T[i] * kz
        if stiff:
            cx = crot[i] * X[i]
            fx = fx + Q[i] * Wp[i, 0] - cx * w[i, 0]
            fy = fy + Q[i] * Wp[i, 1] - cx * w[i, 1]
            fz = fz + Q[i] * Wp[i, 2] - cx * w[i, 2]
        k, nx, ny, nz = _profile_normal(tx, ty, tz, kx, ky, kz)
        bx = ty * nz - tz * ny
        by = tz * nx - tx * nz
        bz = tx * ny - ty * nx
        out[P_K, i] = k
        out[P_FN, i] = fx * nx + fy * ny + fz * nz
        out[P_FB, i] = fx * bx + fy * by + fz * bz
        out[P_TORS, i] = (w[i, 0] * phi[i, 0] + w[i, 1] * phi[i, 1] + w[i, 2] * phi[i, 2]) / (k * k) \
            if k > 1e-7 else 0.0
        out[P_INC, i] = math.atan2(math.hypot(tx, ty), tz)


# rows of the node table filled by profile_nodes: profile_frame's rows, then position, the build rate
# (curvature component towards the high side, 0 where vertical), |sin(inclination)| and the pipe-body clearance
P_TVD, P_PN, P_PE, P_BUILD, P_SINC, P_CLEAR, P_FAX, P_NROWS = range(P_ROWS, P_ROWS + 8)


# columns of AxisGrid.node_frame (one row per grid node): the geometry of profile_nodes that does not
# depend on the bit depth or the loads -- |kappa|, the unit normal n and binormal b of the profile frame,
# torsion, inclination, build rate, |sin(inclination)|
(F_K, F_N, F_B, F_TORS, F_INC, F_BUILD, F_SINC, F_COLS) = (0, 1, 4, 7, 8, 9, 10, 11)


@_jit
def _frame_point(tx, ty, tz, kx, ky, kz, wx, wy, wz, fx0, fy0, fz0, row):
    """profile_nodes' geometry at one point (t, kappa, w, phi) into row (F_COLS,)."""
    k, nx, ny, nz = _profile_normal(tx, ty, tz, kx, ky, kz)
    row[F_K] = k
    row[F_N] = nx
    row[F_N + 1] = ny
    row[F_N + 2] = nz
    row[F_B] = ty * nz - tz * ny
    row[F_B + 1] = tz * nx - tx * nz
    row[F_B + 2] = tx * ny - ty * nx
    row[F_TORS] = (wx * fx0 + wy * fy0 + wz * fz0) / (k * k) if k > 1e-7 else 0.0
    inc = math.atan2(math.hypot(tx, ty), tz)
    row[F_INC] = inc
    ex = 0.0 - tz * tx
    ey = 0.0 - tz * ty
    ez = 1.0 - tz * tz
    en = math.sqrt(ex * ex + ey * ey + ez * ez)
    row[F_BUILD] = -(ex * kx + ey * ky + ez * kz) / en if en > 1e-12 else 0.0
    row[F_SINC] = abs(math.sin(inc))


@_jit
def node_frame(half, out):
    """AxisGrid.node_frame: the F_* columns at every grid node (half-grid points 0, 2, 4, ...), once per well."""
    for j in range(out.shape[0]):
        r = 2 * j
        _frame_point(half[r, H_T], half[r, H_T + 1], half[r, H_T + 2], half[r, H_K], half[r, H_K + 1],
                     half[r, H_K + 2], half[r, H_W], half[r, H_W + 1], half[r, H_W + 2], half[r, H_PHI],
                     half[r, H_PHI + 1], half[r, H_PHI + 2], out[j])


@_jit
def profile_nodes(half, frame, G, Wp, h, L, total, m, coef, T, Q, X, stiff, hole_d, out, pos):
    """Profiles and check inputs of one solve straight from the grid: fills out (P_NROWS, m+2) (rows P_PN, P_PE
    not: the position goes to pos (m+2, 3) north, east, TVD; P_FAX the axial friction cax X [N/m]).

    ``frame``: AxisGrid.node_frame (the load-free geometry of the grid nodes, :func:`node_frame`).
    The node vectors are those of AxisGrid.truncate (grid points for nodes 0..m-1; node m and the bit
    from :func:`bit_end`), A0 = -gamma e_perp + EI G from the coefficient table ``coef`` of
    :func:`solve_string` (filled with full=True), the formulas of :func:`profile_frame` (rows P_K ..
    P_INC) and of core._check_inputs (build rate, clearance max((hole_d - OD)/2, 1e-6)).
    """
    n = m + 2
    e = np.empty((2, E_COLS))
    bit_end(half, h, L, total, m, e)
    row = np.empty(F_COLS)
    for i in range(n):
        if i < m:
            r = 2 * i
            tx, ty, tz = half[r, H_T], half[r, H_T + 1], half[r, H_T + 2]
            kx, ky, kz = half[r, H_K], half[r, H_K + 1], half[r, H_K + 2]
            wx, wy, wz = half[r, H_W], half[r, H_W + 1], half[r, H_W + 2]
            fx0, fy0, fz0 = half[r, H_PHI], half[r, H_PHI + 1], half[r, H_PHI + 2]
            px, py, pz = half[r, H_POS], half[r, H_POS + 1], half[r, H_POS + 2]
            gx, gy, gz = G[i, 0], G[i, 1], G[i, 2]
            qx, qy, qz = Wp[i, 0], Wp[i, 1], Wp[i, 2]
        else:
            r = i - m
            tx, ty, tz = e[r, E_T], e[r, E_T + 1], e[r, E_T + 2]
            kx, ky, kz = e[r, E_K], e[r, E_K + 1], e[r, E_K + 2]
            wx, wy, wz = e[r, E_W], e[r, E_W + 1], e[r, E_W + 2]
            fx0, fy0, fz0 = e[r, E_PHI], e[r, E_PHI + 1], e[r, E_PHI + 2]
            px, py, pz = e[r, E_POS], e[r, E_POS + 1], e[r, E_POS + 2]
            gx, gy, gz = e[r, E_G], e[r, E_G + 1], e[r, E_G + 2]
            qx, qy, qz = e[r, E_WP], e[r, E_WP + 1], e[r, E_WP + 2]
        gam = coef[C_GAM, i]
        ei = coef[C_EI, i] if stiff else 0.0
        ex = 0.0 - tz * tx
        ey = 0.0 - tz * ty
        ez = 1.0 - tz * tz
        Ti = T[i]
        fx = -gam * ex + ei * gx - Ti * kx
        fy = -gam * ey + ei * gy - Ti * ky
        fz = -gam * ez + ei * gz - Ti * kz
        if stiff:
            cx = coef[C_CROT, i] * X[i]
            fx = fx + Q[i] * qx - cx * wx
            fy = fy + Q[i] * qy - cx * wy
            fz = fz + Q[i] * qz - cx * wz
        if i < m:
            fr = frame[i]
        else:  # node m (its grid point) and the bit: computed here
            _frame_point(tx, ty, tz, kx, ky, kz, wx, wy, wz, fx0, fy0, fz0, row)
            fr = row
        nx, ny, nz = fr[F_N], fr[F_N + 1], fr[F_N + 2]
        bx, by, bz = fr[F_B], fr[F_B + 1], fr[F_B + 2]
        out[P_K, i] = fr[F_K]
        out[P_FN, i] = fx * nx + fy * ny + fz * nz
        out[P_FB, i] = fx * bx + fy * by + fz * bz
        out[P_TORS, i] = fr[F_TORS]
        out[P_INC, i] = fr[F_INC]
        out[P_TVD, i] = pz
        pos[i, 0] = px
        pos[i, 1] = py
        pos[i, 2] = pz
        out[P_FAX, i] = coef[C_CAX, i] * X[i]
        out[P_BUILD, i] = fr[F_BUILD]
        out[P_SINC, i] = fr[F_SINC]
        cl = 0.5 * (hole_d - coef[C_OD, i])
        out[P_CLEAR, i] = cl if cl > 1e-6 else 1e-6


@_jit
def joint_forces(lo, hi, md, X, pc, L, Lj, nj, tops, force):
    """Side force per tool joint (core.joint_side_forces' formulas): joints of length Lj [m] from the bit up,
    tops (nj,) their top MD [m] (surface .. bit), force (nj,) the contact force X [N/m] integrated over each
    joint (piecewise constant over the node cells [lo, hi]) plus the point loads pc [N] of the nodes in it.
    A non-finite X makes the integral non-finite from there on (as a cumulative sum).  Returns (the largest
    finite joint force, NaN if none; the largest point load) [N]."""
    n = X.shape[0]
    for k in range(nj):
        v = L - Lj * (nj - k)
        tops[k] = v if v > 0.0 else 0.0
    # cumulative integral at the cell edges xe = lo[0..n-1], hi[n-1]; edges of the joints = tops, L
    c = 0            # cell holding the current edge
    acc = 0.0        # integral up to lo[c]
    prev = 0.0
    for k in range(nj + 1):
        x = tops[k] if k < nj else L
        while c < n - 1 and lo[c + 1] <= x:
            acc += X[c] * (hi[c] - lo[c])
            c += 1
        if x <= lo[0]:
            val = 0.0
        elif c == n - 1 and x >= hi[n - 1]:
            val = acc + X[c] * (hi[c] - lo[c])
        else:
            val = acc + X[c] * (x - lo[c])
        if k > 0:
            force[k - 1] = val - prev
        prev = val
    j = 0
    pmax = 0.0 if n == 0 else -math.inf
    for i in range(n):  # point loads to the joint holding the node (tops ascending)
        while j < nj - 1 and tops[j + 1] <= md[i]:
            j += 1
        force[j] += pc[i]
        if pc[i] > pmax:
            pmax = pc[i]
    fmax = -math.inf
    any_finite = False
    for k in range(nj):
        if math.isfinite(force[k]):
            any_finite = True
            if force[k] > fmax:
                fmax = force[k]
    return (fmax if any_finite else math.nan), pmax
