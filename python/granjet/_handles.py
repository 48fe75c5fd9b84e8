"""One class per libgranjet handle type."""
import ctypes
import os
import signal
import threading
from ctypes import byref, c_double, c_int, c_size_t, c_uint32, c_uint64

from ._core import (ClosedHandleError, Handle, _In, _Out, _Users, _in, _ptr, _same_length,
                    lib)
from ._lib import HANDLE, PROGRESS_FN

COLUMNS = {"x": 0, "y": 1, "vx": 2, "vy": 3, "w": 4, "r": 5, "m": 6, "I": 7}
GRAIN_FROZEN = 1
UINT64_MAX = 2 ** 64 - 1


def _path(path):
    """A file name for C: str, bytes or os.PathLike, as the OS spells it."""
    return os.fsencode(path)


def _with_progress(progress, every, call):
    """Runs call(callback) with a C progress callback that calls
    progress(done, total) every `every` steps and after the last (a truthy
    return stops the run); returns what call returns.

    Ctrl-C (or any exception in progress) stops the run between two steps
    too, and is raised once the C call has returned, so the handles stay
    valid and usable. A C call cannot see Ctrl-C, and Python's own handler
    would raise it inside the callback at any bytecode, where ctypes
    swallows it; so, from the main thread, SIGINT is handled here for the
    call's duration by a handler that only records it, the callback (run
    after every step: microseconds against a step's milliseconds) stops the
    run, and KeyboardInterrupt is raised after the call."""
    raised = []
    interrupted = []

    def relay(_user, done, total):
        if interrupted:
            return 1
        try:
            if progress is not None and (done % every == 0 or done == total):
                return 1 if progress(done, total) else 0
            return 0
        except BaseException as e:  # stop cleanly, raise after the call
            raised.append(e)
            return 1

    callback = PROGRESS_FN(relay)  # kept alive by this frame during the call
    installed = False
    if threading.current_thread() is threading.main_thread():
        previous = signal.getsignal(signal.SIGINT)
        if previous is not None:  # None: set outside Python, could not be restored
            try:
                signal.signal(signal.SIGINT, lambda *_: interrupted.append(1))
                installed = True
            except (ValueError, TypeError, OSError):
                pass
    try:
        result = call(callback)
    finally:
        if installed:
            signal.signal(signal.SIGINT, previous)
    if raised:
        raise raised[0]
    if interrupted:
        raise KeyboardInterrupt
    return result


def _column_index(field):
    if isinstance(field, str):
        try:
            return COLUMNS[field]
        except KeyError:
            raise ValueError("unknown grain column %r (one of %s)"
                             % (field, ", ".join(COLUMNS))) from None
    return int(field)


class Grains(Handle):
    """gj_grains: the state of N discs, structure of arrays (grains.h)."""
    _module = "grains"

    def __len__(self):
        return self.count()

    def count(self):
        return self._size("count")

    def capacity(self):
        return self._size("capacity")

    def reserve(self, capacity):
        self._call("reserve", int(capacity))

    def add(self, x, y, r, vx=None, vy=None, w=None):
        """Adds n grains (all or none) at centres x, y with radii r (required)
        and velocities vx, vy and spins w (None: zeros); returns their ids.
        Note the order: r comes third here (it is required), last in C."""
        ax, ay, ar, avx, avy, aw = (_in(a) for a in (x, y, r, vx, vy, w))
        n = _same_length([("x", ax), ("y", ay), ("r", ar), ("vx", avx), ("vy", avy),
                          ("w", aw)])
        ids = _Out(n, c_uint64)
        self._call("add", n, _ptr(ax), _ptr(ay), _ptr(avx), _ptr(avy), _ptr(aw), _ptr(ar),
                   ids.ptr)
        return ids.value()

    def remove(self, grain_id):
        self._call("remove", int(grain_id))

    def remove_many(self, ids):
        a = _In(ids, c_uint64)
        self._call("remove_many", a.n, a.ptr)

    def clear(self):
        self._call("clear")

    def index_of(self, grain_id):
        return self._size("index_of", int(grain_id))

    def id_at(self, index):
        v = c_uint64()
        self._call("id_at", int(index), byref(v))
        return v.value

    def ids(self):
        n = self.count()
        out = _Out(n, c_uint64)
        self._call("get_ids", n, out.ptr)
        return out.value()

    def get_column(self, field):
        """One per-grain quantity ("x", "y", "vx", "vy", "w", "r", "m", "I")."""
        n = self.count()
        out = _Out(n)
        self._call("get_column", _column_index(field), n, out.ptr)
        return out.value()

    def set_column(self, field, values):
        a = _In(values)
        self._call("set_column", _column_index(field), a.n, a.ptr)

    def flags(self):
        n = self.count()
        out = _Out(n, c_uint32)
        self._call("get_flags", n, out.ptr)
        return out.value()

    def set_flags(self, flags):
        a = _In(flags, c_uint32)
        self._call("set_flags", a.n, a.ptr)

    def freeze(self, grain_id):
        self._call("freeze", int(grain_id))

    def unfreeze(self, grain_id):
        self._call("unfreeze", int(grain_id))

    def sort_spatial(self, cell_size):
        self._call("sort_spatial", float(cell_size))

    def kinetic_energy(self):
        """(translational, rotational)."""
        t, r = c_double(), c_double()
        self._call("kinetic_energy", byref(t), byref(r))
        return t.value, r.value

    def momentum(self):
        """(px, py, angular momentum about the origin)."""
        a, b, c = c_double(), c_double(), c_double()
        self._call("momentum", byref(a), byref(b), byref(c))
        return a.value, b.value, c.value

    def write_vtp(self, path, **params):
        """Writes a VTK PolyData snapshot (.vtp) through a Vtk writer with
        these parameters (encoding="base64" (the default: plain XML text,
        bit-exact, which every reader opens, Debian 12's ParaView 5.11 too),
        "binary" (appended raw, smaller) or "ascii"; fsync=0 or 1; vtk.h)."""
        with Vtk(**params) as w:
            w.write_grains(self, path)


class _Borrowed(Handle):
    """A handle a stepper may borrow: closing it detaches those steppers."""

    def __init__(self, **params):
        self._users = _Users()
        super().__init__(**params)

    def _fresh(self):
        self._users = _Users()

    def _before_close(self):
        for s in self._users:
            s._detach_quietly()


class Target(_Borrowed):
    """gj_target: geometry of the target (target.h)."""
    _module = "target"

    def distance(self, x, y):
        """(signed distance, nx, ny) at one point."""
        d, nx, ny = c_double(), c_double(), c_double()
        self._call("distance", float(x), float(y), byref(d), byref(nx), byref(ny))
        return d.value, nx.value, ny.value

    def distance_array(self, x, y):
        """(distance, nx, ny) arrays at n points."""
        ax, ay = _In(x), _In(y)
        n = _same_length([("x", ax), ("y", ay)])
        d, nx, ny = _Out(n), _Out(n), _Out(n)
        self._call("distance_array", n, ax.ptr, ay.ptr, d.ptr, nx.ptr, ny.ptr)
        return d.value(), nx.value(), ny.value()

    def bounds(self):
        """(xmin, ymin, xmax, ymax)."""
        v = [c_double() for _ in range(4)]
        self._call("bounds", *(byref(a) for a in v))
        return tuple(a.value for a in v)


class Boundary(_Borrowed):
    """gj_boundary: the rule at the target and the domain's exits (boundary.h)."""
    _module = "boundary"


class Stepper(Handle):
    """gj_stepper: collision stepping (stepper.h)."""
    _module = "stepper"

    def __init__(self, **params):
        self._target = None
        self._boundary = None
        super().__init__(**params)

    def _fresh(self):
        self._target = self._boundary = None

    def advance(self, grains, steps=1, progress=None, every=1):
        """Advances by `steps` timesteps; returns the steps done.

        progress(done, total), if given, is called after every `every`
        steps and after the last; a truthy return stops the run there (the
        state is a complete step). Ctrl-C (or any exception in progress)
        stops the run between two steps too, and is raised once the C call
        has returned, so the grains and the stepper stay valid and usable."""
        steps = int(steps)
        every = int(every)
        if progress is not None and every < 1:
            raise ValueError("every must be >= 1, got %d" % every)
        done = c_uint64(0)
        _with_progress(progress, every, lambda cb: self._call(
            "run", grains._handle(), steps, 1, cb, None, byref(done)))
        return done.value

    def diagnostic(self, name):
        return self._d("diagnostic", name.encode())

    def attach(self, target=None, boundary=None):
        """Attaches a target and boundary (borrowed: kept alive by this
        object; closing either detaches it); attach() detaches."""
        if self._owner is not None:
            raise ValueError("this stepper is lent by its %s, which keeps its target and "
                             "boundary" % type(self._owner).__name__)
        t = target._handle() if target is not None else None
        b = boundary._handle() if boundary is not None else None
        self._call("attach", t, b)
        self._forget()
        self._target, self._boundary = target, boundary
        for o in (target, boundary):
            if o is not None:
                o._users.add(self)

    def _forget(self):
        for o in (self._target, self._boundary):
            if o is not None:
                o._users.discard(self)
        self._target = self._boundary = None

    def _detach_quietly(self):
        if self._h is not None:
            lib.gj_stepper_attach(self._h, None, None)
        self._forget()

    def _before_close(self):
        self._forget()

    def collision_count(self):
        return self._size("collision_count")

    def collisions(self):
        """The last advance's collision record (record_collisions = 1):
        a dict of arrays id_a, id_b (UINT64_MAX: the target), b, pn, pt."""
        n = self.collision_count()
        ia, ib = _Out(n, c_uint64), _Out(n, c_uint64)
        b, pn, pt = _Out(n), _Out(n), _Out(n)
        self._call("collisions", n, ia.ptr, ib.ptr, b.ptr, pn.ptr, pt.ptr)
        return {"id_a": ia.value(), "id_b": ib.value(), "b": b.value(), "pn": pn.value(),
                "pt": pt.value()}

    def reset(self):
        self._call("reset")


class Jet(Handle):
    """gj_jet: the inflow source (jet.h)."""
    _module = "jet"

    def reset(self):
        self._call("reset")

    def feed(self, grains, dt):
        self._call("feed", grains._handle(), float(dt))

    def fill(self, grains, y_front):
        self._call("fill", grains._handle(), float(y_front))

    def injected_count(self):
        v = c_uint64()
        self._call("injected_count", byref(v))
        return v.value

    def diagnostic(self, name):
        return self._d("diagnostic", name.encode())


class Cone(Handle):
    """gj_cone: cone angle Psi0 and A - B (cone.h)."""
    _module = "cone"

    def psi0_from_ab(self, ab, chi):
        return self._d("psi0_from_ab", float(ab), float(chi))

    def psi0_from_ab_small(self, ab, chi):
        return self._d("psi0_from_ab_small", float(ab), float(chi))

    def ab_from_psi0(self, psi0, chi):
        return self._d("ab_from_psi0", float(psi0), float(chi))

    def ab_from_psi0_small(self, psi0, chi):
        return self._d("ab_from_psi0_small", float(psi0), float(chi))

    def _frame(self, x, y, vx, vy, m):
        a = [_in(v) for v in (x, y, vx, vy, m)]
        n = _same_length(list(zip(("x", "y", "vx", "vy", "m"), a)))
        return n, a

    def estimate(self, x, y, vx, vy, m=None):
        """(psi0, selected) of one frame."""
        n, a = self._frame(x, y, vx, vy, m)
        psi, sel = c_double(), c_size_t()
        self._call("estimate", n, *(_ptr(v) for v in a), byref(psi), byref(sel))
        return psi.value, sel.value

    def accumulate(self, grains):
        """Adds every grain of a Grains handle (one frame) to the open window."""
        self._call("accumulate", grains._handle())

    def accumulate_array(self, x, y, vx, vy, m=None):
        """Adds one frame given as arrays (m None: equal masses)."""
        n, a = self._frame(x, y, vx, vy, m)
        self._call("accumulate_array", n, *(_ptr(v) for v in a))

    def open_count(self):
        return self._size("open_count")

    def close_window(self):
        self._call("close_window")

    def window_count(self):
        return self._size("window_count")

    def window(self, i):
        """(psi0, A - B) of closed window i."""
        p, ab = c_double(), c_double()
        self._call("window", int(i), byref(p), byref(ab))
        return p.value, ab.value

    def result(self):
        """(psi0_mean, psi0_std, ab_mean, ab_std) over the closed windows."""
        v = [c_double() for _ in range(4)]
        self._call("result", *(byref(a) for a in v))
        return tuple(a.value for a in v)

    def reset(self):
        self._call("reset")


class Field(Handle):
    """gj_field: time-averaged fields, profiles, deadzone (field.h)."""
    _module = "field"

    def accumulate(self, grains):
        self._call("accumulate", grains._handle())

    def frame_count(self):
        return self._size("frame_count")

    def reset(self):
        self._call("reset")

    def shape(self):
        """(ny, nx): result() is row-major with row 0 at y_min."""
        return int(self.get("ny")), int(self.get("nx"))

    def result(self, name):
        """A field ("vx", "vy", "speed_l1", "grain_speed_l1", "phi",
        "samples"), flat row-major of nx * ny (numpy: shaped (ny, nx))."""
        ny, nx = self.shape()
        out = _Out(nx * ny)
        self._call("result", name.encode(), nx * ny, out.ptr)
        v = out.value()
        return v.reshape(ny, nx) if hasattr(v, "reshape") else v

    def cell_x(self):
        n = int(self.get("nx"))
        out = _Out(n)
        self._call("cell_x", n, out.ptr)
        return out.value()

    def cell_y(self):
        n = int(self.get("ny"))
        out = _Out(n)
        self._call("cell_y", n, out.ptr)
        return out.value()

    def profile(self, which):
        """(coord, value) along "transverse" or "longitudinal"."""
        n = int(self.get("ny"))
        c, v, w = _Out(n), _Out(n), c_size_t()
        self._call("profile", which.encode(), n, c.ptr, v.ptr, byref(w))
        return c.value(w.value), v.value(w.value)

    def deadzone(self, name):
        return self._d("deadzone", name.encode())

    def write_vti(self, path, **params):
        """Writes the time-averaged fields as VTK ImageData (.vti) through a
        Vtk writer with these parameters (encoding, fsync)."""
        with Vtk(**params) as w:
            w.write_field(self, path)


class Corr(Handle):
    """gj_corr: pair correlation C(r), g(r), peaks, decay (corr.h)."""
    _module = "corr"

    def accumulate(self, grains):
        self._call("accumulate", grains._handle())

    def accumulate_array(self, x, y):
        """Adds one frame of points given as arrays."""
        ax, ay = _In(x), _In(y)
        n = _same_length([("x", ax), ("y", ay)])
        self._call("accumulate_array", n, ax.ptr, ay.ptr)

    def frame_count(self):
        """(frames, centres)."""
        f, c = c_size_t(), c_uint64()
        self._call("frame_count", byref(f), byref(c))
        return f.value, c.value

    def reset(self):
        self._call("reset")

    def result(self, name):
        """"r", "count", "C" or "g" (bins values)."""
        n = int(self.get("bins"))
        out = _Out(n)
        self._call("result", name.encode(), n, out.ptr)
        return out.value()

    def peaks(self):
        """(r_peak, g_peak) of the accumulated g(r)."""
        k = c_size_t()
        self._call("peaks", 0, None, None, byref(k))
        r, g = _Out(k.value), _Out(k.value)
        self._call("peaks", k.value, r.ptr, g.ptr, byref(k))
        return r.value(), g.value()

    def find_peaks(self, r, g):
        ar, ag = _In(r), _In(g)
        nr = _same_length([("r", ar), ("g", ag)])
        k = c_size_t()
        self._call("find_peaks", nr, ar.ptr, ag.ptr, 0, None, None, byref(k))
        rp, gp = _Out(k.value), _Out(k.value)
        self._call("find_peaks", nr, ar.ptr, ag.ptr, k.value, rp.ptr, gp.ptr, byref(k))
        return rp.value(), gp.value()

    def _decay_out(self):
        return c_double(), c_double(), c_double(), c_size_t()

    def decay(self):
        """(ell, ell_err, amplitude, used) of the accumulated g(r)."""
        o = self._decay_out()
        self._call("decay", *(byref(v) for v in o))
        return tuple(v.value for v in o)

    def fit_decay(self, r_peak, g_peak, sigma=None):
        ar, ag, asg = _In(r_peak), _In(g_peak), _in(sigma)
        n = _same_length([("r_peak", ar), ("g_peak", ag), ("sigma", asg)])
        o = self._decay_out()
        self._call("fit_decay", n, ar.ptr, ag.ptr, _ptr(asg), *(byref(v) for v in o))
        return tuple(v.value for v in o)


class Bhist(Handle):
    """gj_bhist: histogram of resolved collision parameters b (bhist.h)."""
    _module = "bhist"

    def accumulate(self, b):
        a = _In(b)
        self._call("accumulate", a.n, a.ptr)

    def sample_count(self):
        v = c_uint64()
        self._call("sample_count", byref(v))
        return v.value

    def reset(self):
        self._call("reset")

    def result(self, name):
        """"edges" (bins + 1), "centres", "count", "density" (bins)."""
        n = int(self.get("bins")) + (1 if name == "edges" else 0)
        out = _Out(n)
        self._call("result", name.encode(), n, out.ptr)
        return out.value()

    def compare(self, lam):
        """(chi2, dof, p_value) against the mean-field P(b) at lambda."""
        o = [c_double() for _ in range(3)]
        self._call("compare", float(lam), *(byref(v) for v in o))
        return tuple(v.value for v in o)

    def compare_probs(self, prob):
        a = _In(prob)
        o = [c_double() for _ in range(3)]
        self._call("compare_probs", a.n, a.ptr, *(byref(v) for v in o))
        return tuple(v.value for v in o)

    def lambda_from_phi(self, phi, p):
        return self._d("lambda_from_phi", float(phi), float(p))


class Pb(Handle):
    """gj_pb: the mean-field distribution P(b) (pb.h)."""
    _module = "pb"

    def density(self, b):
        return self._d("density", float(b))

    def bin(self, b_lo, b_hi):
        return self._d("bin", float(b_lo), float(b_hi))

    def histogram(self, nbins):
        out = _Out(int(nbins))
        self._call("histogram", int(nbins), out.ptr)
        return out.value()

    def bin_polydisperse(self, b_lo, b_hi):
        """(probability, abserr)."""
        p, e = c_double(), c_double()
        self._call("bin_polydisperse", float(b_lo), float(b_hi), byref(p), byref(e))
        return p.value, e.value

    def sample(self, seed, nsamples, nbins):
        out = _Out(int(nbins), c_uint64)
        self._call("sample", int(seed), int(nsamples), int(nbins), out.ptr)
        return out.value()


class Dissipation(Handle):
    """gj_dissipation: gamma(b) and D(mu) (dissipation.h)."""
    _module = "dissipation"

    def bstar(self, mu):
        return self._d("bstar", float(mu))

    def gamma(self, mu, b):
        return self._d("gamma", float(mu), float(b))

    def gamma_array(self, mu, b):
        a = _In(b)
        out = _Out(a.n)
        self._call("gamma_array", float(mu), a.n, a.ptr, out.ptr)
        return out.value()

    def integral(self, mu):
        """(D, abserr, bstar)."""
        v, e, b = c_double(), c_double(), c_double()
        self._call("integral", float(mu), byref(v), byref(e), byref(b))
        return v.value, e.value, b.value

    def integral_array(self, mu):
        """(D, abserr, bstar) arrays."""
        a = _In(mu)
        v, e, b = _Out(a.n), _Out(a.n), _Out(a.n)
        self._call("integral_array", a.n, a.ptr, v.ptr, e.ptr, b.ptr)
        return v.value(), e.value(), b.value()


class Euler(Handle):
    """gj_euler: the ideal-fluid jet on a plate (euler.h)."""
    _module = "euler"

    def theta(self, chi):
        return self._d("theta", float(chi))

    def chi(self, theta):
        return self._d("chi", float(theta))

    def a(self, chi):
        return self._d("a", float(chi))

    def eval(self, chi):
        """(theta, a_euler) arrays."""
        a = _In(chi)
        t, e = _Out(a.n), _Out(a.n)
        self._call("eval", a.n, a.ptr, t.ptr, e.ptr)
        return t.value(), e.value()


class Fit(Handle):
    """gj_fit: weighted fits of A - B against D(mu) (fit.h)."""
    _module = "fit"

    def _xys(self, x, y, sigma, group=None):
        a = [_In(x), _In(y), _In(sigma)]
        g = _in(group, c_int)
        n = _same_length(list(zip(("x", "y", "sigma", "group"), a + [g])))
        return n, a, g

    def line(self, x, y, sigma):
        """(coef [C0, C1], cov 2x2 row-major (4 values), chi2)."""
        n, a, _ = self._xys(x, y, sigma)
        coef, cov, chi2 = _Out(2), _Out(4), c_double()
        self._call("line", n, *(v.ptr for v in a), coef.ptr, cov.ptr, byref(chi2))
        return coef.value(), cov.value(), chi2.value

    def joint(self, x, y, sigma, group):
        """(coef [C0_stick, C0_slip, C1], cov 3x3 (9 values), chi2)."""
        n, a, g = self._xys(x, y, sigma, group)
        coef, cov, chi2 = _Out(3), _Out(9), c_double()
        self._call("joint", n, *(v.ptr for v in a), g.ptr, coef.ptr, cov.ptr, byref(chi2))
        return coef.value(), cov.value(), chi2.value

    def shared_slope_test(self, x, y, sigma, group):
        """(delta_chi2, p_chi2, f_stat, p_f)."""
        n, a, g = self._xys(x, y, sigma, group)
        o = [c_double() for _ in range(4)]
        self._call("shared_slope_test", n, *(v.ptr for v in a), g.ptr, *(byref(v) for v in o))
        return tuple(v.value for v in o)


class Vtk(Handle):
    """gj_vtk: writes grains as .vtp and fields as .vti (vtk.h). Parameters:
    encoding ("base64", the default: inline base64, bit-exact, plain XML
    text; "binary": appended raw, bit-exact, smaller; "ascii"), fsync (0,
    1)."""
    _module = "vtk"

    def write_grains(self, grains, path):
        """Every grain of `grains` into the PolyData file `path` (replaced
        atomically; granjet.Error with ERR_IO naming the path on failure)."""
        self._call("write_grains", grains._handle(), _path(path))

    def write_field(self, field, path):
        """The time-averaged fields of `field` into the ImageData file `path`."""
        self._call("write_field", field._handle(), _path(path))


class Pvd(Handle):
    """gj_pvd: a ParaView collection (.pvd) of (time, file) entries, valid on
    disc after every add() (vtk.h). Pvd(path) opens it at once."""
    _module = "pvd"

    def __init__(self, path=None, **params):
        super().__init__(**params)
        if path is not None:
            self.open(path)

    def open(self, path):
        """Starts a new, empty collection at `path` (written at once)."""
        self._call("open", _path(path))
        return self

    def reopen(self, path):
        """Continues the collection at `path`: written there at once with its
        entries (after a checkpoint load, say)."""
        self._call("reopen", _path(path))
        return self

    def add(self, time, file):
        """Appends (time, file): `file` as ParaView should find it, relative
        to the .pvd's directory or absolute. Rewrites the .pvd atomically."""
        self._call("add", float(time), _path(file))

    def add_grains(self, vtk, grains, time, file):
        """Writes `grains` with the Vtk writer `vtk` into `file` (relative to
        the collection's directory) and adds (time, file)."""
        self._call("add_grains", vtk._handle(), grains._handle(), float(time), _path(file))

    def count(self):
        return self._size("count")

    def __len__(self):
        return self.count()


class Checkpoint(Handle):
    """gj_checkpoint: save and restore the state of a run (checkpoint.h).

        ck = granjet.Checkpoint()
        ck.add(grains).add(stepper).add(jet).add(cone, "measure")
        ck.user_data = b"my loop counters"
        ck.save("run.gjk")              # atomic; the handles are only read
        ...
        ck2 = granjet.Checkpoint().add(fresh_grains).add(fresh_stepper)...
        ck2.load("run.gjk")             # all or nothing

    Registered handles are kept alive by this object; closing one while it
    is registered makes save() and load() raise ClosedHandleError (the C
    handle would be gone)."""
    _module = "checkpoint"
    _KINDS = ("grains", "stepper", "target", "boundary", "jet", "field", "corr", "bhist",
              "cone", "pvd", "impact")

    def __init__(self, **params):
        self._registered = []
        super().__init__(**params)

    def add(self, handle, name=None):
        """Registers a Grains, Stepper, Target, Boundary, Jet, Field, Corr,
        Bhist, Cone, Pvd or Impact under `name` (None: ""); returns self.
        A handle lent by an Impact is saved with it: register the Impact."""
        kind = getattr(handle, "_module", None)
        if getattr(handle, "_owner", None) is not None:
            raise ValueError("this %s is lent by its %s, whose checkpoint section holds it: "
                             "register the %s" % (type(handle).__name__,
                                                  type(handle._owner).__name__,
                                                  type(handle._owner).__name__))
        if kind not in self._KINDS:
            raise TypeError("a checkpoint holds %s handles, not %r"
                            % (", ".join(self._KINDS), type(handle).__name__))
        self._call("add_" + kind, handle._handle(), None if name is None else name.encode())
        self._registered.append(handle)
        return self

    def clear(self):
        """Forgets every registration (the user bytes stay)."""
        self._call("clear")
        del self._registered[:]

    def __len__(self):
        return self._size("count")

    def _check_open(self):
        for h in self._registered:
            if h.closed:
                raise ClosedHandleError("a registered %s was closed: clear() and register "
                                        "open handles" % type(h).__name__)

    def save(self, path):
        """Saves the registered handles; allowed from an Impact's progress
        callback (a checkpoint during run())."""
        self._check_open()
        self._call("save", os.fsencode(path))

    def load(self, path):
        """Loads into the registered handles; refused while one of them is
        running (from its progress callback)."""
        self._check_open()
        for h in self._registered:
            if getattr(h, "_busy", False):
                raise RuntimeError("a registered %s is running: a checkpoint cannot be loaded "
                                   "into it from its progress callback" % type(h).__name__)
        self._call("load", os.fsencode(path))

    @property
    def user_data(self):
        """The user bytes (bytes): saved with the handles, replaced by a load."""
        n = self._size("user_size")
        buf = ctypes.create_string_buffer(max(n, 1))
        self._call("user_data", buf, n)
        return buf.raw[:n]

    @user_data.setter
    def user_data(self, data):
        data = bytes(data)
        self._call("set_user_data", data if data else None, len(data))


class File(Handle):
    """gj_file: an output file that appears complete or not at all (file.h).

        with granjet.File() as f:
            f.open("out/table.csv")
            f.write(b"a,b\n1,2\n")
            f.commit()          # renamed into place; f.abort() drops it

    Parameter fsync (1: force the file and its directory to the disc)."""
    _module = "file"

    def open(self, path):
        """Starts a new version of `path` (written to a temporary beside it)."""
        self._call("open", _path(path))
        return self

    def write(self, data):
        """Appends bytes (or a str, as UTF-8)."""
        data = data.encode() if isinstance(data, str) else bytes(data)
        self._call("write", data if data else None, len(data))

    def commit(self):
        """Completes the file: renamed over its path (granjet.Error with
        ERR_IO, naming the path, if any write failed; the path is then
        untouched)."""
        self._call("commit")

    def abort(self):
        """Drops the file being written; the path is untouched."""
        self._call("abort")

    def remove_stale(self, directory):
        """Removes the temporaries that killed processes left in
        `directory`; returns how many."""
        n = c_size_t()
        self._call("remove_stale", _path(directory), byref(n))
        return n.value


class Impact(Handle):
    """gj_impact: the granular jet impact experiment (impact.h).

        imp = granjet.Impact(dj=20, chi=0.5, rule="stick", mu=0.5, seed=1)
        res = imp.run()                  # the content of results.json
        print(res["cone"]["psi0_deg_mean"], imp.result("a_minus_b_mean"))
        imp.grains.write_vtp("end.vtp")  # the handles it owns, lent
        imp.write_results("out")         # results.json and the CSV files

    Parameters by name, as granjet-jet's options ('_' for '-'): dj, chi,
    target, aspect, rule, eps_t, mu_t, mu, eps, beta0, p, phi, u0, seed,
    threads, upstream, nozzle, dt, sweeps, tolerance, passes, cut, windows,
    window, frame_every, max_time (params(), param_info(name)); frozen once
    the run has started. The handles it owns (grains, jet, target,
    boundary, stepper, cone, field, corr, bhist) are lent for reading: they
    are closed with the experiment, and changing them makes the next
    advance raise (the experiment checks them)."""
    _module = "impact"
    _LENT = {"grains": Grains, "jet": Jet, "target": Target, "boundary": Boundary,
             "stepper": Stepper, "cone": Cone, "field": Field, "corr": Corr, "bhist": Bhist}

    def __init__(self, **params):
        self._lent = {}
        self._busy = False
        super().__init__(**params)

    def close(self):
        """Frees the experiment and the handles it owns (its lent wrappers
        are closed too). RuntimeError while it runs (from its progress
        callback)."""
        if getattr(self, "_busy", False):
            raise RuntimeError("the Impact is running: it cannot be closed from its progress "
                               "callback")
        super().close()

    def _before_close(self):
        for h in self._lent.values():
            h.close()
        self._lent.clear()

    def _lend(self, what):
        h = self._lent.get(what)
        if h is None or h.closed:
            out = HANDLE[what]()
            self._call(what, byref(out))
            h = self._lent[what] = self._LENT[what]._borrow(out, self)
        return h

    def _running(self, call):
        if self._busy:
            raise RuntimeError("the Impact is running already (called from its progress "
                               "callback?)")
        self._busy = True
        try:
            return call()
        finally:
            self._busy = False

    def start(self):
        """Checks the parameters together and sets the scene up (advance()
        and run() do it when needed)."""
        self._running(lambda: self._call("start"))
        return self

    def advance(self, steps=1):
        """Runs at most `steps` steps; True once the run is finished
        (steady and measured, or no steady state before max_time)."""
        done = c_int(0)
        self._running(lambda: self._call("advance", int(steps), byref(done)))
        return bool(done.value)

    def run(self, progress=None, every=1):
        """Runs to the end and returns results() (a dict: the content of
        results.json). progress(done, total), if given, is called every
        `every` steps (total: the steps the run is estimated to take); a
        truthy return stops the run there, and run() returns None unless the
        run is finished (advance() or run() go on later). Ctrl-C stops
        between two steps and raises KeyboardInterrupt with the experiment
        valid."""
        every = int(every)
        if every < 1:
            raise ValueError("every must be >= 1, got %d" % every)
        self._running(lambda: _with_progress(progress, every,
                                             lambda cb: self._call("run", cb, None)))
        return self.results() if self.result("finished") else None

    def result(self, name):
        """One result by name (impact.h lists them); granjet.Error with
        ERR_STATE for one not available yet."""
        return self._d("result", name.encode())

    def results(self):
        """Every result: the content of results.json as a dict ("out" is
        None, "timing" this process's)."""
        import json
        n = c_size_t()
        self._call("results_json", None, 0, byref(n))
        buf = ctypes.create_string_buffer(n.value + 1)
        self._call("results_json", buf, n.value + 1, byref(n))
        return json.loads(buf.value.decode())

    def write_results(self, directory):
        """Writes results.json and the CSV files into the existing
        `directory`, each atomically (doc/output.md)."""
        self._call("write_results", _path(directory))

    def save(self, path):
        """Checkpoints the whole experiment to `path` (atomically)."""
        with Checkpoint() as ck:
            ck.add(self).save(path)

    @classmethod
    def load(cls, path):
        """A new experiment from a checkpoint that save() (or granjet-jet)
        wrote: it goes on to the same bits as the run without interruption.
        Other handles the file holds (granjet-jet's VTK series) are skipped."""
        imp = cls()
        try:
            with Checkpoint(partial=1) as ck:
                ck.add(imp).load(path)
        except BaseException:
            imp.close()
            raise
        return imp

    grains = property(lambda self: self._lend("grains"), doc="the grains (lent)")
    jet = property(lambda self: self._lend("jet"), doc="the jet source (lent)")
    target = property(lambda self: self._lend("target"), doc="the target (lent)")
    boundary = property(lambda self: self._lend("boundary"), doc="the boundary rules (lent)")
    stepper = property(lambda self: self._lend("stepper"), doc="the stepper (lent)")
    cone = property(lambda self: self._lend("cone"), doc="the measurement's cone (lent)")
    field = property(lambda self: self._lend("field"), doc="the time-averaged fields (lent)")
    corr = property(lambda self: self._lend("corr"), doc="C(r) of the incoming jet (lent)")
    bhist = property(lambda self: self._lend("bhist"), doc="the b histogram (lent)")


HANDLE_CLASSES = (Grains, Target, Boundary, Stepper, Jet, Cone, Field, Corr, Bhist, Pb,
                  Dissipation, Euler, Fit, Vtk, Pvd, Checkpoint, File, Impact)
