#!/usr/bin/env bash
# Runs one fuzz target for $FUZZ_SECONDS seconds (default 60) and fails on
# any finding: a crash, an ASan/UBSan report, a property trap, a leak, an
# input slower than $FUZZ_TIMEOUT s (default 10) or a run above 2 GB.
# FUZZ_RUNS (or FUZZ_RUNS_<NAME>, which wins) makes the run a fixed number of
# executions from a fixed seed (FUZZ_SEED, default 1) on a fresh work corpus,
# so it tries the same inputs every time (what CI runs); FUZZ_SECONDS is then
# only a cap.
#   run-fuzz.sh NAME FUZZ_EXE MAKE_CORPUS BUILD_DIR [EPIRECT_CLI]
# (what `meson compile -C BUILD fuzz-NAME` runs). Seeds are made afresh in
# BUILD_DIR/corpus-NAME/seed; what the fuzzer finds new is kept in
# BUILD_DIR/corpus-NAME/work across runs; a failing input goes to
# BUILD_DIR/findings-NAME/. Prints "fuzz-NAME: N executions in S s".
set -euo pipefail
name=$1 exe=$2 corpus=$3 dir=$4 cli=${5:-}
secs=${FUZZ_SECONDS:-60}
runs_var=FUZZ_RUNS_$name
runs=${!runs_var:-${FUZZ_RUNS:-}}
limits=(-max_total_time="$secs" -timeout="${FUZZ_TIMEOUT:-10}")
seed=$dir/corpus-$name/seed
work=$dir/corpus-$name/work
findings=$dir/findings-$name
log=$dir/fuzz-$name.log
rm -rf "$seed"
if [ -n "$runs" ]; then
    rm -rf "$work"
    limits+=(-runs="$runs" -seed="${FUZZ_SEED:-1}")
fi
mkdir -p "$seed" "$work" "$findings"
python3 "$corpus" "$name" "$seed" ${cli:+--epirect "$cli"}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1}
export ASAN_OPTIONS=${ASAN_OPTIONS:-halt_on_error=1}:detect_leaks=1
status=0
"$exe" "${limits[@]}" -rss_limit_mb=2048 -malloc_limit_mb=2048 \
    -print_final_stats=1 -artifact_prefix="$findings/" "$work" "$seed" >"$log" 2>&1 || status=$?
done_runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -n 1)
if [ $status -ne 0 ]; then
    tail -n 60 "$log" >&2
    echo "fuzz-$name: FAILED (exit $status) after ${done_runs:-?} executions; input in $findings/, log $log" >&2
    exit 1
fi
if [ -n "$runs" ] && [ "${done_runs:-0}" -lt "$runs" ]; then
    echo "fuzz-$name: note: the $secs s cap stopped the run at ${done_runs:-?} of $runs executions"
fi
echo "fuzz-$name: ${done_runs:-?} executions${runs:+ of $runs (seed ${FUZZ_SEED:-1})}, at most $secs s, no finding (corpus $(ls "$work" | wc -l) inputs)"
