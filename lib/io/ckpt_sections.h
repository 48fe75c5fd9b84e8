/* Private: the checkpoint section of the io modules (the VTK time series),
 * in the byte format of base/ckpt_format.h; io/checkpoint.c calls it. */
#ifndef GJ_LIB_IO_CKPT_SECTIONS_H
#define GJ_LIB_IO_CKPT_SECTIONS_H

#include "base/ckpt_format.h"

struct gj_pvd;
GJ_DECLARE_CKPT(gj_pvd, struct gj_pvd, 1)

#endif
