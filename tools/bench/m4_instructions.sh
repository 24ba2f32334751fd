#!/bin/sh
# Remap instructions per output pixel on Cortex-M4 (or M0+, M7), counted by qemu.
#
#   tools/bench/m4_instructions.sh [--features] [CROSS_BUILD_DIR [WxH]]
#       CROSS_BUILD_DIR default build-m4; WxH 320x240 (default) or 640x480
#
# The core is the build's -mcpu (its cross file): cortex-m4 runs on
# mps2-an386, cortex-m7 on mps2-an500, cortex-m0plus (ARMv6-M code) on
# mps2-an385's Cortex-M3 (see tools/cross/cortex-m0plus.ini); all three
# boards clock SysTick at 25 MHz, and the run calibrates it anyway.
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
cpu=$(grep -o -m1 -- '-mcpu=[a-z0-9+.-]*' "$dir/build.ninja" | head -n1)
case ${cpu#-mcpu=} in
    cortex-m4) machine=mps2-an386; qcpu=cortex-m4 ;;
    cortex-m7) machine=mps2-an500; qcpu=cortex-m7 ;;
    cortex-m0plus) machine=mps2-an385; qcpu=cortex-m3 ;;
    *) echo "m4_instructions.sh: no qemu board for '${cpu:-no -mcpu}' in $dir" >&2; exit 1 ;;
esac
# startup.c prints a "target: stack high-water ..." line after main: drop it.
qemu-system-arm -M "$machine" -cpu "$qcpu" -icount shift=0 \
    -semihosting-config enable=on,target=native -nographic -monitor none -serial none \
    -kernel "$dir/tests/target/${bench}_$size.elf" | grep -v '^target:'
