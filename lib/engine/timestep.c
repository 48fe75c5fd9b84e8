/* One timestep of the hard-disc engine; the method is in timestep.h. */
#include "engine/timestep.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "base/grow.h"
#include "engine/separate.h"

const char *const gj_step_phase_names[GJ_PHASE_COUNT] = {
    "drift", "pairs", "room", "adopt", "contacts", "active", "solve", "shifts", "correction",
    "memory"};

/* The profile's clock: wall time, read only when profiling. */
static double clock_now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* Adds the time since *mark to phase k and moves the mark (profiling only). */
static void lap(gj_step *s, int k, double *mark)
{
    if (!s->profile) return;
    const double t = clock_now();
    s->seconds[k] += t - *mark;
    *mark = t;
}

void gj_step_init(gj_step *s)
{
    memset(s, 0, sizeof *s);
    gj_cells_init(&s->cells);
    gj_cell_pairs_init(&s->pairs);
    gj_pairlist_init(&s->list);
    gj_active_init(&s->solve_set);
    gj_active_init(&s->correct_set);
    gj_separate_accel_init(&s->accel);
    s->accel.after = 10;
    s->accel.iterations = 200;
    s->dt = 0.01;
    s->eps = 0.9;
    s->mu = 0.5;
    s->beta0 = 0.0;
    s->slop = 5e-3;
    s->tol = 1e-10;
    s->sweeps = 50;
    s->passes = 20;
    s->warm = 1;
    s->margin = 0.3;
    s->skin = 0.0;
    s->wall[0] = s->wall[2] = -INFINITY;
    s->wall[1] = s->wall[3] = INFINITY;
}

void gj_step_free(gj_step *s)
{
    gj_cells_free(&s->cells);
    gj_cell_pairs_free(&s->pairs);
    gj_pairlist_free(&s->list);
    free(s->contacts);
    free(s->tau);
    free(s->bcol);
    free(s->memory.entry);
    free(s->memory.raw);
    free(s->memory.row);
    free(s->near);
    free(s->slot);
    free(s->wall_of);
    free(s->body);
    free(s->sep_body);
    gj_active_free(&s->solve_set);
    gj_active_free(&s->correct_set);
    gj_separate_accel_free(&s->accel);
    free(s->log);
    gj_step_init(s);
}

static int grow_scratch(gj_step *s, size_t need)
{
    if (need <= s->cap_contacts) return 0;
    size_t cap;
    if (gj_grow_capacity(s->cap_contacts, need, sizeof(gj_contact), &cap) != 0) return -1;
    /* Contents need not survive (rebuilt every step): a fresh aligned block. */
    gj_contact *c = aligned_alloc(GJ_CONTACT_ALIGN, cap * sizeof *c);
    if (c == NULL) return -1;
    free(s->contacts);
    s->contacts = c;
    size_t cap_rest = s->cap_contacts;
    const gj_grow_array rest[] = {{(void **)&s->tau, sizeof *s->tau},
                                  {(void **)&s->bcol, sizeof *s->bcol}};
    if (gj_grow_together(rest, 2, &cap_rest, cap) != 0) return -1;
    s->cap_contacts = cap;
    return 0;
}

/* Room for n grains in the per-grain scratch (they share cap_grains). */
static int grow_per_grain(gj_step *s, size_t n)
{
    const gj_grow_array arrays[] = {
        {(void **)&s->near, sizeof *s->near}, {(void **)&s->wall_of, sizeof *s->wall_of},
        {(void **)&s->body, sizeof *s->body}, {(void **)&s->sep_body, sizeof *s->sep_body},
        {(void **)&s->slot, sizeof *s->slot}};
    return gj_grow_together(arrays, sizeof arrays / sizeof arrays[0], &s->cap_grains, n);
}

/* Makes the memory hold up to `entries` entries (keeping those it has) and
 * rows for `grains` grains. On failure the arrays that grew keep their room
 * (harmless: the capacities say what is usable). */
static int grow_memory(gj_step_memory *m, size_t entries, size_t grains)
{
    const gj_grow_array both[] = {{(void **)&m->raw, sizeof *m->raw},
                                  {(void **)&m->entry, sizeof *m->entry}};
    if (gj_grow_together(both, 2, &m->capacity, entries) != 0) return -1;
    return gj_grow((void **)&m->row, &m->cap_rows, grains + 1, sizeof *m->row);
}

/* Sorts the memory's raw entries into rows for `grains` grains: a stable
 * counting sort by the lower index. */
static void memory_sort(gj_step_memory *m, size_t grains)
{
    size_t *row = m->row;
    memset(row, 0, (grains + 1) * sizeof *row);
    for (size_t k = 0; k < m->count; k++) row[m->raw[k].lo + 1]++;
    for (size_t i = 0; i < grains; i++) row[i + 1] += row[i];
    for (size_t k = 0; k < m->count; k++) m->entry[row[m->raw[k].lo]++] = m->raw[k];
    /* row[i] now points one past row i's last entry: shift back. */
    for (size_t i = grains; i > 0; i--) row[i] = row[i - 1];
    row[0] = 0;
    m->rows = grains;
}

/* The current index of the grain with this id, or SIZE_MAX if it is gone. */
static size_t index_of(const gj_grains *g, uint64_t id)
{
    size_t slot = gj_grains_map_find(g, id);
    return slot == GJ_GRAINS_EMPTY ? SIZE_MAX : g->map[slot].index;
}

/* Whether an entry's indices still name its grains. */
static int entry_holds(const gj_step_entry *e, const gj_grains *g)
{
    if (e->lo >= g->count || g->id[e->lo] != e->id_lo) return 0;
    return e->hi == GJ_STEP_AT_TARGET || (e->hi < g->count && g->id[e->hi] == e->id_hi);
}

/* Brings the memory's indices up to date when grains were removed or
 * reordered since it was written (the ids say which): entries of grains
 * that are gone are dropped, the others re-indexed and re-sorted. Needs
 * the memory grown for the current grain count. */
static void memory_refresh(gj_step_memory *m, const gj_grains *g)
{
    size_t k = 0;
    while (k < m->count && entry_holds(&m->entry[k], g)) k++;
    if (k == m->count) return; /* the usual case: nothing moved */
    size_t kept = 0;
    for (k = 0; k < m->count; k++) {
        gj_step_entry e = m->entry[k];
        if (!entry_holds(&e, g)) {
            e.lo = index_of(g, e.id_lo);
            if (e.lo == SIZE_MAX) continue;
            if (e.hi != GJ_STEP_AT_TARGET) {
                e.hi = index_of(g, e.id_hi);
                if (e.hi == SIZE_MAX) continue;
                if (e.lo > e.hi) { /* (pn, pt) do not depend on the order */
                    size_t t = e.lo;
                    e.lo = e.hi;
                    e.hi = t;
                    uint64_t u = e.id_lo;
                    e.id_lo = e.id_hi;
                    e.id_hi = u;
                }
            }
        }
        m->raw[kept++] = e;
    }
    m->count = kept;
    memory_sort(m, g->count);
}

/* The last step's entry for the pair lo < hi (hi = GJ_STEP_AT_TARGET: the
 * target), or NULL. */
static const gj_step_entry *previous_contact(const gj_step *s, size_t lo, size_t hi)
{
    const gj_step_memory *m = &s->memory;
    if (lo >= m->rows) return NULL;
    for (size_t k = m->row[lo]; k < m->row[lo + 1]; k++)
        if (m->entry[k].hi == hi) return &m->entry[k];
    return NULL;
}

void gj_step_forget(gj_step *s)
{
    s->memory.count = 0;
    s->memory.rows = 0;
    gj_pairlist_forget(&s->list);
}

static void wrap_all(gj_grains *g, double lx, double ly)
{
    if (!(lx > 0.0) && !(ly > 0.0)) return; /* open: nothing to wrap */
    for (size_t k = 0; k < g->count; k++) {
        if (lx > 0.0) {
            g->x[k] -= lx * floor(g->x[k] / lx);
            if (g->x[k] >= lx) g->x[k] = 0.0; /* -tiny wraps to lx in rounding */
        }
        if (ly > 0.0) {
            g->y[k] -= ly * floor(g->y[k] / ly);
            if (g->y[k] >= ly) g->y[k] = 0.0;
        }
    }
}

/* Reflecting walls: a grain whose rim crossed a wall during the drift is
 * mirrored back with its normal velocity reversed, which is exactly where
 * an elastic specular bounce at the touching instant puts it. */
static void reflect_walls(const gj_step *s, gj_grains *g)
{
    const double *w = s->wall;
    for (size_t i = 0; i < g->count; i++) {
        if (g->inv_m[i] == 0.0) continue;
        double r = g->r[i];
        if (g->x[i] - r < w[0] && g->vx[i] < 0.0) {
            g->x[i] = 2.0 * (w[0] + r) - g->x[i];
            g->vx[i] = -g->vx[i];
        } else if (g->x[i] + r > w[1] && g->vx[i] > 0.0) {
            g->x[i] = 2.0 * (w[1] - r) - g->x[i];
            g->vx[i] = -g->vx[i];
        }
        if (g->y[i] - r < w[2] && g->vy[i] < 0.0) {
            g->y[i] = 2.0 * (w[2] + r) - g->y[i];
            g->vy[i] = -g->vy[i];
        } else if (g->y[i] + r > w[3] && g->vy[i] > 0.0) {
            g->y[i] = 2.0 * (w[3] - r) - g->y[i];
            g->vy[i] = -g->vy[i];
        }
    }
}

/* After the position correction: rims back inside the walls. */
static void clamp_walls(const gj_step *s, gj_grains *g)
{
    const double *w = s->wall;
    for (size_t i = 0; i < g->count; i++) {
        if (g->inv_m[i] == 0.0) continue;
        double r = g->r[i];
        if (g->x[i] - r < w[0]) g->x[i] = w[0] + r;
        if (g->x[i] + r > w[1]) g->x[i] = w[1] - r;
        if (g->y[i] - r < w[2]) g->y[i] = w[2] + r;
        if (g->y[i] + r > w[3]) g->y[i] = w[3] - r;
    }
}

/* Time tau in [0, dt] since the pair touched, going back along the
 * straight relative motion: |dr - dv tau| = sigma, dr = x_j - x_i now. */
static double backtrack(double dx, double dy, double dvx, double dvy, double sigma, double dt)
{
    double a = dvx * dvx + dvy * dvy, b = dx * dvx + dy * dvy;
    double c = dx * dx + dy * dy - sigma * sigma; /* < 0: overlapping */
    if (a == 0.0 || c >= 0.0) return 0.0;
    /* a tau^2 - 2 b tau + c = 0, positive root (c < 0 gives one). */
    double disc = b * b - a * c;
    double tau = (b + sqrt(disc)) / a;
    return tau < 0.0 ? 0.0 : (tau > dt ? dt : tau);
}

/* Copies the solve's velocities back into the grains and returns the
 * kinetic energy (translational + rotational) they lost: summed per grain
 * over the grains whose velocity changed, which is exact where a difference
 * of two sums over all grains would lose digits. */
static double scatter_and_dissipation(const gj_body *b, const size_t *slot, gj_grains *g)
{
    double lost = 0.0;
    for (size_t k = 0; k < g->count; k++) {
        const gj_body *bk = &b[slot[k]];
        double vx = bk->vx, vy = bk->vy, w = bk->w;
        if (vx == g->vx[k] && vy == g->vy[k] && w == g->w[k]) continue;
        lost += 0.5 * (g->m[k] * ((g->vx[k] * g->vx[k] + g->vy[k] * g->vy[k]) - (vx * vx + vy * vy)) +
                       g->I[k] * (g->w[k] * g->w[k] - w * w));
        g->vx[k] = vx;
        g->vy[k] = vy;
        g->w[k] = w;
    }
    return lost;
}

static inline double max2(double a, double b)
{
    return a > b ? a : b;
}

static inline double min2(double a, double b)
{
    return a < b ? a : b;
}

/* The collision parameter: |sin| of the angle between the contact normal
 * (nx, ny) and the centres' relative velocity (gx, gy). */
static double collision_parameter(double gx, double gy, double nx, double ny)
{
    double speed = hypot(gx, gy);
    return speed > 0.0 ? fabs(-gx * ny + gy * nx) / speed : 0.0;
}

/* Whether a pair has something the solve and the correction can move. */
static inline int movable(const gj_body *body, const gj_cell_pair *p)
{
    return body[p->i].inv_m != 0.0 || body[p->j].inv_m != 0.0;
}

/* Whether this step's correction gets its accelerated stage (separate.h). */
static inline int accelerated(const gj_step *s)
{
    return s->accel.after > 0 && s->passes > s->accel.after;
}

/* Whether a grain at (x, y) of radius up to rmax can touch the target. */
static int near_target(const gj_target_geom *t, double x, double y, double rmax)
{
    double hx = t->disc ? t->radius : t->hx, hy = t->disc ? t->radius : t->hy;
    return fabs(x - t->cx) < hx + rmax && fabs(y - t->cy) < hy + rmax;
}

/* Grains touching the target after the drift. Slip and frictional: a wall
 * contact (normal into the surface, at the touching instant for a new
 * one). Stick: the grain is moved back to where it touched and frozen. */
static size_t target_contacts(gj_step *s, gj_grains *g, const gj_target_geom *geom,
                              double rmax, size_t nc, double *overlap_sum)
{
    for (size_t i = 0; i < g->count; i++) {
        if (g->inv_m[i] == 0.0 || !near_target(geom, g->x[i], g->y[i], rmax)) continue;
        double nx, ny, d = gj_target_geom_distance(geom, g->x[i], g->y[i], &nx, &ny);
        double r = g->r[i];
        if (d >= r) continue;
        double vn = -(g->vx[i] * nx + g->vy[i] * ny); /* speed into the surface */
        const gj_step_entry *before = previous_contact(s, i, GJ_STEP_AT_TARGET);
        int fresh = before == NULL;
        double tau = fresh && vn > 0.0 ? fmin((r - d) / vn, s->dt) : 0.0;
        if (tau > 0.0) { /* the normal where it touched (matters at corners) */
            double bx = g->x[i] - g->vx[i] * tau, by = g->y[i] - g->vy[i] * tau;
            gj_target_geom_distance(geom, bx, by, &nx, &ny);
        }
        double rel = (r - d) / r;
        s->diag.max_overlap = fmax(s->diag.max_overlap, rel);
        if (s->rule == GJ_RULE_STICK) {
            g->x[i] -= g->vx[i] * tau;
            g->y[i] -= g->vy[i] * tau;
            gj_grains_freeze_at(g, i);
            s->body[s->slot[i]] = (gj_body){0.0, 0.0, 0.0, 0.0, 0.0}; /* as frozen: at rest */
            s->diag.frozen++;
            continue;
        }
        *overlap_sum += rel;
        int slip = s->rule == GJ_RULE_SLIP;
        /* Lever arm: r at the touching instant, the centre's distance to the
         * surface for an enduring contact. */
        double lever = tau > 0.0 ? r : fmin(fmax(d, 0.0), r);
        s->contacts[nc] = (gj_contact){.i = s->slot[i], .j = GJ_CONTACT_WALL, .nx = -nx, .ny = -ny,
                                        .li = lever, .lj = 0.0, .eps = slip ? 1.0 : s->eps_t,
                                        .mu = slip ? 0.0 : s->mu_t, .beta0 = s->beta0,
                                        .fresh = fresh};
        if (!fresh && s->warm) {
            s->contacts[nc].pn_warm = before->pn;
            s->contacts[nc].pt_warm = before->pt;
        }
        s->tau[nc] = tau;
        if (s->record) s->bcol[nc] = collision_parameter(g->vx[i], g->vy[i], -nx, -ny);
        nc++;
    }
    return nc;
}

/* ---- The step ------------------------------------------------------------
 * A preparation that may fail (the drift, the pairs, room for everything
 * the phases write), then phases that cannot: each returns void, so once
 * the preparation succeeded the step runs to its end. A failed preparation
 * undoes the drift, the only change it makes to the grains. */

/* What the preparation works out for the phases, and what they pass on. */
typedef struct {
    size_t n;            /* grains */
    double rmax;         /* the largest radius */
    double margin, skin; /* absolute: the correction's watched gap, the pair list's extra one */
    size_t nc;           /* contacts in s->contacts (find_contacts) */
    size_t np;           /* watched pairs with something movable, in s->pairs (in place) */
    gj_target_geom geom; /* the target's, with a target */
    size_t nwall;        /* with a target: the slots in s->near after the correction */
} step_work;

/* Step 1: every grain moves ballistically, reflected at the walls and
 * wrapped into the box. The sort scratch holds 2 x 16 bytes per grain of
 * capacity and nothing of value between calls (grains_internal.h): it keeps
 * the positions and, with walls, velocities from before, for undo_drift(). */
static void drift(const gj_step *s, gj_grains *g)
{
    const size_t n = g->count;
    const double dt = s->dt;
    double *pos = (double *)(void *)g->sort_a;
    for (size_t k = 0; k < n; k++) {
        pos[2 * k] = g->x[k];
        pos[2 * k + 1] = g->y[k];
        g->x[k] += g->vx[k] * dt;
        g->y[k] += g->vy[k] * dt;
    }
    if (s->walls) {
        double *vel = (double *)(void *)g->sort_b;
        for (size_t k = 0; k < n; k++) {
            vel[2 * k] = g->vx[k];
            vel[2 * k + 1] = g->vy[k];
        }
        reflect_walls(s, g);
    }
    wrap_all(g, s->lx, s->ly);
}

/* Undoes drift() from the copies it kept: the grains are as before the
 * step, bit for bit, and the diagnostics are `before`. */
static void undo_drift(gj_step *s, gj_grains *g, const gj_step_diag *before)
{
    const double *pos = (const double *)(void *)g->sort_a;
    const double *vel = (const double *)(void *)g->sort_b;
    for (size_t k = 0; k < g->count; k++) {
        g->x[k] = pos[2 * k];
        g->y[k] = pos[2 * k + 1];
    }
    if (s->walls) /* the only velocities the drift changes: the reflections */
        for (size_t k = 0; k < g->count; k++) {
            g->vx[k] = vel[2 * k];
            g->vy[k] = vel[2 * k + 1];
        }
    s->diag = *before;
}

/* The step's lengths, from the drifted grains: the largest radius, the
 * margin of the pairs that join the position correction (its pushes and
 * the collision shifts move grains into neighbours that did not overlap
 * after the drift) and the skin of the pair list (pairlist.h; a periodic
 * box needs three cells across, which bounds it). GJ_ERR_NUMERIC: a
 * position overflowed. */
static gj_status measure(gj_step *s, const gj_grains *g, step_work *w)
{
    double rmax = 0.0, rmin = INFINITY;
    int finite = 1;
    for (size_t k = 0; k < g->count; k++) {
        rmax = max2(rmax, g->r[k]);
        rmin = min2(rmin, g->r[k]);
        finite &= isfinite(g->x[k]) & isfinite(g->y[k]);
    }
    s->why = NULL;
    if (!finite) { /* speed x dt beyond the double range: nothing to search */
        s->why = "a grain's position overflowed in the drift (speed x dt beyond the double range)";
        return GJ_ERR_NUMERIC;
    }
    const double margin = s->margin * rmin;
    double skin = s->skin * rmin;
    const double period[2] = {s->lx, s->ly};
    for (int a = 0; a < 2; a++)
        if (period[a] > 0.0) skin = fmin(skin, fmax(0.0, 0.999 * period[a] / 3.0 - 2.0 * rmax - margin));
    w->rmax = rmax;
    w->margin = margin;
    w->skin = skin;
    return GJ_OK;
}

/* This step's watched pairs, into s->pairs: filtered from the list of the
 * last build while it holds (pairlist.h), else from a build staged now,
 * which adopt_pairs() commits. The solve and the correction work on copies
 * of the grains in the list's order (slots: by cell at the build), so their
 * sweeps read memory sequentially whatever the grains' own order: pairs and
 * contacts name slots. */
static gj_status stage_pairs(gj_step *s, const gj_grains *g, const step_work *w)
{
    if (!gj_pairlist_holds(&s->list, g, w->margin, w->skin, s->lx, s->ly)) {
        gj_status st = gj_pairlist_stage(&s->list, &s->cells, g, w->margin, w->skin, w->rmax, s->lx,
                                         s->ly, &s->pairs);
        if (st != GJ_OK) return st;
        s->diag.list_built = 1;
    }
    return gj_pairlist_filter(&s->list, w->margin, s->lx, s->ly, &s->pairs);
}

/* The collision record's room for `contacts` more entries. */
static int grow_log(gj_step *s, size_t contacts)
{
    if (!s->record) return 0;
    return gj_grow((void **)&s->log, &s->cap_log, s->nlog + contacts, sizeof *s->log);
}

/* Room for everything the phases write, for n grains and this step's
 * pairs: the contacts and their memory, the per-grain scratch, the
 * collision record, the active sets and the correction's accelerated
 * stage. */
static gj_status reserve_room(gj_step *s, size_t n)
{
    /* At most one contact per watched pair and one per grain at the target. */
    const size_t max_contacts = s->pairs.count + (s->target ? n : 0);
    if (grow_scratch(s, max_contacts + 1) != 0 ||
        grow_memory(&s->memory, max_contacts > s->memory.count ? max_contacts : s->memory.count, n) != 0 ||
        grow_per_grain(s, n) != 0 || grow_log(s, max_contacts) != 0)
        return GJ_ERR_NOMEM;
    gj_status st = gj_active_reserve(&s->solve_set, n, max_contacts);
    /* The correction's pairs: this step's, or (in a later round) any the
     * candidates give; its accelerated stage: a row for each of them and
     * for every grain at the target at most. */
    const size_t max_pairs = s->pairs.count > gj_pairlist_candidates(&s->list)
                                 ? s->pairs.count
                                 : gj_pairlist_candidates(&s->list);
    if (st == GJ_OK) st = gj_active_reserve(&s->correct_set, n, max_pairs);
    if (st == GJ_OK && accelerated(s))
        st = gj_separate_accel_reserve(&s->accel, n, max_pairs, s->target != NULL ? n : 0);
    return st;
}

/* Everything of the step that can fail: the drift, then what it needs the
 * drifted grains for (their lengths, the pairs) and every allocation. Any
 * failure undoes the drift, so the grains, the contact memory and the
 * diagnostics are as before the step. */
static gj_status prepare(gj_step *s, gj_grains *g, step_work *w, double *mark)
{
    const gj_step_diag before = s->diag;
    memset(&s->diag, 0, sizeof s->diag);
    memset(w, 0, sizeof *w);
    w->n = g->count;
    drift(s, g);
    lap(s, GJ_PHASE_DRIFT, mark);
    if (w->n == 0) return GJ_OK;
    gj_status st = measure(s, g, w);
    if (st == GJ_OK) st = stage_pairs(s, g, w);
    lap(s, GJ_PHASE_PAIRS, mark);
    if (st == GJ_OK) st = reserve_room(s, w->n);
    lap(s, GJ_PHASE_ROOM, mark);
    if (st != GJ_OK) undo_drift(s, g, &before);
    return st;
}

/* Phase: the staged build becomes the pair list, the slot map and the
 * contact memory follow the grains, and the solve gets its copy of them by
 * slot: the contacts read it (and the list's radii) sequentially instead of
 * the grains' arrays through the slot map. The stick rule's freezes patch
 * it. */
static void adopt_pairs(gj_step *s, gj_grains *g, const step_work *w)
{
    gj_pairlist_commit(&s->list, &s->cells, g, w->margin, w->skin, s->lx, s->ly);
    const size_t *grain = s->list.grain; /* slot -> grain */
    for (size_t a = 0; a < w->n; a++) s->slot[grain[a]] = a;
    memory_refresh(&s->memory, g);
    gj_collide_gather(s->body, w->n, grain, g->vx, g->vy, g->w, g->inv_m, g->inv_I);
}

/* Steps 2 and 3 for a touching pair (d2: its squared distance): contact
 * nc, its tau and collision parameter. */
static void pair_contact(gj_step *s, const gj_cell_pair *p, double d2, size_t nc,
                         double *overlap_sum)
{
    const gj_body *bi = &s->body[p->i], *bj = &s->body[p->j];
    const gj_pairlist_pos *at = s->list.pos;
    const double ri = at[p->i].r, rj = at[p->j].r, sigma = ri + rj;
    size_t i = s->list.grain[p->i], j = s->list.grain[p->j];
    double d = sqrt(d2);
    double rel = (sigma - d) / min2(ri, rj);
    s->diag.max_overlap = max2(s->diag.max_overlap, rel);
    *overlap_sum += rel;
    const gj_step_entry *before = previous_contact(s, i < j ? i : j, i < j ? j : i);
    int fresh = before == NULL;
    double dx = p->dx, dy = p->dy, tau = 0.0;
    if (fresh) {
        /* Normal and lever arms at the touching instant. */
        tau = backtrack(dx, dy, bj->vx - bi->vx, bj->vy - bi->vy, sigma, s->dt);
        dx -= (bj->vx - bi->vx) * tau;
        dy -= (bj->vy - bi->vy) * tau;
    }
    double dn = sqrt(dx * dx + dy * dy);
    if (dn == 0.0) { /* coincident centres: a fixed direction */
        dx = 1.0;
        dy = 0.0;
        dn = 1.0;
    }
    s->contacts[nc] = (gj_contact){.i = p->i, .j = p->j, .nx = dx / dn, .ny = dy / dn,
                                    .li = ri * dn / sigma, .lj = rj * dn / sigma,
                                    .eps = s->eps, .mu = s->mu, .beta0 = s->beta0,
                                    .fresh = fresh};
    if (!fresh && s->warm) {
        /* (pn, pt) do not depend on which grain is i: swapping them
         * flips both the normal and the impulse. */
        s->contacts[nc].pn_warm = before->pn;
        s->contacts[nc].pt_warm = before->pt;
    }
    s->tau[nc] = tau;
    if (s->record) /* only when recording: zero cost otherwise */
        s->bcol[nc] = collision_parameter(bi->vx - bj->vx, bi->vy - bj->vy, dx / dn, dy / dn);
}

/* Phase, steps 2 to 4: the contacts, every overlapping pair with
 * something movable, then the grains at the target. The pairs keep (in
 * place) those with something movable, for the position correction. */
static void find_contacts(gj_step *s, gj_grains *g, step_work *w)
{
    size_t nc = 0, np = 0;
    double overlap_sum = 0.0;
    const gj_pairlist_pos *at = s->list.pos;
    for (size_t k = 0; k < s->pairs.count; k++) {
        const gj_cell_pair *p = &s->pairs.pairs[k];
        if (!movable(s->body, p)) continue;
        s->pairs.pairs[np++] = *p;
        const double sigma = at[p->i].r + at[p->j].r, d2 = p->dx * p->dx + p->dy * p->dy;
        if (d2 >= sigma * sigma) continue; /* watched, not touching: no sqrt */
        pair_contact(s, p, d2, nc++, &overlap_sum);
    }
    if (s->target != NULL) nc = target_contacts(s, g, &w->geom, w->rmax, nc, &overlap_sum);
    s->diag.contacts = nc;
    s->diag.mean_overlap = nc ? overlap_sum / (double)nc : 0.0;
    w->nc = nc;
    w->np = np;
}

/* Phase: the active sets of the solve and the correction, in the room
 * reserve_room() made. */
static void fill_active_sets(gj_step *s, const step_work *w)
{
    gj_active_fill(&s->solve_set, w->n, s->contacts, sizeof *s->contacts, w->nc);
    gj_active_fill(&s->correct_set, w->n, s->pairs.pairs, sizeof *s->pairs.pairs, w->np);
}

/* Phase, step 5: the collision solve, its velocities back into the grains.
 * A solve that added kinetic energy (beyond the rounding of the energy it
 * moved) is done again from cold, where only unconverged restitution kicks
 * can add any; if they did, once more with the kicks cut to the budget,
 * which cannot (collide.h). The grains still hold the velocities from
 * before the solve. */
static void solve_collisions(gj_step *s, gj_grains *g, const step_work *w)
{
    const size_t n = w->n, nc = w->nc;
    const size_t *grain = s->list.grain;
    gj_collide_state cs = {s->body, 0.0, 0.0, 0.0, 0};
    int friction = gj_collide_prepare(s->contacts, nc, &cs);
    gj_collide_stats stats = {0, 0, 0.0, 0.0};
    if (nc > 0) gj_collide_solve(s->contacts, nc, &cs, s->sweeps, s->tol, friction, &s->solve_set, &stats);
    for (int retry = 0; retry < 2 && stats.work > 1e-10 * stats.moved; retry++) {
        if (retry == 0 && !s->warm) continue;
        s->diag.cold_restarts++;
        gj_collide_gather(s->body, n, grain, g->vx, g->vy, g->w, g->inv_m, g->inv_I);
        for (size_t k = 0; k < nc; k++) s->contacts[k].pn_warm = s->contacts[k].pt_warm = 0.0;
        cs.clamp_kicks = retry == 1;
        friction = gj_collide_prepare(s->contacts, nc, &cs);
        gj_collide_solve(s->contacts, nc, &cs, s->sweeps, s->tol, friction, &s->solve_set, &stats);
    }
    s->diag.dissipated = scatter_and_dissipation(s->body, s->slot, g);
    s->diag.sweeps = stats.iterations;
    s->diag.residual = stats.residual;
}

/* Phase, step 6: each grain of a new collision moves by its velocity
 * change times tau, which puts an isolated pair on its continuous-time
 * trajectory; every contact goes into the diagnostics, and each new
 * collision into the record. The moves are summed per grain in the sort
 * scratch (free since adopt_pairs()). A collision moves neither grain by
 * more than twice its overlap: an isolated pair's shift is within that (it
 * undoes the overlap, scaled by the restitution and the mass ratio), a pair
 * in a pile can carry an impulse that would throw its grains into their
 * neighbours. */
static void collision_shifts(gj_step *s, gj_grains *g, const step_work *w)
{
    const size_t n = w->n;
    const size_t *grain = s->list.grain;
    double *shift = (double *)(void *)g->sort_a;
    memset(shift, 0, 2 * n * sizeof *shift);
    for (size_t k = 0; k < w->nc; k++) {
        const gj_contact *c = &s->contacts[k];
        size_t i = grain[c->i], j = c->j == GJ_CONTACT_WALL ? GJ_CONTACT_WALL : grain[c->j];
        if (c->gn0 > 0.0 && c->fresh) {
            s->diag.collisions++;
            if (s->record)
                s->log[s->nlog++] = (gj_step_collision){
                    g->id[i], j == GJ_CONTACT_WALL ? UINT64_MAX : g->id[j], s->bcol[k], c->pn,
                    c->pt};
        }
        s->diag.virial += (c->li + c->lj) * c->pn;
        double tau = s->tau[k];
        if (tau == 0.0 || (c->pn == 0.0 && c->pt == 0.0)) continue;
        double px = c->pn * c->nx - c->pt * c->ny, py = c->pn * c->ny + c->pt * c->nx;
        /* The overlap now: the stick rule may have moved a partner back. */
        double depth, nx, ny;
        if (j == GJ_CONTACT_WALL)
            depth = g->r[i] - gj_target_geom_distance(&w->geom, g->x[i], g->y[i], &nx, &ny);
        else
            depth = g->r[i] + g->r[j] - hypot(gj_min_image(g->x[j] - g->x[i], s->lx),
                                              gj_min_image(g->y[j] - g->y[i], s->ly));
        const double inv_m_lighter =
            j == GJ_CONTACT_WALL || g->inv_m[i] > g->inv_m[j] ? g->inv_m[i] : g->inv_m[j];
        const double move = hypot(px, py) * inv_m_lighter * tau; /* the larger of the two shifts */
        if (move > 2.0 * depth) tau *= depth > 0.0 ? 2.0 * depth / move : 0.0;
        shift[2 * i] -= px * g->inv_m[i] * tau;
        shift[2 * i + 1] -= py * g->inv_m[i] * tau;
        if (j == GJ_CONTACT_WALL) continue;
        shift[2 * j] += px * g->inv_m[j] * tau;
        shift[2 * j + 1] += py * g->inv_m[j] * tau;
    }
    for (size_t k = 0; k < n; k++) {
        g->x[k] += shift[2 * k];
        g->y[k] += shift[2 * k + 1];
    }
}

/* The slots of the movable grains within `reach` of the target (radius
 * included), into s->near; returns how many. */
static size_t near_grains(gj_step *s, const gj_grains *g, const gj_target_geom *geom, double reach)
{
    size_t count = 0;
    for (size_t i = 0; i < g->count; i++)
        if (g->inv_m[i] != 0.0 && near_target(geom, g->x[i], g->y[i], reach))
            s->near[count++] = s->slot[i]; /* the correction's wall grains are slots */
    return count;
}

/* The next correction round's pairs, into s->pairs and the correction's
 * active set: those within the margin where the grains are now, with
 * something movable, while the pair list's candidates still hold them all
 * (a skin > 0; pairlist.h). Those come without a search and in the room the
 * first filter made: nothing to allocate, which the step may not do now. 0:
 * the candidates do not hold. */
static int next_round_pairs(gj_step *s, const gj_grains *g, step_work *w)
{
    /* The list holds where the grains are now (it refreshes the positions
     * by slot, the bound's origins). */
    if (!(w->skin > 0.0) || !gj_pairlist_holds(&s->list, g, w->margin, w->skin, s->lx, s->ly))
        return 0;
    gj_pairlist_refilter(&s->list, w->margin, s->lx, s->ly, &s->pairs);
    size_t np = 0;
    for (size_t k = 0; k < s->pairs.count; k++) {
        const gj_cell_pair *p = &s->pairs.pairs[k];
        if (movable(s->body, p)) s->pairs.pairs[np++] = *p;
    }
    gj_active_fill(&s->correct_set, w->n, s->pairs.pairs, sizeof *s->pairs.pairs, np);
    w->np = np;
    return 1;
}

/* Phase, step 7: what overlap remains is pushed out, velocities untouched,
 * over the pairs within the margin, no grain farther than half the margin
 * from where they were found (separate.h): so the correction cannot push a
 * grain into a pair it does not watch. Where that bound stopped a push,
 * another round starts from where the grains are (next_round_pairs()).
 * Then the rims go back inside the walls and the grains into the box. */
static void correct_positions(gj_step *s, gj_grains *g, step_work *w)
{
    const double reach = 0.5 * w->margin;
    const gj_pairlist_pos *at = s->list.pos;
    const gj_separate_bound bound = {&at[0].x, sizeof *at / sizeof(double), reach};
    gj_separate_wall wall = {&w->geom, s->near, 0};
    gj_separate_accel *accel = accelerated(s) ? &s->accel : NULL;
    gj_separate_args args = {.n = w->n, .x = g->x, .y = g->y, .r = g->r, .inv_m = g->inv_m,
                             .map = s->list.grain, .lx = s->lx, .ly = s->ly,
                             .max_passes = s->passes, .slop = s->slop,
                             .wall = s->target != NULL ? &wall : NULL,
                             .active = &s->correct_set, .scratch = s->sep_body, .accel = accel,
                             .bound = &bound};
    gj_separate_stats sep;
    size_t passes = 0, rounds = 0;
    for (;;) {
        /* Every grain the bound lets reach the target. */
        if (s->target != NULL) wall.count = near_grains(s, g, &w->geom, w->rmax + reach);
        args.pairs = s->pairs.pairs;
        args.npairs = w->np;
        gj_separate_active(&args, &sep);
        passes += sep.passes;
        rounds++;
        if (sep.bounded == 0 || sep.max_overlap <= s->slop * (1.0 + 1e-3) || rounds == GJ_STEP_ROUNDS)
            break;
        if (!next_round_pairs(s, g, w)) break;
    }
    w->nwall = wall.count;
    s->diag.overlap_after = sep.max_overlap;
    s->diag.passes = passes;
    s->diag.rounds = rounds;
    s->diag.accel_rows = accel != NULL ? accel->rows : 0;
    s->diag.accel_steps = accel != NULL ? accel->steps : 0;
    if (s->walls) clamp_walls(s, g);
    wrap_all(g, s->lx, s->ly);
}

/* The grains touching the target at the end of the step, with the
 * impulses of their wall contact if they had a lasting one, as memory
 * entries from `count` on; returns the new count. */
static size_t remember_target(gj_step *s, const gj_grains *g, const step_work *w, size_t count)
{
    const size_t *grain = s->list.grain;
    for (size_t q = 0; q < w->nwall; q++) s->wall_of[grain[s->near[q]]] = SIZE_MAX;
    for (size_t k = 0; k < w->nc; k++)
        if (s->contacts[k].j == GJ_CONTACT_WALL) s->wall_of[grain[s->contacts[k].i]] = k;
    for (size_t q = 0; q < w->nwall; q++) {
        size_t i = grain[s->near[q]];
        double nx, ny, d = gj_target_geom_distance(&w->geom, g->x[i], g->y[i], &nx, &ny);
        if (d >= g->r[i]) continue;
        gj_step_entry e = {i, GJ_STEP_AT_TARGET, g->id[i], UINT64_MAX, 0.0, 0.0};
        size_t k = s->wall_of[i];
        if (k != SIZE_MAX && !s->contacts[k].fresh) {
            e.pn = s->contacts[k].pn;
            e.pt = s->contacts[k].pt;
        }
        s->memory.raw[count++] = e;
    }
    return count;
}

/* Phase, step 8: the contact memory for the next step, the pairs (and grains at
 * the target) that end this step overlapping, within the slop the
 * correction leaves. If they still overlap after the next drift, that is
 * the same contact going on (no new restitution), which keeps a pressed
 * pile from chattering; a pair that ends apart collides afresh. (Taking
 * the contacts found after the drift instead would call a pile contact
 * that the correction opened a new collision each step.) Only a contact of
 * this step can go on: a pair that the correction pushed into overlap
 * without having touched collides afresh. Each contact keeps its impulses
 * for the warm start. */
static void remember_contacts(gj_step *s, const gj_grains *g, const step_work *w)
{
    const size_t *grain = s->list.grain;
    gj_step_memory *mem = &s->memory;
    size_t count = 0;
    for (size_t k = 0; k < w->nc; k++) {
        const gj_contact *c = &s->contacts[k];
        if (c->j == GJ_CONTACT_WALL) continue; /* remember_target()'s */
        size_t i = grain[c->i], j = grain[c->j];
        if (i > j) { /* entries name the lower grain index first */
            size_t t = i;
            i = j;
            j = t;
        }
        double dx = gj_min_image(g->x[j] - g->x[i], s->lx);
        double dy = gj_min_image(g->y[j] - g->y[i], s->ly), reach = g->r[i] + g->r[j];
        if (dx * dx + dy * dy >= reach * reach) continue;
        /* A collision's impulse is no estimate of a lasting contact's. */
        int lasting = !c->fresh;
        mem->raw[count++] = (gj_step_entry){i, j, g->id[i], g->id[j], lasting ? c->pn : 0.0,
                                             lasting ? c->pt : 0.0};
    }
    if (s->target != NULL) count = remember_target(s, g, w, count);
    mem->count = count;
    memory_sort(mem, w->n);
}

/* The phases, in the room prepare() made: none can fail. */
static void execute(gj_step *s, gj_grains *g, step_work *w, double *mark)
{
    if (s->target != NULL) gj_target_geom_of(s->target, &w->geom);
    adopt_pairs(s, g, w);
    lap(s, GJ_PHASE_ADOPT, mark);
    find_contacts(s, g, w);
    lap(s, GJ_PHASE_CONTACTS, mark);
    fill_active_sets(s, w);
    lap(s, GJ_PHASE_ACTIVE, mark);
    solve_collisions(s, g, w);
    lap(s, GJ_PHASE_SOLVE, mark);
    collision_shifts(s, g, w);
    lap(s, GJ_PHASE_SHIFTS, mark);
    correct_positions(s, g, w);
    lap(s, GJ_PHASE_CORRECTION, mark);
    remember_contacts(s, g, w);
    lap(s, GJ_PHASE_MEMORY, mark);
}

gj_status gj_step_run(gj_step *s, gj_grains *g)
{
    step_work w;
    double mark = s->profile ? clock_now() : 0.0;
    gj_status st = prepare(s, g, &w, &mark);
    if (st != GJ_OK) return st;
    if (w.n > 0) execute(s, g, &w, &mark);
    return GJ_OK;
}
