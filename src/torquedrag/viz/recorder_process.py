"""The CLI's co-simulation recording in a process of its own (``torquedrag cosim --rrd/--spawn``).

:class:`RecorderProcess` is an observer of :func:`torquedrag.cosim.master.run_cosim` with the interface of
:class:`~torquedrag.viz.rerun_log.CosimRecorder`; it starts a second Python process at once, which imports
rerun and runs a ``CosimRecorder`` there, and hands it every observer call as plain data (floats, strings,
numpy arrays: pickled frames on a pipe). Why: importing rerun and setting up the recording took ~0.4 s of
the demo's start-up in the host process, where Python runs one thread at a time; in a process of its own
it runs on the other core while the host imports the solver and loads the FMUs, and rerun's logging during
the run leaves the host's steps too. The recording is the one ``CosimRecorder`` writes in process (same
code, same values). This module does not import rerun.

Errors come back the way they would in process: the recording process sends an OutputError (full disk:
one line, the partial file removed) or InputError (no viewer), raised here at the next call. SIGINT/SIGTERM
are the host's (the recording process ignores them and finishes the recording when the host says so).

Neither side waits for the other without a deadline. The host writes and reads its pipes non-blocking
with poll(): a recording process that takes no data for :data:`SEND_TIMEOUT_S`, or does not answer
"finish"/"close" within :data:`REPLY_TIMEOUT_S`, is killed (OutputError, exit 2), and a SIGINT/SIGTERM
that arrives while the host waits kills it too (Interrupted, exit 130/143); either way the stream stays
``FILE.incomplete.rrd``. Only the host renames the finished stream to ``FILE`` (after the recording
process said it is complete), so a stream is never renamed once the host is gone. The recording process
watches its parent: once the host is gone it skips what is still in the pipe, closes the stream (its
footer) if it can within :data:`ORPHAN_GRACE_S` and exits. Its stderr is a pipe the host copies to its
own, so it never holds the command's stdout/stderr open. It starts with ``python -P`` (no working
directory on sys.path: a ``rerun.py`` there is not imported).
"""
from __future__ import annotations

import math
import os
import pickle
import select
import struct
import subprocess
import sys
import threading
import time
from pathlib import Path
from types import SimpleNamespace

from .. import interrupt
from ..errors import InputError, OutputError

#: profile arrays the recording draws (torquedrag.solver.result.Profiles attributes)
PROFILE_FIELDS = ("md_m", "axial_force_N", "torque_Nm", "contact_force_N_per_m", "position_m")
_HEAD = struct.Struct("<Q")
#: longest wait for the recording process to take data, with none taken meanwhile [s]
SEND_TIMEOUT_S = 120.0
#: longest wait for its reply to "finish"/"close" (its own flushes wait up to rerun_log.FLUSH_TIMEOUT_S) [s]
REPLY_TIMEOUT_S = 150.0
#: the same waits once the run was interrupted (SIGINT/SIGTERM): then the signal is what the command reports [s]
INTERRUPTED_TIMEOUT_S = 10.0
#: longest wait for it to exit once its pipes are closed, then it is killed [s]
END_TIMEOUT_S = 5.0
#: once the host is gone, the time the recording process has to close the stream before it exits [s]
ORPHAN_GRACE_S = 2.0


#: pipe buffer asked for (Linux F_SETPIPE_SZ): a few seconds of the run (a profile is ~60 kB) while the
#: recording process is still importing rerun, so that the host's steps do not wait for it
PIPE_BYTES = 1 << 20


def _grow_pipe(f) -> None:
    try:
        import fcntl

        fcntl.fcntl(f.fileno(), getattr(fcntl, "F_SETPIPE_SZ", 1031), PIPE_BYTES)
    except (ImportError, OSError):   # not Linux, or above /proc/sys/fs/pipe-max-size: the default buffer
        pass


def _send(f, msg) -> None:
    data = pickle.dumps(msg, protocol=pickle.HIGHEST_PROTOCOL)
    f.write(_HEAD.pack(len(data)) + data)
    f.flush()


def _recv(f):
    """The next frame, or None at the end of the stream."""
    head = f.read(_HEAD.size)
    if len(head) < _HEAD.size:
        return None
    n = _HEAD.unpack(head)[0]
    data = f.read(n)
    if len(data) < n:
        return None
    return pickle.loads(data)


def _error_message(e: BaseException) -> tuple:
    if isinstance(e, OutputError):
        return ("error", "OutputError", (e.what, e.path, e.problem))
    if isinstance(e, InputError):
        value = e.value if isinstance(e.value, (str, int, float, bool, type(None))) else str(e.value)
        return ("error", "InputError", (e.where, e.field, value, e.expected))
    return ("error", "bug", (f"{type(e).__name__}: {e}",))


def _raise_error(kind: str, args: tuple):
    if kind == "OutputError":
        raise OutputError(*args)
    if kind == "InputError":
        raise InputError(*args)
    raise RuntimeError(f"the recording process failed: {args[0]}")


def info_message(info) -> dict:
    """The parts of a :class:`~torquedrag.cosim.master.CosimInfo` the recording uses, as plain data."""
    from .recording_data import well_geometry

    return {"parameters": {k: dict(v) for k, v in info.parameters.items()},
            "envelope": dict(info.envelope) if info.envelope is not None else None,
            "series_names": tuple(info.series_names), "start_time_s": float(info.start_time_s),
            "end_time_s": float(info.end_time_s), "schedule_labels": [s.label for s in info.spec.schedule],
            "dt_s": float(info.spec.dt_s), "scenario_name": info.scenario.name,
            "well": well_geometry(info.scenario.axis)}


def _info_from_message(m: dict):
    """The recording's view of the info (attribute names as CosimInfo's)."""
    well = m["well"]
    return SimpleNamespace(
        parameters=m["parameters"], envelope=m["envelope"], series_names=m["series_names"],
        start_time_s=m["start_time_s"], end_time_s=m["end_time_s"], well=well,
        spec=SimpleNamespace(schedule=[SimpleNamespace(label=lb) for lb in m["schedule_labels"]], dt_s=m["dt_s"]),
        scenario=SimpleNamespace(name=m["scenario_name"], axis=SimpleNamespace(total_md_m=well["total_md_m"])))


class RecorderProcess:
    """Observer that records in a separate process (see the module docstring); arguments as CosimRecorder's.

    Observer calls are sent in order; the steps are sent ``flush_every`` at a time (the recorder's own
    batch), every other call at once. Every wait on the recording process has a deadline
    (:data:`SEND_TIMEOUT_S`, :data:`REPLY_TIMEOUT_S`) and ends early on a SIGINT/SIGTERM
    (:func:`torquedrag.interrupt.requested`): the recording process is then killed and the stream left
    as ``FILE.incomplete.rrd``.
    """

    wants_profiles = True

    def __init__(self, *, rrd_path: str | os.PathLike | None = None, spawn: bool = False, viewer_port: int = 9876,
                 flush_every: int = 50, one_line_warnings: bool = True):
        if rrd_path is None and not spawn:
            raise InputError("CosimRecorder", "rrd_path", None, "give an .rrd path and/or spawn=True")
        self.rrd_path = Path(rrd_path) if rrd_path is not None else None
        self.flush_every = max(1, int(flush_every))
        self._steps: list = []
        self._closed = False
        self._started = False
        self._committed = False
        self._signal: int | None = None   # the run stopped for this signal: short waits, then Interrupted
        root = str(Path(__file__).resolve().parents[2])   # the folder holding this torquedrag package
        env = dict(os.environ)
        env["PYTHONPATH"] = os.pathsep.join([root] + ([env["PYTHONPATH"]] if env.get("PYTHONPATH") else []))
        self._proc = subprocess.Popen(
            # -P: the working directory is not put first on sys.path (a rerun.py or numpy.py there would be
            # imported instead of the real one)
            [sys.executable, "-P", "-c",
             f"from torquedrag.viz.recorder_process import child_main; child_main({os.getpid()})"],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env, bufsize=0,
            # its own process group: a Ctrl-C at the terminal reaches the command only (also while this process
            # starts, before it ignores the signals), which then finishes the recording
            **({"process_group": 0} if os.name == "posix" else {}))
        self._in = self._proc.stdin.fileno()
        self._out = self._proc.stdout.fileno()
        os.set_blocking(self._in, False)
        os.set_blocking(self._out, False)
        _grow_pipe(self._proc.stdin)
        # its warnings go to our stderr through a pipe of ours: the recording process never holds the
        # command's stderr/stdout (a caller reading them to their end would wait for it)
        self._relay = threading.Thread(target=_relay, args=(self._proc.stderr,), daemon=True,
                                       name="torquedrag-recorder-stderr")
        self._relay.start()
        self._send(("init", {"rrd_path": None if rrd_path is None else str(rrd_path), "spawn": bool(spawn),
                             "viewer_port": int(viewer_port), "flush_every": self.flush_every,
                             "one_line_warnings": bool(one_line_warnings)}))

    # ----------------------------------------------------------------- observer interface
    def start(self, info) -> None:
        self._started = True
        self._send(("start", info_message(info)))

    def step(self, t_s: float, values) -> None:
        self._steps.append((float(t_s), dict(values)))
        if len(self._steps) >= self.flush_every:
            self._send_steps()

    def profile(self, t_s: float, result) -> None:
        import numpy as np

        p = result.profiles
        arrays = None if p is None else {k: np.asarray(getattr(p, k)) for k in PROFILE_FIELDS}
        self._send(("profile", float(t_s), arrays))

    def event(self, t_s: float, level: str, text: str) -> None:
        self._send(("event", float(t_s), str(level), str(text)))

    def finish(self, result) -> None:
        """The run is over: the recording process ends the stream and checks it reads back; then this
        process renames it into place (a stream is renamed only by the host that finished it)."""
        import numpy as np

        s = result.summary
        if s.get("status") == "interrupted" and s.get("signal"):
            import signal

            self._signal = int(signal.Signals[s["signal"]])
        self._send(("finish", dict(s), np.asarray(result.time_s, dtype=float)))
        if self._closed:
            return
        self._wait_reply()
        if self.rrd_path is not None and not self._committed:
            from ..fileio import commit, incomplete_path

            self._committed = True
            tmp = incomplete_path(self.rrd_path)
            try:
                commit(tmp, self.rrd_path)
            except OSError as e:
                tmp.unlink(missing_ok=True)
                kept = "the previous file is kept" if self.rrd_path.exists() else "no file was written"
                raise OutputError("--rrd", self.rrd_path, f"cannot write it ({e.strerror or e}); {kept}") from None

    def close(self, complete: bool = False, *, timeout_s: float | None = None) -> None:
        """Finish the recording process: it closes the recording (left ``FILE.incomplete.rrd`` unless
        :meth:`finish` completed it) and exits. ``timeout_s``: longest wait for it (default
        :data:`REPLY_TIMEOUT_S`), then it is killed."""
        if self._closed:
            return
        if not self._started:   # nothing was recorded (the run failed before its start): no file to close
            self._kill()
            return
        try:
            self._send(("close",))
            if not self._closed:
                self._wait_reply(timeout_s)
        finally:
            self._end()

    def abandon(self) -> None:
        """Kill the recording process at once (the stream stays ``FILE.incomplete.rrd``); never raises."""
        self._kill()

    # ----------------------------------------------------------------- internals
    def _send_steps(self) -> None:
        if self._steps:
            steps, self._steps = self._steps, []
            self._send(("steps", steps), batch=False)

    def _send(self, msg, batch: bool = True) -> None:
        if self._closed:
            return
        if batch:
            self._send_steps()
        self._check()
        data = pickle.dumps(msg, protocol=pickle.HIGHEST_PROTOCOL)
        view = memoryview(_HEAD.pack(len(data)) + data)
        deadline = time.monotonic() + self._timeout(SEND_TIMEOUT_S)
        try:
            while view:
                try:
                    n = os.write(self._in, view)
                except BlockingIOError:
                    self._wait_fd(self._in, select.POLLOUT, deadline, "take the run's data")
                    continue
                view = view[n:]
                deadline = time.monotonic() + self._timeout(SEND_TIMEOUT_S)   # it reads: the deadline is for no progress
        except OSError:   # BrokenPipeError: it stopped, its last word says why
            self._wait_reply(5.0)

    def _check(self) -> None:
        """Raise the error the recording process sent, if it sent one (does not wait)."""
        if self._poll(self._out, select.POLLIN, 0):
            self._wait_reply()

    @staticmethod
    def _poll(fd: int, events: int, timeout_ms: int) -> bool:
        p = select.poll()   # poll, not select: no limit on the fd number
        p.register(fd, events)
        return bool(p.poll(timeout_ms))

    def _wait_fd(self, fd: int, events: int, deadline: float, doing: str) -> None:
        """Until ``fd`` is ready; the deadline passed or a SIGINT/SIGTERM (the deferred flag, or the
        handler's Interrupted): the recording process is killed, the stream left incomplete."""
        try:
            while not self._poll(fd, events, 100):
                signum = interrupt.requested()
                if signum is not None:
                    interrupt.acknowledge()
                    self._kill()
                    raise interrupt.Interrupted(signum, f"the recording process was stopped{self._left()}")
                if time.monotonic() > deadline:
                    self._kill()
                    if self._signal is not None:   # the run was interrupted: that is what the command says
                        raise interrupt.Interrupted(self._signal, f"the recording process did not {doing} in "
                                                                  f"time and was stopped{self._left()}")
                    raise self._error(f"the recording process did not {doing} in time and was stopped"
                                      f"{self._left()}")
        except BaseException:
            self._kill()
            raise

    def _read(self, n: int, deadline: float) -> bytes | None:
        buf = b""
        while len(buf) < n:
            try:
                chunk = os.read(self._out, n - len(buf))
            except BlockingIOError:
                self._wait_fd(self._out, select.POLLIN, deadline, "answer")
                continue
            if not chunk:
                return None
            buf += chunk
        return buf

    def _wait_reply(self, timeout_s: float | None = None) -> None:
        deadline = time.monotonic() + min(self._timeout(REPLY_TIMEOUT_S), timeout_s or math.inf)
        try:
            head = self._read(_HEAD.size, deadline)
            data = None if head is None else self._read(_HEAD.unpack(head)[0], deadline)
        except BaseException:
            self._kill()
            raise
        reply = None if data is None else pickle.loads(data)
        if reply is not None and reply[0] == "ok":
            return
        self._end()
        if reply is None:
            raise self._error(f"the recording process stopped (exit code {self._proc.returncode}){self._left()}")
        _raise_error(reply[1], reply[2])

    def _timeout(self, normal_s: float) -> float:
        return min(normal_s, INTERRUPTED_TIMEOUT_S) if self._signal is not None else normal_s

    def _left(self) -> str:
        if self.rrd_path is None or not self._started:
            return ""
        from ..fileio import incomplete_path

        tmp = incomplete_path(self.rrd_path)
        return f"; {tmp} is left as it was (maybe without its footer)" if tmp.exists() else ""

    def _error(self, problem: str) -> OutputError:
        return OutputError("--rrd" if self.rrd_path is not None else "--spawn",
                           self.rrd_path if self.rrd_path is not None else "viewer", problem)

    def _kill(self) -> None:
        if self._proc.poll() is None:
            try:
                self._proc.kill()
            except OSError:
                pass
        self._end()

    def _end(self) -> None:
        """Close our ends of the pipes and wait (a few seconds at most, then kill) for it to exit."""
        self._closed = True
        p = self._proc
        for f in (p.stdin, p.stdout):
            try:
                f.close()
            except OSError:
                pass
        deadline = time.monotonic() + END_TIMEOUT_S
        try:
            while True:
                try:
                    p.wait(timeout=0.05)
                    break
                except subprocess.TimeoutExpired:
                    if time.monotonic() > deadline or interrupt.requested() is not None:
                        p.kill()
        except BaseException:   # Interrupted from the signal handler (outside interrupt.deferred)
            p.kill()
            raise
        self._relay.join(1.0)   # its last warnings, before the command's own last lines


def _relay(pipe) -> None:
    """Copy the recording process's stderr to ours, line by line, until it closes."""
    with pipe:
        for line in iter(pipe.readline, b""):
            try:
                sys.stderr.write(line.decode(errors="replace"))
                sys.stderr.flush()
            except (OSError, ValueError):
                pass


def _watch_host(host_pid: int, state: dict) -> None:
    """In the recording process: once the host is gone (killed, crashed), stop soon whatever the main
    thread is doing (a flush to a viewer that does not read can take minutes)."""
    while os.getppid() == host_pid:
        time.sleep(0.2)
    state["orphan"] = True
    time.sleep(ORPHAN_GRACE_S)   # the main thread closes the stream (its footer), if it can in that time
    os._exit(0)


def child_main(host_pid: int | None = None) -> None:
    """The recording process: a CosimRecorder driven by the frames on stdin, replies on stdout.

    It never renames the stream (the host does, after the "finish" reply); once the host is gone it
    skips what is still in the pipe, closes the stream if it can within :data:`ORPHAN_GRACE_S` and exits.
    """
    import signal
    import warnings

    signal.signal(signal.SIGINT, signal.SIG_IGN)    # the host's to handle: it tells us when to finish
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    state = {"orphan": False}
    if host_pid is not None:
        threading.Thread(target=_watch_host, args=(int(host_pid), state), daemon=True).start()
    os.environ.setdefault("RUST_LOG", "off")
    out = os.fdopen(os.dup(1), "wb")
    os.dup2(2, 1)                                   # anything printed goes to stderr, never into the replies
    inp = sys.stdin.buffer
    msg = _recv(inp)
    if msg is None or msg[0] != "init":
        return
    opts = dict(msg[1])
    if opts.pop("one_line_warnings", True):   # as the CLI shows them (cli.main)
        def _one_line(message, category, filename, lineno, file=None, line=None):
            try:
                print(f"torquedrag: warning: {message}", file=sys.stderr, flush=True)
            except OSError:   # the host is gone
                pass
        warnings.showwarning = _one_line
    rec = None
    try:
        from .rerun_log import CosimRecorder

        rec = CosimRecorder(**opts)
        rec.commit_on_finish = False   # the host renames the stream, after our reply
        while True:
            msg = _recv(inp)
            if msg is None or state["orphan"]:   # the host is gone: the stream stays FILE.incomplete.rrd
                rec.close(complete=False)
                sys.stderr.flush()
                os._exit(0)
            kind = msg[0]
            if kind == "steps":
                for t, values in msg[1]:
                    rec.step(t, values)
            elif kind == "start":
                rec.start(_info_from_message(msg[1]))
            elif kind == "profile":
                arrays = msg[2]
                rec.profile(msg[1], SimpleNamespace(profiles=None if arrays is None else SimpleNamespace(**arrays)))
            elif kind == "event":
                rec.event(msg[1], msg[2], msg[3])
            elif kind == "finish":
                rec.finish(SimpleNamespace(summary=msg[1], time_s=msg[2]))
                _send(out, ("ok",))
            elif kind == "close":
                rec.close()
                _send(out, ("ok",))
                # everything is written: skip the interpreter's and rerun's teardown, which the host would
                # otherwise wait for (~0.1 s)
                sys.stderr.flush()
                os._exit(0)
    except Exception as e:   # sent to the host, which raises it (OutputError, InputError) or calls it a bug
        try:
            _send(out, _error_message(e))
        except OSError:
            pass
        if rec is not None:
            try:
                rec.close()
            except Exception:
                pass
