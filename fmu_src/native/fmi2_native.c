/* torquedrag's native FMI 2.0 co-simulation binary (binaries/linux64/<model>.so), built by build_fmu.py.
 *
 * The FMU's logic is Python (a pythonfmu Fmi2Slave adapter).  This library lets any FMI host load it,
 * with or without Python of its own:
 *   - it links no libpython: the Python C-API functions below are resolved with dlsym, either from
 *     the host process (a Python host such as fmpy: the interpreter exists already and is used) or from
 *     a libpython it dlopens itself (RTLD_GLOBAL, so numpy's extension modules find the symbols too):
 *     $TORQUEDRAG_FMU_LIBPYTHON, else "libpython" of resources/python.json (recorded at build time),
 *     else that file's "soname" on the default library path;
 *   - it initialises the interpreter only if nobody did (Py_InitializeEx(0): no signal handlers), with
 *     PYTHONHOME = $TORQUEDRAG_FMU_PYTHONHOME, else the user's $PYTHONHOME, else "home" of python.json
 *     (only with the recorded libpython, and if that folder exists), else Python's own default,
 *     in UTF-8 mode (PEP 540) unless $PYTHONUTF8 says otherwise, and never finalises it (finalising after scipy was imported crashed hosts at exit);
 *   - every fmi2* call takes the GIL (PyGILState_Ensure: any host thread) and forwards plain values and
 *     the addresses of the host's arrays to resources/fmi2_bridge.py, which holds the state machine,
 *     the URI decoding, the GUID check and the logging rules.
 * Written from the FMI 2.0 standard's function list (fmi2Functions.h).
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <wchar.h>

#include "fmi2Functions.h"

/* ------------------------------------------------------------------ the Python C-API, resolved at run time */
typedef struct _object PyObject;
typedef int PyGILState_STATE;
typedef void PyThreadState;
#define PY_FILE_INPUT 257

static struct {
    int (*IsInitialized)(void);
    void (*InitializeEx)(int);
    PyThreadState *(*EvalSaveThread)(void);
    PyGILState_STATE (*GILEnsure)(void);
    void (*GILRelease)(PyGILState_STATE);
    PyObject *(*RunString)(const char *, int, PyObject *, PyObject *);
    PyObject *(*DictNew)(void);
    PyObject *(*DictGetItemString)(PyObject *, const char *);
    PyObject *(*CallFunction)(PyObject *, const char *, ...);
    PyObject *(*CallMethod)(PyObject *, const char *, const char *, ...);
    void (*DecRef)(PyObject *);
    long (*LongAsLong)(PyObject *);
    void (*ErrPrint)(void);
    void (*SetPythonHome)(const wchar_t *); /* optional (deprecated in 3.11) */
    wchar_t *(*DecodeLocale)(const char *, size_t *);
    PyObject *None;
} py;

static pthread_mutex_t init_lock = PTHREAD_MUTEX_INITIALIZER;
static int py_ready = 0;          /* 1: symbols resolved and interpreter running */
static int initialised_here = 0;  /* 1: this library called Py_InitializeEx */
static PyObject *bootstrap = NULL; /* Python function: (uri, fallback resources) -> bridge module */
static char so_resources[4096];   /* <unzipdir>/resources, from this library's own path */

typedef struct {
    unsigned magic;
    PyObject *inst;
    fmi2CallbackLogger logger;
    fmi2ComponentEnvironment env;
    char *name;
} Comp;
#define MAGIC 0x7d9f4d11u

/* The host's logger takes a printf format: write a literal '%' as "%%" (FMI 2.0, section 2.1.5). */
static void host_log(fmi2CallbackLogger logger, fmi2ComponentEnvironment env, const char *name, fmi2Status st,
                     const char *msg)
{
    if (!logger) return;
    size_t n = strlen(msg), k = 0;
    char *esc = malloc(2 * n + 1);
    if (!esc) return;
    for (size_t i = 0; i < n; i++) {
        esc[k++] = msg[i];
        if (msg[i] == '%') esc[k++] = '%';
    }
    esc[k] = 0;
    logger(env, name ? name : "", st, st >= fmi2Error ? "logStatusError" : "logAll", esc);
    free(esc);
}

/* Called by the bridge (ctypes): the message is escaped already. */
static void bridge_log(void *c, int status, const char *category, const char *msg)
{
    Comp *comp = (Comp *)c;
    if (comp && comp->logger)
        comp->logger(comp->env, comp->name, (fmi2Status)status, category ? category : "logAll", msg ? msg : "");
}

/* The string value of "key" in a flat JSON object (python.json); 0 if absent.  Handles the JSON escapes. */
static int json_string(const char *text, const char *key, char *out, size_t size)
{
    char pat[64];
    snprintf(pat, sizeof pat, "\"%s\"", key);
    const char *p = strstr(text, pat);
    if (!p) return 0;
    p += strlen(pat);
    while (*p == ' ' || *p == '\t' || *p == '\n' || *p == '\r' || *p == ':') p++;
    if (*p++ != '"') return 0;
    size_t k = 0;
    while (*p && *p != '"' && k + 4 < size) {
        if (*p != '\\') { out[k++] = *p++; continue; }
        p++;
        switch (*p) {
        case 'n': out[k++] = '\n'; break;
        case 't': out[k++] = '\t'; break;
        case 'u': {
            unsigned cp = 0;
            if (sscanf(p + 1, "%4x", &cp) != 1) return 0;
            p += 4;
            if (cp < 0x80) out[k++] = (char)cp;
            else if (cp < 0x800) { out[k++] = (char)(0xC0 | (cp >> 6)); out[k++] = (char)(0x80 | (cp & 0x3F)); }
            else { out[k++] = (char)(0xE0 | (cp >> 12)); out[k++] = (char)(0x80 | ((cp >> 6) & 0x3F));
                   out[k++] = (char)(0x80 | (cp & 0x3F)); }
            break;
        }
        default: out[k++] = *p; /* \" \\ \/ */
        }
        p++;
    }
    out[k] = 0;
    return *p == '"';
}

static int is_dir(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0 && S_ISDIR(st.st_mode);
}

static int resolve(void *lib)
{
#define SYM(field, name) if (!(*(void **)&py.field = dlsym(lib, name))) return 0;
    SYM(IsInitialized, "Py_IsInitialized")
    SYM(InitializeEx, "Py_InitializeEx")
    SYM(EvalSaveThread, "PyEval_SaveThread")
    SYM(GILEnsure, "PyGILState_Ensure")
    SYM(GILRelease, "PyGILState_Release")
    SYM(RunString, "PyRun_String")
    SYM(DictNew, "PyDict_New")
    SYM(DictGetItemString, "PyDict_GetItemString")
    SYM(CallFunction, "PyObject_CallFunction")
    SYM(CallMethod, "PyObject_CallMethod")
    SYM(DecRef, "Py_DecRef")
    SYM(LongAsLong, "PyLong_AsLong")
    SYM(ErrPrint, "PyErr_Print")
    SYM(DecodeLocale, "Py_DecodeLocale")
    SYM(None, "_Py_NoneStruct")
#undef SYM
    *(void **)&py.SetPythonHome = dlsym(lib, "Py_SetPythonHome");
    return 1;
}

/* Pre-initialise Python in UTF-8 mode (file names with non-ASCII letters in the C locale of an empty
 * environment) without coercing the host's locale; $PYTHONUTF8 keeps its meaning.  PyPreConfig's layout
 * (ints: _config_init, parse_argv, isolated, use_environment, configure_locale, coerce_c_locale,
 * coerce_c_locale_warn, utf8_mode, dev_mode, allocator on POSIX) is the same in Python 3.8-3.14. */
typedef struct { int type; const char *func; const char *err_msg; int exitcode; } PyStatusLike;
static void utf8_mode(void)
{
    void (*init)(int *) = NULL;
    PyStatusLike (*pre)(const int *) = NULL;
    const char *(*version)(void) = NULL;
    *(void **)&init = dlsym(RTLD_DEFAULT, "PyPreConfig_InitPythonConfig");
    *(void **)&pre = dlsym(RTLD_DEFAULT, "Py_PreInitialize");
    *(void **)&version = dlsym(RTLD_DEFAULT, "Py_GetVersion");
    int major = 0, minor = 0;
    if (!init || !pre || !version || sscanf(version(), "%d.%d", &major, &minor) != 2 || major != 3 || minor < 8 ||
        minor > 14)
        return;
    int cfg[32] = {0};
    init(cfg);
    cfg[5] = 0;                                  /* coerce_c_locale: leave the host's LC_CTYPE alone */
    cfg[6] = 0;                                  /* coerce_c_locale_warn */
    cfg[7] = getenv("PYTHONUTF8") ? -1 : 1;      /* utf8_mode */
    pre(cfg);
}

static const char BOOTSTRAP[] =
    "def load(uri, fallback):\n"
    "    import hashlib, importlib.util, os, sys, urllib.parse\n"
    "    res = fallback\n"
    "    if uri and uri.lower().startswith('file:'):\n"
    "        p = urllib.parse.unquote(urllib.parse.urlsplit(uri).path, errors='surrogateescape')\n"
    "        if os.path.isfile(os.path.join(p, 'fmi2_bridge.py')):\n"
    "            res = p\n"
    "    path = os.path.join(res, 'fmi2_bridge.py')\n"
    "    with open(path, 'rb') as f:\n"
    "        name = '_torquedrag_fmi2_bridge_' + hashlib.sha256(f.read()).hexdigest()[:16]\n"
    "    m = sys.modules.get(name)\n"
    "    if m is None:\n"
    "        spec = importlib.util.spec_from_file_location(name, path)\n"
    "        m = importlib.util.module_from_spec(spec)\n"
    "        sys.modules[name] = m\n"
    "        try:\n"
    "            spec.loader.exec_module(m)\n"
    "        except BaseException:\n"
    "            del sys.modules[name]\n"
    "            raise\n"
    "    return m\n";

/* Find or start Python; on failure writes the reason to err and returns 0.  Call with init_lock held. */
static int start_python(char *err, size_t size)
{
    if (py_ready) return 1;
    Dl_info info;
    if (!dladdr((void *)&start_python, &info) || !info.dli_fname) {
        snprintf(err, size, "cannot find this library's own path (dladdr)");
        return 0;
    }
    /* <unzipdir>/binaries/linux64/X.so -> <unzipdir>/resources */
    snprintf(so_resources, sizeof so_resources, "%s", info.dli_fname);
    for (int up = 0; up < 3; up++) {
        char *slash = strrchr(so_resources, '/');
        if (slash) *slash = 0;
    }
    strncat(so_resources, "/resources", sizeof so_resources - strlen(so_resources) - 1);

    void *host = dlopen(NULL, RTLD_NOW);
    if (host && dlsym(host, "Py_IsInitialized") && resolve(host) && py.IsInitialized()) {
        py_ready = 1; /* a Python host: use its interpreter */
    } else {
        char json[16384] = "", lib[4096] = "", soname[512] = "", home[4096] = "", tried[8192] = "";
        char path[4200];
        snprintf(path, sizeof path, "%s/python.json", so_resources);
        FILE *f = fopen(path, "rb");
        if (f) {
            size_t n = fread(json, 1, sizeof json - 1, f);
            json[n] = 0;
            fclose(f);
        }
        const char *env = getenv("TORQUEDRAG_FMU_LIBPYTHON");
        const char *candidates[3] = {NULL, NULL, NULL};
        if (env && *env) candidates[0] = env;
        if (json_string(json, "libpython", lib, sizeof lib)) candidates[1] = lib;
        if (json_string(json, "soname", soname, sizeof soname)) candidates[2] = soname;
        void *h = NULL, *recorded = NULL;
        for (int i = 0; i < 3 && !h; i++) {
            if (!candidates[i]) continue;
            h = dlopen(candidates[i], RTLD_NOW | RTLD_GLOBAL);
            if (h && i == 1) recorded = h;
            size_t used = strlen(tried);
            if (!h) snprintf(tried + used, sizeof tried - used, "%s  %s (%s: %s)", used ? ";" : "", candidates[i],
                             i == 0 ? "$TORQUEDRAG_FMU_LIBPYTHON" : i == 1 ? "python.json libpython" : "python.json soname",
                             dlerror());
        }
        if (!h) {
            snprintf(err, size,
                     "no usable libpython: tried%s%s. %s. Set TORQUEDRAG_FMU_LIBPYTHON to the libpython3.X.so of a "
                     "Python that has numpy and scipy (see docs/fmu.md, 'Using the FMU in your tool')",
                     tried[0] ? tried : " nothing", f ? "" : " (no python.json)",
                     f ? "resources/python.json was read" : path);
            return 0;
        }
        if (!resolve(h)) {
            snprintf(err, size, "the libpython that was loaded lacks the Python C-API functions this FMU needs "
                                "(Python 3.8 or newer)");
            return 0;
        }
        if (!py.IsInitialized()) {
            const char *henv = getenv("TORQUEDRAG_FMU_PYTHONHOME");
            const char *user = getenv("PYTHONHOME");
            /* the recorded home belongs to the recorded libpython: only with that one, and only if it exists */
            const char *use = (henv && *henv) ? henv : (user && *user) ? NULL
                              : (h == recorded && json_string(json, "home", home, sizeof home) && is_dir(home)) ? home
                              : NULL;
            if (use) {
                wchar_t *w = py.DecodeLocale(use, NULL);
                if (py.SetPythonHome && w) py.SetPythonHome(w); /* w must live as long as Python: never freed */
                else setenv("PYTHONHOME", use, 1);
            }
            utf8_mode();
            py.InitializeEx(0);
            initialised_here = 1;
            py.EvalSaveThread(); /* release the GIL: every call takes it with PyGILState_Ensure */
        }
        py_ready = 1;
    }
    PyGILState_STATE g = py.GILEnsure();
    PyObject *globals = py.DictNew();
    PyObject *r = globals ? py.RunString(BOOTSTRAP, PY_FILE_INPUT, globals, globals) : NULL;
    if (r) {
        bootstrap = py.DictGetItemString(globals, "load"); /* borrowed; globals is kept alive */
        py.DecRef(r);
    } else {
        py.ErrPrint();
    }
    py.GILRelease(g);
    if (!bootstrap) {
        py_ready = 0;
        snprintf(err, size, "the Python bootstrap of the FMU failed (see stderr)");
        return 0;
    }
    return 1;
}

/* ------------------------------------------------------------------ FMI functions */
const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn)
{
    fmi2CallbackLogger logger = functions ? functions->logger : NULL;
    fmi2ComponentEnvironment env = functions ? functions->componentEnvironment : NULL;
    char err[16384];
    pthread_mutex_lock(&init_lock);
    int ok = start_python(err, sizeof err);
    pthread_mutex_unlock(&init_lock);
    if (!ok) {
        char msg[16600];
        snprintf(msg, sizeof msg, "%s: fmi2Instantiate: %s", instanceName ? instanceName : "", err);
        host_log(logger, env, instanceName, fmi2Error, msg);
        return NULL;
    }
    Comp *c = calloc(1, sizeof *c);
    if (!c) return NULL;
    c->magic = MAGIC;
    c->logger = logger;
    c->env = env;
    c->name = strdup(instanceName ? instanceName : "");
    PyGILState_STATE g = py.GILEnsure();
    PyObject *bridge = py.CallFunction(bootstrap, "zs", fmuResourceLocation, so_resources);
    if (bridge) {
        c->inst = py.CallMethod(bridge, "instantiate", "zzziiiKKi", fmuResourceLocation, fmuGUID, c->name,
                                (int)fmuType, (int)visible, (int)loggingOn, (unsigned long long)(uintptr_t)&bridge_log,
                                (unsigned long long)(uintptr_t)c, initialised_here);
        py.DecRef(bridge);
    }
    if (!c->inst) {
        py.ErrPrint();
        host_log(logger, env, c->name, fmi2Error, "fmi2Instantiate: the FMU's Python bridge failed (traceback on stderr)");
    } else if (c->inst == py.None) {
        py.DecRef(c->inst); /* the bridge logged why */
        c->inst = NULL;
    }
    py.GILRelease(g);
    if (!c->inst) {
        free(c->name);
        free(c);
        return NULL;
    }
    return c;
}

/* Call method `name` of the instance with the Py_BuildValue format; the int it returns is the status. */
static fmi2Status call(fmi2Component c, const char *name, const char *fmt, ...)
{
    Comp *comp = (Comp *)c;
    if (!comp || comp->magic != MAGIC || !comp->inst) return fmi2Error;
    /* PyObject_CallMethod has no va_list form: at most six arguments, passed as 64-bit slots */
    va_list ap;
    va_start(ap, fmt);
    unsigned long long a[6] = {0};
    double d[6] = {0};
    int nd = 0, na = 0;
    for (const char *p = fmt; *p && na + nd < 6; p++) {
        if (*p == 'd') d[nd++] = va_arg(ap, double);
        else if (*p == 'i') a[na++] = (unsigned long long)va_arg(ap, int);
        else a[na++] = va_arg(ap, unsigned long long);
    }
    va_end(ap);
    PyGILState_STATE g = py.GILEnsure();
    PyObject *r;
    /* the few shapes used below */
    if (!strcmp(fmt, "")) r = py.CallMethod(comp->inst, name, NULL);
    else if (!strcmp(fmt, "i")) r = py.CallMethod(comp->inst, name, "(i)", (int)a[0]);
    else if (!strcmp(fmt, "K")) r = py.CallMethod(comp->inst, name, "(K)", a[0]);
    else if (!strcmp(fmt, "KK")) r = py.CallMethod(comp->inst, name, "(KK)", a[0], a[1]);
    else if (!strcmp(fmt, "KKK")) r = py.CallMethod(comp->inst, name, "(KKK)", a[0], a[1], a[2]);
    else if (!strcmp(fmt, "iKK")) r = py.CallMethod(comp->inst, name, "(iKK)", (int)a[0], a[1], a[2]);
    else if (!strcmp(fmt, "iKKK")) r = py.CallMethod(comp->inst, name, "(iKKK)", (int)a[0], a[1], a[2], a[3]);
    else if (!strcmp(fmt, "ddi")) r = py.CallMethod(comp->inst, name, "(ddi)", d[0], d[1], (int)a[0]);
    else if (!strcmp(fmt, "iddid")) r = py.CallMethod(comp->inst, name, "(ididd)", (int)a[0], d[0], d[1], (int)a[1], d[2]);
    else r = NULL;
    fmi2Status st = fmi2Error;
    if (r) {
        st = (fmi2Status)py.LongAsLong(r);
        py.DecRef(r);
    } else {
        py.ErrPrint();
    }
    py.GILRelease(g);
    return st;
}

void fmi2FreeInstance(fmi2Component c)
{
    Comp *comp = (Comp *)c;
    if (!comp || comp->magic != MAGIC) return;
    call(c, "free", "");
    PyGILState_STATE g = py.GILEnsure();
    py.DecRef(comp->inst);
    py.GILRelease(g);
    comp->magic = 0;
    free(comp->name);
    free(comp);
}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories, const fmi2String categories[])
{
    return call(c, "set_debug_logging", "iKK", (int)loggingOn, (unsigned long long)nCategories,
                (unsigned long long)(uintptr_t)categories);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    /* packed as (int, double, double, int, double): see call() */
    Comp *comp = (Comp *)c;
    if (!comp || comp->magic != MAGIC || !comp->inst) return fmi2Error;
    PyGILState_STATE g = py.GILEnsure();
    PyObject *r = py.CallMethod(comp->inst, "setup_experiment", "(iddid)", (int)toleranceDefined, tolerance, startTime,
                                (int)stopTimeDefined, stopTime);
    fmi2Status st = fmi2Error;
    if (r) { st = (fmi2Status)py.LongAsLong(r); py.DecRef(r); } else py.ErrPrint();
    py.GILRelease(g);
    return st;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) { return call(c, "enter_initialization_mode", ""); }
fmi2Status fmi2ExitInitializationMode(fmi2Component c) { return call(c, "exit_initialization_mode", ""); }
fmi2Status fmi2Terminate(fmi2Component c) { return call(c, "terminate", ""); }
fmi2Status fmi2Reset(fmi2Component c) { return call(c, "reset", ""); }

#define ADDR(p) ((unsigned long long)(uintptr_t)(p))
#define GETSET(Type, kind)                                                                                      \
    fmi2Status fmi2Get##Type(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2##Type value[])    \
    {                                                                                                           \
        return call(c, "get", "iKKK", kind, ADDR(vr), (unsigned long long)nvr, ADDR(value));                    \
    }                                                                                                           \
    fmi2Status fmi2Set##Type(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2##Type value[]) \
    {                                                                                                           \
        return call(c, "set", "iKKK", kind, ADDR(vr), (unsigned long long)nvr, ADDR(value));                    \
    }
GETSET(Real, 0)
GETSET(Integer, 1)
GETSET(Boolean, 2)
GETSET(String, 3)

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s) { return call(c, "get_fmu_state", "K", ADDR(s)); }
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) { return call(c, "set_fmu_state", "K", ADDR(s)); }
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s) { return call(c, "free_fmu_state", "K", ADDR(s)); }
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *size)
{
    return call(c, "serialized_size", "KK", ADDR(s), ADDR(size));
}
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte bytes[], size_t size)
{
    return call(c, "serialize", "KKK", ADDR(s), ADDR(bytes), (unsigned long long)size);
}
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte bytes[], size_t size, fmi2FMUstate *s)
{
    return call(c, "deserialize", "KKK", ADDR(bytes), (unsigned long long)size, ADDR(s));
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    return call(c, "do_step", "ddi", t, h, (int)noSetFMUStatePriorToCurrentPoint);
}

static fmi2Status unsupported(fmi2Component c, const char *name)
{
    Comp *comp = (Comp *)c;
    if (!comp || comp->magic != MAGIC || !comp->inst) return fmi2Error;
    PyGILState_STATE g = py.GILEnsure();
    PyObject *r = py.CallMethod(comp->inst, "unsupported", "(s)", name);
    if (r) py.DecRef(r); else py.ErrPrint();
    py.GILRelease(g);
    return fmi2Error;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                        const fmi2ValueReference z[], size_t nz, const fmi2Real du[], fmi2Real dz[])
{
    (void)u; (void)nu; (void)z; (void)nz; (void)du; (void)dz;
    return unsupported(c, "fmi2GetDirectionalDerivative");
}
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[])
{
    (void)vr; (void)nvr; (void)order; (void)value;
    return unsupported(c, "fmi2SetRealInputDerivatives");
}
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[])
{
    (void)vr; (void)nvr; (void)order; (void)value;
    return unsupported(c, "fmi2GetRealOutputDerivatives");
}
fmi2Status fmi2CancelStep(fmi2Component c) { return unsupported(c, "fmi2CancelStep (no asynchronous doStep)"); }

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{
    return call(c, "get_status", "iKK", 1 + 3, (unsigned long long)s, ADDR(value)); /* kind 4: none supported */
}
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    return call(c, "get_status", "iKK", 0, (unsigned long long)s, ADDR(value));
}
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{
    return call(c, "get_status", "iKK", 1, (unsigned long long)s, ADDR(value));
}
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    return call(c, "get_status", "iKK", 2, (unsigned long long)s, ADDR(value));
}
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{
    return call(c, "get_status", "iKK", 3, (unsigned long long)s, ADDR(value));
}
