/* The public stepper: parameters by name around the private timestep
 * (timestep.h), with argument checks and diagnostics. */
#include "granjet/stepper.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "engine/grains_internal.h"
#include "base/object.h"
#include "engine/boundary_internal.h"
#include "engine/ckpt_sections.h"
#include "engine/timestep.h"
#include "engine/target_internal.h"

struct gj_stepper {
    gj_object base;
    double dt, max_displacement, eps, mu, beta0, box_x, box_y, sweeps, tolerance, slop, passes;
    double record_collisions, warm_start, margin, skin, accelerate_after, accelerate_steps;
    double profile;
    double last_dt;
    gj_step step;
    const gj_target *target;     /* borrowed (read only), may be NULL */
    const gj_boundary *boundary; /* borrowed (read only), may be NULL */
    double time;
    uint64_t steps;
    uint64_t deleted;      /* grains that left the domain since creation or reset */
    size_t deleted_last;   /* ... in the last step */
};

static const gj_param_desc stepper_params[] = {
    {"dt", "timestep (time units)", GJ_PARAM_REAL, 0.0, INFINITY, 1, 1, 0.01, offsetof(gj_stepper, dt), NULL},
    {"max_displacement", "if > 0: dt = min(dt, this x smallest radius / fastest speed) per step",
     GJ_PARAM_REAL, 0.0, INFINITY, 0, 1, 0.0, offsetof(gj_stepper, max_displacement), NULL},
    {"eps", "normal coefficient of restitution", GJ_PARAM_REAL, 0.0, 1.0, 0, 0, 0.9,
     offsetof(gj_stepper, eps), NULL},
    {"mu", "Coulomb friction coefficient (inf: always stick)", GJ_PARAM_REAL, 0.0, INFINITY, 0, 0,
     0.5, offsetof(gj_stepper, mu), NULL},
    {"beta0", "tangential restitution of a sticking contact", GJ_PARAM_REAL, -1.0, 1.0, 0, 0, 0.0,
     offsetof(gj_stepper, beta0), NULL},
    {"box_x", "period in x (0: open)", GJ_PARAM_REAL, 0.0, INFINITY, 0, 1, 0.0,
     offsetof(gj_stepper, box_x), NULL},
    {"box_y", "period in y (0: open)", GJ_PARAM_REAL, 0.0, INFINITY, 0, 1, 0.0,
     offsetof(gj_stepper, box_y), NULL},
    {"sweeps", "maximum collision-solve sweeps per phase", GJ_PARAM_INT, 1.0, 1e6, 0, 0, 50.0,
     offsetof(gj_stepper, sweeps), NULL},
    {"tolerance", "relative impulse change at which the collision solve stops", GJ_PARAM_REAL, 0.0,
     1.0, 0, 1, 1e-10, offsetof(gj_stepper, tolerance), NULL},
    {"slop", "overlap left by the position correction, over the smaller radius", GJ_PARAM_REAL,
     0.0, 1.0, 0, 1, 5e-3, offsetof(gj_stepper, slop), NULL},
    {"passes", "maximum position-correction passes", GJ_PARAM_INT, 0.0, 1e6, 0, 0, 20.0,
     offsetof(gj_stepper, passes), NULL},
    {"record_collisions", "1: keep a record of every new collision of the last advance call",
     GJ_PARAM_INT, 0.0, 1.0, 0, 0, 0.0, offsetof(gj_stepper, record_collisions), NULL},
    {"warm_start", "1: lasting contacts start the solve from their last impulses", GJ_PARAM_INT,
     0.0, 1.0, 0, 0, 1.0, offsetof(gj_stepper, warm_start), NULL},
    {"margin", "pairs closer than this gap (over the smallest radius) join the position correction",
     GJ_PARAM_REAL, 0.0, 10.0, 0, 0, 0.3, offsetof(gj_stepper, margin), NULL},
    {"skin", "extra gap (over the smallest radius) of the pair list kept across steps; 0: search every step",
     GJ_PARAM_REAL, 0.0, 10.0, 0, 0, 0.0, offsetof(gj_stepper, skin), NULL},
    {"accelerate_after",
     "correction passes after which a correction still not within the slop is solved by an "
     "accelerated gradient over its active pairs (0: never)",
     GJ_PARAM_INT, 0.0, 1e6, 0, 0, 10.0, offsetof(gj_stepper, accelerate_after), NULL},
    {"accelerate_steps", "maximum gradient steps of that accelerated stage", GJ_PARAM_INT, 1.0,
     1e6, 0, 0, 200.0, offsetof(gj_stepper, accelerate_steps), NULL},
    {"profile", "1: time the parts of each step (diagnostics seconds_<part>; no effect on results)",
     GJ_PARAM_INT, 0.0, 1.0, 0, 0, 0.0, offsetof(gj_stepper, profile), NULL},
};
static const gj_param_table stepper_table = {stepper_params,
                                             sizeof stepper_params / sizeof stepper_params[0]};

GJ_API gj_status gj_stepper_create(gj_stepper **out)
{
    if (out == NULL) return GJ_ERR_NULL;
    *out = NULL;
    gj_stepper *s = malloc(sizeof *s);
    if (s == NULL) return GJ_ERR_NOMEM;
    gj_object_init(&s->base, &stepper_table);
    gj_step_init(&s->step);
    s->time = 0.0;
    s->last_dt = 0.0;
    s->steps = 0;
    s->target = NULL;
    s->boundary = NULL;
    s->deleted = 0;
    s->deleted_last = 0;
    *out = s;
    return GJ_OK;
}

GJ_API void gj_stepper_destroy(gj_stepper *stepper)
{
    if (stepper == NULL) return;
    gj_step_free(&stepper->step);
    free(stepper);
}

GJ_DEFINE_OBJECT_API(gj_stepper, gj_stepper)

/* Removes the grains outside the boundary's domain; returns how many. Walks
 * downwards because removal moves the last grain into the freed index. */
static size_t delete_outside(gj_stepper *stepper, gj_grains *g)
{
    const gj_boundary *b = stepper->boundary;
    if (b == NULL || (isinf(b->xmin) && isinf(b->xmax) && isinf(b->ymin) && isinf(b->ymax)))
        return 0;
    size_t removed = 0;
    for (size_t i = g->count; i-- > 0;)
        if (g->x[i] < b->xmin || g->x[i] > b->xmax || g->y[i] < b->ymin || g->y[i] > b->ymax) {
            gj_grains_remove_at(g, i);
            removed++;
        }
    return removed;
}

GJ_API gj_status gj_stepper_advance(gj_stepper *stepper, gj_grains *grains, uint64_t steps)
{
    return gj_stepper_run(stepper, grains, steps, 0, NULL, NULL, NULL);
}

GJ_API gj_status gj_stepper_run(gj_stepper *stepper, gj_grains *grains, uint64_t steps,
                                uint64_t every, gj_progress_fn progress, void *user,
                                uint64_t *done)
{
    if (done != NULL) *done = 0;
    GJ_CHECK_HANDLE(stepper);
    GJ_CHECK_PTR(&stepper->base, grains);
    if (steps == 0) return gj_fail(&stepper->base, GJ_ERR_SIZE, "steps must be >= 1, got 0");
    if (progress != NULL && every == 0)
        return gj_fail(&stepper->base, GJ_ERR_SIZE,
                       "every (steps between progress calls) must be >= 1, got 0");
    double rmax = 0.0;
    for (size_t k = 0; k < grains->count; k++) rmax = fmax(rmax, grains->r[k]);
    const char *axis[2] = {"box_x", "box_y"};
    const double period[2] = {stepper->box_x, stepper->box_y};
    for (int a = 0; a < 2; a++)
        if (period[a] > 0.0 && period[a] < 6.0 * rmax)
            return gj_fail(&stepper->base, GJ_ERR_INVALID,
                           "%s (%s) must be at least 3 largest diameters (%s) or 0 for open",
                           axis[a], GJ_NUM(period[a]), GJ_NUM(6.0 * rmax));
    if (stepper->boundary != NULL) {
        const gj_boundary *b = stepper->boundary;
        const double lo[2] = {b->wall_xmin, b->wall_ymin}, hi[2] = {b->wall_xmax, b->wall_ymax};
        const char *name[2] = {"x", "y"};
        for (int a = 0; a < 2; a++)
            if (!(hi[a] - lo[a] >= 2.0 * rmax))
                return gj_fail(&stepper->base, GJ_ERR_INVALID,
                               "reflecting walls wall_%smin (%s) and wall_%smax (%s) must be at "
                               "least one largest diameter (%s) apart",
                               name[a], GJ_NUM(lo[a]), name[a], GJ_NUM(hi[a]), GJ_NUM(2.0 * rmax));
    }
    gj_step *st = &stepper->step;
    st->dt = stepper->dt;
    st->eps = stepper->eps;
    st->mu = stepper->mu;
    st->beta0 = stepper->beta0;
    st->lx = stepper->box_x;
    st->ly = stepper->box_y;
    st->sweeps = (size_t)stepper->sweeps;
    st->tol = stepper->tolerance;
    st->slop = stepper->slop;
    st->passes = (size_t)stepper->passes;
    st->target = stepper->target;
    st->record = stepper->record_collisions != 0.0;
    st->profile = stepper->profile != 0.0;
    st->warm = stepper->warm_start != 0.0;
    st->margin = stepper->margin;
    st->skin = stepper->skin;
    st->accel.after = (size_t)stepper->accelerate_after;
    st->accel.iterations = (size_t)stepper->accelerate_steps;
    /* The record starts afresh, but a call whose first step fails leaves
     * the last call's (a failed step writes nothing, timestep.h). */
    const size_t nlog_before = st->nlog;
    st->nlog = 0;
    st->walls = 0;
    st->wall[0] = st->wall[2] = -INFINITY;
    st->wall[1] = st->wall[3] = INFINITY;
    if (stepper->boundary != NULL) {
        const gj_boundary *b = stepper->boundary;
        st->wall[0] = b->wall_xmin;
        st->wall[1] = b->wall_xmax;
        st->wall[2] = b->wall_ymin;
        st->wall[3] = b->wall_ymax;
        st->walls = !(isinf(b->wall_xmin) && isinf(b->wall_xmax) && isinf(b->wall_ymin) &&
                      isinf(b->wall_ymax));
        st->rule = (int)stepper->boundary->rule;
        st->eps_t = stepper->boundary->eps_t;
        st->mu_t = stepper->boundary->mu_t;
    }
    for (uint64_t k = 0; k < steps; k++) {
        st->dt = stepper->dt;
        if (stepper->max_displacement > 0.0 && grains->count > 0) {
            /* The fastest grain moves at most max_displacement x the
             * smallest radius in one step. */
            double v2 = 0.0, rmin = INFINITY;
            for (size_t i = 0; i < grains->count; i++) {
                v2 = fmax(v2, grains->vx[i] * grains->vx[i] + grains->vy[i] * grains->vy[i]);
                rmin = fmin(rmin, grains->r[i]);
            }
            if (v2 > 0.0) st->dt = fmin(st->dt, stepper->max_displacement * rmin / sqrt(v2));
        }
        gj_status s = gj_step_run(st, grains);
        if (s != GJ_OK && k == 0) st->nlog = nlog_before;
        if (s != GJ_OK)
            return gj_fail(&stepper->base, s, "step %llu of %llu: %s", (unsigned long long)(k + 1),
                           (unsigned long long)steps, st->why != NULL ? st->why : gj_strerror(s));
        stepper->time += st->dt;
        stepper->last_dt = st->dt;
        stepper->steps++;
        stepper->deleted_last = delete_outside(stepper, grains);
        stepper->deleted += stepper->deleted_last;
        if (done != NULL) *done = k + 1;
        if (progress != NULL && ((k + 1) % every == 0 || k + 1 == steps) &&
            progress(user, k + 1, steps) != 0)
            break;
    }
    return GJ_OK;
}

GJ_API gj_status gj_stepper_attach(gj_stepper *stepper, const gj_target *target, const gj_boundary *boundary)
{
    GJ_CHECK_HANDLE(stepper);
    if (target != NULL && boundary == NULL)
        return gj_fail(&stepper->base, GJ_ERR_NULL,
                       "a target needs a boundary (the rule at its surface); boundary is NULL");
    stepper->target = target;
    stepper->boundary = boundary;
    return GJ_OK;
}

GJ_API gj_status gj_stepper_diagnostic(const gj_stepper *stepper, const char *name, double *value)
{
    GJ_OUT_NAN(value);
    GJ_CHECK_HANDLE(stepper);
    GJ_CHECK_PTR(&stepper->base, name);
    GJ_CHECK_PTR(&stepper->base, value);
    const gj_step_diag *d = &stepper->step.diag;
    const struct {
        const char *name;
        double value;
    } table[] = {
        {"contacts", (double)d->contacts},  {"collisions", (double)d->collisions},
        {"max_overlap", d->max_overlap},    {"mean_overlap", d->mean_overlap},
        {"max_overlap_end", d->overlap_after},
        {"residual", d->residual},          {"virial", d->virial},
        {"sweeps", (double)d->sweeps},      {"time", stepper->time},
        {"dt", stepper->last_dt},           {"dissipated", d->dissipated},
        {"frozen", (double)d->frozen},      {"deleted", (double)stepper->deleted_last},
        {"deleted_total", (double)stepper->deleted},
        {"cold_restarts", (double)d->cold_restarts},
        {"list_built", (double)d->list_built},
        {"passes", (double)d->passes},
        {"rounds", (double)d->rounds},
        {"accelerated_rows", (double)d->accel_rows},
        {"accelerated_steps", (double)d->accel_steps},
        {"steps", (double)stepper->steps},
    };
    for (size_t k = 0; k < sizeof table / sizeof table[0]; k++)
        if (strcmp(table[k].name, name) == 0) {
            *value = table[k].value;
            return GJ_OK;
        }
    /* the profile: seconds_<part>, and seconds_step their sum */
    if (strncmp(name, "seconds_", 8) == 0) {
        double sum = 0.0;
        for (int k = 0; k < GJ_PHASE_COUNT; k++) {
            sum += stepper->step.seconds[k];
            if (strcmp(name + 8, gj_step_phase_names[k]) == 0) {
                *value = stepper->step.seconds[k];
                return GJ_OK;
            }
        }
        if (strcmp(name + 8, "step") == 0) {
            *value = sum;
            return GJ_OK;
        }
    }
    return gj_fail(&stepper->base, GJ_ERR_UNKNOWN_PARAM, "no diagnostic named '%.64s'", name);
}

GJ_API gj_status gj_stepper_collision_count(const gj_stepper *stepper, size_t *count)
{
    GJ_OUT_ZERO(count);
    GJ_CHECK_HANDLE(stepper);
    GJ_CHECK_PTR(&stepper->base, count);
    *count = stepper->step.nlog;
    return GJ_OK;
}

GJ_API gj_status gj_stepper_collisions(const gj_stepper *stepper, size_t n, uint64_t *id_a,
                                       uint64_t *id_b, double *b, double *pn, double *pt)
{
    GJ_CHECK_HANDLE(stepper);
    size_t count = stepper->step.nlog;
    if (n < count)
        return gj_fail(&stepper->base, GJ_ERR_SIZE,
                       "arrays of %zu entries are too small for %zu recorded collisions", n, count);
    for (size_t k = 0; k < count; k++) {
        const gj_step_collision *c = &stepper->step.log[k];
        if (id_a) id_a[k] = c->id_a;
        if (id_b) id_b[k] = c->id_b;
        if (b) b[k] = c->b;
        if (pn) pn[k] = c->pn;
        if (pt) pt[k] = c->pt;
    }
    return GJ_OK;
}

GJ_API gj_status gj_stepper_reset(gj_stepper *stepper)
{
    GJ_CHECK_HANDLE(stepper);
    gj_step_forget(&stepper->step);
    memset(&stepper->step.diag, 0, sizeof stepper->step.diag);
    memset(stepper->step.seconds, 0, sizeof stepper->step.seconds);
    stepper->time = 0.0;
    stepper->last_dt = 0.0;
    stepper->steps = 0;
    stepper->deleted = 0;
    stepper->deleted_last = 0;
    return GJ_OK;
}

/* ---- Checkpoint (base/ckpt_format.h) ------------------------------------------------- */

/* The contact memory is written by ids only (with the impulses): its
 * indices are a cache of where those ids were at the end of the last step.
 * A loaded memory has every index invalid, so the next step's
 * memory_refresh() (timestep.c) finds each entry's grains by id, as it does
 * anyway after any removal or reorder; for entries whose indices still held
 * it finds the same indices, and it keeps the entries' order, so the step
 * sees exactly the memory it would have seen without the checkpoint. A
 * file can then name no index (or row count) that would have to be
 * allocated or trusted. */
#define MEMORY_CKPT_BYTES 32 /* id_lo, id_hi, pn, pt */
#define LOG_CKPT_BYTES 40    /* id_a, id_b, b, pn, pt */

void gj_stepper_ckpt_save(const gj_stepper *s, gj_ckw *w)
{
    gj_ckw_params(w, &s->base);
    gj_ckw_f64(w, s->time);
    gj_ckw_f64(w, s->last_dt);
    gj_ckw_u64(w, s->steps);
    gj_ckw_u64(w, s->deleted);
    gj_ckw_u64(w, s->deleted_last);
    /* The last step's diagnostics: gj_stepper_diagnostic() reads them. */
    const gj_step_diag *d = &s->step.diag;
    gj_ckw_u64(w, d->contacts);
    gj_ckw_u64(w, d->collisions);
    gj_ckw_f64(w, d->max_overlap);
    gj_ckw_f64(w, d->mean_overlap);
    gj_ckw_f64(w, d->residual);
    gj_ckw_f64(w, d->virial);
    gj_ckw_u64(w, d->sweeps);
    gj_ckw_f64(w, d->dissipated);
    gj_ckw_u64(w, d->frozen);
    gj_ckw_f64(w, d->overlap_after);
    const gj_step_memory *m = &s->step.memory;
    gj_ckw_u64(w, m->count);
    for (size_t k = 0; k < m->count; k++) {
        const gj_step_entry *e = &m->entry[k];
        gj_ckw_u64(w, e->id_lo);
        gj_ckw_u64(w, e->hi == GJ_STEP_AT_TARGET ? UINT64_MAX : e->id_hi);
        gj_ckw_f64(w, e->pn);
        gj_ckw_f64(w, e->pt);
    }
    /* The collision record of the last advance call (gj_stepper_collisions()). */
    gj_ckw_u64(w, s->step.nlog);
    for (size_t k = 0; k < s->step.nlog; k++) {
        const gj_step_collision *c = &s->step.log[k];
        gj_ckw_u64(w, c->id_a);
        gj_ckw_u64(w, c->id_b);
        gj_ckw_f64(w, c->b);
        gj_ckw_f64(w, c->pn);
        gj_ckw_f64(w, c->pt);
    }
    /* Version 2: whether the last step built the pair list, and the list
     * (pairlist.h): the next steps filter it, in its order, so a run that
     * goes on from a load sees the pairs in the order it would have. Slots
     * are written by id; the candidates name slots of this list. */
    gj_ckw_u64(w, d->list_built);
    /* Version 3: the correction's passes, rounds and accelerated stage. */
    gj_ckw_u64(w, d->passes);
    gj_ckw_u64(w, d->rounds);
    gj_ckw_u64(w, d->accel_rows);
    gj_ckw_u64(w, d->accel_steps);
    gj_pairlist_ckpt_save(&s->step.list, w);
}

static gj_status load_diag(gj_ckr *r, gj_step_diag *d)
{
    gj_status st = gj_ckr_size(r, "contacts", &d->contacts);
    if (st == GJ_OK) st = gj_ckr_size(r, "collisions", &d->collisions);
    if (st == GJ_OK) st = gj_ckr_nonneg(r, "max_overlap", &d->max_overlap);
    if (st == GJ_OK) st = gj_ckr_nonneg(r, "mean_overlap", &d->mean_overlap);
    if (st == GJ_OK) st = gj_ckr_finite(r, "residual", &d->residual);
    if (st == GJ_OK) st = gj_ckr_finite(r, "virial", &d->virial);
    if (st == GJ_OK) st = gj_ckr_size(r, "sweeps", &d->sweeps);
    if (st == GJ_OK) st = gj_ckr_finite(r, "dissipated", &d->dissipated);
    if (st == GJ_OK) st = gj_ckr_size(r, "frozen", &d->frozen);
    if (st == GJ_OK) st = gj_ckr_nonneg(r, "overlap_after", &d->overlap_after);
    return st;
}

static gj_status load_memory(gj_ckr *r, gj_step_memory *m)
{
    size_t n;
    gj_status st = gj_ckr_count(r, "contact memory count", MEMORY_CKPT_BYTES, &n);
    if (st != GJ_OK || n == 0) return st;
    m->entry = malloc(n * sizeof *m->entry);
    m->raw = malloc(n * sizeof *m->raw);
    if (m->entry == NULL || m->raw == NULL) return gj_ckr_nomem(r, "the contact memory");
    m->capacity = n;
    for (size_t k = 0; k < n; k++) {
        gj_step_entry *e = &m->entry[k];
        st = gj_ckr_u64(r, "contact id_lo", &e->id_lo);
        if (st == GJ_OK) st = gj_ckr_u64(r, "contact id_hi", &e->id_hi);
        if (st == GJ_OK) st = gj_ckr_finite(r, "contact pn", &e->pn);
        if (st == GJ_OK) st = gj_ckr_finite(r, "contact pt", &e->pt);
        if (st != GJ_OK) return st;
        if (e->id_lo == UINT64_MAX || e->id_lo == e->id_hi)
            return gj_ckr_fail(r, GJ_ERR_PARSE,
                               "contact %zu: ids %llu and %llu do not name a pair of grains (or a "
                               "grain and the target)",
                               k, (unsigned long long)e->id_lo, (unsigned long long)e->id_hi);
        /* No index holds: memory_refresh() re-indexes by id (see above). */
        e->lo = SIZE_MAX;
        e->hi = e->id_hi == UINT64_MAX ? GJ_STEP_AT_TARGET : 0;
        m->count = k + 1;
    }
    return GJ_OK;
}

static gj_status load_log(gj_ckr *r, gj_step *s)
{
    size_t n;
    gj_status st = gj_ckr_count(r, "collision record count", LOG_CKPT_BYTES, &n);
    if (st != GJ_OK || n == 0) return st;
    s->log = malloc(n * sizeof *s->log);
    if (s->log == NULL) return gj_ckr_nomem(r, "the collision record");
    s->cap_log = n;
    for (size_t k = 0; k < n; k++) {
        gj_step_collision *c = &s->log[k];
        st = gj_ckr_u64(r, "collision id_a", &c->id_a);
        if (st == GJ_OK) st = gj_ckr_u64(r, "collision id_b", &c->id_b);
        if (st == GJ_OK) st = gj_ckr_nonneg(r, "collision b", &c->b);
        if (st == GJ_OK) st = gj_ckr_finite(r, "collision pn", &c->pn);
        if (st == GJ_OK) st = gj_ckr_finite(r, "collision pt", &c->pt);
        if (st != GJ_OK) return st;
        s->nlog = k + 1;
    }
    return GJ_OK;
}

gj_status gj_stepper_ckpt_load(gj_ckr *r, gj_stepper **out)
{
    *out = NULL;
    gj_stepper *s;
    if (gj_stepper_create(&s) != GJ_OK) return gj_ckr_nomem(r, "a stepper handle");
    gj_status st = gj_ckr_params(r, &s->base);
    if (st == GJ_OK) st = gj_ckr_nonneg(r, "time", &s->time);
    if (st == GJ_OK) st = gj_ckr_nonneg(r, "last dt", &s->last_dt);
    if (st == GJ_OK) st = gj_ckr_u64(r, "steps", &s->steps);
    if (st == GJ_OK) st = gj_ckr_u64(r, "deleted", &s->deleted);
    if (st == GJ_OK) st = gj_ckr_size(r, "deleted in the last step", &s->deleted_last);
    if (st == GJ_OK && s->deleted_last > s->deleted)
        st = gj_ckr_fail(r, GJ_ERR_PARSE, "deleted in the last step (%zu) exceeds deleted (%llu)",
                         s->deleted_last, (unsigned long long)s->deleted);
    if (st == GJ_OK) st = load_diag(r, &s->step.diag);
    if (st == GJ_OK) st = load_memory(r, &s->step.memory);
    if (st == GJ_OK) st = load_log(r, &s->step);
    /* Version 1 has no pair list: the next step builds one. */
    if (st == GJ_OK && r->version >= 2) st = gj_ckr_size(r, "list built", &s->step.diag.list_built);
    if (st == GJ_OK && s->step.diag.list_built > 1)
        st = gj_ckr_fail(r, GJ_ERR_PARSE, "list built is %zu, not 0 or 1", s->step.diag.list_built);
    gj_step_diag *d = &s->step.diag;
    if (st == GJ_OK && r->version >= 3) {
        st = gj_ckr_size(r, "passes", &d->passes);
        if (st == GJ_OK) st = gj_ckr_size(r, "rounds", &d->rounds);
        if (st == GJ_OK && d->rounds > GJ_STEP_ROUNDS)
            st = gj_ckr_fail(r, GJ_ERR_PARSE, "rounds is %zu, more than %d", d->rounds, GJ_STEP_ROUNDS);
        if (st == GJ_OK) st = gj_ckr_size(r, "accelerated rows", &d->accel_rows);
        if (st == GJ_OK) st = gj_ckr_size(r, "accelerated steps", &d->accel_steps);
    } else if (st == GJ_OK) {
        /* Before version 3 there was no accelerated stage: a file that
         * cannot name the parameter gets the behaviour of the library that
         * wrote it. */
        s->accelerate_after = 0.0;
    }
    if (st == GJ_OK && r->version >= 2) st = gj_pairlist_ckpt_load(r, &s->step.list);
    if (st == GJ_OK) st = gj_ckr_end(r);
    if (st != GJ_OK) {
        gj_stepper_destroy(s);
        return st;
    }
    *out = s;
    return GJ_OK;
}

void gj_stepper_ckpt_swap(gj_stepper *live, gj_stepper *staged)
{
    gj_stepper t = *live;
    *live = *staged;
    *staged = t;
    /* The attachments stay the caller's (stepper.h): the live handle keeps
     * the target and boundary it had. */
    live->target = staged->target;
    live->boundary = staged->boundary;
    staged->target = NULL;
    staged->boundary = NULL;
}
