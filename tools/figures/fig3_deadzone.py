#!/usr/bin/python3
"""Paper Figs. 3, 3b and 3c: the flow at the target, slip against stick.

- fig3_l1_maps.png (Fig. 3): the time-averaged L1 speed |v_x| + |v_y| around
  the target, slip (a) and stick (b), mu = 1, chi = 0.5, with contours; the
  target is the grey square; the flow comes from the top.
- fig3b_transverse.png (Fig. 3b): v_x on the line 0.25 D_t off the centre line
  against the height above the target's face, two mu, stick and slip.
- fig3c_longitudinal.png (Fig. 3c): -v_y on the centre line against height, on
  linear and logarithmic axes, with the experiment's deadzone fits (exponential
  creep s = A exp(h/ell) or linear s = a h, over its fit range).

Runs (granjet.Impact): square target, chi = 0.5, eps = 0.9, p = 0.4, seed 1,
dt = 0.04, rule in {slip, stick} x mu in {0.01, 1}: 4 runs. The fields are
the experiment's (cells of one grain diameter, averaged over its 4 measurement
windows after the steady state; doc/jet.md, doc/analysis.md).
Scales: default D_j = 40 grain diameters (measured: 9 min wall, 4.4 min CPU,
one core of a shared 2-vCPU VM); --paper D_j = 100 (estimated 2-2.5 h: 30-36
min per run, doc/jet.md); --quick D_j = 10, mu = 1 only (seconds; not physics).
usage: tools/figures/fig3_deadzone.py [--out DIR] [--build DIR] [--cache DIR]
       [--quick | --paper] [--rerun] [--replot]"""
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import figcommon as fc  # noqa: E402

NAME = "fig3_deadzone"
MUS = [0.01, 1.0]
RULES = ["slip", "stick"]
MAP_MU = 1.0


def scale(args):
    if args.quick:
        return 10, [1.0]
    return (fc.PAPER_DJ if args.paper else 40), MUS


def field_map(d):
    """speed_l1 on the grid of fields.csv, rows from y_min up (NaN: empty)."""
    f = fc.read_csv(os.path.join(d, "fields.csv"))
    xs = sorted(set(f["x"]))
    ys = sorted(set(f["y"]))
    ix = {x: i for i, x in enumerate(xs)}
    iy = {y: i for i, y in enumerate(ys)}
    grid = [[math.nan] * len(xs) for _ in ys]
    for x, y, s in zip(f["x"], f["y"], f["speed_l1"]):
        grid[iy[y]][ix[x]] = s
    return {"x": xs, "y": ys, "speed_l1": grid}


def profile(d, name, col):
    p = fc.read_csv(os.path.join(d, name))
    return {"h": p["h"], col: p[col]}


def local_exp_fit(lon, lo=1e-3, hi=0.1):
    """Decay length inside the dead region: least squares of ln(-v_y) against
    h over the rows above the face with lo <= -v_y / U0 <= hi (the region
    the experiment calls dead is below 0.1 U0). the experiment's own fit runs up to
    0.5 U0 and so mostly measures the flow above the deadzone."""
    pts = [(h, math.log(-v)) for h, v in zip(lon["h"], lon["vy"])
           if h > 0 and fc.finite(v) and lo <= -v <= hi]
    if len(pts) < 3:
        return None
    n = len(pts)
    mh = sum(h for h, _ in pts) / n
    ml = sum(y for _, y in pts) / n
    sxx = sum((h - mh) ** 2 for h, _ in pts)
    slope = sum((h - mh) * (y - ml) for h, y in pts) / sxx
    res = [y - ml - slope * (h - mh) for h, y in pts]
    se = math.sqrt(sum(r * r for r in res) / (n - 2) / sxx)
    if slope <= 0:
        return None
    return {"ell": 1 / slope, "ell_err": se / slope ** 2, "rows": n,
            "h_from": min(h for h, _ in pts), "h_to": max(h for h, _ in pts),
            "amplitude": math.exp(ml - slope * mh), "v_range": [lo, hi]}


def compute(args):
    g = fc.granjet(args)
    dj, mus = scale(args)
    runner = fc.JetRunner(args)
    runs = []
    for rule in RULES:
        for mu in mus:
            r = runner.run(retries=fc.RETRIES, dj=dj, chi=0.5, rule=rule, mu=mu)
            res = r["results"]
            item = {"rule": rule, "mu": mu, "steady": r["steady"], "scene": res["scene"],
                    "seed": r["params"]["seed"],
                    "deadzone": res["deadzone"], "frozen": res["grains"]["frozen"],
                    "cone": res["cone"],
                    "transverse": profile(r["dir"], "profile_transverse.csv", "vx"),
                    "longitudinal": profile(r["dir"], "profile_longitudinal.csv", "vy")}
            if mu == MAP_MU:
                item["map"] = field_map(r["dir"])
            # the largest transverse velocity above the face, and where
            tr = [(h, v) for h, v in zip(item["transverse"]["h"], item["transverse"]["vx"])
                  if h > 0 and fc.finite(v)]
            if tr:
                h, v = max(tr, key=lambda t: t[1])
                item["vx_max"] = {"h": h, "vx": v, "at_lowest_row": h == tr[0][0]}
            item["local_exp"] = local_exp_fit(item["longitudinal"])
            runs.append(item)
    data = {"figure": "Figs. 3, 3b, 3c", "provenance": fc.provenance(args, g), "dj": dj,
            "chi": 0.5, "results": runs}
    data.update(fc.jet_data(runner, args, dj, note="chi = 0.5, 1 seed"))
    return data


def _target(ax, sc, **kw):
    import matplotlib.patches as mp
    w = sc["target_width"] if "target_width" in sc else None
    top = sc["target_top_y"]
    if w is None:
        w = 2 * top       # square of side D_t centred at the origin
    ax.add_patch(mp.Rectangle((-w / 2, top - w), w, w, color="0.6", zorder=3, **kw))


def plot_maps(data, args, plt):
    import numpy as np
    maps = [r for r in data["results"] if "map" in r]
    fig, axes = plt.subplots(1, len(maps), figsize=(5.2 * len(maps), 4.6), squeeze=False)
    for ax, r in zip(axes[0], maps):
        m = r["map"]
        x, y = np.array(m["x"]), np.array(m["y"])
        s = np.array([[v if v is not None else np.nan for v in row] for row in m["speed_l1"]])
        dx, dy = x[1] - x[0], y[1] - y[0]
        pc = ax.pcolormesh(np.append(x - dx / 2, x[-1] + dx / 2),
                           np.append(y - dy / 2, y[-1] + dy / 2), s, cmap="viridis",
                           vmin=0, vmax=1.2, shading="flat")
        cs = ax.contour(x, y, np.ma.masked_invalid(s), levels=[0.05, 0.1, 0.2, 0.4, 0.6, 0.8],
                        colors="w", linewidths=0.6)
        ax.clabel(cs, fontsize=6, fmt="%g")
        top = r["scene"]["target_top_y"]
        _target(ax, {"target_top_y": top, "target_width": 2 * top})
        dz = r["deadzone"]
        if r["rule"] == "stick" and dz.get("height") is not None:
            ax.axhline(top + dz["height"], xmin=0.4, xmax=0.6, color="r", lw=1)
        ax.set_aspect("equal")
        ax.set_xlim(x[0] - dx / 2, x[-1] + dx / 2)
        ax.set_ylim(y[0] - dy / 2, y[-1] + dy / 2)
        ax.set_xlabel("x (mean radii)")
        ax.set_ylabel("y (mean radii)")
        label = "a" if r["rule"] == "slip" else "b"
        extra = (", deadzone top (red) %.1f radii above the face" % dz["height"]
                 if r["rule"] == "stick" and dz.get("height") is not None else "")
        ax.set_title("(%s) %s, $\\mu = %g$%s" % (label, r["rule"], r["mu"], extra), fontsize=8)
        fig.colorbar(pc, ax=ax, shrink=0.8, label="$|v_x| + |v_y|$ of the mean velocity / $U_0$")
    fig.suptitle("Fig. 3: L1 speed around the target, $\\chi = 0.5$\n" + fc.scale_text(data),
                 fontsize=8)
    fig.tight_layout()
    fc.save(fig, args, "fig3_l1_maps")


STYLE = {("stick", 1.0): ("tab:red", "-"), ("stick", 0.01): ("tab:red", "--"),
         ("slip", 1.0): ("tab:green", "-"), ("slip", 0.01): ("tab:green", "--")}


def _style(r):
    return STYLE.get((r["rule"], r["mu"]), ("tab:purple", ":"))


def plot_transverse(data, args, plt):
    fig, ax = plt.subplots(figsize=(6, 4.2))
    for r in data["results"]:
        c, ls = _style(r)
        h, v = r["transverse"]["h"], r["transverse"]["vx"]
        pts = [(a, b) for a, b in zip(h, v) if a > 0 and fc.finite(b)]
        ax.plot([a for a, _ in pts], [b for _, b in pts], ls, color=c,
                label="%s, $\\mu = %g$" % (r["rule"], r["mu"]))
    ax.set(xlabel="height above the target's face $h$ (mean radii)",
           ylabel="$v_x / U_0$ at $0.25 D_t$ off the centre line", xlim=(0, None), ylim=(0, None))
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title("Fig. 3b: transverse velocity near the target\n" + fc.scale_text(data),
                 fontsize=8)
    fc.save(fig, args, "fig3b_transverse")


def plot_longitudinal(data, args, plt):
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4.2))
    for r in data["results"]:
        c, ls = _style(r)
        h, v = r["longitudinal"]["h"], r["longitudinal"]["vy"]
        pts = [(a, -b) for a, b in zip(h, v) if a > 0 and fc.finite(b)]
        lab = "%s, $\\mu = %g$" % (r["rule"], r["mu"])
        ax.plot([a for a, _ in pts], [b for _, b in pts], ls, color=c, label=lab)
        bx.semilogy([a for a, _ in pts], [max(b, 1e-5) for _, b in pts], ls, color=c, label=lab)
        dz = r["deadzone"]
        if r["mu"] == MAP_MU and dz.get("fit_height") is not None:
            hh = [dz["fit_height"] * i / 50 for i in range(1, 51)]
            if r["rule"] == "stick" and dz.get("ell"):
                fit = [dz["amplitude"] * math.exp(a / dz["ell"]) for a in hh]
                flab = "fit, stick $\\mu=1$: $%.3g\\,e^{h/%.1f}$" % (dz["amplitude"], dz["ell"])
            elif dz.get("slope"):
                fit = [dz["slope"] * a for a in hh]
                flab = "fit, slip $\\mu=1$: $%.4f\\,h$" % dz["slope"]
            else:
                fit = None
            for a in (ax, bx) if fit else ():
                a.plot(hh, fit, ":", color=c, lw=1.6, label=flab)
        le = r.get("local_exp")
        if r["rule"] == "stick" and le:
            hh = [le["h_from"] + (le["h_to"] - le["h_from"]) * i / 20 for i in range(21)]
            bx.semilogy(hh, [le["amplitude"] * math.exp(a / le["ell"]) for a in hh], "-",
                        color=c, lw=4, alpha=0.3,
                        label="local fit below $0.1 U_0$, stick $\\mu = %g$: $\\ell = %.2f$"
                        % (r["mu"], le["ell"]))
    ax.set(xlabel="height above the target's face $h$ (mean radii)",
           ylabel="$-v_y / U_0$ on the centre line", xlim=(0, None), ylim=(0, None))
    top = max(r["scene"]["target_top_y"] for r in data["results"])
    bx.set(xlabel="$h$ (mean radii)", ylabel="$-v_y / U_0$ (log)", xlim=(0, 4 * top),
           ylim=(1e-4, 1.5))
    for a in (ax, bx):
        a.grid(alpha=0.3)
        a.legend(fontsize=7)
    ax.set_title("Fig. 3c: longitudinal velocity on the centre line", fontsize=9)
    bx.set_title("near the target, logarithmic", fontsize=9)
    fig.suptitle(fc.scale_text(data), fontsize=8, y=0.995)
    fig.tight_layout(rect=(0, 0, 1, 0.96))
    fc.save(fig, args, "fig3c_longitudinal")


def plot(data, args):
    plt = fc.matplotlib_pyplot()
    plot_maps(data, args, plt)
    plot_transverse(data, args, plt)
    plot_longitudinal(data, args, plt)


if __name__ == "__main__":
    fc.run_main(NAME, compute, plot, fc.parse(fc.parser(__doc__)))
