"""Reads libgranjet's VTK files with ParaView itself (pvpython) and compares
what ParaView gets with what the files hold.

usage: pvpython paraview_check.py DIR [--stock] [--render]
DIR as tools/paraview-check.sh makes it: jet/ (granjet-jet --vtk-every: jet.pvd,
snapshot_*.vtp, fields.vti, fields.csv, results.json), jet64/ (the same run
with --vtk-encoding base64) and twin/ (one set of grains and its field written
by the library in the three encodings).

The reference is this script's own reading of the files (xml.etree for the
header, numpy and Python's base64 for the blocks: nothing of VTK),
plus fields.csv, results.json and facts of the scene. Every array ParaView's
readers produce is compared bit for bit; jet64's files hold jet's numbers.

--stock: ParaView as installed. Debian 12's ParaView 5.11 with its current
  expat cannot parse any appended-raw file (tools/expat_nodefer.c says why),
  so raw (binary) files that come out empty are counted as "not opened", not
  as failures; every base64 and ascii file must pass. Without --stock (run
  under the expat_nodefer shim) every file must pass.
--render: also saves paraview_snapshot.png and paraview_fields.png in DIR
  (from jet/; with --stock from jet64/, as paraview_*_base64.png).
Exit status 0 when every check passed, 1 otherwise."""
import base64
import json
import os
import sys
import xml.etree.ElementTree as ET

import numpy as np
from paraview.simple import (ColorBy, Delete, Disconnect, GetActiveViewOrCreate,
                             GetAnimationScene, GetTimeKeeper, GetViews, OpenDataFile, Render,
                             ResetCamera, SaveScreenshot, Show)
from vtkmodules.util.numpy_support import vtk_to_numpy

DIR = sys.argv[1]
STOCK = "--stock" in sys.argv
failures = 0
unopened = []
opened = {"raw": 0, "base64": 0, "ascii": 0}  # files ParaView read (counts and all)


def check(ok, what):
    global failures
    print("%s: %s" % ("ok  " if ok else "FAIL", what))
    failures += not ok
    return ok


def same_bits(a, b):
    a, b = np.ascontiguousarray(a), np.ascontiguousarray(b)
    return a.shape == b.shape and a.dtype.itemsize == b.dtype.itemsize and \
        a.tobytes() == b.tobytes()


# ---- The reference: the file as written, parsed without VTK -----------------

TYPES = {"Float64": "f8", "Int64": "i8", "UInt64": "u8", "UInt32": "u4"}


def parse(path):
    """{(section, name): array (tuples, components)}, the root element, and
    the encoding: "raw" (binary: appended raw), "base64" (inline base64,
    format="binary") or "ascii"."""
    raw = open(path, "rb").read()
    cut = raw.find(b"<AppendedData")
    if cut < 0:  # ascii or base64: plain XML
        root, base = ET.fromstring(raw), None
        enc = "base64" if any(d.get("format") == "binary" for d in root.iter("DataArray")) \
            else "ascii"
    else:  # the header is XML up to <AppendedData>; the block follows its "_"
        root = ET.fromstring(raw[:cut] + b"</VTKFile>")
        base, enc = raw.index(b"_", cut) + 1, "raw"
    order = "<" if root.get("byte_order") == "LittleEndian" else ">"
    out = {}
    for parent in root.iter():
        for da in parent.findall("DataArray"):
            dt = np.dtype(order + TYPES[da.get("type")])
            if base is not None:
                at = base + int(da.get("offset"))
                nbytes = int(np.frombuffer(raw, order + "u8", 1, at)[0])
                v = np.frombuffer(raw, dt, nbytes // dt.itemsize, at + 8)
            elif da.get("format") == "binary":  # the count and the values, one base64 stream
                block = base64.b64decode("".join(da.text.split()), validate=True)
                nbytes = int(np.frombuffer(block, order + "u8", 1)[0])
                assert nbytes == len(block) - 8, path
                v = np.frombuffer(block, dt, nbytes // dt.itemsize, 8)
            else:
                words = da.text.split()
                v = np.array(words if dt.kind == "f" else [int(s) for s in words], dt)
            out[(parent.tag, da.get("Name"))] = v.reshape(-1, int(da.get("NumberOfComponents")))
    return out, root, enc


def vtk_array(arrays, name):
    a = arrays.GetAbstractArray(name)
    return None if a is None else vtk_to_numpy(a).reshape(a.GetNumberOfTuples(), -1)


# ---- Grains (.vtp), as ParaView's reader outputs them -----------------------

POINT_ARRAYS = {"radius": (1, "double"), "velocity": (3, "double"), "spin": (1, "double"),
                "mass": (1, "double"), "flags": (1, "unsigned int"),
                "id": (1, "unsigned long long")}


def check_grains(proxy, path, what, t=None):
    """ParaView's output of `proxy` (at time t) equals the file at path."""
    ref, _, enc = parse(path)
    n = len(ref[("PointData", "radius")])
    proxy.UpdatePipeline(t) if t is not None else proxy.UpdatePipeline()
    out = proxy.GetClientSideObject().GetOutputDataObject(0)
    if STOCK and enc == "raw" and n > 0 and out.GetNumberOfPoints() == 0:
        unopened.append(what)
        print("NOT OPENED: %s (%d grains in the file, ParaView read none)" % (what, n))
        return None
    ok = check(out.GetClassName() == "vtkPolyData" and out.GetNumberOfPoints() == n and
               out.GetNumberOfVerts() == n and out.GetNumberOfCells() == n,
               "%s: %s with %d points and %d vertex cells (file: %d grains)"
               % (what, out.GetClassName(), out.GetNumberOfPoints(), out.GetNumberOfVerts(), n))
    if not ok:
        return out
    opened[enc] += 1
    # what the GUI's Information panel shows: counts, arrays, components, types
    info = proxy.GetDataInformation()
    names = sorted(a.GetName() for a in proxy.PointData)
    check(info.GetNumberOfPoints() == n and info.GetNumberOfCells() == n and
          names == sorted(POINT_ARRAYS),
          "%s: Information panel: %d points, %d cells, point arrays %s"
          % (what, info.GetNumberOfPoints(), info.GetNumberOfCells(), names))
    for name, (ncomp, tname) in POINT_ARRAYS.items():
        a = proxy.PointData[name]
        got = (a.GetNumberOfComponents(), a.GetDataTypeAsString())
        check(got == (ncomp, tname), "%s: %s is %d x %s" % ((what, name) + got))
    pd = out.GetPointData()
    check(pd.GetScalars().GetName() == "radius" and pd.GetVectors().GetName() == "velocity",
          "%s: active scalars radius, active vectors velocity" % what)
    same = [same_bits(vtk_array(pd, k), ref[("PointData", k)]) for k in POINT_ARRAYS]
    same.append(same_bits(vtk_to_numpy(out.GetPoints().GetData()), ref[("Points", "Points")]))
    verts = out.GetVerts()
    same.append(same_bits(vtk_to_numpy(verts.GetConnectivityArray()), np.arange(n, dtype="i8")))
    same.append(same_bits(vtk_to_numpy(verts.GetOffsetsArray()), np.arange(n + 1, dtype="i8")))
    check(all(same), "%s: points, 6 point arrays, connectivity, offsets bit for bit "
          "(per item: %s)" % (what, "".join("=" if s else "X" for s in same)))
    return out


def check_grain_facts(out, what, first):
    """Facts of the scene, independent of the file format."""
    pd = out.GetPointData()
    pts = vtk_to_numpy(out.GetPoints().GetData())
    r, m, w = (vtk_array(pd, k)[:, 0] for k in ("radius", "mass", "spin"))
    v, flags, ids = (vtk_array(pd, "velocity"), vtk_array(pd, "flags")[:, 0],
                     vtk_array(pd, "id")[:, 0])
    frozen = (flags & 1) == 1
    check(not pts[:, 2].any() and not v[:, 2].any(), "%s: z = 0, vz = 0" % what)
    check(r.min() >= 0.8 and r.max() <= 1.2 and same_bits(m, r * r),
          "%s: radius in [0.8, 1.2] (p = 0.4: %.4f .. %.4f), mass = r^2 exactly"
          % (what, r.min(), r.max()))
    check(not v[frozen].any() and not w[frozen].any() and set(np.unique(flags)) <= {0, 1},
          "%s: %d frozen grains (flags 1) with velocity and spin 0" % (what, frozen.sum()))
    check(len(np.unique(ids)) == len(ids), "%s: %d distinct ids" % (what, len(ids)))
    if first:  # step 0: the column just made, flying at (0, -U0)
        check(not frozen.any() and not v[:, 0].any() and (v[:, 1] == -1).all() and not w.any() and
              same_bits(np.sort(ids), np.arange(len(ids), dtype="u8")),
              "%s: step 0: every grain at (0, -1), spin 0, ids 0..%d" % (what, len(ids) - 1))


# ---- Fields (.vti) -------------------------------------------------------------------

CELL_ARRAYS = {"velocity": 3, "speed_l1": 1, "grain_speed_l1": 1, "phi": 1, "samples": 1}


def check_field(path, what, csv=None, scene=None):
    ref, root, enc = parse(path)
    img = root.find("ImageData")
    ext = [int(s) for s in img.get("WholeExtent").split()]
    nx, ny = ext[1], ext[3]
    proxy = OpenDataFile(path)
    check(proxy.GetXMLName() == "XMLImageDataReader",
          "%s: opened by %s" % (what, proxy.GetXMLName()))
    proxy.UpdatePipeline()
    out = proxy.GetClientSideObject().GetOutputDataObject(0)
    if STOCK and enc == "raw" and out.GetNumberOfCells() == 0:
        unopened.append(what)
        print("NOT OPENED: %s (%d x %d cells in the file, ParaView read none)" % (what, nx, ny))
        return
    ok = check(out.GetClassName() == "vtkImageData" and tuple(out.GetExtent()) == tuple(ext) and
               out.GetNumberOfCells() == nx * ny and out.GetNumberOfPoints() == (nx + 1) * (ny + 1),
               "%s: %s, extent %s, %d cells, %d points" % (what, out.GetClassName(),
                                                          out.GetExtent(), out.GetNumberOfCells(),
                                                          out.GetNumberOfPoints()))
    if not ok:
        return
    opened[enc] += 1
    origin = [float(s) for s in img.get("Origin").split()]
    spacing = [float(s) for s in img.get("Spacing").split()]
    check(list(out.GetOrigin()) == origin and list(out.GetSpacing()) == spacing,
          "%s: origin %s, spacing %s as written" % (what, out.GetOrigin(), out.GetSpacing()))
    if scene:  # the grid of results.json
        check(origin[:2] == [scene["field_x_min"], scene["field_y_min"]] and
              spacing[:2] == [(scene["field_x_max"] - scene["field_x_min"]) / scene["field_nx"],
                              (scene["field_y_max"] - scene["field_y_min"]) / scene["field_ny"]]
              and (nx, ny) == (scene["field_nx"], scene["field_ny"]),
              "%s: grid as results.json gives it (%d x %d cells)" % (what, nx, ny))
    names = sorted(a.GetName() for a in proxy.CellData)
    check(names == sorted(CELL_ARRAYS) and
          all(proxy.CellData[k].GetNumberOfComponents() == c for k, c in CELL_ARRAYS.items()) and
          not list(proxy.PointData),
          "%s: cell arrays %s with 3/1 components, no point arrays" % (what, names))
    cd = out.GetCellData()
    check(cd.GetScalars().GetName() == "phi" and cd.GetVectors().GetName() == "velocity",
          "%s: active scalars phi, active vectors velocity" % what)
    same = [same_bits(vtk_array(cd, k), ref[("CellData", k)]) for k in CELL_ARRAYS]
    frames = vtk_array(out.GetFieldData(), "frames")
    same.append(frames is not None and same_bits(frames, ref[("FieldData", "frames")]))
    check(all(same), "%s: 5 cell arrays and field data frames (%s) bit for bit (%s)"
          % (what, None if frames is None else int(frames[0, 0]),
             "".join("=" if s else "X" for s in same)))
    if csv is None:
        return out
    # fields.csv (%.17g, the same cells in the same order: x fastest, y from the bottom)
    rows = np.genfromtxt(csv, delimiter=",", names=True)
    v = vtk_array(cd, "velocity")
    cols = [v[:, 0], v[:, 1]] + [vtk_array(cd, k)[:, 0] for k in
                                 ("speed_l1", "grain_speed_l1", "phi", "samples")]
    same = [same_bits(c, rows[k]) for c, k in
            zip(cols, ("vx", "vy", "speed_l1", "grain_speed_l1", "phi", "samples"))]
    i, j = np.meshgrid(np.arange(nx), np.arange(ny))
    cx = origin[0] + (i.ravel() + 0.5) * spacing[0]
    cy = origin[1] + (j.ravel() + 0.5) * spacing[1]
    same.append(np.allclose(cx, rows["x"], rtol=0, atol=1e-12) and
                np.allclose(cy, rows["y"], rtol=0, atol=1e-12) and not v[:, 2].any())
    empty = int(np.isnan(cols[0]).sum())
    check(len(rows) == nx * ny and all(same),
          "%s = fields.csv: vx, vy, speed_l1, grain_speed_l1, phi, samples bit for bit "
          "(%d empty cells NaN in both), cell centres (%s)"
          % (what, empty, "".join("=" if s else "X" for s in same)))
    return out


# ---- The runs -----------------------------------------------------------------------

def check_run(jet, label):
    """The run in `jet`: jet.pvd at every time, one snapshot opened directly,
    fields.vti against fields.csv; returns the reader and the last output."""
    results = json.load(open(os.path.join(jet, "results.json")))
    pvd = os.path.join(jet, "jet.pvd")
    entries = [(float(d.get("timestep")), d.get("file"))
               for d in ET.parse(pvd).getroot().iter("DataSet")]
    times = [t for t, _ in entries]
    reader = OpenDataFile(pvd)
    check(reader.GetXMLName() == "PVDReader", "%s/jet.pvd: opened by %s"
          % (label, reader.GetXMLName()))
    check(list(reader.TimestepValues) == times and len(times) > 2,
          "%s/jet.pvd: %d TimestepValues, equal to the timestep attributes (%r .. %r)"
          % (label, len(reader.TimestepValues), reader.TimestepValues[0], reader.TimestepValues[-1]))
    scene = GetAnimationScene()
    scene.UpdateAnimationUsingDataTimeSteps()
    check(list(GetTimeKeeper().TimestepValues) == times,
          "%s: time toolbar (TimeKeeper) has the same %d times" % (label, len(times)))
    dt, every = results["parameters"]["dt"], results["parameters"]["vtk_every"]
    steps = [int(f[len("snapshot_"):-len(".vtp")]) for _, f in entries]
    check(steps == list(range(0, every * len(steps), every)) and
          all(abs(t - s * dt) <= 1e-9 * max(1.0, t) for t, s in zip(times, steps)),
          "%s: snapshot k at step %d k, time = step dt to 1e-9 (times accumulate dt)"
          % (label, every))
    # every time step of the collection: ParaView's output is the file listed for it
    last = None
    for k, (t, f) in enumerate(entries):
        out = check_grains(reader, os.path.join(jet, f), "%s/jet.pvd at t = %r (%s)"
                           % (label, t, f), t)
        if out is not None and out.GetNumberOfPoints():
            check_grain_facts(out, "%s/jet.pvd at t = %r" % (label, t), k == 0)
            last = out
    # one snapshot opened directly
    f = entries[-1][1]
    snap = OpenDataFile(os.path.join(jet, f))
    check(snap.GetXMLName() == "XMLPolyDataReader", "%s/%s: opened by %s"
          % (label, f, snap.GetXMLName()))
    check_grains(snap, os.path.join(jet, f), "%s/%s" % (label, f))
    check_field(os.path.join(jet, "fields.vti"), "%s/fields.vti" % label,
                os.path.join(jet, "fields.csv"), results["scene"])
    return reader, times, last, entries


jet, jet64 = os.path.join(DIR, "jet"), os.path.join(DIR, "jet64")
reader, times, last, entries = check_run(jet, "jet")
reader64, times64, last64, entries64 = check_run(jet64, "jet64")
# the same run in base64: the same times, files and numbers (our reading of
# both, so that this holds whatever ParaView opened)
same = entries64 == entries
for name in [f for _, f in entries] + ["fields.vti"]:
    a, b = parse(os.path.join(jet, name))[0], parse(os.path.join(jet64, name))[0]
    same = same and a.keys() == b.keys() and all(same_bits(a[k], b[k]) for k in a)
check(same, "jet64 (--vtk-encoding base64): the same %d snapshots and fields.vti as jet, "
      "every number bit for bit" % len(entries))
# the twin: the same grains and field in the three encodings, and the library's own values
twin = os.path.join(DIR, "twin")
lib = json.load(open(os.path.join(twin, "reference.json")))
ENCODINGS = ("binary", "ascii", "base64")
for enc in ENCODINGS:
    p = os.path.join(twin, "grains_%s.vtp" % enc)
    out = check_grains(OpenDataFile(p), p, "twin grains_%s.vtp" % enc)
    if out is not None and out.GetNumberOfPoints():
        pd, pts = out.GetPointData(), vtk_to_numpy(out.GetPoints().GetData())
        v = vtk_array(pd, "velocity")
        got = {"x": pts[:, 0], "y": pts[:, 1], "vx": v[:, 0], "vy": v[:, 1],
               "r": vtk_array(pd, "radius")[:, 0], "w": vtk_array(pd, "spin")[:, 0],
               "m": vtk_array(pd, "mass")[:, 0], "id": vtk_array(pd, "id")[:, 0],
               "flags": vtk_array(pd, "flags")[:, 0]}
        same = [same_bits(got[k], np.array(lib[k], got[k].dtype)) for k in got]
        check(all(same), "twin grains_%s.vtp: x, y, vx, vy, r, w, m, id, flags equal the "
              "library's values bit for bit (%s)" % (enc, "".join("=" if s else "X" for s in same)))
    p = os.path.join(twin, "field_%s.vti" % enc)
    out = check_field(p, "twin field_%s.vti" % enc)
    if out is not None:
        cd = out.GetCellData()
        v = vtk_array(cd, "velocity")
        got = [v[:, 0], v[:, 1]] + [vtk_array(cd, k)[:, 0] for k in
                                    ("speed_l1", "grain_speed_l1", "phi", "samples")]
        same = [same_bits(a, np.array(lib["field"][k])) for a, k in
                zip(got, ("vx", "vy", "speed_l1", "grain_speed_l1", "phi", "samples"))]
        check(all(same), "twin field_%s.vti: 6 fields equal the library's gj_field_result() "
              "bit for bit (%s)" % (enc, "".join("=" if s else "X" for s in same)))
for kind in ("grains_%s.vtp", "field_%s.vti"):
    a, b, c = (parse(os.path.join(twin, kind % e))[0] for e in ENCODINGS)
    check(a.keys() == b.keys() == c.keys() and
          all(same_bits(a[k], b[k]) and same_bits(a[k], c[k]) for k in a),
          "twin %s: binary, ascii and base64 files hold the same numbers bit for bit"
          % (kind % "*"))


# ---- Pictures -----------------------------------------------------------------------

def png_ok(path):
    """A real picture: many distinct colours, not a blank or uniform image."""
    from vtkmodules.vtkIOImage import vtkPNGReader
    r = vtkPNGReader()
    r.SetFileName(path)
    r.Update()
    px = vtk_to_numpy(r.GetOutput().GetPointData().GetScalars())
    colours = len(np.unique(px[:, :3].astype(np.uint32) @ [65536, 256, 1]))
    return check(colours > 50, "%s: %d x %d, %d colours, %d bytes" % (
        os.path.basename(path), *r.GetOutput().GetDimensions()[:2], colours, os.path.getsize(path)))


if STOCK:  # as installed, the pictures come from the base64 run
    reader, times, last, jet, suffix = reader64, times64, last64, jet64, "_base64"
else:
    suffix = ""
if "--render" in sys.argv and last is not None:
    scene = GetAnimationScene()
    view = GetActiveViewOrCreate("RenderView")
    view.ViewSize = [1200, 700]
    view.OrientationAxesVisibility = 0
    view.InteractionMode = "2D"
    scene.AnimationTime = times[-1]
    # doc/output.md's recipe: the grains as discs of their own radius
    d = Show(reader, view)
    d.SetRepresentationType("Point Gaussian")
    d.ShaderPreset = "Plain circle"
    d.ScaleByArray = 1
    d.SetScaleArray = ["POINTS", "radius"]
    d.UseScaleFunction = 0
    d.GaussianRadius = 1.0
    ColorBy(d, ("POINTS", "velocity", "Magnitude"))
    d.RescaleTransferFunctionToDataRange(False, True)
    d.SetScalarBarVisibility(view, True)
    ResetCamera(view)
    view.CameraParallelScale *= 0.7  # the jet and the cone, less of the empty domain
    Render(view)
    png = os.path.join(DIR, "paraview_snapshot%s.png" % suffix)
    SaveScreenshot(png, view, ImageResolution=[1200, 700])
    png_ok(png)
    # the time-averaged fields, cells flat, empty (NaN) cells in the NaN colour
    d.SetScalarBarVisibility(view, False)
    d.Visibility = 0
    field = OpenDataFile(os.path.join(jet, "fields.vti"))
    e = Show(field, view)
    e.SetRepresentationType("Surface")
    ColorBy(e, ("CELLS", "speed_l1"))
    e.RescaleTransferFunctionToDataRange(False, True)
    e.SetScalarBarVisibility(view, True)
    ResetCamera(view)
    Render(view)
    png = os.path.join(DIR, "paraview_fields%s.png" % suffix)
    SaveScreenshot(png, view, ImageResolution=[1000, 800])
    png_ok(png)

print("OPENED and checked: %d raw (binary), %d base64, %d ascii files"
      % (opened["raw"], opened["base64"], opened["ascii"]))
if unopened:
    print("NOT OPENED by this ParaView (expat reparse deferral, tools/expat_nodefer.c): "
          "%d binary files" % len(unopened))
print("%s: %d failed checks, %d binary files not opened" % (
    "PASS" if failures == 0 else "FAIL", failures, len(unopened)))
# Views closed before exit: left to the interpreter's teardown, their GL context
# goes after the window and Xlib exits with GLXBadContext (status 1) under Xvfb.
for v in GetViews():
    Delete(v)
Disconnect()
sys.exit(1 if failures else 0)
