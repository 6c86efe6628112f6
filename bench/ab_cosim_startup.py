"""Two trees side by side: the phases of the cosim demo ``torquedrag cosim trip_out.toml --rrd FILE``, alternated.

    python bench/ab_cosim_startup.py OTHER [--rounds 6]

OTHER is another checkout's root with its ``src`` and its FMUs built in ``build/fmu`` (e.g. ``git archive <commit> |
tar -x -C /tmp/old && cd /tmp/old && python build_fmu.py``); this tree (its ``build/fmu``) is the second.  Each round
runs the command once with each tree, each in a fresh process (cli.main, the master imported where the command
imports it), and prints the medians [min-max] of: the process's wall time from its launch, start-up (launch to the
first step), stepping, after (summary, closing the recording, exit), start-up share, the process's CPU time up to
the first step, and the recorder, load_and_connect and initialise phases.  The load average is printed before and
after (the machine's other jobs take wall time; compare the two trees of one run only).
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DEMO = ROOT / "scenarios" / "cosim" / "trip_out.toml"

_CHILD = r"""
import functools, importlib, json, os, sys, time
t0 = time.perf_counter()
marks = {}
def mark(name):
    t = os.times()
    marks[name] = (time.perf_counter() - t0, t.user + t.system)
import torquedrag.cli
cm = importlib.import_module("torquedrag.cli.main")
cc = importlib.import_module("torquedrag.cli.cosim")
def wrap(mod, name):
    f = getattr(mod, name)
    @functools.wraps(f)
    def g(*a, **k):
        mark(name + " start")
        try:
            return f(*a, **k)
        finally:
            mark(name + " end")
    setattr(mod, name, g)
im = cc._import_master
def import_master():
    m = im()
    for n in ("load_and_connect", "initialise", "step_loop"):
        wrap(m, n)
    return m
cc._import_master = import_master
wrap(cc, "_recorder")
def report(code):
    mark("exit")
    print("AB_RESULT " + json.dumps(marks), flush=True)
    os._exit(code)
cm._exit_without_finalisation = report
cm.main(sys.argv[1:])
"""


def run_once(tree: Path, rrd: Path) -> dict:
    env = dict(os.environ, PYTHONPATH=str(tree / "src"))
    t0 = time.perf_counter()
    p = subprocess.run([sys.executable, "-c", _CHILD, "cosim", str(DEMO), "--fmu-dir", str(tree / "build" / "fmu"),
                        "--rrd", str(rrd), "--no-progress"], env=env, cwd=tempfile.gettempdir(), capture_output=True,
                       text=True, timeout=600)
    wall = time.perf_counter() - t0
    if "AB_RESULT " not in p.stdout:
        raise RuntimeError(f"{tree}: exit {p.returncode}\n{p.stderr[-3000:]}")
    m = json.loads(p.stdout.split("AB_RESULT ", 1)[1].splitlines()[0])
    st, se, ex = m["step_loop start"][0], m["step_loop end"][0], m["exit"][0]
    startup = wall - (ex - st)
    return {"wall_s": wall, "startup_s": startup, "stepping_s": se - st, "after_s": ex - se, "share": startup / wall,
            "cpu_to_first_step_s": m["step_loop start"][1],
            "recorder_s": m["_recorder end"][0] - m["_recorder start"][0],
            "load_and_connect_s": m["load_and_connect end"][0] - m["load_and_connect start"][0],
            "initialise_s": m["initialise end"][0] - m["initialise start"][0]}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("other", type=Path, help="the other tree (with src/ and build/fmu/)")
    ap.add_argument("--rounds", type=int, default=6)
    a = ap.parse_args(argv)
    trees = {"other": a.other.resolve(), "this": ROOT}
    res = {k: [] for k in trees}
    load = [open("/proc/loadavg").read().split()[:3]] if os.path.exists("/proc/loadavg") else []
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(a.rounds):
            for name, tree in trees.items():
                res[name].append(run_once(tree, Path(tmp) / f"{name}.rrd"))
    if load:
        load.append(open("/proc/loadavg").read().split()[:3])
        print(f"load average before {' '.join(load[0])}, after {' '.join(load[1])}")
    for name, runs in res.items():
        print(f"{name} ({trees[name]}), {len(runs)} runs:")
        for k in runs[0]:
            xs = [r[k] for r in runs]
            print(f"  {k:22s} {statistics.median(xs):7.3f}  [{min(xs):.3f}-{max(xs):.3f}]")
    return 0


if __name__ == "__main__":
    sys.exit(main())
