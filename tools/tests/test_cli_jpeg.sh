#!/bin/sh
# End-to-end tests of JPEG in and out.
#   test_cli_jpeg.sh EPIRECT PNGTOOL jpeg|nojpeg
# With JPEG support: a warp written as JPEG reads back with the right size,
# channels and a PSNR floor against the PNG output; a synthetic pair
# converted to JPEG (by the tool itself) rectifies and matches; the format
# is chosen by signature, not name; 16-bit / alpha to JPEG, corrupt,
# truncated and fuzzed JPEGs are refused (exit 1, never a crash or, under
# ASan, a leak); the size limits hold exactly. Without it: JPEG in or out says "built without JPEG
# support". Both: an output extension the tool cannot write is refused
# before any work, leaving no file.
set -u
EPI=$1
PT=$2
MODE=$3
CLI_LIB_NAME=epirect-jpeg
. "$(dirname "$0")/cli_lib.sh"
ID=1,0,0,0,1,0,0,0,1

unsupported_ext() {
    for ext in bmp tif PNG.txt; do
        run 1 "$EPI" warp "$T/s/left.png" -H $ID -o "$T/out.$ext" && err_mentions "cannot write this file type" \
            && [ ! -e "$T/out.$ext" ] && ok "-o out.$ext refused, nothing written"
    done
    run 1 "$EPI" rotate "$T/s/left.png" --roll 2 --focal 500 -o "$T/noext" && err_mentions "noext" \
        && [ ! -e "$T/noext" ] && ok "rotate -o without extension refused"
    # Before any work: a missing input is not even opened.
    run 1 "$EPI" warp "$T/missing.png" -H $ID -o "$T/out.gif" && err_mentions "out.gif" \
        && ok "bad -o reported before the input is read"
    run 0 "$EPI" warp "$T/s/left.png" -H $ID -o "$T/upper.PNG" && ok "-o .PNG (any case) is a PNG"
}

roundtrip() {
    H=0.9,0.05,12.5,-0.04,0.92,8.25,0,0,1
    run 0 "$EPI" warp "$T/s/left.png" -H $H -o "$T/w.png" || return
    run 0 "$EPI" warp "$T/s/left.png" -H $H -o "$T/w.jpg" || return
    file_sig=$(od -An -tx1 -N3 "$T/w.jpg" | tr -d ' ')
    [ "$file_sig" = "ffd8ff" ] && ok "-o w.jpg writes a JPEG" || fail "w.jpg signature $file_sig"
    [ "$("$PT" info "$T/w.jpg")" = "$("$PT" info "$T/w.png")" ] \
        && ok "JPEG reads back with the PNG's size and channels ($("$PT" info "$T/w.jpg"))" \
        || fail "info: $("$PT" info "$T/w.jpg") vs $("$PT" info "$T/w.png")"
    # Measured 45.3 dB at quality 95 on this scene (4:2:0 chroma); floor 42.
    run 0 "$PT" psnr "$T/w.png" "$T/w.jpg" --min 42 && ok "PNG -> warp -> JPEG: $(cat "$T/out")"
    # Read back through the tool: JPEG in, PNG out.
    run 0 "$EPI" warp "$T/w.jpg" -H $ID -o "$T/w_back.png" && "$PT" same "$T/w.jpg" "$T/w_back.png" >/dev/null \
        && ok "JPEG in, PNG out: same pixels" || fail "JPEG -> PNG not lossless"
    run 0 "$EPI" warp "$T/w.png" -H $ID -o "$T/w.jpeg" && ok "-o .jpeg"
    # Gray stays gray.
    "$PT" gray "$T/s/left.png" "$T/g.png" && run 0 "$EPI" warp "$T/g.png" -H $ID -o "$T/g.JPG" \
        && [ "$("$PT" info "$T/g.JPG")" = "640 480 1 8" ] && ok "gray PNG -> gray JPEG (.JPG)" \
        || fail "gray JPEG: $("$PT" info "$T/g.JPG")"
    # The signature decides, not the name.
    cp "$T/w.jpg" "$T/named.png"
    run 0 "$EPI" warp "$T/named.png" -H $ID -o "$T/named_out.png" && "$PT" same "$T/w.jpg" "$T/named_out.png" >/dev/null \
        && ok "a JPEG named .png is read as JPEG"
}

jpeg_pair() {
    run 0 "$EPI" warp "$T/s/left.png" -H $ID -o "$T/left.jpg" || return
    run 0 "$EPI" warp "$T/s/right.png" -H $ID -o "$T/right.jpg" || return
    run 0 "$EPI" rectify "$T/left.jpg" "$T/right.jpg" --matches "$T/s/matches.txt" -o "$T/r" --json "$T/r.json" \
        && grep -q '"status": "ok"' "$T/r.json" && ok "rectify on a JPEG pair: status ok" \
        || fail "rectify on JPEG: $(head -c 300 "$T/r.json" 2>/dev/null)"
    run 0 "$PT" rowcheck "$T/r.json" "$T/s/matches.txt" "$T/s/truth.json" --max-true-rms 0.5 \
        && ok "JPEG pair rectified rows: $(head -1 "$T/out")"
    run 0 "$EPI" match "$T/left.jpg" "$T/right.jpg" -o "$T/m.txt" \
        && [ "$(grep -vc '^#' "$T/m.txt")" -ge 100 ] && ok "match on a JPEG pair: $(grep -vc '^#' "$T/m.txt") matches" \
        || fail "match on JPEG"
}

jpeg_refusals() {
    "$PT" gen "$T/g16.png" gray16 64 48 && run 1 "$EPI" warp "$T/g16.png" -H $ID -o "$T/g16.jpg" \
        && err_mentions "16-bit" && [ ! -e "$T/g16.jpg" ] && ok "16-bit to JPEG refused"
    "$PT" gen "$T/rgba.png" rgba8 64 48 && run 1 "$EPI" warp "$T/rgba.png" -H $ID -o "$T/rgba.jpg" \
        && err_mentions "alpha" && [ ! -e "$T/rgba.jpg" ] && ok "RGBA to JPEG refused"
    size=$(wc -c <"$T/w.jpg")
    head -c $((size / 2)) "$T/w.jpg" >"$T/half.jpg"
    run 1 "$EPI" warp "$T/half.jpg" -H $ID -o "$T/x.png" && err_mentions "half.jpg" && err_mentions "JPEG" \
        && [ ! -e "$T/x.png" ] && ok "truncated JPEG refused: $(head -1 "$T/err")"
    head -c 300 "$T/w.jpg" >"$T/head.jpg"
    run 1 "$EPI" warp "$T/head.jpg" -H $ID -o "$T/x.png" && err_mentions "head.jpg" && ok "JPEG cut in the header refused"
    printf '\377\330\377' >"$T/sig.jpg"
    run 1 "$EPI" warp "$T/sig.jpg" -H $ID -o "$T/x.png" && err_mentions "sig.jpg" && ok "signature-only JPEG refused"
    # Corrupt: the entropy-coded data overwritten with a run of 0xFF 0x00 bytes
    # past the middle (the headers intact).
    python3 -S - "$T/w.jpg" "$T/bad.jpg" <<'PY' || { fail "python3 corrupt"; return; }
import sys
d = bytearray(open(sys.argv[1], 'rb').read())
m = len(d) // 2
d[m:m + 64] = bytes([0xFF, 0xC4]) * 32   # stray DHT markers in the scan
open(sys.argv[2], 'wb').write(d)
PY
    run 1 "$EPI" warp "$T/bad.jpg" -H $ID -o "$T/x.png" && err_mentions "bad.jpg" && ok "corrupt JPEG refused: $(head -1 "$T/err")"
    run 1 "$EPI" match "$T/half.jpg" "$T/left.jpg" -o "$T/mx.txt" && err_mentions "half.jpg" && ok "match: truncated JPEG refused"
    # Fuzzed: exit 0 or 1, never a crash.
    seed=1
    bad=0
    while [ $seed -le 24 ]; do
        "$PT" mutate "$T/w.jpg" "$T/fz.jpg" $seed
        "$EPI" warp "$T/fz.jpg" -H $ID -o "$T/fz.png" >/dev/null 2>&1
        rc=$?
        [ $rc -le 1 ] || { bad=1; fail "fuzz seed $seed: exit $rc"; }
        seed=$((seed + 1))
    done
    [ $bad -eq 0 ] && ok "24 fuzzed JPEGs: exit 0 or 1"
}

# The loader's limits exactly, as for PNG: 32768 on a side and 2^25 pixels
# load; one more column or row (the same JPEG with its frame header's size
# raised by one) is refused with the limit said, before any pixel.
jpeg_limits() {
    for sz in "32768 1 0" "1 32768 1" "8192 4096 1"; do
        set -- $sz
        run 0 "$PT" gen "$T/lim.png" gray8 "$1" "$2" && run 0 "$PT" gray "$T/lim.png" "$T/lim.jpg" || continue
        if run 0 "$PT" info "$T/lim.jpg" && grep -qx "$1 $2 1 8" "$T/out"; then
            ok "JPEG input ${1}x${2} (at the limit) read"
        else
            fail "JPEG input ${1}x${2} at the limit: $(cat "$T/out" "$T/err")"
        fi
        python3 - "$T/lim.jpg" "$T/over.jpg" "$3" <<'EOF' || { fail "no SOF in lim.jpg"; continue; }
import struct, sys
b = bytearray(open(sys.argv[1], "rb").read())
i = 2
while b[i] == 0xFF and b[i + 1] not in (0xC0, 0xC1, 0xC2):
    i += 2 + struct.unpack(">H", b[i + 2:i + 4])[0]
assert b[i] == 0xFF
h, w = struct.unpack(">HH", b[i + 5:i + 9])
if sys.argv[3] == "0": w += 1
else: h += 1
b[i + 5:i + 9] = struct.pack(">HH", h, w)
open(sys.argv[2], "wb").write(b)
EOF
        run 2 "$PT" info "$T/over.jpg" && err_mentions "too large (limit 32768 per side, 33554432 pixels)" \
            && ok "JPEG input one past the limit of ${1}x${2} refused"
    done
    rm -f "$T/lim.png" "$T/lim.jpg" "$T/over.jpg"
}

no_jpeg() {
    run 1 "$EPI" warp "$T/s/left.png" -H $ID -o "$T/x.jpg" && err_mentions "built without JPEG support" \
        && [ ! -e "$T/x.jpg" ] && ok "-o x.jpg: built without JPEG support"
    printf '\377\330\377\340garbage' >"$T/fake.jpg"
    run 1 "$EPI" warp "$T/fake.jpg" -H $ID -o "$T/x.png" && err_mentions "built without JPEG support" \
        && ok "JPEG input: built without JPEG support"
}

"$EPI" synth -o "$T/s" >/dev/null 2>&1 || { echo "FAIL: synth"; exit 1; }
unsupported_ext
if [ "$MODE" = jpeg ]; then
    roundtrip
    jpeg_pair
    jpeg_refusals
    jpeg_limits
else
    no_jpeg
fi
if [ "$FAILS" -ne 0 ]; then
    echo "$FAILS failure(s)"
    exit 1
fi
echo "all passed"
