/* The contract between the shared FMI 2.0 layer (fmi2_*.c, see fmi2_layer.h) and one model's physics.
 *
 * A model folder provides model_setup, model_update, model_step, model_cleanup (and
 * model_derivatives when it offers Model Exchange); the generated model_vars.h/.c give the variable
 * indices (R_*, I_*, B_*, S_*) and the table of names, causalities and start values.
 * See fmu_src/README.md.
 */
#ifndef MODEL_H
#define MODEL_H

#include <stddef.h>

#include "fmi2Functions.h"
#include "model_vars.h"

/* Wheel order of every per-wheel variable: R_x(w) = R_x_fl + w. */
enum { W_FL = 0, W_FR, W_ML, W_MR, W_RL, W_RR, N_WHEELS };

typedef enum {
    CAUSALITY_PARAMETER,
    CAUSALITY_CALCULATED_PARAMETER,
    CAUSALITY_INPUT,
    CAUSALITY_OUTPUT,
    CAUSALITY_LOCAL
} Causality;

typedef enum {
    VARIABILITY_CONSTANT,
    VARIABILITY_FIXED,
    VARIABILITY_TUNABLE,
    VARIABILITY_DISCRETE,
    VARIABILITY_CONTINUOUS
} Variability;

/* One row of the generated variable table. */
typedef struct {
    const char *name;
    Causality causality;
    Variability variability;
    double start;              /* Real, Integer and Boolean start values */
    const char *start_string;  /* String start value */
    int has_min, has_max;
    double min, max;
    const char *const *allowed; /* String choices (NULL-terminated), or NULL */
    int on_demand;             /* a Real output computed by model_on_demand only when read */
} VarInfo;

extern const VarInfo model_real_vars[];
extern const VarInfo model_integer_vars[];
extern const VarInfo model_boolean_vars[];
extern const VarInfo model_string_vars[];
extern const int model_state_index[];      /* R_ index of each continuous state */
extern const unsigned char model_real_plain_input[]; /* 1: a Real input without min/max */
extern const int model_derivative_index[]; /* R_ index of its derivative */

typedef enum {
    MODE_INSTANTIATED,
    MODE_INITIALIZATION,
    MODE_STEPPING,        /* Co-Simulation after initialization */
    MODE_EVENT,           /* Model Exchange */
    MODE_CONTINUOUS_TIME, /* Model Exchange */
    MODE_TERMINATED,
    MODE_ERROR
} Mode;

typedef struct ModelInstance {
    double r[N_REAL > 0 ? N_REAL : 1];
    int i[N_INTEGER > 0 ? N_INTEGER : 1];
    int b[N_BOOLEAN > 0 ? N_BOOLEAN : 1];
    char *s[N_STRING > 0 ? N_STRING : 1];
    double time;          /* s */
    char *resource_dir;   /* file-system path of the unpacked resources/ folder, or NULL */
    void *priv;           /* the model's own data, owned by model_setup / model_cleanup */
    int terminated;       /* set by model_step to end the simulation at m->time (its last successful
                           * time): fmi2DoStep returns fmi2Discard, fmi2Terminated is true */

    /* owned by the layer */
    char *instance_name;
    fmi2Type type;
    fmi2CallbackFunctions callbacks;
    int logging_on;
    Mode mode;
    int setup_needed;     /* a parameter changed since model_setup ran */
    int outputs_stale;    /* an input or state changed since the outputs were computed */
    int on_demand_stale;  /* the on-demand outputs lag the other outputs */
} ModelInstance;

/* Implemented by each model. */
fmi2Status model_setup(ModelInstance *m);
fmi2Status model_update(ModelInstance *m);
fmi2Status model_step(ModelInstance *m, double h);
void model_cleanup(ModelInstance *m);
#if MODEL_HAS_ME
fmi2Status model_derivatives(ModelInstance *m);
#endif
#if MODEL_HAS_ON_DEMAND
/* The outputs marked on_demand in model.yaml, consistent with the other outputs; the layer calls it
 * when one of them is read after a step or an update (costly diagnostics nobody may read). */
fmi2Status model_on_demand(ModelInstance *m);
#endif

/* Provided by the layer: log through the importer's logger. model_error returns fmi2Error, so a
 * model writes `return model_error(m, "parameter mass = %g must be > 0", m->r[R_mass]);`. */
fmi2Status model_error(ModelInstance *m, const char *format, ...)
    __attribute__((format(printf, 2, 3)));
void model_log(ModelInstance *m, const char *format, ...) __attribute__((format(printf, 2, 3)));

#endif
