/**
 * @file vtk.h
 * @brief Output for ParaView and VTK: snapshots of the grains as VTK XML
 *        PolyData (.vtp), the time-averaged fields as VTK XML ImageData
 *        (.vti), and time series as a ParaView collection (.pvd).
 *
 * Two handles:
 * - a **gj_vtk** writer turns a gj_grains state into a .vtp file
 *   (gj_vtk_write_grains()) and a gj_field's averages into a .vti file
 *   (gj_vtk_write_field());
 * - a **gj_pvd** collection lists (time, file) entries in a .pvd file that
 *   ParaView opens as one time series (gj_pvd_open(), gj_pvd_add()).
 *
 * The files open in ParaView (5.x) and VTK (9.x) as they are, without a
 * filter chain; doc/output.md lists every array and how to show the grains
 * as discs.
 *
 * **Grains (.vtp).** One point per grain at (x, y, 0) and one vertex cell
 * per grain (cell i is point i), in index order. Point data:
 * | array    | VTK type | components | content                                      | units              |
 * |----------|----------|------------|----------------------------------------------|--------------------|
 * | radius   | Float64  | 1          | r (the active scalars)                       | mean radii         |
 * | velocity | Float64  | 3          | (vx, vy, 0) (the active vectors)             | radii / time unit  |
 * | spin     | Float64  | 1          | w, counter-clockwise positive                | rad / time unit    |
 * | mass     | Float64  | 1          | m (the grain's own, also when frozen)        | grains.h           |
 * | flags    | UInt32   | 1          | the flag word (bit 0: #GJ_GRAIN_FROZEN)       |                    |
 * | id       | UInt64   | 1          | the stable id (grains.h), every bit kept      |                    |
 * Frozen grains have velocity and spin 0, as gj_grains_get_column() reports.
 *
 * **Fields (.vti).** The grid of the gj_field (x_min, x_max, nx, y_min,
 * y_max, ny) as an image of nx x ny cells: Origin (x_min, y_min, 0), Spacing
 * ((x_max - x_min) / nx, (y_max - y_min) / ny, 1), extent 0..nx, 0..ny,
 * 0..0. The values are **cell data**: each is an average over the area of
 * one grid cell (gj_field_result()), so it belongs to the cell, not to a
 * corner; VTK's cell (i, j) is the field's cell out[j * nx + i]. Arrays:
 * "velocity" (vx, vy, 0) (active vectors; radii / time unit), "speed_l1",
 * "grain_speed_l1" (radii / time unit), "phi" (the active scalars), and
 * "samples" (a count, as Float64), each NaN or 0 in empty cells as
 * gj_field_result() says; field data "frames" (UInt64, one tuple): the number
 * of frames averaged.
 *
 * **Encodings** (parameter "encoding"):
 * - "binary" writes every array as appended raw binary
 *   (`<AppendedData encoding="raw">`, header_type UInt64, the host's byte
 *   order, which the file declares): the most compact and the fastest, and
 *   every number reads back bit for bit. For VTK and for ParaView builds
 *   whose XML parser copes with raw bytes after the markup.
 * - "base64" writes the same blocks (the UInt64 byte count and the host's
 *   bytes of each array, as one base64 stream) inline, each in its own
 *   `<DataArray format="binary">` as VTK's writer does in its binary mode,
 *   and no `<AppendedData>`: every number still reads back bit for bit, the
 *   file is about 4/3 the size of binary and plain XML text, parsed by any
 *   XML parser to its end. The default, because it opens everywhere:
 *   **Debian 12's ParaView 5.11 as installed opens no binary file
 *   (ours or VTK's own), and opens base64 and ascii ones; binary ones open
 *   only with the preload shim tools/expat_nodefer.c** (expat's reparse
 *   deferral, from its CVE-2023-52425 fix, breaks the way the VTK inside
 *   that ParaView stops parsing at `<AppendedData>`, whatever follows it:
 *   appended base64 fails as raw does; doc/output.md, "Checked in
 *   ParaView").
 * - "ascii" writes the numbers as text (the shortest decimal form that
 *   reads back to the same double, in the C locale whatever the process's
 *   locale): for small files meant to be read by eye; for full-precision
 *   values about 1.6 times larger than binary and some 60 times slower to
 *   write. Its numbers read back exactly in VTK too, NaN included (but VTK
 *   9.1 reads "-inf" as +inf; no quantity written here is infinite).
 *
 * Sizes and times of the three for 140,000 grains: doc/output.md ("Size and
 * speed", tests/bench/bench_vtk.c).
 *
 * **Files are replaced atomically.** Every write goes to a temporary file
 * beside the target, `<path>.<pid>-<k>.tmp`, which is renamed to `path`
 * only once it is complete and closed without error. A failed write (an
 * unwritable or missing directory, a full disc, a file size limit) removes
 * the temporary file, leaves whatever file `path` held before untouched, and
 * returns #GJ_ERR_IO with a message naming `path` and the system's reason.
 * A process killed during a write leaves at most a stray `*.tmp` file, never
 * a truncated file under the final name. With the parameter "fsync" = 1 the
 * data are also forced to the disc (fsync()) before the rename and the
 * directory after it, for files that must survive a power failure; the
 * default 0 relies on the operating system (enough for a crash of the
 * process).
 *
 * **Parameters** (by name, see common.h).
 * gj_vtk:
 * | name     | meaning                                                      | default | bounds        |
 * |----------|--------------------------------------------------------------|---------|---------------|
 * | encoding | "binary" (appended raw), "ascii" or "base64" (inline base64); a choice, by index 0, 1, 2 | base64 | 0..2 |
 * | fsync    | 1: fsync() each file before renaming it into place, its directory after | 0 | integer [0, 1]|
 * gj_pvd:
 * | name     | meaning                                                      | default | bounds        |
 * |----------|--------------------------------------------------------------|---------|---------------|
 * | fsync    | 1: fsync() the .pvd before renaming it into place, its directory after | 0 | integer [0, 1]|
 *
 * **Errors.** Every function returns a ::gj_status and records a message on
 * its handle (gj_vtk_errmsg(), gj_pvd_errmsg()). NULL pointers give
 * #GJ_ERR_NULL, an empty path #GJ_ERR_INVALID, a host whose doubles are not
 * IEEE 754 binary64 in its integer byte order #GJ_ERR_STATE (binary and base64
 * only; ascii works everywhere), input/output failures #GJ_ERR_IO, and a
 * failed allocation #GJ_ERR_NOMEM. A failed call changes nothing: no file
 * is replaced, no entry is added; the one exception is a failed sync of the
 * directory after the rename (fsync 1: "saved, but syncing its directory
 * failed"), where the new file is in place and a .pvd keeps the entry it
 * lists.
 *
 * **Memory.** A gj_vtk writes the grains through fixed buffers inside the
 * handle (the base64 text included): writing a snapshot allocates only the
 * temporary file's name (and what the C library's stdio allocates for the
 * stream). Writing a field
 * allocates 2 nx ny doubles for the duration of the call. A gj_pvd keeps a
 * copy of its path and the text of its entries (about 75 bytes each), and
 * rewrites the whole file on each gj_pvd_add(): O(entries) bytes per call,
 * 76 kB (0.15 ms) at 1000 entries.
 *
 * **Ownership and threads.** The caller creates and destroys the handles;
 * grains, fields and strings are borrowed for the duration of a call only.
 * One handle is used by one thread at a time; distinct handles are
 * independent. Two handles writing the same path at once each produce a
 * complete file, and the last rename wins.
 */
#ifndef GRANJET_VTK_H
#define GRANJET_VTK_H

#include <stddef.h>
#include "granjet/common.h"
#include "granjet/field.h"
#include "granjet/grains.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Opaque handle: the VTK writer's parameters, buffer and last error. */
typedef struct gj_vtk gj_vtk;

/** Opaque handle: a .pvd collection (its path, its entries, last error). */
typedef struct gj_pvd gj_pvd;

/**
 * Indices of the gj_vtk parameter "encoding". Part of the ABI: never
 * renumbered, only appended.
 */
typedef enum gj_vtk_encoding {
    GJ_VTK_BINARY = 0, /**< appended raw binary, bit-exact, the smallest */
    GJ_VTK_ASCII = 1,  /**< numbers as decimal text, for small debug files */
    GJ_VTK_BASE64 = 2  /**< inline base64, bit-exact, plain XML text, which
                            every reader parses, Debian 12's ParaView 5.11
                            too (the default) */
} gj_vtk_encoding;

/**
 * Creates a writer with the default parameters (base64, no fsync).
 * @param[out] out receives the handle (owned by the caller, freed with
 *                 gj_vtk_destroy()); NULL on failure.
 * @return #GJ_OK, #GJ_ERR_NULL if out is NULL, #GJ_ERR_NOMEM.
 */
GJ_API gj_status gj_vtk_create(gj_vtk **out);
/** Frees the writer; NULL is a no-op. */
GJ_API void gj_vtk_destroy(gj_vtk *vtk);

/** @name gj_vtk: by-name parameters and errors (conventions in common.h)
 *  @{ */
/** The last error message ("handle is NULL" for a NULL handle). */
GJ_API const char *gj_vtk_errmsg(const gj_vtk *vtk);
/** Sets a parameter by name ("encoding" by index). */
GJ_API gj_status gj_vtk_set(gj_vtk *vtk, const char *name, double value);
/** Reads a parameter by name ("encoding" as its index). */
GJ_API gj_status gj_vtk_get(const gj_vtk *vtk, const char *name, double *value);
/** Sets a parameter from text ("encoding" by name: "binary", "ascii", "base64"). */
GJ_API gj_status gj_vtk_set_text(gj_vtk *vtk, const char *name, const char *text);
/** Writes a parameter as text into buf (size bytes, NUL included). */
GJ_API gj_status gj_vtk_get_text(const gj_vtk *vtk, const char *name, char *buf, size_t size);
/** Number of parameters. */
GJ_API gj_status gj_vtk_param_count(const gj_vtk *vtk, size_t *count);
/** Name of parameter index (#GJ_ERR_RANGE past the last). */
GJ_API gj_status gj_vtk_param_name(const gj_vtk *vtk, size_t index, const char **name);
/** Bounds of a parameter (for "encoding", the first and last index). */
GJ_API gj_status gj_vtk_param_bounds(const gj_vtk *vtk, const char *name, double *lo, double *hi);
/** One-line description of a parameter (static string). */
GJ_API gj_status gj_vtk_param_doc(const gj_vtk *vtk, const char *name, const char **doc);
/** Kind of parameter `name` (GJ_PARAM_KIND_*) and whether each bound is
 *  excluded (lo_open, hi_open may be NULL). */
GJ_API gj_status gj_vtk_param_info(const gj_vtk *vtk, const char *name, int *kind, int *lo_open,
                                   int *hi_open);
/** Name of choice number `index` of choice parameter `name` (static string);
 *  #GJ_ERR_RANGE past the end, #GJ_ERR_STATE if `name` is not a choice. */
GJ_API gj_status gj_vtk_param_choice(const gj_vtk *vtk, const char *name, size_t index,
                                     const char **choice);
/** @} */

/** @name gj_vtk: writing
 *  @{ */
/**
 * Writes a snapshot of every grain as a VTK XML PolyData file (the arrays
 * in the table above), replacing `path` atomically. Zero grains give a valid
 * file with no points. O(count); the grains are only read.
 * @param vtk    the writer
 * @param grains the grains (borrowed for the call; must not change during it)
 * @param path   the file to write, conventionally ending in ".vtp" (not
 *               checked); its directory must exist
 * @return #GJ_OK; #GJ_ERR_NULL; #GJ_ERR_INVALID for an empty path;
 *         #GJ_ERR_STATE if binary or base64 output is impossible on this host;
 *         #GJ_ERR_IO if the file cannot be created, written, flushed or
 *         renamed (the message names `path` and the reason);
 *         #GJ_ERR_NOMEM.
 */
GJ_API gj_status gj_vtk_write_grains(gj_vtk *vtk, const gj_grains *grains, const char *path);
/**
 * Writes the time-averaged fields of `field` (every quantity of
 * gj_field_result(), velocity as one 3-component vector) as a VTK XML
 * ImageData file with cell data, replacing `path` atomically. The field is
 * only read (through gj_field_result()).
 * @param vtk   the writer
 * @param field the fields (borrowed for the call); at least one frame
 * @param path  the file to write, conventionally ending in ".vti"
 * @return #GJ_OK; #GJ_ERR_NULL; #GJ_ERR_INVALID for an empty path;
 *         #GJ_ERR_STATE if the field holds no frame (or binary or base64
 *         output is impossible on this host); #GJ_ERR_IO (the message names `path`);
 *         #GJ_ERR_NOMEM if the 2 nx ny doubles cannot be allocated.
 */
GJ_API gj_status gj_vtk_write_field(gj_vtk *vtk, const gj_field *field, const char *path);
/** @} */

/**
 * Creates a collection handle with no file and no entry.
 * @param[out] out receives the handle (owned by the caller, freed with
 *                 gj_pvd_destroy()); NULL on failure.
 * @return #GJ_OK, #GJ_ERR_NULL if out is NULL, #GJ_ERR_NOMEM.
 */
GJ_API gj_status gj_pvd_create(gj_pvd **out);
/** Frees the handle (the file on disc stays as last written); NULL is a
 *  no-op. */
GJ_API void gj_pvd_destroy(gj_pvd *pvd);

/** @name gj_pvd: by-name parameters and errors (conventions in common.h)
 *  @{ */
/** The last error message ("handle is NULL" for a NULL handle). */
GJ_API const char *gj_pvd_errmsg(const gj_pvd *pvd);
/** Sets a parameter by name. */
GJ_API gj_status gj_pvd_set(gj_pvd *pvd, const char *name, double value);
/** Reads a parameter by name. */
GJ_API gj_status gj_pvd_get(const gj_pvd *pvd, const char *name, double *value);
/** Sets a parameter from text. */
GJ_API gj_status gj_pvd_set_text(gj_pvd *pvd, const char *name, const char *text);
/** Writes a parameter as text into buf (size bytes, NUL included). */
GJ_API gj_status gj_pvd_get_text(const gj_pvd *pvd, const char *name, char *buf, size_t size);
/** Number of parameters. */
GJ_API gj_status gj_pvd_param_count(const gj_pvd *pvd, size_t *count);
/** Name of parameter index (#GJ_ERR_RANGE past the last). */
GJ_API gj_status gj_pvd_param_name(const gj_pvd *pvd, size_t index, const char **name);
/** Bounds of a parameter. */
GJ_API gj_status gj_pvd_param_bounds(const gj_pvd *pvd, const char *name, double *lo, double *hi);
/** One-line description of a parameter (static string). */
GJ_API gj_status gj_pvd_param_doc(const gj_pvd *pvd, const char *name, const char **doc);
/** Kind of parameter `name` (GJ_PARAM_KIND_*) and whether each bound is
 *  excluded (lo_open, hi_open may be NULL). */
GJ_API gj_status gj_pvd_param_info(const gj_pvd *pvd, const char *name, int *kind, int *lo_open,
                                   int *hi_open);
/** Name of choice number `index` of choice parameter `name` (static string);
 *  #GJ_ERR_RANGE past the end, #GJ_ERR_STATE if `name` is not a choice. */
GJ_API gj_status gj_pvd_param_choice(const gj_pvd *pvd, const char *name, size_t index,
                                     const char **choice);
/** @} */

/** @name gj_pvd: the collection
 *  @{ */
/**
 * Starts a new collection at `path` (conventionally ending in ".pvd"): writes
 * a valid collection with no entry right away, replacing any file there
 * atomically, and forgets the entries of a collection opened before. On
 * failure the handle keeps its previous path and entries.
 * @param pvd  the handle
 * @param path the .pvd file; its directory must exist
 * @return #GJ_OK; #GJ_ERR_NULL; #GJ_ERR_INVALID for an empty path; #GJ_ERR_IO
 *         (the message names `path`); #GJ_ERR_NOMEM.
 */
GJ_API gj_status gj_pvd_open(gj_pvd *pvd, const char *path);
/**
 * Continues the collection at `path`: writes it there at once with every
 * entry it holds, and adds there from now on (after a checkpoint load, say,
 * for a run whose directory is spelled differently this time). On failure
 * the collection stays where it was.
 * @return as gj_pvd_open().
 */
GJ_API gj_status gj_pvd_reopen(gj_pvd *pvd, const char *path);
/**
 * Appends the entry (time, file) and rewrites the collection atomically, so
 * that the file on disc is a complete, valid .pvd after every call (a run
 * interrupted at any point still opens in ParaView with the entries added
 * so far). ParaView orders the entries by time; they are written in the
 * order added.
 * @param pvd  the handle, opened with gj_pvd_open()
 * @param time the entry's time (finite; written in the shortest form that
 *             reads back to the same double)
 * @param file the data file as ParaView should find it: relative to the
 *             directory of the .pvd (e.g. "snapshot_000010.vtp") or
 *             absolute; written as given, XML-escaped; not opened or checked
 *             here. Tab, line feed and other control characters are refused.
 * @return #GJ_OK; #GJ_ERR_NULL; #GJ_ERR_STATE if no collection is open;
 *         #GJ_ERR_INVALID for a non-finite time or an empty file name or
 *         one with a control character; #GJ_ERR_IO (the entry is not added,
 *         the file on disc keeps the previous entries); #GJ_ERR_NOMEM.
 */
GJ_API gj_status gj_pvd_add(gj_pvd *pvd, double time, const char *file);
/**
 * A snapshot of the grains in the series: writes `grains` with the writer
 * `vtk` into `file` (relative to the collection's directory, or absolute),
 * then adds (time, file) as gj_pvd_add() does.
 * @return #GJ_OK; #GJ_ERR_NULL; #GJ_ERR_STATE if no collection is open;
 *         #GJ_ERR_INVALID for a bad time or file name; the writer's errors
 *         (its message copied here); as gj_pvd_add(). Nothing is added if
 *         the snapshot cannot be written.
 */
GJ_API gj_status gj_pvd_add_grains(gj_pvd *pvd, gj_vtk *vtk, const gj_grains *grains, double time,
                                   const char *file);
/** Number of entries of the open collection (0 if none is open), into *count. */
GJ_API gj_status gj_pvd_count(const gj_pvd *pvd, size_t *count);
/** @} */

#ifdef __cplusplus
}
#endif

#endif
