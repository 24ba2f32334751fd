#!/usr/bin/env bash
# The main job on generated data: build the tool (only the tool, quietly:
# the build's output goes to a log shown only if the build fails), render a
# synthetic stereo pair with known geometry (epirect synth), rectify it from
# its noisy matches (epirect rectify) and print the figures. Output in demo/
# (or $1); BUILD_DIR (default build/) is the build directory.
#   bash tools/demo.sh [OUT_DIR]
set -euo pipefail

src=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
out=${1:-$src/demo}
build=${BUILD_DIR:-$src/build}

log=$(mktemp "${TMPDIR:-/tmp}/epirect-demo-build.XXXXXX")
trap 'rm -f "$log"' EXIT
build_tool() {
    if [ ! -f "$build/build.ninja" ]; then
        meson setup "$build" "$src" -Dtool=enabled -Dtests=disabled || return
    fi
    ninja -C "$build" tools/epirect
}
echo "demo: building epirect in $build"
if ! build_tool >"$log" 2>&1; then
    cat "$log"
    echo "demo: the build failed (output above)" >&2
    exit 1
fi
epirect=$build/tools/epirect

rm -rf "$out"
mkdir -p "$out"
"$epirect" synth -o "$out/scene" --seed 1 --size 400x300 --rotation 10
"$epirect" rectify "$out/scene/left.png" "$out/scene/right.png" \
    --matches "$out/scene/matches.txt" -o "$out/rectified" --json "$out/rectified.json"
echo
echo "demo: scene in $out/scene (truth.json holds the true cameras)"
echo "demo: rectified pair in $out/rectified (check.png: rows through matched points)"
echo "demo: figures in $out/rectified.json"
