/* granjet-theory: the mean-field theory of the granular jet impact from the
 * command line. Every subcommand prints CSV with a header row to stdout;
 * with no subcommand it prints a readable summary of the paper's numbers.
 * A thin program on the public API: all physics lives in libgranjet. */
#include <granjet/granjet.h>

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define PROG "granjet-theory"
#define MAX_LIST 4096
#define RAD2DEG (180.0 / 3.14159265358979323846)

static const char usage[] =
    "usage: " PROG " [SUBCOMMAND [OPTIONS]]\n"
    "\n"
    "With no subcommand: a readable summary of the theory at the paper's values.\n"
    "Subcommands print CSV with a header row. Lengths are in units of the mean\n"
    "grain radius: --lambda 2.1 means lambda = 2.1 r (2 is the dense limit).\n"
    "Lists are comma-separated; 'inf' is accepted where infinity makes sense.\n"
    "\n"
    "  pb          --lambda L[,L...] [--bins N=50]\n"
    "              -> lambda,b_lo,b_hi,P   (P: bin-averaged density of |b|)\n"
    "  pb-mc       --gap G --samples N --seed S [--pmin A=0.8 --pmax B=1.2] [--bins N=50]\n"
    "              -> b_lo,b_hi,P,P_analytic,P_polydisperse\n"
    "                 (Monte Carlo of polydisperse collisions at fixed surface gap G, radii\n"
    "                 uniform on [A, B]; P_analytic: monodisperse P(b) at\n"
    "                 lambda/2r = (A+B+G)/(A+B); P_polydisperse: the exact expectation)\n"
    "  gamma       --mu M[,M...] --eps E [--q Q=1/3] [--beta0 B=0]\n"
    "              [--energy translational|total] [--points N=201]\n"
    "              -> mu,b,gamma\n"
    "  dissipation --mu M[,M...] --eps E [--lambda L=2] [--q Q=1/3] [--beta0 B=0]\n"
    "              [--energy translational|total]\n"
    "              -> mu,D,abserr,bstar\n"
    "  euler       --chi C[,C...]\n"
    "              -> chi,theta_deg,A_euler   (ideal-fluid jet on a flat plate)\n"
    "  cone        --ab AB --chi C[,C...]\n"
    "              -> chi,psi0_deg,psi0_small_deg   (cos Psi0 = 1 - (A-B) chi)\n"
    "\n"
    "Options: --help, --version. Exit status: 0 ok, 2 bad arguments, 1 library error.\n";

/* ---- argument handling ------------------------------------------------- */

typedef struct {
    const char *name; /* without the leading "--" */
    const char *value;
} option;

typedef struct {
    option opts[16];
    int count;
} options;

static int bad_args(const char *fmt, const char *a, const char *b)
{
    fprintf(stderr, PROG ": ");
    fprintf(stderr, fmt, a, b);
    fprintf(stderr, "\n(try '" PROG " --help')\n");
    return 2;
}

/* Collects --name value / --name=value pairs; only names in `allowed`. */
static int parse_options(int argc, char **argv, const char *const *allowed, options *out)
{
    out->count = 0;
    for (int i = 0; i < argc; i++) {
        const char *arg = argv[i];
        if (strncmp(arg, "--", 2) != 0) return bad_args("unexpected argument '%s'%s", arg, "");
        const char *name = arg + 2, *eq = strchr(name, '=');
        size_t len = eq ? (size_t)(eq - name) : strlen(name);
        const char *known = NULL;
        for (const char *const *a = allowed; *a; a++)
            if (strlen(*a) == len && strncmp(*a, name, len) == 0) known = *a;
        if (known == NULL) return bad_args("unknown option '%s'%s", arg, "");
        const char *value = eq ? eq + 1 : (i + 1 < argc ? argv[++i] : NULL);
        if (value == NULL) return bad_args("option '--%s' needs a value%s", known, "");
        for (int k = 0; k < out->count; k++)
            if (strcmp(out->opts[k].name, known) == 0)
                return bad_args("option '--%s' given twice%s", known, "");
        if (out->count == (int)(sizeof out->opts / sizeof out->opts[0]))
            return bad_args("too many options%s%s", "", "");
        out->opts[out->count].name = known;
        out->opts[out->count].value = value;
        out->count++;
    }
    return 0;
}

static const char *opt(const options *o, const char *name)
{
    for (int k = 0; k < o->count; k++)
        if (strcmp(o->opts[k].name, name) == 0) return o->opts[k].value;
    return NULL;
}

static int require(const options *o, const char *name, const char **value)
{
    *value = opt(o, name);
    if (*value == NULL) return bad_args("missing required option '--%s'%s", name, "");
    return 0;
}

static int parse_number(const char *name, const char *text, double *out)
{
    char *end;
    errno = 0;
    double v = strtod(text, &end);
    if (end == text || *end != '\0' || isnan(v) || (errno == ERANGE && isinf(v)))
        return bad_args("--%s: cannot read '%s' as a number", name, text);
    *out = v;
    return 0;
}

static int parse_list(const char *name, const char *text, double *values, size_t *n)
{
    char buf[8192];
    if (strlen(text) >= sizeof buf) return bad_args("--%s: list too long%s", name, "");
    strcpy(buf, text);
    *n = 0;
    /* Split by hand: strtok would silently skip empty items ("2,,3"). */
    for (char *tok = buf;; ) {
        char *comma = strchr(tok, ',');
        if (comma) *comma = '\0';
        if (*tok == '\0') return bad_args("--%s: empty item in '%s'", name, text);
        if (*n == MAX_LIST) return bad_args("--%s: more than 4096 values%s", name, "");
        if (parse_number(name, tok, &values[*n]) != 0) return 2;
        (*n)++;
        if (!comma) break;
        tok = comma + 1;
    }
    if (*n == 0) return bad_args("--%s: empty list%s", name, "");
    return 0;
}

static int parse_count(const char *name, const char *text, double lo, double hi, unsigned long long *out)
{
    double v;
    if (parse_number(name, text, &v) != 0) return 2;
    if (!(v >= lo && v <= hi) || v != floor(v)) {
        char range[64];
        snprintf(range, sizeof range, "an integer in [%.0f, %.0f]", lo, hi);
        return bad_args("--%s must be %s", name, range);
    }
    *out = (unsigned long long)v;
    return 0;
}

static int lib_error(const char *what, int status, const char *message)
{
    fprintf(stderr, PROG ": %s: %s (%s)\n", what, message && *message ? message : gj_strerror(status),
            gj_strerror(status));
    return status == GJ_ERR_INVALID || status == GJ_ERR_PARSE ? 2 : 1;
}

/* Sets a handle parameter from an option's text; the library validates and
 * words the error. */
#define SET_FROM_OPTION(kind, handle, opts, name)                                   \
    do {                                                                            \
        const char *text_ = opt((opts), (name));                                    \
        if (text_ != NULL) {                                                        \
            int st_ = gj_##kind##_set_text((handle), (name), text_);                \
            if (st_ != GJ_OK) {                                                     \
                fprintf(stderr, PROG ": --%s: %s\n", (name), gj_##kind##_errmsg(handle)); \
                gj_##kind##_destroy(handle);                                        \
                return 2;                                                           \
            }                                                                       \
        }                                                                           \
    } while (0)

/* ---- subcommands -------------------------------------------------------- */

static double values[MAX_LIST];

static int cmd_pb(int argc, char **argv)
{
    static const char *const allowed[] = {"lambda", "bins", NULL};
    options o;
    const char *text;
    size_t n;
    unsigned long long bins = 50;
    if (parse_options(argc, argv, allowed, &o) || require(&o, "lambda", &text) ||
        parse_list("lambda", text, values, &n))
        return 2;
    if (opt(&o, "bins") && parse_count("bins", opt(&o, "bins"), 1, 1e6, &bins)) return 2;
    gj_pb *pb;
    if (gj_pb_create(&pb) != GJ_OK) return lib_error("pb", GJ_ERR_NOMEM, NULL);
    double *dens = malloc(bins * sizeof *dens);
    if (dens == NULL) {
        gj_pb_destroy(pb);
        return lib_error("pb", GJ_ERR_NOMEM, NULL);
    }
    int rc = 0;
    for (size_t i = 0; i < n && rc == 0; i++) {
        int st = gj_pb_set(pb, "lambda", values[i]);
        if (st != GJ_OK) {
            fprintf(stderr, PROG ": --lambda: %s\n", gj_pb_errmsg(pb));
            rc = 2;
        }
    }
    if (rc == 0) puts("lambda,b_lo,b_hi,P");
    for (size_t i = 0; i < n && rc == 0; i++) {
        int st = gj_pb_set(pb, "lambda", values[i]);
        if (st == GJ_OK) st = gj_pb_histogram(pb, bins, dens);
        if (st != GJ_OK) {
            rc = lib_error("pb", st, gj_pb_errmsg(pb));
            break;
        }
        for (size_t k = 0; k < bins; k++)
            printf("%.17g,%.17g,%.17g,%.17g\n", values[i], (double)k / (double)bins,
                   (double)(k + 1) / (double)bins, dens[k]);
    }
    free(dens);
    gj_pb_destroy(pb);
    return rc;
}

static int cmd_pb_mc(int argc, char **argv)
{
    static const char *const allowed[] = {"gap", "samples", "seed", "pmin", "pmax", "bins", NULL};
    options o;
    const char *gap, *samples, *seed;
    unsigned long long nsamples, seed_value, bins = 50;
    if (parse_options(argc, argv, allowed, &o) || require(&o, "gap", &gap) ||
        require(&o, "samples", &samples) || require(&o, "seed", &seed))
        return 2;
    if (parse_count("samples", samples, 1, 1e12, &nsamples) ||
        parse_count("seed", seed, 0, 9007199254740992.0, &seed_value))
        return 2;
    if (opt(&o, "bins") && parse_count("bins", opt(&o, "bins"), 1, 1e6, &bins)) return 2;
    gj_pb *pb;
    if (gj_pb_create(&pb) != GJ_OK) return lib_error("pb-mc", GJ_ERR_NOMEM, NULL);
    /* The library names its own parameters; say which option was wrong. */
    static const char *const option_of[][2] = {{"gap", "gap"}, {"pmin", "r_min"}, {"pmax", "r_max"}};
    int st = GJ_OK;
    for (size_t i = 0; i < 3 && st == GJ_OK; i++) {
        const char *text = i == 0 ? gap : opt(&o, option_of[i][0]);
        if (text == NULL) continue;
        st = gj_pb_set_text(pb, option_of[i][1], text);
        if (st != GJ_OK) {
            fprintf(stderr, PROG ": --%s: %s\n", option_of[i][0], gj_pb_errmsg(pb));
            gj_pb_destroy(pb);
            return 2;
        }
    }
    double r_min = 0, r_max = 0, g = 0;
    if (st == GJ_OK) {
        gj_pb_get(pb, "r_min", &r_min);
        gj_pb_get(pb, "r_max", &r_max);
        gj_pb_get(pb, "gap", &g);
        if (r_min > r_max) {
            fprintf(stderr, PROG ": --pmin (%g) must not exceed --pmax (%g)\n", r_min, r_max);
            gj_pb_destroy(pb);
            return 2;
        }
        /* The monodisperse comparison: grains of the mean radius at the same gap. */
        double s = r_min + r_max;
        st = gj_pb_set(pb, "lambda", isinf(g) ? INFINITY : 2.0 * (s + g) / s);
    }
    if (st != GJ_OK) {
        fprintf(stderr, PROG ": %s\n", gj_pb_errmsg(pb));
        gj_pb_destroy(pb);
        return 2;
    }
    uint64_t *counts = malloc(bins * sizeof *counts);
    if (counts == NULL) {
        gj_pb_destroy(pb);
        return lib_error("pb-mc", GJ_ERR_NOMEM, NULL);
    }
    st = gj_pb_sample(pb, seed_value, nsamples, bins, counts);
    int rc = 0;
    if (st != GJ_OK) rc = lib_error("pb-mc", st, gj_pb_errmsg(pb));
    if (rc == 0) puts("b_lo,b_hi,P,P_analytic,P_polydisperse");
    for (size_t k = 0; k < bins && rc == 0; k++) {
        double lo = (double)k / (double)bins, hi = (double)(k + 1) / (double)bins;
        double mono, poly;
        st = gj_pb_bin(pb, lo, hi, &mono);
        if (st == GJ_OK) st = gj_pb_bin_polydisperse(pb, lo, hi, &poly, NULL);
        if (st != GJ_OK) {
            rc = lib_error("pb-mc", st, gj_pb_errmsg(pb));
            break;
        }
        double w = hi - lo;
        printf("%.17g,%.17g,%.17g,%.17g,%.17g\n", lo, hi, (double)counts[k] / ((double)nsamples * w),
               mono / w, poly / w);
    }
    free(counts);
    gj_pb_destroy(pb);
    return rc;
}

/* Shared by gamma and dissipation: a handle configured from the options. */
static int dissipation_from_options(const options *o, gj_dissipation **out)
{
    gj_dissipation *d;
    const char *eps;
    if (require(o, "eps", &eps)) return 2;
    if (gj_dissipation_create(&d) != GJ_OK) return lib_error("dissipation", GJ_ERR_NOMEM, NULL);
    static const char *const names[] = {"eps", "lambda", "q", "beta0", "energy"};
    for (size_t i = 0; i < sizeof names / sizeof names[0]; i++)
        SET_FROM_OPTION(dissipation, d, o, names[i]);
    *out = d;
    return 0;
}

static int cmd_gamma(int argc, char **argv)
{
    static const char *const allowed[] = {"mu", "eps", "q", "beta0", "energy", "points", NULL};
    options o;
    const char *mu_text;
    size_t n;
    unsigned long long points = 201;
    if (parse_options(argc, argv, allowed, &o) || require(&o, "mu", &mu_text) ||
        parse_list("mu", mu_text, values, &n))
        return 2;
    if (opt(&o, "points") && parse_count("points", opt(&o, "points"), 2, 1e7, &points)) return 2;
    gj_dissipation *d;
    int rc = dissipation_from_options(&o, &d);
    if (rc) return rc;
    double *b = malloc(points * sizeof *b), *g = malloc(points * sizeof *g);
    if (b == NULL || g == NULL) rc = lib_error("gamma", GJ_ERR_NOMEM, NULL);
    for (size_t k = 0; rc == 0 && k < points; k++) b[k] = (double)k / (double)(points - 1);
    for (size_t i = 0; i < n && rc == 0; i++) {
        double bstar;
        int st = gj_dissipation_bstar(d, values[i], &bstar);
        if (st != GJ_OK) rc = lib_error("--mu", st, gj_dissipation_errmsg(d));
    }
    if (rc == 0) puts("mu,b,gamma");
    for (size_t i = 0; i < n && rc == 0; i++) {
        int st = gj_dissipation_gamma_array(d, values[i], points, b, g);
        if (st != GJ_OK) {
            rc = lib_error("gamma", st, gj_dissipation_errmsg(d));
            break;
        }
        for (size_t k = 0; k < points; k++) printf("%.17g,%.17g,%.17g\n", values[i], b[k], g[k]);
    }
    free(b);
    free(g);
    gj_dissipation_destroy(d);
    return rc;
}

static int cmd_dissipation(int argc, char **argv)
{
    static const char *const allowed[] = {"mu", "eps", "lambda", "q", "beta0", "energy", NULL};
    options o;
    const char *mu_text;
    size_t n;
    if (parse_options(argc, argv, allowed, &o) || require(&o, "mu", &mu_text) ||
        parse_list("mu", mu_text, values, &n))
        return 2;
    gj_dissipation *d;
    int rc = dissipation_from_options(&o, &d);
    if (rc) return rc;
    static double D[MAX_LIST], err[MAX_LIST], bstar[MAX_LIST];
    int st = gj_dissipation_integral_array(d, n, values, D, err, bstar);
    if (st != GJ_OK) {
        rc = lib_error("--mu", st, gj_dissipation_errmsg(d));
    } else {
        puts("mu,D,abserr,bstar");
        for (size_t i = 0; i < n; i++)
            printf("%.17g,%.17g,%.3g,%.17g\n", values[i], D[i], err[i], bstar[i]);
    }
    gj_dissipation_destroy(d);
    return rc;
}

static int cmd_euler(int argc, char **argv)
{
    static const char *const allowed[] = {"chi", NULL};
    options o;
    const char *text;
    size_t n;
    if (parse_options(argc, argv, allowed, &o) || require(&o, "chi", &text) ||
        parse_list("chi", text, values, &n))
        return 2;
    gj_euler *e;
    if (gj_euler_create(&e) != GJ_OK) return lib_error("euler", GJ_ERR_NOMEM, NULL);
    static double theta[MAX_LIST], a[MAX_LIST];
    int rc = 0, st = gj_euler_eval(e, n, values, theta, a);
    if (st != GJ_OK) {
        rc = lib_error("--chi", st, gj_euler_errmsg(e));
    } else {
        puts("chi,theta_deg,A_euler");
        for (size_t i = 0; i < n; i++) printf("%.17g,%.17g,%.17g\n", values[i], theta[i] * RAD2DEG, a[i]);
    }
    gj_euler_destroy(e);
    return rc;
}

static int cmd_cone(int argc, char **argv)
{
    static const char *const allowed[] = {"ab", "chi", NULL};
    options o;
    const char *ab_text, *chi_text;
    size_t n;
    double ab;
    if (parse_options(argc, argv, allowed, &o) || require(&o, "ab", &ab_text) ||
        require(&o, "chi", &chi_text) || parse_number("ab", ab_text, &ab) ||
        parse_list("chi", chi_text, values, &n))
        return 2;
    gj_cone *c;
    if (gj_cone_create(&c) != GJ_OK) return lib_error("cone", GJ_ERR_NOMEM, NULL);
    static double psi[MAX_LIST], psi_small[MAX_LIST];
    int rc = 0;
    for (size_t i = 0; i < n && rc == 0; i++) {
        int st = gj_cone_psi0_from_ab(c, ab, values[i], &psi[i]);
        if (st == GJ_OK) st = gj_cone_psi0_from_ab_small(c, ab, values[i], &psi_small[i]);
        if (st != GJ_OK) rc = lib_error("cone", st, gj_cone_errmsg(c));
    }
    if (rc == 0) {
        puts("chi,psi0_deg,psi0_small_deg");
        for (size_t i = 0; i < n; i++)
            printf("%.17g,%.17g,%.17g\n", values[i], psi[i] * RAD2DEG, psi_small[i] * RAD2DEG);
    }
    gj_cone_destroy(c);
    return rc;
}

/* ---- the default summary ------------------------------------------------ */

static int summary(void)
{
    gj_pb *pb = NULL;
    gj_dissipation *d = NULL;
    gj_euler *e = NULL;
    gj_cone *c = NULL;
    int st = gj_pb_create(&pb);
    if (st == GJ_OK) st = gj_dissipation_create(&d);
    if (st == GJ_OK) st = gj_euler_create(&e);
    if (st == GJ_OK) st = gj_cone_create(&c);
    if (st != GJ_OK) return lib_error("summary", st, NULL);

    printf("libgranjet %s: mean-field theory of the dense granular jet impact\n", gj_version_string());
    printf("(Guttenberg, 'Microscopic dissipation in a cohesionless granular jet impact';\n"
           " corrections in doc/theory.md). Discs, eps = 0.9, lengths in mean radii.\n\n");

    printf("Collision parameters P(b), dense limit lambda = 2r: P(b) = 2/(pi sqrt(1-b^2))\n");
    const double lambdas[] = {2.0, 2.1, 3.0, INFINITY};
    printf("  lambda/r   P(b<0.5)   P(b>0.9)\n");
    for (int i = 0; i < 4 && st == GJ_OK; i++) {
        double lo, hi;
        st = gj_pb_set(pb, "lambda", lambdas[i]);
        if (st == GJ_OK) st = gj_pb_bin(pb, 0.0, 0.5, &lo);
        if (st == GJ_OK) st = gj_pb_bin(pb, 0.9, 1.0, &hi);
        if (st == GJ_OK) printf("  %8g   %8.5f   %8.5f\n", lambdas[i], lo, hi);
    }
    enum { MC_BINS = 20 };
    uint64_t counts[MC_BINS];
    const double nmc = 2e6;
    st = st ? st : gj_pb_set(pb, "gap", 0.1);
    st = st ? st : gj_pb_set(pb, "lambda", 2.1);
    st = st ? st : gj_pb_sample(pb, 1, (uint64_t)nmc, MC_BINS, counts);
    double chi2_mono = 0, chi2_poly = 0;
    for (int k = 0; k < MC_BINS && st == GJ_OK; k++) {
        double lo = k / (double)MC_BINS, hi = (k + 1) / (double)MC_BINS, mono, poly;
        st = gj_pb_bin(pb, lo, hi, &mono);
        st = st ? st : gj_pb_bin_polydisperse(pb, lo, hi, &poly, NULL);
        double c = (double)counts[k];
        chi2_mono += (c - nmc * mono) * (c - nmc * mono) / (nmc * mono);
        chi2_poly += (c - nmc * poly) * (c - nmc * poly) / (nmc * poly);
    }
    if (st == GJ_OK)
        printf("  Monte Carlo of 2e6 polydisperse collisions (radii 0.8-1.2, gap 0.1r), 20 bins:\n"
               "  chi-squared %.1f against the monodisperse P(b) at 2.1r, %.1f against the exact\n"
               "  polydisperse expectation (19 dof: ~19 +- 6 means indistinguishable)\n\n",
               chi2_mono, chi2_poly);

    printf("Dissipation D(mu) = integral P(b) gamma(b), dense limit (paper Fig. 7 theory)\n");
    printf("  %8s  %10s  %10s  %8s\n", "mu", "D", "D (spin)", "b*");
    const double mus[] = {0, 0.01, 0.1, 0.2, 0.5, 1, 10, INFINITY};
    for (int i = 0; i < 8 && st == GJ_OK; i++) {
        double D, Dt, bstar;
        st = gj_dissipation_set(d, "energy", GJ_ENERGY_TRANSLATIONAL);
        st = st ? st : gj_dissipation_integral(d, mus[i], &D, NULL, &bstar);
        st = st ? st : gj_dissipation_set(d, "energy", GJ_ENERGY_TOTAL);
        st = st ? st : gj_dissipation_integral(d, mus[i], &Dt, NULL, NULL);
        if (st == GJ_OK) printf("  %8g  %10.6f  %10.6f  %8.5f\n", mus[i], D, Dt, bstar);
    }
    printf("  D(0) = (1-eps^2)/2 = 0.095; D(inf) = 0.095 + 5/18; 'D (spin)' counts rotation as kept\n\n");

    double theta, a_euler, psi, psi_small;
    st = st ? st : gj_euler_theta(e, 0.5, &theta);
    st = st ? st : gj_euler_a(e, 0.5, &a_euler);
    st = st ? st : gj_cone_psi0_from_ab(c, 0.35, 0.5, &psi);
    st = st ? st : gj_cone_psi0_from_ab_small(c, 0.35, 0.5, &psi_small);
    if (st == GJ_OK) {
        printf("Cone angle at chi = D_t/D_j = 0.5\n");
        printf("  ideal fluid (2D Euler, flat plate): theta = %.3f deg, A_Euler = %.4f\n",
               theta * RAD2DEG, a_euler);
        printf("  paper's granular line A-B = 0.35:   Psi0 = %.2f deg (small-chi form %.2f deg)\n",
               psi * RAD2DEG, psi_small * RAD2DEG);
        printf("\nMore: " PROG " --help\n");
    }
    gj_cone_destroy(c);
    gj_euler_destroy(e);
    gj_dissipation_destroy(d);
    gj_pb_destroy(pb);
    return st == GJ_OK ? 0 : lib_error("summary", st, NULL);
}

int main(int argc, char **argv)
{
    if (argc < 2) return summary();
    const char *cmd = argv[1];
    if (strcmp(cmd, "--help") == 0 || strcmp(cmd, "-h") == 0 || strcmp(cmd, "help") == 0) {
        fputs(usage, stdout);
        return 0;
    }
    if (strcmp(cmd, "--version") == 0) {
        printf(PROG " (libgranjet %s)\n", gj_version_string());
        return 0;
    }
    for (int i = 2; i < argc; i++)
        if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
            fputs(usage, stdout);
            return 0;
        }
    static const struct {
        const char *name;
        int (*run)(int, char **);
    } commands[] = {{"pb", cmd_pb},       {"pb-mc", cmd_pb_mc}, {"gamma", cmd_gamma},
                    {"dissipation", cmd_dissipation}, {"euler", cmd_euler}, {"cone", cmd_cone}};
    for (size_t i = 0; i < sizeof commands / sizeof commands[0]; i++)
        if (strcmp(cmd, commands[i].name) == 0) return commands[i].run(argc - 2, argv + 2);
    return bad_args("unknown subcommand '%s'%s", cmd, "");
}
