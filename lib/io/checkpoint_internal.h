/* Private: the checkpoint's in-memory entry points, for the tests and the
 * fuzz target that link the library statically (doc/reliability.md). */
#ifndef GJ_LIB_CHECKPOINT_INTERNAL_H
#define GJ_LIB_CHECKPOINT_INTERNAL_H

#include <stddef.h>
#include <stdint.h>

#include "granjet/checkpoint.h"
#include "base/ckpt_format.h"

/* A kind of section: its tag (base/ckpt_format.h), its name in messages, the version
 * it writes (and the newest it reads), and the entry points of base/ckpt_format.h's
 * GJ_DECLARE_CKPT taking the handle as a void pointer. */
typedef struct gj_ckpt_kind {
    uint32_t tag;
    const char *name;
    uint32_t version;
    void (*save)(const void *h, gj_ckw *w);
    gj_status (*load)(gj_ckr *r, void **out);
    void (*swap)(void *live, void *staged);
    void (*destroy)(void *h);
} gj_ckpt_kind;

/* Adapters from a module's typed entry points (GJ_DECLARE_CKPT) to
 * gj_ckpt_kind's, and the kind built from them. */
#define CK_ADAPT(prefix, type)                                                \
    static void prefix##_save_any(const void *h, gj_ckw *w)                   \
    { prefix##_ckpt_save((const type *)h, w); }                               \
    static gj_status prefix##_load_any(gj_ckr *r, void **out)                 \
    {                                                                         \
        type *h = NULL;                                                       \
        gj_status st = prefix##_ckpt_load(r, &h);                             \
        *out = h;                                                             \
        return st;                                                            \
    }                                                                         \
    static void prefix##_swap_any(void *live, void *staged)                   \
    { prefix##_ckpt_swap((type *)live, (type *)staged); }                     \
    static void prefix##_destroy_any(void *h) { prefix##_destroy((type *)h); }

#define CK_KIND(prefix, tag, label)                                           \
    {tag, label, prefix##_CKPT_VERSION, prefix##_save_any, prefix##_load_any, \
     prefix##_swap_any, prefix##_destroy_any}

/* The library's kind of section `tag` (base/ckpt_format.h: grains to pvd), or NULL. */
const gj_ckpt_kind *gj_checkpoint_kind(uint32_t tag);

/* Registers a handle of `kind` (a static object) under `name`: how a module
 * of a later layer (the experiment) adds its own section without this layer
 * knowing it. The rules of the gj_checkpoint_add_* functions. */
gj_status gj_checkpoint_add_kind(gj_checkpoint *ck, const gj_ckpt_kind *kind, void *handle,
                                 const char *name);

/* The file gj_checkpoint_save() would write, built into w (freed by the
 * caller with gj_ckw_free(); nothing to free on failure). */
gj_status gj_checkpoint_build(const gj_checkpoint *ck, gj_ckw *w);

/* gj_checkpoint_load() from the `size` bytes at `data`; `origin` names
 * them in messages ("'run.gjk'"). */
gj_status gj_checkpoint_load_buffer(gj_checkpoint *ck, const void *data, size_t size,
                                    const char *origin);

#endif
