/* The collision solve; the method and its guarantees are in collide.h. */
#include "collide.h"

#include <math.h>

/* Relative velocity at the contact point: normal (approach > 0) and
 * tangential components, g = v_i - v_j + (li w_i + lj w_j) t. */
static void contact_speeds(const gj_contact *c, const gj_collide_state *s, double *gn, double *gt)
{
    double tx = -c->ny, ty = c->nx;
    double dvx = s->vx[c->i], dvy = s->vy[c->i], spin = c->li * s->w[c->i];
    if (c->j != GJ_CONTACT_WALL) {
        dvx -= s->vx[c->j];
        dvy -= s->vy[c->j];
        spin += c->lj * s->w[c->j];
    }
    *gn = dvx * c->nx + dvy * c->ny;
    *gt = dvx * tx + dvy * ty + spin;
}

/* Applies the impulse (dpn n + dpt t) from j to i: i loses it, j gains it. */
static void apply(const gj_contact *c, const gj_collide_state *s, double dpn, double dpt)
{
    double px = dpn * c->nx - dpt * c->ny, py = dpn * c->ny + dpt * c->nx;
    double im = s->inv_m[c->i];
    s->vx[c->i] -= px * im;
    s->vy[c->i] -= py * im;
    s->w[c->i] -= c->li * dpt * s->inv_I[c->i];
    if (c->j != GJ_CONTACT_WALL) {
        double jm = s->inv_m[c->j];
        s->vx[c->j] += px * jm;
        s->vy[c->j] += py * jm;
        s->w[c->j] -= c->lj * dpt * s->inv_I[c->j];
    }
}

void gj_collide_prepare(gj_contact *c, size_t n, const gj_collide_state *s)
{
    for (size_t k = 0; k < n; k++) {
        gj_contact *ct = &c[k];
        double im = s->inv_m[ct->i], iI = s->inv_I[ct->i];
        double jm = 0.0, jI = 0.0;
        if (ct->j != GJ_CONTACT_WALL) {
            jm = s->inv_m[ct->j];
            jI = s->inv_I[ct->j];
        }
        ct->inv_mn = im + jm;
        ct->inv_mt = im + jm + ct->li * ct->li * iI + ct->lj * ct->lj * jI;
        contact_speeds(ct, s, &ct->gn0, &ct->gt0);
        ct->pn = ct->pt = ct->pn_compression = 0.0;
    }
}

/* One sweep of the normal constraint towards zero approach speed with
 * P_n >= floor: 0 in compression; in the restitution phase the impulse after
 * the restitution kick (it may grow, so that no contact approaches again,
 * but never shrink, which would undo the bounce). Each step is an exact
 * line minimisation of the kinetic energy within its bound. Returns the
 * largest impulse change. */
static double sweep_normal(gj_contact *c, size_t n, const gj_collide_state *s, int restitution)
{
    double biggest = 0.0;
    for (size_t k = 0; k < n; k++) {
        gj_contact *ct = &c[k];
        if (ct->inv_mn == 0.0) continue;
        double gn, gt;
        contact_speeds(ct, s, &gn, &gt);
        double floor_pn = restitution ? ct->pn_floor : 0.0;
        double pn = fmax(floor_pn, ct->pn + gn / ct->inv_mn);
        double d = pn - ct->pn;
        if (d != 0.0) {
            ct->pn = pn;
            apply(ct, s, d, 0.0);
            biggest = fmax(biggest, fabs(d));
        }
    }
    return biggest;
}

/* One sweep of the friction towards slip speed -beta * g_t0 (beta = 0 in
 * compression, beta0 in restitution) within |P_t| <= mu P_n. */
static double sweep_tangent(gj_contact *c, size_t n, const gj_collide_state *s, int restitution)
{
    double biggest = 0.0;
    for (size_t k = 0; k < n; k++) {
        gj_contact *ct = &c[k];
        if (ct->inv_mt == 0.0 || ct->mu == 0.0) continue;
        double gn, gt;
        contact_speeds(ct, s, &gn, &gt);
        double target = restitution ? -ct->beta0 * ct->gt0 : 0.0;
        /* No normal impulse, no friction (also for mu = inf). */
        double bound = ct->pn == 0.0 ? 0.0 : (isinf(ct->mu) ? INFINITY : ct->mu * ct->pn);
        double pt = ct->pt + (gt - target) / ct->inv_mt;
        pt = fmax(-bound, fmin(bound, pt));
        double d = pt - ct->pt;
        if (d != 0.0) {
            ct->pt = pt;
            apply(ct, s, 0.0, d);
            biggest = fmax(biggest, fabs(d));
        }
    }
    return biggest;
}

static double largest_impulse(const gj_contact *c, size_t n)
{
    double big = 0.0;
    for (size_t k = 0; k < n; k++) big = fmax(big, fmax(fabs(c[k].pn), fabs(c[k].pt)));
    return big;
}

void gj_collide_solve(gj_contact *c, size_t n, const gj_collide_state *s, size_t max_iterations,
                      double tol, gj_collide_stats *stats)
{
    size_t sweeps = 0;
    /* Phase 1: compression. */
    for (size_t it = 0; it < max_iterations; it++) {
        double change = sweep_normal(c, n, s, 0);
        change = fmax(change, sweep_tangent(c, n, s, 0));
        sweeps++;
        if (change <= tol * largest_impulse(c, n)) break;
    }
    /* Phase 2: restitution, once per new collision, then friction again
     * within the bound of the total normal impulse. */
    for (size_t k = 0; k < n; k++) {
        gj_contact *ct = &c[k];
        ct->pn_compression = ct->pn;
        ct->pn_floor = ct->pn;
        if (!ct->fresh || ct->eps == 0.0 || ct->pn == 0.0) continue;
        double d = ct->eps * ct->pn;
        ct->pn += d;
        ct->pn_floor = ct->pn;
        apply(ct, s, d, 0.0);
    }
    for (size_t it = 0; it < max_iterations; it++) {
        double change = sweep_normal(c, n, s, 1);
        change = fmax(change, sweep_tangent(c, n, s, 1));
        sweeps++;
        if (change <= tol * largest_impulse(c, n)) break;
    }
    if (stats != NULL) {
        double residual = 0.0;
        for (size_t k = 0; k < n; k++) {
            double gn, gt;
            contact_speeds(&c[k], s, &gn, &gt);
            if (c[k].inv_mn > 0.0) residual = fmax(residual, gn);
        }
        stats->iterations = sweeps;
        stats->residual = residual;
    }
}
