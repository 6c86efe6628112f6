"""Result of one torque-and-drag solve (frozen)."""
from __future__ import annotations

from dataclasses import MISSING, dataclass, field, fields

import numpy as np


@dataclass(frozen=True, eq=False)
class Profiles:
    """Profiles along the string, surface (index 0) to bit; SI units as named."""

    md_m: np.ndarray
    tvd_m: np.ndarray
    inclination_rad: np.ndarray
    axial_force_N: np.ndarray            # positive = tension (effective, buoyed)
    torque_Nm: np.ndarray                # transmitted downwards, positive in the rotation direction
    contact_force_N_per_m: np.ndarray    # |f_cont|, Eq. 19
    contact_normal_N_per_m: np.ndarray   # along principal normal n (docs/concepts/conventions.md: contact force)
    contact_binormal_N_per_m: np.ndarray
    curvature_1_per_m: np.ndarray        # k_R
    torsion_1_per_m: np.ndarray          # k_T (0 where k_R vanishes)
    axial_friction_N_per_m: np.ndarray   # friction force per length along the pipe
    buoyed_weight_N_per_m: np.ndarray
    position_m: np.ndarray               # (n, 3) north, east, TVD
    # filled by the engineering checks
    extra: dict = field(default_factory=dict)
    #: concentrated wall force [N] in each node's cell (stiff string: EI x the jump of the
    #: curvature derivative at the axis's knots); not part of contact_force_N_per_m
    point_load_N: np.ndarray = None
    #: side force per tool joint [N]: contact force integrated over each joint plus the point
    #: loads in it, joints of ``joint_length_m`` from the bit up; MD of each joint's top (its
    #: tool joint), surface to bit
    joint_top_md_m: np.ndarray = None
    joint_side_force_N: np.ndarray = None
    #: with clearance (solver.clearance): joint_top_md_m / joint_side_force_N are the beam nodes' MD and
    #: wall force [N] (every tool joint, stabiliser, body node and the bit); what touches there, and the
    #: pipe centre's offset from the hole axis [m]
    wall_kind: np.ndarray = None
    wall_offset_m: np.ndarray = None

    def __post_init__(self):
        for k, v in self.__dict__.items():
            if isinstance(v, np.ndarray):
                v.setflags(write=False)

    @classmethod
    def _trusted(cls, **arrays) -> "Profiles":
        """Profiles from the solver's own arrays without the dataclass ``__init__`` (internal): the same
        frozen instance, its arrays made read-only as ``__post_init__`` does."""
        obj = object.__new__(cls)
        d = obj.__dict__
        d.update(_PROFILE_DEFAULTS)
        d["extra"] = {}
        d.update(arrays)
        for v in arrays.values():
            v.setflags(write=False)
        return obj


@dataclass(frozen=True, eq=False)
class TDResult:
    """Surface loads and profiles of one quasi-static solve.

    ``hookload_N = surface_axial_force_N + block_weight_N``.  ``surface_torque_Nm`` is the
    torque the top drive applies, positive in the direction of rotation.
    """

    model: str
    operation: str
    motion: "object"
    bit_depth_m: float
    friction_factor: float | None
    surface_axial_force_N: float
    hookload_N: float
    block_weight_N: float
    surface_torque_Nm: float
    weight_on_bit_N: float
    torque_on_bit_Nm: float
    max_contact_force_N_per_m: float    # distributed contact force only (per metre)
    profiles: Profiles
    notes: tuple[str, ...] = ()
    checks: "object | None" = None
    lock_up: bool = False
    lock_up_reason: str = ""
    #: largest side force per tool joint [N] (profiles only, else nan)
    max_joint_side_force_N: float = float("nan")
    #: largest concentrated wall force [N] (profiles only, else nan)
    max_point_load_N: float = float("nan")
    #: the stiff string with wall clearance (solver.clearance) was solved
    clearance: bool = False
    #: lateral force of the rock on the bit [N] (clearance model; nan otherwise), and its high-side part
    bit_side_force_N: float = float("nan")
    bit_side_force_high_side_N: float = float("nan")
    #: ((label, MD [m], side force [N]), ...) per stabiliser (clearance model)
    stabiliser_side_forces: tuple = ()

    @classmethod
    def _from_dict(cls, values: dict) -> "TDResult":
        """A result from the solver's own values, without the dataclass ``__init__`` (internal: a few
        microseconds less per solve; the instance is the same frozen TDResult).  Every field without a
        default must be given; a dict, because a dict literal is built faster than keywords are packed."""
        obj = object.__new__(cls)
        d = obj.__dict__
        d.update(_TD_DEFAULTS)
        d.update(values)
        return obj

    def summary(self) -> dict:
        """Scalars as a JSON-ready dict (SI units in the keys)."""
        m = self.motion
        d = {
            "model": self.model,
            "operation": self.operation,
            "bit_depth_m": self.bit_depth_m,
            "axial_velocity_m_per_s": m.axial_velocity_m_per_s,
            "rpm": m.rpm,
            "nu": m.nu,
            "friction_factor": self.friction_factor,
            "surface_axial_force_N": self.surface_axial_force_N,
            "hookload_N": self.hookload_N,
            "block_weight_N": self.block_weight_N,
            "surface_torque_Nm": self.surface_torque_Nm,
            "weight_on_bit_N": self.weight_on_bit_N,
            "torque_on_bit_Nm": self.torque_on_bit_Nm,
            "max_contact_force_N_per_m": self.max_contact_force_N_per_m,
            "max_joint_side_force_N": self.max_joint_side_force_N,
            "max_point_load_N": self.max_point_load_N,
            "clearance": self.clearance,
            "bit_side_force_N": self.bit_side_force_N,
            "bit_side_force_high_side_N": self.bit_side_force_high_side_N,
            "stabiliser_side_forces": [{"label": a, "md_m": b, "side_force_N": f}
                                       for a, b, f in self.stabiliser_side_forces],
            "lock_up": self.lock_up,
            "lock_up_reason": self.lock_up_reason,
            "notes": list(self.notes),
        }
        if self.checks is not None:
            d.update(self.checks.summary())
        return d


_PROFILE_DEFAULTS = {f.name: f.default for f in fields(Profiles) if f.default is not MISSING}
_TD_DEFAULTS = {f.name: f.default for f in fields(TDResult) if f.default is not MISSING}
