/* The FMI layer's state machine as a table: in which states of an instance each fmi2* function may
 * be called, and in which states a variable may be set. FMI2_BEGIN checks a call against the table;
 * no other place of the layer compares the instance's state with a state by hand.
 *
 * A state set is a bit mask over Mode (model.h). A row gives two sets, for a Co-Simulation and for
 * a Model Exchange instance; an empty set (NOWHERE) means the function is not for that kind of
 * instance. Functions the layer does not offer (FMU states, directional derivatives, fmi2CancelStep,
 * fmi2GetStatus ...) report "not supported" in every state and are not listed.
 */
#ifndef FMI2_STATES_H
#define FMI2_STATES_H

#include "model.h"

#define IN(mode) (1u << (mode))
#define NOWHERE 0u
#define ANYWHERE ((1u << (MODE_ERROR + 1)) - 1u)
#define ANY_BUT_ERROR (ANYWHERE & ~IN(MODE_ERROR))
#define BEFORE_STEPPING (IN(MODE_INSTANTIATED) | IN(MODE_INITIALIZATION))

/* function                              Co-Simulation instance     Model Exchange instance */
#define ALLOWED_fmi2SetDebugLogging         ANY_BUT_ERROR,             ANY_BUT_ERROR
#define ALLOWED_fmi2SetupExperiment         IN(MODE_INSTANTIATED),     IN(MODE_INSTANTIATED)
#define ALLOWED_fmi2EnterInitializationMode IN(MODE_INSTANTIATED),     IN(MODE_INSTANTIATED)
#define ALLOWED_fmi2ExitInitializationMode  IN(MODE_INITIALIZATION),   IN(MODE_INITIALIZATION)
#define ALLOWED_fmi2Terminate               ANY_BUT_ERROR,             ANY_BUT_ERROR
#define ALLOWED_fmi2Reset                   ANYWHERE,                  ANYWHERE
#define ALLOWED_fmi2GetReal                 ANYWHERE,                  ANYWHERE
#define ALLOWED_fmi2GetInteger              ANYWHERE,                  ANYWHERE
#define ALLOWED_fmi2GetBoolean              ANYWHERE,                  ANYWHERE
#define ALLOWED_fmi2GetString               ANYWHERE,                  ANYWHERE
#define ALLOWED_fmi2SetReal                 ANY_BUT_ERROR,             ANY_BUT_ERROR
#define ALLOWED_fmi2SetInteger              ANY_BUT_ERROR,             ANY_BUT_ERROR
#define ALLOWED_fmi2SetBoolean              ANY_BUT_ERROR,             ANY_BUT_ERROR
#define ALLOWED_fmi2SetString               ANY_BUT_ERROR,             ANY_BUT_ERROR
#define ALLOWED_fmi2DoStep                  IN(MODE_STEPPING),         NOWHERE
#define ALLOWED_fmi2GetRealStatus           ANYWHERE,                  ANYWHERE
#define ALLOWED_fmi2GetBooleanStatus        ANYWHERE,                  ANYWHERE
#define ALLOWED_fmi2EnterEventMode          NOWHERE,                   ANY_BUT_ERROR
#define ALLOWED_fmi2NewDiscreteStates       NOWHERE,                   ANY_BUT_ERROR
#define ALLOWED_fmi2EnterContinuousTimeMode NOWHERE,                   ANY_BUT_ERROR
#define ALLOWED_fmi2CompletedIntegratorStep NOWHERE,                   ANY_BUT_ERROR
#define ALLOWED_fmi2SetTime                 NOWHERE,                   ANY_BUT_ERROR
#define ALLOWED_fmi2SetContinuousStates     NOWHERE,                   ANY_BUT_ERROR
#define ALLOWED_fmi2GetContinuousStates     NOWHERE,                   ANY_BUT_ERROR
#define ALLOWED_fmi2GetDerivatives          NOWHERE,                   ANY_BUT_ERROR
#define ALLOWED_fmi2GetEventIndicators      NOWHERE,                   ANY_BUT_ERROR
#define ALLOWED_fmi2GetNominalsOfContinuousStates NOWHERE,             ANY_BUT_ERROR

/* Where a variable may be set, by causality and variability (FMI 2.0 sections 3.2.3 and 4.2.4);
 * constants, outputs and locals never. */
#define SETTABLE_INPUT             (ANY_BUT_ERROR & ~IN(MODE_TERMINATED))
#define SETTABLE_FIXED_PARAMETER   BEFORE_STEPPING
#define SETTABLE_TUNABLE_PARAMETER ANY_BUT_ERROR

/* Where reading brings values up to date: the set-up runs again after a parameter changed (in
 * initialization), stale outputs are recomputed (model_update), on-demand ones computed. */
#define SETS_UP_WHEN_READ    IN(MODE_INITIALIZATION)
#define UPDATES_WHEN_READ    (IN(MODE_INITIALIZATION) | IN(MODE_STEPPING) | IN(MODE_EVENT) | \
                              IN(MODE_CONTINUOUS_TIME))
#define ON_DEMAND_WHEN_READ  (UPDATES_WHEN_READ | IN(MODE_TERMINATED))

static inline int in_states(const ModelInstance *m, unsigned states) {
    return (states & IN(m->mode)) != 0;
}

/* Logs why `function` may not be called now (naming the state and where it may be) and puts the
 * instance into the error state; returns fmi2Error. */
fmi2Status layer_refuse_call(ModelInstance *m, const char *function, unsigned co_simulation,
                             unsigned model_exchange);

static inline int layer_call_allowed(ModelInstance *m, const char *function, unsigned co_simulation,
                                     unsigned model_exchange) {
    if (in_states(m, m->type == fmi2ModelExchange ? model_exchange : co_simulation)) return 1;
    layer_refuse_call(m, function, co_simulation, model_exchange);
    return 0;
}

/* The first statement of every fmi2* function that takes an instance: `m` is the instance, the
 * call is checked against the row ALLOWED_<function>. (Inside another macro, use FMI2_CHECK_CALL
 * with #function and ALLOWED_##function: the FMI headers may define the function names as macros.) */
#define FMI2_BEGIN(c, function) FMI2_CHECK_CALL(c, #function, ALLOWED_##function)
#define FMI2_CHECK_CALL(c, name, allowed)                                        \
    ModelInstance *m = (ModelInstance *)(c);                                     \
    if (!m) return fmi2Error;                                                    \
    if (!layer_call_allowed(m, name, allowed)) return fmi2Error

/* fmi2OK when variable `info` may be set in the instance's state, else an error naming the
 * variable, the state and where it may be set. */
fmi2Status layer_check_settable(ModelInstance *m, const VarInfo *info);

#endif
