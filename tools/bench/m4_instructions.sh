#!/bin/sh
# Remap instructions per output pixel on Cortex-M4, counted by qemu.
#
#   tools/bench/m4_instructions.sh [--features] [CROSS_BUILD_DIR [WxH]]
#       CROSS_BUILD_DIR default build-m4; WxH 320x240 (default) or 640x480
#
# Builds tests/target/remap_bench_WxH.elf in a cross build directory (configured
# with --cross-file tools/cross/cortex-m4.ini) and runs it on qemu's
# mps2-an386 with -icount shift=0: the virtual clock then advances 1 ns per
# guest instruction, and the program reads it through SysTick (25 MHz
# processor clock: 40 instructions per tick, calibrated in the run against a
# loop of known length; the empty-region cost is subtracted). Prints the
# program's JSON (WxH, bench homography of `epirect bench`, constant
# border): per format the instructions of one whole frame and one pushed
# frame, per output pixel, the span generator's share (row_coords), plan
# set-up, ring and plan sizes.
#
# Instructions, not cycles: a Cortex-M4 needs more cycles than instructions
# (loads 2 cycles unless pipelined, taken branches 2-4, no caches on most
# parts but flash wait states). Not part of `meson test`: a benchmark.
set -eu
# --features: the features module instead (tests/target/features_bench.c:
# detection + description per pixel, matching per feature pair).
bench=remap_bench
if [ "${1:-}" = --features ]; then
    bench=features_bench
    shift
fi
dir=${1:-build-m4}
size=${2:-320x240}
case $size in
    320x240|640x480) ;;
    *) echo "m4_instructions.sh: size $size not built (320x240 or 640x480)" >&2; exit 1 ;;
esac
if [ ! -f "$dir/build.ninja" ]; then
    echo "m4_instructions.sh: $dir is not a configured build directory" >&2
    echo "  meson setup $dir --cross-file tools/cross/cortex-m4.ini" >&2
    exit 1
fi
ninja -C "$dir" "tests/target/${bench}_$size.elf" >/dev/null
# startup.c prints a "target: stack high-water ..." line after main: drop it.
qemu-system-arm -M mps2-an386 -cpu cortex-m4 -icount shift=0 \
    -semihosting-config enable=on,target=native -nographic -monitor none -serial none \
    -kernel "$dir/tests/target/${bench}_$size.elf" | grep -v '^target:'
