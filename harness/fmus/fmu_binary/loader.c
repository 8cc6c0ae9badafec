/*
 * The binary of every FMU of this project: a loader that needs no Python in the host.
 *
 * pythonfmu's libraries run the model in an embedded CPython but do not link
 * libpython, so a host that is not itself a Python program cannot dlopen them.
 * This library is what a host loads as binaries/<platform>/<modelIdentifier>.so.
 * It answers fmi2GetVersion / fmi2GetTypesPlatform (fmi3GetVersion) itself; at
 * the first instantiate call, where the host's logger can hear of a failure, it
 *
 *   1. leaves everything alone when a CPython interpreter already runs in the
 *      process (a Python host: FMPy, libcosimpy, ecospy);
 *   2. otherwise uses a libpython the host already loaded, or loads one with
 *      global visibility (its extension modules resolve against it) from, in
 *      order, $ARMCOSIM_LIBPYTHON, the build Python's own library, the dynamic
 *      loader's search for that soname; and starts the interpreter with the
 *      build Python's home unless PYTHONHOME is set, through the interpreter's
 *      own configuration (nothing is written into the host's environment), and
 *      without installing signal handlers (the host keeps SIGINT);
 *   3. loads the model's wrapper library beside this one
 *      (<modelIdentifier>_pythonfmu.so: the FMI functions over pythonfmu's
 *      slave classes) and forwards every FMI function to it.
 *
 * The interpreter and the wrapper live as long as the process: neither is
 * finalized nor unloaded (FMU instances of any copy of this library may still
 * hold Python objects). This library keeps no other state, so a host may
 * dlclose and dlopen it freely. docs/fmus.md, "Runtime requirements".
 *
 * harness/fmus/fmu_binary/build.py compiles this file with the generated
 * forwarders appended (one per FMI function of the version) and the build
 * Python's facts as macros: ARMCOSIM_FMI (2 or 3), ARMCOSIM_LIBPYTHON_PATH,
 * ARMCOSIM_LIBPYTHON_SONAME, ARMCOSIM_PYTHON_HOME, ARMCOSIM_PYTHON_VERSION.
 */
#include <Python.h>   /* first, as it asks; types only: every Python function is looked up at run time */
#include <dlfcn.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#if ARMCOSIM_FMI == 2
#include "fmi2Functions.h"
#else
#include "fmi3Functions.h"
#endif

#define ENV_LIBPYTHON "ARMCOSIM_LIBPYTHON"
#define WRAPPER_SUFFIX "_pythonfmu.so"

static pthread_mutex_t lock = PTHREAD_MUTEX_INITIALIZER;
static void *wrapper;                      /* the wrapper's handle, once loaded */

/* Appends to a message buffer, never past its end. */
static void say(char *msg, size_t size, const char *fmt, const char *a, const char *b)
{
    size_t used = strlen(msg);
    if (used + 1 < size) snprintf(msg + used, size - used, fmt, a ? a : "", b ? b : "");
}

/* The libpython to use: one already in the process (RTLD_DEFAULT, which is NULL on glibc),
 * else the first that loads. 0, or -1 with what was tried in msg. */
static int find_libpython(void **handle, char *msg, size_t size)
{
    *handle = RTLD_DEFAULT;
    if (dlsym(RTLD_DEFAULT, "Py_IsInitialized")) return 0;
    const char *tried[3] = {getenv(ENV_LIBPYTHON), ARMCOSIM_LIBPYTHON_PATH, ARMCOSIM_LIBPYTHON_SONAME};
    for (int i = 0; i < 3; i++) {
        if (!tried[i] || !tried[i][0]) continue;
        void *h = dlopen(tried[i], RTLD_NOW | RTLD_GLOBAL);
        if (h) {
            *handle = h;
            return 0;
        }
        say(msg, size, "tried %s (%s); ", tried[i], dlerror());
    }
    return -1;
}

typedef int is_initialized_fn(void);
typedef const char *get_version_fn(void);
typedef void config_init_fn(PyConfig *);
typedef PyStatus config_set_string_fn(PyConfig *, wchar_t **, const wchar_t *);
typedef PyStatus initialize_fn(const PyConfig *);
typedef void config_clear_fn(PyConfig *);
typedef int status_exception_fn(PyStatus);
typedef PyThreadState *save_thread_fn(void);

/* Starts the interpreter unless one runs. Returns 0, or -1 with the reason in msg. */
static int ensure_python(char *msg, size_t size)
{
    void *py;
    if (find_libpython(&py, msg, size) != 0) {
        say(msg, size, "no shared libpython could be loaded; set %s to the path of a libpython%s.so "
            "(a Python built with --enable-shared), see docs/fmus.md, \"Runtime requirements\"",
            ENV_LIBPYTHON, ARMCOSIM_PYTHON_VERSION);
        return -1;
    }
    is_initialized_fn *is_initialized = (is_initialized_fn *)dlsym(py, "Py_IsInitialized");
    if (is_initialized && is_initialized()) return 0;
    get_version_fn *get_version = (get_version_fn *)dlsym(py, "Py_GetVersion");
    config_init_fn *config_init = (config_init_fn *)dlsym(py, "PyConfig_InitPythonConfig");
    config_set_string_fn *config_set_string = (config_set_string_fn *)dlsym(py, "PyConfig_SetString");
    initialize_fn *initialize = (initialize_fn *)dlsym(py, "Py_InitializeFromConfig");
    config_clear_fn *config_clear = (config_clear_fn *)dlsym(py, "PyConfig_Clear");
    status_exception_fn *status_exception = (status_exception_fn *)dlsym(py, "PyStatus_Exception");
    save_thread_fn *save_thread = (save_thread_fn *)dlsym(py, "PyEval_SaveThread");
    if (!is_initialized || !get_version || !config_init || !config_set_string || !initialize
        || !config_clear || !status_exception || !save_thread) {
        say(msg, size, "the libpython loaded lacks the interpreter's configuration API%s%s", NULL, NULL);
        return -1;
    }
    PyConfig config;
    config_init(&config);
    config.install_signal_handlers = 0;
    config.parse_argv = 0;
    /* The recorded home fits only the Python it was recorded from. */
    const char *home = getenv("PYTHONHOME");
    const char *version = get_version();
    size_t n = strlen(ARMCOSIM_PYTHON_VERSION);
    int same = strncmp(version, ARMCOSIM_PYTHON_VERSION, n) == 0 && (version[n] < '0' || version[n] > '9');
    if ((!home || !home[0]) && same && ARMCOSIM_PYTHON_HOME[0]) {
        wchar_t whome[4096];
        if (mbstowcs(whome, ARMCOSIM_PYTHON_HOME, 4096) < 4096)
            config_set_string(&config, &config.home, whome);
    }
    PyStatus status = initialize(&config);
    config_clear(&config);
    if (status_exception(status)) {
        say(msg, size, "the Python interpreter did not start: %s%s", status.err_msg, NULL);
        return -1;
    }
    save_thread();   /* release the GIL: each FMI call takes it, from whichever thread */
    return 0;
}

/* The wrapper beside this library: <this library's name without .so>_pythonfmu.so. */
static void *load_wrapper(char *msg, size_t size)
{
    Dl_info info;
    char path[4096];
    if (!dladdr((void *)&load_wrapper, &info) || !info.dli_fname) {
        say(msg, size, "cannot tell where the FMU's binary is%s%s", NULL, NULL);
        return NULL;
    }
    size_t n = strlen(info.dli_fname);
    if (n > 3 && strcmp(info.dli_fname + n - 3, ".so") == 0) n -= 3;
    if (n + sizeof WRAPPER_SUFFIX > sizeof path) {
        say(msg, size, "the FMU's path is too long: %s%s", info.dli_fname, NULL);
        return NULL;
    }
    memcpy(path, info.dli_fname, n);
    strcpy(path + n, WRAPPER_SUFFIX);
    /* never unloaded: it holds the running interpreter's objects */
    void *h = dlopen(path, RTLD_NOW | RTLD_LOCAL | RTLD_NODELETE);
    if (!h) say(msg, size, "the FMU's wrapper did not load: %s%s", dlerror(), NULL);
    return h;
}

/* Everything the first instantiate needs: the interpreter and the wrapper. 0, or -1 and msg. */
static int resolve(char *msg, size_t size)
{
    msg[0] = 0;
    pthread_mutex_lock(&lock);
    int ok = wrapper != NULL;
    if (!ok && ensure_python(msg, size) == 0) {
        wrapper = load_wrapper(msg, size);
        ok = wrapper != NULL;
    }
    pthread_mutex_unlock(&lock);
    return ok ? 0 : -1;
}

static void *target(const char *name)
{
    void *w = __atomic_load_n(&wrapper, __ATOMIC_ACQUIRE);
    return w ? dlsym(w, name) : NULL;
}

/* The FMI logger's message is a format: a path with '%' in it must not become one. */
static void escape_percent(const char *in, char *out, size_t size)
{
    size_t j = 0;
    for (size_t i = 0; in[i] && j + 2 < size; i++) {
        if (in[i] == '%') out[j++] = '%';
        out[j++] = in[i];
    }
    out[j] = 0;
}

#if ARMCOSIM_FMI == 2

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn)
{
    char msg[8192], text[16384];
    if (resolve(msg, sizeof msg) != 0) {
        if (functions && functions->logger) {
            escape_percent(msg, text, sizeof text);
            functions->logger(functions->componentEnvironment, instanceName, fmi2Fatal, "logStatusFatal",
                              text);
        }
        return NULL;
    }
    fmi2InstantiateTYPE *f = (fmi2InstantiateTYPE *)target("fmi2Instantiate");
    return f ? f(instanceName, fmuType, fmuGUID, fmuResourceLocation, functions, visible, loggingOn) : NULL;
}

#define NOT_READY fmi2Error

#else

const char *fmi3GetVersion(void) { return fmi3Version; }

static void refuse3(fmi3InstanceEnvironment env, fmi3LogMessageCallback log, const char *msg)
{
    char text[16384];
    escape_percent(msg, text, sizeof text);
    if (log) log(env, fmi3Fatal, "logStatusFatal", text);
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken,
                                         fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                         fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables,
                                         fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate)
{
    char msg[8192];
    if (resolve(msg, sizeof msg) != 0) {
        refuse3(instanceEnvironment, logMessage, msg);
        return NULL;
    }
    fmi3InstantiateCoSimulationTYPE *f = (fmi3InstantiateCoSimulationTYPE *)target("fmi3InstantiateCoSimulation");
    return f ? f(instanceName, instantiationToken, resourcePath, visible, loggingOn, eventModeUsed,
                 earlyReturnAllowed, requiredIntermediateVariables, nRequiredIntermediateVariables,
                 instanceEnvironment, logMessage, intermediateUpdate) : NULL;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage)
{
    char msg[8192];
    if (resolve(msg, sizeof msg) != 0) {
        refuse3(instanceEnvironment, logMessage, msg);
        return NULL;
    }
    fmi3InstantiateModelExchangeTYPE *f = (fmi3InstantiateModelExchangeTYPE *)target("fmi3InstantiateModelExchange");
    return f ? f(instanceName, instantiationToken, resourcePath, visible, loggingOn, instanceEnvironment,
                 logMessage) : NULL;
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName, fmi3String instantiationToken,
                                               fmi3String resourcePath, fmi3Boolean visible,
                                               fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment,
                                               fmi3LogMessageCallback logMessage,
                                               fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lockPreemption,
                                               fmi3UnlockPreemptionCallback unlockPreemption)
{
    char msg[8192];
    if (resolve(msg, sizeof msg) != 0) {
        refuse3(instanceEnvironment, logMessage, msg);
        return NULL;
    }
    fmi3InstantiateScheduledExecutionTYPE *f =
        (fmi3InstantiateScheduledExecutionTYPE *)target("fmi3InstantiateScheduledExecution");
    return f ? f(instanceName, instantiationToken, resourcePath, visible, loggingOn, instanceEnvironment,
                 logMessage, clockUpdate, lockPreemption, unlockPreemption) : NULL;
}

#define NOT_READY fmi3Error

#endif

/* The forwarders follow, generated from the standard's function types: each looks its
 * target up once, and answers NOT_READY before any instance exists. */
