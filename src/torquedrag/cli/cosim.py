"""``torquedrag cosim``: run a scenario's ``[cosim]`` schedule on the TorqueDrag + Drawworks + TopDrive FMUs.

Exit codes: 0 the run finished (end of schedule or lock-up: see ``locked_up``), 2 bad input
(missing FMUs, bad ``[cosim]`` table, an unwritable ``--rrd``), 3 an FMU refused a step (the partial
summary is printed), 130/143 SIGINT/SIGTERM: stopped at the next step, summary status "interrupted",
the recording finalised up to there.
"""
from __future__ import annotations

import json
import math
import sys

from ..errors import InputError

#: exit code when an FMU fails mid-run
EXIT_FMU_FAILURE = 3


def register(sub) -> None:
    p = sub.add_parser("cosim", help="co-simulate a scenario's [cosim] schedule with the rig and string FMUs",
                       description="Fixed-step co-simulation (FMI 2.0, fmpy) of the TorqueDrag, Drawworks and "
                                   "TopDrive FMUs following the scenario's [[cosim.schedule]] (see docs/cosim.md). "
                                   "Build the FMUs first: python build_fmu.py")
    p.add_argument("scenario", help="scenario TOML file with a [cosim] table")
    p.add_argument("--rrd", metavar="FILE.rrd", help="write a rerun recording (open it with: rerun FILE.rrd)")
    p.add_argument("--spawn", action="store_true", help="stream to a rerun viewer on 127.0.0.1 (started if needed)")
    p.add_argument("--viewer-port", type=int, default=9876, metavar="PORT", help="viewer port for --spawn (9876)")
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object (the last stdout line)")
    p.add_argument("--fmu-dir", metavar="DIR", help="folder with TorqueDrag.fmu, Drawworks.fmu, TopDrive.fmu "
                                                     "(default: $TORQUEDRAG_FMU_DIR or build/fmu)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    p.set_defaults(func=run)


def _num(x):
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, dict):
        return {k: _num(v) for k, v in x.items()}
    return x


def _import_master():
    try:
        from ..cosim import master
    except ModuleNotFoundError as e:
        if e.name and e.name.split(".")[0] == "fmpy":
            raise InputError("torquedrag cosim", "fmpy", None,
                             "fmpy is not installed: pip install 'torquedrag[cosim]'") from None
        raise
    return master


def _recorder(args):
    """The recording observer, started first: its process imports rerun on the other core while this one
    loads the scenario, the solver and the FMUs (torquedrag.viz.recorder_process)."""
    if not (args.rrd or args.spawn):
        return None
    import importlib.util

    if importlib.util.find_spec("rerun") is None:
        raise InputError("torquedrag cosim", "rerun", None,
                         "rerun-sdk is not installed: pip install 'torquedrag[cosim]'")
    import os

    # a frozen app (PyInstaller, ...): sys.executable is the app, not a Python that runs -c
    if os.name == "posix" and sys.executable and not getattr(sys, "frozen", False):
        from ..viz.recorder_process import RecorderProcess

        try:
            return RecorderProcess(rrd_path=args.rrd, spawn=args.spawn, viewer_port=args.viewer_port,
                                   one_line_warnings=not getattr(args, "debug", False))
        except OSError:   # no second interpreter can be started here: record in this process
            pass
    from ..viz.rerun_log import CosimRecorder   # in this process (Windows: no select() on pipes)

    return CosimRecorder(rrd_path=args.rrd, spawn=args.spawn, viewer_port=args.viewer_port)


#: longest wait for the recording to close while an error or an interrupt is on its way [s]
CLOSE_IN_FLIGHT_S = 5.0


def _close_quietly(rec) -> None:
    """Close the recording (left ``FILE.incomplete.rrd``) without raising; a recording process gets
    :data:`CLOSE_IN_FLIGHT_S`, then it is killed."""
    try:
        if hasattr(rec, "abandon"):
            rec.close(timeout_s=CLOSE_IN_FLIGHT_S)
        else:
            rec.close()
    except BaseException:   # noqa: BLE001 - the error in flight is the one to report
        if hasattr(rec, "abandon"):
            rec.abandon()


def summary_text(s, rrd=None) -> str:
    """Readable summary of a CosimResult.summary (kN and kN.m for reading, SI in the JSON)."""
    lines = [f"co-simulation '{s['scenario']}': {s['status']} ({s['stop_reason']})",
             f"  time            {s['start_time_s']:.2f} -> {s['final_time_s']:.2f} s, {s['steps']} steps of "
             f"{s['dt_s']:g} s ({s['wall_time_s']:.2f} s wall, {s['steps_per_s']:.0f} steps/s)",
             f"  bit depth       {s['bit_depth_start_m']:.2f} -> {s['bit_depth_end_m']:.2f} m MD",
             f"  hookload        max {s['max_hookload_N'] / 1e3:.1f} kN, min {s['min_hookload_N'] / 1e3:.1f} kN",
             f"  surface torque  max {s['max_surface_torque_Nm'] / 1e3:.2f} kN.m",
             f"  rig             max block speed {s['max_block_speed_m_per_s']:.3f} m/s, "
             f"max top drive speed {s['max_rpm']:.1f} rpm",
             "  lock-up         " + (f"at t = {s['lock_up_time_s']:.2f} s: {s['lock_up_reason']}"
                                      if s["locked_up"] else "none")]
    if rrd:
        lines.append(f"  recording       {rrd}  (open with: rerun {rrd})")
    return "\n".join(lines)


def run(args) -> int:
    from ..fileio import check_writable

    if args.rrd:
        if not str(args.rrd).lower().endswith(".rrd"):
            raise InputError("--rrd", "file", args.rrd, "expected a file name ending in .rrd")
        check_writable(args.rrd, "--rrd")   # before the FMUs load: a read-only folder fails now
    rec = _recorder(args)
    failure = res = None
    try:
        from .. import load_scenario   # the scenario, the solver, numpy/scipy/numba: after the recorder started
        from ..cosim.schedule import load_cosim

        sc = load_scenario(args.scenario)
        spec = load_cosim(sc)
        master = _import_master()
        master.find_fmus(args.fmu_dir)           # missing FMUs: one line before anything is written
        args.hosted_fmus = True                  # cli.main then exits without finalisation (PythonFMU#228)
        progress = not args.no_progress and sys.stderr.isatty()
        try:
            res = master.run_cosim(sc, spec, fmu_dir=args.fmu_dir, observer=rec, progress=progress)
        except master.CosimFailure as e:
            failure, res = e, e.result
    except BaseException:
        # an error or an interrupt is already on its way: closing the recording must not replace it (a dead
        # recording process would otherwise turn a bug's exit 1 or an interrupt's 130/143 into exit 2)
        if rec is not None:
            _close_quietly(rec)
        raise
    if rec is not None:
        rec.close()
    if res is not None:
        s = dict(res.summary)
        if args.rrd:
            s["rrd"] = str(args.rrd)
        if args.json:
            print(json.dumps(_num(s)))
        else:
            print(summary_text(s, args.rrd))
    if failure is not None:
        print(f"torquedrag: error: co-simulation stopped: {failure}", file=sys.stderr)
        return EXIT_FMU_FAILURE
    if res is not None and res.interrupted:
        import signal

        from ..interrupt import exit_code_for

        signum = signal.Signals[s.get("signal", "SIGINT")]
        kept = f"; the recording {args.rrd} holds the run up to there" if args.rrd else ""
        print(f"torquedrag: interrupted at t = {s['final_time_s']:.2f} s ({s.get('signal', 'SIGINT')}){kept}",
              file=sys.stderr)
        return exit_code_for(signum)
    return 0
