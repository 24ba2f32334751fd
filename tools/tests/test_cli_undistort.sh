#!/bin/sh
# epirect undistort end to end: a lens-free calibration gives the input back
# bit for bit (identity map through the lens plan); a real lens runs, K_new
# is K without --alpha; two --calib files merge; bad input (a missing camera,
# a malformed file with its line, a bad --alpha) exits 1 and a lens that
# folds inside the output exits 2, nothing written either way.
# epirect rectify --calib on a synth pair with its true cameras (written as
# intrinsics.yml + extrinsics.yml): the true matches land on one row (1e-6
# px), the four images and the JSON (R1 R2 P1 P2 Q) are written; a missing
# key or --alpha without --calib is refused and writes nothing.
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

# rectify --calib: R = R1 R0^T, T = t1 from the synth truth (camera 0 at the origin)
grep '"R": \[\|"t": \[' "$T/s/truth.json" | sed 's/.*\[//; s/\].*//; s/,/ /g' >"$T/cams.txt"
awk 'NR==1{for(i=1;i<=9;i++)a[i]=$i} NR==3{for(i=1;i<=9;i++)b[i]=$i} NR==4{t1=$1;t2=$2;t3=$3}
END{printf "%%YAML:1.0\n---\nR: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [";
for(r=0;r<3;r++)for(c=0;c<3;c++){v=0;for(k=0;k<3;k++)v+=b[3*r+k+1]*a[3*c+k+1];printf "%s%.17g",(r+c?", ":" "),v}
printf " ]\nT: !!opencv-matrix\n   rows: 3\n   cols: 1\n   dt: d\n   data: [ %.17g, %.17g, %.17g ]\n",t1,t2,t3}' \
    "$T/cams.txt" >"$T/ext.yml"
K=$(grep -m1 '"K": \[' "$T/s/truth.json" | sed 's/.*\[//; s/\].*//')
printf '%%YAML:1.0\n---\nM1: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ %s ]\nD1: [ 0., 0., 0., 0., 0. ]\nM2: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ %s ]\nD2: [ 0., 0., 0., 0., 0. ]\n' "$K" "$K" >"$T/int.yml"
sed -n '/"true_matches"/,/\]\]/p' "$T/s/truth.json" | grep '^ *\[[0-9]' | sed 's/[][,]/ /g' >"$T/true.txt"
if run 0 "$EP" rectify "$T/s/left.png" "$T/s/right.png" --calib "$T/int.yml" --calib "$T/ext.yml" \
       --matches "$T/true.txt" -o "$T/rc" --json "$T/rc.json" &&
   [ -s "$T/rc/left.png" ] && [ -s "$T/rc/right.png" ] && [ -s "$T/rc/check.png" ] && [ -s "$T/rc/check_input.png" ] &&
   grep -q '"Q": \[' "$T/rc.json" && grep -q '"R2": \[' "$T/rc.json" &&
   awk '/"max":/{gsub(/[,]/,"");if($2+0<1e-6)ok=1} END{exit !ok}' "$T/rc.json"; then
    ok "rectify --calib: true matches on one row, four images, R1/R2/P1/P2/Q"
else
    fail "rectify --calib: $(head -c 400 "$T/rc.json" 2>/dev/null) $(head -c 300 "$T/err")"
fi
if run 1 "$EP" rectify "$T/s/left.png" "$T/s/right.png" --calib "$T/int.yml" -o "$T/rc2" && err_mentions "R" &&
   [ ! -e "$T/rc2" ]; then ok "rectify --calib without R T refused, nothing written"; fi
if run 1 "$EP" rectify "$T/s/left.png" "$T/s/right.png" --alpha 0.5 -o "$T/rc3" && err_mentions "--alpha"; then
    ok "--alpha without --calib refused"
fi

[ "$FAILS" -eq 0 ] || { echo "$FAILS failure(s)"; exit 1; }
echo "all passed"
