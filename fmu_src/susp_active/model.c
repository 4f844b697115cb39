/* Active suspension (thesis §4.2.3, Eq. 27-30); the law is common/egh_law.h.
 *
 * Per wheel the vertical (quarter-vehicle) force is F_z,static + F, where F follows the EGH / L-EGH
 * force F_ctrl through a first-order lag (actuator dynamics), integrated exactly with F_ctrl held over
 * the step: F <- F_ctrl + (F - F_ctrl) exp(-h / tau). The lag acts on the control force in vertical
 * terms: lagging the whole actuator force instead would lag the static force through the
 * angle-dependent motion ratio and act as a spurious (phase-shifted) spring. The actuator force is
 * the motion ratio (pendulum_arm.h) at the current arm angle applied to F_z,static + F, limited to
 * |F_act| <= force_limit when that is > 0. No passive spring: k_c is the only spring.
 *
 * States (priv): the lagged control force (0 at setup: the machine starts in equilibrium) and the
 * tire-deflection filter per wheel, set from the settled inputs at the first step (steady state).
 */
#include <stdlib.h>

#include "model.h"
#include "egh_parameters.h"
#include "pendulum_arm.h"
#include "egh_law.h"

typedef struct {
    DeflectionEstimate est;
    double f_ctrl[N_WHEELS];     /* applied (lagged) vertical control force, N */
    double demand[N_WHEELS];     /* F_ctrl, N */
} State;

/* Actuator force for the vertical control force f_ctrl at the current arm angle: the motion ratio
 * applied to F_z,static + f_ctrl, limited to |F| <= force_limit when that is > 0. */
static double actuator_force(const ModelInstance *m, const ArmGeometry *g, int w, double f_ctrl) {
    double f_act = arm_actuator_force_from_vertical(g, m->r[R_arm_angle(w)], static_fz(m, g, w) + f_ctrl);
    double limit = m->r[R_force_limit];
    if (limit > 0.0) f_act = f_act > limit ? limit : (f_act < -limit ? -limit : f_act);
    return f_act;
}

static void write_outputs(ModelInstance *m, const void *state) {
    const State *s = state;
    ArmGeometry g = geometry(m);
    for (int w = 0; w < N_WHEELS; w++) {
        double a = m->r[R_arm_angle(w)];
        double f_act = actuator_force(m, &g, w, s->f_ctrl[w]);
        m->r[R_act_force(w)] = f_act;
        m->r[R_stroke_z(w)] = arm_travel(m, &g, w);
        m->r[R_force_demand(w)] = s->demand[w];
        m->r[R_force_z(w)] = arm_vertical_force_from_actuator(&g, a, f_act);
        m->r[R_deflection_est(w)] = deflection_output(&s->est, m, &g, w);
    }
}

fmi2Status model_setup(ModelInstance *m) {
    ArmGeometry g = geometry(m);
    double a0 = m->r[R_arm_mean_angle];
    ARM_GEOMETRY_CHECK(m, g, a0);
    if (!(m->r[R_force_time_constant] >= 0.0) || !isfinite(m->r[R_force_time_constant]))
        return model_error(m, "susp_active: parameter force_time_constant = %g s must be finite and >= 0",
                           m->r[R_force_time_constant]);
    if (!(m->r[R_force_limit] >= 0.0))
        return model_error(m, "susp_active: parameter force_limit = %g N must be >= 0 (0 = no limit)",
                           m->r[R_force_limit]);
    State *s = calloc(1, sizeof *s);
    if (!s) return model_error(m, "susp_active: out of memory");
    m->priv = s;
    write_outputs(m, s);
    return fmi2OK;
}

fmi2Status model_step(ModelInstance *m, double h) {
    State *s = (State *)m->priv;
    ArmGeometry g = geometry(m);
    double decay_f = lag_decay(h, m->r[R_force_time_constant]);
    double decay_t = lag_decay(h, m->r[R_tire_damping] / m->r[R_tire_stiffness]);
    double f_tire[N_WHEELS];
    for (int w = 0; w < N_WHEELS; w++) {  /* with the force applied over the last step */
        double fz = arm_vertical_force_from_actuator(&g, m->r[R_arm_angle(w)], actuator_force(m, &g, w, s->f_ctrl[w]));
        f_tire[w] = tire_force_estimate(unsprung_mass(m, w), m->r[R_hub_az(w)], fz, m->r[R_gravity]);
    }
    deflection_start(&s->est, m, &g, f_tire);
    for (int w = 0; w < N_WHEELS; w++) {
        EghGains k = gains(m, w);
        EghFeedback f = egh_feedback(m, &s->est, &g, w);
        s->demand[w] = egh_force(&k, &f, lever_x(m, w), lever_y(m, w), levelled(m));
        deflection_advance(&s->est, m, w, f_tire[w], decay_t);
        s->f_ctrl[w] = lag_advance(s->f_ctrl[w], s->demand[w], decay_f);
    }
    write_outputs(m, s);
    return fmi2OK;
}

void model_cleanup(ModelInstance *m) {
    free(m->priv);
    m->priv = NULL;
}
