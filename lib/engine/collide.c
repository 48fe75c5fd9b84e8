/* The collision solve; the method and its guarantees are in collide.h. */
#include "engine/collide.h"

#include "engine/active.h"

#include <math.h>

/* The hot loops compare with ?: rather than fmax/fmin, which gcc calls out
 * of line at -O2 (NaN semantics); no operand here can be NaN. */
static inline double max2(double a, double b)
{
    return a > b ? a : b;
}

/* Relative velocity at the contact point: normal (approach > 0) and
 * tangential components, g = v_i - v_j + (li w_i + lj w_j) t. */
static inline void contact_speeds(const gj_contact *c, const gj_collide_state *s, double *gn,
                                  double *gt)
{
    double tx = -c->ny, ty = c->nx;
    const gj_body *bi = &s->b[c->i];
    double dvx = bi->vx, dvy = bi->vy, spin = c->li * bi->w;
    if (c->j != GJ_CONTACT_WALL) {
        const gj_body *bj = &s->b[c->j];
        dvx -= bj->vx;
        dvy -= bj->vy;
        spin += c->lj * bj->w;
    }
    *gn = dvx * c->nx + dvy * c->ny;
    *gt = dvx * tx + dvy * ty + spin;
}

/* Normal speed only (frictionless scenes never read spin). */
static inline double normal_speed(const gj_contact *c, const gj_collide_state *s)
{
    double dvx = s->b[c->i].vx, dvy = s->b[c->i].vy;
    if (c->j != GJ_CONTACT_WALL) {
        dvx -= s->b[c->j].vx;
        dvy -= s->b[c->j].vy;
    }
    return dvx * c->nx + dvy * c->ny;
}

/* Applies the impulse (dpn n + dpt t) from j to i: i loses it, j gains it. */
static inline void apply(const gj_contact *c, const gj_collide_state *s, double dpn, double dpt)
{
    double px = dpn * c->nx - dpt * c->ny, py = dpn * c->ny + dpt * c->nx;
    gj_body *bi = &s->b[c->i];
    bi->vx -= px * bi->inv_m;
    bi->vy -= py * bi->inv_m;
    if (dpt != 0.0) bi->w -= c->li * dpt * bi->inv_I;
    if (c->j != GJ_CONTACT_WALL) {
        gj_body *bj = &s->b[c->j];
        bj->vx += px * bj->inv_m;
        bj->vy += py * bj->inv_m;
        if (dpt != 0.0) bj->w -= c->lj * dpt * bj->inv_I;
    }
}

/* Kinetic energy change when a contact's impulse changes by d while its
 * relative speed along that direction (approach for the normal, slip for
 * the tangent) is g, inv_m being 1/m_n or 1/m_t. Exact: the normal and
 * tangential directions of a disc contact do not couple. */
static inline double work_of(double d, double g, double inv_m)
{
    return d * (0.5 * d * inv_m - g);
}

/* The part of an impulse change d (from 0 towards d, its work w =
 * work_of(d, g, inv_m)) whose work stays within `budget`: d itself when it
 * fits, else the root of work_of(x) = budget on d's side, or 0 when no move
 * fits. */
static double within_budget(double d, double w, double g, double inv_m, double budget)
{
    if (w <= budget) return d;
    double disc = g * g + 2.0 * inv_m * budget;
    if (!(disc >= 0.0) || inv_m == 0.0) return 0.0;
    double x = d > 0.0 ? (g + sqrt(disc)) / inv_m : (g - sqrt(disc)) / inv_m;
    /* x lies between 0 and d when 0 fits; rounding can push it out. */
    if (d > 0.0) return x < 0.0 ? 0.0 : (x > d ? d : x);
    return x > 0.0 ? 0.0 : (x < d ? d : x);
}

/* Adds one impulse's work to the solve's account. */
static inline void add_work(gj_collide_state *s, double w)
{
    s->work += w;
    s->moved += w < 0.0 ? -w : w;
}

void gj_collide_gather(gj_body *b, size_t n, const size_t *map, const double *vx, const double *vy,
                       const double *w, const double *inv_m, const double *inv_I)
{
    for (size_t a = 0; a < n; a++) {
        size_t k = map != NULL ? map[a] : a;
        b[a] = (gj_body){vx[k], vy[k], w[k], inv_m[k], inv_I[k]};
    }
}

void gj_collide_scatter(const gj_body *b, size_t n, double *vx, double *vy, double *w)
{
    for (size_t k = 0; k < n; k++) {
        vx[k] = b[k].vx;
        vy[k] = b[k].vy;
        w[k] = b[k].w;
    }
}

int gj_collide_prepare(gj_contact *c, size_t n, gj_collide_state *s)
{
    s->work = s->moved = s->warm_work = 0.0;
    int friction = 0;
    for (size_t k = 0; k < n; k++) {
        gj_contact *ct = &c[k];
        double im = s->b[ct->i].inv_m, iI = s->b[ct->i].inv_I;
        double jm = 0.0, jI = 0.0;
        if (ct->j != GJ_CONTACT_WALL) {
            jm = s->b[ct->j].inv_m;
            jI = s->b[ct->j].inv_I;
        }
        ct->inv_mn = im + jm;
        ct->inv_mt = im + jm + ct->li * ct->li * iI + ct->lj * ct->lj * jI;
        ct->mn = ct->inv_mn > 0.0 ? 1.0 / ct->inv_mn : 0.0;
        ct->mt = ct->inv_mt > 0.0 ? 1.0 / ct->inv_mt : 0.0;
        if (ct->mu > 0.0 && ct->inv_mt > 0.0) friction = 1;
        contact_speeds(ct, s, &ct->gn0, &ct->gt0);
        /* Tangential restitution, like the normal one, belongs to a collision:
         * a lasting contact aims at sticking (slip 0). */
        ct->slip_target = ct->fresh ? -ct->beta0 * ct->gt0 : 0.0;
        ct->pn = ct->pt = ct->pn_compression = 0.0;
    }
    /* Warm start after all initial speeds are taken: gn0, gt0 are the
     * speeds before this step's impulses. */
    for (size_t k = 0; k < n; k++) {
        gj_contact *ct = &c[k];
        if (ct->inv_mn == 0.0 || !(ct->pn_warm > 0.0)) continue;
        double bound = isinf(ct->mu) ? INFINITY : ct->mu * ct->pn_warm;
        double pt = friction && ct->inv_mt > 0.0 ? fmax(-bound, fmin(bound, ct->pt_warm)) : 0.0;
        double gn, gt;
        contact_speeds(ct, s, &gn, &gt);
        add_work(s, work_of(ct->pn_warm, gn, ct->inv_mn) + work_of(pt, gt, ct->inv_mt));
        ct->pn = ct->pn_warm;
        ct->pt = pt;
        apply(ct, s, ct->pn, pt);
    }
    /* The sweeps' budget is what they remove themselves: a warm start that
     * added energy (to be taken back by converging) must not block the
     * friction updates that converge it. */
    s->warm_work = s->work;
    return friction;
}

/* One Gauss-Seidel visit of a contact: the normal impulse towards zero
 * approach speed with P_n >= floor (0 in compression; in the restitution
 * phase the impulse after the restitution kick, which may grow so that no
 * contact approaches again, but never shrink, which would undo the
 * bounce), then the friction towards slip speed -beta g_t0 (beta = 0 in
 * compression, beta0 in restitution) within |P_t| <= mu P_n. Each update is
 * an exact line minimisation of the kinetic energy within its bound.
 * Returns the larger impulse change. */
static inline double visit(gj_contact *ct, gj_collide_state *s, int restitution,
                           int friction)
{
    if (ct->mn == 0.0) return 0.0;
    double change = 0.0;
    double floor_pn = restitution ? ct->pn_floor : 0.0;
    double gn = friction ? 0.0 : normal_speed(ct, s), gt = 0.0;
    if (friction) contact_speeds(ct, s, &gn, &gt);
    double pn = max2(floor_pn, ct->pn + gn * ct->mn);
    double dn = pn - ct->pn;
    if (dn != 0.0) { /* a line minimisation from a feasible point: work <= 0 */
        ct->pn = pn;
        add_work(s, work_of(dn, gn, ct->inv_mn));
        change = dn < 0.0 ? -dn : dn;
    }
    if (!friction || ct->mu == 0.0 || ct->inv_mt == 0.0) {
        if (dn != 0.0) apply(ct, s, dn, 0.0);
        return change;
    }
    /* The normal update changed the slip speed only through the normal
     * impulse, which has no tangential component: gt is still current. */
    double target = restitution ? ct->slip_target : 0.0;
    /* No normal impulse, no friction (also for mu = inf). */
    double bound = ct->pn == 0.0 ? 0.0 : (isinf(ct->mu) ? INFINITY : ct->mu * ct->pn);
    double pt = ct->pt + (gt - target) * ct->mt;
    pt = pt > bound ? bound : (pt < -bound ? -bound : pt);
    double d = pt - ct->pt;
    /* A tangential move can add energy: towards a restitution target
     * (beta0 != 0) that neighbours keep undoing, or onto a friction bound
     * that shrank with P_n. Such a move is cut to what the sweeps have
     * removed so far, so a cold solve never adds kinetic energy. */
    double w = d != 0.0 ? work_of(d, gt, ct->inv_mt) : 0.0;
    if (w > 0.0) {
        d = within_budget(d, w, gt, ct->inv_mt, s->warm_work - s->work);
        pt = ct->pt + d;
        w = work_of(d, gt, ct->inv_mt);
    }
    if (d != 0.0) {
        ct->pt = pt;
        add_work(s, w);
        change = max2(change, d < 0.0 ? -d : d);
    }
    /* Both changes at once: one pass over the two grains' velocities. */
    if (dn != 0.0 || d != 0.0) apply(ct, s, dn, d);
    return change;
}

/* One sweep, forward or backward; returns the largest impulse change and
 * the largest accumulated impulse in *biggest. With an active set
 * (active.h), a contact is visited only when one of its grains had its
 * velocity changed by more than `quiet` in this sweep or the previous one:
 * the rest cannot have changed their speeds, so a visit would find them
 * converged. Dense piles keep sweeping; a free-flying pack around them
 * costs one visit. */
static double sweep(gj_contact *c, size_t n, gj_collide_state *s, int restitution,
                    int friction, int backward, gj_active *active, uint32_t stamp, double quiet,
                    double *biggest)
{
    /* The largest impulse of the phase so far: with an active set, skipped
     * contacts keep the impulses they had when last counted. */
    double change = 0.0, big = active != NULL ? *biggest : 0.0;
    /* By blocks of contacts: a quiet block costs one test (the visits and
     * their order are those of a sweep over all). */
    const size_t nblocks = gj_active_blocks(n);
    for (size_t qb = 0; qb < nblocks; qb++) {
        size_t lo, hi;
        const size_t blk = gj_active_block_at(n, nblocks, qb, backward, &lo, &hi);
        if (active != NULL && !gj_active_block_due(active, blk, stamp)) continue;
        for (size_t q = 0; q < hi - lo; q++) {
            size_t k = backward ? hi - 1 - q : lo + q;
            if (active != NULL && !gj_active_due(active, k, stamp)) continue;
            gj_contact *ct = &c[k];
            double d = visit(ct, s, restitution, friction);
            if (active != NULL && d > quiet) {
                gj_active_touch(active, ct->i, stamp);
                if (ct->j != GJ_CONTACT_WALL) gj_active_touch(active, ct->j, stamp);
            }
            change = max2(change, d);
            big = max2(big, max2(ct->pn, ct->pt < 0.0 ? -ct->pt : ct->pt));
        }
    }
    *biggest = big;
    return change;
}

void gj_collide_solve(gj_contact *c, size_t n, gj_collide_state *s, size_t max_iterations,
                      double tol, int friction, gj_active *active, gj_collide_stats *stats)
{
    size_t sweeps = 0;
    uint32_t stamp = 2;
    double big = 0.0;
    /* Every contact is due in the first sweep of each phase. */
    if (active != NULL) gj_active_reset(active, stamp);
    /* Phase 1: compression. */
    for (size_t it = 0; it < max_iterations; it++) {
        double change = sweep(c, n, s, 0, friction, (int)(it & 1), active, stamp++, tol * big, &big);
        sweeps++;
        if (change <= tol * big) break;
    }
    /* Phase 2: restitution, once per new collision, then both constraints
     * again, the normal impulses bounded below by their value after the
     * kick. */
    for (size_t k = 0; k < n; k++) {
        gj_contact *ct = &c[k];
        ct->pn_compression = ct->pn;
        ct->pn_floor = ct->pn;
        if (!ct->fresh || ct->eps == 0.0 || ct->pn == 0.0) continue;
        /* The kick returns at most eps^2 of the compression's loss when the
         * compression converged; the last-resort solve cuts it to the
         * budget (collide.h). */
        double gn = normal_speed(ct, s);
        double d = ct->eps * ct->pn;
        if (s->clamp_kicks)
            d = within_budget(d, work_of(d, gn, ct->inv_mn), gn, ct->inv_mn, s->warm_work - s->work);
        if (d == 0.0) continue;
        ct->pn += d;
        ct->pn_floor = ct->pn;
        add_work(s, work_of(d, gn, ct->inv_mn));
        apply(ct, s, d, 0.0);
    }
    if (active != NULL) gj_active_reset(active, stamp);
    for (size_t it = 0; it < max_iterations; it++) {
        double change = sweep(c, n, s, 1, friction, (int)(it & 1), active, stamp++, tol * big, &big);
        sweeps++;
        if (change <= tol * big) break;
    }
    if (stats != NULL) {
        double residual = 0.0;
        for (size_t k = 0; k < n; k++)
            if (c[k].inv_mn > 0.0) residual = max2(residual, normal_speed(&c[k], s));
        stats->iterations = sweeps;
        stats->residual = residual;
        stats->work = s->work;
        stats->moved = s->moved;
    }
}
