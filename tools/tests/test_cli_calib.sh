#!/bin/sh
# Tests of the calibration-file reader (tools/calib_io.c) through
# tools/tests/calibtool: OpenCV stereo_calib files written here (two files
# merging; the %YAML:1.0 first line; !!opencv-matrix; distortion_model:
# fisheye), malformed files refused with FILE:LINE, a seeded mutation fuzz,
# and, if /usr/bin/python3 has cv2, a file written by cv2.FileStorage.
# ROS camera_info pairs (the rig from R_i, P_i).
# Then `epirect synth --distortion/--fisheye`: its calib.yml reads back,
# and (with cv2) its true matches, undistorted by cv2, satisfy the truth's F.
#   test_cli_calib.sh CALIBTOOL yaml|noyaml EPIRECT
set -u
CT=$1
MODE=$2
EPI=$3
CLI_LIB_NAME=epirect-calib
. "$(dirname "$0")/cli_lib.sh"

cat >"$T/intrinsics.yml" <<'EOF'
%YAML:1.0
---
M1: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 7.0011234567890123e+02, 0., 3.1950000000000000e+02, 0.,
       7.0122e+02, 2.3950e+02, 0., 0., 1. ]
D1: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ -2.8e-01, 7.0e-02, 1.2e-03, -8.0e-04, -1.0e-02 ]
M2: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 6.9e+02, 0., 3.2e+02, 0., 6.91e+02, 2.4e+02, 0., 0., 1. ]
D2: !!opencv-matrix
   rows: 1
   cols: 8
   dt: d
   data: [ 0.3, -0.12, 0.0005, 0.0011, 0.02, 0.55, -0.09, 0.04 ]
EOF
cat >"$T/extrinsics.yml" <<'EOF'
%YAML:1.0
---
R: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 1., 0., 0., 0., 1., 0., 0., 0., 1. ]
T: !!opencv-matrix
   rows: 3
   cols: 1
   dt: d
   data: [ -1.2e-01, 1.0e-03, -2.0e-03 ]
R1: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 1., 0., 0., 0., 1., 0., 0., 0., 1. ]
Q: !!opencv-matrix
   rows: 4
   cols: 4
   dt: d
   data: [ 1., 0., 0., -320., 0., 1., 0., -240., 0., 0., 0., 700., 0., 0., 8.3, 0. ]
EOF

if [ "$MODE" = noyaml ]; then
    run 1 "$CT" print "$T/intrinsics.yml" && err_mentions "built without YAML support"
    [ "$FAILS" -eq 0 ] && { echo "all passed (no libyaml: refusal only)"; exit 0; }
    exit 1
fi

# 1. two files merge; every number exactly as written
if run 0 "$CT" print "$T/intrinsics.yml" "$T/extrinsics.yml"; then
    grep -qx "have 0x3f" "$T/out" || fail "merge: not all six keys: $(head -1 "$T/out")"
    grep -qx "M1 700.11234567890119 0 319.5 0 701.22000000000003 239.5 0 0 1" "$T/out" || fail "M1 values: $(grep ^M1 "$T/out")"
    grep -qx "model1 1" "$T/out" || fail "D1 with 5 coefficients is not plumb bob"
    grep -qx "D1 -0.28000000000000003 0.070000000000000007 0.0011999999999999999 -0.00080000000000000004 -0.01" "$T/out" || fail "D1 values: $(grep ^D1 "$T/out")"
    grep -qx "model2 2" "$T/out" || fail "D2 with 8 coefficients is not rational"
    grep -qx "T -0.12 0.001 -0.002" "$T/out" || fail "T values: $(grep ^T "$T/out")"
    ok "intrinsics.yml + extrinsics.yml merge"
fi

# 2. fisheye by distortion_model, 4 coefficients; plain sequences; camera_matrix alias; size
cat >"$T/fish.yml" <<'EOF'
%YAML:1.0
---
image_width: 1280
image_height: 720
distortion_model: fisheye
camera_matrix: [ 400., 0., 639.5, 0., 400., 359.5, 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 4
   cols: 1
   dt: d
   data: [ -0.013, 0.0021, -0.0005, 0.0001 ]
EOF
if run 0 "$CT" print "$T/fish.yml"; then
    grep -qx "model1 3" "$T/out" || fail "fisheye not told by distortion_model"
    grep -qx "size 1280 720" "$T/out" || fail "image size: $(cat "$T/out")"
    grep -qx "have 0x03" "$T/out" || fail "camera_matrix/distortion_coefficients as M1/D1"
    ok "fisheye by distortion_model"
fi
# 4 coefficients without the key: plumb bob k1 k2 p1 p2
sed '/distortion_model/d' "$T/fish.yml" >"$T/four.yml"
run 0 "$CT" print "$T/four.yml" && { grep -qx "model1 1" "$T/out" || fail "4 coefficients are plumb bob"; }

# 3. malformed files: FILE:LINE: message, never a crash
bad() {   # bad NAME LINE TEXT-IN-MESSAGE  (file content on stdin)
    cat >"$T/$1"
    if run 1 "$CT" print "$T/$1"; then
        err_mentions "$T/$1:$2:" && err_mentions "$3" && ok "refused $1 at line $2"
    fi
}
printf '%%YAML:1.0\n---\nM1: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 1, 2, 3 ]\n' | bad rows.yml 7 "rows x cols = 9 but data has 3"
printf '%%YAML:1.0\n---\nM1: [ 1, 0, 0, 0, 1, 0, 0, 0, 1 ]\nD1: [ 0.1, abc, 0, 0, 0 ]\n' | bad num.yml 4 "not a finite number"
printf '%%YAML:1.0\n---\nM1: [ 1, 0, 0\nD1: 3\n' | bad syntax.yml 4 "YAML error: did not find expected ','"
printf '%%YAML:1.0\n---\nM1: [ 1, 0, 0 ]\n  bad: 1\n' | bad indent.yml 4 "YAML error"
printf '%%YAML:1.0\n---\nM1: "abc\n' | bad quote.yml 4 "YAML error"
printf '%%YAML:1.0\n---\nM1: [ 1, 0, 0,\n  0, 1, 0\n  0, 0, 1 ]\n' | bad fold.yml 4 "not a finite number"
printf '%%YAML:1.0\n---\nD1: [ 0.1, 0.2, 0.3 ]\n' | bad ncoef.yml 3 "3 coefficients"
printf '%%YAML:1.0\n---\ndistortion_model: fisheye\nD1: [ 0.1, 0.2, 0.3, 0, 0 ]\n' | bad fishn.yml 4 "do not fit distortion_model"
printf '%%YAML:1.0\n---\ndistortion_model: kannala\n' | bad model.yml 3 "unknown model"
printf '%%YAML:1.0\n---\nM1: [ 1, 0, 0, 0, 1, 0, 0, 1, 1 ]\n' | bad notk.yml 3 "not a camera matrix"
printf '%%YAML:1.0\n---\nR: [ 1, 0, 0, 0, 1, 0, 0, 0 ]\n' | bad rsize.yml 3 "R (3x3 expected)"
printf '%%YAML:1.0\n---\nT: [ 1, 0, 1e999 ]\n' | bad inf.yml 3 "not a finite number"
printf '%%YAML:1.0\n---\n- a\n- b\n' | bad seq.yml 3 "top level must be a mapping"
printf '' | bad empty.yml 1 "no YAML document"
printf '%%YAML:1.0\n---\nM1: { rows: 3, cols: 3, data: 5 }\n' | bad data.yml 3 "data must be a sequence"
printf '%%YAML:1.0\n---\nD1: [ -5.0, 0, 0, 0, 0 ]\nM1: &a [1]\nx: *b\n' | bad alias.yml 5 "YAML error"
# a key in two files
if run 1 "$CT" print "$T/intrinsics.yml" "$T/intrinsics.yml"; then
    err_mentions "given twice" && err_mentions "intrinsics.yml:3:" && ok "a key in two files refused"
fi
run 1 "$CT" print "$T/missing.yml" && err_mentions "missing.yml: cannot open"
# binary junk
head -c 3000 /dev/urandom >"$T/junk.yml" 2>/dev/null || printf '\001\002\377' >"$T/junk.yml"
"$CT" print "$T/junk.yml" >/dev/null 2>"$T/err"
[ $? -le 1 ] || fail "junk.yml: crash"

# 4. seeded mutation fuzz: every refusal has a line number
for f in intrinsics.yml extrinsics.yml fish.yml; do
    if run 0 "$CT" fuzz 7 3000 "$T/$f"; then ok "fuzz $f: $(cat "$T/out")"; fi
done

# 5. a file written by OpenCV itself (skipped without cv2)
if /usr/bin/python3 -c 'import cv2' 2>/dev/null; then
    /usr/bin/python3 - "$T/cv.yml" <<'EOF'
import sys, cv2, numpy as np
fs = cv2.FileStorage(sys.argv[1], cv2.FILE_STORAGE_WRITE)
fs.write("M1", np.array([[712.345678901234, 0, 322.25], [0, 713.5, 241.125], [0, 0, 1]]))
fs.write("D1", np.array([[-0.2512345678901234, 0.0812, 0.00031, -0.00042, -0.0133]]))
fs.write("M2", np.array([[705.0, 0, 318.0], [0, 706.0, 238.0], [0, 0, 1]]))
fs.write("D2", np.array([[0.1, -0.2, 0.0, 0.0, 0.05, 0.3, -0.01, 0.02]]))
th = 0.05
fs.write("R", np.array([[np.cos(th), 0, np.sin(th)], [0, 1, 0], [-np.sin(th), 0, np.cos(th)]]))
fs.write("T", np.array([[-0.1199999999], [0.00123456789], [-0.0021]]))
fs.release()
EOF
    if run 0 "$CT" print "$T/cv.yml"; then
        if /usr/bin/python3 - "$T/cv.yml" "$T/out" <<'EOF'; then ok "cv2.FileStorage file read to the same numbers"; else fail "cv2.FileStorage file: values differ"; fi
import sys, cv2
fs = cv2.FileStorage(sys.argv[1], cv2.FILE_STORAGE_READ)
got = {}
for line in open(sys.argv[2]):
    w = line.split()
    if w[0] != "have":
        got[w[0]] = [float(x) for x in w[1:]]
for k in ["M1", "D1", "M2", "D2", "R", "T"]:
    want = fs.getNode(k).mat().flatten().tolist()
    assert got[k] == want, (k, got[k], want)
assert got["model1"] == [1] and got["model2"] == [2]
EOF
        head -1 "$T/cv.yml" | grep -qx '%YAML:1.0' || fail "cv2 did not write the %YAML:1.0 line"
    fi
else
    echo "skip: /usr/bin/python3 without cv2"
fi

# 6. synth through a lens: calib.yml, truth, refusals
for lens in "--distortion -0.25,0.06,0.001,-0.0005,0.01" "--fisheye 0.02,-0.01,0.003,0"; do
    rm -rf "$T/syn"
    # shellcheck disable=SC2086
    if run 0 "$EPI" synth -o "$T/syn" $lens --noise 0 --outliers 0 --count 200 --rotation 6 --size 320x240; then
        [ -f "$T/syn/calib.yml" ] || fail "synth $lens: no calib.yml"
        if run 0 "$CT" print "$T/syn/calib.yml"; then
            grep -qx "have 0x3f" "$T/out" || fail "synth $lens: calib.yml lacks keys"
        fi
        if /usr/bin/python3 -c 'import cv2' 2>/dev/null; then
            if /usr/bin/python3 - "$T/syn" <<'EOF'; then ok "synth $lens: true matches undistorted by cv2 fit F (and cv2 reads calib.yml)"; else fail "synth $lens: matches do not fit the truth through cv2"; fi
import json, sys, cv2, numpy as np
d = sys.argv[1]
t = json.load(open(d + "/truth.json"))
fs = cv2.FileStorage(d + "/calib.yml", cv2.FILE_STORAGE_READ)
M1, D1, M2, D2 = (fs.getNode(k).mat() for k in ("M1", "D1", "M2", "D2"))
assert not (t["lens"]["model"] == "fisheye" and D1.shape != (4, 1)), D1.shape
m = np.array(t["true_matches"], float)
fish = t["lens"]["model"] == "fisheye"
def und(p, M, D):
    p = np.ascontiguousarray(p).reshape(-1, 1, 2)   # cv2 misreads a strided slice
    if fish:
        return cv2.fisheye.undistortPoints(p, M, D, P=M, criteria=(3, 100, 1e-14)).reshape(-1, 2)
    return cv2.undistortPointsIter(p, M, D, None, M, (3, 100, 1e-14)).reshape(-1, 2)
p0 = und(m[:, 0:2], M1, D1)
p1 = und(m[:, 2:4], M2, D2)
F = np.array(t["F"]).reshape(3, 3)
h0 = np.hstack([p0, np.ones((len(p0), 1))]); h1 = np.hstack([p1, np.ones((len(p1), 1))])
l = h0 @ F.T
e = np.abs(np.sum(h1 * l, axis=1)) / np.hypot(l[:, 0], l[:, 1])
print("max epipolar distance after cv2 undistortion: %.3g px" % e.max())
assert e.max() < 0.01, e.max()
EOF
        fi
    fi
done
run 1 "$EPI" synth -o "$T/fold" --distortion -0.6,0,0,0,0 && err_mentions "folds back inside the image"
run 1 "$EPI" synth -o "$T/fold" --distortion -0.1,0,0 && err_mentions "5 finite numbers"
run 1 "$EPI" synth -o "$T/fold" --distortion -0.1,0,0,0,0 --fisheye 0,0,0,0 && err_mentions "one lens model only"
[ -e "$T/fold" ] && fail "a refused synth left an output directory"

# 7. ROS camera_info YAML, one file per camera: camera 1 then 2; the rig
# from rectification_matrix / projection_matrix (R = R2^T R1,
# T = R2^T (t2 - t1)), equal to the same rig as an OpenCV file.
ros_cam() {   # ros_cam NAME RECT(9) PROJ(12) MODEL COEFFS
    cat >"$T/$1" <<EOF
image_width: 320
image_height: 240
camera_name: $1
camera_matrix:
  rows: 3
  cols: 3
  data: [500, 0, 159.5, 0, 501, 119.5, 0, 0, 1]
distortion_model: $4
distortion_coefficients:
  rows: 1
  cols: $(echo "$5" | tr ',' '\n' | wc -l)
  data: [$5]
rectification_matrix:
  rows: 3
  cols: 3
  data: [$2]
projection_matrix:
  rows: 3
  cols: 4
  data: [$3]
EOF
}
ROT="0.99875026039496628, 0, 0.049979169270678331, 0, 1, 0, -0.049979169270678331, 0, 0.99875026039496628"
EYE="1, 0, 0, 0, 1, 0, 0, 0, 1"
ros_cam rosl.yaml "$ROT" "480, 0, 160, 0, 0, 480, 120, 0, 0, 0, 1, 0" plumb_bob "-0.1, 0.02, 0.001, 0, 0"
ros_cam rosr.yaml "$EYE" "480, 0, 160, -60, 0, 480, 120, 0, 0, 0, 1, 0" equidistant "0.01, -0.002, 0, 0"
cat >"$T/rosrig.yml" <<EOF
%YAML:1.0
---
distortion_model: plumb_bob
M1: [500, 0, 159.5, 0, 501, 119.5, 0, 0, 1]
D1: [-0.1, 0.02, 0.001, 0, 0]
M2: [500, 0, 159.5, 0, 501, 119.5, 0, 0, 1]
D2: [0, 0, 0, 0, 0]
R: [$ROT]
T: [-0.125, 0, 0]
EOF
if run 0 "$CT" print "$T/rosl.yaml" "$T/rosr.yaml"; then
    mv "$T/out" "$T/ros.out"
    grep -qx "have 0x3f" "$T/ros.out" || fail "ROS pair: not a whole rig: $(head -1 "$T/ros.out")"
    { grep -qx "model1 1" "$T/ros.out" && grep -qx "model2 3" "$T/ros.out"; } || fail "ROS pair: per-camera distortion_model not kept"
    grep -qx "T -0.125 0 0" "$T/ros.out" || fail "ROS pair: T = R2^T (t2 - t1) wrong: $(grep ^T "$T/ros.out")"
    if run 0 "$CT" print "$T/rosrig.yml"; then
        [ "$(grep '^R ' "$T/ros.out")" = "$(grep '^R ' "$T/out")" ] || fail "ROS pair: R = R2^T R1 differs from the OpenCV file's"
    fi
    ok "ROS camera_info pair: cameras 1, 2 and the rig from R_i, P_i"
fi
# the same rig both ways gives the same images (camera 2 without distortion)
ros_cam rosr0.yaml "$EYE" "480, 0, 160, -60, 0, 480, 120, 0, 0, 0, 1, 0" plumb_bob "0, 0, 0, 0, 0"
"$EPI" synth -o "$T/rosimg" --size 320x240 --count 50 >/dev/null 2>&1 || fail "synth for the ROS images"
if run 0 "$EPI" rectify "$T/rosimg/left.png" "$T/rosimg/right.png" --calib "$T/rosl.yaml" --calib "$T/rosr0.yaml" -o "$T/ros1" &&
   run 0 "$EPI" rectify "$T/rosimg/left.png" "$T/rosimg/right.png" --calib "$T/rosrig.yml" -o "$T/ros2"; then
    if cmp -s "$T/ros1/left.png" "$T/ros2/left.png" && cmp -s "$T/ros1/right.png" "$T/ros2/right.png"; then
        ok "rectify --calib with the ROS pair = with the same rig as an OpenCV file"
    else
        fail "rectify: the ROS pair and the OpenCV file give different images"
    fi
fi
run 0 "$EPI" undistort "$T/rosimg/right.png" --calib "$T/rosl.yaml" --calib "$T/rosr.yaml" --camera 2 -o "$T/rosu.png" &&
    ok "undistort --camera 2 from the ROS pair"
# with an explicit extrinsics file, its R and T are used
if run 0 "$CT" print "$T/rosl.yaml" "$T/rosr.yaml" "$T/extrinsics.yml"; then
    if grep -qx "T -0.12 0.001 -0.002" "$T/out"; then ok "ROS pair + extrinsics.yml: the file's R T"; else fail "ROS pair + extrinsics: $(grep ^T "$T/out")"; fi
fi
ros_cam rosz.yaml "$EYE" "480, 0, 160, 0, 0, 480, 120, 0, 0, 0, 1, 0" plumb_bob "0, 0, 0, 0, 0"
if run 1 "$CT" print "$T/rosl.yaml" "$T/rosz.yaml"; then
    err_mentions "rosz.yaml:18:" && err_mentions "no baseline" && ok "ROS pair without a baseline refused"
fi
ros_cam rosq.yaml "1, 0, 0, 0, 1, 0, 0, 0, 2" "480, 0, 160, 0, 0, 480, 120, 0, 0, 0, 1, 0" plumb_bob "0, 0, 0, 0, 0"
run 1 "$CT" print "$T/rosq.yaml" && err_mentions "rosq.yaml:14:" && err_mentions "rectification_matrix: not a rotation"
ros_cam rosp.yaml "$EYE" "480, 0, 160, 0, 0, 480, 120, 0, 0, 1, 1, 0" plumb_bob "0, 0, 0, 0, 0"
run 1 "$CT" print "$T/rosp.yaml" && err_mentions "rosp.yaml:18:" && err_mentions "projection_matrix: not of the form"
run 1 "$CT" print "$T/rosl.yaml" "$T/rosr.yaml" "$T/rosz.yaml" && err_mentions "a third one-camera file"
run 1 "$EPI" rectify "$T/rosimg/left.png" "$T/rosimg/right.png" --calib "$T/rosl.yaml" -o "$T/ros3" &&
    err_mentions "missing M2 D2 R T"

[ "$FAILS" -eq 0 ] && { echo "all passed"; exit 0; }
echo "$FAILS failed"
exit 1
