#!/usr/bin/env python3
"""Outputs defined on failure (include/granjet/common.h, "Outputs"), for every
exported function of the public headers.

Each function is called with a NULL handle, which every one of them refuses.
Its scalar outputs, pre-set to a sentinel, must come back NaN (doubles) or 0
(counts, ids, flags; -1 for a parameter kind), its text outputs "" and its
string outputs NULL; caller arrays must be left as they were. Which pointer
parameter is an array is listed here, by function and parameter name, apart
from the library: a new function with an unlisted output pointer fails the
test until it is classified.

usage: test_outputs.py INCLUDE_DIR   (GRANJET_LIBRARY and PYTHONPATH as the
                                      other Python tests)"""
import ctypes
import math
import os
import re
import sys

import granjet
from granjet import _lib as L

INC = sys.argv[1]
lib = granjet.lib
failures = []

# Array outputs (written only on success) and parameters that are no outputs.
ARRAYS = {
    "gj_bhist_result": {"out"}, "gj_corr_result": {"out"}, "gj_field_result": {"out"},
    "gj_corr_peaks": {"r_peak", "g_peak"}, "gj_corr_find_peaks": {"r_peak", "g_peak"},
    "gj_dissipation_gamma_array": {"gamma"},
    "gj_dissipation_integral_array": {"value", "abserr", "bstar"},
    "gj_euler_eval": {"theta", "a_euler"},
    "gj_field_cell_x": {"out"}, "gj_field_cell_y": {"out"},
    "gj_field_profile": {"coord", "value"},
    "gj_grains_add": {"ids_out"}, "gj_grains_get_ids": {"out"}, "gj_grains_get_column": {"out"},
    "gj_grains_get_flags": {"out"},
    "gj_pb_histogram": {"density"}, "gj_pb_sample": {"counts"},
    "gj_stepper_collisions": {"id_a", "id_b", "b", "pn", "pt"},
    "gj_target_distance_array": {"distance", "nx", "ny"},
    "gj_checkpoint_user_data": {"buf"},
}
# Outputs that hold the work done before a failure (documented): 0 here.
PROGRESS = {"gj_stepper_run": {"done"}, "gj_file_remove_stale": {"removed"}}
# Pointer parameters that are inputs or user data, never written.
INPUTS = {"user", "data"}
FIXED = {("gj_fit_line", "coef"): 2, ("gj_fit_line", "cov"): 4,
         ("gj_fit_joint", "coef"): 3, ("gj_fit_joint", "cov"): 9}


def prototypes():
    for name in sorted(os.listdir(INC)):
        if not name.endswith(".h"):
            continue
        text = re.sub(r"/\*.*?\*/", "", open(os.path.join(INC, name)).read(), flags=re.S)
        for m in re.finditer(r"GJ_API\s+[^;{]*?\b(gj_\w+)\s*\(([^)]*)\)\s*;", text):
            args = [a.strip() for a in m.group(2).split(",")]
            yield m.group(1), args


def param(decl):
    """(type text, name, is_array_decl) of 'const double *x' / 'double coef[2]'."""
    arr = re.match(r"(.*?)(\w+)\s*\[(\d*)\]$", decl)
    if arr:
        return arr.group(1).strip() + " *", arr.group(2), True
    m = re.match(r"(.*?)(\w+)$", decl)
    return m.group(1).strip(), m.group(2), False


calls = checked = 0
for fn, args in prototypes():
    if not args or not re.match(r"(const )?gj_\w+ \*", args[0]) or "**" in args[0]:
        continue  # no handle first (create, version queries, ...)
    if fn.endswith(("_destroy", "_errmsg")):
        continue
    f = getattr(lib, fn)
    values, outs = [None], []
    for decl, ctype in zip(args[1:], f.argtypes[1:]):
        ty, name, arr = param(decl)
        written = "*" in ty and not ty.startswith(("const", "gj_", "struct")) and name not in INPUTS
        if not written:
            pointer = "*" in ty or ctype in (ctypes.c_char_p, ctypes.c_void_p)
            values.append(None if pointer else ctype(0))
            continue
        if ty == "char *":  # a text buffer, its size given next
            buf = ctypes.create_string_buffer(b"sentinel", 64)
            values.append(buf)
            outs.append(("text", name, buf))
        elif ctype is L._str_out:
            p = ctypes.c_char_p(b"sentinel")
            values.append(ctypes.byref(p))
            outs.append(("string", name, p))
        elif ctype is ctypes.c_void_p:
            buf = (ctypes.c_ubyte * 8)(*([7] * 8))
            values.append(ctypes.cast(buf, ctypes.c_void_p))
            outs.append(("array", name, buf))
        else:
            base = ctype._type_
            n = FIXED.get((fn, name), 1)
            buf = (base * max(n, 4))(*([7] * max(n, 4)))
            values.append(buf)
            if name in ARRAYS.get(fn, set()):
                outs.append(("array", name, buf))
            elif name in PROGRESS.get(fn, set()):
                outs.append(("progress", name, buf))
            else:
                outs.append(("scalar" if n == 1 else "fixed", name, buf, n, base))
    # text buffers come with their size right after them: give it
    for k, decl in enumerate(args[1:], 1):
        ty, name, _ = param(decl)
        if name == "size" and isinstance(values[k - 1], ctypes.Array) and \
                values[k - 1]._type_ is ctypes.c_char:
            values[k] = ctypes.c_size_t(64)
    if not outs:
        continue
    st = f(*values)
    calls += 1
    if st != granjet.ERR_NULL:
        failures.append("%s(NULL, ...) returned %d, not ERR_NULL" % (fn, st))
        continue
    for o in outs:
        checked += 1
        kind, name = o[0], o[1]
        if kind == "text":
            ok = o[2].value == b""
        elif kind == "string":
            ok = o[2].value is None
        elif kind == "array":
            ok = all(v == 7 for v in o[2])
        elif kind == "progress":  # no work done: the handle is refused first
            ok = o[2][0] == 0
        else:
            buf, n, base = o[2], o[3], o[4]
            if base is ctypes.c_double:
                ok = all(math.isnan(buf[i]) for i in range(n))
            elif fn.endswith("_param_info") and name == "kind":
                ok = buf[0] == -1
            else:
                ok = all(buf[i] == 0 for i in range(n))
        if not ok:
            failures.append("%s: output %s (%s) after a failure: %r" % (
                fn, name, kind, o[2].value if kind in ("text", "string") else list(o[2])[:4]))

for f in failures:
    print("FAIL:", f)
print("%d functions called with a NULL handle, %d outputs checked, %d wrong"
      % (calls, checked, len(failures)))
sys.exit(1 if failures or calls < 100 else 0)
