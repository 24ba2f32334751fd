/* SysTick as an instruction counter for the Cortex-M4 benchmarks under qemu
 * mps2-an386 with -icount shift=0 (tools/bench/m4_instructions.sh): the
 * virtual clock then advances 1 ns per guest instruction and SysTick (the
 * 25 MHz processor clock) counts it, 40 instructions per tick; the ratio is
 * calibrated against known_loop rather than assumed. */
#ifndef EPR_TARGET_SYSTICK_H
#define EPR_TARGET_SYSTICK_H
#include <stdint.h>

/* SysTick (ARMv7-M system control space) */
#define SYST_CSR (*(volatile uint32_t *)0xE000E010u)
#define SYST_RVR (*(volatile uint32_t *)0xE000E014u)
#define SYST_CVR (*(volatile uint32_t *)0xE000E018u)

/* 24-bit down-counter, free running without interrupt; every measured region
 * is far below 2^24 ticks (671 M instructions), so one wrap at most. */
static void tick_start(void)
{
    SYST_CSR = 0;
    SYST_RVR = 0x00FFFFFFu;
    SYST_CVR = 0;              /* any write clears it; reloads on the next tick */
    SYST_CSR = 5u;             /* ENABLE | CLKSOURCE = processor clock, no TICKINT */
}

static uint32_t tick_now(void) { return SYST_CVR; }

static uint32_t tick_diff(uint32_t t0, uint32_t t1) { return (t0 - t1) & 0x00FFFFFFu; }

/* 2 * n instructions (subs + bne per iteration). */
static void __attribute__((noinline)) known_loop(uint32_t n)
{
#if defined(__ARM_ARCH_ISA_THUMB) && __ARM_ARCH_ISA_THUMB == 1
    /* ARMv6-M: GCC passes Thumb-1 inline assembly in divided syntax, where
     * the 16-bit "sub" sets the flags */
    __asm__ volatile("1: sub %0, #1\n\tbne 1b\n\t" : "+r"(n) : : "cc");
#else
    __asm__ volatile("1: subs %0, %0, #1\n\tbne 1b\n\t" : "+r"(n) : : "cc");
#endif
}

/* Starts SysTick and calibrates it: *empty = ticks of an empty region,
 * *cal = ticks of known_loop(loop_n) (2 loop_n instructions) less *empty. */
static void tick_calibrate(uint32_t loop_n, uint32_t *empty, uint32_t *cal)
{
    uint32_t t0, t1;
    tick_start();
    t0 = tick_now();
    t1 = tick_now();
    *empty = tick_diff(t0, t1);
    t0 = tick_now();
    known_loop(loop_n);
    t1 = tick_now();
    *cal = tick_diff(t0, t1) - *empty;
}

#endif
