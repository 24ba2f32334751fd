#!/bin/sh
# End-to-end tests of `epirect match`.
#   test_cli_match.sh EPIRECT
# A synthetic pair from `epirect synth` (truth.json has the true F): the
# match file's format, its accuracy under the true F, determinism, the
# JSON summary, a rectification from it; then bad input. Needs python3
# (the interpreter Meson runs on); exit 77 (skipped) without it.
set -u
EPI=$1
command -v python3 >/dev/null 2>&1 || { echo "SKIP: no python3 to read the JSON"; exit 77; }
CLI_LIB_NAME=epirect-match
. "$(dirname "$0")/cli_lib.sh"

good_runs() {
    "$EPI" synth -o "$T/s" >/dev/null 2>&1 || { fail "synth"; return; }
    run 0 "$EPI" match "$T/s/left.png" "$T/s/right.png" -o "$T/m.txt" --json "$T/m.json" \
        && ok "match on a synthetic pair"
    python3 -S - "$T/m.txt" "$T/s/truth.json" "$T/m.json" <<'PY' && ok "format, count and accuracy under the true F" || fail "match file check"
import json, math, re, sys
lines = [l for l in open(sys.argv[1]) if not l.startswith('#')]
F = json.load(open(sys.argv[2]))['F']
F = [v for row in F for v in row] if isinstance(F[0], list) else F
js = json.load(open(sys.argv[3]))
num = r'-?\d+\.\d{3}'
assert all(re.fullmatch(r'%s %s %s %s\n' % (num, num, num, num), l) for l in lines), 'format'
assert js['status'] == 'ok' and js['written'] == len(lines) and js['inliers'] == len(lines), js
assert len(lines) >= 300, len(lines)
assert js['support_inliers'] >= max(8, 16 * js['support_chance']), js   # epr_features_verify's bar
def sampson(m):
    x0, y0, x1, y1 = m
    a = (F[0]*x0 + F[1]*y0 + F[2], F[3]*x0 + F[4]*y0 + F[5], F[6]*x0 + F[7]*y0 + F[8])
    b = (F[0]*x1 + F[3]*y1 + F[6], F[1]*x1 + F[4]*y1 + F[7])
    e = x1*a[0] + y1*a[1] + a[2]
    return math.sqrt(e*e / (a[0]**2 + a[1]**2 + b[0]**2 + b[1]**2))
d = [sampson(list(map(float, l.split()))) for l in lines]
good = sum(x < 1.5 for x in d) / len(d)
print('matches %d, under 1.5 px of the true F: %.3f' % (len(d), good))
assert good >= 0.95, good
PY
    run 0 "$EPI" match "$T/s/left.png" "$T/s/right.png" -o "$T/m2.txt" \
        && cmp -s "$T/m.txt" "$T/m2.txt" && ok "same input, same match file" || fail "not deterministic"
    # The coarse pass (default) settles this pair; --coarse 0 is the full
    # pass alone; a subset too small for a clean try falls back to the
    # full pass: its file byte for byte.
    grep -q '"pass": "coarse"' "$T/m.json" && ok "the coarse pass settles the synthetic pair" \
        || fail "coarse pass: $(cat "$T/m.json")"
    run 0 "$EPI" match "$T/s/left.png" "$T/s/right.png" -o "$T/full.txt" --coarse 0 --json "$T/full.json" \
        && grep -q '"pass": "full"' "$T/full.json" && ok "--coarse 0: the full pass" || fail "--coarse 0"
    run 0 "$EPI" match "$T/s/left.png" "$T/s/right.png" -o "$T/c16.txt" --coarse 16 --json - \
        && grep -q '"pass": "full"' "$T/out" && cmp -s "$T/c16.txt" "$T/full.txt" \
        && ok "--coarse 16: no clean try, the full pass's file" || fail "--coarse 16 fallback"
    # --guided-max: at most N guided matches refined and fitted; 0: all of them.
    run 0 "$EPI" match "$T/s/left.png" "$T/s/right.png" -o "$T/g100.txt" --guided-max 100 --json - \
        && python3 -S -c 'import json,sys; j=json.load(open(sys.argv[1])); assert j["status"] == "ok" and 40 <= j["guided"] <= 100, j' "$T/out" \
        && ok "--guided-max 100: at most 100 guided matches" || fail "--guided-max 100: $(cat "$T/out")"
    run 0 "$EPI" match "$T/s/left.png" "$T/s/right.png" -o "$T/g0.txt" --guided-max 0 --json - \
        && python3 -S -c 'import json,sys; j=json.load(open(sys.argv[1])); assert j["guided"] > 300, j' "$T/out" \
        && ok "--guided-max 0: every guided match" || fail "--guided-max 0: $(cat "$T/out")"
    # The refinement on the pixels: against the detector's positions
    # (--refine 0), the median Sampson distance under the true F halves;
    # the coarse pass's file as accurate as the full pass's (--coarse 0).
    run 0 "$EPI" match "$T/s/left.png" "$T/s/right.png" -o "$T/m0.txt" --refine 0 \
        && python3 -S - "$T/m.txt" "$T/m0.txt" "$T/s/truth.json" "$T/full.txt" <<'PY' && ok "refinement: median distance to the true F at most half of --refine 0's; coarse as accurate as full" || fail "refinement accuracy"
import json, math, sys
F = json.load(open(sys.argv[3]))['F']
F = [v for row in F for v in row] if isinstance(F[0], list) else F
def dists(path):
    d = []
    for l in open(path):
        if l.startswith('#'): continue
        x0, y0, x1, y1 = map(float, l.split())
        a = (F[0]*x0 + F[1]*y0 + F[2], F[3]*x0 + F[4]*y0 + F[5], F[6]*x0 + F[7]*y0 + F[8])
        b = (F[0]*x1 + F[3]*y1 + F[6], F[1]*x1 + F[4]*y1 + F[7])
        e = x1*a[0] + y1*a[1] + a[2]
        d.append(abs(e) / math.sqrt(a[0]**2 + a[1]**2 + b[0]**2 + b[1]**2))
    return sorted(d)
med = lambda d: d[len(d) // 2]
c, n, f = dists(sys.argv[1]), dists(sys.argv[2]), dists(sys.argv[4])
print('median Sampson distance: refined %.3f px, --refine 0 %.3f px' % (med(c), med(n)))
assert med(c) <= 0.5 * med(n), (med(c), med(n))
print('coarse %d matches, median %.3f px; full %d, %.3f px' % (len(c), med(c), len(f), med(f)))
assert len(c) >= 0.95 * len(f) and med(c) <= 1.5 * med(f) + 0.01, (len(c), len(f))
PY
    run 0 "$EPI" match "$T/s/left.png" "$T/s/right.png" -o "$T/all.txt" --all --json - \
        && [ "$(grep -vc '^#' "$T/all.txt")" -ge "$(grep -vc '^#' "$T/m.txt")" ] \
        && ok "--all writes at least the inliers" || fail "--all"
    run 0 "$EPI" match "$T/s/left.png" "$T/s/right.png" -o "$T/loose.txt" --refine-loose --json - \
        && python3 -S -c 'import json,sys; j=json.load(open(sys.argv[1])); assert j["status"] == "ok" and j["written"] >= 300, j' "$T/out" \
        && ok "--refine-loose: ok" || fail "--refine-loose"
    run 0 "$EPI" rectify "$T/s/left.png" "$T/s/right.png" --matches "$T/m.txt" -o "$T/r" \
        && ok "rectify from the match file"
    # Without --matches, rectify runs the matcher itself and says so.
    run 0 "$EPI" rectify "$T/s/left.png" "$T/s/right.png" -o "$T/rm" --json "$T/rm.json" \
        && grep -q '"matches_source": "matcher"' "$T/rm.json" && [ -s "$T/rm/check_input.png" ] \
        && err_mentions "matches from the matcher" \
        && python3 -S -c 'import json,sys; j=json.load(open(sys.argv[1])); assert j["status"] in ("ok", "not_converged") and j["inliers"] >= 300 and j["error"]["rms"] < 1, j' "$T/rm.json" \
        && ok "rectify without --matches: the matcher's matches" || fail "rectify without --matches"
    run 0 "$EPI" rectify "$T/s/left.png" "$T/s/right.png" --matches "$T/m.txt" -o "$T/r2" --json - \
        && grep -q "\"matches_source\": \"$T/m.txt\"" "$T/out" && ok "--matches overrides the matcher" || fail "--matches source"
    # bench --match: the matcher's figures in the JSON.
    run 0 "$EPI" bench --size 64x48 --iterations 1 --match "$T/s/left.png" "$T/s/right.png" \
        && python3 -S -c 'import json,sys; m=json.load(open(sys.argv[1]))["match"]
for k in ("median_ms", "features_left", "features_right", "matches", "inliers"): assert k in m, k
assert m["median_ms"] > 0 and m["inliers"] >= 300 and m["features_left"] >= m["matches"], m' "$T/out" \
        && ok "bench --match: median_ms, features, matches, inliers" || fail "bench --match"
    run 1 "$EPI" bench --match "$T/s/left.png" && err_mentions "LEFT.png RIGHT.png" && ok "bench --match with one image -> 1"
    # bench --matches: F and rectify timed on the user's matches.
    run 0 "$EPI" bench --size 64x48 --iterations 2 --matches "$T/m.txt" \
        && python3 -S -c 'import json,sys; j=json.load(open(sys.argv[1])); f=j["fundamental"]; r=j["rectify"]
n=sum(1 for l in open(sys.argv[2]) if l.strip() and not l.startswith("#"))
assert f["matches"] == n and f["matches_file"] == sys.argv[2] and "outlier_fraction" not in f, f
assert f["median_ms"] > 0 and r["median_ms"] > 0 and r["status"] in ("ok", "not_converged"), j
assert r["size"][0] >= max(max(float(l.split()[0]), float(l.split()[2])) for l in open(sys.argv[2]) if l.strip() and not l.startswith("#")), r' "$T/out" "$T/m.txt" \
        && ok "bench --matches: F and rectify on the file's matches" || fail "bench --matches: $(head -c 300 "$T/out")"
    run 1 "$EPI" bench --size 64x48 --iterations 1 --matches "$T/none.txt" && err_mentions none.txt \
        && ok "bench --matches missing file -> 1" || fail "bench --matches missing file"
    printf '1 1 2 2\n' > "$T/one.txt"
    run 1 "$EPI" bench --size 64x48 --iterations 1 --matches "$T/one.txt" \
        && grep -q '"status": "too_few_matches"' "$T/out" && ! grep -q baseline_status "$T/out" \
        && ok "bench --matches with one match -> 1, too_few_matches" || fail "bench --matches one match: $(cat "$T/out")"
}

bad_inputs() {
    run 1 "$EPI" match "$T/none.png" "$T/s/right.png" -o "$T/x.txt" && err_mentions none.png \
        && ok "missing image -> 1"
    run 1 "$EPI" match "$T/s/left.png" "$T/s/right.png" && err_mentions "required" \
        && ok "no -o -> 1"
    run 1 "$EPI" match "$T/s/left.png" -o "$T/x.txt" && ok "one image -> 1"
    run 1 "$EPI" match "$T/s/left.png" "$T/s/right.png" -o "$T/x.txt" --max 3 && err_mentions max \
        && ok "--max out of range -> 1"
    for bad in "--refine 1" "--refine 33" "--min-ncc 1.5" "--threshold 0" "--coarse -1" "--guided-max -1"; do
        # shellcheck disable=SC2086
        run 1 "$EPI" match "$T/s/left.png" "$T/s/right.png" -o "$T/x.txt" $bad && err_mentions "${bad%% *}" \
            && [ ! -e "$T/x.txt" ] && ok "$bad -> 1" || fail "$bad"
    done
    # A flat image has no corner: too few matches, no match file written.
    PYTHONPATH="$(dirname "$0")" python3 -S - "$T/flat.png" <<'PY'
import sys, pngmini
w, h = 200, 150
pngmini.write(sys.argv[1], pngmini.ihdr(w, h), [bytes([90]) * w] * h)
PY
    "$EPI" match "$T/flat.png" "$T/flat.png" -o "$T/flat.txt" --json "$T/flat.json" >"$T/out" 2>"$T/err"
    rc=$?
    if [ "$rc" -ne 0 ] && [ ! -e "$T/flat.txt" ] && grep -q '"status": "too_few_matches"' "$T/flat.json"; then
        ok "flat images: exit $rc, too_few_matches, no match file"
    else
        fail "flat images: exit $rc: $(cat "$T/err")"
    fi
    run 1 "$EPI" match "$T/s/left.png" "$T/s/right.png" -o "$T/nodir/m.txt" && err_mentions nodir \
        && ok "unwritable output -> 1"
}

# rig_dev (tools/eval/pairs): a chessboard fills the view, its corners
# match one square off, and the F they fit is wrong (11 px on the
# held-out matches). rectify and match refuse it: exit 2, status planar in
# the failure JSON, nothing written.
planar_pair() {
    P="$(dirname "$0")/../eval/pairs/rig_dev"
    [ -f "$P/left.png" ] || { echo "SKIP: no $P"; return; }
    run 2 "$EPI" rectify "$P/left.png" "$P/right.png" -o "$T/rig" --json "$T/rig.json" \
        && err_mentions "explained by one plane" && [ ! -e "$T/rig" ] \
        && grep -q '"status": "planar"' "$T/rig.json" \
        && ok "rig_dev from pixels: rectify refuses (planar), nothing written" || fail "rig_dev rectify"
    run 2 "$EPI" match "$P/left.png" "$P/right.png" -o "$T/rig.txt" --json - \
        && grep -q '"status": "planar"' "$T/out" && [ ! -e "$T/rig.txt" ] \
        && ok "rig_dev from pixels: match refuses (planar)" || fail "rig_dev match"
    # At 1000 features the guided set passes match's own robust fit, but
    # its inliers (what is written) do not pass rectify's: refused too.
    run 2 "$EPI" match "$P/left.png" "$P/right.png" -o "$T/rig.txt" --max 1000 \
        && err_mentions "explained by one plane" && [ ! -e "$T/rig.txt" ] \
        && ok "rig_dev --max 1000: match refuses what rectify would (planar)" || fail "rig_dev match --max 1000"
    # At these sizes the first robust F, fitted to board corners matched to
    # look-alike corners, is wrong (55-71 px on test.txt), and the guided
    # matches found along its lines agree with it: only the descriptor
    # matches, made without F, show that it fits them no better than
    # chance (epr_features_verify). Refused, nothing written.
    for mx in 500 1200 1500; do
        run 2 "$EPI" match "$P/left.png" "$P/right.png" -o "$T/rig.txt" --max $mx --json - \
            && grep -q '"status": "planar"' "$T/out" && [ ! -e "$T/rig.txt" ] \
            && ok "rig_dev --max $mx: a wrong F that the guided matches agree with is refused (planar)" \
            || fail "rig_dev match --max $mx: $(cat "$T/out")"
    done
}

# A chessboard scene (synth seed 20) whose board corners match two
# squares off, consistently: a fake plane that bends the F (4 px RMS on
# the true matches) and that the echo test does not see; the floor's tiles
# repeat too. match must refuse it (planar), not write a wrong F as ok.
fake_plane() {
    "$EPI" synth -o "$T/cb" --seed 20 --target chessboard --size 640x480 --count 600 --outliers 0.1 \
        --noise 0.5 >/dev/null 2>&1 || { fail "synth chessboard"; return; }
    run 2 "$EPI" match "$T/cb/left.png" "$T/cb/right.png" -o "$T/cb.txt" --json - \
        && grep -q '"status": "planar"' "$T/out" && [ ! -e "$T/cb.txt" ] \
        && ok "chessboard matched two squares off: match refuses (planar)" || fail "chessboard fake plane"
}

# `epirect match` on chessboard seed $1 (synth, 640x480): refused
# (planar, nothing written) or ok with an F within $2 px RMS Sampson of
# the scene's true matches, its JSON inliers the lines written.
board_right_or_refused() {
    "$EPI" synth -o "$T/cb$1" --seed "$1" --target chessboard --size 640x480 --count 600 --outliers 0.1 \
        --noise 0.5 >/dev/null 2>&1 || return 1
    "$EPI" match "$T/cb$1/left.png" "$T/cb$1/right.png" -o "$T/cb$1.txt" --json - >"$T/out" 2>"$T/err"
    python3 -S - "$?" "$T/out" "$T/cb$1/truth.json" "$T/cb$1.txt" "$2" <<'PY'
import json, math, os, sys
rc, j, t = int(sys.argv[1]), json.load(open(sys.argv[2])), json.load(open(sys.argv[3]))
if rc == 2 and j['status'] == 'planar' and not os.path.exists(sys.argv[4]):
    sys.exit(0)
assert rc == 0 and j['status'] == 'ok', (rc, j['status'])
assert j['inliers'] == j['written'] == sum(1 for l in open(sys.argv[4]) if not l.startswith('#')), j
F = j['F']
def s2(x0, y0, x1, y1):
    a, b = (x0, y0, 1.0), (x1, y1, 1.0)
    Fa = [sum(F[3 * i + k] * a[k] for k in range(3)) for i in range(3)]
    Ftb = [sum(F[3 * k + i] * b[k] for k in range(3)) for i in range(3)]
    e = sum(b[i] * Fa[i] for i in range(3))
    return e * e / (Fa[0] ** 2 + Fa[1] ** 2 + Ftb[0] ** 2 + Ftb[1] ** 2)
tm = t['true_matches']
rms = math.sqrt(sum(s2(*m) for m in tm) / len(tm))
assert rms < float(sys.argv[5]), rms
PY
}

# Seed 91: the board matched two squares off (mostly), but 18 of its
# lattice-shifted matches have no look-alike found along their lines, so
# the ambiguity check's unflagged fit took them with the back wall and
# bent too (ok, 5.0 px RMS off the true matches). The unflagged matches
# on the flagged ones' plane (off the wall's) leave that fit: refused
# (since the tight refit of corner matches, ok with the right F).
pattern_plane() {
    board_right_or_refused 91 0.3 \
        && ok "chessboard with unflagged shifted corners: refused (planar) or the right F" \
        || fail "chessboard 91: $(head -c 300 "$T/out")"
}

# Seeds 1, 45 and 64: the board's corners seen from beside them (left
# points 2-6 px off, a coarse level's) refine 0.5-0.9 px off the true F,
# most matched a square or two along the rows, and the 1 px fit takes
# them in: ok with an F 0.90, 0.67 and 0.72 px off. The corners
# recentred (1 and 64 need it) and the F refit at 3 sigma of its inliers
# (45 needs it): within 0.35 px (0.29, 0.03, 0.03).
board_corners() {
    for s in 1 45 64; do
        board_right_or_refused $s 0.35 && ok "chessboard $s: corner matches do not bend F" \
            || fail "chessboard $s: $(head -c 300 "$T/out")"
    done
}

# Two fronto-parallel planes (bands of 60 rows, disparities 18 and 37 px)
# under a texture that repeats every 32 px along the rows, the epipolar
# lines: the F is right, but almost every written match has a look-alike
# along its line (26 of 32) and the 6 others are too few for the
# unambiguous fit of the ambiguity check: refused (planar), nothing
# written. (Without that check: ok.)
all_ambiguous() {
    PYTHONPATH="$(dirname "$0")" python3 -S - "$T/pl.png" "$T/pr.png" <<'PY'
import sys, pngmini
W, H, P = 640, 480, 32
def cell(seed, i, j):   # 30..225, an integer hash of the 4x4 cell
    h = (i * 73856093 ^ j * 19349663 ^ seed * 83492791) & 0xffffffff
    return 30 + (((h * 2654435761) & 0xffffffff) >> 16) % 196
L, R = [], []
for y in range(H):
    seed, d = (5, 18) if (y // 60) % 2 == 0 else (6, 37)
    L.append(bytes(cell(seed, (x % P) // 4, y // 4) for x in range(W)))
    R.append(bytes(cell(seed, ((x + d) % P) // 4, y // 4) for x in range(W)))
pngmini.write(sys.argv[1], pngmini.ihdr(W, H), L)
pngmini.write(sys.argv[2], pngmini.ihdr(W, H), R)
PY
    run 2 "$EPI" match "$T/pl.png" "$T/pr.png" -o "$T/pm.txt" --json - \
        && grep -q '"status": "planar"' "$T/out" && [ ! -e "$T/pm.txt" ] && err_mentions "repeated pattern" \
        && ok "a texture repeated along the epipolar lines: too few unambiguous matches, refused (planar)" \
        || fail "all ambiguous: $(head -c 300 "$T/out")"
}

good_runs
bad_inputs
planar_pair
fake_plane
pattern_plane
board_corners
all_ambiguous
if [ "$FAILS" -ne 0 ]; then
    echo "$FAILS failure(s)"
    exit 1
fi
echo "match CLI: all passed"
exit 0
