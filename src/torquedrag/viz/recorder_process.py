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
are the host's (the recording process ignores them and finishes the recording when the host says so); if
the host dies, the pipe closes and the recording process leaves ``FILE.incomplete.rrd`` as it is.
"""
from __future__ import annotations

import os
import pickle
import select
import struct
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

from ..errors import InputError, OutputError

#: profile arrays the recording draws (torquedrag.solver.result.Profiles attributes)
PROFILE_FIELDS = ("md_m", "axial_force_N", "torque_Nm", "contact_force_N_per_m", "position_m")
_HEAD = struct.Struct("<Q")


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
    batch), every other call at once.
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
        root = str(Path(__file__).resolve().parents[2])   # the folder holding this torquedrag package
        env = dict(os.environ)
        env["PYTHONPATH"] = os.pathsep.join([root] + ([env["PYTHONPATH"]] if env.get("PYTHONPATH") else []))
        self._proc = subprocess.Popen(
            [sys.executable, "-c", "from torquedrag.viz.recorder_process import child_main; child_main()"],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, env=env,
            # its own process group: a Ctrl-C at the terminal reaches the command only (also while this process
            # starts, before it ignores the signals), which then finishes the recording
            **({"process_group": 0} if os.name == "posix" else {}))
        _grow_pipe(self._proc.stdin)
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
        import numpy as np

        self._send(("finish", dict(result.summary), np.asarray(result.time_s, dtype=float)))
        self._wait_reply()

    def close(self, complete: bool = False) -> None:
        """Finish the recording process: it closes the recording (left ``FILE.incomplete.rrd`` unless
        :meth:`finish` completed it) and exits."""
        if self._closed:
            return
        if not self._started:   # nothing was recorded (the run failed before its start): no file to close
            self._closed = True
            self._proc.kill()
            self._end()
            return
        try:
            self._send(("close",))
            self._wait_reply()
        finally:
            self._end()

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
        try:
            _send(self._proc.stdin, msg)
        except (BrokenPipeError, OSError):
            self._wait_reply()   # it stopped: its last word says why

    def _check(self) -> None:
        """Raise the error the recording process sent, if it sent one (does not wait)."""
        out = self._proc.stdout
        if select.select([out], [], [], 0)[0]:
            self._wait_reply()

    def _wait_reply(self) -> None:
        reply = _recv(self._proc.stdout)
        if reply is not None and reply[0] == "ok":
            return
        self._end()
        if reply is None:
            code = self._proc.returncode
            where = self.rrd_path if self.rrd_path is not None else "viewer"
            raise OutputError("--rrd" if self.rrd_path is not None else "--spawn", where,
                              f"the recording process stopped (exit code {code})")
        _raise_error(reply[1], reply[2])

    def _end(self) -> None:
        self._closed = True
        p = self._proc
        for f in (p.stdin,):
            try:
                f.close()
            except OSError:
                pass
        try:
            p.wait(timeout=600)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()


def child_main() -> None:
    """The recording process: a CosimRecorder driven by the frames on stdin, replies on stdout."""
    import signal
    import warnings

    signal.signal(signal.SIGINT, signal.SIG_IGN)    # the host's to handle: it tells us when to finish
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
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
            print(f"torquedrag: warning: {message}", file=sys.stderr, flush=True)
        warnings.showwarning = _one_line
    rec = None
    try:
        from .rerun_log import CosimRecorder

        rec = CosimRecorder(**opts)
        while True:
            msg = _recv(inp)
            if msg is None:   # the host is gone: the stream stays FILE.incomplete.rrd
                rec.close(complete=False)
                return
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
                # everything is written and renamed: skip the interpreter's and rerun's teardown, which the
                # host would otherwise wait for (~0.1 s)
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
