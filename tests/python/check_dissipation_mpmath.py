#!/usr/bin/env python3
"""D(mu) against an independent 30-digit mpmath quadrature, through ctypes.

usage: check_dissipation_mpmath.py LIBGRANJET.so
Covers the extremes: lambda within ulps of the dense limit, mu from 1e-8 to
1e300 and inf, eps 0..1, q and beta0 at their ends, both energy conventions.
Fails if the relative error exceeds 1e-12 or the library's error estimate is
smaller than the actual error."""
import ctypes
import math
import sys

import mpmath as mp

mp.mp.dps = 30
lib = ctypes.CDLL(sys.argv[1])
H = ctypes.c_void_p
lib.gj_dissipation_create.argtypes = [ctypes.POINTER(H)]
lib.gj_dissipation_set.argtypes = [H, ctypes.c_char_p, ctypes.c_double]
lib.gj_dissipation_integral.argtypes = [H, ctypes.c_double, ctypes.POINTER(ctypes.c_double),
                                        ctypes.POINTER(ctypes.c_double),
                                        ctypes.POINTER(ctypes.c_double)]
lib.gj_dissipation_errmsg.restype = ctypes.c_char_p
lib.gj_dissipation_errmsg.argtypes = [H]
h = H()
assert lib.gj_dissipation_create(ctypes.byref(h)) == 0


def reference(lam, mu, eps, q, beta0, total):
    L = mp.mpf(lam) / 2
    e = 1 - mp.mpf(eps) ** 2
    a = mp.inf if math.isinf(mu) else mp.mpf(mu) * (1 + mp.mpf(eps))
    k = (1 + mp.mpf(beta0)) * mp.mpf(q)
    stick_b2 = (1 - mp.mpf(beta0) ** 2) * q if total else 2 * k - k * k
    div = mp.mpf(q) if total else mp.mpf(1)
    if math.isinf(lam):
        w = lambda u: mp.sin(u)  # noqa: E731
    else:
        c2 = L * L - 1
        band = mp.atan2(1, mp.sqrt(c2))
        w = lambda u: mp.sin(u) / (band * mp.sqrt(c2 + mp.sin(u) ** 2))  # noqa: E731
    u_star = mp.mpf(0) if (a == mp.inf or k == 0) else mp.atan2(k, a)
    stick = lambda u: (e * mp.sin(u) ** 2 + stick_b2 * mp.cos(u) ** 2) * w(u)  # noqa: E731
    slip = lambda u: (e * mp.sin(u) ** 2 + 2 * a * mp.cos(u) * mp.sin(u)  # noqa: E731
                      - (a * mp.sin(u)) ** 2 / div) * w(u)
    pts = [mp.mpf(0)]
    if not math.isinf(lam) and 0 < L * L - 1 < 1e-2:
        layer = mp.sqrt(L * L - 1)
        m = mp.mpf(1) / 64
        while m * layer < mp.pi / 2:
            pts.append(m * layer)
            m *= 4
    pts.append(mp.pi / 2)
    total_value = mp.mpf(0)
    for lo, hi in zip(pts[:-1], pts[1:]):
        if hi <= u_star:
            total_value += mp.quad(slip, [lo, hi])
        elif lo >= u_star:
            total_value += mp.quad(stick, [lo, hi])
        else:
            total_value += mp.quad(slip, [lo, u_star]) + mp.quad(stick, [u_star, hi])
    return total_value


cases = 0
worst = 0.0
bad = []
lambdas = [2.0, 2.0 + 4 * 2.0 ** -52, 2.0 + 1e-12, 2.0 + 1e-7, 2.001, 2.1, 10.0, 1e6, math.inf]
mus = [0.0, 1e-8, 1e-3, 0.1, 1.0, 1e3, 1e6, 1e9, 1e12, 1e15, 1e300, math.inf]
settings = [(0.9, 1 / 3, 0.0, 0), (0.9, 1 / 3, 0.0, 1), (0.0, 1.0, 1.0, 0), (1.0, 2 / 7, -0.5, 1),
            (0.5, 0.5, 0.7, 0)]
for lam in lambdas:
    for eps, q, beta0, total in settings:
        for name, value in (("lambda", lam), ("eps", eps), ("q", q), ("beta0", beta0),
                            ("energy", total)):
            assert lib.gj_dissipation_set(h, name.encode(), value) == 0, name
        for mu in mus:
            D, err, bstar = ctypes.c_double(), ctypes.c_double(), ctypes.c_double()
            st = lib.gj_dissipation_integral(h, mu, ctypes.byref(D), ctypes.byref(err),
                                             ctypes.byref(bstar))
            cases += 1
            where = f"lambda={lam!r} mu={mu!r} eps={eps} q={q} beta0={beta0} total={total}"
            if st != 0:
                bad.append(f"{where}: status {st} {lib.gj_dissipation_errmsg(h).decode()}")
                continue
            ref = reference(lam, mu, eps, q, beta0, total)
            actual = abs(mp.mpf(D.value) - ref)
            rel = float(actual / ref) if ref != 0 else float(actual)
            worst = max(worst, rel)
            if rel > 1e-12:
                bad.append(f"{where}: D={D.value!r} ref={mp.nstr(ref, 20)} rel={rel:.2e}")
            if actual > err.value:
                bad.append(f"{where}: actual error {float(actual):.2e} > estimate {err.value:.2e}")
for line in bad:
    print("FAIL:", line)
print(f"{cases} cases, largest relative error {worst:.2e}, {len(bad)} failure(s)")
sys.exit(1 if bad else 0)
