/* The target: square, rectangle or disc; signed distance, normal, bounds.
 * Kernels: target_internal.h; rules: include/granjet/target.h. Plain libm
 * only (no GSL). */
#include "engine/target_internal.h"
#include "engine/ckpt_sections.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>

const char *const gj_target_shape_names[] = {"square", "rectangle", "disc", NULL};

static const gj_param_desc target_params[] = {
    {"shape", "target shape: square (side width), rectangle (width x height) or disc (radius)",
     GJ_PARAM_CHOICE, 0.0, 2.0, 0, 0, GJ_TARGET_SQUARE, offsetof(gj_target, shape), gj_target_shape_names},
    {"cx", "x of the target's centre (mean radii)",
     GJ_PARAM_REAL, -INFINITY, INFINITY, 1, 1, 0.0, offsetof(gj_target, cx), NULL},
    {"cy", "y of the target's centre (mean radii)",
     GJ_PARAM_REAL, -INFINITY, INFINITY, 1, 1, 0.0, offsetof(gj_target, cy), NULL},
    {"width", "side of the square, or x extent of the rectangle (mean radii)",
     GJ_PARAM_REAL, 0.0, INFINITY, 1, 1, 100.0, offsetof(gj_target, width), NULL},
    {"height", "y extent of the rectangle (mean radii); unused by square and disc",
     GJ_PARAM_REAL, 0.0, INFINITY, 1, 1, 100.0, offsetof(gj_target, height), NULL},
    {"radius", "radius of the disc (mean radii); unused by square and rectangle",
     GJ_PARAM_REAL, 0.0, INFINITY, 1, 1, 50.0, offsetof(gj_target, radius), NULL},
};
static const gj_param_table target_table = {target_params,
                                            sizeof target_params / sizeof target_params[0]};

GJ_API gj_status gj_target_create(gj_target **out)
{
    if (out == NULL) return GJ_ERR_NULL;
    *out = NULL;
    gj_target *t = malloc(sizeof *t);
    if (t == NULL) return GJ_ERR_NOMEM;
    gj_object_init(&t->base, &target_table);
    *out = t;
    return GJ_OK;
}

GJ_API void gj_target_destroy(gj_target *t)
{
    free(t);
}

GJ_DEFINE_OBJECT_API(gj_target, gj_target)

static gj_status check_point(const gj_target *t, const char *xname, const char *yname, size_t i,
                             int indexed, double x, double y)
{
    const double v[2] = {x, y};
    const char *names[2] = {xname, yname};
    for (int k = 0; k < 2; k++) {
        if (isfinite(v[k])) continue;
        if (indexed)
            return gj_fail(&t->base, GJ_ERR_INVALID, "%s[%zu] must be finite, got %s", names[k], i,
                           GJ_NUM(v[k]));
        return gj_fail(&t->base, GJ_ERR_INVALID, "%s must be finite, got %s", names[k],
                       GJ_NUM(v[k]));
    }
    return GJ_OK;
}

static gj_status overflowed(const gj_target *t, double x, double y)
{
    return gj_fail(&t->base, GJ_ERR_NUMERIC,
                   "the distance from (%s, %s) to the target overflows a double", GJ_NUM(x),
                   GJ_NUM(y));
}

GJ_API gj_status gj_target_distance(const gj_target *t, double x, double y, double *distance,
                                    double *nx, double *ny)
{
    GJ_OUT_NAN(distance);
    GJ_OUT_NAN(nx);
    GJ_OUT_NAN(ny);
    GJ_CHECK_HANDLE(t);
    GJ_CHECK_PTR(&t->base, distance);
    gj_status st = check_point(t, "x", "y", 0, 0, x, y);
    if (st != GJ_OK) return st;
    gj_target_geom g;
    gj_target_geom_of(t, &g);
    double n_x, n_y, d = gj_target_geom_distance(&g, x, y, &n_x, &n_y);
    if (!isfinite(d)) return overflowed(t, x, y);
    *distance = d;
    if (nx != NULL) *nx = n_x;
    if (ny != NULL) *ny = n_y;
    return GJ_OK;
}

GJ_API gj_status gj_target_distance_array(const gj_target *t, size_t n, const double *x,
                                          const double *y, double *distance, double *nx,
                                          double *ny)
{
    GJ_CHECK_HANDLE(t);
    GJ_CHECK_COUNT(&t->base, n, sizeof(double));
    GJ_CHECK_PTR(&t->base, x);
    GJ_CHECK_PTR(&t->base, y);
    GJ_CHECK_PTR(&t->base, distance);
    if (n > SIZE_MAX / sizeof(double))
        return gj_fail(&t->base, GJ_ERR_SIZE, "n = %zu doubles overflow size_t", n);
    gj_target_geom g;
    gj_target_geom_of(t, &g);
    /* Check every point (and that no distance overflows) before writing.
     * With every coordinate and size below BIG in magnitude no distance
     * can exceed 5 BIG, so only points or targets beyond it need the
     * kernel run twice. */
    const double BIG = 1e300;
    const int small_target = fabs(g.cx) < BIG && fabs(g.cy) < BIG && g.hx < BIG && g.hy < BIG &&
                             g.radius < BIG;
    for (size_t i = 0; i < n; i++) {
        gj_status st = check_point(t, "x", "y", i, 1, x[i], y[i]);
        if (st != GJ_OK) return st;
        if (small_target && fabs(x[i]) < BIG && fabs(y[i]) < BIG) continue;
        double n_x, n_y;
        if (!isfinite(gj_target_geom_distance(&g, x[i], y[i], &n_x, &n_y)))
            return gj_fail(&t->base, GJ_ERR_NUMERIC,
                           "the distance from point %zu (%s, %s) to the target overflows a double",
                           i, GJ_NUM(x[i]), GJ_NUM(y[i]));
    }
    for (size_t i = 0; i < n; i++) {
        double n_x, n_y;
        distance[i] = gj_target_geom_distance(&g, x[i], y[i], &n_x, &n_y);
        if (nx != NULL) nx[i] = n_x;
        if (ny != NULL) ny[i] = n_y;
    }
    return GJ_OK;
}

GJ_API gj_status gj_target_bounds(const gj_target *t, double *xmin, double *ymin, double *xmax,
                                  double *ymax)
{
    GJ_OUT_NAN(xmin);
    GJ_OUT_NAN(ymin);
    GJ_OUT_NAN(xmax);
    GJ_OUT_NAN(ymax);
    GJ_CHECK_HANDLE(t);
    GJ_CHECK_PTR(&t->base, xmin);
    GJ_CHECK_PTR(&t->base, ymin);
    GJ_CHECK_PTR(&t->base, xmax);
    GJ_CHECK_PTR(&t->base, ymax);
    gj_target_geom g;
    gj_target_geom_of(t, &g);
    double hx = g.disc ? g.radius : g.hx, hy = g.disc ? g.radius : g.hy;
    double b[4] = {g.cx - hx, g.cy - hy, g.cx + hx, g.cy + hy};
    for (int k = 0; k < 4; k++)
        if (!isfinite(b[k]))
            return gj_fail(&t->base, GJ_ERR_NUMERIC,
                           "the bounding box of a target centred at (%s, %s) with half-extents "
                           "%s x %s overflows a double",
                           GJ_NUM(g.cx), GJ_NUM(g.cy), GJ_NUM(hx), GJ_NUM(hy));
    *xmin = b[0];
    *ymin = b[1];
    *xmax = b[2];
    *ymax = b[3];
    return GJ_OK;
}

/* ---- Checkpoint (base/ckpt_format.h): the parameters are the whole state. ---------- */

void gj_target_ckpt_save(const gj_target *t, gj_ckw *w)
{
    gj_ckw_params(w, &t->base);
}

gj_status gj_target_ckpt_load(gj_ckr *r, gj_target **out)
{
    *out = NULL;
    gj_target *t;
    if (gj_target_create(&t) != GJ_OK) return gj_ckr_nomem(r, "a target handle");
    gj_status st = gj_ckr_params(r, &t->base);
    if (st == GJ_OK) st = gj_ckr_end(r);
    if (st != GJ_OK) {
        gj_target_destroy(t);
        return st;
    }
    *out = t;
    return GJ_OK;
}

void gj_target_ckpt_swap(gj_target *live, gj_target *staged)
{
    gj_target t = *live;
    *live = *staged;
    *staged = t;
}
