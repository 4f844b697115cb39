/* envelope.c - the disc envelope of a road profile (see envelope.h).  C99, no globals. */
#include "envelope.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

struct RoadEnvelope {
    const RoadProfile *profile;
    double radius;                /* m */
    double x0, dx;                /* grid of the profile, m */
    size_t n;                     /* grid points */
    size_t *contact[ROAD_SIDES];  /* per grid point: the vertex or segment (its left vertex) the
                                     disc centred above it touches */
    double fine_dx;               /* spacing of the integral's nodes (dx / a whole number), m */
    size_t fine_n;                /* its nodes, from x0 to the grid's last point */
    double *fine_z[ROAD_SIDES];   /* Z at each node, m */
    double *integral[ROAD_SIDES]; /* the integral of Z from x0 to each node, m^2 */
    double *block_top[ROAD_SIDES]; /* per BLOCK vertices from BLOCK b on: the highest of them and of
                                      the next block's first vertex, m (prunes the set-up's search) */
    size_t *level_end[ROAD_SIDES]; /* per grid cell: the last cell of the level run it starts (Z is
                                      the cell's height throughout), NOT_LEVEL if it is not level */
};

#define NOT_LEVEL ((size_t)-1)

/* One candidate contact's height of the disc's lowest point and its slope dZ/dx. */
typedef struct {
    double z, slope;
    size_t index;  /* vertex, or the left vertex of a segment */
} Contact;

static void consider(Contact *best, double z, double slope, size_t index)
{
    if (z > best->z) {
        best->z = z;
        best->slope = slope;
        best->index = index;
    }
}

/* The disc centred above X resting on the point (xi, zi), if it reaches it. */
static void touch_vertex(Contact *best, double xi, double zi, double X, double r, size_t index)
{
    double u = xi - X;
    if (fabs(u) > r || zi <= best->z) return;
    double rise = sqrt(r * r - u * u);
    consider(best, zi - r + rise, rise > 0.0 ? u / rise : (u > 0.0 ? HUGE_VAL : -HUGE_VAL), index);
}

/* The disc centred above X tangent to the segment (xi, zi)-(xi + dx, zj), if the tangent point
 * lies on it (at X + r s / q, q = sqrt(1 + s^2)): centre height zi + s (X - xi) + r q. */
static void touch_segment(Contact *best, double xi, double zi, double zj, double dx, double X, double r,
                          size_t index)
{
    if ((zi > zj ? zi : zj) <= best->z) return; /* the disc's lowest point is below its contact */
    if (zi == zj) {                              /* level: the disc sits on it above X */
        if (X >= xi && X <= xi + dx) consider(best, zi, 0.0, index);
        return;
    }
    double s = (zj - zi) / dx, q = sqrt(1.0 + s * s);
    double tangent = X + r * s / q;
    if (tangent < xi || tangent > xi + dx) return;
    consider(best, zi + s * (X - xi) + r * (q - 1.0), s, index);
}

/* Beyond the grid the road is flat at height 0. */
static void touch_outside(Contact *best, const RoadEnvelope *e, double X)
{
    double x_last = e->x0 + (double)(e->n - 1) * e->dx;
    if (X <= e->x0 || X >= x_last) {
        consider(best, 0.0, 0.0, X <= e->x0 ? 0 : e->n - 1);
        return;
    }
    touch_vertex(best, e->x0, 0.0, X, e->radius, 0);
    touch_vertex(best, x_last, 0.0, X, e->radius, e->n - 1);
}

/* The best contact among the vertices first..last and the segments between them (the segments
 * first: on level ground the segment under X wins, and every vertex is then passed over unopened). */
static Contact touch_range(const RoadEnvelope *e, const double *z, double X, size_t first, size_t last,
                           Contact best)
{
    if (last > e->n - 1) last = e->n - 1;
    for (size_t i = first; i < last; i++)
        touch_segment(&best, e->x0 + (double)i * e->dx, z[i], z[i + 1], e->dx, X, e->radius, i);
    for (size_t i = first; i <= last; i++) touch_vertex(&best, e->x0 + (double)i * e->dx, z[i], X, e->radius, i);
    return best;
}

#define BLOCK 32

/* Every vertex and segment within the disc's reach of X (set-up, and queries off the grid).  The
 * segment under X first: a block of vertices none of which is above the best contact so far cannot
 * hold a better one (a contact is never above its vertices), so it is passed over whole. */
static Contact touch_all(const RoadEnvelope *e, int side, const double *z, double X)
{
    Contact best = {-HUGE_VAL, 0.0, 0};
    double lo = floor((X - e->radius - e->x0) / e->dx), hi = ceil((X + e->radius - e->x0) / e->dx);
    touch_outside(&best, e, X);
    if (hi < 0.0 || lo > (double)(e->n - 1)) return best;
    size_t first = lo < 0.0 ? 0 : (size_t)lo, last = hi > (double)(e->n - 1) ? e->n - 1 : (size_t)hi;
    double under = floor((X - e->x0) / e->dx);
    if (under >= (double)first && under < (double)last) {
        size_t j = (size_t)under;
        best = touch_range(e, z, X, j, j + 1, best);
    }
    for (size_t start = first; start <= last; start = (start / BLOCK + 1) * BLOCK) {
        size_t stop = (start / BLOCK + 1) * BLOCK; /* the block's vertices start..stop-1, segments to stop */
        if (e->block_top[side][start / BLOCK] <= best.z) continue;
        best = touch_range(e, z, X, start, stop < last ? stop : last, best);
    }
    return best;
}

static int build_block_tops(RoadEnvelope *e)
{
    size_t blocks = (e->n + BLOCK - 1) / BLOCK;
    for (int side = 0; side < ROAD_SIDES; side++) {
        const double *z = road_grid_heights(e->profile, side);
        double *top = malloc(blocks * sizeof *top);
        e->block_top[side] = top;
        if (!top) return 0;
        for (size_t b = 0; b < blocks; b++) {
            top[b] = -HUGE_VAL;
            for (size_t i = b * BLOCK; i <= (b + 1) * BLOCK && i < e->n; i++)
                if (z[i] > top[b]) top[b] = z[i];
        }
    }
    return 1;
}

static int level(const double *z, size_t first, size_t last, size_t n);

/* Is Z constant over grid cell j, at the height of its vertices (every candidate contact of its two
 * ends, the segment under the cell among them, at one height)? */
static int level_cell(const RoadEnvelope *e, int side, size_t j)
{
    size_t a = e->contact[side][j], b = e->contact[side][j + 1];
    size_t first = a < b ? a : b, last = (a > b ? a : b) + 1;
    return first <= j && last >= j + 1 && level(road_grid_heights(e->profile, side), first, last, e->n);
}

static int build_level_runs(RoadEnvelope *e)
{
    for (int side = 0; side < ROAD_SIDES; side++) {
        size_t *end = malloc((e->n > 1 ? e->n - 1 : 1) * sizeof *end);
        e->level_end[side] = end;
        if (!end) return 0;
        for (size_t j = e->n - 1; j-- > 0;) /* neighbouring level cells share a vertex, so one height */
            end[j] = !level_cell(e, side, j) ? NOT_LEVEL : (j + 2 < e->n && end[j + 1] != NOT_LEVEL ? end[j + 1] : j);
    }
    return 1;
}

/* The integral of Z on nodes FINE_SPACING or closer (aligned with the grid), Simpson's rule on each
 * interval: accurate to about FINE_SPACING^2 times a kink's change of slope, whatever the grid. */
#define FINE_SPACING 0.002 /* m */
static int build_integral(RoadEnvelope *e)
{
    double per_cell = ceil(e->dx / FINE_SPACING - 1e-9);
    e->fine_dx = e->dx / per_cell;
    e->fine_n = (e->n - 1) * (size_t)per_cell + 1;
    for (int side = 0; side < ROAD_SIDES; side++) {
        double *z = malloc(e->fine_n * sizeof *z), *integral = malloc(e->fine_n * sizeof *integral), slope;
        e->fine_z[side] = z;
        e->integral[side] = integral;
        if (!z || !integral) return 0;
        road_envelope_at(e, side, e->x0, &z[0], &slope);
        integral[0] = 0.0;
        for (size_t i = 1; i < e->fine_n; i++) {
            double x = e->x0 + (double)i * e->fine_dx, mid;
            road_envelope_at(e, side, x - 0.5 * e->fine_dx, &mid, &slope);
            road_envelope_at(e, side, x, &z[i], &slope);
            integral[i] = integral[i - 1] + e->fine_dx / 6.0 * (z[i - 1] + 4.0 * mid + z[i]);
        }
    }
    return 1;
}

RoadEnvelope *road_envelope_create(const RoadProfile *profile, double radius, char *err, size_t err_len)
{
    if (!(radius > 0.0) || !isfinite(radius)) {
        if (err && err_len) snprintf(err, err_len, "road: envelope_radius = %g, expected > 0 (m)", radius);
        return NULL;
    }
    RoadEnvelope *e = calloc(1, sizeof *e);
    if (!e) goto no_memory;
    e->profile = profile;
    e->radius = radius;
    e->n = road_grid_points(profile);
    e->x0 = road_grid_x(profile, 0);
    e->dx = road_grid_x(profile, 1) - e->x0;
    if (!build_block_tops(e)) goto no_memory;
    for (int side = 0; side < ROAD_SIDES; side++) {
        const double *z = road_grid_heights(profile, side);
        e->contact[side] = malloc(e->n * sizeof(size_t));
        if (!e->contact[side]) goto no_memory;
        for (size_t j = 0; j < e->n; j++)
            e->contact[side][j] = touch_all(e, side, z, e->x0 + (double)j * e->dx).index;
    }
    if (!build_level_runs(e) || !build_integral(e)) goto no_memory;
    return e;
no_memory:
    road_envelope_destroy(e);
    if (err && err_len) snprintf(err, err_len, "road: out of memory for the envelope");
    return NULL;
}

void road_envelope_destroy(RoadEnvelope *e)
{
    if (!e) return;
    for (int side = 0; side < ROAD_SIDES; side++) {
        free(e->contact[side]);
        free(e->fine_z[side]);
        free(e->integral[side]);
        free(e->level_end[side]);
        free(e->block_top[side]);
    }
    free(e);
}

double road_envelope_radius(const RoadEnvelope *e) { return e->radius; }

/* Are the heights of the vertices first..last (within the grid) all equal?  (Level road: the common
 * case, where a disc above a level segment among them rests on it.) */
static int level(const double *z, size_t first, size_t last, size_t n)
{
    if (last > n - 1) last = n - 1;
    for (size_t i = first + 1; i <= last; i++)
        if (z[i] != z[first]) return 0;
    return 1;
}

void road_envelope_at(const RoadEnvelope *e, int side, double X, double *z, double *dzdx)
{
    const double *heights = road_grid_heights(e->profile, side);
    double s = (X - e->x0) / e->dx;
    Contact best;
    if (!(s >= 0.0 && s < (double)(e->n - 1))) {
        best = touch_all(e, side, heights, X);
    } else {
        size_t j = (size_t)s, a = e->contact[side][j], b = e->contact[side][j + 1];
        size_t first = a < b ? a : b, last = (a > b ? a : b) + 1;
        Contact none = {-HUGE_VAL, 0.0, 0};
        if (e->level_end[side][j] != NOT_LEVEL) { /* the disc rests on the level cell under it */
            *z = heights[j];
            *dzdx = 0.0;
            return;
        }
        touch_outside(&none, e, X);
        best = touch_range(e, heights, X, first, last, none);
    }
    *z = best.z;
    *dzdx = best.slope;
}

double road_envelope_integral(const RoadEnvelope *e, int side, double X, double z_at_x)
{
    double s = (X - e->x0) / e->fine_dx, mid, slope;
    if (!(s > 0.0)) return 0.0; /* Z = 0 before the grid */
    if (s >= (double)(e->fine_n - 1)) return e->integral[side][e->fine_n - 1];
    size_t i = (size_t)s;
    double xi = e->x0 + (double)i * e->fine_dx;
    road_envelope_at(e, side, 0.5 * (xi + X), &mid, &slope);
    return e->integral[side][i] + (X - xi) / 6.0 * (e->fine_z[side][i] + 4.0 * mid + z_at_x);
}

double road_envelope_integral_spacing(const RoadEnvelope *e) { return e->fine_dx; }

int road_envelope_level(const RoadEnvelope *e, int side, double x_lo, double x_hi, double *z)
{
    double x_last = e->x0 + (double)(e->n - 1) * e->dx;
    if (x_lo >= x_last || x_hi <= e->x0) { /* beyond the grid: flat at 0 */
        *z = 0.0;
        return 1;
    }
    double lo = (x_lo - e->x0) / e->dx, hi = (x_hi - e->x0) / e->dx;
    if (!(lo >= 0.0) || !(hi < (double)(e->n - 1))) return 0;
    size_t first = (size_t)lo, end = e->level_end[side][first];
    if (end == NOT_LEVEL || end < (size_t)hi) return 0;
    *z = road_grid_heights(e->profile, side)[first];
    return 1;
}
