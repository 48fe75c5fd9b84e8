/* One timestep of the engine: an isolated collision lands exactly on the
 * continuous-time trajectory; a frictional periodic gas keeps its momentum
 * to rounding and never gains energy; an elastic one keeps its energy;
 * runs are deterministic and invariant under (v, dt) -> (k v, dt / k). */
#include "gj_test.h"
#include <stdlib.h>

#include "engine/grains_internal.h"
#include "engine/timestep.h"
#include "gj_gas.h"
#include "gj_rng.h"

static rng R = {0xB7E151628AED2A6BULL};

/* The continuous-time answer for two discs: fly to contact, apply the rule
 * of doc/theory.md, section 2, at the touching normal, fly on to time T. */
static void exact_pair(double x[2], double y[2], double vx[2], double vy[2], double w[2],
                       const double r[2], double eps, double mu, double T)
{
    double m[2] = {r[0] * r[0], r[1] * r[1]}, I[2] = {0.5 * m[0] * r[0] * r[0], 0.5 * m[1] * r[1] * r[1]};
    double dx = x[1] - x[0], dy = y[1] - y[0], dvx = vx[1] - vx[0], dvy = vy[1] - vy[0];
    double sigma = r[0] + r[1], a = dvx * dvx + dvy * dvy, b = dx * dvx + dy * dvy;
    double c = dx * dx + dy * dy - sigma * sigma, disc = b * b - a * c;
    double t = disc > 0 && b < 0 ? (-b - sqrt(disc)) / a : INFINITY;
    if (t > T) t = T;
    for (int k = 0; k < 2; k++) {
        x[k] += vx[k] * t;
        y[k] += vy[k] * t;
    }
    if (t < T) {
        double nx = (x[1] - x[0]) / sigma, ny = (y[1] - y[0]) / sigma, tx = -ny, ty = nx;
        double gx = vx[0] - vx[1], gy = vy[0] - vy[1];
        double gn = gx * nx + gy * ny, gt = gx * tx + gy * ty + r[0] * w[0] + r[1] * w[1];
        double mn = 1 / (1 / m[0] + 1 / m[1]);
        double mt = 1 / (1 / m[0] + 1 / m[1] + r[0] * r[0] / I[0] + r[1] * r[1] / I[1]);
        double jn = (1 + eps) * mn * gn, js = mt * gt;
        double jt = fabs(js) <= mu * jn ? js : copysign(mu * jn, gt);
        double px = jn * nx + jt * tx, py = jn * ny + jt * ty;
        vx[0] -= px / m[0];
        vy[0] -= py / m[0];
        vx[1] += px / m[1];
        vy[1] += py / m[1];
        w[0] -= r[0] * jt / I[0];
        w[1] -= r[1] * jt / I[1];
        for (int k = 0; k < 2; k++) {
            x[k] += vx[k] * (T - t);
            y[k] += vy[k] * (T - t);
        }
    }
}

static gj_grains *make_grains(size_t n, const double *x, const double *y, const double *vx,
                              const double *vy, const double *w, const double *r)
{
    gj_grains *g = NULL;
    assert_int_equal(gj_grains_create(&g), GJ_OK);
    assert_int_equal(gj_grains_add(g, n, x, y, vx, vy, w, r, NULL), GJ_OK);
    return g;
}

static void binary_collision_is_exact(void **state)
{
    (void)state;
    double worst = 0;
    for (int trial = 0; trial < 400; trial++) {
        double r[2] = {0.8 + 0.4 * uniform(&R), 0.8 + 0.4 * uniform(&R)};
        double x[2] = {0, 4 + 2 * uniform(&R)};
        double y[2] = {0, (r[0] + r[1]) * (1.8 * uniform(&R) - 0.9)};
        double vx[2] = {1 + uniform(&R), -uniform(&R)};
        double vy[2] = {0.2 * uniform(&R) - 0.1, 0.2 * uniform(&R) - 0.1};
        double w[2] = {uniform(&R) - 0.5, uniform(&R) - 0.5};
        double eps = uniform(&R), mu = trial % 4 == 0 ? 0.0 : uniform(&R);
        gj_grains *g = make_grains(2, x, y, vx, vy, w, r);
        gj_step s;
        gj_step_init(&s);
        s.dt = 0.01 + 0.04 * uniform(&R);
        s.eps = eps;
        s.mu = mu;
        const int steps = 200;
        for (int k = 0; k < steps; k++) assert_int_equal(gj_step_run(&s, g), GJ_OK);
        exact_pair(x, y, vx, vy, w, r, eps, mu, steps * s.dt);
        for (int k = 0; k < 2; k++) {
            double err = fmax(fmax(fabs(g->x[k] - x[k]), fabs(g->y[k] - y[k])),
                              fmax(fmax(fabs(g->vx[k] - vx[k]), fabs(g->vy[k] - vy[k])),
                                   fabs(g->w[k] - w[k])));
            worst = fmax(worst, err);
        }
        gj_step_free(&s);
        gj_grains_destroy(g);
    }
    print_message("400 binary collisions over 200 steps: largest deviation from the "
                  "continuous-time trajectory %.2e\n", worst);
    assert_true(worst < 1e-11);
}

/* A periodic gas at packing fraction phi with zero total momentum: radii
 * on [0.8, 1.2), a square lattice, velocities uniform on [-1, 1). */
static gj_grains *make_gas(size_t n, double phi, double box[2])
{
    const gj_gas_options o = {.n = n, .phi = phi, .r_min = 0.8, .r_max = 1.2,
                              .velocities = GJ_GAS_UNIFORM, .speed = 1.0,
                              .momentum = GJ_GAS_ZERO_MASS};
    gj_gas shape;
    gj_grains *g;
    assert_int_equal(gj_gas_make(&o, &R, &g, &shape), GJ_OK);
    assert_true(shape.spacing > 2.4);
    box[0] = shape.box_x;
    box[1] = shape.box_y;
    return g;
}

static void gas_conserves_and_dissipates(void **state)
{
    (void)state;
    double box[2];
    gj_grains *g = make_gas(400, 0.3, box);
    gj_step s;
    gj_step_init(&s);
    s.lx = box[0];
    s.ly = box[1];
    s.dt = 0.02;
    s.eps = 0.9;
    s.mu = 0.5;
    double tr, rot, px0, py0, ang;
    assert_int_equal(gj_grains_kinetic_energy(g, &tr, &rot), GJ_OK);
    assert_int_equal(gj_grains_momentum(g, &px0, &py0, &ang), GJ_OK);
    double E = tr + rot, pscale = 0;
    for (size_t k = 0; k < g->count; k++) pscale += g->m[k] * hypot(g->vx[k], g->vy[k]);
    size_t collisions = 0;
    double dissipated = 0, E_start = E;
    for (int k = 0; k < 500; k++) {
        assert_int_equal(gj_step_run(&s, g), GJ_OK);
        collisions += s.diag.collisions;
        dissipated += s.diag.dissipated;
        assert_true(s.diag.dissipated >= -1e-13 * E);
        double e, px, py;
        assert_int_equal(gj_grains_kinetic_energy(g, &tr, &rot), GJ_OK);
        assert_int_equal(gj_grains_momentum(g, &px, &py, &ang), GJ_OK);
        e = tr + rot;
        assert_true(e <= E * (1 + 1e-13)); /* never a gain, step by step */
        E = e;
        assert_true(fabs(px - px0) < 1e-12 * pscale && fabs(py - py0) < 1e-12 * pscale);
    }
    /* The energy the diagnostic says was lost is the energy that is gone. */
    gj_assert_close(E_start - E, dissipated, 1e-12 * E_start);
    print_message("frictional gas, phi 0.3: %zu collisions in 500 steps, energy never rose, "
                  "momentum kept to 1e-12 of sum m|v|, dissipated %.6f of %.6f as reported\n",
                  collisions, dissipated, E_start);
    assert_true(collisions > 800); /* 1006 at this seed: the test exercises collisions */
    gj_step_free(&s);
    gj_grains_destroy(g);
}

static void elastic_gas_keeps_energy(void **state)
{
    (void)state;
    double box[2];
    gj_grains *g = make_gas(400, 0.3, box);
    gj_step s;
    gj_step_init(&s);
    s.lx = box[0];
    s.ly = box[1];
    s.dt = 0.005;
    s.eps = 1.0;
    s.mu = 0.0;
    double tr0, rot, tr;
    assert_int_equal(gj_grains_kinetic_energy(g, &tr0, &rot), GJ_OK);
    size_t collisions = 0;
    for (int k = 0; k < 2000; k++) {
        assert_int_equal(gj_step_run(&s, g), GJ_OK);
        collisions += s.diag.collisions;
    }
    assert_int_equal(gj_grains_kinetic_energy(g, &tr, &rot), GJ_OK);
    double drift = (tr - tr0) / tr0;
    print_message("elastic frictionless gas, phi 0.3, dt 0.005: %zu collisions, relative energy "
                  "change %.2e\n", collisions, drift);
    assert_true(collisions > 1000); /* 1289 at this seed */
    /* Binary collisions are exact; only simultaneous contacts lose energy
     * (collide.h): at this density and dt they are rare. */
    assert_true(drift <= 1e-13 && drift > -1e-2);
    gj_step_free(&s);
    gj_grains_destroy(g);
}

static void deterministic_and_scale_invariant(void **state)
{
    (void)state;
    double box[2];
    rng saved = R;
    gj_grains *a = make_gas(300, 0.4, box);
    R = saved;
    gj_grains *b = make_gas(300, 0.4, box);
    R = saved;
    gj_grains *c = make_gas(300, 0.4, box);
    for (size_t k = 0; k < c->count; k++) { /* speeds x 4, dt / 4 */
        c->vx[k] *= 4.0;
        c->vy[k] *= 4.0;
    }
    gj_step sa, sb, sc;
    gj_step_init(&sa);
    gj_step_init(&sb);
    gj_step_init(&sc);
    sa.lx = sb.lx = sc.lx = box[0];
    sa.ly = sb.ly = sc.ly = box[1];
    sa.dt = sb.dt = 0.02;
    sc.dt = 0.005;
    for (int k = 0; k < 300; k++) {
        assert_int_equal(gj_step_run(&sa, a), GJ_OK);
        assert_int_equal(gj_step_run(&sb, b), GJ_OK);
        assert_int_equal(gj_step_run(&sc, c), GJ_OK);
    }
    assert_memory_equal(a->x, b->x, a->count * sizeof(double));
    assert_memory_equal(a->vy, b->vy, a->count * sizeof(double));
    assert_memory_equal(a->w, b->w, a->count * sizeof(double));
    double worst = 0;
    for (size_t k = 0; k < a->count; k++) {
        worst = fmax(worst, fabs(a->x[k] - c->x[k]) + fabs(a->y[k] - c->y[k]));
        worst = fmax(worst, fabs(4.0 * a->vx[k] - c->vx[k]) / 4.0);
    }
    /* Scaling by a power of two is exact in binary floating point, so the
     * trajectories must agree to the bit (a chaotic gas would amplify any
     * rounding difference). */
    print_message("scale invariance (v x 4, dt / 4) after 300 steps: largest deviation %.2e\n", worst);
    assert_true(worst == 0.0);
    gj_step_free(&sa);
    gj_step_free(&sb);
    gj_step_free(&sc);
    gj_grains_destroy(a);
    gj_grains_destroy(b);
    gj_grains_destroy(c);
}

static const struct CMUnitTest step_tests[] = {
    cmocka_unit_test(binary_collision_is_exact),
    cmocka_unit_test(gas_conserves_and_dissipates),
    cmocka_unit_test(elastic_gas_keeps_energy),
    cmocka_unit_test(deterministic_and_scale_invariant),
};


/* ---- Physics validation (doc/method.md, "Verified") ------------------- */

/* Monodisperse elastic discs (r = 1) on a square lattice of side x side,
 * velocities uniform on [-1, 1), zero total momentum; the periodic box is
 * square, *box wide. */
static gj_grains *mono_gas(size_t side, double phi, double *box)
{
    const gj_gas_options o = {.n = side * side, .cols = side, .phi = phi, .r_min = 1.0,
                              .velocities = GJ_GAS_UNIFORM, .speed = 1.0,
                              .momentum = GJ_GAS_ZERO_COUNT};
    gj_gas shape;
    gj_grains *g;
    assert_int_equal(gj_gas_make(&o, &R, &g, &shape), GJ_OK);
    *box = shape.box_x;
    return g;
}

/* Luding 2001, fluid branch: Z = 1 + 2 phi g2(phi) with
 * g2 = (1 - 7 phi/16)/(1 - phi)^2 - phi^3 / (128 (1 - phi)^4). */
static double luding_Z(double phi)
{
    double g2 = (1 - 7 * phi / 16) / ((1 - phi) * (1 - phi)) - phi * phi * phi / (128 * pow(1 - phi, 4));
    return 1 + 2 * phi * g2;
}

/* Z = PA/(N T) from the collision virial: PA = N T + W / (2 t), with W the
 * sum over collisions of (contact distance) x (normal impulse) and
 * T = m <v^2> / 2 per grain. */
static double measure_Z(double phi, double dt, double t_equilibrate, double t_measure)
{
    double L;
    gj_grains *g = mono_gas(50, phi, &L);
    gj_step s;
    gj_step_init(&s);
    s.lx = s.ly = L;
    s.dt = dt;
    s.eps = 1.0;
    s.mu = 0.0;
    for (long k = 0; k < (long)(t_equilibrate / dt); k++) assert_int_equal(gj_step_run(&s, g), GJ_OK);
    long steps = (long)(t_measure / dt);
    double virial = 0, T = 0;
    for (long k = 0; k < steps; k++) {
        assert_int_equal(gj_step_run(&s, g), GJ_OK);
        virial += s.diag.virial;
        double tr, rot;
        assert_int_equal(gj_grains_kinetic_energy(g, &tr, &rot), GJ_OK);
        T += tr / (double)g->count;
    }
    T /= (double)steps;
    double Z = 1 + virial / (2 * dt * (double)steps * (double)g->count * T);
    gj_step_free(&s);
    gj_grains_destroy(g);
    return Z;
}

static void equation_of_state(void **state)
{
    (void)state;
    const double phis[] = {0.3, 0.5}, dts[] = {0.02, 0.01, 0.005};
    for (int i = 0; i < 2; i++) {
        double ref = luding_Z(phis[i]);
        double henderson = (1 + phis[i] * phis[i] / 8) / ((1 - phis[i]) * (1 - phis[i]));
        for (int j = 0; j < 3; j++) {
            double Z = measure_Z(phis[i], dts[j], 10.0, 60.0);
            print_message("phi %.1f dt %.3f: Z = %.4f, Luding 2001 %.4f (%+.2f%%), Henderson 1975 "
                          "%.4f (%+.2f%%)\n", phis[i], dts[j], Z, ref, 100 * (Z / ref - 1),
                          henderson, 100 * (Z / henderson - 1));
            assert_true(fabs(Z / ref - 1) < 0.01);
        }
    }
}

/* Haff's law for smooth inelastic discs: per collision per grain the
 * temperature falls as exp(-(1 - eps^2) c / 2). Early decay only: cooling
 * gases cluster. */
static void haff_law(void **state)
{
    (void)state;
    double L;
    gj_grains *g = mono_gas(40, 0.25, &L);
    gj_step s;
    gj_step_init(&s);
    s.lx = s.ly = L;
    s.dt = 0.005;
    s.eps = 0.9;
    s.mu = 0.0;
    double tr0, rot, tr;
    assert_int_equal(gj_grains_kinetic_energy(g, &tr0, &rot), GJ_OK);
    double c = 0, worst = 0;
    int checked = 0;
    for (double next = 1.0; next <= 8.0;) {
        assert_int_equal(gj_step_run(&s, g), GJ_OK);
        c += 2.0 * (double)s.diag.collisions / (double)g->count;
        if (c >= next) {
            assert_int_equal(gj_grains_kinetic_energy(g, &tr, &rot), GJ_OK);
            double expect = exp(-(1 - 0.81) * c / 2);
            double dev = tr / tr0 / expect - 1;
            worst = fmax(worst, fabs(dev));
            assert_true(fabs(dev) < 0.03);
            checked++;
            next += 1.0;
        }
    }
    print_message("Haff: T_tr against collisions per grain, c = 1 .. 8: largest deviation from "
                  "exp(-(1 - eps^2) c / 2) %.2f%%\n", 100 * worst);
    assert_int_equal(checked, 8);
    gj_step_free(&s);
    gj_grains_destroy(g);
}

static const struct CMUnitTest physics_tests[] = {
    cmocka_unit_test(equation_of_state),
    cmocka_unit_test(haff_law),
};

GJ_TEST_MAIN(GJ_GROUP("step", step_tests), GJ_GROUP("physics", physics_tests))
