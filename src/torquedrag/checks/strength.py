"""Pipe-body strength checks (API RP 7G style and von Mises), vectorised over MD profiles.

All inputs are SI (m, N, N m, Pa, 1/m) and broadcast together as numpy arrays; every
function returns a float array (a numpy scalar for scalar inputs), finite for valid input.
Pipe-body checks plus two tool-joint effects: Lubinski's bending-stress magnification next to
the tool joints in a dogleg under tension, and the torque limit min(tube torsional yield,
tool-joint make-up torque).  Pressure (triaxial) terms are not included.

References
----------
* API RP 7G, *Recommended Practice for Drill Stem Design and Operating Limits*, 16th ed.
  (1998), sec. 4 / App. A: P_y = Y_m A; Q = 0.096167 J Y_m / D; combined
  Q = 0.096167 (J/D) sqrt(Y_m^2 - P^2/A^2)  (US units: lbf ft, in^4, psi, in, lbf, in^2).
* Lubinski, A. 1961, "Maximum permissible dog-legs in rotary boreholes", JPT 13(2), SPE-1543-G;
  API RP 7G App. A (bending stress in a dogleg): sigma_b = (E D c / 2) K L / tanh(K L),
  K = sqrt(T / (E I)), L = half the distance between tool joints (180 in for range 2).
* von Mises yield criterion for a tube under axial stress and torsional shear:
  sigma_vm = sqrt(sigma_a^2 + 3 tau^2) (e.g. Timoshenko, *Strength of Materials*).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..units import INCH, LBF

#: Pa per psi (lbf/in^2), derived from the project's unit constants.
PSI_PA = LBF / INCH**2
#: Young's modulus of drill-pipe steel [Pa] (30e6 psi, the value used in RP 7G examples).
E_STEEL_PA = 30.0e6 * PSI_PA
#: von Mises shear-yield ratio tau_y / Y_m = 1/sqrt(3) = 0.57735 (RP 7G rounds it to 0.577).
SHEAR_YIELD_FACTOR = 1.0 / np.sqrt(3.0)
#: safety_factor() returns this where the stress is ~0 (instead of inf).
SAFETY_FACTOR_CAP = 1.0e6


def _checked(where: str, name: str, value, *, low: float | None = None, strict: bool = False,
             high: float | None = None) -> np.ndarray:
    """``value`` as a float array, finite, with optional bounds ``low (<|<=) value <= high``."""
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(where, name, value, "expected a number or an array of numbers") from None
    bad = ~np.isfinite(a)
    if bad.any():
        i = int(np.argmax(bad.ravel()))
        raise InputError(where, f"{name}[{i}]" if a.ndim else name, a.ravel()[i],
                         "expected finite numbers (no NaN/inf)")
    if low is not None:
        bad = a <= low if strict else a < low
        if bad.any():
            i = int(np.argmax(bad.ravel()))
            rel = ">" if strict else ">="
            raise InputError(where, f"{name}[{i}]" if a.ndim else name, a.ravel()[i],
                             f"expected values {rel} {low!r} (SI units)")
    if high is not None:
        bad = a > high
        if bad.any():
            i = int(np.argmax(bad.ravel()))
            raise InputError(where, f"{name}[{i}]" if a.ndim else name, a.ravel()[i],
                             f"expected values <= {high!r}")
    return a


def _section(where: str, od_m, id_m) -> tuple[np.ndarray, np.ndarray]:
    od = _checked(where, "od_m", od_m, low=0.0, strict=True)
    idm = _checked(where, "id_m", id_m, low=0.0)
    od, idm = np.broadcast_arrays(od, idm)
    bad = idm >= od
    if bad.any():
        i = int(np.argmax(bad.ravel()))
        raise InputError(where, "id_m", idm.ravel()[i],
                         f"expected id_m < od_m = {od.ravel()[i]!r} m (pipe wall must be > 0)")
    return od, idm


# --------------------------------------------------------------------------- section properties
def area_m2(od_m, id_m) -> np.ndarray:
    """Cross-section area A = pi/4 (OD^2 - ID^2) [m^2]."""
    od, idm = _section("strength.area_m2", od_m, id_m)
    return np.pi / 4.0 * (od**2 - idm**2)


def second_moment_m4(od_m, id_m) -> np.ndarray:
    """Area moment of inertia I = pi/64 (OD^4 - ID^4) [m^4] (bending stiffness is E*I)."""
    od, idm = _section("strength.second_moment_m4", od_m, id_m)
    return np.pi / 64.0 * (od**4 - idm**4)


def polar_moment_m4(od_m, id_m) -> np.ndarray:
    """Polar moment of inertia J = pi/32 (OD^4 - ID^4) [m^4]."""
    od, idm = _section("strength.polar_moment_m4", od_m, id_m)
    return np.pi / 32.0 * (od**4 - idm**4)


def section_modulus_m3(od_m, id_m) -> np.ndarray:
    """Bending section modulus Z = I / (OD/2) [m^3]."""
    od, idm = _section("strength.section_modulus_m3", od_m, id_m)
    return np.pi / 64.0 * (od**4 - idm**4) / (od / 2.0)


def polar_section_modulus_m3(od_m, id_m) -> np.ndarray:
    """Torsional section modulus Z_p = J / (OD/2) [m^3]."""
    od, idm = _section("strength.polar_section_modulus_m3", od_m, id_m)
    return np.pi / 32.0 * (od**4 - idm**4) / (od / 2.0)


# --------------------------------------------------------------------------- grades
@dataclass(frozen=True)
class PipeGrade:
    """Drill-pipe steel grade: name and minimum yield strength Y_m [Pa]."""

    name: str
    yield_Pa: float

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name.strip():
            raise InputError("PipeGrade", "name", self.name, "expected a non-empty grade name, e.g. 'S-135'")
        y = float(_checked(f"PipeGrade {self.name}", "yield_Pa", self.yield_Pa, low=0.0, strict=True))
        object.__setattr__(self, "yield_Pa", y)

    @classmethod
    def from_psi(cls, name: str, yield_psi: float) -> "PipeGrade":
        """Grade from a minimum yield strength in psi (edge conversion)."""
        return cls(name, float(yield_psi) * PSI_PA)


#: API drill-pipe grades, minimum yield strength (API Spec 5DP / RP 7G Table 2).
E75 = PipeGrade.from_psi("E-75", 75_000.0)
X95 = PipeGrade.from_psi("X-95", 95_000.0)
G105 = PipeGrade.from_psi("G-105", 105_000.0)
S135 = PipeGrade.from_psi("S-135", 135_000.0)
GRADES: dict[str, PipeGrade] = {g.name: g for g in (E75, X95, G105, S135)}


# --------------------------------------------------------------------------- RP 7G limits
def tensile_yield_N(od_m, id_m, yield_Pa) -> np.ndarray:
    """Pipe-body tensile yield P_y = Y_m A [N] (API RP 7G)."""
    where = "strength.tensile_yield_N"
    ym = _checked(where, "yield_Pa", yield_Pa, low=0.0, strict=True)
    return ym * area_m2(od_m, id_m)


def torsional_yield_Nm(od_m, id_m, yield_Pa) -> np.ndarray:
    """Pure-torsion yield Q = (Y_m/sqrt 3) J/(OD/2) [N m].

    von Mises shear yield tau_y = Y_m/sqrt(3); this is RP 7G's Q = 0.096167 J Y_m / D
    [lbf ft] (0.096167 = 0.577 * 2 / 12 with 0.577 ~ 1/sqrt 3; agreement 6e-4 relative).
    """
    where = "strength.torsional_yield_Nm"
    ym = _checked(where, "yield_Pa", yield_Pa, low=0.0, strict=True)
    return SHEAR_YIELD_FACTOR * ym * polar_section_modulus_m3(od_m, id_m)


def combined_torsional_yield_Nm(tension_N, od_m, id_m, yield_Pa) -> np.ndarray:
    """Torsional yield under simultaneous axial load [N m] (API RP 7G combined loading).

    From von Mises sigma^2 + 3 tau^2 = Y_m^2 with sigma = P/A and tau = Q (OD/2)/J:
    Q = (J/(OD/2)) sqrt((Y_m^2 - (P/A)^2) / 3), i.e. RP 7G's 0.096167 (J/D) sqrt(Y_m^2 - P^2/A^2).
    Uses |P| (compression reduces the capacity the same way); 0 where |P| >= Y_m A.
    """
    where = "strength.combined_torsional_yield_Nm"
    p = _checked(where, "tension_N", tension_N)
    ym = _checked(where, "yield_Pa", yield_Pa, low=0.0, strict=True)
    a = area_m2(od_m, id_m)
    zp = polar_section_modulus_m3(od_m, id_m)
    sigma = p / a
    return zp * np.sqrt(np.maximum(ym**2 - sigma**2, 0.0) / 3.0)


def max_overpull_N(surface_tension_N, od_m, id_m, yield_Pa, design_factor: float = 0.9) -> np.ndarray:
    """Margin of overpull [N]: design_factor * Y_m A minus the current surface tension.

    Negative means the allowable tension is already exceeded. ``design_factor`` in (0, 1]
    (0.9 is the usual RP 7G working-load factor on minimum tensile yield).
    """
    where = "strength.max_overpull_N"
    t = _checked(where, "surface_tension_N", surface_tension_N)
    df = _checked(where, "design_factor", design_factor, low=0.0, strict=True, high=1.0)
    return df * tensile_yield_N(od_m, id_m, yield_Pa) - t


# --------------------------------------------------------------------------- stresses
def bending_stress_Pa(curvature_1_per_m, od_m, e_Pa=E_STEEL_PA) -> np.ndarray:
    """Outer-fibre bending stress sigma_b = E |kappa| OD/2 [Pa] (Euler-Bernoulli beam).

    ``curvature_1_per_m`` is the pipe-axis curvature (DLS in rad/m for a pipe following the hole).
    """
    where = "strength.bending_stress_Pa"
    k = _checked(where, "curvature_1_per_m", curvature_1_per_m)
    od = _checked(where, "od_m", od_m, low=0.0, strict=True)
    e = _checked(where, "e_Pa", e_Pa, low=0.0, strict=True)
    return e * np.abs(k) * od / 2.0


def lubinski_magnification(tension_N, ei_Nm2, half_joint_length_m) -> np.ndarray:
    """Bending-stress magnification next to a tool joint in a dogleg, K L / tanh(K L) [-] (>= 1).

    Lubinski (1961), API RP 7G App. A: in tension T the pipe body between tool joints (which
    hold it off the wall) straightens and its curvature concentrates at the joints:
    sigma_b = (E D kappa / 2) K L / tanh(K L), K = sqrt(T / (E I)), L = half the distance between
    tool joints [m].  Examples: 5 in 19.5 lb/ft (E I = 1.25e6 N m2), range 2 (L = 4.572 m) at
    1000 kN: K L = 4.09, factor 4.09.  1 where T <= 0 (the formula is for tension; compressed
    pipe is covered by the buckling checks) or L = 0 (pipe without tool joints).
    """
    where = "strength.lubinski_magnification"
    t = _checked(where, "tension_N", tension_N)
    ei = _checked(where, "ei_Nm2", ei_Nm2, low=0.0, strict=True)
    half = _checked(where, "half_joint_length_m", half_joint_length_m, low=0.0)
    x = half * np.sqrt(np.maximum(t, 0.0) / ei)
    small = x < 1e-4
    xs = np.where(small, 1.0, x)
    return np.where(small, 1.0 + x * x / 3.0, xs / np.tanh(xs))


def torque_limit_Nm(tube_limit_Nm, makeup_torque_Nm) -> tuple[np.ndarray, np.ndarray]:
    """(limit, by_tool_joint): min(tube torsional limit, tool-joint make-up torque) [N m] and where the joint governs.

    The make-up torque is the torque a rotary-shoulder connection is made up to; downhole
    torque above it makes the connection up further (API RP 7G practice: the string's torque
    limit is the lower of the two, usually the make-up torque).  ``makeup_torque_Nm`` = inf
    (or NaN) means unknown/no connection: the tube's limit alone.
    """
    where = "strength.torque_limit_Nm"
    q = _checked(where, "tube_limit_Nm", tube_limit_Nm, low=0.0)
    mu = np.asarray(makeup_torque_Nm, dtype=float)
    mu = np.where(np.isnan(mu), np.inf, mu)
    if (mu <= 0.0).any():
        raise InputError(where, "makeup_torque_Nm", makeup_torque_Nm, "expected make-up torques > 0 N m (inf: unknown)")
    q, mu = np.broadcast_arrays(q, mu)
    by_joint = mu < q
    return np.where(by_joint, mu, q), by_joint


def axial_stress_worst_fibre_Pa(axial_force_N, curvature_1_per_m, od_m, id_m, e_Pa=E_STEEL_PA, *,
                                bending_magnification=1.0) -> np.ndarray:
    """Axial stress at the worst fibre: F/A + sign(F) m sigma_b [Pa] (|.| maximised; sign of F kept).

    Tension positive. At F = 0 the tensile side (+sigma_b) is returned.  ``bending_magnification``
    m >= 1 multiplies the bending stress (:func:`lubinski_magnification` at tool joints).
    """
    where = "strength.axial_stress_worst_fibre_Pa"
    f = _checked(where, "axial_force_N", axial_force_N)
    mag = _checked(where, "bending_magnification", bending_magnification, low=1.0 - 1e-12)
    sb = mag * bending_stress_Pa(curvature_1_per_m, od_m, e_Pa)
    sa = f / area_m2(od_m, id_m)
    return sa + np.where(f < 0.0, -1.0, 1.0) * sb


def shear_stress_Pa(torque_Nm, od_m, id_m) -> np.ndarray:
    """Outer-fibre torsional shear stress tau = |T| (OD/2) / J [Pa]."""
    where = "strength.shear_stress_Pa"
    t = _checked(where, "torque_Nm", torque_Nm)
    return np.abs(t) / polar_section_modulus_m3(od_m, id_m)


def von_mises_Pa(axial_force_N, torque_Nm, curvature_1_per_m, od_m, id_m, e_Pa=E_STEEL_PA, *,
                 bending_magnification=1.0) -> np.ndarray:
    """von Mises equivalent stress sqrt(sigma_a^2 + 3 tau^2) at the worst outer fibre [Pa].

    sigma_a = F/A +- m E kappa OD/2 (bending sign that maximises |sigma_a|; m the
    ``bending_magnification``, e.g. :func:`lubinski_magnification`), tau = T (OD/2)/J.
    No pressure terms (radial/hoop stresses are neglected).
    """
    sa = axial_stress_worst_fibre_Pa(axial_force_N, curvature_1_per_m, od_m, id_m, e_Pa,
                                     bending_magnification=bending_magnification)
    tau = shear_stress_Pa(torque_Nm, od_m, id_m)
    return np.sqrt(sa**2 + 3.0 * tau**2)


def safety_factor(yield_Pa, sigma_vm_Pa, cap: float = SAFETY_FACTOR_CAP) -> np.ndarray:
    """Yield safety factor Y_m / sigma_vm [-], capped at ``cap`` (default 1e6).

    Where the stress is ~0 (sigma_vm <= Y_m / cap, including exactly 0) the result is ``cap``
    instead of inf, so profiles stay finite and plottable; a cap means "unloaded".
    """
    where = "strength.safety_factor"
    ym = _checked(where, "yield_Pa", yield_Pa, low=0.0, strict=True)
    s = _checked(where, "sigma_vm_Pa", sigma_vm_Pa, low=0.0)
    c = float(_checked(where, "cap", cap, low=1.0))
    ym, s = np.broadcast_arrays(ym, s)
    out = np.full(ym.shape, c)
    loaded = s * c > ym
    np.divide(ym, s, out=out, where=loaded)
    return out
