#!/usr/bin/env python3
"""granjet-gas: CSV shape, conservation and temperatures, errors.

usage: test_gas_cli.py PATH/TO/granjet-gas"""
import csv
import io
import subprocess
import sys

PROG = sys.argv[1]
failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL:", what)


def run(*args):
    return subprocess.run([PROG, *args], capture_output=True, text=True, timeout=120)


p = run("--n", "400", "--phi", "0.4", "--p", "0.4", "--eps", "0.9", "--mu", "0.5",
        "--time", "4", "--every", "100", "--seed", "7")
check(p.returncode == 0, f"run failed: {p.stderr}")
rows = list(csv.DictReader(io.StringIO(p.stdout)))
check(list(rows[0].keys()) == ["t", "collisions_per_grain", "T_tr", "T_rot", "Z", "max_overlap",
                               "mean_overlap", "px", "py", "L"], f"header {list(rows[0].keys())}")
check(len(rows) == 5, f"{len(rows)} rows for t = 0 .. 4 every 1")
check(abs(float(rows[0]["T_tr"]) - 1) < 1e-12 and abs(float(rows[0]["T_rot"]) - 1) < 1e-12,
      "initial temperatures are exactly the requested one")
for r in rows:
    check(abs(float(r["px"])) < 1e-10 and abs(float(r["py"])) < 1e-10, f"momentum {r}")
T = [float(r["T_tr"]) + float(r["T_rot"]) / 2 for r in rows]
check(all(b <= a * (1 + 1e-12) for a, b in zip(T, T[1:])), f"an inelastic gas cools: {T}")
check(float(rows[-1]["collisions_per_grain"]) > 5, "collisions happen")
q = run("--n", "400", "--phi", "0.4", "--p", "0.4", "--eps", "0.9", "--mu", "0.5",
        "--time", "4", "--every", "100", "--seed", "7")
check(q.stdout == p.stdout, "same seed, same output")
m = run("--n", "300", "--phi", "0.3", "--time", "1", "--max-displacement", "0.02", "--every", "10")
check(m.returncode == 0 and m.stdout.count("\n") > 3, f"--max-displacement run: {m.stderr}")
check(run("--help").returncode == 0, "--help")

for args, needle in [
    (["--phi", "0.89", "--n", "100"], "too high to place"),
    (["--n", "-5"], "--n must be in"),
    (["--n", "10.5"], "whole numbers"),
    (["--colour", "red"], "unknown option"),
    (["--dt", "0.01", "--max-displacement", "0.1"], "not both"),
    (["--eps", "2"], "--eps must be in [0, 1]"),
    (["--phi"], "needs a value"),
]:
    e = run(*args)
    check(e.returncode == 2 and needle in e.stderr and e.stdout == "", f"{args}: {e.returncode} {e.stderr!r}")

print(f"{'FAILED' if failures else 'OK'}: {len(failures)} failure(s)")
sys.exit(1 if failures else 0)
