/* Memory map for the self-test on qemu's mps2-an386 (Cortex-M4F).
 *
 * Everything lives in the 4 MiB of SSRAM at 0x0: it is writable on this
 * board, and qemu's -kernel loads every section at its link address, so
 * .data needs no copy from flash. The vector table must sit at 0 (VTOR reset
 * value): the core reads the initial SP and the reset vector from there.
 *
 * Layout, bottom up: vectors, code, constants, data, .bss, heap (from
 * __end__ / end, newlib's _sbrk start, up to __stack_limit), then a fixed
 * STACK_SIZE stack ending at the top of the 4 MiB. startup.c replaces
 * newlib's crt0, so nothing moves the stack elsewhere at run time. */
ENTRY(epr_reset_handler)

MEMORY
{
    RAM (rwx) : ORIGIN = 0x00000000, LENGTH = 4M
}

STACK_SIZE = 256K;

SECTIONS
{
    .vectors ORIGIN(RAM) :
    {
        KEEP(*(.vectors))
    } > RAM
    ASSERT(SIZEOF(.vectors) >= 64, "no vector table: link tests/target/startup.c")

    .text :
    {
        *(.text .text.* .gnu.linkonce.t.*)
        KEEP(*(.init))
        KEEP(*(.fini))
        *(.rodata .rodata.* .gnu.linkonce.r.*)
        KEEP(*(.eh_frame))
        . = ALIGN(4);
    } > RAM

    .ARM.extab : { *(.ARM.extab* .gnu.linkonce.armextab.*) } > RAM
    .ARM.exidx :
    {
        PROVIDE_HIDDEN(__exidx_start = .);
        *(.ARM.exidx* .gnu.linkonce.armexidx.*)
        PROVIDE_HIDDEN(__exidx_end = .);
    } > RAM

    .preinit_array :
    {
        PROVIDE_HIDDEN(__preinit_array_start = .);
        KEEP(*(.preinit_array))
        PROVIDE_HIDDEN(__preinit_array_end = .);
    } > RAM
    .init_array :
    {
        PROVIDE_HIDDEN(__init_array_start = .);
        KEEP(*(SORT_BY_INIT_PRIORITY(.init_array.*)))
        KEEP(*(.init_array))
        PROVIDE_HIDDEN(__init_array_end = .);
    } > RAM
    .fini_array :
    {
        PROVIDE_HIDDEN(__fini_array_start = .);
        KEEP(*(SORT_BY_INIT_PRIORITY(.fini_array.*)))
        KEEP(*(.fini_array))
        PROVIDE_HIDDEN(__fini_array_end = .);
    } > RAM

    .data :
    {
        *(.data .data.* .gnu.linkonce.d.*)
        . = ALIGN(4);
    } > RAM

    .bss (NOLOAD) :
    {
        __bss_start__ = .;
        *(.bss .bss.* .gnu.linkonce.b.*)
        *(COMMON)
        . = ALIGN(8);
        __bss_end__ = .;
    } > RAM

    . = ALIGN(8);
    __end__ = .;            /* heap start */
    end = .;                /* newlib _sbrk's name for it */

    __stack_top = ORIGIN(RAM) + LENGTH(RAM);
    __stack_limit = __stack_top - STACK_SIZE;
    __stack = __stack_top;
    ASSERT(__end__ <= __stack_limit, "self-test image too large for 4 MiB SSRAM")
}
