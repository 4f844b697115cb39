/* Parameter access shared by the controller FMUs that carry the EGH parameter set (susp_active,
 * susp_semiactive): the arm geometry, per-axle gains, levers and the static vertical force. Include
 * after model.h; it uses the generated R_* indices those two tables have in common.
 */
#ifndef EGH_PARAMETERS_H
#define EGH_PARAMETERS_H

#include "egh_law.h"
#include "pendulum_arm.h"

static ArmGeometry geometry(const ModelInstance *m) {
    ArmGeometry g = {m->r[R_arm_length], m->r[R_arm_eye_distance], m->r[R_arm_mount_distance],
                     m->r[R_arm_mount_angle]};
    return g;
}

static double axle_value(const ModelInstance *m, int w, int front, int middle, int rear) {
    return m->r[w < 2 ? front : (w < 4 ? middle : rear)];
}

static EghGains gains(const ModelInstance *m, int w) {
    EghGains g = {axle_value(m, w, R_b_s_front, R_b_s_middle, R_b_s_rear),
                  axle_value(m, w, R_b_g_front, R_b_g_middle, R_b_g_rear),
                  axle_value(m, w, R_k_g_front, R_k_g_middle, R_k_g_rear),
                  axle_value(m, w, R_b_p_front, R_b_p_middle, R_b_p_rear),
                  axle_value(m, w, R_k_c_front, R_k_c_middle, R_k_c_rear),
                  axle_value(m, w, R_k_l_front, R_k_l_middle, R_k_l_rear)};
    return g;
}

static double lever_x(const ModelInstance *m, int w) {
    return axle_value(m, w, R_lever_x_front, R_lever_x_middle, R_lever_x_rear);
}

static double lever_y(const ModelInstance *m, int w) {
    return (w % 2 == 0) ? m->r[R_lever_y_left] : m->r[R_lever_y_right];
}

static int levelled(const ModelInstance *m) { return m->s[S_control_law][0] == 'L'; }

static double static_fz(const ModelInstance *m, const ArmGeometry *g, int w) {
    return arm_vertical_force_from_actuator(g, m->r[R_arm_mean_angle], m->r[R_act_force_static(w)]);
}

#endif
