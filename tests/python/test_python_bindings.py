#!/usr/bin/env python3
"""Tests of the granjet Python module (python/granjet), from Python.

usage: test_python_bindings.py GROUP [GRANJET-THEORY]
The library comes from GRANJET_LIBRARY (meson passes the built one) and the
module from PYTHONPATH. Groups:
  bindings  the declared functions are exactly the exported gj_ symbols, each
            with argtypes and restype, and the declarations match the headers
  errors    granjet.Error carries the code, its name and the handle's message
  handles   close twice, with, __del__, use after close, borrowed targets
  arrays    numpy in and out without copies (skipped, exit 77, without numpy);
            with GRANJET_NO_NUMPY=1 the same calls on plain lists
  theory    values bit for bit equal to granjet-theory's CSV
  jet       a small jet run: Grains + Jet + Target + Boundary + Stepper
  progress  Stepper.advance with a progress callback: called, stops on a
            truthy return; Ctrl-C (a real SIGINT) during a long run stops it
            between steps, raises KeyboardInterrupt, and the state goes on
  analysis  every other wrapper once (field, corr, bhist, cone, target, pb, fit, ...)
  checkpoint  Checkpoint: a jet run saved halfway and loaded into fresh objects
            goes on with the same bits; user bytes; mismatched sets, missing and
            corrupted files, closed handles raise
  loading   library lookup order and the major-version check
  impact    granjet.Impact against granjet-jet (GRANJET-JET as the second
            argument): the same results.json content to the last bit, also
            for a run the CLI stopped and Python resumed from its checkpoint,
            and for one Python saved and loaded; bad input, wrong states,
            lent handles, misuse that must raise (closing while it runs)
Exit status: 0 pass, 1 fail, 77 skipped (meson's SKIP)."""
import ctypes
import gc
import glob
import math
import os
import re
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
from gj_pycheck import SKIP, check, done, failures  # noqa: F401,E402  (shared glue)


if len(sys.argv) < 2:
    sys.exit(__doc__)
GROUP = sys.argv[1]
if not os.environ.get("GRANJET_LIBRARY"):
    sys.exit("GRANJET_LIBRARY is not set (the path of the built libgranjet.so)")

import granjet  # noqa: E402  (after the checks: the import loads the library)
from granjet import _lib as L  # noqa: E402


def expect_error(fn, code, needle, what):
    """fn() must raise granjet.Error with this code and needle in its message."""
    try:
        fn()
    except granjet.Error as e:
        check(e.code == code, "%s: code %d (%s), expected %d" % (what, e.code, e.name, code))
        check(e.name == granjet.status_name(code), "%s: name %r" % (what, e.name))
        check(needle in e.message, "%s: message %r lacks %r" % (what, e.message, needle))
        check(needle in str(e) and e.name in str(e), "%s: str(e) = %r" % (what, str(e)))
        return e
    except Exception as e:  # noqa: BLE001
        check(False, "%s: raised %r instead of granjet.Error" % (what, e))
        return None
    check(False, "%s: no exception" % what)
    return None


def exported_symbols(path):
    out = subprocess.run(["nm", "-D", "--defined-only", path], check=True, text=True,
                         capture_output=True).stdout
    syms = set()
    for line in out.splitlines():
        parts = line.split()
        if len(parts) == 3 and parts[1] in "TDBRVWiu" and parts[2].startswith("gj_"):
            syms.add(parts[2].split("@")[0])
    return syms


# ---- a small C declaration parser, independent of the hand-written table ----
_BASE = {"double": ctypes.c_double, "int": ctypes.c_int, "size_t": ctypes.c_size_t,
         "uint64_t": ctypes.c_uint64, "uint32_t": ctypes.c_uint32, "gj_status": ctypes.c_int,
         "char": ctypes.c_char, "gj_progress_fn": L.PROGRESS_FN}


def c_type(decl):
    """ctypes type of one C parameter or return type ("const double *x")."""
    decl = decl.strip()
    array = decl.endswith("]")
    decl = re.sub(r"\[[^\]]*\]$", "", decl)
    toks = decl.replace("*", " * ").split()
    toks = [t for t in toks if t != "const"]
    stars = toks.count("*") + (1 if array else 0)
    names = [t for t in toks if t != "*"]
    base = names[0]
    if base == "void" and stars == 0:
        return None
    if base == "void" and stars == 1:
        return ctypes.c_void_p
    m = re.fullmatch(r"gj_(\w+)", base)
    if m and m.group(1) in L.HANDLE:
        t = L.HANDLE[m.group(1)]
        stars -= 1
    else:
        t = _BASE[base]
        if base == "char" and stars >= 1 and "const" in decl.split("*")[0]:
            t, stars = ctypes.c_char_p, stars - 1  # const char * is a C string
    for _ in range(stars):
        t = ctypes.POINTER(t)
    return t


def header_declarations():
    inc = os.path.join(HERE, "..", "..", "include", "granjet")
    text = ""
    for f in sorted(os.listdir(inc)):
        if f.endswith(".h"):
            with open(os.path.join(inc, f)) as fh:
                text += fh.read() + "\n"
    text = re.sub(r"/\*.*?\*/", " ", text, flags=re.S)
    decls = {}
    for m in re.finditer(r"GJ_API\s+([^;{#]*?)\b(gj_\w+)\s*\(([^)]*)\)\s*;", text):
        ret, name, args = m.group(1), m.group(2), m.group(3).strip()
        params = [] if args in ("", "void") else [a for a in args.split(",")]
        decls[name] = (c_type(ret + " x"), [c_type(p) for p in params])
    return decls


if GROUP == "bindings":
    path = os.environ["GRANJET_LIBRARY"]
    exported = exported_symbols(path)
    declared = set(granjet.DECLARED)
    missing = sorted(exported - declared)
    stale = sorted(declared - exported)
    print("%d exported gj_ functions, %d declared by the module" % (len(exported),
                                                                  len(declared)))
    check(len(exported) > 200, "nm found only %d gj_ symbols in %s" % (len(exported), path))
    check(not missing, "exported but not declared: %s" % missing)
    check(not stale, "declared but not exported: %s" % stale)
    check(not L.MISSING, "declared but absent when loading: %s" % L.MISSING)
    for name in sorted(declared & exported):
        f = getattr(granjet.lib, name)  # declared names are attributes (set by load())
        rt, at = L.SIGNATURES[name]
        check(f.argtypes is not None, "%s: argtypes not set" % name)
        check(f.restype is rt, "%s: restype %r, declared %r" % (name, f.restype, rt))
        check(list(f.argtypes or []) == list(at), "%s: argtypes differ from the table" % name)
    headers = header_declarations()
    print("%d GJ_API declarations in the headers" % len(headers))
    check(set(headers) == exported,
          "headers vs exports: only in headers %s, only exported %s"
          % (sorted(set(headers) - exported), sorted(exported - set(headers))))
    for name in sorted(set(headers) & declared):
        hrt, hat = headers[name]
        rt, at = L.SIGNATURES[name]
        check(hrt is rt, "%s: restype %r, the header says %r" % (name, rt, hrt))
        check(len(hat) == len(at), "%s: %d argtypes, the header has %d parameters"
              % (name, len(at), len(hat)))
        for i, (h, a) in enumerate(zip(hat, at)):
            check(h is a, "%s: argument %d is %r, the header says %r" % (name, i, a, h))
    # the module's handle classes cover every handle type of the API
    check({c._module for c in granjet.HANDLE_CLASSES} == set(L.MODULES),
          "handle classes vs modules")
    check(granjet.version_number() // 10000 == granjet.EXPECTED_MAJOR, "major version")
    done()

elif GROUP == "errors":
    s = granjet.Stepper()
    e = expect_error(lambda: s.set(mu=-1), granjet.ERR_INVALID, "mu", "Stepper.set(mu=-1)")
    if e is not None:
        check(e.message == s.errmsg(), "Error.message is the handle's errmsg")
        check(e.function == "gj_stepper_set", "Error.function %r" % e.function)
        check(isinstance(e, Exception) and e.code < 0, "Error is an Exception with code < 0")
    check(s.get("mu") == 0.5, "a failed set leaves mu at its default, got %r" % s.get("mu"))
    expect_error(lambda: s.get("no_such"), granjet.ERR_UNKNOWN_PARAM, "no_such",
                 "unknown parameter")
    expect_error(lambda: s.set_text("eps", "abc"), granjet.ERR_PARSE, "abc", "set_text parse")
    s.set(mu=0.25, eps=0.5)
    check((s.get("mu"), s.get("eps")) == (0.25, 0.5), "set by name with two keywords")
    g = granjet.Grains()
    expect_error(lambda: g.add([0.0, 1.0], [0.0, float("nan")], [1.0, 1.0]),
                 granjet.ERR_INVALID, "y", "Grains.add with a NaN")
    check(len(g) == 0, "a failed add adds nothing")
    expect_error(lambda: g.remove(12345), granjet.ERR_INVALID, "12345", "remove unknown id")
    d = granjet.Dissipation()
    expect_error(lambda: d.integral(-1.0), granjet.ERR_INVALID, "mu", "D(mu = -1)")
    pb = granjet.Pb()
    expect_error(lambda: pb.set(lambda_=1), granjet.ERR_UNKNOWN_PARAM, "lambda_",
                 "a misspelt keyword is the library's unknown parameter")
    expect_error(lambda: pb.set(**{"lambda": 1.5}), granjet.ERR_INVALID, "lambda",
                 "lambda below the dense limit")
    b = granjet.Boundary()
    expect_error(lambda: b.set(rule="sideways"), granjet.ERR_PARSE, "sideways",
                 "an unknown choice name")
    # arrays of different lengths are caught before the call
    try:
        g.add([0.0, 3.0], [0.0], [1.0, 1.0])
        check(False, "mismatched lengths accepted")
    except ValueError as err:
        check("y" in str(err), "mismatched lengths: %r" % err)
    # a handle of the wrong kind is a TypeError from ctypes, not a crash
    try:
        granjet.lib.gj_stepper_advance(pb._handle(), g._handle(), 1)
        check(False, "a gj_pb* accepted as a gj_stepper*")
    except ctypes.ArgumentError:
        pass
    check(granjet.strerror(granjet.ERR_RANGE) != "", "strerror")
    check(granjet.status_name(0) == "GJ_OK" and granjet.status_name(12345) is None,
          "status_name")
    done()

elif GROUP == "handles":
    for cls in granjet.HANDLE_CLASSES:
        h = cls()
        names = h.params()
        check(len(names) >= 1, "%s has parameters" % cls.__name__)
        for n in names:
            info = h.param_info(n)
            check(info["kind"] in ("real", "integer", "choice"), "%s.%s kind" % (cls.__name__, n))
            v = h.get(n)
            check(isinstance(v, float), "%s.get(%r) -> %r" % (cls.__name__, n, v))
            h.set(**{n: v})  # every default can be set back
            check(h.get_text(n) != "", "%s.get_text(%r)" % (cls.__name__, n))
        h.close()
        check(h.closed, "%s.closed after close" % cls.__name__)
        h.close()  # twice: a no-op
        for call in (lambda: h.params(), lambda: h.get(names[0]), lambda: h.errmsg(),
                     lambda: h.set(**{names[0]: 1.0})):
            try:
                call()
                check(False, "%s: a call after close did not raise" % cls.__name__)
            except granjet.ClosedHandleError:
                pass
        with cls() as w:
            check(not w.closed, "%s open inside with" % cls.__name__)
        check(w.closed, "%s closed after with" % cls.__name__)
        w.__del__()  # the finaliser after close: nothing happens
        del w
        x = cls()
        del x  # the finaliser frees an open handle
        gc.collect()
    # an exception inside with still closes
    try:
        with granjet.Euler() as e:
            raise RuntimeError("boom")
    except RuntimeError:
        pass
    check(e.closed, "with closes on an exception")
    # a target closed while a stepper borrows it: the stepper is detached
    g = granjet.Grains()
    g.add([0.0], [20.0], [1.0], vy=[-1.0])
    s, t, b = granjet.Stepper(), granjet.Target(width=10), granjet.Boundary(rule="slip")
    s.attach(t, b)
    t.close()
    s.advance(g, 20)  # would touch freed memory if still attached
    check(s._target is None and s._boundary is None, "closing the target detached the stepper")
    s.attach(None, b)  # exits only
    s.close()
    b.close()
    # a Grains passed after close
    g.close()
    try:
        granjet.Stepper().advance(g, 1)
        check(False, "advance with closed grains")
    except granjet.ClosedHandleError:
        pass
    choices = granjet.Boundary().param_info("rule").get("choices")
    check(choices == ["slip", "stick", "frictional"], "rule choices %r" % choices)
    done()

elif GROUP == "arrays":
    np = None
    if not os.environ.get("GRANJET_NO_NUMPY"):
        try:
            import numpy as np
        except ImportError:
            print("SKIP: numpy is not installed (the list path is tested by arrays-nonumpy)")
            sys.exit(SKIP)
    check(granjet.HAVE_NUMPY == (np is not None), "HAVE_NUMPY %r" % granjet.HAVE_NUMPY)
    d = granjet.Dissipation(eps=0.9, **{"lambda": 2.0})
    mus = [0.0, 0.1, 0.5, 1.0, math.inf]
    D, err, bs = d.integral_array(np.array(mus) if np is not None else mus)
    for i, mu in enumerate(mus):
        one = d.integral(mu)
        check((D[i], err[i], bs[i]) == one, "integral_array[%d] == integral(%g)" % (i, mu))
    check(abs(D[0] - (1 - 0.81) / 2) < 1e-15, "D(0) = (1 - eps^2)/2: %r" % D[0])
    g = granjet.Grains()
    xs = [0.0, 3.0, 6.0, 9.0]
    ids = g.add(xs, [1.0] * 4, [1.0] * 4, vx=[1.0, 2.0, 3.0, 4.0])
    check(list(ids) == [0, 1, 2, 3], "ids %r" % (ids,))
    check(list(g.get_column("x")) == xs and list(g.get_column("vx")) == [1.0, 2.0, 3.0, 4.0],
          "get_column round trip")
    check(list(g.get_column("m")) == [1.0] * 4 and list(g.get_column("I")) == [0.5] * 4,
          "mass and inertia from the parameters")
    g.set_column("w", [0.5] * 4)
    check(list(g.get_column("w")) == [0.5] * 4, "set_column")
    g.freeze(2)
    check(list(g.flags()) == [0, 0, granjet.GRAIN_FROZEN, 0], "flags %r" % (g.flags(),))
    g.remove_many([0, 3])
    check(sorted(g.ids()) == [1, 2], "remove_many")
    f = granjet.Fit()
    coef, cov, chi2 = f.line([0.0, 1.0, 2.0], [1.0, 0.5, 0.0], [0.1, 0.1, 0.1])
    check(abs(coef[0] - 1.0) < 1e-14 and abs(coef[1] - 0.5) < 1e-14 and chi2 < 1e-20,
          "fit line %r" % (coef,))
    if np is not None:
        check(all(isinstance(a, np.ndarray) for a in (D, err, bs, ids)),
              "outputs are numpy arrays")
        a = np.linspace(0.0, 1.0, 11)
        conv = granjet._core._In(a)
        check(conv.keep is a, "a float64 C-contiguous array is passed without a copy")
        check(conv.ptr.contents.value == 0.0 and
              ctypes.addressof(conv.ptr.contents) == a.ctypes.data, "same buffer")
        strided = np.linspace(0.0, 1.0, 22)[::2]
        gs = d.gamma_array(0.5, strided)
        ref = [d.gamma(0.5, v) for v in strided]
        check(list(gs) == ref, "non-contiguous input converted correctly")
        ints = d.gamma_array(0.5, np.array([0, 1]))
        check(list(ints) == [d.gamma(0.5, 0.0), d.gamma(0.5, 1.0)], "int array converted")
    else:
        check(all(isinstance(a, list) for a in (D, err, bs, ids)), "outputs are lists")
        check(list(d.gamma_array(0.5, (0.0, 1.0))) == [d.gamma(0.5, 0.0), d.gamma(0.5, 1.0)],
              "a tuple as input")
    done()

elif GROUP == "theory":
    if len(sys.argv) < 3:
        sys.exit("theory needs the path of granjet-theory")
    exe = sys.argv[2]

    def csv(*args):
        out = subprocess.run([exe] + list(args), check=True, text=True,
                             capture_output=True).stdout.strip().splitlines()
        return [[float(v) for v in line.split(",")] for line in out[1:]]

    mus = ["0", "1e-3", "0.1", "0.5", "1", "10", "inf"]
    for lam in ("2", "2.1", "10"):
        for eps, energy in (("0.9", "translational"), ("0.5", "total")):
            rows = csv("dissipation", "--mu", ",".join(mus), "--eps", eps, "--lambda", lam,
                       "--energy", energy)
            with granjet.Dissipation(eps=float(eps), energy=energy) as d:
                d.set(**{"lambda": float(lam)})
                D, _, bs = d.integral_array([float(m) for m in mus])
                for i, row in enumerate(rows):
                    one = d.integral(row[0])
                    check(row[1] == D[i] == one[0],
                          "D(%g) at lambda %s, eps %s: C %r, Python %r / %r"
                          % (row[0], lam, eps, row[1], D[i], one[0]))
                    check(row[3] == bs[i] == one[2], "b*(%g): %r vs %r" % (row[0], row[3], bs[i]))
    for lam in ("2", "2.1", "inf"):
        rows = csv("pb", "--lambda", lam, "--bins", "20")
        with granjet.Pb() as p:
            p.set(**{"lambda": float(lam)})
            h = p.histogram(20)
            check([r[3] for r in rows] == list(h), "P(b) histogram at lambda %s" % lam)
            dens = p.density(0.5)
            check(dens > 0 and math.isfinite(dens), "density %r" % dens)
    chis = [0.01, 0.5, 1.0, 2.0, 30.0]
    rows = csv("euler", "--chi", ",".join(repr(c) for c in chis))
    with granjet.Euler() as e:
        th, a = e.eval(chis)
        for i, row in enumerate(rows):
            check(row[2] == a[i] == e.a(chis[i]), "A_Euler(%g): %r vs %r" % (chis[i], row[2], a[i]))
            check(row[1] == th[i] * (180.0 / math.pi), "theta(%g) in degrees" % chis[i])
    rows = csv("cone", "--ab", "0.35", "--chi", "0.25,0.5,1")
    with granjet.Cone() as c:
        for row in rows:
            psi = c.psi0_from_ab(0.35, row[0])
            small = c.psi0_from_ab_small(0.35, row[0])
            check(row[1] == psi * (180.0 / math.pi) and row[2] == small * (180.0 / math.pi),
                  "cone Psi0 at chi %g: %r vs %r" % (row[0], row[1], psi))
    done()

elif GROUP == "jet":
    # D_j = 20 radii, a square target of side 10, stick; phi 0.6 keeps the jet
    # loose, so that (without the nozzle of granjet-jet) the impact does not
    # reach the inlet through a jammed column.
    gr = granjet.Grains()
    jet = granjet.Jet(width=20, y_inject=100, block_length=24, seed=3, phi=0.6)
    tg = granjet.Target(width=10)
    bd = granjet.Boundary(rule="stick", ymin=-12, xmin=-25, xmax=25)
    st = granjet.Stepper(dt=0.05, mu=0.5)
    st.attach(tg, bd)
    jet.fill(gr, 8)
    check(len(gr) > 0, "the fill added grains")
    steps = 600
    for i in range(steps):
        st.advance(gr, 1)
        jet.feed(gr, st.diagnostic("dt"))
    n = len(gr)
    injected = jet.injected_count()
    deleted = st.diagnostic("deleted_total")
    frozen = sum(1 for f in gr.flags() if f & granjet.GRAIN_FROZEN)
    print("%d steps: %d grains, %d injected, %d deleted, %d frozen"
          % (steps, n, injected, deleted, frozen))
    check(n > 0, "grains in the domain")
    check(injected == n + deleted, "bookkeeping: injected %d != %d + %d" % (injected, n, deleted))
    check(deleted > 0, "some grains left the domain")
    check(frozen > 0, "stick froze grains on the target")
    check(st.diagnostic("steps") == steps, "steps diagnostic")
    ys = gr.get_column("y")
    check(min(ys) >= -12 - 1e-9, "no grain below the exit: %r" % min(ys))
    done()

elif GROUP == "progress":
    import signal
    import threading

    def gas(n=400):
        g = granjet.Grains()
        side = 40.0
        xs = [2.0 * (k % 20) + 1.0 for k in range(n)]
        ys = [2.0 * (k // 20) + 1.0 for k in range(n)]
        vx = [math.sin(1.3 * k) for k in range(n)]
        vy = [math.cos(0.7 * k) for k in range(n)]
        g.add(xs, ys, [0.9] * n, vx=vx, vy=vy)
        s = granjet.Stepper(dt=0.01, box_x=side, box_y=side, sweeps=10, tolerance=1e-3)
        return g, s

    g, s = gas()
    seen = []
    done_steps = s.advance(g, 10, progress=lambda d, t: seen.append((d, t)), every=4)
    check(seen == [(4, 10), (8, 10), (10, 10)], "progress calls: %r" % seen)
    check(done_steps == 10, "advance returns the steps done: %r" % done_steps)
    done_steps = s.advance(g, 10, progress=lambda d, t: d >= 3)
    check(done_steps == 3 and s.diagnostic("steps") == 13, "a truthy return stops: %d, %g"
          % (done_steps, s.diagnostic("steps")))
    try:
        s.advance(g, 5, progress=lambda d, t: None, every=0)
        check(False, "every=0 with a callback is refused")
    except ValueError:
        pass
    try:
        s.advance(g, 10, progress=lambda d, t: 1 / 0)
        check(False, "an exception in progress propagates")
    except ZeroDivisionError:
        pass
    check(s.diagnostic("steps") == 14, "it stopped after the first step: %g"
          % s.diagnostic("steps"))
    # The same steps with and without a callback: the same bits.
    g2, s2 = gas()
    s2.advance(g2, 14)
    check(list(g.get_column("x")) == list(g2.get_column("x")), "callback changes no bit")

    # A real Ctrl-C in the middle of a long run.
    before = s.diagnostic("steps")
    timer = threading.Timer(0.3, os.kill, (os.getpid(), signal.SIGINT))
    timer.start()
    interrupted = False
    try:
        s.advance(g, 10 ** 7)
    except KeyboardInterrupt:
        interrupted = True
    timer.cancel()
    ran = s.diagnostic("steps") - before
    print("Ctrl-C after %d steps" % ran)
    check(interrupted, "Ctrl-C raised KeyboardInterrupt")
    check(0 < ran < 10 ** 7, "stopped between steps: %d" % ran)
    check(len(g) == 400 and all(math.isfinite(v) for v in g.get_column("x")),
          "grains intact after Ctrl-C")
    check(s.advance(g, 5) == 5, "the stepper goes on after Ctrl-C")
    check(signal.getsignal(signal.SIGINT) is signal.default_int_handler,
          "Python's own SIGINT handler is back")
    done()

elif GROUP == "analysis":
    # every wrapper not met above, once, on small known inputs
    # a triangular lattice of spacing 2.2 (rows 0..19) for Grains, Field, Corr
    xs, ys = [], []
    for j in range(20):
        for i in range(20):
            xs.append(-22.0 + 2.2 * i + (1.1 if j % 2 else 0.0))
            ys.append(60.0 + 2.2 * math.sqrt(3) / 2 * j)
    g = granjet.Grains()
    g.reserve(1000)
    check(g.capacity() >= 1000, "reserve")
    ids = g.add(xs, ys, [1.0] * len(xs), vy=[-1.0] * len(xs))
    check(len(g) == 400 and g.id_at(g.index_of(ids[7])) == ids[7], "index_of / id_at")
    g.sort_spatial(4.0)
    check(sorted(g.ids()) == list(range(400)), "sort keeps the ids")
    t, r = g.kinetic_energy()
    px, py, _ = g.momentum()
    check(t == 200.0 and r == 0.0 and px == 0.0 and py == -400.0, "energy %r momentum %r"
          % ((t, r), (px, py)))
    g.set_flags([0] * 400)
    g.unfreeze(3)
    f = granjet.Field(x_min=-20, x_max=20, y_min=60, y_max=90, nx=10, ny=6)
    f.accumulate(g)
    check(f.frame_count() == 1, "field frames")
    vy = f.result("vy")
    check(len(f.cell_x()) == 10 and len(f.cell_y()) == 6, "cell centres")
    flat = [v for row in vy for v in row] if hasattr(vy, "shape") else vy
    check(len(flat) == 60 and all(v == -1.0 for v in flat), "vy field %r" % (flat[:3],))
    coord, value = f.profile("longitudinal")
    check(len(coord) == 6 and all(v == -1.0 for v in value), "longitudinal profile")
    f.reset()
    c = granjet.Corr(r_max=8, bins=40, x_min=-22, x_max=22, y_min=60, y_max=96)
    c.accumulate(g)
    c.accumulate_array(xs, ys)
    frames, centres = c.frame_count()
    check(frames == 2 and centres > 0, "corr frames %r" % ((frames, centres),))
    gr = c.result("g")
    rr = c.result("r")
    check(len(gr) == 40 and len(rr) == 40, "corr results")
    rp, gp = c.peaks()
    check(len(rp) >= 1 and abs(rp[0] - 2.2) < 0.2, "first peak at the lattice spacing: %r"
          % (list(rp),))
    rp2, gp2 = c.find_peaks(rr, gr)
    check(list(rp2) == list(rp) and list(gp2) == list(gp), "find_peaks on the same curve")
    c.set(decay_skip=0)
    peaks_r = [2.0, 4.0, 6.0, 8.0]
    ell, ell_err, amp, used = c.fit_decay(peaks_r, [1 + math.exp(-v / 3.0) for v in peaks_r])
    check(abs(ell - 3.0) < 1e-9 and used == 4, "fit_decay ell %r used %r" % (ell, used))
    c.reset()
    b = granjet.Bhist(bins=10)
    vals = [(k + 0.5) / 1000 for k in range(1000)]
    b.accumulate(vals)
    check(b.sample_count() == 1000, "bhist total")
    check(len(b.result("edges")) == 11 and list(b.result("count")) == [100.0] * 10,
          "bhist edges and counts")
    chi2, dof, p = b.compare(math.inf)
    check(chi2 < 1e-12 and dof == 9 and p > 0.99, "uniform b vs lambda = inf: %r"
          % ((chi2, dof, p),))
    check(b.compare_probs([0.1] * 10)[0] < 1e-12, "compare_probs")
    check(abs(b.lambda_from_phi(0.82, 0.0) - 2.103) < 1e-3, "lambda_from_phi")
    b.reset()
    co = granjet.Cone(chi=0.5, mode="downstream", cut_y=0)
    psi, sel = co.estimate([1.0, -1.0], [-1.0, -1.0], [1.0, -1.0], [-1.0, -1.0])
    check(abs(psi - math.pi / 4) < 1e-15 and sel == 2, "cone estimate %r" % psi)
    for k in range(2):
        co.accumulate_array([1.0, -1.0], [-1.0, -1.0], [1.0, -1.0], [-1.0, -1.0], m=[1.0, 1.0])
        check(co.open_count() == 2, "open count")
        co.close_window()
    check(co.window_count() == 2 and co.window(1)[0] == psi, "windows")
    pm, ps, am, ast = co.result()
    check(pm == psi and ps == 0.0 and am == co.ab_from_psi0(psi, 0.5), "summary")
    check(abs(co.ab_from_psi0_small(0.1, 0.5) - 0.01) < 1e-15, "ab small")
    co.reset()
    tg = granjet.Target(shape="disc", radius=5)
    d, nx, ny = tg.distance(10.0, 0.0)
    check((d, nx, ny) == (5.0, 1.0, 0.0), "disc distance %r" % ((d, nx, ny),))
    da, _, _ = tg.distance_array([10.0, 0.0], [0.0, 7.0])
    check(list(da) == [5.0, 2.0], "distance_array %r" % (list(da),))
    check(tg.bounds() == (-5.0, -5.0, 5.0, 5.0), "bounds %r" % (tg.bounds(),))
    pb = granjet.Pb()
    counts = pb.sample(1, 10000, 10)
    check(sum(int(v) for v in counts) == 10000, "pb sample counts")
    prob, err = pb.bin_polydisperse(0.0, 1.0)
    check(abs(prob - 1.0) < 1e-12, "polydisperse total probability %r" % prob)
    check(abs(pb.bin(0.0, 1.0) - 1.0) < 1e-15, "pb bin")
    ft = granjet.Fit()
    x = [0.1, 0.2, 0.3, 0.1, 0.2, 0.3]
    y = [1.0 - 2 * v for v in x[:3]] + [0.8 - 2 * v for v in x[3:]]
    coef, cov, chi2 = ft.joint(x, y, [0.01] * 6, [0, 0, 0, 1, 1, 1])
    check(abs(coef[0] - 1.0) < 1e-12 and abs(coef[1] - 0.8) < 1e-12 and
          abs(coef[2] - 2.0) < 1e-12 and len(cov) == 9, "joint fit %r" % (list(coef),))
    dchi2, pchi2, fstat, pf = ft.shared_slope_test(x, y, [0.01] * 6, [0, 0, 0, 1, 1, 1])
    check(dchi2 < 1e-12 and pchi2 > 0.99, "shared slope test %r" % ((dchi2, pchi2),))
    e = granjet.Euler()
    check(abs(e.chi(e.theta(0.5)) - 0.5) < 1e-14, "euler chi(theta)")
    s = granjet.Stepper(record_collisions=1)
    g2 = granjet.Grains()
    g2.add([0.0, 3.0], [0.0, 0.0], [1.0, 1.0], vx=[1.0, -1.0])
    s.advance(g2, 100)
    rec = s.collisions()
    check(s.collision_count() == 1 and len(rec["b"]) == 1 and abs(rec["b"][0]) < 1e-12 and
          sorted([int(rec["id_a"][0]), int(rec["id_b"][0])]) == [0, 1] and rec["pn"][0] > 0,
          "collision record of a head-on pair: %r" % (rec,))
    s.reset()
    check(s.diagnostic("steps") == 0, "stepper reset")
    j = granjet.Jet(width=20)
    j.reset()
    check(j.diagnostic("time") == 0.0, "jet diagnostic")
    g.remove(ids[0])
    g.clear()
    check(len(g) == 0, "clear")
    done()

elif GROUP == "checkpoint":
    import tempfile

    def scene():
        gr = granjet.Grains()
        jet = granjet.Jet(width=20, y_inject=60, block_length=24, seed=5, phi=0.6)
        tg = granjet.Target(width=10)
        bd = granjet.Boundary(rule="slip", ymin=0, xmin=-14, xmax=14)
        st = granjet.Stepper(dt=0.02, mu=0.5)
        st.attach(tg, bd)
        cone = granjet.Cone(cut_y=100, mode="downstream")
        return gr, jet, tg, bd, st, cone

    def register(objs):
        gr, jet, tg, bd, st, cone = objs
        return granjet.Checkpoint(fsync=0).add(gr).add(jet).add(tg).add(bd).add(st) \
            .add(cone, "measure")

    def run(objs, steps):
        gr, jet, tg, bd, st, cone = objs
        for _ in range(steps):
            st.advance(gr, 1)
            jet.feed(gr, st.diagnostic("dt"))
            cone.accumulate(gr)

    def state(objs):
        gr, jet, tg, bd, st, cone = objs
        out = [list(gr.ids()), list(gr.flags())]
        out += [list(gr.get_column(f)) for f in granjet.COLUMNS]
        out += [st.diagnostic(n) for n in ("time", "steps", "deleted_total", "contacts")]
        out += [jet.injected_count(), jet.diagnostic("pending"), cone.open_count()]
        return out

    ref = scene()
    ref[1].fill(ref[0], 5.2)
    run(ref, 120)
    a = scene()
    a[1].fill(a[0], 5.2)
    run(a, 60)
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "run.gjk")
        ck = register(a)
        check(len(ck) == 6, "six handles registered, got %d" % len(ck))
        ck.user_data = b"step=60\0"
        ck.save(path)
        check(os.path.getsize(path) > 1000, "a checkpoint was written")
        # fresh objects, parameters left at their defaults: the load brings them
        gr = granjet.Grains()
        jet, tg, bd = granjet.Jet(), granjet.Target(), granjet.Boundary()
        st = granjet.Stepper()
        st.attach(tg, bd)
        cone = granjet.Cone()
        b = (gr, jet, tg, bd, st, cone)
        ck2 = register(b)
        check(ck2.user_data == b"", "no user bytes before the load")
        ck2.load(path)
        check(ck2.user_data == b"step=60\0", "user bytes %r" % ck2.user_data)
        check(jet.get("width") == 20 and bd.get_text("rule") == "slip" and st.get("dt") == 0.02,
              "parameters restored")
        run(b, 60)
        check(state(b) == state(ref), "run(60) + save + load + run(60) == run(120), bit for bit")
        # errors: a set that differs, a missing file, a corrupted one, a closed handle
        ck3 = granjet.Checkpoint().add(granjet.Grains())
        expect_error(lambda: ck3.load(path), granjet.ERR_STATE, "no such handle is registered",
                     "load into another set of handles")
        expect_error(lambda: ck3.load(os.path.join(d, "none.gjk")), granjet.ERR_IO,
                     "No such file", "load a missing file")
        with open(path, "r+b") as f:
            f.seek(100)
            byte = f.read(1)
            f.seek(100)
            f.write(bytes([byte[0] ^ 0xFF]))
        before = state(b)
        expect_error(lambda: ck2.load(path), granjet.ERR_PARSE, "corrupted", "a flipped byte")
        check(state(b) == before, "a failed load changes nothing")
        expect_error(lambda: ck2.save(os.path.join(d, "no", "dir.gjk")), granjet.ERR_IO,
                     "creating a temporary file beside it", "save into a missing directory")
        try:
            ck2.add(granjet.Pb())
            check(False, "a Pb cannot be registered")
        except TypeError:
            pass
        cone.close()
        try:
            ck2.save(path)
            check(False, "save with a closed registered handle")
        except granjet.ClosedHandleError:
            pass
        ck2.clear()
        check(len(ck2) == 0, "clear")
    done()

elif GROUP == "loading":
    pkg_parent = os.path.dirname(os.path.dirname(os.path.abspath(granjet.__file__)))

    def py(code, **env):
        e = dict(os.environ, PYTHONPATH=pkg_parent)
        for k, v in env.items():
            if v is None:
                e.pop(k, None)
            else:
                e[k] = v
        return subprocess.run([sys.executable, "-c", code], text=True, capture_output=True,
                              env=e)

    check(os.path.samefile(granjet.library_path, os.environ["GRANJET_LIBRARY"]),
          "GRANJET_LIBRARY is used first: %s" % granjet.library_path)
    r = py("import granjet", GRANJET_LIBRARY="/nonexistent/libgranjet.so")
    check(r.returncode != 0 and "LibraryNotFound" in r.stderr and "/nonexistent" in r.stderr
          and "GRANJET_LIBRARY" in r.stderr, "a bad GRANJET_LIBRARY: %r" % r.stderr[-300:])
    # without GRANJET_LIBRARY: a build tree above the package, if there is one
    # (meson's build directory may lie elsewhere), else the installed library
    r = py("import granjet; print(granjet.library_path)", GRANJET_LIBRARY=None)
    above, d = [], os.path.dirname(os.path.abspath(granjet.__file__))
    while True:
        above += glob.glob(os.path.join(d, "build*", "lib", "libgranjet.so*"))
        if os.path.dirname(d) == d:
            break
        d = os.path.dirname(d)
    print("without GRANJET_LIBRARY:", r.stdout.strip() or r.stderr.strip().splitlines()[-1])
    if r.returncode == 0:
        check("libgranjet" in r.stdout, "loaded %r" % r.stdout)
    else:
        check("LibraryNotFound" in r.stderr and not above,
              "no library found although a build tree is above: %r" % r.stderr[-300:])
    # a major version other than the module's: a clear error naming both
    r = py("import granjet._lib as L; L.EXPECTED_MAJOR = 99; L.load()")
    check(r.returncode != 0 and "VersionMismatch" in r.stderr and "99" in r.stderr
          and granjet.version() in r.stderr, "version mismatch: %r" % r.stderr[-300:])
    done()

elif GROUP == "impact":
    import json
    import shutil
    import tempfile
    cli = sys.argv[2]
    tmp = tempfile.mkdtemp(prefix="gj-py-impact-")

    def cli_run(*args):
        r = subprocess.run([cli, "--quiet", *args], capture_output=True, text=True, timeout=300)
        return r.returncode

    def plain(d):
        """results.json's content without what belongs to a process or a directory."""
        d = dict(d)
        d.pop("timing")
        d["parameters"] = dict(d["parameters"], out=None)
        return d

    try:
        out = os.path.join(tmp, "cli")
        check(cli_run("--dj", "20", "--out", out) == 0, "granjet-jet --dj 20")
        with open(os.path.join(out, "results.json")) as f:
            ref = json.load(f)
        imp = granjet.Impact(dj=20, chi=0.5, rule="stick", mu=0.5, seed=1)
        res = imp.run()
        check(plain(res) == plain(ref), "Impact(dj=20, ...).run() is granjet-jet's results.json")
        for name, key in (("psi0_deg_mean", "psi0_deg_mean"), ("psi0_deg_std", "psi0_deg_std"),
                          ("a_minus_b_mean", "a_minus_b_mean"), ("a_minus_b_std", "a_minus_b_std")):
            check(imp.result(name) == ref["cone"][key], "%s to the last bit" % name)
        expect_error(lambda: imp.advance(1), granjet.ERR_STATE, "the run is finished",
                     "advance after the end")
        imp.write_results(os.path.join(tmp))
        with open(os.path.join(tmp, "results.json")) as f:
            check(plain(json.load(f)) == plain(ref), "write_results writes the same results")
        # resumed: the CLI stopped at step 3000 with a checkpoint, Python goes on
        stopped = os.path.join(tmp, "stopped")
        check(cli_run("--dj", "20", "--checkpoint-every", "1000", "--vtk-every", "2000",
                      "--stop-after-steps", "3000", "--out", stopped) == 3, "a stopped CLI run")
        half = granjet.Impact.load(os.path.join(stopped, "checkpoint.gjk"))
        check(half.result("steps") == 3000, "loaded at step %s" % half.result("steps"))
        check(plain(half.run()) == plain(ref), "the CLI's checkpoint, run on from Python")
        # saved and loaded by Python, with a progress callback that stops it
        a = granjet.Impact(dj=20)
        calls = []
        check(a.run(progress=lambda done, total: calls.append((done, total)) or done >= 1234,
                    every=100) is None, "a stopped run() returns None")
        check(a.result("steps") == 1300 and [d for d, _ in calls] == list(range(100, 1301, 100))
              and all(d <= t for d, t in calls), "progress every 100 steps: %s" % calls[-2:])
        path = os.path.join(tmp, "py.gjk")
        a.save(path)
        b = granjet.Impact.load(path)
        while not b.advance(1000):
            pass
        check(plain(b.results()) == plain(ref), "saved at step 1300 and loaded: the same results")
        check(b.params()[0] == "dj" and b.get("dj") == 20, "the parameters come from the file")
        # bad input and wrong states
        expect_error(lambda: granjet.Impact(dj=5), granjet.ERR_INVALID, "dj must be in",
                     "dj out of bounds")
        expect_error(lambda: granjet.Impact(rule="sideways"), granjet.ERR_PARSE, "sideways",
                     "an unknown rule")
        expect_error(lambda: granjet.Impact(chi=float("nan")), granjet.ERR_INVALID, "nan",
                     "chi NaN")
        c = granjet.Impact(dj=8)
        expect_error(lambda: c.result("psi0_deg_mean"), granjet.ERR_STATE, "not steady yet",
                     "a result before the steady state")
        expect_error(lambda: c.result("bogus"), granjet.ERR_UNKNOWN_PARAM, "no result named",
                     "an unknown result")
        expect_error(lambda: c.write_results(tmp), granjet.ERR_STATE, "has not started",
                     "results before the start")
        expect_error(lambda: granjet.Impact(mu_t=0.1).start(), granjet.ERR_INVALID,
                     "only apply to rule frictional", "mu_t without the frictional rule")
        c.advance(10)
        expect_error(lambda: c.set(dj=9), granjet.ERR_STATE, "cannot change", "a parameter after the start")
        expect_error(lambda: granjet.Impact.load(os.path.join(tmp, "missing.gjk")), granjet.ERR_IO,
                     "missing.gjk", "load of a missing file")
        # the lent handles: read, guarded, closed with the experiment
        g, stp = c.grains, c.stepper
        check(g is c.grains and len(g) > 0 and "lent" in repr(g), "lent grains %r" % g)
        try:
            stp.attach(None, None)
            check(False, "attach on the lent stepper raised nothing")
        except ValueError:
            pass
        try:
            granjet.Checkpoint().add(g)
            check(False, "registering a lent handle raised nothing")
        except ValueError:
            pass
        stp.set(slop=0.01)
        expect_error(lambda: c.advance(1), granjet.ERR_STATE, "the stepper's slop is 0.01",
                     "a changed lent handle")
        stp.set(slop=0.005)
        check(c.advance(1) is False, "undone, it goes on")
        g.close()
        check(len(c.grains) > 0, "a closed lent wrapper is lent anew")
        g = c.grains
        c.close()
        check(g.closed, "closing the experiment closes its lent handles")
        try:
            len(g)
            check(False, "a lent handle of a closed experiment answered")
        except granjet.ClosedHandleError:
            pass
        # misuse from the progress callback: refused, never a crash
        d = granjet.Impact(dj=8)
        seen = []

        def bad_callback(done, total):
            for call in (d.close, lambda: d.advance(1), lambda: d.run()):
                try:
                    call()
                except RuntimeError as e:
                    seen.append(str(e))
            return done >= 5

        ck_path = os.path.join(tmp, "d.gjk")
        ck = granjet.Checkpoint().add(d)

        def ck_callback(done, total):
            for call in (lambda: ck.save(ck_path), lambda: ck.load(ck_path)):
                try:
                    call()
                except RuntimeError as e:
                    seen.append(str(e))
            return 0

        d.run(progress=bad_callback)
        check(len(seen) == 15 and not d.closed and d.result("steps") == 5,
              "close, advance and run from the callback raise: %s" % seen[:3])
        del seen[:]
        d.run(progress=lambda done, total: ck_callback(done, total) or done >= 8)
        check(len(seen) == 3 and d.result("steps") == 8 and "running" in seen[0],
              "a checkpoint load from the callback raises, a save does not: %s" % seen[:2])
        e = granjet.Impact(dj=8)
        ck2 = granjet.Checkpoint().add(e)
        ck2.load(ck_path)
        check(e.result("steps") == 8, "the save from the callback holds step 8: %s"
              % e.result("steps"))
        ck2.close()
        e.close()
        ck.close()
        d.close()
        # the file handle
        with granjet.File() as f:
            f.open(os.path.join(tmp, "note.txt"))
            f.write("text")
            f.commit()
            expect_error(f.commit, granjet.ERR_STATE, "no file is open", "commit twice")
            check(f.remove_stale(tmp) == 0, "nothing stale")
        with open(os.path.join(tmp, "note.txt")) as fh:
            check(fh.read() == "text", "File wrote its file")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    done()

else:
    sys.exit("unknown group %r" % GROUP)
