"""Analytic tests of the rig dynamics (torquedrag.rig): drawworks and top drive.

Every expected number is a closed-form response of the model's ODE in the regime under test
(linear loop, constant-force ramp, power-limited equilibrium) or a hand calculation in the
comments, never the code's own output.
"""
from __future__ import annotations

import cmath
import math
from dataclasses import replace

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from torquedrag.errors import InputError
from torquedrag.rig import (
    LIGHT_DRAWWORKS,
    LIGHT_TOP_DRIVE,
    DrawworksParams,
    DrawworksState,
    TopDriveParams,
    TopDriveState,
    drawworks,
    reflected_inertia_kgm2,
    reflected_mass_kg,
    topdrive,
)
from torquedrag.units import RPM


def run_dw(params, state, schedule, dt):
    """Run ``schedule`` = [(duration_s, v_cmd, hookload_N), ...]; return [(t, state), ...] after each step."""
    out, t = [], 0.0
    k = 0
    for duration, cmd, load in schedule:
        for _ in range(round(duration / dt)):
            state = drawworks.step(params, state, cmd, load, dt)
            k += 1
            t = k * dt
            out.append((t, state))
    return out


def run_td(params, state, schedule, dt):
    """Run ``schedule`` = [(duration_s, speed_cmd_rad_s, load_Nm), ...]; return [(t, state), ...]."""
    out, k = [], 0
    for duration, cmd, load in schedule:
        for _ in range(round(duration / dt)):
            state = topdrive.step(params, state, cmd, load, dt)
            k += 1
            out.append((k * dt, state))
    return out


def pi_step_response(a, b, t):
    """Unit-step response of (a s + b) / (s^2 + a s + b): the PI speed loop J w' = kp e + I, I' = kp/Ti e
    with a = kp/J, b = kp/(J Ti). Partial fractions of (a s + b) / (s (s - p1)(s - p2))."""
    disc = cmath.sqrt(a * a - 4.0 * b)
    p1, p2 = (-a + disc) / 2.0, (-a - disc) / 2.0
    if abs(p1 - p2) < 1e-9 * abs(p1):          # repeated root -w: 1 - e^{-wt} + w t e^{-wt}
        w = -p1.real
        return 1.0 - math.exp(-w * t) + w * t * math.exp(-w * t)
    y = 1.0 + (a * p1 + b) * cmath.exp(p1 * t) / (p1 * (p1 - p2)) + (a * p2 + b) * cmath.exp(p2 * t) / (p2 * (p2 - p1))
    return y.real


# ============================================================================ drawworks: parameters

def test_reflected_mass_hand_calculation():
    # (J_drum + J_motor i^2) (n / r)^2 + m = (2000 + 40 * 25) * (12 / 0.45)^2 + 40000
    #   = 3000 * 711.111 + 40000 = 2 173 333.3 kg
    m = reflected_mass_kg(drum_inertia_kgm2=2000.0, drum_radius_m=0.45, lines_strung=12,
                          motor_inertia_kgm2=40.0, gear_ratio=5.0, moving_mass_kg=40e3)
    assert m == pytest.approx(2_173_333.333, rel=1e-9)
    # the documented default is that estimate rounded to 2 significant figures
    assert DrawworksParams().equivalent_mass_kg == pytest.approx(m, rel=0.02)
    # light rig: (600 + 10 * 25) * (8 / 0.35)^2 + 20000 = 850 * 522.449 + 20000 = 464 081.6 kg
    m_light = reflected_mass_kg(drum_inertia_kgm2=600.0, drum_radius_m=0.35, lines_strung=8,
                                motor_inertia_kgm2=10.0, gear_ratio=5.0, moving_mass_kg=20e3)
    assert m_light == pytest.approx(464_081.6, rel=1e-6)
    assert LIGHT_DRAWWORKS.equivalent_mass_kg == pytest.approx(m_light, rel=0.01)


def test_default_limits_match_their_documented_origin():
    p = DrawworksParams()
    # 1,000,000 lbf rating = 4.448 MN; 12 lines x 460 kN x block-and-tackle efficiency (1 - K^n)/(n (1 - K))
    assert p.max_line_pull_N == pytest.approx(1e6 * 4.4482216, rel=0.01)
    k, n = 0.96, 12
    efficiency = (1 - k ** n) / (n * (1 - k))            # = 0.8068
    assert p.max_line_pull_N == pytest.approx(n * 460e3 * efficiency, rel=0.01)
    # 2000 hp x 745.7 W/hp x 0.8 = 1.193 MW
    assert p.max_power_W == pytest.approx(2000 * 745.7 * 0.8, rel=0.01)


@pytest.mark.parametrize("field,value", [
    ("equivalent_mass_kg", 0.0), ("equivalent_mass_kg", float("nan")), ("max_line_pull_N", -1.0),
    ("max_power_W", float("inf")), ("kp_N_s_per_m", 0.0), ("ti_s", -1.0), ("block_weight_N", -5.0),
    ("stall_fraction", 1.5), ("hold_speed_m_s", 2.0), ("max_substep_s", 0.0),
])
def test_drawworks_params_rejects_bad_values(field, value):
    with pytest.raises(InputError) as err:
        DrawworksParams(**{field: value})
    assert err.value.field == field


def test_reflected_mass_rejects_bad_lines():
    with pytest.raises(InputError) as err:
        reflected_mass_kg(drum_inertia_kgm2=1.0, drum_radius_m=0.4, lines_strung=0)
    assert err.value.field == "lines_strung"


def test_drawworks_step_rejects_nan_and_negative_dt():
    p, s = DrawworksParams(), DrawworksState()
    with pytest.raises(InputError, match="hookload_N"):
        drawworks.step(p, s, 0.5, float("nan"), 0.1)
    with pytest.raises(InputError, match="velocity_cmd_m_s"):
        drawworks.step(p, s, float("inf"), 1e6, 0.1)
    with pytest.raises(InputError, match="dt_s"):
        drawworks.step(p, s, 0.5, 1e6, -0.1)


def test_drawworks_state_rejects_braked_and_moving():
    with pytest.raises(InputError, match="block_velocity_m_s"):
        DrawworksState(block_velocity_m_s=0.3, brake_engaged=True)


# ============================================================================ drawworks: responses

def test_p_only_loop_is_first_order_with_feed_forward():
    # ti = 0: m v' = kp (r - v) (feed-forward cancels W)  ->  v = r (1 - e^{-t/tau}), tau = m / kp,
    # x = r (t - tau (1 - e^{-t/tau})). r = 0.2 m/s, W = 1 MN: F <= 1 + 8.8 * 0.2 = 2.76 MN < F_max and
    # F v <= 0.22 MW < P_max, so nothing saturates.
    p = DrawworksParams()
    assert p.ti_s == 0.0
    r, tau = 0.2, p.equivalent_mass_kg / p.kp_N_s_per_m
    for t, s in run_dw(p, DrawworksState(), [(3.0, r, 1e6)], 0.1):
        assert s.block_velocity_m_s == pytest.approx(r * (1 - math.exp(-t / tau)), rel=1e-7, abs=1e-12)
        assert s.block_position_m == pytest.approx(r * (t - tau * (1 - math.exp(-t / tau))), rel=1e-7, abs=1e-12)
        assert not s.brake_engaged and not s.stalled


def test_pi_loop_is_critically_damped_second_order():
    # ti = 1 s, kp = 4 m: v/r = (a s + b)/(s^2 + a s + b) with a = 4, b = 4 (omega_n = 2, zeta = 1)
    # -> v = r (1 - e^{-2t} + 2 t e^{-2t}); r = 0.1 m/s keeps F and F v far from the limits.
    p = replace(DrawworksParams(), ti_s=1.0)
    r = 0.1
    a = p.kp_N_s_per_m / p.equivalent_mass_kg
    b = a / p.ti_s
    for t, s in run_dw(p, DrawworksState(), [(6.0, r, 1.5e6)], 0.1):
        assert s.block_velocity_m_s == pytest.approx(r * pi_step_response(a, b, t), rel=1e-6, abs=1e-10)
    # overshoot of the PI zero: 1 + e^{-2} at t = 2/omega_n = 1 s
    assert run_dw(p, DrawworksState(), [(1.0, r, 1.5e6)], 0.1)[-1][1].block_velocity_m_s == pytest.approx(
        r * (1 + math.exp(-2.0)), rel=1e-6)


def test_line_pull_limited_acceleration_is_a_linear_ramp():
    # power limit out of the way: a = (F_max - W) / m = (4.45 - 2.0) / 2.2 = 1.11364 m/s^2, exactly
    # linear while kp (r - v) > F_max - W, i.e. v < 1.5 - 2.45/8.8 = 1.222 m/s  (t < 1.097 s).
    p = replace(DrawworksParams(), max_power_W=1e9)
    w = 2e6
    acc = (p.max_line_pull_N - w) / p.equivalent_mass_kg
    for t, s in run_dw(p, DrawworksState(), [(1.0, 1.5, w)], 0.1):
        assert s.block_velocity_m_s == pytest.approx(acc * t, rel=1e-12)
        assert s.block_position_m == pytest.approx(0.5 * acc * t * t, rel=1e-12)
        assert s.motor_force_N == pytest.approx(p.max_line_pull_N, rel=1e-12)


def test_default_rig_starts_line_pull_limited():
    # defaults: line pull limits until v = P/F_max = 1.2/4.45 = 0.27 m/s; after 0.1 s, v = 0.1114 m/s
    p = DrawworksParams()
    s = drawworks.step(p, DrawworksState(), 1.0, 2e6, 0.1)
    assert s.block_velocity_m_s == pytest.approx((4.45e6 - 2e6) / 2.2e6 * 0.1, rel=1e-12)


@settings(max_examples=15, deadline=None)
@given(hookload=st.floats(0.9e6, 4.4e6))
def test_power_limited_steady_hoisting_speed(hookload):
    # steady state of m v' = P/v - W is v = P/W (< max speed 1.5 m/s for W > 0.8 MN); F = W, F v = P
    # (overpull limiter off: its band, 4.0-4.45 MN, would slow the block below P/W)
    p = DrawworksParams(overpull_limiter=False)
    s = run_dw(p, DrawworksState(), [(60.0, 1.5, hookload)], 0.1)[-1][1]
    assert s.block_velocity_m_s == pytest.approx(p.max_power_W / hookload, rel=1e-6)
    assert s.motor_force_N == pytest.approx(hookload, rel=1e-6)
    assert s.motor_power_W == pytest.approx(p.max_power_W, rel=1e-6)
    assert not s.stalled


def test_overload_from_rest_stalls_and_holds():
    # W = 5 MN > F_max = 4.45 MN: the brake never releases, no motion, stalled = 1
    p = DrawworksParams()
    for _, s in run_dw(p, DrawworksState(block_position_m=12.0), [(5.0, 1.0, 5e6)], 0.1):
        assert s.block_velocity_m_s == 0.0 and s.block_position_m == 12.0
        assert s.brake_engaged and s.stalled and s.motor_force_N == 0.0


def test_overload_while_hoisting_decelerates_then_holds_without_free_fall():
    # moving up at 0.5 m/s, W jumps to 5 MN: a = (4.45 - 5) / 2.2 = -0.25 m/s^2 (power limit off),
    # v = 0.5 - 0.25 t, x = 0.5 t - 0.125 t^2 until t = 2 s, then held at x = 0.5 m by the brake.
    # Overpull limiter off (the drive's force limit alone; with it, see test_overpull_limiter_*).
    p = replace(DrawworksParams(), max_power_W=1e9, overpull_limiter=False)
    s0 = DrawworksState(block_velocity_m_s=0.5, brake_engaged=False)
    for t, s in run_dw(p, s0, [(4.0, 1.0, 5e6)], 0.1):
        if t < 1.95:
            assert s.block_velocity_m_s == pytest.approx(0.5 - 0.25 * t, rel=1e-12)
            assert s.block_position_m == pytest.approx(0.5 * t - 0.125 * t * t, rel=1e-12)
        if t > 2.05:
            assert s.block_velocity_m_s == 0.0 and s.brake_engaged and s.stalled
            assert s.block_position_m == pytest.approx(0.5, abs=1e-9)
        assert s.block_velocity_m_s >= 0.0


def test_lowering_with_overload_brakes_at_once():
    # moving down with W > F_max the drive cannot retard the load: brake, no free fall, stalled
    p = DrawworksParams()
    s0 = DrawworksState(block_velocity_m_s=-0.5, block_position_m=3.0, brake_engaged=False)
    for _, s in run_dw(p, s0, [(2.0, -0.5, 5e6)], 0.1):
        assert s.block_velocity_m_s == 0.0 and s.block_position_m == 3.0 and s.brake_engaged and s.stalled


def test_lowering_regenerates_and_is_not_power_limited():
    # lowering at 1 m/s with W = 3 MN: F = W holds the load, F v = -3 MW (regeneration) although
    # P_max = 1.2 MW: only the line pull limits lowering.
    p = DrawworksParams()
    s = run_dw(p, DrawworksState(), [(20.0, -1.0, 3e6)], 0.1)[-1][1]
    assert s.block_velocity_m_s == pytest.approx(-1.0, rel=1e-9)
    assert s.motor_force_N == pytest.approx(3e6, rel=1e-9)
    assert s.motor_power_W == pytest.approx(-3e6, rel=1e-9)
    assert s.block_position_m < -15.0 and not s.stalled


def test_stop_command_decelerates_then_sets_the_brake():
    # from 1 m/s (W = 1 MN, ti = 0) command 0: F = max(W - kp v, -F_max).
    # Phase 1, F = -F_max: a1 = (4.45 + 1) / 2.2 = 2.4773 m/s^2 until v1 = (F_max + W)/kp = 0.6193 m/s,
    #   distance d1 = (1 - v1^2) / (2 a1).
    # Phase 2, v = v1 e^{-t/tau}, tau = 0.25 s, until v = hold = 0.01 m/s: distance tau (v1 - 0.01).
    p = DrawworksParams()
    w = 1e6
    a1 = (p.max_line_pull_N + w) / p.equivalent_mass_kg
    v1 = (p.max_line_pull_N + w) / p.kp_N_s_per_m
    tau = p.equivalent_mass_kg / p.kp_N_s_per_m
    d = (1 - v1 ** 2) / (2 * a1) + tau * (v1 - p.hold_speed_m_s)
    s0 = DrawworksState(block_velocity_m_s=1.0, brake_engaged=False)
    trace = run_dw(p, s0, [(4.0, 0.0, w)], 0.1)
    s = trace[-1][1]
    assert s.brake_engaged and s.block_velocity_m_s == 0.0 and not s.stalled
    # the brake sets within one 5 ms sub-step of the analytic instant: |error| <= 0.01 m/s x 5 ms
    assert s.block_position_m == pytest.approx(d, abs=1e-4)
    assert trace[-10][1].block_position_m == s.block_position_m       # held


def test_zero_step_updates_outputs_only():
    p = DrawworksParams()
    s = drawworks.step(p, DrawworksState(), 1.0, 5e6, 0.0)
    assert s.block_velocity_m_s == 0.0 and s.brake_engaged and s.stalled


DW_SCHEDULE = [(3.0, 1.0, 1.5e6), (2.0, 0.0, 1.5e6), (3.0, -0.8, 1.2e6), (1.0, 0.6, 4.0e6), (2.0, 0.6, 5.0e6),
               (2.0, -1.2, 0.8e6)]


def test_drawworks_trajectory_does_not_depend_on_dt():
    p = DrawworksParams()
    fine = {round(t, 6): s for t, s in run_dw(p, DrawworksState(), DW_SCHEDULE, 0.01)}
    # multiples of the 5 ms sub-step give the same grid; 0.0125 s -> 3 sub-steps of 4.17 ms, which only
    # moves the switching instants (saturation, brake) within one sub-step
    for dt, tol in ((0.1, 1e-9), (0.025, 1e-9), (0.0125, 2e-4)):
        for t, s in run_dw(p, DrawworksState(), DW_SCHEDULE, dt):
            f = fine.get(round(t, 6))
            if f is None:
                continue
            assert s.block_velocity_m_s == pytest.approx(f.block_velocity_m_s, abs=tol)
            assert s.block_position_m == pytest.approx(f.block_position_m, abs=tol)
            assert s.brake_engaged == f.brake_engaged or tol > 1e-6


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(st.floats(0.2, 3.0), st.floats(-2.0, 2.0), st.floats(0.0, 6e6)), min_size=1, max_size=5))
def test_drawworks_limits_always_hold(schedule):
    p = DrawworksParams()
    prev = DrawworksState()
    for _, s in run_dw(p, prev, [(round(d, 1) or 0.1, c, w) for d, c, w in schedule], 0.1):
        assert abs(s.motor_force_N) <= p.max_line_pull_N * (1 + 1e-12)
        if s.motor_power_W > 0:                                  # motoring only
            assert s.motor_power_W <= p.max_power_W * (1 + 1e-9)
        assert abs(s.block_velocity_m_s) <= p.max_speed_m_s * (1 + 1e-9)
        assert not s.brake_engaged or s.block_velocity_m_s == 0.0
    # no free fall: with W > F_max throughout, the block never moves down
    for _, s in run_dw(p, DrawworksState(), [(1.0, -1.0, 5e6), (1.0, 1.0, 4.6e6)], 0.1):
        assert s.block_velocity_m_s == 0.0


def run_spring(params, v0, w0, k, t_end, dt=0.01):
    """Block hoisting at ``v0`` against a linear spring: hookload W = w0 + k x, measured every ``dt``."""
    s = DrawworksState(block_velocity_m_s=v0, brake_engaged=False)
    loads, states = [], []
    for _ in range(round(t_end / dt)):
        w = w0 + k * s.block_position_m
        s = drawworks.step(params, s, v0, w, dt)
        loads.append(w0 + k * s.block_position_m)
        states.append(s)
    return loads, states


def test_drive_force_limit_alone_overshoots_by_v_sqrt_km():
    # Limiter off, P + feed-forward loop tracks v0 = 0.3 m/s with F = W until W reaches F_max = 1.5 MN;
    # then F = F_max and m x'' = -k x: the block stops after v0 sqrt(m/k), the hook peaks at
    # F_max + v0 sqrt(k m) = 1.5 MN + 0.3 sqrt(2.6e5 x 2.2e6) = 1.5 MN + 226.9 kN (harmonic, closed form).
    p = DrawworksParams(max_line_pull_N=1.5e6, max_power_W=1e9, overpull_limiter=False)
    k, v0 = 2.6e5, 0.3
    loads, states = run_spring(p, v0, 1.3e6, k, 12.0)
    over = max(loads) - p.max_line_pull_N
    assert over == pytest.approx(v0 * math.sqrt(k * p.equivalent_mass_kg), rel=0.10)
    assert states[-1].stalled and states[-1].brake_engaged


@pytest.mark.parametrize("k", [2.6e5, 4.8e5])
def test_overpull_limiter_stops_the_block_inside_the_band(k):
    # Limiter on (limit = line pull 1.5 MN, band B = 150 kN): the same block and spring stop with the hook
    # at or below the limit and inside the band; no drive saturation. The largest k is the design rule's
    # edge, B = 4 k v0 (tau + dt) with tau = m/kp = 0.25 s, dt = 0.01 s: k = 150e3 / (4 x 0.3 x 0.26) = 4.8e5.
    p = DrawworksParams(max_line_pull_N=1.5e6, max_power_W=1e9)
    assert p.overpull_limit_effective_N == 1.5e6 and p.overpull_band_N == pytest.approx(1.5e5)
    v0 = 0.3
    loads, states = run_spring(p, v0, 1.2e6, k, 20.0)
    assert max(loads) <= 1.5e6
    assert loads[-1] >= 1.5e6 - 1.5e5 * p.hold_speed_m_s / v0 * 1.01   # brake sets where v_ref = hold speed
    end = states[-1]
    assert end.block_velocity_m_s == 0.0 and end.brake_engaged and end.stalled
    assert all(abs(s.motor_force_N) < 1.5e6 for s in states)          # the drive never saturates


def test_overpull_limiter_does_not_touch_lowering_or_light_loads():
    p = DrawworksParams()
    # lowering with the hook above the limit: not limited (only the line pull limits lowering)
    s = run_dw(p, DrawworksState(), [(10.0, -0.5, 4.44e6)], 0.1)[-1][1]
    assert s.block_velocity_m_s == pytest.approx(-0.5, rel=1e-9)
    # below the band (W < 0.9 x 4.45 MN): same trajectory as with the limiter off
    off = replace(p, overpull_limiter=False)
    a = run_dw(p, DrawworksState(), [(10.0, 0.3, 3.9e6)], 0.1)
    b = run_dw(off, DrawworksState(), [(10.0, 0.3, 3.9e6)], 0.1)
    assert [s for _, s in a] == [s for _, s in b]
    # inside the band at constant load: v = v_cmd (W_lim - W) / B = 0.3 x (4.45 - 4.2) / 0.445
    s = run_dw(p, DrawworksState(), [(20.0, 0.3, 4.2e6)], 0.1)[-1][1]
    assert s.block_velocity_m_s == pytest.approx(0.3 * 0.25 / 0.445, rel=1e-9) and not s.stalled
    # from rest in the upper half of the band (s = 0.34 < 0.5, restart hysteresis): held, stalled
    s = run_dw(p, DrawworksState(), [(5.0, 0.3, 4.3e6)], 0.1)[-1][1]
    assert s.block_velocity_m_s == 0.0 and s.brake_engaged and s.stalled
    # explicit limit below the line pull
    p2 = DrawworksParams(overpull_limit_N=3e6)
    assert p2.overpull_band_N == pytest.approx(3e5)
    s = run_dw(p2, DrawworksState(), [(5.0, 0.3, 3.0e6)], 0.1)[-1][1]
    assert s.block_velocity_m_s == 0.0 and s.brake_engaged and s.stalled


@pytest.mark.parametrize("field,value", [("overpull_limit_N", -1.0), ("overpull_band_fraction", 0.0),
                                         ("overpull_band_fraction", 1.0), ("overpull_limiter", "yes")])
def test_overpull_parameters_are_checked(field, value):
    with pytest.raises(InputError) as e:
        DrawworksParams(**{field: value})
    assert e.value.field == field


# ============================================================================ top drive

def test_reflected_inertia_hand_calculation():
    # J_motor i^2 + J_quill = 10 * 10.5^2 + 100 = 1202.5; light: 4 * 11.5^2 + 70 = 599
    j = reflected_inertia_kgm2(motor_inertia_kgm2=10.0, gear_ratio=10.5, quill_inertia_kgm2=100.0)
    assert j == pytest.approx(1202.5, rel=1e-12)
    assert TopDriveParams().inertia_kgm2 == pytest.approx(j, rel=0.01)
    j_light = reflected_inertia_kgm2(motor_inertia_kgm2=4.0, gear_ratio=11.5, quill_inertia_kgm2=70.0)
    assert j_light == pytest.approx(599.0, rel=1e-12)
    assert LIGHT_TOP_DRIVE.inertia_kgm2 == pytest.approx(j_light, rel=0.01)


def test_top_drive_default_tuning_is_critically_damped():
    # kp = 2 zeta omega_n J, Ti = 2 zeta / omega_n with omega_n = 4 rad/s, zeta = 1
    p = TopDriveParams()
    assert p.kp_Nm_s_per_rad == pytest.approx(2 * 1 * 4 * p.inertia_kgm2)
    assert p.ti_s == pytest.approx(2 * 1 / 4)
    # power limit: 800 hp = 596.6 kW; full torque up to P/T = 12 rad/s = 114.6 rpm
    assert p.max_power_W == pytest.approx(800 * 745.7, rel=0.01)


@pytest.mark.parametrize("field,value", [
    ("inertia_kgm2", 0.0), ("max_torque_Nm", float("nan")), ("max_power_W", -1.0), ("kp_Nm_s_per_rad", -3.0),
    ("ti_s", float("-inf")), ("stall_fraction", 0.0), ("max_speed_rad_s", 0.0),
])
def test_top_drive_params_rejects_bad_values(field, value):
    with pytest.raises(InputError) as err:
        TopDriveParams(**{field: value})
    assert err.value.field == field


def test_top_drive_step_rejects_nan():
    with pytest.raises(InputError, match="load_torque_Nm"):
        topdrive.step(TopDriveParams(), TopDriveState(), 5.0, float("nan"), 0.1)
    with pytest.raises(InputError, match="speed_cmd_rad_s"):
        topdrive.step(TopDriveParams(), TopDriveState(), float("nan"), 0.0, 0.1)


@pytest.mark.parametrize("zeta", [0.5, 1.0, 2.0])
def test_pi_step_response_matches_closed_form(zeta):
    # no load, no saturation: step of 2 rad/s (19 rpm) -> kp * 2 <= 38 kN m < T_max; omega_n = 4 rad/s
    # kp = 2 zeta omega_n J, Ti = 2 zeta / omega_n -> a = kp/J = 2 zeta omega_n, b = omega_n^2
    omega_n, r = 4.0, 2.0
    base = TopDriveParams()
    kp = 2 * zeta * omega_n * base.inertia_kgm2
    p = replace(base, kp_Nm_s_per_rad=kp, ti_s=2 * zeta / omega_n)
    a, b = 2 * zeta * omega_n, omega_n ** 2
    for t, s in run_td(p, TopDriveState(), [(5.0, r, 0.0)], 0.1):
        assert s.speed_rad_s == pytest.approx(r * pi_step_response(a, b, t), rel=1e-6, abs=1e-9)
        assert abs(s.motor_torque_Nm) < p.max_torque_Nm and not s.stalled


def test_p_only_step_response_is_first_order():
    # Ti = 0: J w' = kp (r - w) -> w = r (1 - e^{-kp t / J}); kp r = 9600 * 2 = 19.2 kN m < T_max
    p = replace(TopDriveParams(), ti_s=0.0)
    r = 2.0
    for t, s in run_td(p, TopDriveState(), [(2.0, r, 0.0)], 0.1):
        assert s.speed_rad_s == pytest.approx(r * (1 - math.exp(-p.kp_Nm_s_per_rad * t / p.inertia_kgm2)), rel=1e-7)


def test_torque_limited_acceleration_is_a_linear_ramp():
    # 200 rpm commanded against 20 kN m: T = T_max while kp (r - w) > T_max and w < P/T_max = 12 rad/s,
    # so w = (T_max - T_L) / J t = 25 t rad/s up to t = 0.48 s.
    p = TopDriveParams()
    t_load = 20e3
    acc = (p.max_torque_Nm - t_load) / p.inertia_kgm2
    for t, s in run_td(p, TopDriveState(), [(0.4, 200 * RPM, t_load)], 0.1):
        assert s.speed_rad_s == pytest.approx(acc * t, rel=1e-12)
        assert s.motor_torque_Nm == pytest.approx(p.max_torque_Nm, rel=1e-12)


def test_settles_at_commanded_rpm_under_load():
    # integral action: zero steady-state error; T = T_L at 120 rpm (P = 20e3 * 12.57 = 251 kW < P_max)
    p = TopDriveParams()
    s = run_td(p, TopDriveState(), [(10.0, 120 * RPM, 20e3)], 0.1)[-1][1]
    assert s.rpm == pytest.approx(120.0, rel=1e-9)
    assert s.motor_torque_Nm == pytest.approx(20e3, rel=1e-7)


def test_power_limited_steady_speed():
    # 200 rpm against 40 kN m: equilibrium P/w = T_L -> w = 600e3 / 40e3 = 15 rad/s (143.2 rpm)
    p = TopDriveParams()
    s = run_td(p, TopDriveState(), [(20.0, 200 * RPM, 40e3)], 0.1)[-1][1]
    assert s.speed_rad_s == pytest.approx(p.max_power_W / 40e3, rel=1e-7)
    assert not s.stalled


def test_stall_from_rest_when_load_exceeds_max_torque():
    # T_L = 60 kN m > T_max = 50 kN m: the friction-type load holds the quill at rest; stalled = 1
    p = TopDriveParams()
    for _, s in run_td(p, TopDriveState(), [(3.0, 120 * RPM, 60e3)], 0.1):
        assert s.speed_rad_s == 0.0 and s.stalled
        assert s.motor_torque_Nm == pytest.approx(p.max_torque_Nm)


def test_overload_while_rotating_decelerates_linearly_and_stops_without_reversing():
    # at 120 rpm with 20 kN m, the load jumps to 70 kN m: once T = T_max (and w < 12 rad/s, below the
    # power-limit corner) w' = (50 - 70) / 1200 = -16.667 rad/s^2; then held at 0, never negative.
    p = TopDriveParams()
    s0 = run_td(p, TopDriveState(), [(10.0, 120 * RPM, 20e3)], 0.1)[-1][1]
    trace = run_td(p, s0, [(3.0, 120 * RPM, 70e3)], 0.1)
    ramp = [(t, s) for t, s in trace if 0.5 < s.speed_rad_s < 6.0]
    assert len(ramp) >= 3
    (t1, s1), (t2, s2) = ramp[0], ramp[-1]
    assert (s2.speed_rad_s - s1.speed_rad_s) / (t2 - t1) == pytest.approx(-20e3 / p.inertia_kgm2, rel=1e-9)
    assert all(s.speed_rad_s >= 0.0 for _, s in trace)
    assert trace[-1][1].speed_rad_s == 0.0 and trace[-1][1].stalled
    # load back to 30 kN m < T_max: breaks away and returns to 120 rpm
    s = run_td(p, trace[-1][1], [(10.0, 120 * RPM, 30e3)], 0.1)[-1][1]
    assert s.rpm == pytest.approx(120.0, rel=1e-6) and not s.stalled


TD_SCHEDULE = [(2.0, 120 * RPM, 15e3), (2.0, 60 * RPM, 35e3), (1.5, 60 * RPM, 55e3), (2.0, 150 * RPM, 10e3),
               (2.0, -40 * RPM, 5e3), (1.0, 0.0, 0.0)]


def test_top_drive_trajectory_does_not_depend_on_dt():
    p = TopDriveParams()
    fine = {round(t, 6): s for t, s in run_td(p, TopDriveState(), TD_SCHEDULE, 0.01)}
    # multiples of the 5 ms sub-step give the same grid (identical up to rounding); another dt only
    # moves the saturation/stick switching instants within one sub-step: < 0.1 rpm here
    for dt, tol in ((0.1, 1e-9), (0.05, 1e-9), (0.0125, 0.1 * RPM)):
        for t, s in run_td(p, TopDriveState(), TD_SCHEDULE, dt):
            f = fine.get(round(t, 6))
            if f is not None:
                assert s.speed_rad_s == pytest.approx(f.speed_rad_s, abs=tol)


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(st.floats(0.2, 3.0), st.floats(-300.0, 300.0), st.floats(0.0, 80e3)), min_size=1, max_size=5))
def test_top_drive_limits_always_hold(schedule):
    p = TopDriveParams()
    for _, s in run_td(p, TopDriveState(), [(round(d, 1) or 0.1, c * RPM, tl) for d, c, tl in schedule], 0.1):
        assert abs(s.motor_torque_Nm) <= p.max_torque_Nm * (1 + 1e-12)
        assert abs(s.motor_power_W) <= p.max_power_W * (1 + 1e-9)
        assert abs(s.speed_rad_s) <= p.max_speed_rad_s * 1.2      # PI overshoot above the clipped command only


@settings(max_examples=30, deadline=None)
@given(st.lists(st.tuples(st.floats(0.2, 2.0), st.floats(-300.0, 300.0), st.floats(50e3, 90e3)), min_size=1, max_size=4))
def test_load_above_max_torque_never_drives_the_quill(schedule):
    # friction-type load |T_L| >= T_max: the speed magnitude can only fall, and never changes sign
    p = TopDriveParams()
    s0 = run_td(p, TopDriveState(), [(10.0, 100 * RPM, 20e3)], 0.1)[-1][1]
    prev = s0.speed_rad_s
    for _, s in run_td(p, s0, [(round(d, 1) or 0.1, c * RPM, tl) for d, c, tl in schedule], 0.1):
        assert 0.0 <= s.speed_rad_s <= prev + 1e-12
        prev = s.speed_rad_s


def test_top_drive_stops_and_stays_stopped_when_the_load_vanishes_at_rest():
    # A quasi-static string resists only while it turns: the torque falls to 0 at standstill.
    # Commanded to 0 rpm, the quill must come to rest and stay there (holding brake, PI integral
    # cleared) instead of being restarted by the integral that held the running torque.
    from torquedrag.rig import topdrive, TopDriveParams, TopDriveState
    from torquedrag.units import RPM

    p = TopDriveParams()
    s = TopDriveState()
    for _ in range(100):  # run up to 60 rpm against 30 kN m
        s = topdrive.step(p, s, 60 * RPM, 30e3, 0.1)
    assert abs(s.rpm - 60.0) < 0.5
    speeds = []
    for _ in range(200):  # stop: the load is 30 kN m while turning, 0 at rest
        load = 30e3 if s.speed_rad_s > 1e-6 else 0.0
        s = topdrive.step(p, s, 0.0, load, 0.1)
        speeds.append(s.rpm)
    stopped = speeds.index(0.0)
    assert all(v == 0.0 for v in speeds[stopped:])
    assert s.integrator_Nm == 0.0
