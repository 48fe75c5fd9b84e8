#!/usr/bin/python3
"""Draws the theory figures of doc/theory.md from granjet-theory's CSV output.

usage: tools/plot_theory.py [BUILD_DIR=build] [OUT_DIR=doc/figures]
Needs Debian's python3-matplotlib (run with /usr/bin/python3)."""
import csv
import io
import math
import subprocess
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

build = sys.argv[1] if len(sys.argv) > 1 else "build"
out = sys.argv[2] if len(sys.argv) > 2 else "doc/figures"
prog = f"{build}/examples/granjet-theory"


def rows(*args):
    text = subprocess.run([prog, *args], check=True, capture_output=True, text=True).stdout
    return [{k: float(v) for k, v in r.items()} for r in csv.DictReader(io.StringIO(text))]


def save(fig, name):
    fig.tight_layout()
    fig.savefig(f"{out}/{name}", dpi=120)
    print(f"wrote {out}/{name}")


# P(b) for several spacings, and the polydisperse Monte Carlo (paper Fig. 5).
fig, ax = plt.subplots(figsize=(6, 4.2))
for lam in ["2", "2.1", "2.5", "4", "inf"]:
    r = rows("pb", "--lambda", lam, "--bins", "400")
    label = {"2": "dense limit, $\\lambda = 2r$", "inf": "dilute limit, $\\lambda = \\infty$"}.get(
        lam, f"$\\lambda = {lam}r$")
    ax.plot([0.5 * (x["b_lo"] + x["b_hi"]) for x in r], [x["P"] for x in r], label=label)
mc = rows("pb-mc", "--gap", "0.1", "--samples", "50000000", "--seed", "1", "--bins", "50")
ax.plot([0.5 * (x["b_lo"] + x["b_hi"]) for x in mc], [x["P"] for x in mc], "k.", ms=4,
        label="Monte Carlo, $5\\cdot10^7$ polydisperse\ncollisions, radii 0.8-1.2, gap 0.1r")
ax.set_xlabel("collision parameter $|b|$")
ax.set_ylabel("$P(b)$ (bin-averaged)")
ax.set_ylim(0, 6)
ax.set_xlim(0, 1)
ax.legend(fontsize=8, loc="upper left")
ax.set_title("Distribution of collision parameters (paper Fig. 5)", fontsize=10)
save(fig, "theory_pb.png")

# gamma(b) for several mu (paper Fig. 6), translational convention, discs, eps = 0.9.
fig, ax = plt.subplots(figsize=(6, 4.2))
mus = ["0", "0.05", "0.2", "0.5", "1", "inf"]
r = rows("gamma", "--mu", ",".join(mus), "--eps", "0.9", "--points", "801")
for mu in mus:
    m = float(mu)
    pts = [x for x in r if x["mu"] == m or (math.isinf(m) and math.isinf(x["mu"]))]
    name = "\\infty" if mu == "inf" else mu
    ax.plot([x["b"] for x in pts], [x["gamma"] for x in pts], label=f"$\\mu = {name}$")
ax.set_xlabel("collision parameter $|b|$")
ax.set_ylabel("fraction of energy lost, $\\gamma(b)$")
ax.set_xlim(0, 1)
ax.set_ylim(0, 0.6)
ax.legend(fontsize=8)
ax.set_title("Energy lost in one collision, discs, $\\epsilon = 0.9$ (paper Fig. 6)", fontsize=10)
save(fig, "theory_gamma.png")

# D(mu) (the theory curve of paper Fig. 7).
fig, ax = plt.subplots(figsize=(6, 4.2))
mu = [10 ** (-4 + 8 * i / 400) for i in range(401)]
mu_text = ",".join(f"{m:.6g}" for m in mu)
for lam, energy, style in [("2", "translational", "-"), ("2.1", "translational", "--"),
                           ("2", "total", ":")]:
    r = rows("dissipation", "--mu", mu_text, "--eps", "0.9", "--lambda", lam, "--energy", energy)
    ax.semilogx([x["mu"] for x in r], [x["D"] for x in r], style,
                label=f"$\\lambda = {lam}r$, {energy} energy")
ax.axhline(0.095, color="grey", lw=0.7)
ax.axhline(0.095 + 5 / 18, color="grey", lw=0.7)
ax.text(2e-4, 0.1, "$D(0) = (1-\\epsilon^2)/2$", fontsize=8)
ax.text(2e-4, 0.095 + 5 / 18 - 0.015, "$D(\\infty) = D(0) + (2q-q^2)/2$", fontsize=8)
ax.set_xlabel("friction coefficient $\\mu$")
ax.set_ylabel("$D(\\mu) = \\int P(b)\\,\\gamma(b)\\,db$")
ax.legend(fontsize=8, loc="lower right")
ax.set_title("Mean-field dissipation, discs, $\\epsilon = 0.9$ (theory of paper Fig. 7)",
             fontsize=10)
save(fig, "theory_D.png")

# Cone angle against chi: the A - B = 0.35 line and the ideal fluid (theory of paper Fig. 2).
fig, ax = plt.subplots(figsize=(6, 4.2))
chi = [0.02 * i for i in range(1, 201)]
chi_text = ",".join(f"{c:.6g}" for c in chi)
e = rows("euler", "--chi", chi_text)
ax.plot([x["chi"] for x in e], [x["theta_deg"] for x in e], label="ideal fluid (2D Euler, flat plate)")
chi_cone = [c for c in chi if 0.35 * c <= 2]
c = rows("cone", "--ab", "0.35", "--chi", ",".join(f"{x:.6g}" for x in chi_cone))
ax.plot([x["chi"] for x in c], [x["psi0_deg"] for x in c], "k--", label="$A - B = 0.35$, exact")
ax.plot([x["chi"] for x in c], [x["psi0_small_deg"] for x in c], "k:",
        label="$A - B = 0.35$, $\\Psi_0 = \\sqrt{2(A-B)\\chi}$")
ax.set_xlabel("$\\chi = D_t / D_j$")
ax.set_ylabel("cone angle $\\Psi_0$ (degrees)")
ax.set_xlim(0, 4)
ax.legend(fontsize=8)
ax.set_title("Cone angle: granular reference line and ideal fluid (paper Fig. 2)", fontsize=10)
save(fig, "theory_cone.png")
