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
#define SCB_ICSR (*(volatile uint32_t *)0xE000ED04u)
#define ICSR_PENDSTSET (1u << 26)

extern volatile uint32_t epr_systick_wraps;   /* startup.c's SysTick handler counts them */

/* 24-bit down-counter whose wraps (every 2^24 ticks, 671 M instructions)
 * the SysTick exception counts: regions of any length measure right. */
static void tick_start(void)
{
    SYST_CSR = 0;
    SYST_RVR = 0x00FFFFFFu;
    SYST_CVR = 0;              /* any write clears it; reloads on the next tick */
    epr_systick_wraps = 0;
    SYST_CSR = 7u;             /* ENABLE | TICKINT | CLKSOURCE = processor clock */
}

/* Ticks since tick_start, counting up (the exception comes as the counter
 * goes from 1 to 0). With interrupts masked: a wrap whose exception is
 * still pending (counter at 0 or just reloaded, near the top) counts. */
static uint64_t tick_now(void)
{
    uint32_t w, c;
    __asm__ volatile("cpsid i" : : : "memory");
    w = epr_systick_wraps;
    c = SYST_CVR;
    if ((SCB_ICSR & ICSR_PENDSTSET) && (c == 0 || c > 0x00800000u)) w++;
    __asm__ volatile("cpsie i" : : : "memory");
    return ((uint64_t)w << 24) + ((0x01000000u - c) & 0x00FFFFFFu);
}

static uint32_t tick_diff(uint64_t t0, uint64_t t1) { return (uint32_t)(t1 - t0); }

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
    uint64_t t0, t1;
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
