/**
 * @file file.h
 * @brief Output files that appear complete or not at all: the library's
 *        atomic writer, for a caller's own files (pictures, tables) beside
 *        the library's.
 *
 * Every file the library writes (results, checkpoints, VTK) goes through the
 * same writer; this handle offers it to the caller:
 *
 * @code
 * gj_file *f;
 * gj_file_create(&f);
 * if (gj_file_open(f, "out/picture.png") == GJ_OK) {
 *     gj_file_write(f, bytes, n);          // as many times as needed
 *     if (gj_file_commit(f) != GJ_OK) fprintf(stderr, "%s\n", gj_file_errmsg(f));
 * }
 * gj_file_destroy(f);
 * @endcode
 *
 * **How.** gj_file_open() creates a temporary file beside `path`,
 * `<path>.<pid>-<k>.tmp`, exclusively (a file of that name, left by a
 * crash, is skipped, never overwritten). gj_file_commit() flushes it, forces
 * it to the disc (unless "fsync" is 0), closes it and renames it over
 * `path`, then syncs the directory: a crash at any point leaves the previous
 * file at `path` or the complete new one, never a truncated file, and at
 * worst a stray temporary, which gj_file_remove_stale() removes once the
 * process that left it is gone; the library's own writers do it
 * themselves: gj_checkpoint_save() for its file after each save,
 * gj_pvd_open() / gj_pvd_reopen() and gj_impact_write_results() for their
 * directory. Any failure (a full
 * disc, an unwritable directory, a file size limit) removes the temporary,
 * leaves `path` untouched and returns #GJ_ERR_IO with a message naming the
 * path, the step and the system's reason; the one failure after the
 * rename, of the directory's sync, leaves the new file in place (the
 * message says "saved, but syncing its directory failed"). A failed gj_file_write() is
 * reported by the commit, which then completes nothing, so a writer may
 * check once at the end.
 *
 * **Parameters** (by name, see common.h):
 * | name  | meaning                                                     | default | bounds |
 * |-------|-------------------------------------------------------------|---------|--------|
 * | fsync | 1: force the file and its directory to the disc at commit   | 1       | [0, 1] |
 *
 * **Ownership and threads.** The caller creates and destroys the handle;
 * paths and data are borrowed for the duration of a call. One handle is
 * used by one thread at a time; distinct handles are independent.
 */
#ifndef GRANJET_FILE_H
#define GRANJET_FILE_H

#include <stddef.h>
#include "granjet/common.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Opaque handle: the file being written (if any), parameters, last error. */
typedef struct gj_file gj_file;

/**
 * Creates a handle with no file open.
 * @param[out] out receives the handle (freed with gj_file_destroy()); NULL
 *                 on failure.
 * @return #GJ_OK, #GJ_ERR_NULL, #GJ_ERR_NOMEM.
 */
GJ_API gj_status gj_file_create(gj_file **out);
/** Drops a file still open (its temporary is removed, `path` untouched) and
 *  frees the handle; NULL is a no-op. */
GJ_API void gj_file_destroy(gj_file *file);

/** @name By-name parameters and errors (conventions in common.h)
 *  @{ */
/** The last error message ("handle is NULL" for a NULL handle). */
GJ_API const char *gj_file_errmsg(const gj_file *file);
/** Sets a parameter by name. */
GJ_API gj_status gj_file_set(gj_file *file, const char *name, double value);
/** Reads a parameter by name. */
GJ_API gj_status gj_file_get(const gj_file *file, const char *name, double *value);
/** Sets a parameter from text. */
GJ_API gj_status gj_file_set_text(gj_file *file, const char *name, const char *text);
/** Writes a parameter as text into buf (size bytes, NUL included). */
GJ_API gj_status gj_file_get_text(const gj_file *file, const char *name, char *buf, size_t size);
/** Number of parameters. */
GJ_API gj_status gj_file_param_count(const gj_file *file, size_t *count);
/** Name of parameter index (#GJ_ERR_RANGE past the last). */
GJ_API gj_status gj_file_param_name(const gj_file *file, size_t index, const char **name);
/** Bounds of a parameter. */
GJ_API gj_status gj_file_param_bounds(const gj_file *file, const char *name, double *lo, double *hi);
/** One-line description of a parameter (static string). */
GJ_API gj_status gj_file_param_doc(const gj_file *file, const char *name, const char **doc);
/** Kind of parameter `name` (GJ_PARAM_KIND_*) and whether each bound is
 *  excluded (lo_open, hi_open may be NULL). */
GJ_API gj_status gj_file_param_info(const gj_file *file, const char *name, int *kind, int *lo_open,
                                    int *hi_open);
/** Name of choice number `index` of choice parameter `name`: the file
 *  handle has none, so #GJ_ERR_STATE for every parameter. */
GJ_API gj_status gj_file_param_choice(const gj_file *file, const char *name, size_t index,
                                      const char **choice);
/** @} */

/**
 * Starts a new version of the file `path` (not empty): its bytes go to a
 * temporary file until gj_file_commit().
 * @return #GJ_OK; #GJ_ERR_NULL; #GJ_ERR_INVALID for an empty path;
 *         #GJ_ERR_STATE if a file is open already (commit or abort it);
 *         #GJ_ERR_NOMEM; #GJ_ERR_IO if the temporary cannot be created.
 */
GJ_API gj_status gj_file_open(gj_file *file, const char *path);
/**
 * Appends `size` bytes (data may be NULL when size is 0).
 * @return #GJ_OK; #GJ_ERR_NULL; #GJ_ERR_STATE if no file is open. A write
 *         that fails at the system level returns #GJ_OK and is reported
 *         by gj_file_commit().
 */
GJ_API gj_status gj_file_write(gj_file *file, const void *data, size_t size);
/**
 * Completes the file: renamed over `path` if every write succeeded.
 * @return #GJ_OK; #GJ_ERR_NULL; #GJ_ERR_STATE if no file is open;
 *         #GJ_ERR_IO (the temporary is removed, `path` untouched; but
 *         after the rename, a failed sync of the directory: the new file
 *         in place, not known to be durable). The
 *         handle has no file open afterwards, whatever the result.
 */
GJ_API gj_status gj_file_commit(gj_file *file);
/**
 * Drops the file being written (its temporary is removed, `path`
 * untouched); nothing if none is open.
 * @return #GJ_OK, #GJ_ERR_NULL.
 */
GJ_API gj_status gj_file_abort(gj_file *file);

/**
 * Removes from the directory `dir` the temporaries of the library's atomic
 * writer (`<name>.<pid>-<k>.tmp`) that processes which are gone left
 * (neither this process's nor a living one's): afterwards the directory
 * holds what it would had no write been cut short. Other files are left
 * alone.
 * @param file    a handle, for the message
 * @param dir     the directory
 * @param removed receives the number of files removed (NULL: not wanted)
 * @return #GJ_OK; #GJ_ERR_NULL; #GJ_ERR_IO if `dir` cannot be read.
 */
GJ_API gj_status gj_file_remove_stale(const gj_file *file, const char *dir, size_t *removed);

#ifdef __cplusplus
}
#endif

#endif
