#!/usr/bin/python3
"""Draws the interval report of bench_jet (--report-every T, on stderr): the
cost per step and the simulated time per wall second, and the largest
end-of-step overlap over all pairs, against simulated time.

usage: tools/plot_bench_intervals.py REPORT.csv OUT.png   (needs python3-matplotlib)
The report of doc/performance.md (2026-12-22) is doc/figures/bench_jet_2000.csv:
  GJ_BENCH_CPU_TIME=1 build/tests/bench_jet --n 140000 --time 2000 --dt 0.04 --passes 100 \\
      --skin 0.6 --margin 0.3 --no-gas --report-every 20 2> report.csv"""
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main(report, out):
    with open(report) as f:
        rows = [r for r in csv.DictReader(f) if r.get("interval") == "interval"]
    if not rows:
        sys.exit("%s: no interval lines (bench_jet --report-every writes them on stderr)" % report)
    mid = [(float(r["t_start"]) + float(r["t_end"])) / 2 for r in rows]
    ms = [float(r["ms_per_step"]) for r in rows]
    rate = [float(r["sim_time_per_wall_s"]) for r in rows]
    worst = [100 * float(r["max_overlap_all"]) for r in rows]
    r0 = rows[0]
    fig, ax = plt.subplots(1, 2, figsize=(12, 4.2))
    ax[0].plot(mid, rate, "o-", ms=3, color="tab:blue", label="simulated time per wall second")
    ax[0].axhline(1.0, color="grey", ls="--", lw=1, label="target: 1 time unit per second")
    ax[0].set_xlabel("simulated time (t.u.)")
    ax[0].set_ylabel("simulated time units per wall second")
    ax[0].set_ylim(0, max(rate) * 1.15)
    twin = ax[0].twinx()
    twin.plot(mid, ms, "s-", ms=2, color="tab:orange", alpha=0.6, label="ms per step")
    twin.set_ylabel("ms per step", color="tab:orange")
    twin.set_ylim(0, max(ms) * 1.15)
    lines = ax[0].get_legend_handles_labels()
    lines2 = twin.get_legend_handles_labels()
    ax[0].legend(lines[0] + lines2[0], lines[1] + lines2[1], loc="lower right", fontsize=8)
    ax[0].set_title("cost: N = %s, dt %s, %s (one thread)" % (r0["N"], r0["dt"], r0["variant"]))
    ax[1].plot(mid, worst, "o-", ms=3, color="tab:red", label="largest end-of-step overlap, all pairs")
    ax[1].axhline(1.0, color="grey", ls="--", lw=1, label="1 % of a radius")
    ax[1].set_xlabel("simulated time (t.u.)")
    ax[1].set_ylabel("overlap (% of the smaller radius)")
    ax[1].set_ylim(0, max(1.2, max(worst) * 1.2))
    ax[1].legend(loc="upper right", fontsize=8)
    ax[1].set_title("error per interval of %g t.u." % (float(r0["t_end"]) - float(r0["t_start"])))
    fig.tight_layout()
    fig.savefig(out, dpi=110)


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2])
