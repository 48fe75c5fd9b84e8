/* The experiment's checkpoint section (impact.h, doc/reliability.md): its
 * parameters, the loop's state, and every owned handle's own section body
 * nested in it, each as (u32 version, u64 length, body). */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "io/checkpoint_internal.h"
#include "experiment/impact_internal.h"

/* The section's entry points of the owned handle of kind k. */
static const gj_ckpt_kind *entry_points(const gj_impact_kind *k)
{
    return gj_checkpoint_kind(k->tag);
}

/* ---- Saving -------------------------------------------------------------- */

void gj_impact_ckpt_save(const gj_impact *imp, gj_ckw *w)
{
    if (imp->failed) {
        w->error = "the experiment has failed: its state is not one a run can continue from";
        return;
    }
    /* A file whose handles disagree with its parameters would be refused
     * on loading: it is not written (the guard's check, with its message
     * on the experiment). */
    if (imp->started && gj_impact_compare((gj_impact *)imp, &imp->h, "an owned handle was changed") != GJ_OK) {
        w->error = "an owned handle of the experiment was changed (gj_impact_errmsg() names it)";
        return;
    }
    gj_ckw_params(w, &imp->base);
    gj_ckw_u32(w, (uint32_t)imp->started);
    if (!imp->started) return;
    const gj_impact_run_state *rs = &imp->rs;
    const double scal[] = {rs->steps,      rs->t,          rs->collisions,  rs->max_end,
                           rs->max_end_measure, rs->t_steady, rs->next_quarter, rs->q_psi[0],
                           rs->q_psi[1],   rs->q_psi[2],   rs->q_psi[3],    rs->q_n,
                           rs->q_frames,   rs->next_window, rs->frames_measured};
    gj_ckw_f64s(w, scal, sizeof scal / sizeof scal[0]);
    const int flags[] = {rs->steady, rs->book_ok, rs->q_valid, rs->finished};
    for (size_t k = 0; k < sizeof flags / sizeof flags[0]; k++) gj_ckw_u32(w, (uint32_t)flags[k]);
    gj_ckw_u64(w, (uint64_t)rs->quarter);
    gj_ckw_u64(w, rs->win_done);
    gj_ckw_u64(w, rs->max_grains);
    const size_t nwin = (size_t)imp->windows;
    gj_ckw_u64(w, nwin);
    gj_ckw_f64s(w, rs->win, 4 * nwin);
    gj_ckw_u64(w, rs->nprobes);
    for (size_t k = 0; k < rs->nprobes; k++) {
        const gj_impact_probe *p = &rs->probes[k];
        gj_ckw_f64(w, p->t_end);
        gj_ckw_f64(w, p->psi0);
        gj_ckw_f64(w, p->psi0_se);
        gj_ckw_f64(w, p->grains);
        gj_ckw_u32(w, (uint32_t)p->valid);
    }
    for (int k = 0; k < GJ_IMPACT_NKINDS; k++) {
        const gj_ckpt_kind *e = entry_points(&gj_impact_kinds[k]);
        gj_ckw_u32(w, e->version);
        unsigned char *len = gj_ckw_reserve(w, 8);
        size_t at = w->len;
        e->save(*gj_impact_slot(&imp->h, &gj_impact_kinds[k]), w);
        if (len != NULL && !w->nomem) gj_put_u64(w->buf + at - 8, (uint64_t)(w->len - at));
    }
}

/* ---- Loading ------------------------------------------------------------- */

static gj_status read_flag(gj_ckr *r, const char *what, int *v)
{
    uint32_t u;
    gj_status st = gj_ckr_u32(r, what, &u);
    if (st != GJ_OK) return st;
    if (u > 1) return gj_ckr_fail(r, GJ_ERR_PARSE, "%s must be 0 or 1, got %u", what, (unsigned)u);
    *v = (int)u;
    return GJ_OK;
}

/* The loop's state, checked so that the loop can go on with it: counts and
 * sums finite and >= 0, the clocks where a run puts them (a NaN or far-off
 * time would never close a quarter or a window: the run would not end),
 * the indices within their arrays. */
static gj_status load_run(gj_ckr *r, gj_impact *imp)
{
    gj_impact_run_state *rs = &imp->rs;
    const gj_impact_scene *sc = &imp->sc;
    double *scal[] = {&rs->steps,      &rs->t,          &rs->collisions,  &rs->max_end,
                      &rs->max_end_measure, &rs->t_steady, &rs->next_quarter, &rs->q_psi[0],
                      &rs->q_psi[1],   &rs->q_psi[2],   &rs->q_psi[3],    &rs->q_n,
                      &rs->q_frames,   &rs->next_window, &rs->frames_measured};
    gj_status st = GJ_OK;
    for (size_t k = 0; k < sizeof scal / sizeof scal[0] && st == GJ_OK; k++)
        st = gj_ckr_f64(r, "the loop's state", scal[k]);
    if (st == GJ_OK) st = read_flag(r, "steady", &rs->steady);
    if (st == GJ_OK) st = read_flag(r, "bookkeeping", &rs->book_ok);
    if (st == GJ_OK) st = read_flag(r, "the quarter's validity", &rs->q_valid);
    if (st == GJ_OK) st = read_flag(r, "finished", &rs->finished);
    uint64_t quarter = 0, win_done = 0, max_grains = 0;
    if (st == GJ_OK) st = gj_ckr_u64(r, "the quarter", &quarter);
    if (st == GJ_OK) st = gj_ckr_u64(r, "the windows done", &win_done);
    if (st == GJ_OK) st = gj_ckr_u64(r, "the most grains", &max_grains);
    if (st != GJ_OK) return st;
    const size_t nwin = (size_t)imp->windows;
    const double quarter_len = sc->t_window / 4, tiny = 1e-6 * quarter_len;
    const double counts[] = {rs->collisions, rs->q_n, rs->q_frames, rs->frames_measured,
                             rs->max_end, rs->max_end_measure};
    for (size_t k = 0; k < sizeof counts / sizeof counts[0]; k++)
        if (!(isfinite(counts[k]) && counts[k] >= 0))
            return gj_ckr_fail(r, GJ_ERR_PARSE, "a count or sum of the loop is %s",
                               GJ_NUM(counts[k]));
    if (!(rs->steps >= 0 && rs->steps <= 9007199254740992.0 && rs->steps == floor(rs->steps)))
        return gj_ckr_fail(r, GJ_ERR_PARSE, "a step count of %s", GJ_NUM(rs->steps));
    /* a time the run can reach (given up past max_time at the end of a probe
     * window, then the windows), where a step still moves the clock */
    const double t_end = sc->t_cap + ((double)imp->windows + 2) * sc->t_window;
    if (!(isfinite(rs->t) && rs->t >= 0 && rs->t <= t_end && rs->t + sc->dt > rs->t))
        return gj_ckr_fail(r, GJ_ERR_PARSE, "a time of %s (a run ends by %s)", GJ_NUM(rs->t),
                           GJ_NUM(t_end));
    if (quarter > 3) return gj_ckr_fail(r, GJ_ERR_PARSE, "quarter %llu of 4", (unsigned long long)quarter);
    if (win_done > nwin || (win_done == nwin && !rs->finished))
        return gj_ckr_fail(r, GJ_ERR_PARSE, "%llu of %zu windows done", (unsigned long long)win_done,
                           nwin);
    /* finished: measured, or given up at the end of a probe window */
    if (rs->finished && !(rs->steady ? win_done == nwin : rs->t >= sc->t_cap - tiny && quarter == 0))
        return gj_ckr_fail(r, GJ_ERR_PARSE, "finished, but %s",
                           rs->steady ? "windows are missing" : "before max_time");
    if (max_grains > SIZE_MAX)
        return gj_ckr_fail(r, GJ_ERR_PARSE, "the most grains %llu", (unsigned long long)max_grains);
    if (!rs->finished && !rs->steady &&
        !(rs->next_quarter > rs->t - tiny && rs->next_quarter <= rs->t + quarter_len + tiny))
        return gj_ckr_fail(r, GJ_ERR_PARSE, "the time the probe quarter ends is out of range");
    if (!rs->finished && rs->steady &&
        !(rs->next_window > rs->t - tiny && rs->next_window <= rs->t + sc->t_window + tiny))
        return gj_ckr_fail(r, GJ_ERR_PARSE, "the time the window ends is out of range");
    if (rs->steady && !(isfinite(rs->t_steady) && rs->t_steady <= rs->t + tiny))
        return gj_ckr_fail(r, GJ_ERR_PARSE, "the steady state's time is out of range");
    rs->quarter = (int)quarter;
    rs->win_done = (size_t)win_done;
    rs->max_grains = (size_t)max_grains;
    size_t nw;
    st = gj_ckr_count(r, "the windows", 32, &nw);
    if (st != GJ_OK) return st;
    if (nw != nwin) return gj_ckr_fail(r, GJ_ERR_PARSE, "%zu windows for windows = %zu", nw, nwin);
    st = gj_ckr_f64s(r, "the windows", rs->win, 4 * nwin, 0);
    if (st != GJ_OK) return st;
    size_t np;
    st = gj_ckr_count(r, "the probe windows", 36, &np);
    if (st != GJ_OK) return st;
    if (np > 0) {
        rs->probes = malloc(np * sizeof *rs->probes);
        if (rs->probes == NULL) return gj_ckr_nomem(r, "the probe windows");
        rs->probe_cap = np;
    }
    for (size_t k = 0; k < np; k++) {
        gj_impact_probe *p = &rs->probes[k];
        st = gj_ckr_f64(r, "a probe window", &p->t_end);
        if (st == GJ_OK) st = gj_ckr_f64(r, "a probe window", &p->psi0);
        if (st == GJ_OK) st = gj_ckr_f64(r, "a probe window", &p->psi0_se);
        if (st == GJ_OK) st = gj_ckr_f64(r, "a probe window", &p->grains);
        if (st == GJ_OK) st = read_flag(r, "a probe window's validity", &p->valid);
        if (st != GJ_OK) return st;
        rs->nprobes = k + 1;
    }
    return GJ_OK;
}

/* The owned handles, each from its own nested body, into h (whose fresh
 * handles they replace). */
static gj_status load_nested(gj_ckr *r, gj_impact_owned *h)
{
    for (int k = 0; k < GJ_IMPACT_NKINDS; k++) {
        const gj_impact_kind *nk = &gj_impact_kinds[k];
        const gj_ckpt_kind *e = entry_points(nk);
        uint32_t version;
        uint64_t len;
        gj_status st = gj_ckr_u32(r, nk->name, &version);
        if (st == GJ_OK) st = gj_ckr_u64(r, nk->name, &len);
        if (st != GJ_OK) return st;
        if (version == 0 || version > e->version)
            return gj_ckr_fail(r, GJ_ERR_PARSE, "the %s has version %u; this library reads %u",
                               nk->name, (unsigned)version, (unsigned)e->version);
        if (len > r->size - r->pos)
            return gj_ckr_fail(r, GJ_ERR_PARSE, "the %s's %llu bytes are past the end (%zu left)",
                               nk->name, (unsigned long long)len, r->size - r->pos);
        char where[200];
        snprintf(where, sizeof where, "%.120s: the %s", r->where, nk->name);
        gj_ckr sub = {r->p + r->pos, (size_t)len, 0, where, r->msg, r->msg_size, version};
        void *loaded = NULL;
        st = e->load(&sub, &loaded);
        if (st != GJ_OK) return st;
        void **slot = gj_impact_slot(h, nk);
        e->destroy(*slot);
        *slot = loaded;
        r->pos += (size_t)len;
    }
    return GJ_OK;
}

static gj_status load_impact(gj_ckr *r, gj_impact *imp)
{
    gj_status st = gj_ckr_params(r, &imp->base);
    uint32_t started;
    if (st == GJ_OK) st = gj_ckr_u32(r, "started", &started);
    if (st != GJ_OK) return st;
    if (started > 1)
        return gj_ckr_fail(r, GJ_ERR_PARSE, "started must be 0 or 1, got %u", (unsigned)started);
    if (!started) return gj_ckr_end(r);
    gj_impact_layout(imp, &imp->sc);
    if (gj_impact_check(imp, &imp->sc) != GJ_OK)
        return gj_ckr_fail(r, GJ_ERR_PARSE, "its parameters do not go together: %s",
                           imp->base.errmsg);
    st = gj_impact_make_ref(imp);
    if (st == GJ_OK) st = gj_impact_run_init(imp);
    if (st == GJ_ERR_NOMEM) return gj_ckr_nomem(r, "the experiment");
    if (st != GJ_OK)
        return gj_ckr_fail(r, GJ_ERR_PARSE, "its parameters give no scene: %s", imp->base.errmsg);
    st = load_run(r, imp);
    if (st == GJ_OK) st = load_nested(r, &imp->h);
    if (st == GJ_OK) st = gj_ckr_end(r);
    if (st != GJ_OK) return st;
    /* Every handle holds the physics the parameters describe: a file whose
     * two disagree would run one scene and report another. */
    if (gj_impact_compare(imp, &imp->h, "its handles disagree with its parameters") != GJ_OK)
        return gj_ckr_fail(r, GJ_ERR_PARSE, "%s", imp->base.errmsg);
    double steps = -1, time = -1;
    gj_stepper_diagnostic(imp->h.stepper, "steps", &steps);
    gj_stepper_diagnostic(imp->h.stepper, "time", &time);
    if (steps != imp->rs.steps)
        return gj_ckr_fail(r, GJ_ERR_PARSE, "its loop is at step %s, its stepper at %s",
                           GJ_NUM(imp->rs.steps), GJ_NUM(steps));
    if (time != imp->rs.t) /* the two sum the same steps */
        return gj_ckr_fail(r, GJ_ERR_PARSE, "its loop is at time %s, its stepper at %s",
                           GJ_NUM(imp->rs.t), GJ_NUM(time));
    imp->started = 1;
    return GJ_OK;
}

gj_status gj_impact_ckpt_load(gj_ckr *r, gj_impact **out)
{
    *out = NULL;
    gj_impact *imp;
    if (gj_impact_new(&imp) != GJ_OK) return gj_ckr_nomem(r, "an experiment");
    gj_status st = load_impact(r, imp);
    if (st != GJ_OK) {
        gj_impact_destroy(imp);
        return st;
    }
    *out = imp;
    return GJ_OK;
}

void gj_impact_ckpt_swap(gj_impact *live, gj_impact *staged)
{
    /* The owned handles keep their addresses (a caller may hold them):
     * their contents are swapped. The live stepper keeps its attachments. */
    for (int k = 0; k < GJ_IMPACT_NKINDS; k++) {
        const gj_impact_kind *nk = &gj_impact_kinds[k];
        entry_points(nk)->swap(*gj_impact_slot(&live->h, nk), *gj_impact_slot(&staged->h, nk));
    }
    const gj_impact old = *live;
    /* the parameters, the scene, the run's state and its reference: the
     * staged experiment's; the handles' addresses, the scratch, the message
     * and this process's clock: the live one's */
    *live = *staged;
    live->h = old.h;
    live->cid_b = old.cid_b;
    live->cb = old.cb;
    live->bvals = old.bvals;
    live->ccap = old.ccap;
    live->wall = old.wall;
    live->loaded_at = live->started ? live->rs.steps : NAN;
    memcpy(live->base.errmsg, old.base.errmsg, sizeof live->base.errmsg);
    /* what the staged one frees: the old run's arrays, its own handles
     * (which hold the old states now) and its own scratch */
    staged->rs = old.rs;
    staged->ref = old.ref;
}

/* ---- Registration (impact.h) ------------------------------------------------- */

CK_ADAPT(gj_impact, gj_impact)

static const gj_ckpt_kind impact_kind = CK_KIND(gj_impact, GJ_CKPT_IMPACT, "impact");

GJ_API gj_status gj_checkpoint_add_impact(gj_checkpoint *ck, gj_impact *imp, const char *name)
{
    return gj_checkpoint_add_kind(ck, &impact_kind, imp, name);
}
