#!/usr/bin/env bash
# Checks our VTK files (.pvd, .vtp, .vti) in real ParaView: Debian 12's ParaView 5.11
# (python3-paraview), installed in a chroot because it conflicts with python3-vtk9, which
# the test suite needs on the host. As installed, every base64 and ascii file must open and
# read back bit for bit (binary ones cannot there, expat's reparse deferral); with the
# tools/expat_nodefer.c shim every file must. Slow and large (the first run installs ~3 GB),
# so it is not part of CI; doc/output.md, "Checked in ParaView", has the results.
#
# usage: tools/paraview-check.sh [BUILD_DIR]        (as root: debootstrap, chroot, mounts)
#   BUILD_DIR  a built tree (default: build); runs its examples/granjet-jet and its library
#   PVROOT     the chroot (default /var/tmp/granjet-pvroot), made on the first run, reused
#   RENDER=0   skip the pictures;  FIGURES=DIR  copy the pictures there (e.g. doc/figures)
# Exit status: 0 all checks passed, 1 a check failed, 2 cannot run.
set -euo pipefail
src=$(cd "$(dirname "$0")/.." && pwd)
build=$(cd "${1:-$src/build}" && pwd)
root=${PVROOT:-/var/tmp/granjet-pvroot}
die() { echo "paraview-check: $*" >&2; exit 2; }
[ "$(id -u)" = 0 ] || die "needs root (chroot)"
[ -x "$build/examples/granjet-jet" ] || die "no $build/examples/granjet-jet"

# The mounts live only while this script runs.
mounted=()
cleanup() { for ((k = ${#mounted[@]} - 1; k >= 0; k--)); do umount "${mounted[k]}" || true; done; }
trap cleanup EXIT
mount_in() { # SOURCE DIR-IN-ROOT MOUNT-OPTIONS...: unless mounted there already
    mountpoint -q "$root/$2" && return
    mount "${@:3}" "$1" "$root/$2"
    mounted+=("$root/$2")
}

# ---- The chroot: made once (debootstrap + apt), timed ------------------------------------
if [ ! -e "$root/.granjet-ready" ]; then
    [ ! -e "$root" ] || die "$root is incomplete: remove it and rerun"
    # The host's own Debian mirrors: on some machines the only network there is.
    uris() { grep -hv '^\s*#' /etc/apt/sources.list /etc/apt/sources.list.d/* 2>/dev/null |
             grep -oE 'https?://[^ ]+' | grep -E "/$1/?\$" | head -1 || true; }
    mirror=$(uris debian); mirror=${mirror:-http://deb.debian.org/debian}
    security=$(uris debian-security); security=${security:-http://deb.debian.org/debian-security}
    command -v debootstrap >/dev/null || apt-get install -y debootstrap
    t0=$(date +%s)
    debootstrap --variant=minbase bookworm "$root" "$mirror"
    t1=$(date +%s)
    # Security updates too: that is the ParaView a Debian 12 user has.
    { echo "deb $mirror bookworm main"; echo "deb $mirror bookworm-updates main"
      echo "deb $security bookworm-security main"; } >"$root/etc/apt/sources.list"
    cp /etc/resolv.conf "$root/etc/resolv.conf"
    mount_in proc proc -t proc; mount_in sys sys -t sysfs; mount_in /dev dev --bind
    # xvfb: Debian's ParaView renders only through GLX, offscreen or not; mesa: llvmpipe.
    chroot "$root" env DEBIAN_FRONTEND=noninteractive sh -c 'apt-get update -q &&
        apt-get install -y -q --no-install-recommends python3-paraview xvfb xauth libgl1-mesa-dri'
    t2=$(date +%s)
    size=$(du -sxh "$root" | cut -f1)
    echo "debootstrap $((t1 - t0)) s, apt-get install $((t2 - t1)) s, $size" >"$root/.granjet-ready"
fi
echo "chroot $root: $(cat "$root/.granjet-ready")"
mount_in proc proc -t proc; mount_in sys sys -t sysfs; mount_in /dev dev --bind
chroot "$root" sh -c 'pvpython --version; dpkg-query -W paraview libexpat1' 2>/dev/null |
    sed 's/^/  /'

# ---- The files, made by the library on the host ------------------------------------------
work=$root/tmp/granjet-pv
rm -rf "$work" && mkdir -p "$work/twin"
cc -O2 -shared -fPIC -o "$work/expat_nodefer.so" "$src/tools/expat_nodefer.c" -ldl
cp "$src/tools/paraview_check.py" "$work/"
# A small jet (D_j = 20 grain diameters, ~2700 grains, ~5 s) that reaches a steady state,
# so that fields.vti is written too, in binary (appended raw); and the same run with base64
# VTK files (the default since 2026-12-20), the encoding this ParaView opens as installed.
"$build/examples/granjet-jet" --dj 20 --vtk-every 200 --vtk-encoding binary --quiet \
    --out "$work/jet" >"$work/jet.txt"
"$build/examples/granjet-jet" --dj 20 --vtk-every 200 --vtk-encoding base64 --quiet \
    --out "$work/jet64" >"$work/jet64.txt"
# The same grains and field in the three encodings (ascii and base64 open in ParaView as
# installed).
GRANJET_LIBRARY=$build/lib/libgranjet.so PYTHONPATH=$src/python \
    /usr/bin/python3 - "$work/twin" <<'EOF'
import json, random, sys, granjet
rnd, n = random.Random(7), 500
g = granjet.Grains()
g.add([rnd.uniform(-20, 20) for _ in range(n)], [rnd.uniform(0, 40) for _ in range(n)],
      [rnd.uniform(0.8, 1.2) for _ in range(n)], vx=[rnd.gauss(0, 1) for _ in range(n)],
      vy=[rnd.gauss(-1, 1) for _ in range(n)], w=[rnd.gauss(0, 1) for _ in range(n)])
for i in range(0, n, 9):
    g.freeze(i)
f = granjet.Field(x_min=-24, x_max=24, nx=12, y_min=-4, y_max=44, ny=12)
f.accumulate(g)
for enc in ("binary", "ascii", "base64"):
    g.write_vtp("%s/grains_%s.vtp" % (sys.argv[1], enc), encoding=enc)
    f.write_vti("%s/field_%s.vti" % (sys.argv[1], enc), encoding=enc)
# What the library holds, for ParaView's numbers to be compared with (JSON floats are exact).
ref = {k: list(g.get_column(k)) for k in ("x", "y", "r", "vx", "vy", "w", "m")}
ref.update(id=[int(i) for i in g.ids()], flags=[int(i) for i in g.flags()],
           field={k: list(f.result(k).ravel()) for k in
                  ("vx", "vy", "speed_l1", "grain_speed_l1", "phi", "samples")})
json.dump(ref, open(sys.argv[1] + "/reference.json", "w"), default=float)
EOF

# ---- ParaView ---------------------------------------------------------------------------
# 1. As installed (no preload): Debian's current expat breaks every appended-raw file in
#    ParaView 5.11; --stock reports those as not opened and checks the base64 and ascii
#    files in full (and renders the base64 run).
# 2. With expat's reparse deferral turned off (tools/expat_nodefer.c): everything, bit for bit.
status=0
render=; [ "${RENDER:-1}" = 0 ] || render=--render
# xvfb-run -a takes the first display without a lock file in the chroot's /tmp, from -n on
# (not 99: X's abstract sockets are shared with the host); the preload only for pvpython.
pv() { # NAME PRELOAD ARGS...: one pvpython run, its output in $work/NAME.txt, .err
    local name=$1 preload=$2
    shift 2
    chroot "$root" xvfb-run -a -n $((100 + RANDOM % 500)) -e /tmp/granjet-pv/xvfb.err \
        -s "-screen 0 1600x1200x24" env ${preload:+LD_PRELOAD=$preload} \
        pvpython /tmp/granjet-pv/paraview_check.py /tmp/granjet-pv "$@" $render \
        >"$work/$name.txt" 2>"$work/$name.err"
}
# In 2 of 18 runs here ParaView found no X server at its first render ("bad X server
# connection"): not a fault of the files, so that one case is retried once.
pv_retry() {
    local rc=0
    pv "$@" || rc=$?
    if [ "$rc" != 0 ] && grep -q 'bad X server connection' "$work/$1.err"; then
        echo "ParaView found no X server (Xvfb flake): once more"
        rc=0; pv "$@" || rc=$?
    fi
    return "$rc"
}
# xvfb-run signals its Xvfb but does not wait: wait for its lock file to go.
wait_xvfb() {
    for _ in 1 2 3 4 5 6 7 8 9 10; do
        compgen -G "$root/tmp/.X*-lock" >/dev/null || break
        sleep 0.5
    done
}
t0=$(date +%s.%N)
pv_retry stock "" --stock || status=1
wait_xvfb
t1=$(date +%s.%N)
pv_retry nodefer /tmp/granjet-pv/expat_nodefer.so || status=1
t2=$(date +%s.%N)
wait_xvfb
for run in stock nodefer; do
    n_ok=$(grep -c '^ok' "$work/$run.txt" || true)
    n_err=$(grep -c 'ERR|' "$work/$run.err" || true)
    n_warn=$(grep -c 'WARN|' "$work/$run.err" || true)
    echo "== ParaView, $run: $n_ok checks ok; stderr: $n_err ERR, $n_warn WARN lines"
    grep -E '^(FAIL|PASS|OPENED)' "$work/$run.txt" | sed 's/^/  /' || true
    { grep '^NOT OPENED by' "$work/$run.txt"; grep '^NOT OPENED:' "$work/$run.txt" | head -2; } |
        sed 's/^/  /' || true
    grep -m1 'ERR|' "$work/$run.err" | sed 's/^/  first ERR: /' || true
done
# The files are good only if ParaView reads them without complaint once expat is tamed.
if grep -q -E 'ERR\||WARN\|' "$work/nodefer.err"; then
    echo "unexpected ParaView messages, see $work/nodefer.err"
    status=1
fi
# As installed, the only complaints allowed are the raw files' parse errors.
if grep -E 'ERR\||WARN\|' "$work/stock.err" |
   grep -v -E 'Error parsing XML in stream|Error parsing input file|ReadXMLInformation|returned failure for request' |
   grep -q .; then
    echo "unexpected ParaView messages as installed (not the raw files' parse errors), see $work/stock.err"
    status=1
fi
awk -v a="$t0" -v b="$t1" -v c="$t2" -v r="${render:+ (both rendering)}" \
    'BEGIN { printf "pvpython: %.1f s as installed, %.1f s with the shim%s\n", b - a, c - b, r }'
if [ -n "$render" ] && [ -n "${FIGURES:-}" ]; then
    cp "$work"/paraview_snapshot.png "$work"/paraview_fields.png "$FIGURES"/
fi
echo "logs and files in $work"
[ "$status" = 0 ] && echo "paraview-check: PASS" || echo "paraview-check: FAIL"
exit "$status"
