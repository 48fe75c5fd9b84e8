"""Errors, array conversion and the handle base class."""
import ctypes
import os
import weakref
from ctypes import POINTER, byref, c_char_p, c_double, c_int, c_size_t

from . import _lib as L

lib, library_path = L.load()

if os.environ.get("GRANJET_NO_NUMPY"):  # force the pure-Python path (tests use it)
    np = None
else:
    try:
        import numpy as np
    except ImportError:  # numpy is optional: lists in, lists out
        np = None

HAVE_NUMPY = np is not None

# Status codes (common.h; frozen values).
OK = 0
ERR_NULL = -1
ERR_INVALID = -2
ERR_NOMEM = -3
ERR_SIZE = -4
ERR_UNKNOWN_PARAM = -5
ERR_STATE = -6
ERR_NUMERIC = -7
ERR_RANGE = -8
ERR_PARSE = -9
ERR_IO = -10

PARAM_KIND_NAMES = {0: "real", 1: "integer", 2: "choice"}


class Error(Exception):
    """A libgranjet call failed.

    code:     the gj_status (negative int)
    name:     its enumerator name from gj_status_name ("GJ_ERR_RANGE", ...)
    message:  the handle's last-error message (gj_<object>_errmsg)
    function: the C function that failed
    """

    def __init__(self, code, message, function=None):
        self.code = code
        n = lib.gj_status_name(code)
        self.name = n.decode() if n else "unknown status %d" % code
        self.message = message
        self.function = function
        text = "%s: %s (%s)" % (function, message, self.name) if function else \
            "%s (%s)" % (message, self.name)
        super().__init__(text)


class ClosedHandleError(ValueError):
    """The handle was closed (or never opened): it cannot be used."""


def strerror(code):
    return lib.gj_strerror(code).decode()


def status_name(code):
    n = lib.gj_status_name(code)
    return n.decode() if n else None


def version():
    return lib.gj_version_string().decode()


def version_number():
    return lib.gj_version_number()


# ---- arrays ----------------------------------------------------------------

class _In:
    """An input array as a C pointer: numpy float64 C-contiguous arrays are
    passed without copying; anything else is converted once."""
    __slots__ = ("keep", "ptr", "n")

    def __init__(self, seq, ctype=c_double, name="array"):
        if HAVE_NUMPY:
            dt = {c_double: np.float64, ctypes.c_uint64: np.uint64,
                  ctypes.c_uint32: np.uint32, c_int: np.intc}[ctype]
            a = seq if isinstance(seq, np.ndarray) and seq.dtype == dt and \
                seq.flags["C_CONTIGUOUS"] else np.ascontiguousarray(seq, dtype=dt)
            if a.ndim != 1:
                a = a.reshape(-1)  # a copy only if it was not contiguous
            self.keep = a
            self.n = a.size
            self.ptr = a.ctypes.data_as(POINTER(ctype))
        else:
            if isinstance(seq, ctypes.Array) and seq._type_ is ctype:
                a = seq
            else:
                vals = list(seq)
                a = (ctype * len(vals))(*vals)
            self.keep = a
            self.n = len(a)
            self.ptr = ctypes.cast(a, POINTER(ctype))


def _in(seq, ctype=c_double, name="array"):
    return None if seq is None else _In(seq, ctype, name)


def _same_length(name_arrays):
    n = None
    for name, a in name_arrays:
        if a is None:
            continue
        if n is None:
            n = a.n
        elif a.n != n:
            raise ValueError("%s has %d values, expected %d" % (name, a.n, n))
    return n if n is not None else 0


def _ptr(a):
    return None if a is None else a.ptr


class _Out:
    """An output array of n values: numpy when available, else a ctypes array."""
    __slots__ = ("keep", "ptr", "n")

    def __init__(self, n, ctype=c_double):
        self.n = n
        if HAVE_NUMPY:
            dt = {c_double: np.float64, ctypes.c_uint64: np.uint64,
                  ctypes.c_uint32: np.uint32}[ctype]
            self.keep = np.zeros(n, dtype=dt)
            self.ptr = self.keep.ctypes.data_as(POINTER(ctype))
        else:
            self.keep = (ctype * max(n, 1))()
            self.ptr = ctypes.cast(self.keep, POINTER(ctype))

    def value(self, count=None):
        n = self.n if count is None else count
        if HAVE_NUMPY:
            return self.keep[:n]
        return list(self.keep[:n])


# ---- handles ---------------------------------------------------------------

class Handle:
    """Base of every handle class: owns one gj_<module> handle.

    close() frees it (a second close is a no-op); so does leaving a `with`
    block and garbage collection. Any other call on a closed handle raises
    ClosedHandleError. Parameters by name: set(**kw), get(name), params(),
    param_info(name), set_text / get_text.
    """
    _module = None  # "grains", ...
    _owner = None   # for a handle lent by another (Impact.grains, ...): that one

    def __init__(self, **params):
        self._h = None
        m = self._module
        h = L.HANDLE[m]()
        st = getattr(lib, "gj_%s_create" % m)(byref(h))
        if st != OK or not h:
            raise Error(st, "cannot create a gj_%s handle: %s" % (m, strerror(st)),
                        "gj_%s_create" % m)
        self._h = h
        if params:
            self.set(**params)

    @classmethod
    def _borrow(cls, ptr, owner):
        """A wrapper of a handle that `owner` owns and frees: closing it only
        makes it unusable, and closing the owner closes it."""
        obj = cls.__new__(cls)
        obj._h = ptr
        obj._owner = owner
        obj._fresh()
        return obj

    def _fresh(self):
        """Sets the attributes a subclass keeps besides the handle (for
        _borrow, which does not call __init__)."""

    # -- lifetime
    @property
    def closed(self):
        return self._h is None

    def _handle(self):
        h = self._h
        if h is None:
            raise ClosedHandleError("%s handle is closed" % type(self).__name__)
        return h

    def _before_close(self):
        pass

    def close(self):
        """Frees the C handle. Safe to call more than once."""
        h = self._h
        if h is None:
            return
        try:
            self._before_close()
        finally:
            self._h = None
            destroy = getattr(lib, "gj_%s_destroy" % self._module, None) if lib else None
            if destroy is not None and self._owner is None:
                destroy(h)

    def __enter__(self):
        self._handle()
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    def __del__(self):
        try:
            self.close()
        except Exception:  # never raise from a finaliser (interpreter shutdown, ...)
            pass

    def __repr__(self):
        return "<granjet.%s %s%s>" % (type(self).__name__, "closed" if self.closed else "open",
                                      "" if self._owner is None else
                                      ", lent by its %s" % type(self._owner).__name__)

    # -- calling
    def _call(self, fname, *args):
        """Calls gj_<module>_<fname>(handle, *args); raises Error on failure."""
        h = self._handle()
        full = "gj_%s_%s" % (self._module, fname)
        st = getattr(lib, full)(h, *args)
        if st != OK:
            raise Error(st, self.errmsg(), full)
        return st

    def errmsg(self):
        """The handle's last error message."""
        m = getattr(lib, "gj_%s_errmsg" % self._module)(self._handle())
        return m.decode(errors="replace") if m else ""

    def _d(self, fname, *args):
        """A call with one trailing double output."""
        v = c_double()
        self._call(fname, *(args + (byref(v),)))
        return v.value

    def _size(self, fname, *args):
        v = c_size_t()
        self._call(fname, *(args + (byref(v),)))
        return v.value

    # -- parameters by name
    def set(self, **params):
        """Sets parameters by name: obj.set(mu=0.5, eps=0.9). A string value
        goes through set_text (choices by name, "inf", ...)."""
        for name, value in params.items():
            if isinstance(value, str):
                self.set_text(name, value)
            else:
                self._call("set", name.encode(), float(value))
        return self

    def get(self, name):
        """Reads a parameter by name (a choice as its index)."""
        return self._d("get", name.encode())

    def set_text(self, name, text):
        self._call("set_text", name.encode(), str(text).encode())
        return self

    def get_text(self, name):
        size = 64
        while True:
            buf = ctypes.create_string_buffer(size)
            st = getattr(lib, "gj_%s_get_text" % self._module)(self._handle(), name.encode(),
                                                               buf, size)
            if st == ERR_SIZE and size < 1 << 16:
                size *= 4  # the text did not fit: retry with a larger buffer
                continue
            if st != OK:
                raise Error(st, self.errmsg(), "gj_%s_get_text" % self._module)
            return buf.value.decode()

    def params(self):
        """Names of the handle's parameters, in the library's order."""
        n = self._size("param_count")
        out = []
        for i in range(n):
            s = c_char_p()
            self._call("param_name", i, byref(s))
            out.append(s.value.decode())
        return out

    def param_info(self, name):
        """A dict: kind, lo, hi, lo_open, hi_open, doc, choices (for a choice)."""
        b = name.encode()
        lo, hi = c_double(), c_double()
        self._call("param_bounds", b, byref(lo), byref(hi))
        kind, lo_open, hi_open = c_int(), c_int(), c_int()
        self._call("param_info", b, byref(kind), byref(lo_open), byref(hi_open))
        doc = c_char_p()
        self._call("param_doc", b, byref(doc))
        info = {"name": name, "kind": PARAM_KIND_NAMES.get(kind.value, kind.value),
                "lo": lo.value, "hi": hi.value, "lo_open": bool(lo_open.value),
                "hi_open": bool(hi_open.value), "doc": doc.value.decode() if doc.value else ""}
        if kind.value == 2:
            choices = []
            i = 0
            while True:
                c = c_char_p()
                st = getattr(lib, "gj_%s_param_choice" % self._module)(
                    self._handle(), b, i, byref(c))
                if st == ERR_RANGE:
                    break
                if st != OK:
                    raise Error(st, self.errmsg(), "gj_%s_param_choice" % self._module)
                choices.append(c.value.decode())
                i += 1
            info["choices"] = choices
        return info

    def param_dict(self):
        """{name: value} of every parameter."""
        return {n: self.get(n) for n in self.params()}


class _Users:
    """Steppers that borrow a target or boundary: detached when it is closed,
    so the C stepper never holds a freed pointer."""

    def __init__(self):
        self._set = weakref.WeakSet()

    def add(self, s):
        self._set.add(s)

    def discard(self, s):
        self._set.discard(s)

    def __iter__(self):
        return iter(list(self._set))
