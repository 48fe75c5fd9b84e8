#!/usr/bin/env python3
"""granjet-theory: CSV shape and values of every subcommand, and its errors.

Run as: test_cli.py PATH/TO/granjet-theory GROUP (groups: output, errors)."""
import csv
import io
import math
import subprocess
import sys

PROG = sys.argv[1]
failures = []


def run(*args):
    p = subprocess.run([PROG, *args], capture_output=True, text=True, timeout=120)
    return p.returncode, p.stdout, p.stderr


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL:", what)


def table(*args):
    rc, out, err = run(*args)
    check(rc == 0, f"{args}: exit {rc}, stderr {err!r}")
    rows = list(csv.reader(io.StringIO(out)))
    return rows[0], [[float(x) for x in r] for r in rows[1:]]


def close(a, b, tol):
    return abs(a - b) <= tol * max(1.0, abs(b))


def group_output():
    head, rows = table("pb", "--lambda", "2,2.1", "--bins", "20")
    check(head == ["lambda", "b_lo", "b_hi", "P"], f"pb header {head}")
    check(len(rows) == 40, f"pb rows {len(rows)}")
    for lam in (2.0, 2.1):
        mass = sum((r[2] - r[1]) * r[3] for r in rows if r[0] == lam)
        check(close(mass, 1.0, 1e-13), f"pb lambda={lam} normalised: {mass}")
    first = rows[0]  # dense limit, bin [0, 0.05]: (2/pi) asin(0.05) / 0.05
    check(close(first[3], (2 / math.pi) * math.asin(0.05) / 0.05, 1e-14), f"pb dense bin {first}")

    head, rows = table("pb-mc", "--gap", "0.1", "--samples", "200000", "--seed", "3", "--bins", "10")
    check(head[:4] == ["b_lo", "b_hi", "P", "P_analytic"], f"pb-mc header {head}")
    check(len(rows) == 10, "pb-mc rows")
    check(close(sum(0.1 * r[2] for r in rows), 1.0, 1e-12), "pb-mc histogram normalised")
    for r in rows:  # 2e4 samples per bin: 5 sigma is about 4 % of the density
        check(abs(r[2] - r[4]) < 0.05 * r[4], f"pb-mc MC vs exact polydisperse {r}")
    _, again = table("pb-mc", "--gap", "0.1", "--samples", "200000", "--seed", "3", "--bins", "10")
    check(again == rows, "pb-mc same seed, same output")

    head, rows = table("gamma", "--mu", "0.1,inf", "--eps", "0.9", "--points", "11")
    check(head == ["mu", "b", "gamma"], f"gamma header {head}")
    check(len(rows) == 22, "gamma rows")
    stick = [r for r in rows if math.isinf(r[0])]
    for r in stick:  # the paper's stick branch for discs
        b = r[1]
        check(close(r[2], 0.19 * (1 - b * b) + 5 * b * b / 9, 1e-14), f"gamma stick {r}")

    head, rows = table("dissipation", "--mu", "0,1,inf", "--eps", "0.9")
    check(head == ["mu", "D", "abserr", "bstar"], f"dissipation header {head}")
    check(close(rows[0][1], 0.095, 1e-14), f"D(0) {rows[0]}")
    check(close(rows[2][1], 0.095 + 5 / 18, 1e-14), f"D(inf) {rows[2]}")
    check(rows[0][3] == 0.0 and rows[2][3] == 1.0, "bstar limits")
    check(all(r[2] < 1e-12 for r in rows), "abserr small")
    _, tot = table("dissipation", "--mu", "inf", "--eps", "0.9", "--energy", "total", "--lambda", "2")
    check(close(tot[0][1], 0.095 + 1 / 6, 1e-14), f"D(inf) total energy {tot}")

    head, rows = table("euler", "--chi", "0.5,1")
    check(head == ["chi", "theta_deg", "A_euler"], f"euler header {head}")
    for chi, theta, a in rows:
        check(close(a * chi, 1 - math.cos(math.radians(theta)), 1e-12), f"euler momentum {chi}")

    head, rows = table("cone", "--ab", "0.35", "--chi", "0.5")
    check(head[:2] == ["chi", "psi0_deg"], f"cone header {head}")
    check(abs(rows[0][1] - 34.4) < 0.05, f"cone A-B = 0.35 at chi 0.5: {rows[0]}")

    rc, out, _ = run()
    check(rc == 0 and "D(mu)" in out and "Psi0" in out, "summary runs")
    rc, out, _ = run("--help")
    check(rc == 0 and "usage:" in out, "--help")
    rc, out, _ = run("dissipation", "--help")
    check(rc == 0 and "usage:" in out, "subcommand --help")


def group_errors():
    bad = [
        (["nosuch"], "unknown subcommand"),
        (["pb"], "missing required option '--lambda'"),
        (["pb", "--lambda", "1.5"], "lambda must be in [2, inf], got 1.5"),
        (["pb", "--lambda", "2,abc"], "cannot read 'abc'"),
        (["pb", "--lambda", "2,,3"], "empty item"),
        (["pb", "--lambda", "2,"], "empty item"),
        (["pb-mc", "--gap", "0.1", "--samples", "10", "--seed", "1", "--pmin", "0"], "--pmin: r_min must be in (0, inf), got 0"),
        (["pb", "--lambda", "2", "--bins", "0"], "--bins must be an integer"),
        (["pb", "--lambda", "2", "--bins", "2.5"], "--bins must be an integer"),
        (["pb", "--lambda"], "needs a value"),
        (["pb", "--lambda", "2", "--lambda", "3"], "given twice"),
        (["pb", "--lambda", "2", "--colour", "red"], "unknown option '--colour'"),
        (["pb-mc", "--gap", "-1", "--samples", "10", "--seed", "1"], "gap must be in [0, inf], got -1"),
        (["pb-mc", "--gap", "0.1", "--samples", "0", "--seed", "1"], "--samples must be an integer"),
        (["pb-mc", "--gap", "0.1", "--samples", "10", "--seed", "-3"], "--seed must be an integer"),
        (["pb-mc", "--gap", "0.1", "--samples", "10", "--seed", "1", "--pmin", "1.3"], "must not exceed"),
        (["gamma", "--mu", "-1", "--eps", "0.9"], "mu must be >= 0"),
        (["gamma", "--mu", "0.1", "--eps", "1.5"], "eps must be in [0, 1], got 1.5"),
        (["gamma", "--mu", "0.1"], "missing required option '--eps'"),
        (["gamma", "--mu", "0.1", "--eps", "0.9", "--energy", "kinetic"], "translational, total"),
        (["gamma", "--mu", "0.1", "--eps", "0.9", "--points", "1"], "--points must be an integer"),
        (["dissipation", "--mu", "nan", "--eps", "0.9"], "cannot read 'nan'"),
        (["dissipation", "--mu", "0.1", "--eps", "0.9", "--q", "2"], "q must be in [0, 1], got 2"),
        (["dissipation", "--mu", "0.1", "--eps", "0.9", "--lambda", "1"], "lambda must be in [2, inf], got 1"),
        (["euler", "--chi", "-1"], "chi"),
        (["cone", "--ab", "0.35"], "missing required option '--chi'"),
        (["cone", "--ab", "-0.35", "--chi", "0.5"], "ab"),
    ]
    for args, needle in bad:
        rc, out, err = run(*args)
        check(rc == 2, f"{args}: exit {rc}, expected 2 (stderr {err!r})")
        check(needle in err, f"{args}: stderr {err!r} lacks {needle!r}")
        check(out == "", f"{args}: printed to stdout on error: {out!r}")


{"output": group_output, "errors": group_errors}[sys.argv[2]]()
print(f"{'FAILED' if failures else 'OK'}: {len(failures)} failure(s)")
sys.exit(1 if failures else 0)
