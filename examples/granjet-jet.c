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

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <signal.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/file.h>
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
    "  --vtk-encoding E  base64 | binary | ascii, of those files (default base64: every\n"
    "                    number bit for bit as plain XML text, which Debian 12's ParaView\n"
    "                    5.11 opens as installed); binary: appended raw, 3/4 the size and\n"
    "                    faster, for VTK and ParaView builds that read raw appended data;\n"
    "                    ascii: decimal text, 1.6 times binary's size, slow\n"
    "  --quiet           no progress on stderr\n"
    "  --help            this text\n";
/* in two parts: ISO C asks compilers for string literals of 4095 bytes only */
static const char usage_more[] =
    "Checkpoints (doc/jet.md, \"Checkpoints and --resume\"):\n"
    "  --checkpoint-every K  save the whole run every K steps to DIR/checkpoint.gjk,\n"
    "                    atomically (the previous one stays until the new one is complete);\n"
    "                    default 0: none. A new run in DIR removes an older checkpoint.gjk\n"
    "  --resume DIR      continue the run saved in DIR/checkpoint.gjk to its end, writing the\n"
    "                    same files into DIR as the run without interruption would (the same\n"
    "                    bytes; results.json's \"timing\" is this process's). The scene is the\n"
    "                    checkpoint's: a scene option given with --resume must repeat its\n"
    "                    value (else exit 2); --quiet, --checkpoint-every (default: the\n"
    "                    checkpoint's) and --stop-after-steps are this process's\n"
    "  --stop-after-steps N  stop after step N without writing results, exit status 3 (as\n"
    "                    if interrupted; for tests of --resume); default 0: run to the end\n"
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
    "(with --vtk-every also jet.pvd, snapshot_*.vtp and fields.vti; with --checkpoint-every\n"
    "checkpoint.gjk). Every file written in one go is written atomically (a temporary file\n"
    "renamed into place): a crash leaves the previous file or the complete new one.\n"
    "Exit status: 0 done, 2 bad arguments or a checkpoint that cannot be resumed (nothing\n"
    "run), 1 failure at run time (library error, or no steady state before --max-time),\n"
    "3 stopped by --stop-after-steps.\n";

/* ------------------------------------------------------------------------ */
/* Options                                                                   */

static const char *const shape_names[] = {"square", "rectangle", "disc", NULL};
static const char *const rule_names[] = {"slip", "stick", "frictional", NULL}; /* GJ_RULE_* */
/* by the library's index (GJ_VTK_*), which the writer is given */
static const char *const vtk_encoding_names[] = {"binary", "ascii", "base64", NULL};
_Static_assert(GJ_VTK_BINARY == 0 && GJ_VTK_ASCII == 1 && GJ_VTK_BASE64 == 2,
               "vtk_encoding_names follows gj_vtk_encoding");

/* The scene's options decide the physics and the outputs (a resumed run
 * takes them from its checkpoint); the session's say how this process runs
 * (progress, checkpoints, where it writes) and may differ on --resume. */
typedef struct {
    double dj, chi, aspect, eps_t, mu_t, mu, eps, beta0, p, phi, u0, seed, threads;
    double dt, sweeps, tolerance, passes, cut, nozzle, up, windows, window, frame_every, max_time;
    double vtk_every;
    int shape, rule, vtk_encoding, dt_given, frame_every_given;
    /* session */
    double quiet_flag, checkpoint_every, stop_after;
    int quiet;
    const char *out, *resume;
    unsigned char given[48]; /* given[k]: option k of option_table() was on the command line */
} options;

static options options_default(void)
{
    options o = {.dj = 40, .chi = 0.5, .aspect = 0.25, .eps_t = 0.9, .mu_t = 0.5, .mu = 0.5,
                 .eps = 0.9, .beta0 = 0, .p = 0.4, .phi = 0.82, .u0 = 1, .seed = 1, .threads = 1,
                 .dt = 0.04, .sweeps = 10, .tolerance = 1e-3, .passes = 20, .nozzle = 0.25, .up = 2.5, .cut = 1,
                 .windows = 4, .window = 0.5, .frame_every = 1, .max_time = 30,
                 .shape = GJ_TARGET_SQUARE, .rule = GJ_RULE_STICK, .out = "results",
                 /* what Debian 12's ParaView opens as installed (doc/output.md) */
                 .vtk_encoding = GJ_VTK_BASE64};
    return o;
}

enum { OPT_REAL, OPT_INT, OPT_CHOICE, OPT_STRING, OPT_FLAG };
enum { MAX_OPTIONS = 48 };

typedef struct {
    const char *name;
    int kind;
    double *value, lo, hi;
    int lo_open;
    const char *const *choices;
    int *index;
    const char **text;
    int session; /* 1: not part of the scene (see options) */
} option_spec;

/* Every option, pointing into *o: one table for the parser, the checkpoint
 * (which stores the scene's by name) and the checks on --resume. */
static size_t option_table(options *o, option_spec *spec)
{
    const option_spec t[] = {
        {"dj", OPT_REAL, &o->dj, 8, 1e5, 0, NULL, NULL, NULL, 0},
        {"chi", OPT_REAL, &o->chi, 0, 10, 1, NULL, NULL, NULL, 0},
        {"target", OPT_CHOICE, NULL, 0, 0, 0, shape_names, &o->shape, NULL, 0},
        {"aspect", OPT_REAL, &o->aspect, 0, 100, 1, NULL, NULL, NULL, 0},
        {"rule", OPT_CHOICE, NULL, 0, 0, 0, rule_names, &o->rule, NULL, 0},
        {"eps-t", OPT_REAL, &o->eps_t, 0, 1, 0, NULL, NULL, NULL, 0},
        {"mu-t", OPT_REAL, &o->mu_t, 0, INFINITY, 0, NULL, NULL, NULL, 0},
        {"mu", OPT_REAL, &o->mu, 0, INFINITY, 0, NULL, NULL, NULL, 0},
        {"eps", OPT_REAL, &o->eps, 0, 1, 0, NULL, NULL, NULL, 0},
        {"beta0", OPT_REAL, &o->beta0, -1, 1, 0, NULL, NULL, NULL, 0},
        {"p", OPT_REAL, &o->p, 0, 1.9, 0, NULL, NULL, NULL, 0},
        {"phi", OPT_REAL, &o->phi, 0, 0.9, 1, NULL, NULL, NULL, 0},
        {"u0", OPT_REAL, &o->u0, 0, 1e6, 1, NULL, NULL, NULL, 0},
        {"seed", OPT_INT, &o->seed, 0, 9007199254740991.0, 0, NULL, NULL, NULL, 0},
        {"threads", OPT_INT, &o->threads, 1, 4096, 0, NULL, NULL, NULL, 0},
        {"dt", OPT_REAL, &o->dt, 0, 1e3, 1, NULL, NULL, NULL, 0},
        {"sweeps", OPT_INT, &o->sweeps, 1, 1e6, 0, NULL, NULL, NULL, 0},
        {"tolerance", OPT_REAL, &o->tolerance, 0, 1, 0, NULL, NULL, NULL, 0},
        {"passes", OPT_INT, &o->passes, 0, 1e6, 0, NULL, NULL, NULL, 0},
        {"nozzle", OPT_REAL, &o->nozzle, 0, 100, 1, NULL, NULL, NULL, 0},
        {"upstream", OPT_REAL, &o->up, 0, 100, 1, NULL, NULL, NULL, 0},
        {"cut", OPT_REAL, &o->cut, 0, 100, 1, NULL, NULL, NULL, 0},
        {"windows", OPT_INT, &o->windows, 2, 1000, 0, NULL, NULL, NULL, 0},
        {"window", OPT_REAL, &o->window, 0, 1e4, 1, NULL, NULL, NULL, 0},
        {"frame-every", OPT_INT, &o->frame_every, 1, 1e9, 0, NULL, NULL, NULL, 0},
        {"max-time", OPT_REAL, &o->max_time, 0, 1e6, 1, NULL, NULL, NULL, 0},
        {"vtk-every", OPT_INT, &o->vtk_every, 0, 1e9, 0, NULL, NULL, NULL, 0},
        /* the scene's: a resumed run writes its snapshots as the first part did */
        {"vtk-encoding", OPT_CHOICE, NULL, 0, 0, 0, vtk_encoding_names, &o->vtk_encoding, NULL, 0},
        {"out", OPT_STRING, NULL, 0, 0, 0, NULL, NULL, &o->out, 1},
        {"quiet", OPT_FLAG, &o->quiet_flag, 0, 0, 0, NULL, NULL, NULL, 1},
        {"checkpoint-every", OPT_INT, &o->checkpoint_every, 0, 1e15, 0, NULL, NULL, NULL, 1},
        {"resume", OPT_STRING, NULL, 0, 0, 0, NULL, NULL, &o->resume, 1},
        {"stop-after-steps", OPT_INT, &o->stop_after, 0, 1e15, 0, NULL, NULL, NULL, 1},
    };
    _Static_assert(sizeof t / sizeof t[0] <= MAX_OPTIONS, "raise MAX_OPTIONS");
    _Static_assert(sizeof t / sizeof t[0] <= sizeof ((options *)0)->given, "raise given[]");
    memcpy(spec, t, sizeof t);
    return sizeof t / sizeof t[0];
}

static int bad(const char *flag, const char *what)
{
    fprintf(stderr, PROG ": %s%s%s\n(try '" PROG " --help')\n", flag ? flag : "",
            flag ? ": " : "", what);
    return 2;
}

/* Whether v is a valid value of a numeric option; a message otherwise. */
static int check_number(const option_spec *o, double v, const char *text, char *msg, size_t size)
{
    int below = o->lo_open ? !(v > o->lo) : !(v >= o->lo);
    if (below || !(v <= o->hi)) {
        snprintf(msg, size, "must be in %s%g, %g], got %s", o->lo_open ? "(" : "[", o->lo, o->hi,
                 text);
        return -1;
    }
    if (o->kind == OPT_INT && v != floor(v)) {
        snprintf(msg, size, "takes a whole number, got %s", text);
        return -1;
    }
    return 0;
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
    if (check_number(o, v, text, msg, sizeof msg)) return bad(flag, msg);
    *o->value = v;
    return 0;
}

/* The checks between options, on a parsed or a restored scene: the flag at
 * fault (message in msg) or NULL. */
static const char *check_scene(const options *o, char *msg, size_t size)
{
    if (o->threads > 1) {
        snprintf(msg, size, "the library is single-threaded for now (threads come later); "
                            "use --threads 1");
        return "--threads";
    }
    if (o->rule != GJ_RULE_FRICTIONAL && (o->eps_t != 0.9 || o->mu_t != 0.5)) {
        snprintf(msg, size, "only apply to --rule frictional");
        return "--eps-t/--mu-t";
    }
    if (o->shape != 1 && o->aspect != 0.25) {
        snprintf(msg, size, "only applies to --target rectangle");
        return "--aspect";
    }
    return NULL;
}

/* Parses argv into *o; returns 0, 2 (message printed) or -1 for --help. */
static int parse_args(int argc, char **argv, options *o)
{
    option_spec spec[MAX_OPTIONS];
    const size_t nspec = option_table(o, spec);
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
        o->given[k] = 1;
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
    o->quiet = o->quiet_flag != 0;
    char msg[256];
    const char *flag = check_scene(o, msg, sizeof msg);
    if (flag) return bad(flag, msg);
    return 0;
}

/* Whether option `name` was on the command line parsed into *o. */
static int option_given(options *o, const char *name)
{
    option_spec spec[MAX_OPTIONS];
    const size_t n = option_table(o, spec);
    for (size_t k = 0; k < n; k++)
        if (strcmp(spec[k].name, name) == 0) return o->given[k];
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
    /* A failed write may have dropped bytes that no later call reports. */
    if (ferror(a->f)) err = EIO;
    if (!err && (fflush(a->f) != 0 || fsync(fileno(a->f)) != 0)) err = errno ? errno : EIO;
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

/* The nozzle's record costs 16 bytes per id: a bound that no run reaches
 * (a paper-scale jet injects about 1.2e5 grains) keeps a hostile
 * checkpoint from asking for more than 1 GiB. */
#define NOZZLE_MAX_IDS ((uint64_t)1 << 26)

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
    /* The arrays cover the ids present (only those are read); ids from
     * nrec on entered since the last call. */
    uint64_t need = 0;
    for (size_t i = 0; i < n; i++)
        if (nz->ids[i] + 1 > need) need = nz->ids[i] + 1;
    uint64_t top = need > nz->nrec ? need : nz->nrec;
    if (need > nz->cap) {
        if (need > NOZZLE_MAX_IDS) return -1;
        size_t cap = (size_t)need + (size_t)need / 2 + 1024;
        double *x0 = realloc(nz->x0, cap * sizeof *x0);
        if (!x0) return -1;
        nz->x0 = x0;
        double *c = realloc(nz->c, cap * sizeof *c);
        if (!c) return -1;
        nz->c = c;
        for (size_t k = nz->cap; k < cap; k++) x0[k] = c[k] = NAN; /* not entered yet */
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
    double steps0; /* the step this process started at (a resumed run's checkpoint) */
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
    double rate = (steps - p->steps0) / fmax(wall - p->start, 1e-9);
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

/* ------------------------------------------------------------------------ */
/* Checkpoint and resume (doc/jet.md, "Checkpoints and --resume")            */

/* What the loop carries from step to step besides the library's handles
 * (which the checkpoint saves itself) and the nozzle: saved as user bytes. */
typedef struct {
    double steps, t, collisions, max_end, max_end_measure;
    double t_steady, next_quarter, q_psi[4], q_n, q_frames, n_sum_win, next_window,
        frames_measured;
    int measuring, steady, book_ok, quarter, q_valid;
    size_t win_done, injected_max_grains;
    uint64_t b_sampled;
    probe *probes;
    size_t nprobes, probe_cap;
    double *win_psi, *win_ab, *win_t0, *win_t1; /* --windows each */
    dvec vtk_times; /* the time of every snapshot in jet.pvd, to rebuild it on resume */
} run_state;

static void run_state_free(run_state *rs)
{
    free(rs->probes);
    free(rs->win_psi);
    free(rs->win_ab);
    free(rs->win_t0);
    free(rs->win_t1);
    free(rs->vtk_times.v);
}

/* The user bytes are little-endian with explicit 64-bit sizes, like the
 * library's own sections, so that a checkpoint moves between machines. */
static const unsigned char ck_magic[8] = {'g', 'j', '-', 'j', 'e', 't', 0, 0};
/* 2: the scene's options include vtk-encoding; version 1 (without it,
 * binary snapshots) is still read */
enum { CK_VERSION = 2 };

typedef struct {
    unsigned char *p;
    size_t n, cap;
    int failed; /* out of memory */
} wbuf;

static void w_bytes(wbuf *b, const void *src, size_t n)
{
    if (b->failed || n == 0) return;
    if (n > b->cap - b->n) {
        size_t cap = b->cap ? b->cap : 1024;
        while (cap - b->n < n) cap *= 2;
        unsigned char *p = realloc(b->p, cap);
        if (!p) {
            b->failed = 1;
            return;
        }
        b->p = p;
        b->cap = cap;
    }
    memcpy(b->p + b->n, src, n);
    b->n += n;
}

static void w_u64(wbuf *b, uint64_t v)
{
    unsigned char c[8];
    for (int k = 0; k < 8; k++) c[k] = (unsigned char)(v >> (8 * k));
    w_bytes(b, c, 8);
}

static void w_f64(wbuf *b, double v)
{
    uint64_t u;
    memcpy(&u, &v, sizeof u);
    w_u64(b, u);
}

static void w_str(wbuf *b, const char *s)
{
    size_t n = strlen(s);
    w_u64(b, n);
    w_bytes(b, s, n);
}

/* A reader that never reads past its end and keeps the first error. */
typedef struct {
    const unsigned char *p;
    size_t n, pos;
    char *msg;
    size_t msg_size;
    int failed;
} rbuf;

#if defined(__GNUC__)
__attribute__((format(printf, 2, 3)))
#endif
static void r_fail(rbuf *b, const char *fmt, ...)
{
    if (b->failed) return;
    b->failed = 1;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(b->msg, b->msg_size, fmt, ap);
    va_end(ap);
}

static uint64_t r_u64(rbuf *b, const char *what)
{
    if (b->failed) return 0;
    if (b->n - b->pos < 8) {
        r_fail(b, "cut short in %s", what);
        return 0;
    }
    uint64_t v = 0;
    for (int k = 0; k < 8; k++) v |= (uint64_t)b->p[b->pos + (size_t)k] << (8 * k);
    b->pos += 8;
    return v;
}

static double r_f64(rbuf *b, const char *what)
{
    uint64_t u = r_u64(b, what);
    double v;
    memcpy(&v, &u, sizeof v);
    return v;
}

/* A count of items of `size` bytes each that must fit in the bytes left:
 * no count in a file can make the program allocate more than the file. */
static size_t r_count(rbuf *b, size_t size, const char *what)
{
    uint64_t n = r_u64(b, what);
    if (b->failed) return 0;
    if (n > (b->n - b->pos) / size) {
        r_fail(b, "%s: %llu entries of %zu bytes, but %zu bytes left", what, (unsigned long long)n,
               size, b->n - b->pos);
        return 0;
    }
    return (size_t)n;
}

/* A flag stored as 0 or 1. */
static int r_bool(rbuf *b, const char *what)
{
    uint64_t v = r_u64(b, what);
    if (v > 1) r_fail(b, "%s must be 0 or 1, got %llu", what, (unsigned long long)v);
    return (int)(v & 1);
}

/* The shortest text that reads back to v ("0.04", not "0.040000000000000001"). */
static void fmt_shortest(char *buf, size_t size, double v)
{
    if (v == floor(v) && fabs(v) < 1e15) { /* whole numbers as typed: 10, not 1e+01 */
        snprintf(buf, size, "%.0f", v);
        return;
    }
    for (int prec = 1; prec <= 17; prec++) {
        snprintf(buf, size, "%.*g", prec, v);
        if (strtod(buf, NULL) == v) return;
    }
}

/* The value of option spec[k] as the user would type it. */
static void option_text(const option_spec *s, char *buf, size_t size)
{
    if (s->kind == OPT_CHOICE)
        snprintf(buf, size, "%s", s->choices[*s->index]);
    else
        fmt_shortest(buf, size, *s->value);
}

/* The scene as a command line: the scene's options that were given, in the
 * table's order, each in its shortest exact form. Session options are left
 * out, so that runs of one scene store the same text however they were run
 * (interrupted, checkpointed more or less often); it names the scene in the
 * messages of --resume. */
static char *scene_command_line(options *o)
{
    option_spec spec[MAX_OPTIONS];
    const size_t n = option_table(o, spec);
    wbuf b = {0};
    w_bytes(&b, PROG, strlen(PROG));
    for (size_t k = 0; k < n; k++) {
        if (spec[k].session || !o->given[k]) continue;
        char text[80];
        if (spec[k].kind == OPT_FLAG)
            text[0] = '\0';
        else
            option_text(&spec[k], text, sizeof text);
        w_bytes(&b, " --", 3);
        w_bytes(&b, spec[k].name, strlen(spec[k].name));
        if (text[0]) {
            w_bytes(&b, " ", 1);
            w_bytes(&b, text, strlen(text));
        }
    }
    w_bytes(&b, "", 1);
    if (b.failed) {
        free(b.p);
        return NULL;
    }
    return (char *)b.p;
}

/* Serialises the options of the scene, the command line, the loop state
 * and the nozzle's record of the grains in the domain (in grain order: the
 * nozzle's arrays are by id, but only the ids still present are ever read
 * again, so their values are all a resume needs). */
static int state_encode(wbuf *b, options *o, const char *cmdline, const run_state *rs,
                        nozzle *nz, gj_grains *g)
{
    w_bytes(b, ck_magic, sizeof ck_magic);
    w_u64(b, CK_VERSION);
    option_spec spec[MAX_OPTIONS];
    size_t nspec = option_table(o, spec), nscene = 0;
    for (size_t k = 0; k < nspec; k++) nscene += !spec[k].session;
    w_u64(b, nscene);
    for (size_t k = 0; k < nspec; k++) {
        if (spec[k].session) continue;
        w_str(b, spec[k].name);
        w_f64(b, spec[k].kind == OPT_CHOICE ? (double)*spec[k].index : *spec[k].value);
    }
    w_str(b, cmdline);
    w_f64(b, o->checkpoint_every);
    const double scal[] = {rs->steps,    rs->t,         rs->collisions,  rs->max_end,
                           rs->max_end_measure, rs->t_steady, rs->next_quarter, rs->q_psi[0],
                           rs->q_psi[1], rs->q_psi[2],  rs->q_psi[3],    rs->q_n,
                           rs->q_frames, rs->n_sum_win, rs->next_window, rs->frames_measured};
    for (size_t k = 0; k < sizeof scal / sizeof scal[0]; k++) w_f64(b, scal[k]);
    const int flags[] = {rs->measuring, rs->steady, rs->book_ok, rs->q_valid};
    for (size_t k = 0; k < 4; k++) w_u64(b, (uint64_t)flags[k]);
    w_u64(b, (uint64_t)rs->quarter);
    w_u64(b, rs->win_done);
    w_u64(b, rs->injected_max_grains);
    w_u64(b, rs->b_sampled);
    const size_t nwin = (size_t)o->windows;
    w_u64(b, nwin);
    const double *wins[] = {rs->win_psi, rs->win_ab, rs->win_t0, rs->win_t1};
    for (size_t a = 0; a < 4; a++)
        for (size_t k = 0; k < nwin; k++) w_f64(b, wins[a][k]);
    w_u64(b, rs->nprobes);
    for (size_t k = 0; k < rs->nprobes; k++) {
        const probe *pk = &rs->probes[k];
        w_f64(b, pk->t_end);
        w_f64(b, pk->psi0);
        w_f64(b, pk->psi0_se);
        w_f64(b, pk->grains);
        w_u64(b, (uint64_t)pk->valid);
    }
    w_u64(b, rs->vtk_times.n);
    for (size_t k = 0; k < rs->vtk_times.n; k++) w_f64(b, rs->vtk_times.v[k]);
    /* the nozzle */
    size_t n;
    gj_grains_count(g, &n);
    if (n > nz->scap) {
        uint64_t *ids = realloc(nz->ids, n * sizeof *ids);
        if (!ids) return -1;
        nz->ids = ids; /* the other scratch arrays keep their size: scap stays */
    }
    if (n && gj_grains_get_ids(g, n, nz->ids) != GJ_OK) return -1;
    w_u64(b, nz->nrec);
    w_u64(b, n);
    for (size_t i = 0; i < n; i++) {
        w_f64(b, nz->x0[nz->ids[i]]);
        w_f64(b, nz->c[nz->ids[i]]);
    }
    return b->failed ? -1 : 0;
}

/* The nozzle's record as read from a checkpoint, checked against the
 * grains by nozzle_restore(). */
typedef struct {
    uint64_t nrec;
    size_t n;
    const unsigned char *at; /* n pairs (x0, c) of f64 */
} nozzle_saved;

/* Reads what state_encode() wrote into *o (the scene's options), *cmdline
 * (malloc'ed), *rs and *nzs, validating as if the bytes were hostile (the
 * library's CRC catches accidents, not a crafted file): every count against
 * the bytes left, every index against its array, every option against its
 * bounds and the checks between them. 0, or -1 with a message in msg. */
static int state_decode(const unsigned char *p, size_t size, options *o, char **cmdline,
                        run_state *rs, nozzle_saved *nzs, char *msg, size_t msg_size)
{
    rbuf b = {p, size, 0, msg, msg_size, 0};
    if (size < sizeof ck_magic || memcmp(p, ck_magic, sizeof ck_magic) != 0) {
        snprintf(msg, msg_size, "its user data are not granjet-jet's (a checkpoint of another "
                                "program?)");
        return -1;
    }
    b.pos = sizeof ck_magic;
    uint64_t version = r_u64(&b, "the version");
    if (!b.failed && version != CK_VERSION && version != 1) {
        snprintf(msg, msg_size, "granjet-jet's data are version %llu; this program reads 1 to %d",
                 (unsigned long long)version, CK_VERSION);
        return -1;
    }
    /* the scene's options, every one exactly once */
    option_spec spec[MAX_OPTIONS];
    const size_t nspec = option_table(o, spec);
    unsigned char seen[MAX_OPTIONS] = {0};
    size_t nopt = r_count(&b, 16, "the options");
    for (size_t j = 0; j < nopt && !b.failed; j++) {
        size_t len = r_count(&b, 1, "an option's name");
        if (b.failed) break;
        char name[64];
        if (len >= sizeof name) {
            r_fail(&b, "an option's name of %zu bytes", len);
            break;
        }
        memcpy(name, p + b.pos, len);
        name[len] = '\0';
        b.pos += len;
        double v = r_f64(&b, "an option's value");
        if (b.failed) break;
        size_t k = 0;
        while (k < nspec && (spec[k].session || strcmp(spec[k].name, name) != 0)) k++;
        if (k == nspec) {
            r_fail(&b, "option '--%.63s' is unknown to this granjet-jet", name);
            break;
        }
        if (seen[k]++) {
            r_fail(&b, "option --%s twice", name);
            break;
        }
        char text[64], why[256];
        fmt_shortest(text, sizeof text, v);
        if (spec[k].kind == OPT_CHOICE) {
            int nch = 0;
            while (spec[k].choices[nch]) nch++;
            if (!(v >= 0 && v < nch && v == floor(v))) {
                r_fail(&b, "--%s: no choice number %s", name, text);
                break;
            }
            *spec[k].index = (int)v;
            continue;
        }
        /* dt and frame-every are stored as derived from U0 when not given,
         * which may lie outside the command line's bounds */
        int is_dt = strcmp(name, "dt") == 0, is_fe = strcmp(name, "frame-every") == 0;
        int ok = is_dt   ? isfinite(v) && v > 0
                 : is_fe ? v >= 1 && v <= 9007199254740992.0 && v == floor(v)
                         : check_number(&spec[k], v, text, why, sizeof why) == 0;
        if (!ok) {
            r_fail(&b, "--%s: %s", name, is_dt || is_fe ? "not a valid value" : why);
            break;
        }
        *spec[k].value = v;
    }
    for (size_t k = 0; k < nspec && !b.failed; k++) {
        /* version 1 had no vtk-encoding: its snapshots were binary (then the
         * default), and a resumed run goes on writing them so */
        if (version == 1 && strcmp(spec[k].name, "vtk-encoding") == 0) {
            o->vtk_encoding = GJ_VTK_BINARY;
            continue;
        }
        if (!spec[k].session && !seen[k])
            r_fail(&b, "no value for --%s (a checkpoint of another version of granjet-jet?)",
                   spec[k].name);
    }
    if (b.failed) return -1;
    o->dt_given = o->frame_every_given = 1; /* stored as used */
    {
        char why[256];
        const char *flag = check_scene(o, why, sizeof why);
        if (flag) {
            snprintf(msg, msg_size, "its options are inconsistent: %s: %s", flag, why);
            return -1;
        }
    }
    size_t len = r_count(&b, 1, "the command line");
    if (b.failed) return -1;
    *cmdline = malloc(len + 1);
    if (!*cmdline) {
        snprintf(msg, msg_size, "out of memory");
        return -1;
    }
    memcpy(*cmdline, p + b.pos, len);
    (*cmdline)[len] = '\0';
    b.pos += len;
    o->checkpoint_every = r_f64(&b, "--checkpoint-every");
    if (!b.failed && !(o->checkpoint_every >= 0 && o->checkpoint_every <= 1e15 &&
                       o->checkpoint_every == floor(o->checkpoint_every)))
        r_fail(&b, "--checkpoint-every %g", o->checkpoint_every);
    double *scal[] = {&rs->steps,    &rs->t,         &rs->collisions,  &rs->max_end,
                      &rs->max_end_measure, &rs->t_steady, &rs->next_quarter, &rs->q_psi[0],
                      &rs->q_psi[1], &rs->q_psi[2],  &rs->q_psi[3],    &rs->q_n,
                      &rs->q_frames, &rs->n_sum_win, &rs->next_window, &rs->frames_measured};
    for (size_t k = 0; k < sizeof scal / sizeof scal[0]; k++) *scal[k] = r_f64(&b, "the loop's state");
    rs->measuring = r_bool(&b, "measuring");
    rs->steady = r_bool(&b, "steady");
    rs->book_ok = r_bool(&b, "bookkeeping");
    rs->q_valid = r_bool(&b, "the quarter's validity");
    uint64_t quarter = r_u64(&b, "the quarter");
    uint64_t win_done = r_u64(&b, "the windows done");
    uint64_t max_grains = r_u64(&b, "the most grains");
    rs->b_sampled = r_u64(&b, "the b samples");
    if (b.failed) return -1;
    const size_t nwin = (size_t)o->windows;
    /* the loop indexes q_psi[quarter] and the window arrays by win_done */
    if (!(rs->steps >= 0 && rs->steps <= 9007199254740992.0 && rs->steps == floor(rs->steps)))
        r_fail(&b, "a step count of %g", rs->steps);
    else if (!(isfinite(rs->t) && rs->t >= 0))
        r_fail(&b, "a time of %g", rs->t);
    else if (quarter > 3)
        r_fail(&b, "quarter %llu of 4", (unsigned long long)quarter);
    else if (win_done >= nwin)
        r_fail(&b, "%llu of %zu windows done: the run was over", (unsigned long long)win_done,
               nwin);
    else if (rs->measuring != rs->steady)
        r_fail(&b, "measuring without a steady state");
    else if (max_grains > SIZE_MAX)
        r_fail(&b, "the most grains %llu", (unsigned long long)max_grains);
    if (b.failed) return -1;
    rs->quarter = (int)quarter;
    rs->win_done = (size_t)win_done;
    rs->injected_max_grains = (size_t)max_grains;
    size_t nw = r_count(&b, 32, "the windows");
    if (!b.failed && nw != nwin) r_fail(&b, "%zu windows for --windows %zu", nw, nwin);
    if (b.failed) return -1;
    rs->win_psi = malloc(nwin * sizeof *rs->win_psi);
    rs->win_ab = malloc(nwin * sizeof *rs->win_ab);
    rs->win_t0 = malloc(nwin * sizeof *rs->win_t0);
    rs->win_t1 = malloc(nwin * sizeof *rs->win_t1);
    if (!rs->win_psi || !rs->win_ab || !rs->win_t0 || !rs->win_t1) {
        snprintf(msg, msg_size, "out of memory");
        return -1;
    }
    double *wins[] = {rs->win_psi, rs->win_ab, rs->win_t0, rs->win_t1};
    for (size_t a = 0; a < 4; a++)
        for (size_t k = 0; k < nwin; k++) wins[a][k] = r_f64(&b, "the windows");
    rs->nprobes = r_count(&b, 40, "the probe windows");
    if (b.failed) return -1;
    rs->probe_cap = rs->nprobes ? rs->nprobes : 16;
    rs->probes = malloc(rs->probe_cap * sizeof *rs->probes);
    if (!rs->probes) {
        snprintf(msg, msg_size, "out of memory");
        return -1;
    }
    for (size_t k = 0; k < rs->nprobes; k++) {
        probe *pk = &rs->probes[k];
        pk->t_end = r_f64(&b, "a probe window");
        pk->psi0 = r_f64(&b, "a probe window");
        pk->psi0_se = r_f64(&b, "a probe window");
        pk->grains = r_f64(&b, "a probe window");
        pk->valid = r_bool(&b, "a probe window's validity");
    }
    size_t nvtk = r_count(&b, 8, "the snapshot times");
    if (b.failed) return -1;
    /* one snapshot at step 0 and one every --vtk-every steps */
    uint64_t vtk_every = (uint64_t)o->vtk_every;
    size_t want = vtk_every ? (size_t)((uint64_t)rs->steps / vtk_every) + 1 : 0;
    if (nvtk != want) {
        r_fail(&b, "%zu snapshot times for %s snapshots", nvtk,
               vtk_every ? "a different number of" : "no");
        return -1;
    }
    for (size_t k = 0; k < nvtk && !b.failed; k++) {
        double tv = r_f64(&b, "the snapshot times");
        if (!isfinite(tv)) r_fail(&b, "a snapshot time of %g", tv);
        if (!b.failed && dvec_push(&rs->vtk_times, tv)) {
            snprintf(msg, msg_size, "out of memory");
            return -1;
        }
    }
    nzs->nrec = r_u64(&b, "the nozzle");
    nzs->n = r_count(&b, 16, "the nozzle");
    if (b.failed) return -1;
    nzs->at = p + b.pos;
    b.pos += 16 * nzs->n;
    if (b.pos != size) {
        snprintf(msg, msg_size, "%zu bytes after the end of granjet-jet's data", size - b.pos);
        return -1;
    }
    return 0;
}

/* Rebuilds the nozzle's record by id from nozzle_saved: the saved grains
 * must be the grains loaded (as many, every id below the record's length,
 * which the jet's count bounds: the jet is the only source). */
static int nozzle_restore(nozzle *nz, const nozzle_saved *s, gj_grains *g, uint64_t injected,
                          char *msg, size_t msg_size)
{
    size_t n;
    gj_grains_count(g, &n);
    if (s->n != n) {
        snprintf(msg, msg_size, "the nozzle records %zu grains, the grains are %zu", s->n, n);
        return -1;
    }
    if (s->nrec > injected) {
        snprintf(msg, msg_size, "the nozzle records %llu ids, the jet injected %llu",
                 (unsigned long long)s->nrec, (unsigned long long)injected);
        return -1;
    }
    uint64_t *ids = malloc((n ? n : 1) * sizeof *ids);
    if (!ids || (n && gj_grains_get_ids(g, n, ids) != GJ_OK)) {
        free(ids);
        snprintf(msg, msg_size, "out of memory for the nozzle");
        return -1;
    }
    /* Room for the ids present only (nozzle_apply): the record's length
     * itself allocates nothing. */
    uint64_t need = 0;
    for (size_t i = 0; i < n; i++)
        if (ids[i] + 1 > need) need = ids[i] + 1;
    if (need > s->nrec || need > NOZZLE_MAX_IDS) {
        snprintf(msg, msg_size, "the nozzle's record is invalid: %llu ids, but a grain has id %llu",
                 (unsigned long long)s->nrec, (unsigned long long)(need - 1));
        free(ids);
        return -1;
    }
    size_t cap = (size_t)need + 1;
    nz->x0 = malloc(cap * sizeof *nz->x0);
    nz->c = malloc(cap * sizeof *nz->c);
    if (!nz->x0 || !nz->c) {
        free(ids);
        snprintf(msg, msg_size, "out of memory for the nozzle");
        return -1;
    }
    nz->cap = cap;
    /* The record is read for ids below nrec; every id a grain gets after
     * the load is at least the largest present + 1 (ids are never reused),
     * so that is the length that holds (a file's larger nrec, which its
     * jet count allows, would make grains injected after the resume look
     * recorded). */
    nz->nrec = (size_t)need;
    for (size_t k = 0; k < cap; k++) nz->x0[k] = nz->c[k] = NAN; /* ids gone: never read */
    rbuf b = {s->at, 16 * n, 0, msg, msg_size, 0};
    for (size_t i = 0; i < n; i++) {
        double x0 = r_f64(&b, "the nozzle"), c = r_f64(&b, "the nozzle");
        if (ids[i] >= s->nrec || !isfinite(x0) || !isfinite(c)) {
            snprintf(msg, msg_size, "the nozzle's record of grain %llu is invalid",
                     (unsigned long long)ids[i]);
            free(ids);
            return -1;
        }
        nz->x0[ids[i]] = x0;
        nz->c[ids[i]] = c;
    }
    free(ids);
    return 0;
}

/* On --resume the scene is the checkpoint's: an option of the scene given
 * again must repeat its value, --out must name the same directory; the
 * session's options are free. 0, or 2 with the message printed. */
static int check_resume_args(options *cli, options *ck, const char *cmdline)
{
    option_spec a[MAX_OPTIONS], b[MAX_OPTIONS];
    const size_t n = option_table(cli, a);
    option_table(ck, b);
    for (size_t k = 0; k < n; k++) {
        if (!cli->given[k]) continue;
        if (strcmp(a[k].name, "out") == 0) {
            struct stat s1, s2;
            if (stat(cli->out, &s1) == 0 && stat(cli->resume, &s2) == 0 &&
                s1.st_dev == s2.st_dev && s1.st_ino == s2.st_ino)
                continue;
            return bad("--out", "a resumed run writes into its --resume directory; leave --out "
                                "out");
        }
        if (a[k].session) continue;
        int same = a[k].kind == OPT_CHOICE ? *a[k].index == *b[k].index
                                           : *a[k].value == *b[k].value;
        if (same) continue;
        char flag[80], va[64], vb[64], msg[4600];
        snprintf(flag, sizeof flag, "--%s", a[k].name);
        option_text(&a[k], va, sizeof va);
        option_text(&b[k], vb, sizeof vb);
        snprintf(msg, sizeof msg,
                 "%s differs from the checkpoint's %s: a resumed run keeps the scene it was "
                 "started with (%.4000s); drop %s, or start a new run",
                 va, vb, cmdline, flag);
        return bad(flag, msg);
    }
    return 0;
}

/* The pid in the name of a temporary file left by a write (ours:
 * <name>.<pid>.tmp; the VTK writer's: <name>.<pid>-<k>.tmp; the
 * checkpoint's: checkpoint.gjk.tmp-<pid>-<k>), or 0 for any other name. */
static long temp_pid(const char *name)
{
    const char *pre = "checkpoint.gjk.tmp-";
    size_t len = strlen(name), lp = strlen(pre);
    if (strncmp(name, pre, lp) == 0) {
        char *end;
        long pid = strtol(name + lp, &end, 10);
        if (end == name + lp || *end != '-' || !end[1]) return 0;
        for (const char *c = end + 1; *c; c++)
            if (*c < '0' || *c > '9') return 0;
        return pid;
    }
    if (len < 6 || strcmp(name + len - 4, ".tmp") != 0) return 0;
    size_t e = len - 4, s = e;
    while (s > 0 && name[s - 1] >= '0' && name[s - 1] <= '9') s--;
    if (s == e || s == 0) return 0;
    if (name[s - 1] == '-') { /* <pid>-<k> */
        e = s - 1;
        s = e;
        while (s > 0 && name[s - 1] >= '0' && name[s - 1] <= '9') s--;
        if (s == e || s == 0) return 0;
    }
    if (name[s - 1] != '.') return 0;
    /* Only the temporary files of this program's own outputs: a user's
     * file that happens to end the same way is not ours to remove. */
    static const char *const ours[] = {"results.json", "fields.csv", "profile_transverse.csv",
                                       "profile_longitudinal.csv", "cone_windows.csv",
                                       "steady.csv", "corr.csv", "bhist.csv", "snapshot.png",
                                       "l1_map.png", "jet.pvd", "fields.vti", NULL};
    const size_t base = s - 1; /* the output's name: name[0 .. base) */
    int known = 0;
    for (int k = 0; ours[k] && !known; k++)
        known = strlen(ours[k]) == base && strncmp(name, ours[k], base) == 0;
    const size_t lead = strlen("snapshot_"), ext = strlen(".vtp");
    if (!known && base > lead + ext && strncmp(name, "snapshot_", lead) == 0 &&
        strncmp(name + base - ext, ".vtp", ext) == 0) { /* snapshot_<step>.vtp */
        known = 1;
        for (size_t c = lead; c < base - ext; c++) known &= name[c] >= '0' && name[c] <= '9';
    }
    if (!known) return 0;
    return strtol(name + s, NULL, 10);
}

/* Removes the temporary files that a killed run left in dir, if their
 * process is gone: a resumed run's directory then holds what an
 * uninterrupted run's does. */
static void remove_stale_temps(const char *dir)
{
    DIR *d = opendir(dir);
    if (!d) return;
    struct dirent *e;
    char path[4400];
    while ((e = readdir(d)) != NULL) {
        long pid = temp_pid(e->d_name);
        if (pid <= 0 || pid == (long)getpid()) continue;
        if (kill((pid_t)pid, 0) == 0 || errno != ESRCH) continue; /* alive, or not ours to judge */
        if ((size_t)snprintf(path, sizeof path, "%s/%s", dir, e->d_name) < sizeof path)
            remove(path);
    }
    closedir(d);
}

/* Saves the run: the user bytes, then every registered handle, atomically
 * (gj_checkpoint_save: a temporary file renamed over the last checkpoint). */
static int checkpoint_write(gj_checkpoint *ck, const char *path, options *o, const char *cmdline,
                            const run_state *rs, nozzle *nz, gj_grains *g)
{
    wbuf b = {0};
    if (state_encode(&b, o, cmdline, rs, nz, g) != 0) {
        free(b.p);
        fprintf(stderr, "\n" PROG ": out of memory for the checkpoint\n");
        return -1;
    }
    gj_status st = gj_checkpoint_set_user_data(ck, b.p, b.n);
    free(b.p);
    if (st == GJ_OK) st = gj_checkpoint_save(ck, path);
    if (st != GJ_OK) {
        fprintf(stderr, "\n" PROG ": checkpoint: %s (%s)\n", gj_strerror(st),
                gj_checkpoint_errmsg(ck));
        return -1;
    }
    return 0;
}

int main(int argc, char **argv)
{
    options o = options_default();
    options cli = o; /* the command line as given; o becomes the run's options */
    int pa = parse_args(argc, argv, &cli);
    if (pa < 0) {
        fputs(usage, stdout);
        fputs(usage_more, stdout);
        return 0;
    }
    if (pa) return pa;
    /* Output paths are built in 4096-byte buffers: a directory name that
     * would not leave room for the longest file name is refused, never cut. */
    if (strlen(cli.out) > 3900) return bad("--out", "is longer than 3900 bytes");
    if (cli.resume != NULL && strlen(cli.resume) > 3900)
        return bad("--resume", "is longer than 3900 bytes");
    o = cli;
    const int resuming = cli.resume != NULL;
    if (!resuming) {
        if (!o.dt_given) o.dt = 0.04 / o.u0; /* hard grains: only U0 dt matters */
        if (!o.frame_every_given) o.frame_every = fmax(1.0, round(0.5 / (o.u0 * o.dt)));
        /* Derived from accepted but extreme --u0 and --dt it can exceed
         * what --frame-every accepts (and what a step counter holds). */
        if (o.frame_every > 1e9)
            return bad("--dt", "with --u0 gives more than 1e9 steps per 0.5 radii of jet travel; "
                               "raise --dt or give --frame-every");
        if (2 * o.dj / o.u0 * o.window < 4 * o.frame_every * o.dt)
            return bad("--window", "is shorter than 4 frames; lengthen it or lower --frame-every");
        /* An option that would do nothing is a mistake worth saying. */
        if (option_given(&cli, "vtk-encoding") && o.vtk_every == 0)
            return bad("--vtk-encoding", "has no effect without --vtk-every K (no VTK files)");
        if (mkdir(o.out, 0777) != 0 && errno != EEXIST) {
            char msg[300];
            snprintf(msg, sizeof msg, "cannot create directory '%.200s': %s", o.out, strerror(errno));
            return bad("--out", msg);
        }
    }
    {
        const char *dir = resuming ? cli.resume : o.out, *flag = resuming ? "--resume" : "--out";
        struct stat stt;
        if (resuming && stat(dir, &stt) != 0) {
            char msg[300];
            snprintf(msg, sizeof msg, "cannot use '%.200s': %s", dir, strerror(errno));
            return bad(flag, msg);
        }
        if (stat(dir, &stt) != 0 || !S_ISDIR(stt.st_mode)) return bad(flag, "is not a directory");
        if (access(dir, W_OK) != 0) return bad(flag, "directory is not writable");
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
    gj_checkpoint *ck = NULL;
    char *cmdline = NULL;
    frame fr = {0};
    nozzle nz = {0};
    dvec bvals = {0};
    run_state rs = {0};
    uint64_t *cid_b = NULL;
    double *cb = NULL;
    size_t ccap = 0;
    double *fbuf = NULL, *prof_c = NULL, *prof_v = NULL, *cell_x = NULL, *cell_y = NULL;
    double *corr_r = NULL, *corr_C = NULL, *corr_g = NULL;
    char path[4096], ck_path[4096];
    int dir_lock = -1; /* held on the output directory for the whole run */
    FILE *f = NULL;
    afile af = {0};
    const double wall0 = now();
    scene sc;
    double transit = 0, t_window = 0, t_cap = 0, tj = 0;
    /* this process's record (results.json "timing") */
    double steps0 = 0, t0 = 0, ck_bytes = NAN, ck_secs = 0;
    size_t ck_saved = 0;

    if (gj_grains_create(&g) || gj_jet_create(&jet) || gj_target_create(&tg) ||
        gj_boundary_create(&bd) || gj_stepper_create(&stp) || gj_cone_create(&cone) ||
        gj_cone_create(&probe_cone) || gj_field_create(&fd) || gj_corr_create(&corr) ||
        gj_bhist_create(&bh) || gj_euler_create(&eu) || gj_pb_create(&pb) ||
        ((resuming || o.checkpoint_every > 0) && gj_checkpoint_create(&ck))) {
        fprintf(stderr, PROG ": out of memory creating the handles\n");
        rc = 1;
        goto done;
    }
    TRY(gj_stepper_attach(stp, tg, bd), gj_stepper_errmsg(stp));
    if (ck) {
        /* every handle the loop's future depends on; euler and pb hold no
         * state (parameters set before each use) */
        TRY(gj_checkpoint_add_grains(ck, g, NULL), gj_checkpoint_errmsg(ck));
        TRY(gj_checkpoint_add_stepper(ck, stp, NULL), gj_checkpoint_errmsg(ck));
        TRY(gj_checkpoint_add_target(ck, tg, NULL), gj_checkpoint_errmsg(ck));
        TRY(gj_checkpoint_add_boundary(ck, bd, NULL), gj_checkpoint_errmsg(ck));
        TRY(gj_checkpoint_add_jet(ck, jet, NULL), gj_checkpoint_errmsg(ck));
        TRY(gj_checkpoint_add_field(ck, fd, NULL), gj_checkpoint_errmsg(ck));
        TRY(gj_checkpoint_add_corr(ck, corr, NULL), gj_checkpoint_errmsg(ck));
        TRY(gj_checkpoint_add_bhist(ck, bh, NULL), gj_checkpoint_errmsg(ck));
        TRY(gj_checkpoint_add_cone(ck, probe_cone, "probe"), gj_checkpoint_errmsg(ck));
        TRY(gj_checkpoint_add_cone(ck, cone, "measure"), gj_checkpoint_errmsg(ck));
    }

    if (resuming) {
        /* The handles are fresh: the load brings their parameters and state,
         * the user bytes the scene's options and the loop's state. Anything
         * wrong with the file is exit 2 (nothing run, nothing written). */
        snprintf(ck_path, sizeof ck_path, "%s/checkpoint.gjk", cli.resume);
        char msg[4600];
        if (access(ck_path, F_OK) != 0) {
            snprintf(msg, sizeof msg,
                     "no checkpoint in '%.200s' (%.200s: %s); was the run started with "
                     "--checkpoint-every?",
                     cli.resume, ck_path, strerror(errno));
            rc = bad("--resume", msg);
            goto done;
        }
        gj_status st = gj_checkpoint_load(ck, ck_path);
        size_t usize = 0;
        unsigned char *ubytes = NULL;
        if (st == GJ_OK) gj_checkpoint_user_size(ck, &usize);
        if (st == GJ_OK && !(ubytes = malloc(usize ? usize : 1))) st = GJ_ERR_NOMEM;
        if (st == GJ_OK) st = gj_checkpoint_user_data(ck, ubytes, usize);
        if (st != GJ_OK) {
            free(ubytes);
            snprintf(msg, sizeof msg, "cannot resume from %.200s: %.400s", ck_path,
                     gj_checkpoint_errmsg(ck));
            rc = bad("--resume", msg);
            goto done;
        }
        nozzle_saved nzs;
        char why[512];
        o = options_default();
        int dec = state_decode(ubytes, usize, &o, &cmdline, &rs, &nzs, why, sizeof why);
        if (dec == 0) {
            double stepper_steps = -1;
            uint64_t injected = 0;
            gj_stepper_diagnostic(stp, "steps", &stepper_steps);
            gj_jet_injected(jet, &injected);
            if (stepper_steps != rs.steps) {
                snprintf(why, sizeof why, "its loop is at step %.0f, its stepper at %.0f",
                         rs.steps, stepper_steps);
                dec = -1;
            } else {
                dec = nozzle_restore(&nz, &nzs, g, injected, why, sizeof why);
            }
        }
        free(ubytes);
        if (dec == 0 && 2 * o.dj / o.u0 * o.window < 4 * o.frame_every * o.dt) {
            snprintf(why, sizeof why, "its --window is shorter than 4 frames");
            dec = -1;
        }
        if (dec == 0) {
            /* The loop's clocks and sums must be where a run puts them: a
             * NaN or far-off time would never close a quarter or a window
             * (the run would not end), a negative count is no count. */
            const double t_win = 2 * o.dj / o.u0 * o.window, quarter = t_win / 4;
            const double tiny = 1e-6 * quarter;
            const double counts[] = {rs.collisions, rs.q_n,           rs.q_frames, rs.n_sum_win,
                                     rs.frames_measured, rs.max_end, rs.max_end_measure};
            const char *wrong = NULL;
            for (size_t k = 0; k < sizeof counts / sizeof counts[0]; k++)
                if (!(isfinite(counts[k]) && counts[k] >= 0)) wrong = "a count or sum of the loop";
            if (!wrong && !rs.measuring &&
                !(rs.next_quarter > rs.t - tiny && rs.next_quarter <= rs.t + quarter + tiny))
                wrong = "the time the probe quarter ends";
            if (!wrong && rs.measuring &&
                !(rs.next_window > rs.t - tiny && rs.next_window <= rs.t + t_win + tiny))
                wrong = "the time the window ends";
            if (!wrong && rs.steady && !(isfinite(rs.t_steady) && rs.t_steady <= rs.t + tiny))
                wrong = "the steady state's time";
            if (wrong) {
                snprintf(why, sizeof why, "%s is out of range", wrong);
                dec = -1;
            }
        }
        if (dec != 0) {
            snprintf(msg, sizeof msg, "cannot resume from %.200s: %s", ck_path, why);
            rc = bad("--resume", msg);
            goto done;
        }
        if ((rc = check_resume_args(&cli, &o, cmdline)) != 0) goto done;
        /* the session's options are this command line's; --checkpoint-every
         * goes on as before unless given again */
        o.out = cli.resume;
        o.quiet = cli.quiet;
        o.stop_after = cli.stop_after;
        if (option_given(&cli, "checkpoint-every")) o.checkpoint_every = cli.checkpoint_every;
        steps0 = rs.steps;
        t0 = rs.t;
    } else {
        cmdline = scene_command_line(&cli);
        if (!cmdline) {
            fprintf(stderr, PROG ": out of memory\n");
            rc = 1;
            goto done;
        }
    }
    snprintf(ck_path, sizeof ck_path, "%s/checkpoint.gjk", o.out);
    /* One process per directory: two runs (or resumes) writing the same
     * outputs and checkpoint would interleave them. flock() goes with the
     * process, so a killed run leaves no lock behind. */
    dir_lock = open(o.out, O_RDONLY | O_DIRECTORY);
    if (dir_lock < 0 || flock(dir_lock, LOCK_EX | LOCK_NB) != 0) {
        int busy = dir_lock >= 0 && errno == EWOULDBLOCK;
        fprintf(stderr, PROG ": %s: %s\n", o.out,
                busy ? "another granjet-jet is writing this directory" : strerror(errno));
        rc = busy ? 2 : 1;
        goto done;
    }
    /* A new run in a directory drops an earlier run's checkpoint: --resume
     * there would continue that run and overwrite this one's outputs. */
    if (!resuming && remove(ck_path) != 0 && errno != ENOENT) {
        fprintf(stderr, PROG ": cannot remove the earlier run's %s: %s\n", ck_path,
                strerror(errno));
        rc = 1;
        goto done;
    }
    layout(&o, &sc);
    transit = sc.dj / o.u0; /* D_j / U0 */
    t_window = o.window * transit;
    t_cap = o.max_time * transit;
    remove_stale_temps(o.out);
    if (o.vtk_every > 0 && (gj_vtk_create(&vtk) || gj_pvd_create(&pvd))) {
        fprintf(stderr, PROG ": out of memory creating the handles\n");
        rc = 1;
        goto done;
    }
    if (vtk) TRY(gj_vtk_set(vtk, "encoding", o.vtk_encoding), gj_vtk_errmsg(vtk));
    {
        double area = o.phi * sc.dj * (sc.ymax - sc.ymin) / (PI * (1 + o.p * o.p / 12));
        TRY(gj_grains_reserve(g, (size_t)(2 * area) + 1024), gj_grains_errmsg(g));
    }

    if (resuming) {
        /* The loaded handles must hold the physics the checkpoint's options
         * describe: a file whose two disagree would run one scene and report
         * another. */
        struct {
            const char *flag;
            double want;
            gj_status st;
            double got;
        } same[] = {{"--dt", o.dt, 0, 0},        {"--sweeps", o.sweeps, 0, 0},
                    {"--tolerance", o.tolerance, 0, 0}, {"--passes", o.passes, 0, 0},
                    {"--eps", o.eps, 0, 0},      {"--mu", o.mu, 0, 0},
                    {"--beta0", o.beta0, 0, 0},  {"--u0", o.u0, 0, 0},
                    {"--phi", o.phi, 0, 0},      {"--p", o.p, 0, 0},
                    {"--seed", o.seed, 0, 0},    {"--dj (the jet's width in radii)", sc.dj, 0, 0}};
        const char *stepper_names[] = {"dt", "sweeps", "tolerance", "passes", "eps", "mu", "beta0"};
        const char *jet_names[] = {"u0", "phi", "p", "seed", "width"};
        for (size_t k = 0; k < 7; k++) same[k].st = gj_stepper_get(stp, stepper_names[k], &same[k].got);
        for (size_t k = 0; k < 5; k++) same[7 + k].st = gj_jet_get(jet, jet_names[k], &same[7 + k].got);
        for (size_t k = 0; k < sizeof same / sizeof same[0]; k++)
            if (same[k].st != GJ_OK || same[k].got != same[k].want) {
                char msg[600];
                snprintf(msg, sizeof msg,
                         "cannot resume from %.200s: its %s is %.17g in the options but %.17g in the "
                         "loaded handles",
                         ck_path, same[k].flag, same[k].want, same[k].got);
                rc = bad("--resume", msg);
                goto done;
            }
    }
    if (!resuming) {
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
        TRY(gj_jet_fill(jet, g, sc.top + 2 * sc.rmax_grain), gj_jet_errmsg(jet));
        gj_jet_diagnostic(jet, "time", &tj);
        if (nozzle_apply(&nz, g, tj, sc.y_exit, o.u0, 0)) {
            fprintf(stderr, PROG ": nozzle: %s\n", gj_grains_errmsg(g));
            rc = 1;
            goto done;
        }
    } else {
        gj_jet_diagnostic(jet, "time", &tj);
    }

    /* VTK snapshots (--vtk-every): the collection is valid on disc after
     * every snapshot, so an interrupted run still opens in ParaView; a
     * resumed run lists again the snapshots up to its checkpoint (it writes
     * those after it again as it passes them). */
    const uint64_t vtk_every = (uint64_t)o.vtk_every;
    char vtk_name[64];
    if (vtk_every) {
        snprintf(path, sizeof path, "%s/jet.pvd", o.out);
        TRY(gj_pvd_open(pvd, path), gj_pvd_errmsg(pvd));
        if (!resuming) {
            snprintf(path, sizeof path, "%s/snapshot_%06d.vtp", o.out, 0);
            TRY(gj_vtk_write_grains(vtk, g, path), gj_vtk_errmsg(vtk));
            if (dvec_push(&rs.vtk_times, 0.0)) {
                fprintf(stderr, PROG ": out of memory\n");
                rc = 1;
                goto done;
            }
        }
        for (size_t k = 0; k < rs.vtk_times.n; k++) {
            snprintf(vtk_name, sizeof vtk_name, "snapshot_%06llu.vtp",
                     (unsigned long long)(k * vtk_every));
            /* relative to jet.pvd */
            TRY(gj_pvd_add(pvd, rs.vtk_times.v[k], vtk_name), gj_pvd_errmsg(pvd));
        }
    }

    progress pr = {isatty(2), o.quiet, now(), 0, 0, steps0};
    pr.last = pr.start - 10;
    const double sort_cell = 2 * sc.rmax_grain;
    const uint64_t K = (uint64_t)o.frame_every;
    const size_t nwin = (size_t)o.windows;
    const double quarter_len = t_window / 4;
    const uint64_t ck_every = (uint64_t)o.checkpoint_every;
    if (!resuming) {
        /* the state of a new run */
        rs.win_psi = calloc(nwin, sizeof *rs.win_psi);
        rs.win_ab = calloc(nwin, sizeof *rs.win_ab);
        rs.win_t0 = calloc(nwin, sizeof *rs.win_t0);
        rs.win_t1 = calloc(nwin, sizeof *rs.win_t1);
        if (!rs.win_psi || !rs.win_ab || !rs.win_t0 || !rs.win_t1) {
            fprintf(stderr, PROG ": out of memory\n");
            rc = 1;
            goto done;
        }
        rs.book_ok = 1;
        rs.t_steady = NAN;
        rs.next_quarter = quarter_len;
        rs.q_valid = 1;
    }

    for (;;) {
        int frame_step = ((uint64_t)rs.steps + 1) % K == 0;
        if (rs.measuring && frame_step) TRY(gj_stepper_set(stp, "record_collisions", 1), gj_stepper_errmsg(stp));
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
        rs.t += h;
        rs.steps += 1;
        gj_stepper_diagnostic(stp, "collisions", &v);
        rs.collisions += v;
        gj_stepper_diagnostic(stp, "max_overlap_end", &v);
        rs.max_end = fmax(rs.max_end, v);
        if (rs.measuring) rs.max_end_measure = fmax(rs.max_end_measure, v);
        if ((uint64_t)rs.steps % 20 == 0) TRY(gj_grains_sort_spatial(g, sort_cell), gj_grains_errmsg(g));
        if (vtk_every && (uint64_t)rs.steps % vtk_every == 0) {
            snprintf(vtk_name, sizeof vtk_name, "snapshot_%06llu.vtp", (unsigned long long)rs.steps);
            snprintf(path, sizeof path, "%s/%s", o.out, vtk_name);
            TRY(gj_vtk_write_grains(vtk, g, path), gj_vtk_errmsg(vtk));
            TRY(gj_pvd_add(pvd, rs.t, vtk_name), gj_pvd_errmsg(pvd));
            if (dvec_push(&rs.vtk_times, rs.t)) {
                fprintf(stderr, "\n" PROG ": out of memory\n");
                rc = 1;
                goto done;
            }
        }

        if (frame_step) {
            if (frame_read(&fr, g) != 0) {
                fprintf(stderr, "\n" PROG ": out of memory reading the grains\n");
                rc = 1;
                goto done;
            }
            if (fr.n > rs.injected_max_grains) rs.injected_max_grains = fr.n;
            /* bookkeeping: the jet is the only source, the exits the only sink */
            uint64_t inj;
            double del;
            gj_jet_injected(jet, &inj);
            gj_stepper_diagnostic(stp, "deleted_total", &del);
            if (inj != (uint64_t)fr.n + (uint64_t)del) rs.book_ok = 0;
            if (!rs.measuring) {
                TRY(gj_cone_accumulate(probe_cone, fr.n, fr.x, fr.y, fr.vx, fr.vy, fr.m),
                    gj_cone_errmsg(probe_cone));
                rs.q_n += (double)fr.n;
                rs.q_frames += 1;
            } else {
                TRY(gj_cone_accumulate(cone, fr.n, fr.x, fr.y, fr.vx, fr.vy, fr.m), gj_cone_errmsg(cone));
                TRY(gj_field_accumulate(fd, g), gj_field_errmsg(fd));
                TRY(gj_corr_accumulate(corr, g), gj_corr_errmsg(corr));
                rs.frames_measured += 1;
                rs.n_sum_win += (double)fr.n;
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
                rs.b_sampled += bvals.n;
                bvals.n = 0;
            }
        }

        if (!rs.measuring && rs.t >= rs.next_quarter - 1e-9 * quarter_len) {
            /* close a quarter of the probe window */
            if (gj_cone_close_window(probe_cone) == GJ_OK) {
                double ab;
                gj_cone_window(probe_cone, 0, &rs.q_psi[rs.quarter], &ab);
                gj_cone_reset(probe_cone);
            } else {
                rs.q_valid = 0; /* no grain past the cut yet */
                gj_cone_reset(probe_cone);
            }
            rs.quarter++;
            rs.next_quarter += quarter_len;
            if (rs.quarter == 4) {
                if (rs.nprobes == rs.probe_cap) {
                    rs.probe_cap = rs.probe_cap ? 2 * rs.probe_cap : 16;
                    probe *np = realloc(rs.probes, rs.probe_cap * sizeof *np);
                    if (!np) {
                        fprintf(stderr, "\n" PROG ": out of memory\n");
                        rc = 1;
                        goto done;
                    }
                    rs.probes = np;
                }
                probe *pk = &rs.probes[rs.nprobes++];
                pk->t_end = rs.t;
                pk->valid = rs.q_valid;
                pk->grains = rs.q_frames > 0 ? rs.q_n / rs.q_frames : 0;
                if (rs.q_valid) {
                    double m, sd;
                    mean_sd(rs.q_psi, 4, &m, &sd);
                    pk->psi0 = m;
                    pk->psi0_se = sd / 2;
                } else {
                    pk->psi0 = pk->psi0_se = NAN;
                }
                rs.quarter = 0;
                rs.q_valid = 1;
                rs.q_n = rs.q_frames = 0;
                /* the steady-state rule (usage text, doc/jet.md) */
                if (rs.nprobes >= 2) {
                    probe *a = &rs.probes[rs.nprobes - 2], *b2 = &rs.probes[rs.nprobes - 1];
                    if (a->valid && b2->valid &&
                        fabs(b2->psi0 - a->psi0) <=
                            2 * sqrt(a->psi0_se * a->psi0_se + b2->psi0_se * b2->psi0_se) &&
                        fabs(b2->grains - a->grains) <= 0.02 * b2->grains) {
                        rs.steady = 1;
                        rs.measuring = 1;
                        rs.t_steady = rs.t;
                        rs.next_window = rs.t + t_window;
                        rs.win_t0[0] = rs.t;
                        gj_cone_reset(cone);
                    }
                }
                if (!rs.steady && rs.t >= t_cap) break;
            }
        }
        if (rs.measuring && rs.t >= rs.next_window - 1e-9 * t_window) {
            TRY(gj_cone_close_window(cone), gj_cone_errmsg(cone));
            gj_cone_window(cone, rs.win_done, &rs.win_psi[rs.win_done], &rs.win_ab[rs.win_done]);
            rs.win_t1[rs.win_done] = rs.t;
            rs.win_done++;
            if (rs.win_done == nwin) break;
            rs.win_t0[rs.win_done] = rs.t;
            rs.next_window += t_window;
        }

        /* progress: settling is estimated as two probe windows past the
         * flow's transit through the domain */
        {
            double settle_est = rs.measuring ? rs.t_steady
                                             : fmax(rs.t + t_window,
                                                    (sc.ymax - sc.ymin) / o.u0 * 1.5 + 2 * t_window);
            double total = settle_est + (double)nwin * t_window;
            double wall = now() - pr.start, frac = rs.t / total;
            double eta = rs.t - t0 > 0.01 * total ? wall * (total - rs.t) / (rs.t - t0) : NAN;
            char label[64];
            if (rs.measuring)
                snprintf(label, sizeof label, "window %zu/%zu", rs.win_done + 1, nwin);
            else
                snprintf(label, sizeof label, "settling");
            size_t ng;
            gj_grains_count(g, &ng);
            progress_show(&pr, 0, frac, label, rs.t, rs.steps, ng, eta);
        }

        /* Between two steps, all state settled: a checkpoint here resumes
         * into the next iteration exactly as this process would go on. */
        if (ck_every && (uint64_t)rs.steps % ck_every == 0) {
            double w0 = now();
            if (checkpoint_write(ck, ck_path, &o, cmdline, &rs, &nz, g) != 0) {
                rc = 1;
                goto done;
            }
            ck_secs += now() - w0;
            ck_saved++;
            struct stat cst;
            if (stat(ck_path, &cst) == 0) ck_bytes = (double)cst.st_size;
        }
        if (o.stop_after > 0 && rs.steps >= o.stop_after) {
            progress_end(&pr);
            fprintf(stderr, PROG ": stopped after step %.0f (--stop-after-steps)%s%s\n", rs.steps,
                    ck_saved ? "; continue with --resume " : "", ck_saved ? o.out : "");
            rc = 3;
            goto done;
        }
    }
    progress_show(&pr, 1, rs.steady ? 1.0 : rs.t / t_cap, rs.steady ? "done" : "not steady", rs.t, rs.steps, fr.n, 0);
    progress_end(&pr);
    const double wall = now() - wall0;

    /* ---- results ---- */
    double psi_m = NAN, psi_sd = NAN, ab_m = NAN, ab_sd = NAN;
    if (rs.steady) TRY(gj_cone_summary(cone, &psi_m, &psi_sd, &ab_m, &ab_sd), gj_cone_errmsg(cone));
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
        if (rs.steady) gj_field_deadzone(fd, dz_names[k], &dz[k]);
    }
    double ell = NAN, ell_err = NAN, ell_amp = NAN;
    size_t ell_used = 0;
    int corr_ok = rs.steady && gj_corr_decay(corr, &ell, &ell_err, &ell_amp, &ell_used) == GJ_OK;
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
    if (rs.steady) {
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
    for (size_t k = 0; k < rs.win_done; k++)
        fprintf(f, "%zu,%.17g,%.17g,%.17g,%.17g\n", k, rs.win_t0[k], rs.win_t1[k], rs.win_psi[k] * DEG, rs.win_ab[k]);
    if (afile_commit(&af)) { f = NULL; goto io_error; }
    f = NULL;
    snprintf(path, sizeof path, "%s/steady.csv", o.out);
    if (!(f = afile_open(&af, path))) goto io_error;
    fputs("probe,t_end,psi0_deg,psi0_se_deg,grains\n", f);
    for (size_t k = 0; k < rs.nprobes; k++) {
        fprintf(f, "%zu,%.17g,", k, rs.probes[k].t_end);
        if (rs.probes[k].valid)
            fprintf(f, "%.17g,%.17g", rs.probes[k].psi0 * DEG, rs.probes[k].psi0_se * DEG);
        else
            fputs(",", f);
        fprintf(f, ",%.17g\n", rs.probes[k].grains);
    }
    if (afile_commit(&af)) { f = NULL; goto io_error; }
    f = NULL;

    /* ---- pictures ---- */
    int pictures = 0;
#ifdef GJ_HAVE_CAIRO
    snprintf(path, sizeof path, "%s/snapshot.png", o.out);
    if (picture_snapshot(path, &fr, &o, &sc, title, rs.t) != 0) rc = 1;
    if (rs.steady) {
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
    fprintf(f, ", \"vtk_encoding\": \"%s\"", vtk_encoding_names[o.vtk_encoding]);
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
    fprintf(f, "\n  },\n  \"steady_state\": {\n    \"reached\": %s, \"time\": ", rs.steady ? "true" : "false");
    json_num(f, rs.t_steady);
    fprintf(f, ", \"time_in_transits\": ");
    json_num(f, rs.t_steady / transit);
    fprintf(f, ",\n    \"probes\": [");
    for (size_t k = 0; k < rs.nprobes; k++) {
        fprintf(f, "%s\n      {\"t_end\": ", k ? "," : "");
        json_num(f, rs.probes[k].t_end);
        fprintf(f, ", \"psi0_deg\": ");
        json_num(f, rs.probes[k].psi0 * DEG);
        fprintf(f, ", \"psi0_se_deg\": ");
        json_num(f, rs.probes[k].psi0_se * DEG);
        fprintf(f, ", \"grains\": ");
        json_num(f, rs.probes[k].grains);
        fprintf(f, "}");
    }
    fprintf(f, "\n    ]\n  },\n  \"cone\": {\n    \"windows\": [");
    for (size_t k = 0; k < rs.win_done; k++) {
        fprintf(f, "%s\n      {\"t_start\": ", k ? "," : "");
        json_num(f, rs.win_t0[k]);
        fprintf(f, ", \"t_end\": ");
        json_num(f, rs.win_t1[k]);
        fprintf(f, ", \"psi0_deg\": ");
        json_num(f, rs.win_psi[k] * DEG);
        fprintf(f, ", \"a_minus_b\": ");
        json_num(f, rs.win_ab[k]);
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
    json_num(f, rs.frames_measured);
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
            rs.book_ok && book_end ? "true" : "false", rs.injected_max_grains);
    fprintf(f, "  \"run\": {\"time\": ");
    json_num(f, rs.t);
    fprintf(f, ", \"steps\": %.0f, \"collisions\": %.0f, \"max_overlap_end\": ", rs.steps, rs.collisions);
    json_num(f, rs.max_end);
    fprintf(f, ", \"max_overlap_end_measured\": ");
    json_num(f, rs.max_end_measure);
    fprintf(f, ", \"pictures\": %s},\n", pictures ? "true" : "false");
    fprintf(f, "  \"timing\": {\"wall_time_s\": ");
    json_num(f, wall);
    fprintf(f, ", \"steps_per_s\": ");
    json_num(f, (rs.steps - steps0) / wall);
    fprintf(f, ", \"resumed_from_step\": ");
    json_num(f, resuming ? steps0 : NAN);
    fprintf(f, ", \"checkpoint_every\": %.0f, \"checkpoints_saved\": %zu, \"checkpoint_bytes\": ",
            o.checkpoint_every, ck_saved);
    json_num(f, ck_bytes);
    fprintf(f, ", \"checkpoint_save_s\": ");
    json_num(f, ck_saved ? ck_secs / (double)ck_saved : NAN);
    fprintf(f, "}\n}\n");
    if (afile_commit(&af)) { f = NULL; goto io_error; }
    f = NULL;

    /* ---- summary ---- */
    printf(PROG " %s: %s\n", gj_version_string(), title);
    printf("  domain [%.0f, %.0f] x [%.0f, %.0f], jet enters at y = %.0f, target face at y = %.0f;\n"
           "  cone: grains %s\n",
           sc.xmin, sc.xmax, sc.ymin, sc.ymax, sc.y_inject, sc.top,
           sc.lateral ? "beyond |x| >= cut_dx (lateral mode)" : "below the cut y <= cut_y");
    if (rs.steady) {
        printf("  steady state at t = %.1f (%.2f D_j/U0), from the data; %zu windows of %.1f\n",
               rs.t_steady, rs.t_steady / transit, nwin, t_window);
        printf("  Psi0        = %.2f +- %.2f deg   (windows:", psi_m * DEG, psi_sd * DEG);
        for (size_t k = 0; k < rs.win_done; k++) printf(" %.2f", rs.win_psi[k] * DEG);
        printf(")\n  A - B       = %.4f +- %.4f\n", ab_m, ab_sd);
    } else {
        printf("  NOT STEADY: no steady state within --max-time %g D_j/U0 (t = %.1f);\n"
               "  see steady.csv; lengthen --max-time or --window\n", o.max_time, rs.t);
    }
    printf("  paper       A - B = 0.35 (Psi0 = %.2f deg at chi = %g)\n", psi_paper * DEG, o.chi);
    printf("  ideal fluid Psi0 = %.2f deg, A = %.4f, B = 0 (2D Euler at chi = %g)\n",
           theta_euler * DEG, a_euler, o.chi);
    if (rs.steady)
        printf("  deadzone    height %.2f radii above the face (%.3f D_j)\n", dz[0], dz[0] / sc.dj);
    printf("  grains      %zu in domain, %llu injected, %.0f deleted, %zu frozen; "
           "injected = in domain + deleted: %s\n",
           fr.n, (unsigned long long)injected, deleted, frozen,
           rs.book_ok && book_end ? "exact" : "VIOLATED");
    printf("  collisions  %.0f; largest overlap left at a step's end %.2g radii\n", rs.collisions, rs.max_end);
    if (corr_ok) printf("  C(r) decay  %.2f +- %.2f radii (incoming jet)\n", ell, ell_err);
    if (bh_ok)
        printf("  b histogram %llu collisions vs P(b) at lambda = %.3f: chi2 = %.4g, dof %.0f, "
               "p = %.3g\n", (unsigned long long)btotal, lambda, chi2, dof, pval);
    if (resuming)
        printf("  wall time   %.1f s (resumed at step %.0f of %.0f, %.0f steps/s)\n", wall, steps0,
               rs.steps, (rs.steps - steps0) / wall);
    else
        printf("  wall time   %.1f s (%.0f steps, %.0f steps/s)\n", wall, rs.steps, rs.steps / wall);
    if (ck_saved)
        printf("  checkpoint  %zu saved every %llu steps, the last of %.0f bytes in %s; %.1f ms "
               "per save\n",
               ck_saved, (unsigned long long)ck_every, ck_bytes, ck_path,
               1e3 * ck_secs / (double)ck_saved);
#ifdef GJ_HAVE_CAIRO
    printf("  output      %s/ (results.json, CSV, PNG)\n", o.out);
#else
    printf("  output      %s/ (results.json, CSV; no PNG: built without cairo)\n", o.out);
#endif
    if (vtk_every)
        printf("  VTK         %zu snapshots every %llu steps in %s/jet.pvd%s (%s)\n",
               rs.vtk_times.n, (unsigned long long)vtk_every, o.out,
               rs.steady ? ", fields.vti" : "", vtk_encoding_names[o.vtk_encoding]);
    if (!rs.steady) rc = 1;
    goto done;

io_error:
    fprintf(stderr, PROG ": cannot write %s: %s\n", path, strerror(errno));
    afile_abort(&af);
    rc = 1;
done:
    if (dir_lock >= 0) close(dir_lock); /* the lock goes with it */
    gj_checkpoint_destroy(ck);
    free(cmdline);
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
    run_state_free(&rs);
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
