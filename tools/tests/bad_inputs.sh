#!/bin/bash
# Bad inputs across the CLI's readers (PNG, JPEG, match files, calibration
# YAML), its argument checks and its output targets: each is made in a temp
# dir, the CLI run on it, and one Markdown table row printed:
#   | input | reader / call | exit | message (first line of stderr) |
# Fails if any run exits 0 or crashes (exit >= 128): every bad input must get
# exit 1 (bad input) or 2 (failed computation) and a message.
#   bad_inputs.sh EPIRECT
set -u
EPI=$1
T=$(mktemp -d "${TMPDIR:-/tmp}/epirect-bad.XXXXXX") || exit 1
trap 'rm -rf "$T"' EXIT
BAD=0
ID='1,0,0,0,1,0,0,0,1'

# row INPUT READER CMD...: run CMD, print a table row, count bad exits.
row() {
    local input=$1 reader=$2 rc msg
    shift 2
    (cd "$T" && "$@") >"$T/stdout" 2>"$T/stderr" </dev/null
    rc=$?
    msg=$(head -n 1 "$T/stderr" | sed "s|$T/||g; s/epirect-new-[0-9]*-/epirect-new-PID-/; s/|/\\\\|/g")
    [ -n "$msg" ] || msg="(none)"
    if [ "${KNOWN:-0}" = 1 ]; then
        echo "| $input | $reader | $rc | $msg (known, open: issue 13 finding 6) |"
        return
    fi
    echo "| $input | $reader | $rc | $msg |"
    if [ "$rc" -eq 0 ] || [ "$rc" -ge 128 ] || [ "$msg" = "(none)" ]; then
        BAD=$((BAD + 1))
    fi
}

"$EPI" synth -o "$T/syn" >/dev/null 2>&1 || { echo "synth failed" >&2; exit 1; }
L=$T/syn/left.png
R=$T/syn/right.png
M=$T/syn/matches.txt
good_matches() { grep -v '^#' "$M" | head -n 50; }
echo "| input | reader / call | exit | message (first line of stderr) |"
echo "|---|---|---|---|"

# PNG: read through `warp IN -H identity -o OUT.png`.
warp_in() { "$EPI" warp "$1" -H "$ID" -o "$T/w.png"; }
: >"$T/empty.png"
head -c 1000 "$L" >"$T/trunc.png"
echo "hello, not an image" >"$T/text.png"
mkdir "$T/dir.png"
cp "$L" "$T/crc.png"
# flip one byte of the IHDR CRC (bytes 29..32)
printf '\x00' | dd of="$T/crc.png" bs=1 seek=29 conv=notrunc 2>/dev/null
PYTHONPATH="$(dirname "$0")" python3 -S - "$T" <<'EOF'
import struct, sys
from pngmini import chunk, write
d = sys.argv[1]
def png(name, ihdr, rows, extra=b''):
    write(d + '/' + name, ihdr, rows, extra)
# palette of 2 entries, indices up to 200
png('palette.png', struct.pack('>IIBBBBB', 4, 4, 8, 3, 0, 0, 0),
    [bytes([0, 1, 200, 1])] * 4, chunk(b'PLTE', b'\x00\x00\x00\xff\xff\xff'))
# 0x0 image
png('zero.png', struct.pack('>IIBBBBB', 0, 0, 8, 0, 0, 0, 0), [])
# interlaced with an invalid interlace method
png('interl.png', struct.pack('>IIBBBBB', 4, 4, 8, 0, 0, 0, 7), [b'\0' * 4] * 4)
EOF
row "empty file" "PNG (warp)" warp_in "$T/empty.png"
row "PNG cut at 1000 bytes" "PNG (warp)" warp_in "$T/trunc.png"
row "text file named .png" "PNG (warp)" warp_in "$T/text.png"
row "directory as input" "PNG (warp)" warp_in "$T/dir.png"
row "wrong IHDR CRC" "PNG (warp)" warp_in "$T/crc.png"
row "palette index beyond PLTE" "PNG (warp)" warp_in "$T/palette.png"
row "0x0 IHDR" "PNG (warp)" warp_in "$T/zero.png"
row "interlace method 7" "PNG (warp)" warp_in "$T/interl.png"
row "missing file" "PNG (warp)" warp_in "$T/nonexistent.png"

# JPEG (when built with libjpeg): made from the synthetic pair by warp.
if "$EPI" warp "$L" -H "$ID" -o "$T/good.jpg" >/dev/null 2>&1; then
    head -c 2000 "$T/good.jpg" >"$T/trunc.jpg"
    printf '\xff\xd8\xff\xe0garbage after the SOI marker' >"$T/notjpeg.jpg"
    row "JPEG cut at 2000 bytes" "JPEG (warp)" warp_in "$T/trunc.jpg"
    row "SOI then garbage" "JPEG (warp)" warp_in "$T/notjpeg.jpg"
fi

# Match files: read by `fundamental --matches FILE`.
fund() { "$EPI" fundamental --matches "$1" --json "$T/f.json"; }
mfile() { { good_matches; printf '%s\n' "$2"; } >"$T/$1"; }
mfile nan.txt "1 2 nan 4"
mfile inf.txt "1 2 3 inf"
mfile big.txt "1e308 2 3 4"
mfile hex.txt "0x10 2 3 4"
mfile three.txt "1 2 3"
{ good_matches; head -c 4097 /dev/zero | tr '\0' 1; echo; } >"$T/long.txt"
{ good_matches; printf '1 2\0003 4\n'; } >"$T/nul.txt"
: >"$T/emptym.txt"
row "NaN coordinate" "match file (fundamental)" fund "$T/nan.txt"
row "inf coordinate" "match file (fundamental)" fund "$T/inf.txt"
row "1e308 coordinate" "match file (fundamental)" fund "$T/big.txt"
row "hex number 0x10" "match file (fundamental)" fund "$T/hex.txt"
row "3 columns" "match file (fundamental)" fund "$T/three.txt"
row "4097-char line" "match file (fundamental)" fund "$T/long.txt"
row "NUL byte in a line" "match file (fundamental)" fund "$T/nul.txt"
row "empty match file" "match file (fundamental)" fund "$T/emptym.txt"
row "point outside --size 64x48" "match file (rectify --size)" \
    "$EPI" rectify --matches "$M" --size 64x48 --json "$T/r.json"

# Calibration YAML: `rectify L R --calib FILE -o DIR`.
mat() { printf '%s: !!opencv-matrix\n   rows: %s\n   cols: %s\n   dt: d\n   data: [ %s ]\n' "$@"; }
calib() {
    echo '%YAML:1.0'; echo '---'
    mat M1 3 3 "500., 0., 320., 0., 500., 240., 0., 0., 1."
    mat D1 1 5 "0., 0., 0., 0., 0."
    mat M2 3 3 "500., 0., 320., 0., 500., 240., 0., 0., 1."
    mat D2 1 5 "0., 0., 0., 0., 0."
    mat R 3 3 "1., 0., 0., 0., 1., 0., 0., 0., 1."
}
{ calib; mat T 3 1 "-0.1, 0., 0."; } >"$T/good.yml"
calib >"$T/nokey.yml"
{ calib; mat T 3 1 "-0.1, 0., 0."; echo 'X: [ 1, 2'; } >"$T/malformed.yml"
{ calib; mat T 2 2 "-0.1, 0., 0., 0."; } >"$T/size.yml"
{ calib | sed 's/500\., 0\., 320/nan, 0., 320/'; mat T 3 1 "-0.1, 0., 0."; } >"$T/nanK.yml"
crect() { "$EPI" rectify "$L" "$R" --calib "$1" -o "$T/cout"; }
row "key T missing" "calibration YAML (rectify --calib)" crect "$T/nokey.yml"
row "unclosed flow sequence" "calibration YAML (rectify --calib)" crect "$T/malformed.yml"
row "T as 2x2 matrix" "calibration YAML (rectify --calib)" crect "$T/size.yml"
row "NaN focal in M1" "calibration YAML (rectify --calib)" crect "$T/nanK.yml"

# Arguments.
row "--size 0x0" "args (warp)" "$EPI" warp "$L" -H "$ID" --size 0x0 -o "$T/w.png"
row "--size 16384x16384" "args (warp)" "$EPI" warp "$L" -H "$ID" --size 16384x16384 -o "$T/w.png"
row "-H singular (rank 1)" "args (warp)" "$EPI" warp "$L" -H 1,1,0,1,1,0,0,0,1 -o "$T/w.png"
row "-H entries spanning 1e400" "args (warp)" "$EPI" warp "$L" -H 1e-200,0,0,0,1e-200,0,0,0,1e200 -o "$T/w.png"
row "-H with 8 numbers" "args (warp)" "$EPI" warp "$L" -H 1,0,0,0,1,0,0,0 -o "$T/w.png"
row "--focal -1" "args (rectify --size)" "$EPI" rectify --matches "$M" --size 640x480 --focal -1
row "unknown option --frobnicate" "args (fundamental)" "$EPI" fundamental --matches "$M" --frobnicate

# Output targets.
row "-o into a missing directory" "output (warp)" "$EPI" warp "$L" -H "$ID" -o "$T/no/such/dir/w.png"
mkdir "$T/jsondir"
row "--json to a directory" "output (fundamental)" "$EPI" fundamental --matches "$M" --json "$T/jsondir"

echo
if [ "$BAD" -ne 0 ]; then
    echo "FAIL: $BAD run(s) exited 0, crashed or said nothing" >&2
    exit 1
fi
