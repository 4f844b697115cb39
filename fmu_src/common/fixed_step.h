/* Fixed-step explicit Runge-Kutta integration of dx/dt = f(x) under inputs held over the step: the
 * one integrator of the bodies (xt28_body, the quarter-vehicle fixture). FMI-free.
 *
 *   RK4:      k1 = f(x), k2 = f(x + h/2 k1), k3 = f(x + h/2 k2), k4 = f(x + h k3),
 *             x <- x + h/6 (k1 + 2 k2 + 2 k3 + k4)
 *   midpoint: k1 = f(x), k2 = f(x + h/2 k1), x <- x + h k2
 */
#ifndef FIXED_STEP_H
#define FIXED_STEP_H

/* dx = f(x) under the held inputs: 0, or nonzero when f cannot be evaluated at x. */
typedef int (*StateDerivative)(const void *context, const double *x, double *dx);

typedef struct {
    int n;                        /* number of states */
    StateDerivative derivative;   /* f */
    StateDerivative first_stage;  /* f at a step's start state (it may reuse an evaluation made there
                                     before); NULL: derivative */
    const void *context;          /* passed to both */
} OdeSystem;

typedef enum { FIXED_STEP_MIDPOINT = 2, FIXED_STEP_RK4 = 4 } FixedStepMethod;

static inline int fixed_step_first_stage(const OdeSystem *s, const double *x, double *k1) {
    return (s->first_stage ? s->first_stage : s->derivative)(s->context, x, k1);
}

/* One RK4 step of size h on x; x is left as it was when a stage fails (nonzero return). */
static inline int fixed_step_rk4(const OdeSystem *s, double *x, double h) {
    const int n = s->n;
    double k1[n], k2[n], k3[n], k4[n], tmp[n];
    if (fixed_step_first_stage(s, x, k1)) return -1;
    for (int i = 0; i < n; i++) tmp[i] = x[i] + 0.5 * h * k1[i];
    if (s->derivative(s->context, tmp, k2)) return -1;
    for (int i = 0; i < n; i++) tmp[i] = x[i] + 0.5 * h * k2[i];
    if (s->derivative(s->context, tmp, k3)) return -1;
    for (int i = 0; i < n; i++) tmp[i] = x[i] + h * k3[i];
    if (s->derivative(s->context, tmp, k4)) return -1;
    for (int i = 0; i < n; i++) x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    return 0;
}

/* One explicit midpoint step of size h on x (two evaluations of f instead of four). */
static inline int fixed_step_midpoint(const OdeSystem *s, double *x, double h) {
    const int n = s->n;
    double k1[n], k2[n], tmp[n];
    if (fixed_step_first_stage(s, x, k1)) return -1;
    for (int i = 0; i < n; i++) tmp[i] = x[i] + 0.5 * h * k1[i];
    if (s->derivative(s->context, tmp, k2)) return -1;
    for (int i = 0; i < n; i++) x[i] += h * k2[i];
    return 0;
}

/* x from t to t + h (s) in `substeps` equal steps (at least one) of the method: 0, or -1 when f
 * failed (x is then the state the failing step started from). */
static inline int fixed_step_advance(const OdeSystem *s, FixedStepMethod method, double *x, double h,
                                     int substeps) {
    if (substeps < 1) substeps = 1;
    for (int i = 0; i < substeps; i++) {
        int failed = method == FIXED_STEP_MIDPOINT ? fixed_step_midpoint(s, x, h / substeps)
                                                   : fixed_step_rk4(s, x, h / substeps);
        if (failed) return -1;
    }
    return 0;
}

#endif
