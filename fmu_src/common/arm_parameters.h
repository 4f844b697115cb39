/* A model's pendulum-arm geometry and per-axle parameters, read from its variable table: shared by
 * the suspensions and the bodies that carry the usual arm parameters. Include after model.h;
 * geometry() uses the generated indices R_arm_length, R_arm_eye_distance, R_arm_mount_distance and
 * R_arm_mount_angle.
 */
#ifndef ARM_PARAMETERS_H
#define ARM_PARAMETERS_H

#include "pendulum_arm.h"

static inline ArmGeometry geometry(const ModelInstance *m) {
    ArmGeometry g = {m->r[R_arm_length], m->r[R_arm_eye_distance], m->r[R_arm_mount_distance],
                     m->r[R_arm_mount_angle]};
    return g;
}

/* The parameter of wheel w's axle: m->r[front] for W_FL and W_FR, m->r[middle] for W_ML and W_MR,
 * m->r[rear] for W_RL and W_RR. */
static inline double axle_value(const ModelInstance *m, int w, int front, int middle, int rear) {
    return m->r[w < W_ML ? front : (w < W_RL ? middle : rear)];
}

#endif
