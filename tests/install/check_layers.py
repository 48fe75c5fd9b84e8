#!/usr/bin/env python3
"""The layers of lib/ (doc/method.md, "Source layout"): a file in lib/<layer>/
may include private headers of its own layer and of the layers before it, and
public headers of the modules of those layers, never anything of a later
layer. Also checks that every private include names its layer's folder
("engine/cells.h", not "cells.h"), so that the rule can be read off each line.
Given a build directory, it checks the calls too: every gj_ symbol an object
of lib/<layer> uses (nm) must be defined in its layer or an earlier one.

usage: check_layers.py SOURCE_ROOT [BUILD_DIR]
Exit 0 when the tree obeys, 1 with one line per violation."""
import pathlib
import re
import subprocess
import sys

LAYERS = ["base", "theory", "engine", "source", "analysis", "io", "experiment"]
# Public headers by the layer whose module implements them.
PUBLIC = {
    "common.h": "base", "version.h": "base",
    "pb.h": "theory", "dissipation.h": "theory", "euler.h": "theory", "fit.h": "theory",
    "grains.h": "engine", "target.h": "engine", "boundary.h": "engine", "stepper.h": "engine",
    "jet.h": "source",
    "cone.h": "analysis", "field.h": "analysis", "corr.h": "analysis", "bhist.h": "analysis",
    "checkpoint.h": "io", "vtk.h": "io", "file.h": "io",
    "impact.h": "experiment", "granjet.h": "experiment",
}
INCLUDE = re.compile(r'^\s*#\s*include\s*([<"])([^>"]+)[>"]')


def check_calls(build, bad):
    """Undefined gj_ symbols of each layer's objects (the shared library's, or
    the static one's in a static build) against their definers."""
    lib = pathlib.Path(build, "lib")
    objs = sorted(lib.glob("libgranjet.so*.p/*.c.o")) or sorted(lib.glob("libgranjet.a.p/*.c.o"))
    if not objs:
        bad.append(f"no objects of the library (shared or static) under {lib}")
        return 0
    defined, used = {}, []
    for o in objs:
        layer = o.name.split("_", 1)[0]
        if layer not in LAYERS:
            bad.append(f"{o.name}: an object outside the layer folders")
            continue
        out = subprocess.run(["nm", str(o)], capture_output=True, text=True, check=True).stdout
        for line in out.splitlines():
            parts = line.split()
            if len(parts) < 2 or not parts[-1].startswith("gj_"):
                continue
            kind, sym = parts[-2], parts[-1]
            if kind == "U":
                used.append((o.name, layer, sym))
            elif kind in "TDRBC":
                defined[sym] = layer
    for name, layer, sym in used:
        if sym in defined and LAYERS.index(defined[sym]) > LAYERS.index(layer):
            bad.append(f"{name}: {layer} calls {sym} of the later layer {defined[sym]}")
    return len(objs)


def main(root, build=None):
    lib = pathlib.Path(root) / "lib"
    bad = []
    files = sorted(p for p in lib.rglob("*") if p.suffix in (".c", ".h"))
    for path in files:
        rel = path.relative_to(lib)
        if len(rel.parts) != 2 or rel.parts[0] not in LAYERS:
            bad.append(f"{rel}: not in a layer folder ({', '.join(LAYERS)})")
            continue
        own = LAYERS.index(rel.parts[0])
        for no, line in enumerate(path.read_text().splitlines(), 1):
            m = INCLUDE.match(line)
            if not m:
                continue
            quoted, name = m.group(1) == '"', m.group(2)
            if name.startswith("granjet/"):
                layer = PUBLIC.get(name[len("granjet/"):])
                if layer is None:
                    bad.append(f"{rel}:{no}: unknown public header {name}")
                    continue
            elif not quoted:
                continue  # a system header
            elif "/" in name:
                layer = name.split("/")[0]
                if layer not in LAYERS or not (lib / name).is_file():
                    bad.append(f"{rel}:{no}: {name} is no private header of a layer")
                    continue
            else:
                bad.append(f"{rel}:{no}: \"{name}\" must name its layer folder")
                continue
            if LAYERS.index(layer) > own:
                bad.append(f"{rel}:{no}: {rel.parts[0]} includes {name} of the later layer {layer}")
    nobj = check_calls(build, bad) if build else 0
    for line in bad:
        print(line)
    print(f"{len(files)} files in {len(LAYERS)} layers"
          + (f", calls of {nobj} objects" if build else "") + f": {len(bad)} violations")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1] if len(sys.argv) > 1 else ".",
                  sys.argv[2] if len(sys.argv) > 2 else None))
