"""What a Prepared and the solver keep between solves (issue 20: checks and tables once per prepared case, not
per solve): a solve after others on the same Prepared gives exactly the numbers of a solve on a fresh one,
bad arguments still raise every time, and the trusted result constructors give the same frozen instances."""
from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

import torquedrag as td
from torquedrag.checks.evaluate import CheckResult
from torquedrag.errors import InputError
from torquedrag.solver import core
from torquedrag.solver.result import Profiles, TDResult

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def scenario():
    return td.load_scenario(ROOT / "scenarios" / "horizontal" / "buckling.toml")


def _numbers(r: TDResult) -> list:
    out = [r.summary()]
    if r.profiles is not None:
        p = r.profiles
        out += [(k, v) for k, v in vars(p).items() if isinstance(v, np.ndarray)]
        out += sorted(p.extra.items())
    return out


def _same(a: list, b: list) -> None:
    assert len(a) == len(b)
    sa, sb = a[0], b[0]
    assert sa.keys() == sb.keys()
    for k in sa:
        x, y = sa[k], sb[k]
        if isinstance(x, float):
            assert (x == y) or (x != x and y != y), k
        else:
            assert x == y, k
    for (ka, va), (kb, vb) in zip(a[1:], b[1:]):
        assert ka == kb
        assert va.dtype == vb.dtype and np.array_equal(va, vb, equal_nan=va.dtype.kind == "f"), ka


CASES = [dict(operation="trip_out"), dict(operation="trip_in", friction=0.31), dict(operation="rotate", rpm=90.0),
         dict(operation="trip_in", friction=0.31, bit_depth_m=2500.0), dict(operation="drill", weight_on_bit_N=8e4),
         dict(operation="trip_out", nu=2.0, model="soft"), dict(operation="trip_in", friction=0.31)]


@pytest.mark.parametrize("profiles", [False, True])
def test_repeated_solves_on_one_prepared_equal_fresh_ones(scenario, profiles):
    # the second and later solves reuse the cached motion, friction-replaced hole, section tables and the
    # checks' critical loads (same bit depth): every number equals a solve on a freshly prepared case
    prep = td.prepare(scenario)
    for kw in CASES + CASES[::-1]:
        got = td.solve(prep, profiles=profiles, **kw)
        core._CRITICAL.clear()
        fresh = td.solve(td.prepare(scenario), profiles=profiles, **kw)
        _same(_numbers(got), _numbers(fresh))


def test_bad_arguments_raise_on_every_call(scenario):
    prep = td.prepare(scenario)
    for _ in range(2):   # nothing is cached for an argument that failed
        with pytest.raises(InputError, match="friction"):
            td.solve(prep, operation="trip_out", friction=2.5)
        with pytest.raises(InputError, match="nu"):
            td.solve(prep, operation="rotate", nu=3.0)
        with pytest.raises(InputError, match="weight_on_bit_N"):
            td.solve(prep, operation="trip_out", weight_on_bit_N=1e4)
    # an unhashable argument is not cached, and still checked
    with pytest.raises(InputError):
        td.solve(prep, operation="trip_out", friction=[0.2])


def test_trusted_constructors_give_the_dataclass_instances(scenario):
    r = td.solve(td.prepare(scenario), operation="trip_out")
    values = {f.name: getattr(r, f.name) for f in dataclasses.fields(TDResult)}
    a, b = TDResult(**values), TDResult._from_dict(values)
    assert type(b) is TDResult and vars(a) == vars(b)
    with pytest.raises(dataclasses.FrozenInstanceError):
        b.hookload_N = 0.0
    c = r.checks
    cvals = {f.name: getattr(c, f.name) for f in dataclasses.fields(CheckResult)}
    assert type(c) is CheckResult and vars(CheckResult(**cvals)) == vars(CheckResult._trusted(**cvals))
    p = r.profiles
    arrays = {f.name: getattr(p, f.name).copy() for f in dataclasses.fields(Profiles)
              if isinstance(getattr(p, f.name), np.ndarray) and f.name not in ("point_load_N", "joint_top_md_m",
                                                                             "joint_side_force_N")}
    q = Profiles._trusted(**arrays)
    assert type(q) is Profiles and q.extra == {} and q.point_load_N is None
    for k, v in arrays.items():
        assert getattr(q, k) is v and not v.flags.writeable, k   # read-only, as __post_init__ makes them


def test_the_critical_load_cache_lets_a_dropped_well_go():
    # the checks' cached critical loads are kept per prepared well while it lives, and freed with it
    # (they held every solved grid alive before: 1.5 GB after 40 fresh prepares of a fine grid)
    import gc
    import weakref

    p = td.prepare(td.load_scenario(ROOT / "scenarios" / "paper" / "case1.toml"))   # zero clearance: compiled checks
    td.solve(p, operation="trip_out")
    grids = [g for g in core._CRITICAL.keys()]
    assert grids, "a solve with profiles keeps its critical loads"
    ref = weakref.ref(grids[-1])
    del p, grids
    gc.collect()
    assert ref() is None
