/* model.c - FMI glue of the road FMU: parameters -> RoadProfile (road.c) -> per-wheel outputs.
 *
 * Wheels fl, ml, rl run on the left track, fr, mr, rr on the right.  Wheels on one track see the
 * same profile; the delay between axles follows from their hub_x.  Each track is flat across its
 * width; the lateral tilt turns the whole ground as a plane about the left track's line.  With
 * envelope_radius > 0 the cam outputs give the profile as a disc of that radius sees it
 * (envelope.c), averaged over five strips of the row an enveloping tire asks for.  The road has no state, so model_step
 * only refreshes the outputs from the held inputs.
 *
 * The profile is kept across fmi2Reset while every parameter that shapes it (and the size and
 * modification time of a profile file) is unchanged: an optimizer re-running the same terrain
 * thousands of times pays for the profile once.
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "model.h"
#include "envelope.h"
#include "road.h"

#define DEFAULT_TRACK_FILE "skogforsk_track_estimate.csv" /* in the FMU's resources/ */
#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

/* Track of each wheel, in the order W_FL .. W_RR. */
static const int WHEEL_SIDE[N_WHEELS] = {ROAD_LEFT, ROAD_RIGHT, ROAD_LEFT,
                                         ROAD_RIGHT, ROAD_LEFT, ROAD_RIGHT};

static const char *string_param(const ModelInstance *m, int index)
{
    return m->s[index] ? m->s[index] : "";
}

/* Path of the obstacle file: track_file, or the shipped estimate under resource_dir (malloc'd). */
static fmi2Status track_path(ModelInstance *m, char **path)
{
    const char *file = string_param(m, S_track_file);
    if (file[0]) {
        *path = malloc(strlen(file) + 1);
        if (*path) strcpy(*path, file);
    } else {
        if (!m->resource_dir)
            return model_error(m, "road: mode 'track' with an empty track_file needs the FMU's "
                                  "resources folder, but the importer gave no resource location; "
                                  "set track_file to a CSV path");
        size_t len = strlen(m->resource_dir);
        int slash = len > 0 && m->resource_dir[len - 1] == '/';
        *path = malloc(len + sizeof DEFAULT_TRACK_FILE + 2);
        if (*path) strcat(strcat(strcpy(*path, m->resource_dir), slash ? "" : "/"), DEFAULT_TRACK_FILE);
    }
    return *path ? fmi2OK : model_error(m, "road: out of memory");
}

static fmi2Status fill_iso8608(ModelInstance *m, RoadProfile *p, char *err, size_t err_len)
{
    RoadIsoParams ip;
    ip.iso_class = string_param(m, S_iso_class);
    ip.waviness = m->r[R_waviness];
    ip.n_min = m->r[R_n_min];
    ip.n_max = m->r[R_n_max];
    ip.track_width = m->r[R_track_width];
    ip.seed = (uint64_t)(int64_t)m->i[I_seed];
    return road_fill_iso8608(p, &ip, err, err_len) ? model_error(m, "%s", err) : fmi2OK;
}

static fmi2Status fill_track(ModelInstance *m, RoadProfile *p, char *err, size_t err_len)
{
    char *path = NULL;
    if (track_path(m, &path) != fmi2OK) return fmi2Error;
    int failed = road_fill_track_csv(p, path, err, err_len);
    free(path);
    return failed ? model_error(m, "road: track_file: %s", err) : fmi2OK;
}

static fmi2Status fill_csv(ModelInstance *m, RoadProfile *p, char *err, size_t err_len)
{
    const char *path = string_param(m, S_profile_file);
    if (!path[0]) return model_error(m, "road: mode 'csv' needs profile_file (a CSV x,z_left,z_right or x,z)");
    return road_fill_profile_csv(p, path, err, err_len) ? model_error(m, "road: profile_file: %s", err)
                                                        : fmi2OK;
}

static fmi2Status fill_profile(ModelInstance *m, RoadProfile *p)
{
    char err[1024];
    const char *mode = string_param(m, S_mode);
    if (!strcmp(mode, "iso8608")) return fill_iso8608(m, p, err, sizeof err);
    if (!strcmp(mode, "track")) return fill_track(m, p, err, sizeof err);
    if (!strcmp(mode, "csv")) return fill_csv(m, p, err, sizeof err);
    return model_error(m, "road: mode = '%s', expected one of iso8608, track, csv", mode);
}

typedef struct {
    RoadProfile *profile;
    char key[1024];          /* the parameters the profile was built from */
    RoadEnvelope *envelope;  /* for envelope_radius > 0, built from this profile */
} RoadData;

static void file_stamp(const char *path, char *out, size_t size)
{
    struct stat st;
    if (path[0] && stat(path, &st) == 0)
        snprintf(out, size, "%lld/%lld", (long long)st.st_size, (long long)st.st_mtime);
    else
        snprintf(out, size, "-");
}

/* Every parameter that shapes the profile, as text. */
static void profile_key(const ModelInstance *m, char *key, size_t size)
{
    char track_stamp[64], profile_stamp[64];
    file_stamp(string_param(m, S_track_file), track_stamp, sizeof track_stamp);
    file_stamp(string_param(m, S_profile_file), profile_stamp, sizeof profile_stamp);
    snprintf(key, size, "%s|%.17g|%.17g|%.17g|%s|%.17g|%d|%.17g|%.17g|%.17g|%.17g|%.17g|%s@%s|%s@%s|%s",
             string_param(m, S_mode), m->r[R_x_start], m->r[R_length], m->r[R_dx],
             string_param(m, S_iso_class), m->r[R_waviness], m->i[I_seed], m->r[R_n_min],
             m->r[R_n_max], m->r[R_track_width], m->r[R_fade_in_start], m->r[R_fade_in_length],
             string_param(m, S_track_file), track_stamp, string_param(m, S_profile_file),
             profile_stamp, m->resource_dir ? m->resource_dir : "");
}

static fmi2Status build_profile(ModelInstance *m, RoadProfile **out)
{
    char err[512];
    if (!(m->r[R_fade_in_length] >= 0.0))
        return model_error(m, "road: fade_in_length = %g, expected >= 0 (m)", m->r[R_fade_in_length]);
    RoadProfile *p = road_create(m->r[R_x_start], m->r[R_length], m->r[R_dx], err, sizeof err);
    if (!p) return model_error(m, "%s", err);
    if (fill_profile(m, p) != fmi2OK) {
        road_destroy(p);
        return fmi2Error;
    }
    road_fade_in(p, m->r[R_fade_in_start], m->r[R_fade_in_length]);
    *out = p;
    return fmi2OK;
}

/* The disc envelope for envelope_radius, rebuilt only when the radius or the profile changed. */
static fmi2Status build_envelope(ModelInstance *m, RoadData *data)
{
    char err[256];
    double radius = m->r[R_envelope_radius];
    if (data->envelope && road_envelope_radius(data->envelope) == radius) return fmi2OK;
    road_envelope_destroy(data->envelope);
    data->envelope = NULL;
    if (radius == 0.0) return fmi2OK;
    data->envelope = road_envelope_create(data->profile, radius, err, sizeof err);
    return data->envelope ? fmi2OK : model_error(m, "%s", err);
}

static fmi2Status check_tilt(ModelInstance *m)
{
    if (m->r[R_tilt_height] != 0.0 && !(m->r[R_track_width] > 0.0))
        return model_error(m, "road: tilt_height = %g needs track_width > 0 (m), found %g",
                           m->r[R_tilt_height], m->r[R_track_width]);
    return fmi2OK;
}

fmi2Status model_setup(ModelInstance *m)
{
    char key[sizeof ((RoadData *)0)->key];
    if (check_tilt(m) != fmi2OK) return fmi2Error;
    profile_key(m, key, sizeof key);
    RoadData *data = m->priv;
    if (!(data && data->profile && strcmp(data->key, key) == 0)) {
        model_cleanup(m);
        data = calloc(1, sizeof *data);
        if (!data) return model_error(m, "road: out of memory");
        if (build_profile(m, &data->profile) != fmi2OK) {
            free(data);
            return fmi2Error;
        }
        memcpy(data->key, key, sizeof key);
        m->priv = data;
    }
    if (build_envelope(m, data) != fmi2OK) return fmi2Error;
    return model_update(m);
}

/* The lateral tilt at time t: the right track's extra height (m) and its rate (m/s). */
static void tilt(const ModelInstance *m, double t, double *height, double *rate)
{
    double top = m->r[R_tilt_height], duration = m->r[R_tilt_time];
    *height = 0.0;
    *rate = 0.0;
    if (top == 0.0 || t <= 0.0) return;
    if (t >= duration) {
        *height = top;
        return;
    }
    *height = 0.5 * top * (1.0 - cos(M_PI * t / duration));
    *rate = 0.5 * top * M_PI / duration * sin(M_PI * t / duration);
}

/* The tilted ground plane at lateral position y: height z_tilt = lift (B/2 - y) / B, which is 0 on
 * the left track (y = B/2) and the right track's lift on the right one (y = -B/2); its cross slope
 * dz/dy and its rate in time. */
typedef struct {
    double z, dzdy, vz;
} Tilt;

static Tilt tilt_plane(const ModelInstance *m, double t, double y)
{
    Tilt plane = {0.0, 0.0, 0.0};
    double lift, lift_rate, width = m->r[R_track_width];
    tilt(m, t, &lift, &lift_rate);
    if (lift == 0.0 && lift_rate == 0.0) return plane;
    double share = (0.5 * width - y) / width;
    plane.z = lift * share;
    plane.dzdy = -lift / width;
    plane.vz = lift_rate * share;
    return plane;
}

/* Height, slopes and rate of one wheel from its hub_x and hub_y at time t. */
static void update_wheel(ModelInstance *m, const RoadProfile *p, int w, double t)
{
    int side = WHEEL_SIDE[w];
    double x = m->r[R_hub_x(w)];        /* m */
    Tilt plane = tilt_plane(m, t, m->r[R_hub_y(w)]);
    m->r[R_road_z(w)] = road_height(p, side, x) + plane.z;
    m->r[R_road_dzdx(w)] = road_slope(p, side, x);
    m->r[R_road_dzdy(w)] = plane.dzdy;
    m->r[R_road_vz(w)] = plane.vz;
}

static fmi2Status update_at(ModelInstance *m, double t)
{
    const RoadData *data = m->priv;
    const RoadProfile *p = data ? data->profile : NULL;
    if (!p) return model_error(m, "road: outputs asked before a successful set-up");
    for (int w = 0; w < N_WHEELS; w++) update_wheel(m, p, w, t);
    m->r[R_cam_radius] = m->r[R_envelope_radius];
    return fmi2OK;
}

fmi2Status model_update(ModelInstance *m) { return update_at(m, m->time); }

/* The profile at x as a disc of envelope_radius sees it (the raw profile for radius 0). */
static void enveloped(const RoadData *data, int side, double x, double *z, double *dzdx)
{
    if (data->envelope) {
        road_envelope_at(data->envelope, side, x, z, dzdx);
    } else {
        *z = road_height(data->profile, side, x);
        *dzdx = road_slope(data->profile, side, x);
    }
}

/* The cam outputs at m->time (on demand: only an enveloping tire reads them): CAMS cams spread evenly
 * over hub_x +- cam_half_base, each standing for the strip of the row around it, as wide as the
 * cams' spacing.  With an envelope a cam's height is the mean of the disc envelope over its strip and
 * its slope the difference of the envelope across it over the width: the exact derivative of the
 * mean, continuous even where the envelope has a kink (a disc meeting a log), so an enveloping tire's
 * damper sees no jump.  A strip narrower than the integral's table takes Simpson's rule. */
#define CAMS 5
static void strip_cams(const RoadData *data, int side, double x, double half_base, double cam_z[CAMS],
                       double cam_dzdx[CAMS])
{
    double spacing = 2.0 * half_base / (CAMS - 1), edge_z[CAMS + 1], edge_area[CAMS + 1], slope;
    const RoadEnvelope *e = data->envelope;
    if (!e || !(spacing > 1e-9)) { /* a point per cam */
        for (int k = 0; k < CAMS; k++) enveloped(data, side, x + (k - (CAMS - 1) / 2.0) * spacing, &cam_z[k], &cam_dzdx[k]);
        return;
    }
    double level_z;
    if (road_envelope_level(e, side, x - 0.5 * CAMS * spacing, x + 0.5 * CAMS * spacing, &level_z)) {
        for (int k = 0; k < CAMS; k++) {
            cam_z[k] = level_z;
            cam_dzdx[k] = 0.0;
        }
        return;
    }
    int narrow = spacing < road_envelope_integral_spacing(e);
    for (int k = 0; k <= CAMS; k++) {
        double edge = x + (k - CAMS / 2.0) * spacing;
        road_envelope_at(e, side, edge, &edge_z[k], &slope);
        if (!narrow) edge_area[k] = road_envelope_integral(e, side, edge, edge_z[k]);
    }
    for (int k = 0; k < CAMS; k++) {
        cam_dzdx[k] = (edge_z[k + 1] - edge_z[k]) / spacing;
        if (narrow) {
            double centre;
            road_envelope_at(e, side, x + (k - (CAMS - 1) / 2.0) * spacing, &centre, &slope);
            cam_z[k] = (edge_z[k] + 4.0 * centre + edge_z[k + 1]) / 6.0;
        } else {
            cam_z[k] = (edge_area[k + 1] - edge_area[k]) / spacing;
        }
    }
}

fmi2Status model_on_demand(ModelInstance *m)
{
    static const int CAM_Z[CAMS] = {R_cam_z_0_fl, R_cam_z_1_fl, R_cam_z_2_fl, R_cam_z_3_fl, R_cam_z_4_fl};
    static const int CAM_DZDX[CAMS] = {R_cam_dzdx_0_fl, R_cam_dzdx_1_fl, R_cam_dzdx_2_fl, R_cam_dzdx_3_fl,
                                       R_cam_dzdx_4_fl};
    const RoadData *data = m->priv;
    if (!data || !data->profile) return model_error(m, "road: outputs asked before a successful set-up");
    for (int w = 0; w < N_WHEELS; w++) {
        double cam_z[CAMS], cam_dzdx[CAMS], half_base = m->r[R_cam_half_base(w)];
        double lift = tilt_plane(m, m->time, m->r[R_hub_y(w)]).z;
        strip_cams(data, WHEEL_SIDE[w], m->r[R_hub_x(w)], half_base, cam_z, cam_dzdx);
        for (int k = 0; k < CAMS; k++) {
            m->r[CAM_Z[k] + w] = cam_z[k] + lift;
            m->r[CAM_DZDX[k] + w] = cam_dzdx[k];
        }
        m->r[R_cam_base(w)] = 2.0 * half_base;
    }
    return fmi2OK;
}

fmi2Status model_step(ModelInstance *m, double h)
{
    return update_at(m, m->time + h); /* no state: the outputs at the step's end, inputs held */
}

void model_cleanup(ModelInstance *m)
{
    RoadData *data = m->priv;
    if (data) {
        road_envelope_destroy(data->envelope);
        road_destroy(data->profile);
    }
    free(data);
    m->priv = NULL;
}
