/**
 * @file common.h
 * @brief Status codes, error strings, version queries and the conventions
 *        shared by every libgranjet handle.
 *
 * Conventions (they hold for every module):
 * - Every fallible call returns a ::gj_status: 0 (#GJ_OK) on success, a
 *   negative code on failure. Codes are frozen once released.
 * - Handles are opaque. `gj_<object>_create(&h)` allocates and applies
 *   defaults; `gj_<object>_destroy(h)` frees, and is a no-op on NULL.
 * - On failure a handle records a message naming the offending value, read
 *   with `gj_<object>_errmsg(h)`; it stays valid until the next failure on
 *   the same handle. A failed call leaves the handle usable and its
 *   parameters unchanged.
 * - Parameters are read and written by name (`gj_<object>_set/get`), with
 *   their bounds and a one-line description queryable, so that command
 *   lines, config files and Python need no copied tables.
 * - Bulk data crosses the API as caller-owned arrays with explicit counts;
 *   the library never keeps a pointer to them after the call returns.
 * - Outputs: on any failure, a call's scalar outputs are NaN (doubles) or 0
 *   (counts, ids, flags; -1 for a parameter kind), its text outputs "" and
 *   its string outputs NULL, unless its documentation says what they hold
 *   then (a count of the work done before the failure, a needed size).
 *   Caller arrays of a given length are left as they were.
 * - One verb per concept: `_accumulate` adds samples to an analysis,
 *   `_result` reads what it has accumulated, `_count` suffixes give numbers
 *   of things, `_diagnostic` reads a quantity of the last call by name, and
 *   an `_array` suffix marks the variant that takes caller arrays
 *   (`gj_cone_accumulate_array` beside the one that takes a grains handle,
 *   `gj_target_distance_array` beside the one for a point).
 * - One handle is used by one thread at a time, const calls included (a
 *   failing call writes the handle's message); distinct handles may be
 *   used from different threads at once, as long as no thread changes a
 *   handle that another's call reads meanwhile (the grains an analysis
 *   accumulates, the target and boundary a stepper steps against). The
 *   library has no mutable global state.
 * - Lengths are in units of the mean grain radius (mean radius = 1).
 */
#ifndef GRANJET_COMMON_H
#define GRANJET_COMMON_H

#include <stddef.h>
#include "granjet/version.h"

#ifdef __cplusplus
extern "C" {
#endif

#if defined(_WIN32)
#define GJ_API
#elif defined(__GNUC__)
#define GJ_API __attribute__((visibility("default")))
#else
#define GJ_API
#endif

/** Status code returned by every fallible call: 0 on success, < 0 on error. */
typedef int gj_status;

/** Values are part of the ABI: never renumbered, only appended. */
enum {
    GJ_OK = 0,                 /**< success */
    GJ_ERR_NULL = -1,          /**< a required pointer argument was NULL */
    GJ_ERR_INVALID = -2,       /**< an argument is outside its domain (NaN, out of bounds, ...) */
    GJ_ERR_NOMEM = -3,         /**< memory allocation failed */
    GJ_ERR_SIZE = -4,          /**< a count is zero, too large, or an output buffer is too small */
    GJ_ERR_UNKNOWN_PARAM = -5, /**< no parameter, result or diagnostic of that name on this handle */
    GJ_ERR_STATE = -6,         /**< the call is not valid in the handle's current state */
    GJ_ERR_NUMERIC = -7,       /**< a numerical method did not reach its tolerance */
    GJ_ERR_RANGE = -8,         /**< an index is past the end (also ends enumerations) */
    GJ_ERR_PARSE = -9,         /**< a text value could not be parsed */
    GJ_ERR_IO = -10            /**< a file could not be created, written, flushed or renamed */
};

/** Kinds of by-name parameters, from `gj_<object>_param_info`. Frozen values. */
enum {
    GJ_PARAM_KIND_REAL = 0,   /**< a real number in its bounds (inf where the bound allows) */
    GJ_PARAM_KIND_INTEGER = 1, /**< an integral value in its bounds */
    GJ_PARAM_KIND_CHOICE = 2  /**< an index into named choices (`gj_<object>_param_choice`) */
};

/** Capacity of a handle's error message, including the terminating NUL. */
#define GJ_ERRMSG_SIZE 256

/**
 * A static, human-readable description of a status code. Never NULL; unknown
 * codes give "unknown status code".
 */
GJ_API const char *gj_strerror(gj_status status);

/**
 * The enumerator's name of a status code ("GJ_OK", "GJ_ERR_INVALID", ...), a
 * static string, so that bindings need not copy the table; NULL for an
 * unknown code.
 */
GJ_API const char *gj_status_name(gj_status status);

/** Run-time library version as major * 10000 + minor * 100 + patch. */
GJ_API int gj_version_number(void);

/** Run-time library version as "major.minor.patch" (static string). */
GJ_API const char *gj_version_string(void);

#ifdef __cplusplus
}
#endif

#endif
