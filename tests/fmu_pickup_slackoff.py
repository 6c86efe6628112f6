"""Drive the built TorqueDrag FMU (fmpy) on a pick-up / stop / slow slack-off; print one JSON line (used by
tests/test_cosim.py in a subprocess: an FMU must not run in the process that built it)."""
import sys, numpy as np
from fmpy import simulate_fmu
fmu = sys.argv[1]; scen = sys.argv[2]
v_slide = -20.0 / 3600.0
# 1 s at rest first: the FMU initialises the string from the quasi-static solve of the inputs at t = 0,
# so the string starts hanging at rest (not already in the steady pick-up)
t0 = 1.0
t1, t2, t3 = t0 + 30.0, t0 + 35.0, t0 + 35.0 + 20.0 / abs(v_slide)
inp = np.array([(0.0, 0.0, 0.0, 0.0, 0.0), (t0, 0.0, 0.0, 0.0, 0.0), (t0, 0.3, 0.0, 0.0, 0.0),
                (t1, 0.3, 0.0, 0.0, 0.0), (t1, 0.0, 0.0, 0.0, 0.0), (t2, 0.0, 0.0, 0.0, 0.0),
                (t2, v_slide, 0.0, 0.0, 0.0), (t3, v_slide, 0.0, 0.0, 0.0)],
               dtype=[("time", float), ("axial_velocity", float), ("rpm", float), ("weight_on_bit", float), ("torque_on_bit", float)])
res = simulate_fmu(fmu, stop_time=t3, step_size=0.1, output_interval=0.1, input=inp,
                   start_values={"scenario_file": scen, "initial_bit_depth": 3900.0, "string_dynamics": "elastic"},
                   output=["hookload", "bit_depth", "string_stretch", "lock_up", "on_bottom"])
k0 = 0
import json
k1 = int(round(t1 / 0.1)); 
print(json.dumps({"pull_hook": float(res["hookload"][k1]), "pull_depth": float(res["bit_depth"][k1]),
                  "rest_hook": float(res["hookload"][int(round(t2/0.1))]),
                  "slide_hook": float(res["hookload"][-1]), "slide_depth": float(res["bit_depth"][-1]),
                  "stretch": [float(res["string_stretch"][k1]), float(res["string_stretch"][-1])], "stretch0": float(res["string_stretch"][0]),
                  "hook_series": [float(x) for x in res["hookload"][::600]]}))
