/* FMI glue of the linear XT28 body: the matrices file (linear_model.c) checked against this FMU's
 * interface, then stepped exactly under the held inputs (zoh.c).  docs/body-linear.md.
 *
 * Set-up: the file (parameter `matrices`, or resources/xt28_body_linear.txt) must linearize
 * MODEL_VARIABLES_FROM (xt28_body, whose variable rows this FMU takes), its inputs and outputs must
 * be exactly this FMU's Real inputs and outputs (any order: mapped by name), and every parameter of
 * this run must equal the value the file was linearized at, but for integrator_order and substeps,
 * which only choose xt28_body's integrator.  The state starts at the operating point (dx = 0) and
 * every output at y0.
 *
 * Step h: with z = [dx; du] (du = u - u0, held over the step), dx <- Ad dx + Bd du, where Ad, Bd are
 * the zero-order hold of A, B at h (computed at the first step, again when h changes); then
 * y = y0 + y_rate t + C dx + D du with t the time since the start.  As in xt28_body, no output
 * depends directly on an input: the outputs use the inputs held over the last step (the non-linear
 * body's accelerations come from its last derivative evaluation), so model_update has nothing to
 * do.  Exact zeros of [Ad Bd] and [C D] are skipped (the rows are stored sparse): most outputs see
 * a few states only.  energy and angmom_* are computed when read, like xt28_body's.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "linear_model.h"
#include "model.h"
#include "zoh.h"

#define DEFAULT_MATRICES_FILE "xt28_body_linear.txt" /* in the FMU's resources/ */
#define ERROR_SIZE 900
#define HOW_TO_MAKE "run `cosim linearize CONFIG --out FILE` for this configuration and set matrices to FILE"

/* Rows of a sparse matrix over z = [dx; du]: row r is sum_k value[k] z[column[k]] for k in
 * start[r] .. start[r + 1] - 1. */
typedef struct {
    int rows;
    int *start, *column;
    double *value;
} SparseRows;

/* One output row of [C D]: its variable, offset and drift. */
typedef struct {
    int index;            /* R_ index */
    double y0, y_rate;
} OutputRow;

typedef struct {
    LinearModel *model;
    char key[1200];       /* path and file stamp the model was read from */
    int *input_index;     /* R_ index of file input j */
    double *z;            /* [dx; du] */
    double *dx_next;
    double h;             /* step size of `step`; 0 = not discretized yet */
    SparseRows step;      /* [Ad Bd] */
    SparseRows outputs, on_demand;   /* [C D] of the outputs written at every step / when read */
    OutputRow *output_rows, *on_demand_rows;
    double start_time;
} LinearPriv;

static void free_rows(SparseRows *rows)
{
    free(rows->start);
    free(rows->column);
    free(rows->value);
    memset(rows, 0, sizeof *rows);
}

/* The non-zeros of `count` rows of [left right] (left: n_left columns, right: n_right), row k
 * taken from row pick[k] (or k when pick is NULL).  0, or -1 when out of memory. */
static int sparse_rows(SparseRows *out, int count, const int *pick, const double *left, int n_left,
                       const double *right, int n_right)
{
    size_t nonzero = 0;
    free_rows(out);
    for (int k = 0; k < count; k++) {
        const size_t r = (size_t)(pick ? pick[k] : k);
        for (int j = 0; j < n_left; j++) nonzero += left[r * n_left + j] != 0.0;
        for (int j = 0; j < n_right; j++) nonzero += right[r * n_right + j] != 0.0;
    }
    out->rows = count;
    out->start = malloc(((size_t)count + 1) * sizeof *out->start);
    out->column = malloc((nonzero + 1) * sizeof *out->column);
    out->value = malloc((nonzero + 1) * sizeof *out->value);
    if (!out->start || !out->column || !out->value) return -1;
    size_t e = 0;
    for (int k = 0; k < count; k++) {
        const size_t r = (size_t)(pick ? pick[k] : k);
        out->start[k] = (int)e;
        for (int j = 0; j < n_left + n_right; j++) {
            const double v = j < n_left ? left[r * n_left + j] : right[r * n_right + (j - n_left)];
            if (v == 0.0) continue;
            out->column[e] = j;
            out->value[e++] = v;
        }
    }
    out->start[count] = (int)e;
    return 0;
}

static inline double row_times(const SparseRows *rows, int r, const double *z)
{
    double sum = 0.0;
    for (int k = rows->start[r]; k < rows->start[r + 1]; k++) sum += rows->value[k] * z[rows->column[k]];
    return sum;
}

/* The outputs of `rows` at simulation time `time` (s). */
static void write_outputs(ModelInstance *m, const SparseRows *rows, const OutputRow *out, double time)
{
    const LinearPriv *priv = m->priv;
    const double t = time - priv->start_time;
    for (int r = 0; r < rows->rows; r++)
        m->r[out[r].index] = out[r].y0 + out[r].y_rate * t + row_times(rows, r, priv->z);
}

static void free_priv(LinearPriv *priv)
{
    if (!priv) return;
    linear_model_free(priv->model);
    free(priv->input_index);
    free(priv->z);
    free(priv->dx_next);
    free_rows(&priv->step);
    free_rows(&priv->outputs);
    free_rows(&priv->on_demand);
    free(priv->output_rows);
    free(priv->on_demand_rows);
    free(priv);
}

/* ---- the file and its checks ----------------------------------------------------------------- */

/* The matrices file's path (malloc'd), or NULL after model_error. */
static char *matrices_path(ModelInstance *m)
{
    const char *file = m->s[S_matrices] ? m->s[S_matrices] : "";
    char *path;
    if (file[0]) {
        path = malloc(strlen(file) + 1);
        if (path) strcpy(path, file);
    } else {
        struct stat st;
        const char *dir = m->resource_dir ? m->resource_dir : "";
        path = malloc(strlen(dir) + sizeof DEFAULT_MATRICES_FILE + 2);
        if (path) sprintf(path, "%s/%s", dir, DEFAULT_MATRICES_FILE);
        if (path && (!m->resource_dir || stat(path, &st) != 0)) {
            free(path);
            model_error(m, "xt28_body_linear: no matrices file: the parameter matrices is empty and the "
                           "FMU ships no resources/%s; " HOW_TO_MAKE, DEFAULT_MATRICES_FILE);
            return NULL;
        }
    }
    if (!path) model_error(m, "xt28_body_linear: out of memory");
    return path;
}

/* "path|size|mtime": the model read from a file is kept while this is unchanged (fmi2Reset). */
static void file_key(const char *path, char *key, size_t size)
{
    struct stat st;
    if (stat(path, &st) == 0)
        snprintf(key, size, "%s|%lld|%lld", path, (long long)st.st_size, (long long)st.st_mtime);
    else
        snprintf(key, size, "%s|-", path);
}

/* R_ index of the Real variable `name` of this causality, or -1. */
static int real_index(const char *name, Causality causality)
{
    for (int k = 0; k < N_REAL; k++)
        if (model_real_vars[k].causality == causality && !strcmp(model_real_vars[k].name, name)) return k;
    return -1;
}

static int count_reals(Causality causality)
{
    int count = 0;
    for (int k = 0; k < N_REAL; k++) count += model_real_vars[k].causality == causality;
    return count;
}

/* file names -> R_ indices; every Real variable of the causality named exactly once. */
static fmi2Status map_names(ModelInstance *m, const char *path, const char *what, char **names, int n,
                            Causality causality, int *index)
{
    for (int j = 0; j < n; j++) {
        index[j] = real_index(names[j], causality);
        if (index[j] < 0)
            return model_error(m, "xt28_body_linear: matrices file '%s': %s '%s' is not a Real %s of "
                                  "xt28_body_linear (a file of another model or version?); " HOW_TO_MAKE,
                               path, what, names[j], what);
    }
    if (n != count_reals(causality))
        for (int k = 0; k < N_REAL; k++) {
            if (model_real_vars[k].causality != causality) continue;
            int found = 0;
            for (int j = 0; j < n && !found; j++) found = index[j] == k;
            if (!found)
                return model_error(m, "xt28_body_linear: matrices file '%s' has no %s '%s' (it lists %d "
                                      "%ss, the FMU has %d); " HOW_TO_MAKE,
                                   path, what, model_real_vars[k].name, n, what, count_reals(causality));
        }
    return fmi2OK;
}

/* Shortest of %.15g / %.17g that reads back to the same double. */
static void format_value(double value, char *text, size_t size)
{
    snprintf(text, size, "%.15g", value);
    if (strtod(text, NULL) != value) snprintf(text, size, "%.17g", value);
}

/* Parameters that choose only xt28_body's numerical integrator: they do not change the linear model. */
static int ignored_parameter(const char *name)
{
    return !strcmp(name, "integrator_order") || !strcmp(name, "substeps");
}

/* This run's value of parameter `name` (Real, Integer or Boolean); 0 when there is none. */
static int parameter_value(const ModelInstance *m, const char *name, double *value)
{
    for (int k = 0; k < N_REAL; k++)
        if (model_real_vars[k].causality == CAUSALITY_PARAMETER && !strcmp(model_real_vars[k].name, name))
            return *value = m->r[k], 1;
    for (int k = 0; k < N_INTEGER; k++)
        if (model_integer_vars[k].causality == CAUSALITY_PARAMETER && !strcmp(model_integer_vars[k].name, name))
            return *value = m->i[k], 1;
    for (int k = 0; k < N_BOOLEAN; k++)
        if (model_boolean_vars[k].causality == CAUSALITY_PARAMETER && !strcmp(model_boolean_vars[k].name, name))
            return *value = m->b[k] ? 1.0 : 0.0, 1;
    return 0;
}

static int file_has_parameter(const LinearModel *model, const char *name)
{
    for (int k = 0; k < model->np; k++)
        if (!strcmp(model->parameter_names[k], name)) return 1;
    return 0;
}

/* A parameter of this FMU that the file must give: not a String, not ignored. */
static fmi2Status check_listed(ModelInstance *m, const char *path, const LinearModel *model,
                               const VarInfo *vars, int count)
{
    for (int k = 0; k < count; k++)
        if (vars[k].causality == CAUSALITY_PARAMETER && !ignored_parameter(vars[k].name) &&
            !file_has_parameter(model, vars[k].name))
            return model_error(m, "xt28_body_linear: matrices file '%s' does not give parameter %s (the "
                                  "value it was linearized at); " HOW_TO_MAKE, path, vars[k].name);
    return fmi2OK;
}

static fmi2Status check_parameters(ModelInstance *m, const char *path, const LinearModel *model)
{
    for (int k = 0; k < model->np; k++) {
        const char *name = model->parameter_names[k];
        double value;
        char here[40], there[40];
        if (!parameter_value(m, name, &value))
            return model_error(m, "xt28_body_linear: matrices file '%s' gives parameter %s, which "
                                  "xt28_body_linear does not have (a file of another model or version?); "
                                  HOW_TO_MAKE, path, name);
        if (ignored_parameter(name) || value == model->parameter_values[k]) continue;
        format_value(value, here, sizeof here);
        format_value(model->parameter_values[k], there, sizeof there);
        return model_error(m, "xt28_body_linear: parameter %s = %s in this run, but the matrices file '%s' "
                              "was linearized at %s = %s; a linear model holds only at its linearization "
                              "point: " HOW_TO_MAKE, name, here, path, name, there);
    }
    if (check_listed(m, path, model, model_real_vars, N_REAL) != fmi2OK ||
        check_listed(m, path, model, model_integer_vars, N_INTEGER) != fmi2OK ||
        check_listed(m, path, model, model_boolean_vars, N_BOOLEAN) != fmi2OK)
        return fmi2Error;
    return fmi2OK;
}

/* ---- set-up ----------------------------------------------------------------------------------- */

/* Read the file, map its inputs, split its outputs into the eager and the on-demand rows. */
static fmi2Status load_model(ModelInstance *m, LinearPriv *priv, const char *path)
{
    char err[ERROR_SIZE];
    LinearModel *model = priv->model = linear_model_read(path, err, sizeof err);
    if (!model) return model_error(m, "xt28_body_linear: %s", err);
    if (strcmp(model->model, MODEL_VARIABLES_FROM) != 0)
        return model_error(m, "xt28_body_linear: matrices file '%s' is a linear model of '%s', expected "
                              "one of '%s'; " HOW_TO_MAKE, path, model->model, MODEL_VARIABLES_FROM);
    const int nz = model->nx + model->nu, ny = model->ny;
    int *output_index = malloc(((size_t)ny + 1) * sizeof *output_index);
    int *eager = malloc(((size_t)ny + 1) * sizeof *eager), *lazy = malloc(((size_t)ny + 1) * sizeof *lazy);
    priv->input_index = malloc(((size_t)model->nu + 1) * sizeof *priv->input_index);
    priv->z = calloc((size_t)nz + 1, sizeof *priv->z);
    priv->dx_next = calloc((size_t)model->nx + 1, sizeof *priv->dx_next);
    priv->output_rows = malloc(((size_t)ny + 1) * sizeof *priv->output_rows);
    priv->on_demand_rows = malloc(((size_t)ny + 1) * sizeof *priv->on_demand_rows);
    fmi2Status status = fmi2Error;
    if (!output_index || !eager || !lazy || !priv->input_index || !priv->z || !priv->dx_next ||
        !priv->output_rows || !priv->on_demand_rows) {
        model_error(m, "xt28_body_linear: out of memory");
    } else if (map_names(m, path, "input", model->input_names, model->nu, CAUSALITY_INPUT,
                         priv->input_index) == fmi2OK &&
               map_names(m, path, "output", model->output_names, ny, CAUSALITY_OUTPUT, output_index) == fmi2OK) {
        int n_eager = 0, n_lazy = 0;
        for (int i = 0; i < ny; i++) {
            const OutputRow row = {output_index[i], model->y0[i], model->y_rate[i]};
            if (model_real_vars[output_index[i]].on_demand) {
                priv->on_demand_rows[n_lazy] = row;
                lazy[n_lazy++] = i;
            } else {
                priv->output_rows[n_eager] = row;
                eager[n_eager++] = i;
            }
        }
        if (sparse_rows(&priv->outputs, n_eager, eager, model->C, model->nx, model->D, model->nu) == 0 &&
            sparse_rows(&priv->on_demand, n_lazy, lazy, model->C, model->nx, model->D, model->nu) == 0)
            status = fmi2OK;
        else
            model_error(m, "xt28_body_linear: out of memory");
    }
    free(output_index);
    free(eager);
    free(lazy);
    return status;
}

/* [Ad Bd] at step h into priv->step. */
static fmi2Status discretize(ModelInstance *m, LinearPriv *priv, double h)
{
    const LinearModel *model = priv->model;
    const size_t nx = (size_t)model->nx, nu = (size_t)model->nu;
    double *Ad = malloc((nx * nx + nx * nu + 1) * sizeof *Ad), *Bd = Ad + nx * nx;
    fmi2Status status = fmi2OK;
    if (!Ad) return model_error(m, "xt28_body_linear: out of memory");
    if (zoh_discretize(model->nx, model->nu, model->A, model->B, h, Ad, Bd) != 0)
        status = model_error(m, "xt28_body_linear: the zero-order hold of the matrices file's A, B at the "
                                "step h = %g s failed (not finite, or out of memory)", h);
    else if (sparse_rows(&priv->step, model->nx, NULL, Ad, model->nx, Bd, model->nu) != 0)
        status = model_error(m, "xt28_body_linear: out of memory");
    else
        priv->h = h;
    free(Ad);
    return status;
}

fmi2Status model_setup(ModelInstance *m)
{
    char key[sizeof ((LinearPriv *)0)->key];
    char *path = matrices_path(m);
    if (!path) return fmi2Error;
    file_key(path, key, sizeof key);
    LinearPriv *priv = m->priv;
    if (!priv || strcmp(priv->key, key) != 0) { /* else: the same file, read and discretized before */
        model_cleanup(m);
        priv = m->priv = calloc(1, sizeof *priv);
        if (!priv) {
            free(path);
            return model_error(m, "xt28_body_linear: out of memory");
        }
        if (load_model(m, priv, path) != fmi2OK) {
            free(path);
            model_cleanup(m);
            return fmi2Error;
        }
        snprintf(priv->key, sizeof priv->key, "%s", key);
    }
    fmi2Status status = check_parameters(m, path, priv->model);
    free(path);
    if (status != fmi2OK) return fmi2Error;
    memset(priv->z, 0, ((size_t)priv->model->nx + (size_t)priv->model->nu) * sizeof *priv->z);
    priv->start_time = m->time;
    write_outputs(m, &priv->outputs, priv->output_rows, m->time);
    return fmi2OK;
}

/* ---- stepping --------------------------------------------------------------------------------- */

fmi2Status model_update(ModelInstance *m)
{
    /* The outputs depend on the state and on the inputs held over the last step, not on the inputs
     * set since (no direct feedthrough, as xt28_body): they are up to date. */
    if (!m->priv) return model_error(m, "xt28_body_linear: model_update before model_setup");
    return fmi2OK;
}

fmi2Status model_step(ModelInstance *m, double h)
{
    LinearPriv *priv = m->priv;
    if (!priv) return model_error(m, "xt28_body_linear: model_step before model_setup");
    if (h != priv->h && discretize(m, priv, h) != fmi2OK) return fmi2Error;
    const LinearModel *model = priv->model;
    const int nx = model->nx;
    double *z = priv->z;
    for (int j = 0; j < model->nu; j++) z[nx + j] = m->r[priv->input_index[j]] - model->u0[j];
    for (int i = 0; i < nx; i++) priv->dx_next[i] = row_times(&priv->step, i, z);
    for (int i = 0; i < nx; i++) {
        if (!isfinite(priv->dx_next[i]))
            return model_error(m, "xt28_body_linear: state %s became NaN/Inf in the step from t = %g s to %g s",
                               model->state_names[i], m->time, m->time + h);
        z[i] = priv->dx_next[i];
    }
    write_outputs(m, &priv->outputs, priv->output_rows, m->time + h); /* at the step's end */
    return fmi2OK;
}

/* energy and angmom_*: their rows of the file, when read. */
fmi2Status model_on_demand(ModelInstance *m)
{
    const LinearPriv *priv = m->priv;
    if (!priv) return model_error(m, "xt28_body_linear: outputs read before model_setup");
    write_outputs(m, &priv->on_demand, priv->on_demand_rows, m->time);
    return fmi2OK;
}

void model_cleanup(ModelInstance *m)
{
    free_priv(m->priv);
    m->priv = NULL;
}
