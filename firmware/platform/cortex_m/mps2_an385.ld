/*
 * mps2_an385.ld - memory layout of the firmware on QEMU's mps2-an385 (Cortex-M3).
 *
 * The board has 4 MB at 0x00000000 (the code memory the vector table is fetched from; treated
 * as flash: readable, never written by the PC) and 4 MB of SRAM at 0x20000000. The __cm_*
 * symbols below are the platform's only source of memory bounds and of the build-id, so the
 * protocol's region table always matches what was linked.
 */
MEMORY
{
    FLASH (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
    RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}

__cm_flash_start = ORIGIN(FLASH);
__cm_flash_end = ORIGIN(FLASH) + LENGTH(FLASH);
__cm_ram_start = ORIGIN(RAM);
__cm_ram_end = ORIGIN(RAM) + LENGTH(RAM);

/* Main stack at the top of RAM; the linker fails the build if data and bss leave no room. */
__cm_stack_size = 32K;
__cm_stack_top = __cm_ram_end;
__cm_stack_limit = __cm_stack_top - __cm_stack_size;

ENTRY(cm_reset_handler)

SECTIONS
{
    .isr_vector ORIGIN(FLASH) :
    {
        KEEP(*(.isr_vector))
    } > FLASH

    .note.gnu.build-id :
    {
        __cm_build_id_start = .;
        KEEP(*(.note.gnu.build-id))
        __cm_build_id_end = .;
    } > FLASH

    .text :
    {
        *(.text .text.*)
        *(.glue_7 .glue_7t .vfp11_veneer .v4_bx)
        KEEP(*(.init)) KEEP(*(.fini))
        /* The lockstep host's breakpoint (cm_hil.c) alone in its 4 KB: QEMU translates every
         * block on a page holding a breakpoint one instruction at a time. */
        . = ALIGN(4096);
        KEEP(*(.cm_hil_stop))
        . = ALIGN(4096);
    } > FLASH

    .rodata :
    {
        . = ALIGN(4);
        *(.rodata .rodata.*)
        . = ALIGN(4);
    } > FLASH

    .ARM.extab : { *(.ARM.extab* .gnu.linkonce.armextab.*) } > FLASH
    .ARM.exidx :
    {
        __exidx_start = .;
        *(.ARM.exidx* .gnu.linkonce.armexidx.*)
        __exidx_end = .;
    } > FLASH

    .data : ALIGN(4)
    {
        __cm_data_start = .;
        /* The firmware's protocol state (FW_PROTECTED): mem.c refuses PC writes into it. */
        __start_fw_protected = .;
        KEEP(*(fw_protected))
        __stop_fw_protected = .;
        . = ALIGN(4);
        *(.data .data.*)
        . = ALIGN(4);
        __cm_data_end = .;
    } > RAM AT > FLASH
    __cm_data_load = LOADADDR(.data);

    .bss (NOLOAD) : ALIGN(4)
    {
        __cm_bss_start = .;
        *(.bss .bss.* COMMON)
        . = ALIGN(4);
        __cm_bss_end = .;
    } > RAM

    /DISCARD/ : { *(.ARM.attributes.discard) }
}

ASSERT(__cm_stack_limit >= __cm_bss_end, "cortex_m: data and bss leave no room for the stack")
