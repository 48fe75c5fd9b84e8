#!/usr/bin/env python3
"""Bad input on every exported function (doc/reliability.md, section 1), through ctypes.

For each function of the module's declaration table (which the bindings test
proves equal to the library's exports and headers), starting from valid
arguments (fresh handles, some with grains and data in them, large buffers,
valid names), each argument in turn is replaced by bad values: NULL handles
and buffers, NaN, infinities, huge and negative numbers, absurd and
overflowing counts, unknown, empty, non-UTF-8 and overlong names. Every call
must return (no crash; run under ASan by CI), return a known status code,
leave a message on the handle when it fails, and leave the handle usable
(its param_count still works and it can be destroyed). Calls on fresh
handles also cover "wrong order" (results before any data).

usage: test_api_sweep.py            (GRANJET_LIBRARY and PYTHONPATH as the
                                     other Python tests)
Prints the number of calls, failures by code, and every call that accepted
a non-finite double (for review: some are legal, e.g. mu = inf).
"""
import ctypes
import math
import os
import sys
from collections import Counter

if not os.environ.get("GRANJET_LIBRARY"):
    sys.exit("GRANJET_LIBRARY is not set (the path of the built libgranjet.so)")

import granjet  # noqa: E402
from granjet import _lib as L  # noqa: E402

# Names double as file names for the writers (vtk, checkpoint): work in a
# scratch directory, removed at the end, so nothing lands in the caller's.
import atexit  # noqa: E402
import shutil  # noqa: E402
import tempfile  # noqa: E402

SCRATCH = tempfile.mkdtemp(prefix="gj-api-sweep-")
atexit.register(shutil.rmtree, SCRATCH, True)
os.chdir(SCRATCH)

lib = granjet.lib
STATUS = {getattr(granjet, n) for n in dir(granjet) if n == "OK" or n.startswith("ERR_")}
BUF = 1 << 20  # elements per buffer: more than any output the sweep can ask for
failures = []


def fail(what):
    failures.append(what)
    print("FAIL:", what, flush=True)


# Buffers of every pointer type, reused (their content is whatever the last
# call wrote; inputs start valid: 0.5 everywhere, ids 1.., flags 0).
BUFS = {
    id(L._d): (ctypes.c_double * BUF)(*([0.5] * 64)),
    id(L._sz): (ctypes.c_size_t * BUF)(),
    id(L._u64): (ctypes.c_uint64 * BUF)(*range(1, 65)),
    id(L._u32): (ctypes.c_uint32 * BUF)(),
    id(L._i): (ctypes.c_int * BUF)(),
}
NAN_BUF = (ctypes.c_double * BUF)(*([math.nan] * 64))
STR_OUT = ctypes.c_char_p()

DOUBLES = [1.0, 0.0, -1.0, math.nan, math.inf, -math.inf, 1e308, -1e308, 5e-324]
SIZES = [1, 0, 3, 64, 2 ** 62, 2 ** 63, 2 ** 64 - 1]  # absurd ones overflow n * 8 bytes
U64S = [1, 0, 2 ** 53, 2 ** 63, 2 ** 64 - 1]
INTS = [0, 1, -1, 2, 99, 2 ** 31 - 1, -2 ** 31]
NAMES = [None, b"", b"no_such_name", b"\xff\xfe", b"x" * 300, b"dt\x20", b"inf", b"nan"]


def valid_names(module):
    """Parameter names of a handle type, from a throwaway handle."""
    h = create(module)
    names = []
    n = ctypes.c_size_t()
    getattr(lib, "gj_%s_param_count" % module)(h, ctypes.byref(n))
    for k in range(n.value):
        p = ctypes.c_char_p()
        getattr(lib, "gj_%s_param_name" % module)(h, k, ctypes.byref(p))
        names.append(p.value)
    getattr(lib, "gj_%s_destroy" % module)(h)
    return names


def create(module):
    h = L.HANDLE[module]()
    st = getattr(lib, "gj_%s_create" % module)(ctypes.byref(h))
    if st != 0:
        raise SystemExit("gj_%s_create failed: %d" % (module, st))
    return h


def populate(module, h):
    """Some state, so that functions past the 'empty' checks run too."""
    if module == "grains":
        n = 16
        x = (ctypes.c_double * n)(*[3.0 * k for k in range(n)])
        y = (ctypes.c_double * n)(*[0.0] * n)
        r = (ctypes.c_double * n)(*[1.0] * n)
        lib.gj_grains_add(h, n, x, y, None, None, None, r, None)
    if module == "impact":
        # a small experiment, given up early: a run ends in a fraction of a
        # second whatever the sweep asks
        lib.gj_impact_set(h, b"dj", 8.0)
        lib.gj_impact_set(h, b"max_time", 1.0)


# Names that make sense for the char * argument of each function (the
# first is the baseline).
FIELD_NAMES = {"field": [b"vx", b"vy", b"phi", b"speed", b"samples"],
               "corr": [b"r", b"C", b"g"], "bhist": [b"b", b"counts", b"P"]}


def name_choices(fname, module):
    if fname.endswith("_diagnostic"):
        return [b"time", b"dt", b"contacts"]
    if "_set" in fname or "_get" in fname or "_param_" in fname:
        return valid_names(module)[:1] or [b"x"]
    return FIELD_NAMES.get(module, [b"x"])[:1]


def module_of(fname):
    for m in sorted(L.MODULES, key=len, reverse=True):
        if fname.startswith("gj_%s_" % m):
            return m
    return None


def baseline(fname, argtypes, handles):
    args = []
    for t in argtypes:
        if t in L.HANDLE.values():
            m = [k for k, v in L.HANDLE.items() if v is t][0]
            args.append(handles[m])
        elif id(t) in BUFS:
            args.append(BUFS[id(t)])
        elif t is L._str_out:
            args.append(ctypes.byref(STR_OUT))
        elif t is ctypes.c_char_p:
            args.append(name_choices(fname, module_of(fname))[0])
        elif t is ctypes.c_double:
            args.append(1.0)
        elif t in (ctypes.c_size_t,):
            args.append(1)
        elif t is ctypes.c_uint64:
            args.append(1)
        elif t in (ctypes.c_int, L.gj_status):
            args.append(0)
        elif t is ctypes.c_uint32:
            args.append(0)
        elif t is L.PROGRESS_FN:
            args.append(L.PROGRESS_FN())  # a NULL function pointer
        elif t is ctypes.c_void_p:
            args.append(None)
        elif t is ctypes.POINTER(ctypes.c_char):
            args.append(ctypes.create_string_buffer(BUF))  # as large as any size the sweep says
        elif t in OUT_HANDLE:  # gj_X_create(out): a fresh out-pointer
            args.append(Out(OUT_HANDLE[t]))
        else:
            raise SystemExit("%s: no baseline for argument type %r" % (fname, t))
    return args


# Functions whose uint64 argument is an amount of work the caller may
# legitimately ask for (steps): huge values would just run for ever.
LONG_RUNS = {"gj_stepper_advance", "gj_stepper_run"}


def alternatives(t, long_run=False):
    if t in L.HANDLE.values() or id(t) in BUFS or t is L._str_out:
        alts = [None]
        if t is L._d:
            alts.append(NAN_BUF)
        return alts
    if t is ctypes.c_char_p:
        return NAMES
    if t is ctypes.c_double:
        return DOUBLES[1:]
    if long_run and t in (ctypes.c_size_t, ctypes.c_uint64):  # the same type on LP64
        return [0]
    if t is ctypes.c_size_t:
        return SIZES[1:]
    if t is ctypes.c_uint64:
        return U64S[1:]
    if t in (ctypes.c_int, L.gj_status, ctypes.c_uint32):
        return [v for v in INTS[1:] if t is not ctypes.c_uint32 or v >= 0]
    if t is ctypes.POINTER(ctypes.c_char):
        return [None]
    if t in OUT_HANDLE:
        return [None]
    return []


SKIP = {"gj_%s_destroy" % m for m in L.MODULES}  # destroying our handles; NULL below
class Out:
    """The out-argument of a gj_X_create: a fresh handle variable per call."""

    def __init__(self, handle_type):
        self.handle_type = handle_type


# The out-pointer type of each gj_X_create -> its handle type.
OUT_HANDLE = {ctypes.POINTER(L.HANDLE[m]): L.HANDLE[m] for m in L.MODULES}


def check_handles(handles, what):
    for m, h in handles.items():
        n = ctypes.c_size_t()
        st = getattr(lib, "gj_%s_param_count" % m)(h, ctypes.byref(n))
        if st != 0:
            fail("%s: the %s handle is no longer usable (param_count -> %d)" % (what, m, st))


# Non-finite doubles these functions take by their documentation; any other
# acceptance of NaN or an infinity fails the test.
NONFINITE_OK = {
    "gj_dissipation_bstar(arg 1 = inf)": "mu = inf: always stick (dissipation.h)",
    "gj_dissipation_gamma(arg 1 = inf)": "mu = inf",
    "gj_dissipation_gamma_array(arg 1 = inf)": "mu = inf",
    "gj_dissipation_integral(arg 1 = inf)": "mu = inf",
    "gj_euler_a(arg 1 = inf)": "chi in [0, +inf] (euler.h)",
    "gj_euler_theta(arg 1 = inf)": "chi in [0, +inf]",
    "gj_pb_set(arg 2 = inf)": "lambda = inf: the dilute limit (pb.h)",
}
# Functions returning a plain int that is not a status code.
NOT_STATUS = {"gj_version_number"}

calls = 0
codes = Counter()
accepted_nonfinite = []
for fname in sorted(L.SIGNATURES):
    restype, argtypes = L.SIGNATURES[fname]
    if fname in SKIP:
        getattr(lib, fname)(None)  # NULL is a no-op
        calls += 1
        continue
    module = module_of(fname)
    handles = {}
    for m in L.MODULES:
        handles[m] = create(m)
        populate(m, handles[m])
    base = baseline(fname, argtypes, handles)
    trials = [("baseline", list(base))]
    for k, t in enumerate(argtypes):
        for v in alternatives(t, fname in LONG_RUNS):
            a = list(base)
            a[k] = v
            trials.append(("arg %d = %r" % (k, v if not isinstance(v, ctypes.Array) else
                                          "NaN buffer"), a))
        if t is ctypes.c_char_p:
            for v in name_choices(fname, module)[1:] + valid_names(module or "stepper")[1:]:
                a = list(base)
                a[k] = v
                trials.append(("arg %d = %r" % (k, v), a))
    f = getattr(lib, fname)
    for what, a in trials:
        label = "%s(%s)" % (fname, what)
        print(label, flush=True)  # the last line names the call if it crashes
        made = [v.handle_type() for v in a if isinstance(v, Out)]
        a = [ctypes.byref(made[0]) if isinstance(v, Out) else v for v in a]
        ret = f(*a)
        calls += 1
        if restype is L.gj_status and fname not in NOT_STATUS:
            codes[ret] += 1
            if ret not in STATUS:
                fail("%s returned %r, not a status code" % (label, ret))
            owner = handles.get(module) if module else None
            if ret != 0 and owner is not None and a and a[0] is owner:
                msg = getattr(lib, "gj_%s_errmsg" % module)(owner)
                if not msg:
                    fail("%s failed with %d and left no message" % (label, ret))
            if ret == 0 and any(isinstance(v, float) and not math.isfinite(v) for v in a):
                accepted_nonfinite.append(label)
        if fname.endswith("_create") and made:
            h = made[0]
            if (ret == 0) != bool(h):
                fail("%s: status %d but handle %r" % (label, ret, h))
            getattr(lib, fname[:-len("create")] + "destroy")(h if h else None)
    check_handles(handles, fname)
    for m, h in handles.items():
        getattr(lib, "gj_%s_destroy" % m)(h)

print("%d calls on %d functions; status codes returned: %s" %
      (calls, len(L.SIGNATURES), dict(sorted(codes.items()))))
print("%d calls accepted a non-finite double:" % len(accepted_nonfinite))
for a in accepted_nonfinite:
    why = NONFINITE_OK.get(a.split("(")[0] + "(" + a.split("(", 1)[1])
    print("  ", a, "--", why or "NOT DOCUMENTED")
    if why is None:
        fail("%s accepted a non-finite value" % a)
if failures:
    print("%d failure(s)" % len(failures))
    sys.exit(1)
print("ok")
