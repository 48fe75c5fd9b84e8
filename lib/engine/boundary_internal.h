/* Private: the boundary's layout, read by the stepper. */
#ifndef GJ_LIB_BOUNDARY_INTERNAL_H
#define GJ_LIB_BOUNDARY_INTERNAL_H

#include "granjet/boundary.h"
#include "base/object.h"

struct gj_boundary {
    gj_object base;
    double rule, eps_t, mu_t;
    double xmin, xmax, ymin, ymax; /* the open domain: grains outside are deleted */
    double wall_xmin, wall_xmax, wall_ymin, wall_ymax; /* reflecting walls (inf: none) */
};

/* The names of the GJ_RULE_* rules, in their order, NULL-terminated: the
 * boundary's "rule" choices, and the experiment's "rule". */
extern const char *const gj_boundary_rule_names[];

#endif
