/* The STM32F407's clocks for a real board: the 16 MHz internal oscillator through the PLL to
 * 168 MHz (M = 16, N = 336, P = 2, Q = 7), flash at 5 wait states with the ART accelerator,
 * APB1 at 42 MHz and APB2 at 84 MHz (USART1's clock, usart.c). No crystal is assumed, so any
 * F405/F407 board runs it. QEMU's netduinoplus2 runs at 168 MHz already and does not model
 * the RCC (its registers read 0): the waits are bounded and the switch is made only once
 * the PLL reports lock. */
#include "board.h"

#define REG(address) (*(volatile uint32_t *)(address))
#define RCC_CR REG(0x40023800u)
#define RCC_PLLCFGR REG(0x40023804u)
#define RCC_CFGR REG(0x40023808u)
#define FLASH_ACR REG(0x40023C00u)
#define CR_PLLON (1u << 24)
#define CR_PLLRDY (1u << 25)
#define WAIT_LIMIT 100000u

static int wait_for(volatile uint32_t *reg, uint32_t mask, uint32_t value)
{
    for (uint32_t i = 0; i < WAIT_LIMIT; i++)
        if ((*reg & mask) == value) return 1;
    return 0;
}

void clock_init(void)
{
    FLASH_ACR = 5u | (1u << 8) | (1u << 9) | (1u << 10);        /* 5 WS, prefetch, I- and D-cache */
    RCC_PLLCFGR = 16u | (336u << 6) | (0u << 16) | (7u << 24);   /* HSI / 16 * 336 / 2; USB / 7 */
    RCC_CFGR = (5u << 10) | (4u << 13);                          /* APB1 / 4, APB2 / 2 */
    RCC_CR |= CR_PLLON;
    if (!wait_for(&RCC_CR, CR_PLLRDY, CR_PLLRDY)) return;      /* no PLL: an emulator */
    RCC_CFGR = (RCC_CFGR & ~3u) | 2u;                            /* SYSCLK from the PLL */
    wait_for(&RCC_CFGR, 0xCu, 0x8u);
}
