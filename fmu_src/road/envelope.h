/* envelope.h - a road profile as a rigid disc rolling on it sees it (no FMI dependency).
 *
 * The envelope Z(x) of one track for a disc of radius r is the height of the disc's lowest point
 * when the disc rests on the track with its centre above x: the cam height of an enveloping tire
 * model whose cam is a circle (Schmeitz 2004, tandem cam model).  The track is the piecewise-linear
 * profile of a RoadProfile (flat at height 0 outside its grid); the disc touches it at a vertex or
 * tangent to a segment, and Z is exact for that profile (no sampling of the disc).
 *
 * Set-up finds, for every grid point, where the disc touches the track (the contact point moves
 * forward monotonically as the disc does), so a query at any x only compares the few vertices and
 * segments between the contacts of the two neighbouring grid points: a kink of Z (a disc meeting
 * the corner of a step) is reproduced exactly, wherever it falls between grid points.
 * Units: m, slopes m/m.
 */
#ifndef ROAD_ENVELOPE_H
#define ROAD_ENVELOPE_H

#include <stddef.h>

#include "road.h"

typedef struct RoadEnvelope RoadEnvelope; /* opaque */

/* The envelope of both tracks of `profile` for a disc of radius r (m, > 0).  The profile must
 * outlive the envelope.  NULL (with a message) on a bad radius or no memory. */
RoadEnvelope *road_envelope_create(const RoadProfile *profile, double radius, char *err, size_t err_len);
void road_envelope_destroy(RoadEnvelope *e); /* NULL is fine */
double road_envelope_radius(const RoadEnvelope *e); /* m */

/* Height of the disc's lowest point (m) with its centre above x, and its derivative dZ/dx (m/m). */
void road_envelope_at(const RoadEnvelope *e, int side, double x, double *z, double *dzdx);

/* The integral of Z from the grid's first point to X (m^2), given Z at X (z_at_x, from
 * road_envelope_at): a table at road_envelope_integral_spacing() or closer, and Simpson's rule from
 * the node below X.  Continuous in X; its difference over an interval is the interval's area under Z,
 * exact but for about spacing^2 times a kink's change of slope. */
double road_envelope_integral(const RoadEnvelope *e, int side, double x, double z_at_x);
double road_envelope_integral_spacing(const RoadEnvelope *e); /* m */

/* Is Z constant over [x_lo, x_hi] (a level stretch, or beyond the grid)?  1 and its height in *z,
 * else 0 (it may still be constant). */
int road_envelope_level(const RoadEnvelope *e, int side, double x_lo, double x_hi, double *z);

#endif
