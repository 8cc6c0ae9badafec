/*
 * fmi2_host: a minimal FMI 2.0 co-simulation host in C, for tests/test_c_host.py.
 *
 * Loads one FMU binary, instantiates it, sets parameters in initialization
 * mode, holds constant inputs and steps N times with a fixed step h,
 * printing the chosen outputs after initialization and after every step.
 * Self-contained: the FMI 2.0 types are declared here from the standard
 * (fmi2TypesPlatform.h, fmi2FunctionTypes.h), no headers needed.
 *
 * Build:  gcc -std=c99 -O2 -Wall -o fmi2_host fmi2_host.c -ldl
 *
 * Usage:  fmi2_host [-l LIBPYTHON] [-P vr=value]... [-I vr=value]... [-O vr]...
 *                   FMU_LIBRARY RESOURCE_URI GUID N H
 *
 *   -l LIBPYTHON  dlopen this library RTLD_NOW | RTLD_GLOBAL before the FMU
 *                 (pythonfmu FMUs embed CPython but do not link libpython;
 *                 the environment variable FMI2_HOST_LIBPYTHON does the same)
 *   -P vr=value   a Real set in initialization mode (parameters)
 *   -I vr=value   a Real set after initialization and held (inputs)
 *   -O vr         a Real printed on each line, in the order given
 *
 * Output (stdout), one line after initialization (k = 0) and one per step:
 *   k t status out...          numbers as %.17g, status the fmi2DoStep status
 * Log messages of the FMU go to stderr, prefixed "[fmu]".
 * Exit status: 0 all calls returned fmi2OK, 1 a call did not, 2 usage,
 * 3 a library could not be loaded or a function was missing.
 */
#define _POSIX_C_SOURCE 200809L
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

/* --- FMI 2.0 types (fmi2TypesPlatform.h, fmi2FunctionTypes.h) -------------- */
typedef void *fmi2Component;
typedef void *fmi2ComponentEnvironment;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Boolean;
typedef const char *fmi2String;
#define fmi2True 1
#define fmi2False 0
typedef enum { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending } fmi2Status;
typedef enum { fmi2ModelExchange, fmi2CoSimulation } fmi2Type;

typedef void (*fmi2CallbackLogger)(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String,
                                   fmi2String, ...);
typedef void *(*fmi2CallbackAllocateMemory)(size_t, size_t);
typedef void (*fmi2CallbackFreeMemory)(void *);
typedef void (*fmi2StepFinished)(fmi2ComponentEnvironment, fmi2Status);
typedef struct {
    fmi2CallbackLogger logger;
    fmi2CallbackAllocateMemory allocateMemory;
    fmi2CallbackFreeMemory freeMemory;
    fmi2StepFinished stepFinished;
    fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;

typedef fmi2Component (*fmi2InstantiateTYPE)(fmi2String, fmi2Type, fmi2String, fmi2String,
                                             const fmi2CallbackFunctions *, fmi2Boolean, fmi2Boolean);
typedef void (*fmi2FreeInstanceTYPE)(fmi2Component);
typedef fmi2Status (*fmi2SetupExperimentTYPE)(fmi2Component, fmi2Boolean, fmi2Real, fmi2Real,
                                              fmi2Boolean, fmi2Real);
typedef fmi2Status (*fmi2EnterInitializationModeTYPE)(fmi2Component);
typedef fmi2Status (*fmi2ExitInitializationModeTYPE)(fmi2Component);
typedef fmi2Status (*fmi2TerminateTYPE)(fmi2Component);
typedef fmi2Status (*fmi2SetRealTYPE)(fmi2Component, const fmi2ValueReference[], size_t,
                                      const fmi2Real[]);
typedef fmi2Status (*fmi2GetRealTYPE)(fmi2Component, const fmi2ValueReference[], size_t, fmi2Real[]);
typedef fmi2Status (*fmi2DoStepTYPE)(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean);
typedef const char *(*fmi2GetVersionTYPE)(void);

/* --- host -------------------------------------------------------------------- */
#define MAXV 64

static const char *status_name(fmi2Status s)
{
    static const char *names[] = {"fmi2OK", "fmi2Warning", "fmi2Discard",
                                  "fmi2Error", "fmi2Fatal", "fmi2Pending"};
    return (s >= fmi2OK && s <= fmi2Pending) ? names[s] : "fmi2<unknown>";
}

static void logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status,
                   fmi2String category, fmi2String message, ...)
{
    va_list args;
    (void)env;
    fprintf(stderr, "[fmu] %s %s %s: ", instance ? instance : "?", status_name(status),
            category ? category : "");
    va_start(args, message);
    vfprintf(stderr, message ? message : "", args);
    va_end(args);
    fputc('\n', stderr);
    fflush(stderr);
}

static void *symbol(void *lib, const char *name)
{
    void *f = dlsym(lib, name);
    if (!f) {
        fprintf(stderr, "fmi2_host: missing %s: %s\n", name, dlerror());
        exit(3);
    }
    return f;
}

static int parse_pair(const char *arg, fmi2ValueReference *vr, fmi2Real *value)
{
    char *end;
    unsigned long v = strtoul(arg, &end, 10);
    if (end == arg || *end != '=')
        return 0;
    *vr = (fmi2ValueReference)v;
    *value = strtod(end + 1, &end);
    return *end == '\0';
}

static void usage(void)
{
    fprintf(stderr, "usage: fmi2_host [-l LIBPYTHON] [-P vr=value]... [-I vr=value]... [-O vr]... "
                    "FMU_LIBRARY RESOURCE_URI GUID N H\n");
    exit(2);
}

#define CHECK(call, what)                                                               \
    do {                                                                                \
        fmi2Status s_ = (call);                                                         \
        if (s_ != fmi2OK) {                                                             \
            fprintf(stderr, "fmi2_host: %s returned %s\n", what, status_name(s_));      \
            failed = 1;                                                                 \
            if (s_ >= fmi2Error)                                                        \
                goto done;                                                              \
        }                                                                               \
    } while (0)

int main(int argc, char **argv)
{
    const char *libpython = getenv("FMI2_HOST_LIBPYTHON");
    fmi2ValueReference pvr[MAXV], ivr[MAXV], ovr[MAXV];
    fmi2Real pval[MAXV], ival[MAXV], out[MAXV];
    size_t np = 0, ni = 0, no = 0;
    int opt, failed = 0;

    while ((opt = getopt(argc, argv, "l:P:I:O:")) != -1) {
        switch (opt) {
        case 'l': libpython = optarg; break;
        case 'P':
            if (np == MAXV || !parse_pair(optarg, &pvr[np], &pval[np])) usage();
            np++;
            break;
        case 'I':
            if (ni == MAXV || !parse_pair(optarg, &ivr[ni], &ival[ni])) usage();
            ni++;
            break;
        case 'O':
            if (no == MAXV) usage();
            ovr[no++] = (fmi2ValueReference)strtoul(optarg, NULL, 10);
            break;
        default: usage();
        }
    }
    if (argc - optind != 5)
        usage();
    const char *library = argv[optind], *resources = argv[optind + 1], *guid = argv[optind + 2];
    long n = strtol(argv[optind + 3], NULL, 10);
    double h = strtod(argv[optind + 4], NULL);

    /* pythonfmu's binary calls Py_Initialize etc. but has no DT_NEEDED on libpython, and
       CPython's extension modules (math, ...) expect the interpreter's symbols in the global
       scope: load libpython first, globally. */
    if (libpython && *libpython) {
        if (!dlopen(libpython, RTLD_NOW | RTLD_GLOBAL)) {
            fprintf(stderr, "fmi2_host: cannot load %s: %s\n", libpython, dlerror());
            return 3;
        }
    }
    void *lib = dlopen(library, RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
        fprintf(stderr, "fmi2_host: cannot load %s: %s\n", library, dlerror());
        return 3;
    }
    fmi2GetVersionTYPE getVersion = (fmi2GetVersionTYPE)symbol(lib, "fmi2GetVersion");
    fmi2InstantiateTYPE instantiate = (fmi2InstantiateTYPE)symbol(lib, "fmi2Instantiate");
    fmi2FreeInstanceTYPE freeInstance = (fmi2FreeInstanceTYPE)symbol(lib, "fmi2FreeInstance");
    fmi2SetupExperimentTYPE setupExperiment = (fmi2SetupExperimentTYPE)symbol(lib, "fmi2SetupExperiment");
    fmi2EnterInitializationModeTYPE enterInit =
        (fmi2EnterInitializationModeTYPE)symbol(lib, "fmi2EnterInitializationMode");
    fmi2ExitInitializationModeTYPE exitInit =
        (fmi2ExitInitializationModeTYPE)symbol(lib, "fmi2ExitInitializationMode");
    fmi2TerminateTYPE terminate = (fmi2TerminateTYPE)symbol(lib, "fmi2Terminate");
    fmi2SetRealTYPE setReal = (fmi2SetRealTYPE)symbol(lib, "fmi2SetReal");
    fmi2GetRealTYPE getReal = (fmi2GetRealTYPE)symbol(lib, "fmi2GetReal");
    fmi2DoStepTYPE doStep = (fmi2DoStepTYPE)symbol(lib, "fmi2DoStep");
    fprintf(stderr, "fmi2_host: %s, FMI %s\n", library, getVersion());

    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    fmi2Component c = instantiate("c_host", fmi2CoSimulation, guid, resources, &callbacks,
                                  fmi2False, fmi2True);
    if (!c) {
        fprintf(stderr, "fmi2_host: fmi2Instantiate failed\n");
        return 1;
    }
    int terminated = 0;
    CHECK(setupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0), "fmi2SetupExperiment");
    CHECK(enterInit(c), "fmi2EnterInitializationMode");
    if (np) CHECK(setReal(c, pvr, np, pval), "fmi2SetReal (parameters)");
    CHECK(exitInit(c), "fmi2ExitInitializationMode");
    if (ni) CHECK(setReal(c, ivr, ni, ival), "fmi2SetReal (inputs)");

    for (long k = 0; k <= n; k++) {
        fmi2Status s = fmi2OK;
        double t = k * h;                 /* communication points k h: no accumulated rounding */
        if (k > 0) {
            s = doStep(c, (k - 1) * h, h, fmi2True);
            if (s != fmi2OK) {
                fprintf(stderr, "fmi2_host: fmi2DoStep %ld returned %s\n", k, status_name(s));
                failed = 1;
                if (s >= fmi2Discard) {
                    printf("%ld %.17g %d\n", k, t, (int)s);
                    break;
                }
            }
        }
        if (no) CHECK(getReal(c, ovr, no, out), "fmi2GetReal");
        printf("%ld %.17g %d", k, t, (int)s);
        for (size_t i = 0; i < no; i++)
            printf(" %.17g", out[i]);
        putchar('\n');
    }
    CHECK(terminate(c), "fmi2Terminate");
    terminated = 1;
done:
    if (!terminated && failed)
        fprintf(stderr, "fmi2_host: stopped early\n");
    freeInstance(c);
    fflush(stdout);
    /* The library is not dlclose'd: unloading a binary that embeds a running CPython is unsafe. */
    return failed ? 1 : 0;
}
