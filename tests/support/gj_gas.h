/* The tests' and benchmarks' gas of discs: grains on a square or
 * triangular lattice (the spacing from a packing fraction, or given),
 * jittered or not, radii uniform on a range, velocities uniform, Gaussian
 * or of one speed in a random direction, spins, the total momentum removed
 * (per grain or per mass), and the periodic box the lattice fills.
 *
 * Everything is drawn from one seeded stream (gj_rng.h) in this order, so
 * that a seed gives the same gas everywhere:
 *   1. the radii, grain by grain, one draw each (none when r_max <= r_min);
 *   2. grain by grain: the x then the y jitter (when jitter > 0), then vx
 *      and vy (uniform: one draw each; Gaussian: two each, see normal();
 *      fixed speed: one draw, the direction), then the spin (when spin > 0).
 *
 * Grain k sits on row k / cols, column k % cols. The spacing a from phi
 * makes the n grains cover phi of the box cols a x rows a h (h = 1 square,
 * sqrt(3)/2 triangular), also when the last row is not full. A periodic
 * triangular lattice needs an even number of rows.
 *
 * bench_jet's gas (run_gas) is this one bit for bit, as it was before the
 * helper (its gas_energy_error and gas_Z_error rows): a change to the draws
 * or the arithmetic here changes those rows.
 *
 * Usage:
 *   gj_gas_options o = {.n = 400, .phi = 0.3, .r_min = 0.8, .r_max = 1.2,
 *                       .velocities = GJ_GAS_UNIFORM, .speed = 1.0,
 *                       .momentum = GJ_GAS_ZERO_MASS};
 *   gj_gas shape;
 *   gj_grains *g;
 *   gj_gas_make(&o, &R, &g, &shape);  (then box shape.box_x x shape.box_y)
 * or gj_gas_fill() for the arrays (to change them before gj_gas_add()).
 * Returns statuses rather than asserting: the benchmarks have no cmocka. */
#ifndef GJ_TESTS_GAS_H
#define GJ_TESTS_GAS_H

#include <granjet/granjet.h>
#include <math.h>
#include <stdlib.h>

#include "gj_rng.h"

typedef enum {
    GJ_GAS_SQUARE = 0,
    GJ_GAS_TRIANGULAR, /* odd rows shifted by half a spacing */
} gj_gas_lattice;

typedef enum {
    GJ_GAS_AT_REST = 0,   /* no draws */
    GJ_GAS_UNIFORM,       /* each component uniform on [-speed, speed) */
    GJ_GAS_GAUSSIAN,      /* each component normal, standard deviation speed */
    GJ_GAS_FIXED_SPEED,   /* |v| = speed, the direction uniform */
} gj_gas_velocities;

typedef enum {
    GJ_GAS_MOMENTUM_KEPT = 0, /* as drawn */
    GJ_GAS_ZERO_COUNT,        /* the mean velocity subtracted */
    GJ_GAS_ZERO_MASS,         /* the mass-weighted mean (mass ~ r^2) subtracted */
} gj_gas_momentum;

/* Zero is the default of every field (square lattice, at rest, momentum as
 * drawn, no jitter, no spin); n, r_min and phi or spacing are needed. */
typedef struct {
    size_t n;
    gj_gas_lattice lattice;
    size_t cols;        /* 0: a box about as tall as wide */
    double phi;         /* > 0: the spacing from this packing fraction */
    double spacing;     /* phi == 0: the lattice spacing */
    int centred;        /* sites at (i + 1/2, j + 1/2) spacings (triangular:
                           i + 1/4 and i + 3/4), not at (i, j) */
    double jitter;      /* each coordinate moved by jitter * U(-1, 1) */
    double r_min, r_max; /* radii uniform on [r_min, r_max); r_max <= r_min: all r_min */
    gj_gas_velocities velocities;
    double speed;       /* see gj_gas_velocities */
    double spin;        /* > 0: w uniform on [-spin, spin) */
    gj_gas_momentum momentum;
} gj_gas_options;

/* A gas made: its lattice and box, and (gj_gas_fill) its arrays. */
typedef struct {
    size_t n, cols, rows;
    double spacing;      /* a */
    double box_x, box_y; /* cols a, rows a h: the periodic box */
    double *x, *y, *vx, *vy, *w, *r; /* n each (one block); NULL from gj_gas_make */
} gj_gas;

#define GJ_GAS_SQRT3_2 0.8660254037844386 /* the triangular lattice's row height */

static inline void gj_gas_free(gj_gas *gas)
{
    free(gas->x);
    gas->x = gas->y = gas->vx = gas->vy = gas->w = gas->r = NULL;
}

/* Fills *gas (its arrays allocated: gj_gas_free()). GJ_ERR_INVALID for
 * n == 0, r_min <= 0, neither phi nor spacing > 0, phi >= 1; GJ_ERR_NOMEM;
 * on an error *gas is zeroed. */
static inline gj_status gj_gas_fill(gj_gas *gas, const gj_gas_options *o, rng *R)
{
    const size_t n = o->n;
    *gas = (gj_gas){0};
    if (n == 0 || !(o->r_min > 0.0) || !(o->phi < 1.0) || !(o->phi > 0.0 || o->spacing > 0.0))
        return GJ_ERR_INVALID;
    const int tri = o->lattice == GJ_GAS_TRIANGULAR;
    const double h = tri ? GJ_GAS_SQRT3_2 : 1.0;
    size_t cols = o->cols, rows;
    if (cols == 0 && tri) {
        rows = 2 * (size_t)ceil(sqrt((double)n / (4.0 * h))); /* even */
        cols = (n + rows - 1) / rows;
    } else {
        if (cols == 0) cols = (size_t)ceil(sqrt((double)n));
        rows = (n + cols - 1) / cols;
    }
    double *block = malloc(6 * n * sizeof *block);
    if (block == NULL) return GJ_ERR_NOMEM;
    double *x = block, *y = x + n, *vx = y + n, *vy = vx + n, *w = vy + n, *r = w + n;
    const int fixed_r = !(o->r_max > o->r_min);
    double area = 0.0;
    for (size_t k = 0; k < n; k++) {
        r[k] = fixed_r ? o->r_min : between(R, o->r_min, o->r_max);
        area += 3.141592653589793 * r[k] * r[k];
    }
    double a = o->spacing;
    if (o->phi > 0.0) {
        const double per_grain =
            fixed_r ? 3.141592653589793 * o->r_min * o->r_min : area / (double)n;
        a = sqrt(per_grain / (o->phi * h) * ((double)n / (double)(cols * rows)));
    }
    const double x0 = o->centred ? (tri ? 0.25 : 0.5) : 0.0, y0 = o->centred ? 0.5 : 0.0;
    double mx = 0.0, my = 0.0, m = 0.0;
    for (size_t k = 0; k < n; k++) {
        const size_t row = k / cols, col = k % cols;
        x[k] = a * ((double)col + x0 + (tri && row % 2 ? 0.5 : 0.0));
        y[k] = a * h * ((double)row + y0);
        if (o->jitter > 0.0) {
            x[k] += o->jitter * (2.0 * uniform(R) - 1.0);
            y[k] += o->jitter * (2.0 * uniform(R) - 1.0);
        }
        switch (o->velocities) {
        case GJ_GAS_UNIFORM:
            vx[k] = o->speed * (2.0 * uniform(R) - 1.0);
            vy[k] = o->speed * (2.0 * uniform(R) - 1.0);
            break;
        case GJ_GAS_GAUSSIAN:
            vx[k] = o->speed * normal(R);
            vy[k] = o->speed * normal(R);
            break;
        case GJ_GAS_FIXED_SPEED: {
            const double angle = 6.283185307179586 * uniform(R);
            vx[k] = o->speed * cos(angle);
            vy[k] = o->speed * sin(angle);
            break;
        }
        default:
            vx[k] = vy[k] = 0.0;
        }
        w[k] = o->spin > 0.0 ? o->spin * (2.0 * uniform(R) - 1.0) : 0.0;
        const double mk = o->momentum == GJ_GAS_ZERO_MASS ? r[k] * r[k] : 1.0;
        mx += mk * vx[k];
        my += mk * vy[k];
        m += mk;
    }
    if (o->momentum != GJ_GAS_MOMENTUM_KEPT) {
        if (o->momentum == GJ_GAS_ZERO_COUNT) m = (double)n;
        for (size_t k = 0; k < n; k++) {
            vx[k] -= mx / m;
            vy[k] -= my / m;
        }
    }
    *gas = (gj_gas){n, cols, rows, a, a * (double)cols, a * h * (double)rows, x, y, vx, vy, w, r};
    return GJ_OK;
}

/* The gas's grains added to g (w passed as NULL when there is no spin). */
static inline gj_status gj_gas_add(const gj_gas *gas, const gj_gas_options *o, gj_grains *g)
{
    return gj_grains_add(g, gas->n, gas->x, gas->y, gas->vx, gas->vy, o->spin > 0.0 ? gas->w : NULL,
                         gas->r, NULL);
}

/* A new grains handle holding the gas; *shape (may be NULL) gets its
 * lattice and box, with no arrays. */
static inline gj_status gj_gas_make(const gj_gas_options *o, rng *R, gj_grains **out, gj_gas *shape)
{
    gj_gas gas;
    *out = NULL;
    if (shape != NULL) *shape = (gj_gas){0};
    gj_status st = gj_gas_fill(&gas, o, R);
    if (st != GJ_OK) return st;
    gj_grains *g = NULL;
    st = gj_grains_create(&g);
    if (st == GJ_OK) st = gj_gas_add(&gas, o, g);
    gj_gas_free(&gas);
    if (st != GJ_OK) {
        gj_grains_destroy(g);
        return st;
    }
    if (shape != NULL) *shape = gas;
    *out = g;
    return GJ_OK;
}

#endif
