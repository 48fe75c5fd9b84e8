#!/usr/bin/env python3
"""Tests of the paper-figure scripts (tools/figures/), from Python.

usage: test_figures.py GROUP BUILD_DIR
  theory  fig5_pb.py and fig6_gamma.py in --quick mode: PNGs written, the
          plotted numbers in their JSON equal the C library's (bit for bit),
          P(b) normalised, gamma's limits, --replot redraws from the JSON
  jet     fig2_cone.py in --quick mode (two tiny runs through granjet.Impact):
          PNG, the theory curves equal gj_euler / gj_cone, the points are the
          runs' results.json values, Psi0 within sane bounds, the cache is reused
The library comes from GRANJET_LIBRARY, the module from PYTHONPATH (meson sets
both). Exit status: 0 pass, 1 fail, 77 skipped (no matplotlib or numpy)."""
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
FIGS = os.path.join(os.path.dirname(os.path.dirname(HERE)), "tools", "figures")
PNG = b"\x89PNG\r\n\x1a\n"
from gj_pycheck import SKIP, check, done, failures  # noqa: F401,E402  (shared glue)


if len(sys.argv) != 3:
    sys.exit(__doc__)
GROUP, BUILD = sys.argv[1], os.path.abspath(sys.argv[2])
try:
    import matplotlib
    import numpy
    del matplotlib, numpy
except ImportError as e:
    print("SKIP: %s (the figure scripts need python3-matplotlib and python3-numpy)" % e)
    sys.exit(SKIP)
if not os.environ.get("GRANJET_LIBRARY"):
    sys.exit("GRANJET_LIBRARY is not set (the path of the built libgranjet.so)")
import granjet  # noqa: E402

tmp = tempfile.mkdtemp(prefix="gj-figures-")


def script(name, *args):
    t0 = time.monotonic()
    p = subprocess.run([sys.executable, os.path.join(FIGS, name), "--build", BUILD, *args],
                       capture_output=True, text=True, timeout=600)
    if p.returncode != 0:
        print(p.stdout, p.stderr)
    return p, time.monotonic() - t0


def is_png(path):
    try:
        with open(path, "rb") as f:
            return f.read(8) == PNG and os.path.getsize(path) > 5000
    except OSError:
        return False


def load(out, name):
    with open(os.path.join(out, name + ".json")) as f:
        return json.load(f)


def same(a, b):
    """Bit-for-bit equality of two float lists (JSON keeps 17 digits)."""
    return len(a) == len(b) and all(x == y for x, y in zip(a, b))


if GROUP == "theory":
    out = os.path.join(tmp, "theory")
    for name in ("fig5_pb.py", "fig6_gamma.py"):
        h, _ = script(name, "--help")
        check(h.returncode == 0 and "--out" in h.stdout and "--quick" in h.stdout,
              "%s --help" % name)
    p, _ = script("fig5_pb.py", "--quick", "--out", out)
    check(p.returncode == 0, "fig5_pb.py --quick: exit %d" % p.returncode)
    check(is_png(os.path.join(out, "fig5_pb.png")), "fig5_pb.png written")
    d = load(out, "fig5_pb")
    nb = d["curve_bins"]
    check(len(d["curves"]) >= 4, "fig5: several lambda")
    for c in d["curves"]:
        lam = c["lambda"] if c["lambda"] is not None else math.inf
        with granjet.Pb(**{"lambda": lam}) as pb:
            check(same(c["density"], list(pb.histogram(nb))),
                  "fig5: P(b) at lambda %g equals gj_pb_histogram bit for bit" % lam)
        check(abs(sum(c["density"]) / nb - 1) < 1e-12, "fig5: P(b) at %g integrates to 1" % lam)
    mc = d["mc"]
    with granjet.Pb(gap=mc["gap"], r_min=mc["r_min"], r_max=mc["r_max"]) as pb:
        counts = [int(v) for v in pb.sample(mc["seed"], mc["samples"], mc["bins"])]
        edges = [i / mc["bins"] for i in range(mc["bins"] + 1)]
        poly = [pb.bin_polydisperse(edges[i], edges[i + 1])[0] for i in range(mc["bins"])]
    check(mc["counts"] == counts, "fig5: Monte Carlo counts equal gj_pb_sample's")
    check(sum(mc["counts"]) == mc["samples"], "fig5: every sample counted")
    check(same(mc["prob_polydisperse"], poly), "fig5: exact polydisperse bins equal the library's")
    dof = mc["dof"]
    check(mc["chi2_vs_polydisperse"] < dof + 5 * math.sqrt(2 * dof),
          "fig5: MC against its exact law, chi2 %.1f on %d dof" % (mc["chi2_vs_polydisperse"], dof))

    p, _ = script("fig6_gamma.py", "--quick", "--out", out)
    check(p.returncode == 0, "fig6_gamma.py --quick: exit %d" % p.returncode)
    check(is_png(os.path.join(out, "fig6_gamma.png")), "fig6_gamma.png written")
    d = load(out, "fig6_gamma")
    eps = d["eps"]
    q = 1 / 3
    with granjet.Dissipation(eps=eps) as dis:
        check(dis.get("q") == d["dissipation_params"]["q"], "fig6: discs (q = 1/3)")
        for c in d["curves"]:
            mu = c["mu"] if c["mu"] is not None else math.inf
            check(same(c["gamma"], list(dis.gamma_array(mu, d["b"]))),
                  "fig6: gamma(b) at mu %g equals gj_dissipation_gamma_array" % mu)
            check(all(0 <= v <= 1 for v in c["gamma"]), "fig6: gamma in [0, 1] at mu %g" % mu)
            check(abs(c["gamma"][0] - (1 - eps ** 2)) < 1e-15,
                  "fig6: gamma(0) = 1 - eps^2 at mu %g" % mu)
            check(c["D_dense"] == dis.integral(mu)[0], "fig6: D(mu = %g) is the library's" % mu)
        ds = {c["mu"]: c["D_dense"] for c in d["curves"]}
        check(abs(ds[0.0] - (1 - eps ** 2) / 2) < 1e-12, "fig6: D(0) = (1 - eps^2)/2")
        check(abs(ds[None] - ((1 - eps ** 2) / 2 + (2 * q - q * q) / 2)) < 1e-12,
              "fig6: D(inf) = (1 - eps^2)/2 + (2q - q^2)/2")
    # --replot draws from the JSON alone
    os.remove(os.path.join(out, "fig6_gamma.png"))
    p, _ = script("fig6_gamma.py", "--replot", "--out", out)
    check(p.returncode == 0 and is_png(os.path.join(out, "fig6_gamma.png")),
          "fig6 --replot redraws the PNG")
    p, _ = script("fig6_gamma.py", "--replot", "--out", os.path.join(tmp, "empty"))
    check(p.returncode != 0 and "no figure data" in p.stderr, "--replot without JSON fails")

elif GROUP == "jet":
    out = os.path.join(tmp, "jet")
    cache = os.path.join(tmp, "cache")
    h, _ = script("fig2_cone.py", "--help")
    check(h.returncode == 0 and "--paper" in h.stdout and "--cache" in h.stdout, "fig2 --help")
    p, t1 = script("fig2_cone.py", "--quick", "--out", out, "--cache", cache)
    check(p.returncode == 0, "fig2_cone.py --quick: exit %d" % p.returncode)
    check(is_png(os.path.join(out, "fig2_cone.png")), "fig2_cone.png written")
    d = load(out, "fig2_cone")
    t = d["theory"]
    with granjet.Euler() as e, granjet.Cone() as c:
        check(same(t["euler_deg"], [math.degrees(e.theta(x)) for x in t["chi"]]),
              "fig2: ideal-fluid curve equals gj_euler_theta")
        check(same(t["ab_exact_deg"], [math.degrees(c.psi0_from_ab(0.35, x))
                                       for x in t["chi_ab"]]),
              "fig2: A - B = 0.35 curve equals gj_cone_psi0_from_ab")
        check(same(t["ab_small_deg"], [math.degrees(c.psi0_from_ab_small(0.35, x))
                                       for x in t["chi_ab"]]),
              "fig2: small-chi curve equals gj_cone_psi0_from_ab_small")
        check(abs(math.degrees(c.psi0_from_ab(0.35, 0.5)) - 34.41150866976945) < 1e-12,
              "fig2: the paper's 34.4 degrees at chi = 0.5")
    check(len(d["points"]) == 2 and d["scale_info"]["runs"] == 2, "fig2 --quick: two runs")
    for pt, run in zip(d["points"], d["runs"]):
        check(pt["steady"], "fig2: %s run steady" % pt["rule"])
        check(pt["psi0_deg"] is not None and 20 < pt["psi0_deg"] < 50,
              "fig2: %s Psi0 = %s degrees, sane at chi = 0.5" % (pt["rule"], pt["psi0_deg"]))
        check(pt["ab"] is not None and 0.15 < pt["ab"] < 0.6, "fig2: A - B sane")
        with open(os.path.join(cache, run["key"], "results.json")) as f:
            res = json.load(f)
        check(pt["psi0_deg"] == res["cone"]["psi0_deg_mean"] and
              pt["ab_std"] == res["cone"]["a_minus_b_std"],
              "fig2: the plotted point is granjet-jet's results.json")
        check(res["parameters"]["rule"] == pt["rule"] and res["parameters"]["chi"] == pt["chi"]
              and res["parameters"]["mu"] == pt["mu"], "fig2: the run's parameters")
    check(d["runs_made_now"] == 2, "fig2: both runs made")
    check("QUICK" in open(os.path.join(FIGS, "figcommon.py")).read(), "quick label present")
    # the second time the runs come from the cache
    p, t2 = script("fig2_cone.py", "--quick", "--out", out, "--cache", cache)
    d2 = load(out, "fig2_cone")
    check(p.returncode == 0 and d2["runs_made_now"] == 0 and "cached" in p.stdout,
          "fig2: runs reused from the cache")
    check([x["psi0_deg"] for x in d2["points"]] == [x["psi0_deg"] for x in d["points"]],
          "fig2: cached points identical")
    print("fig2 --quick: %.1f s, again from the cache %.1f s" % (t1, t2))
else:
    sys.exit("unknown group %r" % GROUP)

shutil.rmtree(tmp, ignore_errors=True)
done()
