#!/usr/bin/env bash
# Installs the Debian 12 packages libgranjet needs, only those missing.
# Usage: tools/install-deps.sh [extra-package ...]
# Extras that tools need: doxygen (the API reference), abigail-tools
# (tools/abi-check.sh), clang and libclang-rt-14-dev (tools/fuzz.sh: clang's
# libFuzzer and sanitizer runtimes); .ci/run asks for all four.
set -euo pipefail
pkgs=(meson ninja-build pkg-config gcc g++ libgsl-dev libcmocka-dev libcairo2-dev python3 python3-mpmath python3-numpy python3-matplotlib locales "$@")
# VTK's readers for the test of the .vtp/.vti/.pvd output (python-vtk-*; about 50 s and 58
# packages on a fresh machine). python3-paraview provides the same vtkmodules and conflicts
# with python3-vtk9: where it is installed, it is used and kept.
dpkg-query -W -f='${Status}' python3-paraview 2>/dev/null | grep -q "install ok installed" ||
  pkgs+=(python3-vtk9)
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0
echo "installing: ${missing[*]}"
sudo=""
[ "$(id -u)" -eq 0 ] || sudo="sudo"
$sudo apt-get update -qq
DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
