/* A small FMI 2.0 co-simulation FMU written by hand in C, for testing the master against an FMU
 * that the project's export layer did not make. It integrates its input, y' = k u (mode
 * "integrate") or follows it, y = k u (mode "follow"), counts its steps, and says whether y is
 * positive; it echoes a String input. It allocates through the master's memory callbacks, logs
 * printf-style messages with arguments, and can save, restore and serialize its state.
 *
 * For the master's error paths, the instance name chooses a failure: "fail:FUNCTION:STATUS"
 * makes FUNCTION (fmi2DoStep, say) return STATUS (2 Discard, 3 Error, 4 Fatal, 5 Pending), and
 * "end:T" ends the simulation at time T (fmi2DoStep then discards, fmi2Terminated true, the last
 * successful time T), as an FMU with nothing left to compute does. */
#include <stdarg.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>

typedef void *fmi2Component;
typedef void *fmi2ComponentEnvironment;
typedef void *fmi2FMUstate;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Integer;
typedef int fmi2Boolean;
typedef char fmi2Char;
typedef const fmi2Char *fmi2String;
typedef char fmi2Byte;
typedef enum { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending } fmi2Status;
typedef enum { fmi2ModelExchange, fmi2CoSimulation } fmi2Type;
typedef int fmi2StatusKind;
typedef struct {
    void (*logger)(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...);
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(fmi2ComponentEnvironment, fmi2Status);
    fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;

#define EXPORT __attribute__((visibility("default")))
#define GUID "{8c4e810f-3df3-4a00-8276-176fa3c9f000}"

enum { VR_U, VR_Y, VR_K, VR_STEPS, VR_POSITIVE, VR_MODE, VR_LABEL, VR_ECHO, N_VARIABLES };

typedef struct {
    double u, y, k;
    int steps, mode, initialized, terminated;
    double time;
    char label[128];
} Values;

typedef struct {
    const fmi2CallbackFunctions *functions;
    char name[64];
    char fail_function[48];
    int fail_status;
    int has_end;
    double end;
    Values v;
} Instance;

/* The injected status for `function`, logged; fmi2OK for any other function. */
static fmi2Status injected(Instance *m, const char *function) {
    if (m->fail_status == 0 || strcmp(m->fail_function, function) != 0) return fmi2OK;
    m->functions->logger(m->functions->componentEnvironment, m->name, (fmi2Status)m->fail_status,
                         "logStatusError", "%s: injected status %d", function, m->fail_status);
    return (fmi2Status)m->fail_status;
}

#define INJECT(c, function)                                                                        \
    do {                                                                                           \
        fmi2Status injected_status = injected((Instance *)(c), function);                         \
        if (injected_status != fmi2OK) return injected_status;                                     \
    } while (0)

/* Read "fail:FUNCTION:STATUS" or "end:T" from the instance name. */
static void choose_failure(Instance *m) {
    const char *colon;
    if (strncmp(m->name, "fail:", 5) == 0 && (colon = strrchr(m->name, ':')) > m->name + 5) {
        size_t n = (size_t)(colon - (m->name + 5));
        if (n < sizeof m->fail_function) {
            memcpy(m->fail_function, m->name + 5, n);
            m->fail_function[n] = 0;
            m->fail_status = colon[1] - '0';
        }
    } else if (strncmp(m->name, "end:", 4) == 0) {
        m->has_end = 1;
        m->end = strtod(m->name + 4, NULL);
    }
}

static fmi2Status fail(Instance *m, const char *format, double value) {
    m->functions->logger(m->functions->componentEnvironment, m->name, fmi2Error, "logStatusError",
                         format, value);
    return fmi2Error;
}

EXPORT const char *fmi2GetTypesPlatform(void) { return "default"; }
EXPORT const char *fmi2GetVersion(void) { return "2.0"; }

EXPORT fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid,
                                     fmi2String resources, const fmi2CallbackFunctions *functions,
                                     fmi2Boolean visible, fmi2Boolean logging) {
    (void)resources; (void)visible; (void)logging;
    if (!functions || !functions->logger || !functions->allocateMemory || !functions->freeMemory)
        return NULL;
    if (type != fmi2CoSimulation || !guid || strcmp(guid, GUID) != 0) {
        functions->logger(functions->componentEnvironment, name, fmi2Error, "logStatusError",
                          "wrong type %d or GUID %s", (int)type, guid ? guid : "NULL");
        return NULL;
    }
    Instance *m = functions->allocateMemory(1, sizeof(Instance));
    if (!m) return NULL;
    m->functions = functions;
    strncpy(m->name, name ? name : "", sizeof m->name - 1);
    choose_failure(m);
    m->v.k = 2.0;
    m->v.mode = 1;
    return m;
}

EXPORT void fmi2FreeInstance(fmi2Component c) {
    Instance *m = c;
    if (m) m->functions->freeMemory(m);
}

EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n,
                                      const fmi2String categories[]) {
    INJECT(c, "fmi2SetDebugLogging");
    (void)c; (void)on; (void)n; (void)categories;
    return fmi2OK;
}

EXPORT fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolerance_defined,
                                      fmi2Real tolerance, fmi2Real start, fmi2Boolean stop_defined,
                                      fmi2Real stop) {
    INJECT(c, "fmi2SetupExperiment");
    (void)tolerance_defined; (void)tolerance; (void)stop_defined; (void)stop;
    ((Instance *)c)->v.time = start;
    return fmi2OK;
}

EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    INJECT(c, "fmi2EnterInitializationMode");
    return fmi2OK;
}

EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    INJECT(c, "fmi2ExitInitializationMode");
    Instance *m = c;
    if (m->v.k < 0) return fail(m, "k = %g must not be negative", m->v.k);
    m->v.initialized = 1;
    return fmi2OK;
}

EXPORT fmi2Status fmi2Terminate(fmi2Component c) {
    INJECT(c, "fmi2Terminate");
    return fmi2OK;
}

EXPORT fmi2Status fmi2Reset(fmi2Component c) {
    INJECT(c, "fmi2Reset");
    Instance *m = c;
    memset(&m->v, 0, sizeof m->v);
    m->v.k = 2.0;
    m->v.mode = 1;
    return fmi2OK;
}

static double output_y(const Instance *m) { return m->v.mode == 2 ? m->v.k * m->v.u : m->v.y; }

EXPORT fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                              fmi2Real value[]) {
    INJECT(c, "fmi2GetReal");
    Instance *m = c;
    for (size_t i = 0; i < n; i++) {
        switch (vr[i]) {
        case VR_U: value[i] = m->v.u; break;
        case VR_Y: value[i] = output_y(m); break;
        case VR_K: value[i] = m->v.k; break;
        default: return fail(m, "fmi2GetReal: value reference %g is not a Real", vr[i]);
        }
    }
    return fmi2OK;
}

EXPORT fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                              const fmi2Real value[]) {
    INJECT(c, "fmi2SetReal");
    Instance *m = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] == VR_U) m->v.u = value[i];
        else if (vr[i] == VR_K && !m->v.initialized) m->v.k = value[i];
        else return fail(m, "fmi2SetReal: value reference %g cannot be set", vr[i]);
    }
    return fmi2OK;
}

EXPORT fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                 fmi2Integer value[]) {
    INJECT(c, "fmi2GetInteger");
    Instance *m = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] == VR_STEPS) value[i] = m->v.steps;
        else if (vr[i] == VR_MODE) value[i] = m->v.mode;
        else return fail(m, "fmi2GetInteger: value reference %g is not an Integer", vr[i]);
    }
    return fmi2OK;
}

EXPORT fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                 const fmi2Integer value[]) {
    INJECT(c, "fmi2SetInteger");
    Instance *m = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] != VR_MODE || m->v.initialized)
            return fail(m, "fmi2SetInteger: value reference %g cannot be set", vr[i]);
        if (value[i] < 1 || value[i] > 2) return fail(m, "mode %g is not 1 or 2", value[i]);
        m->v.mode = value[i];
    }
    return fmi2OK;
}

EXPORT fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                 fmi2Boolean value[]) {
    INJECT(c, "fmi2GetBoolean");
    Instance *m = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] != VR_POSITIVE) return fail(m, "fmi2GetBoolean: value reference %g", vr[i]);
        value[i] = output_y(m) > 0;
    }
    return fmi2OK;
}

EXPORT fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                 const fmi2Boolean value[]) {
    INJECT(c, "fmi2SetBoolean");
    (void)vr; (void)value;
    return n == 0 ? fmi2OK : fail(c, "fmi2SetBoolean: %g values, none settable", (double)n);
}

EXPORT fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                fmi2String value[]) {
    INJECT(c, "fmi2GetString");
    Instance *m = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] != VR_LABEL && vr[i] != VR_ECHO)
            return fail(m, "fmi2GetString: value reference %g is not a String", vr[i]);
        value[i] = m->v.label;
    }
    return fmi2OK;
}

EXPORT fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                const fmi2String value[]) {
    INJECT(c, "fmi2SetString");
    Instance *m = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] != VR_LABEL) return fail(m, "fmi2SetString: value reference %g cannot be set", vr[i]);
        if (!value[i] || strlen(value[i]) >= sizeof m->v.label)
            return fail(m, "fmi2SetString: a label of %g bytes is too long", value[i] ? strlen(value[i]) : 0);
        strcpy(m->v.label, value[i]);
    }
    return fmi2OK;
}

EXPORT fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean no_prior) {
    INJECT(c, "fmi2DoStep");
    Instance *m = c;
    (void)no_prior;
    if (!m->v.initialized) return fail(m, "fmi2DoStep before initialisation at t = %g", t);
    if (h <= 0) return fail(m, "fmi2DoStep: step %g is not positive", h);
    if (m->v.terminated) return fail(m, "fmi2DoStep at t = %g after the simulation ended", t);
    double stop = t + h;
    if (m->has_end && stop > m->end) {
        stop = m->end;
        m->v.terminated = 1;
    }
    if (m->v.mode == 1) m->v.y += m->v.k * m->v.u * (stop - t);
    m->v.steps++;
    m->v.time = stop;
    return m->v.terminated ? fmi2Discard : fmi2OK;
}

EXPORT fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state) {
    INJECT(c, "fmi2GetFMUstate");
    Instance *m = c;
    if (!*state) *state = m->functions->allocateMemory(1, sizeof(Values));
    if (!*state) return fmi2Error;
    memcpy(*state, &m->v, sizeof(Values));
    return fmi2OK;
}

EXPORT fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state) {
    INJECT(c, "fmi2SetFMUstate");
    memcpy(&((Instance *)c)->v, state, sizeof(Values));
    return fmi2OK;
}

EXPORT fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state) {
    INJECT(c, "fmi2FreeFMUstate");
    Instance *m = c;
    if (state && *state) {
        m->functions->freeMemory(*state);
        *state = NULL;
    }
    return fmi2OK;
}

EXPORT fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t *size) {
    INJECT(c, "fmi2SerializedFMUstateSize");
    (void)c; (void)state;
    *size = sizeof(Values);
    return fmi2OK;
}

EXPORT fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte bytes[],
                                        size_t size) {
    INJECT(c, "fmi2SerializeFMUstate");
    if (size != sizeof(Values)) return fail(c, "serialized size %g is wrong", (double)size);
    memcpy(bytes, state, sizeof(Values));
    return fmi2OK;
}

EXPORT fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte bytes[], size_t size,
                                          fmi2FMUstate *state) {
    INJECT(c, "fmi2DeSerializeFMUstate");
    Instance *m = c;
    if (size != sizeof(Values)) return fail(m, "serialized size %g is wrong", (double)size);
    if (!*state) *state = m->functions->allocateMemory(1, sizeof(Values));
    if (!*state) return fmi2Error;
    memcpy(*state, bytes, sizeof(Values));
    return fmi2OK;
}

static fmi2Status unsupported(fmi2Component c, const char *function) {
    Instance *m = c;
    m->functions->logger(m->functions->componentEnvironment, m->name, fmi2Error, "logStatusError",
                         "%s is not supported", function);
    return fmi2Error;
}

EXPORT fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[],
                                               size_t nu, const fmi2ValueReference z[], size_t nz,
                                               const fmi2Real dz[], fmi2Real du[]) {
    (void)u; (void)nu; (void)z; (void)nz; (void)dz; (void)du;
    return unsupported(c, "fmi2GetDirectionalDerivative");
}
EXPORT fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                              size_t n, const fmi2Integer order[],
                                              const fmi2Real value[]) {
    (void)vr; (void)n; (void)order; (void)value;
    return unsupported(c, "fmi2SetRealInputDerivatives");
}
EXPORT fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                               size_t n, const fmi2Integer order[],
                                               fmi2Real value[]) {
    (void)vr; (void)n; (void)order; (void)value;
    return unsupported(c, "fmi2GetRealOutputDerivatives");
}
EXPORT fmi2Status fmi2CancelStep(fmi2Component c) {
    INJECT(c, "fmi2CancelStep");
    Instance *m = c;
    return strcmp(m->fail_function, "fmi2DoStep") == 0 && m->fail_status == fmi2Pending
               ? fmi2OK
               : unsupported(c, "fmi2CancelStep without a pending step");
}
EXPORT fmi2Status fmi2GetStatus(fmi2Component c, fmi2StatusKind k, fmi2Status *v) {
    INJECT(c, "fmi2GetStatus");
    if (k != 0) return unsupported(c, "fmi2GetStatus of a kind other than fmi2DoStepStatus");
    *v = fmi2OK;
    return fmi2OK;
}
EXPORT fmi2Status fmi2GetRealStatus(fmi2Component c, fmi2StatusKind k, fmi2Real *v) {
    INJECT(c, "fmi2GetRealStatus");
    if (k != 2) return unsupported(c, "fmi2GetRealStatus of a kind other than fmi2LastSuccessfulTime");
    *v = ((Instance *)c)->v.time;
    return fmi2OK;
}
EXPORT fmi2Status fmi2GetIntegerStatus(fmi2Component c, fmi2StatusKind k, fmi2Integer *v) {
    (void)k; (void)v;
    return unsupported(c, "fmi2GetIntegerStatus");
}
EXPORT fmi2Status fmi2GetBooleanStatus(fmi2Component c, fmi2StatusKind k, fmi2Boolean *v) {
    INJECT(c, "fmi2GetBooleanStatus");
    if (k != 3) return unsupported(c, "fmi2GetBooleanStatus of a kind other than fmi2Terminated");
    *v = ((Instance *)c)->v.terminated;
    return fmi2OK;
}
EXPORT fmi2Status fmi2GetStringStatus(fmi2Component c, fmi2StatusKind k, fmi2String *v) {
    INJECT(c, "fmi2GetStringStatus");
    if (k != 1) return unsupported(c, "fmi2GetStringStatus of a kind other than fmi2PendingStatus");
    *v = "waiting for nothing: the test injected this status";
    return fmi2OK;
}
