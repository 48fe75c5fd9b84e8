/* granjet-gas: a periodic box of hard discs, stepped by libgranjet, printing
 * its temperatures, pressure and conservation checks as CSV. A thin program
 * on the public API: placement and output here, all physics in the library. */
#include <granjet/granjet.h>

#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define PROG "granjet-gas"

static const char usage[] =
    "usage: " PROG " [options]   (CSV on stdout: t,collisions_per_grain,T_tr,T_rot,Z,\n"
    "                            max_overlap,mean_overlap,px,py,L)\n"
    "  --n N              grains (default 1000)\n"
    "  --phi PHI          packing fraction (default 0.3)\n"
    "  --p P              polydispersity: radii uniform on [1 - p/2, 1 + p/2] (default 0)\n"
    "  --eps E --mu M --beta0 B   collision rule (default 1, 0, 0: elastic and smooth)\n"
    "  --seed S           random seed (default 1)\n"
    "  --temperature T    initial T_tr = T_rot = T per grain (default 1)\n"
    "  --time T_END       simulated time (default 10)\n"
    "  --dt DT | --max-displacement F   fixed step, or F x smallest radius per step\n"
    "                     for the fastest grain (default --dt 0.01)\n"
    "  --iterations K     collision-solve sweeps (default 50)\n"
    "  --every K          print every K steps (default 100)\n"
    "T_tr = m<v^2>/2 and T_rot = I<w^2> per grain; Z = PA/(N T_tr) from the collision\n"
    "virial over each output interval; L is the angular momentum about the box origin.\n";

static int fail(const char *fmt, const char *a)
{
    fprintf(stderr, PROG ": ");
    fprintf(stderr, fmt, a);
    fprintf(stderr, "\n(try '" PROG " --help')\n");
    return 2;
}

static int number(const char *name, const char *text, double lo, double hi, double *out)
{
    char *end;
    errno = 0;
    double v = strtod(text, &end);
    if (end == text || *end != '\0' || isnan(v) || (errno == ERANGE && isinf(v))) {
        fprintf(stderr, PROG ": --%s: cannot read '%s' as a number\n", name, text);
        return 2;
    }
    if (!(v >= lo && v <= hi)) {
        fprintf(stderr, PROG ": --%s must be in [%g, %g], got %s\n", name, lo, hi, text);
        return 2;
    }
    *out = v;
    return 0;
}

/* splitmix64 + Box-Muller: the example's own seeded stream. */
static uint64_t state;
static double uniform01(void)
{
    uint64_t z = (state += UINT64_C(0x9E3779B97F4A7C15));
    z = (z ^ (z >> 30)) * UINT64_C(0xBF58476D1CE4E5B9);
    z = (z ^ (z >> 27)) * UINT64_C(0x94D049BB133111EB);
    return (double)((z ^ (z >> 31)) >> 11) / 9007199254740992.0;
}
static double gauss(void)
{
    double u = uniform01(), v = uniform01();
    return sqrt(-2.0 * log(1.0 - u)) * cos(6.283185307179586 * v);
}

int main(int argc, char **argv)
{
    double n = 1000, phi = 0.3, p = 0, eps = 1, mu = 0, beta0 = 0, seed = 1, temperature = 1;
    double t_end = 10, dt = 0.01, max_disp = 0, iterations = 50, every = 100;
    int have_dt = 0;
    struct {
        const char *name;
        double *value, lo, hi;
    } opts[] = {{"n", &n, 2, 1e8},           {"phi", &phi, 1e-6, 0.9},  {"p", &p, 0, 1.9},
                {"eps", &eps, 0, 1},         {"mu", &mu, 0, INFINITY},  {"beta0", &beta0, -1, 1},
                {"seed", &seed, 0, 9007199254740992.0},               {"temperature", &temperature, 1e-300, 1e300},
                {"time", &t_end, 0, 1e12},   {"dt", &dt, 1e-300, 1e12}, {"max-displacement", &max_disp, 1e-12, 1},
                {"iterations", &iterations, 1, 1e6}, {"every", &every, 1, 1e12}};
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
            fputs(usage, stdout);
            return 0;
        }
        if (strncmp(argv[i], "--", 2) != 0) return fail("unexpected argument '%s'", argv[i]);
        size_t k = 0, nopts = sizeof opts / sizeof opts[0];
        while (k < nopts && strcmp(argv[i] + 2, opts[k].name) != 0) k++;
        if (k == nopts) return fail("unknown option '%s'", argv[i]);
        if (i + 1 >= argc) return fail("option '%s' needs a value", argv[i]);
        if (number(opts[k].name, argv[i + 1], opts[k].lo, opts[k].hi, opts[k].value)) return 2;
        if (strcmp(opts[k].name, "dt") == 0) have_dt = 1;
        i++;
    }
    if (have_dt && max_disp > 0) return fail("give --dt or --max-displacement, not both%s", "");
    if (n != floor(n) || iterations != floor(iterations) || every != floor(every) || seed != floor(seed))
        return fail("--n, --seed, --iterations and --every take whole numbers%s", "");

    /* Radii, then a triangular lattice whose spacing sets phi. */
    size_t N = (size_t)n;
    double *x = malloc(N * sizeof *x), *y = malloc(N * sizeof *y), *vx = malloc(N * sizeof *vx),
           *vy = malloc(N * sizeof *vy), *w = malloc(N * sizeof *w), *r = malloc(N * sizeof *r);
    int rc = 0;
    gj_grains *g = NULL;
    gj_stepper *s = NULL;
    if (!x || !y || !vx || !vy || !w || !r) {
        rc = fail("out of memory for %s", "the grains");
        goto done;
    }
    state = (uint64_t)seed;
    double area = 0, rmax = 0;
    for (size_t k = 0; k < N; k++) {
        r[k] = 1.0 - p / 2 + p * uniform01();
        area += 3.141592653589793 * r[k] * r[k];
        rmax = fmax(rmax, r[k]);
    }
    size_t rows = 2 * (size_t)ceil(sqrt((double)N / (2.0 * sqrt(3.0) / 2.0 * 2.0)));
    if (rows < 2) rows = 2;
    size_t cols = (N + rows - 1) / rows;
    /* phi = area / (cols a * rows a sqrt(3)/2) */
    double a = sqrt(area / (phi * (double)cols * (double)rows * sqrt(3.0) / 2.0));
    if (a < 2.0 * rmax * (1.0 + 1e-9) || (double)cols * a < 6 * rmax || (double)rows * a * 0.866 < 6 * rmax) {
        double phi_max = area / ((double)cols * (double)rows * sqrt(3.0) / 2.0 * 4.0 * rmax * rmax);
        char msg[160];
        snprintf(msg, sizeof msg, "phi %g is too high to place %zu grains without overlap on a "
                 "lattice (at most %.3f here)", phi, N, phi_max * (1.0 - 1e-9));
        rc = fail("%s", msg);
        goto done;
    }
    double Lx = (double)cols * a, Ly = (double)rows * a * sqrt(3.0) / 2.0;
    double P[2] = {0, 0}, M = 0;
    for (size_t k = 0; k < N; k++) {
        size_t row = k / cols, col = k % cols;
        x[k] = a * ((double)col + (row % 2 ? 0.5 : 0.0));
        y[k] = a * sqrt(3.0) / 2.0 * (double)row;
        double m = r[k] * r[k];
        vx[k] = gauss() * sqrt(temperature / m);
        vy[k] = gauss() * sqrt(temperature / m);
        w[k] = gauss() * sqrt(temperature / (0.5 * m * r[k] * r[k]));
        P[0] += m * vx[k];
        P[1] += m * vy[k];
        M += m;
    }
    /* Zero total momentum, then exactly the requested temperatures. */
    double ktr = 0, krot = 0;
    for (size_t k = 0; k < N; k++) {
        double m = r[k] * r[k];
        vx[k] -= P[0] / M;
        vy[k] -= P[1] / M;
        ktr += 0.5 * m * (vx[k] * vx[k] + vy[k] * vy[k]);
        krot += 0.5 * m * r[k] * r[k] * w[k] * w[k];
    }
    double str = sqrt(temperature * (double)N / ktr), srot = sqrt(temperature * (double)N / krot);
    for (size_t k = 0; k < N; k++) {
        vx[k] *= str;
        vy[k] *= str;
        w[k] *= srot;
    }

    if (gj_grains_create(&g) != GJ_OK || gj_stepper_create(&s) != GJ_OK) {
        rc = fail("%s", "out of memory");
        goto done;
    }
    int st = gj_grains_add(g, N, x, y, vx, vy, w, r, NULL);
    const char *names[] = {"eps", "mu", "beta0", "box_x", "box_y", "sweeps", "dt", "max_displacement"};
    double values[] = {eps, mu, beta0, Lx, Ly, iterations, dt, max_disp};
    for (size_t k = 0; k < 8 && st == GJ_OK; k++) st = gj_stepper_set(s, names[k], values[k]);
    if (st != GJ_OK) {
        fprintf(stderr, PROG ": %s %s\n", gj_grains_errmsg(g), gj_stepper_errmsg(s));
        rc = 1;
        goto done;
    }
    puts("t,collisions_per_grain,T_tr,T_rot,Z,max_overlap,mean_overlap,px,py,L");
    double collisions = 0, virial = 0, T_sum = 0, interval = 0, t = 0;
    /* Summed steps fall short of t_end by rounding: stop within 1e-9 of it. */
    const double t_stop = t_end * (1.0 - 1e-9);
    size_t since = 0;
    for (;;) {
        double tr, rot, px, py, L, v;
        gj_grains_kinetic_energy(g, &tr, &rot);
        if (since == 0 || since == (size_t)every || t >= t_stop) {
            double Z = interval > 0 ? 1.0 + virial / (2.0 * interval * (double)N * (T_sum / interval)) : NAN;
            double maxo, meano;
            gj_stepper_diagnostic(s, "max_overlap", &maxo);
            gj_stepper_diagnostic(s, "mean_overlap", &meano);
            gj_grains_momentum(g, &px, &py, &L);
            printf("%.10g,%.10g,%.10g,%.10g,%.10g,%.6g,%.6g,%.6g,%.6g,%.10g\n", t, 2.0 * collisions / (double)N,
                   tr / (double)N, 2.0 * rot / (double)N, Z, maxo, meano, px, py, L);
            virial = T_sum = interval = 0;
            since = 0;
            if (t >= t_stop) break;
        }
        st = gj_stepper_advance(s, g, 1);
        if (st != GJ_OK) {
            fprintf(stderr, PROG ": %s\n", gj_stepper_errmsg(s));
            rc = 1;
            goto done;
        }
        double step_dt;
        gj_stepper_diagnostic(s, "dt", &step_dt);
        gj_stepper_diagnostic(s, "collisions", &v);
        collisions += v;
        gj_stepper_diagnostic(s, "virial", &v);
        virial += v;
        gj_grains_kinetic_energy(g, &tr, &rot);
        T_sum += tr / (double)N * step_dt;
        interval += step_dt;
        t += step_dt;
        since++;
    }
done:
    gj_stepper_destroy(s);
    gj_grains_destroy(g);
    free(x);
    free(y);
    free(vx);
    free(vy);
    free(w);
    free(r);
    return rc;
}
