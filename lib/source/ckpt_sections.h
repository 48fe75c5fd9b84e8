/* Private: the checkpoint sections of the source modules (the jet), in the
 * byte format of base/ckpt_format.h; io/checkpoint.c calls them. */
#ifndef GJ_LIB_SOURCE_CKPT_SECTIONS_H
#define GJ_LIB_SOURCE_CKPT_SECTIONS_H

#include "base/ckpt_format.h"

struct gj_jet;
GJ_DECLARE_CKPT(gj_jet, struct gj_jet, 2)

#endif
