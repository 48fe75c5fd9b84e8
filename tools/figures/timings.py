#!/usr/bin/python3
"""Prints, as a Markdown table, the scale and the measured cost of every
figure from the figure JSONs in DIR (default doc/figures): jet runs, the
wall and CPU time of those runs as measured when each was made (failed jet
attempts included), and the wall time of the script's last computing call.

usage: tools/figures/timings.py [DIR]"""
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import figcommon as fc  # noqa: E402

ORDER = ["fig2_cone", "fig3_deadzone", "fig5_pb", "fig6_gamma", "fig7_friction", "fig8_corr",
         "fig9_size"]


def main(d):
    print("| figure | scale | jet runs | run wall time | run CPU time | script wall time |")
    print("|---|---|---|---|---|---|")
    for name in ORDER:
        path = os.path.join(d, name + ".json")
        if not os.path.exists(path):
            continue
        with open(path) as f:
            data = json.load(f)
        if "scale_info" in data:
            s = data["scale_info"]
            dj = s["dj"] if not isinstance(s["dj"], list) else "%g-%g" % (min(s["dj"]),
                                                                          max(s["dj"]))
            scale = "D_j = %s d, dt = %g" % (dj, s["dt"])
            runs = "%d" % s["runs"] + (" (+%d failed)" % len(data["failed_attempts"])
                                      if data.get("failed_attempts") else "")
            cpu = data.get("simulation_cpu_s")
            row = [scale, runs, "%.0f s" % data["simulation_time_s"],
                   "%.0f s" % cpu if cpu is not None else "-"]
        else:
            row = ["exact", "0", "-", "-"]
        print("| %s (`%s.py`) | %s | %.0f s |" % (data["figure"], name, " | ".join(row),
                                                  data["wall_time_s"]))


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else os.path.join(fc.ROOT, "doc", "figures"))
