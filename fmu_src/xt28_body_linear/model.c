/* FMI glue of the linear XT28 body: the matrices file (linear_model.c) checked against this FMU's
 * interface, then stepped exactly under the held inputs (zoh.c).  docs/body-linear.md.
 *
 * Set-up: the file (parameter `matrices`; empty: the one of the FMU's resources/ (the .txt files) linearized at
 * this run's parameters, `cosim build` ships one per operating point) must linearize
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
 * do.  The products skip the rows and columns of Ad, Bd, C and D that are all zero (constant
 * outputs; most outputs do not see the inputs) and store a sparse one compressed (block.c).  energy and angmom_* are computed when read,
 * like xt28_body's.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <dirent.h>
#include <sys/stat.h>

#include "block.h"
#include "linear_model.h"
#include "model.h"
#include "zoh.h"

#define RESOURCE_SUFFIX ".txt" /* the linear models in the FMU's resources/ */
#define ERROR_SIZE 900
#define HOW_TO_MAKE "run `cosim linearize CONFIG --out FILE` for this configuration and set matrices to FILE"

/* An output of the file: its variable, offset and drift. */
typedef struct {
    int index;            /* R_ index */
    double y0, y_rate;
} OutputRow;

/* Outputs written together (at every step, or when an on-demand one is read): y = y0 + y_rate t +
 * C dx + D du over their rows. */
typedef struct {
    int count;
    OutputRow *rows;
    Block C, D;
} OutputGroup;

typedef struct {
    LinearModel *model;
    char key[1200];       /* path and file stamp the model was read from */
    char *path;           /* the file the model was read from (malloc'd) */
    int *input_index;     /* R_ index of file input j */
    double *z;            /* [dx; du]: the state and the inputs held over the last step */
    double *dx_next, *sum, *work;
    double h;             /* step size of Ad, Bd; 0 = not discretized yet */
    Block Ad, Bd;
    OutputGroup outputs, on_demand;
    double start_time;
} LinearPriv;

/* The group's outputs at simulation time `time` (s), from priv->z. */
static void write_outputs(ModelInstance *m, const OutputGroup *group, double time)
{
    LinearPriv *priv = m->priv;
    const double t = time - priv->start_time;
    memset(priv->sum, 0, (size_t)group->count * sizeof *priv->sum);
    block_add(&group->C, priv->z, priv->sum, priv->work);
    block_add(&group->D, priv->z + priv->model->nx, priv->sum, priv->work);
    for (int k = 0; k < group->count; k++) {
        const OutputRow *row = &group->rows[k];
        m->r[row->index] = row->y0 + row->y_rate * t + priv->sum[k];
    }
}

static void free_group(OutputGroup *group)
{
    free(group->rows);
    block_free(&group->C);
    block_free(&group->D);
    memset(group, 0, sizeof *group);
}

static void free_priv(LinearPriv *priv)
{
    if (!priv) return;
    linear_model_free(priv->model);
    free(priv->path);
    free(priv->input_index);
    free(priv->z);
    free(priv->dx_next);
    free(priv->sum);
    free(priv->work);
    block_free(&priv->Ad);
    block_free(&priv->Bd);
    free_group(&priv->outputs);
    free_group(&priv->on_demand);
    free(priv);
}

/* ---- the file and its checks ----------------------------------------------------------------- */

static int parameter_value(const ModelInstance *m, const char *name, double *value);
static int ignored_parameter(const char *name);
static void format_value(double value, char *text, size_t size);

/* The first parameter of `model` whose value differs from this run's (its name and both values in
 * `text`), or 0 when every one agrees. */
static int parameter_differs(const ModelInstance *m, const LinearModel *model, char *text, size_t size)
{
    for (int k = 0; k < model->np; k++) {
        double value = NAN;
        char there[40], here[40];
        if (ignored_parameter(model->parameter_names[k])) continue;
        if (!parameter_value(m, model->parameter_names[k], &value) || value != model->parameter_values[k]) {
            format_value(model->parameter_values[k], there, sizeof there);
            format_value(value, here, sizeof here);
            snprintf(text, size, "%s %s (this run: %s)", model->parameter_names[k], there, here);
            return 1;
        }
    }
    return 0;
}

/* The file of the FMU's resources/ linearized at this run's parameters (malloc'd), or NULL after
 * model_error naming, for each file there, its first parameter that differs (or the two files that
 * both match: which one holds would be a matter of listing order). */
static char *matching_resource(ModelInstance *m)
{
    const char *dir = m->resource_dir ? m->resource_dir : "";
    char tried[ERROR_SIZE] = "", err[ERROR_SIZE];
    DIR *listing = m->resource_dir ? opendir(dir) : NULL;
    struct dirent *entry;
    char *found = NULL, *second = NULL;
    while (listing && !second && (entry = readdir(listing)) != NULL) {
        size_t n = strlen(entry->d_name), used = strlen(tried);
        if (n <= strlen(RESOURCE_SUFFIX) || strcmp(entry->d_name + n - strlen(RESOURCE_SUFFIX), RESOURCE_SUFFIX))
            continue;
        char *path = malloc(strlen(dir) + n + 2);
        if (!path) break;
        sprintf(path, "%s/%s", dir, entry->d_name);
        LinearModel *model = linear_model_read(path, err, sizeof err);
        char differs[200] = "";
        if (model && !parameter_differs(m, model, differs, sizeof differs)) {
            if (found) second = path;
            else found = path;
        } else {
            snprintf(tried + used, sizeof tried - used, "%s%s: %s", used ? "; " : "", entry->d_name,
                     model ? differs : "not a linear model");
            free(path);
        }
        if (model) linear_model_free(model);
    }
    if (listing) closedir(listing);
    if (second) {
        model_error(m, "xt28_body_linear: two linear models in the FMU's resources/ were linearized at this run's "
                       "parameters (%s and %s); set matrices to the one to use", found, second);
        free(found);
        free(second);
        return NULL;
    }
    if (!found)
        model_error(m, "xt28_body_linear: the parameter matrices is empty and no linear model in the FMU's "
                       "resources/ was linearized at this run's parameters (%s); " HOW_TO_MAKE,
                    tried[0] ? tried : "it holds none");
    return found;
}

static char *copy_of(const char *text)
{
    char *copy = malloc(strlen(text) + 1);
    if (copy) strcpy(copy, text);
    return copy;
}

/* The matrices file's path (malloc'd), or NULL after model_error. A reset run at the same
 * parameters takes the shipped model it used before without reading the others again. */
static char *matrices_path(ModelInstance *m)
{
    const char *file = m->s[S_matrices] ? m->s[S_matrices] : "";
    const LinearPriv *priv = m->priv;
    char differs[200];
    if (!file[0] && priv && priv->path && priv->model && !parameter_differs(m, priv->model, differs, sizeof differs))
        return copy_of(priv->path);
    if (!file[0]) return matching_resource(m);
    char *path = malloc(strlen(file) + 1);
    if (path) strcpy(path, file);
    else model_error(m, "xt28_body_linear: out of memory");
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

/* The outputs of the file whose on_demand flag is `on_demand` (file rows; R_ index output_index[i]). */
static int output_group(OutputGroup *group, const LinearModel *model, const int *output_index, int on_demand,
                        int *pick)
{
    group->rows = malloc(((size_t)model->ny + 1) * sizeof *group->rows);
    if (!group->rows) return -1;
    for (int i = 0; i < model->ny; i++)
        if (model_real_vars[output_index[i]].on_demand == on_demand) {
            group->rows[group->count] = (OutputRow){output_index[i], model->y0[i], model->y_rate[i]};
            pick[group->count++] = i;
        }
    return block_from(&group->C, group->count, pick, model->C, model->nx) ||
           block_from(&group->D, group->count, pick, model->D, model->nu);
}

/* Read the file, map its inputs, group its outputs into the eager and the on-demand ones. */
static fmi2Status load_model(ModelInstance *m, LinearPriv *priv, const char *path)
{
    char err[ERROR_SIZE];
    LinearModel *model = priv->model = linear_model_read(path, err, sizeof err);
    if (!model) return model_error(m, "xt28_body_linear: %s", err);
    if (strcmp(model->model, MODEL_VARIABLES_FROM) != 0)
        return model_error(m, "xt28_body_linear: matrices file '%s' is a linear model of '%s', expected "
                              "one of '%s'; " HOW_TO_MAKE, path, model->model, MODEL_VARIABLES_FROM);
    const size_t nx = (size_t)model->nx, ny = (size_t)model->ny,
                 largest = (nx > ny ? nx : ny) + BLOCK_LANES;
    int *output_index = malloc((ny + 1) * sizeof *output_index), *pick = malloc((ny + 1) * sizeof *pick);
    priv->input_index = malloc(((size_t)model->nu + 1) * sizeof *priv->input_index);
    priv->z = calloc(nx + (size_t)model->nu + 1, sizeof *priv->z);
    priv->dx_next = calloc(nx + 1, sizeof *priv->dx_next);
    priv->sum = calloc(largest, sizeof *priv->sum);
    priv->work = calloc(largest, sizeof *priv->work);
    fmi2Status status = fmi2Error;
    if (!output_index || !pick || !priv->input_index || !priv->z || !priv->dx_next || !priv->sum || !priv->work)
        model_error(m, "xt28_body_linear: out of memory");
    else if (map_names(m, path, "input", model->input_names, model->nu, CAUSALITY_INPUT,
                       priv->input_index) == fmi2OK &&
             map_names(m, path, "output", model->output_names, model->ny, CAUSALITY_OUTPUT,
                       output_index) == fmi2OK) {
        if (output_group(&priv->outputs, model, output_index, 0, pick) == 0 &&
            output_group(&priv->on_demand, model, output_index, 1, pick) == 0)
            status = fmi2OK;
        else
            model_error(m, "xt28_body_linear: out of memory");
    }
    free(output_index);
    free(pick);
    return status;
}

/* Ad, Bd at step h. */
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
    else if (block_from(&priv->Ad, model->nx, NULL, Ad, model->nx) != 0 ||
             block_from(&priv->Bd, model->nx, NULL, Bd, model->nu) != 0)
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
        priv->path = copy_of(path);
    }
    fmi2Status status = check_parameters(m, path, priv->model);
    free(path);
    if (status != fmi2OK) return fmi2Error;
    memset(priv->z, 0, ((size_t)priv->model->nx + (size_t)priv->model->nu) * sizeof *priv->z);
    priv->start_time = m->time;
    write_outputs(m, &priv->outputs, m->time);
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
    memset(priv->dx_next, 0, (size_t)nx * sizeof *priv->dx_next);
    block_add(&priv->Ad, z, priv->dx_next, priv->work);
    block_add(&priv->Bd, z + nx, priv->dx_next, priv->work);
    for (int i = 0; i < nx; i++) {
        if (!isfinite(priv->dx_next[i]))
            return model_error(m, "xt28_body_linear: state %s became NaN/Inf in the step from t = %g s to %g s",
                               model->state_names[i], m->time, m->time + h);
        z[i] = priv->dx_next[i];
    }
    write_outputs(m, &priv->outputs, m->time + h); /* at the step's end */
    return fmi2OK;
}

/* energy and angmom_*: their rows of the file, when read. */
fmi2Status model_on_demand(ModelInstance *m)
{
    const LinearPriv *priv = m->priv;
    if (!priv) return model_error(m, "xt28_body_linear: outputs read before model_setup");
    write_outputs(m, &priv->on_demand, m->time);
    return fmi2OK;
}

void model_cleanup(ModelInstance *m)
{
    free_priv(m->priv);
    m->priv = NULL;
}
