/* FMI glue of the XT28 body: moves parameters, inputs, states and outputs between the generated
 * variable table (model_vars.h) and the FMI-free mechanics of body.c.
 *
 * Co-Simulation: model_step integrates with RK4 or the midpoint rule (`integrator_order`,
 * fixed_step.h), in `substeps` steps per communication step, inputs held.  Model Exchange:
 * model_derivatives fills der(q_*), der(u_*).
 * Seat and hub accelerations come from the last derivative evaluation (end of the last step,
 * or the importer's last model_derivatives call); at setup they are those of the static
 * equilibrium, so every acceleration output starts at 0.
 */
#include <math.h>
#include <stdlib.h>

#include "body.h"
#include "model.h"

/** The model's private data (m->priv). */
typedef struct {
    BodyModel *body;
    double accel[BODY_NACCEL];   /* seat specific force (3), hub vertical acceleration (6) */
} BodyPriv;

/** R_ index of each body parameter, in enum BodyParam order (arms_locked is a Boolean). */
static const int param_index[BP_ARMS_LOCKED] = {
    R_chassis_mass, R_chassis_cm_x, R_chassis_cm_z, R_chassis_Ixx, R_chassis_Iyy, R_chassis_Izz,
    R_chassis_Ixz, R_axle_x_front, R_axle_x_middle, R_axle_x_rear, R_track, R_arm_length,
    R_arm_eye_distance, R_arm_mount_distance, R_arm_mount_angle, R_arm_mean_angle,
    R_arm_direction_front, R_arm_direction_middle, R_arm_direction_rear, R_arm_mass,
    R_arm_cm_distance, R_arm_inertia_along, R_arm_inertia_lateral, R_arm_inertia_normal,
    R_wheel_mass, R_wheel_inertia_diameter, R_underside_below_pivot, R_design_hub_height,
    R_tire_k_static, R_tire_r0, R_seat_x, R_seat_y, R_seat_z, R_speed, R_drive_damping,
    R_drive_integral_gain, R_gravity, R_arm_angle_init, R_init_roll_rate, R_init_pitch_rate, R_init_yaw_rate,
    R_init_vz, R_init_arm_rate, R_relaxation_rate, R_rolling_resistance, R_rolling_speed,
};

/** R_ index of state k of body.h's state vector (and of its derivative). */
static int state_index(int k)
{
    static const int chassis_q[6] = {R_q_x, R_q_y, R_q_z, R_q_yaw, R_q_pitch, R_q_roll};
    static const int chassis_u[6] = {R_u_vx, R_u_vy, R_u_vz, R_u_wx, R_u_wy, R_u_wz};
    if (k < 6) return chassis_q[k];
    if (k < 12) return R_q_arm(k - 6);
    if (k < 18) return chassis_u[k - 12];
    if (k < 24) return R_u_arm(k - 18);
    return R_q_drive;
}

static int derivative_index(int k)
{
    static const int chassis_q[6] = {R_der_q_x, R_der_q_y, R_der_q_z, R_der_q_yaw, R_der_q_pitch,
                                     R_der_q_roll};
    static const int chassis_u[6] = {R_der_u_vx, R_der_u_vy, R_der_u_vz, R_der_u_wx, R_der_u_wy,
                                     R_der_u_wz};
    if (k < 6) return chassis_q[k];
    if (k < 12) return R_der_q_arm_fl + (k - 6);
    if (k < 18) return chassis_u[k - 12];
    if (k < 24) return R_der_u_arm_fl + (k - 18);
    return R_der_q_drive;
}

static void read_state(const ModelInstance *m, double *state)
{
    for (int k = 0; k < BODY_NSTATE; k++) state[k] = m->r[state_index(k)];
}

static void write_state(ModelInstance *m, const double *state)
{
    for (int k = 0; k < BODY_NSTATE; k++) m->r[state_index(k)] = state[k];
}

/** Inputs in body.h order: act_force, tire_fx, tire_fy, tire_fz, tire_mx, tire_my, tire_mz (6 each). */
static void read_inputs(const ModelInstance *m, double *inputs)
{
    for (int w = 0; w < N_WHEELS; w++) {
        inputs[w] = m->r[R_act_force(w)];
        inputs[N_WHEELS + w] = m->r[R_tire_fx(w)];
        inputs[2 * N_WHEELS + w] = m->r[R_tire_fy(w)];
        inputs[3 * N_WHEELS + w] = m->r[R_tire_fz(w)];
        inputs[4 * N_WHEELS + w] = m->r[R_tire_mx(w)];
        inputs[5 * N_WHEELS + w] = m->r[R_tire_my(w)];
        inputs[6 * N_WHEELS + w] = m->r[R_tire_mz(w)];
    }
}

static void write_wheel_outputs(ModelInstance *m, const double *out, int w)
{
    m->r[R_hub_x(w)] = out[BO_HUB_X + w];
    m->r[R_hub_y(w)] = out[BO_HUB_Y + w];
    m->r[R_hub_z(w)] = out[BO_HUB_Z + w];
    m->r[R_hub_vx(w)] = out[BO_HUB_VX + w];
    m->r[R_hub_vy(w)] = out[BO_HUB_VY + w];
    m->r[R_hub_vz(w)] = out[BO_HUB_VZ + w];
    m->r[R_wheel_heading(w)] = out[BO_WHEEL_HEADING + w];
    m->r[R_wheel_roll_rate(w)] = out[BO_WHEEL_ROLL_RATE + w];
    m->r[R_hub_az(w)] = out[BO_HUB_AZ + w];
    m->r[R_arm_angle(w)] = out[BO_ARM_ANGLE + w];
    m->r[R_arm_rate(w)] = out[BO_ARM_RATE + w];
    m->r[R_act_length(w)] = out[BO_ACT_LENGTH + w];
    m->r[R_act_rate(w)] = out[BO_ACT_RATE + w];
    m->r[R_chassis_vz(w)] = out[BO_CHASSIS_VZ + w];
    m->r[R_clearance(w)] = out[BO_CLEARANCE + w];
    m->r[R_tire_fz_static(w)] = out[BO_TIRE_FZ_STATIC + w];
    m->r[R_act_force_static(w)] = out[BO_ACT_FORCE_STATIC + w];
}

/** All outputs but the on-demand ones from the current state and the stored accelerations. */
static void write_outputs(ModelInstance *m)
{
    const BodyPriv *priv = m->priv;
    double state[BODY_NSTATE], out[BO_COUNT];
    read_state(m, state);
    body_kinematic_outputs(priv->body, state, priv->accel, out);
    m->r[R_seat_ax] = out[BO_SEAT_AX];
    m->r[R_seat_ay] = out[BO_SEAT_AY];
    m->r[R_seat_az] = out[BO_SEAT_AZ];
    m->r[R_x_cm] = out[BO_X_CM];
    m->r[R_y_cm] = out[BO_Y_CM];
    m->r[R_z_cm] = out[BO_Z_CM];
    m->r[R_z_cm_rate] = out[BO_Z_CM_RATE];
    m->r[R_roll] = out[BO_ROLL];
    m->r[R_pitch] = out[BO_PITCH];
    m->r[R_yaw] = out[BO_YAW];
    m->r[R_roll_rate] = out[BO_ROLL_RATE];
    m->r[R_pitch_rate] = out[BO_PITCH_RATE];
    m->r[R_yaw_rate] = out[BO_YAW_RATE];
    for (int w = 0; w < N_WHEELS; w++) write_wheel_outputs(m, out, w);
}

static int state_is_finite(const double *state)
{
    for (int k = 0; k < BODY_NSTATE; k++)
        if (!isfinite(state[k])) return 0;
    return 1;
}

/** Derivatives at the current state and inputs into der(*) and priv->accel. */
static fmi2Status evaluate_derivatives(ModelInstance *m, const double *inputs)
{
    BodyPriv *priv = m->priv;
    double state[BODY_NSTATE], dstate[BODY_NSTATE];
    read_state(m, state);
    if (body_derivatives(priv->body, state, inputs, dstate, priv->accel) != 0)
        return model_error(m, "xt28_body: mass matrix not positive definite at t = %g s", m->time);
    for (int k = 0; k < BODY_NSTATE; k++) m->r[derivative_index(k)] = dstate[k];
    return fmi2OK;
}

fmi2Status model_setup(ModelInstance *m)
{
    double values[BP_COUNT], state[BODY_NSTATE], inputs[BODY_NINPUT];
    char err[BODY_ERRLEN];
    BodyPriv *priv;
    model_cleanup(m);
    if (m->i[I_integrator_order] != 2 && m->i[I_integrator_order] != 4)
        return model_error(m, "xt28_body: integrator_order = %d, expected 2 (midpoint) or 4 (RK4)",
                           m->i[I_integrator_order]);
    for (int i = 0; i < BP_ARMS_LOCKED; i++) values[i] = m->r[param_index[i]];
    values[BP_ARMS_LOCKED] = m->b[B_arms_locked] ? 1.0 : 0.0;
    priv = calloc(1, sizeof *priv);
    if (!priv) return model_error(m, "xt28_body: out of memory");
    priv->body = body_create(values, BP_COUNT, err, sizeof err);
    if (!priv->body) {
        free(priv);
        return model_error(m, "xt28_body: %s", err);
    }
    m->priv = priv;
    body_initial_state(priv->body, state);
    write_state(m, state);
    body_static_inputs(priv->body, inputs);
    if (evaluate_derivatives(m, inputs) != fmi2OK) return fmi2Error;
    write_outputs(m);
    return fmi2OK;
}

fmi2Status model_update(ModelInstance *m)
{
    if (!m->priv) return model_error(m, "xt28_body: model_update before model_setup");
    write_outputs(m);
    return fmi2OK;
}

fmi2Status model_step(ModelInstance *m, double h)
{
    BodyPriv *priv = m->priv;
    double state[BODY_NSTATE], inputs[BODY_NINPUT], dstate[BODY_NSTATE];
    if (!priv) return model_error(m, "xt28_body: model_step before model_setup");
    read_state(m, state);
    read_inputs(m, inputs);
    if (body_step(priv->body, state, inputs, h, m->i[I_substeps], m->i[I_integrator_order], dstate,
                  priv->accel) != 0 || !state_is_finite(state))
        return model_error(m, "xt28_body: state became NaN/Inf (or the mass matrix singular) in "
                              "the step from t = %g s to %g s", m->time, m->time + h);
    write_state(m, state);
    for (int k = 0; k < BODY_NSTATE; k++) m->r[derivative_index(k)] = dstate[k];
    write_outputs(m);
    return fmi2OK;
}

/** energy and angmom_*: on demand, since only conservation tests and diagnostics read them. */
fmi2Status model_on_demand(ModelInstance *m)
{
    const BodyPriv *priv = m->priv;
    double state[BODY_NSTATE], H[3];
    if (!priv) return model_error(m, "xt28_body: outputs read before model_setup");
    read_state(m, state);
    body_energy_and_momentum(priv->body, state, &m->r[R_energy], H);
    m->r[R_angmom_x] = H[0];
    m->r[R_angmom_y] = H[1];
    m->r[R_angmom_z] = H[2];
    return fmi2OK;
}

void model_cleanup(ModelInstance *m)
{
    BodyPriv *priv = m->priv;
    if (!priv) return;
    body_destroy(priv->body);
    free(priv);
    m->priv = NULL;
}

fmi2Status model_derivatives(ModelInstance *m)
{
    double inputs[BODY_NINPUT];
    if (!m->priv) return model_error(m, "xt28_body: model_derivatives before model_setup");
    read_inputs(m, inputs);
    return evaluate_derivatives(m, inputs);
}
