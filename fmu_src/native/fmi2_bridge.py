"""Python side of torquedrag's native FMI 2.0 binary (fmu_src/native/fmi2_native.c); packed as resources/fmi2_bridge.py.

The C binary forwards every fmi2* call here with plain types (ints, floats, str and the addresses of the
host's arrays, read and written with ctypes).  This module

- decodes the resource URI (file: URI, percent-encoding, UTF-8) and checks the GUID against the unzipped
  modelDescription.xml, whose variable table (value reference, type, causality, variability, initial,
  min/max) it reads at instantiation;
- loads each build's packed code under its own names: a parent package ``_torquedrag_fmu_<key>`` (key from
  the GUID, itself a hash of the FMU's content) whose ``__path__`` is that FMU's resources folder, so the
  packed ``torquedrag`` and ``pythonfmu`` import as ``_torquedrag_fmu_<key>.torquedrag`` etc.  The adapter
  script runs with an ``__import__`` that maps its absolute ``torquedrag``/``pythonfmu`` imports there, so two
  builds in one process each run their own code, and ``sys.path`` is never touched per instance;
- enforces the FMI 2.0 co-simulation state machine (FMI 2.0.4 standard, section 4.2.4 and the table
  of allowed calls in 2.2.7): illegal calls return fmi2Error with a logged reason, fmi2Discard only when
  the adapter says the step could not be completed (``step_discarded`` attribute, see below);
- drives the adapter's pythonfmu ``Fmi2Slave`` subclass as pythonfmu 0.7's own wrapper does (same
  constructor keywords, ``set_real``/``get_real``..., ``do_step``, ``_get_fmu_state``...);
- forwards log messages: fmi2Error/fmi2Fatal always (also with loggingOn = false), the others only when
  logging is on and the category is enabled; the category is never NULL.

Adapter protocol: ``do_step`` returns True (fmi2OK) or False.  False means fmi2Error (the step was refused,
e.g. invalid inputs or parameters) unless the adapter set ``self.step_discarded = True`` before returning,
which means the step could not be completed (fmi2Discard, e.g. the bit would reach the surface); with
``self.step_completed_until = t'`` the adapter says it advanced up to t' (fmi2LastSuccessfulTime, e.g. the
bit stopped at TD).  The adapter logs a discard with status fmi2Discard (category logStatusDiscard).
An exception escaping an adapter method is fmi2Error with the traceback logged, never fmi2Fatal.
FMU state: an adapter that lists its non-variable state keys in ``FMU_STATE_KEYS`` gets
``_set_fmu_state(state, initialized)`` with the variables already checked against the variable table; it
checks the rest and restores atomically (a refused state leaves the instance as it was), also into a
fresh instance (``initialized``: the state was taken after fmi2ExitInitializationMode).
"""
from __future__ import annotations

import builtins
import ctypes
import hashlib
import importlib.machinery
import importlib.util
import json
import math
import os
import site
import sys
import threading
import traceback
import urllib.parse
from xml.etree import ElementTree as ET

OK, WARNING, DISCARD, ERROR, FATAL, PENDING = range(6)
_STATUS_NAME = {OK: "ok", WARNING: "warning", DISCARD: "discard", ERROR: "error", FATAL: "fatal"}
REAL, INTEGER, BOOLEAN, STRING = range(4)
_KIND_NAME = {REAL: "Real", INTEGER: "Integer", BOOLEAN: "Boolean", STRING: "String"}
#: modelDescription type element -> the fmi2Get/Set family that accesses it
_XML_KIND = {"Real": REAL, "Integer": INTEGER, "Enumeration": INTEGER, "Boolean": BOOLEAN, "String": STRING}
INSTANTIATED, INIT, STEP_COMPLETE, STEP_FAILED, TERMINATED, ERROR_STATE = (
    "instantiated", "initializationMode", "stepComplete", "stepFailed", "terminated", "error")
#: packages packed in resources/ that adapters import by absolute name; mapped per build
PACKED_TOP_LEVEL = ("torquedrag", "pythonfmu")
PYTHON_JSON = "python.json"
ENV_PYTHONPATH = "TORQUEDRAG_FMU_PYTHONPATH"
_LOG_FN = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_char_p)
#: one lock per process, shared with the native binary's bootstrap (every copy, every bridge version): held
#: while the bridge is loaded, while an instance is made or reset (sys.path, the build's modules) and while
#: an adapter initialises or restores a state (the first imports of numpy/scipy/numba are not thread-safe
#: in every version); never while a step runs
_LOCK = sys.__dict__.setdefault("_torquedrag_fmu_lock", threading.RLock())
#: set in sys by the native binary when one of its copies started the interpreter (a non-Python host)
_STARTED_MARK = "_torquedrag_fmu_started_python"


class FmiCallError(Exception):
    """An illegal call: the FMI function returns fmi2Error and logs this message."""


# ---------------------------------------------------------------------------------------------- resources
def resource_path(uri: str) -> str:
    """Local folder of an FMI resource location: ``file:///a/b%23c`` -> ``/a/b#c`` (RFC 8089, UTF-8).

    Accepts ``file:/p``, ``file:///p``, ``file://localhost/p`` and, leniently, a plain path.
    """
    if not uri:
        raise FmiCallError("fmi2Instantiate: no resource location given; pass the file: URI of the unzipped "
                           "FMU's resources folder")
    if not uri.lower().startswith("file:"):
        return uri
    parts = urllib.parse.urlsplit(uri)
    if parts.netloc not in ("", "localhost"):
        raise FmiCallError(f"fmi2Instantiate: resource location {uri!r} is on host {parts.netloc!r}; "
                           "only local file: URIs are supported (unzip the FMU on this machine)")
    path = urllib.parse.unquote(parts.path, encoding="utf-8", errors="surrogateescape")
    if os.name == "nt" and len(path) > 2 and path[0] == "/" and path[2] == ":":
        path = path[1:]
    return path.rstrip("/") or "/"


def setup_site(resources: str, initialised_here: bool) -> list[str]:
    """Make the build environment's packages importable (once per process; never grows sys.path again).

    When this library initialised the interpreter (a non-Python host), the site directories recorded
    at build time in ``resources/python.json`` are added (with their .pth files) ahead of the
    interpreter's own site-packages.  ``TORQUEDRAG_FMU_PYTHONPATH`` (os.pathsep-separated) is added
    first in every host.  Returns the folders added now.
    """
    wanted = [p for p in os.environ.get(ENV_PYTHONPATH, "").split(os.pathsep) if p]
    if initialised_here:
        try:
            with open(os.path.join(resources, PYTHON_JSON), encoding="utf-8") as f:
                wanted += list(json.load(f).get("site_dirs", []))
        except FileNotFoundError:
            pass
    added = []
    for d in wanted:
        if d in sys.path or not os.path.isdir(d):
            continue
        before = list(sys.path)
        site.addsitedir(d)
        new = [p for p in sys.path if p not in before]
        rest = [p for p in sys.path if p in before]
        first_site = next((i for i, p in enumerate(rest) if p.rstrip("/").endswith(("site-packages", "dist-packages"))
                           and p not in added), len(rest))
        sys.path[:] = rest[:first_site] + new + rest[first_site:]
        added += new
    return added


# ---------------------------------------------------------------------------------------------- the XML
class Variable:
    __slots__ = ("vr", "name", "kind", "xml_type", "causality", "variability", "initial", "min", "max", "items")

    def describe(self) -> str:
        return f"'{self.name}' (vr {self.vr}, {self.causality} {self.variability} {self.xml_type})"


def _default_initial(causality: str, variability: str) -> str | None:
    """FMI 2.0 table of the default 'initial' (section 2.2.7)."""
    if causality in ("input", "independent"):
        return None
    if variability == "constant":
        return "exact"
    if causality == "parameter":
        return "exact"
    return "calculated"


def read_model_description(path: str) -> tuple[ET.Element, dict[int, list[Variable]]]:
    """Root element and the variables per value reference (aliases share one) of modelDescription.xml."""
    root = ET.parse(path).getroot()
    types = {t.get("name"): next(iter(t), None) for t in root.iterfind("TypeDefinitions/SimpleType")}
    table: dict[int, list[Variable]] = {}
    for sv in root.iterfind("ModelVariables/ScalarVariable"):
        elem = next(iter(sv))
        v = Variable()
        v.vr, v.name, v.xml_type = int(sv.get("valueReference")), sv.get("name"), elem.tag
        v.kind = _XML_KIND[elem.tag]
        v.causality = sv.get("causality", "local")
        v.variability = sv.get("variability", "discrete" if elem.tag != "Real" else "continuous")
        v.initial = sv.get("initial", _default_initial(v.causality, v.variability))
        declared = types.get(elem.get("declaredType"))
        lim = {}
        for key in ("min", "max"):
            text = elem.get(key, declared.get(key) if declared is not None else None)
            lim[key] = None if text is None else float(text)
        v.min, v.max = lim["min"], lim["max"]
        v.items = None
        if elem.tag == "Enumeration" and declared is not None:
            v.items = {int(i.get("value")): i.get("name") for i in declared.iterfind("Item")}
        table.setdefault(v.vr, []).append(v)
    return root, table


# ---------------------------------------------------------------------------------------------- bytecode
def _pyc_root() -> str | None:
    """Folder of the packed code's compiled bytecode, shared by every extraction of every build (an FMU is
    unzipped into a new folder per run, where Python's own __pycache__ would be compiled anew each time):
    $TORQUEDRAG_PYC_DIR, else <$XDG_CACHE_HOME or ~/.cache>/torquedrag/fmu-pyc; None (then compiled per run): no
    home to put it in (HOME empty or unset) or not writable."""
    root = os.environ.get("TORQUEDRAG_PYC_DIR")
    if not root:
        home = os.path.expanduser("~")
        base = os.environ.get("XDG_CACHE_HOME") or (os.path.join(home, ".cache") if home not in ("", "~", os.sep)
                                                    else "")
        root = os.path.join(base, "torquedrag", "fmu-pyc") if base else ""
    if not os.path.isabs(root):   # no home in the host (HOME empty or unset): no cache, never the host's cwd or /
        return None
    try:
        os.makedirs(root, exist_ok=True)
    except OSError:
        return None
    return root if os.access(root, os.W_OK) else None


class _CachedSourceLoader(importlib.machinery.SourceFileLoader):
    """SourceFileLoader whose bytecode lives in _pyc_root(), named by the hash of the source (PEP 552
    checked-hash pyc: valid whatever the extracted file's timestamp, shared by identical files)."""

    root: str | None = None

    def get_code(self, fullname):
        import marshal

        path = self.get_filename(fullname)
        source = self.get_data(path)
        if self.root is None:
            return super().get_code(fullname)
        key = importlib.util.source_hash(source)
        pyc = os.path.join(self.root, hashlib.sha256(source).hexdigest()[:32] + "."
                           + (sys.implementation.cache_tag or "py") + ".pyc")
        head = importlib.util.MAGIC_NUMBER + (3).to_bytes(4, "little") + key   # flags 3: checked hash
        try:
            with open(pyc, "rb") as f:
                data = f.read()
            if data[:16] == head:
                code = marshal.loads(data[16:])
                return _fix_filename(code, path)
        except (OSError, ValueError, EOFError, TypeError):
            pass
        code = compile(source, path, "exec", dont_inherit=True)
        tmp = f"{pyc}.{os.getpid()}.{threading.get_ident()}.tmp"   # one per writer: threads of one host too
        try:
            with open(tmp, "wb") as f:
                f.write(head + marshal.dumps(code))
            os.replace(tmp, pyc)
        except OSError:   # a full or read-only cache: the code runs, nothing half-written is left
            try:
                os.unlink(tmp)
            except OSError:
                pass
        return code


def _fix_filename(code, path: str):
    """The code object (and those nested in it) with co_filename = ``path`` (the file in this extraction)."""
    fix = getattr(__import__("_imp"), "_fix_co_filename", None)
    if fix is not None:
        fix(code, path)
    return code


def _use_bytecode_cache(resources: str):
    """Python files under ``resources`` load through _CachedSourceLoader (their folders' finders); returns
    the loader class (for the adapter script, loaded by path), None without a writable cache folder."""
    root = _pyc_root()
    if root is None:
        return None
    loader = type("_Loader", (_CachedSourceLoader,), {"root": root})
    details = [(loader, importlib.machinery.SOURCE_SUFFIXES),
               (importlib.machinery.SourcelessFileLoader, importlib.machinery.BYTECODE_SUFFIXES)]
    for folder, dirs, _ in os.walk(resources):
        dirs[:] = [d for d in dirs if d != "__pycache__"]
        sys.path_importer_cache[folder] = importlib.machinery.FileFinder(folder, *details)
    return loader


# ---------------------------------------------------------------------------------------------- builds
class Build:
    """One FMU build's code, loaded under its own module names (see the module docstring)."""

    def __init__(self, key: str, resources: str, module_name: str):
        self.key, self.resources, self.module_name = key, resources, module_name
        self.package = f"_torquedrag_fmu_{key}"
        spec = importlib.machinery.ModuleSpec(self.package, None, is_package=True)
        spec.submodule_search_locations = [resources]
        parent = importlib.util.module_from_spec(spec)
        parent.__doc__ = f"torquedrag FMU build {key}: packed code from {resources}"
        sys.modules[self.package] = parent
        try:
            cached = _use_bytecode_cache(resources)
            self.builtins = dict(builtins.__dict__, __import__=self._import)
            name = f"{self.package}.{module_name}"
            script = os.path.join(resources, module_name + ".py")
            # the adapter script's bytecode from the cache too (it was compiled anew on every run)
            mspec = importlib.util.spec_from_file_location(
                name, script, loader=cached(name, script) if cached is not None else None)
            module = importlib.util.module_from_spec(mspec)
            module.__dict__["__builtins__"] = self.builtins
            sys.modules[name] = module
            mspec.loader.exec_module(module)
            self.module = module
            base = sys.modules[f"{self.package}.pythonfmu.fmi2slave"].Fmi2Slave
            found = [c for c in vars(module).values() if isinstance(c, type) and issubclass(c, base)
                     and c is not base and c.__module__ == name]
            if not found:
                raise FmiCallError(f"fmi2Instantiate: {module_name}.py in {resources} defines no Fmi2Slave subclass")
            self.slave_class = max(found, key=lambda c: len(c.__mro__))
        except BaseException:
            for m in [m for m in sys.modules if m == self.package or m.startswith(self.package + ".")]:
                del sys.modules[m]
            raise

    def rebase(self, resources: str) -> None:
        """Import what is not loaded yet from ``resources``: this build's first folder is gone (a host that
        unzipped the FMU again and removed the first copy, e.g. two co-simulations in one process), so the
        packages' search paths move to the new copy of the same content (same key)."""
        old = os.path.join(self.resources, "")
        for name, m in list(sys.modules.items()):
            if name != self.package and not name.startswith(self.package + "."):
                continue
            path = getattr(m, "__path__", None)
            if path is None:
                continue
            moved = [os.path.join(resources, p[len(old):]) if p.startswith(old) else
                     (resources if p == self.resources else p) for p in path]
            try:
                path[:] = moved
            except TypeError:   # not a list (a namespace path)
                m.__path__ = moved
        self.resources = resources

    def _import(self, name, globals=None, locals=None, fromlist=(), level=0):
        if level == 0 and name.partition(".")[0] in PACKED_TOP_LEVEL:
            full = f"{self.package}.{name}"
            module = builtins.__import__(full, globals, locals, fromlist, 0)
            return module if fromlist else sys.modules[f"{self.package}.{name.partition('.')[0]}"]
        return builtins.__import__(name, globals, locals, fromlist, level)


_BUILDS: dict[str, Build] = {}


def build_for(guid: str, resources: str) -> Build:
    """This build's code, loaded once per process; keyed by the GUID (a hash of the FMU's content), the adapter
    script and the manifest (which holds the packed torquedrag's digest)."""
    try:
        with open(os.path.join(resources, "slavemodule.txt"), encoding="utf-8") as f:
            module_name = f.readline().strip()
        h = hashlib.sha256(guid.encode("utf-8"))
        for name in (module_name + ".py", "fmu_manifest.json"):  # also tells hand-edited copies apart
            if os.path.isfile(os.path.join(resources, name)):
                with open(os.path.join(resources, name), "rb") as f:
                    h.update(f.read())
    except OSError as e:
        raise FmiCallError(f"fmi2Instantiate: cannot read the adapter's name from {resources}/slavemodule.txt "
                           f"({e}); is this a torquedrag FMU, completely unzipped?") from None
    key = h.hexdigest()[:16]
    b = _BUILDS.get(key)
    if b is None:
        b = _BUILDS[key] = Build(key, resources, module_name)
    elif b.resources != resources and not os.path.isdir(b.resources):
        b.rebase(resources)   # the first unzipped copy was removed: later imports come from this one
    return b


# ---------------------------------------------------------------------------------------------- instances
def _hint(e: BaseException) -> str:
    """For a module that cannot be imported: which Python looked where, and the variable to set."""
    if not isinstance(e, ImportError):
        return ""
    return (f" [Python {sys.version.split()[0]} at {sys.prefix}, sys.path = {sys.path}; set {ENV_PYTHONPATH} to "
            "the site-packages folder of a Python with numpy and scipy: docs/fmu.md, 'Using the FMU in your tool']")


def _escape(msg: str) -> bytes:
    """Messages are printf formats to the host (FMI 2.0, 2.1.5): a literal '%' is written '%%'."""
    return msg.replace("%", "%%").encode("utf-8", "replace")


class Instance:
    """One fmi2Component: the state machine around one adapter instance."""

    def __init__(self, uri, guid, name, fmu_type, visible, logging_on, log_fn, comp, initialised_here):
        self._log_fn = _LOG_FN(log_fn)
        self._comp = comp
        self.name = name
        self.logging_on = bool(logging_on)
        self.categories: set[str] | None = None  # None = all
        self.state = None
        self.slave = None
        self._strings: list = []
        self._states: dict[int, tuple] = {}
        self._serialized: dict[int, bytes] = {}
        self._next_state = 1
        self.last_successful_time = 0.0
        self.resources = resource_path(uri)
        # the unzipped FMU's modelDescription.xml, else the build's copy in resources/ (fmpy unzips only
        # binaries/ and resources/); the GUID check below compares against the one that is read
        md_path = os.path.join(os.path.dirname(self.resources), "modelDescription.xml")
        if not os.path.isfile(md_path):
            md_path = os.path.join(self.resources, "modelDescription.xml")
        if not os.path.isfile(md_path):
            raise FmiCallError(f"fmi2Instantiate: no modelDescription.xml next to or in {self.resources!r} (resource "
                               f"location {uri!r}); give the URI of the unzipped FMU's resources folder")
        root, self.variables = read_model_description(md_path)
        self.log_category_names = {c.get("name") for c in root.iterfind("LogCategories/Category")}
        initialised_here = bool(initialised_here) or bool(getattr(sys, _STARTED_MARK, False))
        with _LOCK:
            added = setup_site(self.resources, initialised_here)
        try:
            np_spec = importlib.util.find_spec("numpy")
        except (ImportError, ValueError):
            np_spec = None
        self.log(OK, f"{name}: Python {sys.version.split()[0]} at {sys.prefix} "
                     f"({'started by the FMU' if initialised_here else 'of the host'}); numpy from "
                     f"{os.path.dirname(os.path.dirname(np_spec.origin)) if np_spec else 'NOWHERE (not installed)'}"
                     f"{'; added to sys.path: ' + ', '.join(added) if added else ''}")
        xml_guid = root.get("guid")
        if guid != xml_guid:
            raise FmiCallError(f"fmi2Instantiate: GUID {guid!r} does not match {xml_guid!r} in {md_path}: "
                               "the master read another FMU's modelDescription.xml; re-import the FMU")
        if fmu_type != 1:
            raise FmiCallError("fmi2Instantiate: this FMU supports co-simulation only (fmuType = fmi2CoSimulation), "
                               "not model exchange")
        self.guid = xml_guid
        self.visible = bool(visible)
        with _LOCK:
            self.build = build_for(guid, self.resources)
            self._new_slave()

    # ------------------------------------------------------------------ plumbing
    def log(self, status: int, msg: str, category: str | None = None) -> None:
        if category is None:
            category = f"logStatus{_STATUS_NAME.get(status, 'error').capitalize()}"
            if category not in self.log_category_names:
                category = "logAll"
        if status < DISCARD:   # fmi2Discard, fmi2Error and fmi2Fatal are always logged: they explain a status
            if not self.logging_on or (self.categories is not None and category not in self.categories
                                       and "logAll" not in self.categories):
                return
        self._log_fn(self._comp, int(status), category.encode("utf-8"), _escape(msg))

    def _drain(self) -> int:
        """Forward the adapter's queued messages; returns the worst status among them."""
        worst = OK
        if self.slave is None:
            return worst
        queue = self.slave.log_queue
        while queue:
            m = queue.pop(0)
            status = int(m.status)
            worst = max(worst, status)
            self.log(status, str(m.msg), m.category or None)
        return worst

    def call(self, fn_name: str, allowed, fn, *args):
        """Run ``fn(*args)`` if the state allows ``fn_name``; exceptions -> fmi2Error with the reason logged."""
        try:
            if self.state not in allowed:
                raise FmiCallError(f"{fn_name} is not allowed in state {self.state} (FMI 2.0 co-simulation "
                                   f"state machine; allowed in: {', '.join(allowed)})")
            status = fn(*args)
            self._drain()
            return OK if status is None else status
        except FmiCallError as e:
            self._drain()
            self.log(ERROR, f"{self.name}: {e}")
            return ERROR
        except Exception as e:
            self._drain()
            self.log(ERROR, f"{self.name}: {fn_name} failed: {type(e).__name__}: {e}{_hint(e)}\n"
                            f"{traceback.format_exc()}")
            return ERROR

    def _new_slave(self) -> None:
        with _LOCK:
            self.slave = self.build.slave_class(instance_name=self.name, resources=self.resources,
                                                visible=self.visible)
        self.state = INSTANTIATED
        self._drain()

    # ------------------------------------------------------------------ life cycle
    def setup_experiment(self, tol_defined, tol, start, stop_defined, stop):
        def run():
            self.last_successful_time = float(start)
            self.slave.setup_experiment(float(start), float(stop) if stop_defined else None,
                                        float(tol) if tol_defined else None)
        return self.call("fmi2SetupExperiment", (INSTANTIATED,), run)

    def enter_initialization_mode(self):
        def run():
            self.slave.enter_initialization_mode()
            self.state = INIT
        return self.call("fmi2EnterInitializationMode", (INSTANTIATED,), run)

    def exit_initialization_mode(self):
        def run():
            try:
                with _LOCK:
                    self.slave.exit_initialization_mode()
            except Exception as e:
                self.state = ERROR_STATE
                raise FmiCallError(f"fmi2ExitInitializationMode failed ({type(e).__name__}: {e}{_hint(e)}); "
                                   "only fmi2Reset or fmi2FreeInstance are allowed now") from None
            self.state = STEP_COMPLETE
        return self.call("fmi2ExitInitializationMode", (INIT,), run)

    def do_step(self, t, h, no_set_prior):
        def run():
            if not math.isfinite(t):
                raise FmiCallError(f"fmi2DoStep: currentCommunicationPoint = {t!r} is not a finite time; "
                                   "nothing was computed")
            if not (math.isfinite(h) and h > 0):
                raise FmiCallError(f"fmi2DoStep: communicationStepSize = {h!r} must be a finite number > 0; "
                                   "nothing was computed")
            self.slave.__dict__.pop("step_discarded", None)
            self.slave.__dict__.pop("step_completed_until", None)
            try:
                ok = self.slave.do_step(float(t), float(h))
            except Exception as e:
                self.state = ERROR_STATE
                raise FmiCallError(f"fmi2DoStep at t = {t!r} s raised {type(e).__name__}: {e}\n"
                                   f"{traceback.format_exc()}") from None
            if ok:
                self.last_successful_time = float(t) + float(h)
                return OK
            if self.slave.__dict__.pop("step_discarded", False):
                # the adapter may have advanced part of the step (e.g. the bit to TD): fmi2LastSuccessfulTime
                reached = self.slave.__dict__.pop("step_completed_until", None)
                if reached is not None and math.isfinite(reached) and t <= reached <= t + h:
                    self.last_successful_time = float(reached)
                self.state = STEP_FAILED
                return DISCARD
            return ERROR  # refused (the adapter logged why), nothing changed: the instance stays usable
        return self.call("fmi2DoStep", (STEP_COMPLETE,), run)

    def terminate(self):
        def run():
            self.slave.terminate()
            self.state = TERMINATED
        return self.call("fmi2Terminate", (STEP_COMPLETE, STEP_FAILED), run)

    def reset(self):
        return self.call("fmi2Reset", (INSTANTIATED, INIT, STEP_COMPLETE, STEP_FAILED, TERMINATED, ERROR_STATE),
                         self._new_slave)

    def free(self):
        self._drain()
        self.slave = None
        self._states.clear()
        self._serialized.clear()
        return OK

    def set_debug_logging(self, on, n, cats_addr):
        def run():
            names = [ctypes.c_char_p.from_address(cats_addr + i * ctypes.sizeof(ctypes.c_char_p)).value
                     for i in range(n)] if n else []
            names = [b.decode("utf-8", "replace") if b is not None else "" for b in names]
            unknown = [c for c in names if c not in self.log_category_names]
            if unknown:
                raise FmiCallError(f"fmi2SetDebugLogging: unknown log categories {unknown}; "
                                   f"known: {sorted(self.log_category_names)}")
            self.logging_on = bool(on)
            self.categories = set(names) if names else None
        return self.call("fmi2SetDebugLogging", (INSTANTIATED, INIT, STEP_COMPLETE, STEP_FAILED, TERMINATED,
                                                 ERROR_STATE), run)

    # ------------------------------------------------------------------ variables
    def _lookup(self, fn: str, kind: int, vr: int) -> Variable:
        vs = self.variables.get(vr)
        if not vs:
            raise FmiCallError(f"{fn}: value reference {vr} does not exist (valid: "
                               f"{min(self.variables)}..{max(self.variables)}, see modelDescription.xml)")
        for v in vs:
            if v.kind == kind:
                return v
        raise FmiCallError(f"{fn}: value reference {vr} is {vs[0].describe()}, not {_KIND_NAME[kind]}: "
                           f"use fmi2Get/Set{_KIND_NAME[vs[0].kind]}")

    def _settable(self, fn: str, v: Variable) -> None:
        why = None
        if self.state in (STEP_FAILED, TERMINATED, ERROR_STATE):
            why = f"no variable can be set in state {self.state}"
        elif v.causality == "output":
            why = "it is an output, computed by the FMU"
        elif v.causality == "independent":
            why = "it is the independent variable (time)"
        elif v.variability == "constant":
            why = "it is a constant"
        elif v.causality == "input":
            pass
        elif v.initial == "calculated":
            why = "it is calculated by the FMU (initial = calculated)"
        elif self.state == INSTANTIATED:
            if v.initial not in ("exact", "approx"):
                why = "only variables with initial = exact or approx can be set before initialization"
        elif self.state == INIT:
            if v.initial != "exact":
                why = "in initialization mode only inputs and variables with initial = exact can be set"
        elif self.state == STEP_COMPLETE:
            if not (v.causality == "parameter" and v.variability == "tunable"):
                why = (f"a {v.variability} {v.causality} can only be set before fmi2ExitInitializationMode; "
                       "after initialization only inputs and tunable parameters can be set")
        if why:
            raise FmiCallError(f"{fn}: cannot set {v.describe()}: {why} (FMI 2.0, section 2.2.7); "
                               "the value was not changed")

    def _check_value(self, fn: str, v: Variable, value) -> None:
        if v.kind == REAL and not math.isfinite(value):
            raise FmiCallError(f"{fn}: {v.describe()} = {value!r}: not a finite number; the value was not changed "
                               "(set a finite value)")
        if v.kind in (REAL, INTEGER):
            if (v.min is not None and value < v.min) or (v.max is not None and value > v.max):
                raise FmiCallError(f"{fn}: {v.describe()} = {value!r} is outside [min, max] = [{v.min}, {v.max}] "
                                   "of modelDescription.xml; the value was not changed")
            if v.items is not None and int(value) not in v.items:
                raise FmiCallError(f"{fn}: {v.describe()} = {value!r} is not one of the enumeration's items "
                                   f"{sorted(v.items)}; the value was not changed")

    def _slave_kind(self, v: Variable) -> int:
        """The pythonfmu type the adapter registered (an XML Boolean/Enumeration may be an Integer there)."""
        sv = self.slave.vars.get(v.vr)
        name = type(sv).__name__ if sv is not None else ""
        return {"Real": REAL, "Integer": INTEGER, "Boolean": BOOLEAN, "String": STRING}.get(name, v.kind)

    _CTYPE = {REAL: ctypes.c_double, INTEGER: ctypes.c_int, BOOLEAN: ctypes.c_int, STRING: ctypes.c_char_p}
    _GET = {REAL: "get_real", INTEGER: "get_integer", BOOLEAN: "get_boolean", STRING: "get_string"}
    _SET = {REAL: "set_real", INTEGER: "set_integer", BOOLEAN: "set_boolean", STRING: "set_string"}

    def get(self, kind, vr_addr, n, values_addr):
        fn = f"fmi2Get{_KIND_NAME[kind]}"

        def run():
            if n == 0:
                return
            vrs = list((ctypes.c_uint * n).from_address(vr_addr))
            vs = [self._lookup(fn, kind, vr) for vr in vrs]
            out = []
            for v in vs:
                sk = self._slave_kind(v)
                out.append(getattr(self.slave, self._GET[sk])([v.vr])[0])
            arr = (self._CTYPE[kind] * n).from_address(values_addr)
            if kind == STRING:
                self._strings = [ctypes.create_string_buffer(str(x).encode("utf-8")) for x in out]
                ptrs = (ctypes.c_void_p * n).from_address(values_addr)
                for i, buf in enumerate(self._strings):
                    ptrs[i] = ctypes.addressof(buf)
            elif kind == REAL:
                for i, x in enumerate(out):
                    arr[i] = float(x)
            else:
                for i, x in enumerate(out):
                    arr[i] = int(x)
        return self.call(fn, (INSTANTIATED, INIT, STEP_COMPLETE, STEP_FAILED, TERMINATED, ERROR_STATE), run)

    def set(self, kind, vr_addr, n, values_addr):
        fn = f"fmi2Set{_KIND_NAME[kind]}"

        def run():
            if n == 0:
                return
            vrs = list((ctypes.c_uint * n).from_address(vr_addr))
            raw = list((self._CTYPE[kind] * n).from_address(values_addr))
            if kind == STRING:
                if any(r is None for r in raw):
                    raise FmiCallError(f"{fn}: a NULL string; the values were not changed")
                raw = [r.decode("utf-8", "surrogateescape") for r in raw]
            elif kind == BOOLEAN:
                raw = [r != 0 for r in raw]
            vs = [self._lookup(fn, kind, vr) for vr in vrs]
            for v, x in zip(vs, raw):  # every value is checked before any is applied
                self._settable(fn, v)
                self._check_value(fn, v, x)
            for v, x in zip(vs, raw):
                sk = self._slave_kind(v)
                getattr(self.slave, self._SET[sk])([v.vr], [int(x) if sk == INTEGER else x])
        return self.call(fn, (INSTANTIATED, INIT, STEP_COMPLETE, STEP_FAILED, TERMINATED, ERROR_STATE), run)

    # ------------------------------------------------------------------ FMU state
    # An FMU state is (the adapter's state dict, the state-machine state, fmi2LastSuccessfulTime).  Its bytes:
    #   MAGIC, one line of JSON {"version", "guid", "model", "machine", "last_successful_time", "slave"},
    #   one line with the SHA-256 (hex) of everything before it.
    # Restoring (fmi2SetFMUstate, and fmi2DeSerializeFMUstate already) checks everything before anything is
    # changed: the checksum, the version, this FMU's GUID, a legal state-machine state, and every value
    # (_check_slave_state: the variable table's types, finiteness and min/max, no unknown keys, then the
    # adapter's own checks in its _set_fmu_state, which is atomic); a refused state leaves the instance as it was.
    _ANY = (INSTANTIATED, INIT, STEP_COMPLETE, STEP_FAILED, TERMINATED)
    MAGIC = b"torquedrag-fmu-state\n"
    STATE_VERSION = 2

    def _store(self, entry) -> int:
        handle = self._next_state
        self._next_state += 1
        self._states[handle] = entry
        return handle

    def get_fmu_state(self, handle_addr):
        def run():
            handle = ctypes.c_void_p.from_address(handle_addr)
            entry = (self.slave._get_fmu_state(), self.state, self.last_successful_time)
            if handle.value and handle.value in self._states:
                self._states[handle.value] = entry
                self._serialized.pop(handle.value, None)
            else:
                handle.value = self._store(entry)
        return self.call("fmi2GetFMUstate", self._ANY, run)

    def _check_slave_state(self, fn: str, state) -> None:
        """Every value of an adapter state against the variable table; FmiCallError if one is not legal."""
        if not isinstance(state, dict) or not all(isinstance(k, str) for k in state):
            raise FmiCallError(f"{fn}: the FMU state is not a table of named values")
        by_name = {v.name: v for vs in self.variables.values() for v in vs}
        registered = {sv.name for sv in self.slave.vars.values()}
        extra = set(getattr(self.slave, "FMU_STATE_KEYS", ()))
        missing = sorted((registered | extra) - set(state))
        unknown = sorted(set(state) - registered - extra)
        if missing or unknown:
            raise FmiCallError(f"{fn}: the FMU state does not fit this FMU (missing {missing[:8]}, unknown "
                               f"{unknown[:8]}); it was not restored")
        for name in registered:
            v, x = by_name.get(name), state[name]
            if v is None:
                continue
            kind = self._slave_kind(v)
            ok = {REAL: isinstance(x, (int, float)) and not isinstance(x, bool),
                  INTEGER: isinstance(x, int) and not isinstance(x, bool),
                  BOOLEAN: isinstance(x, (bool, int)) and x in (0, 1),
                  STRING: isinstance(x, str)}[kind]
            if not ok:
                raise FmiCallError(f"{fn}: FMU state value of {v.describe()} is {x!r}, not a {_KIND_NAME[kind]}; "
                                   "the state was not restored")
            if kind in (REAL, INTEGER):
                if not math.isfinite(x):
                    raise FmiCallError(f"{fn}: FMU state value of {v.describe()} = {x!r} is not finite; the state "
                                       "was not restored")
                if (v.min is not None and x < v.min) or (v.max is not None and x > v.max):
                    raise FmiCallError(f"{fn}: FMU state value of {v.describe()} = {x!r} is outside [min, max] = "
                                       f"[{v.min}, {v.max}]; the state was not restored")
                if v.items is not None and int(x) not in v.items:
                    raise FmiCallError(f"{fn}: FMU state value of {v.describe()} = {x!r} is not an item of its "
                                       "enumeration; the state was not restored")

    def _check_entry(self, fn: str, entry) -> None:
        """FmiCallError unless ``entry`` (slave values, state-machine state, last successful time) is one this
        instance can be restored to: a state an FMU state can be taken in, a finite time, valid values."""
        state, machine, t = entry
        if machine not in self._ANY:
            raise FmiCallError(f"{fn}: {machine!r} is not a state of the FMI 2.0 co-simulation state machine in "
                               f"which an FMU state can be taken ({', '.join(self._ANY)})")
        if isinstance(t, bool) or not isinstance(t, (int, float)) or not math.isfinite(t):
            raise FmiCallError(f"{fn}: last successful time {t!r} is not a finite number")
        self._check_slave_state(fn, state)

    def _restore(self, fn: str, entry) -> None:
        self._check_entry(fn, entry)
        state, machine, t = entry
        initialized = machine in (STEP_COMPLETE, STEP_FAILED, TERMINATED)
        try:
            with _LOCK:   # may build the adapter's model (imports)
                if getattr(self.slave, "FMU_STATE_KEYS", None) is not None:
                    self.slave._set_fmu_state(dict(state), initialized)
                else:
                    self.slave._set_fmu_state(dict(state))
        except FmiCallError:
            raise
        except Exception as e:
            known = any(c.__name__ == "TorqueDragError" for c in type(e).__mro__)
            raise FmiCallError(f"{fn}: the FMU state was not restored, the instance is unchanged: "
                               f"{type(e).__name__}: {e}" + ("" if known else "\n" + traceback.format_exc())) from None
        self.state, self.last_successful_time = machine, float(t)

    def set_fmu_state(self, handle):
        def run():
            if handle not in self._states:
                raise FmiCallError(f"fmi2SetFMUstate: unknown FMU state {handle:#x} (freed, or of another instance)")
            self._restore("fmi2SetFMUstate", self._states[handle])
        return self.call("fmi2SetFMUstate", self._ANY, run)

    def free_fmu_state(self, handle_addr):
        def run():
            handle = ctypes.c_void_p.from_address(handle_addr)
            if handle.value:
                if self._states.pop(handle.value, None) is None:
                    raise FmiCallError(f"fmi2FreeFMUstate: unknown FMU state {handle.value:#x}")
                self._serialized.pop(handle.value, None)
            handle.value = None
        return self.call("fmi2FreeFMUstate", self._ANY + (ERROR_STATE,), run)

    def _bytes(self, handle) -> bytes:
        if handle not in self._states:
            raise FmiCallError(f"unknown FMU state {handle:#x}")
        if handle not in self._serialized:
            state, machine, t = self._states[handle]
            try:
                body = json.dumps({"version": self.STATE_VERSION, "guid": self.guid,
                                   "model": type(self.slave).__name__, "machine": machine,
                                   "last_successful_time": t, "slave": state},
                                  allow_nan=False, separators=(",", ":")).encode("utf-8")
            except ValueError as e:
                raise FmiCallError(f"this FMU state holds a value that is not finite ({e}); it cannot be serialized")
            head = self.MAGIC + body + b"\n"
            self._serialized[handle] = head + hashlib.sha256(head).hexdigest().encode("ascii") + b"\n"
        return self._serialized[handle]

    def serialized_size(self, handle, size_addr):
        def run():
            ctypes.c_size_t.from_address(size_addr).value = len(self._bytes(handle))
        return self.call("fmi2SerializedFMUstateSize", self._ANY, run)

    def serialize(self, handle, buf_addr, size):
        def run():
            data = self._bytes(handle)
            if size < len(data):
                raise FmiCallError(f"fmi2SerializeFMUstate: buffer of {size} bytes, {len(data)} needed "
                                   "(call fmi2SerializedFMUstateSize first)")
            ctypes.memmove(buf_addr, data, len(data))
        return self.call("fmi2SerializeFMUstate", self._ANY, run)

    def _parse(self, data: bytes):
        """(state, machine, t) of serialized bytes, checked (checksum, version, GUID, values); FmiCallError if not."""
        fn = "fmi2DeSerializeFMUstate"
        if not data.startswith(self.MAGIC):
            raise FmiCallError(f"{fn}: these {len(data)} bytes are not a torquedrag FMU state")
        head, sep, digest = data[:-1].rpartition(b"\n") if data.endswith(b"\n") else (b"", b"", b"")
        head += sep
        if not sep or hashlib.sha256(head).hexdigest().encode("ascii") != digest:
            raise FmiCallError(f"{fn}: the FMU state's checksum does not match its {len(data)} bytes (corrupted or "
                               "truncated); it was not restored")

        def no_constants(name):
            raise ValueError(f"{name} is not a finite number")
        try:
            meta = json.loads(head[len(self.MAGIC):].decode("utf-8"), parse_constant=no_constants)
        except ValueError as e:
            raise FmiCallError(f"{fn}: the FMU state is not readable ({e})") from None
        if not isinstance(meta, dict) or not {"version", "guid", "machine", "last_successful_time",
                                              "slave"} <= set(meta):
            raise FmiCallError(f"{fn}: the FMU state lacks its version, GUID or values")
        if meta["version"] != self.STATE_VERSION:
            raise FmiCallError(f"{fn}: FMU state version {meta['version']!r}; this FMU reads version "
                               f"{self.STATE_VERSION} (the state was saved by another build)")
        if meta["guid"] != self.guid:
            raise FmiCallError(f"{fn}: the FMU state belongs to the FMU with GUID {meta['guid']!r}, not this one "
                               f"({self.guid}); restore it into an instance of that FMU")
        entry = (meta["slave"], meta["machine"], meta["last_successful_time"])
        self._check_entry(fn, entry)
        return entry

    def deserialize(self, buf_addr, size, handle_addr):
        def run():
            entry = self._parse(ctypes.string_at(buf_addr, size))
            handle = ctypes.c_void_p.from_address(handle_addr)
            if handle.value and handle.value in self._states:
                self._states[handle.value] = entry
                self._serialized.pop(handle.value, None)
            else:
                handle.value = self._store(entry)
        return self.call("fmi2DeSerializeFMUstate", self._ANY, run)

    # ------------------------------------------------------------------ status and unsupported calls
    def get_status(self, kind, which, value_addr):
        def run():
            if kind == REAL and which == 2:  # fmi2LastSuccessfulTime
                ctypes.c_double.from_address(value_addr).value = self.last_successful_time
                return
            if kind == BOOLEAN and which == 3:  # fmi2Terminated: after a discarded step the slave asks to end
                ctypes.c_int.from_address(value_addr).value = 1 if self.state == STEP_FAILED else 0
                return
            raise FmiCallError(f"fmi2Get{_KIND_NAME.get(kind, '')}Status(kind {which}) is not supported: this FMU "
                               "has no asynchronous doStep (fmi2Pending is never returned)")
        return self.call("fmi2GetStatus", self._ANY + (ERROR_STATE,), run)

    def unsupported(self, fn_name):
        self.log(ERROR, f"{self.name}: {fn_name} is not supported by this FMU (see modelDescription.xml's "
                        "capability flags)")
        return ERROR


def instantiate(uri, guid, name, fmu_type, visible, logging_on, log_fn, comp, initialised_here):
    """fmi2Instantiate: an Instance, or None after logging why (the C side then returns NULL)."""
    try:
        return Instance(uri, guid, name, fmu_type, visible, logging_on, log_fn, comp, initialised_here)
    except FmiCallError as e:
        msg = f"{name}: {e}"
    except Exception as e:
        msg = f"{name}: fmi2Instantiate failed: {type(e).__name__}: {e}{_hint(e)}\n{traceback.format_exc()}"
    _LOG_FN(log_fn)(comp, ERROR, b"logStatusError", _escape(msg))
    return None
