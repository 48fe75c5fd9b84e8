#!/usr/bin/env bash
# Installs the build into a temporary prefix, then builds and runs a C and a
# C++ consumer using only `pkg-config --cflags --libs granjet`.
set -euo pipefail
build=$1
src=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
prefix="$tmp/prefix"
meson install -C "$build" --no-rebuild --quiet --destdir "$tmp/dest" >/dev/null
# The .pc file records the configured prefix; point it at the staged copy.
configured_prefix=$(meson introspect "$build" --buildoptions | /usr/bin/python3 -c \
  'import json,sys; print([o["value"] for o in json.load(sys.stdin) if o["name"]=="prefix"][0])')
mv "$tmp/dest$configured_prefix" "$prefix"
pcdir=$(dirname "$(find "$prefix" -name granjet.pc | head -1)")
export PKG_CONFIG_PATH="$pcdir"
pc="pkg-config --define-variable=prefix=$prefix"
[ -f "$prefix/include/granjet/granjet.h" ] || { echo "granjet.h not installed under include/granjet"; exit 1; }
[ -f "$prefix/include/granjet/version.h" ] || { echo "version.h not installed"; exit 1; }
if grep -rl 'gsl/' "$prefix/include/granjet" >/dev/null; then echo "a public header includes GSL"; exit 1; fi
cc -std=c11 -Wall -Wextra -Wpedantic -Werror "$src/consumer.c" -o "$tmp/c_consumer" $($pc --cflags --libs granjet)
c++ -std=c++11 -Wall -Wextra -Wpedantic -Werror "$src/consumer.cpp" -o "$tmp/cpp_consumer" $($pc --cflags --libs granjet)
# the experiment's example, as a user builds it against the installed library
cc -std=c11 -Wall -Wextra -Wpedantic -Werror "$src/../../../examples/impact.c" -o "$tmp/impact" $($pc --cflags --libs granjet)
libdir=$($pc --variable=libdir granjet)
LD_LIBRARY_PATH="$libdir" "$tmp/c_consumer"
impact_out=$(cd "$tmp" && LD_LIBRARY_PATH="$libdir" "$tmp/impact" "$tmp")
case "$impact_out" in
  "Psi0 = "*) [ -f "$tmp/results.json" ] || { echo "examples/impact.c wrote no results.json"; exit 1; } ;;
  *) echo "examples/impact.c, installed: $impact_out"; exit 1 ;;
esac
LD_LIBRARY_PATH="$libdir" "$tmp/cpp_consumer"
# The soname carries the ABI major.
dynamic=$(readelf -d "$libdir/libgranjet.so")
major=$($pc --modversion granjet | cut -d. -f1)
case "$dynamic" in
  *"SONAME"*"libgranjet.so.$major"*) ;;
  *) echo "soname does not carry the ABI major"; exit 1 ;;
esac
# The Python module, from its installed copy, loads the installed soname.
init=$(find "$prefix" -path '*/granjet/__init__.py' | head -1)
[ -n "$init" ] || { echo "the Python module was not installed"; exit 1; }
loaded=$(cd "$tmp" && env -u GRANJET_LIBRARY LD_LIBRARY_PATH="$libdir" \
  PYTHONPATH="$(dirname "$(dirname "$init")")" /usr/bin/python3 -c \
  'import granjet; print(granjet.library_path); print(granjet.version())')
# (no `| grep -q` under pipefail: grep quitting early can fail the pipe)
first=$(printf '%s\n' "$loaded" | head -n 1)
case "$first" in
  *libgranjet.so.[0-9]*) ;;
  *) echo "the installed module did not load the soname: $loaded"; exit 1 ;;
esac
case "$first" in
  "$libdir"/*|libgranjet.so.*) ;;
  *) echo "the installed module loaded a library outside the install: $loaded"; exit 1 ;;
esac
echo "Python module: $(echo "$loaded" | tr "\n" " ")"
echo "install + pkg-config consumers + Python module OK"
