/* Quarter-vehicle test fixture with the XT28 body's interface for wheel fl (see model.yaml).
 *
 * State y = (q_s, q_u, v_s, v_u): sprung and unsprung displacements from the static equilibrium and
 * their velocities, up positive. The wheel travel relative to the chassis q_u - q_s sets the arm
 * angle alpha = asin(sin alpha0 + (q_u - q_s) / L), so the passive suspension's L (sin alpha -
 * sin alpha0) is the travel again; the actuator force is turned into the vertical force F_z with the
 * same virtual-work relation the suspension used to make it (pendulum_arm.h), so susp -> body is
 * linear in the travel and the analytic two-mass quarter car applies:
 *     m_s q_s'' = F_z - m_s g,    m_u q_u'' = tire_fz - F_z - m_u g.
 * Static equilibrium at setup: F_z = m_s g, tire load (m_s + m_u) g, hub height
 * r0 - (m_s + m_u) g / k_t. Co-Simulation: classic RK4 (fixed_step.h), `substeps` per step,
 * inputs held.
 * Accelerations are those at the end of the last step (held inputs), 0 at setup.
 */
#include <math.h>

#include "model.h"
#include "arm_parameters.h"
#include "fixed_step.h"
#include "pendulum_arm.h"

enum { Y_QS, Y_QU, Y_VS, Y_VU, NY };

static double unsprung_mass(const ModelInstance *m) { return m->r[R_arm_mass] + m->r[R_wheel_mass]; }

static double hub_height_static(const ModelInstance *m)
{
    double weight = (m->r[R_sprung_mass] + unsprung_mass(m)) * m->r[R_gravity];
    return m->r[R_tire_r0] - weight / m->r[R_tire_k_static];
}

/* Arm angle for a wheel travel; returns 0 if the travel is beyond the arm's reach. */
static int arm_angle(const ModelInstance *m, double travel, double *alpha)
{
    double s = sin(m->r[R_arm_mean_angle]) + travel / m->r[R_arm_length];
    if (!(fabs(s) < 1.0)) return 0;
    *alpha = asin(s);
    return 1;
}

/* dy/dt under the held inputs; returns 0 if the state left the arm's range. */
static int derivatives(const ModelInstance *m, const double *y, double *dy)
{
    ArmGeometry g = geometry(m);
    double alpha, ms = m->r[R_sprung_mass], mu = unsprung_mass(m), grav = m->r[R_gravity];
    if (!arm_angle(m, y[Y_QU] - y[Y_QS], &alpha)) return 0;
    double fz = arm_vertical_force_from_actuator(&g, alpha, m->r[R_act_force_fl]);
    dy[Y_QS] = y[Y_VS];
    dy[Y_QU] = y[Y_VU];
    dy[Y_VS] = (fz - ms * grav) / ms;
    dy[Y_VU] = (m->r[R_tire_fz_fl] - fz - mu * grav) / mu;
    return isfinite(dy[Y_VS]) && isfinite(dy[Y_VU]);
}

static void read_state(const ModelInstance *m, double *y)
{
    y[Y_QS] = m->r[R_q_s];
    y[Y_QU] = m->r[R_q_u];
    y[Y_VS] = m->r[R_v_s];
    y[Y_VU] = m->r[R_v_u];
}

static void write_state(ModelInstance *m, const double *y)
{
    m->r[R_q_s] = y[Y_QS];
    m->r[R_q_u] = y[Y_QU];
    m->r[R_v_s] = y[Y_VS];
    m->r[R_v_u] = y[Y_VU];
}

/* Outputs from the state at time t (accelerations are written by the caller). */
static fmi2Status write_outputs(ModelInstance *m, double t)
{
    double alpha, y[NY];
    read_state(m, y);
    if (!arm_angle(m, y[Y_QU] - y[Y_QS], &alpha))
        return model_error(m, "quarter_body: wheel travel %g m is beyond the arm's reach (L = %g m) "
                           "at t = %g s", y[Y_QU] - y[Y_QS], m->r[R_arm_length], t);
    m->r[R_hub_x_fl] = m->r[R_x0] + m->r[R_speed] * t;
    m->r[R_hub_vx_fl] = m->r[R_speed];
    m->r[R_hub_z_fl] = hub_height_static(m) + y[Y_QU];
    m->r[R_hub_vz_fl] = y[Y_VU];
    m->r[R_arm_angle_fl] = alpha;
    m->r[R_arm_rate_fl] = (y[Y_VU] - y[Y_VS]) / (m->r[R_arm_length] * cos(alpha));
    m->r[R_z_s] = y[Y_QS];
    m->r[R_vz_s] = y[Y_VS];
    m->r[R_chassis_vz_fl] = y[Y_VS];
    m->r[R_z_u] = y[Y_QU];
    return fmi2OK;
}

fmi2Status model_setup(ModelInstance *m)
{
    static const struct { int index; const char *name; } positive[] = {
        {R_sprung_mass, "sprung_mass"}, {R_arm_mass, "arm_mass"}, {R_wheel_mass, "wheel_mass"},
        {R_arm_length, "arm_length"}, {R_tire_k_static, "tire_k_static"}, {R_tire_r0, "tire_r0"},
    };
    for (size_t k = 0; k < sizeof positive / sizeof positive[0]; k++) {
        double v = m->r[positive[k].index];
        if (!(v > 0.0) || !isfinite(v))
            return model_error(m, "quarter_body: parameter %s = %g must be finite and > 0", positive[k].name, v);
    }
    if (!(m->r[R_gravity] >= 0.0) || !isfinite(m->r[R_gravity]))
        return model_error(m, "quarter_body: parameter gravity = %g must be finite and >= 0", m->r[R_gravity]);
    ArmGeometry g = geometry(m);
    double a0 = m->r[R_arm_mean_angle];
    if (fabs(cos(a0)) < 1e-6)
        return model_error(m, "quarter_body: arm_mean_angle = %g rad puts the arm vertical", a0);
    if (!(arm_actuator_length(&g, a0) > 0.0) || fabs(arm_actuator_lever(&g, a0)) < 1e-9)
        return model_error(m, "quarter_body: arm geometry (eye %g m, mount %g m, angle %g rad) gives "
                           "no actuator lever at arm_mean_angle = %g rad", g.eye_distance,
                           g.mount_distance, g.mount_angle, a0);
    double ms = m->r[R_sprung_mass], mu = unsprung_mass(m), grav = m->r[R_gravity];
    double y[NY] = {0.0, 0.0, 0.0, 0.0};
    write_state(m, y);
    m->r[R_act_force_static_fl] = arm_actuator_force_from_vertical(&g, a0, ms * grav);
    m->r[R_tire_fz_static_fl] = (ms + mu) * grav;
    m->r[R_hub_az_fl] = 0.0;
    m->r[R_az_s] = 0.0;
    return write_outputs(m, m->time);
}

fmi2Status model_update(ModelInstance *m)
{
    return write_outputs(m, m->time);
}

static int state_derivative(const void *context, const double *y, double *dy)
{
    return derivatives(context, y, dy) ? 0 : -1;
}

fmi2Status model_step(ModelInstance *m, double h)
{
    double y[NY], dy[NY];
    OdeSystem system = {NY, state_derivative, NULL, m};
    read_state(m, y);
    if (fixed_step_advance(&system, FIXED_STEP_RK4, y, h, m->i[I_substeps]) != 0)
        return model_error(m, "quarter_body: state left the arm's range or became NaN/Inf in the "
                           "step from t = %g s to %g s", m->time, m->time + h);
    if (!derivatives(m, y, dy))
        return model_error(m, "quarter_body: state left the arm's range or became NaN/Inf at t = %g s",
                           m->time + h);
    write_state(m, y);
    m->r[R_az_s] = dy[Y_VS];
    m->r[R_hub_az_fl] = dy[Y_VU];
    return write_outputs(m, m->time + h);
}

void model_cleanup(ModelInstance *m) { (void)m; }
