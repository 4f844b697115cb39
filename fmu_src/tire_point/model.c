/* Single-point tire (docs/tires.md): per wheel, the contact law of tire_contact.h on the road's
 * plane under the hub.  The force stays vertical on the road's profile (the thesis' point contact:
 * the road's rate slope * vx enters only the damper), and tilts with the road's cross slope.
 * State: the lateral deflection of each wheel's contact point (q_lateral; Model Exchange gives its
 * derivative, Co-Simulation integrates it exactly over a step).
 */
#include "model.h"
#include "tire_contact.h"

/* der(q_lateral) of wheel w (the generated derivatives follow their states, wheel by wheel) */
#define R_der_q_lateral(w) (R_der_q_lateral_fl + (w))

static TireData tire_data(const ModelInstance *m) {
    TireData t = {m->r[R_stiffness], m->r[R_damping], m->r[R_damping_onset], m->r[R_unloaded_radius], m->r[R_lateral_stiffness],
                  m->r[R_lateral_damping], m->r[R_cornering_coefficient], m->r[R_friction],
                  m->r[R_rolling_resistance], m->r[R_rolling_speed]};
    return t;
}

static ContactState wheel_state(const ModelInstance *m, int w, HeadingMemo *memo) {
    ContactState s = {m->r[R_hub_z(w)], {m->r[R_hub_vx(w)], m->r[R_hub_vy(w)], m->r[R_hub_vz(w)]},
                      1.0, 0.0, m->r[R_wheel_roll_rate(w)],
                      m->r[R_road_z(w)], m->r[R_road_dzdx(w)], m->r[R_road_vz(w)],
                      0.0, 0.0, m->r[R_road_dzdy(w)]};
    contact_heading(memo, m->r[R_wheel_heading(w)], &s);
    return s;
}

static void write_wheel(ModelInstance *m, int w, const ContactForces *f) {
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
    m->b[B_contact(w)] = f->contact;
}

/* Every wheel's forces on the current inputs, its lateral deflection advanced by h (s; 0: held).
 * Inputs are held over a step: the deflection advances under them, and the outputs at the step's end
 * use the same kinematics. */
static fmi2Status update_wheels(ModelInstance *m, double h) {
    TireData t = tire_data(m);
    HeadingMemo memo = CONTACT_HEADING_ZERO;
    for (int w = 0; w < N_WHEELS; w++) {
        ContactState s = wheel_state(m, w, &memo);
        ContactKinematics k = contact_kinematics(&t, &s);
        double y = m->r[R_q_lateral(w)];
        if (h > 0.0) y = contact_lateral_after(&k, y, h);
        ContactForces f = contact_forces_at(&t, &k, y);
        m->r[R_q_lateral(w)] = y;
        m->r[R_lateral_deflection(w)] = y;
        write_wheel(m, w, &f);
    }
    return fmi2OK;
}

fmi2Status model_update(ModelInstance *m) { return update_wheels(m, 0.0); }

fmi2Status model_setup(ModelInstance *m) {
    for (int w = 0; w < N_WHEELS; w++) m->r[R_q_lateral(w)] = m->r[R_lateral_deflection(w)] = 0.0;
    return model_update(m);
}

fmi2Status model_step(ModelInstance *m, double h) { return update_wheels(m, h); }

/* Model Exchange: der(q_lateral) of every wheel from the same law on the current inputs. */
fmi2Status model_derivatives(ModelInstance *m) {
    TireData t = tire_data(m);
    HeadingMemo memo = CONTACT_HEADING_ZERO;
    for (int w = 0; w < N_WHEELS; w++) {
        ContactState s = wheel_state(m, w, &memo);
        ContactKinematics k = contact_kinematics(&t, &s);
        m->r[R_der_q_lateral(w)] = contact_lateral_rate(&k, m->r[R_q_lateral(w)]);
    }
    return fmi2OK;
}

void model_cleanup(ModelInstance *m) { (void)m; }
