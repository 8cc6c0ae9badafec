/*
 * The FMI 2.0 co-simulation functions over a pythonfmu slave class: the project's own
 * wrapper, in place of pythonfmu 0.7.0's library (whose sources its wheel does not ship).
 *
 * It answers as pythonfmu 0.7.0's library does (the same Python calls, statuses and
 * log forwarding; docs/fmus.md, "What a misused FMU answers"), with three differences
 * that are the reason it exists:
 *   - it owns no interpreter: the loader (loader.c) starts one, or finds the host's,
 *     before this library is loaded, and nothing here runs at process exit, so exit
 *     handlers read no freed memory;
 *   - a model that cannot be imported or instantiated gives NULL from fmi2Instantiate
 *     and the Python error through the host's logger, whatever loggingOn says;
 *   - a Python exception leaves the instance whole (answered fmi2Fatal and logged), so
 *     a later fmi2FreeInstance frees it once.
 * It links no libpython: its Python symbols resolve against the one the loader made
 * global. Only the stable ABI is used.
 */
#define Py_LIMITED_API 0x030B0000
#include <Python.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

typedef struct {
    PyObject *cls, *instance, *log_queue;
    char *name, *resources;
    fmi2CallbackLogger logger;
    fmi2ComponentEnvironment env;
    int logging_on, visible;
    char **categories;
    size_t n_categories;
    PyObject **strings;           /* the bytes behind the last fmi2GetString's answers */
    size_t n_strings;
    double last_successful_time;
    int wants_to_terminate;
} Slave;

static char *copy(const char *s)
{
    size_t n = strlen(s ? s : "") + 1;
    char *out = malloc(n);
    if (out) memcpy(out, s ? s : "", n);
    return out;
}

/* A file: URI's path, percent-decoded (RFC 8089: file:///p and file:/p). */
static char *uri_path(const char *uri)
{
    if (!uri) return NULL;
    if (strncmp(uri, "file://", 7) == 0) uri += 7;
    else if (strncmp(uri, "file:", 5) == 0) uri += 5;
    char *out = malloc(strlen(uri) + 1), *o = out;
    if (!out) return NULL;
    for (const char *p = uri; *p; p++) {
        unsigned v;
        if (p[0] == '%' && p[1] && p[2] && sscanf(p + 1, "%2x", &v) == 1) {
            *o++ = (char)v;
            p += 2;
        } else {
            *o++ = *p;
        }
    }
    *o = 0;
    size_t n = strlen(out);
    while (n > 1 && out[n - 1] == '/') out[--n] = 0;
    return out;
}

/* The logger's message is a format: escape '%'. */
static void emit(const Slave *s, fmi2Status status, const char *category, const char *message)
{
    if (!s->logger) return;
    size_t n = strlen(message);
    char *text = malloc(2 * n + 1), *o = text;
    if (!text) return;
    for (const char *p = message; *p; p++) {
        if (*p == '%') *o++ = '%';
        *o++ = *p;
    }
    *o = 0;
    s->logger(s->env, s->name, status, category, text);
    free(text);
}

/* pythonfmu's filter: with debug logging on, every category or the chosen ones. */
static int wanted(const Slave *s, const char *category)
{
    if (!s->logging_on) return 0;
    if (s->n_categories == 0) return 1;
    for (size_t i = 0; i < s->n_categories; i++)
        if (strcmp(s->categories[i], category) == 0) return 1;
    return 0;
}

static const char *utf8(PyObject *o)
{
    const char *c = o ? PyUnicode_AsUTF8AndSize(o, NULL) : NULL;
    if (!c) PyErr_Clear();
    return c ? c : "";
}

/* Forwards what the Python slave logged since the last call, then empties its queue. */
static void drain_log(Slave *s)
{
    if (!s->log_queue || !PyList_Check(s->log_queue)) return;
    Py_ssize_t n = PyList_Size(s->log_queue);
    for (Py_ssize_t i = 0; i < n; i++) {
        PyObject *m = PyList_GetItem(s->log_queue, i);
        PyObject *msg = PyObject_GetAttrString(m, "msg");
        PyObject *category = PyObject_GetAttrString(m, "category");
        PyObject *status = PyObject_GetAttrString(m, "status");
        long st = status ? PyLong_AsLong(status) : fmi2OK;
        PyErr_Clear();
        const char *cat = (category && category != Py_None) ? utf8(category) : "";
        if (wanted(s, cat)) emit(s, (fmi2Status)st, cat[0] ? cat : NULL, utf8(msg));
        Py_XDECREF(msg);
        Py_XDECREF(category);
        Py_XDECREF(status);
    }
    PyList_SetSlice(s->log_queue, 0, n, NULL);
}

/* The pending Python exception as one line "Type: text", cleared. */
static void exception_text(char *out, size_t size)
{
    PyObject *type, *value, *tb;
    PyErr_Fetch(&type, &value, &tb);
    PyErr_NormalizeException(&type, &value, &tb);
    const char *kind = "exception";
    PyObject *name = type ? PyObject_GetAttrString(type, "__name__") : NULL;
    if (name) kind = utf8(name);
    PyObject *str = value ? PyObject_Str(value) : NULL;
    snprintf(out, size, "%s: %s", kind, str ? utf8(str) : "unknown error");
    PyErr_Clear();
    Py_XDECREF(str);
    Py_XDECREF(name);
    Py_XDECREF(type);
    Py_XDECREF(value);
    Py_XDECREF(tb);
}

/* A call that raised: the log so far, then the exception at Fatal, always reported. */
static fmi2Status fatal(Slave *s, const char *what)
{
    char text[4096], line[4300];
    exception_text(text, sizeof text);
    drain_log(s);
    snprintf(line, sizeof line, "%s: Python raised %s", what, text);
    emit(s, fmi2Fatal, "logStatusFatal", line);
    return fmi2Fatal;
}

/* The class the slave module defines deepest below pythonfmu's Fmi2Slave. */
static PyObject *find_class(PyObject *module)
{
    PyObject *dict = PyObject_GetAttrString(module, "__dict__");
    if (!dict) return NULL;
    PyObject *key, *value, *best = NULL;
    Py_ssize_t pos = 0, depth = 0;
    while (PyDict_Next(dict, &pos, &key, &value)) {
        if (!PyType_Check(value)) continue;
        PyObject *mro = PyObject_GetAttrString(value, "__mro__");
        if (!mro) { PyErr_Clear(); continue; }
        Py_ssize_t n = PyTuple_Check(mro) ? PyTuple_Size(mro) : 0;
        for (Py_ssize_t i = 0; i < n; i++) {
            PyObject *name = PyObject_GetAttrString(PyTuple_GetItem(mro, i), "__name__");
            int hit = name && strcmp(utf8(name), "Fmi2Slave") == 0;
            Py_XDECREF(name);
            if (hit && i > depth) {
                depth = i;
                best = value;
            }
        }
        Py_DECREF(mro);
    }
    PyErr_Clear();
    Py_XINCREF(best);
    Py_DECREF(dict);
    return best;
}

/* A new Python instance of the class, with its log queue. 0, or -1 with the error pending. */
static int make_instance(Slave *s)
{
    PyObject *args = PyTuple_New(0);
    PyObject *kwargs = Py_BuildValue("{ss,ss,sn,si}", "instance_name", s->name, "resources", s->resources,
                                     "logger", (Py_ssize_t)(size_t)s, "visible", s->visible);
    PyObject *instance = (args && kwargs) ? PyObject_Call(s->cls, args, kwargs) : NULL;
    Py_XDECREF(args);
    Py_XDECREF(kwargs);
    if (!instance) return -1;
    PyObject *queue = PyObject_CallMethod(instance, "_get_log_queue", NULL);
    if (!queue) {
        Py_DECREF(instance);
        return -1;
    }
    Py_XDECREF(s->instance);
    Py_XDECREF(s->log_queue);
    s->instance = instance;
    s->log_queue = queue;
    return 0;
}

static char *read_line(const char *dir, const char *file)
{
    char path[8192], line[1024];
    snprintf(path, sizeof path, "%s/%s", dir, file);
    FILE *f = fopen(path, "r");
    if (!f) return NULL;
    char *ok = fgets(line, sizeof line, f);
    fclose(f);
    if (!ok) return NULL;
    line[strcspn(line, "\r\n")] = 0;
    return copy(line);
}

static void free_strings(Slave *s)
{
    for (size_t i = 0; i < s->n_strings; i++) Py_XDECREF(s->strings[i]);
    free(s->strings);
    s->strings = NULL;
    s->n_strings = 0;
}

static void free_slave(Slave *s)
{
    if (!s) return;
    free_strings(s);
    Py_XDECREF(s->instance);
    Py_XDECREF(s->log_queue);
    Py_XDECREF(s->cls);
    for (size_t i = 0; i < s->n_categories; i++) free(s->categories[i]);
    free(s->categories);
    free(s->name);
    free(s->resources);
    free(s);
}

/* ---- the FMI 2.0 functions ---------------------------------------------------------- */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn)
{
    (void)fmuType;
    (void)fmuGUID;
    Slave *s = calloc(1, sizeof *s);
    if (!s) return NULL;
    s->name = copy(instanceName);
    s->resources = uri_path(fmuResourceLocation);
    s->logger = functions ? functions->logger : NULL;
    s->env = functions ? functions->componentEnvironment : NULL;
    s->logging_on = loggingOn != fmi2False;
    s->visible = visible != fmi2False;
    s->last_successful_time = 0.0 / 0.0;
    char line[9000];
    if (!s->name || !s->resources) {
        emit(s, fmi2Fatal, "logStatusFatal", "fmi2Instantiate: no resource location");
        free_slave(s);
        return NULL;
    }
    char *module_name = read_line(s->resources, "slavemodule.txt");
    if (!module_name) {
        snprintf(line, sizeof line, "fmi2Instantiate: cannot read %s/slavemodule.txt", s->resources);
        emit(s, fmi2Fatal, "logStatusFatal", line);
        free_slave(s);
        return NULL;
    }
    PyGILState_STATE gil = PyGILState_Ensure();
    const char *failed = NULL;
    PyObject *sys_path = PySys_GetObject("path");  /* borrowed */
    PyObject *dir = PyUnicode_FromString(s->resources);
    if (!sys_path || !dir) failed = "the resources folder cannot go on sys.path";
    else if (PySequence_Contains(sys_path, dir) != 1 && PyList_Insert(sys_path, 0, dir) != 0)
        failed = "the resources folder cannot go on sys.path";
    Py_XDECREF(dir);
    PyObject *module = failed ? NULL : PyImport_ImportModule(module_name);
    if (!failed && !module) failed = "the model could not be imported";
    if (!failed && !(s->cls = find_class(module))) {
        snprintf(line, sizeof line, "fmi2Instantiate: module %s defines no subclass of Fmi2Slave", module_name);
        emit(s, fmi2Fatal, "logStatusFatal", line);
        Py_DECREF(module);
        PyGILState_Release(gil);
        free(module_name);
        free_slave(s);
        return NULL;
    }
    Py_XDECREF(module);
    if (!failed && make_instance(s) != 0) failed = "the model could not be instantiated";
    if (failed) {
        char text[4096];
        if (PyErr_Occurred()) exception_text(text, sizeof text);
        else snprintf(text, sizeof text, "no Python error");
        snprintf(line, sizeof line, "fmi2Instantiate: %s (%s from %s): %s", failed, module_name, s->resources,
                 text);
        emit(s, fmi2Fatal, "logStatusFatal", line);
        free_slave(s);
        PyGILState_Release(gil);
        free(module_name);
        return NULL;
    }
    drain_log(s);
    PyGILState_Release(gil);
    free(module_name);
    return s;
}

void fmi2FreeInstance(fmi2Component c)
{
    if (!c) return;
    PyGILState_STATE gil = PyGILState_Ensure();
    drain_log((Slave *)c);
    free_slave((Slave *)c);
    PyGILState_Release(gil);
}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[])
{
    Slave *s = (Slave *)c;
    for (size_t i = 0; i < s->n_categories; i++) free(s->categories[i]);
    free(s->categories);
    s->categories = NULL;
    s->n_categories = 0;
    s->logging_on = loggingOn != fmi2False;
    if (nCategories > 0 && categories) {
        s->categories = calloc(nCategories, sizeof(char *));
        if (!s->categories) return fmi2Error;
        for (size_t i = 0; i < nCategories; i++) s->categories[i] = copy(categories[i]);
        s->n_categories = nCategories;
    }
    return fmi2OK;
}

/* A method call that returns nothing of interest: OK, or Fatal if it raised. */
static fmi2Status call(Slave *s, const char *what, PyObject *result)
{
    if (!result) return fatal(s, what);
    Py_DECREF(result);
    drain_log(s);
    return fmi2OK;
}

#define WITH_GIL(expr) do { PyGILState_STATE gil_ = PyGILState_Ensure(); fmi2Status st_ = (expr); \
                            PyGILState_Release(gil_); return st_; } while (0)

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    Slave *s = (Slave *)c;
    PyGILState_STATE gil = PyGILState_Ensure();
    PyObject *stop = stopTimeDefined ? PyFloat_FromDouble(stopTime) : (Py_INCREF(Py_None), Py_None);
    PyObject *tol = toleranceDefined ? PyFloat_FromDouble(tolerance) : (Py_INCREF(Py_None), Py_None);
    fmi2Status st = call(s, "fmi2SetupExperiment",
                         PyObject_CallMethod(s->instance, "setup_experiment", "(dOO)", startTime, stop, tol));
    Py_XDECREF(stop);
    Py_XDECREF(tol);
    PyGILState_Release(gil);
    return st;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    Slave *s = (Slave *)c;
    WITH_GIL(call(s, "fmi2EnterInitializationMode", PyObject_CallMethod(s->instance, "enter_initialization_mode", NULL)));
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    Slave *s = (Slave *)c;
    WITH_GIL(call(s, "fmi2ExitInitializationMode", PyObject_CallMethod(s->instance, "exit_initialization_mode", NULL)));
}

fmi2Status fmi2Terminate(fmi2Component c)
{
    Slave *s = (Slave *)c;
    WITH_GIL(call(s, "fmi2Terminate", PyObject_CallMethod(s->instance, "terminate", NULL)));
}

/* A new Python instance, as pythonfmu's fmi2Reset makes. */
static fmi2Status reset(Slave *s)
{
    if (make_instance(s) != 0) return fatal(s, "fmi2Reset");
    drain_log(s);
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c)
{
    WITH_GIL(reset((Slave *)c));
}

static PyObject *references(const fmi2ValueReference vr[], size_t nvr)
{
    PyObject *list = PyList_New((Py_ssize_t)nvr);
    for (size_t i = 0; list && i < nvr; i++) PyList_SetItem(list, (Py_ssize_t)i, PyLong_FromUnsignedLong(vr[i]));
    return list;
}

/* kind: 'r' Real, 'i' Integer, 'b' Boolean, 's' String */
static PyObject *value_list(char kind, const void *values, size_t n)
{
    PyObject *list = PyList_New((Py_ssize_t)n);
    for (size_t i = 0; list && i < n; i++) {
        PyObject *v = kind == 'r' ? PyFloat_FromDouble(((const fmi2Real *)values)[i])
                    : kind == 'i' ? PyLong_FromLong(((const fmi2Integer *)values)[i])
                    : kind == 'b' ? PyBool_FromLong(((const fmi2Boolean *)values)[i])
                    : PyUnicode_FromString(((const fmi2String *)values)[i] ? ((const fmi2String *)values)[i] : "");
        PyList_SetItem(list, (Py_ssize_t)i, v);
    }
    return list;
}

static fmi2Status set_values(Slave *s, const char *what, const char *method, char kind,
                             const fmi2ValueReference vr[], size_t nvr, const void *values)
{
    PyGILState_STATE gil = PyGILState_Ensure();
    PyObject *vrs = references(vr, nvr), *vals = value_list(kind, values, nvr);
    fmi2Status st = call(s, what, (vrs && vals) ? PyObject_CallMethod(s->instance, method, "(OO)", vrs, vals) : NULL);
    Py_XDECREF(vrs);
    Py_XDECREF(vals);
    PyGILState_Release(gil);
    return st;
}

static fmi2Status get_values(Slave *s, const char *what, const char *method, char kind,
                             const fmi2ValueReference vr[], size_t nvr, void *values)
{
    PyGILState_STATE gil = PyGILState_Ensure();
    if (kind == 's') free_strings(s);
    PyObject *vrs = references(vr, nvr);
    PyObject *got = vrs ? PyObject_CallMethod(s->instance, method, "(O)", vrs) : NULL;
    Py_XDECREF(vrs);
    if (!got || PySequence_Size(got) < (Py_ssize_t)nvr) {
        if (got && !PyErr_Occurred()) PyErr_SetString(PyExc_ValueError, "fewer values than references");
        Py_XDECREF(got);
        fmi2Status st = fatal(s, what);
        PyGILState_Release(gil);
        return st;
    }
    if (kind == 's') s->strings = calloc(nvr ? nvr : 1, sizeof(PyObject *));
    for (size_t i = 0; i < nvr; i++) {
        PyObject *v = PySequence_GetItem(got, (Py_ssize_t)i);
        if (kind == 'r') ((fmi2Real *)values)[i] = PyFloat_AsDouble(v);
        else if (kind == 'i') ((fmi2Integer *)values)[i] = (fmi2Integer)PyLong_AsLong(v);
        else if (kind == 'b') ((fmi2Boolean *)values)[i] = PyObject_IsTrue(v) == 1;
        else {
            PyObject *b = PyUnicode_AsEncodedString(v, "utf-8", NULL);
            ((fmi2String *)values)[i] = b ? PyBytes_AsString(b) : "";
            if (s->strings) s->strings[s->n_strings++] = b;
            else Py_XDECREF(b);
        }
        Py_XDECREF(v);
    }
    Py_DECREF(got);
    fmi2Status st = PyErr_Occurred() ? fatal(s, what) : fmi2OK;
    if (st == fmi2OK) drain_log(s);
    PyGILState_Release(gil);
    return st;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[])
{ return get_values((Slave *)c, "fmi2GetReal", "get_real", 'r', vr, nvr, value); }
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[])
{ return get_values((Slave *)c, "fmi2GetInteger", "get_integer", 'i', vr, nvr, value); }
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[])
{ return get_values((Slave *)c, "fmi2GetBoolean", "get_boolean", 'b', vr, nvr, value); }
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[])
{ return get_values((Slave *)c, "fmi2GetString", "get_string", 's', vr, nvr, value); }
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[])
{ return set_values((Slave *)c, "fmi2SetReal", "set_real", 'r', vr, nvr, value); }
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[])
{ return set_values((Slave *)c, "fmi2SetInteger", "set_integer", 'i', vr, nvr, value); }
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[])
{ return set_values((Slave *)c, "fmi2SetBoolean", "set_boolean", 'b', vr, nvr, value); }
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[])
{ return set_values((Slave *)c, "fmi2SetString", "set_string", 's', vr, nvr, value); }

/* An FMU state is the Python object _get_fmu_state returns, owned by the host's handle. */
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state)
{
    Slave *s = (Slave *)c;
    PyGILState_STATE gil = PyGILState_Ensure();
    PyObject *got = PyObject_CallMethod(s->instance, "_get_fmu_state", NULL);
    fmi2Status st = got ? fmi2OK : fatal(s, "fmi2GetFMUstate");
    if (got) {
        /* a state handed back in is replaced, as the standard allows */
        Py_XDECREF((PyObject *)*state);
        *state = got;
        drain_log(s);
    }
    PyGILState_Release(gil);
    return st;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state)
{
    Slave *s = (Slave *)c;
    WITH_GIL(call(s, "fmi2SetFMUstate", PyObject_CallMethod(s->instance, "_set_fmu_state", "(O)", (PyObject *)state)));
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state)
{
    (void)c;
    if (!state || !*state) return fmi2OK;
    PyGILState_STATE gil = PyGILState_Ensure();
    Py_DECREF((PyObject *)*state);
    *state = NULL;
    PyGILState_Release(gil);
    return fmi2OK;
}

static PyObject *state_bytes(Slave *s, fmi2FMUstate state)
{
    PyObject *b = PyObject_CallMethod(s->cls, "_fmu_state_to_bytes", "(O)", (PyObject *)state);
    if (b && !PyBytes_Check(b)) {
        Py_DECREF(b);
        PyErr_SetString(PyExc_TypeError, "_fmu_state_to_bytes did not return bytes");
        return NULL;
    }
    return b;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t *size)
{
    Slave *s = (Slave *)c;
    PyGILState_STATE gil = PyGILState_Ensure();
    PyObject *b = state_bytes(s, state);
    fmi2Status st = b ? fmi2OK : fatal(s, "fmi2SerializedFMUstateSize");
    if (b) {
        *size = (size_t)PyBytes_Size(b);
        Py_DECREF(b);
        drain_log(s);
    }
    PyGILState_Release(gil);
    return st;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte bytes[], size_t size)
{
    Slave *s = (Slave *)c;
    PyGILState_STATE gil = PyGILState_Ensure();
    PyObject *b = state_bytes(s, state);
    fmi2Status st = b ? fmi2OK : fatal(s, "fmi2SerializeFMUstate");
    if (b) {
        size_t n = (size_t)PyBytes_Size(b);
        memcpy(bytes, PyBytes_AsString(b), n < size ? n : size);
        Py_DECREF(b);
        drain_log(s);
    }
    PyGILState_Release(gil);
    return st;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *state)
{
    Slave *s = (Slave *)c;
    PyGILState_STATE gil = PyGILState_Ensure();
    PyObject *b = PyBytes_FromStringAndSize(serializedState, (Py_ssize_t)size);
    PyObject *got = b ? PyObject_CallMethod(s->cls, "_fmu_state_from_bytes", "(O)", b) : NULL;
    Py_XDECREF(b);
    fmi2Status st = got ? fmi2OK : fatal(s, "fmi2DeSerializeFMUstate");
    if (got) {
        *state = got;
        drain_log(s);
    }
    PyGILState_Release(gil);
    return st;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    (void)noSetFMUStatePriorToCurrentPoint;
    Slave *s = (Slave *)c;
    PyGILState_STATE gil = PyGILState_Ensure();
    PyObject *r = PyObject_CallMethod(s->instance, "do_step", "(dd)", currentCommunicationPoint,
                                      communicationStepSize);
    fmi2Status st;
    if (!r) {
        st = fatal(s, "fmi2DoStep");
    } else {
        int ok = PyObject_IsTrue(r) == 1;
        Py_DECREF(r);
        drain_log(s);
        if (ok) {
            s->last_successful_time = currentCommunicationPoint + communicationStepSize;
            st = fmi2OK;
        } else {
            s->last_successful_time = currentCommunicationPoint;
            s->wants_to_terminate = 1;
            st = fmi2Discard;
        }
    }
    PyGILState_Release(gil);
    return st;
}

static fmi2Status unsupported(fmi2Component c, fmi2Status status, const char *what)
{
    char line[256];
    snprintf(line, sizeof line, "FMI function not supported: %s", what);
    if (c && wanted((Slave *)c, "logAll")) emit((Slave *)c, status, "logAll", line);
    return status;
}

fmi2Status fmi2CancelStep(fmi2Component c) { return unsupported(c, fmi2Error, "fmi2CancelStep"); }

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{
    (void)s;
    (void)value;
    return unsupported(c, fmi2Error, "fmi2GetStatus");
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    if (s == fmi2LastSuccessfulTime) {
        *value = ((Slave *)c)->last_successful_time;
        return fmi2OK;
    }
    return unsupported(c, fmi2Discard, "fmi2GetRealStatus of this kind");
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{
    (void)s;
    (void)value;
    return unsupported(c, fmi2Discard, "fmi2GetIntegerStatus");
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    if (s == fmi2Terminated) {
        *value = ((Slave *)c)->wants_to_terminate ? fmi2True : fmi2False;
        return fmi2OK;
    }
    return unsupported(c, fmi2Discard, "fmi2GetBooleanStatus of this kind");
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{
    (void)s;
    (void)value;
    return unsupported(c, fmi2Discard, "fmi2GetStringStatus");
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[])
{
    (void)vUnknown_ref; (void)nUnknown; (void)vKnown_ref; (void)nKnown; (void)dvKnown; (void)dvUnknown;
    return unsupported(c, fmi2Error, "fmi2GetDirectionalDerivative");
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[])
{
    (void)vr; (void)nvr; (void)order; (void)value;
    return unsupported(c, fmi2Error, "fmi2SetRealInputDerivatives");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[])
{
    (void)vr; (void)nvr; (void)order; (void)value;
    return unsupported(c, fmi2Error, "fmi2GetRealOutputDerivatives");
}
