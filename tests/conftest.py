"""Shared fixtures: small analytic wells written as XYZ/survey tables."""
from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import settings

# CI (CI=true) replays the same hypothesis examples on every run, so a red CI is a reproducible defect, not
# the luck of the draw; developers' runs keep drawing new examples and so keep finding new edge cases.
settings.register_profile("ci", derandomize=True, print_blob=True)
if os.environ.get("CI"):
    settings.load_profile("ci")

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src"
if str(SRC) not in sys.path:  # run from a checkout without installing
    sys.path.insert(0, str(SRC))

PAPER = ROOT / "scenarios" / "paper"


def write_xyz(path: Path, pts, md=None) -> Path:
    pts = np.asarray(pts, float)
    with open(path, "w") as f:
        if md is None:
            f.write("north_m,east_m,tvd_m\n")
            for p in pts:
                f.write("%.12g,%.12g,%.12g\n" % tuple(p))
        else:
            f.write("md_m,north_m,east_m,tvd_m\n")
            for m, p in zip(md, pts):
                f.write("%.12g,%.12g,%.12g,%.12g\n" % (m, *p))
    return path


def write_scenario(path: Path, traj_file: str, *, kind="xyz", mu=0.2, buoyed=300.0, od=0.127, idm=0.1086,
                   hole=0.2159, nodes=None, ds=None, extra="") -> Path:
    res = f"ds_m = {ds}" if ds else f"nodes = {nodes or 400}"
    path.write_text(f"""
name = "test"
[trajectory]
kind = "{kind}"
file = "{traj_file}"
[[string.section]]
name = "dp"
od_m = {od}
id_m = {idm}
buoyed_weight_N_per_m = {buoyed}
[hole]
diameter_m = {hole}
[friction]
mu = {mu}
[model]
type = "stiff"
{res}
{extra}
""")
    return path


@pytest.fixture(scope="session")
def built_fmus(tmp_path_factory):
    """Build all FMUs once per session with build_fmu.py, in a subprocess (this process never
    imports the adapters: an FMU must not run in the process that built it)."""
    pytest.importorskip("pythonfmu")
    pytest.importorskip("fmpy")
    out = tmp_path_factory.mktemp("fmu")
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, str(ROOT / "build_fmu.py"), "--out", str(out)], cwd=ROOT,
                       env=dict(os.environ, PYTHONPATH=str(SRC)), capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    for name in ("TorqueDrag.fmu", "Drawworks.fmu", "TopDrive.fmu"):
        assert (out / name).is_file(), name
    return {"dir": out, "fmu": out / "TorqueDrag.fmu", "stdout": r.stdout, "seconds": time.perf_counter() - t0}


@pytest.fixture(scope="session")
def fmu_dir(built_fmus):
    """Folder with TorqueDrag.fmu, Drawworks.fmu and TopDrive.fmu (built once per session)."""
    return built_fmus["dir"]


def write_paper_cosim_scenario(path: Path, cosim: str, *, name: str = "cosim-test", nodes: int = 400,
                               trajectory: str | None = None, extra: str = "") -> Path:
    """The paper's well and pipe (absolute path to its XYZ table) with a [cosim] table, written to ``path``."""
    path.parent.mkdir(parents=True, exist_ok=True)
    traj = trajectory or f'kind = "xyz"\nfile = "{(PAPER / "ideal_xyz.csv").as_posix()}"'
    path.write_text(f"""name = "{name}"
[trajectory]
{traj}
[[string.section]]
od_m = 0.1683
id_m = 0.1483
buoyed_weight_N_per_m = 310.79
[hole]
diameter_m = 0.2159
[friction]
mu = 0.2
[model]
type = "stiff"
nodes = {nodes}
{extra}
{cosim}
""")
    return path


@pytest.fixture(scope="session")
def paper_ideal():
    import torquedrag as td

    return td.prepare(td.load_scenario(PAPER / "ideal.toml"))


_EXIT_STATUS = {}


def pytest_sessionfinish(session, exitstatus):
    _EXIT_STATUS["code"] = int(exitstatus)


def pytest_unconfigure(config):
    """End the test process without interpreter finalisation if it hosted FMUs.

    test_cosim/test_viz run the fmpy master in this process.  pythonfmu 0.7 FMUs can corrupt
    the heap during interpreter finalisation after they were freed ("corrupted double-linked
    list", NTNU-IHB/PythonFMU#228; the fix, PR #213, is unreleased), which would turn a green
    run into a crash after pytest has printed its summary.  Everything is reported by now.
    """
    if "torquedrag.cosim.master" in sys.modules and "code" in _EXIT_STATUS:
        import os

        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(_EXIT_STATUS["code"])
