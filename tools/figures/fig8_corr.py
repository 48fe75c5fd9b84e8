#!/usr/bin/python3
"""Paper Fig. 8: the pair correlation C(r) = (1/r) sum_ij delta(r_ij - r) of
the incoming jet, for polydispersity p = 0 and p = 0.4, and the decay length
of its peaks against p (the paper: at most 3.5 radii for p = 0, 2.8 for
p = 0.3).

Runs (granjet.Impact): stick, mu = 1, chi = 0.5 (the paper's polydispersity
runs), eps = 0.9, seed 1, dt = 0.04, p in {0, 0.1, 0.2, 0.3, 0.4}. C(r), g(r)
and the decay length are the experiment's (gj_corr: measured in the upper 40 % of
the free jet below the nozzle, over the 4 measurement windows; the decay fit
of ln(g - 1) at the peaks, Poisson-weighted, contact peak left out;
doc/analysis.md). The middle panel shows the peaks (found by the library's
gj_corr_find_peaks on the experiment's g(r)) with a line of slope -1/ell through
the fitted ones, ell being the experiment's. As a check of how much ell depends
on the fit, gj_corr_fit_decay is also run with equal weights on the peaks up
to 10 radii and on all of them (JSON; the first in the right panel).

Seed 1; where the jet source cannot pack a monodisperse block (p = 0, seen
at D_j = 40 with seed 1) the next seed is used, and the plot says so.
Scales: default D_j = 40 grain diameters (5 runs; measured: 9.3 min wall,
6.4 min CPU, one core of a shared 2-vCPU VM); --paper D_j = 100 (estimated
2.5 h); --quick D_j = 10, p = 0 and 0.4 (seconds; not physics).
usage: tools/figures/fig8_corr.py [--out DIR] [--build DIR] [--cache DIR]
       [--quick | --paper] [--rerun] [--replot]"""
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import figcommon as fc  # noqa: E402

NAME = "fig8_corr"
PS = [0.0, 0.1, 0.2, 0.3, 0.4]
SHOWN = [0.0, 0.4]
PAPER_ELL = {0.0: 3.5, 0.3: 2.8}
SHORT_FIT = 10.0     # radii: the short equal-weight fit of the peaks (a sensitivity check)


def scale(args):
    if args.quick:
        return 10, SHOWN
    return (fc.PAPER_DJ if args.paper else 40), PS


def compute(args):
    g = fc.granjet(args)
    dj, ps = scale(args)
    runner = fc.JetRunner(args)
    out = []
    for p in ps:
        r = runner.run(retries=fc.RETRIES, dj=dj, chi=0.5, rule="stick", mu=1.0, p=p)
        c = fc.read_csv(os.path.join(r["dir"], "corr.csv"))
        res = r["results"]
        item = {"p": p, "steady": r["steady"], "seed": r["params"]["seed"],
                "r": c["r"], "C": c["C"], "g": c["g"],
                "decay_length": res["corr"]["decay_length"],
                "decay_length_err": res["corr"]["decay_length_err"],
                "peaks_used": res["corr"]["peaks_used"], "frames": res["corr"]["frames"],
                "region": {k: res["scene"][k] for k in ("corr_x_min", "corr_x_max",
                                                          "corr_y_min", "corr_y_max",
                                                          "corr_r_max")},
                "target_top_y": res["scene"]["target_top_y"]}
        if r["steady"]:
            with g.Corr() as corr:
                rp, gp = corr.find_peaks(c["r"], c["g"])
                item["peaks_r"], item["peaks_g"] = list(rp), list(gp)
                # how much the decay length depends on the fit: equal weights
                # (no Poisson errors: corr.csv has no pair counts), contact
                # peak left out, peaks up to SHORT_FIT radii and all of them
                item["equal_weight_fits"] = {}
                for rmax in (SHORT_FIT, max(rp)):
                    sel = [(a, b) for a, b in zip(rp, gp) if a <= rmax and b > 1]
                    try:
                        ell, err, amp, used = corr.fit_decay([a for a, _ in sel],
                                                             [b for _, b in sel])
                        item["equal_weight_fits"]["%g" % rmax] = {
                            "ell": ell, "ell_err": err, "amplitude": amp, "used": used}
                    except g.Error as e:
                        item["equal_weight_fits"]["%g" % rmax] = {"error": str(e)}
            item["second_peak_height"] = gp[1] - 1 if len(gp) > 1 else None
        out.append(item)
    data = {"figure": "Fig. 8", "provenance": fc.provenance(args, g), "dj": dj,
            "paper_decay_length": {"%g" % k: v for k, v in PAPER_ELL.items()}, "results": out}
    data.update(fc.jet_data(runner, args, dj, note="stick, mu = 1, 1 seed"))
    return data


def plot(data, args):
    plt = fc.matplotlib_pyplot()
    fig, (ax, bx, cx) = plt.subplots(1, 3, figsize=(14, 4.3),
                                     gridspec_kw={"width_ratios": [5, 4, 3]})
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for i, it in enumerate(data["results"]):
        col = colors[i % len(colors)]
        if not it["steady"]:
            continue
        lab = "$p = %g$" % it["p"] + ("" if it["seed"] == 1 else " (seed %d)" % it["seed"])
        if it["p"] in SHOWN:
            ax.plot(it["r"], it["C"], color=col, lw=1,
                    label=lab + ": decay length %.2f $\\pm$ %.2f radii"
                    % (it["decay_length"], it["decay_length_err"]))
        if it["p"] in SHOWN and it.get("peaks_r"):
            rp, gp = it["peaks_r"], it["peaks_g"]
            keep = [(a, b - 1) for a, b in zip(rp, gp) if b > 1]
            bx.semilogy([a for a, _ in keep], [b for _, b in keep], "o", color=col, ms=4,
                        label=lab)
            ell = it["decay_length"]
            used = keep[1:1 + it["peaks_used"]]       # granjet-jet skips the contact peak
            if ell and used:
                # a line of slope -1/ell through the mean of the fitted peaks (a guide)
                r0 = sum(a for a, _ in used) / len(used)
                l0 = sum(math.log(b) for _, b in used) / len(used)
                rr = [used[0][0], used[-1][0]]
                bx.semilogy(rr, [math.exp(l0 - (a - r0) / ell) for a in rr], "-", color=col,
                            lw=0.8, label="slope $-1/\\ell$, $\\ell = %.2f$" % ell)
    ax.set(xlabel="$r$ (mean radii)", ylabel="$C(r)$ per first centre (1/area)", xlim=(0, None))
    bx.set(xlabel="$r$ of the peak (mean radii)", ylabel="$g(r_{peak}) - 1$")
    ps = [it["p"] for it in data["results"] if it["steady"] and it["decay_length"]]
    ells = [it["decay_length"] for it in data["results"] if it["steady"] and it["decay_length"]]
    errs = [it["decay_length_err"] for it in data["results"]
            if it["steady"] and it["decay_length"]]
    cx.errorbar(ps, ells, yerr=errs, fmt="s", color="k", ms=4, capsize=2,
                label="ours (granjet-jet: Poisson weights)")
    short = [(it["p"], it["equal_weight_fits"]["%g" % SHORT_FIT])
             for it in data["results"] if it.get("equal_weight_fits")]
    short = [(p, f) for p, f in short if "ell" in f]
    if short:
        cx.errorbar([p + 0.01 for p, _ in short], [f["ell"] for _, f in short],
                    yerr=[f["ell_err"] for _, f in short], fmt="o", mfc="none", color="0.4",
                    ms=4, capsize=2, label="equal weights, peaks $r \\leq %g$" % SHORT_FIT)
    pp = data["paper_decay_length"]
    cx.plot([float(k) for k in pp], list(pp.values()), "r*", ms=10,
            label="paper: $\\leq 3.5$ ($p = 0$), 2.8 ($p = 0.3$)")
    cx.set(xlabel="polydispersity $p$", ylabel="decay length $\\ell$ (mean radii)",
           xlim=(-0.05, 0.45), ylim=(0, None))
    for a in (ax, bx, cx):
        a.grid(alpha=0.3)
        a.legend(fontsize=7)
    ax.set_title("Fig. 8: C(r) of the incoming jet", fontsize=9)
    bx.set_title("peak heights of g(r)", fontsize=9)
    cx.set_title("decay length of the order", fontsize=9)
    fig.suptitle(fc.scale_text(data), fontsize=8, y=0.995)
    fig.tight_layout(rect=(0, 0, 1, 0.96))
    fc.save(fig, args, NAME)


if __name__ == "__main__":
    fc.run_main(NAME, compute, plot, fc.parse(fc.parser(__doc__)))
