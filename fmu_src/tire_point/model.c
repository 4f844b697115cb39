/* Single-point tire (DESIGN.md §4): per wheel, a vertical spring-damper between the hub and the road
 * point under it. Compression d = r0 - (z_hub - z_road), its rate
 * d' = -(vz_hub - slope * vx_hub - vz_road), vz_road the road's own rate (a tilting rig; else 0).
 * Force F = max(0, k d + c d') while d > 0, else 0: the tire never pulls. No state.
 */
#include "model.h"

static void wheel_force(ModelInstance *m, int w) {
    double compression = m->r[R_unloaded_radius] - (m->r[R_hub_z(w)] - m->r[R_road_z(w)]);
    double road_rate = m->r[R_road_dzdx(w)] * m->r[R_hub_vx(w)] + m->r[R_road_vz(w)];
    double compression_rate = -(m->r[R_hub_vz(w)] - road_rate);
    double force = 0.0;
    if (compression > 0.0) {
        force = m->r[R_stiffness] * compression + m->r[R_damping] * compression_rate;
        if (force < 0.0) force = 0.0;
    }
    m->r[R_tire_fz(w)] = force;
    m->r[R_deflection(w)] = compression;
    m->b[B_contact(w)] = force > 0.0;
}

fmi2Status model_update(ModelInstance *m) {
    for (int w = 0; w < N_WHEELS; w++) wheel_force(m, w);
    return fmi2OK;
}

fmi2Status model_setup(ModelInstance *m) { return model_update(m); }

fmi2Status model_step(ModelInstance *m, double h) {
    (void)h;
    return model_update(m);
}

void model_cleanup(ModelInstance *m) { (void)m; }
