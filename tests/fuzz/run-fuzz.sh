#!/usr/bin/env bash
# Runs one fuzz target for $FUZZ_SECONDS seconds (default 60) and fails on
# any finding: a crash, an ASan/UBSan report, a property trap, a leak, an
# input slower than 10 s or a run above 2 GB.
#   run-fuzz.sh NAME FUZZ_EXE MAKE_CORPUS BUILD_DIR [EPIRECT_CLI]
# (what `meson compile -C BUILD fuzz-NAME` runs). Seeds are made afresh in
# BUILD_DIR/corpus-NAME/seed; what the fuzzer finds new is kept in
# BUILD_DIR/corpus-NAME/work across runs; a failing input goes to
# BUILD_DIR/findings-NAME/. Prints "fuzz-NAME: N executions in S s".
set -euo pipefail
name=$1 exe=$2 corpus=$3 dir=$4 cli=${5:-}
secs=${FUZZ_SECONDS:-60}
seed=$dir/corpus-$name/seed
work=$dir/corpus-$name/work
findings=$dir/findings-$name
log=$dir/fuzz-$name.log
rm -rf "$seed"
mkdir -p "$seed" "$work" "$findings"
python3 "$corpus" "$name" "$seed" ${cli:+--epirect "$cli"}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1}
export ASAN_OPTIONS=${ASAN_OPTIONS:-halt_on_error=1}:detect_leaks=1
status=0
"$exe" -max_total_time="$secs" -timeout=10 -rss_limit_mb=2048 -malloc_limit_mb=2048 \
    -print_final_stats=1 -artifact_prefix="$findings/" "$work" "$seed" >"$log" 2>&1 || status=$?
runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -n 1)
if [ $status -ne 0 ]; then
    tail -n 60 "$log" >&2
    echo "fuzz-$name: FAILED (exit $status) after ${runs:-?} executions; input in $findings/, log $log" >&2
    exit 1
fi
echo "fuzz-$name: ${runs:-?} executions in $secs s, no finding (corpus $(ls "$work" | wc -l) inputs)"
