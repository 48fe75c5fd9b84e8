#!/usr/bin/python3
"""Paper Fig. 9: A - B against the system size D_j/d_g for polydispersity
p = 0, 0.2 and 0.4 (stick target, mu = 1, chi = 0.5).

Runs (granjet.Impact; square target, eps = 0.9, phi = 0.82, seed 1, dt = 0.04);
error bars: the sample std of the 4 measurement windows (the paper's).
Seed 1; where the jet source cannot pack a monodisperse block (p = 0, seen
at D_j = 40 with seed 1) the next seed is used, and the plot says so.
Scales: default D_j/d_g in {8, 10, 12, 15, 20, 25, 30, 40}: 24 runs
(measured: 8 min wall, 6.1 min CPU, one core of a shared 2-vCPU VM). The
paper's range reaches 100, and it places its monodisperse size effect at
D_j/d_g = 50, beyond our range; --paper adds 50, 70, 100 (estimated 3 h
more); --quick D_j/d_g = 8 and 10, p = 0 and 0.4 (seconds; not physics).
usage: tools/figures/fig9_size.py [--out DIR] [--build DIR] [--cache DIR]
       [--quick | --paper] [--rerun] [--replot]"""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import figcommon as fc  # noqa: E402

NAME = "fig9_size"
DJS = [8, 10, 12, 15, 20, 25, 30, 40]
PAPER_DJS = DJS + [50, 70, 100]
PS = [0.0, 0.2, 0.4]


def scale(args):
    if args.quick:
        return [8, 10], [0.0, 0.4]
    return (PAPER_DJS if args.paper else DJS), PS


def compute(args):
    g = fc.granjet(args)
    djs, ps = scale(args)
    runner = fc.JetRunner(args)
    points = []
    for p in ps:
        for dj in djs:
            r = runner.run(retries=fc.RETRIES, dj=dj, chi=0.5, rule="stick", mu=1.0, p=p)
            psi, psi_sd, ab, ab_sd = fc.cone(r)
            points.append({"p": p, "dj": dj, "psi0_deg": psi, "psi0_std_deg": psi_sd,
                           "ab": ab, "ab_std": ab_sd, "steady": r["steady"],
                           "seed": r["params"]["seed"],
                           "grains_in_domain": r["results"]["grains"]["in_domain"],
                           "wall_s": r["wall_s"]})
    data = {"figure": "Fig. 9", "provenance": fc.provenance(args, g), "points": points}
    data.update(fc.jet_data(runner, args, djs, note="stick, mu = 1, chi = 0.5, 1 seed"))
    return data


def plot(data, args):
    plt = fc.matplotlib_pyplot()
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    ps = []
    for q in data["points"]:
        if q["p"] not in ps:
            ps.append(q["p"])
    marks = {0.0: "o", 0.2: "^", 0.4: "s"}
    for i, p in enumerate(ps):
        pts = [q for q in data["points"] if q["p"] == p and q["steady"]]
        f = 1 + 0.015 * (i - 1)
        ax.errorbar([q["dj"] * f for q in pts], [q["ab"] for q in pts],
                    yerr=[q["ab_std"] for q in pts], fmt=marks.get(p, "d") + "-", ms=5,
                    capsize=2, lw=0.8, label="$p = %g$" % p)
        for q in pts:
            if q.get("seed", 1) != 1:
                ax.annotate("seed %d" % q["seed"], (q["dj"] * f, q["ab"]), fontsize=6,
                            xytext=(-34, 5), textcoords="offset points")
    ax.axhline(fc.PAPER_AB, color="k", ls="--", lw=1, label="paper's line $A - B = 0.35$")
    ax.set_xscale("log")
    top = max(q["dj"] for q in data["points"])
    ticks = [v for v in (8, 10, 15, 20, 30, 40, 50, 70, 100) if v <= top]
    ax.set_xticks(ticks)
    ax.set_xticklabels([str(v) for v in ticks])
    ax.minorticks_off()
    ax.set_xlim(7, top * 1.15)
    ax.set(xlabel="system size $D_j / d_g$", ylabel="$A - B$ at $\\chi = 0.5$")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title("Fig. 9: system size and polydispersity, stick, $\\mu = 1$\n"
                 + fc.scale_text(data), fontsize=8)
    fc.save(fig, args, NAME)


if __name__ == "__main__":
    fc.run_main(NAME, compute, plot, fc.parse(fc.parser(__doc__)))
