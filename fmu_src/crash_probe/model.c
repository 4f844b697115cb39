/* crash_probe: a test fixture that crashes or hangs in native code on demand (see model.yaml).
 * Used by tests/test_optimize.py to check that a dying or stuck worker costs only its evaluation.
 */
#include <signal.h>
#include <unistd.h>

#include "model.h"

fmi2Status model_setup(ModelInstance *m) {
    double value = m->r[R_value];
    if (value == m->r[R_crash_value]) raise(SIGSEGV);
    if (value == m->r[R_hang_value]) {
        for (;;) sleep(1);
    }
    m->r[R_y] = value;
    return fmi2OK;
}

fmi2Status model_update(ModelInstance *m) {
    m->r[R_y] = m->r[R_value];
    return fmi2OK;
}

fmi2Status model_step(ModelInstance *m, double h) {
    (void)h;
    return model_update(m);
}

void model_cleanup(ModelInstance *m) { (void)m; }
