/* STM32F405/407: 1 MB flash at 0x08000000, 128 KB SRAM at 0x20000000 (the 64 KB CCM at
   0x10000000 is left free: nothing here needs it). The stack is the top STACK_SIZE bytes of
   SRAM, painted at reset so its high-water mark can be measured (startup.c). */
STACK_SIZE = 16K;

MEMORY
{
    FLASH (rx)  : ORIGIN = 0x08000000, LENGTH = 1024K
    SRAM  (rwx) : ORIGIN = 0x20000000, LENGTH = 128K
}

ENTRY(reset_handler)

SECTIONS
{
    .vectors : { KEEP(*(.vectors)) } > FLASH
    .text : { *(.text*) *(.rodata*) . = ALIGN(4); } > FLASH
    .ARM.exidx : { *(.ARM.exidx*) } > FLASH
    _data_load = LOADADDR(.data);
    .data : { _data_start = .; *(.data*) . = ALIGN(4); _data_end = .; } > SRAM AT > FLASH
    .bss (NOLOAD) : { _bss_start = .; *(.bss*) *(COMMON) . = ALIGN(4); _bss_end = .; } > SRAM
    .stack ORIGIN(SRAM) + LENGTH(SRAM) - STACK_SIZE (NOLOAD) : {
        _stack_bottom = .;
        . += STACK_SIZE;
        _stack_top = .;
    } > SRAM
    ASSERT(_bss_end <= _stack_bottom, "static data overlaps the stack")
    /DISCARD/ : { *(.ARM.attributes) *(.comment) }
}
