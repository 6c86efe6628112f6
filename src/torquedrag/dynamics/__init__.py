"""The string in time (no FMI here): what the TorqueDrag FMU runs.

* :class:`StringStepper` (:mod:`.stepper`): the quasi-static T&D solve at a moving bit depth, with a
  static-friction memory.
* :class:`ElasticString` (:mod:`.elastic`, kernel :mod:`.kernel`): the elastic string, axial stretch and
  torsional wind-up with static/kinetic wall friction, bit off or on bottom (bit-rock law).

Both take the same inputs (axial velocity, rpm, WOB, TOB) and return :class:`StepOutputs`.
"""
from __future__ import annotations

from .elastic import ElasticParams, ElasticString
from .stepper import (
    MAX_AXIAL_SPEED_m_per_s,
    MAX_RPM,
    OPERATION_CODES,
    StepOutputs,
    StepperParams,
    StringStepper,
    operation_code,
)

#: string models of the TorqueDrag FMU's ``string_dynamics`` parameter
STRING_DYNAMICS = ("elastic", "quasi_static")

__all__ = ["StringStepper", "StepperParams", "StepOutputs", "OPERATION_CODES", "operation_code",
           "MAX_AXIAL_SPEED_m_per_s", "MAX_RPM", "ElasticString", "ElasticParams", "STRING_DYNAMICS"]


def make_string(scenario, *, dynamics: str = "elastic", ds_m: float | None = None, bit_depth_m: float | None = None,
                params: StepperParams = StepperParams(), elastic: ElasticParams = ElasticParams()):
    """The string model the TorqueDrag FMU runs: ``dynamics`` 'elastic' (:class:`ElasticString`) or
    'quasi_static' (:class:`StringStepper`), on ``scenario`` prepared once with T&D node spacing ``ds_m`` [m]."""
    from ..api import prepare
    from ..errors import InputError

    if dynamics not in STRING_DYNAMICS:
        raise InputError("string model", "string_dynamics", dynamics, f"expected one of {', '.join(STRING_DYNAMICS)}")
    if ds_m is not None and not ds_m > 0:
        raise InputError("string model", "ds_m", ds_m, "expected a node spacing > 0 m")
    prep = prepare(scenario, ds_m)
    if dynamics == "quasi_static":
        return StringStepper(prep, params, bit_depth_m)
    return ElasticString(prep, params, elastic, bit_depth_m)


__all__.append("make_string")
