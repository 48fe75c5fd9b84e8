/* VTK XML output: grains as PolyData (.vtp), fields as ImageData (.vti),
 * time series as a ParaView collection (.pvd). Definitions:
 * include/granjet/vtk.h, doc/output.md. Reads the grains through the private
 * layout (never writes them) and the fields through the public API.
 *
 * Every file is written to a temporary name beside the target and renamed
 * into place only when it is complete: a failure or a crash never leaves a
 * truncated file under the final name. */
#include "granjet/vtk.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "io/atomic_file.h"
#include "io/ckpt_sections.h"
#include "base/grow.h"
#include "engine/grains_internal.h"
#include "base/object.h"

/* ---- Host checks ---------------------------------------------------------- */

/* The byte order the binary files declare, or NULL when the host's doubles
 * are not IEEE 754 binary64 stored in the same byte order as its integers
 * (VTK's readers assume both). */
static const char *host_byte_order(void)
{
    const uint64_t probe = UINT64_C(0x0102030405060708);
    unsigned char b[8];
    memcpy(b, &probe, sizeof b);
    int little = 1, big = 1;
    for (int k = 0; k < 8; k++) {
        little &= b[k] == 8 - k;
        big &= b[k] == k + 1;
    }
    if (!little && !big) return NULL;
    if (sizeof(double) != 8 || sizeof(uint32_t) != 4) return NULL;
    /* -2.5 = -1.01b x 2^1: sign 1, exponent 1024, fraction 0100...0 */
    const double d = -2.5;
    uint64_t bits;
    memcpy(&bits, &d, sizeof bits);
    if (bits != UINT64_C(0xC004000000000000)) return NULL;
    return little ? "LittleEndian" : "BigEndian";
}

/* This thread in the C numeric locale (object.h), or GJ_ERR_NOMEM on obj. */
static gj_status c_numeric_enter(gj_object *obj, gj_c_numeric *s)
{
    if (gj_c_numeric_enter(s) == 0) return GJ_OK;
    return gj_fail(obj, GJ_ERR_NOMEM, "out of memory creating the C locale for numbers");
}

/* The shortest of 15, 16 or 17 significant digits that reads back to the
 * same double (17 always does), or nan / inf / -inf. Needs the C numeric
 * locale. Returns the length written into buf[32]. */
static int fmt_double(char *buf, double v)
{
    if (isnan(v)) return snprintf(buf, 32, "nan");
    if (isinf(v)) return snprintf(buf, 32, v > 0 ? "inf" : "-inf");
    int n = 0;
    for (int prec = 15; prec <= 17; prec++) {
        n = snprintf(buf, 32, "%.*g", prec, v);
        if (prec == 17 || strtod(buf, NULL) == v) break;
    }
    return n;
}

/* Checks the path arguments shared by every writer. */
static gj_status check_path(gj_object *obj, const char *path)
{
    GJ_CHECK_PTR(obj, path);
    if (path[0] == '\0') return gj_fail(obj, GJ_ERR_INVALID, "path must not be empty");
    return GJ_OK;
}

/* ---- The writer handle ---------------------------------------------------------- */

/* Tuples staged per write in the handle's buffer: 3 doubles each. */
enum { CHUNK = 2048 };
/* Base64 text staged before each write: a multiple of 4 (whole quads). */
enum { B64_TEXT = 16384 };

struct gj_vtk {
    gj_object base;
    double encoding, fsync;
    union {
        double d[3 * CHUNK];
        int64_t i64[3 * CHUNK];
        char text[3 * CHUNK * sizeof(double)];
    } buf;
    char b64[B64_TEXT]; /* base64: the encoded text, apart from buf (which
                           stages the bytes being encoded) */
};

static const char *const vtk_encodings[] = {"binary", "ascii", "base64", NULL};

static const gj_param_desc vtk_params[] = {
    {"encoding",
     "binary: appended raw, bit-exact; ascii: numbers as decimal text; base64: inline "
     "base64, bit-exact, plain XML text",
     GJ_PARAM_CHOICE, 0.0, 2.0, 0, 0, GJ_VTK_BASE64, offsetof(gj_vtk, encoding), vtk_encodings},
    {"fsync", "1: force each file to the disc (fsync) before renaming it into place",
     GJ_PARAM_INT, 0.0, 1.0, 0, 0, 0.0, offsetof(gj_vtk, fsync), NULL},
};
static const gj_param_table vtk_table = {vtk_params, sizeof vtk_params / sizeof vtk_params[0]};

GJ_API gj_status gj_vtk_create(gj_vtk **out)
{
    if (out == NULL) return GJ_ERR_NULL;
    *out = NULL;
    gj_vtk *h = malloc(sizeof *h);
    if (h == NULL) return GJ_ERR_NOMEM;
    memset(h, 0, sizeof *h);
    gj_object_init(&h->base, &vtk_table);
    *out = h;
    return GJ_OK;
}

GJ_API void gj_vtk_destroy(gj_vtk *vtk)
{
    free(vtk);
}

GJ_DEFINE_OBJECT_API(gj_vtk, gj_vtk)

/* ---- Arrays ----------------------------------------------------------------- */

typedef enum {
    SRC_F64,   /* a[i] */
    SRC_VEC2,  /* (a[i], b[i], 0) */
    SRC_U32,   /* u32[i] */
    SRC_U64,   /* u64[i] */
    SRC_SEQ,   /* seq0 + i, as Int64 */
    SRC_FIELD, /* gj_field_result(name) */
    SRC_FIELD_VELOCITY /* (vx, vy, 0) from gj_field_result */
} src_kind;

typedef struct {
    const char *name, *type;
    int ncomp;
    size_t n; /* tuples */
    src_kind kind;
    const double *a, *b;
    const uint32_t *u32;
    const uint64_t *u64;
    int64_t seq0;
    int field_data; /* 1: write NumberOfTuples (arrays of <FieldData>) */
} array_spec;

static size_t elem_size(const array_spec *s)
{
    return s->kind == SRC_U32 ? 4 : 8;
}

/* Bytes of the array's values in the appended block. */
static size_t array_bytes(const array_spec *s)
{
    return s->n * (size_t)s->ncomp * elem_size(s);
}

typedef struct {
    gj_vtk *w;
    gj_afile *o;
    int ascii, base64;
    const gj_field *field; /* for SRC_FIELD* */
    double *fbuf;    /* 2 ncells doubles for SRC_FIELD* */
    /* base64: the 0-2 bytes not yet encoded (a quad needs 3) and the text
     * staged in w->b64 */
    unsigned char pend[3];
    size_t npend, used;
} writer;

static writer writer_make(gj_vtk *w, gj_afile *o, const gj_field *field, double *fbuf)
{
    writer wr;
    memset(&wr, 0, sizeof wr);
    wr.w = w;
    wr.o = o;
    wr.ascii = w->encoding == GJ_VTK_ASCII;
    wr.base64 = w->encoding == GJ_VTK_BASE64;
    wr.field = field;
    wr.fbuf = fbuf;
    return wr;
}

/* The data of SRC_FIELD* arrays, fetched into fbuf (the count was checked
 * by the caller, so gj_field_result cannot fail). */
static void fetch_field(writer *wr, array_spec *s)
{
    if (s->kind == SRC_FIELD) {
        gj_field_result(wr->field, s->name, s->n, wr->fbuf);
        s->a = wr->fbuf;
    } else if (s->kind == SRC_FIELD_VELOCITY) {
        gj_field_result(wr->field, "vx", s->n, wr->fbuf);
        gj_field_result(wr->field, "vy", s->n, wr->fbuf + s->n);
        s->a = wr->fbuf;
        s->b = wr->fbuf + s->n;
    }
}

/* Tuple i's component c as a double, for ascii (never used for the
 * integer kinds). */
static double value_at(const array_spec *s, size_t i, int c)
{
    if (s->kind == SRC_F64 || s->kind == SRC_FIELD) return s->a[i];
    return c == 0 ? s->a[i] : c == 1 ? s->b[i] : 0.0;
}

/* The values as text, 6 numbers per line, through the handle's buffer. */
static void write_ascii_values(writer *wr, const array_spec *s)
{
    char *text = wr->w->buf.text;
    const size_t cap = sizeof wr->w->buf.text;
    size_t used = 0, col = 0;
    for (size_t i = 0; i < s->n; i++) {
        for (int c = 0; c < s->ncomp; c++) {
            char num[32];
            int len;
            if (s->kind == SRC_U32)
                len = snprintf(num, sizeof num, "%lu", (unsigned long)s->u32[i]);
            else if (s->kind == SRC_U64)
                len = snprintf(num, sizeof num, "%llu", (unsigned long long)s->u64[i]);
            else if (s->kind == SRC_SEQ)
                len = snprintf(num, sizeof num, "%lld", (long long)(s->seq0 + (int64_t)i));
            else
                len = fmt_double(num, value_at(s, i, c));
            if (used + (size_t)len + 2 > cap) {
                gj_afile_write(wr->o, text, used);
                used = 0;
            }
            memcpy(text + used, num, (size_t)len);
            used += (size_t)len;
            text[used++] = ++col % 6 == 0 ? '\n' : ' ';
        }
    }
    if (used > 0 && text[used - 1] == ' ') text[used - 1] = '\n';
    gj_afile_write(wr->o, text, used);
}

/* ---- Base64 (RFC 4648, with padding, no line breaks) ------------------------ */

static const char b64_digits[] =
    "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

static void b64_flush(writer *wr)
{
    gj_afile_write(wr->o, wr->w->b64, wr->used);
    wr->used = 0;
}

/* Whole triplets of s (n a multiple of 3) as quads, through w->b64. */
static void b64_triplets(writer *wr, const unsigned char *s, size_t n)
{
    while (n > 0) {
        if (wr->used == B64_TEXT) b64_flush(wr);
        size_t k = (B64_TEXT - wr->used) / 4;
        if (k > n / 3) k = n / 3;
        char *q = wr->w->b64 + wr->used;
        for (size_t i = 0; i < k; i++, s += 3, q += 4) {
            const uint32_t v = (uint32_t)s[0] << 16 | (uint32_t)s[1] << 8 | s[2];
            q[0] = b64_digits[v >> 18];
            q[1] = b64_digits[(v >> 12) & 63];
            q[2] = b64_digits[(v >> 6) & 63];
            q[3] = b64_digits[v & 63];
        }
        wr->used += 4 * k;
        n -= 3 * k;
    }
}

/* Appends n bytes to the array's base64 stream: one stream per array, so
 * that bytes split between two calls still meet in one quad. */
static void b64_put(writer *wr, const void *p, size_t n)
{
    const unsigned char *s = p;
    if (n == 0) return; /* p may be NULL then (no grains) */
    if (wr->npend > 0) {
        while (wr->npend < 3 && n > 0) {
            wr->pend[wr->npend++] = *s++;
            n--;
        }
        if (wr->npend < 3) return;
        b64_triplets(wr, wr->pend, 3);
        wr->npend = 0;
    }
    const size_t whole = n - n % 3;
    b64_triplets(wr, s, whole);
    memcpy(wr->pend, s + whole, n - whole);
    wr->npend = n - whole;
}

/* Ends the array's stream: the last 1 or 2 bytes padded with '='. */
static void b64_end(writer *wr)
{
    if (wr->npend > 0) {
        unsigned char last[3] = {0, 0, 0};
        memcpy(last, wr->pend, wr->npend);
        b64_triplets(wr, last, 3);
        wr->w->b64[wr->used - 1] = '=';
        if (wr->npend == 1) wr->w->b64[wr->used - 2] = '=';
        wr->npend = 0;
    }
    b64_flush(wr);
}

/* Bytes of an array's block: raw, or into the base64 stream. */
static void put_bytes(writer *wr, const void *p, size_t n)
{
    if (wr->base64)
        b64_put(wr, p, n);
    else
        gj_afile_write(wr->o, p, n);
}

/* The values in binary: the UInt64 byte count, then the native bytes. In
 * base64 the count and the values are one stream, as VTK writes and reads
 * uncompressed data (the count is encoded apart only with a compressor). */
static void write_binary_values(writer *wr, const array_spec *s)
{
    const uint64_t bytes = (uint64_t)array_bytes(s);
    put_bytes(wr, &bytes, sizeof bytes);
    switch (s->kind) {
    case SRC_F64:
    case SRC_FIELD: put_bytes(wr, s->a, s->n * sizeof *s->a); break;
    case SRC_U32: put_bytes(wr, s->u32, s->n * sizeof *s->u32); break;
    case SRC_U64: put_bytes(wr, s->u64, s->n * sizeof *s->u64); break;
    case SRC_VEC2:
    case SRC_FIELD_VELOCITY:
        for (size_t i0 = 0; i0 < s->n; i0 += CHUNK) {
            size_t m = s->n - i0 < CHUNK ? s->n - i0 : CHUNK;
            double *d = wr->w->buf.d;
            for (size_t k = 0; k < m; k++) {
                d[3 * k] = s->a[i0 + k];
                d[3 * k + 1] = s->b[i0 + k];
                d[3 * k + 2] = 0.0;
            }
            put_bytes(wr, d, 3 * m * sizeof *d);
        }
        break;
    case SRC_SEQ:
        for (size_t i0 = 0; i0 < s->n; i0 += 3 * CHUNK) {
            size_t m = s->n - i0 < 3 * CHUNK ? s->n - i0 : 3 * CHUNK;
            int64_t *v = wr->w->buf.i64;
            for (size_t k = 0; k < m; k++) v[k] = s->seq0 + (int64_t)(i0 + k);
            put_bytes(wr, v, m * sizeof *v);
        }
        break;
    }
    if (wr->base64) b64_end(wr);
}

/* One <DataArray> element: a reference into the appended block at *offset
 * (binary), which it advances, or the values inline: as text (ascii) or as
 * one line of base64 (VTK's format="binary").
 *
 * base64 is inline, not appended: VTK's XML parser stops at <AppendedData
 * by ending the document itself, which fails under expat's reparse deferral
 * (ParaView 5.11 on Debian 12) whatever the appended data are, raw or
 * base64; a file without <AppendedData> is plain XML parsed to its end. */
static void write_array_element(writer *wr, array_spec *s, const char *indent, uint64_t *offset)
{
    gj_afile *o = wr->o;
    gj_afile_printf(o, "%s<DataArray type=\"%s\" Name=\"%s\" NumberOfComponents=\"%d\"", indent,
                 s->type, s->name, s->ncomp);
    if (s->field_data) gj_afile_printf(o, " NumberOfTuples=\"%zu\"", s->n);
    if (!wr->ascii && !wr->base64) {
        gj_afile_printf(o, " format=\"appended\" offset=\"%llu\"/>\n", (unsigned long long)*offset);
        *offset += sizeof(uint64_t) + (uint64_t)array_bytes(s);
        return;
    }
    fetch_field(wr, s);
    if (wr->base64) {
        gj_afile_printf(o, " format=\"binary\">\n%s  ", indent);
        write_binary_values(wr, s);
        gj_afile_printf(o, "\n%s</DataArray>\n", indent);
        return;
    }
    gj_afile_puts(o, " format=\"ascii\">\n");
    write_ascii_values(wr, s);
    gj_afile_printf(o, "%s</DataArray>\n", indent);
}

/* The <AppendedData> block of the binary encoding: every array, in the
 * order of their elements, with nothing between them (the offsets count on
 * that). */
static void write_appended(writer *wr, array_spec *specs, size_t n)
{
    if (wr->ascii || wr->base64) return;
    gj_afile_puts(wr->o, "  <AppendedData encoding=\"raw\">\n   _");
    for (size_t k = 0; k < n; k++) {
        fetch_field(wr, &specs[k]);
        write_binary_values(wr, &specs[k]);
    }
    gj_afile_puts(wr->o, "\n  </AppendedData>\n");
}

static void write_header(writer *wr, const char *type, const char *byte_order)
{
    gj_afile_puts(wr->o, "<?xml version=\"1.0\"?>\n");
    gj_afile_printf(wr->o, "<VTKFile type=\"%s\" version=\"1.0\" byte_order=\"%s\"%s>\n", type,
                 byte_order, wr->ascii ? "" : " header_type=\"UInt64\"");
}

/* Common entry checks of the two writers; enters the C numeric locale. */
static gj_status begin(gj_vtk *w, const void *what, const char *what_name, const char *path,
                       const char **byte_order, gj_c_numeric *loc)
{
    if (what == NULL) return gj_fail(&w->base, GJ_ERR_NULL, "%s must not be NULL", what_name);
    gj_status st = check_path(&w->base, path);
    if (st != GJ_OK) return st;
    const char *order = host_byte_order();
    if (order == NULL) {
        if (w->encoding != GJ_VTK_ASCII)
            return gj_fail(&w->base, GJ_ERR_STATE,
                           "%s VTK output needs IEEE 754 doubles in the byte order of the "
                           "host's integers, which this host does not have: set encoding ascii",
                           w->encoding == GJ_VTK_BASE64 ? "base64" : "binary");
        order = "LittleEndian"; /* ascii has no binary data: the attribute is moot */
    }
    *byte_order = order;
    return c_numeric_enter(&w->base, loc);
}

/* ---- Grains: PolyData ---------------------------------------------------------- */

GJ_API gj_status gj_vtk_write_grains(gj_vtk *vtk, const gj_grains *grains, const char *path)
{
    GJ_CHECK_HANDLE(vtk);
    const char *order;
    gj_c_numeric loc = {(locale_t)0, (locale_t)0};
    gj_status st = begin(vtk, grains, "grains", path, &order, &loc);
    if (st != GJ_OK) return st;
    gj_afile o;
    st = gj_afile_open(&o, &vtk->base, path);
    if (st != GJ_OK) {
        gj_c_numeric_leave(&loc);
        return st;
    }
    const gj_grains *g = grains;
    const size_t n = g->count;
    array_spec specs[] = {
        {"radius", "Float64", 1, n, SRC_F64, g->r, NULL, NULL, NULL, 0, 0},
        {"velocity", "Float64", 3, n, SRC_VEC2, g->vx, g->vy, NULL, NULL, 0, 0},
        {"spin", "Float64", 1, n, SRC_F64, g->w, NULL, NULL, NULL, 0, 0},
        {"mass", "Float64", 1, n, SRC_F64, g->m, NULL, NULL, NULL, 0, 0},
        {"flags", "UInt32", 1, n, SRC_U32, NULL, NULL, g->flags, NULL, 0, 0},
        {"id", "UInt64", 1, n, SRC_U64, NULL, NULL, NULL, g->id, 0, 0},
        {"Points", "Float64", 3, n, SRC_VEC2, g->x, g->y, NULL, NULL, 0, 0},
        {"connectivity", "Int64", 1, n, SRC_SEQ, NULL, NULL, NULL, NULL, 0, 0},
        {"offsets", "Int64", 1, n, SRC_SEQ, NULL, NULL, NULL, NULL, 1, 0},
    };
    const size_t nspecs = sizeof specs / sizeof specs[0];
    writer wr = writer_make(vtk, &o, NULL, NULL);
    uint64_t offset = 0;
    write_header(&wr, "PolyData", order);
    gj_afile_puts(&o, "  <PolyData>\n");
    gj_afile_printf(&o,
                 "    <Piece NumberOfPoints=\"%zu\" NumberOfVerts=\"%zu\" NumberOfLines=\"0\" "
                 "NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n",
                 n, n);
    gj_afile_puts(&o, "      <PointData Scalars=\"radius\" Vectors=\"velocity\">\n");
    for (size_t k = 0; k < 6; k++) write_array_element(&wr, &specs[k], "        ", &offset);
    gj_afile_puts(&o, "      </PointData>\n      <Points>\n");
    write_array_element(&wr, &specs[6], "        ", &offset);
    gj_afile_puts(&o, "      </Points>\n      <Verts>\n");
    for (size_t k = 7; k < 9; k++) write_array_element(&wr, &specs[k], "        ", &offset);
    gj_afile_puts(&o, "      </Verts>\n    </Piece>\n  </PolyData>\n");
    write_appended(&wr, specs, nspecs);
    gj_afile_puts(&o, "</VTKFile>\n");
    gj_c_numeric_leave(&loc);
    return gj_afile_commit(&o, vtk->fsync != 0.0);
}

/* ---- Fields: ImageData ---------------------------------------------------------- */

GJ_API gj_status gj_vtk_write_field(gj_vtk *vtk, const gj_field *field, const char *path)
{
    GJ_CHECK_HANDLE(vtk);
    if (field == NULL) return gj_fail(&vtk->base, GJ_ERR_NULL, "field must not be NULL");
    gj_status st = check_path(&vtk->base, path);
    if (st != GJ_OK) return st;
    size_t frames = 0;
    gj_field_frame_count(field, &frames);
    if (frames == 0)
        return gj_fail(&vtk->base, GJ_ERR_STATE,
                       "the field holds no frame yet (gj_field_accumulate()): nothing to write");
    /* The geometry is frozen while frames are held and was checked by the
     * first frame; read it back by name. */
    double x0, x1, y0, y1, nxd, nyd;
    gj_field_get(field, "x_min", &x0);
    gj_field_get(field, "x_max", &x1);
    gj_field_get(field, "y_min", &y0);
    gj_field_get(field, "y_max", &y1);
    gj_field_get(field, "nx", &nxd);
    gj_field_get(field, "ny", &nyd);
    const size_t nx = (size_t)nxd, ny = (size_t)nyd, ncells = nx * ny;
    const char *order;
    gj_c_numeric loc = {(locale_t)0, (locale_t)0};
    st = begin(vtk, field, "field", path, &order, &loc);
    if (st != GJ_OK) return st;
    double *fbuf = malloc(2 * ncells * sizeof *fbuf); /* ncells <= GJ_FIELD_MAX_CELLS */
    if (fbuf == NULL) {
        gj_c_numeric_leave(&loc);
        return gj_fail(&vtk->base, GJ_ERR_NOMEM,
                       "out of memory for 2 x %zu doubles of field values", ncells);
    }
    gj_afile o;
    st = gj_afile_open(&o, &vtk->base, path);
    if (st != GJ_OK) {
        free(fbuf);
        gj_c_numeric_leave(&loc);
        return st;
    }
    const uint64_t nframes = (uint64_t)frames;
    array_spec specs[] = {
        {"frames", "UInt64", 1, 1, SRC_U64, NULL, NULL, NULL, &nframes, 0, 1},
        {"velocity", "Float64", 3, ncells, SRC_FIELD_VELOCITY, NULL, NULL, NULL, NULL, 0, 0},
        {"speed_l1", "Float64", 1, ncells, SRC_FIELD, NULL, NULL, NULL, NULL, 0, 0},
        {"grain_speed_l1", "Float64", 1, ncells, SRC_FIELD, NULL, NULL, NULL, NULL, 0, 0},
        {"phi", "Float64", 1, ncells, SRC_FIELD, NULL, NULL, NULL, NULL, 0, 0},
        {"samples", "Float64", 1, ncells, SRC_FIELD, NULL, NULL, NULL, NULL, 0, 0},
    };
    const size_t nspecs = sizeof specs / sizeof specs[0];
    writer wr = writer_make(vtk, &o, field, fbuf);
    uint64_t offset = 0;
    char ox[32], oy[32], dx[32], dy[32];
    fmt_double(ox, x0);
    fmt_double(oy, y0);
    fmt_double(dx, (x1 - x0) / nxd); /* the cell size exactly as gj_field computes it */
    fmt_double(dy, (y1 - y0) / nyd);
    write_header(&wr, "ImageData", order);
    gj_afile_printf(&o, "  <ImageData WholeExtent=\"0 %zu 0 %zu 0 0\" Origin=\"%s %s 0\" "
                     "Spacing=\"%s %s 1\">\n",
                 nx, ny, ox, oy, dx, dy);
    gj_afile_puts(&o, "    <FieldData>\n");
    write_array_element(&wr, &specs[0], "      ", &offset);
    gj_afile_puts(&o, "    </FieldData>\n");
    gj_afile_printf(&o, "    <Piece Extent=\"0 %zu 0 %zu 0 0\">\n", nx, ny);
    gj_afile_puts(&o, "      <CellData Scalars=\"phi\" Vectors=\"velocity\">\n");
    for (size_t k = 1; k < nspecs; k++) write_array_element(&wr, &specs[k], "        ", &offset);
    gj_afile_puts(&o, "      </CellData>\n    </Piece>\n  </ImageData>\n");
    write_appended(&wr, specs, nspecs);
    gj_afile_puts(&o, "</VTKFile>\n");
    gj_c_numeric_leave(&loc);
    st = gj_afile_commit(&o, vtk->fsync != 0.0);
    free(fbuf);
    return st;
}

/* ---- Collections: .pvd ---------------------------------------------------------- */

struct gj_pvd {
    gj_object base;
    double fsync;
    char *path;        /* NULL: no collection open */
    char *text;        /* the <DataSet> lines, len bytes (not NUL-terminated) */
    size_t len, cap;
    size_t count;
    /* the entries as given, for the checkpoint: count times, and the files
     * one after another, each with its NUL */
    double *times;
    size_t times_cap;
    char *files;
    size_t files_len, files_cap;
};

static const gj_param_desc pvd_params[] = {
    {"fsync", "1: force the .pvd to the disc (fsync) before renaming it into place",
     GJ_PARAM_INT, 0.0, 1.0, 0, 0, 0.0, offsetof(gj_pvd, fsync), NULL},
};
static const gj_param_table pvd_table = {pvd_params, sizeof pvd_params / sizeof pvd_params[0]};

GJ_API gj_status gj_pvd_create(gj_pvd **out)
{
    if (out == NULL) return GJ_ERR_NULL;
    *out = NULL;
    gj_pvd *h = malloc(sizeof *h);
    if (h == NULL) return GJ_ERR_NOMEM;
    memset(h, 0, sizeof *h);
    gj_object_init(&h->base, &pvd_table);
    *out = h;
    return GJ_OK;
}

GJ_API void gj_pvd_destroy(gj_pvd *pvd)
{
    if (pvd == NULL) return;
    free(pvd->path);
    free(pvd->text);
    free(pvd->times);
    free(pvd->files);
    free(pvd);
}

GJ_DEFINE_OBJECT_API(gj_pvd, gj_pvd)

/* Writes the collection with `len` bytes of entries to `path`, atomically;
 * *in_place (may be NULL): whether the new file is in place, as after a
 * failed sync of its directory. */
static gj_status pvd_write(gj_pvd *p, const char *path, const char *text, size_t len,
                           int *in_place)
{
    gj_afile o;
    if (in_place != NULL) *in_place = 0;
    gj_status st = gj_afile_open(&o, &p->base, path);
    if (st != GJ_OK) return st;
    const char *order = host_byte_order();
    gj_afile_puts(&o, "<?xml version=\"1.0\"?>\n");
    gj_afile_printf(&o, "<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"%s\">\n",
                 order ? order : "LittleEndian");
    gj_afile_puts(&o, "  <Collection>\n");
    gj_afile_write(&o, text, len);
    gj_afile_puts(&o, "  </Collection>\n</VTKFile>\n");
    st = gj_afile_commit(&o, p->fsync != 0.0);
    if (in_place != NULL) *in_place = o.in_place;
    return st;
}

/* Writes the collection, with the entries it holds (keep = 1) or none, at
 * path, which it writes from now on. */
static gj_status pvd_start(gj_pvd *pvd, const char *path, int keep)
{
    gj_status st = check_path(&pvd->base, path);
    if (st != GJ_OK) return st;
    size_t n = strlen(path) + 1;
    char *copy = malloc(n);
    if (copy == NULL)
        return gj_fail(&pvd->base, GJ_ERR_NOMEM, "out of memory copying the path '%.150s'", path);
    memcpy(copy, path, n);
    st = pvd_write(pvd, copy, pvd->text, keep ? pvd->len : 0, NULL);
    if (st != GJ_OK) {
        free(copy);
        return st;
    }
    free(pvd->path);
    pvd->path = copy;
    gj_afile_remove_stale_beside(copy); /* the snapshots' of a run cut short */
    if (!keep) {
        pvd->len = 0;
        pvd->count = 0;
        pvd->files_len = 0;
    }
    return GJ_OK;
}

GJ_API gj_status gj_pvd_open(gj_pvd *pvd, const char *path)
{
    GJ_CHECK_HANDLE(pvd);
    return pvd_start(pvd, path, 0);
}

GJ_API gj_status gj_pvd_reopen(gj_pvd *pvd, const char *path)
{
    GJ_CHECK_HANDLE(pvd);
    return pvd_start(pvd, path, 1);
}

/* 0 if s is well-formed UTF-8 without control characters, else the
 * position of the first offending byte plus one. */
static size_t bad_name_byte(const char *s)
{
    const unsigned char *u = (const unsigned char *)s;
    size_t i = 0;
    while (u[i] != 0) {
        unsigned c = u[i];
        size_t more;
        unsigned min;
        if (c < 0x20 || c == 0x7F) return i + 1;
        if (c < 0x80) {
            i++;
            continue;
        }
        if (c >= 0xC2 && c <= 0xDF) {
            more = 1;
            min = 0x80;
        } else if (c >= 0xE0 && c <= 0xEF) {
            more = 2;
            min = 0x800;
        } else if (c >= 0xF0 && c <= 0xF4) {
            more = 3;
            min = 0x10000;
        } else {
            return i + 1;
        }
        unsigned long cp = c & (0x3Fu >> more);
        for (size_t k = 1; k <= more; k++) {
            if ((u[i + k] & 0xC0) != 0x80) return i + 1;
            cp = (cp << 6) | (u[i + k] & 0x3Fu);
        }
        if (cp < min || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return i + 1;
        i += more + 1;
    }
    return 0;
}

/* Appends s to the entry text, XML-escaped for an attribute value (room was
 * made by the caller). */
static void append_escaped(gj_pvd *p, const char *s)
{
    for (; *s; s++) {
        const char *rep = NULL;
        switch (*s) {
        case '&': rep = "&amp;"; break;
        case '<': rep = "&lt;"; break;
        case '>': rep = "&gt;"; break;
        case '"': rep = "&quot;"; break;
        case '\'': rep = "&apos;"; break;
        default: p->text[p->len++] = *s; continue;
        }
        size_t k = strlen(rep);
        memcpy(p->text + p->len, rep, k);
        p->len += k;
    }
}

/* Why (time, file) cannot be an entry, or NULL. */
static const char *bad_entry(double time, const char *file, char *why, size_t size)
{
    if (!isfinite(time)) {
        snprintf(why, size, "time must be finite, got %s", GJ_NUM(time));
        return why;
    }
    if (file[0] == '\0') return "file must not be empty";
    size_t bad = bad_name_byte(file);
    if (bad != 0) {
        snprintf(why, size, "file '%.100s' has a control character or is not valid UTF-8 at byte %zu",
                 file, bad);
        return why;
    }
    return NULL;
}

/* Appends the entry (valid) to the text and the lists; the file is not
 * written. GJ_ERR_NOMEM and GJ_ERR_SIZE change nothing. */
static gj_status append_entry(gj_pvd *pvd, double time, const char *file)
{
    gj_c_numeric loc = {(locale_t)0, (locale_t)0};
    gj_status st = c_numeric_enter(&pvd->base, &loc);
    if (st != GJ_OK) return st;
    char t[32];
    fmt_double(t, time);
    gj_c_numeric_leave(&loc);
    static const char head[] = "    <DataSet timestep=\"", mid[] = "\" group=\"\" part=\"0\" file=\"",
                      tail[] = "\"/>\n";
    const size_t flen = strlen(file);
    if (flen > (SIZE_MAX - 256 - pvd->len - pvd->files_len) / 6)
        return gj_fail(&pvd->base, GJ_ERR_SIZE, "file name of %zu bytes is too long", flen);
    size_t need = pvd->len + sizeof head + strlen(t) + sizeof mid + 6 * flen + sizeof tail;
    /* bytes grow from 1 kB: a few entries' worth */
    if (gj_grow((void **)&pvd->text, &pvd->cap, need < 1024 ? 1024 : need, 1) != 0 ||
        gj_grow((void **)&pvd->times, &pvd->times_cap, pvd->count + 1, sizeof *pvd->times) != 0 ||
        gj_grow((void **)&pvd->files, &pvd->files_cap,
                pvd->files_len + flen + 1 < 1024 ? 1024 : pvd->files_len + flen + 1, 1) != 0)
        return gj_fail(&pvd->base, GJ_ERR_NOMEM,
                       "out of memory growing the collection's entries to %zu bytes", need);
    memcpy(pvd->text + pvd->len, head, sizeof head - 1);
    pvd->len += sizeof head - 1;
    memcpy(pvd->text + pvd->len, t, strlen(t));
    pvd->len += strlen(t);
    memcpy(pvd->text + pvd->len, mid, sizeof mid - 1);
    pvd->len += sizeof mid - 1;
    append_escaped(pvd, file);
    memcpy(pvd->text + pvd->len, tail, sizeof tail - 1);
    pvd->len += sizeof tail - 1;
    pvd->times[pvd->count++] = time;
    memcpy(pvd->files + pvd->files_len, file, flen + 1);
    pvd->files_len += flen + 1;
    return GJ_OK;
}

/* An entry the open collection can take, or the status and message. */
static gj_status check_entry(gj_pvd *pvd, double time, const char *file)
{
    GJ_CHECK_PTR(&pvd->base, file);
    if (pvd->path == NULL)
        return gj_fail(&pvd->base, GJ_ERR_STATE, "no collection is open (gj_pvd_open())");
    char why[200];
    const char *bad = bad_entry(time, file, why, sizeof why);
    return bad != NULL ? gj_fail(&pvd->base, GJ_ERR_INVALID, "%s", bad) : GJ_OK;
}

GJ_API gj_status gj_pvd_add(gj_pvd *pvd, double time, const char *file)
{
    GJ_CHECK_HANDLE(pvd);
    gj_status st = check_entry(pvd, time, file);
    if (st != GJ_OK) return st;
    const size_t old_len = pvd->len, old_files = pvd->files_len;
    int in_place = 0;
    st = append_entry(pvd, time, file);
    if (st == GJ_OK) st = pvd_write(pvd, pvd->path, pvd->text, pvd->len, &in_place);
    /* the entry is kept when the file that lists it is in place, durably
     * or not, and taken back otherwise */
    if (st != GJ_OK && !in_place && pvd->files_len != old_files) {
        pvd->len = old_len;
        pvd->files_len = old_files;
        pvd->count--;
    }
    return st;
}

GJ_API gj_status gj_pvd_add_grains(gj_pvd *pvd, gj_vtk *vtk, const gj_grains *grains, double time,
                                   const char *file)
{
    GJ_CHECK_HANDLE(pvd);
    GJ_CHECK_PTR(&pvd->base, vtk);
    GJ_CHECK_PTR(&pvd->base, grains);
    gj_status st = check_entry(pvd, time, file);
    if (st != GJ_OK) return st;
    /* beside the collection, as ParaView looks for it */
    const char *slash = strrchr(pvd->path, '/');
    size_t dir = file[0] == '/' || slash == NULL ? 0 : (size_t)(slash - pvd->path) + 1;
    char *path = malloc(dir + strlen(file) + 1);
    if (path == NULL) return gj_fail(&pvd->base, GJ_ERR_NOMEM, "out of memory for a file name");
    memcpy(path, pvd->path, dir);
    strcpy(path + dir, file);
    st = gj_vtk_write_grains(vtk, grains, path);
    free(path);
    if (st != GJ_OK) return gj_fail(&pvd->base, st, "%s", gj_vtk_errmsg(vtk));
    return gj_pvd_add(pvd, time, file);
}

GJ_API gj_status gj_pvd_count(const gj_pvd *pvd, size_t *count)
{
    GJ_OUT_ZERO(count);
    GJ_CHECK_HANDLE(pvd);
    GJ_CHECK_PTR(&pvd->base, count);
    *count = pvd->path != NULL ? pvd->count : 0;
    return GJ_OK;
}

/* ---- Checkpoint of a collection (base/ckpt_format.h) --------------------------------------- */

/* Its path (or none) and its entries as given: a load rebuilds the text
 * with the same code as gj_pvd_add(), so a file cannot inject markup. The
 * .pvd on disc is written again at the next gj_pvd_add(). */
void gj_pvd_ckpt_save(const gj_pvd *p, gj_ckw *w)
{
    gj_ckw_params(w, &p->base);
    gj_ckw_u32(w, p->path != NULL);
    if (p->path == NULL) return;
    gj_ckw_u64(w, strlen(p->path));
    gj_ckw_bytes(w, p->path, strlen(p->path));
    gj_ckw_u64(w, p->count);
    const char *f = p->files;
    for (size_t k = 0; k < p->count; k++) {
        const size_t n = strlen(f);
        gj_ckw_f64(w, p->times[k]);
        gj_ckw_u64(w, n);
        gj_ckw_bytes(w, f, n);
        f += n + 1;
    }
}

/* A string of the body (no NUL inside) into a malloc'ed copy. */
static gj_status read_text(gj_ckr *r, const char *what, char **out)
{
    size_t n;
    gj_status st = gj_ckr_count(r, what, 1, &n);
    if (st != GJ_OK) return st;
    if (memchr(r->p + r->pos, '\0', n) != NULL)
        return gj_ckr_fail(r, GJ_ERR_PARSE, "%s holds a NUL byte", what);
    *out = malloc(n + 1);
    if (*out == NULL) return gj_ckr_nomem(r, what);
    memcpy(*out, r->p + r->pos, n);
    (*out)[n] = '\0';
    r->pos += n;
    return GJ_OK;
}

static gj_status pvd_load(gj_ckr *r, gj_pvd *p)
{
    gj_status st = gj_ckr_params(r, &p->base);
    uint32_t open;
    if (st == GJ_OK) st = gj_ckr_u32(r, "open", &open);
    if (st != GJ_OK) return st;
    if (open > 1) return gj_ckr_fail(r, GJ_ERR_PARSE, "open must be 0 or 1, got %u", (unsigned)open);
    if (!open) return gj_ckr_end(r);
    st = read_text(r, "the path", &p->path);
    if (st != GJ_OK) return st;
    if (p->path[0] == '\0') return gj_ckr_fail(r, GJ_ERR_PARSE, "the path is empty");
    size_t n;
    st = gj_ckr_count(r, "the entries", 16, &n);
    for (size_t k = 0; k < n && st == GJ_OK; k++) {
        double time;
        char *file = NULL, why[200];
        st = gj_ckr_f64(r, "an entry's time", &time);
        if (st == GJ_OK) st = read_text(r, "an entry's file", &file);
        if (st == GJ_OK) {
            const char *bad = bad_entry(time, file, why, sizeof why);
            if (bad != NULL) st = gj_ckr_fail(r, GJ_ERR_PARSE, "entry %zu: %s", k, bad);
        }
        if (st == GJ_OK && append_entry(p, time, file) != GJ_OK)
            st = gj_ckr_nomem(r, "the entries");
        free(file);
    }
    return st == GJ_OK ? gj_ckr_end(r) : st;
}

gj_status gj_pvd_ckpt_load(gj_ckr *r, gj_pvd **out)
{
    *out = NULL;
    gj_pvd *p;
    if (gj_pvd_create(&p) != GJ_OK) return gj_ckr_nomem(r, "a collection");
    gj_status st = pvd_load(r, p);
    if (st != GJ_OK) {
        gj_pvd_destroy(p);
        return st;
    }
    *out = p;
    return GJ_OK;
}

void gj_pvd_ckpt_swap(gj_pvd *live, gj_pvd *staged)
{
    gj_pvd t = *live;
    *live = *staged;
    *staged = t;
}
