#!/usr/bin/python3
"""Paper Fig. 2: the cone angle Psi0 against chi = D_t/D_j, for stick and slip
targets at grain friction mu = 0 and 1, with the A - B = 0.35 curve
(Psi0 = acos(1 - 0.35 chi), and its small-chi form sqrt(0.7 chi)) and the
ideal-fluid (2D Euler, flat plate) angle. The curves are exact (the library's
gj_cone and gj_euler); the points are runs of the experiment (granjet.Impact; square target,
eps = 0.9, p = 0.4, phi = 0.82, seed 1, dt = 0.04; chi >= 2: the cone takes
the grains at least one D_j beside the target, as the paper does; doc/jet.md). Error bars: the
sample std of the experiment's 4 measurement windows (the paper's).

Scales: default D_j = 20 grain diameters, chi in {0.25, 0.5, 0.75, 1, 1.5, 2,
2.5, 3}, 32 runs (measured: 8 min wall, 4.4 min CPU, one core of a shared
2-vCPU VM); --paper D_j = 100 (estimated 16 h or more: about 30 min per run at
chi = 0.5, doc/jet.md, and longer at large chi);
--quick D_j = 10, chi = 0.5, mu = 1 only (seconds; not physics).
usage: tools/figures/fig2_cone.py [--out DIR] [--build DIR] [--cache DIR]
       [--quick | --paper] [--rerun] [--replot]"""
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import figcommon as fc  # noqa: E402

NAME = "fig2_cone"
CHI = [0.25, 0.5, 0.75, 1.0, 1.5, 2.0, 2.5, 3.0]
SERIES = [("stick", 0.0), ("stick", 1.0), ("slip", 0.0), ("slip", 1.0)]


def scale(args):
    if args.quick:
        return 10, [0.5], [("stick", 1.0), ("slip", 1.0)]
    return (fc.PAPER_DJ if args.paper else 20), CHI, SERIES


def theory(g, chi_max=4.0, n=400):
    chi = [chi_max * (i + 1) / n for i in range(n)]
    with g.Cone() as c, g.Euler() as e:
        cc = [x for x in chi if fc.PAPER_AB * x <= 2]
        return {"chi": chi,
                "euler_deg": [math.degrees(e.theta(x)) for x in chi],
                "euler_a": [e.a(x) for x in chi],
                "chi_ab": cc,
                "ab_exact_deg": [math.degrees(c.psi0_from_ab(fc.PAPER_AB, x)) for x in cc],
                "ab_small_deg": [math.degrees(c.psi0_from_ab_small(fc.PAPER_AB, x))
                                 for x in cc]}


def compute(args):
    g = fc.granjet(args)
    dj, chis, series = scale(args)
    runner = fc.JetRunner(args)
    points = []
    for rule, mu in series:
        for chi in chis:
            r = runner.run(retries=fc.RETRIES, dj=dj, chi=chi, rule=rule, mu=mu)
            psi, psi_sd, ab, ab_sd = fc.cone(r)
            points.append({"rule": rule, "mu": mu, "chi": chi, "psi0_deg": psi,
                           "psi0_std_deg": psi_sd, "ab": ab, "ab_std": ab_sd,
                           "steady": r["steady"], "seed": r["params"]["seed"],
                           "lateral": bool(r["results"]["scene"]["cone_mode_lateral"])})
    data = {"figure": "Fig. 2", "provenance": fc.provenance(args, g),
            "theory": theory(g), "points": points}
    data.update(fc.jet_data(runner, args, dj, note="1 seed"))
    # the mean A - B of each series over chi <= 1 (where the paper's curve is
    # meant to hold), for the doc
    data["ab_mean_chi_le_1"] = {}
    for rule, mu in series:
        v = [p["ab"] for p in points if p["rule"] == rule and p["mu"] == mu and p["chi"] <= 1
             and p["ab"] is not None]
        data["ab_mean_chi_le_1"]["%s mu=%g" % (rule, mu)] = sum(v) / len(v) if v else None
    return data


def plot(data, args):
    plt = fc.matplotlib_pyplot()
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4.4), gridspec_kw={"width_ratios": [3, 2]})
    t = data["theory"]
    ax.plot(t["chi"], t["euler_deg"], color="tab:blue", lw=1.2,
            label="ideal fluid (2D Euler, flat plate)")
    ax.plot(t["chi_ab"], t["ab_exact_deg"], "k--", lw=1.2,
            label="$A - B = 0.35$: $\\Psi_0 = \\cos^{-1}(1 - 0.35\\chi)$")
    ax.plot(t["chi_ab"], t["ab_small_deg"], "k:", lw=1,
            label="$A - B = 0.35$, small $\\chi$: $\\sqrt{0.7\\chi}$")
    bx.plot(t["chi"], t["euler_a"], color="tab:blue", lw=1.2, label="ideal fluid: $A_{Euler}$")
    bx.axhline(fc.PAPER_AB, color="k", ls="--", lw=1.2, label="paper: $A - B = 0.35$")
    styles = {("stick", 0.0): ("s", "tab:red", "none"), ("stick", 1.0): ("s", "tab:red", None),
              ("slip", 0.0): ("o", "tab:green", "none"), ("slip", 1.0): ("o", "tab:green", None)}
    keys = []
    for p in data["points"]:
        k = (p["rule"], p["mu"])
        if k not in keys:
            keys.append(k)
    for i, k in enumerate(keys):
        pts = [p for p in data["points"] if (p["rule"], p["mu"]) == k and p["steady"]]
        marker, color, face = styles.get(k, ("^", "tab:purple", None))
        dx = 0.02 * (i - 1.5)
        kw = dict(fmt=marker, color=color, ms=5, capsize=2, lw=1,
                  label="%s, $\\mu = %g$" % k)
        if face:
            kw["mfc"] = face
        ax.errorbar([p["chi"] + dx for p in pts], [p["psi0_deg"] for p in pts],
                    yerr=[p["psi0_std_deg"] for p in pts], **kw)
        bx.errorbar([p["chi"] + dx for p in pts], [p["ab"] for p in pts],
                    yerr=[p["ab_std"] for p in pts], **kw)
    ax.axvline(2.0, color="grey", lw=0.6)
    ax.text(2.03, 5, "$\\chi \\geq 2$: outflow\nmeasured beside\nthe target", fontsize=7,
            color="grey")
    ax.set(xlabel="$\\chi = D_t / D_j$", ylabel="cone angle $\\Psi_0$ (degrees)",
           xlim=(0, 3.3), ylim=(0, 100))
    bx.set(xlabel="$\\chi = D_t / D_j$", ylabel="$A - B = (1 - \\cos\\Psi_0)/\\chi$",
           xlim=(0, 3.3), ylim=(0.2, 0.65))
    ax.legend(fontsize=7, loc="upper left")
    bx.legend(fontsize=7, loc="upper right")
    for a in (ax, bx):
        a.grid(alpha=0.3)
    ax.set_title("Fig. 2: cone angle against target/jet width", fontsize=10)
    bx.set_title("the same points as $A - B$", fontsize=10)
    fig.suptitle(fc.scale_text(data), fontsize=8, y=0.995)
    fig.tight_layout(rect=(0, 0, 1, 0.97))
    fc.save(fig, args, NAME)


if __name__ == "__main__":
    fc.run_main(NAME, compute, plot, fc.parse(fc.parser(__doc__)))
