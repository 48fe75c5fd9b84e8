#!/usr/bin/python3
"""Draws the physics record of doc/jet.md from granjet-jet output directories:
the collision parameters resolved in the flow against the mean-field P(b), the
pair correlation g(r) of the incoming jet, and the centre-line and transverse
velocity profiles, for a stick and a slip run.

usage: tools/plot_jet_record.py STICK_DIR SLIP_DIR OUT_DIR   (needs python3-matplotlib)"""
import csv
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def table(path):
    with open(path) as f:
        return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(f)]


def main(stick, slip, out):
    runs = {"stick": stick, "slip": slip}
    fig, ax = plt.subplots(1, 3, figsize=(15, 4.2))
    for rule, d in runs.items():
        res = json.load(open(os.path.join(d, "results.json")))
        b = table(os.path.join(d, "bhist.csv"))
        centres = [(r["b_lo"] + r["b_hi"]) / 2 for r in b]
        ax[0].step(centres, [r["density"] for r in b], where="mid",
                   label=f"{rule}: {res['bhist']['collisions']:.3g} collisions in the flow")
        c = table(os.path.join(d, "corr.csv"))
        ax[1].plot([r["r"] for r in c], [r["g"] for r in c],
                   label=f"{rule} run: decay length {res['corr']['decay_length']:.2f} "
                         f"+- {res['corr']['decay_length_err']:.2f}")
        lon = [r for r in table(os.path.join(d, "profile_longitudinal.csv")) if r["h"] > 0]
        ax[2].plot([r["h"] for r in lon], [-r["vy"] for r in lon], label=f"{rule}: -v_y on the axis")
        tr = [r for r in table(os.path.join(d, "profile_transverse.csv")) if r["h"] > 0]
        ax[2].plot([r["h"] for r in tr], [r["vx"] for r in tr], "--",
                   label=f"{rule}: v_x at 0.25 D_t off the axis")
    theory = table(os.path.join(stick, "bhist.csv"))
    ax[0].step([(r["b_lo"] + r["b_hi"]) / 2 for r in theory], [r["density_theory"] for r in theory],
               where="mid", color="k", label="mean-field P(b), lambda from phi")
    ax[0].set(xlabel="collision parameter b", ylabel="density", title="P(b): flow against theory")
    ax[1].set(xlabel="r (mean radii)", ylabel="g(r)", xlim=(0, 20), title="g(r) of the incoming jet")
    ax[2].set(xlabel="height above the target's face (mean radii)", ylabel="velocity / U0",
              xlim=(0, 200), title="time-averaged profiles")
    for a in ax:
        a.legend(fontsize=7)
        a.grid(alpha=0.3)
    fig.tight_layout()
    path = os.path.join(out, "jet_record.png")
    fig.savefig(path, dpi=110)
    print(path)


if __name__ == "__main__":
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    main(*sys.argv[1:])
