/* Reset and vector table of the STM32F405/407 (Cortex-M4F): copy .data, clear .bss, paint the
 * stack, turn the FPU on, run main. Faults stop the core in a loop: the host sees no reply
 * and ends the run on its timeout (cosim/pil/board.py). */
#include <stdint.h>

#include "board.h"

extern uint32_t _data_load, _data_start, _data_end, _bss_start, _bss_end, _stack_bottom, _stack_top;
extern int main(void);
void reset_handler(void);

#define SCB_CPACR (*(volatile uint32_t *)0xE000ED88u)
#define STACK_PAINT 0xA5A5A5A5u

static void fault_handler(void)
{
    for (;;) __asm volatile("wfi");
}

/* The stack is painted up to the current frame; what reset_handler itself uses is a few words. */
static void paint_stack(void)
{
    uint32_t *p = &_stack_bottom;
    uint32_t *sp;
    __asm volatile("mov %0, sp" : "=r"(sp));
    while (p < sp - 16) *p++ = STACK_PAINT;
}

uint32_t stack_used_bytes(void)
{
    const uint32_t *p = &_stack_bottom;
    while (p < &_stack_top && *p == STACK_PAINT) p++;
    return (uint32_t)((uintptr_t)&_stack_top - (uintptr_t)p);
}

uint32_t stack_size_bytes(void)
{
    return (uint32_t)((uintptr_t)&_stack_top - (uintptr_t)&_stack_bottom);
}

void reset_handler(void)
{
    const uint32_t *src = &_data_load;
    for (uint32_t *dst = &_data_start; dst < &_data_end;) *dst++ = *src++;
    for (uint32_t *dst = &_bss_start; dst < &_bss_end;) *dst++ = 0;
    SCB_CPACR |= 0xFu << 20;   /* CP10 and CP11: full access to the FPU */
    __asm volatile("dsb\n isb");
    paint_stack();
    main();
    fault_handler();
}

/* The initial stack pointer, then 15 system exceptions and the STM32F405's 82 interrupts. */
typedef struct {
    const void *stack_top;
    void (*handler[15 + 82])(void);
} VectorTable;

__attribute__((section(".vectors"), used)) static const VectorTable vectors = {
    .stack_top = &_stack_top,
    .handler = {
        [0] = reset_handler,
        [1] = fault_handler,   /* NMI */
        [2] = fault_handler,   /* HardFault */
        [3] = fault_handler,   /* MemManage */
        [4] = fault_handler,   /* BusFault */
        [5] = fault_handler,   /* UsageFault */
        [15 + USART1_IRQ] = usart1_irq_handler,
    },
};
