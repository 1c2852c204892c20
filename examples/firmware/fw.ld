/* examples/firmware/fw.ld - an STM32F4-class part: 2 MB of flash at
 * 0x08000000 (the frames are flash data), 128 KB of RAM at 0x20000000.
 * The stack is the top FW_STACK bytes of RAM, kept in its own section so
 * arm-none-eabi-size counts it as RAM (bss). */
ENTRY(Reset_Handler)
MEMORY
{
    FLASH (rx)  : ORIGIN = 0x08000000, LENGTH = 2048K
    RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 128K
}
FW_STACK = 8K;
SECTIONS
{
    .isr_vector : { KEEP(*(.isr_vector)) } > FLASH
    .text : { *(.text*) *(.rodata*) . = ALIGN(4); } > FLASH
    .ARM.exidx : { *(.ARM.exidx*) } > FLASH
    .frames : { . = ALIGN(4); *(.fw_frames*) } > FLASH
    _sidata = LOADADDR(.data);
    .data : { . = ALIGN(4); _sdata = .; *(.data*) . = ALIGN(4); _edata = .; } > RAM AT > FLASH
    .bss (NOLOAD) : { . = ALIGN(4); _sbss = .; *(.bss*) *(COMMON) . = ALIGN(4); _ebss = .; } > RAM
    .stack (NOLOAD) : { . = ALIGN(8); . = . + FW_STACK; _estack = .; } > RAM
}
