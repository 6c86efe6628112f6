"""Scenario files (TOML): well, string, hole, fluid, operation, model.  Unknown keys are errors.

Paths inside a scenario are relative to the scenario file.  See README, 'Scenario files'.
"""
from __future__ import annotations

import tomllib
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from .errors import InputError, check_finite, check_positive
from .geometry.axis import WellAxis, axis_from_survey, axis_from_xyz
from .string.drillstring import DrillString, Fluid, Section
from .string.hole import FrictionProfile, Hole
from .solver.motion import OPERATIONS
from .solver.core import MODELS
from .solver.grid import td_tolerance_m


@dataclass(frozen=True)
class OperationSpec:
    """Operation as written in the scenario (motion is built at solve time)."""

    type: str = "trip_out"
    nu: float | None = None
    axial_velocity_m_per_s: float | None = None
    rpm: float | None = None
    weight_on_bit_N: float = 0.0
    torque_on_bit_Nm: float = 0.0
    bit_depth_m: float | None = None


@dataclass(frozen=True)
class ModelSpec:
    type: str = "stiff"
    ds_m: float | None = None
    nodes: int | None = 1000
    velocity_regularization_m_per_s: float = 1e-3


@dataclass(frozen=True, eq=False)
class Scenario:
    """A loaded, validated scenario."""

    name: str
    path: Path | None
    axis: WellAxis
    string: DrillString
    hole: Hole
    fluid: Fluid
    operation: OperationSpec
    model: ModelSpec
    block_weight_N: float = 0.0
    description: str = ""
    trajectory_note: str = ""
    tables: dict = field(default_factory=dict)  # validated extra tables (cosim, rig, checks)

    def ds_m(self) -> float:
        """Node spacing [m] along MD."""
        if self.model.ds_m is not None:
            return float(self.model.ds_m)
        return self.axis.total_md_m / int(self.model.nodes)

    def with_axis(self, axis: WellAxis, note: str = "") -> "Scenario":
        return replace(self, axis=axis, trajectory_note=note, operation=replace(self.operation, bit_depth_m=None))


# --------------------------------------------------------------------------- parsing helpers
class _Table:
    """A TOML table with key tracking: every key must be read once, the rest are errors."""

    def __init__(self, where: str, data: Any, name: str):
        if not isinstance(data, dict):
            raise InputError(where, name, data, "expected a table")
        self.where, self.name, self.data, self.used = where, name, data, set()

    def _k(self, key):
        return f"{self.name}.{key}" if self.name else key

    def get(self, key, kind, default=None, required=False):
        self.used.add(key)
        if key not in self.data:
            if required:
                import difflib

                near = difflib.get_close_matches(key, [str(k) for k in self.data], n=1, cutoff=0.6)
                hint = f" (found '{self._k(near[0])}': a typo?)" if near else ""
                raise InputError(self.where, self._k(key), "(missing)", f"missing required key '{self._k(key)}'{hint}")
            return default
        v = self.data[key]
        if kind is float:
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise InputError(self.where, self._k(key), v, "expected a number")
            return check_finite(self.where, self._k(key), v)
        if kind is int:
            if isinstance(v, bool) or not isinstance(v, int):
                raise InputError(self.where, self._k(key), v, "expected an integer")
            return v
        if kind is str:
            if not isinstance(v, str):
                raise InputError(self.where, self._k(key), v, "expected a string")
            return v
        if kind is list:
            if not isinstance(v, list):
                raise InputError(self.where, self._k(key), v, "expected an array of tables")
            return v
        if kind is dict:
            if not isinstance(v, dict):
                raise InputError(self.where, self._k(key), v, "expected a table")
            return v
        return v

    def sub(self, key, required=False):
        v = self.get(key, dict, None, required)
        return None if v is None else _Table(self.where, v, self._k(key))

    def done(self):
        extra = sorted(set(self.data) - self.used)
        if extra:
            raise InputError(self.where, self._k(extra[0]), self.data[extra[0]],
                             f"unknown key '{self._k(extra[0])}'; known keys: {', '.join(sorted(self.used))}")


def _resolve(base: Path | None, p: str) -> Path:
    q = Path(p)
    if not q.is_absolute() and base is not None:
        q = base / q
    return q


def _trajectory(t: _Table, base: Path | None):
    from .geometry import io as gio

    kind = t.get("kind", str, required=True)
    f = t.get("file", str, required=True)
    dist = t.get("distortion_file", str)
    scale = t.get("distortion_scale", float, 1.0)
    t.done()
    path = _resolve(base, f)
    if kind == "survey":
        if dist is not None:
            raise InputError(t.where, "trajectory.distortion_file", dist, "distortions apply to kind = 'xyz' tables")
        sv = gio.read_survey(path)
        return axis_from_survey(sv)
    if kind == "xyz":
        tab = gio.read_xyz_csv(path)
        d = gio.read_distortion_csv(_resolve(base, dist), scale=scale) if dist else None
        return axis_from_xyz(tab, d)
    raise InputError(t.where, "trajectory.kind", kind, "expected 'survey' (MD/INC/AZI) or 'xyz'")


def _section(t: _Table) -> Section:
    s = Section(
        name=t.get("name", str, "pipe"),
        od_m=t.get("od_m", float, required=True),
        id_m=t.get("id_m", float, required=True),
        length_m=t.get("length_m", float),
        weight_N_per_m=t.get("weight_N_per_m", float),
        buoyed_weight_N_per_m=t.get("buoyed_weight_N_per_m", float),
        density_kg_per_m3=t.get("density_kg_per_m3", float, 7850.0),
        youngs_modulus_Pa=t.get("youngs_modulus_Pa", float, 2.1e11),
        yield_strength_Pa=t.get("yield_strength_Pa", float),
        tool_joint_od_m=t.get("tool_joint_od_m", float),
        tool_joint_makeup_torque_Nm=t.get("tool_joint_makeup_torque_Nm", float),
        joint_length_m=t.get("joint_length_m", float),
    )
    t.done()
    return s


def _friction(t: _Table | None) -> FrictionProfile:
    if t is None:
        raise InputError(t.where if t else "scenario", "friction", None, "missing [friction] table (mu = ...)")
    mu = t.get("mu", float)
    iv = t.get("interval", list)
    t.done()
    if (mu is None) == (iv is None):
        raise InputError(t.where, "friction", t.data, "give either friction.mu or [[friction.interval]] rows")
    try:
        return _friction_profile(t, mu, iv)
    except InputError as e:
        if e.where == "friction":  # name the scenario file
            raise InputError(t.where, f"friction.{e.field}", e.value, e.expected) from None
        raise


def _friction_profile(t: _Table, mu, iv) -> FrictionProfile:
    if mu is not None:
        return FrictionProfile.constant(mu)
    tops, mus = [], []
    for k, row in enumerate(iv):
        r = _Table(t.where, row, f"friction.interval[{k}]")
        tops.append(r.get("top_md_m", float, required=True))
        mus.append(r.get("mu", float, required=True))
        r.done()
    return FrictionProfile(tuple(tops), tuple(mus))


#: top-level tables kept raw here and validated, strictly, by the layer that uses them
#: (``cosim``: torquedrag.cosim when a co-simulation loads the scenario)
RAW_TABLES = ("cosim",)


def parse_scenario(data: dict, where: str, base: Path | None) -> Scenario:
    root = _Table(where, data, "")
    name = root.get("name", str, Path(where).stem)
    desc = root.get("description", str, "")
    axis = _trajectory(root.sub("trajectory", required=True), base)
    st = root.sub("string", required=True)
    rows = st.get("section", list, required=True)
    st.done()
    if not rows:
        raise InputError(where, "string.section", rows, "expected at least one [[string.section]] (from the bit up)")
    sections = tuple(_section(_Table(where, r, f"string.section[{k}]")) for k, r in enumerate(rows))
    string = DrillString(sections)
    total = axis.total_md_m
    lower = string.lower_length_m()
    if lower > total:
        raise InputError(where, "string.section", f"{lower:.1f} m",
                         f"the sections below the top one are longer than the hole ({total:.1f} m MD)")
    if sections[-1].length_m is not None and sum(s.length_m for s in sections) < total - 1e-6:
        raise InputError(where, f"string.section[{len(sections) - 1}].length_m", sections[-1].length_m,
                         "the string does not reach the surface from TD: omit length_m on the top section "
                         "(it runs to surface)")
    fl = root.sub("fluid")
    if fl is not None:
        fluid = Fluid(fl.get("mud_density_kg_per_m3", float, 0.0))
        fl.done()
    else:
        fluid = Fluid()
    ho = root.sub("hole", required=True)
    diameter = ho.get("diameter_m", float, required=True)
    shoe = ho.get("shoe_md_m", float)
    ho.done()
    friction = _friction(root.sub("friction", required=True))
    hole = Hole(diameter, friction, shoe)
    for s in sections:
        if s.contact_radius_m * 2 >= diameter:
            raise InputError(where, f"section '{s.name}'", s.contact_radius_m * 2,
                             f"pipe (or tool joint) OD must be smaller than hole.diameter_m = {diameter}")
    op = root.sub("operation")
    if op is not None:
        opspec = OperationSpec(
            type=op.get("type", str, "trip_out"), nu=op.get("nu", float),
            axial_velocity_m_per_s=op.get("axial_velocity_m_per_s", float), rpm=op.get("rpm", float),
            weight_on_bit_N=op.get("weight_on_bit_N", float, 0.0),
            torque_on_bit_Nm=op.get("torque_on_bit_Nm", float, 0.0),
            bit_depth_m=op.get("bit_depth_m", float))
        op.done()
    else:
        opspec = OperationSpec()
    if opspec.type not in OPERATIONS:
        raise InputError(where, "operation.type", opspec.type, f"expected one of {', '.join(OPERATIONS)}")
    if opspec.bit_depth_m is not None and not (0 < opspec.bit_depth_m <= total + td_tolerance_m(total)):
        raise InputError(where, "operation.bit_depth_m", opspec.bit_depth_m, f"expected a depth in (0, {total:.2f}] m")
    mo = root.sub("model")
    if mo is not None:
        ms = ModelSpec(type=mo.get("type", str, "stiff"), ds_m=mo.get("ds_m", float),
                       nodes=mo.get("nodes", int, None),
                       velocity_regularization_m_per_s=mo.get("velocity_regularization_m_per_s", float, 1e-3))
        mo.done()
        if ms.ds_m is None and ms.nodes is None:
            ms = replace(ms, nodes=1000)
        if ms.ds_m is not None and ms.nodes is not None:
            raise InputError(where, "model.ds_m", ms.ds_m, "give either model.ds_m or model.nodes, not both")
    else:
        ms = ModelSpec()
    if ms.type not in MODELS:
        raise InputError(where, "model.type", ms.type, f"expected one of {', '.join(MODELS)}")
    if ms.ds_m is not None:
        check_positive(where, "model.ds_m", ms.ds_m)
    if ms.nodes is not None and not (2 <= ms.nodes <= 200000):
        raise InputError(where, "model.nodes", ms.nodes, "expected 2 <= nodes <= 200000")
    check_positive(where, "model.velocity_regularization_m_per_s", ms.velocity_regularization_m_per_s, allow_zero=True)
    rig = root.sub("rig")
    block = 0.0
    rig_limits = {}
    if rig is not None:
        block = rig.get("block_weight_N", float, 0.0)
        check_positive(where, "rig.block_weight_N", block, allow_zero=True)
        for key in ("max_hookload_N", "max_torque_Nm"):
            v = rig.get(key, float)
            if v is not None:
                rig_limits[key] = check_positive(where, f"rig.{key}", v)
        rig.done()
    tables = {"rig_limits": rig_limits}
    for key in RAW_TABLES:
        if key in root.data:
            root.get(key, dict)
            tables[key] = root.data[key]
    root.done()
    return Scenario(name=name, path=Path(where) if base is not None else None, axis=axis, string=string,
                    hole=hole, fluid=fluid, operation=opspec, model=ms, block_weight_N=block,
                    description=desc, trajectory_note=axis.tie_on.note, tables=tables)


def load_scenario(path) -> Scenario:
    """Read and validate a scenario TOML file."""
    p = Path(path)
    if not p.exists():
        raise InputError(str(p), "file", str(p), "file not found")
    if p.is_dir():
        raise InputError(str(p), "file", str(p), "is a directory, expected a .toml scenario file")
    try:
        raw = p.read_bytes().decode("utf-8")
    except UnicodeDecodeError as e:
        raise InputError(str(p), "encoding", f"byte {e.start}", "expected a UTF-8 text TOML file") from None
    try:
        data = tomllib.loads(raw)
    except tomllib.TOMLDecodeError as e:
        raise InputError(str(p), "toml", str(e), "fix the TOML syntax") from None
    return parse_scenario(data, str(p), p.parent)
