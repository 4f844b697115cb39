/* The state table's one check and its messages (the table itself: fmi2_states.h). */
#include <stdio.h>
#include <string.h>

#include "fmi2_layer.h"

static const struct {
    const char *name;
    const char *entered_by;
} STATES[] = {
    [MODE_INSTANTIATED] = {"instantiated", "fmi2Instantiate or fmi2Reset"},
    [MODE_INITIALIZATION] = {"initialization", "fmi2EnterInitializationMode"},
    [MODE_STEPPING] = {"stepping", "fmi2ExitInitializationMode of a Co-Simulation instance"},
    [MODE_EVENT] = {"event", "fmi2ExitInitializationMode or fmi2EnterEventMode of a Model Exchange instance"},
    [MODE_CONTINUOUS_TIME] = {"continuous-time", "fmi2EnterContinuousTimeMode"},
    [MODE_TERMINATED] = {"terminated", "fmi2Terminate"},
    [MODE_ERROR] = {"error", "a call that failed"},
};

const char *layer_state_name(Mode mode) { return STATES[mode].name; }

/* "stepping (entered by fmi2ExitInitializationMode ...), ..." for the states of `states`. */
static void describe_states(unsigned states, char *text, size_t size) {
    text[0] = '\0';
    for (int mode = 0; mode <= MODE_ERROR; mode++) {
        if (!(states & IN(mode))) continue;
        size_t used = strlen(text);
        snprintf(text + used, size - used, "%s%s (entered by %s)", used ? ", " : "", STATES[mode].name,
                 STATES[mode].entered_by);
    }
}

static const char *kind_of_instance(fmi2Type type) {
    return type == fmi2ModelExchange ? "Model Exchange" : "Co-Simulation";
}

fmi2Status layer_refuse_call(ModelInstance *m, const char *function, unsigned co_simulation,
                             unsigned model_exchange) {
    if (m->mode == MODE_ERROR) {
        return model_error(m, "%s: called after an earlier error (the instance is in state 'error'); "
                           "fmi2Reset or free the instance", function);
    }
    unsigned allowed = m->type == fmi2ModelExchange ? model_exchange : co_simulation;
    if (allowed == NOWHERE) {
        fmi2Type other = m->type == fmi2ModelExchange ? fmi2CoSimulation : fmi2ModelExchange;
        return enter_error_mode_on_error(
            m, model_error(m, "%s needs a %s instance; this one is %s", function,
                           kind_of_instance(other), kind_of_instance(m->type)));
    }
    char where[MESSAGE_SIZE / 2];
    describe_states(allowed, where, sizeof where);
    return enter_error_mode_on_error(
        m, model_error(m, "%s is not allowed in state '%s'; it is allowed in: %s", function,
                       layer_state_name(m->mode), where));
}

static unsigned settable_states(const VarInfo *info) {
    if (info->variability == VARIABILITY_CONSTANT) return NOWHERE;
    switch (info->causality) {
        case CAUSALITY_INPUT: return SETTABLE_INPUT;
        case CAUSALITY_PARAMETER:
            return info->variability == VARIABILITY_TUNABLE ? SETTABLE_TUNABLE_PARAMETER
                                                            : SETTABLE_FIXED_PARAMETER;
        default: return NOWHERE;
    }
}

static const char *causality_name(Causality causality) {
    static const char *names[] = {"parameter", "calculatedParameter", "input", "output", "local"};
    return names[causality];
}

static const char *variability_name(Variability variability) {
    static const char *names[] = {"constant", "fixed", "tunable", "discrete", "continuous"};
    return names[variability];
}

fmi2Status layer_check_settable(ModelInstance *m, const VarInfo *info) {
    unsigned states = settable_states(info);
    if (in_states(m, states)) return fmi2OK;
    if (states == NOWHERE) {
        return model_error(m, "variable '%s' cannot be set now (state '%s') nor ever: its causality is "
                           "%s, its variability %s; only inputs, and parameters before initialization "
                           "ends, can be set", info->name, layer_state_name(m->mode),
                           causality_name(info->causality), variability_name(info->variability));
    }
    char where[MESSAGE_SIZE / 2];
    describe_states(states, where, sizeof where);
    return model_error(m, "variable '%s' cannot be set now (state '%s'): a %s %s can be set in: %s",
                       info->name, layer_state_name(m->mode), variability_name(info->variability),
                       causality_name(info->causality), where);
}
