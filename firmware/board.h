/* What the PIL firmware needs of the STM32F405/407: USART1, the SysTick counter, the stack. */
#ifndef BOARD_H
#define BOARD_H

#include <stddef.h>
#include <stdint.h>

#define USART1_IRQ 37
#define CORE_CLOCK_HZ 168000000u

/* The core at CORE_CLOCK_HZ on a real board (clock.c). */
void clock_init(void);

void usart_init(void);
/* The next received byte; waits (asleep) until one comes. */
uint8_t usart_read(void);
void usart_write(const uint8_t *data, size_t n);
void usart1_irq_handler(void);

/* SysTick, free-running at the core clock, counting down over 24 bits. */
void ticks_init(void);
uint32_t ticks_now(void);
uint32_t ticks_since(uint32_t start);

uint32_t stack_used_bytes(void);
uint32_t stack_size_bytes(void);

#endif
