/* The Model Exchange functions of the FMI layer (a model offers them with `model_exchange: true`
 * and model_derivatives). The state table gives them to Model Exchange instances only. The layer
 * has no event indicators and no discrete states: an event iteration ends at once. */
#include "fmi2_layer.h"

FMI2_Export fmi2Status fmi2EnterEventMode(fmi2Component c) {
    FMI2_BEGIN(c, fmi2EnterEventMode);
    m->mode = MODE_EVENT;
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *eventInfo) {
    FMI2_BEGIN(c, fmi2NewDiscreteStates);
    if (!eventInfo) {
        return enter_error_mode_on_error(m, model_error(m, "fmi2NewDiscreteStates: NULL eventInfo"));
    }
    eventInfo->newDiscreteStatesNeeded = fmi2False;
    eventInfo->terminateSimulation = fmi2False;
    eventInfo->nominalsOfContinuousStatesChanged = fmi2False;
    eventInfo->valuesOfContinuousStatesChanged = fmi2False;
    eventInfo->nextEventTimeDefined = fmi2False;
    eventInfo->nextEventTime = 0.0;
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) {
    FMI2_BEGIN(c, fmi2EnterContinuousTimeMode);
    m->mode = MODE_CONTINUOUS_TIME;
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2CompletedIntegratorStep(fmi2Component c,
                                                   fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                                   fmi2Boolean *enterEventMode,
                                                   fmi2Boolean *terminateSimulation) {
    (void)noSetFMUStatePriorToCurrentPoint;
    FMI2_BEGIN(c, fmi2CompletedIntegratorStep);
    if (enterEventMode) *enterEventMode = fmi2False;
    if (terminateSimulation) *terminateSimulation = fmi2False;
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time) {
    FMI2_BEGIN(c, fmi2SetTime);
    m->time = time;
    m->outputs_stale = 1;
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) {
    FMI2_BEGIN(c, fmi2SetContinuousStates);
    if (nx != N_STATES || (nx > 0 && !x)) {
        return enter_error_mode_on_error(
            m, model_error(m, "fmi2SetContinuousStates: %zu states given, %d expected", nx, N_STATES));
    }
    for (size_t k = 0; k < nx; k++) m->r[model_state_index[k]] = x[k];
    m->outputs_stale = 1;
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    FMI2_BEGIN(c, fmi2GetContinuousStates);
    if (nx != N_STATES || (nx > 0 && !x)) {
        return enter_error_mode_on_error(
            m, model_error(m, "fmi2GetContinuousStates: %zu states asked, %d exist", nx, N_STATES));
    }
    fmi2Status status = layer_run_setup_if_needed(m);
    if (status >= fmi2Error) return enter_error_mode_on_error(m, status);
    for (size_t k = 0; k < nx; k++) x[k] = m->r[model_state_index[k]];
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real derivatives[], size_t nx) {
    FMI2_BEGIN(c, fmi2GetDerivatives);
    if (nx != N_STATES || (nx > 0 && !derivatives)) {
        return enter_error_mode_on_error(
            m, model_error(m, "fmi2GetDerivatives: %zu asked, %d states exist", nx, N_STATES));
    }
#if MODEL_HAS_ME
    fmi2Status status = layer_run_setup_if_needed(m);
    if (status >= fmi2Error) return enter_error_mode_on_error(m, status);
    status = model_derivatives(m);
    if (status >= fmi2Error) return enter_error_mode_on_error(m, status);
#endif
    for (size_t k = 0; k < nx; k++) derivatives[k] = m->r[model_derivative_index[k]];
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real eventIndicators[],
                                              size_t ni) {
    (void)eventIndicators;
    FMI2_BEGIN(c, fmi2GetEventIndicators);
    if (ni != 0) return enter_error_mode_on_error(m, model_error(m, "this FMU has no event indicators"));
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x_nominal[],
                                                         size_t nx) {
    FMI2_BEGIN(c, fmi2GetNominalsOfContinuousStates);
    if (nx != N_STATES || (nx > 0 && !x_nominal)) {
        return enter_error_mode_on_error(
            m, model_error(m, "fmi2GetNominalsOfContinuousStates: %zu asked, %d exist", nx, N_STATES));
    }
    for (size_t k = 0; k < nx; k++) x_nominal[k] = 1.0;
    return fmi2OK;
}
