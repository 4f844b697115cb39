/* The linear model file (`cosim linearize` writes it): read and checked for its own consistency.
 * FMI-free; the FMU's checks against its interface are in model.c.  Format: docs/body-linear.md.
 *
 *     d(dx)/dt = A dx + B du,   y = y0 + y_rate t + C dx + D du,
 *     dx = x - x0 - x_rate t,   du = u - u0.
 */
#ifndef LINEAR_MODEL_H
#define LINEAR_MODEL_H

#include <stddef.h>

#define LINEAR_MODEL_MAGIC "cosim-linear-model"
#define LINEAR_MODEL_VERSION 1

typedef struct {
    char *model;               /* model identifier of the non-linear FMU it linearizes */
    int nx, nu, ny, np;        /* states, inputs, outputs, parameters */
    char **state_names, **input_names, **output_names, **parameter_names;
    double *parameter_values;  /* np: the values at linearization (Booleans 0/1) */
    double *x0, *u0, *y0, *y_rate, *x_rate;
    double *A, *B, *C, *D;     /* row-major: nx x nx, nx x nu, ny x nx, ny x nu */
} LinearModel;

/* The model in the file at `path`, or NULL with a message naming the file, the line and what was
 * expected in err. */
LinearModel *linear_model_read(const char *path, char *err, size_t err_len);

void linear_model_free(LinearModel *model);

#endif
