/* The FMI layer's messages: through the importer's logger, errors always, the rest when debug
 * logging is on; and the error state an error leaves the instance in. */
#include <stdarg.h>
#include <stdio.h>

#include "fmi2_layer.h"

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

fmi2Status enter_error_mode_on_error(ModelInstance *m, fmi2Status status) {
    if (status >= fmi2Error) m->mode = MODE_ERROR;
    return status;
}

fmi2Status layer_unsupported(fmi2Component c, const char *function) {
    ModelInstance *m = (ModelInstance *)c;
    if (!m) return fmi2Error;
    return model_error(m, "%s is not supported by this FMU (see its model description)", function);
}
