/* granjet-jet: the main job. A dense jet of hard discs hits a target; the
 * program runs it until the outflow is steady (decided from the data), then
 * measures the cone angle Psi0 and A - B over time windows, the time-averaged
 * fields and the deadzone around the target, C(r) of the incoming jet and the
 * histogram of collision parameters, and writes them with a summary.
 *
 * A thin program on the public API: scene layout, the steady-state rule and
 * the output here, all physics and every estimator in the library. cairo
 * (optional, examples only) draws the pictures. doc/jet.md, "The main job". */
#define _POSIX_C_SOURCE 200809L /* isatty, mkdir, clock_gettime under c_std=c11 */
#include <granjet/granjet.h>

#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>
#ifdef GJ_HAVE_CAIRO
#include <cairo.h>
#ifdef GJ_HAVE_FONTCONFIG
#include <fontconfig/fontconfig.h>
#endif
#endif

#define PROG "granjet-jet"
#define PI 3.14159265358979323846
#define DEG (180.0 / PI)

static const char usage[] =
    "usage: " PROG " [options]\n"
    "A jet of D_j grain diameters hits a target of width chi D_j; runs until the outflow\n"
    "is steady, then measures the cone angle Psi0 and A - B over time windows.\n"
    "Lengths in mean grain radii (diameter 2) unless said; times in time units\n"
    "(radius / speed unit) unless said in D_j/U0 (the time the jet takes to travel D_j).\n"
    "\n"
    "Scene:\n"
    "  --dj D            jet width in grain diameters (default 40; >= 8)\n"
    "  --chi C           target width / jet width (default 0.5; (0, 10])\n"
    "  --target SHAPE    square | rectangle | disc (default square; the disc's diameter\n"
    "                    and the rectangle's width are chi D_j)\n"
    "  --aspect A        rectangle height / width (default 0.25)\n"
    "  --rule RULE       stick | slip | frictional (default stick)\n"
    "  --eps-t E --mu-t M   restitution and friction of a frictional target (0.9, 0.5)\n"
    "  --mu M            grain friction (default 0.5; inf: always stick)\n"
    "  --eps E           grain restitution (default 0.9)\n"
    "  --beta0 B         tangential restitution of sticking contacts (default 0)\n"
    "  --p P             polydispersity: radii uniform on [1 - p/2, 1 + p/2] (default 0.4)\n"
    "  --phi PHI         packing fraction of the jet (default 0.82)\n"
    "  --u0 U            jet speed (default 1)\n"
    "  --seed S          seed of the jet (integer, default 1)\n"
    "  --upstream U      free jet from the nozzle's exit to the target's face, in D_j\n"
    "                    (default 2.5)\n"
    "  --nozzle N        nozzle length in D_j (default 0.25): grains in it fly at (0, -U0)\n"
    "                    exactly, so the jet leaves it undisturbed (doc/jet.md)\n"
    "  --threads N       1 only: the library is single-threaded for now (threads come later)\n"
    "Accuracy:\n"
    "  --dt DT           timestep (default 0.04 / U0)\n"
    "  --sweeps K        collision-solve sweeps per phase (default 10)\n"
    "  --tolerance T     relative impulse change that ends the solve (default 1e-3)\n"
    "  --passes K        position-correction passes (default 20)\n"
    ""
    "Measurement:\n"
    "  --cut S           the cone takes grains at least S D_j past the target (default 1:\n"
    "                    the paper's 200 radii at its D_j = 200 radii); chi >= 2: S D_j\n"
    "                    beside the target's edge instead (lateral outflow)\n"
    "  --windows N       measurement windows (default 4; >= 2)\n"
    "  --window W        length of each window in D_j/U0 (default 0.5)\n"
    "  --frame-every K   steps between measured frames (default: 0.5 radii of jet travel)\n"
    "  --max-time T      give up if not steady after T D_j/U0 (default 30)\n"
    "Output:\n"
    "  --out DIR         output directory, created if missing (default results)\n"
    "  --vtk-every K     also write VTK files for ParaView: the grains every K steps from\n"
    "                    step 0 (snapshot_<step>.vtp, listed with their times in jet.pvd,\n"
    "                    valid after every snapshot) and, like fields.csv once steady, the\n"
    "                    time-averaged fields (fields.vti); default 0: none (doc/output.md)\n"
    "  --quiet           no progress on stderr\n"
    "  --help            this text\n"
    "\n"
    "Steady state (from the data, no fixed step count): the run is cut into probe windows\n"
    "of the measurement length, each split into 4 quarters with a Psi0 each. The flow is\n"
    "steady at the end of probe window k when (1) every quarter of windows k-1 and k had\n"
    "grains past the cut, (2) |Psi0_k - Psi0_k-1| <= 2 sqrt(se_k^2 + se_k-1^2), se being\n"
    "the standard error of a window's Psi0 from its quarters, and (3) the mean number of\n"
    "grains in the domain changed by at most 2 %. Then --windows windows give Psi0 and\n"
    "A - B = (1 - cos Psi0)/chi as mean +- sample standard deviation.\n"
    "\n"
    "Writes DIR/results.json (parameters, version, seed, results), fields.csv,\n"
    "profile_transverse.csv, profile_longitudinal.csv, cone_windows.csv, steady.csv,\n"
    "corr.csv, bhist.csv and, when built with cairo, snapshot.png and l1_map.png\n"
    "(with --vtk-every also jet.pvd, snapshot_*.vtp and fields.vti).\n"
    "Exit status: 0 done, 2 bad arguments (nothing run), 1 failure at run time (library\n"
    "error, or no steady state before --max-time).\n";

/* ------------------------------------------------------------------------ */
/* Options                                                                   */

static const char *const shape_names[] = {"square", "rectangle", "disc", NULL};
static const char *const rule_names[] = {"slip", "stick", "frictional", NULL}; /* GJ_RULE_* */

typedef struct {
    double dj, chi, aspect, eps_t, mu_t, mu, eps, beta0, p, phi, u0, seed, threads;
    double dt, sweeps, tolerance, passes, cut, nozzle, up, windows, window, frame_every, max_time;
    double vtk_every;
    int shape, rule, quiet, dt_given, frame_every_given;
    const char *out;
} options;

enum { OPT_REAL, OPT_INT, OPT_CHOICE, OPT_STRING, OPT_FLAG };

typedef struct {
    const char *name;
    int kind;
    double *value, lo, hi;
    int lo_open;
    const char *const *choices;
    int *index;
    const char **text;
} option_spec;

static int bad(const char *flag, const char *what)
{
    fprintf(stderr, PROG ": %s%s%s\n(try '" PROG " --help')\n", flag ? flag : "",
            flag ? ": " : "", what);
    return 2;
}

static int parse_value(const option_spec *o, const char *flag, const char *text)
{
    char msg[256];
    if (o->kind == OPT_STRING) {
        if (*text == '\0') return bad(flag, "needs a non-empty value");
        *o->text = text;
        return 0;
    }
    if (o->kind == OPT_CHOICE) {
        for (int k = 0; o->choices[k]; k++)
            if (strcmp(text, o->choices[k]) == 0) {
                *o->index = k;
                return 0;
            }
        size_t len = (size_t)snprintf(msg, sizeof msg, "unknown value '%s'; choose one of", text);
        for (int k = 0; o->choices[k] && len < sizeof msg; k++)
            len += (size_t)snprintf(msg + len, sizeof msg - len, " %s", o->choices[k]);
        return bad(flag, msg);
    }
    char *end;
    errno = 0;
    double v = strtod(text, &end);
    if (end == text || *end != '\0' || isnan(v) || (errno == ERANGE && fabs(v) > 1.0)) {
        snprintf(msg, sizeof msg, "cannot read '%s' as a number", text);
        return bad(flag, msg);
    }
    int below = o->lo_open ? !(v > o->lo) : !(v >= o->lo);
    if (below || !(v <= o->hi)) {
        snprintf(msg, sizeof msg, "must be in %s%g, %g], got %s", o->lo_open ? "(" : "[", o->lo,
                 o->hi, text);
        return bad(flag, msg);
    }
    if (o->kind == OPT_INT && v != floor(v)) {
        snprintf(msg, sizeof msg, "takes a whole number, got %s", text);
        return bad(flag, msg);
    }
    *o->value = v;
    return 0;
}

/* Parses argv into *o; returns 0, 2 (message printed) or -1 for --help. */
static int parse_args(int argc, char **argv, options *o)
{
    double quiet = 0;
    const option_spec spec[] = {
        {"dj", OPT_REAL, &o->dj, 8, 1e5, 0, NULL, NULL, NULL},
        {"chi", OPT_REAL, &o->chi, 0, 10, 1, NULL, NULL, NULL},
        {"target", OPT_CHOICE, NULL, 0, 0, 0, shape_names, &o->shape, NULL},
        {"aspect", OPT_REAL, &o->aspect, 0, 100, 1, NULL, NULL, NULL},
        {"rule", OPT_CHOICE, NULL, 0, 0, 0, rule_names, &o->rule, NULL},
        {"eps-t", OPT_REAL, &o->eps_t, 0, 1, 0, NULL, NULL, NULL},
        {"mu-t", OPT_REAL, &o->mu_t, 0, INFINITY, 0, NULL, NULL, NULL},
        {"mu", OPT_REAL, &o->mu, 0, INFINITY, 0, NULL, NULL, NULL},
        {"eps", OPT_REAL, &o->eps, 0, 1, 0, NULL, NULL, NULL},
        {"beta0", OPT_REAL, &o->beta0, -1, 1, 0, NULL, NULL, NULL},
        {"p", OPT_REAL, &o->p, 0, 1.9, 0, NULL, NULL, NULL},
        {"phi", OPT_REAL, &o->phi, 0, 0.9, 1, NULL, NULL, NULL},
        {"u0", OPT_REAL, &o->u0, 0, 1e6, 1, NULL, NULL, NULL},
        {"seed", OPT_INT, &o->seed, 0, 9007199254740991.0, 0, NULL, NULL, NULL},
        {"threads", OPT_INT, &o->threads, 1, 4096, 0, NULL, NULL, NULL},
        {"dt", OPT_REAL, &o->dt, 0, 1e3, 1, NULL, NULL, NULL},
        {"sweeps", OPT_INT, &o->sweeps, 1, 1e6, 0, NULL, NULL, NULL},
        {"tolerance", OPT_REAL, &o->tolerance, 0, 1, 0, NULL, NULL, NULL},
        {"passes", OPT_INT, &o->passes, 0, 1e6, 0, NULL, NULL, NULL},
        {"nozzle", OPT_REAL, &o->nozzle, 0, 100, 1, NULL, NULL, NULL},
        {"upstream", OPT_REAL, &o->up, 0, 100, 1, NULL, NULL, NULL},
        {"cut", OPT_REAL, &o->cut, 0, 100, 1, NULL, NULL, NULL},
        {"windows", OPT_INT, &o->windows, 2, 1000, 0, NULL, NULL, NULL},
        {"window", OPT_REAL, &o->window, 0, 1e4, 1, NULL, NULL, NULL},
        {"frame-every", OPT_INT, &o->frame_every, 1, 1e9, 0, NULL, NULL, NULL},
        {"max-time", OPT_REAL, &o->max_time, 0, 1e6, 1, NULL, NULL, NULL},
        {"out", OPT_STRING, NULL, 0, 0, 0, NULL, NULL, &o->out},
        {"vtk-every", OPT_INT, &o->vtk_every, 0, 1e9, 0, NULL, NULL, NULL},
        {"quiet", OPT_FLAG, &quiet, 0, 0, 0, NULL, NULL, NULL},
    };
    const size_t nspec = sizeof spec / sizeof spec[0];
    for (int i = 1; i < argc; i++) {
        const char *arg = argv[i];
        if (strcmp(arg, "--help") == 0 || strcmp(arg, "-h") == 0) return -1;
        if (strncmp(arg, "--", 2) != 0) {
            char msg[128];
            snprintf(msg, sizeof msg, "unexpected argument '%.80s'", arg);
            return bad(NULL, msg);
        }
        /* --name value or --name=value */
        char flag[64];
        const char *eq = strchr(arg, '=');
        size_t len = eq ? (size_t)(eq - arg) : strlen(arg);
        if (len >= sizeof flag) len = sizeof flag - 1;
        memcpy(flag, arg, len);
        flag[len] = '\0';
        size_t k = 0;
        while (k < nspec && strcmp(flag + 2, spec[k].name) != 0) k++;
        if (k == nspec) return bad(flag, "unknown option");
        if (spec[k].kind == OPT_FLAG) {
            if (eq) return bad(flag, "takes no value");
            *spec[k].value = 1;
            continue;
        }
        const char *text = eq ? eq + 1 : NULL;
        if (!text) {
            if (i + 1 >= argc) return bad(flag, "needs a value");
            text = argv[++i];
        }
        if (parse_value(&spec[k], flag, text)) return 2;
        if (strcmp(spec[k].name, "dt") == 0) o->dt_given = 1;
        if (strcmp(spec[k].name, "frame-every") == 0) o->frame_every_given = 1;
    }
    o->quiet = quiet != 0;
    if (o->threads > 1)
        return bad("--threads", "the library is single-threaded for now (threads come later); "
                                "use --threads 1");
    if (o->rule != GJ_RULE_FRICTIONAL && (o->eps_t != 0.9 || o->mu_t != 0.5))
        return bad("--eps-t/--mu-t", "only apply to --rule frictional");
    if (o->shape != 1 && o->aspect != 0.25) return bad("--aspect", "only applies to --target rectangle");
    return 0;
}

/* ------------------------------------------------------------------------ */
/* Scene layout                                                              */

/* Every length the run needs, derived from D_j, chi and the target; the
 * domain is sized so that the cone measurement fits (doc/jet.md). */
typedef struct {
    double dj;        /* jet width D_j (radii) */
    double dt_width;  /* target width D_t = chi D_j */
    double hx, hy;    /* target half-extents */
    double top;       /* y of the target's upstream face (target centred at the origin) */
    double up;        /* nozzle exit above the face */
    double nozzle;    /* nozzle length: grains enter at its top, leave it at its exit */
    double y_exit;    /* the nozzle's exit */
    double y_inject;
    double xmin, xmax, ymin, ymax; /* outflow deletion */
    double cut_s, depth, cut_y, cut_dx;
    int lateral;
    double fx0, fx1, fy0, fy1; /* field grid */
    int fnx, fny;
    double cx0, cx1, cy0, cy1, r_max; /* corr region upstream */
    double rmax_grain;
} scene;

static void layout(const options *o, scene *s)
{
    memset(s, 0, sizeof *s);
    s->dj = 2.0 * o->dj;
    s->dt_width = o->chi * s->dj;
    s->hx = s->dt_width / 2;
    s->hy = o->shape == 1 ? o->aspect * s->dt_width / 2 : s->dt_width / 2;
    s->top = s->hy;
    s->rmax_grain = 1.0 + o->p / 2;
    s->lateral = o->chi >= 2.0; /* PHYSICS.md: for chi >= 2 the outflow stays beside the target */
    s->cut_s = o->cut * s->dj;
    /* The band past the cut where the cone is measured before the grains are
     * deleted: half a jet width (at least 20 radii) of outgoing sheet. */
    s->depth = fmax(0.5 * s->dj, 20.0);
    s->up = o->up * s->dj;
    s->nozzle = o->nozzle * s->dj;
    s->y_exit = s->top + s->up;
    s->y_inject = s->y_exit + s->nozzle;
    s->ymax = s->y_inject + 0.25 * s->dj;
    double L = s->cut_s + s->depth;
    if (!s->lateral) {
        s->cut_y = -s->hy - s->cut_s;
        s->cut_dx = s->hx + s->cut_s; /* unused in downstream mode */
        s->ymin = -s->hy - L;
        /* room for a sheet leaving at up to 75 degrees from the axis */
        s->xmax = fmax(s->hx, s->dj / 2) + (s->hy + L) * tan(75.0 / DEG) + 10.0;
    } else {
        s->cut_dx = s->hx + s->cut_s;
        s->cut_y = -s->hy - s->cut_s;
        s->xmax = s->hx + L;
        s->ymin = -s->hy - L;
    }
    s->xmin = -s->xmax;
    /* Field grid: cells of one grain diameter around the target, from half a
     * target width below its face to a jet width (or D_t) above it. */
    double cell = 2.0;
    double xf = ceil((fmax(s->dj / 2, s->hx) + 0.25 * s->dj) / cell) * cell;
    s->fx0 = -xf;
    s->fx1 = xf;
    s->fy0 = floor((s->top - s->hy - 0.5 * s->dt_width) / cell) * cell;
    s->fy1 = ceil((s->top + fmax(s->dj, s->dt_width)) / cell) * cell;
    s->fnx = (int)lround((s->fx1 - s->fx0) / cell);
    s->fny = (int)lround((s->fy1 - s->fy0) / cell);
    /* C(r) in the incoming jet: the upper half of the upstream column, away
     * from its rough sides (PHYSICS.md asks for >= 400 radii up at the
     * paper's scale; here as far up as the domain goes). */
    s->cx0 = -s->dj / 2 + 2.0;
    s->cx1 = s->dj / 2 - 2.0;
    s->cy1 = s->y_exit - 2.0;
    s->cy0 = s->y_exit - 0.4 * s->up;
    s->r_max = fmin(20.0, 0.45 * fmin(s->cx1 - s->cx0, s->cy1 - s->cy0));
}

/* ------------------------------------------------------------------------ */
/* Small helpers                                                             */

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static void json_num(FILE *f, double v)
{
    if (isfinite(v))
        fprintf(f, "%.17g", v);
    else
        fputs("null", f);
}

static void json_str(FILE *f, const char *s)
{
    fputc('"', f);
    for (; *s; s++) {
        unsigned char c = (unsigned char)*s;
        if (c == '"' || c == '\\')
            fprintf(f, "\\%c", c);
        else if (c < 0x20)
            fprintf(f, "\\u%04x", c);
        else
            fputc(c, f);
    }
    fputc('"', f);
}

static void mean_sd(const double *v, size_t n, double *mean, double *sd)
{
    double s = 0, q = 0;
    for (size_t i = 0; i < n; i++) s += v[i];
    *mean = n ? s / (double)n : NAN;
    for (size_t i = 0; i < n; i++) q += (v[i] - *mean) * (v[i] - *mean);
    *sd = n > 1 ? sqrt(q / (double)(n - 1)) : NAN;
}

/* ------------------------------------------------------------------------ */
/* Output files written in one go: complete or absent, never half-written    */

/* The file goes to <path>.<pid>.tmp, is flushed and synced, renamed over
 * path, and the directory is synced: a crash at any point leaves the old
 * file or the new one (and at worst a stray .tmp, which the next run in the
 * directory removes, see remove_stale_temps). */
typedef struct {
    FILE *f;
    const char *path;
    char tmp[4200];
} afile;

/* fsync of the directory holding path, so that a rename in it is durable. */
static void sync_dir_of(const char *path)
{
    char dir[4200];
    const char *slash = strrchr(path, '/');
    if (!slash)
        snprintf(dir, sizeof dir, ".");
    else if (slash == path)
        snprintf(dir, sizeof dir, "/");
    else
        snprintf(dir, sizeof dir, "%.*s", (int)(slash - path), path);
    int fd = open(dir, O_RDONLY);
    if (fd >= 0) {
        fsync(fd); /* best effort: some file systems refuse fsync on a directory */
        close(fd);
    }
}

static FILE *afile_open(afile *a, const char *path)
{
    a->path = path;
    a->f = NULL;
    if ((size_t)snprintf(a->tmp, sizeof a->tmp, "%s.%ld.tmp", path, (long)getpid()) >=
        sizeof a->tmp) {
        errno = ENAMETOOLONG;
        return NULL;
    }
    a->f = fopen(a->tmp, "w");
    return a->f;
}

/* Commits the file; 0, or -1 with errno set and the temporary file removed. */
static int afile_commit(afile *a)
{
    int err = 0;
    if (fflush(a->f) != 0 || fsync(fileno(a->f)) != 0) err = errno ? errno : EIO;
    if (fclose(a->f) != 0 && !err) err = errno ? errno : EIO;
    a->f = NULL;
    if (!err && rename(a->tmp, a->path) != 0) err = errno;
    if (err) {
        remove(a->tmp);
        errno = err;
        return -1;
    }
    sync_dir_of(a->path);
    return 0;
}

/* Drops an open file (after a failure); nothing if none is open. */
static void afile_abort(afile *a)
{
    if (!a->f) return;
    int e = errno;
    fclose(a->f);
    a->f = NULL;
    remove(a->tmp);
    errno = e;
}

/* Growable double array. */
typedef struct {
    double *v;
    size_t n, cap;
} dvec;

static int dvec_push(dvec *a, double x)
{
    if (a->n == a->cap) {
        size_t cap = a->cap ? 2 * a->cap : 16;
        double *v = realloc(a->v, cap * sizeof *v);
        if (!v) return -1;
        a->v = v;
        a->cap = cap;
    }
    a->v[a->n++] = x;
    return 0;
}

/* Per-grain buffers, grown with the grain count. */
typedef struct {
    double *x, *y, *vx, *vy, *r, *m;
    uint32_t *flags;
    size_t cap, n;
} frame;

static int frame_read(frame *f, gj_grains *g)
{
    size_t n;
    gj_grains_count(g, &n);
    if (n > f->cap) {
        size_t cap = n + n / 2 + 64;
        double **arrs[] = {&f->x, &f->y, &f->vx, &f->vy, &f->r, &f->m};
        for (size_t k = 0; k < 6; k++) {
            double *p = realloc(*arrs[k], cap * sizeof *p);
            if (!p) return -1;
            *arrs[k] = p;
        }
        uint32_t *fl = realloc(f->flags, cap * sizeof *fl);
        if (!fl) return -1;
        f->flags = fl;
        f->cap = cap;
    }
    f->n = n;
    if (n == 0) return 0;
    const int fields[] = {GJ_FIELD_X, GJ_FIELD_Y, GJ_FIELD_VX, GJ_FIELD_VY, GJ_FIELD_R, GJ_FIELD_M};
    double *outs[] = {f->x, f->y, f->vx, f->vy, f->r, f->m};
    for (size_t k = 0; k < 6; k++)
        if (gj_grains_get_field(g, fields[k], f->cap, outs[k]) != GJ_OK) return -1;
    return gj_grains_get_flags(g, f->cap, f->flags) == GJ_OK ? 0 : -1;
}

static void frame_free(frame *f)
{
    free(f->x);
    free(f->y);
    free(f->vx);
    free(f->vy);
    free(f->r);
    free(f->m);
    free(f->flags);
}

/* ------------------------------------------------------------------------ */
/* The nozzle                                                                */

/* A dense jet carries the deceleration at the target far upstream through
 * its near-contacts (about 1 % of U0 still at 2.5 D_j, doc/jet.md), and the
 * jet source refuses to add grains onto a disturbed entrance. So the jet
 * leaves a nozzle: every grain whose free-flight position is still in the
 * nozzle is put back on it, at (0, -U0) without spin, after each step and
 * before the jet's entrance check. The free-flight constants are recorded
 * right after the grain's entry (force = 0 only records; ids are
 * consecutive: the jet is the only source): x, and y + U0 t_jet. */
typedef struct {
    double *x0, *c; /* per id */
    size_t nrec, cap;
    uint64_t *ids;
    double *x, *y, *vx, *vy, *w;
    size_t scap;
} nozzle;

static int nozzle_apply(nozzle *nz, gj_grains *g, double tj, double y_exit, double u0, int force)
{
    size_t n;
    gj_grains_count(g, &n);
    if (n == 0) return 0;
    if (n > nz->scap) {
        size_t cap = n + n / 2 + 64;
        uint64_t *ids = realloc(nz->ids, cap * sizeof *ids);
        if (!ids) return -1;
        nz->ids = ids;
        double **arrs[] = {&nz->x, &nz->y, &nz->vx, &nz->vy, &nz->w};
        for (size_t k = 0; k < 5; k++) {
            double *q = realloc(*arrs[k], cap * sizeof *q);
            if (!q) return -1;
            *arrs[k] = q;
        }
        nz->scap = cap;
    }
    if (gj_grains_get_ids(g, nz->scap, nz->ids) || gj_grains_get_field(g, GJ_FIELD_X, nz->scap, nz->x) ||
        gj_grains_get_field(g, GJ_FIELD_Y, nz->scap, nz->y))
        return -1;
    uint64_t top = nz->nrec;
    for (size_t i = 0; i < n; i++)
        if (nz->ids[i] + 1 > top) top = nz->ids[i] + 1;
    if (top > nz->cap) {
        size_t cap = (size_t)top + (size_t)top / 2 + 1024;
        double *x0 = realloc(nz->x0, cap * sizeof *x0);
        if (!x0) return -1;
        nz->x0 = x0;
        double *c = realloc(nz->c, cap * sizeof *c);
        if (!c) return -1;
        nz->c = c;
        nz->cap = cap;
    }
    size_t inside = 0;
    for (size_t i = 0; i < n; i++) {
        uint64_t id = nz->ids[i];
        if (id >= nz->nrec) { /* entered since the last call: on free flight now */
            nz->x0[id] = nz->x[i];
            nz->c[id] = nz->y[i] + u0 * tj;
        }
        inside += nz->c[id] - u0 * tj > y_exit;
    }
    nz->nrec = (size_t)top;
    if (inside == 0 || !force) return 0;
    if (gj_grains_get_field(g, GJ_FIELD_VX, nz->scap, nz->vx) ||
        gj_grains_get_field(g, GJ_FIELD_VY, nz->scap, nz->vy) ||
        gj_grains_get_field(g, GJ_FIELD_W, nz->scap, nz->w))
        return -1;
    for (size_t i = 0; i < n; i++) {
        uint64_t id = nz->ids[i];
        double yf = nz->c[id] - u0 * tj;
        if (yf > y_exit) {
            nz->x[i] = nz->x0[id];
            nz->y[i] = yf;
            nz->vx[i] = 0;
            nz->vy[i] = -u0;
            nz->w[i] = 0;
        }
    }
    const int fields[] = {GJ_FIELD_X, GJ_FIELD_Y, GJ_FIELD_VX, GJ_FIELD_VY, GJ_FIELD_W};
    double *vals[] = {nz->x, nz->y, nz->vx, nz->vy, nz->w};
    for (size_t k = 0; k < 5; k++)
        if (gj_grains_set_field(g, fields[k], n, vals[k])) return -1;
    return 0;
}

static void nozzle_free(nozzle *nz)
{
    free(nz->x0);
    free(nz->c);
    free(nz->ids);
    free(nz->x);
    free(nz->y);
    free(nz->vx);
    free(nz->vy);
    free(nz->w);
}

/* ------------------------------------------------------------------------ */
/* Progress on stderr: a bar on a terminal, plain lines otherwise            */

typedef struct {
    int tty, quiet;
    double start, last;
    size_t last_len;
} progress;

static void fmt_time(char *buf, size_t n, double s)
{
    if (!isfinite(s) || s < 0) {
        snprintf(buf, n, "--:--");
        return;
    }
    long v = lround(s);
    if (v >= 3600)
        snprintf(buf, n, "%ld:%02ld:%02ld", v / 3600, v / 60 % 60, v % 60);
    else
        snprintf(buf, n, "%ld:%02ld", v / 60, v % 60);
}

/* frac: fraction done (an estimate while settling); label: the phase. */
static void progress_show(progress *p, int force, double frac, const char *label, double t,
                          double steps, size_t grains, double eta)
{
    if (p->quiet) return;
    double wall = now();
    if (!force && wall - p->last < (p->tty ? 0.25 : 5.0)) return;
    p->last = wall;
    double rate = steps / fmax(wall - p->start, 1e-9);
    char eta_s[32], el_s[32];
    fmt_time(eta_s, sizeof eta_s, eta);
    fmt_time(el_s, sizeof el_s, wall - p->start);
    if (frac < 0) frac = 0;
    if (frac > 1) frac = 1;
    if (p->tty) {
        char bar[31];
        int fill = (int)(frac * 30);
        for (int k = 0; k < 30; k++) bar[k] = k < fill ? '#' : '.';
        bar[30] = '\0';
        char line[200];
        int len = snprintf(line, sizeof line, "\r[%s] %3.0f%% %s t=%.1f %zu grains %.0f steps/s ETA %s",
                           bar, 100 * frac, label, t, grains, rate, eta_s);
        fputs(line, stderr);
        for (size_t k = (size_t)len; k < p->last_len; k++) fputc(' ', stderr);
        p->last_len = (size_t)len;
    } else {
        fprintf(stderr, PROG ": %3.0f%% %s t=%.1f, %zu grains, %.0f steps/s, elapsed %s, ETA %s\n",
                100 * frac, label, t, grains, rate, el_s, eta_s);
    }
    fflush(stderr);
}

static void progress_end(progress *p)
{
    if (!p->quiet && p->tty && p->last_len) fputc('\n', stderr);
    p->last_len = 0;
}

/* ------------------------------------------------------------------------ */
/* Pictures (cairo, optional)                                                */

#ifdef GJ_HAVE_CAIRO
/* viridis, 9 anchors: readable and uniform in lightness */
static void colour(double u, double *r, double *g, double *b)
{
    static const double c[9][3] = {{68, 1, 84},    {71, 44, 122},  {59, 81, 139},
                                   {44, 113, 142}, {33, 144, 141}, {39, 173, 129},
                                   {92, 200, 99},  {170, 220, 50}, {253, 231, 37}};
    if (!(u >= 0)) u = 0;
    if (u > 1) u = 1;
    double s = u * 8;
    int k = (int)s;
    if (k > 7) k = 7;
    double w = s - k;
    *r = ((1 - w) * c[k][0] + w * c[k + 1][0]) / 255;
    *g = ((1 - w) * c[k][1] + w * c[k + 1][1]) / 255;
    *b = ((1 - w) * c[k][2] + w * c[k + 1][2]) / 255;
}

/* World-to-pixel map of a plot area. */
typedef struct {
    double x0, y0, x1, y1; /* world box */
    double px, py, pw, ph; /* pixel box */
} view;

static double vx_(const view *v, double x) { return v->px + (x - v->x0) / (v->x1 - v->x0) * v->pw; }
static double vy_(const view *v, double y) { return v->py + (v->y1 - y) / (v->y1 - v->y0) * v->ph; }

/* A view of the world box fitting max_w x max_h pixels at equal scales. */
static view make_view(double x0, double y0, double x1, double y1, double max_w, double max_h)
{
    double sc = fmin(max_w / (x1 - x0), max_h / (y1 - y0));
    view v = {x0, y0, x1, y1, 70, 60, (x1 - x0) * sc, (y1 - y0) * sc};
    return v;
}

static void draw_text(cairo_t *cr, double x, double y, double size, const char *s)
{
    cairo_set_font_size(cr, size);
    cairo_move_to(cr, x, y);
    cairo_show_text(cr, s);
}

static double nice_step(double span)
{
    double raw = span / 6, p10 = pow(10, floor(log10(raw)));
    double m = raw / p10;
    return (m < 1.5 ? 1 : m < 3.5 ? 2 : m < 7.5 ? 5 : 10) * p10;
}

/* Frame, ticks in radii and axis names around the view. */
static void draw_axes(cairo_t *cr, const view *v)
{
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_set_line_width(cr, 1);
    cairo_rectangle(cr, v->px, v->py, v->pw, v->ph);
    cairo_stroke(cr);
    char buf[32];
    double st = nice_step(fmax(v->x1 - v->x0, v->y1 - v->y0));
    for (double x = ceil(v->x0 / st) * st; x <= v->x1; x += st) {
        double X = vx_(v, x);
        cairo_move_to(cr, X, v->py + v->ph);
        cairo_line_to(cr, X, v->py + v->ph + 5);
        cairo_stroke(cr);
        snprintf(buf, sizeof buf, "%g", x);
        draw_text(cr, X - 10, v->py + v->ph + 18, 11, buf);
    }
    for (double y = ceil(v->y0 / st) * st; y <= v->y1; y += st) {
        double Y = vy_(v, y);
        cairo_move_to(cr, v->px - 5, Y);
        cairo_line_to(cr, v->px, Y);
        cairo_stroke(cr);
        snprintf(buf, sizeof buf, "%g", y);
        draw_text(cr, v->px - 45, Y + 4, 11, buf);
    }
    draw_text(cr, v->px + v->pw / 2 - 60, v->py + v->ph + 36, 12, "x (mean grain radii)");
    cairo_save(cr);
    cairo_move_to(cr, 16, v->py + v->ph / 2 + 40);
    cairo_rotate(cr, -PI / 2);
    cairo_set_font_size(cr, 12);
    cairo_show_text(cr, "y (mean grain radii)");
    cairo_restore(cr);
}

static void draw_colourbar(cairo_t *cr, double x, double y, double h, double vmax,
                           const char *label)
{
    for (int k = 0; k < 200; k++) {
        double r, g, b;
        colour(k / 199.0, &r, &g, &b);
        cairo_set_source_rgb(cr, r, g, b);
        cairo_rectangle(cr, x, y + h - (k + 1) * h / 200, 18, h / 200 + 0.5);
        cairo_fill(cr);
    }
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_set_line_width(cr, 1);
    cairo_rectangle(cr, x, y, 18, h);
    cairo_stroke(cr);
    char buf[32];
    for (int k = 0; k <= 4; k++) {
        snprintf(buf, sizeof buf, k == 4 && vmax == 1.0 ? ">= %.2g" : "%.2g", vmax * k / 4);
        draw_text(cr, x + 24, y + h - k * h / 4 + 4, 11, buf);
    }
    draw_text(cr, x - 10, y - 10, 12, label);
}

static void draw_target(cairo_t *cr, const view *v, const options *o, const scene *s)
{
    if (o->shape == GJ_TARGET_DISC) {
        cairo_new_path(cr);
        cairo_arc(cr, vx_(v, 0), vy_(v, 0), s->hx * v->pw / (v->x1 - v->x0), 0, 2 * PI);
    } else {
        cairo_rectangle(cr, vx_(v, -s->hx), vy_(v, s->hy), vx_(v, s->hx) - vx_(v, -s->hx),
                        vy_(v, -s->hy) - vy_(v, s->hy));
    }
}

static cairo_status_t png_write(void *closure, const unsigned char *data, unsigned int length)
{
    return fwrite(data, 1, length, (FILE *)closure) == length ? CAIRO_STATUS_SUCCESS
                                                               : CAIRO_STATUS_WRITE_ERROR;
}

/* Through a stream into an afile, so that a PNG too is complete or absent. */
static int png_finish(cairo_surface_t *surf, cairo_t *cr, const char *path)
{
    cairo_destroy(cr);
    afile a;
    FILE *f = afile_open(&a, path);
    cairo_status_t st = f ? cairo_surface_write_to_png_stream(surf, png_write, f)
                          : CAIRO_STATUS_WRITE_ERROR;
    cairo_surface_destroy(surf);
    if (!f) {
        fprintf(stderr, PROG ": cannot write %s: %s\n", path, strerror(errno));
        return -1;
    }
    if (st != CAIRO_STATUS_SUCCESS) {
        int e = errno;
        afile_abort(&a);
        fprintf(stderr, PROG ": cannot write %s: %s%s%s\n", path, cairo_status_to_string(st),
                st == CAIRO_STATUS_WRITE_ERROR ? ": " : "",
                st == CAIRO_STATUS_WRITE_ERROR ? strerror(e) : "");
        return -1;
    }
    if (afile_commit(&a) != 0) {
        fprintf(stderr, PROG ": cannot write %s: %s\n", path, strerror(errno));
        return -1;
    }
    return 0;
}

static int picture_snapshot(const char *path, const frame *f, const options *o, const scene *s,
                            const char *title, double t)
{
    /* Show where the grains are (the domain is larger than the flow). */
    double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
    for (size_t i = 0; i < f->n; i++) {
        x0 = fmin(x0, f->x[i]);
        x1 = fmax(x1, f->x[i]);
        y0 = fmin(y0, f->y[i]);
        y1 = fmax(y1, f->y[i]);
    }
    x0 = fmin(x0, -s->hx) - 5;
    x1 = fmax(x1, s->hx) + 5;
    y0 = fmin(y0, -s->hy) - 5;
    y1 = fmax(y1, s->top) + 5;
    view v = make_view(x0, y0, x1, y1, 1200, 900);
    int W = (int)(v.pw + 200), H = (int)(v.ph + 110);
    cairo_surface_t *surf = cairo_image_surface_create(CAIRO_FORMAT_RGB24, W, H);
    cairo_t *cr = cairo_create(surf);
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_paint(cr);
    cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
    double sc = v.pw / (v.x1 - v.x0);
    for (size_t i = 0; i < f->n; i++) {
        double r, g, b;
        if (f->flags[i] & GJ_GRAIN_FROZEN) {
            r = 0.9, g = 0.1, b = 0.1;
        } else {
            colour(hypot(f->vx[i], f->vy[i]) / o->u0, &r, &g, &b);
        }
        cairo_set_source_rgb(cr, r, g, b);
        cairo_new_path(cr);
        cairo_arc(cr, vx_(&v, f->x[i]), vy_(&v, f->y[i]), fmax(f->r[i] * sc, 0.6), 0, 2 * PI);
        cairo_fill(cr);
    }
    cairo_set_source_rgb(cr, 0.35, 0.35, 0.35);
    draw_target(cr, &v, o, s);
    cairo_fill(cr);
    /* the cone's cut, dashed */
    double dash = 6;
    cairo_set_dash(cr, &dash, 1, 0);
    cairo_set_source_rgb(cr, 0.2, 0.2, 0.2);
    cairo_set_line_width(cr, 1);
    if (!s->lateral) {
        cairo_move_to(cr, v.px, vy_(&v, s->cut_y));
        cairo_line_to(cr, v.px + v.pw, vy_(&v, s->cut_y));
    } else {
        cairo_move_to(cr, vx_(&v, -s->cut_dx), v.py);
        cairo_line_to(cr, vx_(&v, -s->cut_dx), v.py + v.ph);
        cairo_move_to(cr, vx_(&v, s->cut_dx), v.py);
        cairo_line_to(cr, vx_(&v, s->cut_dx), v.py + v.ph);
    }
    cairo_stroke(cr);
    cairo_set_dash(cr, NULL, 0, 0);
    draw_axes(cr, &v);
    /* scale bar: one jet width */
    double bx = v.px + 10, by = v.py + v.ph - 14;
    cairo_set_line_width(cr, 3);
    cairo_move_to(cr, bx, by);
    cairo_line_to(cr, bx + s->dj * sc, by);
    cairo_stroke(cr);
    char buf[160];
    snprintf(buf, sizeof buf, "D_j = %g radii", s->dj);
    draw_text(cr, bx, by - 6, 11, buf);
    draw_colourbar(cr, v.px + v.pw + 30, v.py + 20, fmin(300, v.ph - 40), 1.0, "|v| / U0");
    cairo_set_source_rgb(cr, 0.9, 0.1, 0.1);
    cairo_rectangle(cr, v.px + v.pw + 30, v.py + fmin(300, v.ph - 40) + 45, 12, 12);
    cairo_fill(cr);
    cairo_set_source_rgb(cr, 0, 0, 0);
    draw_text(cr, v.px + v.pw + 48, v.py + fmin(300, v.ph - 40) + 56, 11, "frozen");
    cairo_set_source_rgb(cr, 0.35, 0.35, 0.35);
    cairo_rectangle(cr, v.px + v.pw + 30, v.py + fmin(300, v.ph - 40) + 65, 12, 12);
    cairo_fill(cr);
    cairo_set_source_rgb(cr, 0, 0, 0);
    draw_text(cr, v.px + v.pw + 48, v.py + fmin(300, v.ph - 40) + 76, 11, "target");
    draw_text(cr, v.px + v.pw + 30, v.py + fmin(300, v.ph - 40) + 96, 11, "- - cone cut");
    draw_text(cr, 10, 22, 14, title);
    snprintf(buf, sizeof buf, "snapshot at t = %.1f: %zu grains, coloured by speed", t, f->n);
    draw_text(cr, 10, 42, 12, buf);
    return png_finish(surf, cr, path);
}

static int picture_l1(const char *path, gj_field *fd, const double *l1, const options *o,
                      const scene *s, const char *title, double height)
{
    view v = make_view(s->fx0, s->fy0, s->fx1, s->fy1, 900, 800);
    int W = (int)(v.pw + 200), H = (int)(v.ph + 110);
    cairo_surface_t *surf = cairo_image_surface_create(CAIRO_FORMAT_RGB24, W, H);
    cairo_t *cr = cairo_create(surf);
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_paint(cr);
    cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
    (void)fd;
    double vmax = 1.0; /* |vx| + |vy| of a deflected sheet exceeds U0 */
    for (size_t c = 0; c < (size_t)s->fnx * (size_t)s->fny; c++)
        if (isfinite(l1[c])) vmax = fmax(vmax, l1[c] / o->u0);
    vmax = ceil(vmax * 10) / 10;
    double cw = (s->fx1 - s->fx0) / s->fnx, ch = (s->fy1 - s->fy0) / s->fny;
    for (int j = 0; j < s->fny; j++)
        for (int i = 0; i < s->fnx; i++) {
            double val = l1[(size_t)j * (size_t)s->fnx + (size_t)i], r = 0.85, g = 0.85, b = 0.85;
            if (isfinite(val)) colour(val / o->u0 / vmax, &r, &g, &b);
            cairo_set_source_rgb(cr, r, g, b);
            double X0 = vx_(&v, s->fx0 + i * cw), Y0 = vy_(&v, s->fy0 + (j + 1) * ch);
            cairo_rectangle(cr, X0, Y0, vx_(&v, s->fx0 + (i + 1) * cw) - X0 + 0.5,
                            vy_(&v, s->fy0 + j * ch) - Y0 + 0.5);
            cairo_fill(cr);
        }
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_set_line_width(cr, 2);
    draw_target(cr, &v, o, s);
    cairo_stroke(cr);
    if (isfinite(height) && height > 0) {
        double dash = 5;
        cairo_set_dash(cr, &dash, 1, 0);
        cairo_move_to(cr, vx_(&v, -s->hx), vy_(&v, s->top + height));
        cairo_line_to(cr, vx_(&v, s->hx), vy_(&v, s->top + height));
        cairo_stroke(cr);
        cairo_set_dash(cr, NULL, 0, 0);
    }
    draw_axes(cr, &v);
    draw_colourbar(cr, v.px + v.pw + 30, v.py + 20, fmin(300, v.ph - 40), vmax,
                   "(|vx|+|vy|) / U0");
    cairo_set_source_rgb(cr, 0, 0, 0);
    draw_text(cr, v.px + v.pw + 20, v.py + fmin(300, v.ph - 40) + 50, 11, "grey: no grains");
    if (isfinite(height) && height > 0)
        draw_text(cr, v.px + v.pw + 20, v.py + fmin(300, v.ph - 40) + 68, 11, "- - deadzone top");
    draw_text(cr, 10, 22, 14, title);
    draw_text(cr, 10, 42, 12, "L1 norm of the time-averaged velocity over the measurement windows");
    return png_finish(surf, cr, path);
}
#endif

/* ------------------------------------------------------------------------ */
/* The run                                                                   */

/* Library failure: report the call and the handle's message. */
#define TRY(call, errmsg)                                                                  \
    do {                                                                                   \
        gj_status st_ = (call);                                                            \
        if (st_ != GJ_OK) {                                                                \
            fprintf(stderr, "\n" PROG ": %s failed: %s (%s)\n", #call, gj_strerror(st_),   \
                    (errmsg));                                                             \
            rc = 1;                                                                        \
            goto done;                                                                     \
        }                                                                                  \
    } while (0)

typedef struct {
    double t_end, psi0, psi0_se, grains;
    int valid;
} probe;

int main(int argc, char **argv)
{
    options o = {.dj = 40, .chi = 0.5, .aspect = 0.25, .eps_t = 0.9, .mu_t = 0.5, .mu = 0.5,
                 .eps = 0.9, .beta0 = 0, .p = 0.4, .phi = 0.82, .u0 = 1, .seed = 1, .threads = 1,
                 .dt = 0.04, .sweeps = 10, .tolerance = 1e-3, .passes = 20, .nozzle = 0.25, .up = 2.5, .cut = 1,
                 .windows = 4, .window = 0.5, .frame_every = 1, .max_time = 30,
                 .shape = GJ_TARGET_SQUARE, .rule = GJ_RULE_STICK, .out = "results"};
    int pa = parse_args(argc, argv, &o);
    if (pa < 0) {
        fputs(usage, stdout);
        return 0;
    }
    if (pa) return pa;
    if (!o.dt_given) o.dt = 0.04 / o.u0; /* hard grains: only U0 dt matters */
    if (!o.frame_every_given) o.frame_every = fmax(1.0, round(0.5 / (o.u0 * o.dt)));
    scene sc;
    layout(&o, &sc);
    const double transit = sc.dj / o.u0; /* D_j / U0 */
    const double t_window = o.window * transit, t_cap = o.max_time * transit;
    if (t_window < 4 * o.frame_every * o.dt)
        return bad("--window", "is shorter than 4 frames; lengthen it or lower --frame-every");
    if (mkdir(o.out, 0777) != 0 && errno != EEXIST) {
        char msg[300];
        snprintf(msg, sizeof msg, "cannot create directory '%.200s': %s", o.out, strerror(errno));
        return bad("--out", msg);
    }
    {
        struct stat stt;
        if (stat(o.out, &stt) != 0 || !S_ISDIR(stt.st_mode)) return bad("--out", "is not a directory");
        if (access(o.out, W_OK) != 0) return bad("--out", "directory is not writable");
    }

    int rc = 0;
    gj_grains *g = NULL;
    gj_jet *jet = NULL;
    gj_target *tg = NULL;
    gj_boundary *bd = NULL;
    gj_stepper *stp = NULL;
    gj_cone *cone = NULL, *probe_cone = NULL;
    gj_field *fd = NULL;
    gj_corr *corr = NULL;
    gj_bhist *bh = NULL;
    gj_euler *eu = NULL;
    gj_pb *pb = NULL;
    gj_vtk *vtk = NULL;
    gj_pvd *pvd = NULL;
    frame fr = {0};
    nozzle nz = {0};
    dvec bvals = {0};
    uint64_t *cid_b = NULL;
    double *cb = NULL;
    size_t ccap = 0;
    probe *probes = NULL;
    size_t nprobes = 0, probe_cap = 0;
    double *win_psi = NULL, *win_ab = NULL, *win_t0 = NULL, *win_t1 = NULL;
    double *fbuf = NULL, *prof_c = NULL, *prof_v = NULL, *cell_x = NULL, *cell_y = NULL;
    double *corr_r = NULL, *corr_C = NULL, *corr_g = NULL;
    char path[4096];
    FILE *f = NULL;
    afile af = {0};
    const double wall0 = now();

    if (gj_grains_create(&g) || gj_jet_create(&jet) || gj_target_create(&tg) ||
        gj_boundary_create(&bd) || gj_stepper_create(&stp) || gj_cone_create(&cone) ||
        gj_cone_create(&probe_cone) || gj_field_create(&fd) || gj_corr_create(&corr) ||
        gj_bhist_create(&bh) || gj_euler_create(&eu) || gj_pb_create(&pb) ||
        (o.vtk_every > 0 && (gj_vtk_create(&vtk) || gj_pvd_create(&pvd)))) {
        fprintf(stderr, PROG ": out of memory creating the handles\n");
        rc = 1;
        goto done;
    }
    /* Jet */
    TRY(gj_jet_set(jet, "width", sc.dj), gj_jet_errmsg(jet));
    TRY(gj_jet_set(jet, "u0", o.u0), gj_jet_errmsg(jet));
    TRY(gj_jet_set(jet, "phi", o.phi), gj_jet_errmsg(jet));
    TRY(gj_jet_set(jet, "p", o.p), gj_jet_errmsg(jet));
    TRY(gj_jet_set(jet, "seed", o.seed), gj_jet_errmsg(jet));
    TRY(gj_jet_set(jet, "centre_x", 0.0), gj_jet_errmsg(jet));
    TRY(gj_jet_set(jet, "y_inject", sc.y_inject), gj_jet_errmsg(jet));
    /* Target, centred on the jet axis at the origin */
    TRY(gj_target_set(tg, "shape", o.shape), gj_target_errmsg(tg));
    TRY(gj_target_set(tg, "width", sc.dt_width), gj_target_errmsg(tg));
    TRY(gj_target_set(tg, "height", 2 * sc.hy), gj_target_errmsg(tg));
    TRY(gj_target_set(tg, "radius", sc.hx), gj_target_errmsg(tg));
    /* Boundary: the rule and the outflow deletion at the domain's edges */
    TRY(gj_boundary_set(bd, "rule", o.rule), gj_boundary_errmsg(bd));
    if (o.rule == GJ_RULE_FRICTIONAL) {
        TRY(gj_boundary_set(bd, "eps_t", o.eps_t), gj_boundary_errmsg(bd));
        TRY(gj_boundary_set(bd, "mu_t", o.mu_t), gj_boundary_errmsg(bd));
    }
    TRY(gj_boundary_set(bd, "xmin", sc.xmin), gj_boundary_errmsg(bd));
    TRY(gj_boundary_set(bd, "xmax", sc.xmax), gj_boundary_errmsg(bd));
    TRY(gj_boundary_set(bd, "ymin", sc.ymin), gj_boundary_errmsg(bd));
    TRY(gj_boundary_set(bd, "ymax", sc.ymax), gj_boundary_errmsg(bd));
    /* Stepper */
    {
        const char *names[] = {"dt", "sweeps", "tolerance", "passes", "eps", "mu", "beta0"};
        const double vals[] = {o.dt, o.sweeps, o.tolerance, o.passes, o.eps, o.mu, o.beta0};
        for (size_t k = 0; k < 7; k++) TRY(gj_stepper_set(stp, names[k], vals[k]), gj_stepper_errmsg(stp));
    }
    TRY(gj_stepper_attach(stp, tg, bd), gj_stepper_errmsg(stp));
    /* Cone estimators: the probe one (steady-state rule) and the measurement one */
    gj_cone *cones[2] = {probe_cone, cone};
    for (int k = 0; k < 2; k++) {
        TRY(gj_cone_set(cones[k], "chi", o.chi), gj_cone_errmsg(cones[k]));
        TRY(gj_cone_set(cones[k], "centre_x", 0.0), gj_cone_errmsg(cones[k]));
        TRY(gj_cone_set(cones[k], "cut_y", sc.cut_y), gj_cone_errmsg(cones[k]));
        TRY(gj_cone_set(cones[k], "cut_dx", sc.cut_dx), gj_cone_errmsg(cones[k]));
        TRY(gj_cone_set(cones[k], "mode", sc.lateral ? 2 : 1), gj_cone_errmsg(cones[k]));
    }
    /* Field grid around the target */
    {
        const char *names[] = {"x_min", "x_max", "y_min", "y_max", "nx", "ny", "centre_x",
                               "target_half_width", "target_top_y", "u0"};
        const double vals[] = {sc.fx0, sc.fx1, sc.fy0, sc.fy1, sc.fnx, sc.fny, 0.0, sc.hx,
                               sc.top, o.u0};
        for (size_t k = 0; k < 10; k++) TRY(gj_field_set(fd, names[k], vals[k]), gj_field_errmsg(fd));
    }
    /* C(r) upstream: bins of 0.1 radii */
    TRY(gj_corr_set(corr, "r_max", sc.r_max), gj_corr_errmsg(corr));
    TRY(gj_corr_set(corr, "bins", ceil(sc.r_max * 10)), gj_corr_errmsg(corr));
    TRY(gj_corr_set(corr, "x_min", sc.cx0), gj_corr_errmsg(corr));
    TRY(gj_corr_set(corr, "x_max", sc.cx1), gj_corr_errmsg(corr));
    TRY(gj_corr_set(corr, "y_min", sc.cy0), gj_corr_errmsg(corr));
    TRY(gj_corr_set(corr, "y_max", sc.cy1), gj_corr_errmsg(corr));

    /* Start with the jet's front just above the target: no long approach. */
    {
        double area = o.phi * sc.dj * (sc.ymax - sc.ymin) / (PI * (1 + o.p * o.p / 12));
        TRY(gj_grains_reserve(g, (size_t)(2 * area) + 1024), gj_grains_errmsg(g));
    }
    TRY(gj_jet_fill(jet, g, sc.top + 2 * sc.rmax_grain), gj_jet_errmsg(jet));
    double tj;
    gj_jet_diagnostic(jet, "time", &tj);
    if (nozzle_apply(&nz, g, tj, sc.y_exit, o.u0, 0)) {
        fprintf(stderr, PROG ": nozzle: %s\n", gj_grains_errmsg(g));
        rc = 1;
        goto done;
    }

    /* VTK snapshots (--vtk-every): the collection is valid on disc after
     * every snapshot, so an interrupted run still opens in ParaView. */
    const uint64_t vtk_every = (uint64_t)o.vtk_every;
    size_t vtk_snapshots = 0;
    char vtk_name[64];
    if (vtk_every) {
        snprintf(path, sizeof path, "%s/jet.pvd", o.out);
        TRY(gj_pvd_open(pvd, path), gj_pvd_errmsg(pvd));
        snprintf(vtk_name, sizeof vtk_name, "snapshot_%06d.vtp", 0);
        snprintf(path, sizeof path, "%s/%s", o.out, vtk_name);
        TRY(gj_vtk_write_grains(vtk, g, path), gj_vtk_errmsg(vtk));
        TRY(gj_pvd_add(pvd, 0.0, vtk_name), gj_pvd_errmsg(pvd)); /* relative to jet.pvd */
        vtk_snapshots++;
    }

    progress pr = {isatty(2), o.quiet, now(), 0, 0};
    pr.last = pr.start - 10;
    const double sort_cell = 2 * sc.rmax_grain;
    const uint64_t K = (uint64_t)o.frame_every;
    const size_t nwin = (size_t)o.windows;
    win_psi = calloc(nwin, sizeof *win_psi);
    win_ab = calloc(nwin, sizeof *win_ab);
    win_t0 = calloc(nwin, sizeof *win_t0);
    win_t1 = calloc(nwin, sizeof *win_t1);
    if (!win_psi || !win_ab || !win_t0 || !win_t1) {
        fprintf(stderr, PROG ": out of memory\n");
        rc = 1;
        goto done;
    }

    /* State of the run */
    int measuring = 0, steady = 0, book_ok = 1;
    double t = 0, collisions = 0, max_end = 0, max_end_measure = 0, steps = 0;
    double t_steady = NAN, quarter_len = t_window / 4, next_quarter = quarter_len;
    double q_psi[4] = {0}, q_n = 0, q_frames = 0, n_sum_win = 0;
    int quarter = 0, q_valid = 1;
    size_t win_done = 0;
    double next_window = 0, frames_measured = 0;
    uint64_t b_sampled = 0;
    size_t injected_max_grains = 0;

    for (;;) {
        int frame_step = ((uint64_t)steps + 1) % K == 0;
        if (measuring && frame_step) TRY(gj_stepper_set(stp, "record_collisions", 1), gj_stepper_errmsg(stp));
        TRY(gj_stepper_advance(stp, g, 1), gj_stepper_errmsg(stp));
        double h, v;
        gj_stepper_diagnostic(stp, "dt", &h);
        /* nozzle grains back on free flight at the time the feed moves the
         * jet's clock to, then the feed, then the newcomers recorded */
        if (nozzle_apply(&nz, g, tj + h, sc.y_exit, o.u0, 1)) {
            fprintf(stderr, "\n" PROG ": nozzle: %s\n", gj_grains_errmsg(g));
            rc = 1;
            goto done;
        }
        TRY(gj_jet_feed(jet, g, h), gj_jet_errmsg(jet));
        gj_jet_diagnostic(jet, "time", &tj);
        if (nozzle_apply(&nz, g, tj, sc.y_exit, o.u0, 0)) {
            fprintf(stderr, "\n" PROG ": nozzle: %s\n", gj_grains_errmsg(g));
            rc = 1;
            goto done;
        }
        t += h;
        steps += 1;
        gj_stepper_diagnostic(stp, "collisions", &v);
        collisions += v;
        gj_stepper_diagnostic(stp, "max_overlap_end", &v);
        max_end = fmax(max_end, v);
        if (measuring) max_end_measure = fmax(max_end_measure, v);
        if ((uint64_t)steps % 20 == 0) TRY(gj_grains_sort_spatial(g, sort_cell), gj_grains_errmsg(g));
        if (vtk_every && (uint64_t)steps % vtk_every == 0) {
            snprintf(vtk_name, sizeof vtk_name, "snapshot_%06llu.vtp", (unsigned long long)steps);
            snprintf(path, sizeof path, "%s/%s", o.out, vtk_name);
            TRY(gj_vtk_write_grains(vtk, g, path), gj_vtk_errmsg(vtk));
            TRY(gj_pvd_add(pvd, t, vtk_name), gj_pvd_errmsg(pvd));
            vtk_snapshots++;
        }

        if (frame_step) {
            if (frame_read(&fr, g) != 0) {
                fprintf(stderr, "\n" PROG ": out of memory reading the grains\n");
                rc = 1;
                goto done;
            }
            if (fr.n > injected_max_grains) injected_max_grains = fr.n;
            /* bookkeeping: the jet is the only source, the exits the only sink */
            uint64_t inj;
            double del;
            gj_jet_injected(jet, &inj);
            gj_stepper_diagnostic(stp, "deleted_total", &del);
            if (inj != (uint64_t)fr.n + (uint64_t)del) book_ok = 0;
            if (!measuring) {
                TRY(gj_cone_accumulate(probe_cone, fr.n, fr.x, fr.y, fr.vx, fr.vy, fr.m),
                    gj_cone_errmsg(probe_cone));
                q_n += (double)fr.n;
                q_frames += 1;
            } else {
                TRY(gj_cone_accumulate(cone, fr.n, fr.x, fr.y, fr.vx, fr.vy, fr.m), gj_cone_errmsg(cone));
                TRY(gj_field_accumulate(fd, g), gj_field_errmsg(fd));
                TRY(gj_corr_accumulate(corr, g), gj_corr_errmsg(corr));
                frames_measured += 1;
                n_sum_win += (double)fr.n;
                /* b of the grain-grain collisions resolved in this step */
                size_t nc;
                TRY(gj_stepper_set(stp, "record_collisions", 0), gj_stepper_errmsg(stp));
                gj_stepper_collision_count(stp, &nc);
                if (nc > ccap) {
                    free(cid_b);
                    free(cb);
                    ccap = nc + nc / 2;
                    cid_b = malloc(ccap * sizeof *cid_b);
                    cb = malloc(ccap * sizeof *cb);
                    if (!cid_b || !cb) {
                        fprintf(stderr, "\n" PROG ": out of memory for the collision record\n");
                        rc = 1;
                        goto done;
                    }
                }
                if (nc) TRY(gj_stepper_collisions(stp, nc, NULL, cid_b, cb, NULL, NULL), gj_stepper_errmsg(stp));
                for (size_t k = 0; k < nc; k++) {
                    if (cid_b[k] == UINT64_MAX || !isfinite(cb[k])) continue; /* target contacts */
                    double bb = fmin(fabs(cb[k]), 1.0);
                    if (dvec_push(&bvals, bb)) {
                        fprintf(stderr, "\n" PROG ": out of memory for the b values\n");
                        rc = 1;
                        goto done;
                    }
                }
                if (bvals.n) TRY(gj_bhist_add(bh, bvals.n, bvals.v), gj_bhist_errmsg(bh));
                b_sampled += bvals.n;
                bvals.n = 0;
            }
        }

        if (!measuring && t >= next_quarter - 1e-9 * quarter_len) {
            /* close a quarter of the probe window */
            if (gj_cone_close_window(probe_cone) == GJ_OK) {
                double ab;
                gj_cone_window(probe_cone, 0, &q_psi[quarter], &ab);
                gj_cone_reset(probe_cone);
            } else {
                q_valid = 0; /* no grain past the cut yet */
                gj_cone_reset(probe_cone);
            }
            quarter++;
            next_quarter += quarter_len;
            if (quarter == 4) {
                if (nprobes == probe_cap) {
                    probe_cap = probe_cap ? 2 * probe_cap : 16;
                    probe *np = realloc(probes, probe_cap * sizeof *np);
                    if (!np) {
                        fprintf(stderr, "\n" PROG ": out of memory\n");
                        rc = 1;
                        goto done;
                    }
                    probes = np;
                }
                probe *pk = &probes[nprobes++];
                pk->t_end = t;
                pk->valid = q_valid;
                pk->grains = q_frames > 0 ? q_n / q_frames : 0;
                if (q_valid) {
                    double m, sd;
                    mean_sd(q_psi, 4, &m, &sd);
                    pk->psi0 = m;
                    pk->psi0_se = sd / 2;
                } else {
                    pk->psi0 = pk->psi0_se = NAN;
                }
                quarter = 0;
                q_valid = 1;
                q_n = q_frames = 0;
                /* the steady-state rule (usage text, doc/jet.md) */
                if (nprobes >= 2) {
                    probe *a = &probes[nprobes - 2], *b2 = &probes[nprobes - 1];
                    if (a->valid && b2->valid &&
                        fabs(b2->psi0 - a->psi0) <=
                            2 * sqrt(a->psi0_se * a->psi0_se + b2->psi0_se * b2->psi0_se) &&
                        fabs(b2->grains - a->grains) <= 0.02 * b2->grains) {
                        steady = 1;
                        measuring = 1;
                        t_steady = t;
                        next_window = t + t_window;
                        win_t0[0] = t;
                        gj_cone_reset(cone);
                    }
                }
                if (!steady && t >= t_cap) break;
            }
        }
        if (measuring && t >= next_window - 1e-9 * t_window) {
            TRY(gj_cone_close_window(cone), gj_cone_errmsg(cone));
            gj_cone_window(cone, win_done, &win_psi[win_done], &win_ab[win_done]);
            win_t1[win_done] = t;
            win_done++;
            if (win_done == nwin) break;
            win_t0[win_done] = t;
            next_window += t_window;
        }

        /* progress: settling is estimated as two probe windows past the
         * flow's transit through the domain */
        {
            double settle_est = measuring ? t_steady
                                          : fmax(t + t_window,
                                                 (sc.ymax - sc.ymin) / o.u0 * 1.5 + 2 * t_window);
            double total = settle_est + (double)nwin * t_window;
            double wall = now() - pr.start, frac = t / total;
            double eta = frac > 0.01 ? wall * (total - t) / t : NAN;
            char label[64];
            if (measuring)
                snprintf(label, sizeof label, "window %zu/%zu", win_done + 1, nwin);
            else
                snprintf(label, sizeof label, "settling");
            progress_show(&pr, 0, frac, label, t, steps, fr.n, eta);
        }
    }
    progress_show(&pr, 1, steady ? 1.0 : t / t_cap, steady ? "done" : "not steady", t, steps, fr.n, 0);
    progress_end(&pr);
    const double wall = now() - wall0;

    /* ---- results ---- */
    double psi_m = NAN, psi_sd = NAN, ab_m = NAN, ab_sd = NAN;
    if (steady) TRY(gj_cone_summary(cone, &psi_m, &psi_sd, &ab_m, &ab_sd), gj_cone_errmsg(cone));
    double theta_euler = NAN, a_euler = NAN, psi_paper = NAN;
    TRY(gj_euler_theta(eu, o.chi, &theta_euler), gj_euler_errmsg(eu));
    TRY(gj_euler_a(eu, o.chi, &a_euler), gj_euler_errmsg(eu));
    if (0.35 * o.chi <= 2) TRY(gj_cone_psi0_from_ab(cone, 0.35, o.chi, &psi_paper), gj_cone_errmsg(cone));
    uint64_t injected = 0;
    double deleted = 0;
    gj_jet_injected(jet, &injected);
    gj_stepper_diagnostic(stp, "deleted_total", &deleted);
    if (frame_read(&fr, g) != 0) {
        fprintf(stderr, PROG ": out of memory reading the grains\n");
        rc = 1;
        goto done;
    }
    size_t frozen = 0;
    for (size_t i = 0; i < fr.n; i++) frozen += (fr.flags[i] & GJ_GRAIN_FROZEN) != 0;
    int book_end = injected == (uint64_t)fr.n + (uint64_t)deleted;
    /* deadzone and decay law; a failed fit (e.g. no dead row) is reported as null */
    static const char *const dz_names[] = {"height", "fit_height", "fit_points", "ell", "ell_err",
                                           "amplitude", "amplitude_err", "slope", "slope_err",
                                           "rms_exponential", "rms_linear", "law"};
    enum { NDZ = sizeof dz_names / sizeof dz_names[0] };
    double dz[NDZ];
    for (size_t k = 0; k < NDZ; k++) {
        dz[k] = NAN;
        if (steady) gj_field_deadzone(fd, dz_names[k], &dz[k]);
    }
    double ell = NAN, ell_err = NAN, ell_amp = NAN;
    size_t ell_used = 0;
    int corr_ok = steady && gj_corr_decay(corr, &ell, &ell_err, &ell_amp, &ell_used) == GJ_OK;
    double lambda = NAN, chi2 = NAN, dof = NAN, pval = NAN;
    uint64_t btotal = 0;
    gj_bhist_total(bh, &btotal);
    int bh_ok = gj_bhist_lambda_from_phi(bh, o.phi, o.p, &lambda) == GJ_OK && btotal > 0 &&
                gj_bhist_compare(bh, lambda, &chi2, &dof, &pval) == GJ_OK;

    char title[256];
    snprintf(title, sizeof title,
             "D_j = %g d, chi = %g (%s), %s, mu = %g, eps = %g, p = %g, phi = %g, seed %.0f", o.dj,
             o.chi, shape_names[o.shape], rule_names[o.rule], o.mu, o.eps, o.p, o.phi, o.seed);

    /* ---- CSV ---- */
    size_t ncell = (size_t)sc.fnx * (size_t)sc.fny;
    static const char *const fnames[] = {"vx", "vy", "speed_l1", "grain_speed_l1", "phi", "samples"};
    fbuf = malloc(6 * ncell * sizeof *fbuf);
    cell_x = malloc((size_t)sc.fnx * sizeof *cell_x);
    cell_y = malloc((size_t)sc.fny * sizeof *cell_y);
    prof_c = malloc((size_t)sc.fny * sizeof *prof_c);
    prof_v = malloc(2 * (size_t)sc.fny * sizeof *prof_v);
    if (!fbuf || !cell_x || !cell_y || !prof_c || !prof_v) {
        fprintf(stderr, PROG ": out of memory\n");
        rc = 1;
        goto done;
    }
    if (steady) {
        for (size_t k = 0; k < 6; k++)
            TRY(gj_field_data(fd, fnames[k], ncell, fbuf + k * ncell), gj_field_errmsg(fd));
        TRY(gj_field_cell_x(fd, (size_t)sc.fnx, cell_x), gj_field_errmsg(fd));
        TRY(gj_field_cell_y(fd, (size_t)sc.fny, cell_y), gj_field_errmsg(fd));
        if (vtk_every) {
            snprintf(path, sizeof path, "%s/fields.vti", o.out);
            TRY(gj_vtk_write_field(vtk, fd, path), gj_vtk_errmsg(vtk));
        }
        snprintf(path, sizeof path, "%s/fields.csv", o.out);
        if (!(f = afile_open(&af, path))) goto io_error;
        fputs("x,y,vx,vy,speed_l1,grain_speed_l1,phi,samples\n", f);
        for (size_t j = 0; j < (size_t)sc.fny; j++)
            for (size_t i = 0; i < (size_t)sc.fnx; i++) {
                size_t c = j * (size_t)sc.fnx + i;
                fprintf(f, "%.17g,%.17g", cell_x[i], cell_y[j]);
                for (size_t k = 0; k < 6; k++) fprintf(f, ",%.17g", fbuf[k * ncell + c]);
                fputc('\n', f);
            }
        if (afile_commit(&af)) { f = NULL; goto io_error; }
        f = NULL;
        static const char *const which[] = {"transverse", "longitudinal"};
        static const char *const vname[] = {"vx", "vy"};
        for (size_t w = 0; w < 2; w++) {
            size_t nw;
            TRY(gj_field_profile(fd, which[w], (size_t)sc.fny, prof_c, prof_v, &nw), gj_field_errmsg(fd));
            snprintf(path, sizeof path, "%s/profile_%s.csv", o.out, which[w]);
            if (!(f = afile_open(&af, path))) goto io_error;
            fprintf(f, "y,h,%s\n", vname[w]);
            for (size_t j = 0; j < nw; j++)
                fprintf(f, "%.17g,%.17g,%.17g\n", prof_c[j], prof_c[j] - sc.top, prof_v[j]);
            if (afile_commit(&af)) { f = NULL; goto io_error; }
            f = NULL;
        }
        size_t nb = (size_t)ceil(sc.r_max * 10);
        corr_r = malloc(nb * sizeof *corr_r);
        corr_C = malloc(nb * sizeof *corr_C);
        corr_g = malloc(nb * sizeof *corr_g);
        if (corr_r && corr_C && corr_g && gj_corr_result(corr, "r", nb, corr_r) == GJ_OK &&
            gj_corr_result(corr, "C", nb, corr_C) == GJ_OK &&
            gj_corr_result(corr, "g", nb, corr_g) == GJ_OK) {
            snprintf(path, sizeof path, "%s/corr.csv", o.out);
            if (!(f = afile_open(&af, path))) goto io_error;
            fputs("r,C,g\n", f);
            for (size_t k = 0; k < nb; k++) fprintf(f, "%.17g,%.17g,%.17g\n", corr_r[k], corr_C[k], corr_g[k]);
            if (afile_commit(&af)) { f = NULL; goto io_error; }
            f = NULL;
        }
        if (btotal > 0) {
            double bins;
            gj_bhist_get(bh, "bins", &bins);
            size_t nbb = (size_t)bins;
            double *cnt = malloc(nbb * sizeof *cnt), *den = malloc(nbb * sizeof *den),
                   *th = malloc(nbb * sizeof *th);
            int okb = cnt && den && th && gj_bhist_result(bh, "count", nbb, cnt) == GJ_OK &&
                      gj_bhist_result(bh, "density", nbb, den) == GJ_OK &&
                      gj_pb_set(pb, "lambda", lambda) == GJ_OK &&
                      gj_pb_histogram(pb, nbb, th) == GJ_OK;
            snprintf(path, sizeof path, "%s/bhist.csv", o.out);
            afile afb;
            FILE *fb = okb ? afile_open(&afb, path) : NULL;
            if (fb) {
                fputs("b_lo,b_hi,count,density,density_theory\n", fb);
                for (size_t k = 0; k < nbb; k++)
                    fprintf(fb, "%.17g,%.17g,%.17g,%.17g,%.17g\n", (double)k / bins,
                            (double)(k + 1) / bins, cnt[k], den[k], th[k]);
                okb = afile_commit(&afb) == 0;
            } else {
                okb = 0; /* the file could not be created */
            }
            free(cnt);
            free(den);
            free(th);
            if (!okb) {
                fprintf(stderr, PROG ": could not write %s\n", path);
                rc = 1;
            }
        }
    }
    snprintf(path, sizeof path, "%s/cone_windows.csv", o.out);
    if (!(f = afile_open(&af, path))) goto io_error;
    fputs("window,t_start,t_end,psi0_deg,a_minus_b\n", f);
    for (size_t k = 0; k < win_done; k++)
        fprintf(f, "%zu,%.17g,%.17g,%.17g,%.17g\n", k, win_t0[k], win_t1[k], win_psi[k] * DEG, win_ab[k]);
    if (afile_commit(&af)) { f = NULL; goto io_error; }
    f = NULL;
    snprintf(path, sizeof path, "%s/steady.csv", o.out);
    if (!(f = afile_open(&af, path))) goto io_error;
    fputs("probe,t_end,psi0_deg,psi0_se_deg,grains\n", f);
    for (size_t k = 0; k < nprobes; k++) {
        fprintf(f, "%zu,%.17g,", k, probes[k].t_end);
        if (probes[k].valid)
            fprintf(f, "%.17g,%.17g", probes[k].psi0 * DEG, probes[k].psi0_se * DEG);
        else
            fputs(",", f);
        fprintf(f, ",%.17g\n", probes[k].grains);
    }
    if (afile_commit(&af)) { f = NULL; goto io_error; }
    f = NULL;

    /* ---- pictures ---- */
    int pictures = 0;
#ifdef GJ_HAVE_CAIRO
    snprintf(path, sizeof path, "%s/snapshot.png", o.out);
    if (picture_snapshot(path, &fr, &o, &sc, title, t) != 0) rc = 1;
    if (steady) {
        snprintf(path, sizeof path, "%s/l1_map.png", o.out);
        if (picture_l1(path, fd, fbuf + 2 * ncell, &o, &sc, title, dz[0]) != 0) rc = 1;
    }
    pictures = rc == 0;
#endif

    /* ---- results.json ---- */
    snprintf(path, sizeof path, "%s/results.json", o.out);
    if (!(f = afile_open(&af, path))) goto io_error;
    fprintf(f, "{\n  \"program\": \"%s\",\n  \"library_version\": ", PROG);
    json_str(f, gj_version_string());
    fprintf(f, ",\n  \"parameters\": {\n    \"dj_diameters\": ");
    json_num(f, o.dj);
    fprintf(f, ", \"jet_width\": ");
    json_num(f, sc.dj);
    fprintf(f, ", \"chi\": ");
    json_num(f, o.chi);
    fprintf(f, ", \"target\": \"%s\", \"target_width\": ", shape_names[o.shape]);
    json_num(f, sc.dt_width);
    fprintf(f, ", \"target_height\": ");
    json_num(f, 2 * sc.hy);
    fprintf(f, ",\n    \"rule\": \"%s\", \"eps_t\": ", rule_names[o.rule]);
    json_num(f, o.eps_t);
    fprintf(f, ", \"mu_t\": ");
    json_num(f, o.mu_t);
    fprintf(f, ", \"mu\": ");
    if (isinf(o.mu)) fputs("\"inf\"", f); else json_num(f, o.mu);
    const char *kn[] = {"eps", "beta0", "p", "phi", "u0", "seed", "threads", "dt", "sweeps",
                        "tolerance", "passes", "nozzle", "upstream", "cut", "windows", "window", "frame_every", "max_time",
                        "vtk_every"};
    const double kv[] = {o.eps, o.beta0, o.p, o.phi, o.u0, o.seed, o.threads, o.dt, o.sweeps,
                         o.tolerance, o.passes, o.nozzle, o.up, o.cut, o.windows, o.window, o.frame_every, o.max_time,
                         o.vtk_every};
    for (size_t k = 0; k < sizeof kn / sizeof kn[0]; k++) {
        fprintf(f, k % 6 == 0 ? ",\n    \"%s\": " : ", \"%s\": ", kn[k]);
        json_num(f, kv[k]);
    }
    fprintf(f, ",\n    \"out\": ");
    json_str(f, o.out);
    fprintf(f, "\n  },\n  \"scene\": {\n    \"y_inject\": ");
    json_num(f, sc.y_inject);
    const char *sn[] = {"xmin", "xmax", "ymin", "ymax", "target_top_y", "cone_mode_lateral",
                        "cut_distance", "cut_y", "cut_dx", "measure_depth", "field_x_min",
                        "field_x_max", "field_y_min", "field_y_max", "field_nx", "field_ny",
                        "corr_x_min", "corr_x_max", "corr_y_min", "corr_y_max", "corr_r_max",
                        "window_time", "max_settle_time"};
    const double sv[] = {sc.xmin, sc.xmax, sc.ymin, sc.ymax, sc.top, sc.lateral, sc.cut_s,
                         sc.cut_y, sc.cut_dx, sc.depth, sc.fx0, sc.fx1, sc.fy0, sc.fy1, sc.fnx,
                         sc.fny, sc.cx0, sc.cx1, sc.cy0, sc.cy1, sc.r_max, t_window, t_cap};
    for (size_t k = 0; k < sizeof sn / sizeof sn[0]; k++) {
        fprintf(f, k % 5 == 4 ? ",\n    \"%s\": " : ", \"%s\": ", sn[k]);
        json_num(f, sv[k]);
    }
    fprintf(f, "\n  },\n  \"steady_state\": {\n    \"reached\": %s, \"time\": ", steady ? "true" : "false");
    json_num(f, t_steady);
    fprintf(f, ", \"time_in_transits\": ");
    json_num(f, t_steady / transit);
    fprintf(f, ",\n    \"probes\": [");
    for (size_t k = 0; k < nprobes; k++) {
        fprintf(f, "%s\n      {\"t_end\": ", k ? "," : "");
        json_num(f, probes[k].t_end);
        fprintf(f, ", \"psi0_deg\": ");
        json_num(f, probes[k].psi0 * DEG);
        fprintf(f, ", \"psi0_se_deg\": ");
        json_num(f, probes[k].psi0_se * DEG);
        fprintf(f, ", \"grains\": ");
        json_num(f, probes[k].grains);
        fprintf(f, "}");
    }
    fprintf(f, "\n    ]\n  },\n  \"cone\": {\n    \"windows\": [");
    for (size_t k = 0; k < win_done; k++) {
        fprintf(f, "%s\n      {\"t_start\": ", k ? "," : "");
        json_num(f, win_t0[k]);
        fprintf(f, ", \"t_end\": ");
        json_num(f, win_t1[k]);
        fprintf(f, ", \"psi0_deg\": ");
        json_num(f, win_psi[k] * DEG);
        fprintf(f, ", \"a_minus_b\": ");
        json_num(f, win_ab[k]);
        fprintf(f, "}");
    }
    fprintf(f, "\n    ],\n    \"psi0_deg_mean\": ");
    json_num(f, psi_m * DEG);
    fprintf(f, ", \"psi0_deg_std\": ");
    json_num(f, psi_sd * DEG);
    fprintf(f, ", \"a_minus_b_mean\": ");
    json_num(f, ab_m);
    fprintf(f, ", \"a_minus_b_std\": ");
    json_num(f, ab_sd);
    fprintf(f, ",\n    \"paper_a_minus_b\": 0.35, \"paper_psi0_deg\": ");
    json_num(f, psi_paper * DEG);
    fprintf(f, ",\n    \"ideal_fluid_psi0_deg\": ");
    json_num(f, theta_euler * DEG);
    fprintf(f, ", \"ideal_fluid_a\": ");
    json_num(f, a_euler);
    fprintf(f, "\n  },\n  \"deadzone\": {");
    for (size_t k = 0; k < NDZ; k++) {
        fprintf(f, k ? ", \"%s\": " : "\"%s\": ", dz_names[k]);
        json_num(f, dz[k]);
    }
    fprintf(f, "},\n  \"corr\": {\"frames\": ");
    json_num(f, frames_measured);
    fprintf(f, ", \"decay_length\": ");
    json_num(f, corr_ok ? ell : NAN);
    fprintf(f, ", \"decay_length_err\": ");
    json_num(f, corr_ok ? ell_err : NAN);
    fprintf(f, ", \"peaks_used\": %zu},\n  \"bhist\": {\"collisions\": %llu, \"lambda\": ", ell_used,
            (unsigned long long)btotal);
    json_num(f, lambda);
    fprintf(f, ", \"chi2\": ");
    json_num(f, bh_ok ? chi2 : NAN);
    fprintf(f, ", \"dof\": ");
    json_num(f, bh_ok ? dof : NAN);
    fprintf(f, ", \"p_value\": ");
    json_num(f, bh_ok ? pval : NAN);
    fprintf(f, "},\n  \"grains\": {\"injected\": %llu, \"in_domain\": %zu, \"deleted\": %.0f, "
               "\"frozen\": %zu, \"bookkeeping_exact\": %s, \"max_in_domain\": %zu},\n",
            (unsigned long long)injected, fr.n, deleted, frozen,
            book_ok && book_end ? "true" : "false", injected_max_grains);
    fprintf(f, "  \"run\": {\"time\": ");
    json_num(f, t);
    fprintf(f, ", \"steps\": %.0f, \"collisions\": %.0f, \"max_overlap_end\": ", steps, collisions);
    json_num(f, max_end);
    fprintf(f, ", \"max_overlap_end_measured\": ");
    json_num(f, max_end_measure);
    fprintf(f, ", \"pictures\": %s},\n", pictures ? "true" : "false");
    fprintf(f, "  \"timing\": {\"wall_time_s\": ");
    json_num(f, wall);
    fprintf(f, ", \"steps_per_s\": ");
    json_num(f, steps / wall);
    fprintf(f, "}\n}\n");
    if (afile_commit(&af)) { f = NULL; goto io_error; }
    f = NULL;

    /* ---- summary ---- */
    printf(PROG " %s: %s\n", gj_version_string(), title);
    printf("  domain [%.0f, %.0f] x [%.0f, %.0f], jet enters at y = %.0f, target face at y = %.0f;\n"
           "  cone: grains %s\n",
           sc.xmin, sc.xmax, sc.ymin, sc.ymax, sc.y_inject, sc.top,
           sc.lateral ? "beyond |x| >= cut_dx (lateral mode)" : "below the cut y <= cut_y");
    if (steady) {
        printf("  steady state at t = %.1f (%.2f D_j/U0), from the data; %zu windows of %.1f\n",
               t_steady, t_steady / transit, nwin, t_window);
        printf("  Psi0        = %.2f +- %.2f deg   (windows:", psi_m * DEG, psi_sd * DEG);
        for (size_t k = 0; k < win_done; k++) printf(" %.2f", win_psi[k] * DEG);
        printf(")\n  A - B       = %.4f +- %.4f\n", ab_m, ab_sd);
    } else {
        printf("  NOT STEADY: no steady state within --max-time %g D_j/U0 (t = %.1f);\n"
               "  see steady.csv; lengthen --max-time or --window\n", o.max_time, t);
    }
    printf("  paper       A - B = 0.35 (Psi0 = %.2f deg at chi = %g)\n", psi_paper * DEG, o.chi);
    printf("  ideal fluid Psi0 = %.2f deg, A = %.4f, B = 0 (2D Euler at chi = %g)\n",
           theta_euler * DEG, a_euler, o.chi);
    if (steady)
        printf("  deadzone    height %.2f radii above the face (%.3f D_j)\n", dz[0], dz[0] / sc.dj);
    printf("  grains      %zu in domain, %llu injected, %.0f deleted, %zu frozen; "
           "injected = in domain + deleted: %s\n",
           fr.n, (unsigned long long)injected, deleted, frozen,
           book_ok && book_end ? "exact" : "VIOLATED");
    printf("  collisions  %.0f; largest overlap left at a step's end %.2g radii\n", collisions, max_end);
    if (corr_ok) printf("  C(r) decay  %.2f +- %.2f radii (incoming jet)\n", ell, ell_err);
    if (bh_ok)
        printf("  b histogram %llu collisions vs P(b) at lambda = %.3f: chi2 = %.4g, dof %.0f, "
               "p = %.3g\n", (unsigned long long)btotal, lambda, chi2, dof, pval);
    printf("  wall time   %.1f s (%.0f steps, %.0f steps/s)\n", wall, steps, steps / wall);
#ifdef GJ_HAVE_CAIRO
    printf("  output      %s/ (results.json, CSV, PNG)\n", o.out);
#else
    printf("  output      %s/ (results.json, CSV; no PNG: built without cairo)\n", o.out);
#endif
    if (vtk_every)
        printf("  VTK         %zu snapshots every %llu steps in %s/jet.pvd%s\n", vtk_snapshots,
               (unsigned long long)vtk_every, o.out, steady ? ", fields.vti" : "");
    if (!steady) rc = 1;
    goto done;

io_error:
    fprintf(stderr, PROG ": cannot write %s: %s\n", path, strerror(errno));
    afile_abort(&af);
    rc = 1;
done:
    (void)b_sampled;
    gj_pvd_destroy(pvd);
    gj_vtk_destroy(vtk);
    gj_pb_destroy(pb);
    gj_euler_destroy(eu);
    gj_bhist_destroy(bh);
    gj_corr_destroy(corr);
    gj_field_destroy(fd);
    gj_cone_destroy(probe_cone);
    gj_cone_destroy(cone);
    gj_stepper_destroy(stp);
    gj_boundary_destroy(bd);
    gj_target_destroy(tg);
    gj_jet_destroy(jet);
    gj_grains_destroy(g);
    frame_free(&fr);
    nozzle_free(&nz);
    free(bvals.v);
    free(cid_b);
    free(cb);
    free(probes);
    free(win_psi);
    free(win_ab);
    free(win_t0);
    free(win_t1);
    free(fbuf);
    free(cell_x);
    free(cell_y);
    free(prof_c);
    free(prof_v);
    free(corr_r);
    free(corr_C);
    free(corr_g);
#ifdef GJ_HAVE_CAIRO
    /* drop cairo's and fontconfig's caches of the text's fonts, so that a
     * leak checker sees only real leaks */
    cairo_debug_reset_static_data();
#ifdef GJ_HAVE_FONTCONFIG
    FcFini();
#endif
#endif
    return rc;
}
