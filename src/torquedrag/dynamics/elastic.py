"""The drill string in time: axial stretch and torsional wind-up with static/kinetic wall friction.

:class:`ElasticString` has the interface of the quasi-static
:class:`~torquedrag.dynamics.stepper.StringStepper` (``outputs``, ``step``, ``bit_depth_m`` ...), so the
TorqueDrag FMU runs either.  The string in hole, from the rotary table (MD 0) to the bit (MD L), is
cut into N elements (``ElasticParams.elements``, default 100) on a grid that spans [0, L] at every
instant (an Eulerian grid: the nodes stay at fractions of the string in hole; material advection
through the grid, of order v/c ~ 1e-4, is neglected).  Each element has

* axial stiffness EA/ds and torsional stiffness GJ/ds of its section (cell-averaged over the
  sections, which move with the bit; G = E / (2 (1 + nu)), nu = 0.3),
* mass m ds and polar inertia (m/A) J ds, m = the weight in air / g (the section's nominal weight, tool
  joints included, or density x area); no fluid added mass (the mud is neither accelerated axially
  nor spun with the pipe in this model),
* Kelvin-Voigt (strain-rate) damping c = beta EA / ds, the material and mud damping lumped into one
  term that vanishes in a steady motion, so that steady loads are the quasi-static ones; beta is set so
  that the first fixed-free mode of the string in hole has the damping ratio ``first_mode_damping``
  (5 %), beta = 2 zeta_1 / omega_1, omega_1 = pi c / (2 L); higher modes are damped more (zeta ~ omega).

The loads that do not depend on the motion come from the quasi-static T&D solve of the same
scenario (torquedrag.solve's grid and model, stiff or soft): the frictionless solve at the current bit
depth gives the gravity + bending load of each node's tributary length (differences of its axial
force profile, so a frictionless string at rest hangs exactly at the solve's profile), and its
normal/binormal contact force profile plus the tension term of Eq. (18) gives the wall contact force
per length at any tension, X = |(f_n0 - (T - T0) k_R, f_b0)| (contact_force_N_per_m at T = T0),
re-evaluated with the node tension at every sub-step, plus the buckled pipe's extra contact of the
quasi-static march (Mitchell's r T^2/(4 E I) above the lateral load of the unbuckled pipe, Mitchell
1986, 1990; checks.buckling), also at the node tension of every sub-step.  Both are exact functions of
the tension, so a change of tension needs no new profile; the profile is solved again only when the
bit has moved by more than ``refresh_m`` (1 m; the node coefficients follow the bit every 0.25 m).
Not modelled: the torque-curvature terms of the stiff contact force (Q Wp, m_t w; present in the
quasi-static solve, zero without rotation).  The wall clearance is not modelled here
(docs/clearance.md): the reference is the zero-clearance stiff (or soft) solve, whose contact law is
Eq. 18's.

Friction, the bit-rock law and the integrator: :mod:`torquedrag.dynamics.kernel`.
"""
from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, replace

import numpy as np

from ..api import Prepared, prepare
from ..errors import InputError, SolverError, check_finite
from ..scenario import Scenario
from ..solver import kernel as skn
from ..solver.core import _profiles, _profiles_compiled, _solve_fast, coefficients, run_march, solve_on_grid
from ..solver.grid import td_tolerance_m
from ..solver.motion import Motion
from ..units import G, RPM
from . import kernel as kn
from .stepper import MAX_RPM, OPERATION_CODES, StepOutputs, StepperParams, _check_inputs, operation_code

#: Poisson's ratio of steel (shear modulus G = E / (2 (1 + nu)))
POISSON = 0.3
#: the node coefficients are re-evaluated when the bit has moved this far [m] (weight error w x 0.25 m)
GEOMETRY_TOLERANCE_m = 0.25
#: the stick-slip severity is 0 when the mean bit speed over the window is below this [1/min]
MIN_MEAN_RPM = 1.0
#: operation code of a string sitting on bottom with the bit turning (drilling) [see OPERATION_CODES]


def _interp_rows(x: np.ndarray, xp: np.ndarray, table: np.ndarray) -> np.ndarray:
    """np.interp(x, xp, row) for every row of ``table`` (rows, len(xp)) with one bisection; x within [xp[0], xp[-1]]
    (clamped)."""
    j = np.clip(np.searchsorted(xp, x, side="right") - 1, 0, len(xp) - 2)
    x0 = xp[j]
    f = np.clip((x - x0) / (xp[j + 1] - x0), 0.0, 1.0)
    lo = table[:, j]
    return lo + f * (table[:, j + 1] - lo)


@dataclass(frozen=True)
class ElasticParams:
    """Parameters of the string in time (SI).

    elements: number of elements along the string in hole [1], 4..2000.
    static_friction_ratio: mu_static / mu_kinetic [1], >= 1 (1: Coulomb, static = kinetic).
    stribeck_velocity_m_per_s: slip speed over which friction decays from static to kinetic [m/s];
        0 = a jump at the onset of slip.
    rock_specific_energy_Pa: intrinsic specific energy eps of the rock (Detournay & Defourny 1992) [Pa].
    bit_cutting_ratio: zeta of the same law [1] (W = zeta eps a d, T = eps a^2 d / 2).
    bit_radius_m: bit radius a [m]; None = half the hole diameter.
    first_mode_damping: Kelvin-Voigt damping ratio of the first fixed-free axial and torsional modes [1],
        in [0, 0.5] (implicit: it does not limit the sub-step).
    cfl: time step / (ds / c) [1], in (0, 0.8].
    refresh_m: the contact profile is solved again after the bit moved this far [m].
    stick_slip_window_s: window of the stick-slip severity [s].
    """

    elements: int = 100
    static_friction_ratio: float = 1.0
    stribeck_velocity_m_per_s: float = 0.0
    rock_specific_energy_Pa: float = 100e6
    bit_cutting_ratio: float = 0.8
    bit_radius_m: float | None = None
    first_mode_damping: float = 0.05
    cfl: float = 0.6
    refresh_m: float = 1.0
    stick_slip_window_s: float = 10.0

    def __post_init__(self):
        w = "elastic string parameters"
        if isinstance(self.elements, bool) or not isinstance(self.elements, (int, np.integer)) \
                or not 4 <= int(self.elements) <= 2000:
            raise InputError(w, "elements", self.elements, "expected a whole number of elements in [4, 2000]")
        r = check_finite(w, "static_friction_ratio", self.static_friction_ratio)
        if not 1.0 <= r <= 5.0:
            raise InputError(w, "static_friction_ratio", r, "expected mu_static / mu_kinetic in [1, 5]")
        for name in ("stribeck_velocity_m_per_s", "refresh_m"):
            if check_finite(w, name, getattr(self, name)) < 0:
                raise InputError(w, name, getattr(self, name), "expected a value >= 0")
        for name in ("rock_specific_energy_Pa", "bit_cutting_ratio", "stick_slip_window_s"):
            if check_finite(w, name, getattr(self, name)) <= 0:
                raise InputError(w, name, getattr(self, name), "expected a value > 0")
        if self.bit_radius_m is not None and check_finite(w, "bit_radius_m", self.bit_radius_m) <= 0:
            raise InputError(w, "bit_radius_m", self.bit_radius_m, "expected a bit radius > 0 m")
        if not 0.0 <= check_finite(w, "first_mode_damping", self.first_mode_damping) <= 0.5:
            raise InputError(w, "first_mode_damping", self.first_mode_damping, "expected a damping ratio in [0, 0.5]")
        if not 0.0 < check_finite(w, "cfl", self.cfl) <= 0.8:
            raise InputError(w, "cfl", self.cfl, "expected a Courant number in (0, 0.8]")


class ElasticString:
    """The string in time; see the module docstring.  SI units; inputs as the quasi-static stepper's.

    ``bit_depth_m``: None = the scenario's operation bit depth, else TD.  ``hole_depth_m``: the hole
    bottom, None = TD (the bit tags bottom there; drilling deepens it past TD along the last tangent).
    """

    def __init__(self, prepared: Prepared, params: StepperParams = StepperParams(),
                 elastic: ElasticParams = ElasticParams(), bit_depth_m: float | None = None,
                 hole_depth_m: float | None = None):
        if not isinstance(prepared, Prepared):
            raise InputError("ElasticString", "prepared", type(prepared).__name__,
                             "expected a torquedrag.Prepared (torquedrag.prepare(scenario))")
        if not isinstance(elastic, ElasticParams):
            raise InputError("ElasticString", "elastic", type(elastic).__name__, "expected an ElasticParams")
        self._prep = prepared
        sc = prepared.scenario
        self._ep = elastic
        self._r_ref_m = float(sc.string.sections[-1].contact_radius_m)
        self._v_reg = float(sc.model.velocity_regularization_m_per_s)
        self._limits = dict(sc.tables.get("rig_limits", {}) or {})
        self.set_params(params)
        td = self.total_depth_m
        if bit_depth_m is None:
            bit_depth_m = sc.operation.bit_depth_m if sc.operation.bit_depth_m is not None else td
        L = check_finite("ElasticString", "bit_depth_m", bit_depth_m)
        if not 0.0 < L <= td + td_tolerance_m(td):
            raise InputError("ElasticString", "bit_depth_m", L, f"expected a bit depth in (0, {td:.3f}] m MD")
        H = td if hole_depth_m is None else check_finite("ElasticString", "hole_depth_m", hole_depth_m)
        if H < min(L, td) - 1e-9:
            raise InputError("ElasticString", "hole_depth_m", H, f"expected a hole depth >= the bit depth {L:.3f} m")
        n = int(elastic.elements)
        self._n = n
        self._st = np.array([min(L, td), H, 0.0])
        self._sv = np.zeros((4, n + 1))       # v, w (nodes); T, Q (elements, last column unused)
        self._v, self._w = self._sv[0], self._sv[1]
        self._T, self._Q = self._sv[2, :n], self._sv[3, :n]
        self._cf = np.zeros((len(kn.COEFFICIENTS), n + 1))
        self._saved = (np.zeros((4, n + 1)), np.zeros(3))
        self._scr = np.zeros((8, n + 1))
        self._out = np.zeros(kn.N_OUT)
        self._inp = np.zeros(kn.N_INP)
        self._inp_key = None
        self._ref_L = None
        self._geom_L = None
        self._initialized = False
        self._sec_part = None
        if len(sc.string.sections) == 1:
            self._sec_part = self._section_part(0.0, None, None)
        self._window: deque = deque()   # (time, rpm sum, count, step min, step max) of each step in the window
        self._mono_min: deque = deque(); self._mono_max: deque = deque()   # the window's running min / max
        self._wsum = 0.0; self._wcnt = 0.0
        self._time_s = 0.0
        self._last: StepOutputs | None = None
        bit_r = elastic.bit_radius_m if elastic.bit_radius_m is not None else 0.5 * sc.hole.diameter_m
        self._bit_r = float(bit_r)

    @classmethod
    def from_scenario(cls, scenario: Scenario, *, ds_m: float | None = None, params: StepperParams = StepperParams(),
                      elastic: ElasticParams = ElasticParams(), bit_depth_m: float | None = None) -> "ElasticString":
        """Prepare ``scenario`` once (T&D grid spacing ``ds_m`` [m], None: the scenario's) and wrap it."""
        return cls(prepare(scenario, ds_m), params, elastic, bit_depth_m)

    # ------------------------------------------------------------------ properties
    prepared = property(lambda self: self._prep)
    scenario = property(lambda self: self._prep.scenario)
    params = property(lambda self: self._params)
    elastic_params = property(lambda self: self._ep)
    r_ref_m = property(lambda self: self._r_ref_m)
    elements = property(lambda self: self._n)

    @property
    def total_depth_m(self) -> float:
        return self._prep.grid.total_md_m

    @property
    def node_spacing_m(self) -> float:
        """T&D grid spacing [m] (the element length is bit depth / elements)."""
        return float(self._prep.grid.h_m)

    @property
    def bit_depth_m(self) -> float:
        return float(self._st[kn.S_L])

    @property
    def hole_depth_m(self) -> float:
        return float(self._st[kn.S_H])

    @property
    def model(self) -> str:
        return self._params.model or self.scenario.model.type

    @property
    def block_weight_N(self) -> float:
        bw = self._params.block_weight_N
        return float(self.scenario.block_weight_N if bw is None else bw)

    @property
    def time_step_s(self) -> float:
        """Internal (sub-)step bound [s]: cfl x the shortest element transit time ds / c."""
        self._geometry()
        return self._h_max

    @property
    def state(self) -> dict:
        """The full state as plain lists (for FMU get/set state)."""
        return {"v": self._v.tolist(), "w": self._w.tolist(), "T": self._T.tolist(), "Q": self._Q.tolist(),
                "st": self._st.tolist(), "init": self._initialized, "time": self._time_s,
                "wsum": self._wsum, "wcnt": self._wcnt,         # the running sums, not re-added (round-off)
                "window": [list(e) for e in self._window],
                # the bit depths of the contact profile and of the element coefficients in use (they are
                # refreshed only after the bit moved far): restored, the next steps equal the continuation
                "geometry_at": [-1.0 if self._ref_L is None else float(self._ref_L),
                                -1.0 if self._geom_L is None else float(self._geom_L)]}

    def set_state(self, s: dict) -> None:
        self._v[:] = s["v"]; self._w[:] = s["w"]; self._T[:] = s["T"]; self._Q[:] = s["Q"]  # views of _sv
        self._st[:] = s["st"]
        self._initialized = bool(s["init"])
        self._time_s = float(s["time"])
        self._inp_key = None
        self._window = deque()
        self._mono_min, self._mono_max = deque(), deque()
        self._wsum = self._wcnt = 0.0
        for t, s_, c_, lo, hi in s["window"]:
            self._window.append((t, s_, c_, lo, hi))
            self._wsum += s_; self._wcnt += c_
            self._push_extremes(t, lo, hi)
        if "wsum" in s:
            self._wsum, self._wcnt = float(s["wsum"]), float(s["wcnt"])
        self._ref_L = self._geom_L = None
        ref_L, geom_L = s.get("geometry_at", (-1.0, -1.0))
        if ref_L > 0.0:
            self._reference(float(ref_L))
        if geom_L > 0.0:   # the coefficients as they were computed, at that bit depth
            self._geometry(float(geom_L))

    #: the quasi-static stepper's static-friction memory has no meaning here (friction is a state)
    friction_memory = None

    def set_friction_memory(self, direction) -> None:  # noqa: D401 - interface of StringStepper
        """No-op: the elastic string's friction state is its velocity and force field (:attr:`state`)."""

    def set_params(self, params: StepperParams) -> None:
        if not isinstance(params, StepperParams):
            raise InputError("ElasticString", "params", type(params).__name__, "expected a StepperParams")
        if params == getattr(self, "_params", None):
            return                        # unchanged: keep the cached profiles (exact FMU state restore)
        old_model = self.model if hasattr(self, "_params") else None
        hole = self.scenario.hole
        if params.friction_factor is not None:
            hole = replace(hole, friction=hole.friction.scaled_to(params.friction_factor))
        self._params, self._hole = params, hole
        # re-evaluate the cached profiles at the depths they were made at: the frictionless reference depends
        # on the model only, the node coefficients on the friction too
        ref_L, geom_L = getattr(self, "_ref_L", None), getattr(self, "_geom_L", None)
        if ref_L is not None and self.model != old_model:
            self._reference(ref_L)
        if geom_L is not None:
            self._geom_L = None
            self._geometry(geom_L)

    def operation_code(self, axial_velocity_m_per_s: float, rpm: float) -> int:
        return operation_code(axial_velocity_m_per_s, rpm, self._r_ref_m, self._v_reg)

    # ------------------------------------------------------------------ geometry and loads
    def _solve(self, L: float, a: float = 0.0, rpm: float = 0.0, frictionless: bool = True, wob=0.0, tob=0.0):
        sc = self.scenario
        hole = replace(self._hole, friction=self._hole.friction.scaled_to(0.0)) if frictionless else self._hole
        return solve_on_grid(self._prep.grid, sc.string, hole, sc.fluid,
                             Motion(axial_velocity_m_per_s=a, rpm=rpm, operation="elastic reference"),
                             model=self.model, bit_depth_m=min(L, self.total_depth_m), weight_on_bit_N=wob,
                             torque_on_bit_Nm=tob, block_weight_N=0.0, v_reg_m_per_s=self._v_reg, profiles=True,
                             rig_limits={}, buckling=True, clearance=False)  # its contact law is Eq. 18's

    def _reference(self, L: float) -> None:
        """Frictionless T&D profile at bit depth L: axial force T0, contact components and curvature, and the
        buckled-contact coefficients (qa, qb, qf, hc of the march: solver.kernel._buckled).

        The solve's march and profiles without its checks (they are not needed here): the compiled kernel
        (solve_string + profile_nodes), or the numpy path without numba.
        """
        sc = self.scenario
        grid = self._prep.grid
        hole = replace(self._hole, friction=self._hole.friction.scaled_to(0.0))
        motion = Motion(axial_velocity_m_per_s=0.0, rpm=0.0, operation="elastic reference")
        Lc = grid.bit_depth(min(L, self.total_depth_m))
        model = self.model
        if skn.COMPILED:
            coef, T0, Q, X, _, _ = _solve_fast(grid, sc.string, hole, sc.fluid, motion, model, Lc, self._v_reg,
                                               0.0, 0.0, True, True)
            p, _, _ = _profiles_compiled(grid, coef, T0, Q, X, Lc, model, hole)
            qa, qb, qf, hc, pc = (coef[r] for r in (skn.C_QA, skn.C_QB, skn.C_QF, skn.C_HC, skn.C_PC))
        else:
            sg = grid.truncate(Lc)
            c = coefficients(sg, sc.string, hole, sc.fluid, motion, model, self._v_reg, Lc, True)
            T0, Q, X, _ = run_march(c, 0.0, 0.0)
            p = _profiles(sg, c, T0, Q, X, stiff=model == "stiff")
            qa, qb, qf, hc, pc = c.qa, c.qb, c.qf, c.hc, c.pc
        md = np.asarray(p.md_m, float)
        T0 = np.asarray(T0, float)
        if not np.all(np.isfinite(T0)):
            raise SolverError(f"the frictionless reference solve at bit depth {L:.2f} m is not finite")
        kR = np.asarray(p.curvature_1_per_m, float)
        self._ref = (md, T0, np.asarray(p.contact_normal_N_per_m, float) + T0 * kR,
                     np.asarray(p.contact_binormal_N_per_m, float), kR, np.array(qa), np.array(qb), np.array(qf),
                     np.array(hc), np.concatenate([[0.0], np.cumsum(pc)]))
        # cumulative integrals (trapezoid) of An, Ab, kR, kR ahead of TD (0), qa, qb on the reference nodes and
        # one far point (the last values held: beyond the reference, or drilled ahead of TD), for the node
        # averages of _geometry; T0 extended linearly below the reference bit; qf, hc point values
        An, Ab = self._ref[2], self._ref[3]
        mde = np.append(md, md[-1] + 1e6)
        seg = np.diff(mde)
        rows = np.vstack([An, Ab, kR, kR, qa, qb])
        ve = np.concatenate([rows, rows[:, -1:]], axis=1)
        ve[3, -1] = 0.0
        cum = np.zeros((6, len(mde)))
        np.cumsum(0.5 * (ve[:, 1:] + ve[:, :-1]) * seg, axis=1, out=cum[:, 1:])
        slope = (T0[-1] - T0[-2]) / max(md[-1] - md[-2], 1e-12) if len(md) > 1 else 0.0
        point = np.vstack([np.append(T0, T0[-1] + slope * 1e6), np.append(qf, qf[-1]), np.append(hc, hc[-1])])
        self._rtab = (mde, cum, point)
        self._ref_L = L

    def _geometry(self, at_L: float | None = None) -> None:
        """Per-node and per-element coefficients at the current bit depth, or ``at_L`` [m] (a restored state's;
        cheap; cached while L stays)."""
        L = float(self._st[kn.S_L]) if at_L is None else float(at_L)
        if self._ref_L is None or abs(L - self._ref_L) > self._ep.refresh_m:
            self._reference(L)
            self._geom_L = None
        if self._geom_L is not None and abs(L - self._geom_L) <= GEOMETRY_TOLERANCE_m:
            return
        sc = self.scenario
        n = self._n
        ds = L / n
        s = np.linspace(0.0, L, n + 1)
        lo, hi = s[:-1], s[1:]
        half = 0.5 * ds
        sp = self._sec_part if len(sc.string.sections) == 1 else None
        if sp is None:
            sp = self._section_part(L, lo, hi)
        m_u, J_u, r, EA, GJ, m_e, ca_speed, ct_speed, c_a, c_t = sp
        m = ds * m_u
        J = ds * J_u
        a_i = np.maximum(s - half, 0.0)
        b_i = np.minimum(s + half, L)
        ln = b_i - a_i
        md, pcum = self._ref[0], self._ref[-1]
        mde, cum, point = self._rtab
        # node values averaged over each node's length [a_i, b_i] (the T&D grid is finer than the elements:
        # point values would sample a build's start or a knot's kink by where the node happens to fall);
        # beyond the reference (drilled ahead of TD, or the bit < refresh_m below it): the last values, and a
        # straight hole (no curvature) ahead of TD.  One bisection for all rows (_interp_rows).
        ends = np.concatenate([a_i, b_i])
        ci = _interp_rows(ends, mde, cum)
        w_ = np.maximum(ln, 1e-9)
        av = (ci[:, n + 1:] - ci[:, :n + 1]) / w_
        An_i, Ab_i = av[0], av[1]
        kR_i = av[3] if L > self.total_depth_m + 1e-9 else av[2]
        qa_i, qb_i = av[4], av[5]
        pt = _interp_rows(np.concatenate([ends, s]), mde, point)
        # gravity and bending load of each node's length: differences of the frictionless axial force
        p = pt[0, :n + 1] - pt[0, n + 1:2 * n + 2]
        # buckled contact (Mitchell, as the march): lateral load q^2 = qa + qb T + kR^2 T^2, floor qf, r/(4 EI)
        qf_i, hc_i = pt[1, 2 * n + 2:], pt[2, 2 * n + 2:]
        # concentrated wall forces (the march's pc, at the reference nodes) of each node's length, per length
        k = np.searchsorted(md, ends, side="right")
        P_i = pcum[k[n + 1:]] - pcum[k[:n + 1]]
        P_i[0] += pcum[1] if a_i[0] <= md[0] else 0.0
        mu = self._hole.friction.cell_average(a_i, np.maximum(b_i, a_i + 1e-9))
        zeta = self._ep.first_mode_damping
        beta_a = 2.0 * zeta / (math.pi * c_a / (2.0 * L))
        beta_t = 2.0 * zeta / (math.pi * c_t / (2.0 * L))
        self._c = dict(m=m, J=J, r=r, ka=EA / ds, kt=GJ / ds, ca=beta_a * EA / ds, ct=beta_t * GJ / ds, p=p,
                       An=An_i, Ab=Ab_i, kR=kR_i, ln=ln, mu=mu, qa=qa_i, qb=qb_i, qf=qf_i, hc=hc_i,
                       xp=P_i / np.maximum(ln, 1e-9))
        for k, name in enumerate(kn.COEFFICIENTS):
            a_ = self._c[name]
            self._cf[k, :len(a_)] = a_
        self._EA, self._GJ, self._ds = EA, GJ, ds
        self._stretch_p = self._pressure_stretch(L, lo, hi)
        self._flex_a, self._flex_t = ds / EA, ds / GJ
        # explicit bound of the wave part (friction and damping are implicit): h < ds / c
        self._h_max = self._ep.cfl * ds / max(ca_speed.max(), ct_speed.max())
        self._wave = (c_a, c_t)
        # rock contact: penalty as stiff as the last element, damped at half critical with the bit node mass
        self._k_c = float(EA[-1] / ds)
        self._c_c = float(math.sqrt(self._k_c * m[-1]))
        self._geom_L = L

    def _pressure_stretch(self, L: float, lo: np.ndarray, hi: np.ndarray) -> float:
        """The Poisson (ballooning) part of the stretch [m] of the elements [lo, hi]: the mud pressure inside
        and outside, rho g TVD at each element's middle (torquedrag.string.stretch, Lubinski et al. 1962); the
        stretch from the true force is F/EA plus this."""
        sc = self.scenario
        secs = sc.string.sections
        tvd = np.interp(0.5 * (lo + hi), self._prep.grid.s_m, self._prep.grid.pos_m[:, 2])
        pmud = sc.fluid.mud_density_kg_per_m3 * G * tvd
        # pressure_strain with the same mud inside and out, p_i = p_o = p: (1 - 2 nu) p (A_i - A_o) / (E A_s)
        # = -(1 - 2 nu) p / E (A_o - A_i = A_s), whatever the diameters (refreshed with the geometry: kept cheap)
        E = (secs[0].youngs_modulus_Pa if len(secs) == 1 else
             sc.string.property_profile([s_.youngs_modulus_Pa for s_ in secs], L, lo, hi))
        return float(-(1.0 - 2.0 * POISSON) * np.sum(pmud / E * (hi - lo)))

    def _section_part(self, L: float, lo: np.ndarray, hi: np.ndarray) -> tuple:
        """Section values of the elements [lo, hi] (cell-averaged over the sections, which move with the bit
        at L): node mass and polar inertia per element length, contact radius, EA, GJ, mass per length, wave
        speeds and their means.  For a one-section string it does not depend on L: kept (``_sec_part``)."""
        sc = self.scenario
        n = self._n
        secs = sc.string.sections
        mass = [s_.weight_in_air_N_per_m() / G for s_ in secs]
        area = [s_.area_m2 for s_ in secs]
        jp = [2.0 * s_.inertia_m4 for s_ in secs]
        E = [s_.youngs_modulus_Pa for s_ in secs]
        if len(secs) == 1:
            prop = lambda vals: np.full(n, float(vals[0]))  # noqa: E731
        else:
            prop = lambda vals: sc.string.property_profile(vals, L, lo, hi)  # noqa: E731
        m_e = prop(mass)
        EA = prop([e * a for e, a in zip(E, area)])
        GJ = prop([e / (2.0 * (1.0 + POISSON)) * j for e, j in zip(E, jp)])
        J_e = prop([mm / a * j for mm, a, j in zip(mass, area, jp)])
        r_e = prop([s_.contact_radius_m for s_ in secs])
        m = np.zeros(n + 1); J = np.zeros(n + 1); r = np.zeros(n + 1)
        m[:-1] += 0.5 * m_e; m[1:] += 0.5 * m_e
        J[:-1] += 0.5 * J_e; J[1:] += 0.5 * J_e
        r[:-1] += 0.5 * r_e; r[1:] += 0.5 * r_e
        r[0] = r_e[0]; r[-1] = r_e[-1]
        ca_speed = np.sqrt(EA / m_e)
        ct_speed = np.sqrt(GJ / J_e)
        return m, J, r, EA, GJ, m_e, ca_speed, ct_speed, float(np.mean(ca_speed)), float(np.mean(ct_speed))

    @property
    def wave_speeds_m_per_s(self) -> tuple[float, float]:
        """Mean axial and torsional wave speeds sqrt(EA/m), sqrt(GJ/(m J/A)) [m/s] of the string in hole."""
        self._geometry()
        return self._wave

    # ------------------------------------------------------------------ initial state
    def initialize(self, axial_velocity_m_per_s: float = 0.0, rpm: float = 0.0, weight_on_bit_N: float = 0.0,
                   torque_on_bit_Nm: float = 0.0) -> None:
        """Start from the quasi-static solve for the given motion (at rest: the frictionless hanging string)."""
        a, rpm, wob, tob = _check_inputs("ElasticString.initialize", axial_velocity_m_per_s, rpm,
                                         weight_on_bit_N, torque_on_bit_Nm)
        self._geometry()
        L = self.bit_depth_m
        n = self._n
        mid = (np.arange(n) + 0.5) * (L / n)
        if a == 0.0 and rpm == 0.0:
            # the discrete equilibrium of the frictionless string: node loads summed from the bit
            c = self._c
            T = np.empty(n)
            acc = -wob
            for e in range(n - 1, -1, -1):
                acc += c["p"][e + 1]
                T[e] = acc
            self._T[:] = T
            self._Q[:] = tob
        else:
            r = self._solve(L, a, rpm, frictionless=False, wob=wob, tob=tob)
            md = r.profiles.md_m
            self._T[:] = np.interp(mid, md, r.profiles.axial_force_N)
            self._Q[:] = np.interp(mid, md, r.profiles.torque_Nm)
        self._v[:] = -a
        self._w[:] = rpm * RPM
        self._initialized = True

    # ------------------------------------------------------------------ stepping
    def outputs(self, axial_velocity_m_per_s: float = 0.0, rpm: float = 0.0, weight_on_bit_N: float = 0.0,
                torque_on_bit_Nm: float = 0.0) -> StepOutputs:
        """Outputs of the current state (initialising it from the quasi-static solve the first time)."""
        a, rpm, wob, tob = _check_inputs("ElasticString.outputs", axial_velocity_m_per_s, rpm,
                                         weight_on_bit_N, torque_on_bit_Nm)
        if not self._initialized:
            self.initialize(a, rpm, wob, tob)
        if self._last is None:
            self._run(0, 0.0, a, rpm, wob, tob)
            self._last = self._collect(a, rpm, wob, tob)
        return self._last

    def _run(self, n_sub: int, h: float, a: float, rpm: float, wob: float, tob: float) -> None:
        key = (a, rpm, wob, tob, self._geom_L, self._params)
        if key != self._inp_key:
            self._set_inputs(a, rpm, wob, tob)
            self._inp_key = key
        out = self._out
        out[:] = 0.0
        out[kn.O_RPM_MIN] = math.inf
        out[kn.O_RPM_MAX] = -math.inf
        kn.advance(int(n_sub), float(h), self._n, self._sv, self._cf, self._inp, self._st, out, self._scr)
        if n_sub == 0:
            brpm = self._w[-1] / RPM
            out[kn.O_RPM_MIN] = out[kn.O_RPM_MAX] = out[kn.O_RPM_SUM] = brpm
            out[kn.O_N] = 1.0
            self._static_outputs()

    def _set_inputs(self, a: float, rpm: float, wob: float, tob: float) -> None:
        inp = self._inp
        inp[kn.I_V_TOP] = -a
        inp[kn.I_W_TOP] = rpm * RPM
        inp[kn.I_W_BLOCK] = self.block_weight_N
        inp[kn.I_M_BLOCK] = self.block_weight_N / G
        inp[kn.I_WOB_EXT] = wob
        inp[kn.I_TOB_EXT] = tob
        inp[kn.I_MU_RATIO] = self._ep.static_friction_ratio
        inp[kn.I_V_S] = self._ep.stribeck_velocity_m_per_s
        inp[kn.I_K_C] = self._k_c
        inp[kn.I_C_C] = self._c_c
        eps, zeta = self._ep.rock_specific_energy_Pa, self._ep.bit_cutting_ratio
        inp[kn.I_CUT] = 1.0 / (self._bit_r * zeta * eps)
        inp[kn.I_TOBC] = self._bit_r / (2.0 * zeta)

    def _static_outputs(self) -> None:
        """Hook force and surface torque of the current state without stepping (at t = 0)."""
        c = self._c
        self._out[kn.O_HOOK] = self._T[0] + c["p"][0]
        self._out[kn.O_TORQUE] = self._Q[0]
        tn = np.concatenate([[self._T[0]], 0.5 * (self._T[:-1] + self._T[1:]), [0.5 * self._T[-1]]])
        x = np.hypot(c["An"] - tn * c["kR"], c["Ab"])
        x = x + np.array([kn._buckled(float(t), *(float(c[k][i]) for k in ("qa", "qb")), float(c["kR"][i]) ** 2,
                                      float(c["qf"][i]), float(c["hc"][i])) for i, t in enumerate(tn)])
        self._out[kn.O_XMAX] = float(x.max())
        pen = self._st[kn.S_L] - self._st[kn.S_H]
        self._out[kn.O_WOB] = max(self._k_c * pen, 0.0) if pen > 0 else 0.0

    def step(self, dt_s: float, axial_velocity_m_per_s: float, rpm: float, weight_on_bit_N: float = 0.0,
             torque_on_bit_Nm: float = 0.0) -> StepOutputs:
        """Advance by ``dt_s`` [s] with the inputs held (sub-steps as the stability limit needs).

        Atomic: on an error (bad input, the bit would leave the hole) the state is unchanged.
        """
        a, rpm, wob, tob = _check_inputs("ElasticString.step", axial_velocity_m_per_s, rpm,
                                         weight_on_bit_N, torque_on_bit_Nm)
        dt = check_finite("ElasticString.step", "dt_s", dt_s)
        if dt < 0:
            raise InputError("ElasticString.step", "dt_s", dt_s, "expected a time step >= 0 s")
        if not self._initialized:
            self.initialize(0.0, 0.0)
        np.copyto(self._saved[0], self._sv)
        np.copyto(self._saved[1], self._st)
        try:
            self._geometry()
            n_sub = math.ceil(dt / self._h_max * (1.0 - 1e-12)) if dt > 0 else 0
            # refresh the geometry within a long step if the bit would move far
            remaining = n_sub
            h = dt / n_sub if n_sub else 0.0
            stats = [math.inf, -math.inf, 0.0, 0.0]
            while remaining > 0:
                if not (self.bit_depth_m > 0.0):   # the string would be gone: never step a string of length <= 0
                    break
                self._geometry()
                if h > 0.9 * self._h_max / self._ep.cfl:   # the string shortened so much within the step that the
                    rest = remaining * h    # sub-step nears its stability limit ds / c: the rest takes shorter ones
                    remaining = math.ceil(rest / self._h_max * (1.0 - 1e-12))
                    h = rest / remaining
                chunk = remaining
                vb = abs(self._v[-1]) + abs(a)
                if vb > 0:
                    chunk = min(remaining, max(1, int(0.5 * self._ds / max(vb * h, 1e-300))))
                self._run(chunk, h, a, rpm, wob, tob)
                o = self._out
                stats = [min(stats[0], o[kn.O_RPM_MIN]), max(stats[1], o[kn.O_RPM_MAX]), stats[2] + o[kn.O_RPM_SUM],
                         stats[3] + o[kn.O_N]]
                remaining -= chunk
            if n_sub == 0:
                self._run(0, 0.0, a, rpm, wob, tob)
                o = self._out
                stats = [o[kn.O_RPM_MIN], o[kn.O_RPM_MAX], o[kn.O_RPM_SUM], o[kn.O_N]]
            L = self.bit_depth_m
            if not (L > 0.0):
                raise InputError("ElasticString.step", "bit_depth_m", L,
                                 "the bit would leave the hole: stop pulling before the bit reaches the surface")
            if not math.isfinite(float(self._sv.sum())):
                raise SolverError("the elastic string diverged (non-finite state); reduce cfl or the element count")
            self._time_s += dt
            self._push_window(self._time_s, stats)
            out = self._collect(a, rpm, wob, tob)
        except Exception:
            np.copyto(self._sv, self._saved[0])
            np.copyto(self._st, self._saved[1])
            self._geom_L = None
            raise
        self._last = out
        return out

    def _push_window(self, t: float, stats) -> None:
        self._window.append((t, stats[2], stats[3], stats[0], stats[1]))
        self._wsum += stats[2]; self._wcnt += stats[3]
        self._push_extremes(t, stats[0], stats[1])
        cut = t - self._ep.stick_slip_window_s + 1e-9
        while self._window and self._window[0][0] <= cut:
            _, s_, c_, _, _ = self._window.popleft()
            self._wsum -= s_; self._wcnt -= c_
        for mono in (self._mono_min, self._mono_max):
            while mono and mono[0][0] <= cut:
                mono.popleft()

    def _push_extremes(self, t: float, lo: float, hi: float) -> None:
        """Monotonic queues of the window's step minima and maxima (the sliding-window extremum: each entry
        is pushed and popped once, so min/max of the window cost O(1) per step instead of O(window))."""
        mn, mx = self._mono_min, self._mono_max
        while mn and mn[-1][1] >= lo:
            mn.pop()
        mn.append((t, lo))
        while mx and mx[-1][1] <= hi:
            mx.pop()
        mx.append((t, hi))

    def severity(self) -> float:
        """Stick-slip severity (max - min) / mean of the bit rpm over the window [1] (0 below a 1 rpm mean)."""
        if not self._window:
            return 0.0
        lo = self._mono_min[0][1]   # = the window's least step minimum, kept as it slides (_push_extremes)
        hi = self._mono_max[0][1]
        mean = self._wsum / max(self._wcnt, 1.0)
        if abs(mean) < MIN_MEAN_RPM:   # no rotation to speak of
            return 0.0
        return float((hi - lo) / abs(mean))

    def _collect(self, a: float, rpm: float, wob_ext: float, tob_ext: float) -> StepOutputs:
        o = self._out
        bw = self.block_weight_N
        free = self._st[kn.S_FREE] > 0.5
        surface = float(o[kn.O_HOOK])
        hook = max(surface + bw, 0.0)
        torque = float(o[kn.O_TORQUE])
        L = self.bit_depth_m
        H = self.hole_depth_m
        wob = float(o[kn.O_WOB]) + wob_ext
        lock, why = False, ""
        if free:
            lock, why = True, ("the hook carries nothing: the block rests on the string and the surface would have "
                               "to push to go on running in (slack-off lock-up)")
        cap = self._limits.get("max_hookload_N")
        if cap is not None and hook > cap and a > 0:
            lock, why = True, (why + "; " if why else "") + \
                f"dead lock: hookload {hook / 1e3:.1f} kN exceeds the rig capacity {cap / 1e3:.1f} kN"
        tq = self._limits.get("max_torque_Nm")
        if tq is not None and rpm != 0 and abs(torque) > tq:
            lock, why = True, (why + "; " if why else "") + \
                f"cannot rotate: surface torque {torque / 1e3:.2f} kN·m exceeds the top-drive limit {tq / 1e3:.2f} kN·m"
        stretch = float(np.dot(self._T, self._flex_a)) + self._stretch_p
        twist = float(np.dot(self._Q, self._flex_t)) / (2.0 * math.pi)
        return StepOutputs._from_dict({
            "hookload_N": hook, "surface_torque_Nm": torque, "bit_depth_m": L, "surface_axial_force_N": surface,
            "max_contact_force_N_per_m": float(o[kn.O_XMAX]), "lock_up": lock, "lock_up_reason": why,
            "operation_code": self.operation_code(a, rpm), "axial_velocity_m_per_s": a, "rpm": rpm,
            "weight_on_bit_N": wob, "torque_on_bit_Nm": float(o[kn.O_TOB]) + tob_ext,
            "bit_rpm": float(self._w[-1] / RPM), "bit_velocity_m_per_s": float(self._v[-1]), "stretch_m": stretch,
            "twist_turns": twist, "stick_slip_severity": self.severity(),
            "on_bottom": bool(L >= H and o[kn.O_WOB] > 0.0), "hole_depth_m": H, "rop_m_per_s": float(o[kn.O_ROP])})


__all__ = ["ElasticString", "ElasticParams", "POISSON", "MAX_RPM", "OPERATION_CODES"]
