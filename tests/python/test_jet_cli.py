#!/usr/bin/env python3
"""granjet-jet, the main job: argument errors, a small stick jet reaching a
steady cone, slip, determinism, the not-steady exit, a long run (30 windows).

usage: test_jet_cli.py PATH/TO/granjet-jet GROUP CAIRO
GROUP: errors | stick | slip | determinism | long; CAIRO: 1 if built with cairo."""
import atexit
import json
import os
import shutil
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET

PROG, GROUP, CAIRO = sys.argv[1], sys.argv[2], sys.argv[3] == "1"
failures = []
PNG = b"\x89PNG\r\n\x1a\n"


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL:", what)


def run(*args, timeout=600):
    return subprocess.run([PROG, "--quiet", *args], capture_output=True, text=True,
                          timeout=timeout)


def load(out):
    with open(os.path.join(out, "results.json")) as f:
        return json.load(f)


def read_bytes(path):
    with open(path, "rb") as f:
        return f.read()


def csv_header(path):
    with open(path) as f:
        return f.readline().strip()


tmp = tempfile.mkdtemp(prefix="gj-jet-cli-")
atexit.register(shutil.rmtree, tmp, True)  # the runs' outputs, whatever happens

if GROUP == "errors":
    cases = [
        (["--chi", "-1"], "--chi"),
        (["--chi", "abc"], "cannot read 'abc'"),
        (["--dj", "3"], "--dj"),
        (["--rule", "sideways"], "--rule"),
        (["--target", "triangle"], "must be one of square, rectangle, disc"),
        (["--threads", "2"], "threads must be in [1, 1]"),
        (["--u0", "1e-6", "--dt", "5e-20"], "more than 1e9 steps"),
        (["--vtk-encoding", "binary"], "no effect without --vtk-every"),
        (["--out", "d" * 4000], "longer than 3900 bytes"),
        (["--windows", "1"], "--windows"),
        (["--seed", "1.5"], "seed must be an integer"),
        (["--mu"], "needs a value"),
        (["--bogus", "1"], "--bogus: unknown option"),
        (["--aspect", "0.5"], "aspect only applies to target rectangle"),
        (["--mu-t", "0.1"], "eps_t and mu_t only apply to rule frictional"),
        (["stray"], "unexpected argument"),
        (["--vtk-every", "2.5"], "whole number"),
        (["--vtk-every", "-1"], "--vtk-every"),
        (["--vtk-encoding", "raw"], "must be one of binary, ascii, base64"),
        (["--vtk-encoding"], "needs a value"),
    ]
    for args, needle in cases:
        out = os.path.join(tmp, "never")
        e = run("--out", out, *args)
        check(e.returncode == 2 and needle in e.stderr and e.stdout == "",
              f"{args}: rc {e.returncode}, stderr {e.stderr!r}")
        check(not os.path.exists(out), f"{args}: created the output directory before failing")
    h = run("--help")
    check(h.returncode == 0 and "--max-time" in h.stdout and "Steady state" in h.stdout,
          "--help documents the flags and the steady-state rule")
    check("--vtk-every K" in h.stdout and "jet.pvd" in h.stdout, "--help documents --vtk-every")
    check("--vtk-encoding E" in h.stdout and "base64 | binary | ascii" in h.stdout,
          "--help documents --vtk-encoding")
    # a file where the directory should go: refused before any work
    blocker = os.path.join(tmp, "file")
    open(blocker, "w").close()
    e = run("--out", blocker)
    check(e.returncode == 2 and "--out" in e.stderr, f"--out on a file: {e.returncode} {e.stderr!r}")
    # not steady within --max-time: exit 1, a clear message, results.json says so
    out = os.path.join(tmp, "short")
    e = run("--dj", "10", "--max-time", "1", "--out", out)
    check(e.returncode == 1 and "NOT STEADY" in e.stdout, f"--max-time 1: {e.returncode} {e.stdout!r}")
    d = load(out)
    check(d["steady_state"]["reached"] is False and d["cone"]["psi0_deg_mean"] is None,
          f"not steady in results.json: {d['steady_state']}")

elif GROUP == "stick":
    # D_j = 20 diameters, chi = 0.5, stick, mu = 0.5: about 15 s
    out = os.path.join(tmp, "stick")
    p = run("--dj", "20", "--out", out)
    check(p.returncode == 0, f"run failed: {p.returncode} {p.stderr}")
    d = load(out)
    cone = d["cone"]
    check(d["steady_state"]["reached"] is True, "steady state reached")
    check(len(cone["windows"]) == 4, f"{len(cone['windows'])} windows")
    # The paper's line is 34.4 degrees at chi = 0.5 and the ideal fluid's 38.3;
    # a wide band still catches a wrong sign, a wrong cut (angles near 0 or
    # 90) or a half-angle confused with a full one.
    psi = cone["psi0_deg_mean"]
    check(psi is not None and 10 < psi < 70, f"Psi0 {psi} in (10, 70) degrees")
    check(cone["psi0_deg_std"] is not None and 0 <= cone["psi0_deg_std"] < 5,
          f"Psi0 std {cone['psi0_deg_std']}")
    check(cone["a_minus_b_mean"] is not None and cone["a_minus_b_mean"] > 0, "A - B > 0")
    check(abs(cone["ideal_fluid_psi0_deg"] - 38.26) < 0.05, f"Euler {cone['ideal_fluid_psi0_deg']}")
    gr = d["grains"]
    check(gr["injected"] == gr["in_domain"] + gr["deleted"] and gr["bookkeeping_exact"] is True,
          f"bookkeeping {gr}")
    check(gr["frozen"] > 0, f"stick freezes grains on the target: {gr['frozen']}")
    js = d["jet_source"]
    check(js["blocks"] >= 1 and js["redraws"] >= 0 and js["dropped"] >= 0
          and js["max_overlap"] is not None and js["max_overlap"] <= 1e-3 + 1e-12,
          f"jet source diagnostics {js}")
    check(d["deadzone"]["height"] is not None and d["deadzone"]["height"] > 0,
          f"deadzone height {d['deadzone']['height']}")
    check(d["run"]["collisions"] > 0, "collisions happen")
    check(d["library_version"].count(".") == 2, f"version {d['library_version']}")
    check(d["parameters"]["seed"] == 1 and d["parameters"]["rule"] == "stick", "parameters")
    for name, header in [("fields.csv", "x,y,vx,vy,speed_l1,grain_speed_l1,phi,samples"),
                         ("profile_transverse.csv", "y,h,vx"),
                         ("profile_longitudinal.csv", "y,h,vy"),
                         ("cone_windows.csv", "window,t_start,t_end,psi0_deg,a_minus_b"),
                         ("steady.csv", "probe,t_end,psi0_deg,psi0_se_deg,grains"),
                         ("corr.csv", "r,C,g"),
                         ("bhist.csv", "b_lo,b_hi,count,density,density_theory")]:
        path = os.path.join(out, name)
        check(os.path.exists(path) and csv_header(path) == header, f"{name} header")
    check(d["run"]["finished"] is True, "the run is finished")
    check(("PNG)" in p.stdout) is CAIRO, f"the summary says PNG with cairo {CAIRO}")
    for name in ("snapshot.png", "l1_map.png"):
        path = os.path.join(out, name)
        if CAIRO:
            with open(path, "rb") as f:
                check(f.read(8) == PNG, f"{name} is a PNG")
        else:
            check(not os.path.exists(path), f"{name} without cairo")
    for word in ("Psi0", "A - B", "0.35", "ideal fluid", "collisions", "wall time"):
        check(word in p.stdout, f"summary mentions {word!r}")
    check(not any(n.endswith((".vtp", ".pvd", ".vti")) for n in os.listdir(out)),
          "no VTK file without --vtk-every")

elif GROUP == "slip":
    out = os.path.join(tmp, "slip")
    p = run("--dj", "10", "--rule", "slip", "--out", out)
    check(p.returncode == 0, f"slip run failed: {p.returncode} {p.stderr}")
    d = load(out)
    check(d["grains"]["frozen"] == 0, f"slip freezes nothing: {d['grains']['frozen']}")
    check(d["grains"]["bookkeeping_exact"] is True, "bookkeeping")
    psi = d["cone"]["psi0_deg_mean"]
    check(psi is not None and 5 < psi < 80, f"slip Psi0 {psi}")
    # the same run with VTK output (doc/output.md; VTK's readers check the
    # files' content in tests/python/test_python_vtk.py): the same results, a
    # snapshot every K steps from step 0 listed in jet.pvd, fields.vti
    vtk_out = os.path.join(tmp, "slip_vtk")
    K = 250
    p = run("--dj", "10", "--rule", "slip", "--vtk-every", str(K), "--vtk-encoding", "binary",
            "--out", vtk_out + "/")
    check(p.returncode == 0 and "snapshots every 250 steps" in p.stdout,
          f"slip run with --vtk-every failed: {p.returncode} {p.stderr}")
    dv = load(vtk_out)
    check("(binary)" in p.stdout, "the binary encoding said")
    check(dv["cone"] == d["cone"] and dv["grains"] == d["grains"],
          "writing snapshots changes no result")
    steps = int(dv["run"]["steps"])
    entries = ET.parse(os.path.join(vtk_out, "jet.pvd")).getroot().find("Collection")
    files = [(float(e.get("timestep")), e.get("file")) for e in entries.findall("DataSet")]
    check(len(files) == steps // K + 1, f"{len(files)} snapshots for {steps} steps every {K}")
    check([f for _, f in files] == [f"snapshot_{k * K:06d}.vtp" for k in range(len(files))],
          f"snapshot names {files[:3]}")
    check(files[0][0] == 0.0 and all(a[0] < b[0] for a, b in zip(files, files[1:])),
          "times start at 0 and increase")
    check(abs(files[-1][0] - dv["run"]["time"]) < 1e-9 * dv["run"]["time"] or steps % K != 0,
          f"last snapshot time {files[-1][0]} vs run time {dv['run']['time']}")
    for _, name in (files[0], files[-1]):
        with open(os.path.join(vtk_out, name), "rb") as f:
            head = f.read(400)
        check(head.startswith(b'<?xml version="1.0"?>\n<VTKFile type="PolyData"') and
              b'header_type="UInt64"' in head, f"{name} is VTK PolyData")
    with open(os.path.join(vtk_out, "fields.vti"), "rb") as f:
        head = f.read(400)
    check(b'<VTKFile type="ImageData"' in head, "fields.vti is VTK ImageData")
    check(not [n for n in os.listdir(vtk_out) if n.endswith(".tmp")], "no temporary file left")
    # The default encoding, base64: the same run, every file base64 with the
    # same bytes in its blocks (decoded here) as the binary run's
    b64_out = os.path.join(tmp, "slip_b64")
    p = run("--dj", "10", "--rule", "slip", "--vtk-every", str(K), "--out", b64_out)
    check(p.returncode == 0 and "(base64)" in p.stdout, f"base64 run: {p.returncode} {p.stderr}")
    db = load(b64_out)
    check(db["cone"] == d["cone"] and db["grains"] == d["grains"], "base64 changes no result")
    vtk_files = sorted(n for n in os.listdir(vtk_out) if n.endswith((".vtp", ".vti", ".pvd")))
    check(vtk_files == sorted(n for n in os.listdir(b64_out) if n.endswith((".vtp", ".vti", ".pvd"))),
          "the same VTK files")

    def blocks(path):
        """Every array's block as raw bytes, in file order: binary, the
        appended data as they are; base64, each inline block decoded."""
        import base64
        import re
        data = read_bytes(path)
        if b'<AppendedData encoding="raw">' in data:
            rest = data[data.index(b"<AppendedData"):]
            return rest[rest.index(b"_") + 1:rest.rindex(b"\n  </AppendedData>")]
        root = ET.fromstring(data)  # plain XML: the whole file parses
        arrays = list(root.iter("DataArray"))
        check(root.find("AppendedData") is None and arrays and
              all(d.get("format") == "binary" for d in arrays),
              f"{path}: every array inline base64")
        return b"".join(base64.b64decode(re.sub(r"\s", "", d.text), validate=True)
                        for d in arrays)

    same = 0
    for name in vtk_files:
        if name.endswith(".pvd"):
            check(read_bytes(os.path.join(vtk_out, name)) == read_bytes(os.path.join(b64_out, name)),
                  "jet.pvd the same")
            continue
        same += blocks(os.path.join(vtk_out, name)) == blocks(os.path.join(b64_out, name))
    check(same == len(vtk_files) - 1, f"{same} of {len(vtk_files) - 1} VTK files hold the same bytes")
    shutil.rmtree(vtk_out)  # some 2 MB of snapshots
    shutil.rmtree(b64_out)

elif GROUP == "determinism":
    res = []
    for k in range(2):
        out = os.path.join(tmp, f"same{k}")
        p = run("--dj", "10", "--seed", "3", "--out", out)
        check(p.returncode == 0, f"run {k} failed: {p.stderr}")
        d = load(out)
        d.pop("timing")
        d["parameters"].pop("out")
        res.append(d)
    check(res[0] == res[1], "same seed, same results.json (apart from timing and --out)")
    check(res[0]["parameters"]["seed"] == 3, "seed recorded")
elif GROUP == "long":
    # A long run at the smallest jet: 30 windows of 5 transits at D_j = 8 d
    # run past t = 2,900 (76 blocks of the jet source). Before the source
    # drew jammed packings again this run died at block 51 (t = 2,000).
    out = os.path.join(tmp, "long")
    p = run("--dj", "8", "--seed", "2", "--window", "5", "--windows", "30",
            "--max-time", "400", "--out", out)
    check(p.returncode == 0, f"long run failed: {p.stderr}")
    d = load(out)
    check(d["steady_state"]["reached"] is True and d["run"]["finished"] is True,
          "steady and finished")
    check(len(d["cone"]["windows"]) == 30, f"{len(d['cone']['windows'])} windows")
    check(d["run"]["time"] > 2000, f"ran to t = {d['run']['time']}")
    gr = d["grains"]
    check(gr["bookkeeping_exact"] is True and gr["injected"] == gr["in_domain"] + gr["deleted"],
          f"bookkeeping {gr}")
    js = d["jet_source"]
    check(js["blocks"] > 51 and js["max_overlap"] <= 1e-3 + 1e-12, f"jet source {js}")
else:
    sys.exit(f"unknown group {GROUP}")

print(f"{'FAILED' if failures else 'OK'}: {len(failures)} failure(s)")
sys.exit(1 if failures else 0)
