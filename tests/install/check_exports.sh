#!/usr/bin/env bash
# Fails if the library defines an exported symbol without the gj_ prefix.
set -euo pipefail
lib=$1
case "$lib" in *.a) echo "static build: nothing exported dynamically"; exit 0;; esac
bad=$(nm -D --defined-only "$lib" | awk '$2 ~ /^[TDBRVWiu]$/ {print $3}' | sed 's/@.*//' | grep -v '^gj_' || true)
count=$(nm -D --defined-only "$lib" | awk '$2 ~ /^[TDBRVWiu]$/' | wc -l)
if [ -n "$bad" ]; then echo "exported without gj_ prefix:"; echo "$bad"; exit 1; fi
echo "$count exported symbols, all gj_"

# No mutable globals: nothing of ours in .data or .bss (const tables with
# pointers live in .data.rel.ro, which is read-only after relocation). The
# three names below belong to the C runtime's start-up files.
mutable=$(objdump -t "$lib" | awk '$0 ~ / \.(data|bss)[ \t]/ {print $NF}' \
  | grep -v -x -e completed.0 -e __TMC_END__ -e __dso_handle || true)
if [ -n "$mutable" ]; then echo "mutable global state in the library:"; echo "$mutable"; exit 1; fi
echo "no mutable globals"
