"""Broomstick sweeps (torquedrag.sweep, CLI 'sweep'): closed forms, ordering, schedulers, outputs, chart."""
from __future__ import annotations

import csv
import json
import math
import pickle
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import torquedrag as td
from torquedrag import sweep as sw
from torquedrag.cli import main
from torquedrag.errors import InputError

ROOT = Path(__file__).resolve().parents[1]
IDEAL = ROOT / "scenarios" / "paper" / "ideal.toml"
SLANT = ROOT / "tests" / "data" / "sweep_slant.toml"
MEASURED = ROOT / "tests" / "data" / "sweep_measured_ideal.csv"
MUS = (0.1, 0.2, 0.3)

# the slant fixture: straight hole at I = 30 deg, w = 250 N/m, pipe OD 0.127 m, TD 2000 m
W_N_PER_M, INC_RAD, R_M, TD_M = 250.0, math.radians(30.0), 0.127 / 2, 2000.0


@pytest.fixture(scope="module")
def ideal():
    return td.load_scenario(IDEAL)


@pytest.fixture(scope="module")
def ideal_sweep(ideal):
    return sw.run_sweep(ideal, MUS, 5, scheduler="sync")


def test_depth_grid_is_even_and_ends_exactly_at_td():
    # hand calculation: TD*k/N, k = 1..N
    d = sw.depth_grid(9219.999484664862, 4)
    assert d[-1] == 9219.999484664862
    assert d[:-1] == pytest.approx([9219.999484664862 * k / 4 for k in (1, 2, 3)], rel=1e-15)
    assert sw.depth_grid(100.0, 1) == (100.0,)
    for bad in (0, -3, 2.5, True):
        with pytest.raises(InputError):
            sw.depth_grid(100.0, bad)


@settings(max_examples=60, deadline=None)
@given(td_m=st.floats(1.0, 2e4, allow_nan=False), n=st.integers(1, 500))
def test_depth_grid_properties(td_m, n):
    d = np.array(sw.depth_grid(td_m, n))
    assert len(d) == n and d[-1] == td_m
    assert np.all(d > 0) and np.all(np.diff(d) > 0)
    assert np.allclose(np.diff(d), td_m / n, rtol=1e-9)  # evenly spaced, step TD/N


def test_slant_well_broomstick_matches_closed_form():
    # Closed form on a straight inclined hole (Aadnoey, Fazaelizadeh & Hareland 2010, straight
    # section; Johancsik 1984): contact force per length N = w sin I everywhere, so
    #   trip out/in: hookload = w L cos I +- s_a mu w L sin I,  s_a = a / sqrt(a^2 + v_reg^2)
    #   rotate:      hookload = w L cos I,  torque = s_r mu w sin I r L, s_r = wr / sqrt(wr^2 + v_reg^2)
    res = sw.run_sweep(SLANT, MUS, 7, scheduler="sync")
    a, v_reg = 0.3, 1e-3
    wr = 60.0 * 2 * math.pi / 60.0 * R_M  # default rotate speed 60 rpm
    s_a = a / math.sqrt(a * a + v_reg * v_reg)
    s_r = wr / math.sqrt(wr * wr + v_reg * v_reg)
    assert len(res.rows) == 3 * 3 * 7
    for row in res.rows:
        L, mu = row["bit_depth_m"], row["friction"]
        base = W_N_PER_M * L * math.cos(INC_RAD)
        fr = mu * W_N_PER_M * L * math.sin(INC_RAD)
        want_h = {"trip_out": base + s_a * fr, "trip_in": base - s_a * fr, "rotate": base}[row["operation"]]
        want_q = s_r * fr * R_M if row["operation"] == "rotate" else 0.0
        assert row["hookload_N"] == pytest.approx(want_h, rel=1e-9)
        assert row["surface_torque_Nm"] == pytest.approx(want_q, rel=1e-9, abs=1e-9)
    assert res.depths_m == pytest.approx([TD_M * k / 7 for k in range(1, 8)], rel=1e-12)


def test_ideal_ordering_and_td_row_equals_solve(ideal, ideal_sweep):
    res = ideal_sweep
    assert res.frictions == MUS and res.operations == ("trip_out", "rotate", "trip_in")
    assert len(res.rows) == 45 and set(res.rows[0]) == set(sw.ROW_FIELDS)
    for mu in MUS:
        d, h_out, q_out = res.curve(mu, "trip_out")
        _, h_rot, _ = res.curve(mu, "rotate")
        _, h_in, _ = res.curve(mu, "trip_in")
        # friction opposes the motion: pick-up >= rotating >= slack-off at every depth
        assert np.all(h_out >= h_rot) and np.all(h_rot >= h_in)
        assert d[-1] == ideal.axis.total_md_m and np.all(np.diff(d) > 0)
        ref = td.solve(ideal, operation="trip_out", friction=mu)
        assert h_out[-1] == pytest.approx(ref.hookload_N, rel=1e-12)
        assert q_out[-1] == pytest.approx(ref.surface_torque_Nm, rel=1e-12)
    # more friction, more pick-up and less slack-off (monotone in mu)
    td_rows = {(r["friction"], r["operation"]): r["hookload_N"] for r in res.rows if r["bit_depth_m"] == d[-1]}
    assert td_rows[(0.1, "trip_out")] < td_rows[(0.2, "trip_out")] < td_rows[(0.3, "trip_out")]
    assert td_rows[(0.1, "trip_in")] > td_rows[(0.2, "trip_in")] > td_rows[(0.3, "trip_in")]


def test_threads_and_auto_give_the_same_rows_and_prepare_once(ideal, ideal_sweep):
    before = sw._prepare_calls
    seen = []
    r_thr = sw.run_sweep(ideal, MUS, 5, scheduler="threads", chunk_cases=2,
                         progress=lambda d, n: seen.append((d, n)))
    assert r_thr.rows == ideal_sweep.rows
    assert r_thr.chunks == 23
    # the Prepared was cached by the first sweep of this scenario: no rebuild for 23 tasks
    assert sw._prepare_calls == before
    assert seen[0] == (0, 45) and seen[-1] == (45, 45)
    assert [d for d, _ in seen] == sorted(d for d, _ in seen)
    r_auto = sw.run_sweep(IDEAL, MUS, 5)  # loaded from the path: same content token, same rows
    assert r_auto.rows == ideal_sweep.rows and r_auto.scheduler.startswith("auto")


def test_scenario_is_picklable_and_unpickled_solves_the_same(ideal):
    sc2 = pickle.loads(pickle.dumps(ideal))
    a = td.solve(ideal, operation="rotate", friction=0.2, bit_depth_m=5000.0, profiles=False)
    b = td.solve(sc2, operation="rotate", friction=0.2, bit_depth_m=5000.0, profiles=False)
    assert (a.hookload_N, a.surface_torque_Nm) == (b.hookload_N, b.surface_torque_Nm)


def test_local_processes_scheduler_same_rows(ideal, ideal_sweep):
    res = sw.run_sweep(ideal, MUS, 5, scheduler="processes", num_workers=2)
    assert res.rows == ideal_sweep.rows
    assert 1 <= res.processes <= 2 and "processes" in res.scheduler


@pytest.mark.integration
def test_distributed_cluster_cli_same_rows(ideal_sweep, capsys):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cl:
        rc = main(["sweep", str(IDEAL), "--friction", "0.1,0.2,0.3", "--depths", "5", "--json",
                   "--scheduler", cl.scheduler_address, "--chunk", "3"])
        out = capsys.readouterr()
        assert rc == 0, out.err
        rows = json.loads(out.out)
        assert rows == [dict(r) for r in ideal_sweep.rows]
        assert "distributed" in out.err and "15 tasks" in out.err
        with distributed.Client(cl.scheduler_address) as client:
            calls = client.run(lambda: __import__("torquedrag.sweep").sweep._prepare_calls)
        # the Prepared is built once per worker process, not once per task (15 tasks here)
        assert sorted(calls.values()) in ([1, 1], [0, 1])


def test_cli_outputs_json_csv_parquet(tmp_path, ideal_sweep, capsys):
    pq = pytest.importorskip("pyarrow.parquet")
    rc = main(["sweep", str(IDEAL), "--friction", "0.1,0.2,0.3", "--depths", "5", "--scheduler", "sync",
               "--json", "--out", str(tmp_path / "rows.parquet"), "--no-progress"])
    out = capsys.readouterr()
    assert rc == 0, out.err
    want = [dict(r) for r in ideal_sweep.rows]
    assert json.loads(out.out) == want
    t = pq.read_table(tmp_path / "rows.parquet")
    assert t.column_names == list(sw.ROW_FIELDS)
    assert t.to_pylist() == want
    assert t.schema.metadata[b"scenario"] == b"paper-ideal"
    rc = main(["sweep", str(IDEAL), "--depths", "5", "--scheduler", "sync", "--out", str(tmp_path / "rows.csv")])
    assert rc == 0
    with open(tmp_path / "rows.csv", newline="") as fh:
        got = list(csv.DictReader(ln for ln in fh if not ln.startswith("#")))
    assert [k for k in got[0]] == list(sw.ROW_FIELDS)
    for g, w in zip(got, want):
        assert g["operation"] == w["operation"] and float(g["friction"]) == w["friction"]
        for k in ("bit_depth_m", "hookload_N", "surface_torque_Nm"):
            assert float(g[k]) == w[k]  # repr round-trips floats exactly


def test_cli_png_is_written_and_not_trivial(tmp_path, capsys):
    import matplotlib.image as mpimg

    png = tmp_path / "broom.png"
    rc = main(["sweep", str(IDEAL), "--depths", "6", "--scheduler", "sync", "--png", str(png),
               "--measured", str(MEASURED)])
    out = capsys.readouterr()
    assert rc == 0, out.err
    assert png.stat().st_size > 40_000
    img = mpimg.imread(png)
    assert img.shape[0] > 800 and img.shape[1] > 1200
    rgb = (img[..., :3] * 255).round().astype(int).reshape(-1, 3)
    # the three operation colours are on the chart (trip out blue, rotate green, trip in red)
    for hexcol in ("#1f5fa8", "#2e7d32", "#c62828"):
        c = np.array([int(hexcol[i:i + 2], 16) for i in (1, 3, 5)])
        assert (np.abs(rgb - c).sum(axis=1) < 12).sum() > 200, hexcol
    assert len(np.unique(rgb @ np.array([65536, 256, 1]))) > 500  # anti-aliased lines, text, shades
    assert "trip_out" in out.out  # the TD table on stdout


@pytest.mark.parametrize("kwargs, field", [
    (dict(frictions=(0.1, 2.5), depths=3), "friction"),
    (dict(frictions=(0.1, 0.1), depths=3), "friction"),
    (dict(frictions=(), depths=3), "friction"),
    (dict(frictions=(0.2,), depths=0), "depths"),
    (dict(frictions=(0.2,), depths=[100.0, 1e6]), "bit_depth_m"),
    (dict(frictions=(0.2,), depths=3, operations=("trip_out", "backream")), "operations"),
    (dict(frictions=(0.2,), depths=3, scheduler=42), "scheduler"),
])
def test_bad_inputs_raise_input_error(ideal, kwargs, field):
    with pytest.raises(InputError) as e:
        sw.run_sweep(ideal, **kwargs)
    assert e.value.field == field


def test_cli_errors_are_one_line_exit_2(tmp_path, capsys):
    assert main(["sweep", str(IDEAL), "--friction", "0.1,abc"]) == 2
    assert "friction = 'abc'" in capsys.readouterr().err
    assert main(["sweep", str(IDEAL), "--out", str(tmp_path / "x.xlsx")]) == 2
    assert ".parquet or .csv" in capsys.readouterr().err
    assert main(["sweep", str(tmp_path / "missing.toml")]) == 2
    bad = tmp_path / "m.csv"
    bad.write_text("bit_depth_m,operation,hookload_N\n100,trip_out,12x\n")
    assert main(["sweep", str(IDEAL), "--measured", str(bad), "--png", str(tmp_path / "a.png")]) == 2
    err = capsys.readouterr().err
    assert f"{bad}:2" in err and "'12x'" in err
    deep = tmp_path / "deep.csv"
    deep.write_text("bit_depth_m,operation,hookload_N\n100,trip_out,1e5\n99999,trip_in,1e5\n")
    assert main(["sweep", str(IDEAL), "--measured", str(deep), "--png", str(tmp_path / "b.png")]) == 2
    assert f"{deep}:3: bit_depth_m = 99999.0" in capsys.readouterr().err


def test_friction_open_varies_open_hole_with_cased_fixed_closed_form(capsys):
    # The usual broomstick: open-hole mu varied, cased mu (0.25, the scenario's) kept above the
    # shoe at 800 m.  Closed form on the straight slant (Aadnoey et al. 2010, straight section):
    #   trip out/in: hookload = w L cos I +- s_a w sin I (mu_c min(L, 800) + mu_o max(L - 800, 0))
    #   rotate:      torque   = s_r w sin I r (mu_c min(L, 800) + mu_o max(L - 800, 0))
    res = sw.run_sweep(SLANT, (0.1, 0.4), 8, scheduler="sync", friction_zone="open")
    a, v_reg, mu_c, shoe = 0.3, 1e-3, 0.25, 800.0
    wr = 60.0 * 2 * math.pi / 60.0 * R_M
    s_a = a / math.sqrt(a * a + v_reg * v_reg)
    s_r = wr / math.sqrt(wr * wr + v_reg * v_reg)
    assert res.friction_zone == "open"
    for row in res.rows:
        L, mu_o = row["bit_depth_m"], row["friction"]
        mu_l = mu_c * min(L, shoe) + mu_o * max(L - shoe, 0.0)
        base = W_N_PER_M * L * math.cos(INC_RAD)
        fr = W_N_PER_M * math.sin(INC_RAD) * mu_l
        want_h = {"trip_out": base + s_a * fr, "trip_in": base - s_a * fr, "rotate": base}[row["operation"]]
        want_q = s_r * fr * R_M if row["operation"] == "rotate" else 0.0
        assert row["hookload_N"] == pytest.approx(want_h, rel=1e-9)
        assert row["surface_torque_Nm"] == pytest.approx(want_q, rel=1e-9, abs=1e-9)
    # the shallow depths (all cased) do not depend on the open-hole factor
    d1, h1, _ = res.curve(0.1, "trip_out")
    d4, h4, _ = res.curve(0.4, "trip_out")
    assert np.array_equal(h1[d1 <= shoe], h4[d4 <= shoe]) and (h4[d4 > shoe] > h1[d1 > shoe]).all()
    # CLI: --friction-open and --friction open=... give the same rows as the API
    rows = []
    for flag in (["--friction-open", "0.1,0.4"], ["--friction", "open=0.1,0.4"]):
        assert main(["sweep", str(SLANT), *flag, "--depths", "8", "--scheduler", "sync", "--json", "--no-progress"]) == 0
        rows.append(json.loads(capsys.readouterr().out))
    assert rows[0] == rows[1]
    assert [r["hookload_N"] for r in rows[0]] == pytest.approx([r["hookload_N"] for r in res.rows], rel=1e-12)


def test_friction_cased_and_zone_errors(capsys):
    res = sw.run_sweep(SLANT, (0.1,), [2000.0], operations=("trip_out",), scheduler="sync", friction_zone="cased")
    s_a = 0.3 / math.sqrt(0.09 + 1e-6)
    want = W_N_PER_M * 2000 * math.cos(INC_RAD) + s_a * W_N_PER_M * math.sin(INC_RAD) * (0.1 * 800 + 0.25 * 1200)
    assert res.rows[0]["hookload_N"] == pytest.approx(want, rel=1e-9)
    with pytest.raises(InputError, match="shoe_md_m"):  # the paper well has no shoe
        sw.run_sweep(IDEAL, (0.1,), 2, scheduler="sync", friction_zone="open")
    assert main(["sweep", str(IDEAL), "--friction-open", "0.1"]) == 2
    assert "hole.shoe_md_m" in capsys.readouterr().err
    assert main(["sweep", str(SLANT), "--friction", "0.1", "--friction-open", "0.2"]) == 2
    assert "give one of" in capsys.readouterr().err


def test_sweep_units_field_json_and_table(capsys):
    si = sw.run_sweep(SLANT, (0.2,), 2, operations=("trip_out",), scheduler="sync")
    field = json.loads(si.to_json(units="field"))
    for a, b in zip(si.rows, field):
        assert b["hookload_klbf"] == pytest.approx(a["hookload_N"] / 4448.2216, rel=1e-8)
        assert b["surface_torque_kft_lbf"] == pytest.approx(a["surface_torque_Nm"] / 1355.8179, rel=1e-7)
        assert b["bit_depth_ft"] == pytest.approx(a["bit_depth_m"] / 0.3048, rel=1e-12)
        assert b["friction"] == a["friction"] and b["operation"] == a["operation"]
    assert main(["sweep", str(SLANT), "--friction", "0.2", "--depths", "2", "--operations", "trip_out",
                 "--scheduler", "sync", "--units", "field", "--no-progress"]) == 0
    out = capsys.readouterr().out
    assert "hookload [klbf]" in out and f"{si.rows[-1]['hookload_N'] / 4448.2216:.2f}" in out
    assert f"TD = {2000 / 0.3048:.1f} ft" in out
