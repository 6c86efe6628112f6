"""FMI 2.0 co-simulation adapter for the top drive model (torquedrag.rig.topdrive); no physics here."""
from __future__ import annotations

import math
import traceback

from pythonfmu import Boolean, DefaultExperiment, Fmi2Causality, Fmi2Initial, Fmi2Slave, Fmi2Variability, Real
from pythonfmu.enums import Fmi2Status

from torquedrag.errors import InputError
from torquedrag.fmi.model_state import ModelFmuState
from torquedrag.rig import topdrive as td
from torquedrag.units import RPM

#: read by build_fmu.py (ast, no import): options of FmuBuilder.build_FMU
FMU_BUILD_OPTIONS = {"canGetAndSetFMUstate": True, "canSerializeFMUstate": True}
#: read by build_fmu.py: no scenario in resources/. The whole torquedrag package is packed all the same:
#: FMUs in one Python process share the first torquedrag imported, which must have everything; importing
#: torquedrag.rig does not import the solver, numpy or scipy (the package __init__ is lazy)
FMU_PACK = {"scenario": False}
#: read by build_fmu.py for the modelDescription (see fmu_src/torque_drag.py): outputs change only in
#: exitInitializationMode/doStep (no direct feedthrough); ranges as TopDriveParams checks them
FMI_DECLARATIONS = {
    "dependencies": {"rpm": [], "motor_torque": [], "motor_power": [], "stalled": []},
    "ranges": {"inertia_kgm2": {"min": 0.0}, "max_torque_Nm": {"min": 0.0}, "max_power_W": {"min": 0.0},
               "kp_Nm_s_per_rad": {"min": 0.0}, "ti_s": {"min": 0.0}, "stall_fraction": {"min": 0.0, "max": 1.0},
               "max_substep_s": {"min": 0.0}, "max_rpm": {"min": 0.0}},
}

# (name, description ending with the unit): fixed parameters, mapped 1:1 onto TopDriveParams fields
_PARAMETERS = (
    ("inertia_kgm2", "Motor, gearbox and quill inertia reflected to the quill [kg.m2]"),
    ("max_torque_Nm", "Motor torque limit at the quill [N.m]"),
    ("max_power_W", "Motor power limit, 0 = none [W]"),
    ("kp_Nm_s_per_rad", "Proportional gain of the speed controller [N.m.s/rad]"),
    ("ti_s", "Integral time of the speed controller, 0 = P only [s]"),
    ("stall_fraction", "Stalled if the speed is below this fraction of the command [1]"),
    ("max_substep_s", "Largest internal integration step [s]"),
)


class TopDrive(ModelFmuState, Fmi2Slave):
    """Top drive: RPM command and string torque in, RPM, motor torque and stall flag out."""

    # the FMU state: the variables plus these dataclasses (torquedrag.fmi.model_state)
    _state_type = td.TopDriveState
    _params_type = td.TopDriveParams

    author = "torquedrag developers"
    description = ("Top drive rotary dynamics reflected to the quill: PI speed controller with anti-windup, "
                   "torque and power limits, friction-type string load (holds at standstill), stall flag.")

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.default_experiment = DefaultExperiment(start_time=0.0, stop_time=30.0, step_size=0.1)
        defaults = td.TopDriveParams()
        for name, _ in _PARAMETERS:
            setattr(self, name, getattr(defaults, name))
        self.max_rpm = defaults.max_speed_rad_s / RPM
        self.rpm_command = 0.0
        self.surface_torque = 0.0
        self.rpm = 0.0
        self.motor_torque = 0.0
        self.motor_power = 0.0
        self.stalled = False
        self._params = None
        self._state = None
        self._failure = None

        fixed = dict(causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed)
        for name, text in _PARAMETERS:
            self.register_variable(Real(name, description=text, **fixed))
        self.register_variable(Real("max_rpm", description="Commanded speed is clipped to +-this [rpm]", **fixed))
        self.register_variable(Real("rpm_command", causality=Fmi2Causality.input,
                                    description="Commanded quill speed, positive forward [rpm]"))
        self.register_variable(Real("surface_torque", causality=Fmi2Causality.input,
                                    description="Torque the string resists with, >= 0 for forward rotation [N.m]"))
        out = dict(causality=Fmi2Causality.output, initial=Fmi2Initial.calculated)
        flag = dict(out, variability=Fmi2Variability.discrete)     # Boolean outputs must not be continuous
        self.register_variable(Real("rpm", description="Quill speed, positive forward [rpm]", **out))
        self.register_variable(Real("motor_torque", description="Motor torque at the quill [N.m]", **out))
        self.register_variable(Real("motor_power", description="Motor power at the quill, >0 motoring [W]", **out))
        self.register_variable(Boolean("stalled", description="True if the load stops the commanded rotation [1]",
                                       **flag))

    def exit_initialization_mode(self):
        try:
            values = {name: float(getattr(self, name)) for name, _ in _PARAMETERS}
            values["max_speed_rad_s"] = float(self.max_rpm) * RPM
            self._params = td.TopDriveParams(**values)
            self._state = td.TopDriveState()
            if all(math.isfinite(x) for x in self._inputs()):   # else do_step refuses with a message
                self._state = td.step(self._params, self._state, *self._inputs(), 0.0)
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
            for name in ("rpm_command", "surface_torque"):
                value = float(getattr(self, name))
                if not math.isfinite(value):
                    self.log(f"{self.instance_name}: t = {current_time} s: input {name} = {value!r} is not a finite "
                             "number; step refused, state kept (set a finite value and retry)", Fmi2Status.error)
                    return False
            self._state = td.step(self._params, self._state, *self._inputs(), step_size)
            self._publish()
            return True
        except InputError as exc:
            self.log(f"{self.instance_name}: t = {current_time} s: {exc}", Fmi2Status.error)
            return False
        except Exception:
            self.log(f"{self.instance_name}: t = {current_time} s:\n{traceback.format_exc()}", Fmi2Status.error)
            return False

    def _inputs(self):
        """(speed command [rad/s], load torque [N m]): rpm converted at this edge."""
        return float(self.rpm_command) * RPM, float(self.surface_torque)

    def _publish(self):
        s = self._state
        self.rpm = s.rpm
        self.motor_torque = s.motor_torque_Nm
        self.motor_power = s.motor_power_W
        self.stalled = bool(s.stalled)
