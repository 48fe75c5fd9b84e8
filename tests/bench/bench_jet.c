/* Benchmark: run time against error on the peers' jet scene
 * (doc/performance.md). A column 200 wide (100 mean diameters) at
 * phi = 0.82, radii uniform on [0.8, 1.2], moving at (0, -1) plus Gaussian
 * noise of rms 0.1 per component, eps = 0.9, mu = 0.5, spin on, hits a
 * fixed square target [0, 200] x [-201.3, -1.3] whose top face is 0.1
 * below the lowest grain. The target is the "frictional" rule with
 * eps_t = 0.9 and mu_t = 0.5, the closest to the peers' frictional walls.
 * N = 20,000 (a periodic packing 200 x 387.5) and N = 140,000 (the same
 * packing stacked 7 times, as the peers did).
 *
 * For each (dt, sweeps) it reports ms per step, grain-steps per second,
 * simulated time per wall second, peak memory, and the errors: max and
 * mean overlap after the drift (the "during the step" overlap), max overlap
 * at the end of the step (what the step hands back; the peers' measure),
 * the largest residual approach speed, and, on a periodic elastic
 * frictionless gas at phi = 0.5 with the same dt and sweeps, the relative
 * energy change and the error of Z against Luding 2001. Variants show what
 * skipping buys: the scene frictionless (mu = mu_t = 0: no spin, no
 * tangential work) and without the target.
 *
 * usage: bench_jet [--quick] [--n N] [--time T] [--dt DT] [--sweeps K] [--passes P]
 *                  [--slop S] [--skin S] [--margin M] [--tolerance T]
 *                  [--accelerate-after K] [--accelerate-steps K] [--no-gas]
 *                  [--report-every T] [--variant V] [--profile]
 * --profile prints, on stderr after each row, the time of each part of a
 * step (the stepper's "profile"; doc/method.md's steps) in ms per step and
 * as a share of the step.
 * --report-every T also prints, on stderr, a CSV line per T time units of
 * the run (its ms per step, simulated time per second, largest end-of-step
 * overlap over all pairs, mean contacts and correction passes): the
 * column's hot start apart from the impact that follows.
 * GJ_BENCH_NOISE_SEED in the environment picks another realisation of the
 * velocity noise (the spread of the overlap over realisations).
 * (default: the full table, about 3 minutes on the machine of
 * doc/performance.md, its last row the 140,000-grain impact over 48 time
 * units). The 20,000-grain packing (about 15 s to make) is
 * cached in bench_jet_pack_20000.bin in the working directory. Prints CSV. */
#include <granjet/granjet.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <time.h>

#include "bench_util.h"
#include "engine/cells.h"
#include "engine/timestep.h"
#include "gj_gas.h"
#include "gj_rng.h"
#include "source/pack.h"

static rng R = {20261214};
#define now bench_now

#define CHECK(call)                                                          \
    do {                                                                     \
        gj_status s_ = (call);                                               \
        if (s_ != GJ_OK) {                                                   \
            fprintf(stderr, "%s failed (%s) at line %d\n", #call, gj_strerror(s_), __LINE__); \
            exit(1);                                                         \
        }                                                                    \
    } while (0)

enum { BLOCK = 20000 };
static const double WIDTH = 200.0, PHI = 0.82;

/* The largest overlap over every pair of grains (over the smaller radius)
 * and against the target (over the radius), found afresh from the
 * positions: the check does not rely on the pairs the stepper watched, which
 * grains pushed far by the correction could leave (untimed). */
typedef struct {
    gj_cells cells;
    gj_cell_pairs pairs;
    double *x, *y, *r, *d;
    size_t cap;
} overlap_check;

static double overlap_everywhere(overlap_check *oc, gj_grains *g, gj_target *t)
{
    size_t n;
    CHECK(gj_grains_count(g, &n));
    if (n > oc->cap) {
        free(oc->x);
        free(oc->y);
        free(oc->r);
        free(oc->d);
        oc->x = malloc(n * sizeof *oc->x);
        oc->y = malloc(n * sizeof *oc->y);
        oc->r = malloc(n * sizeof *oc->r);
        oc->d = malloc(n * sizeof *oc->d);
        if (!oc->x || !oc->y || !oc->r || !oc->d) exit(1);
        oc->cap = n;
    }
    CHECK(gj_grains_get_column(g, GJ_COLUMN_X, n, oc->x));
    CHECK(gj_grains_get_column(g, GJ_COLUMN_Y, n, oc->y));
    CHECK(gj_grains_get_column(g, GJ_COLUMN_R, n, oc->r));
    CHECK(gj_cells_build(&oc->cells, n, oc->x, oc->y, 2.4, 0.0, 0.0));
    CHECK(gj_cells_pairs(&oc->cells, oc->x, oc->y, oc->r, 0.0, &oc->pairs));
    double worst = 0.0;
    for (size_t k = 0; k < oc->pairs.count; k++) {
        const gj_cell_pair *p = &oc->pairs.pairs[k];
        double d = sqrt(p->dx * p->dx + p->dy * p->dy);
        worst = fmax(worst, (oc->r[p->i] + oc->r[p->j] - d) / fmin(oc->r[p->i], oc->r[p->j]));
    }
    if (t != NULL) {
        CHECK(gj_target_distance_array(t, n, oc->x, oc->y, oc->d, NULL, NULL));
        for (size_t k = 0; k < n; k++) worst = fmax(worst, (oc->r[k] - oc->d[k]) / oc->r[k]);
    }
    return worst;
}

/* The 20,000-grain periodic packing: made once, cached on disk. */
static void block_packing(double *x, double *y, double *r, double *length)
{
    const char *cache = "bench_jet_pack_20000.bin";
    FILE *f = fopen(cache, "rb");
    if (f != NULL) {
        size_t got = fread(length, sizeof *length, 1, f);
        got += fread(x, sizeof *x, BLOCK, f);
        got += fread(y, sizeof *y, BLOCK, f);
        got += fread(r, sizeof *r, BLOCK, f);
        fclose(f);
        if (got == 1 + 3 * (size_t)BLOCK) return;
    }
    double area = 0.0;
    for (size_t k = 0; k < BLOCK; k++) {
        r[k] = 0.8 + 0.4 * uniform_open(&R);
        area += 3.141592653589793 * r[k] * r[k];
    }
    *length = area / (PHI * WIDTH);
    for (size_t k = 0; k < BLOCK; k++) {
        x[k] = WIDTH * uniform_open(&R);
        y[k] = *length * uniform_open(&R);
    }
    gj_pack_stats ps;
    double t0 = now();
    gj_status s = gj_pack_grow(BLOCK, x, y, r, WIDTH, *length, 0.5, 10, 2e-4, 5000, &ps);
    fprintf(stderr, "packing: %s, max overlap %.2g r after %zu rounds, %.1f s\n", gj_strerror(s),
            ps.max_overlap, ps.rounds, now() - t0);
    if (s != GJ_OK) exit(1);
    f = fopen(cache, "wb");
    if (f != NULL) {
        fwrite(length, sizeof *length, 1, f);
        fwrite(x, sizeof *x, BLOCK, f);
        fwrite(y, sizeof *y, BLOCK, f);
        fwrite(r, sizeof *r, BLOCK, f);
        fclose(f);
    }
}

typedef struct {
    double ms_per_step, grain_steps_per_s, time_per_wall_s;
    double max_overlap, mean_overlap, max_overlap_end, max_overlap_all, residual, mean_passes;
    double margin, accelerate_after; /* the stepper's, as used */
    double cold_restarts; /* steps whose warm-started solve was redone cold */
    double steps;
    double mean_contacts, mean_sweeps; /* per step: where the solve's time goes */
    double list_builds;                /* steps that built the pair list */
} jet_result;

/* One run of the jet scene for t_end time units. */
static int passes = 20;     /* position-correction passes (the stepper's default) */
static double tolerance = 1e-3; /* the solve's relative tolerance */
static double accelerate_after = -1.0; /* < 0: the stepper's default */
static double accelerate_steps = -1.0; /* < 0: the stepper's default */
static double report_every = 0.0; /* > 0: a line per interval of this many time units on stderr */
static int profile = 0;            /* --profile: the parts of a step, a line each on stderr */
static double margin = -1.0;           /* < 0: the stepper's default */
static double slop = 5e-3;  /* overlap the correction leaves (the stepper's default) */
static double skin = -1.0;  /* pair-list skin; < 0: the stepper's default */

static void run_jet(size_t n, double dt, int sweeps, const char *variant, double t_end,
                    jet_result *res)
{
    static double bx[BLOCK], by[BLOCK], br[BLOCK];
    static int have_block = 0;
    static double length;
    if (!have_block) {
        block_packing(bx, by, br, &length);
        have_block = 1;
    }
    size_t reps = (n + BLOCK - 1) / BLOCK;
    n = reps * BLOCK;
    double *x = malloc(n * sizeof *x), *y = malloc(n * sizeof *y), *r = malloc(n * sizeof *r);
    double *vx = malloc(n * sizeof *vx), *vy = malloc(n * sizeof *vy);
    if (!x || !y || !r || !vx || !vy) exit(1);
    double ymin = INFINITY;
    for (size_t q = 0; q < reps; q++)
        for (size_t k = 0; k < BLOCK; k++) {
            x[q * BLOCK + k] = bx[k];
            y[q * BLOCK + k] = by[k] + (double)q * length;
            r[q * BLOCK + k] = br[k];
            ymin = fmin(ymin, by[k] - br[k]);
        }
    /* The same noise for every run; GJ_BENCH_NOISE_SEED picks another
     * realisation of it (the spread of the overlap over realisations). */
    const char *noise_seed = getenv("GJ_BENCH_NOISE_SEED");
    R.s = noise_seed != NULL ? strtoull(noise_seed, NULL, 10) : 7;
    for (size_t k = 0; k < n; k++) {
        y[k] += -1.2 - ymin; /* the lowest grain 0.1 above the target's top at -1.3 */
        vx[k] = 0.1 * normal(&R);
        vy[k] = -1.0 + 0.1 * normal(&R);
    }
    int frictionless = strcmp(variant, "frictionless") == 0;
    int no_target = strcmp(variant, "no_target") == 0;
    gj_grains *g;
    gj_target *t;
    gj_boundary *b;
    gj_stepper *s;
    CHECK(gj_grains_create(&g));
    CHECK(gj_grains_add(g, n, x, y, vx, vy, NULL, r, NULL));
    CHECK(gj_grains_sort_spatial(g, 2.4));
    CHECK(gj_target_create(&t));
    CHECK(gj_target_set_text(t, "shape", "square"));
    CHECK(gj_target_set(t, "cx", 100.0));
    CHECK(gj_target_set(t, "cy", -101.3));
    CHECK(gj_target_set(t, "width", 200.0));
    CHECK(gj_boundary_create(&b));
    CHECK(gj_boundary_set_text(b, "rule", "frictional"));
    CHECK(gj_boundary_set(b, "eps_t", 0.9));
    CHECK(gj_boundary_set(b, "mu_t", frictionless ? 0.0 : 0.5));
    CHECK(gj_stepper_create(&s));
    CHECK(gj_stepper_set(s, "dt", dt));
    CHECK(gj_stepper_set(s, "eps", 0.9));
    CHECK(gj_stepper_set(s, "mu", frictionless ? 0.0 : 0.5));
    CHECK(gj_stepper_set(s, "sweeps", sweeps));
    CHECK(gj_stepper_set(s, "tolerance", tolerance));
    if (accelerate_after >= 0.0) CHECK(gj_stepper_set(s, "accelerate_after", accelerate_after));
    if (accelerate_steps >= 0.0) CHECK(gj_stepper_set(s, "accelerate_steps", accelerate_steps));
    if (margin >= 0.0) CHECK(gj_stepper_set(s, "margin", margin));
    CHECK(gj_stepper_set(s, "passes", passes));
    CHECK(gj_stepper_set(s, "slop", slop));
    if (skin >= 0.0) CHECK(gj_stepper_set(s, "skin", skin));
    if (profile) CHECK(gj_stepper_set(s, "profile", 1));
    if (!no_target) CHECK(gj_stepper_attach(s, t, b));

    long steps = lround(t_end / dt);
    memset(res, 0, sizeof *res);
    CHECK(gj_stepper_get(s, "margin", &res->margin));
    CHECK(gj_stepper_get(s, "accelerate_after", &res->accelerate_after));
    double wall = 0.0, mean_sum = 0.0;
    /* The interval report (--report-every): the run's cost and error per
     * stretch of simulated time, which show the column's hot start apart
     * from the impact that follows. */
    const long every = report_every > 0.0 ? lround(report_every / dt) : 0;
    double wall_mark = 0.0, worst_interval = 0.0, contacts_interval = 0.0, passes_interval = 0.0;
    if (every > 0)
        fprintf(stderr, "interval,N,variant,dt,t_start,t_end,ms_per_step,sim_time_per_wall_s,"
                        "max_overlap_all,mean_contacts,mean_passes\n");
    overlap_check oc;
    memset(&oc, 0, sizeof oc);
    gj_cells_init(&oc.cells);
    gj_cell_pairs_init(&oc.pairs);
    for (long k = 0; k < steps; k++) {
        double t0 = now();
        CHECK(gj_stepper_advance(s, g, 1));
        if (k % 20 == 19) CHECK(gj_grains_sort_spatial(g, 2.4)); /* part of the cost */
        wall += now() - t0;
        double v;
        CHECK(gj_stepper_diagnostic(s, "max_overlap", &v));
        res->max_overlap = fmax(res->max_overlap, v);
        CHECK(gj_stepper_diagnostic(s, "mean_overlap", &v));
        mean_sum += v;
        CHECK(gj_stepper_diagnostic(s, "max_overlap_end", &v));
        res->max_overlap_end = fmax(res->max_overlap_end, v);
        const double worst_now = overlap_everywhere(&oc, g, no_target ? NULL : t);
        res->max_overlap_all = fmax(res->max_overlap_all, worst_now);
        worst_interval = fmax(worst_interval, worst_now);
        CHECK(gj_stepper_diagnostic(s, "residual", &v));
        res->residual = fmax(res->residual, v);
        CHECK(gj_stepper_diagnostic(s, "cold_restarts", &v));
        res->cold_restarts += v;
        CHECK(gj_stepper_diagnostic(s, "contacts", &v));
        res->mean_contacts += v / (double)steps;
        contacts_interval += v;
        CHECK(gj_stepper_diagnostic(s, "sweeps", &v));
        res->mean_sweeps += v / (double)steps;
        CHECK(gj_stepper_diagnostic(s, "list_built", &v));
        res->list_builds += v;
        CHECK(gj_stepper_diagnostic(s, "passes", &v));
        res->mean_passes += v / (double)steps;
        passes_interval += v;
        if (every > 0 && ((k + 1) % every == 0 || k + 1 == steps)) {
            const long done = (k % every) + 1; /* steps in this interval */
            const double spent = wall - wall_mark;
            fprintf(stderr, "interval,%zu,%s,%g,%g,%g,%.3f,%.3f,%.4f,%.0f,%.1f\n", n, variant, dt,
                    dt * (double)(k + 1 - done), dt * (double)(k + 1), 1e3 * spent / (double)done,
                    dt * (double)done / spent, worst_interval, contacts_interval / (double)done,
                    passes_interval / (double)done);
            wall_mark = wall;
            worst_interval = contacts_interval = passes_interval = 0.0;
        }
    }
    gj_cells_free(&oc.cells);
    gj_cell_pairs_free(&oc.pairs);
    free(oc.x);
    free(oc.y);
    free(oc.r);
    free(oc.d);
    res->steps = (double)steps;
    res->mean_overlap = mean_sum / (double)steps;
    res->ms_per_step = 1e3 * wall / (double)steps;
    res->grain_steps_per_s = (double)n * (double)steps / wall;
    res->time_per_wall_s = dt * (double)steps / wall;
    if (profile) {
        double total, v;
        CHECK(gj_stepper_diagnostic(s, "seconds_step", &total));
        fprintf(stderr, "profile,N,variant,dt,part,ms_per_step,share\n");
        for (int k = 0; k < GJ_PHASE_COUNT; k++) {
            char name[32];
            snprintf(name, sizeof name, "seconds_%s", gj_step_phase_names[k]);
            CHECK(gj_stepper_diagnostic(s, name, &v));
            fprintf(stderr, "profile,%zu,%s,%g,%s,%.3f,%.3f\n", n, variant, dt, gj_step_phase_names[k],
                    1e3 * v / (double)steps, total > 0.0 ? v / total : 0.0);
        }
        fprintf(stderr, "profile,%zu,%s,%g,step,%.3f,1\n", n, variant, dt,
                1e3 * total / (double)steps);
    }
    gj_stepper_destroy(s);
    gj_boundary_destroy(b);
    gj_target_destroy(t);
    gj_grains_destroy(g);
    free(x);
    free(y);
    free(r);
    free(vx);
    free(vy);
}

/* Luding 2001's fluid equation of state of hard discs (doc/method.md, "Verified"). */
static double luding_Z(double phi)
{
    double chi = (1.0 - 7.0 * phi / 16.0) / ((1.0 - phi) * (1.0 - phi)) -
                 phi * phi * phi / (128.0 * (1.0 - phi) * (1.0 - phi) * (1.0 - phi) * (1.0 - phi));
    return 1.0 + 2.0 * phi * chi;
}

/* The elastic frictionless gas at phi = 0.5 (1,600 monodisperse discs on a
 * triangular lattice, melted for 10 time units, measured over 30): the
 * relative energy change and the Z error against Luding, for this dt and
 * sweep budget. */
static void run_gas(double dt, int sweeps, double *energy_error, double *z_error)
{
    const double phi = 0.5;
    const gj_gas_options o = {.n = 1600, .lattice = GJ_GAS_TRIANGULAR, .cols = 40, .phi = phi,
                              .r_min = 1.0, .velocities = GJ_GAS_GAUSSIAN, .speed = 1.0,
                              .momentum = GJ_GAS_ZERO_COUNT};
    const size_t n = o.n;
    gj_gas shape;
    gj_grains *g;
    gj_stepper *s;
    R.s = 11;
    CHECK(gj_gas_make(&o, &R, &g, &shape));
    CHECK(gj_stepper_create(&s));
    CHECK(gj_stepper_set(s, "box_x", shape.box_x));
    CHECK(gj_stepper_set(s, "box_y", shape.box_y));
    CHECK(gj_stepper_set(s, "dt", dt));
    CHECK(gj_stepper_set(s, "eps", 1.0));
    CHECK(gj_stepper_set(s, "mu", 0.0));
    CHECK(gj_stepper_set(s, "sweeps", sweeps));
    CHECK(gj_stepper_set(s, "tolerance", tolerance));
    if (accelerate_after >= 0.0) CHECK(gj_stepper_set(s, "accelerate_after", accelerate_after));
    if (margin >= 0.0) CHECK(gj_stepper_set(s, "margin", margin));
    /* The row's correction and pair list too: the errors are the row's. */
    CHECK(gj_stepper_set(s, "passes", passes));
    CHECK(gj_stepper_set(s, "slop", slop));
    if (skin >= 0.0) CHECK(gj_stepper_set(s, "skin", skin));
    CHECK(gj_stepper_advance(s, g, (uint64_t)lround(10.0 / dt)));
    double e0, rot;
    CHECK(gj_grains_kinetic_energy(g, &e0, &rot));
    long steps = lround(30.0 / dt);
    double virial = 0.0, T = 0.0, tr, v;
    for (long k = 0; k < steps; k++) {
        CHECK(gj_stepper_advance(s, g, 1));
        CHECK(gj_stepper_diagnostic(s, "virial", &v));
        virial += v;
        CHECK(gj_grains_kinetic_energy(g, &tr, &rot));
        T += tr / (double)n;
    }
    T /= (double)steps;
    *energy_error = (tr - e0) / e0;
    double Z = 1.0 + virial / (2.0 * dt * (double)steps * (double)n * T);
    *z_error = Z / luding_Z(phi) - 1.0;
    gj_stepper_destroy(s);
    gj_grains_destroy(g);
}

static double peak_rss_mib(void)
{
    struct rusage u;
    getrusage(RUSAGE_SELF, &u);
    return (double)u.ru_maxrss / 1024.0; /* Linux: KiB */
}

static void row(size_t n, double dt, int sweeps, const char *variant, double t_end, int gas)
{
    jet_result j;
    run_jet(n, dt, sweeps, variant, t_end, &j);
    double e_err = NAN, z_err = NAN;
    if (gas) run_gas(dt, sweeps, &e_err, &z_err);
    printf("%zu,%s,%g,%d,%d,%g,%g,%g,%g,%.0f,%.3f,%.3g,%.3f,%.0f,%.4f,%.5f,%.4f,%.4f,%.3g,%.0f,%.0f,%.1f,%.1f,%.0f,%.2e,%.4f\n", n,
           variant, dt, sweeps, passes, skin < 0.0 ? 0.0 : skin, j.margin, j.accelerate_after, t_end, j.steps, j.ms_per_step, j.grain_steps_per_s,
           j.time_per_wall_s, peak_rss_mib(), j.max_overlap, j.mean_overlap, j.max_overlap_end,
           j.max_overlap_all, j.residual, j.cold_restarts, j.mean_contacts, j.mean_sweeps, j.mean_passes,
           j.list_builds, e_err, z_err);
    fflush(stdout);
}

/* Longer steps: the correction with its accelerated stage, a margin and a
 * skin that grow with dt (the bound on its pushes is half the margin, and
 * its later rounds need the list's candidates to hold), with one row
 * without the stage for comparison; then the scene frictionless and
 * without the target at the longest dt that keeps the overlap under 1 %. */
static void longer_rows(size_t n, double t_end, int gas)
{
    const struct {
        double dt;
        int passes;
        double margin, skin, accelerate_after;
    } longer[] = {{0.02, 100, 0.3, 0.3, 0.0},  {0.02, 100, 0.3, 0.3, 10.0},
                  {0.03, 100, 0.3, 0.6, 10.0}, {0.05, 100, 0.4, 0.8, 10.0},
                  {0.06, 150, 0.5, 1.0, 10.0}};
    const size_t count = sizeof longer / sizeof longer[0];
    for (size_t i = 0; i < count; i++) {
        passes = longer[i].passes;
        margin = longer[i].margin;
        skin = longer[i].skin;
        accelerate_after = longer[i].accelerate_after;
        row(n, longer[i].dt, 10, "full", t_end, gas);
    }
    passes = 100;
    margin = 0.4;
    skin = 0.8;
    accelerate_after = 10.0;
    row(n, 0.05, 10, "frictionless", t_end, 0);
    row(n, 0.05, 10, "no_target", t_end, 0);
    margin = accelerate_after = -1.0; /* the stepper's defaults again */
}

int main(int argc, char **argv)
{
    size_t n = 0;
    double t_end = 0.0, dt = 0.0;
    int sweeps = 0, quick = 0, gas = 1;
    const char *variant = "full";
    for (int k = 1; k < argc; k++) {
        if (strcmp(argv[k], "--quick") == 0) quick = 1;
        else if (k + 1 < argc && strcmp(argv[k], "--n") == 0) n = (size_t)atof(argv[++k]);
        else if (k + 1 < argc && strcmp(argv[k], "--time") == 0) t_end = atof(argv[++k]);
        else if (k + 1 < argc && strcmp(argv[k], "--dt") == 0) dt = atof(argv[++k]);
        else if (k + 1 < argc && strcmp(argv[k], "--sweeps") == 0) sweeps = atoi(argv[++k]);
        else if (k + 1 < argc && strcmp(argv[k], "--variant") == 0) variant = argv[++k];
        else if (k + 1 < argc && strcmp(argv[k], "--passes") == 0) passes = atoi(argv[++k]);
        else if (k + 1 < argc && strcmp(argv[k], "--slop") == 0) slop = atof(argv[++k]);
        else if (k + 1 < argc && strcmp(argv[k], "--tolerance") == 0) tolerance = atof(argv[++k]);
        else if (k + 1 < argc && strcmp(argv[k], "--margin") == 0) margin = atof(argv[++k]);
        else if (k + 1 < argc && strcmp(argv[k], "--accelerate-after") == 0)
            accelerate_after = atof(argv[++k]);
        else if (k + 1 < argc && strcmp(argv[k], "--accelerate-steps") == 0)
            accelerate_steps = atof(argv[++k]);
        else if (k + 1 < argc && strcmp(argv[k], "--skin") == 0) skin = atof(argv[++k]);
        else if (strcmp(argv[k], "--no-gas") == 0) gas = 0;
        else if (strcmp(argv[k], "--profile") == 0) profile = 1;
        else if (k + 1 < argc && strcmp(argv[k], "--report-every") == 0)
            report_every = atof(argv[++k]);
        else {
            fprintf(stderr, "usage: bench_jet [--quick] [--n N] [--time T] [--dt DT] [--sweeps K] "
                            "[--passes P] [--slop S] [--skin S] [--margin M] [--tolerance T] "
                            "[--accelerate-after K] [--accelerate-steps K] [--no-gas] [--report-every T] "
                            "[--variant full|frictionless|no_target] [--profile]\n");
            return 2;
        }
    }
    puts("N,variant,dt,sweeps,passes,skin,margin,accelerate_after,time,steps,ms_per_step,grain_steps_per_s,sim_time_per_wall_s,"
         "peak_rss_mib,max_overlap_drift,mean_overlap_drift,max_overlap_end,max_overlap_all,max_residual,"
         "cold_restarts,mean_contacts,mean_sweeps,mean_passes,list_builds,gas_energy_error,gas_Z_error");
    if (n > 0 || dt > 0.0 || sweeps > 0) { /* one row */
        row(n ? n : 20000, dt > 0 ? dt : 0.02, sweeps ? sweeps : 10, variant,
            t_end > 0 ? t_end : 2.0, gas);
        return 0;
    }
    if (quick) {
        row(20000, 0.02, 10, "full", 1.0, 0);
        return 0;
    }
    /* The solve's sweeps against dt, with the stepper's correction (20
     * passes, no pair list). */
    const double dts[] = {0.04, 0.02, 0.01};
    const int sw[] = {5, 10, 20};
    passes = 20;
    skin = 0.0;
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) row(20000, dts[i], sw[j], "full", 5.0, 1);
    longer_rows(20000, 5.0, 1);
    passes = 20;
    skin = 0.0;
    row(140000, 0.01, 10, "full", 2.0, 0);
    row(140000, 0.02, 10, "full", 2.0, 0);
    longer_rows(140000, 2.0, 0);
    /* Past the column's hot start: the impact over 48 time units, at the
     * settings that kept every pair under 1 % there in every noise
     * realisation tried (doc/performance.md), with the interval report on
     * stderr. */
    passes = 100;
    margin = 0.3;
    skin = 0.6;
    accelerate_after = 10.0;
    report_every = 8.0;
    row(140000, 0.04, 10, "full", 48.0, 0);
    return 0;
}
