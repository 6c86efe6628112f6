"""Stable Python API: load_scenario, prepare, solve."""
from __future__ import annotations

from dataclasses import dataclass, replace

from .errors import InputError, check_finite
from .scenario import Scenario
from .solver.core import MODELS, solve_on_grid
from .solver.grid import AxisGrid
from .solver.motion import OPERATIONS, Motion
from .solver.result import TDResult


@dataclass(frozen=True, eq=False)
class Prepared:
    """A scenario with its geometry sampled once (reuse it for many solves)."""

    scenario: Scenario
    grid: AxisGrid


def prepare(scenario: Scenario, ds_m: float | None = None) -> Prepared:
    """Sample the scenario's axis on its solver grid (the expensive, once-per-well part)."""
    return Prepared(scenario, AxisGrid.build(scenario.axis, ds_m or scenario.ds_m()))


def motion_for(scenario: Scenario, operation: str | None = None, nu: float | None = None,
               axial_velocity_m_per_s: float | None = None, rpm: float | None = None) -> Motion:
    """The motion ``solve`` uses: explicit arguments override the scenario's operation."""
    op = scenario.operation
    opname = operation or op.type
    if opname not in OPERATIONS:
        raise InputError("solve", "operation", opname, f"expected one of {', '.join(OPERATIONS)}")
    explicit = nu is not None or axial_velocity_m_per_s is not None or rpm is not None
    if explicit:
        return Motion.for_operation(opname, r_ref_m=scenario.string.sections[-1].contact_radius_m, nu=nu,
                                    axial_velocity_m_per_s=axial_velocity_m_per_s, rpm=rpm)
    same_op = operation is None or operation == op.type
    if same_op:
        return Motion.for_operation(opname, r_ref_m=scenario.string.sections[-1].contact_radius_m, nu=op.nu,
                                    axial_velocity_m_per_s=op.axial_velocity_m_per_s, rpm=op.rpm)
    # another operation than the scenario's.  Tripping scenarios lend their speeds (nu, or axial
    # speed and rpm: a rotating trip) to the other trip; any scenario lends a positive rpm to
    # rotate/drill.  A rotating or drilling scenario does NOT make the trips rotate: they are
    # plain pick-up/slack-off at the default trip speed (what a broomstick chart means).
    kw = {}
    if opname in ("trip_out", "trip_in"):
        if op.type in ("trip_out", "trip_in"):
            if op.nu is not None:
                kw["nu"] = op.nu
            else:
                if op.axial_velocity_m_per_s:  # a zero speed is no trip speed
                    kw["axial_velocity_m_per_s"] = op.axial_velocity_m_per_s
                if op.rpm is not None:
                    kw["rpm"] = op.rpm
    elif op.rpm is not None and op.rpm > 0:
        kw["rpm"] = op.rpm
    return Motion.for_operation(opname, r_ref_m=scenario.string.sections[-1].contact_radius_m, **kw)


def solve(scenario: Scenario | Prepared, *, operation: str | None = None, nu: float | None = None,
          friction: float | None = None, model: str | None = None, bit_depth_m: float | None = None,
          axial_velocity_m_per_s: float | None = None, rpm: float | None = None,
          weight_on_bit_N: float | None = None, torque_on_bit_Nm: float | None = None,
          profiles: bool = True) -> TDResult:
    """Solve one quasi-static torque-and-drag case.

    Arguments left as None take the scenario's values.  ``friction`` replaces every
    friction factor of the hole; ``bit_depth_m`` puts the bit anywhere in (0, TD]
    (the string is shortened from the top).  WOB/TOB apply to 'drill' only.
    """
    prep = scenario if isinstance(scenario, Prepared) else prepare(scenario)
    sc = prep.scenario
    motion = motion_for(sc, operation, nu, axial_velocity_m_per_s, rpm)
    hole = sc.hole
    if friction is not None:
        mu = check_finite("solve", "friction", friction)
        if not (0.0 <= mu <= 2.0):
            raise InputError("solve", "friction", friction, "expected a friction factor in [0, 2]")
        hole = replace(hole, friction=hole.friction.scaled_to(mu))
    mdl = model or sc.model.type
    if mdl not in MODELS:
        raise InputError("solve", "model", mdl, f"expected one of {', '.join(MODELS)}")
    wob = sc.operation.weight_on_bit_N if weight_on_bit_N is None else weight_on_bit_N
    tob = sc.operation.torque_on_bit_Nm if torque_on_bit_Nm is None else torque_on_bit_Nm
    if motion.operation != "drill":
        if (weight_on_bit_N or 0) != 0 or (torque_on_bit_Nm or 0) != 0:
            raise InputError("solve", "weight_on_bit_N", weight_on_bit_N, "weight/torque on bit apply to operation 'drill' only")
        wob, tob = 0.0, 0.0
    wob = check_finite("solve", "weight_on_bit_N", wob)
    tob = check_finite("solve", "torque_on_bit_Nm", tob)
    depth = bit_depth_m if bit_depth_m is not None else sc.operation.bit_depth_m
    notes = (sc.trajectory_note,) if sc.trajectory_note else ()
    return solve_on_grid(prep.grid, sc.string, hole, sc.fluid, motion, model=mdl, bit_depth_m=depth,
                         weight_on_bit_N=wob, torque_on_bit_Nm=tob, block_weight_N=sc.block_weight_N,
                         v_reg_m_per_s=sc.model.velocity_regularization_m_per_s, notes=notes,
                         profiles=profiles, rig_limits=sc.tables.get("rig_limits", {}),
                         joint_length_m=sc.tables.get("joint_length_m", 9.144))
