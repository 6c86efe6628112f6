"""FMI 2.0 co-simulation adapter for the drawworks model (torquedrag.rig.drawworks); no physics here."""
from __future__ import annotations

import math
import traceback

from pythonfmu import Boolean, DefaultExperiment, Fmi2Causality, Fmi2Initial, Fmi2Slave, Fmi2Variability, Real
from pythonfmu.enums import Fmi2Status

from torquedrag.errors import InputError
from torquedrag.fmi.model_state import ModelFmuState
from torquedrag.rig import drawworks as dw

#: read by build_fmu.py (ast, no import): options of FmuBuilder.build_FMU
FMU_BUILD_OPTIONS = {"canGetAndSetFMUstate": True, "canSerializeFMUstate": True}
#: read by build_fmu.py: no scenario in resources/. The whole torquedrag package is packed all the same:
#: FMUs in one Python process share the first torquedrag imported, which must have everything; importing
#: torquedrag.rig does not import the solver, numpy or scipy (the package __init__ is lazy)
FMU_PACK = {"scenario": False}
#: read by build_fmu.py for the modelDescription (see fmu_src/torque_drag.py): outputs change only in
#: exitInitializationMode/doStep (no direct feedthrough); ranges as DrawworksParams checks them
FMI_DECLARATIONS = {
    "dependencies": {"block_velocity": [], "block_position": [], "motor_force": [], "motor_power": [],
                     "stalled": [], "brake_engaged": []},
    "ranges": {"equivalent_mass_kg": {"min": 0.0}, "max_line_pull_N": {"min": 0.0}, "max_power_W": {"min": 0.0},
               "max_speed_m_s": {"min": 0.0}, "kp_N_s_per_m": {"min": 0.0}, "ti_s": {"min": 0.0},
               "block_weight_N": {"min": 0.0}, "hold_speed_m_s": {"min": 0.0},
               "stall_fraction": {"min": 0.0, "max": 1.0}, "max_substep_s": {"min": 0.0},
               "overpull_limit_N": {"min": 0.0}, "overpull_band_fraction": {"min": 0.0, "max": 1.0}},
}

# (name, description ending with the unit): fixed parameters, mapped 1:1 onto DrawworksParams fields
_PARAMETERS = (
    ("equivalent_mass_kg", "Drum, motor and block inertia reflected to the hook [kg]"),
    ("max_line_pull_N", "Line-pull limit of the drive at the hook [N]"),
    ("max_power_W", "Motoring power limit at the hook [W]"),
    ("max_speed_m_s", "Commanded block speed is clipped to +-this [m/s]"),
    ("kp_N_s_per_m", "Proportional gain of the velocity controller [N.s/m]"),
    ("ti_s", "Integral time of the velocity controller, 0 = P + hookload feed-forward only [s]"),
    ("block_weight_N", "Travelling-equipment weight added to the hookload input [N]"),
    ("hold_speed_m_s", "Commands and speeds below this count as stopped, the brake sets [m/s]"),
    ("stall_fraction", "Stalled if the speed is below this fraction of the command [1]"),
    ("max_substep_s", "Largest internal integration step [s]"),
    ("overpull_limit_N", "Overpull limiter: hookload at which hoisting stops, 0 = max_line_pull_N [N]"),
    ("overpull_band_fraction", "Overpull limiter: hoisting speed backs off linearly over this fraction of "
                               "the limit below it [1]"),
)
#: Boolean fixed parameters, mapped 1:1 onto DrawworksParams fields
_FLAGS = (
    ("overpull_limiter", "True: the hoisting speed backs off as the hookload approaches overpull_limit_N; "
                         "False: line-pull limit only [1]"),
)


class Drawworks(ModelFmuState, Fmi2Slave):
    """Drawworks: block velocity command and hookload in, block motion, drive force and stall flag out."""

    # the FMU state: the variables plus these dataclasses (torquedrag.fmi.model_state)
    _state_type = dw.DrawworksState
    _params_type = dw.DrawworksParams

    author = "torquedrag developers"
    description = ("Drawworks hoisting dynamics reflected to the hook: velocity controller with hookload "
                   "feed-forward, overpull (hookload) limiter, line-pull and power limits, brake (no free fall), stall flag. "
                   "Block position and velocity positive up.")

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.default_experiment = DefaultExperiment(start_time=0.0, stop_time=60.0, step_size=0.1)
        defaults = dw.DrawworksParams()
        for name, _ in _PARAMETERS + _FLAGS:
            setattr(self, name, getattr(defaults, name))
        self.initial_position_m = 0.0
        self.velocity_command = 0.0
        self.hookload = 0.0
        self.block_velocity = 0.0
        self.block_position = 0.0
        self.motor_force = 0.0
        self.motor_power = 0.0
        self.stalled = False
        self.brake_engaged = True
        self._params = None
        self._state = None
        self._failure = None

        fixed = dict(causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed)
        for name, text in _PARAMETERS:
            self.register_variable(Real(name, description=text, **fixed))
        for name, text in _FLAGS:
            self.register_variable(Boolean(name, description=text, **fixed))
        self.register_variable(Real("initial_position_m", description="Block position at start, up [m]", **fixed))
        self.register_variable(Real("velocity_command", causality=Fmi2Causality.input,
                                    description="Commanded block velocity, positive up (pulling out of hole) [m/s]"))
        self.register_variable(Real("hookload", causality=Fmi2Causality.input,
                                    description="Load carried by the hook, acting down [N]"))
        out = dict(causality=Fmi2Causality.output, initial=Fmi2Initial.calculated)
        flag = dict(out, variability=Fmi2Variability.discrete)     # Boolean outputs must not be continuous
        self.register_variable(Real("block_velocity", description="Block velocity, positive up [m/s]", **out))
        self.register_variable(Real("block_position", description="Block position, positive up [m]", **out))
        self.register_variable(Real("motor_force", description="Drive force at the hook, positive up [N]", **out))
        self.register_variable(Real("motor_power", description="Drive power at the hook, >0 motoring [W]", **out))
        self.register_variable(Boolean("stalled", description="True if the drive cannot follow the command [1]",
                                       **flag))
        self.register_variable(Boolean("brake_engaged", description="True while the brake holds the block [1]",
                                       **flag))

    def exit_initialization_mode(self):
        try:
            self._params = dw.DrawworksParams(**{name: float(getattr(self, name)) for name, _ in _PARAMETERS},
                                              **{name: bool(getattr(self, name)) for name, _ in _FLAGS})
            self._state = dw.DrawworksState(block_position_m=float(self.initial_position_m))
            if all(math.isfinite(x) for x in self._inputs()):   # else do_step refuses with a message
                self._state = dw.step(self._params, self._state, *self._inputs(), 0.0)
            self._publish()
        except Exception as exc:   # an exception here would be fmi2Fatal: report it, refuse every step
            self._failure = f"{self.instance_name}: initialisation failed: {exc}"
            self.log(self._failure if isinstance(exc, InputError) else self._failure + "\n" + traceback.format_exc(),
                     Fmi2Status.error)

    def do_step(self, current_time, step_size):
        try:
            if self._failure is not None:
                self.log(self._failure, Fmi2Status.error)
                return False
            cmd, hookload = self._inputs()
            for name, value in (("velocity_command", cmd), ("hookload", hookload)):
                if not math.isfinite(value):
                    self.log(f"{self.instance_name}: t = {current_time} s: input {name} = {value!r} is not a finite "
                             "number; step refused, state kept (set a finite value and retry)", Fmi2Status.error)
                    return False
            self._state = dw.step(self._params, self._state, cmd, hookload, step_size)
            self._publish()
            return True
        except InputError as exc:
            self.log(f"{self.instance_name}: t = {current_time} s: {exc}", Fmi2Status.error)
            return False
        except Exception:
            self.log(f"{self.instance_name}: t = {current_time} s:\n{traceback.format_exc()}", Fmi2Status.error)
            return False

    def _inputs(self):
        return float(self.velocity_command), float(self.hookload)

    def _publish(self):
        s = self._state
        self.block_velocity = s.block_velocity_m_s
        self.block_position = s.block_position_m
        self.motor_force = s.motor_force_N
        self.motor_power = s.motor_power_W
        self.stalled = bool(s.stalled)
        self.brake_engaged = bool(s.brake_engaged)
