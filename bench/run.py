"""Benchmarks: torquedrag against the straightforward numpy reference solver (bench/baseline.py).

    python bench/run.py            # full run (about a minute)
    python bench/run.py --quick    # short run: fewer repeats, a 6-minute trip, 100 reference sweep cases
    python bench/run.py --million  # also a 10^6-station survey's memory (minutes)

Options: ``--json FILE`` writes every figure; ``--cpu N`` pins the run (and its worker processes)
to CPU N (default: the last CPU this process may use), so that "one core" means one core;
``--no-fmu`` skips building and running the FMUs.

Every figure is a median over repeated runs; the reference solver gives the same numbers
(tests/test_bench_equivalence.py), so the ratio is the speed-up of the package's solver path
over the plain way of writing the same equations, both measured in the same run.  Memory
figures are peak RSS of a fresh process (resource.getrusage) against the matrix the grid
build used to form; the cosim demo is split into start-up and stepping.  Nothing here is a test: timings depend on
the machine and its load (printed with the results).
"""
from __future__ import annotations

import argparse
import math
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))
sys.path.insert(0, str(ROOT / "bench"))


import torquedrag as td  # noqa: E402
from baseline import Baseline  # noqa: E402
from torquedrag.solver import kernel  # noqa: E402

IDEAL = ROOT / "scenarios" / "paper" / "ideal.toml"
COSIM = ROOT / "scenarios" / "cosim" / "trip_out.toml"
WORKERS = ROOT / "bench" / "workers.py"
MARKER = "BENCH_RESULT "
TRIP_A_m_per_s, TRIP_RPM, DT_s = 0.3, 60.0, 0.1


# ------------------------------------------------------------------------------------------ helpers
def machine() -> dict:
    cpu = "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        cpu = platform.processor() or "unknown"
    versions = {}
    for mod in ("numpy", "scipy", "numba", "fmpy", "pythonfmu", "dask"):
        try:
            versions[mod] = __import__(mod).__version__
        except Exception:
            versions[mod] = None
    return {"cpu": cpu, "cores": os.cpu_count(), "python": platform.python_version(), "platform": platform.platform(),
            "versions": versions, "torquedrag": td.__version__, "kernel_compiled": kernel.COMPILED,
            "kernel_cache": kernel.CACHE_DIR, "load_average": list(os.getloadavg()),
            # set, every process compiles the package's modules anew (no __pycache__): start-up figures include it
            "PYTHONDONTWRITEBYTECODE": bool(os.environ.get("PYTHONDONTWRITEBYTECODE"))}


def per_call(fn, batch: int, repeats: int) -> float:
    """Median over ``repeats`` of the mean time of ``batch`` calls [s]."""
    fn()
    out = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(batch):
            fn()
        out.append((time.perf_counter() - t0) / batch)
    return statistics.median(out)


def once(fn, repeats: int) -> float:
    """Median of ``repeats`` timed calls [s]."""
    out = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return statistics.median(out)


def worker(*args, env=None, timeout=3600) -> dict:
    e = dict(os.environ)
    e["PYTHONPATH"] = os.pathsep.join([str(ROOT / "src")] + ([e["PYTHONPATH"]] if e.get("PYTHONPATH") else []))
    e.update(env or {})
    p = subprocess.run([sys.executable, str(WORKERS), *map(str, args)], capture_output=True, text=True,
                       timeout=timeout, env=e, cwd=tempfile.gettempdir())
    if MARKER not in p.stdout:
        raise RuntimeError(f"worker {args[0]} failed ({p.returncode}):\n{p.stdout[-2000:]}\n{p.stderr[-4000:]}")
    return json.loads(p.stdout.split(MARKER, 1)[1].splitlines()[0])


def fmt_t(s: float | None) -> str:
    if s is None:
        return "-"
    if s < 1e-3:
        return f"{s * 1e6:.1f} µs"
    if s < 1.0:
        return f"{s * 1e3:.2f} ms"
    return f"{s:.2f} s"


class Table:
    def __init__(self):
        self.rows = []

    def add(self, name, value, baseline=None, *, goal="", note="", value_text=None, baseline_text=None, ratio=None):
        if ratio is None and baseline and value:
            ratio = baseline / value
        self.rows.append({"benchmark": name, "torquedrag": value_text or fmt_t(value),
                          "reference": baseline_text or fmt_t(baseline),
                          "ratio": "-" if ratio is None else f"{ratio:.0f}×" if ratio >= 10 else f"{ratio:.1f}×",
                          "goal": goal, "note": note, "value_s": value, "reference_s": baseline})
        r = self.rows[-1]
        print(f"  {name}: {r['torquedrag']} (reference {r['reference']}, {r['ratio']}) {note}", flush=True)

    def markdown(self) -> str:
        head = "| benchmark | torquedrag | reference (bench/baseline.py) | speed-up | goal | note |\n|---|---|---|---|---|---|"
        return head + "".join(f"\n| {r['benchmark']} | {r['torquedrag']} | {r['reference']} | {r['ratio']} | "
                              f"{r['goal']} | {r['note']} |" for r in self.rows)


# ------------------------------------------------------------------------------------------ benchmarks
def bench_start(tab: Table, quick: bool, out: dict):
    """Process start: import, numba cache load; cold compile (an empty cache folder) in the full run."""
    warm = worker("start", IDEAL)
    out["start_warm"] = warm
    tab.add("import torquedrag (fresh process)", warm["import_s"], note="numpy, numba imports")
    tab.add("first solve in a process (compiled kernel loaded from the cache)", warm["first_solve_s"],
            note=f"cache hits {warm['cache_hits']}, misses {warm['cache_misses']}")
    if not quick and kernel.COMPILED:
        with tempfile.TemporaryDirectory(prefix="td-cold-cache-") as d:
            cold = worker("start", IDEAL, env={"TORQUEDRAG_NUMBA_CACHE_DIR": d})
        out["start_cold"] = cold
        tab.add("first solve with an empty cache (numba compiles, once per machine and kernel version)",
                cold["first_solve_s"] + cold["first_profiles_s"], note="then cached for every process")


def bench_solves(tab: Table, quick: bool, prep, bl: Baseline, out: dict):
    """One solve against the reference, interleaved: each repeat times a batch of package solves and then one
    reference solve, so both see the same machine load; the ratio is the median of the per-repeat ratios."""
    batch, reps = (100, 5) if quick else (500, 9)
    res = {}
    for model in ("stiff", "soft"):
        for profiles in (False, True):
            r = td.solve(prep, operation="trip_out", nu=2.0, model=model, profiles=profiles)
            m = r.motion
            pkg = lambda: td.solve(prep, operation="trip_out", nu=2.0, model=model, profiles=profiles)  # noqa: E731
            ref = lambda: bl.solve(axial_velocity_m_per_s=m.axial_velocity_m_per_s, rpm=m.rpm, model=model,  # noqa: E731
                                   profiles=profiles)
            b = batch if not profiles else batch // 5
            pkg()
            ref()
            tp, tr = [], []
            for _ in range(reps):
                t0 = time.perf_counter()
                for _ in range(b):
                    pkg()
                tp.append((time.perf_counter() - t0) / b)
                t0 = time.perf_counter()
                ref()
                tr.append(time.perf_counter() - t0)
            t_pkg, t_ref = statistics.median(tp), statistics.median(tr)
            ratio = statistics.median([y / x for x, y in zip(tp, tr)])
            res[f"{model}_profiles_{profiles}"] = {"torquedrag_s": t_pkg, "reference_s": t_ref, "ratio": ratio,
                                                    "torquedrag_runs_s": tp, "reference_runs_s": tr}
            goal = ("≥ 400×" if not profiles else "≥ 100×") if model == "stiff" else ""
            tab.add(f"one {model} solve, paper ideal well, 1000 nodes, trip out ν = 2"
                    f"{', with profiles and checks' if profiles else ''}", t_pkg, t_ref, goal=goal, ratio=ratio,
                    note=f"ratio: median of {reps} interleaved pairs (range {min(y / x for x, y in zip(tp, tr)):.0f}-"
                         f"{max(y / x for x, y in zip(tp, tr)):.0f}×)")
    out["solves"] = res


def bench_fmu(tab: Table, quick: bool, prep, bl: Baseline, out: dict, tmp: Path):
    if not (ROOT / "build_fmu.py").is_file():
        tab.add("FMU round trip", None, note="skipped: build_fmu.py not found")
        return None
    fmu_dir = tmp / "fmu"
    p = subprocess.run([sys.executable, str(ROOT / "build_fmu.py"), "--out", str(fmu_dir)], capture_output=True,
                       text=True, cwd=str(ROOT))
    if p.returncode != 0:
        tab.add("FMU round trip", None, note="skipped: build_fmu.py failed: " + p.stderr.strip().splitlines()[-1])
        return None
    steps = 3600 if quick else 36000
    spec = {"a": TRIP_A_m_per_s, "rpm": TRIP_RPM, "dt": DT_s, "batch": 500 if quick else 2000,
            "repeats": 5 if quick else 7, "trip_steps": steps, "trip_repeats": 1 if quick else 3,
            "strings": {"string_dynamics": "quasi_static"}}   # the fast path, as its reference (solve per step)
    r = worker("fmu", fmu_dir / "TorqueDrag.fmu", json.dumps(spec))
    out["fmu"] = r
    # reference: the same per-step solve (bit moving up by a dt per step) with the reference solver, no FMI
    L0 = prep.grid.total_md_m
    n_ref = 10 if quick else 30
    m = td.api.motion_for(prep.scenario, "trip_out", axial_velocity_m_per_s=TRIP_A_m_per_s, rpm=TRIP_RPM)
    t_ref = once(lambda: [bl.solve(axial_velocity_m_per_s=m.axial_velocity_m_per_s, rpm=m.rpm,
                                   bit_depth_m=L0 - k * TRIP_A_m_per_s * DT_s) for k in range(n_ref)], 3) / n_ref
    out["fmu_reference_step_s"] = t_ref
    k = r.get("kernel") or {}
    tab.add("FMU setup in a fresh process (extract, instantiate, load scenario and kernel)", r["setup_s"],
            note=f"the FMU's own torquedrag copy; compiled kernel from the shared cache: hits {k.get('cache_hits')}, "
                 f"misses {k.get('cache_misses')}")
    tab.add("FMU round trip setReal + doStep + getReal (fmpy, TorqueDrag FMU)", r["round_trip_s"], t_ref,
            note="reference: its solve alone, without FMI")
    sim = steps * DT_s
    goal = "≥ 100× real time, aim 1000×" if not quick else ""
    tab.add(f"{sim / 3600:g} h trip, {steps} steps of {DT_s:g} s: TorqueDrag FMU alone, constant pull "
            f"{TRIP_A_m_per_s:g} m/s + {TRIP_RPM:g} rpm", r["trip_s"], t_ref * steps, goal=goal,
            value_text=f"{fmt_t(r['trip_s'])} = {sim / r['trip_s']:.0f}× real time",
            baseline_text=f"{fmt_t(t_ref * steps)} = {sim / (t_ref * steps):.1f}× real time",
            note=f"reference: its solves alone, extrapolated from {n_ref} steps")
    return fmu_dir


def bench_rig(tab: Table, quick: bool, fmu_dir: Path | None, out: dict, tmp: Path, ref_step_s: float | None):
    try:
        import torquedrag.cosim.master  # noqa: F401
    except Exception as e:
        tab.add("full rig co-simulation", None, note=f"skipped: torquedrag.cosim.master not importable ({e})")
        return
    if fmu_dir is None or not all((fmu_dir / f).is_file() for f in ("Drawworks.fmu", "TopDrive.fmu")):
        tab.add("full rig co-simulation", None, note="skipped: rig FMUs not built")
        return
    duration = 360.0 if quick else 3600.0
    text = COSIM.read_text(encoding="utf-8")
    head = text.split("[[cosim.schedule]]", 1)[0]
    head = head.replace('file = "../paper/ideal_xyz.csv"', f'file = "{(ROOT / "scenarios/paper/ideal_xyz.csv").as_posix()}"')
    scen = tmp / "rig_trip.toml"
    scen.write_text(head + f'\n[[cosim.schedule]]\nlabel = "pull"\nduration_s = {duration}\n'
                           f'block_velocity_m_per_s = {TRIP_A_m_per_s}\nrpm = {TRIP_RPM}\n', encoding="utf-8")
    r = worker("rig", fmu_dir, scen)
    out["rig"] = r
    sim = r["simulated_s"]
    ref = ref_step_s * r["steps"] if ref_step_s else None
    tab.add(f"{sim / 3600:g} h co-simulated trip, full rig (TorqueDrag + Drawworks + TopDrive FMUs, master.run_cosim)",
            r["wall_s"], ref, value_text=f"{fmt_t(r['wall_s'])} = {sim / r['wall_s']:.0f}× real time",
            baseline_text=None if ref is None else f"{fmt_t(ref)} = {sim / ref:.1f}× real time",
            note=f"{r['steps']} steps, {r['status']}; reference: its T&D solves alone, extrapolated")


def bench_sweep(tab: Table, quick: bool, prep, bl: Baseline, out: dict):
    mus = [round(0.1 + 0.05 * k, 2) for k in range(10)]
    depths = [prep.grid.total_md_m * k / 100 for k in range(1, 101)]
    cases = [(mu, d) for mu in mus for d in depths]

    def loop():
        for mu, d in cases:
            td.solve(prep, operation="trip_out", friction=mu, bit_depth_m=d, profiles=False)

    t_loop = once(loop, 1 if quick else 3)
    m = td.api.motion_for(prep.scenario, "trip_out")
    sub = cases[::10] if quick else cases
    t0 = time.perf_counter()
    for mu, d in sub:
        bl.solve(axial_velocity_m_per_s=m.axial_velocity_m_per_s, rpm=m.rpm, mu=mu, bit_depth_m=d)
    t_ref = (time.perf_counter() - t0) * len(cases) / len(sub)
    out["sweep"] = {"td_solve_loop_s": t_loop, "reference_s": t_ref, "reference_cases": len(sub)}
    tab.add("1000-case sweep (10 frictions × 100 bit depths, trip out), td.solve loop, one core", t_loop, t_ref,
            goal="< 2 s", note="reference extrapolated from 100 cases" if quick else "")
    try:
        from torquedrag.sweep import run_sweep
    except Exception as e:
        tab.add("1000-case sweep with torquedrag.sweep.run_sweep", None, note=f"skipped ({e})")
        return
    run_sweep(prep.scenario, mus[:1], 1, operations=("trip_out",), scheduler="sync")  # imports dask: not timed
    times = []
    for _ in range(1 if quick else 3):
        res = run_sweep(prep.scenario, mus, 100, operations=("trip_out",), scheduler="sync")
        times.append(res.elapsed_s)
    out["sweep"]["run_sweep_sync_s"] = statistics.median(times)
    tab.add("1000-case sweep with torquedrag.sweep.run_sweep(scheduler='sync'), one core", statistics.median(times),
            t_ref, goal="< 2 s", note="includes dask's task overhead")


def bench_elastic(tab: Table, quick: bool, prep, out: dict):
    """The elastic string in time (torquedrag.dynamics.ElasticString, what the TorqueDrag FMU runs by default):
    a trip on the paper's 9.2 km well at dt = 0.1 s communication steps, 50 elements (~184 m), symplectic
    Euler with the sub-step its stability limit needs, Karnopp friction; pull at 0.3 m/s with 60 rpm."""
    from torquedrag.dynamics import ElasticParams, ElasticString

    sim_s = 360.0 if quick else 3600.0
    es = ElasticString(prep, elastic=ElasticParams(elements=50), bit_depth_m=prep.grid.total_md_m)
    es.step(0.1, 0.3, 60.0)                      # compile / load the kernel
    n_sub = math.ceil(0.1 / es.time_step_s)
    t0, c0 = time.perf_counter(), time.process_time()
    for _ in range(int(round(sim_s / 0.1))):
        es.step(0.1, 0.3, 60.0)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    rtf, rtf_cpu = sim_s / wall, sim_s / cpu
    out["elastic_trip"] = {"simulated_s": sim_s, "wall_s": wall, "cpu_s": cpu, "real_time_factor": rtf,
                           "real_time_factor_cpu": rtf_cpu, "elements": 50, "substeps_per_step": n_sub,
                           "substep_s": es.time_step_s}
    tab.add(f"{sim_s / 3600:g} h trip at dt 0.1 s, elastic string (50 elements, {n_sub} symplectic-Euler "
            f"sub-steps of {es.time_step_s * 1e3:.1f} ms per step, implicit friction and damping), paper well",
            wall, goal="≥ 1000× real time", value_text=f"{fmt_t(wall)} = {rtf:.0f}× real time",
            note=f"{rtf_cpu:.0f}× real time on the process's CPU time ({cpu:.2f} s; on a loaded machine the "
                 "wall time also holds other processes' turns)")


def bench_clearance(tab: Table, quick: bool, out: dict):
    """The stiff string with wall clearance (bench/clearance.py): a 5 km well, 1000 nodes, against the
    zero-clearance stiff solve of the same case in the same run."""
    import clearance as bc   # bench/clearance.py, beside this file

    res = bc.main(["--repeats", "5" if quick else "30"])
    out["clearance"] = res
    for name in ("rotate_100rpm", "trip_out"):
        o = res[name]
        tab.add(f"stiff solve with wall clearance, 5 km well, {res['nodes']} nodes, {name}", o["clearance_ms"] / 1e3,
                o["zero_clearance_ms"] / 1e3, goal="≤ 5 ms", ratio=o["zero_clearance_ms"] / o["clearance_ms"],
                baseline_text=f"{o['zero_clearance_ms']:.2f} ms zero clearance",
                note="reference: the zero-clearance stiff solve (not bench/baseline.py); ratio < 1 = slower")


def bench_grid(tab: Table, quick: bool, out: dict, tmp: Path, million: bool):
    """Peak RSS of prepare + one solve (fresh process, resource.getrusage) on a 12.4 km synthetic 3D well with
    1 m survey stations, against the nodes x knots matrix of 8-byte distances the grid build used to form."""
    cases = [(1.0, 10000)] + ([] if quick else [(1.0, 40000)]) + ([(0.0124, 10000)] if million else [])
    res = []
    for spacing, nodes in cases:
        r = worker("grid", spacing, nodes, 12400.0, tmp)
        dense = r["half_grid_points"] * r["knots"] * 8
        r["dense_matrix_B"] = dense
        res.append(r)
        goal = "≤ 1.5 GB" if nodes == 40000 and spacing == 1.0 else ""
        tab.add(f"grid build + solve, 12.4 km well, {r['stations']} survey stations ({spacing:g} m), {r['nodes']} nodes: "
                "peak RSS", None, value_text=f"{r['peak_rss_B'] / 1e9:.3f} GB",
                baseline_text=f"{dense / 1e9:.1f} GB (the old distance matrix alone)", ratio=dense / r["peak_rss_B"],
                goal=goal, note=f"prepare {r['load_s'] + r['prepare_s']:.1f} s, solve {r['solve_s']:.2f} s; "
                                f"{r['knots']} axis knots; hookload {r['hookload_N'] / 1e3:.1f} kN")
    out["grid"] = res


def bench_cosim(tab: Table, quick: bool, fmu_dir: Path | None, out: dict, tmp: Path):
    """The Quickstart demo's command, ``torquedrag cosim scenarios/cosim/trip_out.toml`` (bench/workers.py
    cli_cosim: cli.main in a fresh process), with ``--rrd`` as the Quickstart runs it and without recording:
    wall time from process start split into start-up (to the first step) and stepping (the 150 s schedule,
    with the recording when --rrd); the rest (summary, closing the recording, exit) is neither.  Unlike the
    other figures, not pinned to one CPU (the user's command is not; its recording process uses the other core).  The first
    run follows the FMU build (which compiled the TorqueDrag FMU's kernels into the numba cache)."""
    if fmu_dir is None or not all((fmu_dir / f).is_file() for f in ("TorqueDrag.fmu", "Drawworks.fmu", "TopDrive.fmu")):
        tab.add("cosim demo", None, note="skipped: FMUs not built")
        return
    res = {}
    for rrd in (True, False):
        runs = []
        for k in range(1 + (1 if quick else 3)):   # the first run after the build: nothing left to compile
            t0 = time.perf_counter()
            r = worker("cli_cosim", fmu_dir, COSIM, t0, *([tmp / f"demo_{k}.rrd"] if rrd else []))
            r["process_wall_s"] = time.perf_counter() - t0
            r["startup_s"] = r["process_wall_s"] - (r["total_in_process_s"] - r["to_first_step_s"])
            r["after_s"] = r["total_in_process_s"] - r["to_first_step_s"] - r["stepping_s"]
            runs.append(r)
        first, warm = runs[0], runs[1:]
        r = sorted(warm, key=lambda x: x["process_wall_s"])[len(warm) // 2]
        key = "rrd" if rrd else "no_recording"
        res[key] = {"first_run": first, "runs": warm, "median": r}
        what = "--rrd, as the Quickstart" if rrd else "no recording"
        share = r["startup_s"] / r["process_wall_s"]
        tab.add(f"cosim demo `torquedrag cosim trip_out.toml` ({what}; 150 s, 1500 steps): start-up", r["startup_s"],
                value_text=f"{fmt_t(r['startup_s'])} = {100 * share:.0f} % of {fmt_t(r['process_wall_s'])}",
                goal="< 30 %" if rrd else "", ratio=None,
                note=f"interpreter + CLI import {fmt_t(r['import_s'])}, then parsing, "
                     + ("the recording process started (it imports rerun alongside), " if rrd else "")
                     + f"scenario and solver imports, FMU extraction and "
                     f"instantiation (kernels from the numba cache), initialisation; first run after the FMU build "
                     f"{fmt_t(first['process_wall_s'])} (start-up {fmt_t(first['startup_s'])})")
        tab.add(f"cosim demo ({what}): stepping", r["stepping_s"],
                value_text=f"{fmt_t(r['stepping_s'])} = {100 * r['stepping_s'] / r['process_wall_s']:.0f} % "
                           f"(summary, close, exit {fmt_t(r['after_s'])})",
                note=f"{150.0 / r['stepping_s']:.0f}× real time; exit code {r['code']}")
    out["cosim_demo"] = res


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="short run (fewer repeats, a 6-minute trip)")
    ap.add_argument("--json", type=Path, help="write all figures to this JSON file")
    ap.add_argument("--cpu", type=int, help="pin to this CPU (default: the last one allowed)")
    ap.add_argument("--no-fmu", action="store_true", help="skip the FMU and co-simulation benchmarks")
    ap.add_argument("--million", action="store_true",
                    help="also the grid memory of a 10^6-station survey (several minutes: the survey's axis is built "
                         "station by station)")
    args = ap.parse_args(argv)
    cpu = None
    if hasattr(os, "sched_setaffinity"):
        cpu = args.cpu if args.cpu is not None else max(os.sched_getaffinity(0))
        os.sched_setaffinity(0, {cpu})
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    info = machine()
    info["pinned_cpu"] = cpu
    print(f"machine: {info['cpu']}, {info['cores']} cores (run pinned to CPU {cpu}), load average "
          f"{' '.join(f'{x:.2f}' for x in info['load_average'])}; Python {info['python']}, "
          + ", ".join(f"{k} {v}" for k, v in info["versions"].items() if v) + f"; torquedrag {info['torquedrag']}, "
          f"kernel {'compiled' if info['kernel_compiled'] else 'pure Python'}"
          + ("; PYTHONDONTWRITEBYTECODE set: each process compiles the package's modules" if
             info["PYTHONDONTWRITEBYTECODE"] else ""), flush=True)
    out: dict = {"machine": info, "quick": args.quick}
    tab = Table()
    prep = td.prepare(td.load_scenario(IDEAL))
    bl = Baseline(prep)
    with tempfile.TemporaryDirectory(prefix="torquedrag-bench-") as tmpd:
        tmp = Path(tmpd)
        bench_start(tab, args.quick, out)
        bench_solves(tab, args.quick, prep, bl, out)
        bench_elastic(tab, args.quick, prep, out)
        bench_clearance(tab, args.quick, out)
        bench_grid(tab, args.quick, out, tmp, args.million)
        fmu_dir = None
        if not args.no_fmu:
            fmu_dir = bench_fmu(tab, args.quick, prep, bl, out, tmp)
            bench_cosim(tab, args.quick, fmu_dir, out, tmp)
            bench_rig(tab, args.quick, fmu_dir, out, tmp, out.get("fmu_reference_step_s"))
        bench_sweep(tab, args.quick, prep, bl, out)
    info["load_average_end"] = list(os.getloadavg())
    print()
    print(tab.markdown())
    print(f"\nload average at the end: {' '.join(f'{x:.2f}' for x in info['load_average_end'])}")
    out["table"] = tab.rows
    if args.json:
        from torquedrag.fileio import write_text   # atomic (issue 22)

        write_text(args.json, json.dumps(out, indent=2, default=float) + "\n")
        print(f"figures written to {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
