/* Private: the checkpoint sections of the analysis modules (field, corr, bhist, cone), in the
 * byte format of base/ckpt_format.h; io/checkpoint.c calls them. */
#ifndef GJ_LIB_ANALYSIS_CKPT_SECTIONS_H
#define GJ_LIB_ANALYSIS_CKPT_SECTIONS_H

#include "base/ckpt_format.h"

struct gj_field;
struct gj_corr;
struct gj_bhist;
struct gj_cone;
GJ_DECLARE_CKPT(gj_field, struct gj_field, 1)
GJ_DECLARE_CKPT(gj_corr, struct gj_corr, 1)
GJ_DECLARE_CKPT(gj_bhist, struct gj_bhist, 1)
GJ_DECLARE_CKPT(gj_cone, struct gj_cone, 1)

#endif
