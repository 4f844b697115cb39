/* The one FMI 2.0 layer shared by every FMU of this project; this file: the instance's life cycle
 * (fmi2Instantiate ... fmi2FreeInstance), Co-Simulation, and the capabilities the layer does not
 * offer. The other files of the layer are listed in fmi2_layer.h; which call is allowed in which
 * state is the table of fmi2_states.h.
 *
 * Physics lives in the model folders behind the contract in model.h.
 */
#include <stdlib.h>
#include <string.h>

#include "fmi2_layer.h"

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

/* ---- life cycle ------------------------------------------------------------------------------ */

FMI2_Export const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }

FMI2_Export const char *fmi2GetVersion(void) { return fmi2Version; }

FMI2_Export fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn,
                                           size_t nCategories, const fmi2String categories[]) {
    (void)nCategories;
    (void)categories;
    FMI2_BEGIN(c, fmi2SetDebugLogging);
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
    m->instance_name = layer_duplicate(name);
    m->type = fmuType;
    m->callbacks = *functions;
    m->logging_on = loggingOn != 0;
    m->resource_dir = resource_path_from_uri(fmuResourceLocation);
    m->mode = MODE_INSTANTIATED;
    layer_set_start_values(m);
    return m;
}

/* Allowed in every state (and for NULL), as fmi2Instantiate in none: neither is in the table. */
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
    FMI2_BEGIN(c, fmi2SetupExperiment);
    m->time = startTime;
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    FMI2_BEGIN(c, fmi2EnterInitializationMode);
    m->mode = MODE_INITIALIZATION;
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    FMI2_BEGIN(c, fmi2ExitInitializationMode);
    fmi2Status status = layer_refresh_outputs(m);
    if (status >= fmi2Error) return enter_error_mode_on_error(m, status);
    m->mode = m->type == fmi2ModelExchange ? MODE_EVENT : MODE_STEPPING;
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2Terminate(fmi2Component c) {
    FMI2_BEGIN(c, fmi2Terminate);
    m->mode = MODE_TERMINATED;
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2Reset(fmi2Component c) {
    FMI2_BEGIN(c, fmi2Reset);
    layer_set_start_values(m); /* m->priv stays: model_setup may reuse it (a cached road profile) */
    m->terminated = 0;
    m->mode = MODE_INSTANTIATED;
    return fmi2OK;
}

/* ---- Co-Simulation --------------------------------------------------------------------------- */

FMI2_Export fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                                  fmi2Real communicationStepSize,
                                  fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    (void)noSetFMUStatePriorToCurrentPoint;
    FMI2_BEGIN(c, fmi2DoStep);
    if (!(communicationStepSize > 0.0)) {
        return enter_error_mode_on_error(
            m, model_error(m, "fmi2DoStep: step size %g must be > 0", communicationStepSize));
    }
    m->time = currentCommunicationPoint;
    fmi2Status status = model_step(m, communicationStepSize);
    if (status >= fmi2Error) return enter_error_mode_on_error(m, status);
    if (m->terminated) return fmi2Discard; /* the model ended the simulation at m->time */
    m->time = currentCommunicationPoint + communicationStepSize;
    layer_outputs_refreshed(m);
    return status;
}

FMI2_Export fmi2Status fmi2CancelStep(fmi2Component c) { return layer_unsupported(c, "fmi2CancelStep"); }

FMI2_Export fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    (void)s;
    (void)value;
    return layer_unsupported(c, "fmi2GetStatus");
}

FMI2_Export fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s,
                                         fmi2Real *value) {
    FMI2_BEGIN(c, fmi2GetRealStatus);
    if (!value) return fmi2Error;
    if (s == fmi2LastSuccessfulTime) {
        *value = m->time;
        return fmi2OK;
    }
    return layer_unsupported(c, "fmi2GetRealStatus for this status kind");
}

FMI2_Export fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s,
                                            fmi2Integer *value) {
    (void)s;
    (void)value;
    return layer_unsupported(c, "fmi2GetIntegerStatus");
}

FMI2_Export fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s,
                                            fmi2Boolean *value) {
    FMI2_BEGIN(c, fmi2GetBooleanStatus);
    if (!value) return fmi2Error;
    if (s == fmi2Terminated) {
        *value = m->terminated ? fmi2True : fmi2False;
        return fmi2OK;
    }
    return layer_unsupported(c, "fmi2GetBooleanStatus for this status kind");
}

FMI2_Export fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s,
                                           fmi2String *value) {
    (void)s;
    (void)value;
    return layer_unsupported(c, "fmi2GetStringStatus");
}

/* ---- capabilities this project does not offer ------------------------------------------------ */

FMI2_Export fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    (void)FMUstate;
    return layer_unsupported(c, "fmi2GetFMUstate");
}

FMI2_Export fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate) {
    (void)FMUstate;
    return layer_unsupported(c, "fmi2SetFMUstate");
}

FMI2_Export fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    (void)FMUstate;
    return layer_unsupported(c, "fmi2FreeFMUstate");
}

FMI2_Export fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate,
                                                  size_t *size) {
    (void)FMUstate;
    (void)size;
    return layer_unsupported(c, "fmi2SerializedFMUstateSize");
}

FMI2_Export fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate,
                                             fmi2Byte serializedState[], size_t size) {
    (void)FMUstate;
    (void)serializedState;
    (void)size;
    return layer_unsupported(c, "fmi2SerializeFMUstate");
}

FMI2_Export fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[],
                                               size_t size, fmi2FMUstate *FMUstate) {
    (void)serializedState;
    (void)size;
    (void)FMUstate;
    return layer_unsupported(c, "fmi2DeSerializeFMUstate");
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
    return layer_unsupported(c, "fmi2GetDirectionalDerivative");
}

FMI2_Export fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                                   size_t nvr, const fmi2Integer order[],
                                                   const fmi2Real value[]) {
    (void)vr;
    (void)nvr;
    (void)order;
    (void)value;
    return layer_unsupported(c, "fmi2SetRealInputDerivatives");
}

FMI2_Export fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                                    size_t nvr, const fmi2Integer order[],
                                                    fmi2Real value[]) {
    (void)vr;
    (void)nvr;
    (void)order;
    (void)value;
    return layer_unsupported(c, "fmi2GetRealOutputDerivatives");
}
