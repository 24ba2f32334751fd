/* Bare-metal start-up for the Cortex-M4F self-test on qemu's mps2-an386.
 *
 * Replaces newlib's rdimon crt0 (linked with -nostartfiles) so the whole
 * memory map is ours and inside the 4 MiB SSRAM at 0x0: crt0 would move the
 * stack to wherever the host's SYS_HEAPINFO says (qemu answers: the top of
 * the 16 MiB PSRAM at 0x21000000). Reset enables the FPU, zeroes .bss, opens
 * the semihosting stdio handles, runs main and passes its return value to
 * exit(), which newlib's rdimon turns into qemu's exit status
 * (SYS_EXIT_EXTENDED). Faults print their name and stop qemu with status 1
 * instead of hanging. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* tests/target/mps2-an386.ld */
extern uint32_t __stack_top, __stack_limit, __bss_start__, __bss_end__;
/* newlib / rdimon */
extern void initialise_monitor_handles(void);
extern void __libc_init_array(void);
extern void __libc_fini_array(void);
extern char *__heap_limit; /* _sbrk refuses to grow the heap past this */

int main(void);
void epr_reset_handler(void);
void epr_fault_handler(void);
void epr_systick_handler(void);
void epr_c_start(void);
void _init(void);
void _fini(void);

/* Written in assembly because nothing compiled with -mfloat-abi=hard may run
 * before CPACR grants access to CP10/CP11 (the compiler may use FP registers
 * anywhere, even for integer spills). The core has already loaded SP from
 * vector 0. */
__attribute__((naked, noreturn)) void epr_reset_handler(void)
{
#if defined(__ARM_FP)   /* cores without an FPU (Cortex-M0+): nothing to enable */
    __asm__ volatile(
        "movw r0, #0xED88\n\t"          /* CPACR = 0xE000ED88 */
        "movt r0, #0xE000\n\t"
        "ldr  r1, [r0]\n\t"
        "orr  r1, r1, #(0xF << 20)\n\t" /* CP10, CP11: full access */
        "str  r1, [r0]\n\t"
        "dsb\n\t"
        "isb\n\t"
        "b    epr_c_start\n\t");
#else
    __asm__ volatile("b    epr_c_start\n\t");
#endif
}

#define STACK_PAINT 0xA5A5A5A5u

/* Fill the unused stack with a pattern so the high-water mark can be read
 * back after main. Words within 256 bytes of the current SP are left alone:
 * this function's own frame lives there. */
static void paint_stack(void)
{
    volatile uint32_t *p = &__stack_limit;
    uint32_t here = 0;
    volatile uint32_t *stop = (volatile uint32_t *)((uintptr_t)&here - 256u);
    while (p < stop) *p++ = STACK_PAINT;
}

static uint32_t stack_high_water(void)
{
    const uint32_t *p = &__stack_limit;
    while (p < &__stack_top && *p == STACK_PAINT) p++;
    return (uint32_t)((uintptr_t)&__stack_top - (uintptr_t)p);
}

__attribute__((noreturn)) void epr_c_start(void)
{
    int rc;
    memset(&__bss_start__, 0, (size_t)((char *)&__bss_end__ - (char *)&__bss_start__));
    __heap_limit = (char *)&__stack_limit;
    paint_stack();
    initialise_monitor_handles();
    atexit(__libc_fini_array);
    __libc_init_array();
    rc = main();
    printf("target: stack high-water %lu of %lu bytes\n", (unsigned long)stack_high_water(),
           (unsigned long)((uintptr_t)&__stack_top - (uintptr_t)&__stack_limit));
    exit(rc);
}

/* __libc_init_array / __libc_fini_array call these (normally from crti.o,
 * which -nostartfiles leaves out); C needs nothing in them. */
void _init(void) {}
void _fini(void) {}

/* Semihosting call (bkpt 0xAB): operation in r0, parameter in r1. */
static void semihost(uint32_t op, const void *arg)
{
    register uint32_t r0 __asm__("r0") = op;
    register const void *r1 __asm__("r1") = arg;
    __asm__ volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
}

#define SYS_WRITE0 0x04u
#define SYS_EXIT 0x18u
#define ADP_STOPPED_RUNTIME_ERROR 0x20023u

void epr_fault_handler(void)
{
    static const char *const names[] = {"?",        "reset",    "NMI",       "HardFault",
                                        "MemManage", "BusFault", "UsageFault"};
    uint32_t ipsr;
    __asm__ volatile("mrs %0, ipsr" : "=r"(ipsr));
    ipsr &= 0x1FFu;
    semihost(SYS_WRITE0, "target: fault: ");
    semihost(SYS_WRITE0, ipsr < sizeof names / sizeof names[0] ? names[ipsr] : "unexpected exception");
    semihost(SYS_WRITE0, "\n");
    /* 32-bit SYS_EXIT takes the reason directly; any reason other than
     * ApplicationExit makes qemu exit with status 1. */
    semihost(SYS_EXIT, (const void *)(uintptr_t)ADP_STOPPED_RUNTIME_ERROR);
    for (;;) {
    }
}

/* SysTick wraps (every 2^24 ticks) for the benchmarks' tick counter
 * (systick.h), so that regions longer than one wrap measure right. */
volatile uint32_t epr_systick_wraps;
void epr_systick_handler(void) { epr_systick_wraps++; }

typedef void (*vector)(void);

/* Cortex-M system exceptions (entries 0-15); no interrupt is enabled, and
 * SysTick's only where a benchmark starts it (systick.h). */
__attribute__((section(".vectors"), used)) static const vector vector_table[16] = {
    (vector)(uintptr_t)&__stack_top, /* initial SP */
    epr_reset_handler,
    epr_fault_handler, /* NMI */
    epr_fault_handler, /* HardFault */
    epr_fault_handler, /* MemManage */
    epr_fault_handler, /* BusFault */
    epr_fault_handler, /* UsageFault */
    0, 0, 0, 0,        /* reserved */
    epr_fault_handler, /* SVCall */
    epr_fault_handler, /* DebugMonitor */
    0,                 /* reserved */
    epr_fault_handler, /* PendSV */
    epr_systick_handler, /* SysTick */
};
