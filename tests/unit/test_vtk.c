/* VTK output: the exact text of small ascii and base64 files, the exact
 * bytes of the appended binary blocks (offsets, byte counts, values), the
 * same blocks base64-encoded inline (decoded here strictly, each in its own
 * element), the .pvd after
 * every call, files replaced atomically (no temporary file left, the old
 * file kept on failure), and every error path: NULL and empty arguments,
 * missing directories, a directory in the way, a full disc (a file size
 * limit), stale temporary names. VTK's own readers are the Python test's
 * (tests/python/test_python_vtk.py). */
#include "gj_test.h"
#include "gj_files.h"
#include <dirent.h>
#include <locale.h>
#include <signal.h>
#include <stdlib.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>
#include <granjet/granjet.h>

/* ---- Helpers -------------------------------------------------------------- */

static const char *host_order(void)
{
    const uint16_t one = 1;
    unsigned char b[2];
    memcpy(b, &one, 2);
    return b[0] == 1 ? "LittleEndian" : "BigEndian";
}

/* A fresh directory for one test; removed (with its files) by rm_dir. */
static char *make_dir(void)
{
    const char *base = getenv("TMPDIR");
    char tmpl[512];
    snprintf(tmpl, sizeof tmpl, "%s/gj-vtk-XXXXXX", base && *base ? base : "/tmp");
    char *dir = malloc(strlen(tmpl) + 1);
    assert_non_null(dir);
    strcpy(dir, tmpl);
    assert_non_null(mkdtemp(dir));
    return dir;
}

static char *join(const char *dir, const char *name)
{
    size_t n = strlen(dir) + strlen(name) + 2;
    char *p = malloc(n);
    assert_non_null(p);
    snprintf(p, n, "%s/%s", dir, name);
    return p;
}

static void rm_dir(char *dir)
{
    DIR *d = opendir(dir);
    assert_non_null(d);
    struct dirent *e;
    while ((e = readdir(d)) != NULL) {
        if (strcmp(e->d_name, ".") == 0 || strcmp(e->d_name, "..") == 0) continue;
        char *p = join(dir, e->d_name);
        struct stat st;
        if (stat(p, &st) == 0 && S_ISDIR(st.st_mode))
            rmdir(p);
        else
            unlink(p);
        free(p);
    }
    closedir(d);
    assert_int_equal(rmdir(dir), 0);
    free(dir);
}

/* The whole file, NUL-terminated (binary content may hold NULs: use *len). */
static char *slurp(const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    if (f == NULL) return NULL;
    size_t cap = 4096, n = 0;
    char *buf = malloc(cap);
    assert_non_null(buf);
    for (;;) {
        if (n + 4096 > cap) {
            cap *= 2;
            buf = realloc(buf, cap);
            assert_non_null(buf);
        }
        size_t got = fread(buf + n, 1, 4096, f);
        n += got;
        if (got < 4096) break;
    }
    fclose(f);
    buf[n] = '\0';
    if (len) *len = n;
    return buf;
}

static int exists(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0;
}

/* Two grains with values every format writes exactly: ids 1 and 2 left
 * after removing id 0 (id 2 moved to index 0), id 1 frozen. */
static gj_grains *two_grains(void)
{
    gj_grains *g = NULL;
    assert_int_equal(gj_grains_create(&g), GJ_OK);
    double x[] = {9.0, -1.5, 3.0}, y[] = {9.0, 0.1 + 0.2, -0.125};
    double vx[] = {0.0, 0.25, -1.0}, vy[] = {0.0, -2.0, 0.5}, w[] = {0.0, 0.5, -4.0};
    double r[] = {1.0, 0.75, 1.25};
    assert_int_equal(gj_grains_add(g, 3, x, y, vx, vy, w, r, NULL), GJ_OK);
    assert_int_equal(gj_grains_remove(g, 0), GJ_OK);
    assert_int_equal(gj_grains_freeze(g, 1), GJ_OK);
    return g;
}

/* n grains from a seeded stream (more than one staging chunk of 2048). */
static gj_grains *many_grains(size_t n, uint64_t seed)
{
    gj_grains *g = NULL;
    assert_int_equal(gj_grains_create(&g), GJ_OK);
    double *a = malloc(6 * n * sizeof *a);
    assert_non_null(a);
    uint64_t s = seed;
    for (size_t i = 0; i < 6 * n; i++) {
        uint64_t z = (s += 0x9E3779B97F4A7C15u);
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9u;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBu;
        z ^= z >> 31;
        a[i] = (double)(z >> 11) * 0x1p-53 * 200.0 - 100.0;
    }
    for (size_t i = 0; i < n; i++) a[5 * n + i] = 0.8 + fabs(a[5 * n + i]) / 250.0;
    assert_int_equal(gj_grains_add(g, n, a, a + n, a + 2 * n, a + 3 * n, a + 4 * n, a + 5 * n,
                                   NULL),
                     GJ_OK);
    free(a);
    for (uint64_t id = 0; id < n; id += 97) assert_int_equal(gj_grains_freeze(g, id), GJ_OK);
    for (uint64_t id = 5; id < n; id += 211) assert_int_equal(gj_grains_remove(g, id), GJ_OK);
    return g;
}

static gj_vtk *new_vtk(const char *encoding)
{
    gj_vtk *w = NULL;
    assert_int_equal(gj_vtk_create(&w), GJ_OK);
    assert_int_equal(gj_vtk_set_text(w, "encoding", encoding), GJ_OK);
    return w;
}

/* ---- Appended blocks ------------------------------------------------------- */

typedef struct {
    const char *data; /* the byte after '_' */
    const char *end;  /* the byte after the last block */
    int base64;       /* base64: no appended data, every block inline */
} appended;

/* Checks what follows the last block. */
static void check_tail(const char *buf, size_t len, const char *q)
{
    const char *tail = "\n  </AppendedData>\n</VTKFile>\n";
    assert_int_equal((size_t)(buf + len - q), strlen(tail));
    assert_memory_equal(q, tail, strlen(tail));
}

/* Finds the appended block of a binary file and checks what follows it. */
static appended find_appended(const char *buf, size_t len, size_t nblocks)
{
    const char *mark = "  <AppendedData encoding=\"raw\">\n   _";
    const char *p = strstr(buf, mark);
    assert_non_null(p);
    appended a = {p + strlen(mark), NULL, 0};
    const char *q = a.data;
    for (size_t k = 0; k < nblocks; k++) {
        uint64_t bytes;
        memcpy(&bytes, q, sizeof bytes);
        q += sizeof bytes + bytes;
        assert_true(q <= buf + len);
    }
    a.end = q;
    check_tail(buf, len, q);
    return a;
}

/* Only printable ASCII and line feeds: plain XML text. */
static void check_text_only(const char *buf, size_t len)
{
    for (size_t i = 0; i < len; i++) {
        unsigned char c = (unsigned char)buf[i];
        if (!((c >= 0x20 && c < 0x7F) || c == '\n')) {
            print_error("byte %zu of %zu is 0x%02x, not text\n", i, len, c);
            fail();
        }
    }
}

/* A base64 file: plain text, no appended data, nblocks arrays inline, the
 * document's end last. */
static appended find_inline64(const char *buf, size_t len, size_t nblocks)
{
    check_text_only(buf, len);
    assert_int_equal(strlen(buf), len);
    assert_null(strstr(buf, "AppendedData"));
    assert_null(strstr(buf, "appended"));
    size_t n = 0;
    for (const char *p = buf; (p = strstr(p, "format=\"binary\">\n")) != NULL; p++) n++;
    assert_int_equal(n, nblocks);
    const char *tail = "</VTKFile>\n";
    assert_true(len > strlen(tail));
    assert_memory_equal(buf + len - strlen(tail), tail, strlen(tail));
    appended a = {NULL, NULL, 1};
    return a;
}

static int b64_value(char c)
{
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    if (c == '+') return 62;
    if (c == '/') return 63;
    return -1;
}

/* Decodes the `chars` characters at s (a multiple of 4) into out, strictly:
 * the alphabet only, '=' only as the padding of the last quad, no stray
 * bits; the number of bytes, or (size_t)-1. */
static size_t b64_decode(const char *s, size_t chars, unsigned char *out)
{
    if (chars % 4 != 0) return (size_t)-1;
    size_t n = 0;
    for (size_t i = 0; i < chars; i += 4) {
        int v[4], pad = 0;
        for (int k = 0; k < 4; k++) {
            v[k] = b64_value(s[i + k]);
            if (s[i + k] == '=' && i + 4 == chars && k >= 2) {
                v[k] = 0;
                pad++;
            } else if (v[k] < 0 || pad) {
                return (size_t)-1;
            }
        }
        const uint32_t t = (uint32_t)v[0] << 18 | (uint32_t)v[1] << 12 | (uint32_t)v[2] << 6 |
                           (uint32_t)v[3];
        if ((pad == 1 && (t & 0xFF)) || (pad == 2 && (t & 0xFFFF))) return (size_t)-1;
        unsigned char b[3] = {(unsigned char)(t >> 16), (unsigned char)(t >> 8),
                              (unsigned char)t};
        memcpy(out + n, b, (size_t)(3 - pad));
        n += (size_t)(3 - pad);
    }
    return n;
}

/* The array called `name` holds exactly `bytes` bytes equal to `expect`:
 * binary, its appended block at its element's offset; base64, its element's
 * one line of text, decoded as one stream: the UInt64 byte count and the
 * values (as VTK writes and reads uncompressed data), nothing after. */
static void check_block(const char *buf, const appended *a, const char *name, const void *expect,
                        size_t bytes)
{
    char key[96];
    snprintf(key, sizeof key, "Name=\"%s\"", name);
    const char *el = strstr(buf, key);
    assert_non_null(el);
    const char *block;
    unsigned char *dec = NULL;
    if (a->base64) {
        const char *open = strstr(el, "format=\"binary\">\n");
        const char *gt = strchr(el, '>');
        assert_true(open != NULL && open + 15 == gt); /* this element's own */
        const char *line = gt + 2;                    /* after the line feed */
        size_t indent = 0;
        while (line[indent] == ' ') indent++;
        const char *text = line + indent, *eol = strchr(text, '\n');
        assert_non_null(eol);
        /* the closing tag two spaces less indented than the text */
        assert_true(indent >= 2);
        assert_memory_equal(eol + 1 + indent - 2, "</DataArray>\n", 13);
        for (size_t k = 0; k < indent - 2; k++) assert_true(eol[1 + k] == ' ');
        const size_t chars = (size_t)(eol - text);
        assert_int_equal(chars, 4 * ((8 + bytes + 2) / 3));
        dec = malloc(chars);
        assert_non_null(dec);
        size_t got = b64_decode(text, chars, dec);
        if (got != 8 + bytes) {
            print_error("%s: %zu bytes decoded from %zu characters, expected %zu\n", name, got,
                        chars, 8 + bytes);
            fail();
        }
        block = (const char *)dec;
    } else {
        assert_true(el < a->data);
        const char *off = strstr(el, "offset=\"");
        assert_non_null(off);
        unsigned long long offset = strtoull(off + 8, NULL, 10);
        block = a->data + offset;
        assert_true(block + 8 <= a->end);
    }
    uint64_t got;
    memcpy(&got, block, sizeof got);
    if (got != bytes) {
        print_error("%s: block of %llu bytes, expected %zu\n", name, (unsigned long long)got,
                    bytes);
        fail();
    }
    if (bytes) assert_memory_equal(block + 8, expect, bytes);
    free(dec);
}

/* Every array block of the two grains of two_grains(), in the host's bytes. */
static void check_two_grains(const char *buf, const appended *a)
{
    const double radius[] = {1.25, 0.75}, velocity[] = {-1.0, 0.5, 0.0, 0.0, 0.0, 0.0};
    const double spin[] = {-4.0, 0.0}, mass[] = {1.5625, 0.5625};
    const double points[] = {3.0, -0.125, 0.0, -1.5, 0.1 + 0.2, 0.0};
    const uint32_t flags[] = {0, GJ_GRAIN_FROZEN};
    const uint64_t ids[] = {2, 1};
    const int64_t conn[] = {0, 1}, offs[] = {1, 2};
    check_block(buf, a, "radius", radius, sizeof radius);
    check_block(buf, a, "velocity", velocity, sizeof velocity);
    check_block(buf, a, "spin", spin, sizeof spin);
    check_block(buf, a, "mass", mass, sizeof mass);
    check_block(buf, a, "flags", flags, sizeof flags);
    check_block(buf, a, "id", ids, sizeof ids);
    check_block(buf, a, "Points", points, sizeof points);
    check_block(buf, a, "connectivity", conn, sizeof conn);
    check_block(buf, a, "offsets", offs, sizeof offs);
}

/* ---- Grains ------------------------------------------------------------------ */

static const char vtp_ascii[] =
    "<?xml version=\"1.0\"?>\n"
    "<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"%s\">\n"
    "  <PolyData>\n"
    "    <Piece NumberOfPoints=\"2\" NumberOfVerts=\"2\" NumberOfLines=\"0\" "
    "NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n"
    "      <PointData Scalars=\"radius\" Vectors=\"velocity\">\n"
    "        <DataArray type=\"Float64\" Name=\"radius\" NumberOfComponents=\"1\" format=\"ascii\">\n"
    "1.25 0.75\n"
    "        </DataArray>\n"
    "        <DataArray type=\"Float64\" Name=\"velocity\" NumberOfComponents=\"3\" format=\"ascii\">\n"
    "-1 0.5 0 0 0 0\n"
    "        </DataArray>\n"
    "        <DataArray type=\"Float64\" Name=\"spin\" NumberOfComponents=\"1\" format=\"ascii\">\n"
    "-4 0\n"
    "        </DataArray>\n"
    "        <DataArray type=\"Float64\" Name=\"mass\" NumberOfComponents=\"1\" format=\"ascii\">\n"
    "1.5625 0.5625\n"
    "        </DataArray>\n"
    "        <DataArray type=\"UInt32\" Name=\"flags\" NumberOfComponents=\"1\" format=\"ascii\">\n"
    "0 1\n"
    "        </DataArray>\n"
    "        <DataArray type=\"UInt64\" Name=\"id\" NumberOfComponents=\"1\" format=\"ascii\">\n"
    "2 1\n"
    "        </DataArray>\n"
    "      </PointData>\n"
    "      <Points>\n"
    "        <DataArray type=\"Float64\" Name=\"Points\" NumberOfComponents=\"3\" format=\"ascii\">\n"
    "3 -0.125 0 -1.5 0.30000000000000004 0\n"
    "        </DataArray>\n"
    "      </Points>\n"
    "      <Verts>\n"
    "        <DataArray type=\"Int64\" Name=\"connectivity\" NumberOfComponents=\"1\" format=\"ascii\">\n"
    "0 1\n"
    "        </DataArray>\n"
    "        <DataArray type=\"Int64\" Name=\"offsets\" NumberOfComponents=\"1\" format=\"ascii\">\n"
    "1 2\n"
    "        </DataArray>\n"
    "      </Verts>\n"
    "    </Piece>\n"
    "  </PolyData>\n"
    "</VTKFile>\n";

/* The XML part of the binary file, up to the appended data. */
static const char vtp_binary_head[] =
    "<?xml version=\"1.0\"?>\n"
    "<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"%s\" header_type=\"UInt64\">\n"
    "  <PolyData>\n"
    "    <Piece NumberOfPoints=\"2\" NumberOfVerts=\"2\" NumberOfLines=\"0\" "
    "NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n"
    "      <PointData Scalars=\"radius\" Vectors=\"velocity\">\n"
    "        <DataArray type=\"Float64\" Name=\"radius\" NumberOfComponents=\"1\" format=\"appended\" offset=\"0\"/>\n"
    "        <DataArray type=\"Float64\" Name=\"velocity\" NumberOfComponents=\"3\" format=\"appended\" offset=\"24\"/>\n"
    "        <DataArray type=\"Float64\" Name=\"spin\" NumberOfComponents=\"1\" format=\"appended\" offset=\"80\"/>\n"
    "        <DataArray type=\"Float64\" Name=\"mass\" NumberOfComponents=\"1\" format=\"appended\" offset=\"104\"/>\n"
    "        <DataArray type=\"UInt32\" Name=\"flags\" NumberOfComponents=\"1\" format=\"appended\" offset=\"128\"/>\n"
    "        <DataArray type=\"UInt64\" Name=\"id\" NumberOfComponents=\"1\" format=\"appended\" offset=\"144\"/>\n"
    "      </PointData>\n"
    "      <Points>\n"
    "        <DataArray type=\"Float64\" Name=\"Points\" NumberOfComponents=\"3\" format=\"appended\" offset=\"168\"/>\n"
    "      </Points>\n"
    "      <Verts>\n"
    "        <DataArray type=\"Int64\" Name=\"connectivity\" NumberOfComponents=\"1\" format=\"appended\" offset=\"224\"/>\n"
    "        <DataArray type=\"Int64\" Name=\"offsets\" NumberOfComponents=\"1\" format=\"appended\" offset=\"248\"/>\n"
    "      </Verts>\n"
    "    </Piece>\n"
    "  </PolyData>\n"
    "  <AppendedData encoding=\"raw\">\n"
    "   _";

/* The same in base64, whole: every array inline, its UInt64 byte count and
 * its little-endian values as one base64 line, encoded independently here
 * (Python's base64 and struct modules); for a little-endian host. */
static const char vtp_base64_le[] =
    "<?xml version=\"1.0\"?>\n"
    "<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n"
    "  <PolyData>\n"
    "    <Piece NumberOfPoints=\"2\" NumberOfVerts=\"2\" NumberOfLines=\"0\" "
    "NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n"
    "      <PointData Scalars=\"radius\" Vectors=\"velocity\">\n"
    "        <DataArray type=\"Float64\" Name=\"radius\" NumberOfComponents=\"1\" format=\"binary\">\n"
    "          EAAAAAAAAAAAAAAAAAD0PwAAAAAAAOg/\n"
    "        </DataArray>\n"
    "        <DataArray type=\"Float64\" Name=\"velocity\" NumberOfComponents=\"3\" format=\"binary\">\n"
    "          MAAAAAAAAAAAAAAAAADwvwAAAAAAAOA/AAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAA=\n"
    "        </DataArray>\n"
    "        <DataArray type=\"Float64\" Name=\"spin\" NumberOfComponents=\"1\" format=\"binary\">\n"
    "          EAAAAAAAAAAAAAAAAAAQwAAAAAAAAAAA\n"
    "        </DataArray>\n"
    "        <DataArray type=\"Float64\" Name=\"mass\" NumberOfComponents=\"1\" format=\"binary\">\n"
    "          EAAAAAAAAAAAAAAAAAD5PwAAAAAAAOI/\n"
    "        </DataArray>\n"
    "        <DataArray type=\"UInt32\" Name=\"flags\" NumberOfComponents=\"1\" format=\"binary\">\n"
    "          CAAAAAAAAAAAAAAAAQAAAA==\n"
    "        </DataArray>\n"
    "        <DataArray type=\"UInt64\" Name=\"id\" NumberOfComponents=\"1\" format=\"binary\">\n"
    "          EAAAAAAAAAACAAAAAAAAAAEAAAAAAAAA\n"
    "        </DataArray>\n"
    "      </PointData>\n"
    "      <Points>\n"
    "        <DataArray type=\"Float64\" Name=\"Points\" NumberOfComponents=\"3\" format=\"binary\">\n"
    "          MAAAAAAAAAAAAAAAAAAIQAAAAAAAAMC/AAAAAAAAAAAAAAAAAAD4vzQzMzMzM9M/AAAAAAAAAAA=\n"
    "        </DataArray>\n"
    "      </Points>\n"
    "      <Verts>\n"
    "        <DataArray type=\"Int64\" Name=\"connectivity\" NumberOfComponents=\"1\" format=\"binary\">\n"
    "          EAAAAAAAAAAAAAAAAAAAAAEAAAAAAAAA\n"
    "        </DataArray>\n"
    "        <DataArray type=\"Int64\" Name=\"offsets\" NumberOfComponents=\"1\" format=\"binary\">\n"
    "          EAAAAAAAAAABAAAAAAAAAAIAAAAAAAAA\n"
    "        </DataArray>\n"
    "      </Verts>\n"
    "    </Piece>\n"
    "  </PolyData>\n"
    "</VTKFile>\n";

static void grains_ascii_exact(void **state)
{
    (void)state;
    char *dir = make_dir(), *path = join(dir, "two.vtp");
    gj_grains *g = two_grains();
    gj_vtk *w = new_vtk("ascii");
    assert_int_equal(gj_vtk_write_grains(w, g, path), GJ_OK);
    char *text = slurp(path, NULL), expect[8192];
    snprintf(expect, sizeof expect, vtp_ascii, host_order());
    assert_non_null(text);
    assert_string_equal(text, expect);
    assert_int_equal(count_files(dir), 1); /* no temporary file left */
    free(text);
    gj_vtk_destroy(w);
    gj_grains_destroy(g);
    free(path);
    rm_dir(dir);
}

static void grains_binary_exact(void **state)
{
    (void)state;
    char *dir = make_dir(), *path = join(dir, "two.vtp");
    gj_grains *g = two_grains();
    gj_vtk *w = new_vtk("binary");
    assert_int_equal(gj_vtk_write_grains(w, g, path), GJ_OK);
    size_t len;
    char *buf = slurp(path, &len), head[8192];
    assert_non_null(buf);
    int hn = snprintf(head, sizeof head, vtp_binary_head, host_order());
    assert_memory_equal(buf, head, (size_t)hn);
    appended a = find_appended(buf, len, 9);
    assert_true(a.data == buf + hn);
    check_two_grains(buf, &a);
    free(buf);
    gj_vtk_destroy(w);
    gj_grains_destroy(g);
    free(path);
    rm_dir(dir);
}

/* The two grains in base64: the whole file exactly on a little-endian host;
 * on any host each inline block decodes to the bytes binary writes; zero
 * grains give blocks of the count 0 alone. */
static void grains_base64_exact(void **state)
{
    (void)state;
    char *dir = make_dir(), *path = join(dir, "two.vtp");
    gj_grains *g = two_grains();
    gj_vtk *w = new_vtk("base64");
    assert_int_equal(gj_vtk_write_grains(w, g, path), GJ_OK);
    size_t len;
    char *buf = slurp(path, &len);
    assert_non_null(buf);
    if (strcmp(host_order(), "LittleEndian") == 0) assert_string_equal(buf, vtp_base64_le);
    appended a = find_inline64(buf, len, 9);
    check_two_grains(buf, &a);
    free(buf);
    /* Zero grains: every block is the count 0 alone, 12 characters. */
    gj_grains *none = NULL;
    assert_int_equal(gj_grains_create(&none), GJ_OK);
    assert_int_equal(gj_vtk_write_grains(w, none, path), GJ_OK);
    buf = slurp(path, &len);
    a = find_inline64(buf, len, 9);
    assert_non_null(strstr(buf, "<Piece NumberOfPoints=\"0\" NumberOfVerts=\"0\""));
    check_block(buf, &a, "Points", NULL, 0);
    check_block(buf, &a, "offsets", NULL, 0);
    if (strcmp(host_order(), "LittleEndian") == 0)
        assert_non_null(strstr(buf, "Name=\"offsets\" NumberOfComponents=\"1\" format=\"binary\">\n"
                                    "          AAAAAAAAAAA=\n        </DataArray>\n"));
    free(buf);
    assert_int_equal(count_files(dir), 1);
    gj_grains_destroy(none);
    gj_vtk_destroy(w);
    gj_grains_destroy(g);
    free(path);
    rm_dir(dir);
}

static appended find_blocks(const char *encoding, const char *buf, size_t len, size_t nblocks)
{
    return strcmp(encoding, "base64") == 0 ? find_inline64(buf, len, nblocks)
                                           : find_appended(buf, len, nblocks);
}

/* Thousands of grains (several staging chunks; in base64, streams that
 * cross them and the text buffer): every block equals the handle's arrays
 * byte for byte; the file is replaced when written again. */
static void grains_appended_large(const char *encoding)
{
    char *dir = make_dir(), *path = join(dir, "many.vtp");
    gj_grains *g = many_grains(5000, 7);
    gj_vtk *w = new_vtk(encoding);
    assert_int_equal(gj_vtk_write_grains(w, g, path), GJ_OK);
    size_t n, len;
    assert_int_equal(gj_grains_count(g, &n), GJ_OK);
    assert_true(n > 4900 && n < 5000);
    double *f[8], *vec = malloc(3 * n * sizeof *vec);
    for (int k = 0; k < 8; k++) {
        f[k] = malloc(n * sizeof *f[k]);
        assert_int_equal(gj_grains_get_column(g, k, n, f[k]), GJ_OK);
    }
    uint64_t *ids = malloc(n * sizeof *ids);
    uint32_t *flags = malloc(n * sizeof *flags);
    int64_t *seq = malloc(n * sizeof *seq);
    assert_int_equal(gj_grains_get_ids(g, n, ids), GJ_OK);
    assert_int_equal(gj_grains_get_flags(g, n, flags), GJ_OK);
    char *buf = slurp(path, &len);
    appended a = find_blocks(encoding, buf, len, 9);
    char piece[128];
    snprintf(piece, sizeof piece, "<Piece NumberOfPoints=\"%zu\" NumberOfVerts=\"%zu\"", n, n);
    assert_non_null(strstr(buf, piece));
    check_block(buf, &a, "radius", f[GJ_COLUMN_R], n * sizeof(double));
    check_block(buf, &a, "spin", f[GJ_COLUMN_W], n * sizeof(double));
    check_block(buf, &a, "mass", f[GJ_COLUMN_M], n * sizeof(double));
    check_block(buf, &a, "flags", flags, n * sizeof *flags);
    check_block(buf, &a, "id", ids, n * sizeof *ids);
    for (size_t i = 0; i < n; i++) {
        vec[3 * i] = f[GJ_COLUMN_VX][i];
        vec[3 * i + 1] = f[GJ_COLUMN_VY][i];
        vec[3 * i + 2] = 0.0;
    }
    check_block(buf, &a, "velocity", vec, 3 * n * sizeof *vec);
    for (size_t i = 0; i < n; i++) {
        vec[3 * i] = f[GJ_COLUMN_X][i];
        vec[3 * i + 1] = f[GJ_COLUMN_Y][i];
    }
    check_block(buf, &a, "Points", vec, 3 * n * sizeof *vec);
    for (size_t i = 0; i < n; i++) seq[i] = (int64_t)i;
    check_block(buf, &a, "connectivity", seq, n * sizeof *seq);
    for (size_t i = 0; i < n; i++) seq[i] = (int64_t)i + 1;
    check_block(buf, &a, "offsets", seq, n * sizeof *seq);
    free(buf);
    /* Written again after a change: the new content replaces the old. */
    assert_int_equal(gj_grains_clear(g), GJ_OK);
    assert_int_equal(gj_vtk_write_grains(w, g, path), GJ_OK);
    buf = slurp(path, &len);
    a = find_blocks(encoding, buf, len, 9);
    assert_non_null(strstr(buf, "<Piece NumberOfPoints=\"0\" NumberOfVerts=\"0\""));
    check_block(buf, &a, "Points", NULL, 0);
    assert_int_equal(count_files(dir), 1);
    free(buf);
    for (int k = 0; k < 8; k++) free(f[k]);
    free(vec);
    free(ids);
    free(flags);
    free(seq);
    gj_vtk_destroy(w);
    gj_grains_destroy(g);
    free(path);
    rm_dir(dir);
}

/* The test's initial state is the encoding, "binary" or "base64". */
static void grains_large(void **state)
{
    grains_appended_large((const char *)*state);
}

/* ---- Fields -------------------------------------------------------------------- */

/* A 2 x 1 grid on [-2, 2) x [1, 3) with one grain in the left cell. */
static gj_field *small_field(gj_grains **gout)
{
    gj_grains *g = NULL;
    assert_int_equal(gj_grains_create(&g), GJ_OK);
    double x = -1.0, y = 2.0, vx = 0.5, vy = -0.25, r = 1.0;
    assert_int_equal(gj_grains_add(g, 1, &x, &y, &vx, &vy, NULL, &r, NULL), GJ_OK);
    gj_field *f = NULL;
    assert_int_equal(gj_field_create(&f), GJ_OK);
    const char *names[] = {"x_min", "x_max", "nx", "y_min", "y_max", "ny"};
    const double vals[] = {-2.0, 2.0, 2.0, 1.0, 3.0, 1.0};
    for (int k = 0; k < 6; k++) assert_int_equal(gj_field_set(f, names[k], vals[k]), GJ_OK);
    assert_int_equal(gj_field_accumulate(f, g), GJ_OK);
    *gout = g;
    return f;
}

static const char vti_ascii[] =
    "<?xml version=\"1.0\"?>\n"
    "<VTKFile type=\"ImageData\" version=\"1.0\" byte_order=\"%s\">\n"
    "  <ImageData WholeExtent=\"0 2 0 1 0 0\" Origin=\"-2 1 0\" Spacing=\"2 2 1\">\n"
    "    <FieldData>\n"
    "      <DataArray type=\"UInt64\" Name=\"frames\" NumberOfComponents=\"1\" NumberOfTuples=\"1\" format=\"ascii\">\n"
    "1\n"
    "      </DataArray>\n"
    "    </FieldData>\n"
    "    <Piece Extent=\"0 2 0 1 0 0\">\n"
    "      <CellData Scalars=\"phi\" Vectors=\"velocity\">\n"
    "        <DataArray type=\"Float64\" Name=\"velocity\" NumberOfComponents=\"3\" format=\"ascii\">\n"
    "0.5 -0.25 0 nan nan 0\n"
    "        </DataArray>\n"
    "        <DataArray type=\"Float64\" Name=\"speed_l1\" NumberOfComponents=\"1\" format=\"ascii\">\n"
    "0.75 nan\n"
    "        </DataArray>\n"
    "        <DataArray type=\"Float64\" Name=\"grain_speed_l1\" NumberOfComponents=\"1\" format=\"ascii\">\n"
    "0.75 nan\n"
    "        </DataArray>\n"
    "        <DataArray type=\"Float64\" Name=\"phi\" NumberOfComponents=\"1\" format=\"ascii\">\n"
    "0.7853981633974483 0\n"
    "        </DataArray>\n"
    "        <DataArray type=\"Float64\" Name=\"samples\" NumberOfComponents=\"1\" format=\"ascii\">\n"
    "1 0\n"
    "        </DataArray>\n"
    "      </CellData>\n"
    "    </Piece>\n"
    "  </ImageData>\n"
    "</VTKFile>\n";

static void field_ascii_exact(void **state)
{
    (void)state;
    char *dir = make_dir(), *path = join(dir, "f.vti");
    gj_grains *g;
    gj_field *f = small_field(&g);
    gj_vtk *w = new_vtk("ascii");
    assert_int_equal(gj_vtk_write_field(w, f, path), GJ_OK);
    char *text = slurp(path, NULL), expect[8192];
    snprintf(expect, sizeof expect, vti_ascii, host_order());
    assert_string_equal(text, expect);
    free(text);
    gj_vtk_destroy(w);
    gj_field_destroy(f);
    gj_grains_destroy(g);
    free(path);
    rm_dir(dir);
}

/* A 7 x 5 grid with many grains: the blocks are gj_field_result's values bit
 * for bit (NaN in the empty cells included); origin and spacing exact. */
static void field_appended_exact(const char *encoding)
{
    char *dir = make_dir(), *path = join(dir, "f.vti");
    gj_grains *g = many_grains(3000, 11);
    gj_field *f = NULL;
    assert_int_equal(gj_field_create(&f), GJ_OK);
    const char *names[] = {"x_min", "x_max", "nx", "y_min", "y_max", "ny"};
    const double vals[] = {-80.0, 150.0, 7.0, -0.1, 100.0 / 3.0, 5.0};
    for (int k = 0; k < 6; k++) assert_int_equal(gj_field_set(f, names[k], vals[k]), GJ_OK);
    assert_int_equal(gj_field_accumulate(f, g), GJ_OK);
    assert_int_equal(gj_field_accumulate(f, g), GJ_OK);
    gj_vtk *w = new_vtk(encoding);
    assert_int_equal(gj_vtk_write_field(w, f, path), GJ_OK);
    size_t len;
    char *buf = slurp(path, &len), expect[256];
    snprintf(expect, sizeof expect,
             "<ImageData WholeExtent=\"0 7 0 5 0 0\" Origin=\"-80 -0.1 0\" "
             "Spacing=\"32.857142857142854 6.686666666666667 1\">");
    assert_non_null(strstr(buf, expect));
    assert_true(230.0 / 7.0 == 32.857142857142854 && (100.0 / 3.0 + 0.1) / 5.0 == 6.686666666666667);
    assert_non_null(strstr(buf, "<Piece Extent=\"0 7 0 5 0 0\">"));
    appended a = find_blocks(encoding, buf, len, 6);
    const uint64_t frames = 2;
    check_block(buf, &a, "frames", &frames, sizeof frames);
    double vx[35], vy[35], vec[105], v[35];
    assert_int_equal(gj_field_result(f, "vx", 35, vx), GJ_OK);
    assert_int_equal(gj_field_result(f, "vy", 35, vy), GJ_OK);
    int empty = 0;
    for (int k = 0; k < 35; k++) {
        vec[3 * k] = vx[k];
        vec[3 * k + 1] = vy[k];
        vec[3 * k + 2] = 0.0;
        empty += isnan(vx[k]);
    }
    assert_true(empty > 0 && empty < 35); /* the grains fill part of the grid */
    check_block(buf, &a, "velocity", vec, sizeof vec);
    const char *scalars[] = {"speed_l1", "grain_speed_l1", "phi", "samples"};
    for (int s = 0; s < 4; s++) {
        assert_int_equal(gj_field_result(f, scalars[s], 35, v), GJ_OK);
        check_block(buf, &a, scalars[s], v, sizeof v);
    }
    free(buf);
    gj_vtk_destroy(w);
    gj_field_destroy(f);
    gj_grains_destroy(g);
    free(path);
    rm_dir(dir);
}

static void field_exact(void **state)
{
    field_appended_exact((const char *)*state);
}

/* The small field in base64: its six arrays inline, field data first, each
 * decoded to gj_field_result's values (samples {1, 0}, the last, included). */
static void field_base64_small(void **state)
{
    (void)state;
    char *dir = make_dir(), *path = join(dir, "f.vti");
    gj_grains *g;
    gj_field *f = small_field(&g);
    gj_vtk *w = new_vtk("base64");
    assert_int_equal(gj_vtk_write_field(w, f, path), GJ_OK);
    size_t len;
    char *buf = slurp(path, &len);
    char expect[512];
    snprintf(expect, sizeof expect,
             "<VTKFile type=\"ImageData\" version=\"1.0\" byte_order=\"%s\" header_type=\"UInt64\">\n"
             "  <ImageData WholeExtent=\"0 2 0 1 0 0\" Origin=\"-2 1 0\" Spacing=\"2 2 1\">\n"
             "    <FieldData>\n"
             "      <DataArray type=\"UInt64\" Name=\"frames\" NumberOfComponents=\"1\" "
             "NumberOfTuples=\"1\" format=\"binary\">\n",
             host_order());
    assert_non_null(strstr(buf, expect));
    if (strcmp(host_order(), "LittleEndian") == 0) /* 8 | 1 */
        assert_non_null(strstr(buf, "\n        CAAAAAAAAAABAAAAAAAAAA==\n      </DataArray>\n    </FieldData>\n"));
    const char *names[] = {"velocity", "speed_l1", "grain_speed_l1", "phi", "samples"};
    const char *prev = strstr(buf, "</FieldData>");
    for (int k = 0; k < 5; k++) { /* in this order, in the cell data */
        snprintf(expect, sizeof expect, "Name=\"%s\" NumberOfComponents=\"%d\" format=\"binary\">\n",
                 names[k], k == 0 ? 3 : 1);
        const char *at = strstr(buf, expect);
        assert_true(at != NULL && at > prev);
        prev = at;
    }
    appended a = find_inline64(buf, len, 6);
    const double samples[] = {1.0, 0.0}, phi[] = {0.7853981633974483, 0.0};
    const double velocity[] = {0.5, -0.25, 0.0, NAN, NAN, 0.0};
    const uint64_t frames = 1;
    check_block(buf, &a, "samples", samples, sizeof samples);
    check_block(buf, &a, "phi", phi, sizeof phi);
    check_block(buf, &a, "frames", &frames, sizeof frames);
    double v[6];
    assert_int_equal(gj_field_result(f, "vx", 2, v), GJ_OK); /* the field's own NaN bits */
    assert_true(isnan(v[1]));
    double vel[6];
    memcpy(vel, velocity, sizeof vel);
    vel[3] = v[1];
    assert_int_equal(gj_field_result(f, "vy", 2, v), GJ_OK);
    vel[4] = v[1];
    check_block(buf, &a, "velocity", vel, sizeof vel);
    free(buf);
    gj_vtk_destroy(w);
    gj_field_destroy(f);
    gj_grains_destroy(g);
    free(path);
    rm_dir(dir);
}

/* ---- Collections ---------------------------------------------------------------- */

static void check_pvd(const char *path, const char *entries)
{
    char expect[4096];
    snprintf(expect, sizeof expect,
             "<?xml version=\"1.0\"?>\n"
             "<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"%s\">\n"
             "  <Collection>\n%s  </Collection>\n</VTKFile>\n",
             host_order(), entries);
    char *text = slurp(path, NULL);
    assert_non_null(text);
    assert_string_equal(text, expect);
    free(text);
}

static void pvd_after_every_call(void **state)
{
    (void)state;
    char *dir = make_dir(), *path = join(dir, "run.pvd"), *other = join(dir, "other.pvd");
    gj_pvd *p = NULL;
    size_t n = 99;
    assert_int_equal(gj_pvd_create(&p), GJ_OK);
    assert_int_equal(gj_pvd_count(p, &n), GJ_OK);
    assert_int_equal(n, 0);
    assert_int_equal(gj_pvd_open(p, path), GJ_OK);
    check_pvd(path, ""); /* valid and empty at once */
    assert_int_equal(gj_pvd_add(p, 0.1, "snapshot_000010.vtp"), GJ_OK);
    static const char e1[] =
        "    <DataSet timestep=\"0.1\" group=\"\" part=\"0\" file=\"snapshot_000010.vtp\"/>\n";
    check_pvd(path, e1);
    assert_int_equal(gj_pvd_add(p, 0.1 + 0.2, "a&b<c>\"d'e.vtp"), GJ_OK);
    assert_int_equal(gj_pvd_add(p, -2.5e-300, "sub/caf\xc3\xa9.vtp"), GJ_OK);
    char all[1024];
    snprintf(all, sizeof all,
             "%s    <DataSet timestep=\"0.30000000000000004\" group=\"\" part=\"0\" "
             "file=\"a&amp;b&lt;c&gt;&quot;d&apos;e.vtp\"/>\n"
             "    <DataSet timestep=\"-2.5e-300\" group=\"\" part=\"0\" file=\"sub/caf\xc3\xa9.vtp\"/>\n",
             e1);
    check_pvd(path, all);
    assert_int_equal(gj_pvd_count(p, &n), GJ_OK);
    assert_int_equal(n, 3);
    assert_int_equal(count_files(dir), 1);
    /* Many entries: the text grows past its first buffer. */
    for (int k = 0; k < 300; k++) {
        char name[64];
        snprintf(name, sizeof name, "snapshot_%06d.vtp", k);
        assert_int_equal(gj_pvd_add(p, (double)k, name), GJ_OK);
    }
    assert_int_equal(gj_pvd_count(p, &n), GJ_OK);
    assert_int_equal(n, 303);
    char *text = slurp(path, NULL);
    assert_non_null(strstr(text, "<DataSet timestep=\"299\" group=\"\" part=\"0\" "
                                 "file=\"snapshot_000299.vtp\"/>\n  </Collection>\n</VTKFile>\n"));
    assert_non_null(strstr(text, e1));
    free(text);
    /* A new collection: empty, at its own path; the old file stays. */
    assert_int_equal(gj_pvd_open(p, other), GJ_OK);
    assert_int_equal(gj_pvd_count(p, &n), GJ_OK);
    assert_int_equal(n, 0);
    check_pvd(other, "");
    assert_int_equal(gj_pvd_add(p, 1.0, "x.vtp"), GJ_OK);
    check_pvd(other, "    <DataSet timestep=\"1\" group=\"\" part=\"0\" file=\"x.vtp\"/>\n");
    text = slurp(path, NULL);
    assert_non_null(strstr(text, "snapshot_000299.vtp"));
    free(text);
    gj_pvd_destroy(p);
    assert_true(exists(other)); /* destroying keeps the file */
    free(path);
    free(other);
    rm_dir(dir);
}

/* A series: snapshots written and listed in one call, carried through a
 * checkpoint and continued at another path; bad arguments refused with
 * nothing added. */
static void pvd_series_and_checkpoint(void **state)
{
    (void)state;
    char *dir = make_dir(), *path = join(dir, "jet.pvd"), *moved = join(dir, "moved.pvd");
    char *ck_path = join(dir, "series.gjk"), *vtp = join(dir, "s1.vtp");
    gj_pvd *p = NULL, *q = NULL;
    gj_vtk *w = NULL;
    gj_grains *g = two_grains();
    gj_checkpoint *ck = NULL;
    size_t n;
    assert_int_equal(gj_pvd_create(&p), GJ_OK);
    assert_int_equal(gj_vtk_create(&w), GJ_OK);
    assert_int_equal(gj_pvd_add_grains(p, w, g, 0.0, "s0.vtp"), GJ_ERR_STATE);
    assert_int_equal(gj_pvd_open(p, path), GJ_OK);
    assert_int_equal(gj_pvd_add_grains(NULL, w, g, 0.0, "s0.vtp"), GJ_ERR_NULL);
    assert_int_equal(gj_pvd_add_grains(p, NULL, g, 0.0, "s0.vtp"), GJ_ERR_NULL);
    assert_int_equal(gj_pvd_add_grains(p, w, NULL, 0.0, "s0.vtp"), GJ_ERR_NULL);
    assert_int_equal(gj_pvd_add_grains(p, w, g, NAN, "s0.vtp"), GJ_ERR_INVALID);
    assert_int_equal(gj_pvd_add_grains(p, w, g, 0.0, ""), GJ_ERR_INVALID);
    assert_int_equal(gj_pvd_add_grains(p, w, g, 0.0, "no/such/dir.vtp"), GJ_ERR_IO);
    assert_non_null(strstr(gj_pvd_errmsg(p), "no/such/dir.vtp"));
    assert_int_equal(gj_pvd_count(p, &n), GJ_OK);
    assert_int_equal(n, 0); /* nothing added by a failure */
    assert_int_equal(gj_pvd_add_grains(p, w, g, 0.5, "s1.vtp"), GJ_OK);
    assert_true(exists(vtp)); /* beside the collection */
    check_pvd(path, "    <DataSet timestep=\"0.5\" group=\"\" part=\"0\" file=\"s1.vtp\"/>\n");
    /* through a checkpoint into a new collection, continued elsewhere */
    assert_int_equal(gj_checkpoint_create(&ck), GJ_OK);
    assert_int_equal(gj_checkpoint_add_pvd(ck, NULL, NULL), GJ_ERR_NULL);
    assert_int_equal(gj_checkpoint_add_pvd(ck, p, NULL), GJ_OK);
    assert_int_equal(gj_checkpoint_save(ck, ck_path), GJ_OK);
    gj_checkpoint_destroy(ck);
    assert_int_equal(gj_pvd_create(&q), GJ_OK);
    assert_int_equal(gj_checkpoint_create(&ck), GJ_OK);
    assert_int_equal(gj_checkpoint_add_pvd(ck, q, NULL), GJ_OK);
    assert_int_equal(gj_checkpoint_load(ck, ck_path), GJ_OK);
    gj_checkpoint_destroy(ck);
    assert_int_equal(gj_pvd_count(q, &n), GJ_OK);
    assert_int_equal(n, 1);
    assert_int_equal(gj_pvd_reopen(NULL, moved), GJ_ERR_NULL);
    assert_int_equal(gj_pvd_reopen(q, ""), GJ_ERR_INVALID);
    assert_int_equal(gj_pvd_reopen(q, moved), GJ_OK);
    check_pvd(moved, "    <DataSet timestep=\"0.5\" group=\"\" part=\"0\" file=\"s1.vtp\"/>\n");
    assert_int_equal(gj_pvd_add(q, 1.5, "s2.vtp"), GJ_OK);
    check_pvd(moved, "    <DataSet timestep=\"0.5\" group=\"\" part=\"0\" file=\"s1.vtp\"/>\n"
                     "    <DataSet timestep=\"1.5\" group=\"\" part=\"0\" file=\"s2.vtp\"/>\n");
    gj_pvd_destroy(p);
    gj_pvd_destroy(q);
    gj_vtk_destroy(w);
    gj_grains_destroy(g);
    free(path);
    free(moved);
    free(ck_path);
    free(vtp);
    rm_dir(dir);
}

/* ---- Errors ---------------------------------------------------------------------- */

static void errors_arguments(void **state)
{
    (void)state;
    char *dir = make_dir(), *path = join(dir, "x.vtp");
    gj_grains *g = two_grains();
    gj_field *f = NULL;
    assert_int_equal(gj_field_create(&f), GJ_OK);
    gj_vtk *w = new_vtk("binary");
    gj_pvd *p = NULL;
    assert_int_equal(gj_pvd_create(&p), GJ_OK);
    size_t n;

    assert_int_equal(gj_vtk_create(NULL), GJ_ERR_NULL);
    assert_int_equal(gj_pvd_create(NULL), GJ_ERR_NULL);
    gj_vtk_destroy(NULL);
    gj_pvd_destroy(NULL);
    assert_int_equal(gj_vtk_write_grains(NULL, g, path), GJ_ERR_NULL);
    assert_int_equal(gj_vtk_write_field(NULL, f, path), GJ_ERR_NULL);
    assert_int_equal(gj_pvd_open(NULL, path), GJ_ERR_NULL);
    assert_int_equal(gj_pvd_add(NULL, 0.0, "a.vtp"), GJ_ERR_NULL);
    assert_int_equal(gj_pvd_count(NULL, &n), GJ_ERR_NULL);
    assert_string_equal(gj_vtk_errmsg(NULL), "handle is NULL");
    assert_string_equal(gj_pvd_errmsg(NULL), "handle is NULL");

#define W_FAILS(call, code, needle) gj_assert_fails(call, code, gj_vtk_errmsg(w), needle)
#define P_FAILS(call, code, needle) gj_assert_fails(call, code, gj_pvd_errmsg(p), needle)
    W_FAILS(gj_vtk_write_grains(w, NULL, path), GJ_ERR_NULL, "grains must not be NULL");
    W_FAILS(gj_vtk_write_grains(w, g, NULL), GJ_ERR_NULL, "path must not be NULL");
    W_FAILS(gj_vtk_write_grains(w, g, ""), GJ_ERR_INVALID, "path must not be empty");
    W_FAILS(gj_vtk_write_field(w, NULL, path), GJ_ERR_NULL, "field must not be NULL");
    W_FAILS(gj_vtk_write_field(w, f, NULL), GJ_ERR_NULL, "path must not be NULL");
    W_FAILS(gj_vtk_write_field(w, f, ""), GJ_ERR_INVALID, "path must not be empty");
    W_FAILS(gj_vtk_write_field(w, f, path), GJ_ERR_STATE, "no frame");
    W_FAILS(gj_vtk_set_text(w, "encoding", "base32"), GJ_ERR_PARSE, "binary, ascii, base64");
    W_FAILS(gj_vtk_set(w, "encoding", 3.0), GJ_ERR_INVALID, "choice index in [0, 2]");
    {
        /* the choices, by index and by name, in the ABI's order */
        double lo, hi, v;
        const char *choice;
        char text[16];
        assert_int_equal(gj_vtk_param_bounds(w, "encoding", &lo, &hi), GJ_OK);
        assert_true(lo == 0.0 && hi == 2.0);
        const char *names[] = {"binary", "ascii", "base64"};
        const int index[] = {GJ_VTK_BINARY, GJ_VTK_ASCII, GJ_VTK_BASE64};
        for (int k = 0; k < 3; k++) {
            assert_int_equal(gj_vtk_param_choice(w, "encoding", (size_t)k, &choice), GJ_OK);
            assert_string_equal(choice, names[k]);
            assert_int_equal(index[k], k);
            assert_int_equal(gj_vtk_set_text(w, "encoding", names[k]), GJ_OK);
            assert_int_equal(gj_vtk_get(w, "encoding", &v), GJ_OK);
            assert_true(v == (double)k);
            assert_int_equal(gj_vtk_set(w, "encoding", (double)k), GJ_OK);
            assert_int_equal(gj_vtk_get_text(w, "encoding", text, sizeof text), GJ_OK);
            assert_string_equal(text, names[k]);
        }
        assert_int_equal(gj_vtk_param_choice(w, "encoding", 3, &choice), GJ_ERR_RANGE);
        assert_int_equal(gj_vtk_set_text(w, "encoding", "binary"), GJ_OK);
    }
    W_FAILS(gj_vtk_set(w, "fsync", 2.0), GJ_ERR_INVALID, "fsync");
    P_FAILS(gj_pvd_count(p, NULL), GJ_ERR_NULL, "count");
    P_FAILS(gj_pvd_open(p, NULL), GJ_ERR_NULL, "path must not be NULL");
    P_FAILS(gj_pvd_open(p, ""), GJ_ERR_INVALID, "path must not be empty");
    P_FAILS(gj_pvd_add(p, 0.0, "a.vtp"), GJ_ERR_STATE, "gj_pvd_open()");
    char *pvd = join(dir, "s.pvd");
    assert_int_equal(gj_pvd_open(p, pvd), GJ_OK);
    P_FAILS(gj_pvd_add(p, 0.0, NULL), GJ_ERR_NULL, "file must not be NULL");
    P_FAILS(gj_pvd_add(p, 0.0, ""), GJ_ERR_INVALID, "file must not be empty");
    P_FAILS(gj_pvd_add(p, NAN, "a.vtp"), GJ_ERR_INVALID, "time must be finite, got nan");
    P_FAILS(gj_pvd_add(p, -INFINITY, "a.vtp"), GJ_ERR_INVALID, "got -inf");
    P_FAILS(gj_pvd_add(p, 1.0, "a\tb.vtp"), GJ_ERR_INVALID, "control character");
    P_FAILS(gj_pvd_add(p, 1.0, "a\nb.vtp"), GJ_ERR_INVALID, "at byte 2");
    P_FAILS(gj_pvd_add(p, 1.0, "caf\xe9.vtp"), GJ_ERR_INVALID, "UTF-8 at byte 4");
    P_FAILS(gj_pvd_add(p, 1.0, "\xc0\xaf.vtp"), GJ_ERR_INVALID, "UTF-8 at byte 1"); /* overlong */
    P_FAILS(gj_pvd_add(p, 1.0, "\xed\xa0\x80.vtp"), GJ_ERR_INVALID, "UTF-8"); /* surrogate */
    P_FAILS(gj_pvd_add(p, 1.0, "ab\xe2\x82"), GJ_ERR_INVALID, "UTF-8 at byte 3"); /* cut short */
    assert_int_equal(gj_pvd_count(p, &n), GJ_OK);
    assert_int_equal(n, 0); /* nothing was added */
    check_pvd(pvd, "");
    assert_false(exists(path)); /* no failed call wrote anything */
    assert_int_equal(count_files(dir), 1);

    gj_pvd_destroy(p);
    gj_vtk_destroy(w);
    gj_field_destroy(f);
    gj_grains_destroy(g);
    free(pvd);
    free(path);
    rm_dir(dir);
}

/* Missing directories and a directory in the way: GJ_ERR_IO naming the
 * path, nothing left behind. A stale temporary name is skipped, not
 * overwritten. */
static void errors_paths(void **state)
{
    (void)state;
    char *dir = make_dir(), *missing = join(dir, "no/such/dir/x.vtp"), *sub = join(dir, "sub");
    gj_grains *g = two_grains();
    gj_vtk *w = new_vtk("binary");
    gj_pvd *p = NULL;
    assert_int_equal(gj_pvd_create(&p), GJ_OK);
    W_FAILS(gj_vtk_write_grains(w, g, missing), GJ_ERR_IO, missing);
    assert_non_null(strstr(gj_vtk_errmsg(w), "No such file or directory"));
    gj_vtk *w64 = new_vtk("base64");
    gj_assert_fails(gj_vtk_write_grains(w64, g, missing), GJ_ERR_IO, gj_vtk_errmsg(w64), missing);
    gj_assert_fails(gj_vtk_write_grains(w64, g, ""), GJ_ERR_INVALID, gj_vtk_errmsg(w64),
                    "path must not be empty");
    gj_assert_fails(gj_vtk_write_grains(w64, NULL, missing), GJ_ERR_NULL, gj_vtk_errmsg(w64),
                    "grains must not be NULL");
    P_FAILS(gj_pvd_open(p, missing), GJ_ERR_IO, missing);
    assert_int_equal(mkdir(sub, 0777), 0);
    W_FAILS(gj_vtk_write_grains(w, g, sub), GJ_ERR_IO, "renaming");
    assert_non_null(strstr(gj_vtk_errmsg(w), sub));
    gj_assert_fails(gj_vtk_write_grains(w64, g, sub), GJ_ERR_IO, gj_vtk_errmsg(w64), "renaming");
    gj_vtk_destroy(w64);
    P_FAILS(gj_pvd_open(p, sub), GJ_ERR_IO, sub);
    assert_int_equal(count_files(dir), 1); /* sub only: every temporary file removed */
    assert_int_equal(count_files(sub), 0);

    /* A temporary file of this process's first name exists (a crash of an
     * earlier process with the same pid): left alone, the next name used. */
    char *path = join(dir, "x.vtp"), stale[600];
    snprintf(stale, sizeof stale, "%s.%ld-0.tmp", path, (long)getpid());
    FILE *s = fopen(stale, "w");
    assert_non_null(s);
    fputs("stale", s);
    assert_int_equal(fclose(s), 0);
    assert_int_equal(gj_vtk_write_grains(w, g, path), GJ_OK);
    char *text = slurp(stale, NULL);
    assert_string_equal(text, "stale");
    free(text);
    assert_int_equal(count_files(dir), 3); /* sub, the stale file, x.vtp */
    size_t len;
    text = slurp(path, &len);
    find_appended(text, len, 9);
    free(text);
    /* fsync = 1 takes the same path plus the sync. */
    assert_int_equal(gj_vtk_set(w, "fsync", 1.0), GJ_OK);
    assert_int_equal(gj_vtk_write_grains(w, g, path), GJ_OK);
    assert_int_equal(gj_pvd_set(p, "fsync", 1.0), GJ_OK);
    char *pvd = join(dir, "s.pvd");
    assert_int_equal(gj_pvd_open(p, pvd), GJ_OK);
    assert_int_equal(gj_pvd_add(p, 1.0, "x.vtp"), GJ_OK);
    assert_int_equal(count_files(dir), 4);
    gj_pvd_destroy(p);
    gj_vtk_destroy(w);
    gj_grains_destroy(g);
    free(pvd);
    free(path);
    free(missing);
    free(sub);
    rm_dir(dir);
}

/* A full disc, simulated by a file size limit (writes past it fail with
 * EFBIG once SIGXFSZ is ignored): every writer fails with GJ_ERR_IO naming
 * the path, the previous file under the final name is kept byte for byte,
 * no temporary file is left, and the collection keeps its entries. */
static struct rlimit saved_limit;

static void limit_file_size(rlim_t bytes)
{
    assert_int_equal(getrlimit(RLIMIT_FSIZE, &saved_limit), 0);
    struct rlimit rl = saved_limit;
    rl.rlim_cur = bytes;
    assert_int_equal(setrlimit(RLIMIT_FSIZE, &rl), 0);
}

static void unlimit_file_size(void)
{
    assert_int_equal(setrlimit(RLIMIT_FSIZE, &saved_limit), 0);
}

static void errors_disc_full(void **state)
{
    (void)state;
    signal(SIGXFSZ, SIG_IGN);
    char *dir = make_dir(), *path = join(dir, "x.vtp"), *vti = join(dir, "f.vti");
    char *pvd = join(dir, "s.pvd");
    gj_grains *small = two_grains(), *big = many_grains(3000, 3), *g1;
    gj_field *f = small_field(&g1);
    gj_vtk *w = new_vtk("binary");
    gj_pvd *p = NULL;
    assert_int_equal(gj_pvd_create(&p), GJ_OK);
    /* The files as they were before the failures. */
    assert_int_equal(gj_vtk_write_grains(w, small, path), GJ_OK);
    assert_int_equal(gj_vtk_write_field(w, f, vti), GJ_OK);
    assert_int_equal(gj_pvd_open(p, pvd), GJ_OK);
    assert_int_equal(gj_pvd_add(p, 1.0, "x.vtp"), GJ_OK);
    size_t len0, len1, vlen0, vlen1;
    char *before = slurp(path, &len0), *vbefore = slurp(vti, &vlen0), *pbefore = slurp(pvd, NULL);
    assert_int_equal(count_files(dir), 3);

    /* Large: fwrite itself fails. */
    limit_file_size(4096);
    W_FAILS(gj_vtk_write_grains(w, big, path), GJ_ERR_IO, path);
    unlimit_file_size();
    assert_non_null(strstr(gj_vtk_errmsg(w), "File too large"));
    /* The same in base64, through its own text buffer; and a field. */
    assert_int_equal(gj_vtk_set_text(w, "encoding", "base64"), GJ_OK);
    limit_file_size(4096);
    W_FAILS(gj_vtk_write_grains(w, big, path), GJ_ERR_IO, path);
    unlimit_file_size(); /* before the next limit, which saves the current one */
    assert_non_null(strstr(gj_vtk_errmsg(w), "File too large"));
    limit_file_size(100);
    W_FAILS(gj_vtk_write_field(w, f, vti), GJ_ERR_IO, vti);
    W_FAILS(gj_vtk_write_grains(w, small, path), GJ_ERR_IO, path);
    unlimit_file_size();
    assert_int_equal(count_files(dir), 3);
    /* Small ascii: everything fits in stdio's buffer and the failure comes
     * when it is flushed. */
    assert_int_equal(gj_vtk_set_text(w, "encoding", "ascii"), GJ_OK);
    limit_file_size(100);
    W_FAILS(gj_vtk_write_grains(w, small, path), GJ_ERR_IO, path);
    W_FAILS(gj_vtk_write_field(w, f, vti), GJ_ERR_IO, vti);
    P_FAILS(gj_pvd_add(p, 2.0, "y.vtp"), GJ_ERR_IO, pvd);
    P_FAILS(gj_pvd_open(p, path), GJ_ERR_IO, path);
    unlimit_file_size();
    char *after = slurp(path, &len1), *vafter = slurp(vti, &vlen1);
    assert_int_equal(len1, len0);
    assert_memory_equal(after, before, len0);
    assert_int_equal(vlen1, vlen0);
    assert_memory_equal(vafter, vbefore, vlen0);
    check_pvd(pvd, "    <DataSet timestep=\"1\" group=\"\" part=\"0\" file=\"x.vtp\"/>\n");
    size_t n;
    assert_int_equal(gj_pvd_count(p, &n), GJ_OK);
    assert_int_equal(n, 1);
    assert_int_equal(count_files(dir), 3); /* no temporary file left */
    /* With room again, the same handles carry on where they were. */
    assert_int_equal(gj_pvd_add(p, 2.0, "y.vtp"), GJ_OK);
    check_pvd(pvd, "    <DataSet timestep=\"1\" group=\"\" part=\"0\" file=\"x.vtp\"/>\n"
                   "    <DataSet timestep=\"2\" group=\"\" part=\"0\" file=\"y.vtp\"/>\n");
    assert_int_equal(gj_vtk_write_grains(w, big, path), GJ_OK);
    free(before);
    free(after);
    free(vbefore);
    free(vafter);
    free(pbefore);
    gj_pvd_destroy(p);
    gj_vtk_destroy(w);
    gj_field_destroy(f);
    gj_grains_destroy(g1);
    gj_grains_destroy(small);
    gj_grains_destroy(big);
    free(path);
    free(vti);
    free(pvd);
    rm_dir(dir);
    signal(SIGXFSZ, SIG_DFL);
}

/* ---- Locale ---------------------------------------------------------------------- */

/* A host process in a comma-decimal locale: numbers still use '.'. */
static void numbers_ignore_host_locale(void **state)
{
    (void)state;
    const char *name = getenv("GJ_TEST_LOCALE");
    assert_non_null(name); /* run through with_comma_locale.sh */
    assert_non_null(setlocale(LC_ALL, name));
    char probe[16];
    snprintf(probe, sizeof probe, "%.1f", 0.5);
    assert_string_equal(probe, "0,5");
    char *dir = make_dir(), *path = join(dir, "two.vtp"), *vti = join(dir, "f.vti");
    char *pvd = join(dir, "s.pvd");
    gj_grains *g = two_grains(), *g1;
    gj_vtk *w = new_vtk("ascii");
    assert_int_equal(gj_vtk_write_grains(w, g, path), GJ_OK);
    char *text = slurp(path, NULL), expect[8192];
    snprintf(expect, sizeof expect, vtp_ascii, host_order());
    assert_string_equal(text, expect);
    free(text);
    gj_field *f = small_field(&g1);
    assert_int_equal(gj_vtk_write_field(w, f, vti), GJ_OK);
    text = slurp(vti, NULL);
    snprintf(expect, sizeof expect, vti_ascii, host_order());
    assert_string_equal(text, expect);
    free(text);
    /* base64 has numbers in its attributes only: still with '.' */
    assert_int_equal(gj_vtk_set_text(w, "encoding", "base64"), GJ_OK);
    assert_int_equal(gj_vtk_write_field(w, f, vti), GJ_OK);
    text = slurp(vti, NULL);
    assert_non_null(strstr(text, "Origin=\"-2 1 0\" Spacing=\"2 2 1\""));
    free(text);
    gj_pvd *p = NULL;
    assert_int_equal(gj_pvd_create(&p), GJ_OK);
    assert_int_equal(gj_pvd_open(p, pvd), GJ_OK);
    assert_int_equal(gj_pvd_add(p, 0.5, "two.vtp"), GJ_OK);
    check_pvd(pvd, "    <DataSet timestep=\"0.5\" group=\"\" part=\"0\" file=\"two.vtp\"/>\n");
    snprintf(probe, sizeof probe, "%.1f", 0.5);
    assert_string_equal(probe, "0,5"); /* the caller's locale is back */
    setlocale(LC_ALL, "C");
    gj_pvd_destroy(p);
    gj_vtk_destroy(w);
    gj_field_destroy(f);
    gj_grains_destroy(g1);
    gj_grains_destroy(g);
    free(path);
    free(vti);
    free(pvd);
    rm_dir(dir);
}

static const struct CMUnitTest grains_tests[] = {
    cmocka_unit_test(grains_ascii_exact),
    cmocka_unit_test(grains_binary_exact),
    {"grains_binary_large", grains_large, NULL, NULL, (void *)"binary"},
    cmocka_unit_test(grains_base64_exact),
    {"grains_base64_large", grains_large, NULL, NULL, (void *)"base64"},
};
static const struct CMUnitTest field_tests[] = {
    cmocka_unit_test(field_ascii_exact),
    {"field_binary_exact", field_exact, NULL, NULL, (void *)"binary"},
    {"field_base64_exact", field_exact, NULL, NULL, (void *)"base64"},
    cmocka_unit_test(field_base64_small),
};
static const struct CMUnitTest pvd_tests[] = {
    cmocka_unit_test(pvd_after_every_call),
    cmocka_unit_test(pvd_series_and_checkpoint),
};
static const struct CMUnitTest error_tests[] = {
    cmocka_unit_test(errors_arguments),
    cmocka_unit_test(errors_paths),
    cmocka_unit_test(errors_disc_full),
};
static const struct CMUnitTest locale_tests[] = {
    cmocka_unit_test(numbers_ignore_host_locale),
};

GJ_TEST_MAIN(GJ_GROUP("grains", grains_tests), GJ_GROUP("field", field_tests),
             GJ_GROUP("pvd", pvd_tests), GJ_GROUP("errors", error_tests),
             GJ_GROUP("locale", locale_tests))
