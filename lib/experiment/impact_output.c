/* The experiment's results: by name, as JSON, and in files (impact.h,
 * doc/output.md). */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "granjet/euler.h"
#include "granjet/pb.h"
#include "io/atomic_file.h"
#include "base/grow.h"
#include "experiment/impact_internal.h"
#include "base/mathconst.h"

#define DEG (180.0 / GJ_PI)

static const char *const dz_names[] = {"height", "fit_height", "fit_points", "ell", "ell_err",
                                       "amplitude", "amplitude_err", "slope", "slope_err",
                                       "rms_exponential", "rms_linear", "law"};
enum { NDZ = sizeof dz_names / sizeof dz_names[0] };

/* Everything the results report, computed from the handles at once. */
typedef struct {
    gj_impact_scene sc; /* the run's, or the one the parameters give before it starts */
    double psi_m, psi_sd, ab_m, ab_sd; /* radians for Psi0 */
    double theta_euler, a_euler, psi_paper;
    uint64_t injected;
    double deleted;
    size_t in_domain, frozen;
    int book_end;
    double dz[NDZ];
    double ell, ell_err, ell_amp;
    size_t ell_used;
    int corr_ok;
    double lambda, chi2, dof, pval;
    uint64_t btotal;
    int bh_ok, measured; /* measured: finished with a steady state */
} results;

/* What compute() works out: the scene and the counts (cheap), then the
 * frozen grains and the bookkeeping (a pass over the grains), then the
 * summary, the fits and the theory (the whole report). */
enum { LEVEL_COUNTS, LEVEL_GRAINS, LEVEL_ALL };

static gj_status compute(const gj_impact *imp, results *res, int level)
{
    const gj_impact_run_state *rs = &imp->rs;
    const gj_impact_owned *h = &imp->h;
    memset(res, 0, sizeof *res);
    if (imp->started)
        res->sc = imp->sc;
    else
        gj_impact_layout(imp, &res->sc);
    res->measured = rs->finished && rs->steady;
    gj_jet_injected_count(h->jet, &res->injected);
    gj_stepper_diagnostic(h->stepper, "deleted_total", &res->deleted);
    gj_grains_count(h->grains, &res->in_domain);
    gj_bhist_sample_count(h->bhist, &res->btotal);
    res->psi_m = res->psi_sd = res->ab_m = res->ab_sd = NAN;
    res->theta_euler = res->a_euler = res->psi_paper = NAN;
    res->ell = res->ell_err = res->ell_amp = NAN;
    res->lambda = res->chi2 = res->dof = res->pval = NAN;
    for (size_t k = 0; k < NDZ; k++) res->dz[k] = NAN;
    if (level < LEVEL_GRAINS) return GJ_OK;
    if (res->in_domain > 0) {
        uint32_t *flags = malloc(res->in_domain * sizeof *flags);
        if (flags == NULL) return gj_fail(&imp->base, GJ_ERR_NOMEM, "out of memory");
        gj_grains_get_flags(h->grains, res->in_domain, flags);
        for (size_t i = 0; i < res->in_domain; i++) res->frozen += (flags[i] & GJ_GRAIN_FROZEN) != 0;
        free(flags);
    }
    res->book_end = res->injected == (uint64_t)res->in_domain + (uint64_t)res->deleted;
    if (level < LEVEL_ALL) return GJ_OK;
    if (res->measured) gj_cone_result(h->cone, &res->psi_m, &res->psi_sd, &res->ab_m, &res->ab_sd);
    gj_euler *eu;
    if (gj_euler_create(&eu) != GJ_OK) return gj_fail(&imp->base, GJ_ERR_NOMEM, "out of memory");
    if (gj_euler_theta(eu, imp->chi, &res->theta_euler) != GJ_OK) res->theta_euler = NAN;
    if (gj_euler_a(eu, imp->chi, &res->a_euler) != GJ_OK) res->a_euler = NAN;
    gj_euler_destroy(eu);
    if (0.35 * imp->chi <= 2 && gj_cone_psi0_from_ab(h->cone, 0.35, imp->chi, &res->psi_paper) != GJ_OK)
        res->psi_paper = NAN;
    /* deadzone and decay law; a failed fit (e.g. no dead row) is reported as NaN */
    for (size_t k = 0; k < NDZ; k++)
        if (res->measured && gj_field_deadzone(h->field, dz_names[k], &res->dz[k]) != GJ_OK)
            res->dz[k] = NAN;
    res->corr_ok = res->measured &&
                   gj_corr_decay(h->corr, &res->ell, &res->ell_err, &res->ell_amp, &res->ell_used) == GJ_OK;
    res->bh_ok = gj_bhist_lambda_from_phi(h->bhist, imp->phi, imp->p, &res->lambda) == GJ_OK &&
                 res->btotal > 0 &&
                 gj_bhist_compare(h->bhist, res->lambda, &res->chi2, &res->dof, &res->pval) == GJ_OK;
    return GJ_OK;
}

/* ---- Results by name ------------------------------------------------------- */

enum { ANY, STEADY, MEASURED, CORR_FIT, BHIST_FIT };

GJ_API gj_status gj_impact_result(const gj_impact *imp, const char *name, double *value)
{
    GJ_OUT_NAN(value);
    GJ_CHECK_HANDLE(imp);
    GJ_CHECK_PTR(&imp->base, value);
    GJ_CHECK_PTR(&imp->base, name);
    static const char *const grains_level[] = {"grains_frozen", "bookkeeping_exact", NULL};
    static const char *const counts_level[] = {
        "steps", "time", "grains_in_domain", "grains_injected", "grains_deleted", "collisions",
        "max_overlap_end", "max_overlap_end_measured", "started", "steady_reached", "finished",
        "windows_done", "probes", "transit_time", "window_time", "jet_width", "target_width",
        "target_height", "target_top_y", "y_inject", "y_exit", "xmin", "xmax", "ymin", "ymax",
        "cone_mode_lateral", "cut_y", "cut_dx", "field_x_min", "field_x_max", "field_y_min",
        "field_y_max", "field_nx", "field_ny", "dt", "frame_every", "steady_time",
        "bhist_collisions", NULL};
    int level = LEVEL_ALL;
    for (size_t k = 0; counts_level[k]; k++)
        if (strcmp(counts_level[k], name) == 0) level = LEVEL_COUNTS;
    for (size_t k = 0; grains_level[k]; k++)
        if (strcmp(grains_level[k], name) == 0) level = LEVEL_GRAINS;
    results r;
    gj_status st = compute(imp, &r, level);
    if (st != GJ_OK) return st;
    const gj_impact_run_state *rs = &imp->rs;
    const struct {
        const char *name;
        int needs;
        double v;
    } table[] = {
        {"steady_time", STEADY, rs->t_steady},
        {"psi0_deg_mean", MEASURED, r.psi_m * DEG},
        {"psi0_deg_std", MEASURED, r.psi_sd * DEG},
        {"a_minus_b_mean", MEASURED, r.ab_m},
        {"a_minus_b_std", MEASURED, r.ab_sd},
        {"deadzone_height", MEASURED, r.dz[0]},
        {"steps", ANY, rs->steps},
        {"time", ANY, rs->t},
        {"grains_in_domain", ANY, (double)r.in_domain},
        {"grains_injected", ANY, (double)r.injected},
        {"grains_deleted", ANY, r.deleted},
        {"grains_frozen", ANY, (double)r.frozen},
        {"collisions", ANY, rs->collisions},
        {"max_overlap_end", ANY, rs->max_end},
        {"max_overlap_end_measured", ANY, rs->max_end_measure},
        {"started", ANY, imp->started},
        {"steady_reached", ANY, rs->steady},
        {"finished", ANY, rs->finished},
        {"windows_done", ANY, (double)rs->win_done},
        {"probes", ANY, (double)rs->nprobes},
        {"transit_time", ANY, r.sc.transit},
        {"window_time", ANY, r.sc.t_window},
        {"jet_width", ANY, r.sc.dj},
        {"target_width", ANY, r.sc.dt_width},
        {"target_height", ANY, 2 * r.sc.hy},
        {"target_top_y", ANY, r.sc.top},
        {"y_inject", ANY, r.sc.y_inject},
        {"y_exit", ANY, r.sc.y_exit},
        {"xmin", ANY, r.sc.xmin},
        {"xmax", ANY, r.sc.xmax},
        {"ymin", ANY, r.sc.ymin},
        {"ymax", ANY, r.sc.ymax},
        {"cone_mode_lateral", ANY, r.sc.lateral},
        {"cut_y", ANY, r.sc.cut_y},
        {"cut_dx", ANY, r.sc.cut_dx},
        {"field_x_min", ANY, r.sc.fx0},
        {"field_x_max", ANY, r.sc.fx1},
        {"field_y_min", ANY, r.sc.fy0},
        {"field_y_max", ANY, r.sc.fy1},
        {"field_nx", ANY, r.sc.fnx},
        {"field_ny", ANY, r.sc.fny},
        {"dt", ANY, r.sc.dt},
        {"frame_every", ANY, r.sc.frame_every},
        {"ideal_fluid_psi0_deg", ANY, r.theta_euler * DEG},
        {"ideal_fluid_a", ANY, r.a_euler},
        {"paper_psi0_deg", ANY, r.psi_paper * DEG},
        {"corr_decay_length", CORR_FIT, r.ell},
        {"corr_decay_length_err", CORR_FIT, r.ell_err},
        {"bookkeeping_exact", ANY, rs->book_ok && r.book_end},
        {"bhist_collisions", ANY, (double)r.btotal},
        {"bhist_lambda", ANY, r.lambda},
        {"bhist_chi2", BHIST_FIT, r.chi2},
        {"bhist_dof", BHIST_FIT, r.dof},
        {"bhist_p_value", BHIST_FIT, r.pval},
    };
    const size_t n = sizeof table / sizeof table[0];
    size_t k = 0;
    while (k < n && strcmp(table[k].name, name) != 0) k++;
    if (k == n)
        return gj_fail(&imp->base, GJ_ERR_UNKNOWN_PARAM,
                       "no result named '%.40s' (impact.h lists all %zu: psi0_deg_mean, "
                       "psi0_deg_std, a_minus_b_mean, a_minus_b_std, steady_time, steps, time, "
                       "...)",
                       name, n);
    const int needs = table[k].needs;
    if (needs == STEADY && !rs->steady)
        return gj_fail(&imp->base, GJ_ERR_STATE, "%s: %s", name,
                       rs->finished ? "the run ended without a steady state"
                                    : "the flow is not steady yet");
    if (needs >= MEASURED && !r.measured)
        return gj_fail(&imp->base, GJ_ERR_STATE, "%s: %s", name,
                       rs->finished ? "the run ended without a steady state"
                       : rs->steady ? "the measurement windows are not complete yet"
                                    : "the flow is not steady yet");
    if (needs == CORR_FIT && !r.corr_ok)
        return gj_fail(&imp->base, GJ_ERR_NUMERIC,
                       "%s: the fit of the decay of C(r)'s peaks failed: %s", name,
                       gj_corr_errmsg(imp->h.corr));
    if (needs == BHIST_FIT && !r.bh_ok)
        return gj_fail(&imp->base, GJ_ERR_NUMERIC,
                       "%s: no comparison of the b histogram with P(b) (%llu collisions "
                       "recorded)",
                       name, (unsigned long long)r.btotal);
    *value = table[k].v;
    return GJ_OK;
}

/* ---- JSON -------------------------------------------------------------------- */

/* Text built in memory; gj_impact_json() holds the C numeric locale (object.h) meanwhile. */
typedef struct {
    char *p;
    size_t n, cap;
    int failed;
} text;

static void tprintf(text *t, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

static void tprintf(text *t, const char *fmt, ...)
{
    if (t->failed) return;
    va_list ap, again;
    va_start(ap, fmt);
    va_copy(again, ap);
    int need = vsnprintf(NULL, 0, fmt, ap);
    va_end(ap);
    if (need < 0 || gj_grow((void **)&t->p, &t->cap, t->n + (size_t)need + 1, 1) != 0) {
        t->failed = 1;
    } else {
        vsnprintf(t->p + t->n, t->cap - t->n, fmt, again);
        t->n += (size_t)need;
    }
    va_end(again);
}

static void json_num(text *t, double v)
{
    if (isfinite(v))
        tprintf(t, "%.17g", v);
    else
        tprintf(t, "null");
}

static void json_str(text *t, const char *s)
{
    tprintf(t, "\"");
    for (; *s; s++) {
        unsigned char c = (unsigned char)*s;
        if (c == '"' || c == '\\')
            tprintf(t, "\\%c", c);
        else if (c < 0x20)
            tprintf(t, "\\u%04x", c);
        else
            tprintf(t, "%c", c);
    }
    tprintf(t, "\"");
}

/* What the sections of the JSON are written from. */
typedef struct {
    const gj_impact *imp;
    const results *r;
    const char *out_dir; /* NULL: none */
} json_ctx;

/* Each section writes its "name": {...} (the caller the separators). */
static void json_parameters(text *t, const json_ctx *c)
{
    const gj_impact *imp = c->imp;
    const gj_impact_scene *sc = &c->r->sc;
    tprintf(t, "\"parameters\": {\n    \"dj_diameters\": ");
    json_num(t, imp->dj);
    tprintf(t, ", \"jet_width\": ");
    json_num(t, sc->dj);
    tprintf(t, ", \"chi\": ");
    json_num(t, imp->chi);
    tprintf(t, ", \"target\": \"%s\", \"target_width\": ", gj_target_shape_names[(int)imp->target]);
    json_num(t, sc->dt_width);
    tprintf(t, ", \"target_height\": ");
    json_num(t, 2 * sc->hy);
    tprintf(t, ",\n    \"rule\": \"%s\", \"eps_t\": ", gj_boundary_rule_names[(int)imp->rule]);
    json_num(t, imp->eps_t);
    tprintf(t, ", \"mu_t\": ");
    json_num(t, imp->mu_t);
    tprintf(t, ", \"mu\": ");
    if (isinf(imp->mu))
        tprintf(t, "\"inf\"");
    else
        json_num(t, imp->mu);
    const char *kn[] = {"eps", "beta0", "p", "phi", "u0", "seed", "threads", "dt", "sweeps",
                        "tolerance", "passes", "nozzle", "upstream", "cut", "windows", "window",
                        "frame_every", "max_time"};
    const double kv[] = {imp->eps, imp->beta0, imp->p, imp->phi, imp->u0, imp->seed,
                         imp->threads, sc->dt, imp->sweeps, imp->tolerance, imp->passes,
                         imp->nozzle, imp->upstream, imp->cut, imp->windows, imp->window,
                         sc->frame_every, imp->max_time};
    for (size_t k = 0; k < sizeof kn / sizeof kn[0]; k++) {
        tprintf(t, k % 6 == 0 ? ",\n    \"%s\": " : ", \"%s\": ", kn[k]);
        json_num(t, kv[k]);
    }
    tprintf(t, ",\n    \"out\": ");
    if (c->out_dir != NULL)
        json_str(t, c->out_dir);
    else
        tprintf(t, "null");
    tprintf(t, "\n  }");
}

static void json_scene(text *t, const json_ctx *c)
{
    const gj_impact_scene *sc = &c->r->sc;
    tprintf(t, "\"scene\": {\n    \"y_inject\": ");
    json_num(t, sc->y_inject);
    const char *sn[] = {"xmin", "xmax", "ymin", "ymax", "target_top_y", "cone_mode_lateral",
                        "cut_distance", "cut_y", "cut_dx", "measure_depth", "field_x_min",
                        "field_x_max", "field_y_min", "field_y_max", "field_nx", "field_ny",
                        "corr_x_min", "corr_x_max", "corr_y_min", "corr_y_max", "corr_r_max",
                        "window_time", "max_settle_time"};
    const double sv[] = {sc->xmin, sc->xmax, sc->ymin, sc->ymax, sc->top, sc->lateral,
                         sc->cut_s, sc->cut_y, sc->cut_dx, sc->depth, sc->fx0, sc->fx1,
                         sc->fy0, sc->fy1, sc->fnx, sc->fny, sc->cx0, sc->cx1, sc->cy0,
                         sc->cy1, sc->r_max, sc->t_window, sc->t_cap};
    for (size_t k = 0; k < sizeof sn / sizeof sn[0]; k++) {
        tprintf(t, k % 5 == 4 ? ",\n    \"%s\": " : ", \"%s\": ", sn[k]);
        json_num(t, sv[k]);
    }
    tprintf(t, "\n  }");
}

static void json_steady_state(text *t, const json_ctx *c)
{
    const gj_impact_run_state *rs = &c->imp->rs;
    tprintf(t, "\"steady_state\": {\n    \"reached\": %s, \"time\": ",
            rs->steady ? "true" : "false");
    json_num(t, rs->t_steady);
    tprintf(t, ", \"time_in_transits\": ");
    json_num(t, rs->t_steady / c->r->sc.transit);
    tprintf(t, ",\n    \"probes\": [");
    for (size_t k = 0; k < rs->nprobes; k++) {
        tprintf(t, "%s\n      {\"t_end\": ", k ? "," : "");
        json_num(t, rs->probes[k].t_end);
        tprintf(t, ", \"psi0_deg\": ");
        json_num(t, rs->probes[k].psi0 * DEG);
        tprintf(t, ", \"psi0_se_deg\": ");
        json_num(t, rs->probes[k].psi0_se * DEG);
        tprintf(t, ", \"grains\": ");
        json_num(t, rs->probes[k].grains);
        tprintf(t, "}");
    }
    tprintf(t, "\n    ]\n  }");
}

static void json_cone(text *t, const json_ctx *c)
{
    const gj_impact_run_state *rs = &c->imp->rs;
    const results *r = c->r;
    const size_t nwin = (size_t)c->imp->windows;
    tprintf(t, "\"cone\": {\n    \"windows\": [");
    for (size_t k = 0; k < rs->win_done; k++) {
        tprintf(t, "%s\n      {\"t_start\": ", k ? "," : "");
        json_num(t, rs->win[2 * nwin + k]);
        tprintf(t, ", \"t_end\": ");
        json_num(t, rs->win[3 * nwin + k]);
        tprintf(t, ", \"psi0_deg\": ");
        json_num(t, rs->win[k] * DEG);
        tprintf(t, ", \"a_minus_b\": ");
        json_num(t, rs->win[nwin + k]);
        tprintf(t, "}");
    }
    tprintf(t, "\n    ],\n    \"psi0_deg_mean\": ");
    json_num(t, r->psi_m * DEG);
    tprintf(t, ", \"psi0_deg_std\": ");
    json_num(t, r->psi_sd * DEG);
    tprintf(t, ", \"a_minus_b_mean\": ");
    json_num(t, r->ab_m);
    tprintf(t, ", \"a_minus_b_std\": ");
    json_num(t, r->ab_sd);
    tprintf(t, ",\n    \"paper_a_minus_b\": 0.35, \"paper_psi0_deg\": ");
    json_num(t, r->psi_paper * DEG);
    tprintf(t, ",\n    \"ideal_fluid_psi0_deg\": ");
    json_num(t, r->theta_euler * DEG);
    tprintf(t, ", \"ideal_fluid_a\": ");
    json_num(t, r->a_euler);
    tprintf(t, "\n  }");
}

static void json_deadzone(text *t, const json_ctx *c)
{
    tprintf(t, "\"deadzone\": {");
    for (size_t k = 0; k < NDZ; k++) {
        tprintf(t, k ? ", \"%s\": " : "\"%s\": ", dz_names[k]);
        json_num(t, c->r->dz[k]);
    }
    tprintf(t, "}");
}

static void json_corr(text *t, const json_ctx *c)
{
    const results *r = c->r;
    tprintf(t, "\"corr\": {\"frames\": ");
    json_num(t, c->imp->rs.frames_measured);
    tprintf(t, ", \"decay_length\": ");
    json_num(t, r->corr_ok ? r->ell : NAN);
    tprintf(t, ", \"decay_length_err\": ");
    json_num(t, r->corr_ok ? r->ell_err : NAN);
    tprintf(t, ", \"peaks_used\": %zu}", r->ell_used);
}

static void json_bhist(text *t, const json_ctx *c)
{
    const results *r = c->r;
    tprintf(t, "\"bhist\": {\"collisions\": %llu, \"lambda\": ", (unsigned long long)r->btotal);
    json_num(t, r->lambda);
    tprintf(t, ", \"chi2\": ");
    json_num(t, r->bh_ok ? r->chi2 : NAN);
    tprintf(t, ", \"dof\": ");
    json_num(t, r->bh_ok ? r->dof : NAN);
    tprintf(t, ", \"p_value\": ");
    json_num(t, r->bh_ok ? r->pval : NAN);
    tprintf(t, "}");
}

static void json_grains(text *t, const json_ctx *c)
{
    const results *r = c->r;
    const gj_impact_run_state *rs = &c->imp->rs;
    tprintf(t,
            "\"grains\": {\"injected\": %llu, \"in_domain\": %zu, \"deleted\": %.0f, "
            "\"frozen\": %zu, \"bookkeeping_exact\": %s, \"max_in_domain\": %zu}",
            (unsigned long long)r->injected, r->in_domain, r->deleted, r->frozen,
            rs->book_ok && r->book_end ? "true" : "false", rs->max_grains);
}

/* The jet source's diagnostics: how often a packing was drawn again or loosened. */
static void json_jet_source(text *t, const json_ctx *c)
{
    static const char *const jn[] = {"blocks", "redraws", "retopped", "dropped", "area_dropped",
                                     "max_overlap"};
    for (size_t k = 0; k < sizeof jn / sizeof jn[0]; k++) {
        double v = NAN;
        gj_jet_diagnostic(c->imp->h.jet, jn[k], &v);
        tprintf(t, k ? ", \"%s\": " : "\"jet_source\": {\"%s\": ", jn[k]);
        json_num(t, v);
    }
    tprintf(t, "}");
}

static void json_run(text *t, const json_ctx *c)
{
    const gj_impact_run_state *rs = &c->imp->rs;
    tprintf(t, "\"run\": {\"time\": ");
    json_num(t, rs->t);
    tprintf(t, ", \"steps\": %.0f, \"collisions\": %.0f, \"max_overlap_end\": ", rs->steps,
            rs->collisions);
    json_num(t, rs->max_end);
    tprintf(t, ", \"max_overlap_end_measured\": ");
    json_num(t, rs->max_end_measure);
    tprintf(t, ", \"finished\": %s}", rs->finished ? "true" : "false");
}

static void json_timing(text *t, const json_ctx *c)
{
    const gj_impact *imp = c->imp;
    tprintf(t, "\"timing\": {\"wall_time_s\": ");
    json_num(t, imp->wall);
    tprintf(t, ", \"steps_per_s\": ");
    json_num(t, (imp->rs.steps - (isnan(imp->loaded_at) ? 0.0 : imp->loaded_at)) / imp->wall);
    tprintf(t, ", \"resumed_from_step\": ");
    json_num(t, imp->loaded_at);
    tprintf(t, "}");
}

gj_status gj_impact_json(const gj_impact *imp, const char *out_dir, char **out, size_t *len)
{
    *out = NULL;
    *len = 0;
    results r;
    gj_status st = compute(imp, &r, LEVEL_ALL);
    if (st != GJ_OK) return st;
    /* In the order of the file. */
    static void (*const sections[])(text *, const json_ctx *) = {
        json_parameters, json_scene,  json_steady_state, json_cone, json_deadzone, json_corr,
        json_bhist,      json_grains, json_jet_source,   json_run,  json_timing};
    const json_ctx c = {imp, &r, out_dir};
    text t = {0};
    gj_c_numeric loc;
    if (gj_c_numeric_enter(&loc) != 0) return gj_fail(&imp->base, GJ_ERR_NOMEM, "out of memory");
    tprintf(&t, "{\n  \"experiment\": \"gj_impact\",\n  \"library_version\": ");
    json_str(&t, gj_version_string());
    for (size_t k = 0; k < sizeof sections / sizeof sections[0]; k++) {
        tprintf(&t, ",\n  ");
        sections[k](&t, &c);
    }
    tprintf(&t, "\n}\n");
    gj_c_numeric_leave(&loc);
    if (t.failed) {
        free(t.p);
        return gj_fail(&imp->base, GJ_ERR_NOMEM, "out of memory writing the results");
    }
    *out = t.p;
    *len = t.n;
    return GJ_OK;
}

GJ_API gj_status gj_impact_results_json(const gj_impact *imp, char *buf, size_t size, size_t *length)
{
    GJ_OUT_ZERO(length);
    GJ_OUT_TEXT(buf, size);
    GJ_CHECK_HANDLE(imp);
    GJ_CHECK_PTR(&imp->base, length);
    char *json;
    size_t n;
    gj_status st = gj_impact_json(imp, NULL, &json, &n);
    if (st != GJ_OK) return st;
    *length = n;
    if (size == 0 && buf == NULL) {
        free(json);
        return GJ_OK;
    }
    if (size <= n) {
        free(json);
        return gj_fail(&imp->base, GJ_ERR_SIZE, "a buffer of %zu bytes is too small for %zu bytes "
                       "of JSON and its NUL", size, n);
    }
    GJ_CHECK_PTR(&imp->base, buf);
    memcpy(buf, json, n + 1);
    free(json);
    return GJ_OK;
}

/* ---- Files ------------------------------------------------------------------- */

/* dir/name into a malloc'ed path (NULL when out of memory). */
static char *join(const char *dir, const char *name)
{
    size_t n = strlen(dir) + strlen(name) + 2;
    char *p = malloc(n);
    if (p != NULL) snprintf(p, n, "%s/%s", dir, name);
    return p;
}

/* One CSV file: `header`, then rows(imp, ctx, file). */
typedef void (*rows_fn)(const gj_impact *imp, const void *ctx, gj_afile *f);

static gj_status write_table(const gj_impact *imp, const char *dir, const char *name, const char *header,
                             rows_fn rows, const void *ctx)
{
    char *path = join(dir, name);
    if (path == NULL) return gj_fail(&imp->base, GJ_ERR_NOMEM, "out of memory");
    gj_afile f;
    gj_status st = gj_afile_open(&f, &imp->base, path);
    if (st == GJ_OK) {
        gj_afile_puts(&f, header);
        rows(imp, ctx, &f);
        st = gj_afile_commit(&f, 1);
    }
    free(path);
    return st;
}

/* Rows of columns of doubles, each "%.17g" (the shortest text that reads
 * back is not needed: 17 digits always do). */
typedef struct {
    const double *const *col;
    size_t ncols, n;
} columns;

static void column_rows(const gj_impact *imp, const void *ctx, gj_afile *f)
{
    (void)imp;
    const columns *c = ctx;
    for (size_t i = 0; i < c->n; i++)
        for (size_t k = 0; k < c->ncols; k++)
            gj_afile_printf(f, k + 1 < c->ncols ? "%.17g," : "%.17g\n", c->col[k][i]);
}

static gj_status write_columns(const gj_impact *imp, const char *dir, const char *name,
                               const char *header, size_t n, size_t ncols, const double *const *col)
{
    const columns c = {col, ncols, n};
    return write_table(imp, dir, name, header, column_rows, &c);
}

static void windows_rows(const gj_impact *imp, const void *ctx, gj_afile *f)
{
    (void)ctx;
    const gj_impact_run_state *rs = &imp->rs;
    const size_t nwin = (size_t)imp->windows;
    for (size_t k = 0; k < rs->win_done; k++)
        gj_afile_printf(f, "%zu,%.17g,%.17g,%.17g,%.17g\n", k, rs->win[2 * nwin + k],
                        rs->win[3 * nwin + k], rs->win[k] * DEG, rs->win[nwin + k]);
}

static void probes_rows(const gj_impact *imp, const void *ctx, gj_afile *f)
{
    (void)ctx;
    const gj_impact_run_state *rs = &imp->rs;
    for (size_t k = 0; k < rs->nprobes; k++) {
        const gj_impact_probe *p = &rs->probes[k];
        gj_afile_printf(f, "%zu,%.17g,", k, p->t_end);
        if (p->valid)
            gj_afile_printf(f, "%.17g,%.17g", p->psi0 * DEG, p->psi0_se * DEG);
        else
            gj_afile_puts(f, ",");
        gj_afile_printf(f, ",%.17g\n", p->grains);
    }
}

/* The files of a steady run: fields, profiles, C(r), the b histogram. buf
 * holds 8 ncell + 3 ny doubles (C(r) has its own). */
static gj_status write_measured(const gj_impact *imp, const char *dir, double *buf)
{
    const gj_impact_scene *sc = &imp->sc;
    const gj_impact_owned *h = &imp->h;
    const size_t nx = (size_t)sc->fnx, ny = (size_t)sc->fny, ncell = nx * ny;
    double *data = buf, *x = data + 6 * ncell, *y = x + ncell, *pc = y + ncell, *ph = pc + ny,
           *pv = ph + ny;
    static const char *const fnames[] = {"vx", "vy", "speed_l1", "grain_speed_l1", "phi",
                                         "samples"};
    gj_status st = GJ_OK;
    for (size_t k = 0; k < 6 && st == GJ_OK; k++)
        st = gj_field_result(h->field, fnames[k], ncell, data + k * ncell);
    if (st == GJ_OK) st = gj_field_cell_x(h->field, nx, x);
    if (st == GJ_OK) st = gj_field_cell_y(h->field, ny, y);
    if (st != GJ_OK) return gj_fail(&imp->base, st, "%s", gj_field_errmsg(h->field));
    /* every cell's centre, row by row from y_min (in place: from the end,
     * each reads an entry not yet written) */
    for (size_t c = ncell; c-- > 0;) {
        x[c] = x[c % nx];
        y[c] = y[c / nx];
    }
    const double *fields[] = {x, y, data, data + ncell, data + 2 * ncell, data + 3 * ncell,
                              data + 4 * ncell, data + 5 * ncell};
    st = write_columns(imp, dir, "fields.csv", "x,y,vx,vy,speed_l1,grain_speed_l1,phi,samples\n",
                       ncell, 8, fields);
    static const char *const which[] = {"transverse", "longitudinal"};
    static const char *const files[] = {"profile_transverse.csv", "profile_longitudinal.csv"};
    static const char *const headers[] = {"y,h,vx\n", "y,h,vy\n"};
    for (size_t w = 0; w < 2 && st == GJ_OK; w++) {
        size_t nw;
        st = gj_field_profile(h->field, which[w], ny, pc, pv, &nw);
        if (st != GJ_OK) return gj_fail(&imp->base, st, "%s", gj_field_errmsg(h->field));
        for (size_t j = 0; j < nw; j++) ph[j] = pc[j] - sc->top; /* height above the face */
        const double *cols[] = {pc, ph, pv};
        st = write_columns(imp, dir, files[w], headers[w], nw, 3, cols);
    }
    if (st != GJ_OK) return st;
    /* C(r), when the accumulator has a result */
    const size_t nb = (size_t)sc->corr_bins;
    double *cr = malloc(3 * (nb ? nb : 1) * sizeof *cr);
    if (cr == NULL) return gj_fail(&imp->base, GJ_ERR_NOMEM, "out of memory");
    if (gj_corr_result(h->corr, "r", nb, cr) == GJ_OK &&
        gj_corr_result(h->corr, "C", nb, cr + nb) == GJ_OK &&
        gj_corr_result(h->corr, "g", nb, cr + 2 * nb) == GJ_OK) {
        const double *cols[] = {cr, cr + nb, cr + 2 * nb};
        st = write_columns(imp, dir, "corr.csv", "r,C,g\n", nb, 3, cols);
    }
    free(cr);
    if (st != GJ_OK) return st;
    /* the b histogram against the mean-field P(b) */
    uint64_t btotal = 0;
    gj_bhist_sample_count(h->bhist, &btotal);
    double lambda, bins;
    if (btotal == 0 || gj_bhist_lambda_from_phi(h->bhist, imp->phi, imp->p, &lambda) != GJ_OK)
        return GJ_OK;
    gj_bhist_get(h->bhist, "bins", &bins);
    const size_t nbb = (size_t)bins;
    double *b = malloc(5 * nbb * sizeof *b);
    gj_pb *pb = NULL;
    if (b == NULL || gj_pb_create(&pb) != GJ_OK) {
        free(b);
        return gj_fail(&imp->base, GJ_ERR_NOMEM, "out of memory");
    }
    for (size_t k = 0; k < nbb; k++) {
        b[k] = (double)k / bins;
        b[nbb + k] = (double)(k + 1) / bins;
    }
    st = gj_bhist_result(h->bhist, "count", nbb, b + 2 * nbb);
    if (st == GJ_OK) st = gj_bhist_result(h->bhist, "density", nbb, b + 3 * nbb);
    if (st != GJ_OK) st = gj_fail(&imp->base, st, "%s", gj_bhist_errmsg(h->bhist));
    if (st == GJ_OK) {
        st = gj_pb_set(pb, "lambda", lambda);
        if (st == GJ_OK) st = gj_pb_histogram(pb, nbb, b + 4 * nbb);
        if (st != GJ_OK) st = gj_fail(&imp->base, st, "P(b): %s", gj_pb_errmsg(pb));
    }
    if (st == GJ_OK) {
        const double *cols[] = {b, b + nbb, b + 2 * nbb, b + 3 * nbb, b + 4 * nbb};
        st = write_columns(imp, dir, "bhist.csv", "b_lo,b_hi,count,density,density_theory\n", nbb,
                           5, cols);
    }
    gj_pb_destroy(pb);
    free(b);
    return st;
}

GJ_API gj_status gj_impact_write_results(const gj_impact *imp, const char *dir)
{
    GJ_CHECK_HANDLE(imp);
    GJ_CHECK_PTR(&imp->base, dir);
    if (dir[0] == '\0') return gj_fail(&imp->base, GJ_ERR_INVALID, "dir must not be empty");
    if (!imp->started)
        return gj_fail(&imp->base, GJ_ERR_STATE,
                       "the run has not started: nothing to write (gj_impact_advance())");
    gj_afile_remove_stale(dir);
    gj_status st = GJ_OK;
    size_t frames = 0;
    gj_field_frame_count(imp->h.field, &frames);
    if (imp->rs.steady && frames > 0) { /* the measured files, once there is a frame */
        const gj_impact_scene *sc = &imp->sc;
        const size_t nx = (size_t)sc->fnx, ny = (size_t)sc->fny;
        double *buf = malloc((8 * nx * ny + 3 * ny) * sizeof *buf);
        if (buf == NULL) return gj_fail(&imp->base, GJ_ERR_NOMEM, "out of memory");
        st = write_measured(imp, dir, buf);
        free(buf);
    }
    if (st == GJ_OK)
        st = write_table(imp, dir, "cone_windows.csv", "window,t_start,t_end,psi0_deg,a_minus_b\n",
                         windows_rows, NULL);
    if (st == GJ_OK)
        st = write_table(imp, dir, "steady.csv", "probe,t_end,psi0_deg,psi0_se_deg,grains\n",
                         probes_rows, NULL);
    if (st != GJ_OK) return st;
    char *json, *path = join(dir, "results.json");
    size_t n;
    if (path == NULL) return gj_fail(&imp->base, GJ_ERR_NOMEM, "out of memory");
    st = gj_impact_json(imp, dir, &json, &n);
    if (st == GJ_OK) {
        gj_afile f;
        st = gj_afile_open(&f, &imp->base, path);
        if (st == GJ_OK) {
            gj_afile_write(&f, json, n);
            st = gj_afile_commit(&f, 1);
        }
        free(json);
    }
    free(path);
    return st;
}
