/*
 * FMI 2.0 co-simulation status shim for pythonfmu 0.7 FMUs (Linux).
 *
 * Why: pythonfmu 0.7 maps every Python exception to fmi2Fatal and then releases the Python
 * slave (the instance is dead), and it can only report fmi2OK or fmi2Discard (do_step returning
 * False) otherwise.  The FMI 2.0 status for "bad parameter / bad input, this instance cannot
 * go on" is fmi2Error.  This shim is the FMU's binaries/linux64/<modelIdentifier>.so; it loads
 * the unmodified pythonfmu binary (binaries/linux64/pythonfmu-export.so, next to it) and
 * forwards every FMI call.  After the calls that can fail (enter/exit initialization, doStep
 * when it did not return fmi2OK, reset, setFMUstate) it reads the slave's own status
 * from the Integer variable with value reference 0 ("fmi_status", declared by
 * fmu_common.FmuSlave) and returns the worse of the two statuses.  The Python slave never raises
 * for a validation error, so the instance stays alive: fmi2GetXXX, fmi2SetFMUstate, fmi2Reset
 * and fmi2FreeInstance remain safe after fmi2Error.
 *
 * It also
 *  - forwards warning/error/fatal log messages to the host even when loggingOn is false
 *    (pythonfmu drops all messages unless debug logging is on), and hands the host finished
 *    text: no variadic arguments, a literal '%' doubled, so any host logger (also a ctypes
 *    callback without fmpy's variadic proxy) receives the message itself;
 *  - loads libpython with RTLD_GLOBAL when the host process has no Python symbols (a C host),
 *    so non-Python importers need no LD_PRELOAD (override the path with FMU_LIBPYTHON).
 *
 *  - has a fast path for the three per-step calls (fmi2SetReal, fmi2GetReal, fmi2DoStep): the
 *    shim calls the Python slave directly (see "Fast path" below) instead of going through
 *    pythonfmu's C++ layer, which builds a Python int per value reference, looks the method up
 *    by name and re-creates four strings to drain the log queue on every call;
 *  - works around pythonfmu's use-after-free of its PyState at library unload / process exit
 *    (see finalize_inner_at_exit); the shim is linked -z nodelete and never unloads pythonfmu.
 *
 * Build (done by tools/fmu_build.py):
 *   cc -O2 -shared -fPIC -fvisibility=hidden -Wl,-z,nodelete -I<fmpy>/c-code \
 *      -DSHIM_LIBPYTHON='"<libpython path>"' fmi2_status_shim.c -o <id>.so -ldl -lpthread
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <limits.h>
#include <math.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

#ifndef SHIM_LIBPYTHON
#define SHIM_LIBPYTHON "libpython3.so"
#endif
#define SHIM_INNER_NAME "pythonfmu-export.so"
#define SHIM_STATUS_VR 0u
#define SHIM_MSG_MAX 8192

typedef struct {
    fmi2GetTypesPlatformTYPE *GetTypesPlatform;
    fmi2GetVersionTYPE *GetVersion;
    fmi2SetDebugLoggingTYPE *SetDebugLogging;
    fmi2InstantiateTYPE *Instantiate;
    fmi2FreeInstanceTYPE *FreeInstance;
    fmi2SetupExperimentTYPE *SetupExperiment;
    fmi2EnterInitializationModeTYPE *EnterInitializationMode;
    fmi2ExitInitializationModeTYPE *ExitInitializationMode;
    fmi2TerminateTYPE *Terminate;
    fmi2ResetTYPE *Reset;
    fmi2GetRealTYPE *GetReal;
    fmi2GetIntegerTYPE *GetInteger;
    fmi2GetBooleanTYPE *GetBoolean;
    fmi2GetStringTYPE *GetString;
    fmi2SetRealTYPE *SetReal;
    fmi2SetIntegerTYPE *SetInteger;
    fmi2SetBooleanTYPE *SetBoolean;
    fmi2SetStringTYPE *SetString;
    fmi2GetFMUstateTYPE *GetFMUstate;
    fmi2SetFMUstateTYPE *SetFMUstate;
    fmi2FreeFMUstateTYPE *FreeFMUstate;
    fmi2SerializedFMUstateSizeTYPE *SerializedFMUstateSize;
    fmi2SerializeFMUstateTYPE *SerializeFMUstate;
    fmi2DeSerializeFMUstateTYPE *DeSerializeFMUstate;
    fmi2GetDirectionalDerivativeTYPE *GetDirectionalDerivative;
    fmi2SetRealInputDerivativesTYPE *SetRealInputDerivatives;
    fmi2GetRealOutputDerivativesTYPE *GetRealOutputDerivatives;
    fmi2DoStepTYPE *DoStep;
    fmi2CancelStepTYPE *CancelStep;
    fmi2GetStatusTYPE *GetStatus;
    fmi2GetRealStatusTYPE *GetRealStatus;
    fmi2GetIntegerStatusTYPE *GetIntegerStatus;
    fmi2GetBooleanStatusTYPE *GetBooleanStatus;
    fmi2GetStringStatusTYPE *GetStringStatus;
} InnerApi;

typedef struct {
    fmi2Component inner;
    fmi2CallbackFunctions inner_callbacks; /* handed to pythonfmu; must outlive the instance */
    fmi2CallbackLogger host_logger;
    fmi2ComponentEnvironment host_env;
    int logging_on;
    char *instance_name;
    struct Fast *fast;  /* the fast path's Python objects, NULL when it is off */
} Shim;

static InnerApi api;
static int api_loaded = 0;
static void (*inner_finalize)(void) = NULL;

/* pythonfmu 0.7 destroys its static std::shared_ptr<PyState> in a C++ static destructor and
   afterwards assigns nullptr to the same (destroyed) shared_ptr in its ELF destructor
   (finalizePythonInterpreter): a write into freed memory at unload/exit that corrupts the
   heap ("corrupted double-linked list").  This handler, registered right after the library is
   loaded, runs before that static destructor and releases PyState properly, so both later
   steps find an empty shared_ptr. */
static void finalize_inner_at_exit(void)
{
    if (inner_finalize != NULL) inner_finalize();
}
static char load_error[PATH_MAX + 512] = "";

static void ensure_python_symbols(void)
{
    if (dlsym(RTLD_DEFAULT, "Py_IsInitialized") != NULL) return; /* a Python host */
    const char *path = getenv("FMU_LIBPYTHON");
    if (path == NULL || path[0] == '\0') path = SHIM_LIBPYTHON;
    if (dlopen(path, RTLD_NOW | RTLD_GLOBAL) == NULL) {
        /* fall back to the soname; the error surfaces when pythonfmu is loaded */
        dlopen("libpython3.so", RTLD_NOW | RTLD_GLOBAL);
    }
}

#define LOAD(sym)                                                                   \
    do {                                                                            \
        *(void **)(&api.sym) = dlsym(handle, "fmi2" #sym);                          \
        if (api.sym == NULL) {                                                      \
            snprintf(load_error, sizeof load_error, "symbol fmi2" #sym " missing in %s", path); \
            return 0;                                                               \
        }                                                                           \
    } while (0)

static pthread_mutex_t load_mutex = PTHREAD_MUTEX_INITIALIZER;

static int load_inner_locked(void)
{
    if (api_loaded) return 1;
    Dl_info info;
    if (dladdr((void *)&load_inner_locked, &info) == 0 || info.dli_fname == NULL) {
        snprintf(load_error, sizeof load_error, "dladdr failed: cannot locate the shim library");
        return 0;
    }
    char path[PATH_MAX];
    snprintf(path, sizeof path, "%s", info.dli_fname);
    char *slash = strrchr(path, '/');
    if (slash == NULL) {
        snprintf(path, sizeof path, "./%s", SHIM_INNER_NAME);
    } else {
        snprintf(slash + 1, sizeof path - (size_t)(slash + 1 - path), "%s", SHIM_INNER_NAME);
    }
    ensure_python_symbols();
    void *handle = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (handle == NULL) {
        snprintf(load_error, sizeof load_error, "cannot load %s: %s", path, dlerror());
        return 0;
    }
    LOAD(GetTypesPlatform); LOAD(GetVersion); LOAD(SetDebugLogging); LOAD(Instantiate);
    LOAD(FreeInstance); LOAD(SetupExperiment); LOAD(EnterInitializationMode);
    LOAD(ExitInitializationMode); LOAD(Terminate); LOAD(Reset); LOAD(GetReal); LOAD(GetInteger);
    LOAD(GetBoolean); LOAD(GetString); LOAD(SetReal); LOAD(SetInteger); LOAD(SetBoolean);
    LOAD(SetString); LOAD(GetFMUstate); LOAD(SetFMUstate); LOAD(FreeFMUstate);
    LOAD(SerializedFMUstateSize); LOAD(SerializeFMUstate); LOAD(DeSerializeFMUstate);
    LOAD(GetDirectionalDerivative); LOAD(SetRealInputDerivatives); LOAD(GetRealOutputDerivatives);
    LOAD(DoStep); LOAD(CancelStep); LOAD(GetStatus); LOAD(GetRealStatus); LOAD(GetIntegerStatus);
    LOAD(GetBooleanStatus); LOAD(GetStringStatus);
    *(void **)(&inner_finalize) = dlsym(handle, "finalizePythonInterpreter");
    if (inner_finalize != NULL) atexit(finalize_inner_at_exit); /* the shim is -z nodelete */
    api_loaded = 1; /* never dlclose: pythonfmu keeps the interpreter and a thread alive */
    return 1;
}

static int load_inner(void)
{
    pthread_mutex_lock(&load_mutex);
    int ok = load_inner_locked();
    pthread_mutex_unlock(&load_mutex);
    return ok;
}

/* Logger handed to pythonfmu; componentEnvironment is our Shim. */
static void shim_logger(fmi2ComponentEnvironment env, fmi2String instanceName, fmi2Status status,
                        fmi2String category, fmi2String message, ...)
{
    Shim *s = (Shim *)env;
    if (s == NULL || s->host_logger == NULL) return;
    if (status == fmi2OK && !s->logging_on) return;
    char buffer[SHIM_MSG_MAX];
    va_list args;
    va_start(args, message);
    vsnprintf(buffer, sizeof buffer, message ? message : "", args);
    va_end(args);
    /* hand the host a finished message: no variadic arguments, '%' escaped as "%%", so a
       logger that cannot read varargs (a ctypes callback without fmpy's proxy) gets the text */
    char escaped[2 * SHIM_MSG_MAX];
    size_t j = 0;
    for (size_t i = 0; buffer[i] != '\0' && j + 2 < sizeof escaped; i++) {
        if (buffer[i] == '%') escaped[j++] = '%';
        escaped[j++] = buffer[i];
    }
    escaped[j] = '\0';
    s->host_logger(s->host_env, instanceName, status, category ? category : "", escaped);
}

static fmi2Status worst(fmi2Status a, fmi2Status b) { return a > b ? a : b; }

/* Elevate status with the slave's own fmi_status (never after fmi2Fatal: pythonfmu freed it). */
static fmi2Status with_slave_status(Shim *s, fmi2Status st)
{
    if (st == fmi2Fatal || st == fmi2Pending) return st;
    fmi2ValueReference vr = SHIM_STATUS_VR;
    fmi2Integer value = 0;
    if (api.GetInteger(s->inner, &vr, 1, &value) != fmi2OK) return st;
    if (value >= fmi2OK && value <= fmi2Fatal) return worst(st, (fmi2Status)value);
    return st;
}


/* ------------------------------------------------------------------------------------------
 * Fast path
 *
 * The project's slaves (fmu_common.FmuSlave) compile, per value-reference list a host repeats,
 * a Python function that moves the values between the slave's attributes and a list.  The
 * shim asks the slave, right after pythonfmu created it, for
 *     fmu_common.slave.fast_path(instance_name) -> (do_step, log_queue, getter_for, setter_for)
 * and then serves
 *   fmi2SetReal: values all finite and setter_for(vrs) gave a function -> fn([v0, v1, ...]);
 *   fmi2GetReal: getter_for(vrs) gave a function -> fn() returns the list of values;
 *   fmi2DoStep:  do_step(t, h) -> True (fmi2OK) or False (then the slave's fmi_status);
 * the same Python code pythonfmu's set_real/get_real/do_step run, without its C++ detour.  A
 * list the slave cannot compile (parameters, unknown references, a subclass with its own
 * set_real) and a SetReal with a NaN or inf (the slave's checked path reports it) go through
 * pythonfmu as before.  Messages the slave logs during a fast call are handed on by one
 * pythonfmu call (fmi2GetInteger of fmi_status), which drains the queue into our logger.
 * The Python C API is resolved with dlsym at run time (only functions of the stable ABI), so
 * the shim still loads in a host without Python symbols.  EDDYBRAKE_FMI_FAST=0 in the
 * environment at fmi2Instantiate switches the fast path off (benchmarks, debugging).
 * ------------------------------------------------------------------------------------------ */
typedef struct _object PyObject; /* opaque: only functions of the C API are used */

typedef struct {
    int (*GILState_Ensure)(void);
    void (*GILState_Release)(int);
    PyObject *(*ImportModule)(const char *);
    PyObject *(*GetAttrString)(PyObject *, const char *);
    PyObject *(*Vectorcall)(PyObject *, PyObject *const *, size_t, PyObject *);
    PyObject *(*UnicodeFromString)(const char *);
    PyObject *(*TupleNew)(long);
    int (*TupleSetItem)(PyObject *, long, PyObject *);
    PyObject *(*TupleGetItem)(PyObject *, long);
    long (*TupleSize)(PyObject *);
    PyObject *(*LongFromUnsignedLong)(unsigned long);
    PyObject *(*ListNew)(long);
    int (*ListSetItem)(PyObject *, long, PyObject *);
    PyObject *(*ListGetItem)(PyObject *, long);
    long (*ListSize)(PyObject *);
    PyObject *(*FloatFromDouble)(double);
    double (*FloatAsDouble)(PyObject *);
    int (*IsTrue)(PyObject *);
    int (*CallableCheck)(PyObject *);
    void (*IncRef)(PyObject *);
    void (*DecRef)(PyObject *);
    PyObject *(*ErrOccurred)(void);
    void (*ErrClear)(void);
    void (*ErrFetch)(PyObject **, PyObject **, PyObject **);
    PyObject *(*ObjectStr)(PyObject *);
    const char *(*UnicodeAsUTF8)(PyObject *);
    int (*IsInitialized)(void);
} PyApi;

static PyApi py;
static int py_state = 0; /* 0 not tried, 1 resolved, -1 unavailable */

#define PYSYM(field, name)                                                          \
    do {                                                                            \
        *(void **)(&py.field) = dlsym(RTLD_DEFAULT, name);                          \
        if (py.field == NULL) return -1;                                            \
    } while (0)

static int resolve_python_api(void)
{
    PYSYM(GILState_Ensure, "PyGILState_Ensure"); PYSYM(GILState_Release, "PyGILState_Release");
    PYSYM(ImportModule, "PyImport_ImportModule"); PYSYM(GetAttrString, "PyObject_GetAttrString");
    PYSYM(Vectorcall, "PyObject_Vectorcall"); PYSYM(UnicodeFromString, "PyUnicode_FromString");
    PYSYM(TupleNew, "PyTuple_New"); PYSYM(TupleSetItem, "PyTuple_SetItem");
    PYSYM(TupleGetItem, "PyTuple_GetItem"); PYSYM(TupleSize, "PyTuple_Size");
    PYSYM(LongFromUnsignedLong, "PyLong_FromUnsignedLong"); PYSYM(ListNew, "PyList_New");
    PYSYM(ListSetItem, "PyList_SetItem"); PYSYM(ListGetItem, "PyList_GetItem");
    PYSYM(ListSize, "PyList_Size"); PYSYM(FloatFromDouble, "PyFloat_FromDouble");
    PYSYM(FloatAsDouble, "PyFloat_AsDouble"); PYSYM(IsTrue, "PyObject_IsTrue");
    PYSYM(CallableCheck, "PyCallable_Check"); PYSYM(IncRef, "Py_IncRef"); PYSYM(DecRef, "Py_DecRef");
    PYSYM(ErrOccurred, "PyErr_Occurred"); PYSYM(ErrClear, "PyErr_Clear"); PYSYM(ErrFetch, "PyErr_Fetch");
    PYSYM(ObjectStr, "PyObject_Str"); PYSYM(UnicodeAsUTF8, "PyUnicode_AsUTF8");
    PYSYM(IsInitialized, "Py_IsInitialized");
    return 1;
}

#define FAST_MAX_LISTS 16 /* value-reference lists cached per direction and instance */

typedef struct {
    size_t n;
    fmi2ValueReference *vrs;
    PyObject *fn; /* NULL: this list goes through pythonfmu */
} FastList;

#define FAST_REFUSED 8     /* value-reference lists remembered as "slow path" per direction */

struct Fast {
    PyObject *do_step, *log_queue, *getter_for, *setter_for;
    FastList get[FAST_MAX_LISTS], set[FAST_MAX_LISTS];
    FastList get_refused[FAST_REFUSED], set_refused[FAST_REFUSED];
    int n_get, n_set, next_get_refused, next_set_refused;
    double last_successful_time;
    int stepped;
};

static void fast_free(Shim *s)
{
    struct Fast *f = s->fast;
    if (f == NULL) return;
    s->fast = NULL;
    if (!py.IsInitialized()) return; /* freed after the interpreter's end: leave the objects */
    int gil = py.GILState_Ensure();
    py.DecRef(f->do_step); py.DecRef(f->log_queue); py.DecRef(f->getter_for); py.DecRef(f->setter_for);
    for (int i = 0; i < f->n_get; i++) { if (f->get[i].fn) py.DecRef(f->get[i].fn); free(f->get[i].vrs); }
    for (int i = 0; i < f->n_set; i++) { if (f->set[i].fn) py.DecRef(f->set[i].fn); free(f->set[i].vrs); }
    for (int i = 0; i < FAST_REFUSED; i++) { free(f->get_refused[i].vrs); free(f->set_refused[i].vrs); }
    py.GILState_Release(gil);
    free(f);
}

/* Ask the slave pythonfmu has just created for its fast-path objects (GIL held by the caller). */
static struct Fast *fast_acquire_locked(const char *instance_name)
{
    PyObject *module = py.ImportModule("fmu_common.slave");
    if (module == NULL) { py.ErrClear(); return NULL; }
    PyObject *factory = py.GetAttrString(module, "fast_path");
    py.DecRef(module);
    if (factory == NULL) { py.ErrClear(); return NULL; }
    PyObject *name = py.UnicodeFromString(instance_name);
    PyObject *result = name ? py.Vectorcall(factory, &name, 1, NULL) : NULL;
    if (name) py.DecRef(name);
    py.DecRef(factory);
    if (result == NULL) { py.ErrClear(); return NULL; }
    struct Fast *f = NULL;
    PyObject *items[4];
    if (py.TupleSize(result) == 4) {
        for (int i = 0; i < 4; i++) items[i] = py.TupleGetItem(result, i);
        f = (struct Fast *)calloc(1, sizeof(struct Fast));
        if (f != NULL) {
            for (int i = 0; i < 4; i++) py.IncRef(items[i]);
            f->do_step = items[0]; f->log_queue = items[1]; f->getter_for = items[2]; f->setter_for = items[3];
        }
    }
    py.ErrClear(); /* a None result fails PyTuple_Size */
    py.DecRef(result);
    return f;
}

static void fast_acquire(Shim *s)
{
    const char *env = getenv("EDDYBRAKE_FMI_FAST");
    if (env != NULL && strcmp(env, "0") == 0) return;
    if (py_state == 0) py_state = resolve_python_api();
    if (py_state != 1) return;
    int gil = py.GILState_Ensure();
    s->fast = fast_acquire_locked(s->instance_name);
    py.GILState_Release(gil);
}

static int same_list(const FastList *l, const fmi2ValueReference vr[], size_t nvr)
{
    return l->n == nvr && memcmp(l->vrs, vr, nvr * sizeof *vr) == 0;
}

static int remember(FastList *slot, const fmi2ValueReference vr[], size_t nvr, PyObject *fn)
{
    fmi2ValueReference *copy = (fmi2ValueReference *)malloc(nvr * sizeof *vr);
    if (copy == NULL) return 0;
    memcpy(copy, vr, nvr * sizeof *vr);
    free(slot->vrs);
    slot->n = nvr; slot->vrs = copy; slot->fn = fn;
    return 1;
}

/* The cached function for this list (GIL held), asking the slave on first sight; NULL: slow
   path.  Lists the slave compiled are kept (up to FAST_MAX_LISTS); the last few it refused
   (parameters set one by one at start-up, ...) are remembered in a small ring, so they neither
   fill the table nor cost a question at every call. */
static PyObject *fast_lookup(struct Fast *f, int set, const fmi2ValueReference vr[], size_t nvr)
{
    FastList *lists = set ? f->set : f->get;
    int *count = set ? &f->n_set : &f->n_get;
    for (int i = 0; i < *count; i++) {
        if (same_list(&lists[i], vr, nvr)) return lists[i].fn;
    }
    FastList *refused = set ? f->set_refused : f->get_refused;
    for (int i = 0; i < FAST_REFUSED; i++) {
        if (same_list(&refused[i], vr, nvr)) return NULL;
    }
    PyObject *fn = NULL;
    PyObject *refs = py.TupleNew((long)nvr);
    if (refs != NULL) {
        for (size_t i = 0; i < nvr; i++) py.TupleSetItem(refs, (long)i, py.LongFromUnsignedLong(vr[i]));
        fn = py.Vectorcall(set ? f->setter_for : f->getter_for, &refs, 1, NULL);
        py.DecRef(refs);
    }
    if (fn != NULL && !py.CallableCheck(fn)) { py.DecRef(fn); fn = NULL; } /* None: not compiled */
    py.ErrClear();
    if (fn != NULL && *count < FAST_MAX_LISTS && remember(&lists[*count], vr, nvr, fn)) {
        (*count)++;
        return fn;
    }
    if (fn != NULL) py.DecRef(fn); /* table full: this list takes the slow path */
    int *next = set ? &f->next_set_refused : &f->next_get_refused;
    remember(&refused[*next], vr, nvr, NULL);
    *next = (*next + 1) % FAST_REFUSED;
    return NULL;
}

/* An exception escaped a fast call (FmuSlave guards against it, so this is a defect): report
   it as pythonfmu would, as fmi2Fatal, and stop using the fast path. */
static fmi2Status fast_exception_locked(Shim *s, const char *where)
{
    PyObject *type = NULL, *value = NULL, *tb = NULL;
    py.ErrFetch(&type, &value, &tb);
    const char *text = "unknown error";
    PyObject *str = value ? py.ObjectStr(value) : NULL;
    if (str != NULL) { const char *t = py.UnicodeAsUTF8(str); if (t) text = t; }
    if (s->host_logger != NULL) {
        char message[SHIM_MSG_MAX];
        snprintf(message, sizeof message, "%s: Python exception in the slave: %s", where, text);
        shim_logger(s, s->instance_name, fmi2Fatal, "logStatusFatal", "%s", message);
    }
    if (str) py.DecRef(str);
    if (type) py.DecRef(type);
    if (value) py.DecRef(value);
    if (tb) py.DecRef(tb);
    py.ErrClear();
    return fmi2Fatal;
}

/* End of a fast call: release the GIL, then hand on the messages the slave logged during the
   call (if any) by one pythonfmu call, which drains its queue into our logger. */
static void fast_end(Shim *s, struct Fast *f, int gil)
{
    int pending = py.ListSize(f->log_queue) > 0;
    py.GILState_Release(gil);
    if (!pending) return;
    fmi2ValueReference vr = SHIM_STATUS_VR;
    fmi2Integer value;
    api.GetInteger(s->inner, &vr, 1, &value);
}

#define INNER(c) (((Shim *)(c))->inner)

FMI2_Export const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
FMI2_Export const char *fmi2GetVersion(void) { return fmi2Version; }

FMI2_Export fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                                          fmi2String fmuResourceLocation,
                                          const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                                          fmi2Boolean loggingOn)
{
    if (!load_inner()) {
        if (functions != NULL && functions->logger != NULL)
            functions->logger(functions->componentEnvironment, instanceName, fmi2Fatal, "shim", "%s", load_error);
        return NULL;
    }
    Shim *s = (Shim *)calloc(1, sizeof(Shim));
    if (s == NULL) return NULL;
    s->host_logger = functions ? functions->logger : NULL;
    s->host_env = functions ? functions->componentEnvironment : NULL;
    s->logging_on = loggingOn ? 1 : 0;
    s->instance_name = strdup(instanceName ? instanceName : "");
    if (functions != NULL) s->inner_callbacks = *functions;
    s->inner_callbacks.logger = shim_logger;
    s->inner_callbacks.componentEnvironment = s;
    /* pythonfmu filters by loggingOn itself: keep it on and filter here (errors always pass) */
    s->inner = api.Instantiate(instanceName, fmuType, fmuGUID, fmuResourceLocation, &s->inner_callbacks,
                               visible, fmi2True);
    if (s->inner == NULL) {
        free(s->instance_name);
        free(s);
        return NULL;
    }
    fast_acquire(s);
    return (fmi2Component)s;
}

FMI2_Export void fmi2FreeInstance(fmi2Component c)
{
    if (c == NULL) return;
    Shim *s = (Shim *)c;
    fast_free(s);
    api.FreeInstance(s->inner);
    free(s->instance_name);
    free(s);
}

/* Categories are not filtered: loggingOn switches OK-status messages on or off. */
FMI2_Export fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                                           const fmi2String categories[])
{
    (void)nCategories; (void)categories;
    ((Shim *)c)->logging_on = loggingOn ? 1 : 0;
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                                           fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    return api.SetupExperiment(INNER(c), toleranceDefined, tolerance, startTime, stopTimeDefined, stopTime);
}

FMI2_Export fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    return with_slave_status((Shim *)c, api.EnterInitializationMode(INNER(c)));
}

FMI2_Export fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    return with_slave_status((Shim *)c, api.ExitInitializationMode(INNER(c)));
}

FMI2_Export fmi2Status fmi2Terminate(fmi2Component c)
{
    return api.Terminate(INNER(c)); /* cleanup after an error should not fail again */
}

FMI2_Export fmi2Status fmi2Reset(fmi2Component c)
{
    Shim *s = (Shim *)c;
    fast_free(s);                    /* pythonfmu creates a new Python slave on reset */
    fmi2Status st = with_slave_status(s, api.Reset(s->inner));
    if (st != fmi2Fatal) fast_acquire(s);
    return st;
}

FMI2_Export fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[])
{
    Shim *s = (Shim *)c;
    struct Fast *f = s->fast;
    if (f != NULL && nvr > 0) {
        int gil = py.GILState_Ensure();
        PyObject *fn = fast_lookup(f, 0, vr, nvr);
        if (fn != NULL) {
            PyObject *list = py.Vectorcall(fn, NULL, 0, NULL);
            fmi2Status st = fmi2OK;
            if (list == NULL || py.ListSize(list) != (long)nvr) {
                if (list == NULL) st = fast_exception_locked(s, "fmi2GetReal");
                else { py.DecRef(list); py.ErrClear(); st = fmi2Fatal; }
            } else {
                for (size_t i = 0; i < nvr; i++) value[i] = py.FloatAsDouble(py.ListGetItem(list, (long)i));
                py.DecRef(list);
                if (py.ErrOccurred() != NULL) st = fast_exception_locked(s, "fmi2GetReal");
            }
            fast_end(s, f, gil);
            return st;
        }
        py.GILState_Release(gil);
    }
    return api.GetReal(s->inner, vr, nvr, value);
}
FMI2_Export fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[])
{ return api.GetInteger(INNER(c), vr, nvr, value); }
FMI2_Export fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[])
{ return api.GetBoolean(INNER(c), vr, nvr, value); }
FMI2_Export fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[])
{ return api.GetString(INNER(c), vr, nvr, value); }
FMI2_Export fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[])
{
    Shim *s = (Shim *)c;
    struct Fast *f = s->fast;
    if (f != NULL && nvr > 0) {
        size_t finite = 0;
        while (finite < nvr && isfinite(value[finite])) finite++;
        if (finite == nvr) { /* a NaN or inf goes to the slave's checked path, with its message */
            int gil = py.GILState_Ensure();
            PyObject *fn = fast_lookup(f, 1, vr, nvr);
            if (fn != NULL) {
                fmi2Status st = fmi2OK;
                PyObject *list = py.ListNew((long)nvr);
                if (list == NULL) {
                    st = fast_exception_locked(s, "fmi2SetReal");
                } else {
                    for (size_t i = 0; i < nvr; i++) py.ListSetItem(list, (long)i, py.FloatFromDouble(value[i]));
                    PyObject *r = py.Vectorcall(fn, &list, 1, NULL);
                    py.DecRef(list);
                    if (r == NULL) st = fast_exception_locked(s, "fmi2SetReal");
                    else py.DecRef(r);
                }
                fast_end(s, f, gil);
                return st;
            }
            py.GILState_Release(gil);
        }
    }
    return api.SetReal(s->inner, vr, nvr, value);
}
FMI2_Export fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[])
{ return api.SetInteger(INNER(c), vr, nvr, value); }
FMI2_Export fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[])
{ return api.SetBoolean(INNER(c), vr, nvr, value); }
FMI2_Export fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[])
{ return api.SetString(INNER(c), vr, nvr, value); }

FMI2_Export fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{ return api.GetFMUstate(INNER(c), FMUstate); }
FMI2_Export fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate)
{ return with_slave_status((Shim *)c, api.SetFMUstate(INNER(c), FMUstate)); }
FMI2_Export fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{ return api.FreeFMUstate(INNER(c), FMUstate); }
FMI2_Export fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size)
{ return api.SerializedFMUstateSize(INNER(c), FMUstate, size); }
FMI2_Export fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[], size_t size)
{ return api.SerializeFMUstate(INNER(c), FMUstate, serializedState, size); }
FMI2_Export fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size, fmi2FMUstate *FMUstate)
{ return api.DeSerializeFMUstate(INNER(c), serializedState, size, FMUstate); }

FMI2_Export fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                                    const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                                    const fmi2Real dvKnown[], fmi2Real dvUnknown[])
{ return api.GetDirectionalDerivative(INNER(c), vUnknown_ref, nUnknown, vKnown_ref, nKnown, dvKnown, dvUnknown); }
FMI2_Export fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                                   const fmi2Integer order[], const fmi2Real value[])
{ return api.SetRealInputDerivatives(INNER(c), vr, nvr, order, value); }
FMI2_Export fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                                    const fmi2Integer order[], fmi2Real value[])
{ return api.GetRealOutputDerivatives(INNER(c), vr, nvr, order, value); }

FMI2_Export fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                                  fmi2Real communicationStepSize, fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    Shim *s = (Shim *)c;
    struct Fast *f = s->fast;
    if (f != NULL) {
        int gil = py.GILState_Ensure();
        PyObject *args[2] = {py.FloatFromDouble(currentCommunicationPoint),
                             py.FloatFromDouble(communicationStepSize)};
        PyObject *r = (args[0] && args[1]) ? py.Vectorcall(f->do_step, args, 2, NULL) : NULL;
        if (args[0]) py.DecRef(args[0]);
        if (args[1]) py.DecRef(args[1]);
        int ok = 0;
        fmi2Status st = fmi2OK;
        if (r == NULL) {
            st = fast_exception_locked(s, "fmi2DoStep");
        } else {
            ok = py.IsTrue(r) == 1;
            py.DecRef(r);
        }
        fast_end(s, f, gil);
        if (st == fmi2Fatal) return st;
        f->stepped = 1;
        f->last_successful_time = currentCommunicationPoint + (ok ? communicationStepSize : 0.0);
        return ok ? fmi2OK : with_slave_status(s, fmi2Discard); /* pythonfmu: False -> discard */
    }
    fmi2Status st = api.DoStep(INNER(c), currentCommunicationPoint, communicationStepSize,
                               noSetFMUStatePriorToCurrentPoint);
    if (st == fmi2OK) return st; /* no extra call when all went well */
    return with_slave_status(s, st);
}

FMI2_Export fmi2Status fmi2CancelStep(fmi2Component c) { return api.CancelStep(INNER(c)); }
FMI2_Export fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{ return api.GetStatus(INNER(c), s, value); }
FMI2_Export fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    struct Fast *f = ((Shim *)c)->fast;
    if (f != NULL && f->stepped && s == fmi2LastSuccessfulTime && value != NULL) {
        *value = f->last_successful_time; /* steps taken by the fast path bypass pythonfmu's count */
        return fmi2OK;
    }
    return api.GetRealStatus(INNER(c), s, value);
}
FMI2_Export fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{ return api.GetIntegerStatus(INNER(c), s, value); }
FMI2_Export fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{ return api.GetBooleanStatus(INNER(c), s, value); }
FMI2_Export fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{ return api.GetStringStatus(INNER(c), s, value); }
