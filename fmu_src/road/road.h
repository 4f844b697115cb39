/* road.h - road height profiles for the left and right wheel tracks (no FMI dependency).
 *
 * A RoadProfile holds the heights of both tracks on a uniform grid x_j = x_start + j*dx,
 * j = 0 .. n-1, built once at set-up; a query is one linear interpolation.  Outside the grid the
 * road is flat: height 0, slope 0.  Units: x, z in m; slope in m/m; frequencies in cycles/m.
 *
 * Three ways to fill a profile:
 *   road_fill_iso8608      ISO 8608 random profile (harmonic superposition, coherent left/right)
 *   road_fill_track_csv    obstacle list "position,side,height,length,shape"
 *   road_fill_profile_csv  measured profile "x,z_left,z_right" or "x,z"
 * Every function that can fail returns 0 on success, or -1 with a message (file, line, column,
 * bad value, what was expected) written into err[0 .. err_len-1].
 *
 * No globals: any number of profiles may live in one process.  Everything is deterministic.
 */
#ifndef ROAD_H
#define ROAD_H

#include <stddef.h>
#include <stdint.h>

enum { ROAD_LEFT = 0, ROAD_RIGHT = 1, ROAD_SIDES = 2 };

typedef struct RoadProfile RoadProfile; /* opaque */

/* ---- grid ------------------------------------------------------------------------------------ */

/* Allocate a flat (all-zero) profile on [x_start, x_start + length] with spacing dx (m).
 * length is rounded to a whole number of dx; the grid has round(length/dx) + 1 points.
 * Returns NULL (and a message) if dx <= 0, length <= 0, or the grid would exceed 1e8 points. */
RoadProfile *road_create(double x_start, double length, double dx, char *err, size_t err_len);
void road_destroy(RoadProfile *p); /* NULL is fine */

size_t road_grid_points(const RoadProfile *p);
double road_grid_x(const RoadProfile *p, size_t j);                    /* m */
const double *road_grid_heights(const RoadProfile *p, int side);       /* n heights, m */

/* ---- queries --------------------------------------------------------------------------------- */

/* Height (m) of the linear interpolant at x (m); 0 outside the grid. */
double road_height(const RoadProfile *p, int side, double x);
/* Slope dz/dx (m/m) of the linear interpolant at x; on a grid point, the slope of the segment to
 * its right (the last point: the segment to its left); 0 outside the grid. */
double road_slope(const RoadProfile *p, int side, double x);

/* ---- ISO 8608 --------------------------------------------------------------------------------- */

typedef struct RoadIsoParams {
    const char *iso_class; /* "A" .. "H" */
    double waviness;       /* w, PSD exponent G_d(n) = G_d(n0) (n/n0)^-w, 1 (ISO: 2) */
    double n_min, n_max;   /* band of spatial frequencies, cycles/m (ISO: 0.011, 2.83) */
    double track_width;    /* B, lateral distance between the left and right tracks, m */
    uint64_t seed;         /* PRNG seed (splitmix64) */
} RoadIsoParams;

/* Raised with every change of RoadIsoParams's fields, their order or their types. */
#define ROAD_ISO_PARAMS_LAYOUT_VERSION 1

/* For a caller that mirrors RoadIsoParams (a ctypes Structure): *size = sizeof(RoadIsoParams);
 * returns ROAD_ISO_PARAMS_LAYOUT_VERSION. A mirror checks both before it passes one. */
int road_iso_params_layout(size_t *size);

/* Geometric-mean G_d(n0) of an ISO 8608 class, m^3: 4^(k+1) * 1e-6 for k = 1 (A) .. 8 (H);
 * returns -1 for anything but the single letters A .. H. */
double road_iso_class_gd_n0(const char *iso_class);

/* Left/right harmonic synthesis on the grid, see road.c for the construction. */
int road_fill_iso8608(RoadProfile *p, const RoadIsoParams *ip, char *err, size_t err_len);

/* Left/right cross-correlation (coherence amplitude) of an isotropic surface with PSD exponent w at
 * spatial frequency n (cycles/m) for track width B (m):
 *   rho(n) = 2 (z/2)^(w/2) K_{w/2}(z) / Gamma(w/2),  z = 2 pi n B;  w = 2: rho = z K1(z). */
double road_iso_coherence(double n, double track_width, double waviness);

/* Modified Bessel function of the second kind. */
double road_bessel_k1(double z);            /* nu = 1, Abramowitz & Stegun 9.8.7 / 9.8.8, z > 0 */
double road_bessel_k(double nu, double z);  /* any real nu, trapezoidal rule on the integral
                                               K_nu(z) = int_0^inf exp(-z cosh t) cosh(nu t) dt */

/* splitmix64 (Steele, Lea & Flood 2014): state += 0x9E3779B97F4A7C15, then a 64-bit mix. */
uint64_t road_splitmix64(uint64_t *state);

/* ---- files ------------------------------------------------------------------------------------ */

/* Multiply both tracks by a half-cosine ramp: 0 before x = start, 1 after start + length (m).
 * A length of 0 leaves the profile as it is. Lets a machine that starts in equilibrium on flat
 * ground roll onto a random profile instead of appearing on it. */
void road_fade_in(RoadProfile *p, double start, double length);
/* The largest magnitudes a CSV file may give, m: a height (|z|, an obstacle's height) above any
 * terrain on Earth, and a position or length (x, an obstacle's position and length) of 1000 km.
 * Larger values are not a road: they would overflow the tire's and body's arithmetic to NaN. */
#define ROAD_MAX_HEIGHT 1e4
#define ROAD_MAX_LENGTH 1e6

int road_fill_track_csv(RoadProfile *p, const char *path, char *err, size_t err_len);
int road_fill_profile_csv(RoadProfile *p, const char *path, char *err, size_t err_len);

#endif
