#!/usr/bin/python3
"""Paper Fig. 5: the distribution P(b) of collision parameters for several
grain spacings lambda, with a Monte Carlo of polydisperse collisions.

Exact (no jet): the bin-averaged monodisperse P(b) of the library (gj_pb_histogram,
closed form) at lambda = 2 (dense limit), 2.1, 2.5, 4 radii and infinity, and
gj_pb_sample's Monte Carlo of mean-field collisions of grains with radii
uniform on [0.8, 1.2] at a fixed surface gap of 0.1 radii (lambda - 2r in the
monodisperse case: lambda = 2.1r), as in the paper. The Monte Carlo is tested
against the monodisperse P(b) at 2.1r and against its own exact polydisperse
expectation (gj_pb_bin_polydisperse) by Pearson's chi-squared.

Default and --paper: 5e7 samples (the paper's; about 5 s); --quick: 1e5.
usage: tools/figures/fig5_pb.py [--out DIR] [--build DIR] [--quick] [--replot]"""
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import figcommon as fc  # noqa: E402

NAME = "fig5_pb"
LAMBDAS = [2.0, 2.1, 2.5, 4.0, math.inf]
CURVE_BINS = 400
MC_BINS = 50
GAP = 0.1
RADII = (0.8, 1.2)
SEED = 1


def compute(args):
    g = fc.granjet(args)
    samples = 100000 if args.quick else 50000000
    curves = []
    for lam in LAMBDAS:
        with g.Pb(**{"lambda": lam}) as pb:
            curves.append({"lambda": lam, "density": list(pb.histogram(CURVE_BINS))})
    with g.Pb(gap=GAP, r_min=RADII[0], r_max=RADII[1]) as pb:
        counts = [int(c) for c in pb.sample(SEED, samples, MC_BINS)]
        edges = [i / MC_BINS for i in range(MC_BINS + 1)]
        poly = [pb.bin_polydisperse(edges[i], edges[i + 1])[0] for i in range(MC_BINS)]
    with g.Pb(**{"lambda": 2.0 + GAP}) as pb:
        mono = [pb.bin(edges[i], edges[i + 1]) for i in range(MC_BINS)]

    def chi2(probs):
        return sum((c - samples * p) ** 2 / (samples * p) for c, p in zip(counts, probs))

    return {"figure": "Fig. 5", "provenance": fc.provenance(args, g),
            "curve_bins": CURVE_BINS, "curves": curves,
            "mc": {"samples": samples, "seed": SEED, "bins": MC_BINS, "gap": GAP,
                   "r_min": RADII[0], "r_max": RADII[1], "counts": counts,
                   "density": [c * MC_BINS / samples for c in counts],
                   "prob_polydisperse": poly, "prob_monodisperse_2.1": mono,
                   "chi2_vs_monodisperse": chi2(mono), "chi2_vs_polydisperse": chi2(poly),
                   "dof": MC_BINS - 1}}


def plot(data, args):
    plt = fc.matplotlib_pyplot()
    fig, ax = plt.subplots(figsize=(6, 4.2))
    nb = data["curve_bins"]
    centres = [(i + 0.5) / nb for i in range(nb)]
    for c in data["curves"]:
        lam = c["lambda"]
        label = {2.0: "dense limit, $\\lambda = 2r$"}.get(lam, "$\\lambda = %gr$" % lam) \
            if lam is not None and math.isfinite(lam) else "dilute limit, $\\lambda = \\infty$"
        ax.plot(centres, c["density"], label=label)
    mc = data["mc"]
    mcc = [(i + 0.5) / mc["bins"] for i in range(mc["bins"])]
    ax.plot(mcc, mc["density"], "k.", ms=4,
            label="Monte Carlo, %s polydisperse collisions,\nradii %g-%g, gap %gr "
                  "($\\lambda = 2.1r$)"
            % (fc.sci(mc["samples"]), mc["r_min"], mc["r_max"], mc["gap"]))
    ax.text(0.03, 0.55, "MC $\\chi^2$/dof: %.1f/%d against monodisperse $2.1r$,\n"
            "%.1f/%d against its exact polydisperse law"
            % (mc["chi2_vs_monodisperse"], mc["dof"], mc["chi2_vs_polydisperse"], mc["dof"]),
            transform=ax.transAxes, fontsize=7)
    ax.set_xlabel("collision parameter $|b|$")
    ax.set_ylabel("$P(b)$ (bin-averaged)")
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 6)
    ax.legend(fontsize=7, loc="upper left")
    ax.set_title("Fig. 5: distribution of collision parameters (exact; MC %s)"
                 % ("QUICK, few samples" if data["provenance"]["scale"] == "quick"
                    else "at the paper's size"), fontsize=9)
    fc.save(fig, args, NAME)


if __name__ == "__main__":
    fc.run_main(NAME, compute, plot, fc.parse(fc.parser(__doc__, jet=False)))
