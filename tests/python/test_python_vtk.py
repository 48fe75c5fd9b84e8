#!/usr/bin/env python3
"""The VTK output (granjet.Vtk, granjet.Pvd) read back by VTK's own readers.

usage: test_python_vtk.py GROUP
The library comes from GRANJET_LIBRARY, the module from PYTHONPATH (meson
sets both); VTK from Debian's python3-vtk9 (or python3-paraview), visible to
/usr/bin/python3. Groups:
  vtp  snapshots of grains (frozen, removed and reordered ones among them), in
       the three encodings, read by vtkXMLPolyDataReader: counts, one vertex
       cell per grain, every array bit for bit against the Grains handle; a
       copy with one value changed is caught (raw and base64); the base64
       blocks (inline, format="binary") are those of VTK's own writer
       (vtkXMLPolyDataWriter in binary mode, UInt64 headers, no compressor),
       character for character
  vti  a Field's averages read by vtkXMLImageDataReader: extent, origin,
       spacing, every cell array bit for bit (NaN in empty cells), frames, in
       the three encodings
  pvd  a time series written with Pvd: after every add, VTK's XML parser reads
       a complete collection whose entries open with the PolyData reader; a
       writer killed at a random moment leaves a collection that still opens,
       every listed snapshot complete; errors raise granjet.Error (ERR_IO)
Exit status: 0 pass, 1 fail, 77 skipped (meson's SKIP: no VTK or no numpy)."""
import atexit
import os
import shutil
import signal
import struct
import subprocess
import sys
import tempfile
import time
import xml.etree.ElementTree as ET

from gj_pycheck import SKIP, check, done, failures  # noqa: F401  (shared glue)


if len(sys.argv) < 2:
    sys.exit(__doc__)
GROUP = sys.argv[1]
if not os.environ.get("GRANJET_LIBRARY"):
    sys.exit("GRANJET_LIBRARY is not set (the path of the built libgranjet.so)")
try:
    import numpy as np
except ImportError:
    print("SKIP: numpy is not installed (Debian: python3-numpy); VTK's arrays are read through it")
    sys.exit(SKIP)
try:
    from vtkmodules.vtkIOXML import (vtkXMLImageDataReader, vtkXMLImageDataWriter,
                                     vtkXMLPolyDataReader, vtkXMLPolyDataWriter)
    from vtkmodules.vtkIOXMLParser import vtkXMLUtilities
    from vtkmodules.util.numpy_support import vtk_to_numpy
except ImportError as e:
    print("SKIP: VTK's Python modules are not installed (Debian: python3-vtk9 or "
          "python3-paraview, for /usr/bin/python3): %s" % e)
    sys.exit(SKIP)

import granjet  # noqa: E402  (after the checks: the import loads the library)

TMP = tempfile.mkdtemp(prefix="gj-python-vtk-")
atexit.register(shutil.rmtree, TMP, True)


def same_bits(a, b):
    """Equal bit for bit (NaN equals NaN, 0 differs from -0), same shape."""
    a, b = np.ascontiguousarray(a), np.ascontiguousarray(b)
    if a.shape != b.shape or a.dtype.itemsize != b.dtype.itemsize:
        return False
    return a.tobytes() == b.tobytes()


def read_polydata(path):
    r = vtkXMLPolyDataReader()
    r.SetFileName(path)
    r.Update()
    return r.GetErrorCode(), r.GetOutput()


def scene(n=3000, seed=5):
    """Grains with spins, frozen ones, removals and a spatial sort (so that
    neither indices nor ids are 0..n-1 in order)."""
    rng = np.random.default_rng(seed)
    g = granjet.Grains()
    g.add(rng.uniform(-80, 80, n), rng.uniform(-20, 140, n), rng.uniform(0.8, 1.2, n),
          vx=rng.normal(size=n), vy=rng.normal(size=n) - 1, w=rng.normal(size=n))
    for i in range(0, n, 37):
        g.freeze(i)
    g.remove_many(list(range(3, n, 101)))
    g.sort_spatial(2.4)
    return g


def check_polydata(path, g, what):
    """The snapshot at path holds g's grains, bit for bit."""
    err, p = read_polydata(path)
    n = len(g)
    check(err == 0, "%s: reader error code %d" % (what, err))
    check(p.GetNumberOfPoints() == n, "%s: %d points, %d grains" % (what, p.GetNumberOfPoints(), n))
    check(p.GetNumberOfVerts() == n and p.GetNumberOfCells() == n,
          "%s: %d vertex cells of %d" % (what, p.GetNumberOfVerts(), p.GetNumberOfCells()))
    if p.GetNumberOfPoints() != n:
        return False
    ok = True
    pts = vtk_to_numpy(p.GetPoints().GetData())
    ok &= same_bits(pts[:, 0], g.get_column("x")) and same_bits(pts[:, 1], g.get_column("y"))
    ok &= not np.any(pts[:, 2])
    pd = p.GetPointData()
    check(pd.GetScalars() is not None and pd.GetScalars().GetName() == "radius",
          "%s: radius is the active scalar" % what)
    check(pd.GetVectors() is not None and pd.GetVectors().GetName() == "velocity",
          "%s: velocity is the active vector" % what)
    vel = vtk_to_numpy(pd.GetArray("velocity"))
    ok &= vel.shape == (n, 3) and same_bits(vel[:, 0], g.get_column("vx")) and \
        same_bits(vel[:, 1], g.get_column("vy")) and not np.any(vel[:, 2])
    for name, field in (("radius", "r"), ("spin", "w"), ("mass", "m")):
        a = pd.GetArray(name)
        ok &= a is not None and a.GetDataType() == 11 and same_bits(vtk_to_numpy(a),
                                                                     g.get_column(field))
    ids = pd.GetArray("id")
    ok &= ids is not None and ids.GetDataTypeSize() == 8 and \
        same_bits(vtk_to_numpy(ids).astype(np.uint64), g.ids())
    flags = pd.GetArray("flags")
    ok &= flags is not None and same_bits(vtk_to_numpy(flags).astype(np.uint32), g.flags())
    conn = vtk_to_numpy(p.GetVerts().GetConnectivityArray())
    offs = vtk_to_numpy(p.GetVerts().GetOffsetsArray())
    ok &= np.array_equal(conn, np.arange(n)) and np.array_equal(offs, np.arange(n + 1))
    check(ok, "%s: every array equals the grains' bit for bit" % what)
    return bool(ok)


ENCODINGS = ("binary", "ascii", "base64")


def inline_blocks(path):
    """{array name: the text of its base64 block} of a file with inline
    base64 data (format="binary"): the first line of each element's text
    (VTK's writer adds InformationKey elements after it), the first array of
    each name (VTK's writer repeats connectivity and offsets for every cell
    kind). Checks that each decodes to its byte count and the values."""
    import base64
    import re
    with open(path, "rb") as f:
        data = f.read()
    blocks = {}
    for m in re.finditer(rb'<DataArray ([^>]*)format="binary"[^>]*>\s*([A-Za-z0-9+/=]*)', data):
        name = re.search(rb'Name="([^"]*)"', m.group(1)).group(1).decode()
        text = m.group(2)
        raw = base64.b64decode(text, validate=True)
        order = "<" if b'byte_order="LittleEndian"' in data[:300] else ">"
        check(len(raw) >= 8 and struct.unpack(order + "Q", raw[:8])[0] == len(raw) - 8,
              "%s: %s: one stream of the byte count and the values" % (path, name))
        blocks.setdefault(name, text)
    return blocks


def check_like_vtk_writer(path, reader, writer, what):
    """Our base64 blocks are VTK's own: the file read by VTK and written
    again by VTK's XML writer, inline binary (base64) with UInt64 headers
    and no compression, holds the same block for every array."""
    r = reader()
    r.SetFileName(path)
    r.Update()
    w = writer()
    w.SetInputData(r.GetOutput())
    again = path + ".vtk-own"
    w.SetFileName(again)
    w.SetDataModeToBinary()
    w.SetHeaderTypeToUInt64()
    w.SetCompressorTypeToNone()
    check(w.Write() == 1, "%s: VTK's writer wrote %s" % (what, again))
    ours, theirs = inline_blocks(path), inline_blocks(again)
    common = sorted(set(ours) & set(theirs))
    check(len(common) >= len(ours) - 2, "%s: arrays in both files: %r of %r" % (what, common, sorted(ours)))
    same = [k for k in common if ours[k] == theirs[k]]
    check(same == common, "%s: the same base64 block as VTK's writer for %r, not %r"
          % (what, same, sorted(set(common) - set(same))))
    os.remove(again)
    return len(common)


if GROUP == "vtp":
    g = scene()
    frozen = int(np.count_nonzero(g.flags() & granjet.GRAIN_FROZEN))
    check(frozen > 50, "the scene has frozen grains (%d)" % frozen)
    check(int(g.ids().max()) >= len(g), "ids are not 0..n-1")
    for enc in ENCODINGS:
        path = os.path.join(TMP, "g_%s.vtp" % enc)
        g.write_vtp(path, encoding=enc)
        check_polydata(path, g, enc)
    sizes = {enc: os.path.getsize(os.path.join(TMP, "g_%s.vtp" % enc)) for enc in ENCODINGS}
    check(1.3 < sizes["base64"] / sizes["binary"] < 1.34,
          "base64 is about 4/3 of binary: %r" % sizes)
    with open(os.path.join(TMP, "g_base64.vtp"), "rb") as f:
        raw = f.read()
    check(all(b in b"\n" or 32 <= b < 127 for b in raw), "the base64 file is plain text")
    root = ET.fromstring(raw)  # plain XML: xml.etree reads it whole
    check(root.find("AppendedData") is None and
          {d.get("format") for d in root.iter("DataArray")} == {"binary"},
          "the base64 file is well-formed XML, every array inline (format binary)")
    n = check_like_vtk_writer(os.path.join(TMP, "g_base64.vtp"), vtkXMLPolyDataReader,
                              vtkXMLPolyDataWriter, "vtp")
    print("base64 .vtp: %d arrays equal to VTK's writer's; sizes %r" % (n, sizes))
    # the writer handle, written twice (the second replaces the first)
    with granjet.Vtk() as w:
        check(w.get_text("encoding") == "base64", "base64 is the default")
        path = os.path.join(TMP, "again.vtp")
        w.write_grains(g, path)
        g.remove_many(g.ids()[:100])
        w.write_grains(g, path)
        check_polydata(path, g, "rewritten")
        empty = granjet.Grains()
        w.write_grains(empty, path)
        err, p = read_polydata(path)
        check(err == 0 and p.GetNumberOfPoints() == 0, "no grains: an empty, valid file")
    # extreme values survive: ids near 2^64 cannot be made, but subnormal,
    # huge and negative-zero doubles can be
    h = granjet.Grains()
    h.add([5e-324, -0.0, 1.7976931348623157e308], [-1e-310, 0.1 + 0.2, -1e300],
          [1.0, 1e-3, 1e3], vx=[-0.0, 1e-300, -5e-324])
    for enc in ENCODINGS:
        path = os.path.join(TMP, "extreme_%s.vtp" % enc)
        h.write_vtp(path, encoding=enc)
        check_polydata(path, h, "extreme values, " + enc)
    # the comparison can fail: one value changed in a copy is caught
    src = os.path.join(TMP, "g_binary.vtp")
    g2 = scene()
    g2.write_vtp(src, encoding="binary")
    with open(src, "rb") as f:
        data = bytearray(f.read())
    start = data.index(b"<AppendedData encoding=\"raw\">") + len(b"<AppendedData encoding=\"raw\">\n   _")
    data[start + 8 + 8 * 17 + 3] ^= 0x01  # radius of grain 17, one bit of its mantissa
    bad = os.path.join(TMP, "corrupt.vtp")
    with open(bad, "wb") as f:
        f.write(data)
    saved = failures[:]
    caught = not check_polydata(bad, g2, "corrupted copy")
    failures[:] = saved  # that failure was the point
    check(caught, "a copy with one bit of one radius flipped compares unequal")
    # the same in base64: one character of the last array's block (offsets,
    # the last in the file) changed in a copy is caught
    src = os.path.join(TMP, "g_b64.vtp")
    g2.write_vtp(src, encoding="base64")
    check_polydata(src, g2, "base64, rewritten")
    with open(src, "rb") as f:
        data = bytearray(f.read())
    end = data.rindex(b"\n        </DataArray>")
    check(data.rindex(b'Name="offsets"') > data.rindex(b'Name="connectivity"'), "offsets last")
    k = end - 20  # inside the last offsets value
    data[k] = ord("B") if data[k] != ord("B") else ord("C")
    with open(bad, "wb") as f:
        f.write(data)
    saved = failures[:]
    caught = not check_polydata(bad, g2, "corrupted base64 copy")
    failures[:] = saved
    check(caught, "a copy with one base64 character of the last array changed compares unequal")
    done()

elif GROUP == "vti":
    g = scene(4000, 9)
    f = granjet.Field(x_min=-100, x_max=120, y_min=-30.5, y_max=150, nx=23, ny=17)
    st = granjet.Stepper()
    for k in range(3):
        f.accumulate(g)
        st.advance(g, 1)
    check(f.frame_count() == 3, "3 frames")
    ny, nx = f.shape()
    for enc in ("binary", "ascii", "base64"):
        path = os.path.join(TMP, "f_%s.vti" % enc)
        f.write_vti(path, encoding=enc)
        r = vtkXMLImageDataReader()
        r.SetFileName(path)
        r.Update()
        im = r.GetOutput()
        check(r.GetErrorCode() == 0, "%s: reader error %d" % (enc, r.GetErrorCode()))
        check(im.GetDimensions() == (nx + 1, ny + 1, 1) and im.GetNumberOfCells() == nx * ny,
              "%s: dimensions %r, cells %d" % (enc, im.GetDimensions(), im.GetNumberOfCells()))
        check(im.GetOrigin() == (-100.0, -30.5, 0.0), "%s: origin %r" % (enc, im.GetOrigin()))
        check(im.GetSpacing() == (220.0 / 23, 180.5 / 17, 1.0), "%s: spacing %r"
              % (enc, im.GetSpacing()))
        # VTK's cell centres are the field's cell centres
        bounds = [0.0] * 6
        im.GetCellBounds(nx + 2, bounds)  # cell (2, 1)
        cx, cy = f.cell_x(), f.cell_y()
        check(abs((bounds[0] + bounds[1]) / 2 - cx[2]) < 1e-12 and
              abs((bounds[2] + bounds[3]) / 2 - cy[1]) < 1e-12,
              "%s: cell (2, 1) centred at the field's (%r, %r): %r" % (enc, cx[2], cy[1], bounds))
        cd = im.GetCellData()
        check(cd.GetScalars() is not None and cd.GetScalars().GetName() == "phi",
              "%s: phi is the active scalar" % enc)
        vel = vtk_to_numpy(cd.GetArray("velocity"))
        vx, vy = f.result("vx").ravel(), f.result("vy").ravel()
        check(np.isnan(vx).any() and not np.isnan(vx).all(), "some cells are empty (NaN)")
        check(vel.shape == (nx * ny, 3) and same_bits(vel[:, 0], vx) and
              same_bits(vel[:, 1], vy) and not np.any(vel[:, 2]),
              "%s: velocity bit for bit, NaN in empty cells" % enc)
        for name in ("speed_l1", "grain_speed_l1", "phi", "samples"):
            a = cd.GetArray(name)
            check(a is not None and same_bits(vtk_to_numpy(a), f.result(name).ravel()),
                  "%s: %s bit for bit" % (enc, name))
        fr = im.GetFieldData().GetArray("frames")
        check(fr is not None and int(fr.GetTuple1(0)) == 3, "%s: frames field data" % enc)
        if enc == "base64":
            n = check_like_vtk_writer(path, vtkXMLImageDataReader, vtkXMLImageDataWriter, "vti")
            print("base64 .vti: %d arrays equal to VTK's writer's" % n)
    try:
        granjet.Field().write_vti(os.path.join(TMP, "none.vti"))
        check(False, "a field without frames was written")
    except granjet.Error as e:
        check(e.code == granjet.ERR_STATE and "no frame" in e.message, "no frame: %s" % e)
    done()

elif GROUP == "pvd":
    g = scene(800, 2)
    st = granjet.Stepper(dt=0.02)
    pvd_path = os.path.join(TMP, "run.pvd")
    vtk = granjet.Vtk()
    times = []
    with granjet.Pvd(pvd_path) as pv:
        check(len(pv) == 0, "open: no entry")
        root = vtkXMLUtilities.ReadElementFromFile(pvd_path)
        check(root is not None and root.GetName() == "VTKFile" and
              root.GetAttribute("type") == "Collection", "an empty collection is valid at once")
        for k in range(6):
            st.advance(g, 5)
            t = st.diagnostic("time")
            name = "snap & <%d>.vtp" % k  # needs escaping, and ParaView reads such names
            vtk.write_grains(g, os.path.join(TMP, name))
            pv.add(t, name)
            times.append(t)
            # VTK's own XML parser reads a complete collection after every add
            root = vtkXMLUtilities.ReadElementFromFile(pvd_path)
            coll = root.GetNestedElement(0) if root is not None else None
            check(coll is not None and coll.GetName() == "Collection" and
                  coll.GetNumberOfNestedElements() == k + 1,
                  "after add %d: a collection of %d entries" % (k, k + 1))
            last = coll.GetNestedElement(k) if coll is not None else None
            check(last is not None and last.GetAttribute("file") == name and
                  float(last.GetAttribute("timestep")) == t,
                  "entry %d: file %r at time %r" % (k, name, t))
            err, p = read_polydata(os.path.join(TMP, last.GetAttribute("file")))
            check(err == 0 and p.GetNumberOfPoints() == len(g), "entry %d opens" % k)
        check(pv.count() == 6, "count")
    entries = ET.parse(pvd_path).getroot().find("Collection").findall("DataSet")
    check([float(e.get("timestep")) for e in entries] == times, "times exact (%r)" % times)
    check(len(set(times)) == 6 and times == sorted(times), "times increase")

    # a writer killed at a random moment: the collection still opens and every
    # snapshot it lists is complete
    run = os.path.join(TMP, "killed")
    os.mkdir(run)
    child = subprocess.Popen([sys.executable, "-c", """
import sys, numpy as np, granjet
d = sys.argv[1]
rng = np.random.default_rng(1)
g = granjet.Grains()
n = 20000
g.add(rng.uniform(0, 400, n), rng.uniform(0, 400, n), np.ones(n), vx=rng.normal(size=n))
w = granjet.Vtk()
pv = granjet.Pvd(d + "/series.pvd")
for k in range(100000):
    name = "snapshot_%06d.vtp" % k
    w.write_grains(g, d + "/" + name)
    pv.add(0.5 * k, name)
""", run], env=os.environ)
    deadline = time.time() + 60
    pvd_run = os.path.join(run, "series.pvd")
    while time.time() < deadline and child.poll() is None:
        if os.path.exists(pvd_run) and len(os.listdir(run)) >= 12:
            break
        time.sleep(0.02)
    time.sleep(0.137)  # somewhere in the middle of a write
    child.send_signal(signal.SIGKILL)
    child.wait()
    check(child.returncode == -signal.SIGKILL, "the writer was killed (rc %r)" % child.returncode)
    root = vtkXMLUtilities.ReadElementFromFile(pvd_run)
    coll = root.GetNestedElement(0) if root is not None else None
    n_listed = coll.GetNumberOfNestedElements() if coll is not None else 0
    print("killed after %d snapshots listed; files: %d" % (n_listed, len(os.listdir(run))))
    check(n_listed >= 5, "the killed run's collection opens with its entries (%d)" % n_listed)
    complete = 0
    for k in range(n_listed):
        e = coll.GetNestedElement(k)
        err, p = read_polydata(os.path.join(run, e.GetAttribute("file")))
        complete += err == 0 and p.GetNumberOfPoints() == 20000
    check(complete == n_listed, "%d of %d listed snapshots complete" % (complete, n_listed))
    stray = [f for f in os.listdir(run) if not f.endswith((".vtp", ".pvd"))]
    check(all(f.endswith(".tmp") for f in stray), "only *.tmp files besides: %r" % stray)
    check(len(stray) <= 1, "at most the one file being written: %r" % stray)

    # errors: granjet.Error with ERR_IO and the path
    missing = os.path.join(TMP, "no", "such", "x.vtp")
    for what, call in (("write_grains", lambda: vtk.write_grains(g, missing)),
                       ("Pvd.open", lambda: granjet.Pvd(missing)),
                       ("write_vti", lambda: granjet.Field().write_vti(missing))):
        try:
            call()
            check(False, "%s into a missing directory succeeded" % what)
        except granjet.Error as e:
            if what == "write_vti":
                check(e.code == granjet.ERR_STATE, "write_vti without frames: %s" % e)
            else:
                check(e.code == granjet.ERR_IO and e.name == "GJ_ERR_IO" and missing in e.message,
                      "%s: %s" % (what, e))
    try:
        granjet.Pvd().add(0.0, "x.vtp")
        check(False, "add before open")
    except granjet.Error as e:
        check(e.code == granjet.ERR_STATE, "add before open: %s" % e)
    vtk.close()
    done()

else:
    sys.exit("unknown group %r" % GROUP)
