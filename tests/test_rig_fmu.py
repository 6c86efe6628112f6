"""Integration tests of the rig FMUs (fmu_src/drawworks.py, fmu_src/top_drive.py).

The FMUs are built once per session by build_fmu.py in a subprocess (conftest.built_fmus), and every
FMU is loaded and run in a subprocess. Expected values are the closed forms of tests/test_rig.py
(line-pull / torque-limited ramps, power-limited speed P/W).
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("pythonfmu")
pytest.importorskip("fmpy")

pytestmark = pytest.mark.integration

ROOT = Path(__file__).resolve().parents[1]
FMU_SRC = ROOT / "fmu_src"
PACKAGE = ROOT / "src" / "torquedrag"
RPM = 2.0 * 3.141592653589793 / 60.0   # rad/s per rev/min (as torquedrag.units.RPM)

SIMULATE = r"""
import json, sys
import numpy as np
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu
fmu, spec = sys.argv[1], json.loads(sys.argv[2])
names = ["time"] + spec["inputs"]
table = np.array([tuple(row) for row in spec["table"]], dtype=[(n, float) for n in names])
res = simulate_fmu(fmu, stop_time=spec["stop"], output_interval=0.1, input=table,
                   start_values=spec.get("start_values", {}), output=spec["outputs"])
print(json.dumps({"problems": validate_fmu(fmu),
                  "result": {n: [float(x) for x in res[n]] for n in res.dtype.names}}), flush=True)
import os; os._exit(0)  # skip finalisation: pythonfmu 0.7 can corrupt the heap there (PythonFMU#228)
"""

PROBE = r"""
import shutil, sys
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
fmu, name, value, bad_parameter = sys.argv[1], sys.argv[2], float(sys.argv[3]), sys.argv[4]
d = extract(fmu)
md = read_model_description(d)
vr = {v.name: v.valueReference for v in md.modelVariables}
f = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier, instanceName="probe")
f.instantiate(loggingOn=True)          # default callbacks print "[STATUS] message" to stdout
f.setupExperiment(startTime=0.0)
if bad_parameter != "-":
    f.setReal([vr[bad_parameter]], [-1.0])
f.enterInitializationMode()
f.exitInitializationMode()
print("INIT OK", flush=True)

def step(t, v):
    f.setReal([vr[name]], [v])
    try:
        f.doStep(t, 0.1)
        print("STEP OK", flush=True)
    except FMICallException as e:
        print("STEP STATUS", e.status, flush=True)

step(0.0, value)
step(0.1, float("nan"))
step(0.1, value)                       # the instance is still usable after a discard
f.terminate()
f.freeInstance()
shutil.rmtree(d, ignore_errors=True)
print("SURVIVED", flush=True)
import os; os._exit(0)  # skip finalisation: pythonfmu 0.7 can corrupt the heap there (PythonFMU#228)
"""


def run_python(code: str, *args: str) -> subprocess.CompletedProcess:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT / "src")] + ([env["PYTHONPATH"]] if env.get("PYTHONPATH") else []))
    return subprocess.run([sys.executable, "-c", code, *args], env=env, capture_output=True, text=True,
                          timeout=300)


def simulate(fmu: Path, spec: dict) -> dict:
    proc = run_python(SIMULATE, str(fmu), json.dumps(spec))
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return json.loads(proc.stdout.strip().splitlines()[-1])


def at(result: dict, name: str, t: float) -> float:
    i = min(range(len(result["time"])), key=lambda k: abs(result["time"][k] - t))
    return result[name][i]


@pytest.fixture(scope="module")
def fmus(fmu_dir):
    return {name: Path(fmu_dir) / f"{name}.fmu" for name in ("Drawworks", "TopDrive")}


EXPECTED = {
    "Drawworks": {
        "input": ["velocity_command", "hookload"],
        "output": ["block_velocity", "block_position", "motor_force", "motor_power", "stalled", "brake_engaged"],
    },
    "TopDrive": {
        "input": ["rpm_command", "surface_torque"],
        "output": ["rpm", "motor_torque", "motor_power", "stalled"],
    },
}


@pytest.mark.parametrize("name", ["Drawworks", "TopDrive"])
def test_model_description(fmus, name):
    # parsing the XML runs no FMU code, so it is safe in this process
    from fmpy import read_model_description

    md = read_model_description(str(fmus[name]))
    assert md.coSimulation.modelIdentifier == name
    assert md.author == "torquedrag developers"
    assert float(md.defaultExperiment.stepSize) == pytest.approx(0.1)
    by_causality = {}
    for v in md.modelVariables:
        by_causality.setdefault(v.causality, []).append(v.name)
        assert v.description and v.description.rstrip().endswith("]"), f"{v.name}: unit missing in description"
        if v.causality == "parameter":
            assert v.variability == "fixed"
        if v.causality == "output":
            assert v.initial == "calculated"
    assert by_causality["input"] == EXPECTED[name]["input"]
    assert by_causality["output"] == EXPECTED[name]["output"]


def test_top_drive_fmu_validates_and_follows_the_closed_forms(fmus):
    spec = {"inputs": ["rpm_command", "surface_torque"], "table": [[0.0, 120.0, 20e3], [60.0, 120.0, 20e3]],
            "stop": 10.0, "outputs": ["rpm", "motor_torque", "stalled"]}
    out = simulate(fmus["TopDrive"], spec)
    assert out["problems"] == []
    r = out["result"]
    # torque-limited ramp: (T_max - T_L)/J = (50e3 - 20e3)/1200 = 25 rad/s^2 -> 2.5 rad/s = 23.87 rpm at 0.1 s
    assert at(r, "rpm", 0.1) == pytest.approx(25.0 * 0.1 / RPM, rel=1e-9)
    # PI: settles at the command, motor torque = load
    assert at(r, "rpm", 10.0) == pytest.approx(120.0, rel=1e-7)
    assert at(r, "motor_torque", 10.0) == pytest.approx(20e3, rel=1e-6)
    assert max(r["stalled"]) == 0

    # parameters reach the model: T_max = 40 kN m -> ramp (40e3 - 20e3)/1200 = 16.67 rad/s^2
    spec["start_values"] = {"max_torque_Nm": 40e3}
    r = simulate(fmus["TopDrive"], spec)["result"]
    assert at(r, "rpm", 0.1) == pytest.approx(20e3 / 1200.0 * 0.1 / RPM, rel=1e-9)

    # stall: 60 kN m > T_max: the quill stays at rest, stalled = 1
    spec = dict(spec, table=[[0.0, 120.0, 60e3], [60.0, 120.0, 60e3]], start_values={})
    r = simulate(fmus["TopDrive"], spec)["result"]
    assert max(r["rpm"]) == 0.0 and min(r["stalled"][1:]) == 1


def test_drawworks_fmu_validates_and_follows_the_closed_forms(fmus):
    spec = {"inputs": ["velocity_command", "hookload"], "table": [[0.0, 1.0, 2e6], [120.0, 1.0, 2e6]],
            "stop": 40.0, "outputs": ["block_velocity", "block_position", "motor_force", "motor_power", "stalled",
                                      "brake_engaged"]}
    out = simulate(fmus["Drawworks"], spec)
    assert out["problems"] == []
    r = out["result"]
    assert r["brake_engaged"][0] == 1 and r["block_velocity"][0] == 0.0      # valid right after init
    # line-pull-limited start: (F_max - W)/m_eq = (4.45e6 - 2e6)/2.2e6 m/s^2 for 0.1 s
    assert at(r, "block_velocity", 0.1) == pytest.approx((4.45e6 - 2e6) / 2.2e6 * 0.1, rel=1e-9)
    # power-limited steady hoisting: v = P_max / W = 1.2e6 / 2e6 = 0.6 m/s
    assert at(r, "block_velocity", 40.0) == pytest.approx(0.6, rel=1e-6)
    assert at(r, "motor_power", 40.0) == pytest.approx(1.2e6, rel=1e-6)
    assert max(r["stalled"]) == 0

    spec["start_values"] = {"max_power_W": 0.8e6}                           # v = 0.8e6 / 2e6 = 0.4 m/s
    r = simulate(fmus["Drawworks"], spec)["result"]
    assert at(r, "block_velocity", 40.0) == pytest.approx(0.4, rel=1e-6)

    # hookload above the line pull: held by the brake, no motion, stalled = 1
    spec = dict(spec, table=[[0.0, 1.0, 5e6], [120.0, 1.0, 5e6]], start_values={}, stop=5.0)
    r = simulate(fmus["Drawworks"], spec)["result"]
    assert max(r["block_velocity"]) == 0.0 and min(r["block_position"]) == 0.0
    assert min(r["stalled"]) == 1 and min(r["brake_engaged"]) == 1


@pytest.mark.parametrize("name,input_name,value", [("Drawworks", "hookload", 1e6), ("TopDrive", "rpm_command", 60.0)])
def test_nan_input_is_discarded_and_the_process_survives(fmus, name, input_name, value):
    proc = run_python(PROBE, str(fmus[name]), input_name, str(value), "-")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    lines = proc.stdout.splitlines()
    assert [l for l in lines if l.startswith(("STEP", "INIT", "SURVIVED"))] == [
        "INIT OK", "STEP OK", "STEP STATUS 2", "STEP OK", "SURVIVED"]          # 2 = fmi2Discard
    assert any(l.startswith("[ERROR]") and input_name in l and "not a finite number" in l for l in lines)


@pytest.mark.parametrize("name,parameter", [("Drawworks", "equivalent_mass_kg"), ("TopDrive", "inertia_kgm2")])
def test_invalid_parameter_is_logged_and_steps_are_discarded(fmus, name, parameter):
    proc = run_python(PROBE, str(fmus[name]), EXPECTED[name]["input"][0], "1.0", parameter)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    lines = proc.stdout.splitlines()
    assert any(l.startswith("[ERROR]") and "initialisation failed" in l and parameter in l for l in lines)
    assert [l for l in lines if l.startswith(("STEP", "SURVIVED"))] == [
        "STEP STATUS 2", "STEP STATUS 2", "STEP STATUS 2", "SURVIVED"]


STATE = r"""
import json, sys
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
fmu, spec = sys.argv[1], json.loads(sys.argv[2])
d = extract(fmu)
md = read_model_description(d)
vars = {v.name: v for v in md.modelVariables}
outs = [v for v in md.modelVariables if v.causality == "output" and v.type != "String"]
f = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier, instanceName="state")
f.instantiate()
f.setupExperiment(startTime=0.0)
f.enterInitializationMode()
f.setReal([vars[k].valueReference for k in spec["inputs"]], list(spec["inputs"].values()))
f.exitInitializationMode()
get = {"Real": f.getReal, "Integer": f.getInteger, "Enumeration": f.getInteger, "Boolean": f.getBoolean}

def outputs():
    return {v.name: float(get[v.type]([v.valueReference])[0]) for v in outs}

def run(t, n):
    rows = []
    for k in range(n):
        f.doStep(t + 0.1 * k, 0.1)
        rows.append(outputs())
    return rows

run(0.0, spec["warmup"])
t1 = 0.1 * spec["warmup"]
saved = outputs()
state = f.getFMUstate()
blob = f.serializeFMUstate(state)
run1 = run(t1, spec["steps"])
f.setFMUstate(state)
restored = outputs()
run2 = run(t1, spec["steps"])
f.setFMUstate(f.deSerializeFMUstate(blob))
run3 = run(t1, spec["steps"])
print(json.dumps({"saved": saved, "restored": restored, "run1": run1, "run2": run2, "run3": run3,
                  "can": md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate}), flush=True)
import os; os._exit(0)  # skip finalisation: pythonfmu 0.7 can corrupt the heap there (PythonFMU#228)
"""


def state_round_trip(fmu: Path, inputs: dict, warmup: int = 20, steps: int = 30) -> dict:
    proc = run_python(STATE, str(fmu), json.dumps({"inputs": inputs, "warmup": warmup, "steps": steps}))
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return json.loads(proc.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize("name,inputs", [("Drawworks", {"velocity_command": 0.5, "hookload": 1.5e6}),
                                         ("TopDrive", {"rpm_command": 90.0, "surface_torque": 20e3})])
def test_fmu_state_round_trip(fmus, name, inputs):
    # get state, step, set state, step again -> identical outputs (also through serialize/deserialize)
    r = state_round_trip(fmus[name], inputs)
    assert r["can"]
    assert r["restored"] == r["saved"]
    assert r["run2"] == r["run1"] and r["run3"] == r["run1"]
    moving = "block_position" if name == "Drawworks" else "rpm"
    assert r["run1"][-1][moving] != r["saved"][moving]     # the state did change during the run


NO_SCIPY = r"""
import importlib.abc, json, sys

class Block(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name == "scipy" or name.startswith("scipy."):
            raise ImportError(f"blocked by the test: {name}")
        return None

sys.meta_path.insert(0, Block())
from fmpy import simulate_fmu
fmu, inp = sys.argv[1], sys.argv[2]
res = simulate_fmu(fmu, stop_time=1.0, output_interval=0.1, start_values={inp: 1.0})
print(json.dumps({"scipy": "scipy" in sys.modules,
                  "torquedrag": [m for m in sorted(sys.modules) if m.startswith("torquedrag")],
                  "n": len(res)}), flush=True)
import os; os._exit(0)
"""


@pytest.mark.parametrize("name,inp", [("Drawworks", "velocity_command"), ("TopDrive", "rpm_command")])
def test_rig_fmus_run_without_scipy_and_carry_no_scenario(fmus, name, inp):
    import zipfile

    env_free = run_python(NO_SCIPY, str(fmus[name]), inp)
    assert env_free.returncode == 0, env_free.stdout + env_free.stderr
    r = json.loads(env_free.stdout.strip().splitlines()[-1])
    assert r["n"] == 11 and not r["scipy"]
    assert "torquedrag.rig" in r["torquedrag"] and "torquedrag.solver" not in r["torquedrag"]
    names = zipfile.ZipFile(fmus[name]).namelist()
    assert not any(n.startswith("resources/scenario/") for n in names)
    manifest = json.loads(zipfile.ZipFile(fmus[name]).read("resources/fmu_manifest.json"))
    assert "scenario_file" not in manifest
