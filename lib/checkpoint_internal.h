/* Private: the checkpoint's in-memory entry points, for the tests and the
 * fuzz target that link the library statically (doc/reliability.md). */
#ifndef GJ_LIB_CHECKPOINT_INTERNAL_H
#define GJ_LIB_CHECKPOINT_INTERNAL_H

#include <stddef.h>

#include "granjet/checkpoint.h"
#include "ckpt.h"

/* The file gj_checkpoint_save() would write, built into w (freed by the
 * caller with gj_ckw_free(); nothing to free on failure). */
gj_status gj_checkpoint_build(gj_checkpoint *ck, gj_ckw *w);

/* gj_checkpoint_load() from the `size` bytes at `data`; `origin` names
 * them in messages ("'run.gjk'"). */
gj_status gj_checkpoint_load_buffer(gj_checkpoint *ck, const void *data, size_t size,
                                    const char *origin);

#endif
