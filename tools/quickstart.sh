#!/usr/bin/env bash
# The README's first command: install what is missing, build into ./build,
# and run the main job on its default scene.
set -euo pipefail
cd "$(dirname "$0")/.."
tools/install-deps.sh
if [ -f build/build.ninja ]; then meson setup --reconfigure build >/dev/null; else meson setup build >/dev/null; fi
meson compile -C build >/dev/null
build/examples/granjet-jet --out results
