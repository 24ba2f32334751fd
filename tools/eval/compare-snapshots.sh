#!/usr/bin/env bash
# Before/after check in one command: snapshots two epirect binaries
# (snapshot.sh) over tools/eval/pairs and any further pair directories given,
# regenerates the synthetic pairs with each (make-synth.sh: synth's output
# must not move either), and diffs the two sides. Exit 0 when identical.
#   bash tools/eval/compare-snapshots.sh OLD_EPIRECT NEW_EPIRECT [PAIRS_DIR ...]
#   bash tools/eval/compare-snapshots.sh /tmp/epirect-before build/tools/epirect
# SNAP_OUT=DIR keeps the snapshots in DIR/old and DIR/new (default: a
# temporary directory, removed at the end).
set -uo pipefail
[ $# -ge 2 ] || { sed -n '2,9p' "$0"; exit 2; }
old=$1 new=$2
shift 2
here=$(cd "$(dirname "$0")" && pwd)
if [ -n "${SNAP_OUT:-}" ]; then
    out=$SNAP_OUT
    rm -rf "$out/old" "$out/new"
else
    out=$(mktemp -d)
    trap 'rm -rf "$out"' EXIT
fi

snap() {  # snap TAG EXE [PAIRS_DIR ...]: every snapshot of EXE into OUT/TAG
    local tag=$1 exe=$2 i=0 dir
    shift 2
    mkdir -p "$out/$tag"
    for dir in "$here/pairs" "$@"; do
        bash "$here/snapshot.sh" "$exe" "$dir" "$out/$tag/pairs$i" >/dev/null || return 1
        i=$((i + 1))
    done
    bash "$here/make-synth.sh" "$exe" "$out/$tag/synth" >/dev/null
}

extra=("$@")
snap old "$old" "${extra[@]}" & p_old=$!   # both sides at once: they are independent
snap new "$new" "${extra[@]}" & p_new=$!
wait $p_old; s_old=$?
wait $p_new; s_new=$?
[ $s_old = 0 ] || { echo "compare-snapshots: snapshot of $old failed" >&2; exit 2; }
[ $s_new = 0 ] || { echo "compare-snapshots: snapshot of $new failed" >&2; exit 2; }
files=$(find "$out/old" -type f | wc -l)
if diff -r "$out/old" "$out/new"; then
    echo "compare-snapshots: identical ($files files: $here/pairs ${extra[*]} + make-synth output)"
else
    echo "compare-snapshots: DIFFERENT (diff above; $files files on the old side)"
    exit 1
fi
