"""Loading libgranjet and declaring every exported function for ctypes.

The table below is written by hand from include/granjet/*.h (every GJ_API
function, argtypes and restype); tests/python/test_python_bindings.py compares it
with the symbols the built library exports, so a function added to or
removed from the C API without a change here fails the test.

Lookup order of the shared library:
  1. the environment variable GRANJET_LIBRARY (a path to the .so);
  2. a build tree: build*/lib/libgranjet.so* in the package's directory or
     any directory above it (the newest file wins);
  3. the installed library: ctypes.util.find_library("granjet"), then the
     soname "libgranjet.so.1".
"""
import ctypes
import ctypes.util
import glob
import os

from ctypes import (POINTER, c_char, c_char_p, c_double, c_int, c_size_t, c_uint32,
                    c_uint64)

#: The ABI major version this module was written against (the soname's).
EXPECTED_MAJOR = 1
SONAME = "libgranjet.so.%d" % EXPECTED_MAJOR


class LibraryNotFound(OSError):
    """No libgranjet shared library could be loaded."""


class VersionMismatch(ImportError):
    """The loaded library's major version is not the one this module expects."""


# ---- opaque handle types -------------------------------------------------
# One ctypes structure per C handle type, never given fields: a POINTER to it
# is the handle, and ctypes refuses a handle of the wrong kind (a gj_pb* where
# a gj_grains* is expected) with an ArgumentError instead of a crash.
MODULES = ("grains", "target", "boundary", "stepper", "jet", "cone", "field", "corr",
           "bhist", "pb", "dissipation", "euler", "fit", "vtk", "pvd", "checkpoint", "file",
           "impact")
HANDLE_TYPES = {}
for _m in MODULES:
    HANDLE_TYPES[_m] = type("gj_" + _m, (ctypes.Structure,), {"__doc__": "opaque gj_%s" % _m})
HANDLE = {m: POINTER(t) for m, t in HANDLE_TYPES.items()}

gj_status = c_int
_d = POINTER(c_double)
_sz = POINTER(c_size_t)
_u64 = POINTER(c_uint64)
_u32 = POINTER(c_uint32)
_i = POINTER(c_int)
_str_out = POINTER(c_char_p)

#: gj_progress_fn of stepper.h: int (*)(void *user, uint64_t done, uint64_t total).
PROGRESS_FN = ctypes.CFUNCTYPE(c_int, ctypes.c_void_p, c_uint64, c_uint64)


def _common(m):
    """The 13 functions every handle type has (common.h conventions)."""
    h = HANDLE[m]
    p = "gj_" + m + "_"
    return {
        p + "create": (gj_status, [POINTER(h)]),
        p + "destroy": (None, [h]),
        p + "errmsg": (c_char_p, [h]),
        p + "set": (gj_status, [h, c_char_p, c_double]),
        p + "get": (gj_status, [h, c_char_p, _d]),
        p + "set_text": (gj_status, [h, c_char_p, c_char_p]),
        p + "get_text": (gj_status, [h, c_char_p, POINTER(c_char), c_size_t]),
        p + "param_count": (gj_status, [h, _sz]),
        p + "param_name": (gj_status, [h, c_size_t, _str_out]),
        p + "param_bounds": (gj_status, [h, c_char_p, _d, _d]),
        p + "param_doc": (gj_status, [h, c_char_p, _str_out]),
        p + "param_info": (gj_status, [h, c_char_p, _i, _i, _i]),
        p + "param_choice": (gj_status, [h, c_char_p, c_size_t, _str_out]),
    }


_G, _T, _B, _S, _J = (HANDLE[m] for m in ("grains", "target", "boundary", "stepper", "jet"))
_CO, _FI, _CR, _BH = (HANDLE[m] for m in ("cone", "field", "corr", "bhist"))
_PB, _DI, _EU, _FT = (HANDLE[m] for m in ("pb", "dissipation", "euler", "fit"))
_VT, _PV = HANDLE["vtk"], HANDLE["pvd"]
_CK = HANDLE["checkpoint"]
_FL, _IM = HANDLE["file"], HANDLE["impact"]

#: name -> (restype, argtypes) for every GJ_API function of the public headers.
SIGNATURES = {
    # common.h
    "gj_strerror": (c_char_p, [gj_status]),
    "gj_status_name": (c_char_p, [gj_status]),
    "gj_version_number": (c_int, []),
    "gj_version_string": (c_char_p, []),
    # grains.h
    "gj_grains_count": (gj_status, [_G, _sz]),
    "gj_grains_capacity": (gj_status, [_G, _sz]),
    "gj_grains_reserve": (gj_status, [_G, c_size_t]),
    "gj_grains_add": (gj_status, [_G, c_size_t, _d, _d, _d, _d, _d, _d, _u64]),
    "gj_grains_remove": (gj_status, [_G, c_uint64]),
    "gj_grains_remove_many": (gj_status, [_G, c_size_t, _u64]),
    "gj_grains_clear": (gj_status, [_G]),
    "gj_grains_index_of": (gj_status, [_G, c_uint64, _sz]),
    "gj_grains_id_at": (gj_status, [_G, c_size_t, _u64]),
    "gj_grains_get_ids": (gj_status, [_G, c_size_t, _u64]),
    "gj_grains_get_column": (gj_status, [_G, c_int, c_size_t, _d]),
    "gj_grains_set_column": (gj_status, [_G, c_int, c_size_t, _d]),
    "gj_grains_get_flags": (gj_status, [_G, c_size_t, _u32]),
    "gj_grains_set_flags": (gj_status, [_G, c_size_t, _u32]),
    "gj_grains_freeze": (gj_status, [_G, c_uint64]),
    "gj_grains_unfreeze": (gj_status, [_G, c_uint64]),
    "gj_grains_sort_spatial": (gj_status, [_G, c_double]),
    "gj_grains_kinetic_energy": (gj_status, [_G, _d, _d]),
    "gj_grains_momentum": (gj_status, [_G, _d, _d, _d]),
    # target.h
    "gj_target_distance": (gj_status, [_T, c_double, c_double, _d, _d, _d]),
    "gj_target_distance_array": (gj_status, [_T, c_size_t, _d, _d, _d, _d, _d]),
    "gj_target_bounds": (gj_status, [_T, _d, _d, _d, _d]),
    # boundary.h: the common functions only
    # stepper.h
    "gj_stepper_advance": (gj_status, [_S, _G, c_uint64]),
    "gj_stepper_run": (gj_status, [_S, _G, c_uint64, c_uint64, PROGRESS_FN, ctypes.c_void_p,
                                   _u64]),
    "gj_stepper_diagnostic": (gj_status, [_S, c_char_p, _d]),
    "gj_stepper_attach": (gj_status, [_S, _T, _B]),
    "gj_stepper_collision_count": (gj_status, [_S, _sz]),
    "gj_stepper_collisions": (gj_status, [_S, c_size_t, _u64, _u64, _d, _d, _d]),
    "gj_stepper_reset": (gj_status, [_S]),
    # jet.h
    "gj_jet_reset": (gj_status, [_J]),
    "gj_jet_feed": (gj_status, [_J, _G, c_double]),
    "gj_jet_fill": (gj_status, [_J, _G, c_double]),
    "gj_jet_injected_count": (gj_status, [_J, _u64]),
    "gj_jet_diagnostic": (gj_status, [_J, c_char_p, _d]),
    # cone.h
    "gj_cone_psi0_from_ab": (gj_status, [_CO, c_double, c_double, _d]),
    "gj_cone_psi0_from_ab_small": (gj_status, [_CO, c_double, c_double, _d]),
    "gj_cone_ab_from_psi0": (gj_status, [_CO, c_double, c_double, _d]),
    "gj_cone_ab_from_psi0_small": (gj_status, [_CO, c_double, c_double, _d]),
    "gj_cone_estimate": (gj_status, [_CO, c_size_t, _d, _d, _d, _d, _d, _d, _sz]),
    "gj_cone_accumulate": (gj_status, [_CO, _G]),
    "gj_cone_accumulate_array": (gj_status, [_CO, c_size_t, _d, _d, _d, _d, _d]),
    "gj_cone_open_count": (gj_status, [_CO, _sz]),
    "gj_cone_close_window": (gj_status, [_CO]),
    "gj_cone_window_count": (gj_status, [_CO, _sz]),
    "gj_cone_window": (gj_status, [_CO, c_size_t, _d, _d]),
    "gj_cone_result": (gj_status, [_CO, _d, _d, _d, _d]),
    "gj_cone_reset": (gj_status, [_CO]),
    # field.h
    "gj_field_accumulate": (gj_status, [_FI, _G]),
    "gj_field_frame_count": (gj_status, [_FI, _sz]),
    "gj_field_reset": (gj_status, [_FI]),
    "gj_field_result": (gj_status, [_FI, c_char_p, c_size_t, _d]),
    "gj_field_cell_x": (gj_status, [_FI, c_size_t, _d]),
    "gj_field_cell_y": (gj_status, [_FI, c_size_t, _d]),
    "gj_field_profile": (gj_status, [_FI, c_char_p, c_size_t, _d, _d, _sz]),
    "gj_field_deadzone": (gj_status, [_FI, c_char_p, _d]),
    # corr.h
    "gj_corr_accumulate": (gj_status, [_CR, _G]),
    "gj_corr_accumulate_array": (gj_status, [_CR, c_size_t, _d, _d]),
    "gj_corr_frame_count": (gj_status, [_CR, _sz, _u64]),
    "gj_corr_reset": (gj_status, [_CR]),
    "gj_corr_result": (gj_status, [_CR, c_char_p, c_size_t, _d]),
    "gj_corr_peaks": (gj_status, [_CR, c_size_t, _d, _d, _sz]),
    "gj_corr_find_peaks": (gj_status, [_CR, c_size_t, _d, _d, c_size_t, _d, _d, _sz]),
    "gj_corr_decay": (gj_status, [_CR, _d, _d, _d, _sz]),
    "gj_corr_fit_decay": (gj_status, [_CR, c_size_t, _d, _d, _d, _d, _d, _d, _sz]),
    # bhist.h
    "gj_bhist_accumulate": (gj_status, [_BH, c_size_t, _d]),
    "gj_bhist_sample_count": (gj_status, [_BH, _u64]),
    "gj_bhist_reset": (gj_status, [_BH]),
    "gj_bhist_result": (gj_status, [_BH, c_char_p, c_size_t, _d]),
    "gj_bhist_compare": (gj_status, [_BH, c_double, _d, _d, _d]),
    "gj_bhist_compare_probs": (gj_status, [_BH, c_size_t, _d, _d, _d, _d]),
    "gj_bhist_lambda_from_phi": (gj_status, [_BH, c_double, c_double, _d]),
    # pb.h
    "gj_pb_density": (gj_status, [_PB, c_double, _d]),
    "gj_pb_bin": (gj_status, [_PB, c_double, c_double, _d]),
    "gj_pb_histogram": (gj_status, [_PB, c_size_t, _d]),
    "gj_pb_bin_polydisperse": (gj_status, [_PB, c_double, c_double, _d, _d]),
    "gj_pb_sample": (gj_status, [_PB, c_uint64, c_uint64, c_size_t, _u64]),
    # dissipation.h
    "gj_dissipation_bstar": (gj_status, [_DI, c_double, _d]),
    "gj_dissipation_gamma": (gj_status, [_DI, c_double, c_double, _d]),
    "gj_dissipation_gamma_array": (gj_status, [_DI, c_double, c_size_t, _d, _d]),
    "gj_dissipation_integral": (gj_status, [_DI, c_double, _d, _d, _d]),
    "gj_dissipation_integral_array": (gj_status, [_DI, c_size_t, _d, _d, _d, _d]),
    # euler.h
    "gj_euler_theta": (gj_status, [_EU, c_double, _d]),
    "gj_euler_chi": (gj_status, [_EU, c_double, _d]),
    "gj_euler_a": (gj_status, [_EU, c_double, _d]),
    "gj_euler_eval": (gj_status, [_EU, c_size_t, _d, _d, _d]),
    # fit.h (double coef[2] etc. decay to double *; int *group)
    "gj_fit_line": (gj_status, [_FT, c_size_t, _d, _d, _d, _d, _d, _d]),
    "gj_fit_joint": (gj_status, [_FT, c_size_t, _d, _d, _d, _i, _d, _d, _d]),
    "gj_fit_shared_slope_test": (gj_status, [_FT, c_size_t, _d, _d, _d, _i, _d, _d, _d, _d]),
    # vtk.h (paths are bytes: os.fsencode)
    "gj_vtk_write_grains": (gj_status, [_VT, _G, c_char_p]),
    "gj_vtk_write_field": (gj_status, [_VT, _FI, c_char_p]),
    "gj_pvd_open": (gj_status, [_PV, c_char_p]),
    "gj_pvd_reopen": (gj_status, [_PV, c_char_p]),
    "gj_pvd_add": (gj_status, [_PV, c_double, c_char_p]),
    "gj_pvd_count": (gj_status, [_PV, _sz]),
    "gj_pvd_add_grains": (gj_status, [_PV, _VT, _G, c_double, c_char_p]),
    # checkpoint.h
    "gj_checkpoint_add_grains": (gj_status, [_CK, _G, c_char_p]),
    "gj_checkpoint_add_stepper": (gj_status, [_CK, _S, c_char_p]),
    "gj_checkpoint_add_target": (gj_status, [_CK, _T, c_char_p]),
    "gj_checkpoint_add_boundary": (gj_status, [_CK, _B, c_char_p]),
    "gj_checkpoint_add_jet": (gj_status, [_CK, _J, c_char_p]),
    "gj_checkpoint_add_field": (gj_status, [_CK, _FI, c_char_p]),
    "gj_checkpoint_add_corr": (gj_status, [_CK, _CR, c_char_p]),
    "gj_checkpoint_add_bhist": (gj_status, [_CK, _BH, c_char_p]),
    "gj_checkpoint_add_cone": (gj_status, [_CK, _CO, c_char_p]),
    "gj_checkpoint_add_pvd": (gj_status, [_CK, _PV, c_char_p]),
    "gj_checkpoint_add_impact": (gj_status, [_CK, _IM, c_char_p]),
    "gj_checkpoint_clear": (gj_status, [_CK]),
    "gj_checkpoint_count": (gj_status, [_CK, _sz]),
    "gj_checkpoint_set_user_data": (gj_status, [_CK, ctypes.c_void_p, c_size_t]),
    "gj_checkpoint_user_size": (gj_status, [_CK, _sz]),
    "gj_checkpoint_user_data": (gj_status, [_CK, ctypes.c_void_p, c_size_t]),
    "gj_checkpoint_save": (gj_status, [_CK, c_char_p]),
    "gj_checkpoint_load": (gj_status, [_CK, c_char_p]),
    # file.h
    "gj_file_open": (gj_status, [_FL, c_char_p]),
    "gj_file_write": (gj_status, [_FL, ctypes.c_void_p, c_size_t]),
    "gj_file_commit": (gj_status, [_FL]),
    "gj_file_abort": (gj_status, [_FL]),
    "gj_file_remove_stale": (gj_status, [_FL, c_char_p, _sz]),
    # impact.h
    "gj_impact_start": (gj_status, [_IM]),
    "gj_impact_advance": (gj_status, [_IM, c_uint64, _i]),
    "gj_impact_run": (gj_status, [_IM, PROGRESS_FN, ctypes.c_void_p]),
    "gj_impact_result": (gj_status, [_IM, c_char_p, _d]),
    "gj_impact_results_json": (gj_status, [_IM, POINTER(c_char), c_size_t, _sz]),
    "gj_impact_write_results": (gj_status, [_IM, c_char_p]),
    "gj_impact_grains": (gj_status, [_IM, POINTER(_G)]),
    "gj_impact_jet": (gj_status, [_IM, POINTER(_J)]),
    "gj_impact_target": (gj_status, [_IM, POINTER(_T)]),
    "gj_impact_boundary": (gj_status, [_IM, POINTER(_B)]),
    "gj_impact_stepper": (gj_status, [_IM, POINTER(_S)]),
    "gj_impact_cone": (gj_status, [_IM, POINTER(_CO)]),
    "gj_impact_field": (gj_status, [_IM, POINTER(_FI)]),
    "gj_impact_corr": (gj_status, [_IM, POINTER(_CR)]),
    "gj_impact_bhist": (gj_status, [_IM, POINTER(_BH)]),
}
for _m in MODULES:
    SIGNATURES.update(_common(_m))


def _candidates():
    """(description, path or name) in lookup order."""
    env = os.environ.get("GRANJET_LIBRARY")
    if env:
        yield "GRANJET_LIBRARY", env
        return  # an explicit choice: no silent fallback to another library
    here = os.path.dirname(os.path.abspath(__file__))
    d = here
    while True:
        found = [p for p in glob.glob(os.path.join(d, "build*", "lib", "libgranjet.so*"))
                 if os.path.isfile(p) and not p.endswith((".p", ".a"))]
        if found:
            found.sort(key=os.path.getmtime, reverse=True)
            yield "build tree", found[0]
            break
        parent = os.path.dirname(d)
        if parent == d:
            break
        d = parent
    name = ctypes.util.find_library("granjet")
    if name:
        yield "installed (find_library)", name
    yield "installed (soname)", SONAME


#: Declared functions the loaded library does not export (filled by load()).
MISSING = []


def load():
    """Loads the library, declares every function, checks the major version."""
    tried = []
    lib = None
    path = None
    for how, cand in _candidates():
        try:
            lib = ctypes.CDLL(cand)
            path = cand
            break
        except OSError as e:
            tried.append("%s: %s (%s)" % (how, cand, e))
    if lib is None:
        raise LibraryNotFound("libgranjet not found; tried:\n  " + "\n  ".join(tried)
                              + "\nset GRANJET_LIBRARY to the path of libgranjet.so")
    del MISSING[:]
    for name, (restype, argtypes) in SIGNATURES.items():
        try:
            f = getattr(lib, name)
        except AttributeError:
            # an older minor release of the same ABI: the function is absent
            # and calling it raises AttributeError; the tests list these
            MISSING.append(name)
            continue
        f.restype = restype
        f.argtypes = argtypes
    if "gj_version_number" in MISSING:
        raise VersionMismatch("%s has no gj_version_number: not a libgranjet" % path)
    number = lib.gj_version_number()
    major = number // 10000
    if major != EXPECTED_MAJOR:
        raise VersionMismatch(
            "%s is libgranjet %s (major %d), but this granjet module expects major %d"
            % (path, lib.gj_version_string().decode(), major, EXPECTED_MAJOR))
    return lib, path
