/*
 * XT28 vehicle body: mechanics (see body.h for frames, state and conventions).
 *
 * Generalized speeds u = (v global, omega chassis, alpha_dot x6).  For every body b with mass m,
 * CoM r (chassis components, relative to the chassis CoM) and inertia I (chassis components):
 *   v_b     = Jv u,      Jv = [R^T | -skew(r) | dr/dalpha in column 6+i]
 *   omega_b = Jw u,      Jw = [0   | I3       | (0, -s_i, 0) in column 6+i]
 *   M  = sum m Jv^T Jv + Jw^T I Jw
 *   Q  = sum Jv^T m (g - a_bias) - Jw^T (I alpha_bias + omega_b x I omega_b) + sum Jhub^T F_hub
 *        + F_act dl/dalpha on alpha_i
 * with a_bias = w x (w x r) + 2 w x (dr alpha_dot) + d2r alpha_dot^2 and
 * alpha_bias = w x (-s_i alpha_dot y) (the accelerations at du/dt = 0).
 */
#include "body.h"
#include "fixed_step.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define NW BODY_NWHEEL
#define NDOF BODY_NDOF
#define NBODY (1 + NW)
/* Index of the first generalized speed in the state vector. */
#define U0 NDOF
/* Compact Jacobian: 6 chassis columns plus the body's own arm column. */

/** Axle of wheel w (0 front, 1 middle, 2 rear) and its side (+1 left, -1 right). */
static int wheel_axle(int w) { return w / 2; }
static double wheel_side(int w) { return (w % 2 == 0) ? 1.0 : -1.0; }

struct BodyModel {
    double param[BP_COUNT];
    double chassis_mass;             /* kg */
    double chassis_inertia[3][3];    /* about the chassis CoM, chassis axes, kg.m2 */
    double unit_mass;                /* arm + wheel, kg */
    double unit_cm_distance;         /* pivot to the unit's CoM along the arm, m */
    double unit_inertia_arm[3];      /* about the unit CoM in the arm frame (d, y, d x y), kg.m2 */
    double total_mass;               /* kg */
    double arm_length;               /* pivot to hub, m */
    double arm_direction[NW];        /* +1 leading arm, -1 trailing arm */
    double pivot[NW][3];             /* chassis-CoM-relative, chassis axes, m */
    double unit_point[NW][3];        /* design x/y of the wheel at pivot height, m */
    double seat[3];                  /* seat point, chassis-CoM-relative, m */
    double gravity;                  /* m/s2 */
    int arms_locked;
    double state0[BODY_NSTATE];      /* initial state */
    double rest_state[BODY_NSTATE];  /* static equilibrium (u = speed along X only) */
    double tire_fz_static[NW];       /* N */
    double act_force_static[NW];     /* N */
    double seat_force_static[3];     /* seat specific force at rest, chassis axes, m/s2 */
    double cos_mount, sin_mount;     /* cos and sin of the actuator law's gamma0 (arm_mount_angle) */
    int last_valid;                  /* `last` holds the evaluation at the end of the last step */
    struct PreparedState *last;
};

/* Parameter names for error messages (read-only table, not state). */
static const char *const param_names[BP_COUNT] = {
    "chassis_mass", "chassis_cm_x", "chassis_cm_z", "chassis_Ixx", "chassis_Iyy",
    "chassis_Izz", "chassis_Ixz", "axle_x_front", "axle_x_middle", "axle_x_rear", "track",
    "arm_length", "arm_eye_distance", "arm_mount_distance", "arm_mount_angle", "arm_mean_angle",
    "arm_direction_front", "arm_direction_middle", "arm_direction_rear", "arm_mass",
    "arm_cm_distance", "arm_inertia_along", "arm_inertia_lateral", "arm_inertia_normal",
    "wheel_mass", "wheel_inertia_diameter", "underside_below_pivot", "design_hub_height",
    "tire_k_static", "tire_r0", "seat_x", "seat_y", "seat_z", "speed", "drive_damping",
    "drive_integral_gain", "gravity", "arm_angle_init", "init_roll_rate", "init_pitch_rate", "init_yaw_rate",
    "init_vz", "init_arm_rate", "relaxation_rate", "rolling_resistance", "rolling_speed", "arms_locked",
};

/* ------------------------------------------------------------------ small vector algebra */

static void cross(const double a[3], const double b[3], double out[3])
{
    double x = a[1] * b[2] - a[2] * b[1];
    double y = a[2] * b[0] - a[0] * b[2];
    double z = a[0] * b[1] - a[1] * b[0];
    out[0] = x; out[1] = y; out[2] = z;
}

static double dot(const double a[3], const double b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

static void mat_vec(const double A[3][3], const double x[3], double out[3])
{
    for (int i = 0; i < 3; i++) out[i] = A[i][0] * x[0] + A[i][1] * x[1] + A[i][2] * x[2];
}

/** out = A^T x */
static void mat_t_vec(const double A[3][3], const double x[3], double out[3])
{
    for (int i = 0; i < 3; i++) out[i] = A[0][i] * x[0] + A[1][i] * x[1] + A[2][i] * x[2];
}

/** R = Rz(yaw) Ry(pitch) Rx(roll): chassis components -> global components, from the cos and sin
 *  of yaw, pitch and roll. */
static void rotation_from(double cy, double sy, double cp, double sp, double cr, double sr,
                          double R[3][3])
{
    R[0][0] = cy * cp; R[0][1] = cy * sp * sr - sy * cr; R[0][2] = cy * sp * cr + sy * sr;
    R[1][0] = sy * cp; R[1][1] = sy * sp * sr + cy * cr; R[1][2] = sy * sp * cr - cy * sr;
    R[2][0] = -sp;     R[2][1] = cp * sr;                R[2][2] = cp * cr;
}

/* ------------------------------------------------------------------ arm geometry */

/** Arm direction d(alpha) = (s cos a, 0, sin a) and its first and second alpha-derivatives, from
 *  c = cos(alpha) and sn = sin(alpha) (computed once per arm and derivative evaluation). */
static void arm_direction_cs(double s, double c, double sn, double d[3], double dd[3], double ddd[3])
{
    d[0] = s * c;      d[1] = 0.0; d[2] = sn;
    dd[0] = -s * sn;   dd[1] = 0.0; dd[2] = c;
    ddd[0] = -s * c;   ddd[1] = 0.0; ddd[2] = -sn;
}

static void arm_direction(double s, double alpha, double d[3], double dd[3], double ddd[3])
{
    arm_direction_cs(s, cos(alpha), sin(alpha), d, dd, ddd);
}

/** Actuator length l (m) and dl/dalpha (m/rad): l^2 = a^2 + b^2 - 2ab cos(gamma0 - alpha), from
 *  cos/sin of alpha and of gamma0 (cos(g0 - a) = cg cA + sg sA, sin(g0 - a) = sg cA - cg sA). */
static void actuator_length_cs(const double *p, double cos_g0, double sin_g0, double c, double sn,
                               double *length, double *dlength)
{
    double a = p[BP_ARM_EYE_DISTANCE], b = p[BP_ARM_MOUNT_DISTANCE];
    double l2 = a * a + b * b - 2.0 * a * b * (cos_g0 * c + sin_g0 * sn);
    double l = sqrt(l2 > 0.0 ? l2 : 0.0);
    *length = l;
    *dlength = (l > 0.0) ? -a * b * (sin_g0 * c - cos_g0 * sn) / l : 0.0;
}

static void actuator_length(const double *p, double alpha, double *length, double *dlength)
{
    actuator_length_cs(p, cos(p[BP_ARM_MOUNT_ANGLE]), sin(p[BP_ARM_MOUNT_ANGLE]), cos(alpha), sin(alpha),
                       length, dlength);
}

void body_actuator_length(const BodyModel *model, double alpha, double *length,
                          double *dlength_dalpha)
{
    actuator_length(model->param, alpha, length, dlength_dalpha);
}

/** Hub position (chassis-CoM-relative, chassis axes) and its alpha-derivatives. */
static void hub_position_cs(const BodyModel *m, int w, double c, double sn, double r[3], double dr[3],
                            double ddr[3])
{
    double d[3], dd[3], ddd[3];
    arm_direction_cs(m->arm_direction[w], c, sn, d, dd, ddd);
    for (int k = 0; k < 3; k++) {
        r[k] = m->pivot[w][k] + m->arm_length * d[k];
        dr[k] = m->arm_length * dd[k];
        ddr[k] = m->arm_length * ddd[k];
    }
}

/* ------------------------------------------------------------------ bodies and Jacobians */

/** One rigid body at the current configuration (chassis axes, relative to the chassis CoM). */
typedef struct {
    double mass;            /* kg */
    double r[3];            /* CoM position, m */
    double dr[3];           /* dr/dalpha, m/rad (0 for the chassis) */
    double ddr[3];          /* d2r/dalpha2, m/rad2 */
    double inertia[3][3];   /* about the CoM, kg.m2 */
    double rel_rate_y;      /* relative angular velocity = rel_rate_y * alpha_dot about y */
    int arm;                /* wheel index of its arm, -1 for the chassis */
} BodyPose;

/** Chassis quantities shared by every body in one evaluation. */
typedef struct {
    double R[3][3];      /* chassis -> global */
    double omega[3];     /* chassis angular velocity, chassis axes, rad/s */
    double vel_c[3];     /* chassis CoM velocity, chassis axes, m/s */
    double grav_c[3];    /* gravitational acceleration, chassis axes, m/s2 */
    double cos_arm[NW];  /* cos and sin of each arm angle, computed once per evaluation */
    double sin_arm[NW];
    double cos_pitch, sin_pitch, cos_roll, sin_roll;
    /* per wheel, from the arm angle: hub position (chassis-CoM-relative, chassis axes) and its first
     * and second alpha-derivatives, actuator length l and dl/dalpha */
    double hub_r[NW][3], hub_dr[NW][3], hub_ddr[NW][3];
    double act_length[NW], act_dlength[NW];
} ChassisState;

static void chassis_state(const BodyModel *m, const double *state, ChassisState *cs)
{
    const double g_global[3] = {0.0, 0.0, -m->gravity};
    double cy = cos(state[3]), sy = sin(state[3]), cp = cos(state[4]), sp = sin(state[4]);
    double cr = cos(state[5]), sr = sin(state[5]);
    rotation_from(cy, sy, cp, sp, cr, sr, cs->R);
    cs->cos_pitch = cp; cs->sin_pitch = sp; cs->cos_roll = cr; cs->sin_roll = sr;
    memcpy(cs->omega, state + U0 + 3, sizeof cs->omega);
    mat_t_vec(cs->R, state + U0, cs->vel_c);
    mat_t_vec(cs->R, g_global, cs->grav_c);
    for (int w = 0; w < NW; w++) {
        cs->cos_arm[w] = cos(state[6 + w]);
        cs->sin_arm[w] = sin(state[6 + w]);
        hub_position_cs(m, w, cs->cos_arm[w], cs->sin_arm[w], cs->hub_r[w], cs->hub_dr[w], cs->hub_ddr[w]);
        actuator_length_cs(m->param, m->cos_mount, m->sin_mount, cs->cos_arm[w], cs->sin_arm[w],
                           &cs->act_length[w], &cs->act_dlength[w]);
    }
}

static void chassis_pose(const BodyModel *m, BodyPose *b)
{
    memset(b, 0, sizeof *b);
    b->mass = m->chassis_mass;
    memcpy(b->inertia, m->chassis_inertia, sizeof b->inertia);
    b->arm = -1;
}

/** Arm unit w (arm + wheel as one rigid body) at the arm angle whose cos and sin are c, sn. */
static void arm_unit_pose(const BodyModel *m, int w, double c, double sn, BodyPose *b)
{
    double d[3], dd[3], ddd[3], n[3];
    const double y[3] = {0.0, 1.0, 0.0};
    double s = m->arm_direction[w];
    arm_direction_cs(s, c, sn, d, dd, ddd);
    cross(d, y, n);
    b->mass = m->unit_mass;
    for (int k = 0; k < 3; k++) {
        b->r[k] = m->pivot[w][k] + m->unit_cm_distance * d[k];
        b->dr[k] = m->unit_cm_distance * dd[k];
        b->ddr[k] = m->unit_cm_distance * ddd[k];
    }
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            b->inertia[i][j] = m->unit_inertia_arm[0] * d[i] * d[j]
                             + m->unit_inertia_arm[1] * y[i] * y[j]
                             + m->unit_inertia_arm[2] * n[i] * n[j];
    b->rel_rate_y = -s;
    b->arm = w;
}

static void body_pose(const BodyModel *m, const ChassisState *cs, int index, BodyPose *b)
{
    if (index == 0) chassis_pose(m, b);
    else arm_unit_pose(m, index - 1, cs->cos_arm[index - 1], cs->sin_arm[index - 1], b);
}

/** Generalized-speed index of compact column j for a body/point on arm `arm` (-1: none). */
/** Arm rate of the body's own arm (0 for the chassis). */
static double own_arm_rate(const double *state, int arm)
{
    return (arm < 0) ? 0.0 : state[U0 + 6 + arm];
}

/** Body CoM velocity and angular velocity, chassis axes. */
static void body_velocity(const ChassisState *cs, const BodyPose *b, const double *state,
                          double v[3], double w[3])
{
    double rate = own_arm_rate(state, b->arm);
    cross(cs->omega, b->r, v);
    for (int k = 0; k < 3; k++) v[k] += cs->vel_c[k] + b->dr[k] * rate;
    memcpy(w, cs->omega, sizeof(double) * 3);
    w[1] += b->rel_rate_y * rate;
}

/* ------------------------------------------------------------------ assembly */

/* The hot path: M(q) and Q(q, u) in closed form for this topology (a chassis and six arm units on
 * revolute joints about the chassis y axis), instead of generic per-body Jacobian products:
 *   - the arms do not couple with each other, so M = [A B; B^T D] with D diagonal (6 x 6), and
 *     M x = Q is solved through the 6 x 6 Schur complement S = A - B D^-1 B^T;
 *   - sums over the bodies are taken before the rotation to global axes: the translational rows
 *     need R (sum of forces) and R S(sum of m r) once, not once per body;
 *   - an arm unit's d(alpha) has no y component, so its inertia has four non-zero entries.
 * The generic per-body code (body_pose, body_velocity) remains for the energy and angular momentum,
 * which the conservation tests compare against this path. */

/** Blocks of M(q), the inertial and gravity part of Q(q, u), and the factorization for solving. */
typedef struct PreparedState {
    double state[BODY_NSTATE];
    ChassisState cs;
    double A[6][6];              /* chassis block of M; its lower triangle becomes chol(S) */
    double B[NW][6];             /* arm column of M: M[0..5][6 + w] (0 when arms_locked) */
    double inv_d[NW];            /* 1 / M[6 + w][6 + w] (1 when arms_locked) */
    double inv_l[6];             /* 1 / diagonal of chol(S) */
    double Q_inertial[NDOF];     /* N, N.m: inertial and gravity generalized forces */
} PreparedState;

/** Inertia of arm unit w about its CoM (chassis axes): Ia d d^T + Iy y y^T + In n n^T with
 *  d = (s c, 0, sn), n = d x y = (-sn, 0, s c); returns Ixx, Izz, Ixz (Iyy = Iy, the rest 0). */
static void arm_unit_inertia(const BodyModel *m, double s, double c, double sn, double *ixx,
                             double *izz, double *ixz)
{
    const double *I = m->unit_inertia_arm;
    *ixx = I[0] * c * c + I[2] * sn * sn;
    *izz = I[0] * sn * sn + I[2] * c * c;
    *ixz = s * c * sn * (I[0] - I[2]);
}

static void assemble_inertia(const BodyModel *m, const double *state, PreparedState *p)
{
    ChassisState *cs = &p->cs;
    const double *om = cs->omega;
    const double mu = m->unit_mass, rho = m->unit_cm_distance, iyy = m->unit_inertia_arm[1];
    double force[3], torque[3], sum_mr[3] = {0.0, 0.0, 0.0}, J[3][3], Iw[3], gyro[3];
    memcpy(p->state, state, sizeof p->state);
    chassis_state(m, state, cs);

    /* the chassis: r = 0, angular velocity omega */
    mat_vec(m->chassis_inertia, om, Iw);
    cross(om, Iw, gyro);
    for (int k = 0; k < 3; k++) {
        force[k] = m->chassis_mass * cs->grav_c[k];
        torque[k] = -gyro[k];
    }
    memcpy(J, m->chassis_inertia, sizeof J);

    for (int w = 0; w < NW; w++) {
        double s = m->arm_direction[w], c = cs->cos_arm[w], sn = cs->sin_arm[w];
        double rate = state[U0 + 6 + w], rel = -s * rate;   /* own angular velocity: rel about y */
        double d[3] = {s * c, 0.0, sn}, r[3], dr[3], f[3], wxr[3], a[3], cor[3], v_rel[3], rxf[3];
        double ixx, izz, ixz, rxdr[3], Rdr[3];
        for (int k = 0; k < 3; k++) r[k] = m->pivot[w][k] + rho * d[k];
        dr[0] = -rho * s * sn; dr[1] = 0.0; dr[2] = rho * c;
        arm_unit_inertia(m, s, c, sn, &ixx, &izz, &ixz);

        /* force m (g - a_bias), a_bias = w x (w x r) + 2 w x (dr rate) + ddr rate^2, ddr = -rho d */
        cross(om, r, wxr);
        cross(om, wxr, a);
        for (int k = 0; k < 3; k++) v_rel[k] = dr[k] * rate;
        cross(om, v_rel, cor);
        for (int k = 0; k < 3; k++) f[k] = mu * (cs->grav_c[k] - (a[k] + 2.0 * cor[k] - rho * d[k] * rate * rate));

        /* torque -(I alpha_bias + w_b x I w_b), w_b = w + (0, rel, 0), alpha_bias = w x (0, rel, 0) */
        double wb[3] = {om[0], om[1] + rel, om[2]};
        double Iwb[3] = {ixx * wb[0] + ixz * wb[2], iyy * wb[1], ixz * wb[0] + izz * wb[2]};
        double ab0 = -om[2] * rel, ab2 = om[0] * rel;
        double t[3];
        cross(wb, Iwb, gyro);
        t[0] = -(ixx * ab0 + ixz * ab2 + gyro[0]);
        t[1] = -gyro[1];
        t[2] = -(ixz * ab0 + izz * ab2 + gyro[2]);

        cross(r, f, rxf);
        for (int k = 0; k < 3; k++) {
            force[k] += f[k];
            torque[k] += rxf[k] + t[k];
            sum_mr[k] += mu * r[k];
        }
        p->Q_inertial[6 + w] = dot(dr, f) - s * t[1];

        /* M: m (|r|^2 I - r r^T) + I_b on the rotation; the arm column and diagonal */
        double rr = dot(r, r);
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++) J[i][j] += mu * ((i == j ? rr : 0.0) - r[i] * r[j]);
        J[0][0] += ixx; J[1][1] += iyy; J[2][2] += izz; J[0][2] += ixz; J[2][0] += ixz;
        mat_vec(cs->R, dr, Rdr);
        cross(r, dr, rxdr);
        for (int k = 0; k < 3; k++) {
            p->B[w][k] = mu * Rdr[k];
            p->B[w][3 + k] = mu * rxdr[k];
        }
        p->B[w][4] -= s * iyy;
        p->inv_d[w] = 1.0 / (mu * dot(dr, dr) + iyy);
    }

    mat_vec(cs->R, force, p->Q_inertial);
    memcpy(p->Q_inertial + 3, torque, sizeof torque);
    /* translation block: total mass; coupling R S(sum m r), S(r) = -skew(r) */
    const double S[3][3] = {{0.0, sum_mr[2], -sum_mr[1]}, {-sum_mr[2], 0.0, sum_mr[0]},
                            {sum_mr[1], -sum_mr[0], 0.0}};
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            double RS = cs->R[i][0] * S[0][j] + cs->R[i][1] * S[1][j] + cs->R[i][2] * S[2][j];
            p->A[i][j] = (i == j) ? m->total_mass : 0.0;
            p->A[i][3 + j] = RS;
            p->A[3 + j][i] = RS;
            p->A[3 + i][3 + j] = J[i][j];
        }
}

/** S = A - B D^-1 B^T factored in place into A's lower triangle.  -1 if M is not positive definite. */
static int factor_schur(PreparedState *p)
{
    double (*L)[6] = p->A;
    for (int w = 0; w < NW; w++) {
        if (!(p->inv_d[w] > 0.0)) return -1;
        for (int i = 0; i < 6; i++) {
            double bi = p->B[w][i] * p->inv_d[w];
            for (int j = 0; j <= i; j++) L[i][j] -= bi * p->B[w][j];
        }
    }
    for (int j = 0; j < 6; j++) {
        double diag = L[j][j];
        for (int k = 0; k < j; k++) diag -= L[j][k] * L[j][k];
        if (!(diag > 0.0)) return -1;
        L[j][j] = sqrt(diag);
        double inv = p->inv_l[j] = 1.0 / L[j][j];
        for (int i = j + 1; i < 6; i++) {
            double sum = L[i][j];
            for (int k = 0; k < j; k++) sum -= L[i][k] * L[j][k];
            L[i][j] = sum * inv;
        }
    }
    return 0;
}

/** Solves M x = Q in place through the Schur complement: S x_c = Q_c - B D^-1 Q_a, then
 *  x_a = D^-1 (Q_a - B^T x_c). */
static void solve_schur(const PreparedState *p, double Q[NDOF])
{
    const double (*L)[6] = (const double (*)[6])p->A;
    double x[6];
    for (int i = 0; i < 6; i++) x[i] = Q[i];
    for (int w = 0; w < NW; w++) {
        double y = Q[6 + w] * p->inv_d[w];
        for (int i = 0; i < 6; i++) x[i] -= p->B[w][i] * y;
    }
    for (int i = 0; i < 6; i++) {
        for (int k = 0; k < i; k++) x[i] -= L[i][k] * x[k];
        x[i] *= p->inv_l[i];
    }
    for (int i = 5; i >= 0; i--) {
        for (int k = i + 1; k < 6; k++) x[i] -= L[k][i] * x[k];
        x[i] *= p->inv_l[i];
    }
    for (int w = 0; w < NW; w++) {
        double bx = 0.0;
        for (int i = 0; i < 6; i++) bx += p->B[w][i] * x[i];
        Q[6 + w] = (Q[6 + w] - bx) * p->inv_d[w];
    }
    memcpy(Q, x, sizeof x);
}

/** The state-only half of an evaluation at `state`.  -1 if M is not positive definite. */
static int prepare(const BodyModel *m, const double *state, PreparedState *p)
{
    assemble_inertia(m, state, p);
    if (m->arms_locked)
        for (int w = 0; w < NW; w++) {
            memset(p->B[w], 0, sizeof p->B[w]);
            p->inv_d[w] = 1.0;
        }
    return factor_schur(p);
}

/** Tire, drive and actuator forces: at hub w a force F (chassis axes) adds R F on the translation,
 *  r x F on the rotation, dr/dalpha . F on the arm; the actuator adds F_act dl/dalpha.  The tire's
 *  moment about the hub acts on the arm unit, which carries it to the chassis, except its part
 *  along the spin axis (chassis y), which only turns the freely spinning wheel.  The drive servo
 *  (a proportional-integral speed control) pushes the hubs along the chassis x axis. */
static void add_applied_forces(const BodyModel *m, const ChassisState *cs, const double *state,
                               const double *inputs, double Q[NDOF])
{
    const double *p = m->param;
    double drive = -(p[BP_DRIVE_DAMPING] * (state[U0] - p[BP_SPEED])
                     + p[BP_DRIVE_INTEGRAL_GAIN] * state[BODY_DRIVE_STATE]) / NW;   /* N per hub */
    double tire_moment[3] = {0.0, 0.0, 0.0}, tire_moment_c[3];
    for (int w = 0; w < NW; w++) {
        const double tire_global[3] = {inputs[NW + w], inputs[2 * NW + w], inputs[3 * NW + w]};
        double F[3], moment[3];
        mat_t_vec(cs->R, tire_global, F);
        F[0] += drive;
        cross(cs->hub_r[w], F, moment);
        for (int k = 0; k < 3; k++) {
            Q[k] += tire_global[k] + cs->R[k][0] * drive;
            Q[3 + k] += moment[k];
            tire_moment[k] += inputs[(4 + k) * NW + w];
        }
        Q[6 + w] += dot(cs->hub_dr[w], F) + inputs[w] * cs->act_dlength[w];
    }
    mat_t_vec(cs->R, tire_moment, tire_moment_c);   /* the six act on the chassis alike: sum first */
    Q[3] += tire_moment_c[0];
    Q[5] += tire_moment_c[2];
}

/** Euler-angle rates (yaw, pitch, roll) from the chassis angular velocity (ZYX inverse). */
static void euler_rates(const ChassisState *cs, const double w[3], double rates[3])
{
    double cr = cs->cos_roll, sr = cs->sin_roll;
    double yz = w[1] * sr + w[2] * cr;
    rates[0] = yz / cs->cos_pitch;
    rates[1] = w[1] * cr - w[2] * sr;
    rates[2] = w[0] + yz * cs->sin_pitch / cs->cos_pitch;
}

/* ------------------------------------------------------------------ accelerations */

/** Acceleration (chassis axes) of a chassis-fixed point r, from the chassis accelerations. */
static void chassis_point_acceleration(const ChassisState *cs, const double acc_c[3],
                                       const double wdot[3], const double r[3], double a[3])
{
    double t1[3], wxr[3], t2[3];
    cross(wdot, r, t1);
    cross(cs->omega, r, wxr);
    cross(cs->omega, wxr, t2);
    for (int k = 0; k < 3; k++) a[k] = acc_c[k] + t1[k] + t2[k];
}

/** Seat specific force (chassis axes) and hub vertical accelerations (global) into accel. */
static void accelerations(const BodyModel *m, const ChassisState *cs, const double *state,
                          const double *du, double *accel)
{
    double acc_c[3], seat_a[3];
    mat_t_vec(cs->R, du, acc_c);
    chassis_point_acceleration(cs, acc_c, du + 3, m->seat, seat_a);
    for (int k = 0; k < 3; k++) accel[k] = seat_a[k] - cs->grav_c[k];
    for (int w = 0; w < NW; w++) {
        const double *r = cs->hub_r[w], *dr = cs->hub_dr[w], *ddr = cs->hub_ddr[w];
        double a[3], cor[3], v_rel[3];
        double rate = state[U0 + 6 + w];
        chassis_point_acceleration(cs, acc_c, du + 3, r, a);
        for (int k = 0; k < 3; k++) v_rel[k] = dr[k] * rate;
        cross(cs->omega, v_rel, cor);
        for (int k = 0; k < 3; k++)
            a[k] += 2.0 * cor[k] + ddr[k] * rate * rate + dr[k] * du[6 + w];
        accel[3 + w] = cs->R[2][0] * a[0] + cs->R[2][1] * a[1] + cs->R[2][2] * a[2];   /* global Z */
    }
}

/* ------------------------------------------------------------------ derivatives, RK4 */

/** Completes an evaluation prepared at p->state under `inputs`: dstate and (if asked) accel. */
static void finish(const BodyModel *m, const PreparedState *p, const double *inputs, double *dstate,
                   double *accel)
{
    const double *state = p->state;
    double Q[NDOF];
    memcpy(Q, p->Q_inertial, sizeof Q);
    add_applied_forces(m, &p->cs, state, inputs, Q);
    if (m->arms_locked)
        for (int i = 6; i < NDOF; i++) Q[i] = 0.0;
    solve_schur(p, Q);
    if (m->param[BP_RELAXATION_RATE] > 0.0)   /* mass-proportional damping: M du/dt = Q - r M u */
        for (int i = 0; i < NDOF; i++) Q[i] -= m->param[BP_RELAXATION_RATE] * state[U0 + i];
    memcpy(dstate, state + U0, sizeof(double) * 3);
    euler_rates(&p->cs, state + U0 + 3, dstate + 3);
    for (int w = 0; w < NW; w++) dstate[6 + w] = m->arms_locked ? 0.0 : state[U0 + 6 + w];
    memcpy(dstate + U0, Q, sizeof(double) * NDOF);
    dstate[BODY_DRIVE_STATE] = state[U0] - m->param[BP_SPEED];
    if (accel) accelerations(m, &p->cs, state, Q, accel);
}

int body_derivatives(const BodyModel *m, const double *state, const double *inputs,
                     double *dstate, double *accel)
{
    PreparedState p;
    if (prepare(m, state, &p) != 0) return -1;
    finish(m, &p, inputs, dstate, accel);
    return 0;
}

/** A step's first stage: reuses the evaluation the last step ended with when x is its state. */
static int first_stage(const BodyModel *m, const double *x, const double *inputs, double *k1)
{
    if (m->last_valid && memcmp(m->last->state, x, sizeof m->last->state) == 0) {
        finish(m, m->last, inputs, k1, NULL);
        return 0;
    }
    return body_derivatives(m, x, inputs, k1, NULL);
}

/** The body under held inputs as the integrator's system (fixed_step.h). */
typedef struct {
    const BodyModel *model;
    const double *inputs;
} HeldInputs;

static int held_derivative(const void *context, const double *x, double *dx)
{
    const HeldInputs *held = context;
    return body_derivatives(held->model, x, held->inputs, dx, NULL);
}

static int held_first_stage(const void *context, const double *x, double *dx)
{
    const HeldInputs *held = context;
    return first_stage(held->model, x, held->inputs, dx);
}

int body_step(BodyModel *m, double *state, const double *inputs, double h, int nsub, int order,
              double *dstate, double *accel)
{
    double unused[BODY_NSTATE];
    HeldInputs held = {m, inputs};
    OdeSystem system = {BODY_NSTATE, held_derivative, held_first_stage, &held};
    FixedStepMethod method = order == 2 ? FIXED_STEP_MIDPOINT : FIXED_STEP_RK4;
    if (fixed_step_advance(&system, method, state, h, nsub) != 0) {
        m->last_valid = 0;
        return -1;
    }
    m->last_valid = 0;
    if (!dstate && !accel) return 0;
    if (prepare(m, state, m->last) != 0) return -1;
    m->last_valid = 1;
    finish(m, m->last, inputs, dstate ? dstate : unused, accel);
    return 0;
}

int body_rk4_step(BodyModel *m, double *state, const double *inputs, double h, int nsub,
                  double *accel)
{
    return body_step(m, state, inputs, h, nsub, 4, NULL, accel);
}

void body_mass_matrix(const BodyModel *m, const double *state, double *mass_matrix)
{
    PreparedState p;
    double (*M)[NDOF] = (double (*)[NDOF])mass_matrix;
    assemble_inertia(m, state, &p);
    memset(M, 0, sizeof(double) * NDOF * NDOF);
    for (int i = 0; i < 6; i++)
        for (int j = 0; j < 6; j++) M[i][j] = p.A[i][j];
    for (int w = 0; w < NW; w++) {
        for (int i = 0; i < 6; i++) M[i][6 + w] = M[6 + w][i] = p.B[w][i];
        M[6 + w][6 + w] = 1.0 / p.inv_d[w];
    }
}

/* ------------------------------------------------------------------ outputs */

/** Energy (J) and angular momentum about the system CoM (global axes, kg.m2/s). */
static void energy_and_momentum(const BodyModel *m, const ChassisState *cs,
                                const double *state, double *energy, double H[3])
{
    BodyPose b[NBODY];
    double v[NBODY][3], w[NBODY][3], r_sys[3] = {0}, H_c[3] = {0};
    *energy = 0.0;
    for (int i = 0; i < NBODY; i++) {
        double Iw[3], r_g[3];
        body_pose(m, cs, i, &b[i]);
        body_velocity(cs, &b[i], state, v[i], w[i]);
        mat_vec(b[i].inertia, w[i], Iw);
        mat_vec(cs->R, b[i].r, r_g);
        *energy += 0.5 * b[i].mass * dot(v[i], v[i]) + 0.5 * dot(w[i], Iw)
                 + b[i].mass * m->gravity * (state[2] + r_g[2]);
        for (int k = 0; k < 3; k++) {
            r_sys[k] += b[i].mass * b[i].r[k] / m->total_mass;
            H_c[k] += Iw[k];
        }
    }
    for (int i = 0; i < NBODY; i++) {
        double rel[3], h[3];
        for (int k = 0; k < 3; k++) rel[k] = b[i].r[k] - r_sys[k];
        cross(rel, v[i], h);
        for (int k = 0; k < 3; k++) H_c[k] += b[i].mass * h[k];
    }
    mat_vec(cs->R, H_c, H);
}

/** Global position and velocity of a point at r (chassis-CoM-relative) moving with v_rel. */
static void point_global(const ChassisState *cs, const double *state, const double r[3],
                         const double v_rel[3], double pos[3], double vel[3])
{
    double r_g[3], wxr[3], v_c[3];
    mat_vec(cs->R, r, r_g);
    cross(cs->omega, r, wxr);
    for (int k = 0; k < 3; k++) v_c[k] = wxr[k] + v_rel[k];
    mat_vec(cs->R, v_c, vel);
    for (int k = 0; k < 3; k++) {
        pos[k] = state[k] + r_g[k];
        vel[k] += state[U0 + k];
    }
}

/** Global Z and Z velocity of a chassis-fixed point at r (chassis-CoM-relative). */
static void chassis_point_z(const ChassisState *cs, const double *state, const double r[3], double *z,
                            double *vz)
{
    double wxr[3];
    cross(cs->omega, r, wxr);
    *z = state[2] + cs->R[2][0] * r[0] + cs->R[2][1] * r[1] + cs->R[2][2] * r[2];
    *vz = state[U0 + 2] + cs->R[2][0] * wxr[0] + cs->R[2][1] * wxr[1] + cs->R[2][2] * wxr[2];
}

/** The wheel carrier's angular velocity (the chassis', spin excluded) about the horizontal heading
 *  axis (cos yaw, sin yaw, 0), rad/s: with the hub velocity, it gives the ground point's velocity.
 *  R's first column is (cos yaw cos pitch, sin yaw cos pitch, -sin pitch), so the heading axis is
 *  that column's horizontal part, normalized. */
static double heading_roll_rate(const ChassisState *cs)
{
    double omega_global[3], ch = cs->R[0][0], sh = cs->R[1][0], norm = sqrt(ch * ch + sh * sh);
    mat_vec(cs->R, cs->omega, omega_global);
    return norm > 0.0 ? (ch * omega_global[0] + sh * omega_global[1]) / norm : omega_global[0];
}

static void wheel_outputs(const BodyModel *m, const ChassisState *cs, const double *state,
                          int w, double roll_rate, double *out)
{
    double v_rel[3], pos[3], vel[3], z, vz;
    double alpha = state[6 + w], rate = state[U0 + 6 + w];
    for (int k = 0; k < 3; k++) v_rel[k] = cs->hub_dr[w][k] * rate;
    point_global(cs, state, cs->hub_r[w], v_rel, pos, vel);
    out[BO_HUB_X + w] = pos[0];
    out[BO_HUB_Y + w] = pos[1];
    out[BO_HUB_Z + w] = pos[2];
    out[BO_HUB_VX + w] = vel[0];
    out[BO_HUB_VY + w] = vel[1];
    out[BO_HUB_VZ + w] = vel[2];
    out[BO_WHEEL_HEADING + w] = state[3];
    out[BO_WHEEL_ROLL_RATE + w] = roll_rate;
    out[BO_ARM_ANGLE + w] = alpha;
    out[BO_ARM_RATE + w] = rate;
    out[BO_ACT_LENGTH + w] = cs->act_length[w];
    out[BO_ACT_RATE + w] = cs->act_dlength[w] * rate;
    chassis_point_z(cs, state, m->unit_point[w], &z, &vz);
    out[BO_CHASSIS_VZ + w] = vz;
    chassis_point_z(cs, state, m->pivot[w], &z, &vz);
    out[BO_CLEARANCE + w] = z - m->param[BP_UNDERSIDE_BELOW_PIVOT];
    out[BO_TIRE_FZ_STATIC + w] = m->tire_fz_static[w];
    out[BO_ACT_FORCE_STATIC + w] = m->act_force_static[w];
}

/** Chassis quantities at `state`: those of the last step's final evaluation when it is this state. */
static const ChassisState *chassis_state_at(const BodyModel *m, const double *state, ChassisState *scratch)
{
    if (m->last_valid && memcmp(m->last->state, state, sizeof m->last->state) == 0) return &m->last->cs;
    chassis_state(m, state, scratch);
    return scratch;
}

void body_kinematic_outputs(const BodyModel *m, const double *state, const double *accel, double *out)
{
    ChassisState scratch;
    const ChassisState *cs = chassis_state_at(m, state, &scratch);
    for (int k = 0; k < 3; k++)
        out[BO_SEAT_AX + k] = accel ? accel[k] - m->seat_force_static[k] : 0.0;
    out[BO_X_CM] = state[0];
    out[BO_Y_CM] = state[1];
    out[BO_Z_CM] = state[2];
    out[BO_Z_CM_RATE] = state[U0 + 2];
    out[BO_ROLL] = state[5];
    out[BO_PITCH] = state[4];
    out[BO_YAW] = state[3];
    out[BO_ROLL_RATE] = state[U0 + 3];
    out[BO_PITCH_RATE] = state[U0 + 4];
    out[BO_YAW_RATE] = state[U0 + 5];
    double roll_rate = heading_roll_rate(cs);   /* the wheels share the chassis' heading */
    for (int w = 0; w < NW; w++) {
        wheel_outputs(m, cs, state, w, roll_rate, out);
        out[BO_HUB_AZ + w] = accel ? accel[3 + w] : 0.0;
    }
}

void body_energy_and_momentum(const BodyModel *m, const double *state, double *energy, double H[3])
{
    ChassisState scratch;
    energy_and_momentum(m, chassis_state_at(m, state, &scratch), state, energy, H);
}

void body_outputs(const BodyModel *m, const double *state, const double *accel, double *out)
{
    body_kinematic_outputs(m, state, accel, out);
    body_energy_and_momentum(m, state, &out[BO_ENERGY], &out[BO_ANGMOM_X]);
}

/* ------------------------------------------------------------------ setup: checks */

static int fail(char *err, size_t errlen, const char *name, double value, const char *why)
{
    if (err && errlen) snprintf(err, errlen, "%s = %g %s", name, value, why);
    return -1;
}

/** Range checks; 0 or -1 with the message in err. */
static int check_params(const double *p, char *err, size_t errlen)
{
    static const int positive[] = {
        BP_CHASSIS_MASS, BP_ARM_MASS, BP_WHEEL_MASS, BP_ARM_LENGTH, BP_ARM_EYE_DISTANCE,
        BP_ARM_MOUNT_DISTANCE, BP_CHASSIS_IXX, BP_CHASSIS_IYY, BP_CHASSIS_IZZ, BP_TRACK,
        BP_TIRE_K_STATIC, BP_TIRE_R0, BP_ROLLING_SPEED};
    static const int non_negative[] = {
        BP_ARM_INERTIA_ALONG, BP_ARM_INERTIA_LATERAL, BP_ARM_INERTIA_NORMAL,
        BP_WHEEL_INERTIA_DIAMETER, BP_GRAVITY, BP_DRIVE_DAMPING, BP_DRIVE_INTEGRAL_GAIN, BP_ARM_CM_DISTANCE,
        BP_RELAXATION_RATE, BP_ROLLING_RESISTANCE};
    for (int i = 0; i < BP_COUNT; i++)
        if (!isfinite(p[i])) return fail(err, errlen, param_names[i], p[i], "is not finite");
    for (size_t i = 0; i < sizeof positive / sizeof positive[0]; i++)
        if (!(p[positive[i]] > 0.0))
            return fail(err, errlen, param_names[positive[i]], p[positive[i]], "must be > 0");
    for (size_t i = 0; i < sizeof non_negative / sizeof non_negative[0]; i++)
        if (!(p[non_negative[i]] >= 0.0))
            return fail(err, errlen, param_names[non_negative[i]], p[non_negative[i]],
                        "must be >= 0");
    for (int i = BP_ARM_DIRECTION_FRONT; i <= BP_ARM_DIRECTION_REAR; i++)
        if (fabs(p[i]) != 1.0) return fail(err, errlen, param_names[i], p[i], "must be +1 or -1");
    if (p[BP_CHASSIS_IXX] * p[BP_CHASSIS_IZZ] <= p[BP_CHASSIS_IXZ] * p[BP_CHASSIS_IXZ])
        return fail(err, errlen, "chassis_Ixz", p[BP_CHASSIS_IXZ],
                    "makes the chassis inertia tensor not positive definite");
    return 0;
}

/** The actuator must have a length and a non-zero lever at the initial arm angle. */
static int check_actuator(const double *p, char *err, size_t errlen)
{
    double length, dlength, a = p[BP_ARM_ANGLE_INIT];
    actuator_length(p, a, &length, &dlength);
    if (length < 1e-6 || fabs(dlength) < 1e-6)
        return fail(err, errlen, "arm_angle_init", a,
                    "gives no valid actuator with arm_eye_distance, arm_mount_distance and "
                    "arm_mount_angle (zero length or zero lever dl/dalpha)");
    return 0;
}

/* ------------------------------------------------------------------ setup: geometry */

static double axle_x(const double *p, int axle) { return p[BP_AXLE_X_FRONT + axle]; }

/** Chassis-fixed points relative to the chassis CoM, from the design pose. */
static void derive_geometry(BodyModel *m)
{
    const double *p = m->param;
    double cm[3] = {p[BP_CHASSIS_CM_X], 0.0, p[BP_CHASSIS_CM_Z]};
    const double seat[3] = {p[BP_SEAT_X], p[BP_SEAT_Y], p[BP_SEAT_Z]};
    for (int w = 0; w < NW; w++) {
        double d[3], dd[3], ddd[3];
        double hub[3] = {axle_x(p, wheel_axle(w)), wheel_side(w) * p[BP_TRACK] / 2.0,
                         p[BP_DESIGN_HUB_HEIGHT]};
        m->arm_direction[w] = p[BP_ARM_DIRECTION_FRONT + wheel_axle(w)];
        arm_direction(m->arm_direction[w], p[BP_ARM_MEAN_ANGLE], d, dd, ddd);
        for (int k = 0; k < 3; k++) m->pivot[w][k] = hub[k] - p[BP_ARM_LENGTH] * d[k] - cm[k];
        m->unit_point[w][0] = hub[0] - cm[0];
        m->unit_point[w][1] = hub[1] - cm[1];
        m->unit_point[w][2] = m->pivot[w][2];
    }
    for (int k = 0; k < 3; k++) m->seat[k] = seat[k] - cm[k];
    m->cos_mount = cos(p[BP_ARM_MOUNT_ANGLE]);
    m->sin_mount = sin(p[BP_ARM_MOUNT_ANGLE]);
}

/** Mass properties: chassis tensor and the combined arm + wheel unit. */
static void derive_mass_properties(BodyModel *m)
{
    const double *p = m->param;
    double ma = p[BP_ARM_MASS], mw = p[BP_WHEEL_MASS], L = p[BP_ARM_LENGTH];
    double ca = p[BP_ARM_CM_DISTANCE], rc, offset_inertia;
    memset(m->chassis_inertia, 0, sizeof m->chassis_inertia);
    m->chassis_mass = p[BP_CHASSIS_MASS];
    m->chassis_inertia[0][0] = p[BP_CHASSIS_IXX];
    m->chassis_inertia[1][1] = p[BP_CHASSIS_IYY];
    m->chassis_inertia[2][2] = p[BP_CHASSIS_IZZ];
    m->chassis_inertia[0][2] = m->chassis_inertia[2][0] = p[BP_CHASSIS_IXZ];
    m->unit_mass = ma + mw;
    rc = (ma * ca + mw * L) / m->unit_mass;
    m->unit_cm_distance = rc;
    offset_inertia = ma * (ca - rc) * (ca - rc) + mw * (L - rc) * (L - rc);
    m->unit_inertia_arm[0] = p[BP_ARM_INERTIA_ALONG] + p[BP_WHEEL_INERTIA_DIAMETER];
    m->unit_inertia_arm[1] = p[BP_ARM_INERTIA_LATERAL] + offset_inertia;
    m->unit_inertia_arm[2] = p[BP_ARM_INERTIA_NORMAL] + p[BP_WHEEL_INERTIA_DIAMETER]
                           + offset_inertia;
    m->total_mass = m->chassis_mass + NW * m->unit_mass;
    m->arm_length = L;
    m->gravity = p[BP_GRAVITY];
    m->arms_locked = p[BP_ARMS_LOCKED] != 0.0;
}

/* ------------------------------------------------------------------ setup: equilibrium */

/** Rest state at chassis height z, pitch and roll: CoM at its design x, yaw 0, arms at
 *  arm_angle_init, moving at `speed` along X (so the drive force is zero). */
static void rest_state(const BodyModel *m, const double x[3], double *state)
{
    const double *p = m->param;
    memset(state, 0, sizeof(double) * BODY_NSTATE);
    state[0] = p[BP_CHASSIS_CM_X];
    state[2] = x[0];
    state[4] = x[1];
    state[5] = x[2];
    for (int w = 0; w < NW; w++) state[6 + w] = p[BP_ARM_ANGLE_INIT];
    state[U0] = p[BP_SPEED];
}

/** The tires' rolling resistance per unit load at the travel speed, as the tire law has it:
 *  f_r tanh(v / v_r) (0 at rest). */
static double rolling_share(const BodyModel *m)
{
    const double *p = m->param;
    return p[BP_ROLLING_RESISTANCE] * tanh(p[BP_SPEED] / p[BP_ROLLING_SPEED]);
}

/** Linear-spring tire loads W_i = k (r0 - hub Z) on flat ground, into inputs' tire_fz block, and
 *  their rolling resistance against the travel, into tire_fx; the drive servo's integral holds the
 *  speed against it (set in state; without integral action the machine starts slowing down). */
static void spring_tire_loads(const BodyModel *m, double *state, double *inputs)
{
    double out[BO_COUNT], total = 0.0, share = rolling_share(m);
    body_outputs(m, state, NULL, out);
    memset(inputs, 0, sizeof(double) * BODY_NINPUT);
    for (int w = 0; w < NW; w++) {
        double load = m->param[BP_TIRE_K_STATIC] * (m->param[BP_TIRE_R0] - out[BO_HUB_Z + w]);
        inputs[3 * NW + w] = load;
        inputs[NW + w] = -share * load;
        total += load;
    }
    state[BODY_DRIVE_STATE] = m->param[BP_DRIVE_INTEGRAL_GAIN] > 0.0
                                  ? -share * total / m->param[BP_DRIVE_INTEGRAL_GAIN] : 0.0;
}

/** Generalized forces of the rest state with spring tires and no actuator force. */
static void rest_forces(const BodyModel *m, const double x[3], double *state, double *inputs,
                        double Q[NDOF])
{
    PreparedState prepared;
    rest_state(m, x, state);
    spring_tire_loads(m, state, inputs);
    assemble_inertia(m, state, &prepared);
    memcpy(Q, prepared.Q_inertial, sizeof prepared.Q_inertial);
    add_applied_forces(m, &prepared.cs, state, inputs, Q);
}

/** Residual: vertical force and the chassis roll/pitch moments over the machine's weight. */
static void equilibrium_residual(const BodyModel *m, const double x[3], double res[3])
{
    double state[BODY_NSTATE], inputs[BODY_NINPUT], Q[NDOF];
    double scale = m->total_mass * (m->gravity > 1.0 ? m->gravity : 1.0);   /* N */
    rest_forces(m, x, state, inputs, Q);
    for (int k = 0; k < 3; k++) res[k] = Q[2 + k] / scale;
}

/** Solves the 3 x 3 system A dx = b by Gaussian elimination with partial pivoting. */
static int solve3(double A[3][3], double b[3], double dx[3])
{
    for (int c = 0; c < 3; c++) {
        int piv = c;
        for (int r = c + 1; r < 3; r++) if (fabs(A[r][c]) > fabs(A[piv][c])) piv = r;
        if (fabs(A[piv][c]) < 1e-300) return -1;
        for (int k = 0; k < 3; k++) { double t = A[c][k]; A[c][k] = A[piv][k]; A[piv][k] = t; }
        { double t = b[c]; b[c] = b[piv]; b[piv] = t; }
        for (int r = c + 1; r < 3; r++) {
            double f = A[r][c] / A[c][c];
            for (int k = c; k < 3; k++) A[r][k] -= f * A[c][k];
            b[r] -= f * b[c];
        }
    }
    for (int r = 2; r >= 0; r--) {
        double s = b[r];
        for (int k = r + 1; k < 3; k++) s -= A[r][k] * dx[k];
        dx[r] = s / A[r][r];
    }
    return 0;
}

/** Newton iteration on (Z, pitch, roll) with a central-difference Jacobian. */
static int solve_equilibrium(const BodyModel *m, double x[3])
{
    const double *p = m->param;
    x[0] = p[BP_CHASSIS_CM_Z] - p[BP_ARM_LENGTH]
         * (sin(p[BP_ARM_ANGLE_INIT]) - sin(p[BP_ARM_MEAN_ANGLE]));
    x[1] = x[2] = 0.0;
    for (int iter = 0; iter < 50; iter++) {
        double res[3], J[3][3], dx[3], neg[3];
        equilibrium_residual(m, x, res);
        if (fabs(res[0]) + fabs(res[1]) + fabs(res[2]) < 1e-13) return 0;
        for (int j = 0; j < 3; j++) {
            double xp[3] = {x[0], x[1], x[2]}, xm[3] = {x[0], x[1], x[2]}, rp[3], rm[3];
            const double h = 1e-6;
            xp[j] += h; xm[j] -= h;
            equilibrium_residual(m, xp, rp);
            equilibrium_residual(m, xm, rm);
            for (int i = 0; i < 3; i++) J[i][j] = (rp[i] - rm[i]) / (2.0 * h);
        }
        for (int i = 0; i < 3; i++) neg[i] = -res[i];
        if (solve3(J, neg, dx) != 0) return -1;
        for (int i = 0; i < 3; i++) x[i] += dx[i];
        if (fabs(dx[0]) + fabs(dx[1]) + fabs(dx[2]) < 1e-15) {
            equilibrium_residual(m, x, res);
            return (fabs(res[0]) + fabs(res[1]) + fabs(res[2]) < 1e-11) ? 0 : -1;
        }
    }
    return -1;
}

/** Equilibrium placement, static tire loads and actuator forces, seat reference, state0. */
static int place_at_equilibrium(BodyModel *m, char *err, size_t errlen)
{
    const double *p = m->param;
    double x[3], inputs[BODY_NINPUT], Q[NDOF], dstate[BODY_NSTATE], accel[BODY_NACCEL];
    if (solve_equilibrium(m, x) != 0 || fabs(x[1]) > 1.0 || fabs(x[2]) > 1.0)
        return fail(err, errlen, "arm_angle_init", p[BP_ARM_ANGLE_INIT],
                    "(with the mass and tire data): static equilibrium did not converge");
    rest_forces(m, x, m->rest_state, inputs, Q);
    for (int w = 0; w < NW; w++) {
        double length, dlength;
        actuator_length(p, p[BP_ARM_ANGLE_INIT], &length, &dlength);
        m->tire_fz_static[w] = inputs[3 * NW + w];
        m->act_force_static[w] = -Q[6 + w] / dlength;
        inputs[w] = m->act_force_static[w];
    }
    if (body_derivatives(m, m->rest_state, inputs, dstate, accel) != 0)
        return fail(err, errlen, "chassis_mass", p[BP_CHASSIS_MASS],
                    "gives a mass matrix that is not positive definite");
    memcpy(m->seat_force_static, accel, sizeof m->seat_force_static);
    memcpy(m->state0, m->rest_state, sizeof m->state0);
    m->state0[U0 + 2] = p[BP_INIT_VZ];
    m->state0[U0 + 3] = p[BP_INIT_ROLL_RATE];
    m->state0[U0 + 4] = p[BP_INIT_PITCH_RATE];
    m->state0[U0 + 5] = p[BP_INIT_YAW_RATE];
    for (int w = 0; w < NW; w++) m->state0[U0 + 6 + w] = m->arms_locked ? 0.0 : p[BP_INIT_ARM_RATE];
    return 0;
}

/* ------------------------------------------------------------------ public setup API */

BodyModel *body_create(const double *values, int nvalues, char *err, size_t errlen)
{
    BodyModel *m;
    if (err && errlen) err[0] = '\0';
    if (nvalues != BP_COUNT) {
        fail(err, errlen, "parameter count", nvalues, "does not match BP_COUNT");
        return NULL;
    }
    if (check_params(values, err, errlen) != 0 || check_actuator(values, err, errlen) != 0)
        return NULL;
    m = calloc(1, sizeof *m);
    if (m) m->last = calloc(1, sizeof *m->last);
    if (!m || !m->last) {
        free(m);
        fail(err, errlen, "memory", (double)sizeof *m, "bytes could not be allocated");
        return NULL;
    }
    memcpy(m->param, values, sizeof m->param);
    derive_mass_properties(m);
    derive_geometry(m);
    if (place_at_equilibrium(m, err, errlen) != 0) {
        body_destroy(m);
        return NULL;
    }
    return m;
}

void body_destroy(BodyModel *model)
{
    if (model) free(model->last);
    free(model);
}

void body_initial_state(const BodyModel *model, double *state)
{
    memcpy(state, model->state0, sizeof model->state0);
}

void body_static_inputs(const BodyModel *model, double *inputs)
{
    double share = rolling_share(model);
    memset(inputs, 0, sizeof(double) * BODY_NINPUT);
    memcpy(inputs, model->act_force_static, sizeof model->act_force_static);
    memcpy(inputs + 3 * NW, model->tire_fz_static, sizeof model->tire_fz_static);
    for (int w = 0; w < NW; w++) inputs[NW + w] = -share * model->tire_fz_static[w];
}
