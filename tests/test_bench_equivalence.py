"""The fast solver equals the straightforward reference solver of the benchmarks (bench/baseline.py).

bench/baseline.py is written from the equations (docs/concepts/models.md, paper Eqs. 17-21) with
numpy vectors and a Python loop, sharing no solver code with the package; the package's
compiled path (kernel.solve_string with the geometry's precomputed dot products), its numpy
path (core.coefficients + kernel.march, used without numba) and the Python bodies of the
kernels must all give its numbers: <= 1e-9 relative on the paper's six cells (stiff and
soft), on case 2 and on a moving bit.  Equality of results only: nothing here is timed.
"""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import torquedrag as td
from torquedrag.solver import core
from torquedrag.solver import kernel as kn
from torquedrag.solver.motion import Motion

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "bench"))
from baseline import Baseline  # noqa: E402

REL = 1e-9
#: the paper's Tables 2 and 3: ideal well, mu = 0.2, trip out / trip in at nu = 100, 2, 0.01
PAPER_CELLS = [(op, nu) for op in ("trip_out", "trip_in") for nu in (100.0, 2.0, 0.01)]
MODELS = ("stiff", "soft")


def _prepared(name):
    prep = td.prepare(td.load_scenario(ROOT / "scenarios" / "paper" / f"{name}.toml"))
    return prep, Baseline(prep)


@pytest.fixture(scope="module")
def ideal():
    return _prepared("ideal")


@pytest.fixture(scope="module")
def case2():
    return _prepared("case2")


def _baseline_of(bl, r, profiles=False):
    """The reference solve of the case td.solve gave r for (same motion, model, bit depth)."""
    m = r.motion
    return bl.solve(axial_velocity_m_per_s=m.axial_velocity_m_per_s, rpm=m.rpm, model=r.model,
                    bit_depth_m=r.bit_depth_m, weight_on_bit_N=r.weight_on_bit_N,
                    torque_on_bit_Nm=r.torque_on_bit_Nm, profiles=profiles)


def _assert_same_loads(r, b):
    assert r.surface_axial_force_N == pytest.approx(b.surface_axial_force_N, rel=REL, abs=0)
    assert r.surface_torque_Nm == pytest.approx(b.surface_torque_Nm, rel=REL, abs=1e-9)
    assert r.max_contact_force_N_per_m == pytest.approx(b.max_contact_force_N_per_m, rel=REL, abs=0)


def _assert_same_array(a, b, what, scale=None):
    """Equal to REL of the array's scale (largest magnitude of the reference, or ``scale``)."""
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape, what
    s = float(np.max(np.abs(b))) if scale is None else scale
    np.testing.assert_allclose(a, b, rtol=0, atol=REL * max(s, 1e-300), err_msg=what)


@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("op,nu", PAPER_CELLS)
def test_paper_cells_equal_the_reference(ideal, op, nu, model):
    # Same equations, same discretisation: the six cells of the paper agree to rounding.
    prep, bl = ideal
    r = td.solve(prep, operation=op, nu=nu, model=model, profiles=False)
    b = _baseline_of(bl, r)
    _assert_same_loads(r, b)


@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("op,nu", PAPER_CELLS)
def test_case2_equals_the_reference(case2, op, nu, model):
    # The tortuous case 2 (twice Table 1's distortions): largest curvature, stiff-string terms matter.
    prep, bl = case2
    r = td.solve(prep, operation=op, nu=nu, model=model, profiles=False)
    _assert_same_loads(r, _baseline_of(bl, r))


def _bit_depths(prep):
    """Bit depths that exercise the cut at the bit: on nodes, at the h/4 switch, shallow, near TD."""
    g = prep.grid
    h, L = g.h_m, g.total_md_m
    rng = np.random.default_rng(7)
    return [L, L - 0.1 * h, L - 0.3 * h, 400 * h, 400.25 * h, 400.2499 * h, 400.7 * h, 0.3 * h, 0.9 * h,
            1.2 * h, 2.0, 0.5 * L + 0.01] + list(rng.uniform(0.05 * L, L, 4))


@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("well", ["ideal", "case2"])
def test_moving_bit_equals_the_reference(request, well, model):
    # The bit anywhere in (0, TD]: the last two cells rebuilt at the bit, sections moving with it.
    prep, bl = request.getfixturevalue(well)
    for L in _bit_depths(prep):
        for op, kw in (("trip_out", dict(axial_velocity_m_per_s=0.4, rpm=60.0)), ("trip_in", dict(nu=2.0))):
            r = td.solve(prep, operation=op, model=model, bit_depth_m=L, profiles=True, **kw)
            b = _baseline_of(bl, r)
            _assert_same_loads(r, b)
            p = r.profiles
            _assert_same_array(p.md_m, b.md_m, f"md at L={L}")
            _assert_same_array(p.axial_force_N, b.axial_force_N, f"T at L={L}")
            _assert_same_array(p.torque_Nm, b.torque_Nm, f"Q at L={L}", scale=max(np.abs(b.torque_Nm).max(), 1.0))
            _assert_same_array(p.contact_force_N_per_m, b.contact_force_N_per_m, f"X at L={L}")


@pytest.mark.parametrize("well", ["ideal", "case2"])
def test_truncated_grid_equals_the_reference_cells(request, well):
    # AxisGrid.truncate (compiled bit_end) against the reference's own cut at the bit: nodes, cells,
    # point values and the finite-volume averages G, Wp, kF, tz of every cell.
    prep, bl = request.getfixturevalue(well)
    for L in _bit_depths(prep):
        sg = prep.grid.truncate(L)
        ref = bl._string_grid(min(L, prep.grid.total_md_m))
        for ours, theirs in (("md_m", "md"), ("cell_lo_m", "lo"), ("cell_hi_m", "hi"), ("t", "t"), ("kappa", "kappa"),
                             ("w", "w"), ("G", "G"), ("Wp", "Wp"), ("kF", "kF"), ("tz", "tz"), ("pos_m", "pos"),
                             ("phi", "phi")):
            _assert_same_array(getattr(sg, ours), ref[theirs], f"{ours} at L={L}")


@pytest.mark.parametrize("model", MODELS)
def test_profiles_equal_the_reference(case2, model):
    # Every profile the solve reports, against the reference's own profile formulas.
    prep, bl = case2
    r = td.solve(prep, operation="trip_out", nu=2.0, model=model, profiles=True)
    b = _baseline_of(bl, r, profiles=True)
    p, bp = r.profiles, b.profiles
    fmax = float(np.max(b.contact_force_N_per_m))
    for name in ("contact_normal_N_per_m", "contact_binormal_N_per_m", "axial_friction_N_per_m"):
        _assert_same_array(getattr(p, name), bp[name], name, scale=fmax)
    for name in ("curvature_1_per_m", "torsion_1_per_m", "inclination_rad", "buoyed_weight_N_per_m", "tvd_m",
                 "position_m"):
        _assert_same_array(getattr(p, name), bp[name], name)


@pytest.mark.parametrize("model", MODELS)
def test_profiles_flag_leaves_the_loads_unchanged(ideal, model):
    # profiles=False and True run the same march: identical numbers, not just close ones.
    prep, _ = ideal
    for L in (None, 5000.3):
        a = td.solve(prep, operation="trip_out", nu=2.0, model=model, bit_depth_m=L, profiles=False)
        b = td.solve(prep, operation="trip_out", nu=2.0, model=model, bit_depth_m=L, profiles=True)
        assert (a.surface_axial_force_N, a.surface_torque_Nm, a.max_contact_force_N_per_m) == \
            (b.surface_axial_force_N, b.surface_torque_Nm, b.max_contact_force_N_per_m)
        np.testing.assert_array_equal(b.profiles.axial_force_N[0], a.surface_axial_force_N)


def _numpy_path(prep, motion, model, L, wob=0.0):
    """The package's numpy path (what runs without numba): truncate + coefficients + march."""
    sc = prep.scenario
    sg = prep.grid.truncate(L)
    c = core.coefficients(sg, sc.string, sc.hole, sc.fluid, motion, model,
                          sc.model.velocity_regularization_m_per_s, L)
    return sg, c, core.run_march(c, wob, 0.0)


@pytest.mark.parametrize("model", MODELS)
def test_numpy_path_equals_the_reference_and_the_compiled_path(ideal, model):
    prep, bl = ideal
    for op, nu in PAPER_CELLS:
        for L in (prep.grid.total_md_m, 3333.3):
            r = td.solve(prep, operation=op, nu=nu, model=model, bit_depth_m=L, profiles=True)
            _, c, (T, Q, X, status) = _numpy_path(prep, r.motion, model, L)
            b = _baseline_of(bl, r)
            assert status == -1
            assert T[0] == pytest.approx(b.surface_axial_force_N, rel=REL)
            assert Q[0] == pytest.approx(b.surface_torque_Nm, rel=REL)
            _assert_same_array(r.profiles.axial_force_N, T, "T compiled vs numpy")
            _assert_same_array(r.profiles.contact_force_N_per_m, X, "X compiled vs numpy")


def _kernel_args(prep, motion, model, L, full, wob=0.0):
    sc, g = prep.scenario, prep.grid
    m = kn.bit_cell(L, g.h_m)
    n = m + 2
    fr = sc.hole.friction
    return (g.half, g.node_dots, g.h_m, L, g.total_md_m, m, core._section_table(sc.string, sc.fluid),
            np.array((fr.top_md_m, fr.mu)), sc.hole.diameter_m, motion.axial_velocity_m_per_s,
            motion.omega_rad_per_s, sc.model.velocity_regularization_m_per_s ** 2, model == "stiff", True, full, 2,
            -wob, 0.0, np.empty((kn.C_ROWS, n)), np.empty(n), np.empty(n), np.empty(n))


def _equal_to_rounding(a, b):
    """Equal to 1e-12 relative, or to 1e-12 of each row's largest magnitude: the compiled march fuses
    multiply-adds (one rounding instead of two), and where the contact force is near zero its square
    root amplifies the rounding of |B|^2, a sum of terms of the size of the largest forces squared."""
    for x, y in zip(np.atleast_2d(a), np.atleast_2d(b)):
        fin = np.isfinite(y)
        scale = float(np.abs(y[fin]).max()) if fin.any() else 0.0
        np.testing.assert_allclose(x, y, rtol=1e-12, atol=max(1e-12 * scale, 1e-300))


@pytest.mark.skipif(not kn.COMPILED, reason="numba absent: the kernels already run as Python everywhere")
@pytest.mark.parametrize("model", MODELS)
def test_python_bodies_of_the_kernels_equal_the_compiled_ones(case2, model):
    # .py_func is the kernel as plain Python (what runs without numba): same numbers as compiled.
    prep, _ = case2
    motion = Motion(axial_velocity_m_per_s=0.4, rpm=60.0)
    for L in (prep.grid.total_md_m, 4321.0, 0.4 * prep.grid.h_m):
        fast = _kernel_args(prep, motion, model, L, True)
        slow = _kernel_args(prep, motion, model, L, True)
        out_fast = kn.solve_string(*fast)
        out_slow = kn.solve_string.py_func(*slow)
        assert out_fast[:2] == out_slow[:2]
        assert out_fast[2] == pytest.approx(out_slow[2], rel=1e-12)
        for a, b in zip(fast[-4:], slow[-4:]):
            _equal_to_rounding(a, b)
        e1, e2 = np.empty((2, kn.E_COLS)), np.empty((2, kn.E_COLS))
        m = kn.bit_cell(L, prep.grid.h_m)
        kn.bit_end(prep.grid.half, prep.grid.h_m, L, prep.grid.total_md_m, m, e1)
        kn.bit_end.py_func(prep.grid.half, prep.grid.h_m, L, prep.grid.total_md_m, m, e2)
        np.testing.assert_allclose(e1, e2, rtol=1e-13, atol=1e-300)
        # the numpy path's march, compiled and as Python
        _, c, (T, Q, X, _) = _numpy_path(prep, motion, model, L)
        args = [c.md, c.g, c.b, c.cax, c.crot, c.aa, c.ak, c.aW, c.kk, c.WW, c.kW, c.aw, c.Ww, c.qa, c.qb, c.qf, c.hc, c.pc,
                0.0, 0.0]
        T2, Q2, X2 = np.empty_like(T), np.empty_like(T), np.empty_like(T)
        assert kn.march.py_func(*args, T2, Q2, X2) == -1
        for a, b in ((T2, T), (Q2, Q), (X2, X)):
            _equal_to_rounding(a, b)


@pytest.mark.skipif(not kn.COMPILED, reason="numba absent")
def test_python_body_of_the_profile_kernel_equals_the_compiled_one(case2):
    prep, _ = case2
    r = td.solve(prep, operation="trip_out", nu=2.0, profiles=True)
    sc = prep.scenario
    sg, c, (T, Q, X, _) = _numpy_path(prep, r.motion, "stiff", prep.grid.total_md_m)
    a, b = np.empty((kn.P_ROWS, len(T))), np.empty((kn.P_ROWS, len(T)))
    kn.profile_frame(sg.t, sg.kappa, sg.w, sg.Wp, sg.phi, c.A0, T, Q, X, c.crot, True, a)
    kn.profile_frame.py_func(sg.t, sg.kappa, sg.w, sg.Wp, sg.phi, c.A0, T, Q, X, c.crot, True, b)
    np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-20)
    assert sc.name == "paper-case2"


def test_multi_section_string_with_friction_intervals_equals_the_reference():
    # Sections and friction intervals cut cells: the length-averaged properties of both paths.
    # (the reference is the zero-clearance model: the scenario on it)
    sc = td.load_scenario(ROOT / "scenarios" / "real" / "land_well.toml")
    sc = replace(sc, model=replace(sc.model, clearance=False))
    prep = td.prepare(sc)
    bl = Baseline(prep)
    for L in (prep.grid.total_md_m, 2000.0, 1500.0, 130.0, 260.5):
        for op in ("trip_out", "trip_in", "rotate"):
            r = td.solve(prep, operation=op, bit_depth_m=L, profiles=True)
            b = _baseline_of(bl, r)
            _assert_same_loads(r, b)
            _assert_same_array(r.profiles.axial_force_N, b.axial_force_N, f"T {op} L={L}")


@pytest.mark.parametrize("mu,wob,a,rpm,locks", [(0.25, 3e5, -0.01, 60.0, False), (0.6, 2e6, -0.3, 0.0, True)])
def test_helical_buckling_and_lock_up_are_the_same_in_both_solvers(mu, wob, a, rpm, locks):
    # Slacking off WOB into the horizontal lateral buckles the string helically (Mitchell's extra
    # contact); with more friction and WOB the compression runs away (helical lock-up) and both
    # solvers stop at the same node and agree on the loads up to there.
    sc = td.load_scenario(ROOT / "scenarios" / "horizontal" / "buckling.toml")
    prep = td.prepare(sc)
    bl = Baseline(prep)
    hole = replace(sc.hole, friction=sc.hole.friction.scaled_to(mu))
    motion = Motion(axial_velocity_m_per_s=a, rpm=rpm, operation="drill")
    r = core.solve_on_grid(prep.grid, sc.string, hole, sc.fluid, motion, weight_on_bit_N=wob,
                           v_reg_m_per_s=sc.model.velocity_regularization_m_per_s, profiles=True,
                           clearance=False)  # the reference's (zero-clearance) model
    b = bl.solve(axial_velocity_m_per_s=a, rpm=rpm, mu=mu, weight_on_bit_N=wob)
    assert r.checks.buckling["helical"]  # the helical branch of the contact force is exercised
    assert r.lock_up_reason.startswith("helical lock-up") is locks
    assert (b.diverged_node >= 0) is locks
    if locks:
        # above the divergence the package reports undefined loads (NaN), the reference the
        # capped march values; below it both must agree
        assert np.isnan(r.surface_axial_force_N) and np.isnan(r.hookload_N)
        k = b.diverged_node + 1
        assert np.isnan(r.profiles.axial_force_N[:k]).all()
        _assert_same_array(r.profiles.axial_force_N[k:], np.asarray(b.axial_force_N)[k:], f"T wob={wob}")
        return
    _assert_same_loads(r, b)
    _assert_same_array(r.profiles.axial_force_N, b.axial_force_N, f"T wob={wob}")


_NO_NUMBA = r"""
import json, sys
sys.modules["numba"] = None          # as if numba were not installed
sys.path[:0] = [sys.argv[1], sys.argv[2]]
import torquedrag as td
from torquedrag.solver import kernel as kn
from baseline import Baseline
out = {"have_numba": kn.HAVE_NUMBA, "compiled": kn.COMPILED, "worst": 0.0}
for name in ("ideal", "case2"):
    prep = td.prepare(td.load_scenario(sys.argv[3] + f"/{name}.toml"))
    bl = Baseline(prep)
    for model in ("stiff", "soft"):
        for op in ("trip_out", "trip_in"):
            for nu in (100.0, 2.0, 0.01):
                for L in (None, 4444.4):
                    r = td.solve(prep, operation=op, nu=nu, model=model, bit_depth_m=L, profiles=(L is None))
                    b = bl.solve(axial_velocity_m_per_s=r.motion.axial_velocity_m_per_s, rpm=r.motion.rpm,
                                 model=model, bit_depth_m=L)
                    for x, y in ((r.surface_axial_force_N, b.surface_axial_force_N),
                                 (r.surface_torque_Nm, b.surface_torque_Nm)):
                        out["worst"] = max(out["worst"], abs(x - y) / abs(y))
print("RESULT " + json.dumps(out))
"""


@pytest.mark.integration
def test_without_numba_the_package_gives_the_reference_numbers(tmp_path):
    # A process where numba cannot be imported: the numpy path with the march as Python.
    script = tmp_path / "no_numba.py"
    script.write_text(_NO_NUMBA)
    p = subprocess.run([sys.executable, str(script), str(ROOT / "src"), str(ROOT / "bench"),
                        str(ROOT / "scenarios" / "paper")], capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout.split("RESULT ", 1)[1])
    assert out["have_numba"] is False and out["compiled"] is False
    assert out["worst"] <= REL


_CACHE_PROBE = r"""
import json, sys, warnings
sys.path.insert(0, sys.argv[1])
with warnings.catch_warnings(record=True) as w:
    warnings.simplefilter("always")
    import torquedrag as td
    from torquedrag.solver import kernel as kn
    prep = td.prepare(td.load_scenario(sys.argv[2]))
    r = td.solve(prep, operation="trip_out", nu=2.0, profiles=False)
st = kn.solve_string.stats
print("RESULT " + json.dumps({"file": kn.__file__, "cache_dir": kn.CACHE_DIR, "hookload_N": r.hookload_N,
                              "hits": sum(st.cache_hits.values()), "misses": sum(st.cache_misses.values()),
                              "warnings": [str(x.message) for x in w if "numba" in str(x.message)]}))
"""


def _probe(tmp_path, pkg_parent, env):
    script = tmp_path / "probe.py"
    script.write_text(_CACHE_PROBE)
    p = subprocess.run([sys.executable, str(script), str(pkg_parent), str(ROOT / "scenarios/paper/ideal.toml")],
                       capture_output=True, text=True, timeout=600, env=env)
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout.split("RESULT ", 1)[1])


def _copy_package(dest: Path) -> Path:
    shutil.copytree(ROOT / "src" / "torquedrag", dest / "torquedrag",
                    ignore=shutil.ignore_patterns("__pycache__", "*.nbi", "*.nbc"))
    return dest


@pytest.mark.integration
@pytest.mark.skipif(not kn.COMPILED or not kn.CACHE_DIR, reason="numba absent or no writable cache folder here")
def test_a_fresh_copy_of_the_package_loads_the_compiled_kernel_from_the_shared_cache(ideal, tmp_path):
    # An FMU's resources/torquedrag is a fresh copy in a new folder each run; the kernel's cache is
    # keyed by the source's content, so the copy finds what this process compiled (no recompilation).
    prep, _ = ideal
    here = td.solve(prep, operation="trip_out", nu=2.0, profiles=False)  # compiled (or loaded) and cached
    out = _probe(tmp_path, _copy_package(tmp_path / "copy"), dict(os.environ))
    assert out["file"].startswith(str(tmp_path))
    assert out["cache_dir"] == kn.CACHE_DIR
    assert out["misses"] == 0 and out["hits"] >= 1
    assert out["hookload_N"] == here.hookload_N


@pytest.mark.integration
@pytest.mark.skipif(not kn.COMPILED, reason="numba absent")
def test_without_a_writable_cache_folder_the_kernel_still_compiles_and_solves(ideal, tmp_path):
    # numba's cache=True raises at import when no cache folder is writable (read-only install, no
    # home); the kernel then compiles in memory with one warning, and gives the same numbers.
    prep, _ = ideal
    here = td.solve(prep, operation="trip_out", nu=2.0, profiles=False)
    blocker = tmp_path / "not_a_dir"
    blocker.write_text("a file where the cache folders would go")
    pkg = _copy_package(tmp_path / "ro")
    (pkg / "torquedrag" / "solver" / "__pycache__").write_text("blocks numba's in-tree cache")
    env = {k: v for k, v in os.environ.items() if not k.startswith(("NUMBA_", "TORQUEDRAG_NUMBA"))}
    env.update(TORQUEDRAG_NUMBA_CACHE_DIR=str(blocker / "x"), XDG_CACHE_HOME=str(blocker), HOME=str(blocker),
               PYTHONDONTWRITEBYTECODE="1")
    out = _probe(tmp_path, pkg, env)
    assert out["cache_dir"] == ""
    assert len(out["warnings"]) == 1 and "TORQUEDRAG_NUMBA_CACHE_DIR" in out["warnings"][0]
    assert out["hookload_N"] == pytest.approx(here.hookload_N, rel=1e-12)
