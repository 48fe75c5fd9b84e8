#!/usr/bin/env bash
# Fails if the library defines an exported symbol without the gj_ prefix.
set -euo pipefail
lib=$1
case "$lib" in *.a) echo "static build: nothing exported dynamically"; exit 0;; esac
bad=$(nm -D --defined-only "$lib" | awk '$2 ~ /^[TDBRVWiu]$/ {print $3}' | sed 's/@.*//' | grep -v '^gj_' || true)
count=$(nm -D --defined-only "$lib" | awk '$2 ~ /^[TDBRVWiu]$/' | wc -l)
if [ -n "$bad" ]; then echo "exported without gj_ prefix:"; echo "$bad"; exit 1; fi
echo "$count exported symbols, all gj_"
