/* Format an FMU's variadic log message in C and hand the finished text to one Python function.
 *
 * ctypes cannot receive C variadic arguments, and fmpy's own proxy keeps a single global Python
 * logger (the last one registered), which would send every FMU's messages to one place. Here the
 * componentEnvironment pointer carries the id of the message log that owns the instance.
 */
#include <stdarg.h>
#include <stdio.h>

#define EXPORT __attribute__((visibility("default")))

typedef void (*Receiver)(void *environment, const char *instance, int status, const char *category,
                         const char *message);

static Receiver receiver;

EXPORT void cosim_set_log_receiver(Receiver r) { receiver = r; }

EXPORT void cosim_log(void *environment, const char *instance, int status, const char *category,
                      const char *format, ...) {
    char message[4096];
    va_list args;
    va_start(args, format);
    vsnprintf(message, sizeof message, format ? format : "", args);
    va_end(args);
    if (receiver) receiver(environment, instance, status, category, message);
}
