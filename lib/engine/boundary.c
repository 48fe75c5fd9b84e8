/* The rule at the target: parameters only; the stepper applies them. */
#include "engine/boundary_internal.h"
#include "engine/ckpt_sections.h"

#include <math.h>
#include <stdlib.h>

const char *const gj_boundary_rule_names[] = {"slip", "stick", "frictional", NULL};

static const gj_param_desc boundary_params[] = {
    {"rule", "at the target: slip (normal velocity reversed), stick (frozen on touching) or "
             "frictional (eps_t, mu_t)",
     GJ_PARAM_CHOICE, 0, 0, 0, 0, GJ_RULE_STICK, offsetof(gj_boundary, rule), gj_boundary_rule_names},
    {"eps_t", "restitution against the target (frictional rule)", GJ_PARAM_REAL, 0.0, 1.0, 0, 0,
     0.9, offsetof(gj_boundary, eps_t), NULL},
    {"mu_t", "friction against the target (frictional rule)", GJ_PARAM_REAL, 0.0, INFINITY, 0, 0,
     0.5, offsetof(gj_boundary, mu_t), NULL},
    {"xmin", "grains with x < xmin leave the domain and are deleted (-inf: no exit)",
     GJ_PARAM_REAL, -INFINITY, INFINITY, 0, 0, -INFINITY, offsetof(gj_boundary, xmin), NULL},
    {"xmax", "grains with x > xmax leave the domain and are deleted (inf: no exit)",
     GJ_PARAM_REAL, -INFINITY, INFINITY, 0, 0, INFINITY, offsetof(gj_boundary, xmax), NULL},
    {"ymin", "grains with y < ymin leave the domain and are deleted (-inf: no exit)",
     GJ_PARAM_REAL, -INFINITY, INFINITY, 0, 0, -INFINITY, offsetof(gj_boundary, ymin), NULL},
    {"ymax", "grains with y > ymax leave the domain and are deleted (inf: no exit)",
     GJ_PARAM_REAL, -INFINITY, INFINITY, 0, 0, INFINITY, offsetof(gj_boundary, ymax), NULL},
    {"wall_xmin", "reflecting wall: grains stay at x >= wall_xmin + r (-inf: none)",
     GJ_PARAM_REAL, -INFINITY, INFINITY, 0, 0, -INFINITY, offsetof(gj_boundary, wall_xmin), NULL},
    {"wall_xmax", "reflecting wall: grains stay at x <= wall_xmax - r (inf: none)",
     GJ_PARAM_REAL, -INFINITY, INFINITY, 0, 0, INFINITY, offsetof(gj_boundary, wall_xmax), NULL},
    {"wall_ymin", "reflecting wall: grains stay at y >= wall_ymin + r (-inf: none)",
     GJ_PARAM_REAL, -INFINITY, INFINITY, 0, 0, -INFINITY, offsetof(gj_boundary, wall_ymin), NULL},
    {"wall_ymax", "reflecting wall: grains stay at y <= wall_ymax - r (inf: none)",
     GJ_PARAM_REAL, -INFINITY, INFINITY, 0, 0, INFINITY, offsetof(gj_boundary, wall_ymax), NULL},
};
static const gj_param_table boundary_table = {boundary_params,
                                              sizeof boundary_params / sizeof boundary_params[0]};

GJ_API gj_status gj_boundary_create(gj_boundary **out)
{
    if (out == NULL) return GJ_ERR_NULL;
    *out = NULL;
    gj_boundary *b = malloc(sizeof *b);
    if (b == NULL) return GJ_ERR_NOMEM;
    gj_object_init(&b->base, &boundary_table);
    *out = b;
    return GJ_OK;
}

GJ_API void gj_boundary_destroy(gj_boundary *boundary)
{
    free(boundary);
}

GJ_DEFINE_OBJECT_API(gj_boundary, gj_boundary)

/* ---- Checkpoint (base/ckpt_format.h): the parameters are the whole state. ---------- */

void gj_boundary_ckpt_save(const gj_boundary *b, gj_ckw *w)
{
    gj_ckw_params(w, &b->base);
}

gj_status gj_boundary_ckpt_load(gj_ckr *r, gj_boundary **out)
{
    *out = NULL;
    gj_boundary *b;
    if (gj_boundary_create(&b) != GJ_OK) return gj_ckr_nomem(r, "a boundary handle");
    gj_status st = gj_ckr_params(r, &b->base);
    if (st == GJ_OK) st = gj_ckr_end(r);
    if (st != GJ_OK) {
        gj_boundary_destroy(b);
        return st;
    }
    *out = b;
    return GJ_OK;
}

void gj_boundary_ckpt_swap(gj_boundary *live, gj_boundary *staged)
{
    gj_boundary t = *live;
    *live = *staged;
    *staged = t;
}
