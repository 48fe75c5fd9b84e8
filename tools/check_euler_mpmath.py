#!/usr/bin/env python3
"""Checks gj_euler_theta/chi/a against mpmath (doc/theory.md, sections 4-5).

Usage: check_euler_mpmath.py BUILD/lib/libgranjet.so [tolerance]
Needs mpmath (Debian: python3-mpmath). Not part of the test suite: the
cmocka tests hold the references they need; this sweeps far more points.
The reference uses the paper's form, ln((1 + s)/(1 - s)) and 1 - cos, at a
working precision raised until both cancellations are harmless.
"""
import ctypes
import random
import sys

import mpmath as mp

mp.mp.dps = 40
EPS = mp.mpf(2) ** -53  # half an ulp at 1: errors are printed in these units


def chi_ref(t):
    t = mp.mpf(t)
    if t == 0:
        return mp.mpf(0)
    extra = int(2 * max(0, -mp.log10(t))) + int(2 * max(0, -mp.log10(mp.pi / 2 - t))) + 10
    with mp.workdps(mp.mp.dps + extra):
        s = mp.sin(t)
        r = 1 - mp.cos(t) + s / mp.pi * mp.log((1 + s) / (1 - s))
    return +r


def dchi_ref(t):
    t = mp.mpf(t)
    return mp.sin(t) + 2 / mp.pi * (mp.cos(t) * mp.atanh(mp.sin(t)) + mp.tan(t))


def theta_ref(chi):
    chi = mp.mpf(chi)
    lo, hi = mp.mpf(0), mp.pi / 2
    c2 = mp.mpf(1) / 2 + 2 / mp.pi
    t = mp.sqrt(chi / c2) if chi < 1.5 else mp.pi / 2 - 2 * mp.exp(-mp.pi / 2 * (chi - 1))
    if not lo < t < hi:
        t = (lo + hi) / 2
    for _ in range(400):
        g = chi_ref(t) - chi
        if g < 0:
            lo = t
        else:
            hi = t
        tn = t - g / dchi_ref(t)
        if tn == t:
            break
        if not lo < tn < hi:
            tn = (lo + hi) / 2
        if abs(tn - t) < mp.mpf(10) ** -33 * t:
            t = tn
            break
        t = tn
    return t


def main():
    lib = ctypes.CDLL(sys.argv[1])
    vp = ctypes.c_void_p
    dp = ctypes.POINTER(ctypes.c_double)
    lib.gj_euler_create.argtypes = [ctypes.POINTER(vp)]
    lib.gj_euler_create.restype = ctypes.c_int
    lib.gj_euler_destroy.argtypes = [vp]
    lib.gj_euler_destroy.restype = None
    lib.gj_euler_set.argtypes = [vp, ctypes.c_char_p, ctypes.c_double]
    lib.gj_euler_set.restype = ctypes.c_int
    for name in ("gj_euler_theta", "gj_euler_chi", "gj_euler_a"):
        getattr(lib, name).argtypes = [vp, ctypes.c_double, dp]
        getattr(lib, name).restype = ctypes.c_int

    h = vp()
    assert lib.gj_euler_create(ctypes.byref(h)) == 0
    if len(sys.argv) > 2:
        assert lib.gj_euler_set(h, b"tolerance", float(sys.argv[2])) == 0
    out = ctypes.c_double()
    rnd = random.Random(1)

    chis = [10 ** rnd.uniform(-300, 1.38) for _ in range(300)]
    chis += [10 ** rnd.uniform(-3, 1.38) for _ in range(300)]
    chis += [1e-300, 1e-100, 1e-20, 1e-8, 1e-4, 0.5, 1, 2, 3, 10, 20, 24]
    worst_abs = worst_rel = worst_a = 0
    for chi in chis:
        assert lib.gj_euler_theta(h, chi, ctypes.byref(out)) == 0
        ref = theta_ref(chi)
        err = abs(mp.mpf(out.value) - ref)
        worst_abs = max(worst_abs, err)
        worst_rel = max(worst_rel, err / ref / EPS)
        assert lib.gj_euler_a(h, chi, ctypes.byref(out)) == 0
        a_ref = 2 * mp.sin(ref / 2) ** 2 / chi
        worst_a = max(worst_a, abs(mp.mpf(out.value) - a_ref) / a_ref / EPS)
    print("theta(chi), %d values of chi in [1e-300, 24]: worst |error| %.3g rad, "
          "worst relative error %.3g x 2^-53" % (len(chis), worst_abs, worst_rel))
    print("A_Euler(chi), same chi: worst relative error %.3g x 2^-53" % worst_a)

    worst = 0
    thetas = [rnd.uniform(0, 1.5707963267948966) for _ in range(300)]
    thetas += [10 ** rnd.uniform(-150, 0) for _ in range(300)]
    for t in thetas:
        assert lib.gj_euler_chi(h, t, ctypes.byref(out)) == 0
        ref = chi_ref(t)
        worst = max(worst, abs(mp.mpf(out.value) - ref) / ref / EPS)
    print("chi(theta), %d values of theta in [1e-150, pi/2): worst relative error %.3g x 2^-53"
          % (len(thetas), worst))
    lib.gj_euler_destroy(h)


if __name__ == "__main__":
    main()
