#!/usr/bin/env bash
# Runs a test binary in a comma-decimal locale (de_DE) compiled on the fly
# into a temporary LOCPATH, so the test needs no system locale setup.
set -euo pipefail
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
localedef -i de_DE -f UTF-8 "$tmp/de_DE.UTF-8" >/dev/null 2>&1 || true
[ -d "$tmp/de_DE.UTF-8" ] || { echo "localedef could not build de_DE.UTF-8 (package 'locales')"; exit 1; }
LOCPATH="$tmp" GJ_TEST_LOCALE=de_DE.UTF-8 "$@"
