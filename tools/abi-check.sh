#!/usr/bin/env bash
# Checks the built libgranjet against the committed ABI baseline (doc/abi.md).
#
# Usage: tools/abi-check.sh [--build-dir DIR] [--update]
#
#   --build-dir DIR  the meson build directory to check (default: build-abi,
#                    set up here with --buildtype=debugoptimized -Dtests=false
#                    when missing). It must build a shared library with debug
#                    information (-g: buildtype debug or debugoptimized, the
#                    project's default). The library target is brought up to
#                    date first (a no-op when it already is).
#   --update         rewrite the baseline from that build. Refused when the
#                    build breaks the baseline without a soname major bump.
#
# Two files make the baseline, both under abi/:
#   libgranjet.abi        libabigail's abidw dump of the exported functions and
#                         the types they reach, restricted to include/granjet
#   libgranjet.constants  the value of every integer GJ_ constant of the public
#                         headers (enumerators and macros), which libabigail
#                         does not see: `NAME VALUE`, one a line
#
# The check fails (exit 1, with abidiff's report) when a public function or
# a type it reaches is removed or changed, or a GJ_ constant is removed or
# renumbered, unless the soname major grew; additions pass. Exit 2: usage or
# setup error. Environment: ABI_CHECK_JOBS (meson compile -j, default: meson's).
set -euo pipefail

die() { echo "abi-check: $*" >&2; exit 2; }

build=build-abi   # relative to the source root; --build-dir to the caller's directory
update=0
while [ $# -gt 0 ]; do
  case "$1" in
    --update) update=1 ;;
    --build-dir) [ $# -ge 2 ] || die "--build-dir needs a directory"; build=$2; shift ;;
    --build-dir=*) build=${1#--build-dir=} ;;
    -h|--help) sed -n '2,/^set -euo/{/^set -euo/d;s/^# \{0,1\}//;p}' "$0"; exit 0 ;;
    *) die "unknown argument '$1' (try --help)" ;;
  esac
  shift
done
[ -n "$build" ] || die "--build-dir needs a directory"
root=$(cd "$(dirname "$0")/.." && pwd)
if [ "$build" != build-abi ]; then
  case "$build" in /*) ;; *) build="$PWD/$build" ;; esac
  [ "$build" -ef "$root/${build##*/}" ] && build=${build##*/}   # shorter messages
fi
cd "$root"

baseline=abi/libgranjet.abi
baseline_constants=abi/libgranjet.constants
headers=include/granjet

for tool in abidw abidiff meson ninja readelf "${CC:-cc}"; do
  command -v "$tool" >/dev/null ||
    die "'$tool' not found (libabigail's tools: tools/install-deps.sh abigail-tools)"
done

# The same options for the baseline and for the build under test, so that
# both sides are filtered alike and the dump depends on the ABI only: no
# paths, no source locations, no parameter names, no DT_NEEDED (GSL is a
# private dependency), content-hashed type ids.
abidw_opts=(--headers-dir "$headers" --drop-private-types --exported-interfaces-only
  --no-corpus-path --no-comp-dir-path --no-show-locs --no-parameter-names
  --no-elf-needed --type-id-style hash)

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# 1. An up-to-date shared library with debug information.
if [ ! -f "$build/build.ninja" ]; then
  echo "abi-check: setting up $build (debugoptimized, library only)"
  meson setup "$build" --buildtype=debugoptimized -Dtests=false > "$tmp/log" 2>&1 ||
    { cat "$tmp/log" >&2; die "meson setup $build failed"; }
fi
# Regenerate first if meson.build changed: a new project version renames the
# library's file, and `meson compile granjet` resolves the name beforehand.
{ ninja -C "$build" build.ninja &&
  meson compile -C "$build" ${ABI_CHECK_JOBS:+-j "$ABI_CHECK_JOBS"} granjet; } > "$tmp/log" 2>&1 ||
  { cat "$tmp/log" >&2; die "building the library in $build failed"; }
lib="$build/lib/libgranjet.so"
[ -e "$lib" ] || die "$lib not found: the check needs a shared build (default_library=shared)"
sections=$(readelf -S --wide "$lib")
grep -q '\.debug_info' <<< "$sections" ||
  die "$lib has no debug information; use a build with -g (meson setup --buildtype=debugoptimized, or -Dc_args=-g)"

# 2. The ABI dump of the build. The translation units' paths depend on where
# the build directory sits; keep them relative to the source root.
abidw "${abidw_opts[@]}" --out-file "$tmp/raw.abi" "$lib" || die "abidw failed on $lib"
sed -E "s#(<abi-instr [^>]*path=')[^']*/(lib/[^']*')#\1\2#" "$tmp/raw.abi" > "$tmp/current.abi"
! grep -q "<abi-instr [^>]*path='[/.]" "$tmp/current.abi" ||
  die "a translation unit's path outside lib/ is left in the dump (the baseline would hold it)"
grep -q '<function-decl' "$tmp/current.abi" ||
  die "abidw found no function declarations in $lib (debug information unusable?)"

# 3. The integer GJ_ constants of the public headers, evaluated by the
# compiler. The version macros change with every release and are left out.
cpp_flags=(-std=c11 -I include -I "$build/include")
"${CC:-cc}" "${cpp_flags[@]}" -E -P "$headers/granjet.h" > "$tmp/pp.h" ||
  die "the public headers do not preprocess"
{
  tr '\n' ' ' < "$tmp/pp.h" | grep -oE 'enum[[:space:]]*[A-Za-z_0-9]*[[:space:]]*\{[^}]*\}' |
    sed -E 's/^[^{]*\{//; s/\}$//' | tr ',' '\n' | sed -E 's/=.*//; s/[[:space:]]//g' || true
  "${CC:-cc}" "${cpp_flags[@]}" -dM -E "$headers/granjet.h" | awk '$1 == "#define" {print $2}'
} | { grep -E '^GJ_[A-Z0-9_]+$' || true; } | { grep -vE '^GJ_(API|VERSION_[A-Z_]+)$' || true; } |
  LC_ALL=C sort -u > "$tmp/names"
[ -s "$tmp/names" ] || die "found no GJ_ constants in $headers (preprocessing failed?)"
{
  echo '#include <granjet/granjet.h>'
  echo '#include <stdio.h>'
  echo '/* Integer constants only: anything else is a compile error naming it. */'
  echo '#define SHOW(n) printf("%s %lld\n", #n, (long long)_Generic((n), int: (n), unsigned: (n), \'
  echo '    long: (n), unsigned long: (n), long long: (n), unsigned long long: (n)))'
  echo 'int main(void) {'
  sed 's/.*/    SHOW(&);/' "$tmp/names"
  echo '    return 0;'
  echo '}'
} > "$tmp/constants.c"
"${CC:-cc}" "${cpp_flags[@]}" "$tmp/constants.c" -o "$tmp/constants" ||
  die "a public GJ_ constant is not an integer constant (see the compiler's message above)"
"$tmp/constants" | LC_ALL=C sort > "$tmp/current.constants"

soname_of() { sed -n "1s/.*soname='\([^']*\)'.*/\1/p" "$1"; }
major_of() {
  local m=${1##*.so.}
  case "$m" in ''|*[!0-9]*) die "cannot read the soname major of '$1'";; esac
  echo "$m"
}
new_soname=$(soname_of "$tmp/current.abi")
new_major=$(major_of "$new_soname")

write_baseline() {
  mkdir -p abi
  cp "$tmp/current.abi" "$baseline"
  cp "$tmp/current.constants" "$baseline_constants"
  echo "abi-check: wrote $baseline ($(grep -c '<elf-symbol ' "$baseline") functions, $new_soname)" \
    "and $baseline_constants ($(wc -l < "$baseline_constants") constants)"
}

if [ ! -f "$baseline" ] || [ ! -f "$baseline_constants" ]; then
  [ "$update" -eq 1 ] || die "no baseline ($baseline, $baseline_constants); create it with: tools/abi-check.sh --update"
  write_baseline
  exit 0
fi

base_soname=$(soname_of "$baseline")
base_major=$(major_of "$base_soname")
[ "$new_major" -ge "$base_major" ] ||
  die "the build's soname $new_soname is older than the baseline's $base_soname"

# 4. Compare. abidiff exit bits: 1 error, 2 usage error, 4 ABI change,
# 8 incompatible change; --no-added-syms keeps additions out of it.
rc=0
abidiff --no-added-syms "$baseline" "$tmp/current.abi" > "$tmp/report" 2>&1 || rc=$?
if [ $((rc & 3)) -ne 0 ]; then
  cat "$tmp/report" >&2
  die "abidiff failed (exit $rc)"
fi
awk 'NR == FNR {old[$1] = $2; next} {new[$1] = $2}
     END {for (k in old)
            if (!(k in new)) print "  removed: " k " (was " old[k] ")"
            else if (old[k] != new[k]) print "  renumbered: " k " " old[k] " -> " new[k]}' \
  "$baseline_constants" "$tmp/current.constants" | LC_ALL=C sort > "$tmp/constants-report"
added_fns=$(( $(grep -c '<elf-symbol ' "$tmp/current.abi") - $(grep -c '<elf-symbol ' "$baseline") ))
added_constants=$(LC_ALL=C join -v 2 "$baseline_constants" "$tmp/current.constants" | wc -l)

if [ "$rc" -eq 0 ] && [ ! -s "$tmp/constants-report" ]; then
  if [ "$update" -eq 1 ]; then
    write_baseline
  elif [ "$new_major" -gt "$base_major" ]; then
    echo "abi-check: soname bumped ($base_soname -> $new_soname), no break; regenerate the baseline: tools/abi-check.sh --update"
  else
    echo "abi-check: OK: $lib ($new_soname) keeps the ABI of $baseline"
    if [ "$added_fns" -ne 0 ] || [ "$added_constants" -ne 0 ]; then
      echo "abi-check: $added_fns function(s), $added_constants constant(s) more than the baseline;" \
        "additions are compatible (refresh the baseline with: tools/abi-check.sh --update)"
    fi
  fi
  exit 0
fi

echo "abi-check: $lib ($new_soname) against $baseline ($base_soname):"
if [ "$rc" -ne 0 ]; then
  echo "--- abidiff --no-added-syms (exit $rc)"
  if [ "$new_major" -gt "$base_major" ] && [ "$(wc -l < "$tmp/report")" -gt 12 ]; then
    # A new soname and version node make every function look removed.
    head -n 12 "$tmp/report"
    echo "    ... ($(( $(wc -l < "$tmp/report") - 12 )) more lines)"
  else
    cat "$tmp/report"
  fi
fi
if [ -s "$tmp/constants-report" ]; then
  echo "--- GJ_ constants of the public headers against $baseline_constants"
  cat "$tmp/constants-report"
fi
if [ "$new_major" -gt "$base_major" ]; then
  if [ "$update" -eq 1 ]; then write_baseline; exit 0; fi
  echo "abi-check: the soname major was bumped ($base_soname -> $new_soname), so this break is allowed;"
  echo "abi-check: regenerate the baseline and commit it with the bump: tools/abi-check.sh --update"
  exit 0
fi
[ "$update" -eq 0 ] || echo "abi-check: --update refused: the baseline records breaks only with a soname bump." >&2
echo "abi-check: FAILED: the ABI changed incompatibly without a soname bump ($new_soname)." >&2
echo "abi-check: restore compatibility, or bump the major of project(version:) in meson.build" \
  "(and the version node in lib/granjet.map), then run: tools/abi-check.sh --update" >&2
exit 1
