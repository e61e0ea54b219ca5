/* Calibrates the firmware's instruction count (docs/pil.md#instructions-per-sample): under QEMU's
 * -icount shift=0, SysTick at the core clock should advance 0.168 ticks per instruction.
 * Runs LOOPS iterations of a two-instruction loop between two SysTick reads and sends the
 * ticks on USART1 as four little-endian bytes. */
#include <stdint.h>

#define REG(address) (*(volatile uint32_t *)(address))
#define LOOPS 100000u

extern uint32_t _stack_top;
void reset_handler(void);

void reset_handler(void)
{
    REG(0x4001100Cu) = (1u << 13) | (1u << 3) | (1u << 2);   /* USART1: UE, TE, RE */
    REG(0xE000E014u) = 0xFFFFFFu;                            /* SysTick as in firmware/ticks.c */
    REG(0xE000E018u) = 0;
    REG(0xE000E010u) = 5u;
    uint32_t before = REG(0xE000E018u) & 0xFFFFFFu;
    uint32_t n = LOOPS;
    __asm volatile("1: subs %0, %0, #1\n bne 1b" : "+r"(n));
    uint32_t ticks = (before - (REG(0xE000E018u) & 0xFFFFFFu)) & 0xFFFFFFu;
    for (int i = 0; i < 4; i++) REG(0x40011004u) = (ticks >> (8 * i)) & 0xFFu;
    for (;;) {
    }
}

typedef struct {
    const void *stack_top;
    void (*reset)(void);
} Vectors;

__attribute__((section(".vectors"), used)) static const Vectors vectors = {&_stack_top, reset_handler};
