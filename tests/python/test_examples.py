#!/usr/bin/env python3
"""The experiment's examples: examples/impact.c (built by meson) and
examples/python/jet_impact.py run the same scene, print the same Psi0 and
A - B as granjet-jet's results.json (to the last printed digit), and write
what they say (results.json and the CSVs; a VTK snapshot).

usage: test_examples.py PATH/TO/impact PATH/TO/granjet-jet"""
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from gj_pycheck import check, done  # noqa: E402

C_EXAMPLE, CLI = sys.argv[1], sys.argv[2]
PY_EXAMPLE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "examples", "python",
                          "jet_impact.py")
tmp = tempfile.mkdtemp(prefix="gj-examples-")
try:
    c = subprocess.run([C_EXAMPLE, tmp], capture_output=True, text=True, timeout=300)
    check(c.returncode == 0 and c.stdout.startswith("Psi0 = "), f"impact.c: {c.returncode} {c.stderr}")
    for name in ("results.json", "fields.csv", "cone_windows.csv", "steady.csv", "corr.csv",
                 "bhist.csv", "profile_transverse.csv", "profile_longitudinal.csv"):
        check(os.path.exists(os.path.join(tmp, name)), f"impact.c wrote {name}")
    with open(os.path.join(tmp, "results.json")) as f:
        res = json.load(f)
    py = subprocess.run([sys.executable, PY_EXAMPLE, tmp], capture_output=True, text=True,
                        timeout=300)
    check(py.returncode == 0 and py.stdout == c.stdout,
          f"jet_impact.py prints what impact.c does: {py.stdout!r} vs {c.stdout!r} {py.stderr}")
    vtp = os.path.join(tmp, "jet_impact.vtp")
    check(os.path.exists(vtp) and open(vtp, "rb").read(40).startswith(b"<?xml"),
          "jet_impact.py wrote its VTK snapshot")
    cli_out = os.path.join(tmp, "cli")
    cli = subprocess.run([CLI, "--quiet", "--dj", "20", "--out", cli_out], capture_output=True,
                         text=True, timeout=300)
    with open(os.path.join(cli_out, "results.json")) as f:
        ref = json.load(f)
    check(ref["cone"] == res["cone"], "granjet-jet --dj 20 measures the same cone, bit for bit")
    m = re.match(r"Psi0 = ([0-9.]+) \+- ([0-9.]+) deg", c.stdout)
    check(m is not None and m.group(1) == "%.2f" % ref["cone"]["psi0_deg_mean"],
          f"the printed Psi0 is results.json's: {c.stdout!r}")
finally:
    shutil.rmtree(tmp, ignore_errors=True)
done()
