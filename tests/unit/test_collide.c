/* The collision solve: the analytic two-body rule exactly (head-on,
 * oblique, sticking, sliding, spin, unequal radii, frozen partner, wall),
 * and for many simultaneous contacts: momentum and angular momentum to
 * rounding, kinetic energy never gained, enduring contacts without bounce. */
#include "gj_test.h"
#include <float.h>
#include <stdlib.h>

#include "engine/collide.h"

static uint64_t rng = 0x9E3779B97F4A7C15ULL;
static double uniform(void)
{
    rng ^= rng << 13;
    rng ^= rng >> 7;
    rng ^= rng << 17;
    return (double)(rng >> 11) / 9007199254740992.0;
}

typedef struct {
    double x[2], y[2], vx[2], vy[2], w[2], r[2], m[2], I[2], inv_m[2], inv_I[2];
} pair_state;

/* The collision rule (doc/theory.md, section 2) written out for one pair (j may be a wall). */
static void analytic(pair_state *p, int wall, double nx, double ny, double eps, double mu,
                     double beta0)
{
    double tx = -ny, ty = nx;
    double li = p->r[0], lj = wall ? 0.0 : p->r[1];
    double gx = p->vx[0] - (wall ? 0 : p->vx[1]), gy = p->vy[0] - (wall ? 0 : p->vy[1]);
    double gn = gx * nx + gy * ny;
    double gt = gx * tx + gy * ty + li * p->w[0] + (wall ? 0 : lj * p->w[1]);
    if (gn <= 0) return;
    double inv_mn = p->inv_m[0] + (wall ? 0 : p->inv_m[1]);
    double inv_mt = inv_mn + li * li * p->inv_I[0] + (wall ? 0 : lj * lj * p->inv_I[1]);
    double jn = (1 + eps) * gn / inv_mn;
    double jt_stick = (1 + beta0) * gt / inv_mt;
    double jt = fabs(jt_stick) <= mu * jn ? jt_stick : copysign(mu * jn, gt);
    double px = jn * nx + jt * tx, py = jn * ny + jt * ty;
    p->vx[0] -= px * p->inv_m[0];
    p->vy[0] -= py * p->inv_m[0];
    p->w[0] -= li * jt * p->inv_I[0];
    if (!wall) {
        p->vx[1] += px * p->inv_m[1];
        p->vy[1] += py * p->inv_m[1];
        p->w[1] -= lj * jt * p->inv_I[1];
    }
}

static void random_pair(pair_state *p, int frozen_j)
{
    for (int k = 0; k < 2; k++) {
        p->r[k] = 0.5 + uniform();
        p->m[k] = p->r[k] * p->r[k];
        p->I[k] = 0.5 * p->m[k] * p->r[k] * p->r[k];
        p->inv_m[k] = 1 / p->m[k];
        p->inv_I[k] = 1 / p->I[k];
        p->vx[k] = 2 * uniform() - 1;
        p->vy[k] = 2 * uniform() - 1;
        p->w[k] = 2 * uniform() - 1;
    }
    if (frozen_j) {
        p->inv_m[1] = p->inv_I[1] = 0;
        p->vx[1] = p->vy[1] = p->w[1] = 0;
    }
}

static void two_body_matches_the_rule(void **state)
{
    (void)state;
    int sticking = 0, sliding = 0;
    for (int trial = 0; trial < 6000; trial++) {
        int kind = trial % 3; /* 0: free pair, 1: frozen partner, 2: wall */
        pair_state p, q;
        random_pair(&p, kind == 1);
        double angle = 2 * 3.14159265358979 * uniform();
        double nx = cos(angle), ny = sin(angle);
        /* Make it approach: head-on or oblique. */
        if (trial % 5 == 0) {
            p.vx[0] = nx;
            p.vy[0] = ny;
            p.vx[1] = p.vy[1] = 0;
        }
        double eps = trial % 7 == 0 ? 1.0 : uniform(), mu = trial % 11 == 0 ? INFINITY : 2 * uniform();
        double beta0 = 2 * uniform() - 1;
        q = p;
        analytic(&q, kind == 2, nx, ny, eps, mu, beta0);
        gj_contact c = {.i = 0, .j = kind == 2 ? GJ_CONTACT_WALL : 1, .nx = nx, .ny = ny,
                        .li = p.r[0], .lj = kind == 2 ? 0 : p.r[1], .eps = eps, .mu = mu,
                        .beta0 = beta0, .fresh = 1};
        gj_body body[2];
        gj_collide_gather(body, 2, NULL, p.vx, p.vy, p.w, p.inv_m, p.inv_I);
        gj_collide_state s = {body, 0.0, 0.0, 0.0, 0};
        int friction = gj_collide_prepare(&c, 1, &s);
        gj_collide_stats stats;
        gj_collide_solve(&c, 1, &s, 50, 1e-15, friction, NULL, &stats);
        gj_collide_scatter(body, 2, p.vx, p.vy, p.w);
        for (int k = 0; k < 2; k++) {
            gj_assert_close(p.vx[k], q.vx[k], 1e-13);
            gj_assert_close(p.vy[k], q.vy[k], 1e-13);
            gj_assert_close(p.w[k], q.w[k], 1e-13);
        }
        if (c.gn0 > 0) {
            if (fabs(c.pt) < mu * c.pn * (1 - 1e-12)) sticking++;
            else sliding++;
        }
    }
    print_message("two-body: %d sticking and %d sliding collisions match the rule\n", sticking,
                  sliding);
    assert_true(sticking > 500 && sliding > 500);
}

/* A cluster of touching discs: each new disc touches a random earlier one. */
enum { NC = 60 };
typedef struct {
    double x[NC], y[NC], vx[NC], vy[NC], w[NC], r[NC], m[NC], I[NC], inv_m[NC], inv_I[NC];
    gj_contact c[NC * NC / 2];
    size_t nc;
} cluster;

static void make_cluster(cluster *cl, double eps, double mu, double beta0)
{
    for (int k = 0; k < NC; k++) {
        cl->r[k] = 0.8 + 0.4 * uniform();
        cl->m[k] = cl->r[k] * cl->r[k];
        cl->I[k] = 0.5 * cl->m[k] * cl->r[k] * cl->r[k];
        cl->inv_m[k] = 1 / cl->m[k];
        cl->inv_I[k] = 1 / cl->I[k];
        cl->vx[k] = 2 * uniform() - 1;
        cl->vy[k] = 2 * uniform() - 1;
        cl->w[k] = 2 * uniform() - 1;
        if (k == 0) {
            cl->x[0] = cl->y[0] = 0;
            continue;
        }
        int parent = (int)(k * uniform());
        double a = 6.283185307179586 * uniform(), d = cl->r[k] + cl->r[parent];
        cl->x[k] = cl->x[parent] + d * cos(a);
        cl->y[k] = cl->y[parent] + d * sin(a);
    }
    /* Contacts: every pair within 1e-9 of touching (overlaps allowed). */
    cl->nc = 0;
    for (int i = 0; i < NC; i++)
        for (int j = i + 1; j < NC; j++) {
            double dx = cl->x[j] - cl->x[i], dy = cl->y[j] - cl->y[i], d = sqrt(dx * dx + dy * dy);
            double s = cl->r[i] + cl->r[j];
            if (d > s + 1e-9) continue;
            gj_contact *c = &cl->c[cl->nc++];
            *c = (gj_contact){.i = (size_t)i, .j = (size_t)j, .nx = dx / d, .ny = dy / d,
                              .li = cl->r[i] * d / s, .lj = cl->r[j] * d / s, .eps = eps,
                              .mu = mu, .beta0 = beta0, .fresh = 1};
        }
}

static void totals(const cluster *cl, double *px, double *py, double *L, double *E)
{
    *px = *py = *L = *E = 0;
    for (int k = 0; k < NC; k++) {
        *px += cl->m[k] * cl->vx[k];
        *py += cl->m[k] * cl->vy[k];
        *L += cl->m[k] * (cl->x[k] * cl->vy[k] - cl->y[k] * cl->vx[k]) + cl->I[k] * cl->w[k];
        *E += 0.5 * cl->m[k] * (cl->vx[k] * cl->vx[k] + cl->vy[k] * cl->vy[k]) +
              0.5 * cl->I[k] * cl->w[k] * cl->w[k];
    }
}

static void many_contacts_conserve_and_dissipate(void **state)
{
    (void)state;
    static cluster cl;
    const double mus[] = {0.0, 0.3, 1.0, INFINITY};
    const double epss[] = {0.0, 0.5, 0.9, 1.0};
    const double betas[] = {-1.0, -0.4, 0.0};
    size_t contacts = 0;
    double worst_p = 0, worst_L = 0, worst_gain = -INFINITY, worst_residual = 0, worst_elastic = 0;
    for (int trial = 0; trial < 48; trial++) {
        double eps = epss[trial % 4], mu = mus[(trial / 4) % 4], beta0 = betas[trial % 3];
        make_cluster(&cl, eps, mu, beta0);
        contacts += cl.nc;
        double p0x, p0y, L0, E0, p1x, p1y, L1, E1;
        totals(&cl, &p0x, &p0y, &L0, &E0);
        gj_body body[NC];
        gj_collide_gather(body, NC, NULL, cl.vx, cl.vy, cl.w, cl.inv_m, cl.inv_I);
        gj_collide_state s = {body, 0.0, 0.0, 0.0, 0};
        int friction = gj_collide_prepare(cl.c, cl.nc, &s);
        gj_collide_stats stats;
        gj_collide_solve(cl.c, cl.nc, &s, 2000, 1e-14, friction, NULL, &stats);
        gj_collide_scatter(body, NC, cl.vx, cl.vy, cl.w);
        totals(&cl, &p1x, &p1y, &L1, &E1);
        double scale = sqrt(E0) * 10; /* momentum scale */
        worst_p = fmax(worst_p, fmax(fabs(p1x - p0x), fabs(p1y - p0y)) / scale);
        worst_L = fmax(worst_L, fabs(L1 - L0) / (scale * 100));
        if (eps == 0.0 && mu == 0.0) worst_residual = fmax(worst_residual, stats.residual);
        assert_true(fabs(p1x - p0x) < 1e-13 * scale && fabs(p1y - p0y) < 1e-13 * scale);
        assert_true(fabs(L1 - L0) < 1e-11 * scale * 100);
        /* Energy (collide.h): with beta0 = 0 no gain for any eps <= 1.
         * beta0 != 0 is exact for binary collisions only and carries no
         * guarantee for simultaneous ones. */
        if (beta0 != 0.0) continue;
        double allowed = 1e-13;
        if (eps == 1.0 && mu == 0.0) worst_elastic = fmax(worst_elastic, (E0 - E1) / E0);
        worst_gain = fmax(worst_gain, (E1 - E0) / E0);
        if (!(E1 <= E0 * (1 + allowed)))
            print_error("eps %g mu %g beta0 %g: energy %.17g -> %.17g (%zu sweeps)\n", eps, mu, beta0,
                        E0, E1, stats.iterations);
        assert_true(E1 <= E0 * (1 + allowed));
    }
    print_message("%zu contacts in 48 clusters: momentum error %.1e, angular momentum %.1e "
                  "(relative); beta0 = 0: largest relative energy change %.2e (a gain would be "
                  "> 0); eps = 1, mu = 0: largest loss %.2e (secondary contacts inelastic); "
                  "residual approach at eps = mu = 0: %.1e\n",
                  contacts, worst_p, worst_L, worst_gain, worst_elastic, worst_residual);
    assert_true(contacts > 2000);
    assert_true(worst_gain <= 1e-13);
    assert_true(worst_residual < 1e-9);
}

/* An enduring contact takes no restitution: pushed together again, the
 * pair ends at zero approach speed, where a new collision would bounce. */
static void enduring_contacts_do_not_bounce(void **state)
{
    (void)state;
    for (int fresh = 0; fresh < 2; fresh++) {
        pair_state p;
        random_pair(&p, 0);
        p.vx[0] = 1;
        p.vx[1] = -1;
        p.vy[0] = p.vy[1] = p.w[0] = p.w[1] = 0;
        gj_contact c = {.i = 0, .j = 1, .nx = 1, .ny = 0, .li = p.r[0], .lj = p.r[1], .eps = 0.9,
                        .mu = 0.5, .beta0 = 0, .fresh = fresh};
        gj_body body[2];
        gj_collide_gather(body, 2, NULL, p.vx, p.vy, p.w, p.inv_m, p.inv_I);
        gj_collide_state s = {body, 0.0, 0.0, 0.0, 0};
        int friction = gj_collide_prepare(&c, 1, &s);
        gj_collide_solve(&c, 1, &s, 10, 1e-15, friction, NULL, NULL);
        gj_collide_scatter(body, 2, p.vx, p.vy, p.w);
        double approach = p.vx[0] - p.vx[1];
        if (fresh)
            gj_assert_close(approach, -0.9 * 2, 1e-14);
        else
            gj_assert_close(approach, 0.0, 1e-14);
    }
}

static const struct CMUnitTest solve_tests[] = {
    cmocka_unit_test(two_body_matches_the_rule),
    cmocka_unit_test(many_contacts_conserve_and_dissipate),
    cmocka_unit_test(enduring_contacts_do_not_bounce),
};

GJ_TEST_MAIN(GJ_GROUP("solve", solve_tests))
