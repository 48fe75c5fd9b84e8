/**
 * @file checkpoint.h
 * @brief Checkpoint and restart: save the complete state of a run to a file
 *        and load it back, so that run(2N) and run(N) + save + load + run(N)
 *        give the same bits (doc/reliability.md).
 *
 * A checkpoint handle holds a list of registered handles (borrowed, each
 * under a kind and a name) and optional user bytes. gj_checkpoint_save()
 * writes the state of every registered handle into one file;
 * gj_checkpoint_load() reads a file back into the handles registered on the
 * loading side, which must be the same kinds under the same names (they may
 * be fresh handles of another process).
 *
 * @code
 * gj_checkpoint *ck;
 * gj_checkpoint_create(&ck);
 * gj_checkpoint_add_grains(ck, grains, NULL);     // NULL: the name ""
 * gj_checkpoint_add_stepper(ck, stepper, NULL);
 * gj_checkpoint_add_cone(ck, probe_cone, "probe"); // two cones: two names
 * gj_checkpoint_add_cone(ck, cone, "measure");
 * if (gj_checkpoint_save(ck, "run.gjk") != GJ_OK)
 *     fprintf(stderr, "%s\n", gj_checkpoint_errmsg(ck));
 * @endcode
 *
 * **What is restored.** Everything that determines a handle's future and
 * everything its queries return: every by-name parameter; the grains (every
 * array, ids, flags, the next id; the id map is rebuilt); the stepper (time,
 * step count, deleted counters, last dt, the last step's diagnostics and
 * collision record, and its contact memory with the impulses of the warm
 * start); the jet (clock, counters, the queue of grains made and not yet
 * injected, the column's top, and the exact state of its random stream);
 * every accumulator of field, corr, bhist and cone; target and boundary
 * parameters; a VTK collection's path and entries (gj_checkpoint_add_pvd());
 * a whole experiment (gj_checkpoint_add_impact(), impact.h: its
 * parameters, its loop's state and every handle it owns). Not restored: scratch memory (it regrows) and capacities (a
 * loaded grains handle has capacity = count; gj_grains_reserve() again if
 * the headroom matters), neither of which changes a result.
 *
 * **Attachments** are the caller's business: a loaded stepper keeps the
 * target and boundary it had before the load (gj_stepper_attach()); register
 * them too so that their parameters are restored.
 *
 * **The file** is versioned (magic number and format version), little-endian
 * with explicit 64-bit sizes whatever the machine, one section per handle
 * with its own type tag, version, name and length, and a CRC-64 over
 * everything; the layout is in doc/reliability.md. Saving the same state
 * twice gives the same bytes.
 *
 * **Saving is atomic.** The file is written to a temporary file in the same
 * directory, flushed to disk (fsync, unless "fsync" is 0), closed, and
 * renamed over `path`; the directory is then synced. Any failure removes the
 * temporary file and leaves an existing file at `path` untouched, so a crash
 * during a save leaves the previous checkpoint intact, and at worst a
 * temporary, which the next successful save removes (file.h). The whole
 * file is built in memory first (about 80 bytes per grain).
 *
 * **Loading is all or nothing.** The whole file is read, its checksum
 * verified, and every section parsed and validated against the invariants
 * of its module (finite positions and velocities, r, m, I > 0, distinct ids,
 * valid flags, parameters within their bounds, counts that add up, sorted
 * queues, ...) into new handles; only when all of it is valid are the
 * states swapped into the registered handles. A failed load changes
 * nothing. A truncated, corrupted, wrong-version or hostile file is
 * rejected with #GJ_ERR_PARSE and a message saying where and why; no count
 * in a file can make the loader allocate more than the file's size.
 *
 * **Parameters** (by name, see common.h):
 * | name | meaning                                                        | default | bounds |
 * |------|----------------------------------------------------------------|---------|--------|
 * | fsync | 1: fsync the file before the rename and the directory after it | 1      | [0, 1] |
 * | partial | 1: a load skips the file's sections that no registered handle takes (loading part of a file: the experiment of granjet-jet's checkpoint, say); 0: the file must hold exactly the registered handles | 0 | [0, 1] |
 *
 * **Limits.** At most 64 handles per checkpoint; names up to 63 bytes.
 *
 * **Ownership and threads.** Registered handles are borrowed: they must
 * outlive the registration (gj_checkpoint_clear() ends it). A save reads
 * them, a load writes them: no other thread may use them meanwhile. The
 * checkpoint handle is used by one thread at a time.
 */
#ifndef GRANJET_CHECKPOINT_H
#define GRANJET_CHECKPOINT_H

#include <stddef.h>
#include "granjet/common.h"
#include "granjet/bhist.h"
#include "granjet/boundary.h"
#include "granjet/cone.h"
#include "granjet/corr.h"
#include "granjet/field.h"
#include "granjet/grains.h"
#include "granjet/jet.h"
#include "granjet/stepper.h"
#include "granjet/target.h"
#include "granjet/vtk.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Opaque handle: the registered handles, user bytes, parameters. */
typedef struct gj_checkpoint gj_checkpoint;

/**
 * Creates a checkpoint handle with nothing registered.
 * @param[out] out receives the handle (freed with gj_checkpoint_destroy());
 *                 NULL on failure.
 * @return #GJ_OK, #GJ_ERR_NULL, #GJ_ERR_NOMEM.
 */
GJ_API gj_status gj_checkpoint_create(gj_checkpoint **out);
/** Frees the handle and its user bytes (not the registered handles); NULL is a no-op. */
GJ_API void gj_checkpoint_destroy(gj_checkpoint *ck);

/** @name By-name parameters and errors (conventions in common.h)
 *  @{ */
/** The last error message ("handle is NULL" for a NULL handle). */
GJ_API const char *gj_checkpoint_errmsg(const gj_checkpoint *ck);
/** Sets a parameter by name. */
GJ_API gj_status gj_checkpoint_set(gj_checkpoint *ck, const char *name, double value);
/** Reads a parameter by name. */
GJ_API gj_status gj_checkpoint_get(const gj_checkpoint *ck, const char *name, double *value);
/** Sets a parameter from text. */
GJ_API gj_status gj_checkpoint_set_text(gj_checkpoint *ck, const char *name, const char *text);
/** Writes a parameter as text into buf (size bytes, NUL included). */
GJ_API gj_status gj_checkpoint_get_text(const gj_checkpoint *ck, const char *name, char *buf,
                                        size_t size);
/** Number of parameters. */
GJ_API gj_status gj_checkpoint_param_count(const gj_checkpoint *ck, size_t *count);
/** Name of parameter index (#GJ_ERR_RANGE past the last). */
GJ_API gj_status gj_checkpoint_param_name(const gj_checkpoint *ck, size_t index, const char **name);
/** Bounds of a parameter. */
GJ_API gj_status gj_checkpoint_param_bounds(const gj_checkpoint *ck, const char *name, double *lo,
                                            double *hi);
/** One-line description of a parameter (static string). */
GJ_API gj_status gj_checkpoint_param_doc(const gj_checkpoint *ck, const char *name, const char **doc);
/** Kind of parameter `name` (GJ_PARAM_KIND_*) and whether each bound is
 *  excluded (lo_open, hi_open may be NULL). */
GJ_API gj_status gj_checkpoint_param_info(const gj_checkpoint *ck, const char *name, int *kind,
                                          int *lo_open, int *hi_open);
/** Name of choice number `index` of choice parameter `name`: the checkpoint
 *  has none, so #GJ_ERR_STATE for every parameter. */
GJ_API gj_status gj_checkpoint_param_choice(const gj_checkpoint *ck, const char *name, size_t index,
                                            const char **choice);
/** @} */

/** @name Registration
 * Each registers a borrowed handle under `name` (NULL means "", at most 63
 * bytes). A kind may be registered several times under distinct names.
 * @return #GJ_OK; #GJ_ERR_NULL for a NULL handle; #GJ_ERR_INVALID for a
 *         name too long; #GJ_ERR_STATE if the handle is already registered
 *         or its kind already has that name; #GJ_ERR_SIZE past 64 handles.
 *  @{ */
/** Registers a grains handle. */
GJ_API gj_status gj_checkpoint_add_grains(gj_checkpoint *ck, gj_grains *grains, const char *name);
/** Registers a stepper (not its attachments: register the target and boundary too). */
GJ_API gj_status gj_checkpoint_add_stepper(gj_checkpoint *ck, gj_stepper *stepper,
                                           const char *name);
/** Registers a target. */
GJ_API gj_status gj_checkpoint_add_target(gj_checkpoint *ck, gj_target *target, const char *name);
/** Registers a boundary. */
GJ_API gj_status gj_checkpoint_add_boundary(gj_checkpoint *ck, gj_boundary *boundary,
                                            const char *name);
/** Registers a jet source. */
GJ_API gj_status gj_checkpoint_add_jet(gj_checkpoint *ck, gj_jet *jet, const char *name);
/** Registers a field accumulator. */
GJ_API gj_status gj_checkpoint_add_field(gj_checkpoint *ck, gj_field *field, const char *name);
/** Registers a pair-correlation accumulator. */
GJ_API gj_status gj_checkpoint_add_corr(gj_checkpoint *ck, gj_corr *corr, const char *name);
/** Registers a collision-parameter histogram. */
GJ_API gj_status gj_checkpoint_add_bhist(gj_checkpoint *ck, gj_bhist *bhist, const char *name);
/** Registers a cone estimator. */
GJ_API gj_status gj_checkpoint_add_cone(gj_checkpoint *ck, gj_cone *cone, const char *name);
/** Registers a VTK time series (vtk.h): its path and entries, so that a
 *  resumed run goes on adding to the same collection. The .pvd file itself
 *  is written again at the next gj_pvd_add(). */
GJ_API gj_status gj_checkpoint_add_pvd(gj_checkpoint *ck, gj_pvd *pvd, const char *name);
/** Forgets every registration (the user bytes stay). */
GJ_API gj_status gj_checkpoint_clear(gj_checkpoint *ck);
/** Number of registered handles into *count. */
GJ_API gj_status gj_checkpoint_count(const gj_checkpoint *ck, size_t *count);
/** @} */

/** @name User bytes
 * Bytes of the caller's own (a program's loop counters, say) saved in the
 * same file, so that they and the library's state are written atomically
 * together; a load replaces them with the file's (none if it has none).
 *  @{ */
/**
 * Copies `size` bytes from `data` into the handle, replacing what it held
 * (size 0 clears; data may then be NULL).
 * @return #GJ_OK, #GJ_ERR_NULL, #GJ_ERR_NOMEM (the old bytes are kept).
 */
GJ_API gj_status gj_checkpoint_set_user_data(gj_checkpoint *ck, const void *data, size_t size);
/** Number of user bytes held into *size. */
GJ_API gj_status gj_checkpoint_user_size(const gj_checkpoint *ck, size_t *size);
/**
 * Copies the user bytes into buf (size bytes available).
 * @return #GJ_OK; #GJ_ERR_NULL; #GJ_ERR_SIZE if size is smaller than
 *         gj_checkpoint_user_size().
 */
GJ_API gj_status gj_checkpoint_user_data(const gj_checkpoint *ck, void *buf, size_t size);
/** @} */

/** @name Saving and loading
 *  @{ */
/**
 * Writes the state of every registered handle and the user bytes to
 * `path`, atomically (see above). The registered handles are only read.
 * @return #GJ_OK; #GJ_ERR_NULL; #GJ_ERR_NOMEM (building the file in
 *         memory); #GJ_ERR_IO if the temporary file cannot be created,
 *         written, synced or closed, or the rename fails (the message names
 *         the file and the system's reason; `path` is untouched), or
 *         syncing the directory after the rename fails (the new file is in
 *         place, not known to be durable).
 */
GJ_API gj_status gj_checkpoint_save(const gj_checkpoint *ck, const char *path);
/**
 * Restores the registered handles and the user bytes from `path`, all or
 * nothing (see above).
 * @return #GJ_OK; #GJ_ERR_NULL; #GJ_ERR_IO if the file cannot be opened or
 *         read; #GJ_ERR_PARSE if it is not a valid checkpoint (bad magic,
 *         newer format version, truncated, checksum mismatch, malformed or
 *         invalid section); #GJ_ERR_STATE if the handles registered are not
 *         those the file holds (same kinds under the same names), the
 *         message naming the first difference; #GJ_ERR_NOMEM. On any error
 *         every registered handle is unchanged.
 */
GJ_API gj_status gj_checkpoint_load(gj_checkpoint *ck, const char *path);
/** @} */

#ifdef __cplusplus
}
#endif

#endif
