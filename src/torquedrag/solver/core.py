"""Stiff-string (paper Eqs. 13-21) and soft-string solves on a prepared grid.

Both models share the equations; the soft string is the limit EI = 0 without the
torque-curvature coupling (a cable: Johancsik et al. 1984 in differential form,
Sheppard et al. 1987), so the two agree where bending is negligible.
"""
from __future__ import annotations

import weakref
from dataclasses import dataclass

import numpy as np

from ..checks import buckling as bk
from ..checks.evaluate import evaluate, evaluate_trusted, lock_up_state
from ..checks.kernel import COMPILED as COMPILED_CHECKS
from ..errors import InputError, SolverError
from ..string.drillstring import DrillString, Fluid
from ..string.hole import Hole
from . import kernel as kn
from .grid import AxisGrid, StringGrid
from .kernel import march
from .motion import ON_BOTTOM, Motion
from .result import Profiles, TDResult

MODELS = ("stiff", "soft")
_DOWN = np.array([0.0, 0.0, 1.0])
_NO_TABLE = np.empty((kn.C_ROWS, 0))   # the coefficient table of a solve without profiles (not written)


@dataclass(frozen=True, eq=False)
class NodeCoefficients:
    """Everything the march needs, per node (arrays of length n)."""

    md: np.ndarray
    g: np.ndarray
    b: np.ndarray
    cax: np.ndarray
    crot: np.ndarray
    aa: np.ndarray
    ak: np.ndarray
    aW: np.ndarray
    kk: np.ndarray
    WW: np.ndarray
    kW: np.ndarray
    aw: np.ndarray
    Ww: np.ndarray
    qa: np.ndarray      # buckling: lateral load q^2 = qa + qb T + kk T^2, floor qf, Mitchell's hc = r/(4 EI)
    qb: np.ndarray
    qf: np.ndarray
    hc: np.ndarray
    pc: np.ndarray          # concentrated wall force in each node's cell [N] (stiff string)
    # kept for profiles and checks
    od: np.ndarray
    idm: np.ndarray
    E: np.ndarray
    yld: np.ndarray
    gamma: np.ndarray
    mu: np.ndarray
    radius: np.ndarray
    share_ax: np.ndarray
    A0: np.ndarray


def _dot(a, b):
    return np.einsum("ij,ij->i", a, b)


def coefficients(sg: StringGrid, string: DrillString, hole: Hole, fluid: Fluid, motion: Motion,
                 model: str, v_reg_m_per_s: float, bit_md_m: float, buckling: bool = True) -> NodeCoefficients:
    """Combine geometry, string, hole and motion into per-node march coefficients.

    Section properties are length-averaged over each node's cell, so loads change
    continuously as the string moves past the grid.
    """
    if model not in MODELS:
        raise InputError("model", "type", model, f"expected one of {', '.join(MODELS)}")
    secs = string.sections
    lo, hi = sg.cell_lo_m, sg.cell_hi_m
    prof = lambda vals: string.property_profile(vals, bit_md_m, lo, hi)
    gam = prof([s.buoyed_weight(fluid.mud_density_kg_per_m3) for s in secs])
    r = prof([s.contact_radius_m for s in secs])
    mu = hole.friction.cell_average(lo, hi)
    ei_pipe = prof([s.ei_Nm2 for s in secs])
    ei = ei_pipe if model == "stiff" else np.zeros_like(gam)
    od = prof([s.od_m for s in secs])
    idm = prof([s.id_m for s in secs])
    E = prof([s.youngs_modulus_Pa for s in secs])
    yld = prof([np.nan if s.yield_strength_Pa is None else s.yield_strength_Pa for s in secs])
    # buckling (checks.buckling): pipe-body clearance, buoyed weight >= 0, lateral load of the
    # unbuckled pipe q = |w e_perp + T kappa|, floor at Lubinski's vertical load
    clear = np.maximum(0.5 * (hole.diameter_m - od), 1e-6)
    wpos = np.maximum(gam, 0.0)
    hc = clear / (4.0 * ei_pipe)
    qf = hc * (bk.LUBINSKI_VERTICAL_SINUSOIDAL * np.cbrt(ei_pipe * wpos ** 2)) ** 2
    if not buckling:
        hc = np.zeros_like(gam)
    sa, sr = motion.shares(r, v_reg_m_per_s)
    t = sg.t
    eperp = _DOWN[None, :] - t[:, 2:3] * t
    A0 = -gam[:, None] * eperp + ei[:, None] * sg.G
    kap = sg.kappa
    if model == "stiff":
        Wp, w = sg.Wp, sg.w
    else:
        Wp = np.zeros_like(sg.Wp)
        w = np.zeros_like(sg.w)
    return NodeCoefficients(
        md=sg.md_m, g=gam * sg.tz, b=ei * sg.kF, cax=mu * sa, crot=mu * r * sr,
        aa=_dot(A0, A0), ak=_dot(A0, kap), aW=_dot(A0, Wp), kk=_dot(kap, kap), WW=_dot(Wp, Wp),
        kW=_dot(kap, Wp), aw=_dot(A0, w), Ww=_dot(Wp, w), qa=wpos ** 2 * _dot(eperp, eperp),
        qb=2.0 * wpos * _dot(eperp, kap), qf=qf, hc=hc, pc=ei * sg.pc, od=od, idm=idm, E=E, yld=yld,
        gamma=gam, mu=mu, radius=r, share_ax=sa, A0=A0)


def run_march(c: NodeCoefficients, weight_on_bit_N: float, torque_on_bit_Nm: float):
    """March the coefficients; returns (T, Q, X) arrays surface->bit and the divergence node (-1: none)."""
    n = len(c.md)
    T = np.empty(n)
    Q = np.empty(n)
    X = np.empty(n)
    status = march(c.md, c.g, c.b, c.cax, c.crot, c.aa, c.ak, c.aW, c.kk, c.WW, c.kW, c.aw, c.Ww, c.qa, c.qb, c.qf, c.hc,
                   c.pc,
                   -float(weight_on_bit_N), float(torque_on_bit_Nm), T, Q, X)
    if not (np.isfinite(T).all() and np.isfinite(Q).all() and np.isfinite(X).all()):
        raise SolverError("the march produced non-finite forces: check the geometry and inputs")
    return T, Q, X, int(status)


#: tables of frozen inputs, made once per object: id(object) -> (the object(s), the table); the objects are
#: kept, so an id is not reused while its entry lives (at most _TABLES_MAX entries)
_SECTIONS: dict = {}
_FRICTIONS: dict = {}
_TABLES_MAX = 256


def _section_table(string: DrillString, fluid: Fluid) -> np.ndarray:
    """(nsec, kernel.S_COLS) section values from the bit up, as coefficients() uses them (made once per
    string and fluid: both are frozen; the table is not to be modified)."""
    hit = _SECTIONS.get(id(string))
    if hit is not None and hit[0] is string and hit[1] is fluid:
        return hit[2]
    tab = _make_section_table(string, fluid)
    if len(_SECTIONS) >= _TABLES_MAX:
        _SECTIONS.clear()
    _SECTIONS[id(string)] = (string, fluid, tab)
    return tab


def _friction_table(friction) -> np.ndarray:
    """(2, intervals) friction interval tops [m] and factors of a (frozen) FrictionProfile, made once."""
    hit = _FRICTIONS.get(id(friction))
    if hit is not None and hit[0] is friction:
        return hit[1]
    tab = np.array((friction.top_md_m, friction.mu))
    if len(_FRICTIONS) >= _TABLES_MAX:
        _FRICTIONS.clear()
    _FRICTIONS[id(friction)] = (friction, tab)
    return tab


def _make_section_table(string: DrillString, fluid: Fluid) -> np.ndarray:
    rho = fluid.mud_density_kg_per_m3
    return np.array([(np.inf if s.length_m is None else s.length_m, s.buoyed_weight(rho), s.contact_radius_m,
                      s.ei_Nm2, s.od_m, s.id_m, s.youngs_modulus_Pa,
                      np.nan if s.yield_strength_Pa is None else s.yield_strength_Pa, s.half_joint_length_m,
                      kn.UNKNOWN_TORQUE_Nm if s.effective_makeup_torque_Nm is None else s.effective_makeup_torque_Nm)
                     for s in string.sections])


def _table_coefficients(coef: np.ndarray, sg: StringGrid, model: str) -> NodeCoefficients:
    """NodeCoefficients from the kernel's coefficient table (filled with full=True); A0 from the grid vectors."""
    t = sg.t
    ei = coef[kn.C_EI] if model == "stiff" else np.zeros(len(t))
    A0 = -coef[kn.C_GAM][:, None] * (_DOWN[None, :] - t[:, 2:3] * t) + ei[:, None] * sg.G
    return NodeCoefficients(
        md=coef[kn.C_MD], g=coef[kn.C_G], b=coef[kn.C_B], cax=coef[kn.C_CAX], crot=coef[kn.C_CROT],
        aa=coef[kn.C_AA], ak=coef[kn.C_AK], aW=coef[kn.C_AW], kk=coef[kn.C_KK], WW=coef[kn.C_WW], kW=coef[kn.C_KW],
        aw=coef[kn.C_AWW], Ww=coef[kn.C_WWW], qa=coef[kn.C_QA], qb=coef[kn.C_QB], qf=coef[kn.C_QF],
        hc=coef[kn.C_HC], pc=coef[kn.C_PC], od=coef[kn.C_OD], idm=coef[kn.C_ID], E=coef[kn.C_E], yld=coef[kn.C_YLD],
        gamma=coef[kn.C_GAM], mu=coef[kn.C_MU], radius=coef[kn.C_R], share_ax=coef[kn.C_SA], A0=A0)


def _solve_fast(grid: AxisGrid, string: DrillString, hole: Hole, fluid: Fluid, motion: Motion, model: str,
                L: float, v_reg_m_per_s: float, weight_on_bit_N: float, torque_on_bit_Nm: float,
                buckling: bool, full: bool, table: int = 2):
    """The compiled path (kernel.solve_string): (coef table, T, Q, X, status, max X).

    ``table``: the rows of the coefficient table filled (kernel.solve_string): 2 all, 1 those profiles and
    checks read, 0 none (coef is then an empty array): a solve without profiles.
    """
    m = kn.bit_cell(L, grid.h_m)
    n = m + 2
    coef = np.empty((kn.C_ROWS, n)) if table else _NO_TABLE
    T = np.empty(n)
    Q = np.empty(n)
    X = np.empty(n)
    status, finite, xmax = kn.solve_string(
        grid.half, grid.node_dots, grid.h_m, L, grid.total_md_m, m, _section_table(string, fluid),
        _friction_table(hole.friction), float(hole.diameter_m), float(motion.axial_velocity_m_per_s),
        float(motion.omega_rad_per_s), float(v_reg_m_per_s) ** 2, model == "stiff", bool(buckling), bool(full),
        int(table), -float(weight_on_bit_N), float(torque_on_bit_Nm), coef, T, Q, X)
    if not finite:
        raise SolverError("the march produced non-finite forces: check the geometry and inputs")
    return coef, T, Q, X, int(status), float(xmax)


def solve_on_grid(grid: AxisGrid, string: DrillString, hole: Hole, fluid: Fluid, motion: Motion, *,
                  model: str = "stiff", bit_depth_m: float | None = None, weight_on_bit_N: float = 0.0,
                  torque_on_bit_Nm: float = 0.0, block_weight_N: float = 0.0,
                  v_reg_m_per_s: float = 1e-3, notes: tuple[str, ...] = (),
                  profiles: bool = True, rig_limits: dict | None = None, buckling: bool = True,
                  joint_length_m: float = 9.144, clearance: bool = True,
                  clearance_override_m: float | None = None) -> TDResult:
    """Solve Eq. (21) from the bit (F_t = -WOB, torque = TOB) to the surface.

    With ``profiles`` the engineering checks (buckling, strength, lock-up) are evaluated
    too; without, only the lock-up flag (from the surface loads and rig limits).
    ``clearance`` (stiff model): the pipe finds its own centreline in the hole, touching the wall
    at tool joints, stabilisers or the body (solver.clearance, docs/clearance.md); False: the
    paper's zero-clearance model.  ``clearance_override_m`` replaces every clearance [m] (tests).
    """
    if model not in MODELS:
        raise InputError("model", "type", model, f"expected one of {', '.join(MODELS)}")
    L = grid.bit_depth(grid.total_md_m if bit_depth_m is None else float(bit_depth_m))
    # TOB resists the rotation: its sign follows the rotation direction (docs/concepts/conventions.md)
    if motion.rpm < 0:
        torque_on_bit_Nm = -float(torque_on_bit_Nm)
    beam = None
    if model == "stiff" and (clearance or clearance_override_m is not None):
        from .clearance import solve_with_clearance

        sg = grid.truncate(L)
        first = None
        if kn.COMPILED:  # the zero-clearance solve (its coefficients and loads) compiled
            coef, T0, Q0, X0, st0, _ = _solve_fast(grid, string, hole, fluid, motion, model, L, v_reg_m_per_s,
                                                   weight_on_bit_N, torque_on_bit_Nm, buckling, True)
            c0 = _table_coefficients(coef, sg, model)
            first = (T0, Q0, X0, st0)
        else:
            c0 = coefficients(sg, string, hole, fluid, motion, model, v_reg_m_per_s, L, buckling)
        cs = solve_with_clearance(grid, sg, c0, string, hole, fluid, L, weight_on_bit_N, torque_on_bit_Nm,
                                  joint_length_m, clearance_override_m, first=first,
                                  on_bottom=motion.operation in ON_BOTTOM or weight_on_bit_N > 0,
                                  run_march=run_march)
        c, T, Q, X, status, beam = cs.coefficients, cs.T, cs.Q, cs.X, cs.status, cs.beam
        xmax = float(X.max())
    elif kn.COMPILED:
        coef, T, Q, X, status, xmax = _solve_fast(grid, string, hole, fluid, motion, model, L, v_reg_m_per_s,
                                                  weight_on_bit_N, torque_on_bit_Nm, buckling, profiles, 1 if profiles else 0)
    else:  # numpy assembly + the march as Python
        sg = grid.truncate(L)
        c = coefficients(sg, string, hole, fluid, motion, model, v_reg_m_per_s, L, buckling)
        T, Q, X, status = run_march(c, weight_on_bit_N, torque_on_bit_Nm)
        xmax = float(X.max())
    diverged = status * grid.h_m if status >= 0 else None  # march stops at a grid node (never the bit)
    if diverged is not None:
        # helical lock-up: above the divergence the string cannot transmit the load; the
        # loads there (and at the surface) are undefined, not the capped numbers of the march
        T = T.copy(); Q = Q.copy(); X = X.copy()
        T[:status + 1] = np.nan
        Q[:status + 1] = np.nan
        X[:status + 1] = np.nan
        xmax = float(np.nanmax(X)) if np.isfinite(X).any() else float("nan")
    limits = rig_limits or {}
    T0, Q0 = float(T[0]), float(Q[0])
    hook = T0 + float(block_weight_N)
    jmax = pmax = float("nan")
    if profiles:
        if beam is not None:  # the clearance model's coefficients and loads: the numpy profiles and check inputs
            prof = _profiles(sg, c, T, Q, X, stiff=True)
            chk, sinc = _check_inputs(sg, c, string, hole, L), None
            pcN = np.array(c.pc, dtype=float)
            pmax = float(pcN.max()) if pcN.size else 0.0
            lay = beam.layout   # the wall forces where the pipe touches (beam nodes)
            jtop, jf = lay.md_m.copy(), beam.force_magnitude_N
            jmax = float(np.nanmax(jf)) if np.isfinite(jf).any() else float("nan")
            object.__setattr__(prof, "wall_kind", np.array([clearance_kind_name(k) for k in lay.kind]))
            object.__setattr__(prof, "wall_offset_m", np.hypot(beam.offset_m[:, 0], beam.offset_m[:, 1]))
        else:
            if kn.COMPILED:  # profiles and check inputs in one compiled loop (kernel.profile_nodes)
                prof, chk, sinc = _profiles_compiled(grid, coef, T, Q, X, L, model, hole)
                lo_m, hi_m, pcN = coef[kn.C_LO], coef[kn.C_HI], coef[kn.C_PC].copy()
            else:
                prof = _profiles(sg, c, T, Q, X, stiff=model == "stiff")
                chk, sinc = _check_inputs(sg, c, string, hole, L), None
                lo_m, hi_m, pcN = sg.cell_lo_m, sg.cell_hi_m, np.array(c.pc, dtype=float)
            if kn.COMPILED:  # the joints' forces and both maxima in one compiled loop
                nj = max(1, int(np.ceil(L / float(joint_length_m) - 1e-9)))
                jtop, jf = np.empty(nj), np.empty(nj)
                jmax, pmax = kn.joint_forces(lo_m, hi_m, prof.md_m, X, pcN, L, float(joint_length_m), nj, jtop, jf)
            else:
                jtop, jf = joint_side_forces(lo_m, hi_m, prof.md_m, X, pcN, L, joint_length_m)
                jmax = float(np.nanmax(jf)) if np.isfinite(jf).any() else float("nan")
                pmax = float(pcN.max()) if pcN.size else 0.0
        for k, v in (("point_load_N", pcN), ("joint_top_md_m", jtop), ("joint_side_force_N", jf)):
            v.setflags(write=False)
            object.__setattr__(prof, k, v)
        notes_s, strength = _string_notes(string)
        crit = None
        if sinc is not None and diverged is None:  # a compiled solve's own arrays: the cached critical loads
            known = _critical_known(grid, string, fluid, hole, L)
            crit = (known, True) if known is not None else (np.empty((2, len(T))), False)
        if crit is not None and COMPILED_CHECKS:  # a compiled solve's own tables (evaluate(trusted=True))
            chk["curvature_1_per_m"] = prof.curvature_1_per_m
            checks, extra = evaluate_trusted(prof.md_m, T, Q, chk, motion, hook, Q0, diverged, limits,
                                             weight_on_bit_N, notes_s, sinc, strength, crit)
        else:
            checks, extra = evaluate(prof.md_m, T, Q, prof.curvature_1_per_m, **chk,
                                     motion=motion, hookload_N=hook, surface_torque_Nm=Q0,
                                     diverged_md_m=diverged, rig_limits=limits, weight_on_bit_N=weight_on_bit_N,
                                     notes=notes_s, sin_inclination=sinc, finite=diverged is None,
                                     strength=strength)
        if crit is not None and not crit[1]:
            _critical_store(grid, string, fluid, hole, L, crit[0])
        prof.extra.update(extra)
        for v in extra.values():
            v.setflags(write=False)
        checks = _with_tool_joints(checks, string, L)
        lock, why = checks.lock_up, checks.lock_up_reason
    else:
        prof, checks = None, None
        lock, why = lock_up_state(axial_velocity_m_per_s=motion.axial_velocity_m_per_s, rpm=motion.rpm,
                                  surface_axial_force_N=T0, hookload_N=hook,
                                  surface_torque_Nm=Q0, diverged_md_m=diverged, rig_limits=limits,
                                  weight_on_bit_N=weight_on_bit_N)
    if beam is None:
        return TDResult._from_dict({"lock_up": lock, "lock_up_reason": why, "checks": checks,
            "model": model, "operation": motion.operation, "motion": motion, "bit_depth_m": L,
            "friction_factor": _single_mu(hole.friction), "surface_axial_force_N": T0, "hookload_N": hook,
            "block_weight_N": float(block_weight_N), "surface_torque_Nm": Q0,
            "weight_on_bit_N": float(weight_on_bit_N), "torque_on_bit_Nm": float(torque_on_bit_Nm),
            "max_contact_force_N_per_m": xmax, "profiles": prof, "notes": tuple(notes),
            "max_joint_side_force_N": jmax, "max_point_load_N": pmax})
    return TDResult(lock_up=lock, lock_up_reason=why, checks=checks,
        model=model, operation=motion.operation, motion=motion, bit_depth_m=L,
        friction_factor=_single_mu(hole.friction), surface_axial_force_N=T0, hookload_N=hook,
        block_weight_N=float(block_weight_N), surface_torque_Nm=Q0,
        weight_on_bit_N=float(weight_on_bit_N), torque_on_bit_Nm=float(torque_on_bit_Nm),
        max_contact_force_N_per_m=xmax, profiles=prof, notes=tuple(notes),
        max_joint_side_force_N=jmax, max_point_load_N=pmax, clearance=True,
        bit_side_force_N=beam.bit_side_force_N, bit_side_force_high_side_N=beam.bit_side_force_high_side_N,
        stabiliser_side_forces=beam.stabiliser_forces())


def _single_mu(friction):
    """The friction factor when it is the same in every interval, else None."""
    mus = friction.mu
    m0 = mus[0]
    if len(mus) == 1:
        return m0
    return m0 if all(m == m0 for m in mus) else None


def clearance_kind_name(k: int) -> str:
    from .clearance import KIND_NAMES

    return KIND_NAMES[int(k)]


def joint_side_forces(lo_m, hi_m, md_m, X_N_per_m, point_N, bit_md_m, joint_length_m):
    """Side force per tool joint [N]: the contact force integrated over each joint plus the
    concentrated loads in it (the quantity engineers compare with a tool joint's side-load limit).

    Joints of ``joint_length_m`` [m] from the bit up (the top one may be shorter); the contact
    force is piecewise constant over the node cells [lo, hi]; a concentrated load belongs to the
    joint holding its node.  Returns (MD of each joint's top [m], force [N]), surface to bit.
    """
    Lj = float(joint_length_m)
    L = float(bit_md_m)
    nj = max(1, int(np.ceil(L / Lj - 1e-9)))
    if kn.COMPILED:
        tops, force = np.empty(nj), np.empty(nj)
        c = lambda a: np.ascontiguousarray(a, dtype=float)  # noqa: E731
        kn.joint_forces(c(lo_m), c(hi_m), c(md_m), c(X_N_per_m), c(point_N), L, Lj, nj, tops, force)
        return tops, force
    tops = np.maximum(L - Lj * np.arange(nj, 0, -1), 0.0)  # surface .. bit
    edges = np.append(tops, L)
    X = np.asarray(X_N_per_m, dtype=float)
    Xf = np.where(np.isfinite(X), X, np.nan)
    # cumulative integral of X at the cell edges (cells are contiguous: lo[i+1] = hi[i])
    cum = np.concatenate([[0.0], np.cumsum(Xf * (np.asarray(hi_m) - np.asarray(lo_m)))])
    xe = np.append(np.asarray(lo_m, dtype=float), float(hi_m[-1]))
    dist = np.diff(np.interp(edges, xe, cum))
    j = np.clip(np.searchsorted(edges, np.asarray(md_m), side="right") - 1, 0, nj - 1)
    conc = np.zeros(nj)
    np.add.at(conc, j, np.asarray(point_N, dtype=float))
    return tops, dist + conc


_UNKNOWN = 1e30  # make-up torque placeholder for "unknown" in cell averages (finite, so averages stay defined)


def _check_inputs(sg: StringGrid, c: NodeCoefficients, string: DrillString, hole: Hole, L: float) -> dict:
    """Per-node inputs of checks.evaluate besides the loads: geometry for the curved-hole buckling
    loads, pipe-body clearance, tool-joint spacing and make-up torque (inf = unknown)."""
    t, kap = sg.t, sg.kappa
    eperp = _DOWN[None, :] - t[:, 2:3] * t
    s = np.linalg.norm(eperp, axis=1)
    # build rate: curvature component towards the high side (-e_perp/|e_perp|); 0 where vertical
    build = np.where(s > 1e-12, -_dot(eperp, kap) / np.maximum(s, 1e-300), 0.0)
    prof = lambda vals: string.property_profile(vals, L, sg.cell_lo_m, sg.cell_hi_m)
    mut = prof([_UNKNOWN if s_.effective_makeup_torque_Nm is None else s_.effective_makeup_torque_Nm
                for s_ in string.sections])
    return dict(inclination_rad=np.arctan2(np.hypot(t[:, 0], t[:, 1]), t[:, 2]), build_1_per_m=build,
                section_od_m=c.od, section_id_m=c.idm, section_E_Pa=c.E, section_yield_Pa=c.yld,
                section_w_N_per_m=c.gamma, clearance_m=np.maximum(0.5 * (hole.diameter_m - c.od), 1e-6),
                half_joint_length_m=prof([s_.half_joint_length_m for s_ in string.sections]),
                makeup_torque_Nm=np.where(mut > 0.1 * _UNKNOWN, np.inf, mut))


def _profiles_compiled(grid: AxisGrid, coef: np.ndarray, T, Q, X, L: float, model: str, hole: Hole):
    """(Profiles, check inputs, |sin(inclination)|) of a compiled solve: kernel.profile_nodes on the grid
    and the coefficient table (the numbers of truncate + _profiles + _check_inputs, without them)."""
    n = T.shape[0]
    out = np.empty((kn.P_NROWS, n))
    pos = np.empty((n, 3))
    kn.profile_nodes(grid.half, grid.node_frame, grid.G, grid.Wp, grid.h_m, L, grid.total_md_m, n - 2, coef, T, Q, X,
                     model == "stiff", float(hole.diameter_m), out, pos)
    prof = Profiles._trusted(md_m=coef[kn.C_MD].copy(), tvd_m=out[kn.P_TVD], inclination_rad=out[kn.P_INC],
                             axial_force_N=T, torque_Nm=Q, contact_force_N_per_m=X, contact_normal_N_per_m=out[kn.P_FN],
                             contact_binormal_N_per_m=out[kn.P_FB], curvature_1_per_m=out[kn.P_K],
                             torsion_1_per_m=out[kn.P_TORS], axial_friction_N_per_m=out[kn.P_FAX],
                             buoyed_weight_N_per_m=coef[kn.C_GAM], position_m=pos)
    chk = dict(inclination_rad=out[kn.P_INC], build_1_per_m=out[kn.P_BUILD], section_od_m=coef[kn.C_OD],
               section_id_m=coef[kn.C_ID], section_E_Pa=coef[kn.C_E], section_yield_Pa=coef[kn.C_YLD],
               section_w_N_per_m=coef[kn.C_GAM], clearance_m=out[kn.P_CLEAR], half_joint_length_m=coef[kn.C_HJ],
               makeup_torque_Nm=coef[kn.C_MUT])  # UNKNOWN_TORQUE_Nm (1e30) never governs: as inf
    return prof, chk, out[kn.P_SINC]


def _with_tool_joints(checks, string: DrillString, bit_md_m: float):
    """``checks`` with the sections' make-up torque sources, the section at the least-margin torque station
    and, where its RP 7G make-up torque governs there, the weaker member (pin/box)."""
    sec = member = None
    if checks.torque_limit_md_m is not None:
        k = 0
        if len(string.sections) > 1:
            b = string.boundaries_from_bit_m(bit_md_m)
            k = int(np.clip(np.searchsorted(b, bit_md_m - checks.torque_limit_md_m, side="right") - 1,
                            0, len(string.sections) - 1))
        s = string.sections[k]
        sec = s.name
        if (checks.torque_limit_governed_by == "tool-joint make-up torque" and s.tool_joint is not None
                and s.tool_joint_makeup_torque_Nm is None):
            member = s.tool_joint.weaker_member
    vals = dict(vars(checks))
    vals.update(tool_joints=_tool_joint_summaries(string), torque_limit_section=sec, torque_limit_member=member)
    return type(checks)._trusted(**vals)   # the checks' own validated values: no second __post_init__


_TJ_SUMMARIES: dict = {}


def _tool_joint_summaries(string: DrillString) -> tuple:
    """The sections' ``makeup_torque_summary`` of a (frozen) string, computed once per string; each result
    gets its own copies of the dicts."""
    hit = _TJ_SUMMARIES.get(id(string))
    if hit is None or hit[0] is not string:
        hit = None
    val = hit[1] if hit is not None else tuple(s_.makeup_torque_summary() for s_ in string.sections)
    if hit is not None:
        return tuple(dict(d) for d in val)
    if len(_TJ_SUMMARIES) >= _TABLES_MAX:
        _TJ_SUMMARIES.clear()
    _TJ_SUMMARIES[id(string)] = (string, val)
    return tuple(dict(d) for d in val)


#: load-free curved-hole critical loads of the checks per well (AxisGrid, held weakly: a dropped Prepared
#: frees its entry) -> (string, fluid, {(bit depth, hole diameter): (2, n) array}) (checks.kernel.node_checks,
#: crit); a few bit depths per string are kept
_CRITICAL: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()
_CRITICAL_DEPTHS = 8


def _critical_known(grid: AxisGrid, string: DrillString, fluid: Fluid, hole: Hole, L: float):
    """The critical loads (2, n) an earlier solve of this well, string, hole size and bit depth computed, or
    None (they depend on neither the loads nor the motion)."""
    hit = _CRITICAL.get(grid)
    if hit is None or hit[0] is not string or hit[1] is not fluid:
        return None
    return hit[2].get((L, float(hole.diameter_m)))


def _critical_store(grid: AxisGrid, string: DrillString, fluid: Fluid, hole: Hole, L: float, crit) -> None:
    """Keep the critical loads a solve computed (once complete: another thread may read them)."""
    hit = _CRITICAL.get(grid)
    if hit is None or hit[0] is not string or hit[1] is not fluid:
        hit = (string, fluid, {})
        _CRITICAL[grid] = hit
    if len(hit[2]) >= _CRITICAL_DEPTHS:
        hit[2].clear()
    hit[2][(L, float(hole.diameter_m))] = crit


_STRING_NOTES: dict = {}


def _string_notes(string: DrillString) -> tuple[tuple[str, ...], bool]:
    """(:func:`_makeup_notes`, whether every section's yield strength is known) of a (frozen) string, made once."""
    hit = _STRING_NOTES.get(id(string))
    if hit is not None and hit[0] is string:
        return hit[1]
    val = (_makeup_notes(string), all(s_.yield_strength_Pa is not None for s_ in string.sections))
    if len(_STRING_NOTES) >= _TABLES_MAX:
        _STRING_NOTES.clear()
    _STRING_NOTES[id(string)] = (string, val)
    return val


def _makeup_notes(string: DrillString) -> tuple[str, ...]:
    """Notes on where each section's make-up torque comes from (when the strength checks run): computed from
    the joint's dimensions (API RP 7G App. A, with the weaker member), given (and what RP 7G would give), or
    unknown (the tube's torsional yield is then the only torque limit)."""
    secs = string.sections
    if any(s.yield_strength_Pa is None for s in secs):
        return ()
    notes = []
    for s in secs:
        tj = s.tool_joint
        if tj is None:
            continue
        if s.tool_joint_makeup_torque_Nm is None:
            notes.append(f"section '{s.name}': tool-joint make-up torque from its dimensions, {tj.describe()}")
        else:
            over = (f"; ABOVE the joint's torsional yield {tj.torsional_yield_Nm / 1e3:.2f} kN·m: the connection "
                    "would yield at make-up" if s.tool_joint_makeup_torque_Nm > tj.torsional_yield_Nm else "")
            notes.append(f"section '{s.name}': the given tool_joint_makeup_torque "
                         f"({s.tool_joint_makeup_torque_Nm / 1e3:.2f} kN·m) is used; from its dimensions {tj.describe()}"
                         + over)
    unknown = [s.name for s in secs if s.effective_makeup_torque_Nm is None]
    if unknown:
        notes.append("tool-joint make-up torque unknown for " + ", ".join(f"'{n}'" for n in unknown)
                     + ": the torque limit there is the tube's torsional yield only, usually higher than the "
                       "connection's (give tool_joint_makeup_torque_Nm, or the joint's connection, tool_joint_od "
                       "and tool_joint_id for API RP 7G's)")
    return tuple(notes)


def _profiles(sg: StringGrid, c: NodeCoefficients, T, Q, X, *, stiff: bool) -> Profiles:
    """Profiles of a solve; compiled (kernel.profile_frame) or with numpy (the same formulas).

    ``stiff``: the model has the torque-curvature terms (Q Wp, m_t w) the march used.
    """
    if kn.COMPILED:
        out = np.empty((kn.P_ROWS, len(T)))
        kn.profile_frame(sg.t, sg.kappa, sg.w, sg.Wp, sg.phi, c.A0, T, Q, X, c.crot, bool(stiff), out)
        k, fn, fb, tors, inc = out
        return Profiles(md_m=sg.md_m.copy(), tvd_m=sg.tvd_m.copy(), inclination_rad=inc, axial_force_N=T,
                        torque_Nm=Q, contact_force_N_per_m=X, contact_normal_N_per_m=fn,
                        contact_binormal_N_per_m=fb, curvature_1_per_m=k, torsion_1_per_m=tors,
                        axial_friction_N_per_m=c.cax * X, buoyed_weight_N_per_m=c.gamma,
                        position_m=sg.pos_m.copy())
    t, kap, w = sg.t, sg.kappa, sg.w
    k = np.sqrt(_dot(kap, kap))
    # contact force vector: B - crot X w  (B = A0 - T kappa + Q Wp; soft: Wp, w absent)
    fc = c.A0 - T[:, None] * kap
    if stiff:
        fc = fc + Q[:, None] * sg.Wp - (c.crot * X)[:, None] * w
    # frame: Frenet where curved, else high side (opposite the normal part of gravity), else north
    kmin = 1e-9
    eperp = _DOWN[None, :] - t[:, 2:3] * t
    hs = -eperp
    hsn = np.linalg.norm(hs, axis=1)
    north = np.array([1.0, 0.0, 0.0])[None, :] - t[:, 0:1] * t
    n_fb = np.where((hsn > 1e-9)[:, None], hs / np.maximum(hsn, 1e-300)[:, None],
                    north / np.maximum(np.linalg.norm(north, axis=1), 1e-300)[:, None])
    nvec = np.where((k > kmin)[:, None], kap / np.maximum(k, 1e-300)[:, None], n_fb)
    bvec = np.cross(t, nvec)
    fn = _dot(fc, nvec)
    fb = _dot(fc, bvec)
    tors = np.where(k > 1e-7, _dot(w, sg.phi) / np.maximum(k * k, 1e-300), 0.0)
    inc = np.arctan2(np.hypot(t[:, 0], t[:, 1]), t[:, 2])
    return Profiles(md_m=sg.md_m.copy(), tvd_m=sg.tvd_m.copy(), inclination_rad=inc, axial_force_N=T,
                    torque_Nm=Q, contact_force_N_per_m=X, contact_normal_N_per_m=fn,
                    contact_binormal_N_per_m=fb, curvature_1_per_m=k, torsion_1_per_m=tors,
                    axial_friction_N_per_m=c.cax * X, buoyed_weight_N_per_m=c.gamma,
                    position_m=sg.pos_m.copy())
