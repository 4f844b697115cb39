/* The one FMI 2.0 layer shared by every FMU of this project: all fmi2* functions (Co-Simulation and
 * Model Exchange), the mode state machine, value-reference and range checks, logging.
 *
 * Physics lives in the model folders behind the contract in model.h. Value references are unique
 * across types: reals first, then integers, booleans and strings (see model_vars.h).
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "model.h"

#define MESSAGE_SIZE 1024

/* ---- logging --------------------------------------------------------------------------------- */

static void log_message(ModelInstance *m, fmi2Status status, const char *category,
                        const char *format, va_list args) {
    char message[MESSAGE_SIZE];
    vsnprintf(message, sizeof message, format, args);
    for (char *p = message; *p; p++) {
        if (*p == '#') *p = '_'; /* '#' starts a value-reference escape in FMI log messages */
    }
    if (m->callbacks.logger && (m->logging_on || status >= fmi2Error)) {
        m->callbacks.logger(m->callbacks.componentEnvironment, m->instance_name, status, category,
                            "%s", message);
    }
}

fmi2Status model_error(ModelInstance *m, const char *format, ...) {
    va_list args;
    va_start(args, format);
    log_message(m, fmi2Error, "logStatusError", format, args);
    va_end(args);
    return fmi2Error;
}

void model_log(ModelInstance *m, const char *format, ...) {
    va_list args;
    va_start(args, format);
    log_message(m, fmi2OK, "logEvents", format, args);
    va_end(args);
}

/* Put the instance into the error mode if `status` is an error; pass the status on. */
static fmi2Status settle(ModelInstance *m, fmi2Status status) {
    if (status >= fmi2Error) m->mode = MODE_ERROR;
    return status;
}

/* ---- helpers --------------------------------------------------------------------------------- */

static char *duplicate(const char *text) {
    if (!text) return NULL;
    size_t n = strlen(text) + 1;
    char *copy = malloc(n);
    if (copy) memcpy(copy, text, n);
    return copy;
}

static int hex_value(char c) {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
}

/* "file:///a/b%20c/" -> "/a/b c" (NULL for a location that is not a local file URI). */
static char *resource_path_from_uri(const char *uri) {
    if (!uri || strncmp(uri, "file:", 5) != 0) return NULL;
    const char *p = uri + 5;
    if (strncmp(p, "///", 3) == 0) p += 2;
    else if (strncmp(p, "//localhost/", 12) == 0) p += 11;
    char *path = malloc(strlen(p) + 1);
    if (!path) return NULL;
    char *out = path;
    while (*p) {
        if (p[0] == '%' && hex_value(p[1]) >= 0 && hex_value(p[2]) >= 0) {
            *out++ = (char)(hex_value(p[1]) * 16 + hex_value(p[2]));
            p += 3;
        } else {
            *out++ = *p++;
        }
    }
    *out = '\0';
    size_t n = strlen(path);
    while (n > 1 && path[n - 1] == '/') path[--n] = '\0';
    return path;
}

static void set_start_values(ModelInstance *m) {
    for (int k = 0; k < N_REAL; k++) m->r[k] = model_real_vars[k].start;
    for (int k = 0; k < N_INTEGER; k++) m->i[k] = (int)model_integer_vars[k].start;
    for (int k = 0; k < N_BOOLEAN; k++) m->b[k] = model_boolean_vars[k].start != 0.0;
    for (int k = 0; k < N_STRING; k++) {
        free(m->s[k]);
        m->s[k] = duplicate(model_string_vars[k].start_string ? model_string_vars[k].start_string : "");
    }
    m->time = 0.0;
    m->setup_needed = 1;
    m->outputs_stale = 1;
}

/* The model has just computed its outputs (all but the on-demand ones). */
static void outputs_refreshed(ModelInstance *m) {
    m->outputs_stale = 0;
    m->on_demand_stale = 1;
}

static fmi2Status run_setup_if_needed(ModelInstance *m) {
    if (m->setup_needed) {
        fmi2Status status = model_setup(m); /* it frees or reuses what a previous setup left */
        if (status >= fmi2Error) return status;
        m->setup_needed = 0;
        outputs_refreshed(m);
    }
    return fmi2OK;
}

static fmi2Status refresh_outputs(ModelInstance *m) {
    if (m->mode == MODE_INITIALIZATION) {
        fmi2Status status = run_setup_if_needed(m);
        if (status >= fmi2Error) return status;
    }
    if (m->outputs_stale && m->mode != MODE_INSTANTIATED && m->mode != MODE_ERROR &&
        m->mode != MODE_TERMINATED) {
        fmi2Status status = model_update(m);
        if (status >= fmi2Error) return status;
        outputs_refreshed(m);
    }
    return fmi2OK;
}

static int mode_allows_stepping(const ModelInstance *m) {
    return m->mode == MODE_STEPPING;
}

#define CHECK_INSTANCE(c, function)                                                          \
    ModelInstance *m = (ModelInstance *)(c);                                                 \
    if (!m) return fmi2Error;                                                                \
    if (m->mode == MODE_ERROR) {                                                             \
        return model_error(m, "%s: called after an earlier error; fmi2Reset or free the instance", \
                           function);                                                        \
    }

/* ---- variable access ------------------------------------------------------------------------- */

typedef enum { KIND_REAL, KIND_INTEGER, KIND_BOOLEAN, KIND_STRING } Kind;

static const char *kind_name(Kind kind) {
    static const char *names[] = {"Real", "Integer", "Boolean", "String"};
    return names[kind];
}

static int kind_offset(Kind kind) {
    switch (kind) {
        case KIND_REAL: return 0;
        case KIND_INTEGER: return N_REAL;
        case KIND_BOOLEAN: return N_REAL + N_INTEGER;
        default: return N_REAL + N_INTEGER + N_BOOLEAN;
    }
}

static int kind_count(Kind kind) {
    switch (kind) {
        case KIND_REAL: return N_REAL;
        case KIND_INTEGER: return N_INTEGER;
        case KIND_BOOLEAN: return N_BOOLEAN;
        default: return N_STRING;
    }
}

static const VarInfo *kind_table(Kind kind) {
    switch (kind) {
        case KIND_REAL: return model_real_vars;
        case KIND_INTEGER: return model_integer_vars;
        case KIND_BOOLEAN: return model_boolean_vars;
        default: return model_string_vars;
    }
}

/* Index into the kind's array for a value reference, or -1 (after logging) when it is not one. */
static int index_of(ModelInstance *m, Kind kind, fmi2ValueReference vr) {
    int index = (int)vr - kind_offset(kind);
    if ((int)vr < kind_offset(kind) || index >= kind_count(kind)) {
        model_error(m, "value reference %u is not a %s variable of this FMU", (unsigned)vr,
                    kind_name(kind));
        return -1;
    }
    return index;
}

/* May variable `info` be set in the instance's current mode? (FMI 2.0 section 4.2.4 / 3.2.3) */
static fmi2Status check_settable(ModelInstance *m, const VarInfo *info) {
    int before_stepping = m->mode == MODE_INSTANTIATED || m->mode == MODE_INITIALIZATION;
    int ok;
    switch (info->causality) {
        case CAUSALITY_INPUT: ok = m->mode != MODE_TERMINATED; break;
        case CAUSALITY_PARAMETER:
            ok = before_stepping || info->variability == VARIABILITY_TUNABLE;
            break;
        default: ok = 0;
    }
    if (info->variability == VARIABILITY_CONSTANT) ok = 0;
    if (!ok) {
        return model_error(m, "variable '%s' cannot be set now (causality %d, variability %d): "
                           "only inputs, and parameters before initialization ends, can be set",
                           info->name, (int)info->causality, (int)info->variability);
    }
    return fmi2OK;
}

static fmi2Status check_range(ModelInstance *m, const VarInfo *info, double value) {
    if (isnan(value)) return model_error(m, "variable '%s': value is NaN", info->name);
    if ((info->has_min && value < info->min) || (info->has_max && value > info->max)) {
        return model_error(m, "variable '%s' = %g is outside its range [%g, %g]", info->name, value,
                           info->has_min ? info->min : -INFINITY,
                           info->has_max ? info->max : INFINITY);
    }
    return fmi2OK;
}

static fmi2Status check_choice(ModelInstance *m, const VarInfo *info, const char *value) {
    if (!info->allowed) return fmi2OK;
    for (const char *const *choice = info->allowed; *choice; choice++) {
        if (strcmp(*choice, value) == 0) return fmi2OK;
    }
    char options[MESSAGE_SIZE / 2] = "";
    for (const char *const *choice = info->allowed; *choice; choice++) {
        if (options[0]) strncat(options, ", ", sizeof options - strlen(options) - 1);
        strncat(options, *choice, sizeof options - strlen(options) - 1);
    }
    return model_error(m, "variable '%s' = '%s' is not one of: %s", info->name, value, options);
}

static void note_change(ModelInstance *m, const VarInfo *info) {
    if (info->causality == CAUSALITY_PARAMETER) m->setup_needed = 1;
    m->outputs_stale = 1;
}

/* ---- common functions ------------------------------------------------------------------------ */

FMI2_Export const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }

FMI2_Export const char *fmi2GetVersion(void) { return fmi2Version; }

FMI2_Export fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn,
                                           size_t nCategories, const fmi2String categories[]) {
    (void)nCategories;
    (void)categories;
    CHECK_INSTANCE(c, "fmi2SetDebugLogging");
    m->logging_on = loggingOn != 0;
    return fmi2OK;
}

FMI2_Export fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType,
                                          fmi2String fmuGUID, fmi2String fmuResourceLocation,
                                          const fmi2CallbackFunctions *functions,
                                          fmi2Boolean visible, fmi2Boolean loggingOn) {
    (void)visible;
    if (!functions || !functions->logger) return NULL;
    const char *name = instanceName ? instanceName : MODEL_IDENTIFIER;
    if (!fmuGUID || strcmp(fmuGUID, MODEL_GUID) != 0) {
        functions->logger(functions->componentEnvironment, name, fmi2Error, "logStatusError",
                          "GUID '%s' does not match this binary's '%s' (model description from "
                          "another build?)", fmuGUID ? fmuGUID : "(null)", MODEL_GUID);
        return NULL;
    }
    if (fmuType == fmi2ModelExchange && !MODEL_HAS_ME) {
        functions->logger(functions->componentEnvironment, name, fmi2Error, "logStatusError",
                          "%s offers Co-Simulation only", MODEL_IDENTIFIER);
        return NULL;
    }
    ModelInstance *m = calloc(1, sizeof *m);
    if (!m) return NULL;
    m->instance_name = duplicate(name);
    m->type = fmuType;
    m->callbacks = *functions;
    m->logging_on = loggingOn != 0;
    m->resource_dir = resource_path_from_uri(fmuResourceLocation);
    m->mode = MODE_INSTANTIATED;
    set_start_values(m);
    return m;
}

FMI2_Export void fmi2FreeInstance(fmi2Component c) {
    ModelInstance *m = (ModelInstance *)c;
    if (!m) return;
    model_cleanup(m);
    for (int k = 0; k < N_STRING; k++) free(m->s[k]);
    free(m->resource_dir);
    free(m->instance_name);
    free(m);
}

FMI2_Export fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined,
                                           fmi2Real tolerance, fmi2Real startTime,
                                           fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    (void)toleranceDefined;
    (void)tolerance;
    (void)stopTimeDefined;
    (void)stopTime;
    CHECK_INSTANCE(c, "fmi2SetupExperiment");
    if (m->mode != MODE_INSTANTIATED) {
        return settle(m, model_error(m, "fmi2SetupExperiment is only allowed after instantiation"));
    }
    m->time = startTime;
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    CHECK_INSTANCE(c, "fmi2EnterInitializationMode");
    if (m->mode != MODE_INSTANTIATED) {
        return settle(m, model_error(m, "fmi2EnterInitializationMode is only allowed after "
                                        "instantiation or reset"));
    }
    m->mode = MODE_INITIALIZATION;
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    CHECK_INSTANCE(c, "fmi2ExitInitializationMode");
    if (m->mode != MODE_INITIALIZATION) {
        return settle(m, model_error(m, "fmi2ExitInitializationMode outside initialization mode"));
    }
    fmi2Status status = refresh_outputs(m);
    if (status >= fmi2Error) return settle(m, status);
    m->mode = m->type == fmi2ModelExchange ? MODE_EVENT : MODE_STEPPING;
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2Terminate(fmi2Component c) {
    CHECK_INSTANCE(c, "fmi2Terminate");
    m->mode = MODE_TERMINATED;
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2Reset(fmi2Component c) {
    ModelInstance *m = (ModelInstance *)c;
    if (!m) return fmi2Error;
    set_start_values(m); /* m->priv stays: model_setup may reuse it (a cached road profile) */
    m->mode = MODE_INSTANTIATED;
    return fmi2OK;
}

/* ---- getters and setters --------------------------------------------------------------------- */

#define GET_PROLOGUE(function, kind)                                                          \
    ModelInstance *m = (ModelInstance *)(c);                                                  \
    if (!m) return fmi2Error;                                                                 \
    if (nvr > 0 && (!vr || !value)) return model_error(m, "%s: NULL array", function);        \
    if (m->mode != MODE_ERROR) {                                                              \
        fmi2Status refreshed = refresh_outputs(m);                                            \
        if (refreshed >= fmi2Error) return settle(m, refreshed);                              \
    }                                                                                         \
    for (size_t k = 0; k < nvr; k++) {                                                        \
        int index = index_of(m, kind, vr[k]);                                                 \
        if (index < 0) return fmi2Error;

FMI2_Export fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                   fmi2Real value[]) {
    GET_PROLOGUE("fmi2GetReal", KIND_REAL)
#if MODEL_HAS_ON_DEMAND
        if (m->on_demand_stale && model_real_vars[index].on_demand && m->mode != MODE_ERROR &&
            m->mode != MODE_INSTANTIATED) {
            fmi2Status status = model_on_demand(m);
            if (status >= fmi2Error) return settle(m, status);
            m->on_demand_stale = 0;
        }
#endif
        value[k] = m->r[index];
    }
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                      fmi2Integer value[]) {
    GET_PROLOGUE("fmi2GetInteger", KIND_INTEGER)
        value[k] = m->i[index];
    }
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                      fmi2Boolean value[]) {
    GET_PROLOGUE("fmi2GetBoolean", KIND_BOOLEAN)
        value[k] = m->b[index] ? fmi2True : fmi2False;
    }
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                     fmi2String value[]) {
    GET_PROLOGUE("fmi2GetString", KIND_STRING)
        value[k] = m->s[index];
    }
    return fmi2OK;
}

#define SET_PROLOGUE(function, kind)                                                          \
    CHECK_INSTANCE(c, function);                                                              \
    if (nvr > 0 && (!vr || !value)) return settle(m, model_error(m, "%s: NULL array", function)); \
    for (size_t k = 0; k < nvr; k++) {                                                        \
        int index = index_of(m, kind, vr[k]);                                                 \
        if (index < 0) return settle(m, fmi2Error);                                           \
        const VarInfo *info = &kind_table(kind)[index];                                       \
        if (check_settable(m, info) >= fmi2Error) return settle(m, fmi2Error);

/* fmi2SetReal in the master's every-step case, inputs without a range (model_real_plain_input), needs
 * no check but NaN; the generic path does every check and reports. The fast path costs about 2.5 ns
 * a value against 7.5 (a master sets some 80 inputs a step). */
FMI2_Export fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                   const fmi2Real value[]) {
    CHECK_INSTANCE(c, "fmi2SetReal");
    if (nvr > 0 && (!vr || !value)) return settle(m, model_error(m, "%s: NULL array", "fmi2SetReal"));
    int inputs_settable = m->mode != MODE_TERMINATED;
    for (size_t k = 0; k < nvr; k++) {
        unsigned index = (unsigned)vr[k];   /* Reals come first: value reference = index */
        if (inputs_settable && index < (unsigned)N_REAL && model_real_plain_input[index] && !isnan(value[k])) {
            m->r[index] = value[k];
            continue;
        }
        int checked = index_of(m, KIND_REAL, vr[k]);
        if (checked < 0) return settle(m, fmi2Error);
        const VarInfo *info = &model_real_vars[checked];
        if (check_settable(m, info) >= fmi2Error) return settle(m, fmi2Error);
        if (check_range(m, info, value[k]) >= fmi2Error) return settle(m, fmi2Error);
        m->r[checked] = value[k];
        note_change(m, info);
    }
    if (nvr > 0) m->outputs_stale = 1;
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                      const fmi2Integer value[]) {
    SET_PROLOGUE("fmi2SetInteger", KIND_INTEGER)
        if (check_range(m, info, (double)value[k]) >= fmi2Error) return settle(m, fmi2Error);
        m->i[index] = value[k];
        note_change(m, info);
    }
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                      const fmi2Boolean value[]) {
    SET_PROLOGUE("fmi2SetBoolean", KIND_BOOLEAN)
        m->b[index] = value[k] != fmi2False;
        note_change(m, info);
    }
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                     const fmi2String value[]) {
    SET_PROLOGUE("fmi2SetString", KIND_STRING)
        const char *text = value[k] ? value[k] : "";
        if (check_choice(m, info, text) >= fmi2Error) return settle(m, fmi2Error);
        char *copy = duplicate(text);
        if (!copy) return settle(m, model_error(m, "out of memory"));
        free(m->s[index]);
        m->s[index] = copy;
        note_change(m, info);
    }
    return fmi2OK;
}

/* ---- capabilities this project does not offer ------------------------------------------------ */

static fmi2Status unsupported(fmi2Component c, const char *function) {
    ModelInstance *m = (ModelInstance *)c;
    if (!m) return fmi2Error;
    return model_error(m, "%s is not supported by this FMU (see its model description)", function);
}

FMI2_Export fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    (void)FMUstate;
    return unsupported(c, "fmi2GetFMUstate");
}

FMI2_Export fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate) {
    (void)FMUstate;
    return unsupported(c, "fmi2SetFMUstate");
}

FMI2_Export fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    (void)FMUstate;
    return unsupported(c, "fmi2FreeFMUstate");
}

FMI2_Export fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate,
                                                  size_t *size) {
    (void)FMUstate;
    (void)size;
    return unsupported(c, "fmi2SerializedFMUstateSize");
}

FMI2_Export fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate,
                                             fmi2Byte serializedState[], size_t size) {
    (void)FMUstate;
    (void)serializedState;
    (void)size;
    return unsupported(c, "fmi2SerializeFMUstate");
}

FMI2_Export fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[],
                                               size_t size, fmi2FMUstate *FMUstate) {
    (void)serializedState;
    (void)size;
    (void)FMUstate;
    return unsupported(c, "fmi2DeSerializeFMUstate");
}

FMI2_Export fmi2Status fmi2GetDirectionalDerivative(fmi2Component c,
                                                    const fmi2ValueReference vUnknown_ref[],
                                                    size_t nUnknown,
                                                    const fmi2ValueReference vKnown_ref[],
                                                    size_t nKnown, const fmi2Real dvKnown[],
                                                    fmi2Real dvUnknown[]) {
    (void)vUnknown_ref;
    (void)nUnknown;
    (void)vKnown_ref;
    (void)nKnown;
    (void)dvKnown;
    (void)dvUnknown;
    return unsupported(c, "fmi2GetDirectionalDerivative");
}

FMI2_Export fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                                   size_t nvr, const fmi2Integer order[],
                                                   const fmi2Real value[]) {
    (void)vr;
    (void)nvr;
    (void)order;
    (void)value;
    return unsupported(c, "fmi2SetRealInputDerivatives");
}

FMI2_Export fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                                    size_t nvr, const fmi2Integer order[],
                                                    fmi2Real value[]) {
    (void)vr;
    (void)nvr;
    (void)order;
    (void)value;
    return unsupported(c, "fmi2GetRealOutputDerivatives");
}

/* ---- Co-Simulation --------------------------------------------------------------------------- */

FMI2_Export fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                                  fmi2Real communicationStepSize,
                                  fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    (void)noSetFMUStatePriorToCurrentPoint;
    CHECK_INSTANCE(c, "fmi2DoStep");
    if (!mode_allows_stepping(m)) {
        return settle(m, model_error(m, "fmi2DoStep outside stepping mode (initialize first)"));
    }
    if (!(communicationStepSize > 0.0)) {
        return settle(m, model_error(m, "fmi2DoStep: step size %g must be > 0",
                                     communicationStepSize));
    }
    m->time = currentCommunicationPoint;
    fmi2Status status = model_step(m, communicationStepSize);
    if (status >= fmi2Error) return settle(m, status);
    m->time = currentCommunicationPoint + communicationStepSize;
    outputs_refreshed(m);
    return status;
}

FMI2_Export fmi2Status fmi2CancelStep(fmi2Component c) { return unsupported(c, "fmi2CancelStep"); }

FMI2_Export fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    (void)s;
    (void)value;
    return unsupported(c, "fmi2GetStatus");
}

FMI2_Export fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s,
                                         fmi2Real *value) {
    ModelInstance *m = (ModelInstance *)c;
    if (!m || !value) return fmi2Error;
    if (s == fmi2LastSuccessfulTime) {
        *value = m->time;
        return fmi2OK;
    }
    return unsupported(c, "fmi2GetRealStatus for this status kind");
}

FMI2_Export fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s,
                                            fmi2Integer *value) {
    (void)s;
    (void)value;
    return unsupported(c, "fmi2GetIntegerStatus");
}

FMI2_Export fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s,
                                            fmi2Boolean *value) {
    (void)s;
    (void)value;
    return unsupported(c, "fmi2GetBooleanStatus");
}

FMI2_Export fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s,
                                           fmi2String *value) {
    (void)s;
    (void)value;
    return unsupported(c, "fmi2GetStringStatus");
}

/* ---- Model Exchange -------------------------------------------------------------------------- */

#define CHECK_ME(function)                                                                    \
    CHECK_INSTANCE(c, function);                                                              \
    if (!MODEL_HAS_ME || m->type != fmi2ModelExchange) {                                      \
        return settle(m, model_error(m, "%s needs a Model Exchange instance", function));     \
    }

FMI2_Export fmi2Status fmi2EnterEventMode(fmi2Component c) {
    CHECK_ME("fmi2EnterEventMode");
    m->mode = MODE_EVENT;
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *eventInfo) {
    CHECK_ME("fmi2NewDiscreteStates");
    if (!eventInfo) return settle(m, model_error(m, "fmi2NewDiscreteStates: NULL eventInfo"));
    eventInfo->newDiscreteStatesNeeded = fmi2False;
    eventInfo->terminateSimulation = fmi2False;
    eventInfo->nominalsOfContinuousStatesChanged = fmi2False;
    eventInfo->valuesOfContinuousStatesChanged = fmi2False;
    eventInfo->nextEventTimeDefined = fmi2False;
    eventInfo->nextEventTime = 0.0;
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) {
    CHECK_ME("fmi2EnterContinuousTimeMode");
    m->mode = MODE_CONTINUOUS_TIME;
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2CompletedIntegratorStep(fmi2Component c,
                                                   fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                                   fmi2Boolean *enterEventMode,
                                                   fmi2Boolean *terminateSimulation) {
    (void)noSetFMUStatePriorToCurrentPoint;
    CHECK_ME("fmi2CompletedIntegratorStep");
    if (enterEventMode) *enterEventMode = fmi2False;
    if (terminateSimulation) *terminateSimulation = fmi2False;
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time) {
    CHECK_ME("fmi2SetTime");
    m->time = time;
    m->outputs_stale = 1;
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) {
    CHECK_ME("fmi2SetContinuousStates");
    if (nx != N_STATES || (nx > 0 && !x)) {
        return settle(m, model_error(m, "fmi2SetContinuousStates: %zu states given, %d expected",
                                     nx, N_STATES));
    }
    for (size_t k = 0; k < nx; k++) m->r[model_state_index[k]] = x[k];
    m->outputs_stale = 1;
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    CHECK_ME("fmi2GetContinuousStates");
    if (nx != N_STATES || (nx > 0 && !x)) {
        return settle(m, model_error(m, "fmi2GetContinuousStates: %zu states asked, %d exist", nx,
                                     N_STATES));
    }
    fmi2Status status = run_setup_if_needed(m);
    if (status >= fmi2Error) return settle(m, status);
    for (size_t k = 0; k < nx; k++) x[k] = m->r[model_state_index[k]];
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real derivatives[], size_t nx) {
    CHECK_ME("fmi2GetDerivatives");
    if (nx != N_STATES || (nx > 0 && !derivatives)) {
        return settle(m, model_error(m, "fmi2GetDerivatives: %zu asked, %d states exist", nx,
                                     N_STATES));
    }
#if MODEL_HAS_ME
    fmi2Status status = run_setup_if_needed(m);
    if (status >= fmi2Error) return settle(m, status);
    status = model_derivatives(m);
    if (status >= fmi2Error) return settle(m, status);
#endif
    for (size_t k = 0; k < nx; k++) derivatives[k] = m->r[model_derivative_index[k]];
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real eventIndicators[],
                                              size_t ni) {
    (void)eventIndicators;
    CHECK_ME("fmi2GetEventIndicators");
    if (ni != 0) return settle(m, model_error(m, "this FMU has no event indicators"));
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x_nominal[],
                                                         size_t nx) {
    CHECK_ME("fmi2GetNominalsOfContinuousStates");
    if (nx != N_STATES || (nx > 0 && !x_nominal)) {
        return settle(m, model_error(m, "fmi2GetNominalsOfContinuousStates: %zu asked, %d exist",
                                     nx, N_STATES));
    }
    for (size_t k = 0; k < nx; k++) x_nominal[k] = 1.0;
    return fmi2OK;
}
