#!/usr/bin/python3
"""Paper Fig. 6: the fraction of energy gamma(b) lost in one collision of two
discs with no initial spin, against the collision parameter b, for several
grain friction coefficients mu (eps = 0.9, the paper's translational-energy
convention: spin created counts as lost; doc/theory.md, section 2).

Exact (no jet, any scale): gj_dissipation_gamma_array on 1001 points of b in
[0, 1]; the stick/slip switch b*(mu) and the dense-limit D(mu) are marked.
--quick uses 101 points; --paper is the same as the default (exact).
usage: tools/figures/fig6_gamma.py [--out DIR] [--build DIR] [--quick] [--replot]"""
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import figcommon as fc  # noqa: E402

NAME = "fig6_gamma"
MUS = [0.0, 0.05, 0.1, 0.2, 0.5, 1.0, 10.0, math.inf]
EPS = 0.9


def compute(args):
    g = fc.granjet(args)
    n = 101 if args.quick else 1001
    b = [i / (n - 1) for i in range(n)]
    curves = []
    with g.Dissipation(eps=EPS) as d:
        for mu in MUS:
            D, err, bstar = d.integral(mu)
            curves.append({"mu": mu, "gamma": list(d.gamma_array(mu, b)), "bstar": bstar,
                           "gamma_at_bstar": d.gamma(mu, bstar), "D_dense": D})
        params = d.param_dict()
    return {"figure": "Fig. 6", "provenance": fc.provenance(args, g), "eps": EPS,
            "dissipation_params": params, "b": b, "curves": curves}


def plot(data, args):
    plt = fc.matplotlib_pyplot()
    fig, ax = plt.subplots(figsize=(6, 4.2))
    for c in data["curves"]:
        mu = c["mu"]
        name = "\\infty" if mu is None or not math.isfinite(mu) else "%g" % mu
        line, = ax.plot(data["b"], c["gamma"],
                        label="$\\mu = %s$   ($D = %.4f$)" % (name, c["D_dense"]))
        if 0 < c["bstar"] < 1:
            ax.plot([c["bstar"]], [c["gamma_at_bstar"]], "o", color=line.get_color(), ms=3)
    ax.set_xlabel("collision parameter $|b|$")
    ax.set_ylabel("fraction of energy lost, $\\gamma(b)$")
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 0.6)
    ax.legend(fontsize=7, loc="upper left", title="dots: stick/slip switch $b^*$; "
              "D: dense-limit $\\int P\\gamma\\,db$", title_fontsize=7)
    ax.set_title("Fig. 6: energy lost in one collision, discs, $\\epsilon = %g$ (exact)"
                 % data["eps"], fontsize=9)
    fc.save(fig, args, NAME)


if __name__ == "__main__":
    fc.run_main(NAME, compute, plot, fc.parse(fc.parser(__doc__, jet=False)))
