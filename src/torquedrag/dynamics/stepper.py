"""Time stepping of the quasi-static T&D solve: the string moves, the bit depth follows.

:class:`StringStepper` is what the TorqueDrag FMU (``fmu_src/torque_drag.py``) runs, with no
FMI in it: it holds a prepared scenario (geometry sampled once, never per step), the
parameters (friction override, model, block weight) and one state, the bit depth [m MD].

* ``outputs(a, rpm, wob, tob)`` solves the quasi-static string (Eq. 21 of the paper, one
  continuous friction law over the slip velocity, :class:`~torquedrag.solver.motion.Motion`)
  at the current bit depth and returns a frozen :class:`StepOutputs`.
* ``advance(dt, a)`` integrates dL/dt = -a (a > 0 = pulling out, so the bit moves up).
  With the input held over the step (FMI's zero-order hold) this is exact: L1 = L0 - a dt.
* ``step(dt, a, rpm, wob, tob)`` = advance, then outputs at the new depth; on any error the
  state is left as it was (atomic), so a host can retry or stop cleanly.

**Friction memory (static friction).** A quasi-static solve has no history: at standstill the
regularised Coulomb law gives no friction, so a string that stops after a pull would show its
frictionless weight at once.  A real string at rest keeps the friction of its last motion
(the hook holds the pick-up load, a string that stopped rotating keeps its trapped torque)
until it moves the other way.  The stepper therefore remembers the direction u of the last
slip velocity v = (a, omega r) faster than the memory speed v_m (default 1 cm/s) and, below
it, lets the friction law see  v_eff = v + (1 - |v|/v_m) v_m u : fully mobilised in the last
direction at rest, continuous, and reversing over a velocity band of about v_m.  Above v_m
the solve is exactly the memoryless one.  The memory is part of the FMU state.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace

from ..api import Prepared, prepare
from ..errors import InputError, SolverError, check_finite
from ..scenario import Scenario
from ..solver.core import MODELS, solve_on_grid
from ..solver.grid import td_tolerance_m
from ..solver.motion import Motion
from ..units import RPM

#: largest accepted |axial velocity| [m/s] (a fast trip is ~1 m/s; 10 m/s means a unit error)
MAX_AXIAL_SPEED_m_per_s = 10.0
#: largest accepted |rotary speed| [1/min]
MAX_RPM = 1000.0

#: operation code -> meaning (what the friction law sees, see :func:`operation_code`)
OPERATION_CODES = {
    0: "static",
    1: "pulling out",
    2: "running in",
    3: "rotating (no axial motion, e.g. off bottom)",
    4: "rotating while pulling out",
    5: "rotating while running in",
}


def operation_code(axial_velocity_m_per_s: float, rpm: float, r_ref_m: float, v_reg_m_per_s: float) -> int:
    """Classify a motion as the friction law (Eq. 20) sees it; codes in :data:`OPERATION_CODES`.

    The axial slip speed |a| and the rotary slip speed |omega| r_ref [m/s] count as motion
    when they exceed the regularisation speed v_reg (below it the regularised Coulomb law
    is in its standstill band).  ``r_ref_m`` is the contact radius of the top section.
    """
    a = float(axial_velocity_m_per_s)
    moving = abs(a) > v_reg_m_per_s
    rotating = abs(float(rpm) * RPM * r_ref_m) > v_reg_m_per_s
    if not moving:
        return 3 if rotating else 0
    if a > 0:
        return 4 if rotating else 1
    return 5 if rotating else 2


def _check_axial(where: str, a) -> float:
    """Validated axial velocity [m/s] or InputError."""
    a = check_finite(where, "axial_velocity_m_per_s", a)
    if abs(a) > MAX_AXIAL_SPEED_m_per_s:
        raise InputError(where, "axial_velocity_m_per_s", a,
                         f"expected |axial velocity| <= {MAX_AXIAL_SPEED_m_per_s:g} m/s (positive = pulling out); "
                         "check the units (m/s, not m/min or ft/h)")
    return a


def _check_inputs(where: str, a, rpm, wob, tob) -> tuple[float, float, float, float]:
    """Validated (a [m/s], rpm [1/min], WOB [N], TOB [N m]) or InputError naming the input."""
    a = _check_axial(where, a)
    rpm = check_finite(where, "rpm", rpm)
    wob = check_finite(where, "weight_on_bit_N", wob)
    tob = check_finite(where, "torque_on_bit_Nm", tob)
    if abs(rpm) > MAX_RPM:
        raise InputError(where, "rpm", rpm, f"expected |rpm| <= {MAX_RPM:g} 1/min; check the units (rev/min, not rad/s)")
    return a, rpm, wob, tob


@dataclass(frozen=True)
class StepperParams:
    """Parameters of a :class:`StringStepper`; None = the scenario's value.

    friction_factor: replaces every friction factor of the hole [1], in [0, 2].
    model: 'stiff' or 'soft'.  block_weight_N: travelling block + top drive weight [N], >= 0.
    """

    friction_factor: float | None = None
    model: str | None = None
    block_weight_N: float | None = None
    friction_memory_m_per_s: float = 0.01

    def __post_init__(self):
        w = "stepper parameters"
        vm = check_finite(w, "friction_memory_m_per_s", self.friction_memory_m_per_s)
        if not 0.0 <= vm <= 1.0:
            raise InputError(w, "friction_memory_m_per_s", vm,
                             "expected a memory speed in [0, 1] m/s (0 = no static-friction memory)")
        if self.friction_factor is not None:
            mu = check_finite(w, "friction_factor", self.friction_factor)
            if not 0.0 <= mu <= 2.0:
                raise InputError(w, "friction_factor", self.friction_factor, "expected a friction factor in [0, 2]")
        if self.model is not None and self.model not in MODELS:
            raise InputError(w, "model", self.model, f"expected one of {', '.join(MODELS)}")
        if self.block_weight_N is not None:
            bw = check_finite(w, "block_weight_N", self.block_weight_N)
            if bw < 0:
                raise InputError(w, "block_weight_N", self.block_weight_N, "expected a block weight >= 0 N")


@dataclass(frozen=True)
class StepOutputs:
    """Surface loads at one instant; SI units as named.  All floats are finite."""

    hookload_N: float
    surface_torque_Nm: float
    bit_depth_m: float
    surface_axial_force_N: float
    max_contact_force_N_per_m: float
    lock_up: bool
    lock_up_reason: str
    operation_code: int
    axial_velocity_m_per_s: float
    rpm: float
    weight_on_bit_N: float
    torque_on_bit_Nm: float
    # --- string in time (torquedrag.dynamics.elastic); the quasi-static stepper fills the rigid values
    bit_rpm: float = 0.0                   # bit speed [1/min] (quasi-static: = rpm)
    bit_velocity_m_per_s: float = 0.0      # bit axial velocity [m/s], > 0 downhole (quasi-static: = -a)
    stretch_m: float = 0.0                 # elastic elongation of the string in hole, sum F ds / EA [m]
    twist_turns: float = 0.0               # torsional wind-up of the string in hole, sum M ds / GJ [turns]
    stick_slip_severity: float = 0.0       # (max - min) / mean bit rpm over the window [1]
    on_bottom: bool = False                # the bit is on the hole bottom (rock contact)
    hole_depth_m: float = 0.0              # hole depth (TD, deepened by drilling) [m]
    rop_m_per_s: float = 0.0               # rate of penetration [m/s]

    def __post_init__(self):
        _check_step_outputs(self.__dict__)

    @classmethod
    def _from_dict(cls, values: dict) -> "StepOutputs":
        """The same frozen StepOutputs from a dict of every field, without the generated ``__init__`` (the
        elastic string's per-step path: about 3 µs less a step); the same checks as ``__post_init__``."""
        _check_step_outputs(values)
        obj = object.__new__(cls)
        obj.__dict__.update(values)
        return obj

    @property
    def operation(self) -> str:
        """Meaning of :attr:`operation_code`."""
        return OPERATION_CODES[self.operation_code]


_FINITE_OUTPUTS = ("hookload_N", "surface_torque_Nm", "bit_depth_m", "surface_axial_force_N",
                   "max_contact_force_N_per_m", "bit_rpm", "stretch_m", "twist_turns", "stick_slip_severity")


def _check_step_outputs(values: dict) -> None:
    """SolverError for a non-finite load, InputError for an unknown operation code (StepOutputs' checks)."""
    for k in _FINITE_OUTPUTS:
        v = values[k]
        if not math.isfinite(v):
            raise SolverError(f"the solve gave a non-finite {k} = {v!r}")
    if values["operation_code"] not in OPERATION_CODES:
        raise InputError("StepOutputs", "operation_code", values["operation_code"],
                         f"expected one of {sorted(OPERATION_CODES)}")


class StringStepper:
    """A drill string whose bit depth moves with the axial velocity; see the module docstring.

    ``prepared`` is reused for every solve (the grid resolution ds is fixed there and is
    independent of the time step).  ``bit_depth_m`` None = the scenario's operation bit
    depth, else TD.  The rig limits come from ``scenario.tables['rig_limits']``.
    """

    def __init__(self, prepared: Prepared, params: StepperParams = StepperParams(),
                 bit_depth_m: float | None = None):
        if not isinstance(prepared, Prepared):
            raise InputError("StringStepper", "prepared", type(prepared).__name__,
                             "expected a torquedrag.Prepared (torquedrag.prepare(scenario))")
        self._prep = prepared
        sc = prepared.scenario
        self._r_ref_m = float(sc.string.sections[-1].contact_radius_m)
        self._v_reg = float(sc.model.velocity_regularization_m_per_s)
        self._limits = dict(sc.tables.get("rig_limits", {}) or {})
        self._memory: tuple[float, float] | None = None   # unit (a, omega r) of the last slip
        self._last_physical: StepOutputs | None = None     # last outputs with finite loads and a hook >= 0
        self.set_params(params)
        if bit_depth_m is None:
            bit_depth_m = sc.operation.bit_depth_m if sc.operation.bit_depth_m is not None else self.total_depth_m
        self._depth = self._checked_depth(bit_depth_m, "bit_depth_m")

    @classmethod
    def from_scenario(cls, scenario: Scenario, *, ds_m: float | None = None, friction_factor: float | None = None,
                      model: str | None = None, block_weight_N: float | None = None,
                      bit_depth_m: float | None = None) -> "StringStepper":
        """Prepare ``scenario`` once with node spacing ``ds_m`` [m] (None: the scenario's) and wrap it."""
        if ds_m is not None:
            ds = check_finite("StringStepper", "ds_m", ds_m)
            if ds <= 0:
                raise InputError("StringStepper", "ds_m", ds_m, "expected a node spacing > 0 m")
        return cls(prepare(scenario, ds_m), StepperParams(friction_factor, model, block_weight_N), bit_depth_m)

    # ------------------------------------------------------------------ properties
    @property
    def prepared(self) -> Prepared:
        return self._prep

    @property
    def scenario(self) -> Scenario:
        return self._prep.scenario

    @property
    def params(self) -> StepperParams:
        return self._params

    @property
    def total_depth_m(self) -> float:
        """The well's total MD (TD) [m]; the bit can be anywhere in (0, TD]."""
        return self._prep.grid.total_md_m

    @property
    def node_spacing_m(self) -> float:
        """Grid node spacing [m] along MD."""
        return float(self._prep.grid.h_m)

    @property
    def bit_depth_m(self) -> float:
        """Current bit depth [m MD]."""
        return self._depth

    @property
    def model(self) -> str:
        return self._params.model or self.scenario.model.type

    @property
    def block_weight_N(self) -> float:
        bw = self._params.block_weight_N
        return float(self.scenario.block_weight_N if bw is None else bw)

    @property
    def r_ref_m(self) -> float:
        """Contact radius of the top section [m] (the paper's r1; nu = a / (omega r_ref))."""
        return self._r_ref_m

    # ------------------------------------------------------------------ state and parameters
    def set_params(self, params: StepperParams) -> None:
        """Replace the parameters (cheap: no geometry is rebuilt)."""
        if not isinstance(params, StepperParams):
            raise InputError("StringStepper", "params", type(params).__name__, "expected a StepperParams")
        hole = self.scenario.hole
        if params.friction_factor is not None:
            hole = replace(hole, friction=hole.friction.scaled_to(params.friction_factor))
        self._params, self._hole = params, hole

    @property
    def friction_memory(self) -> tuple[float, float] | None:
        """Unit direction (axial, rotary) of the last slip faster than the memory speed, or None."""
        return self._memory

    def set_friction_memory(self, direction) -> None:
        """Restore the friction memory (e.g. from a saved FMU state); None clears it."""
        if direction is None:
            self._memory = None
            return
        ua = check_finite("StringStepper", "friction_memory[0]", direction[0])
        ur = check_finite("StringStepper", "friction_memory[1]", direction[1])
        n = math.hypot(ua, ur)
        if n == 0.0:
            raise InputError("StringStepper", "friction_memory", tuple(direction), "expected a non-zero direction")
        self._memory = (ua / n, ur / n)

    def _slip(self, a: float, rpm: float) -> tuple[float, float]:
        return a, rpm * RPM * self._r_ref_m

    def effective_motion(self, a: float, rpm: float) -> tuple[float, float]:
        """(a [m/s], rpm [1/min]) the friction law sees, with the static-friction memory (module docstring)."""
        vm = self._params.friction_memory_m_per_s
        if self._memory is None or vm <= 0.0:
            return a, rpm
        va, vr = self._slip(a, rpm)
        sp = math.hypot(va, vr)
        if sp >= vm:
            return a, rpm
        k = (1.0 - sp / vm) * vm
        va += k * self._memory[0]
        vr += k * self._memory[1]
        return va, vr / (RPM * self._r_ref_m)

    def remember(self, a: float, rpm: float) -> None:
        """Update the friction memory with a slip (a [m/s], rpm [1/min]) held over a step."""
        va, vr = self._slip(a, rpm)
        sp = math.hypot(va, vr)
        if sp >= self._params.friction_memory_m_per_s and sp > 0.0:
            self._memory = (va / sp, vr / sp)

    @property
    def state(self) -> dict:
        """Everything a step depends on besides the parameters, as plain values (FMU get/set state): bit
        depth [m], friction memory (unit direction or None) and the last physical outputs (lock-up)."""
        last = self._last_physical
        return {"bit_depth_m": self._depth, "friction_memory": None if self._memory is None else list(self._memory),
                "last_physical": None if last is None else asdict(last)}

    def set_state(self, state: dict) -> None:
        """Restore :attr:`state`; every value is checked before anything changes (InputError/SolverError)."""
        depth = self._checked_depth(state["bit_depth_m"], "bit_depth_m")
        last = state["last_physical"]
        last = None if last is None else StepOutputs(**last)
        self.set_friction_memory(state["friction_memory"])   # checked; the last change
        self._depth, self._last_physical = depth, last

    def set_bit_depth(self, bit_depth_m: float) -> None:
        """Put the bit at ``bit_depth_m`` [m MD] (e.g. restoring a saved state)."""
        self._depth = self._checked_depth(bit_depth_m, "bit_depth_m")

    def _checked_depth(self, L, field: str) -> float:
        L = check_finite("StringStepper", field, L)
        td = self.total_depth_m
        if not 0.0 < L <= td + td_tolerance_m(td):  # a survey's TD is a few mm past the spline's
            raise InputError("StringStepper", field, L, f"expected a bit depth in (0, {td:.3f}] m MD (0 = surface, TD)")
        return min(L, td)

    # ------------------------------------------------------------------ physics entry points
    def operation_code(self, axial_velocity_m_per_s: float, rpm: float) -> int:
        """:func:`operation_code` with this string's reference radius and regularisation speed."""
        return operation_code(axial_velocity_m_per_s, rpm, self._r_ref_m, self._v_reg)

    def outputs(self, axial_velocity_m_per_s: float, rpm: float, weight_on_bit_N: float = 0.0,
                torque_on_bit_Nm: float = 0.0) -> StepOutputs:
        """Surface loads at the current bit depth for axial velocity a [m/s, > 0 pulling out], rpm [1/min],
        weight on bit [N] and torque on bit [N m] (boundary loads at the bit, any bit depth)."""
        return self._solve(self._depth, *_check_inputs("StringStepper.outputs", axial_velocity_m_per_s, rpm,
                                                        weight_on_bit_N, torque_on_bit_Nm))

    def advance(self, dt_s: float, axial_velocity_m_per_s: float) -> float:
        """Integrate dL/dt = -a over ``dt_s`` [s]; returns the new bit depth [m].

        Refuses (InputError, state unchanged) a step that would put the bit above MD 0
        (out of the hole) or below TD, and bad inputs (NaN, |a| > 10 m/s, dt < 0).
        """
        L = self._next_depth(dt_s, _check_axial("StringStepper.advance", axial_velocity_m_per_s))
        self._depth = L
        return L

    def step(self, dt_s: float, axial_velocity_m_per_s: float, rpm: float, weight_on_bit_N: float = 0.0,
             torque_on_bit_Nm: float = 0.0) -> StepOutputs:
        """Advance the bit over ``dt_s`` with the held inputs, then the outputs at the new depth.

        Atomic: if the inputs, the new depth or the solve fail, the bit depth is unchanged.
        """
        a, rpm, wob, tob = _check_inputs("StringStepper.step", axial_velocity_m_per_s, rpm,
                                         weight_on_bit_N, torque_on_bit_Nm)
        L = self._next_depth(dt_s, a)
        memory = self._memory
        self.remember(a, rpm)
        try:
            out = self._solve(L, a, rpm, wob, tob)
        except Exception:
            self._memory = memory
            raise
        self._depth = L
        if not out.lock_up or out.hookload_N >= 0.0:
            self._last_physical = out
        return out

    def _next_depth(self, dt_s, a: float) -> float:
        """Bit depth after ``dt_s`` at the (already validated) axial velocity ``a``."""
        where = "StringStepper.advance"
        dt = check_finite(where, "dt_s", dt_s)
        if dt < 0:
            raise InputError(where, "dt_s", dt_s, "expected a time step >= 0 s")
        L0 = self._depth
        L = L0 - a * dt
        td = self.total_depth_m
        if L <= 0.0:
            raise InputError(where, "bit_depth_m", L,
                             f"the bit would leave the hole: {L0:.3f} m - {a:g} m/s x {dt:g} s is above MD 0; "
                             "stop pulling (axial velocity <= 0) before the bit reaches the surface")
        if L > td + td_tolerance_m(td):
            raise InputError(where, "bit_depth_m", L,
                             f"the bit would go below TD = {td:.3f} m: {L0:.3f} m + {-a:g} m/s x {dt:g} s; "
                             "the well is not drilled deeper here (stop running in at TD)")
        return min(L, td)

    def _solve(self, L: float, a: float, rpm: float, wob: float, tob: float) -> StepOutputs:
        sc = self.scenario
        code = operation_code(a, rpm, self._r_ref_m, self._v_reg)
        a_eff, rpm_eff = self.effective_motion(a, rpm)
        m = Motion(axial_velocity_m_per_s=a_eff, rpm=rpm_eff, operation=OPERATION_CODES[code])
        r = solve_on_grid(self._prep.grid, sc.string, self._hole, sc.fluid, m, model=self.model, bit_depth_m=L,
                          weight_on_bit_N=wob, torque_on_bit_Nm=tob, block_weight_N=self.block_weight_N,
                          v_reg_m_per_s=self._v_reg, profiles=False, rig_limits=self._limits,
                          clearance=sc.model.clearance)
        rigid = dict(bit_rpm=rpm, bit_velocity_m_per_s=-a, hole_depth_m=self.total_depth_m)
        if r.lock_up and not (math.isfinite(r.hookload_N) and r.hookload_N >= 0.0):
            # helical lock-up (undefined loads) or a hook that would push (hookload < 0): the string cannot
            # move as commanded.  Report the lock-up as a state with the last physical loads (issue 14):
            # never NaN, never a pushing hook, no jump to the loads of some other motion.
            why = r.lock_up_reason
            last = self._last_physical
            if last is None or abs(last.bit_depth_m - L) > 1.0:
                rest = solve_on_grid(self._prep.grid, sc.string, self._hole, sc.fluid,
                                     Motion(axial_velocity_m_per_s=0.0, rpm=rpm, operation=m.operation),
                                     model=self.model, bit_depth_m=L, weight_on_bit_N=0.0, torque_on_bit_Nm=tob,
                                     block_weight_N=self.block_weight_N, v_reg_m_per_s=self._v_reg, profiles=False,
                                     rig_limits=self._limits, clearance=sc.model.clearance)
                if not math.isfinite(rest.hookload_N):
                    raise SolverError(f"{why}; no finite load even at rest")
                hook, torque = max(rest.hookload_N, 0.0), rest.surface_torque_Nm
                surf, xmax = rest.surface_axial_force_N, rest.max_contact_force_N_per_m
                shown = "loads shown for the string at rest"
            else:
                hook, torque = last.hookload_N, last.surface_torque_Nm
                surf, xmax = last.surface_axial_force_N, last.max_contact_force_N_per_m
                shown = "last physical loads shown"
            return StepOutputs(hookload_N=hook, surface_torque_Nm=torque, bit_depth_m=L, surface_axial_force_N=surf,
                               max_contact_force_N_per_m=xmax, lock_up=True, lock_up_reason=f"{why} ({shown})",
                               operation_code=code, axial_velocity_m_per_s=a, rpm=rpm, weight_on_bit_N=wob,
                               torque_on_bit_Nm=tob, **rigid)
        return StepOutputs(hookload_N=r.hookload_N, surface_torque_Nm=r.surface_torque_Nm, bit_depth_m=L,
                           surface_axial_force_N=r.surface_axial_force_N,
                           max_contact_force_N_per_m=r.max_contact_force_N_per_m, lock_up=bool(r.lock_up),
                           lock_up_reason=str(r.lock_up_reason), operation_code=code, axial_velocity_m_per_s=a,
                           rpm=rpm, weight_on_bit_N=wob, torque_on_bit_Nm=tob, **rigid)
