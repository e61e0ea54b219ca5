/* USART1 at PIL_BAUD 8N1 (the paper's link, pil_protocol.h) on PA9 (TX) / PA10 (RX).
 * Reception is interrupt-driven into a ring
 * buffer and the core sleeps (WFI) while it waits: under QEMU that costs a third less host
 * time per received byte than polling the status register (docs/pil.md#speed). Transmission
 * is polled: the replies are short and the host waits for them anyway. */
#include "board.h"
#include "pil_protocol.h"

#define REG(address) (*(volatile uint32_t *)(address))
#define RCC 0x40023800u
#define RCC_AHB1ENR REG(RCC + 0x30)
#define RCC_APB2ENR REG(RCC + 0x44)
#define GPIOA 0x40020000u
#define GPIOA_MODER REG(GPIOA + 0x00)
#define GPIOA_AFRH REG(GPIOA + 0x24)
#define USART1 0x40011000u
#define USART_SR REG(USART1 + 0x00)
#define USART_DR REG(USART1 + 0x04)
#define USART_BRR REG(USART1 + 0x08)
#define USART_CR1 REG(USART1 + 0x0C)
#define SR_RXNE (1u << 5)
#define SR_TXE (1u << 7)
#define SR_ORE (1u << 3)
#define CR1_UE (1u << 13)
#define CR1_TE (1u << 3)
#define CR1_RE (1u << 2)
#define CR1_RXNEIE (1u << 5)
#define NVIC_ISER(n) REG(0xE000E100u + 4u * (n))
#define APB2_CLOCK_HZ (CORE_CLOCK_HZ / 2u)

#define RING 512u   /* a power of two; more than one whole frame */
static volatile uint8_t ring[RING];
static volatile uint32_t head, tail;

void usart_init(void)
{
    RCC_AHB1ENR |= 1u << 0;    /* GPIOA */
    RCC_APB2ENR |= 1u << 4;    /* USART1 */
    GPIOA_MODER = (GPIOA_MODER & ~(0xFu << 18)) | (0xAu << 18);          /* PA9, PA10: alternate */
    GPIOA_AFRH = (GPIOA_AFRH & ~(0xFFu << 4)) | (0x77u << 4);            /* AF7: USART1 */
    USART_BRR = (APB2_CLOCK_HZ + PIL_BAUD / 2u) / PIL_BAUD;
    USART_CR1 = CR1_UE | CR1_TE | CR1_RE | CR1_RXNEIE;
    NVIC_ISER(USART1_IRQ / 32u) = 1u << (USART1_IRQ % 32u);
}

void usart1_irq_handler(void)
{
    while (USART_SR & (SR_RXNE | SR_ORE)) {
        uint8_t byte = (uint8_t)USART_DR;   /* reading DR clears RXNE and an overrun */
        if (head - tail < RING) ring[head++ % RING] = byte;
    }
}

uint8_t usart_read(void)
{
    /* WFI returns on any interrupt; a byte that arrived between the test and WFI has already
       raised its interrupt, which wakes the core at once (the interrupt pends). */
    while (head == tail) __asm volatile("wfi");
    return ring[tail++ % RING];
}

void usart_write(const uint8_t *data, size_t n)
{
    for (size_t i = 0; i < n; i++) {
        while (!(USART_SR & SR_TXE)) {
        }
        USART_DR = data[i];
    }
}
