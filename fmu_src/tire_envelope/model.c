/* Enveloping tire (docs/tires.md): the tandem cam model of Schmeitz (2004) with circular cams of the
 * unloaded radius, its two cams widened to a row of five strips over the contact patch, feeding the
 * contact law of tire_contact.h.
 *
 * Per wheel the road gives the height and slope of each of five cams: the disc envelope of the road
 * (discs of the unloaded radius) averaged over the cam's strip.  The strips tile the contact length
 * 2a, their centres evenly over cam_base = tandem_ratio x 2a around the hub; a is the contact
 * half-length at the nominal load, fixed, so the cams filter the road alone.  The effective road
 * plane under the hub has the cams' mean height and their least-squares slope, both weighted by a
 * parabolic contact pressure.  State: the lateral deflection of each wheel (q_lateral; Model Exchange
 * gives its derivative, Co-Simulation integrates it exactly over a step).
 */
#include <math.h>
#include <stdlib.h>

#include "model.h"
#include "tire_contact.h"

/* der(q_lateral) of wheel w (the generated derivatives follow their states, wheel by wheel) */
#define R_der_q_lateral(w) (R_der_q_lateral_fl + (w))

#define RADIUS_TOLERANCE 1e-9 /* relative: the road's disc must be this tire's */

static TireData tire_data(const ModelInstance *m) {
    TireData t = {m->r[R_stiffness], m->r[R_damping], m->r[R_damping_onset], m->r[R_unloaded_radius], m->r[R_lateral_stiffness],
                  m->r[R_lateral_damping], m->r[R_cornering_coefficient], m->r[R_friction],
                  m->r[R_rolling_resistance], m->r[R_rolling_speed]};
    return t;
}

#define CAMS 5

/* Weight of cam k: the parabolic contact pressure 1 - (u / a)^2 at its place u along the row, which
 * spans tandem_ratio x the contact length (u / a = tandem_ratio (2k / (CAMS - 1) - 1)). */
static void cam_weights(const ModelInstance *m, double weight[CAMS]) {
    double sum = 0.0;
    for (int k = 0; k < CAMS; k++) {
        double u = m->r[R_tandem_ratio] * (2.0 * k / (CAMS - 1) - 1.0);
        weight[k] = u * u < 1.0 ? 1.0 - u * u : 0.0;
        sum += weight[k];
    }
    for (int k = 0; k < CAMS; k++) weight[k] /= sum;
}

/* The effective plane of the row of cams under wheel w, and the hub's motion: height and slope are
 * the weighted mean and the weighted least-squares slope of the cam heights (their x-derivatives
 * from the cams' slopes). */
static ContactState wheel_state(const ModelInstance *m, int w, const double weight[CAMS], HeadingMemo *memo) {
    static const int CAM_Z[CAMS] = {R_cam_z_0_fl, R_cam_z_1_fl, R_cam_z_2_fl, R_cam_z_3_fl, R_cam_z_4_fl};
    static const int CAM_DZDX[CAMS] = {R_cam_dzdx_0_fl, R_cam_dzdx_1_fl, R_cam_dzdx_2_fl, R_cam_dzdx_3_fl,
                                       R_cam_dzdx_4_fl};
    double base = m->r[R_cam_base(w)], height = 0.0, slope = 0.0, moment = 0.0, moment_slope = 0.0,
           spread = 0.0;
    for (int k = 0; k < CAMS; k++) {
        double u = (2.0 * k / (CAMS - 1) - 1.0) * 0.5 * base;
        height += weight[k] * m->r[CAM_Z[k] + w];
        slope += weight[k] * m->r[CAM_DZDX[k] + w];
        moment += weight[k] * u * m->r[CAM_Z[k] + w];
        moment_slope += weight[k] * u * m->r[CAM_DZDX[k] + w];
        spread += weight[k] * u * u;
    }
    ContactState s = {m->r[R_hub_z(w)], {m->r[R_hub_vx(w)], m->r[R_hub_vy(w)], m->r[R_hub_vz(w)]},
                      1.0, 0.0, m->r[R_wheel_roll_rate(w)],
                      height, slope, m->r[R_road_vz(w)],
                      slope, 0.0, m->r[R_road_dzdy(w)]};
    if (base > 1e-9) {   /* a row (else every cam is under the hub: the slope is the cams') */
        s.s_x = moment / spread;
        s.s_x_dx = moment_slope / spread;
    }
    contact_heading(memo, m->r[R_wheel_heading(w)], &s);
    return s;
}

/* Half the contact length at the nominal load (m). */
static double nominal_contact_half_length(const ModelInstance *m) {
    double r0 = m->r[R_unloaded_radius], rho = m->r[R_nominal_load] / m->r[R_stiffness];
    return r0 * (m->r[R_contact_length_sqrt] * sqrt(rho / r0) + m->r[R_contact_length_linear] * rho / r0);
}

static void write_wheel(ModelInstance *m, int w, const ContactState *s, const ContactForces *f) {
    m->r[R_tire_fx(w)] = f->force[0];
    m->r[R_tire_fy(w)] = f->force[1];
    m->r[R_tire_fz(w)] = f->force[2];
    m->r[R_tire_mx(w)] = f->moment[0];
    m->r[R_tire_my(w)] = f->moment[1];
    m->r[R_tire_mz(w)] = f->moment[2];
    m->r[R_normal_force(w)] = f->normal_force;
    m->r[R_lateral_force(w)] = f->lateral_force;
    m->r[R_longitudinal_force(w)] = f->longitudinal_force;
    m->r[R_deflection(w)] = f->compression;
    m->r[R_effective_height(w)] = s->w;
    m->r[R_effective_slope(w)] = s->s_x;
    m->b[B_contact(w)] = f->contact;
}

/* What the set-up fixes, in m->priv from then on: the start time (s, for the check below) and the
 * cams' weights. */
typedef struct {
    double start_time;
    double weight[CAMS];
} EnvelopeData;

/* Is the road's radius known?  Not when the input is not connected (the tire alone: the start value
 * -1), and not in the first step of an importer that starts every connection at 0 before exchanging
 * (fmpy's SSP master); an initialization that exchanges outputs (ours) has it before the first step. */
static int road_radius_known(const ModelInstance *m) {
    const EnvelopeData *data = m->priv;
    double road = m->r[R_road_cam_radius];
    if (road < 0.0) return 0;
    return m->mode == MODE_INITIALIZATION || m->time > data->start_time || road > 0.0;
}

static fmi2Status check_road_radius(ModelInstance *m) {
    double road = m->r[R_road_cam_radius], own = m->r[R_unloaded_radius];
    if (!road_radius_known(m)) return fmi2OK;
    if (fabs(road - own) > RADIUS_TOLERANCE * own)
        return model_error(m, "tire_envelope: the road envelopes with a disc of radius %g m (road parameter "
                              "envelope_radius), but this tire's unloaded_radius is %g m: bind "
                              "road.envelope_radius to tire.unloaded_radius", road, own);
    return fmi2OK;
}

/* Every wheel's forces on the current inputs, its lateral deflection advanced by h (s; 0: held). */
static fmi2Status update_wheels(ModelInstance *m, double h) {
    TireData t = tire_data(m);
    HeadingMemo memo = CONTACT_HEADING_ZERO;
    const EnvelopeData *data = m->priv;
    if (check_road_radius(m) != fmi2OK) return fmi2Error;
    for (int w = 0; w < N_WHEELS; w++) {
        ContactState s = wheel_state(m, w, data->weight, &memo);
        ContactKinematics k = contact_kinematics(&t, &s);
        double y = m->r[R_q_lateral(w)];
        if (h > 0.0) y = contact_lateral_after(&k, y, h);
        ContactForces f = contact_forces_at(&t, &k, y);
        m->r[R_q_lateral(w)] = y;
        m->r[R_lateral_deflection(w)] = y;
        write_wheel(m, w, &s, &f);
    }
    return fmi2OK;
}

fmi2Status model_update(ModelInstance *m) { return update_wheels(m, 0.0); }

fmi2Status model_setup(ModelInstance *m) {
    double a = nominal_contact_half_length(m);
    EnvelopeData *data = m->priv ? m->priv : calloc(1, sizeof *data);
    if (!data) return model_error(m, "tire_envelope: out of memory");
    data->start_time = m->time;
    cam_weights(m, data->weight);
    m->priv = data;
    for (int w = 0; w < N_WHEELS; w++) {
        m->r[R_q_lateral(w)] = m->r[R_lateral_deflection(w)] = 0.0;
        m->r[R_contact_half_length(w)] = a;
        m->r[R_cam_half_base(w)] = m->r[R_tandem_ratio] * a;
    }
    return model_update(m);
}

fmi2Status model_step(ModelInstance *m, double h) { return update_wheels(m, h); }

/* Model Exchange: der(q_lateral) of every wheel from the same law on the current inputs. */
fmi2Status model_derivatives(ModelInstance *m) {
    TireData t = tire_data(m);
    HeadingMemo memo = CONTACT_HEADING_ZERO;
    const EnvelopeData *data = m->priv;
    if (!data) return model_error(m, "tire_envelope: model_derivatives before model_setup");
    if (check_road_radius(m) != fmi2OK) return fmi2Error;
    for (int w = 0; w < N_WHEELS; w++) {
        ContactState s = wheel_state(m, w, data->weight, &memo);
        ContactKinematics k = contact_kinematics(&t, &s);
        m->r[R_der_q_lateral(w)] = contact_lateral_rate(&k, m->r[R_q_lateral(w)]);
    }
    return fmi2OK;
}

void model_cleanup(ModelInstance *m) {
    free(m->priv);
    m->priv = NULL;
}
