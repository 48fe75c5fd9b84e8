/* granjet-jet: the granular jet impact from the command line. A thin
 * program over the library's experiment (granjet/impact.h): the options
 * are the experiment's parameters (names, bounds, choices and docs from its
 * own table), plus where to write, progress on stderr, VTK snapshots,
 * checkpoints, and the pictures (jet_pictures.c). doc/jet.md. */
#define _POSIX_C_SOURCE 200809L /* isatty, mkdir, flock, clock_gettime under c_std=c11 */
#include <granjet/granjet.h>

#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "jet_pictures.h"

#define PROG "granjet-jet"
#define CK_NAME "checkpoint.gjk"
#define SESSION_TAG "granjet-jet session 1:"

static const char usage_head[] =
    "usage: " PROG " [options]\n"
    "A jet of D_j grain diameters hits a target of width chi D_j; runs until the outflow\n"
    "is steady, then measures the cone angle Psi0 and A - B over time windows (the\n"
    "library's gj_impact; doc/jet.md). Lengths in mean grain radii (diameter 2) unless\n"
    "said; times in time units (radius / speed unit) unless said in D_j/U0.\n"
    "\n"
    "The experiment (option = parameter of granjet/impact.h, '-' for '_'):\n";
static const char usage_tail[] =
    "Output:\n"
    "  --out DIR         output directory, created if missing (default results)\n"
    "  --vtk-every K     also write VTK files for ParaView: the grains every K steps from step 0\n"
    "                    (snapshot_<step>.vtp, listed with their times in jet.pvd) and, once\n"
    "                    steady, the time-averaged fields (fields.vti); default 0: none\n"
    "  --vtk-encoding E  base64 | binary | ascii (default base64: bit-exact plain XML text,\n"
    "                    which Debian 12's ParaView opens as installed; doc/output.md)\n"
    "  --quiet           no progress on stderr\n"
    "Checkpoints (doc/jet.md):\n"
    "  --checkpoint-every K  save the whole run every K steps to DIR/" CK_NAME ", atomically;\n"
    "                    default 0: none. A new run in DIR removes an older checkpoint\n"
    "  --resume DIR      continue the run saved in DIR to its end, writing the same files as the\n"
    "                    run without interruption; a scene option given again must repeat its\n"
    "                    value (else exit 2); --quiet, --checkpoint-every, --stop-after-steps free\n"
    "  --stop-after-steps N  stop after step N without results, exit status 3 (for tests)\n"
    "\n"
    "Steady state (from the data, no fixed step count): probe windows of the measurement\n"
    "length, 4 quarters each with a Psi0; steady when two successive probe windows agree\n"
    "within 2 standard errors and the grains in the domain within 2 % (impact.h).\n"
    "Writes results.json, fields.csv, profile_*.csv, cone_windows.csv, steady.csv, corr.csv,\n"
    "bhist.csv and (with cairo) snapshot.png and l1_map.png into DIR, each atomically.\n"
    "Exit status: 0 done, 2 bad arguments or a checkpoint that cannot be resumed (nothing\n"
    "run), 1 failure at run time (or no steady state before --max-time), 3 stopped.\n";

/* ---- Options ------------------------------------------------------------- */

/* What this process does besides the experiment: where it writes, what it
 * shows. The VTK options belong to the run (a resume continues them). */
typedef struct {
    const char *out, *resume;
    double checkpoint_every, stop_after, vtk_every;
    char encoding[16];
    int quiet, given_checkpoint_every, given_out, given_encoding;
    const char *given[64]; /* the run's options on the command line (a resume repeats them) */
    size_t ngiven;
} session;

static int bad(const char *flag, const char *what)
{
    fprintf(stderr, PROG ": %s%s%s\n(try '" PROG " --help')\n", flag ? flag : "", flag ? ": " : "",
            what);
    return 2;
}

/* A whole number in [0, 1e15] for a session option. */
static int count_value(const char *flag, const char *text, double *out)
{
    char *end;
    *out = strtod(text, &end);
    if (end != text && *end == '\0' && *out >= 0 && *out <= 1e15 && *out == floor(*out)) return 0;
    return bad(flag, "takes a whole number in [0, 1e15]");
}

/* One option of the session, or 1 if `name` is none of them. */
static int session_option(session *s, const char *flag, const char *value)
{
    const char *name = flag + 2;
    if (strcmp(name, "out") == 0) s->out = value, s->given_out = 1;
    else if (strcmp(name, "resume") == 0) s->resume = value;
    else if (strcmp(name, "checkpoint-every") == 0) {
        s->given_checkpoint_every = 1;
        return count_value(flag, value, &s->checkpoint_every);
    } else if (strcmp(name, "stop-after-steps") == 0)
        return count_value(flag, value, &s->stop_after);
    else if (strcmp(name, "vtk-every") == 0)
        return count_value(flag, value, &s->vtk_every);
    else if (strcmp(name, "vtk-encoding") == 0) { /* the writer's own names */
        gj_vtk *v = NULL;
        gj_status st = gj_vtk_create(&v) ? GJ_ERR_NOMEM : gj_vtk_set_text(v, "encoding", value);
        int rc = st == GJ_OK ? 0 : bad(flag, v ? gj_vtk_errmsg(v) : "out of memory");
        gj_vtk_destroy(v);
        if (rc) return rc;
        snprintf(s->encoding, sizeof s->encoding, "%s", value);
        s->given_encoding = 1;
    } else
        return 1;
    if (*value == '\0') return bad(flag, "needs a non-empty value");
    return 0;
}

/* The experiment's parameter of option --some-name: some_name. */
static void param_of(const char *flag, char *name, size_t size)
{
    snprintf(name, size, "%s", flag + 2);
    for (char *c = name; *c; c++) *c = *c == '-' ? '_' : *c;
}

/* Parses argv: the scene into imp, the rest into *s. 0, 2 (message
 * printed) or -1 for --help. */
static int parse_args(int argc, char **argv, gj_impact *imp, session *s)
{
    for (int i = 1; i < argc; i++) {
        const char *arg = argv[i];
        if (strcmp(arg, "--help") == 0 || strcmp(arg, "-h") == 0) return -1;
        if (strncmp(arg, "--", 2) != 0) return bad(arg, "unexpected argument");
        char flag[64], name[64];
        const char *eq = strchr(arg, '=');
        size_t len = eq ? (size_t)(eq - arg) : strlen(arg);
        snprintf(flag, sizeof flag, "%.*s", (int)(len < 63 ? len : 63), arg);
        if (strcmp(flag, "--quiet") == 0) {
            if (eq) return bad(flag, "takes no value");
            s->quiet = 1;
            continue;
        }
        const char *value = eq ? eq + 1 : i + 1 < argc && strncmp(argv[i + 1], "--", 2) ? argv[++i] : NULL;
        if (!value) return bad(flag, "needs a value");
        int rc = session_option(s, flag, value);
        if (rc > 1) return rc;
        param_of(flag, name, sizeof name);
        gj_status st = rc == 1 ? gj_impact_set_text(imp, name, value) : GJ_OK;
        if (st == GJ_ERR_UNKNOWN_PARAM) return bad(flag, "unknown option");
        if (st != GJ_OK) return bad(flag, gj_impact_errmsg(imp));
        if (rc != 1 && strncmp(flag, "--vtk-", 6) != 0) continue;
        if (s->ngiven == sizeof s->given / sizeof *s->given) return bad(flag, "64 options at most");
        s->given[s->ngiven++] = arg;
    }
    return 0;
}

static void print_usage(gj_impact *imp)
{
    fputs(usage_head, stdout);
    size_t n;
    gj_impact_param_count(imp, &n);
    for (size_t k = 0; k < n; k++) {
        const char *name, *doc, *choice;
        char flag[64], def[64], range[128] = "";
        int kind, lo_open, hi_open;
        double lo, hi;
        gj_impact_param_name(imp, k, &name);
        gj_impact_param_doc(imp, name, &doc);
        gj_impact_param_info(imp, name, &kind, &lo_open, &hi_open);
        gj_impact_param_bounds(imp, name, &lo, &hi);
        gj_impact_get_text(imp, name, def, sizeof def);
        snprintf(flag, sizeof flag, "--%s", name);
        for (char *c = flag; *c; c++) *c = *c == '_' ? '-' : *c;
        size_t used = 0;
        for (size_t c = 0; kind == GJ_PARAM_KIND_CHOICE && !gj_impact_param_choice(imp, name, c, &choice); c++)
            used += (size_t)snprintf(range + used, sizeof range - used, "%s%s", c ? " | " : "", choice);
        if (kind != GJ_PARAM_KIND_CHOICE)
            snprintf(range, sizeof range, "%s%g, %g%s", lo_open ? "(" : "[", lo, hi, hi_open ? ")" : "]");
        printf("  %-17s %s\n  %17s (%s; default %s)\n", flag, doc, "", range, def);
    }
    fputs(usage_tail, stdout);
}

/* ---- Small helpers ------------------------------------------------------- */

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static double result(gj_impact *imp, const char *name)
{
    double v; /* NaN when not available */
    return gj_impact_result(imp, name, &v), v;
}

/* ---- Progress on stderr: a bar on a terminal, plain lines otherwise ------ */

typedef struct {
    gj_impact *imp;
    const session *s;
    gj_checkpoint *ck;
    gj_vtk *vtk;
    gj_pvd *pvd;
    const char *ck_path;
    char user[200]; /* the session's options, saved with each checkpoint */
    int tty, stopped, failed;
    double start, last, steps0, ck_secs;
    size_t last_len, ck_saved;
} run_ctx;

static void fmt_time(char *buf, size_t n, double s)
{
    long v = isfinite(s) && s >= 0 && s < 1e9 ? lround(s) : -1;
    if (v < 0) snprintf(buf, n, "--:--");
    else snprintf(buf, n, "%ld:%02ld:%02ld", v / 3600, v / 60 % 60, v % 60);
}

static void progress_show(run_ctx *c, int force, double done, double total)
{
    double wall = now(), nwin = 0;
    if (c->s->quiet || (!force && wall - c->last < (c->tty ? 0.25 : 5.0))) return;
    c->last = wall;
    const double frac = total > 0 ? fmin(done / total, 1.0) : 0;
    const double rate = (done - c->steps0) / fmax(wall - c->start, 1e-9);
    char label[64], eta[32], elapsed[32], bar[31];
    fmt_time(eta, sizeof eta, done - c->steps0 > 0.01 * total ? (total - done) / rate : NAN);
    fmt_time(elapsed, sizeof elapsed, wall - c->start);
    gj_impact_get(c->imp, "windows", &nwin);
    if (result(c->imp, "finished"))
        snprintf(label, sizeof label, result(c->imp, "steady_reached") ? "done" : "not steady");
    else if (result(c->imp, "steady_reached"))
        snprintf(label, sizeof label, "window %.0f/%.0f", result(c->imp, "windows_done") + 1, nwin);
    else
        snprintf(label, sizeof label, "settling");
    const double t = result(c->imp, "time"), grains = result(c->imp, "grains_in_domain");
    for (int k = 0; k < 30; k++) bar[k] = k < (int)(frac * 30) ? '#' : '.';
    bar[30] = '\0';
    if (c->tty) {
        int len = fprintf(stderr, "\r[%s] %3.0f%% %s t=%.1f %.0f grains %.0f steps/s ETA %s", bar,
                          100 * frac, label, t, grains, rate, eta);
        for (size_t k = (size_t)len; k < c->last_len; k++) fputc(' ', stderr);
        c->last_len = (size_t)len;
    } else {
        fprintf(stderr, PROG ": %3.0f%% %s t=%.1f, %.0f grains, %.0f steps/s, elapsed %s, ETA %s\n",
                100 * frac, label, t, grains, rate, elapsed, eta);
    }
    fflush(stderr);
}

static void progress_end(run_ctx *c)
{
    if (!c->s->quiet && c->tty && c->last_len) fputc('\n', stderr);
    c->last_len = 0;
}

/* ---- Between steps: snapshots, progress, checkpoints --------------------- */

static int snapshot(run_ctx *c, uint64_t step)
{
    char name[64];
    gj_grains *g;
    snprintf(name, sizeof name, "snapshot_%06llu.vtp", (unsigned long long)step);
    gj_impact_grains(c->imp, &g);
    if (gj_pvd_add_grains(c->pvd, c->vtk, g, result(c->imp, "time"), name) == GJ_OK) return 0;
    fprintf(stderr, "\n" PROG ": %s\n", gj_pvd_errmsg(c->pvd));
    return -1;
}

static int save_checkpoint(run_ctx *c)
{
    double w0 = now();
    gj_status st = gj_checkpoint_set_user_data(c->ck, c->user, strlen(c->user));
    if (st == GJ_OK) st = gj_checkpoint_save(c->ck, c->ck_path);
    if (st != GJ_OK) {
        fprintf(stderr, "\n" PROG ": checkpoint: %s\n", gj_checkpoint_errmsg(c->ck));
        return -1;
    }
    c->ck_secs += now() - w0;
    c->ck_saved++;
    return 0;
}

/* gj_progress_fn: after every step. */
static int between_steps(void *user, uint64_t done, uint64_t total)
{
    run_ctx *c = user;
    const uint64_t vtk = (uint64_t)c->s->vtk_every, every = (uint64_t)c->s->checkpoint_every;
    if (vtk && done % vtk == 0 && snapshot(c, done) != 0) return c->failed = 1;
    progress_show(c, 0, (double)done, (double)total);
    if (result(c->imp, "finished")) return 0;
    if (every && done % every == 0 && save_checkpoint(c) != 0) return c->failed = 1;
    if (c->s->stop_after > 0 && (double)done >= c->s->stop_after) return c->stopped = 1;
    return 0;
}

/* ---- The summary ---------------------------------------------------------- */

static void summary(gj_impact *imp, const session *s, const run_ctx *c, const char *title,
                    double wall, int pictures)
{
#define R(name) result(imp, name)
    double chi, max_time;
    gj_impact_get(imp, "chi", &chi);
    gj_impact_get(imp, "max_time", &max_time);
    printf(PROG " %s: %s\n", gj_version_string(), title);
    if (R("steady_reached") && R("finished")) {
        printf("  steady state at t = %.1f (%.2f D_j/U0), from the data; %.0f windows of %.1f\n",
               R("steady_time"), R("steady_time") / R("transit_time"), R("windows_done"),
               R("window_time"));
        printf("  Psi0        = %.2f +- %.2f deg\n  A - B       = %.4f +- %.4f\n",
               R("psi0_deg_mean"), R("psi0_deg_std"), R("a_minus_b_mean"), R("a_minus_b_std"));
        printf("  deadzone    height %.2f radii above the face (%.3f D_j)\n",
               R("deadzone_height"), R("deadzone_height") / R("jet_width"));
    } else {
        printf("  NOT STEADY: no steady state within --max-time %g D_j/U0 (t = %.1f);\n"
               "  see steady.csv; lengthen --max-time or --window\n", max_time, R("time"));
    }
    printf("  paper       A - B = 0.35 (Psi0 = %.2f deg at chi = %g)\n"
           "  ideal fluid Psi0 = %.2f deg, A = %.4f, B = 0 (2D Euler at chi = %g)\n",
           R("paper_psi0_deg"), chi, R("ideal_fluid_psi0_deg"), R("ideal_fluid_a"), chi);
    printf("  grains      %.0f in domain, %.0f injected, %.0f deleted, %.0f frozen; "
           "injected = in domain + deleted: %s\n",
           R("grains_in_domain"), R("grains_injected"), R("grains_deleted"), R("grains_frozen"),
           R("bookkeeping_exact") ? "exact" : "VIOLATED");
    printf("  collisions  %.0f; largest overlap left at a step's end %.2g radii\n", R("collisions"),
           R("max_overlap_end"));
    if (isfinite(R("corr_decay_length")))
        printf("  C(r) decay  %.2f +- %.2f radii (incoming jet)\n", R("corr_decay_length"),
               R("corr_decay_length_err"));
    if (isfinite(R("bhist_chi2")))
        printf("  b histogram %.0f collisions vs P(b) at lambda = %.3f: chi2 = %.4g, dof %.0f, "
               "p = %.3g\n", R("bhist_collisions"), R("bhist_lambda"), R("bhist_chi2"),
               R("bhist_dof"), R("bhist_p_value"));
    printf("  wall time   %.1f s (", wall);
    if (s->resume) printf("resumed at step %.0f of ", c->steps0);
    printf("%.0f steps, %.0f steps/s)\n", R("steps"), (R("steps") - c->steps0) / wall);
    if (c->ck_saved)
        printf("  checkpoint  %zu saved every %.0f steps in %s, %.1f ms per save\n", c->ck_saved,
               s->checkpoint_every, c->ck_path, 1e3 * c->ck_secs / (double)c->ck_saved);
    printf("  output      %s/ (results.json, CSV%s)\n", s->out,
           pictures > 0 ? ", PNG" : pictures == 0 ? "; no PNG: built without cairo" : "; PNG failed");
    size_t snaps = 0;
    gj_pvd_count(c->pvd, &snaps);
    if (s->vtk_every)
        printf("  VTK         %zu snapshots every %.0f steps in %s/jet.pvd%s (%s)\n", snaps,
               s->vtk_every, s->out, R("steady_reached") ? ", fields.vti" : "", s->encoding);
#undef R
}

/* ---- Resuming -------------------------------------------------------------- */

/* The session saved with the checkpoint (its VTK options and checkpoint
 * interval, as options) into *saved; 0, or -1 if the bytes are not ours. */
static int read_session(gj_checkpoint *ck, session *saved)
{
    char text[256] = "", *save = NULL, *flag, *value;
    size_t n = 0;
    gj_checkpoint_user_size(ck, &n);
    if (n >= sizeof text || gj_checkpoint_user_data(ck, text, sizeof text) != GJ_OK ||
        strncmp(text, SESSION_TAG, strlen(SESSION_TAG)) != 0)
        return -1;
    for (flag = strtok_r(text + strlen(SESSION_TAG), " ", &save); flag; flag = strtok_r(NULL, " ", &save))
        if (!(value = strtok_r(NULL, " ", &save)) || !strstr(" --vtk-every --vtk-encoding --checkpoint-every", flag) ||
            session_option(saved, flag, value) != 0)
            return -1; /* (only the run's own options) */
    return 0;
}

/* The value of option `flag` (a scene option, or a VTK one) in the run of
 * imp and s, as text; dt and frame_every as used (0 stands for a value
 * derived from u0). */
static void option_text(gj_impact *imp, const session *s, const char *flag, char *buf, size_t n)
{
    char name[64];
    param_of(flag, name, sizeof name);
    if (strcmp(name, "vtk_every") == 0) snprintf(buf, n, "%.0f", s->vtk_every);
    else if (strcmp(name, "vtk_encoding") == 0) snprintf(buf, n, "%s", s->encoding);
    else if (strcmp(name, "dt") == 0 || strcmp(name, "frame_every") == 0)
        snprintf(buf, n, "%.16g", result(imp, name));
    else gj_impact_get_text(imp, name, buf, n);
}

/* Loads DIR's checkpoint into imp and pvd and takes the run's options from
 * it; the scene options given again must repeat its values. 0, or 2 with
 * the message printed. */
static int resume(gj_checkpoint *ck, gj_impact *imp, gj_impact *cli, session *s,
                  const char *ck_path)
{
    char msg[1200];
    if (access(ck_path, F_OK) != 0) {
        snprintf(msg, sizeof msg,
                 "no checkpoint in '%.200s' (%.200s: %s); was the run started with "
                 "--checkpoint-every?",
                 s->resume, ck_path, strerror(errno));
        return bad("--resume", msg);
    }
    session saved = {.out = s->resume};
    snprintf(saved.encoding, sizeof saved.encoding, "base64");
    if (gj_checkpoint_load(ck, ck_path) != GJ_OK || read_session(ck, &saved) != 0) {
        snprintf(msg, sizeof msg, "cannot resume from %.200s: %.700s", ck_path,
                 gj_checkpoint_errmsg(ck)[0] ? gj_checkpoint_errmsg(ck)
                                             : "its user data are not granjet-jet's");
        return bad("--resume", msg);
    }
    for (size_t k = 0; k < s->ngiven; k++) {
        char flag[64], a[64], b[64];
        const char *eq = strchr(s->given[k], '=');
        snprintf(flag, sizeof flag, "%.*s", eq ? (int)(eq - s->given[k]) : 63, s->given[k]);
        char name[64], pa[64], pb[64];
        option_text(cli, s, flag, a, sizeof a);
        option_text(imp, &saved, flag, b, sizeof b);
        param_of(flag, name, sizeof name); /* dt 0 again is the same parameter */
        const int same_param = gj_impact_get_text(cli, name, pa, sizeof pa) == GJ_OK &&
                               gj_impact_get_text(imp, name, pb, sizeof pb) == GJ_OK &&
                               strcmp(pa, pb) == 0;
        if (strcmp(a, b) == 0 || same_param) continue;
        snprintf(msg, sizeof msg,
                 "%s differs from the checkpoint's %s: a resumed run keeps the scene it was "
                 "started with; drop %s, or start a new run",
                 a, b, flag);
        return bad(flag, msg);
    }
    if (s->given_out) {
        struct stat s1, s2;
        if (!(stat(s->out, &s1) == 0 && stat(s->resume, &s2) == 0 && s1.st_dev == s2.st_dev &&
              s1.st_ino == s2.st_ino))
            return bad("--out", "a resumed run writes into its --resume directory; leave --out out");
    }
    s->out = s->resume;
    s->vtk_every = saved.vtk_every;
    snprintf(s->encoding, sizeof s->encoding, "%s", saved.encoding);
    if (!s->given_checkpoint_every) s->checkpoint_every = saved.checkpoint_every;
    return 0;
}

/* ---- main ------------------------------------------------------------------ */

/* "<what> '<path>': <errno's reason>" for flag: exit status 2. */
static int bad_path(const char *flag, const char *what, const char *path)
{
    char msg[300];
    snprintf(msg, sizeof msg, "%s '%.200s': %s", what, path, strerror(errno));
    return bad(flag, msg);
}

/* The directory the run writes, checked and locked for this process (two
 * runs writing the same outputs and checkpoint would interleave them;
 * flock() goes with the process, so a killed run leaves no lock behind),
 * cleaned of what killed runs left half-written. 0, or an exit status. */
static int take_directory(const session *s, const char *ck_path, int *lock)
{
    const char *dir = s->out, *flag = s->resume ? "--resume" : "--out";
    struct stat st;
    if (!s->resume && mkdir(dir, 0777) != 0 && errno != EEXIST)
        return bad_path(flag, "cannot create directory", dir);
    if (stat(dir, &st) != 0 || !S_ISDIR(st.st_mode)) return bad(flag, "is not a directory");
    if (access(dir, W_OK) != 0) return bad(flag, "directory is not writable");
    *lock = open(dir, O_RDONLY | O_DIRECTORY);
    if (*lock < 0 || flock(*lock, LOCK_EX | LOCK_NB) != 0) {
        int busy = *lock >= 0 && errno == EWOULDBLOCK;
        fprintf(stderr, PROG ": %s: %s\n", dir,
                busy ? "another granjet-jet is writing this directory" : strerror(errno));
        return busy ? 2 : 1;
    }
    gj_file *f = NULL;
    if (gj_file_create(&f) == GJ_OK) gj_file_remove_stale(f, dir, NULL);
    gj_file_destroy(f);
    /* A new run in a directory drops an earlier run's checkpoint: --resume
     * there would continue that run and overwrite this one's outputs. */
    if (!s->resume && remove(ck_path) != 0 && errno != ENOENT) {
        fprintf(stderr, PROG ": cannot remove the earlier run's %s: %s\n", ck_path, strerror(errno));
        return 1;
    }
    return 0;
}

/* The VTK series: its collection (valid on disc after every snapshot, so
 * that an interrupted run still opens in ParaView; a resumed one lists its
 * first part's snapshots and writes those after its checkpoint again) and,
 * for a new run, the snapshot of step 0. */
static int start_vtk(run_ctx *c)
{
    if (c->s->vtk_every == 0) return 0;
    char *path = jet_path(c->s->out, "jet.pvd");
    gj_status st = path ? gj_vtk_set_text(c->vtk, "encoding", c->s->encoding) : GJ_ERR_NOMEM;
    if (st == GJ_OK) st = c->s->resume ? gj_pvd_reopen(c->pvd, path) : gj_pvd_open(c->pvd, path);
    free(path);
    if (st != GJ_OK) fprintf(stderr, PROG ": %s\n", gj_pvd_errmsg(c->pvd));
    return st != GJ_OK || (!c->s->resume && snapshot(c, 0) != 0);
}

/* Everything a finished run writes, and the summary; the exit status. */
static int finish(run_ctx *c, double wall)
{
    gj_impact *imp = c->imp;
    const session *s = c->s;
    if (gj_impact_write_results(imp, s->out) != GJ_OK) {
        fprintf(stderr, PROG ": %s\n", gj_impact_errmsg(imp));
        return 1;
    }
    int rc = result(imp, "steady_reached") ? 0 : 1;
    if (s->vtk_every > 0 && rc == 0) {
        char *path = jet_path(s->out, "fields.vti");
        gj_field *fd;
        gj_impact_field(imp, &fd);
        if (!path || gj_vtk_write_field(c->vtk, fd, path) != GJ_OK) {
            fprintf(stderr, PROG ": %s\n", path ? gj_vtk_errmsg(c->vtk) : "out of memory");
            rc = 1;
        }
        free(path);
    }
    static const char *const keys[] = {"dj", "chi", "target", "rule", "mu", "eps", "p", "phi", "seed"};
    char v[9][32], title[400];
    for (int k = 0; k < 9; k++) gj_impact_get_text(imp, keys[k], v[k], sizeof v[k]);
    snprintf(title, sizeof title,
             "D_j = %s d, chi = %s (%s), %s, mu = %s, eps = %s, p = %s, phi = %s, seed %s", v[0],
             v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8]);
    const int pictures = jet_pictures(imp, s->out, title);
    summary(imp, s, c, title, wall, pictures);
    return pictures < 0 ? 1 : rc;
}

int main(int argc, char **argv)
{
    session s = {.out = "results"};
    snprintf(s.encoding, sizeof s.encoding, "base64");
    gj_impact *cli = NULL, *imp = NULL;
    gj_checkpoint *ck = NULL;
    gj_vtk *vtk = NULL;
    gj_pvd *pvd = NULL;
    char *ck_path = NULL;
    int lock = -1, rc = 0;
    const double wall0 = now();
    if (gj_impact_create(&cli) || gj_checkpoint_create(&ck) || gj_vtk_create(&vtk) ||
        gj_pvd_create(&pvd)) {
        rc = bad(NULL, "out of memory");
        goto done;
    }
    rc = parse_args(argc, argv, cli, &s);
    if (rc < 0) print_usage(cli);
    if (rc == 0 && strlen(s.out) > 3900) rc = bad("--out", "is longer than 3900 bytes");
    if (rc == 0 && s.resume && strlen(s.resume) > 3900) rc = bad("--resume", "is longer than 3900 bytes");
    if (rc == 0 && !s.resume && s.given_encoding && s.vtk_every == 0)
        rc = bad("--vtk-encoding", "has no effect without --vtk-every K (no VTK files)");
    if (rc != 0) goto done;
    /* a new run's experiment is the command line's; a resumed one, the checkpoint's */
    if (!s.resume) imp = cli, cli = NULL;
    ck_path = jet_path(s.resume ? s.resume : s.out, CK_NAME);
    struct stat st;
    gj_status sst;
    if (!ck_path || (!imp && gj_impact_create(&imp)) || gj_checkpoint_add_impact(ck, imp, NULL) ||
        gj_checkpoint_add_pvd(ck, pvd, NULL)) {
        rc = bad(NULL, "out of memory");
    } else if (!s.resume) {
        /* the parameters together: nothing run on a mistake */
        if ((sst = gj_impact_start(imp)) != GJ_OK)
            rc = sst == GJ_ERR_INVALID ? bad(NULL, gj_impact_errmsg(imp))
                                       : (fprintf(stderr, PROG ": %s\n", gj_impact_errmsg(imp)), 1);
    } else if (stat(s.resume, &st) != 0) {
        rc = bad_path("--resume", "cannot use", s.resume);
    } else if (!S_ISDIR(st.st_mode)) {
        rc = bad("--resume", "is not a directory");
    } else {
        rc = resume(ck, imp, cli, &s, ck_path);
    }
    if (rc != 0 || (rc = take_directory(&s, ck_path, &lock)) != 0) goto done;
    run_ctx c = {.imp = imp, .s = &s, .ck = ck, .vtk = vtk, .pvd = pvd, .ck_path = ck_path,
                 .tty = isatty(2), .start = now(), .steps0 = result(imp, "steps")};
    c.last = c.start - 10;
    snprintf(c.user, sizeof c.user, SESSION_TAG " --vtk-every %.0f --vtk-encoding %s --checkpoint-every %.0f",
             s.vtk_every, s.encoding, s.checkpoint_every);
    if (start_vtk(&c)) {
        rc = 1;
        goto done;
    }
    /* (a checkpoint of a finished run has only its results left to write) */
    gj_status run = result(imp, "finished") ? GJ_OK : gj_impact_run(imp, between_steps, &c);
    progress_end(&c);
    if (run != GJ_OK) fprintf(stderr, PROG ": the run failed: %s\n", gj_impact_errmsg(imp));
    if (run != GJ_OK || c.failed) {
        rc = 1;
    } else if (c.stopped) {
        fprintf(stderr, PROG ": stopped after step %.0f (--stop-after-steps)%s%s\n",
                result(imp, "steps"), c.ck_saved ? "; continue with --resume " : "",
                c.ck_saved ? s.out : "");
        rc = 3;
    } else {
        progress_show(&c, 1, result(imp, "steps"), result(imp, "steps"));
        progress_end(&c);
        rc = finish(&c, now() - wall0);
    }
done:
    if (lock >= 0) close(lock); /* the lock goes with it */
    free(ck_path);
    gj_checkpoint_destroy(ck);
    gj_pvd_destroy(pvd);
    gj_vtk_destroy(vtk);
    gj_impact_destroy(imp);
    gj_impact_destroy(cli);
    return rc < 0 ? 0 : rc;
}
