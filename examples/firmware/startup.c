/*
 * examples/firmware/startup.c - Cortex-M4 startup: the vector table,
 * Reset_Handler (copy .data from flash, zero .bss, call main) and one
 * default handler for every other exception (an endless loop a debugger
 * can find).  The symbols come from fw.ld.
 */
#include <stdint.h>

extern uint32_t _sidata, _sdata, _edata, _sbss, _ebss, _estack;
int main(void);
void Reset_Handler(void);
void Default_Handler(void);

void Default_Handler(void)
{
    for (;;) {}
}

void Reset_Handler(void)
{
    uint32_t *s = &_sidata, *d = &_sdata;
    while (d < &_edata) *d++ = *s++;
    for (d = &_sbss; d < &_ebss; d++) *d = 0;
    main();
    for (;;) {}
}

/* Initial stack pointer, then the handlers: NMI, HardFault, MemManage,
 * BusFault, UsageFault, 4 reserved, SVCall, DebugMon, reserved, PendSV,
 * SysTick.  No peripheral interrupt is used. */
typedef void (*vector)(void);
__attribute__((section(".isr_vector"), used)) const vector fw_vectors[16] = {
    (vector)(uintptr_t)&_estack, Reset_Handler, Default_Handler, Default_Handler, Default_Handler,
    Default_Handler, Default_Handler, 0, 0, 0, 0, Default_Handler, Default_Handler, 0, Default_Handler,
    Default_Handler,
};
