/* Semi-active suspension (DESIGN.md §4, thesis §4.2.4, Eq. 31-32); the law is common/egh_law.h.
 *
 * Per wheel, vertical (quarter-vehicle) force pushing chassis and wheel apart:
 *     F_z = F_z,static + k (z_u - z_s) + c (zu' - zs'),
 * the passive suspension's spring and preload in parallel with a damper of damping c. The desired
 * damping is c_des = F_ctrl / (zu' - zs') when positive, clipped to [c_min, c_max], else c_min
 * (F_ctrl the EGH / L-EGH force); c follows c_des through a first-order lag, integrated exactly
 * (c <- c_des + (c - c_des) exp(-h / tau)) with c_des held over the step. A damper gives
 * F = c (zu' - zs') with c >= c_min >= 0, so its power on the masses, -c (zu' - zs')^2, is never > 0.
 * F_z is turned into the actuator force by the arm's motion ratio (pendulum_arm.h).
 *
 * States (priv): c per wheel, the tire-deflection filter per wheel. They are set from the settled
 * inputs at the first step (steady state), so a machine at rest stays at rest.
 */
#include <stdlib.h>

#include "model.h"
#include "egh_parameters.h"
#include "pendulum_arm.h"
#include "egh_law.h"

typedef struct {
    int started;                 /* states set from the inputs at the first step */
    double c[N_WHEELS];          /* applied damping, N s/m */
    double d_est[N_WHEELS];      /* estimated tire deflection, m */
    double d_est_static[N_WHEELS];
    double d_meas_static[N_WHEELS];
    double demand[N_WHEELS];
} State;


/* Applied vertical force with damping c, at the current inputs; also the damper part. */
static double applied_fz(const ModelInstance *m, const ArmGeometry *g, int w, double c, double *damper) {
    double a = m->r[R_arm_angle(w)], a0 = m->r[R_arm_mean_angle];
    double travel = g->length * (sin(a) - sin(a0));
    double v_rel = g->length * cos(a) * m->r[R_arm_rate(w)];
    double k = axle_value(m, w, R_k_front, R_k_middle, R_k_rear);
    *damper = c * v_rel;
    return static_fz(m, g, w) + k * travel + *damper;
}

static double tire_estimate(const ModelInstance *m, const ArmGeometry *g, int w, double c) {
    double damper;
    double mu = axle_value(m, w, R_unsprung_mass_front, R_unsprung_mass_middle, R_unsprung_mass_rear);
    return tire_force_estimate(mu, m->r[R_hub_az(w)], applied_fz(m, g, w, c, &damper), m->r[R_gravity]);
}

static double static_deflection_estimate(const ModelInstance *m, const ArmGeometry *g, int w) {
    double mu = axle_value(m, w, R_unsprung_mass_front, R_unsprung_mass_middle, R_unsprung_mass_rear);
    return (static_fz(m, g, w) + mu * m->r[R_gravity]) / m->r[R_tire_stiffness];
}

/* The law's feedback for wheel w from the sensor inputs and the deflection estimate. */
static EghFeedback feedback(const ModelInstance *m, const State *s, const ArmGeometry *g, int w,
                            double *v_rel) {
    double a = m->r[R_arm_angle(w)], a0 = m->r[R_arm_mean_angle];
    EghFeedback f;
    *v_rel = g->length * cos(a) * m->r[R_arm_rate(w)];
    f.zs_rate = m->r[R_chassis_vz(w)];
    f.zu_rate = f.zs_rate + *v_rel;
    f.zs_minus_zu = -g->length * (sin(a) - sin(a0));
    if (!s->started) f.zu_minus_zr = 0.0;
    else if (m->b[B_ideal_feedback]) f.zu_minus_zr = -(m->r[R_deflection(w)] - s->d_meas_static[w]);
    else f.zu_minus_zr = -(s->d_est[w] - s->d_est_static[w]);
    f.pitch = m->r[R_pitch];
    f.roll = m->r[R_roll];
    return f;
}

static void write_outputs(ModelInstance *m, const State *s) {
    ArmGeometry g = geometry(m);
    for (int w = 0; w < N_WHEELS; w++) {
        double a = m->r[R_arm_angle(w)], damper;
        double fz = applied_fz(m, &g, w, s->c[w], &damper);
        m->r[R_act_force(w)] = arm_actuator_force_from_vertical(&g, a, fz);
        m->r[R_stroke_z(w)] = g.length * (sin(a) - sin(m->r[R_arm_mean_angle]));
        m->r[R_damping(w)] = s->c[w];
        m->r[R_damper_force(w)] = damper;
        m->r[R_stroke_rate_z(w)] = g.length * cos(a) * m->r[R_arm_rate(w)];
        m->r[R_force_demand(w)] = s->demand[w];
        m->r[R_deflection_est(w)] = s->started ? s->d_est[w] : static_deflection_estimate(m, &g, w);
    }
}

fmi2Status model_update(ModelInstance *m) {
    write_outputs(m, (const State *)m->priv);
    return fmi2OK;
}

fmi2Status model_setup(ModelInstance *m) {
    ArmGeometry g = geometry(m);
    double a0 = m->r[R_arm_mean_angle];
    ARM_GEOMETRY_CHECK(m, g, a0);
    if (!(m->r[R_c_min] <= m->r[R_c_max]))
        return model_error(m, "susp_semiactive: parameters c_min = %g N.s/m > c_max = %g N.s/m "
                           "(need c_min <= c_max)", m->r[R_c_min], m->r[R_c_max]);
    if (!(m->r[R_damping_time_constant] >= 0.0) || !isfinite(m->r[R_damping_time_constant]))
        return model_error(m, "susp_semiactive: parameter damping_time_constant = %g s must be finite "
                           "and >= 0", m->r[R_damping_time_constant]);
    State *s = calloc(1, sizeof *s);
    if (!s) return model_error(m, "susp_semiactive: out of memory");
    m->priv = s;
    for (int w = 0; w < N_WHEELS; w++) s->c[w] = m->r[R_c_min];
    write_outputs(m, s);
    return fmi2OK;
}

fmi2Status model_step(ModelInstance *m, double h) {
    State *s = (State *)m->priv;
    ArmGeometry g = geometry(m);
    double tau_t = m->r[R_tire_damping] / m->r[R_tire_stiffness];
    double decay_c = lag_decay(h, m->r[R_damping_time_constant]);
    double decay_t = lag_decay(h, tau_t);
    if (!s->started) {
        for (int w = 0; w < N_WHEELS; w++) {
            s->d_est[w] = tire_estimate(m, &g, w, s->c[w]) / m->r[R_tire_stiffness];
            s->d_est_static[w] = static_deflection_estimate(m, &g, w);
            s->d_meas_static[w] = m->r[R_deflection(w)];
        }
        s->started = 1;
    }
    for (int w = 0; w < N_WHEELS; w++) {
        double v_rel;
        EghGains k = gains(m, w);
        EghFeedback f = feedback(m, s, &g, w, &v_rel);
        double demand = egh_force(&k, &f, lever_x(m, w), lever_y(m, w), levelled(m));
        double c_des = semiactive_damping(demand, v_rel, m->r[R_c_min], m->r[R_c_max]);
        double f_tire = tire_estimate(m, &g, w, s->c[w]);  /* with the damping applied over the last step */
        s->demand[w] = demand;
        s->d_est[w] = lag_advance(s->d_est[w], f_tire / m->r[R_tire_stiffness], decay_t);
        s->c[w] = lag_advance(s->c[w], c_des, decay_c);
    }
    write_outputs(m, s);
    return fmi2OK;
}

void model_cleanup(ModelInstance *m) {
    free(m->priv);
    m->priv = NULL;
}
