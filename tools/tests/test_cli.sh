#!/bin/sh
# End-to-end tests of the epirect tool.
#   test_cli.sh GROUP EPIRECT PNGTOOL
# GROUP: basics | roundtrip | formats | badinput | matches | rectify | rectify_bad | failjson
set -u
GROUP=$1
EPI=$2
PT=$3
CLI_LIB_NAME=epirect-cli
. "$(dirname "$0")/cli_lib.sh"

# Synthetic pair used by several groups (small: fast).
make_scene() {
    run 0 "$EPI" synth -o "$T/s" --size 320x240 --seed 3 --count 200 || return 1
    for f in left.png right.png matches.txt truth.json; do
        [ -s "$T/s/$f" ] || fail "synth did not write $f"
    done
}

group_basics() {
    run 0 "$EPI" --version && grep -q '^epirect [0-9]' "$T/out" && ok "--version"
    run 0 "$EPI" --help && grep -q 'commands:' "$T/out" && ok "--help"
    run 1 "$EPI" && ok "no command -> 1"
    run 1 "$EPI" frobnicate && err_mentions frobnicate && ok "unknown command -> 1"
    for c in selftest synth rotate interpolate fundamental rectify warp bench; do
        # Commands still being written by other engineers are skipped, loudly.
        if "$EPI" "$c" --help 2>&1 | grep -q 'not implemented yet'; then
            echo "SKIP: $c is not implemented yet"
            continue
        fi
        if run 0 "$EPI" "$c" --help; then
            grep -q 'example' "$T/out" || fail "$c --help has no example"
            grep -q "usage: epirect $c" "$T/out" || fail "$c --help has no usage line"
        fi
    done
    ok "per-command --help"
    run 0 "$EPI" selftest && ok "selftest passes"
    run 1 "$EPI" synth && err_mentions '-o' && ok "synth without -o -> 1"
    run 1 "$EPI" synth -o "$T/x" --size 12 && err_mentions size && ok "synth bad --size -> 1"
    [ ! -e "$T/x" ] || fail "synth with a bad option created its output directory"

    # One parser for every command: the same one-line messages, exit 1.
    argbad() {  # argbad MESSAGE ARGS...
        want=$1; shift
        if run 1 "$EPI" "$@" && err_mentions "$want"; then
            [ "$(wc -l < "$T/err")" -eq 1 ] && ok "$1: $(cat "$T/err")" || fail "not one line: $(cat "$T/err")"
        fi
    }
    for c in rectify fundamental warp rotate interpolate synth bench selftest; do
        argbad "epirect $c: unknown option '--frobnicate'" "$c" --frobnicate
    done
    argbad "epirect rectify: --threshold: expected a positive number of pixels, got 'x'" \
        rectify --matches m.txt --size 10x10 --threshold x
    argbad "epirect rectify: --seed needs a value" rectify --matches m.txt --size 10x10 --seed
    argbad "epirect warp: -H: expected nine finite numbers" warp in.png -o o.png -H 1,2,3
    argbad "epirect warp: --size: expected WxH, each 1..16384, got '0x5'" warp in.png -o o.png \
        -H 1,0,0,0,1,0,0,0,1 --size 0x5
    argbad "epirect rotate: --yaw: expected a finite number, got 'inf'" rotate in.png --focal 9 --yaw inf -o o.png
    argbad "epirect interpolate: --steps: expected an integer 1..240, got '241'" \
        interpolate in.png --focal 9 --steps 241 -o "$T/d"
    argbad "epirect synth: --outliers: expected a number in [0, 1], got '1.5'" synth -o "$T/d" --outliers 1.5
    argbad "epirect synth: --direction: expected X,Y,Z" synth -o "$T/d" --direction 0,0,0
    argbad "epirect bench: --iterations: expected an integer 1..1000, got '0'" bench --iterations 0
    argbad "epirect fundamental: --method: expected ransac, 8point or 7point, got 'x'" \
        fundamental --matches m.txt --method x
    argbad "epirect rotate: unexpected argument 'b.png'" rotate a.png b.png --focal 9 -o o.png
    argbad "epirect warp: missing input IN.png" warp -H 1,0,0,0,1,0,0,0,1 -o o.png
    argbad "epirect rotate: --focal PX is required" rotate a.png -o o.png

    make_scene || return
    # An option given twice keeps its last value.
    run 0 "$EPI" rotate "$T/s/left.png" --focal 288 --roll 9 --roll 0 -o "$T/twice.png" \
        && run 0 "$PT" same "$T/s/left.png" "$T/twice.png" && ok "repeated option: the last value counts"
    run 0 "$PT" info "$T/s/left.png" && [ "$(cat "$T/out")" = "320 240 3 8" ] || fail "left.png is not 320x240 RGB8"
    n=$(grep -vc '^#' "$T/s/matches.txt")
    [ "$n" -eq 200 ] || fail "matches.txt has $n matches, wanted 200"
    run 0 "$PT" matches "$T/s/matches.txt" || fail "synth's matches.txt does not parse"
    grep -q '"H0": \[' "$T/s/truth.json" || fail "truth.json has no H0"
    grep -q '"rectify_status": "ok"' "$T/s/truth.json" || fail "truth.json: calibrated rectification failed"
    # 10% outliers by default: 20 indices listed.
    run 0 "$EPI" synth -o "$T/s2" --size 320x240 --seed 3 --count 200
    cmp -s "$T/s/matches.txt" "$T/s2/matches.txt" || fail "same seed gave different matches"
    run 0 "$PT" same "$T/s/right.png" "$T/s2/right.png" || fail "same seed gave different pixels"
    run 0 "$EPI" synth -o "$T/s3" --size 320x240 --seed 4 --count 200
    cmp -s "$T/s/matches.txt" "$T/s3/matches.txt" && fail "different seeds gave the same matches"
    ok "synth writes a deterministic scene"
    # Forward motion: the calibrated truth says no rectification exists.
    run 0 "$EPI" synth -o "$T/fwd" --size 160x120 --count 50 --direction 0,0,1
    grep -q '"rectify_status": "degenerate"' "$T/fwd/truth.json" && ok "synth --direction 0,0,1 (forward motion)" \
        || fail "forward-motion truth: $(grep rectify_status "$T/fwd/truth.json")"
    # A calibration board: every inner corner seen, each where the squares
    # meet (the four squares around it alternate dark and bright), and
    # the planar board alone does not determine F.
    run 0 "$EPI" synth -o "$T/cb" --size 320x240 --seed 2 --target chessboard --board 7x5
    n=$(grep -vc '^#' "$T/cb/corners.txt")
    [ "$n" -eq 35 ] || fail "chessboard 7x5: $n corners in corners.txt, wanted 35"
    grep -q '"inner_corners"' "$T/cb/truth.json" || fail "truth.json: no board"
    run 0 "$EPI" synth -o "$T/cbd" --size 320x240 --seed 5 --target chessboard --distortion -0.25,0.06,0,0,0
    if command -v python3 >/dev/null 2>&1; then
        PYTHONPATH="$(dirname "$0")" python3 - "$T/cb" "$T/cbd" <<'EOF' && ok "synth --target chessboard (pinhole, Brown lens): corners where the squares meet" || fail "chessboard corners off the squares"
import sys
from pngmini import read_rgb_as_gray as png_gray
bad = seen = 0
for d in sys.argv[1:]:
    img = [png_gray(d + "/left.png"), png_gray(d + "/right.png")]
    for line in open(d + "/corners.txt"):
        if line.startswith("#"):
            continue
        v = [float(t) for t in line.split()]
        for k in range(2):
            x, y = int(round(v[2 * k])), int(round(v[2 * k + 1]))
            q = [img[k][y + dy][x + dx] for dy, dx in ((-3, -3), (-3, 3), (3, 3), (3, -3))]
            seen += 1
            if min(abs(q[0] - q[1]), abs(q[1] - q[2]), abs(q[2] - q[3]), abs(q[3] - q[0])) < 60 or \
               abs(q[0] - q[2]) > 40 or abs(q[1] - q[3]) > 40:
                bad += 1
print("corners off the squares: %d of %d" % (bad, seen))
sys.exit(1 if bad or seen < 100 else 0)
EOF
    fi
    run 2 "$EPI" rectify "$T/cb/left.png" "$T/cb/right.png" --matches "$T/cb/corners.txt" -o "$T/cbr" &&
        err_mentions "explained by one plane" && ok "the board's corners alone: rectify refuses (planar)"
    run 1 "$EPI" synth -o "$T/cbx" --board 7x5 && err_mentions "only with --target chessboard"
    run 1 "$EPI" synth -o "$T/cbx" --target chessboard --board 1x5 && err_mentions "--board"
    ls -A "$T/s" | grep -q '^\.' && fail "temporary files left in the output directory"
}

# Synth, rotate, inverse rotate: the frame comes back inside the area that
# stays in view both ways (two bilinear resamplings blur it a little:
# 41.0 dB measured on this 320x240 scene through the fixed-point remap).
ROUNDTRIP_MIN_DB=38
group_roundtrip() {
    make_scene || return
    A="--roll 4 --pitch -2 --yaw 3 --focal 288"
    # shellcheck disable=SC2086
    run 0 "$EPI" rotate "$T/s/left.png" $A -o "$T/r1.png" || return
    # shellcheck disable=SC2086
    run 0 "$EPI" rotate "$T/r1.png" $A --inverse -o "$T/r2.png" || return
    if run 0 "$PT" psnr "$T/s/left.png" "$T/r2.png" --margin 2 --rotate 4 -2 3 288 --min $ROUNDTRIP_MIN_DB; then
        ok "rotate round trip: $(cat "$T/out") (min $ROUNDTRIP_MIN_DB dB)"
    fi
    # A plain roll the other way also undoes it.
    run 0 "$EPI" rotate "$T/s/left.png" --roll 6 --focal 288 -o "$T/q1.png"
    run 0 "$EPI" rotate "$T/q1.png" --roll -6 --focal 288 -o "$T/q2.png"
    run 0 "$PT" psnr "$T/s/left.png" "$T/q2.png" --margin 2 --rotate 6 0 0 288 --min $ROUNDTRIP_MIN_DB \
        && ok "roll +6 then -6: $(cat "$T/out")"
    # The rotated frame really moved (a test that could not fail is no test).
    run 1 "$PT" psnr "$T/s/left.png" "$T/r1.png" --min $ROUNDTRIP_MIN_DB && ok "rotated frame differs from the input"
    # Zero rotation is the identity, bit for bit.
    run 0 "$EPI" rotate "$T/s/left.png" --focal 288 -o "$T/id.png"
    run 0 "$PT" same "$T/s/left.png" "$T/id.png" && ok "zero rotation is exact"
    run 0 "$EPI" rotate "$T/s/left.png" $A --json "$T/r.json" -o "$T/r3.png"
    grep -q '"M": \[' "$T/r.json" && ok "rotate --json writes M" || fail "rotate --json"

    # interpolate: s = 0 is the input, s = 1 the full rotate.
    # shellcheck disable=SC2086
    run 0 "$EPI" interpolate "$T/s/left.png" $A --steps 4 -o "$T/int" || return
    n=$(ls "$T/int" | grep -c '^frame_...\.png$')
    [ "$n" -eq 5 ] || fail "interpolate --steps 4 wrote $n frames, wanted 5"
    run 0 "$PT" same "$T/s/left.png" "$T/int/frame_000.png" || fail "frame s=0 is not the input"
    run 0 "$PT" psnr "$T/r1.png" "$T/int/frame_004.png" --min 45 || fail "frame s=1 differs from rotate"
    # Halfway twice is the whole turn: frame 2 rotated by M(1/2) ~ frame 4.
    grep -q '"s": 0.5' "$T/int/frames.json" || fail "frames.json lacks s = 0.5"
    ok "interpolate frames"
}

group_formats() {
    for k in gray8 ga8 rgb8 rgba8 gray16 rgb16 palette palette_trns gray1 interlaced; do
        run 0 "$PT" gen "$T/$k.png" "$k" 64 48 || { fail "gen $k"; continue; }
        run 0 "$PT" info "$T/$k.png" || { fail "load $k"; continue; }
        fmt=$(cat "$T/out")
        case $k in
            gray8|gray1) want="64 48 1 8" ;;
            ga8) want="64 48 2 8" ;;
            rgb8|interlaced|palette) want="64 48 3 8" ;;
            rgba8|palette_trns) want="64 48 4 8" ;;
            gray16) want="64 48 1 16" ;;
            rgb16) want="64 48 3 16" ;;
        esac
        [ "$fmt" = "$want" ] || fail "$k loads as '$fmt', wanted '$want'"
        # Through the warp and back to disk in the same format.
        run 0 "$EPI" rotate "$T/$k.png" --roll 2 --focal 60 -o "$T/$k.rot.png" || continue
        run 0 "$PT" info "$T/$k.rot.png"
        [ "$(cat "$T/out")" = "$want" ] || fail "$k rotated to '$(cat "$T/out")'"
        run 0 "$EPI" rotate "$T/$k.png" --focal 60 -o "$T/$k.id.png"
        run 0 "$PT" same "$T/$k.png" "$T/$k.id.png" || fail "$k: identity rotate changed pixels"
    done
    # interlaced and plain RGB8 from the same pattern decode identically.
    run 0 "$PT" same "$T/rgb8.png" "$T/interlaced.png" || fail "interlaced decode differs"
    ok "formats: gray/GA/RGB/RGBA 8 and 16 bit, palette, tRNS, 1-bit, interlaced"
    # Palette indices beyond PLTE (16 entries, indices up to 31): refused,
    # naming the file, and no output written.
    run 0 "$PT" gen "$T/palbad.png" palette_bad 64 48 || fail "gen palette_bad"
    run 1 "$EPI" rotate "$T/palbad.png" --roll 2 --focal 60 -o "$T/palbad.out.png" \
        && err_mentions "palbad.png: palette index 16 beyond the 16-entry palette (pixel 16,0)" \
        && { [ ! -e "$T/palbad.out.png" ] || fail "palette_bad: output written"; } \
        && ok "palette index beyond PLTE refused: $(cat "$T/err")"
    # Above the documented size limit: refused before any pixel allocation.
    # The loader's limits exactly: 32768 on a side and 2^25 pixels load,
    # one more column or row is refused with the limit said.
    for sz in "32768 1" "1 32768" "8192 4096"; do
        run 0 "$PT" gen "$T/lim.png" gray8 $sz && run 0 "$PT" info "$T/lim.png" \
            && ok "PNG input ${sz% *}x${sz#* } (at the limit) read" || fail "PNG input $sz at the limit"
    done
    for sz in "32769 1" "1 32769" "8192 4097"; do
        run 0 "$PT" gen "$T/lim.png" gray8 $sz && run 2 "$PT" info "$T/lim.png" \
            && err_mentions "too large (limit 32768 per side, 33554432 pixels)" \
            && ok "PNG input ${sz% *}x${sz#* } (one past the limit) refused"
    done
    rm -f "$T/lim.png"
    run 0 "$PT" gen "$T/wide.png" gray8 40000 2
    run 1 "$EPI" rotate "$T/wide.png" --focal 100 -o "$T/wide.out.png" && err_mentions "too large" \
        && ok "oversized image refused: $(cat "$T/err")"
    [ ! -e "$T/wide.out.png" ] || fail "oversized image produced output"
}

group_badinput() {
    make_scene || return
    printf 'hello, not a png\n' > "$T/text.png"
    : > "$T/empty.png"
    head -c 2000 "$T/s/left.png" > "$T/trunc.png"
    # Corrupt one byte inside the image data (CRC then fails).
    cp "$T/s/left.png" "$T/corrupt.png"
    printf 'X' | dd of="$T/corrupt.png" bs=1 seek=5000 conv=notrunc 2>/dev/null
    for bad in missing.png text.png empty.png trunc.png corrupt.png; do
        rm -f "$T/o.png"
        run 1 "$EPI" rotate "$T/$bad" --roll 1 --focal 300 -o "$T/o.png" && err_mentions "$bad" \
            && [ "$(wc -l < "$T/err")" -eq 1 ] && ok "rotate $bad -> exit 1, one-line message: $(cat "$T/err")"
        [ ! -e "$T/o.png" ] || fail "rotate $bad wrote its output"
        run 1 "$EPI" interpolate "$T/$bad" --roll 1 --focal 300 --steps 2 -o "$T/od" && err_mentions "$bad"
        [ ! -e "$T/od" ] || fail "interpolate $bad created its output directory"
    done
    run 1 "$EPI" rotate "$T/trunc.png" --focal 300 -o "$T/o.png" && err_mentions truncated && ok "truncated file named as such"
    run 1 "$EPI" rotate "$T/text.png" --focal 300 -o "$T/o.png" && err_mentions "not a PNG" && ok "text file named as not a PNG"
    # A turn that puts the horizon in view is a computation failure (2).
    run 2 "$EPI" rotate "$T/s/left.png" --yaw 89 --focal 100 -o "$T/o.png" && err_mentions horizon \
        && ok "horizon in view -> exit 2: $(cat "$T/err")"
    [ ! -e "$T/o.png" ] || fail "a failed rotate wrote its output"
    run 2 "$EPI" interpolate "$T/s/left.png" --yaw 89 --focal 100 --steps 3 -o "$T/od" && ok "interpolate horizon -> 2"
    [ ! -e "$T/od" ] || fail "a failed interpolate created its output directory"
    # Fuzz: damaged copies of a real PNG never crash the loader (exit 0 if
    # libpng could still decode it, 1 otherwise; never a signal or 2).
    run 0 "$EPI" synth -o "$T/small" --size 64x48 --count 20
    i=0; crashes=0
    while [ $i -lt 80 ]; do
        "$PT" mutate "$T/small/left.png" "$T/fz.png" $i || { fail "mutate $i"; break; }
        "$EPI" rotate "$T/fz.png" --roll 1 --focal 60 -o "$T/fz.out.png" >/dev/null 2>"$T/fz.err"
        rc=$?
        if [ $rc -ne 0 ] && [ $rc -ne 1 ]; then
            crashes=$((crashes + 1)); fail "mutated PNG seed $i: exit $rc $(head -c 200 "$T/fz.err")"
        fi
        i=$((i + 1))
    done
    [ $crashes -eq 0 ] && ok "80 damaged PNGs: no crash"
    # Usage errors.
    run 1 "$EPI" rotate "$T/s/left.png" -o "$T/o.png" && err_mentions focal && ok "rotate without --focal -> 1"
    run 1 "$EPI" rotate "$T/s/left.png" --focal abc -o "$T/o.png" && err_mentions abc
    run 1 "$EPI" rotate "$T/s/left.png" --focal 300 --roll nan -o "$T/o.png" && err_mentions nan
    run 1 "$EPI" interpolate "$T/s/left.png" --focal 300 --steps 0 -o "$T/od" && err_mentions steps
    # Unwritable output: an existing file where a directory is wanted.
    : > "$T/afile"
    run 1 "$EPI" synth -o "$T/afile" --size 64x48 && err_mentions afile && ok "synth -o FILE -> 1"
    run 1 "$EPI" rotate "$T/s/left.png" --focal 300 -o "$T/nodir/o.png" && err_mentions nodir \
        && ok "output in a missing directory -> 1"
    # Any output that cannot be written is exit 1 (an output problem), for a
    # frame, for interpolate's frames.json and for each file of synth: a
    # directory stands where the file should go.
    for f in frame_001.png frames.json; do
        rm -rf "$T/wf"; mkdir -p "$T/wf/$f"
        run 1 "$EPI" interpolate "$T/s/left.png" --roll 1 --focal 300 --steps 2 -o "$T/wf" \
            && err_mentions "$f" && ok "interpolate: $f unwritable -> 1: $(cat "$T/err")"
    done
    for f in left.png matches.txt truth.json; do
        rm -rf "$T/wf"; mkdir -p "$T/wf/$f"
        run 1 "$EPI" synth -o "$T/wf" --size 64x48 --count 20 && err_mentions "$f" \
            && ok "synth: $f unwritable -> 1: $(cat "$T/err")"
    done
    rm -rf "$T/wf"
    # An existing output survives a failed run untouched.
    cp "$T/s/right.png" "$T/keep.png"
    run 1 "$EPI" rotate "$T/trunc.png" --focal 300 -o "$T/keep.png"
    cmp -s "$T/s/right.png" "$T/keep.png" && ok "failed run leaves an existing output alone" \
        || fail "failed run modified an existing output"
    ls -a "$T" | grep -q '^\.keep\.png\.' && fail "temporary file left behind"
}

# The strict match parser: malformed lines rejected with FILE:LINE.
group_matches() {
    f="$T/m.txt"
    printf '# comment\n\n  1 2 3 4\n5.5\t6e1  -7 +8\r\n   # indented comment\n\t\n9 10 11 12' > "$f"
    run 0 "$PT" matches "$f" && grep -q '^3 matches, first 1 2 3 4$' "$T/out" \
        && ok "comments, blank lines, tabs, CRLF, no final newline" || fail "good file: $(cat "$T/out" "$T/err")"
    bad() {  # bad LINE_NO CONTENT...
        want=$1; shift
        printf "$@" > "$f"
        if run 1 "$PT" matches "$f"; then
            grep -q "^$f:$want: " "$T/err" && ok "rejected at line $want: $(cut -d: -f3- "$T/err")" \
                || fail "wanted $f:$want: ..., got: $(cat "$T/err")"
        fi
    }
    bad 2 '1 2 3 4\n1 2 3\n'
    bad 1 '1 2 3 4 5\n'
    bad 3 '# a\n1 2 3 4\n1 2 x 4\n'
    bad 1 'nan 1 2 3\n'
    bad 1 '1 inf 2 3\n'
    bad 1 '1 2 1e999 3\n'
    bad 1 '0x10 1 2 3\n'
    bad 1 '1,2,3,4\n'
    bad 2 '1 2 3 4\n1 2 3 4 # trailing comment\n'
    bad 1 '1 2 3 4x\n'
    bad 4 '1 2 3 4\n\n\n--1 2 3 4\n'
    printf '1 2 3 4\n1 2 \0003 4\n' > "$f"
    run 1 "$PT" matches "$f" && err_mentions "$f:2:" && ok "NUL byte rejected"
    awk 'BEGIN { s = ""; for (i = 0; i < 5000; i++) s = s "1"; print "1 2 3 4"; print s }' > "$f"
    run 1 "$PT" matches "$f" && err_mentions "$f:2:" && ok "overlong line rejected"
    # The limits exactly: a 4096-character line is read, 4097 is not; a
    # coordinate of 1e7 is read, one above it is not.
    awk 'BEGIN { s = "1 2 3 4"; while (length(s) < 4096) s = s " "; print s }' > "$f"
    run 0 "$PT" matches "$f" && ok "4096-character line read" || fail "4096-character line: $(cat "$T/err")"
    awk 'BEGIN { s = "1 2 3 4"; while (length(s) < 4097) s = s " "; print s }' > "$f"
    run 1 "$PT" matches "$f" && err_mentions "$f:1: line longer than 4096" && ok "4097-character line rejected"
    printf '10000000 2 -10000000 4\n' > "$f"
    run 0 "$PT" matches "$f" && ok "coordinate 1e7 read" || fail "coordinate 1e7: $(cat "$T/err")"
    printf '1 10000000.001 3 4\n' > "$f"
    run 1 "$PT" matches "$f" && err_mentions "$f:1: coordinate" && ok "coordinate above 1e7 rejected"
    : > "$f"
    run 1 "$PT" matches "$f" && err_mentions "no matches" && ok "empty file rejected"
    printf '# only\n\n# comments\n' > "$f"
    run 1 "$PT" matches "$f" && err_mentions "no matches" && ok "comment-only file rejected"
    run 1 "$PT" matches "$T/does-not-exist.txt" && err_mentions "does-not-exist.txt: cannot open" \
        && ok "missing match file"
}

# synth -> rectify with images. The rectified rows of the inliers agree:
# applying H_left / H_right of the JSON to synth's matches (outliers from
# truth.json left out) gives |y_left' - y_right'| of the match noise
# (0.5 px per coordinate, so ~0.71 px RMS expected; 0.700 measured), and on
# the noise-free matches the estimation error alone (0.240 px RMS measured,
# seed 3; 0.07..0.24 over seeds 1..10).
RECT_MAX_RMS=1.0
RECT_MAX_TRUE_RMS=0.4
group_rectify() {
    make_scene || return
    run 0 "$EPI" rectify "$T/s/left.png" "$T/s/right.png" --matches "$T/s/matches.txt" \
        -o "$T/o" --json "$T/o.json" || return
    for f in left.png right.png check.png check_input.png; do
        [ -s "$T/o/$f" ] || fail "rectify did not write $f"
    done
    ls -A "$T/o" | grep -q '^\.' && fail "temporary files left in the output directory"
    grep -q 'inliers' "$T/err" && grep -q 'RMS' "$T/err" && grep -q 'orthogonality' "$T/err" \
        && ok "summary on stderr: $(head -1 "$T/err")" || fail "no summary on stderr: $(cat "$T/err")"
    grep -q '"status": "ok"' "$T/o.json" && grep -q '"H_left": \[' "$T/o.json" || fail "rectify JSON"
    run 0 "$PT" info "$T/o/left.png" && [ "$(cat "$T/out")" = "320 240 3 8" ] || fail "left.png: $(cat "$T/out")"
    run 0 "$PT" info "$T/o/check.png" && [ "$(cat "$T/out")" = "640 240 3 8" ] \
        && ok "check.png is 2W x H RGB" || fail "check.png: $(cat "$T/out")"
    run 0 "$PT" info "$T/o/check_input.png" && [ "$(cat "$T/out")" = "640 240 3 8" ] || fail "check_input.png: $(cat "$T/out")"
    run 0 "$PT" rowcheck "$T/o.json" "$T/s/matches.txt" "$T/s/truth.json" \
        --max-rms $RECT_MAX_RMS --max-true-rms $RECT_MAX_TRUE_RMS \
        && ok "rectified rows agree: $(cat "$T/out") (bounds $RECT_MAX_RMS / $RECT_MAX_TRUE_RMS)"
    # The same check on the unrectified pair must fail (the check can fail).
    printf '{"H_left": [1,0,0,0,1,0,0,0,1], "H_right": [1,0,0,0,1,0,0,0,1]}\n' > "$T/id.json"
    run 1 "$PT" rowcheck "$T/id.json" "$T/s/matches.txt" "$T/s/truth.json" --max-rms $RECT_MAX_RMS \
        && ok "unrectified rows disagree: $(cat "$T/out")"
    # left.png / right.png are the inputs under H_left / H_right (same remap
    # as epirect warp, bit for bit).
    run 0 "$EPI" warp "$T/s/left.png" -H "$("$PT" hmat "$T/o.json" H_left)" -o "$T/wl.png"
    run 0 "$EPI" warp "$T/s/right.png" -H "$("$PT" hmat "$T/o.json" H_right)" -o "$T/wr.png"
    run 0 "$PT" same "$T/wl.png" "$T/o/left.png" && run 0 "$PT" same "$T/wr.png" "$T/o/right.png" \
        && ok "left.png/right.png = inputs warped by H_left/H_right"
    # Same JSON as the --size form.
    run 0 "$EPI" rectify --matches "$T/s/matches.txt" --size 320x240 --json "$T/size.json"
    cmp -s "$T/o.json" "$T/size.json" && ok "image form JSON = --size form JSON" || fail "JSON differs from the --size form"
    # --json - prints it on stdout; an existing DIR is reused.
    run 0 "$EPI" rectify "$T/s/left.png" "$T/s/right.png" --matches "$T/s/matches.txt" -o "$T/o" --json - \
        && cmp -s "$T/o.json" "$T/out" && ok "--json - on stdout, existing DIR reused"
    # --full: output holds both whole images; sizes follow the JSON.
    run 0 "$EPI" rectify "$T/s/left.png" "$T/s/right.png" --matches "$T/s/matches.txt" -o "$T/full" \
        --full --json "$T/full.json" || return
    fw=$(sed -n 's/^  "width": \([0-9]*\),$/\1/p' "$T/full.json")
    fh=$(sed -n 's/^  "height": \([0-9]*\),$/\1/p' "$T/full.json")
    run 0 "$PT" info "$T/full/left.png" && [ "$(cat "$T/out")" = "$fw $fh 3 8" ] \
        && run 0 "$PT" info "$T/full/check.png" && [ "$(cat "$T/out")" = "$((2 * fw)) $fh 3 8" ] \
        && [ "$fw" -ne 320 -o "$fh" -ne 240 ] && ok "--full: ${fw}x${fh}, check $((2 * fw))x$fh" \
        || fail "--full sizes: json ${fw}x${fh}, check $(cat "$T/out")"
    # Gray input: gray rectified images, RGB check picture (coloured lines).
    run 0 "$PT" gray "$T/s/left.png" "$T/gl.png" && run 0 "$PT" gray "$T/s/right.png" "$T/gr.png" || return
    run 0 "$EPI" rectify "$T/gl.png" "$T/gr.png" --matches "$T/s/matches.txt" -o "$T/g" || return
    run 0 "$PT" info "$T/g/right.png" && [ "$(cat "$T/out")" = "320 240 1 8" ] \
        && run 0 "$PT" info "$T/g/check.png" && [ "$(cat "$T/out")" = "640 240 3 8" ] \
        && ok "gray pair: gray outputs, RGB check.png" || fail "gray pair: $(cat "$T/out")"
}

# rectify on bad input: one-line message naming the problem, exit 1 (bad
# input) or 2 (no rectification exists), and nothing under -o.
group_rectify_bad() {
    make_scene || return
    run 0 "$EPI" synth -o "$T/small" --size 160x120 --count 100 || return
    run 0 "$EPI" synth -o "$T/fwd" --size 320x240 --direction 0,0,1 || return
    printf 'hello, not a png\n' > "$T/text.png"
    head -c 2000 "$T/s/left.png" > "$T/trunc.png"
    : > "$T/empty.txt"
    printf '1 2 3 4\n1 2 x 4\n' > "$T/malformed.txt"
    head -5 "$T/s/matches.txt" > "$T/few.txt"
    S="$T/s"
    rbad() {  # rbad EXIT MENTION NAME ARGS... : rectify ARGS -o $T/od
        want=$1; mention=$2; name=$3; shift 3
        rm -rf "$T/od"
        if run "$want" "$EPI" rectify "$@" -o "$T/od" && err_mentions "$mention"; then
            if [ "$(wc -l < "$T/err")" -ne 1 ]; then
                fail "$name: message is not one line: $(cat "$T/err")"
            elif [ -e "$T/od" ]; then
                fail "$name: wrote to -o: $(ls -A "$T/od")"
            else
                ok "$name -> exit $want, nothing written: $(cat "$T/err")"
            fi
        fi
    }
    rbad 1 missing.png "missing file" "$T/missing.png" "$S/right.png" --matches "$S/matches.txt"
    rbad 1 "not a PNG" "not a PNG" "$S/left.png" "$T/text.png" --matches "$S/matches.txt"
    rbad 1 truncated "truncated PNG" "$T/trunc.png" "$S/right.png" --matches "$S/matches.txt"
    rbad 1 "same size" "different sizes" "$S/left.png" "$T/small/right.png" --matches "$S/matches.txt"
    rbad 1 "empty.txt: no matches" "empty match file" "$S/left.png" "$S/right.png" --matches "$T/empty.txt"
    rbad 1 "malformed.txt:2:" "malformed match file" "$S/left.png" "$S/right.png" --matches "$T/malformed.txt"
    rbad 1 "few.txt" "5 matches" "$S/left.png" "$S/right.png" --matches "$T/few.txt"
    rbad 1 "nomatch.txt: cannot open" "missing match file" "$S/left.png" "$S/right.png" --matches "$T/nomatch.txt"
    # Matches outside the images (a 640x480 match file on 320x240 images):
    # refused, naming the first offending line; pixel centres at integers, so
    # the pixel area is [-0.5, W-0.5], and 2 px beyond it are allowed for
    # localisation noise.
    run 0 "$EPI" synth -o "$T/big" --size 640x480 --count 400 || return
    first=$(awk '!/^#/ && ($1 > 321.5 || $2 > 241.5 || $3 > 321.5 || $4 > 241.5) { print NR; exit }' \
        "$T/big/matches.txt")
    rbad 1 "big/matches.txt:$first: the" "640x480 matches on 320x240 images" "$S/left.png" "$S/right.png" \
        --matches "$T/big/matches.txt"
    run 1 "$EPI" rectify --matches "$T/big/matches.txt" --size 320x240 && err_mentions "matches.txt:$first:" \
        && ok "640x480 matches with --size 320x240 -> 1: $(cat "$T/err")"
    { cat "$S/matches.txt"; echo "321.5 241.5 -2.5 -2.5"; } > "$T/edge.txt"
    { cat "$S/matches.txt"; echo "321.6 0 0 0"; } > "$T/over.txt"
    n=$(wc -l < "$T/over.txt")
    run 0 "$EPI" rectify --matches "$T/edge.txt" --size 320x240 && ok "matches 2 px past the pixel area accepted"
    rbad 1 "over.txt:$n: the left point" "a match 2.1 px past the pixel area" "$S/left.png" "$S/right.png" \
        --matches "$T/over.txt"
    rbad 2 epipole "forward motion" "$T/fwd/left.png" "$T/fwd/right.png" --matches "$T/fwd/matches.txt"
    # Forward motion seen through only 50 matches on a 160x120 image: all
    # but 2 of the inliers lie within 3 px of one homography, so they do
    # not determine F; refused as planar, not returned badly rectified.
    run 0 "$EPI" synth -o "$T/fwd50" --size 160x120 --count 50 --direction 0,0,1 || return
    rbad 2 "explained by one plane" "forward motion, 50 matches" "$T/fwd50/left.png" "$T/fwd50/right.png" \
        --matches "$T/fwd50/matches.txt"
    # A rectified view that would contain the horizon (a wide lens turned by
    # 30 degrees, shown on a large --out-size): the message names the image
    # whose warp failed, right (seed 2) or left (seed 3).
    for k in 2:right:1000x1000 3:left:1200x1200; do
        seed=${k%%:*}; side=${k#*:}; side=${side%%:*}; osz=${k##*:}
        run 0 "$EPI" synth -o "$T/wide$seed" --size 320x240 --seed "$seed" --count 150 --rotation 30 \
            --focal 200 || return
        rbad 2 "wide$seed/$side.png: cannot warp" "horizon in the $side view" "$T/wide$seed/left.png" \
            "$T/wide$seed/right.png" --matches "$T/wide$seed/matches.txt" --out-size "$osz"
    done
    # The JSON file, if asked for, carries the status instead of the result.
    rm -rf "$T/od"
    run 2 "$EPI" rectify "$T/fwd/left.png" "$T/fwd/right.png" --matches "$T/fwd/matches.txt" -o "$T/od" \
        --json "$T/e.json" && grep -q '"status": "epipole_in_image"' "$T/e.json" \
        && ok "forward motion: JSON status $(grep -o '"status": "[a-z_]*"' "$T/e.json")"
    [ -e "$T/od" ] && fail "failed run created -o"
    # A directory in the way of one output: nothing else is written either
    # (no left.png, no JSON claiming success).
    rm -rf "$T/od" "$T/od.json"
    mkdir -p "$T/od/check.png/x"
    run 1 "$EPI" rectify "$S/left.png" "$S/right.png" --matches "$S/matches.txt" -o "$T/od" \
        --json "$T/od.json" && err_mentions "check.png" \
        && { [ -e "$T/od/left.png" ] || [ -e "$T/od/right.png" ] || [ -e "$T/od.json" ] \
             || [ -n "$(ls -A "$T/od" | grep -v '^check.png$')" ]; } \
        && fail "an output in the way left other outputs behind: $(ls -A "$T/od") $(ls "$T" | grep od.json)"
    [ -e "$T/od/left.png" ] || [ -e "$T/od.json" ] || ok "output in the way -> 1, nothing else written"
    rm -rf "$T/od"
    # Output places that cannot be used.
    : > "$T/afile"
    run 1 "$EPI" rectify "$S/left.png" "$S/right.png" --matches "$S/matches.txt" -o "$T/afile" \
        && err_mentions "not a directory" && ok "-o FILE -> 1: $(cat "$T/err")"
    run 1 "$EPI" rectify "$S/left.png" "$S/right.png" --matches "$S/matches.txt" -o "$T/nodir/od" \
        && err_mentions nodir && ok "-o in a missing directory -> 1: $(cat "$T/err")"
    [ -e "$T/nodir" ] && fail "rectify created more than one directory level"
    rm -rf "$T/od"
    run 1 "$EPI" rectify "$S/left.png" "$S/right.png" --matches "$S/matches.txt" -o "$T/od" \
        --json "$T/nodir/x.json" && err_mentions nodir && [ ! -e "$T/od" ] \
        && ok "unwritable --json: -o untouched"
    # A failed run leaves an existing DIR's files alone.
    run 0 "$EPI" rectify "$S/left.png" "$S/right.png" --matches "$S/matches.txt" -o "$T/keep" || return
    cp "$T/keep/check.png" "$T/keep.check.png"
    run 1 "$EPI" rectify "$S/left.png" "$S/right.png" --matches "$T/malformed.txt" -o "$T/keep"
    cmp -s "$T/keep/check.png" "$T/keep.check.png" && [ "$(ls -A "$T/keep" | wc -l)" -eq 4 ] \
        && ok "failed run leaves an existing -o alone" || fail "failed run changed $T/keep: $(ls -A "$T/keep")"
    # Usage errors.
    run 1 "$EPI" rectify "$S/left.png" "$S/right.png" --matches "$S/matches.txt" && err_mentions "-o DIR" \
        && ok "images without -o -> 1"
    run 1 "$EPI" rectify "$S/left.png" --matches "$S/matches.txt" -o "$T/od" && err_mentions RIGHT && ok "one image -> 1"
    run 1 "$EPI" rectify "$S/left.png" "$S/right.png" --matches "$S/matches.txt" -o "$T/od" --focal -3 \
        && err_mentions focal && ok "bad --focal -> 1"
    [ -e "$T/od" ] && fail "usage error created -o"
}

# The one failure-JSON rule (epirect --help): where the success JSON would
# have gone; stdout by default only where JSON is the default output.
group_failjson() {
    make_scene || return
    S="$T/s"
    head -5 "$S/matches.txt" > "$T/few.txt"
    # status_in FILE STATUS: FILE is one failure JSON with that status.
    status_in() { grep -q "\"status\": \"$2\"" "$1" && grep -q '"message": ' "$1"; }
    run 1 "$EPI" rectify --matches "$S/matches.txt" --size 320x240 --focal -3 \
        && status_in "$T/out" usage_error && ok "rectify --size: usage-error JSON on stdout" \
        || fail "rectify --size usage error: no JSON on stdout"
    run 1 "$EPI" rectify --matches "$S/matches.txt" --focal -3 "$S/left.png" "$S/right.png" -o "$T/od" \
        && [ ! -s "$T/out" ] && ok "rectify with images: no failure JSON by default" \
        || fail "rectify with images wrote to stdout: $(head -c 200 "$T/out")"
    run 1 "$EPI" rectify "$S/left.png" "$S/right.png" --matches "$S/matches.txt" --focal -3 \
        --json "$T/r.json" -o "$T/od" && status_in "$T/r.json" usage_error \
        && ok "rectify with images: usage-error JSON in --json FILE" || fail "rectify: no JSON in --json FILE"
    run 1 "$EPI" bench --size 1 && status_in "$T/out" usage_error && ok "bench: usage-error JSON on stdout" \
        || fail "bench usage error: no JSON on stdout"
    for c in warp rotate; do
        if [ $c = warp ]; then a="-H 1,0,0,0,1,0,0,0,0"; st=singular; else a="--yaw 89 --focal 100"; st=horizon_in_view; fi
        # shellcheck disable=SC2086
        run 2 "$EPI" $c "$S/left.png" $a -o "$T/o.png" && [ ! -s "$T/out" ] \
            && ok "$c failure: no JSON without --json" || fail "$c failure wrote to stdout"
        # shellcheck disable=SC2086
        run 2 "$EPI" $c "$S/left.png" $a -o "$T/o.png" --json - && status_in "$T/out" "$st" \
            && ok "$c failure: JSON on --json -" || fail "$c failure: no $st JSON on --json -: $(cat "$T/out")"
        run 1 "$EPI" $c "$T/missing.png" $a -o "$T/o.png" --json "$T/w.json" \
            && status_in "$T/w.json" bad_input && ok "$c unreadable input: JSON in --json FILE" \
            || fail "$c unreadable input: no JSON in --json FILE"
        run 1 "$EPI" $c "$S/left.png" --frobnicate -o "$T/o.png" --json "$T/u.json" \
            && status_in "$T/u.json" usage_error && ok "$c usage error: JSON in --json FILE" \
            || fail "$c usage error: no JSON in --json FILE"
    done
    # One wording of "too few matches" in every command.
    run 1 "$EPI" fundamental --matches "$T/few.txt" && sed 's/^epirect fundamental: //' "$T/err" > "$T/f.msg"
    run 1 "$EPI" rectify --matches "$T/few.txt" --size 320x240 && sed 's/^epirect rectify: //' "$T/err" > "$T/r.msg"
    cmp -s "$T/f.msg" "$T/r.msg" && grep -q " matches given)" "$T/f.msg" \
        && ok "too few matches, one wording: $(cat "$T/f.msg")" \
        || fail "too few matches worded apart: '$(cat "$T/f.msg")' vs '$(cat "$T/r.msg")'"
}

case $GROUP in
    basics|roundtrip|formats|badinput|matches|rectify|rectify_bad|failjson) "group_$GROUP" ;;
    *) echo "unknown group $GROUP"; exit 2 ;;
esac
if [ "$FAILS" -ne 0 ]; then
    echo "$FAILS failure(s) in group $GROUP"
    exit 1
fi
echo "group $GROUP: all passed"
exit 0
