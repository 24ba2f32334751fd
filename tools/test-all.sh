#!/usr/bin/env bash
# Every test: host build + meson test (cmocka unit tests and the self-test),
# Cortex-M4 cross build + meson test (the self-test under qemu mps2-an386),
# then the firmware report (size, forbidden symbols, stack), then an aarch64
# Linux cross build whose self-test runs under qemu-user (the NEON remap
# kernels against the golden CRCs), the Cortex-M0+ and M7 builds and an M4
# debug build (-Og), each with its self-test under qemu. Build dirs are made fresh: build-ci-host,
# build-ci-m4 and build-ci-a64 under BUILD_ROOT (default: the source tree).
# Exit status is non-zero if any step failed; all steps run.
#   bash tools/test-all.sh
set -euo pipefail

src=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
root=${BUILD_ROOT:-$src}
host=$root/build-ci-host
m4=$root/build-ci-m4
a64=$root/build-ci-a64
failed=()

step() {  # step NAME COMMAND...: run, record a failure, keep going
    local name=$1
    shift
    echo
    echo "=== $name: $*"
    if ! "$@"; then
        echo "=== $name: FAILED"
        failed+=("$name")
        return 1
    fi
}

rm -rf "$host" "$m4"
rm -rf "$a64"

if step "host setup" meson setup "$host" "$src" -Dtests=enabled -Dtool=enabled &&
   step "host build" ninja -C "$host"; then
    step "host test" meson test -C "$host" --print-errorlogs || true
fi

if step "m4 setup" meson setup "$m4" "$src" --cross-file "$src/tools/cross/cortex-m4.ini" &&
   step "m4 build" ninja -C "$m4"; then
    # -v: show the self-test's output from the target (per-module results,
    # measured stack high-water).
    step "m4 test (qemu)" meson test -C "$m4" --print-errorlogs -v || true
    step "firmware report" bash "$src/tools/fw_report.sh" "$m4" || true
fi

# Time-boxed: qemu-user runs the self-test in seconds; a hang must not stall CI.
if step "aarch64 setup" meson setup "$a64" "$src" --cross-file "$src/tools/cross/aarch64-linux.ini" &&
   step "aarch64 build" timeout 900 ninja -C "$a64"; then
    step "aarch64 test (qemu-user)" timeout 600 meson test -C "$a64" --print-errorlogs || true
fi
# Cortex-M0+ (no FPU, no DSP; run on qemu's Cortex-M3 board, see its cross
# file) and Cortex-M7 (DSP, double FPU): build and the same self-test.
for core in m0plus m7; do
    dir=$root/build-ci-$core
    rm -rf "$dir"
    if step "$core setup" meson setup "$dir" "$src" --cross-file "$src/tools/cross/cortex-$core.ini" &&
       step "$core build" ninja -C "$dir"; then
        step "$core test (qemu)" meson test -C "$dir" --print-errorlogs || true
    fi
done
# A debug build of the firmware (-Og, the DSP assembly loops on) gives the
# same golden CRCs.
dbg=$root/build-ci-m4-og
rm -rf "$dbg"
if step "m4 -Og setup" meson setup "$dbg" "$src" --cross-file "$src/tools/cross/cortex-m4.ini" -Doptimization=g &&
   step "m4 -Og build" ninja -C "$dbg"; then
    step "m4 -Og test (qemu)" meson test -C "$dbg" --print-errorlogs || true
fi

echo
if [ ${#failed[@]} -ne 0 ]; then
    echo "test-all: FAILED: ${failed[*]}"
    exit 1
fi
echo "test-all: all passed"
