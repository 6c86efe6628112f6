"""Fixed-step co-simulation master over fmpy: TorqueDrag + Drawworks + TopDrive FMUs (the only fmpy importer).

Jacobi coupling at communication points ``t_k = t0 + k dt`` (k = 0..N-1): read every output, set every
input (rig motion -> string, string loads -> rig, schedule commands -> rig), then ``doStep(t_k, dt)`` on
each FMU. Stops at the end of the schedule, at a lock-up (see :class:`~torquedrag.cosim.schedule.LockUpMonitor`)
or when an FMU refuses a step (:class:`CosimFailure`, carrying the partial result).
"""
from __future__ import annotations

import itertools
import math
import os
import shutil
import sys
import tempfile
import time
from ctypes import byref
from dataclasses import dataclass, field, replace
from pathlib import Path
from types import MappingProxyType
from typing import Any, Mapping

import numpy as np
from fmpy import calloc, extract, free, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)

from .. import interrupt
from ..errors import InputError, TorqueDragError
from ..scenario import Scenario
from .schedule import COSIM_DEFAULTS, PARAMETER_TABLES, CosimSpec, LockUpMonitor, load_cosim

TORQUE_DRAG, DRAWWORKS, TOP_DRIVE = "TorqueDrag", "Drawworks", "TopDrive"
#: FMU roles and their file names in the FMU directory (``python build_fmu.py`` writes them)
FMU_FILES = {TORQUE_DRAG: "TorqueDrag.fmu", DRAWWORKS: "Drawworks.fmu", TOP_DRIVE: "TopDrive.fmu"}
#: environment variable naming the FMU directory (default: build/fmu, in the working directory or the source tree)
FMU_DIR_ENV = "TORQUEDRAG_FMU_DIR"

#: couplings set at every communication point: (source FMU, output, target FMU, input)
CONNECTIONS = (
    (DRAWWORKS, "block_velocity", TORQUE_DRAG, "axial_velocity"),   # [m/s], + = pulling out of hole
    (TOP_DRIVE, "rpm", TORQUE_DRAG, "rpm"),                         # [1/min]
    (TORQUE_DRAG, "hookload", DRAWWORKS, "hookload"),               # [N]
    (TORQUE_DRAG, "surface_torque", TOP_DRIVE, "surface_torque"),   # [N.m]
)
#: schedule commands -> FMU inputs: (series name, FMU, input)
COMMANDS = (
    ("block_velocity_command_m_per_s", DRAWWORKS, "velocity_command"),
    ("rpm_command", TOP_DRIVE, "rpm_command"),
)
#: inputs held constant when the FMU has them (the bit is off bottom: no bit loads)
CONSTANT_INPUTS = ((TORQUE_DRAG, "weight_on_bit", 0.0), (TORQUE_DRAG, "torque_on_bit", 0.0))
#: recorded series (SI name, FMU, output, required)
SERIES = (
    ("hookload_N", TORQUE_DRAG, "hookload", True),
    ("surface_torque_Nm", TORQUE_DRAG, "surface_torque", True),
    ("bit_depth_m", TORQUE_DRAG, "bit_depth", True),
    ("surface_axial_force_N", TORQUE_DRAG, "surface_axial_force", False),
    ("max_contact_force_N_per_m", TORQUE_DRAG, "max_contact_force", False),
    ("string_lock_up", TORQUE_DRAG, "lock_up", False),
    ("operation_code", TORQUE_DRAG, "operation", False),
    # the string in time (elastic TorqueDrag): bit motion, stretch, wind-up, stick-slip, bit on bottom
    ("bit_rpm", TORQUE_DRAG, "bit_rpm", False),
    ("bit_velocity_m_per_s", TORQUE_DRAG, "bit_velocity", False),
    ("string_stretch_m", TORQUE_DRAG, "string_stretch", False),
    ("string_twist_rad", TORQUE_DRAG, "string_twist", False),
    ("stick_slip_severity", TORQUE_DRAG, "stick_slip_severity", False),
    ("on_bottom", TORQUE_DRAG, "on_bottom", False),
    ("weight_on_bit_N", TORQUE_DRAG, "wob", False),
    ("torque_on_bit_Nm", TORQUE_DRAG, "tob", False),
    ("hole_depth_m", TORQUE_DRAG, "hole_depth", False),
    ("rop_m_per_s", TORQUE_DRAG, "rop", False),
    ("block_velocity_m_per_s", DRAWWORKS, "block_velocity", True),
    ("block_position_m", DRAWWORKS, "block_position", False),
    ("drawworks_force_N", DRAWWORKS, "motor_force", False),
    ("drawworks_power_W", DRAWWORKS, "motor_power", False),
    ("drawworks_stalled", DRAWWORKS, "stalled", False),
    ("drawworks_brake_engaged", DRAWWORKS, "brake_engaged", False),
    ("rpm", TOP_DRIVE, "rpm", True),
    ("top_drive_torque_Nm", TOP_DRIVE, "motor_torque", False),
    ("top_drive_power_W", TOP_DRIVE, "motor_power", False),
    ("top_drive_stalled", TOP_DRIVE, "stalled", False),
)
#: TorqueDrag parameter that receives the absolute path of the scenario file
SCENARIO_PARAMETER = "scenario_file"


class CosimFailure(TorqueDragError):
    """An FMU refused a step or failed to initialise; all instances are freed.

    ``fmu``: the FMU role, ``time_s``: the communication point, ``reason``: its last log message,
    ``log``: every message it logged, ``result``: the :class:`CosimResult` up to the failure.
    """

    def __init__(self, fmu: str, time_s: float, action: str, reason: str, log: tuple[str, ...] = (),
                 result: "CosimResult | None" = None):
        self.fmu, self.time_s, self.action, self.reason, self.log, self.result = fmu, time_s, action, reason, log, result
        super().__init__(f"{fmu} failed in {action} at t = {time_s:.3f} s: {reason}")

    def with_result(self, result: "CosimResult") -> "CosimFailure":
        return CosimFailure(self.fmu, self.time_s, self.action, self.reason, self.log, result)


@dataclass(frozen=True, eq=False)
class CosimInfo:
    """What an observer learns before the first step."""

    scenario: Scenario
    spec: CosimSpec
    start_time_s: float
    end_time_s: float
    fmu_paths: Mapping[str, Path]
    parameters: Mapping[str, Mapping[str, Any]]   # FMU -> parameter -> value, read back after initialisation
    series_names: tuple[str, ...]
    #: rough load ranges for plot scales (profiles at the initial depth for every schedule command), or None
    envelope: Mapping[str, float] | None = None


@dataclass(frozen=True, eq=False)
class CosimResult:
    """Time series at the communication points (row k: t0 + k dt) and a JSON-ready summary.

    ``series[name][k]`` holds the FMU outputs at ``time_s[k]`` and the commands held over
    ``[time_s[k], time_s[k+1]]``; names carry their unit (see :data:`SERIES`).
    """

    time_s: np.ndarray
    series: Mapping[str, np.ndarray]
    summary: Mapping[str, Any]
    events: tuple[tuple[float, str, str], ...] = ()

    def __post_init__(self):
        t = np.array(self.time_s, dtype=float)
        t.setflags(write=False)
        object.__setattr__(self, "time_s", t)
        ser = {}
        for k, v in self.series.items():
            a = np.array(v, dtype=float)
            if a.shape != t.shape:
                raise InputError("CosimResult", f"series[{k!r}]", a.shape, f"expected shape {t.shape} like time_s")
            a.setflags(write=False)
            ser[k] = a
        object.__setattr__(self, "series", MappingProxyType(ser))
        object.__setattr__(self, "summary", MappingProxyType(dict(self.summary)))

    def __getitem__(self, name: str) -> np.ndarray:
        return self.series[name]

    @property
    def locked_up(self) -> bool:
        return bool(self.summary["locked_up"])

    @property
    def stop_reason(self) -> str:
        return str(self.summary["stop_reason"])

    @property
    def failed(self) -> bool:
        return self.summary["status"] == "failed"

    @property
    def interrupted(self) -> bool:
        """Stopped by SIGINT/SIGTERM at ``summary["final_time_s"]`` (``summary["signal"]`` names it)."""
        return self.summary["status"] == "interrupted"


class CosimObserver:
    """No-op base of what the master calls while it runs (duck typing is enough, e.g. the rerun recorder).

    ``wants_profiles``: the master then solves the string at the FMU's state every
    ``spec.profile_interval_s`` (visualisation only) and calls :meth:`profile`.
    """

    wants_profiles = False

    def start(self, info: CosimInfo) -> None: ...

    def step(self, t_s: float, values: Mapping[str, float]) -> None: ...

    def profile(self, t_s: float, result) -> None: ...

    def event(self, t_s: float, level: str, text: str) -> None: ...

    def finish(self, result: CosimResult) -> None: ...


# ------------------------------------------------------------------------------------------ FMU files
def default_fmu_dir() -> Path:
    """``$TORQUEDRAG_FMU_DIR``, else ``./build/fmu`` if it exists, else ``build/fmu`` of the source tree."""
    env = os.environ.get(FMU_DIR_ENV)
    if env:
        return Path(env)
    here = Path.cwd() / "build" / "fmu"
    if here.is_dir():
        return here
    return Path(__file__).resolve().parents[3] / "build" / "fmu"


def find_fmus(fmu_dir: str | os.PathLike | None = None) -> dict[str, Path]:
    """Paths of the three FMUs; InputError naming the missing ones and how to build them."""
    d = Path(fmu_dir) if fmu_dir is not None else default_fmu_dir()
    paths = {role: d / name for role, name in FMU_FILES.items()}
    missing = [p.name for p in paths.values() if not p.is_file()]
    if missing:
        raise InputError(str(d), "fmu_dir", ", ".join(missing),
                         "FMU(s) not found: build them with `python build_fmu.py` (writes build/fmu/*.fmu) "
                         f"or pass --fmu-dir / set {FMU_DIR_ENV}")
    return paths


# ------------------------------------------------------------------------------------------ one FMU
class _StepFailure(Exception):
    def __init__(self, fmu: str, time_s: float, action: str, reason: str, log: tuple[str, ...]):
        super().__init__(reason)
        self.fmu, self.time_s, self.action, self.reason, self.log = fmu, time_s, action, reason, log

    def to_failure(self) -> CosimFailure:
        return CosimFailure(self.fmu, self.time_s, self.action, self.reason, self.log)


_GETTERS = {"Real": "getReal", "Integer": "getInteger", "Enumeration": "getInteger", "Boolean": "getBoolean",
            "String": "getString"}
_SETTERS = {"Real": "setReal", "Integer": "setInteger", "Enumeration": "setInteger", "Boolean": "setBoolean",
            "String": "setString"}
_STATUS = ("ok", "warning", "discard", "error", "fatal", "pending")

#: FMU log routing. fmpy's native logger proxy (it formats the variadic arguments) keeps ONE global
#: target function, so every instance shares one Python logger; messages are routed to their
#: instance by the componentEnvironment key set in the callbacks (or, if a slave passes none, by
#: instance name).
_LOG_ROUTES: dict[int, list] = {}
_LOG_BY_NAME: dict[str, list] = {}
_ENV_KEYS = itertools.count(1)


def _route_log(env, instance, status, category, message):
    sink = _LOG_ROUTES.get(int(env or 0))
    if sink is None and instance:
        sink = _LOG_BY_NAME.get(instance.decode("utf-8", "replace"))
    if sink is not None:
        sink.append((int(status), message.decode("utf-8", "replace") if message else ""))


_LOGGER = fmi2CallbackLoggerTYPE(_route_log)   # module lifetime: the native proxy keeps a pointer to it


class _Fmu:
    """One extracted FMU, its model description and (after instantiate) one FMU2Slave instance."""

    def __init__(self, role: str, path: Path, unzip_root: Path):
        self.role, self.path = role, Path(path)
        self.unzipdir = extract(str(self.path), unzipdir=str(unzip_root / role))
        self.md = read_model_description(self.unzipdir)
        if self.md.coSimulation is None:
            raise InputError(str(self.path), "fmu", self.path.name, "expected an FMI 2.0 co-simulation FMU")
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.messages: list[tuple[int, str]] = []
        self.slave: FMU2Slave | None = None
        self.initialized = False
        self.broken = False
        self._callbacks = None

    def var(self, name: str, causalities: tuple[str, ...]):
        v = self.vars.get(name)
        if v is None or v.causality not in causalities:
            known = sorted(n for n, x in self.vars.items() if x.causality in causalities)
            raise InputError(str(self.path), f"{self.role}.{name}", None,
                             f"the {self.role} FMU has no {'/'.join(causalities)} '{name}'; it has: "
                             f"{', '.join(known)} (rebuild the FMUs with `python build_fmu.py`?)")
        return v

    def has(self, name: str, causality: str) -> bool:
        v = self.vars.get(name)
        return v is not None and v.causality == causality

    def parameters(self) -> dict[str, Any]:
        """Current values of all parameters (after initialisation: what the FMU uses)."""
        out = {}
        for name, v in self.vars.items():
            if v.causality == "parameter" and v.type in _GETTERS:
                val = getattr(self.slave, _GETTERS[v.type])([v.valueReference])[0]
                out[name] = val.decode("utf-8", "replace") if isinstance(val, bytes) else val
        return out

    def log_lines(self) -> tuple[str, ...]:
        return tuple(f"[{_STATUS[s] if 0 <= s < len(_STATUS) else s}] {m}" for s, m in self.messages)

    def reason(self, exc: BaseException) -> str:
        """The FMU's last warning/error message in one line (the exception when it logged none)."""
        bad = [m for s, m in self.messages if s >= 1] or [m for _, m in self.messages]
        # pythonfmu's own "Fatal py exception encountered" line hides the adapter's message
        own = [m for m in bad if "Fatal py exception" not in m]
        bad = own or bad
        if bad:
            last = bad[-1].strip()
            if last.startswith(f"{self.role}: "):
                last = last[len(self.role) + 2:]
            lines = [ln.strip() for ln in last.splitlines() if ln.strip()]
            head = lines[0] if lines else ""
            tail = lines[-1] if len(lines) > 1 else ""
            text = head if not tail or tail == head else f"{head} ... {tail}"
        else:
            text = str(exc)
        if isinstance(exc, FMICallException):
            text += f" ({_STATUS[exc.status] if 0 <= exc.status < len(_STATUS) else exc.status})"
        return text if len(text) <= 400 else text[:397] + "..."

    def call(self, action: str, t_s: float, fn, *args):
        """Run an FMI call; any failure becomes a _StepFailure naming this FMU, the time and the reason."""
        try:
            return fn(*args)
        except Exception as exc:   # FMICallException, or fmpy's "Failed to instantiate model"
            if isinstance(exc, FMICallException) and exc.status >= 3 or not isinstance(exc, FMICallException):
                self.broken = True   # after error/fatal only freeInstance is safe
            raise _StepFailure(self.role, t_s, action, self.reason(exc), self.log_lines()) from exc

    def instantiate(self, t0: float, t_end: float) -> None:
        cb = fmi2CallbackFunctions()
        cb.logger = _LOGGER
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        self._env_key = next(_ENV_KEYS)
        cb.componentEnvironment = self._env_key
        _LOG_ROUTES[self._env_key] = self.messages
        _LOG_BY_NAME[self.role] = self.messages
        try:
            from fmpy.logging import addLoggerProxy   # formats the variadic message arguments natively
            addLoggerProxy(byref(cb))
        except Exception:   # pragma: no cover - platform without the proxy: messages arrive unformatted
            pass
        self._callbacks = cb   # keep the ctypes callbacks alive as long as the instance
        self.slave = FMU2Slave(guid=self.md.guid, unzipDirectory=self.unzipdir,
                               modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=self.role)
        self.call("instantiate", t0, self.slave.instantiate, False, cb, True)
        self.call("setupExperiment", t0, lambda: self.slave.setupExperiment(startTime=t0, stopTime=t_end))

    def free(self) -> None:
        if self.slave is None:
            return
        s, self.slave = self.slave, None
        if getattr(s, "component", None) is None:
            return
        if self.initialized and not self.broken:
            try:
                s.terminate()
            except Exception:
                pass
        try:
            s.freeInstance()
        except Exception:
            pass
        _LOG_ROUTES.pop(getattr(self, "_env_key", None), None)
        if _LOG_BY_NAME.get(self.role) is self.messages:
            del _LOG_BY_NAME[self.role]


class _Port:
    """Value references of one FMU grouped by type, looked up once: a batched get/set."""

    def __init__(self, fmu: _Fmu, names: list[str], causality: str):
        self.fmu = fmu
        self.groups: dict[str, tuple[list[str], list[int]]] = {}
        for n in names:
            v = fmu.var(n, (causality,))
            if v.type == "String":
                raise InputError(str(fmu.path), f"{fmu.role}.{n}", v.type, "expected a numeric or boolean variable")
            g = self.groups.setdefault(v.type, ([], []))
            g[0].append(n)
            g[1].append(v.valueReference)

    def get(self, t_s: float) -> dict[str, float]:
        out = {}
        for typ, (names, vrs) in self.groups.items():
            vals = self.fmu.call("get" + typ, t_s, getattr(self.fmu.slave, _GETTERS[typ]), vrs)
            out.update(zip(names, (float(x) for x in vals)))
        return out

    def set(self, t_s: float, values: Mapping[str, float]) -> None:
        for typ, (names, vrs) in self.groups.items():
            if typ == "Real":
                vals = [float(values[n]) for n in names]
            elif typ == "Boolean":
                vals = [bool(values[n]) for n in names]
            else:
                vals = [int(round(values[n])) for n in names]
            self.fmu.call("set" + typ, t_s, getattr(self.fmu.slave, _SETTERS[typ]), vrs, vals)


def _coerce_parameter(fmu: _Fmu, key: str, where: str, value):
    """(setter, valueReference, value) for a parameter override, checked against the model description."""
    v = fmu.vars.get(key)
    if v is None or v.causality != "parameter":
        known = sorted(n for n, x in fmu.vars.items() if x.causality == "parameter")
        raise InputError(where, f"cosim.{_table_of(fmu.role)}.{key}", value,
                         f"not a parameter of the {fmu.role} FMU; its parameters: {', '.join(known)}")
    field_name = f"cosim.{_table_of(fmu.role)}.{key}"
    typ = v.type
    if typ == "Real":
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise InputError(where, field_name, value, "expected a number (Real parameter)")
        return _SETTERS[typ], v.valueReference, _in_declared_range(v, fmu.role, where, field_name, float(value))
    if typ in ("Integer", "Enumeration"):
        if isinstance(value, bool) or not isinstance(value, int):
            raise InputError(where, field_name, value, "expected an integer (Integer parameter)")
        return _SETTERS[typ], v.valueReference, int(_in_declared_range(v, fmu.role, where, field_name, value))
    if typ == "Boolean":
        if not isinstance(value, bool):
            raise InputError(where, field_name, value, "expected true or false (Boolean parameter)")
        return _SETTERS[typ], v.valueReference, value
    if typ == "String":
        if not isinstance(value, str):
            raise InputError(where, field_name, value, "expected a string (String parameter)")
        return _SETTERS[typ], v.valueReference, value
    raise InputError(where, field_name, value, f"cannot set a {typ} parameter")


def _in_declared_range(v, role: str, where: str, field_name: str, value):
    """``value`` within the variable's declared min/max (the FMU would refuse it at setReal: that is an input
    error here, exit 2, not an FMU failure); the message names the unit."""
    from ..errors import human_number

    lo = float(v.min) if getattr(v, "min", None) not in (None, "") else None
    hi = float(v.max) if getattr(v, "max", None) not in (None, "") else None
    if value != value or value in (float("inf"), float("-inf")) or (lo is not None and value < lo) or \
            (hi is not None and value > hi):
        unit = f" {v.unit}" if getattr(v, "unit", None) and v.unit != "1" else ""
        rng = (f"{human_number(lo)} <= value <= {human_number(hi)}" if lo is not None and hi is not None else
               f"value >= {human_number(lo)}" if lo is not None else
               f"value <= {human_number(hi)}" if hi is not None else "a finite number")
        raise InputError(where, field_name, value, f"expected {rng}{unit} (the {role} FMU's range)")
    return value


def _table_of(role: str) -> str:
    return {fmu: table for table, fmu in PARAMETER_TABLES.items()}[role]


# ------------------------------------------------------------------------------------------ progress
def kernels_cached(unzipdir: Path) -> bool | None:
    """Whether the compiled solver kernels of this extracted TorqueDrag FMU are in the numba cache (None: not
    known, e.g. not a torquedrag FMU or numba's cache layout changed).

    The FMU's packed torquedrag runs as ``_torquedrag_fmu_<key>.torquedrag`` (key: fmi2_bridge.build_for, a
    hash of the GUID, the adapter script and the manifest) and caches its kernels in
    ``<root>/kernel-<sha1 of solver/kernel.py>-_torquedrag_fmu_<key>`` (solver.kernel.content_keyed_cache).
    """
    import hashlib

    res = Path(unzipdir) / "resources"
    try:
        guid = read_model_description(str(unzipdir)).guid
        module = (res / "slavemodule.txt").read_text(encoding="utf-8").splitlines()[0].strip()
        h = hashlib.sha256(guid.encode("utf-8"))
        for name in (module + ".py", "fmu_manifest.json"):
            if (res / name).is_file():
                h.update((res / name).read_bytes())
        digest = hashlib.sha1((res / "torquedrag" / "solver" / "kernel.py").read_bytes()).hexdigest()[:16]
        from numba.core import caching as nc

        root = os.environ.get("TORQUEDRAG_NUMBA_CACHE_DIR") or os.path.join(
            nc.AppDirs(appname="numba", appauthor=False).user_cache_dir, "torquedrag")
    except Exception:
        return None
    folder = Path(root) / f"kernel-{digest}-_torquedrag_fmu_{h.hexdigest()[:16]}"
    return folder.is_dir() and any(folder.glob("*.nbi"))


class _Progress:
    """Simulated time vs end time on stderr, plain text with carriage returns (at most ~10 updates/s)."""

    def __init__(self, enabled: bool, t0: float, t_end: float, stream=None):
        self.stream = stream or sys.stderr
        self.enabled = bool(enabled)
        self.t0, self.t_end = t0, t_end
        self._last = 0.0
        self._shown = False

    def update(self, t_s: float, force: bool = False) -> None:
        if not self.enabled:
            return
        now = time.perf_counter()
        if not force and now - self._last < 0.1:
            return
        self._last = now
        span = max(self.t_end - self.t0, 1e-12)
        frac = min(max((t_s - self.t0) / span, 0.0), 1.0)
        n = int(round(30 * frac))
        self.stream.write(f"\rcosim [{'#' * n}{'.' * (30 - n)}] {t_s:8.1f} / {self.t_end:.1f} s {100 * frac:3.0f}%")
        self.stream.flush()
        self._shown = True

    def note(self, text: str) -> None:
        """A line of its own above the bar (e.g. that the FMU's kernels are being compiled)."""
        if not self.enabled:
            return
        self.stream.write(("\n" if self._shown else "") + text + "\n")
        self.stream.flush()

    def close(self, t_s: float) -> None:
        if self.enabled and self._shown:
            self.update(t_s, force=True)
            self.stream.write("\n")
            self.stream.flush()


# ------------------------------------------------------------------------------------------ visualisation solves
class _ProfileModel:
    """Per-node solves at the FMU's state, for the recording only (the FMU is the physics path).

    Uses the TorqueDrag parameters read back from the FMU (friction factor, model, node spacing,
    block weight) so the profile's surface load is the one the FMU reported.
    """

    def __init__(self, scenario: Scenario, td_params: Mapping[str, Any]):
        from .. import api
        from ..solver.core import solve_on_grid
        from ..solver.motion import Motion

        self._solve_on_grid, self._Motion = solve_on_grid, Motion
        sc = scenario
        ds = td_params.get("node_spacing")
        self.prep = api.prepare(sc, ds_m=float(ds) if ds is not None and float(ds) > 0 else None)
        mu = td_params.get("friction_factor")
        hole = sc.hole
        if mu is not None and float(mu) >= 0:
            hole = replace(hole, friction=hole.friction.scaled_to(float(mu)))
        self.hole = hole
        model = td_params.get("model")
        self.model = model if model in ("stiff", "soft") else sc.model.type
        bw = td_params.get("block_weight")
        self.block_weight_N = float(bw) if bw is not None and float(bw) >= 0 else sc.block_weight_N
        self.scenario = sc
        # mirror of the FMU's static-friction memory (same library code, same inputs each step)
        from ..dynamics.stepper import StepperParams, StringStepper

        fm = td_params.get("friction_memory_speed")
        self.memory = StringStepper(self.prep, StepperParams(
            friction_memory_m_per_s=0.01 if fm is None else float(fm)))

    def observe(self, axial_velocity_m_per_s: float, rpm: float) -> None:
        """The inputs TorqueDrag is stepped with: keeps the friction memory in step with the FMU's."""
        self.memory.remember(float(axial_velocity_m_per_s), float(rpm))

    def envelope(self, bit_depth_m: float, spec: CosimSpec) -> dict[str, float]:
        """Min/max of the profiles at ``bit_depth_m`` over the schedule's commands (plot ranges only)."""
        env: dict[str, float] = {}
        seen = set()   # a command repeated in the schedule gives the same profiles (nothing observed yet)
        for s in spec.schedule:
            if (s.block_velocity_m_per_s, s.rpm) in seen:
                continue
            seen.add((s.block_velocity_m_per_s, s.rpm))
            p = self.solve(bit_depth_m, s.block_velocity_m_per_s, s.rpm).profiles
            for attr in ("axial_force_N", "torque_Nm", "contact_force_N_per_m"):
                a = np.asarray(getattr(p, attr))
                env[f"{attr}_min"] = min(env.get(f"{attr}_min", math.inf), float(a.min()))
                env[f"{attr}_max"] = max(env.get(f"{attr}_max", -math.inf), float(a.max()))
        return env

    def solve(self, bit_depth_m: float, axial_velocity_m_per_s: float, rpm: float):
        sc = self.scenario
        depth = min(max(float(bit_depth_m), 1e-6), self.prep.grid.total_md_m)
        a, w = self.memory.effective_motion(float(axial_velocity_m_per_s), float(rpm))
        m = self._Motion(axial_velocity_m_per_s=a, rpm=w, operation="cosim")
        return self._solve_on_grid(self.prep.grid, sc.string, self.hole, sc.fluid, m, model=self.model,
                                   bit_depth_m=depth, block_weight_N=self.block_weight_N,
                                   v_reg_m_per_s=sc.model.velocity_regularization_m_per_s, profiles=True,
                                   rig_limits=dict(sc.tables.get("rig_limits", {}) or {}), clearance=sc.model.clearance)


# ------------------------------------------------------------------------------------------ the summary
def _summary(scenario: Scenario, spec: CosimSpec, t: np.ndarray, ser: Mapping[str, np.ndarray], status: str,
             stop_reason: str, lock: tuple[float, str] | None, wall_s: float, paths: Mapping[str, Path]) -> dict:
    def mx(name, fn=np.max):
        a = ser.get(name)
        return float(fn(a)) if a is not None and len(a) else float("nan")

    def at(name, k):
        a = ser.get(name)
        return float(a[k]) if a is not None and len(a) else float("nan")

    steps = max(len(t) - 1, 0)
    return {
        "scenario": scenario.name,
        "status": status,
        "locked_up": lock is not None,
        "stop_reason": stop_reason,
        "lock_up_time_s": lock[0] if lock else None,
        "lock_up_reason": lock[1] if lock else None,
        "start_time_s": float(t[0]) if len(t) else float("nan"),
        "final_time_s": float(t[-1]) if len(t) else float("nan"),
        "dt_s": spec.dt_s,
        "steps": steps,
        "max_hookload_N": mx("hookload_N"),
        "min_hookload_N": mx("hookload_N", np.min),
        "max_surface_torque_Nm": mx("surface_torque_Nm"),
        "bit_depth_start_m": at("bit_depth_m", 0),
        "bit_depth_end_m": at("bit_depth_m", -1),
        "max_block_speed_m_per_s": mx("block_velocity_m_per_s", lambda a: np.max(np.abs(a))),
        "max_rpm": mx("rpm"),
        "max_bit_rpm": mx("bit_rpm"),
        "max_stick_slip_severity": mx("stick_slip_severity"),
        "max_weight_on_bit_N": mx("weight_on_bit_N"),
        "on_bottom_end": bool(at("on_bottom", -1) > 0.5) if ser.get("on_bottom") is not None and len(t) else None,
        "hole_depth_end_m": at("hole_depth_m", -1),
        "wall_time_s": wall_s,
        "steps_per_s": steps / wall_s if wall_s > 0 else float("nan"),
        "fmus": {k: str(v) for k, v in paths.items()},
    }


# ------------------------------------------------------------------------------------------ the master, in steps
@dataclass(eq=False)
class _Wiring:
    """Step 1, load/connect: the three FMUs extracted and every variable looked up by name (no instance yet).

    ``overrides[role]``: (setter, valueReference, value) parameter settings; ``series``: recorded
    (name, role, output); ``outputs``/``inputs``: batched ports per FMU; ``consts``: inputs held constant;
    ``strings_out``: String outputs (lock-up reasons, ...) read as events.
    """

    fmus: dict[str, _Fmu]
    overrides: dict[str, list]
    series: list[tuple[str, str, str]]
    outputs: dict[str, _Port]
    inputs: dict[str, _Port]
    in_names: dict[str, set]
    consts: list[tuple[str, str, float]]
    strings_out: list[tuple[str, str, int]]

    def free(self) -> None:
        for f in self.fmus.values():
            f.free()


@dataclass(eq=False)
class _Run:
    """What one co-simulation records as it goes: rows at the communication points, events, timing."""

    scenario: Scenario
    spec: CosimSpec
    paths: Mapping[str, Path]
    obs: Any
    t0: float
    t_end: float
    prog: _Progress
    wall0: float = field(default_factory=time.perf_counter)
    rows_t: list[float] = field(default_factory=list)
    rows: dict[str, list[float]] = field(default_factory=dict)
    events: list[tuple[float, str, str]] = field(default_factory=list)
    names: tuple[str, ...] = ()
    signal: int | None = None

    def __post_init__(self):
        self.step_idx, v_cmd, rpm_cmd = self.spec.commands()
        self.command = {"block_velocity_command_m_per_s": v_cmd, "rpm_command": rpm_cmd}   # keys of COMMANDS

    def event(self, t_s: float, level: str, text: str) -> None:
        self.events.append((t_s, level, text))
        self.obs.event(t_s, level, text)

    def last_time_s(self) -> float:
        return self.rows_t[-1] if self.rows_t else self.t0

    def result(self, status: str, stop_reason: str, lock: tuple[float, str] | None) -> CosimResult:
        t = np.array(self.rows_t)
        ser = {k: np.array(v) for k, v in self.rows.items()}
        summary = _summary(self.scenario, self.spec, t, ser, status, stop_reason, lock,
                           time.perf_counter() - self.wall0, self.paths)
        if self.signal is not None:
            summary["signal"] = interrupt.signal_name(self.signal)
        return CosimResult(t, ser, summary, tuple(self.events))


def load_and_connect(scenario: Scenario, spec: CosimSpec, paths: Mapping[str, Path], unzip_root: Path) -> _Wiring:
    """Extract the FMUs under ``unzip_root`` and resolve every parameter, output and input by name.

    Everything is checked before any instance exists: a bad name is an InputError naming the FMU.
    """
    where = spec.where
    fmus = {role: _Fmu(role, p, unzip_root) for role, p in paths.items()}
    td = fmus[TORQUE_DRAG]
    overrides: dict[str, list] = {role: [] for role in fmus}
    scen_file = str(Path(scenario.path).resolve())
    if td.has(SCENARIO_PARAMETER, "parameter") and SCENARIO_PARAMETER not in spec.torque_drag:
        overrides[TORQUE_DRAG].append(_coerce_parameter(td, SCENARIO_PARAMETER, where, scen_file))
    for key, value in COSIM_DEFAULTS.items():
        if td.has(key, "parameter") and key not in spec.torque_drag:
            overrides[TORQUE_DRAG].append(_coerce_parameter(td, key, where, value))
    for table, role in PARAMETER_TABLES.items():
        for key, value in getattr(spec, table).items():
            overrides[role].append(_coerce_parameter(fmus[role], key, where, value))
    series = [(name, role, out) for name, role, out, required in SERIES
              if required or fmus[role].has(out, "output")]
    for name, role, out in series:
        fmus[role].var(out, ("output",))
    out_names = {role: {o for _, r, o in series if r == role} for role in fmus}
    for src, o, _, _ in CONNECTIONS:
        out_names[src].add(o)
    outputs = {role: _Port(f, sorted(out_names[role]), "output") for role, f in fmus.items()}
    consts = [(role, name, val) for role, name, val in CONSTANT_INPUTS if fmus[role].has(name, "input")]
    in_names: dict[str, set] = {role: set() for role in fmus}
    for _, _, dst, inp in CONNECTIONS:
        in_names[dst].add(inp)
    for _, role, inp in COMMANDS:
        in_names[role].add(inp)
    for role, name, _ in consts:
        in_names[role].add(name)
    inputs = {role: _Port(fmus[role], sorted(names), "input") for role, names in in_names.items()}
    strings_out = [(role, n, v.valueReference) for role, f in fmus.items() for n, v in f.vars.items()
                   if v.causality == "output" and v.type == "String"]
    return _Wiring(fmus, overrides, series, outputs, inputs, in_names, consts, strings_out)


def initialise(run: _Run, w: _Wiring) -> tuple[dict, "_ProfileModel | None", CosimInfo]:
    """Step 2: instantiate, set the parameters, initialise (TorqueDrag first: its loads initialise the rig).

    Returns the parameters read back from each FMU, the visualisation solver (when the observer wants
    profiles) and the :class:`CosimInfo` handed to the observer.
    """
    fmus, t0 = w.fmus, run.t0
    td = fmus[TORQUE_DRAG]
    for f in fmus.values():
        f.instantiate(t0, run.t_end)
    for role, f in fmus.items():
        for setter, vr, value in w.overrides[role]:
            f.call(setter, t0, getattr(f.slave, setter), [vr], [value])
    for f in fmus.values():
        f.call("enterInitializationMode", t0, f.slave.enterInitializationMode)
    zero = {role: {n: 0.0 for n in w.in_names[role]} for role in fmus}
    for role, name, val in w.consts:
        zero[role][name] = val
    for name, role, inp in COMMANDS:
        zero[role][inp] = float(run.command[name][0])
    w.inputs[TORQUE_DRAG].set(t0, zero[TORQUE_DRAG])
    td.call("exitInitializationMode", t0, td.slave.exitInitializationMode)
    td.initialized = True
    out_td = w.outputs[TORQUE_DRAG].get(t0)
    for src, o, dst, inp in CONNECTIONS:
        if src == TORQUE_DRAG:
            zero[dst][inp] = out_td[o]
    for f in (fmus[DRAWWORKS], fmus[TOP_DRIVE]):
        w.inputs[f.role].set(t0, zero[f.role])
        f.call("exitInitializationMode", t0, f.slave.exitInitializationMode)
        f.initialized = True
    params = {role: MappingProxyType(f.parameters()) for role, f in fmus.items()}
    # the FMU reads back a friction_factor also when nobody set it (the scenario's, or the mean of a
    # profile with intervals): the profiles replace the scenario's friction only when it was overridden
    td_params = {**params[TORQUE_DRAG], "friction_factor": run.spec.torque_drag.get("friction_factor", -1.0)}
    profiles = _ProfileModel(run.scenario, td_params) if getattr(run.obs, "wants_profiles", False) else None
    envelope = profiles.envelope(out_td["bit_depth"], run.spec) if profiles is not None else None
    run.names = tuple(["schedule_step"] + [c[0] for c in COMMANDS] + [s[0] for s in w.series])
    run.rows = {n: [] for n in run.names}
    info = CosimInfo(scenario=run.scenario, spec=run.spec, start_time_s=t0, end_time_s=run.t_end,
                     fmu_paths=MappingProxyType(dict(run.paths)), parameters=MappingProxyType(params),
                     series_names=run.names, envelope=envelope)
    return params, profiles, info


def step_loop(run: _Run, w: _Wiring, profiles: "_ProfileModel | None") -> tuple[str, str, tuple[float, str] | None]:
    """Step 3: record the outputs at t_k, watch for lock-up, stall and SIGINT/SIGTERM, set inputs, doStep.

    Returns (status, stop_reason, lock): status "completed", "locked_up" or "interrupted" (a signal
    seen by :func:`torquedrag.interrupt.requested`: the loop stops at that communication point).
    """
    spec, fmus, obs = run.spec, w.fmus, run.obs
    dt, n_steps, t0 = spec.dt_s, spec.n_steps, run.t0
    step_idx, command = run.step_idx, run.command
    v_cmd, rpm_cmd = command["block_velocity_command_m_per_s"], command["rpm_command"]
    monitor = LockUpMonitor(spec.lock_up)
    lock: tuple[float, str] | None = None
    stop_reason = ""
    status = "completed"
    last_profile = -math.inf
    last_strings: dict[tuple[str, str], str] = {}
    flags: dict[str, float | None] = {"drawworks_stalled": None, "top_drive_stalled": None}
    prev_in = {"a": 0.0, "rpm": 0.0}   # TorqueDrag inputs over the step that led to the current state
    k = 0
    while True:
        t = t0 + k * dt
        outs = {role: w.outputs[role].get(t) for role in fmus}
        kc = min(k, n_steps - 1)
        values = {"schedule_step": float(step_idx[kc])}
        values.update((name, float(command[name][kc])) for name, _, _ in COMMANDS)
        for name, role, out in w.series:
            values[name] = outs[role][out]
        run.rows_t.append(t)
        for n in run.names:
            run.rows[n].append(values[n])
        obs.step(t, values)
        if k < n_steps and (k == 0 or step_idx[k] != step_idx[k - 1]):
            s = spec.schedule[int(step_idx[k])]
            run.event(t, "INFO", f"schedule step {int(step_idx[k]) + 1}/{len(spec.schedule)}: {s.describe()}")
        for role, n, vr in w.strings_out:
            sv = fmus[role].call("getString", t, fmus[role].slave.getString, [vr])[0]
            sv = sv.decode("utf-8", "replace") if isinstance(sv, bytes) else str(sv or "")
            if last_strings.get((role, n), "") != sv and sv:
                run.event(t, "WARN" if "lock" in n else "INFO", f"{role} {n}: {sv}")
            last_strings[(role, n)] = sv
        for flag, who in (("drawworks_stalled", "drawworks"), ("top_drive_stalled", "top drive")):
            # report a stall once, again only after it was clear for the lock-up hold time
            if values.get(flag, 0.0):
                if flags[flag] is None or t - flags[flag] > spec.lock_up.hold_time_s:
                    run.event(t, "WARN", f"{who} stalled: it cannot follow the command")
                flags[flag] = t
        if profiles is not None and (t - last_profile >= spec.profile_interval_s - 1e-9 * dt or k == n_steps):
            obs.profile(t, profiles.solve(values["bit_depth_m"], prev_in["a"], prev_in["rpm"]))
            last_profile = t
        if k > 0 and lock is None:
            why = monitor.update(t, block_velocity_command_m_per_s=float(v_cmd[k - 1]),
                                 block_velocity_m_per_s=values["block_velocity_m_per_s"],
                                 rpm_command=float(rpm_cmd[k - 1]), rpm=values["rpm"],
                                 drawworks_stalled=bool(values.get("drawworks_stalled", 0.0)),
                                 top_drive_stalled=bool(values.get("top_drive_stalled", 0.0)),
                                 string_lock_up=bool(values.get("string_lock_up", 0.0)),
                                 string_lock_up_reason=last_strings.get((TORQUE_DRAG, "lock_up_reason"), ""),
                                 hookload_N=values["hookload_N"], surface_torque_Nm=values["surface_torque_Nm"])
            if why is not None:
                lock = (t, why)
                run.event(t, "WARN", f"LOCK-UP: {why}")
                if spec.lock_up.stop:
                    status, stop_reason = "locked_up", f"lock-up: {why}"
                    if profiles is not None and last_profile < t:
                        obs.profile(t, profiles.solve(values["bit_depth_m"], prev_in["a"], prev_in["rpm"]))
                    break
        run.prog.update(t)
        if k >= n_steps:
            status = "locked_up" if lock else "completed"
            stop_reason = f"end of schedule at t = {t:.2f} s" + (f" (after a lock-up at t = {lock[0]:.2f} s)"
                                                                  if lock else "")
            break
        if interrupt.requested() is not None:
            run.signal = interrupt.acknowledge()
            status = "interrupted"
            stop_reason = f"interrupted at t = {t:.2f} s ({interrupt.signal_name(run.signal)})"
            if profiles is not None and last_profile < t:
                obs.profile(t, profiles.solve(values["bit_depth_m"], prev_in["a"], prev_in["rpm"]))
            break
        # set inputs: couplings from the outputs at t, commands held over [t, t + dt]
        ins: dict[str, dict[str, float]] = {role: {} for role in fmus}
        for src, o, dst, inp in CONNECTIONS:
            ins[dst][inp] = outs[src][o]
        for name, role, inp in COMMANDS:
            ins[role][inp] = float(command[name][k])
        for role, name, val in w.consts:
            ins[role][name] = val
        for role in fmus:
            w.inputs[role].set(t, ins[role])
        prev_in = {"a": ins[TORQUE_DRAG]["axial_velocity"], "rpm": ins[TORQUE_DRAG]["rpm"]}
        if profiles is not None:
            profiles.observe(prev_in["a"], prev_in["rpm"])
        for f in fmus.values():
            f.call("doStep", t, f.slave.doStep, t, dt)
        k += 1
    return status, stop_reason, lock


def finish(run: _Run, status: str, stop_reason: str, lock: tuple[float, str] | None) -> CosimResult:
    """Step 4: close the progress line, log the stop event, build the result and hand it to the observer."""
    run.prog.close(run.last_time_s())
    level = "WARN" if lock or status == "interrupted" else "INFO"
    run.event(run.last_time_s(), level, f"stop: {stop_reason}")
    res = run.result(status, stop_reason, lock)
    run.obs.finish(res)
    return res


def _fail(run: _Run, sf: _StepFailure) -> CosimFailure:
    """An FMU refused a call: the result up to there, handed to the observer, inside the CosimFailure."""
    run.prog.close(run.last_time_s())
    fail = sf.to_failure()
    run.event(sf.time_s, "ERROR", f"FAILED: {fail}")
    res = run.result("failed", str(fail), None)
    run.obs.finish(res)
    return fail.with_result(res)


def run_cosim(scenario: Scenario, spec: CosimSpec | None = None, *, fmu_dir=None,
              observer: CosimObserver | None = None, progress: bool = False,
              start_time_s: float = 0.0) -> CosimResult:
    """Co-simulate the scenario's ``[cosim]`` schedule with the TorqueDrag, Drawworks and TopDrive FMUs.

    Steps: :func:`load_and_connect`, :func:`initialise`, :func:`step_loop`, :func:`finish`. Returns the
    :class:`CosimResult` (end of schedule, lock-up, or SIGINT/SIGTERM in the main thread: status
    "interrupted", stopped at the next communication point); raises :class:`CosimFailure` (with
    ``.result`` up to the failure) if an FMU refuses a step, and InputError for bad input (missing
    FMUs, unknown parameter names) before anything runs.
    """
    wall0 = time.perf_counter()
    spec = spec if spec is not None else load_cosim(scenario)
    if scenario.path is None:
        raise InputError(scenario.name, "scenario.path", None,
                         "co-simulation needs a scenario loaded from a file (the TorqueDrag FMU reads it)")
    paths = find_fmus(fmu_dir)
    obs = observer if observer is not None else CosimObserver()
    t0 = float(start_time_s)
    t_end = t0 + spec.n_steps * spec.dt_s
    run = _Run(scenario, spec, paths, obs, t0, t_end, _Progress(progress, t0, t_end), wall0=wall0)
    tmp = Path(tempfile.mkdtemp(prefix="torquedrag-cosim-"))
    wiring: _Wiring | None = None
    # SIGINT/SIGTERM only set a flag here: the FMUs run Python code that would turn an exception
    # raised inside them into an FMU error (and the blame on that FMU)
    with interrupt.deferred():
        try:
            wiring = load_and_connect(scenario, spec, paths, tmp)
            if kernels_cached(Path(wiring.fmus[TORQUE_DRAG].unzipdir)) is False:
                run.prog.note("cosim: first run of this TorqueDrag.fmu build: compiling its kernels into the "
                                  "numba cache (once per build, ~10 s; build_fmu.py does it unless --no-warm)")
            params, profiles, info = initialise(run, wiring)
            obs.start(info)
            status, stop_reason, lock = step_loop(run, wiring, profiles)
            return finish(run, status, stop_reason, lock)
        except _StepFailure as sf:
            try:
                fail = _fail(run, sf)
            finally:
                if wiring is not None:
                    wiring.free()   # before the failure travels on: the instances are released now
            raise fail from None
        finally:
            if wiring is not None:
                wiring.free()
            shutil.rmtree(tmp, ignore_errors=True)
