/* Private: the layout of gj_impact, shared by its files (impact.c: the
 * handle, the scene and the run; impact_output.c: results and files;
 * impact_ckpt.c: the checkpoint section). */
#ifndef GJ_LIB_IMPACT_INTERNAL_H
#define GJ_LIB_IMPACT_INTERNAL_H

#include <stddef.h>
#include <stdint.h>

#include "granjet/impact.h"
#include "base/ckpt_format.h"
#include "base/object.h"
#include "engine/boundary_internal.h"
#include "engine/target_internal.h"

/* Every length and time the run needs, derived from the parameters
 * (gj_impact_layout()): lengths in radii, the target centred at the origin. */
typedef struct {
    double dj;        /* jet width D_j (radii) */
    double dt_width;  /* target width D_t = chi D_j */
    double hx, hy;    /* target half-extents */
    double top;       /* y of the target's upstream face */
    double up;        /* nozzle exit above the face */
    double nozzle;    /* nozzle length */
    double y_exit;    /* the nozzle's exit */
    double y_inject;  /* the nozzle's top, where grains enter */
    double xmin, xmax, ymin, ymax; /* outflow deletion */
    double cut_s, depth, cut_y, cut_dx;
    int lateral;
    double fx0, fx1, fy0, fy1; /* field grid */
    int fnx, fny;
    double cx0, cx1, cy0, cy1, r_max, corr_bins; /* corr region upstream */
    double rmax_grain;
    double dt, frame_every;          /* as used */
    double transit, t_window, t_cap; /* D_j / U0, a window, max_time */
} gj_impact_scene;

/* The handles an experiment owns (also a staged set while loading). */
typedef struct {
    gj_grains *grains;
    gj_jet *jet;
    gj_target *target;
    gj_boundary *boundary;
    gj_stepper *stepper;
    gj_cone *probe, *cone; /* the steady-state rule's, the measurement's */
    gj_field *field;
    gj_corr *corr;
    gj_bhist *bhist;
} gj_impact_owned;

typedef struct {
    double t_end, psi0, psi0_se, grains;
    int valid;
} gj_impact_probe;

/* What the loop carries from step to step besides the owned handles. */
typedef struct {
    double steps, t, collisions, max_end, max_end_measure;
    double t_steady, next_quarter, q_psi[4], q_n, q_frames, next_window, frames_measured;
    int steady, book_ok, quarter, q_valid, finished; /* steady: measuring since t_steady */
    size_t win_done, max_grains;
    gj_impact_probe *probes;
    size_t nprobes, probe_cap;
    double *win; /* 4 x windows: psi0, A - B, t_start, t_end of each */
} gj_impact_run_state;

struct gj_impact {
    gj_object base;
    /* parameters, in impact_params' order */
    double dj, chi, target, aspect, rule, eps_t, mu_t, mu, eps, beta0, p, phi, u0, seed,
        threads, upstream, nozzle, dt, sweeps, tolerance, passes, cut, windows, window,
        frame_every, max_time;

    gj_impact_owned h;
    int started, failed;
    char failure[GJ_ERRMSG_SIZE]; /* the message of the failure */
    gj_impact_scene sc;
    gj_impact_run_state rs;
    /* every parameter of every owned handle as the experiment set it, in
     * gj_impact_kinds' order (the guard of gj_impact_advance()) */
    double *ref;
    size_t nref;

    /* scratch */
    uint64_t *cid_b;
    double *cb, *bvals;
    size_t ccap;

    /* this process: wall time spent running, the step it was loaded at */
    double wall;
    double loaded_at; /* NaN: not loaded */
};

/* Each kind of owned handle through void pointers: its name in messages,
 * where it sits in gj_impact_owned, its checkpoint section's tag (base/ckpt_format.h),
 * and its by-name queries. */
typedef struct {
    const char *name;
    size_t offset; /* of the pointer in gj_impact_owned */
    uint32_t tag;
    gj_status (*count)(void *h, size_t *n);
    gj_status (*pname)(void *h, size_t k, const char **name);
    gj_status (*get)(void *h, const char *name, double *v);
    gj_status (*set)(void *h, const char *name, double v);
} gj_impact_kind;

/* The owned handles, in the order of the checkpoint section. */
extern const gj_impact_kind gj_impact_kinds[];
enum { GJ_IMPACT_NKINDS = 10 };

/* The handle of kind k in h. */
static inline void **gj_impact_slot(const gj_impact_owned *h, const gj_impact_kind *k)
{
    return (void **)((char *)h + k->offset);
}

/* Creates an experiment with its handles (gj_impact_create() without the
 * argument check). */
gj_status gj_impact_new(gj_impact **out);
void gj_impact_owned_free(gj_impact_owned *h);
void gj_impact_run_free(gj_impact_run_state *rs);

void gj_impact_layout(const gj_impact *imp, gj_impact_scene *s);
gj_status gj_impact_check(gj_impact *imp, const gj_impact_scene *s);

/* Sets every parameter the experiment gives the handles in h. */
gj_status gj_impact_configure(gj_impact *imp, const gj_impact_owned *h);
/* The reference parameters of the owned handles (imp->ref), from a fresh
 * set configured by gj_impact_configure(). */
gj_status gj_impact_make_ref(gj_impact *imp);
/* GJ_ERR_STATE (message on imp, starting with `what`) unless every
 * parameter of every handle of h is the reference's. */
gj_status gj_impact_compare(gj_impact *imp, const gj_impact_owned *h, const char *what);

/* Allocates the run's arrays for a new run. */
gj_status gj_impact_run_init(gj_impact *imp);

/* The JSON of results.json into a malloc'ed NUL-terminated text (*len
 * bytes without the NUL); out_dir NULL writes "out": null. */
gj_status gj_impact_json(const gj_impact *imp, const char *out_dir, char **text, size_t *len);

GJ_DECLARE_CKPT(gj_impact, struct gj_impact, 1)

#endif
