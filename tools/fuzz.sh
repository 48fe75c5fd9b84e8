#!/usr/bin/env bash
# Builds the libFuzzer targets of tests/fuzz with clang (libFuzzer + ASan +
# UBSan, the library's objects instrumented for coverage) in their own build
# directory, and runs each for a fixed time or number of executions.
#
# usage: tools/fuzz.sh [--time SECONDS | --runs N] [--build-dir DIR] [TARGET...]
#   TARGET: checkpoint, params, impact (default: all)
#   --time 20      each target runs this many seconds (the default)
#   --runs N       each target runs N inputs instead
#   --build-dir D  default build-fuzz
# The corpus each run grows is D/corpus-TARGET (seeded from
# tests/fuzz/corpus/TARGET, which is read only); crashes land in
# D/artifacts/. Prints one line per target: executions, seconds, result.
# Exit status 1 if any target found a crash, leak, timeout or UB report.
set -euo pipefail
cd "$(dirname "$0")/.."

secs=20
runs=""
dir=build-fuzz
targets=()
while [ $# -gt 0 ]; do
  case "$1" in
    --time) secs="$2"; shift 2 ;;
    --runs) runs="$2"; shift 2 ;;
    --build-dir) dir="$2"; shift 2 ;;
    -h|--help) sed -n '2,16p' "$0"; exit 0 ;;
    checkpoint|params|impact) targets+=("$1"); shift ;;
    *) echo "fuzz.sh: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
[ ${#targets[@]} -gt 0 ] || targets=(checkpoint params impact)

cc=""
for c in clang-14 clang; do
  if command -v "$c" >/dev/null 2>&1; then cc="$c"; break; fi
done
if [ -z "$cc" ]; then
  echo "fuzz.sh: clang not found (tools/install-deps.sh clang libclang-rt-14-dev)" >&2
  exit 2
fi

if [ ! -f "$dir/build.ninja" ]; then
  # Static objects (the targets link them), tests and examples off: only the
  # library and the fuzzers are built.
  CC="$cc" meson setup "$dir" -Dfuzz=true -Dtests=false -Dwerror=true \
    -Ddefault_library=static -Db_sanitize=address,undefined -Db_lundef=false \
    -Dc_args="-fsanitize=fuzzer-no-link -fno-sanitize-recover=all" >/dev/null
fi
meson compile -C "$dir" $(printf 'tests/fuzz/fuzz_%s ' "${targets[@]}") >/dev/null

mkdir -p "$dir/artifacts"
status=0
for t in "${targets[@]}"; do
  corpus="$dir/corpus-$t"
  mkdir -p "$corpus"
  if [ -n "$runs" ]; then limit=(-runs="$runs"); else limit=(-max_total_time="$secs"); fi
  log="$dir/fuzz-$t.log"
  start=$(date +%s%N)
  set +e
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 \
  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    "$dir/tests/fuzz/fuzz_$t" "${limit[@]}" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
      -artifact_prefix="$dir/artifacts/$t-" "$corpus" "tests/fuzz/corpus/$t" >"$log" 2>&1
  rc=$?
  set -e
  ms=$(( ($(date +%s%N) - start) / 1000000 ))
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  cov=$(sed -n 's/.*cov: \([0-9]*\).*/\1/p' "$log" | tail -1)
  result=ok
  if [ "$rc" -ne 0 ]; then
    result="FAILED (exit $rc, see $log and $dir/artifacts)"
    status=1
  fi
  printf 'fuzz %-10s %10s executions in %4d.%d s, coverage %s edges, corpus %s files: %s\n' \
    "$t" "${execs:-?}" $((ms / 1000)) $((ms % 1000 / 100)) "${cov:-?}" \
    "$(find "$corpus" -type f | wc -l)" "$result"
done
exit $status
