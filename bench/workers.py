"""Benchmark workers that must run in a fresh process (called by bench/run.py, one JSON line out).

    python bench/workers.py fmu FMU 'JSON-SPEC'    # fmpy round trips and a long trip of the TorqueDrag FMU
    python bench/workers.py rig FMU_DIR SCENARIO   # the full rig co-simulation (torquedrag.cosim.master)
    python bench/workers.py start SCENARIO         # import + first solve (numba cache load or compile)
    python bench/workers.py cosim FMU_DIR SCENARIO T0   # the cosim demo: start-up vs stepping
    python bench/workers.py cli_cosim FMU_DIR SCENARIO T0 [RRD]  # the demo command itself (torquedrag cosim)
    python bench/workers.py grid SPACING NODES TOTAL DIR # peak RSS of prepare + solve, synthetic survey

The ``fmu`` worker never imports torquedrag itself: the FMU loads the copy in its resources,
as it would in any FMI host.
"""
from __future__ import annotations

import json
import os
import shutil
import sys
import time

MARKER = "BENCH_RESULT "


def _median(xs):
    xs = sorted(xs)
    n = len(xs)
    return xs[n // 2] if n % 2 else 0.5 * (xs[n // 2 - 1] + xs[n // 2])


class _Slave:
    """One TorqueDrag FMU instance driven through fmpy's FMI 2.0 co-simulation API."""

    def __init__(self, unzipdir, md, a, rpm, strings=None):
        from fmpy import calloc, free
        from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                               fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)

        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        cb = fmi2CallbackFunctions()
        cb.logger = fmi2CallbackLoggerTYPE(lambda *args: None)
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        self._cb = cb
        self.f = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier=md.coSimulation.modelIdentifier,
                           instanceName="bench")
        self.f.instantiate(loggingOn=False, callbacks=cb)
        self.f.setupExperiment(startTime=0.0)
        for name, value in (strings or {}).items():   # e.g. string_dynamics (the FMU's default is elastic)
            self.f.setString([self.vr[name]], [value])
        self.f.enterInitializationMode()
        self.f.setReal([self.vr["axial_velocity"], self.vr["rpm"]], [a, rpm])
        self.f.exitInitializationMode()
        self.inputs = [self.vr["axial_velocity"]]
        self.outputs = [self.vr["hookload"], self.vr["surface_torque"], self.vr["bit_depth"]]

    def run(self, t0, dt, steps, a):
        """``steps`` round trips setReal(axial_velocity) + doStep + getReal(3 outputs); the last outputs."""
        f, ins, outs = self.f, self.inputs, self.outputs
        t = t0
        y = None
        for _ in range(steps):
            f.setReal(ins, [a])
            f.doStep(currentCommunicationPoint=t, communicationStepSize=dt)
            y = f.getReal(outs)
            t += dt
        return t, y

    def close(self):
        self.f.terminate()
        self.f.freeInstance()


def cmd_fmu(fmu: str, spec: dict) -> dict:
    """Setup time, round-trip time (median of batch means) and a long trip (median of repeats)."""
    from fmpy import extract, read_model_description

    a, rpm, dt = spec["a"], spec["rpm"], spec["dt"]
    t0 = time.perf_counter()
    d = extract(fmu)
    md = read_model_description(d)
    try:
        s = _Slave(d, md, a, rpm, spec.get("strings"))
        setup_s = time.perf_counter() - t0
        t = 0.0
        t, _ = s.run(t, dt, 50, a)  # warm-up
        batches = []
        for _ in range(spec["repeats"]):
            tb = time.perf_counter()
            t, _ = s.run(t, dt, spec["batch"], a)
            batches.append((time.perf_counter() - tb) / spec["batch"])
        s.close()
        trips = []
        last = None
        for _ in range(spec["trip_repeats"]):
            s = _Slave(d, md, a, rpm, spec.get("strings"))
            tb = time.perf_counter()
            _, last = s.run(0.0, dt, spec["trip_steps"], a)
            trips.append(time.perf_counter() - tb)
            s.close()
    finally:
        shutil.rmtree(d, ignore_errors=True)
    # the FMU's copy (imported by the FMU under its own package name, _torquedrag_fmu_<key>.torquedrag, not here)
    kn = next((m for name, m in sys.modules.items() if name.endswith("torquedrag.solver.kernel")), None)
    st = getattr(getattr(kn, "solve_string", None), "stats", None)
    kernel = {"file": getattr(kn, "__file__", None), "cache_dir": getattr(kn, "CACHE_DIR", None),
              "cache_hits": sum(st.cache_hits.values()) if st else None,
              "cache_misses": sum(st.cache_misses.values()) if st else None}
    return {"setup_s": setup_s, "round_trip_s": _median(batches), "round_trips_s": batches, "kernel": kernel,
            "trip_s": _median(trips), "trips_s": trips, "trip_steps": spec["trip_steps"], "dt_s": dt,
            "final_outputs": list(last) if last is not None else None}


def cmd_rig(fmu_dir: str, scenario: str) -> dict:
    """The full co-simulation (TorqueDrag + Drawworks + TopDrive FMUs) of the scenario's [cosim]."""
    import torquedrag as td
    from torquedrag.cosim.master import run_cosim

    sc = td.load_scenario(scenario)
    t0 = time.perf_counter()
    res = run_cosim(sc, fmu_dir=fmu_dir)
    wall = time.perf_counter() - t0
    s = res.summary
    return {"wall_s": wall, "steps": s["steps"], "simulated_s": s["final_time_s"] - s["start_time_s"],
            "status": s["status"], "bit_depth_end_m": s["bit_depth_end_m"], "max_hookload_N": s["max_hookload_N"]}


def cmd_start(scenario: str) -> dict:
    """Seconds to import torquedrag and to run the first solve (numba: load the cache or compile)."""
    t0 = time.perf_counter()
    import torquedrag as td
    from torquedrag.solver import kernel

    t1 = time.perf_counter()
    prep = td.prepare(td.load_scenario(scenario))
    t2 = time.perf_counter()
    td.solve(prep, operation="trip_out", nu=2.0, profiles=False)
    t3 = time.perf_counter()
    td.solve(prep, operation="trip_out", nu=2.0, profiles=True)
    t4 = time.perf_counter()
    st = kernel.solve_string.stats if kernel.COMPILED else None
    return {"import_s": t1 - t0, "prepare_s": t2 - t1, "first_solve_s": t3 - t2, "first_profiles_s": t4 - t3,
            "cache_dir": kernel.CACHE_DIR, "compiled": kernel.COMPILED,
            "cache_hits": sum(st.cache_hits.values()) if st else 0,
            "cache_misses": sum(st.cache_misses.values()) if st else 0}


def cmd_cosim(fmu_dir: str, scenario: str, t_process: float) -> dict:
    """The co-simulation demo (``torquedrag cosim SCENARIO``, no recording) split into start-up and stepping.

    Start-up: interpreter start to the first step (imports, scenario, FMU extraction and instantiation, the
    FMUs' own torquedrag copy loading its compiled kernels from the numba cache, initialisation); stepping:
    the schedule's steps to the end.  ``t_process`` is the parent's clock when it started this process.
    """
    t0 = time.perf_counter()
    import torquedrag as td
    from torquedrag.cosim.master import CosimObserver, run_cosim

    t_import = time.perf_counter()
    marks = {}

    class _Clock(CosimObserver):
        def start(self, info):
            marks["start"] = time.perf_counter()

        def finish(self, result):
            marks["finish"] = time.perf_counter()

    sc = td.load_scenario(scenario)
    res = run_cosim(sc, fmu_dir=fmu_dir, observer=_Clock())
    t_end = time.perf_counter()
    s = res.summary
    return {"import_s": t_import - t0, "to_first_step_s": marks["start"] - t0,
            "stepping_s": marks["finish"] - marks["start"], "total_in_process_s": t_end - t0,
            "steps": s["steps"], "simulated_s": s["final_time_s"] - s["start_time_s"], "status": s["status"]}


def cmd_cli_cosim(fmu_dir: str, scenario: str, t_process: float, rrd: str = "") -> None:
    """The Quickstart demo's command itself, ``torquedrag cosim SCENARIO [--rrd FILE]`` (cli.main in this process),
    timed from the parent's clock ``t_process`` (taken just before it started this process): start-up is
    everything before the first step (interpreter, imports, argument parsing, scenario, FMU extraction,
    instantiation with the FMUs' kernels from the numba cache, initialisation, the recorder), stepping the
    schedule's steps (with the recording, when --rrd), then the summary and the recording's close.  The CLI
    ends the process itself (os._exit after hosting FMUs): the figures are printed from that exit.

    Not pinned: the command runs on every CPU this machine gives it, as the Quickstart's does (its recording
    process works on the other core); bench/run.py pins everything else to one CPU."""
    t0 = time.perf_counter()
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, range(os.cpu_count() or 1))
    import torquedrag.cli  # noqa: F401
    import torquedrag.cli.cosim as cli_cosim

    cm = sys.modules["torquedrag.cli.main"]
    marks = {}
    import_master = cli_cosim._import_master

    def timed_import():
        # the master is imported where the command imports it (after the recording process started),
        # not before main: its step loop is timed from there
        master = import_master()
        loop = master.step_loop

        def timed_loop(*a, **k):
            marks["start"] = time.perf_counter()
            try:
                return loop(*a, **k)
            finally:
                marks["finish"] = time.perf_counter()

        master.step_loop = timed_loop
        return master

    cli_cosim._import_master = timed_import

    def report_and_exit(code):
        t_end = time.perf_counter()
        print(MARKER + json.dumps({"code": code, "import_s": t_import - t0, "to_first_step_s": marks["start"] - t0,
                                   "stepping_s": marks["finish"] - marks["start"], "total_in_process_s": t_end - t0,
                                   "recording": bool(rrd)}), flush=True)
        sys.stderr.flush()
        os._exit(code)

    cm._exit_without_finalisation = report_and_exit
    t_import = time.perf_counter()
    argv = ["cosim", scenario, "--fmu-dir", fmu_dir, "--no-progress", "--json"] + (["--rrd", rrd] if rrd else [])
    report_and_exit(cm.main(argv))


def cmd_grid(spacing_m: str, nodes: str, total_m: str, workdir: str) -> dict:
    """Peak RSS of prepare + one solve with profiles on a synthetic 3D well: stations every ``spacing_m``
    over ``total_m`` (a build to 75 deg, a slow turn, small wiggles), ``nodes`` grid cells; resource.getrusage."""
    import resource

    import numpy as np

    sp, n, total = float(spacing_m), int(nodes), float(total_m)
    md = np.arange(0.0, total + 1e-9, sp)
    inc = np.clip(np.clip((md - 500.0) / 3000.0, 0.0, 1.0) * 75.0 + 3.0 * np.sin(md / 400.0), 0.0, 180.0)
    azi = (30.0 + 40.0 * np.clip((md - 2000.0) / 6000.0, 0.0, 1.0) + 2.0 * np.cos(md / 333.0)) % 360.0
    csv = os.path.join(workdir, f"survey_{len(md)}.csv")
    np.savetxt(csv, np.c_[md, inc, azi], delimiter=",", header="md_m,inc_deg,azi_deg", comments="", fmt="%.6f")
    toml = os.path.join(workdir, f"grid_{len(md)}_{n}.toml")
    with open(toml, "w", encoding="utf-8") as f:
        f.write(f'name = "grid memory"\n[trajectory]\nkind = "survey"\nfile = "{os.path.basename(csv)}"\n'
                '[[string.section]]\nname = "5 in DP"\nod_m = 0.127\nid_m = 0.1086\nweight_N_per_m = 327.5\n'
                'yield_strength_Pa = 9.31e8\n[hole]\ndiameter_m = 0.2159\n[friction]\nmu = 0.25\n'
                f'[model]\ntype = "stiff"\nds_m = {total / n!r}\n')
    n_st = int(md.size)
    del md, inc, azi
    import torquedrag as td

    rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    t0 = time.perf_counter()
    sc = td.load_scenario(toml)
    t1 = time.perf_counter()
    prep = td.prepare(sc)
    t2 = time.perf_counter()
    r = td.solve(prep, operation="trip_out")
    t3 = time.perf_counter()
    kmd, _ = prep.grid.axis.phi_jumps()
    return {"stations": n_st, "knots": int(kmd.size), "half_grid_points": int(prep.grid.s_m.size),
            "nodes": int(r.profiles.md_m.size), "rss_after_import_B": rss0,
            "peak_rss_B": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024, "load_s": t1 - t0,
            "prepare_s": t2 - t1, "solve_s": t3 - t2, "hookload_N": r.hookload_N,
            "surface_torque_Nm": r.surface_torque_Nm}


def main(argv) -> int:
    cmd = argv[0]
    if cmd == "fmu":
        out = cmd_fmu(argv[1], json.loads(argv[2]))
    elif cmd == "rig":
        out = cmd_rig(argv[1], argv[2])
    elif cmd == "start":
        out = cmd_start(argv[1])
    elif cmd == "cosim":
        out = cmd_cosim(argv[1], argv[2], float(argv[3]))
    elif cmd == "cli_cosim":
        cmd_cli_cosim(argv[1], argv[2], float(argv[3]), argv[4] if len(argv) > 4 else "")
        return 1   # (not reached: the CLI exits the process)
    elif cmd == "grid":
        out = cmd_grid(*argv[1:5])
    else:
        raise SystemExit(f"unknown worker command {cmd!r}")
    print(MARKER + json.dumps(out), flush=True)
    if cmd == "fmu":
        # skip the interpreter's teardown: once in a few dozen runs it aborted after freeInstance
        # ("corrupted double-linked list", pythonfmu/fmpy), when the figures are already out
        sys.stderr.flush()
        os._exit(0)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
