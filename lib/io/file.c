/* The public handle of the atomic writer (include/granjet/file.h) over
 * atomic_file.h, which every writer of the library shares. */
#include "granjet/file.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>

#include "io/atomic_file.h"
#include "base/object.h"

struct gj_file {
    gj_object base;
    double fsync;
    gj_afile out;
    char *path; /* the open file's target, NULL when none is open */
};

static const gj_param_desc file_params[] = {
    {"fsync", "1: force the file and its directory to the disc at commit (0: faster, not durable)",
     GJ_PARAM_INT, 0.0, 1.0, 0, 0, 1.0, offsetof(gj_file, fsync), NULL},
};
static const gj_param_table file_table = {file_params, sizeof file_params / sizeof file_params[0]};

GJ_API gj_status gj_file_create(gj_file **out)
{
    if (out == NULL) return GJ_ERR_NULL;
    *out = NULL;
    gj_file *f = malloc(sizeof *f);
    if (f == NULL) return GJ_ERR_NOMEM;
    memset(f, 0, sizeof *f);
    gj_object_init(&f->base, &file_table);
    *out = f;
    return GJ_OK;
}

GJ_API void gj_file_destroy(gj_file *f)
{
    if (f == NULL) return;
    gj_file_abort(f);
    free(f);
}

GJ_DEFINE_OBJECT_API(gj_file, gj_file)

GJ_API gj_status gj_file_open(gj_file *f, const char *path)
{
    GJ_CHECK_HANDLE(f);
    if (f->path != NULL)
        return gj_fail(&f->base, GJ_ERR_STATE,
                       "'%.150s' is still open: gj_file_commit() or gj_file_abort() it first",
                       f->out.path);
    GJ_CHECK_PTR(&f->base, path);
    size_t n = strlen(path) + 1;
    f->path = malloc(n);
    if (f->path == NULL) return gj_fail(&f->base, GJ_ERR_NOMEM, "out of memory for a file name");
    memcpy(f->path, path, n);
    gj_status st = gj_afile_open(&f->out, &f->base, f->path);
    if (st != GJ_OK) {
        free(f->path);
        f->path = NULL;
    }
    return st;
}

GJ_API gj_status gj_file_write(gj_file *f, const void *data, size_t size)
{
    GJ_CHECK_HANDLE(f);
    if (f->path == NULL) return gj_fail(&f->base, GJ_ERR_STATE, "no file is open (gj_file_open())");
    if (size == 0) return GJ_OK;
    GJ_CHECK_PTR(&f->base, data);
    gj_afile_write(&f->out, data, size);
    return GJ_OK;
}

GJ_API gj_status gj_file_commit(gj_file *f)
{
    GJ_CHECK_HANDLE(f);
    if (f->path == NULL) return gj_fail(&f->base, GJ_ERR_STATE, "no file is open (gj_file_open())");
    gj_status st = gj_afile_commit(&f->out, f->fsync != 0.0);
    free(f->path);
    f->path = NULL;
    return st;
}

GJ_API gj_status gj_file_abort(gj_file *f)
{
    GJ_CHECK_HANDLE(f);
    if (f->path != NULL) gj_afile_abort(&f->out);
    free(f->path);
    f->path = NULL;
    return GJ_OK;
}

GJ_API gj_status gj_file_remove_stale(const gj_file *f, const char *dir, size_t *removed)
{
    GJ_OUT_ZERO(removed);
    GJ_CHECK_HANDLE(f);
    GJ_CHECK_PTR(&f->base, dir);
    long n = gj_afile_remove_stale(dir);
    if (n < 0) {
        char why[96];
        return gj_fail(&f->base, GJ_ERR_IO, "cannot read the directory '%.150s': %s", dir,
                       gj_afile_reason(errno, why, sizeof why));
    }
    if (removed != NULL) *removed = (size_t)n;
    return GJ_OK;
}
