"""How the string moves: one velocity vector (axial, rotary), operations are special cases."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError, check_finite
from ..units import RPM

OPERATIONS = ("trip_out", "trip_in", "rotate", "drill", "slide")
#: operations on bottom (weight and torque on bit apply)
ON_BOTTOM = ("drill", "slide")

#: default tripping speed when only the operation is given [m/s] (about 1000 ft/h)
DEFAULT_TRIP_SPEED_m_per_s = 0.3
#: default rotary speed for 'rotate' and 'drill' [1/min]
DEFAULT_RPM = 60.0
#: default rate of penetration for 'drill' and 'slide' [m/h] (about 65 ft/h)
DEFAULT_ROP_m_per_h = 20.0


@dataclass(frozen=True)
class Motion:
    """Axial velocity [m/s] (positive = pulling out of hole) and rotary speed [1/min].

    ``nu`` records the paper's ratio a/(omega r) when the motion was given that way.
    Friction splits by the direction of the surface slip velocity (Eq. 20): the axial
    share is a/|v| and the rotary share omega r/|v|, with
    |v| = sqrt(a^2 + (omega r)^2 + v_reg^2); v_reg (default 1 mm/s) keeps the law
    continuous through standstill, where Coulomb friction is set-valued.
    """

    axial_velocity_m_per_s: float
    rpm: float
    nu: float | None = None
    operation: str = ""

    def __post_init__(self):
        check_finite("motion", "axial_velocity_m_per_s", self.axial_velocity_m_per_s)
        check_finite("motion", "rpm", self.rpm)
        if self.nu is not None:
            check_finite("motion", "nu", self.nu)

    @property
    def omega_rad_per_s(self) -> float:
        return self.rpm * RPM

    @classmethod
    def from_nu(cls, nu: float, direction: int, r_ref_m: float, operation: str = "") -> "Motion":
        """Motion with a/(omega r_ref) = nu.

        Only the ratio matters to the quasi-static friction law; the speeds are scaled so that
        the slip speed |v| = sqrt(a^2 + (omega r)^2) is a typical tripping speed (0.3 m/s):
        nu = 100 -> 0.3 m/s and 0.34 rpm, nu = 2 -> 0.27 m/s and 15 rpm, nu = 0.01 -> 3 mm/s and
        34 rpm for the paper's pipe.  The regularisation velocity (1 mm/s) then changes the
        split by less than 1e-5.
        """
        nu = check_finite("motion", "nu", nu)
        if nu < 0:
            raise InputError("motion", "nu", nu, "expected nu >= 0; the operation gives the direction")
        v = DEFAULT_TRIP_SPEED_m_per_s
        a = v * nu / math.sqrt(1.0 + nu * nu)
        omega = v / math.sqrt(1.0 + nu * nu) / r_ref_m
        return cls(direction * a + 0.0, omega / RPM, nu, operation)

    @classmethod
    def for_operation(cls, operation: str, *, r_ref_m: float, nu: float | None = None,
                      axial_velocity_m_per_s: float | None = None, rpm: float | None = None,
                      rop_m_per_h: float | None = None) -> "Motion":
        """Build the motion of an operation.

        trip_out: pulling (a > 0); trip_in: lowering (a < 0); rotate: a = 0, rotating;
        drill: rotating (default 60 rpm) while moving down at the rate of penetration
        (a = -ROP, default 20 m/h); slide: drilling with a mud motor and the string not
        rotating (a = -ROP, rpm = 0: all friction is axial).  ``drill`` with rpm = 0 is a slide
        (its motion is labelled 'slide').  ``nu`` and (``axial_velocity_m_per_s`` or
        ``rop_m_per_h``, ``rpm``) are alternatives; ROP is a drilling speed (drill/slide only).
        """
        if operation not in OPERATIONS:
            raise InputError("operation", "type", operation, f"expected one of {', '.join(OPERATIONS)}")
        if nu is not None and axial_velocity_m_per_s is not None:
            raise InputError("operation", "nu", nu, "give either nu or axial_velocity_m_per_s, not both")
        if nu is not None and rpm is not None:
            raise InputError("operation", "nu", nu, "give either nu or rpm, not both")
        if rop_m_per_h is not None:
            rop = check_finite("operation", "rop_m_per_h", rop_m_per_h)
            if operation not in ON_BOTTOM:
                raise InputError("operation", "rop_m_per_h", rop_m_per_h,
                                 f"a rate of penetration applies to drill/slide, not {operation}; "
                                 "use axial_velocity_m_per_s for tripping")
            if nu is not None or axial_velocity_m_per_s is not None:
                raise InputError("operation", "rop_m_per_h", rop_m_per_h,
                                 "give either rop_m_per_h or nu/axial_velocity_m_per_s, not both")
            if rop < 0:
                raise InputError("operation", "rop_m_per_h", rop_m_per_h,
                                 "expected ROP >= 0 m/h (drilling moves the string down)")
            axial_velocity_m_per_s = rop / 3600.0
        direction = {"trip_out": 1, "trip_in": -1, "rotate": 0, "drill": -1, "slide": -1}[operation]
        if nu is not None:
            if operation == "rotate" and nu != 0:
                raise InputError("operation", "nu", nu, "rotate has no axial motion: use nu = 0 or trip_out/trip_in")
            if operation == "slide":
                raise InputError("operation", "nu", nu, "slide has no string rotation (nu is infinite): "
                                                        "give rop_m_per_h, or use drill")
            return cls.from_nu(nu, direction, r_ref_m, operation)
        if axial_velocity_m_per_s is None:
            rop_default = DEFAULT_ROP_m_per_h / 3600.0
            speed = {"trip_out": DEFAULT_TRIP_SPEED_m_per_s, "trip_in": DEFAULT_TRIP_SPEED_m_per_s,
                     "rotate": 0.0, "drill": rop_default, "slide": rop_default}[operation]
        else:
            speed = abs(check_finite("operation", "axial_velocity_m_per_s", axial_velocity_m_per_s))
            if operation == "rotate" and speed != 0:
                raise InputError("operation", "axial_velocity_m_per_s", axial_velocity_m_per_s,
                                 "rotate has no axial motion: use trip_out/trip_in for rotating while tripping")
        if rpm is None:
            rpm = DEFAULT_RPM if operation in ("rotate", "drill") else 0.0
        rpm = check_finite("operation", "rpm", rpm)
        if operation == "rotate" and rpm <= 0:
            raise InputError("operation", "rpm", rpm, "rotate needs rpm > 0 (without rotation nothing moves)")
        if operation == "drill" and rpm < 0:
            raise InputError("operation", "rpm", rpm, "drill needs rpm >= 0 (rpm 0 = slide drilling with a motor)")
        if operation == "slide" and rpm != 0:
            raise InputError("operation", "rpm", rpm, "slide means the string does not rotate (rpm 0); "
                                                      "use drill for rotary drilling")
        if operation in ON_BOTTOM and rpm == 0 and speed == 0:
            raise InputError("operation", "rop_m_per_h", 0.0,
                             "sliding at zero ROP is a string at rest (no friction in a quasi-static solve); "
                             "give ROP > 0")
        label = "slide" if operation == "drill" and rpm == 0 else operation
        return cls(direction * speed + 0.0, rpm, None, label)

    def shares(self, r_m, v_reg_m_per_s: float):
        """Axial share a/|v| and rotary speed share omega r/|v| at contact radii ``r_m``."""
        a = self.axial_velocity_m_per_s
        wr = self.omega_rad_per_s * np.asarray(r_m, dtype=float)
        vv = np.sqrt(a * a + wr * wr + v_reg_m_per_s ** 2)
        vv = np.where(vv > 0, vv, 1.0)
        return a / vv, wr / vv

    def describe(self) -> str:
        s = f"{self.operation or 'motion'}: axial {self.axial_velocity_m_per_s:+.4g} m/s, {self.rpm:.4g} rpm"
        if self.nu is not None:
            s += f" (nu = {self.nu:g})"
        return s
