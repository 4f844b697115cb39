/* The compiled stepping loop of the co-simulation master.
 *
 * One call runs the whole experiment: for every communication step, each component (in Gauss-Seidel
 * order, or all from one snapshot for Jacobi) gets its inputs from the signal buffer, steps, and
 * writes its outputs back into the buffer, through the FMUs' own fmi2SetReal / fmi2DoStep /
 * fmi2GetReal function pointers. Recorded signals go into a preallocated array. The Python reference
 * master (reference.py) performs exactly the same arithmetic, so the two agree bit for bit.
 *
 * Written by hand because no library runs a fixed-step FMI master loop in native code; it is small.
 */
#include <math.h>
#include <string.h>
#include <time.h>

#include "fmi2Functions.h"

#define EXPORT __attribute__((visibility("default")))

typedef int (*ProgressCallback)(long step, long n_steps);

typedef struct {
    void *component;
    fmi2SetRealTYPE *set_real;
    fmi2GetRealTYPE *get_real;
    fmi2DoStepTYPE *do_step;
    int n_inputs;
    const fmi2ValueReference *input_vr;
    const int *input_source;  /* buffer index feeding each input */
    const int *input_stale;   /* 1: the source has not stepped yet in this step (extrapolate) */
    double *input_values;     /* scratch, n_inputs */
    int n_outputs;
    const fmi2ValueReference *output_vr;
    int output_offset;        /* outputs land in buffer[output_offset .. + n_outputs) */
    double step_seconds;      /* time inside fmi2DoStep (estimated from the timed steps) */
    double call_seconds;      /* time inside set + step + get (estimated from the timed steps) */
} LoopComponent;

/* The per-component times are measured on every TIMED_EVERY-th step and scaled to all steps: three
 * clock reads per component and step cost about 0.3 us of a 10 us step, and the steps are alike. */
#define TIMED_EVERY 16

typedef struct {
    int n_components;
    LoopComponent *components;
    const int *order;
    int jacobi;
    int extrapolation;        /* 0 hold, 1 linear (mid-step value of the extrapolated line) */
    int accumulate_time;      /* 1: t += h each step (as fmpy's SSP master), 0: t = start + k h */
    double start;
    double step;
    long n_steps;
    int n_buffer;
    double *buffer;           /* current value of every exchanged or recorded output */
    double *at_step_start;    /* buffer at the start of the current step */
    double *at_previous_step; /* buffer at the start of the previous step */
    int n_record;
    const int *record_index;
    int decimation;
    double *record;           /* rows x n_record, row 0 = initial values */
    double *record_time;      /* time of each recorded row */
    int n_limits;
    const int *limit_index;
    const double *limit_low;
    const double *limit_high;
    ProgressCallback progress;
    long progress_every;
    double *where;            /* [component index, time] of the call under way: read after a crash */
    /* results */
    long steps_done;
    long rows_written;
    int failure;              /* 0 none, 1 FMU error, 2 NaN output, 3 limit left, 4 cancelled */
    int failed_component;
    int failed_signal;        /* buffer index for failures 2 and 3 */
    int fmi_status;
    double failure_time;
    double loop_seconds;
    double timed_loop_seconds; /* the timed steps' own duration, scaled like the component times */
} LoopRun;

enum { FAIL_NONE, FAIL_FMU, FAIL_NAN, FAIL_LIMIT, FAIL_CANCELLED };

static double now(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void record_row(LoopRun *run, double t) {
    double *row = run->record + run->rows_written * run->n_record;
    run->record_time[run->rows_written] = t;
    for (int k = 0; k < run->n_record; k++) row[k] = run->buffer[run->record_index[k]];
    run->rows_written++;
}

/* Inputs of one component from `source` (the live buffer for Gauss-Seidel, the step-start snapshot
 * for Jacobi), linearly extrapolated where asked and the source has not stepped yet. */
static void gather_inputs(const LoopRun *run, LoopComponent *c, const double *source, int have_history) {
    for (int k = 0; k < c->n_inputs; k++) {
        int s = c->input_source[k];
        double v = source[s];
        if (run->extrapolation && have_history && c->input_stale[k]) {
            v = v + 0.5 * (v - run->at_previous_step[s]);
        }
        c->input_values[k] = v;
    }
}

static int step_component(LoopRun *run, LoopComponent *c, double t, int timed) {
    double t0 = timed ? now() : 0.0;
    fmi2Status status = fmi2OK;
    if (c->n_inputs > 0) status = c->set_real(c->component, c->input_vr, (size_t)c->n_inputs, c->input_values);
    if (status < fmi2Discard) {
        double t1 = timed ? now() : 0.0;
        status = c->do_step(c->component, t, run->step, fmi2True);
        if (timed) c->step_seconds += now() - t1;
    }
    if (status < fmi2Discard && c->n_outputs > 0) {
        status = c->get_real(c->component, c->output_vr, (size_t)c->n_outputs, run->buffer + c->output_offset);
    }
    if (timed) c->call_seconds += now() - t0;
    return (int)status;
}

/* The sums over the timed steps, scaled to all `steps` (attempted) steps. */
static void scale_times(LoopRun *run, long steps, long timed_steps) {
    double factor = timed_steps > 0 ? (double)steps / (double)timed_steps : 0.0;
    run->timed_loop_seconds *= factor;
    for (int k = 0; k < run->n_components; k++) {
        run->components[k].step_seconds *= factor;
        run->components[k].call_seconds *= factor;
    }
}

static int check_signals(LoopRun *run) {
    double probe = 0.0; /* x * 0 is NaN exactly when x is NaN or infinite: one test per step, no branch per value */
    for (int k = 0; k < run->n_buffer; k++) probe += run->buffer[k] * 0.0;
    if (probe != 0.0) {
        for (int k = 0; k < run->n_buffer; k++) {
            if (isnan(run->buffer[k]) || isinf(run->buffer[k])) {
                run->failed_signal = k;
                return FAIL_NAN;
            }
        }
    }
    for (int k = 0; k < run->n_limits; k++) {
        double v = run->buffer[run->limit_index[k]];
        if (v < run->limit_low[k] || v > run->limit_high[k]) {
            run->failed_signal = run->limit_index[k];
            return FAIL_LIMIT;
        }
    }
    return FAIL_NONE;
}

EXPORT int cosim_loop_run(LoopRun *run) {
    double loop_start = now();
    size_t bytes = (size_t)run->n_buffer * sizeof(double);
    double t = run->start;
    long timed_steps = 0;
    double timed_from = 0.0;
    run->failure = FAIL_NONE;
    run->timed_loop_seconds = 0.0;
    run->steps_done = 0;
    run->rows_written = 0;
    record_row(run, t);
    memcpy(run->at_step_start, run->buffer, bytes);
    memcpy(run->at_previous_step, run->buffer, bytes);
    for (long step = 0; step < run->n_steps; step++) {
        if (!run->accumulate_time) t = run->start + (double)step * run->step;
        if (run->jacobi || run->extrapolation) { /* the snapshots only these read */
            memcpy(run->at_previous_step, run->at_step_start, bytes);
            memcpy(run->at_step_start, run->buffer, bytes);
        }
        const double *source = run->jacobi ? run->at_step_start : run->buffer;
        int timed = step % TIMED_EVERY == TIMED_EVERY - 1;  /* not the first step, often slower (cold caches) */
        timed_steps += timed;
        if (timed) timed_from = now();
        for (int k = 0; k < run->n_components; k++) {
            LoopComponent *c = &run->components[run->order[k]];
            run->where[0] = (double)run->order[k];
            run->where[1] = t;
            gather_inputs(run, c, source, step > 0);
            int status = step_component(run, c, t, timed);
            if (status >= fmi2Discard) { /* a step not done (discard) ends a fixed-step run too */
                run->failure = FAIL_FMU;
                run->failed_component = run->order[k];
                run->fmi_status = status;
                run->failure_time = t;
                scale_times(run, step + 1, timed_steps);
                run->loop_seconds = now() - loop_start;
                return run->failure;
            }
        }
        if (run->accumulate_time) t += run->step;
        else t = run->start + (double)(step + 1) * run->step;
        run->steps_done = step + 1;
        int failure = check_signals(run);
        if ((step + 1) % run->decimation == 0 || failure) record_row(run, t);
        if (timed) run->timed_loop_seconds += now() - timed_from;
        if (failure) {
            run->failure = failure;
            run->failure_time = t;
            break;
        }
        if (run->progress && run->progress_every > 0 && (step + 1) % run->progress_every == 0) {
            if (run->progress(step + 1, run->n_steps)) {
                run->failure = FAIL_CANCELLED;
                run->failure_time = t;
                break;
            }
        }
    }
    scale_times(run, run->steps_done, timed_steps);
    run->loop_seconds = now() - loop_start;
    return run->failure;
}
