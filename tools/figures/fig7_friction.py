#!/usr/bin/python3
"""Paper Fig. 7: A - B against the grain friction mu at chi = 0.5, stick and
slip, with the fits A - B = C0 - C1 D(mu) of the mean-field theory; inset
(Fig. 7b): A - B against the restitution eps at mu = 0.2.

Points: runs of the experiment (granjet.Impact; square target, chi = 0.5, p = 0.4, phi = 0.82,
seed 1, dt = 0.04); error bars: the sample std of the 4 measurement windows
(the paper's). D(mu): the library's dissipation integral (gj_dissipation) in
the dense limit lambda = 2r, eps = 0.9, discs (q = 1/3), translational energy
(the paper's convention); the fit at lambda from phi (2.117r) is in the JSON.
Fits (gj_fit, weights 1/sigma^2): one line per rule, and the paper's model, a
joint fit with one C1 and a C0 per rule, with the library's test of the shared
slope. The fitted C0, C1 also predict the inset: A - B = C0 - C1 D(0.2; eps).
At mu = 0.2, stick, seeds 2-4 are run too, to show the seed-to-seed scatter
that the window std does not contain.

Scales: default D_j = 20 grain diameters, mu in {0.001, 0.01, 0.03, 0.1, 0.2,
0.3, 1, 3, 10}, eps in {0.5, 0.7, 0.9, 0.99}: 27 runs (measured: 6 min wall,
3.4 min CPU, one core of a shared 2-vCPU VM); --paper D_j = 100 (estimated
14 h: about 30 min per run, doc/jet.md); --quick D_j = 10, three mu, two eps
(seconds; not physics).
usage: tools/figures/fig7_friction.py [--out DIR] [--build DIR] [--cache DIR]
       [--quick | --paper] [--rerun] [--replot]"""
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import figcommon as fc  # noqa: E402

NAME = "fig7_friction"
MUS = [0.001, 0.01, 0.03, 0.1, 0.2, 0.3, 1.0, 3.0, 10.0]
EPSS = [0.5, 0.7, 0.9, 0.99]
MU_INSET = 0.2
EPS = 0.9
RULES = ["stick", "slip"]
EXTRA_SEEDS = [2, 3, 4]


def scale(args):
    if args.quick:
        return 10, [0.01, 0.1, 1.0], [0.5, 0.9], []
    return (fc.PAPER_DJ if args.paper else 20), MUS, EPSS, EXTRA_SEEDS


def fits(g, pts, lam):
    """Line per rule and the joint fit, x = D(mu) at lambda (eps of each point)."""
    out = {"lambda": lam}
    with g.Dissipation(**{"lambda": lam}) as d:
        for p in pts:
            d.set(eps=p["eps"])
            p.setdefault("D", {})["%g" % lam] = d.integral(p["mu"])[0]
    use = [p for p in pts if p["ab"] is not None and p["ab_std"]]
    x = [p["D"]["%g" % lam] for p in use]
    y = [p["ab"] for p in use]
    s = [p["ab_std"] for p in use]
    grp = [0 if p["rule"] == "stick" else 1 for p in use]
    with g.Fit(absolute_sigma=1) as fa, g.Fit(absolute_sigma=0) as fr:
        for rule, k in (("stick", 0), ("slip", 1)):
            xi = [a for a, gg in zip(x, grp) if gg == k]
            if len(xi) < 3:
                continue
            yi = [a for a, gg in zip(y, grp) if gg == k]
            si = [a for a, gg in zip(s, grp) if gg == k]
            coef, cov, chi2 = fa.line(xi, yi, si)
            _, cov_r, _ = fr.line(xi, yi, si)
            out[rule] = {"C0": coef[0], "C1": coef[1], "C0_err": math.sqrt(cov[0]),
                         "C1_err": math.sqrt(cov[3]), "C0_err_scaled": math.sqrt(cov_r[0]),
                         "C1_err_scaled": math.sqrt(cov_r[3]), "chi2": chi2,
                         "dof": len(xi) - 2}
        if len(use) >= 4 and len(set(grp)) == 2:
            coef, cov, chi2 = fa.joint(x, y, s, grp)
            _, cov_r, _ = fr.joint(x, y, s, grp)
            dchi2, p_chi2, f_stat, p_f = fa.shared_slope_test(x, y, s, grp)
            out["joint"] = {"C0_stick": coef[0], "C0_slip": coef[1], "C1": coef[2],
                            "C0_stick_err": math.sqrt(cov[0]), "C0_slip_err": math.sqrt(cov[4]),
                            "C1_err": math.sqrt(cov[8]),
                            "C0_stick_err_scaled": math.sqrt(cov_r[0]),
                            "C0_slip_err_scaled": math.sqrt(cov_r[4]),
                            "C1_err_scaled": math.sqrt(cov_r[8]),
                            "chi2": chi2, "dof": len(use) - 3,
                            "shared_slope_test": {"delta_chi2": dchi2, "p_chi2": p_chi2,
                                                  "F": f_stat, "p_F": p_f}}
    return out


def compute(args):
    g = fc.granjet(args)
    dj, mus, epss, extra = scale(args)
    runner = fc.JetRunner(args)

    def point(rule, mu, eps, seed=1):
        r = runner.run(retries=fc.RETRIES, dj=dj, chi=0.5, rule=rule, mu=mu, eps=eps, seed=seed)
        psi, psi_sd, ab, ab_sd = fc.cone(r)
        return {"rule": rule, "mu": mu, "eps": eps, "seed": r["params"]["seed"], "psi0_deg": psi,
                "psi0_std_deg": psi_sd, "ab": ab, "ab_std": ab_sd, "steady": r["steady"]}

    main = [point(rule, mu, EPS) for rule in RULES for mu in mus]
    inset = [point(rule, MU_INSET, eps) for rule in RULES for eps in epss]
    seeds = [point("stick", MU_INSET, EPS, s) for s in [1] + extra] if extra else []
    with g.Bhist() as bh:
        lam_phi = bh.lambda_from_phi(0.82, 0.4)
    f_dense = fits(g, main, 2.0)
    f_phi = fits(g, [dict(p) for p in main], lam_phi)
    # theory curves: D(mu) on a fine grid, and D(0.2; eps) for the inset
    grid = [10 ** (-4 + 6.3 * i / 300) for i in range(301)]
    with g.Dissipation(eps=EPS) as d:
        D_grid = list(d.integral_array(grid)[0])
        D_limits = [d.integral(0.0)[0], d.integral(math.inf)[0]]
        eps_grid = [0.3 + 0.7 * i / 100 for i in range(101)]
        D_eps = []
        for e in eps_grid:
            d.set(eps=e)
            D_eps.append(d.integral(MU_INSET)[0])
        for p in inset:
            d.set(eps=p["eps"])
            p["D"] = {"2": d.integral(MU_INSET)[0]}
    data = {"figure": "Fig. 7", "provenance": fc.provenance(args, g), "dj": dj, "chi": 0.5,
            "eps": EPS, "mu_inset": MU_INSET, "points": main, "inset": inset,
            "seed_check": seeds, "fit": f_dense, "fit_lambda_from_phi": f_phi,
            "theory": {"mu": grid, "D": D_grid, "D_mu0": D_limits[0], "D_inf": D_limits[1],
                       "eps": eps_grid, "D_eps": D_eps}}
    if seeds:
        v = [p["ab"] for p in seeds if p["ab"] is not None]
        m = sum(v) / len(v)
        data["seed_scatter"] = {"n": len(v), "mean": m,
                                "std": math.sqrt(sum((a - m) ** 2 for a in v) / (len(v) - 1)),
                                "mean_window_std": sum(p["ab_std"] for p in seeds) / len(seeds)}
        # the window std misses the seed-to-seed scatter: refit with the error
        # bars scaled by the measured ratio (when it exceeds 1)
        k = data["seed_scatter"]["std"] / data["seed_scatter"]["mean_window_std"]
        data["seed_scatter"]["factor"] = k
        if k > 1:
            scaled = [dict(p, ab_std=p["ab_std"] * k) for p in main]
            data["fit_seed_scaled"] = fits(g, scaled, 2.0)
    data.update(fc.jet_data(runner, args, dj, note="chi = 0.5, 1 seed per point"))
    return data


COL = {"stick": "tab:red", "slip": "tab:green"}


def plot(data, args):
    plt = fc.matplotlib_pyplot()
    fig, (ax, ins) = plt.subplots(1, 2, figsize=(11, 5.2), gridspec_kw={"width_ratios": [3, 1.3]})
    t = data["theory"]
    f = data["fit"]
    j = f.get("joint")
    for rule in RULES:
        pts = [p for p in data["points"] if p["rule"] == rule and p["steady"]]
        ax.errorbar([p["mu"] for p in pts], [p["ab"] for p in pts],
                    yerr=[p["ab_std"] for p in pts], fmt="s" if rule == "stick" else "o",
                    color=COL[rule], ms=5, capsize=2, label="%s (jet runs)" % rule)
        if j:
            c0 = j["C0_" + rule]
            ax.semilogx(t["mu"], [c0 - j["C1"] * D for D in t["D"]], "-", color=COL[rule],
                        lw=1, label="joint fit: $C_0 = %.3f \\pm %.3f$" % (
                            c0, j["C0_%s_err_scaled" % rule]))
        if rule in f:
            fl = f[rule]
            ax.semilogx(t["mu"], [fl["C0"] - fl["C1"] * D for D in t["D"]], ":",
                        color=COL[rule], lw=1,
                        label="%s alone: $C_0 = %.3f$, $C_1 = %.3f$, $\\chi^2$/dof = %.1f/%d"
                        % (rule, fl["C0"], fl["C1"], fl["chi2"], fl["dof"]))
    ax.set_xscale("log")
    ax.set(xlabel="grain friction coefficient $\\mu$", ylabel="$A - B$ at $\\chi = 0.5$",
           xlim=(3e-4, 30))
    txt = ""
    if j:
        txt = ("model $A - B = C_0 - C_1 D(\\mu)$, $D$ dense limit, $\\epsilon = %g$\n"
               "joint: $C_1 = %.3f \\pm %.3f$, $\\chi^2$/dof = %.1f/%d; shared-slope F-test "
               "p = %.2g"
               % (data["eps"], j["C1"], j["C1_err_scaled"], j["chi2"], j["dof"],
                  j["shared_slope_test"]["p_F"]))
    if data.get("seed_scatter"):
        s = data["seed_scatter"]
        txt += ("\nstick, $\\mu = %g$, %d seeds: std of $A - B$ = %.4f "
                "(mean window std %.4f)" % (data["mu_inset"], s["n"], s["std"],
                                            s["mean_window_std"]))
        fs = data.get("fit_seed_scaled", {}).get("joint")
        if fs:
            txt += ("\nerrors x %.2f: joint $\\chi^2$/dof = %.1f/%d, shared-slope "
                    "$\\chi^2$-test p = %.2g"
                    % (s["factor"], fs["chi2"], fs["dof"], fs["shared_slope_test"]["p_chi2"]))
    ax.text(0.02, 0.02, txt, transform=ax.transAxes, fontsize=7, va="bottom")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=6.5, loc="upper right")
    ax.set_title("Fig. 7a: $A - B$ against grain friction, with the dissipation-theory fit",
                 fontsize=9)
    # the paper's inset (Fig. 7b), here a panel: eps at mu = 0.2
    for rule in RULES:
        pts = [p for p in data["inset"] if p["rule"] == rule and p["steady"]]
        ins.errorbar([p["eps"] for p in pts], [p["ab"] for p in pts],
                     yerr=[p["ab_std"] for p in pts], fmt="s" if rule == "stick" else "o",
                     color=COL[rule], ms=5, capsize=2, label="%s (jet runs)" % rule)
        if j:
            c0 = j["C0_" + rule]
            ins.plot(t["eps"], [c0 - j["C1"] * D for D in t["D_eps"]], "-", color=COL[rule],
                     lw=1, label="joint fit's prediction, %s" % rule)
    ins.set(xlabel="restitution $\\epsilon$", ylabel="$A - B$ at $\\chi = 0.5$")
    ins.set_title("Fig. 7b: against $\\epsilon$ at $\\mu = %g$" % data["mu_inset"], fontsize=9)
    ins.grid(alpha=0.3)
    ins.legend(fontsize=6.5, loc="lower right")
    fig.suptitle(fc.scale_text(data), fontsize=8, y=0.995)
    fig.tight_layout(rect=(0, 0, 1, 0.96))
    fc.save(fig, args, NAME)


if __name__ == "__main__":
    fc.run_main(NAME, compute, plot, fc.parse(fc.parser(__doc__)))
