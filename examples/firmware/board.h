/*
 * examples/firmware/board.h - the firmware's whole board interface: one
 * alarm output on a GPIO pin.
 *
 * Bare metal (FW_BARE_METAL): an STM32F4-style GPIO port, PA5 (the LED of
 * a Nucleo board): board_init enables the port's clock in RCC_AHB1ENR
 * (0x40023830, bit 0) and makes the pin an output in GPIOA_MODER
 * (0x40020000, bits 11:10 = 01); board_alarm sets or clears bit 5 of
 * GPIOA_ODR (0x40020014).  Other builds (the host, qemu-arm user mode,
 * where there is no such peripheral) write the same bit of a simulated
 * ODR in RAM instead, so the pipeline's code is the same everywhere.
 * No errors: the calls cannot fail.
 */
#ifndef FW_BOARD_H
#define FW_BOARD_H

#define BOARD_RCC_AHB1ENR 0x40023830u
#define BOARD_GPIOA_MODER 0x40020000u
#define BOARD_GPIOA_ODR 0x40020014u
#define BOARD_ALARM_PIN 5

void board_init(void);
void board_alarm(int on);
/* The ODR bit as last written (1: alarm on). */
int board_alarm_state(void);

#endif
