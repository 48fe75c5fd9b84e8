#!/bin/sh
# The committed fuzz seeds are what fuzz_make_corpus writes today: a copy of
# the corpus, rewritten, must equal the committed one byte for byte (a change
# of the checkpoint bytes, of a parameter table or of the library version
# must come with `build/tests/fuzz_make_corpus write tests/fuzz/corpus`).
# usage: corpus_current.sh FUZZ_MAKE_CORPUS CORPUS_DIR
set -eu
make_corpus=$1
corpus=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cp -r "$corpus" "$tmp/corpus"
"$make_corpus" write "$tmp/corpus" > "$tmp/log" 2>&1 || { cat "$tmp/log"; exit 1; }
if ! diff -r "$corpus" "$tmp/corpus" > "$tmp/diff"; then
  cat "$tmp/diff"
  echo "the committed seeds differ from what fuzz_make_corpus writes: run"
  echo "  build/tests/fuzz_make_corpus write tests/fuzz/corpus"
  exit 1
fi
echo "$(find "$corpus" -type f | wc -l) seeds, all as fuzz_make_corpus writes them"
