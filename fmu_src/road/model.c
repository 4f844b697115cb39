/* model.c - FMI glue of the road FMU: parameters -> RoadProfile (road.c) -> per-wheel outputs.
 *
 * Wheels fl, ml, rl run on the left track, fr, mr, rr on the right.  Wheels on one track see the
 * same profile; the delay between axles follows from their hub_x.  The road has no state, so
 * model_step only refreshes the outputs from the held inputs.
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
#include "road.h"

#define DEFAULT_TRACK_FILE "skogforsk_track_estimate.csv" /* in the FMU's resources/ */
#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif
#define WINDOW_SAMPLES 7                                  /* road_window_0 .. road_window_6 */

/* Track of each wheel, in the order W_FL .. W_RR. */
static const int WHEEL_SIDE[N_WHEELS] = {ROAD_LEFT, ROAD_RIGHT, ROAD_LEFT,
                                         ROAD_RIGHT, ROAD_LEFT, ROAD_RIGHT};

/* Index of the fl variable of each window sample (each is its own per-wheel block). */
static const int WINDOW_FL[WINDOW_SAMPLES] = {R_road_window_0_fl, R_road_window_1_fl,
                                              R_road_window_2_fl, R_road_window_3_fl,
                                              R_road_window_4_fl, R_road_window_5_fl,
                                              R_road_window_6_fl};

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
    char key[1024]; /* the parameters the profile was built from */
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

fmi2Status model_setup(ModelInstance *m)
{
    char key[sizeof ((RoadData *)0)->key];
    profile_key(m, key, sizeof key);
    RoadData *data = m->priv;
    if (data && data->profile && strcmp(data->key, key) == 0) return model_update(m);
    model_cleanup(m);
    data = calloc(1, sizeof *data);
    if (!data) return model_error(m, "road: out of memory");
    if (build_profile(m, &data->profile) != fmi2OK) {
        free(data);
        return fmi2Error;
    }
    memcpy(data->key, key, sizeof key);
    m->priv = data;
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

/* Height, slope and rate of one wheel from its hub_x at time t. */
static void update_wheel(ModelInstance *m, const RoadProfile *p, int w, double t)
{
    int side = WHEEL_SIDE[w];
    double x = m->r[R_hub_x_fl + w];        /* m */
    double lift = 0.0, lift_rate = 0.0;
    if (side == ROAD_RIGHT) tilt(m, t, &lift, &lift_rate);
    m->r[R_road_z_fl + w] = road_height(p, side, x) + lift;
    m->r[R_road_dzdx_fl + w] = road_slope(p, side, x);
    m->r[R_road_vz_fl + w] = lift_rate;
}

/* The 7-sample window of one wheel (an enveloping tire's input; on demand, as no current tire reads it). */
static void update_window(ModelInstance *m, const RoadProfile *p, int w, double t)
{
    int side = WHEEL_SIDE[w];
    double x = m->r[R_hub_x_fl + w];        /* m */
    double window_dx = m->r[R_window_dx];   /* m */
    double lift = 0.0, lift_rate = 0.0;
    if (side == ROAD_RIGHT) tilt(m, t, &lift, &lift_rate);
    for (int k = 0; k < WINDOW_SAMPLES; k++)
        m->r[WINDOW_FL[k] + w] = road_height(p, side, x + (k - 3) * window_dx) + lift;
}

static fmi2Status update_at(ModelInstance *m, double t)
{
    const RoadData *data = m->priv;
    const RoadProfile *p = data ? data->profile : NULL;
    if (!p) return model_error(m, "road: outputs asked before a successful set-up");
    for (int w = 0; w < N_WHEELS; w++) update_wheel(m, p, w, t);
    return fmi2OK;
}

fmi2Status model_update(ModelInstance *m) { return update_at(m, m->time); }

/* The road_window_* outputs at m->time (the time of the other outputs, after a step or an update). */
fmi2Status model_on_demand(ModelInstance *m)
{
    const RoadData *data = m->priv;
    if (!data || !data->profile) return model_error(m, "road: outputs asked before a successful set-up");
    for (int w = 0; w < N_WHEELS; w++) update_window(m, data->profile, w, m->time);
    return fmi2OK;
}

fmi2Status model_step(ModelInstance *m, double h)
{
    return update_at(m, m->time + h); /* no state: the outputs at the step's end, inputs held */
}

void model_cleanup(ModelInstance *m)
{
    RoadData *data = m->priv;
    if (data) road_destroy(data->profile);
    free(data);
    m->priv = NULL;
}
