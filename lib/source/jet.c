/* The jet source: continuous inflow of a dense random jet, built from
 * blocks of random insertion relaxed by conjugate gradients (pack.h), each
 * re-packing the top of the one before. Definitions: include/granjet/jet.h, doc/jet-source.md.
 * GSL only through rng.h (uniform draws: no error path). */
#include "granjet/jet.h"

#include <math.h>
#include <stdio.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "engine/cells.h"
#include "base/grow.h"
#include "engine/grains_internal.h"
#include "base/mathconst.h"
#include "base/object.h"
#include "source/ckpt_sections.h"
#include "source/pack.h"
#include "base/rng.h"

/* A made grain in the jet's own frame: s is the distance behind the jet's
 * front along the flow, x is across, from the left edge (in [0, width)). */
typedef struct {
    double s, x, r;
    uint64_t seq; /* order of making: breaks ties in s deterministically */
} jet_grain;

/* The packing (pack.h): fresh grains at full size, relaxed by gradient
 * steps (at most JET_PACK_MAX_STEPS an attempt; a jammed attempt stops in
 * some hundreds). A block that does not relax is drawn again from the same
 * stream (attempt 0 is the first): new centres for the fresh grains
 * (attempts 1 to JET_PACK_ATTEMPTS - 1), then for the movable top as well
 * (it is not final; a jam that the top and the fixed layer make between
 * them outlasts any draw of the fresh grains), and from attempt
 * 2 JET_PACK_ATTEMPTS (8) on
 * the block is packed looser: each attempt leaves out twice as many of the
 * grains drawn last (1, 2, 4, ...), whose area the jet does without. */
#define JET_PACK_MAX_STEPS 3000
#define JET_PACK_ATTEMPTS 4
/* Draws allowed for one new centre to land clear of the discs there (a
 * handful is the norm; pack.h says what happens past it). */
#define JET_MAX_TRIES 100000
/* A fresh centre must clear the fixed discs, and the movable ones within a
 * diameter of the fixed layer, by all of its radius, the other movable ones
 * by JET_FIT_MOVABLE of it, and the fresh ones placed before by
 * JET_FIT_FRESH of both radii. 0.3 lets fresh grains land in the loose
 * layer that each packing leaves against the fixed layer's far face (the
 * next block's top re-packs it); a movable grain in the fixed layer's face
 * that a fresh grain overlaps from the start is pressed hard enough to be
 * squeezed between two fixed discs, and stays caged there whatever is drawn
 * next; 0.7 starts the relaxation from overlaps of at most 0.3 of the radii
 * between fresh grains, and still leaves room to draw them (measured:
 * doc/jet-source.md). */
#define JET_FIT_MOVABLE 0.3
#define JET_FIT_FRESH 0.7
/* Largest expected number of grains in one block (memory guard). */
#define JET_MAX_BLOCK_GRAINS 50000000.0
/* Rounding allowed on top of relax_tol by the entrance check: positions in
 * the domain were moved step by step, the injected ones in one product. */
#define JET_CHECK_SLACK 1e-9

/* A grain of the jet still in its nozzle: on free flight at x = x0,
 * y = c - u0 t (c = its y at entry + u0 times the clock then). */
typedef struct {
    uint64_t id;
    double x0, c;
} jet_nozzle_entry;

/* A grain the nozzle moved in this call, as it was (to undo the move if
 * the call fails). */
typedef struct {
    size_t index;
    double x, y, vx, vy, w;
} jet_nozzle_saved;

struct gj_jet {
    gj_object base;
    double width, u0, phi, p, seed, centre_x, y_inject, block_length, relax_tol, nozzle;

    /* state since creation or the last reset */
    double time;       /* the jet's clock */
    uint64_t injected; /* grains added to a grains handle */
    size_t blocks;     /* blocks made */
    uint64_t made;     /* grains made final (queued or injected) */
    double made_to;    /* nominal end E (in s) of the last block made */
    double area_made;  /* pi r^2 summed over the final and the top grains */
    double max_overlap;
    uint64_t rounds;
    uint64_t steps;      /* gradient steps of the packings */
    uint64_t redraws;    /* packing attempts drawn again (jammed, or a grain pushed too deep) */
    uint64_t retopped;   /* blocks whose movable top was drawn again */
    uint64_t dropped;    /* grains left out by looser packings */
    double area_dropped; /* their area, which the column does without */

    /* the grains injected whose free flight is still in the nozzle, in
     * order of entry */
    jet_nozzle_entry *nz;
    size_t nnz, nz_cap;
    jet_nozzle_saved *nz_saved;
    size_t nz_saved_cap;

    /* final, not yet injected: queue[head .. head + pending), sorted by (s, seq) */
    jet_grain *queue;
    size_t head, pending, queue_cap;
    /* the column's top, s >= E - h_m - h_f: a fixed layer (final grains,
     * s < E - h_m) under the movable top (not final yet) */
    jet_grain *slab;
    size_t nslab, slab_cap;

    gsl_rng *rng, *rng_saved; /* created at the first block; saved: restored on failure */

    /* scratch of a packing: x, y, r and kind of the top, then the new grains;
     * the clearance a fresh grain needs from each grain of the top */
    double *px, *py, *pr, *pfit;
    unsigned char *pkind;
    size_t pack_cap;
    jet_grain *made_scratch;
    size_t made_cap;
    /* scratch of an injection: the due grains, and the entrance check */
    double *ix, *iy, *ivx, *ivy, *ir;
    uint64_t *iid;
    size_t inject_cap;
    double *cx, *cy, *cr;
    size_t *cidx; /* index in the grains handle, or SIZE_MAX for a new grain */
    size_t check_cap;
    gj_cells cells;
    gj_cell_pairs pairs;
};

static const gj_param_desc jet_params[] = {
    {"width", "jet width D_j across x (mean radii): grain centres lie within centre_x +- width/2",
     GJ_PARAM_REAL, 16.0, INFINITY, 0, 1, 200.0, offsetof(gj_jet, width), NULL},
    {"u0", "jet speed U0: grains move at (0, -u0)", GJ_PARAM_REAL, 0.0, INFINITY, 1, 1, 1.0,
     offsetof(gj_jet, u0), NULL},
    {"phi", "packing fraction of the jet (grain area over jet area)", GJ_PARAM_REAL, 0.0, 0.9, 1,
     1, 0.82, offsetof(gj_jet, phi), NULL},
    {"p", "polydispersity: radii uniform on [1 - p/2, 1 + p/2]", GJ_PARAM_REAL, 0.0, 1.9, 0, 0,
     0.4, offsetof(gj_jet, p), NULL},
    {"seed", "seed of the jet's random stream (same seed, same jet)", GJ_PARAM_INT, 0.0,
     9007199254740991.0, 0, 0, 1.0, offsetof(gj_jet, seed), NULL},
    {"centre_x", "x of the jet axis", GJ_PARAM_REAL, -INFINITY, INFINITY, 1, 1, 0.0,
     offsetof(gj_jet, centre_x), NULL},
    {"y_inject", "y where grains enter: the jet's front at time 0 (upstream end of the domain)",
     GJ_PARAM_REAL, -INFINITY, INFINITY, 1, 1, 400.0, offsetof(gj_jet, y_inject), NULL},
    {"block_length", "length along the jet of each block packed at once (mean radii)",
     GJ_PARAM_REAL, 24.0, INFINITY, 0, 1, 40.0, offsetof(gj_jet, block_length), NULL},
    {"relax_tol", "largest overlap left by the packing, over the smaller radius", GJ_PARAM_REAL,
     1e-9, 0.01, 0, 0, 1e-3, offsetof(gj_jet, relax_tol), NULL},
    {"nozzle", "nozzle length below y_inject, in jet widths: grains whose free flight is in it "
               "fly at (0, -u0) exactly (0: none)",
     GJ_PARAM_REAL, 0.0, 100.0, 0, 0, 0.25, offsetof(gj_jet, nozzle), NULL},
};
static const gj_param_table jet_table = {jet_params, sizeof jet_params / sizeof jet_params[0]};

/* ---- Small helpers ------------------------------------------------------- */

/* One entry of a gj_grow_together() group. */
#define GROW(ptr) {(void **)&(ptr), sizeof *(ptr)}

static double rmax_of(const gj_jet *j) { return 1.0 + 0.5 * j->p; }

/* The column's top that the next block re-packs (h_m, movable) and the
 * layer under it held fixed (h_f): a fixed layer and a fresh packing meet
 * badly (the fresh grains pushed off it leave a thin, loose seam), so the
 * fresh grains meet only movable ones, and the fixed layer touches only
 * grains packed with it before. h_m covers the loose layer a packing leaves
 * against the fixed layer's far face (across the periodic end), which the
 * next block then re-packs; h_f is deep enough that no grain gets past it. */
static double top_depth(const gj_jet *j) { return 8.0 * rmax_of(j); }
static double fixed_depth(const gj_jet *j) { return 4.0 * rmax_of(j); }

/* Every final grain lies below E - h_m, and re-packing moves a movable one
 * by less than a radius into the fixed layer's pockets: grains up to this
 * s may enter the domain. */
static double horizon(const gj_jet *j)
{
    return j->blocks == 0 ? -INFINITY : j->made_to - top_depth(j) - 2.0 * rmax_of(j);
}

static int started(const gj_jet *j) { return j->blocks > 0 || j->time > 0.0; }

static int cmp_grain(const void *a, const void *b)
{
    const jet_grain *u = a, *v = b;
    if (u->s < v->s) return -1;
    if (u->s > v->s) return 1;
    return (u->seq > v->seq) - (u->seq < v->seq);
}

/* ---- Handle -------------------------------------------------------------- */

GJ_API gj_status gj_jet_create(gj_jet **out)
{
    if (out == NULL) return GJ_ERR_NULL;
    *out = NULL;
    gj_jet *h = malloc(sizeof *h);
    if (h == NULL) return GJ_ERR_NOMEM;
    memset(h, 0, sizeof *h);
    gj_object_init(&h->base, &jet_table);
    gj_cells_init(&h->cells);
    gj_cell_pairs_init(&h->pairs);
    *out = h;
    return GJ_OK;
}

/* Frees the state of a run (not the scratch). */
static void drop_state(gj_jet *j)
{
    gj_rng_free(j->rng);
    gj_rng_free(j->rng_saved);
    j->rng = j->rng_saved = NULL;
    j->time = 0.0;
    j->injected = 0;
    j->blocks = 0;
    j->made = 0;
    j->made_to = 0.0;
    j->area_made = 0.0;
    j->max_overlap = 0.0;
    j->rounds = 0;
    j->steps = j->redraws = j->retopped = j->dropped = 0;
    j->area_dropped = 0.0;
    j->head = j->pending = 0;
    j->nslab = 0;
    j->nnz = 0;
}

GJ_API void gj_jet_destroy(gj_jet *j)
{
    if (j == NULL) return;
    drop_state(j);
    free(j->queue);
    free(j->slab);
    free(j->px);
    free(j->py);
    free(j->pr);
    free(j->pfit);
    free(j->pkind);
    free(j->made_scratch);
    free(j->ix);
    free(j->iy);
    free(j->ivx);
    free(j->ivy);
    free(j->ir);
    free(j->iid);
    free(j->nz);
    free(j->nz_saved);
    free(j->cx);
    free(j->cy);
    free(j->cr);
    free(j->cidx);
    gj_cells_free(&j->cells);
    gj_cell_pairs_free(&j->pairs);
    free(j);
}

GJ_API gj_status gj_jet_reset(gj_jet *j)
{
    GJ_CHECK_HANDLE(j);
    drop_state(j);
    return GJ_OK;
}

/* ---- Parameters: generic, but frozen once the jet has started (the
 * blocks made and the grains injected belong to the old values). -------- */

static gj_status check_frozen(gj_jet *j, const char *name, double value)
{
    char state[160];
    snprintf(state, sizeof state, "the jet has started (%zu blocks made, time %s)", j->blocks,
             GJ_NUM(j->time));
    return gj_object_check_frozen(&j->base, name, value, started(j), state,
                                  "call gj_jet_reset() before setting it to");
}

GJ_DEFINE_FROZEN_SETTERS(gj_jet, gj_jet, check_frozen)
GJ_DEFINE_OBJECT_QUERIES(gj_jet, gj_jet)

/* ---- Making a block ------------------------------------------------------ */

static double jet_uniform(void *rng) { return gsl_rng_uniform(rng); }

/* The column's top into the packing scratch, in the box's coordinates
 * (local y = s - base, wrapped into [0, P)): the fixed layer (below
 * E - h_m) first, then the movable top; and the clearance fresh grains need
 * from each (JET_FIT_*). Returns the count of fixed grains. */
static size_t load_top(gj_jet *j, double base, double P, double hm, double hf)
{
    const double face = hf + 2.0 * rmax_of(j);
    size_t n = 0, nfixed = 0;
    for (int movable = 0; movable < 2; movable++)
        for (size_t k = 0; k < j->nslab; k++) {
            if ((j->slab[k].s >= j->made_to - hm) != movable) continue;
            double y = j->slab[k].s - base;
            y -= P * floor(y / P);
            if (y >= P) y = 0.0;
            j->px[n] = j->slab[k].x;
            j->py[n] = y;
            j->pr[n] = j->slab[k].r;
            j->pkind[n] = movable ? GJ_PACK_MOVES : GJ_PACK_FIXED;
            j->pfit[n++] = !movable || y < face ? 1.0 : JET_FIT_MOVABLE;
            nfixed += !movable;
        }
    return nfixed;
}

/* The jet-frame s of packed grain q: grains that settled into the fixed
 * layer's far face (across the periodic end: y < h_f / 2) belong to the
 * top. */
static double packed_s(const gj_jet *j, size_t q, double base, double P, double hf)
{
    return j->blocks == 0 ? j->py[q] : base + j->py[q] + (j->py[q] < 0.5 * hf ? P : 0.0);
}

/* 1 if no packed grain but the nfixed fixed ones (first) lies below the
 * grains already free to enter (only a grain pushed through the fixed
 * layer could). */
static int packed_above(const gj_jet *j, size_t n, size_t nfixed, double base, double P,
                        double hf)
{
    const double h_min = horizon(j);
    for (size_t q = nfixed; q < n; q++)
        if (packed_s(j, q, base, P, hf) < h_min) return 0;
    return 1;
}

/* A block's geometry (make_block()): the pack box, the grain area to add
 * and the room for its grains. */
typedef struct {
    double D, Lb, hm, hf; /* width, block length, depths of the movable top and the fixed layer */
    double a, b;          /* radii uniform on [a, b] */
    double P, y0;         /* the box's period along the jet; where the fresh grains start */
    double base;          /* s at local y = 0 (block k > 0) */
    double end;           /* the block's nominal end E + L_b */
    double target;        /* grain area to add */
    size_t cap_new, cap_all; /* room for the fresh grains; for them and the top */
} jet_block;

/* How a block's packing went: its grains (the top's nold first, then the
 * fresh ones kept) and the attempts it took. */
typedef struct {
    size_t nold, nfresh, n; /* the top's grains, the fresh ones drawn, all kept */
    double area;            /* of the fresh grains kept */
    size_t attempt, dropped;
    uint64_t rounds, steps;
    gj_pack_stats ps;       /* of the attempt that relaxed */
} jet_packing;

static void block_geometry(const gj_jet *j, jet_block *k)
{
    k->D = j->width;
    k->Lb = j->block_length;
    k->hm = top_depth(j);
    k->hf = fixed_depth(j);
    k->a = 1.0 - 0.5 * j->p;
    k->b = 1.0 + 0.5 * j->p;
    const int first = j->blocks == 0;
    k->P = first ? k->Lb : k->hf + k->hm + k->Lb;
    k->y0 = first ? 0.0 : k->hf;
    k->base = j->made_to - k->hm - k->hf;
    k->end = j->made_to + k->Lb;
    /* Grain area to add: the column up to E + L_b holds phi D (E + L_b) in
     * all, less what looser packings left out, to within half a grain,
     * whatever the earlier blocks drew. */
    k->target = j->phi * k->D * k->end - j->area_made - j->area_dropped;
    k->cap_new = k->cap_all = 0; /* block_room()'s, once the target is known to be in range */
}

/* Room for every grain of the block, and the random stream at the first
 * block, before the first draw: a failure after the stream has moved would
 * change the jet a retry makes. */
static gj_status block_room(gj_jet *j, jet_block *k)
{
    const double mean_area = GJ_PI * (1.0 + j->p * j->p / 12.0);
    if (k->target / (GJ_PI * k->a * k->a) > JET_MAX_BLOCK_GRAINS)
        return gj_fail(&j->base, GJ_ERR_SIZE,
                       "a block of width %s by block_length %s at phi %s would hold about %s "
                       "grains: more than %s; lower width or block_length",
                       GJ_NUM(k->D), GJ_NUM(k->Lb), GJ_NUM(j->phi),
                       GJ_NUM(floor(k->target / mean_area)), GJ_NUM(JET_MAX_BLOCK_GRAINS));
    k->cap_new = (size_t)(fmax(k->target, 0.0) / (GJ_PI * k->a * k->a)) + 2;
    k->cap_all = k->cap_new + j->nslab;
    const size_t cap_all = k->cap_all;
    if (j->rng == NULL) {
        gsl_rng *r = gj_rng_new((uint64_t)j->seed), *saved = gj_rng_new((uint64_t)j->seed);
        if (r == NULL || saved == NULL) {
            gj_rng_free(r);
            gj_rng_free(saved);
            return gj_fail(&j->base, GJ_ERR_NOMEM, "out of memory creating the random stream");
        }
        j->rng = r;
        j->rng_saved = saved;
    }
    const gj_grow_array pack[] = {GROW(j->px), GROW(j->py), GROW(j->pr), GROW(j->pfit),
                                  GROW(j->pkind)};
    if (gj_grow_together(pack, sizeof pack / sizeof pack[0], &j->pack_cap, cap_all) != 0 ||
        gj_grow((void **)&j->made_scratch, &j->made_cap, cap_all, sizeof *j->made_scratch) != 0 ||
        j->head + j->pending > SIZE_MAX - cap_all ||
        gj_grow((void **)&j->queue, &j->queue_cap, j->head + j->pending + cap_all,
                sizeof *j->queue) != 0 ||
        gj_grow((void **)&j->slab, &j->slab_cap, cap_all, sizeof *j->slab) != 0)
        return gj_fail(&j->base, GJ_ERR_NOMEM, "out of memory for a block of up to %zu grains",
                       k->cap_new);
    return GJ_OK;
}

/* Radii drawn (after the top's slots) until the area is closest to the
 * target: pk->n and pk->area. */
static void draw_radii(gj_jet *j, const jet_block *k, jet_packing *pk)
{
    const double a = k->a, b = k->b, target = k->target;
    size_t n = pk->nold;
    double area = 0.0;
    while (n < k->cap_all && target > 0.0) {
        double r = a + (b - a) * gsl_rng_uniform(j->rng);
        double next = area + GJ_PI * r * r;
        if (next > target) {
            if (next - target < target - area) {
                j->pr[n++] = r;
                area = next;
            }
            break;
        }
        j->pr[n++] = r;
        area = next;
    }
    pk->n = n;
    pk->area = area;
}

/* Undoes the block's draws: the stream as make_block() saved it. */
static void rewind_stream(gj_jet *j)
{
    memcpy(j->rng->state, j->rng_saved->state, j->rng->type->size);
}

/* Fresh centres uniform over the box where they clear the discs there
 * (pack.h, gj_pack_insert; JET_FIT_*), then the relaxation; an attempt
 * that does not relax is drawn again, and then packed looser. A failure
 * rewinds the stream (rewind_stream()). */
static gj_status pack_block(gj_jet *j, const jet_block *k, jet_packing *pk)
{
    const size_t nold = pk->nold, nfresh = pk->nfresh;
    size_t n = pk->n;
    double area = pk->area;
    size_t attempt = 0, dropped = 0;
    uint64_t rounds = 0, steps = 0;
    gj_pack_stats ps;
    for (;; attempt++) {
        if (attempt >= 2 * JET_PACK_ATTEMPTS) {
            const size_t q = attempt - 2 * JET_PACK_ATTEMPTS;
            const size_t want = q < 63 && ((size_t)1 << q) < nfresh ? (size_t)1 << q : nfresh;
            for (; dropped < want; dropped++, n--) area -= GJ_PI * j->pr[n - 1] * j->pr[n - 1];
        }
        const size_t nfixed = load_top(j, k->base, k->P, k->hm, k->hf);
        /* From attempt JET_PACK_ATTEMPTS on, the movable top is drawn
         * again with the fresh grains. */
        const size_t keep = attempt < JET_PACK_ATTEMPTS ? nold : nfixed;
        for (size_t q = keep; q < n; q++) j->pkind[q] = GJ_PACK_MOVES;
        gj_status st = gj_pack_insert(n, keep, j->px, j->py, j->pr, j->pfit, JET_FIT_FRESH, k->D,
                                      k->P, k->y0, JET_MAX_TRIES, jet_uniform, j->rng);
        if (st == GJ_ERR_NUMERIC) {
            rewind_stream(j);
            return gj_fail(&j->base, st, "no room found for a grain of block %zu after %d draws",
                           j->blocks, 2 * JET_MAX_TRIES);
        }
        if (st == GJ_OK)
            st = gj_pack_relax(n, j->px, j->py, j->pr, j->pkind, k->D, k->P, j->relax_tol,
                               JET_PACK_MAX_STEPS, &ps);
        if (st != GJ_OK && st != GJ_ERR_NUMERIC) {
            rewind_stream(j);
            return gj_fail(&j->base, st, "%s packing block %zu (%zu grains)",
                           st == GJ_ERR_NOMEM ? "out of memory" : gj_strerror(st), j->blocks,
                           n - nold);
        }
        rounds += ps.rounds;
        steps += ps.iterations;
        if (st == GJ_OK && packed_above(j, n, nfixed, k->base, k->P, k->hf)) break;
        if (n == nold && keep == nfixed) { /* the top alone, drawn anew: cannot happen */
            rewind_stream(j);
            return gj_fail(&j->base, GJ_ERR_NUMERIC,
                           "block %zu did not relax to relax_tol = %s even without fresh grains: "
                           "largest overlap %s",
                           j->blocks, GJ_NUM(j->relax_tol), GJ_NUM(ps.max_overlap));
        }
    }
    pk->n = n;
    pk->area = area;
    pk->attempt = attempt;
    pk->dropped = dropped;
    pk->rounds = rounds;
    pk->steps = steps;
    pk->ps = ps;
    return GJ_OK;
}

/* The n packed grains back in the jet frame (packed_s): those below
 * E + L_b - h_m are final, merged into the queue; those above
 * E + L_b - h_m - h_f are the next block's top. */
static void emit_block(gj_jet *j, const jet_block *k, size_t n)
{
    size_t nm = 0;
    for (size_t q = 0; q < n; q++) {
        if (j->pkind[q] == GJ_PACK_FIXED) continue;
        j->made_scratch[nm++] =
            (jet_grain){packed_s(j, q, k->base, k->P, k->hf), j->px[q], j->pr[q], q};
    }
    /* Sorted (ties by pack index), so that the final grains get their
     * sequence numbers, the queue's tie-break, in one deterministic order.
     * The top's seq is not used: its fixed part is never emitted again,
     * its movable part gets new numbers when it becomes final. */
    qsort(j->made_scratch, nm, sizeof *j->made_scratch, cmp_grain);
    if (j->head > 0) {
        memmove(j->queue, j->queue + j->head, j->pending * sizeof *j->queue);
        j->head = 0;
    }
    const double final_to = k->end - k->hm, top_from = k->end - k->hm - k->hf;
    size_t nfinal = 0, ns = 0;
    /* The old fixed layer is final already and lies below top_from
     * (L_b >= h_f); the new top is taken from the moved and new grains.
     * The final ones, in order, move to the front of the scratch. */
    for (size_t q = 0; q < nm; q++) {
        jet_grain gr = j->made_scratch[q];
        if (gr.s < final_to) {
            gr.seq = j->made + nfinal;
            j->made_scratch[nfinal++] = gr;
        }
        if (gr.s >= top_from) j->slab[ns++] = gr;
    }
    /* Both the queue and the final grains are sorted: merged from the end
     * (the order of a sort of all, since no two grains compare equal). */
    for (size_t q = j->pending, f = nfinal, out = j->pending + nfinal; f > 0;)
        j->queue[--out] = q > 0 && cmp_grain(&j->queue[q - 1], &j->made_scratch[f - 1]) > 0
                              ? j->queue[--q]
                              : j->made_scratch[--f];
    j->pending += nfinal;
    j->nslab = ns;
    j->made += nfinal;
}

/* Makes block number `blocks`, which extends the column from E = made_to to
 * E + L_b. The pack's box is periodic across the jet with period D (the
 * sides are then cut open: pairs across the cut only move apart) and along
 * it with period P. Block 0 fills P = L_b alone. Block k > 0 takes the
 * column's top: with base = E - h_m - h_f, the fixed layer at local
 * y = s - base in [0, h_f), the movable top above it, and fresh grains
 * inserted at random over [h_f, P), P = h_f + h_m + L_b, where they clear
 * the discs already there (JET_FIT_*), then relaxed at full size (pack.h);
 * a jammed attempt is drawn again, then packed looser (JET_PACK_*; the
 * stream goes on, so the retries are part of the jet). Afterwards the
 * grains below E + L_b - h_m are final (merged into the queue) and the
 * grains above E + L_b - h_m - h_f are the next block's top. */
static gj_status make_block(gj_jet *j)
{
    jet_block k;
    block_geometry(j, &k);
    gj_status st = block_room(j, &k);
    if (st != GJ_OK) return st;
    /* Keep the stream's state: restored if anything below fails. */
    memcpy(j->rng_saved->state, j->rng->state, j->rng->type->size);
    jet_packing pk = {.nold = j->nslab};
    draw_radii(j, &k, &pk);
    pk.nfresh = pk.n - pk.nold;
    st = pack_block(j, &k, &pk);
    if (st != GJ_OK) return st;
    emit_block(j, &k, pk.n);
    j->area_made += pk.area;
    j->made_to = k.end;
    j->blocks++;
    j->rounds += pk.rounds;
    j->steps += pk.steps;
    j->redraws += pk.attempt;
    j->retopped += pk.attempt >= JET_PACK_ATTEMPTS;
    j->dropped += pk.dropped;
    for (size_t q = pk.n; q < pk.nold + pk.nfresh; q++)
        j->area_dropped += GJ_PI * j->pr[q] * j->pr[q];
    j->max_overlap = fmax(j->max_overlap, pk.ps.max_overlap);
    return GJ_OK;
}

/* ---- Injection ----------------------------------------------------------- */

/* No grain about to enter may overlap a grain already in g by more than
 * relax_tol: the ones in the domain must still be where free flight put
 * them. Candidates are the grains of g that can reach the new ones. */
static gj_status check_entrance(gj_jet *j, gj_grains *g, size_t nnew)
{
    double ylo = INFINITY, yhi = -INFINITY, xlo = INFINITY, xhi = -INFINITY;
    for (size_t k = 0; k < nnew; k++) {
        ylo = fmin(ylo, j->iy[k]);
        yhi = fmax(yhi, j->iy[k]);
        xlo = fmin(xlo, j->ix[k]);
        xhi = fmax(xhi, j->ix[k]);
    }
    const double reach = rmax_of(j);
    size_t nold = 0;
    for (size_t i = 0; i < g->count; i++) {
        const double rr = g->r[i] + reach;
        if (g->y[i] > ylo - rr && g->y[i] < yhi + rr && g->x[i] > xlo - rr && g->x[i] < xhi + rr)
            nold++;
    }
    if (nold == 0) return GJ_OK;
    const gj_grow_array check[] = {GROW(j->cx), GROW(j->cy), GROW(j->cr), GROW(j->cidx)};
    if (gj_grow_together(check, sizeof check / sizeof check[0], &j->check_cap, nold + nnew) != 0)
        return gj_fail(&j->base, GJ_ERR_NOMEM, "out of memory checking %zu grains at the entrance",
                       nold + nnew);
    size_t n = 0;
    double rbig = reach;
    for (size_t i = 0; i < g->count; i++) {
        const double rr = g->r[i] + reach;
        if (g->y[i] > ylo - rr && g->y[i] < yhi + rr && g->x[i] > xlo - rr &&
            g->x[i] < xhi + rr) {
            j->cx[n] = g->x[i];
            j->cy[n] = g->y[i];
            j->cr[n] = g->r[i];
            j->cidx[n++] = i;
            rbig = fmax(rbig, g->r[i]);
        }
    }
    for (size_t k = 0; k < nnew; k++, n++) {
        j->cx[n] = j->ix[k];
        j->cy[n] = j->iy[k];
        j->cr[n] = j->ir[k];
        j->cidx[n] = SIZE_MAX;
    }
    gj_status st = gj_cells_build(&j->cells, n, j->cx, j->cy, 2.0 * rbig, 0.0, 0.0);
    if (st == GJ_OK) st = gj_cells_pairs(&j->cells, j->cx, j->cy, j->cr, 0.0, &j->pairs);
    if (st != GJ_OK)
        return gj_fail(&j->base, st, "out of memory checking %zu grains at the entrance", n);
    for (size_t k = 0; k < j->pairs.count; k++) {
        const gj_cell_pair *q = &j->pairs.pairs[k];
        const int new_i = j->cidx[q->i] == SIZE_MAX, new_j = j->cidx[q->j] == SIZE_MAX;
        if (new_i == new_j) continue;
        const size_t old = new_i ? q->j : q->i, neu = new_i ? q->i : q->j;
        const double d = sqrt(q->dx * q->dx + q->dy * q->dy);
        const double ov = (j->cr[q->i] + j->cr[q->j] - d) / fmin(j->cr[q->i], j->cr[q->j]);
        if (ov > j->relax_tol + JET_CHECK_SLACK)
            return gj_fail(&j->base, GJ_ERR_STATE,
                           "a grain entering at (%s, %s) would overlap grain id %llu at (%s, %s) "
                           "by %s of the smaller radius (relax_tol = %s): the grains near "
                           "y_inject = %s are no longer where free flight puts them",
                           GJ_NUM(j->cx[neu]), GJ_NUM(j->cy[neu]),
                           (unsigned long long)g->id[j->cidx[old]], GJ_NUM(j->cx[old]),
                           GJ_NUM(j->cy[old]), GJ_NUM(ov), GJ_NUM(j->relax_tol),
                           GJ_NUM(j->y_inject));
    }
    return GJ_OK;
}

/* ---- The nozzle ------------------------------------------------------------ */

/* A dense jet carries the deceleration at the target far upstream through
 * its near-contacts (about 1 % of U0 still at 2.5 D_j, doc/jet.md), and the
 * entrance check refuses grains onto a disturbed entrance. So the jet
 * leaves a nozzle, the `nozzle` D_j below y_inject: every grain whose free
 * flight is still in it is put back on it at each feed, at (0, -u0)
 * without spin, before the entrance check. */
static double nozzle_exit(const gj_jet *j) { return j->y_inject - j->nozzle * j->width; }

/* Puts the grains of the record whose free flight at time t is in the
 * nozzle back on it, keeping what it changes in nz_saved (*nsaved). */
static gj_status nozzle_apply(gj_jet *j, gj_grains *g, double t, size_t *nsaved)
{
    *nsaved = 0;
    if (j->nnz == 0) return GJ_OK;
    if (gj_grow((void **)&j->nz_saved, &j->nz_saved_cap, j->nnz, sizeof *j->nz_saved) != 0)
        return gj_fail(&j->base, GJ_ERR_NOMEM, "out of memory for the nozzle's %zu grains",
                       j->nnz);
    const double y_exit = nozzle_exit(j);
    size_t n = 0;
    for (size_t k = 0; k < j->nnz; k++) {
        const jet_nozzle_entry *e = &j->nz[k];
        const double yf = e->c - j->u0 * t;
        if (!(yf > y_exit)) continue;
        size_t slot = gj_grains_map_find(g, e->id);
        if (slot == GJ_GRAINS_EMPTY) continue; /* removed by the caller */
        size_t i = g->map[slot].index;
        if (g->flags[i] & GJ_GRAIN_FROZEN) continue;
        j->nz_saved[n++] = (jet_nozzle_saved){i, g->x[i], g->y[i], g->vx[i], g->vy[i], g->w[i]};
        g->x[i] = e->x0;
        g->y[i] = yf;
        g->vx[i] = 0.0;
        g->vy[i] = -j->u0;
        g->w[i] = 0.0;
    }
    *nsaved = n;
    return GJ_OK;
}

/* Undoes nozzle_apply(): the call failed. */
static void nozzle_undo(gj_jet *j, gj_grains *g, size_t nsaved)
{
    for (size_t k = 0; k < nsaved; k++) {
        const jet_nozzle_saved *v = &j->nz_saved[k];
        g->x[v->index] = v->x;
        g->y[v->index] = v->y;
        g->vx[v->index] = v->vx;
        g->vy[v->index] = v->vy;
        g->w[v->index] = v->w;
    }
}

/* Keeps the entries still in the nozzle at time t, then records the
 * `due` grains just injected (ids iid, at ix, iy) that are in it; room was
 * made before the grains were added, so nothing here can fail. */
static void nozzle_update(gj_jet *j, double t, size_t due)
{
    const double y_exit = nozzle_exit(j);
    size_t kept = 0;
    for (size_t k = 0; k < j->nnz; k++)
        if (j->nz[k].c - j->u0 * t > y_exit) j->nz[kept++] = j->nz[k];
    j->nnz = kept;
    for (size_t k = 0; k < due; k++) {
        const double c = j->iy[k] + j->u0 * t;
        if (c - j->u0 * t > y_exit) j->nz[j->nnz++] = (jet_nozzle_entry){j->iid[k], j->ix[k], c};
    }
}

GJ_API gj_status gj_jet_feed(gj_jet *j, gj_grains *g, double dt)
{
    GJ_CHECK_HANDLE(j);
    GJ_CHECK_PTR(&j->base, g);
    if (!(dt >= 0.0) || !isfinite(dt))
        return gj_fail(&j->base, GJ_ERR_INVALID, "dt must be finite and >= 0, got %s",
                       GJ_NUM(dt));
    const double t = j->time + dt, travel = j->u0 * t;
    if (!isfinite(travel))
        return gj_fail(&j->base, GJ_ERR_INVALID, "the jet's travel u0 * time = %s is not finite",
                       GJ_NUM(travel));
    /* One call packs at most JET_MAX_BLOCK_GRAINS grains of new column (at
     * the smallest grain size): a huge dt would otherwise make blocks for
     * ever. */
    const double amin = 1.0 - 0.5 * j->p, column = travel - fmax(j->made_to, 0.0);
    if (column > 0.0 && j->phi * j->width * column / (GJ_PI * amin * amin) > JET_MAX_BLOCK_GRAINS)
        return gj_fail(&j->base, GJ_ERR_SIZE,
                       "dt = %s would bring in %s of new jet, about %s grains in one call (at "
                       "most %s): feed in smaller steps",
                       GJ_NUM(dt), GJ_NUM(column),
                       GJ_NUM(floor(j->phi * j->width * column / (GJ_PI * (1.0 + j->p * j->p / 12.0)))),
                       GJ_NUM(JET_MAX_BLOCK_GRAINS));
    /* Every grain with s < travel must be final. */
    while (travel > 0.0 && horizon(j) < travel) {
        gj_status st = make_block(j);
        if (st != GJ_OK) return st;
    }
    size_t due = 0;
    while (due < j->pending && j->queue[j->head + due].s < travel) due++;
    /* Room for everything that follows the additions, which cannot be undone. */
    const gj_grow_array inject[] = {GROW(j->ix),  GROW(j->iy), GROW(j->ivx),
                                    GROW(j->ivy), GROW(j->ir), GROW(j->iid)};
    if (gj_grow_together(inject, sizeof inject / sizeof inject[0], &j->inject_cap, due) != 0)
        return gj_fail(&j->base, GJ_ERR_NOMEM, "out of memory injecting %zu grains", due);
    if (j->nnz > SIZE_MAX - due ||
        gj_grow((void **)&j->nz, &j->nz_cap, j->nnz + due, sizeof *j->nz) != 0)
        return gj_fail(&j->base, GJ_ERR_NOMEM, "out of memory for the nozzle's record");
    size_t nsaved;
    gj_status st = nozzle_apply(j, g, t, &nsaved);
    if (st != GJ_OK) return st;
    if (due > 0) {
        const double left = j->centre_x - 0.5 * j->width;
        for (size_t k = 0; k < due; k++) {
            const jet_grain *q = &j->queue[j->head + k];
            j->ix[k] = left + q->x;
            /* Where free flight at u0 since time 0 puts a grain that was
             * s behind the front: the grains in the domain agree. */
            j->iy[k] = j->y_inject - (travel - q->s);
            j->ivx[k] = 0.0;
            j->ivy[k] = -j->u0;
            j->ir[k] = q->r;
        }
        st = check_entrance(j, g, due);
        if (st == GJ_OK) {
            st = gj_grains_add(g, due, j->ix, j->iy, j->ivx, j->ivy, NULL, j->ir, j->iid);
            if (st != GJ_OK)
                st = gj_fail(&j->base, st, "adding %zu grains failed: %s", due, gj_grains_errmsg(g));
        }
        if (st != GJ_OK) {
            nozzle_undo(j, g, nsaved);
            return st;
        }
        j->head += due;
        j->pending -= due;
        j->injected += due;
    }
    nozzle_update(j, t, due);
    j->time = t;
    return GJ_OK;
}

GJ_API gj_status gj_jet_fill(gj_jet *j, gj_grains *g, double y_front)
{
    GJ_CHECK_HANDLE(j);
    GJ_CHECK_PTR(&j->base, g);
    const double front = j->y_inject - j->u0 * j->time;
    if (!isfinite(y_front) || y_front > front)
        return gj_fail(&j->base, GJ_ERR_INVALID,
                       "y_front must be finite and <= the jet's front at %s (y_inject = %s, "
                       "time %s), got %s",
                       GJ_NUM(front), GJ_NUM(j->y_inject), GJ_NUM(j->time), GJ_NUM(y_front));
    return gj_jet_feed(j, g, (front - y_front) / j->u0);
}

GJ_API gj_status gj_jet_injected_count(const gj_jet *j, uint64_t *count)
{
    GJ_OUT_ZERO(count);
    GJ_CHECK_HANDLE(j);
    GJ_CHECK_PTR(&j->base, count);
    *count = j->injected;
    return GJ_OK;
}

GJ_API gj_status gj_jet_diagnostic(const gj_jet *j, const char *name, double *value)
{
    GJ_OUT_NAN(value);
    GJ_CHECK_HANDLE(j);
    GJ_CHECK_PTR(&j->base, name);
    GJ_CHECK_PTR(&j->base, value);
    double v;
    if (strcmp(name, "time") == 0) v = j->time;
    else if (strcmp(name, "front_y") == 0) v = j->y_inject - j->u0 * j->time;
    else if (strcmp(name, "injected") == 0) v = (double)j->injected;
    else if (strcmp(name, "pending") == 0) v = (double)j->pending;
    else if (strcmp(name, "made") == 0) v = (double)j->made;
    else if (strcmp(name, "blocks") == 0) v = (double)j->blocks;
    else if (strcmp(name, "made_to") == 0) v = fmax(horizon(j), 0.0);
    else if (strcmp(name, "max_overlap") == 0) v = j->max_overlap;
    else if (strcmp(name, "rounds") == 0) v = (double)j->rounds;
    else if (strcmp(name, "steps") == 0) v = (double)j->steps;
    else if (strcmp(name, "redraws") == 0) v = (double)j->redraws;
    else if (strcmp(name, "retopped") == 0) v = (double)j->retopped;
    else if (strcmp(name, "dropped") == 0) v = (double)j->dropped;
    else if (strcmp(name, "area_dropped") == 0) v = j->area_dropped;
    else if (strcmp(name, "in_nozzle") == 0) v = (double)j->nnz;
    else
        return gj_fail(&j->base, GJ_ERR_UNKNOWN_PARAM,
                       "no jet diagnostic named '%s' (time, front_y, injected, pending, made, "
                       "blocks, made_to, max_overlap, rounds, steps, redraws, retopped, "
                       "dropped, area_dropped, in_nozzle)",
                       name);
    *value = v;
    return GJ_OK;
}

/* ---- Checkpoint (base/ckpt_format.h) ------------------------------------------------- */

/* The state of GSL's MT19937 (gsl/rng/mt.c keeps it private): 624 words of
 * 32 bits stored in unsigned longs, and the position in them. Written as
 * 624 u32 and a u32 position, so the file does not depend on the width of
 * long; the layout is checked against the type's size before use. */
#define JET_MT_N 624
typedef struct {
    unsigned long mt[JET_MT_N];
    int mti;
} jet_mt_state;

static int mt_layout_ok(const gsl_rng *r)
{
    return r->type == gsl_rng_mt19937 && r->type->size == sizeof(jet_mt_state);
}

#define JET_GRAIN_CKPT_BYTES 32 /* s, x, r, seq */

static void save_grains(gj_ckw *w, const jet_grain *a, size_t n)
{
    gj_ckw_u64(w, n);
    for (size_t k = 0; k < n; k++) {
        gj_ckw_f64(w, a[k].s);
        gj_ckw_f64(w, a[k].x);
        gj_ckw_f64(w, a[k].r);
        gj_ckw_u64(w, a[k].seq);
    }
}

void gj_jet_ckpt_save(const gj_jet *j, gj_ckw *w)
{
    gj_ckw_params(w, &j->base);
    gj_ckw_f64(w, j->time);
    gj_ckw_u64(w, j->injected);
    gj_ckw_u64(w, j->blocks);
    gj_ckw_u64(w, j->made);
    gj_ckw_f64(w, j->made_to);
    gj_ckw_f64(w, j->area_made);
    gj_ckw_f64(w, j->max_overlap);
    gj_ckw_u64(w, j->rounds);
    /* (A jet that has made nothing has no queue: no pointer to offset.) */
    save_grains(w, j->pending > 0 ? j->queue + j->head : NULL, j->pending);
    save_grains(w, j->slab, j->nslab);
    /* version 2: the nozzle's record */
    gj_ckw_u64(w, j->nnz);
    for (size_t k = 0; k < j->nnz; k++) {
        gj_ckw_u64(w, j->nz[k].id);
        gj_ckw_f64(w, j->nz[k].x0);
        gj_ckw_f64(w, j->nz[k].c);
    }
    /* The scratch and rng_saved (a copy taken at the start of each block)
     * hold nothing between calls. */
    gj_ckw_u32(w, j->rng != NULL);
    if (j->rng != NULL) {
        if (!mt_layout_ok(j->rng)) {
            w->error = "the jet's random stream is not GSL's mt19937 of the expected layout";
            return;
        }
        const jet_mt_state *m = j->rng->state;
        gj_ckw_u32(w, (uint32_t)m->mti);
        for (int k = 0; k < JET_MT_N; k++) gj_ckw_u32(w, (uint32_t)m->mt[k]);
    }
    /* Version 2: the packings' counts, at the end (a version-1 body is
     * read with them 0). */
    gj_ckw_u64(w, j->steps);
    gj_ckw_u64(w, j->redraws);
    gj_ckw_u64(w, j->retopped);
    gj_ckw_u64(w, j->dropped);
    gj_ckw_f64(w, j->area_dropped);
}

/* n grains (read before) into a, each finite with r > 0. */
static gj_status load_grains(gj_ckr *r, const char *what, jet_grain *a, size_t n)
{
    for (size_t k = 0; k < n; k++) {
        gj_status st = gj_ckr_finite(r, what, &a[k].s);
        if (st == GJ_OK) st = gj_ckr_finite(r, what, &a[k].x);
        if (st == GJ_OK) st = gj_ckr_finite(r, what, &a[k].r);
        if (st == GJ_OK) st = gj_ckr_u64(r, what, &a[k].seq);
        if (st != GJ_OK) return st;
        if (!(a[k].r > 0.0))
            return gj_ckr_fail(r, GJ_ERR_PARSE, "%s %zu: radius must be > 0, got %s", what, k,
                               GJ_NUM(a[k].r));
    }
    return GJ_OK;
}

/* What make_block() and gj_jet_feed() keep true between calls: the column
 * is blocks x L_b long and holds grain area phi D_j times its length, less
 * area_dropped, to within half a grain (make_block's target), every grain the clock has
 * brought in front of the entrance is made (feed makes blocks until the
 * horizon passes the travel) and injected (the queue starts behind it).
 * Without these a hostile file could ask the next feed for a block of
 * millions of grains, or for thousands of blocks. */
static gj_status check_column(gj_ckr *r, const gj_jet *j)
{
    const double length = (double)j->blocks * j->block_length;
    if (j->blocks == 0 ? j->made_to != 0.0 || j->area_made != 0.0
                       : !(fabs(j->made_to - length) <= 1e-9 * length))
        return gj_ckr_fail(r, GJ_ERR_PARSE, "made_to = %s, but %zu blocks of block_length %s make %s",
                           GJ_NUM(j->made_to), j->blocks, GJ_NUM(j->block_length), GJ_NUM(length));
    const double b = rmax_of(j), column = j->phi * j->width * j->made_to;
    if (!(j->area_dropped <= column))
        return gj_ckr_fail(r, GJ_ERR_PARSE,
                           "area_dropped = %s, but the column holds phi * width * made_to = %s",
                           GJ_NUM(j->area_dropped), GJ_NUM(column));
    const double expected = column - j->area_dropped;
    if (!(fabs(expected - j->area_made) <= GJ_PI * b * b + 1e-9 * column))
        return gj_ckr_fail(r, GJ_ERR_PARSE,
                           "area_made = %s, but phi * width * made_to - area_dropped = %s: more "
                           "than a grain apart",
                           GJ_NUM(j->area_made), GJ_NUM(expected));
    const double travel = j->u0 * j->time;
    if (travel > 0.0 && !(travel <= horizon(j)))
        return gj_ckr_fail(r, GJ_ERR_PARSE,
                           "the jet's travel u0 * time = %s is past the grains made (up to %s)",
                           GJ_NUM(travel), GJ_NUM(fmax(horizon(j), 0.0)));
    if (j->pending > 0 && !(j->queue[0].s >= travel))
        return gj_ckr_fail(r, GJ_ERR_PARSE,
                           "queued grain 0 at s = %s should have entered (travel %s)",
                           GJ_NUM(j->queue[0].s), GJ_NUM(travel));
    return GJ_OK;
}

/* The nozzle's record (version 2): distinct ids, finite positions. */
static gj_status load_nozzle(gj_ckr *r, gj_jet *j)
{
    size_t n;
    gj_status st = gj_ckr_count(r, "nozzle grains", 24, &n);
    if (st != GJ_OK || n == 0) return st;
    if (gj_grow((void **)&j->nz, &j->nz_cap, n, sizeof *j->nz) != 0)
        return gj_ckr_nomem(r, "the nozzle's record");
    for (size_t k = 0; k < n; k++) {
        jet_nozzle_entry *e = &j->nz[k];
        st = gj_ckr_u64(r, "nozzle grain id", &e->id);
        if (st == GJ_OK) st = gj_ckr_finite(r, "nozzle grain x", &e->x0);
        if (st == GJ_OK) st = gj_ckr_finite(r, "nozzle grain c", &e->c);
        if (st != GJ_OK) return st;
        /* in order of entry: the ids a grains handle gives only grow */
        if (k > 0 && !(e->id > j->nz[k - 1].id))
            return gj_ckr_fail(r, GJ_ERR_PARSE, "nozzle grain %zu: id %llu after id %llu", k,
                               (unsigned long long)e->id, (unsigned long long)j->nz[k - 1].id);
    }
    if (n > j->injected)
        return gj_ckr_fail(r, GJ_ERR_PARSE, "%zu grains in the nozzle, %llu injected", n,
                           (unsigned long long)j->injected);
    j->nnz = n;
    return GJ_OK;
}

/* The MT19937 state (after its flag) into a new stream and its copy. */
static gj_status load_stream(gj_ckr *r, gj_jet *j)
{
    j->rng = gj_rng_new((uint64_t)j->seed);
    j->rng_saved = gj_rng_new((uint64_t)j->seed);
    if (j->rng == NULL || j->rng_saved == NULL) return gj_ckr_nomem(r, "the jet's random stream");
    if (!mt_layout_ok(j->rng))
        return gj_ckr_fail(r, GJ_ERR_STATE,
                           "this library's GSL mt19937 state has an unexpected layout");
    jet_mt_state *m = j->rng->state;
    uint32_t mti;
    gj_status st = gj_ckr_u32(r, "random stream position", &mti);
    if (st != GJ_OK) return st;
    if (mti > JET_MT_N)
        return gj_ckr_fail(r, GJ_ERR_PARSE, "random stream position %u is past %d",
                           (unsigned)mti, JET_MT_N);
    m->mti = (int)mti;
    for (int k = 0; k < JET_MT_N; k++) {
        uint32_t v;
        st = gj_ckr_u32(r, "random stream word", &v);
        if (st != GJ_OK) return st;
        m->mt[k] = v;
    }
    memcpy(j->rng_saved->state, j->rng->state, j->rng->type->size);
    return GJ_OK;
}

static gj_status load_state(gj_ckr *r, gj_jet *j)
{
    gj_status st = gj_ckr_params(r, &j->base);
    /* version 1 had no nozzle (its default would add one) */
    if (st == GJ_OK && r->version < 2) j->nozzle = 0.0;
    if (st == GJ_OK) st = gj_ckr_nonneg(r, "time", &j->time);
    if (st == GJ_OK) st = gj_ckr_u64(r, "injected", &j->injected);
    if (st == GJ_OK) st = gj_ckr_size(r, "blocks", &j->blocks);
    if (st == GJ_OK) st = gj_ckr_u64(r, "made", &j->made);
    if (st == GJ_OK) st = gj_ckr_finite(r, "made_to", &j->made_to);
    if (st == GJ_OK) st = gj_ckr_nonneg(r, "area_made", &j->area_made);
    if (st == GJ_OK) st = gj_ckr_nonneg(r, "max_overlap", &j->max_overlap);
    if (st == GJ_OK) st = gj_ckr_u64(r, "rounds", &j->rounds);
    size_t pending = 0, nslab = 0;
    if (st == GJ_OK) st = gj_ckr_count(r, "queued grains", JET_GRAIN_CKPT_BYTES, &pending);
    if (st != GJ_OK) return st;
    /* Made grains are injected or queued, nothing else. */
    if (j->made < j->injected || j->made - j->injected != pending)
        return gj_ckr_fail(r, GJ_ERR_PARSE,
                           "%zu grains queued, but made - injected = %llu - %llu", pending,
                           (unsigned long long)j->made, (unsigned long long)j->injected);
    if (pending > 0) {
        j->queue = malloc(pending * sizeof *j->queue);
        if (j->queue == NULL) return gj_ckr_nomem(r, "the jet's queue");
        j->queue_cap = pending;
        st = load_grains(r, "queued grain", j->queue, pending);
        if (st != GJ_OK) return st;
        j->pending = pending;
        /* Injection takes the queue's head while s < travel: it must be in
         * the order make_block() keeps. */
        for (size_t k = 1; k < pending; k++)
            if (cmp_grain(&j->queue[k - 1], &j->queue[k]) > 0)
                return gj_ckr_fail(r, GJ_ERR_PARSE,
                                   "queued grains %zu and %zu are out of order (s %s, %s)", k - 1,
                                   k, GJ_NUM(j->queue[k - 1].s), GJ_NUM(j->queue[k].s));
    }
    st = gj_ckr_count(r, "top grains", JET_GRAIN_CKPT_BYTES, &nslab);
    if (st != GJ_OK) return st;
    if (nslab > 0) {
        j->slab = malloc(nslab * sizeof *j->slab);
        if (j->slab == NULL) return gj_ckr_nomem(r, "the jet's top");
        j->slab_cap = nslab;
        st = load_grains(r, "top grain", j->slab, nslab);
        if (st != GJ_OK) return st;
        j->nslab = nslab;
    }
    if (r->version >= 2) {
        st = load_nozzle(r, j);
        if (st != GJ_OK) return st;
    }
    uint32_t has_rng;
    st = gj_ckr_u32(r, "random stream flag", &has_rng);
    if (st != GJ_OK) return st;
    if (has_rng > 1)
        return gj_ckr_fail(r, GJ_ERR_PARSE, "random stream flag must be 0 or 1, got %u",
                           (unsigned)has_rng);
    if (has_rng == 1) {
        st = load_stream(r, j);
        if (st != GJ_OK) return st;
    }
    if (r->version >= 2) {
        st = gj_ckr_u64(r, "steps", &j->steps);
        if (st == GJ_OK) st = gj_ckr_u64(r, "redraws", &j->redraws);
        if (st == GJ_OK) st = gj_ckr_u64(r, "retopped", &j->retopped);
        if (st == GJ_OK) st = gj_ckr_u64(r, "dropped", &j->dropped);
        if (st == GJ_OK) st = gj_ckr_nonneg(r, "area_dropped", &j->area_dropped);
        if (st != GJ_OK) return st;
    }
    st = check_column(r, j);
    if (st != GJ_OK) return st;
    if (j->blocks == 0 && (j->made > 0 || nslab > 0))
        return gj_ckr_fail(r, GJ_ERR_PARSE, "no block made, but %llu grains made and %zu on top",
                           (unsigned long long)j->made, nslab);
    if (j->blocks > 0 && has_rng == 0)
        return gj_ckr_fail(r, GJ_ERR_PARSE, "%zu blocks made, but no random stream", j->blocks);
    return gj_ckr_end(r);
}

gj_status gj_jet_ckpt_load(gj_ckr *r, gj_jet **out)
{
    *out = NULL;
    gj_jet *j;
    if (gj_jet_create(&j) != GJ_OK) return gj_ckr_nomem(r, "a jet handle");
    /* A fresh handle has not started, so the parameters are settable. */
    gj_status st = load_state(r, j);
    if (st != GJ_OK) {
        gj_jet_destroy(j);
        return st;
    }
    *out = j;
    return GJ_OK;
}

void gj_jet_ckpt_swap(gj_jet *live, gj_jet *staged)
{
    gj_jet t = *live;
    *live = *staged;
    *staged = t;
}
