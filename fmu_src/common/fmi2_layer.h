/* What the files of the FMI layer share with one another (a model sees only model.h):
 *
 *   fmi2_layer.c           instance life cycle and Co-Simulation (fmi2Instantiate ... fmi2DoStep)
 *   fmi2_states.h/.c       the state table: which function and which variable is allowed where
 *   fmi2_variables.c       fmi2Get* / fmi2Set*: value references, ranges, choices, up-to-date outputs
 *   fmi2_model_exchange.c  the Model Exchange functions
 *   fmi2_logging.c         messages through the importer's logger, the error state
 */
#ifndef FMI2_LAYER_H
#define FMI2_LAYER_H

#include "fmi2_states.h"
#include "model.h"

#define MESSAGE_SIZE 1024

/* ---- fmi2_logging.c -------------------------------------------------------------------------- */

/* Put the instance into the error state if `status` is an error; pass the status on. */
fmi2Status enter_error_mode_on_error(ModelInstance *m, fmi2Status status);

/* The error reply of a function this layer does not offer. */
fmi2Status layer_unsupported(fmi2Component c, const char *function);

/* ---- fmi2_states.c --------------------------------------------------------------------------- */

/* "instantiated", "initialization", ... : the state's name in messages. */
const char *layer_state_name(Mode mode);

/* ---- fmi2_variables.c ------------------------------------------------------------------------ */

char *layer_duplicate(const char *text);

/* Every variable to its start value, time 0, set-up due (at fmi2Instantiate and fmi2Reset). */
void layer_set_start_values(ModelInstance *m);

/* The model has just computed its outputs (all but the on-demand ones). */
void layer_outputs_refreshed(ModelInstance *m);

/* model_setup when a parameter changed since it last ran. */
fmi2Status layer_run_setup_if_needed(ModelInstance *m);

/* Bring the outputs up to date for a read in the current state (SETS_UP_WHEN_READ, UPDATES_WHEN_READ). */
fmi2Status layer_refresh_outputs(ModelInstance *m);

#endif
