/* SPDX-License-Identifier: MIT */
/**
 * @file mcu_board.h
 * @brief Board support of the STM32 node images: pin map, peripheral addresses, bring-up of the
 *        MCU backend (clock, GPIO/EXTI, I2C, FDCAN, flash store, watchdog) and the interrupt
 *        handlers the vector table names.
 *
 * One source for both parts, selected by MCU_PART_G4 (STM32G474, float
 * build) or MCU_PART_G0 (STM32G0B1, fixed build).  Pin map (docs/mcu.md,
 * "Board pin map"):
 *
 * | signal          | G474 (AF)        | G0B1 (AF)      |
 * |-----------------|------------------|----------------|
 * | I2C1 SCL / SDA  | PA15 / PB7 (AF4) | PB6 / PB7 (AF6)|
 * | FDCAN1 RX / TX  | PA11 / PA12 (AF9)| PA11 / PA12 (AF3)|
 * | INT (data ready)| PB0 (EXTI0)      | PA0 (EXTI0)    |
 * | BNO055 nRESET   | PB1 (output)     | PA1 (output)   |
 *
 * Alternate functions: DS12288 (STM32G474) and DS13560 (STM32G0B1)
 * alternate-function tables.  Interrupts used (RM0440 / RM0444 vector
 * tables): SysTick; EXTI0 (G4 position 6) / EXTI0_1 (G0 position 5);
 * FDCAN1_IT0 (G4 21) / TIM16_FDCAN_IT0 (G0 21); NMI for the flash ECC.
 */
#ifndef FIRMWARE_MCU_MCU_BOARD_H
#define FIRMWARE_MCU_MCU_BOARD_H

#include <stdint.h>

#include "hal/hal.h"
#include "mcu_clock.h"
#include "mcu_fdcan.h"
#include "mcu_flash.h"
#include "mcu_gpio.h"
#include "mcu_i2c.h"

#if defined(MCU_PART_G4) && defined(MCU_PART_G0)
#error "define one of MCU_PART_G4 and MCU_PART_G0"
#endif
#if !defined(MCU_PART_G4) && !defined(MCU_PART_G0)
#define MCU_PART_G4 /* hal/mcu/mcu.mk defines the part; host tools (lint) see the G474 */
#endif

#ifndef MCU_CAN_BITRATE
#define MCU_CAN_BITRATE 1000000u /* bit/s: the protocol default (docs/protocol.md) */
#endif
#ifndef MCU_I2C_HZ
#define MCU_I2C_HZ 400000u /* BNO055 Fast-mode */
#endif
/* The BNO055 runs the I2C at 100 or 400 kHz at most (BNO055 datasheet, I2C protocol); 1 MHz
 * Fast-mode Plus would also need the SYSCFG Fm+ drive bits, which the board does not set. */
#if MCU_I2C_HZ != 100000u && MCU_I2C_HZ != 400000u
#error "MCU_I2C_HZ must be 100000 or 400000 (the BNO055's Standard and Fast mode)"
#endif
/* PLL source: 0 = HSI16 (bench only: about 1 %, the images' CAN bit timings tolerate 0.48 %), or
 * the HSE crystal's frequency, 8000000, 16000000 or 24000000 Hz (mcu_clock.h). */
#ifndef MCU_HSE_HZ
#define MCU_HSE_HZ 0u
#endif
#if !MCU_HSE_HZ_VALID(MCU_HSE_HZ)
#error "MCU_HSE_HZ must be 0 (HSI16), 8000000, 16000000 or 24000000"
#endif
/* Above the longest blocking step, the first BNO055 init: 663 ms, at most 1,641 ms when the
 * chip stops answering (test_bno055, test_blocking_init_within_watchdog). */
#define MCU_WATCHDOG_US 2000000u

/* GPIO line numbers (port * 16 + pin, mcu_gpio.h). */
#if defined(MCU_PART_G4)
#define MCU_LINE_DRDY  16u /* PB0 */
#define MCU_LINE_RESET 17u /* PB1 */
#else
#define MCU_LINE_DRDY  0u /* PA0 */
#define MCU_LINE_RESET 1u /* PA1 */
#endif

/** What the bring-up reached, for the debugger (bit per step). */
enum {
    MCU_BOARD_CLOCK = 1u << 0,
    MCU_BOARD_WATCHDOG = 1u << 1,
    MCU_BOARD_GPIO = 1u << 2,
    MCU_BOARD_I2C = 1u << 3,
    MCU_BOARD_CAN = 1u << 4,
    MCU_BOARD_STORAGE = 1u << 5,
};

/** The board's HAL instances and drivers (one static instance, returned by mcu_board_init). */
typedef struct {
    mcu_clock clock_drv;
    mcu_gpio gpio_drv;
    mcu_i2c i2c_drv;
    mcu_fdcan can_drv;
    mcu_flash flash_drv;
    mcu_flash_storage store_drv;
    hal_clock clock;
    hal_gpio gpio;
    hal_i2c i2c;
    hal_can can;
    hal_storage storage;
    uint32_t up;            /* MCU_BOARD_* steps that succeeded */
    hal_status first_error; /* first failing step's status (HAL_OK: none) */
} mcu_board;

/**
 * Brings the board up: clocks (170 / 64 MHz), SysTick, the watchdog
 * (MCU_WATCHDOG_US), GPIO/EXTI with the data-ready interrupt, I2C1 at
 * MCU_I2C_HZ, FDCAN1 at MCU_CAN_BITRATE with the RX interrupt, the
 * configuration store in the last two flash pages.  A failing step is
 * recorded (up, first_error) and the rest continue where they can.
 * Returns the board (never NULL).
 */
mcu_board *mcu_board_init(void);

/** Refreshes the independent watchdog. */
void mcu_board_watchdog_refresh(void);

/**
 * Sleeps (WFI) until deadline_us on the board clock or until a CAN frame
 * arrives (FDCAN RF0N), whichever comes first.
 */
void mcu_board_sleep_until(mcu_board *b, uint64_t deadline_us);

#endif /* FIRMWARE_MCU_MCU_BOARD_H */
