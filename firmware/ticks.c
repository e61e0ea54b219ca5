/* SysTick as a free-running 24-bit down-counter at the core clock. Under QEMU with
 * -icount shift=0 one instruction is one nanosecond of virtual time, so the ticks of a
 * computation, divided by 0.168, are its instruction count (docs/pil.md#instructions-per-sample). */
#include "board.h"

#define SYST_CSR (*(volatile uint32_t *)0xE000E010u)
#define SYST_RVR (*(volatile uint32_t *)0xE000E014u)
#define SYST_CVR (*(volatile uint32_t *)0xE000E018u)
#define MASK 0x00FFFFFFu

void ticks_init(void)
{
    SYST_RVR = MASK;
    SYST_CVR = 0;
    SYST_CSR = 0x5u;   /* enabled, core clock, no interrupt */
}

uint32_t ticks_now(void)
{
    return SYST_CVR & MASK;
}

uint32_t ticks_since(uint32_t start)
{
    return (start - ticks_now()) & MASK;   /* down-counter: one wrap at most (0.1 s at 168 MHz) */
}
