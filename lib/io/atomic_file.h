/* Private: the library's one way to write a file that appears complete or
 * not at all (doc/reliability.md, "Atomic files"). Every writer of the
 * library goes through it: the checkpoint, the VTK files, the experiment's
 * results, and the public gj_file handle (file.h).
 *
 * The data go to a temporary file beside the target, named
 * <path>.<pid>-<k>.tmp and created exclusively (O_EXCL: a file of that name
 * left by a crash is skipped, never overwritten). Committing flushes it,
 * syncs it to the disc when asked, closes it and renames it over `path`,
 * then syncs the directory (when asked), so that a crash at any point leaves
 * the old file or the complete new one, and at worst a stray temporary,
 * which gj_afile_remove_stale() recognises. A failure anywhere removes the
 * temporary and leaves `path` untouched; the first error is reported on the
 * handle's object as GJ_ERR_IO, naming the path, the step and the system's
 * reason. */
#ifndef GJ_LIB_ATOMIC_FILE_H
#define GJ_LIB_ATOMIC_FILE_H

#include <stddef.h>
#include <stdio.h>

#include "base/object.h"

typedef struct {
    const gj_object *obj;   /* where the error goes */
    const char *path; /* the target's name (borrowed until the commit or abort) */
    char *tmp;        /* the temporary's name; NULL when none is open */
    FILE *f;
    int err;          /* errno of the first failure, 0 while all is well */
    int in_place;     /* set by a commit once the rename is done (a failure
                       * after it, of the directory's sync, leaves the new
                       * file in place, perhaps not durably) */
    const char *step; /* what failed */
} gj_afile;

/* Opens a new temporary file for `path` (not empty; it must stay valid
 * until the commit or abort). GJ_ERR_NULL, GJ_ERR_INVALID, GJ_ERR_NOMEM or
 * GJ_ERR_IO, with *a closed. */
gj_status gj_afile_open(gj_afile *a, const gj_object *obj, const char *path);

/* Appends bytes or formatted text; a failure is kept for the commit, so
 * that a writer is a straight sequence of calls with one check at the end. */
void gj_afile_write(gj_afile *a, const void *data, size_t size);
void gj_afile_puts(gj_afile *a, const char *s);
void gj_afile_printf(gj_afile *a, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

/* Completes the file (sync: fsync the file before the rename and the
 * directory after it). On a failure before the rename the temporary is
 * removed and `path` is untouched; a failed sync of the directory after it
 * is GJ_ERR_IO ("saved, but syncing its directory failed") with the new
 * file in place and a->in_place set. *a is closed either way. */
gj_status gj_afile_commit(gj_afile *a, int sync);

/* Drops the temporary (nothing if none is open); errno is kept. */
void gj_afile_abort(gj_afile *a);

/* Removes from directory `dir` the temporaries of this writer left by
 * processes that are gone (not this one's, nor any living process's):
 * afterwards the directory holds what it would had no write been cut short.
 * Returns the number removed, or -1 (errno set) if `dir` cannot be read. */
long gj_afile_remove_stale(const char *dir);

/* The same for the temporaries of the one file `path` (the checkpoint
 * calls it after each save), and for those of every file in path's
 * directory (a VTK collection when it starts), so that a run cut short
 * leaves nothing behind once it has written again. */
long gj_afile_remove_stale_of(const char *path);
long gj_afile_remove_stale_beside(const char *path);

/* The system's text for errno e, thread-safely, into buf. */
const char *gj_afile_reason(int e, char *buf, size_t size);

#endif
