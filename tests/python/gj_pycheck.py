"""Shared glue of the Python test scripts: checks that collect failures,
the exit codes meson reads (0 pass, 1 fail, 77 skip) and the group argument."""
import os
import sys

SKIP = 77
failures = []


def check(cond, what):
    """Records a failure (and prints it) unless cond holds."""
    if not cond:
        failures.append(what)
        print("FAIL:", what)


def done():
    """Exits 1 if any check failed, else 0."""
    if failures:
        print("%d check(s) failed" % len(failures))
        sys.exit(1)
    print("ok")
    sys.exit(0)


def group_and_library(usage):
    """argv[1] (the group) after checking that GRANJET_LIBRARY is set."""
    if len(sys.argv) < 2:
        sys.exit(usage)
    if not os.environ.get("GRANJET_LIBRARY"):
        sys.exit("GRANJET_LIBRARY is not set (the path of the built libgranjet.so)")
    return sys.argv[1]
