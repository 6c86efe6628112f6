"""Drawworks: time-domain hoisting dynamics of the travelling block, everything reflected to the hook.

Sign convention (same as the TorqueDrag input ``axial_velocity``): block position and velocity are
positive **up** (+ = pulling out of hole); forces on the block are positive up; ``hookload_N`` is
the downward load the hook carries (>= 0 in normal operation).

Model (one rigid degree of freedom, see docs/rig.md)::

    m_eq dv/dt = F - W,        dx/dt = v,        W = hookload_N + block_weight_N
    F_dem      = W + kp (v_ref - v) + I                      (load feed-forward + PI)
    F          = clip(F_dem, F_lo(v), F_hi(v))
    F_hi       = F_max, or min(F_max, P_max / v)   when hoisting (v > 0)
    F_lo       = -F_max, or max(-F_max, -P_max/|v|) when lowering (v < 0)
    dI/dt      = kp / Ti (v_ref - v), held while F is clipped and the error pushes further into
                 the limit (conditional-integration anti-windup)
    v_ref      = clip(cmd, +-v_max) * s(W) when hoisting, clip(cmd, +-v_max) when lowering
    s(W)       = clip((W_lim - W) / B, 0, 1)                 (overpull limiter, W_lim = overpull limit)

* Overpull (hookload) limiter, as the driller's "max hookload" setting of a drawworks drive: the
  hoisting speed reference backs off linearly over the band ``B`` below ``W_lim`` and is 0 at
  ``W_lim``, so the block stops before the drive saturates and the hook then holds the load. With
  the velocity loop's lag ``tau = m_eq / kp`` and a load rising as ``dW/dx = k`` (string stretch),
  ``e = W_lim - W`` obeys ``tau e'' + e' + (k v_cmd / B) e = 0``: W never passes ``W_lim`` if
  ``B >= 4 k v_cmd tau``; the rule used (docs/rig.md) adds the communication step ``dt`` (the
  hookload input is sampled): ``B >= 4 k v_cmd (tau + dt)``. Lowering is not limited. A block the
  limiter has stopped (brake set) starts hoisting again only once ``W`` is back in the lower half of
  the band (hysteresis: the string's damping load falls when the block stops).

* ``F`` is the force of the drive at the hook (fast-line pull x lines x efficiency, drum-motor
  torque reflected). ``F < 0`` means the motor brakes the drum's motion up or drives it down; the
  power limit applies only while motoring (``F v > 0``); lowering a load (``F > 0``, ``v < 0``)
  regenerates and is limited by the line pull only. Line slack is not modelled.
* Brake: engaged at rest; it holds any load. It sets when the command and the speed are below
  ``hold_speed_m_s``, when the block stops while the drive cannot move it in the commanded direction
  (``W >= F_max`` hoisting, ``W > F_max`` lowering), and at once when the block is moving down with
  ``W > F_max`` (no free fall). It releases when a command is given that the drive can follow; the
  integrator restarts at 0 so the drive takes the load bumplessly (``F = W``).
* ``stalled``: a command is given, the block makes less than ``stall_fraction`` of the commanded
  speed, and the drive cannot produce a net force in the commanded direction (hoisting
  ``W >= F_hi(v)``; lowering ``W > F_max``, held by the brake).

Integration: fixed sub-steps ``h = dt / ceil(dt / h_max)`` with classical RK4 (inputs held constant
over the communication step). ``h_max`` depends only on the parameters, so any ``dt`` that is a
multiple of ``h_max`` gives the same trajectory; constant-force phases (line-pull-limited
acceleration, stall deceleration) are integrated exactly.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import InputError, check_finite, check_positive

_WHERE = "DrawworksParams"


def reflected_mass_kg(*, drum_inertia_kgm2: float, drum_radius_m: float, lines_strung: int,
                      motor_inertia_kgm2: float = 0.0, gear_ratio: float = 1.0,
                      moving_mass_kg: float = 0.0) -> float:
    """Equivalent mass at the hook [kg] of the drum, motors (through the gearbox) and moving parts.

    The block moves at ``v = r * omega_drum / n`` and the motor at ``omega_m = i * omega_drum``, so the
    kinetic energy ``1/2 (J_drum + J_motor i^2) omega_drum^2 + 1/2 m v^2`` gives
    ``m_eq = (J_drum + J_motor i^2) (n / r)^2 + m_moving``.
    ``motor_inertia_kgm2`` is the total rotor inertia of all motors; ``gear_ratio`` = motor/drum speed.
    """
    w = "reflected_mass_kg"
    jd = check_positive(w, "drum_inertia_kgm2", drum_inertia_kgm2, allow_zero=True)
    r = check_positive(w, "drum_radius_m", drum_radius_m)
    jm = check_positive(w, "motor_inertia_kgm2", motor_inertia_kgm2, allow_zero=True)
    i = check_positive(w, "gear_ratio", gear_ratio)
    m = check_positive(w, "moving_mass_kg", moving_mass_kg, allow_zero=True)
    if isinstance(lines_strung, bool) or not isinstance(lines_strung, int) or lines_strung < 1:
        raise InputError(w, "lines_strung", lines_strung, "expected a whole number of lines >= 1 (e.g. 8, 10, 12)")
    return (jd + jm * i * i) * (lines_strung / r) ** 2 + m


@dataclass(frozen=True)
class DrawworksParams:
    """Drawworks parameters, all reflected to the hook (SI units).

    Defaults: a 2000 hp AC drawworks with 12 lines strung on a land rig rated 1,000,000 lbf
    (4.45 MN, "500 short-ton" class); see docs/rig.md for the derivation of each value.

    equivalent_mass_kg
        Drum, motor and moving-block inertia reflected to the hook [kg]. Default 2.2e6:
        :func:`reflected_mass_kg` with a 2000 kg m^2 drum, 2 x 20 kg m^2 motors, gear ratio 5,
        drum radius 0.45 m, 12 lines and 40 t of block/hook/top drive gives 2.17e6 kg.
    max_line_pull_N
        Line-pull limit at the hook [N]: 4.45e6 (1,000,000 lbf = 12 lines x 460 kN fast line x 0.807
        block-and-tackle efficiency ``(1 - K^n) / (n (1 - K))``, ``K`` = 0.96 per sheave).
    max_power_W
        Hoisting power limit at the hook [W]: 1.2e6 (2000 hp = 1.49 MW x 0.8 drive-train and sheave
        efficiency). Gives ~0.27 m/s at 4.45 MN and 1.2 m/s at 1 MN.
    max_speed_m_s
        Commanded speed is clipped to +-this [m/s]: 1.5 (light-load hoisting speed of such rigs).
    kp_N_s_per_m
        Proportional gain of the velocity loop [N/(m/s)]: 8.8e6 = 4 m_eq (time constant 0.25 s).
    ti_s
        Integral time [s]; 0 (default) = no integral action: P + hookload feed-forward already tracks
        a constant load without error and gives a first-order response, ``v_ref (1 - exp(-t kp/m_eq))``
        (no overshoot). With ``ti_s > 0`` the loop is second order with a zero; e.g. 1.0 s gives
        ``omega_n = 2 rad/s``, ``zeta = 1`` (13.5 % overshoot on unsaturated steps).
    block_weight_N
        Weight of travelling equipment NOT already in the ``hookload_N`` input [N]. Default 0 because
        the hookload input is defined as the whole load the drawworks holds; set it (~0.35 MN for
        block, hook and top drive of this rig class) if your hookload excludes them.
    hold_speed_m_s
        Commands and speeds below this count as "stopped" (the brake sets) [m/s]: 0.01.
    stall_fraction
        ``stalled`` needs the speed below this fraction of the command [-]: 0.05.
    max_substep_s
        Largest internal integration step [s]: 0.005 (reduced automatically for stiff settings).
    overpull_limiter
        True (default): the hoisting speed reference is scaled by ``clip((W_lim - W) / B, 0, 1)``, so
        the hookload ``W`` (incl. ``block_weight_N``) stops at ``W_lim`` instead of the drive
        saturating and the block's inertia overshooting by ``v sqrt(k m_eq)``. False: force limit only.
    overpull_limit_N
        ``W_lim`` [N]; 0 (default) = ``max_line_pull_N``.
    overpull_band_fraction
        ``B`` as a fraction of ``W_lim`` [-]: 0.1. Overshoot-free while ``B >= 4 k v_cmd (m_eq/kp + dt)``
        (k = dW/dx of the load, dt = communication step): with the defaults 445 kN covers
        k v_cmd <= 3.2e5 N/s, e.g. 0.3 m/s into 1.1e6 N/m. See docs/rig.md.
    """

    equivalent_mass_kg: float = 2.2e6
    max_line_pull_N: float = 4.45e6
    max_power_W: float = 1.2e6
    max_speed_m_s: float = 1.5
    kp_N_s_per_m: float = 8.8e6
    ti_s: float = 0.0
    block_weight_N: float = 0.0
    hold_speed_m_s: float = 0.01
    stall_fraction: float = 0.05
    max_substep_s: float = 0.005
    overpull_limiter: bool = True
    overpull_limit_N: float = 0.0
    overpull_band_fraction: float = 0.1

    def __post_init__(self):
        w = _WHERE
        if not isinstance(self.overpull_limiter, (bool, int)) or isinstance(self.overpull_limiter, float):
            raise InputError(w, "overpull_limiter", self.overpull_limiter, "expected True or False")
        object.__setattr__(self, "overpull_limiter", bool(self.overpull_limiter))
        object.__setattr__(self, "overpull_limit_N",
                           check_positive(w, "overpull_limit_N", self.overpull_limit_N, allow_zero=True))
        band = check_finite(w, "overpull_band_fraction", self.overpull_band_fraction)
        if not 0.0 < band < 1.0:
            raise InputError(w, "overpull_band_fraction", band,
                             "expected a fraction of the overpull limit in (0, 1), e.g. 0.1")
        object.__setattr__(self, "overpull_band_fraction", band)
        for name in ("equivalent_mass_kg", "max_line_pull_N", "max_power_W", "max_speed_m_s",
                     "kp_N_s_per_m", "hold_speed_m_s", "max_substep_s"):
            object.__setattr__(self, name, check_positive(w, name, getattr(self, name)))
        for name in ("ti_s", "block_weight_N"):
            object.__setattr__(self, name, check_positive(w, name, getattr(self, name), allow_zero=True))
        frac = check_finite(w, "stall_fraction", self.stall_fraction)
        if not 0.0 < frac < 1.0:
            raise InputError(w, "stall_fraction", frac, "expected a fraction of the command in (0, 1), e.g. 0.05")
        object.__setattr__(self, "stall_fraction", frac)
        if self.hold_speed_m_s >= self.max_speed_m_s:
            raise InputError(w, "hold_speed_m_s", self.hold_speed_m_s,
                             f"expected less than max_speed_m_s = {self.max_speed_m_s!r} (typically 0.01 m/s)")

    @property
    def overpull_limit_effective_N(self) -> float:
        """Hookload at which the limiter stops hoisting [N]: ``overpull_limit_N`` or, if 0, the line pull."""
        return self.overpull_limit_N if self.overpull_limit_N > 0.0 else self.max_line_pull_N

    @property
    def overpull_band_N(self) -> float:
        """Width of the limiter's band below the limit [N]."""
        return self.overpull_band_fraction * self.overpull_limit_effective_N

    @property
    def substep_s(self) -> float:
        """Internal step bound [s]: ``max_substep_s``, or 1/4 of the fastest time scale of the loop."""
        m = self.equivalent_mass_kg
        rate = self.kp_N_s_per_m / m                                   # velocity loop
        rate = max(rate, self.max_line_pull_N ** 2 / (self.max_power_W * m))  # power limit, worst at v = P/F
        if self.ti_s > 0.0:
            rate = max(rate, 1.0 / self.ti_s)
        return min(self.max_substep_s, 0.25 / rate)


#: A weaker land rig for lock-up / stall demonstrations: 750 hp drawworks, 8 lines, 300,000 lbf.
LIGHT_DRAWWORKS = DrawworksParams(
    equivalent_mass_kg=0.46e6,     # reflected_mass_kg(600 kg m^2 drum, 10 kg m^2 motor, i = 5, r = 0.35 m, 8 lines, 20 t)
    max_line_pull_N=1.34e6,        # 300,000 lbf: 8 lines x 192 kN fast line x 0.871
    max_power_W=0.45e6,            # 750 hp = 0.56 MW x 0.8
    max_speed_m_s=1.5,
    kp_N_s_per_m=1.84e6,           # 4 m_eq, same closed-loop dynamics as the default
)


@dataclass(frozen=True)
class DrawworksState:
    """Drawworks state after a step (SI, + up) and the outputs at that instant.

    ``integrator_N`` is the PI integral term; ``motor_force_N`` and ``stalled`` are outputs computed
    with the inputs of the last step (0 / False initially). The default is at rest with the brake set.
    """

    block_velocity_m_s: float = 0.0
    block_position_m: float = 0.0
    integrator_N: float = 0.0
    brake_engaged: bool = True
    motor_force_N: float = 0.0
    stalled: bool = False

    def __post_init__(self):
        w = "DrawworksState"
        for name in ("block_velocity_m_s", "block_position_m", "integrator_N", "motor_force_N"):
            object.__setattr__(self, name, check_finite(w, name, getattr(self, name)))
        object.__setattr__(self, "brake_engaged", bool(self.brake_engaged))
        object.__setattr__(self, "stalled", bool(self.stalled))
        if self.brake_engaged and self.block_velocity_m_s != 0.0:
            raise InputError(w, "block_velocity_m_s", self.block_velocity_m_s,
                             "expected 0 while brake_engaged is True (release the brake for a moving block)")

    @property
    def motor_power_W(self) -> float:
        """Drive power at the hook [W] = F v: > 0 motoring (e.g. hoisting), < 0 regenerating (e.g. lowering)."""
        return self.motor_force_N * self.block_velocity_m_s


# ---------------------------------------------------------------------------------------- internals

def _force_limits(p: DrawworksParams, v: float) -> tuple[float, float]:
    """(lowest, highest) drive force at speed v [N]: line-pull limit, power limit while motoring."""
    f_max = p.max_line_pull_N
    if v > 0.0:
        return -f_max, min(f_max, p.max_power_W / v)
    if v < 0.0:
        return max(-f_max, -p.max_power_W / -v), f_max
    return -f_max, f_max


def _force(p: DrawworksParams, v: float, integ: float, v_ref: float, load: float) -> tuple[float, float]:
    """(demanded, applied) drive force [N] of the feed-forward + PI loop."""
    demand = load + p.kp_N_s_per_m * (v_ref - v) + integ
    lo, hi = _force_limits(p, v)
    return demand, min(max(demand, lo), hi)


def _rhs(p: DrawworksParams, v: float, integ: float, v_ref: float, load: float) -> tuple[float, float]:
    """(dv/dt [m/s^2], dI/dt [N/s]) of the released drawworks."""
    demand, f = _force(p, v, integ, v_ref, load)
    err = v_ref - v
    if p.ti_s > 0.0 and not ((f < demand and err > 0.0) or (f > demand and err < 0.0)):
        d_integ = p.kp_N_s_per_m / p.ti_s * err
    else:
        d_integ = 0.0              # no integral action, or clamped against windup
    return (f - load) / p.equivalent_mass_kg, d_integ


def _can_move(p: DrawworksParams, v_ref: float, load: float) -> bool:
    """Can the drive start the block from rest in the commanded direction without free fall?"""
    if v_ref > p.hold_speed_m_s:
        return load < p.max_line_pull_N
    if v_ref < -p.hold_speed_m_s:
        return load <= p.max_line_pull_N
    return False


def _rk4(p, v, x, integ, v_ref, load, h):
    a1, b1 = _rhs(p, v, integ, v_ref, load)
    v2 = v + 0.5 * h * a1
    a2, b2 = _rhs(p, v2, integ + 0.5 * h * b1, v_ref, load)
    v3 = v + 0.5 * h * a2
    a3, b3 = _rhs(p, v3, integ + 0.5 * h * b2, v_ref, load)
    v4 = v + h * a3
    a4, b4 = _rhs(p, v4, integ + h * b3, v_ref, load)
    return (v + h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4),
            x + h / 6.0 * (v + 2.0 * v2 + 2.0 * v3 + v4),
            integ + h / 6.0 * (b1 + 2.0 * b2 + 2.0 * b3 + b4))


def _substep(p, v, x, integ, braked, v_ref, load, h, depth=0):
    """One RK4 sub-step with the brake logic; returns (v, x, integrator, brake_engaged)."""
    if braked or v == 0.0:
        if not _can_move(p, v_ref, load):
            return 0.0, x, 0.0, True
        if braked:
            integ = 0.0            # bumpless release: F = W at v = 0
    elif v < 0.0 and load > p.max_line_pull_N:
        return 0.0, x, 0.0, True   # descending load the drive cannot retard: brake, no free fall

    v_new, x_new, i_new = _rk4(p, v, x, integ, v_ref, load, h)
    if v_new * v < 0.0:
        # the block stops inside the sub-step: locate the stop by linear interpolation of v
        # (exact for a constant force), then brake or go on from rest for the rest of the sub-step
        theta = v / (v - v_new)
        x_stop = x + 0.5 * v * theta * h
        i_stop = integ + theta * (i_new - integ)
        if not _can_move(p, v_ref, load):
            return 0.0, x_stop, 0.0, True
        rest = (1.0 - theta) * h
        if depth < 2 and rest > 1e-9 * h:
            return _substep(p, 0.0, x_stop, i_stop, False, v_ref, load, rest, depth + 1)
        return 0.0, x_stop, i_stop, False
    if abs(v_ref) <= p.hold_speed_m_s and abs(v_new) <= p.hold_speed_m_s:
        return 0.0, x_new, 0.0, True
    return v_new, x_new, i_new, False


def overpull_factor(p: DrawworksParams, load: float) -> float:
    """Overpull limiter's factor on the hoisting speed reference [-]: ``clip((W_lim - W) / B, 0, 1)``; 1 if off."""
    if not p.overpull_limiter:
        return 1.0
    return min(max((p.overpull_limit_effective_N - load) / p.overpull_band_N, 0.0), 1.0)


#: the overpull limiter lets a held block start again only below this factor's hysteresis (half the band)
_RESTART_FACTOR = 0.5


def _is_stalled(p: DrawworksParams, v: float, v_ref: float, load: float, braked: bool = False) -> bool:
    if abs(v_ref) <= p.hold_speed_m_s:
        return False
    direction = 1.0 if v_ref > 0.0 else -1.0
    if v * direction >= p.stall_fraction * abs(v_ref):
        return False
    if direction > 0.0:     # the drive cannot give more, or the overpull limiter holds the block back
        f = overpull_factor(p, load)
        return load >= _force_limits(p, v)[1] or f < p.stall_fraction or (braked and f < _RESTART_FACTOR)
    return load > p.max_line_pull_N


# ---------------------------------------------------------------------------------------- public API

def step(params: DrawworksParams, state: DrawworksState, velocity_cmd_m_s: float, hookload_N: float,
         dt_s: float) -> DrawworksState:
    """Advance the drawworks by ``dt_s`` [s] with inputs held constant; return the new state.

    velocity_cmd_m_s
        Commanded block velocity [m/s], + up; clipped to +-``max_speed_m_s``.
    hookload_N
        Load carried by the hook [N], acting down; also the overpull limiter's measurement.
    dt_s
        Step [s], >= 0. ``dt_s = 0`` only recomputes the outputs for new inputs.
    """
    w = "drawworks.step"
    cmd = check_finite(w, "velocity_cmd_m_s", velocity_cmd_m_s)
    hookload = check_finite(w, "hookload_N", hookload_N)
    dt = check_positive(w, "dt_s", dt_s, allow_zero=True)
    if not isinstance(params, DrawworksParams):
        raise InputError(w, "params", type(params).__name__, "expected a DrawworksParams")
    if not isinstance(state, DrawworksState):
        raise InputError(w, "state", type(state).__name__, "expected a DrawworksState")

    v_cmd = min(max(cmd, -params.max_speed_m_s), params.max_speed_m_s)
    load = hookload + params.block_weight_N
    v_ref = v_cmd
    if v_cmd > 0.0:
        factor = overpull_factor(params, load)
        # hysteresis: a block the limiter has stopped (brake set) starts again only once the hookload is back
        # in the lower half of the band; the string's velocity-dependent load (damping, kinetic friction)
        # falls when the block stops, and restarting at once would chatter between stop and start
        v_ref = 0.0 if (state.brake_engaged and factor < _RESTART_FACTOR) else v_cmd * factor
    v, x, integ, braked = (state.block_velocity_m_s, state.block_position_m, state.integrator_N,
                           state.brake_engaged)
    n = math.ceil(dt / params.substep_s * (1.0 - 1e-12)) if dt > 0.0 else 0
    h = dt / n if n else 0.0
    for _ in range(n):
        v, x, integ, braked = _substep(params, v, x, integ, braked, v_ref, load, h)

    if braked:
        force = 0.0
    else:
        _, force = _force(params, v, integ, v_ref, load)
    return DrawworksState(block_velocity_m_s=v, block_position_m=x, integrator_N=integ,
                          brake_engaged=braked, motor_force_N=force,
                          stalled=_is_stalled(params, v, v_cmd, load, braked))
