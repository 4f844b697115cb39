/* Pendulum-arm kinematics shared by the body and the suspensions (thesis Table 2, the XT28 ECU source; docs/data-sources.md).
 *
 * Arm angle alpha [rad] from the chassis x axis, positive lifting the wheel towards the chassis.
 * Actuator between a chassis mount at distance b from the pivot and an eye on the arm at distance a:
 *     l(alpha)^2 = a^2 + b^2 - 2 a b cos(gamma0 - alpha).
 * Hub height above the pivot in chassis axes: L sin(alpha), L = pivot-to-wheel length.
 */
#ifndef PENDULUM_ARM_H
#define PENDULUM_ARM_H

#include <math.h>

typedef struct {
    double length;         /* pivot to wheel centre, m */
    double eye_distance;   /* pivot to actuator eye on the arm (a), m */
    double mount_distance; /* pivot to actuator mount on the chassis (b), m */
    double mount_angle;    /* gamma0, rad */
} ArmGeometry;

/* Actuator length [m] at arm angle alpha [rad]. */
static inline double arm_actuator_length(const ArmGeometry *g, double alpha) {
    double a = g->eye_distance, b = g->mount_distance;
    return sqrt(a * a + b * b - 2.0 * a * b * cos(g->mount_angle - alpha));
}

/* d l / d alpha [m/rad]: negative over the stroke (the actuator shortens as the wheel rises). */
static inline double arm_actuator_lever(const ArmGeometry *g, double alpha) {
    double a = g->eye_distance, b = g->mount_distance;
    return -a * b * sin(g->mount_angle - alpha) / arm_actuator_length(g, alpha);
}

/* d z_hub / d alpha [m/rad]: vertical hub travel relative to the chassis per radian of arm. */
static inline double arm_vertical_lever(const ArmGeometry *g, double alpha) {
    return g->length * cos(alpha);
}

/* Actuator force [N, positive pushing] that is equivalent, by virtual work, to a vertical force
 * F_z [N, pushing the wheel down and the chassis up] at the hub: F_act = -F_z (dz/da) / (dl/da). */
static inline double arm_actuator_force_from_vertical(const ArmGeometry *g, double alpha, double fz) {
    return -fz * arm_vertical_lever(g, alpha) / arm_actuator_lever(g, alpha);
}

/* The inverse: the vertical hub force equivalent to an actuator force. */
static inline double arm_vertical_force_from_actuator(const ArmGeometry *g, double alpha, double f_act) {
    return -f_act * arm_actuator_lever(g, alpha) / arm_vertical_lever(g, alpha);
}

/* Why the geometry cannot carry a wheel at arm angle alpha (no actuator length or lever, or the arm
 * vertical so that it has no vertical lever), or NULL when it can. */
static inline const char *arm_geometry_problem(const ArmGeometry *g, double alpha) {
    if (!(arm_actuator_length(g, alpha) > 0.0) || fabs(arm_actuator_lever(g, alpha)) < 1e-9)
        return "the actuator has no length or no lever";
    if (fabs(cos(alpha)) < 1e-6) return "the arm is vertical (no vertical lever)";
    return 0;
}

/* Check the geometry of a model with the usual arm parameters; a message naming them when it fails. */
#define ARM_GEOMETRY_CHECK(m, g, alpha)                                                             \
    do {                                                                                            \
        const char *arm_problem_ = arm_geometry_problem(&(g), (alpha));                           \
        if (arm_problem_)                                                                           \
            return model_error((m), "%s: arm geometry (arm_eye_distance %g m, arm_mount_distance %g m, " \
                               "arm_mount_angle %g rad) at arm_mean_angle = %g rad: %s",           \
                               MODEL_IDENTIFIER, (g).eye_distance, (g).mount_distance,            \
                               (g).mount_angle, (alpha), arm_problem_);                            \
    } while (0)

#endif
