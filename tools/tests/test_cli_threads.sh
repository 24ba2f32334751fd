#!/bin/sh
# `epirect match --threads N`: the same bytes for every N (match file,
# JSON summary, exit status, messages) on generated scenes and the repo's
# books pair, each through the coarse pass, the full pass (--coarse 0) and
# every guided match (--guided-max 0 --all); then bad counts.
#   test_cli_threads.sh EPIRECT
set -u
EPI=$1
CLI_LIB_NAME=epirect-threads
. "$(dirname "$0")/cli_lib.sh"
BOOKS="$(dirname "$0")/../eval/pairs/books"

# same_for_all NAME LEFT RIGHT [options]: --threads 1 against 2, 3 and 4.
same_for_all() {
    name=$1 l=$2 r=$3; shift 3
    "$EPI" match "$l" "$r" -o "$T/t1.txt" --json "$T/t1.json" --threads 1 "$@" >"$T/t1.out" 2>"$T/t1.err"
    e1=$?
    for n in 2 3 4; do
        "$EPI" match "$l" "$r" -o "$T/t$n.txt" --json "$T/t$n.json" --threads "$n" "$@" >"$T/t$n.out" 2>"$T/t$n.err"
        en=$?
        for f in txt json out err; do
            [ -e "$T/t1.$f" ] || [ ! -e "$T/t$n.$f" ] || { fail "$name ${*:-(defaults)}: --threads $n wrote $f, 1 did not"; return; }
            [ ! -e "$T/t1.$f" ] || cmp -s "$T/t1.$f" "$T/t$n.$f" || { fail "$name ${*:-(defaults)}: --threads $n: $f differs from --threads 1"; return; }
        done
        [ "$e1" -eq "$en" ] || { fail "$name ${*:-(defaults)}: exit $en with --threads $n, $e1 with 1"; return; }
    done
    ok "$name ${*:-(defaults)}: --threads 1..4 the same (exit $e1, $(grep -vc '^#' "$T/t1.txt" 2>/dev/null || echo 0) lines)"
    rm -f "$T"/t?.*
}

scene() {   # scene DIR synth-options...
    d=$1; shift
    "$EPI" synth -o "$T/$d" "$@" >/dev/null 2>&1 || fail "synth $*"
}
scene s1 --seed 1
scene s2 --seed 2 --rotation 15 --size 800x600
scene cb --seed 3 --target chessboard
# A board that main d1a7081 refuses (planar, exit 2): the failure's bytes too.
scene cb20 --seed 20 --target chessboard --size 640x480 --count 600 --outliers 0.1 --noise 0.5
for s in s1 s2 cb cb20 books; do
    if [ "$s" = books ]; then l="$BOOKS/left.png" r="$BOOKS/right.png"; else l="$T/$s/left.png" r="$T/$s/right.png"; fi
    [ -e "$l" ] || { fail "no pair $s"; continue; }
    same_for_all "$s" "$l" "$r"
    same_for_all "$s" "$l" "$r" --coarse 0
    same_for_all "$s" "$l" "$r" --guided-max 0 --all
done

# Unreadable inputs: the same first error (the left one first).
printf 'not a png' >"$T/bad.png"
same_for_all "missing left" "$T/none.png" "$T/s1/right.png"
same_for_all "bad right" "$T/s1/left.png" "$T/bad.png"
same_for_all "both bad" "$T/bad.png" "$T/none.png"

for bad in 0 17 x; do
    run 1 "$EPI" match "$T/s1/left.png" "$T/s1/right.png" -o "$T/bad.txt" --threads "$bad" \
        && err_mentions "--threads" && [ ! -e "$T/bad.txt" ] && ok "--threads $bad refused"
done
run 0 "$EPI" bench --size 64x48 --iterations 1 --match "$T/s1/left.png" "$T/s1/right.png" --threads 3 \
    && grep -q '"threads": 3' "$T/out" && ok "bench --match --threads 3" || fail "bench --threads: $(cat "$T/out")"

[ "$FAILS" -eq 0 ] || { echo "$FAILS failure(s)"; exit 1; }
echo "all threads tests passed"
