#!/bin/sh
# Makes every paper figure (tools/figures/fig*.py) one after the other (one
# simulation at a time), passing its arguments to each script:
#   tools/figures/all.sh                      # reduced scale, into doc/figures
#   tools/figures/all.sh --quick --out /tmp/f # seconds, a smoke test (not physics)
#   tools/figures/all.sh --replot             # redraw from the figures' JSON
# Prints each script's wall time. Jet runs are cached (BUILD/figures-cache),
# and a run shared by two figures is made once.
set -eu
here=$(dirname "$0")
py=/usr/bin/python3
[ -x "$py" ] || py=python3
for f in fig5_pb fig6_gamma fig2_cone fig3_deadzone fig7_friction fig8_corr fig9_size; do
  s=$(date +%s)
  "$py" "$here/$f.py" "$@"
  echo "== $f: $(( $(date +%s) - s )) s"
done
