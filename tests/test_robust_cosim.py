"""Issue 22 on the co-simulation (built FMUs): SIGINT/SIGTERM stop at the next step with a finalised,
readable .rrd and status "interrupted"; kill -9 leaves only the marked run.incomplete.rrd; read-only and
full output folders give one line and exit 2. Issue 23.5: the named steps of run_cosim run alone.
"""
from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from conftest import ROOT, write_paper_cosim_scenario
from test_robust import ENV, leftovers, one_error_line, read_only_dir, tiny_fs  # noqa: F401 (fixtures)

pytestmark = pytest.mark.integration
COSIM = ROOT / "scenarios" / "cosim"


def _start(*args):
    return subprocess.Popen([sys.executable, "-m", "torquedrag.cli", "cosim", *map(str, args)], cwd=ROOT, env=ENV,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _wait_for_stream(p, stream: Path, timeout_s: float = 120.0, min_bytes: int = 200_000) -> None:
    """Until the growing recording holds some steps (the step loop runs)."""
    t_end = time.monotonic() + timeout_s
    while time.monotonic() < t_end:
        assert p.poll() is None, p.communicate()
        if stream.exists() and stream.stat().st_size > min_bytes:
            return
        time.sleep(0.1)
    p.kill()
    pytest.fail("the co-simulation did not start streaming")


def _hookload_rows(rrd: Path) -> int:
    rr = pytest.importorskip("rerun")
    store = rr.chunk.RrdReader(str(rrd)).stream().collect()
    return sum(c.to_record_batch().num_rows for c in store.stream().to_chunks()
               if str(c.entity_path) == "/surface/hookload" and not c.is_static)


@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_signal_stops_cosim_at_the_next_step_with_a_readable_rrd(fmu_dir, tmp_path, sig, code):
    rrd = tmp_path / "run.rrd"
    p = _start(COSIM / "trip_out.toml", "--fmu-dir", fmu_dir, "--rrd", rrd, "--json")
    _wait_for_stream(p, tmp_path / "run.incomplete.rrd")
    p.send_signal(sig)
    out, err = p.communicate(timeout=120)
    assert p.returncode == code, err
    assert "Traceback" not in err and "KeyboardInterrupt" not in err
    assert "failed" not in err and "TopDrive" not in err and "Drawworks" not in err   # no blame on an FMU
    s = json.loads(out.strip().splitlines()[-1])
    assert s["status"] == "interrupted" and s["signal"] == sig.name and not s["locked_up"]
    t = s["final_time_s"]
    assert 0.0 < t < 95.0   # stopped before the end of the 95 s schedule
    assert f"torquedrag: interrupted at t = {t:.2f} s ({sig.name})" in err
    # finalised: renamed into place, reads back, one hookload row per communication point
    assert rrd.exists() and leftovers(tmp_path) == []
    assert _hookload_rows(rrd) == s["steps"] + 1


def _children(pid: int) -> list[int]:
    """Processes whose parent is ``pid`` (Linux /proc)."""
    out = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            with contextlib.suppress(OSError, IndexError, ValueError):
                stat = (d / "stat").read_text()
                if int(stat[stat.rindex(")") + 2:].split()[1]) == pid:
                    out.append(int(d.name))
    return out


def _recording_process(p, timeout_s: float = 30.0) -> int:
    """The pid of the recording process of the command ``p`` (torquedrag.viz.recorder_process)."""
    t_end = time.monotonic() + timeout_s
    while time.monotonic() < t_end:
        for c in _children(p.pid):
            with contextlib.suppress(OSError):
                if b"child_main" in Path(f"/proc/{c}/cmdline").read_bytes():
                    return c
        time.sleep(0.05)
    pytest.fail("no recording process")


def _alive(pid: int) -> bool:
    """Running (not gone, not a zombie waiting for its parent)."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat[stat.rindex(")") + 2] != "Z"


def _wait_gone(pid: int, timeout_s: float) -> bool:
    t_end = time.monotonic() + timeout_s
    while time.monotonic() < t_end:
        if not _alive(pid):
            return True
        time.sleep(0.05)
    return False


@contextlib.contextmanager
def _reaped(*pids):
    """Kill what is still running of ``pids`` when the test ends (a failed test leaves no process behind)."""
    try:
        yield
    finally:
        for pid in pids:
            if _alive(pid):
                with contextlib.suppress(OSError):
                    os.kill(pid, signal.SIGKILL)


needs_proc = pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="finds the recording process in /proc")


@needs_proc
def test_kill_9_leaves_only_the_marked_incomplete_stream(fmu_dir, tmp_path):
    # the command killed -9: its recording process (review18 #1) exits within a few seconds (it watches its
    # parent), holds none of the command's pipes, and never renames the stream into place
    rrd = tmp_path / "run.rrd"
    rrd.write_bytes(b"previous recording")
    p = _start(COSIM / "trip_out.toml", "--fmu-dir", fmu_dir, "--rrd", rrd)
    stream = tmp_path / "run.incomplete.rrd"
    child = _recording_process(p)
    with _reaped(child):
        _wait_for_stream(p, stream)
        p.kill()
        p.communicate(timeout=30)     # returns: the recording process does not hold the command's stdout/stderr
        assert _wait_gone(child, 15.0), "the recording process outlived the command"
    assert rrd.read_bytes() == b"previous recording"   # the old file is untouched
    assert stream.stat().st_size > 200_000              # the part is kept, marked incomplete by its name
    assert leftovers(tmp_path) == ["run.incomplete.rrd"]


@needs_proc
def test_host_killed_while_the_viewer_does_not_read_leaves_no_recording_process(fmu_dir, tmp_path):
    # review18 #1: a viewer port that accepts connections and never reads (a frozen viewer): the recording
    # process sits in rerun's flush (up to 120 s); the command killed -9 must still end it within a few
    # seconds, return its pipes at once (a $(...) or capture_output caller would wait) and leave run.rrd alone
    import socket

    lsn = socket.socket()
    lsn.bind(("127.0.0.1", 0))
    lsn.listen(64)
    port = lsn.getsockname()[1]
    rrd = tmp_path / "run.rrd"
    try:
        p = _start(COSIM / "trip_out.toml", "--fmu-dir", fmu_dir, "--rrd", rrd, "--spawn", "--viewer-port", port)
        child = _recording_process(p)
        with _reaped(child):
            _wait_for_stream(p, tmp_path / "run.incomplete.rrd", min_bytes=10_000)
            time.sleep(1.0)
            p.kill()
            p.communicate(timeout=30)
            assert _wait_gone(child, 15.0), "the recording process outlived the command"
    finally:
        lsn.close()
    assert leftovers(tmp_path) == ["run.incomplete.rrd"] and not rrd.exists()


@needs_proc
def test_recording_process_killed_is_one_line_exit_2(fmu_dir, tmp_path):
    # review18 #4: the recording process killed -9 mid-run: the command says so in one line, names the stream
    # it leaves, exits 2 and does not hang
    rrd = tmp_path / "run.rrd"
    p = _start(COSIM / "trip_out.toml", "--fmu-dir", fmu_dir, "--rrd", rrd)
    child = _recording_process(p)
    with _reaped(child):
        _wait_for_stream(p, tmp_path / "run.incomplete.rrd")
        os.kill(child, signal.SIGKILL)
        out, err = p.communicate(timeout=60)
    assert p.returncode == 2, err
    line = one_error_line(err)
    assert line.startswith(f"torquedrag: error: --rrd: {rrd}: the recording process stopped"), line
    assert "run.incomplete.rrd is left" in line
    assert not rrd.exists()


@needs_proc
def test_stalled_recording_process_does_not_hold_up_sigterm(fmu_dir, tmp_path):
    # review18 #2: the recording process stopped (SIGSTOP: it reads nothing, answers nothing), then SIGTERM to
    # the command: exit 143 without a second signal, the stream is not renamed into place, the process killed
    rrd = tmp_path / "run.rrd"
    p = _start(COSIM / "trip_out.toml", "--fmu-dir", fmu_dir, "--rrd", rrd)
    child = _recording_process(p)
    with _reaped(child):
        _wait_for_stream(p, tmp_path / "run.incomplete.rrd")
        os.kill(child, signal.SIGSTOP)
        time.sleep(0.5)
        p.send_signal(signal.SIGTERM)
        try:
            out, err = p.communicate(timeout=60)
        except subprocess.TimeoutExpired:
            p.kill()
            pytest.fail("the command did not stop on SIGTERM while its recording process was stalled")
        assert _wait_gone(child, 15.0)
    assert p.returncode == 143, err
    assert "Traceback" not in err and "torquedrag: interrupted (SIGTERM)" in err
    assert not rrd.exists() and leftovers(tmp_path) == ["run.incomplete.rrd"]


def test_files_in_the_working_directory_do_not_shadow_the_recording_process(fmu_dir, tmp_path):
    # review18 #3: a rerun.py, select.py or torquedrag/ in the working directory is not what the recording
    # process imports (python -P); the command itself is started with -P too, so only the child is tested
    for name in ("rerun.py", "select.py", "numpy.py"):
        (tmp_path / name).write_text("raise SystemExit(5)\n")
    (tmp_path / "torquedrag").mkdir()
    (tmp_path / "torquedrag" / "__init__.py").write_text("raise SystemExit(5)\n")
    rrd = tmp_path / "out" / "run.rrd"
    rrd.parent.mkdir()
    r = subprocess.run([sys.executable, "-P", "-m", "torquedrag.cli", "cosim", str(COSIM / "trip_out.toml"),
                        "--fmu-dir", str(fmu_dir), "--rrd", str(rrd)], cwd=tmp_path, env=ENV,
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert rrd.exists() and [q.name for q in rrd.parent.iterdir()] == ["run.rrd"]


def test_read_only_rrd_folder_fails_before_the_fmus_load(fmu_dir, read_only_dir):
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, "-m", "torquedrag.cli", "cosim", str(COSIM / "trip_out.toml"), "--fmu-dir",
                        str(fmu_dir), "--rrd", str(read_only_dir / "run.rrd")], cwd=ROOT, env=ENV,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2
    line = one_error_line(r.stderr)
    assert line.startswith(f"torquedrag: error: --rrd: {read_only_dir}") and "not writable" in line
    assert r.stdout == "" and list(read_only_dir.iterdir()) == []


def test_full_disk_rrd_is_one_line_exit_2_and_no_file(fmu_dir, tiny_fs):
    # a real full file system (64 KiB tmpfs): rerun encodes into a pipe that torquedrag drains into the file
    # (torquedrag.viz.rrd_file), so the write error is caught, said in one line, and nothing can hang (rerun
    # 0.41's own file sink could wait forever in flush on a full disk: the timeout fails the test instead)
    if tiny_fs is None:
        pytest.skip("cannot mount a small tmpfs here (test_robust covers the simulated ENOSPC)")
    rrd = tiny_fs / "run.rrd"
    for old in (None, b"previous recording"):
        if old is not None:
            rrd.write_bytes(old)
        r = subprocess.run([sys.executable, "-m", "torquedrag.cli", "cosim", str(COSIM / "trip_out.toml"),
                            "--fmu-dir", str(fmu_dir), "--rrd", str(rrd), "--json"], cwd=ROOT, env=ENV,
                           capture_output=True, text=True, timeout=240)
        assert r.returncode == 2, r.stderr
        line = one_error_line(r.stderr)
        kept = "no file was written" if old is None else "the previous file is kept"
        assert line == f"torquedrag: error: --rrd: {rrd}: cannot write it (no space left on device); {kept}", line
        assert r.stdout == ""
        if old is None:
            assert list(tiny_fs.iterdir()) == []
        else:
            assert [q.name for q in tiny_fs.iterdir()] == ["run.rrd"] and rrd.read_bytes() == old


def test_run_cosim_steps_alone(fmu_dir, tmp_path):
    # issue 23.5: load_and_connect, initialise, step_loop, finish are usable one by one
    import shutil
    import tempfile

    import torquedrag as td
    from torquedrag import interrupt
    from torquedrag.cosim import master as m
    from torquedrag.cosim.schedule import load_cosim

    p = write_paper_cosim_scenario(tmp_path / "c.toml", "[cosim]\ndt_s = 0.1\n[[cosim.schedule]]\nduration_s = 1.0\n"
                                                        "block_velocity_m_per_s = 0.2\nrpm = 30.0\n")
    sc = td.load_scenario(p)
    spec = load_cosim(sc)
    paths = m.find_fmus(fmu_dir)
    unzip = Path(tempfile.mkdtemp())
    w = m.load_and_connect(sc, spec, paths, unzip)
    try:
        assert set(w.fmus) == {m.TORQUE_DRAG, m.DRAWWORKS, m.TOP_DRIVE}
        assert all(f.slave is None for f in w.fmus.values())   # connected by name, nothing instantiated yet
        assert {n for n, _, _ in w.series} >= {"hookload_N", "surface_torque_Nm", "rpm"}
        run = m._Run(sc, spec, paths, m.CosimObserver(), 0.0, spec.n_steps * spec.dt_s, m._Progress(False, 0.0, 1.0))
        params, profiles, info = m.initialise(run, w)
        assert profiles is None and info.series_names == run.names
        assert params[m.TORQUE_DRAG]["friction_factor"] == pytest.approx(0.2)
        status, reason, lock = m.step_loop(run, w, profiles)
        assert (status, lock) == ("completed", None) and len(run.rows_t) == spec.n_steps + 1
        res = m.finish(run, status, reason, lock)
        assert res.summary["steps"] == spec.n_steps and res.events[-1][2].startswith("stop: end of schedule")
        # a pending SIGINT stops the loop at the first communication point, as "interrupted"
        w.free()
        w = m.load_and_connect(sc, spec, paths, unzip / "again")
        run = m._Run(sc, spec, paths, m.CosimObserver(), 0.0, 1.0, m._Progress(False, 0.0, 1.0))
        m.initialise(run, w)
        with interrupt.deferred():
            signal.raise_signal(signal.SIGINT)
            status, reason, _ = m.step_loop(run, w, None)
        assert status == "interrupted" and reason == "interrupted at t = 0.00 s (SIGINT)" and len(run.rows_t) == 1
        assert m.finish(run, status, reason, None).interrupted
    finally:
        w.free()
        shutil.rmtree(unzip, ignore_errors=True)


def test_fmu_parameter_outside_its_declared_range_is_input_not_fmu_failure(fmu_dir, tmp_path):
    # was exit 3 "TorqueDrag failed in setReal": the modelDescription's min/max are checked before instantiation
    for extra, expected in (("friction_factor = 1e300", "friction_factor = 1e+300: expected 0 <= value <= 2 "
                                                        "(the TorqueDrag FMU's range)"),
                            ("elements = 100000", "elements = 100000: expected 4 <= value <= 2000")):
        p = write_paper_cosim_scenario(tmp_path / "c.toml", f"[cosim]\ndt_s = 0.1\n[cosim.torque_drag]\n{extra}\n"
                                       "[[cosim.schedule]]\nduration_s = 0.5\nblock_velocity_m_per_s = 0.0\nrpm = 10.0\n")
        r = subprocess.run([sys.executable, "-m", "torquedrag.cli", "cosim", str(p), "--fmu-dir", str(fmu_dir)],
                           cwd=ROOT, env=ENV, capture_output=True, text=True, timeout=300)
        assert r.returncode == 2 and expected in one_error_line(r.stderr), r.stderr


def _free_port() -> int:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def receiver(tmp_path):
    """(port, file, process) of a headless rerun receiver (`rerun --save`: stores what a viewer would be
    sent), in its own process group, ended with its children afterwards."""
    import os

    exe = Path(sys.executable).parent / "rerun"
    if not exe.is_file():
        pytest.skip("no rerun executable")
    port, live = _free_port(), tmp_path / "live.rrd"
    srv = subprocess.Popen([str(exe), "--bind", "127.0.0.1", "--port", str(port), "--save", str(live)],
                           stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                           start_new_session=True)   # its own group: the wrapper and the viewer binary it starts
    try:
        from torquedrag.viz.rerun_log import _port_open

        t_end = time.monotonic() + 30
        while not _port_open(port):
            if time.monotonic() > t_end or srv.poll() is not None:
                pytest.skip("the headless rerun receiver did not start")
            time.sleep(0.2)
        yield port, live, srv
    finally:
        for sig in (signal.SIGINT, signal.SIGKILL):   # the whole group: no receiver left behind
            try:
                os.killpg(srv.pid, sig)
                srv.wait(20)
                break
            except ProcessLookupError:
                break
            except subprocess.TimeoutExpired:
                continue
        with contextlib.suppress(ProcessLookupError):
            os.killpg(srv.pid, signal.SIGKILL)   # a child that outlived the wrapper
        srv.wait(10)


def test_live_viewer_and_rrd_file_both_get_the_whole_run(fmu_dir, tmp_path, receiver):
    # --spawn next to --rrd: rerun sends to the viewer over gRPC while torquedrag writes the file from the pipe.
    port, live, _ = receiver
    rrd = tmp_path / "run.rrd"
    r = subprocess.run([sys.executable, "-m", "torquedrag.cli", "cosim", str(COSIM / "trip_out.toml"), "--fmu-dir",
                        str(fmu_dir), "--rrd", str(rrd), "--spawn", "--viewer-port", str(port), "--json"],
                       cwd=ROOT, env=ENV, capture_output=True, text=True, timeout=240)
    assert r.returncode == 0, r.stderr
    s = json.loads(r.stdout.strip().splitlines()[-1])
    assert _hookload_rows(rrd) == s["steps"] + 1
    t_end = time.monotonic() + 30   # the receiver writes what it got as it gets it
    while time.monotonic() < t_end:
        try:
            if _hookload_rows(live) == s["steps"] + 1:
                break
        except Exception:   # still being written
            pass
        time.sleep(0.5)
    assert _hookload_rows(live) == s["steps"] + 1


def test_two_cosims_in_one_process_after_the_first_copy_is_removed(fmu_dir, tmp_path):
    # run_cosim unzips the FMUs into a temporary folder and removes it at the end; the FMU's code stays loaded
    # in the process (fmi2_bridge, one load per build). A second run that needs a module the first did not
    # import (the quasi-static string) imports it from its own copy: it failed with ModuleNotFoundError
    code = f"""
import sys
import torquedrag as td
from conftest import write_paper_cosim_scenario
from torquedrag.cosim.master import run_cosim
from pathlib import Path
tmp = Path({str(tmp_path)!r})
base = "[cosim]\\ndt_s = 0.1\\n[[cosim.schedule]]\\nduration_s = 1.0\\nblock_velocity_m_per_s = 0.2\\nrpm = 30.0\\n"
a = write_paper_cosim_scenario(tmp / "a.toml", base)
b = write_paper_cosim_scenario(tmp / "b.toml", base.replace("[[cosim", '[cosim.torque_drag]\\nstring_dynamics = '
                                                                     '"quasi_static"\\n[[cosim', 1))
for p in (a, b):
    r = run_cosim(td.load_scenario(p), fmu_dir={str(fmu_dir)!r})
    print(r.summary["status"], flush=True)
"""
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT / "tests", env=ENV, capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, r.stderr[-3000:]
    assert r.stdout.split() == ["completed", "completed"]
    assert "differs from the copy packed" not in r.stderr   # the moved copy's digest is the packed one's


def test_a_viewer_that_goes_away_does_not_cost_the_rrd_file(fmu_dir, tmp_path, receiver):
    # --spawn next to --rrd, the viewer (a headless `rerun --save` receiver) killed while the run goes on:
    # the file's own pipe has no error, so the run ends normally and the .rrd holds the whole run (it was
    # removed as "cannot write --rrd" before, found in review)
    import os

    port, live, srv = receiver
    rrd = tmp_path / "run.rrd"
    run = subprocess.Popen([sys.executable, "-m", "torquedrag.cli", "cosim", str(COSIM / "trip_out.toml"),
                            "--fmu-dir", str(fmu_dir), "--rrd", str(rrd), "--spawn", "--viewer-port", str(port),
                            "--json"], cwd=ROOT, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    size0 = live.stat().st_size if live.exists() else 0
    t_end = time.monotonic() + 60
    while time.monotonic() < t_end and run.poll() is None:
        if live.exists() and live.stat().st_size > size0 + 10_000:
            break   # the viewer is being sent the run: the connection is up
        time.sleep(0.05)
    assert run.poll() is None, "the run ended before the viewer got anything"
    os.killpg(srv.pid, signal.SIGKILL)
    out, err = run.communicate(timeout=240)
    assert run.returncode == 0, err
    s = json.loads(out.strip().splitlines()[-1])
    assert _hookload_rows(rrd) == s["steps"] + 1
    assert "Traceback" not in err
