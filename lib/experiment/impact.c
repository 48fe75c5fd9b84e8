/* The granular jet impact experiment: scene, run to a steady state,
 * measurement windows, results, checkpoint section. Definitions:
 * include/granjet/impact.h, doc/jet.md; the files: impact_output.c. */
#include "granjet/impact.h"

#include "granjet/field.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "io/checkpoint_internal.h"
#include "base/ckpt_format.h"
#include "base/grow.h"
#include "experiment/impact_internal.h"
#include "base/mathconst.h"
#include "base/object.h"

/* ---- Parameters ------------------------------------------------------------ */


#define P_REAL(name, doc, lo, hi, lo_open, hi_open, def, field)                             \
    {name, doc, GJ_PARAM_REAL, lo, hi, lo_open, hi_open, def, offsetof(gj_impact, field), NULL}
#define P_INT(name, doc, lo, hi, def, field)                                                \
    {name, doc, GJ_PARAM_INT, lo, hi, 0, 0, def, offsetof(gj_impact, field), NULL}

static const gj_param_desc impact_params[] = {
    P_REAL("dj", "jet width D_j in grain diameters", 8.0, 1e5, 0, 0, 40.0, dj),
    P_REAL("chi", "target width / jet width", 0.0, 10.0, 1, 0, 0.5, chi),
    {"target", "target shape (width or diameter chi D_j)", GJ_PARAM_CHOICE, 0, 2, 0, 0,
     GJ_TARGET_SQUARE, offsetof(gj_impact, target), gj_target_shape_names},
    P_REAL("aspect", "rectangle height / width (target rectangle only)", 0.0, 100.0, 1, 0, 0.25,
           aspect),
    {"rule", "what a grain touching the target does (gj_boundary's rule)", GJ_PARAM_CHOICE, 0, 2,
     0, 0, GJ_RULE_STICK, offsetof(gj_impact, rule), gj_boundary_rule_names},
    P_REAL("eps_t", "restitution of a frictional target (rule frictional only)", 0.0, 1.0, 0, 0,
           0.9, eps_t),
    P_REAL("mu_t", "friction of a frictional target (rule frictional only)", 0.0, INFINITY, 0, 0,
           0.5, mu_t),
    P_REAL("mu", "grain friction (inf: always stick)", 0.0, INFINITY, 0, 0, 0.5, mu),
    P_REAL("eps", "grain restitution", 0.0, 1.0, 0, 0, 0.9, eps),
    P_REAL("beta0", "tangential restitution of sticking contacts", -1.0, 1.0, 0, 0, 0.0, beta0),
    P_REAL("p", "polydispersity: radii uniform on [1 - p/2, 1 + p/2]", 0.0, 1.9, 0, 0, 0.4, p),
    P_REAL("phi", "packing fraction of the jet", 0.0, 0.9, 1, 1, 0.82, phi),
    P_REAL("u0", "jet speed U0", 0.0, 1e6, 1, 0, 1.0, u0),
    P_INT("seed", "seed of the jet (integer)", 0.0, 9007199254740991.0, 1.0, seed),
    P_INT("threads", "threads of the stepper (the engine is single-threaded for now: 1)", 1.0,
          1.0, 1.0, threads),
    P_REAL("upstream", "free jet from the nozzle's exit to the target's face, in D_j", 0.0,
           100.0, 1, 0, 2.5, upstream),
    P_REAL("nozzle", "nozzle length in D_j: grains in it fly at (0, -U0) exactly", 0.0, 100.0,
           1, 0, 0.25, nozzle),
    P_REAL("dt", "timestep (0: 0.04 / U0)", 0.0, 1e3, 0, 0, 0.0, dt),
    P_INT("sweeps", "collision-solve sweeps per phase", 1.0, 1e6, 10.0, sweeps),
    P_REAL("tolerance", "relative impulse change that ends the solve", 0.0, 1.0, 0, 0, 1e-3,
           tolerance),
    P_INT("passes", "position-correction passes", 0.0, 1e6, 20.0, passes),
    P_REAL("cut", "the cone takes grains at least cut D_j past the target (chi >= 2: beside it)",
           0.0, 100.0, 1, 0, 1.0, cut),
    P_INT("windows", "measurement windows", 2.0, 1000.0, 4.0, windows),
    P_REAL("window", "length of each measurement window in D_j/U0", 0.0, 1e4, 1, 0, 0.5, window),
    P_INT("frame_every", "steps between measured frames (0: 0.5 radii of jet travel)", 0.0, 1e9,
          0.0, frame_every),
    P_REAL("max_time", "give up if not steady after max_time D_j/U0", 0.0, 1e6, 1, 0, 30.0,
           max_time),
};
static const gj_param_table impact_table = {impact_params,
                                            sizeof impact_params / sizeof impact_params[0]};

/* ---- Handle ---------------------------------------------------------------- */

static gj_status create_owned(gj_impact_owned *h)
{
    memset(h, 0, sizeof *h);
    gj_status st = gj_grains_create(&h->grains);
    if (st == GJ_OK) st = gj_jet_create(&h->jet);
    if (st == GJ_OK) st = gj_target_create(&h->target);
    if (st == GJ_OK) st = gj_boundary_create(&h->boundary);
    if (st == GJ_OK) st = gj_stepper_create(&h->stepper);
    if (st == GJ_OK) st = gj_cone_create(&h->probe);
    if (st == GJ_OK) st = gj_cone_create(&h->cone);
    if (st == GJ_OK) st = gj_field_create(&h->field);
    if (st == GJ_OK) st = gj_corr_create(&h->corr);
    if (st == GJ_OK) st = gj_bhist_create(&h->bhist);
    if (st == GJ_OK) st = gj_stepper_attach(h->stepper, h->target, h->boundary);
    return st;
}

void gj_impact_owned_free(gj_impact_owned *h)
{
    gj_stepper_destroy(h->stepper);
    gj_bhist_destroy(h->bhist);
    gj_corr_destroy(h->corr);
    gj_field_destroy(h->field);
    gj_cone_destroy(h->cone);
    gj_cone_destroy(h->probe);
    gj_boundary_destroy(h->boundary);
    gj_target_destroy(h->target);
    gj_jet_destroy(h->jet);
    gj_grains_destroy(h->grains);
    memset(h, 0, sizeof *h);
}

void gj_impact_run_free(gj_impact_run_state *rs)
{
    free(rs->probes);
    free(rs->win);
    memset(rs, 0, sizeof *rs);
}

gj_status gj_impact_new(gj_impact **out)
{
    *out = NULL;
    gj_impact *imp = malloc(sizeof *imp);
    if (imp == NULL) return GJ_ERR_NOMEM;
    memset(imp, 0, sizeof *imp);
    gj_object_init(&imp->base, &impact_table);
    imp->loaded_at = NAN;
    if (create_owned(&imp->h) != GJ_OK) {
        gj_impact_owned_free(&imp->h);
        free(imp);
        return GJ_ERR_NOMEM;
    }
    *out = imp;
    return GJ_OK;
}

GJ_API gj_status gj_impact_create(gj_impact **out)
{
    if (out == NULL) return GJ_ERR_NULL;
    return gj_impact_new(out);
}

static void free_scratch(gj_impact *imp)
{
    free(imp->cid_b);
    free(imp->cb);
    free(imp->bvals);
    free(imp->ref);
}

GJ_API void gj_impact_destroy(gj_impact *imp)
{
    if (imp == NULL) return;
    gj_impact_owned_free(&imp->h);
    gj_impact_run_free(&imp->rs);
    free_scratch(imp);
    free(imp);
}

/* Parameters: generic, frozen once the run has started. */
static gj_status check_frozen(gj_impact *imp, const char *name, double value)
{
    char state[96];
    snprintf(state, sizeof state, "the run has started (at step %s)", GJ_NUM(imp->rs.steps));
    return gj_object_check_frozen(&imp->base, name, value, imp->started, state,
                                  "create a new experiment for");
}

GJ_DEFINE_FROZEN_SETTERS(gj_impact, gj_impact, check_frozen)
GJ_DEFINE_OBJECT_QUERIES(gj_impact, gj_impact)

/* ---- The scene ----------------------------------------------------------- */

#define DEG (180.0 / GJ_PI)

/* Every length the run needs, derived from D_j, chi and the target; the
 * domain is sized so that the cone measurement fits (doc/jet.md). */
void gj_impact_layout(const gj_impact *o, gj_impact_scene *s)
{
    memset(s, 0, sizeof *s);
    s->dj = 2.0 * o->dj;
    s->dt_width = o->chi * s->dj;
    s->hx = s->dt_width / 2;
    s->hy = o->target == GJ_TARGET_RECTANGLE ? o->aspect * s->dt_width / 2 : s->dt_width / 2;
    s->top = s->hy;
    s->rmax_grain = 1.0 + o->p / 2;
    s->lateral = o->chi >= 2.0; /* for chi >= 2 the outflow stays beside the target */
    s->cut_s = o->cut * s->dj;
    /* The band past the cut where the cone is measured before the grains are
     * deleted: half a jet width (at least 20 radii) of outgoing sheet. */
    s->depth = fmax(0.5 * s->dj, 20.0);
    s->up = o->upstream * s->dj;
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
     * from its rough sides (the paper measures >= 400 radii up at its
     * scale; here as far up as the domain goes). */
    s->cx0 = -s->dj / 2 + 2.0;
    s->cx1 = s->dj / 2 - 2.0;
    s->cy1 = s->y_exit - 2.0;
    s->cy0 = s->y_exit - 0.4 * s->up;
    s->r_max = fmin(20.0, 0.45 * fmin(s->cx1 - s->cx0, s->cy1 - s->cy0));
    /* hard grains: only U0 dt matters */
    s->dt = o->dt > 0.0 ? o->dt : 0.04 / o->u0;
    s->frame_every = o->frame_every > 0.0 ? o->frame_every : fmax(1.0, round(0.5 / (o->u0 * s->dt)));
    s->transit = s->dj / o->u0; /* D_j / U0 */
    s->t_window = o->window * s->transit;
    s->t_cap = o->max_time * s->transit;
    s->corr_bins = ceil(s->r_max * 10);
}

/* The checks between parameters; GJ_ERR_INVALID with a message on imp. */
gj_status gj_impact_check(gj_impact *imp, const gj_impact_scene *s)
{
    if (imp->rule != GJ_RULE_FRICTIONAL && (imp->eps_t != 0.9 || imp->mu_t != 0.5))
        return gj_fail(&imp->base, GJ_ERR_INVALID,
                       "eps_t and mu_t only apply to rule frictional (rule %s, eps_t = %s, "
                       "mu_t = %s)",
                       gj_boundary_rule_names[(int)imp->rule], GJ_NUM(imp->eps_t), GJ_NUM(imp->mu_t));
    if (imp->target != GJ_TARGET_RECTANGLE && imp->aspect != 0.25)
        return gj_fail(&imp->base, GJ_ERR_INVALID,
                       "aspect only applies to target rectangle (target %s, aspect = %s)",
                       gj_target_shape_names[(int)imp->target], GJ_NUM(imp->aspect));
    /* Derived from accepted but extreme u0 and dt it can exceed what
     * frame_every accepts (and what a step counter holds). */
    if (s->frame_every > 1e9)
        return gj_fail(&imp->base, GJ_ERR_INVALID,
                       "dt = %s with u0 = %s gives more than 1e9 steps per 0.5 radii of jet "
                       "travel: raise dt or set frame_every",
                       GJ_NUM(s->dt), GJ_NUM(imp->u0));
    if (s->fnx > 65536 || s->fny > 65536 || (double)s->fnx * s->fny > GJ_FIELD_MAX_CELLS)
        return gj_fail(&imp->base, GJ_ERR_INVALID,
                       "dj = %s with chi = %s needs a field grid of %d x %d cells of one grain "
                       "diameter: more than %d cells (or 65536 a side); lower dj or chi",
                       GJ_NUM(imp->dj), GJ_NUM(imp->chi), s->fnx, s->fny, GJ_FIELD_MAX_CELLS);
    if (s->t_window < 4 * s->frame_every * s->dt)
        return gj_fail(&imp->base, GJ_ERR_INVALID,
                       "window = %s D_j/U0 (%s time units) is shorter than 4 frames of %s steps "
                       "of %s: lengthen window or lower frame_every",
                       GJ_NUM(imp->window), GJ_NUM(s->t_window), GJ_NUM(s->frame_every),
                       GJ_NUM(s->dt));
    return GJ_OK;
}

/* ---- The handles' parameters ----------------------------------------------- */

#define KIND_ADAPT(prefix, type)                                                            \
    static gj_status prefix##_count_any(void *h, size_t *n)                                  \
    { return prefix##_param_count((type *)h, n); }                                           \
    static gj_status prefix##_name_any(void *h, size_t k, const char **name)                 \
    { return prefix##_param_name((type *)h, k, name); }                                      \
    static gj_status prefix##_get_any(void *h, const char *name, double *v)                  \
    { return prefix##_get((type *)h, name, v); }                                             \
    static gj_status prefix##_set_any(void *h, const char *name, double v)                   \
    { return prefix##_set((type *)h, name, v); }
KIND_ADAPT(gj_grains, gj_grains)
KIND_ADAPT(gj_jet, gj_jet)
KIND_ADAPT(gj_target, gj_target)
KIND_ADAPT(gj_boundary, gj_boundary)
KIND_ADAPT(gj_stepper, gj_stepper)
KIND_ADAPT(gj_cone, gj_cone)
KIND_ADAPT(gj_field, gj_field)
KIND_ADAPT(gj_corr, gj_corr)
KIND_ADAPT(gj_bhist, gj_bhist)
#define KIND(label, prefix, member, tag)                                                    \
    {label, offsetof(gj_impact_owned, member), tag, prefix##_count_any, prefix##_name_any,   \
     prefix##_get_any, prefix##_set_any}

const gj_impact_kind gj_impact_kinds[GJ_IMPACT_NKINDS] = {
    KIND("grains", gj_grains, grains, GJ_CKPT_GRAINS),
    KIND("jet", gj_jet, jet, GJ_CKPT_JET),
    KIND("target", gj_target, target, GJ_CKPT_TARGET),
    KIND("boundary", gj_boundary, boundary, GJ_CKPT_BOUNDARY),
    KIND("stepper", gj_stepper, stepper, GJ_CKPT_STEPPER),
    KIND("probe cone", gj_cone, probe, GJ_CKPT_CONE),
    KIND("cone", gj_cone, cone, GJ_CKPT_CONE),
    KIND("field", gj_field, field, GJ_CKPT_FIELD),
    KIND("corr", gj_corr, corr, GJ_CKPT_CORR),
    KIND("bhist", gj_bhist, bhist, GJ_CKPT_BHIST),
};

static void *handle_of(const gj_impact_owned *h, const gj_impact_kind *k)
{
    return *gj_impact_slot(h, k);
}

/* One setting: the handle's message on failure becomes the experiment's. */
static gj_status put(gj_impact *imp, const gj_impact_owned *h, int kind, const char *name,
                     double value)
{
    const gj_impact_kind *k = &gj_impact_kinds[kind];
    gj_status st = k->set(handle_of(h, k), name, value);
    if (st != GJ_OK)
        return gj_fail(&imp->base, st, "setting the %s's %s to %s failed (parameters dj %s, chi %s)",
                       k->name, name, GJ_NUM(value), GJ_NUM(imp->dj), GJ_NUM(imp->chi));
    return GJ_OK;
}

enum { H_GRAINS, H_JET, H_TARGET, H_BOUNDARY, H_STEPPER, H_PROBE, H_CONE, H_FIELD, H_CORR, H_BHIST };

gj_status gj_impact_configure(gj_impact *imp, const gj_impact_owned *h)
{
    const gj_impact_scene *s = &imp->sc;
    struct {
        int kind;
        const char *name;
        double value;
    } const set[] = {
        /* the jet, its axis at x = 0 */
        {H_JET, "width", s->dj}, {H_JET, "u0", imp->u0}, {H_JET, "phi", imp->phi},
        {H_JET, "p", imp->p}, {H_JET, "seed", imp->seed}, {H_JET, "centre_x", 0.0},
        {H_JET, "y_inject", s->y_inject}, {H_JET, "nozzle", imp->nozzle},
        /* the target, centred on the jet axis at the origin */
        {H_TARGET, "shape", imp->target}, {H_TARGET, "width", s->dt_width},
        {H_TARGET, "height", 2 * s->hy}, {H_TARGET, "radius", s->hx},
        /* the rule and the outflow deletion at the domain's edges */
        {H_BOUNDARY, "rule", imp->rule}, {H_BOUNDARY, "eps_t", imp->eps_t},
        {H_BOUNDARY, "mu_t", imp->mu_t}, {H_BOUNDARY, "xmin", s->xmin},
        {H_BOUNDARY, "xmax", s->xmax}, {H_BOUNDARY, "ymin", s->ymin},
        {H_BOUNDARY, "ymax", s->ymax},
        {H_STEPPER, "dt", s->dt}, {H_STEPPER, "sweeps", imp->sweeps},
        {H_STEPPER, "tolerance", imp->tolerance}, {H_STEPPER, "passes", imp->passes},
        {H_STEPPER, "eps", imp->eps}, {H_STEPPER, "mu", imp->mu},
        {H_STEPPER, "beta0", imp->beta0},
        /* the cone estimators: the steady-state rule's and the measurement's */
        {H_PROBE, "chi", imp->chi}, {H_PROBE, "centre_x", 0.0}, {H_PROBE, "cut_y", s->cut_y},
        {H_PROBE, "cut_dx", s->cut_dx}, {H_PROBE, "mode", s->lateral ? GJ_CONE_LATERAL : GJ_CONE_DOWNSTREAM},
        {H_CONE, "chi", imp->chi}, {H_CONE, "centre_x", 0.0}, {H_CONE, "cut_y", s->cut_y},
        {H_CONE, "cut_dx", s->cut_dx}, {H_CONE, "mode", s->lateral ? GJ_CONE_LATERAL : GJ_CONE_DOWNSTREAM},
        /* the field grid around the target */
        {H_FIELD, "x_min", s->fx0}, {H_FIELD, "x_max", s->fx1}, {H_FIELD, "y_min", s->fy0},
        {H_FIELD, "y_max", s->fy1}, {H_FIELD, "nx", s->fnx}, {H_FIELD, "ny", s->fny},
        {H_FIELD, "centre_x", 0.0}, {H_FIELD, "target_half_width", s->hx},
        {H_FIELD, "target_top_y", s->top}, {H_FIELD, "u0", imp->u0},
        /* C(r) upstream: bins of 0.1 radii */
        {H_CORR, "r_max", s->r_max}, {H_CORR, "bins", s->corr_bins}, {H_CORR, "x_min", s->cx0},
        {H_CORR, "x_max", s->cx1}, {H_CORR, "y_min", s->cy0}, {H_CORR, "y_max", s->cy1},
    };
    for (size_t k = 0; k < sizeof set / sizeof set[0]; k++) {
        gj_status st = put(imp, h, set[k].kind, set[k].name, set[k].value);
        if (st != GJ_OK) return st;
    }
    return GJ_OK;
}

/* Calls f(imp, what, kind, k, name, value) for every parameter of every
 * handle of h, in kind order; stops at the first nonzero status. */
typedef gj_status (*param_fn)(gj_impact *imp, const char *what, const gj_impact_kind *k, size_t at,
                              const char *name, double v);

static gj_status each_param(gj_impact *imp, const gj_impact_owned *h, param_fn f,
                            const char *what)
{
    size_t at = 0;
    for (int kind = 0; kind < GJ_IMPACT_NKINDS; kind++) {
        const gj_impact_kind *k = &gj_impact_kinds[kind];
        void *p = handle_of(h, k);
        size_t n = 0;
        k->count(p, &n);
        for (size_t q = 0; q < n; q++, at++) {
            const char *name = "";
            double v = NAN;
            k->pname(p, q, &name);
            k->get(p, name, &v);
            gj_status st = f(imp, what, k, at, name, v);
            if (st != GJ_OK) return st;
        }
    }
    return GJ_OK;
}

static gj_status count_param(gj_impact *imp, const char *what, const gj_impact_kind *k, size_t at,
                             const char *name, double v)
{
    (void)what, (void)k, (void)name, (void)v;
    imp->nref = at + 1;
    return GJ_OK;
}

static gj_status store_param(gj_impact *imp, const char *what, const gj_impact_kind *k, size_t at,
                             const char *name, double v)
{
    (void)what, (void)k, (void)name;
    imp->ref[at] = v;
    return GJ_OK;
}

/* The first difference, in a message that starts with `what`. */
static gj_status compare_param(gj_impact *imp, const char *what, const gj_impact_kind *k, size_t at,
                               const char *name, double v)
{
    if (at < imp->nref && (v == imp->ref[at] || (isnan(v) && isnan(imp->ref[at]))))
        return GJ_OK;
    return gj_fail(&imp->base, GJ_ERR_STATE,
                   "%s: the %s's %s is %s, but the experiment gives it %s", what,
                   k->name, name, GJ_NUM(v), at < imp->nref ? GJ_NUM(imp->ref[at]) : "nothing");
}

gj_status gj_impact_make_ref(gj_impact *imp)
{
    gj_impact_owned fresh;
    gj_status st = create_owned(&fresh);
    if (st != GJ_OK) st = gj_fail(&imp->base, st, "out of memory creating the handles");
    if (st == GJ_OK) st = gj_impact_configure(imp, &fresh);
    if (st == GJ_OK) {
        imp->nref = 0;
        each_param(imp, &fresh, count_param, NULL);
        free(imp->ref);
        imp->ref = malloc((imp->nref ? imp->nref : 1) * sizeof *imp->ref);
        if (imp->ref == NULL) st = gj_fail(&imp->base, GJ_ERR_NOMEM, "out of memory");
    }
    if (st == GJ_OK) each_param(imp, &fresh, store_param, NULL);
    gj_impact_owned_free(&fresh);
    return st;
}

gj_status gj_impact_compare(gj_impact *imp, const gj_impact_owned *h, const char *what)
{
    size_t n = imp->nref;
    imp->nref = 0;
    each_param(imp, h, count_param, NULL);
    size_t have = imp->nref;
    imp->nref = n;
    if (have != n)
        return gj_fail(&imp->base, GJ_ERR_STATE, "%s: the handles have %zu parameters, not %zu",
                       what, have, n);
    return each_param(imp, h, compare_param, what);
}

/* ---- The run ----------------------------------------------------------------- */

gj_status gj_impact_run_init(gj_impact *imp)
{
    gj_impact_run_state *rs = &imp->rs;
    gj_impact_run_free(rs);
    const size_t nwin = (size_t)imp->windows;
    rs->win = calloc(4 * nwin, sizeof *rs->win);
    if (rs->win == NULL) return gj_fail(&imp->base, GJ_ERR_NOMEM, "out of memory");
    rs->book_ok = 1;
    rs->t_steady = NAN;
    rs->next_quarter = imp->sc.t_window / 4;
    rs->q_valid = 1;
    return GJ_OK;
}

/* The message of a failed experiment, for every later call that would run it. */
static gj_status failed_state(gj_impact *imp)
{
    return gj_fail(&imp->base, GJ_ERR_STATE,
                   "the experiment failed at step %s and cannot go on (a checkpoint from before "
                   "can): %s",
                   GJ_NUM(imp->rs.steps), imp->failure);
}

/* A failure inside the run: the experiment stops for good. */
static gj_status fail_run(gj_impact *imp, gj_status st)
{
    imp->failed = 1;
    snprintf(imp->failure, sizeof imp->failure, "%s", imp->base.errmsg);
    return st;
}

/* A library call of the run; its handle's message becomes the experiment's. */
#define RUN(call, handle_msg)                                                                 \
    do {                                                                                      \
        gj_status st_ = (call);                                                               \
        if (st_ != GJ_OK)                                                                     \
            return fail_run(imp, gj_fail(&imp->base, st_, "%s: %s", #call, (handle_msg)));    \
    } while (0)

static void mean_sd(const double *v, size_t n, double *mean, double *sd)
{
    double s = 0, q = 0;
    for (size_t i = 0; i < n; i++) s += v[i];
    *mean = n ? s / (double)n : NAN;
    for (size_t i = 0; i < n; i++) q += (v[i] - *mean) * (v[i] - *mean);
    *sd = n > 1 ? sqrt(q / (double)(n - 1)) : NAN;
}

/* The b of the grain-grain collisions the last step resolved, into the
 * histogram. */
static gj_status record_b(gj_impact *imp)
{
    gj_stepper *stp = imp->h.stepper;
    size_t nc;
    gj_stepper_collision_count(stp, &nc);
    if (nc > imp->ccap) {
        size_t cap = imp->ccap;
        const gj_grow_array arrays[] = {{(void **)&imp->cid_b, sizeof *imp->cid_b},
                                        {(void **)&imp->cb, sizeof *imp->cb},
                                        {(void **)&imp->bvals, sizeof *imp->bvals}};
        if (gj_grow_together(arrays, 3, &cap, nc) != 0)
            return gj_fail(&imp->base, GJ_ERR_NOMEM, "out of memory for %zu collisions", nc);
        imp->ccap = cap;
    }
    if (nc) {
        gj_status st = gj_stepper_collisions(stp, nc, NULL, imp->cid_b, imp->cb, NULL, NULL);
        if (st != GJ_OK) return gj_fail(&imp->base, st, "%s", gj_stepper_errmsg(stp));
    }
    size_t nb = 0;
    for (size_t k = 0; k < nc; k++) {
        if (imp->cid_b[k] == UINT64_MAX || !isfinite(imp->cb[k])) continue; /* target contacts */
        imp->bvals[nb++] = fmin(fabs(imp->cb[k]), 1.0);
    }
    if (nb) {
        gj_status st = gj_bhist_accumulate(imp->h.bhist, nb, imp->bvals);
        if (st != GJ_OK) return gj_fail(&imp->base, st, "%s", gj_bhist_errmsg(imp->h.bhist));
    }
    return GJ_OK;
}

/* A measured frame: the bookkeeping, then the probe cone while settling,
 * or the cone, field, C(r) and the b of the step's collisions while
 * measuring. */
static gj_status measure_frame(gj_impact *imp)
{
    gj_impact_run_state *rs = &imp->rs;
    gj_impact_owned *h = &imp->h;
    size_t n;
    gj_grains_count(h->grains, &n);
    if (n > rs->max_grains) rs->max_grains = n;
    /* bookkeeping: the jet is the only source, the exits the only sink */
    uint64_t inj;
    double del;
    gj_jet_injected_count(h->jet, &inj);
    gj_stepper_diagnostic(h->stepper, "deleted_total", &del);
    if (inj != (uint64_t)n + (uint64_t)del) rs->book_ok = 0;
    if (!rs->steady) {
        RUN(gj_cone_accumulate(h->probe, h->grains), gj_cone_errmsg(h->probe));
        rs->q_n += (double)n;
        rs->q_frames += 1;
        return GJ_OK;
    }
    RUN(gj_cone_accumulate(h->cone, h->grains), gj_cone_errmsg(h->cone));
    RUN(gj_field_accumulate(h->field, h->grains), gj_field_errmsg(h->field));
    RUN(gj_corr_accumulate(h->corr, h->grains), gj_corr_errmsg(h->corr));
    rs->frames_measured += 1;
    RUN(gj_stepper_set(h->stepper, "record_collisions", 0), gj_stepper_errmsg(h->stepper));
    gj_status st = record_b(imp);
    return st == GJ_OK ? GJ_OK : fail_run(imp, st);
}

/* The steady-state rule (impact.h) on the last two probe windows: steady
 * starts the measurement. */
static void test_steady(gj_impact *imp)
{
    gj_impact_run_state *rs = &imp->rs;
    if (rs->nprobes < 2) return;
    const gj_impact_probe *a = &rs->probes[rs->nprobes - 2], *b = &rs->probes[rs->nprobes - 1];
    if (!(a->valid && b->valid &&
          fabs(b->psi0 - a->psi0) <= 2 * sqrt(a->psi0_se * a->psi0_se + b->psi0_se * b->psi0_se) &&
          fabs(b->grains - a->grains) <= 0.02 * b->grains))
        return;
    rs->steady = 1;
    rs->t_steady = rs->t;
    rs->next_window = rs->t + imp->sc.t_window;
    rs->win[2 * (size_t)imp->windows] = rs->t; /* t_start of window 0 */
    gj_cone_reset(imp->h.cone);
}

/* The end of a quarter of a probe window: its Psi0; after the fourth, the
 * probe window's mean and standard error, the steady-state rule, and the
 * end of a run that found no steady state by max_time. */
static gj_status close_quarter(gj_impact *imp)
{
    gj_impact_run_state *rs = &imp->rs;
    gj_cone *probe = imp->h.probe;
    gj_status cst = gj_cone_close_window(probe);
    if (cst == GJ_OK) {
        double ab;
        gj_cone_window(probe, 0, &rs->q_psi[rs->quarter], &ab);
    } else if (cst == GJ_ERR_NOMEM) {
        RUN(cst, gj_cone_errmsg(probe));
    } else {
        rs->q_valid = 0; /* no grain past the cut yet (or no angle of them) */
    }
    gj_cone_reset(probe);
    rs->quarter++;
    rs->next_quarter += imp->sc.t_window / 4;
    if (rs->quarter < 4) return GJ_OK;
    if (rs->nprobes == rs->probe_cap &&
        gj_grow((void **)&rs->probes, &rs->probe_cap, rs->nprobes + 1, sizeof *rs->probes) != 0)
        return fail_run(imp, gj_fail(&imp->base, GJ_ERR_NOMEM, "out of memory"));
    gj_impact_probe *pk = &rs->probes[rs->nprobes++];
    pk->t_end = rs->t;
    pk->valid = rs->q_valid;
    pk->grains = rs->q_frames > 0 ? rs->q_n / rs->q_frames : 0;
    pk->psi0 = pk->psi0_se = NAN;
    if (rs->q_valid) {
        double sd;
        mean_sd(rs->q_psi, 4, &pk->psi0, &sd);
        pk->psi0_se = sd / 2;
    }
    rs->quarter = 0;
    rs->q_valid = 1;
    rs->q_n = rs->q_frames = 0;
    test_steady(imp);
    if (!rs->steady && rs->t >= imp->sc.t_cap) rs->finished = 1;
    return GJ_OK;
}

/* The end of a measurement window: its Psi0 and A - B; the run is
 * finished after the last. */
static gj_status close_window(gj_impact *imp)
{
    gj_impact_run_state *rs = &imp->rs;
    const size_t nwin = (size_t)imp->windows, k = rs->win_done;
    RUN(gj_cone_close_window(imp->h.cone), gj_cone_errmsg(imp->h.cone));
    gj_cone_window(imp->h.cone, k, &rs->win[k], &rs->win[nwin + k]);
    rs->win[3 * nwin + k] = rs->t;
    rs->win_done++;
    if (rs->win_done == nwin) {
        rs->finished = 1;
        return GJ_OK;
    }
    rs->win[2 * nwin + rs->win_done] = rs->t;
    rs->next_window += imp->sc.t_window;
    return GJ_OK;
}

/* One step of the experiment: the stepper's, the jet's feed, the frame
 * measured if due, the probe and measurement windows. */
static gj_status step(gj_impact *imp)
{
    gj_impact_run_state *rs = &imp->rs;
    const gj_impact_scene *sc = &imp->sc;
    gj_stepper *stp = imp->h.stepper;
    gj_grains *g = imp->h.grains;

    const int frame_step = ((uint64_t)rs->steps + 1) % (uint64_t)sc->frame_every == 0;
    if (rs->steady && frame_step)
        RUN(gj_stepper_set(stp, "record_collisions", 1), gj_stepper_errmsg(stp));
    RUN(gj_stepper_advance(stp, g, 1), gj_stepper_errmsg(stp));
    double dt, v;
    gj_stepper_diagnostic(stp, "dt", &dt);
    RUN(gj_jet_feed(imp->h.jet, g, dt), gj_jet_errmsg(imp->h.jet));
    rs->t += dt;
    rs->steps += 1;
    gj_stepper_diagnostic(stp, "collisions", &v);
    rs->collisions += v;
    gj_stepper_diagnostic(stp, "max_overlap_end", &v);
    rs->max_end = fmax(rs->max_end, v);
    if (rs->steady) rs->max_end_measure = fmax(rs->max_end_measure, v);
    if ((uint64_t)rs->steps % 20 == 0)
        RUN(gj_grains_sort_spatial(g, 2 * sc->rmax_grain), gj_grains_errmsg(g));

    gj_status st = GJ_OK;
    if (frame_step) st = measure_frame(imp);
    if (st == GJ_OK && !rs->steady && rs->t >= rs->next_quarter - 1e-9 * sc->t_window / 4) {
        st = close_quarter(imp);
        if (st != GJ_OK || rs->finished) return st;
    }
    if (st == GJ_OK && rs->steady && rs->t >= rs->next_window - 1e-9 * sc->t_window)
        st = close_window(imp);
    return st;
}

/* Headroom for the grains: about twice the domain's share of the jet (a
 * loaded handle holds only its count). A failure costs time, never a
 * result. */
static void reserve(gj_impact *imp)
{
    const gj_impact_scene *s = &imp->sc;
    double area = imp->phi * s->dj * (s->ymax - s->ymin) / (GJ_PI * (1 + imp->p * imp->p / 12));
    gj_grains_reserve(imp->h.grains, (size_t)(2 * area) + 1024);
}

GJ_API gj_status gj_impact_start(gj_impact *imp)
{
    GJ_CHECK_HANDLE(imp);
    if (imp->failed) return failed_state(imp);
    if (imp->started) return GJ_OK;
    gj_impact_scene s;
    gj_impact_layout(imp, &s);
    gj_status st = gj_impact_check(imp, &s);
    if (st != GJ_OK) return st;
    imp->sc = s;
    st = gj_impact_make_ref(imp);
    if (st == GJ_OK) st = gj_impact_run_init(imp);
    if (st == GJ_OK) st = gj_impact_configure(imp, &imp->h);
    if (st != GJ_OK) return st;
    reserve(imp); /* nothing run: start can be tried again */
    imp->started = 1;
    /* Start with the jet's front just above the target: no long approach. */
    RUN(gj_jet_fill(imp->h.jet, imp->h.grains, s.top + 2 * s.rmax_grain),
        gj_jet_errmsg(imp->h.jet));
    return GJ_OK;
}

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* Before running: started, not failed, not finished, the handles as the
 * experiment set them. */
static gj_status ready(gj_impact *imp)
{
    gj_status st = gj_impact_start(imp);
    if (st != GJ_OK) return st;
    /* headroom for the grains (a loaded handle holds only its count); a
     * failure costs time, never a result */
    reserve(imp);
    if (imp->rs.finished)
        return gj_fail(&imp->base, GJ_ERR_STATE,
                       "the run is finished (%s at step %s): read its results, or create a new "
                       "experiment",
                       imp->rs.steady ? "measured" : "no steady state", GJ_NUM(imp->rs.steps));
    return gj_impact_compare(imp, &imp->h, "an owned handle was changed");
}

GJ_API gj_status gj_impact_advance(gj_impact *imp, uint64_t steps, int *done)
{
    GJ_OUT_ZERO(done);
    GJ_CHECK_HANDLE(imp);
    if (done != NULL) *done = imp->rs.finished;
    gj_status st = ready(imp);
    if (st != GJ_OK) return st;
    const double t0 = now();
    for (uint64_t k = 0; k < steps && st == GJ_OK && !imp->rs.finished; k++) st = step(imp);
    imp->wall += now() - t0;
    if (done != NULL) *done = imp->rs.finished;
    return st;
}

/* The estimate of the run's length in steps (progress): settling is taken
 * as two probe windows past the flow's transit through the domain. */
static uint64_t total_steps(const gj_impact *imp)
{
    const gj_impact_run_state *rs = &imp->rs;
    const gj_impact_scene *sc = &imp->sc;
    double settle = rs->steady ? rs->t_steady
                                  : fmax(rs->t + sc->t_window,
                                         (sc->ymax - sc->ymin) / imp->u0 * 1.5 + 2 * sc->t_window);
    double total = (settle + imp->windows * sc->t_window) / sc->dt;
    if (!(total < 1.8e19)) total = 1.8e19;
    uint64_t n = (uint64_t)ceil(total);
    return n > (uint64_t)rs->steps ? n : (uint64_t)rs->steps;
}

GJ_API gj_status gj_impact_run(gj_impact *imp, gj_progress_fn progress, void *user)
{
    GJ_CHECK_HANDLE(imp);
    gj_status st = ready(imp);
    if (st != GJ_OK) return st;
    double t0 = now();
    while (st == GJ_OK && !imp->rs.finished) {
        st = step(imp);
        if (st == GJ_OK && progress != NULL) {
            imp->wall += now() - t0;
            int stop = progress(user, (uint64_t)imp->rs.steps, total_steps(imp));
            t0 = now();
            if (stop) break;
            /* The callback must not change the experiment (impact.h); one
             * that loaded a checkpoint into it, say, is caught here. */
            if (imp->failed) return failed_state(imp);
            if (!imp->started)
                return gj_fail(&imp->base, GJ_ERR_STATE,
                               "the experiment was replaced by one not started from inside the "
                               "progress callback");
        }
    }
    imp->wall += now() - t0;
    return st;
}

/* ---- The handles it owns ------------------------------------------------- */

#define OWNED_GETTER(what, type, member)                                                    \
    GJ_API gj_status gj_impact_##what(gj_impact *imp, type **out)                            \
    {                                                                                        \
        GJ_CHECK_HANDLE(imp);                                                                \
        GJ_CHECK_PTR(&imp->base, out);                                                       \
        *out = imp->h.member;                                                                \
        return GJ_OK;                                                                        \
    }
OWNED_GETTER(grains, gj_grains, grains)
OWNED_GETTER(jet, gj_jet, jet)
OWNED_GETTER(target, gj_target, target)
OWNED_GETTER(boundary, gj_boundary, boundary)
OWNED_GETTER(stepper, gj_stepper, stepper)
OWNED_GETTER(cone, gj_cone, cone)
OWNED_GETTER(field, gj_field, field)
OWNED_GETTER(corr, gj_corr, corr)
OWNED_GETTER(bhist, gj_bhist, bhist)
