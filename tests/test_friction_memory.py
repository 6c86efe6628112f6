"""Static-friction memory of the moving string (dynamics.stepper): a string at rest keeps the
friction of its last motion until it moves the other way (hysteresis), continuously."""
from __future__ import annotations

import numpy as np
import pytest

import torquedrag as td
from conftest import PAPER
from torquedrag.dynamics.stepper import StepperParams, StringStepper


@pytest.fixture(scope="module")
def prep():
    return td.prepare(td.load_scenario(PAPER / "ideal.toml"))


def test_rest_keeps_pick_up_load_then_reverses_continuously(prep):
    st = StringStepper(prep, bit_depth_m=9000.0)
    up = st.step(0.1, 0.3, 0.0)                        # pulling: pick-up load
    assert up.hookload_N == pytest.approx(td.solve(prep, operation="trip_out", axial_velocity_m_per_s=0.3,
                                                   rpm=0.0, bit_depth_m=up.bit_depth_m, profiles=False).hookload_N,
                                          rel=1e-12)  # above the memory speed: exactly the memoryless solve
    rest = st.step(0.1, 0.0, 0.0)                      # stopped: the hook still holds the pick-up load
    static = td.solve(prep, operation="rotate", rpm=1e-9, bit_depth_m=rest.bit_depth_m, profiles=False).hookload_N
    # at rest the law sees the memory speed (1 cm/s) in the last direction: exactly the 1 cm/s pick-up,
    # which the 1 mm/s regularisation puts 0.5 % of the friction below the 0.3 m/s pick-up
    creep = td.solve(prep, operation="trip_out", axial_velocity_m_per_s=0.01, rpm=0.0, bit_depth_m=rest.bit_depth_m,
                     profiles=False).hookload_N
    assert rest.hookload_N == pytest.approx(creep, rel=1e-12)
    assert rest.hookload_N == pytest.approx(up.hookload_N, rel=3e-3)
    assert rest.hookload_N > static + 5e5
    # lowering slowly through the memory band (1 cm/s): the load falls monotonically and continuously
    # from pick-up to slack-off; the friction reverses where v_eff = v_m - 2|a| = 0 (a = -5 mm/s), as
    # sharply as the underlying regularised law (over ~ the 1 mm/s regularisation speed)
    speeds = np.linspace(0.0, -0.02, 801)
    loads = [st.outputs(a, 0.0).hookload_N for a in speeds]
    assert all(b <= a + 1e-6 for a, b in zip(loads, loads[1:]))
    assert max(abs(np.diff(loads))) < 0.1 * (loads[0] - loads[-1])
    mid = loads[int(np.argmin(abs(speeds + 0.005)))]
    assert abs(mid - 0.5 * (loads[0] + loads[-1])) < 0.05 * (loads[0] - loads[-1])
    down = td.solve(prep, operation="trip_in", axial_velocity_m_per_s=0.02, rpm=0.0, bit_depth_m=rest.bit_depth_m,
                    profiles=False).hookload_N
    assert loads[-1] == pytest.approx(down, rel=1e-12)


def test_trapped_torque_after_rotation_stops(prep):
    st = StringStepper(prep, bit_depth_m=9000.0)
    turning = st.step(0.1, 0.0, 60.0)
    stopped = st.step(0.1, 0.0, 0.0)
    # at rest: the rotation at the memory speed, omega r = 1 cm/s (0.5 % below full mobilisation)
    rpm_m = 0.01 / st.r_ref_m / (2 * np.pi / 60)
    creep = td.solve(prep, operation="rotate", rpm=rpm_m, bit_depth_m=stopped.bit_depth_m, profiles=False)
    assert stopped.surface_torque_Nm == pytest.approx(creep.surface_torque_Nm, rel=1e-9)
    assert stopped.surface_torque_Nm == pytest.approx(turning.surface_torque_Nm, rel=1e-2)
    assert stopped.hookload_N == pytest.approx(turning.hookload_N, rel=1e-6)


def test_memory_off_and_state_round_trip(prep):
    off = StringStepper(prep, StepperParams(friction_memory_m_per_s=0.0), bit_depth_m=9000.0)
    off.step(0.1, 0.3, 0.0)
    at_rest = off.step(0.1, 0.0, 0.0).hookload_N
    static = td.solve(prep, operation="rotate", rpm=1e-9, bit_depth_m=off.bit_depth_m, profiles=False).hookload_N
    assert at_rest == pytest.approx(static, rel=1e-6)   # memoryless: the frictionless weight
    on = StringStepper(prep, bit_depth_m=9000.0)
    on.step(0.1, -0.3, 0.0)
    saved = on.friction_memory
    assert saved == pytest.approx((-1.0, 0.0))
    other = StringStepper(prep, bit_depth_m=9000.0)
    other.set_bit_depth(on.bit_depth_m)
    other.set_friction_memory(saved)
    assert other.outputs(0.0, 0.0).hookload_N == pytest.approx(on.outputs(0.0, 0.0).hookload_N, rel=1e-12)
    with pytest.raises(td.InputError, match="friction_memory"):
        StepperParams(friction_memory_m_per_s=-1.0)
