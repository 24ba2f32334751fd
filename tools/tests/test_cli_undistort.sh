#!/bin/sh
# epirect undistort end to end: a lens-free calibration gives the input back
# bit for bit (identity map through the lens plan); a real lens runs, K_new
# is K without --alpha; two --calib files merge; bad input (a missing camera,
# a malformed file with its line, a bad --alpha) exits 1 and a lens that
# folds inside the output exits 2, nothing written either way.
#   test_cli_undistort.sh EPIRECT PNGTOOL yaml|noyaml
set -u
EP=$1
PT=$2
MODE=$3
CLI_LIB_NAME=epirect-undistort
. "$(dirname "$0")/cli_lib.sh"
if [ "$MODE" != yaml ]; then echo "skip: built without libyaml"; exit 77; fi

run 0 "$EP" synth -o "$T/s" --size 320x240 --seed 3 || exit 1
cat >"$T/flat.yml" <<'E'
%YAML:1.0
---
M1: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 300., 0., 159.5, 0., 300., 119.5, 0., 0., 1. ]
D1: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ 0., 0., 0., 0., 0. ]
E
if run 0 "$EP" undistort "$T/s/left.png" --calib "$T/flat.yml" -o "$T/flat.png" &&
   run 0 "$PT" psnr "$T/s/left.png" "$T/flat.png" --min 990; then ok "no distortion: the input back exactly"; fi

cat >"$T/m.yml" <<'E'
%YAML:1.0
---
M1: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 300., 0., 159.5, 0., 301., 119.5, 0., 0., 1. ]
E
cat >"$T/d.yml" <<'E'
%YAML:1.0
---
D1: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ -0.28, 0.07, 0.0012, -0.0008, -0.01 ]
E
if run 0 "$EP" undistort "$T/s/left.png" --calib "$T/m.yml" --calib "$T/d.yml" --json "$T/u.json" -o "$T/u.png" &&
   grep -q '"K_new": \[300, 0, 159.5, 0, 301, 119.5, 0, 0, 1\]' "$T/u.json" &&
   grep -q '"distortion_model": "plumb_bob"' "$T/u.json" && [ -s "$T/u.png" ]; then
    ok "two files merge; K_new = K without --alpha"
else
    fail "undistort with two --calib files: $(head -c 300 "$T/u.json" 2>/dev/null)"
fi
if run 0 "$EP" undistort "$T/s/left.png" --calib "$T/m.yml" --calib "$T/d.yml" --alpha 1 --json - -o "$T/a.png" &&
   ! grep -q '"K_new": \[300, 0' "$T/out"; then ok "--alpha frames a new K"; fi

if run 1 "$EP" undistort "$T/s/left.png" --calib "$T/m.yml" --camera 2 -o "$T/no.png" && err_mentions "no M2" &&
   [ ! -e "$T/no.png" ]; then ok "missing camera 2 refused"; fi
printf '%%YAML:1.0\n---\nM1: [1, 2\n' >"$T/bad.yml"
if run 1 "$EP" undistort "$T/s/left.png" --calib "$T/bad.yml" -o "$T/no.png" && err_mentions "bad.yml:" &&
   [ ! -e "$T/no.png" ]; then ok "malformed file refused with its line"; fi
if run 1 "$EP" undistort "$T/s/left.png" --calib "$T/m.yml" --alpha 1.5 -o "$T/no.png" && err_mentions "--alpha"; then
    ok "bad --alpha refused"
fi
sed 's/-0.28, 0.07/-1.5, 0.0/' "$T/d.yml" >"$T/fold.yml"
sed 's/300., 0., 159.5, 0., 301./100., 0., 159.5, 0., 100./' "$T/m.yml" >"$T/wide.yml"
if run 2 "$EP" undistort "$T/s/left.png" --calib "$T/wide.yml" --calib "$T/fold.yml" -o "$T/no.png" &&
   err_mentions "lens_fold" && [ ! -e "$T/no.png" ]; then ok "a folding lens is a failed computation"; fi

[ "$FAILS" -eq 0 ] || { echo "$FAILS failure(s)"; exit 1; }
echo "all passed"
