"""granjet: Python bindings of libgranjet through ctypes (no compiled extension).

    import granjet
    with granjet.Dissipation(eps=0.9) as d:
        D, err, bstar = d.integral(0.5)

The experiment in a few lines (impact.h):

    imp = granjet.Impact(dj=20, chi=0.5, rule="stick", mu=0.5, seed=1)
    res = imp.run()                          # the content of results.json
    print(res["cone"]["psi0_deg_mean"])

Every handle type of the C API is a class (Impact, Grains, Target,
Boundary, Stepper, Jet, Cone, Field, Corr, Bhist, Pb, Dissipation, Euler,
Fit, Vtk, Pvd, Checkpoint, File) with
close(), `with` support and parameters by name (set(**kw), get(name),
params(), param_info(name)). A failed call raises granjet.Error with .code,
.name and the handle's .message; a call on a closed handle raises
granjet.ClosedHandleError. Arrays: numpy float64 C-contiguous arrays are
passed without copying, any other sequence is converted; outputs are numpy
arrays when numpy is importable, else lists.

The shared library is found through GRANJET_LIBRARY, then a build tree
above this package (build*/lib/libgranjet.so*), then the installed soname
(see _lib.py). `granjet.lib` is the raw ctypes library with every function
declared (argtypes and restype), for calls the classes do not wrap.
"""
from ._core import (Error, ClosedHandleError, Handle, HAVE_NUMPY, lib, library_path,
                    strerror, status_name, version, version_number,
                    OK, ERR_NULL, ERR_INVALID, ERR_NOMEM, ERR_SIZE, ERR_UNKNOWN_PARAM,
                    ERR_STATE, ERR_NUMERIC, ERR_RANGE, ERR_PARSE, ERR_IO)
from ._handles import (Grains, Target, Boundary, Stepper, Jet, Cone, Field, Corr, Bhist, Pb,
                       Dissipation, Euler, Fit, Vtk, Pvd, Checkpoint, File, Impact,
                       HANDLE_CLASSES, COLUMNS,
                       GRAIN_FROZEN,
                       UINT64_MAX)
from ._lib import LibraryNotFound, VersionMismatch, EXPECTED_MAJOR, SIGNATURES

#: Names of every C function this module declares.
DECLARED = frozenset(SIGNATURES)

__version__ = version()

__all__ = ["Error", "ClosedHandleError", "LibraryNotFound", "VersionMismatch", "Grains",
           "Target", "Boundary", "Stepper", "Jet", "Cone", "Field", "Corr", "Bhist", "Pb",
           "Dissipation", "Euler", "Fit", "Vtk", "Pvd", "Checkpoint", "File", "Impact", "strerror", "status_name", "version",
           "version_number", "lib", "library_path", "HAVE_NUMPY", "DECLARED", "Handle",
           "HANDLE_CLASSES", "COLUMNS", "GRAIN_FROZEN", "UINT64_MAX", "EXPECTED_MAJOR",
           "SIGNATURES", "OK", "ERR_NULL", "ERR_INVALID", "ERR_NOMEM", "ERR_SIZE",
           "ERR_UNKNOWN_PARAM", "ERR_STATE", "ERR_NUMERIC", "ERR_RANGE", "ERR_PARSE", "ERR_IO"]
