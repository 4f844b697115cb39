/* Passive suspension : F_z = F_z,static + k (z_u - z_s) + c (z_u' - z_s'), with the
 * wheel travel relative to the chassis z_u - z_s = L (sin a - sin a0) and its rate L cos(a) a'.
 * F_z,static is the static actuator force turned vertical at the mean arm angle a0; the total F_z
 * is turned back into an actuator force by the motion ratio at the current angle. No state.
 */
#include "model.h"
#include "arm_parameters.h"
#include "pendulum_arm.h"

fmi2Status model_update(ModelInstance *m) {
    ArmGeometry g = geometry(m);
    double a0 = m->r[R_arm_mean_angle];
    for (int w = 0; w < N_WHEELS; w++) {
        double a = m->r[R_arm_angle(w)];
        double travel = g.length * (sin(a) - sin(a0));
        double travel_rate = g.length * cos(a) * m->r[R_arm_rate(w)];
        double k = axle_value(m, w, R_k_front, R_k_middle, R_k_rear);
        double c = axle_value(m, w, R_c_front, R_c_middle, R_c_rear);
        double fz_static = arm_vertical_force_from_actuator(&g, a0, m->r[R_act_force_static(w)]);
        double fz = fz_static + k * travel + c * travel_rate;
        m->r[R_act_force(w)] = arm_actuator_force_from_vertical(&g, a, fz);
        m->r[R_stroke_z(w)] = travel;
    }
    return fmi2OK;
}

fmi2Status model_setup(ModelInstance *m) {
    ArmGeometry g = geometry(m);
    double a0 = m->r[R_arm_mean_angle];
    ARM_GEOMETRY_CHECK(m, g, a0);
    return model_update(m);
}

fmi2Status model_step(ModelInstance *m, double h) {
    (void)h;
    return model_update(m);
}

void model_cleanup(ModelInstance *m) { (void)m; }
