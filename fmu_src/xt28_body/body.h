/*
 * XT28 vehicle body: non-linear 12-DOF multibody mechanics, free of any FMI dependency.
 *
 * Seven rigid bodies: the chassis (6 DOF, large rotations) and six arm units (pendulum arm plus
 * wheel, one revolute joint each about the chassis y axis).  Numeric Newton-Euler / Kane assembly
 * of M(q) du/dt = Q(q, u, inputs), solved by Cholesky per derivative evaluation.
 *
 * Frames: global ISO 8855 (X forward, Y left, Z up, gravity along -Z); chassis frame at the
 * chassis centre of mass, parallel to the design pose frame of configs/xt28.yaml.
 * R = Rz(yaw) Ry(pitch) Rx(roll) maps chassis components to global components.
 *
 * State vector (BODY_NSTATE = 25), in this order:
 *   q:  X, Y, Z (global chassis CoM position, m), yaw, pitch, roll (rad), arm angle x6 (rad)
 *   u:  vX, vY, vZ (global CoM velocity, m/s), wx, wy, wz (chassis angular velocity in chassis
 *       components, rad/s), arm rate x6 (rad/s)
 *   the drive servo's speed-error integral (m)
 * Wheels: fl fr ml mr rl rr (0..5).
 *
 * Inputs vector (BODY_NINPUT = 42): act_force x6 (N, along the actuator, > 0 pushes),
 *   tire_fx x6, tire_fy x6, tire_fz x6 (N, global components, acting on the hub),
 *   tire_mx x6, tire_my x6, tire_mz x6 (N.m, global components of the moment of the ground's
 *   forces about the hub; the part along the wheel's spin axis turns the freely spinning wheel and
 *   is not passed on).
 *
 * Reentrant: all data lives in the BodyModel a caller creates; no globals.
 */
#ifndef XT28_BODY_H
#define XT28_BODY_H

#include <stddef.h>

#define BODY_NWHEEL 6
#define BODY_NDOF 12
#define BODY_NSTATE 25
#define BODY_NINPUT 42
/** Index of the drive servo's speed-error integral in the state vector. */
#define BODY_DRIVE_STATE 24
/** Accelerations a derivative evaluation reports: seat specific force (3, chassis axes, m/s2,
 *  absolute, i.e. not yet minus its static value), hub global vertical acceleration (6, m/s2). */
#define BODY_NACCEL 9

/** Parameter vector order (the order of the parameters in model.yaml; units as there). */
enum BodyParam {
    BP_CHASSIS_MASS, BP_CHASSIS_CM_X, BP_CHASSIS_CM_Z,
    BP_CHASSIS_IXX, BP_CHASSIS_IYY, BP_CHASSIS_IZZ, BP_CHASSIS_IXZ,
    BP_AXLE_X_FRONT, BP_AXLE_X_MIDDLE, BP_AXLE_X_REAR, BP_TRACK,
    BP_ARM_LENGTH, BP_ARM_EYE_DISTANCE, BP_ARM_MOUNT_DISTANCE, BP_ARM_MOUNT_ANGLE,
    BP_ARM_MEAN_ANGLE, BP_ARM_DIRECTION_FRONT, BP_ARM_DIRECTION_MIDDLE, BP_ARM_DIRECTION_REAR,
    BP_ARM_MASS, BP_ARM_CM_DISTANCE, BP_ARM_INERTIA_ALONG, BP_ARM_INERTIA_LATERAL,
    BP_ARM_INERTIA_NORMAL, BP_WHEEL_MASS, BP_WHEEL_INERTIA_DIAMETER,
    BP_UNDERSIDE_BELOW_PIVOT, BP_DESIGN_HUB_HEIGHT, BP_TIRE_K_STATIC, BP_TIRE_R0,
    BP_SEAT_X, BP_SEAT_Y, BP_SEAT_Z, BP_SPEED, BP_DRIVE_DAMPING, BP_DRIVE_INTEGRAL_GAIN, BP_GRAVITY,
    BP_ARM_ANGLE_INIT, BP_INIT_ROLL_RATE, BP_INIT_PITCH_RATE, BP_INIT_YAW_RATE,
    BP_INIT_VZ, BP_INIT_ARM_RATE, BP_RELAXATION_RATE, BP_ROLLING_RESISTANCE, BP_ROLLING_SPEED,
    BP_ARMS_LOCKED,
    BP_COUNT
};

/** Output vector order of body_outputs (per-wheel blocks hold 6 values, fl..rr). */
enum BodyOutput {
    BO_SEAT_AX, BO_SEAT_AY, BO_SEAT_AZ,            /* specific force minus static value, m/s2 */
    BO_X_CM, BO_Y_CM, BO_Z_CM, BO_Z_CM_RATE,       /* m, m/s */
    BO_ROLL, BO_PITCH, BO_YAW,                     /* rad */
    BO_ROLL_RATE, BO_PITCH_RATE, BO_YAW_RATE,      /* chassis angular velocity, rad/s */
    BO_ENERGY,                                     /* J */
    BO_ANGMOM_X, BO_ANGMOM_Y, BO_ANGMOM_Z,         /* about the system CoM, global, kg.m2/s */
    BO_HUB_X = 17,
    BO_HUB_Y = BO_HUB_X + 6, BO_HUB_Z = BO_HUB_Y + 6,
    BO_HUB_VX = BO_HUB_Z + 6, BO_HUB_VY = BO_HUB_VX + 6, BO_HUB_VZ = BO_HUB_VY + 6,
    BO_HUB_AZ = BO_HUB_VZ + 6,
    BO_WHEEL_HEADING = BO_HUB_AZ + 6, BO_WHEEL_ROLL_RATE = BO_WHEEL_HEADING + 6,
    BO_ARM_ANGLE = BO_WHEEL_ROLL_RATE + 6, BO_ARM_RATE = BO_ARM_ANGLE + 6,
    BO_ACT_LENGTH = BO_ARM_RATE + 6, BO_ACT_RATE = BO_ACT_LENGTH + 6,
    BO_CHASSIS_VZ = BO_ACT_RATE + 6, BO_CLEARANCE = BO_CHASSIS_VZ + 6,
    BO_TIRE_FZ_STATIC = BO_CLEARANCE + 6, BO_ACT_FORCE_STATIC = BO_TIRE_FZ_STATIC + 6,
    BO_COUNT = BO_ACT_FORCE_STATIC + 6
};

typedef struct BodyModel BodyModel;

/** Size of the error-message buffer body_create writes into. */
#define BODY_ERRLEN 256

/**
 * Checks the parameters, derives the chassis-CoM-relative geometry and solves the static
 * equilibrium (arms at arm_angle_init, linear tire springs on flat ground, and when moving the
 * tires' rolling resistance at the hubs held by the drive servo's integral).
 * values: BP_COUNT doubles in enum BodyParam order.  Returns NULL on invalid parameters or a
 * non-converging equilibrium, with the reason (naming the variable and value) in err.
 */
BodyModel *body_create(const double *values, int nvalues, char *err, size_t errlen);
void body_destroy(BodyModel *model);

/** Initial state (BODY_NSTATE): static equilibrium plus the init_* velocities. */
void body_initial_state(const BodyModel *model, double *state);
/** The inputs (BODY_NINPUT) of the static equilibrium: the actuator forces, the tire loads W_i and,
 *  at the travel speed, the tires' rolling resistance against it (which the drive servo's integral
 *  state holds), the rest zero. */
void body_static_inputs(const BodyModel *model, double *inputs);

/**
 * dstate = f(state, inputs).  accel (BODY_NACCEL doubles, may be NULL) receives the seat
 * specific force and the hub vertical accelerations of this evaluation.
 * Returns 0, or -1 when the mass matrix is not positive definite.
 */
int body_derivatives(const BodyModel *model, const double *state, const double *inputs,
                     double *dstate, double *accel);

/** Over h (s) in nsub equal substeps under held inputs with RK4 (order 4) or the explicit midpoint
 *  rule (order 2, half the derivative evaluations).  dstate and accel (either may be NULL) receive
 *  the derivatives and accelerations at the final state under the same inputs; that evaluation is
 *  kept, and the next step's first stage, which starts from this state, reuses its state-only part
 *  (the factored mass matrix and the inertial forces).  -1 on failure. */
int body_step(BodyModel *model, double *state, const double *inputs, double h, int nsub,
              int order, double *dstate, double *accel);

/** Classic RK4 over h (s) in nsub equal substeps under held inputs; accel as in
 *  body_derivatives, evaluated at the final state.  Returns 0 or -1 (see body_derivatives). */
int body_rk4_step(BodyModel *model, double *state, const double *inputs, double h,
                  int nsub, double *accel);

/** Outputs (BO_COUNT, enum BodyOutput order) from the state and the accelerations of the last
 *  derivative evaluation (accel may be NULL: seat and hub accelerations are then 0). */
void body_outputs(const BodyModel *model, const double *state, const double *accel,
                  double *out);
/** body_outputs without BO_ENERGY and BO_ANGMOM_* (left as they are): what a step must refresh. */
void body_kinematic_outputs(const BodyModel *model, const double *state, const double *accel,
                            double *out);
/** Energy (J) and angular momentum about the system CoM (global axes, kg.m2/s) at `state`. */
void body_energy_and_momentum(const BodyModel *model, const double *state, double *energy,
                              double H[3]);

/** Mass matrix M(q) (12 x 12, row-major) as assembled, before arms_locked is applied. */
void body_mass_matrix(const BodyModel *model, const double *state, double *mass_matrix);

/** Actuator length (m) and its derivative dl/dalpha (m/rad) at arm angle alpha (rad). */
void body_actuator_length(const BodyModel *model, double alpha, double *length,
                          double *dlength_dalpha);

#endif
