/* Private: reuse of the stepper's pair search across steps (a Verlet list;
 * doc/method.md, step 2).
 *
 * A build orders the grains by cell (cells.h: the slots) and keeps every
 * pair closer than margin + skin: the candidates. While no grain has moved
 * by skin / 2 or more from where it was at the build, no pair outside the
 * candidates can have come closer than the margin (two grains close in by
 * at most the sum of their displacements), so each later step only filters
 * the candidates by their current distance: the same pairs that a search
 * of that step would find, in the order of the build. A build costs about a
 * search; a filter, one pass over the candidates.
 *
 * The list holds only for the same grains: same count, same ids, same
 * radii. Grains renumbered since (gj_grains_sort_spatial(), a removal that
 * moved the last grain) are found again by id; a grain gone or new, a
 * radius changed, a different margin, skin or box means a build. A skin of
 * 0 builds every step.
 *
 * Builds are all or nothing: a failed one leaves the list as it was.
 * Deterministic: the list, and so the pair order, depends only on the
 * positions at the builds, which the checkpoint saves (stepper.c). */
#ifndef GJ_LIB_PAIRLIST_H
#define GJ_LIB_PAIRLIST_H

#include <stddef.h>
#include <stdint.h>

#include "base/ckpt_format.h"
#include "engine/cells.h"
#include "engine/grains_internal.h"

typedef struct {
    double x, y, r;
} gj_pairlist_pos;

typedef struct {
    int valid;            /* 0: the next step builds (so always without a skin) */
    size_t n, cap;        /* slots; room in the per-slot arrays */
    size_t *grain;        /* slot -> grain index (re-found by id after a renumbering) */
    uint64_t *id;         /* slot -> the grain's id */
    double *x0, *y0, *r;  /* slot -> position at the build, radius */
    gj_pairlist_pos *pos; /* slot -> position now (filled by gj_pairlist_holds) */
    double margin, skin;  /* absolute, as built */
    double lx, ly;        /* the periods it was built for (0: open) */
    gj_cell_pairs cand;   /* the candidates, by slot (a < b); dx, dy of the build */
    gj_cell_pairs spare;  /* the next build's, swapped in when it succeeds */
    int staged;           /* a build is staged: 1, spare and pos hold it; 2 (no skin), the
                             caller's pairs and pos do, and nothing is kept */
} gj_pairlist;

void gj_pairlist_init(gj_pairlist *L);
void gj_pairlist_free(gj_pairlist *L);

/* Whether the list still holds for these grains (see above), re-finding
 * renumbered grains by id; when it does, pos holds the grains' positions
 * by slot. skin is absolute; skin = 0 never holds. */
int gj_pairlist_holds(gj_pairlist *L, const gj_grains *g, double margin, double skin, double lx,
                      double ly);

/* Stages a build for the grains as they are (cells: the grid scratch, min
 * cell side 2 rmax + margin + skin): the candidates and pos, and room in
 * `out` for all candidates, so that gj_pairlist_filter() into it cannot
 * fail. The list itself changes only at gj_pairlist_commit(), which the
 * caller does once nothing else can fail, with the grid untouched since:
 * so a step that fails later leaves the list as it was. GJ_ERR_NOMEM or
 * GJ_ERR_INVALID (cells.h): nothing staged. */
gj_status gj_pairlist_stage(gj_pairlist *L, gj_cells *cells, const gj_grains *g, double margin,
                            double skin, double rmax, double lx, double ly, gj_cell_pairs *out);
/* The staged build becomes the list (margin, skin and periods those it was
 * staged with); without a skin only the slot map is kept, and the list
 * holds for no later step. */
void gj_pairlist_commit(gj_pairlist *L, const gj_cells *cells, const gj_grains *g, double margin,
                        double skin, double lx, double ly);

/* How many candidates the next gj_pairlist_filter() call reads (0 without
 * a skin, where the search wrote the pairs itself): a bound on the pairs
 * any filter of this step can give. */
static inline size_t gj_pairlist_candidates(const gj_pairlist *L)
{
    return L->staged == 2 ? 0 : L->staged ? L->spare.count : L->cand.count;
}

/* The candidates (the staged ones, if a build is staged; nothing to do after
 * a build without a skin, which wrote `out` itself) now closer than
 * r_a + r_b + margin, by slot, with their
 * separations from pos (minimum image in periodic directions), in the
 * list's order. GJ_ERR_NOMEM (growing out) changes nothing else. */
gj_status gj_pairlist_filter(const gj_pairlist *L, double margin, double lx, double ly,
                             gj_cell_pairs *out);

/* gj_pairlist_filter() into an `out` that has room for the candidates
 * already (a filter or a stage into it since they last changed): it cannot
 * fail (the correction's later rounds filter with it). */
void gj_pairlist_refilter(const gj_pairlist *L, double margin, double lx, double ly,
                          gj_cell_pairs *out);

/* Forgets the list: the next step builds. */
void gj_pairlist_forget(gj_pairlist *L);

/* The list in the stepper's checkpoint section (base/ckpt_format.h):
 * save writes it, load reads it into an empty (just initialised) list,
 * whose slots get no grain index (SIZE_MAX): the next step finds each by
 * id, or builds the list if one is missing. Ids must be distinct and
 * candidates a < b < n; a failure leaves what was allocated for
 * gj_pairlist_free(). */
void gj_pairlist_ckpt_save(const gj_pairlist *L, gj_ckw *w);
gj_status gj_pairlist_ckpt_load(gj_ckr *r, gj_pairlist *L);

#endif
