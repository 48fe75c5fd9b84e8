/* Private: the target's layout and the distance + normal kernels the
 * stepper calls in its hot loop (the public queries wrap them, so both give
 * the same bits). Rules and tie-breaks: include/granjet/target.h.
 *
 * Use: take a gj_target_geom once per step with gj_target_geom_of() (the
 * parameters cannot change during a step), then call gj_target_geom_distance()
 * per grain, or hoist the shape test out of the loop and call
 * gj_target_box_distance() / gj_target_disc_distance() on coordinates
 * relative to the centre. The kernels do not check their input: finite
 * coordinates in, finite results out, except within a factor of ~2 of
 * DBL_MAX (the public functions report that as GJ_ERR_NUMERIC). Each costs a
 * few comparisons, and a sqrt and one division only outside a corner (box)
 * or always (disc); hypot only near the ends of the double range. */
#ifndef GJ_LIB_TARGET_INTERNAL_H
#define GJ_LIB_TARGET_INTERNAL_H

#include <math.h>

#include "granjet/target.h"
#include "base/object.h"

struct gj_target {
    gj_object base;
    double shape; /* a gj_target_shape index (by-name choice parameter) */
    double cx, cy, width, height, radius;
};

/* What the kernels need, derived from the parameters. */
typedef struct {
    int disc;       /* 0: box with half-sides hx, hy; 1: disc of radius */
    double cx, cy;  /* centre */
    double hx, hy;  /* box half-sides (square: both width / 2) */
    double radius;  /* disc radius */
} gj_target_geom;

static inline void gj_target_geom_of(const gj_target *t, gj_target_geom *g)
{
    int shape = (int)t->shape;
    g->disc = shape == GJ_TARGET_DISC;
    g->cx = t->cx;
    g->cy = t->cy;
    g->hx = 0.5 * t->width;
    g->hy = shape == GJ_TARGET_RECTANGLE ? 0.5 * t->height : g->hx;
    g->radius = t->radius;
}

/* sqrt(a^2 + b^2) for a, b >= 0, without overflow or underflow (hypot only
 * when the squares would leave the normal range). */
static inline double gj_target_norm(double a, double b)
{
    double big = a > b ? a : b;
    if (big > 0x1p500 || (big < 0x1p-500 && big > 0.0)) return hypot(a, b);
    return sqrt(a * a + b * b);
}

/* Box of half-sides hx, hy centred at the origin; (u, v) relative to it. */
static inline double gj_target_box_distance(double hx, double hy, double u, double v,
                                            double *nx, double *ny)
{
    const double su = u < 0.0 ? -1.0 : 1.0, sv = v < 0.0 ? -1.0 : 1.0;
    const double qx = fabs(u) - hx, qy = fabs(v) - hy;
    if (qx > 0.0 && qy > 0.0) { /* outside a corner */
        const double d = gj_target_norm(qx, qy), inv = 1.0 / d;
        *nx = su * (qx * inv);
        *ny = sv * (qy * inv);
        return d;
    }
    /* Beside a face, inside, or on the surface: the nearest face. */
    const int xface = qx >= qy;
    *nx = xface ? su : 0.0;
    *ny = xface ? 0.0 : sv;
    return xface ? qx : qy;
}

/* Disc of radius R centred at the origin; (u, v) relative to it. */
static inline double gj_target_disc_distance(double R, double u, double v, double *nx, double *ny)
{
    const double rho = gj_target_norm(fabs(u), fabs(v));
    if (rho > 0.0) {
        const double inv = 1.0 / rho;
        *nx = u * inv;
        *ny = v * inv;
    } else {
        *nx = 1.0;
        *ny = 0.0;
    }
    return rho - R;
}

/* Signed distance of (x, y) and the outward normal; nx, ny required. */
static inline double gj_target_geom_distance(const gj_target_geom *g, double x, double y,
                                             double *nx, double *ny)
{
    const double u = x - g->cx, v = y - g->cy;
    return g->disc ? gj_target_disc_distance(g->radius, u, v, nx, ny)
                   : gj_target_box_distance(g->hx, g->hy, u, v, nx, ny);
}

/* The names of the GJ_TARGET_* shapes, in their order, NULL-terminated:
 * the target's "shape" choices, and the experiment's "target". */
extern const char *const gj_target_shape_names[];

#endif
