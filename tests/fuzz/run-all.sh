#!/usr/bin/env bash
# Runs every fuzz target of a fuzz build, two at a time (the CI machine has
# two cores), each for $FUZZ_SECONDS seconds (default 60), through its
# `fuzz-NAME` run target; fails if any target has a finding. Prints each
# target's executions.
#   bash tests/fuzz/run-all.sh BUILD_DIR
#   (BUILD_DIR from: CC=clang meson setup BUILD_DIR -Dfuzz=enabled)
set -uo pipefail
build=$1
jobs=${FUZZ_JOBS:-2}
names=()
for exe in "$build"/tests/fuzz/fuzz_*; do
    [ -x "$exe" ] && [ -f "$exe" ] && names+=("${exe##*/fuzz_}")
done
if [ ${#names[@]} -eq 0 ]; then
    echo "fuzz: no targets in $build/tests/fuzz (configured with CC=clang -Dfuzz=enabled?)" >&2
    exit 1
fi
echo "fuzz: ${#names[@]} targets (${names[*]}), ${FUZZ_SECONDS:-60} s each, $jobs at a time"
declare -A pid_of
failed=()
run_one() {
    meson compile -C "$build" "fuzz-$1" >"$build/fuzz-$1.out" 2>&1
}
for n in "${names[@]}"; do
    while [ "$(jobs -rp | wc -l)" -ge "$jobs" ]; do wait -n || true; done
    run_one "$n" &
    pid_of[$n]=$!
done
for n in "${names[@]}"; do
    if ! wait "${pid_of[$n]}"; then failed+=("$n"); fi
    grep -h "^fuzz-$n:" "$build/fuzz-$n.out" || tail -n 40 "$build/fuzz-$n.out"
done
if [ ${#failed[@]} -ne 0 ]; then
    for n in "${failed[@]}"; do tail -n 60 "$build/fuzz-$n.out"; done
    echo "fuzz: FAILED: ${failed[*]}"
    exit 1
fi
echo "fuzz: all targets ran without a finding"
