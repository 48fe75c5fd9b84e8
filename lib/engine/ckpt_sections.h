/* Private: the checkpoint sections of the engine modules (grains, stepper, target, boundary), in the
 * byte format of base/ckpt_format.h; io/checkpoint.c calls them. */
#ifndef GJ_LIB_ENGINE_CKPT_SECTIONS_H
#define GJ_LIB_ENGINE_CKPT_SECTIONS_H

#include "base/ckpt_format.h"

struct gj_grains;
struct gj_stepper;
struct gj_target;
struct gj_boundary;
GJ_DECLARE_CKPT(gj_grains, struct gj_grains, 1)
GJ_DECLARE_CKPT(gj_stepper, struct gj_stepper, 3)
GJ_DECLARE_CKPT(gj_target, struct gj_target, 1)
GJ_DECLARE_CKPT(gj_boundary, struct gj_boundary, 1)

#endif
