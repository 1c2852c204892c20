/* examples/firmware/board.c - the alarm pin (see board.h). */
#include <stdint.h>

#include "board.h"

#ifdef FW_BARE_METAL
#define REG(a) (*(volatile uint32_t *)(uintptr_t)(a))
#else
static volatile uint32_t sim_odr, sim_moder, sim_ahb1enr;
#define REG(a) (*((a) == BOARD_GPIOA_ODR ? &sim_odr : (a) == BOARD_GPIOA_MODER ? &sim_moder : &sim_ahb1enr))
#endif

void board_init(void)
{
    REG(BOARD_RCC_AHB1ENR) |= 1u;
    REG(BOARD_GPIOA_MODER) = (REG(BOARD_GPIOA_MODER) & ~(3u << (2 * BOARD_ALARM_PIN))) | (1u << (2 * BOARD_ALARM_PIN));
    REG(BOARD_GPIOA_ODR) &= ~(1u << BOARD_ALARM_PIN);
}

void board_alarm(int on)
{
    if (on) REG(BOARD_GPIOA_ODR) |= 1u << BOARD_ALARM_PIN;
    else REG(BOARD_GPIOA_ODR) &= ~(1u << BOARD_ALARM_PIN);
}

int board_alarm_state(void) { return (int)((REG(BOARD_GPIOA_ODR) >> BOARD_ALARM_PIN) & 1u); }
