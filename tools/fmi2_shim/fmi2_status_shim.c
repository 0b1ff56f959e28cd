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
 *  - keeps each instance's FMI 2.0 co-simulation state and refuses, with fmi2Error and a message,
 *    the calls the standard's state table does not allow, unknown value references and sets
 *    of variables the current state does not let a host set (see "State machine" below);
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
    int mode;           /* state of the FMI 2.0 state machine (M_*, "State machine" below) */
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
 * FMI 2.0 co-simulation state machine
 *
 * pythonfmu 0.7 checks no call order: fmi2DoStep before initialization ran the model on its
 * start values, fmi2SetReal after fmi2Terminate went through, an unknown value reference made
 * the Python slave raise (fmi2Fatal, a dead instance).  The shim keeps the state of each
 * instance (FMI 2.0.4, section 4.2.4: the table of the functions allowed per state) and
 * refuses a call the table does not allow with fmi2Error and a message
 *     "<instance>: fmi2DoStep is not allowed in state Instantiated (only in StepComplete)";
 * as any fmi2Error, this puts the instance into the state Error (fmi2Reset, fmi2SetFMUstate,
 * fmi2FreeInstance and the getters remain).  Variables are checked against the FMU's own
 * modelDescription.xml (read once, next to binaries/): an unknown value reference of the type
 * of the call, and a set the standard forbids in the current state (section 4.2.4: in
 * Instantiated variables with initial exact/approx and inputs, in Initialization Mode initial
 * exact and inputs, in StepComplete inputs and tunable parameters; never constants, outputs or
 * calculated parameters) are fmi2Error with the variable's name.  So are NULL arrays with
 * nvr > 0, a step size that is not finite and > 0, and an FMU state that is not one of this
 * FMU's.  Exceptions, all on the side of the host's safety: fmi2FreeInstance is always
 * accepted (a host must be able to release an instance, also after fmi2Fatal); fmi2Terminate
 * in the state Error, which hosts call to clean up after a failed call (fmpy users, libcosim's
 * destructors), does nothing and answers fmi2Warning with a message instead of a second
 * fmi2Error; functions pythonfmu does not support (fmi2GetStatus, directional derivatives, ...)
 * answer fmi2Error in the states where the standard lists them without changing the state.
 *
 * FMU states are wrapped (ShimState: pythonfmu's state and the instance state at
 * fmi2GetFMUstate, restored by fmi2SetFMUstate); a serialized state starts with a text line
 * "EBS1 <instance state> <payload length> <FNV-1a 64 checksum>" before pythonfmu's JSON, so a
 * truncated or corrupted buffer is fmi2Error at fmi2DeSerializeFMUstate instead of a JSON
 * exception inside pythonfmu (fmi2Fatal) or, worse, a changed digit restored silently.
 * ------------------------------------------------------------------------------------------ */
enum {
    M_INSTANTIATED = 1, M_INIT = 2, M_STEP_COMPLETE = 4, M_STEP_FAILED = 8, M_STEP_CANCELED = 16,
    M_TERMINATED = 32, M_ERROR = 64, M_FATAL = 128
};
#define MASK_ALIVE (M_INSTANTIATED | M_INIT | M_STEP_COMPLETE | M_STEP_FAILED | M_STEP_CANCELED | \
                    M_TERMINATED | M_ERROR)
#define MASK_STATE MASK_ALIVE          /* fmi2Reset, fmi2Get/Set/Free/(De)SerializeFMUstate */
#define MASK_DEBUG MASK_ALIVE
#define MASK_SETUP M_INSTANTIATED
#define MASK_ENTER M_INSTANTIATED
#define MASK_EXIT M_INIT
#define MASK_TERMINATE (M_STEP_COMPLETE | M_STEP_FAILED)
#define MASK_GET (M_INIT | M_STEP_COMPLETE | M_STEP_FAILED | M_STEP_CANCELED | M_TERMINATED | M_ERROR)
#define MASK_SET (M_INSTANTIATED | M_INIT | M_STEP_COMPLETE)
#define MASK_DIRECTIONAL MASK_GET
#define MASK_INPUT_DERIVATIVES MASK_SET
#define MASK_OUTPUT_DERIVATIVES (M_STEP_COMPLETE | M_STEP_FAILED | M_STEP_CANCELED | M_TERMINATED | M_ERROR)
#define MASK_DOSTEP M_STEP_COMPLETE
#define MASK_CANCEL 0                  /* StepInProgress: fmi2DoStep never returns fmi2Pending */
#define MASK_STATUS (M_STEP_COMPLETE | M_STEP_FAILED | M_TERMINATED)

static const char *const mode_names[] = {"Instantiated", "InitializationMode", "StepComplete", "StepFailed",
                                         "StepCanceled", "Terminated", "Error", "Fatal"};

static const char *mode_name(int mode)
{
    for (int i = 0; i < 8; i++) if (mode == (1 << i)) return mode_names[i];
    return "?";
}

static void shim_error(Shim *s, const char *format, ...)
{
    char message[SHIM_MSG_MAX];
    int n = snprintf(message, sizeof message, "%s: ", s->instance_name);
    if (n < 0 || (size_t)n >= sizeof message) n = 0;
    va_list args;
    va_start(args, format);
    vsnprintf(message + n, sizeof message - (size_t)n, format, args);
    va_end(args);
    shim_logger(s, s->instance_name, fmi2Error, "logStatusError", "%s", message);
}

/* The call may run in this state; otherwise fmi2Error (the caller returns it), message, Error. */
static int allowed(Shim *s, const char *function, int mask)
{
    if (s->mode & mask) return 1;
    char list[256] = "";
    size_t n = 0;
    for (int i = 0; i < 8; i++) {
        if (mask & (1 << i))
            n += (size_t)snprintf(list + n, sizeof list - n, "%s%s", n ? ", " : "", mode_names[i]);
    }
    shim_error(s, "%s is not allowed in state %s (only in %s)", function, mode_name(s->mode),
               mask ? list : "StepInProgress, which this FMU never enters: fmi2DoStep is synchronous");
    if (s->mode != M_FATAL) s->mode = M_ERROR;
    return 0;
}

/* The state after a call that returned st: fmi2Error -> Error, fmi2Fatal -> Fatal. */
static fmi2Status track(Shim *s, fmi2Status st)
{
    if (st == fmi2Fatal) s->mode = M_FATAL;
    else if (st == fmi2Error && s->mode != M_FATAL) s->mode = M_ERROR;
    return st;
}

static fmi2Status refuse(Shim *s, const char *format, ...)
{
    char message[SHIM_MSG_MAX];
    va_list args;
    va_start(args, format);
    vsnprintf(message, sizeof message, format, args);
    va_end(args);
    shim_error(s, "%s", message);
    return track(s, fmi2Error);
}

/* ---- the FMU's variables, from its modelDescription.xml ---- */
enum { T_REAL, T_INTEGER, T_BOOLEAN, T_STRING, T_COUNT };
static const char *const type_names[T_COUNT] = {"Real", "Integer", "Boolean", "String"};
enum { V_SET_INSTANTIATED = 1, V_SET_INIT = 2, V_SET_STEP = 4 };

typedef struct {
    fmi2ValueReference vr;
    unsigned char settable;       /* V_SET_* */
    char *name, *causality, *variability;
} Variable;

typedef struct {
    Variable *vars;
    size_t n;
    int *index;                   /* vr -> position in vars, -1: none; NULL: search */
    fmi2ValueReference max_vr;
} VariableTable;

static VariableTable tables[T_COUNT];
static int tables_loaded = 0;     /* 1: read, -1: could not be read (no variable checks) */
static char model_guid[128] = "";
static char md_path[PATH_MAX] = "";

/* attribute value of `name` in the start tag [tag, end), unescaped minimally; NULL if absent */
static char *xml_attribute(const char *tag, const char *end, const char *name)
{
    size_t len = strlen(name);
    for (const char *p = tag + 1; p + len + 2 < end; p++) {
        if ((p[-1] == ' ' || p[-1] == '\t' || p[-1] == '\n' || p[-1] == '\r') && strncmp(p, name, len) == 0 &&
            p[len] == '=' && (p[len + 1] == '"' || p[len + 1] == '\'')) {
            const char quote = p[len + 1];
            const char *v = p + len + 2, *q = v;
            while (q < end && *q != quote) q++;
            char *out = (char *)malloc((size_t)(q - v) + 1);
            if (out == NULL) return NULL;
            size_t j = 0;
            for (const char *r = v; r < q; r++) {
                if (*r == '&') {
                    static const char *const ent[][2] = {{"&lt;", "<"}, {"&gt;", ">"}, {"&amp;", "&"},
                                                         {"&quot;", "\""}, {"&apos;", "'"}};
                    int done = 0;
                    for (int k = 0; k < 5 && !done; k++) {
                        size_t el = strlen(ent[k][0]);
                        if ((size_t)(q - r) >= el && strncmp(r, ent[k][0], el) == 0) {
                            out[j++] = ent[k][1][0]; r += el - 1; done = 1;
                        }
                    }
                    if (!done) out[j++] = *r;
                } else {
                    out[j++] = *r;
                }
            }
            out[j] = '\0';
            return out;
        }
    }
    return NULL;
}

static int table_add(VariableTable *t, fmi2ValueReference vr, unsigned char settable, char *name,
                     char *causality, char *variability)
{
    Variable *grown = (Variable *)realloc(t->vars, (t->n + 1) * sizeof *grown);
    if (grown == NULL) return 0;
    t->vars = grown;
    t->vars[t->n++] = (Variable){vr, settable, name, causality, variability};
    if (vr > t->max_vr) t->max_vr = vr;
    return 1;
}

static int read_variables_locked(void)
{
    FILE *f = fopen(md_path, "rb");
    if (f == NULL) return -1;
    fseek(f, 0, SEEK_END);
    long size = ftell(f);
    fseek(f, 0, SEEK_SET);
    if (size <= 0 || size > (64L << 20)) { fclose(f); return -1; }
    char *xml = (char *)malloc((size_t)size + 1);
    if (xml == NULL || fread(xml, 1, (size_t)size, f) != (size_t)size) { fclose(f); free(xml); return -1; }
    fclose(f);
    xml[size] = '\0';
    const char *root = strstr(xml, "<fmiModelDescription");
    if (root != NULL) {
        const char *root_end = strchr(root, '>');
        char *guid = root_end ? xml_attribute(root, root_end, "guid") : NULL;
        if (guid != NULL) { snprintf(model_guid, sizeof model_guid, "%s", guid); free(guid); }
    }
    for (const char *p = strstr(xml, "<ScalarVariable"); p != NULL; p = strstr(p + 1, "<ScalarVariable")) {
        const char *end = strchr(p, '>');
        if (end == NULL) break;
        const char *child = strchr(end, '<');
        int type = -1;
        if (child != NULL) {
            if (strncmp(child, "<Real", 5) == 0) type = T_REAL;
            else if (strncmp(child, "<Integer", 8) == 0 || strncmp(child, "<Enumeration", 12) == 0) type = T_INTEGER;
            else if (strncmp(child, "<Boolean", 8) == 0) type = T_BOOLEAN;
            else if (strncmp(child, "<String", 7) == 0) type = T_STRING;
        }
        char *vr_text = xml_attribute(p, end, "valueReference");
        if (type < 0 || vr_text == NULL) { free(vr_text); continue; }
        fmi2ValueReference vr = (fmi2ValueReference)strtoul(vr_text, NULL, 10);
        free(vr_text);
        char *name = xml_attribute(p, end, "name");
        char *causality = xml_attribute(p, end, "causality");
        char *variability = xml_attribute(p, end, "variability");
        char *initial = xml_attribute(p, end, "initial");
        const char *c = causality ? causality : "local";
        const char *v = variability ? variability : "continuous";
        const char *i = initial;
        if (i == NULL) { /* FMI 2.0 default of initial (section 2.2.7) */
            if (strcmp(c, "parameter") == 0 || strcmp(v, "constant") == 0) i = "exact";
            else if (strcmp(c, "input") == 0 || strcmp(c, "independent") == 0) i = "";
            else i = "calculated";
        }
        unsigned char settable = 0;
        int input = strcmp(c, "input") == 0;
        if (strcmp(v, "constant") != 0 && strcmp(c, "independent") != 0) {
            if (input || strcmp(i, "exact") == 0 || strcmp(i, "approx") == 0) settable |= V_SET_INSTANTIATED;
            if (input || strcmp(i, "exact") == 0) settable |= V_SET_INIT;
            if (input || (strcmp(c, "parameter") == 0 && strcmp(v, "tunable") == 0)) settable |= V_SET_STEP;
        }
        free(initial);
        if (!table_add(&tables[type], vr, settable, name ? name : strdup("?"),
                       causality ? causality : strdup("local"), variability ? variability : strdup("continuous"))) {
            free(xml);
            return -1;
        }
    }
    free(xml);
    for (int t = 0; t < T_COUNT; t++) {
        VariableTable *tab = &tables[t];
        if (tab->n == 0 || tab->max_vr >= (1u << 20)) continue;   /* sparse: linear search */
        tab->index = (int *)malloc(((size_t)tab->max_vr + 1) * sizeof(int));
        if (tab->index == NULL) continue;
        for (size_t k = 0; k <= tab->max_vr; k++) tab->index[k] = -1;
        for (size_t k = 0; k < tab->n; k++) tab->index[tab->vars[k].vr] = (int)k;
    }
    return 1;
}

static const Variable *find_variable(int type, fmi2ValueReference vr)
{
    const VariableTable *t = &tables[type];
    if (t->index != NULL) return vr <= t->max_vr && t->index[vr] >= 0 ? &t->vars[t->index[vr]] : NULL;
    for (size_t k = 0; k < t->n; k++) if (t->vars[k].vr == vr) return &t->vars[k];
    return NULL;
}

/* Arrays present, value references known for this type and, for a set, settable now. */
static int variables_ok(Shim *s, const char *function, int type, const fmi2ValueReference vr[], size_t nvr,
                        const void *value, int set)
{
    if (nvr == 0) return 1;
    if (vr == NULL || value == NULL) {
        refuse(s, "%s: %s is NULL with nvr = %zu", function, vr == NULL ? "vr[]" : "value[]", nvr);
        return 0;
    }
    if (tables_loaded != 1) return 1;
    int need = s->mode == M_INSTANTIATED ? V_SET_INSTANTIATED : s->mode == M_INIT ? V_SET_INIT : V_SET_STEP;
    for (size_t k = 0; k < nvr; k++) {
        const Variable *v = find_variable(type, vr[k]);
        if (v == NULL) {
            refuse(s, "%s: unknown value reference %u (vr[%zu]): no %s variable has it", function,
                   (unsigned)vr[k], k, type_names[type]);
            return 0;
        }
        if (set && !(v->settable & need)) {
            refuse(s, "%s: %s (value reference %u, causality %s, variability %s) cannot be set in state %s",
                   function, v->name, (unsigned)vr[k], v->causality, v->variability, mode_name(s->mode));
            return 0;
        }
        if (set && type == T_STRING && ((const fmi2String *)value)[k] == NULL) {
            refuse(s, "%s: value[%zu] of %s is NULL", function, k, v->name);
            return 0;
        }
    }
    return 1;
}

/* ---- FMU states ---- */
#define STATE_MAGIC 0x45425354u          /* live ShimState */
#define SERIAL_MAGIC "EBS1"
#define FNV_OFFSET 1469598103934665603ull

typedef struct {
    unsigned magic;
    int mode;                            /* instance state at fmi2GetFMUstate */
    fmi2FMUstate inner;                  /* pythonfmu's state */
} ShimState;

static ShimState *shim_state(Shim *s, const char *function, fmi2FMUstate state)
{
    ShimState *w = (ShimState *)state;
    if (w == NULL || w->magic != STATE_MAGIC) {
        refuse(s, "%s: FMUstate %s", function, w == NULL ? "is NULL" : "is not a state of this FMU (or was freed)");
        return NULL;
    }
    return w;
}

/* Once per process: the variables of <fmu>/modelDescription.xml, the FMU this shim is in
   (<fmu>/binaries/linux64/<modelIdentifier>.so). */
static void load_variables(void)
{
    pthread_mutex_lock(&load_mutex);
    if (tables_loaded == 0) {
        Dl_info info;
        tables_loaded = -1;
        char real[PATH_MAX];            /* dli_fname is as the host spelled it, maybe relative */
        if (dladdr((void *)&load_variables, &info) != 0 && info.dli_fname != NULL &&
            realpath(info.dli_fname, real) != NULL) {
            snprintf(md_path, sizeof md_path, "%s", real);
            int up = 0;
            for (; up < 3; up++) {
                char *slash = strrchr(md_path, '/');
                if (slash == NULL) break;
                *slash = '\0';
            }
            size_t n = strlen(md_path);
            if (up == 3 && n + 22 < sizeof md_path) {
                memcpy(md_path + n, "/modelDescription.xml", 22);
                tables_loaded = read_variables_locked();
            }
        }
    }
    pthread_mutex_unlock(&load_mutex);
}

static unsigned long long fnv1a64(unsigned long long h, const unsigned char *p, size_t n)
{
    for (size_t k = 0; k < n; k++) { h ^= p[k]; h *= 1099511628211ull; }
    return h;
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

/* No instance: nothing to log to. */
#define NEED_INSTANCE(c) do { if ((c) == NULL) return fmi2Error; } while (0)

FMI2_Export const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
FMI2_Export const char *fmi2GetVersion(void) { return fmi2Version; }

static void instantiate_error(const fmi2CallbackFunctions *functions, fmi2String instanceName, const char *message)
{
    if (functions != NULL && functions->logger != NULL)
        functions->logger(functions->componentEnvironment, instanceName ? instanceName : "", fmi2Error,
                          "logStatusError", "%s", message);
}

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
    load_variables();
    char message[SHIM_MSG_MAX];
    if (instanceName == NULL || instanceName[0] == '\0') {
        instantiate_error(functions, instanceName, "fmi2Instantiate: instanceName must be a non-empty string");
        return NULL;
    }
    if (fmuType != fmi2CoSimulation) {
        snprintf(message, sizeof message, "%s: fmi2Instantiate: fmuType %d is not fmi2CoSimulation (%d): "
                 "this FMU has no model exchange interface", instanceName, (int)fmuType, (int)fmi2CoSimulation);
        instantiate_error(functions, instanceName, message);
        return NULL;
    }
    if (fmuGUID == NULL || (model_guid[0] != '\0' && strcmp(fmuGUID, model_guid) != 0)) {
        snprintf(message, sizeof message, "%s: fmi2Instantiate: GUID %s is not this FMU's %s", instanceName,
                 fmuGUID ? fmuGUID : "NULL", model_guid);
        instantiate_error(functions, instanceName, message);
        return NULL;
    }
    if (fmuResourceLocation == NULL) {
        snprintf(message, sizeof message, "%s: fmi2Instantiate: fmuResourceLocation is NULL", instanceName);
        instantiate_error(functions, instanceName, message);
        return NULL;
    }
    Shim *s = (Shim *)calloc(1, sizeof(Shim));
    if (s == NULL) return NULL;
    s->host_logger = functions ? functions->logger : NULL;
    s->host_env = functions ? functions->componentEnvironment : NULL;
    s->logging_on = loggingOn ? 1 : 0;
    s->instance_name = strdup(instanceName);
    s->mode = M_INSTANTIATED;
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

/* Accepted in every state (the standard excludes StepInProgress, never entered, and Fatal). */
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
    NEED_INSTANCE(c);
    Shim *s = (Shim *)c;
    if (!allowed(s, "fmi2SetDebugLogging", MASK_DEBUG)) return fmi2Error;
    if (nCategories > 0 && categories == NULL)
        return refuse(s, "fmi2SetDebugLogging: categories[] is NULL with nCategories = %zu", nCategories);
    s->logging_on = loggingOn ? 1 : 0;
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                                           fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    NEED_INSTANCE(c);
    Shim *s = (Shim *)c;
    if (!allowed(s, "fmi2SetupExperiment", MASK_SETUP)) return fmi2Error;
    if (!isfinite(startTime) || (stopTimeDefined && !(stopTime >= startTime)))
        return refuse(s, "fmi2SetupExperiment: startTime %g s must be finite and stopTime %g s (defined: %d) "
                      ">= startTime", startTime, stopTime, (int)stopTimeDefined);
    return track(s, api.SetupExperiment(s->inner, toleranceDefined, tolerance, startTime, stopTimeDefined, stopTime));
}

FMI2_Export fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    NEED_INSTANCE(c);
    Shim *s = (Shim *)c;
    if (!allowed(s, "fmi2EnterInitializationMode", MASK_ENTER)) return fmi2Error;
    fmi2Status st = track(s, with_slave_status(s, api.EnterInitializationMode(s->inner)));
    if (st <= fmi2Warning) s->mode = M_INIT;
    return st;
}

FMI2_Export fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    NEED_INSTANCE(c);
    Shim *s = (Shim *)c;
    if (!allowed(s, "fmi2ExitInitializationMode", MASK_EXIT)) return fmi2Error;
    fmi2Status st = track(s, with_slave_status(s, api.ExitInitializationMode(s->inner)));
    if (st <= fmi2Warning) s->mode = M_STEP_COMPLETE;
    return st;
}

FMI2_Export fmi2Status fmi2Terminate(fmi2Component c)
{
    NEED_INSTANCE(c);
    Shim *s = (Shim *)c;
    if (s->mode == M_ERROR) {      /* hosts clean up after an error this way: tolerated, see above */
        char message[SHIM_MSG_MAX];
        snprintf(message, sizeof message, "%s: fmi2Terminate in state Error does nothing: the instance "
                 "stays in Error (fmi2Reset, fmi2SetFMUstate or fmi2FreeInstance it)", s->instance_name);
        shim_logger(s, s->instance_name, fmi2Warning, "logStatusWarning", "%s", message);
        return fmi2Warning;
    }
    if (!allowed(s, "fmi2Terminate", MASK_TERMINATE)) return fmi2Error;
    fmi2Status st = track(s, api.Terminate(s->inner));
    if (st <= fmi2Warning) s->mode = M_TERMINATED;
    return st;
}

FMI2_Export fmi2Status fmi2Reset(fmi2Component c)
{
    NEED_INSTANCE(c);
    Shim *s = (Shim *)c;
    if (!allowed(s, "fmi2Reset", MASK_STATE)) return fmi2Error;
    fast_free(s);                    /* pythonfmu creates a new Python slave on reset */
    fmi2Status st = track(s, with_slave_status(s, api.Reset(s->inner)));
    if (st != fmi2Fatal) fast_acquire(s);
    if (st <= fmi2Warning) s->mode = M_INSTANTIATED;
    return st;
}

#define GETTER_CHECKS(name, type)                                                   \
    NEED_INSTANCE(c);                                                               \
    Shim *s = (Shim *)c;                                                            \
    if (!allowed(s, name, MASK_GET)) return fmi2Error;                              \
    if (!variables_ok(s, name, type, vr, nvr, value, 0)) return fmi2Error
#define SETTER_CHECKS(name, type)                                                   \
    NEED_INSTANCE(c);                                                               \
    Shim *s = (Shim *)c;                                                            \
    if (!allowed(s, name, MASK_SET)) return fmi2Error;                              \
    if (!variables_ok(s, name, type, vr, nvr, value, 1)) return fmi2Error

FMI2_Export fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[])
{
    GETTER_CHECKS("fmi2GetReal", T_REAL);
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
            return track(s, st);
        }
        py.GILState_Release(gil);
    }
    return track(s, api.GetReal(s->inner, vr, nvr, value));
}
FMI2_Export fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[])
{
    GETTER_CHECKS("fmi2GetInteger", T_INTEGER);
    return track(s, api.GetInteger(s->inner, vr, nvr, value));
}
FMI2_Export fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[])
{
    GETTER_CHECKS("fmi2GetBoolean", T_BOOLEAN);
    return track(s, api.GetBoolean(s->inner, vr, nvr, value));
}
FMI2_Export fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[])
{
    GETTER_CHECKS("fmi2GetString", T_STRING);
    return track(s, api.GetString(s->inner, vr, nvr, value));
}
FMI2_Export fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[])
{
    SETTER_CHECKS("fmi2SetReal", T_REAL);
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
                return track(s, st);
            }
            py.GILState_Release(gil);
        }
    }
    return track(s, api.SetReal(s->inner, vr, nvr, value));
}
FMI2_Export fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[])
{
    SETTER_CHECKS("fmi2SetInteger", T_INTEGER);
    return track(s, api.SetInteger(s->inner, vr, nvr, value));
}
FMI2_Export fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[])
{
    SETTER_CHECKS("fmi2SetBoolean", T_BOOLEAN);
    return track(s, api.SetBoolean(s->inner, vr, nvr, value));
}
FMI2_Export fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[])
{
    SETTER_CHECKS("fmi2SetString", T_STRING);
    return track(s, api.SetString(s->inner, vr, nvr, value));
}

#define STATE_CHECKS(name)                                                          \
    NEED_INSTANCE(c);                                                               \
    Shim *s = (Shim *)c;                                                            \
    if (!allowed(s, name, MASK_STATE)) return fmi2Error

FMI2_Export fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    STATE_CHECKS("fmi2GetFMUstate");
    if (FMUstate == NULL) return refuse(s, "fmi2GetFMUstate: FMUstate is NULL");
    ShimState *w = NULL;
    if (*FMUstate != NULL && (w = shim_state(s, "fmi2GetFMUstate", *FMUstate)) == NULL) return fmi2Error;
    int mode = s->mode;
    fmi2FMUstate inner = w ? w->inner : NULL;
    fmi2Status st = track(s, api.GetFMUstate(s->inner, &inner));
    if (st > fmi2Warning) return st;
    if (w == NULL) {
        w = (ShimState *)calloc(1, sizeof *w);
        if (w == NULL) { api.FreeFMUstate(s->inner, &inner); return refuse(s, "fmi2GetFMUstate: out of memory"); }
        w->magic = STATE_MAGIC;
    }
    w->inner = inner;
    w->mode = mode;
    *FMUstate = (fmi2FMUstate)w;
    return st;
}
FMI2_Export fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate)
{
    STATE_CHECKS("fmi2SetFMUstate");
    ShimState *w = shim_state(s, "fmi2SetFMUstate", FMUstate);
    if (w == NULL) return fmi2Error;
    fmi2Status st = api.SetFMUstate(s->inner, w->inner);
    /* a state taken in Error holds the slave's fmi_status 3: the restore itself succeeded */
    st = track(s, w->mode == M_ERROR ? st : with_slave_status(s, st));
    if (st <= fmi2Warning) s->mode = w->mode;
    return st;
}
FMI2_Export fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    STATE_CHECKS("fmi2FreeFMUstate");
    if (FMUstate == NULL) return refuse(s, "fmi2FreeFMUstate: FMUstate is NULL");
    if (*FMUstate == NULL) return fmi2OK;             /* the standard: a NULL state is ignored */
    ShimState *w = shim_state(s, "fmi2FreeFMUstate", *FMUstate);
    if (w == NULL) return fmi2Error;
    fmi2Status st = track(s, api.FreeFMUstate(s->inner, &w->inner));
    w->magic = 0;
    free(w);
    *FMUstate = NULL;
    return st;
}
/* The serialized state: a text line "EBS1 <instance state> <payload bytes> <FNV-1a 64 of the
   line's start and the payload, 16 hex digits>\n", then pythonfmu's payload (JSON). */
static int serial_header(char *out, size_t cap, int mode, size_t n, const unsigned char *payload)
{
    char start[64];
    int k = snprintf(start, sizeof start, SERIAL_MAGIC " %d %zu ", mode, n);
    unsigned long long sum = payload == NULL ? 0 :  /* NULL: only the length is wanted */
        fnv1a64(fnv1a64(FNV_OFFSET, (const unsigned char *)start, (size_t)k), payload, n);
    return snprintf(out, cap, "%s%016llx\n", start, sum);
}

FMI2_Export fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size)
{
    STATE_CHECKS("fmi2SerializedFMUstateSize");
    ShimState *w = shim_state(s, "fmi2SerializedFMUstateSize", FMUstate);
    if (w == NULL) return fmi2Error;
    if (size == NULL) return refuse(s, "fmi2SerializedFMUstateSize: size is NULL");
    size_t n = 0;
    fmi2Status st = track(s, api.SerializedFMUstateSize(s->inner, w->inner, &n));
    if (st <= fmi2Warning) *size = n + (size_t)serial_header(NULL, 0, w->mode, n, NULL);
    return st;
}
FMI2_Export fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[], size_t size)
{
    STATE_CHECKS("fmi2SerializeFMUstate");
    ShimState *w = shim_state(s, "fmi2SerializeFMUstate", FMUstate);
    if (w == NULL) return fmi2Error;
    if (serializedState == NULL) return refuse(s, "fmi2SerializeFMUstate: serializedState is NULL");
    size_t n = 0;
    fmi2Status st = track(s, api.SerializedFMUstateSize(s->inner, w->inner, &n));
    if (st > fmi2Warning) return st;
    size_t header = (size_t)serial_header(NULL, 0, w->mode, n, NULL);
    if (size != n + header)
        return refuse(s, "fmi2SerializeFMUstate: size is %zu bytes, fmi2SerializedFMUstateSize gave %zu", size,
                      n + header);
    unsigned char *out = (unsigned char *)serializedState;
    st = track(s, api.SerializeFMUstate(s->inner, w->inner, serializedState + header, n));
    if (st > fmi2Warning) return st;
    char line[96];
    serial_header(line, sizeof line, w->mode, n, out + header);
    memcpy(out, line, header);                /* without snprintf's '\0' */
    return st;
}
FMI2_Export fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size, fmi2FMUstate *FMUstate)
{
    STATE_CHECKS("fmi2DeSerializeFMUstate");
    if (serializedState == NULL || FMUstate == NULL)
        return refuse(s, "fmi2DeSerializeFMUstate: %s is NULL", serializedState ? "FMUstate" : "serializedState");
    const unsigned char *in = (const unsigned char *)serializedState;
    const unsigned char *eol = size >= 5 ? memchr(in, '\n', size < 80 ? size : 80) : NULL;
    if (eol == NULL || memcmp(in, SERIAL_MAGIC " ", 5) != 0)
        return refuse(s, "fmi2DeSerializeFMUstate: %zu bytes without the header line " SERIAL_MAGIC
                      " of this FMU's serialized states", size);
    size_t header = (size_t)(eol - in) + 1, n = size - header;
    char given[96], expected[96];
    memcpy(given, in, header);
    given[header] = '\0';
    int mode = 0;
    if (sscanf(given + 5, "%d", &mode) != 1 || (mode & MASK_ALIVE) == 0 || (mode & (mode - 1)) != 0 ||
        serial_header(expected, sizeof expected, mode, n, in + header) != (int)header || strcmp(given, expected) != 0)
        return refuse(s, "fmi2DeSerializeFMUstate: the serialized state is corrupted (%zu bytes: payload "
                      "length, checksum or instance state do not match its header line)", size);
    ShimState *w = NULL;
    if (*FMUstate != NULL && (w = shim_state(s, "fmi2DeSerializeFMUstate", *FMUstate)) == NULL) return fmi2Error;
    fmi2FMUstate inner = w ? w->inner : NULL;
    fmi2Status st = track(s, api.DeSerializeFMUstate(s->inner, serializedState + header, n, &inner));
    if (st > fmi2Warning) return st;
    if (w == NULL) {
        w = (ShimState *)calloc(1, sizeof *w);
        if (w == NULL) { api.FreeFMUstate(s->inner, &inner); return refuse(s, "fmi2DeSerializeFMUstate: out of memory"); }
        w->magic = STATE_MAGIC;
    }
    w->inner = inner;
    w->mode = mode;
    *FMUstate = (fmi2FMUstate)w;
    return st;
}

/* Not supported by pythonfmu (it answers fmi2Error with a message): checked for the state, and
   the answer does not change the state. */
FMI2_Export fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                                    const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                                    const fmi2Real dvKnown[], fmi2Real dvUnknown[])
{
    NEED_INSTANCE(c);
    if (!allowed((Shim *)c, "fmi2GetDirectionalDerivative", MASK_DIRECTIONAL)) return fmi2Error;
    return api.GetDirectionalDerivative(INNER(c), vUnknown_ref, nUnknown, vKnown_ref, nKnown, dvKnown, dvUnknown);
}
FMI2_Export fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                                   const fmi2Integer order[], const fmi2Real value[])
{
    NEED_INSTANCE(c);
    if (!allowed((Shim *)c, "fmi2SetRealInputDerivatives", MASK_INPUT_DERIVATIVES)) return fmi2Error;
    return api.SetRealInputDerivatives(INNER(c), vr, nvr, order, value);
}
FMI2_Export fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                                    const fmi2Integer order[], fmi2Real value[])
{
    NEED_INSTANCE(c);
    if (!allowed((Shim *)c, "fmi2GetRealOutputDerivatives", MASK_OUTPUT_DERIVATIVES)) return fmi2Error;
    return api.GetRealOutputDerivatives(INNER(c), vr, nvr, order, value);
}

static fmi2Status do_step(Shim *s, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                          fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    fmi2Component c = (fmi2Component)s;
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

FMI2_Export fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                                  fmi2Real communicationStepSize, fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    NEED_INSTANCE(c);
    Shim *s = (Shim *)c;
    if (!allowed(s, "fmi2DoStep", MASK_DOSTEP)) return fmi2Error;
    if (!isfinite(currentCommunicationPoint) || !isfinite(communicationStepSize) || !(communicationStepSize > 0.0))
        return refuse(s, "fmi2DoStep: currentCommunicationPoint %g s must be finite and communicationStepSize "
                      "%g s finite and > 0", currentCommunicationPoint, communicationStepSize);
    fmi2Status st = track(s, do_step(s, currentCommunicationPoint, communicationStepSize,
                                     noSetFMUStatePriorToCurrentPoint));
    if (st <= fmi2Warning) s->mode = M_STEP_COMPLETE;
    else if (st == fmi2Discard) s->mode = M_STEP_FAILED;
    return st;
}

FMI2_Export fmi2Status fmi2CancelStep(fmi2Component c)
{
    NEED_INSTANCE(c);
    allowed((Shim *)c, "fmi2CancelStep", MASK_CANCEL);
    return fmi2Error;
}

#define STATUS_CHECKS(name)                                                         \
    NEED_INSTANCE(c);                                                               \
    if (!allowed((Shim *)c, name, MASK_STATUS)) return fmi2Error;                   \
    if (value == NULL) { shim_error((Shim *)c, name ": value is NULL"); return fmi2Error; }

FMI2_Export fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{
    STATUS_CHECKS("fmi2GetStatus");
    return api.GetStatus(INNER(c), s, value);
}
FMI2_Export fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    STATUS_CHECKS("fmi2GetRealStatus");
    if (s != fmi2LastSuccessfulTime) {   /* pythonfmu answers fmi2Discard without a message */
        shim_error((Shim *)c, "fmi2GetRealStatus: status kind %d is not a Real status (only "
                   "fmi2LastSuccessfulTime = %d)", (int)s, (int)fmi2LastSuccessfulTime);
        return fmi2Error;
    }
    struct Fast *f = ((Shim *)c)->fast;
    if (f != NULL && f->stepped && s == fmi2LastSuccessfulTime) {
        *value = f->last_successful_time; /* steps taken by the fast path bypass pythonfmu's count */
        return fmi2OK;
    }
    return api.GetRealStatus(INNER(c), s, value);
}
FMI2_Export fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{
    STATUS_CHECKS("fmi2GetIntegerStatus");
    return api.GetIntegerStatus(INNER(c), s, value);
}
FMI2_Export fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    STATUS_CHECKS("fmi2GetBooleanStatus");
    return api.GetBooleanStatus(INNER(c), s, value);
}
FMI2_Export fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{
    STATUS_CHECKS("fmi2GetStringStatus");
    return api.GetStringStatus(INNER(c), s, value);
}
