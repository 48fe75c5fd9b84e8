/* Checkpoint and restart: the handle, the file's framing (header, sections,
 * CRC-64), atomic writes and all-or-nothing loads. Definitions:
 * include/granjet/checkpoint.h; the format: doc/reliability.md; the bytes
 * of each module's section: its own .c file (base/ckpt_format.h). Written through the
 * one atomic writer (atomic_file.h); read with POSIX I/O (open, read). */
#include "granjet/checkpoint.h"

#include <errno.h>
#include <fcntl.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "io/atomic_file.h"
#include "io/checkpoint_internal.h"
#include "analysis/ckpt_sections.h"
#include "base/ckpt_format.h"
#include "engine/ckpt_sections.h"
#include "io/ckpt_sections.h"
#include "source/ckpt_sections.h"
#include "base/object.h"

#define CK_MAX_HANDLES 64

/* ---- The kinds of handles ------------------------------------------------ */

CK_ADAPT(gj_grains, gj_grains)
CK_ADAPT(gj_stepper, gj_stepper)
CK_ADAPT(gj_target, gj_target)
CK_ADAPT(gj_boundary, gj_boundary)
CK_ADAPT(gj_jet, gj_jet)
CK_ADAPT(gj_field, gj_field)
CK_ADAPT(gj_corr, gj_corr)
CK_ADAPT(gj_bhist, gj_bhist)
CK_ADAPT(gj_cone, gj_cone)
CK_ADAPT(gj_pvd, gj_pvd)

enum { K_GRAINS, K_STEPPER, K_TARGET, K_BOUNDARY, K_JET, K_FIELD, K_CORR, K_BHIST, K_CONE, K_PVD,
       NKINDS };

static const gj_ckpt_kind kinds[NKINDS] = {
    CK_KIND(gj_grains, GJ_CKPT_GRAINS, "grains"),
    CK_KIND(gj_stepper, GJ_CKPT_STEPPER, "stepper"),
    CK_KIND(gj_target, GJ_CKPT_TARGET, "target"),
    CK_KIND(gj_boundary, GJ_CKPT_BOUNDARY, "boundary"),
    CK_KIND(gj_jet, GJ_CKPT_JET, "jet"),
    CK_KIND(gj_field, GJ_CKPT_FIELD, "field"),
    CK_KIND(gj_corr, GJ_CKPT_CORR, "corr"),
    CK_KIND(gj_bhist, GJ_CKPT_BHIST, "bhist"),
    CK_KIND(gj_cone, GJ_CKPT_CONE, "cone"),
    CK_KIND(gj_pvd, GJ_CKPT_PVD, "pvd"),
};


/* ---- The handle ---------------------------------------------------------- */

typedef struct {
    const gj_ckpt_kind *kind;
    void *handle; /* borrowed */
    char name[GJ_CKPT_NAME_MAX + 1];
} ck_entry;

struct gj_checkpoint {
    gj_object base;
    double fsync, partial;
    size_t count;
    ck_entry entry[CK_MAX_HANDLES];
    unsigned char *user;
    size_t user_size;
};

static const gj_param_desc checkpoint_params[] = {
    {"fsync", "1: fsync the file before the rename and its directory after (0: faster, not durable)",
     GJ_PARAM_INT, 0.0, 1.0, 0, 0, 1.0, offsetof(gj_checkpoint, fsync), NULL},
    {"partial", "1: a load skips the sections of handles not registered (part of a file); 0: "
                "the file must hold exactly the registered handles",
     GJ_PARAM_INT, 0.0, 1.0, 0, 0, 0.0, offsetof(gj_checkpoint, partial), NULL},
};
static const gj_param_table checkpoint_table = {
    checkpoint_params, sizeof checkpoint_params / sizeof checkpoint_params[0]};

GJ_API gj_status gj_checkpoint_create(gj_checkpoint **out)
{
    if (out == NULL) return GJ_ERR_NULL;
    *out = NULL;
    gj_checkpoint *ck = malloc(sizeof *ck);
    if (ck == NULL) return GJ_ERR_NOMEM;
    memset(ck, 0, sizeof *ck);
    gj_object_init(&ck->base, &checkpoint_table);
    *out = ck;
    return GJ_OK;
}

GJ_API void gj_checkpoint_destroy(gj_checkpoint *ck)
{
    if (ck == NULL) return;
    free(ck->user);
    free(ck);
}

GJ_DEFINE_OBJECT_API(gj_checkpoint, gj_checkpoint)

const gj_ckpt_kind *gj_checkpoint_kind(uint32_t tag)
{
    for (int k = 0; k < NKINDS; k++)
        if (kinds[k].tag == tag) return &kinds[k];
    return NULL;
}

/* The kind of a section tag: one of the library's, or one a module outside
 * this layer registered a handle of (gj_checkpoint_add_kind()); NULL for
 * the user section or an unknown tag. */
static const gj_ckpt_kind *kind_of_tag(const gj_checkpoint *ck, uint32_t tag)
{
    const gj_ckpt_kind *k = gj_checkpoint_kind(tag);
    if (k != NULL) return k;
    for (size_t e = 0; e < ck->count; e++)
        if (ck->entry[e].kind->tag == tag) return ck->entry[e].kind;
    return NULL;
}

gj_status gj_checkpoint_add_kind(gj_checkpoint *ck, const gj_ckpt_kind *kind, void *handle,
                                 const char *name)
{
    GJ_CHECK_HANDLE(ck);
    if (handle == NULL)
        return gj_fail(&ck->base, GJ_ERR_NULL, "the %s handle must not be NULL", kind->name);
    if (name == NULL) name = "";
    size_t len = strlen(name);
    if (len > GJ_CKPT_NAME_MAX)
        return gj_fail(&ck->base, GJ_ERR_INVALID, "name '%.32s...' is %zu bytes, longer than %d",
                       name, len, GJ_CKPT_NAME_MAX);
    for (size_t i = 0; i < ck->count; i++) {
        const ck_entry *e = &ck->entry[i];
        if (e->handle == handle)
            return gj_fail(&ck->base, GJ_ERR_STATE, "this handle is already registered as %s '%s'",
                           e->kind->name, e->name);
        if (e->kind == kind && strcmp(e->name, name) == 0)
            return gj_fail(&ck->base, GJ_ERR_STATE,
                           "a %s named '%s' is already registered: give each a distinct name",
                           kind->name, name);
    }
    if (ck->count == CK_MAX_HANDLES)
        return gj_fail(&ck->base, GJ_ERR_SIZE, "at most %d handles can be registered",
                       CK_MAX_HANDLES);
    ck_entry *e = &ck->entry[ck->count++];
    e->kind = kind;
    e->handle = handle;
    memcpy(e->name, name, len + 1);
    return GJ_OK;
}

GJ_API gj_status gj_checkpoint_add_grains(gj_checkpoint *ck, gj_grains *grains, const char *name)
{
    return gj_checkpoint_add_kind(ck, &kinds[K_GRAINS], grains, name);
}

GJ_API gj_status gj_checkpoint_add_stepper(gj_checkpoint *ck, gj_stepper *stepper,
                                           const char *name)
{
    return gj_checkpoint_add_kind(ck, &kinds[K_STEPPER], stepper, name);
}

GJ_API gj_status gj_checkpoint_add_target(gj_checkpoint *ck, gj_target *target, const char *name)
{
    return gj_checkpoint_add_kind(ck, &kinds[K_TARGET], target, name);
}

GJ_API gj_status gj_checkpoint_add_boundary(gj_checkpoint *ck, gj_boundary *boundary,
                                            const char *name)
{
    return gj_checkpoint_add_kind(ck, &kinds[K_BOUNDARY], boundary, name);
}

GJ_API gj_status gj_checkpoint_add_jet(gj_checkpoint *ck, gj_jet *jet, const char *name)
{
    return gj_checkpoint_add_kind(ck, &kinds[K_JET], jet, name);
}

GJ_API gj_status gj_checkpoint_add_field(gj_checkpoint *ck, gj_field *field, const char *name)
{
    return gj_checkpoint_add_kind(ck, &kinds[K_FIELD], field, name);
}

GJ_API gj_status gj_checkpoint_add_corr(gj_checkpoint *ck, gj_corr *corr, const char *name)
{
    return gj_checkpoint_add_kind(ck, &kinds[K_CORR], corr, name);
}

GJ_API gj_status gj_checkpoint_add_bhist(gj_checkpoint *ck, gj_bhist *bhist, const char *name)
{
    return gj_checkpoint_add_kind(ck, &kinds[K_BHIST], bhist, name);
}

GJ_API gj_status gj_checkpoint_add_cone(gj_checkpoint *ck, gj_cone *cone, const char *name)
{
    return gj_checkpoint_add_kind(ck, &kinds[K_CONE], cone, name);
}

GJ_API gj_status gj_checkpoint_add_pvd(gj_checkpoint *ck, gj_pvd *pvd, const char *name)
{
    return gj_checkpoint_add_kind(ck, &kinds[K_PVD], pvd, name);
}

GJ_API gj_status gj_checkpoint_clear(gj_checkpoint *ck)
{
    GJ_CHECK_HANDLE(ck);
    ck->count = 0;
    return GJ_OK;
}

GJ_API gj_status gj_checkpoint_count(const gj_checkpoint *ck, size_t *count)
{
    GJ_OUT_ZERO(count);
    GJ_CHECK_HANDLE(ck);
    GJ_CHECK_PTR(&ck->base, count);
    *count = ck->count;
    return GJ_OK;
}

GJ_API gj_status gj_checkpoint_set_user_data(gj_checkpoint *ck, const void *data, size_t size)
{
    GJ_CHECK_HANDLE(ck);
    unsigned char *copy = NULL;
    if (size > 0) {
        GJ_CHECK_PTR(&ck->base, data);
        copy = malloc(size);
        if (copy == NULL)
            return gj_fail(&ck->base, GJ_ERR_NOMEM, "out of memory for %zu user bytes", size);
        memcpy(copy, data, size);
    }
    free(ck->user);
    ck->user = copy;
    ck->user_size = size;
    return GJ_OK;
}

GJ_API gj_status gj_checkpoint_user_size(const gj_checkpoint *ck, size_t *size)
{
    GJ_OUT_ZERO(size);
    GJ_CHECK_HANDLE(ck);
    GJ_CHECK_PTR(&ck->base, size);
    *size = ck->user_size;
    return GJ_OK;
}

GJ_API gj_status gj_checkpoint_user_data(const gj_checkpoint *ck, void *buf, size_t size)
{
    GJ_CHECK_HANDLE(ck);
    if (size < ck->user_size)
        return gj_fail(&ck->base, GJ_ERR_SIZE, "a buffer of %zu bytes is too small for %zu user bytes",
                       size, ck->user_size);
    if (ck->user_size == 0) return GJ_OK;
    GJ_CHECK_PTR(&ck->base, buf);
    memcpy(buf, ck->user, ck->user_size);
    return GJ_OK;
}

/* ---- Building the file --------------------------------------------------- */

/* Starts a section; returns the offset of its body-length field. */
static size_t section_begin(gj_ckw *w, uint32_t tag, uint32_t version, const char *name)
{
    size_t len = strlen(name);
    unsigned char *h = gj_ckw_reserve(w, GJ_CKPT_SECTION_HEADER_SIZE);
    size_t at = w->len - 8;
    if (h != NULL) {
        gj_put_u32(h, tag);
        gj_put_u32(h + 4, version);
        gj_put_u32(h + 8, (uint32_t)len);
        gj_put_u32(h + 12, 0);
        gj_put_u64(h + 16, 0); /* patched by section_end */
    }
    gj_ckw_bytes(w, name, len);
    return at;
}

static void section_end(gj_ckw *w, size_t at, const char *name)
{
    if (w->nomem || w->error != NULL) return;
    gj_put_u64(w->buf + at, (uint64_t)(w->len - at - 8 - strlen(name)));
}

gj_status gj_checkpoint_build(const gj_checkpoint *ck, gj_ckw *w)
{
    gj_ckw_init(w);
    unsigned char *h = gj_ckw_reserve(w, GJ_CKPT_HEADER_SIZE);
    if (h != NULL) memset(h, 0, GJ_CKPT_HEADER_SIZE);
    uint64_t sections = 0;
    for (size_t i = 0; i < ck->count; i++) {
        const ck_entry *e = &ck->entry[i];
        const gj_ckpt_kind *k = e->kind;
        size_t at = section_begin(w, k->tag, k->version, e->name);
        k->save(e->handle, w);
        section_end(w, at, e->name);
        sections++;
    }
    if (ck->user_size > 0) {
        size_t at = section_begin(w, GJ_CKPT_USER, 1, "");
        gj_ckw_u64(w, ck->user_size);
        gj_ckw_bytes(w, ck->user, ck->user_size);
        section_end(w, at, "");
        sections++;
    }
    unsigned char *trailer = gj_ckw_reserve(w, GJ_CKPT_TRAILER_SIZE);
    if (w->error != NULL) {
        gj_status st = gj_fail(&ck->base, GJ_ERR_STATE, "cannot save: %s", w->error);
        gj_ckw_free(w);
        return st;
    }
    if (trailer == NULL) {
        gj_status st = gj_fail(&ck->base, GJ_ERR_NOMEM,
                               "out of memory building a checkpoint of %zu handles (%zu bytes so far)",
                               ck->count, w->len);
        gj_ckw_free(w);
        return st;
    }
    h = w->buf;
    memcpy(h, GJ_CKPT_MAGIC, GJ_CKPT_MAGIC_SIZE);
    gj_put_u32(h + 8, GJ_CKPT_VERSION);
    gj_put_u32(h + 12, 0); /* flags: none defined */
    gj_put_u64(h + 16, (uint64_t)(w->len - GJ_CKPT_HEADER_SIZE - GJ_CKPT_TRAILER_SIZE));
    gj_put_u64(h + 24, sections);
    gj_put_u32(h + 32, (uint32_t)gj_version_number()); /* informative only */
    gj_put_u32(h + 36, 0);
    gj_crc64 crc;
    gj_crc64_init(&crc);
    gj_crc64_update(&crc, w->buf, w->len - GJ_CKPT_TRAILER_SIZE);
    gj_put_u64(trailer, gj_crc64_final(&crc));
    return GJ_OK;
}

/* ---- Saving -------------------------------------------------------------- */

GJ_API gj_status gj_checkpoint_save(const gj_checkpoint *ck, const char *path)
{
    GJ_CHECK_HANDLE(ck);
    GJ_CHECK_PTR(&ck->base, path);
    if (path[0] == '\0') return gj_fail(&ck->base, GJ_ERR_INVALID, "path must not be empty");
    gj_ckw w;
    gj_status st = gj_checkpoint_build(ck, &w);
    if (st != GJ_OK) return st;
    gj_afile out;
    st = gj_afile_open(&out, &ck->base, path);
    if (st == GJ_OK) {
        gj_afile_write(&out, w.buf, w.len);
        st = gj_afile_commit(&out, ck->fsync != 0.0);
    }
    gj_ckw_free(&w);
    if (st == GJ_OK) gj_afile_remove_stale_of(path); /* a crashed save's temporaries */
    return st;
}

static gj_status io_fail(gj_checkpoint *ck, const char *what, const char *path, int err)
{
    char text[96];
    return gj_fail(&ck->base, GJ_ERR_IO, "%s '%s': %s", what, path,
                   gj_afile_reason(err, text, sizeof text));
}

/* ---- Loading ------------------------------------------------------------- */

typedef struct {
    uint32_t tag, version;
    const gj_ckpt_kind *kind; /* NULL: the user section */
    char name[GJ_CKPT_NAME_MAX + 1];
    const unsigned char *body;
    size_t size;
    size_t entry;            /* the registered handle it loads into */
} ck_section;

/* Checks the header of a file of `size` bytes (at least the first
 * GJ_CKPT_HEADER_SIZE of them in `h`, or fewer if the file is shorter). */
static gj_status check_header(gj_checkpoint *ck, const char *origin, const unsigned char *h,
                              size_t size, uint64_t *nsections)
{
    if (size < GJ_CKPT_MAGIC_SIZE || memcmp(h, GJ_CKPT_MAGIC, GJ_CKPT_MAGIC_SIZE) != 0)
        return gj_fail(&ck->base, GJ_ERR_PARSE,
                       "%s is not a libgranjet checkpoint (its first 8 bytes are not the magic "
                       "number)",
                       origin);
    const size_t least = GJ_CKPT_HEADER_SIZE + GJ_CKPT_TRAILER_SIZE;
    if (size < least)
        return gj_fail(&ck->base, GJ_ERR_PARSE,
                       "%s is truncated: %zu bytes, a checkpoint has at least %zu", origin, size,
                       least);
    uint32_t version = gj_get_u32(h + 8), flags = gj_get_u32(h + 12);
    if (version == 0 || version > GJ_CKPT_VERSION)
        return gj_fail(&ck->base, GJ_ERR_PARSE,
                       "%s has format version %u; this library reads version %u%s", origin,
                       (unsigned)version, (unsigned)GJ_CKPT_VERSION,
                       version > GJ_CKPT_VERSION ? " (written by a newer library?)" : "");
    if (flags != 0)
        return gj_fail(&ck->base, GJ_ERR_PARSE, "%s has unknown header flags 0x%x", origin,
                       (unsigned)flags);
    uint64_t payload = gj_get_u64(h + 16);
    if (payload != size - least)
        return gj_fail(&ck->base, GJ_ERR_PARSE,
                       "%s is %s: the header says %llu bytes of sections, the file has %zu",
                       origin, payload > size - least ? "truncated" : "longer than its header says",
                       (unsigned long long)payload, size - least);
    *nsections = gj_get_u64(h + 24);
    if (gj_get_u32(h + 36) != 0)
        return gj_fail(&ck->base, GJ_ERR_PARSE, "%s: reserved header bytes are not zero", origin);
    return GJ_OK;
}

/* A section of `type` named `name` that no registered handle takes. */
static gj_status unregistered(gj_checkpoint *ck, const char *origin, const char *type,
                              const char *name)
{
    return gj_fail(&ck->base, GJ_ERR_STATE,
                   "%s holds %s %s named '%s', but no such handle is registered "
                   "(gj_checkpoint_add_%s)",
                   origin, strchr("aeiou", type[0]) ? "an" : "a", type, name, type);
}

/* Splits the payload into sections (framing only; bodies are parsed later). */
static gj_status split(gj_checkpoint *ck, const char *origin, const unsigned char *data,
                       size_t size, ck_section *sec, size_t nsec)
{
    size_t pos = GJ_CKPT_HEADER_SIZE;
    const size_t end = size - GJ_CKPT_TRAILER_SIZE;
    for (size_t i = 0; i < nsec; i++) {
        ck_section *s = &sec[i];
        if (end - pos < GJ_CKPT_SECTION_HEADER_SIZE)
            return gj_fail(&ck->base, GJ_ERR_PARSE,
                           "%s: section %zu of %zu: its header needs %d bytes at offset %zu, %zu "
                           "left",
                           origin, i, nsec, GJ_CKPT_SECTION_HEADER_SIZE, pos, end - pos);
        const unsigned char *h = data + pos;
        s->tag = gj_get_u32(h);
        s->version = gj_get_u32(h + 4);
        uint32_t nlen = gj_get_u32(h + 8), reserved = gj_get_u32(h + 12);
        uint64_t blen = gj_get_u64(h + 16);
        pos += GJ_CKPT_SECTION_HEADER_SIZE;
        if (reserved != 0)
            return gj_fail(&ck->base, GJ_ERR_PARSE,
                           "%s: section %zu at offset %zu: reserved bytes are not zero", origin, i,
                           pos - GJ_CKPT_SECTION_HEADER_SIZE);
        if (nlen > GJ_CKPT_NAME_MAX || nlen > end - pos)
            return gj_fail(&ck->base, GJ_ERR_PARSE,
                           "%s: section %zu at offset %zu: name length %u is over %d or past the "
                           "end",
                           origin, i, pos - GJ_CKPT_SECTION_HEADER_SIZE, (unsigned)nlen,
                           GJ_CKPT_NAME_MAX);
        memcpy(s->name, data + pos, nlen);
        s->name[nlen] = '\0';
        pos += nlen;
        if (strlen(s->name) != nlen)
            return gj_fail(&ck->base, GJ_ERR_PARSE, "%s: section %zu: its name holds a NUL byte",
                           origin, i);
        if (blen > end - pos)
            return gj_fail(&ck->base, GJ_ERR_PARSE,
                           "%s: section %zu ('%s'): body of %llu bytes at offset %zu, only %zu "
                           "left",
                           origin, i, s->name, (unsigned long long)blen, pos, end - pos);
        s->body = data + pos;
        s->size = (size_t)blen;
        pos += s->size;
        s->kind = kind_of_tag(ck, s->tag);
        s->entry = 0;
        const char *label = s->kind != NULL ? s->kind->name : "user";
        uint32_t known = s->kind != NULL ? s->kind->version : 1;
        if (s->kind == NULL && s->tag != GJ_CKPT_USER && ck->partial != 0.0) {
            s->entry = SIZE_MAX; /* a kind nothing is registered for: skipped */
            continue;
        }
        /* a section of a later layer's type (the experiment's) that nothing
         * registered: the file holds other handles, as in match() */
        const char *type = gj_ckpt_tag_name(s->tag);
        if (s->kind == NULL && s->tag != GJ_CKPT_USER && type != NULL)
            return unregistered(ck, origin, type, s->name);
        if (s->kind == NULL && s->tag != GJ_CKPT_USER)
            return gj_fail(&ck->base, GJ_ERR_PARSE,
                           "%s: section %zu ('%s') has unknown type %u (written by a newer "
                           "library?)",
                           origin, i, s->name, (unsigned)s->tag);
        if (s->version == 0 || s->version > known)
            return gj_fail(&ck->base, GJ_ERR_PARSE,
                           "%s: section %zu (%s '%s') has version %u; this library reads version "
                           "%u",
                           origin, i, label, s->name, (unsigned)s->version, (unsigned)known);
        if (s->kind == NULL && nlen != 0)
            return gj_fail(&ck->base, GJ_ERR_PARSE, "%s: the user section has a name ('%s')",
                           origin, s->name);
        for (size_t j = 0; j < i; j++)
            if (sec[j].tag == s->tag && strcmp(sec[j].name, s->name) == 0)
                return gj_fail(&ck->base, GJ_ERR_PARSE, "%s: two sections hold %s '%s'", origin,
                               label, s->name);
    }
    if (pos != end)
        return gj_fail(&ck->base, GJ_ERR_PARSE,
                       "%s: %zu bytes after the last of its %zu sections", origin, end - pos, nsec);
    return GJ_OK;
}

/* The registered handles must be exactly the kinds and names of the
 * file's sections. */
static gj_status match(gj_checkpoint *ck, const char *origin, ck_section *sec, size_t nsec)
{
    size_t matched = 0;
    for (size_t i = 0; i < nsec; i++) {
        if (sec[i].kind == NULL) continue;
        size_t e = 0;
        while (e < ck->count &&
               !(ck->entry[e].kind == sec[i].kind && strcmp(ck->entry[e].name, sec[i].name) == 0))
            e++;
        if (e == ck->count && ck->partial != 0.0) {
            sec[i].entry = SIZE_MAX; /* not loaded */
            continue;
        }
        if (e == ck->count) return unregistered(ck, origin, sec[i].kind->name, sec[i].name);
        sec[i].entry = e;
        matched++;
    }
    if (matched == ck->count) return GJ_OK;
    for (size_t e = 0; e < ck->count; e++) {
        size_t i = 0;
        while (i < nsec && !(sec[i].kind != NULL && sec[i].entry == e)) i++;
        if (i == nsec)
            return gj_fail(&ck->base, GJ_ERR_STATE,
                           "the registered %s '%s' is not in %s: the file holds another set of "
                           "handles",
                           ck->entry[e].kind->name, ck->entry[e].name, origin);
    }
    return GJ_OK; /* not reached: the counts differ only if some entry is unmatched */
}

gj_status gj_checkpoint_load_buffer(gj_checkpoint *ck, const void *buffer, size_t size,
                                    const char *origin)
{
    const unsigned char *data = buffer;
    uint64_t n64;
    gj_status st = check_header(ck, origin, data, size, &n64);
    if (st != GJ_OK) return st;
    gj_crc64 crc;
    gj_crc64_init(&crc);
    gj_crc64_update(&crc, data, size - GJ_CKPT_TRAILER_SIZE);
    uint64_t stored = gj_get_u64(data + size - GJ_CKPT_TRAILER_SIZE), computed = gj_crc64_final(&crc);
    if (stored != computed)
        return gj_fail(&ck->base, GJ_ERR_PARSE,
                       "%s is corrupted: its CRC-64 is 0x%016llx, the bytes give 0x%016llx", origin,
                       (unsigned long long)stored, (unsigned long long)computed);
    const size_t payload = size - GJ_CKPT_HEADER_SIZE - GJ_CKPT_TRAILER_SIZE;
    if (n64 > payload / GJ_CKPT_SECTION_HEADER_SIZE)
        return gj_fail(&ck->base, GJ_ERR_PARSE,
                       "%s: %llu sections cannot fit in %zu bytes", origin,
                       (unsigned long long)n64, payload);
    const size_t nsec = (size_t)n64;
    ck_section *sec = malloc((nsec ? nsec : 1) * sizeof *sec);
    void **staged = calloc(ck->count ? ck->count : 1, sizeof *staged);
    unsigned char *user = NULL;
    size_t user_size = 0;
    if (sec == NULL || staged == NULL) {
        st = gj_fail(&ck->base, GJ_ERR_NOMEM, "out of memory reading %s", origin);
        goto out;
    }
    st = split(ck, origin, data, size, sec, nsec);
    if (st == GJ_OK) st = match(ck, origin, sec, nsec);
    for (size_t i = 0; i < nsec && st == GJ_OK; i++) {
        const ck_section *s = &sec[i];
        char where[200];
        gj_ckr r = {s->body, s->size, 0, where, ck->base.errmsg, sizeof ck->base.errmsg, s->version};
        if (s->entry == SIZE_MAX) continue; /* partial: no handle for it */
        if (s->kind == NULL) {
            snprintf(where, sizeof where, "%.100s: the user section", origin);
            size_t n;
            st = gj_ckr_count(&r, "user bytes", 1, &n);
            if (st == GJ_OK && n > 0) {
                user = malloc(n);
                if (user == NULL) st = gj_ckr_nomem(&r, "the user bytes");
            }
            if (st == GJ_OK && n > 0) {
                memcpy(user, r.p + r.pos, n);
                r.pos += n;
                user_size = n;
            }
            if (st == GJ_OK) st = gj_ckr_end(&r);
            continue;
        }
        snprintf(where, sizeof where, "%.100s: %s '%s'", origin, s->kind->name, s->name);
        st = s->kind->load(&r, &staged[s->entry]);
    }
    if (st != GJ_OK) goto out;
    /* Everything is valid: commit. Nothing below can fail. */
    for (size_t e = 0; e < ck->count; e++) {
        const gj_ckpt_kind *k = ck->entry[e].kind;
        k->swap(ck->entry[e].handle, staged[e]);
        k->destroy(staged[e]); /* now holds the old state */
        staged[e] = NULL;
    }
    free(ck->user);
    ck->user = user;
    ck->user_size = user_size;
    user = NULL;
out:
    if (staged != NULL)
        for (size_t e = 0; e < ck->count; e++)
            if (staged[e] != NULL) ck->entry[e].kind->destroy(staged[e]);
    free(staged);
    free(sec);
    free(user);
    return st;
}

static int read_all(int fd, unsigned char *p, size_t n, size_t *got)
{
    *got = 0;
    while (n > 0) {
        ssize_t k = read(fd, p, n);
        if (k < 0) {
            if (errno == EINTR) continue;
            return -1;
        }
        if (k == 0) return 0; /* end of file: the caller compares the count */
        p += k;
        n -= (size_t)k;
        *got += (size_t)k;
    }
    return 0;
}

GJ_API gj_status gj_checkpoint_load(gj_checkpoint *ck, const char *path)
{
    GJ_CHECK_HANDLE(ck);
    GJ_CHECK_PTR(&ck->base, path);
    int fd = open(path, O_RDONLY | O_CLOEXEC);
    if (fd < 0) return io_fail(ck, "cannot open", path, errno);
    struct stat sb;
    if (fstat(fd, &sb) != 0) {
        int err = errno;
        close(fd);
        return io_fail(ck, "cannot stat", path, err);
    }
    if (!S_ISREG(sb.st_mode)) {
        close(fd);
        return gj_fail(&ck->base, GJ_ERR_IO, "'%s' is not a regular file", path);
    }
    if ((uintmax_t)sb.st_size > SIZE_MAX) {
        close(fd);
        return gj_fail(&ck->base, GJ_ERR_NOMEM, "'%s' is larger than this machine can hold", path);
    }
    char origin[140];
    snprintf(origin, sizeof origin, "'%.120s'", path);
    /* The header first: a file that is no checkpoint is refused before its
     * size is allocated. */
    const size_t size = (size_t)sb.st_size;
    unsigned char head[GJ_CKPT_HEADER_SIZE];
    size_t got;
    size_t first = size < sizeof head ? size : sizeof head;
    gj_status st = GJ_OK;
    uint64_t nsec;
    if (read_all(fd, head, first, &got) != 0) st = io_fail(ck, "cannot read", path, errno);
    else if (got != first) st = gj_fail(&ck->base, GJ_ERR_IO, "'%s' shrank while being read", path);
    else st = check_header(ck, origin, head, size, &nsec);
    unsigned char *data = NULL;
    if (st == GJ_OK) {
        data = malloc(size);
        if (data == NULL)
            st = gj_fail(&ck->base, GJ_ERR_NOMEM, "out of memory for the %zu bytes of %s", size,
                         origin);
    }
    if (st == GJ_OK) {
        memcpy(data, head, first);
        if (read_all(fd, data + first, size - first, &got) != 0)
            st = io_fail(ck, "cannot read", path, errno);
        else if (got != size - first)
            st = gj_fail(&ck->base, GJ_ERR_IO, "'%s' shrank while being read", path);
    }
    close(fd);
    if (st == GJ_OK) st = gj_checkpoint_load_buffer(ck, data, size, origin);
    free(data);
    return st;
}
