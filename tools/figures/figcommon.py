"""Shared helpers of the paper-figure scripts in tools/figures/.

Each figure script does three things:
  compute(args)  -> a JSON-serialisable dict: what the figure plots, the scale
                    it was made at, the runs it used and how long they took;
  plot(data, args) -> PNG files in --out;
  main: parses the common flags, computes (or, with --replot, reads the
        figure's JSON from --out), writes the JSON beside the PNGs, plots.

Jet figures run the experiment through the Python module
(granjet.Impact: the same results as granjet-jet's, bit for bit), one run at a
time, with seed 1; a run that fails is retried with the next seed, at most
RETRIES times, and the seed used and the failed attempts are recorded in the
figure's JSON. Every run is cached under --cache (default BUILD/figures-cache)
in a directory named by a hash of the run's parameters and of libgranjet.so:
the same parameters with the same library give the same bits, so a cached run
is reused; a rebuilt library with any change runs again. Theory figures call
the library through the same module (python/granjet).

Needs /usr/bin/python3 with Debian's python3-matplotlib (and numpy).
"""
import argparse
import datetime
import hashlib
import json
import math
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

# The paper's scale (doc/jet.md, "Physics record"): D_j = 100 grain diameters; our default
# reduced scales are chosen per figure (each docstring says which).
PAPER_DJ = 100
PAPER_AB = 0.35          # the paper's reference line A - B = 0.35

# The experiment's defaults (granjet.Impact, granjet-jet's), written out so
# that every run records them; dt 0.04 is what the default dt = 0 gives at
# u0 = 1 (0.04 / u0).
JET_DEFAULTS = {"chi": 0.5, "rule": "stick", "mu": 0.5, "eps": 0.9, "p": 0.4, "phi": 0.82,
                "seed": 1, "dt": 0.04, "target": "square"}


# ---- arguments -------------------------------------------------------------

def parser(description, jet=True):
    """The flags every figure script takes."""
    p = argparse.ArgumentParser(description=description,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", default=os.path.join(ROOT, "doc", "figures"),
                   help="directory for the PNG and the figure's JSON (default doc/figures)")
    p.add_argument("--build", default=os.path.join(ROOT, "build"),
                   help="meson build directory with lib/libgranjet.so (default build)")
    p.add_argument("--quick", action="store_true",
                   help="a tiny version for tests (seconds): not physics")
    p.add_argument("--replot", action="store_true",
                   help="draw from the figure's JSON in --out; compute nothing")
    if jet:
        p.add_argument("--paper", action="store_true",
                       help="the paper's scale (D_j = 100 grain diameters): hours")
        p.add_argument("--cache", default=None,
                       help="directory of cached jet runs (default BUILD/figures-cache)")
        p.add_argument("--rerun", action="store_true",
                       help="ignore cached runs and run again")
    else:   # accepted so that all.sh can pass the same flags to every script
        p.add_argument("--paper", action="store_true",
                       help="the same as the default: this figure is exact at any scale")
        p.add_argument("--cache", default=None, help="unused (no jet runs)")
        p.add_argument("--rerun", action="store_true", help="unused (no jet runs)")
    return p


def parse(p, argv=None):
    args = p.parse_args(argv)
    if args.paper and args.quick:
        p.error("--paper and --quick exclude each other")
    args.scale = "quick" if args.quick else ("paper" if args.paper else "reduced")
    args.out = os.path.abspath(args.out)
    args.build = os.path.abspath(args.build)
    if hasattr(args, "cache"):
        args.cache = os.path.abspath(args.cache or os.path.join(args.build, "figures-cache"))
    return args


def library_path(build):
    return os.path.join(build, "lib", "libgranjet.so")


def granjet(args):
    """The ctypes module, loaded on BUILD's library (GRANJET_LIBRARY wins)."""
    os.environ.setdefault("GRANJET_LIBRARY", library_path(args.build))
    sys.path.insert(0, os.path.join(ROOT, "python"))
    import granjet as g  # noqa: E402
    return g


def matplotlib_pyplot():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


# ---- provenance --------------------------------------------------------------

def _sha256(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def git_commit():
    try:
        c = subprocess.run(["git", "-C", ROOT, "rev-parse", "HEAD"], capture_output=True,
                           text=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "-C", ROOT, "status", "--porcelain", "--", "lib",
                                "include", "examples"], capture_output=True, text=True,
                               check=True).stdout.strip()
        return c + ("+dirty" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return None


def provenance(args, g=None):
    return {"created_utc": datetime.datetime.now(datetime.timezone.utc)
            .strftime("%Y-%m-%d %H:%M:%S"),
            "git_commit": git_commit(),
            "library_version": g.version() if g is not None else None,
            "command": " ".join([os.path.relpath(sys.argv[0], ROOT)] + sys.argv[1:]),
            "scale": args.scale,
            "load_average_at_end": list(os.getloadavg())}


# ---- figure JSON and PNG ---------------------------------------------------------

def json_path(args, name):
    return os.path.join(args.out, name + ".json")


def _clean(o):
    """JSON has no NaN or inf: write them as null."""
    if isinstance(o, float):
        return o if math.isfinite(o) else None
    if isinstance(o, dict):
        return {k: _clean(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_clean(v) for v in o]
    if hasattr(o, "tolist"):
        return _clean(o.tolist())
    return o


def write_json(args, name, data):
    os.makedirs(args.out, exist_ok=True)
    path = json_path(args, name)
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        json.dump(_clean(data), f, separators=(",", ":"), allow_nan=False)
        f.write("\n")
    os.replace(tmp, path)
    print("wrote", path)


def read_json(args, name):
    path = json_path(args, name)
    if not os.path.exists(path):
        sys.exit("%s: no figure data; run without --replot first" % path)
    with open(path) as f:
        return json.load(f)


def save(fig, args, name):
    os.makedirs(args.out, exist_ok=True)
    fig.tight_layout()
    path = os.path.join(args.out, name + ".png")
    fig.savefig(path, dpi=120)
    print("wrote", path)
    return path


def scale_text(data):
    """The line every jet figure carries: its scale against the paper's."""
    s = data["scale_info"]
    dj = s.get("dj")
    djt = ("D_j = %s d" % _fmt(dj)) if not isinstance(dj, list) else \
        "D_j = %s to %s d" % (_fmt(min(dj)), _fmt(max(dj)))
    kind = {"quick": "QUICK TEST RUN, not physics", "reduced": "reduced scale",
            "paper": "paper scale"}[data["provenance"]["scale"]]
    text = ("%s: %s (paper: %d d), dt = %s, %d run%s"
            % (kind, djt, PAPER_DJ, _fmt(s["dt"]), s["runs"], "" if s["runs"] == 1 else "s"))
    if s.get("note"):
        text += ", " + s["note"]
    return text


def sci(x):
    """5e7 as LaTeX 5\\cdot10^{7} for matplotlib labels."""
    m, e = ("%.0e" % x).split("e")
    return "$%s\\cdot10^{%d}$" % (m, int(e))


def _fmt(v):
    return ("%g" % v) if isinstance(v, (int, float)) else str(v)


def run_main(name, compute, plot, args):
    """Common driver: compute (or read with --replot), write the JSON, plot."""
    t0 = time.monotonic()
    if args.replot:
        data = read_json(args, name)
    else:
        data = compute(args)
        data["wall_time_s"] = time.monotonic() - t0
        write_json(args, name, data)
    plot(data, args)
    print("%s: %.1f s (this invocation)" % (name, time.monotonic() - t0))
    return data


# ---- jet runs ------------------------------------------------------------------

class JetRunner:
    """Runs the experiment (granjet.Impact) one run at a time, with a cache
    of finished runs."""

    def __init__(self, args):
        self.args = args
        lib = os.environ.get("GRANJET_LIBRARY") or library_path(args.build)
        if not os.path.exists(lib):   # before the import, which would fail on it
            sys.exit("%s: not found (build first: meson compile -C %s)" % (lib, args.build))
        self.g = granjet(args)
        lib = self.g.library_path
        self.binaries = _sha256(os.path.realpath(lib))[:16]
        self.used = []           # every run this figure used, in order
        self.failed = []         # attempts whose jet source failed (retried with the next seed)
        os.makedirs(args.cache, exist_ok=True)

    def key(self, params):
        text = json.dumps({"params": {k: params[k] for k in sorted(params)},
                           "binaries": self.binaries}, sort_keys=True)
        return hashlib.sha1(text.encode()).hexdigest()[:16]

    def run(self, retries=0, **params):
        """One run; returns a dict: params (with the seed used), results
        (results.json's content), dir (its files), wall_s and cpu_s (of the
        run when it was made), cached, steady, failed_seeds (seeds whose run
        failed)."""
        full = dict(JET_DEFAULTS)
        full.update(params)
        failed = []
        for attempt in range(retries + 1):
            r = self._run_one(dict(full, seed=full["seed"] + attempt))
            if r is not None:
                break
            failed.append(full["seed"] + attempt)
        else:
            sys.exit("the experiment failed for seeds %s; see %s" % (failed, self.args.cache))
        r["failed_seeds"] = failed
        if all(u["dir"] != r["dir"] for u in self.used):     # a run asked twice counts once
            self.used.append(r)
        return r

    def _run_one(self, full):
        d = os.path.join(self.args.cache, self.key(full))
        meta_path = os.path.join(d, "run.json")
        cached = os.path.exists(meta_path) and not self.args.rerun
        label = " ".join("%s=%s" % (k, _fmt(full[k])) for k in sorted(full)
                         if full[k] != JET_DEFAULTS.get(k) or k in ("rule", "mu", "chi"))
        n = len(self.used) + 1
        if not cached:
            print("[run %d] %s ..." % (n, label), end=" ", flush=True)
            shutil.rmtree(d, ignore_errors=True)
            tmp = tempfile.mkdtemp(prefix="run-", dir=self.args.cache)
            t0 = time.monotonic()
            u0 = _self_cpu()
            meta = {"params": full, "binaries": self.binaries}
            try:
                with self.g.Impact(**full) as imp:
                    imp.run()
                    imp.write_results(tmp)
            except self.g.Error as e:
                if e.code != self.g.ERR_NUMERIC:   # a bad parameter, an I/O error: not the seed's
                    shutil.rmtree(tmp, ignore_errors=True)
                    raise
                meta["failed"] = str(e)   # cached too: the same seed fails again
            meta.update({"wall_s": time.monotonic() - t0, "cpu_s": _self_cpu() - u0,
                         "load_average": list(os.getloadavg()),
                         "created_utc": datetime.datetime.now(datetime.timezone.utc)
                         .strftime("%Y-%m-%d %H:%M:%S")})
            with open(os.path.join(tmp, "run.json"), "w") as f:
                json.dump(meta, f, indent=1)
            os.replace(tmp, d)
        with open(meta_path) as f:
            meta = json.load(f)
        if meta.get("failed"):
            if all(f["params"] != full for f in self.failed):
                self.failed.append({"params": full, "wall_s": meta["wall_s"],
                                    "cpu_s": meta.get("cpu_s"), "error": meta["failed"]})
            print("%sFAILED (%s)" % ("[run %d] %s (cached): " % (n, label)
                                      if cached else "", meta["failed"][-160:]))
            return None
        with open(os.path.join(d, "results.json")) as f:
            res = json.load(f)
        steady = bool(res["steady_state"]["reached"])
        r = {"params": full, "dir": d, "wall_s": meta["wall_s"], "cpu_s": meta.get("cpu_s"),
             "cached": cached, "steady": steady, "results": res}
        c = res["cone"]
        txt = ("Psi0 = %.2f +- %.2f deg, A - B = %.4f +- %.4f"
               % (c["psi0_deg_mean"], c["psi0_deg_std"], c["a_minus_b_mean"],
                  c["a_minus_b_std"])) if steady else "NOT STEADY"
        if cached:
            print("[run %d] %s (cached, %.1f s when run): %s" % (n, label, meta["wall_s"], txt))
        else:
            print("%.1f s (cpu %.1f s): %s" % (meta["wall_s"], meta["cpu_s"], txt), flush=True)
        return r

    def summary(self):
        """Per-run records for the figure's JSON (no big arrays)."""
        out = []
        for r in self.used:
            res = r["results"]
            out.append({"params": r["params"], "key": os.path.basename(r["dir"]),
                        "failed_seeds": r.get("failed_seeds", []),
                        "wall_s": r["wall_s"], "cpu_s": r["cpu_s"], "cached": r["cached"],
                        "steady": r["steady"],
                        "steady_time": res["steady_state"]["time"],
                        "run_time": res["run"]["time"], "steps": res["run"]["steps"],
                        "grains_in_domain": res["grains"]["in_domain"],
                        "max_overlap_end": res["run"]["max_overlap_end"],
                        "cone": res["cone"]})
        return out

    def simulation_seconds(self):
        """Total wall time of the runs this figure used (failed attempts
        included), as measured when each was run."""
        return sum(r["wall_s"] for r in self.used + self.failed)

    def simulation_cpu_seconds(self):
        """Total CPU time (user + system) of those runs; None if one is unknown."""
        c = [r["cpu_s"] for r in self.used + self.failed]
        return None if any(v is None for v in c) else sum(c)


def _self_cpu():
    ru = resource.getrusage(resource.RUSAGE_SELF)
    return ru.ru_utime + ru.ru_stime


RETRIES = 3     # seeds tried after the requested one if a run fails


def cone(r):
    """(psi0_deg, psi0_std, ab, ab_std) of a run, or Nones if not steady."""
    if not r["steady"]:
        return None, None, None, None
    c = r["results"]["cone"]
    return c["psi0_deg_mean"], c["psi0_deg_std"], c["a_minus_b_mean"], c["a_minus_b_std"]


def finite(v):
    """A number that is neither None (JSON's NaN) nor NaN nor inf."""
    return v is not None and math.isfinite(v)


def read_csv(path):
    """A CSV of numbers as a dict of column lists (nan for empty/nan)."""
    import csv
    with open(path) as f:
        rows = list(csv.DictReader(f))
    cols = {k: [] for k in (rows[0].keys() if rows else [])}
    for row in rows:
        for k, v in row.items():
            cols[k].append(float(v))
    return cols


def jet_data(runner, args, dj, dt=0.04, note=""):
    """The parts of a jet figure's JSON every script has."""
    return {"scale_info": {"dj": dj, "dt": dt, "runs": len(runner.used), "note": note},
            "runs": runner.summary(),
            "failed_attempts": runner.failed,
            "simulation_time_s": runner.simulation_seconds(),
            "simulation_cpu_s": runner.simulation_cpu_seconds(),
            "runs_made_now": sum(1 for r in runner.used if not r["cached"])}
