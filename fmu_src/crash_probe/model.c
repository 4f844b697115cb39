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

#include <math.h>

static void output_at(ModelInstance *m, double t) {
    int diverged = m->r[R_nan_after] >= 0.0 && t >= m->r[R_nan_after];
    m->r[R_y] = diverged ? NAN : m->r[R_value];
}

fmi2Status model_update(ModelInstance *m) {
    output_at(m, m->time);
    return fmi2OK;
}

fmi2Status model_step(ModelInstance *m, double h) {
    if (m->r[R_crash_after] >= 0.0 && m->time >= m->r[R_crash_after]) raise(SIGSEGV);
    output_at(m, m->time + h);
    return fmi2OK;
}

void model_cleanup(ModelInstance *m) { (void)m; }
