"""Tests of the co-simulation: the [cosim] table, lock-up detection, the fmpy master and the CLI.

Schedule and lock-up tests are pure (expected values worked by hand in the comments). The
master tests (marked integration) build the FMUs once per session with ``build_fmu.py`` in a
subprocess, so this process never imports the FMU sources; the master then runs the built FMUs
here (they import the installed ``torquedrag``), and the CLI runs in a subprocess. The wiring is
checked against closed forms (vertical hole: hookload = w L + W_block, L(t) = L0 - sum(v dt))
and against ``torquedrag.solve`` at the co-simulated bit depth and motion.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from dataclasses import replace

from hypothesis import given, settings
from hypothesis import strategies as st

import torquedrag as td
from torquedrag.cosim.schedule import (CosimSpec, LockUpMonitor, LockUpSpec, ScheduleStep, load_cosim,
                                       parse_cosim)
from torquedrag.errors import InputError

from conftest import write_paper_cosim_scenario

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src"
COSIM = ROOT / "scenarios" / "cosim"
GAMMA_V, W_BLOCK_V, L_V = 250.0, 2.0e5, 2000.0   # vertical test well: pipe [N/m], block [N], depth [m]


def _cosim(**kw):
    base = {"dt_s": 0.1, "schedule": [{"duration_s": 1.0, "block_velocity_m_per_s": 0.3, "rpm": 60.0}]}
    base.update(kw)
    return base


# ---------------------------------------------------------------------------------------------- [cosim] table
def test_defaults_and_stop_time():
    spec = parse_cosim({"schedule": [{"duration_s": 2.0, "block_velocity_m_per_s": 0.3, "rpm": 0.0},
                                     {"duration_s": 3.0, "block_velocity_m_per_s": -0.2, "rpm": 30.0,
                                      "label": "down"}]})
    assert spec.dt_s == 0.1 and spec.profile_interval_s == 1.0
    assert spec.lock_up == LockUpSpec()
    # default stop = end of schedule = 2 + 3 s; 5 s / 0.1 s = 50 steps
    assert spec.stop_time_s == 5.0 and spec.n_steps == 50
    assert spec.schedule[1].label == "down"
    np.testing.assert_allclose(spec.step_starts_s, [0.0, 2.0])


@pytest.mark.parametrize("data, field", [
    (_cosim(dt=0.1), "cosim.dt"),                                   # unknown top-level key
    (_cosim(lock_up={"hold_s": 1.0}), "cosim.lock_up.hold_s"),
    (_cosim(schedule=[{"duration_s": 1.0, "block_velocity_m_per_s": 0.3, "rpm": 0.0, "wob": 1.0}]),
     "cosim.schedule[0].wob"),
    (_cosim(schedule=[{"duration_s": 1.0, "rpm": 0.0}]), "cosim.schedule[0].block_velocity_m_per_s"),
])
def test_unknown_and_missing_keys_are_named(data, field):
    with pytest.raises(InputError) as e:
        parse_cosim(data, "t.toml")
    assert e.value.field == field and field in str(e.value)


@pytest.mark.parametrize("data, field", [
    (_cosim(stop_time_s=2.0), "cosim.stop_time_s"),                 # beyond the 1 s schedule
    (_cosim(dt_s=0.0), "cosim.dt_s"),
    (_cosim(dt_s=2.0), "cosim.schedule[0].duration_s"),             # step shorter than dt
    (_cosim(schedule=[]), "cosim.schedule"),
    (_cosim(schedule=[{"duration_s": 1.0, "block_velocity_m_per_s": 0.3, "rpm": -5.0}]), "rpm"),
    (_cosim(drawworks={"max_line_pull_N": [1.0, 2.0]}), "cosim.drawworks.max_line_pull_N"),
    (_cosim(lock_up={"velocity_fraction": 1.5}), "velocity_fraction"),
    (_cosim(lock_up={"stop": "yes"}), "cosim.lock_up.stop"),
])
def test_bad_values(data, field):
    with pytest.raises(InputError) as e:
        parse_cosim(data, "t.toml")
    assert e.value.field == field


def test_parameter_tables_are_kept_read_only():
    spec = parse_cosim(_cosim(drawworks={"max_line_pull_N": 1.5e6}, torque_drag={"friction_factor": 0.3,
                                                                                 "model": "soft"}))
    assert spec.drawworks == {"max_line_pull_N": 1.5e6}
    assert spec.torque_drag["model"] == "soft"
    with pytest.raises(TypeError):
        spec.drawworks["x"] = 1.0


def test_commands_step_boundaries_by_hand():
    # dt 0.1; steps of 0.25 s (v = 1) and 0.35 s (v = 2): points 0.0, 0.1, 0.2 are in step 0
    # (0.2 < 0.25), 0.3 .. 0.5 in step 1 (a boundary inside a step takes effect at the next point)
    spec = parse_cosim({"dt_s": 0.1, "schedule": [
        {"duration_s": 0.25, "block_velocity_m_per_s": 1.0, "rpm": 10.0},
        {"duration_s": 0.35, "block_velocity_m_per_s": 2.0, "rpm": 20.0}]})
    assert spec.n_steps == 6                                        # floor(0.6 / 0.1)
    idx, v, rpm = spec.commands()
    assert idx.tolist() == [0, 0, 0, 1, 1, 1]
    assert v.tolist() == [1.0, 1.0, 1.0, 2.0, 2.0, 2.0]
    assert rpm.tolist() == [10.0, 10.0, 10.0, 20.0, 20.0, 20.0]


@settings(max_examples=60, deadline=None)
@given(st.lists(st.integers(1, 40), min_size=1, max_size=8), st.sampled_from([0.05, 0.1, 0.2]))
def test_step_starts_on_the_grid_map_to_their_step(counts, dt):
    # durations that are whole numbers of dt: step j covers points sum(counts[:j]) .. -1
    steps = tuple(ScheduleStep(c * dt, float(j), 0.0) for j, c in enumerate(counts))
    spec = CosimSpec(schedule=steps, dt_s=dt)
    assert spec.n_steps == sum(counts)
    idx, v, _ = spec.commands()
    expected = np.repeat(np.arange(len(counts)), counts)
    assert idx.tolist() == expected.tolist()
    assert v.tolist() == expected.astype(float).tolist()


def test_load_cosim_needs_the_table():
    sc = td.load_scenario(ROOT / "scenarios" / "paper" / "ideal.toml")
    with pytest.raises(InputError) as e:
        load_cosim(sc)
    assert e.value.field == "cosim"


@pytest.mark.parametrize("name", ["trip_out.toml", "deadlock.toml"])
def test_shipped_scenarios_parse(name):
    spec = load_cosim(td.load_scenario(COSIM / name))
    assert spec.n_steps >= 10 and spec.dt_s == 0.1


# ---------------------------------------------------------------------------------------------- lock-up monitor
def _feed(mon, times, **series):
    for k, t in enumerate(times):
        kw = {key: (val[k] if isinstance(val, (list, np.ndarray)) else val) for key, val in series.items()}
        why = mon.update(t, **kw)
        if why is not None:
            return t, why
    return None


def test_block_not_following_triggers_after_the_hold_time():
    # command 0.3 m/s from t = 1.0 s, block stays at 0: slow since 1.0, hold 2 s -> lock-up at t = 3.0 s
    mon = LockUpMonitor(LockUpSpec(velocity_fraction=0.1, hold_time_s=2.0))
    t = np.round(np.arange(0, 50) * 0.1, 10)
    cmd = np.where(t >= 1.0, 0.3, 0.0)
    hit = _feed(mon, t, block_velocity_command_m_per_s=cmd, block_velocity_m_per_s=0.0, rpm_command=0.0, rpm=0.0)
    assert hit is not None and hit[0] == pytest.approx(3.0)
    assert "block not following" in hit[1] and "since t = 1.00 s" in hit[1]


def test_stall_named_and_recovery_resets():
    # the block follows at 0.02 < 0.1 x 0.3 m/s for 1.5 s, then recovers at 0.3 m/s: no lock-up;
    # later it stalls (flag on and off) for 2 s: the reason names the drawworks and the hookload peak
    mon = LockUpMonitor(LockUpSpec(hold_time_s=2.0))
    t = np.round(np.arange(0, 80) * 0.1, 10)
    v = np.where(t < 1.5, 0.02, np.where(t < 4.0, 0.3, 0.0))
    stalled = (t >= 4.0) & (np.arange(80) % 2 == 0)
    hook = np.where(t >= 4.0, 1.9e6, 1.6e6)
    hit = _feed(mon, t, block_velocity_command_m_per_s=0.3, block_velocity_m_per_s=v, rpm_command=0.0, rpm=0.0,
                drawworks_stalled=stalled, hookload_N=hook)
    assert hit[0] == pytest.approx(6.0)                             # slow again from 4.0 s + 2 s
    assert hit[1].startswith("drawworks stalled") and "1900 kN" in hit[1]


def test_direction_matters_and_small_commands_are_stops():
    # lowering command -0.3 m/s while the block rises at +0.3: it does not follow (wrong direction)
    mon = LockUpMonitor(LockUpSpec(hold_time_s=0.5))
    t = np.arange(0, 20) * 0.1
    hit = _feed(mon, t, block_velocity_command_m_per_s=-0.3, block_velocity_m_per_s=0.3, rpm_command=0.0, rpm=0.0)
    assert hit is not None and hit[0] == pytest.approx(0.5)
    # a 5 mm/s command is below min_command_m_per_s = 0.01: never a lock-up
    mon = LockUpMonitor(LockUpSpec(hold_time_s=0.5))
    assert _feed(mon, t, block_velocity_command_m_per_s=0.005, block_velocity_m_per_s=0.0, rpm_command=0.0,
                 rpm=0.0) is None


def test_rotation_and_string_lock_up():
    mon = LockUpMonitor(LockUpSpec(hold_time_s=1.0))
    t = np.arange(0, 30) * 0.1
    hit = _feed(mon, t, block_velocity_command_m_per_s=0.0, block_velocity_m_per_s=0.0, rpm_command=60.0,
                rpm=3.0, top_drive_stalled=True, surface_torque_Nm=52e3)
    assert hit[0] == pytest.approx(1.0) and hit[1].startswith("top drive stalled") and "52.0 kN.m" in hit[1]
    mon = LockUpMonitor(LockUpSpec())
    why = mon.update(0.7, block_velocity_command_m_per_s=-0.3, block_velocity_m_per_s=-0.3, rpm_command=0.0,
                     rpm=0.0, string_lock_up=True, string_lock_up_reason="helical lock-up at 8000 m")
    assert why.startswith("TorqueDrag reported lock_up at t = 0.70 s: helical lock-up at 8000 m")


# ---------------------------------------------------------------------------------------------- with FMUs
def _scenario(folder: Path, cosim: str, *, trajectory: str | None = None, extra: str = "") -> Path:
    """The paper's well and pipe with a [cosim] table (conftest.write_paper_cosim_scenario)."""
    return write_paper_cosim_scenario(folder / "cosim_test.toml", cosim, trajectory=trajectory, extra=extra)


def _run(path, fmu_dir, **kw):
    from torquedrag.cosim.master import run_cosim

    return run_cosim(td.load_scenario(path), fmu_dir=fmu_dir, **kw)


@pytest.mark.integration
def test_vertical_hole_wiring_closed_form(fmu_dir, tmp_path):
    # vertical 2000 m hole, pipe 250 N/m, block 200 kN: no curvature, no contact, no friction, so the
    # hookload is w L + W_block for any motion and the surface torque is 0 (hand: 250 x 2000 + 2e5 = 700 kN
    # at TD); the bit depth integrates the block velocity held over each step: L_k = L_0 - dt sum v_j
    (tmp_path / "v.csv").write_text(f"md_m,inc_deg,azi_deg\n0,0,0\n{L_V / 2:g},0,0\n{L_V:g},0,0\n")
    p = _scenario(tmp_path, """[cosim]
dt_s = 0.1
[cosim.torque_drag]
string_dynamics = "quasi_static"
[[cosim.schedule]]
duration_s = 1.0
block_velocity_m_per_s = 0.0
rpm = 0.0
[[cosim.schedule]]
duration_s = 4.0
block_velocity_m_per_s = 0.5
rpm = 40.0
""", trajectory='kind = "survey"\nfile = "v.csv"', extra=f"[rig]\nblock_weight_N = {W_BLOCK_V}")
    p.write_text(p.read_text().replace("310.79", f"{GAMMA_V}"))
    res = _run(p, fmu_dir)
    L, hook, v = res["bit_depth_m"], res["hookload_N"], res["block_velocity_m_per_s"]
    assert res.summary["status"] == "completed" and len(res.time_s) == 51
    np.testing.assert_allclose(res.time_s, np.arange(51) * 0.1, rtol=0, atol=1e-12)   # t = t0 + k dt
    assert L[0] == pytest.approx(L_V, abs=1e-6) and hook[0] == pytest.approx(7.0e5, rel=1e-9)
    np.testing.assert_allclose(L[1:], L_V - 0.1 * np.cumsum(v[:-1]), rtol=0, atol=1e-9)
    np.testing.assert_allclose(hook, GAMMA_V * L + W_BLOCK_V, rtol=1e-9)
    np.testing.assert_allclose(res["surface_torque_Nm"], 0.0, atol=1e-6)
    assert v[-1] == pytest.approx(0.5, abs=2e-3)                  # the drawworks follows the command
    assert res["rpm"][-1] == pytest.approx(40.0, abs=0.5)
    assert res.summary["max_hookload_N"] == pytest.approx(hook.max(), rel=0)


@pytest.mark.integration
def test_paper_well_steady_state_matches_solve(fmu_dir, tmp_path):
    # pull at 0.4 m/s with 60 rpm: once the rig is steady, the FMU's hookload and surface torque at
    # t_k are torquedrag.solve at bit depth L(t_k) with the inputs held over the step before
    # (block velocity and rpm at t_{k-1}); same scenario, grid and friction -> equal to ~1e-9
    p = _scenario(tmp_path, """[cosim]
dt_s = 0.1
[cosim.torque_drag]
string_dynamics = "quasi_static"
[[cosim.schedule]]
duration_s = 3.0
block_velocity_m_per_s = 0.0
rpm = 60.0
[[cosim.schedule]]
duration_s = 8.0
block_velocity_m_per_s = 0.4
rpm = 60.0
""")
    res = _run(p, fmu_dir)
    prep = td.prepare(td.load_scenario(p))
    for k in (-1, -5, -10):
        L = res["bit_depth_m"][k]
        a, rpm = res["block_velocity_m_per_s"][k - 1], res["rpm"][k - 1]
        ref = td.solve(prep, operation="trip_out", bit_depth_m=L, axial_velocity_m_per_s=a, rpm=rpm,
                       profiles=False)
        assert res["hookload_N"][k] == pytest.approx(ref.hookload_N, rel=1e-9)
        assert res["surface_torque_Nm"][k] == pytest.approx(ref.surface_torque_Nm, rel=1e-9)
    assert res["block_velocity_m_per_s"][-1] == pytest.approx(0.4, abs=1e-3)
    # and the steady pick-up load itself is the one of the quasi-static model at 0.4 m/s, 60 rpm
    ref = td.solve(prep, operation="trip_out", bit_depth_m=res["bit_depth_m"][-1], axial_velocity_m_per_s=0.4,
                   rpm=60.0, profiles=False)
    assert res["hookload_N"][-1] == pytest.approx(ref.hookload_N, rel=2e-3)


@pytest.mark.integration
def test_parameter_overrides_reach_the_fmus(fmu_dir, tmp_path):
    # friction_factor 0 in [cosim.torque_drag]: no friction, so the hookload is about w TVD whatever the
    # motion (exactly: torquedrag.solve at mu = 0; the stiff string's bending terms change it by < 1e-4)
    p = _scenario(tmp_path, """[cosim]
dt_s = 0.1
[cosim.torque_drag]
friction_factor = 0.0
string_dynamics = "quasi_static"
[cosim.top_drive]
max_torque_Nm = 30000.0
[[cosim.schedule]]
duration_s = 1.0
block_velocity_m_per_s = 0.2
rpm = 0.0
""")
    from torquedrag.cosim.master import CosimObserver

    class Seen(CosimObserver):
        def start(self, info):
            self.info = info

    seen = Seen()
    res = _run(p, fmu_dir, observer=seen)
    params = seen.info.parameters
    assert params["TopDrive"]["max_torque_Nm"] == 30000.0 and params["TorqueDrag"]["friction_factor"] == 0.0
    assert params["TorqueDrag"]["scenario_file"] == str(p.resolve())    # the master points the FMU at the file
    ref = td.solve(td.prepare(td.load_scenario(p)), operation="trip_out", friction=0.0,
                   bit_depth_m=res["bit_depth_m"][-1], axial_velocity_m_per_s=res["block_velocity_m_per_s"][-2],
                   rpm=0.0, profiles=False)
    assert res["hookload_N"][-1] == pytest.approx(ref.hookload_N, rel=1e-9)
    # hand: 310.79 N/m x 4000 m TVD = 1243.16 kN with no friction
    assert res["hookload_N"][-1] == pytest.approx(310.79 * 4000.0, rel=1e-4)


@pytest.mark.integration
def test_unknown_parameter_is_an_input_error(fmu_dir, tmp_path):
    p = _scenario(tmp_path, """[cosim]
[cosim.drawworks]
max_line_pul_N = 1e6
[[cosim.schedule]]
duration_s = 1.0
block_velocity_m_per_s = 0.2
rpm = 0.0
""")
    with pytest.raises(InputError) as e:
        _run(p, fmu_dir)
    assert e.value.field == "cosim.drawworks.max_line_pul_N" and "max_line_pull_N" in str(e.value)


@pytest.mark.integration
def test_trip_out_scenario_completes(fmu_dir):
    # one stand: 70 s at 0.4 m/s = 28 m by hand (less the drawworks' start-up lag, ~0.1 m), then
    # 12 m back down at 0.3 m/s; the default rig (4.45 MN, 50 kN.m) follows without a lock-up
    sc = td.load_scenario(COSIM / "trip_out.toml")
    elastic = _run(COSIM / "trip_out.toml", fmu_dir)       # the default: the elastic string
    assert elastic.summary["status"] == "completed" and not elastic.locked_up
    # the bit follows the block less the change of stretch: pick-up stretches the string
    moved = elastic["bit_depth_m"][0] - elastic["bit_depth_m"].min()
    assert 27.7 - 3.0 < moved < 28.0
    spec = load_cosim(sc)
    spec = replace(spec, torque_drag={**spec.torque_drag, "string_dynamics": "quasi_static"})
    from torquedrag.cosim.master import run_cosim

    res = run_cosim(sc, spec, fmu_dir=fmu_dir)
    s = res.summary
    assert s["locked_up"] is False and s["status"] == "completed" and "end of schedule" in s["stop_reason"]
    assert s["final_time_s"] == pytest.approx(150.0)
    pulled = s["bit_depth_start_m"] - res["bit_depth_m"].min()
    assert 27.7 < pulled <= 28.0
    assert s["bit_depth_end_m"] - res["bit_depth_m"].min() == pytest.approx(12.0, abs=0.2)
    assert s["max_surface_torque_Nm"] < 50e3                        # below the top drive's torque limit
    # the largest hookload is the steady pick-up at 0.4 m/s and 60 rpm near TD (quasi-static model)
    prep = td.prepare(td.load_scenario(COSIM / "trip_out.toml"))
    ref = td.solve(prep, operation="trip_out", bit_depth_m=prep.grid.total_md_m, axial_velocity_m_per_s=0.4,
                   rpm=60.0, profiles=False)
    assert s["max_hookload_N"] == pytest.approx(ref.hookload_N, rel=5e-3)


@pytest.mark.integration
def test_deadlock_scenario_locks_up(fmu_dir):
    # pick-up without rotation needs ~1.88 MN at TD (quasi-static demand); the drawworks gives 1.5 MN of line
    # pull. The elastic string stretches as the block rises (friction mobilises from the top). The drawworks'
    # overpull limiter (limit = line pull, band 150 kN) backs the speed reference off as the hookload passes
    # 1.35 MN, so the block stops with the hook at the limit instead of the drive saturating and the 2.2e6 kg
    # of drum and block overshooting by v sqrt(k m) (~88 kN, 1589 kN without the limiter); then it holds.
    res = _run(COSIM / "deadlock.toml", fmu_dir)
    s = res.summary
    assert s["locked_up"] is True and s["status"] == "locked_up"
    assert "drawworks stalled" in s["stop_reason"] and "+0.3 m/s command" in s["stop_reason"]
    assert s["final_time_s"] == s["lock_up_time_s"]
    assert res["drawworks_force_N"].max() <= 1.5e6 * (1 + 1e-12)
    demand = td.solve(td.load_scenario(COSIM / "deadlock.toml"), operation="trip_out", axial_velocity_m_per_s=0.3,
                      rpm=0.0, profiles=False).hookload_N
    assert demand > 1.85e6
    # the weight indicator never reads more than the rig can pull (issue 13: <= 1.02 x line pull), and the
    # limiter has brought the hook into its band (> 1.35 MN) before it stopped the block
    assert 1.35e6 < s["max_hookload_N"] <= 1.02 * 1.5e6
    stalled = res["block_velocity_m_per_s"] == 0.0
    held = res["hookload_N"][stalled][-10:]
    assert len(held) == 10
    assert np.ptp(held) < 1e-6 * held.mean()                           # a stalled string holds its load
    assert abs(s["bit_depth_end_m"] - s["bit_depth_start_m"]) < 0.1   # it did not pull the stand
    assert any("LOCK-UP" in text for _, _, text in res.events)


@pytest.mark.integration
def test_tag_bottom_and_drill_ahead_scenario(fmu_dir):
    # tag_bottom.toml: 5 m off bottom at 60 rpm, lower at 0.05 m/s: the bit tags bottom at TD (no FMU failure,
    # on_bottom = 1), then 300 s at 30 m/h: WOB = a zeta eps v / (rev/s) = 0.108 x 0.8 x 1e8 x 0.008333 = 72.0 kN
    # (Detournay & Defourny cutting law) and the hole is drilled ahead by about 2.5 m
    res = _run(COSIM / "tag_bottom.toml", fmu_dir)
    s = res.summary
    assert s["status"] == "completed" and not res.locked_up
    td_m = td.prepare(td.load_scenario(COSIM / "tag_bottom.toml")).grid.total_md_m
    on = res["on_bottom"] > 0.5
    assert not on[0] and on[-1] and s["on_bottom_end"] is True
    k_tag = int(np.argmax(on))
    assert res["bit_depth_m"][k_tag] == pytest.approx(td_m, abs=0.05)
    assert s["hole_depth_end_m"] - td_m == pytest.approx(0.008333 * 300, rel=0.15)
    assert res["weight_on_bit_N"][-1] == pytest.approx(0.10795 * 0.8 * 1e8 * 0.008333, rel=0.05)
    assert res["rop_m_per_s"][-1] == pytest.approx(0.008333, rel=0.05)


@pytest.mark.integration
@pytest.mark.parametrize("name,stick_slip", [("stick_slip", True), ("stick_slip_soft", False)])
def test_stick_slip_scenarios(fmu_dir, name, stick_slip):
    res = _run(COSIM / f"{name}.toml", fmu_dir)
    assert res.summary["status"] == "completed"
    last = res.time_s > res.time_s[-1] - 20.0
    bit, top = res["bit_rpm"][last], res["rpm"][last]
    if stick_slip:      # the bit stops and overshoots to ~2x the 30 rpm the quill holds
        assert bit.min() < 1.0 and bit.max() > 1.6 * 30 and abs(top.mean() - 30) < 2
        assert res["stick_slip_severity"][-1] > 1.5
    else:               # soft torque: the bit turns steadily
        assert np.ptp(bit) < 5.0 and res["stick_slip_severity"][-1] < 0.2


def test_buckling_pick_up_and_slack_off_through_the_fmu(built_fmus):
    # issue 13: horizontal well, bit at 3900 m off bottom, no rotation, through the built FMU (a subprocess,
    # fmpy): pull 9 m at 0.3 m/s -> the pick-up solve within 3 %; stop 5 s; slide 20 m down at 20 m/h ->
    # the slack-off solve at that depth and speed within 3 % (the quasi-static stepper kept the pick-up load)
    scen = ROOT / "scenarios" / "horizontal" / "buckling.toml"
    r = subprocess.run([sys.executable, str(ROOT / "tests" / "fmu_pickup_slackoff.py"), str(built_fmus["fmu"]),
                        str(scen)], capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stderr[-2000:]
    out = json.loads(r.stdout.strip().splitlines()[-1])
    prep = td.prepare(td.load_scenario(scen))
    up = td.solve(prep, operation="trip_out", axial_velocity_m_per_s=0.3, rpm=0.0, bit_depth_m=out["pull_depth"])
    down = td.solve(prep, operation="trip_in", axial_velocity_m_per_s=20 / 3600, rpm=0.0,
                    bit_depth_m=out["slide_depth"])
    assert out["pull_hook"] == pytest.approx(up.hookload_N, rel=0.03)
    assert out["slide_hook"] == pytest.approx(down.hookload_N, rel=0.03)
    # the bit follows the block less the change of stretch (bit depth vs block position)
    assert out["pull_depth"] == pytest.approx(3900 - 9 + out["stretch"][0] - out["stretch0"], abs=0.02)
    assert out["stretch"][0] - out["stretch0"] > 0.5                  # pick-up stretches the string ~0.73 m


@pytest.mark.integration
def test_fmu_failure_stops_cleanly_and_partial_rrd_is_readable(fmu_dir, tmp_path):
    rr = pytest.importorskip("rerun")
    from torquedrag.cosim.master import CosimFailure
    from torquedrag.viz.rerun_log import CosimRecorder

    # bit 2 m below the rotary table, pulled at 0.5 m/s: it would leave the hole after ~4 s
    p = _scenario(tmp_path, """[cosim]
dt_s = 0.1
[cosim.torque_drag]
initial_bit_depth = 2.0
[[cosim.schedule]]
duration_s = 10.0
block_velocity_m_per_s = 0.5
rpm = 0.0
""")
    rrd = tmp_path / "fail.rrd"
    with pytest.raises(CosimFailure) as e:
        _run(p, fmu_dir, observer=CosimRecorder(rrd_path=rrd))
    f = e.value
    assert f.fmu == "TorqueDrag" and f.action == "doStep"
    assert "leave the hole" in f.reason and f"t = {f.time_s:.3f} s" in str(f)
    res = f.result
    assert res.failed and res.summary["final_time_s"] == pytest.approx(f.time_s)
    # the refused step would have taken the bit above MD 0: L_k - v_k dt <= 0 at the failing point only
    L, v = res["bit_depth_m"], res["block_velocity_m_per_s"]
    assert L[-1] - v[-1] * 0.1 <= 0.0 < L[-2] - v[-2] * 0.1
    store = rr.chunk.RrdReader(str(rrd)).stream().collect()
    hook = [c for c in store.stream().to_chunks()
            if str(c.entity_path) == "/surface/hookload" and not c.is_static]
    n = sum(c.to_record_batch().num_rows for c in hook)
    assert n == len(res.time_s)
    texts = [str(x) for c in store.stream().to_chunks() if str(c.entity_path) == "/events"
             for x in c.to_record_batch().column("TextLog:text").to_pylist()]
    assert any("FAILED" in x and "TorqueDrag" in x for x in texts)
    # the instances were freed: the same FMUs run again in this process
    again = _run(COSIM / "deadlock.toml", fmu_dir)
    assert again.locked_up


# ---------------------------------------------------------------------------------------------- CLI
def _cli(*args, timeout=300):
    env = dict(os.environ, PYTHONPATH=str(SRC))
    return subprocess.run([sys.executable, "-m", "torquedrag.cli", "cosim", *map(str, args)], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=timeout)


@pytest.mark.integration
def test_cli_json_last_line(fmu_dir):
    r = _cli(COSIM / "deadlock.toml", "--json", "--fmu-dir", fmu_dir)
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout.strip().splitlines()[-1])
    for key in ("locked_up", "stop_reason", "final_time_s", "max_hookload_N", "max_surface_torque_Nm",
                "bit_depth_start_m", "bit_depth_end_m"):
        assert key in d
    assert d["locked_up"] is True and d["final_time_s"] == pytest.approx(8.3)    # elastic string (docs/cosim.md)
    assert "\r" not in r.stderr                                     # no progress bar when not a tty


@pytest.mark.integration
def test_cli_missing_fmus_one_line(tmp_path):
    r = _cli(COSIM / "trip_out.toml", "--fmu-dir", tmp_path)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "build_fmu.py" in lines[0] and "TorqueDrag.fmu" in lines[0]


@pytest.mark.integration
def test_cli_fmu_failure_exit_code(fmu_dir, tmp_path):
    p = _scenario(tmp_path, """[cosim]
[cosim.torque_drag]
initial_bit_depth = 1.0
[[cosim.schedule]]
duration_s = 5.0
block_velocity_m_per_s = 0.5
rpm = 0.0
""")
    r = _cli(p, "--json", "--fmu-dir", fmu_dir)
    assert r.returncode == 3
    d = json.loads(r.stdout.strip().splitlines()[-1])
    assert d["status"] == "failed" and "TorqueDrag failed in doStep" in d["stop_reason"]
    assert "TorqueDrag" in r.stderr.strip().splitlines()[-1]
