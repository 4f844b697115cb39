/* The contact law every tire FMU shares (docs/tires.md): a wheel on a local ground plane.
 *
 * A tire model finds the plane its wheel stands on (the point tire: the road's tangent plane under
 * the hub; the enveloping tire: the effective plane of its cams); this header turns the plane and
 * the hub's motion into the forces and moment of the ground on the hub, in global axes.
 *
 *   Plane:  height w under the hub (the level the wheel's lowest point would have if it were rigid),
 *           slope s_x = dz/dX along the road, cross slope s_y = dz/dY; unit normal
 *           n = (-s_x, -s_y, 1) / N, N = sqrt(1 + s_x^2 + s_y^2).
 *   Normal: compression along the normal rho = (r0 - (z_hub - w)) / N, and its rate; force
 *           F_n = max(0, k rho + c g(rho) rho') while rho > 0, else 0 (a tire never pulls), with
 *           g = min(1, rho / damping_onset) so that a landing wheel's force starts at 0.  Beyond the
 *           onset, on flat ground, this is the thesis' vertical spring-damper; for a rigid disc on a
 *           plane it is exact.
 *   Lateral: first-order tire dynamics (Rill, "First order tire dynamics", ECCM 2006; TMeasy):
 *           the contact point deflects laterally by y against the wheel, F_y = c_y y + d_y y', with
 *           (|V| d_y + C) y' = -(|V| c_y y + C v_s), V the contact point's forward speed, v_s its
 *           lateral slip speed and C = c_alpha F_n the cornering stiffness.  At speed this is
 *           Pacejka's relaxation-length model (sigma = C / c_y); at standstill the contact sticks
 *           (y' = -v_s) and the tire is a lateral spring-damper to the ground.  |F_y| <= mu F_n:
 *           beyond it the contact slides and y stays at the limit.
 *   Longitudinal: rolling resistance -f_r F_n tanh(V / v_r).  The wheel spins freely, so the
 *           normal force (through the hub for a rigid disc) carries the obstacle's push; the drive
 *           is the body's speed servo at the hubs.
 *   Moment: of all these forces, applied at the contact point r_c = -(r0 - rho) n below the hub,
 *           about the hub: M = r_c x F.  The contact point's velocity is that of the hub
 *           plus wheel_roll_rate about the heading axis times r_c, so the work the forces do on the
 *           body and the lateral slip the tire sees belong to the same point.
 * Units: SI (m, s, N, rad).  Include after model.h.
 */
#ifndef TIRE_CONTACT_H
#define TIRE_CONTACT_H

#include <math.h>

/* The tire's own data (the parameters of both tire FMUs). */
typedef struct {
    double stiffness;           /* k, N/m, along the normal */
    double damping;             /* c, N.s/m */
    double damping_onset;       /* m: the damper fades in over this first compression */
    double unloaded_radius;     /* r0, m */
    double lateral_stiffness;   /* c_y, N/m */
    double lateral_damping;     /* d_y, N.s/m */
    double cornering_coefficient; /* c_alpha: cornering stiffness per unit normal force, 1/rad */
    double friction;            /* mu */
    double rolling_resistance;  /* f_r */
    double rolling_speed;       /* v_r, m/s: below it the rolling resistance fades with the speed */
} TireData;

/* The hub's motion and the plane under it, at one instant. */
typedef struct {
    double hub_z;                /* m */
    double hub_v[3];             /* global hub velocity, m/s */
    double cos_heading, sin_heading; /* of the wheel's heading (contact_heading) */
    double roll_rate;            /* wheel carrier's angular velocity about the heading axis, rad/s */
    double w, w_dx, w_t;         /* plane height (m), its derivative along X, its rate in time (m/s) */
    double s_x, s_x_dx, s_y;     /* slopes and the derivative of s_x along X (1/m) */
} ContactState;

/* What the law gives: forces and moment on the hub (global), and the quantities a user reads. */
typedef struct {
    double force[3];             /* N */
    double moment[3];            /* about the hub, N.m */
    double normal_force;         /* F_n >= 0, N */
    double lateral_force;        /* F_y along the plane's lateral direction, N */
    double longitudinal_force;   /* F_x along the plane's forward direction, N */
    double compression;          /* rho, m (negative when airborne) */
    double slip_speed;           /* v_s, m/s */
    double forward_speed;        /* V, m/s */
    int contact;
} ContactForces;

static inline void contact_cross(const double a[3], const double b[3], double out[3]) {
    out[0] = a[1] * b[2] - a[2] * b[1];
    out[1] = a[2] * b[0] - a[0] * b[2];
    out[2] = a[0] * b[1] - a[1] * b[0];
}

static inline double contact_dot(const double a[3], const double b[3]) {
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

/* The plane's frame: normal n, forward tangent t_x (in the wheel's heading), lateral tangent t_y. */
typedef struct {
    double n[3], t_x[3], t_y[3];
    double inv_norm;             /* 1 / N */
    double cos_heading, sin_heading;
} ContactFrame;

/* cos and sin of a heading (rad), reusing the last wheel's when the heading is the same (the wheels
 * of one chassis share it). */
typedef struct {
    double heading, cos_heading, sin_heading;
} HeadingMemo;

static inline void contact_heading(HeadingMemo *memo, double heading, ContactState *s) {
    if (heading != memo->heading) {
        memo->heading = heading;
        memo->cos_heading = cos(heading);
        memo->sin_heading = sin(heading);
    }
    s->cos_heading = memo->cos_heading;
    s->sin_heading = memo->sin_heading;
}

static const HeadingMemo CONTACT_HEADING_ZERO = {0.0, 1.0, 0.0};

static inline ContactFrame contact_frame(const ContactState *s) {
    ContactFrame f;
    double ch = s->cos_heading, sh = s->sin_heading;
    double slope2 = s->s_x * s->s_x + s->s_y * s->s_y;
    double inv = slope2 > 0.0 ? 1.0 / sqrt(1.0 + slope2) : 1.0;
    double lateral_slope = -sh * s->s_x + ch * s->s_y;
    double lateral_norm = lateral_slope != 0.0 ? 1.0 / sqrt(1.0 + lateral_slope * lateral_slope) : 1.0;
    f.cos_heading = ch;
    f.sin_heading = sh;
    f.inv_norm = inv;
    f.n[0] = -s->s_x * inv;
    f.n[1] = -s->s_y * inv;
    f.n[2] = inv;
    f.t_y[0] = -sh * lateral_norm;
    f.t_y[1] = ch * lateral_norm;
    f.t_y[2] = lateral_slope * lateral_norm;
    contact_cross(f.t_y, f.n, f.t_x);
    return f;
}

/* Everything that depends on the inputs only (not on the lateral deflection y). */
typedef struct {
    ContactFrame frame;
    double compression, compression_rate; /* rho (m), rho' (m/s) */
    double normal_force;                  /* N */
    double r_c[3];                        /* contact point relative to the hub, global, m */
    double forward_speed, slip_speed;     /* of the contact point, m/s */
    double decay, drift;                  /* y' = -(decay y + drift): 1/s, m/s */
    double rest;                          /* -drift / decay, m: where y relaxes to (0 if it does not) */
    double limit;                         /* |y| <= mu F_n / c_y, m */
    double rolling_force;                 /* N, along t_x */
} ContactKinematics;

/* Normal compression rho (m) and its rate (m/s). */
static inline void contact_compression(const TireData *t, const ContactState *s, const ContactFrame *f,
                                       double *rho, double *rate) {
    double vertical = t->unloaded_radius - (s->hub_z - s->w);
    double w_rate = s->w_dx * s->hub_v[0] + s->s_y * s->hub_v[1] + s->w_t;
    double inv = f->inv_norm;
    *rho = vertical * inv;
    *rate = -(s->hub_v[2] - w_rate) * inv - vertical * inv * inv * inv * s->s_x * s->s_x_dx * s->hub_v[0];
}

/* The damper's share at compression rho: it fades in over the first damping_onset of compression, so
 * the force does not jump from 0 to c rho' when an airborne wheel lands (a contact damper must vanish
 * at zero compression: Hunt and Crossley 1975). */
static inline double contact_damping_share(const TireData *t, double rho) {
    return rho >= t->damping_onset ? 1.0 : rho / t->damping_onset;
}

/* tanh(x), exactly +-1 in double precision beyond |x| = 19 */
static inline double contact_tanh(double x) {
    return fabs(x) > 19.0 ? copysign(1.0, x) : tanh(x);
}

static inline ContactKinematics contact_kinematics(const TireData *t, const ContactState *s) {
    ContactKinematics k;
    double omega[3], turn[3], v[3], reach, cornering, denominator;
    k.frame = contact_frame(s);
    contact_compression(t, s, &k.frame, &k.compression, &k.compression_rate);
    k.normal_force = k.compression > 0.0 ? t->stiffness * k.compression
                     + t->damping * contact_damping_share(t, k.compression) * k.compression_rate : 0.0;
    if (!(k.normal_force > 0.0)) k.normal_force = 0.0;   /* a tire never pulls */
    reach = t->unloaded_radius - (k.compression > 0.0 ? k.compression : 0.0);
    for (int i = 0; i < 3; i++) k.r_c[i] = -reach * k.frame.n[i];
    omega[0] = s->roll_rate * k.frame.cos_heading;
    omega[1] = s->roll_rate * k.frame.sin_heading;
    omega[2] = 0.0;
    contact_cross(omega, k.r_c, turn);
    /* relative to the ground: a ground tilted in time turns about a line in its plane, so its
     * surface moves along its normal only, at w_t n_z (w_t: the height's rate at a fixed point) */
    for (int i = 0; i < 3; i++) v[i] = s->hub_v[i] + turn[i] - s->w_t * k.frame.n[2] * k.frame.n[i];
    k.forward_speed = contact_dot(v, k.frame.t_x);
    k.slip_speed = contact_dot(v, k.frame.t_y);
    cornering = t->cornering_coefficient * k.normal_force;
    denominator = fabs(k.forward_speed) * t->lateral_damping + cornering;
    k.decay = k.drift = k.rest = 0.0;
    if (k.normal_force > 0.0 && denominator > 0.0) {
        double inverse = 1.0 / denominator, speed = fabs(k.forward_speed);
        k.decay = speed * t->lateral_stiffness * inverse;
        k.drift = cornering * k.slip_speed * inverse;
        if (speed > 0.0) k.rest = -cornering * k.slip_speed / (speed * t->lateral_stiffness);
    }
    k.limit = t->friction * k.normal_force / t->lateral_stiffness;
    k.rolling_force = -t->rolling_resistance * k.normal_force * contact_tanh(k.forward_speed / t->rolling_speed);
    return k;
}

/* y limited so that the spring alone stays within the friction limit mu F_n (sliding beyond it). */
static inline double contact_lateral_limit(const ContactKinematics *k, double y) {
    return y > k->limit ? k->limit : (y < -k->limit ? -k->limit : y);
}

/* Forces and moment on the hub with the lateral deflection y (m). */
static inline ContactForces contact_forces_at(const TireData *t, const ContactKinematics *k, double y) {
    ContactForces out;
    double limit = t->friction * k->normal_force, lateral;
    y = contact_lateral_limit(k, y);
    lateral = t->lateral_stiffness * y - t->lateral_damping * (k->decay * y + k->drift);
    if (lateral > limit) lateral = limit;
    if (lateral < -limit) lateral = -limit;
    out.normal_force = k->normal_force;
    out.lateral_force = lateral;
    out.longitudinal_force = k->rolling_force;
    out.compression = k->compression;
    out.slip_speed = k->slip_speed;
    out.forward_speed = k->forward_speed;
    out.contact = k->normal_force > 0.0;
    for (int i = 0; i < 3; i++)
        out.force[i] = k->normal_force * k->frame.n[i] + lateral * k->frame.t_y[i]
                     + k->rolling_force * k->frame.t_x[i];
    contact_cross(k->r_c, out.force, out.moment);
    return out;
}

/* The lateral deflection after h seconds under these inputs: the exact solution of
 * y' = -(decay y + drift), then the friction limit. */
static inline double contact_lateral_after(const ContactKinematics *k, double y, double h) {
    double x = k->decay * h;
    y = contact_lateral_limit(k, y);
    if (x > 1e-12) {
        double rest = k->rest;
        /* exp(-x); below 1e-2 by its series to x^4 (relative error under 1e-12), as it is at speed */
        double decay = x < 1e-2 ? 1.0 - x * (1.0 - x * (0.5 - x * (1.0 / 6.0 - x / 24.0))) : exp(-x);
        y = rest + (y - rest) * decay;
    } else {
        y -= k->drift * h;
    }
    return contact_lateral_limit(k, y);
}

/* dy/dt (m/s) for Model Exchange: the same law, y' = -(decay y + drift) at the limited y, and 0 where
 * y is at the friction limit and the law would carry it beyond (the contact slides). */
static inline double contact_lateral_rate(const ContactKinematics *k, double y) {
    double limited = contact_lateral_limit(k, y);
    double rate = -(k->decay * limited + k->drift);
    if ((limited >= k->limit && rate > 0.0) || (limited <= -k->limit && rate < 0.0)) return 0.0;
    return rate;
}

#endif
