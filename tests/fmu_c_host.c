/* A bare FMI 2.0 co-simulation host in C, as tools like Dymola or OSP load FMUs (used by tests/test_fmu_native.py
 * and tests/test_fmu.py; see docs/fmu.md, "Using the FMU in your tool").
 *
 *   fmu_c_host SO RESOURCE_URI GUID STEPS DT VR_A A VR_RPM RPM VR_OUT1 VR_OUT2 VR_OUT3 [VR_FIXED]
 *
 * dlopens an unzipped FMU's binary (no Python set-up of any kind), instantiates with loggingOn = false
 * (true if the environment variable FMU_C_HOST_LOGGING is set),
 * sets two Real inputs, initializes, does STEPS steps of DT s and prints "t y1 y2 y3" after
 * initialization and after every step.  Every log message goes to stderr as
 * "LOG <instance> <status> <category> <message>"; a NULL category is printed as "NULL-CATEGORY".
 * With VR_FIXED (a fixed parameter), it also tries to set that parameter after initialization and
 * to read a value reference that does not exist, and prints "PROBE <what> <status>".
 * With FMU_C_HOST_THREAD set, fmi2Instantiate (which starts Python) runs in a thread that has ended
 * before any other call is made from the main thread.
 * Returns normally (no _exit): the FMU must not crash the host at exit.
 */
#include <dlfcn.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

static void logger(fmi2ComponentEnvironment env, fmi2String inst, fmi2Status st, fmi2String cat, fmi2String msg, ...)
{
    (void)env;
    /* the message is a printf format (FMI 2.0, 2.1.5); a host that formats it must not crash on paths with '%' */
    char text[8192];
    va_list ap;
    va_start(ap, msg);
    vsnprintf(text, sizeof text, msg, ap);
    va_end(ap);
    fprintf(stderr, "LOG %s %d %s %s\n", inst ? inst : "NULL-INSTANCE", (int)st, cat ? cat : "NULL-CATEGORY", text);
}

#define LOAD(name)                                                   \
    name##TYPE *name = (name##TYPE *)dlsym(lib, #name);              \
    if (!name) {                                                     \
        fprintf(stderr, "missing symbol %s\n", #name);               \
        return 3;                                                    \
    }

struct inst_args {
    fmi2InstantiateTYPE *fn;
    char **argv;
    fmi2CallbackFunctions *cb;
    fmi2Component c;
};

static void *instantiate_in_thread(void *p)
{
    struct inst_args *a = p;
    a->c = a->fn("c_host", fmi2CoSimulation, a->argv[3], a->argv[2], a->cb, fmi2False,
                 getenv("FMU_C_HOST_LOGGING") ? fmi2True : fmi2False);
    return NULL;
}

int main(int argc, char **argv)
{
    if (argc != 13 && argc != 14) {
        fprintf(stderr, "usage: %s SO URI GUID STEPS DT VR_A A VR_RPM RPM VR1 VR2 VR3 [VR_FIXED]\n", argv[0]);
        return 2;
    }
    setvbuf(stdout, NULL, _IONBF, 0);
    setvbuf(stderr, NULL, _IONBF, 0);
    void *lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
        fprintf(stderr, "dlopen: %s\n", dlerror());
        return 3;
    }
    LOAD(fmi2Instantiate)
    LOAD(fmi2SetupExperiment)
    LOAD(fmi2EnterInitializationMode)
    LOAD(fmi2ExitInitializationMode)
    LOAD(fmi2SetReal)
    LOAD(fmi2GetReal)
    LOAD(fmi2DoStep)
    LOAD(fmi2Terminate)
    LOAD(fmi2FreeInstance)
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    struct inst_args ia = {fmi2Instantiate, argv, &cb, NULL};
    if (getenv("FMU_C_HOST_THREAD")) {
        pthread_t th;
        if (pthread_create(&th, NULL, instantiate_in_thread, &ia) != 0 || pthread_join(th, NULL) != 0) return 7;
    } else {
        instantiate_in_thread(&ia);
    }
    fmi2Component c = ia.c;
    if (!c) {
        fprintf(stderr, "fmi2Instantiate failed\n");
        return 4;
    }
    int steps = atoi(argv[4]), rc = 0;
    double dt = atof(argv[5]), t = 0.0;
    const fmi2ValueReference in[2] = {(fmi2ValueReference)atoi(argv[6]), (fmi2ValueReference)atoi(argv[8])};
    const fmi2ValueReference out[3] = {(fmi2ValueReference)atoi(argv[10]), (fmi2ValueReference)atoi(argv[11]),
                                       (fmi2ValueReference)atoi(argv[12])};
    fmi2Real u[2] = {atof(argv[7]), atof(argv[9])}, y[3];
    fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0);
    fmi2SetReal(c, in, 2, u);
    fmi2EnterInitializationMode(c);
    if (fmi2ExitInitializationMode(c) != fmi2OK) {
        rc = 5;
    } else {
        fmi2GetReal(c, out, 3, y);
        printf("%.17g %.17g %.17g %.17g\n", t, y[0], y[1], y[2]);
        if (argc == 14) {
            const fmi2ValueReference fixed = (fmi2ValueReference)atoi(argv[13]), bad = 999999;
            fmi2Real v = 1.0;
            printf("PROBE set-fixed-after-init %d\n", (int)fmi2SetReal(c, &fixed, 1, &v));
            printf("PROBE get-bad-vr %d\n", (int)fmi2GetReal(c, &bad, 1, &v));
        }
        for (int i = 0; i < steps; i++) {
            if (fmi2DoStep(c, t, dt, fmi2True) != fmi2OK) {
                rc = 6;
                break;
            }
            t = (i + 1) * dt;
            fmi2GetReal(c, out, 3, y);
            printf("%.17g %.17g %.17g %.17g\n", t, y[0], y[1], y[2]);
        }
        fmi2Terminate(c);
    }
    fmi2FreeInstance(c);
    return rc;
}
