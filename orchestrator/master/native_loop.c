/* The compiled co-simulation master: one stepping algorithm and the observers around it.
 *
 * The algorithm exchanges signals (Gauss-Seidel: each component reads the outputs its predecessors
 * in the order have just produced; Jacobi: all read the buffer as it was at the start of the step)
 * and calls the FMUs' own fmi2Set* / fmi2DoStep / fmi2Get* through their function pointers. Every
 * signal has a slot in one double buffer: a Real as it is, an Integer, Enumeration or Boolean as its
 * exact value (1.0 / 0.0), a String as its entry number in the run's string table (strings.py).
 * Recording, limits, the NaN probe, progress, call timing and the crash location are observers: each
 * is a table of hooks that the execution and the algorithm call at fixed points of a run. The Python
 * reference master (reference.py, observers.py) is the same algorithm with the same observers, so
 * the two agree bit for bit.
 *
 * Every struct below is mirrored with ctypes in compiled.py. Change one, and bump LAYOUT_VERSION: the
 * Python side checks the version and the size of each struct when it loads this library.
 *
 * Written by hand because no library runs a fixed-step FMI master loop in native code; it is small.
 */
#include <math.h>
#include <stdint.h>
#include <string.h>
#include <time.h>

#include "fmi2Functions.h"

#define EXPORT __attribute__((visibility("default")))

#define LAYOUT_VERSION 5

/* Why a run ended early; the Python IntEnum `Failure` (result.py) is checked against these names. */
typedef enum {
    FAILURE_NONE,
    FAILURE_FMU_ERROR,  /* an FMU call returned fmi2Discard or worse */
    FAILURE_NOT_FINITE, /* a signal became NaN or infinite */
    FAILURE_LIMIT_LEFT, /* a signal left its configured limits */
    FAILURE_CANCELLED,  /* the progress callback asked to stop */
    FAILURE_TERMINATED, /* an FMU ended the simulation: fmi2Discard from fmi2DoStep, fmi2Terminated true */
    FAILURE_STRINGS_FULL, /* a String output's new value found no room in the string table */
    FAILURE_LOOP_UNCONVERGED, /* an algebraic loop did not converge within loop_iterations */
    FAILURE_KINDS
} Failure;

static const char *const FAILURE_NAMES[FAILURE_KINDS] = {"NONE", "FMU_ERROR", "NOT_FINITE", "LIMIT_LEFT",
                                                         "CANCELLED", "TERMINATED", "STRINGS_FULL",
                                                         "LOOP_UNCONVERGED"};

/* ---- what the stepping algorithm works on -------------------------------------------------------- */

/* The inputs an input file drives: before each step from t, buffer[slot[j]] = column j at t, linear
 * between the rows around t (linear[j]) or held from the last row at or before t, the first or last
 * row's value outside the table (fmpy's Input.interpolate, in the arithmetic of InputTable.at in
 * input_file.py). */
typedef struct {
    int n_columns;            /* 0: no input file */
    const int *slot;
    const int *linear;
    long n_rows;
    const double *time;       /* s, strictly increasing */
    const double *values;     /* n_rows x n_columns */
    long next_row;            /* working state: the first row at or after the last t */
} InputTable;

/* The run's String values (StringTable in strings.py): entry k is text + offset[k], NUL-terminated.
 * `used` = [entries, bytes] lives, with the rest, in memory that outlives a crash of this process. */
typedef struct {
    int64_t capacity;         /* entries */
    int64_t text_capacity;    /* bytes */
    int64_t *used;
    int64_t *offset;
    char *text;
} StringTable;

/* One component's values of one non-Real fmi2 type. */
typedef struct {
    int n;
    const fmi2ValueReference *vr;
    const int *slot;          /* buffer slot of each value (an input's: its source's) */
    void *values;             /* scratch: n fmi2Integer, fmi2Boolean or fmi2String */
} TypedPorts;

typedef struct {
    void *component;
    fmi2SetRealTYPE *set_real;
    fmi2GetRealTYPE *get_real;
    fmi2DoStepTYPE *do_step;
    fmi2GetBooleanStatusTYPE *get_boolean_status;
    int n_inputs;
    const fmi2ValueReference *input_vr;
    const int *input_source;  /* buffer index feeding each input */
    const int *input_stale;   /* 1: the source has not stepped yet in this step (extrapolate) */
    const double *input_factor; /* NULL, or each input receives factor * value + offset */
    const double *input_offset;
    double *input_values;     /* scratch, n_inputs */
    int n_outputs;
    const fmi2ValueReference *output_vr;
    int output_offset;        /* Real outputs land in buffer[output_offset .. + n_outputs) */
    int typed;                /* 1: some port below is used (the Real-only path tests this once) */
    fmi2SetIntegerTYPE *set_integer;
    fmi2GetIntegerTYPE *get_integer;
    fmi2SetBooleanTYPE *set_boolean;
    fmi2GetBooleanTYPE *get_boolean;
    fmi2SetStringTYPE *set_string;
    fmi2GetStringTYPE *get_string;
    TypedPorts integer_inputs, boolean_inputs, string_inputs;
    TypedPorts integer_outputs, boolean_outputs, string_outputs;
} LoopComponent;

typedef struct {
    int n_components;
    LoopComponent *components;
    const int *order;
    int jacobi;
    int extrapolation;        /* 0 hold, 1 linear (mid-step value of the extrapolated line) */
    int accumulate_time;      /* 1: t += h each step (as fmpy's SSP master), 0: t = start + k h */
    double start;             /* s */
    double step;              /* s */
    long n_steps;
    int n_buffer;
    double *buffer;           /* current value of every exchanged or recorded output */
    double *at_step_start;    /* buffer at the start of the current step */
    double *at_previous_step; /* buffer at the start of the previous step */
    InputTable *inputs;       /* set by cosim_loop_run */
    StringTable *strings;     /* set by cosim_loop_run */
    int n_loop_members;       /* components of algebraic loops, iterated after each step (0: none) */
    const int *loop_members;  /* their indices, in stepping order */
    int loop_iterations;      /* exchanges at most per communication point */
    double loop_tolerance;    /* relative change at which the loops have converged */
    double *loop_scratch;     /* one component's outputs before an exchange */
} Stepping;

/* How a run ended; the observers that end a run write `failure` and `failed_signal`. */
typedef struct {
    long steps_done;
    int failure;              /* a Failure */
    int failed_component;     /* for FAILURE_FMU_ERROR and FAILURE_TERMINATED */
    int fmi_status;           /* for FAILURE_FMU_ERROR and FAILURE_TERMINATED */
    int failed_signal;        /* buffer index, for FAILURE_NOT_FINITE and FAILURE_LIMIT_LEFT */
    double failure_time;      /* s */
    double loop_seconds;      /* wall time of the whole loop */
} Outcome;

/* ---- the observer interface ---------------------------------------------------------------------- */

/* Hooks an observer leaves NULL cost nothing. The call hooks bracket one component's set-step-get
 * (and its fmi2DoStep inside), in the algorithm's order; step_complete sees every completed step,
 * in table order, and ends the run by setting outcome->failure (an observer after the one that did
 * sees the failure and may still act on it, as the recorder does). */
typedef struct {
    void *state;
    void (*run_begins)(void *state, const Stepping *stepping, double t);
    void (*step_begins)(void *state, long step);
    void (*call_begins)(void *state, int component, double t);
    void (*do_step_begins)(void *state, int component);
    void (*do_step_ends)(void *state, int component);
    void (*call_ends)(void *state, int component);
    void (*step_complete)(void *state, const Stepping *stepping, Outcome *outcome, double t);
    void (*run_ends)(void *state);
} Observer;

#define MAX_OBSERVERS 8

typedef struct {
    int n;
    const Observer *of[MAX_OBSERVERS];
} Subscribers;

/* For each hook, the observers that implement it, so that a hook nobody uses is not even looped over. */
typedef struct {
    Subscribers run_begins, step_begins, call_begins, do_step_begins, do_step_ends, call_ends, step_complete,
        run_ends;
} Hooks;

#define SUBSCRIBE(hooks, observer, hook) \
    if ((observer)->hook) (hooks)->hook.of[(hooks)->hook.n++] = (observer)
#define NOTIFY(hooks, hook, ...) \
    for (int i_ = 0; i_ < (hooks)->hook.n; i_++) (hooks)->hook.of[i_]->hook((hooks)->hook.of[i_]->state, __VA_ARGS__)

static void subscribe(Hooks *hooks, const Observer *observers, int n) {
    memset(hooks, 0, sizeof *hooks);
    for (int k = 0; k < n && k < MAX_OBSERVERS; k++) {
        const Observer *o = &observers[k];
        SUBSCRIBE(hooks, o, run_begins);
        SUBSCRIBE(hooks, o, step_begins);
        SUBSCRIBE(hooks, o, call_begins);
        SUBSCRIBE(hooks, o, do_step_begins);
        SUBSCRIBE(hooks, o, do_step_ends);
        SUBSCRIBE(hooks, o, call_ends);
        SUBSCRIBE(hooks, o, step_complete);
        SUBSCRIBE(hooks, o, run_ends);
    }
}

static double now(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* ---- the stepping algorithm ---------------------------------------------------------------------- */

/* Inputs of one component from `source` (the live buffer for Gauss-Seidel, the step-start snapshot
 * for Jacobi), linearly extrapolated where asked and the source has not stepped yet. */
static void gather_inputs(const Stepping *s, LoopComponent *c, const double *source, int have_history) {
    for (int k = 0; k < c->n_inputs; k++) {
        int slot = c->input_source[k];
        double v = source[slot];
        if (s->extrapolation && have_history && c->input_stale[k]) {
            v = v + 0.5 * (v - s->at_previous_step[slot]);
        }
        c->input_values[k] = v;
    }
    if (c->input_factor) {
        for (int k = 0; k < c->n_inputs; k++) {
            c->input_values[k] = c->input_factor[k] * c->input_values[k] + c->input_offset[k];
        }
    }
}

/* The non-Real inputs from `source`: held (never extrapolated), a String as its table entry's text. */
static void gather_typed_inputs(const Stepping *s, LoopComponent *c, const double *source) {
    fmi2Integer *integers = c->integer_inputs.values;
    fmi2Boolean *booleans = c->boolean_inputs.values;
    fmi2String *strings = c->string_inputs.values;
    for (int k = 0; k < c->integer_inputs.n; k++) integers[k] = (fmi2Integer)source[c->integer_inputs.slot[k]];
    for (int k = 0; k < c->boolean_inputs.n; k++) booleans[k] = source[c->boolean_inputs.slot[k]] != 0.0;
    for (int k = 0; k < c->string_inputs.n; k++) {
        strings[k] = s->strings->text + s->strings->offset[(int64_t)source[c->string_inputs.slot[k]]];
    }
}

/* The entry for a slot that held entry `current` and now reads `value`: `current` when the text is
 * the same, else a copy appended (fmi2GetString's pointer is valid only until the FMU's next call);
 * -1 when the table is full. */
static int64_t intern(StringTable *t, int64_t current, const char *value) {
    if (!value) value = "";
    if (current >= 0 && current < t->used[0] && strcmp(t->text + t->offset[current], value) == 0) return current;
    size_t bytes = strlen(value) + 1;
    if (t->used[0] >= t->capacity || t->used[1] + (int64_t)bytes > t->text_capacity) return -1;
    memcpy(t->text + t->used[1], value, bytes);
    t->offset[t->used[0]] = t->used[1];
    t->used[1] += (int64_t)bytes;
    return t->used[0]++;
}

/* A call's status beyond fmi2Status: a String output's value found no room (FAILURE_STRINGS_FULL). */
#define STATUS_STRINGS_FULL 100

static int set_typed_inputs(const LoopComponent *c) {
    int status = fmi2OK;
    if (c->integer_inputs.n > 0) {
        status = c->set_integer(c->component, c->integer_inputs.vr, (size_t)c->integer_inputs.n, c->integer_inputs.values);
    }
    if (status < fmi2Discard && c->boolean_inputs.n > 0) {
        status = c->set_boolean(c->component, c->boolean_inputs.vr, (size_t)c->boolean_inputs.n, c->boolean_inputs.values);
    }
    if (status < fmi2Discard && c->string_inputs.n > 0) {
        status = c->set_string(c->component, c->string_inputs.vr, (size_t)c->string_inputs.n, c->string_inputs.values);
    }
    return status;
}

/* The non-Real outputs into the buffer; a String's slot: its table entry (`failed_slot` when full). */
static int get_typed_outputs(const Stepping *s, const LoopComponent *c, int *failed_slot) {
    int status = fmi2OK;
    const TypedPorts *p = &c->integer_outputs;
    if (p->n > 0 && (status = c->get_integer(c->component, p->vr, (size_t)p->n, p->values)) < fmi2Discard) {
        for (int k = 0; k < p->n; k++) s->buffer[p->slot[k]] = (double)((fmi2Integer *)p->values)[k];
    }
    p = &c->boolean_outputs;
    if (status < fmi2Discard && p->n > 0 && (status = c->get_boolean(c->component, p->vr, (size_t)p->n, p->values)) < fmi2Discard) {
        for (int k = 0; k < p->n; k++) s->buffer[p->slot[k]] = ((fmi2Boolean *)p->values)[k] ? 1.0 : 0.0;
    }
    p = &c->string_outputs;
    if (status < fmi2Discard && p->n > 0 && (status = c->get_string(c->component, p->vr, (size_t)p->n, p->values)) < fmi2Discard) {
        for (int k = 0; k < p->n; k++) {
            double *slot = &s->buffer[p->slot[k]];
            int64_t entry = intern(s->strings, (int64_t)*slot, ((fmi2String *)p->values)[k]);
            if (entry < 0) {
                *failed_slot = p->slot[k];
                return STATUS_STRINGS_FULL;
            }
            *slot = (double)entry;
        }
    }
    return status;
}

static int call_component(const Stepping *s, const Hooks *hooks, int index, double t, int *failed_slot) {
    LoopComponent *c = &s->components[index];
    int status = fmi2OK;
    NOTIFY(hooks, call_begins, index, t);
    if (c->n_inputs > 0) status = c->set_real(c->component, c->input_vr, (size_t)c->n_inputs, c->input_values);
    if (c->typed && status < fmi2Discard) status = set_typed_inputs(c);
    if (status < fmi2Discard) {
        NOTIFY(hooks, do_step_begins, index);
        status = c->do_step(c->component, t, s->step, fmi2True);
        NOTIFY(hooks, do_step_ends, index);
    }
    if (status < fmi2Discard && c->n_outputs > 0) {
        status = c->get_real(c->component, c->output_vr, (size_t)c->n_outputs, s->buffer + c->output_offset);
    }
    if (c->typed && status < fmi2Discard) status = get_typed_outputs(s, c, failed_slot);
    NOTIFY(hooks, call_ends, index);
    return status;
}

/* After a step: exchange the Real values of the algebraic loops' components (set inputs, get outputs,
 * no step) until no output changes by more than loop_tolerance relative to max(|value|, 1). 0, with the
 * failure in `outcome`, when a call fails or the loops do not converge. */
static int solve_loops(const Stepping *s, const Hooks *hooks, double t, Outcome *outcome) {
    int worst_slot = -1;
    for (int iteration = 0; iteration < s->loop_iterations; iteration++) {
        double worst = 0.0;
        worst_slot = -1;
        for (int m = 0; m < s->n_loop_members; m++) {
            int index = s->loop_members[m];
            LoopComponent *c = &s->components[index];
            double *out = s->buffer + c->output_offset;
            int status = fmi2OK;
            NOTIFY(hooks, call_begins, index, t);
            gather_inputs(s, c, s->buffer, 0);
            if (c->n_inputs > 0) status = c->set_real(c->component, c->input_vr, (size_t)c->n_inputs, c->input_values);
            if (status < fmi2Discard && c->n_outputs > 0) {
                memcpy(s->loop_scratch, out, (size_t)c->n_outputs * sizeof(double));
                status = c->get_real(c->component, c->output_vr, (size_t)c->n_outputs, out);
            }
            NOTIFY(hooks, call_ends, index);
            if (status >= fmi2Discard) {
                outcome->failure = FAILURE_FMU_ERROR;
                outcome->failed_component = index;
                outcome->fmi_status = status;
                return 0;
            }
            for (int j = 0; j < c->n_outputs; j++) {
                double change = fabs(out[j] - s->loop_scratch[j]) / fmax(fabs(out[j]), 1.0);
                if (change > worst) {
                    worst = change;
                    worst_slot = c->output_offset + j;
                }
            }
        }
        if (!(worst > s->loop_tolerance)) return 1; /* a NaN is left to the finiteness check */
    }
    outcome->failure = FAILURE_LOOP_UNCONVERGED;
    outcome->failed_signal = worst_slot;
    return 0;
}

static int close_to(double a, double b) { return fabs(a - b) <= 1e-9 * fmax(fabs(a), fabs(b)); } /* math.isclose */

static void drive_inputs(InputTable *d, double *buffer, double t) {
    const double *time = d->time, *values = d->values;
    long n = d->n_rows, columns = d->n_columns;
    while (d->next_row < n && time[d->next_row] < t) d->next_row++; /* times only grow: a cursor */
    long i0 = d->next_row;
    for (long j = 0; j < columns; j++) {
        double v;
        if (n < 2 || i0 == 0) {
            v = values[j];
        } else if (i0 == n) {
            v = values[(n - 1) * columns + j];
        } else if (!d->linear[j]) {
            long i = i0 - 1;
            while (i + 1 < n && (time[i + 1] < t || close_to(t, time[i + 1]))) i++;
            v = values[i * columns + j];
        } else {
            double w0 = (time[i0] - t) / (time[i0] - time[i0 - 1]);
            double w1 = 1.0 - w0;
            v = w0 * values[(i0 - 1) * columns + j] + w1 * values[i0 * columns + j];
        }
        buffer[d->slot[j]] = v;
    }
}

/* Whether a component that answered fmi2Discard ended the simulation: fmi2GetBooleanStatus(fmi2Terminated)
 * succeeds and says so (FMI 2.0, section 4.2.3). Asked only after a refusal, so it costs a run nothing. */
static int ended_simulation(const LoopComponent *c) {
    fmi2Boolean terminated = fmi2False;
    return c->get_boolean_status && c->get_boolean_status(c->component, fmi2Terminated, &terminated) == fmi2OK &&
           terminated;
}

/* One communication step from t: every component in order. 0, with the FMU failure in `outcome`,
 * when a call returned fmi2Discard or worse (a step not done ends a fixed-step run too); a component
 * that ended the simulation is FAILURE_TERMINATED, the run's normal end. */
static int algorithm_step(const Stepping *s, const Hooks *hooks, long step, double t, Outcome *outcome) {
    size_t bytes = (size_t)s->n_buffer * sizeof(double);
    if (s->inputs->n_columns) drive_inputs(s->inputs, s->buffer, t);
    if (s->jacobi || s->extrapolation) { /* the snapshots only these read */
        memcpy(s->at_previous_step, s->at_step_start, bytes);
        memcpy(s->at_step_start, s->buffer, bytes);
    }
    const double *source = s->jacobi ? s->at_step_start : s->buffer;
    for (int k = 0; k < s->n_components; k++) {
        int index = s->order[k];
        LoopComponent *c = &s->components[index];
        gather_inputs(s, c, source, step > 0);
        if (c->typed) gather_typed_inputs(s, c, source);
        int failed_slot = -1;
        int status = call_component(s, hooks, index, t, &failed_slot);
        if (status == STATUS_STRINGS_FULL) {
            outcome->failure = FAILURE_STRINGS_FULL;
            outcome->failed_signal = failed_slot;
            return 0;
        }
        if (status >= fmi2Discard) {
            int ended = status == fmi2Discard && ended_simulation(c);
            outcome->failure = ended ? FAILURE_TERMINATED : FAILURE_FMU_ERROR;
            outcome->failed_component = index;
            outcome->fmi_status = (int)status;
            return 0;
        }
    }
    return s->n_loop_members == 0 || solve_loops(s, hooks, t, outcome);
}

/* ---- the execution: the clock, the algorithm and the observers ----------------------------------- */

static void execute(const Stepping *s, const Observer *observers, int n_observers, Outcome *outcome) {
    double loop_start = now();
    Hooks hooks;
    subscribe(&hooks, observers, n_observers);
    size_t bytes = (size_t)s->n_buffer * sizeof(double);
    double t = s->start;
    memset(outcome, 0, sizeof *outcome);
    outcome->failed_component = outcome->failed_signal = -1;
    memcpy(s->at_step_start, s->buffer, bytes);
    memcpy(s->at_previous_step, s->buffer, bytes);
    s->inputs->next_row = 0;
    NOTIFY(&hooks, run_begins, s, t);
    for (long step = 0; step < s->n_steps; step++) {
        if (!s->accumulate_time) t = s->start + (double)step * s->step;
        NOTIFY(&hooks, step_begins, step);
        if (!algorithm_step(s, &hooks, step, t, outcome)) {
            outcome->failure_time = t;
            break;
        }
        if (s->accumulate_time) t += s->step;
        else t = s->start + (double)(step + 1) * s->step;
        outcome->steps_done = step + 1;
        NOTIFY(&hooks, step_complete, s, outcome, t);
        if (outcome->failure) {
            outcome->failure_time = t;
            break;
        }
    }
    for (int i = 0; i < hooks.run_ends.n; i++) { /* NOTIFY needs an argument after the state */
        hooks.run_ends.of[i]->run_ends(hooks.run_ends.of[i]->state);
    }
    outcome->loop_seconds = now() - loop_start;
}

/* ---- observers ----------------------------------------------------------------------------------- */

/* Crash location: [component index, time] of the FMU call under way, in memory a parent process
 * reads after this one died inside an FMU. */
typedef struct {
    double *where;
} CrashLocation;

static void crash_location_call_begins(void *state, int component, double t) {
    CrashLocation *c = state;
    c->where[0] = (double)component;
    c->where[1] = t;
}

/* Call timer: time inside each component's set + step + get and inside its fmi2DoStep, measured on
 * every `every`-th step and scaled to all steps: four clock reads per component and step cost about
 * 0.3 us of a 10 us step, and the steps are alike. Not the first step, often slower (cold caches). */
typedef struct {
    int every;
    double *step_seconds;      /* per component, inside fmi2DoStep */
    double *call_seconds;      /* per component, set + step + get */
    double timed_loop_seconds; /* the timed steps' own duration, scaled like the component times */
    int n_components;          /* from here on: working state */
    long steps_begun;
    long timed_steps;
    int timing;                /* the current step is timed */
    double step_started, call_started, do_step_started;
} CallTimer;

static void call_timer_run_begins(void *state, const Stepping *s, double t) {
    (void)t;
    CallTimer *c = state;
    c->n_components = s->n_components;
    for (int k = 0; k < s->n_components; k++) c->step_seconds[k] = c->call_seconds[k] = 0.0;
    c->timed_loop_seconds = 0.0;
    c->steps_begun = c->timed_steps = 0;
}

static void call_timer_step_begins(void *state, long step) {
    CallTimer *c = state;
    c->steps_begun++;
    c->timing = step % c->every == c->every - 1;
    if (c->timing) {
        c->timed_steps++;
        c->step_started = now();
    }
}

static void call_timer_call_begins(void *state, int component, double t) {
    (void)component, (void)t;
    CallTimer *c = state;
    if (c->timing) c->call_started = now();
}

static void call_timer_do_step_begins(void *state, int component) {
    (void)component;
    CallTimer *c = state;
    if (c->timing) c->do_step_started = now();
}

static void call_timer_do_step_ends(void *state, int component) {
    CallTimer *c = state;
    if (c->timing) c->step_seconds[component] += now() - c->do_step_started;
}

static void call_timer_call_ends(void *state, int component) {
    CallTimer *c = state;
    if (c->timing) c->call_seconds[component] += now() - c->call_started;
}

static void call_timer_step_complete(void *state, const Stepping *s, Outcome *outcome, double t) {
    (void)s, (void)outcome, (void)t;
    CallTimer *c = state;
    if (c->timing) c->timed_loop_seconds += now() - c->step_started;
}

/* The sums over the timed steps, scaled to all steps begun (a failed step counts). */
static void call_timer_run_ends(void *state) {
    CallTimer *c = state;
    double factor = c->timed_steps > 0 ? (double)c->steps_begun / (double)c->timed_steps : 0.0;
    c->timed_loop_seconds *= factor;
    for (int k = 0; k < c->n_components; k++) {
        c->step_seconds[k] *= factor;
        c->call_seconds[k] *= factor;
    }
}

/* NaN probe: ends the run when any buffered signal is NaN or infinite. */
static void nan_probe_step_complete(void *state, const Stepping *s, Outcome *outcome, double t) {
    (void)state, (void)t;
    if (outcome->failure) return;
    /* x * 0 is NaN exactly when x is NaN or infinite, and a sum of such terms is NaN exactly when one
     * is: one test per step, no branch per value. Four sums, so that the additions do not wait on
     * each other. */
    double probe[4] = {0.0, 0.0, 0.0, 0.0};
    int k = 0;
    for (; k + 4 <= s->n_buffer; k += 4) {
        for (int lane = 0; lane < 4; lane++) probe[lane] += s->buffer[k + lane] * 0.0;
    }
    for (; k < s->n_buffer; k++) probe[0] += s->buffer[k] * 0.0;
    if (probe[0] + probe[1] + probe[2] + probe[3] == 0.0) return;
    for (int slot = 0; slot < s->n_buffer; slot++) {
        if (isnan(s->buffer[slot]) || isinf(s->buffer[slot])) {
            outcome->failure = FAILURE_NOT_FINITE;
            outcome->failed_signal = slot;
            return;
        }
    }
}

/* Limit checker: ends the run when a limited signal leaves [low, high]. */
typedef struct {
    int n_limits;
    const int *slot;
    const double *low;
    const double *high;
} LimitChecker;

static void limit_checker_step_complete(void *state, const Stepping *s, Outcome *outcome, double t) {
    (void)t;
    LimitChecker *c = state;
    if (outcome->failure) return;
    for (int k = 0; k < c->n_limits; k++) {
        double v = s->buffer[c->slot[k]];
        if (v < c->low[k] || v > c->high[k]) {
            outcome->failure = FAILURE_LIMIT_LEFT;
            outcome->failed_signal = c->slot[k];
            return;
        }
    }
}

/* Progress: calls back every `every` steps; a callback that returns nonzero cancels the run. */
typedef int (*ProgressCallback)(long step, long n_steps);

typedef struct {
    ProgressCallback callback;
    long every;
} Progress;

static void progress_step_complete(void *state, const Stepping *s, Outcome *outcome, double t) {
    (void)t;
    Progress *p = state;
    if (outcome->failure || !p->callback || p->every <= 0 || outcome->steps_done % p->every != 0) return;
    if (p->callback(outcome->steps_done, s->n_steps)) outcome->failure = FAILURE_CANCELLED;
}

/* Recorder: the recorded signals at the start, every `decimation`-th step, and at the step that
 * ended the run early (placed after the observers that end runs, it sees their verdict). */
typedef struct {
    int n_signals;
    const int *slot;
    int decimation;
    double *rows;             /* rows x n_signals, row 0 = initial values */
    double *time;             /* s, time of each row */
    long rows_written;
} Recorder;

static void record_row(Recorder *r, const Stepping *s, double t) {
    double *row = r->rows + r->rows_written * r->n_signals;
    r->time[r->rows_written] = t;
    for (int k = 0; k < r->n_signals; k++) row[k] = s->buffer[r->slot[k]];
    r->rows_written++;
}

static void recorder_run_begins(void *state, const Stepping *s, double t) {
    Recorder *r = state;
    r->rows_written = 0;
    record_row(r, s, t);
}

static void recorder_step_complete(void *state, const Stepping *s, Outcome *outcome, double t) {
    Recorder *r = state;
    if (outcome->steps_done % r->decimation == 0 || outcome->failure) record_row(r, s, t);
}

/* ---- the library's entry points ------------------------------------------------------------------ */

typedef struct {
    Stepping stepping;
    InputTable inputs;
    StringTable strings;
    CrashLocation crash_location;
    CallTimer call_timer;
    LimitChecker limit_checker;
    Progress progress;
    Recorder recorder;
    Outcome outcome;
} LoopRun;

/* One whole run: the stepping algorithm with every observer, in this order (the call timer last, so
 * that the timed span of a step holds the other observers' work too). */
EXPORT int cosim_loop_run(LoopRun *run) {
    const Observer observers[] = {
        {.state = &run->crash_location, .call_begins = crash_location_call_begins},
        {.state = NULL, .step_complete = nan_probe_step_complete},
        {.state = &run->limit_checker, .step_complete = limit_checker_step_complete},
        {.state = &run->progress, .step_complete = progress_step_complete},
        {.state = &run->recorder, .run_begins = recorder_run_begins, .step_complete = recorder_step_complete},
        {.state = &run->call_timer, .run_begins = call_timer_run_begins, .step_begins = call_timer_step_begins,
         .call_begins = call_timer_call_begins, .do_step_begins = call_timer_do_step_begins,
         .do_step_ends = call_timer_do_step_ends, .call_ends = call_timer_call_ends,
         .step_complete = call_timer_step_complete, .run_ends = call_timer_run_ends},
    };
    _Static_assert(sizeof observers / sizeof observers[0] <= MAX_OBSERVERS, "raise MAX_OBSERVERS");
    run->stepping.inputs = &run->inputs;
    run->stepping.strings = &run->strings;
    execute(&run->stepping, observers, (int)(sizeof observers / sizeof observers[0]), &run->outcome);
    return run->outcome.failure;
}

static const struct {
    const char *name;
    size_t size;
} STRUCT_SIZES[] = {
    {"LoopComponent", sizeof(LoopComponent)}, {"Stepping", sizeof(Stepping)},
    {"CrashLocation", sizeof(CrashLocation)}, {"CallTimer", sizeof(CallTimer)},
    {"LimitChecker", sizeof(LimitChecker)},   {"Progress", sizeof(Progress)},
    {"Recorder", sizeof(Recorder)},           {"Outcome", sizeof(Outcome)},
    {"LoopRun", sizeof(LoopRun)},             {"InputTable", sizeof(InputTable)},
    {"StringTable", sizeof(StringTable)},     {"TypedPorts", sizeof(TypedPorts)},
};

/* The handshake with the ctypes mirrors: the layout version, and each struct's size (0: unknown name). */
EXPORT int cosim_layout_version(void) { return LAYOUT_VERSION; }

EXPORT size_t cosim_struct_size(const char *name) {
    for (size_t k = 0; k < sizeof STRUCT_SIZES / sizeof STRUCT_SIZES[0]; k++) {
        if (strcmp(STRUCT_SIZES[k].name, name) == 0) return STRUCT_SIZES[k].size;
    }
    return 0;
}

/* The name of each Failure (NULL past the last), for the Python enum's check. */
EXPORT const char *cosim_failure_name(int failure) {
    return failure >= 0 && failure < FAILURE_KINDS ? FAILURE_NAMES[failure] : NULL;
}
