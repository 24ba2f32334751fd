#!/bin/sh
# End-to-end tests of `epirect fundamental`.
#   test_cli_fundamental.sh EPIRECT
# Good runs on a synthetic scene made here with `epirect synth` (its
# truth.json holds the true F, the outlier indices and the noise-free
# matches), then every kind of bad input. JSON is checked with python3 (the
# interpreter Meson itself runs on); exit 77 (skipped) without it.
set -u
EPI=$1
command -v python3 >/dev/null 2>&1 || { echo "SKIP: no python3 to read the JSON"; exit 77; }
CLI_LIB_NAME=epirect-fund
. "$(dirname "$0")/cli_lib.sh"

# check PYTHON_CODE: runs with js = the JSON in $T/out (and truth = truth.json
# when it exists); the code raises/asserts on failure.
check() {
    python3 -S - "$T/out" "$T/s/truth.json" "$1" <<'EOF'
import json, math, os, sys
out, truth_path, code = sys.argv[1], sys.argv[2], sys.argv[3]
with open(out) as f:
    text = f.read()
js = json.loads(text)
truth = json.load(open(truth_path)) if os.path.exists(truth_path) else None

def sampson(F, m):
    x0, y0, x1, y1 = m
    a = (F[0]*x0 + F[1]*y0 + F[2], F[3]*x0 + F[4]*y0 + F[5], F[6]*x0 + F[7]*y0 + F[8])
    b = (F[0]*x1 + F[3]*y1 + F[6], F[1]*x1 + F[4]*y1 + F[7])
    e = x1*a[0] + y1*a[1] + a[2]
    return math.sqrt(e*e / (a[0]**2 + a[1]**2 + b[0]**2 + b[1]**2))

def mv(F, v, transpose=False):
    if transpose:
        return [F[r]*v[0] + F[3 + r]*v[1] + F[6 + r]*v[2] for r in range(3)]
    return [F[3*r]*v[0] + F[3*r + 1]*v[1] + F[3*r + 2]*v[2] for r in range(3)]

def null_dir(F, transpose=False):
    rows = [[F[r + 3*k] for k in range(3)] if transpose else F[3*r:3*r + 3] for r in range(3)]
    best = None
    for i in range(3):
        for j in range(i + 1, 3):
            a, b = rows[i], rows[j]
            c = [a[1]*b[2] - a[2]*b[1], a[2]*b[0] - a[0]*b[2], a[0]*b[1] - a[1]*b[0]]
            n = math.sqrt(sum(t*t for t in c))
            if best is None or n > best[0]:
                best = (n, [t / n for t in c])
    return best[1]

exec(code)
EOF
}

good_runs() {
    run 0 "$EPI" synth -o "$T/s" --size 320x240 --seed 3 --count 200 --noise 0.5 --outliers 0.2 || return
    M="$T/s/matches.txt"

    run 0 "$EPI" fundamental --help && grep -q 'example' "$T/out" && grep -q 'usage: epirect fundamental' "$T/out" \
        && grep -q 'epipole_left' "$T/out" && ok "--help has usage, example and the JSON fields"

    if run 0 "$EPI" fundamental --matches "$M" --json -; then
        check '
F = js["F"]
assert js["status"] == "ok" and js["method"] == "ransac", js["status"]
assert len(F) == 9 and all(isinstance(v, float) or isinstance(v, int) for v in F)
assert abs(math.sqrt(sum(v*v for v in F)) - 1) < 1e-12, "not unit Frobenius norm"
n = js["matches"]; mask = js["inlier_mask"]
assert n == 200 and len(mask) == n and set(mask) <= {0, 1}
assert sum(mask) == js["inliers"], (sum(mask), js["inliers"])
assert js["iterations"] >= 1
# Same F as the true one: the noise-free matches fit it to well under 1 px.
tm = truth["true_matches"]
rms = math.sqrt(sum(sampson(F, m)**2 for m in tm) / len(tm))
assert rms < 0.3, "noise-free matches: RMS Sampson %g px" % rms
# The outliers are flagged 0 (a random pair can land near its epipolar line:
# allow a few), the inliers 1 (0.5 px noise, 1 px threshold: ~5%% out).
outl = set(truth["outliers"])
assert len(outl) == 40
kept = sum(1 for i in outl if mask[i]); lost = sum(1 for i in range(n) if i not in outl and not mask[i])
assert kept <= 4 and lost <= 20, (kept, lost)
# Epipoles: left is the null space of F, right that of F^T, unit, e[2] >= 0,
# and the same points as the true F gives.
e0, e1 = js["epipole_left"], js["epipole_right"]
for e, tr in ((e0, False), (e1, True)):
    assert abs(math.sqrt(sum(t*t for t in e)) - 1) < 1e-12 and e[2] >= 0
    assert max(abs(t) for t in mv(F, e, tr)) < 1e-9, "not a null vector"
    d = null_dir(truth["F"], tr)
    assert abs(sum(a*b for a, b in zip(e, d))) > 0.995, (e, d)
assert js["epipole_left_at_infinity"] is False and js["epipole_right_at_infinity"] is False
print("rms %.3f px on the noise-free matches, %d inliers, %d outliers kept, %d inliers lost"
      % (rms, js["inliers"], kept, lost))
' && ok "ransac: F, unit norm, mask in file order, epipoles left/right agree with truth"
        cp "$T/out" "$T/first.json"
    fi

    run 0 "$EPI" fundamental --matches "$M" && cmp -s "$T/out" "$T/first.json" \
        && ok "JSON on stdout by default; same seed, same output" || fail "run not repeatable"
    run 0 "$EPI" fundamental --matches "$M" --json "$T/f.json" && [ ! -s "$T/out" ] \
        && cmp -s "$T/f.json" "$T/first.json" && ok "--json FILE" || fail "--json FILE differs"
    if run 0 "$EPI" fundamental --matches "$M" --seed 17 --threshold 1.5 --confidence 0.99; then
        check '
assert js["status"] == "ok" and js["seed"] == 17 and js["threshold"] == 1.5
tm = truth["true_matches"]
assert math.sqrt(sum(sampson(js["F"], m)**2 for m in tm) / len(tm)) < 0.3
' && ok "--seed, --threshold, --confidence"
    fi

    # 8-point on all matches, outliers included: a valid F that fits badly.
    if run 0 "$EPI" fundamental --matches "$M" --method 8point; then
        check '
assert js["status"] == "ok" and js["method"] == "8point" and js["iterations"] == 0
tm = truth["true_matches"]
rms = math.sqrt(sum(sampson(js["F"], m)**2 for m in tm) / len(tm))
assert rms > 1.0, "8-point with 20%% outliers should not fit: %g" % rms
assert sum(js["inlier_mask"]) == js["inliers"] < 160
' && ok "8point: outliers spoil it (as they should)"
    fi
    # ... and on the noise-free matches it is the true F.
    python3 -S -c '
import json, sys
for m in json.load(open(sys.argv[1]))["true_matches"]: print("%r %r %r %r" % tuple(m))' \
        "$T/s/truth.json" > "$T/exact.txt"
    if run 0 "$EPI" fundamental --matches "$T/exact.txt" --method 8point; then
        check '
G = truth["F"]; g = math.sqrt(sum(v*v for v in G)); G = [v / g for v in G]; F = js["F"]
d = min(max(abs(a - b) for a, b in zip(F, G)), max(abs(a + b) for a, b in zip(F, G)))
assert d < 1e-7, d
assert js["inliers"] == js["matches"]
' && ok "8point on exact matches = true F"
    fi
    # 7 matches spread over the scene (consecutive ones may share a plane:
    # synth lists them surface by surface), then all of them.
    awk 'NR % 29 == 1' "$T/exact.txt" | head -7 > "$T/seven.txt"
    cat "$T/seven.txt" "$T/exact.txt" > "$T/seven_first.txt"
    if run 0 "$EPI" fundamental --matches "$T/seven_first.txt" --method 7point; then
        check '
assert js["method"] == "7point" and js["iterations"] == 1
assert js["inliers"] == js["matches"], js["inliers"]
' && ok "7point (first 7 matches) picks the solution the others support"
    fi
    run 0 "$EPI" fundamental --matches "$T/seven.txt" --method 7point && ok "7point on exactly 7 matches"
}

# bad EXIT STATUS MENTION ARGS... : exit code, JSON status on stdout, stderr
# mentions MENTION (one line), and no F in the failure JSON.
bad() {
    want=$1; status=$2; mention=$3; shift 3
    run "$want" "$EPI" fundamental "$@" || return
    grep -q -- "$mention" "$T/err" || { fail "stderr does not mention '$mention': $(cat "$T/err")"; return; }
    [ "$(wc -l < "$T/err")" -eq 1 ] || { fail "stderr is not one line: $(cat "$T/err")"; return; }
    # (grep, not python: these are many and python starts slowly)
    grep -q "^  \"status\": \"$status\",\$" "$T/out" || { fail "JSON status is not $status: $(cat "$T/out")"; return; }
    grep -q '^  "message": ".' "$T/out" || { fail "JSON has no message: $(cat "$T/out")"; return; }
    grep -q -e '"F"' -e '"inlier_mask"' "$T/out" && { fail "failure JSON has an F: $(cat "$T/out")"; return; }
    ok "$status (exit $want): $(cat "$T/err")"
}

bad_inputs() {
    bad 1 bad_input "missing.txt: cannot open" --matches "$T/missing.txt"
    printf '1 2 3 4\n5 6 7\n' > "$T/malformed.txt"
    bad 1 bad_input "malformed.txt:2:" --matches "$T/malformed.txt"
    printf '1 2 3 4\nnan 6 7 8\n' > "$T/nan.txt"
    bad 1 bad_input "nan.txt:2:" --matches "$T/nan.txt"
    printf '1 2 3 4\n5 6 inf 8\n' > "$T/inf.txt"
    bad 1 bad_input "inf.txt:2:" --matches "$T/inf.txt"
    : > "$T/empty.txt"
    bad 1 bad_input "no matches" --matches "$T/empty.txt"
    # Fewer than 8 (ransac, 8point) / 7 (7point) matches: bad input (1), as
    # in rectify.
    head -7 "$T/exact.txt" > "$T/m7.txt"
    head -6 "$T/exact.txt" > "$T/m6.txt"
    bad 1 too_few_matches "7 matches" --matches "$T/m7.txt"
    bad 1 too_few_matches "7 matches" --matches "$T/m7.txt" --method 8point
    bad 1 too_few_matches "6 matches" --matches "$T/m6.txt" --method 7point
    # Collinear points (left image) and coincident points: degenerate.
    awk '{ printf "%d %d %s %s\n", 3 * NR, 2 * NR + 1, $3, $4 }' "$T/exact.txt" > "$T/collinear.txt"
    bad 2 degenerate "degenerate" --matches "$T/collinear.txt"
    bad 2 degenerate "degenerate" --matches "$T/collinear.txt" --method 8point
    awk '{ printf "100 50 %s %s\n", $3, $4 }' "$T/exact.txt" > "$T/coincident.txt"
    bad 2 degenerate "degenerate" --matches "$T/coincident.txt"
    # No structure at all and a tiny threshold: fewer than 8 inliers.
    awk 'BEGIN { s = 7; for (i = 0; i < 60; i++) { for (k = 0; k < 4; k++) { s = (s * 1103515245 + 12345) % 2147483648; printf "%.3f ", s / 2147483648 * 300 }; printf "\n" } }' \
        > "$T/noise.txt"
    bad 2 too_few_inliers "too few inliers" --matches "$T/noise.txt" --threshold 0.0001
    # Usage errors: exit 1, JSON status usage_error.
    bad 1 usage_error "expected ransac, 8point or 7point" --matches "$T/exact.txt" --method 9point
    bad 1 usage_error "threshold" --matches "$T/exact.txt" --threshold -1
    bad 1 usage_error "threshold" --matches "$T/exact.txt" --threshold nan
    bad 1 usage_error "confidence" --matches "$T/exact.txt" --confidence 1
    bad 1 usage_error "seed" --matches "$T/exact.txt" --seed -3
    bad 1 usage_error "matches FILE is required" --method 8point
    bad 1 usage_error "frobnicate" --matches "$T/exact.txt" --frobnicate
    # A failure's JSON goes to --json FILE when given.
    run 1 "$EPI" fundamental --matches "$T/m7.txt" --json "$T/fail.json" && [ ! -s "$T/out" ] \
        && grep -q '"status": "too_few_matches"' "$T/fail.json" && ok "failure JSON in --json FILE" \
        || fail "failure JSON not in --json FILE"
    # ... usage errors included, even with --json after the bad option.
    run 1 "$EPI" fundamental --matches "$T/exact.txt" --frobnicate --threshold x --json "$T/use.json" \
        && [ ! -s "$T/out" ] && grep -q '"status": "usage_error"' "$T/use.json" \
        && ok "usage-error JSON in --json FILE" || fail "usage-error JSON not in --json FILE"
    # An unwritable --json is an output problem (1), whether it fails at
    # open (missing directory) or at the final rename (a directory there).
    run 1 "$EPI" fundamental --matches "$T/exact.txt" --json "$T/nodir/f.json" && err_mentions nodir \
        && ok "--json in a missing directory -> 1"
    mkdir -p "$T/jdir"
    run 1 "$EPI" fundamental --matches "$T/exact.txt" --json "$T/jdir" && err_mentions jdir \
        && ok "--json onto a directory -> 1: $(cat "$T/err")"
}

good_runs
bad_inputs
if [ "$FAILS" -ne 0 ]; then
    echo "$FAILS failure(s)"
    exit 1
fi
echo "fundamental CLI: all passed"
exit 0
