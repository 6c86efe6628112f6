"""Tests of the rerun recording of a co-simulation (torquedrag.viz.rerun_log).

Pure helpers are checked by hand; recordings of short co-simulations (FMUs built once per session
in a subprocess) are read back with ``rr.chunk.RrdReader(path).stream().collect()`` and compared with
the run's own series and with closed forms (the paper well's end point l = 8000 m, h = 4000 m).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

rr = pytest.importorskip("rerun")

import torquedrag as td  # noqa: E402
from torquedrag.viz import rerun_log as rl  # noqa: E402

from conftest import write_paper_cosim_scenario  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
COSIM = ROOT / "scenarios" / "cosim"


# ---------------------------------------------------------------------------------------------- helpers
@pytest.mark.parametrize("x, expected", [(0.7, 1.0), (1.0, 1.0), (1.3, 2.0), (2.1, 2.5), (3.0, 5.0), (7.0, 10.0),
                                         (4500.0, 5000.0), (0.012, 0.02)])
def test_nice_ceil_by_hand(x, expected):
    assert rl.nice_ceil(x) == pytest.approx(expected)


def test_ticks_by_hand():
    # 0 .. 2000 in ~5 steps: step nice_ceil(400) = 500 -> 0, 500, 1000, 1500, 2000
    assert rl._ticks(0.0, 2000.0).tolist() == [0.0, 500.0, 1000.0, 1500.0, 2000.0]
    # -300 .. 900: step nice_ceil(240) = 250 -> first tick ceil(-300/250)*250 = -250
    assert rl._ticks(-300.0, 900.0).tolist() == [-250.0, 0.0, 250.0, 500.0, 750.0]


def test_contact_colors_scale_and_clip():
    c = rl.contact_colors([0.0, 1000.0, 2000.0, -5.0], 1000.0)
    assert c.dtype == np.uint8 and c.shape == (4, 3)
    assert c[0].tolist() == [40, 70, 200]          # 0 -> blue end of the scale
    assert c[1].tolist() == [220, 30, 30]          # vmax -> red end
    assert c[2].tolist() == c[1].tolist()          # above vmax: clipped to red
    assert c[3].tolist() == c[0].tolist()          # below 0: clipped to blue


@pytest.mark.parametrize("limits", [True, False])
def test_blueprint_builds(limits):
    bp = rl.blueprint(start_time_s=0.0, end_time_s=10.0, show_line_pull_limit=limits, show_torque_limit=limits,
                      contact_scale_N_per_m=2000.0, well_points_m=[[0, 0, 0], [100, 0, 50], [200, 0, 80]])
    assert isinstance(bp, rr.blueprint.Blueprint)


def test_limit_shown_only_when_it_matters():
    # line pull 1500 kN next to an expected 1880 kN load: shown; 4450 kN next to 1600 kN (> 1.5x): hidden
    assert rl._limit_relevant(1500.0, 1.88e6) and not rl._limit_relevant(4450.0, 1.6e6)
    assert not rl._limit_relevant(None, 1e6) and rl._limit_relevant(100.0, None)


def test_recorder_needs_a_sink():
    with pytest.raises(td.InputError):
        rl.CosimRecorder()


# ---------------------------------------------------------------------------------------------- recordings
def _store(path):
    return rr.chunk.RrdReader(str(path)).stream().collect()


def _column(store, entity, component, static=False):
    """(sim_time [s], values) of one component of one entity, in time order."""
    ts, vals = [], []
    for c in store.stream().to_chunks():
        if str(c.entity_path) != entity or c.is_static != static:
            continue
        rb = c.to_record_batch()
        if component not in rb.schema.names:
            continue
        vals += rb.column(component).to_pylist()
        if not static:
            ts += (np.asarray(rb.column("sim_time").cast("int64")) * 1e-9).tolist()
    order = np.argsort(ts, kind="stable") if ts else np.arange(len(vals))
    return np.asarray(ts)[order] if ts else np.array([]), [vals[i] for i in order]


def _entities(store):
    return {str(c.entity_path) for c in store.stream().to_chunks()}


class _Tap:
    """Wraps the recorder and keeps the profile solves the master hands it."""

    def __init__(self, inner):
        self.inner, self.profiles = inner, []
        self.wants_profiles = True

    def __getattr__(self, name):
        return getattr(self.inner, name)

    def profile(self, t_s, result):
        self.profiles.append((t_s, result))
        self.inner.profile(t_s, result)


@pytest.fixture(scope="module")
def short_run(fmu_dir, tmp_path_factory):
    from torquedrag.cosim.master import run_cosim

    folder = tmp_path_factory.mktemp("viz")
    p = write_paper_cosim_scenario(folder / "short.toml", """[cosim]
dt_s = 0.1
profile_interval_s = 1.0
[cosim.torque_drag]
string_dynamics = "quasi_static"   # the recorded profiles are quasi-static solves at the FMU's state
[[cosim.schedule]]
label = "rotate"
duration_s = 2.0
block_velocity_m_per_s = 0.0
rpm = 60.0
[[cosim.schedule]]
label = "pull"
duration_s = 4.0
block_velocity_m_per_s = 0.4
rpm = 60.0
""", name="viz-test", nodes=500)
    rrd = folder / "short.rrd"
    tap = _Tap(rl.CosimRecorder(rrd_path=rrd))
    res = run_cosim(td.load_scenario(p), fmu_dir=fmu_dir, observer=tap)
    return res, rrd, tap, td.load_scenario(p)


@pytest.mark.integration
def test_recording_has_the_documented_entities(short_run):
    res, rrd, _, _ = short_run
    ents = _entities(_store(rrd))
    for e in ("surface/hookload", "surface/torque", "rig/block_velocity", "rig/block_velocity_command", "rig/rpm",
              "rig/rpm_command", "string/bit_depth", "well/trajectory", "well/string", "well/bit",
              "profiles/axial_force/curve", "profiles/torque/curve", "events", "state/schedule", "state/rig",
              "rig/line_pull_limit", "rig/top_drive_torque_limit"):
        assert "/" + e in ents, e


@pytest.mark.integration
def test_scalar_series_equal_the_run(short_run):
    res, rrd, _, _ = short_run
    store = _store(rrd)
    t, hook = _column(store, "/surface/hookload", "Scalars:scalars")
    hook = np.array([h[0] for h in hook]) * 1e3            # logged in kN
    np.testing.assert_allclose(t, res.time_s, atol=1e-9)   # one row per communication point, on sim_time
    assert hook.max() == pytest.approx(res.summary["max_hookload_N"], rel=1e-12)
    np.testing.assert_allclose(hook, res["hookload_N"], rtol=1e-12)
    _, depth = _column(store, "/string/bit_depth", "Scalars:scalars")
    np.testing.assert_allclose([d[0] for d in depth], res["bit_depth_m"], rtol=1e-12)
    _, names = _column(store, "/surface/hookload", "SeriesLines:names", static=True)
    assert names == [["hookload [kN]"]]
    _, cmd = _column(store, "/rig/block_velocity_command", "Scalars:scalars")
    assert [c[0] for c in cmd][:20] == [0.0] * 20 and cmd[-1][0] == 0.4


@pytest.mark.integration
def test_well_and_profiles(short_run):
    res, rrd, tap, sc = short_run
    store = _store(rrd)
    _, strips = _column(store, "/well/trajectory", "LineStrips3D:strips", static=True)
    pts = np.asarray(strips[0][0])
    # the paper's hyperbola from the rotary table to TD at l = 8000 m north, h = 4000 m TVD (Eq. 27)
    np.testing.assert_allclose(pts[0], [0.0, 0.0, 0.0], atol=1e-6)
    np.testing.assert_allclose(pts[-1], [8000.0, 0.0, 4000.0], atol=0.01)
    # profiles every 1 s of simulated time: t = 0, 1, ..., 6 s
    t_prof, curves = _column(store, "/profiles/axial_force/curve", "LineStrips2D:strips")
    np.testing.assert_allclose(t_prof, np.arange(7.0), atol=1e-9)
    t_tq, _ = _column(store, "/profiles/torque/curve", "LineStrips2D:strips")
    np.testing.assert_allclose(t_tq, t_prof)
    # the profile curve runs from MD 0 (y = 0) to the bit (y = L / TD x box height)
    last = np.asarray(curves[-1][0])
    assert last[0, 1] == 0.0
    assert last[-1, 1] == pytest.approx(res["bit_depth_m"][-1] / sc.axis.total_md_m * rl._BOX_H, rel=1e-6)
    # the string in 3D ends at the bit: the axis position at the bit depth of that time
    t_str, strings = _column(store, "/well/string", "Points3D:positions")
    np.testing.assert_allclose(t_str, t_prof)
    np.testing.assert_allclose(strings[-1][-1], sc.axis.position_m([res["bit_depth_m"][-1]])[0], atol=0.01)
    # the visualisation solves reproduce the FMU's surface loads at the same instants
    for t_s, r in tap.profiles:
        k = int(round(t_s / 0.1))
        assert r.hookload_N == pytest.approx(res["hookload_N"][k], rel=1e-6)
        assert r.surface_torque_Nm == pytest.approx(res["surface_torque_Nm"][k], rel=1e-6, abs=1e-6)


@pytest.mark.integration
def test_events_and_states(short_run):
    res, rrd, _, _ = short_run
    store = _store(rrd)
    _, texts = _column(store, "/events", "TextLog:text")
    flat = [x for row in texts for x in row]
    assert any(x.startswith("schedule step 1/2: 'rotate'") for x in flat)
    assert any(x.startswith("schedule step 2/2: 'pull'") for x in flat)
    assert any("end of schedule" in x for x in flat)
    t, sched = _column(store, "/state/schedule", "StateChange:state")
    assert [s[0] for s in sched] == ["rotate", "pull"] and t.tolist() == pytest.approx([0.0, 2.0])


@pytest.mark.integration
def test_deadlock_recording_shows_the_stall(fmu_dir, tmp_path):
    from torquedrag.cosim.master import run_cosim

    rrd = tmp_path / "deadlock.rrd"
    res = run_cosim(td.load_scenario(COSIM / "deadlock.toml"), fmu_dir=fmu_dir,
                    observer=rl.CosimRecorder(rrd_path=rrd))
    assert res.locked_up
    store = _store(rrd)
    _, limit = _column(store, "/rig/line_pull_limit", "Scalars:scalars")
    assert {v[0] for v in limit} == {1500.0}               # [cosim.drawworks] max_line_pull_N = 1.5e6 N, in kN
    _, hook = _column(store, "/surface/hookload", "Scalars:scalars")
    # the string asks more than the drive can pull; the drawworks' overpull limiter stops the block inside its
    # band below the 1500 kN line pull (docs/rig.md): the weight indicator never reads more than the rig can pull
    assert 1350.0 < max(v[0] for v in hook) <= 1.02 * 1500.0
    t, states = _column(store, "/state/rig", "StateChange:state")
    assert "stalled" in [s[0] for s in states] and states[-1][0] == "LOCK-UP"
    assert t[-1] == pytest.approx(res.summary["lock_up_time_s"])
    _, texts = _column(store, "/events", "TextLog:text")
    assert any("LOCK-UP" in x for row in texts for x in row)


def _rows(path):
    """Every logged row of a recording, per (entity, static), sorted; the recording's own properties (its
    start time) left out: two recordings of one run compare equal."""
    out = {}
    for c in _store(path).stream().to_chunks():
        if str(c.entity_path) == "/__properties":
            continue
        t = c.to_record_batch().to_pydict()
        cols = sorted(n for n in t if "RowId" not in n)
        out.setdefault((str(c.entity_path), c.is_static), []).extend(
            repr([(n, t[n][i]) for n in cols]) for i in range(c.num_rows))
    return {k: sorted(v) for k, v in out.items()}


@pytest.mark.integration
def test_recording_process_writes_what_the_recorder_writes_in_process(short_run, fmu_dir, tmp_path):
    # the CLI records in a process of its own (viz.recorder_process): the same run recorded that way holds the
    # same rows, entity by entity, as the in-process CosimRecorder's recording of short_run
    from torquedrag.cosim.master import run_cosim
    from torquedrag.viz.recorder_process import RecorderProcess

    res, rrd, _, sc = short_run
    other = tmp_path / "process.rrd"
    rec = RecorderProcess(rrd_path=other)
    try:
        res2 = run_cosim(sc, fmu_dir=fmu_dir, observer=rec)
    finally:
        rec.close()
    np.testing.assert_array_equal(res2["hookload_N"], res["hookload_N"])   # the same run
    a, b = _rows(rrd), _rows(other)
    assert sorted(a) == sorted(b)
    assert all(a[k] == b[k] for k in a), [k for k in a if a[k] != b[k]][:5]
    assert rec._proc.returncode == 0 and [p.name for p in tmp_path.iterdir()] == ["process.rrd"]


@pytest.mark.integration
def test_recording_process_error_is_raised_in_the_host(short_run, fmu_dir, tmp_path):
    # an output folder that cannot be made (a file stands where it should be): the recording process fails at
    # the start of the run, the host raises its OutputError (one line in the CLI, exit 2), nothing is left
    from torquedrag.cosim.master import run_cosim
    from torquedrag.errors import OutputError
    from torquedrag.viz.recorder_process import RecorderProcess

    _, _, _, sc = short_run
    (tmp_path / "blocker").write_text("a file, not a folder")
    rec = RecorderProcess(rrd_path=tmp_path / "blocker" / "run.rrd")
    with pytest.raises(OutputError, match=r"^--rrd: .*blocker.*cannot create the folder"):
        try:
            run_cosim(sc, fmu_dir=fmu_dir, observer=rec)
        finally:
            rec.close()
    assert rec._proc.returncode is not None and [p.name for p in tmp_path.iterdir()] == ["blocker"]


def test_cli_records_in_this_process_when_no_second_interpreter_starts(tmp_path, monkeypatch):
    # torquedrag cosim's recorder: a process of its own, or (Popen refused: OSError) the CosimRecorder here
    import argparse
    import subprocess

    from torquedrag.cli.cosim import _recorder
    from torquedrag.viz.recorder_process import RecorderProcess

    args = argparse.Namespace(rrd=str(tmp_path / "run.rrd"), spawn=False, viewer_port=9876, debug=False)
    rec = _recorder(args)
    assert isinstance(rec, RecorderProcess)
    rec.close()   # never started: the process is ended, nothing written
    assert rec._proc.returncode is not None and list(tmp_path.iterdir()) == []
    assert rec._proc.stdin.closed and rec._proc.stdout.closed   # review18 #5: no pipe left open

    def refuse(*a, **k):
        raise OSError("no interpreter here")

    monkeypatch.setattr(subprocess, "Popen", refuse)
    rec = _recorder(args)
    assert isinstance(rec, rl.CosimRecorder)
    rec.close()
    assert list(tmp_path.iterdir()) == []


def test_frozen_app_records_in_this_process(tmp_path, monkeypatch):
    # review18 #8: in a frozen app sys.executable is the app itself, which cannot run "-c": record in process
    import argparse
    import sys

    from torquedrag.cli.cosim import _recorder

    monkeypatch.setattr(sys, "frozen", True, raising=False)
    rec = _recorder(argparse.Namespace(rrd=str(tmp_path / "run.rrd"), spawn=False, viewer_port=9876, debug=False))
    assert isinstance(rec, rl.CosimRecorder)
    rec.close()
    assert list(tmp_path.iterdir()) == []


def test_recording_process_pipes_above_fd_1024(tmp_path):
    # review18 #6: select() refuses fds >= 1024 (ValueError); the host polls its pipes with poll(). In a process
    # of its own, with 1100 fds taken first so that the pipes get numbers above 1024
    import subprocess
    import sys

    code = f"""
import os, resource, sys
soft, hard = resource.getrlimit(resource.RLIMIT_NOFILE)
want = 4096 if hard == resource.RLIM_INFINITY else min(hard, 4096)
if want < 1200:
    sys.exit(77)
resource.setrlimit(resource.RLIMIT_NOFILE, (want, hard))
held = [os.dup(0) for _ in range(1100)]
from torquedrag.viz.recorder_process import RecorderProcess
rec = RecorderProcess(rrd_path={str(tmp_path / "run.rrd")!r})
assert rec._in > 1024 and rec._out > 1024, (rec._in, rec._out)
rec._check()
rec.close()
print("ok")
"""
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    if r.returncode == 77:
        pytest.skip("the fd limit cannot be raised above 1200 here")
    assert r.returncode == 0 and r.stdout.strip() == "ok", r.stderr


def test_stalled_recording_process_after_an_interrupted_run_ends_as_interrupted(tmp_path):
    # review18 #2: the run stopped for SIGTERM (the step loop took the signal), then the recording process does
    # not answer "finish" (stopped): the host waits INTERRUPTED_TIMEOUT_S at most, kills it and reports the
    # interrupt (exit 143 in the CLI), never renaming the stream
    import os
    import signal
    import time
    from types import SimpleNamespace

    from torquedrag.interrupt import Interrupted
    from torquedrag.viz import recorder_process as rp

    rrd = tmp_path / "run.rrd"
    rec = rp.RecorderProcess(rrd_path=rrd)
    try:
        rec._started = True
        os.kill(rec._proc.pid, signal.SIGSTOP)
        t0 = time.monotonic()
        with pytest.raises(Interrupted) as e:
            rec.finish(SimpleNamespace(summary={"status": "interrupted", "signal": "SIGTERM"}, time_s=[0.0]))
        assert e.value.exit_code == 143
        assert time.monotonic() - t0 < rp.INTERRUPTED_TIMEOUT_S + 30.0
        assert rec._proc.returncode is not None   # killed
    finally:
        if rec._proc.poll() is None:
            rec._proc.kill()
            rec._proc.wait(10)
    assert not rrd.exists()


@pytest.mark.parametrize("kind", ["input", "interrupt"])
def test_a_dead_recording_process_does_not_replace_the_error_in_flight(tmp_path, monkeypatch, kind):
    # review18 #7: the run fails (here: the scenario file is missing, or a SIGTERM while it loads) while the
    # recording process is dead; closing the recording fails too (OutputError), but the command reports the
    # first error (exit 2 for the input, 143 for the interrupt), not the recording's
    import argparse
    import signal

    from torquedrag.cli import cosim as cli_cosim
    from torquedrag.errors import InputError
    from torquedrag.interrupt import Interrupted
    from torquedrag.viz.recorder_process import RecorderProcess

    rec = RecorderProcess(rrd_path=tmp_path / "run.rrd")
    rec._started = True   # as if the run had started: close() must talk to it
    rec._proc.kill()
    rec._proc.wait(10)
    monkeypatch.setattr(cli_cosim, "_recorder", lambda args: rec)
    if kind == "interrupt":
        import torquedrag

        def interrupted(*a, **k):
            raise Interrupted(signal.SIGTERM)

        monkeypatch.setattr(torquedrag, "load_scenario", interrupted)
    args = argparse.Namespace(scenario=str(tmp_path / "missing.toml"), rrd=str(tmp_path / "run.rrd"), spawn=False,
                              viewer_port=9876, json=False, fmu_dir=None, no_progress=True, debug=False)
    with pytest.raises(InputError if kind == "input" else Interrupted) as e:
        cli_cosim.run(args)
    assert "recording process" not in str(e.value)
    assert rec._proc.stdout.closed
